//! Against an established code: MoorDyn v2 (a lumped-mass cable code, from PyPI) on the
//! paper scenario with Morison drag and no added mass. The reference trajectories were made
//! by `tools/crosscheck/moordyn/run_paper.py` (see its README for the command and settings:
//! nearly inextensible lines, EA = 2e8 N, strain < 4e-5; no gravity, the model is planar).

use nalgebra::Vector2;
use towed_tma::cable::{ChainModel, simulate};
use towed_tma::csvio::NumericTable;
use towed_tma::scenario::Scenario;

fn reference(name: &str) -> Vec<(f64, Vector2<f64>)> {
    let path = format!("{}/tests/reference/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let t =
        NumericTable::parse(&text, &path, &["t_s", "array_cg_x_m", "array_cg_y_m"], &[]).unwrap();
    (0..t.rows())
        .map(|r| {
            (
                t.get(r, "t_s"),
                Vector2::new(t.get(r, "array_cg_x_m"), t.get(r, "array_cg_y_m")),
            )
        })
        .collect()
}

fn ours(cable_links: usize, array_links: usize, times: &[f64]) -> (ChainModel, Vec<Vector2<f64>>) {
    let mut sc = Scenario::paper();
    if cable_links + array_links > 100 {
        // Fine chains: the linearly implicit method (explicit steps would shrink like 1/N).
        sc.integrator.method = Some(towed_tma::scenario::MethodName::Implicit);
    }
    for s in &mut sc.cable.sections {
        s.ca = 0.0;
        s.links = if s.array { array_links } else { cable_links };
    }
    let model = sc.chain_model();
    let ship = sc.trajectory().unwrap();
    let run = simulate(&model, ship.as_ref(), times, &sc.integrator_settings_for(2)).unwrap();
    let cg = run.poses(&model).iter().map(|p| p.cg).collect();
    (model, cg)
}

fn max_cg_difference(cable_links: usize, array_links: usize, file: &str) -> f64 {
    // Every 5 s over the whole 30 minutes (the reference has every second).
    let refr: Vec<(f64, Vector2<f64>)> = reference(file).into_iter().step_by(5).collect();
    let times: Vec<f64> = refr.iter().map(|r| r.0).collect();
    assert_eq!(times.first(), Some(&0.0));
    assert_eq!(times.last(), Some(&1800.0));
    let (_, cg) = ours(cable_links, array_links, &times);
    refr.iter()
        .zip(&cg)
        .map(|(r, c)| (r.1 - c).norm())
        .fold(0.0, f64::max)
}

/// Issue 2's acceptance: 20 + 6 links within 4 m of MoorDyn's array CG over 30 minutes
/// (measured: 1.75 m).
#[test]
fn twenty_plus_six_links_agree_with_moordyn_within_4_m() {
    let d = max_cg_difference(20, 6, "moordyn_paper_20_6.csv");
    assert!(d < 4.0, "max CG difference {d} m");
}

/// And 60 + 23 links within 1 m (measured: 0.29 m).
#[test]
fn sixty_plus_twenty_three_links_agree_with_moordyn_within_1_m() {
    let d = max_cg_difference(60, 23, "moordyn_paper_60_23.csv");
    assert!(d < 1.0, "max CG difference {d} m");
}

/// The paper's own 2 + 1 links are far off: tens of metres (the check that the comparison
/// can fail).
#[test]
fn the_papers_two_plus_one_links_differ_by_tens_of_metres() {
    let d = max_cg_difference(2, 1, "moordyn_paper_60_23.csv");
    assert!(
        d > 10.0,
        "only {d} m: the comparison would not see a coarse model"
    );
}

/// Both codes converge to the same continuum solution: our 160 + 48 links and MoorDyn's
/// 200 + 76 segments agree to a few centimetres (measured 0.052 m; MoorDyn's own remaining
/// discretisation error is ~0.01 m by its 60/120/200 sequence, ours ~0.02 m against 240 + 72
/// links, and its 1.7 cm of elastic stretch shifts the array aft).
#[test]
fn converged_models_of_both_codes_agree_to_centimetres() {
    let d = max_cg_difference(160, 48, "moordyn_paper_200_76.csv");
    assert!(d < 0.1, "max CG difference {d} m");
}
