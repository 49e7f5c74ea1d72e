//! What the fuzz harness's tests (`tests/fuzz_inputs.rs`) share: the [`Failures`]
//! collector (a panic, a complaint or a hang of a case is a failure, all listed at the
//! end), the checks of a case's outcome ([`finite`], [`typed`]), the shipped scenarios,
//! the mutation generators ([`mutate`]) and the in-process drivers of the commands
//! ([`drivers`]).

pub mod drivers;
pub mod mutate;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::Instant;

use towed_tma::scenario::{PAPER_TOML, Scenario};
use towed_tma::{Error, Result};

use mutate::non_finite_words;

/// A case running longer than this is a failure too: a hang. Only a hang: a case's work is
/// kept small by the library's work limits ([`towed_tma::limits`], checked before each
/// case as the commands do) and by the load-independent work check of
/// [`drivers::simulate_and_steady`] (the integrator's steps against the estimate), not by
/// the clock: on a loaded machine (2 cores shared by several builds, a load of 8) the
/// cases run four to five times slower than their CPU time, which could trip the former
/// 5-s guard on a case that is not slow.
pub const HANG_S: f64 = 120.0;

/// The failures of one test: (case, what happened).
#[derive(Default)]
pub struct Failures(Vec<(String, String)>);

impl Failures {
    /// Runs `f` on a case, recording a panic or a returned complaint.
    pub fn run(&mut self, what: &str, f: impl FnOnce() -> std::result::Result<(), String>) {
        if std::env::var_os("FUZZ_VERBOSE").is_some() {
            eprintln!("case {what}");
        }
        let t0 = Instant::now();
        let r = catch_unwind(AssertUnwindSafe(f));
        let dt = t0.elapsed().as_secs_f64();
        if std::env::var_os("FUZZ_VERBOSE").is_some() && dt > 0.2 {
            eprintln!("took {dt:.2} s: {what}");
        }
        if dt > HANG_S {
            self.0.push((what.to_string(), format!("hung: {dt:.1} s")));
        }
        match r {
            Ok(Ok(())) => {}
            Ok(Err(m)) => self.0.push((what.to_string(), m)),
            Err(p) => {
                let m = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                self.0.push((what.to_string(), format!("PANIC: {m}")));
            }
        }
    }

    #[track_caller]
    pub fn assert_none(&self, test: &str, cases: usize, t0: Instant) {
        eprintln!(
            "{test}: {cases} cases in {:.2} s",
            t0.elapsed().as_secs_f64()
        );
        let list: Vec<String> = self.0.iter().map(|(w, m)| format!("  {w}: {m}")).collect();
        assert!(
            self.0.is_empty(),
            "{} failing cases:\n{}",
            list.len(),
            list.join("\n")
        );
    }
}

/// An output text must hold no NaN or infinity.
pub fn finite(what: &str, text: &str) -> std::result::Result<(), String> {
    let bad = non_finite_words(text);
    if bad.is_empty() {
        Ok(())
    } else {
        Err(format!("{what} holds {bad:?}"))
    }
}

/// A library error is fine (a typed error); its message must name something.
pub fn typed<T>(r: Result<T>) -> std::result::Result<Option<T>, String> {
    match r {
        Ok(v) => Ok(Some(v)),
        Err(e) if e.to_string().trim().is_empty() => Err(format!("empty message: {e:?}")),
        Err(_) => Ok(None),
    }
}

/// The shipped scenarios: (name, text), the embedded default first.
pub fn shipped() -> Vec<(String, String)> {
    let mut v = vec![("embedded".to_string(), PAPER_TOML.to_string())];
    let mut files: Vec<PathBuf> = std::fs::read_dir("scenarios")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    for f in files {
        v.push((
            f.display().to_string(),
            std::fs::read_to_string(&f).unwrap(),
        ));
    }
    v
}

/// Loads scenario bytes the way `--scenario FILE` does (a file in `dir`).
pub fn load(dir: &Path, bytes: &[u8]) -> Result<Scenario> {
    let p = dir.join("fuzz.toml");
    std::fs::write(&p, bytes).unwrap();
    Scenario::from_path(&p)
}

/// Whether a result is an input error (exit code 2).
pub fn is_input(r: Result<()>) -> bool {
    matches!(r, Err(e) if Error::is_input(&e))
}
