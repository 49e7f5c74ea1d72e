//! `towed-tma simulate`: the towed cable and array behind the ship, as a CSV.

use clap::{Args, ValueEnum};

use towed_tma::cable::{self, DragLaw, TowModel};
use towed_tma::report;
use towed_tma::scenario::{MethodName, Overrides};

use super::common::{CsvOutArg, LargeArg, Progress, ScenarioArg, nonneg_f64, positive_f64};

/// The flags of `simulate`; the ones with no default replace the scenario's value.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    scenario: ScenarioArg,
    #[command(flatten)]
    out: CsvOutArg,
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
    /// Add every node's position (node_K_x_m, node_K_y_m, node_K_z_m; z depth, positive
    /// down).
    #[arg(long)]
    nodes: bool,
    /// The cable model's dimensions, replacing the scenario's `[cable] dimensions`: 3 (with
    /// weight, buoyancy and depth) or 2 (planar: every z and pitch is 0).
    #[arg(long, value_name = "D", value_parser = clap::value_parser!(u8).range(2..=3))]
    dimensions: Option<u8>,
    #[command(flatten)]
    large: LargeArg,
}

/// `--drag`.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum DragArg {
    /// Morison cross-flow drag.
    Morison,
    /// The seed paper's drag law.
    Paper,
}

/// `--model`.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum ModelArg {
    /// Cable-array dynamics.
    Cable,
    /// Wake-following: the chain laid on the ship's past track.
    Wake,
}

/// `--method`.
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

impl SimulateArgs {
    /// The flags that replace the scenario's values.
    fn overrides(&self) -> Overrides {
        Overrides {
            cable_links: self.cable_links.map(|n| n as usize),
            array_links: self.array_links.map(|m| m as usize),
            drag: self.drag.map(|d| match d {
                DragArg::Morison => DragLaw::Morison,
                DragArg::Paper => DragLaw::Paper,
            }),
            added_mass: self.added_mass,
            method: self.method.map(|m| match m {
                MethodArg::Adaptive => MethodName::Adaptive,
                MethodArg::Dopri5 => MethodName::Dopri5,
                MethodArg::Implicit => MethodName::Implicit,
                MethodArg::Rk4 => MethodName::Rk4,
            }),
            dimensions: self.dimensions,
            tol: self.tol,
            dt_s: self.dt,
            every_s: self.every,
            duration_s: self.duration,
        }
    }
}

/// Runs `simulate`: the CSV to --out, a one-line note of the model and the integrator's
/// work to standard error.
pub fn run(a: &SimulateArgs) -> anyhow::Result<()> {
    let mut sc = a.scenario.load()?;
    a.overrides().apply(&mut sc);
    sc.validate()?;
    let kind = match a.model {
        ModelArg::Cable => TowModel::Cable,
        ModelArg::Wake => TowModel::Wake,
    };
    let large = a.large.check(
        "simulate",
        &sc.simulate_work(matches!(kind, TowModel::Cable), a.nodes),
    )?;
    let span = sc.simulation.duration_s;
    let bar = Progress::new("simulate", false, large, span.ceil() as u64, "simulated s");
    super::common::warn_simulation_track_extension(&sc)?;
    let cable_model = sc.cable_model()?;
    let model = cable_model.planar();
    let ship = sc.trajectory()?;
    // The rows are written as the model reaches each output time (the times themselves
    // are produced one at a time): memory does not grow with the span.
    let times = sc.output_times();
    let settings = sc.integrator_settings();
    let mut out = a.out.stream()?;
    out.buf().push_str(&report::simulate_header(if a.nodes {
        model.len() + 1
    } else {
        0
    }));
    let mut rows: u64 = 0;
    let mut write = |p: cable::TrackPoint3| -> towed_tma::Result<()> {
        let nodes: &[_] = if a.nodes { &p.nodes } else { &[] };
        report::simulate_row(
            out.buf(),
            p.ship.t,
            &p.ship,
            &p.pose,
            p.tow_tension_n,
            nodes,
        );
        rows += 1;
        bar.set(p.ship.t as u64);
        out.flush_some()
    };
    let stats = match kind {
        TowModel::Cable => Some(cable_model.stream(ship.as_ref(), times, &settings, &mut write)?),
        TowModel::Wake => {
            for t in times {
                write(cable::wake_point(model, ship.as_ref(), t))?;
            }
            None
        }
    };
    bar.finish();
    out.finish()?;
    let links: Vec<String> = model
        .sections()
        .iter()
        .map(|s| s.links.to_string())
        .collect();
    let dims = match kind {
        TowModel::Cable if cable_model.dimensions() == 3 => format!(
            "3-D (gravity {} m/s^2, tow point {} m deep)",
            sc.gravity(),
            sc.tow_depth()
        ),
        TowModel::Cable => "planar (every z and pitch 0)".to_string(),
        TowModel::Wake => {
            "planar (z, pitch and tow tension not modelled: written as 0)".to_string()
        }
    };
    let mut note = format!(
        "simulate: {} model {dims}, {} links, {} drag, Ca {}, {} quadrature points",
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
    if let Some(st) = stats {
        note.push_str(&format!(
            ", {} integrator: {} steps ({} rejected), {} evaluations",
            sc.integrator.method_for(cable_model.dimensions()).name(),
            st.steps,
            st.rejected,
            st.rhs_evals
        ));
    }
    if !a.out.is_stdout() {
        note.push_str(&format!("; wrote {rows} rows to {}", a.out.out));
    }
    eprintln!("{note}");
    Ok(())
}
