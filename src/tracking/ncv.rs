//! The nearly-constant-velocity (continuous white-noise acceleration) motion model.

use crate::error::{Error, Result};

use super::models::MotionModel;
use super::state::{StateMatrix, StateVector};

/// Nearly-constant-velocity motion driven by continuous white acceleration noise of power
/// spectral density `q` (m^2/s^3) on each axis independently.
///
/// Over a step `T`, per axis with state `(p, v)` (Bar-Shalom, Li & Kirubarajan, *Estimation
/// with Applications to Tracking and Navigation*, 2001, sec. 6.2.2):
///
/// ```text
/// F = [[1, T], [0, 1]],      Q = q [[T^3/3, T^2/2], [T^2/2, T]]
/// ```
///
/// In the state order `[x, y, vx, vy]` this is `F = [[I, T I], [0, I]]` and `Q` has the
/// blocks `q T^3/3 I`, `q T^2/2 I`, `q T I`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearlyConstantVelocity {
    /// Acceleration noise power spectral density, m^2/s^3 (0 for a deterministic target).
    pub q: f64,
}

impl NearlyConstantVelocity {
    /// A model with noise density `q` (m^2/s^3); `Err(Invalid)` unless finite and `>= 0`.
    pub fn new(q: f64) -> Result<Self> {
        if !(q.is_finite() && q >= 0.0) {
            return Err(Error::invalid(
                "NearlyConstantVelocity",
                "q",
                format!("must be a finite noise density >= 0 m^2/s^3 (got {q})"),
            ));
        }
        Ok(NearlyConstantVelocity { q })
    }

    /// The transition matrix `F(T)`.
    pub fn transition(dt: f64) -> StateMatrix {
        let mut f = StateMatrix::identity();
        f[(0, 2)] = dt;
        f[(1, 3)] = dt;
        f
    }

    /// The process-noise covariance `Q(T)`.
    pub fn noise(&self, dt: f64) -> StateMatrix {
        let a = self.q * dt * dt * dt / 3.0;
        let b = self.q * dt * dt / 2.0;
        let c = self.q * dt;
        StateMatrix::new(
            a, 0.0, b, 0.0, //
            0.0, a, 0.0, b, //
            b, 0.0, c, 0.0, //
            0.0, b, 0.0, c,
        )
    }
}

impl MotionModel for NearlyConstantVelocity {
    fn propagate(&self, x: &StateVector, dt: f64) -> StateVector {
        StateVector::new(x[0] + dt * x[2], x[1] + dt * x[3], x[2], x[3])
    }

    fn jacobian(&self, _x: &StateVector, dt: f64) -> StateMatrix {
        Self::transition(dt)
    }

    fn process_noise(&self, _x: &StateVector, dt: f64) -> StateMatrix {
        self.noise(dt)
    }

    /// `F P F^T + Q` in closed form: with blocks `P = [[A, B], [B^T, C]]`,
    /// `F P F^T = [[A + T(B + B^T) + T^2 C, B + T C], [B^T + T C, C]]`.
    fn predict_covariance(&self, _x: &StateVector, p: &StateMatrix, dt: f64) -> StateMatrix {
        let mut out = *p;
        // Rows: position rows gain T times the velocity rows (F P).
        for j in 0..4 {
            out[(0, j)] += dt * p[(2, j)];
            out[(1, j)] += dt * p[(3, j)];
        }
        // Columns: (F P) F^T.
        let fp = out;
        for i in 0..4 {
            out[(i, 0)] += dt * fp[(i, 2)];
            out[(i, 1)] += dt * fp[(i, 3)];
        }
        out + self.noise(dt)
    }

    fn is_linear(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_covariance_prediction_matches_f_p_ft_plus_q() {
        let m = NearlyConstantVelocity::new(9e-6).unwrap();
        let a = StateMatrix::new(
            4.0, 1.0, 0.5, 0.0, 1.0, 3.0, 0.2, 0.1, 0.5, 0.2, 2.0, 0.3, 0.0, 0.1, 0.3, 1.0,
        );
        let x = StateVector::zeros();
        let f = NearlyConstantVelocity::transition(60.0);
        let direct = f * a * f.transpose() + m.noise(60.0);
        let fast = m.predict_covariance(&x, &a, 60.0);
        assert!((direct - fast).amax() < 1e-12 * direct.amax());
    }

    #[test]
    fn rejects_negative_q() {
        assert!(NearlyConstantVelocity::new(-1.0).is_err());
        assert!(NearlyConstantVelocity::new(f64::NAN).is_err());
    }
}
