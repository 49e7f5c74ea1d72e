//! The two-lane kernel against two scalar EKF steps, bit for bit, and its refusals exactly
//! where a scalar step fails.

use super::*;
use crate::fastmath::lanes::{Best, F2};
use crate::sensor::SensorPose;
use crate::tracking::Ekf;
use crate::tracking::filter::Filter;
use crate::tracking::state::{StateMatrix, StateVector};
use nalgebra::Vector2;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// The scalar reference: [`Ekf::predict`] then [`Ekf::update`], `None` on any error.
fn scalar(
    g: &GaussianState,
    motion: &NearlyConstantVelocity,
    dt: f64,
    z: f64,
    model: &LineArrayModel,
) -> Option<(GaussianState, Innovation<1>)> {
    let ekf = Ekf::new();
    let pred = ekf.predict(g, motion, dt).ok()?;
    let up = ekf.update(&pred, &Vector1::new(z), model).ok()?;
    Some((up.state, up.innovation))
}

fn state_bits(g: &GaussianState) -> Vec<u64> {
    g.mean
        .iter()
        .chain(g.cov.iter())
        .map(|v| v.to_bits())
        .collect()
}

fn innovation_bits(i: &Innovation<1>) -> [u64; 3] {
    [
        i.value[0].to_bits(),
        i.cov[(0, 0)].to_bits(),
        i.nis.to_bits(),
    ]
}

/// One case through the kernel in lanes `L` and through the scalar steps; panics on any
/// difference. Returns whether the kernel computed the pair.
fn check<L: Lanes>(
    states: [GaussianState; 2],
    motion: &NearlyConstantVelocity,
    dt: f64,
    z: f64,
    model: &LineArrayModel,
) -> bool {
    let want = [0, 1].map(|l| scalar(&states[l], motion, dt, z, model));
    let mut got_states = states;
    let got = step_pair::<L>(&mut got_states, motion, dt, z, model);
    match (&want, got) {
        ([Some(a), Some(b)], Some(inn)) => {
            for (l, w) in [a, b].into_iter().enumerate() {
                assert_eq!(
                    state_bits(&got_states[l]),
                    state_bits(&w.0),
                    "lane {l} state: {states:?} dt {dt} z {z} {model:?}"
                );
                assert_eq!(innovation_bits(&inn[l]), innovation_bits(&w.1), "lane {l}");
            }
            true
        }
        (_, None) if want.iter().any(Option::is_none) => {
            for l in 0..2 {
                assert_eq!(state_bits(&got_states[l]), state_bits(&states[l]));
            }
            false
        }
        _ => panic!(
            "kernel {} but scalar {:?}: {states:?} dt {dt} z {z} {model:?}",
            if got.is_some() { "computed" } else { "refused" },
            want.map(|w| w.is_some())
        ),
    }
}

/// A random symmetric positive definite covariance of scale `scale` (m^2 and (m/s)^2),
/// `L L^T` of a random lower factor, symmetrised exactly.
fn covariance(rng: &mut StdRng, scale: f64) -> StateMatrix {
    let mut l = StateMatrix::zeros();
    for i in 0..4 {
        for j in 0..=i {
            l[(i, j)] = if i == j {
                0.1 + rng.random::<f64>()
            } else {
                rng.random::<f64>() - 0.5
            };
        }
    }
    let c = l * l.transpose() * scale;
    (c + c.transpose()) * 0.5
}

fn model(rng: &mut StdRng) -> LineArrayModel {
    let heading = match rng.random_range(0..4) {
        0 => 0.0,
        _ => rng.random_range(-3.2..3.2),
    };
    let pitch = match rng.random_range(0..3) {
        0 => 0.0,
        1 => -0.0,
        _ => rng.random_range(-0.3..0.3),
    };
    let depth = rng.random_range(0.0..300.0);
    let target_depth = if rng.random_bool(0.5) {
        depth
    } else {
        rng.random_range(0.0..300.0)
    };
    let pose = SensorPose {
        t: 0.0,
        position: Vector2::new(rng.random_range(-5e3..5e3), rng.random_range(-5e3..5e3)),
        heading,
        depth,
        pitch,
    };
    let sd = [1e-3, 0.02, 0.3][rng.random_range(0..3)];
    LineArrayModel::new(&pose, target_depth, sd).unwrap()
}

/// A mean relative to the model's sensor: anywhere, on the axis (endfire, ahead or
/// astern), at the sensor itself, or far.
fn mean(rng: &mut StdRng, m: &LineArrayModel, dt: f64) -> StateVector {
    let v = Vector2::new(rng.random_range(-8.0..8.0), rng.random_range(-8.0..8.0));
    // Where the prediction lands: the start is that minus v dt.
    let at = |p: Vector2<f64>| {
        let s = p - v * dt;
        StateVector::new(s.x, s.y, v.x, v.y)
    };
    let axis = Vector2::new(m.axis.x, m.axis.y);
    match rng.random_range(0..8) {
        0 => at(m.sensor + axis * rng.random_range(-2e4..2e4)),
        1 => StateVector::new(m.sensor.x, m.sensor.y, 0.0, 0.0),
        2 => at(m.sensor),
        3 => at(m.sensor + Vector2::new(rng.random_range(-1e9..1e9), 1e9)),
        _ => at(m.sensor + Vector2::new(rng.random_range(-2e4..2e4), rng.random_range(-2e4..2e4))),
    }
}

fn random_case(
    rng: &mut StdRng,
) -> (
    [GaussianState; 2],
    NearlyConstantVelocity,
    f64,
    f64,
    LineArrayModel,
) {
    let m = model(rng);
    let dt = [0.0, 0.0, 1.0, 60.0, rng.random_range(0.0..200.0)][rng.random_range(0..5)];
    let q = [0.0, 1e-6, 1e-3][rng.random_range(0..3)];
    let z = match rng.random_range(0..5) {
        0 => 0.0,
        1 => std::f64::consts::PI,
        _ => rng.random_range(0.0..std::f64::consts::PI),
    };
    let states = [0, 1].map(|_| {
        let scale = match rng.random_range(0..10) {
            0 => 1e-300,
            1 => 1e-12,
            2 => 1e150,
            3 => 1e300,
            _ => 10f64.powf(rng.random_range(0.0..8.0)),
        };
        let mut g = GaussianState::new(mean(rng, &m, dt), covariance(rng, scale));
        match rng.random_range(0..40) {
            0 => g.cov[(1, 1)] = -g.cov[(1, 1)],
            1 => g.cov[(2, 3)] = f64::NAN,
            2 => g.mean[0] = f64::INFINITY,
            3 => g.cov[(0, 1)] = -0.0,
            // Signed zeros where the gain is zero: velocities -0 uncorrelated with the
            // position (with dt = 0 the gain's velocity entries are +-0).
            4..=7 => {
                g.mean[2] = -0.0;
                g.mean[3] = -0.0;
                for i in 0..2 {
                    for j in 2..4 {
                        g.cov[(i, j)] = 0.0;
                        g.cov[(j, i)] = 0.0;
                    }
                }
            }
            _ => {}
        }
        g
    });
    (states, NearlyConstantVelocity::new(q).unwrap(), dt, z, m)
}

fn run_cases<L: Lanes>() {
    let mut rng = StdRng::seed_from_u64(20261221);
    let (mut computed, mut refused) = (0, 0);
    for _ in 0..40_000 {
        let (states, motion, dt, z, m) = random_case(&mut rng);
        if check::<L>(states, &motion, dt, z, &m) {
            computed += 1;
        } else {
            refused += 1;
        }
        // Each lane against the other's copy too (the same state in both lanes, and the
        // mirror pair of the two-hypothesis tracker).
        check::<L>([states[0], states[0]], &motion, dt, z, &m);
        check::<L>(
            [
                states[1],
                crate::tracking::ambiguity::mirror_state(&states[1]),
            ],
            &motion,
            dt,
            z,
            &m,
        );
    }
    // Both outcomes are exercised.
    assert!(computed > 20_000 && refused > 1_000, "{computed} {refused}");
}

#[test]
fn portable_kernel_is_two_scalar_steps_bit_for_bit() {
    run_cases::<F2>();
}

#[test]
fn best_kernel_is_two_scalar_steps_bit_for_bit() {
    run_cases::<Best>();
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[test]
fn avx_kernel_is_two_scalar_steps_bit_for_bit() {
    if !std::arch::is_x86_feature_detected!("avx") {
        return;
    }
    let mut rng = StdRng::seed_from_u64(77);
    let (mut computed, mut refused) = (0, 0);
    for _ in 0..40_000 {
        let (states, motion, dt, z, m) = random_case(&mut rng);
        let mut got = states;
        // SAFETY: AVX is available (checked above).
        let inn = unsafe { step_pair_avx(&mut got, &motion, dt, z, &m) };
        let mut want = states;
        let want_inn = step_pair::<F2>(&mut want, &motion, dt, z, &m);
        check::<F2>(states, &motion, dt, z, &m);
        assert_eq!(inn.is_some(), want_inn.is_some());
        for l in 0..2 {
            assert_eq!(state_bits(&got[l]), state_bits(&want[l]));
        }
        if let (Some(a), Some(b)) = (inn, want_inn) {
            computed += 1;
            for l in 0..2 {
                assert_eq!(innovation_bits(&a[l]), innovation_bits(&b[l]));
            }
        } else {
            refused += 1;
        }
    }
    assert!(computed > 20_000 && refused > 1_000, "{computed} {refused}");
}

#[test]
fn the_ekfs_pair_step_is_the_kernel() {
    let mut rng = StdRng::seed_from_u64(5);
    let mut computed = 0;
    for _ in 0..2000 {
        let (states, motion, dt, z, m) = random_case(&mut rng);
        let (mut a, mut b) = (states, states);
        let ia = Ekf::new().step_cone_pair(&mut a, &motion, dt, z, &m);
        let ib = step_pair::<F2>(&mut b, &motion, dt, z, &m);
        assert_eq!(ia.is_some(), ib.is_some());
        if let (Some(ia), Some(ib)) = (ia, ib) {
            computed += 1;
            for l in 0..2 {
                assert_eq!(state_bits(&a[l]), state_bits(&b[l]));
                assert_eq!(innovation_bits(&ia[l]), innovation_bits(&ib[l]));
            }
        }
    }
    assert!(computed > 1000);
}
