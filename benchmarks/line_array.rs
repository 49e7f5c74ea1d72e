//! The two-hypothesis (port/starboard) EKF and UKF on conical angles against their
//! single-hypothesis runs on bearings, one 30-sample run of the hull benchmark per
//! iteration (the target: at most 2.5x). The cones are those of a hull line array
//! (heading = the ship's course) on the same truth, with the same normals as the bearings'
//! noise (1.5 deg, constant in cos beta, capped at 10 deg); generated once, outside the
//! timed loop.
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
use nalgebra::Vector2;
use towed_tma::sensor::SensorPose;
use towed_tma::ship::{Leg, Schedule, Trajectory, TurnDirection};
use towed_tma::tracking::ambiguity::{ConeObservation, SidePoint, run_two_sided};
use towed_tma::tracking::{
    ConeNoise, Ekf, Filter, LineArrayModel, ParticleFilter, PfConfig, RunStream, SigmaPointKf,
    TrackContext, TrackPoint, Tracker, run_bearings_into, run_pf_cones, run_tracker_into,
};
use towed_tma::units;

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::ThreadCpuTime;

#[path = "common/hull_run.rs"]
mod hull_run;
use hull_run::hull_run;

fn cones() -> (Vec<ConeObservation>, ConeNoise) {
    let run = hull_run();
    let ship = Schedule::new(
        Vector2::zeros(),
        units::knots_to_mps(5.0),
        140.0,
        &[
            Leg::Hold { duration_s: 720.0 },
            Leg::Turn {
                to_course_deg: 20.0,
                rate_deg_per_min: 30.0,
                direction: TurnDirection::Port,
            },
        ],
    )
    .unwrap();
    let sd = units::deg_to_rad(1.5);
    let noise = ConeNoise::Cosine {
        sd_u: sd,
        cap_rad: units::deg_to_rad(10.0),
    };
    let obs = run
        .bearings
        .iter()
        .zip(&run.truth)
        .map(|(b, x)| {
            let s = ship.state(b.t_s);
            let pose = SensorPose {
                t: b.t_s,
                position: s.pos,
                heading: s.course_math(),
                depth: 0.0,
                pitch: 0.0,
            };
            let m = LineArrayModel::new(&pose, 0.0, 1.0).unwrap();
            let beta = m.cone_to(&Vector2::new(x[0], x[1]));
            // The bearing's own noise normal, recovered from the measurement.
            let n = units::wrap_pi(b.value[0] - b.model.bearing_to(&Vector2::new(x[0], x[1]))) / sd;
            ConeObservation {
                t_s: b.t_s,
                pose,
                target_depth_m: 0.0,
                cone: Some(noise.noisy(beta, n)),
            }
        })
        .collect();
    (obs, noise)
}

fn pair<F: Filter>(c: &mut Criterion, name: &str, filter: &F) {
    let run = hull_run();
    let mut single: Vec<TrackPoint<1>> = Vec::with_capacity(30);
    c.bench_function(&format!("{name}_single_30_samples"), |b| {
        b.iter(|| {
            run_bearings_into(
                black_box(filter),
                &run.motion,
                black_box(&run.prior),
                black_box(&run.bearings),
                &mut single,
            )
            .unwrap();
            black_box(single.last().copied())
        })
    });
    let (obs, noise) = cones();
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
    let (obs, noise) = cones();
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

criterion_group!(benches, line_array);
criterion_group! {
    name = pf_benches;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = pf_pair
}
criterion_main!(benches, pf_benches);
