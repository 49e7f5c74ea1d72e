//! `towed-tma steady`: the steady-state table along the cable at constant tow speed.

use clap::Args;

use towed_tma::{cable, report, units};

use super::common::ScenarioArg;

/// The flags of `steady`.
#[derive(Args, Debug)]
pub struct SteadyArgs {
    #[command(flatten)]
    scenario: ScenarioArg,
}

/// Runs `steady`: the table at the ship's initial speed through the water, to standard
/// output.
pub fn run(a: &SteadyArgs) -> anyhow::Result<()> {
    let sc = a.scenario.load()?;
    super::common::warn_simulation_track_extension(&sc)?;
    let model = sc.chain_model();
    let ship = sc.trajectory()?;
    let v = ship.state(0.0).vel - sc.current();
    let st = cable::steady::steady_state(&model, v.norm(), units::STANDARD_GRAVITY)?;
    print!("{}", report::steady_table(&model, &st));
    Ok(())
}
