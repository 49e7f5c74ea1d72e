//! Sensor poses and the sensor-position models a tracker can be given.
//!
//! With a towed array the bearing is measured at the array, hundreds of metres astern; where
//! a tracker *believes* the sensor is decides how biased its bearings' geometry is
//! (docs/tracking.md, *Where the sensor is*). The models, interchangeable:
//!
//! - [`SensorModel::Ship`]: the sensor is at the ship (the naive assumption; right for a
//!   hull-mounted sensor);
//! - [`SensorModel::Wake`]: the array CG is on the ship's own past track one layback ago
//!   (the common operational approximation, [`crate::cable::wake_pose`]);
//! - [`SensorModel::Cable`]: the array CG and heading from the tracker's own cable model
//!   ([`crate::cable::simulate`]), which may differ from the truth's (links, drag law,
//!   coefficients, current).
//!
//! Truth bearings always come from the *true* sensor: the truth cable model's array CG for a
//! towed array, the ship for a hull-mounted sensor. With a hull-mounted sensor every model
//! puts the sensor at the ship: there is no cable.
//!
//! With a `[truth_spread]` table each run has a truth of its own ([`RunTruth`]: a current,
//! drag factors, navigation errors), the truth array from [`truth_poses`] and the models'
//! poses along the navigated ship track.

mod spread;

pub use spread::{RunTruth, SpreadPart, TruthDraw, spread_rng, truth_poses};

use nalgebra::Vector2;

use crate::cable::{self, ChainModel, IntegratorSettings, TowModel};
use crate::error::{Error, Result};
use crate::scenario::{Scenario, SensorMount};
use crate::ship::Trajectory;

/// Where a measurement was taken from: position (m) and, for a line array, the axis heading
/// (mathematical radians, from tail to head; the ship's course for a hull sensor).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorPose {
    /// Time, s.
    pub t: f64,
    /// Position, m.
    pub position: Vector2<f64>,
    /// Axis heading (direction from tail to head), mathematical radians (counter-clockwise
    /// from east; `units::math_rad_to_nautical_deg` gives the nautical one). For a sensor at
    /// the ship: the ship's course over ground, also mathematical radians.
    pub heading: f64,
}

/// A sensor-position model a tracker can be told to use.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Deserialize, serde::Serialize,
)]
#[serde(rename_all = "lowercase")]
pub enum SensorModel {
    /// The sensor is at the ship.
    Ship,
    /// The wake-following model.
    Wake,
    /// The tracker's own cable model.
    Cable,
}

impl SensorModel {
    /// Every model, in table order.
    pub const ALL: [SensorModel; 3] = [SensorModel::Ship, SensorModel::Wake, SensorModel::Cable];

    /// Name as used on the command line and in CSV files.
    pub fn name(self) -> &'static str {
        match self {
            SensorModel::Ship => "ship",
            SensorModel::Wake => "wake",
            SensorModel::Cable => "cable",
        }
    }

    /// Parses a name (`ship`, `wake`, `cable`).
    pub fn from_name(name: &str) -> Option<SensorModel> {
        SensorModel::ALL.into_iter().find(|m| m.name() == name)
    }
}

fn ship_poses(ship: &dyn Trajectory, times: &[f64]) -> Vec<SensorPose> {
    times
        .iter()
        .map(|&t| {
            let s = ship.state(t);
            SensorPose {
                t,
                position: s.pos,
                heading: s.course_math(),
            }
        })
        .collect()
}

fn towed_poses(
    model: &ChainModel,
    ship: &dyn Trajectory,
    times: &[f64],
    kind: TowModel,
    settings: &IntegratorSettings,
) -> Result<Vec<SensorPose>> {
    // The cable model starts straight-trailing at its first time: start it at t = 0 (or
    // the first sample if earlier) so that the sample times see a settled chain.
    let t0 = times.first().copied().unwrap_or(0.0).min(0.0);
    towed_poses_from(model, ship, times, kind, settings, t0)
}

/// [`towed_poses`] with the cable started straight-trailing at `t0` (at or before the first
/// sample).
fn towed_poses_from(
    model: &ChainModel,
    ship: &dyn Trajectory,
    times: &[f64],
    kind: TowModel,
    settings: &IntegratorSettings,
    t0: f64,
) -> Result<Vec<SensorPose>> {
    let mut all: Vec<f64> = Vec::with_capacity(times.len() + 1);
    if times.first().is_some_and(|&t| t > t0) {
        all.push(t0);
    }
    all.extend_from_slice(times);
    let track = cable::array_track(model, ship, &all, kind, settings)?;
    let skip = all.len() - times.len();
    Ok(track
        .poses
        .iter()
        .skip(skip)
        .zip(times)
        .map(|(p, &t)| SensorPose {
            t,
            position: p.cg,
            heading: p.heading,
        })
        .collect())
}

/// Poses of the sensor under a model, at `times` (strictly increasing), for a sensor of the
/// given mount towed by `chain` behind `ship`.
pub fn model_poses(
    model: SensorModel,
    mount: SensorMount,
    chain: &ChainModel,
    ship: &dyn Trajectory,
    times: &[f64],
    settings: &IntegratorSettings,
) -> Result<Vec<SensorPose>> {
    match (mount, model) {
        (SensorMount::Hull, _) | (SensorMount::Towed, SensorModel::Ship) => {
            Ok(ship_poses(ship, times))
        }
        (SensorMount::Towed, SensorModel::Wake) => {
            towed_poses(chain, ship, times, TowModel::Wake, settings)
        }
        (SensorMount::Towed, SensorModel::Cable) => {
            towed_poses(chain, ship, times, TowModel::Cable, settings)
        }
    }
}

/// The poses of a scenario's sensor: the truth (from the `[cable]` model) and what each
/// sensor-position model tells the tracker (from `[tracker.cable]`), at the sample times.
#[derive(Debug, Clone)]
pub struct SensorGeometry {
    /// Sample times, s.
    pub times: Vec<f64>,
    /// The true sensor poses.
    pub truth: Vec<SensorPose>,
    /// Poses under each model, in [`SensorModel::ALL`] order.
    pub assumed: [Vec<SensorPose>; 3],
    /// The mount.
    pub mount: SensorMount,
}

impl SensorGeometry {
    /// Computes the geometry of `scenario` along `ship` (normally the scenario's own
    /// trajectory).
    pub fn new(scenario: &Scenario, ship: &dyn Trajectory) -> Result<SensorGeometry> {
        let times = scenario.sample_times()?;
        let mount = scenario.sensor_spec()?.mount;
        let settings = scenario.integrator_settings();
        let truth_chain = scenario.chain_model();
        let tracker_chain = scenario.tracker_chain_model();
        let truth = match mount {
            SensorMount::Hull => ship_poses(ship, &times),
            SensorMount::Towed => {
                towed_poses(&truth_chain, ship, &times, TowModel::Cable, &settings)?
            }
        };
        let pose = |m| model_poses(m, mount, &tracker_chain, ship, &times, &settings);
        let assumed = [
            pose(SensorModel::Ship)?,
            pose(SensorModel::Wake)?,
            // Reuse the truth run when the tracker's cable model is the truth's.
            if tracker_chain == truth_chain && mount == SensorMount::Towed {
                truth.clone()
            } else {
                pose(SensorModel::Cable)?
            },
        ];
        Ok(SensorGeometry {
            times,
            truth,
            assumed,
            mount,
        })
    }

    /// Poses under `model`.
    pub fn poses(&self, model: SensorModel) -> &[SensorPose] {
        let i = SensorModel::ALL
            .iter()
            .position(|&m| m == model)
            .expect("every model is listed");
        &self.assumed[i]
    }
}

/// Parses a comma-separated list of sensor-model names, naming the bad one.
pub fn parse_models(list: &str, what: &str) -> Result<Vec<SensorModel>> {
    list.split(',')
        .map(|n| {
            SensorModel::from_name(n.trim()).ok_or_else(|| {
                Error::invalid(
                    "command line",
                    what,
                    format!("unknown sensor model '{n}' (allowed: ship, wake, cable)"),
                )
            })
        })
        .collect()
}
