//! `towed-tma plan`: the ship's manoeuvre chosen at a decision time from a tracker's
//! estimate, beside the scenario's own.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use towed_tma::engagement::{Engagement, registry};
use towed_tma::planner::{Criterion, Decision, Estimate, Outcome, Planner};
use towed_tma::ship::TurnDirection;
use towed_tma::{csvio, units};

use super::common::{
    LargeArg, ModelArg, ParticlesArg, QuietArg, ScenarioArg, Stages, nonneg_f64, positive_f64,
    tracker_name,
};

/// The flags of `plan`; the ones with no default replace the scenario's `[planner]` values.
#[derive(Args, Debug)]
pub struct PlanArgs {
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
    #[arg(long, value_parser = tracker_name(), default_value = super::common::DEFAULT_FILTER)]
    filter: String,
    /// The sensor-position model that tracker is told.
    #[arg(long, value_enum, default_value = "cable")]
    sensor: ModelArg,
    /// Write the scenario with the chosen plan as its ship schedule ([[ship.legs]]) here.
    #[arg(long, value_name = "FILE")]
    write_scenario: Option<PathBuf>,
    #[command(flatten)]
    large: LargeArg,
    #[command(flatten)]
    particles: ParticlesArg,
    #[command(flatten)]
    quiet: QuietArg,
}

/// `--criterion`.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum CriterionArg {
    /// A-optimal on the end-time position block (the bound RMSE is measured against).
    A,
    /// D-optimal (log det of the information).
    D,
}

/// Runs `plan`: simulates run `--run` of seed `--seed` up to the decision time, plans from
/// the tracker's estimate there and prints the estimate, the candidates and the choice;
/// with --write-scenario also writes the scenario flying the choice.
pub fn run(a: &PlanArgs) -> anyhow::Result<()> {
    let mut sc = a.scenario.load()?;
    a.particles.apply("plan", &mut sc, [a.filter.as_str()]);
    let mut spec = sc.planner_spec();
    if let Some(m) = a.at {
        spec.decision_time_s = m * 60.0;
    }
    if let Some(c) = a.criterion {
        spec.criterion = match c {
            CriterionArg::A => Criterion::A,
            CriterionArg::D => Criterion::D,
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
    super::common::warn_simulation_track_extension(&sc)?;
    let samples = sc.sensor.as_ref().map_or(0.0, |s| s.samples as f64);
    let mut work = sc.engagement_work();
    work.extend(registry::tracker_work(&sc, &[&a.filter], samples));
    let large = a.large.check("plan", &work)?;
    let stages = Stages::new(
        "plan",
        a.quiet.quiet,
        large,
        &work,
        &[
            "the planner",
            "the engagement (cable integration)",
            "the run and its estimate",
            "the plan",
        ],
    );
    let sensor = a.sensor.model();
    let planner = Planner::from_scenario(&sc)?;
    stages.start(1);
    let e = Engagement::from_scenario(&sc)?;
    stages.start(2);
    let draw = e.draw_run(a.seed, a.run)?;
    let t_d = spec.decision_time_s;
    let est = e.estimate_at(&draw, e.builtin(&a.filter)?, sensor, t_d)?;
    stages.start(3);
    let decision = planner.plan(&Estimate {
        time_s: t_d,
        mean: est.mean,
        cov: est.cov,
    })?;
    stages.finish();
    let k_d = e
        .times
        .partition_point(|&t| t <= t_d + 1e-9)
        .saturating_sub(1);
    let s_d = e.geometry_of(&draw).poses(sensor)[k_d].position;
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
        a.filter.to_uppercase(),
        sensor.name(),
        a.run,
        a.seed,
        d.norm() / 1000.0,
        sd_r / 1000.0,
        units::math_rad_to_nautical_deg(d.y.atan2(d.x)),
    );
    let keep = print_decision(&decision, spec.switch_margin)?;
    if let Some(path) = &a.write_scenario {
        let mut out = sc.clone();
        if let (false, Some(p)) = (keep, &decision.plan) {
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

/// Prints the candidates and the chosen manoeuvre with its bound; returns whether the ship
/// should keep the scenario's own manoeuvre (the plan does not beat it by the switch
/// margin), or an error when there is no plan.
fn print_decision(decision: &Decision, switch_margin: f64) -> anyhow::Result<bool> {
    let r = &decision.rejected;
    println!(
        "Candidates: {} evaluated, {} feasible (rejected: turn rate {}, keep-out {}, sea room {}, cable {})",
        decision.candidates, decision.feasible, r.turn_rate, r.keep_out, r.sea_room, r.cable
    );
    let Some(p) = &decision.plan else {
        let what = match decision.outcome {
            Outcome::Infeasible => "no candidate satisfies every constraint",
            _ => "the planner did not converge",
        };
        return Err(anyhow::anyhow!(
            "plan: {what}; the ship should keep the scenario's manoeuvre"
        ));
    };
    let m = p.manoeuvre;
    let keep = !p.improves_on_reference(switch_margin);
    let turn = format!(
        "turn to {} to {:.1} deg at {:.1} deg/min, starting at t = {:.1} min",
        match m.direction {
            TurnDirection::Port => "port",
            TurnDirection::Starboard => "starboard",
            TurnDirection::Shortest => "the shorter side",
        },
        m.new_course_deg,
        m.rate_deg_per_min,
        m.start_s / 60.0,
    );
    match (keep, p.reference_bound_m) {
        (true, Some(reference)) => println!(
            "Chosen: keep the scenario's manoeuvre (predicted bound {reference:.1} m; best \
             alternative {:.1} m: {turn}){}",
            p.bound_m,
            if switch_margin > 0.0 {
                format!(
                    "; an alternative must beat it by the switch margin of {:.0} %",
                    100.0 * switch_margin
                )
            } else {
                String::new()
            }
        ),
        _ => println!("Chosen: {turn}"),
    }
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
    Ok(keep)
}
