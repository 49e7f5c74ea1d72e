//! The GS-CKF's nonlinearity measure and its splits of a component (module documentation
//! of [`super`], steps 2, 3 and 6).

use nalgebra::SymmetricEigen;

use crate::error::{Error, Result};

use super::super::bearing::BearingModel;
use super::super::sigma::{SIGMA_POINTS, SigmaPointKf};
use super::super::state::{
    GaussianState, STATE_DIM, StateMatrix, StateVector, cholesky, symmetrise,
};
use super::points::{BatchPredict, wrap_all};
use crate::units;

/// The nonlinearity of a bearing over a Gaussian (module documentation, steps 2 and 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nonlinearity {
    /// Li's measure `nu` in [0, 1].
    pub measure: f64,
    /// The unit direction of nonlinearity `v`.
    pub direction: StateVector,
    /// Its squared Mahalanobis length `v^T P^-1 v`.
    pub direction_mahalanobis2: f64,
}

/// The nonlinearity measure of the bearing `model` over the Gaussian `state` and the
/// direction of nonlinearity (module documentation, steps 2 and 3), from the cubature
/// points of `ckf` (which must be [`SigmaPointKf::cubature`]).
///
/// With the points' factor `Lc = chol(n P)` (`X_{+/-i} = x +/- Lc e_i`) and weights
/// `1/(2n)`, `C_zx = Lc a` with `a_i = (r_{+i} - r_{-i}) / 2n`, so the explained variance is
/// `C_zx^T P^-1 C_zx = n |a|^2` with no further factorisation; likewise a direction
/// `v = Lc g` has `v^T P^-1 v = n |g|^2`.
pub fn nonlinearity(
    ckf: &SigmaPointKf,
    state: &GaussianState,
    model: &BearingModel,
) -> Result<Nonlinearity> {
    let mut pts = [StateVector::zeros(); SIGMA_POINTS];
    let mut zs = [0.0; SIGMA_POINTS];
    nonlinearity_with_points(ckf, state, model, &mut pts, &mut zs)
}

/// [`nonlinearity`], also giving the cubature points it drew and their bearings (in `pts`
/// and `zs`, overwritten), so that an unsplit component's update reuses them instead of
/// factorising and evaluating again.
///
/// Generic over the measurement: a line array's conical angle (a function of position
/// only, like the bearing) uses the same formulas, its differences of angles in `[0, pi]`
/// left unchanged by the wrap.
pub(super) fn nonlinearity_with_points<M: BatchPredict>(
    ckf: &SigmaPointKf,
    state: &GaussianState,
    model: &M,
    pts: &mut [StateVector; SIGMA_POINTS],
    zs: &mut [f64; SIGMA_POINTS],
) -> Result<Nonlinearity> {
    ckf.points_into(state, "sigma points", pts)?;
    let n = STATE_DIM as f64;
    let w = 1.0 / (2.0 * n);
    model.predict_many(pts, zs);
    let z0 = zs[0];
    // The wrapped differences from the central bearing, for the mean and again for the
    // second differences below.
    let mut dz: [f64; 2 * STATE_DIM] = std::array::from_fn(|i| zs[1 + i] - z0);
    wrap_all(&mut dz);
    let z_bar = units::wrap_pi(z0 + w * dz.iter().sum::<f64>());
    let mut r: [f64; 2 * STATE_DIM] = std::array::from_fn(|i| zs[1 + i] - z_bar);
    wrap_all(&mut r);
    let mut c_z = 0.0;
    let mut explained = 0.0;
    for i in 0..STATE_DIM {
        let (rp, rm) = (r[i], r[STATE_DIM + i]);
        c_z += w * (rp * rp + rm * rm);
        let a = w * (rp - rm);
        explained += n * a * a;
    }
    let measure = if c_z > 0.0 {
        (1.0 - explained / c_z).max(0.0).sqrt()
    } else {
        0.0
    };
    // M = sum_i c_i phi_i phi_i^T, c_i = d_i^2 / 2, is B B^T with the columns
    // b_i = sqrt(c_i) phi_i; its leading eigenvector is B u for the leading eigenvector u of
    // the small Gram matrix B^T B. For a bearing (a function of position only) at most the
    // two position axes of the lower factor have c_i > 0, and the 2 x 2 problem has a
    // closed form; more axes fall back to the 4 x 4 symmetric eigen-solver.
    let mut b = [StateVector::zeros(); STATE_DIM];
    let mut scale = [0.0; STATE_DIM]; // b_j = Lc e_{axis_j} * scale_j
    let mut nb = 0;
    for i in 0..STATE_DIM {
        let d = dz[i] + dz[STATE_DIM + i];
        let axis = pts[1 + i] - state.mean;
        let len = axis.norm();
        if d != 0.0 && len > 0.0 {
            scale[nb] = (0.5 * d * d).sqrt() / len;
            b[nb] = axis * scale[nb];
            nb += 1;
        }
    }
    // The direction as coefficients on the b_j, when it is a combination of them.
    let coef: Option<[f64; 2]> = match nb {
        1 => Some([1.0, 0.0]),
        2 => {
            let (g11, g12, g22) = (b[0].dot(&b[0]), b[0].dot(&b[1]), b[1].dot(&b[1]));
            let half = 0.5 * (g11 - g22);
            // (Plain square roots, not `hypot`: these are O(1e-4) numbers, far from
            // overflow, and `hypot` cost several per cent of a step.)
            let lambda = 0.5 * (g11 + g22) + (half * half + g12 * g12).sqrt();
            // Two expressions of the same eigenvector; the longer is the better conditioned.
            let u1 = [lambda - g22, g12];
            let u2 = [g12, lambda - g11];
            Some(
                if u1[0] * u1[0] + u1[1] * u1[1] >= u2[0] * u2[0] + u2[1] * u2[1] {
                    u1
                } else {
                    u2
                },
            )
        }
        _ => None,
    };
    let (direction, m2) = match coef {
        Some(c) => {
            let v = b[0] * c[0] + b[1] * c[1];
            let len = v.norm();
            if !(len > 0.0 && len.is_finite()) {
                return Err(Error::NonFinite {
                    context: "GS-CKF: direction of nonlinearity".to_string(),
                });
            }
            // v / |v| = Lc g with g_{axis_j} = c_j scale_j / |v|.
            let mut g2 = 0.0;
            for j in 0..nb {
                let g = c[j] * scale[j] / len;
                g2 += g * g;
            }
            (v / len, n * g2)
        }
        None => {
            let dir = if nb == 0 {
                StateVector::new(1.0, 0.0, 0.0, 0.0)
            } else {
                let mut m = StateMatrix::zeros();
                for bi in &b[..nb] {
                    m += bi * bi.transpose();
                }
                leading_eigenvector(&m, "GS-CKF: direction of nonlinearity")?
            };
            let chol = cholesky(state.cov, "GS-CKF: predicted covariance")?;
            (dir, dir.dot(&chol.solve(&dir)))
        }
    };
    if !(measure.is_finite() && m2.is_finite() && direction.iter().all(|v| v.is_finite())) {
        return Err(Error::NonFinite {
            context: "GS-CKF nonlinearity measure".to_string(),
        });
    }
    Ok(Nonlinearity {
        measure,
        direction,
        direction_mahalanobis2: m2,
    })
}

/// The unit eigenvector of the largest eigenvalue of the symmetric `m` (first in order on
/// ties), and the eigenvalue.
pub(super) fn leading_eigen(m: &StateMatrix, context: &str) -> Result<(f64, StateVector)> {
    let eig = SymmetricEigen::try_new(symmetrise(m), f64::EPSILON, 10_000).ok_or_else(|| {
        Error::NonFinite {
            context: format!("{context}: eigen-decomposition did not converge"),
        }
    })?;
    let mut best = 0;
    for i in 1..STATE_DIM {
        if eig.eigenvalues[i] > eig.eigenvalues[best] {
            best = i;
        }
    }
    let v: StateVector = eig.eigenvectors.column(best).into_owned();
    Ok((eig.eigenvalues[best], v))
}

pub(super) fn leading_eigenvector(m: &StateMatrix, context: &str) -> Result<StateVector> {
    leading_eigen(m, context).map(|(_, v)| v)
}

/// The weights of the three-way split: the central component and the two displaced ones.
pub(super) const SPLIT_WEIGHTS: [f64; 3] = [2.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0];

/// The three-component split of `state` along `dir` with displacement `eta` (module
/// documentation, step 3): `(weights, states)` with weights `2/3, 1/6, 1/6`.
pub fn split_three(
    state: &GaussianState,
    dir: &StateVector,
    eta: f64,
) -> Result<([f64; 3], [GaussianState; 3])> {
    let chol = cholesky(state.cov, "GS-CKF split: covariance")?;
    split_three_with(state, dir, dir.dot(&chol.solve(dir)), eta)
}

/// [`split_three`] given the direction's squared Mahalanobis length `m2 = dir^T P^-1 dir`.
pub(super) fn split_three_with(
    state: &GaussianState,
    dir: &StateVector,
    m2: f64,
    eta: f64,
) -> Result<([f64; 3], [GaussianState; 3])> {
    if !(m2 > 0.0 && m2.is_finite()) {
        return Err(Error::NonFinite {
            context: "GS-CKF split: direction has no Mahalanobis length".to_string(),
        });
    }
    let vn = dir / m2.sqrt();
    let cov = symmetrise(&(state.cov - vn * vn.transpose() * (eta * eta)));
    let off = vn * (3f64.sqrt() * eta);
    Ok((
        SPLIT_WEIGHTS,
        [
            GaussianState::new(state.mean, cov),
            GaussianState::new(state.mean + off, cov),
            GaussianState::new(state.mean - off, cov),
        ],
    ))
}

/// The two-component split of `state` along the leading eigenvector of its covariance
/// (module documentation, step 6): two states, each to carry half the weight.
pub fn split_two(state: &GaussianState) -> Result<[GaussianState; 2]> {
    let (lambda, u) = leading_eigen(&state.cov, "GS-CKF replacement split")?;
    if !(lambda > 0.0 && lambda.is_finite()) {
        return Err(Error::NotPositiveDefinite {
            context: "GS-CKF replacement split: covariance".to_string(),
        });
    }
    let off = u * (0.5 * lambda.sqrt());
    let cov = symmetrise(&(state.cov - u * u.transpose() * (0.25 * lambda)));
    Ok([
        GaussianState::new(state.mean + off, cov),
        GaussianState::new(state.mean - off, cov),
    ])
}
