//! The library's error type.
//!
//! Two families: **input errors** (a scenario file, a CSV, a flag value that is not allowed;
//! the binary exits with code 2 on these) and **numerical failures** (a diverging
//! integration, a covariance that stopped being positive definite, a solver that did not
//! converge). Every message names where the problem is and what to change.

use std::path::Path;

/// Result alias used throughout the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Every error the library returns.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },

    /// A value in a scenario (or another structured input) is not allowed.
    #[error("{source_name}: {field}: {message}")]
    Invalid {
        /// The file (or "<embedded ...>", or "command line") the value came from.
        source_name: String,
        /// The field, as a dotted path (`cable.sections[1].length_m`).
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },

    /// A CSV input is malformed.
    #[error("{path}: line {line}: {column}: {message}")]
    Csv {
        /// The file.
        path: String,
        /// 1-based line number (the header is line 1).
        line: u64,
        /// The column concerned (or "header" / "row").
        column: String,
        /// What is wrong and what is allowed.
        message: String,
    },

    /// A time integration produced non-finite or runaway values.
    #[error("integration diverged at t = {t_s:.3} s: {reason}; {advice}")]
    Diverged {
        /// Simulation time of the failed step, s.
        t_s: f64,
        /// What was observed.
        reason: String,
        /// What to change.
        advice: String,
    },

    /// An adaptive integrator could not meet its tolerance with a representable step.
    #[error(
        "step size underflow at t = {t_s:.3} s (step {step_s:.3e} s): the system is too stiff \
         for the requested tolerance; loosen [integrator] rel_tol/abs_tol or use fewer links"
    )]
    StepSizeUnderflow {
        /// Simulation time, s.
        t_s: f64,
        /// The rejected step, s.
        step_s: f64,
    },

    /// A covariance (or information) matrix is not symmetric positive definite.
    #[error("{context}: matrix is not positive definite (Cholesky failed)")]
    NotPositiveDefinite {
        /// Where it happened.
        context: String,
    },

    /// A non-finite value appeared in an estimate.
    #[error("{context}: non-finite value")]
    NonFinite {
        /// Where it happened.
        context: String,
    },

    /// A particle set degenerated: after an update its effective sample size fell below the
    /// smallest that supports a full-rank covariance estimate (the measurement is
    /// inconsistent with every particle: a lost track).
    #[error(
        "{context}: the particle set degenerated (effective sample size {ess:.3e}, below {min})"
    )]
    Degenerate {
        /// Where it happened.
        context: String,
        /// The effective sample size reached.
        ess: f64,
        /// The smallest allowed.
        min: f64,
    },

    /// An optimisation problem could not be solved.
    #[error("solver: {message}")]
    Solver {
        /// What went wrong.
        message: String,
    },

    /// The work a command is asked to do is beyond its limit ([`crate::limits`]): refused
    /// before it starts, an input error (the likely cause is a unit slip in a file or flag).
    #[error("{what}: {message}")]
    TooLarge {
        /// What was estimated and where it came from.
        what: String,
        /// The estimate, the limit, the likely slip and the flag that lifts the limit.
        message: String,
    },

    /// Memory for a requested size could not be reserved (the size was allowed past its
    /// limit, or the machine has less memory than the limit assumes).
    #[error("{what}: cannot reserve memory for {count} values ({bytes:.3e} bytes)")]
    OutOfMemory {
        /// What the memory was for.
        what: String,
        /// Number of values.
        count: f64,
        /// Bytes asked for.
        bytes: f64,
    },

    /// A picture could not be drawn (the plotting library refused the layout).
    #[error("plot: {message}")]
    Plot {
        /// What went wrong.
        message: String,
    },
}

impl Error {
    /// True for errors caused by user input (bad file, field, flag or CSV): the command line
    /// tool exits with code 2 on these.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            Error::Io { .. } | Error::Invalid { .. } | Error::Csv { .. } | Error::TooLarge { .. }
        )
    }

    /// Builds an [`Error::Invalid`].
    pub fn invalid(
        source_name: impl Into<String>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Invalid {
            source_name: source_name.into(),
            field: field.into(),
            message: message.into(),
        }
    }

    /// Builds an [`Error::Io`] from a path and an I/O error.
    pub fn io(path: &Path, err: &std::io::Error) -> Self {
        Error::Io {
            path: path.display().to_string(),
            message: err.to_string(),
        }
    }

    /// Builds an [`Error::Csv`].
    pub fn csv(
        path: impl Into<String>,
        line: u64,
        column: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Csv {
            path: path.into(),
            line,
            column: column.into(),
            message: message.into(),
        }
    }
}
