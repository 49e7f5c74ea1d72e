//! Runs one tracker of `benchmarks/trackers_pf_map.rs` on the benchmark's 30-sample hull
//! run a given number of times, for an instruction-count profile that the machine's load
//! does not disturb, and prints the last summary (so that two builds can be compared):
//!
//! ```sh
//! cargo build --release --example profile_pf_map
//! valgrind --tool=callgrind target/release/examples/profile_pf_map map 20
//! valgrind --tool=callgrind target/release/examples/profile_pf_map pf 5
//! valgrind --tool=callgrind target/release/examples/profile_pf_map gsckf 100
//! valgrind --tool=callgrind target/release/examples/profile_pf_map ukf 1000
//! ```

use std::hint::black_box;

use towed_tma::tracking::{
    BatchMap, GaussianTracker, GsCkf, GsCkfConfig, MapConfig, NearlyConstantVelocity,
    ParticleFilter, PfConfig, RunStream, SigmaPointKf, TrackContext, TrackPoint, Tracker,
    run_tracker_into,
};

#[path = "../benchmarks/common/hull_run.rs"]
mod hull_run;

fn main() {
    let mut args = std::env::args().skip(1);
    let which = args.next().unwrap_or_else(|| "map".to_string());
    let reps: usize = args.next().map_or(10, |s| s.parse().expect("repetitions"));
    let (bearings, prior) = hull_run::hull_bearings();
    let motion = NearlyConstantVelocity::new(9e-6).unwrap();
    let tracker: Box<dyn Tracker> = match which.as_str() {
        "map" => Box::new(BatchMap::new("map", MapConfig::default()).unwrap()),
        "pf" => Box::new(ParticleFilter::new("pf", PfConfig::with_particles(4096)).unwrap()),
        "gsckf" => Box::new(GsCkf::new("gsckf", GsCkfConfig::default()).unwrap()),
        "ukf" => Box::new(GaussianTracker::new(
            "ukf",
            SigmaPointKf::unscented(1.0, 2.0, -1.0).unwrap(),
        )),
        other => panic!("unknown tracker {other} (map, pf, gsckf or ukf)"),
    };
    let ctx = TrackContext {
        prior: &prior,
        motion: &motion,
        stream: RunStream { seed: 1, run: 0 },
    };
    let mut out: Vec<TrackPoint<1>> = Vec::with_capacity(bearings.len());
    for _ in 0..reps {
        run_tracker_into(
            black_box(tracker.as_ref()),
            ctx,
            black_box(&bearings),
            &mut out,
        )
        .unwrap();
    }
    for p in &out {
        println!("{:?}", p);
    }
}
