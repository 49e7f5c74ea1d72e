//! The two-hypothesis run with one Gaussian filter per side ([`super::run_two_sided`]):
//! the same arithmetic as the general bank of [`super::run_two_sided_bank`] with one
//! component per side, bit for bit, without its per-side vectors and with the two states
//! borrowed (not copied) where the estimate is formed.
//!
//! **Exact mirrors, computed once.** While the pose is on the first axis exactly (heading 0
//! and across-axis offset 0 in the axis frame, as [`super::AxisFrame::pose`] snaps a
//! straight tow) and the starboard state is the bit-exact mirror of the port one (the
//! initiation makes it so), the cone model is exactly mirror-symmetric (the same predicted
//! cone, the Jacobian mirrored), so the starboard hypothesis *is* the port one's mirror,
//! with the same innovation and likelihood. The run computes the port update and mirrors it
//! instead of running the filter a second time, for every filter: for one whose predict and
//! update commute with the mirror bit for bit ([`Filter::mirror_exact`]: the EKF) these are
//! the bits of the full computation (tested); for the sigma-point filters, whose mirrored
//! points come in another order, the full computation would differ from the mirror by the
//! rounding of their sums, an asymmetry the issue's design forbids (it would move the
//! weights off 1/2 before the turn), so the mirror is the definition. The rule stops for
//! good at the first pose off the first axis, or when a port update fails.

use nalgebra::Vector1;

use super::{AxisFrame, ConeObservation, SideBankConfig, SidePoint, initiate, mirror_state};
use crate::error::Error;
use crate::tracking::filter::{Filter, Innovation};
use crate::tracking::init::BearingPrior;
use crate::tracking::line_array::{ConeNoise, LineArrayModel};
use crate::tracking::mixture::log_likelihood;
use crate::tracking::ncv::NearlyConstantVelocity;
use crate::tracking::run::{FilterFailure, time_step};
use crate::tracking::state::{GaussianState, StateMatrix, StateVector};

/// [`super::run_two_sided`]: one filter per side (module docs).
pub(super) fn run_pair<F: Filter>(
    filter: &F,
    motion: &NearlyConstantVelocity,
    prior: &BearingPrior,
    noise: &ConeNoise,
    obs: &[ConeObservation],
    out: &mut Vec<SidePoint>,
) -> std::result::Result<(), FilterFailure> {
    run_pair_with(filter, motion, prior, noise, obs, out, true)
}

/// [`run_pair`], with the mirror shortcut allowed or not (`mirror`; the tests compare the
/// two).
pub(super) fn run_pair_with<F: Filter>(
    filter: &F,
    motion: &NearlyConstantVelocity,
    prior: &BearingPrior,
    noise: &ConeNoise,
    obs: &[ConeObservation],
    out: &mut Vec<SidePoint>,
    mirror: bool,
) -> std::result::Result<(), FilterFailure> {
    out.clear();
    let fail = |step: usize, t_s: f64, error: Error| FilterFailure { step, t_s, error };
    let (frame, states, log_w) = initiate(prior, noise, &SideBankConfig::single(), obs)?;
    let port = states[0];
    let mut states = [port, mirror_state(&port)];
    let mut log_w = [log_w[0], log_w[0]];
    let mut innovations: [Option<Innovation<1>>; 2] = [None, None];
    let t0 = obs[0].t_s;
    out.push(point_of(&frame, t0, &states, &log_w, &innovations, true));
    let mut t = t0;
    let mut mirrored = mirror;
    for (k, o) in obs.iter().enumerate().skip(1) {
        // `time_step`'s test, written here (its call is a tenth of a light sample); the
        // error is its own.
        let dt = o.t_s - t;
        if !(dt.is_finite() && dt >= 0.0) {
            time_step(t, o.t_s).map_err(|e| fail(k, o.t_s, e))?;
        }
        let pose = frame.pose(&o.pose);
        let model = match o.cone {
            Some(z) => Some(
                LineArrayModel::new(&pose, o.target_depth_m, noise.sd_at(z))
                    .map_err(|e| fail(k, o.t_s, e))?,
            ),
            None => None,
        };
        // The pair is still the exact mirror it started as while every step so far took
        // the shortcut (which makes it so); off the first axis it stops for good.
        mirrored = mirrored && pose.heading == 0.0 && pose.position.y == 0.0;
        let mut last_err = None;
        // Two live sides off the mirror on a cone: the filter's two-lane step where it has
        // one (the same bits as the two steps below), else (or when a step would fail) the
        // steps one by one.
        let paired = match (o.cone, &model) {
            (Some(z), Some(m)) if !mirrored && log_w[0].is_finite() && log_w[1].is_finite() => {
                filter.step_cone_pair(&mut states, motion, dt, z, m)
            }
            _ => None,
        };
        let mut i = match paired {
            Some(inn) => {
                for (s, inn) in inn.iter().enumerate() {
                    log_w[s] += log_likelihood(inn);
                    innovations[s] = Some(*inn);
                }
                2
            }
            None => 0,
        };
        while i < 2 {
            if !log_w[i].is_finite() {
                i += 1;
                continue;
            }
            match step_in_place(filter, motion, &mut states[i], dt, o.cone, model.as_ref()) {
                Ok(innovation) => {
                    if let Some(inn) = &innovation {
                        log_w[i] += log_likelihood(inn);
                    }
                    innovations[i] = innovation;
                    if i == 0 && mirrored {
                        states[1] = mirror_state(&states[0]);
                        innovations[1] = innovations[0];
                        log_w[1] = log_w[0];
                        break;
                    }
                }
                Err(e) => {
                    // The starboard filter runs on its own from here (it fails too, as the
                    // mirror of a failed port update, but with its own error).
                    mirrored = false;
                    log_w[i] = f64::NEG_INFINITY;
                    last_err = Some(e);
                }
            }
            i += 1;
        }
        if !(log_w[0].is_finite() || log_w[1].is_finite()) {
            let e = last_err.unwrap_or_else(|| Error::NonFinite {
                context: "two-sided tracker: every component lost".into(),
            });
            return Err(fail(k, o.t_s, e));
        }
        t = o.t_s;
        // `mirrored` still holds after the step: it took the shortcut, so the pair is the
        // exact mirror of a finite state with equal log-weights.
        out.push(point_of(&frame, t, &states, &log_w, &innovations, mirrored));
    }
    Ok(())
}

/// [`super::step`] writing the new state into `state` (left as it was on failure), with
/// the prediction and the update borrowed where they are (not moved out of their results:
/// a sigma-point prediction is a few hundred bytes).
#[inline]
fn step_in_place<F: Filter>(
    filter: &F,
    motion: &NearlyConstantVelocity,
    state: &mut GaussianState,
    dt: f64,
    cone: Option<f64>,
    model: Option<&LineArrayModel>,
) -> crate::Result<Option<Innovation<1>>> {
    let pred = filter.predict(state, motion, dt);
    let pred = match &pred {
        Ok(p) => p,
        Err(e) => return Err(e.clone()),
    };
    match (cone, model) {
        (Some(z), Some(m)) => {
            let up = filter.update(pred, &Vector1::new(z), m);
            match &up {
                Ok(u) => {
                    *state = u.state;
                    Ok(Some(u.innovation))
                }
                Err(e) => Err(e.clone()),
            }
        }
        _ => {
            let s = pred.as_ref();
            s.check_finite("two-sided tracker: prediction")?;
            *state = *s;
            Ok(None)
        }
    }
}

/// [`super::point`] for one component per side: the same weights, merge and conversions.
/// Inlined so that the point is built where it is pushed (not built, then copied).
#[inline(always)]
pub(crate) fn point(
    frame: &AxisFrame,
    t_s: f64,
    states: &[GaussianState; 2],
    log_w: &[f64; 2],
    innovations: &[Option<Innovation<1>>; 2],
) -> SidePoint {
    point_of(frame, t_s, states, log_w, innovations, false)
}

/// [`point`]; with `mirror` (the caller knows `states[1]` is `mirror_state(&states[0])`),
/// a pair with equal finite log-weights (`p = 1/2`) is merged by [`merge_mirror`], the
/// same bits with half the products.
#[inline(always)]
fn point_of(
    frame: &AxisFrame,
    t_s: f64,
    states: &[GaussianState; 2],
    log_w: &[f64; 2],
    innovations: &[Option<Innovation<1>>; 2],
    mirror: bool,
) -> SidePoint {
    // A side's log-weight is its one component's (`-inf` once it failed).
    let (lp, ls) = (log_w[0], log_w[1]);
    let p_starboard = match (lp.is_finite(), ls.is_finite()) {
        // Equal log-weights (an exactly mirrored pair) give `1 / (1 + e^0) = 1/2` exactly,
        // without the call.
        (true, true) if lp == ls => 0.5,
        (true, true) => p_of_difference(lp - ls),
        (true, false) => 0.0,
        _ => 1.0,
    };
    let merged = if mirror && lp.is_finite() && lp == ls {
        merge_mirror(&states[0])
    } else {
        merge_pair([1.0 - p_starboard, p_starboard], states)
    };
    let likelier = usize::from(p_starboard > 0.5);
    SidePoint::in_frame(
        frame,
        t_s,
        &merged,
        *states,
        p_starboard,
        innovations[likelier],
    )
}

/// `1 / (1 + e^d)`, without the call where its value is known: for `d > 710`, `e^d`
/// overflows to `+inf` (`ln f64::MAX = 709.78`) and the quotient is `+0`; for `d < -40`,
/// `e^d < 4.3e-18 < 2^-53`, so `1 + e^d` rounds to `1` and the quotient is `1` (the same
/// bits as with the call; a NaN `d` fails both tests and takes the call). After a turn
/// the side's log-likelihood ratio passes 700 within a few samples, where `exp` takes
/// its slow overflow path.
#[inline(always)]
pub(super) fn p_of_difference(d: f64) -> f64 {
    if d > 710.0 {
        0.0
    } else if d < -40.0 {
        1.0
    } else {
        1.0 / (1.0 + d.exp())
    }
}

/// [`merge_pair`] with weights `[1/2, 1/2]` of a finite state `g` and its mirror, with half
/// the products. In the mirror `m_1 = D m_0`, `P_1 = D P_0 D`, `D = diag(1, -1, 1, -1)`,
/// so every term of the starboard state is the exact sign flip `s_i s_j` of the port one
/// (`x (-1)` and `-x` are exact, and rounding is symmetric in the sign):
///
/// ```text
/// m_i = (0 + a_i) + s_i a_i,                a_i = m_0i / 2
/// P_ij = (0 + t_ij) + s_i s_j t_ij,         t_ij = (P_0ij + d_0i d_0j) / 2
/// ```
///
/// (`m_i = +0` for the odd entries `y`, `v_y`, whence `d_1 = D d_0` exactly): the general
/// merge's operations with the second term's value taken from the first (tested bit for
/// bit, signed zeros and overflows included).
#[inline(always)]
pub(crate) fn merge_mirror(g: &GaussianState) -> GaussianState {
    let flip = |odd: bool, v: f64| if odd { -v } else { v };
    let mut mean = StateVector::zeros();
    for i in 0..4 {
        let a = g.mean[i] * 0.5;
        mean[i] = (0.0 + a) + flip(i % 2 == 1, a);
    }
    let d = g.mean - mean;
    let mut cov = StateMatrix::zeros();
    for j in 0..4 {
        for i in 0..4 {
            let t = (g.cov[(i, j)] + d[i] * d[j]) * 0.5;
            cov[(i, j)] = (0.0 + t) + flip((i + j) % 2 == 1, t);
        }
    }
    GaussianState { mean, cov }
}

/// [`super::merge`] of two weighted states, `m = sum w_s m_s`, `P = sum w_s (P_s + (m_s -
/// m)(m_s - m)^T)`, zero weights skipped: the same operations on each entry in the same
/// order (the sums start from `+0`, so the sign of a zero term never shows), written out
/// entry by entry instead of through whole-matrix temporaries.
#[inline(always)]
pub(crate) fn merge_pair(w: [f64; 2], g: &[GaussianState; 2]) -> GaussianState {
    let mut mean = StateVector::zeros();
    for k in 0..2 {
        if w[k] > 0.0 {
            for i in 0..4 {
                mean[i] += g[k].mean[i] * w[k];
            }
        }
    }
    let mut cov = StateMatrix::zeros();
    for k in 0..2 {
        if w[k] > 0.0 {
            let d = g[k].mean - mean;
            for j in 0..4 {
                for i in 0..4 {
                    cov[(i, j)] += (g[k].cov[(i, j)] + d[i] * d[j]) * w[k];
                }
            }
        }
    }
    GaussianState { mean, cov }
}
