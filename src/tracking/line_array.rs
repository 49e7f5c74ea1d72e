//! Conical-angle measurements of a towed line array (docs/tracking.md, *Towed line arrays*).
//!
//! A line array measures the conical angle `beta` in `[0, pi]` between its 3-D axis `a` (unit,
//! tail to head: [`SensorPose::axis`], heading and pitch) and the 3-D line of sight `d` from
//! its acoustic centre (depth `pose.depth`) to the target (at the target depth, a known
//! parameter of the tracker: `[target] depth_m`):
//!
//! ```text
//! cos beta = a . d / |d|,    beta = atan2(|a x d|, a . d)
//! ```
//!
//! The tracker's state is horizontal (`x, y, v_x, v_y`); the depths and the pitch enter
//! `h(x)` and its Jacobian as known parameters. With `n = a x d`, `u = n / |n|`,
//!
//! ```text
//! dbeta/dd = (u x d) / |d|^2,    H = [(u x d)_x, (u x d)_y, 0, 0] / |d|^2
//! ```
//!
//! (from `d beta = (c d s - s d c) / (c^2 + s^2)` with `c = a . d`, `s = |n|`; zero across
//! the axis exactly at endfire, where `beta` has its kink).
//!
//! In the horizontal plane (pitch 0, target at the array's depth), with `psi` the axis
//! heading and `theta` the true bearing (mathematical angles), `beta = |wrap(theta - psi)|`:
//! the two bearings the cone admits are `psi + beta` (port, left of the axis) and `psi -
//! beta` (starboard), a target and its mirror in the axis give the same `beta`, and the
//! Jacobian is the bearing's with the sign of the side, `sign(a x d) [-d_y, d_x, 0, 0] /
//! |d|^2`; the 3-D formulas then give the planar ones' bits. With a pitch the mirror in the
//! vertical plane of the axis still gives the same `beta`.
//!
//! The noise laws ([`ConeNoise`]): constant in `beta`, or constant in `u = cos beta`, whose
//! first-order standard deviation in `beta` is `sd_u / sin beta`, capped near endfire (the
//! cap stands in for the blind sector a real array has there). A noisy cone is folded back
//! into `[0, pi]` (`-b -> b`, `pi + b -> pi - b`), as an angle between two directions is.
//!
//! The array axis and the line of sight come from [`SensorPose::axis`] and
//! [`crate::sensor::line_of_sight_3d`], the angle from [`crate::sensor::conical_angle_3d`]:
//! the one place the geometry is written.

use nalgebra::{SMatrix, SVector, Vector1, Vector2, Vector3};

use crate::error::{Error, Result};
use crate::sensor::{SensorPose, conical_angle_3d, cross_3d, cross_norm, line_of_sight_3d};
use crate::units;

use super::models::{Measurement, MeasurementModel};
use super::state::StateVector;

/// A conical-angle measurement with the array pose it was taken from.
pub type ConeMeasurement = Measurement<LineArrayModel, 1>;

/// The side of the array axis a target is on (looking from tail to head).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// Left of the axis: bearing `psi + beta`.
    Port,
    /// Right of the axis: bearing `psi - beta`.
    Starboard,
}

impl Side {
    /// `+1` for port, `-1` for starboard: the bearing is `psi + sign beta`.
    pub fn sign(self) -> f64 {
        match self {
            Side::Port => 1.0,
            Side::Starboard => -1.0,
        }
    }

    /// The side of a line of sight `los` from an axis `axis`: port when `axis x los > 0`,
    /// starboard when `< 0`, `None` on the axis.
    pub fn of(axis: &Vector2<f64>, los: &Vector2<f64>) -> Option<Side> {
        let c = axis.x * los.y - axis.y * los.x;
        if c > 0.0 {
            Some(Side::Port)
        } else if c < 0.0 {
            Some(Side::Starboard)
        } else {
            None
        }
    }

    /// The other side.
    pub fn mirror(self) -> Side {
        match self {
            Side::Port => Side::Starboard,
            Side::Starboard => Side::Port,
        }
    }

    /// `port` or `starboard`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Port => "port",
            Side::Starboard => "starboard",
        }
    }
}

/// The two bearings (mathematical, rad, in (-pi, pi]) a cone `beta` admits from an array
/// heading `heading`: `(port, starboard) = (wrap(psi + beta), wrap(psi - beta))`.
pub fn branch_bearings(heading: f64, beta: f64) -> (f64, f64) {
    (
        units::wrap_pi(heading + beta),
        units::wrap_pi(heading - beta),
    )
}

/// How the conical-angle noise depends on the angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConeNoise {
    /// Gaussian in `beta` with a constant standard deviation `sd_rad`.
    Constant {
        /// Standard deviation, rad.
        sd_rad: f64,
    },
    /// Gaussian in `u = cos beta` with standard deviation `sd_u`; in `beta`, to first order,
    /// `sd(beta) = min(sd_u / sin beta, cap_rad)`. `sd_u` equals the angle's standard
    /// deviation at broadside.
    Cosine {
        /// Standard deviation of `cos beta` (dimensionless; rad at broadside).
        sd_u: f64,
        /// Largest standard deviation in `beta`, rad (reached near endfire).
        cap_rad: f64,
    },
}

impl ConeNoise {
    /// A law with `sd_rad` finite and `> 0` (and for [`ConeNoise::Cosine`] `cap_rad >=
    /// sd_u`, below `pi/2`); `Err(Invalid)` naming the field otherwise.
    pub fn validate(&self) -> Result<()> {
        let bad = |f: &str, v: f64, what: &str| {
            Err(Error::invalid("ConeNoise", f, format!("{what} (got {v})")))
        };
        match *self {
            ConeNoise::Constant { sd_rad } => {
                if !(sd_rad.is_finite() && sd_rad > 0.0 && sd_rad < std::f64::consts::FRAC_PI_2) {
                    return bad("sd_rad", sd_rad, "must be finite, > 0 and below pi/2");
                }
            }
            ConeNoise::Cosine { sd_u, cap_rad } => {
                if !(sd_u.is_finite() && sd_u > 0.0 && sd_u < std::f64::consts::FRAC_PI_2) {
                    return bad("sd_u", sd_u, "must be finite, > 0 and below pi/2");
                }
                if !(cap_rad.is_finite()
                    && cap_rad >= sd_u
                    && cap_rad < std::f64::consts::FRAC_PI_2)
                {
                    return bad("cap_rad", cap_rad, "must be at least sd_u and below pi/2");
                }
            }
        }
        Ok(())
    }

    /// The standard deviation of the measured angle at a conical angle `beta`, rad.
    pub fn sd_at(&self, beta: f64) -> f64 {
        match *self {
            ConeNoise::Constant { sd_rad } => sd_rad,
            ConeNoise::Cosine { sd_u, cap_rad } => {
                let s = beta.sin().abs();
                if s * cap_rad > sd_u {
                    sd_u / s
                } else {
                    cap_rad
                }
            }
        }
    }

    /// The noisy cone `fold(beta + sd_at(beta) n)` for one standard normal `n`, in `[0, pi]`.
    pub fn noisy(&self, beta: f64, n: f64) -> f64 {
        fold_cone(beta + self.sd_at(beta) * n)
    }
}

/// An angle folded into `[0, pi]` as the angle between two directions: `-b -> b`,
/// `pi + b -> pi - b` (one reflection each side suffices for `|b| < pi`).
pub fn fold_cone(b: f64) -> f64 {
    use std::f64::consts::PI;
    let b = b.abs();
    if b > PI { 2.0 * PI - b } else { b }
}

/// The conical-angle measurement of an array at `sensor` (depth `sensor_depth_m`) with
/// unit 3-D axis `axis`, of a target at depth `target_depth_m`: `h(x) = beta`, `H = [(u x
/// d)_x, (u x d)_y, 0, 0] / |d|^2` (module docs), noise `N(0, sd_rad^2)` (the filter takes
/// `sd_rad` from the law at the measured angle). Residuals are plain differences: the angle
/// lives in `[0, pi]` and does not wrap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineArrayModel {
    /// Acoustic centre (array CG), horizontal `[x, y]`, m.
    pub sensor: Vector2<f64>,
    /// Depth of the acoustic centre, m (z down).
    pub sensor_depth_m: f64,
    /// Unit 3-D axis, tail to head ([`SensorPose::axis`]: x east, y north, z down).
    pub axis: Vector3<f64>,
    /// The target's depth, m (a known parameter).
    pub target_depth_m: f64,
    /// Noise standard deviation, rad.
    pub sd_rad: f64,
}

impl LineArrayModel {
    /// The model of an array at `pose` (position, depth, heading in mathematical radians and
    /// pitch) looking at a target at depth `target_depth_m`, with noise `sd_rad`;
    /// `Err(Invalid)` unless all are finite and `sd_rad > 0`.
    #[inline]
    pub fn new(pose: &SensorPose, target_depth_m: f64, sd_rad: f64) -> Result<Self> {
        // One test for the usual case (a model is built per sample per tracker); the error,
        // when there is one, from the field-by-field checks of `invalid`.
        let ok = pose.position.x.is_finite()
            && pose.position.y.is_finite()
            && pose.heading.is_finite()
            && pose.depth.is_finite()
            && pose.pitch.is_finite()
            && target_depth_m.is_finite()
            && sd_rad.is_finite()
            && sd_rad > 0.0;
        if !ok {
            return Err(Self::invalid(pose, target_depth_m, sd_rad));
        }
        Ok(LineArrayModel {
            sensor: pose.position,
            sensor_depth_m: pose.depth,
            axis: pose.axis(),
            target_depth_m,
            sd_rad,
        })
    }

    /// The error [`LineArrayModel::new`] reports for arguments that fail its test: the
    /// first non-finite field (position, heading, depth, pitch, target depth), else the
    /// standard deviation.
    #[cold]
    fn invalid(pose: &SensorPose, target_depth_m: f64, sd_rad: f64) -> Error {
        if !(pose.position.x.is_finite() && pose.position.y.is_finite()) {
            return Error::invalid("LineArrayModel", "sensor", "position must be finite");
        }
        for (field, v) in [
            ("heading", pose.heading),
            ("depth", pose.depth),
            ("pitch", pose.pitch),
            ("target_depth_m", target_depth_m),
        ] {
            if !v.is_finite() {
                return Error::invalid(
                    "LineArrayModel",
                    field,
                    format!("must be finite (got {v})"),
                );
            }
        }
        Error::invalid(
            "LineArrayModel",
            "sd_rad",
            format!("must be a finite standard deviation > 0 rad (got {sd_rad})"),
        )
    }

    /// A measurement of value `cone_rad` at `t_s` by this model.
    pub fn measurement(self, t_s: f64, cone_rad: f64) -> ConeMeasurement {
        Measurement::new(t_s, Vector1::new(cone_rad), self)
    }

    /// The noise-free conical angle of a target at horizontal position `target` (at the
    /// model's target depth), rad in `[0, pi]`.
    #[inline]
    pub fn cone_to(&self, target: &Vector2<f64>) -> f64 {
        conical_angle_3d(&self.axis, &self.los(target))
    }

    /// The 3-D line of sight to a target at horizontal position `target`.
    #[inline]
    fn los(&self, target: &Vector2<f64>) -> Vector3<f64> {
        let pose = SensorPose {
            t: 0.0,
            position: self.sensor,
            heading: 0.0,
            depth: self.sensor_depth_m,
            pitch: 0.0,
        };
        line_of_sight_3d(&pose, target, self.target_depth_m)
    }
}

impl MeasurementModel<1> for LineArrayModel {
    #[inline]
    fn predict(&self, x: &StateVector) -> SVector<f64, 1> {
        Vector1::new(self.cone_to(&Vector2::new(x[0], x[1])))
    }

    #[inline]
    fn jacobian(&self, x: &StateVector) -> SMatrix<f64, 1, 4> {
        let d = self.los(&Vector2::new(x[0], x[1]));
        let r2 = d.x * d.x + d.y * d.y + d.z * d.z;
        if r2 == 0.0 {
            return SMatrix::<f64, 1, 4>::zeros();
        }
        // u = (a x d) / |a x d|, zero on the axis (the kink: the planar model's side sign 0).
        let n = cross_3d(&self.axis, &d);
        let nn = cross_norm(&n);
        let u = if nn > 0.0 {
            if n.x == 0.0 && n.y == 0.0 && nn == n.z.abs() {
                // Horizontal: n / |n| is (n_x, n_y, sign n_z) exactly (a zero divided by a
                // positive number keeps its sign; n_z / |n_z| is +-1), without the divisions.
                Vector3::new(n.x, n.y, n.z.signum())
            } else {
                n / nn
            }
        } else {
            Vector3::zeros()
        };
        SMatrix::<f64, 1, 4>::new(
            (u.y * d.z - u.z * d.y) / r2,
            (u.z * d.x - u.x * d.z) / r2,
            0.0,
            0.0,
        )
    }

    #[inline]
    fn noise(&self) -> SMatrix<f64, 1, 1> {
        SMatrix::<f64, 1, 1>::new(self.sd_rad * self.sd_rad)
    }
}

#[cfg(test)]
mod tests;
