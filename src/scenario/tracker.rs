//! `[tracker]`, `[tracker.ukf]` and `[tracker.cable]`: the tracker's prior, process noise,
//! track-loss threshold, UKF parameters and its own cable model. The other trackers'
//! tables are in [`super::trackers`].

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::trackers::{BankSpec, GsCkfSpec, MapSpec, MpEkfSpec, PfSpec, is_default};
use super::{CableSpec, DragLaw, Scenario, Table};
use crate::error::Result;
use crate::units;

/// How the prior means are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PriorMeans {
    /// Drawn per run around the truth, as in the literature: range ~ N(r_true, sigma_r^2),
    /// speed ~ N(s_true, sigma_s^2), redrawn below the minima.
    Drawn,
    /// Fixed at `prior_range_m` and `prior_speed_kn`.
    Fixed,
}

/// UKF sigma points used in the update.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SigmaPointsSpec {
    /// Redrawn from the predicted mean and covariance (Stone Soup, FilterPy 2).
    Redraw,
    /// The predicted sigma points themselves (FilterPy 1.4).
    Propagate,
}

/// The tracker's own cable model: every key optional, the default being the truth's
/// `[cable]` table.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerCableSpec {
    /// Links of every cable (non-array) section.
    pub cable_links: Option<usize>,
    /// Links of the array section.
    pub array_links: Option<usize>,
    /// Drag law.
    pub drag: Option<DragLaw>,
    /// Normal added-mass coefficient of every section.
    pub ca: Option<f64>,
    /// Factor on every section's normal drag coefficient (default 1).
    pub cdn_scale: Option<f64>,
    /// Factor on every section's tangential drag coefficient (default 1).
    pub cdt_scale: Option<f64>,
    /// The current the tracker believes in, knots (default: the truth's).
    pub current_speed_kn: Option<f64>,
    /// Direction of that current, nautical degrees towards (default: the truth's).
    pub current_toward_deg: Option<f64>,
    /// The tracker's cable model dimensions, 3 or 2 (default: the truth's,
    /// `[cable] dimensions`): a study can say what the planar model costs a tracker.
    pub dimensions: Option<u8>,
}

/// UKF parameters (scaled unscented transform, Julier 2002).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct UkfSpec {
    /// Spread alpha (> 0; default 1).
    pub alpha: f64,
    /// Prior-knowledge beta (default 2, optimal for Gaussians).
    pub beta: f64,
    /// Secondary scaling kappa (default -1, i.e. 3 - n for n = 4).
    pub kappa: f64,
    /// Sigma points of the update (default redraw).
    pub sigma_points: SigmaPointsSpec,
}

impl Default for UkfSpec {
    fn default() -> Self {
        UkfSpec {
            alpha: 1.0,
            beta: 2.0,
            kappa: -1.0,
            sigma_points: SigmaPointsSpec::Redraw,
        }
    }
}

/// The tracker: prior, process noise, track loss, UKF parameters, own cable model.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerSpec {
    /// Prior range mean, m (default 5000; with `prior_means = "drawn"` it is only used by
    /// `track`, which has no truth).
    pub prior_range_m: f64,
    /// Prior range standard deviation, m (default 2000).
    pub prior_range_sigma_m: f64,
    /// Prior speed mean, knots (default 4; see `prior_range_m`).
    pub prior_speed_kn: f64,
    /// Prior speed standard deviation, knots (default 2).
    pub prior_speed_sigma_kn: f64,
    /// Prior course standard deviation, degrees (default 180/sqrt(12) = 51.96, a uniform
    /// course over 180 degrees).
    pub prior_course_sigma_deg: f64,
    /// Drawn per run (default, the literature's) or fixed.
    pub prior_means: PriorMeans,
    /// Drawn ranges at or below this are redrawn, m (default 600).
    pub prior_min_range_m: f64,
    /// Drawn speeds at or below this are redrawn, knots (default 0.6).
    pub prior_min_speed_kn: f64,
    /// Continuous white-acceleration intensity of the filter's motion model, m^2/s^3
    /// (default 9e-6, the benchmark's).
    pub process_noise_m2_s3: f64,
    /// A run whose final position error exceeds this has lost track, m (default 1000).
    pub track_loss_m: f64,
    /// UKF parameters.
    pub ukf: UkfSpec,
    /// The tracker's own cable model (default: the truth's).
    pub cable: TrackerCableSpec,
    /// The range-parameterised banks' parameters (`rpekf`, `rpukf`).
    #[serde(skip_serializing_if = "is_default")]
    pub bank: BankSpec,
    /// The Gaussian-sum CKF's parameters.
    #[serde(skip_serializing_if = "is_default")]
    pub gsckf: GsCkfSpec,
    /// The particle filter's parameters.
    #[serde(skip_serializing_if = "is_default")]
    pub pf: PfSpec,
    /// The batch MAP tracker's parameters.
    #[serde(skip_serializing_if = "is_default")]
    pub map: MapSpec,
    /// The modified-polar EKF's parameters.
    #[serde(skip_serializing_if = "is_default")]
    pub mpekf: MpEkfSpec,
}

impl Default for TrackerSpec {
    fn default() -> Self {
        TrackerSpec {
            prior_range_m: 5000.0,
            prior_range_sigma_m: 2000.0,
            prior_speed_kn: 4.0,
            prior_speed_sigma_kn: 2.0,
            prior_course_sigma_deg: 180.0 / 12f64.sqrt(),
            prior_means: PriorMeans::Drawn,
            prior_min_range_m: 600.0,
            prior_min_speed_kn: 0.6,
            process_noise_m2_s3: 9e-6,
            track_loss_m: 1000.0,
            ukf: UkfSpec::default(),
            cable: TrackerCableSpec::default(),
            bank: BankSpec::default(),
            gsckf: GsCkfSpec::default(),
            pf: PfSpec::default(),
            map: MapSpec::default(),
            mpekf: MpEkfSpec::default(),
        }
    }
}

impl TrackerSpec {
    pub(super) fn validate(&self, t: &Table) -> Result<()> {
        let k = self;
        t.positive("prior_range_m", k.prior_range_m, "m")?;
        t.positive("prior_range_sigma_m", k.prior_range_sigma_m, "m")?;
        t.finite_nonneg("prior_speed_kn", k.prior_speed_kn, "knots")?;
        t.positive("prior_speed_sigma_kn", k.prior_speed_sigma_kn, "knots")?;
        t.positive(
            "prior_course_sigma_deg",
            k.prior_course_sigma_deg,
            "degrees",
        )?;
        t.finite_nonneg("prior_min_range_m", k.prior_min_range_m, "m")?;
        t.finite_nonneg("prior_min_speed_kn", k.prior_min_speed_kn, "knots")?;
        t.finite_nonneg("process_noise_m2_s3", k.process_noise_m2_s3, "m^2/s^3")?;
        t.positive("track_loss_m", k.track_loss_m, "m")?;
        t.positive("ukf.alpha", k.ukf.alpha, "")?;
        t.finite("ukf.beta", k.ukf.beta, "")?;
        t.finite("ukf.kappa", k.ukf.kappa, "")?;
        // The scaled transform needs n + lambda = alpha^2 (n + kappa) > 0 with n = 4.
        if k.ukf.alpha * k.ukf.alpha * (4.0 + k.ukf.kappa) <= 0.0 {
            return Err(t.err(
                "ukf.kappa",
                format!(
                    "must be > -4 so that alpha^2 (n + kappa) > 0 (got {})",
                    k.ukf.kappa
                ),
            ));
        }
        let c = &k.cable;
        for (name, v) in [
            ("cable_links", c.cable_links),
            ("array_links", c.array_links),
        ] {
            if let Some(v) = v {
                if v == 0 || v > 100_000 {
                    return Err(t.err(
                        &format!("cable.{name}"),
                        format!("must be an integer in 1..=100000 (got {v})"),
                    ));
                }
            }
        }
        for (name, v) in [
            ("ca", c.ca),
            ("cdn_scale", c.cdn_scale),
            ("cdt_scale", c.cdt_scale),
            ("current_speed_kn", c.current_speed_kn),
        ] {
            if let Some(v) = v {
                t.finite_nonneg(&format!("cable.{name}"), v, "")?;
            }
        }
        if let Some(v) = c.current_toward_deg {
            t.finite("cable.current_toward_deg", v, "degrees")?;
        }
        if let Some(d) = c.dimensions {
            super::cable::check_dimensions(t, "cable.dimensions", d)?;
        }
        k.bank.validate(t)?;
        k.gsckf.validate(t)?;
        k.pf.validate(t)?;
        k.map.validate(t)?;
        k.mpekf.validate(t)
    }
}

impl Scenario {
    /// The tracker's own `[cable]` table: the truth's with `[tracker.cable]`'s overrides
    /// (links, drag law, added mass, drag coefficient factors). The tracker's chain model
    /// (`Scenario::tracker_chain_model`, in `cable`) is built from it and
    /// [`Scenario::tracker_current`].
    pub fn tracker_cable(&self) -> CableSpec {
        let o = &self.tracker.cable;
        let mut spec = self.cable.clone();
        if let Some(d) = o.drag {
            spec.drag = d;
        }
        for s in &mut spec.sections {
            if s.array {
                if let Some(n) = o.array_links {
                    s.links = n;
                }
            } else if let Some(n) = o.cable_links {
                s.links = n;
            }
            if let Some(ca) = o.ca {
                s.ca = ca;
            }
            s.cdn *= o.cdn_scale.unwrap_or(1.0);
            s.cdt *= o.cdt_scale.unwrap_or(1.0);
        }
        spec
    }

    /// The scaled drag coefficients of the tracker's cable keep the truth's bounds
    /// ([`super::MAX_CDN`], [`super::MAX_CDT`]).
    pub(super) fn check_tracker_drag(&self) -> Result<()> {
        let c = &self.tracker.cable;
        if let Some(ca) = c.ca {
            if ca > super::MAX_CA {
                return Err(self.table("tracker").err(
                    "cable.ca",
                    format!(
                        "must be at most {} (got {ca}): a cylinder's is about 1",
                        super::MAX_CA
                    ),
                ));
            }
        }
        for s in &self.cable.sections {
            for (key, v, scale, max) in [
                ("cdn_scale", s.cdn, c.cdn_scale, super::MAX_CDN),
                ("cdt_scale", s.cdt, c.cdt_scale, super::MAX_CDT),
            ] {
                let k = scale.unwrap_or(1.0);
                if v * k > max {
                    return Err(self.table("tracker").err(
                        &format!("cable.{key}"),
                        format!(
                            "{k} scales a drag coefficient of {v} to {}, beyond the largest a \
                             section may have ({max})",
                            v * k
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The tracker's cable model dimensions: `[tracker.cable] dimensions`, default the
    /// truth's `[cable] dimensions`.
    pub fn tracker_dimensions(&self) -> u8 {
        self.tracker
            .cable
            .dimensions
            .unwrap_or(self.cable.dimensions)
    }

    /// The current the tracker believes in, as a velocity, m/s: `[tracker.cable]`'s speed
    /// and direction, each defaulting to the `[water]` table's.
    pub fn tracker_current(&self) -> Vector2<f64> {
        let o = &self.tracker.cable;
        units::velocity_from_nautical(
            units::knots_to_mps(o.current_speed_kn.unwrap_or(self.water.current_speed_kn)),
            o.current_toward_deg
                .unwrap_or(self.water.current_toward_deg),
        )
    }
}
