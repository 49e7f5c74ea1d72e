//! Cable-array dynamics: the chain of rigid links, its integrators, the steady state and the
//! wake-following baseline.
//!
//! The scenario's cable builders ([`crate::scenario::Scenario::cable_model`] (the truth,
//! planar or 3-D: [`CableModel`]), [`crate::scenario::Scenario::tracker_cable_model`],
//! [`crate::scenario::Scenario::chain_model`] (planar),
//! [`crate::scenario::Scenario::tracker_chain_model`],
//! [`crate::scenario::Scenario::integrator_settings`], [`chain_model_from`]) are defined here,
//! with the types they build.

mod chain;
pub mod chain3d;
mod from_scenario;
mod implicit;
mod implicit3d;
pub mod integrate;
mod model;
mod sim;
pub mod sim3d;
pub mod steady;
pub mod steady3d;
mod wake;

pub use chain::{ArrayPose, ChainModel, DragLaw, Link, SectionProps, Workspace};
pub use chain3d::{ArrayPose3, Chain3Model, Chart, Workspace3};
pub use from_scenario::chain_model_from;
pub use integrate::{Method, OdeSystem, Stats};
pub use model::{CableModel, TrackPoint3};
pub use sim::{
    CableRun, ChainSystem, IntegratorSettings, Sample, flow_aligned_initial_state, simulate,
    simulate_from, simulate_stream, simulate_with_progress, straight_initial_state,
};
pub use sim3d::{
    ArrayTrack3, Cable3Run, Chain3System, Sample3, Start3, array_track3,
    array_track3_with_progress, initial_state3, simulate3, simulate3_stream,
    simulate3_with_progress,
};
pub use steady3d::{Equilibrium3, Steady3, equilibrium, steady3};
pub use wake::{wake_nodes, wake_pose};

use crate::error::Result;
use crate::ship::{ShipState, Trajectory};
use nalgebra::Vector2;

/// How the towed system's position is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TowModel {
    /// The cable-array dynamics.
    Cable,
    /// The wake-following model: the chain laid on the ship's past track.
    Wake,
}

impl TowModel {
    /// Name as used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            TowModel::Cable => "cable",
            TowModel::Wake => "wake",
        }
    }
}

/// The towed system at a list of times.
#[derive(Debug, Clone)]
pub struct ArrayTrack {
    /// Times, s.
    pub times: Vec<f64>,
    /// Ship states.
    pub ship: Vec<ShipState>,
    /// Node positions `p_0` (tow point) .. `p_N` (tail) at each time.
    pub nodes: Vec<Vec<Vector2<f64>>>,
    /// Array poses.
    pub poses: Vec<ArrayPose>,
    /// Integrator counters (cable model only).
    pub stats: Option<Stats>,
}

/// Positions of the towed system behind `ship` at `times` (strictly increasing) by the
/// chosen model. The cable model starts straight-trailing at `times[0]`.
pub fn array_track(
    model: &ChainModel,
    ship: &dyn Trajectory,
    times: &[f64],
    kind: TowModel,
    settings: &IntegratorSettings,
) -> Result<ArrayTrack> {
    array_track_with_progress(model, ship, times, kind, settings, &|_| {})
}

/// [`array_track`], calling `progress(t)` at every output time `t` the cable model reaches
/// (for a progress bar; it does not change the track).
pub fn array_track_with_progress(
    model: &ChainModel,
    ship: &dyn Trajectory,
    times: &[f64],
    kind: TowModel,
    settings: &IntegratorSettings,
    progress: &dyn Fn(f64),
) -> Result<ArrayTrack> {
    let (ship_states, nodes, stats) = match kind {
        TowModel::Cable => {
            let run = sim::simulate_with_progress(model, ship, times, settings, progress)?;
            let nodes = (0..run.samples.len())
                .map(|i| run.nodes(model, i))
                .collect();
            let ships = run.samples.iter().map(|s| s.ship).collect();
            (ships, nodes, Some(run.stats))
        }
        TowModel::Wake => (
            times.iter().map(|&t| ship.state(t)).collect(),
            times
                .iter()
                .map(|&t| wake_nodes(model, ship, t))
                .collect::<Vec<_>>(),
            None,
        ),
    };
    let poses = nodes.iter().map(|n| model.array_pose(n)).collect();
    Ok(ArrayTrack {
        times: times.to_vec(),
        ship: ship_states,
        nodes,
        poses,
        stats,
    })
}

/// The wake-following model at time `t` as a 3-D point (z 0, pitch 0, no tow tension: 0),
/// the row [`array_track`] with [`TowModel::Wake`] lifted by [`ArrayTrack3::from_planar`]
/// gives at `t`.
pub fn wake_point(model: &ChainModel, ship: &dyn Trajectory, t: f64) -> TrackPoint3 {
    let nodes = wake_nodes(model, ship, t);
    let pose = model.array_pose(&nodes);
    TrackPoint3::lift(ship.state(t), &nodes, &pose, 0.0)
}
