//! The Gaussian-sum cubature Kalman filter with component splitting (GS-CKF) of Leong,
//! Arulampalam, Lamahewa & Abhayapala ("Gaussian-sum cubature Kalman filter with improved
//! robustness for bearings-only tracking", IEEE Signal Processing Letters 21(5), 513-517,
//! 2014).
//!
//! The letter itself was not available to us; the definitions below are those of the
//! authors' public MATLAB code for the letter (its `GSCKF`, `rp_filter_initialization`,
//! `nonlinearity_degree`, `dir_nonlinearity`, `gaussian_split3`, `gaussian_split` and
//! `check_components` functions), restated here as equations; where we depart from them it
//! is said.
//!
//! # Initiation
//!
//! `N = 5` range-parameterised components ([`super::bank`]'s geometric convention) over
//! `[r0 - 3 s_r, r0 + 3 s_r]`, the lower end replaced by `0.1 r0` when it is not positive
//! (here: floored at `0.1 r0`, which differs only when `0 < r0 - 3 s_r < 0.1 r0`), with
//! equal weights. The authors' demonstration centres the span on the *true* initial range;
//! a tracker knows only the prior's `r0`, which we use.
//!
//! # A step, per component `(w, x, P)`
//!
//! 1. Cubature prediction to `(x-, P-)` (closed form for the linear motion model).
//! 2. The **nonlinearity measure** of the bearing over the predicted component (X. R. Li,
//!    "Measure of nonlinearity for stochastic systems", FUSION 2012), from the cubature
//!    points `X_i = x- +/- sqrt(n) L e_i` (`P- = L L^T`, weights `1/(2n)`), bearings
//!    `Z_i = h(X_i)`, their mean `z_bar` (about `h(x-)`), `r_i = wrap(Z_i - z_bar)`:
//!
//!    ```text
//!    C_z  = sum_i r_i^2 / 2n,     C_zx = sum_i r_i (X_i - x-) / 2n
//!    nu   = sqrt(1 - C_zx^T P-^-1 C_zx / C_z)
//!    ```
//!
//!    the share of the bearing's spread that the best linear fit does not explain
//!    (0 for a linear map, 1 for no linear part; clamped at 0 against rounding, and 0 when
//!    `C_z = 0`).
//! 3. If `nu > 0.1`, the component is **split into three** along the direction of
//!    nonlinearity `v`: the leading eigenvector of
//!    `M = sum_{i=1..n} (d_i^2 / 2) phi_i phi_i^T`, with the second differences
//!    `d_i = wrap(Z_{+i} - h(x-)) + wrap(Z_{-i} - h(x-))` along the cubature axes and
//!    `phi_i = L e_i / |L e_i|` (the authors wrap `Z_{+i} + Z_{-i} - 2 h(x-)` as a
//!    whole: equal away from the +/-pi cut). With `v_n = v / sqrt(v^T P-^-1 v)` (unit
//!    Mahalanobis length) and the displacement `eta = 0.7`, the three-component split of
//!    Faubel, McDonough & Klakow (2009, "A versatile Gaussian splitting approach to
//!    nonlinear state estimation", the authors' `gaussian_split3` with `K = 1`):
//!
//!    ```text
//!    means    x-,  x- + sqrt(3) eta v_n,  x- - sqrt(3) eta v_n
//!    weights  2/3,  1/6,  1/6               (times w)
//!    cov      P- - eta^2 v_n v_n^T          (for all three)
//!    ```
//!
//!    which keeps the mean and covariance exactly
//!    (`(2/6) 3 eta^2 v_n v_n^T` restores what the covariances lost), and stays positive
//!    definite for `eta < 1`.
//! 4. Each (sub-)component is updated by the cubature Kalman filter; its weight is
//!    multiplied by its likelihood `N(nu; 0, S)`. In the authors' scheme (the default,
//!    [`GsCkfConfig::keep_splits`] `= false`) the three updated sub-components are merged
//!    back by moments into one component of weight equal to their summed weight, so the
//!    number of components stays `N` ("no interactions between CKFs"). With
//!    `keep_splits = true` they stay separate, up to [`GsCkfConfig::max_components`]
//!    (a component that would exceed the cap is updated unsplit).
//! 5. The weights are normalised and the summary is the moment-matched mixture.
//! 6. **Robustness** (the authors' `check_components`, after the summary): when the
//!    smallest weight is below `1e-4`, that component is discarded and the remaining
//!    component with the largest nonlinearity measure at this step is split in two along
//!    the leading eigenvector `u` (eigenvalue `lambda`) of its covariance:
//!    `x +/- 0.5 sqrt(lambda) u`, covariance `P - 0.25 lambda u u^T`, each with half its
//!    weight (mean and covariance kept). At most one replacement per step. With
//!    `keep_splits = true` every component below `1e-4` is pruned instead (the largest
//!    kept), since the mixture then grows on its own.
//!
//! The reported innovation (for the NIS) is the moment-matched predicted measurement over
//! every updated (sub-)component, weighted by its weight before the update.

use crate::error::{Error, Result};

use super::bank::{RangeSpan, initial_mixture, prune};
use super::bearing::BearingMeasurement;
use super::filter::Innovation;
use super::mixture;
use super::ncv::NearlyConstantVelocity;
use super::sigma::SigmaPointKf;
use super::state::GaussianState;
use super::tracker::{TrackContext, Tracker, TrackerExtras, TrackerRun};

/// The configuration of a [`GsCkf`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GsCkfConfig {
    /// Number of initial range-parameterised components (default 5).
    pub components: usize,
    /// The initial range interval (default `r0 +/- 3 s_r`, floored at `0.1 r0`).
    pub span: RangeSpan,
    /// Nonlinearity measure above which a component is split (default 0.1).
    pub split_threshold: f64,
    /// The split's displacement `eta` (default 0.7; `0 < eta < 1`).
    pub eta: f64,
    /// Weight below which a component is replaced (default `1e-4`).
    pub replace_below: f64,
    /// Keep split components separate instead of merging them back (default `false`, the
    /// authors' scheme).
    pub keep_splits: bool,
    /// Most components alive with `keep_splits` (default 45 = 9 N).
    pub max_components: usize,
}

impl Default for GsCkfConfig {
    fn default() -> Self {
        GsCkfConfig {
            components: 5,
            span: RangeSpan::default(),
            split_threshold: 0.1,
            eta: 0.7,
            replace_below: 1e-4,
            keep_splits: false,
            max_components: 45,
        }
    }
}

impl GsCkfConfig {
    /// `Err(Invalid)` naming the first bad field.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, msg: String| Err(Error::invalid("GsCkfConfig", field, msg));
        if self.components == 0 {
            return bad("components", "need at least one".into());
        }
        if !(self.split_threshold.is_finite() && self.split_threshold >= 0.0) {
            return bad(
                "split_threshold",
                format!("must be finite and >= 0 (got {})", self.split_threshold),
            );
        }
        if !(self.eta > 0.0 && self.eta < 1.0) {
            return bad("eta", format!("must be in (0, 1) (got {})", self.eta));
        }
        if !(self.replace_below.is_finite() && (0.0..1.0).contains(&self.replace_below)) {
            return bad(
                "replace_below",
                format!("must be in [0, 1) (got {})", self.replace_below),
            );
        }
        if self.keep_splits && self.max_components < self.components {
            return bad(
                "max_components",
                format!(
                    "must be at least components = {} (got {})",
                    self.components, self.max_components
                ),
            );
        }
        crate::tracking::BankConfig {
            components: self.components,
            span: self.span,
            ..Default::default()
        }
        .validate()
    }
}

/// The GS-CKF as a [`Tracker`] (module documentation); name `gsckf` by default.
#[derive(Debug, Clone)]
pub struct GsCkf {
    name: String,
    ckf: SigmaPointKf,
    config: GsCkfConfig,
    /// `ln` of the three-way split's weights `2/3, 1/6, 1/6` ([`split_three`]), computed
    /// once (the same `ln` calls a split used to make each time: the same bits).
    ln_split_weights: [f64; 3],
}

impl GsCkf {
    /// A GS-CKF named `name`; `Err(Invalid)` for a bad configuration.
    pub fn new(name: impl Into<String>, config: GsCkfConfig) -> Result<Self> {
        config.validate()?;
        Ok(GsCkf {
            name: name.into(),
            ckf: SigmaPointKf::cubature(),
            config,
            ln_split_weights: split::SPLIT_WEIGHTS.map(f64::ln),
        })
    }

    /// The authors' GS-CKF (`gsckf`): `components` initial components, split threshold
    /// `split_threshold`, displacement `eta`, the rest default.
    pub fn with_parameters(components: usize, split_threshold: f64, eta: f64) -> Result<Self> {
        GsCkf::new(
            "gsckf",
            GsCkfConfig {
                components,
                split_threshold,
                eta,
                ..GsCkfConfig::default()
            },
        )
    }

    /// The configuration.
    pub fn config(&self) -> &GsCkfConfig {
        &self.config
    }

    /// Starts a run, returning the concrete run; [`Tracker::start`] boxes it.
    pub fn start_gsckf<'a>(
        &'a self,
        ctx: TrackContext<'a>,
        first: &BearingMeasurement,
    ) -> Result<GsCkfRun<'a>> {
        let (states, log_w) = initial_mixture(
            ctx.prior,
            first,
            self.config.components,
            &self.config.span,
            super::bank::InitialWeights::Equal,
        )?;
        let summary = mixture::merge(&mixture::weights_of(&log_w), &states)?;
        Ok(GsCkfRun {
            gs: self,
            motion: ctx.motion,
            states,
            log_w,
            summary,
            innovation: None,
            t_s: first.t_s,
            splits: 0,
            scratch: StepParts::default(),
            weights: Vec::new(),
        })
    }
}

impl Tracker for GsCkf {
    fn name(&self) -> &str {
        &self.name
    }

    fn start<'a>(
        &'a self,
        ctx: TrackContext<'a>,
        first: &BearingMeasurement,
    ) -> Result<Box<dyn TrackerRun + 'a>> {
        Ok(Box::new(self.start_gsckf(ctx, first)?))
    }
}

/// One run of a [`GsCkf`].
#[derive(Debug, Clone)]
pub struct GsCkfRun<'a> {
    gs: &'a GsCkf,
    motion: &'a NearlyConstantVelocity,
    states: Vec<GaussianState>,
    log_w: Vec<f64>,
    summary: GaussianState,
    innovation: Option<Innovation<1>>,
    t_s: f64,
    splits: usize,
    /// The step's buffers, kept from step to step so that a step allocates nothing.
    scratch: StepParts,
    /// Weights computed from log-weights, likewise kept.
    weights: Vec<f64>,
}

impl GsCkfRun<'_> {
    /// The live components.
    pub fn components(&self) -> &[GaussianState] {
        &self.states
    }

    /// Their weights (summing to one).
    pub fn weights(&self) -> Vec<f64> {
        mixture::weights_of(&self.log_w)
    }

    /// How many three-way splits the run has made so far.
    pub fn splits(&self) -> usize {
        self.splits
    }
}

mod components;
pub mod cones;
mod points;
mod split;
use components::{StepParts, step_components_into};
pub use cones::run_gsckf_cones;
pub use split::{Nonlinearity, nonlinearity, split_three, split_two};

impl TrackerRun for GsCkfRun<'_> {
    fn step(&mut self, m: &BearingMeasurement) -> Result<()> {
        let cfg = &self.gs.config;
        let dt = m.t_s - self.t_s;
        // The step works in `scratch`; the run's components change only when it succeeds.
        let p = &mut self.scratch;
        step_components_into(
            self.gs,
            self.motion,
            &self.states,
            &self.log_w,
            dt,
            &m.value,
            &m.model,
            p,
        )?;
        mixture::normalise_log_weights(&mut p.prior_log_w)?;
        mixture::weights_into(&p.prior_log_w, &mut self.weights);
        let innovation = mixture::mixture_innovation(&self.weights, &p.innovations);
        mixture::normalise_log_weights(&mut p.log_w)?;
        mixture::weights_into(&p.log_w, &mut self.weights);
        let summary = mixture::merge(&self.weights, &p.states)?;
        if cfg.keep_splits {
            prune(&mut p.states, &mut p.log_w, cfg.replace_below)?;
        } else {
            replace_negligible(&mut p.states, &mut p.log_w, &p.nonlin, cfg.replace_below)?;
        }
        self.splits += p.splits;
        std::mem::swap(&mut self.states, &mut p.states);
        std::mem::swap(&mut self.log_w, &mut p.log_w);
        self.summary = summary;
        self.innovation = Some(innovation);
        self.t_s = m.t_s;
        Ok(())
    }

    fn summary(&self) -> GaussianState {
        self.summary
    }

    fn innovation(&self) -> Option<Innovation<1>> {
        self.innovation
    }

    fn extras(&self) -> TrackerExtras {
        mixture::mixture_extras(&self.log_w)
    }
}

/// The authors' `check_components` (module documentation, step 6) on normalised
/// log-weights: when the smallest weight is below `threshold` (and more than one
/// component is alive), drop it and split the most nonlinear of the rest in two.
pub fn replace_negligible(
    states: &mut Vec<GaussianState>,
    log_w: &mut Vec<f64>,
    nonlin: &[f64],
    threshold: f64,
) -> Result<()> {
    if states.len() < 2 || threshold <= 0.0 {
        return Ok(());
    }
    let (worst, lw_min) =
        log_w.iter().enumerate().fold(
            (0, f64::INFINITY),
            |a, (i, &l)| if l < a.1 { (i, l) } else { a },
        );
    if lw_min >= threshold.ln() {
        return Ok(());
    }
    states.remove(worst);
    log_w.remove(worst);
    // The most nonlinear of the rest (the first on ties), as an index after the removal.
    let (pick, _) = nonlin
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != worst)
        .map(|(i, &v)| (if i > worst { i - 1 } else { i }, v))
        .fold(
            (0, f64::NEG_INFINITY),
            |a, (i, v)| if v > a.1 { (i, v) } else { a },
        );
    let [a, b] = split_two(&states[pick])?;
    let half = log_w[pick] - std::f64::consts::LN_2;
    states[pick] = a;
    log_w[pick] = half;
    states.insert(pick + 1, b);
    log_w.insert(pick + 1, half);
    mixture::normalise_log_weights(log_w)
}

#[cfg(test)]
mod tests;
