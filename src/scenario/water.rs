//! `[water]`: density and a uniform current.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::{Scenario, Table};
use crate::error::Result;
use crate::units;

/// Water properties.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct WaterSpec {
    /// Density, kg/m^3 (default 1025, sea water; the paper uses 1000).
    pub density_kg_m3: f64,
    /// Uniform current speed, knots (default 0).
    pub current_speed_kn: f64,
    /// Direction the current flows towards, nautical degrees (default 0).
    pub current_toward_deg: f64,
    /// Gravity, m/s^2 (a 3-D key; default [`units::STANDARD_GRAVITY`], 9.80665; 0 gives the
    /// planar model exactly). Absent from the resolved file when not given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gravity_m_s2: Option<f64>,
}

/// Densest water the model is meant for, kg/m^3 (dense brine is about 1200; above this the
/// value is a typing error, a density in g/m^3 or the like).
pub const MAX_WATER_DENSITY_KG_M3: f64 = 2000.0;

impl Default for WaterSpec {
    fn default() -> Self {
        WaterSpec {
            density_kg_m3: 1025.0,
            current_speed_kn: 0.0,
            current_toward_deg: 0.0,
            gravity_m_s2: None,
        }
    }
}

impl WaterSpec {
    pub(super) fn validate(&self, t: &Table) -> Result<()> {
        t.positive("density_kg_m3", self.density_kg_m3, "kg/m^3")?;
        if self.density_kg_m3 > MAX_WATER_DENSITY_KG_M3 {
            return Err(t.err(
                "density_kg_m3",
                format!(
                    "must be a water density in (0, {MAX_WATER_DENSITY_KG_M3}] kg/m^3 (fresh \
                     water 1000, sea water 1025; got {})",
                    self.density_kg_m3
                ),
            ));
        }
        if let Some(g) = self.gravity_m_s2 {
            t.finite_nonneg("gravity_m_s2", g, "m/s^2")?;
        }
        t.finite_nonneg("current_speed_kn", self.current_speed_kn, "knots")?;
        t.finite("current_toward_deg", self.current_toward_deg, "degrees")
    }
}

impl Scenario {
    /// Gravity of the 3-D model, m/s^2 (`[water] gravity_m_s2`, default 9.80665).
    pub fn gravity(&self) -> f64 {
        self.water.gravity_m_s2.unwrap_or(units::STANDARD_GRAVITY)
    }

    /// The uniform current as a velocity, m/s.
    pub fn current(&self) -> Vector2<f64> {
        units::velocity_from_nautical(
            units::knots_to_mps(self.water.current_speed_kn),
            self.water.current_toward_deg,
        )
    }
}
