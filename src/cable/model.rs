//! The cable model of a scenario, planar or in three dimensions, behind one interface: what
//! the truth, the trackers' `cable` sensor model, `simulate` and the plots run.
//!
//! `[cable] dimensions = 3` (the default) is the chain of [`super::chain3d`], with weight,
//! buoyancy and the tow point at `[ship] tow_depth_m`, started settled
//! ([`super::Start3::Settled`]: the exact equilibrium at the ship's velocity at the first
//! time); `dimensions = 2` is the planar chain of [`super::ChainModel`], started straight
//! behind the ship (its equilibrium). Both produce an [`ArrayTrack3`]: for the planar chain
//! every depth is 0 and every pitch 0 (the planar model has no vertical), and the tow
//! tension is that of the planar recursion. The horizontal quantities (CG, head, tail,
//! heading) are the horizontal projections of the 3-D ones, so every consumer of bearings
//! takes either model unchanged.

use nalgebra::{Vector2, Vector3};

use super::chain::{ArrayPose, ChainModel, Workspace};
use super::chain3d::{ArrayPose3, Chain3Model};
use super::integrate::Stats;
use super::sim::{IntegratorSettings, check_increasing, simulate_stream};
use super::sim3d::{ArrayTrack3, Start3, simulate3_stream};
use crate::error::Result;
use crate::ship::{ShipState, Trajectory};

/// A cable model: the planar chain or the chain in three dimensions.
#[derive(Debug, Clone, PartialEq)]
pub enum CableModel {
    /// The planar chain (no weight; `[cable] dimensions = 2`).
    Planar(ChainModel),
    /// The 3-D chain (weight, buoyancy, depth; `[cable] dimensions = 3`).
    Spatial(Chain3Model),
}

impl CableModel {
    /// The planar model: the model itself, or the 3-D model's links, sections, drag law,
    /// density and current (what the wake-following model and the layback use).
    pub fn planar(&self) -> &ChainModel {
        match self {
            CableModel::Planar(m) => m,
            CableModel::Spatial(m) => m.planar(),
        }
    }

    /// 2 or 3.
    pub fn dimensions(&self) -> u8 {
        match self {
            CableModel::Planar(_) => 2,
            CableModel::Spatial(_) => 3,
        }
    }

    /// Number of links.
    pub fn len(&self) -> usize {
        self.planar().len()
    }

    /// True when the chain has no links.
    pub fn is_empty(&self) -> bool {
        self.planar().is_empty()
    }

    /// The towed system behind `ship` at `times` (strictly increasing): the 3-D chain
    /// started settled at `times[0]`, or the planar chain started straight there and lifted
    /// to 3-D (depth 0, pitch 0) with its tow tension.
    pub fn track(
        &self,
        ship: &dyn Trajectory,
        times: &[f64],
        settings: &IntegratorSettings,
    ) -> Result<ArrayTrack3> {
        self.track_with_progress(ship, times, settings, &|_| {})
    }

    /// [`CableModel::track`], calling `progress(t)` at every output time `t` reached (for
    /// a progress bar; it does not change the track), planar and 3-D alike.
    pub fn track_with_progress(
        &self,
        ship: &dyn Trajectory,
        times: &[f64],
        settings: &IntegratorSettings,
        progress: &dyn Fn(f64),
    ) -> Result<ArrayTrack3> {
        let mut track = ArrayTrack3 {
            times: times.to_vec(),
            ship: Vec::with_capacity(times.len()),
            nodes: Vec::with_capacity(times.len()),
            poses: Vec::with_capacity(times.len()),
            tow_tension_n: Vec::with_capacity(times.len()),
            stats: Default::default(),
        };
        if times.is_empty() {
            return Ok(track);
        }
        check_increasing(times)?;
        track.stats = self.stream(ship, times.iter().copied(), settings, |p| {
            progress(p.ship.t);
            track.ship.push(p.ship);
            track.nodes.push(p.nodes);
            track.poses.push(p.pose);
            track.tow_tension_n.push(p.tow_tension_n);
            Ok(())
        })?;
        Ok(track)
    }

    /// The towed system behind `ship` at `times` produced one at a time (strictly
    /// increasing; e.g. [`crate::scenario::RegularTimes`]), handed to `sink` one
    /// [`TrackPoint3`] at a time instead of collected (its error ends the run): what
    /// `simulate` writes as it goes, in memory that does not grow with the span. The points
    /// are [`CableModel::track`]'s bit for bit; the integrator's counters are returned.
    pub fn stream(
        &self,
        ship: &dyn Trajectory,
        times: impl IntoIterator<Item = f64>,
        settings: &IntegratorSettings,
        mut sink: impl FnMut(TrackPoint3) -> Result<()>,
    ) -> Result<Stats> {
        match self {
            CableModel::Spatial(m) => {
                simulate3_stream(m, ship, times, settings, Start3::Settled, |s| {
                    let nodes = m.nodes(m.tow_point(&s.ship).0, &s.q);
                    let pose = m.array_pose(&nodes);
                    sink(TrackPoint3 {
                        ship: s.ship,
                        nodes,
                        pose,
                        tow_tension_n: s.tow_tension_n,
                    })
                })
            }
            CableModel::Planar(m) => {
                // The tow tension `|R_1|` of one more evaluation of the recursion at each
                // recorded state; z = 0 everywhere, pitch 0.
                let mut ws = Workspace::default();
                let mut acc = vec![0.0; m.len()];
                simulate_stream(m, ship, times, settings, |s| {
                    m.accelerations(
                        s.ship.vel,
                        s.ship.acc,
                        &s.theta,
                        &s.thetadot,
                        &mut ws,
                        &mut acc,
                    );
                    let tension = m.tow_force(&ws).norm();
                    let nodes = m.nodes(s.ship.pos, &s.theta);
                    let pose = m.array_pose(&nodes);
                    sink(TrackPoint3::lift(s.ship, &nodes, &pose, tension))
                })
            }
        }
    }
}

/// The towed system at one time, in 3-D: one row of `simulate` ([`CableModel::stream`]).
#[derive(Debug, Clone)]
pub struct TrackPoint3 {
    /// The ship's state (its time is the point's).
    pub ship: ShipState,
    /// Node positions `p_0` (tow point) .. `p_N` (tail); z is the depth below the surface
    /// (positive down).
    pub nodes: Vec<Vector3<f64>>,
    /// The array pose.
    pub pose: ArrayPose3,
    /// Tow tension, N.
    pub tow_tension_n: f64,
}

impl TrackPoint3 {
    /// A planar point lifted to 3-D: every z 0, pitch 0 (as [`ArrayTrack3::from_planar`]).
    pub fn lift(
        ship: ShipState,
        nodes: &[Vector2<f64>],
        pose: &ArrayPose,
        tow_tension_n: f64,
    ) -> TrackPoint3 {
        let lift = |p: &Vector2<f64>| Vector3::new(p.x, p.y, 0.0);
        TrackPoint3 {
            ship,
            nodes: nodes.iter().map(lift).collect(),
            pose: ArrayPose3 {
                cg: lift(&pose.cg),
                head: lift(&pose.head),
                tail: lift(&pose.tail),
                heading: pose.heading,
                pitch: 0.0,
            },
            tow_tension_n,
        }
    }
}
