//! The line-array study of `scenarios/paper-line-array.toml`: two-hypothesis EKF, UKF and
//! CKF on conical angles, per array-pose model, with the left/right resolution statistics.
//! `cargo run --release --example line_array_study -- [RUNS] [SCENARIO] [FILTERS]`

use towed_tma::engagement::Engagement;
use towed_tma::montecarlo::cones::{ConeStudySpec, cone_summary_table, run_cone_study};
use towed_tma::scenario::Scenario;
use towed_tma::sensor::ArrayPoseModel;

fn main() -> towed_tma::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let runs: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(200);
    let path = args
        .get(2)
        .cloned()
        .unwrap_or_else(|| "scenarios/paper-line-array.toml".into());
    let filters = args.get(3).cloned().unwrap_or_else(|| "ekf,ukf".into());
    let sc = Scenario::from_path(std::path::Path::new(&path))?;
    let e = Engagement::from_scenario(&sc)?;
    let spec = ConeStudySpec {
        seed: 1,
        runs: 0..runs,
        filters: filters.split(',').map(String::from).collect(),
        models: ArrayPoseModel::ALL.to_vec(),
    };
    let s = run_cone_study(&e, &spec)?;
    print!("{}", cone_summary_table(&s));
    Ok(())
}
