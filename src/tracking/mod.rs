//! Bearing-only target tracking: Gaussian states, motion and measurement models.

mod bearing;
mod models;
mod ncv;
mod state;

pub use bearing::{BearingMeasurement, BearingModel};
pub use models::{LinearMeasurement, Measurement, MeasurementModel, MotionModel};
pub use ncv::NearlyConstantVelocity;
pub use state::{GaussianState, STATE_DIM, StateMatrix, StateVector, spd_inverse, symmetrise};
