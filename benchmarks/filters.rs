//! One 30-sample run of the hull benchmark per iteration, for the EKF, the UKF (alpha 1,
//! beta 2, kappa -1; redraw and propagate) and the CKF: initiation from the first bearing,
//! then 29 predict/update steps. The bearings (truth, noise, sensor positions) are generated
//! once, outside the timed loop; the output buffer is reused, so the loop does not allocate.
//!
//! Run with `cargo bench --bench filters`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use towed_tma::ship::{Leg, Schedule, Trajectory, TurnDirection};
use towed_tma::tracking::{
    BearingMeasurement, BearingPrior, Ekf, Filter, NearlyConstantVelocity, SigmaPointKf,
    StateVector, TrackPoint, UpdatePoints, run_bearings_into, truth,
};
use towed_tma::units;

fn hull_bearings() -> (Vec<BearingMeasurement>, BearingPrior) {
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
    let times: Vec<f64> = (0..30).map(|k| 60.0 * k as f64).collect();
    let sensors: Vec<_> = times.iter().map(|&t| ship.state(t).pos).collect();
    let v = units::velocity_from_nautical(units::knots_to_mps(4.0), 220.0);
    let x0 = StateVector::new(4928.6, 842.0, v.x, v.y);
    let motion = NearlyConstantVelocity::new(9e-6).unwrap();
    let sd = units::deg_to_rad(1.5);
    let mut rng = ChaCha8Rng::seed_from_u64(20040601);
    let xs = truth::random_trajectory(&motion, &x0, &times, &mut rng).unwrap();
    let b = truth::bearing_measurements(&times, &xs, &sensors, &sensors, sd, sd, &mut rng).unwrap();
    (
        b,
        BearingPrior::literature(7000.0, units::knots_to_mps(6.0), sd),
    )
}

fn bench_one<F: Filter>(c: &mut Criterion, name: &str, filter: &F) {
    let (bearings, prior) = hull_bearings();
    let motion = NearlyConstantVelocity::new(9e-6).unwrap();
    let mut out: Vec<TrackPoint<1>> = Vec::with_capacity(bearings.len());
    c.bench_function(name, |b| {
        b.iter(|| {
            run_bearings_into(
                black_box(filter),
                &motion,
                black_box(&prior),
                black_box(&bearings),
                &mut out,
            )
            .unwrap();
            black_box(out.last().copied())
        })
    });
}

fn filters(c: &mut Criterion) {
    bench_one(c, "ekf_30_samples", &Ekf::new());
    let ukf = SigmaPointKf::unscented(1.0, 2.0, -1.0).unwrap();
    bench_one(c, "ukf_redraw_30_samples", &ukf);
    bench_one(
        c,
        "ukf_propagate_30_samples",
        &ukf.with_update_points(UpdatePoints::Propagate),
    );
    bench_one(c, "ckf_30_samples", &SigmaPointKf::cubature());
}

criterion_group!(benches, filters);
criterion_main!(benches);
