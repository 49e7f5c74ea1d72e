//! The batch maximum a posteriori tracker: see [`BatchMap`].

use nalgebra::Vector2;

use crate::error::{Error, Result};
use crate::units;

use super::bearing::{BearingMeasurement, BearingModel};
use super::filter::Innovation;
use super::init::BearingPrior;
use super::line_array::LineArrayModel;
use super::models::{MeasurementModel, MotionModel};
use super::ncv::NearlyConstantVelocity;
use super::state::{
    Chol, GaussianState, StateMatrix, StateVector, check_spd, cholesky, symmetrise,
};
use super::tracker::{TrackContext, Tracker, TrackerRun};

/// The configuration of the batch MAP tracker (see [`BatchMap`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MapConfig {
    /// Most Gauss-Newton iterations per solve (default 20).
    pub max_iterations: usize,
    /// Stop when `J` falls by less than `tolerance (1 + J)` (default 1e-9).
    pub tolerance: f64,
    /// Grid ranges, in prior range standard deviations about the prior range (default
    /// `[-1.5, -0.5, 0.5, 1.5, 2.5]`).
    pub grid_range_sds: Vec<f64>,
    /// Number of grid courses, uniform on the circle (default 8).
    pub grid_courses: usize,
    /// Grid speeds, in prior speed standard deviations about the prior speed (default
    /// `[-0.5, 0.5]`).
    pub grid_speed_sds: Vec<f64>,
    /// Score the grid and refine its best hypothesis on sample 1 and every this many
    /// samples after it (default 4; 0: only when the warm start is infeasible).
    pub grid_every: usize,
    /// Trajectories that come closer than this to the sensor at any sample are infeasible
    /// (cost `+inf`), m (default 100 m). Without it the bearing likelihood has spurious
    /// modes *on* the sensor's track, where a target fits any bearing with a tiny move and
    /// the Laplace covariance degenerates; no sonar reports bearings of a target 100 m away
    /// as a bearing-only track.
    pub min_range_m: f64,
}

impl Default for MapConfig {
    fn default() -> Self {
        MapConfig {
            max_iterations: 20,
            tolerance: 1e-9,
            grid_range_sds: vec![-1.5, -0.5, 0.5, 1.5, 2.5],
            grid_courses: 8,
            grid_speed_sds: vec![-0.5, 0.5],
            grid_every: 4,
            min_range_m: 100.0,
        }
    }
}

impl MapConfig {
    /// `Err(Invalid)` naming the first field out of range.
    pub fn validate(&self) -> Result<()> {
        if self.max_iterations == 0 {
            return Err(Error::invalid(
                "MapConfig",
                "max_iterations",
                "must be >= 1",
            ));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(Error::invalid(
                "MapConfig",
                "tolerance",
                format!("must be finite and > 0 (got {})", self.tolerance),
            ));
        }
        if !(self.min_range_m.is_finite() && self.min_range_m >= 0.0) {
            return Err(Error::invalid(
                "MapConfig",
                "min_range_m",
                format!("must be finite and >= 0 (got {})", self.min_range_m),
            ));
        }
        if self
            .grid_range_sds
            .iter()
            .chain(&self.grid_speed_sds)
            .any(|g| !g.is_finite())
        {
            return Err(Error::invalid(
                "MapConfig",
                "grid",
                "grid offsets must be finite",
            ));
        }
        Ok(())
    }
}

/// The batch maximum a posteriori (MAP) tracker: at every sample, the most probable
/// trajectory given every bearing so far, the Gaussian prior and the process noise, with
/// the Laplace covariance as its summary. Batch least squares on all bearings is the
/// workhorse of operational bearing-only TMA (Nardone, Lindgren & Gong, IEEE TAC 29(9),
/// 1984, the maximum-likelihood estimator; with a prior and process noise it is the MAP).
///
/// # The problem
///
/// With the prior `x_0 ~ N(m_0, P_0)` from the first bearing
/// ([`BearingPrior::initiate`](super::BearingPrior::initiate)), the NCV transitions
/// `x_j = F_j x_{j-1} + w_j`, `w_j ~ N(0, Q_j)` and the bearings `z_j`, `j = 1..k`, the MAP
/// trajectory minimises, in whitened coordinates `x_0 = m_0 + L_0 n_0`,
/// `x_j = F_j x_{j-1} + L_j n_j` (`L_0 L_0^T = P_0`, `L_j L_j^T = Q_j`),
///
/// ```text
/// J(n) = |n|^2 / 2 + sum_{j=1..k} r_j(n)^2 / 2,     r_j = wrap(z_j - h_j(x_j)) / sd_j
/// ```
///
/// a nonlinear least-squares problem in `4 + 4k` unknowns (the first bearing's information
/// is inside `P_0`, so the sums start at `j = 1`, as in the Kalman filters).
///
/// # The solver: Gauss-Newton as a Kalman smoother
///
/// A Gauss-Newton step linearises `h_j` about the current trajectory `xb`:
/// `h_j(x_j) ~ h_j(xb_j) + H_j (x_j - xb_j)`. The linearised problem is linear-Gaussian, so
/// its minimiser, the Gauss-Newton step, is the Rauch-Tung-Striebel smoother of the
/// pseudo-measurements `y_j = wrap(z_j - h_j(xb_j)) + H_j xb_j` (Bell, "The iterated Kalman
/// smoother as a Gauss-Newton method", SIAM J. Optim. 4(3), 1994). Gauss-Newton is
/// invariant to the affine change of variables from `n` to the trajectory `x`, so the
/// smoother works on `x` with `O(k)` 4 x 4 operations per iteration instead of a dense
/// `(4 + 4k)^2` system: a forward Kalman pass (predict `F P F^T + Q`, scalar update) and a
/// backward pass `x^s_j = x_j + G_j (x^s_{j+1} - x^-_{j+1})`, `G_j = P_j F^T (P^-_{j+1})^-1`.
/// The step is globalised by backtracking on `J` (halving the step up to 30 times; a step
/// that does not lower `J`, or gives a non-finite value, is never taken). Iterations stop
/// when `J` falls by less than `tolerance (1 + J)` or after `max_iterations`.
///
/// This is exact for `q > 0`; when a transition has no process noise (`q = 0` or a zero
/// step) the trajectory is the deterministic propagation of its predecessor, which the
/// smoother respects up to rounding and the solver then enforces (the initial-state-only
/// parameterisation). A unit test checks the smoother's step against the dense
/// Gauss-Newton step `-(J^T J + I)^-1 J^T r` in the whitened coordinates, and the analytic
/// Jacobian against finite differences.
///
/// # Starts: warm start and a grid of constant-velocity hypotheses
///
/// At sample `k` the solver starts from the previous sample's solution, extended by
/// `x_k = F_k x_{k-1}`. On the first sample, every `grid_every` samples after it, and
/// whenever the warm start is infeasible, it also scores a fixed grid of deterministic
/// constant-velocity
/// trajectories (`n_j = 0` for `j >= 1`): initial positions along the first bearing at
/// ranges `r_0 + s_r g` (`g` in `grid_range_sds`, ranges kept above 10 % of `r_0`), every
/// course of `grid_courses` (uniform on the circle) and speeds `s_0 + s_s g'` (`g'` in
/// `grid_speed_sds`, kept above 0.05 m/s), each scored by `J` (prior, bearings; no process
/// term); the best is refined by the same Gauss-Newton iterations and the lower of the
/// two minima is kept. (The grid costs at most one bearing evaluation per hypothesis and
/// sample, usually far fewer: every term of `J` is non-negative, so a hypothesis is dropped
/// as soon as its partial sum reaches the best complete score so far, which cannot change
/// the choice; the refinement costs one more solve.) Trajectories that pass within `min_range_m` of the
/// sensor at any sample are infeasible (cost `+inf`): see [`MapConfig::min_range_m`].
///
/// # Summary and innovation
///
/// The summary is the MAP estimate of the current state `x_k` with the Laplace covariance:
/// the inverse Gauss-Newton Hessian at the solution, restricted to `x_k`. That is exactly
/// the covariance of the forward Kalman pass's last update at the converged linearisation,
/// which is how it is computed. The innovation (NIS) is the one-step prediction of the
/// previous summary: `nu = wrap(z_k - h_k(F x_{k-1}))`,
/// `S = H (F P_{k-1} F^T + Q) H^T + sd^2`.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchMap {
    name: String,
    config: MapConfig,
}

impl BatchMap {
    /// A batch MAP tracker called `name`; `Err(Invalid)` for a bad configuration.
    pub fn new(name: impl Into<String>, config: MapConfig) -> Result<Self> {
        config.validate()?;
        Ok(BatchMap {
            name: name.into(),
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &MapConfig {
        &self.config
    }
}

impl Tracker for BatchMap {
    fn name(&self) -> &str {
        &self.name
    }

    fn start<'a>(
        &'a self,
        ctx: TrackContext<'a>,
        first: &BearingMeasurement,
    ) -> Result<Box<dyn TrackerRun + 'a>> {
        Ok(Box::new(MapRun::new(
            &self.config,
            ctx.prior,
            ctx.motion,
            first,
        )?))
    }
}

/// The NCV model without process noise: its closed-form `F P F^T`.
const DETERMINISTIC: NearlyConstantVelocity = NearlyConstantVelocity { q: 0.0 };

/// `F(dt) x`.
#[inline]
fn propagate(x: &StateVector, dt: f64) -> StateVector {
    StateVector::new(x[0] + dt * x[2], x[1] + dt * x[3], x[2], x[3])
}

/// `F(dt) P`: rows 0 and 1 gain `dt` times rows 2 and 3.
#[inline]
fn f_times(p: &StateMatrix, dt: f64) -> StateMatrix {
    let mut out = *p;
    for c in 0..4 {
        out[(0, c)] += dt * p[(2, c)];
        out[(1, c)] += dt * p[(3, c)];
    }
    out
}

/// What a sample of the batch measures: a bearing, or a line array's conical angle (the
/// line-array MAP of [`cones`]).
#[derive(Debug, Clone, Copy)]
pub(crate) enum SampleModel {
    /// A bearing (residuals wrapped).
    Bearing(BearingModel),
    /// A conical angle (plain residuals; the Jacobian of [`LineArrayModel`]).
    Cone(LineArrayModel),
}

impl SampleModel {
    /// The noise standard deviation, rad.
    #[inline]
    fn sd_rad(&self) -> f64 {
        match self {
            SampleModel::Bearing(m) => m.sd_rad,
            SampleModel::Cone(m) => m.sd_rad,
        }
    }

    /// The residual `z - h(x)` alone (the value of [`SampleModel::residual`], without the
    /// Jacobian: what the costs need); `None` as there.
    #[inline(always)]
    fn residual_value(&self, z: f64, x: &StateVector, min_r2: f64) -> Option<f64> {
        let (sx, sy) = match self {
            SampleModel::Bearing(m) => (m.sensor.x, m.sensor.y),
            SampleModel::Cone(m) => (m.sensor.x, m.sensor.y),
        };
        let dx = x[0] - sx;
        let dy = x[1] - sy;
        let r2 = dx * dx + dy * dy;
        if !(r2 > min_r2.max(1e-12) && r2.is_finite()) {
            return None;
        }
        Some(match self {
            SampleModel::Bearing(_) => units::wrap_pi(z - crate::fastmath::atan2(dy, dx)),
            SampleModel::Cone(m) => z - m.predict(x)[0],
        })
    }

    /// The residual `z - h(x)` (wrapped for a bearing) and the position part of the
    /// Jacobian `H` at `x`; `None` if the target is closer to the sensor than
    /// `sqrt(min_r2)` (or on it).
    #[inline]
    fn residual(&self, z: f64, x: &StateVector, min_r2: f64) -> Option<(f64, [f64; 2])> {
        match self {
            SampleModel::Bearing(m) => bearing_residual(z, m, x, min_r2),
            SampleModel::Cone(m) => {
                let dx = x[0] - m.sensor.x;
                let dy = x[1] - m.sensor.y;
                let r2 = dx * dx + dy * dy;
                if !(r2 > min_r2.max(1e-12) && r2.is_finite()) {
                    return None;
                }
                let h = m.jacobian(x);
                Some((z - m.predict(x)[0], [h[(0, 0)], h[(0, 1)]]))
            }
        }
    }
}

/// One measurement of the batch: its time, value and model, and the transition into it.
#[derive(Debug, Clone, Copy)]
struct Sample {
    z: f64,
    model: SampleModel,
    /// Step from the previous sample, s.
    dt: f64,
    /// `Q_j` and its Cholesky factor; `None` for a deterministic transition.
    q: StateMatrix,
    qchol: Option<Chol<4>>,
}

/// The per-run state of the batch MAP tracker (also the solver the tests drive).
pub(crate) struct MapRun<'a> {
    config: &'a MapConfig,
    /// `min_range_m^2`.
    min_r2: f64,
    motion: NearlyConstantVelocity,
    prior: BearingPrior,
    first_sensor: Vector2<f64>,
    first_z: f64,
    m0: StateVector,
    p0: StateMatrix,
    p0chol: Chol<4>,
    /// Samples `1..=k` (index 0 of the trajectory is the initial state).
    samples: Vec<Sample>,
    /// The current solution `x_0..x_k`.
    traj: Vec<StateVector>,
    /// Scratch: a trial trajectory, a second candidate, the smoother's passes.
    trial: Vec<StateVector>,
    trial2: Vec<StateVector>,
    cand: Vec<StateVector>,
    xp: Vec<StateVector>,
    pp: Vec<StateMatrix>,
    xf: Vec<StateVector>,
    pf: Vec<StateMatrix>,
    /// The Laplace log-evidence `ln p(z_1..k)` at the last forward pass (the prediction
    /// error decomposition of the linearised problem: see [`cones`]).
    log_evidence: f64,
    summary: GaussianState,
    innovation: Option<Innovation<1>>,
    t_s: f64,
}

/// `wrap(z - h(x))` and the bearing Jacobian `H` at `x` for a bearing model; `None` if the
/// target is closer to the sensor than `sqrt(min_r2)` (or on it).
#[inline]
fn bearing_residual(
    z: f64,
    model: &BearingModel,
    x: &StateVector,
    min_r2: f64,
) -> Option<(f64, [f64; 2])> {
    let dx = x[0] - model.sensor.x;
    let dy = x[1] - model.sensor.y;
    let r2 = dx * dx + dy * dy;
    if !(r2 > min_r2.max(1e-12) && r2.is_finite()) {
        return None;
    }
    let res = units::wrap_pi(z - crate::fastmath::atan2(dy, dx));
    Some((res, [-dy / r2, dx / r2]))
}

impl<'a> MapRun<'a> {
    pub(crate) fn new(
        config: &'a MapConfig,
        prior: &BearingPrior,
        motion: &NearlyConstantVelocity,
        first: &BearingMeasurement,
    ) -> Result<Self> {
        let p = prior.initiate(first.value[0], &first.model.sensor)?;
        let p0chol = cholesky(p.cov, "batch MAP: prior covariance")?;
        let summary = p;
        Ok(MapRun {
            config,
            min_r2: config.min_range_m * config.min_range_m,
            motion: *motion,
            prior: *prior,
            first_sensor: first.model.sensor,
            first_z: first.value[0],
            m0: p.mean,
            p0: p.cov,
            p0chol,
            samples: Vec::with_capacity(32),
            traj: vec![p.mean],
            trial: Vec::with_capacity(32),
            trial2: Vec::with_capacity(32),
            cand: Vec::with_capacity(32),
            xp: Vec::with_capacity(32),
            pp: Vec::with_capacity(32),
            xf: Vec::with_capacity(32),
            pf: Vec::with_capacity(32),
            log_evidence: 0.0,
            summary,
            innovation: None,
            t_s: first.t_s,
        })
    }

    /// The deterministic constant-velocity trajectory from `x0` over the current samples.
    fn cv_trajectory(&self, x0: StateVector, out: &mut Vec<StateVector>) {
        out.clear();
        out.push(x0);
        for s in &self.samples {
            let prev = *out.last().expect("non-empty");
            out.push(propagate(&prev, s.dt));
        }
    }

    /// The cost of the CV trajectory from `x0` without building it (prior and bearings),
    /// or `+inf` as soon as the partial sum reaches `bound` (every term is `>= 0`, so such
    /// a hypothesis cannot score below `bound`: the grid's choice is the same as with every
    /// cost summed in full).
    fn cv_cost(&self, x0: &StateVector, bound: f64) -> f64 {
        let d = x0 - self.m0;
        let mut j = 0.5 * d.dot(&self.p0chol.solve(&d));
        if j >= bound {
            return f64::INFINITY;
        }
        let mut x = *x0;
        for s in &self.samples {
            x[0] += s.dt * x[2];
            x[1] += s.dt * x[3];
            match s.model.residual_value(s.z, &x, self.min_r2) {
                Some(r) => {
                    let r = r / s.model.sd_rad();
                    j += 0.5 * r * r;
                    if j >= bound {
                        return f64::INFINITY;
                    }
                }
                None => return f64::INFINITY,
            }
        }
        j
    }

    /// The best grid hypothesis (initial state) and its CV cost.
    fn best_grid(&self) -> Option<(StateVector, f64)> {
        let c = self.config;
        let u = units::unit(self.first_z);
        let mut best: Option<(StateVector, f64)> = None;
        for &g in &c.grid_range_sds {
            let r = self.prior.range_m + g * self.prior.range_sd_m;
            if r < 0.1 * self.prior.range_m {
                continue;
            }
            let pos = self.first_sensor + u * r;
            for ic in 0..c.grid_courses {
                let course = std::f64::consts::TAU * ic as f64 / c.grid_courses as f64;
                let dir = units::unit(course);
                for &gs in &c.grid_speed_sds {
                    let sp = self.prior.speed_mps + gs * self.prior.speed_sd_mps;
                    if sp < 0.05 {
                        continue;
                    }
                    let x0 = StateVector::new(pos.x, pos.y, sp * dir.x, sp * dir.y);
                    let j = self.cv_cost(&x0, best.map_or(f64::INFINITY, |(_, b)| b));
                    if j.is_finite() && best.is_none_or(|(_, b)| j < b) {
                        best = Some((x0, j));
                    }
                }
            }
        }
        best
    }

    /// Adds a bearing and re-solves (the tracker's step).
    pub(crate) fn add(&mut self, m: &BearingMeasurement) -> Result<()> {
        self.add_sample(m.t_s, m.value[0], SampleModel::Bearing(m.model))
    }

    /// Adds a measurement `z` of `model` at `t_s` and re-solves.
    pub(crate) fn add_sample(&mut self, t_s: f64, z: f64, model: SampleModel) -> Result<()> {
        let dt = t_s - self.t_s;
        let q = self.motion.noise(dt);
        let qchol = if self.motion.q > 0.0 && dt > 0.0 {
            Chol::new(&q)
        } else {
            None
        };
        let q = if qchol.is_some() {
            q
        } else {
            StateMatrix::zeros()
        };
        if !z.is_finite() {
            return Err(Error::NonFinite {
                context: "batch MAP: bearing".to_string(),
            });
        }
        // The innovation of the previous summary's one-step prediction.
        let f = NearlyConstantVelocity::transition(dt);
        let xm = f * self.summary.mean;
        let pm = symmetrise(&(f * self.summary.cov * f.transpose() + q));
        let (res, h) = model
            .residual(z, &xm, 0.0)
            .ok_or_else(|| Error::NonFinite {
                context: "batch MAP: predicted target on the sensor".to_string(),
            })?;
        let hv = nalgebra::RowVector4::new(h[0], h[1], 0.0, 0.0);
        let sd = model.sd_rad();
        let sv = (hv * pm * hv.transpose())[(0, 0)] + sd * sd;
        self.samples.push(Sample {
            z,
            model,
            dt,
            q,
            qchol,
        });
        // Warm start: the previous solution extended by the transition.
        let mut warm = std::mem::take(&mut self.traj);
        let last = *warm.last().expect("non-empty");
        warm.push(f * last);
        let jw = self.solve(&mut warm)?;
        let k = self.samples.len();
        let mut best = warm;
        let mut jbest = jw;
        // The grid on its schedule (samples 1, 1 + grid_every, ...), and whenever the warm
        // start is infeasible (its extension came within the minimum range of the sensor).
        let scheduled =
            self.config.grid_every > 0 && k % self.config.grid_every == 1 % self.config.grid_every;
        if (scheduled || !jw.is_finite())
            && let Some((x0, _)) = self.best_grid()
        {
            let mut cand = std::mem::take(&mut self.cand);
            self.cv_trajectory(x0, &mut cand);
            let jc = self.solve(&mut cand)?;
            if jc < jbest {
                std::mem::swap(&mut best, &mut cand);
                jbest = jc;
            }
            self.cand = cand;
        }
        if !jbest.is_finite() {
            return Err(Error::NonFinite {
                context: "batch MAP: no finite solution".to_string(),
            });
        }
        // The Laplace covariance at the solution.
        self.forward(&best, true)?;
        let cov = self.pf[k];
        check_spd(&cov, "batch MAP: Laplace covariance")?;
        let summary = GaussianState::new(best[k], cov);
        summary.check_finite("batch MAP: summary")?;
        self.traj = best;
        self.summary = summary;
        let nis = res * res / sv;
        if !(nis.is_finite() && sv > 0.0) {
            return Err(Error::NonFinite {
                context: "batch MAP: innovation".to_string(),
            });
        }
        self.innovation = Some(Innovation {
            value: nalgebra::Vector1::new(res),
            cov: nalgebra::Matrix1::new(sv),
            nis,
        });
        self.t_s = t_s;
        Ok(())
    }

    /// The current solution `x_0..x_k`.
    #[cfg(test)]
    pub(crate) fn trajectory(&self) -> &[StateVector] {
        &self.traj
    }
}

impl TrackerRun for MapRun<'_> {
    fn step(&mut self, m: &BearingMeasurement) -> Result<()> {
        self.add(m)
    }

    fn summary(&self) -> GaussianState {
        self.summary
    }

    fn innovation(&self) -> Option<Innovation<1>> {
        self.innovation
    }
}

pub(crate) mod cones;
mod solver;

#[cfg(test)]
mod tests;
