//! Every line-array tracker by name: the two-hypothesis Gaussian banks of
//! [`crate::tracking::ambiguity`] and the trackers that handle both sides natively, the
//! GS-CKF's mixture ([`crate::tracking::gsckf::run_gsckf_cones`]), the particle filter's
//! set ([`crate::tracking::run_pf_cones`]), and the two-hypothesis batch MAP
//! ([`crate::tracking::run_map_cones`]), and the MP-EKF as a two-hypothesis bank
//! ([`crate::tracking::run_mpekf_cones`]), all configured from the scenario.

use crate::error::{Error, Result};
use crate::scenario::Scenario;
use crate::tracking::ambiguity::{ConeObservation, SidePoint, run_two_sided, run_two_sided_bank};
use crate::tracking::gsckf::run_gsckf_cones;
use crate::tracking::{
    BatchMap, BearingPrior, FilterFailure, GsCkf, MpEkf, MpEkfConfig, ParticleFilter, RunStream,
    TrackContext, Tracker, run_map_cones, run_mpekf_cones, run_pf_cones,
};

use super::Engagement;
use super::registry::{gsckf_config, map_config, mpekf_config, pf_config};

/// The trackers a line-array study can run: the Gaussian filters as two-hypothesis banks
/// (one filter per side), the range-parameterised banks per side (`rpekf`, `rpukf`:
/// `[tracker.bank]`'s components on each side), the GS-CKF as one mixture over both sides
/// (`gsckf`, `[tracker.gsckf]`), the particle filter as one set over both sides (`pf`,
/// `[tracker.pf]`), one batch MAP per side (`map`, `[tracker.map]`), and one modified-polar
/// EKF per side (`mpekf`, `[tracker.mpekf]`).
pub const CONE_FILTERS: [&str; 9] = [
    "ekf", "ukf", "ckf", "rpekf", "rpukf", "gsckf", "mpekf", "pf", "map",
];

/// The scenario's configurations of the trackers that run natively on cones.
#[derive(Debug, Clone)]
pub struct ConeTrackers {
    /// The GS-CKF (`[tracker.gsckf]`).
    pub gsckf: GsCkf,
    /// The particle filter (`[tracker.pf]`).
    pub pf: ParticleFilter,
    /// The batch MAP (`[tracker.map]`).
    pub map: BatchMap,
    /// The MP-EKF's configuration (`[tracker.mpekf]`).
    pub mpekf: MpEkfConfig,
}

impl ConeTrackers {
    /// The trackers with the scenario's settings.
    pub fn from_scenario(sc: &Scenario) -> Result<ConeTrackers> {
        Ok(ConeTrackers {
            gsckf: GsCkf::new("gsckf", gsckf_config(sc))?,
            pf: ParticleFilter::new("pf", pf_config(sc))?,
            map: BatchMap::new("map", map_config(sc))?,
            mpekf: {
                let c = mpekf_config(sc);
                MpEkf::with_config("mpekf", c)?;
                c
            },
        })
    }
}

impl Engagement {
    /// Runs the line-array tracker `filter` ([`CONE_FILTERS`]) from `prior` over `obs` into
    /// `out`; `stream` is the run's (the particle filter draws from its stream for `pf`).
    /// An unknown name is an error on `field` listing the allowed ones; a tracker's failure
    /// is the inner error.
    pub fn run_cone_filter(
        &self,
        filter: &str,
        field: &str,
        prior: &BearingPrior,
        obs: &[ConeObservation],
        stream: RunStream,
        out: &mut Vec<SidePoint>,
    ) -> Result<std::result::Result<(), FilterFailure>> {
        let la = self.line_array_setup()?;
        let f = &self.filters;
        let m = &self.filter_motion;
        let n = &la.noise;
        let c = &self.cone_trackers;
        Ok(match filter {
            "ekf" => run_two_sided(&f.ekf, m, prior, n, obs, out),
            "ukf" => run_two_sided(&f.ukf, m, prior, n, obs, out),
            "ckf" => run_two_sided(&f.ckf, m, prior, n, obs, out),
            "rpekf" => run_two_sided_bank(&f.ekf, m, prior, n, &la.bank, obs, out),
            "rpukf" => run_two_sided_bank(&f.ukf, m, prior, n, &la.bank, obs, out),
            "gsckf" => run_gsckf_cones(&c.gsckf, m, prior, n, obs, out),
            "pf" => {
                let ctx = TrackContext {
                    prior,
                    motion: m,
                    stream,
                };
                let mut seeder = ctx.rng_for(c.pf.name());
                run_pf_cones(&c.pf, &mut seeder, m, prior, n, obs, out)
            }
            "map" => run_map_cones(c.map.config(), m, prior, n, obs, out),
            "mpekf" => run_mpekf_cones(&c.mpekf, m, prior, n, obs, out),
            other => {
                return Err(Error::invalid(
                    "command line",
                    field,
                    format!(
                        "'{other}' cannot run on conical angles (line-array trackers: {})",
                        CONE_FILTERS.join(", ")
                    ),
                ));
            }
        })
    }
}
