//! Line-array studies sharded and merged: `mc --shard I/K` on a line-array scenario writes
//! a shard directory, and `merge` of its shards writes byte for byte what the unsharded
//! study writes (every file, and the same table), for any thread count; merges of shards
//! that do not belong together are refused with an error naming the file and the field,
//! exit 2, nothing written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_towed-tma"))
}

fn scenario(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
        .display()
        .to_string()
}

/// A small line-array study: 15 runs of seed 4, two trackers, three array-pose models on
/// `paper-line-array.toml`, each default replaced by the same flag in `extra`.
fn mc(extra: &[&str], out: &Path) -> Output {
    let sc = scenario("paper-line-array.toml");
    let defaults = [
        ("--scenario", sc.as_str()),
        ("--runs", "15"),
        ("--seed", "4"),
        ("--filters", "ekf,rpukf"),
        ("--sensors", "cable,wake,ship"),
    ];
    let mut args = vec!["mc", "--quiet"];
    for (flag, value) in defaults {
        if !extra.contains(&flag) {
            args.extend([flag, value]);
        }
    }
    args.extend(extra);
    let o = bin().args(&args).arg("--out").arg(out).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn merge(dirs: &[PathBuf], out: &Path) -> Output {
    bin()
        .arg("merge")
        .args(dirs)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// Every file of directory `a`, by name, with its bytes.
fn files(a: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(a)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn shards_merged_equal_the_unsharded_study_for_any_thread_count() {
    let d = tempfile::tempdir().unwrap();
    let p = |n: &str| d.path().join(n);
    let t1 = mc(&["--threads", "1"], &p("t1"));
    let t2 = mc(&["--threads", "2"], &p("t2"));
    let whole = files(&p("t1"));
    let names: Vec<&str> = whole.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "line_array_p_true.csv",
            "line_array_summary.csv",
            "study.toml",
            "summary.csv"
        ]
    );
    assert_eq!(whole, files(&p("t2")), "threads");
    assert_eq!(t1.stdout, t2.stdout);
    for (i, threads) in [(1, "2"), (2, "1"), (3, "2")] {
        mc(
            &["--shard", &format!("{i}/3"), "--threads", threads],
            &p(&format!("s{i}")),
        );
    }
    // A shard is a study of its own runs: its files differ from the whole's.
    assert_ne!(files(&p("s1")), whole);
    let shard = std::fs::read_to_string(p("s2").join("study.toml")).unwrap();
    assert!(
        shard.contains("study = \"line-array\"")
            && shard.contains("run_start = 5")
            && shard.contains("run_end = 10"),
        "{shard}"
    );
    let m = merge(&[p("s3"), p("s1"), p("s2")], &p("merged"));
    assert!(m.status.success(), "{}", String::from_utf8_lossy(&m.stderr));
    let merged = files(&p("merged"));
    for (a, b) in whole.iter().zip(&merged) {
        assert!(a == b, "{} differs from the unsharded study's", a.0);
    }
    assert_eq!(whole.len(), merged.len());
    assert_eq!(m.stdout, t1.stdout, "the table");
    assert!(String::from_utf8_lossy(&m.stdout).contains("paired rpukf"));
    // A merged study merges again (with nothing else): the same files.
    let again = merge(&[p("merged")], &p("again"));
    assert!(again.status.success());
    assert_eq!(files(&p("again")), whole);
}

/// The refusal of `merge dirs`: exit 2, the error naming `file` and `field`, no output.
fn refused(dirs: &[PathBuf], out: &Path, file: &Path, field: &str) {
    let o = merge(dirs, out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{dirs:?}: {err}");
    let file = file.join("study.toml").display().to_string();
    assert!(
        err.contains(&format!("{file}: {field}")),
        "{dirs:?}: no '{file}: {field}' in {err}"
    );
    assert!(!out.exists(), "nothing written");
}

#[test]
fn merges_of_shards_that_do_not_belong_together_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let p = |n: &str| d.path().join(n);
    for i in 1..=3 {
        mc(&["--shard", &format!("{i}/3")], &p(&format!("s{i}")));
    }
    mc(&["--shard", "2/3", "--seed", "5"], &p("seed"));
    mc(&["--shard", "2/3", "--sensors", "cable,wake"], &p("models"));
    mc(&["--shard", "2/3", "--filters", "ekf,ukf"], &p("filters"));
    mc(
        &[
            "--shard",
            "2/3",
            "--scenario",
            &scenario("hull-line-array.toml"),
        ],
        &p("scenario"),
    );
    let bearing = bin()
        .args(["mc", "--runs", "15", "--shard", "2/3", "--quiet", "--out"])
        .arg(p("bearing"))
        .output()
        .unwrap();
    assert!(bearing.status.success());
    let out = p("out");
    let (s1, s2, s3) = (p("s1"), p("s2"), p("s3"));
    refused(
        &[s1.clone(), p("bearing"), s3.clone()],
        &out,
        &p("bearing"),
        "study",
    );
    refused(&[p("bearing"), s1.clone()], &out, &s1, "study");
    refused(
        &[s1.clone(), p("seed"), s3.clone()],
        &out,
        &p("seed"),
        "seed",
    );
    let list = "filter/model list";
    refused(
        &[s1.clone(), p("models"), s3.clone()],
        &out,
        &p("models"),
        list,
    );
    refused(
        &[s1.clone(), p("filters"), s3.clone()],
        &out,
        &p("filters"),
        list,
    );
    refused(
        &[s1.clone(), p("scenario"), s3.clone()],
        &out,
        &p("scenario"),
        "scenario",
    );
    // Missing and overlapping runs.
    refused(&[s1.clone(), s3.clone()], &out, &s3, "run_start");
    refused(
        &[s1.clone(), s2.clone(), s2.clone(), s3.clone()],
        &out,
        &s2,
        "run_start",
    );
    // Sums that do not add up (a count edited by hand).
    let t = std::fs::read_to_string(s2.join("study.toml")).unwrap();
    let i = t.find("ran = ").unwrap();
    let j = i + t[i..].find('\n').unwrap();
    let edited = format!("{}ran = 1{}", &t[..i], &t[j..]);
    std::fs::create_dir_all(p("edited")).unwrap();
    std::fs::write(p("edited").join("study.toml"), edited).unwrap();
    refused(
        &[s1.clone(), p("edited"), s3.clone()],
        &out,
        &p("edited"),
        "sums.pairs[0].runs",
    );
    // A negative sum of squares (its RMSE would be the root of a negative number).
    let i = t.find("final_sq = \"").unwrap() + "final_sq = \"".len();
    let edited = format!("{}-{}", &t[..i], &t[i..]);
    std::fs::write(p("edited").join("study.toml"), edited).unwrap();
    refused(
        &[s1.clone(), p("edited"), s3.clone()],
        &out,
        &p("edited"),
        "sums.pairs[0].sums",
    );
    // A line-array shard is not a bearing study for the bearing readers either.
    let e = towed_tma::montecarlo::read_study(&s1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("study") && e.contains("line-array"), "{e}");
    // And the shards themselves merge.
    let ok = merge(&[s1, s2, s3], &out);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
}
