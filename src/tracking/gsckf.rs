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
use super::filter::{Filter, Innovation};
use super::mixture;
use super::models::MeasurementModel;
use super::ncv::NearlyConstantVelocity;
use super::sigma::SigmaPointKf;
use super::state::{
    GaussianState, STATE_DIM, StateMatrix, StateVector, check_spd, cholesky, symmetrise,
};
use super::tracker::{TrackContext, Tracker, TrackerExtras, TrackerRun};
use crate::units;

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
}

impl GsCkf {
    /// A GS-CKF named `name`; `Err(Invalid)` for a bad configuration.
    pub fn new(name: impl Into<String>, config: GsCkfConfig) -> Result<Self> {
        config.validate()?;
        Ok(GsCkf {
            name: name.into(),
            ckf: SigmaPointKf::cubature(),
            config,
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

pub mod cones;
mod split;
pub use cones::run_gsckf_cones;
pub use split::{Nonlinearity, nonlinearity, split_three, split_two};
use split::{nonlinearity_with_points, split_three_with};

/// The cubature Kalman filter's update (as [`SigmaPointKf::cubature`] computes it) of the
/// Gaussian `state` whose points are `state.mean +/- L e_i` for the given factor
/// `L = chol(n P)` (so that sub-components sharing a covariance share the factor). The
/// posterior's definiteness is not checked here: a split component's posteriors are merged,
/// and the merge checks its result.
///
/// Generic over the measurement (a bearing, or a line array's conical angle): residuals are
/// wrapped into (-pi, pi], which leaves a cone's differences (of angles in `[0, pi]`)
/// unchanged.
fn cubature_update<M: MeasurementModel<1>>(
    state: &GaussianState,
    l: &StateMatrix,
    z: f64,
    model: &M,
) -> Result<(GaussianState, Innovation<1>)> {
    let x = &state.mean;
    let z0 = model.predict(x)[0];
    let mut zs = [0.0; 2 * STATE_DIM];
    let mut mean_off = 0.0;
    for i in 0..STATE_DIM {
        let col: StateVector = l.column(i).into_owned();
        zs[i] = model.predict(&(x + col))[0];
        zs[STATE_DIM + i] = model.predict(&(x - col))[0];
    }
    for z in &zs {
        mean_off += units::wrap_pi(z - z0);
    }
    let w = 1.0 / (2 * STATE_DIM) as f64;
    let z_bar = units::wrap_pi(z0 + w * mean_off);
    let mut s = model.noise()[(0, 0)];
    let mut pxz = StateVector::zeros();
    for i in 0..STATE_DIM {
        let rp = units::wrap_pi(zs[i] - z_bar);
        let rm = units::wrap_pi(zs[STATE_DIM + i] - z_bar);
        s += w * (rp * rp + rm * rm);
        pxz += l.column(i) * (w * (rp - rm));
    }
    if !(s > 0.0 && s.is_finite()) {
        return Err(Error::NonFinite {
            context: "GS-CKF update: innovation covariance".to_string(),
        });
    }
    let k = pxz / s;
    let nu = units::wrap_pi(z - z_bar);
    let mean = x + k * nu;
    let cov = symmetrise(&(state.cov - k * pxz.transpose()));
    let out = GaussianState { mean, cov };
    out.check_finite("GS-CKF update")?;
    Ok((
        out,
        Innovation {
            value: nalgebra::Vector1::new(nu),
            cov: nalgebra::Matrix1::new(s),
            nis: nu * nu / s,
        },
    ))
}

impl TrackerRun for GsCkfRun<'_> {
    fn step(&mut self, m: &BearingMeasurement) -> Result<()> {
        let cfg = &self.gs.config;
        let dt = m.t_s - self.t_s;
        let StepParts {
            states,
            mut log_w,
            nonlin,
            mut prior_log_w,
            innovations,
            splits,
        } = step_components(
            self.gs,
            self.motion,
            &self.states,
            &self.log_w,
            dt,
            &m.value,
            &m.model,
        )?;
        let mut states = states;
        mixture::normalise_log_weights(&mut prior_log_w)?;
        let innovation =
            mixture::mixture_innovation(&mixture::weights_of(&prior_log_w), &innovations);
        mixture::normalise_log_weights(&mut log_w)?;
        let summary = mixture::merge(&mixture::weights_of(&log_w), &states)?;
        if cfg.keep_splits {
            prune(&mut states, &mut log_w, cfg.replace_below)?;
        } else {
            replace_negligible(&mut states, &mut log_w, &nonlin, cfg.replace_below)?;
        }
        self.splits += splits;
        self.states = states;
        self.log_w = log_w;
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

/// What one step of the components gives before the mixture is normalised: the updated
/// (sub-)components with their log-weights (prior log-weight plus log-likelihood) and
/// nonlinearity measures, the prior log-weights and innovations of every update (for the
/// mixture innovation), and the number of three-way splits.
pub(crate) struct StepParts {
    pub(crate) states: Vec<GaussianState>,
    pub(crate) log_w: Vec<f64>,
    pub(crate) nonlin: Vec<f64>,
    pub(crate) prior_log_w: Vec<f64>,
    pub(crate) innovations: Vec<Innovation<1>>,
    pub(crate) splits: usize,
}

/// Steps 1 to 4 of the module documentation for every component of `(in_states,
/// in_log_w)` with the measurement `value` of `model` after `dt`; the component loop of
/// [`GsCkfRun`]'s step, shared with the line-array mixture ([`cones`]). `Err` when no
/// component could be updated (the first error).
pub(crate) fn step_components<M: MeasurementModel<1>>(
    gs: &GsCkf,
    motion: &NearlyConstantVelocity,
    in_states: &[GaussianState],
    in_log_w: &[f64],
    dt: f64,
    value: &nalgebra::Vector1<f64>,
    model: &M,
) -> Result<StepParts> {
    let cfg = &gs.config;
    let ckf = &gs.ckf;
    let n = in_states.len();
    let mut states = Vec::with_capacity(n + 2);
    let mut log_w = Vec::with_capacity(n + 2);
    let mut nonlin = Vec::with_capacity(n + 2);
    let mut prior_log_w = Vec::with_capacity(3 * n);
    let mut innovations = Vec::with_capacity(3 * n);
    let mut first_error: Option<Error> = None;
    let mut alive = n;
    let mut splits = 0;
    for (s, &lw) in in_states.iter().zip(in_log_w) {
        let res: Result<()> = (|| {
            let pred = ckf.predict(s, motion, dt)?;
            let (nl, pts, zs) = nonlinearity_with_points(ckf, &pred.state, model)?;
            let nu = nl.measure;
            let may_split = !cfg.keep_splits || alive + 2 <= cfg.max_components;
            if nu > cfg.split_threshold && may_split {
                let (ws, subs) = split_three_with(
                    &pred.state,
                    &nl.direction,
                    nl.direction_mahalanobis2,
                    cfg.eta,
                )?;
                // The three share one covariance, hence one factor of their points.
                let factor = cholesky(subs[0].cov * 4.0, "GS-CKF split: sub-covariance")?;
                let mut sub_states = [pred.state; 3];
                let mut sub_lw = [0.0; 3];
                let mut ns = 0;
                for (wa, sub) in ws.iter().zip(&subs) {
                    match cubature_update(sub, factor.l(), value[0], model) {
                        Ok((st, inn)) => {
                            let lp = lw + wa.ln();
                            prior_log_w.push(lp);
                            innovations.push(inn);
                            sub_lw[ns] = lp + mixture::log_likelihood(&inn);
                            sub_states[ns] = st;
                            ns += 1;
                        }
                        Err(e) => {
                            first_error.get_or_insert(e);
                        }
                    }
                }
                if ns == 0 {
                    return Err(first_error.clone().unwrap_or_else(|| {
                        Error::invalid("GS-CKF", "split", "no sub-component updated")
                    }));
                }
                let (sub_states, sub_lw) = (&sub_states[..ns], &sub_lw[..ns]);
                splits += 1;
                if cfg.keep_splits {
                    for st in sub_states {
                        check_spd(&st.cov, "GS-CKF update: sub-component covariance")?;
                    }
                    alive += ns - 1;
                    for (st, l) in sub_states.iter().zip(sub_lw) {
                        states.push(*st);
                        log_w.push(*l);
                        nonlin.push(nu);
                    }
                } else {
                    let total = log_sum_exp(sub_lw);
                    let mut rel = [0.0; 3];
                    for (r, l) in rel.iter_mut().zip(sub_lw) {
                        *r = (l - total).exp();
                    }
                    states.push(mixture::merge(&rel[..ns], sub_states)?);
                    log_w.push(total);
                    nonlin.push(nu);
                }
            } else {
                let u = if pred.propagated.is_none() {
                    // The same points and bearings `ckf.update` would draw and evaluate.
                    let zs = zs.map(nalgebra::Vector1::new);
                    ckf.update_from_points(&pred.state, &pts, &zs, value, model)?
                } else {
                    ckf.update(&pred, value, model)?
                };
                prior_log_w.push(lw);
                innovations.push(u.innovation);
                log_w.push(lw + mixture::log_likelihood(&u.innovation));
                states.push(u.state);
                nonlin.push(nu);
            }
            Ok(())
        })();
        if let Err(e) = res {
            first_error.get_or_insert(e);
            alive -= 1;
        }
    }
    if states.is_empty() {
        return Err(first_error
            .unwrap_or_else(|| Error::invalid("GS-CKF", "components", "no component left")));
    }
    Ok(StepParts {
        states,
        log_w,
        nonlin,
        prior_log_w,
        innovations,
        splits,
    })
}

fn log_sum_exp(l: &[f64]) -> f64 {
    let a = l.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !a.is_finite() {
        return a;
    }
    a + l.iter().map(|x| (x - a).exp()).sum::<f64>().ln()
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
    let mut nl: Vec<f64> = nonlin.to_vec();
    nl.remove(worst);
    let (pick, _) =
        nl.iter().enumerate().fold(
            (0, f64::NEG_INFINITY),
            |a, (i, &v)| if v > a.1 { (i, v) } else { a },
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
