//! `towed-tma`: the command-line tool. Parses, calls the library, prints.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, Parser, Subcommand, ValueEnum};

use towed_tma::cable::{self, DragLaw, TowModel};
use towed_tma::scenario::{self, Scenario};
use towed_tma::{Error, csvio, report, units};

/// Towed cable-array dynamics and bearing-only target motion analysis.
///
/// Units: SI inside; at this interface positions are metres (x east, y north), times
/// seconds, speeds knots, courses, headings and bearings nautical degrees (clockwise from
/// north). With no --scenario the embedded seed-paper scenario is used.
#[derive(Parser, Debug)]
#[command(name = "towed-tma", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Simulate the towed cable and array behind the ship and write a CSV.
    ///
    /// Columns (a contract): t_s, ship_x_m, ship_y_m, ship_course_deg, array_cg_x_m,
    /// array_cg_y_m, array_heading_deg, array_head_x_m, array_head_y_m, array_tail_x_m,
    /// array_tail_y_m. Positions in metres, x east and y north; course and heading in
    /// nautical degrees in [0, 360); the array heading is the direction from tail to head.
    /// With --nodes, node_K_x_m,node_K_y_m for every node (K = 0 is the tow point).
    Simulate(SimulateArgs),
    /// Print the steady-state table: tension, pitch and depth along the cable at constant
    /// tow speed, the array's depth and horizontal layback (metres, newtons, degrees).
    Steady(SteadyArgs),
    /// Write one simulated run's noisy bearings (and the truth) as a CSV in `track`'s input
    /// format: t_s, bearing_deg (nautical, true, in (-180, 180]), ship_x_m, ship_y_m, then
    /// the truth true_x_m, true_y_m, true_vx_mps, true_vy_mps, true_sensor_x_m,
    /// true_sensor_y_m (metres, m/s; x east, y north). Run S of seed K is the same run as
    /// run S of `mc --seed K`.
    Measure(MeasureArgs),
    /// Run one tracker on recorded bearings (CSV t_s,bearing_deg[,ship_x_m,ship_y_m]
    /// [,sensor_x_m,sensor_y_m]) and write one estimate per bearing: t_s, x_m, y_m, vx_mps,
    /// vy_mps, sd_x_m, sd_y_m, range_m, bearing_deg, course_deg, speed_kn (metres, m/s,
    /// nautical degrees, knots; range and bearing from the assumed sensor).
    Track(TrackArgs),
    /// Run a Monte Carlo study: every filter x sensor-model pair on the same draws of each
    /// run; prints the RMSE table and writes per_step.csv, summary.csv and study.toml into
    /// DIR. Positions in metres, times in seconds. Bit-identical for any --threads and any
    /// --shard split (merge the shards with `towed-tma merge`).
    Mc(McArgs),
    /// Merge the output directories of shards of one study into what the unsharded study
    /// gives.
    Merge(MergeArgs),
    /// Choose the ship's manoeuvre at a decision time from a tracker's estimate (one
    /// simulated run up to then): turn direction, new course (nautical degrees), turn rate
    /// (deg/min) and start time, minimising the predicted position-error bound (metres) at
    /// the end of the engagement, beside the bound of the scenario's own manoeuvre.
    Plan(PlanArgs),
    /// Compare two simulate-style CSVs (columns t_s, array_cg_x_m, array_cg_y_m, optionally
    /// array_heading_deg) at their common times: the largest and RMS distance between the
    /// array CGs (metres) and the largest heading difference (degrees).
    Compare(CompareArgs),
    /// Draw pictures as SVG: the engagement, or a Monte Carlo study.
    #[command(subcommand)]
    Plot(PlotCommand),
}

#[derive(Subcommand, Debug)]
enum PlotCommand {
    /// The engagement: ship track, the cable and array every few minutes, the array CG path
    /// (cable and wake-following models), the target's nominal track, and a second panel
    /// enlarged on the manoeuvre. North up, equal axis scales, metres or kilometres.
    Engagement(PlotEngagementArgs),
    /// A Monte Carlo study from an `mc` output directory (per_step.csv, summary.csv):
    /// position RMSE against time for each filter x sensor model with the PCRLB, and ANEES
    /// with its chi-square band, on log axes; track loss in the legend.
    Study(PlotStudyArgs),
}

#[derive(Args, Debug)]
struct PlotEngagementArgs {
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
    /// Draw this filter's estimates (ekf, ukf, ckf) with 2-sigma ellipses; repeat as
    /// --filter ekf,ukf for several.
    #[arg(long, value_name = "F")]
    filter: Option<String>,
    /// The sensor-position model(s) those filters are told (ship, wake, cable; default cable).
    #[arg(long, value_name = "S")]
    sensor: Option<String>,
}

#[derive(Args, Debug)]
struct PlotStudyArgs {
    /// The output directory of `mc`.
    dir: PathBuf,
    /// Output SVG file (default: DIR/study.svg).
    #[arg(long, value_name = "FILE.svg")]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct MeasureArgs {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Study seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Run index within the study (its random stream).
    #[arg(long, default_value_t = 0)]
    run: u64,
    /// Also write the true sensor position as sensor_x_m,sensor_y_m (then `track` uses it).
    #[arg(long)]
    with_sensor: bool,
    /// Output CSV file, or - for standard output.
    #[arg(long, value_name = "FILE|-", default_value = "-")]
    out: String,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum FilterArg {
    /// Extended Kalman filter.
    Ekf,
    /// Unscented Kalman filter.
    Ukf,
    /// Cubature Kalman filter.
    Ckf,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum SensorArg {
    /// The sensor is at the ship.
    Ship,
    /// Wake-following: on the ship's past track one layback ago.
    Wake,
    /// The tracker's own cable model.
    Cable,
    /// The recorded sensor_x_m,sensor_y_m columns.
    Recorded,
}

#[derive(Args, Debug)]
struct TrackArgs {
    /// Bearings CSV.
    #[arg(long, value_name = "FILE")]
    bearings: PathBuf,
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Filter.
    #[arg(long, value_enum, default_value = "ekf")]
    filter: FilterArg,
    /// Where the sensor is (default: recorded when the file has sensor columns, else cable).
    #[arg(long, value_enum)]
    sensor: Option<SensorArg>,
    /// Prior range mean, metres (default: the scenario's tracker.prior_range_m).
    #[arg(long, value_name = "R", value_parser = positive_f64)]
    prior_range_m: Option<f64>,
    /// Prior speed mean, knots (default: the scenario's tracker.prior_speed_kn).
    #[arg(long, value_name = "S", value_parser = positive_f64)]
    prior_speed_kn: Option<f64>,
    /// Output CSV file, or - for standard output.
    #[arg(long, value_name = "FILE|-", default_value = "-")]
    out: String,
}

#[derive(Args, Debug)]
struct McArgs {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Number of runs of the whole study (>= 1).
    #[arg(long, default_value_t = 1000)]
    runs: u64,
    /// Study seed: run i draws from ChaCha8 keyed by the seed, stream i.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Filters, comma-separated (ekf, ukf, ckf).
    #[arg(long, default_value = "ekf,ukf")]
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
}

#[derive(Args, Debug)]
struct MergeArgs {
    /// Study directories (shards) to merge.
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum CriterionArg {
    /// A-optimal on the end-time position block (the bound RMSE is measured against).
    A,
    /// D-optimal (log det of the information).
    D,
}

#[derive(Args, Debug)]
struct PlanArgs {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Decision time, minutes (default: the scenario's planner.decision_time_s).
    #[arg(long, value_name = "MINUTES", value_parser = nonneg_f64)]
    at: Option<f64>,
    /// Design criterion.
    #[arg(long, value_enum)]
    criterion: Option<CriterionArg>,
    /// The ship's largest turn rate, degrees per minute.
    #[arg(long, value_name = "DEG_PER_MIN", value_parser = positive_f64)]
    max_turn_rate: Option<f64>,
    /// Minimum range to the estimated target, metres.
    #[arg(long, value_name = "R", value_parser = nonneg_f64)]
    keep_out_m: Option<f64>,
    /// Study seed of the run whose bearings the tracker has seen.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Run index within the study.
    #[arg(long, default_value_t = 0)]
    run: u64,
    /// The tracker whose estimate is used.
    #[arg(long, value_enum, default_value = "ukf")]
    filter: FilterArg,
    /// The sensor-position model that tracker is told.
    #[arg(long, value_enum, default_value = "cable")]
    sensor: SensorArg,
    /// Write the scenario with the chosen plan as its ship schedule ([[ship.legs]]) here.
    #[arg(long, value_name = "FILE")]
    write_scenario: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct CompareArgs {
    /// First CSV (the reference).
    a: PathBuf,
    /// Second CSV.
    b: PathBuf,
}

#[derive(Args, Debug)]
struct ScenarioArg {
    /// Scenario file (TOML). Default: the embedded seed-paper scenario.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum DragArg {
    /// Morison cross-flow drag.
    Morison,
    /// The seed paper's drag law.
    Paper,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum ModelArg {
    /// Cable-array dynamics.
    Cable,
    /// Wake-following: the chain laid on the ship's past track.
    Wake,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum MethodArg {
    /// RK4 with embedded 3rd-order error control (default).
    Adaptive,
    /// Dormand-Prince 5(4) with error control.
    Dopri5,
    /// Linearly implicit Rosenbrock-W (ROS2) with error control, for fine chains.
    Implicit,
    /// Fixed-step RK4 (the paper's); see --dt.
    Rk4,
}

#[derive(Args, Debug)]
struct SimulateArgs {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Output CSV file, or - for standard output.
    #[arg(long, value_name = "FILE|-", default_value = "-")]
    out: String,
    /// Output interval, seconds (default: the scenario's simulation.every_s).
    #[arg(long, value_name = "SECONDS", value_parser = positive_f64)]
    every: Option<f64>,
    /// Duration from t = 0, seconds (default: the scenario's simulation.duration_s).
    #[arg(long, value_name = "SECONDS", value_parser = positive_f64)]
    duration: Option<f64>,
    /// Position model of the towed system.
    #[arg(long, value_enum, default_value = "cable")]
    model: ModelArg,
    /// Links in every cable (non-array) section, replacing the scenario's.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    cable_links: Option<u32>,
    /// Links in the array section, replacing the scenario's.
    #[arg(long, value_name = "M", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    array_links: Option<u32>,
    /// Drag law, replacing the scenario's.
    #[arg(long, value_enum)]
    drag: Option<DragArg>,
    /// Normal added-mass coefficient of every section (dimensionless, >= 0; 0 is the paper's).
    #[arg(long, value_name = "CA", value_parser = nonneg_f64)]
    added_mass: Option<f64>,
    /// Integration method, replacing the scenario's.
    #[arg(long, value_enum)]
    method: Option<MethodArg>,
    /// Relative and absolute tolerance of the adaptive methods (radians, rad/s), replacing
    /// the scenario's rel_tol and abs_tol.
    #[arg(long, value_name = "TOL", value_parser = positive_f64)]
    tol: Option<f64>,
    /// Fixed RK4 step, seconds (with --method rk4).
    #[arg(long, value_name = "SECONDS", value_parser = positive_f64)]
    dt: Option<f64>,
    /// Add every node's position (node_K_x_m, node_K_y_m).
    #[arg(long)]
    nodes: bool,
}

#[derive(Args, Debug)]
struct SteadyArgs {
    #[command(flatten)]
    scenario: ScenarioArg,
}

fn positive_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a finite number > 0")),
    }
}

fn nonneg_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a finite number >= 0")),
    }
}

fn load_scenario(arg: &ScenarioArg) -> towed_tma::Result<Scenario> {
    match &arg.scenario {
        Some(p) => Scenario::from_path(p),
        None => Ok(Scenario::paper()),
    }
}

/// Writes `text` to `out` (a path, written whole or not at all, or "-" for stdout).
fn write_output(out: &str, text: &str) -> anyhow::Result<()> {
    if out == "-" {
        let mut so = std::io::stdout().lock();
        so.write_all(text.as_bytes())
            .and_then(|_| so.flush())
            .context("writing to standard output")?;
    } else {
        csvio::write_atomic(Path::new(out), text.as_bytes())?;
    }
    Ok(())
}

fn simulate(a: &SimulateArgs) -> anyhow::Result<()> {
    let mut sc = load_scenario(&a.scenario)?;
    for s in &mut sc.cable.sections {
        if s.array {
            if let Some(m) = a.array_links {
                s.links = m as usize;
            }
        } else if let Some(n) = a.cable_links {
            s.links = n as usize;
        }
        if let Some(ca) = a.added_mass {
            s.ca = ca;
        }
    }
    if let Some(d) = a.drag {
        sc.cable.drag = match d {
            DragArg::Morison => DragLaw::Morison,
            DragArg::Paper => DragLaw::Paper,
        };
    }
    if let Some(m) = a.method {
        sc.integrator.method = match m {
            MethodArg::Adaptive => scenario::MethodName::Adaptive,
            MethodArg::Dopri5 => scenario::MethodName::Dopri5,
            MethodArg::Implicit => scenario::MethodName::Implicit,
            MethodArg::Rk4 => scenario::MethodName::Rk4,
        };
    }
    if let Some(dt) = a.dt {
        sc.integrator.dt_s = dt;
    }
    if let Some(tol) = a.tol {
        sc.integrator.rel_tol = tol;
        sc.integrator.abs_tol = tol;
    }
    if let Some(e) = a.every {
        sc.simulation.every_s = e;
    }
    if let Some(d) = a.duration {
        sc.simulation.duration_s = d;
    }
    sc.validate()?;
    let model = sc.chain_model();
    let ship = sc.trajectory()?;
    let times = sc.output_times();
    let kind = match a.model {
        ModelArg::Cable => TowModel::Cable,
        ModelArg::Wake => TowModel::Wake,
    };
    let track = cable::array_track(
        &model,
        ship.as_ref(),
        &times,
        kind,
        &sc.integrator_settings(),
    )?;
    let csv = report::simulate_csv(&track, a.nodes);
    write_output(&a.out, &csv)?;
    let links: Vec<String> = model
        .sections()
        .iter()
        .map(|s| s.links.to_string())
        .collect();
    let mut note = format!(
        "simulate: {} model, {} links, {} drag, Ca {}, {} quadrature points",
        kind.name(),
        links.join(" + "),
        model.drag_law().name(),
        sc.cable
            .sections
            .iter()
            .map(|s| s.ca.to_string())
            .collect::<Vec<_>>()
            .join("/"),
        model.quadrature_points(),
    );
    if let Some(st) = track.stats {
        note.push_str(&format!(
            ", {} integrator: {} steps ({} rejected), {} evaluations",
            sc.integrator.method.name(),
            st.steps,
            st.rejected,
            st.rhs_evals
        ));
    }
    if a.out != "-" {
        note.push_str(&format!("; wrote {} rows to {}", times.len(), a.out));
    }
    eprintln!("{note}");
    Ok(())
}

fn steady(a: &SteadyArgs) -> anyhow::Result<()> {
    let sc = load_scenario(&a.scenario)?;
    let model = sc.chain_model();
    let ship = sc.trajectory()?;
    let v = ship.state(0.0).vel - sc.current();
    let st = cable::steady::steady_state(&model, v.norm(), units::STANDARD_GRAVITY)?;
    print!("{}", report::steady_table(&model, &st));
    Ok(())
}

fn measure(a: &MeasureArgs) -> anyhow::Result<()> {
    let sc = load_scenario(&a.scenario)?;
    let e = towed_tma::engagement::Engagement::from_scenario(&sc)?;
    let mut rng = towed_tma::engagement::run_rng(a.seed, a.run);
    let draw = e.draw(&mut rng)?;
    write_output(
        &a.out,
        &towed_tma::recorded::measure_csv(&e, &draw, a.with_sensor),
    )?;
    Ok(())
}

fn track(a: &TrackArgs) -> anyhow::Result<()> {
    use towed_tma::engagement::FilterKind;
    use towed_tma::recorded::{self, PriorPins, RecordedBearings, SensorChoice};
    use towed_tma::sensor::SensorModel;
    let sc = load_scenario(&a.scenario)?;
    let input = RecordedBearings::from_path(&a.bearings)?;
    let sensor = match a.sensor {
        Some(SensorArg::Ship) => SensorChoice::Model(SensorModel::Ship),
        Some(SensorArg::Wake) => SensorChoice::Model(SensorModel::Wake),
        Some(SensorArg::Cable) => SensorChoice::Model(SensorModel::Cable),
        Some(SensorArg::Recorded) => SensorChoice::Recorded,
        None if input.sensor.is_some() => SensorChoice::Recorded,
        None => SensorChoice::Model(SensorModel::Cable),
    };
    let filter = match a.filter {
        FilterArg::Ekf => FilterKind::Ekf,
        FilterArg::Ukf => FilterKind::Ukf,
        FilterArg::Ckf => FilterKind::Ckf,
    };
    let pins = PriorPins {
        range_m: a.prior_range_m,
        speed_kn: a.prior_speed_kn,
    };
    let t = recorded::track_recorded(&sc, &input, filter, sensor, pins)?;
    write_output(&a.out, &recorded::track_csv(&t))?;
    Ok(())
}

fn parse_shard(s: &str) -> towed_tma::Result<(u64, u64)> {
    let bad = || {
        towed_tma::Error::invalid(
            "command line",
            "--shard",
            format!("'{s}' is not I/K with integers 1 <= I <= K"),
        )
    };
    let (i, k) = s.split_once('/').ok_or_else(bad)?;
    let i: u64 = i.trim().parse().map_err(|_| bad())?;
    let k: u64 = k.trim().parse().map_err(|_| bad())?;
    Ok((i, k))
}

fn mc(a: &McArgs) -> anyhow::Result<()> {
    use std::io::IsTerminal;
    use towed_tma::montecarlo::{self, StudyReport, StudySpec};
    // Validate every flag before touching any file.
    let filters = towed_tma::engagement::parse_filters(&a.filters, "--filters")?;
    let sensors = towed_tma::sensor::parse_models(&a.sensors, "--sensors")?;
    if a.runs == 0 {
        return Err(Error::invalid("command line", "--runs", "must be at least 1").into());
    }
    if a.threads == Some(0) {
        return Err(Error::invalid("command line", "--threads", "must be at least 1").into());
    }
    let runs = match &a.shard {
        Some(s) => {
            let (i, k) = parse_shard(s)?;
            montecarlo::shard_range(a.runs, i, k)?
        }
        None => 0..a.runs,
    };
    let sc = load_scenario(&a.scenario)?;
    let engagement = towed_tma::engagement::Engagement::from_scenario(&sc)?;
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
    let n = runs.end - runs.start;
    let bar = if a.quiet || !std::io::stderr().is_terminal() {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(n);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} runs, {elapsed} elapsed, {eta} left",
            )
            .expect("valid template"),
        );
        b
    };
    let accum = montecarlo::run_study_closed(
        &engagement,
        &spec,
        closed.as_ref(),
        a.threads.unwrap_or(0),
        &|d| bar.set_position(d),
    )?;
    bar.finish_and_clear();
    let report = StudyReport::new(&engagement, &sc, &spec, accum)?;
    montecarlo::write_study(&a.out, &report)?;
    print!("{}", montecarlo::summary_table(&report));
    eprintln!("mc: wrote {}", a.out.display());
    Ok(())
}

fn merge(a: &MergeArgs) -> anyhow::Result<()> {
    use towed_tma::montecarlo;
    let (report, _) = montecarlo::merge_dirs(&a.dirs)?;
    montecarlo::write_study(&a.out, &report)?;
    print!("{}", montecarlo::summary_table(&report));
    eprintln!("merge: wrote {}", a.out.display());
    Ok(())
}

fn plan(a: &PlanArgs) -> anyhow::Result<()> {
    use towed_tma::engagement::{Engagement, FilterKind, run_rng};
    use towed_tma::planner::{Estimate, Outcome, Planner};
    use towed_tma::sensor::SensorModel;
    let mut sc = load_scenario(&a.scenario)?;
    let mut spec = sc.planner_spec();
    if let Some(m) = a.at {
        spec.decision_time_s = m * 60.0;
    }
    if let Some(c) = a.criterion {
        spec.criterion = match c {
            CriterionArg::A => towed_tma::planner::Criterion::A,
            CriterionArg::D => towed_tma::planner::Criterion::D,
        };
    }
    if let Some(r) = a.max_turn_rate {
        spec.max_turn_rate_deg_per_min = r;
    }
    if let Some(k) = a.keep_out_m {
        spec.keep_out_m = k;
    }
    sc.planner = Some(spec.clone());
    sc.source.name = format!(
        "{} (with the command line's planner settings)",
        sc.source.name
    );
    sc.validate()?;
    let filter = match a.filter {
        FilterArg::Ekf => FilterKind::Ekf,
        FilterArg::Ukf => FilterKind::Ukf,
        FilterArg::Ckf => FilterKind::Ckf,
    };
    let sensor = match a.sensor {
        SensorArg::Ship => SensorModel::Ship,
        SensorArg::Wake => SensorModel::Wake,
        SensorArg::Cable => SensorModel::Cable,
        SensorArg::Recorded => {
            return Err(Error::invalid(
                "command line",
                "--sensor",
                "plan simulates its run: use ship, wake or cable",
            )
            .into());
        }
    };
    let planner = Planner::from_scenario(&sc)?;
    let e = Engagement::from_scenario(&sc)?;
    let draw = e.draw(&mut run_rng(a.seed, a.run))?;
    let t_d = spec.decision_time_s;
    let est = e.estimate_at(&draw, filter, sensor, t_d)?;
    let decision = planner.plan(&Estimate {
        time_s: t_d,
        mean: est.mean,
        cov: est.cov,
    })?;
    let k_d = e
        .times
        .partition_point(|&t| t <= t_d + 1e-9)
        .saturating_sub(1);
    let s_d = e.geometry.poses(sensor)[k_d].position;
    let d = est.position() - s_d;
    let sd_r = {
        let u = d / d.norm();
        let c = est.cov.fixed_view::<2, 2>(0, 0);
        u.dot(&(c * u)).sqrt()
    };
    println!(
        "Decision at t = {:.1} min from the {} told the {} model (run {} of seed {}): target estimated at \
         range {:.2} km (sd {:.2} km), bearing {:.1} deg from the assumed sensor",
        t_d / 60.0,
        filter.name().to_uppercase(),
        sensor.name(),
        a.run,
        a.seed,
        d.norm() / 1000.0,
        sd_r / 1000.0,
        units::math_rad_to_nautical_deg(d.y.atan2(d.x)),
    );
    let r = &decision.rejected;
    println!(
        "Candidates: {} evaluated, {} feasible (rejected: turn rate {}, keep-out {}, sea room {}, cable {})",
        decision.candidates, decision.feasible, r.turn_rate, r.keep_out, r.sea_room, r.cable
    );
    let Some(p) = decision.plan else {
        let what = match decision.outcome {
            Outcome::Infeasible => "no candidate satisfies every constraint",
            _ => "the planner did not converge",
        };
        return Err(anyhow::anyhow!(
            "plan: {what}; the ship should keep the scenario's manoeuvre"
        ));
    };
    let m = p.manoeuvre;
    let keep = !p.improves_on_reference(spec.switch_margin);
    println!(
        "Chosen: turn to {} to {:.1} deg at {:.1} deg/min, starting at t = {:.1} min{}",
        match m.direction {
            towed_tma::ship::TurnDirection::Port => "port",
            towed_tma::ship::TurnDirection::Starboard => "starboard",
            towed_tma::ship::TurnDirection::Shortest => "the shorter side",
        },
        m.new_course_deg,
        m.rate_deg_per_min,
        m.start_s / 60.0,
        if keep {
            format!(
                " -- predicted no better than the scenario's own manoeuvre (switch margin {:.0} %): keep the scenario's",
                100.0 * spec.switch_margin
            )
        } else {
            String::new()
        }
    );
    println!(
        "Predicted position-error bound at t = {:.1} min: {:.1} m ({} criterion); the scenario's own \
         manoeuvre: {}; no further bearings: {:.1} m",
        p.end_time_s / 60.0,
        p.bound_m,
        p.criterion.name().to_uppercase(),
        p.reference_bound_m
            .map_or("-".to_string(), |b| format!("{b:.1} m")),
        p.prior_bound_m
    );
    if let Some(path) = &a.write_scenario {
        let mut out = sc.clone();
        if !keep {
            out.ship.legs = p.legs().to_vec();
        }
        out.validate()?;
        csvio::write_atomic(path, out.to_toml().as_bytes())?;
        eprintln!(
            "plan: wrote the scenario with the chosen schedule to {}",
            path.display()
        );
    }
    Ok(())
}

fn compare(a: &CompareArgs) -> anyhow::Result<()> {
    let ca = report::ArrayPath::from_csv_path(&a.a)?;
    let cb = report::ArrayPath::from_csv_path(&a.b)?;
    let c = ca.compare(&cb).with_context(|| {
        format!(
            "{} and {} have no time in common",
            a.a.display(),
            a.b.display()
        )
    })?;
    println!(
        "{} common times: array CG max distance {:.3} m at t = {} s, RMS {:.3} m{}",
        c.common,
        c.max_m,
        c.max_at_s,
        c.rms_m,
        c.max_heading_deg
            .map(|h| format!(", max heading difference {h:.3} deg"))
            .unwrap_or_default()
    );
    Ok(())
}

fn plot(c: &PlotCommand) -> anyhow::Result<()> {
    match c {
        PlotCommand::Engagement(a) => {
            let sc = load_scenario(&a.scenario)?;
            let opts = report::plot::EngagementOptions {
                snapshot_every_s: a.snapshot_every,
                zoom_after_s: a.zoom_after,
                ..Default::default()
            };
            let filters = a
                .filter
                .as_deref()
                .map(|f| towed_tma::engagement::parse_filters(f, "--filter"))
                .transpose()?;
            let sensors = a
                .sensor
                .as_deref()
                .map(|s| towed_tma::sensor::parse_models(s, "--sensor"))
                .transpose()?;
            if filters.is_none() && sensors.is_some() {
                return Err(Error::invalid("command line", "--sensor", "needs --filter").into());
            }
            let mut e = report::plot::Engagement::from_scenario(&sc, &opts)?;
            if let Some(filters) = filters {
                let sensors = sensors.unwrap_or(vec![towed_tma::sensor::SensorModel::Cable]);
                let run = report::plot::run_estimates(&sc, a.seed, a.run, &filters, &sensors)?;
                e.target = Some(run.truth);
                e.target_label = format!("target (run {} of seed {})", a.run, a.seed);
                e.estimates = run.series;
            }
            report::plot::write_svg(&a.out, &e.to_svg()?)?;
            eprintln!("plot engagement: wrote {}", a.out.display());
        }
        PlotCommand::Study(a) => {
            let out = report::plot::plot_study(&a.dir, a.out.as_deref())?;
            eprintln!("plot study: wrote {}", out.display());
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Simulate(a) => simulate(a),
        Command::Steady(a) => steady(a),
        Command::Compare(a) => compare(a),
        Command::Measure(a) => measure(a),
        Command::Track(a) => track(a),
        Command::Mc(a) => mc(a),
        Command::Plan(a) => plan(a),
        Command::Merge(a) => merge(a),
        Command::Plot(c) => plot(c),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("towed-tma: error: {e:#}");
            let input = e
                .chain()
                .any(|c| c.downcast_ref::<Error>().is_some_and(Error::is_input));
            ExitCode::from(if input { 2 } else { 1 })
        }
    }
}
