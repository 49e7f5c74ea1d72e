//! Time simulation of the 3-D chain behind a ship.

use nalgebra::Vector3;

use super::chain3d::{ArrayPose3, Chain3Model, Workspace3};
use super::implicit3d::ShiftedSolver3;
use super::integrate::{self, OdeSystem, Stats};
use super::sim::IntegratorSettings;
use super::steady3d::equilibrium;
use crate::error::Result;
use crate::ship::{ShipState, Trajectory};

/// A link whose `|cos phi|` falls below this is at its chart's pole (0.057 deg away): the
/// integration stops with a typed error instead of dividing by zero.
pub const CHART_POLE_COS: f64 = 1e-3;

/// The 3-D chain behind a trajectory as a first-order system of dimension 4N:
/// `y = [psi_1..psi_N, phi_1..phi_N, psidot_1..psidot_N, phidot_1..phidot_N]` (see
/// [`super::chain3d`] for the coordinates). Runs under every method of
/// [`super::integrate::integrate`], the implicit one with the O(N) solve of
/// `cable::implicit3d`.
pub struct Chain3System<'a> {
    model: &'a Chain3Model,
    ship: &'a dyn Trajectory,
    ws: Workspace3,
    max_rate: f64,
    solver: ShiftedSolver3,
}

impl<'a> Chain3System<'a> {
    /// Wraps a model and a trajectory; `max_rate` (rad/s) bounds the links' physical angular
    /// rates `|edot|`.
    pub fn new(model: &'a Chain3Model, ship: &'a dyn Trajectory, max_rate: f64) -> Self {
        Chain3System {
            model,
            ship,
            ws: Workspace3::default(),
            max_rate,
            solver: ShiftedSolver3::default(),
        }
    }

    /// The workspace of the last right-hand-side evaluation (tensions, tow force).
    pub fn workspace(&self) -> &Workspace3 {
        &self.ws
    }
}

impl OdeSystem for Chain3System<'_> {
    fn dim(&self) -> usize {
        4 * self.model.len()
    }

    fn rhs(&mut self, t: f64, piece: usize, y: &[f64], dydt: &mut [f64]) {
        let n = self.model.len();
        let st = self.ship.state_in(t, piece);
        let (_, vel, acc) = self.model.tow_point(&st);
        let (q, qdot) = y.split_at(2 * n);
        let (dq, dqd) = dydt.split_at_mut(2 * n);
        dq.copy_from_slice(qdot);
        self.model
            .accelerations(vel, acc, q, qdot, &mut self.ws, dqd);
    }

    fn supports_implicit(&self) -> bool {
        true
    }

    fn linearize(&mut self, _y: &[f64]) {
        self.solver.linearize(self.model, &self.ws);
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
            let what = ["yaw", "pitch", "yaw rate", "pitch rate"][(i / n).min(3)];
            return Some(format!("link {} {what} is not finite", (i % n) + 1));
        }
        let mut worst = (0, 0.0f64);
        for k in 0..n {
            let cf = y[n + k].cos();
            if cf.abs() < CHART_POLE_COS {
                return Some(format!(
                    "link {} is within {:.3} deg of its chart's pole, where its yaw is \
                     undefined: use a chart whose pole is far from the chain's attitudes",
                    k + 1,
                    cf.abs().asin().to_degrees()
                ));
            }
            let rate = (y[2 * n + k] * cf).hypot(y[3 * n + k]);
            if rate > worst.1 {
                worst = (k, rate);
            }
        }
        (worst.1 > self.max_rate).then(|| {
            format!(
                "link {} turns at {:.3e} rad/s, above the physical bound of {} rad/s \
                 ([integrator] max_angular_rate_rad_s)",
                worst.0 + 1,
                worst.1,
                self.max_rate
            )
        })
    }
}

/// How a 3-D simulation starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start3 {
    /// Every link horizontal at the tow depth behind the tow point along the reverse of the
    /// ship's course, at rest relative to the ship (the planar chain's start; an equilibrium
    /// only without weight).
    Straight,
    /// The exact equilibrium of the discretised chain at the ship's velocity at the start
    /// ([`super::steady3d::equilibrium`]): settled before t = 0.
    Settled,
}

/// One recorded instant of a 3-D simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample3 {
    /// Ship state.
    pub ship: ShipState,
    /// Coordinates `[psi; phi]` (radians, length 2N): `psi_k` the link's yaw going aft,
    /// mathematical (counter-clockwise from east seen from above), `phi_k` its pitch below the
    /// horizontal (module docs of `cable::chain3d`).
    pub q: Vec<f64>,
    /// Rates `[psidot; phidot]` (rad/s, length 2N).
    pub qdot: Vec<f64>,
    /// Tension at the tow point, N.
    pub tow_tension_n: f64,
}

/// The result of [`simulate3`].
#[derive(Debug, Clone)]
pub struct Cable3Run {
    /// Samples, one per requested time.
    pub samples: Vec<Sample3>,
    /// Integrator counters.
    pub stats: Stats,
}

impl Cable3Run {
    /// Node positions of sample `i` (z depth below the surface).
    pub fn nodes(&self, model: &Chain3Model, i: usize) -> Vec<Vector3<f64>> {
        let s = &self.samples[i];
        model.nodes(model.tow_point(&s.ship).0, &s.q)
    }

    /// Array pose of sample `i`.
    pub fn pose(&self, model: &Chain3Model, i: usize) -> ArrayPose3 {
        model.array_pose(&self.nodes(model, i))
    }

    /// Array poses of every sample.
    pub fn poses(&self, model: &Chain3Model) -> Vec<ArrayPose3> {
        (0..self.samples.len())
            .map(|i| self.pose(model, i))
            .collect()
    }
}

/// The initial state `[q; qdot]` of a simulation starting at `ship_at_t0`.
pub fn initial_state3(
    model: &Chain3Model,
    ship_at_t0: &ShipState,
    start: Start3,
) -> Result<Vec<f64>> {
    let n = model.len();
    let mut y = vec![0.0; 4 * n];
    match start {
        Start3::Straight => {
            let b = ship_at_t0.course_math() + std::f64::consts::PI;
            let e = Vector3::new(b.cos(), b.sin(), 0.0);
            let (psi, phi) = model.chart().coordinates(&e);
            // In the default chart the yaw is the planar chain's angle exactly.
            let psi = if *model.chart() == super::chain3d::Chart::vertical_pole() {
                b
            } else {
                psi
            };
            y[..n].fill(psi);
            y[n..2 * n].fill(phi);
        }
        Start3::Settled => {
            let eq = equilibrium(model, ship_at_t0)?;
            y[..2 * n].copy_from_slice(&eq.q);
        }
    }
    Ok(y)
}

/// Simulates the 3-D chain behind `ship` from `start` at `times[0]` and records it at
/// every time in `times` (sorted, strictly increasing), with the tow tension of each
/// sample.
pub fn simulate3(
    model: &Chain3Model,
    ship: &dyn Trajectory,
    times: &[f64],
    settings: &IntegratorSettings,
    start: Start3,
) -> Result<Cable3Run> {
    simulate3_with_progress(model, ship, times, settings, start, &|_| {})
}

/// [`simulate3`], calling `progress(t)` at every output time `t` reached (for a progress
/// bar; it does not change the run).
pub fn simulate3_with_progress(
    model: &Chain3Model,
    ship: &dyn Trajectory,
    times: &[f64],
    settings: &IntegratorSettings,
    start: Start3,
    progress: &dyn Fn(f64),
) -> Result<Cable3Run> {
    if times.is_empty() {
        return Ok(Cable3Run {
            samples: Vec::new(),
            stats: Stats::default(),
        });
    }
    super::sim::check_increasing(times)?;
    let mut samples = Vec::with_capacity(times.len());
    let stats = simulate3_stream(model, ship, times.iter().copied(), settings, start, |s| {
        progress(s.ship.t);
        samples.push(s);
        Ok(())
    })?;
    Ok(Cable3Run { samples, stats })
}

/// [`simulate3`] through `times` produced one at a time (strictly increasing; e.g.
/// [`crate::scenario::RegularTimes`]), handing each sample, with its tow tension, to
/// `observe` instead of collecting them (its error ends the run): the memory of a run does
/// not grow with its length. The samples are [`simulate3`]'s bit for bit.
pub fn simulate3_stream(
    model: &Chain3Model,
    ship: &dyn Trajectory,
    times: impl IntoIterator<Item = f64>,
    settings: &IntegratorSettings,
    start: Start3,
    mut observe: impl FnMut(Sample3) -> Result<()>,
) -> Result<Stats> {
    let mut times = times.into_iter().peekable();
    let Some(&t0) = times.peek() else {
        return Ok(Stats::default());
    };
    let y0 = initial_state3(model, &ship.state(t0), start)?;
    let mut sys = Chain3System::new(model, ship, settings.max_angular_rate);
    let n = model.len();
    // Tow tension of each sample: one more evaluation at the recorded state.
    let mut ws = Workspace3::default();
    let mut acc = vec![0.0; 2 * n];
    integrate::integrate_stream(
        &mut sys,
        t0,
        &y0,
        ship.breakpoints(),
        times,
        settings.method,
        |t, y| {
            let st = ship.state(t);
            let (_, vel, a) = model.tow_point(&st);
            model.accelerations(vel, a, &y[..2 * n], &y[2 * n..], &mut ws, &mut acc);
            observe(Sample3 {
                ship: st,
                q: y[..2 * n].to_vec(),
                qdot: y[2 * n..].to_vec(),
                tow_tension_n: ws.tow_force().norm(),
            })
        },
    )
}

/// The towed system in 3-D at a list of times: what `simulate` output and the trackers
/// need (every node, the array pose with depth and pitch, the tow tension).
#[derive(Debug, Clone)]
pub struct ArrayTrack3 {
    /// Times, s.
    pub times: Vec<f64>,
    /// Ship states.
    pub ship: Vec<ShipState>,
    /// Node positions `p_0` (tow point) .. `p_N` (tail) at each time; z is the depth below
    /// the surface (positive down).
    pub nodes: Vec<Vec<Vector3<f64>>>,
    /// Array poses (CG, head, tail in 3-D; horizontal heading; pitch, positive head up).
    pub poses: Vec<ArrayPose3>,
    /// Tow tension at each time, N.
    pub tow_tension_n: Vec<f64>,
    /// Integrator counters.
    pub stats: Stats,
}

impl ArrayTrack3 {
    /// The horizontal projection as the planar [`super::ArrayTrack`] (nodes and array
    /// CG/head/tail without z; the heading is already that of the horizontal projection), so
    /// that consumers of the planar track (bearings, trackers, plots) take the 3-D truth
    /// unchanged.
    pub fn horizontal(&self) -> super::ArrayTrack {
        let xy = |p: &Vector3<f64>| nalgebra::Vector2::new(p.x, p.y);
        super::ArrayTrack {
            times: self.times.clone(),
            ship: self.ship.clone(),
            nodes: self
                .nodes
                .iter()
                .map(|n| n.iter().map(xy).collect())
                .collect(),
            poses: self
                .poses
                .iter()
                .map(|p| super::ArrayPose {
                    cg: xy(&p.cg),
                    head: xy(&p.head),
                    tail: xy(&p.tail),
                    heading: p.heading,
                })
                .collect(),
            stats: Some(self.stats),
        }
    }
}

impl ArrayTrack3 {
    /// A planar track lifted to 3-D: every z 0, every pitch 0, the given tow tensions (N),
    /// and the planar track's integrator counters (zero when it has none).
    pub fn from_planar(track: &super::ArrayTrack, tow_tension_n: &[f64]) -> ArrayTrack3 {
        let lift = |p: &nalgebra::Vector2<f64>| Vector3::new(p.x, p.y, 0.0);
        ArrayTrack3 {
            times: track.times.clone(),
            ship: track.ship.clone(),
            nodes: track
                .nodes
                .iter()
                .map(|n| n.iter().map(lift).collect())
                .collect(),
            poses: track
                .poses
                .iter()
                .map(|p| ArrayPose3 {
                    cg: lift(&p.cg),
                    head: lift(&p.head),
                    tail: lift(&p.tail),
                    heading: p.heading,
                    pitch: 0.0,
                })
                .collect(),
            tow_tension_n: tow_tension_n.to_vec(),
            stats: track.stats.unwrap_or_default(),
        }
    }
}

/// Simulates the 3-D chain behind `ship` from `start` and collects [`ArrayTrack3`] at
/// `times` (strictly increasing).
pub fn array_track3(
    model: &Chain3Model,
    ship: &dyn Trajectory,
    times: &[f64],
    settings: &IntegratorSettings,
    start: Start3,
) -> Result<ArrayTrack3> {
    array_track3_with_progress(model, ship, times, settings, start, &|_| {})
}

/// [`array_track3`], calling `progress(t)` at every output time `t` reached.
pub fn array_track3_with_progress(
    model: &Chain3Model,
    ship: &dyn Trajectory,
    times: &[f64],
    settings: &IntegratorSettings,
    start: Start3,
    progress: &dyn Fn(f64),
) -> Result<ArrayTrack3> {
    let run = simulate3_with_progress(model, ship, times, settings, start, progress)?;
    let nodes: Vec<Vec<Vector3<f64>>> = (0..run.samples.len())
        .map(|i| run.nodes(model, i))
        .collect();
    let poses = nodes.iter().map(|n| model.array_pose(n)).collect();
    Ok(ArrayTrack3 {
        times: times.to_vec(),
        ship: run.samples.iter().map(|s| s.ship).collect(),
        tow_tension_n: run.samples.iter().map(|s| s.tow_tension_n).collect(),
        nodes,
        poses,
        stats: run.stats,
    })
}
