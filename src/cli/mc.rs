//! `towed-tma mc`: a Monte Carlo study, its table on standard output and its files in a
//! directory.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use clap::Args;

use towed_tma::engagement::{Engagement, registry};
use towed_tma::montecarlo::{self, StudyReport, StudySpec};

use super::common::{ParticlesArg, ScenarioArg, bad_flag, note_wrote, tracker_list_help};

/// The flags of `mc`.
#[derive(Args, Debug)]
pub struct McArgs {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Number of runs of the whole study (>= 1).
    #[arg(long, default_value_t = 1000)]
    runs: u64,
    /// Study seed: run i draws from ChaCha8 keyed by the seed, stream i.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[arg(long, default_value = "ekf,ukf,gsckf", help = tracker_list_help("Filters, comma-separated", ""))]
    filters: String,
    /// Sensor-position models, comma-separated (ship, wake, cable).
    #[arg(long, default_value = "ship,wake,cable")]
    sensors: String,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Run only shard I of K (1-based): runs floor((I-1)N/K) .. floor(IN/K).
    #[arg(long, value_name = "I/K")]
    shard: Option<String>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "mc-out")]
    out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Closed loop: also run every pair with its tracker planning the manoeuvre at the
    /// scenario's [planner] decision time from its own estimate, and the ship flying the plan
    /// (extra rows marked `planned` in the table and the CSVs' `plan` column).
    #[arg(long)]
    plan: bool,
    #[command(flatten)]
    particles: ParticlesArg,
}

/// Parses `--shard I/K` into (I, K); the range check is the library's.
fn parse_shard(s: &str) -> towed_tma::Result<(u64, u64)> {
    let bad = || {
        bad_flag(
            "--shard",
            format!("'{s}' is not I/K with integers 1 <= I <= K"),
        )
    };
    let (i, k) = s.split_once('/').ok_or_else(bad)?;
    let i: u64 = i.trim().parse().map_err(|_| bad())?;
    let k: u64 = k.trim().parse().map_err(|_| bad())?;
    Ok((i, k))
}

/// The progress bar over `n` runs on `threads` worker threads, hidden with --quiet or when
/// standard error is not a terminal. Beside the elapsed and remaining time it reports the
/// per-run cost: the wall time per finished run, and that times the threads (the thread
/// time a run costs while every thread is busy).
fn progress_bar(quiet: bool, n: u64, threads: usize) -> indicatif::ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(n);
    let per_run = move |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
        let done = s.pos().max(1) as f64;
        let ms = s.elapsed().as_secs_f64() * 1e3 / done;
        let _ = write!(w, "{ms:.1} ms/run ({:.1} thread-ms)", ms * threads as f64);
    };
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs, {elapsed} elapsed, {per_run}, {eta} left",
        )
        .expect("valid template")
        .with_key("per_run", per_run),
    );
    b
}

/// Writes a study's files into `out`, prints its table and notes the directory: the end of
/// both `mc` and `merge`.
pub fn finish_study(command: &str, out: &Path, report: &StudyReport) -> anyhow::Result<()> {
    montecarlo::write_study(out, report)?;
    print!("{}", montecarlo::summary_table(report));
    note_wrote(command, out);
    Ok(())
}

/// Runs `mc`. Every flag is validated before any file is touched.
pub fn run(a: &McArgs) -> anyhow::Result<()> {
    let filters = registry::parse_tracker_list(&a.filters, "--filters")?;
    let sensors = towed_tma::sensor::parse_models(&a.sensors, "--sensors")?;
    if a.runs == 0 {
        return Err(bad_flag("--runs", "must be at least 1").into());
    }
    if a.threads == Some(0) {
        return Err(bad_flag("--threads", "must be at least 1").into());
    }
    let runs = match &a.shard {
        Some(s) => {
            let (i, k) = parse_shard(s)?;
            montecarlo::shard_range(a.runs, i, k)?
        }
        None => 0..a.runs,
    };
    let mut sc = a.scenario.load()?;
    super::common::warn_simulation_track_extension(&sc)?;
    a.particles
        .apply("mc", &mut sc, filters.iter().map(String::as_str));
    let engagement = Engagement::from_scenario(&sc)?;
    montecarlo::prepare_out_dir(&a.out)?;
    let spec = StudySpec {
        seed: a.seed,
        runs: runs.clone(),
        filters,
        sensors,
        plan: a.plan,
    };
    let closed = if a.plan {
        Some(montecarlo::ClosedLoop::new(&sc)?)
    } else {
        None
    };
    let threads = a.threads.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let bar = progress_bar(a.quiet, runs.end - runs.start, threads);
    let accum = montecarlo::run_study_closed(
        &engagement,
        &spec,
        closed.as_ref(),
        a.threads.unwrap_or(0),
        &|d| bar.set_position(d),
    )?;
    bar.finish_and_clear();
    let report = StudyReport::new(&engagement, &sc, &spec, accum)?;
    finish_study("mc", &a.out, &report)
}
