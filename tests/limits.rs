//! Limits with reasons (issue 16): absurd sizes are refused at once (exit 2) with a message
//! stating the estimate, the limit, the likely unit slip and the flag that lifts it; with
//! `--allow-large` the command starts and shows its progress. The four named cases:
//! `[simulation] duration_s = 99999999999`, an output interval of 1e-9 s,
//! `mc --runs 1000000000000` and 10^9 particles.
//!
//! The runs with the flag are stopped early: the child gets a 4 GB address-space limit (so a
//! size that cannot be held is the typed out-of-memory error, exit 1, never the allocator's
//! abort, exit 134, and never a shared machine's memory), the months-long study is killed
//! once its first progress line is read, and the months-long `simulate` once its rows are
//! seen going to its temporary file in small memory (it holds neither its output times nor
//! its rows).

#![cfg(unix)]

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use towed_tma::scenario::PAPER_TOML;

mod limited;
use limited::bin;

/// The paper scenario with `from` replaced by `to` (or `to` appended when `from` is empty),
/// written as `name` in `dir`.
fn scenario(dir: &Path, name: &str, from: &str, to: &str) -> String {
    let text = if from.is_empty() {
        format!("{PAPER_TOML}\n{to}\n")
    } else {
        assert!(PAPER_TOML.contains(from), "{from}");
        PAPER_TOML.replacen(from, to, 1)
    };
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// Runs to the end within `limit`; (exit code, stderr, elapsed).
fn run(dir: &Path, args: &[&str], limit: Duration) -> (i32, String, Duration) {
    let t0 = Instant::now();
    let mut child = bin()
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    let status = child.wait().unwrap();
    let dt = t0.elapsed();
    assert!(dt < limit, "{args:?} took {dt:?}: {err}");
    (status.code().unwrap_or(-1), err, dt)
}

#[track_caller]
fn assert_refused(dir: &Path, args: &[&str], needles: &[&str]) {
    let (code, err, dt) = run(dir, args, Duration::from_secs(10));
    assert_eq!(code, 2, "{args:?}: {err}");
    for n in needles
        .iter()
        .chain(&["--allow-large", "beyond the limit of"])
    {
        assert!(err.contains(n), "{args:?}: no {n:?} in {err}");
    }
    assert!(dt < Duration::from_secs(5), "not at once: {dt:?}");
}

#[test]
fn a_duration_of_1e11_s_is_refused_and_with_the_flag_starts() {
    let d = tempfile::tempdir().unwrap();
    let sc = scenario(
        d.path(),
        "dur.toml",
        "duration_s = 1800.0",
        "duration_s = 99999999999",
    );
    assert_refused(
        d.path(),
        &["simulate", "--scenario", &sc, "--out", "o.csv"],
        &[
            "1.000e10 rows",
            "duration_s",
            "milliseconds",
            "limit of 1e8",
        ],
    );
    assert_refused(
        d.path(),
        &["simulate", "--duration", "1e11", "--out", "o.csv"],
        &["--duration", "milliseconds"],
    );
    let args = [
        "simulate",
        "--scenario",
        &sc,
        "--out",
        "o.csv",
        "--allow-large",
    ];
    let seen = streams_in_small_memory(d.path(), &args);
    assert!(
        seen.iter()
            .any(|l| l.contains("running it anyway (--allow-large)")),
        "{seen:?}"
    );
}

/// `simulate` allowed past its limit (`args`, with `--out o.csv`) starts at once, shows its
/// progress and writes its rows as it goes: the output times are produced one at a time and
/// the rows go to the temporary file, so after some seconds its resident memory is still
/// small (the 1e10 output times alone would be 80 GB, beyond the 4 GB the test allows), the
/// temporary file grows and `o.csv` does not exist (the output is whole or not at all).
/// Stopped then; returns its standard error's lines.
fn streams_in_small_memory(dir: &Path, args: &[&str]) -> Vec<String> {
    let mut child = bin()
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut seen = Vec::new();
    while let Some(Ok(l)) = lines.next() {
        seen.push(l.clone());
        if l.starts_with("simulate: progress 0/") {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(30), "{seen:?}");
    }
    assert!(
        seen.iter().any(|l| l.starts_with("simulate: progress 0/")),
        "no progress: {seen:?}"
    );
    let tmp = dir.join(format!(".o.csv.{}.tmp", child.id()));
    let size = |p: &Path| std::fs::metadata(p).map_or(0, |m| m.len());
    let mut grew = false;
    let mut last = 0;
    for _ in 0..30 {
        std::thread::sleep(Duration::from_millis(200));
        let now = size(&tmp);
        grew |= now > last && last > 0;
        last = now;
        if grew && t0.elapsed() > Duration::from_secs(3) {
            break;
        }
    }
    let rss_kb = std::fs::read_to_string(format!("/proc/{}/status", child.id()))
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        });
    let running = child.try_wait().unwrap().is_none();
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(running, "it stopped: {seen:?}");
    assert!(grew, "the rows did not go to {} as it ran", tmp.display());
    assert!(
        !dir.join("o.csv").exists(),
        "a partial output under the final name"
    );
    if let Some(kb) = rss_kb {
        // The embedded scenario's whole run needs about 10 MB; the times alone would be 80 GB.
        assert!(kb < 200_000, "resident memory {kb} kB");
    }
    let _ = std::fs::remove_file(&tmp);
    seen
}

#[test]
fn an_output_interval_of_1e_9_s_is_refused_and_with_the_flag_starts() {
    let d = tempfile::tempdir().unwrap();
    let sc = scenario(d.path(), "every.toml", "every_s = 10.0", "every_s = 1e-9");
    assert_refused(
        d.path(),
        &["simulate", "--scenario", &sc],
        &["1.800e12 rows", "every_s", "another unit than seconds"],
    );
    assert_refused(d.path(), &["simulate", "--every", "1e-9"], &["--every"]);
    streams_in_small_memory(
        d.path(),
        &[
            "simulate",
            "--scenario",
            &sc,
            "--allow-large",
            "--out",
            "o.csv",
        ],
    );
}

#[test]
fn a_trillion_runs_are_refused_and_with_the_flag_start_and_show_progress() {
    let d = tempfile::tempdir().unwrap();
    assert_refused(
        d.path(),
        &["mc", "--runs", "1000000000000", "--out", "m"],
        &["2.700e14 filter updates", "--runs", "limit of 1e10"],
    );
    assert!(
        !d.path().join("m").exists(),
        "the refusal touched the output directory"
    );
    // With the flag: the study starts; its first progress line is read, then it is stopped.
    let mut child = bin()
        .args([
            "mc",
            "--runs",
            "1000000000000",
            "--out",
            "m",
            "--allow-large",
        ])
        .args(["--threads", "1"])
        .current_dir(d.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut seen = Vec::new();
    while let Some(Ok(l)) = lines.next() {
        seen.push(l.clone());
        if l.starts_with("mc: progress 0/1000000000000 runs") {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(30), "{seen:?}");
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        seen.iter().any(|l| l.contains("running it anyway"))
            && seen.iter().any(|l| l.starts_with("mc: progress")),
        "{seen:?}"
    );
}

#[test]
fn a_billion_particles_are_refused_and_with_the_flag_start() {
    let d = tempfile::tempdir().unwrap();
    let sc = scenario(
        d.path(),
        "pf.toml",
        "",
        "[tracker.pf]\nparticles = 1000000000",
    );
    let mc = [
        "mc",
        "--scenario",
        &sc,
        "--filters",
        "pf",
        "--runs",
        "1",
        "--out",
        "m",
    ];
    assert_refused(
        d.path(),
        &mc,
        &[
            "1.000e9 particles",
            "[tracker.pf] particles",
            "limit of 1e7",
        ],
    );
    std::fs::write(d.path().join("b.csv"), "t_s,bearing_deg\n0,10\n60,11\n").unwrap();
    let track = [
        "track",
        "--scenario",
        &sc,
        "--bearings",
        "b.csv",
        "--filter",
        "pf",
    ];
    assert_refused(d.path(), &track, &["particles"]);
    // With the flag it starts; the particles cannot be held in the 4 GB the test allows, so
    // the filter fails with a typed error, which the study counts as a lost track.
    let mut args = mc.to_vec();
    args.extend(["--allow-large", "--threads", "1"]);
    let (code, err, _) = run(d.path(), &args, Duration::from_secs(120));
    assert!(err.contains("mc: progress 0/1 runs"), "{err}");
    assert_eq!(code, 0, "{err}");
    let summary = std::fs::read_to_string(d.path().join("m/summary.csv")).unwrap();
    // Every row: 1 run, 1 lost, and it is the failed one (runs_failed = 1).
    assert!(
        summary
            .lines()
            .skip(1)
            .all(|l| l.contains(",1,1,100,") && l.contains(",1,fixed,")),
        "{summary}"
    );
}

#[test]
fn the_shipped_scenarios_are_far_within_every_limit() {
    use towed_tma::limits;
    use towed_tma::montecarlo::StudySpec;
    use towed_tma::scenario::Scenario;
    use towed_tma::sensor::SensorModel;
    let names = [
        "ekf", "ukf", "ckf", "rpekf", "rpukf", "gsckf", "mpekf", "pf", "map",
    ];
    let mut scenarios = vec![Scenario::paper()];
    for f in std::fs::read_dir("scenarios").unwrap() {
        scenarios.push(Scenario::from_path(&f.unwrap().path()).unwrap());
    }
    for sc in &scenarios {
        // The long-run check's study (100,000 runs of every tracker) and `simulate --nodes
        // --every 1` must pass with a margin of 10.
        let spec = StudySpec {
            seed: 1,
            runs: 0..100_000,
            filters: names.iter().map(|s| s.to_string()).collect(),
            sensors: vec![SensorModel::Ship, SensorModel::Wake, SensorModel::Cable],
            plan: true,
        };
        let mut sim = sc.clone();
        sim.simulation.every_s = 1.0;
        for e in spec.work(sc).iter().chain(&sim.simulate_work(true, true)) {
            assert!(e.value * 10.0 <= e.limit, "{}", e.describe());
        }
        assert!(limits::check(&spec.work(sc), false).is_ok());
        if sc.sensor_spec().is_ok_and(|s| s.is_line_array()) {
            let cones = towed_tma::montecarlo::cones::ConeStudySpec {
                seed: 1,
                runs: 0..100_000,
                filters: spec.filters.clone(),
                models: towed_tma::sensor::parse_array_models("ship,wake,cable,compass", "-")
                    .unwrap(),
            };
            for e in cones.work(sc) {
                assert!(e.value * 10.0 <= e.limit, "{}", e.describe());
            }
        }
    }
}

/// A line-array study is estimated like the bearing one (it used to start a trillion runs
/// and abort allocating their outputs, exit 134): refused at once, nothing written; its
/// memory is flat in the runs (exact sums), so no per-run records are estimated.
/// `--particles` applies to its particle filter too (it used to be ignored).
#[test]
fn a_line_array_study_of_a_trillion_runs_is_refused_and_its_particles_counted() {
    let d = tempfile::tempdir().unwrap();
    let sc = std::path::absolute("scenarios/paper-line-array.toml").unwrap();
    let sc = sc.to_str().unwrap();
    let mc = [
        "mc",
        "--scenario",
        sc,
        "--runs",
        "1000000000000",
        "--out",
        "m",
    ];
    assert_refused(
        d.path(),
        &mc,
        &["line-array study", "3.600e14 filter updates", "--runs"],
    );
    let (_, err, _) = run(d.path(), &mc, Duration::from_secs(30));
    assert!(!err.contains("per-run records"), "{err}");
    assert!(!d.path().join("m/summary.csv").exists());
    let pf = [
        "mc",
        "--scenario",
        sc,
        "--filters",
        "pf",
        "--runs",
        "1",
        "--particles",
        "1000000000",
        "--out",
        "p",
    ];
    assert_refused(d.path(), &pf, &["1.000e9 particles", "limit of 1e7"]);
}
