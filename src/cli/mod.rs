//! The subcommands, one module each: its flags (a clap `Args` struct), its wiring to the
//! library and its output. What several share (the common flags, value parsers, writing to
//! a file or standard output, and the exit-code policy) is in [`common`].

pub mod common;
pub mod compare;
pub mod mc;
pub mod measure;
pub mod merge;
pub mod plan;
pub mod plot;
pub mod simulate;
pub mod steady;
pub mod track;
pub mod track_checks;
pub mod track_tuning;
