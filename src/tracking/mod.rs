//! Bearing-only target tracking: Gaussian states, motion and measurement models, and the
//! extended, unscented and cubature Kalman filters.
//!
//! # The problem
//!
//! A target moves with nearly constant velocity; its state is the absolute
//! `x = [x, y, vx, vy]` (m, m/s; x east, y north). A sensor at a known (believed) position
//! `s_k` measures the bearing `z_k = atan2(y - s_y, x - s_x) + v_k`, `v_k ~ N(0, sd^2)`, a
//! mathematical angle (counter-clockwise from east; see [`crate::units`]). Nautical degrees
//! appear only at the interfaces. The bearing is a nonlinear function of the state, so the
//! Gaussian filters here linearise it: the extended Kalman filter ([`Ekf`]) by its Jacobian,
//! the unscented and cubature Kalman filters ([`SigmaPointKf`]) by deterministic sigma
//! points.
//!
//! # The pieces
//!
//! - [`GaussianState`]: mean and covariance, a plain value.
//! - [`MotionModel`] ([`NearlyConstantVelocity`]) and [`MeasurementModel`] ([`BearingModel`],
//!   [`LinearMeasurement`]): the models, apart from the algorithms (as in Stone Soup).
//! - [`Filter`]: `predict` and `update`, implemented by [`Ekf`] and [`SigmaPointKf`]; each
//!   step takes a state and returns a new one with the innovation and its covariance.
//! - [`Measurement`]: a value, its time and *its own model instance*, which carries the
//!   sensor position it was taken from; the filter never asks where the sensor is.
//! - [`BearingPrior`], [`PriorDraw`]: initiation from a first bearing.
//! - [`run_bearings`], [`run_from`]: a filter over a measurement sequence.
//! - [`truth`]: truth trajectories and noisy bearings for simulations.
//!
//! Angles wrap in one place: the measurement model's `residual` (to (-pi, pi]) and `mean`
//! (about the central sigma point). Covariances stay symmetric positive definite: every
//! updated state has passed a positive-definiteness test, and a failure is an
//! [`crate::Error::NotPositiveDefinite`] or [`crate::Error::NonFinite`], never a panic or
//! a NaN.
//!
//! # Example
//!
//! A tiny EKF on three bearings from a sensor running east at 5 m/s, with the target
//! 5 km to the north-east:
//!
//! ```
//! use nalgebra::Vector2;
//! use towed_tma::tracking::{
//!     BearingModel, BearingPrior, Ekf, NearlyConstantVelocity, run_bearings, truth,
//! };
//! use towed_tma::units;
//!
//! let sd = units::deg_to_rad(1.5);
//! let target = Vector2::new(3500.0, 3500.0);
//! let bearings: Vec<_> = (0..3)
//!     .map(|k| {
//!         let t = 60.0 * k as f64;
//!         let sensor = Vector2::new(5.0 * t, 0.0);
//!         let z = truth::true_bearing(&target, &sensor); // noise-free, for the example
//!         BearingModel::new(sensor, sd).unwrap().measurement(t, z)
//!     })
//!     .collect();
//! let prior = BearingPrior::literature(6000.0, units::knots_to_mps(5.0), sd);
//! let motion = NearlyConstantVelocity::new(1e-6).unwrap();
//! let track = run_bearings(&Ekf::new(), &motion, &prior, &bearings).unwrap();
//! assert_eq!(track.len(), 3);
//! // The bearing of the estimate stays on the measured line of sight.
//! let last = &track[2];
//! let zhat = bearings[2].model.bearing_to(&last.state.position());
//! assert!(units::wrap_pi(zhat - bearings[2].value[0]).abs() < sd);
//! // Each update reports its innovation and the normalised innovation squared.
//! assert!(last.innovation.unwrap().nis >= 0.0);
//! ```

pub mod ambiguity;
pub mod bank;
mod bearing;
mod ekf;
mod ekf_pair;
mod filter;
pub mod gsckf;
mod init;
pub mod line_array;
mod map;
pub mod mixture;
mod models;
mod mpekf;
#[cfg(test)]
mod native_cones_tests;
mod ncv;
mod pf;
mod run;
mod sigma;
mod state;
mod tracker;
pub mod truth;

pub use bank::{
    BankConfig, BankRun, InitialWeights, RangeBank, RangeComponent, RangeSpan, range_components,
};
pub use bearing::{BearingMeasurement, BearingModel};
pub use ekf::Ekf;
pub use filter::{Filter, Innovation, Update};
pub use gsckf::{GsCkf, GsCkfConfig, GsCkfRun};
pub use init::{BearingPrior, PriorDraw, polar_covariance};
pub use line_array::{ConeMeasurement, ConeNoise, LineArrayModel, Side, branch_bearings};
pub use map::cones::run_map_cones;
pub use map::{BatchMap, MapConfig};
pub use models::{LinearMeasurement, Measurement, MeasurementModel, MotionModel};
pub use mpekf::cones::{cone_measurement_mp, run_mpekf_cones};
pub use mpekf::{MpEkf, MpEkfConfig};
pub use ncv::NearlyConstantVelocity;
pub use pf::{ParticleFilter, PfConfig, run_pf_cones};
pub use run::{
    FilterFailure, TrackPoint, run_bearings, run_bearings_into, run_from, run_from_into,
};
pub use sigma::{
    SIGMA_POINTS, SigmaPointKf, SigmaPrediction, SigmaRule, SigmaWeights, UpdatePoints,
};
pub use state::{
    Chol, GaussianState, STATE_DIM, StateMatrix, StateVector, check_spd, cholesky, is_spd,
    spd_inverse, symmetrise,
};
pub use tracker::{
    GaussianTracker, RunStream, TrackContext, Tracker, TrackerExtras, TrackerRun, gaussian_run,
    run_steps_into, run_tracker_into,
};
