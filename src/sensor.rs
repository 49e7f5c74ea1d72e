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

use nalgebra::{Vector2, Vector3};

use crate::cable::{self, CableModel, ChainModel, IntegratorSettings, TowModel};
use crate::error::{Error, Result};
use crate::scenario::{Scenario, SensorMount};
use crate::ship::Trajectory;

/// Where a measurement was taken from: horizontal position (m), and, for a line array, the
/// axis heading (mathematical radians, from tail to head; the ship's course for a hull
/// sensor), depth and pitch.
///
/// The array's 3-D axis (unit vector from tail to head; x east, y north, z down) is
/// `(cos pitch cos heading, cos pitch sin heading, -sin pitch)`: [`SensorPose::axis`]. For
/// the ship, a hull sensor, the wake model and the planar chain, depth and pitch are 0 (the
/// planar model has no vertical); for the 3-D chain they are those of the array CG and the
/// array chord ([`crate::cable::ArrayPose3`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorPose {
    /// Time, s.
    pub t: f64,
    /// Horizontal position, m (for a towed array the horizontal projection of the CG).
    pub position: Vector2<f64>,
    /// Axis heading (direction from tail to head of the horizontal projection of the array
    /// chord), mathematical radians (counter-clockwise from east;
    /// `units::math_rad_to_nautical_deg` gives the nautical one). For a sensor at the ship:
    /// the ship's course over ground, also mathematical radians.
    pub heading: f64,
    /// Depth below the surface, m (z positive down; 0 for ship, hull, wake and planar).
    pub depth: f64,
    /// Pitch of the array chord from the horizontal, radians, positive head up (0 for ship,
    /// hull, wake and planar).
    pub pitch: f64,
}

impl SensorPose {
    /// The array's axis in 3-D, unit, from tail to head (x east, y north, z down).
    ///
    /// A zero angle skips its `sin_cos` (`sin(+-0) = +-0` and `cos(+-0) = 1` exactly, so the
    /// bits are the same): the pitch is zero for every planar sensor, and so is the heading
    /// of a straight tow in a line-array tracker's axis frame.
    #[inline]
    pub fn axis(&self) -> nalgebra::Vector3<f64> {
        let (sp, cp) = sin_cos_exact_zero(self.pitch);
        let (sh, ch) = sin_cos_exact_zero(self.heading);
        nalgebra::Vector3::new(cp * ch, cp * sh, -sp)
    }
}

/// `x.sin_cos()`, with `(x, 1)` returned without a call for `x = +-0` (the same bits).
#[inline]
fn sin_cos_exact_zero(x: f64) -> (f64, f64) {
    if x == 0.0 { (x, 1.0) } else { x.sin_cos() }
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
                depth: 0.0,
                pitch: 0.0,
            }
        })
        .collect()
}

/// Sample times with `t = min(0, times[0])` put in front when earlier than the first time:
/// a cable model starts (settled or straight) at its first time, so the sample times see a
/// chain that has run since t = 0. Returns the times and how many were put in front.
fn with_start(times: &[f64]) -> (Vec<f64>, usize) {
    let t0 = times.first().copied().unwrap_or(0.0).min(0.0);
    let mut all: Vec<f64> = Vec::with_capacity(times.len() + 1);
    if times.first().is_some_and(|&t| t > t0) {
        all.push(t0);
    }
    all.extend_from_slice(times);
    let skip = all.len() - times.len();
    (all, skip)
}

fn wake_poses(
    model: &ChainModel,
    ship: &dyn Trajectory,
    times: &[f64],
    settings: &IntegratorSettings,
) -> Result<Vec<SensorPose>> {
    let track = cable::array_track(model, ship, times, TowModel::Wake, settings)?;
    Ok(track
        .poses
        .iter()
        .zip(times)
        .map(|(p, &t)| SensorPose {
            t,
            position: p.cg,
            heading: p.heading,
            depth: 0.0,
            pitch: 0.0,
        })
        .collect())
}

/// The poses of a towed array on the cable `model` (planar or 3-D) behind `ship` at `times`
/// (strictly increasing): horizontal position the horizontal projection of the array CG,
/// heading the horizontal heading of the array chord, depth the CG's, pitch the chord's.
/// The chain starts at `min(0, times[0])` (the 3-D chain settled, the planar one straight).
///
/// This is the one function that computes the truth poses of a scenario's chain: a study
/// that draws its own truth per run builds the run's model with
/// [`Scenario::cable_model_with`] (its current, its drag coefficients) and calls this.
pub fn cable_poses(
    model: &CableModel,
    ship: &dyn Trajectory,
    times: &[f64],
    settings: &IntegratorSettings,
) -> Result<Vec<SensorPose>> {
    let (all, skip) = with_start(times);
    let track = model.track(ship, &all, settings)?;
    Ok(track
        .poses
        .iter()
        .skip(skip)
        .zip(times)
        .map(|(p, &t)| SensorPose {
            t,
            position: Vector2::new(p.cg.x, p.cg.y),
            heading: p.heading,
            depth: p.cg.z,
            pitch: p.pitch,
        })
        .collect())
}

/// Poses of the sensor under a model, at `times` (strictly increasing), for a sensor of the
/// given mount towed by `chain` behind `ship` (the wake model lays `chain`'s planar links on
/// the ship's past track).
pub fn model_poses(
    model: SensorModel,
    mount: SensorMount,
    chain: &CableModel,
    ship: &dyn Trajectory,
    times: &[f64],
    settings: &IntegratorSettings,
) -> Result<Vec<SensorPose>> {
    match (mount, model) {
        (SensorMount::Hull, _) | (SensorMount::Towed, SensorModel::Ship) => {
            Ok(ship_poses(ship, times))
        }
        (SensorMount::Towed, SensorModel::Wake) => {
            wake_poses(chain.planar(), ship, times, settings)
        }
        (SensorMount::Towed, SensorModel::Cable) => cable_poses(chain, ship, times, settings),
    }
}

/// The poses of a scenario's sensor: the truth (from the `[cable]` model, planar or 3-D) and
/// what each sensor-position model tells the tracker (from `[tracker.cable]` in the
/// tracker's own dimensions), at the sample times.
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
        let tracker_settings = scenario.tracker_integrator_settings();
        let truth_chain = scenario.cable_model()?;
        let tracker_chain = scenario.tracker_cable_model()?;
        let truth = match mount {
            SensorMount::Hull => ship_poses(ship, &times),
            SensorMount::Towed => cable_poses(&truth_chain, ship, &times, &settings)?,
        };
        let pose = |m| model_poses(m, mount, &tracker_chain, ship, &times, &tracker_settings);
        let assumed = [
            pose(SensorModel::Ship)?,
            pose(SensorModel::Wake)?,
            // Reuse the truth run when the tracker's cable model is the truth's.
            if tracker_chain == truth_chain
                && tracker_settings == settings
                && mount == SensorMount::Towed
            {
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

/// The horizontal unit axis of a line array at `pose`, from tail to head: `(cos psi, sin
/// psi)` with `psi` the pose's heading (docs/tracking.md, *Towed line arrays*): the
/// direction the side of the array (port, starboard) is taken from. The cone itself uses
/// the 3-D axis [`SensorPose::axis`] ([`cone_geometry`]).
#[inline]
pub fn array_axis(pose: &SensorPose) -> Vector2<f64> {
    let (s, c) = pose.heading.sin_cos();
    Vector2::new(c, s)
}

/// The horizontal line of sight from the acoustic centre at `pose` (its position, the
/// array CG) to a target at `target`: the difference `target - position`, m (not
/// normalised; its norm is the horizontal range).
#[inline]
pub fn line_of_sight(pose: &SensorPose, target: &Vector2<f64>) -> Vector2<f64> {
    target - pose.position
}

/// The 3-D line of sight from the acoustic centre at `pose` (horizontal position, depth
/// `pose.depth`) to a target at horizontal position `target` and depth `target_depth_m`:
/// `d = (x_t - x_a, y_t - y_a, z_t - z_a)`, m, z positive down (the frame of
/// [`SensorPose::axis`]); not normalised.
#[inline]
pub fn line_of_sight_3d(
    pose: &SensorPose,
    target: &Vector2<f64>,
    target_depth_m: f64,
) -> Vector3<f64> {
    Vector3::new(
        target.x - pose.position.x,
        target.y - pose.position.y,
        target_depth_m - pose.depth,
    )
}

/// The conical angle `beta` in `[0, pi]` between a horizontal array axis `axis` (unit) and a
/// horizontal line of sight `los` (any length): `cos beta = axis . los / |los|`, computed as
/// `atan2(|axis x los|, axis . los)` (the crate's fast `atan2`, within 2 ulp of the C
/// library's), which is accurate at endfire and broadside alike (an arc cosine loses half
/// the digits near 0 and pi). The planar case of [`conical_angle_3d`], which gives the same
/// bits for horizontal vectors.
#[inline]
pub fn conical_angle(axis: &Vector2<f64>, los: &Vector2<f64>) -> f64 {
    let cross = axis.x * los.y - axis.y * los.x;
    let dot = axis.x * los.x + axis.y * los.y;
    crate::fastmath::atan2(cross.abs(), dot)
}

/// `a x d` for 3-vectors, component by component (written out so that for horizontal
/// vectors the x and y components are signed zeros and the z component is the planar
/// cross product's bits).
#[inline]
pub fn cross_3d(a: &Vector3<f64>, d: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        a.y * d.z - a.z * d.y,
        a.z * d.x - a.x * d.z,
        a.x * d.y - a.y * d.x,
    )
}

/// `|c| = sqrt(c_x^2 + c_y^2 + c_z^2)`, summed in that order; when `c_x = c_y = 0` (a
/// horizontal axis and line of sight) and `1e-150 <= |c_z| <= 1e150`, `|c_z|` itself
/// without the square root, which is the same bits: `0 + 0 + c_z^2 = c_z^2`, and
/// `sqrt(c_z^2) = |c_z|` exactly in binary floating point for a `c_z^2` that neither
/// underflows nor overflows.
#[inline]
pub fn cross_norm(c: &Vector3<f64>) -> f64 {
    let z = c.z.abs();
    if c.x == 0.0 && c.y == 0.0 && (1e-150..=1e150).contains(&z) {
        z
    } else {
        (c.x * c.x + c.y * c.y + c.z * c.z).sqrt()
    }
}

/// The conical angle `beta` in `[0, pi]` between a 3-D array axis `axis` (unit) and a 3-D
/// line of sight `los`: `cos beta = a . d / |d|`, computed as `atan2(|a x d|, a . d)` with
/// `|a x d| = sqrt(c_x^2 + c_y^2 + c_z^2)` and `a . d = a_x d_x + a_y d_y + a_z d_z` summed in
/// that order. For a horizontal axis and line of sight (pitch 0, target at the array's
/// depth) `c_x, c_y, a_z d_z` are zeros, `sqrt(c_z^2) = |c_z|` exactly (in binary floating
/// point, barring underflow), and the result is [`conical_angle`]'s, bit for bit.
#[inline]
pub fn conical_angle_3d(axis: &Vector3<f64>, los: &Vector3<f64>) -> f64 {
    let c = cross_3d(axis, los);
    let cross = cross_norm(&c);
    let dot = axis.x * los.x + axis.y * los.y + axis.z * los.z;
    crate::fastmath::atan2(cross, dot)
}

/// The true conical angle at `pose` of a target at horizontal position `target`, depth
/// `target_depth_m`: [`conical_angle_3d`] of the 3-D axis [`SensorPose::axis`] (heading and
/// pitch) and the 3-D line of sight [`line_of_sight_3d`] (the array's and the target's
/// depths). The one place the cone's geometry is written (the tracker's model,
/// `tracking::LineArrayModel`, uses the same two vectors).
#[inline]
pub fn cone_geometry(pose: &SensorPose, target: &Vector2<f64>, target_depth_m: f64) -> f64 {
    conical_angle_3d(
        &pose.axis(),
        &line_of_sight_3d(pose, target, target_depth_m),
    )
}

/// The array-pose models a line-array tracker can be given: where the array is *and which
/// way it heads* (docs/tracking.md, *Towed line arrays*). The first three are the
/// [`SensorModel`]s (their positions and headings); `compass` takes the position from the
/// tracker's cable model and the heading from the array's heading sensors, the true heading
/// plus a bias and Gaussian noise ([`compass_poses`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ArrayPoseModel {
    /// The array at the ship, heading the ship's course.
    Ship,
    /// Position and heading along the ship's past track, one layback astern.
    Wake,
    /// Position and heading from the tracker's cable model.
    Cable,
    /// Position from the tracker's cable model, heading measured (noise and bias).
    Compass,
}

impl ArrayPoseModel {
    /// Every model, in table order.
    pub const ALL: [ArrayPoseModel; 4] = [
        ArrayPoseModel::Ship,
        ArrayPoseModel::Wake,
        ArrayPoseModel::Cable,
        ArrayPoseModel::Compass,
    ];

    /// Name as used on the command line and in CSV files.
    pub fn name(self) -> &'static str {
        match self {
            ArrayPoseModel::Ship => "ship",
            ArrayPoseModel::Wake => "wake",
            ArrayPoseModel::Cable => "cable",
            ArrayPoseModel::Compass => "compass",
        }
    }

    /// Parses a name.
    pub fn from_name(name: &str) -> Option<ArrayPoseModel> {
        ArrayPoseModel::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The sensor model whose positions this model uses.
    pub fn position_model(self) -> SensorModel {
        match self {
            ArrayPoseModel::Ship => SensorModel::Ship,
            ArrayPoseModel::Wake => SensorModel::Wake,
            ArrayPoseModel::Cable | ArrayPoseModel::Compass => SensorModel::Cable,
        }
    }
}

/// Parses a comma-separated list of array-pose model names, naming the bad one.
pub fn parse_array_models(list: &str, what: &str) -> Result<Vec<ArrayPoseModel>> {
    list.split(',')
        .map(|n| {
            ArrayPoseModel::from_name(n.trim()).ok_or_else(|| {
                Error::invalid(
                    "command line",
                    what,
                    format!("unknown sensor model '{n}' (allowed: ship, wake, cable, compass)"),
                )
            })
        })
        .collect()
}

/// The `compass` model's poses: the positions of `cable` (the tracker's cable model) with
/// the headings of `truth` measured by a heading sensor, `psi + bias + sd n_k`, one
/// standard normal `n_k` per sample from `normals` (the caller draws them from a stream of
/// their own, so that adding the compass changes no other draw).
pub fn compass_poses(
    cable: &[SensorPose],
    truth: &[SensorPose],
    sd_rad: f64,
    bias_rad: f64,
    normals: &[f64],
) -> Vec<SensorPose> {
    cable
        .iter()
        .zip(truth)
        .zip(normals)
        .map(|((c, t), n)| SensorPose {
            heading: crate::units::wrap_pi(t.heading + bias_rad + sd_rad * n),
            ..*c
        })
        .collect()
}
