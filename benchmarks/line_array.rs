//! The two-hypothesis (port/starboard) EKF and UKF on conical angles against their
//! single-hypothesis runs, one 30-sample run of the hull benchmark per iteration (the
//! issue's target: at most 2.5x). The cones are those of a hull line array (heading = the
//! ship's course) on the same truth, with the same normals as the bearings' noise (1.5 deg,
//! constant in cos beta, capped at 10 deg); generated once, outside the timed loop.
//!
//! - `*_single_30_samples`: the same filter on the same cones with the side known, each
//!   cone turned into the bearing on the target's side (with the law's sd at the cone), by
//!   the bearing filter (`run_bearings_into`); the baseline.
//! - `*_one_side_cones_30_samples`: one filter on the cone model itself, started on the
//!   known side (what the cone model costs over the bearing one).
//! - `*_two_sided_30_samples`: the two-hypothesis bank (`run_two_sided`).
//!
//! Run with `cargo bench --bench line_array`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use towed_tma::tracking::ambiguity::{SidePoint, run_two_sided};
use towed_tma::tracking::{
    Ekf, Filter, SigmaPointKf, TrackPoint, run_bearings_into, run_from_into,
};

#[path = "common/hull_run.rs"]
mod hull_run;
use hull_run::hull_run;
#[path = "common/line_array_run.rs"]
mod line_array_run;
use line_array_run::{cone_measurements, cones, known_side_bearings};

fn pair<F: Filter>(c: &mut Criterion, name: &str, filter: &F) {
    let run = hull_run();
    let (obs, noise) = cones(&run);
    let bearings = known_side_bearings(&run, &obs, &noise);
    let mut single: Vec<TrackPoint<1>> = Vec::with_capacity(30);
    c.bench_function(&format!("{name}_single_30_samples"), |b| {
        b.iter(|| {
            run_bearings_into(
                black_box(filter),
                &run.motion,
                black_box(&run.prior),
                black_box(&bearings),
                &mut single,
            )
            .unwrap();
            black_box(single.last().copied())
        })
    });
    let measured = cone_measurements(&obs, &noise);
    let b0 = &bearings[0];
    let initial = run.prior.initiate(b0.value[0], &b0.model.sensor).unwrap();
    let mut one: Vec<TrackPoint<1>> = Vec::with_capacity(30);
    c.bench_function(&format!("{name}_one_side_cones_30_samples"), |b| {
        b.iter(|| {
            run_from_into(
                black_box(filter),
                &run.motion,
                black_box(initial),
                b0.t_s,
                black_box(&measured[1..]),
                0,
                &mut one,
            )
            .unwrap();
            black_box(one.last().copied())
        })
    });
    let mut two: Vec<SidePoint> = Vec::with_capacity(30);
    c.bench_function(&format!("{name}_two_sided_30_samples"), |b| {
        b.iter(|| {
            run_two_sided(
                black_box(filter),
                &run.motion,
                black_box(&run.prior),
                &noise,
                black_box(&obs),
                &mut two,
            )
            .unwrap();
            black_box(two.last().copied())
        })
    });
}

fn line_array(c: &mut Criterion) {
    pair(c, "ekf", &Ekf::new());
    pair(c, "ukf", &SigmaPointKf::unscented(1.0, 2.0, -1.0).unwrap());
}

criterion_group!(benches, line_array);
criterion_main!(benches);
