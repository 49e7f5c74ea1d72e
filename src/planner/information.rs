//! Bearing information of a planned leg, the towed array's measurement weights, range
//! hypotheses, and the design criteria.
//!
//! # Information of one bearing
//! The target state is `x = [p; v] = [x, y, vx, vy]` at the **reference time** `t_ref`,
//! which the planner takes to be the decision time (the time of the tracker's estimate,
//! whose covariance `P` gives the prior information `J_0 = P^-1` there). A bearing taken at
//! `t_k` from the array centre `s_k` sees the target at `p + tau_k v`, `tau_k = t_k - t_ref`;
//! with `d = p + tau_k v - s_k`, `r = |d|` and `u = (-d_y, d_x) / r` (the unit vector
//! perpendicular to the line of sight), the gradient of the bearing with respect to `x` is
//!
//! ```text
//! h_k = [u; tau_k u] / r_k         (docs/planning.md, *Information of a planned leg*)
//! ```
//!
//! (the sign of the bearing convention does not matter: only `h h^T` enters). A plan
//! collects `M = sum_k w_k h_k h_k^T / sigma^2`, with `sigma` the bearing noise at broadside
//! (`[sensor] bearing_sigma_deg`) and `w_k in [0, 1]` the towed array's weight, and the
//! predicted information at `t_ref` is `J = J_0 + M` (the Cramer-Rao bound of a
//! deterministic constant-velocity target: process noise is left out so that information
//! stays additive over samples and candidates, which the convex programs need; with the
//! benchmark's `q = 9e-6 m^2/s^3` the bound at the end of the engagement is about a fifth
//! lower than the one with process noise, docs/tracking.md, *The PCRLB*).
//!
//! # The bound at the end of the engagement
//! The position at the last sample time `t_end` is `p + T v`, `T = t_end - t_ref`, so the
//! position-error covariance there is `K^T J^-1 K` with `K = [I_2; T I_2]` (4 x 2), and the
//! predicted position-error bound is `sqrt(trace(K^T J^-1 K))` metres: the A-optimal
//! criterion on the end-time position block (Sagnol 2011 writes A-optimality on a
//! parameter subsystem exactly this way). The D-optimal criterion is `-log det J`
//! (Boyd & Vandenberghe 2004, sec. 7.5).
//!
//! # The towed array's weights
//! `w_k = b_k e_k` with
//!
//! - the **bend factor** `b_k = exp(-(Phi_k / Phi_0)^2)`: `Phi_k` is the array's total bend
//!   (the angle between its tangents at head and tail) estimated from the cable model's
//!   link angles `theta_j` of the `n` array links as `Phi = (max_j theta_j - min_j theta_j)
//!   n / (n - 1)`, exact for a uniformly curved array (link `j`'s chord has the direction of
//!   the arc's tangent at the link's middle, so `n` links span `(n - 1) / n` of the bend),
//!   which keeps the measure comparable between a coarse planning model and a fine one.
//!   `Phi_0` (`[planner] bend_spread0_deg`, default 10 deg) is the bend at which the
//!   weight has fallen to `1/e`: a 274 m array bent uniformly by 10 deg has a sagitta of
//!   `L Phi / 8 = 6 m`, several acoustic wavelengths, so its beams are smeared. A one-link
//!   array cannot bend (`Phi = 0`).
//! - the **endfire factor** `e_k = max(sin^2 beta_k, e_min)`: a line array measures the
//!   conical angle `beta` between its axis and the line of sight with noise roughly constant
//!   in `cos beta` (docs/tracking.md, *Towed line arrays*), so the bearing noise is
//!   `sigma / |sin beta|` and the
//!   information scales with `sin^2 beta`; the floor `e_min` (`[planner] endfire_floor`,
//!   default 0.05, i.e. `beta` about 13 deg) stands for the residual resolution near endfire
//!   and keeps the weight from vanishing.
//!
//! # Range hypotheses
//! Before the manoeuvre the range is poorly known, and the information of a leg depends on
//! it (`h_k` scales with `1 / r_k`). The criterion is therefore averaged over a few target
//! hypotheses drawn deterministically from the estimate: with the line of sight `e` from the
//! array to the estimated position at `t_ref`, the range standard deviation
//! `sigma_r = sqrt(e^T P_pp e)` and the mean range `r_m`, hypothesis `j` has range
//! `r_j = r_m exp(xi_j sigma_r / r_m)` (geometric spacing, as in range-parameterised trackers,
//! Peach 1995; it never crosses the sensor) at the Gauss-Hermite nodes `xi_j` of the standard
//! normal (1, 3 or 5 nodes, with their weights), and state `x_j = m + (r_j - r_m) P [e; 0] /
//! sigma_r^2`: the other components move with their regression on range. The averaged A
//! criterion is `sum_j omega_j trace(K^T J_j^-1 K)` (the reported bound is its square root),
//! the averaged D criterion `-sum_j omega_j log det J_j`; the worst case over hypotheses
//! replaces the weighted sum by the maximum. Both are convex in the design weights, so the
//! relaxed programs stay convex (one cone block per hypothesis).
//!
//! # Scaling
//! Position and velocity information differ by many orders of magnitude (`1/m^2` against
//! `s^2/m^2`). Every matrix is scaled as `D J D` with `D_ii = J0_ii^-1/2` before it is
//! factorised or handed to the solver (docs/planning.md, *Numerics*), so the scaled prior has
//! a unit
//! diagonal; `K` becomes `D K`, which leaves `trace(K^T J^-1 K)` unchanged and shifts
//! `log det` by a constant.

use nalgebra::{Cholesky, Matrix4, Matrix4x2, Vector2, Vector4};

use crate::error::{Error, Result};
use crate::units;

/// The array at one sample time, as the information model needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArraySample {
    /// Time, s.
    pub t: f64,
    /// Array centre of gravity, m.
    pub cg: Vector2<f64>,
    /// Axis heading (tail to head), mathematical radians (counter-clockwise from east).
    pub heading: f64,
    /// Total bend of the array `Phi`, radians (see the module docs).
    pub bend: f64,
}

/// The total bend of an array from its links' angles (mathematical radians): the range of
/// the angles (taken relative to the first, so wrapping does not matter) times
/// `n / (n - 1)`; 0 for a single link.
pub fn array_bend(link_angles: &[f64]) -> f64 {
    let n = link_angles.len();
    if n < 2 {
        return 0.0;
    }
    let a0 = link_angles[0];
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for &a in &link_angles[1..] {
        let d = units::wrap_pi(a - a0);
        lo = lo.min(d);
        hi = hi.max(d);
    }
    (hi - lo) * n as f64 / (n - 1) as f64
}

/// The towed array's measurement weight model (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightModel {
    /// Bend at which the bend factor is `1/e`, radians (> 0).
    pub bend_scale: f64,
    /// Floor of the endfire factor, in (0, 1].
    pub endfire_floor: f64,
}

impl WeightModel {
    /// Bend factor `exp(-(Phi / Phi_0)^2)`.
    pub fn bend_factor(&self, bend: f64) -> f64 {
        let x = bend / self.bend_scale;
        (-x * x).exp()
    }

    /// Endfire factor `max(sin^2 beta, e_min)` for the array heading `heading` (radians) and
    /// the line of sight `los` from the array to the target.
    pub fn endfire_factor(&self, heading: f64, los: Vector2<f64>) -> f64 {
        let r = los.norm();
        if r == 0.0 {
            return self.endfire_floor;
        }
        let a = units::unit(heading);
        let s = (a.x * los.y - a.y * los.x) / r;
        (s * s).max(self.endfire_floor)
    }

    /// The weight `w = bend factor x endfire factor` of a bearing from `sample` to a target
    /// at `target`.
    pub fn weight(&self, sample: &ArraySample, target: Vector2<f64>) -> f64 {
        self.bend_factor(sample.bend) * self.endfire_factor(sample.heading, target - sample.cg)
    }
}

/// Gradient `h = [u; tau u] / r` of the bearing from `sensor` at time `t_ref + tau` with
/// respect to the target state `x` at `t_ref` (module docs).
pub fn bearing_gradient(x: &Vector4<f64>, tau: f64, sensor: Vector2<f64>) -> Vector4<f64> {
    let d = Vector2::new(x[0] + tau * x[2], x[1] + tau * x[3]) - sensor;
    let r2 = d.norm_squared();
    let (ux, uy) = (-d.y / r2, d.x / r2);
    Vector4::new(ux, uy, tau * ux, tau * uy)
}

/// Information `sum_k w_k h_k h_k^T / sigma^2` of bearings from `samples` about a target
/// with state `x` at `t_ref` (`sigma` in radians).
pub fn information(
    x: &Vector4<f64>,
    t_ref: f64,
    samples: &[ArraySample],
    weights: &WeightModel,
    sigma: f64,
) -> Matrix4<f64> {
    let mut m = Matrix4::zeros();
    let inv_var = 1.0 / (sigma * sigma);
    for s in samples {
        let tau = s.t - t_ref;
        let target = Vector2::new(x[0] + tau * x[2], x[1] + tau * x[3]);
        let w = weights.weight(s, target);
        let h = bearing_gradient(x, tau, s.cg);
        m += h * h.transpose() * (w * inv_var);
    }
    m
}

/// One target hypothesis: a state at the reference time and its weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hypothesis {
    /// Weight (the weights of a set sum to 1).
    pub weight: f64,
    /// State `[x, y, vx, vy]` at the reference time, SI.
    pub state: Vector4<f64>,
}

/// Gauss-Hermite nodes and weights of the standard normal for `n` in {1, 3, 5}: the roots of
/// the probabilists' Hermite polynomial `He_n` and `w_i = n! / (n^2 He_{n-1}(x_i)^2)`.
pub fn gauss_hermite(n: usize) -> Option<Vec<(f64, f64)>> {
    let nodes: Vec<f64> = match n {
        1 => vec![0.0],
        3 => {
            let a = 3f64.sqrt();
            vec![-a, 0.0, a]
        }
        5 => {
            let s = 10f64.sqrt();
            let (a, b) = ((5.0 - s).sqrt(), (5.0 + s).sqrt());
            vec![-b, -a, 0.0, a, b]
        }
        _ => return None,
    };
    // He_0 = 1, He_2 = x^2 - 1, He_4 = x^4 - 6 x^2 + 3.
    let he = |x: f64| match n {
        1 => 1.0,
        3 => x * x - 1.0,
        _ => x.powi(4) - 6.0 * x * x + 3.0,
    };
    let fact = (1..=n).product::<usize>() as f64;
    Some(
        nodes
            .into_iter()
            .map(|x| (x, fact / ((n * n) as f64 * he(x).powi(2))))
            .collect(),
    )
}

/// Range hypotheses drawn from an estimate (module docs): `n` in {1, 3, 5} states along the
/// line of sight from `sensor`, geometrically spaced in range.
pub fn range_hypotheses(
    mean: &Vector4<f64>,
    cov: &Matrix4<f64>,
    sensor: Vector2<f64>,
    n: usize,
) -> Result<Vec<Hypothesis>> {
    let gh = gauss_hermite(n).ok_or_else(|| {
        Error::invalid(
            "planner",
            "hypotheses",
            format!("must be 1, 3 or 5 (got {n})"),
        )
    })?;
    let d = Vector2::new(mean[0], mean[1]) - sensor;
    let rm = d.norm();
    if !(rm.is_finite() && rm > 0.0) {
        return Err(Error::NonFinite {
            context: "planner: the estimated target is at the sensor (range 0)".into(),
        });
    }
    let e = d / rm;
    let pe = cov.fixed_columns::<2>(0) * e;
    let var_r = e.dot(&pe.fixed_rows::<2>(0));
    if !(var_r.is_finite() && var_r > 0.0) {
        return Err(Error::NotPositiveDefinite {
            context: "planner: estimate covariance (range variance)".into(),
        });
    }
    let sr = var_r.sqrt();
    Ok(gh
        .into_iter()
        .map(|(xi, w)| {
            let r = rm * (xi * sr / rm).exp();
            Hypothesis {
                weight: w,
                state: mean + pe * ((r - rm) / var_r),
            }
        })
        .collect())
}

/// The design criterion (plain data of the `[planner]` table, defined with the scenario).
pub use crate::scenario::Criterion;

/// How the criterion is combined over hypotheses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Aggregate {
    /// The weighted mean over hypotheses (default).
    #[default]
    Average,
    /// The worst hypothesis.
    WorstCase,
    /// The weighted geometric mean of the A-criterion, `exp(sum w_i ln v_i)`: each
    /// hypothesis counts by its relative gain, so the far-range hypotheses (whose bounds are
    /// largest) do not dominate the choice. For the D-criterion, already a logarithm, it is
    /// the weighted mean; the relaxed designs treat it as [`Aggregate::Average`].
    GeometricMean,
}

/// The criterion of a planning problem: the scaled prior, the end-position selector, the
/// hypotheses' weights and how they are combined. Values are "lower is better" for both
/// criteria: `trace(K^T J^-1 K)` (m^2) for A, `-log det(D J D)` for D.
#[derive(Debug, Clone, PartialEq)]
pub struct Objective {
    criterion: Criterion,
    aggregate: Aggregate,
    weights: Vec<f64>,
    scale: Vector4<f64>,
    prior: Matrix4<f64>,
    k: Matrix4x2<f64>,
}

impl Objective {
    /// Builds the objective from the estimate's covariance `cov` at the reference time, the
    /// time `horizon_s = t_end - t_ref` to the end of the engagement, and the hypotheses'
    /// weights.
    pub fn new(
        cov: &Matrix4<f64>,
        horizon_s: f64,
        hypothesis_weights: &[f64],
        criterion: Criterion,
        aggregate: Aggregate,
    ) -> Result<Objective> {
        let not_pd = || Error::NotPositiveDefinite {
            context: "planner: estimate covariance".into(),
        };
        if !cov.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite {
                context: "planner: estimate covariance".into(),
            });
        }
        let sym = (cov + cov.transpose()) * 0.5;
        let j0 = Cholesky::new(sym).ok_or_else(not_pd)?.inverse();
        let scale = Vector4::from_fn(|i, _| 1.0 / j0[(i, i)].sqrt());
        if !scale.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(not_pd());
        }
        let prior = Self::scale_with(&scale, &j0);
        let mut k = Matrix4x2::zeros();
        for i in 0..2 {
            k[(i, i)] = scale[i];
            k[(i + 2, i)] = horizon_s * scale[i + 2];
        }
        if hypothesis_weights.is_empty() {
            return Err(Error::invalid(
                "planner",
                "hypotheses",
                "at least one hypothesis is needed",
            ));
        }
        let objective = Objective {
            criterion,
            aggregate,
            weights: hypothesis_weights.to_vec(),
            scale,
            prior,
            k,
        };
        // The prior itself must factorise after scaling.
        Cholesky::new(objective.prior).ok_or_else(not_pd)?;
        Ok(objective)
    }

    fn scale_with(d: &Vector4<f64>, m: &Matrix4<f64>) -> Matrix4<f64> {
        Matrix4::from_fn(|i, j| d[i] * m[(i, j)] * d[j])
    }

    /// The criterion.
    pub fn criterion(&self) -> Criterion {
        self.criterion
    }

    /// How hypotheses are combined.
    pub fn aggregate(&self) -> Aggregate {
        self.aggregate
    }

    /// The hypotheses' weights.
    pub fn hypothesis_weights(&self) -> &[f64] {
        &self.weights
    }

    /// The scaled prior information `D J_0 D` (unit diagonal).
    pub fn scaled_prior(&self) -> &Matrix4<f64> {
        &self.prior
    }

    /// The scaled end-position selector `D K`.
    pub fn scaled_selector(&self) -> &Matrix4x2<f64> {
        &self.k
    }

    /// `D M D` for an information increment `M` in physical units.
    pub fn scaled(&self, m: &Matrix4<f64>) -> Matrix4<f64> {
        Self::scale_with(&self.scale, m)
    }

    /// `(trace(K^T J^-1 K), -log det(D J D))` for a *scaled* increment `m`
    /// (`J = J_0 + M`), or `None` when `D J D` does not factorise.
    pub fn evaluate_scaled(&self, m: &Matrix4<f64>) -> Option<(f64, f64)> {
        let j = self.prior + m;
        let ch = Cholesky::new((j + j.transpose()) * 0.5)?;
        let y = ch.l().solve_lower_triangular(&self.k)?;
        let a = y.norm_squared();
        let logdet: f64 = 2.0 * ch.l().diagonal().iter().map(|v| v.ln()).sum::<f64>();
        Some((a, -logdet))
    }

    fn combine(&self, per_hyp: impl Iterator<Item = f64>) -> f64 {
        match (self.aggregate, self.criterion) {
            (Aggregate::WorstCase, _) => per_hyp.fold(f64::NEG_INFINITY, f64::max),
            (Aggregate::GeometricMean, Criterion::A) => per_hyp
                .zip(&self.weights)
                .map(|(v, w)| w * v.ln())
                .sum::<f64>()
                .exp(),
            _ => per_hyp.zip(&self.weights).map(|(v, w)| v * w).sum(),
        }
    }

    /// The criterion value (lower is better) of physical increments, one per hypothesis;
    /// `+inf` when a matrix does not factorise.
    pub fn value(&self, increments: &[Matrix4<f64>]) -> f64 {
        self.value_scaled(
            &increments
                .iter()
                .map(|m| self.scaled(m))
                .collect::<Vec<_>>(),
        )
    }

    /// As [`Objective::value`] for scaled increments.
    pub fn value_scaled(&self, increments: &[Matrix4<f64>]) -> f64 {
        debug_assert_eq!(increments.len(), self.weights.len());
        let vals: Vec<Option<(f64, f64)>> =
            increments.iter().map(|m| self.evaluate_scaled(m)).collect();
        if vals.iter().any(Option::is_none) {
            return f64::INFINITY;
        }
        let pick = |v: &Option<(f64, f64)>| {
            let (a, d) = v.expect("checked");
            match self.criterion {
                Criterion::A => a,
                Criterion::D => d,
            }
        };
        self.combine(vals.iter().map(pick))
    }

    /// The predicted end-of-engagement position bound, m: the square root of the combined
    /// `trace(K^T J^-1 K)` over hypotheses (weighted mean, or the worst), whatever the
    /// criterion; `+inf` when a matrix does not factorise.
    pub fn bound_m(&self, increments: &[Matrix4<f64>]) -> f64 {
        let vals: Option<Vec<f64>> = increments
            .iter()
            .map(|m| self.evaluate_scaled(&self.scaled(m)).map(|v| v.0))
            .collect();
        match vals {
            Some(v) => self.combine(v.into_iter()).sqrt(),
            None => f64::INFINITY,
        }
    }

    /// The bound with no further measurement (the prior propagated to the end), m.
    pub fn prior_bound_m(&self) -> f64 {
        self.bound_m(&vec![Matrix4::zeros(); self.weights.len()])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_hermite_integrates_moments() {
        for n in [1usize, 3, 5] {
            let gh = gauss_hermite(n).unwrap();
            let m = |p: i32| gh.iter().map(|(x, w)| w * x.powi(p)).sum::<f64>();
            assert!((m(0) - 1.0).abs() < 1e-14, "n {n}");
            if n >= 3 {
                assert!((m(2) - 1.0).abs() < 1e-13);
                assert!((m(4) - 3.0).abs() < 1e-12);
            }
            if n >= 5 {
                assert!((m(6) - 15.0).abs() < 1e-11);
                assert!((m(8) - 105.0).abs() < 1e-9);
            }
        }
        assert!(gauss_hermite(2).is_none());
    }

    #[test]
    fn bearing_gradient_matches_finite_differences() {
        let x = Vector4::new(4000.0, 900.0, -1.3, -1.6);
        let s = Vector2::new(-500.0, 600.0);
        let tau = 300.0;
        let bearing = |x: &Vector4<f64>| (x[1] + tau * x[3] - s.y).atan2(x[0] + tau * x[2] - s.x);
        let h = bearing_gradient(&x, tau, s);
        // Central differences: truncation ~ h^2 f'''/6 and rounding ~ 1e-16 |f| / h are
        // both below 1e-10 of |h_i| with these steps.
        for i in 0..4 {
            let step = if i < 2 { 0.1 } else { 1e-4 };
            let mut xp = x;
            let mut xm = x;
            xp[i] += step;
            xm[i] -= step;
            let fd = (bearing(&xp) - bearing(&xm)) / (2.0 * step);
            assert!((fd - h[i]).abs() < 1e-7 * h[i].abs(), "{i}: {fd} {}", h[i]);
        }
    }

    #[test]
    fn bend_of_a_uniform_arc_is_exact_for_any_link_count() {
        let total = 0.3;
        for n in [2usize, 3, 6, 20] {
            // Link j's chord direction is the tangent at its middle.
            let th: Vec<f64> = (0..n)
                .map(|j| 2.0 + total * (j as f64 + 0.5) / n as f64)
                .collect();
            assert!((array_bend(&th) - total).abs() < 1e-12, "n {n}");
        }
        assert_eq!(array_bend(&[1.0]), 0.0);
        // Wrapping across +-pi does not matter.
        let th = [std::f64::consts::PI - 0.05, -std::f64::consts::PI + 0.05];
        assert!((array_bend(&th) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn endfire_weight_is_sin_squared_with_a_floor() {
        let wm = WeightModel {
            bend_scale: 0.1,
            endfire_floor: 0.05,
        };
        // Broadside: 1; endfire: the floor; 45 deg: 1/2.
        assert!((wm.endfire_factor(0.0, Vector2::new(0.0, 10.0)) - 1.0).abs() < 1e-15);
        assert_eq!(wm.endfire_factor(0.0, Vector2::new(10.0, 0.0)), 0.05);
        assert!((wm.endfire_factor(0.0, Vector2::new(1.0, 1.0)) - 0.5).abs() < 1e-15);
        assert!((wm.bend_factor(0.1) - (-1f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn hypotheses_keep_the_mean_range_and_spread_geometrically() {
        let mean = Vector4::new(3000.0, 0.0, -1.0, 0.5);
        let mut cov = Matrix4::from_diagonal(&Vector4::new(1500.0f64.powi(2), 100.0, 1.0, 1.0));
        cov[(0, 2)] = 300.0;
        cov[(2, 0)] = 300.0;
        let h = range_hypotheses(&mean, &cov, Vector2::zeros(), 3).unwrap();
        assert_eq!(h.len(), 3);
        assert_eq!(h[1].state, mean);
        let r: Vec<f64> = h.iter().map(|x| x.state[0]).collect();
        assert!((r[0] * r[2] - 3000.0f64.powi(2)).abs() < 1e-6, "{r:?}");
        assert!(r[0] > 0.0 && r[0] < 3000.0 && r[2] > 3000.0);
        // Velocity moves with its regression on range: cov(vx, x) / var(x) per metre.
        let slope = (h[2].state[2] - mean[2]) / (h[2].state[0] - mean[0]);
        assert!((slope - 300.0 / 1500.0f64.powi(2)).abs() < 1e-15);
        let wsum: f64 = h.iter().map(|x| x.weight).sum();
        assert!((wsum - 1.0).abs() < 1e-14);
    }

    #[test]
    fn objective_scaling_leaves_the_bound_unchanged() {
        let cov = Matrix4::from_diagonal(&Vector4::new(4e6, 1e6, 1.0, 2.0));
        let obj = Objective::new(&cov, 600.0, &[1.0], Criterion::A, Aggregate::Average).unwrap();
        // No measurement: position variance at the end is P_xx + T^2 P_vxvx + ...
        let expect = (4e6 + 1e6 + 600.0f64.powi(2) * 3.0).sqrt();
        assert!((obj.prior_bound_m() - expect).abs() < 1e-9 * expect);
        let m = Matrix4::from_diagonal(&Vector4::new(1e-6, 0.0, 0.0, 0.0));
        let direct = {
            let j = cov.try_inverse().unwrap() + m;
            let p = j.try_inverse().unwrap();
            let k = Matrix4x2::new(1.0, 0.0, 0.0, 1.0, 600.0, 0.0, 0.0, 600.0);
            (k.transpose() * p * k).trace().sqrt()
        };
        assert!((obj.bound_m(&[m]) - direct).abs() < 1e-9 * direct);
    }
}
