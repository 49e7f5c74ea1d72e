//! The cable model and integrator settings of a scenario: the builders of the `[cable]`,
//! `[tracker.cable]` and `[integrator]` tables (with `[water] gravity_m_s2` and
//! `[ship] tow_depth_m` for the 3-D chain) (the scenario itself is plain data and knows
//! nothing of chains or integrators; see [`crate::scenario`]).

use nalgebra::Vector2;

use super::{CableModel, Chain3Model, ChainModel, IntegratorSettings, Method, SectionProps};
use crate::error::Result;
use crate::scenario::ship::DEFAULT_TOW_DEPTH_M;
use crate::scenario::{CableSpec, MethodName, Scenario};

impl Scenario {
    /// The chain model of the `[cable]` table.
    pub fn chain_model(&self) -> ChainModel {
        chain_model_from(&self.cable, self.water.density_kg_m3, self.current())
    }

    /// The tracker's own cable model: the `[cable]` table with `[tracker.cable]`'s overrides
    /// ([`Scenario::tracker_cable`]) in the current the tracker believes in
    /// ([`Scenario::tracker_current`]).
    pub fn tracker_chain_model(&self) -> ChainModel {
        chain_model_from(
            &self.tracker_cable(),
            self.water.density_kg_m3,
            self.tracker_current(),
        )
    }

    /// Depth of the tow point of the 3-D chain, m (`[ship] tow_depth_m`, default
    /// [`DEFAULT_TOW_DEPTH_M`]).
    pub fn tow_depth(&self) -> f64 {
        self.ship.tow_depth_m.unwrap_or(DEFAULT_TOW_DEPTH_M)
    }

    /// The truth's cable model: the `[cable]` table in its `dimensions` (see
    /// [`Scenario::cable_model_with`]).
    pub fn cable_model(&self) -> Result<CableModel> {
        self.cable_model_with(&self.cable, self.cable.dimensions, self.current())
    }

    /// The tracker's own cable model: [`Scenario::tracker_chain_model`]'s table and current in
    /// the tracker's dimensions ([`Scenario::tracker_dimensions`]).
    pub fn tracker_cable_model(&self) -> Result<CableModel> {
        self.cable_model_with(
            &self.tracker_cable(),
            self.tracker_dimensions(),
            self.tracker_current(),
        )
    }

    /// A cable model of this scenario's water (density, gravity) and tow depth with the
    /// cable table `cable` in `dimensions` (2 or 3) and the uniform `current` (m/s): the
    /// seam for a study that draws its own truth per run (a perturbed current or drag).
    pub fn cable_model_with(
        &self,
        cable: &CableSpec,
        dimensions: u8,
        current: Vector2<f64>,
    ) -> Result<CableModel> {
        let planar = chain_model_from(cable, self.water.density_kg_m3, current);
        if dimensions == 3 {
            Ok(CableModel::Spatial(Chain3Model::new(
                planar,
                self.gravity(),
                self.tow_depth(),
            )?))
        } else {
            Ok(CableModel::Planar(planar))
        }
    }

    /// The integrator settings of the `[integrator]` table for the truth's cable
    /// (`[cable] dimensions`).
    pub fn integrator_settings(&self) -> IntegratorSettings {
        self.integrator_settings_for(self.cable.dimensions)
    }

    /// The integrator settings of the `[integrator]` table for the tracker's cable model.
    pub fn tracker_integrator_settings(&self) -> IntegratorSettings {
        self.integrator_settings_for(self.tracker_dimensions())
    }

    /// The integrator settings of the `[integrator]` table for a chain of `dimensions`
    /// (the defaults of method and tolerances depend on it:
    /// [`crate::scenario::IntegratorSpec::method_for`]).
    pub fn integrator_settings_for(&self, dimensions: u8) -> IntegratorSettings {
        let g = &self.integrator;
        let (rel_tol, abs_tol) = g.tolerances_for(dimensions);
        IntegratorSettings {
            method: match g.method_for(dimensions) {
                MethodName::Adaptive => Method::Adaptive {
                    rel_tol,
                    abs_tol,
                    max_step: g.max_step_s,
                },
                MethodName::Dopri5 => Method::Dopri5 {
                    rel_tol,
                    abs_tol,
                    max_step: g.max_step_s,
                },
                MethodName::Implicit => Method::Implicit {
                    rel_tol,
                    abs_tol,
                    max_step: g.max_step_s,
                },
                MethodName::Rk4 => Method::Rk4 { dt: g.dt_s },
            },
            max_angular_rate: g.max_angular_rate_rad_s,
        }
    }
}

/// Builds a chain model from a `[cable]` table in water of density `rho` (kg/m^3) with a
/// uniform `current` (m/s); an unnamed section `i` (from 0) is called "section i+1".
pub fn chain_model_from(c: &CableSpec, rho: f64, current: Vector2<f64>) -> ChainModel {
    let sections = c
        .sections
        .iter()
        .enumerate()
        .map(|(i, s)| SectionProps {
            name: s
                .name
                .clone()
                .unwrap_or_else(|| format!("section {}", i + 1)),
            length: s.length_m,
            diameter: s.diameter_m,
            mass_per_length: s.mass_per_length_kg_m,
            cdn: s.cdn,
            cdt: s.cdt,
            ca: s.ca,
            links: s.links,
            is_array: s.array,
        })
        .collect();
    ChainModel::new(sections, c.drag, c.quadrature_points, rho, current)
}
