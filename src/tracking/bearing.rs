//! Bearing measurements taken from a known (believed) sensor position.

use nalgebra::{SMatrix, SVector, Vector1, Vector2};

use crate::error::{Error, Result};
use crate::units;

use super::models::{Measurement, MeasurementModel};
use super::state::StateVector;

/// A bearing measurement with the sensor position it was taken from.
pub type BearingMeasurement = Measurement<BearingModel, 1>;

/// The bearing of the target from a sensor at `sensor`, as a **mathematical** angle
/// (radians counter-clockwise from east, see [`crate::units`]):
///
/// ```text
/// h(x) = atan2(y - y_s, x - x_s),          v ~ N(0, sd^2)
/// H    = [-dy / r^2,  dx / r^2,  0,  0],   dx = x - x_s, dy = y - y_s, r^2 = dx^2 + dy^2
/// ```
///
/// (The literature's nautical bearing `atan2(dx, dy)` is `pi/2 - h`; its gradient is `-H`.)
/// Residuals are wrapped to (-pi, pi] with [`units::wrap_pi`], and the mean of bearing
/// sigma points is taken about the central one (`points[0]`):
/// `z_bar = wrap(z_0 + sum_i w_i wrap(z_i - z_0))`, which equals the weighted linear mean
/// whenever the points do not straddle +/-pi and stays right when they do.
///
/// The sensor position is the one the *tracker believes* (hull, track-following, cable
/// model...); the filter takes it from here and never asks elsewhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BearingModel {
    /// Sensor position `[x, y]`, m.
    pub sensor: Vector2<f64>,
    /// Bearing noise standard deviation, rad.
    pub sd_rad: f64,
}

impl BearingModel {
    /// A model for a bearing taken at `sensor` with noise standard deviation `sd_rad`;
    /// `Err(Invalid)` unless the position is finite and `sd_rad` finite and `> 0`.
    pub fn new(sensor: Vector2<f64>, sd_rad: f64) -> Result<Self> {
        if !(sensor.x.is_finite() && sensor.y.is_finite()) {
            return Err(Error::invalid(
                "BearingModel",
                "sensor",
                "position must be finite",
            ));
        }
        if !(sd_rad.is_finite() && sd_rad > 0.0) {
            return Err(Error::invalid(
                "BearingModel",
                "sd_rad",
                format!("must be a finite standard deviation > 0 rad (got {sd_rad})"),
            ));
        }
        Ok(BearingModel { sensor, sd_rad })
    }

    /// A bearing measurement of value `bearing_rad` (mathematical, radians) at time `t_s`
    /// from this model's sensor position.
    pub fn measurement(self, t_s: f64, bearing_rad: f64) -> BearingMeasurement {
        Measurement::new(t_s, Vector1::new(bearing_rad), self)
    }

    /// The noise-free bearing of a target at `target` (mathematical, radians in (-pi, pi]).
    pub fn bearing_to(&self, target: &Vector2<f64>) -> f64 {
        let d = target - self.sensor;
        crate::fastmath::atan2(d.y, d.x)
    }
}

impl MeasurementModel<1> for BearingModel {
    #[inline]
    fn predict(&self, x: &StateVector) -> SVector<f64, 1> {
        // The fast atan2 agrees with the C library's to 2 ulp and is ~4x cheaper: this is the
        // UKF's inner loop (nine sigma points per update).
        Vector1::new(crate::fastmath::atan2(
            x[1] - self.sensor.y,
            x[0] - self.sensor.x,
        ))
    }

    #[inline]
    fn jacobian(&self, x: &StateVector) -> SMatrix<f64, 1, 4> {
        let dx = x[0] - self.sensor.x;
        let dy = x[1] - self.sensor.y;
        let r2 = dx * dx + dy * dy;
        SMatrix::<f64, 1, 4>::new(-dy / r2, dx / r2, 0.0, 0.0)
    }

    #[inline]
    fn noise(&self) -> SMatrix<f64, 1, 1> {
        SMatrix::<f64, 1, 1>::new(self.sd_rad * self.sd_rad)
    }

    #[inline]
    fn residual(&self, z: &SVector<f64, 1>, zhat: &SVector<f64, 1>) -> SVector<f64, 1> {
        Vector1::new(units::wrap_pi(z[0] - zhat[0]))
    }

    #[inline]
    fn mean(&self, points: &[SVector<f64, 1>], weights: &[f64]) -> SVector<f64, 1> {
        let z0 = points[0][0];
        let s: f64 = points
            .iter()
            .zip(weights)
            .map(|(z, w)| w * units::wrap_pi(z[0] - z0))
            .sum();
        Vector1::new(units::wrap_pi(z0 + s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn mean_about_reference_survives_the_cut() {
        let m = BearingModel::new(Vector2::zeros(), 0.01).unwrap();
        let pts = [
            Vector1::new(PI - 0.01),
            Vector1::new(-PI + 0.03),
            Vector1::new(PI - 0.05),
        ];
        let w = [0.5, 0.25, 0.25];
        // Unwrapped: pi - 0.01, pi + 0.03, pi - 0.05 -> mean pi - 0.01.
        let z = m.mean(&pts, &w)[0];
        assert!((z - (PI - 0.01)).abs() < 1e-14, "{z}");
        // The naive sum would be near 0.5 pi: far off.
        let naive: f64 = pts.iter().zip(&w).map(|(p, w)| p[0] * w).sum();
        assert!((naive - z).abs() > 1.0);
    }

    #[test]
    fn residual_wraps() {
        let m = BearingModel::new(Vector2::zeros(), 0.01).unwrap();
        let r = m.residual(&Vector1::new(-PI + 0.1), &Vector1::new(PI - 0.1))[0];
        assert!((r - 0.2).abs() < 1e-14);
    }

    #[test]
    fn rejects_bad_sigma() {
        assert!(BearingModel::new(Vector2::zeros(), 0.0).is_err());
        assert!(BearingModel::new(Vector2::new(f64::NAN, 0.0), 0.1).is_err());
    }
}
