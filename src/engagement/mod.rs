//! One bearing-only engagement, as a scenario describes it: the truth target, the bearings
//! measured at the true sensor, the trackers told where the sensor is by a chosen
//! sensor-position model, and their errors.
//!
//! A run draws, in this order from its random stream: the truth's process noise
//! ([`truth::random_trajectory`], four normals per step), one normal per bearing, then the
//! prior's range and speed. Every filter x sensor-model pair of a run uses the *same* truth,
//! the same noisy bearings and the same prior normals (a paired comparison); the prior's
//! mean range is drawn about the true range from the sensor position *that tracker assumes*
//! (docs/tracking.md, *The prior*), from the same normals.
//!
//! With a scenario `[truth_spread]` ([`crate::sensor::RunTruth`]) a run also draws its own
//! truth cable and navigation errors, from streams derived from the run's
//! ([`crate::sensor::spread_rng`]) so that nothing of the above moves: the run's sensor
//! poses ([`RunDraw::geometry`]) replace the engagement's nominal ones for its bearings,
//! its trackers and its bound.
//!
//! # Example
//!
//! Trackers are [`Tracker`] trait objects, the built-in ones (configured from the scenario,
//! [`registry`]) and any a user writes alike; every result is keyed by the tracker's name.
//!
//! One run of the seed paper's engagement, the built-in EKF told the sensor position by the
//! cable model:
//!
//! ```
//! use towed_tma::engagement::Engagement;
//! use towed_tma::scenario::Scenario;
//! use towed_tma::sensor::SensorModel;
//!
//! let engagement = Engagement::from_scenario(&Scenario::paper()).unwrap();
//! let draw = engagement.draw_run(1, 0).unwrap();
//! let ekf = engagement.builtin("ekf").unwrap();
//! let outcome = engagement.evaluate(&draw, ekf, SensorModel::Cable);
//! let metrics = outcome.metrics.expect("the filter ran");
//! println!("final position error: {:.0} m", metrics.final_pos_err_m());
//! assert!(metrics.final_pos_err_m() < 1000.0);
//! ```

pub mod cone_trackers;
pub mod line_array;
pub mod registry;

use nalgebra::Vector2;
use rand::Rng;

use crate::error::{Error, Result};
use crate::metrics::{self, RunMetrics, TrackLoss};
use crate::scenario::{PriorMeans, Scenario, TrackerSpec};
use crate::sensor::{RunTruth, SensorGeometry, SensorModel};
use crate::tracking::{
    BearingMeasurement, BearingModel, BearingPrior, Ekf, FilterFailure, NearlyConstantVelocity,
    PriorDraw, RunStream, StateMatrix, StateVector, TrackContext, TrackPoint, Tracker,
    run_tracker_into, truth,
};

pub use self::line_array::{ConeOutcome, LineArraySetup};
pub use self::registry::{Builtins, Filters};
use crate::units;

/// The random stream of run `run` of a study with seed `seed`: ChaCha8 seeded with the seed,
/// on stream `run` (independent streams of one key, so any run can be drawn on its own, in
/// any order, on any thread or machine).
pub fn run_rng(seed: u64, run: u64) -> rand_chacha::ChaCha8Rng {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(run);
    rng
}

/// How a run's prior means are set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PriorMode {
    /// Drawn about the truth (range from the assumed sensor, true speed).
    Drawn(PriorDraw),
    /// Fixed range (m) and speed (m/s).
    Fixed {
        /// Range, m.
        range_m: f64,
        /// Speed, m/s.
        speed_mps: f64,
    },
}

/// The draws of one run.
#[derive(Debug, Clone)]
pub struct RunDraw<R> {
    /// Truth states at the sample times.
    pub truth: Vec<StateVector>,
    /// The standard normals of the bearing noise, one per sample.
    pub noise: Vec<f64>,
    /// Noisy bearings measured at the true sensor (mathematical radians, in (-pi, pi]).
    pub bearings: Vec<f64>,
    /// The generator as it stands before the prior draw (cloned for every tracker).
    pub prior_rng: R,
    /// The run's identity in its study, from which a tracker that draws random numbers
    /// derives its own stream ([`TrackContext::rng_for`]): set by
    /// [`Engagement::draw_run`]; `RunStream { seed: 0, run: 0 }` after [`Engagement::draw`]
    /// from a generator of the caller's.
    pub stream: RunStream,
    /// The run's own sensor poses when the engagement's truth is drawn per run
    /// ([`Engagement::spread`]); `None`: the engagement's ([`Engagement::geometry_of`]).
    pub geometry: Option<std::sync::Arc<SensorGeometry>>,
}

/// What one tracker x sensor-model pair of a run produced.
#[derive(Debug, Clone)]
pub struct PairOutcome {
    /// The metrics, or the filter's failure (counted as a lost track).
    pub metrics: std::result::Result<RunMetrics, FilterFailure>,
}

impl PairOutcome {
    /// True when the track is lost (final error above the threshold, or the filter failed).
    pub fn lost(&self) -> bool {
        self.metrics.as_ref().map_or(true, |m| m.lost)
    }
}

/// A scenario's engagement, ready to draw runs.
#[derive(Debug, Clone)]
pub struct Engagement {
    /// Sample times, s.
    pub times: Vec<f64>,
    /// True and assumed sensor poses at the sample times.
    pub geometry: SensorGeometry,
    /// The truth's initial state.
    pub target0: StateVector,
    /// The truth's motion model (its process noise).
    pub truth_motion: NearlyConstantVelocity,
    /// The filters' motion model.
    pub filter_motion: NearlyConstantVelocity,
    /// Bearing noise standard deviation, rad (a spread: no direction convention).
    pub bearing_sd: f64,
    /// The prior's standard deviations (its range and speed are set per run).
    pub prior: BearingPrior,
    /// How the prior means are set.
    pub prior_mode: PriorMode,
    /// Track-loss rule.
    pub loss: TrackLoss,
    /// The Gaussian filters configured from the scenario (for trackers built on them).
    pub filters: Filters,
    /// The built-in trackers, configured from the scenario ([`registry::BUILTINS`]).
    pub builtins: Builtins,
    /// The line array's settings, for a scenario that measures conical angles.
    pub line_array: Option<LineArraySetup>,
    /// The trackers that run natively on conical angles, configured from the scenario.
    pub cone_trackers: cone_trackers::ConeTrackers,
    /// The per-run truth of the scenario's `[truth_spread]` (`None`: every run has the
    /// nominal truth of [`Engagement::geometry`]).
    pub spread: Option<std::sync::Arc<RunTruth>>,
}

/// The initiation prior of a scenario's `[tracker]` table, with the `[sensor]` bearing
/// noise: the means `prior_range_m` and `prior_speed_kn` (the speed kept above zero), the
/// standard deviations of range, speed and course, in SI units and radians. A study
/// replaces the means per run ([`BearingPrior::with_range_speed`]); `track` uses them, or
/// the ones given on its command line.
pub fn scenario_prior(sc: &Scenario) -> Result<BearingPrior> {
    Ok(tracker_prior(
        &sc.tracker,
        sc.sensor_spec()?.bearing_sigma_deg,
    ))
}

/// The initiation prior of a `[tracker]` table with a bearing noise standard deviation of
/// `bearing_sigma_deg` degrees ([`scenario_prior`] with the `[sensor]` table's; `track`
/// also takes it from its command line, for a scenario without `[sensor]`).
pub fn tracker_prior(tr: &TrackerSpec, bearing_sigma_deg: f64) -> BearingPrior {
    BearingPrior {
        range_m: tr.prior_range_m,
        range_sd_m: tr.prior_range_sigma_m,
        speed_mps: units::knots_to_mps(tr.prior_speed_kn).max(f64::MIN_POSITIVE),
        speed_sd_mps: units::knots_to_mps(tr.prior_speed_sigma_kn),
        course_sd_rad: units::deg_to_rad(tr.prior_course_sigma_deg),
        bearing_sd_rad: units::deg_to_rad(bearing_sigma_deg),
    }
}

impl Engagement {
    /// Builds the engagement of a scenario (its ship, sensor, target and tracker tables).
    pub fn from_scenario(sc: &Scenario) -> Result<Engagement> {
        let ship: std::sync::Arc<dyn crate::ship::Trajectory> = sc.trajectory()?.into();
        let geometry = SensorGeometry::new(sc, ship.as_ref())?;
        let mut e = Engagement::build(sc, geometry)?;
        e.spread = RunTruth::from_scenario(sc, ship)?.map(std::sync::Arc::new);
        Ok(e)
    }

    /// Builds the engagement with given sensor poses (e.g. along another ship trajectory).
    /// A scenario whose `[truth_spread]` draws anything is refused: its per-run truth is
    /// defined along the scenario's own ship track ([`Engagement::from_scenario`]).
    pub fn with_geometry(sc: &Scenario, geometry: SensorGeometry) -> Result<Engagement> {
        if sc.truth_spread.as_ref().is_some_and(|s| !s.is_zero()) {
            return Err(Error::invalid(
                &sc.source.name,
                "truth_spread",
                "a per-run truth spread is defined along the scenario's own ship track: the \
                 engagement along another track (the closed loop of mc --plan) does not \
                 support it yet; set every spread of [truth_spread] to zero or remove it",
            ));
        }
        Engagement::build(sc, geometry)
    }

    fn build(sc: &Scenario, geometry: SensorGeometry) -> Result<Engagement> {
        let tg = sc.target_spec()?;
        let sensor = sc.sensor_spec()?;
        let tr = &sc.tracker;
        let v = units::velocity_from_nautical(units::knots_to_mps(tg.speed_kn), tg.course_deg);
        let bearing_sd = units::deg_to_rad(sensor.bearing_sigma_deg);
        let prior = scenario_prior(sc)?;
        let prior_mode = match tr.prior_means {
            PriorMeans::Drawn => PriorMode::Drawn(PriorDraw {
                range_sd_m: tr.prior_range_sigma_m,
                speed_sd_mps: units::knots_to_mps(tr.prior_speed_sigma_kn),
                min_range_m: tr.prior_min_range_m,
                min_speed_mps: units::knots_to_mps(tr.prior_min_speed_kn),
            }),
            PriorMeans::Fixed => PriorMode::Fixed {
                range_m: tr.prior_range_m,
                speed_mps: units::knots_to_mps(tr.prior_speed_kn),
            },
        };
        Ok(Engagement {
            times: geometry.times.clone(),
            geometry,
            target0: StateVector::new(tg.x_m, tg.y_m, v.x, v.y),
            truth_motion: NearlyConstantVelocity::new(tg.process_noise_m2_s3)?,
            filter_motion: NearlyConstantVelocity::new(tr.process_noise_m2_s3)?,
            bearing_sd,
            prior,
            prior_mode,
            loss: TrackLoss {
                threshold_m: tr.track_loss_m,
            },
            filters: Filters::from_scenario(sc)?,
            builtins: Builtins::from_scenario(sc)?,
            line_array: LineArraySetup::from_scenario(sc)?,
            cone_trackers: cone_trackers::ConeTrackers::from_scenario(sc)?,
            spread: None,
        })
    }

    /// The sensor poses of a run: its own when the truth is drawn per run, else the
    /// engagement's [`Engagement::geometry`].
    pub fn geometry_of<'a, R>(&'a self, draw: &'a RunDraw<R>) -> &'a SensorGeometry {
        draw.geometry.as_deref().unwrap_or(&self.geometry)
    }

    /// Number of samples.
    pub fn samples(&self) -> usize {
        self.times.len()
    }

    /// The built-in tracker called `name` (configured from the scenario); an unknown name is
    /// an error that lists the built-in names.
    pub fn builtin(&self, name: &str) -> Result<&dyn Tracker> {
        self.builtins.get(name).ok_or_else(|| {
            Error::invalid(
                "engagement",
                "tracker",
                format!(
                    "no built-in tracker '{name}' (built-in: {})",
                    registry::builtin_list()
                ),
            )
        })
    }

    /// Draws run `run` of a study with seed `seed`: [`Engagement::draw`] from the run's own
    /// stream ([`run_rng`]), with the run's identity recorded for trackers that draw random
    /// numbers. The same run as `mc --seed`, `measure`, `plot` and `plan`.
    pub fn draw_run(&self, seed: u64, run: u64) -> Result<RunDraw<rand_chacha::ChaCha8Rng>> {
        self.draw_with(&mut run_rng(seed, run), RunStream { seed, run })
    }

    /// Draws one run's truth and bearings from `rng` (see the module docs for the order).
    /// The draw's [`RunDraw::stream`] is `RunStream { seed: 0, run: 0 }`; use
    /// [`Engagement::draw_run`] for run `run` of a study.
    /// With a truth spread the run's truth is drawn from the streams of seed 0, run 0
    /// ([`crate::sensor::spread_rng`]).
    pub fn draw<R: Rng + Clone>(&self, rng: &mut R) -> Result<RunDraw<R>> {
        self.draw_with(rng, RunStream { seed: 0, run: 0 })
    }

    fn draw_with<R: Rng + Clone>(&self, rng: &mut R, stream: RunStream) -> Result<RunDraw<R>> {
        use rand_distr::{Distribution, StandardNormal};
        let truth = truth::random_trajectory(&self.truth_motion, &self.target0, &self.times, rng)?;
        let noise: Vec<f64> = (0..self.times.len())
            .map(|_| StandardNormal.sample(rng))
            .collect();
        let mut draw = RunDraw {
            truth,
            noise,
            bearings: Vec::new(),
            prior_rng: rng.clone(),
            stream,
            geometry: match &self.spread {
                Some(s) => Some(std::sync::Arc::new(s.geometry(
                    &self.geometry,
                    stream.seed,
                    stream.run,
                )?)),
                None => None,
            },
        };
        draw.bearings = self.bearings_of(&draw);
        Ok(draw)
    }

    /// The noisy bearings of a run's truth and noise measured at this engagement's true
    /// sensor: `wrap(atan2(dy, dx) + sd n_k)`.
    pub fn bearings_of<R>(&self, draw: &RunDraw<R>) -> Vec<f64> {
        draw.truth
            .iter()
            .zip(&self.geometry_of(draw).truth)
            .zip(&draw.noise)
            .map(|((x, s), n)| {
                let z = truth::true_bearing(&Vector2::new(x[0], x[1]), &s.position);
                units::wrap_pi(z + self.bearing_sd * n)
            })
            .collect()
    }

    /// The same run seen by this engagement's sensors (another ship track, say): same truth,
    /// same noise and prior draws, bearings recomputed at this engagement's true sensor.
    pub fn redraw<R: Clone>(&self, draw: &RunDraw<R>) -> RunDraw<R> {
        let mut d = draw.clone();
        d.geometry = None;
        d.bearings = self.bearings_of(draw);
        d
    }

    /// The estimate of `tracker` told `sensor` at time `t` (at or after the first sample):
    /// the Gaussian summary of its track over the samples up to `t`, predicted to `t` with
    /// the trackers' motion model.
    pub fn estimate_at<R: Rng + Clone>(
        &self,
        draw: &RunDraw<R>,
        tracker: &dyn Tracker,
        sensor: SensorModel,
        t: f64,
    ) -> Result<crate::tracking::GaussianState> {
        use crate::tracking::Filter;
        let n = self.times.partition_point(|&s| s <= t + 1e-9).max(1);
        let mut bearings = self.measurements(draw, sensor)?;
        bearings.truncate(n);
        let prior = self.prior_for(draw, sensor)?;
        let mut track = Vec::with_capacity(n);
        run_tracker_into(tracker, self.context(&prior, draw), &bearings, &mut track)
            .map_err(Error::from)?;
        let last = track.last().expect("at least the initial estimate");
        let dt = t - last.t_s;
        if dt <= 0.0 {
            return Ok(last.state);
        }
        Ekf::new().predict(&last.state, &self.filter_motion, dt)
    }

    /// What a tracker is given in a run: `prior`, the trackers' motion model and the run's
    /// stream.
    pub fn context<'a, R>(
        &'a self,
        prior: &'a BearingPrior,
        draw: &RunDraw<R>,
    ) -> TrackContext<'a> {
        TrackContext {
            prior,
            motion: &self.filter_motion,
            stream: draw.stream,
        }
    }

    /// The bearing measurements as tracker `sensor` sees them: the drawn values, each with
    /// the sensor position that model assumes.
    pub fn measurements<R>(
        &self,
        draw: &RunDraw<R>,
        sensor: SensorModel,
    ) -> Result<Vec<BearingMeasurement>> {
        let poses = self.geometry_of(draw).poses(sensor);
        draw.bearings
            .iter()
            .zip(poses)
            .map(|(&z, p)| Ok(BearingModel::new(p.position, self.bearing_sd)?.measurement(p.t, z)))
            .collect()
    }

    /// The prior a tracker using `sensor` starts from in this run.
    pub fn prior_for<R: Rng + Clone>(
        &self,
        draw: &RunDraw<R>,
        sensor: SensorModel,
    ) -> Result<BearingPrior> {
        match self.prior_mode {
            PriorMode::Fixed { range_m, speed_mps } => {
                Ok(self.prior.with_range_speed(range_m, speed_mps))
            }
            PriorMode::Drawn(d) => {
                let s0 = self.geometry_of(draw).poses(sensor)[0].position;
                let x0 = &draw.truth[0];
                let r_true = (Vector2::new(x0[0], x0[1]) - s0).norm();
                let s_true = x0[2].hypot(x0[3]);
                let mut rng = draw.prior_rng.clone();
                let (r0, v0) = d.draw(&mut rng, r_true, s_true)?;
                Ok(self.prior.with_range_speed(r0, v0))
            }
        }
    }

    /// Runs `tracker` told the sensor position by `sensor` on a run's draws; its track (one
    /// Gaussian summary per bearing, the first from the first bearing).
    pub fn track<R: Rng + Clone>(
        &self,
        draw: &RunDraw<R>,
        tracker: &dyn Tracker,
        sensor: SensorModel,
        out: &mut Vec<TrackPoint<1>>,
    ) -> std::result::Result<(), FilterFailure> {
        let fail = |error| FilterFailure {
            step: 0,
            t_s: self.times[0],
            error,
        };
        let bearings = self.measurements(draw, sensor).map_err(fail)?;
        let prior = self.prior_for(draw, sensor).map_err(fail)?;
        run_tracker_into(tracker, self.context(&prior, draw), &bearings, out)
    }

    /// Runs and scores one tracker x sensor-model pair.
    pub fn evaluate<R: Rng + Clone>(
        &self,
        draw: &RunDraw<R>,
        tracker: &dyn Tracker,
        sensor: SensorModel,
    ) -> PairOutcome {
        let mut track = Vec::with_capacity(self.samples());
        let metrics = self
            .track(draw, tracker, sensor, &mut track)
            .and_then(|()| {
                metrics::evaluate_run(&track, &draw.truth, &self.loss).map_err(|error| {
                    FilterFailure {
                        step: track.len().saturating_sub(1),
                        t_s: track.last().map_or(f64::NAN, |p| p.t_s),
                        error,
                    }
                })
            });
        PairOutcome { metrics }
    }

    /// The run's bearing-information terms `H^T R^-1 H` at the truth relative to the *true*
    /// sensor (zero at k = 0), for the PCRLB's expectation over the truth ensemble.
    pub fn information_terms<R>(&self, draw: &RunDraw<R>) -> Result<Vec<StateMatrix>> {
        let sensors: Vec<Vector2<f64>> = self
            .geometry_of(draw)
            .truth
            .iter()
            .map(|p| p.position)
            .collect();
        metrics::bearing_information_terms(&draw.truth, &sensors, self.bearing_sd)
    }

    /// `J_0 = P0^-1` with P0 from the prior formulas at the true first bearing, true range
    /// (from the true sensor) and true speed, with the prior's standard deviations.
    pub fn initial_information(&self) -> Result<StateMatrix> {
        let s = self.geometry.truth[0].position;
        let p = Vector2::new(self.target0[0], self.target0[1]);
        let z = truth::true_bearing(&p, &s);
        let prior = self.prior.with_range_speed(
            (p - s).norm(),
            self.target0[2]
                .hypot(self.target0[3])
                .max(f64::MIN_POSITIVE),
        );
        let p0 = prior.initiate(z, &s)?;
        crate::tracking::spd_inverse(&p0.cov, "PCRLB: J0 = P0^-1")
    }

    /// The PCRLB along the nominal (noise-free) truth: the bound's form without the
    /// expectation over truth trajectories.
    pub fn nominal_pcrlb(&self) -> Result<Vec<metrics::PcrlbSample>> {
        let nominal = truth::nominal_trajectory(&self.truth_motion, &self.target0, &self.times);
        let sensors: Vec<Vector2<f64>> = self.geometry.truth.iter().map(|p| p.position).collect();
        let info = metrics::bearing_information_terms(&nominal, &sensors, self.bearing_sd)?;
        metrics::pcrlb_recursion(
            &self.initial_information()?,
            &self.truth_motion,
            &self.times,
            &nominal,
            &info,
        )
    }
}
