//! Sigma-point Kalman filters: the unscented (UKF) and the cubature (CKF) Kalman filter.

use nalgebra::{SMatrix, SVector};

use crate::error::{Error, Result};

use super::filter::{Filter, Innovation, Update};
use super::models::{MeasurementModel, MotionModel};
use super::state::{
    GaussianState, STATE_DIM, StateMatrix, StateVector, all_finite, check_spd, cholesky, mul,
    mul_t, symmetrise,
};

/// Number of sigma points, `2 n + 1 = 9` for the 4-dimensional state.
pub const SIGMA_POINTS: usize = 2 * STATE_DIM + 1;

/// Which sigma points the measurement update uses.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum UpdatePoints {
    /// Draw a fresh set from the predicted mean and covariance (which includes `Q`). The
    /// default; what Stone Soup and FilterPy 2.0 do.
    #[default]
    Redraw,
    /// Reuse the prior's sigma points propagated through the motion model, `f(chi_i)`
    /// (FilterPy 1.4.5). These do not carry the process noise `Q`, so the cross covariance
    /// and `S` miss it: on a linear problem with `Q != 0` this differs from the Kalman filter.
    Propagate,
}

/// The rule that places sigma points and weights them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SigmaRule {
    /// The scaled unscented transform (Julier 2002, "The scaled unscented transformation";
    /// van der Merwe 2004, PhD thesis, sec. 3.2) with spread `alpha`, prior-knowledge
    /// parameter `beta` (2 is optimal for Gaussians) and secondary scaling `kappa`.
    Unscented {
        /// Spread of the points about the mean (`> 0`).
        alpha: f64,
        /// Prior-knowledge weight on the central point's covariance contribution.
        beta: f64,
        /// Secondary scaling (`n + kappa > 0`).
        kappa: f64,
    },
    /// The third-degree spherical-radial cubature rule (Arasaratnam & Haykin 2009,
    /// "Cubature Kalman filters", IEEE TAC 54(6)): `2 n` points `x +/- sqrt(n) L e_i`, equal
    /// weights `1 / (2 n)`. It is the unscented rule with `alpha = 1, beta = 0, kappa = 0`.
    Cubature,
}

/// Sigma-point weights and spread.
///
/// With `n = 4`, `lambda = alpha^2 (n + kappa) - n` and `c = n + lambda`:
///
/// ```text
/// chi_0 = x,  chi_i = x + sqrt(c) L e_i,  chi_{n+i} = x - sqrt(c) L e_i   (i = 1..n)
/// Wm_0 = lambda / c,  Wc_0 = lambda / c + 1 - alpha^2 + beta,  Wm_i = Wc_i = 1 / (2 c)
/// ```
///
/// where `L` is the **lower** Cholesky factor of `P` (`P = L L^T`) with rows and columns in
/// the state order `x, y, vx, vy`, so that point `i` moves along column `i` of `L`
/// (FilterPy's `MerweScaledSigmaPoints` uses the rows of the upper factor of `c P`: the same
/// points). In code `sqrt(c) L` is computed as the Cholesky factor of `c P`. For the
/// cubature rule `c = n`, `Wm_0 = Wc_0 = 0`: the central point has no weight and only
/// serves as the reference for angle means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SigmaWeights {
    /// Mean weights `Wm_0..Wm_2n` (sum to one).
    pub mean: [f64; SIGMA_POINTS],
    /// Covariance weights `Wc_0..Wc_2n`.
    pub cov: [f64; SIGMA_POINTS],
    /// The spread `c = n + lambda`; the points are `x +/- sqrt(c) L e_i`.
    pub spread: f64,
}

impl SigmaWeights {
    /// The weights of a rule; `Err(Invalid)` for parameters that give no valid point set.
    pub fn new(rule: SigmaRule) -> Result<Self> {
        let n = STATE_DIM as f64;
        let (alpha, beta, kappa) = match rule {
            SigmaRule::Unscented { alpha, beta, kappa } => (alpha, beta, kappa),
            SigmaRule::Cubature => (1.0, 0.0, 0.0),
        };
        if !(alpha.is_finite() && alpha > 0.0) {
            return Err(Error::invalid(
                "SigmaRule::Unscented",
                "alpha",
                format!("must be finite and > 0 (got {alpha}); 1e-3..1 are usual"),
            ));
        }
        if !beta.is_finite() {
            return Err(Error::invalid(
                "SigmaRule::Unscented",
                "beta",
                format!("must be finite (got {beta}); 2 is optimal for Gaussians"),
            ));
        }
        if !(kappa.is_finite() && n + kappa > 0.0) {
            return Err(Error::invalid(
                "SigmaRule::Unscented",
                "kappa",
                format!(
                    "must be finite with n + kappa > 0 (n = {STATE_DIM}, got {kappa}); 0 or \
                     3 - n are usual"
                ),
            ));
        }
        let lambda = alpha * alpha * (n + kappa) - n;
        let c = n + lambda;
        let wi = 0.5 / c;
        let mut mean = [wi; SIGMA_POINTS];
        let mut cov = [wi; SIGMA_POINTS];
        mean[0] = lambda / c;
        cov[0] = lambda / c + 1.0 - alpha * alpha + beta;
        Ok(SigmaWeights {
            mean,
            cov,
            spread: c,
        })
    }
}

/// What a sigma-point prediction carries to the update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SigmaPrediction {
    /// The predicted mean and covariance.
    pub state: GaussianState,
    /// The prior's sigma points propagated through the motion model; present only in
    /// [`UpdatePoints::Propagate`] mode. When absent the update redraws the points from
    /// `state`.
    pub propagated: Option<[StateVector; SIGMA_POINTS]>,
}

impl AsRef<GaussianState> for SigmaPrediction {
    fn as_ref(&self) -> &GaussianState {
        &self.state
    }
}

impl From<GaussianState> for SigmaPrediction {
    fn from(state: GaussianState) -> Self {
        SigmaPrediction {
            state,
            propagated: None,
        }
    }
}

/// A sigma-point Kalman filter: the unscented Kalman filter (Julier & Uhlmann 1997; Wan &
/// van der Merwe 2000) or, with [`SigmaRule::Cubature`], the cubature Kalman filter.
///
/// Predict, with the points `chi_i` of the prior (see [`SigmaWeights`]):
///
/// ```text
/// X_i = f(chi_i, T),  x- = sum Wm_i X_i,  P- = sum Wc_i (X_i - x-)(X_i - x-)^T + Q
/// ```
///
/// For a linear-Gaussian motion model ([`MotionModel::is_linear`]) in
/// [`UpdatePoints::Redraw`] mode this is `x- = F x`, `P- = F P F^T + Q` exactly (the points
/// match the prior's mean and covariance, and a linear map carries them over), so the
/// closed form is used and the points are drawn only once per step, in the update. The
/// result differs from the explicit transform by rounding only.
///
/// Update, with points `X_i` = a fresh set from `(x-, P-)` ([`UpdatePoints::Redraw`]) or
/// the `X_i` above ([`UpdatePoints::Propagate`]), `Z_i = h(X_i)`:
///
/// ```text
/// z_bar = mean(Z, Wm)                              (about Z_0 for angles)
/// S     = sum Wc_i r_i r_i^T + R,   r_i = residual(Z_i, z_bar)
/// Pxz   = sum Wc_i (X_i - x-) r_i^T,   K = Pxz S^-1
/// x+    = x- + K residual(z, z_bar),   P+ = P- - K S K^T, symmetrised
/// ```
///
/// (`K S K^T` is computed as `K Pxz^T`, equal since `S K^T = Pxz^T`). `P+` is checked
/// positive definite: unlike the Joseph form this update can lose definiteness.
///
/// A Cholesky factorisation that fails (`P` or `S` not positive definite, which a negative
/// `Wc_0` can cause) is returned as [`Error::NotPositiveDefinite`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SigmaPointKf {
    rule: SigmaRule,
    weights: SigmaWeights,
    update_points: UpdatePoints,
}

impl SigmaPointKf {
    /// A sigma-point filter with `rule` and the default [`UpdatePoints::Redraw`].
    pub fn new(rule: SigmaRule) -> Result<Self> {
        Ok(SigmaPointKf {
            rule,
            weights: SigmaWeights::new(rule)?,
            update_points: UpdatePoints::Redraw,
        })
    }

    /// The unscented Kalman filter with parameters `alpha, beta, kappa` (the benchmark's
    /// FilterPy configuration is `1, 2, -1`).
    pub fn unscented(alpha: f64, beta: f64, kappa: f64) -> Result<Self> {
        Self::new(SigmaRule::Unscented { alpha, beta, kappa })
    }

    /// The cubature Kalman filter.
    pub fn cubature() -> Self {
        Self::new(SigmaRule::Cubature).expect("the cubature rule is always valid")
    }

    /// The same filter with the update's sigma points chosen by `mode`.
    pub fn with_update_points(mut self, mode: UpdatePoints) -> Self {
        self.update_points = mode;
        self
    }

    /// The rule.
    pub fn rule(&self) -> SigmaRule {
        self.rule
    }

    /// The weights.
    pub fn weights(&self) -> &SigmaWeights {
        &self.weights
    }

    /// Which points the update uses.
    pub fn update_points(&self) -> UpdatePoints {
        self.update_points
    }

    /// The sigma points of `state`, in the order `chi_0 = x`, `x + sqrt(c) L e_i`
    /// (i = 1..4), `x - sqrt(c) L e_i` (i = 1..4).
    pub fn sigma_points(&self, state: &GaussianState) -> Result<[StateVector; SIGMA_POINTS]> {
        let mut pts = [StateVector::zeros(); SIGMA_POINTS];
        self.points_into(state, "sigma points", &mut pts)?;
        Ok(pts)
    }

    /// Writes the sigma points of `state` (see [`SigmaPointKf::sigma_points`]) into `pts`
    /// (no copy of the set on return); `context` names the caller in an error.
    #[inline]
    pub(crate) fn points_into(
        &self,
        state: &GaussianState,
        context: &str,
        pts: &mut [StateVector; SIGMA_POINTS],
    ) -> Result<()> {
        let chol = cholesky(state.cov * self.weights.spread, context)
            .map_err(|e| self.contextual(e, context))?;
        let l = chol.l();
        pts[0] = state.mean;
        for i in 0..STATE_DIM {
            let col = l.column(i);
            pts[1 + i] = state.mean + col;
            pts[1 + STATE_DIM + i] = state.mean - col;
        }
        Ok(())
    }

    fn contextual(&self, e: Error, context: &str) -> Error {
        let context = format!("{}: {context}", self.name());
        match e {
            Error::NotPositiveDefinite { .. } => Error::NotPositiveDefinite { context },
            Error::NonFinite { .. } => Error::NonFinite { context },
            other => other,
        }
    }

    fn non_finite(&self, context: &str) -> Error {
        Error::NonFinite {
            context: format!("{}: {context}", self.name()),
        }
    }
}

impl Filter for SigmaPointKf {
    type Prediction = SigmaPrediction;

    fn name(&self) -> &'static str {
        match self.rule {
            SigmaRule::Unscented { .. } => "UKF",
            SigmaRule::Cubature => "CKF",
        }
    }

    #[inline]
    fn predict<Mo: MotionModel + ?Sized>(
        &self,
        state: &GaussianState,
        motion: &Mo,
        dt: f64,
    ) -> Result<SigmaPrediction> {
        let w = &self.weights;
        if motion.is_linear() && self.update_points == UpdatePoints::Redraw {
            // The unscented transform of a linear map is exact: skip the points.
            let cov = motion.predict_covariance(&state.mean, &state.cov, dt);
            let out = GaussianState {
                mean: motion.propagate(&state.mean, dt),
                cov: if motion.symmetric_prediction() {
                    cov
                } else {
                    symmetrise(&cov)
                },
            };
            if out.check_finite("").is_err() {
                return Err(self.non_finite("predict"));
            }
            return Ok(SigmaPrediction {
                state: out,
                propagated: None,
            });
        }
        let mut pts = [StateVector::zeros(); SIGMA_POINTS];
        self.points_into(
            state,
            "predict: sigma points of the prior covariance",
            &mut pts,
        )?;
        for p in pts.iter_mut() {
            *p = motion.propagate(p, dt);
        }
        // Weighted mean, then P- = sum Wc_i d_i d_i^T + Q as one product D_w D^T, with
        // the columns of D the deviations d_i = X_i - x- and D_w = D diag(Wc).
        let mut mean = StateVector::zeros();
        for (p, wm) in pts.iter().zip(&w.mean) {
            mean += p * *wm;
        }
        let mut d = SMatrix::<f64, 4, SIGMA_POINTS>::zeros();
        let mut dw = SMatrix::<f64, 4, SIGMA_POINTS>::zeros();
        for (i, (p, wc)) in pts.iter().zip(&w.cov).enumerate() {
            let di = p - mean;
            d.set_column(i, &di);
            dw.set_column(i, &(di * *wc));
        }
        let cov = mul_t(&dw, &d) + motion.process_noise(&state.mean, dt);
        let out = GaussianState {
            mean,
            cov: symmetrise(&cov),
        };
        if out.check_finite("").is_err() {
            return Err(self.non_finite("predict"));
        }
        Ok(SigmaPrediction {
            state: out,
            propagated: match self.update_points {
                UpdatePoints::Propagate => Some(pts),
                UpdatePoints::Redraw => None,
            },
        })
    }

    #[inline]
    fn update<H: MeasurementModel<M> + ?Sized, const M: usize>(
        &self,
        prediction: &SigmaPrediction,
        z: &SVector<f64, M>,
        model: &H,
    ) -> Result<Update<M>> {
        let mut redrawn = [StateVector::zeros(); SIGMA_POINTS];
        let pts = match &prediction.propagated {
            Some(pts) => pts,
            None => {
                self.points_into(
                    &prediction.state,
                    "update: sigma points of the predicted covariance",
                    &mut redrawn,
                )?;
                &redrawn
            }
        };
        let mut zs = [SVector::<f64, M>::zeros(); SIGMA_POINTS];
        for (zi, xi) in zs.iter_mut().zip(pts) {
            *zi = model.predict(xi);
        }
        self.update_from_points(&prediction.state, pts, &zs, z, model)
    }
}

impl SigmaPointKf {
    /// The update of [`Filter::update`] given the points `pts` of the predicted `state`
    /// and their predicted measurements `zs = h(pts)`, for a caller that already has them
    /// (the GS-CKF's nonlinearity measure evaluates the same points); the same arithmetic,
    /// so the same bits.
    #[inline]
    pub(crate) fn update_from_points<H: MeasurementModel<M> + ?Sized, const M: usize>(
        &self,
        state: &GaussianState,
        pts: &[StateVector; SIGMA_POINTS],
        zs: &[SVector<f64, M>; SIGMA_POINTS],
        z: &SVector<f64, M>,
        model: &H,
    ) -> Result<Update<M>> {
        let w = &self.weights;
        let x = &state.mean;
        let p = &state.cov;
        let z_bar = model.mean(zs, &w.mean);
        // S = sum Wc_i r_i r_i^T + R and Pxz = sum Wc_i d_i r_i^T as products with
        // D_w = [Wc_i d_i] and the residual matrix [r_i].
        let mut res = SMatrix::<f64, M, SIGMA_POINTS>::zeros();
        let mut dw = SMatrix::<f64, 4, SIGMA_POINTS>::zeros();
        let mut rw = SMatrix::<f64, M, SIGMA_POINTS>::zeros();
        for (i, ((zi, xi), wc)) in zs.iter().zip(pts).zip(&w.cov).enumerate() {
            let r = model.residual(zi, &z_bar);
            res.set_column(i, &r);
            rw.set_column(i, &(r * *wc));
            dw.set_column(i, &((xi - x) * *wc));
        }
        let s = symmetrise(&(mul_t(&rw, &res) + model.noise()));
        let pxz = mul_t(&dw, &res);
        let chol = cholesky(s, "update: innovation covariance S")
            .map_err(|e| self.contextual(e, "update: innovation covariance S"))?;
        let k = chol.solve(&pxz.transpose()).transpose();
        let nu = model.residual(z, &z_bar);
        let nis = nu.dot(&chol.solve(&nu));
        let mean = x + mul(&k, &nu);
        // K S K^T = K (S K^T) = K Pxz^T, since S K^T = Pxz^T.
        let cov: StateMatrix = symmetrise(&(p - mul_t(&k, &pxz)));
        let state = GaussianState { mean, cov };
        if state.check_finite("").is_err() || !nis.is_finite() || !all_finite(s.as_slice()) {
            return Err(self.non_finite("update"));
        }
        check_spd(&cov, "").map_err(|e| self.contextual(e, "update: posterior covariance"))?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filterpy_benchmark_weights() {
        // alpha 1, beta 2, kappa -1, n = 4: lambda = -1, c = 3.
        let w = SigmaWeights::new(SigmaRule::Unscented {
            alpha: 1.0,
            beta: 2.0,
            kappa: -1.0,
        })
        .unwrap();
        assert!((w.spread - 3.0).abs() < 1e-15);
        assert!((w.mean[0] + 1.0 / 3.0).abs() < 1e-15);
        assert!((w.cov[0] - 5.0 / 3.0).abs() < 1e-15);
        for i in 1..SIGMA_POINTS {
            assert!((w.mean[i] - 1.0 / 6.0).abs() < 1e-15);
            assert!((w.cov[i] - 1.0 / 6.0).abs() < 1e-15);
        }
        assert!((w.mean.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn cubature_weights() {
        let w = SigmaWeights::new(SigmaRule::Cubature).unwrap();
        assert_eq!(w.spread, 4.0);
        assert_eq!(w.mean[0], 0.0);
        assert_eq!(w.cov[0], 0.0);
        assert!(w.mean[1..].iter().all(|&x| x == 0.125));
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        assert!(SigmaPointKf::unscented(0.0, 2.0, 0.0).is_err());
        assert!(SigmaPointKf::unscented(1.0, 2.0, -4.0).is_err());
        assert!(SigmaPointKf::unscented(1.0, f64::NAN, 0.0).is_err());
    }

    #[test]
    fn sigma_points_reproduce_mean_and_covariance() {
        let f = SigmaPointKf::unscented(0.5, 2.0, 0.0).unwrap();
        let p = StateMatrix::new(
            4.0, 1.0, 0.5, 0.0, 1.0, 3.0, 0.2, 0.1, 0.5, 0.2, 2.0, 0.3, 0.0, 0.1, 0.3, 1.0,
        );
        let s = GaussianState::new(StateVector::new(1.0, 2.0, 3.0, 4.0), p);
        let pts = f.sigma_points(&s).unwrap();
        let w = f.weights();
        let m = pts
            .iter()
            .zip(&w.mean)
            .fold(StateVector::zeros(), |a, (x, w)| a + x * *w);
        assert!((m - s.mean).amax() < 1e-13);
        let mut c = StateMatrix::zeros();
        for (x, w) in pts.iter().zip(&w.cov) {
            c += (x - m) * (x - m).transpose() * *w;
        }
        assert!((c - p).amax() < 1e-13);
    }

    #[test]
    fn not_positive_definite_is_an_error_not_a_panic() {
        let f = SigmaPointKf::cubature();
        let mut p = StateMatrix::identity();
        p[(3, 3)] = -1.0;
        let s = GaussianState::new(StateVector::zeros(), p);
        match f.sigma_points(&s) {
            Err(Error::NotPositiveDefinite { context }) => assert!(context.starts_with("CKF")),
            other => panic!("{other:?}"),
        }
    }
}
