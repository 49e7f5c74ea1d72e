//! `towed-tma mc`: a Monte Carlo study, its table on standard output and its files in a
//! directory.

use std::path::{Path, PathBuf};

use clap::Args;

use towed_tma::engagement::{Engagement, registry};
use towed_tma::montecarlo::{self, StudyReport, StudySpec};

use super::common::{
    LargeArg, ParticlesArg, Progress, ScenarioArg, bad_flag, note_wrote, tracker_list_help,
};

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
    #[arg(long, default_value = DEFAULT_FILTERS, help = tracker_list_help("Filters, comma-separated", ""))]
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
    #[command(flatten)]
    large: LargeArg,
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

/// Writes a study's files into `out`, prints its table and notes the directory: the end of
/// both `mc` and `merge`.
pub fn finish_study(command: &str, out: &Path, report: &StudyReport) -> anyhow::Result<()> {
    montecarlo::write_study(out, report)?;
    print!("{}", montecarlo::summary_table(report));
    note_wrote(command, out);
    Ok(())
}

/// The default `--filters` (the bearing study's).
const DEFAULT_FILTERS: &str = "ekf,ukf,gsckf";

/// `mc` on a line-array scenario: the two-hypothesis trackers on conical angles
/// (`montecarlo::cones`) over `runs` (the whole study or its `--shard`), its table on
/// standard output, `summary.csv` (the bearing study's columns, then the resolution
/// columns), `line_array_summary.csv`, `line_array_p_true.csv` and `study.toml` (the exact
/// sums, which `merge` reads) in `--out`.
fn run_line_array(
    a: &McArgs,
    sc: &towed_tma::scenario::Scenario,
    runs: std::ops::Range<u64>,
) -> anyhow::Result<()> {
    use towed_tma::engagement::line_array::CONE_FILTERS;
    use towed_tma::montecarlo::cones;
    let filters: Vec<String> = if a.filters == DEFAULT_FILTERS {
        let f = "ekf,ukf,rpekf,rpukf";
        eprintln!(
            "mc: line-array scenario: running the line-array trackers {f} (the default \
             --filters {DEFAULT_FILTERS} is for bearings)"
        );
        f.split(',').map(String::from).collect()
    } else {
        let f = registry::parse_tracker_list(&a.filters, "--filters")?;
        if let Some(bad) = f.iter().find(|n| !CONE_FILTERS.contains(&n.as_str())) {
            return Err(bad_flag(
                "--filters",
                format!(
                    "'{bad}' cannot run on conical angles (line-array trackers: {})",
                    CONE_FILTERS.join(", ")
                ),
            )
            .into());
        }
        f
    };
    let models = towed_tma::sensor::parse_array_models(&a.sensors, "--sensors")?;
    if a.plan {
        return Err(bad_flag("--plan", "is not available for a line-array scenario").into());
    }
    let mut sc = sc.clone();
    a.particles
        .apply("mc", &mut sc, filters.iter().map(String::as_str));
    let spec = cones::ConeStudySpec {
        seed: a.seed,
        runs: runs.clone(),
        filters,
        models,
    };
    let large = a.large.check("mc", &spec.work(&sc))?;
    let engagement = Engagement::from_scenario(&sc)?;
    montecarlo::prepare_out_dir(&a.out)?;
    let bar = Progress::new("mc", a.quiet, large, runs.end - runs.start, "runs");
    let run = || cones::run_cone_study_progress(&engagement, &spec, &|d| bar.set(d));
    let study = match a.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| anyhow::anyhow!("mc: cannot start {n} threads: {e}"))?
            .install(run)?,
        None => run()?,
    };
    bar.finish();
    finish_cone_study("mc", &a.out, &study, &sc)
}

/// Writes a line-array study's files into `out`, prints its table and notes the
/// directory: the end of both `mc` and `merge` for line arrays.
pub fn finish_cone_study(
    command: &str,
    out: &Path,
    study: &towed_tma::montecarlo::cones::ConeStudy,
    scenario: &towed_tma::scenario::Scenario,
) -> anyhow::Result<()> {
    use towed_tma::montecarlo::cones;
    cones::write_cone_outputs(out, study, scenario)?;
    print!("{}", cones::cone_summary_table(study));
    note_wrote(command, out);
    Ok(())
}

/// Runs `mc`. Every flag is validated before any file is touched.
pub fn run(a: &McArgs) -> anyhow::Result<()> {
    let filters = registry::parse_tracker_list(&a.filters, "--filters")?;
    // `compass` is a line-array model: accepted here, refused below for bearings.
    let sensors = towed_tma::sensor::parse_models(&a.sensors, "--sensors");
    if let Err(e) = &sensors {
        if towed_tma::sensor::parse_array_models(&a.sensors, "--sensors").is_err() {
            return Err(e.clone().into());
        }
    }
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
    if sc.sensor_spec().is_ok_and(|s| s.is_line_array()) {
        return run_line_array(a, &sc, runs);
    }
    let sensors = sensors.map_err(|_| {
        bad_flag(
            "--sensors",
            "'compass' is a line-array model (the scenario measures bearings; allowed: ship, \
             wake, cable)",
        )
    })?;
    super::common::warn_simulation_track_extension(&sc)?;
    a.particles
        .apply("mc", &mut sc, filters.iter().map(String::as_str));
    let spec = StudySpec {
        seed: a.seed,
        runs: runs.clone(),
        filters,
        sensors,
        plan: a.plan,
    };
    let large = a.large.check("mc", &spec.work(&sc))?;
    let engagement = Engagement::from_scenario(&sc)?;
    montecarlo::prepare_out_dir(&a.out)?;
    let closed = if a.plan {
        Some(montecarlo::ClosedLoop::new(&sc)?)
    } else {
        None
    };
    let bar = Progress::new("mc", a.quiet, large, runs.end - runs.start, "runs");
    let accum = montecarlo::run_study_closed(
        &engagement,
        &spec,
        closed.as_ref(),
        a.threads.unwrap_or(0),
        &|d| bar.set(d),
    )?;
    bar.finish();
    let report = StudyReport::new(&engagement, &sc, &spec, accum)?;
    finish_study("mc", &a.out, &report)
}
