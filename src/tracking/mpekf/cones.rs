//! The MP-EKF on conical angles, as a two-hypothesis bank ([`run_mpekf_cones`];
//! docs/tracking.md, *The MP-EKF on conical angles*).
//!
//! Each side runs the modified-polar EKF of [`super::MpEkf`] on the conical angle itself,
//! in the axis frame of the first cone like the Gaussian banks of
//! [`crate::tracking::ambiguity`]: the port side initiated from `psi_1 + beta_1` (the
//! scenario prior), the starboard side its exact mirror, the weights multiplied by each
//! side's predicted likelihood of every cone, the estimate the MMSE merge of the two
//! Cartesian summaries.
//!
//! **The cone in modified polar coordinates.** With `y = (b, b_dot, r_dot/r, 1/r)` about
//! the acoustic centre `s`, the 3-D line of sight is `d(y) = (cos b / y_4, sin b / y_4,
//! dz)` (`dz` the target depth minus the array's), and
//!
//! ```text
//! h(y) = beta(d(y)) = atan2(|a x d|, a . d)
//! H = dbeta/dy = [g . dd/db, 0, 0, g . dd/dy_4],   g = (u x d)_xy / |d|^2,  u = (a x d) / |a x d|
//! dd/db = (-sin b, cos b) / y_4,                    dd/dy_4 = -(cos b, sin b) / y_4^2
//! ```
//!
//! (`g` is the Cartesian cone Jacobian of [`LineArrayModel`]; the chain rule through the
//! position rows of `dx/dy`, which [`super::from_mp`] gives). In the horizontal plane (pitch
//! 0, target at the array's depth) `g = sign(a x d) u_perp / r`, so `H = [sign(wrap(b -
//! psi)), 0, 0, 0]` and `h = |wrap(b - psi)|`: the bearing's linear measurement folded about
//! the axis, on each side the bearing MP-EKF on the bearing `psi + beta` (port) or `psi -
//! beta` (starboard) while the target stays on that side (tested). The residual is a plain
//! difference (the cone lives in `[0, pi]`); the update is the scalar Joseph form.

use nalgebra::{SMatrix, Vector1, Vector2};

use crate::error::Error;
use crate::tracking::ambiguity::pair::point;
use crate::tracking::ambiguity::{
    ConeObservation, SideBankConfig, SidePoint, initiate, mirror_state,
};
use crate::tracking::filter::Innovation;
use crate::tracking::init::BearingPrior;
use crate::tracking::line_array::{ConeNoise, LineArrayModel};
use crate::tracking::mixture::log_likelihood;
use crate::tracking::models::MeasurementModel;
use crate::tracking::ncv::NearlyConstantVelocity;
use crate::tracking::run::{FilterFailure, time_step};
use crate::tracking::state::{GaussianState, StateMatrix, StateVector, check_spd, symmetrise};
use crate::units;

use super::{MpEkfConfig, cartesian_summary, cartesian_to_mp, fail, from_mp, predict_step};

/// The cone `h(y)` of a target at the modified polar state `y` about `model`'s acoustic
/// centre (reference velocity `v_ref`, which the position does not depend on), and its
/// Jacobian `H = dh/dy` (module docs). `None` unless `1/r > 0` and finite.
pub fn cone_measurement_mp(
    model: &LineArrayModel,
    y: &StateVector,
    v_ref: &Vector2<f64>,
) -> Option<(f64, SMatrix<f64, 1, 4>)> {
    let (x, j) = from_mp(y, &model.sensor, v_ref)?;
    let h = model.predict(&x)[0];
    let hc = model.jacobian(&x);
    // Chain rule through the position rows of dx/dy (the cone's Jacobian has no velocity
    // entries).
    let mut row = SMatrix::<f64, 1, 4>::zeros();
    for c in 0..4 {
        row[(0, c)] = hc[(0, 0)] * j[(0, c)] + hc[(0, 1)] * j[(1, c)];
    }
    Some((h, row))
}

/// One side's MP-EKF: the MP estimate (from the second sample on), its Cartesian summary
/// in the axis frame, its log-weight (`-inf` once it failed) and its last innovation.
#[derive(Debug, Clone, Copy)]
struct Side {
    mp: Option<GaussianState>,
    summary: GaussianState,
    log_w: f64,
    innovation: Option<Innovation<1>>,
}

/// The sensor's path over one step as both sides see it (positions in the axis frame).
struct Path {
    dt: f64,
    disp: Vector2<f64>,
    v_ref0: Vector2<f64>,
    v_ref1: Vector2<f64>,
    s0: Vector2<f64>,
    s1: Vector2<f64>,
}

/// Runs the two-hypothesis MP-EKF (`config`'s range bound) with `motion` over `obs` into
/// `out` (cleared first; one [`SidePoint`] per observation), as
/// [`crate::tracking::ambiguity::run_two_sided`] does with a Gaussian filter: the first
/// observation must carry a cone; a side whose filter fails is dropped; when both fail the
/// run fails, naming the sample.
pub fn run_mpekf_cones(
    config: &MpEkfConfig,
    motion: &NearlyConstantVelocity,
    prior: &BearingPrior,
    noise: &ConeNoise,
    obs: &[ConeObservation],
    out: &mut Vec<SidePoint>,
) -> std::result::Result<(), FilterFailure> {
    out.clear();
    let failure = |step: usize, t_s: f64, error: Error| FilterFailure { step, t_s, error };
    let (frame, states, log_w) = initiate(prior, noise, &SideBankConfig::single(), obs)?;
    let min_inverse_range = 1.0 / config.max_range_m;
    let start = |summary: GaussianState| Side {
        mp: None,
        summary,
        log_w: log_w[0],
        innovation: None,
    };
    let mut sides = [start(states[0]), start(mirror_state(&states[0]))];
    let emit = |t: f64, sides: &[Side; 2]| {
        point(
            &frame,
            t,
            &[sides[0].summary, sides[1].summary],
            &[sides[0].log_w, sides[1].log_w],
            &[sides[0].innovation, sides[1].innovation],
        )
    };
    out.push(emit(obs[0].t_s, &sides));
    let mut t = obs[0].t_s;
    let mut sensor = frame.pose(&obs[0].pose).position;
    let mut v_ref = Vector2::zeros();
    for (k, o) in obs.iter().enumerate().skip(1) {
        let dt = time_step(t, o.t_s).map_err(|e| failure(k, o.t_s, e))?;
        let pose = frame.pose(&o.pose);
        let disp = pose.position - sensor;
        let v_ref1 = if dt > 0.0 { disp / dt } else { v_ref };
        // The first step converts the Cartesian priors with v_ref,0 = v_ref,1.
        let v_ref0 = if k == 1 { v_ref1 } else { v_ref };
        let path = Path {
            dt,
            disp,
            v_ref0,
            v_ref1,
            s0: sensor,
            s1: pose.position,
        };
        let model = match o.cone {
            Some(z) => Some(
                LineArrayModel::new(&pose, o.target_depth_m, noise.sd_at(z))
                    .map_err(|e| failure(k, o.t_s, e))?,
            ),
            None => None,
        };
        let cone = o.cone.zip(model.as_ref());
        let mut last_err = None;
        for side in sides.iter_mut() {
            if !side.log_w.is_finite() {
                continue;
            }
            match step(side, motion, &path, cone, min_inverse_range) {
                Ok(()) => {
                    if let Some(inn) = &side.innovation {
                        side.log_w += log_likelihood(inn);
                    }
                }
                Err(e) => {
                    side.log_w = f64::NEG_INFINITY;
                    last_err = Some(e);
                }
            }
        }
        if !(sides[0].log_w.is_finite() || sides[1].log_w.is_finite()) {
            let e = last_err.unwrap_or_else(|| fail("both sides lost"));
            return Err(failure(k, o.t_s, e));
        }
        sensor = pose.position;
        v_ref = v_ref1;
        t = o.t_s;
        out.push(emit(t, &sides));
    }
    Ok(())
}

/// One side's prediction to the new sample and, with a cone, its update (the scalar
/// Joseph form with `H` of [`cone_measurement_mp`]); the side is changed only on success
/// (its innovation is `None` after a blind sample).
fn step(
    side: &mut Side,
    motion: &NearlyConstantVelocity,
    path: &Path,
    cone: Option<(f64, &LineArrayModel)>,
    min_inverse_range: f64,
) -> crate::Result<()> {
    let state = match side.mp {
        Some(s) => s,
        None => cartesian_to_mp(&side.summary, &path.s0, &path.v_ref0)?,
    };
    let (yp, pm) = predict_step(
        &state,
        motion,
        path.dt,
        &path.disp,
        &path.v_ref0,
        &path.v_ref1,
        &path.s1,
    )?;
    let (y, p, innovation) = match cone {
        None => (yp, pm, None),
        Some((z, model)) => {
            if !z.is_finite() {
                return Err(fail("cone"));
            }
            let (hz, h) = cone_measurement_mp(model, &yp, &path.v_ref1)
                .ok_or_else(|| fail("predicted 1/r <= 0"))?;
            let nu = z - hz;
            let r = model.sd_rad * model.sd_rad;
            let pht = pm * h.transpose();
            let sv = (h * pht)[(0, 0)] + r;
            if !(sv > 0.0 && sv.is_finite() && nu.is_finite()) {
                return Err(fail("innovation variance"));
            }
            let k = pht / sv;
            let mut y = yp + k * nu;
            y[0] = units::wrap_pi(y[0]);
            y[3] = y[3].max(min_inverse_range);
            // Joseph form: (I - K H) P (I - K H)^T + K R K^T.
            let a = StateMatrix::identity() - k * h;
            let p = symmetrise(&(a * pm * a.transpose() + k * k.transpose() * r));
            check_spd(&p, "MP-EKF on cones: posterior covariance")?;
            let inn = Innovation {
                value: Vector1::new(nu),
                cov: nalgebra::Matrix1::new(sv),
                nis: nu * nu / sv,
            };
            (y, p, Some(inn))
        }
    };
    let summary = cartesian_summary(&y, &p, &path.s1, &path.v_ref1)?;
    *side = Side {
        mp: Some(GaussianState::new(y, p)),
        summary,
        log_w: side.log_w,
        innovation,
    };
    Ok(())
}

#[cfg(test)]
mod tests;
