//! Two EKF steps of the line-array tracker computed together: the port and the starboard
//! hypotheses' predict ([`NearlyConstantVelocity`]) and update ([`LineArrayModel`]) on
//! the same cone, lane 0 the port state and lane 1 the starboard one
//! ([`crate::fastmath::lanes`]), for [`Filter::step_cone_pair`](super::Filter::step_cone_pair)
//! of [`Ekf`](super::Ekf).
//!
//! After a turn the two hypotheses of [`crate::tracking::ambiguity`] are no longer mirror
//! images, and each sample runs both filters in full on independent states: the same
//! operations on other numbers, each chain of them (the `atan2` polynomial above all)
//! waiting on its own results. In two lanes the two chains run side by side for the price
//! of one.
//!
//! **The same bits as two scalar steps.** The kernel is the scalar code of
//! [`Ekf::predict`](super::Ekf), [`NearlyConstantVelocity::predict_covariance`],
//! [`Ekf::update`](super::Ekf) with `M = 1` and [`LineArrayModel`]'s `predict`,
//! `jacobian`, `noise` and plain residual, written out entry by entry with every IEEE
//! operation in the scalar order, including the additions to `+0` that start each
//! matrix product's sum (`0 + x` turns a `-0` into `+0`) and the `+ 0` of the off-diagonal
//! process noise:
//!
//! ```text
//! x- = F x,  P- = F P F^T + Q          (the closed form: P_ij + T (..) + T^2 P_(i+2)(j+2) + Q_ij)
//! d = (x-_x - s_x, x-_y - s_y, z_t - z_s),  n = a x d,  |n| (cross_norm),  r2 = |d|^2
//! beta = atan2(|n|, a . d),  H = [(u x d)_x, (u x d)_y, 0, 0] / r2,  u = n / |n|
//! S = sym(H P- H^T + sd^2),  K = P- H^T / S,  nu = z - beta,  NIS = nu nu / S
//! x+ = x- + K nu,  A P = P- - K (P- H^T)^T,  P+ = sym(A P - ((A P) H^T) K^T + (K sd^2) K^T)
//! ```
//!
//! Each scalar branch (the horizontal `cross_norm` shortcut, `u`'s cases, `H = 0` at
//! `|d| = 0`, `atan2`'s octants) is both sides and a select, so a lane's values are the
//! scalar's whatever the other lane does. The scalar checks (the prediction finite, `S`
//! positive and finite, the NIS, `S` and the mean finite, the posterior positive
//! definite: [`crate::tracking::state::is_spd`]'s pivots) are evaluated per lane; if
//! either lane fails any of them the kernel returns `None` and changes nothing, and the
//! caller runs the two scalar steps, which then fail (or not) with their own errors. A
//! kernel step that returns is therefore two scalar steps that succeeded, bit for bit
//! (`tests`: random, endfire, on-axis, huge and tiny states, against
//! [`Filter::predict`](super::Filter::predict) and [`Filter::update`](super::Filter::update),
//! with both lane implementations).

// The index loops follow the scalar code's (and its order of operations) entry by entry.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix1, Vector1};

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
use crate::fastmath::lanes::F2Sse2;
use crate::fastmath::lanes::{Best, LaneMask, Lanes, atan2_lanes};

use super::filter::Innovation;
use super::line_array::LineArrayModel;
use super::ncv::NearlyConstantVelocity;
use super::state::GaussianState;

/// The two EKF steps (module docs) of `states` over `dt` with `motion`, updated with the
/// cone `z` of `model`, in the lanes `L`: the posteriors written into `states` and the two
/// innovations returned, or `None` (and `states` untouched) when a lane fails a check of
/// the scalar filter.
#[inline(always)]
pub(crate) fn step_pair<L: Lanes>(
    states: &mut [GaussianState; 2],
    motion: &NearlyConstantVelocity,
    dt: f64,
    z: f64,
    model: &LineArrayModel,
) -> Option<[Innovation<1>; 2]> {
    let [a, b] = &*states;
    let zero = L::splat(0.0);
    let inf = L::splat(f64::INFINITY);
    let g = |i: usize, j: usize| L::new(a.cov[(i, j)], b.cov[(i, j)]);
    let m = |i: usize| L::new(a.mean[i], b.mean[i]);

    // Predict: NearlyConstantVelocity::propagate and predict_covariance.
    let q = motion.q;
    let (q3, q2, q1) = (
        L::splat(q * dt * dt * dt / 3.0),
        L::splat(q * dt * dt / 2.0),
        L::splat(q * dt),
    );
    let (t, t2) = (L::splat(dt), L::splat(dt * dt));
    let x = [m(0) + t * m(2), m(1) + t * m(3), m(2), m(3)];
    let mut p = [[zero; 4]; 4];
    for i in 0..2 {
        for j in i..2 {
            let v = g(i, j)
                + t * (g(i + 2, j) + g(i, j + 2))
                + t2 * g(i + 2, j + 2)
                + if i == j { q3 } else { zero };
            p[i][j] = v;
            p[j][i] = v;
        }
    }
    for i in 0..2 {
        for j in 2..4 {
            let v = g(i, j) + t * g(i + 2, j) + if j == i + 2 { q2 } else { zero };
            p[i][j] = v;
            p[j][i] = v;
        }
    }
    for i in 2..4 {
        for j in i..4 {
            let v = g(i, j) + if i == j { q1 } else { zero };
            p[i][j] = v;
            p[j][i] = v;
        }
    }
    // `check_finite` of the prediction (its upper triangle holds every value): a sum of
    // `v * 0` is zero exactly when every `v` is finite (any order; a tree here).
    let z4 = |v: [L; 4]| (v[0] * zero + v[1] * zero) + (v[2] * zero + v[3] * zero);
    let fin = (z4(x) + z4(p[0]))
        + (z4([p[1][1], p[1][2], p[1][3], p[2][2]]) + (p[2][3] * zero + p[3][3] * zero));
    let mut ok = fin.eq(zero);

    // The cone model at the predicted mean: the line of sight, its cross product with the
    // axis and that product's norm (`cross_norm`, shared by `predict` and `jacobian`).
    let (ax, ay, az) = (
        L::splat(model.axis.x),
        L::splat(model.axis.y),
        L::splat(model.axis.z),
    );
    let d = [
        x[0] - L::splat(model.sensor.x),
        x[1] - L::splat(model.sensor.y),
        L::splat(model.target_depth_m - model.sensor_depth_m),
    ];
    let n = [
        ay * d[2] - az * d[1],
        az * d[0] - ax * d[2],
        ax * d[1] - ay * d[0],
    ];
    let flat = n[0].eq(zero) & n[1].eq(zero);
    let nz = n[2].abs();
    let short = flat & L::splat(1e-150).le(nz) & nz.le(L::splat(1e150));
    let nn = L::select(short, nz, (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt());
    // Jacobian: u = n / |n| (its horizontal shortcut), zero on the axis; H = 0 at d = 0.
    let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let horizontal = flat & nn.eq(nz);
    let positive = nn.gt(zero);
    let unit = |exact: L, c: L| L::select(positive, L::select(horizontal, exact, c / nn), zero);
    let u = [
        unit(n[0], n[0]),
        unit(n[1], n[1]),
        unit(n[2].signum(), n[2]),
    ];
    let at_sensor = r2.eq(zero);
    let h = [
        L::select(at_sensor, zero, (u[1] * d[2] - u[2] * d[1]) / r2),
        L::select(at_sensor, zero, (u[2] * d[0] - u[0] * d[2]) / r2),
        zero,
        zero,
    ];
    let beta = atan2_lanes(nn, ax * d[0] + ay * d[1] + az * d[2]);
    let nu = L::splat(z) - beta;
    let r = L::splat(model.sd_rad * model.sd_rad);

    // Update: P H^T, S, K, the mean, the Joseph form.
    let mut pht = [zero; 4];
    for i in 0..4 {
        for k in 0..4 {
            pht[i] = pht[i] + p[i][k] * h[k];
        }
    }
    let mut hph = zero;
    for k in 0..4 {
        hph = hph + h[k] * pht[k];
    }
    let s1 = hph + r;
    let s = (s1 + s1) * L::splat(0.5);
    ok = ok & s.gt(zero) & s.lt(inf);
    let sinv = L::splat(1.0) / s;
    let k = [pht[0] * sinv, pht[1] * sinv, pht[2] * sinv, pht[3] * sinv];
    let nis = nu * nu * sinv;
    let mut mean = x;
    for i in 0..4 {
        mean[i] = x[i] + (zero + k[i] * nu);
    }
    let mut ap = [[zero; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            ap[i][j] = p[i][j] - (zero + k[i] * pht[j]);
        }
    }
    let mut aph = [zero; 4];
    for i in 0..4 {
        for c in 0..4 {
            aph[i] = aph[i] + ap[i][c] * h[c];
        }
    }
    let kr = [
        zero + k[0] * r,
        zero + k[1] * r,
        zero + k[2] * r,
        zero + k[3] * r,
    ];
    let sum = |i: usize, j: usize| (ap[i][j] - (zero + aph[i] * k[j])) + (zero + kr[i] * k[j]);
    let mut cov = [[zero; 4]; 4];
    for i in 0..4 {
        for j in i..4 {
            let v = (sum(i, j) + sum(j, i)) * L::splat(0.5);
            cov[i][j] = v;
            cov[j][i] = v;
        }
    }
    let fin = (nis * zero + s * zero) + z4(mean);
    ok = ok & fin.eq(zero) & spd(&cov);
    if !ok.all() {
        return None;
    }

    let [a, b] = states;
    for i in 0..4 {
        mean[i].store(&mut a.mean[i], &mut b.mean[i]);
        for j in 0..4 {
            cov[i][j].store(&mut a.cov[(i, j)], &mut b.cov[(i, j)]);
        }
    }
    let (nu, s, nis) = (nu.to_array(), s.to_array(), nis.to_array());
    let innovation = |l: usize| Innovation {
        value: Vector1::new(nu[l]),
        cov: Matrix1::new(s[l]),
        nis: nis[l],
    };
    Some([innovation(0), innovation(1)])
}

/// [`step_pair`] in the target's best lanes: on x86-64 with AVX (detected at run time)
/// the SSE2 lanes compiled with AVX's three-operand instruction forms (the same IEEE
/// operations, without the register copies of the two-operand SSE2 forms), else
/// [`Best`].
#[inline]
pub(crate) fn step_pair_best(
    states: &mut [GaussianState; 2],
    motion: &NearlyConstantVelocity,
    dt: f64,
    z: f64,
    model: &LineArrayModel,
) -> Option<[Innovation<1>; 2]> {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the processor supports AVX (checked just above).
        return unsafe { step_pair_avx(states, motion, dt, z, model) };
    }
    step_pair::<Best>(states, motion, dt, z, model)
}

/// [`step_pair`] in [`F2Sse2`] lanes, compiled for AVX.
///
/// # Safety
/// The processor must support AVX.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[target_feature(enable = "avx")]
pub(crate) unsafe fn step_pair_avx(
    states: &mut [GaussianState; 2],
    motion: &NearlyConstantVelocity,
    dt: f64,
    z: f64,
    model: &LineArrayModel,
) -> Option<[Innovation<1>; 2]> {
    step_pair::<F2Sse2>(states, motion, dt, z, model)
}

/// [`crate::tracking::state::is_spd`] per lane: every pivot `d_j` of the `L D L^T`
/// factorisation of the lower triangle positive and finite, with the scalar test's
/// operations (a lane that fails a pivot fails, whatever its later values).
#[inline(always)]
fn spd<L: Lanes>(a: &[[L; 4]; 4]) -> L::Mask {
    let zero = L::splat(0.0);
    let inf = L::splat(f64::INFINITY);
    let mut w = [[zero; 4]; 4];
    let mut dinv = [zero; 4];
    let mut ok = zero.eq(zero);
    for j in 0..4 {
        let mut dj = a[j][j];
        for k in 0..j {
            dj = dj - w[j][k] * w[j][k] * dinv[k];
        }
        ok = ok & dj.gt(zero) & dj.lt(inf);
        dinv[j] = L::splat(1.0) / dj;
        for i in j + 1..4 {
            let mut s = a[i][j];
            for k in 0..j {
                s = s - w[i][k] * w[j][k] * dinv[k];
            }
            w[i][j] = s;
        }
    }
    ok
}

#[cfg(test)]
mod tests;
