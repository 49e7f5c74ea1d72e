//! Array poses along candidate manoeuvres from the planning cable model.
//!
//! # Two ways to the same poses
//! **Direct**: integrate the chain along each candidate's schedule from the cable state at
//! the decision time `t_d` (itself integrated once along the scenario's own legs from the
//! straight-trailing start) to the last sample time.
//!
//! **By symmetry** (used whenever it applies, and checked against the direct way in the
//! tests): the chain equations (`crate::cable::ChainModel`) are invariant under
//! translations, rotations and reflections of the horizontal plane (Morison drag and added
//! mass depend only on the velocity components along and across each link) and under time
//! shifts (the coefficients are constant) *when there is no current*. If moreover the chain
//! is straight-trailing and at rest relative to the ship at `t_d` (it is after any straight
//! run long enough to settle, and exactly so in the paper's engagement), then the chain's
//! response to a turn of `Delta` degrees at rate `omega` started at any time `s >= t_d`
//! depends only on `(Delta, omega)` and the time `s - t` since the turn began: a starboard
//! turn's response, mirrored about the initial course, is the port turn's. So one
//! **canonical** integration per `(Delta, omega)`, in a frame where the ship starts at the
//! origin heading north at `tau = 0`, serves both directions and every start time, and the
//! turns of different `Delta` at the same rate share the turning part (a "spine" integrated
//! once through the largest turn, branching into a straight continuation at each smaller
//! `Delta`). Before the turn starts the array trails straight. Mapping back: position
//! `p = p_s + R(alpha) M p_canonical`, heading `alpha + (pi - h)` for port (mirrored,
//! `M = diag(-1, 1)`) or `alpha + h` for starboard, `alpha` the rotation from north to the
//! ship's course and `p_s` the ship's position at the turn start. With the paper's default
//! grid this integrates 14 000 s of chain instead of 180 000 s.
//!
//! The shortcut is taken only when the current is exactly zero and every link is within
//! [`SETTLED_TOL`] of straight-trailing (angle in radians, rate in rad/s) at `t_d`. A
//! straight tow integrated with the default tolerances (`abs_tol = 1e-6`) wanders by about
//! 1e-6 rad and 1e-6 rad/s from the exact equilibrium, integrator noise the shortcut
//! replaces by the exact state; a deviation of 1e-4 rad moves the array CG of a 1 km chain
//! by 0.1 m. The tests compare both ways on the paper scenario.

use nalgebra::{Rotation2, Vector2};
use rayon::prelude::*;

use super::information::{ArraySample, array_bend};
use crate::cable::integrate::integrate;
use crate::cable::{ChainModel, ChainSystem, IntegratorSettings, straight_initial_state};
use crate::error::Result;
use crate::ship::{Leg, Schedule, Trajectory, TurnDirection};
use crate::units;

/// Largest link-angle deviation from straight-trailing (rad) and link rate (rad/s) at the
/// decision time for which the symmetry shortcut is used.
pub const SETTLED_TOL: f64 = 1e-4;

/// The cable state `[theta; thetadot]` at `t_d`, integrated along `ship` from the
/// straight-trailing state at `t0 <= t_d`.
pub(crate) fn state_at(
    model: &ChainModel,
    ship: &dyn Trajectory,
    t0: f64,
    t_d: f64,
    settings: &IntegratorSettings,
) -> Result<Vec<f64>> {
    let y0 = straight_initial_state(model, &ship.state(t0));
    if t_d <= t0 {
        return Ok(y0);
    }
    let mut sys = ChainSystem::new(model, ship, settings.max_angular_rate);
    let mut out = y0.clone();
    integrate(
        &mut sys,
        t0,
        &y0,
        ship.breakpoints(),
        &[t_d],
        settings.method,
        |_, y| out.copy_from_slice(y),
    )?;
    Ok(out)
}

/// True when the chain state `y` is straight-trailing behind a ship on mathematical course
/// `course` and at rest relative to it, within [`SETTLED_TOL`].
pub(crate) fn settled_straight(model: &ChainModel, y: &[f64], course: f64) -> bool {
    let n = model.len();
    let behind = course + std::f64::consts::PI;
    y[..n]
        .iter()
        .all(|&th| units::wrap_pi(th - behind).abs() <= SETTLED_TOL)
        && y[n..].iter().all(|w| w.abs() <= SETTLED_TOL)
}

fn sample_from(model: &ChainModel, t: f64, ship_pos: Vector2<f64>, theta: &[f64]) -> ArraySample {
    let nodes = model.nodes(ship_pos, theta);
    let pose = model.array_pose(&nodes);
    ArraySample {
        t,
        cg: pose.cg,
        heading: pose.heading,
        bend: array_bend(&theta[model.array_links()]),
    }
}

/// Array samples at `times` (sorted, all > `t_d`) along `ship`, integrating from the chain
/// state `y_d` at `t_d`.
pub(crate) fn direct_samples(
    model: &ChainModel,
    ship: &Schedule,
    t_d: f64,
    y_d: &[f64],
    times: &[f64],
    settings: &IntegratorSettings,
) -> Result<Vec<ArraySample>> {
    let n = model.len();
    let mut sys = ChainSystem::new(model, ship, settings.max_angular_rate);
    let mut out = Vec::with_capacity(times.len());
    // An output a rounding error away from a breakpoint (leg durations summed in floating
    // point) would leave the integrator a sliver of a step: output at the breakpoint.
    let bps = ship.breakpoints();
    let outputs: Vec<f64> = times
        .iter()
        .map(|&t| {
            bps.iter()
                .copied()
                .find(|b| (b - t).abs() <= 1e-9 * t.abs().max(1.0))
                .unwrap_or(t)
        })
        .collect();
    let mut k = 0;
    integrate(
        &mut sys,
        t_d,
        y_d,
        bps,
        &outputs,
        settings.method,
        |t, y| {
            out.push(sample_from(model, times[k], ship.state(t).pos, &y[..n]));
            k += 1;
        },
    )?;
    Ok(out)
}

/// Samples of a sensor fixed to the ship (hull mount): position and course of the ship, no
/// bend.
pub(crate) fn hull_samples(ship: &Schedule, times: &[f64]) -> Vec<ArraySample> {
    times
        .iter()
        .map(|&t| {
            let s = ship.state(t);
            ArraySample {
                t,
                cg: s.pos,
                heading: s.course_math(),
                bend: 0.0,
            }
        })
        .collect()
}

/// Where a canonical turn is flown: direction, start time, the ship's position there and
/// its mathematical course before the turn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Placement {
    pub direction: TurnDirection,
    pub start: f64,
    pub p_start: Vector2<f64>,
    /// The course before the turn, mathematical radians (counter-clockwise from east).
    pub course: f64,
}

/// A canonical-frame array sample (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Canon {
    cg: Vector2<f64>,
    heading: f64,
    bend: f64,
}

/// The canonical responses: for each rate and course change, the array at every canonical
/// time `tau` of the grid.
#[derive(Debug, Clone)]
pub(crate) struct CanonicalSet {
    taus: Vec<f64>,
    speed: f64,
    /// The straight-trailing array at tau = 0.
    straight: Canon,
    /// `[rate][delta]`: `None` when the integration failed.
    tracks: Vec<Vec<Option<Vec<Canon>>>>,
}

fn canonical_turn(speed: f64, delta_deg: f64, rate: f64) -> Schedule {
    Schedule::new(
        Vector2::zeros(),
        speed,
        0.0,
        &[Leg::Turn {
            to_course_deg: delta_deg,
            rate_deg_per_min: rate,
            direction: TurnDirection::Starboard,
        }],
    )
    .expect("canonical turns are valid")
}

fn dedup_sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * a.abs().max(1.0));
    v
}

impl CanonicalSet {
    /// Integrates the canonical responses for `rates` (deg/min) and course changes `deltas`
    /// (deg, increasing) at canonical times `taus` (> 0).
    pub(crate) fn new(
        model: &ChainModel,
        settings: &IntegratorSettings,
        speed: f64,
        rates: &[f64],
        deltas: &[f64],
        taus: Vec<f64>,
    ) -> CanonicalSet {
        let taus = dedup_sorted(taus);
        let tau_max = taus.last().copied().unwrap_or(0.0);
        let n = model.len();
        let start = canonical_turn(speed, *deltas.last().expect("deltas"), rates[0]);
        let y0 = straight_initial_state(model, &start.state(0.0));
        let straight = {
            let s = sample_from(model, 0.0, Vector2::zeros(), &y0[..n]);
            Canon {
                cg: s.cg,
                heading: s.heading,
                bend: s.bend,
            }
        };
        let to_canon = |ship: &Schedule, t: f64, y: &[f64]| {
            let s = sample_from(model, t, ship.state(t).pos, &y[..n]);
            Canon {
                cg: s.cg,
                heading: s.heading,
                bend: s.bend,
            }
        };
        let tracks = rates
            .par_iter()
            .map(|&rate| {
                let spine = canonical_turn(speed, *deltas.last().expect("deltas"), rate);
                let turns: Vec<Schedule> = deltas
                    .iter()
                    .map(|&d| canonical_turn(speed, d, rate))
                    .collect();
                let ends: Vec<f64> = turns.iter().map(|s| s.end_of_legs()).collect();
                let spine_end = spine.end_of_legs().min(tau_max);
                let mut outs: Vec<f64> = taus.iter().copied().filter(|&t| t <= spine_end).collect();
                outs.extend(ends.iter().copied().filter(|&e| e < tau_max));
                let outs = dedup_sorted(outs);
                let mut sys = ChainSystem::new(model, &spine, settings.max_angular_rate);
                let mut states: Vec<(f64, Vec<f64>)> = Vec::with_capacity(outs.len());
                let spine_ok = integrate(
                    &mut sys,
                    0.0,
                    &y0,
                    spine.breakpoints(),
                    &outs,
                    settings.method,
                    |t, y| states.push((t, y.to_vec())),
                )
                .is_ok();
                let find = |t: f64| {
                    let i = states.partition_point(|(s, _)| *s < t - 1e-9 * t.max(1.0));
                    states
                        .get(i)
                        .filter(|(s, _)| (s - t).abs() <= 1e-9 * t.max(1.0))
                        .map(|(_, y)| y.as_slice())
                };
                (0..deltas.len())
                    .into_par_iter()
                    .map(|i| {
                        if !spine_ok {
                            return None;
                        }
                        let turn = &turns[i];
                        let end = ends[i];
                        let mut track: Vec<Canon> = Vec::with_capacity(taus.len());
                        for &t in taus.iter().take_while(|&&t| t <= end) {
                            track.push(to_canon(turn, t, find(t)?));
                        }
                        let rest: Vec<f64> = taus.iter().copied().filter(|&t| t > end).collect();
                        if !rest.is_empty() {
                            let y_end = find(end)?;
                            let mut sys = ChainSystem::new(model, turn, settings.max_angular_rate);
                            integrate(
                                &mut sys,
                                end,
                                y_end,
                                turn.breakpoints(),
                                &rest,
                                settings.method,
                                |t, y| track.push(to_canon(turn, t, y)),
                            )
                            .ok()?;
                        }
                        Some(track)
                    })
                    .collect()
            })
            .collect();
        CanonicalSet {
            taus,
            speed,
            straight,
            tracks,
        }
    }

    /// The array samples of the turn `(rate index, delta index)` placed by `at`, at the
    /// (absolute) `times`; `None` when its integration failed.
    pub(crate) fn samples(
        &self,
        rate: usize,
        delta: usize,
        at: &Placement,
        times: &[f64],
    ) -> Option<Vec<ArraySample>> {
        let track = self.tracks[rate][delta].as_ref()?;
        let (start, p_start) = (at.start, at.p_start);
        let port = at.direction == TurnDirection::Port;
        let alpha = at.course - std::f64::consts::FRAC_PI_2;
        let rot = Rotation2::new(alpha);
        times
            .iter()
            .map(|&t| {
                let tau = t - start;
                let c = if tau <= 1e-9 * t.abs().max(1.0) {
                    Canon {
                        cg: self.straight.cg + Vector2::new(0.0, self.speed * tau),
                        ..self.straight
                    }
                } else {
                    let i = self
                        .taus
                        .partition_point(|&s| s < tau - 1e-9 * tau.max(1.0));
                    let found = self
                        .taus
                        .get(i)
                        .filter(|&&s| (s - tau).abs() <= 1e-9 * tau.max(1.0));
                    *track.get(found.map(|_| i)?)?
                };
                let (m, h) = if port {
                    (
                        Vector2::new(-c.cg.x, c.cg.y),
                        std::f64::consts::PI - c.heading,
                    )
                } else {
                    (c.cg, c.heading)
                };
                Some(ArraySample {
                    t,
                    cg: p_start + rot * m,
                    heading: units::wrap_pi(alpha + h),
                    bend: c.bend,
                })
            })
            .collect()
    }
}
