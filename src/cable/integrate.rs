//! Time integrators: adaptive embedded Runge-Kutta pairs with error control (RK4 with an
//! embedded third-order estimate, the default; Dormand-Prince 5(4)) and classical fixed-step
//! RK4 (the seed paper's).
//!
//! Both integrate piecewise between breakpoints (the instants where the tow point
//! acceleration jumps) and output times: a step never crosses one, it is shortened to land on
//! it, and on a breakpoint the first-same-as-last derivative is recomputed with the next
//! piece's formula. A step that produces a non-finite value or an angular rate above the
//! configured bound is a [`Error::Diverged`] naming the time and what to change.
//!
//! Dormand & Prince (1980), "A family of embedded Runge-Kutta formulae", J. Comp. Appl. Math.
//! 6; step-size control with the PI controller of Gustafsson (1991) as in Hairer, Norsett &
//! Wanner, *Solving ODEs I*, sec. II.4 (beta = 0.04, safety 0.9, factor in [0.2, 10]).

// Runge-Kutta stage updates read clearest as indexed loops over the state.
#![allow(clippy::needless_range_loop)]

use crate::error::{Error, Result};

/// A first-order ODE system `y' = f(t, y)`, evaluated with the formula of a given piece of
/// the time axis (see [`crate::ship::Trajectory`]).
pub trait OdeSystem {
    /// State dimension.
    fn dim(&self) -> usize;
    /// Writes `f(t, y)` into `dydt`, using the formula of piece `piece`.
    fn rhs(&mut self, t: f64, piece: usize, y: &[f64], dydt: &mut [f64]);
    /// Checks an accepted state; returns a description of the problem when it is not
    /// physical (the default only checks finiteness).
    fn check(&self, y: &[f64]) -> Option<String> {
        y.iter()
            .position(|v| !v.is_finite())
            .map(|i| format!("state component {i} is not finite"))
    }

    /// True when the system provides the linear solves of [`Method::Implicit`]
    /// ([`OdeSystem::linearize`], [`OdeSystem::factor`], [`OdeSystem::solve`]).
    fn supports_implicit(&self) -> bool {
        false
    }

    /// Records the linearisation point `y` (whose right-hand side was the last evaluated).
    fn linearize(&mut self, _y: &[f64]) {}

    /// Prepares `W = I - hg J~` for the recorded point, `J~` the system's approximation of
    /// its Jacobian.
    fn factor(&mut self, _hg: f64) {}

    /// Solves `W x = b`.
    fn solve(&mut self, b: &[f64], x: &mut [f64]) {
        x.copy_from_slice(b);
    }
}

/// Integration method and its settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Classical RK4 with an embedded third-order error estimate and step-size control (the
    /// default): the "RK4(3)5F" pair, whose fifth stage `f(t + h, y_{n+1})` is the next
    /// step's first (first same as last), so a step costs four evaluations. The third-order
    /// companion uses weights `(1/6, 1/3, 1/3, 0, 1/6)`, giving the error estimate
    /// `h (k4 - k5) / 6`. The propagated solution is RK4's, whose stability region covers the
    /// imaginary axis up to `|h lambda| = 2 sqrt 2`: the chain's fast modes are lightly damped
    /// transverse waves (eigenvalues near the imaginary axis), where fifth-order pairs such
    /// as Dormand-Prince are only marginally stable and need several times more evaluations.
    Adaptive {
        /// Relative tolerance.
        rel_tol: f64,
        /// Absolute tolerance (radians for angles, rad/s for rates).
        abs_tol: f64,
        /// Largest step, s.
        max_step: f64,
    },
    /// Dormand-Prince 5(4) with error control (Hairer's DOPRI5 coefficients).
    Dopri5 {
        /// Relative tolerance.
        rel_tol: f64,
        /// Absolute tolerance (radians for angles, rad/s for rates).
        abs_tol: f64,
        /// Largest step, s.
        max_step: f64,
    },
    /// The second-order, L-stable Rosenbrock-W method ROS2 (Verwer, Spee, Blom & Hundsdorfer
    /// 1999, SIAM J. Sci. Comput. 20) with error control: `gamma = 1 + 1/sqrt 2`,
    /// `W k1 = f(t, y)`, `W k2 = f(t + h, y + h k1) - 2 k1`, `y1 = y + 3/2 h k1 + 1/2 h k2`,
    /// error estimate `h (k1 + k2) / 2` against the embedded first-order `y + h k1`, with
    /// `W = I - gamma h J~`. As a W-method it keeps its order for any approximation `J~` of
    /// the Jacobian; the chain supplies one carrying the stiff tension and drag terms and
    /// solves with it in O(N), so fine chains take steps set by accuracy, not stability.
    Implicit {
        /// Relative tolerance.
        rel_tol: f64,
        /// Absolute tolerance (radians for angles, rad/s for rates).
        abs_tol: f64,
        /// Largest step, s.
        max_step: f64,
    },
    /// Classical fourth-order Runge-Kutta with a fixed step (shortened to land on
    /// breakpoints and output times).
    Rk4 {
        /// Step, s.
        dt: f64,
    },
}

impl Default for Method {
    fn default() -> Self {
        Method::Adaptive {
            rel_tol: 1e-6,
            abs_tol: 1e-6,
            max_step: 10.0,
        }
    }
}

/// Counters of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps (adaptive only).
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
}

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

/// Integrates `sys` from `t0` (state `y0`) through every time in `outputs` (sorted,
/// >= t0), calling `observe(t, y)` at each; `breakpoints` are the kinks of the forcing.
pub fn integrate<S: OdeSystem>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    breakpoints: &[f64],
    outputs: &[f64],
    method: Method,
    mut observe: impl FnMut(f64, &[f64]),
) -> Result<Stats> {
    let n = sys.dim();
    assert_eq!(y0.len(), n, "initial state dimension");
    let mut y = y0.to_vec();
    let mut stats = Stats::default();
    let t_end = outputs.last().copied().unwrap_or(t0);
    // Stops: outputs and breakpoints inside (t0, t_end], merged.
    let mut stops: Vec<(f64, bool)> = outputs.iter().map(|&t| (t, true)).collect();
    stops.extend(
        breakpoints
            .iter()
            .filter(|&&b| b > t0 && b < t_end)
            .map(|&b| (b, false)),
    );
    stops.sort_by(|a, b| a.0.total_cmp(&b.0));
    let piece_of = |t: f64| breakpoints.partition_point(|&b| b <= t);
    let mut t = t0;
    match method {
        Method::Rk4 { dt } => {
            let mut ws = Rk4Work::new(n);
            for &(stop, is_output) in &stops {
                if stop <= t {
                    if is_output && stop == t {
                        observe(t, &y);
                    }
                    continue;
                }
                let piece = piece_of(t);
                let nsteps = ((stop - t) / dt - 1e-9).ceil().max(1.0) as u64;
                let h = (stop - t) / nsteps as f64;
                for i in 0..nsteps {
                    let ts = t + h * i as f64;
                    rk4_step(sys, ts, h, piece, &mut y, &mut ws);
                    stats.steps += 1;
                    stats.rhs_evals += 4;
                    if let Some(reason) = sys.check(&y) {
                        return Err(Error::Diverged {
                            t_s: ts + h,
                            reason,
                            advice: format!(
                                "the fixed RK4 step dt_s = {dt} s is too large for this chain \
                                 (fine chains and fast turns are stiff): reduce [integrator] \
                                 dt_s or use method = \"adaptive\""
                            ),
                        });
                    }
                }
                t = stop;
                if is_output {
                    observe(t, &y);
                }
            }
        }
        Method::Adaptive {
            rel_tol,
            abs_tol,
            max_step,
        } => adaptive(
            sys,
            &mut y,
            t,
            &stops,
            breakpoints,
            Pair::Rk43,
            rel_tol,
            abs_tol,
            max_step,
            &mut stats,
            &mut observe,
        )?,
        Method::Implicit {
            rel_tol,
            abs_tol,
            max_step,
        } => {
            if !sys.supports_implicit() {
                return Err(Error::invalid(
                    "integrator",
                    "method",
                    "this system has no implicit solver; use an explicit method",
                ));
            }
            rosenbrock(
                sys,
                &mut y,
                t,
                &stops,
                breakpoints,
                rel_tol,
                abs_tol,
                max_step,
                &mut stats,
                &mut observe,
            )?
        }
        Method::Dopri5 {
            rel_tol,
            abs_tol,
            max_step,
        } => adaptive(
            sys,
            &mut y,
            t,
            &stops,
            breakpoints,
            Pair::Dopri5,
            rel_tol,
            abs_tol,
            max_step,
            &mut stats,
            &mut observe,
        )?,
    }
    Ok(stats)
}

/// The embedded pairs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pair {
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

/// The next step from `t` towards the stop `stop` with proposed size `h` (capped at
/// `max_step`): the step and whether it lands exactly on the stop. A step that would leave
/// a sliver is halved to split the rest in two. A step below 1e-12 of `t` is an underflow.
fn next_step(t: f64, h: f64, max_step: f64, stop: f64) -> Result<(f64, bool)> {
    let remaining = stop - t;
    let mut hs = h.min(max_step);
    let lands = hs >= remaining * (1.0 - 1e-12);
    if lands {
        hs = remaining;
    } else if hs > 0.5 * remaining {
        hs = 0.5 * remaining;
    }
    if hs <= 1e-12 * t.abs().max(1.0) {
        return Err(Error::StepSizeUnderflow { t_s: t, step_s: hs });
    }
    Ok((hs, lands))
}

/// The adaptive driver shared by both pairs: PI step-size control (Gustafsson 1991) with
/// exponents `0.7/k` and `0.4/k`, safety 0.9, factor limited to [0.2, 5].
#[allow(clippy::too_many_arguments)]
fn adaptive<S: OdeSystem>(
    sys: &mut S,
    y: &mut Vec<f64>,
    mut t: f64,
    stops: &[(f64, bool)],
    breakpoints: &[f64],
    pair: Pair,
    rel_tol: f64,
    abs_tol: f64,
    max_step: f64,
    stats: &mut Stats,
    observe: &mut impl FnMut(f64, &[f64]),
) -> Result<()> {
    let n = y.len();
    let mut ws = DopriWork::new(n);
    let piece_of = |t: f64| breakpoints.partition_point(|&b| b <= t);
    let mut h = 0.0;
    let mut fsal_valid = false;
    let mut err_old = 1.0f64;
    let (alpha, beta) = (0.7 / pair.k(), 0.4 / pair.k());
    for &(stop, is_output) in stops {
        if stop <= t {
            if is_output && stop == t {
                observe(t, y);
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
            observe(t, y);
        }
        // A breakpoint ends the piece: re-evaluate the derivative with the next formula.
        if !is_output || breakpoints.contains(&stop) {
            fsal_valid = false;
        }
    }
    Ok(())
}

/// The ROS2 driver (see [`Method::Implicit`]): two right-hand sides and two linear solves
/// per step; step control `h_new = h min(2, max(0.2, 0.9 err^-1/2))`.
#[allow(clippy::too_many_arguments)]
fn rosenbrock<S: OdeSystem>(
    sys: &mut S,
    y: &mut Vec<f64>,
    mut t: f64,
    stops: &[(f64, bool)],
    breakpoints: &[f64],
    rel_tol: f64,
    abs_tol: f64,
    max_step: f64,
    stats: &mut Stats,
    observe: &mut impl FnMut(f64, &[f64]),
) -> Result<()> {
    const GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;
    let n = y.len();
    let piece_of = |t: f64| breakpoints.partition_point(|&b| b <= t);
    let (mut f0, mut f1) = (vec![0.0; n], vec![0.0; n]);
    let (mut k1, mut k2) = (vec![0.0; n], vec![0.0; n]);
    let (mut tmp, mut ynew) = (vec![0.0; n], vec![0.0; n]);
    let mut h = (max_step * 0.01).min(1.0);
    let mut linearized = false;
    for &(stop, is_output) in stops {
        if stop <= t {
            if is_output && stop == t {
                observe(t, y);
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
            observe(t, y);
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

struct Rk4Work {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4Work {
    fn new(n: usize) -> Self {
        Rk4Work {
            k1: vec![0.0; n],
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            tmp: vec![0.0; n],
        }
    }
}

fn rk4_step<S: OdeSystem>(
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator y'' = -y, exact solution cos t; its W-matrix uses `jscale` times
    /// the exact Jacobian (a W-method keeps its order for any approximation).
    struct Osc {
        jscale: f64,
        hg: f64,
    }
    impl OdeSystem for Osc {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, _p: usize, y: &[f64], d: &mut [f64]) {
            d[0] = y[1];
            d[1] = -y[0];
        }
        fn supports_implicit(&self) -> bool {
            true
        }
        fn factor(&mut self, hg: f64) {
            self.hg = hg * self.jscale;
        }
        fn solve(&mut self, b: &[f64], x: &mut [f64]) {
            // W = [[1, -g], [g, 1]]: det = 1 + g^2.
            let g = self.hg;
            let det = 1.0 + g * g;
            x[0] = (b[0] + g * b[1]) / det;
            x[1] = (b[1] - g * b[0]) / det;
        }
    }

    fn run(method: Method, t_end: f64) -> (f64, Stats) {
        run_with(method, t_end, 1.0)
    }

    fn run_with(method: Method, t_end: f64, jscale: f64) -> (f64, Stats) {
        let mut last = 0.0;
        let mut sys = Osc { jscale, hg: 0.0 };
        let stats = integrate(&mut sys, 0.0, &[1.0, 0.0], &[], &[t_end], method, |_, y| {
            last = y[0];
        })
        .unwrap();
        (last, stats)
    }

    #[test]
    fn rk4_is_fourth_order_on_the_oscillator() {
        // Halving dt divides the error by 2^4 = 16 asymptotically. The error at one instant
        // mixes phase and amplitude errors (their ratio varies with t), so measure the
        // largest error over a grid of instants.
        let max_err = |dt: f64| {
            let outs: Vec<f64> = (1..=40).map(|i| f64::from(i) * 0.25).collect();
            let mut worst = 0.0f64;
            let mut sys = Osc {
                jscale: 1.0,
                hg: 0.0,
            };
            integrate(
                &mut sys,
                0.0,
                &[1.0, 0.0],
                &[],
                &outs,
                Method::Rk4 { dt },
                |t, y| {
                    worst = worst.max((y[0] - t.cos()).abs());
                },
            )
            .unwrap();
            worst
        };
        let order = (max_err(0.05) / max_err(0.025)).log2();
        assert!((order - 4.0).abs() < 0.1, "observed order {order}");
    }

    /// ROS2 is second order for the exact Jacobian and for a wrong one (a W-method): with a
    /// fixed step forced by max_step and loose tolerances, halving the step divides the error
    /// by ~4.
    #[test]
    fn ros2_is_second_order_for_any_jacobian() {
        for jscale in [1.0, 0.3, 0.0] {
            let err = |h: f64| {
                let m = Method::Implicit {
                    rel_tol: 1e3,
                    abs_tol: 1e3,
                    max_step: h,
                };
                (run_with(m, 10.0, jscale).0 - 10f64.cos()).abs()
            };
            let order = (err(0.02) / err(0.01)).log2();
            assert!((order - 2.0).abs() < 0.15, "jscale {jscale}: order {order}");
        }
    }

    #[test]
    fn adaptive_meets_its_tolerance() {
        for tol in [1e-6, 1e-9] {
            let (y, stats) = run(
                Method::Adaptive {
                    rel_tol: tol,
                    abs_tol: tol,
                    max_step: 1.0,
                },
                10.0,
            );
            // Global error accumulates over ~10 / h steps; allow 100 x the local tolerance.
            assert!((y - 10f64.cos()).abs() < 100.0 * tol, "tol {tol}: {y}");
            assert!(stats.steps > 5);
        }
    }
}
