//! `[truth_spread]`: what the truth of each run may differ in from the scenario's nominal
//! values (docs/tracking.md, *Uncertain truth*).
//!
//! Every run of a study draws its own: a uniform current added to the `[water]` current,
//! multiplicative log-normal factors on each section's drag coefficients, and the ship's
//! navigation errors (the tracker sees the navigated track; the truth array is towed by the
//! true ship). The tracker's knowledge stays what `[tracker.cable]` says (by default the
//! nominal coefficients and the `[water]` current). With every spread zero (the default, and
//! what a scenario without the table means) the truth is the nominal one, computed once, and
//! a study is byte-identical to one of the same scenario without the table.
//!
//! ```toml
//! [truth_spread]
//! current_speed_kn = [0.0, 0.5]      # speed of the added current, uniform on [min, max]
//! current_toward_deg = [0.0, 360.0]  # its direction (towards), uniform on [min, max]
//! cdn_log_sd = 0.2                   # sd of ln(factor) on every section's cdn
//! cdt_log_sd = 0.3                   # sd of ln(factor) on every section's cdt
//! nav_fix_sd_m = 3.0                 # white noise of each navigation fix, per axis
//! nav_bias_sd_m = 2.0                # Gauss-Markov bias of the fixes, per axis
//! nav_bias_time_s = 600.0            # its correlation time (> 0)
//! nav_fix_interval_s = 1.0           # fix interval (> 0)
//! spin_up_s = 0.0                    # the truth cable starts this long before t = 0
//! ```

use serde::{Deserialize, Serialize};

use super::Table;
use crate::error::Result;

/// The spread of the per-run truth.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct TruthSpreadSpec {
    /// Speed of the current added to `[water]`'s, knots: uniform on `[min, max]`
    /// (default `[0, 0]`: none).
    pub current_speed_kn: [f64; 2],
    /// Direction that current flows towards, nautical degrees: uniform on `[min, max]`
    /// (default `[0, 360]`).
    pub current_toward_deg: [f64; 2],
    /// Standard deviation of the natural logarithm of the factor multiplying each section's
    /// normal drag coefficient (median factor 1; default 0).
    pub cdn_log_sd: f64,
    /// The same for the tangential drag coefficients (default 0).
    pub cdt_log_sd: f64,
    /// Standard deviation of the white noise of each navigation fix, per axis, m (default 0).
    pub nav_fix_sd_m: f64,
    /// Stationary standard deviation of the fixes' first-order Gauss-Markov bias, per axis, m
    /// (default 0).
    pub nav_bias_sd_m: f64,
    /// Correlation time of that bias, s (> 0; default 600).
    pub nav_bias_time_s: f64,
    /// Interval between navigation fixes, s (> 0; default 1, a GPS receiver's rate).
    pub nav_fix_interval_s: f64,
    /// How long before the first instant the per-run truth cable is integrated from the
    /// flow-aligned straight state, s (default 0: that state is the equilibrium of a straight
    /// tow in the current, so a scenario whose ship holds its course at the start needs none).
    pub spin_up_s: f64,
}

impl Default for TruthSpreadSpec {
    fn default() -> Self {
        TruthSpreadSpec {
            current_speed_kn: [0.0, 0.0],
            current_toward_deg: [0.0, 360.0],
            cdn_log_sd: 0.0,
            cdt_log_sd: 0.0,
            nav_fix_sd_m: 0.0,
            nav_bias_sd_m: 0.0,
            nav_bias_time_s: 600.0,
            nav_fix_interval_s: 1.0,
            spin_up_s: 0.0,
        }
    }
}

impl TruthSpreadSpec {
    /// True when the truth cable itself is random (a current or a drag spread).
    pub fn cable_random(&self) -> bool {
        self.current_speed_kn[1] > 0.0 || self.cdn_log_sd > 0.0 || self.cdt_log_sd > 0.0
    }

    /// True when the navigated ship track differs from the true one.
    pub fn nav_random(&self) -> bool {
        self.nav_fix_sd_m > 0.0 || self.nav_bias_sd_m > 0.0
    }

    /// True when nothing is random: every run has the nominal truth.
    pub fn is_zero(&self) -> bool {
        !self.cable_random() && !self.nav_random()
    }

    /// For serde: an absent table, or one with every spread zero, is not written (so a
    /// study of a scenario whose spreads are all zero is byte-identical to one without the
    /// table).
    pub(super) fn skip(spec: &Option<TruthSpreadSpec>) -> bool {
        spec.as_ref().is_none_or(TruthSpreadSpec::is_zero)
    }

    pub(super) fn validate(&self, t: &Table) -> Result<()> {
        let [s0, s1] = self.current_speed_kn;
        t.finite_nonneg("current_speed_kn[0]", s0, "knots")?;
        t.finite_nonneg("current_speed_kn[1]", s1, "knots")?;
        if s0 > s1 {
            return Err(t.err(
                "current_speed_kn",
                format!("must be [min, max] with min <= max (got [{s0}, {s1}])"),
            ));
        }
        let [d0, d1] = self.current_toward_deg;
        t.finite("current_toward_deg[0]", d0, "degrees")?;
        t.finite("current_toward_deg[1]", d1, "degrees")?;
        if d0 > d1 {
            return Err(t.err(
                "current_toward_deg",
                format!("must be [min, max] with min <= max (got [{d0}, {d1}])"),
            ));
        }
        t.finite_nonneg("cdn_log_sd", self.cdn_log_sd, "(dimensionless)")?;
        t.finite_nonneg("cdt_log_sd", self.cdt_log_sd, "(dimensionless)")?;
        t.finite_nonneg("nav_fix_sd_m", self.nav_fix_sd_m, "m")?;
        t.finite_nonneg("nav_bias_sd_m", self.nav_bias_sd_m, "m")?;
        t.positive("nav_bias_time_s", self.nav_bias_time_s, "s")?;
        t.positive("nav_fix_interval_s", self.nav_fix_interval_s, "s")?;
        t.finite_nonneg("spin_up_s", self.spin_up_s, "s")
    }
}
