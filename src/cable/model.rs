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

use super::chain::{ChainModel, Workspace};
use super::chain3d::Chain3Model;
use super::sim::{IntegratorSettings, simulate_with_progress};
use super::sim3d::{ArrayTrack3, Start3, array_track3_with_progress};
use crate::error::Result;
use crate::ship::Trajectory;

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
        match self {
            CableModel::Spatial(m) => {
                array_track3_with_progress(m, ship, times, settings, Start3::Settled, progress)
            }
            CableModel::Planar(m) => planar_track3(m, ship, times, settings, progress),
        }
    }
}

/// The planar chain's run as an [`ArrayTrack3`]: z = 0 everywhere, pitch 0, and the tow
/// tension `|R_1|` of one more evaluation of the recursion at each recorded state.
fn planar_track3(
    model: &ChainModel,
    ship: &dyn Trajectory,
    times: &[f64],
    settings: &IntegratorSettings,
    progress: &dyn Fn(f64),
) -> Result<ArrayTrack3> {
    let run = simulate_with_progress(model, ship, times, settings, progress)?;
    let mut ws = Workspace::default();
    let mut acc = vec![0.0; model.len()];
    let tension: Vec<f64> = run
        .samples
        .iter()
        .map(|s| {
            model.accelerations(
                s.ship.vel,
                s.ship.acc,
                &s.theta,
                &s.thetadot,
                &mut ws,
                &mut acc,
            );
            model.tow_force(&ws).norm()
        })
        .collect();
    let nodes: Vec<_> = (0..run.samples.len())
        .map(|i| run.nodes(model, i))
        .collect();
    let planar = super::ArrayTrack {
        times: times.to_vec(),
        ship: run.samples.iter().map(|s| s.ship).collect(),
        poses: nodes.iter().map(|n| model.array_pose(n)).collect(),
        nodes,
        stats: Some(run.stats),
    };
    Ok(ArrayTrack3::from_planar(&planar, &tension))
}
