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
//! 1e-9 rad and 1e-6 m is put on it exactly ([`SNAP_HEADING_RAD`]), and while the poses stay
//! on it the starboard side is computed as the port side's mirror, for every filter (so the
//! order of a sigma-point filter's sums cannot break the symmetry). Tested: on a
//! straight tow the weights stay exactly 1/2. The merged estimate is turned back to
//! east-north for the output, each hypothesis when it is read ([`SidePoint`]).
//!
//! A sample in the endfire blind sector (`cone == None`) is a prediction only.

use nalgebra::{Matrix4, Vector2};

use crate::error::Error;
use crate::sensor::SensorPose;

use super::bank::{InitialWeights, RangeSpan, initial_mixture};
use super::bearing::BearingModel;
use super::filter::{Filter, Innovation};
use super::init::BearingPrior;
use super::line_array::{ConeNoise, LineArrayModel, Side};
use super::mixture::log_likelihood;
use super::ncv::NearlyConstantVelocity;
use super::run::{FilterFailure, time_step};
use super::state::{GaussianState, StateVector};

/// One conical-angle sample as a tracker is given it: the time, the array pose the tracker
/// believes (position, heading, depth and pitch), the target depth it assumes (a known
/// parameter: the scenario's `[target] depth_m`), and the measured cone (rad in `[0, pi]`),
/// `None` when the array reported nothing (blind sector).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConeObservation {
    /// Time, s.
    pub t_s: f64,
    /// The believed array pose.
    pub pose: SensorPose,
    /// The target's depth the tracker's cone model assumes, m (z down).
    pub target_depth_m: f64,
    /// The measured conical angle, rad, or `None`.
    pub cone: Option<f64>,
}

/// The two-hypothesis estimate at one sample (east-north frame).
///
/// The merged estimate is in east-north; the two hypotheses are kept in the axis frame
/// their filters ran in and turned into east-north when asked for
/// ([`SidePoint::hypothesis`], [`SidePoint::port`], [`SidePoint::starboard`]: the same
/// conversion, the same bits, as when it was done at every sample), since a study reads
/// only the merged estimate and the side's probability per sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SidePoint {
    /// Time, s.
    pub t_s: f64,
    /// The MMSE merge of the two hypotheses.
    pub merged: GaussianState,
    /// Posterior probability of the starboard hypothesis.
    pub p_starboard: f64,
    /// The innovation of the likelier hypothesis's update at this sample (`None` at
    /// initiation and at blind samples).
    pub innovation: Option<Innovation<1>>,
    /// The hypotheses started on the port and the starboard side, in `frame`.
    sides: [GaussianState; 2],
    /// The axis frame `sides` are in.
    frame: AxisFrame,
}

impl SidePoint {
    /// A point from estimates in the axis frame `frame`: the merged one is turned into
    /// east-north now, the two hypotheses when asked for.
    #[inline(always)]
    pub(crate) fn in_frame(
        frame: &AxisFrame,
        t_s: f64,
        merged: &GaussianState,
        sides: [GaussianState; 2],
        p_starboard: f64,
        innovation: Option<Innovation<1>>,
    ) -> SidePoint {
        SidePoint {
            t_s,
            merged: frame.world_of(merged),
            p_starboard,
            innovation,
            sides,
            frame: *frame,
        }
    }

    /// The probability of the hypothesis started on `side`.
    pub fn p_side(&self, side: Side) -> f64 {
        match side {
            Side::Starboard => self.p_starboard,
            Side::Port => 1.0 - self.p_starboard,
        }
    }

    /// The estimate (east-north) of the hypothesis started on `side`, converted from the
    /// axis frame on each call ([`SidePoint`]).
    pub fn hypothesis(&self, side: Side) -> GaussianState {
        self.frame
            .world_of(&self.sides[usize::from(side == Side::Starboard)])
    }

    /// The hypothesis started on the port side (`psi + beta` of the first cone), east-north.
    pub fn port(&self) -> GaussianState {
        self.hypothesis(Side::Port)
    }

    /// The hypothesis started on the starboard side (`psi - beta`), east-north.
    pub fn starboard(&self) -> GaussianState {
        self.hypothesis(Side::Starboard)
    }
}

/// One side's components in the axis frame.
#[derive(Debug, Clone)]
struct Hypothesis {
    states: Vec<GaussianState>,
    /// Initial log-weight plus the log-likelihoods so far, per component (`-inf` once a
    /// component's filter failed).
    log_w: Vec<f64>,
    innovations: Vec<Option<Innovation<1>>>,
}

impl Hypothesis {
    /// `ln sum_i w_i` of the side (a single finite component's own log-weight: the
    /// general sum gives `l + ln(exp(0)) = l` exactly).
    fn log_weight(&self) -> f64 {
        if let [l] = self.log_w[..] {
            if l.is_finite() {
                return l;
            }
        }
        let a = self.log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if a == f64::NEG_INFINITY {
            return a;
        }
        a + self.log_w.iter().map(|l| (l - a).exp()).sum::<f64>().ln()
    }

    fn alive(&self) -> bool {
        self.log_w.iter().any(|l| l.is_finite())
    }
}

/// How many range components each side runs (the range-parameterised bank of
/// [`crate::tracking::bank`], per side), over which span, with which initial weights. One
/// component (the default) is one Gaussian filter per side started from the scenario prior.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SideBankConfig {
    /// Components per side (`>= 1`; default 1 through [`Default`] of `usize` is 0, so
    /// [`SideBankConfig::single`] is the way to say one).
    pub components: usize,
    /// The range span (used for more than one component).
    pub span: RangeSpan,
    /// The initial weights within a side.
    pub weights: InitialWeights,
}

impl SideBankConfig {
    /// One Gaussian filter per side.
    pub fn single() -> Self {
        SideBankConfig {
            components: 1,
            ..Default::default()
        }
    }
}

/// Runs the two-hypothesis tracker of `filter` with `motion` over `obs` (time order) into
/// `out` (cleared first; one [`SidePoint`] per observation), one Gaussian filter per side.
/// The first observation must carry a cone: it initiates both sides with `prior` (its
/// range, speed and course deviations; the bearing deviation is the noise law's at the
/// first cone). A hypothesis whose filter fails is dropped (weight zero); when both fail
/// the run fails, naming the sample.
pub fn run_two_sided<F: Filter>(
    filter: &F,
    motion: &NearlyConstantVelocity,
    prior: &BearingPrior,
    noise: &ConeNoise,
    obs: &[ConeObservation],
    out: &mut Vec<SidePoint>,
) -> std::result::Result<(), FilterFailure> {
    run_two_sided_bank(
        filter,
        motion,
        prior,
        noise,
        &SideBankConfig::single(),
        obs,
        out,
    )
}

/// [`run_two_sided`] with a range-parameterised bank on each side ([`SideBankConfig`]):
/// the port components are [`crate::tracking::bank`]'s, started on `psi + beta_1`, the
/// starboard ones their exact mirrors. Each component's weight is multiplied by its
/// likelihood; a side's weight is the sum of its components'; each side's estimate is the
/// MMSE merge of its components, and the merged estimate that of all. A component whose
/// filter fails is dropped; when every component fails the run fails.
pub fn run_two_sided_bank<F: Filter>(
    filter: &F,
    motion: &NearlyConstantVelocity,
    prior: &BearingPrior,
    noise: &ConeNoise,
    config: &SideBankConfig,
    obs: &[ConeObservation],
    out: &mut Vec<SidePoint>,
) -> std::result::Result<(), FilterFailure> {
    if config.components <= 1 {
        return pair::run_pair(filter, motion, prior, noise, obs, out);
    }
    run_bank_with(filter, motion, prior, noise, config, obs, out, true)
}

/// The general bank of [`run_two_sided_bank`], any number of components per side (one
/// component per side runs [`pair::run_pair`], the same bits: tested), with the
/// exact-mirror rule of [`pair`] on or off (`mirror`: on in every run; the tests compare
/// the two).
#[allow(clippy::too_many_arguments)]
fn run_bank_with<F: Filter>(
    filter: &F,
    motion: &NearlyConstantVelocity,
    prior: &BearingPrior,
    noise: &ConeNoise,
    config: &SideBankConfig,
    obs: &[ConeObservation],
    out: &mut Vec<SidePoint>,
    mirror: bool,
) -> std::result::Result<(), FilterFailure> {
    out.clear();
    let fail = |step: usize, t_s: f64, error: Error| FilterFailure { step, t_s, error };
    let (frame, states, log_w) = initiate(prior, noise, config, obs)?;
    let port = Hypothesis {
        innovations: vec![None; states.len()],
        states,
        log_w,
    };
    let starboard = Hypothesis {
        states: port.states.iter().map(mirror_state).collect(),
        ..port.clone()
    };
    let mut hyp = [port, starboard];
    let t0 = obs[0].t_s;
    out.push(point(&frame, t0, &hyp));
    let mut t = t0;
    let mut mirrored = mirror;
    for (k, o) in obs.iter().enumerate().skip(1) {
        let dt = time_step(t, o.t_s).map_err(|e| fail(k, o.t_s, e))?;
        let pose = frame.pose(&o.pose);
        let model = match o.cone {
            Some(z) => Some(
                LineArrayModel::new(&pose, o.target_depth_m, noise.sd_at(z))
                    .map_err(|e| fail(k, o.t_s, e))?,
            ),
            None => None,
        };
        // The exact-mirror rule of `pair` (module docs): on the first axis, while every
        // port component has been updated, the starboard side is the port side's mirror.
        mirrored = mirrored && pose.heading == 0.0 && pose.position.y == 0.0;
        let mut last_err = None;
        for (side, h) in hyp.iter_mut().enumerate() {
            if side == 1 && mirrored {
                break;
            }
            for i in 0..h.states.len() {
                if !h.log_w[i].is_finite() {
                    continue;
                }
                match step(filter, motion, &h.states[i], dt, o.cone, model.as_ref()) {
                    Ok((state, innovation)) => {
                        if let Some(inn) = innovation {
                            h.log_w[i] += log_likelihood(&inn);
                        }
                        h.states[i] = state;
                        h.innovations[i] = innovation;
                    }
                    Err(e) => {
                        h.log_w[i] = f64::NEG_INFINITY;
                        last_err = Some(e);
                        // The starboard side runs on its own from here (its own error).
                        if side == 0 && mirrored {
                            mirrored = false;
                        }
                    }
                }
            }
        }
        if mirrored {
            let [port, starboard] = &mut hyp;
            for (s, p) in starboard.states.iter_mut().zip(&port.states) {
                *s = mirror_state(p);
            }
            starboard.log_w.clone_from(&port.log_w);
            starboard.innovations.clone_from(&port.innovations);
        }
        if hyp.iter().all(|h| !h.alive()) {
            let e = last_err.unwrap_or_else(|| Error::NonFinite {
                context: "two-sided tracker: every component lost".into(),
            });
            return Err(fail(k, o.t_s, e));
        }
        t = o.t_s;
        out.push(point(&frame, t, &hyp));
    }
    Ok(())
}

/// The initiation shared by the two-hypothesis runs: the first observation's axis frame
/// and the port side's components in it (states and log-weights, the side's half of the
/// mass included), or the failure of a run that cannot start (no observation, no first
/// cone, a bad prior).
pub(crate) fn initiate(
    prior: &BearingPrior,
    noise: &ConeNoise,
    config: &SideBankConfig,
    obs: &[ConeObservation],
) -> std::result::Result<(AxisFrame, Vec<GaussianState>, Vec<f64>), FilterFailure> {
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
    // In the frame the first axis heads 0 and the acoustic centre is the origin, so the
    // port bearing is beta_1 itself (in the horizontal plane; with a pitch or a depth
    // difference the horizontal bearing of the cone differs from beta_1 by a fraction of
    // the prior's spread at the ranges of interest, and the filters take it from there).
    let first_bearing = BearingModel::new(Vector2::zeros(), prior.bearing_sd_rad)
        .map_err(|e| fail(0, first.t_s, e))?
        .measurement(first.t_s, beta1);
    let (states, log_w) = initial_mixture(
        &prior,
        &first_bearing,
        config.components.max(1),
        &config.span,
        config.weights,
    )
    .map_err(|e| fail(0, first.t_s, e))?;
    // Each side starts with half the mass.
    let log_w = log_w.iter().map(|l| l - std::f64::consts::LN_2).collect();
    Ok((frame, states, log_w))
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

/// A side's components with their weights relative to the side's total `l`.
fn side_parts(h: &Hypothesis, l: f64) -> Vec<(f64, &GaussianState)> {
    h.log_w
        .iter()
        .zip(&h.states)
        .map(|(w, g)| (if l.is_finite() { (w - l).exp() } else { 0.0 }, g))
        .collect()
}

/// The MMSE merge of weighted states (weights summing to one; zero weights skipped).
fn merge(parts: &[(f64, &GaussianState)]) -> GaussianState {
    let mut mean = StateVector::zeros();
    for (w, g) in parts {
        if *w > 0.0 {
            mean += g.mean * *w;
        }
    }
    let mut cov = Matrix4::zeros();
    for (w, g) in parts {
        if *w > 0.0 {
            let d = g.mean - mean;
            cov += (g.cov + d * d.transpose()) * *w;
        }
    }
    GaussianState { mean, cov }
}

/// The weights, the merges and the world-frame states of the two hypotheses.
fn point(frame: &AxisFrame, t_s: f64, hyp: &[Hypothesis; 2]) -> SidePoint {
    let [p, s] = hyp;
    let (lp, ls) = (p.log_weight(), s.log_weight());
    let p_starboard = match (lp.is_finite(), ls.is_finite()) {
        (true, true) => 1.0 / (1.0 + (lp - ls).exp()),
        (true, false) => 0.0,
        _ => 1.0,
    };
    // Within a side: weights relative to the side's total; overall: times the side's.
    let (port, starboard, merged) = if p.states.len() == 1 && s.states.len() == 1 {
        // One filter per side: no allocation.
        let (a, b) = (p.states[0], s.states[0]);
        (a, b, merge(&[(1.0 - p_starboard, &a), (p_starboard, &b)]))
    } else {
        let (pp, sp) = (side_parts(p, lp), side_parts(s, ls));
        let port = if lp.is_finite() {
            merge(&pp)
        } else {
            p.states[0]
        };
        let starboard = if ls.is_finite() {
            merge(&sp)
        } else {
            s.states[0]
        };
        let all: Vec<(f64, &GaussianState)> = pp
            .iter()
            .map(|(w, g)| (w * (1.0 - p_starboard), *g))
            .chain(sp.iter().map(|(w, g)| (w * p_starboard, *g)))
            .collect();
        (port, starboard, merge(&all))
    };
    // The innovation of the likelier side's heaviest component.
    let likelier = if p_starboard > 0.5 { s } else { p };
    let best = likelier
        .log_w
        .iter()
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |b, (i, &l)| if l > b.1 { (i, l) } else { b },
        )
        .0;
    SidePoint::in_frame(
        frame,
        t_s,
        &merged,
        [port, starboard],
        p_starboard,
        likelier.innovations[best],
    )
}

mod frame;
pub(crate) mod pair;

pub(crate) use frame::AxisFrame;
pub use frame::{SNAP_HEADING_RAD, SNAP_OFFSET_M, mirror_state};

#[cfg(test)]
pub(crate) mod tests;
