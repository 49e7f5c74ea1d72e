//! `towed-tma steady`: the steady-state table along the cable at constant tow speed.

use clap::Args;

use towed_tma::{cable, report, units};

use super::common::{LargeArg, ScenarioArg};

/// The flags of `steady`.
#[derive(Args, Debug)]
pub struct SteadyArgs {
    #[command(flatten)]
    scenario: ScenarioArg,
    #[command(flatten)]
    large: LargeArg,
}

/// Runs `steady`: the table at the ship's initial speed through the water, to standard
/// output. A 3-D scenario (`[cable] dimensions = 3`) gets the settled 3-D chain beside the
/// classical cable equations ([`cable::steady3`]); a planar one the classical equations
/// under standard gravity (the planar chain itself has no weight).
pub fn run(a: &SteadyArgs) -> anyhow::Result<()> {
    let sc = a.scenario.load()?;
    super::common::warn_simulation_track_extension(&sc)?;
    a.large.check("steady", &sc.steady_work())?;
    let ship = sc.trajectory()?;
    let v = ship.state(0.0).vel - sc.current();
    match sc.cable_model()? {
        cable::CableModel::Spatial(m3) => {
            let st = cable::steady3(&m3, v.norm())?;
            print!("{}", report::steady3_table(&m3, &st));
        }
        cable::CableModel::Planar(model) => {
            let st = cable::steady::steady_state(&model, v.norm(), units::STANDARD_GRAVITY)?;
            print!("{}", report::steady_table(&model, &st));
        }
    }
    Ok(())
}
