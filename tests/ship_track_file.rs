//! A recorded navigation track (`[ship] track_file`) shorter than the times a command needs
//! is refused by default and extended only with `beyond_track = "extend"`, with a warning
//! giving the extension's length, in every command that uses the ship's trajectory.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_towed-tma"))
}

/// The paper's scenario with its ship replaced by a recorded 30-minute track (`nav.csv`, the
/// paper's first leg, 5 kn on 140 deg, a fix every 60 s from 0 to 1800 s) and the simulation
/// and the bearings lengthened to 59 minutes (`ship_extra` goes into `[ship]`).
fn scenario(dir: &Path, ship_extra: &str) -> PathBuf {
    let v = 5.0 * 1852.0 / 3600.0;
    let (sx, sy) = (140f64.to_radians().sin(), 140f64.to_radians().cos());
    let mut nav = String::from("t_s,x_m,y_m\n");
    for k in 0..=30 {
        let t = 60.0 * k as f64;
        nav.push_str(&format!("{t},{},{}\n", v * t * sx, v * t * sy));
    }
    std::fs::write(dir.join("nav.csv"), nav).unwrap();
    let paper =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/paper.toml"))
            .unwrap();
    let start = paper.find("[ship]").unwrap();
    let end = paper.find("[cable]").unwrap();
    let text = format!(
        "{}[ship]\ntrack_file = \"nav.csv\"\n{ship_extra}\n\n{}",
        &paper[..start],
        &paper[end..]
    )
    .replace("duration_s = 1800.0", "duration_s = 3540.0")
    .replace("samples = 30 ", "samples = 60 ")
    .replace("decision_time_s = 1080.0", "decision_time_s = 2000.0");
    let p = dir.join(format!("nav{}.toml", ship_extra.len()));
    std::fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&str], scenario: &Path) -> Output {
    bin()
        .args(args)
        .arg("--scenario")
        .arg(scenario)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

const REFUSAL: &str = "the recorded track nav.csv covers t = 0 to 1800 s but t = 0 to 3540 s \
                       is needed: add beyond_track = \"extend\" to [ship]";
const WARNING: &str = "warning: the recorded ship track nav.csv (t = 0 to 1800 s) is extended \
                       in straight lines by 1740 s after the last fix";

#[test]
fn a_short_track_is_refused_by_every_command_by_default() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), "");
    let mc_out = dir.path().join("mc");
    let mc_out = mc_out.to_str().unwrap();
    let svg = dir.path().join("e.svg");
    let svg = svg.to_str().unwrap();
    for args in [
        &["simulate", "--out", "-"][..],
        &["steady"],
        &["measure", "--run", "0"],
        &["mc", "--runs", "2", "--out", mc_out, "--quiet"],
        &["plot", "engagement", "--out", svg],
    ] {
        let o = run(args, &sc);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(REFUSAL), "{args:?}: {}", stderr(&o));
        assert!(o.stdout.is_empty(), "{args:?} wrote something");
    }
    assert!(!Path::new(svg).exists());
    // The planner needs a schedule of legs: it refuses any recorded track.
    let o = run(&["plan"], &sc);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("not a recorded track"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn extend_extends_with_a_warning_giving_the_length() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), "beyond_track = \"extend\"");
    let mc_out = dir.path().join("mc");
    let mc_out = mc_out.to_str().unwrap();
    for args in [
        &["simulate", "--out", "-"][..],
        &["measure", "--run", "0"],
        &["mc", "--runs", "2", "--out", mc_out, "--quiet"],
    ] {
        let o = run(args, &sc);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(WARNING), "{args:?}: {}", stderr(&o));
    }
    // The extension is the straight line of the last fix: at 3540 s the ship is
    // 3540 s * 5 kn along 140 deg (the simulate CSV's last row has it as ship_x_m,ship_y_m).
    let o = run(&["simulate", "--out", "-"], &sc);
    let text = String::from_utf8(o.stdout).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let last: Vec<f64> = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let col = |n: &str| last[header.iter().position(|h| *h == n).unwrap()];
    let d = 3540.0 * 5.0 * 1852.0 / 3600.0;
    assert_eq!(col("t_s"), 3540.0);
    assert!((col("ship_x_m") - d * 140f64.to_radians().sin()).abs() < 1e-6);
    assert!((col("ship_y_m") - d * 140f64.to_radians().cos()).abs() < 1e-6);
}

#[test]
fn track_honours_beyond_track_for_the_scenario_ship() {
    let dir = tempfile::tempdir().unwrap();
    // Bearings to 3540 s with no ship columns: the scenario's recorded track is used.
    let o = run(
        &["measure", "--run", "0"],
        &scenario(dir.path(), "beyond_track = \"extend\""),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let mut bearings = String::from("t_s,bearing_deg\n");
    for l in String::from_utf8(o.stdout).unwrap().lines().skip(1) {
        let c: Vec<&str> = l.split(',').collect();
        bearings.push_str(&format!("{},{}\n", c[0], c[1]));
    }
    let b = dir.path().join("b.csv");
    std::fs::write(&b, bearings).unwrap();
    let b = b.to_str().unwrap();
    let o = run(&["track", "--bearings", b], &scenario(dir.path(), ""));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("covers t = 0 to 1800 s but t = 0 to 3540 s is needed"),
        "{}",
        stderr(&o)
    );
    assert!(o.stdout.is_empty());
    let o = run(
        &["track", "--bearings", b],
        &scenario(dir.path(), "beyond_track = \"extend\""),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains(WARNING), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("the recorded ship track nav.csv of scenario paper"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_track_that_covers_the_span_needs_no_option_and_extend_needs_a_track() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), "");
    let text = std::fs::read_to_string(&sc)
        .unwrap()
        .replace("duration_s = 3540.0", "duration_s = 1800.0")
        .replace("samples = 60 ", "samples = 30 ");
    let short = dir.path().join("short.toml");
    std::fs::write(&short, text).unwrap();
    let o = run(&["simulate", "--out", "-"], &short);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));

    let paper =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/paper.toml"))
            .unwrap()
            .replace("[ship]\n", "[ship]\nbeyond_track = \"extend\"\n");
    let legs = dir.path().join("legs.toml");
    std::fs::write(&legs, paper).unwrap();
    let o = run(&["simulate", "--out", "-"], &legs);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("ship.beyond_track: applies to a recorded track only"),
        "{}",
        stderr(&o)
    );
}
