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
//! Conventions are owned by [`units`]: SI and mathematical angles inside, knots and nautical
//! degrees at the interfaces.

pub mod cable;
pub mod csvio;
pub mod engagement;
pub mod error;
pub mod fastmath;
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
