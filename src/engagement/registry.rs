//! The built-in trackers, by name: the closed list the command line offers
//! (`--filters`, `--filter`), each configured from a scenario.
//!
//! The harness itself is keyed by [`Tracker::name`] and runs any [`Tracker`]; this list
//! only says which names the crate can build on its own. A new built-in is one entry of
//! [`BUILTINS`]: its name, a one-line description (the command line's help) and its
//! constructor from the scenario.
//!
//! ```
//! use towed_tma::engagement::registry;
//! use towed_tma::scenario::Scenario;
//!
//! let ukf = registry::builtin_tracker("ukf", &Scenario::paper()).unwrap();
//! assert_eq!(ukf.name(), "ukf");
//! assert_eq!(registry::parse_tracker_list("ekf, ukf", "--filters").unwrap(), ["ekf", "ukf"]);
//! let e = registry::parse_tracker_list("ekf,pf2", "--filters").unwrap_err();
//! assert!(e.to_string().contains("unknown filter 'pf2' (allowed: ekf, ukf, ckf"));
//! ```

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::scenario::{Scenario, SigmaPointsSpec};
use crate::tracking::{
    BankConfig, BatchMap, Ekf, GaussianTracker, GsCkf, GsCkfConfig, MapConfig, MpEkf, MpEkfConfig,
    ParticleFilter, PfConfig, RangeBank, RangeSpan, SigmaPointKf, Tracker, UpdatePoints,
};

/// One built-in tracker: its name (on the command line, in tables and files), a one-line
/// description, and its constructor from a scenario.
#[derive(Debug, Clone, Copy)]
pub struct Builtin {
    /// The name; the built tracker's [`Tracker::name`] is the same.
    pub name: &'static str,
    /// One line for the command line's help.
    pub about: &'static str,
    /// Builds the tracker with the scenario's settings.
    pub build: fn(&Scenario) -> Result<Box<dyn Tracker>>,
    /// Whether the tracker draws random numbers (from
    /// [`TrackContext::rng_for`](crate::tracking::TrackContext::rng_for)), so that its
    /// results depend on the run's stream.
    pub random: bool,
}

/// Every built-in tracker, in the order the command line lists them.
pub const BUILTINS: &[Builtin] = &[
    Builtin {
        name: "ekf",
        about: "Extended Kalman filter",
        build: |_| boxed(GaussianTracker::new("ekf", Ekf::new())),
        random: false,
    },
    Builtin {
        name: "ukf",
        about: "Unscented Kalman filter",
        build: |sc| boxed(GaussianTracker::new("ukf", Filters::from_scenario(sc)?.ukf)),
        random: false,
    },
    Builtin {
        name: "ckf",
        about: "Cubature Kalman filter",
        build: |sc| boxed(GaussianTracker::new("ckf", Filters::from_scenario(sc)?.ckf)),
        random: false,
    },
    Builtin {
        name: "rpekf",
        about: "Range-parameterised bank of EKFs (Peach 1995; [tracker.bank])",
        build: |sc| boxed(RangeBank::new("rpekf", Ekf::new(), bank_config(sc))?),
        random: false,
    },
    Builtin {
        name: "rpukf",
        about: "Range-parameterised bank of UKFs (Peach 1995; [tracker.bank])",
        build: |sc| {
            let ukf = Filters::from_scenario(sc)?.ukf;
            boxed(RangeBank::new("rpukf", ukf, bank_config(sc))?)
        },
        random: false,
    },
    Builtin {
        name: "gsckf",
        about: "Gaussian-sum cubature filter with splitting (Leong et al. 2014; [tracker.gsckf])",
        build: |sc| boxed(GsCkf::new("gsckf", gsckf_config(sc))?),
        random: false,
    },
    Builtin {
        name: "mpekf",
        about: "Modified-polar EKF (Aidala & Hammel 1983; [tracker.mpekf])",
        build: |sc| boxed(MpEkf::with_config("mpekf", mpekf_config(sc))?),
        random: false,
    },
    Builtin {
        name: "pf",
        about: "Regularised particle filter (Ristic et al. 2004, ch. 6; [tracker.pf])",
        build: |sc| boxed(ParticleFilter::new("pf", pf_config(sc))?),
        random: true,
    },
    Builtin {
        name: "map",
        about: "Batch maximum a posteriori trajectory, Laplace covariance ([tracker.map])",
        build: |sc| boxed(BatchMap::new("map", map_config(sc))?),
        random: false,
    },
];

/// The banks' configuration: [`BankConfig`]'s defaults with `[tracker.bank]`'s keys.
pub fn bank_config(sc: &Scenario) -> BankConfig {
    let s = &sc.tracker.bank;
    let mut c = BankConfig::default();
    set(&mut c.components, s.components);
    c.span = span(c.span, s.span_sigmas, s.span_floor_fraction);
    set(&mut c.prune_below, s.prune_below);
    c
}

/// The GS-CKF's configuration: [`GsCkfConfig`]'s defaults with `[tracker.gsckf]`'s keys.
pub fn gsckf_config(sc: &Scenario) -> GsCkfConfig {
    let s = &sc.tracker.gsckf;
    let mut c = GsCkfConfig::default();
    set(&mut c.components, s.components);
    c.span = span(c.span, s.span_sigmas, None);
    set(&mut c.split_threshold, s.split_threshold);
    set(&mut c.eta, s.eta);
    set(&mut c.keep_splits, s.keep_splits);
    set(&mut c.max_components, s.max_components);
    c
}

/// The particle filter's configuration: [`PfConfig`]'s defaults with `[tracker.pf]`'s.
pub fn pf_config(sc: &Scenario) -> PfConfig {
    let s = &sc.tracker.pf;
    let mut c = PfConfig::default();
    set(&mut c.particles, s.particles);
    set(&mut c.resample_fraction, s.resample_fraction);
    set(&mut c.bandwidth_factor, s.bandwidth_factor);
    set(&mut c.shrink, s.shrink);
    c
}

/// The batch MAP's configuration: [`MapConfig`]'s defaults with `[tracker.map]`'s keys.
pub fn map_config(sc: &Scenario) -> MapConfig {
    let s = &sc.tracker.map;
    let mut c = MapConfig::default();
    set(&mut c.max_iterations, s.max_iterations);
    set(&mut c.grid_every, s.grid_every);
    set(&mut c.grid_courses, s.grid_courses);
    set(&mut c.min_range_m, s.min_range_m);
    c
}

/// The MP-EKF's configuration: [`MpEkfConfig`]'s defaults with `[tracker.mpekf]`'s keys.
pub fn mpekf_config(sc: &Scenario) -> MpEkfConfig {
    let mut c = MpEkfConfig::default();
    set(&mut c.max_range_m, sc.tracker.mpekf.max_range_m);
    c
}

fn set<T>(field: &mut T, value: Option<T>) {
    if let Some(v) = value {
        *field = v;
    }
}

/// A prior-relative range span with the scenario's overrides (a fixed span is kept).
fn span(default: RangeSpan, sigmas: Option<f64>, floor: Option<f64>) -> RangeSpan {
    match default {
        RangeSpan::PriorSigmas {
            sigmas: s0,
            floor_fraction: f0,
        } => RangeSpan::PriorSigmas {
            sigmas: sigmas.unwrap_or(s0),
            floor_fraction: floor.unwrap_or(f0),
        },
        fixed => fixed,
    }
}

fn boxed(t: impl Tracker + 'static) -> Result<Box<dyn Tracker>> {
    Ok(Box::new(t))
}

/// The Gaussian filters configured from a scenario: the filters of the built-in `ekf`,
/// `ukf` and `ckf`, and the base filters of trackers built on them (banks, mixtures).
#[derive(Debug, Clone)]
pub struct Filters {
    /// The EKF.
    pub ekf: Ekf,
    /// The UKF: the scenario's alpha, beta, kappa and update points.
    pub ukf: SigmaPointKf,
    /// The CKF (third-degree spherical-radial rule) with the scenario's update points.
    pub ckf: SigmaPointKf,
}

impl Filters {
    /// The filters with the scenario's `[tracker.ukf]` settings.
    pub fn from_scenario(sc: &Scenario) -> Result<Filters> {
        let u = &sc.tracker.ukf;
        let points = match u.sigma_points {
            SigmaPointsSpec::Redraw => UpdatePoints::Redraw,
            SigmaPointsSpec::Propagate => UpdatePoints::Propagate,
        };
        Ok(Filters {
            ekf: Ekf::new(),
            ukf: SigmaPointKf::unscented(u.alpha, u.beta, u.kappa)?.with_update_points(points),
            ckf: SigmaPointKf::cubature().with_update_points(points),
        })
    }
}

/// The names of the built-in trackers, in [`BUILTINS`] order.
pub fn builtin_names() -> impl Iterator<Item = &'static str> {
    BUILTINS.iter().map(|b| b.name)
}

/// The built-in names as a list for messages and help: `ekf, ukf, ckf`.
pub fn builtin_list() -> String {
    builtin_names().collect::<Vec<_>>().join(", ")
}

/// The built-in called `name`, if there is one.
pub fn builtin(name: &str) -> Option<&'static Builtin> {
    BUILTINS.iter().find(|b| b.name == name)
}

fn unknown(name: &str, what: &str) -> Error {
    Error::invalid(
        "command line",
        what,
        format!("unknown filter '{name}' (allowed: {})", builtin_list()),
    )
}

/// Builds the built-in tracker `name` with the scenario's settings; an unknown name is an
/// error that lists the allowed ones.
pub fn builtin_tracker(name: &str, sc: &Scenario) -> Result<Box<dyn Tracker>> {
    let b = builtin(name).ok_or_else(|| unknown(name, "filter"))?;
    (b.build)(sc)
}

/// Parses a comma-separated list of built-in tracker names (`--filters ekf,ukf`): entries
/// are trimmed; an unknown entry is an error on flag `what` naming it and the allowed
/// names, and so is an entry listed twice (names are unique in a study).
pub fn parse_tracker_list(list: &str, what: &str) -> Result<Vec<String>> {
    let mut out: Vec<String> = Vec::new();
    for n in list.split(',') {
        let name = n.trim();
        if builtin(name).is_none() {
            return Err(unknown(n, what));
        }
        if out.iter().any(|o| o == name) {
            return Err(Error::invalid(
                "command line",
                what,
                format!("filter '{name}' is listed twice (names are unique in a study)"),
            ));
        }
        out.push(name.to_string());
    }
    Ok(out)
}

/// Every built-in tracker configured from one scenario, shared (`Arc`) by the runs, the
/// threads and the engagements of a study.
#[derive(Clone)]
pub struct Builtins {
    trackers: Vec<Arc<dyn Tracker>>,
}

impl std::fmt::Debug for Builtins {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list()
            .entries(self.trackers.iter().map(|t| t.name()))
            .finish()
    }
}

impl Builtins {
    /// Builds every entry of [`BUILTINS`] with the scenario's settings.
    pub fn from_scenario(sc: &Scenario) -> Result<Builtins> {
        let trackers = BUILTINS
            .iter()
            .map(|b| (b.build)(sc).map(Arc::from))
            .collect::<Result<Vec<_>>>()?;
        Ok(Builtins { trackers })
    }

    /// The built-in tracker called `name`.
    pub fn get(&self, name: &str) -> Option<&dyn Tracker> {
        self.trackers
            .iter()
            .find(|t| t.name() == name)
            .map(|t| t.as_ref())
    }

    /// The built-in tracker called `name`, shared.
    pub fn get_arc(&self, name: &str) -> Option<Arc<dyn Tracker>> {
        self.trackers.iter().find(|t| t.name() == name).cloned()
    }

    /// Every built-in tracker, in [`BUILTINS`] order.
    pub fn iter(&self) -> impl Iterator<Item = &dyn Tracker> {
        self.trackers.iter().map(|t| t.as_ref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each entry builds a tracker of its own name; names are unique.
    #[test]
    fn entries_build_trackers_of_their_names() {
        let sc = Scenario::paper();
        for (i, b) in BUILTINS.iter().enumerate() {
            assert_eq!((b.build)(&sc).unwrap().name(), b.name);
            assert!(BUILTINS[..i].iter().all(|o| o.name != b.name), "{}", b.name);
        }
        let all = Builtins::from_scenario(&sc).unwrap();
        assert_eq!(
            all.iter().map(|t| t.name()).collect::<Vec<_>>(),
            builtin_names().collect::<Vec<_>>()
        );
        assert!(all.get("ukf").is_some() && all.get("nope").is_none());
    }

    #[test]
    fn lists_name_the_bad_entry() {
        assert_eq!(
            parse_tracker_list(" ckf,ekf ", "--filters").unwrap(),
            ["ckf", "ekf"]
        );
        let e = parse_tracker_list("ekf,kf", "--filters").unwrap_err();
        assert!(
            e.to_string()
                .contains("unknown filter 'kf' (allowed: ekf, ukf, ckf"),
            "{e}"
        );
        assert!(e.to_string().contains("--filters"), "{e}");
        let e = parse_tracker_list("ukf,ukf", "--filters").unwrap_err();
        assert!(e.to_string().contains("'ukf' is listed twice"), "{e}");
        assert!(builtin_tracker("xkf", &Scenario::paper()).is_err());
    }
}
