//! Two-hypothesis trackers for a line array: the left/right ambiguity resolved by the
//! likelihood of each side (docs/tracking.md, *Towed line arrays*).
//!
//! A conical angle admits two bearings, `psi + beta` (port) and `psi - beta` (starboard).
//! [`run_two_sided`] runs one Gaussian filter per side, each on the conical-angle
//! measurement itself ([`LineArrayModel`], never a bearing converted on a fixed side): a
//! hypothesis is *the side it started on*, and its state moves continuously through endfire
//! when its target crosses the axis (the cone's kink is where both branches meet). The
//! weights follow the measurement likelihoods,
//!
//! ```text
//! log w_s,k = log w_s,k-1 - (nu_s,k^2 / S_s,k + ln S_s,k) / 2,     w_port,0 = w_stbd,0 = 1/2
//! ```
//!
//! and the estimate reported for the metrics is the MMSE merge of the two Gaussians,
//! `m = sum w_s m_s`, `P = sum w_s (P_s + (m_s - m)(m_s - m)^T)`.
//!
//! **Exact mirrors.** Before a turn the two hypotheses are mirror images in the array axis,
//! so any difference between their likelihoods there is a numerical artefact (sigma points
//! placed differently about the two means, in an east-north frame) that would resolve runs
//! by chance. Both filters therefore run in the *axis frame* of the first measurement
//! (origin at its acoustic centre, x along its axis), where the mirror is the sign change of
//! `y` and `v_y`: the starboard hypothesis starts as the exact mirror of the port one, the
//! cone model is exactly symmetric in that frame (`atan2(|a x d|, a . d)` with `a = (1, 0)`),
//! and a Gaussian filter maps the mirror to the mirror (its Cholesky factors and sigma
//! points are mirrored, up to the order of its sums). A later pose on the first axis to within
//! 1e-9 rad and 1e-6 m is put on it exactly ([`SNAP_HEADING_RAD`]). Tested: on a straight
//! tow the weights stay 1/2 to rounding. Estimates are turned back to east-north for the output.
//!
//! A sample in the endfire blind sector (`cone == None`) is a prediction only.

use nalgebra::{Matrix4, Vector2, Vector4};

use crate::error::Error;
use crate::sensor::SensorPose;
use crate::units;

use super::filter::{Filter, Innovation};
use super::init::BearingPrior;
use super::line_array::{ConeNoise, LineArrayModel, Side};
use super::ncv::NearlyConstantVelocity;
use super::run::{FilterFailure, time_step};
use super::state::{GaussianState, StateVector};

/// One conical-angle sample as a tracker is given it: the time, the array pose the tracker
/// believes (position and heading), and the measured cone (rad in `[0, pi]`), `None` when
/// the array reported nothing (blind sector).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConeObservation {
    /// Time, s.
    pub t_s: f64,
    /// The believed array pose.
    pub pose: SensorPose,
    /// The measured conical angle, rad, or `None`.
    pub cone: Option<f64>,
}

/// The two-hypothesis estimate at one sample (east-north frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SidePoint {
    /// Time, s.
    pub t_s: f64,
    /// The MMSE merge of the two hypotheses.
    pub merged: GaussianState,
    /// The hypothesis started on the port side (`psi + beta` of the first cone).
    pub port: GaussianState,
    /// The hypothesis started on the starboard side (`psi - beta`).
    pub starboard: GaussianState,
    /// Posterior probability of the starboard hypothesis.
    pub p_starboard: f64,
    /// The innovation of the likelier hypothesis's update at this sample (`None` at
    /// initiation and at blind samples).
    pub innovation: Option<Innovation<1>>,
}

impl SidePoint {
    /// The probability of the hypothesis started on `side`.
    pub fn p_side(&self, side: Side) -> f64 {
        match side {
            Side::Starboard => self.p_starboard,
            Side::Port => 1.0 - self.p_starboard,
        }
    }

    /// The estimate of the hypothesis started on `side`.
    pub fn hypothesis(&self, side: Side) -> &GaussianState {
        match side {
            Side::Port => &self.port,
            Side::Starboard => &self.starboard,
        }
    }
}

/// A pose whose heading is within this of the first pose's (rad) and whose acoustic
/// centre is within [`SNAP_OFFSET_M`] of the first axis is taken to be on that axis.
pub const SNAP_HEADING_RAD: f64 = 1e-9;

/// See [`SNAP_HEADING_RAD`], m.
pub const SNAP_OFFSET_M: f64 = 1e-6;

/// The axis frame of a pose: origin at its position, x along its heading.
#[derive(Debug, Clone, Copy)]
struct AxisFrame {
    origin: Vector2<f64>,
    heading: f64,
    c: f64,
    s: f64,
}

impl AxisFrame {
    fn of(pose: &SensorPose) -> AxisFrame {
        let (s, c) = pose.heading.sin_cos();
        AxisFrame {
            origin: pose.position,
            heading: pose.heading,
            c,
            s,
        }
    }

    /// A pose in the frame (position rotated by `-psi0`, heading `wrap(psi - psi0)`). A
    /// pose on the first axis to within [`SNAP_HEADING_RAD`] and [`SNAP_OFFSET_M`] is put on
    /// it exactly (heading 0, across-axis offset 0), so that a straight tow is exactly
    /// symmetric: a cable model's integrator leaves ~1e-12 rad of jitter in the heading of a
    /// straight-towed array, which would otherwise move the weights by ~1e-9 before a turn.
    fn pose(&self, p: &SensorPose) -> SensorPose {
        let d = p.position - self.origin;
        let mut position =
            Vector2::new(self.c * d.x + self.s * d.y, -self.s * d.x + self.c * d.y);
        let mut heading = units::wrap_pi(p.heading - self.heading);
        if heading.abs() <= SNAP_HEADING_RAD && position.y.abs() <= SNAP_OFFSET_M {
            heading = 0.0;
            position.y = 0.0;
        }
        SensorPose {
            t: p.t,
            position,
            heading,
        }
    }

    /// `T = blockdiag(R, R)`, `R` the rotation by `+psi0` (frame to world).
    fn to_world_matrix(&self) -> Matrix4<f64> {
        let (c, s) = (self.c, self.s);
        Matrix4::new(
            c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, c, -s, 0.0, 0.0, s, c,
        )
    }

    fn to_world(&self, g: &GaussianState) -> GaussianState {
        let t = self.to_world_matrix();
        let mut mean = t * g.mean;
        mean[0] += self.origin.x;
        mean[1] += self.origin.y;
        GaussianState {
            mean,
            cov: super::state::symmetrise(&(t * g.cov * t.transpose())),
        }
    }

    #[cfg(test)]
    fn to_frame(&self, g: &GaussianState) -> GaussianState {
        let t = self.to_world_matrix().transpose();
        let mut m = g.mean;
        m[0] -= self.origin.x;
        m[1] -= self.origin.y;
        GaussianState {
            mean: t * m,
            cov: super::state::symmetrise(&(t * g.cov * t.transpose())),
        }
    }
}

/// The mirror of a state in the x axis: `y, v_y` negated, `P_ij` times `d_i d_j` with
/// `d = (1, -1, 1, -1)`; exact in floating point.
pub fn mirror_state(g: &GaussianState) -> GaussianState {
    let d = Vector4::new(1.0, -1.0, 1.0, -1.0);
    let mean: StateVector = g.mean.component_mul(&d);
    let mut cov = g.cov;
    for i in 0..4 {
        for j in 0..4 {
            cov[(i, j)] *= d[i] * d[j];
        }
    }
    GaussianState { mean, cov }
}

/// One hypothesis in the axis frame.
#[derive(Debug, Clone, Copy)]
struct Hypothesis {
    state: GaussianState,
    log_w: f64,
    alive: bool,
    innovation: Option<Innovation<1>>,
}

/// Runs the two-hypothesis tracker of `filter` with `motion` over `obs` (time order) into
/// `out` (cleared first; one [`SidePoint`] per observation). The first observation must
/// carry a cone: it initiates both sides with `prior` (its range, speed and course
/// deviations; the bearing deviation is the noise law's at the first cone). A hypothesis
/// whose filter fails is dropped (weight zero); when both fail the run fails, naming the
/// sample.
pub fn run_two_sided<F: Filter>(
    filter: &F,
    motion: &NearlyConstantVelocity,
    prior: &BearingPrior,
    noise: &ConeNoise,
    obs: &[ConeObservation],
    out: &mut Vec<SidePoint>,
) -> std::result::Result<(), FilterFailure> {
    out.clear();
    let fail = |step: usize, t_s: f64, error: Error| FilterFailure { step, t_s, error };
    let Some(first) = obs.first() else {
        return Err(fail(
            0,
            f64::NAN,
            Error::invalid("run_two_sided", "observations", "need at least one"),
        ));
    };
    let Some(beta1) = first.cone else {
        return Err(fail(
            0,
            first.t_s,
            Error::invalid(
                "run_two_sided",
                "cone",
                "the first sample has no cone (blind sector): cannot initiate",
            ),
        ));
    };
    let frame = AxisFrame::of(&first.pose);
    let prior = BearingPrior {
        bearing_sd_rad: noise.sd_at(beta1),
        ..*prior
    };
    // In the frame the first axis heads 0 and the acoustic centre is the origin.
    let port0 = prior
        .initiate(beta1, &Vector2::zeros())
        .map_err(|e| fail(0, first.t_s, e))?;
    let mut hyp = [port0, mirror_state(&port0)].map(|state| Hypothesis {
        state,
        log_w: 0.0,
        alive: true,
        innovation: None,
    });
    out.push(point(&frame, first.t_s, &hyp));
    let mut t = first.t_s;
    for (k, o) in obs.iter().enumerate().skip(1) {
        let dt = time_step(t, o.t_s).map_err(|e| fail(k, o.t_s, e))?;
        let pose = frame.pose(&o.pose);
        let model = match o.cone {
            Some(z) => Some(
                LineArrayModel::new(&pose, noise.sd_at(z)).map_err(|e| fail(k, o.t_s, e))?,
            ),
            None => None,
        };
        let mut last_err = None;
        for h in hyp.iter_mut().filter(|h| h.alive) {
            match step(filter, motion, &h.state, dt, o.cone, model.as_ref()) {
                Ok((state, innovation)) => {
                    if let Some(i) = innovation {
                        h.log_w -= 0.5 * (i.nis + i.cov[(0, 0)].ln());
                    }
                    h.state = state;
                    h.innovation = innovation;
                }
                Err(e) => {
                    h.alive = false;
                    last_err = Some(e);
                }
            }
        }
        if hyp.iter().all(|h| !h.alive) {
            let e = last_err.unwrap_or_else(|| Error::NonFinite {
                context: "two-sided tracker: both hypotheses lost".into(),
            });
            return Err(fail(k, o.t_s, e));
        }
        t = o.t_s;
        out.push(point(&frame, t, &hyp));
    }
    Ok(())
}

fn step<F: Filter>(
    filter: &F,
    motion: &NearlyConstantVelocity,
    state: &GaussianState,
    dt: f64,
    cone: Option<f64>,
    model: Option<&LineArrayModel>,
) -> crate::Result<(GaussianState, Option<Innovation<1>>)> {
    let pred = filter.predict(state, motion, dt)?;
    match (cone, model) {
        (Some(z), Some(m)) => {
            let up = filter.update(&pred, &nalgebra::Vector1::new(z), m)?;
            Ok((up.state, Some(up.innovation)))
        }
        _ => {
            let s = *pred.as_ref();
            s.check_finite("two-sided tracker: prediction")?;
            Ok((s, None))
        }
    }
}

/// The weights, the merge and the world-frame states of the two hypotheses.
fn point(frame: &AxisFrame, t_s: f64, hyp: &[Hypothesis; 2]) -> SidePoint {
    let [p, s] = hyp;
    let p_starboard = match (p.alive, s.alive) {
        (true, true) => 1.0 / (1.0 + (p.log_w - s.log_w).exp()),
        (true, false) => 0.0,
        _ => 1.0,
    };
    let w = [1.0 - p_starboard, p_starboard];
    let mean = hyp[0].state.mean * w[0] + hyp[1].state.mean * w[1];
    let mut cov = Matrix4::zeros();
    for (h, &wi) in hyp.iter().zip(&w) {
        if wi > 0.0 {
            let d = h.state.mean - mean;
            cov += (h.state.cov + d * d.transpose()) * wi;
        }
    }
    let merged = GaussianState { mean, cov };
    let likelier = if p_starboard > 0.5 { s } else { p };
    SidePoint {
        t_s,
        merged: frame.to_world(&merged),
        port: frame.to_world(&p.state),
        starboard: frame.to_world(&s.state),
        p_starboard,
        innovation: likelier.innovation,
    }
}

#[cfg(test)]
mod tests;
