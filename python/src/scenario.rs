//! `Scenario` and `simulate`.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyString, PyTuple};

use towed_tma::cable::{self, TowModel};
use towed_tma::report;
use towed_tma::scenario::{DragLaw, MethodName, Overrides, Scenario};

use crate::{bad_arg, py_err};

/// A validated scenario (the TOML file's content, defaults filled in).
#[pyclass(name = "Scenario", module = "towed_tma._native", frozen)]
#[derive(Clone)]
pub struct PyScenario {
    pub(crate) sc: Scenario,
}

#[pymethods]
impl PyScenario {
    /// Reads and validates a scenario file.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<PyScenario> {
        let sc = Scenario::from_path(&path).map_err(|e| py_err(Some("path"), e))?;
        Ok(PyScenario { sc })
    }

    /// The embedded seed-paper scenario (the CLI's default).
    #[staticmethod]
    fn paper() -> PyScenario {
        PyScenario {
            sc: Scenario::paper(),
        }
    }

    /// The embedded hull-mounted benchmark (`scenarios/hull-benchmark.toml`).
    #[staticmethod]
    fn hull_benchmark() -> PyScenario {
        PyScenario {
            sc: Scenario::hull_benchmark(),
        }
    }

    /// Parses and validates scenario text; `name` is used in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>"))]
    fn from_toml(text: &str, name: &str) -> PyResult<PyScenario> {
        let sc = Scenario::from_toml_str(text, name).map_err(|e| py_err(Some("text"), e))?;
        Ok(PyScenario { sc })
    }

    /// The scenario as TOML text (resolved: defaults filled in).
    fn to_toml(&self) -> String {
        self.sc.to_toml()
    }

    /// The scenario's `name`, if it has one.
    #[getter]
    fn name(&self) -> Option<String> {
        self.sc.name.clone()
    }

    /// Where the scenario came from (a file name, or `<embedded ...>`).
    #[getter]
    fn source(&self) -> String {
        self.sc.source.name.clone()
    }

    /// A copy with the named values replaced (the flags of `towed-tma simulate`), validated.
    #[pyo3(signature = (*, cable_links=None, array_links=None, drag=None, added_mass=None,
                        method=None, dimensions=None, tol=None, dt_s=None, every_s=None,
                        duration_s=None))]
    #[allow(clippy::too_many_arguments)]
    fn replace(
        &self,
        cable_links: Option<usize>,
        array_links: Option<usize>,
        drag: Option<&str>,
        added_mass: Option<f64>,
        method: Option<&str>,
        dimensions: Option<u8>,
        tol: Option<f64>,
        dt_s: Option<f64>,
        every_s: Option<f64>,
        duration_s: Option<f64>,
    ) -> PyResult<PyScenario> {
        let drag = drag
            .map(|d| {
                DragLaw::from_name(d).ok_or_else(|| {
                    bad_arg(
                        "drag",
                        format!("unknown drag law '{d}' (allowed: morison, paper)"),
                    )
                })
            })
            .transpose()?;
        let method = method
            .map(|m| {
                MethodName::from_name(m).ok_or_else(|| {
                    bad_arg(
                        "method",
                        format!(
                            "unknown integration method '{m}' (allowed: adaptive, dopri5, implicit, rk4)"
                        ),
                    )
                })
            })
            .transpose()?;
        positive("tol", tol)?;
        positive("dt_s", dt_s)?;
        positive("every_s", every_s)?;
        positive("duration_s", duration_s)?;
        if let Some(ca) = added_mass
            && !(ca.is_finite() && ca >= 0.0)
        {
            return Err(bad_arg(
                "added_mass",
                format!("must be a finite number >= 0 (got {ca})"),
            ));
        }
        for (arg, v) in [("cable_links", cable_links), ("array_links", array_links)] {
            if let Some(n) = v
                && !(1..=100_000).contains(&n)
            {
                return Err(bad_arg(arg, format!("must be in 1..=100000 (got {n})")));
            }
        }
        let mut sc = self.sc.clone();
        Overrides {
            cable_links,
            array_links,
            drag,
            added_mass,
            method,
            dimensions,
            tol,
            dt_s,
            every_s,
            duration_s,
        }
        .apply(&mut sc);
        sc.validate().map_err(|e| py_err(None, e))?;
        Ok(PyScenario { sc })
    }

    /// A copy with one field of the scenario's TOML replaced: `field` a dotted path
    /// (`tracker.prior_range_m`, `cable.sections[1].links`), `value` a bool, int, float, str
    /// or a list of them. Any field the scenario file has can be set, present or future.
    fn set(&self, field: &str, value: &Bound<'_, PyAny>) -> PyResult<PyScenario> {
        let mut table: toml::Table = self
            .sc
            .to_toml()
            .parse()
            .map_err(|e| bad_arg("field", format!("scenario TOML: {e}")))?;
        let v = to_toml_value(value)?;
        set_path(&mut table, field, v)?;
        let text = toml::to_string(&table).map_err(|e| bad_arg("value", e))?;
        let mut sc =
            Scenario::from_toml_str(&text, &self.sc.source.name).map_err(|e| py_err(None, e))?;
        sc.source = self.sc.source.clone();
        Ok(PyScenario { sc })
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, source={:?})",
            self.sc.name.as_deref().unwrap_or(""),
            self.sc.source.name
        )
    }

    /// Equal content (the resolved TOML), wherever the two came from.
    fn __eq__(&self, other: &PyScenario) -> bool {
        self.sc.to_toml() == other.sc.to_toml()
    }
}

fn positive(arg: &str, v: Option<f64>) -> PyResult<()> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => Err(bad_arg(
            arg,
            format!("must be a finite number > 0 (got {x})"),
        )),
        _ => Ok(()),
    }
}

fn to_toml_value(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        Ok(toml::Value::Boolean(v.extract()?))
    } else if v.is_instance_of::<PyInt>() {
        Ok(toml::Value::Integer(v.extract()?))
    } else if v.is_instance_of::<PyFloat>() {
        Ok(toml::Value::Float(v.extract()?))
    } else if v.is_instance_of::<PyString>() {
        Ok(toml::Value::String(v.extract()?))
    } else if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.extract()?;
        Ok(toml::Value::Array(
            items.iter().map(to_toml_value).collect::<PyResult<_>>()?,
        ))
    } else {
        Err(bad_arg(
            "value",
            format!(
                "must be a bool, int, float, str or a list of them (got {})",
                v.get_type().name()?
            ),
        ))
    }
}

/// Sets `path` (`a.b[2].c`) in `table`, creating missing tables on the way.
fn set_path(table: &mut toml::Table, path: &str, v: toml::Value) -> PyResult<()> {
    let bad = |m: String| bad_arg("field", format!("'{path}': {m}"));
    let mut segs: Vec<(String, Option<usize>)> = Vec::new();
    for s in path.split('.') {
        let (key, idx) = match s.split_once('[') {
            Some((k, rest)) => {
                let i = rest
                    .strip_suffix(']')
                    .and_then(|i| i.parse::<usize>().ok())
                    .ok_or_else(|| bad(format!("bad index in '{s}'")))?;
                (k, Some(i))
            }
            None => (s, None),
        };
        if key.is_empty() {
            return Err(bad("empty key".to_string()));
        }
        segs.push((key.to_string(), idx));
    }
    let mut cur = table;
    let last = segs.len() - 1;
    for (n, (key, idx)) in segs.into_iter().enumerate() {
        if n == last && idx.is_none() {
            cur.insert(key, v);
            return Ok(());
        }
        let entry = cur
            .entry(key.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let entry = match idx {
            Some(i) => {
                let arr = entry
                    .as_array_mut()
                    .ok_or_else(|| bad(format!("'{key}' is not an array")))?;
                let len = arr.len();
                let item = arr
                    .get_mut(i)
                    .ok_or_else(|| bad(format!("'{key}' has {len} entries (index {i})")))?;
                if n == last {
                    *item = v;
                    return Ok(());
                }
                item
            }
            None => entry,
        };
        cur = entry
            .as_table_mut()
            .ok_or_else(|| bad(format!("'{key}' is not a table")))?;
    }
    Ok(())
}

/// `towed-tma simulate`'s CSV: the towed system behind the ship (model `cable` or `wake`),
/// with every node's position when `nodes`.
#[pyfunction]
#[pyo3(signature = (scenario, model = "cable", nodes = false))]
fn simulate_csv(
    py: Python<'_>,
    scenario: &PyScenario,
    model: &str,
    nodes: bool,
) -> PyResult<String> {
    let kind = match model {
        "cable" => TowModel::Cable,
        "wake" => TowModel::Wake,
        m => {
            return Err(bad_arg(
                "model",
                format!("unknown position model '{m}' (allowed: cable, wake)"),
            ));
        }
    };
    let sc = &scenario.sc;
    // The calls of `towed-tma simulate` (src/cli/simulate.rs).
    py.detach(|| {
        let cable_model = sc.cable_model()?;
        let ship = sc.trajectory()?;
        let times = sc.try_output_times()?;
        let settings = sc.integrator_settings();
        let track = match kind {
            TowModel::Cable => cable_model.track(ship.as_ref(), &times, &settings)?,
            TowModel::Wake => {
                let w = cable::array_track(
                    cable_model.planar(),
                    ship.as_ref(),
                    &times,
                    kind,
                    &settings,
                )?;
                cable::ArrayTrack3::from_planar(&w, &vec![0.0; times.len()])
            }
        };
        Ok(report::simulate_csv(&track, nodes))
    })
    .map_err(|e| py_err(None, e))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScenario>()?;
    m.add_function(wrap_pyfunction!(simulate_csv, m)?)?;
    Ok(())
}
