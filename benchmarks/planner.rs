//! Planner benchmark: one plan on the paper scenario (decision at 12 min), including the
//! planning cable model's integrations of every candidate.
//!
//! Run: `cargo bench --bench planner`. Target (issue): under 50 ms for the default plan.
//! For comparison: the same plan with the tracker's full 20 + 6 link model, and with the
//! symmetry shortcut off (every candidate integrated directly).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector2;
use towed_tma::planner::{Estimate, Planner, plan_scenario, prior_estimate};
use towed_tma::scenario::Scenario;
use towed_tma::sensor::{SensorModel, model_poses};
use towed_tma::units;

/// The paper scenario with the planner's default settings (decision at 12 min, before the
/// turn): the planner's own checks are made on this decision; `scenarios/paper.toml` itself
/// decides at 18 min (see its `[planner]` table).
fn paper_12min() -> Scenario {
    let mut sc = Scenario::paper();
    sc.planner = None;
    sc
}

/// A tracker-like estimate at 720 s (the literature's prior formulas at the true bearing,
/// 2 km range uncertainty), as in `tests/planner.rs`.
fn estimate(sc: &Scenario) -> Estimate {
    let t_d = 720.0;
    let tg = sc.target.as_ref().unwrap();
    let v = units::velocity_from_nautical(units::knots_to_mps(tg.speed_kn), tg.course_deg);
    let p = Vector2::new(tg.x_m, tg.y_m) + v * t_d;
    let ship = sc.schedule().unwrap();
    let poses = model_poses(
        SensorModel::Cable,
        sc.sensor_spec().unwrap().mount,
        &sc.tracker_cable_model().unwrap(),
        &ship,
        &[0.0, t_d],
        &sc.tracker_integrator_settings(),
    )
    .unwrap();
    let d = p - poses[1].position;
    let brg = units::math_rad_to_nautical_deg(d.y.atan2(d.x));
    prior_estimate(
        t_d,
        poses[1].position,
        brg,
        1.5 / 12f64.sqrt(),
        d.norm(),
        2000.0,
        4.0,
        2.0,
        units::wrap_deg_360(brg + 180.0),
        180.0 / 12f64.sqrt(),
    )
}

fn plans(c: &mut Criterion) {
    let sc = paper_12min();
    let est = estimate(&sc);
    let mut g = c.benchmark_group("paper_plan_at_720s");
    g.sample_size(20);
    g.bench_function("default_4+3_links", |b| {
        b.iter(|| plan_scenario(black_box(&sc), black_box(&est)).unwrap())
    });
    let mut fine = sc.clone();
    let mut spec = sc.planner_spec();
    spec.cable_links = 20;
    spec.array_links = 6;
    fine.planner = Some(spec);
    g.bench_function("tracker_model_20+6_links", |b| {
        b.iter(|| plan_scenario(black_box(&fine), black_box(&est)).unwrap())
    });
    g.sample_size(10);
    g.bench_function("default_without_symmetry", |b| {
        b.iter(|| {
            Planner::from_scenario(&sc)
                .unwrap()
                .with_symmetry(false)
                .plan(black_box(&est))
                .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, plans);
criterion_main!(benches);
