//! Gaussian-mixture arithmetic shared by the filter banks and Gaussian-sum filters: weights
//! kept as logarithms and normalised in log space, the moment-matched (MMSE) merge of a
//! mixture into one Gaussian, and the moment-matched innovation of a mixture's update.
//!
//! A mixture `p(x) = sum_i w_i N(x; m_i, P_i)` with `sum_i w_i = 1` has mean and covariance
//! (Bar-Shalom, Li & Kirubarajan 2001, sec. 1.4.16; Alspach & Sorenson 1972)
//!
//! ```text
//! m = sum_i w_i m_i,      P = sum_i w_i (P_i + (m_i - m)(m_i - m)^T)
//! ```
//!
//! the Gaussian with the same first two moments (the merge that minimises the
//! Kullback-Leibler divergence from the mixture; Runnalls 2007), and `m` is the mixture's
//! minimum-mean-square-error estimate.
//!
//! Weights are multiplied by likelihoods that can underflow (`exp(-1000)` after a few
//! bad bearings), so they are carried as `ln w_i` and normalised by the log-sum-exp
//! `ln w_i - (a + ln sum_j exp(ln w_j - a))`, `a = max_j ln w_j`, which is exact for the
//! largest weight and never underflows it.

use nalgebra::Vector1;

use crate::error::{Error, Result};

use super::filter::Innovation;
use super::state::{GaussianState, StateMatrix, StateVector, all_finite, check_spd, symmetrise};

/// `ln N(nu; 0, S)` for a scalar innovation: `-(nu^2 / S + ln(2 pi S)) / 2`; the measurement
/// likelihood of a component's update (its innovation density, with the wrapped residual
/// `nu`). `-inf` for `S <= 0` or non-finite input.
#[inline]
pub fn log_likelihood(innovation: &Innovation<1>) -> f64 {
    let s = innovation.cov[(0, 0)];
    let nu = innovation.value[0];
    if !(s > 0.0 && s.is_finite() && nu.is_finite()) {
        return f64::NEG_INFINITY;
    }
    -0.5 * (nu * nu / s + (2.0 * std::f64::consts::PI * s).ln())
}

/// Normalises log-weights in place so that `sum_i exp(ln w_i) = 1` (log-sum-exp about the
/// largest). `Err(NonFinite)` when no weight is finite (every component has zero
/// likelihood) or a weight is NaN. A single weight becomes exactly `0` (`w = 1`).
pub fn normalise_log_weights(log_w: &mut [f64]) -> Result<()> {
    let a = log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !a.is_finite() || log_w.iter().any(|l| l.is_nan()) {
        return Err(Error::NonFinite {
            context: "mixture weights: no component has a finite likelihood".to_string(),
        });
    }
    let s: f64 = log_w.iter().map(|l| (l - a).exp()).sum();
    let c = a + s.ln();
    for l in log_w.iter_mut() {
        *l -= c;
    }
    Ok(())
}

/// The weights `w_i = exp(ln w_i)` of normalised log-weights.
pub fn weights_of(log_w: &[f64]) -> Vec<f64> {
    log_w.iter().map(|l| l.exp()).collect()
}

/// [`weights_of`] into `out` (cleared first), reusing its allocation.
pub fn weights_into(log_w: &[f64], out: &mut Vec<f64>) {
    out.clear();
    out.extend(log_w.iter().map(|l| l.exp()));
}

/// The moment-matched Gaussian of the mixture `sum_i w_i N(m_i, P_i)`, given normalised
/// weights (summing to one, see the module documentation). A single component is returned
/// as it is (bit for bit). `Err(Invalid)` for an empty mixture or mismatched lengths; the
/// result is checked finite and positive definite.
pub fn merge(weights: &[f64], states: &[GaussianState]) -> Result<GaussianState> {
    if weights.len() != states.len() || states.is_empty() {
        return Err(Error::invalid(
            "mixture merge",
            "components",
            format!(
                "need as many weights as components, at least one (got {} and {})",
                weights.len(),
                states.len()
            ),
        ));
    }
    if states.len() == 1 {
        return Ok(states[0]);
    }
    let mut mean = StateVector::zeros();
    for (w, s) in weights.iter().zip(states) {
        mean += s.mean * *w;
    }
    let mut cov = StateMatrix::zeros();
    for (w, s) in weights.iter().zip(states) {
        let d = s.mean - mean;
        cov += (s.cov + d * d.transpose()) * *w;
    }
    let out = GaussianState {
        mean,
        cov: symmetrise(&cov),
    };
    if !(all_finite(out.mean.as_slice()) && all_finite(out.cov.as_slice())) {
        return Err(Error::NonFinite {
            context: "mixture merge".to_string(),
        });
    }
    check_spd(&out.cov, "mixture merge: covariance")?;
    Ok(out)
}

/// The moment-matched innovation of a mixture's update: with prior (predictive) weights
/// `w_i` (normalised) and component innovations `nu_i = wrap(z - z_hat_i)`, covariances
/// `S_i`, the predictive density of the measurement `sum_i w_i N(z; z_hat_i, S_i)` has
///
/// ```text
/// nu = sum_i w_i nu_i,       S = sum_i w_i (S_i + (nu_i - nu)^2),      NIS = nu^2 / S
/// ```
///
/// (the mean bearing is taken about the measurement itself, `z_bar = z - nu`, so the
/// residuals `nu_i`, already wrapped to (-pi, pi], never straddle the cut). A single
/// component's innovation is returned as it is.
pub fn mixture_innovation(weights: &[f64], innovations: &[Innovation<1>]) -> Innovation<1> {
    if innovations.len() == 1 {
        return innovations[0];
    }
    let nu: f64 = weights
        .iter()
        .zip(innovations)
        .map(|(w, i)| w * i.value[0])
        .sum();
    let s: f64 = weights
        .iter()
        .zip(innovations)
        .map(|(w, i)| {
            let d = i.value[0] - nu;
            w * (i.cov[(0, 0)] + d * d)
        })
        .sum();
    Innovation {
        value: Vector1::new(nu),
        cov: nalgebra::Matrix1::new(s),
        nis: nu * nu / s,
    }
}

/// The extras a mixture reports: its component count and its largest weight, from the
/// components' log-weights.
pub fn mixture_extras(log_w: &[f64]) -> super::tracker::TrackerExtras {
    super::tracker::TrackerExtras {
        components: Some(log_w.len()),
        max_weight: Some(
            log_w
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max)
                .exp(),
        ),
        ..super::tracker::TrackerExtras::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn st(m: [f64; 4], d: f64) -> GaussianState {
        GaussianState::new(StateVector::from(m), StateMatrix::identity() * d)
    }

    /// Two components on the x axis at -1 and +3 with weights 3/4 and 1/4 and covariances
    /// I and 2 I: mean 0, covariance diag(3/4 + 2/4 + 3/4 * 1 + 1/4 * 9, ...) in closed form.
    #[test]
    fn merge_matches_closed_form() {
        let a = st([-1.0, 0.0, 0.0, 0.0], 1.0);
        let b = st([3.0, 0.0, 0.0, 0.0], 2.0);
        let m = merge(&[0.75, 0.25], &[a, b]).unwrap();
        assert!(m.mean.amax() < 1e-15);
        // xx: 0.75 (1 + 1) + 0.25 (2 + 9) = 1.5 + 2.75 = 4.25; other diagonals 0.75 + 0.5.
        let want = StateMatrix::from_diagonal(&StateVector::new(4.25, 1.25, 1.25, 1.25));
        assert!((m.cov - want).amax() < 1e-14, "{}", m.cov);
    }

    #[test]
    fn single_component_is_returned_unchanged() {
        let a = st([1.0, 2.0, 3.0, 4.0], 0.3);
        assert_eq!(merge(&[1.0], &[a]).unwrap(), a);
        assert!(merge(&[], &[]).is_err());
        assert!(merge(&[0.5], &[a, a]).is_err());
    }

    #[test]
    fn log_weights_normalise_without_underflow() {
        let mut l = vec![-2000.0, -2000.0 + 2f64.ln(), f64::NEG_INFINITY];
        normalise_log_weights(&mut l).unwrap();
        let w = weights_of(&l);
        // ln w near -2000 carries an absolute rounding of ~ulp(2000) = 2.3e-13.
        assert!((w[0] - 1.0 / 3.0).abs() < 1e-12 && (w[1] - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(w[2], 0.0);
        let mut one = vec![-5.0];
        normalise_log_weights(&mut one).unwrap();
        assert_eq!(one[0], 0.0);
        let mut none = vec![f64::NEG_INFINITY; 2];
        assert!(normalise_log_weights(&mut none).is_err());
    }

    #[test]
    fn likelihood_is_the_gaussian_density() {
        let i = Innovation {
            value: Vector1::new(0.3),
            cov: nalgebra::Matrix1::new(0.04),
            nis: 2.25,
        };
        let want = (-0.5 * 0.09 / 0.04f64).exp() / (2.0 * std::f64::consts::PI * 0.04).sqrt();
        assert!((log_likelihood(&i).exp() - want).abs() < 1e-14);
    }

    #[test]
    fn mixture_innovation_moments() {
        let mk = |nu: f64, s: f64| Innovation {
            value: Vector1::new(nu),
            cov: nalgebra::Matrix1::new(s),
            nis: nu * nu / s,
        };
        let i = mixture_innovation(&[0.5, 0.5], &[mk(0.1, 0.01), mk(-0.1, 0.03)]);
        assert!(i.value[0].abs() < 1e-17);
        assert!((i.cov[(0, 0)] - (0.02 + 0.01)).abs() < 1e-15);
    }
}
