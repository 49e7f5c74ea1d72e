//! The Gaussian target state and the small numerical helpers every filter shares.

use nalgebra::{SMatrix, Vector2};

use crate::error::{Error, Result};

/// Number of state components: `[x, y, vx, vy]`.
pub const STATE_DIM: usize = 4;

/// A target state vector `[x, y, vx, vy]`: position in metres (x east, y north) and
/// velocity in metres per second, absolute (not relative to any sensor).
pub type StateVector = nalgebra::Vector4<f64>;

/// A 4 x 4 matrix on the state space (covariance, information, transition), rows and
/// columns in the state order `[x, y, vx, vy]`.
pub type StateMatrix = nalgebra::Matrix4<f64>;

/// A Gaussian belief about the target: mean and covariance, in the state order
/// `[x, y, vx, vy]` (m, m, m/s, m/s).
///
/// A plain value (`Copy`): filter steps take one and return a new one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussianState {
    /// Mean `[x, y, vx, vy]`.
    pub mean: StateVector,
    /// Covariance (symmetric positive definite for every state a filter returns).
    pub cov: StateMatrix,
}

impl GaussianState {
    /// Builds a state from its mean and covariance (no checks; see
    /// [`GaussianState::validated`]).
    pub fn new(mean: StateVector, cov: StateMatrix) -> Self {
        GaussianState { mean, cov }
    }

    /// Builds a state and checks it: every entry finite and the covariance symmetric (to a
    /// relative 1e-9 of its diagonal scale) positive definite. `context` names the caller
    /// in the error.
    pub fn validated(mean: StateVector, cov: StateMatrix, context: &str) -> Result<Self> {
        let s = GaussianState { mean, cov };
        s.check_finite(context)?;
        let scale = (0..STATE_DIM)
            .map(|i| cov[(i, i)].abs())
            .fold(0.0, f64::max);
        if (cov - cov.transpose()).amax() > 1e-9 * scale {
            return Err(Error::Invalid {
                source_name: context.to_string(),
                field: "covariance".to_string(),
                message: "must be symmetric".to_string(),
            });
        }
        cholesky(cov, context)?;
        Ok(s)
    }

    /// Position `[x, y]`, m.
    pub fn position(&self) -> Vector2<f64> {
        Vector2::new(self.mean[0], self.mean[1])
    }

    /// Velocity `[vx, vy]`, m/s.
    pub fn velocity(&self) -> Vector2<f64> {
        Vector2::new(self.mean[2], self.mean[3])
    }

    /// `Err(NonFinite)` unless every entry of the mean and covariance is finite.
    #[inline]
    pub fn check_finite(&self, context: &str) -> Result<()> {
        if all_finite(self.mean.as_slice()) && all_finite(self.cov.as_slice()) {
            Ok(())
        } else {
            Err(Error::NonFinite {
                context: context.to_string(),
            })
        }
    }
}

impl AsRef<GaussianState> for GaussianState {
    fn as_ref(&self) -> &GaussianState {
        self
    }
}

/// `(A + A^T) / 2`: removes the rounding asymmetry a covariance update leaves behind.
#[inline]
pub fn symmetrise<const N: usize>(a: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    (a + a.transpose()) * 0.5
}

/// `A B` for small fixed-size matrices, as plain loops the compiler unrolls (nalgebra's
/// general product is not inlined for these sizes and costs several times more).
#[inline(always)]
pub(crate) fn mul<const R: usize, const K: usize, const C: usize>(
    a: &SMatrix<f64, R, K>,
    b: &SMatrix<f64, K, C>,
) -> SMatrix<f64, R, C> {
    let mut out = SMatrix::<f64, R, C>::zeros();
    for j in 0..C {
        for k in 0..K {
            let bkj = b[(k, j)];
            for i in 0..R {
                out[(i, j)] += a[(i, k)] * bkj;
            }
        }
    }
    out
}

/// `A B^T` for small fixed-size matrices (see [`mul`]).
#[inline(always)]
pub(crate) fn mul_t<const R: usize, const K: usize, const C: usize>(
    a: &SMatrix<f64, R, K>,
    b: &SMatrix<f64, C, K>,
) -> SMatrix<f64, R, C> {
    let mut out = SMatrix::<f64, R, C>::zeros();
    for j in 0..C {
        for k in 0..K {
            let bjk = b[(j, k)];
            for i in 0..R {
                out[(i, j)] += a[(i, k)] * bjk;
            }
        }
    }
    out
}

/// True if every value is finite.
#[inline]
pub(crate) fn all_finite(v: &[f64]) -> bool {
    // x * 0 is 0 for finite x and NaN for an infinity or a NaN, so the sum is (+/-) 0
    // exactly when every value is finite. Branch-free; in the EKF benchmark it measured
    // faster than `all(is_finite)` and than bitwise variants (the check mostly waits for
    // the values it checks).
    v.iter().map(|x| x * 0.0).sum::<f64>() == 0.0
}

/// The lower Cholesky factor `L` of a symmetric positive definite matrix, `A = L L^T`
/// (only the lower triangle of `A` is read), with solves. A small fixed-size
/// implementation (Cholesky–Banachiewicz order), which the compiler unrolls for the 1 x 1
/// and 4 x 4 matrices of the filters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chol<const N: usize> {
    l: SMatrix<f64, N, N>,
    /// `1 / L_jj`, so that the solves multiply instead of divide.
    inv_diag: [f64; N],
}

impl<const N: usize> Chol<N> {
    /// `None` unless every pivot is positive (NaN pivots fail too).
    #[inline]
    pub fn new(a: &SMatrix<f64, N, N>) -> Option<Self> {
        let mut l = SMatrix::<f64, N, N>::zeros();
        let mut inv_diag = [0.0; N];
        for j in 0..N {
            let mut d = a[(j, j)];
            for k in 0..j {
                d -= l[(j, k)] * l[(j, k)];
            }
            if !(d > 0.0 && d.is_finite()) {
                return None;
            }
            let djj = d.sqrt();
            let inv = 1.0 / djj;
            l[(j, j)] = djj;
            inv_diag[j] = inv;
            for i in j + 1..N {
                let mut s = a[(i, j)];
                for k in 0..j {
                    s -= l[(i, k)] * l[(j, k)];
                }
                l[(i, j)] = s * inv;
            }
        }
        Some(Chol { l, inv_diag })
    }

    /// The factor `L`.
    #[inline]
    pub fn l(&self) -> &SMatrix<f64, N, N> {
        &self.l
    }

    /// `A^-1 B` by forward and back substitution.
    ///
    /// The columns of `B` are solved side by side (the column index innermost, on a
    /// row-major copy, so that a multi-column solve vectorises across the columns); each
    /// column sees exactly the operations of its own substitution, in the same order, so
    /// the result is the same bits as solving the columns one at a time.
    #[inline]
    pub fn solve<const C: usize>(&self, b: &SMatrix<f64, N, C>) -> SMatrix<f64, N, C> {
        let l = &self.l;
        let mut x: [[f64; C]; N] = std::array::from_fn(|i| std::array::from_fn(|c| b[(i, c)]));
        // L y = b
        for i in 0..N {
            for k in 0..i {
                let lik = l[(i, k)];
                let xk = x[k];
                for c in 0..C {
                    x[i][c] -= lik * xk[c];
                }
            }
            for v in x[i].iter_mut() {
                *v *= self.inv_diag[i];
            }
        }
        // L^T x = y
        for i in (0..N).rev() {
            for k in i + 1..N {
                let lki = l[(k, i)];
                let xk = x[k];
                for c in 0..C {
                    x[i][c] -= lki * xk[c];
                }
            }
            for v in x[i].iter_mut() {
                *v *= self.inv_diag[i];
            }
        }
        SMatrix::<f64, N, C>::from_fn(|i, c| x[i][c])
    }

    /// `A^-1`.
    #[inline]
    pub fn inverse(&self) -> SMatrix<f64, N, N> {
        self.solve(&SMatrix::<f64, N, N>::identity())
    }
}

/// True if the symmetric matrix `a` (lower triangle read) is positive definite with finite
/// entries: the pivots `d_j` of its `L D L^T` factorisation are all positive. This is the
/// Cholesky test without the square roots (Golub & Van Loan, *Matrix Computations*, 4th
/// ed., sec. 4.1.2), used to check every covariance a filter returns.
#[inline]
pub fn is_spd<const N: usize>(a: &SMatrix<f64, N, N>) -> bool {
    // w[(i, j)] = L_ij d_j for i > j; d[j] the pivots.
    let mut w = SMatrix::<f64, N, N>::zeros();
    let mut d = [0.0; N];
    let mut dinv = [0.0; N];
    for j in 0..N {
        let mut dj = a[(j, j)];
        for k in 0..j {
            dj -= w[(j, k)] * w[(j, k)] * dinv[k];
        }
        if !(dj > 0.0 && dj.is_finite()) {
            return false;
        }
        d[j] = dj;
        dinv[j] = 1.0 / dj;
        for i in j + 1..N {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= w[(i, k)] * w[(j, k)] * dinv[k];
            }
            w[(i, j)] = s;
        }
    }
    d.iter().all(|x| x.is_finite())
}

/// `Ok` if `a` is symmetric positive definite and finite ([`is_spd`]), else
/// `Err(NotPositiveDefinite)` or `Err(NonFinite)` naming `context`.
#[inline]
pub fn check_spd<const N: usize>(a: &SMatrix<f64, N, N>, context: &str) -> Result<()> {
    if is_spd(a) {
        Ok(())
    } else if all_finite(a.as_slice()) {
        Err(Error::NotPositiveDefinite {
            context: context.to_string(),
        })
    } else {
        Err(Error::NonFinite {
            context: context.to_string(),
        })
    }
}

/// Lower Cholesky factorisation `A = L L^T` of a symmetric matrix (only the lower triangle
/// is read), or `Err(NotPositiveDefinite)` naming `context`; non-finite input gives
/// `Err(NonFinite)`.
#[inline]
pub fn cholesky<const N: usize>(a: SMatrix<f64, N, N>, context: &str) -> Result<Chol<N>> {
    Chol::new(&a).ok_or_else(|| {
        if all_finite(a.as_slice()) {
            Error::NotPositiveDefinite {
                context: context.to_string(),
            }
        } else {
            Error::NonFinite {
                context: context.to_string(),
            }
        }
    })
}

/// Inverse of a symmetric positive definite matrix through its Cholesky factor.
pub fn spd_inverse<const N: usize>(
    a: &SMatrix<f64, N, N>,
    context: &str,
) -> Result<SMatrix<f64, N, N>> {
    let inv = symmetrise(&cholesky(*a, context)?.inverse());
    if all_finite(inv.as_slice()) {
        Ok(inv)
    } else {
        Err(Error::NonFinite {
            context: context.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validated_rejects_bad_covariances() {
        let m = StateVector::zeros();
        assert!(GaussianState::validated(m, StateMatrix::identity(), "t").is_ok());
        let mut c = StateMatrix::identity();
        c[(0, 0)] = -1.0;
        assert!(matches!(
            GaussianState::validated(m, c, "t"),
            Err(Error::NotPositiveDefinite { .. })
        ));
        let mut c = StateMatrix::identity();
        c[(0, 1)] = 0.5;
        assert!(matches!(
            GaussianState::validated(m, c, "t"),
            Err(Error::Invalid { .. })
        ));
        let mut c = StateMatrix::identity();
        c[(2, 2)] = f64::NAN;
        assert!(matches!(
            GaussianState::validated(m, c, "t"),
            Err(Error::NonFinite { .. })
        ));
    }

    #[test]
    fn spd_inverse_inverts() {
        let a = StateMatrix::new(
            4.0, 1.0, 0.5, 0.0, 1.0, 3.0, 0.2, 0.1, 0.5, 0.2, 2.0, 0.3, 0.0, 0.1, 0.3, 1.0,
        );
        let inv = spd_inverse(&a, "t").unwrap();
        assert!((a * inv - StateMatrix::identity()).amax() < 1e-14);
    }

    #[test]
    fn small_products_match_nalgebra() {
        let a = StateMatrix::from_fn(|i, j| (i * 4 + j) as f64 - 3.5);
        let b = nalgebra::SMatrix::<f64, 4, 2>::from_fn(|i, j| (i as f64) * 0.5 - j as f64);
        assert_eq!(mul(&a, &b), a * b);
        assert_eq!(mul_t(&a, &a), a * a.transpose());
    }

    #[test]
    fn cholesky_matches_nalgebra_and_solves() {
        let a = StateMatrix::new(
            4.0, 1.0, 0.5, 0.0, 1.0, 3.0, 0.2, 0.1, 0.5, 0.2, 2.0, 0.3, 0.0, 0.1, 0.3, 1.0,
        );
        let ours = Chol::new(&a).unwrap();
        let theirs = nalgebra::Cholesky::new(a).unwrap();
        assert!((ours.l() - theirs.l()).amax() < 1e-15);
        let b = nalgebra::SMatrix::<f64, 4, 2>::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0);
        assert!((a * ours.solve(&b) - b).amax() < 1e-14);
        assert!(Chol::new(&(-a)).is_none());
        let mut n = a;
        n[(2, 2)] = f64::NAN;
        assert!(Chol::new(&n).is_none());
        assert!(matches!(cholesky(n, "t"), Err(Error::NonFinite { .. })));
        assert!(matches!(
            cholesky(-a, "t"),
            Err(Error::NotPositiveDefinite { .. })
        ));
        assert!(is_spd(&a) && !is_spd(&(-a)) && !is_spd(&n));
        let mut near = StateMatrix::identity();
        near[(0, 1)] = 1.0 + 1e-12;
        near[(1, 0)] = near[(0, 1)];
        assert!(!is_spd(&near));
        assert!(nalgebra::Cholesky::new(near).is_none());
    }
}
