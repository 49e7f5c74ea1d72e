//! The cluster scripts of `tools/cluster/`: the Slurm array job's shard logic and the merge
//! job, run here by hand with the array variables set as Slurm would set them (no Slurm
//! needed), give byte for byte the files of the unsharded study; `submit.sh` submits the
//! array and a merge that depends on it (checked with a stand-in `sbatch` that records its
//! arguments).

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_towed-tma");

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn script(name: &str) -> PathBuf {
    root().join("tools/cluster").join(name)
}

/// The study's flags: small (24 runs of the hull benchmark, two trackers, two models) so
/// that the test takes about a second.
fn study_flags() -> Vec<String> {
    let sc = root().join("scenarios/hull-benchmark.toml");
    [
        "--runs",
        "24",
        "--seed",
        "20261215",
        "--filters",
        "ekf,ukf",
        "--sensors",
        "ship,cable",
        "--scenario",
        sc.to_str().unwrap(),
    ]
    .map(String::from)
    .to_vec()
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn array_tasks_then_merge_equal_the_unsharded_study() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("study");
    let k = 3;
    for task in 0..k {
        let st = Command::new("bash")
            .arg(script("mc-array.sbatch"))
            .args(study_flags())
            .env("SLURM_ARRAY_TASK_ID", task.to_string())
            .env("SLURM_ARRAY_TASK_COUNT", k.to_string())
            .env("SLURM_CPUS_PER_TASK", "1")
            .env("MC_OUT", &out)
            .env("TOWED_TMA", BIN)
            .status()
            .unwrap();
        assert!(st.success(), "array task {task}: {st}");
        assert!(
            out.join(format!("shard-{}-of-{k}/study.toml", task + 1))
                .is_file()
        );
    }
    let st = Command::new("bash")
        .arg(script("mc-merge.sbatch"))
        .env("MC_SHARDS", k.to_string())
        .env("MC_OUT", &out)
        .env("TOWED_TMA", BIN)
        .status()
        .unwrap();
    assert!(st.success(), "merge job: {st}");

    let whole = tmp.path().join("whole");
    let o = Command::new(BIN)
        .arg("mc")
        .args(study_flags())
        .args(["--threads", "2", "--quiet", "--out"])
        .arg(&whole)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["per_step.csv", "summary.csv", "study.toml"] {
        assert!(
            read(&out.join("merged").join(f)) == read(&whole.join(f)),
            "merged {f} differs from the unsharded study's"
        );
    }
    assert_eq!(read(&out.join("merged.table.txt")), o.stdout);
}

#[test]
fn array_script_refuses_to_run_outside_an_array() {
    let o = Command::new("bash")
        .arg(script("mc-array.sbatch"))
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT")
        .env("TOWED_TMA", BIN)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("SLURM_ARRAY_TASK_ID"));
}

#[test]
fn submit_makes_the_merge_depend_on_the_array() {
    let tmp = tempfile::tempdir().unwrap();
    let bin = tmp.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let log = tmp.path().join("sbatch.log");
    // A stand-in sbatch: records its arguments and MC_SHARDS, answers as --parsable does.
    let fake = format!(
        "#!/usr/bin/env bash\nn=$(wc -l < {log:?} 2>/dev/null || echo 0)\n\
         echo \"MC_SHARDS=${{MC_SHARDS:-}} $*\" >> {log:?}\necho \"$((4100 + n));cluster\"\n"
    );
    std::fs::write(bin.join("sbatch"), fake).unwrap();
    Command::new("chmod")
        .arg("+x")
        .arg(bin.join("sbatch"))
        .status()
        .unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    let o = Command::new("bash")
        .arg(script("submit.sh"))
        .args(["8", "--runs", "800", "--seed", "3"])
        .env("PATH", path)
        .env("MC_OUT", tmp.path().join("study"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "4100 4101");
    let calls = String::from_utf8(read(&log)).unwrap();
    let calls: Vec<&str> = calls.lines().collect();
    assert_eq!(calls.len(), 2, "{calls:?}");
    assert!(calls[0].contains("--parsable"), "{}", calls[0]);
    assert!(calls[0].contains("--array=0-7"), "{}", calls[0]);
    assert!(
        calls[0].ends_with("mc-array.sbatch --runs 800 --seed 3"),
        "{}",
        calls[0]
    );
    assert!(calls[1].starts_with("MC_SHARDS=8 "), "{}", calls[1]);
    assert!(
        calls[1].contains("--dependency=afterok:4100 "),
        "{}",
        calls[1]
    );
    assert!(calls[1].ends_with("mc-merge.sbatch"), "{}", calls[1]);
}
