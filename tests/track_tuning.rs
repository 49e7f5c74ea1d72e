//! `track`'s tuning flags, each overriding the scenario key it is named after; a minimal
//! scenario for `track` (no `[ship]`, `[target]` or `[sensor]`); the default filter of
//! `track`, `plan` and `plot`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_towed-tma"))
}

const PAPER: &str = include_str!("../scenarios/paper.toml");

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Run 0 of seed 1 as `measure` writes it (ship columns, no sensor columns).
fn bearings(dir: &Path) -> PathBuf {
    let o = bin()
        .args(["measure", "--seed", "1", "--run", "0"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let p = dir.join("run0.csv");
    std::fs::write(&p, o.stdout).unwrap();
    p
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

/// The paper's scenario with `[table]` (up to the next table that is not a sub-table of it)
/// cut out.
fn without(text: &str, table: &str) -> String {
    let start = text.find(&format!("\n[{table}]")).unwrap() + 1;
    let rest = &text[start + table.len() + 2..];
    let end = rest
        .match_indices("\n[")
        .map(|(i, _)| i)
        .find(|&i| {
            !rest[i + 1..]
                .trim_start_matches('[')
                .starts_with(&format!("{table}."))
        })
        .map_or(text.len(), |i| start + table.len() + 2 + i + 1);
    format!("{}{}", &text[..start], &text[end..])
}

fn column(csv: &[u8], name: &str) -> Vec<f64> {
    let text = std::str::from_utf8(csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let i = header.iter().position(|h| *h == name).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').nth(i).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn each_flag_overrides_its_scenario_key_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let b = bearings(dir.path());
    // The same numbers in the scenario file and on the command line give the same bytes.
    let tuned = PAPER
        .replace(
            "prior_range_sigma_m = 2000.0",
            "prior_range_sigma_m = 1500.0",
        )
        .replace("prior_speed_sigma_kn = 2.0", "prior_speed_sigma_kn = 3.0")
        .replace(
            "prior_course_sigma_deg = 51.961524227066320",
            "prior_course_sigma_deg = 40.0",
        )
        .replace(
            "process_noise_m2_s3 = 9e-6\ntrack",
            "process_noise_m2_s3 = 4e-6\ntrack",
        )
        .replace("bearing_sigma_deg = 1.5", "bearing_sigma_deg = 2.0");
    assert_ne!(tuned, PAPER);
    let sc = dir.path().join("tuned.toml");
    std::fs::write(&sc, tuned).unwrap();
    let from_file = track(&b, &["--scenario", sc.to_str().unwrap()]);
    assert!(from_file.status.success(), "{}", stderr(&from_file));
    let flags = [
        "--prior-range-sigma-m",
        "1500",
        "--prior-speed-sigma-kn",
        "3",
        "--prior-course-sigma-deg",
        "40",
        "--process-noise-m2-s3",
        "4e-6",
        "--bearing-sigma-deg",
        "2",
    ];
    let from_flags = track(&b, &flags);
    assert!(from_flags.status.success(), "{}", stderr(&from_flags));
    assert_eq!(from_file.stdout, from_flags.stdout);
    let plain = track(&b, &[]);
    assert_ne!(plain.stdout, from_flags.stdout);
    let said = stderr(&from_flags);
    for s in [
        "bearing sd 2 deg; prior range 5000 m (sd 1500 m), speed 4 kn (sd 3 kn), course sd 40.0 \
         deg, process noise 0.000004 m^2/s^3",
        "from the command line: --prior-range-sigma-m 1500, --prior-speed-sigma-kn 3, \
         --prior-course-sigma-deg 40, --bearing-sigma-deg 2, --process-noise-m2-s3 0.000004",
    ] {
        assert!(said.contains(s), "{said}");
    }
    // Each flag alone changes the estimates.
    for pair in flags.chunks(2) {
        let o = track(&b, pair);
        assert!(o.status.success(), "{pair:?}: {}", stderr(&o));
        assert_ne!(o.stdout, plain.stdout, "{pair:?} changed nothing");
    }
}

#[test]
fn bad_tuning_values_are_refused_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let b = bearings(dir.path());
    for (flag, value, said) in [
        (
            "--bearing-sigma-deg",
            "0",
            "not a standard deviation in (0, 90) degrees",
        ),
        (
            "--bearing-sigma-deg",
            "90",
            "not a standard deviation in (0, 90) degrees",
        ),
        ("--prior-range-sigma-m", "-1", "not a finite number > 0"),
        ("--prior-speed-sigma-kn", "nan", "not a finite number > 0"),
        ("--prior-course-sigma-deg", "0", "not a finite number > 0"),
        ("--process-noise-m2-s3", "-1e-6", "not a finite number >= 0"),
        ("--layback-m", "0", "not a finite number > 0"),
    ] {
        let o = track(&b, &[&format!("{flag}={value}")]);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}");
        assert!(stderr(&o).contains(said), "{flag} {value}: {}", stderr(&o));
        assert!(o.stdout.is_empty());
    }
    let o = track(&b, &["--layback-m", "900"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o)
            .contains("--layback-m: is the wake-following model's layback: it needs --sensor wake")
    );
    // The paper's array is 273.9 m of 6 equal links: its CG is 136.95 m behind its head.
    let o = track(&b, &["--sensor", "wake", "--layback-m", "100"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("must exceed 136.9 m"), "{}", stderr(&o));
}

#[test]
fn layback_puts_the_wake_sensor_that_far_back_along_the_track() {
    let dir = tempfile::tempdir().unwrap();
    // The bearings of run 0 with a ship going straight on 140 deg at 5 kn throughout: the
    // wake-following sensor is then `layback` metres astern along the course, at
    // ship - layback (sin 140, cos 140). Default layback: 723 m of tow cable and half the
    // 273.9 m array.
    let v = 5.0 * 1852.0 / 3600.0;
    let (s, c) = (140f64.to_radians().sin(), 140f64.to_radians().cos());
    let run0 = std::fs::read_to_string(bearings(dir.path())).unwrap();
    let mut text = String::from("t_s,bearing_deg,ship_x_m,ship_y_m\n");
    for l in run0.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        let t: f64 = f[0].parse().unwrap();
        text.push_str(&format!("{t},{},{},{}\n", f[1], v * t * s, v * t * c));
    }
    let b = dir.path().join("straight.csv");
    std::fs::write(&b, text).unwrap();
    let ship_x = column(&std::fs::read(&b).unwrap(), "ship_x_m");
    let ship_y = column(&std::fs::read(&b).unwrap(), "ship_y_m");
    for (args, layback) in [
        (&["--sensor", "wake"][..], 723.0 + 273.9 / 2.0),
        (&["--sensor", "wake", "--layback-m", "900"], 900.0),
        (&["--sensor", "wake", "--layback-m", "2000"], 2000.0),
    ] {
        let o = track(&b, args);
        assert!(o.status.success(), "{}", stderr(&o));
        let (x, y) = (
            column(&o.stdout, "sensor_x_m"),
            column(&o.stdout, "sensor_y_m"),
        );
        let t = column(&o.stdout, "t_s");
        for k in 0..t.len() {
            // 1 mm: the wake model inverts the distance run numerically (about 2e-5 m here).
            assert!(
                (x[k] - (ship_x[k] - layback * s)).abs() < 1e-3,
                "{args:?} t = {}",
                t[k]
            );
            assert!(
                (y[k] - (ship_y[k] - layback * c)).abs() < 1e-3,
                "{args:?} t = {}",
                t[k]
            );
        }
        assert!((x[0] + layback * s).abs() < 1e-3 && (y[0] + layback * c).abs() < 1e-3);
        let said = stderr(&o);
        let at = said
            .find("wake model (layback ")
            .expect("the layback is said")
            + 20;
        let stated: f64 = said[at..].split(' ').next().unwrap().parse().unwrap();
        assert!((stated - layback).abs() <= 0.05 + 1e-9, "{said}");
    }
}

#[test]
fn a_minimal_scenario_tracks_bearings_with_ship_columns() {
    let dir = tempfile::tempdir().unwrap();
    let b = bearings(dir.path());
    let minimal = without(
        &without(&without(&without(PAPER, "ship"), "target"), "sensor"),
        "planner",
    );
    for gone in ["[ship]", "[target]", "[sensor]", "[planner]", "ship.legs"] {
        assert!(!minimal.contains(gone), "{gone} still in\n{minimal}");
    }
    assert!(minimal.contains("[tracker.ukf]") && minimal.contains("[[cable.sections]]"));
    let sc = dir.path().join("minimal.toml");
    std::fs::write(&sc, &minimal).unwrap();
    let sc = sc.to_str().unwrap();
    // Without [sensor] the bearing noise must come from the command line.
    let o = track(&b, &["--scenario", sc]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("sensor: missing: tracking needs the bearing noise, a [sensor] table with bearing_sigma_deg (or track --bearing-sigma-deg)"),
        "{}",
        stderr(&o)
    );
    // With it, the estimates are those of the full paper scenario, byte for byte.
    let o = track(&b, &["--scenario", sc, "--bearing-sigma-deg", "1.5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(o.stdout, track(&b, &[]).stdout);
    // Bearings without ship columns need a [ship].
    let bare = dir.path().join("bare.csv");
    let text = std::fs::read_to_string(&b).unwrap();
    let rows: String = text
        .lines()
        .map(|l| l.split(',').take(2).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    std::fs::write(&bare, rows).unwrap();
    let o = track(&bare, &["--scenario", sc, "--bearing-sigma-deg", "1.5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("no ship positions: the bearings have no ship_x_m,ship_y_m columns"),
        "{}",
        stderr(&o)
    );
    // The commands that need the missing tables name them.
    let o = bin().args(["simulate", "--scenario", sc]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("ship: missing: this command needs the ship's track"),
        "{}",
        stderr(&o)
    );
    let with_ship = dir.path().join("with_ship.toml");
    std::fs::write(&with_ship, without(PAPER, "target")).unwrap();
    let mc = dir.path().join("mc");
    let o = bin()
        .args(["mc", "--runs", "2", "--quiet", "--scenario"])
        .arg(&with_ship)
        .arg("--out")
        .arg(&mc)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("target: missing"), "{}", stderr(&o));
}

#[test]
fn track_plan_and_plot_default_to_the_best_filter_of_the_table() {
    for cmd in ["track", "plan"] {
        let o = bin().args([cmd, "--help"]).output().unwrap();
        let help = String::from_utf8(o.stdout).unwrap();
        let filter: String = help
            .lines()
            .skip_while(|l| !l.contains("--filter"))
            .take_while(|l| !l.contains("--sensor") && !l.contains("--criterion"))
            .collect();
        assert!(filter.contains("[default: gsckf]"), "{cmd}: {filter}");
    }
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("e.svg");
    let o = bin()
        .args(["plot", "engagement", "--sensor", "cable", "--out"])
        .arg(&svg)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("--sensor without --filter draws the default filter gsckf"));
    let drawn = std::fs::read_to_string(&svg).unwrap();
    assert!(
        drawn.contains("gsckf"),
        "the estimates of gsckf are not drawn"
    );
}
