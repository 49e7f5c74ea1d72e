//! `track`'s unit plausibility checks: radians or mathematical degrees in `bearing_deg`,
//! minutes in `t_s`, a mean NIS far from 1; warnings on stderr, errors with `--strict` (exit
//! 2, nothing written); and no warning on the shipped scenarios' own measured bearings.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_towed-tma"))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn measure(args: &[&str]) -> String {
    let o = bin().arg("measure").args(args).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    String::from_utf8(o.stdout).unwrap()
}

fn track(bearings: &Path, args: &[&str]) -> Output {
    bin()
        .arg("track")
        .arg("--bearings")
        .arg(bearings)
        .args(args)
        .output()
        .unwrap()
}

/// Run 0 of seed 1 rewritten: `f(t, bearing_deg) -> (t, bearing)`, with the ship columns
/// when `ship`.
fn rewrite(dir: &Path, name: &str, ship: bool, f: impl Fn(f64, f64) -> (f64, f64)) -> PathBuf {
    let text = measure(&["--seed", "1", "--run", "0"]);
    let mut out = String::from(if ship {
        "t_s,bearing_deg,ship_x_m,ship_y_m\n"
    } else {
        "t_s,bearing_deg\n"
    });
    for l in text.lines().skip(1) {
        let c: Vec<&str> = l.split(',').collect();
        let (t, b) = f(c[0].parse().unwrap(), c[1].parse().unwrap());
        if ship {
            out.push_str(&format!("{t},{b},{},{}\n", c[2], c[3]));
        } else {
            out.push_str(&format!("{t},{b}\n"));
        }
    }
    let p = dir.join(name);
    std::fs::write(&p, out).unwrap();
    p
}

/// Warns without --strict (and writes the estimates); with --strict exits 2 naming the
/// file and `column`, writing nothing.
fn caught(bearings: &Path, args: &[&str], column: &str, said: &str) {
    let dir = bearings.parent().unwrap();
    let out = dir.join("estimates.csv");
    let out_s = out.to_str().unwrap();
    let o = track(bearings, &[args, &["--out", out_s]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let warning = format!("track: warning: {}: {column}: ", bearings.display());
    assert!(stderr(&o).contains(&warning), "{}", stderr(&o));
    assert!(stderr(&o).contains(said), "{}", stderr(&o));
    assert!(out.exists());
    std::fs::remove_file(&out).unwrap();
    let o = track(bearings, &[args, &["--out", out_s, "--strict"]].concat());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let error = format!("towed-tma: error: {}: {column}: ", bearings.display());
    assert!(stderr(&o).contains(&error), "{}", stderr(&o));
    assert!(stderr(&o).contains(said), "{}", stderr(&o));
    assert!(stderr(&o).contains("(--strict: nothing written)"));
    assert!(!out.exists(), "--strict wrote the estimates");
}

#[test]
fn radians_in_bearing_deg_are_caught() {
    let dir = tempfile::tempdir().unwrap();
    let b = rewrite(dir.path(), "rad.csv", true, |t, d| (t, d.to_radians()));
    caught(&b, &[], "bearing_deg", "radians in bearing_deg?");
}

#[test]
fn mathematical_degrees_are_caught_after_a_manoeuvre() {
    // The paper's ship turns at 12 to 16 min: the bearings read as nautical degrees then
    // disagree with its track (mean NIS about 17) and fit read as mathematical ones. That
    // is run 0 of seed 1 with the planar truth (`[cable] dimensions = 2`, used here); with
    // the 3-D truth (the default since issue 13) the same run read as nautical degrees has
    // a mean NIS of 4.56, below the check's threshold of 5, and nothing is said.
    let dir = tempfile::tempdir().unwrap();
    let planar = dir.path().join("planar.toml");
    let paper =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml"))
            .unwrap();
    assert!(paper.contains("dimensions = 3\n"));
    std::fs::write(
        &planar,
        paper.replacen("dimensions = 3\n", "dimensions = 2\n", 1),
    )
    .unwrap();
    let sc = planar.to_str().unwrap();
    let text = measure(&["--seed", "1", "--run", "0", "--scenario", sc]);
    let mut out = String::from("t_s,bearing_deg,ship_x_m,ship_y_m\n");
    for l in text.lines().skip(1) {
        let c: Vec<&str> = l.split(',').collect();
        let d: f64 = c[1].parse().unwrap();
        out.push_str(&format!("{},{},{},{}\n", c[0], 90.0 - d, c[2], c[3]));
    }
    let b = dir.path().join("math.csv");
    std::fs::write(&b, out).unwrap();
    caught(
        &b,
        &["--scenario", sc],
        "bearing_deg",
        "the bearings fit as mathematical degrees (counter-clockwise from east)",
    );
}

#[test]
fn minutes_in_t_s_are_caught_with_and_without_ship_columns() {
    let dir = tempfile::tempdir().unwrap();
    let b = rewrite(dir.path(), "min_ship.csv", true, |t, d| (t / 60.0, d));
    caught(
        &b,
        &[],
        "t_s",
        "median speed of 300.0 kn, 5.0 kn if t_s were minutes",
    );
    let b = rewrite(dir.path(), "min.csv", false, |t, d| (t / 60.0, d));
    caught(
        &b,
        &[],
        "t_s",
        "the bearings are 1 apart and the scenario samples every 60 s: t_s in minutes?",
    );
}

#[test]
fn a_mean_nis_far_from_one_is_caught() {
    let dir = tempfile::tempdir().unwrap();
    let b = rewrite(dir.path(), "ok.csv", true, |t, d| (t, d));
    // The bearings carry 1.5 deg of noise: told 60 deg the mean NIS is 0.058 (the filter's
    // own error keeps it from falling as (1.5/60)^2: 0.10 to 0.12 told 5 to 30 deg), told
    // 0.1 deg it is huge (and no other reading of the bearings fits either).
    caught(
        &b,
        &["--bearing-sigma-deg", "60"],
        "bearing_deg",
        "far below 1 (below 0.1)",
    );
    caught(
        &b,
        &["--bearing-sigma-deg", "0.1"],
        "bearing_deg",
        "far above 1 (above 5)",
    );
}

#[test]
fn no_warning_on_the_shipped_scenarios_own_bearings() {
    let dir = tempfile::tempdir().unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    // The README's command on `measure`'s output of the embedded scenario, and each shipped
    // scenario's bearings with its default and the UKF, with and without sensor columns.
    for scenario in ["paper", "hull-benchmark", "paper-coarse-tracker"] {
        let sc = format!("{root}/scenarios/{scenario}.toml");
        for run in 0..12 {
            let run = run.to_string();
            for extra in [&[][..], &["--with-sensor"]] {
                let text = measure(
                    &[
                        &["--scenario", &sc, "--seed", "5", "--run", &run][..],
                        extra,
                    ]
                    .concat(),
                );
                let b = dir.path().join("b.csv");
                std::fs::write(&b, text).unwrap();
                for filter in ["gsckf", "ukf"] {
                    let o = track(&b, &["--scenario", &sc, "--filter", filter, "--strict"]);
                    assert!(
                        o.status.success(),
                        "{scenario} run {run} {filter} {extra:?}: {}",
                        stderr(&o)
                    );
                    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
                }
            }
        }
    }
    let b = dir.path().join("readme.csv");
    std::fs::write(&b, measure(&["--seed", "1", "--run", "0"])).unwrap();
    let o = track(&b, &["--strict"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}

#[test]
fn the_radians_check_reads_the_values_as_written() {
    use towed_tma::recorded::RecordedBearings;
    use towed_tma::recorded::plausibility::{Check, input_checks};
    use towed_tma::scenario::Scenario;
    let sc = Scenario::paper();
    let checks = |rows: &str| {
        let text = format!("t_s,bearing_deg\n{rows}");
        let b = RecordedBearings::parse(&text, "b.csv").unwrap();
        input_checks(&sc, &b)
            .iter()
            .map(|f| f.check)
            .collect::<Vec<_>>()
    };
    // Degrees either side of north written in [0, 360) are not radians, although they wrap
    // to within +/-2 pi.
    assert_eq!(checks("0,359\n60,0.5\n120,1\n180,358\n"), []);
    // A sequence that jumps by more than 1 rad between bearings is not a radian track.
    assert_eq!(checks("0,0.1\n60,3.0\n120,-2.5\n"), []);
    // Fewer than 3 bearings say nothing.
    assert_eq!(checks("0,1.2\n60,1.3\n"), []);
    // The documented false alarm: a target within 6.3 deg of north all the time.
    assert_eq!(checks("0,1.2\n60,1.3\n120,1.5\n"), [Check::Radians]);
}
