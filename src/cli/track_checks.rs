//! `towed-tma track`'s unit plausibility checks on the command line: warnings on standard
//! error, or with `--strict` an input error (exit 2, nothing written). The checks and their
//! thresholds are the library's (`towed_tma::recorded::plausibility`).

use towed_tma::Error;
use towed_tma::recorded::plausibility::Implausible;

/// With `strict`, the findings as one input error naming the file and the first finding's
/// column; otherwise nothing.
pub fn refuse_if_strict(
    findings: &[Implausible],
    strict: bool,
    file: &str,
) -> towed_tma::Result<()> {
    match findings.first() {
        Some(first) if strict => {
            let all: Vec<&str> = findings.iter().map(|f| f.message.as_str()).collect();
            Err(Error::invalid(
                file,
                first.column,
                format!("{} (--strict: nothing written)", all.join("; ")),
            ))
        }
        _ => Ok(()),
    }
}

/// The findings as warnings on standard error.
pub fn warn(findings: &[Implausible], file: &str) {
    for f in findings {
        eprintln!("track: warning: {file}: {}: {}", f.column, f.message);
    }
}
