//! The Rosenbrock-W driver of [`super::Method::Implicit`] (ROS2).

// Runge-Kutta stage updates read clearest as indexed loops over the state.
#![allow(clippy::needless_range_loop)]

use super::{OdeSystem, Stats, next_step};
use crate::error::{Error, Result};

/// The ROS2 driver (see [`super::Method::Implicit`]): two right-hand sides and two linear solves
/// per step; step control `h_new = h min(2, max(0.2, 0.9 err^-1/2))`.
#[allow(clippy::too_many_arguments)]
pub(super) fn rosenbrock<S: OdeSystem>(
    sys: &mut S,
    y: &mut Vec<f64>,
    mut t: f64,
    stops: impl Iterator<Item = Result<(f64, bool)>>,
    breakpoints: &[f64],
    rel_tol: f64,
    abs_tol: f64,
    max_step: f64,
    stats: &mut Stats,
    observe: &mut impl FnMut(f64, &[f64]) -> Result<()>,
) -> Result<()> {
    const GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;
    let n = y.len();
    let piece_of = |t: f64| breakpoints.partition_point(|&b| b <= t);
    let (mut f0, mut f1) = (vec![0.0; n], vec![0.0; n]);
    let (mut k1, mut k2) = (vec![0.0; n], vec![0.0; n]);
    let (mut tmp, mut ynew) = (vec![0.0; n], vec![0.0; n]);
    let mut h = (max_step * 0.01).min(1.0);
    let mut linearized = false;
    for stop in stops {
        let (stop, is_output) = stop?;
        if stop <= t {
            if is_output && stop == t {
                observe(t, y)?;
            }
            continue;
        }
        let piece = piece_of(t);
        while t < stop {
            if !linearized {
                sys.rhs(t, piece, y, &mut f0);
                stats.rhs_evals += 1;
                sys.linearize(y);
                linearized = true;
            }
            let (hs, lands) = next_step(t, h, max_step, stop)?;
            sys.factor(GAMMA * hs);
            sys.solve(&f0, &mut k1);
            for i in 0..n {
                tmp[i] = y[i] + hs * k1[i];
            }
            sys.rhs(t + hs, piece, &tmp, &mut f1);
            stats.rhs_evals += 1;
            for i in 0..n {
                f1[i] -= 2.0 * k1[i];
            }
            sys.solve(&f1, &mut k2);
            let mut sum = 0.0;
            for i in 0..n {
                ynew[i] = y[i] + hs * (1.5 * k1[i] + 0.5 * k2[i]);
                let e = 0.5 * hs * (k1[i] + k2[i]);
                let sc = abs_tol + rel_tol * y[i].abs().max(ynew[i].abs());
                sum += (e / sc) * (e / sc);
            }
            let err = (sum / n as f64).sqrt();
            if err.is_finite() && err <= 1.0 {
                t = if lands { stop } else { t + hs };
                std::mem::swap(y, &mut ynew);
                stats.steps += 1;
                linearized = false;
                if let Some(reason) = sys.check(y) {
                    return Err(Error::Diverged {
                        t_s: t,
                        reason,
                        advice: "tighten [integrator] rel_tol/abs_tol or reduce max_step_s"
                            .to_string(),
                    });
                }
                let fac = (0.9 * err.max(1e-10).powf(-0.5)).clamp(0.2, 2.0);
                let hn = hs * fac;
                h = if lands { hn.max(h) } else { hn };
            } else {
                stats.rejected += 1;
                let fac = if err.is_finite() {
                    (0.9 * err.powf(-0.5)).clamp(0.2, 1.0)
                } else {
                    0.1
                };
                h = hs * fac;
            }
        }
        if is_output {
            observe(t, y)?;
        }
    }
    Ok(())
}
