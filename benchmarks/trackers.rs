//! One 30-sample run of the hull benchmark per iteration through the open tracker
//! interface ([`run_tracker_into`]), for the UKF (alpha 1, beta 2, kappa -1, as a
//! `GaussianTracker`), the RP-EKF and RP-UKF (6 components) and the GS-CKF (5 components,
//! merged back after splits, and with the splits kept): initiation from the first bearing,
//! then 29 steps. The bearings are generated once, outside the timed loop; the output
//! buffer is reused. The target: the banks and the GS-CKF at most 15x the UKF.
//!
//! Times are the benchmark thread's CPU time (`benchmarks/common/cpu_time.rs`), not wall
//! time: the machine is shared, and the load inflates wall time.
//!
//! Run with `cargo bench --bench trackers -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::ThreadCpuTime;
use towed_tma::tracking::{
    Ekf, GaussianTracker, GsCkf, GsCkfConfig, NearlyConstantVelocity, RangeBank, RangeSpan,
    RunStream, SigmaPointKf, TrackContext, TrackPoint, Tracker, run_tracker_into,
};

#[path = "common/hull_run.rs"]
mod hull_run;
use hull_run::hull_bearings;

fn trackers(c: &mut Criterion<ThreadCpuTime>) {
    let (bearings, prior) = hull_bearings();
    let motion = NearlyConstantVelocity::new(9e-6).unwrap();
    let ukf = SigmaPointKf::unscented(1.0, 2.0, -1.0).unwrap();
    let list: Vec<Box<dyn Tracker>> = vec![
        Box::new(GaussianTracker::new("ukf", ukf)),
        Box::new(RangeBank::rpekf(6, RangeSpan::default()).unwrap()),
        Box::new(RangeBank::rpukf(ukf, 6, RangeSpan::default()).unwrap()),
        Box::new(GsCkf::new("gsckf", GsCkfConfig::default()).unwrap()),
        Box::new(
            GsCkf::new(
                "gsckf-keep",
                GsCkfConfig {
                    keep_splits: true,
                    ..GsCkfConfig::default()
                },
            )
            .unwrap(),
        ),
        Box::new(GaussianTracker::new("ekf", Ekf::new())),
    ];
    let ctx = TrackContext {
        prior: &prior,
        motion: &motion,
        stream: RunStream { seed: 1, run: 0 },
    };
    let mut out: Vec<TrackPoint<1>> = Vec::with_capacity(bearings.len());
    for t in &list {
        c.bench_function(&format!("{}_30_samples", t.name()), |b| {
            b.iter(|| {
                run_tracker_into(black_box(t.as_ref()), ctx, black_box(&bearings), &mut out)
                    .unwrap();
                black_box(out.last().copied())
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = trackers
}
criterion_main!(benches);
