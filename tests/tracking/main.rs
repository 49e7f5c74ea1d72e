//! Integration tests of the tracking filters and metrics: identities and properties,
//! exact reproduction of FilterPy, Monte Carlo agreement with FilterPy, and the PCRLB of
//! the hull-mounted benchmark.
//!
//! Run with `cargo test --release --test tracking` (add `-- --nocapture` for the figures).

mod common;
mod filterpy;
mod identities;
mod montecarlo;
mod pcrlb;
