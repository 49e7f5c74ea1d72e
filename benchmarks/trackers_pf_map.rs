//! One 30-sample run of the hull benchmark per iteration for the trackers that approach the
//! bound: the batch MAP (all 30 solves), the regularised particle filter at 4096 particles,
//! and the MP-EKF beside the UKF (alpha 1, beta 2, kappa -1), all through the open
//! [`Tracker`] interface ([`run_tracker_into`]). The bearings are generated once, outside the
//! timed loop (the same run as `benchmarks/filters.rs` and as
//! `tools/crosscheck/python/pf_numpy.py`); the output buffer is reused.
//!
//! Times are the benchmark thread's CPU time (`benchmarks/common/cpu_time.rs`), not wall
//! time: the machine is shared, and the load inflates wall time.
//!
//! Run with `cargo bench --bench trackers_pf_map -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::ThreadCpuTime;
use towed_tma::tracking::{
    BatchMap, GaussianTracker, MapConfig, MpEkf, NearlyConstantVelocity, ParticleFilter, PfConfig,
    RunStream, SigmaPointKf, TrackContext, TrackPoint, Tracker, run_tracker_into,
};

#[path = "common/hull_run.rs"]
mod hull_run;
use hull_run::hull_bearings;

fn bench_one(c: &mut Criterion<ThreadCpuTime>, label: &str, tracker: &dyn Tracker) {
    let (bearings, prior) = hull_bearings();
    let motion = NearlyConstantVelocity::new(9e-6).unwrap();
    let mut out: Vec<TrackPoint<1>> = Vec::with_capacity(bearings.len());
    let ctx = TrackContext {
        prior: &prior,
        motion: &motion,
        stream: RunStream { seed: 1, run: 0 },
    };
    c.bench_function(label, |b| {
        b.iter(|| {
            run_tracker_into(black_box(tracker), ctx, black_box(&bearings), &mut out).unwrap();
            black_box(out.last().copied())
        })
    });
}

fn trackers(c: &mut Criterion<ThreadCpuTime>) {
    let ukf = SigmaPointKf::unscented(1.0, 2.0, -1.0).unwrap();
    bench_one(c, "ukf_30_samples", &GaussianTracker::new("ukf", ukf));
    bench_one(c, "mpekf_30_samples", &MpEkf::new("mpekf"));
    let map = BatchMap::new("map", MapConfig::default()).unwrap();
    bench_one(c, "map_30_samples", &map);
    let pf = ParticleFilter::new("pf", PfConfig::with_particles(4096)).unwrap();
    bench_one(c, "pf_4096_30_samples", &pf);
}

criterion_group! {
    name = benches;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = trackers
}
criterion_main!(benches);
