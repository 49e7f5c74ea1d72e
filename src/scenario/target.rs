//! `[target]`: the truth target's start state and process noise.

use serde::{Deserialize, Serialize};

use super::{Scenario, Table};
use crate::error::Result;

/// The truth target: nearly constant velocity from a start state.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Position east at t = 0, m.
    pub x_m: f64,
    /// Position north at t = 0, m.
    pub y_m: f64,
    /// Speed, knots (>= 0).
    pub speed_kn: f64,
    /// Course, nautical degrees.
    pub course_deg: f64,
    /// Continuous white-acceleration intensity of the truth's process noise, m^2/s^3
    /// (default 0: a straight constant-velocity target).
    #[serde(default)]
    pub process_noise_m2_s3: f64,
    /// Depth below the surface, m (>= 0; default 0, a surface ship). The horizontal bearing
    /// does not depend on it; the conical angle of a line array does (the angle between the
    /// array's 3-D axis, `sensor::SensorPose::axis`, and the line of sight).
    #[serde(default)]
    pub depth_m: f64,
}

impl TargetSpec {
    pub(super) fn validate(&self, t: &Table) -> Result<()> {
        t.finite("x_m", self.x_m, "m")?;
        t.finite("y_m", self.y_m, "m")?;
        for (k, v) in [("x_m", self.x_m), ("y_m", self.y_m)] {
            if v.abs() > super::MAX_POSITION_M {
                return Err(t.err(
                    k,
                    format!(
                        "must be within +-{} m (got {v}): positions beyond are not metres, \
                         and the array's position (the mean of its nodes) would overflow",
                        super::MAX_POSITION_M
                    ),
                ));
            }
        }
        t.finite_nonneg("speed_kn", self.speed_kn, "knots")?;
        t.finite("course_deg", self.course_deg, "degrees")?;
        t.finite_nonneg("process_noise_m2_s3", self.process_noise_m2_s3, "m^2/s^3")?;
        t.finite_nonneg("depth_m", self.depth_m, "m below the surface")
    }
}

impl Scenario {
    /// The `[target]` table, or an error naming it when the scenario has none.
    pub fn target_spec(&self) -> Result<&TargetSpec> {
        self.target
            .as_ref()
            .ok_or_else(|| self.err("target", "missing: tracking needs a [target] table"))
    }
}
