//! Issue 16, the commands beside `simulate` and `mc`: `measure`, `plan`, `plot engagement`
//! and `track` show their progress (by stages: the engagement's cable integration, the run,
//! the tracker, the plan) when their estimated work is long, `--quiet` hides it, and the
//! progress never touches standard output; input files read whole (`track`'s bearings and
//! cones, `plot study`'s CSVs) are refused at once beyond their size limit, naming the
//! limit and the flag.

#![cfg(unix)]

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use towed_tma::scenario::PAPER_TOML;

mod limited;
use limited::bin;

/// (exit code, stdout, stderr) of `args` run in `dir`.
fn run(dir: &Path, args: &[&str]) -> (i32, Vec<u8>, String) {
    let o = bin().args(args).current_dir(dir).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        o.stdout,
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The standard output of every command with a stage progress is the same byte for byte
/// with and without `--quiet` (the progress goes to standard error only), and so is its
/// standard error here (not a terminal, a job within its limits: no progress lines).
#[test]
fn quiet_changes_no_output() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    let (code, csv, _) = run(p, &["measure", "--seed", "3"]);
    assert_eq!(code, 0);
    std::fs::write(p.join("b.csv"), &csv).unwrap();
    let commands: [&[&str]; 4] = [
        &["measure", "--seed", "3"],
        &["track", "--bearings", "b.csv", "--filter", "ekf"],
        &["plan", "--at", "12", "--filter", "ekf"],
        &["plot", "engagement", "--out", "e.svg"],
    ];
    for args in commands {
        let (c1, out1, err1) = run(p, args);
        let svg1 = std::fs::read(p.join("e.svg")).ok();
        let mut quiet = args.to_vec();
        quiet.push("--quiet");
        let (c2, out2, err2) = run(p, &quiet);
        let svg2 = std::fs::read(p.join("e.svg")).ok();
        assert_eq!((c1, c2), (0, 0), "{args:?}: {err1}");
        assert!(
            out1 == out2,
            "{args:?}: standard output differs with --quiet"
        );
        assert_eq!(err1, err2, "{args:?}");
        assert_eq!(svg1, svg2, "{args:?}");
        assert!(!err1.contains("stage"), "{args:?}: {err1}");
    }
}

/// A `measure` allowed past its limit (a million samples, hours apart: 1e10 s of cable
/// integration) says so and shows its stages at once (plain lines: standard error is not
/// a terminal); it is stopped after the first.
#[test]
fn a_measure_allowed_past_its_limit_shows_its_stages() {
    let d = tempfile::tempdir().unwrap();
    let text = PAPER_TOML
        .replacen("samples = 30", "samples = 1000000", 1)
        .replacen("interval_s = 60.0", "interval_s = 10000.0", 1);
    assert_ne!(text, PAPER_TOML);
    std::fs::write(d.path().join("s.toml"), text).unwrap();
    let (code, _, err) = run(d.path(), &["measure", "--scenario", "s.toml"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--allow-large") && err.contains("beyond the limit"),
        "{err}"
    );
    let mut child = bin()
        .args(["measure", "--scenario", "s.toml", "--allow-large"])
        .current_dir(d.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let mut seen = Vec::new();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    while let Some(Ok(l)) = lines.next() {
        seen.push(l.clone());
        if l.starts_with("measure: stage 1/3 (the engagement") {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(30), "{seen:?}");
    }
    let _ = child.kill();
    child.wait().unwrap();
    assert!(
        seen.iter().any(|l| l.contains("running it anyway"))
            && seen.iter().any(|l| l.starts_with("measure: stage 1/3")),
        "{seen:?}"
    );
}

/// A file of `len` bytes (sparse: no disk used) at `path`.
fn sparse(path: &Path, len: u64) {
    let f = std::fs::File::create(path).unwrap();
    f.set_len(len).unwrap();
}

/// A 2 GB bearings or cones file is refused at once, before it is read, naming its size,
/// the limit and the flag; so are a study's 2 GB CSVs for `plot study`.
#[test]
fn huge_input_files_are_refused_at_once() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    sparse(&p.join("big.csv"), 2_000_000_000);
    std::fs::create_dir(p.join("study")).unwrap();
    sparse(&p.join("study/per_step.csv"), 2_000_000_000);
    std::fs::write(p.join("study/summary.csv"), "x\n").unwrap();
    for args in [
        &["track", "--bearings", "big.csv"][..],
        &["track", "--cones", "big.csv"][..],
        &["plot", "study", "study"][..],
    ] {
        let t0 = Instant::now();
        let (code, _, err) = run(p, args);
        assert_eq!(code, 2, "{args:?}: {err}");
        for needle in [
            "2.000e9 bytes",
            "limit of 1e9",
            "--allow-large",
            "read whole into memory",
        ] {
            assert!(err.contains(needle), "{args:?}: no {needle:?} in {err}");
        }
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "{args:?}: not at once"
        );
    }
    // Within the limit the size is no obstacle: the file's own errors are reported.
    std::fs::write(p.join("small.csv"), "t_s,bearing_deg\n0,1e400\n").unwrap();
    let (code, _, err) = run(p, &["track", "--bearings", "small.csv"]);
    assert_eq!(code, 2, "{err}");
    assert!(!err.contains("limit of 1e9"), "{err}");
}

/// `steady` on a chain of 1.1 million links (eleven sections of 100,000: one section holds
/// at most that many) is refused at once, naming the links, the limit and the flag; with
/// the flag it starts.
#[test]
fn steady_on_a_million_links_is_refused_and_with_the_flag_starts() {
    let d = tempfile::tempdir().unwrap();
    let tow = "[[cable.sections]]\nname = \"tow cable\"\nlength_m = 723.0";
    assert!(PAPER_TOML.contains(tow));
    let piece = "[[cable.sections]]\nlength_m = 50.0\ndiameter_m = 0.041\n\
                 mass_per_length_kg_m = 2.33\ncdn = 2.0\ncdt = 0.015\nlinks = 100000\n\n";
    let text = PAPER_TOML
        .replacen(tow, &format!("{}{tow}", piece.repeat(10)), 1)
        .replacen("links = 20", "links = 100000", 1);
    std::fs::write(d.path().join("s.toml"), text).unwrap();
    let t0 = Instant::now();
    let (code, _, err) = run(d.path(), &["steady", "--scenario", "s.toml"]);
    assert_eq!(code, 2, "{err}");
    for needle in [
        "1.100e6 links",
        "limit of 1e6",
        "12 [[cable.sections]]",
        "--allow-large",
    ] {
        assert!(err.contains(needle), "no {needle:?} in {err}");
    }
    assert!(t0.elapsed() < Duration::from_secs(5), "not at once");
    let mut child = bin()
        .args(["steady", "--scenario", "s.toml", "--allow-large"])
        .current_dir(d.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stderr.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    let _ = child.kill();
    child.wait().unwrap();
    assert!(first.contains("running it anyway"), "{first}");
}
