//! Time simulation of the chain behind a ship.

use nalgebra::Vector2;

use super::chain::{ArrayPose, ChainModel, Workspace};
use super::implicit::ShiftedSolver;
use super::integrate::{self, Method, OdeSystem, Stats};
use crate::error::{Error, Result};
use crate::ship::{ShipState, Trajectory};

/// Integrator settings of a cable simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorSettings {
    /// Method and tolerances.
    pub method: Method,
    /// An accepted step with any link angular rate above this (rad/s) is a divergence.
    pub max_angular_rate: f64,
}

impl Default for IntegratorSettings {
    fn default() -> Self {
        IntegratorSettings {
            method: Method::default(),
            max_angular_rate: 10.0,
        }
    }
}

/// The chain behind a trajectory as a first-order system: `y = [theta; thetadot]`.
pub struct ChainSystem<'a> {
    model: &'a ChainModel,
    ship: &'a dyn Trajectory,
    ws: Workspace,
    max_rate: f64,
    solver: ShiftedSolver,
}

impl<'a> ChainSystem<'a> {
    /// Wraps a model and a trajectory; `max_rate` (rad/s) bounds physical angular rates.
    pub fn new(model: &'a ChainModel, ship: &'a dyn Trajectory, max_rate: f64) -> Self {
        ChainSystem {
            model,
            ship,
            ws: Workspace::default(),
            max_rate,
            solver: ShiftedSolver::default(),
        }
    }
}

impl OdeSystem for ChainSystem<'_> {
    fn dim(&self) -> usize {
        2 * self.model.len()
    }

    fn rhs(&mut self, t: f64, piece: usize, y: &[f64], dydt: &mut [f64]) {
        let n = self.model.len();
        let st = self.ship.state_in(t, piece);
        let (theta, thetadot) = y.split_at(n);
        let (dth, dthd) = dydt.split_at_mut(n);
        dth.copy_from_slice(thetadot);
        self.model
            .accelerations(st.vel, st.acc, theta, thetadot, &mut self.ws, dthd);
    }

    fn supports_implicit(&self) -> bool {
        true
    }

    fn linearize(&mut self, y: &[f64]) {
        let n = self.model.len();
        self.solver.linearize(self.model, &self.ws, &y[n..]);
    }

    fn factor(&mut self, hg: f64) {
        self.solver.factor(self.model, hg);
    }

    fn solve(&mut self, b: &[f64], x: &mut [f64]) {
        self.solver.solve(self.model, b, x);
    }

    fn check(&self, y: &[f64]) -> Option<String> {
        let n = self.model.len();
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Some(format!(
                "link {} {} is not finite",
                (i % n) + 1,
                if i < n { "angle" } else { "angular rate" }
            ));
        }
        let (k, w) = y[n..]
            .iter()
            .enumerate()
            .map(|(k, w)| (k, w.abs()))
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        (w > self.max_rate).then(|| {
            format!(
                "link {} turns at {w:.3e} rad/s, above the physical bound of {} rad/s \
                 ([integrator] max_angular_rate_rad_s)",
                k + 1,
                self.max_rate
            )
        })
    }
}

/// The straight-trailing initial state: every link behind the tow point along the reverse of
/// the ship's course at `t0`, at rest relative to the ship (an exact equilibrium of a
/// straight constant-speed tow without current).
pub fn straight_initial_state(model: &ChainModel, ship_at_t0: &ShipState) -> Vec<f64> {
    let behind = ship_at_t0.course_math() + std::f64::consts::PI;
    let n = model.len();
    let mut y = vec![0.0; 2 * n];
    y[..n].fill(behind);
    y
}

/// The straight state along the flow: every link behind the tow point along the reverse of
/// the ship's velocity *through the water* `v - c` at `t0` (`c` the model's current), at rest
/// relative to the ship. On a straight constant-velocity tow in a uniform current it is an
/// exact equilibrium of the planar chain: every point moves with the ship, the relative
/// flow `v - c` is along every link, so the normal drag vanishes and the tangential drag is
/// carried as tension (docs/physics.md). Without a current it is
/// [`straight_initial_state`].
pub fn flow_aligned_initial_state(model: &ChainModel, ship_at_t0: &ShipState) -> Vec<f64> {
    let rel = ship_at_t0.vel - model.current();
    let behind = rel.y.atan2(rel.x) + std::f64::consts::PI;
    let n = model.len();
    let mut y = vec![0.0; 2 * n];
    y[..n].fill(behind);
    y
}

/// One recorded instant of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Ship state.
    pub ship: ShipState,
    /// Link angles, mathematical radians (counter-clockwise from east) of each link's
    /// direction going aft: `p_{k+1} = p_k + l_k (cos theta_k, sin theta_k)`
    /// ([`super::ChainModel::nodes`]); `theta_k + pi` is the link's heading towards the ship.
    pub theta: Vec<f64>,
    /// Link angular rates, rad/s.
    pub thetadot: Vec<f64>,
}

/// The result of [`simulate`]: the chain at each requested time.
#[derive(Debug, Clone)]
pub struct CableRun {
    /// Samples, one per requested time.
    pub samples: Vec<Sample>,
    /// Integrator counters.
    pub stats: Stats,
}

impl CableRun {
    /// Node positions of sample `i`.
    pub fn nodes(&self, model: &ChainModel, i: usize) -> Vec<Vector2<f64>> {
        model.nodes(self.samples[i].ship.pos, &self.samples[i].theta)
    }

    /// Array pose of sample `i`.
    pub fn pose(&self, model: &ChainModel, i: usize) -> ArrayPose {
        model.array_pose(&self.nodes(model, i))
    }

    /// Array poses of every sample.
    pub fn poses(&self, model: &ChainModel) -> Vec<ArrayPose> {
        (0..self.samples.len())
            .map(|i| self.pose(model, i))
            .collect()
    }
}

/// Simulates the chain behind `ship` from the straight-trailing state at `times[0]` and
/// records it at every time in `times` (sorted, strictly increasing).
pub fn simulate(
    model: &ChainModel,
    ship: &dyn Trajectory,
    times: &[f64],
    settings: &IntegratorSettings,
) -> Result<CableRun> {
    simulate_with_progress(model, ship, times, settings, &|_| {})
}

/// [`simulate`], calling `progress(t)` at every output time `t` reached (for a progress
/// bar; it does not change the run).
pub fn simulate_with_progress(
    model: &ChainModel,
    ship: &dyn Trajectory,
    times: &[f64],
    settings: &IntegratorSettings,
    progress: &dyn Fn(f64),
) -> Result<CableRun> {
    // The times are checked by simulate_from_with_progress.
    let Some(&t0) = times.first() else {
        return Ok(CableRun {
            samples: Vec::new(),
            stats: Stats::default(),
        });
    };
    let y0 = straight_initial_state(model, &ship.state(t0));
    simulate_from_with_progress(model, ship, times, settings, &y0, progress)
}

/// [`simulate`] from the state `y0 = [theta; thetadot]` at `times[0]` (sorted, strictly
/// increasing times).
pub fn simulate_from(
    model: &ChainModel,
    ship: &dyn Trajectory,
    times: &[f64],
    settings: &IntegratorSettings,
    y0: &[f64],
) -> Result<CableRun> {
    simulate_from_with_progress(model, ship, times, settings, y0, &|_| {})
}

/// [`simulate_from`], calling `progress(t)` at every output time `t` reached.
fn simulate_from_with_progress(
    model: &ChainModel,
    ship: &dyn Trajectory,
    times: &[f64],
    settings: &IntegratorSettings,
    y0: &[f64],
    progress: &dyn Fn(f64),
) -> Result<CableRun> {
    if times.is_empty() {
        return Ok(CableRun {
            samples: Vec::new(),
            stats: Stats::default(),
        });
    }
    check_increasing(times)?;
    let mut samples = Vec::with_capacity(times.len());
    let stats = stream_from(model, ship, times.iter().copied(), settings, y0, |s| {
        progress(s.ship.t);
        samples.push(s);
        Ok(())
    })?;
    Ok(CableRun { samples, stats })
}

/// The error of output times that do not increase strictly.
pub(crate) fn check_increasing(times: &[f64]) -> Result<()> {
    if times
        .windows(2)
        .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
    {
        return Err(Error::invalid(
            "simulation",
            "times",
            "output times must increase strictly",
        ));
    }
    Ok(())
}

/// [`simulate`] through `times` produced one at a time (strictly increasing; e.g.
/// [`crate::scenario::RegularTimes`]), handing each sample to `observe` instead of
/// collecting them (its error ends the run): the memory of a run does not grow with its
/// length. The samples are [`simulate`]'s bit for bit.
pub fn simulate_stream(
    model: &ChainModel,
    ship: &dyn Trajectory,
    times: impl IntoIterator<Item = f64>,
    settings: &IntegratorSettings,
    observe: impl FnMut(Sample) -> Result<()>,
) -> Result<Stats> {
    let mut times = times.into_iter().peekable();
    let Some(&t0) = times.peek() else {
        return Ok(Stats::default());
    };
    let y0 = straight_initial_state(model, &ship.state(t0));
    stream_from(model, ship, times, settings, &y0, observe)
}

/// The integration of [`simulate_stream`] from the state `y0` at the first time.
fn stream_from(
    model: &ChainModel,
    ship: &dyn Trajectory,
    times: impl IntoIterator<Item = f64>,
    settings: &IntegratorSettings,
    y0: &[f64],
    mut observe: impl FnMut(Sample) -> Result<()>,
) -> Result<Stats> {
    let mut times = times.into_iter().peekable();
    let Some(&t0) = times.peek() else {
        return Ok(Stats::default());
    };
    if y0.len() != 2 * model.len() {
        return Err(Error::invalid(
            "simulation",
            "initial state",
            format!(
                "must hold {} angles and {} rates (got {} values)",
                model.len(),
                model.len(),
                y0.len()
            ),
        ));
    }
    let mut sys = ChainSystem::new(model, ship, settings.max_angular_rate);
    let n = model.len();
    integrate::integrate_stream(
        &mut sys,
        t0,
        y0,
        ship.breakpoints(),
        times,
        settings.method,
        |t, y| {
            observe(Sample {
                ship: ship.state(t),
                theta: y[..n].to_vec(),
                thetadot: y[n..].to_vec(),
            })
        },
    )
}
