//! The line array end to end: the paper engagement measured by conical angles
//! (`scenarios/paper-line-array.toml`), the two-hypothesis trackers and the array-pose
//! models (docs/tracking.md, *Towed line arrays*).

use nalgebra::Vector2;
use towed_tma::engagement::Engagement;
use towed_tma::engagement::line_array::true_cone;
use towed_tma::montecarlo::cones::{ConeStudySpec, run_cone_study};
use towed_tma::regression::cone_paired_better;
use towed_tma::scenario::Scenario;
use towed_tma::sensor::{ArrayPoseModel, compass_poses};
use towed_tma::tracking::branch_bearings;
use towed_tma::units;

fn scenario() -> Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/paper-line-array.toml"
    );
    Scenario::from_path(std::path::Path::new(path)).unwrap()
}

fn with_sensor(extra: &str) -> towed_tma::Result<Scenario> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/paper-line-array.toml"
    ))
    .unwrap();
    let text = text.replace(
        "heading_bias_deg = 0.0\n",
        &format!("heading_bias_deg = 0.0\n{extra}\n"),
    );
    Scenario::from_toml_str(&text, "test.toml")
}

/// The paired regression test: on the same 300 runs, the cable model beats the wake model,
/// which beats the ship model, in squared final error of the merged two-hypothesis UKF and
/// EKF, each at one-sided significance 1e-6 (1000-run values: p = 3e-57 and 0 for the UKF,
/// 3e-118 and 2e-231 for the EKF; README, *Towed line arrays*).
#[test]
fn cable_beats_wake_beats_ship() {
    let e = Engagement::from_scenario(&scenario()).unwrap();
    let spec = ConeStudySpec {
        seed: 1,
        runs: 0..300,
        filters: vec!["ekf".into(), "ukf".into()],
        models: vec![
            ArrayPoseModel::Ship,
            ArrayPoseModel::Wake,
            ArrayPoseModel::Cable,
        ],
    };
    let s = run_cone_study(&e, &spec).unwrap();
    for f in ["ekf", "ukf"] {
        cone_paired_better(&s, f, ArrayPoseModel::Cable, ArrayPoseModel::Wake, 1e-6).unwrap();
        cone_paired_better(&s, f, ArrayPoseModel::Wake, ArrayPoseModel::Ship, 1e-6).unwrap();
    }
    // Assuming the array along the ship's course costs: most ship-model tracks are lost.
    let ship = s.pair("ukf", ArrayPoseModel::Ship).unwrap();
    let cable = s.pair("ukf", ArrayPoseModel::Cable).unwrap();
    assert!(ship.kept() < cable.kept());
    // Deterministic: the same study twice gives the same records.
    let again = run_cone_study(&e, &spec).unwrap();
    assert_eq!(again, s);
}

/// With a heading-sensor bias of b and no noise, the compass model's headings are the true
/// ones plus b, so both branches of every cone are biased by exactly b.
#[test]
fn a_heading_bias_biases_both_branches() {
    let b = units::deg_to_rad(2.0);
    let e = Engagement::from_scenario(&scenario()).unwrap();
    let truth = &e.geometry.truth;
    let cable = e.geometry.poses(towed_tma::sensor::SensorModel::Cable);
    let normals = vec![1.0; truth.len()];
    let poses = compass_poses(cable, truth, 0.0, b, &normals);
    let draw = e.draw_run(1, 0).unwrap();
    for ((p, t), x) in poses.iter().zip(truth).zip(&draw.truth) {
        assert_eq!(p.position, cable[t_index(truth, t)].position);
        let beta = true_cone(
            t,
            &Vector2::new(x[0], x[1]),
            e.line_array_setup().unwrap().target_depth_m,
        );
        let (tp, ts) = branch_bearings(t.heading, beta);
        let (cp, cs) = branch_bearings(p.heading, beta);
        assert!((units::wrap_pi(cp - tp) - b).abs() < 1e-12);
        assert!((units::wrap_pi(cs - ts) - b).abs() < 1e-12);
    }
    // Noise enters one to one: a normal of 1 with sd s gives s on top of the bias.
    let s = units::deg_to_rad(0.5);
    let noisy = compass_poses(cable, truth, s, b, &normals);
    for (p, t) in noisy.iter().zip(truth) {
        assert!((units::wrap_pi(p.heading - t.heading) - (b + s)).abs() < 1e-12);
    }
    // The study's compass stream is its own: the cable model's results do not change
    // when the compass is added.
    let d = e.draw_run(1, 3).unwrap();
    let before = e.evaluate_cones(&d, "ekf", ArrayPoseModel::Cable).unwrap();
    let _ = e
        .evaluate_cones(&d, "ekf", ArrayPoseModel::Compass)
        .unwrap();
    let after = e.evaluate_cones(&d, "ekf", ArrayPoseModel::Cable).unwrap();
    assert_eq!(before.points, after.points);
}

fn t_index(truth: &[towed_tma::sensor::SensorPose], t: &towed_tma::sensor::SensorPose) -> usize {
    truth.iter().position(|p| p.t == t.t).unwrap()
}

/// Before the turn every run's two hypotheses have weight 1/2: exactly for the EKF (its
/// arithmetic maps the mirror to the mirror) and for the GS-CKF's two-sided mixture and the
/// two MAPs (whose starboard side runs on the mirrored poses: the same bits), to 1e-10 for
/// the UKF and CKF (whose mirrored
/// sigma points are summed in another order; 6.5e-12 at most over 50 runs): no
/// run is resolved by the straight leg under the ship, wake and cable models (the compass
/// model's heading noise really does change the axis from sample to sample, so it is left
/// out).
#[test]
fn no_run_resolves_before_the_turn() {
    let e = Engagement::from_scenario(&scenario()).unwrap();
    for run in 0..20 {
        let d = e.draw_run(7, run).unwrap();
        for f in ["ekf", "ukf", "ckf", "gsckf", "map"] {
            for m in [
                ArrayPoseModel::Ship,
                ArrayPoseModel::Wake,
                ArrayPoseModel::Cable,
            ] {
                let o = e.evaluate_cones(&d, f, m).unwrap();
                for p in &o.points[..=12] {
                    if ["ekf", "gsckf", "map"].contains(&f) {
                        assert_eq!(p.p_starboard, 0.5, "{f}/{} run {run}", m.name());
                    } else {
                        assert!(
                            (p.p_starboard - 0.5).abs() < 1e-10,
                            "{f}/{} run {run}",
                            m.name()
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn line_array_keys_are_validated() {
    let bad = [
        ("endfire_cap_deg = 1.0", "endfire_cap_deg"),
        ("endfire_blind_deg = 50.0", "endfire_blind_deg"),
        ("heading_sigma_deg = -1.0", "heading_sigma_deg"),
        ("heading_bias_deg = 200.0", "heading_bias_deg"),
    ];
    for (line, field) in bad {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/paper-line-array.toml"
        ))
        .unwrap();
        let key = line.split(' ').next().unwrap();
        let text: String = text
            .lines()
            .filter(|l| !l.starts_with(key))
            .collect::<Vec<_>>()
            .join("\n")
            .replace(
                "measurement = \"line_array\"",
                &format!("measurement = \"line_array\"\n{line}"),
            );
        let e = Scenario::from_toml_str(&text, "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains(&format!("sensor.{field}")), "{e}");
    }
    // A line-array key on a bearing sensor is refused, naming it.
    let paper = towed_tma::scenario::PAPER_TOML.replace(
        "bearing_sigma_deg = 1.5",
        "bearing_sigma_deg = 1.5\nendfire_cap_deg = 12.0",
    );
    let e = Scenario::from_toml_str(&paper, "p.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("sensor.endfire_cap_deg") && e.contains("line_array"),
        "{e}"
    );
    let e = with_sensor("cone_noise = \"sine\"")
        .unwrap_err()
        .to_string();
    assert!(e.contains("cone_noise") || e.contains("sine"), "{e}");
    // A tracker that cannot run on cones is refused with the allowed list (every tracker
    // of the registry runs on cones: an unknown name stands in).
    let en = Engagement::from_scenario(&scenario()).unwrap();
    let d = en.draw_run(1, 0).unwrap();
    let e = en
        .evaluate_cones(&d, "nope", ArrayPoseModel::Cable)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ekf, ukf, ckf") && e.contains("gsckf, mpekf, pf, map"),
        "{e}"
    );
}

/// The resolution figure: on `paper-line-array.toml`, 1000 runs, the cable model,
/// the range-parameterised two-hypothesis banks resolve the true side in at least 99 % of
/// runs by the end (measured on the 3-D cone: RP-UKF 99.9 %, RP-EKF 99.1 %; README, *Towed line arrays*),
/// and the median time to resolution is within four samples of the turn's end (16 min).
/// Deterministic (seed 1); the 99 % is the requirement, not a fitted tolerance.
#[test]
fn the_banks_resolve_the_true_side_in_99_percent_of_1000_runs() {
    let e = Engagement::from_scenario(&scenario()).unwrap();
    let spec = ConeStudySpec {
        seed: 1,
        runs: 0..1000,
        filters: vec!["rpekf".into(), "rpukf".into()],
        models: vec![ArrayPoseModel::Cable],
    };
    let s = run_cone_study(&e, &spec).unwrap();
    for p in &s.pairs {
        let (right, _, _) = p.verdicts();
        assert!(right >= 990, "{}: {right} of 1000", p.filter);
        let med = p.resolution_quantile(0.5).unwrap();
        assert!(
            (16..=20).contains(&med),
            "{}: median at sample {med}",
            p.filter
        );
    }
}

/// A line-array study's `summary.csv` keeps every column of the bearing study's, then the
/// resolution columns (issue 12): the resolution columns equal `line_array_summary.csv`'s,
/// lost + kept = runs, and the ANEES is the NEES of the merged estimate averaged over the
/// kept runs and samples, recomputed here run by run from `Engagement::evaluate_cones`.
#[test]
fn the_summary_csv_keeps_the_bearing_columns_and_adds_the_resolution_columns() {
    use towed_tma::montecarlo::SUMMARY_COLUMNS;
    use towed_tma::montecarlo::cones::{cone_study_summary_csv, cone_summary_csv};
    let e = Engagement::from_scenario(&scenario()).unwrap();
    let spec = ConeStudySpec {
        seed: 3,
        runs: 0..24,
        filters: vec!["ekf".into(), "rpukf".into()],
        models: vec![ArrayPoseModel::Ship, ArrayPoseModel::Cable],
    };
    let s = run_cone_study(&e, &spec).unwrap();
    let table = |t: &str| -> Vec<Vec<String>> {
        t.lines()
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect()
    };
    let full = table(&cone_study_summary_csv(&s));
    let res = table(&cone_summary_csv(&s));
    assert_eq!(&full[0][..9], &SUMMARY_COLUMNS[..]);
    assert_eq!(full.len(), 1 + s.pairs.len());
    let col = |name: &str| full[0].iter().position(|c| c == name).unwrap();
    // The resolution columns, named as in line_array_summary.csv, carry its values.
    for name in &res[0][2..] {
        let (i, j) = (col(name), res[0].iter().position(|c| c == name).unwrap());
        for (a, b) in full[1..].iter().zip(&res[1..]) {
            assert_eq!(a[i], b[j], "column {name}");
        }
    }
    for (row, p) in full[1..].iter().zip(&s.pairs) {
        let n: usize = row[col("runs")].parse().unwrap();
        let lost: usize = row[col("runs_lost")].parse().unwrap();
        let kept: usize = row[col("kept")].parse().unwrap();
        assert_eq!((n, lost + kept), (24, 24));
        // The ANEES by hand.
        let (mut sum, mut count) = (0.0, 0usize);
        for run in spec.runs.clone() {
            let draw = e.draw_run(spec.seed, run).unwrap();
            let o = e.evaluate_cones(&draw, &p.filter, p.model).unwrap();
            if let Ok(m) = o
                .metrics
                .as_ref()
                .map_err(|_| ())
                .and_then(|m| if m.lost { Err(()) } else { Ok(m) })
            {
                sum += m.samples.iter().map(|x| x.nees).sum::<f64>();
                count += m.samples.len();
            }
        }
        assert_eq!(count, kept * e.samples());
        if kept > 0 {
            let anees: f64 = row[col("anees")].parse().unwrap();
            let want = sum / count as f64;
            assert!(
                (anees - want).abs() <= 1e-12 * want,
                "{} {}: {anees} vs {want}",
                p.filter,
                p.model.name()
            );
        } else {
            assert_eq!(row[col("anees")], "");
        }
    }
}

/// The study is run block by block ([`CONE_BLOCK`] runs at a time, progress reported
/// after each block) into exact fixed-point sums: the same sums on one thread as on two,
/// the final squared-error sum that of the kept runs' values each rounded to the sums'
/// fixed point, and a paired comparison of a pair with itself (no spread) has p = 1/2 (no
/// evidence either way), never NaN.
#[test]
fn the_study_is_reduced_in_blocks_in_run_order() {
    use std::sync::Mutex;
    use towed_tma::montecarlo::cones::{CONE_BLOCK, run_cone_study_progress};
    let e = Engagement::from_scenario(&scenario()).unwrap();
    let spec = ConeStudySpec {
        seed: 5,
        runs: 7..CONE_BLOCK + 10,
        filters: vec!["ekf".into()],
        models: vec![ArrayPoseModel::Cable],
    };
    let seen = Mutex::new(Vec::new());
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let one = pool(1)
        .install(|| run_cone_study_progress(&e, &spec, &|d| seen.lock().unwrap().push(d)).unwrap());
    assert_eq!(*seen.lock().unwrap(), vec![CONE_BLOCK, CONE_BLOCK + 3]);
    let two = pool(2).install(|| run_cone_study(&e, &spec).unwrap());
    assert_eq!(one, two);
    let p = &one.pairs[0];
    assert_eq!(p.n() as u64, CONE_BLOCK + 3);
    // The final squared-error sum, by hand over the kept runs.
    let mut sum = towed_tma::montecarlo::ErrSum::ZERO;
    for run in spec.runs.clone() {
        let draw = e.draw_run(spec.seed, run).unwrap();
        let o = e
            .evaluate_cones(&draw, "ekf", ArrayPoseModel::Cable)
            .unwrap();
        if let Ok(m) = o.metrics.as_ref() {
            if !m.lost {
                assert!(sum.add(m.samples.last().unwrap().pos_err_m.powi(2)));
            }
        }
    }
    assert_eq!(*p.sq_pos_kept.last().unwrap(), sum);
    assert!(sum.0 > 0);
    let same = one.paired(p, p);
    assert_eq!((same.mean_d_m2, same.se_d_m2, same.p), (0.0, 0.0, 0.5));
}
