//! Bearing-only target tracking: Gaussian states, motion and measurement models, and the
//! extended, unscented and cubature Kalman filters.

mod bearing;
mod ekf;
mod filter;
mod models;
mod ncv;
mod sigma;
mod state;

pub use bearing::{BearingMeasurement, BearingModel};
pub use ekf::Ekf;
pub use filter::{Filter, Innovation, Update};
pub use models::{LinearMeasurement, Measurement, MeasurementModel, MotionModel};
pub use ncv::NearlyConstantVelocity;
pub use sigma::{
    SIGMA_POINTS, SigmaPointKf, SigmaPrediction, SigmaRule, SigmaWeights, UpdatePoints,
};
pub use state::{GaussianState, STATE_DIM, StateMatrix, StateVector, spd_inverse, symmetrise};
