//! The explicit Runge-Kutta steps (classical RK4, the RK4(3) pair, Dormand-Prince 5(4)) and
//! the adaptive driver of the embedded pairs with its PI step-size control and starting
//! step.

// Runge-Kutta stage updates read clearest as indexed loops over the state.
#![allow(clippy::needless_range_loop)]

use super::{OdeSystem, Stats, next_step};
use crate::error::{Error, Result};

// Dormand-Prince 5(4) coefficients (Dormand & Prince 1980, table 2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients: b (5th order) minus b-hat (4th order).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// The embedded pairs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Pair {
    Rk43,
    Dopri5,
}

impl Pair {
    /// Evaluations per accepted step (first same as last).
    fn evals(self) -> u64 {
        match self {
            Pair::Rk43 => 4,
            Pair::Dopri5 => 6,
        }
    }

    /// Order of the error estimate's leading term, `k` in `err ~ h^k`.
    fn k(self) -> f64 {
        match self {
            Pair::Rk43 => 4.0,
            Pair::Dopri5 => 5.0,
        }
    }
}

/// The adaptive driver shared by both pairs: PI step-size control (Gustafsson 1991) with
/// exponents `0.7/k` and `0.4/k`, safety 0.9, factor limited to [0.2, 5].
#[allow(clippy::too_many_arguments)]
pub(super) fn adaptive<S: OdeSystem>(
    sys: &mut S,
    y: &mut Vec<f64>,
    mut t: f64,
    stops: impl Iterator<Item = Result<(f64, bool)>>,
    breakpoints: &[f64],
    pair: Pair,
    rel_tol: f64,
    abs_tol: f64,
    max_step: f64,
    stats: &mut Stats,
    observe: &mut impl FnMut(f64, &[f64]) -> Result<()>,
) -> Result<()> {
    let n = y.len();
    let mut ws = DopriWork::new(n);
    let piece_of = |t: f64| breakpoints.partition_point(|&b| b <= t);
    let mut h = 0.0;
    let mut fsal_valid = false;
    let mut err_old = 1.0f64;
    let (alpha, beta) = (0.7 / pair.k(), 0.4 / pair.k());
    for stop in stops {
        let (stop, is_output) = stop?;
        if stop <= t {
            if is_output && stop == t {
                observe(t, y)?;
            }
            continue;
        }
        let piece = piece_of(t);
        if !fsal_valid {
            sys.rhs(t, piece, y, &mut ws.k1);
            stats.rhs_evals += 1;
            fsal_valid = true;
        }
        if h == 0.0 {
            h = initial_step(
                sys,
                t,
                piece,
                y,
                &ws.k1,
                rel_tol,
                abs_tol,
                max_step,
                pair.k(),
            );
            stats.rhs_evals += 1;
        }
        while t < stop {
            let (hs, lands) = next_step(t, h, max_step, stop)?;
            let err = match pair {
                Pair::Rk43 => rk43_step(sys, t, hs, piece, y, &mut ws, rel_tol, abs_tol),
                Pair::Dopri5 => dopri_step(sys, t, hs, piece, y, &mut ws, rel_tol, abs_tol),
            };
            stats.rhs_evals += pair.evals();
            if err.is_finite() && err <= 1.0 {
                t = if lands { stop } else { t + hs };
                std::mem::swap(y, &mut ws.ynew);
                std::mem::swap(&mut ws.k1, &mut ws.k7);
                stats.steps += 1;
                if let Some(reason) = sys.check(y) {
                    return Err(Error::Diverged {
                        t_s: t,
                        reason,
                        advice: "tighten [integrator] rel_tol/abs_tol or reduce max_step_s, and \
                                 check the scenario's turn rates and section properties"
                            .to_string(),
                    });
                }
                let e = err.max(1e-10);
                let fac = (0.9 * e.powf(-alpha) * err_old.powf(beta)).clamp(0.2, 5.0);
                err_old = e.max(1e-4);
                let hn = hs * fac;
                // A landing step was shortened to hit the stop: do not let that shrink the
                // next step.
                h = if lands { hn.max(h) } else { hn };
            } else {
                stats.rejected += 1;
                let fac = if err.is_finite() {
                    (0.9 * err.powf(-1.0 / pair.k())).clamp(0.2, 1.0)
                } else {
                    0.1
                };
                h = hs * fac;
            }
        }
        if is_output {
            observe(t, y)?;
        }
        // A breakpoint ends the piece: re-evaluate the derivative with the next formula.
        if !is_output || breakpoints.contains(&stop) {
            fsal_valid = false;
        }
    }
    Ok(())
}

/// One RK4 step with the embedded third-order estimate; `w.k1 = f(t, y)` on entry; writes
/// `w.ynew` and `w.k7 = f(t + h, ynew)`; returns the scaled RMS error norm.
#[allow(clippy::too_many_arguments)]
fn rk43_step<S: OdeSystem>(
    sys: &mut S,
    t: f64,
    h: f64,
    piece: usize,
    y: &[f64],
    w: &mut DopriWork,
    rel_tol: f64,
    abs_tol: f64,
) -> f64 {
    let n = y.len();
    for i in 0..n {
        w.tmp[i] = y[i] + 0.5 * h * w.k1[i];
    }
    sys.rhs(t + 0.5 * h, piece, &w.tmp, &mut w.k2);
    for i in 0..n {
        w.tmp[i] = y[i] + 0.5 * h * w.k2[i];
    }
    sys.rhs(t + 0.5 * h, piece, &w.tmp, &mut w.k3);
    for i in 0..n {
        w.tmp[i] = y[i] + h * w.k3[i];
    }
    sys.rhs(t + h, piece, &w.tmp, &mut w.k4);
    for i in 0..n {
        w.ynew[i] = y[i] + h / 6.0 * (w.k1[i] + 2.0 * (w.k2[i] + w.k3[i]) + w.k4[i]);
    }
    sys.rhs(t + h, piece, &w.ynew, &mut w.k7);
    let mut sum = 0.0;
    for i in 0..n {
        let e = h / 6.0 * (w.k4[i] - w.k7[i]);
        let sc = abs_tol + rel_tol * y[i].abs().max(w.ynew[i].abs());
        sum += (e / sc) * (e / sc);
    }
    (sum / n as f64).sqrt()
}

pub(super) struct Rk4Work {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4Work {
    pub(super) fn new(n: usize) -> Self {
        Rk4Work {
            k1: vec![0.0; n],
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            tmp: vec![0.0; n],
        }
    }
}

pub(super) fn rk4_step<S: OdeSystem>(
    sys: &mut S,
    t: f64,
    h: f64,
    piece: usize,
    y: &mut [f64],
    w: &mut Rk4Work,
) {
    let n = y.len();
    sys.rhs(t, piece, y, &mut w.k1);
    for i in 0..n {
        w.tmp[i] = y[i] + 0.5 * h * w.k1[i];
    }
    sys.rhs(t + 0.5 * h, piece, &w.tmp, &mut w.k2);
    for i in 0..n {
        w.tmp[i] = y[i] + 0.5 * h * w.k2[i];
    }
    sys.rhs(t + 0.5 * h, piece, &w.tmp, &mut w.k3);
    for i in 0..n {
        w.tmp[i] = y[i] + h * w.k3[i];
    }
    sys.rhs(t + h, piece, &w.tmp, &mut w.k4);
    for i in 0..n {
        y[i] += h / 6.0 * (w.k1[i] + 2.0 * w.k2[i] + 2.0 * w.k3[i] + w.k4[i]);
    }
}

struct DopriWork {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    k5: Vec<f64>,
    k6: Vec<f64>,
    k7: Vec<f64>,
    tmp: Vec<f64>,
    ynew: Vec<f64>,
}

impl DopriWork {
    fn new(n: usize) -> Self {
        let z = || vec![0.0; n];
        DopriWork {
            k1: z(),
            k2: z(),
            k3: z(),
            k4: z(),
            k5: z(),
            k6: z(),
            k7: z(),
            tmp: z(),
            ynew: z(),
        }
    }
}

/// One Dormand-Prince step from (t, y) with `w.k1 = f(t, y)`; writes the 5th-order
/// solution to `w.ynew`, `f(t + h, ynew)` to `w.k7`, and returns the scaled RMS error norm.
#[allow(clippy::too_many_arguments)]
fn dopri_step<S: OdeSystem>(
    sys: &mut S,
    t: f64,
    h: f64,
    piece: usize,
    y: &[f64],
    w: &mut DopriWork,
    rel_tol: f64,
    abs_tol: f64,
) -> f64 {
    let n = y.len();
    for i in 0..n {
        w.tmp[i] = y[i] + h * A21 * w.k1[i];
    }
    sys.rhs(t + C2 * h, piece, &w.tmp, &mut w.k2);
    for i in 0..n {
        w.tmp[i] = y[i] + h * (A31 * w.k1[i] + A32 * w.k2[i]);
    }
    sys.rhs(t + C3 * h, piece, &w.tmp, &mut w.k3);
    for i in 0..n {
        w.tmp[i] = y[i] + h * (A41 * w.k1[i] + A42 * w.k2[i] + A43 * w.k3[i]);
    }
    sys.rhs(t + C4 * h, piece, &w.tmp, &mut w.k4);
    for i in 0..n {
        w.tmp[i] = y[i] + h * (A51 * w.k1[i] + A52 * w.k2[i] + A53 * w.k3[i] + A54 * w.k4[i]);
    }
    sys.rhs(t + C5 * h, piece, &w.tmp, &mut w.k5);
    for i in 0..n {
        w.tmp[i] = y[i]
            + h * (A61 * w.k1[i] + A62 * w.k2[i] + A63 * w.k3[i] + A64 * w.k4[i] + A65 * w.k5[i]);
    }
    sys.rhs(t + h, piece, &w.tmp, &mut w.k6);
    for i in 0..n {
        w.ynew[i] = y[i]
            + h * (A71 * w.k1[i] + A73 * w.k3[i] + A74 * w.k4[i] + A75 * w.k5[i] + A76 * w.k6[i]);
    }
    sys.rhs(t + h, piece, &w.ynew, &mut w.k7);
    let mut sum = 0.0;
    for i in 0..n {
        let e = h
            * (E1 * w.k1[i]
                + E3 * w.k3[i]
                + E4 * w.k4[i]
                + E5 * w.k5[i]
                + E6 * w.k6[i]
                + E7 * w.k7[i]);
        let sc = abs_tol + rel_tol * y[i].abs().max(w.ynew[i].abs());
        sum += (e / sc) * (e / sc);
    }
    (sum / n as f64).sqrt()
}

/// Initial step guess (Hairer, Norsett & Wanner, sec. II.4, "starting step size").
#[allow(clippy::too_many_arguments)]
fn initial_step<S: OdeSystem>(
    sys: &mut S,
    t: f64,
    piece: usize,
    y: &[f64],
    f0: &[f64],
    rel_tol: f64,
    abs_tol: f64,
    max_step: f64,
    k: f64,
) -> f64 {
    let n = y.len();
    let sc: Vec<f64> = y.iter().map(|v| abs_tol + rel_tol * v.abs()).collect();
    let norm = |v: &[f64]| -> f64 {
        (v.iter()
            .zip(&sc)
            .map(|(a, s)| (a / s) * (a / s))
            .sum::<f64>()
            / n as f64)
            .sqrt()
    };
    let d0 = norm(y);
    let d1 = norm(f0);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-3
    } else {
        0.01 * d0 / d1
    };
    let h0 = h0.min(max_step);
    let y1: Vec<f64> = y.iter().zip(f0).map(|(a, b)| a + h0 * b).collect();
    let mut f1 = vec![0.0; n];
    sys.rhs(t + h0, piece, &y1, &mut f1);
    let diff: Vec<f64> = f1.iter().zip(f0).map(|(a, b)| (a - b) / h0).collect();
    let d2 = norm(&diff);
    let h1 = if d1.max(d2) <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).powf(1.0 / k)
    };
    (100.0 * h0).min(h1).min(max_step)
}
