//! The binary under a memory limit, shared by the limit tests (`tests/limits.rs`,
//! `tests/limits_stages.rs`).

use std::os::unix::process::CommandExt;
use std::process::Command;

/// The binary, with a 4 GB address-space limit (a job allowed past its limit must not take
/// a shared machine's memory before it is stopped).
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_towed-tma"));
    // SAFETY: setrlimit is async-signal-safe; called in the child between fork and exec.
    unsafe {
        c.pre_exec(|| {
            let lim = libc::rlimit {
                rlim_cur: 4 << 30,
                rlim_max: 4 << 30,
            };
            libc::setrlimit(libc::RLIMIT_AS, &lim);
            Ok(())
        });
    }
    c
}
