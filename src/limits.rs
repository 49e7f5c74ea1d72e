//! Limits on the work a command is asked to do, estimated before it starts.
//!
//! A mistyped unit (milliseconds for seconds, an output interval of `1e-9` s) turns a
//! one-second job into one that runs for months or asks for more memory than the machine
//! has. Every command estimates its work first: simulated link-steps of the cable
//! integration, output values, Monte Carlo filter updates, particles. Each [`Estimate`] has a
//! generous default limit (tens of thousands of times the shipped scenarios' needs); beyond
//! it the command refuses at once with [`Error::TooLarge`], which states the estimate, how it
//! was formed, the limit, the likely unit slip and the flag that lifts the limit
//! ([`ALLOW_FLAG`]). With the flag the command starts and shows its progress.
//!
//! The estimates are lower bounds on the real work where the real work depends on the run
//! (an adaptive integrator takes more steps through a turn than on a straight leg), so the
//! limits never refuse a job because of a pessimistic guess. The constants below are the
//! limits; `docs/limits.md` lists them with the shipped scenarios' estimates.

use crate::error::{Error, Result};

/// The command-line flag that lifts every limit.
pub const ALLOW_FLAG: &str = "--allow-large";

/// Cable integration: link-steps (links x estimated steps). The embedded scenario needs
/// about 5e4; 1e10 is some half an hour of one core.
pub const LINK_STEPS: f64 = 1e10;

/// Output: values written (rows x columns). The embedded `simulate` writes about 2e3; 1e8
/// is about 1.5 GB of CSV text (written as it goes, to a temporary file renamed at the end).
pub const OUTPUT_VALUES: f64 = 1e8;

/// Monte Carlo: filter updates (runs x samples x filters x sensor models, twice with
/// `--plan`). The default study needs 8.1e5; 1e10 is hours to days of one core.
pub const FILTER_UPDATES: f64 = 1e10;

/// Particle filter: particles per filter (memory: about 100 bytes each per worker
/// thread). The default is 4096; 1e7 is about 1 GB per thread.
pub const PARTICLES: f64 = 1e7;

/// Particle filter: particle updates over a study (runs x samples x sensor models x
/// particles). 100,000 runs of the default pf need 3.7e10.
pub const PARTICLE_UPDATES: f64 = 1e12;

/// `steady`: links of the chain (its cost grows with them: about 6 us a link in 3-D, 1e6
/// links some 6 s). The embedded scenario has 26; one section holds at most 100,000, so
/// only many sections reach it.
pub const STEADY_LINKS: f64 = 1e6;

/// Input files read whole into memory (a bearings or cones file, a study's CSVs): bytes.
/// A bearings file of the embedded scenario is about 10 kB, a study's per_step.csv tens of
/// kB; 1e9 bytes is some 25 million bearings.
pub const INPUT_BYTES: f64 = 1e9;

/// The size of the input file `path` (`what`, e.g. `"track --bearings"`) against
/// [`INPUT_BYTES`]; `None` when its size cannot be read (its reader then says why).
pub fn input_file(path: &std::path::Path, what: &str) -> Option<Estimate> {
    let len = std::fs::metadata(path).ok()?.len() as f64;
    Some(Estimate {
        what: format!("{what}: {}", path.display()),
        unit: "bytes",
        value: len,
        limit: INPUT_BYTES,
        how: format!(
            "the file's size, read whole into memory: {} bytes",
            num(len)
        ),
        slip: "is it the file meant? (a bearings file of the embedded scenario is about 10 kB)"
            .to_string(),
    })
}

/// The fraction of its limit beyond which an estimate is a long job, worth a progress
/// display ([`Estimate::is_long`]): 1e7 link-steps or filter updates, some seconds of one
/// core (the shipped scenarios' commands are below it).
pub const LONG_FRACTION: f64 = 1e-3;

/// One estimated size of a job against its limit.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// What is estimated, e.g. `"cable integration"`.
    pub what: String,
    /// The unit of the estimate, e.g. `"link-steps"`.
    pub unit: &'static str,
    /// The estimate (may be infinite; never compared as NaN: NaN counts as over the limit).
    pub value: f64,
    /// The limit.
    pub limit: f64,
    /// How the estimate was formed, with the inputs' values, e.g. `"1e11 s x 26 links / 1 s
    /// per step"`.
    pub how: String,
    /// The likely slip, e.g. `"is [simulation] duration_s in milliseconds?"`.
    pub slip: String,
}

impl Estimate {
    /// Whether the estimate is over its limit (a NaN estimate is).
    pub fn exceeds(&self) -> bool {
        self.value.is_nan() || self.value > self.limit
    }

    /// Whether the job is long enough for a progress display: beyond [`LONG_FRACTION`] of
    /// its limit (NaN counts as long).
    pub fn is_long(&self) -> bool {
        self.value.is_nan() || self.value > LONG_FRACTION * self.limit
    }

    /// The one-line description: estimate, how, limit.
    pub fn describe(&self) -> String {
        format!(
            "{} of {:.3e} {} ({}; limit {:.0e})",
            self.what, self.value, self.unit, self.how, self.limit
        )
    }

    /// The refusal: [`Error::TooLarge`] naming the estimate, the limit, the slip and the
    /// flag.
    pub fn refusal(&self) -> Error {
        Error::TooLarge {
            what: self.what.clone(),
            message: format!(
                "the estimate is {:.3e} {} ({}), beyond the limit of {:.0e}; {}; {} lifts the \
                 limit",
                self.value, self.unit, self.how, self.limit, self.slip, ALLOW_FLAG
            ),
        }
    }
}

/// Checks every estimate: the first over its limit is refused unless `allow_large`; with
/// it, the ones over their limits are returned (for the caller to say so and to show
/// progress).
pub fn check(estimates: &[Estimate], allow_large: bool) -> Result<Vec<&Estimate>> {
    let over: Vec<&Estimate> = estimates.iter().filter(|e| e.exceeds()).collect();
    match over.first() {
        Some(e) if !allow_large => Err(e.refusal()),
        _ => Ok(over),
    }
}

/// `Vec::try_reserve_exact` of `n` elements as a typed error: [`Error::OutOfMemory`]
/// instead of the allocator's abort, for sizes a user may have allowed past their limit.
pub fn try_vec<T>(n: usize, what: &str) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| Error::OutOfMemory {
        what: what.to_string(),
        count: n as f64,
        bytes: n as f64 * std::mem::size_of::<T>() as f64,
    })?;
    Ok(v)
}

/// A number in the estimates' style: integers as integers up to 1e6, else `1.234e9`.
pub fn num(v: f64) -> String {
    if v.is_finite() && v.abs() < 1e6 && v == v.trunc() {
        format!("{v}")
    } else {
        format!("{v:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn est(value: f64) -> Estimate {
        Estimate {
            what: "cable integration".into(),
            unit: "link-steps",
            value,
            limit: 10.0,
            how: "how".into(),
            slip: "slip".into(),
        }
    }

    #[test]
    fn over_the_limit_is_refused_unless_allowed() {
        assert!(check(&[est(10.0)], false).unwrap().is_empty());
        let e = check(&[est(11.0)], false).unwrap_err();
        assert!(e.is_input());
        let m = e.to_string();
        for needle in [
            "1.100e1 link-steps",
            "limit of 1e1",
            "slip",
            "--allow-large",
        ] {
            assert!(m.contains(needle), "{m}");
        }
        assert_eq!(check(&[est(11.0)], true).unwrap().len(), 1);
        assert!(est(f64::NAN).exceeds() && est(f64::INFINITY).exceeds());
    }

    #[test]
    fn a_long_job_is_a_thousandth_of_its_limit() {
        assert!(!est(0.01).is_long());
        assert!(est(0.011).is_long());
        assert!(est(f64::NAN).is_long());
    }

    #[test]
    fn an_impossible_reservation_is_a_typed_error() {
        let e = try_vec::<f64>(usize::MAX / 4, "test").unwrap_err();
        assert!(matches!(e, Error::OutOfMemory { .. }), "{e}");
        assert_eq!(try_vec::<f64>(3, "test").unwrap().capacity(), 3);
    }
}
