//! The paper's planar chain and a straight tow, shared by tests/cable_physics.rs and
//! tests/cable_convergence.rs.

use nalgebra::Vector2;
use towed_tma::cable::{ChainModel, DragLaw};
use towed_tma::scenario::Scenario;
use towed_tma::ship::Schedule;
use towed_tma::units;

/// The paper scenario's chain with `nc` cable and `na` array links, added-mass coefficient
/// `ca` on both sections and the drag law `drag`.
pub fn paper_model(nc: usize, na: usize, ca: f64, drag: DragLaw) -> ChainModel {
    let mut sc = Scenario::paper();
    sc.cable.sections[0].links = nc;
    sc.cable.sections[1].links = na;
    sc.cable.sections[0].ca = ca;
    sc.cable.sections[1].ca = ca;
    sc.cable.drag = drag;
    sc.chain_model()
}

/// A straight 5 kn tow from the origin on `course` (rad, mathematical).
pub fn straight_schedule(course: f64) -> Schedule {
    Schedule::new(
        Vector2::new(0.0, 0.0),
        units::knots_to_mps(5.0),
        course,
        &[],
    )
    .unwrap()
}
