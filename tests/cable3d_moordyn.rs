//! The 3-D chain (issue 13) against MoorDyn with real weight and buoyancy, and through the
//! scenario (its errors, the array track, the truth poses, `steady`). Every tolerance is
//! derived in a comment next to it. (Split from tests/cable3d.rs.)

use nalgebra::Vector3;

use towed_tma::cable::{Chain3Model, Start3, simulate, simulate3};
use towed_tma::csvio::NumericTable;
use towed_tma::scenario::{MethodName, Scenario};

mod chain3;
use chain3::{G, model3, paper};

// ---------------------------------------------------------------------------------------
// Against MoorDyn with real weight and buoyancy
// ---------------------------------------------------------------------------------------

struct RefRow {
    t: f64,
    cg: Vector3<f64>,
    tension: f64,
}

fn reference(name: &str) -> Vec<RefRow> {
    let path = format!("{}/tests/reference/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let cols = [
        "t_s",
        "array_cg_x_m",
        "array_cg_y_m",
        "array_cg_z_m",
        "tow_tension_n",
    ];
    let t = NumericTable::parse(&text, &path, &cols, &[]).unwrap();
    (0..t.rows())
        .map(|r| RefRow {
            t: t.get(r, "t_s"),
            cg: Vector3::new(
                t.get(r, "array_cg_x_m"),
                t.get(r, "array_cg_y_m"),
                t.get(r, "array_cg_z_m"),
            ),
            tension: t.get(r, "tow_tension_n"),
        })
        .collect()
}

/// Largest horizontal and vertical CG distances and tow-tension difference of our 3-D
/// chain against a MoorDyn reference over the 30 minutes (every 5 s).
fn against_moordyn(nc: usize, na: usize, file: &str) -> (f64, f64, f64) {
    let refr = reference(file);
    let times: Vec<f64> = refr.iter().map(|r| r.t).collect();
    assert_eq!(times.first(), Some(&0.0));
    assert_eq!(times.last(), Some(&1800.0));
    let mut sc = paper(nc, na);
    if nc + na > 100 {
        sc.integrator.method = Some(MethodName::Implicit);
    }
    let m = model3(&sc, G, 5.0);
    let ship = sc.trajectory().unwrap();
    let run = simulate3(
        &m,
        ship.as_ref(),
        &times,
        &sc.integrator_settings(),
        Start3::Settled,
    )
    .unwrap();
    let (mut dh, mut dz, mut dt) = (0.0f64, 0.0f64, 0.0f64);
    for (i, r) in refr.iter().enumerate() {
        let p = run.pose(&m, i);
        dh = dh.max((p.cg.x - r.cg.x).hypot(p.cg.y - r.cg.y));
        dz = dz.max((p.cg.z - r.cg.z).abs());
        dt = dt.max((run.samples[i].tow_tension_n - r.tension).abs());
    }
    eprintln!("{nc}+{na} vs {file}: horizontal {dh:.3} m, depth {dz:.3} m, tension {dt:.1} N");
    (dh, dz, dt)
}

/// Issue 13's acceptance: 20 + 6 links within 4 m (horizontal) and 2 m (depth) of the
/// converged MoorDyn array CG path over 30 minutes.
#[test]
fn twenty_plus_six_links_agree_with_moordyn_3d() {
    let (dh, dz, _) = against_moordyn(20, 6, "moordyn3d_paper_120_46.csv");
    assert!(dh < 4.0, "horizontal CG difference {dh} m");
    assert!(dz < 2.0, "depth difference {dz} m");
}

/// And the converged 3-D chain within 1 m (60 + 23 links; MoorDyn's own 60 + 23 run is
/// 0.08 m from its 120 + 46 run).
#[test]
fn converged_chain_agrees_with_moordyn_3d_within_1_m() {
    let (dh, dz, _) = against_moordyn(60, 23, "moordyn3d_paper_120_46.csv");
    assert!(dh < 1.0, "horizontal CG difference {dh} m");
    assert!(dz < 1.0, "depth difference {dz} m");
}

// ---------------------------------------------------------------------------------------
// Bad input and the horizontal projection
// ---------------------------------------------------------------------------------------

/// Negative or non-finite gravity and tow depth are errors naming the field, never NaN.
#[test]
fn bad_gravity_or_tow_depth_is_an_error_naming_the_field() {
    let sc = paper(20, 6);
    for (g, d, field) in [
        (-1.0, 5.0, "water.gravity_m_s2"),
        (f64::NAN, 5.0, "water.gravity_m_s2"),
        (G, -0.5, "ship.tow_depth_m"),
        (G, f64::INFINITY, "ship.tow_depth_m"),
    ] {
        let err = Chain3Model::new(sc.chain_model(), g, d).unwrap_err();
        assert!(err.to_string().contains(field), "{err}");
    }
}

/// The 3-D track's horizontal projection is the planar track type with the same CG, head,
/// tail and heading (what the trackers consume), and its depth columns are the 3-D ones.
#[test]
fn array_track3_projects_onto_the_planar_track() {
    let sc = paper(20, 6);
    let m = model3(&sc, G, 5.0);
    let ship = sc.trajectory().unwrap();
    let times: Vec<f64> = (0..=6).map(|i| f64::from(i) * 300.0).collect();
    let tr = towed_tma::cable::array_track3(
        &m,
        ship.as_ref(),
        &times,
        &sc.integrator_settings_for(2),
        Start3::Settled,
    )
    .unwrap();
    let h = tr.horizontal();
    assert_eq!(h.times, times);
    for i in 0..times.len() {
        let (p3, p2) = (&tr.poses[i], &h.poses[i]);
        assert_eq!((p3.cg.x, p3.cg.y), (p2.cg.x, p2.cg.y));
        assert_eq!(p3.heading, p2.heading);
        assert_eq!(h.nodes[i].len(), m.len() + 1);
        // The tow point is at the tow depth; the array at ~147 m (the settled figure).
        assert_eq!(tr.nodes[i][0].z, 5.0);
        assert!(p3.cg.z > 100.0 && tr.tow_tension_n[i] > 1000.0);
    }
}

/// The seam of the truth: `sensor::cable_poses` of the scenario's 3-D model is the settled
/// 3-D chain's horizontal CG projection, chord heading, CG depth and chord pitch, exactly;
/// the geometry of a towed scenario uses it; a planar scenario's poses are the planar
/// chain's with depth and pitch 0.
#[test]
fn truth_poses_come_from_the_scenario_chain() {
    use towed_tma::engagement::Engagement;
    use towed_tma::sensor::cable_poses;
    let sc = Scenario::paper();
    let ship = sc.trajectory().unwrap();
    let times: Vec<f64> = (0..30).map(|i| f64::from(i) * 60.0).collect();
    let model = sc.cable_model().unwrap();
    assert_eq!(model.dimensions(), 3);
    let poses = cable_poses(&model, ship.as_ref(), &times, &sc.integrator_settings()).unwrap();
    let towed_tma::cable::CableModel::Spatial(m3) = &model else {
        panic!("3-D")
    };
    let tr = towed_tma::cable::array_track3(
        m3,
        ship.as_ref(),
        &times,
        &sc.integrator_settings(),
        Start3::Settled,
    )
    .unwrap();
    for (p, q) in poses.iter().zip(&tr.poses) {
        assert_eq!((p.position.x, p.position.y), (q.cg.x, q.cg.y));
        assert_eq!((p.heading, p.depth, p.pitch), (q.heading, q.cg.z, q.pitch));
        // The axis from tail to head: up by the pitch (z down).
        let a = p.axis();
        let chord = (q.head - q.tail).normalize();
        assert!((a - chord).norm() < 1e-12, "{a} vs {chord}");
    }
    let e = Engagement::from_scenario(&sc).unwrap();
    assert_eq!(e.geometry.truth, poses);
    // Planar: the planar chain, depth and pitch 0.
    let mut planar = Scenario::paper();
    planar.cable.dimensions = 2;
    let m2 = planar.cable_model().unwrap();
    let p2 = cable_poses(&m2, ship.as_ref(), &times, &planar.integrator_settings()).unwrap();
    let run = simulate(
        &planar.chain_model(),
        ship.as_ref(),
        &times,
        &planar.integrator_settings(),
    )
    .unwrap();
    for (i, p) in p2.iter().enumerate() {
        let q = run.pose(&planar.chain_model(), i);
        assert_eq!(
            (p.position, p.heading, p.depth, p.pitch),
            (q.cg, q.heading, 0.0, 0.0)
        );
    }
}

/// `towed-tma steady` on the 3-D paper scenario prints the settled chain beside the classical
/// equations; both tow tensions within 1 N of MoorDyn's settled 7827.5 N (the first row of
/// its 3-D reference; the chain and the classical equations differ by 0.1 N, MoorDyn's
/// 120 + 46 segments from 60 + 23 by 0.05 N), both array CG depths within 0.1 m of its
/// 146.586 m.
#[test]
fn steady_prints_the_chain_beside_the_classical_equations() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_towed-tma"))
        .arg("steady")
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let row = |label: &str| -> (f64, f64) {
        let line = text
            .lines()
            .find(|l| l.starts_with(label))
            .unwrap_or_else(|| panic!("no '{label}' in\n{text}"));
        let v: Vec<f64> = line[label.len()..]
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        (v[0], v[1])
    };
    let md = &reference("moordyn3d_paper_120_46.csv")[0];
    let (chain, classical) = row("tow tension, N");
    assert!((chain - md.tension).abs() < 1.0 && (classical - md.tension).abs() < 1.0);
    let (chain, classical) = row("array CG depth, m");
    assert!((chain - md.cg.z).abs() < 0.1 && (classical - md.cg.z).abs() < 0.1);
    assert!(text.contains("critical angle  10.913 deg"), "{text}");
}
