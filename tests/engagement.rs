//! The tracking engagement end to end: sensor-position models, the PCRLB at the array,
//! angle safety under rotation, `measure`/`track` against FilterPy, and bad input.

use std::path::Path;
use std::process::Command;

use nalgebra::Vector2;
use towed_tma::engagement::{Engagement, run_rng};
use towed_tma::scenario::Scenario;
use towed_tma::sensor::SensorModel;
use towed_tma::units;

fn scenario(name: &str) -> Scenario {
    Scenario::from_path(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name),
    )
    .unwrap()
}

fn reference(name: &str) -> String {
    format!("{}/tests/reference/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_towed-tma"))
}

/// With a hull-mounted sensor every sensor-position model puts the sensor at the ship; with
/// the towed array they differ by hundreds of metres, and the ship assumption biases the
/// bearing by several degrees at 5 km, more after the turn (many times the 1.5 deg noise).
#[test]
fn sensor_models_coincide_on_the_hull_and_differ_on_the_towed_array() {
    let hull = Engagement::from_scenario(&scenario("hull-benchmark.toml")).unwrap();
    for m in SensorModel::ALL {
        for (a, b) in hull.geometry.poses(m).iter().zip(&hull.geometry.truth) {
            assert_eq!(a.position, b.position);
        }
    }
    let towed = Engagement::from_scenario(&Scenario::paper()).unwrap();
    let nominal: Vec<Vector2<f64>> = {
        let mut x = towed.target0;
        let mut out = vec![];
        for (k, _) in towed.times.iter().enumerate() {
            if k > 0 {
                x[0] += 60.0 * x[2];
                x[1] += 60.0 * x[3];
            }
            out.push(Vector2::new(x[0], x[1]));
        }
        out
    };
    let bias = |m: SensorModel| -> Vec<f64> {
        towed
            .geometry
            .poses(m)
            .iter()
            .zip(&towed.geometry.truth)
            .zip(&nominal)
            .map(|((a, t), p)| {
                let za = (p - a.position).y.atan2((p - a.position).x);
                let zt = (p - t.position).y.atan2((p - t.position).x);
                units::rad_to_deg(units::wrap_pi(za - zt)).abs()
            })
            .collect()
    };
    let ship = bias(SensorModel::Ship);
    let wake = bias(SensorModel::Wake);
    let cable = bias(SensorModel::Cable);
    // At t = 0 the array is 860 m astern across the line of sight (bearing 80 deg from a
    // ship on 140 deg): about 9 deg at 5.4 km.
    assert!(ship[0] > 5.0, "{}", ship[0]);
    let max_ship = ship.iter().cloned().fold(0.0, f64::max);
    assert!(max_ship > 10.0, "{max_ship}");
    // The wake model lays the along-cable lengths on the ship's track: wrong after the turn,
    // and on the first leg as far astern of the 3-D truth as the cable's horizontal layback
    // is shorter than its length (the inclined cable), which the classical cable equations
    // give independently of the chain: 859.95 m of cable to the array CG, 847.17 m of
    // layback (tolerance 0.1 m: the discrete chain's CG against the continuous equations',
    // 0.05 m in depth on `towed-tma steady`).
    assert!(wake.iter().cloned().fold(0.0, f64::max) > 1.5);
    let sc = Scenario::paper();
    let m3 = match sc.cable_model().unwrap() {
        towed_tma::cable::CableModel::Spatial(m) => m,
        towed_tma::cable::CableModel::Planar(_) => panic!("the paper scenario is 3-D"),
    };
    let st = towed_tma::cable::steady3(&m3, units::knots_to_mps(5.0)).unwrap();
    let deficit = m3.planar().length_to_array_cg() - st.classical.array_layback_m[1];
    let (w0, t0) = (
        towed.geometry.poses(SensorModel::Wake)[0].position,
        towed.geometry.truth[0].position,
    );
    assert!(
        ((w0 - t0).norm() - deficit).abs() < 0.1,
        "wake {:.3} m from the truth, layback deficit {deficit:.3} m",
        (w0 - t0).norm()
    );
    // With the planar truth the wake model is exact on the first leg.
    let mut planar = Scenario::paper();
    planar.cable.dimensions = 2;
    let p = Engagement::from_scenario(&planar).unwrap();
    let (w0, t0) = (
        p.geometry.poses(SensorModel::Wake)[0].position,
        p.geometry.truth[0].position,
    );
    assert!((w0 - t0).norm() < 1e-6, "{}", (w0 - t0).norm());
    // The tracker's cable model is the truth's here.
    assert!(cable.iter().all(|&b| b < 1e-9));
}

/// With a towed array the PCRLB is computed at the array: it differs from the bound of the
/// same engagement with the sensor at the ship, and it equals a recursion written here with
/// the array CG positions.
#[test]
fn pcrlb_is_computed_at_the_array() {
    let towed = Engagement::from_scenario(&Scenario::paper()).unwrap();
    let hull = Engagement::from_scenario(&scenario("hull-benchmark.toml")).unwrap();
    let bt = towed.nominal_pcrlb().unwrap();
    let bh = hull.nominal_pcrlb().unwrap();
    let last = bt.len() - 1;
    assert!(
        (bt[last].pos_m - bh[last].pos_m).abs() > 1.0,
        "{} vs {}",
        bt[last].pos_m,
        bh[last].pos_m
    );
    // Independent recursion at the array CGs, q = 9e-6, T = 60 s.
    let q = 9e-6;
    let t = 60.0f64;
    let mut f = nalgebra::Matrix4::identity();
    f[(0, 2)] = t;
    f[(1, 3)] = t;
    let mut qm = nalgebra::Matrix4::zeros();
    for (i, j) in [(0, 2), (1, 3)] {
        qm[(i, i)] = q * t.powi(3) / 3.0;
        qm[(i, j)] = q * t * t / 2.0;
        qm[(j, i)] = q * t * t / 2.0;
        qm[(j, j)] = q * t;
    }
    let sd = units::deg_to_rad(1.5);
    let mut j = towed.initial_information().unwrap();
    let mut x = towed.target0;
    for (k, (pose, bound)) in towed.geometry.truth.iter().zip(&bt).enumerate().skip(1) {
        x = f * x;
        let s = pose.position;
        let (dx, dy) = (x[0] - s.x, x[1] - s.y);
        let r2 = dx * dx + dy * dy;
        let g = nalgebra::Vector4::new(-dy / r2, dx / r2, 0.0, 0.0);
        let p = f * j.try_inverse().unwrap() * f.transpose() + qm;
        j = p.try_inverse().unwrap() + g * g.transpose() / (sd * sd);
        let jinv = j.try_inverse().unwrap();
        let b = (jinv[(0, 0)] + jinv[(1, 1)]).sqrt();
        assert!(
            (b - bound.pos_m).abs() < 1e-6 * b,
            "k = {k}: {b} vs {}",
            bound.pos_m
        );
    }
}

/// Rotates a scenario's geometry by `deg` (nautical, clockwise): ship start and courses,
/// target position and course.
fn rotated(mut sc: Scenario, deg: f64) -> Scenario {
    let r = nalgebra::Rotation2::new(-units::deg_to_rad(deg));
    let p = r * Vector2::new(sc.ship.x_m, sc.ship.y_m);
    sc.ship.x_m = p.x;
    sc.ship.y_m = p.y;
    sc.ship.course_deg = sc.ship.course_deg.map(|c| c + deg);
    for leg in &mut sc.ship.legs {
        if let towed_tma::scenario::LegSpec::Turn { to_course_deg, .. } = leg {
            *to_course_deg += deg;
        }
    }
    let tg = sc.target.as_mut().unwrap();
    let p = r * Vector2::new(tg.x_m, tg.y_m);
    tg.x_m = p.x;
    tg.y_m = p.y;
    tg.course_deg += deg;
    sc
}

/// Angle safety: the trackers give the same errors, to rounding, in every run, when the whole
/// hull benchmark is rotated so that its bearings cross the internal cut at mathematical
/// +/-pi (nautical 270 deg). Rotating by 180 deg maps the bearings 80..175 deg onto
/// 260..355 deg, across the cut in every run, and maps every filter's sigma-point set onto
/// itself (the Cholesky factor of R P R^T with R = -I is that of P), so all filters must
/// agree exactly; rotating by 95.76 deg puts the end of the track (174.24 deg) on the cut, where the EKF
/// (whose algebra is rotation-equivariant; a UKF's sigma points are not) must agree too.
#[test]
fn trackers_are_angle_safe_across_the_cut() {
    let mut base = scenario("hull-benchmark.toml");
    // The truth's process noise is drawn along fixed axes, which a rotation does not
    // carry: use a deterministic truth so that both frames see the same target.
    base.target.as_mut().unwrap().process_noise_m2_s3 = 0.0;
    let a = Engagement::from_scenario(&base).unwrap();
    for (deg, filters) in [(180.0, &["ekf", "ukf", "ckf"][..]), (95.76, &["ekf"][..])] {
        let b = Engagement::from_scenario(&rotated(base.clone(), deg)).unwrap();
        let mut crossing_runs = 0;
        for run in 0..200 {
            let da = a.draw(&mut run_rng(5, run)).unwrap();
            let db = b.draw(&mut run_rng(5, run)).unwrap();
            let crosses = db
                .bearings
                .windows(2)
                .any(|w| (w[0] - w[1]).abs() > std::f64::consts::PI);
            crossing_runs += usize::from(crosses);
            for &f in filters {
                let ea = a.evaluate(&da, a.builtin(f).unwrap(), SensorModel::Ship);
                let eb = b.evaluate(&db, b.builtin(f).unwrap(), SensorModel::Ship);
                let (ea, eb) = (ea.metrics.unwrap(), eb.metrics.unwrap());
                for (sa, sb) in ea.samples.iter().zip(&eb.samples) {
                    // The same arithmetic in a rotated frame: rounding of ~1e-12 relative,
                    // grown by the filter's sensitivity; 1e-6 m is far below anything
                    // physical and far above what a wrong wrap (hundreds of metres) gives.
                    assert!(
                        (sa.pos_err_m - sb.pos_err_m).abs() < 1e-6 * sa.pos_err_m.max(1.0),
                        "{deg} deg, run {run} {f:?}: {} vs {}",
                        sa.pos_err_m,
                        sb.pos_err_m
                    );
                }
            }
        }
        // The test would be empty if no run crossed the cut.
        let need = if deg == 180.0 { 200 } else { 20 };
        assert!(
            crossing_runs >= need,
            "{deg} deg: only {crossing_runs} runs cross the cut"
        );
    }
}

/// Bearings near south wrap in nautical degrees: in the hull benchmark the true bearing ends
/// at 174.2 deg (t = 29 min; 177.5 deg at 30 min) and, with the truth's process noise
/// spreading it by ~2.7 deg, noisy bearings cross +/-180 deg in about one run in 23
/// (measured 171 of 4000). The filters work in mathematical angles, where south is not a cut,
/// and keep their accuracy in those runs.
#[test]
fn noisy_bearings_crossing_south_are_tracked() {
    let e = Engagement::from_scenario(&scenario("hull-benchmark.toml")).unwrap();
    let last_true = {
        let x =
            towed_tma::tracking::truth::nominal_trajectory(&e.truth_motion, &e.target0, &e.times);
        let p = x.last().unwrap();
        let s = e.geometry.truth.last().unwrap().position;
        units::math_rad_to_nautical_deg((p[1] - s.y).atan2(p[0] - s.x))
    };
    assert!((last_true - 174.24).abs() < 0.01, "{last_true}");
    let mut crossing = 0;
    let mut err_cross = vec![];
    let mut err_other = vec![];
    for run in 0..2000 {
        let d = e.draw(&mut run_rng(11, run)).unwrap();
        let naut: Vec<f64> = d
            .bearings
            .iter()
            .map(|&z| units::math_rad_to_nautical_deg_180(z))
            .collect();
        let crosses = naut.windows(2).any(|w| (w[0] - w[1]).abs() > 180.0);
        crossing += usize::from(crosses);
        let m = e
            .evaluate(&d, e.builtin("ukf").unwrap(), SensorModel::Ship)
            .metrics
            .unwrap();
        if !m.lost {
            if crosses {
                err_cross.push(m.final_pos_err_m())
            } else {
                err_other.push(m.final_pos_err_m())
            }
        }
    }
    // Expected ~86 of 2000 (4.3 %); binomial 99.9 % bounds: 58..118.
    assert!(
        (58..=118).contains(&crossing),
        "{crossing} of 2000 runs cross"
    );
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    // Crossing runs are those whose truth drifted furthest south; their RMS error must be
    // of the same order as the others' (a wrap bug would make it kilometres).
    assert!(
        rms(&err_cross) < 2.0 * rms(&err_other),
        "{} vs {}",
        rms(&err_cross),
        rms(&err_other)
    );
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (header, rows)
}

/// `track` on the recorded bearing sequence gives FilterPy's EKF and UKF estimates (same
/// bearings, same prior: range 7000 m, speed 6 kn) to numerical precision.
#[test]
fn track_reproduces_filterpy() {
    let dir = tempfile::tempdir().unwrap();
    let hull = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/hull-benchmark.toml");
    let propagate = dir.path().join("propagate.toml");
    let text = std::fs::read_to_string(&hull).unwrap();
    std::fs::write(
        &propagate,
        text.replace("sigma_points = \"redraw\"", "sigma_points = \"propagate\""),
    )
    .unwrap();
    for (filter, scen, file) in [
        ("ekf", hull.clone(), "hull_track_filterpy_ekf.csv"),
        ("ukf", hull.clone(), "hull_track_filterpy_ukf_redraw.csv"),
        (
            "ukf",
            propagate.clone(),
            "hull_track_filterpy_ukf_propagate.csv",
        ),
    ] {
        let out = dir.path().join(format!("{filter}-{file}"));
        let st = bin()
            .args([
                "track",
                "--bearings",
                &reference("hull_bearings.csv"),
                "--filter",
                filter,
            ])
            .arg("--scenario")
            .arg(&scen)
            .args(["--prior-range-m", "7000", "--prior-speed-kn", "6", "--out"])
            .arg(&out)
            .status()
            .unwrap();
        assert!(st.success());
        let (h1, ours) = read_csv(&out);
        let (h2, theirs) = read_csv(Path::new(&reference(file)));
        assert_eq!(ours.len(), theirs.len());
        for col in [
            "t_s",
            "x_m",
            "y_m",
            "vx_mps",
            "vy_mps",
            "sd_x_m",
            "sd_y_m",
            "range_m",
            "bearing_deg",
            "course_deg",
            "speed_kn",
        ] {
            let i = h1.iter().position(|c| c == col).unwrap();
            let j = h2.iter().position(|c| c == col).unwrap();
            for (a, b) in ours.iter().zip(&theirs) {
                // Numerical precision: both run the same algebra in double precision; 1e-8
                // relative (on the scale of the column's own magnitude) is rounding grown by
                // 30 updates.
                let tol = 1e-8 * b[j].abs().max(1.0);
                assert!(
                    (a[i] - b[j]).abs() < tol,
                    "{file} {col}: {} vs {}",
                    a[i],
                    b[j]
                );
            }
        }
    }
}

/// `measure` and `track` chain: the measured bearings tracked by `track` match the library's
/// own run exactly when the sensor is at the recorded ship positions, and the cable model
/// driven by the recorded 60 s navigation fixes (through the smoothing spline) tracks too.
#[test]
fn measure_and_track_chain() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.csv");
    assert!(
        bin()
            .args(["measure", "--seed", "4", "--run", "2", "--out"])
            .arg(&m)
            .status()
            .unwrap()
            .success()
    );
    let run_track = |sensor: &str| {
        let t = dir.path().join(format!("t-{sensor}.csv"));
        assert!(
            bin()
                .args(["track", "--filter", "ukf", "--sensor", sensor, "--bearings"])
                .arg(&m)
                .args(["--prior-range-m", "5000", "--prior-speed-kn", "4", "--out"])
                .arg(&t)
                .status()
                .unwrap()
                .success()
        );
        read_csv(&t)
    };
    let (h, rows) = run_track("cable");
    let (hm, mrows) = read_csv(&m);
    assert_eq!(rows.len(), 30);
    let ix = h.iter().position(|c| c == "x_m").unwrap();
    let tx = hm.iter().position(|c| c == "true_x_m").unwrap();
    let last = rows.len() - 1;
    let err = (rows[last][ix] - mrows[last][tx]).abs();
    assert!(err < 1000.0, "final x error {err} m");
    let (_, rows) = run_track("ship");
    // The same run through the library with a fixed prior gives the same estimate.
    let mut sc = Scenario::paper();
    sc.tracker.prior_means = towed_tma::scenario::PriorMeans::Fixed;
    let e = Engagement::from_scenario(&sc).unwrap();
    let d = e.draw(&mut run_rng(4, 2)).unwrap();
    let mut track = vec![];
    e.track(&d, e.builtin("ukf").unwrap(), SensorModel::Ship, &mut track)
        .unwrap();
    // The CSV carries shortest round-trip decimals: the re-read bearings are bit-exact, so
    // the estimates agree to rounding.
    assert!((track[last].state.mean[0] - rows[last][ix]).abs() < 1e-6);
}

#[test]
fn bad_bearing_files_are_errors_with_the_line_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("t_s,x\n0,1\n", "line 1", "bearing_deg"),
        ("t_s,bearing_deg\n0,10\n60,abc\n", "line 3", "not a number"),
        ("t_s,bearing_deg\n0,10\n60,inf\n", "line 3", "finite"),
        (
            "t_s,bearing_deg\n0,10\n60,12\n30,13\n",
            "line 4",
            "increase",
        ),
        ("t_s,bearing_deg\n0,10\n60,400\n", "line 3", "[-360, 360]"),
        ("t_s,bearing_deg,ship_x_m\n0,10,0\n", "line 1", "ship_y_m"),
        ("t_s,bearing_deg\n0,10\n60\n", "line 3", "row"),
    ];
    for (i, (text, line, needle)) in cases.iter().enumerate() {
        let f = dir.path().join(format!("b{i}.csv"));
        std::fs::write(&f, text).unwrap();
        let out = dir.path().join(format!("o{i}.csv"));
        let o = bin()
            .arg("track")
            .arg("--bearings")
            .arg(&f)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{text:?}: {err}");
        assert!(
            err.contains(line) && err.contains(needle),
            "{text:?}: {err}"
        );
        assert!(!out.exists(), "output written despite the error");
    }
    // --sensor recorded without sensor columns.
    let f = dir.path().join("ok.csv");
    std::fs::write(&f, "t_s,bearing_deg\n0,10\n60,12\n").unwrap();
    let o = bin()
        .arg("track")
        .arg("--bearings")
        .arg(&f)
        .args(["--sensor", "recorded"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("sensor_x_m"));
}

#[test]
fn bad_tracking_scenario_values_name_the_field() {
    let base = towed_tma::scenario::PAPER_TOML;
    let cases = [
        (
            "bearing_sigma_deg = 1.5",
            "bearing_sigma_deg = 0.0",
            "sensor.bearing_sigma_deg",
        ),
        ("samples = 30", "samples = 1", "sensor.samples"),
        (
            "interval_s = 60.0",
            "interval_s = -60.0",
            "sensor.interval_s",
        ),
        ("mount = \"towed\"", "mount = \"dipping\"", "sensor.mount"),
        ("speed_kn = 4.0", "speed_kn = -4.0", "target.speed_kn"),
        (
            "process_noise_m2_s3 = 9e-6      #",
            "process_noise_m2_s3 = -1.0      #",
            "target.process_noise_m2_s3",
        ),
        (
            "prior_range_sigma_m = 2000.0",
            "prior_range_sigma_m = 0.0",
            "tracker.prior_range_sigma_m",
        ),
        (
            "prior_means = \"drawn\"",
            "prior_means = \"guessed\"",
            "tracker.prior_means",
        ),
        (
            "track_loss_m = 1000.0",
            "track_loss_m = nan",
            "tracker.track_loss_m",
        ),
        ("kappa = -1.0", "kappa = -5.0", "tracker.ukf.kappa"),
        ("alpha = 1.0", "alpha = 0.0", "tracker.ukf.alpha"),
        (
            "[tracker.ukf]",
            "[tracker.cable]\ncable_links = 0\n\n[tracker.ukf]",
            "tracker.cable.cable_links",
        ),
        (
            "[tracker.ukf]",
            "[tracker.cable]\ncdn_scale = -1.0\n\n[tracker.ukf]",
            "tracker.cable.cdn_scale",
        ),
        (
            "[tracker.ukf]",
            "[tracker.cable]\nlinks = 3\n\n[tracker.ukf]",
            "tracker.cable",
        ),
    ];
    for (from, to, field) in cases {
        assert!(base.contains(from), "{from}");
        let e = Scenario::from_toml_str(&base.replacen(from, to, 1), "t.toml").unwrap_err();
        assert!(e.to_string().contains(field), "{field}: {e}");
    }
}
