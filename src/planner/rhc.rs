//! Receding-horizon heading planning: a quadratic program over `H` heading increments,
//! iterated as a sequential convex program (planning.md, formulation 3).
//!
//! # Decision variables
//! The horizon from the decision time `t_d` to the end of the engagement `t_end` is cut into
//! `H` steps of `dt = (t_end - t_d) / H` (H = 10..30; default 17, one per minute in the
//! paper's engagement). The ship's mathematical heading is piecewise linear in time,
//! `phi(t) = phi_k + delta_k (t - t_k) / dt` on step `k`: on each step the ship flies a
//! constant-rate turn of `delta_k` radians (a hold when `delta_k = 0`), so every heading
//! profile is a schedule of legs. The variables are the increments `delta in R^H`; the
//! turn-rate limit is the box `|delta_k| <= delta_max = omega_max dt`.
//!
//! # The array inside the program
//! A QP cannot carry the cable dynamics, so here the array is the **wake-following** model
//! (the chain laid on the ship's own past track, `crate::cable::wake_pose`): with speed `V`
//! and along-cable distances `L_head`, `L_cg`, `L_tail` from the tow point, the array CG at
//! `t` is the ship's position at `t - L_cg / V`, its axis the chord from the track point at
//! `t - L_tail / V` to the one at `t - L_head / V`, and its bend the heading change of the
//! track between those instants. Positions, headings and bends are then smooth closed-form
//! functions of `delta`. The final plan is also evaluated with the planning cable model
//! ([`HeadingPlan::cable_bound_m`]).
//!
//! # The merit function and its linearisation
//! `F(delta) = f(delta) + (rho / H) sum_k (delta_k / delta_max)^2`, with `f` the
//! normalised criterion: `value / value_0` for A (`value_0` that of holding the course) and
//! `(value - value_0) / 4` for D (the per-dimension change of `log det`), and the quadratic
//! turn-rate penalty of weight `rho` ([`RhcSettings::turn_penalty`]) standing for array
//! deformation. At the iterate `delta` the criterion is replaced by its first-order Taylor
//! expansion `f(delta) + g^T d` (the "linearised information gain"), `g` by central
//! differences of the exact criterion with step `1e-6` rad (truncation error
//! `O(1e-12)`, far below the solver's tolerance); the penalty is kept exactly. The QP in the
//! step `d`:
//!
//! ```text
//! minimise    g^T d + (rho / H) sum_k ((delta_k + d_k) / delta_max)^2
//! subject to  -delta_max <= delta_k + d_k <= delta_max        (turn rate)
//!             |d_k| <= Delta                                   (trust region)
//!             n_c^T (p_c + G_c d - m_c) >= R   for every check time c   (keep-out)
//!             a_l^T (p_c + G_c d) <= c_l       for every edge l and c   (sea room)
//! ```
//!
//! where `p_c` is the ship's position at check time `c`, `G_c = dp_c / d delta` (central
//! differences), `m_c` the estimated target there, `n_c` the unit vector from `m_c` to
//! `p_c` and `R` the keep-out range: the keep-out half-plane is the linearisation of
//! `||p - m|| >= R`, which implies it (`||p - m|| >= n^T (p - m)`), so a step feasible for
//! the linearised positions keeps the range. All rows are nonnegative-cone rows; `P` is
//! diagonal. Sizes: `H` variables, `4 H + C (1 + E)` rows for `C` check times and `E` edges.
//!
//! # Sequential convex programming
//! A trust-region loop (Nocedal & Wright 2006, alg. 4.1, with the exact merit `F`): a step
//! is accepted when the exact positions satisfy every constraint and the actual decrease of
//! `F` is at least a tenth of the predicted one; the trust radius `Delta` doubles after a
//! good step that reached it and halves after a poor or rejected one. It stops when `Delta`
//! or the accepted step falls below [`RhcSettings::tolerance_deg`]. `F` is not convex and
//! has several local minima (det J is not monotone along a trajectory, planning.md), so the
//! loop is started from several heading profiles (hold; turns of 90 and 180 deg at the
//! maximum rate to either side) and the best converged feasible result is kept. The outcome
//! is [`Outcome::Solved`] only for a converged, feasible profile; otherwise there is no
//! plan.

use clarabel::solver::SupportedConeT;
use nalgebra::{Matrix4, Vector2};

use super::conic::{ConicProblem, Outcome};
use super::constraints::check_times;
use super::information::{ArraySample, Criterion, Hypothesis, Objective, information};
use super::{Estimate, Planner};
use crate::error::{Error, Result};
use crate::scenario::LegSpec;
use crate::ship::{Schedule, Trajectory, TurnDirection};
use crate::units;

/// Settings of the receding-horizon planner.
#[derive(Debug, Clone, PartialEq)]
pub struct RhcSettings {
    /// Number of heading increments `H` (2..=60; 10..30 recommended; default 17).
    pub steps: usize,
    /// Weight `rho` of the quadratic turn-rate penalty (>= 0; default 0.05).
    pub turn_penalty: f64,
    /// Initial trust radius per increment, degrees (> 0; default 10).
    pub trust_region_deg: f64,
    /// Largest number of QPs per start (default 60).
    pub max_iterations: usize,
    /// Convergence tolerance on the step and the trust radius, degrees (default 0.01).
    pub tolerance_deg: f64,
    /// Start profiles: turn magnitudes in degrees at the maximum rate from the decision
    /// time, each to both sides (0 = hold; default [0, 90, 180]).
    pub seeds_deg: Vec<f64>,
}

impl Default for RhcSettings {
    fn default() -> Self {
        RhcSettings {
            steps: 17,
            turn_penalty: 0.05,
            trust_region_deg: 10.0,
            max_iterations: 60,
            tolerance_deg: 0.01,
            seeds_deg: vec![0.0, 90.0, 180.0],
        }
    }
}

/// A heading profile chosen by the receding-horizon planner.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingPlan {
    /// Solved (converged and feasible), or why there is no plan.
    pub outcome: Outcome,
    /// Knot times `t_d + k dt`, s (H + 1).
    pub knot_times_s: Vec<f64>,
    /// Courses at the knots, nautical degrees (empty without a plan).
    pub courses_deg: Vec<f64>,
    /// Turn rate on each step, deg/min, positive to starboard (empty without a plan).
    pub rates_deg_per_min: Vec<f64>,
    /// Merit `F` (criterion normalised plus penalty) of the plan.
    pub merit: f64,
    /// Predicted end-of-engagement position bound with the wake-following array, m.
    pub bound_m: f64,
    /// The same bound with the planning cable model along the plan, m.
    pub cable_bound_m: Option<f64>,
    /// QPs solved over all starts.
    pub qps: usize,
    legs: Vec<LegSpec>,
}

impl HeadingPlan {
    /// The ship's schedule as `[[ship.legs]]` from t = 0 (the scenario's legs before the
    /// decision time, then one leg per step, consecutive holds merged).
    pub fn legs(&self) -> &[LegSpec] {
        &self.legs
    }
}

/// The heading-increment model of one decision: the ship's track, the wake-following array,
/// the merit function and the constraints as functions of `delta` (module docs).
#[derive(Debug, Clone)]
pub struct HeadingModel {
    t_d: f64,
    dt: f64,
    h: usize,
    speed: f64,
    phi0: f64,
    p0: Vector2<f64>,
    past: Schedule,
    lag_cg: f64,
    lag_head: f64,
    lag_tail: f64,
    times: Vec<f64>,
    checks: Vec<f64>,
    obj: Objective,
    hyps: Vec<Hypothesis>,
    planner: Planner,
    mean: [f64; 4],
    value_0: f64,
    dmax: f64,
    rho: f64,
}

/// Knots of a profile: headings and positions at `t_k`.
struct Track {
    phi: Vec<f64>,
    p: Vec<Vector2<f64>>,
}

impl HeadingModel {
    /// Sets up the model for `planner` from the tracker's estimate.
    pub fn new(planner: &Planner, est: &Estimate, settings: &RhcSettings) -> Result<Self> {
        if !(2..=60).contains(&settings.steps) {
            return Err(Error::invalid(
                "planner",
                "rhc.steps",
                format!("must be an integer in 2..=60 (got {})", settings.steps),
            ));
        }
        if !(settings.turn_penalty.is_finite() && settings.turn_penalty >= 0.0) {
            return Err(Error::invalid(
                "planner",
                "rhc.turn_penalty",
                "must be a finite number >= 0",
            ));
        }
        planner.check_estimate(est)?;
        let t_d = planner.decision_time();
        let t_end = planner.end_time();
        let h = settings.steps;
        let dt = (t_end - t_d) / h as f64;
        let past = planner.prefix_schedule().clone();
        let st = past.state(t_d);
        let speed = past.speed();
        let chain = planner.chain_model();
        let towed = planner.is_towed();
        let (lag_head, lag_cg, lag_tail) = if towed {
            (
                chain.length_to_array_head() / speed,
                chain.length_to_array_cg() / speed,
                chain.total_length() / speed,
            )
        } else {
            (0.0, 0.0, 0.0)
        };
        // Hypotheses along the line of sight from the wake-following array at t_d.
        let sensor_d = past.state(t_d - lag_cg).pos;
        let (obj, hyps) = planner.objective_and_hypotheses_at(est, sensor_d)?;
        let spec = planner.spec();
        let mut model = HeadingModel {
            t_d,
            dt,
            h,
            speed,
            phi0: st.course_math(),
            p0: st.pos,
            past,
            lag_cg,
            lag_head,
            lag_tail,
            times: planner.remaining_times(),
            checks: check_times(t_d, t_end, planner.sample_times_all()),
            obj,
            hyps,
            planner: planner.clone(),
            mean: [est.mean[0], est.mean[1], est.mean[2], est.mean[3]],
            value_0: 1.0,
            dmax: units::deg_per_min_to_rad_per_s(spec.max_turn_rate_deg_per_min) * dt,
            rho: settings.turn_penalty,
        };
        let v0 = model.criterion(&vec![0.0; h]);
        if !v0.is_finite() {
            return Err(Error::NotPositiveDefinite {
                context: "planner: information along the held course".into(),
            });
        }
        model.value_0 = v0;
        Ok(model)
    }

    /// Number of increments `H`.
    pub fn steps(&self) -> usize {
        self.h
    }

    /// Step length `dt`, s.
    pub fn step_s(&self) -> f64 {
        self.dt
    }

    /// Largest increment `omega_max dt`, radians.
    pub fn max_increment(&self) -> f64 {
        self.dmax
    }

    fn track(&self, delta: &[f64]) -> Track {
        let mut phi = Vec::with_capacity(self.h + 1);
        let mut p = Vec::with_capacity(self.h + 1);
        phi.push(self.phi0);
        p.push(self.p0);
        for (k, &d) in delta.iter().enumerate() {
            let next = self.step_pos(p[k], phi[k], d, self.dt);
            p.push(next);
            phi.push(phi[k] + d);
        }
        Track { phi, p }
    }

    fn step_pos(&self, p: Vector2<f64>, phi: f64, d: f64, s: f64) -> Vector2<f64> {
        let w = d / self.dt;
        if (w * s).abs() < 1e-12 {
            p + units::unit(phi + 0.5 * w * s) * (self.speed * s)
        } else {
            let (s0, c0) = phi.sin_cos();
            let (s1, c1) = (phi + w * s).sin_cos();
            p + Vector2::new(s1 - s0, c0 - c1) * (self.speed / w)
        }
    }

    /// Ship position and mathematical heading at `t` along the profile (the scenario's track
    /// before `t_d`, the last heading held after the horizon).
    fn at(&self, tr: &Track, delta: &[f64], t: f64) -> (Vector2<f64>, f64) {
        if t < self.t_d {
            let s = self.past.state(t);
            return (s.pos, s.course_math());
        }
        let k = (((t - self.t_d) / self.dt).floor() as usize).min(self.h);
        let s = t - (self.t_d + k as f64 * self.dt);
        if k == self.h {
            return (
                tr.p[k] + units::unit(tr.phi[k]) * (self.speed * s),
                tr.phi[k],
            );
        }
        (
            self.step_pos(tr.p[k], tr.phi[k], delta[k], s),
            tr.phi[k] + delta[k] * s / self.dt,
        )
    }

    /// The wake-following array at the remaining sample times.
    pub fn samples(&self, delta: &[f64]) -> Vec<ArraySample> {
        let tr = self.track(delta);
        self.times
            .iter()
            .map(|&t| {
                let (cg, ph_cg) = self.at(&tr, delta, t - self.lag_cg);
                if self.lag_tail == 0.0 {
                    return ArraySample {
                        t,
                        cg,
                        heading: ph_cg,
                        bend: 0.0,
                    };
                }
                let (head, ph_h) = self.at(&tr, delta, t - self.lag_head);
                let (tail, ph_t) = self.at(&tr, delta, t - self.lag_tail);
                let d = head - tail;
                ArraySample {
                    t,
                    cg,
                    heading: d.y.atan2(d.x),
                    bend: units::wrap_pi(ph_h - ph_t).abs(),
                }
            })
            .collect()
    }

    fn increments(&self, delta: &[f64]) -> Vec<Matrix4<f64>> {
        let s = self.samples(delta);
        let wm = self.planner.weight_model();
        self.hyps
            .iter()
            .map(|h| information(&h.state, self.t_d, &s, &wm, self.planner.sigma()))
            .collect()
    }

    fn criterion(&self, delta: &[f64]) -> f64 {
        self.obj.value(&self.increments(delta))
    }

    /// Predicted end-of-engagement position bound of a profile (wake-following array), m.
    pub fn bound_m(&self, delta: &[f64]) -> f64 {
        self.obj.bound_m(&self.increments(delta))
    }

    fn normalised(&self, v: f64) -> f64 {
        match self.obj.criterion() {
            Criterion::A => v / self.value_0,
            Criterion::D => (v - self.value_0) / 4.0,
        }
    }

    fn penalty(&self, delta: &[f64]) -> f64 {
        self.rho / self.h as f64 * delta.iter().map(|d| (d / self.dmax).powi(2)).sum::<f64>()
    }

    /// The merit `F(delta)` (module docs); `+inf` when the information does not factorise.
    pub fn merit(&self, delta: &[f64]) -> f64 {
        self.normalised(self.criterion(delta)) + self.penalty(delta)
    }

    fn check_positions(&self, delta: &[f64]) -> Vec<Vector2<f64>> {
        let tr = self.track(delta);
        self.checks
            .iter()
            .map(|&t| self.at(&tr, delta, t).0)
            .collect()
    }

    fn target(&self, t: f64) -> Vector2<f64> {
        let tau = t - self.t_d;
        Vector2::new(
            self.mean[0] + tau * self.mean[2],
            self.mean[1] + tau * self.mean[3],
        )
    }

    /// Total constraint violation of a profile, m (0 when feasible): keep-out shortfall and
    /// distance outside the sea room, summed over check times, plus any turn-rate excess
    /// (radians times 1e6).
    pub fn violation(&self, delta: &[f64]) -> f64 {
        let spec = self.planner.spec();
        let mut v: f64 = delta
            .iter()
            .map(|d| (d.abs() - self.dmax * (1.0 + 1e-12)).max(0.0) * 1e6)
            .sum();
        for (p, &t) in self.check_positions(delta).iter().zip(&self.checks) {
            v += (spec.keep_out_m - (p - self.target(t)).norm()).max(0.0);
            if let Some(room) = self.planner.sea_room() {
                v += (-room.margin(*p)).max(0.0);
            }
        }
        v
    }

    /// Builds the linearised QP at `delta` with trust radius `trust` (radians).
    pub fn qp(&self, delta: &[f64], trust: f64) -> Qp {
        let h = self.h;
        let eps = 1e-6;
        let mut g = vec![0.0; h];
        let mut jac: Vec<Vec<Vector2<f64>>> = vec![vec![Vector2::zeros(); h]; self.checks.len()];
        for j in 0..h {
            let mut dp = delta.to_vec();
            let mut dm = delta.to_vec();
            dp[j] += eps;
            dm[j] -= eps;
            g[j] = (self.normalised(self.criterion(&dp)) - self.normalised(self.criterion(&dm)))
                / (2.0 * eps);
            let (pp, pm) = (self.check_positions(&dp), self.check_positions(&dm));
            for c in 0..self.checks.len() {
                jac[c][j] = (pp[c] - pm[c]) / (2.0 * eps);
            }
        }
        let curv = 2.0 * self.rho / (h as f64 * self.dmax * self.dmax);
        let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
        for j in 0..h {
            let mut e = vec![0.0; h];
            e[j] = 1.0;
            rows.push((e.clone(), self.dmax - delta[j]));
            rows.push((e.clone(), trust));
            let neg: Vec<f64> = e.iter().map(|v| -v).collect();
            rows.push((neg.clone(), self.dmax + delta[j]));
            rows.push((neg, trust));
        }
        let spec = self.planner.spec();
        // A hair of margin so that rounding in the leg schedule cannot touch the boundary.
        let r_keep = spec.keep_out_m * (1.0 + 1e-9) + 1e-6;
        let pos = self.check_positions(delta);
        for (c, &t) in self.checks.iter().enumerate() {
            let rel = pos[c] - self.target(t);
            let r = rel.norm();
            if spec.keep_out_m > 0.0 && r > 0.0 {
                let n = rel / r;
                rows.push(((0..h).map(|j| -n.dot(&jac[c][j])).collect(), r - r_keep));
            }
            if let Some(room) = self.planner.sea_room() {
                for (a, cl) in room.half_planes() {
                    rows.push((
                        (0..h).map(|j| a.dot(&jac[c][j])).collect(),
                        cl - 1e-6 - a.dot(&pos[c]),
                    ));
                }
            }
        }
        Qp {
            p_diag: vec![curv; h],
            q: (0..h).map(|j| g[j] + curv * delta[j]).collect(),
            rows,
        }
    }

    /// The legs of a profile from t = 0.
    fn legs(&self, delta: &[f64]) -> Vec<LegSpec> {
        let mut legs = super::legs_before(
            self.planner.initial_course_deg(),
            self.planner.scenario_legs(),
            self.t_d,
        );
        let mut phi = self.phi0;
        for &d in delta {
            phi += d;
            let deg = units::rad_to_deg(d.abs());
            if deg < 1e-7 {
                match legs.last_mut() {
                    Some(LegSpec::Hold { duration_s }) => *duration_s += self.dt,
                    _ => legs.push(LegSpec::Hold {
                        duration_s: self.dt,
                    }),
                }
            } else {
                legs.push(LegSpec::Turn {
                    to_course_deg: units::math_rad_to_nautical_deg(phi),
                    rate_deg_per_min: deg / self.dt * 60.0,
                    direction: if d > 0.0 {
                        TurnDirection::Port
                    } else {
                        TurnDirection::Starboard
                    },
                });
            }
        }
        let rest = self.planner.simulation_end() - (self.t_d + self.h as f64 * self.dt);
        if rest > 1e-9 {
            match legs.last_mut() {
                Some(LegSpec::Hold { duration_s }) => *duration_s += rest,
                _ => legs.push(LegSpec::Hold { duration_s: rest }),
            }
        }
        legs
    }
}

/// One QP of the iteration: minimise `1/2 d^T diag(p) d + q^T d` subject to `a^T d <= b`
/// for each row `(a, b)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Qp {
    /// Diagonal of `P`.
    pub p_diag: Vec<f64>,
    /// Linear cost.
    pub q: Vec<f64>,
    /// Inequality rows `(a, b)`: `a . d <= b`.
    pub rows: Vec<(Vec<f64>, f64)>,
}

impl Qp {
    /// The objective at `d`.
    pub fn objective(&self, d: &[f64]) -> f64 {
        d.iter()
            .zip(&self.p_diag)
            .zip(&self.q)
            .map(|((x, p), q)| 0.5 * p * x * x + q * x)
            .sum()
    }

    /// The largest row violation `max(a . d - b, 0)`.
    pub fn infeasibility(&self, d: &[f64]) -> f64 {
        self.rows
            .iter()
            .map(|(a, b)| a.iter().zip(d).map(|(x, y)| x * y).sum::<f64>() - b)
            .fold(0.0, f64::max)
    }

    /// Solves with Clarabel (nonnegative cone rows, diagonal `P`).
    pub fn solve(&self) -> Result<(Outcome, Vec<f64>)> {
        let n = self.q.len();
        let mut pr = ConicProblem::new(n);
        for (j, &p) in self.p_diag.iter().enumerate() {
            pr.p(j, j, p);
            pr.q(j, self.q[j]);
        }
        let r0 = pr.cone(SupportedConeT::NonnegativeConeT(self.rows.len()));
        for (i, (a, b)) in self.rows.iter().enumerate() {
            for (j, &v) in a.iter().enumerate() {
                pr.a(r0 + i, j, v);
            }
            pr.b(r0 + i, *b);
        }
        let s = pr.solve()?;
        Ok((s.outcome, s.x))
    }
}

/// One SCP run's result.
struct Run {
    delta: Vec<f64>,
    merit: f64,
    feasible: bool,
    converged: bool,
    qps: usize,
}

fn scp(model: &HeadingModel, start: Vec<f64>, s: &RhcSettings) -> Result<Run> {
    let tol = units::deg_to_rad(s.tolerance_deg);
    let mut delta = start;
    let mut f = model.merit(&delta);
    let mut viol = model.violation(&delta);
    let mut trust = units::deg_to_rad(s.trust_region_deg).min(model.dmax.max(tol));
    let mut qps = 0;
    let mut converged = false;
    for _ in 0..s.max_iterations {
        let qp = model.qp(&delta, trust);
        let (outcome, d) = qp.solve()?;
        qps += 1;
        if outcome != Outcome::Solved {
            trust *= 0.5;
            if trust < tol {
                break;
            }
            continue;
        }
        let cand: Vec<f64> = delta
            .iter()
            .zip(&d)
            .map(|(x, y)| (x + y).clamp(-model.dmax, model.dmax))
            .collect();
        let step = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let pred = -qp.objective(&d) + qp.objective(&vec![0.0; d.len()]);
        let fc = model.merit(&cand);
        let vc = model.violation(&cand);
        let accept = if viol > 0.0 {
            vc < viol
        } else {
            vc == 0.0 && fc.is_finite() && f - fc >= 0.1 * pred.max(0.0) && f - fc >= 0.0
        };
        if accept {
            let ratio = if pred > 0.0 { (f - fc) / pred } else { 1.0 };
            delta = cand;
            f = fc;
            viol = vc;
            if ratio > 0.75 && step >= 0.99 * trust {
                trust = (2.0 * trust).min(2.0 * model.dmax);
            } else if ratio < 0.25 {
                trust *= 0.5;
            }
            if viol == 0.0 && step < tol {
                converged = true;
                break;
            }
        } else {
            trust = 0.5 * step.min(trust);
        }
        if trust < tol {
            converged = viol == 0.0;
            break;
        }
    }
    Ok(Run {
        delta,
        merit: f,
        feasible: viol == 0.0,
        converged,
        qps,
    })
}

/// Plans a heading profile over the horizon by sequential convex programming (module docs).
pub fn plan_headings(planner: &Planner, est: &Estimate, s: &RhcSettings) -> Result<HeadingPlan> {
    let model = HeadingModel::new(planner, est, s)?;
    let h = model.steps();
    let mut starts = Vec::new();
    for &mag in &s.seeds_deg {
        let total = units::deg_to_rad(mag.abs());
        for sign in [1.0, -1.0] {
            let mut left = total;
            let d: Vec<f64> = (0..h)
                .map(|_| {
                    let x = left.min(model.dmax);
                    left -= x;
                    sign * x
                })
                .collect();
            if !starts.contains(&d) {
                starts.push(d);
            }
        }
    }
    let mut qps = 0;
    let mut best: Option<Run> = None;
    let mut any_feasible = false;
    for st in starts {
        let run = scp(&model, st, s)?;
        qps += run.qps;
        any_feasible |= run.feasible;
        if run.feasible && run.converged && best.as_ref().is_none_or(|b| run.merit < b.merit) {
            best = Some(run);
        }
    }
    let knots: Vec<f64> = (0..=h).map(|k| model.t_d + k as f64 * model.dt).collect();
    // Increments below a thousandth of a degree are the iteration's noise: hold instead
    // (kept only if the profile stays feasible).
    let best = best.map(|mut run| {
        let tiny = units::deg_to_rad(1e-3);
        let snapped: Vec<f64> = run
            .delta
            .iter()
            .map(|&d| if d.abs() < tiny { 0.0 } else { d })
            .collect();
        if model.violation(&snapped) == 0.0 {
            run.merit = model.merit(&snapped);
            run.delta = snapped;
        }
        run
    });
    let Some(run) = best else {
        return Ok(HeadingPlan {
            outcome: if any_feasible {
                Outcome::NotConverged
            } else {
                Outcome::Infeasible
            },
            knot_times_s: knots,
            courses_deg: Vec::new(),
            rates_deg_per_min: Vec::new(),
            merit: f64::NAN,
            bound_m: f64::NAN,
            cable_bound_m: None,
            qps,
            legs: Vec::new(),
        });
    };
    let legs = model.legs(&run.delta);
    // The plan as a schedule must pass the planner's own constraint checks.
    let schedule = planner.schedule_from_legs(&legs)?;
    let max_rate = run
        .delta
        .iter()
        .map(|d| units::rad_to_deg(d.abs()) / model.dt * 60.0)
        .fold(0.0, f64::max);
    if planner.violation(&schedule, max_rate, est).is_some() {
        return Ok(HeadingPlan {
            outcome: Outcome::Infeasible,
            knot_times_s: knots,
            courses_deg: Vec::new(),
            rates_deg_per_min: Vec::new(),
            merit: f64::NAN,
            bound_m: f64::NAN,
            cable_bound_m: None,
            qps,
            legs: Vec::new(),
        });
    }
    let mut phi = model.phi0;
    let mut courses = vec![units::math_rad_to_nautical_deg(phi)];
    for &d in &run.delta {
        phi += d;
        courses.push(units::math_rad_to_nautical_deg(phi));
    }
    let cable_bound_m = planner
        .evaluate_schedule(est, &schedule)
        .ok()
        .map(|e| e.bound_m);
    Ok(HeadingPlan {
        outcome: Outcome::Solved,
        knot_times_s: knots,
        courses_deg: courses,
        rates_deg_per_min: run
            .delta
            .iter()
            .map(|d| -units::rad_to_deg(*d) / model.dt * 60.0)
            .collect(),
        merit: run.merit,
        bound_m: model.bound_m(&run.delta),
        cable_bound_m,
        qps,
        legs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_variable_qp_matches_a_fine_grid() {
        // A QP shaped like one SCP step: a linear gain, the turn-rate penalty, the box and two
        // linearised keep-out half-planes that cut the corner the gain points to.
        let qp = Qp {
            p_diag: vec![0.4, 0.4],
            q: vec![-1.0, -0.6],
            rows: vec![
                (vec![1.0, 0.0], 1.0),
                (vec![-1.0, 0.0], 1.0),
                (vec![0.0, 1.0], 1.0),
                (vec![0.0, -1.0], 1.0),
                (vec![0.8, 0.6], 0.7),
                (vec![0.3, 1.0], 0.9),
            ],
        };
        let (outcome, d) = qp.solve().unwrap();
        assert_eq!(outcome, Outcome::Solved);
        assert!(qp.infeasibility(&d) < 1e-8);
        let opt = qp.objective(&d);
        // Grid of step h over the box: every feasible grid point is no better than the
        // optimum, and the best is within |grad| h sqrt(2) of it (|grad| <= 1.6 here).
        let m = 2000;
        let h = 2.0 / m as f64;
        let mut best = f64::INFINITY;
        for i in 0..=m {
            for j in 0..=m {
                let x = [-1.0 + i as f64 * h, -1.0 + j as f64 * h];
                if qp.infeasibility(&x) <= 0.0 {
                    best = best.min(qp.objective(&x));
                }
            }
        }
        assert!(opt <= best + 1e-9, "{opt} {best}");
        assert!(best - opt <= 1.6 * h * 2f64.sqrt(), "{opt} {best}");
        // Infeasible rows are reported as such.
        let mut bad = qp.clone();
        bad.rows.push((vec![-1.0, -1.0], -3.0));
        assert_eq!(bad.solve().unwrap().0, Outcome::Infeasible);
    }
}
