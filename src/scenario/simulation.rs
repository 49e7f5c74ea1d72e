//! `[simulation]`: the simulated span and the output interval of `simulate`.

use serde::{Deserialize, Serialize};

use super::{Scenario, Table};
use crate::error::Result;

/// Simulation span and output.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationSpec {
    /// Duration from t = 0, s (default 1800).
    pub duration_s: f64,
    /// Output interval of `simulate`, s (default 10).
    pub every_s: f64,
}

impl Default for SimulationSpec {
    fn default() -> Self {
        SimulationSpec {
            duration_s: 1800.0,
            every_s: 10.0,
        }
    }
}

impl SimulationSpec {
    pub(super) fn validate(&self, t: &Table) -> Result<()> {
        t.positive("duration_s", self.duration_s, "s")?;
        t.positive("every_s", self.every_s, "s")
    }
}

impl Scenario {
    /// Output times of `simulate`: 0, every, 2 every, ..., duration (the last always
    /// included).
    pub fn output_times(&self) -> Vec<f64> {
        let m = &self.simulation;
        regular_times(m.duration_s, m.every_s)
    }

    /// [`Scenario::output_times`] as a typed error ([`crate::Error::OutOfMemory`]) when
    /// memory for them cannot be reserved (a span allowed past its limit), rather than the
    /// allocator's abort.
    pub fn try_output_times(&self) -> Result<Vec<f64>> {
        let m = &self.simulation;
        try_regular_times(m.duration_s, m.every_s)
    }
}

/// Times `0, every, 2 every, ...` up to and including `duration`.
pub fn regular_times(duration: f64, every: f64) -> Vec<f64> {
    let n = (duration / every + 1e-9).floor() as usize;
    let mut t: Vec<f64> = (0..=n).map(|i| i as f64 * every).collect();
    if t.last()
        .is_some_and(|&l| duration - l > 1e-9 * duration.max(1.0))
    {
        t.push(duration);
    }
    t
}

/// [`regular_times`], the same values, with its memory reserved first: a typed error
/// ([`crate::Error::OutOfMemory`]) when it cannot be, or when `duration / every` is not a
/// representable count.
pub fn try_regular_times(duration: f64, every: f64) -> Result<Vec<f64>> {
    let count = (duration / every + 1e-9).floor() + 2.0;
    if count.is_nan() || count >= usize::MAX as f64 / 16.0 {
        return Err(crate::error::Error::OutOfMemory {
            what: "output times".to_string(),
            count,
            bytes: count * 8.0,
        });
    }
    let n = (duration / every + 1e-9).floor() as usize;
    let mut t = crate::limits::try_vec(n + 2, "output times")?;
    t.extend((0..=n).map(|i| i as f64 * every));
    if t.last()
        .is_some_and(|&l| duration - l > 1e-9 * duration.max(1.0))
    {
        t.push(duration);
    }
    Ok(t)
}
