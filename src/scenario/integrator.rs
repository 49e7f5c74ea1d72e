//! `[integrator]`: the method and tolerances of the cable integration.

use serde::{Deserialize, Serialize};

use super::Table;
use crate::error::Result;

/// Integration method name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MethodName {
    /// RK4 with an embedded third-order error estimate and step-size control (default).
    Adaptive,
    /// Dormand-Prince 5(4) with error control.
    Dopri5,
    /// Linearly implicit Rosenbrock-W (ROS2) with error control, for fine chains.
    Implicit,
    /// Fixed-step classical RK4 (the seed paper's).
    Rk4,
}

impl MethodName {
    /// Name as written in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            MethodName::Adaptive => "adaptive",
            MethodName::Dopri5 => "dopri5",
            MethodName::Implicit => "implicit",
            MethodName::Rk4 => "rk4",
        }
    }
}

/// Integrator settings. The method and the tolerances default by the chain's dimensions
/// (see [`IntegratorSpec::method_for`]); the resolved file writes only those given.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntegratorSpec {
    /// Method (default: adaptive for the planar chain, implicit for the 3-D chain).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub method: Option<MethodName>,
    /// Relative tolerance (error-controlled methods; default 1e-6 planar, 1e-5 3-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rel_tol: Option<f64>,
    /// Absolute tolerance, rad and rad/s (default 1e-6 planar, 1e-5 3-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub abs_tol: Option<f64>,
    /// Largest step, s (adaptive; default 10).
    pub max_step_s: f64,
    /// Fixed step, s (rk4; default 0.1).
    pub dt_s: f64,
    /// Divergence bound on link angular rates, rad/s (default 10).
    pub max_angular_rate_rad_s: f64,
}

impl Default for IntegratorSpec {
    fn default() -> Self {
        IntegratorSpec {
            method: None,
            rel_tol: None,
            abs_tol: None,
            max_step_s: 10.0,
            dt_s: 0.1,
            max_angular_rate_rad_s: 10.0,
        }
    }
}

impl IntegratorSpec {
    /// The method for a chain of `dimensions` (2 or 3): the one given, else the planar
    /// chain's adaptive RK4(3) and the 3-D chain's implicit ROS2, which on the paper scenario
    /// at 20 + 6 links keeps the MoorDyn agreement of the adaptive pair (1.93 m horizontal,
    /// 0.12 m depth at tolerance 1e-5 against 1.93 m, 0.12 m at 1e-6) in a sixth of its time
    /// (`cargo bench --bench cable3d`; README, *Performance*).
    pub fn method_for(&self, dimensions: u8) -> MethodName {
        self.method.unwrap_or(if dimensions == 3 {
            MethodName::Implicit
        } else {
            MethodName::Adaptive
        })
    }

    /// The relative and absolute tolerances for a chain of `dimensions`: the ones given,
    /// else 1e-6 planar and 1e-5 in 3-D (see [`IntegratorSpec::method_for`]).
    pub fn tolerances_for(&self, dimensions: u8) -> (f64, f64) {
        let d = if dimensions == 3 { 1e-5 } else { 1e-6 };
        (self.rel_tol.unwrap_or(d), self.abs_tol.unwrap_or(d))
    }

    pub(super) fn validate(&self, t: &Table) -> Result<()> {
        // Every key must be positive, in this order.
        [
            ("rel_tol", self.rel_tol.unwrap_or(1.0), ""),
            ("abs_tol", self.abs_tol.unwrap_or(1.0), ""),
            ("max_step_s", self.max_step_s, "s"),
            ("dt_s", self.dt_s, "s"),
            (
                "max_angular_rate_rad_s",
                self.max_angular_rate_rad_s,
                "rad/s",
            ),
        ]
        .into_iter()
        .try_for_each(|(field, v, unit)| t.positive(field, v, unit))
    }
}
