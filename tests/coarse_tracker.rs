//! The headline's oracle and a realistic case. In `scenarios/paper.toml` the tracker told
//! the array position by the `cable` model is given the truth's own cable model (an oracle:
//! the bound on what knowing the cable can buy). `scenarios/paper-coarse-tracker.toml` is
//! the same engagement with the tracker's model the paper's own 2 + 1 links and drag law.
//! On the same draws (seed 3, 1000 runs, the GS-CKF), with the planar truth and trackers
//! (`[cable] dimensions = 2`, the claim as first established):
//! - with the coarse model, `cable` still beats `wake` (paired one-sided test at 1e-6;
//!   measured on seed 1: -9390 +/- 957 m^2, p = 5e-23);
//! - the oracle is better than the coarse model by more than three standard errors of the
//!   difference of their final RMSEs (measured on seed 1: 64.4 m against 142.3 m).
//!
//! With the 3-D truth (the default since issue 13) and the coarse model in 3-D too, the
//! first claim reverses: the paper's 2 + 1 links, its drag law and no added mass put the
//! array further from the truth than the wake-following model does (seed 1: final RMSE
//! 172.7 m against 152.3 m, paired e(cable)^2 - e(wake)^2 = +6611 +/- 992 m^2), and the
//! test checks that `wake` beats the coarse `cable` (one-sided at 1e-6), while the oracle
//! still beats the coarse model.

use towed_tma::engagement::Engagement;
use towed_tma::montecarlo::{StudyReport, StudySpec, run_study};
use towed_tma::regression::paired_better;
use towed_tma::scenario::Scenario;
use towed_tma::sensor::SensorModel;

fn study(sc: &Scenario) -> StudyReport {
    let e = Engagement::from_scenario(sc).unwrap();
    let spec = StudySpec {
        seed: 3,
        runs: 0..1000,
        filters: vec!["gsckf".into()],
        sensors: vec![SensorModel::Wake, SensorModel::Cable],
        plan: false,
    };
    let acc = run_study(&e, &spec, 0, &|_| {}).unwrap();
    StudyReport::new(&e, sc, &spec, acc).unwrap()
}

fn scenarios(dimensions: u8) -> (Scenario, Scenario) {
    let mut oracle = Scenario::paper();
    let mut coarse = Scenario::from_path("scenarios/paper-coarse-tracker.toml".as_ref()).unwrap();
    for sc in [&mut oracle, &mut coarse] {
        sc.cable.dimensions = dimensions;
        sc.validate().unwrap();
    }
    (oracle, coarse)
}

#[test]
fn a_coarse_cable_model_keeps_part_of_the_gain_in_the_plane() {
    let (oracle, coarse) = scenarios(2);
    check(&study(&oracle), &study(&coarse), true);
}

#[test]
fn a_coarse_cable_model_is_worse_than_the_wake_in_3d() {
    let (oracle, coarse) = scenarios(3);
    check(&study(&oracle), &study(&coarse), false);
}

/// The coarse model's `cable` beats its `wake` (`cable_wins`) or the reverse, and the
/// oracle beats the coarse model.
fn check(oracle: &StudyReport, coarse: &StudyReport, cable_wins: bool) {
    let (cable, wake) = (SensorModel::Cable, SensorModel::Wake);
    let (a, b) = if cable_wins {
        (("gsckf", cable), ("gsckf", wake))
    } else {
        (("gsckf", wake), ("gsckf", cable))
    };
    paired_better(coarse, a, b, 1e-6, false).unwrap_or_else(|f| panic!("{f}"));
    let final_rmse = |r: &StudyReport| {
        let p = &r.pairs[r.pair_index("gsckf", cable).unwrap()];
        (p.final_rmse_pos_m.unwrap(), p.se_final_rmse_pos_m.unwrap())
    };
    let ((a, sa), (b, sb)) = (final_rmse(oracle), final_rmse(coarse));
    assert!(
        b - a > 3.0 * sa.hypot(sb),
        "oracle {a:.1} +/- {sa:.1} m, coarse {b:.1} +/- {sb:.1} m"
    );
}
