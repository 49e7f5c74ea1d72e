//! The paper's chain as a 3-D model, shared by tests/cable3d.rs and tests/cable3d_moordyn.rs.

use towed_tma::cable::Chain3Model;
use towed_tma::scenario::Scenario;
use towed_tma::units;

/// Standard gravity, m/s^2.
pub const G: f64 = units::STANDARD_GRAVITY;

pub fn paper(nc: usize, na: usize) -> Scenario {
    let mut sc = Scenario::paper();
    sc.cable.sections[0].links = nc;
    sc.cable.sections[1].links = na;
    sc
}

pub fn model3(sc: &Scenario, g: f64, depth: f64) -> Chain3Model {
    Chain3Model::new(sc.chain_model(), g, depth).unwrap()
}
