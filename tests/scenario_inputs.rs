//! Bad input never panics: every bad scenario field, navigation CSV or flag is a clear error
//! naming the file and the field.

use std::process::Command;

use towed_tma::Error;
use towed_tma::scenario::{PAPER_TOML, Scenario};
use towed_tma::ship::{NavTrack, Trajectory};

fn load(text: &str) -> Result<Scenario, Error> {
    Scenario::from_toml_str(text, "test.toml")
}

/// Replaces the first occurrence of `from` in the paper scenario (which must exist).
fn paper_with(from: &str, to: &str) -> String {
    assert!(
        PAPER_TOML.contains(from),
        "fixture does not contain {from:?}"
    );
    PAPER_TOML.replacen(from, to, 1)
}

#[track_caller]
fn assert_field_error(text: &str, field: &str, needle: &str) {
    match load(text) {
        Ok(_) => panic!("accepted a bad scenario (expected an error on {field})"),
        Err(e) => {
            let msg = e.to_string();
            assert!(e.is_input(), "{msg}");
            assert!(msg.starts_with("test.toml: "), "no file name: {msg}");
            assert!(msg.contains(field), "error does not name {field}: {msg}");
            assert!(msg.contains(needle), "error does not say {needle:?}: {msg}");
        }
    }
}

#[test]
fn the_embedded_scenario_is_valid_and_round_trips() {
    let sc = load(PAPER_TOML).unwrap();
    let again = load(&sc.to_toml()).unwrap();
    assert_eq!(sc.cable, again.cable);
    assert_eq!(sc.ship, again.ship);
    let files = ["scenarios/paper.toml"];
    for f in files {
        Scenario::from_path(std::path::Path::new(f)).unwrap();
    }
}

#[test]
fn bad_section_values_name_the_field() {
    let cases = [
        (
            "length_m = 723.0",
            "length_m = -723.0",
            "cable.sections[0].length_m",
            "> 0",
        ),
        (
            "length_m = 723.0",
            "length_m = 0.0",
            "cable.sections[0].length_m",
            "> 0",
        ),
        (
            "length_m = 273.9",
            "length_m = nan",
            "cable.sections[1].length_m",
            "finite",
        ),
        (
            "diameter_m = 0.041",
            "diameter_m = 0.0",
            "cable.sections[0].diameter_m",
            "> 0",
        ),
        (
            "mass_per_length_kg_m = 5.07",
            "mass_per_length_kg_m = -1.0",
            "cable.sections[1].mass_per_length_kg_m",
            "> 0",
        ),
        ("cdn = 2.0", "cdn = -2.0", "cable.sections[0].cdn", ">= 0"),
        (
            "cdt = 0.009",
            "cdt = inf",
            "cable.sections[1].cdt",
            "finite",
        ),
        ("ca = 1.0", "ca = -0.5", "cable.sections[0].ca", ">= 0"),
        ("links = 20", "links = 0", "cable.sections[0].links", "1..="),
        (
            "links = 6",
            "links = -3",
            "cable.sections[1].links",
            "invalid value",
        ),
        (
            "links = 6",
            "links = 2.5",
            "cable.sections[1].links",
            "invalid type",
        ),
        (
            "quadrature_points = 5",
            "quadrature_points = 0",
            "cable.quadrature_points",
            "1..=",
        ),
        (
            "quadrature_points = 5",
            "quadrature_points = 65",
            "cable.quadrature_points",
            "1..=",
        ),
        (
            "drag = \"morison\"",
            "drag = \"stokes\"",
            "cable.drag",
            "morison",
        ),
        (
            "array = true",
            "array = false",
            "cable.sections",
            "exactly one",
        ),
    ];
    for (from, to, field, needle) in cases {
        assert_field_error(&paper_with(from, to), field, needle);
    }
}

#[test]
fn bad_ship_values_name_the_field() {
    let cases = [
        ("speed_kn = 5.0", "speed_kn = 0.0", "ship.speed_kn", "> 0"),
        ("speed_kn = 5.0", "speed_kn = -5.0", "ship.speed_kn", "> 0"),
        ("speed_kn = 5.0", "", "ship.speed_kn", "missing"),
        (
            "course_deg = 140.0",
            "course_deg = nan",
            "ship.course_deg",
            "finite",
        ),
        ("course_deg = 140.0", "", "ship.course_deg", "missing"),
        ("x_m = 0.0", "x_m = inf", "ship.x_m", "finite"),
        (
            "duration_s = 720.0",
            "duration_s = 0.0",
            "ship.legs[0].duration_s",
            "> 0",
        ),
        (
            "duration_s = 720.0",
            "duration_s = -1.0",
            "ship.legs[0].duration_s",
            "> 0",
        ),
        (
            "rate_deg_per_min = 30.0",
            "rate_deg_per_min = 0.0",
            "ship.legs[1].rate_deg_per_min",
            "> 0 deg/min for a course change",
        ),
        (
            "rate_deg_per_min = 30.0",
            "rate_deg_per_min = nan",
            "ship.legs[1].rate_deg_per_min",
            "> 0",
        ),
        (
            "to_course_deg = 20.0",
            "to_course_deg = 140.0",
            "ship.legs[1].to_course_deg",
            "change",
        ),
        // Inside a tagged leg the path stops at the leg; the message names the value.
        (
            "direction = \"port\"",
            "direction = \"left\"",
            "ship.legs[1]",
            "unknown variant `left`",
        ),
        (
            "kind = \"hold\"",
            "kind = \"loiter\"",
            "ship.legs[0]",
            "hold",
        ),
        (
            "kind = \"hold\"\nduration_s",
            "kind = \"hold\"\nlength_s",
            "ship.legs[0]",
            "length_s",
        ),
    ];
    for (from, to, field, needle) in cases {
        assert_field_error(&paper_with(from, to), field, needle);
    }
}

#[test]
fn bad_other_values_name_the_field() {
    let cases = [
        (
            "density_kg_m3 = 1000.0",
            "density_kg_m3 = 0.0",
            "water.density_kg_m3",
            "> 0",
        ),
        (
            "density_kg_m3 = 1000.0",
            "density_kg_m3 = 1000.0\ncurrent_speed_kn = -1.0",
            "water.current_speed_kn",
            ">= 0",
        ),
        (
            "max_step_s = 10.0",
            "max_step_s = 10.0\nrel_tol = 0.0",
            "integrator.rel_tol",
            "> 0",
        ),
        (
            "max_step_s = 10.0",
            "max_step_s = 10.0\nabs_tol = -1e-6",
            "integrator.abs_tol",
            "> 0",
        ),
        (
            "max_step_s = 10.0",
            "max_step_s = 0.0",
            "integrator.max_step_s",
            "> 0",
        ),
        (
            "max_step_s = 10.0",
            "max_step_s = 10.0\nmethod = \"euler\"",
            "integrator.method",
            "adaptive",
        ),
        (
            "max_step_s = 10.0",
            "max_step_s = 10.0\nmethod = \"rk4\"\ndt_s = 0.0",
            "integrator.dt_s",
            "> 0",
        ),
        (
            "duration_s = 1800.0",
            "duration_s = -1.0",
            "simulation.duration_s",
            "> 0",
        ),
        (
            "every_s = 10.0",
            "every_s = 0.0",
            "simulation.every_s",
            "> 0",
        ),
    ];
    for (from, to, field, needle) in cases {
        assert_field_error(&paper_with(from, to), field, needle);
    }
}

/// The 3-D keys (issue 13): tow depth, gravity, dimensions, and densities that make no sense.
#[test]
fn bad_three_dimensional_values_name_the_field() {
    let cases = [
        (
            "course_deg = 140.0",
            "course_deg = 140.0\ntow_depth_m = -5.0",
            "ship.tow_depth_m",
            ">= 0",
        ),
        (
            "course_deg = 140.0",
            "course_deg = 140.0\ntow_depth_m = nan",
            "ship.tow_depth_m",
            ">= 0",
        ),
        (
            "density_kg_m3 = 1000.0",
            "density_kg_m3 = 1000.0\ngravity_m_s2 = -9.8",
            "water.gravity_m_s2",
            ">= 0",
        ),
        (
            "density_kg_m3 = 1000.0",
            "density_kg_m3 = 1000.0\ngravity_m_s2 = nan",
            "water.gravity_m_s2",
            ">= 0",
        ),
        (
            "density_kg_m3 = 1000.0",
            "density_kg_m3 = -1000.0",
            "water.density_kg_m3",
            "> 0",
        ),
        (
            "density_kg_m3 = 1000.0",
            "density_kg_m3 = 1.0e6",
            "water.density_kg_m3",
            "(0, 2000]",
        ),
        // 2.33 kg/m on a 0.041 mm diameter: 1.8e9 kg/m^3.
        (
            "diameter_m = 0.041",
            "diameter_m = 0.000041",
            "cable.sections[0].mass_per_length_kg_m",
            "denser than any solid",
        ),
        (
            "dimensions = 3",
            "dimensions = 4",
            "cable.dimensions",
            "3 (the chain in three dimensions) or 2",
        ),
        (
            "[tracker.ukf]",
            "[tracker.cable]\ndimensions = 1\n\n[tracker.ukf]",
            "tracker.cable.dimensions",
            "or 2",
        ),
    ];
    for (from, to, field, needle) in cases {
        assert_field_error(&paper_with(from, to), field, needle);
    }
    let planar = paper_with("dimensions = 3", "dimensions = 2");
    load(&planar).unwrap();
    let with_depth = planar.replacen(
        "course_deg = 140.0",
        "course_deg = 140.0\ntow_depth_m = 5.0",
        1,
    );
    assert_field_error(&with_depth, "ship.tow_depth_m", "3-D cable model");
    let with_g = planar.replacen(
        "density_kg_m3 = 1000.0",
        "density_kg_m3 = 1000.0\ngravity_m_s2 = 9.8",
        1,
    );
    assert_field_error(&with_g, "water.gravity_m_s2", "3-D cable model");
    // ... unless the tracker's own model is 3-D, which uses them.
    let tracker3 = with_depth.replacen(
        "[tracker.ukf]",
        "[tracker.cable]\ndimensions = 3\n\n[tracker.ukf]",
        1,
    );
    let sc = load(&tracker3).unwrap();
    assert_eq!(
        (sc.cable.dimensions, sc.tracker_dimensions(), sc.tow_depth()),
        (2, 3, 5.0)
    );
    // A target depth below the surface.
    assert_field_error(
        &paper_with("course_deg = 220.0", "course_deg = 220.0\ndepth_m = -1.0"),
        "target.depth_m",
        ">= 0",
    );
}

/// The defaults of the 3-D keys, and the resolved file keeps them unwritten (so that a
/// resolved 3-D scenario turned planar stays valid).
#[test]
fn three_dimensional_defaults() {
    let sc = Scenario::paper();
    assert_eq!(sc.cable.dimensions, 3);
    assert_eq!(sc.tracker_dimensions(), 3);
    assert_eq!(sc.gravity(), 9.80665);
    assert_eq!(sc.tow_depth(), 5.0);
    assert_eq!(sc.target.as_ref().unwrap().depth_m, 0.0);
    let text = sc.to_toml();
    assert!(
        !text.contains("tow_depth_m") && !text.contains("gravity_m_s2"),
        "{text}"
    );
    assert!(!text.contains("rel_tol"), "{text}");
    use towed_tma::cable::Method;
    assert!(matches!(
        sc.integrator_settings().method,
        Method::Implicit {
            rel_tol: 1e-5,
            abs_tol: 1e-5,
            ..
        }
    ));
    assert!(matches!(
        sc.integrator_settings_for(2).method,
        Method::Adaptive {
            rel_tol: 1e-6,
            abs_tol: 1e-6,
            ..
        }
    ));
}

#[test]
fn unknown_keys_and_syntax_errors_are_rejected() {
    assert_field_error(
        &paper_with("cdn = 2.0", "cdn = 2.0\ncdx = 1.0"),
        "cable.sections[0]",
        "cdx",
    );
    assert_field_error(
        &paper_with("[water]", "[water]\nsalinity = 35.0"),
        "water",
        "salinity",
    );
    assert_field_error(
        &paper_with("[simulation]", "[simulaton]"),
        "simulaton",
        "unknown field",
    );
    assert_field_error(&format!("{PAPER_TOML}\nspeed_kn = "), "(syntax)", "line");
    assert_field_error(
        &paper_with("speed_kn = 5.0", "speed_kn = \"fast\""),
        "ship.speed_kn",
        "invalid type",
    );
}

#[test]
fn unreadable_file_is_an_io_error_naming_the_file() {
    let e = Scenario::from_path(std::path::Path::new("/nonexistent/scenario.toml")).unwrap_err();
    assert!(e.is_input());
    assert!(e.to_string().contains("/nonexistent/scenario.toml"), "{e}");
}

#[test]
fn malformed_navigation_csv_is_an_error_with_the_line() {
    let cases = [
        ("t_s,x_m\n0,1\n", 1, "missing column 'y_m'"),
        ("t_s,x_m,y_m\n0,0,0\n10,abc,0\n", 3, "not a number"),
        ("t_s,x_m,y_m\n0,0,0\n10,NaN,0\n", 3, "finite"),
        (
            "t_s,x_m,y_m\n0,0,0\n10,5,0\n10,6,0\n",
            4,
            "increase strictly",
        ),
        (
            "t_s,x_m,y_m\n0,0,0\n10,5,0\n5,6,0\n",
            4,
            "increase strictly",
        ),
        ("t_s,x_m,y_m\n0,0,0\n10,5\n", 3, "row"),
        ("t_s,x_m,y_m\n", 2, "no data rows"),
    ];
    for (text, line, needle) in cases {
        let e = NavTrack::from_csv_str(text, "nav.csv", 0.0).unwrap_err();
        let msg = e.to_string();
        assert!(e.is_input(), "{msg}");
        assert!(msg.starts_with(&format!("nav.csv: line {line}:")), "{msg}");
        assert!(msg.contains(needle), "{msg}");
    }
    let e = NavTrack::from_csv_str("t_s,x_m,y_m\n0,0,0\n", "nav.csv", 0.0).unwrap_err();
    assert!(e.to_string().contains("at least 2"), "{e}");
}

/// The recorded-track interpolant: a constant-rate turn sampled every 10 s is reproduced,
/// with velocity and acceleration from the spline's derivatives.
#[test]
fn navigation_spline_reproduces_a_turn() {
    let (r, w) = (300.0, 0.01);
    let fixes: Vec<(f64, f64, f64)> = (0..=100)
        .map(|i| {
            let t = f64::from(i) * 10.0;
            (t, r * (w * t).cos(), r * (w * t).sin())
        })
        .collect();
    let nav = NavTrack::new(&fixes, 0.0).unwrap();
    for t in [105.0, 503.0, 777.7] {
        let st = nav.state(t);
        let p = nalgebra::Vector2::new(r * (w * t).cos(), r * (w * t).sin());
        let v = nalgebra::Vector2::new(-r * w * (w * t).sin(), r * w * (w * t).cos());
        let a = -p * w * w;
        // Cubic spline errors with h = 10 s: position ~ (5/384) h^4 |x''''| = 4e-4 m,
        // velocity ~ h^3 |x''''| / 24 = 1.3e-4 m/s, acceleration ~ h^2 |x''''| / 12 = 3e-5.
        assert!((st.pos - p).norm() < 1e-3, "pos at {t}");
        assert!((st.vel - v).norm() < 3e-4, "vel at {t}");
        assert!(
            (st.acc - a).norm() < 1e-4,
            "acc at {t}: {} vs {}",
            st.acc,
            a
        );
    }
    // Distance run equals speed * time on a constant-speed track. The natural end
    // conditions (zero second derivative at the first fix, where the truth has r w^2) cost
    // ~h^2 r w^2 / 2 = 1.5e-3 m/s of speed over the first interval: ~1e-2 m of distance.
    assert!((nav.distance_run(500.0) - 500.0 * r * w).abs() < 1e-2);
    assert!((nav.time_at_distance(1234.5) - 1234.5 / (r * w)).abs() < 1e-2 / (r * w));
}

/// With noisy fixes the smoothing spline (lambda by Reinsch's criterion) recovers the
/// acceleration far better than interpolating the noise.
#[test]
fn smoothing_spline_filters_noisy_fixes() {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let noise = Normal::new(0.0, 3.0).unwrap();
    let v = 2.5;
    let fixes: Vec<(f64, f64, f64)> = (0..=600)
        .map(|i| {
            let t = f64::from(i);
            (t, v * t + noise.sample(&mut rng), noise.sample(&mut rng))
        })
        .collect();
    let interp = NavTrack::new(&fixes, 0.0).unwrap();
    let smooth = NavTrack::new(&fixes, 3.0).unwrap();
    assert!(smooth.lambda() > 0.0);
    let rms = |nav: &NavTrack| {
        let n = 500;
        let s: f64 = (0..n)
            .map(|i| nav.state(50.0 + f64::from(i)).acc.norm_squared())
            .sum();
        (s / f64::from(n)).sqrt()
    };
    let (ri, rs) = (rms(&interp), rms(&smooth));
    // Interpolating 3 m noise at 1 s spacing gives accelerations of order 10 m/s^2; the
    // smoothing spline's should be at least 100 times smaller (the truth is zero).
    assert!(rs * 100.0 < ri, "smoothed {rs} vs interpolated {ri}");
    let vel = smooth.state(300.0).vel;
    assert!((vel.x - v).abs() < 0.1 && vel.y.abs() < 0.1, "{vel}");
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_towed-tma"))
}

#[test]
fn cli_bad_input_exits_2_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, paper_with("links = 20", "links = 0")).unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "simulate".into(),
                "--scenario".into(),
                bad.display().to_string(),
            ],
            "cable.sections[0].links",
        ),
        (
            vec![
                "simulate".into(),
                "--scenario".into(),
                "/nonexistent.toml".into(),
            ],
            "/nonexistent.toml",
        ),
        (
            vec!["simulate".into(), "--cable-links".into(), "0".into()],
            "--cable-links",
        ),
        (vec!["simulate".into(), "--every=-1".into()], "--every"),
        (
            vec!["simulate".into(), "--drag".into(), "stokes".into()],
            "--drag",
        ),
        (
            vec!["simulate".into(), "--added-mass".into(), "nan".into()],
            "--added-mass",
        ),
        (vec!["simulate".into(), "--bogus".into()], "--bogus"),
        (
            vec!["simulate".into(), "--dimensions".into(), "4".into()],
            "--dimensions",
        ),
        (
            vec![
                "simulate".into(),
                "--out".into(),
                "/nonexistent-dir/out.csv".into(),
            ],
            "/nonexistent-dir/out.csv",
        ),
    ];
    for (args, needle) in cases {
        let out = bin().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?} wrote to stdout");
    }
}

#[test]
fn cli_simulate_writes_the_contract_columns() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sim.csv");
    let st = bin()
        .args(["simulate", "--every", "300", "--nodes", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with(
        "t_s,ship_x_m,ship_y_m,ship_course_deg,array_cg_x_m,array_cg_y_m,array_heading_deg,\
         array_head_x_m,array_head_y_m,array_tail_x_m,array_tail_y_m,array_cg_z_m,\
         array_head_z_m,array_tail_z_m,tow_tension_n,array_pitch_deg,node_0_x_m,node_0_y_m,\
         node_0_z_m"
    ));
    assert!(header.ends_with("node_26_x_m,node_26_y_m,node_26_z_m"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 7); // 0, 300, ..., 1800
    for r in &rows {
        let v: Vec<f64> = r.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(v.len(), 16 + 3 * 27);
        assert!((0.0..360.0).contains(&v[3]) && (0.0..360.0).contains(&v[6]));
        // The 3-D truth: the tow point (node 0) at the default 5 m, the array CG deeper than
        // its head and shallower than its tail, the chord head up, a taut tow line.
        assert_eq!(v[16 + 2], 5.0);
        assert!(
            v[12] < v[11] && v[11] < v[13],
            "head {} cg {} tail {}",
            v[12],
            v[11],
            v[13]
        );
        assert!(v[15] > 0.0 && v[14] > 1000.0);
    }
    // The planar chain: every z and pitch 0.
    let o = bin()
        .args(["simulate", "--dimensions", "2", "--every", "600", "--nodes"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for r in String::from_utf8_lossy(&o.stdout).lines().skip(1) {
        let v: Vec<f64> = r.split(',').map(|x| x.parse().unwrap()).collect();
        assert!(v[11..14].iter().all(|&z| z == 0.0) && v[15] == 0.0, "{r}");
        assert!(v[14] > 0.0);
        assert!((0..27).all(|k| v[16 + 3 * k + 2] == 0.0), "{r}");
    }
    // The wake model on the same schedule, to stdout.
    let o = bin()
        .args(["simulate", "--model", "wake", "--every", "600"])
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 5);
}
