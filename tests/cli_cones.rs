//! `measure` and `track --cones` on a line-array scenario, and their bad inputs: a clear
//! error naming the file, line and column, exit 2, nothing written.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_towed-tma")
}

fn scenario() -> String {
    concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/paper-line-array.toml"
    )
    .to_string()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("towed-tma-cli-cones-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn run(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(bin()).args(args).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn measure(with_sensor: bool) -> String {
    let sc = scenario();
    let mut a = vec!["measure", "--scenario", &sc];
    if with_sensor {
        a.push("--with-sensor");
    }
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    out
}

fn refused(file: &Path, flag: &str, want: &str) {
    let out = tmp("out.csv");
    let _ = std::fs::remove_file(&out);
    let sc = scenario();
    let (code, _, err) = run(&[
        "track",
        "--scenario",
        &sc,
        flag,
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(want), "{err}");
    assert!(!out.exists(), "nothing written");
}

#[test]
fn measure_writes_cones_and_track_reads_them() {
    let text = measure(true);
    let header = text.lines().next().unwrap();
    assert!(header.starts_with("t_s,cone_deg,"), "{header}");
    assert!(header.contains("true_array_heading_deg") && header.contains("array_heading_deg"));
    assert_eq!(text.lines().count(), 31);
    let f = tmp("cones.csv");
    std::fs::write(&f, &text).unwrap();
    let sc = scenario();
    let (code, out, err) = run(&["track", "--scenario", &sc, "--cones", f.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    let cols: Vec<&str> = lines[0].split(',').collect();
    for c in ["t_s", "x_m", "y_m", "p_side", "mirror_x_m", "mirror_y_m"] {
        assert!(cols.contains(&c), "{c} in {}", lines[0]);
    }
    assert_eq!(lines.len(), 31);
    // p_side starts at 1/2 and ends resolved (run 0 of seed 1: port, so p_side -> 0).
    let p = cols.iter().position(|c| *c == "p_side").unwrap();
    let first: f64 = lines[1].split(',').nth(p).unwrap().parse().unwrap();
    let last: f64 = lines[30].split(',').nth(p).unwrap().parse().unwrap();
    assert_eq!(first, 0.5);
    assert!(last < 0.01, "{last}");
    assert!(err.contains("two-hypothesis"), "{err}");
}

#[test]
fn bad_cone_files_are_refused() {
    let text = measure(true);
    let cones = tmp("c.csv");
    std::fs::write(&cones, &text).unwrap();
    // A cone file to --bearings, a bearing file to --cones.
    refused(&cones, "--bearings", "give it to --cones");
    let (_, bearings, _) = run(&["measure"]);
    let b = tmp("b.csv");
    std::fs::write(&b, bearings).unwrap();
    refused(&b, "--cones", "give it to --bearings");
    // A cone outside [0, 180] and a heading outside [-360, 360], on line 3.
    let mut rows: Vec<Vec<String>> = text
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    let h = rows[0]
        .iter()
        .position(|c| c == "array_heading_deg")
        .unwrap();
    let mut bad = rows.clone();
    bad[2][1] = "180.5".into();
    let f = tmp("bad-cone.csv");
    std::fs::write(&f, join(&bad)).unwrap();
    refused(
        &f,
        "--cones",
        "line 3: cone_deg: 180.5 is outside the allowed range [0, 180]",
    );
    rows[2][h] = "-400".into();
    let f = tmp("bad-heading.csv");
    std::fs::write(&f, join(&rows)).unwrap();
    refused(
        &f,
        "--cones",
        "line 3: array_heading_deg: -400 is outside the allowed range",
    );
}

fn join(rows: &[Vec<String>]) -> String {
    rows.iter().map(|r| r.join(",") + "\n").collect()
}

/// The trackers that handle both sides natively run on recorded cones (`track --cones
/// --filter gsckf|pf|map`, `pf` from `--seed`/`--run`'s stream) and in a line-array study
/// (`mc --filters gsckf,pf,map`): `p_side` starts at 1/2 and ends resolved on the true
/// (port) side for run 0 of seed 1, as for the default RP-UKF; the study's table has a row
/// per tracker and sensor and its p_true file a column per pair.
#[test]
fn the_native_trackers_run_on_cones() {
    let f = tmp("cones-native.csv");
    std::fs::write(&f, measure(true)).unwrap();
    let sc = scenario();
    for filter in ["gsckf", "pf", "map"] {
        let (code, out, err) = run(&[
            "track",
            "--scenario",
            &sc,
            "--cones",
            f.to_str().unwrap(),
            "--filter",
            filter,
            "--seed",
            "1",
        ]);
        assert_eq!(code, 0, "{filter}: {err}");
        assert!(err.contains(&format!("two-hypothesis {filter}")), "{err}");
        let lines: Vec<&str> = out.lines().collect();
        let p = lines[0].split(',').position(|c| c == "p_side").unwrap();
        let first: f64 = lines[1].split(',').nth(p).unwrap().parse().unwrap();
        let last: f64 = lines[30].split(',').nth(p).unwrap().parse().unwrap();
        assert_eq!(first, 0.5, "{filter}");
        assert!(last < 0.01, "{filter}: {last}");
    }
    let dir = tmp("mc-native");
    let (code, out, err) = run(&[
        "mc",
        "--scenario",
        &sc,
        "--sensors",
        "cable,compass",
        "--filters",
        "gsckf,pf,map",
        "--runs",
        "4",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    for f in ["gsckf", "pf", "map"] {
        for s in ["cable", "compass"] {
            assert!(
                out.lines()
                    .any(|l| l.split_whitespace().take(2).eq([f, s].into_iter())),
                "{f} {s} in\n{out}"
            );
        }
    }
    let p_true = std::fs::read_to_string(dir.join("line_array_p_true.csv")).unwrap();
    let head = p_true.lines().next().unwrap();
    assert!(
        head.contains("p_true_pf_cable") && head.contains("p_true_map_compass"),
        "{head}"
    );
}
