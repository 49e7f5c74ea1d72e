//! The two-hypothesis (port/starboard) EKF and UKF on conical angles against their
//! single-hypothesis runs, one 30-sample run of the hull benchmark per iteration (the
//! issue's target: at most 2.5x). The cones are those of a hull line array (heading = the
//! ship's course) on the same truth, with the same normals as the bearings' noise (1.5 deg,
//! constant in cos beta, capped at 10 deg); generated once, outside the timed loop.
//!
//! - `*_single_30_samples`: the same filter on the same cones with the side known, each
//!   cone turned into the bearing on the target's side (with the law's sd at the cone), by
//!   the bearing filter (`run_bearings_into`); the baseline.
//! - `*_single_from_cones_30_samples`: the same as `*_single_30_samples`, with each cone
//!   turned into its bearing and noise inside the timed loop (the law's `sd` at the cone
//!   and `psi +- beta` on the known side, per sample, as the two-sided run builds its cone
//!   model per sample; `*_single_30_samples` gets them built once, outside the loop).
//! - `*_one_side_cones_30_samples`: one filter on the cone model itself, started on the
//!   known side (what the cone model costs over the bearing one).
//! - `*_two_sided_30_samples`: the two-hypothesis bank (`run_two_sided`).
//!
//! The particle filter at 4096 particles on the same run, on bearings (the open
//! [`Tracker`] interface) and on the cones (one two-sided set, `run_pf_cones`): the issue's
//! target is at most 2x the bearing filter's time. Those two are timed in the benchmark
//! thread's CPU time (`benchmarks/common/cpu_time.rs`; the machine is shared).
//!
//! Run with `cargo bench --bench line_array` (the particle filters alone:
//! `cargo bench --bench line_array -- pf_`).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use towed_tma::tracking::ambiguity::{SidePoint, run_two_sided};
use towed_tma::tracking::{
    BearingMeasurement, Ekf, Filter, ParticleFilter, PfConfig, RunStream, SigmaPointKf, TrackContext, TrackPoint,
    Tracker, run_bearings_into, run_from_into, run_pf_cones, run_tracker_into,
};

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::ThreadCpuTime;

#[path = "common/hull_run.rs"]
mod hull_run;
use hull_run::hull_run;
#[path = "common/line_array_run.rs"]
mod line_array_run;
use line_array_run::{bearings_on_side, cone_measurements, cones, known_side_bearings, known_sides};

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
    let sides = known_sides(&run, &obs);
    let mut converted: Vec<BearingMeasurement> = Vec::with_capacity(30);
    c.bench_function(&format!("{name}_single_from_cones_30_samples"), |b| {
        b.iter(|| {
            bearings_on_side(black_box(&obs), &noise, &sides, &mut converted);
            run_bearings_into(
                black_box(filter),
                &run.motion,
                black_box(&run.prior),
                &converted,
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

/// The bearing PF and the cone PF at 4096 particles, one 30-sample run each per iteration
/// (the cone PF's seeder is the stream the bearing PF draws from, re-created per run).
fn pf_pair(c: &mut Criterion<ThreadCpuTime>) {
    let run = hull_run();
    let pf = ParticleFilter::new("pf", PfConfig::with_particles(4096)).unwrap();
    let ctx = TrackContext {
        prior: &run.prior,
        motion: &run.motion,
        stream: RunStream { seed: 1, run: 0 },
    };
    let mut out: Vec<TrackPoint<1>> = Vec::with_capacity(run.bearings.len());
    c.bench_function("pf_4096_bearings_30_samples", |b| {
        b.iter(|| {
            run_tracker_into(
                black_box(&pf as &dyn Tracker),
                ctx,
                black_box(&run.bearings),
                &mut out,
            )
            .unwrap();
            black_box(out.last().copied())
        })
    });
    let (obs, noise) = cones(&run);
    let mut two: Vec<SidePoint> = Vec::with_capacity(30);
    c.bench_function("pf_4096_cones_30_samples", |b| {
        b.iter(|| {
            let mut seeder = ctx.rng_for("pf");
            run_pf_cones(
                black_box(&pf),
                &mut seeder,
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

criterion_group! {
    name = pf_benches;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = pf_pair
}
criterion_main!(benches, pf_benches);
