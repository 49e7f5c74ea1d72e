//! A driver for profiling the line-array benchmark's workload (`benchmarks/line_array.rs`)
//! under `valgrind --tool=callgrind`, whose instruction counts do not depend on the load:
//!
//! ```sh
//! cargo build --release --example line_array_profile
//! valgrind --tool=callgrind target/release/examples/line_array_profile ekf two 100
//! ```
//!
//! Arguments: the filter (`ekf` or `ukf`), the run (`single`: the bearing filter on the
//! cones turned into bearings on the known side, the benchmark's baseline; `convert`: the
//! same with the cones turned into bearings inside each run; `hull`: the
//! bearing filter on the hull run's own bearings, the baseline before; `one`: one filter on
//! the cone model started on the known side; `two`: the two-hypothesis bank on the cones)
//! and the number of runs. It
//! prints a hash of every bit of every output, so that two builds can be checked to give
//! the same numbers.

use std::hash::{DefaultHasher, Hash, Hasher};

use towed_tma::tracking::ambiguity::{SidePoint, run_two_sided};
use towed_tma::tracking::{
    Ekf, Filter, GaussianState, SigmaPointKf, TrackPoint, run_bearings_into, run_from_into,
};

#[path = "../benchmarks/common/hull_run.rs"]
mod hull_run;
#[path = "../benchmarks/common/line_array_run.rs"]
mod line_array_run;

fn hash_state(h: &mut DefaultHasher, g: &GaussianState) {
    for v in g.mean.iter().chain(g.cov.iter()) {
        v.to_bits().hash(h);
    }
}

fn run<F: Filter>(filter: &F, which: &str, n: usize) -> u64 {
    let run = hull_run::hull_run();
    let (obs, noise) = line_array_run::cones(&run);
    let mut h = DefaultHasher::new();
    let mut single: Vec<TrackPoint<1>> = Vec::with_capacity(30);
    let mut two: Vec<SidePoint> = Vec::with_capacity(30);
    let bearings = line_array_run::known_side_bearings(&run, &obs, &noise);
    let measured = line_array_run::cone_measurements(&obs, &noise);
    let b0 = &bearings[0];
    let initial = run.prior.initiate(b0.value[0], &b0.model.sensor).unwrap();
    let sides = line_array_run::known_sides(&run, &obs);
    let mut converted = Vec::with_capacity(obs.len());
    for _ in 0..n {
        match which {
            "single" => {
                run_bearings_into(filter, &run.motion, &run.prior, &bearings, &mut single).unwrap();
            }
            "convert" => {
                line_array_run::bearings_on_side(&obs, &noise, &sides, &mut converted);
                run_bearings_into(filter, &run.motion, &run.prior, &converted, &mut single)
                    .unwrap();
            }
            "hull" => {
                run_bearings_into(filter, &run.motion, &run.prior, &run.bearings, &mut single)
                    .unwrap();
            }
            "one" => {
                run_from_into(
                    filter,
                    &run.motion,
                    initial,
                    b0.t_s,
                    &measured[1..],
                    0,
                    &mut single,
                )
                .unwrap();
            }
            "two" => {
                run_two_sided(filter, &run.motion, &run.prior, &noise, &obs, &mut two).unwrap();
            }
            other => panic!("unknown run {other} (single, convert, hull, one, two)"),
        }
    }
    for p in &single {
        hash_state(&mut h, &p.state);
        p.innovation
            .map(|i| {
                (
                    i.value[0].to_bits(),
                    i.cov[(0, 0)].to_bits(),
                    i.nis.to_bits(),
                )
            })
            .hash(&mut h);
    }
    for p in &two {
        p.t_s.to_bits().hash(&mut h);
        hash_state(&mut h, &p.merged);
        hash_state(&mut h, &p.hypothesis(towed_tma::tracking::Side::Port));
        hash_state(&mut h, &p.hypothesis(towed_tma::tracking::Side::Starboard));
        p.p_starboard.to_bits().hash(&mut h);
        p.innovation
            .map(|i| {
                (
                    i.value[0].to_bits(),
                    i.cov[(0, 0)].to_bits(),
                    i.nis.to_bits(),
                )
            })
            .hash(&mut h);
    }
    h.finish()
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let (f, which) = (a.get(1).map_or("ekf", |s| s), a.get(2).map_or("two", |s| s));
    let n: usize = a.get(3).map_or(100, |s| s.parse().expect("runs"));
    let hash = match f {
        "ekf" => run(&Ekf::new(), which, n),
        "ukf" => run(&SigmaPointKf::unscented(1.0, 2.0, -1.0).unwrap(), which, n),
        other => panic!("unknown filter {other} (ekf, ukf)"),
    };
    println!("{f} {which} {n}: output hash {hash:016x}");
}
