//! `--particles N` on `mc`, `track`, `plot` and `plan`, and `track --seed/--run` for the
//! trackers that draw random numbers.

use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_towed-tma"))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Run 0 of seed 1 as `measure` writes it.
fn bearings(dir: &std::path::Path) -> std::path::PathBuf {
    let o = bin()
        .args(["measure", "--seed", "1", "--run", "0"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let p = dir.join("run0.csv");
    std::fs::write(&p, &o.stdout).unwrap();
    p
}

fn track(file: &std::path::Path, extra: &[&str]) -> Output {
    bin()
        .arg("track")
        .arg("--bearings")
        .arg(file)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn track_says_which_stream_a_random_tracker_used_and_honours_seed_and_run() {
    let dir = tempfile::tempdir().unwrap();
    let f = bearings(dir.path());
    let base = ["--filter", "pf", "--particles", "256"];
    let d = track(&f, &base);
    assert!(d.status.success(), "{}", stderr(&d));
    assert!(
        stderr(&d)
            .contains("pf drew its random numbers from the stream of seed 0, run 0 (the default"),
        "{}",
        stderr(&d)
    );
    let chosen = [&base[..], &["--seed", "1", "--run", "7"]].concat();
    let a = track(&f, &chosen);
    let b = track(&f, &chosen);
    assert!(a.status.success(), "{}", stderr(&a));
    assert!(
        stderr(&a).contains("from the stream of seed 1, run 7"),
        "{}",
        stderr(&a)
    );
    assert!(!stderr(&a).contains("the default"));
    assert_eq!(
        a.stdout, b.stdout,
        "the same stream gives the same estimates"
    );
    assert_ne!(a.stdout, d.stdout, "another stream gives other estimates");
    // The default stream is seed 0, run 0, stated or not.
    let z = track(&f, &[&base[..], &["--seed", "0", "--run", "0"]].concat());
    assert_eq!(z.stdout, d.stdout);
    // A deterministic tracker says the flags do nothing, and is unchanged by them.
    let e0 = track(&f, &["--filter", "ekf"]);
    let e1 = track(&f, &["--filter", "ekf", "--seed", "5"]);
    assert_eq!(e0.stdout, e1.stdout);
    assert!(
        stderr(&e1).contains("--seed and --run have no effect: ekf draws no random numbers"),
        "{}",
        stderr(&e1)
    );
    assert!(!stderr(&e0).contains("random numbers"), "{}", stderr(&e0));
}

#[test]
fn particles_changes_the_particle_filter_and_only_it() {
    let dir = tempfile::tempdir().unwrap();
    let f = bearings(dir.path());
    let a = track(&f, &["--filter", "pf", "--particles", "64"]);
    let b = track(&f, &["--filter", "pf", "--particles", "128"]);
    assert!(a.status.success() && b.status.success());
    assert_ne!(a.stdout, b.stdout);
    let note = track(&f, &["--filter", "ukf", "--particles", "64"]);
    assert!(note.status.success());
    assert!(
        stderr(&note).contains("track: --particles 64 has no effect: pf is not among the trackers"),
        "{}",
        stderr(&note)
    );
    let mc = |n: &str| {
        let out = dir.path().join(format!("mc-{n}"));
        bin()
            .args([
                "mc",
                "--quiet",
                "--runs",
                "3",
                "--filters",
                "ukf,pf",
                "--sensors",
                "cable",
            ])
            .args(["--particles", n, "--out"])
            .arg(&out)
            .output()
            .unwrap()
    };
    let (m1, m2) = (mc("64"), mc("512"));
    assert!(m1.status.success(), "{}", stderr(&m1));
    let rows = |o: &Output, f: &str| {
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .filter(|l| l.starts_with(f))
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    assert_eq!(
        rows(&m1, "ukf "),
        rows(&m2, "ukf "),
        "other trackers unchanged"
    );
    assert_ne!(rows(&m1, "pf "), rows(&m2, "pf "));
    assert!(!rows(&m1, "pf ").is_empty());
}

#[test]
fn a_bad_particle_count_is_refused_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let f = bearings(dir.path());
    let file = f.to_str().unwrap();
    let commands: [&[&str]; 4] = [
        &["mc", "--runs", "1", "--filters", "pf"],
        &["track", "--bearings", file, "--filter", "pf"],
        &["plot", "engagement", "--filter", "pf"],
        &["plan", "--filter", "pf"],
    ];
    for cmd in commands {
        for (bad, said) in [
            (
                "8",
                "8 particles are too few: the particle filter needs at least 16",
            ),
            ("0", "0 particles are too few"),
            ("-5", "is not a positive integer"),
            ("1e4", "'1e4' is not a positive integer"),
            ("many", "'many' is not a positive integer"),
        ] {
            let o = bin()
                .current_dir(dir.path())
                .args(cmd)
                .args([&format!("--particles={bad}")])
                .output()
                .unwrap();
            assert_eq!(o.status.code(), Some(2), "{cmd:?} --particles {bad}");
            assert!(stderr(&o).contains(said), "{cmd:?} {bad}: {}", stderr(&o));
            assert!(stderr(&o).contains("--particles"), "{}", stderr(&o));
        }
    }
}
