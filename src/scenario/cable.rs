//! `[cable]` and `[[cable.sections]]`: the towed system, from the tow point aft.

use serde::{Deserialize, Serialize};

use super::Table;
use crate::error::Result;
use crate::quadrature;

/// Hydrodynamic drag law per unit length, with `v_r` the point's velocity relative to the
/// water, `v_t = v_r . e`, `v_n = v_r . n`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DragLaw {
    /// Morison cross-flow drag, the standard of lumped-mass cable codes (MoorDyn, Orcaflex):
    /// `f = -1/2 rho D (Cdn |v_n| v_n n + pi Cdt |v_t| v_t e)`.
    Morison,
    /// The seed paper's law (its equations for dF_{d,n} and dF_{d,t}): both parts act against
    /// the relative velocity, `f = -1/2 rho D (Cdn v_n^2 + pi Cdt v_t^2) v_r / |v_r|`.
    Paper,
}

impl DragLaw {
    /// Name as used in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            DragLaw::Morison => "morison",
            DragLaw::Paper => "paper",
        }
    }
}

/// One section of the towed system.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SectionSpec {
    /// Name (default "section N").
    #[serde(default)]
    pub name: Option<String>,
    /// Length, m (> 0).
    pub length_m: f64,
    /// Diameter, m (> 0).
    pub diameter_m: f64,
    /// Mass per unit length in air, kg/m (> 0).
    pub mass_per_length_kg_m: f64,
    /// Normal drag coefficient (>= 0).
    pub cdn: f64,
    /// Tangential drag coefficient (>= 0).
    pub cdt: f64,
    /// Normal added-mass coefficient (>= 0, default 1).
    #[serde(default = "default_ca")]
    pub ca: f64,
    /// Number of equal rigid links (>= 1, default 10).
    #[serde(default = "default_links")]
    pub links: usize,
    /// True for the sensor array (exactly one section; default false).
    #[serde(default)]
    pub array: bool,
}

fn default_ca() -> f64 {
    1.0
}

fn default_links() -> usize {
    10
}

/// The towed cable and array.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CableSpec {
    /// Drag law (default Morison).
    #[serde(default = "default_drag")]
    pub drag: DragLaw,
    /// Gauss-Legendre points per link (default 5, the paper's).
    #[serde(default = "default_quadrature")]
    pub quadrature_points: usize,
    /// Sections from the tow point aft.
    pub sections: Vec<SectionSpec>,
    /// The truth model's dimensions: 3 (default: the chain of `cable::chain3d` with weight,
    /// buoyancy and depth) or 2 (the planar chain of `cable::ChainModel`, no weight).
    #[serde(default = "default_dimensions")]
    pub dimensions: u8,
}

/// Densest solid there is (osmium, 22 590 kg/m^3): a section's bulk density
/// `mu / (pi D^2 / 4)` above it is a typing error (a diameter in mm, a mass per km).
pub const MAX_BULK_DENSITY_KG_M3: f64 = 22_600.0;

/// The longest towed system a scenario may describe, m (the sum of its sections' lengths).
/// The longest in service, seismic streamers, are about 12 km (behind a tow cable of a few
/// hundred metres); 100 km is eight times that. Beyond it a length is a unit slip (a
/// length in millimetres or centimetres), and it is not merely unphysical: an explicit
/// integrator's stable step falls as the tension grows with the towed length
/// (`docs/limits.md`), so a 1e9-m array made the paper engagement take 2.7 million steps.
pub const MAX_TOWED_LENGTH_M: f64 = 100_000.0;

/// The largest normal drag coefficient a section may have. A circular cylinder's is about
/// 1 to 1.2, a strumming cable's up to about 3 (Blevins, *Applied fluid dynamics handbook*,
/// ch. 10); beyond 10 it is not a drag coefficient (a percentage, a force), and the normal
/// drag's damping of a link turning through the water, of rate `rho D Cdn |v_n| / mu_n`,
/// would make the chain too stiff to integrate.
pub const MAX_CDN: f64 = 10.0;

/// The largest tangential drag coefficient a section may have (in the convention
/// `1/2 rho pi D Cdt v_t^2`, where a cable's is about 0.001 to 0.03). The tension it puts on
/// the chain sets an explicit integrator's stable step (`docs/limits.md`): `cdt = 1e9` on
/// the paper's array needs steps of 1e-5 s.
pub const MAX_CDT: f64 = 1.0;

/// The largest normal added-mass coefficient a section may have: a circular cylinder's is
/// 1 in potential flow, measured 0.5 to 1.5 (Sarpkaya & Isaacson, *Mechanics of wave
/// forces on offshore structures*, ch. 3). A huge one (`ca = 0x7fffffffffffffff`) gives the
/// links a normal inertia far above their tangential one and made the paper engagement
/// crawl for 26 s instead of 0.05 s.
pub const MAX_CA: f64 = 10.0;

fn default_dimensions() -> u8 {
    3
}

/// Checks a `dimensions` value (2 or 3).
pub(super) fn check_dimensions(t: &Table, field: &str, d: u8) -> Result<()> {
    if d == 2 || d == 3 {
        Ok(())
    } else {
        Err(t.err(
            field,
            format!("must be 3 (the chain in three dimensions) or 2 (planar) (got {d})"),
        ))
    }
}

fn default_drag() -> DragLaw {
    DragLaw::Morison
}

fn default_quadrature() -> usize {
    5
}

impl CableSpec {
    pub(super) fn validate(&self, t: &Table) -> Result<()> {
        if !(1..=quadrature::MAX_POINTS).contains(&self.quadrature_points) {
            return Err(t.err(
                "quadrature_points",
                format!(
                    "must be an integer in 1..={} (got {})",
                    quadrature::MAX_POINTS,
                    self.quadrature_points
                ),
            ));
        }
        if self.sections.is_empty() {
            return Err(t.err("sections", "at least one section is required"));
        }
        for (i, sec) in self.sections.iter().enumerate() {
            let f = |k: &str| format!("sections[{i}].{k}");
            t.positive(&f("length_m"), sec.length_m, "m")?;
            t.positive(&f("diameter_m"), sec.diameter_m, "m")?;
            t.positive(&f("mass_per_length_kg_m"), sec.mass_per_length_kg_m, "kg/m")?;
            let bulk =
                sec.mass_per_length_kg_m / (std::f64::consts::PI / 4.0 * sec.diameter_m.powi(2));
            if bulk > MAX_BULK_DENSITY_KG_M3 {
                return Err(t.err(
                    &f("mass_per_length_kg_m"),
                    format!(
                        "gives a bulk density mu / (pi D^2/4) of {bulk:.0} kg/m^3 with \
                         diameter_m = {}, denser than any solid (at most {MAX_BULK_DENSITY_KG_M3} \
                         kg/m^3): check the units (kg per metre, diameter in metres)",
                        sec.diameter_m
                    ),
                ));
            }
            for (key, v, max, typical) in [
                ("cdn", sec.cdn, MAX_CDN, "a cable's is about 1 to 3"),
                ("cdt", sec.cdt, MAX_CDT, "a cable's is about 0.001 to 0.03"),
                ("ca", sec.ca, MAX_CA, "a cylinder's is about 1"),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    t.finite_nonneg(&f(key), v, "(dimensionless)")?;
                }
                if v > max {
                    return Err(t.err(
                        &f(key),
                        format!(
                            "must be a coefficient >= 0 and <= {max} ({typical}; got {v}): is \
                             it a percentage or a force?"
                        ),
                    ));
                }
            }
            if sec.links == 0 || sec.links > 100_000 {
                return Err(t.err(
                    &f("links"),
                    format!("must be an integer in 1..=100000 (got {})", sec.links),
                ));
            }
        }
        let total: f64 = self.sections.iter().map(|s| s.length_m).sum();
        if total > MAX_TOWED_LENGTH_M {
            let (i, longest) = self
                .sections
                .iter()
                .enumerate()
                .fold(
                    (0, 0.0),
                    |a, (i, s)| {
                        if s.length_m > a.1 { (i, s.length_m) } else { a }
                    },
                );
            return Err(t.err(
                &format!("sections[{i}].length_m"),
                format!(
                    "{longest} m makes the towed system {} m long, longer than any \
                     towed system (at most {MAX_TOWED_LENGTH_M} m in all; seismic streamers, \
                     the longest, are about 12 km): is length_m in millimetres or \
                     centimetres? it is in metres",
                    crate::limits::num(total)
                ),
            ));
        }
        check_dimensions(t, "dimensions", self.dimensions)?;
        let arrays = self.sections.iter().filter(|s| s.array).count();
        if arrays != 1 {
            return Err(t.err(
                "sections",
                format!("exactly one section must have array = true (found {arrays})"),
            ));
        }
        Ok(())
    }
}
