//! `Engagement` (the draws of a study's runs, for a user's own tracker), `measure` and
//! `track`.

use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use towed_tma::engagement::{Engagement, registry};
use towed_tma::metrics::{self, RunMetrics};
use towed_tma::recorded::{self, PriorPins, RecordedBearings, SensorChoice, plausibility};
use towed_tma::sensor::SensorModel;
use towed_tma::tracking::{NearlyConstantVelocity, TrackPoint};

use crate::scenario::PyScenario;
use crate::study::user_track;
use crate::{array2, array3, bad_arg, py_err};

fn sensor_model(arg: &str, name: &str) -> PyResult<SensorModel> {
    SensorModel::from_name(name).ok_or_else(|| {
        bad_arg(
            arg,
            format!(
                "unknown sensor model '{name}' (allowed: {})",
                SensorModel::ALL.map(|m| m.name()).join(", ")
            ),
        )
    })
}

/// A scenario's engagement: the sample times, the sensor geometry, the truth and filter
/// motion models, the bearing noise, the prior and the track-loss rule, from which every run
/// of a study is drawn.
#[pyclass(name = "Engagement", module = "towed_tma._native", frozen)]
pub struct PyEngagement {
    e: Engagement,
}

/// A track's arrays and, when it could be scored, its metrics, into `d`.
fn track_into<'py>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    track: &[TrackPoint<1>],
    metrics: Option<&RunMetrics>,
) -> PyResult<()> {
    let means: Vec<f64> = track
        .iter()
        .flat_map(|p| p.state.mean.iter().copied().collect::<Vec<_>>())
        .collect();
    // nalgebra is column-major; the covariances are symmetric, but write them row-major.
    let covs: Vec<f64> = track
        .iter()
        .flat_map(|p| {
            let c = p.state.cov;
            (0..4)
                .flat_map(move |i| (0..4).map(move |j| c[(i, j)]))
                .collect::<Vec<_>>()
        })
        .collect();
    d.set_item(
        "t_s",
        PyArray1::from_vec(py, track.iter().map(|p| p.t_s).collect()),
    )?;
    d.set_item("means", array2(py, means, 4)?)?;
    d.set_item("covs", array3(py, covs, 4)?)?;
    if let Some(m) = metrics {
        let col = |f: &dyn Fn(&metrics::SampleMetrics) -> f64| -> Vec<f64> {
            m.samples.iter().map(f).collect()
        };
        d.set_item("pos_err_m", PyArray1::from_vec(py, col(&|s| s.pos_err_m)))?;
        d.set_item(
            "vel_err_mps",
            PyArray1::from_vec(py, col(&|s| s.vel_err_mps)),
        )?;
        d.set_item("nees", PyArray1::from_vec(py, col(&|s| s.nees)))?;
        d.set_item(
            "nis",
            PyArray1::from_vec(py, col(&|s| s.nis.unwrap_or(f64::NAN))),
        )?;
        d.set_item("lost", m.lost)?;
    }
    Ok(())
}

#[pymethods]
impl PyEngagement {
    #[new]
    fn new(py: Python<'_>, scenario: &PyScenario) -> PyResult<PyEngagement> {
        let sc = &scenario.sc;
        let e = py
            .detach(|| Engagement::from_scenario(sc))
            .map_err(|e| py_err(Some("scenario"), e))?;
        Ok(PyEngagement { e })
    }

    /// The sample times, s.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.e.times.clone())
    }

    /// The bearing noise standard deviation, rad.
    #[getter]
    fn bearing_sd_rad(&self) -> f64 {
        self.e.bearing_sd
    }

    /// The trackers' process noise intensity `q`, m^2/s^3 (nearly constant velocity).
    #[getter]
    fn process_noise_m2_s3(&self) -> f64 {
        self.e.filter_motion.q
    }

    /// The track-loss threshold on the final position error, m.
    #[getter]
    fn track_loss_m(&self) -> f64 {
        self.e.loss.threshold_m
    }

    /// The trackers' transition matrix `F(dt)` (state x, y, vx, vy).
    fn transition<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let f = NearlyConstantVelocity::transition(dt);
        array2(py, (0..16).map(|k| f[(k / 4, k % 4)]).collect(), 4)
    }

    /// The trackers' process noise covariance `Q(dt)`.
    fn process_noise<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let q = self.e.filter_motion.noise(dt);
        array2(py, (0..16).map(|k| q[(k / 4, k % 4)]).collect(), 4)
    }

    /// Run `run` of a study with seed `seed`, as the harness draws it: the truth, the
    /// bearings (measured at the true sensor), the true sensor positions and, for every
    /// sensor model of `sensors` (comma-separated), the sensor positions a tracker is told
    /// and the prior it starts from.
    fn run<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
        run: u64,
        sensors: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let models = towed_tma::sensor::parse_models(sensors, "sensors")
            .map_err(|e| py_err(Some("sensors"), e))?;
        let e = &self.e;
        let draw = py
            .detach(|| e.draw_run(seed, run))
            .map_err(|err| py_err(None, err))?;
        let d = PyDict::new(py);
        d.set_item("seed", seed)?;
        d.set_item("run", run)?;
        d.set_item("t_s", PyArray1::from_vec(py, e.times.clone()))?;
        d.set_item(
            "truth",
            array2(
                py,
                draw.truth
                    .iter()
                    .flat_map(|x| x.iter().copied().collect::<Vec<_>>())
                    .collect(),
                4,
            )?,
        )?;
        d.set_item(
            "bearings_rad",
            PyArray1::from_vec(py, draw.bearings.clone()),
        )?;
        d.set_item("bearing_sd_rad", e.bearing_sd)?;
        d.set_item(
            "true_sensor",
            array2(
                py,
                e.geometry
                    .truth
                    .iter()
                    .flat_map(|p| [p.position.x, p.position.y])
                    .collect(),
                2,
            )?,
        )?;
        let per = PyDict::new(py);
        for m in models {
            let s = PyDict::new(py);
            let poses = e.geometry.poses(m);
            s.set_item(
                "positions",
                array2(
                    py,
                    poses
                        .iter()
                        .flat_map(|p| [p.position.x, p.position.y])
                        .collect(),
                    2,
                )?,
            )?;
            let prior = e.prior_for(&draw, m).map_err(|err| py_err(None, err))?;
            let pd = PyDict::new(py);
            pd.set_item("range_m", prior.range_m)?;
            pd.set_item("range_sd_m", prior.range_sd_m)?;
            pd.set_item("speed_mps", prior.speed_mps)?;
            pd.set_item("speed_sd_mps", prior.speed_sd_mps)?;
            pd.set_item("course_sd_rad", prior.course_sd_rad)?;
            pd.set_item("bearing_sd_rad", prior.bearing_sd_rad)?;
            s.set_item("prior", pd)?;
            let x0 = prior
                .initiate(draw.bearings[0], &poses[0].position)
                .map_err(|err| py_err(None, err))?;
            s.set_item(
                "x0",
                PyArray1::from_vec(py, x0.mean.iter().copied().collect()),
            )?;
            s.set_item(
                "P0",
                array2(py, (0..16).map(|k| x0.cov[(k / 4, k % 4)]).collect(), 4)?,
            )?;
            per.set_item(m.name(), s)?;
        }
        d.set_item("sensors", per)?;
        Ok(d)
    }

    /// The built-in tracker `filter` told the sensor position by `sensor` on run `run` of
    /// seed `seed`: its track (t_s, means, covs) and its metrics (pos_err_m, vel_err_mps,
    /// nees, nis, lost), or `failed` with the filter's message.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
        run: u64,
        filter: &str,
        sensor: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let model = sensor_model("sensor", sensor)?;
        let e = &self.e;
        let tracker = e
            .builtin(filter)
            .map_err(|err| py_err(Some("filter"), err))?;
        let (track, res) = py
            .detach(|| {
                let draw = e.draw_run(seed, run)?;
                let mut track = Vec::with_capacity(e.samples());
                let res = e
                    .track(&draw, tracker, model, &mut track)
                    .map_err(towed_tma::Error::from)
                    .and_then(|()| metrics::evaluate_run(&track, &draw.truth, &e.loss));
                Ok::<_, towed_tma::Error>((track, res))
            })
            .map_err(|err| py_err(None, err))?;
        let d = PyDict::new(py);
        match &res {
            Ok(m) => track_into(py, &d, &track, Some(m))?,
            Err(err) => {
                track_into(py, &d, &track, None)?;
                d.set_item("failed", err.to_string())?;
                d.set_item("lost", true)?;
            }
        }
        Ok(d)
    }

    /// A user's track of run `run` of seed `seed` scored with the study's metrics:
    /// `means` (n, 4), `covs` (n, 4, 4), `nis` (n,) optional (entry 0 is ignored: the
    /// initial estimate has no update). Gives pos_err_m, vel_err_mps, nees, nis and lost.
    #[pyo3(signature = (seed, run, means, covs, nis=None))]
    fn score_run<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
        run: u64,
        means: PyReadonlyArray2<'py, f64>,
        covs: PyReadonlyArray3<'py, f64>,
        nis: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let e = &self.e;
        let track = user_track(&e.times, means, covs, nis, "means")?;
        let m = py
            .detach(|| {
                let draw = e.draw_run(seed, run)?;
                metrics::evaluate_run(&track, &draw.truth, &e.loss)
            })
            // The covariances are the user's input: one that is not positive definite is
            // a bad argument, not a numerical failure of the library.
            .map_err(|err| bad_arg("covs", err))?;
        let d = PyDict::new(py);
        track_into(py, &d, &track, Some(&m))?;
        Ok(d)
    }
}

/// `towed-tma measure`'s CSV: run `run` of seed `seed`'s bearings and truth.
#[pyfunction]
#[pyo3(signature = (scenario, seed, run, with_sensor))]
fn measure_csv(
    py: Python<'_>,
    scenario: &PyScenario,
    seed: u64,
    run: u64,
    with_sensor: bool,
) -> PyResult<String> {
    let sc = &scenario.sc;
    py.detach(|| {
        let e = Engagement::from_scenario(sc)?;
        let draw = e.draw_run(seed, run)?;
        Ok(recorded::measure_csv(&e, &draw, with_sensor))
    })
    .map_err(|e| py_err(None, e))
}

/// `towed-tma track`'s CSV and its warnings: the built-in tracker `filter` on the recorded
/// bearings `text` (a bearings CSV called `name` in messages); `sensor` one of ship, wake,
/// cable, recorded, or none for the CLI's default (recorded when the file has sensor
/// columns, else cable). The warnings are the CLI's: the ship track's extension, and the
/// library's unit plausibility checks (`strict`: those are an error instead, as `--strict`).
#[pyfunction]
#[pyo3(signature = (scenario, text, name, filter, sensor, prior_range_m, prior_speed_kn,
                    bearing_sigma_deg, strict))]
#[allow(clippy::too_many_arguments)]
fn track_csv(
    py: Python<'_>,
    scenario: &PyScenario,
    text: &str,
    name: &str,
    filter: &str,
    sensor: Option<&str>,
    prior_range_m: Option<f64>,
    prior_speed_kn: Option<f64>,
    bearing_sigma_deg: Option<f64>,
    strict: bool,
) -> PyResult<(String, Vec<String>)> {
    let sc = &scenario.sc;
    let input = RecordedBearings::parse(text, name).map_err(|e| py_err(Some("bearings"), e))?;
    let sensor = match sensor {
        Some("recorded") => SensorChoice::Recorded,
        Some(s) => SensorChoice::Model(sensor_model("sensor", s).map_err(|_| {
            bad_arg(
                "sensor",
                format!("unknown sensor '{s}' (allowed: ship, wake, cable, recorded)"),
            )
        })?),
        None if input.sensor.is_some() => SensorChoice::Recorded,
        None => SensorChoice::Model(SensorModel::Cable),
    };
    for (arg, v) in [
        ("prior_range_m", prior_range_m),
        ("prior_speed_kn", prior_speed_kn),
    ] {
        if let Some(x) = v
            && !(x.is_finite() && x > 0.0)
        {
            return Err(bad_arg(
                arg,
                format!("must be a finite number > 0 (got {x})"),
            ));
        }
    }
    if let Some(x) = bearing_sigma_deg
        && !(x.is_finite() && x > 0.0 && x < 90.0)
    {
        return Err(bad_arg(
            "bearing_sigma_deg",
            format!("must be a standard deviation in (0, 90) degrees (got {x})"),
        ));
    }
    let pins = PriorPins {
        range_m: prior_range_m,
        speed_kn: prior_speed_kn,
        bearing_sigma_deg,
    };
    let tracker = registry::builtin_tracker(filter, sc).map_err(|e| py_err(Some("filter"), e))?;
    let strict_err = |findings: &[plausibility::Implausible]| -> PyResult<()> {
        match findings.first() {
            Some(first) if strict => {
                let all: Vec<&str> = findings.iter().map(|f| f.message.as_str()).collect();
                Err(bad_arg(
                    "bearings",
                    format!(
                        "{}: {}: {} (strict: nothing returned)",
                        input.name,
                        first.column,
                        all.join("; ")
                    ),
                ))
            }
            _ => Ok(()),
        }
    };
    let mut warnings = Vec::new();
    if input.ship.is_none()
        && matches!(sensor, SensorChoice::Model(_))
        && !sc.ship.beyond_track.is_refuse()
    {
        let (t0, t1) = recorded::scenario_ship_span(&input);
        if let Some(ext) = sc
            .ship_track_extension(t0, t1)
            .map_err(|e| py_err(Some("scenario"), e))?
        {
            warnings.push(ext.to_string());
        }
    }
    let mut findings = plausibility::input_checks(sc, &input);
    strict_err(&findings)?;
    let (t, more) = py
        .detach(|| {
            let t = recorded::track_recorded(sc, &input, tracker.as_ref(), sensor, pins)?;
            let more = plausibility::run_checks(sc, &input, tracker.as_ref(), sensor, pins, &t)?;
            Ok((t, more))
        })
        .map_err(|e| py_err(None, e))?;
    findings.extend(more);
    strict_err(&findings)?;
    warnings.extend(
        findings
            .iter()
            .map(|f| format!("{}: {}: {}", input.name, f.column, f.message)),
    );
    Ok((recorded::track_csv(&t), warnings))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEngagement>()?;
    m.add_function(wrap_pyfunction!(measure_csv, m)?)?;
    m.add_function(wrap_pyfunction!(track_csv, m)?)?;
    Ok(())
}
