//! The per-run uncertain truth of `[truth_spread]` (docs/tracking.md, *Uncertain truth*):
//! with every spread zero a study is byte-identical to one without the table; a current
//! moves the truth array as the steady force balance of a straight tow predicts; the draws
//! do not depend on the trackers, sensor models or threads of a study, nor shift the run's
//! other draws; a zero navigation spread leaves the trackers' poses exactly the nominal
//! ones; the scenario's per-run integrator is accurate enough; bad input exits 2 naming
//! the field; on the 3-D chain a current turns the truth array with the relative flow.

use std::path::Path;
use std::process::Command;

use nalgebra::Vector2;
use towed_tma::cable::{self, IntegratorSettings, Method, TowModel};
use towed_tma::engagement::Engagement;
use towed_tma::montecarlo::{StudyReport, StudySpec, run_study, write_study};
use towed_tma::scenario::{Leg, Scenario};
use towed_tma::sensor::{SensorModel, truth_poses};
use towed_tma::ship::{Schedule, Trajectory};
use towed_tma::{tracking, units};

const AT_SEA: &str = "scenarios/paper-at-sea.toml";

fn at_sea() -> Scenario {
    Scenario::from_path(Path::new(AT_SEA)).unwrap()
}

/// The at-sea scenario with `from` replaced by `to` in its text.
fn at_sea_with(from: &str, to: &str) -> Scenario {
    let text = std::fs::read_to_string(AT_SEA).unwrap();
    assert!(text.contains(from), "{from}");
    Scenario::from_toml_str(&text.replace(from, to), "at-sea variant").unwrap()
}

fn spec(runs: u64, filters: &[&str], sensors: &[SensorModel]) -> StudySpec {
    StudySpec {
        seed: 5,
        runs: 0..runs,
        filters: filters.iter().map(|s| s.to_string()).collect(),
        sensors: sensors.to_vec(),
        plan: false,
    }
}

/// The three files of a study, as bytes.
fn study_files(sc: &Scenario, spec: &StudySpec) -> Vec<Vec<u8>> {
    let e = Engagement::from_scenario(sc).unwrap();
    let acc = run_study(&e, spec, 0, &|_| {}).unwrap();
    let report = StudyReport::new(&e, sc, spec, acc).unwrap();
    let dir = tempfile::tempdir().unwrap();
    write_study(dir.path(), &report).unwrap();
    ["per_step.csv", "summary.csv", "study.toml"]
        .iter()
        .map(|f| std::fs::read(dir.path().join(f)).unwrap())
        .collect()
}

#[test]
fn every_spread_zero_gives_a_byte_identical_study() {
    let paper = Scenario::paper();
    let zero = Scenario::from_toml_str(
        &format!(
            "{}\n[truth_spread]\ncurrent_speed_kn = [0.0, 0.0]\ncurrent_toward_deg = [10.0, 20.0]\n\
             cdn_log_sd = 0.0\ncdt_log_sd = 0.0\nnav_fix_sd_m = 0.0\nnav_bias_sd_m = 0.0\n\
             nav_bias_time_s = 60.0\nnav_fix_interval_s = 2.0\nspin_up_s = 100.0\n",
            towed_tma::scenario::PAPER_TOML
        ),
        towed_tma::scenario::PAPER_NAME,
    )
    .unwrap();
    assert!(Engagement::from_scenario(&zero).unwrap().spread.is_none());
    let s = spec(60, &["ekf", "ukf"], &SensorModel::ALL);
    let (a, b) = (study_files(&paper, &s), study_files(&zero, &s));
    for (name, (x, y)) in ["per_step.csv", "summary.csv", "study.toml"]
        .iter()
        .zip(a.iter().zip(&b))
    {
        assert!(x == y, "{name} differs");
    }
}

/// The CG of the array of `chain` behind a straight tow, predicted by the steady force
/// balance: every link along the ship's velocity through the water `v - c` (the normal drag
/// vanishes, the tangential drag is carried as tension), so the CG lies the chain length to
/// it, `d_cg`, behind the tow point along `-(v - c)/|v - c|`.
fn steady_cg(chain: &cable::ChainModel, ship: &dyn Trajectory, t: f64) -> Vector2<f64> {
    let s = ship.state(t);
    let rel = s.vel - chain.current();
    s.pos - chain.length_to_array_cg() * rel / rel.norm()
}

#[test]
fn a_current_moves_the_truth_array_as_the_steady_force_balance_predicts() {
    let sc = Scenario::paper();
    let ship = Schedule::new(
        Vector2::zeros(),
        units::knots_to_mps(5.0),
        140.0,
        &[Leg::Hold { duration_s: 3600.0 }],
    )
    .unwrap();
    // A 0.5 kn current across the track (towards 050 deg) and one along it (towards 140).
    for toward in [50.0, 140.0, 230.0, 95.0] {
        let c = units::velocity_from_nautical(units::knots_to_mps(0.5), toward);
        let chain = cable::chain_model_from(&sc.cable, sc.water.density_kg_m3, c);
        let still = cable::chain_model_from(&sc.cable, sc.water.density_kg_m3, Vector2::zeros());
        let settings = sc.integrator_settings_for(2);
        let times: Vec<f64> = (0..=60).map(|i| 60.0 * i as f64).collect();
        // The displacement the balance predicts: for a cross current 5.7 deg of the 860 m to
        // the CG, 85.6 m.
        let moved = (steady_cg(&chain, &ship, 0.0) - steady_cg(&still, &ship, 0.0)).norm();
        let cross = (toward - 140.0_f64).to_radians().sin().abs();
        let alpha = (0.5 * cross / (5.0 - 0.5 * (toward - 140.0_f64).to_radians().cos())).atan();
        let expect = 2.0 * chain.length_to_array_cg() * (alpha / 2.0).sin();
        assert!(
            (moved - expect).abs() < 1e-9 * expect.max(1.0),
            "{moved} vs {expect}"
        );
        // From the flow-aligned start (what a run's truth starts from) the chain stays in the
        // balance: the equations' right-hand side vanishes there, so only round-off moves it.
        // The planar chain (`dimensions = 2`): the closed form is the planar balance.
        let planar = cable::CableModel::Planar(chain.clone());
        let poses = truth_poses(&planar, &ship, &times, &settings, 0.0).unwrap();
        for p in &poses {
            let err = (p.position - steady_cg(&chain, &ship, p.t)).norm();
            assert!(err < 1e-6, "toward {toward}: t = {} s, {err:.3e} m", p.t);
        }
        // From the straight-trailing state along the course (not the balance in a current)
        // the dynamics settle to it: the error decays by orders of magnitude.
        let run = cable::array_track(&chain, &ship, &times, TowModel::Cable, &settings).unwrap();
        let err = |i: usize| (run.poses[i].cg - steady_cg(&chain, &ship, times[i])).norm();
        let (start, mid, end) = (err(0), err(30), err(60));
        // Measured: a cross current moves the CG 85.7 m; from the course-aligned start the
        // error is 5e-2 m after 30 min and 1e-2 m after 60 min.
        if expect > 1.0 {
            assert!((start - expect).abs() < 1e-6 * expect);
            assert!(
                end < 1e-2 * expect && end < mid,
                "toward {toward}: error {start:.2} m at 0, {mid:.3e} m at 30 min, {end:.3e} m at 60 min"
            );
        } else {
            assert!(end < 1e-6, "toward {toward}: {end:.3e} m");
        }
    }
}

#[test]
fn the_draws_do_not_depend_on_trackers_sensors_or_threads() {
    let sc = at_sea();
    let e = Engagement::from_scenario(&sc).unwrap();
    let runs = 30;
    let small = spec(runs, &["ukf"], &[SensorModel::Cable]);
    let big = spec(runs, &["ekf", "ukf"], &SensorModel::ALL);
    let a = run_study(&e, &small, 1, &|_| {}).unwrap();
    let b = run_study(&e, &big, 2, &|_| {}).unwrap();
    let b1 = run_study(&e, &big, 1, &|_| {}).unwrap();
    assert_eq!(b, b1, "the thread count changed the sums");
    let i = big
        .pairs()
        .iter()
        .position(|p| p.filter == "ukf" && p.sensor == SensorModel::Cable)
        .unwrap();
    assert_eq!(
        a.pairs[0], b.pairs[i],
        "adding trackers and sensors moved a row"
    );
    assert_eq!(a.info, b.info);
    // The run's other draws are those of the same run without a spread (the spread's
    // streams are derived, not shared), and its truth does differ.
    let paper = Engagement::from_scenario(&Scenario::paper()).unwrap();
    for run in 0..5 {
        let (x, y) = (e.draw_run(5, run).unwrap(), paper.draw_run(5, run).unwrap());
        assert_eq!(x.truth, y.truth);
        assert_eq!(x.noise, y.noise);
        let mut rx = x.prior_rng.clone();
        let mut ry = y.prior_rng.clone();
        assert_eq!(rand::Rng::next_u64(&mut rx), rand::Rng::next_u64(&mut ry));
        let g = e.geometry_of(&x);
        assert!(g.truth != paper.geometry.truth);
        assert!(g.poses(SensorModel::Cable) != paper.geometry.poses(SensorModel::Cable));
    }
}

#[test]
fn zero_navigation_spread_leaves_the_trackers_poses_nominal() {
    // The at-sea spread without navigation errors: each run's trackers see the true ship,
    // so their poses are bit for bit the nominal engagement's, and the truth (current and
    // drag, on streams of their own) is the full at-sea run's.
    let full = Engagement::from_scenario(&at_sea()).unwrap();
    let no_nav = Engagement::from_scenario(&at_sea_with(
        "nav_fix_sd_m = 1.0\nnav_bias_sd_m = 2.0",
        "nav_fix_sd_m = 0.0\nnav_bias_sd_m = 0.0",
    ))
    .unwrap();
    for run in 0..5 {
        let d = no_nav.draw_run(2, run).unwrap();
        let g = no_nav.geometry_of(&d);
        assert_eq!(g.assumed, no_nav.geometry.assumed);
        let f = full.draw_run(2, run).unwrap();
        let gf = full.geometry_of(&f);
        assert_eq!(g.truth, gf.truth);
        assert!(gf.assumed != no_nav.geometry.assumed);
        // Navigation errors of a few metres move the assumed ship by a few metres.
        for (a, b) in gf
            .poses(SensorModel::Ship)
            .iter()
            .zip(no_nav.geometry.poses(SensorModel::Ship))
        {
            assert!((a.position - b.position).norm() < 6.0 * 2.0_f64.hypot(1.0));
        }
    }
}

#[test]
fn the_scenario_integrator_is_accurate_for_the_per_run_truth() {
    // paper-at-sea.toml integrates each run's cables with the implicit ROS2 at 3e-5. Against
    // the explicit RK4(3) at 1e-9, the true bearing of the nominal target from the array
    // must not move by more than 1 % of the bearing noise's standard deviation.
    let sc = at_sea();
    let e = Engagement::from_scenario(&sc).unwrap();
    let spread = e.spread.as_ref().unwrap();
    let ship = sc.trajectory().unwrap();
    let times = sc.sample_times().unwrap();
    let tight = IntegratorSettings {
        method: Method::Adaptive {
            rel_tol: 1e-9,
            abs_tol: 1e-9,
            max_step: 10.0,
        },
        max_angular_rate: 10.0,
    };
    let target = tracking::truth::nominal_trajectory(&e.truth_motion, &e.target0, &times);
    let sd = e.bearing_sd;
    for run in 0..3 {
        let chain = spread.truth_chain(&spread.draw(1, run)).unwrap();
        let fast = truth_poses(
            &chain,
            ship.as_ref(),
            &times,
            &sc.integrator_settings(),
            0.0,
        )
        .unwrap();
        let reference = truth_poses(&chain, ship.as_ref(), &times, &tight, 0.0).unwrap();
        for ((a, b), x) in fast.iter().zip(&reference).zip(&target) {
            let p = Vector2::new(x[0], x[1]);
            let da = units::wrap_pi(
                tracking::truth::true_bearing(&p, &a.position)
                    - tracking::truth::true_bearing(&p, &b.position),
            );
            assert!(
                da.abs() < 0.01 * sd,
                "run {run}, t = {} s: {da:.3e} rad",
                a.t
            );
        }
    }
}

#[test]
fn study_toml_records_the_spread() {
    let sc = at_sea();
    let s = spec(4, &["ekf"], &[SensorModel::Cable]);
    let files = study_files(&sc, &s);
    let text = String::from_utf8(files[2].clone()).unwrap();
    assert!(text.contains("[scenario.truth_spread]"), "{text}");
    assert!(text.contains("cdn_log_sd = 0.2"), "{text}");
    assert!(text.contains("current_speed_kn = [0.0, 0.5]"), "{text}");
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_towed-tma"))
}

#[test]
fn bad_spreads_exit_2_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(AT_SEA).unwrap();
    let cases = [
        (
            "cdn_log_sd = 0.2",
            "cdn_log_sd = -0.1",
            "truth_spread.cdn_log_sd",
        ),
        (
            "cdt_log_sd = 0.4",
            "cdt_log_sd = nan",
            "truth_spread.cdt_log_sd",
        ),
        (
            "nav_fix_sd_m = 1.0",
            "nav_fix_sd_m = -1.0",
            "truth_spread.nav_fix_sd_m",
        ),
        (
            "nav_bias_sd_m = 2.0",
            "nav_bias_sd_m = -2.0",
            "truth_spread.nav_bias_sd_m",
        ),
        (
            "nav_bias_time_s = 900.0",
            "nav_bias_time_s = 0.0",
            "truth_spread.nav_bias_time_s",
        ),
        (
            "nav_fix_interval_s = 1.0",
            "nav_fix_interval_s = 0.0",
            "truth_spread.nav_fix_interval_s",
        ),
        (
            "current_speed_kn = [0.0, 0.5]",
            "current_speed_kn = [0.6, 0.5]",
            "truth_spread.current_speed_kn",
        ),
        (
            "current_speed_kn = [0.0, 0.5]",
            "current_speed_kn = [-0.1, 0.5]",
            "truth_spread.current_speed_kn[0]",
        ),
        (
            "current_toward_deg = [0.0, 360.0]",
            "current_toward_deg = [90.0, 10.0]",
            "truth_spread.current_toward_deg",
        ),
        (
            "spin_up_s = 0.0",
            "spin_up_s = -5.0",
            "truth_spread.spin_up_s",
        ),
        ("spin_up_s = 0.0", "spin_up = 5.0", "truth_spread"),
    ];
    for (from, to, field) in cases {
        assert!(text.contains(from), "{from}");
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, text.replace(from, to)).unwrap();
        let out = bin()
            .args(["mc", "--runs", "2", "--quiet", "--scenario"])
            .arg(&path)
            .arg("--out")
            .arg(dir.path().join("out"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{to}: {err}");
        assert!(err.contains(field), "{to}: {err}");
        assert!(out.stdout.is_empty(), "{to} wrote to stdout");
    }
    // The closed loop flies other ship tracks, along which no per-run truth is defined yet.
    let out = bin()
        .args([
            "mc",
            "--runs",
            "2",
            "--quiet",
            "--plan",
            "--scenario",
            AT_SEA,
            "--out",
        ])
        .arg(dir.path().join("plan"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("truth_spread"), "{err}");
}

#[test]
fn a_current_turns_the_3d_truth_array_with_the_relative_flow() {
    // The 3-D chain's equilibrium depends on the ship's velocity through the water only
    // (steady3d::equilibrium: v_r = v - c), and it lies in the vertical plane of v_r (the
    // chain's symmetry about it). So on a straight tow in a current c the 3-D truth array
    // sits, relative to the tow point, exactly where it sits in still water behind a ship
    // moving with v - c: same horizontal offset vector, same depth; and it stays there
    // (started settled, the right-hand side vanishes). Measured: 1.6e-12 m at worst over
    // the four currents and 30 min; the bound 1e-9 m is round-off over 850 m, a wrong
    // current or start is metres.
    let sc = Scenario::paper();
    let settings = sc.integrator_settings_for(3);
    let times: Vec<f64> = (0..=30).map(|i| 60.0 * i as f64).collect();
    let v = units::velocity_from_nautical(units::knots_to_mps(5.0), 140.0);
    for toward in [50.0, 140.0, 230.0, 95.0] {
        let c = units::velocity_from_nautical(units::knots_to_mps(0.5), toward);
        let rel = v - c;
        let rel_course = units::math_rad_to_nautical_deg(rel.y.atan2(rel.x));
        let hold = [Leg::Hold { duration_s: 3600.0 }];
        let sea_ship =
            Schedule::new(Vector2::zeros(), units::knots_to_mps(5.0), 140.0, &hold).unwrap();
        let still_ship = Schedule::new(Vector2::zeros(), rel.norm(), rel_course, &hold).unwrap();
        let sea = sc.cable_model_with(&sc.cable, 3, c).unwrap();
        let still = sc.cable_model_with(&sc.cable, 3, Vector2::zeros()).unwrap();
        let a = truth_poses(&sea, &sea_ship, &times, &settings, 0.0).unwrap();
        let b = truth_poses(&still, &still_ship, &times, &settings, 0.0).unwrap();
        let mut worst: f64 = 0.0;
        for (p, q) in a.iter().zip(&b) {
            let da = p.position - sea_ship.state(p.t).pos;
            let db = q.position - still_ship.state(q.t).pos;
            worst = worst.max((da - db).norm()).max((p.depth - q.depth).abs());
            assert!(
                (da - db).norm() < 1e-9 && (p.depth - q.depth).abs() < 1e-9,
                "toward {toward}, t = {} s: {:.3e} m, depth {:.3e} m",
                p.t,
                (da - db).norm(),
                p.depth - q.depth
            );
            // Behind the tow point along -(v - c), to round-off.
            let cross = (da.x * rel.y - da.y * rel.x) / rel.norm();
            assert!(
                cross.abs() < 1e-9,
                "toward {toward}: {cross:.3e} m off -(v - c)"
            );
            assert!(da.dot(&rel) < 0.0);
        }
        eprintln!("toward {toward}: worst offset or depth difference {worst:.3e} m");
    }
}
