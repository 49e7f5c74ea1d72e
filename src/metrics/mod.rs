//! Metrics and bounds for tracking studies.
//!
//! Per run ([`evaluate_run`]): position and velocity errors per sample, the normalised
//! estimation error squared (NEES, `e^T P^-1 e`, chi-square with 4 degrees of freedom for a
//! consistent filter) and the normalised innovation squared (NIS, `nu^T S^-1 nu`, 1 degree
//! of freedom for a bearing), and the track-loss flag ([`TrackLoss`], final position error
//! over 1 km). Averages over `N` runs of a consistent filter lie within
//! [`chi2_average_bounds`] with the stated probability (Bar-Shalom, Li & Kirubarajan 2001,
//! sec. 5.4).
//!
//! The bound ([`pcrlb`]): the posterior Cramér-Rao lower bound of Tichavsky, Muravchik &
//! Nehorai (1998) with moving sensor positions and process noise, nominal or averaged over
//! an ensemble of truth trajectories.

pub mod pcrlb;
mod run;

pub use pcrlb::{
    InformationAccumulator, PcrlbSample, bearing_information, bearing_information_terms,
    nominal_pcrlb, pcrlb_recursion,
};
pub use run::{RunMetrics, SampleMetrics, TrackLoss, chi2_average_bounds, evaluate_run, nees};
