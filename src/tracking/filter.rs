//! The filter interface shared by the extended, unscented and cubature Kalman filters.

use nalgebra::{SMatrix, SVector};

use crate::error::Result;

use super::line_array::LineArrayModel;
use super::models::{MeasurementModel, MotionModel};
use super::ncv::NearlyConstantVelocity;
use super::state::GaussianState;

/// The innovation of one update: `nu = residual(z, z_hat)`, its covariance `S`, and the
/// normalised innovation squared `NIS = nu^T S^-1 nu` (chi-square with `M` degrees of
/// freedom for a consistent filter; Bar-Shalom et al. 2001, sec. 5.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Innovation<const M: usize> {
    /// `nu`, wrapped by the measurement model.
    pub value: SVector<f64, M>,
    /// `S`, the predicted covariance of `nu` (includes `R`).
    pub cov: SMatrix<f64, M, M>,
    /// `nu^T S^-1 nu`.
    pub nis: f64,
}

/// The result of a measurement update: the new state and the innovation that produced it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Update<const M: usize> {
    /// The posterior.
    pub state: GaussianState,
    /// The innovation and its covariance.
    pub innovation: Innovation<M>,
}

/// A Gaussian filter: prediction through a [`MotionModel`], update through a
/// [`MeasurementModel`], with value semantics (inputs are borrowed, new values returned).
///
/// Every updated state is finite with a symmetric positive definite covariance (checked by
/// a Cholesky-type factorisation); predictions are checked finite, and their definiteness
/// wherever a factor is needed (sigma points, `S`) and at the latest in the next update.
/// A failure is [`crate::Error::NotPositiveDefinite`] or [`crate::Error::NonFinite`]
/// naming the stage, which a tracker can count as a lost track. No method panics on bad
/// numbers, and none returns a NaN as `Ok`.
pub trait Filter: Send + Sync {
    /// What a prediction carries to the update: at least the predicted [`GaussianState`]
    /// (available through `AsRef`), and for some filters more (the propagated sigma points
    /// of [`super::UpdatePoints::Propagate`]). `From<GaussianState>` builds a prediction
    /// from a bare state (no extra information).
    type Prediction: AsRef<GaussianState> + From<GaussianState> + Clone + Send + Sync;

    /// A short name for messages ("EKF", "UKF", "CKF").
    fn name(&self) -> &'static str;

    /// Predicts `state` forward by `dt` seconds.
    fn predict<Mo: MotionModel + ?Sized>(
        &self,
        state: &GaussianState,
        motion: &Mo,
        dt: f64,
    ) -> Result<Self::Prediction>;

    /// Updates a prediction with the measurement `z` of model `model`.
    fn update<H: MeasurementModel<M> + ?Sized, const M: usize>(
        &self,
        prediction: &Self::Prediction,
        z: &SVector<f64, M>,
        model: &H,
    ) -> Result<Update<M>>;

    /// Whether [`Filter::predict`] and [`Filter::update`] commute with the mirror in the x
    /// axis bit for bit: for a state `(D x, D P D)`, `D = diag(1, -1, 1, -1)`, and a
    /// measurement model giving the same prediction with the Jacobian `H D`, the results are
    /// the mirrors of those for `(x, P)` and `H`, with the same innovation. True for the EKF
    /// (each entry of every product it forms is a sum of terms carrying the same sign
    /// factor `d_i d_j`, summed in the same order); false by default, and for the
    /// sigma-point filters, whose mirrored points come in another order (so their sums are
    /// rounded differently). The two-hypothesis runs compute one update of an exactly
    /// mirrored pair and mirror it for every filter ([`crate::tracking::ambiguity`]); for a
    /// filter with this property that is the full computation's bits (tested).
    fn mirror_exact(&self) -> bool {
        false
    }

    /// The two steps ([`Filter::predict`] with `motion` over `dt`, then [`Filter::update`]
    /// with the cone `z` of `model`) of the two hypotheses of a line-array tracker,
    /// computed together where the filter has a kernel for it: the posteriors written
    /// into `states` and the two innovations returned, bit for bit those of the two steps
    /// run one by one. `None`, with `states` untouched, when the filter has no such kernel
    /// (the default) or a step would fail; the caller then runs the steps one by one (and
    /// reports their errors). Used by [`crate::tracking::ambiguity::run_two_sided`] after
    /// a turn; [`crate::tracking::Ekf`] has such a kernel (two SIMD lanes, each the scalar
    /// filter's operations in its order).
    #[inline]
    fn step_cone_pair(
        &self,
        states: &mut [GaussianState; 2],
        motion: &NearlyConstantVelocity,
        dt: f64,
        z: f64,
        model: &LineArrayModel,
    ) -> Option<[Innovation<1>; 2]> {
        let _ = (states, motion, dt, z, model);
        None
    }

    /// [`Filter::predict`] then [`Filter::update`].
    fn step<Mo: MotionModel + ?Sized, H: MeasurementModel<M> + ?Sized, const M: usize>(
        &self,
        state: &GaussianState,
        motion: &Mo,
        dt: f64,
        z: &SVector<f64, M>,
        model: &H,
    ) -> Result<Update<M>> {
        let p = self.predict(state, motion, dt)?;
        self.update(&p, z, model)
    }
}
