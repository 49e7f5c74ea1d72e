//! Cable-array dynamics: the chain of rigid links, its integrators, the steady state and the
//! wake-following baseline.

mod chain;
pub mod integrate;
mod sim;
pub mod steady;
mod wake;

pub use chain::{ArrayPose, ChainModel, DragLaw, Link, SectionProps, Workspace};
pub use integrate::{Method, OdeSystem, Stats};
pub use sim::{
    CableRun, ChainSystem, IntegratorSettings, Sample, simulate, straight_initial_state,
};
pub use wake::{wake_nodes, wake_pose};
