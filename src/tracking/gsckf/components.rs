//! The GS-CKF's component step (module documentation of [`super`], steps 1 to 4): each
//! component predicted, its nonlinearity measured, split in three when it exceeds the
//! threshold, and updated by the cubature rule (the sub-components of a split sharing one
//! factor of their common covariance). Shared by the bearing run and the line-array
//! mixture ([`super::cones`]).

use crate::error::{Error, Result};

use super::super::filter::{Filter, Innovation};
use super::super::mixture;
use super::super::models::MeasurementModel;
use super::super::ncv::NearlyConstantVelocity;
use super::super::sigma::SIGMA_POINTS;
use super::super::state::{
    GaussianState, STATE_DIM, StateMatrix, StateVector, check_spd, cholesky, symmetrise,
};
use super::GsCkf;
use super::points::{BatchPredict, wrap_all};
use super::split::{self, nonlinearity_with_points, split_three_with};
use crate::units;

/// The cubature Kalman filter's update (as [`SigmaPointKf::cubature`] computes it) of the
/// Gaussian `state` whose points are `state.mean +/- L e_i` for the given factor
/// `L = chol(n P)` (so that sub-components sharing a covariance share the factor), into
/// `out` (its contents unspecified on `Err`), given
/// the measurement's predictions `zk` at the mean, then at the points `+ L e_i`
/// (`i = 1..n`), then `- L e_i` ([`split_points`] draws them). The
/// posterior's definiteness is not checked here: a split component's posteriors are merged,
/// and the merge checks its result.
///
/// Generic over the measurement (a bearing, or a line array's conical angle): residuals are
/// wrapped into (-pi, pi], which leaves a cone's differences (of angles in `[0, pi]`)
/// unchanged.
fn cubature_update<M: MeasurementModel<1>>(
    state: &GaussianState,
    l: &StateMatrix,
    zk: &[f64; SIGMA_POINTS],
    z: f64,
    model: &M,
    out: &mut GaussianState,
) -> Result<Innovation<1>> {
    let x = &state.mean;
    let z0 = zk[0];
    let mut dz: [f64; 2 * STATE_DIM] = std::array::from_fn(|i| zk[1 + i] - z0);
    wrap_all(&mut dz);
    let mut mean_off = 0.0;
    for d in dz {
        mean_off += d;
    }
    let w = 1.0 / (2 * STATE_DIM) as f64;
    let z_bar = units::wrap_pi(z0 + w * mean_off);
    let mut r: [f64; 2 * STATE_DIM] = std::array::from_fn(|i| zk[1 + i] - z_bar);
    wrap_all(&mut r);
    let mut s = model.noise()[(0, 0)];
    let mut pxz = StateVector::zeros();
    for i in 0..STATE_DIM {
        let (rp, rm) = (r[i], r[STATE_DIM + i]);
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
    *out = GaussianState { mean, cov };
    out.check_finite("GS-CKF update")?;
    Ok(Innovation {
        value: nalgebra::Vector1::new(nu),
        cov: nalgebra::Matrix1::new(s),
        nis: nu * nu / s,
    })
}

/// The points of the three sub-components of a split, which share the factor `l`: for sub
/// `k`, point 0 is its mean `m_k`, points `i` are `m_k + L e_i` and `n + i` are
/// `m_k - L e_i` (`i = 1..n`), formed as the cubature update always formed them.
fn split_points(subs: &[GaussianState; 3], l: &StateMatrix) -> [[StateVector; SIGMA_POINTS]; 3] {
    let mut pts = [[StateVector::zeros(); SIGMA_POINTS]; 3];
    for (sub, out) in subs.iter().zip(&mut pts) {
        let x = &sub.mean;
        out[0] = *x;
        for i in 0..STATE_DIM {
            let col: StateVector = l.column(i).into_owned();
            out[1 + i] = x + col;
            out[1 + STATE_DIM + i] = x - col;
        }
    }
    pts
}

/// What one step of the components gives before the mixture is normalised: the updated
/// (sub-)components with their log-weights (prior log-weight plus log-likelihood) and
/// nonlinearity measures, the prior log-weights and innovations of every update (for the
/// mixture innovation), and the number of three-way splits.
#[derive(Debug, Clone, Default)]
pub(crate) struct StepParts {
    pub(crate) states: Vec<GaussianState>,
    pub(crate) log_w: Vec<f64>,
    pub(crate) nonlin: Vec<f64>,
    pub(crate) prior_log_w: Vec<f64>,
    pub(crate) innovations: Vec<Innovation<1>>,
    pub(crate) splits: usize,
}

/// Steps 1 to 4 of the module documentation for every component of `(in_states,
/// in_log_w)` with the measurement `value` of `model` after `dt`, into `parts` (cleared
/// first; its buffers are reused, so a run's steps allocate nothing): the component loop of
/// [`super::GsCkfRun`]'s step, shared with the line-array mixture ([`super::cones`]). `Err`
/// when no component could be updated (the first error); the contents of `parts` are then
/// unspecified.
#[allow(clippy::too_many_arguments)]
pub(crate) fn step_components_into<M: BatchPredict>(
    gs: &GsCkf,
    motion: &NearlyConstantVelocity,
    in_states: &[GaussianState],
    in_log_w: &[f64],
    dt: f64,
    value: &nalgebra::Vector1<f64>,
    model: &M,
    parts: &mut StepParts,
) -> Result<()> {
    let cfg = &gs.config;
    let ckf = &gs.ckf;
    let n = in_states.len();
    let StepParts {
        states,
        log_w,
        nonlin,
        prior_log_w,
        innovations,
        splits,
    } = parts;
    for v in [&mut *log_w, &mut *nonlin, &mut *prior_log_w] {
        v.clear();
    }
    states.clear();
    innovations.clear();
    states.reserve(n + 2);
    log_w.reserve(n + 2);
    nonlin.reserve(n + 2);
    prior_log_w.reserve(3 * n);
    innovations.reserve(3 * n);
    *splits = 0;
    let mut first_error: Option<Error> = None;
    let mut alive = n;
    // The nonlinearity measure's points and bearings, and a split's updated
    // sub-components, in buffers shared by the components.
    let mut pts = [StateVector::zeros(); SIGMA_POINTS];
    let mut zs = [0.0; SIGMA_POINTS];
    let mut sub_states = [GaussianState::new(StateVector::zeros(), StateMatrix::zeros()); 3];
    for (s, &lw) in in_states.iter().zip(in_log_w) {
        let res: Result<()> = (|| {
            let pred = ckf.predict(s, motion, dt)?;
            let nl = nonlinearity_with_points(ckf, &pred.state, model, &mut pts, &mut zs)?;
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
                let mut sub_lw = [0.0; 3];
                let mut ns = 0;
                // The split's weights are `SPLIT_WEIGHTS`, whose logs the filter holds.
                debug_assert_eq!(ws, split::SPLIT_WEIGHTS);
                // Their 27 points' measurements in one batch.
                let pts3 = split_points(&subs, factor.l());
                let mut zs3 = [[0.0; SIGMA_POINTS]; 3];
                model.predict_many(pts3.as_flattened(), zs3.as_flattened_mut());
                for ((ln_wa, sub), zk) in gs.ln_split_weights.iter().zip(&subs).zip(&zs3) {
                    // Written in the next free slot, which counts only when the update
                    // succeeds.
                    let slot = &mut sub_states[ns];
                    match cubature_update(sub, factor.l(), zk, value[0], model, slot) {
                        Ok(inn) => {
                            let lp = lw + ln_wa;
                            prior_log_w.push(lp);
                            innovations.push(inn);
                            sub_lw[ns] = lp + mixture::log_likelihood(&inn);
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
                *splits += 1;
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
    Ok(())
}

pub(super) fn log_sum_exp(l: &[f64]) -> f64 {
    let a = l.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !a.is_finite() {
        return a;
    }
    a + l.iter().map(|x| (x - a).exp()).sum::<f64>().ln()
}
