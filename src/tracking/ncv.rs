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
    #[inline]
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
    #[inline]
    fn predict_covariance(&self, _x: &StateVector, p: &StateMatrix, dt: f64) -> StateMatrix {
        // F P F^T + Q written out for F = [I, dt I; 0, I] on the upper triangle and mirrored:
        // the result is exactly symmetric (each entry computed once), 10 entries instead of
        // 16 and no separate symmetrisation. With position indices (0, 1), velocity (2, 3):
        // [F P F^T]_ij = P_ij + dt (P_(i+2)j [i<2] + P_i(j+2) [j<2]) + dt^2 P_(i+2)(j+2) [i,j<2].
        let q3 = self.q * dt * dt * dt / 3.0;
        let q2 = self.q * dt * dt / 2.0;
        let q1 = self.q * dt;
        let g = |i: usize, j: usize| p[(i, j)];
        let mut out = StateMatrix::zeros();
        // Position-position block.
        for i in 0..2 {
            for j in i..2 {
                let v = g(i, j)
                    + dt * (g(i + 2, j) + g(i, j + 2))
                    + dt * dt * g(i + 2, j + 2)
                    + if i == j { q3 } else { 0.0 };
                out[(i, j)] = v;
                out[(j, i)] = v;
            }
        }
        // Position-velocity block.
        for i in 0..2 {
            for j in 2..4 {
                let v = g(i, j) + dt * g(i + 2, j) + if j == i + 2 { q2 } else { 0.0 };
                out[(i, j)] = v;
                out[(j, i)] = v;
            }
        }
        // Velocity-velocity block.
        for i in 2..4 {
            for j in i..4 {
                let v = g(i, j) + if i == j { q1 } else { 0.0 };
                out[(i, j)] = v;
                out[(j, i)] = v;
            }
        }
        out
    }

    fn is_linear(&self) -> bool {
        true
    }

    fn symmetric_prediction(&self) -> bool {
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
