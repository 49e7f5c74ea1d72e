//! `[sensor]`: where the bearing sensor is mounted, its noise and its sample times.

use serde::{Deserialize, Serialize};

use super::{Scenario, Table};
use crate::error::Result;

/// Where the sensor is mounted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorMount {
    /// A towed array: bearings are measured at the array CG of the truth cable model.
    Towed,
    /// A hull-mounted sensor: bearings are measured at the ship (the literature's benchmark).
    Hull,
}

/// What the sensor measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MeasurementKind {
    /// An omnidirectional bearing (the seed paper's model; the default).
    #[default]
    Bearing,
    /// The conical angle of a line array (docs/tracking.md, *Towed line arrays*).
    LineArray,
}

impl MeasurementKind {
    fn is_bearing(&self) -> bool {
        *self == MeasurementKind::Bearing
    }
}

/// How a line array's conical-angle noise depends on the angle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ConeNoiseLaw {
    /// Constant in the angle: `sd(beta) = bearing_sigma_deg`.
    Constant,
    /// Constant in `cos beta`: `sd(beta) = bearing_sigma_deg / sin beta`, capped at
    /// `endfire_cap_deg` (the default).
    #[default]
    Cosine,
}

/// The bearing sensor.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Towed array or hull-mounted (default towed).
    #[serde(default = "default_mount")]
    pub mount: SensorMount,
    /// Standard deviation of the bearing noise, degrees (> 0).
    pub bearing_sigma_deg: f64,
    /// Sampling interval, s (> 0).
    pub interval_s: f64,
    /// Number of samples (>= 2), the first at `start_s`.
    pub samples: usize,
    /// Time of the first sample, s (default 0).
    #[serde(default)]
    pub start_s: f64,
    /// What is measured: `"bearing"` (default) or `"line_array"` (conical angles; the
    /// noise at broadside is `bearing_sigma_deg`).
    #[serde(default, skip_serializing_if = "MeasurementKind::is_bearing")]
    pub measurement: MeasurementKind,
    /// Line array: the noise law, `"cosine"` (default) or `"constant"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cone_noise: Option<ConeNoiseLaw>,
    /// Line array, cosine law: the largest standard deviation of the cone near endfire,
    /// degrees (default 10; above `bearing_sigma_deg`, below 90).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub endfire_cap_deg: Option<f64>,
    /// Line array: half-width of the endfire blind sectors, degrees (default 0): no cone
    /// is reported within it of either endfire (0 or 180 deg). In `[0, 45)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub endfire_blind_deg: Option<f64>,
    /// Line array, `compass` sensor model: standard deviation of the measured array
    /// heading, degrees (default 0.5; >= 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_sigma_deg: Option<f64>,
    /// Line array, `compass` sensor model: bias of the measured array heading, nautical
    /// degrees (clockwise positive; default 0; in (-180, 180)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_bias_deg: Option<f64>,
}

/// The line-array settings of a `[sensor]` table, defaults filled in (degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineArraySettings {
    /// Noise law.
    pub law: ConeNoiseLaw,
    /// Standard deviation at broadside, degrees.
    pub sigma_deg: f64,
    /// Cap of the cosine law, degrees.
    pub cap_deg: f64,
    /// Half-width of the blind sectors, degrees.
    pub blind_deg: f64,
    /// Heading-sensor noise, degrees.
    pub heading_sigma_deg: f64,
    /// Heading-sensor bias, nautical degrees (clockwise positive).
    pub heading_bias_deg: f64,
}

fn default_mount() -> SensorMount {
    SensorMount::Towed
}

impl SensorSpec {
    pub(super) fn validate(&self, t: &Table) -> Result<()> {
        t.positive("bearing_sigma_deg", self.bearing_sigma_deg, "degrees")?;
        if self.bearing_sigma_deg >= 90.0 {
            return Err(t.err(
                "bearing_sigma_deg",
                format!("must be below 90 degrees (got {})", self.bearing_sigma_deg),
            ));
        }
        t.positive("interval_s", self.interval_s, "s")?;
        t.finite_nonneg("start_s", self.start_s, "s")?;
        if self.measurement == MeasurementKind::Bearing {
            for (f, set) in [
                ("cone_noise", self.cone_noise.is_some()),
                ("endfire_cap_deg", self.endfire_cap_deg.is_some()),
                ("endfire_blind_deg", self.endfire_blind_deg.is_some()),
                ("heading_sigma_deg", self.heading_sigma_deg.is_some()),
                ("heading_bias_deg", self.heading_bias_deg.is_some()),
            ] {
                if set {
                    return Err(t.err(
                        f,
                        "applies only to a line array: set measurement = \"line_array\"",
                    ));
                }
            }
        }
        let la = self.line_array();
        if !(la.cap_deg.is_finite() && la.cap_deg > la.sigma_deg && la.cap_deg < 90.0) {
            return Err(t.err(
                "endfire_cap_deg",
                format!(
                    "must be above bearing_sigma_deg ({}) and below 90 degrees (got {})",
                    la.sigma_deg, la.cap_deg
                ),
            ));
        }
        if !(la.blind_deg.is_finite() && (0.0..45.0).contains(&la.blind_deg)) {
            return Err(t.err(
                "endfire_blind_deg",
                format!("must be in [0, 45) degrees (got {})", la.blind_deg),
            ));
        }
        t.finite_nonneg("heading_sigma_deg", la.heading_sigma_deg, "degrees")?;
        if !(la.heading_bias_deg.is_finite() && la.heading_bias_deg.abs() < 180.0) {
            return Err(t.err(
                "heading_bias_deg",
                format!(
                    "must be in (-180, 180) degrees (got {})",
                    la.heading_bias_deg
                ),
            ));
        }
        if !(2..=1_000_000).contains(&self.samples) {
            return Err(t.err(
                "samples",
                format!("must be an integer in 2..=1000000 (got {})", self.samples),
            ));
        }
        Ok(())
    }

    /// True for a line array (`measurement = "line_array"`).
    pub fn is_line_array(&self) -> bool {
        self.measurement == MeasurementKind::LineArray
    }

    /// The line-array settings with their defaults (meaningful for a line array).
    pub fn line_array(&self) -> LineArraySettings {
        LineArraySettings {
            law: self.cone_noise.unwrap_or_default(),
            sigma_deg: self.bearing_sigma_deg,
            cap_deg: self.endfire_cap_deg.unwrap_or(10.0),
            blind_deg: self.endfire_blind_deg.unwrap_or(0.0),
            heading_sigma_deg: self.heading_sigma_deg.unwrap_or(0.5),
            heading_bias_deg: self.heading_bias_deg.unwrap_or(0.0),
        }
    }
}

impl Scenario {
    /// The `[sensor]` table, or an error naming it when the scenario has none.
    pub fn sensor_spec(&self) -> Result<&SensorSpec> {
        self.sensor
            .as_ref()
            .ok_or_else(|| self.err("sensor", "missing: tracking needs a [sensor] table"))
    }

    /// Sample times of the sensor: `start + k interval`, k = 0 .. samples - 1.
    pub fn sample_times(&self) -> Result<Vec<f64>> {
        let s = self.sensor_spec()?;
        Ok((0..s.samples)
            .map(|k| s.start_s + k as f64 * s.interval_s)
            .collect())
    }
}
