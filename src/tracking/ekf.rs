//! The extended Kalman filter.

use nalgebra::SVector;

use crate::error::{Error, Result};

use super::filter::{Filter, Innovation, Update};
use super::line_array::LineArrayModel;
use super::models::{MeasurementModel, MotionModel};
use super::ncv::NearlyConstantVelocity;
use super::state::{GaussianState, all_finite, check_spd, cholesky, mul, mul_t, symmetrise};

/// The extended Kalman filter (Jazwinski 1970; Bar-Shalom, Li & Kirubarajan 2001,
/// sec. 10.3), with the Joseph-form covariance update.
///
/// Predict, with `F` the motion Jacobian at the prior mean:
///
/// ```text
/// x- = f(x, T),            P- = F P F^T + Q
/// ```
///
/// Update, with `H` the measurement Jacobian at `x-`:
///
/// ```text
/// nu = residual(z, h(x-)),  S = H P- H^T + R,  K = P- H^T S^-1
/// x+ = x- + K nu
/// P+ = (I - K H) P- (I - K H)^T + K R K^T      (Joseph form; Bucy & Joseph 1968)
/// ```
///
/// (computed as `B = P- - K (P- H^T)^T = (I - K H) P-`, then `B - (B H^T) K^T = B (I - K H)^T`:
/// the same products with `I - K H` applied in its rank-M form),
/// then `P+` is symmetrised and checked positive definite. The Joseph form is a sum of two
/// positive semi-definite terms for any gain, so it is far less sensitive to rounding than
/// `(I - K H) P-`, which it equals for the optimal gain in exact arithmetic (Bar-Shalom et
/// al. 2001, sec. 5.2.3). FilterPy's `ExtendedKalmanFilter` uses the same form.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Ekf;

impl Ekf {
    /// The extended Kalman filter.
    pub fn new() -> Self {
        Ekf
    }
}

impl Filter for Ekf {
    type Prediction = GaussianState;

    fn name(&self) -> &'static str {
        "EKF"
    }

    /// True: see [`Filter::mirror_exact`].
    fn mirror_exact(&self) -> bool {
        true
    }

    /// The two-lane kernel of `src/tracking/ekf_pair.rs` (SSE2 lanes on x86-64, in AVX
    /// encoding where the processor has it; portable lanes elsewhere).
    #[inline]
    fn step_cone_pair(
        &self,
        states: &mut [GaussianState; 2],
        motion: &NearlyConstantVelocity,
        dt: f64,
        z: f64,
        model: &LineArrayModel,
    ) -> Option<[Innovation<1>; 2]> {
        super::ekf_pair::step_pair_best(states, motion, dt, z, model)
    }

    #[inline]
    fn predict<Mo: MotionModel + ?Sized>(
        &self,
        state: &GaussianState,
        motion: &Mo,
        dt: f64,
    ) -> Result<GaussianState> {
        let mean = motion.propagate(&state.mean, dt);
        let cov = motion.predict_covariance(&state.mean, &state.cov, dt);
        let cov = if motion.symmetric_prediction() {
            cov
        } else {
            symmetrise(&cov)
        };
        let out = GaussianState { mean, cov };
        out.check_finite("EKF predict")?;
        Ok(out)
    }

    #[inline]
    fn update<H: MeasurementModel<M> + ?Sized, const M: usize>(
        &self,
        prediction: &GaussianState,
        z: &SVector<f64, M>,
        model: &H,
    ) -> Result<Update<M>> {
        let x = &prediction.mean;
        let p = &prediction.cov;
        let h = model.jacobian(x);
        let r = model.noise();
        let pht = mul_t(p, &h);
        let s = symmetrise(&(mul(&h, &pht) + r));
        let nu = model.residual(z, &model.predict(x));
        // K = P H^T S^-1, i.e. K^T = S^-1 (P H^T)^T; NIS = nu^T S^-1 nu.
        let (k, nis) = if M == 1 {
            // A scalar innovation (a bearing): S^-1 is one division, no square root.
            let s00 = s[(0, 0)];
            if !(s00 > 0.0 && s00.is_finite()) {
                let context = "EKF update: innovation covariance S".to_string();
                return Err(if s00.is_finite() {
                    Error::NotPositiveDefinite { context }
                } else {
                    Error::NonFinite { context }
                });
            }
            let sinv = 1.0 / s00;
            (pht * sinv, nu[0] * nu[0] * sinv)
        } else {
            let chol = cholesky(s, "EKF update: innovation covariance S")?;
            (
                chol.solve(&pht.transpose()).transpose(),
                nu.dot(&chol.solve(&nu)),
            )
        };
        let mean = x + mul(&k, &nu);
        // Joseph form with A = I - K H applied in its rank-M form: A P = P - K (H P), where
        // H P = (P H^T)^T since P is symmetric; then (A P) A^T = A P - ((A P) H^T) K^T.
        let ap = p - mul_t(&k, &pht);
        let apat = ap - mul_t(&mul_t(&ap, &h), &k);
        let cov = symmetrise(&(apat + mul_t(&mul(&k, &r), &k)));
        let state = GaussianState { mean, cov };
        // The positive-definiteness test below fails on any non-finite covariance entry, so
        // only the mean and the innovation need their own finiteness check here.
        if !(nis.is_finite() && all_finite(s.as_slice()) && all_finite(mean.as_slice())) {
            return Err(Error::NonFinite {
                context: "EKF update: innovation or mean".to_string(),
            });
        }
        check_spd(&cov, "EKF update: posterior covariance")?;
        Ok(Update {
            state,
            innovation: Innovation {
                value: nu,
                cov: s,
                nis,
            },
        })
    }
}
