//! The per-run uncertain truth of a scenario's `[truth_spread]` table (docs/tracking.md,
//! *Uncertain truth*).
//!
//! A run with a spread draws, from streams of its own derived from the run's
//! ([`spread_rng`]: the run's ChaCha8 key and stream, far ahead in the stream, so the
//! truth's process noise, the bearing noise and the prior are drawn exactly as without a
//! spread), in three independent parts:
//!
//! 1. **Current**: speed `U[min, max]` knots, then direction `U[min, max]` nautical degrees
//!    (towards), added to the `[water]` current.
//! 2. **Drag**: for every section in order, `f_n = exp(sd_n z)`, `f_t = exp(sd_t z)`
//!    (standard normals `z`; median factor 1) multiplying its `cdn` and `cdt`.
//! 3. **Navigation**: fixes at `t_i = t_0 + i dt` from `t_0 = min(first sample, 0)` past the
//!    last sample, `fix_i = p_ship(t_i) + b_i + sd_fix w_i`, with the first-order Gauss-Markov
//!    bias `b_0 ~ N(0, sd_b^2 I)`, `b_{i+1} = phi b_i + sd_b sqrt(1 - phi^2) v_i`,
//!    `phi = exp(-dt / tau)` (its exact discretisation: stationary, autocorrelation
//!    `exp(-|dt| / tau)`); per fix the normals are drawn as `v_x, v_y, w_x, w_y` (`b_0`
//!    first). The navigated track is the cubic smoothing spline of the fixes
//!    ([`NavTrack`]) with one smoothing parameter for every run, chosen by Reinsch's
//!    criterion for `sd_fix` on the fixes of run 0 of seed 0 (0, interpolation, when
//!    `sd_fix = 0`).
//!
//! The truth array is the *perturbed* chain (the run's current and drag factors) of the
//! scenario's truth model (`[cable] dimensions`: the 3-D chain or the planar one) towed by
//! the *true* ship, started in its equilibrium in the run's current `spin_up_s` before the
//! first instant ([`truth_poses`]: the 3-D chain settled, the planar one flow-aligned). What
//! the tracker is told comes from the navigated track: the ship's position, the wake and the
//! tracker's own cable model (`[tracker.cable]` in the tracker's dimensions, with the
//! tracker's integrator settings, integrated along the navigated track). What is not random is not recomputed: without a
//! current or drag spread the truth poses are the engagement's, without a navigation spread
//! the trackers' poses are.

use std::sync::Arc;

use nalgebra::Vector2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::{SensorGeometry, SensorModel, SensorPose, model_poses};
use crate::cable::sim3d::{Start3, array_track3};
use crate::cable::{self, CableModel, IntegratorSettings};
use crate::error::{Error, Result};
use crate::scenario::{CableSpec, Scenario, SensorMount, TruthSpreadSpec};
use crate::ship::{NavTrack, Trajectory};
use crate::units;

/// The independent parts of a run's truth spread, each on its own stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpreadPart {
    /// The current's speed and direction.
    Current = 0,
    /// The drag-coefficient factors.
    Drag = 1,
    /// The navigation errors.
    Navigation = 2,
}

/// The stream of part `part` of the truth spread of run `run` of a study with seed `seed`:
/// the run's own generator (ChaCha8 keyed by the seed, stream `run`, as
/// `engagement::run_rng`) started `(part + 1) 2^60` words into its stream, so it never
/// overlaps what the run draws from the stream's start (a run draws a few thousand words).
pub fn spread_rng(seed: u64, run: u64, part: SpreadPart) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(run);
    rng.set_word_pos(((part as u128) + 1) << 60);
    rng
}

/// What one run drew.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthDraw {
    /// The truth's uniform current (the `[water]` current plus the drawn one), m/s.
    pub current: Vector2<f64>,
    /// Factor on each section's `cdn`, in section order.
    pub cdn_factors: Vec<f64>,
    /// Factor on each section's `cdt`, in section order.
    pub cdt_factors: Vec<f64>,
    /// Navigation fixes `(t_s, x_m, y_m)`; empty without a navigation spread.
    pub nav_fixes: Vec<(f64, f64, f64)>,
}

/// A scenario's per-run truth: the spread and everything a run's geometry is computed
/// from, built once per engagement.
pub struct RunTruth {
    spread: TruthSpreadSpec,
    /// The scenario (its water, gravity and tow depth build each run's truth model).
    scenario: Scenario,
    cable: CableSpec,
    base_current: Vector2<f64>,
    tracker_model: CableModel,
    ship: Arc<dyn Trajectory>,
    times: Vec<f64>,
    mount: SensorMount,
    settings: IntegratorSettings,
    tracker_settings: IntegratorSettings,
    source: String,
    /// The navigated tracks' smoothing parameter (module docs).
    nav_lambda: f64,
}

impl std::fmt::Debug for RunTruth {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunTruth")
            .field("spread", &self.spread)
            .field("times", &self.times.len())
            .field("mount", &self.mount)
            .finish_non_exhaustive()
    }
}

impl RunTruth {
    /// The per-run truth of `sc` along its true ship track `ship`, or `None` when the
    /// scenario has no `[truth_spread]` or every spread in it is zero (every run then has
    /// the nominal truth, computed once).
    pub fn from_scenario(sc: &Scenario, ship: Arc<dyn Trajectory>) -> Result<Option<RunTruth>> {
        let Some(spread) = sc.truth_spread.as_ref().filter(|s| !s.is_zero()) else {
            return Ok(None);
        };
        let mut truth = RunTruth {
            spread: spread.clone(),
            scenario: sc.clone(),
            cable: sc.cable.clone(),
            base_current: sc.current(),
            tracker_model: sc.tracker_cable_model()?,
            ship,
            times: sc.sample_times()?,
            mount: sc.sensor_spec()?.mount,
            settings: sc.integrator_settings(),
            tracker_settings: sc.tracker_integrator_settings(),
            source: sc.source.name.clone(),
            nav_lambda: 0.0,
        };
        // One smoothing parameter for every run: Reinsch's criterion on the fixes of run 0
        // of seed 0 (it depends on the fix noise and spacing, not materially on the
        // realisation; choosing it per run would be most of a run's cost).
        let d = truth.draw(0, 0);
        if !d.nav_fixes.is_empty() && spread.nav_fix_sd_m > 0.0 {
            truth.nav_lambda = NavTrack::new(&d.nav_fixes, spread.nav_fix_sd_m)
                .map_err(|e| truth.nav_error(e))?
                .lambda();
        }
        Ok(Some(truth))
    }

    fn nav_error(&self, e: crate::ship::FieldError) -> Error {
        Error::invalid(
            &self.source,
            format!("truth_spread (navigated track: {})", e.field),
            e.message,
        )
    }

    /// The spread.
    pub fn spread(&self) -> &TruthSpreadSpec {
        &self.spread
    }

    /// Run `run`'s draws (module docs): the same for a seed and run whatever the trackers,
    /// sensor models or threads.
    pub fn draw(&self, seed: u64, run: u64) -> TruthDraw {
        let s = &self.spread;
        let normal = |rng: &mut ChaCha8Rng| -> f64 { StandardNormal.sample(rng) };
        let mut current = self.base_current;
        if s.current_speed_kn[1] > 0.0 {
            let mut rng = spread_rng(seed, run, SpreadPart::Current);
            let [v0, v1] = s.current_speed_kn;
            let [d0, d1] = s.current_toward_deg;
            let speed = v0 + (v1 - v0) * rng.random::<f64>();
            let toward = d0 + (d1 - d0) * rng.random::<f64>();
            current += units::velocity_from_nautical(units::knots_to_mps(speed), toward);
        }
        let n = self.cable.sections.len();
        let (mut cdn_factors, mut cdt_factors) = (vec![1.0; n], vec![1.0; n]);
        if s.cdn_log_sd > 0.0 || s.cdt_log_sd > 0.0 {
            let mut rng = spread_rng(seed, run, SpreadPart::Drag);
            for (fnn, ft) in cdn_factors.iter_mut().zip(&mut cdt_factors) {
                *fnn = (s.cdn_log_sd * normal(&mut rng)).exp();
                *ft = (s.cdt_log_sd * normal(&mut rng)).exp();
            }
        }
        let mut nav_fixes = Vec::new();
        if s.nav_random() {
            let mut rng = spread_rng(seed, run, SpreadPart::Navigation);
            let t0 = self.times.first().copied().unwrap_or(0.0).min(0.0);
            let t1 = self.times.last().copied().unwrap_or(0.0);
            let dt = s.nav_fix_interval_s;
            let count = ((t1 - t0) / dt).ceil().max(1.0) as usize + 1;
            let phi = (-dt / s.nav_bias_time_s).exp();
            let drive = s.nav_bias_sd_m * (1.0 - phi * phi).max(0.0).sqrt();
            let mut b = Vector2::new(
                s.nav_bias_sd_m * normal(&mut rng),
                s.nav_bias_sd_m * normal(&mut rng),
            );
            nav_fixes.reserve(count);
            for i in 0..count {
                if i > 0 {
                    let v = Vector2::new(normal(&mut rng), normal(&mut rng));
                    b = phi * b + drive * v;
                }
                let w = Vector2::new(normal(&mut rng), normal(&mut rng));
                let t = t0 + i as f64 * dt;
                let p = self.ship.state(t).pos + b + s.nav_fix_sd_m * w;
                nav_fixes.push((t, p.x, p.y));
            }
        }
        TruthDraw {
            current,
            cdn_factors,
            cdt_factors,
            nav_fixes,
        }
    }

    /// The truth chain of a draw: the scenario's `[cable]` in its `dimensions` (the planar
    /// chain or the 3-D chain of [`Scenario::cable_model_with`]) with each section's `cdn`
    /// and `cdt` multiplied by the draw's factors, in the draw's current.
    pub fn truth_chain(&self, d: &TruthDraw) -> Result<CableModel> {
        let mut spec = self.cable.clone();
        for ((sec, fnn), ft) in spec
            .sections
            .iter_mut()
            .zip(&d.cdn_factors)
            .zip(&d.cdt_factors)
        {
            sec.cdn *= fnn;
            sec.cdt *= ft;
        }
        self.scenario
            .cable_model_with(&spec, self.cable.dimensions, d.current)
    }

    /// The navigated ship track of a draw (`None` without a navigation spread).
    pub fn navigated_track(&self, d: &TruthDraw) -> Result<Option<NavTrack>> {
        if d.nav_fixes.is_empty() {
            return Ok(None);
        }
        NavTrack::with_lambda(&d.nav_fixes, self.nav_lambda)
            .map(Some)
            .map_err(|e| self.nav_error(e))
    }

    /// The sensor geometry of run `run` of seed `seed`: `nominal` (the engagement's) with
    /// what the spread makes random recomputed (module docs).
    pub fn geometry(
        &self,
        nominal: &SensorGeometry,
        seed: u64,
        run: u64,
    ) -> Result<SensorGeometry> {
        let d = self.draw(seed, run);
        let times = &nominal.times;
        let t0 = times.first().copied().unwrap_or(0.0).min(0.0);
        let truth = if self.spread.cable_random() && self.mount == SensorMount::Towed {
            truth_poses(
                &self.truth_chain(&d)?,
                self.ship.as_ref(),
                times,
                &self.settings,
                t0 - self.spread.spin_up_s,
            )?
        } else {
            nominal.truth.clone()
        };
        let assumed = match self.navigated_track(&d)? {
            None => nominal.assumed.clone(),
            Some(nav) => {
                let pose = |m| {
                    model_poses(
                        m,
                        self.mount,
                        &self.tracker_model,
                        &nav,
                        times,
                        &self.tracker_settings,
                    )
                };
                [
                    pose(SensorModel::Ship)?,
                    pose(SensorModel::Wake)?,
                    pose(SensorModel::Cable)?,
                ]
            }
        };
        Ok(SensorGeometry {
            times: times.clone(),
            truth,
            assumed,
            mount: nominal.mount,
        })
    }
}

/// The true sensor poses at `times` (strictly increasing) of the array of `model` towed
/// behind `ship`, the chain started at `start_s` (at or before `times[0]`) in its
/// equilibrium there: the 3-D chain settled ([`Start3::Settled`], the exact equilibrium of
/// the discretised chain at the ship's velocity through the model's current,
/// [`cable::steady3d::equilibrium`]), the planar chain flow-aligned straight
/// ([`cable::flow_aligned_initial_state`], the equilibrium of a straight tow in the chain's
/// current). The one function a run's truth array comes from.
pub fn truth_poses(
    model: &CableModel,
    ship: &dyn Trajectory,
    times: &[f64],
    settings: &IntegratorSettings,
    start_s: f64,
) -> Result<Vec<SensorPose>> {
    let mut all: Vec<f64> = Vec::with_capacity(times.len() + 1);
    if times.first().is_some_and(|&t| t > start_s) {
        all.push(start_s);
    }
    all.extend_from_slice(times);
    let Some(&t0) = all.first() else {
        return Ok(Vec::new());
    };
    let skip = all.len() - times.len();
    match model {
        CableModel::Spatial(m) => {
            let track = array_track3(m, ship, &all, settings, Start3::Settled)?;
            Ok(track
                .poses
                .iter()
                .skip(skip)
                .zip(times)
                .map(|(p, &t)| SensorPose {
                    t,
                    position: Vector2::new(p.cg.x, p.cg.y),
                    heading: p.heading,
                    depth: p.cg.z,
                    pitch: p.pitch,
                })
                .collect())
        }
        CableModel::Planar(chain) => {
            let y0 = cable::flow_aligned_initial_state(chain, &ship.state(t0));
            let run = cable::simulate_from(chain, ship, &all, settings, &y0)?;
            Ok(run
                .poses(chain)
                .iter()
                .skip(skip)
                .zip(times)
                .map(|(p, &t)| SensorPose {
                    t,
                    position: p.cg,
                    heading: p.heading,
                    depth: 0.0,
                    pitch: 0.0,
                })
                .collect())
        }
    }
}
