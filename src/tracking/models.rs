//! Model traits: how the target moves and what a sensor measures.
//!
//! Models are kept apart from the algorithms that use them (as in Stone Soup, where
//! transition and measurement models are separate from predictors and updaters): the
//! extended, unscented and cubature filters are generic over these traits and know nothing
//! of ships, cables or bearings.

use nalgebra::{SMatrix, SVector};

use super::state::{StateMatrix, StateVector};

/// A discrete-time motion (transition) model `x_{k+1} = f(x_k, dt) + w_k`,
/// `w_k ~ N(0, Q(x_k, dt))`.
pub trait MotionModel: Send + Sync {
    /// The propagated mean `f(x, dt)`.
    fn propagate(&self, x: &StateVector, dt: f64) -> StateVector;

    /// The transition Jacobian `F = df/dx` at `x` over `dt`.
    fn jacobian(&self, x: &StateVector, dt: f64) -> StateMatrix;

    /// The process-noise covariance `Q` over `dt` (at `x`, for state-dependent noise).
    fn process_noise(&self, x: &StateVector, dt: f64) -> StateMatrix;

    /// The linearised covariance prediction `F P F^T + Q` at `x`. Models with structure may
    /// override it with a cheaper closed form giving the same matrix.
    fn predict_covariance(&self, x: &StateVector, p: &StateMatrix, dt: f64) -> StateMatrix {
        let f = self.jacobian(x, dt);
        f * p * f.transpose() + self.process_noise(x, dt)
    }

    /// True if the model is linear-Gaussian: `f(x, dt) = F(dt) x` with `F` and `Q`
    /// independent of `x`. The sigma-point filters then predict in closed form,
    /// `x- = F x`, `P- = F P F^T + Q`, which the unscented and cubature transforms reproduce
    /// exactly for a linear map (their points match the first two moments), saving a
    /// Cholesky factorisation and the propagation of the points. Default: `false`.
    fn is_linear(&self) -> bool {
        false
    }

    /// True if [`MotionModel::predict_covariance`] returns an exactly symmetric matrix for a
    /// symmetric input (a closed form that computes each entry once), so the filters need
    /// not symmetrise it. Default: `false`.
    fn symmetric_prediction(&self) -> bool {
        false
    }
}

/// A measurement model `z = h(x) + v`, `v ~ N(0, R)`, with an `M`-dimensional measurement.
///
/// An instance describes *one* measurement completely, including where the sensor was
/// (a bearing model carries its sensor position): a filter never asks where the sensor is.
/// The model is also the one place where a measurement space with angles wraps: in
/// [`MeasurementModel::residual`] and [`MeasurementModel::mean`].
pub trait MeasurementModel<const M: usize>: Send + Sync {
    /// The predicted (noise-free) measurement `h(x)`.
    fn predict(&self, x: &StateVector) -> SVector<f64, M>;

    /// The measurement Jacobian `H = dh/dx` at `x` (M x 4).
    fn jacobian(&self, x: &StateVector) -> SMatrix<f64, M, 4>;

    /// The measurement-noise covariance `R` (M x M).
    fn noise(&self) -> SMatrix<f64, M, M>;

    /// The residual `z - zhat`, brought into the measurement space's principal range (for
    /// an angle: wrapped to (-pi, pi]). The default is the plain difference.
    fn residual(&self, z: &SVector<f64, M>, zhat: &SVector<f64, M>) -> SVector<f64, M> {
        z - zhat
    }

    /// The weighted mean of measurement sigma points `points` with weights `weights` (same
    /// length, summing to one; `points[0]` is the central sigma point and serves as the
    /// reference). The default is the plain weighted sum; a model with angles must instead
    /// average the residuals about the reference, `z_0 + sum_i w_i residual(z_i, z_0)`,
    /// never sum raw angles across +/-pi.
    fn mean(&self, points: &[SVector<f64, M>], weights: &[f64]) -> SVector<f64, M> {
        points
            .iter()
            .zip(weights)
            .fold(SVector::<f64, M>::zeros(), |acc, (z, w)| acc + z * *w)
    }
}

impl<T: MotionModel + ?Sized> MotionModel for &T {
    fn propagate(&self, x: &StateVector, dt: f64) -> StateVector {
        (**self).propagate(x, dt)
    }
    fn jacobian(&self, x: &StateVector, dt: f64) -> StateMatrix {
        (**self).jacobian(x, dt)
    }
    fn process_noise(&self, x: &StateVector, dt: f64) -> StateMatrix {
        (**self).process_noise(x, dt)
    }
    fn predict_covariance(&self, x: &StateVector, p: &StateMatrix, dt: f64) -> StateMatrix {
        (**self).predict_covariance(x, p, dt)
    }
    fn is_linear(&self) -> bool {
        (**self).is_linear()
    }
    fn symmetric_prediction(&self) -> bool {
        (**self).symmetric_prediction()
    }
}

/// One measurement: when it was taken, its value, and the model instance that produced it
/// (which carries the sensor pose it was taken from, as a Stone Soup `Detection` carries
/// its measurement model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<H, const M: usize> {
    /// Time of the measurement, s.
    pub t_s: f64,
    /// The measured value `z`.
    pub value: SVector<f64, M>,
    /// The model `z = h(x) + v` of this very measurement.
    pub model: H,
}

impl<H: MeasurementModel<M>, const M: usize> Measurement<H, M> {
    /// Builds a measurement.
    pub fn new(t_s: f64, value: SVector<f64, M>, model: H) -> Self {
        Measurement { t_s, value, model }
    }
}

/// A linear measurement model `z = H x + v`, `v ~ N(0, R)`, with a plain (unwrapped)
/// residual: position fixes, or the linear reference problem of the tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearMeasurement<const M: usize> {
    /// The measurement matrix `H` (M x 4).
    pub h: SMatrix<f64, M, 4>,
    /// The noise covariance `R` (M x M, symmetric positive definite).
    pub r: SMatrix<f64, M, M>,
}

impl<const M: usize> MeasurementModel<M> for LinearMeasurement<M> {
    fn predict(&self, x: &StateVector) -> SVector<f64, M> {
        self.h * x
    }
    fn jacobian(&self, _x: &StateVector) -> SMatrix<f64, M, 4> {
        self.h
    }
    fn noise(&self) -> SMatrix<f64, M, M> {
        self.r
    }
}
