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
//!
//! This module holds the interface ([`OdeSystem`], [`Method`], [`Stats`]), [`integrate`]
//! (the stops, the fixed-step RK4 loop and the dispatch) and the step-landing rule every
//! driver shares; the explicit steps and the adaptive driver of the embedded pairs are in
//! `explicit`, the ROS2 driver in `rosenbrock`.

mod explicit;
mod rosenbrock;

use self::explicit::{Pair, Rk4Work, adaptive, rk4_step};
use self::rosenbrock::rosenbrock;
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
    drive(
        sys,
        t0,
        y0,
        breakpoints,
        stops.into_iter().map(Ok),
        method,
        &mut |t, y| {
            observe(t, y);
            Ok(())
        },
    )
}

/// [`integrate`] through `outputs` produced one at a time (strictly increasing, >= t0),
/// so that no list of them, of the stops or of the states is ever held: `observe(t, y)`
/// at each, its error ending the integration. The stops are the same as [`integrate`]'s
/// (the outputs and the breakpoints inside `(t0, last output)`, merged with an output
/// before a breakpoint at the same time), so the states are bit for bit the same. An
/// output not after the one before is an input error.
pub fn integrate_stream<S: OdeSystem>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    breakpoints: &[f64],
    outputs: impl Iterator<Item = f64>,
    method: Method,
    mut observe: impl FnMut(f64, &[f64]) -> Result<()>,
) -> Result<Stats> {
    let first = breakpoints.partition_point(|&b| b <= t0);
    let stops = Stops {
        outputs: outputs.peekable(),
        breakpoints: &breakpoints[first..],
        last: None,
    };
    drive(sys, t0, y0, breakpoints, stops, method, &mut observe)
}

/// The stops of [`integrate_stream`]: the outputs and the (sorted) breakpoints after `t0`,
/// merged lazily; it ends with the last output.
struct Stops<'a, I: Iterator<Item = f64>> {
    outputs: std::iter::Peekable<I>,
    breakpoints: &'a [f64],
    last: Option<f64>,
}

impl<I: Iterator<Item = f64>> Iterator for Stops<'_, I> {
    type Item = Result<(f64, bool)>;

    fn next(&mut self) -> Option<Self::Item> {
        let o = *self.outputs.peek()?;
        if let Some((&b, rest)) = self.breakpoints.split_first() {
            if b.total_cmp(&o) == std::cmp::Ordering::Less {
                self.breakpoints = rest;
                return Some(Ok((b, false)));
            }
        }
        self.outputs.next();
        let after = self
            .last
            .is_none_or(|l| o.partial_cmp(&l) == Some(std::cmp::Ordering::Greater));
        if !after || o.is_nan() {
            return Some(Err(Error::invalid(
                "simulation",
                "times",
                "output times must increase strictly",
            )));
        }
        self.last = Some(o);
        Some(Ok((o, true)))
    }
}

/// The integration through `stops` (time, is an output), shared by [`integrate`] and
/// [`integrate_stream`].
fn drive<S: OdeSystem>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    breakpoints: &[f64],
    stops: impl Iterator<Item = Result<(f64, bool)>>,
    method: Method,
    observe: &mut impl FnMut(f64, &[f64]) -> Result<()>,
) -> Result<Stats> {
    let n = sys.dim();
    assert_eq!(y0.len(), n, "initial state dimension");
    let mut y = y0.to_vec();
    let mut stats = Stats::default();
    let piece_of = |t: f64| breakpoints.partition_point(|&b| b <= t);
    let mut t = t0;
    match method {
        Method::Rk4 { dt } => {
            let mut ws = Rk4Work::new(n);
            for stop in stops {
                let (stop, is_output) = stop?;
                if stop <= t {
                    if is_output && stop == t {
                        observe(t, &y)?;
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
                    observe(t, &y)?;
                }
            }
        }
        Method::Adaptive {
            rel_tol,
            abs_tol,
            max_step,
        }
        | Method::Dopri5 {
            rel_tol,
            abs_tol,
            max_step,
        } => {
            let pair = match method {
                Method::Dopri5 { .. } => Pair::Dopri5,
                _ => Pair::Rk43,
            };
            adaptive(
                sys,
                &mut y,
                t,
                stops,
                breakpoints,
                pair,
                rel_tol,
                abs_tol,
                max_step,
                &mut stats,
                observe,
            )?
        }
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
                stops,
                breakpoints,
                rel_tol,
                abs_tol,
                max_step,
                &mut stats,
                observe,
            )?
        }
    }
    Ok(stats)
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

    /// The stream of outputs (lazy stops) gives the slice's states bit for bit, with
    /// breakpoints between, on and after the outputs, for every method; a decreasing output
    /// is an error.
    #[test]
    fn streamed_outputs_give_the_same_states() {
        let outs = [0.0, 0.7, 2.0, 2.5, 4.0];
        let bps = [-1.0, 0.0, 0.5, 2.0, 3.0, 4.0, 9.0];
        let tol = 1e-8;
        for method in [
            Method::Rk4 { dt: 0.1 },
            Method::Adaptive {
                rel_tol: tol,
                abs_tol: tol,
                max_step: 0.3,
            },
            Method::Dopri5 {
                rel_tol: tol,
                abs_tol: tol,
                max_step: 0.3,
            },
            Method::Implicit {
                rel_tol: tol,
                abs_tol: tol,
                max_step: 0.3,
            },
        ] {
            let mut sys = Osc {
                jscale: 1.0,
                hg: 0.0,
            };
            let mut a = Vec::new();
            let sa = integrate(&mut sys, 0.0, &[1.0, 0.0], &bps, &outs, method, |t, y| {
                a.push((t.to_bits(), y[0].to_bits(), y[1].to_bits()));
            })
            .unwrap();
            let mut b = Vec::new();
            let mut sys = Osc {
                jscale: 1.0,
                hg: 0.0,
            };
            let sb = integrate_stream(
                &mut sys,
                0.0,
                &[1.0, 0.0],
                &bps,
                outs.iter().copied(),
                method,
                |t, y| {
                    b.push((t.to_bits(), y[0].to_bits(), y[1].to_bits()));
                    Ok(())
                },
            )
            .unwrap();
            assert_eq!(a, b, "{method:?}");
            assert_eq!(sa, sb, "{method:?}");
            assert_eq!(a.len(), outs.len());
            let mut sys = Osc {
                jscale: 1.0,
                hg: 0.0,
            };
            let back = [0.0, 1.0, 0.5];
            let e = integrate_stream(
                &mut sys,
                0.0,
                &[1.0, 0.0],
                &bps,
                back.iter().copied(),
                method,
                |_, _| Ok(()),
            )
            .unwrap_err();
            assert!(e.is_input(), "{e}");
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
