//! The fuzz harness (issue 16): structured mutations of every shipped scenario (the files
//! of `scenarios/` and the embedded default) and of every CSV or study file a command
//! reads, fed to the library's loaders and to the library calls of the commands that use
//! them (`simulate`, `steady`, `mc` with two runs, `plan`, `track`, `plot study`, `merge`),
//! in process; a few through the binary for the exit codes and the output files. Every case
//! must end in `Ok` or a typed error: never a panic, never a NaN or infinity in an output,
//! never an output file left behind by a failure.
//!
//! The shared collector of failures, the generators of the mutations and the in-process
//! drivers of the commands are in `tests/fuzz/` ([`fuzz`]). The mutations come from the
//! files themselves ([`fuzz::mutate`]), so keys other changes
//! add are covered with no change here. Seeds are fixed, so every run tries the same
//! cases; each test prints its number of cases and its time (`cargo test --release --test
//! fuzz_inputs -- --nocapture`). A failure lists every failing case by its mutation; the
//! failures found so far are the named regression tests at the end.
//!
//! The cones of a line array (`track --cones`) have their own test,
//! [`cone_csv_never_panics`], beside the bearings.

mod fuzz;

use std::path::Path;
use std::time::Instant;

use fuzz::drivers::{check_bearings, mc_two_runs, plan, simulate_and_steady};
use fuzz::mutate::{Case, byte_cases, csv_cases, sample, toml_cases};
use fuzz::{Failures, finite, is_input, load, shipped, typed};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use towed_tma::engagement::Engagement;
use towed_tma::limits;
use towed_tma::montecarlo::{self, StudyReport, StudySpec};
use towed_tma::recorded::cones::{RecordedCones, cone_poses, track_cones, track_cones_csv};
use towed_tma::recorded::{self, PriorPins, RecordedBearings, SensorChoice};
use towed_tma::report;
use towed_tma::scenario::{PAPER_TOML, Scenario};
use towed_tma::sensor::{ArrayPoseModel, SensorModel};

/// Every structured and byte-level mutation of every shipped scenario is loaded; the ones
/// that load are run through `steady` and `simulate` (a sample) and `mc` with two runs (a
/// smaller sample), all within the limits' checks, as the commands do.
#[test]
fn scenario_mutations_never_panic() {
    let t0 = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    let mut fails = Failures::default();
    let (mut cases, mut loaded, mut simulated, mut studied) = (0, 0, 0, 0);
    for (name, text) in shipped() {
        let mut all: Vec<Case> = toml_cases(&text);
        all.extend(byte_cases(text.as_bytes(), 20, &mut rng));
        let mut ok = Vec::new();
        for c in all {
            cases += 1;
            let what = format!("{name}: {}", c.what);
            let mut sc = None;
            fails.run(&what, || {
                sc = typed(load(dir.path(), &c.bytes))?;
                Ok(())
            });
            if let Some(sc) = sc {
                loaded += 1;
                ok.push((what, sc));
            }
        }
        for (what, sc) in sample(ok, 15, &mut rng) {
            simulated += 1;
            fails.run(&format!("{what} (steady, simulate)"), || {
                simulate_and_steady(&sc)
            });
            if simulated % 3 == 0 {
                studied += 1;
                fails.run(&format!("{what} (mc --runs 2)"), || {
                    mc_two_runs(&sc, &["ekf", "ukf", "gsckf"])
                });
            }
        }
    }
    eprintln!("  {loaded} loaded; {simulated} through steady and simulate, {studied} through mc");
    fails.assert_none("scenario_mutations_never_panic", cases, t0);
}

/// `plan` on a few loading mutations of the embedded scenario (a plan costs about a second,
/// so a few), and `mc` with every built-in tracker on a few.
#[test]
fn scenario_mutations_through_plan_and_every_tracker() {
    let t0 = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1616);
    let mut fails = Failures::default();
    let mut ok = Vec::new();
    for c in toml_cases(PAPER_TOML) {
        if let Ok(sc) = load(dir.path(), &c.bytes) {
            ok.push((c.what, sc));
        }
    }
    let picked = sample(ok, 8, &mut rng);
    let all = [
        "ekf", "ukf", "ckf", "rpekf", "rpukf", "gsckf", "mpekf", "pf", "map",
    ];
    for (i, (what, sc)) in picked.iter().enumerate() {
        if i < 3 {
            fails.run(&format!("{what} (plan)"), || plan(sc));
        }
        fails.run(&format!("{what} (mc, every tracker)"), || {
            mc_two_runs(sc, &all)
        });
    }
    fails.assert_none(
        "scenario_mutations_through_plan_and_every_tracker",
        picked.len(),
        t0,
    );
}

/// A few mutations through the binary: exit 0 or 2 (1 for a numerical failure), never a
/// panic (101) or an abort (134); with `--out`, a failure leaves no file.
#[test]
fn scenario_mutations_through_the_binary() {
    let t0 = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(161616);
    let mut fails = Failures::default();
    let mut cases = toml_cases(PAPER_TOML);
    cases.extend(byte_cases(PAPER_TOML.as_bytes(), 5, &mut rng));
    let picked = sample(cases, 12, &mut rng);
    let bin = env!("CARGO_BIN_EXE_towed-tma");
    for (i, c) in picked.iter().enumerate() {
        let p = dir.path().join(format!("s{i}.toml"));
        std::fs::write(&p, &c.bytes).unwrap();
        let ps = p.display().to_string();
        let out = dir.path().join(format!("o{i}.csv"));
        let os = out.display().to_string();
        let mc_out = dir.path().join(format!("m{i}"));
        let ms = mc_out.display().to_string();
        let commands: [Vec<&str>; 3] = [
            vec!["simulate", "--scenario", &ps, "--out", &os],
            vec!["steady", "--scenario", &ps],
            vec![
                "mc",
                "--scenario",
                &ps,
                "--runs",
                "2",
                "--quiet",
                "--out",
                &ms,
            ],
        ];
        for args in commands {
            fails.run(&format!("{}: {args:?}", c.what), || {
                let o = std::process::Command::new(bin)
                    .args(&args)
                    .output()
                    .unwrap();
                let code = o.status.code().unwrap_or(-1);
                let err = String::from_utf8_lossy(&o.stderr);
                if ![0, 1, 2].contains(&code) {
                    return Err(format!("exit {code}: {err}"));
                }
                if code != 0 && args[0] == "simulate" && out.exists() {
                    return Err(format!("exit {code} left {os}"));
                }
                if code == 0 {
                    finite("stdout", &String::from_utf8_lossy(&o.stdout))?;
                }
                Ok(())
            });
        }
    }
    fails.assert_none(
        "scenario_mutations_through_the_binary",
        3 * picked.len(),
        t0,
    );
}

/// Every CSV reader: `track`'s bearings (plain, with the recorded navigation columns, with
/// the sensor columns), the recorded navigation track of a scenario (`[ship] track_file`),
/// and `plot study`'s per_step.csv and summary.csv.
#[test]
fn csv_readers_never_panic() {
    let t0 = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut fails = Failures::default();
    let mut cases = 0;
    let sc = Scenario::paper();
    let e = Engagement::from_scenario(&sc).unwrap();
    let draw = e.draw_run(1, 0).unwrap();
    let with_sensor = recorded::measure_csv(&e, &draw, true);
    let with_ship = recorded::measure_csv(&e, &draw, false);
    let plain: String = with_ship
        .lines()
        .map(|l| l.split(',').take(2).collect::<Vec<_>>().join(","))
        .collect::<Vec<_>>()
        .join("\n");
    for (name, text) in [
        ("bearings.csv", &plain),
        ("bearings+nav.csv", &with_ship),
        ("bearings+sensor.csv", &with_sensor),
    ] {
        cases += check_bearings(&mut fails, name, text, &mut rng);
    }

    // The recorded navigation track: the ship flies the simulated track's fixes.
    let dir = tempfile::tempdir().unwrap();
    let times: Vec<f64> = (0..=180).map(|k| 10.0 * k as f64).collect();
    let ship = sc.trajectory().unwrap();
    let mut nav = String::from("t_s,x_m,y_m\n");
    for &t in &times {
        let p = ship.state(t).pos;
        nav.push_str(&format!("{t},{},{}\n", p.x, p.y));
    }
    let mut table: toml::Table = PAPER_TOML.parse().unwrap();
    let mut ship_t = toml::Table::new();
    ship_t.insert("track_file".into(), toml::Value::String("nav.csv".into()));
    table.insert("ship".into(), toml::Value::Table(ship_t));
    let sc_path = dir.path().join("nav-scenario.toml");
    std::fs::write(&sc_path, toml::to_string(&table).unwrap()).unwrap();
    let nav_cases = csv_cases(&nav, 10, &mut rng);
    let mut simulated = 0;
    for (i, c) in nav_cases.iter().enumerate() {
        cases += 1;
        std::fs::write(dir.path().join("nav.csv"), &c.bytes).unwrap();
        fails.run(&format!("nav.csv: {}", c.what), || {
            if let Some(sc) = typed(Scenario::from_path(&sc_path))? {
                if i % 10 == 0 {
                    simulated += 1;
                    simulate_and_steady(&sc)?;
                }
            }
            Ok(())
        });
    }

    // plot study's inputs: an mc output directory with one file mutated.
    let spec = StudySpec {
        seed: 1,
        runs: 0..3,
        filters: vec!["ekf".into(), "ukf".into()],
        sensors: vec![SensorModel::Ship, SensorModel::Cable],
        plan: false,
    };
    let acc = montecarlo::run_study(&e, &spec, 1, &|_| {}).unwrap();
    let report = StudyReport::new(&e, &sc, &spec, acc).unwrap();
    let study = dir.path().join("study");
    montecarlo::write_study(&study, &report).unwrap();
    for file in ["per_step.csv", "summary.csv"] {
        let text = std::fs::read_to_string(study.join(file)).unwrap();
        for c in csv_cases(&text, 10, &mut rng) {
            cases += 1;
            std::fs::write(study.join(file), &c.bytes).unwrap();
            let out = dir.path().join("study.svg");
            let _ = std::fs::remove_file(&out);
            fails.run(
                &format!("{file}: {}", c.what),
                || match report::plot::plot_study(&study, Some(&out)) {
                    Ok(_) => finite("study.svg", &std::fs::read_to_string(&out).unwrap()),
                    Err(e) if out.exists() => Err(format!("{e} but {} was written", out.display())),
                    Err(_) => Ok(()),
                },
            );
        }
        std::fs::write(study.join(file), &text).unwrap();
    }
    eprintln!("  {simulated} navigation tracks simulated");
    fails.assert_none("csv_readers_never_panic", cases, t0);
}

/// `track --cones`'s file (with and without the recorded pose columns), mutated, parsed and
/// tracked (the two-hypothesis EKF) against the line-array scenario, as `track --cones`
/// does (the limit check first); and the file given to the wrong flag.
#[test]
fn cone_csv_never_panics() {
    let t0 = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(1212);
    let mut fails = Failures::default();
    let sc = Scenario::from_path(Path::new("scenarios/paper-line-array.toml")).unwrap();
    let e = Engagement::from_scenario(&sc).unwrap();
    let draw = e.draw_run(1, 0).unwrap();
    let with_sensor = recorded::measure_cones_csv(&e, &draw, true).unwrap();
    let plain = recorded::measure_cones_csv(&e, &draw, false).unwrap();
    let (mut cases, mut parsed) = (0, Vec::new());
    for (name, text) in [("cones.csv", &plain), ("cones+sensor.csv", &with_sensor)] {
        for c in csv_cases(text, 8, &mut rng) {
            cases += 1;
            let what = format!("{name}: {}", c.what);
            let mut input = None;
            fails.run(&what, || {
                let Ok(text) = std::str::from_utf8(&c.bytes) else {
                    return Ok(()); // read_to_string refuses it: an Io error
                };
                input = typed(RecordedCones::parse(text, name))?;
                Ok(())
            });
            if let Some(input) = input {
                parsed.push((what, input));
            }
        }
    }
    // A track costs about 0.7 s (the line-array engagement is built for it): a sample of
    // the files that parse, the default pose model (cable, the costly one) on every fourth.
    let n_parsed = parsed.len();
    let picked = sample(parsed, 16, &mut rng);
    for (i, (what, input)) in picked.iter().enumerate() {
        fails.run(&format!("{what} (track --cones)"), || {
            if limits::check(&sc.recorded_work(&input.t), false).is_err() {
                return Ok(()); // `track` refuses it
            }
            let model = if i % 4 == 0 {
                ArrayPoseModel::Cable
            } else {
                ArrayPoseModel::Ship
            };
            let Some(points) = typed(track_cones(&sc, input, "ekf", model))? else {
                return Ok(());
            };
            let Some(poses) = typed(cone_poses(&sc, input, model))? else {
                return Err("the track ran but its poses failed".into());
            };
            finite("track --cones csv", &track_cones_csv(&points, &poses))
        });
    }
    eprintln!("  {n_parsed} parsed, {} tracked", picked.len());
    fails.assert_none("cone_csv_never_panics", cases, t0);
}

/// `merge`'s inputs: a shard's `study.toml` mutated (a sample of its nodes: the sums hold
/// thousands), merged with the other shard, as `merge` does (the limit check first).
#[test]
fn merge_inputs_never_panic() {
    let t0 = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut fails = Failures::default();
    let dir = tempfile::tempdir().unwrap();
    let sc = Scenario::paper();
    let e = Engagement::from_scenario(&sc).unwrap();
    let mut dirs = Vec::new();
    for (k, runs) in [0..2u64, 2..4].into_iter().enumerate() {
        let spec = StudySpec {
            seed: 1,
            runs,
            filters: vec!["ekf".into()],
            sensors: vec![SensorModel::Cable],
            plan: false,
        };
        let acc = montecarlo::run_study(&e, &spec, 1, &|_| {}).unwrap();
        let r = StudyReport::new(&e, &sc, &spec, acc).unwrap();
        let d = dir.path().join(format!("shard{k}"));
        montecarlo::write_study(&d, &r).unwrap();
        dirs.push(d);
    }
    let path = dirs[0].join("study.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut cases = sample(toml_cases(&text), 400, &mut rng);
    cases.extend(byte_cases(text.as_bytes(), 20, &mut rng));
    let n = cases.len();
    for c in cases {
        std::fs::write(&path, &c.bytes).unwrap();
        fails.run(&format!("study.toml: {}", c.what), || {
            for d in &dirs {
                let Some((f, _)) = typed(montecarlo::read_study(d))? else {
                    return Ok(());
                };
                if limits::check(&f.scenario.engagement_work(), false).is_err() {
                    return Ok(());
                }
            }
            if let Some((r, _)) = typed(montecarlo::merge_dirs(&dirs))? {
                finite("merged table", &montecarlo::summary_table(&r))?;
                finite("merged summary.csv", &r.summary_csv())?;
            }
            Ok(())
        });
    }
    fails.assert_none("merge_inputs_never_panic", n, t0);
}

/// `merge`'s inputs for a line-array study: a shard's `study.toml` mutated, merged with the
/// other shard as `merge` does (the limit check first): a typed error or finite outputs.
#[test]
fn line_array_merge_inputs_never_panic() {
    use towed_tma::montecarlo::cones::{self, ConeStudySpec};
    let t0 = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let mut fails = Failures::default();
    let dir = tempfile::tempdir().unwrap();
    let sc = Scenario::from_path(Path::new("scenarios/paper-line-array.toml")).unwrap();
    let e = Engagement::from_scenario(&sc).unwrap();
    let mut dirs = Vec::new();
    for (k, runs) in [0..2u64, 2..4].into_iter().enumerate() {
        let spec = ConeStudySpec {
            seed: 1,
            runs,
            filters: vec!["ekf".into()],
            models: vec![ArrayPoseModel::Cable, ArrayPoseModel::Ship],
        };
        let s = cones::run_cone_study(&e, &spec).unwrap();
        let d = dir.path().join(format!("shard{k}"));
        cones::write_cone_outputs(&d, &s, &sc).unwrap();
        dirs.push(d);
    }
    let path = dirs[0].join("study.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut cases = sample(toml_cases(&text), 300, &mut rng);
    cases.extend(byte_cases(text.as_bytes(), 20, &mut rng));
    let n = cases.len();
    for c in cases {
        std::fs::write(&path, &c.bytes).unwrap();
        fails.run(&format!("study.toml: {}", c.what), || {
            for d in &dirs {
                let Some((f, _)) = typed(cones::read_cone_study(d))? else {
                    return Ok(());
                };
                if limits::check(&f.scenario.engagement_work(), false).is_err() {
                    return Ok(());
                }
            }
            if let Some((s, _)) = typed(cones::merge_cone_dirs(&dirs))? {
                finite("merged table", &cones::cone_summary_table(&s))?;
                finite("merged summary.csv", &cones::cone_study_summary_csv(&s))?;
                finite("merged p_true", &cones::cone_p_true_csv(&s))?;
            }
            Ok(())
        });
    }
    fails.assert_none("line_array_merge_inputs_never_panic", n, t0);
}

// Regression tests: the failing cases the harness found, shrunk and named.

/// Found by `csv_readers_never_panic` (bearings+sensor.csv, a sensor_x_m of 1e308): the
/// ranges from the recorded sensor overflowed to `inf` in `track`'s output. Positions are
/// now bounded (1e8 m) when the file is read.
#[test]
fn regression_a_recorded_sensor_at_1e308_m_is_refused() {
    let text = "t_s,bearing_deg,sensor_x_m,sensor_y_m\n0,10,0,0\n60,11,1e308,0\n";
    let e = RecordedBearings::parse(text, "b.csv").unwrap_err();
    assert!(e.is_input() && e.to_string().contains("sensor_x_m"), "{e}");
}

/// Found by `csv_readers_never_panic` (bearings+nav.csv, a ship_y_m of 1e20): the cable
/// integration behind a ship that jumps 1e20 m in a minute crawled on for minutes. A
/// recorded track implying more than 100 m/s is now refused when it is read, in `track`'s
/// navigation columns and in a scenario's `[ship] track_file` alike.
#[test]
fn regression_a_ship_fix_1e20_m_away_is_refused() {
    let text = "t_s,bearing_deg,ship_x_m,ship_y_m\n0,10,0,0\n60,11,0,1e20\n120,12,0,300\n";
    assert!(
        RecordedBearings::parse(text, "b.csv").is_err(),
        "beyond 1e8 m"
    );
    // Within the position bound, the jump is still refused, by the implied speed.
    let text = "t_s,bearing_deg,ship_x_m,ship_y_m\n0,10,0,0\n60,11,0,5e7\n120,12,0,300\n";
    let input = RecordedBearings::parse(text, "b.csv").unwrap();
    let sc = Scenario::paper();
    let e = Engagement::from_scenario(&sc).unwrap();
    let r = recorded::track_recorded(
        &sc,
        &input,
        e.builtin("ekf").unwrap(),
        SensorChoice::Model(SensorModel::Cable),
        PriorPins::default(),
    );
    assert!(is_input(r.map(|_| ())));
    let nav = "t_s,x_m,y_m\n0,0,0\n60,0,1e20\n";
    let e = towed_tma::ship::NavTrack::from_csv_str(nav, "nav.csv", 0.0).unwrap_err();
    assert!(e.to_string().contains("imply a speed"), "{e}");
}

/// Found by `scenario_mutations_never_panic` (hull-benchmark.toml, `ship.speed_kn = 1e9`):
/// the cable integration behind a ship at 5e8 m/s crawled on for minutes. Speeds beyond
/// 194 kn (100 m/s) are now refused when the scenario is loaded.
#[test]
fn regression_a_ship_speed_of_1e9_kn_is_refused() {
    let text = PAPER_TOML.replacen("speed_kn = 5.0", "speed_kn = 1e9", 1);
    assert_ne!(text, PAPER_TOML);
    let e = Scenario::from_toml_str(&text, "s.toml").unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("ship.speed_kn"),
        "{e}"
    );
}

/// Found by `scenario_mutations_never_panic` (hull-benchmark.toml,
/// `cable.sections[1].length_m = 1e9`): the explicit integrator's stable step falls as the
/// square root of the tension, which grows with the towed length, so a 1e9-m array made
/// 1800 s take 2.7 million steps (minutes, planar and 3-D alike). A towed system longer than
/// 100 km in all is now refused when the scenario is loaded, naming the section, the limit
/// and the unit slip.
#[test]
fn regression_a_1e9_m_array_is_refused() {
    let text = std::fs::read_to_string("scenarios/hull-benchmark.toml").unwrap();
    let bad = text.replacen("length_m = 273.9", "length_m = 1e9", 1);
    assert_ne!(bad, text);
    let e = Scenario::from_toml_str(&bad, "s.toml").unwrap_err();
    let m = e.to_string();
    assert!(e.is_input(), "{m}");
    for needle in ["sections[1].length_m", "100000 m", "millimetres"] {
        assert!(m.contains(needle), "{needle}: {m}");
    }
    // 100 km in all is allowed.
    let ok = text.replacen("length_m = 273.9", "length_m = 99277.0", 1);
    assert!(Scenario::from_toml_str(&ok, "s.toml").is_ok());
}

/// Found by `scenario_mutations_never_panic` (the embedded scenario, `cdn = 1e9`, `ca =
/// 0x7fffffffffffffff`; `cdt = 1e9` likewise): 5 to 26 s a case, minutes for `mc`. Drag
/// coefficients beyond 10 (`cdn`) and 1 (`cdt`) and added mass beyond 10 are refused when
/// the scenario is loaded. What stays loadable but stiff is caught by the work estimate:
/// 100000 links of 7 mm in the tow cable carry transverse waves needing steps of 1e-3 s in
/// an explicit method, so the estimate (with the stable step) is beyond the limit and names
/// the implicit method, which has no such bound.
#[test]
fn regression_a_stiff_chain_is_refused() {
    let text = std::fs::read_to_string("scenarios/hull-benchmark.toml").unwrap();
    for (from, to, field) in [
        ("cdt = 0.009", "cdt = 1e9", "sections[1].cdt"),
        ("cdn = 2.0", "cdn = 1e9", "sections[0].cdn"),
        ("ca = 1.0", "ca = 0x7fffffffffffffff", "sections[0].ca"),
    ] {
        let bad = text.replacen(from, to, 1);
        assert_ne!(bad, text);
        let e = Scenario::from_toml_str(&bad, "s.toml").unwrap_err();
        assert!(e.is_input() && e.to_string().contains(field), "{e}");
    }
    let fine = text.replacen("links = 20", "links = 100000", 1);
    let sc = Scenario::from_toml_str(&fine, "s.toml").unwrap();
    let e = limits::check(&sc.simulate_work(true, false), false).unwrap_err();
    let m = e.to_string();
    assert!(e.is_input(), "{m}");
    for needle in [
        "stable step of an explicit method",
        "'tow cable'",
        "implicit",
    ] {
        assert!(m.contains(needle), "{needle}: {m}");
    }
    assert!(limits::check(&sc.engagement_work(), false).is_err());
    let implicit = fine.replacen("method = \"adaptive\"", "method = \"implicit\"", 1);
    let sc = Scenario::from_toml_str(&implicit, "s.toml").unwrap();
    assert!(limits::check(&sc.simulate_work(true, false), false).is_ok());
    // The shipped scenario's estimate is not changed by it (its stable step is above 1 s).
    let sc = Scenario::from_toml_str(&text, "s.toml").unwrap();
    let w = sc.simulate_work(true, false);
    assert!(w[1].how.contains("/ 1 s per step"), "{}", w[1].how);
}

/// Found by `scenario_mutations_never_panic` (every shipped scenario, `ship.x_m = 1e308` or
/// `ship.y_m = -1e308`): `simulate`'s array CG (the mean of the nodes) overflowed to `inf`.
/// Start positions beyond 1e8 m are now refused when the scenario is loaded.
#[test]
fn regression_a_ship_start_at_1e308_m_is_refused() {
    for (from, to, field) in [
        ("x_m = 0.0", "x_m = 1e308", "ship.x_m"),
        ("y_m = 0.0", "y_m = -1e308", "ship.y_m"),
        ("x_m = 4928.6", "x_m = 1e308", "target.x_m"),
    ] {
        let text = PAPER_TOML.replacen(from, to, 1);
        assert_ne!(text, PAPER_TOML);
        let e = Scenario::from_toml_str(&text, "s.toml").unwrap_err();
        assert!(e.is_input() && e.to_string().contains(field), "{e}");
    }
}
