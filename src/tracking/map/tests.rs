//! Tests of the `map` module (kept apart from the algorithm).

use super::*;
use crate::tracking::{RunStream, TrackPoint, run_tracker_into, truth};
use nalgebra::DMatrix;

/// A sensor running 140 deg then turning to 20 deg (the benchmark's shape), every 60 s.
fn sensor(t: f64) -> Vector2<f64> {
    let v = 2.5;
    let c1 = units::nautical_deg_to_math_rad(140.0);
    let c2 = units::nautical_deg_to_math_rad(20.0);
    if t <= 720.0 {
        units::unit(c1) * (v * t)
    } else {
        units::unit(c1) * (v * 720.0) + units::unit(c2) * (v * (t - 720.0))
    }
}

fn truth0() -> StateVector {
    StateVector::new(4928.6, 842.0, -1.32, -1.58)
}

/// Bearings of the CV truth from `sensor(t)`, plus `noise(k)` rad, model noise `sd`.
fn bearings(n: usize, sd: f64, noise: impl Fn(usize) -> f64) -> Vec<BearingMeasurement> {
    let x0 = truth0();
    (0..n)
        .map(|k| {
            let t = 60.0 * k as f64;
            let p = Vector2::new(x0[0] + t * x0[2], x0[1] + t * x0[3]);
            let s = sensor(t);
            let z = units::wrap_pi(truth::true_bearing(&p, &s) + noise(k));
            BearingModel::new(s, sd).unwrap().measurement(t, z)
        })
        .collect()
}

/// The whitened residual vector `r(n) = [n; wrap(z_j - h(x_j)) / sd]` and its dense
/// Jacobian, with `x_0 = m0 + L0 n_0`, `x_j = F x_{j-1} + L_j n_j`.
fn whitened(run: &MapRun<'_>, n: &[f64]) -> (Vec<f64>, DMatrix<f64>, Vec<StateVector>) {
    let k = run.samples.len();
    let m = 4 + 4 * k;
    let mut r = n.to_vec();
    let mut jac = DMatrix::<f64>::zeros(m + k, m);
    for i in 0..m {
        jac[(i, i)] = 1.0;
    }
    let l0 = run.p0chol.l();
    let n0 = StateVector::new(n[0], n[1], n[2], n[3]);
    let mut x = run.m0 + l0 * n0;
    let mut d = DMatrix::<f64>::zeros(4, m);
    d.view_mut((0, 0), (4, 4)).copy_from(l0);
    let mut traj = vec![x];
    for (j, s) in run.samples.iter().enumerate() {
        let f = NearlyConstantVelocity::transition(s.dt);
        let lq = s.qchol.as_ref().unwrap().l();
        let nj = StateVector::new(n[4 + 4 * j], n[5 + 4 * j], n[6 + 4 * j], n[7 + 4 * j]);
        x = f * x + lq * nj;
        d = DMatrix::from_fn(4, 4, |a, b| f[(a, b)]) * &d;
        d.view_mut((0, 4 + 4 * j), (4, 4)).copy_from(lq);
        traj.push(x);
        let (res, h) = s.model.residual(s.z, &x, 0.0).unwrap();
        r.push(res / s.model.sd_rad());
        for c in 0..m {
            jac[(m + j, c)] = -(h[0] * d[(0, c)] + h[1] * d[(1, c)]) / s.model.sd_rad();
        }
    }
    (r, jac, traj)
}

/// The whitened coordinates of a trajectory.
fn whiten(run: &MapRun<'_>, traj: &[StateVector]) -> Vec<f64> {
    let mut n = Vec::new();
    let n0 = run
        .p0chol
        .l()
        .solve_lower_triangular(&(traj[0] - run.m0))
        .unwrap();
    n.extend(n0.iter());
    for (j, s) in run.samples.iter().enumerate() {
        let w = traj[j + 1] - NearlyConstantVelocity::transition(s.dt) * traj[j];
        let nj = s
            .qchol
            .as_ref()
            .unwrap()
            .l()
            .solve_lower_triangular(&w)
            .unwrap();
        n.extend(nj.iter());
    }
    n
}

fn setup<'a>(
    config: &'a MapConfig,
    prior: &BearingPrior,
    motion: &NearlyConstantVelocity,
    b: &[BearingMeasurement],
) -> MapRun<'a> {
    let mut run = MapRun::new(config, prior, motion, &b[0]).unwrap();
    for m in &b[1..] {
        run.add(m).unwrap();
    }
    run
}

/// The analytic Jacobian of the whitened residuals against central differences, the
/// cost function against `|r|^2 / 2`, and the smoother's Gauss-Newton step against the
/// dense step `n + delta`, `(J^T J) delta = -J^T r` (`J^T J` includes the identity of
/// the prior and process terms). Central differences with eps = 1e-5 (whitened units:
/// 1e-5 standard deviations) have a truncation error O(eps^2) and a rounding error
/// O(1e-16 |r| / eps) ~ 1e-10, so 1e-5 relative is a safe bound; the smoother and the
/// dense solve are the same linear algebra done two ways, equal to rounding (1e-6
/// relative allows for the conditioning of `J^T J`).
#[test]
fn jacobian_and_gauss_newton_step_match_the_dense_problem() {
    let sd = units::deg_to_rad(1.5);
    let b = bearings(12, sd, |k| 0.02 * (((k * 7) % 5) as f64 - 2.0));
    let prior = BearingPrior::literature(7000.0, 3.0, sd);
    let motion = NearlyConstantVelocity::new(1e-4).unwrap();
    let config = MapConfig::default();
    let mut run = setup(&config, &prior, &motion, &b);
    // A point away from the optimum: the solution perturbed in whitened coordinates.
    let mut n = whiten(&run, run.trajectory());
    for (i, v) in n.iter_mut().enumerate() {
        *v += 0.3 * (((i * 13) % 7) as f64 - 3.0) / 3.0;
    }
    let (r, jac, traj) = whitened(&run, &n);
    let j_dense = 0.5 * r.iter().map(|v| v * v).sum::<f64>();
    let j_run = run.cost(&traj);
    assert!(
        (j_dense - j_run).abs() < 1e-9 * j_dense,
        "{j_dense} vs {j_run}"
    );
    let eps = 1e-5;
    let mut worst = 0.0f64;
    for c in 0..n.len() {
        let mut np = n.clone();
        let mut nm = n.clone();
        np[c] += eps;
        nm[c] -= eps;
        let (rp, _, _) = whitened(&run, &np);
        let (rm, _, _) = whitened(&run, &nm);
        for row in 0..r.len() {
            let fd = (rp[row] - rm[row]) / (2.0 * eps);
            worst = worst.max((fd - jac[(row, c)]).abs() / (1.0 + jac[(row, c)].abs()));
        }
    }
    assert!(worst < 1e-5, "Jacobian vs finite differences: {worst:e}");
    let rv = nalgebra::DVector::from_vec(r.clone());
    let jtj = jac.transpose() * &jac;
    let g = jac.transpose() * rv;
    let delta = jtj.cholesky().unwrap().solve(&(-g));
    let n_new: Vec<f64> = n.iter().zip(delta.iter()).map(|(a, b)| a + b).collect();
    let (_, _, traj_dense) = whitened(&run, &n_new);
    let mut out = Vec::new();
    run.gauss_newton_step(&traj, &mut out).unwrap();
    for (a, b) in out.iter().zip(&traj_dense) {
        let e = (a - b).abs().max();
        assert!(
            e < 1e-6 * (1.0 + b.abs().max()),
            "smoother {a} vs dense {b}"
        );
    }
}

/// Noise-free bearings of a constant-velocity target, tiny process noise and a precise
/// bearing model (sd 0.05 deg): the MAP recovers the truth. The only error left is the
/// prior's pull, of order (posterior sd / prior sd)^2 times the prior's offset
/// (2 km off with a 2 km sd, posterior sd of metres: millimetres), so 1 m in position
/// and 1 mm/s in velocity are generous.
#[test]
fn recovers_a_noise_free_constant_velocity_truth() {
    let sd = units::deg_to_rad(0.05);
    let b = bearings(30, sd, |_| 0.0);
    let prior = BearingPrior::literature(7000.0, units::knots_to_mps(6.0), sd);
    let motion = NearlyConstantVelocity::new(1e-10).unwrap();
    let map = BatchMap::new("map", MapConfig::default()).unwrap();
    let ctx = TrackContext {
        prior: &prior,
        motion: &motion,
        stream: RunStream { seed: 0, run: 0 },
    };
    let mut out: Vec<TrackPoint<1>> = Vec::new();
    run_tracker_into(&map, ctx, &b, &mut out).unwrap();
    let x0 = truth0();
    let t = 60.0 * 29.0;
    let want = StateVector::new(x0[0] + t * x0[2], x0[1] + t * x0[3], x0[2], x0[3]);
    let got = out.last().unwrap().state;
    let pos = (got.position() - Vector2::new(want[0], want[1])).norm();
    let vel = (got.velocity() - Vector2::new(want[2], want[3])).norm();
    assert!(pos < 1.0 && vel < 1e-3, "error {pos} m, {vel} m/s");
}

/// Hard cases end in an estimate or a typed error, never a NaN: bearings across +/-pi
/// (a target due west), a prior range far too short, a huge bearing noise.
#[test]
fn hard_cases_are_nan_free() {
    let sd = units::deg_to_rad(1.5);
    let motion = NearlyConstantVelocity::new(9e-6).unwrap();
    let map = BatchMap::new("map", MapConfig::default()).unwrap();
    let west: Vec<BearingMeasurement> = (0..30)
        .map(|k| {
            let t = 60.0 * k as f64;
            let s = Vector2::new(0.0, 2.5 * t);
            let p = Vector2::new(-5000.0, 1000.0 + t);
            let z = units::wrap_pi(truth::true_bearing(&p, &s) + 0.03 * ((k % 3) as f64 - 1.0));
            BearingModel::new(s, sd).unwrap().measurement(t, z)
        })
        .collect();
    let cases = [
        (west, BearingPrior::literature(5000.0, 2.0, sd)),
        (
            bearings(30, sd, |k| 0.03 * ((k % 3) as f64 - 1.0)),
            BearingPrior::literature(600.0, 0.3, sd),
        ),
        (
            bearings(30, 1.0, |k| 0.9 * ((k % 3) as f64 - 1.0)),
            BearingPrior::literature(5000.0, 2.0, 1.0),
        ),
    ];
    for (b, prior) in &cases {
        let ctx = TrackContext {
            prior,
            motion: &motion,
            stream: RunStream { seed: 0, run: 0 },
        };
        let mut out = Vec::new();
        let ok = run_tracker_into(&map, ctx, b, &mut out).is_ok();
        eprintln!("hard case: ok = {ok}, {} samples", out.len());
        for p in &out {
            assert!(
                p.state
                    .mean
                    .iter()
                    .chain(p.state.cov.iter())
                    .all(|v| v.is_finite())
            );
        }
    }
}
