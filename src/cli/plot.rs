//! `towed-tma plot`: pictures as SVG, the engagement or a Monte Carlo study.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use towed_tma::engagement::registry;
use towed_tma::report::plot;
use towed_tma::sensor::{self, SensorModel};
use towed_tma::tracking::Tracker;

use super::common::{
    LargeArg, ParticlesArg, QuietArg, ScenarioArg, Stages, nonneg_f64, note_wrote, positive_f64,
    tracker_list_help,
};

/// The pictures `plot` draws.
#[derive(Subcommand, Debug)]
pub enum PlotCommand {
    /// The engagement: ship track, the cable and array every few minutes, the array CG path
    /// (cable and wake-following models), the target's nominal track, and a second panel
    /// enlarged on the manoeuvre. North up, equal axis scales, metres or kilometres.
    Engagement(PlotEngagementArgs),
    /// A Monte Carlo study from an `mc` output directory (per_step.csv, summary.csv):
    /// position RMSE against time for each filter x sensor model with the PCRLB, and ANEES
    /// with its chi-square band, on log axes; track loss in the legend.
    Study(PlotStudyArgs),
}

/// The flags of `plot engagement`.
#[derive(Args, Debug)]
pub struct PlotEngagementArgs {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Output SVG file.
    #[arg(long, value_name = "FILE.svg", default_value = "engagement.svg")]
    out: PathBuf,
    /// Interval between the drawn cable-and-array snapshots, seconds.
    #[arg(long, value_name = "SECONDS", default_value_t = 120.0, value_parser = positive_f64)]
    snapshot_every: f64,
    /// The enlarged panel runs until this long after the manoeuvre ends, seconds.
    #[arg(long, value_name = "SECONDS", default_value_t = 480.0, value_parser = nonneg_f64)]
    zoom_after: f64,
    /// Study seed of the run whose truth and estimates are drawn (with --filter/--sensor).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Run index within the study.
    #[arg(long, default_value_t = 0)]
    run: u64,
    #[arg(long, value_name = "F", help = tracker_list_help(
        "Draw this filter's estimates",
        " with 2-sigma ellipses; repeat as --filter ekf,ukf for several",
    ))]
    filter: Option<String>,
    /// The sensor-position model(s) those filters are told (ship, wake, cable; default cable).
    /// Without --filter: the default filter, gsckf.
    #[arg(long, value_name = "S")]
    sensor: Option<String>,
    #[command(flatten)]
    large: LargeArg,
    #[command(flatten)]
    particles: ParticlesArg,
    #[command(flatten)]
    quiet: QuietArg,
}

/// The flags of `plot study`.
#[derive(Args, Debug)]
pub struct PlotStudyArgs {
    /// The output directory of `mc`.
    dir: PathBuf,
    /// Output SVG file (default: DIR/study.svg).
    #[arg(long, value_name = "FILE.svg")]
    out: Option<PathBuf>,
    #[command(flatten)]
    large: LargeArg,
}

/// Runs `plot engagement` or `plot study`.
pub fn run(c: &PlotCommand) -> anyhow::Result<()> {
    match c {
        PlotCommand::Engagement(a) => engagement(a),
        PlotCommand::Study(a) => {
            // The study's CSVs are read whole: their sizes first.
            let sizes: Vec<_> = ["per_step.csv", "summary.csv"]
                .iter()
                .filter_map(|f| towed_tma::limits::input_file(&a.dir.join(f), "plot study"))
                .collect();
            a.large.check("plot study", &sizes)?;
            let out = plot::plot_study(&a.dir, a.out.as_deref())?;
            note_wrote("plot study", &out);
            Ok(())
        }
    }
}

/// Draws the engagement, with one run's truth and estimates when --filter is given.
fn engagement(a: &PlotEngagementArgs) -> anyhow::Result<()> {
    let mut sc = a.scenario.load()?;
    super::common::warn_simulation_track_extension(&sc)?;
    let opts = plot::EngagementOptions {
        snapshot_every_s: a.snapshot_every,
        zoom_after_s: a.zoom_after,
        ..Default::default()
    };
    let filters = a
        .filter
        .as_deref()
        .map(|f| registry::parse_tracker_list(f, "--filter"))
        .transpose()?;
    let sensors = a
        .sensor
        .as_deref()
        .map(|s| sensor::parse_models(s, "--sensor"))
        .transpose()?;
    let filters = match (filters, &sensors) {
        (None, Some(_)) => {
            eprintln!(
                "plot engagement: --sensor without --filter draws the default filter {}",
                super::common::DEFAULT_FILTER
            );
            Some(vec![super::common::DEFAULT_FILTER.to_string()])
        }
        (f, _) => f,
    };
    a.particles.apply(
        "plot engagement",
        &mut sc,
        filters.iter().flatten().map(String::as_str),
    );
    let mut work = sc.engagement_work();
    let mut sim = sc.clone();
    sim.simulation.every_s = sim.simulation.every_s.min(opts.snapshot_every_s);
    work.extend(sim.simulate_work(true, true));
    if let Some(f) = &filters {
        let samples = sc.sensor.as_ref().map_or(0.0, |s| s.samples as f64);
        let n = sensors.as_ref().map_or(1, Vec::len) as f64;
        work.extend(registry::tracker_work(&sc, f, samples * n));
    }
    let large = a.large.check("plot engagement", &work)?;
    let stages = Stages::new(
        "plot engagement",
        a.quiet.quiet,
        large,
        &work,
        &[
            "the picture's engagement (cable integration)",
            "the run's estimates",
            "the SVG",
        ],
    );
    let mut e = plot::Engagement::from_scenario(&sc, &opts)?;
    stages.start(1);
    if let Some(filters) = filters {
        let sensors = sensors.unwrap_or(vec![SensorModel::Cable]);
        let trackers = filters
            .iter()
            .map(|f| registry::builtin_tracker(f, &sc))
            .collect::<towed_tma::Result<Vec<_>>>()?;
        let trackers: Vec<&dyn Tracker> = trackers.iter().map(|t| t.as_ref()).collect();
        let run = plot::run_estimates(&sc, a.seed, a.run, &trackers, &sensors)?;
        e.target = Some(run.truth);
        e.target_label = format!("target (run {} of seed {})", a.run, a.seed);
        e.estimates = run.series;
        e.ghosts = run.ghosts;
    }
    stages.start(2);
    let svg = e.to_svg()?;
    stages.finish();
    plot::write_svg(&a.out, &svg)?;
    note_wrote("plot engagement", &a.out);
    Ok(())
}
