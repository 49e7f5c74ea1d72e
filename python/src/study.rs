//! `mc`, `merge`, the study report, and `score`: a user's per-run estimates scored as a row
//! of a study beside the built-in trackers.

use std::collections::HashMap;
use std::path::PathBuf;

use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;

use towed_tma::engagement::{Engagement, registry};
use towed_tma::montecarlo::{self, StudyReport, StudySpec};
use towed_tma::sensor::SensorModel;
use towed_tma::tracking::{
    BearingMeasurement, FilterFailure, GaussianState, Innovation, TrackContext, TrackPoint,
    Tracker, TrackerRun,
};

use crate::scenario::PyScenario;
use crate::{bad_arg, py_err};

/// A study's results: what `towed-tma mc` prints and writes.
#[pyclass(name = "StudyReport", module = "towed_tma._native", frozen)]
pub struct PyStudy {
    report: StudyReport,
}

#[pymethods]
impl PyStudy {
    /// `summary.csv` as text.
    fn summary_csv(&self) -> String {
        self.report.summary_csv()
    }

    /// `per_step.csv` as text.
    fn per_step_csv(&self) -> String {
        self.report.per_step_csv()
    }

    /// The table `towed-tma mc` prints.
    fn table(&self) -> String {
        montecarlo::summary_table(&self.report)
    }

    /// Writes `per_step.csv`, `summary.csv` and `study.toml` into `dir` (the directory
    /// `towed-tma mc --out` writes, which `merge` reads).
    fn write(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        py.detach(|| montecarlo::write_study(&dir, &self.report))
            .map_err(|e| py_err(Some("out"), e))
    }

    /// The study's seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.report.spec.seed
    }

    /// The runs of this (shard of the) study, as (start, stop).
    #[getter]
    fn runs(&self) -> (u64, u64) {
        (self.report.spec.runs.start, self.report.spec.runs.end)
    }

    /// The scenario the study ran.
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario {
            sc: self.report.scenario.clone(),
        }
    }
}

fn sensor_list(sensors: &str) -> PyResult<Vec<SensorModel>> {
    towed_tma::sensor::parse_models(sensors, "sensors").map_err(|e| py_err(Some("sensors"), e))
}

/// `towed-tma mc`: `filters` and `sensors` comma-separated, `threads` 0 for all cores,
/// `shard` (i, k) 1-based, `out` the directory to write (as `mc --out`), or none.
#[pyfunction]
#[pyo3(signature = (scenario, runs, seed, filters, sensors, threads, shard, out, plan))]
#[allow(clippy::too_many_arguments)]
fn mc(
    py: Python<'_>,
    scenario: &PyScenario,
    runs: u64,
    seed: u64,
    filters: &str,
    sensors: &str,
    threads: usize,
    shard: Option<(u64, u64)>,
    out: Option<PathBuf>,
    plan: bool,
) -> PyResult<PyStudy> {
    // The checks and their order are the CLI's (src/cli/mc.rs).
    let filters =
        registry::parse_tracker_list(filters, "filters").map_err(|e| py_err(Some("filters"), e))?;
    let sensors = sensor_list(sensors)?;
    if runs == 0 {
        return Err(bad_arg("runs", "must be at least 1"));
    }
    let range = match shard {
        Some((i, k)) => {
            montecarlo::shard_range(runs, i, k).map_err(|e| py_err(Some("shard"), e))?
        }
        None => 0..runs,
    };
    let sc = &scenario.sc;
    let report = py.detach(|| {
        let engagement = Engagement::from_scenario(sc)?;
        if let Some(o) = &out {
            montecarlo::prepare_out_dir(o)?;
        }
        let spec = StudySpec {
            seed,
            runs: range,
            filters,
            sensors,
            plan,
        };
        let closed = if plan {
            Some(montecarlo::ClosedLoop::new(sc)?)
        } else {
            None
        };
        let accum =
            montecarlo::run_study_closed(&engagement, &spec, closed.as_ref(), threads, &|_| {})?;
        let report = StudyReport::new(&engagement, sc, &spec, accum)?;
        if let Some(o) = &out {
            montecarlo::write_study(o, &report)?;
        }
        Ok(report)
    });
    let report = report.map_err(|e| py_err(None, e))?;
    Ok(PyStudy { report })
}

/// `towed-tma merge`: the shard directories' studies merged into the unsharded study's.
#[pyfunction]
fn merge(py: Python<'_>, dirs: Vec<PathBuf>) -> PyResult<PyStudy> {
    if dirs.is_empty() {
        return Err(bad_arg("dirs", "merge needs at least one study directory"));
    }
    let (report, _) = py
        .detach(|| montecarlo::merge_dirs(&dirs))
        .map_err(|e| py_err(Some("dirs"), e))?;
    Ok(PyStudy { report })
}

/// One run of a user's tracker as the harness sees it: the points, or a failure.
type Replayed = Option<Vec<TrackPoint<1>>>;

/// A user's estimates replayed as a [`Tracker`]: for each sensor model and run, the track
/// the user computed. The harness runs it like any tracker, so its row gets exactly the
/// study's metrics (RMSE, NEES, NIS, loss) and paired comparisons. The run is known from
/// the context's stream; the sensor model from the sensor positions of the measurements,
/// which are the engagement's poses of that model, bit for bit.
struct Replay {
    name: String,
    seed: u64,
    first_run: u64,
    /// Per sensor model (in the study's order): its poses, and per run its track.
    tracks: Vec<(SensorModel, Vec<nalgebra::Vector2<f64>>, Vec<Replayed>)>,
}

impl Replay {
    fn failure(&self, t_s: f64, message: String) -> FilterFailure {
        FilterFailure {
            step: 0,
            t_s,
            error: towed_tma::Error::invalid("score", "estimates", message),
        }
    }
}

struct NoRun;

impl TrackerRun for NoRun {
    fn step(&mut self, _m: &BearingMeasurement) -> towed_tma::Result<()> {
        unreachable!("a replayed tracker runs whole runs only")
    }
    fn summary(&self) -> GaussianState {
        unreachable!("a replayed tracker runs whole runs only")
    }
    fn innovation(&self) -> Option<Innovation<1>> {
        None
    }
}

impl Tracker for Replay {
    fn name(&self) -> &str {
        &self.name
    }

    fn start<'a>(
        &'a self,
        _ctx: TrackContext<'a>,
        _first: &BearingMeasurement,
    ) -> towed_tma::Result<Box<dyn TrackerRun + 'a>> {
        let _ = NoRun;
        Err(towed_tma::Error::invalid(
            "score",
            "estimates",
            "a user's estimates are replayed whole runs at a time",
        ))
    }

    fn run_into(
        &self,
        ctx: TrackContext<'_>,
        bearings: &[BearingMeasurement],
        out: &mut Vec<TrackPoint<1>>,
    ) -> Result<(), FilterFailure> {
        out.clear();
        let t0 = bearings.first().map_or(f64::NAN, |b| b.t_s);
        if ctx.stream.seed != self.seed || ctx.stream.run < self.first_run {
            return Err(self.failure(t0, format!("no estimates for run {}", ctx.stream.run)));
        }
        let i = (ctx.stream.run - self.first_run) as usize;
        let found = self.tracks.iter().find(|(_, poses, _)| {
            bearings.len() <= poses.len()
                && bearings
                    .iter()
                    .zip(poses)
                    .all(|(b, p)| b.model.sensor == *p)
        });
        let Some((_, _, runs)) = found else {
            return Err(self.failure(t0, "no estimates for this sensor model".to_string()));
        };
        match runs.get(i) {
            Some(Some(points)) => {
                out.extend_from_slice(&points[..bearings.len()]);
                Ok(())
            }
            Some(None) => Err(FilterFailure {
                step: 0,
                t_s: t0,
                error: towed_tma::Error::NonFinite {
                    context: format!("{}: the user's tracker failed on this run", self.name),
                },
            }),
            None => Err(self.failure(t0, format!("no estimates for run {}", ctx.stream.run))),
        }
    }
}

/// One run's track from `(means (n, 4), covs (n, 4, 4), nis (n,) or None)` at `times`.
pub(crate) fn user_track(
    times: &[f64],
    means: PyReadonlyArray2<'_, f64>,
    covs: PyReadonlyArray3<'_, f64>,
    nis: Option<PyReadonlyArray1<'_, f64>>,
    arg: &str,
) -> PyResult<Vec<TrackPoint<1>>> {
    let n = times.len();
    if means.shape() != [n, 4] {
        return Err(bad_arg(
            arg,
            format!("means must have shape ({n}, 4) (got {:?})", means.shape()),
        ));
    }
    if covs.shape() != [n, 4, 4] {
        return Err(bad_arg(
            arg,
            format!("covs must have shape ({n}, 4, 4) (got {:?})", covs.shape()),
        ));
    }
    let m = means.as_array();
    let c = covs.as_array();
    let nis = match &nis {
        Some(v) if v.shape() != [n] => {
            return Err(bad_arg(
                arg,
                format!("nis must have shape ({n},) (got {:?})", v.shape()),
            ));
        }
        Some(v) => Some(v.as_array()),
        None => None,
    };
    Ok((0..n)
        .map(|k| {
            let mean = towed_tma::tracking::StateVector::from_fn(|i, _| m[[k, i]]);
            let cov = towed_tma::tracking::StateMatrix::from_fn(|i, j| c[[k, i, j]]);
            // Only the NIS of an innovation enters the metrics.
            let innovation = nis.as_ref().filter(|_| k > 0).map(|v| Innovation {
                value: nalgebra::Vector1::new(f64::NAN),
                cov: nalgebra::Matrix1::new(f64::NAN),
                nis: v[k],
            });
            TrackPoint {
                t_s: times[k],
                state: GaussianState { mean, cov },
                innovation,
            }
        })
        .collect())
}

/// Scores a user's estimates as the row `name` of a study beside the built-in `filters`, on
/// the study's draws of `runs` (start, stop) of `seed`: `estimates` maps each sensor model of
/// `sensors` to one entry per run, `None` for a run the user's tracker failed on, else
/// `(means, covs, nis)`.
#[pyfunction]
#[pyo3(signature = (scenario, estimates, name, seed, runs, filters, sensors, threads))]
#[allow(clippy::too_many_arguments)]
fn score(
    py: Python<'_>,
    scenario: &PyScenario,
    estimates: HashMap<String, Vec<Option<Bound<'_, PyAny>>>>,
    name: String,
    seed: u64,
    runs: (u64, u64),
    filters: &str,
    sensors: &str,
    threads: usize,
) -> PyResult<PyStudy> {
    let builtins: Vec<String> = if filters.trim().is_empty() {
        Vec::new()
    } else {
        registry::parse_tracker_list(filters, "filters").map_err(|e| py_err(Some("filters"), e))?
    };
    let sensors = sensor_list(sensors)?;
    if runs.1 <= runs.0 {
        return Err(bad_arg("runs", "a study needs at least one run"));
    }
    if registry::builtin(&name).is_some() || builtins.contains(&name) {
        return Err(bad_arg(
            "name",
            format!(
                "'{name}' is a built-in tracker's name: give the estimates a name of their own"
            ),
        ));
    }
    let sc = &scenario.sc;
    let engagement = py
        .detach(|| Engagement::from_scenario(sc))
        .map_err(|e| py_err(Some("scenario"), e))?;
    let nruns = (runs.1 - runs.0) as usize;
    let mut tracks = Vec::new();
    for s in &sensors {
        let Some(per_run) = estimates.get(s.name()) else {
            return Err(bad_arg(
                "estimates",
                format!("no estimates for sensor model '{}'", s.name()),
            ));
        };
        if per_run.len() != nruns {
            return Err(bad_arg(
                "estimates",
                format!(
                    "'{}' has {} runs for the {nruns} runs {}..{}",
                    s.name(),
                    per_run.len(),
                    runs.0,
                    runs.1
                ),
            ));
        }
        let mut replayed = Vec::with_capacity(nruns);
        for entry in per_run {
            replayed.push(match entry {
                None => None,
                Some(obj) => {
                    let (means, covs, nis): (
                        PyReadonlyArray2<'_, f64>,
                        PyReadonlyArray3<'_, f64>,
                        Option<PyReadonlyArray1<'_, f64>>,
                    ) = obj.extract().map_err(|_| {
                        bad_arg(
                            "estimates",
                            "each run is None or a tuple (means (n, 4), covs (n, 4, 4), nis (n,) or None) of float64 arrays",
                        )
                    })?;
                    Some(user_track(&engagement.times, means, covs, nis, "estimates")?)
                }
            });
        }
        let poses = engagement
            .geometry
            .poses(*s)
            .iter()
            .map(|p| p.position)
            .collect();
        tracks.push((*s, poses, replayed));
    }
    let replay = Replay {
        name: name.clone(),
        seed,
        first_run: runs.0,
        tracks,
    };
    let mut filters = builtins;
    filters.push(name);
    let spec = StudySpec {
        seed,
        runs: runs.0..runs.1,
        filters,
        sensors,
        plan: false,
    };
    let report = py
        .detach(|| {
            let accum =
                montecarlo::run_study_with(&engagement, &spec, &[&replay], None, threads, &|_| {})?;
            StudyReport::new(&engagement, sc, &spec, accum)
        })
        .map_err(|e| py_err(None, e))?;
    Ok(PyStudy { report })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyStudy>()?;
    m.add_function(wrap_pyfunction!(mc, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(score, m)?)?;
    Ok(())
}
