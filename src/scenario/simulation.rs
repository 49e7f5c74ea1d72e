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
    /// included), lazily ([`RegularTimes`]).
    pub fn output_times(&self) -> RegularTimes {
        let m = &self.simulation;
        regular_times(m.duration_s, m.every_s)
    }

    /// [`Scenario::output_times`] collected, as a typed error ([`crate::Error::OutOfMemory`])
    /// when memory for them cannot be reserved (a span allowed past its limit), rather than
    /// the allocator's abort.
    pub fn try_output_times(&self) -> Result<Vec<f64>> {
        self.output_times().try_collect("output times")
    }
}

/// The times `0, every, 2 every, ..., n every` with `n = floor(duration / every + 1e-9)`,
/// then `duration` itself when it is more than `1e-9 max(duration, 1)` past `n every`:
/// produced one at a time, so that a span allowed past its limit (`duration_s = 1e11`, an
/// interval of `1e-9` s) needs no memory for them. The `i`-th time is `i as f64 * every`,
/// rounded once (never a running sum), so every consumer sees the same values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegularTimes {
    every: f64,
    /// `floor(duration / every + 1e-9)` as a float (the count of a grid beyond `usize`).
    grid: f64,
    /// The last index of the grid (saturated at `usize::MAX`).
    n: usize,
    /// The next index of the grid, `None` once the grid is done.
    next: Option<usize>,
    /// `duration`, when it ends the sequence after the grid (not yet produced).
    tail: Option<f64>,
    /// Whether `duration` ends the sequence after the grid (for [`RegularTimes::total`]).
    has_tail: bool,
}

impl RegularTimes {
    /// How many times the whole sequence holds, as a float (it may exceed `usize`).
    pub fn total(&self) -> f64 {
        self.grid + 1.0 + if self.has_tail { 1.0 } else { 0.0 }
    }

    /// The last time of the whole sequence (`duration` or the grid's last).
    pub fn last_time(&self) -> f64 {
        if self.has_tail {
            self.tail.unwrap_or(self.n as f64 * self.every)
        } else {
            self.n as f64 * self.every
        }
    }

    /// The times collected (the whole sequence when not yet advanced), with their memory
    /// reserved first: a typed error ([`crate::Error::OutOfMemory`], naming `what`) when it
    /// cannot be, or when the count is not representable.
    pub fn try_collect(self, what: &str) -> Result<Vec<f64>> {
        let count = self.grid + 2.0;
        if count.is_nan() || count >= usize::MAX as f64 / 16.0 {
            return Err(crate::error::Error::OutOfMemory {
                what: what.to_string(),
                count,
                bytes: count * 8.0,
            });
        }
        let mut t = crate::limits::try_vec(self.n + 2, what)?;
        t.extend(self);
        Ok(t)
    }
}

impl Iterator for RegularTimes {
    type Item = f64;

    fn next(&mut self) -> Option<f64> {
        if let Some(i) = self.next {
            self.next = if i < self.n { Some(i + 1) } else { None };
            return Some(i as f64 * self.every);
        }
        self.tail.take()
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let grid = self.next.map_or(Some(0), |i| (self.n - i).checked_add(1));
        let tail = usize::from(self.tail.is_some());
        match grid.and_then(|g| g.checked_add(tail)) {
            Some(k) => (k, Some(k)),
            None => (usize::MAX, None),
        }
    }
}

/// Times `0, every, 2 every, ...` up to and including `duration`, lazily: see
/// [`RegularTimes`].
pub fn regular_times(duration: f64, every: f64) -> RegularTimes {
    let grid = (duration / every + 1e-9).floor();
    let n = grid as usize;
    let last = n as f64 * every;
    let has_tail = duration - last > 1e-9 * duration.max(1.0);
    RegularTimes {
        every,
        grid,
        n,
        next: Some(0),
        tail: has_tail.then_some(duration),
        has_tail,
    }
}

/// [`regular_times`] collected, with its memory reserved first: a typed error
/// ([`crate::Error::OutOfMemory`]) when it cannot be, or when `duration / every` is not a
/// representable count.
pub fn try_regular_times(duration: f64, every: f64) -> Result<Vec<f64>> {
    regular_times(duration, every).try_collect("output times")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The collected form the times had before they were lazy (the reference the lazy
    /// sequence must reproduce bit for bit).
    fn eager(duration: f64, every: f64) -> Vec<f64> {
        let n = (duration / every + 1e-9).floor() as usize;
        let mut t: Vec<f64> = (0..=n).map(|i| i as f64 * every).collect();
        if t.last()
            .is_some_and(|&l| duration - l > 1e-9 * duration.max(1.0))
        {
            t.push(duration);
        }
        t
    }

    #[test]
    fn the_lazy_times_are_the_eager_ones_bit_for_bit() {
        for (d, e) in [
            (1800.0, 10.0),
            (1800.0, 240.0),
            (1800.0, 7.0),
            (0.3, 0.1),
            (1.0, 0.1),
            (100.0, 1e-3),
            (5.0, 10.0),
            (2.0 / 3.0, 1.0 / 3.0),
        ] {
            let lazy = regular_times(d, e);
            let want = eager(d, e);
            assert_eq!(lazy.total(), want.len() as f64, "{d} / {e}");
            assert_eq!(lazy.size_hint(), (want.len(), Some(want.len())));
            assert_eq!(lazy.last_time().to_bits(), want.last().unwrap().to_bits());
            let got: Vec<u64> = lazy.map(f64::to_bits).collect();
            let want: Vec<u64> = want.iter().map(|v| v.to_bits()).collect();
            assert_eq!(got, want, "{d} / {e}");
            assert_eq!(try_regular_times(d, e).unwrap().len(), want.len());
        }
    }

    #[test]
    fn an_absurd_span_costs_nothing_until_consumed() {
        let t = regular_times(1e11, 1e-9);
        assert!(t.total() >= 1e20, "{}", t.total());
        assert_eq!(t.size_hint(), (usize::MAX, None));
        let first: Vec<f64> = t.take(3).collect();
        assert_eq!(first, [0.0, 1e-9, 2e-9]);
        assert!(t.try_collect("output times").is_err());
    }
}
