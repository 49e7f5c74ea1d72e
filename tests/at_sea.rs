//! What knowing the cable is worth when the tracker's model is wrong: the paired regression
//! of `scenarios/paper-at-sea.toml` (each run's truth drawn about the nominal one: an
//! unknown current of up to 0.5 kn, drag coefficients uncertain by 20-40 %, GPS-grade
//! navigation; the tracker keeps the nominal model). On seed 3, 400 runs:
//! - `cable` still beats `wake` for the GS-CKF and the UKF (paired one-sided test of the
//!   squared final errors at 1e-3; measured on seed 1, 1000 runs, 3-D truth: GS-CKF
//!   -25978 +/- 649 m^2 (p < 1e-300), UKF -26956 +/- 2442 m^2 (p = 1.3e-28));
//! - the GS-CKF told the cable does worse at sea than with the oracle of `paper.toml` (the
//!   same target, bearing noise and prior draws: the spread's streams are derived from the
//!   run's, so the two scenarios are paired run by run): the mean of
//!   `e_sea^2 - e_oracle^2` is positive at one-sided 1e-3 (z > 3.09). Measured on seed 1,
//!   1000 runs, 3-D truth: final RMSE 85.1 m against 63.3 m (README, *Uncertain truth*);
//!   here, seed 3, 400 runs: z = 9.34.

use towed_tma::engagement::Engagement;
use towed_tma::montecarlo::{StudyReport, StudySpec, run_study};
use towed_tma::regression::paired_better;
use towed_tma::scenario::Scenario;
use towed_tma::sensor::SensorModel;

const SEED: u64 = 3;
const RUNS: u64 = 400;

fn at_sea() -> Scenario {
    Scenario::from_path("scenarios/paper-at-sea.toml".as_ref()).unwrap()
}

#[test]
fn at_sea_the_cable_model_still_beats_the_wake() {
    let sc = at_sea();
    let e = Engagement::from_scenario(&sc).unwrap();
    let spec = StudySpec {
        seed: SEED,
        runs: 0..RUNS,
        filters: vec!["ukf".into(), "gsckf".into()],
        sensors: vec![SensorModel::Wake, SensorModel::Cable],
        plan: false,
    };
    let acc = run_study(&e, &spec, 0, &|_| {}).unwrap();
    let report = StudyReport::new(&e, &sc, &spec, acc).unwrap();
    for f in ["ukf", "gsckf"] {
        paired_better(
            &report,
            (f, SensorModel::Cable),
            (f, SensorModel::Wake),
            1e-3,
            false,
        )
        .unwrap_or_else(|fail| panic!("{f}: {fail}"));
    }
}

#[test]
fn at_sea_the_cable_model_loses_against_the_oracle() {
    let sea = Engagement::from_scenario(&at_sea()).unwrap();
    let oracle = Engagement::from_scenario(&Scenario::paper()).unwrap();
    let cap = oracle.loss.threshold_m;
    let capped = |e: &Engagement, run: u64| {
        let draw = e.draw_run(SEED, run).unwrap();
        let out = e.evaluate(&draw, e.builtin("gsckf").unwrap(), SensorModel::Cable);
        out.metrics
            .ok()
            .map(|m| m.final_pos_err_m())
            .filter(|x| x.is_finite())
            .map_or(cap, |x| x.min(cap))
    };
    let d: Vec<f64> = (0..RUNS)
        .map(|run| capped(&sea, run).powi(2) - capped(&oracle, run).powi(2))
        .collect();
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let z = mean / (var / n).sqrt();
    eprintln!("mean(e_sea^2 - e_oracle^2) = {mean:.0} m^2, z = {z:.2}");
    // One-sided 1e-3: the standard normal's 0.999 quantile.
    assert!(
        z > 3.090_232,
        "mean(e_sea^2 - e_oracle^2) = {mean:.0} m^2, z = {z:.2}"
    );
}
