//! # towed-tma
//!
//! Towed cable-array dynamics coupled with bearing-only target motion analysis (TMA).
//!
//! A ship tracking an underwater target listens with a passive array towed on a long cable.
//! Bearings are measured at the array, hundreds of metres astern, and during and after a
//! manoeuvre the array is neither behind the ship nor straight. This crate simulates where
//! the cable and array really are (a chain of rigid links with hydrodynamic drag, after
//! Singh, Kumar & Bhaumik's towed cable-array model, generalised to any number of links and
//! solved in O(N) per evaluation) so that a tracker can be told where its sensor is.
//!
//! ## Data flow
//!
//! ```text
//! scenario file (TOML)                               scenario
//!   -> ship trajectory (tow point p, v, a at any t)  ship
//!   -> cable-array dynamics (array CG, heading, ...)  cable
//!   -> truth target, bearings at the true array       tracking::truth
//!   -> trackers (EKF, UKF, CKF) told the sensor pose  tracking
//!   -> metrics (errors, NEES/NIS, loss, PCRLB)        metrics
//!   -> Monte Carlo aggregation (exact, shardable)     montecarlo, regression
//!   -> tables, CSV, plots                             report
//! manoeuvre planner (clarabel) <- information of     planner
//!   candidate legs <- cable + sensor model
//! ```
//!
//! ## Layers
//!
//! Each module imports only from the layers below it (the data flow above, read upwards);
//! within a layer, a module imports only from itself. `tests/layers.rs` checks every
//! `crate::` reference of the library against this table, and that every module is in it.
//!
//! | layer | modules | holds |
//! |------:|---------|-------|
//! | 0 | [`error`], then [`units`], [`quadrature`], [`fastmath`], [`csvio`], [`limits`] | the ground floor (`error` beneath the other five) |
//! | 1 | [`scenario`] | the scenario file as plain data: schema, defaults, validation |
//! | 2 | [`ship`] | tow-point trajectories: legs and turns, recorded tracks |
//! | 3 | [`cable`] | the chain of links, drag, integrators, steady state, wake |
//! | 4 | [`sensor`] | sensor poses and sensor-position models |
//! | 5 | [`tracking`] | state, models, EKF/UKF/CKF, truth and bearings |
//! | 6 | [`metrics`] | errors, consistency, track loss, PCRLB |
//! | 7 | [`engagement`] | one run's truth, measurements, priors and trackers; the registry of built-in tracker names |
//! | 8 | [`planner`] | manoeuvre selection and its convex programs |
//! | 9 | [`montecarlo`], [`recorded`] | Monte Carlo studies; tracking recorded bearings |
//! | 10 | [`regression`] | statistical regression tests of studies |
//! | 11 | [`report`] | tables, CSV, plots |
//! | 12 | the binary: `src/main.rs`, `src/cli/` | parse and dispatch; one file per subcommand |
//!
//! The binary is a crate of its own that sees only this library's public API, so it can
//! only import downwards. The scenario's builders of runtime objects
//! (`Scenario::schedule`, `Scenario::chain_model`, ...) are inherent impls in the modules
//! that own those objects, so the scenario imports nothing above the ground floor.
//!
//! Conventions are owned by [`units`]: SI and mathematical angles inside, knots and nautical
//! degrees at the interfaces.
//!
//! ## Reference documentation
//!
//! The equations, conventions, values and sources these docs rely on are in the `docs/`
//! directory of the repository and of the crate package (index: `docs/README.md`):
//! `docs/physics.md` (cable-array dynamics, frame and units), `docs/tracking.md`
//! (bearing-only TMA: the benchmark engagement, the prior, sensor-position models, filters,
//! metrics, the PCRLB) and `docs/planning.md` (manoeuvre selection and its convex programs).
//! A reference such as "docs/tracking.md, *The prior*" names a file there and a section
//! heading in it.

pub mod cable;
pub mod csvio;
pub mod engagement;
pub mod error;
pub mod fastmath;
pub mod limits;
pub mod metrics;
pub mod montecarlo;
pub mod planner;
pub mod quadrature;
pub mod recorded;
pub mod regression;
pub mod report;
pub mod scenario;
pub mod sensor;
pub mod ship;
pub mod tracking;
pub mod units;

pub use error::{Error, Result};
