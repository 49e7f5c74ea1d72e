//! Convergence checks of the cable-array engine: the integrators' orders and their
//! agreement, link refinement, the wake model against the cable model, the ship schedule's
//! kinematics and the steady state against the critical angle. Every tolerance is derived
//! in a comment next to it. (Split from tests/cable_physics.rs.)

use nalgebra::Vector2;

use towed_tma::cable::{
    self, ChainModel, DragLaw, IntegratorSettings, Method, SectionProps, simulate, wake_pose,
};
use towed_tma::scenario::Scenario;
use towed_tma::ship::{Leg, Schedule, Trajectory, TurnDirection};
use towed_tma::units;

mod chain2;
use chain2::{paper_model, straight_schedule};

fn cg_at(
    model: &ChainModel,
    ship: &dyn Trajectory,
    times: &[f64],
    method: Method,
) -> Vec<Vector2<f64>> {
    let settings = IntegratorSettings {
        method,
        max_angular_rate: 10.0,
    };
    let run = simulate(model, ship, times, &settings).unwrap();
    run.poses(model).iter().map(|p| p.cg).collect()
}

fn max_dist(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max)
}

/// Fixed-step RK4 converges at fourth order on the paper scenario's turn: halving dt
/// divides the error by ~16. The paper's drag law is used because it is smooth in the state;
/// Morison drag `|v_n| v_n` has a discontinuous second derivative where v_n changes sign at
/// a quadrature point, which lowers the observed order towards 3 (seen: 3.45).
#[test]
fn rk4_converges_at_fourth_order() {
    let model = paper_model(4, 2, 1.0, DragLaw::Paper);
    let sc = Scenario::paper();
    let ship = sc.schedule().unwrap();
    let times: Vec<f64> = (0..=12).map(|i| 700.0 + f64::from(i) * 25.0).collect();
    let reference = cg_at(&model, &ship, &times, Method::Rk4 { dt: 0.0125 });
    let errs: Vec<f64> = [0.2, 0.1, 0.05]
        .iter()
        .map(|&dt| {
            max_dist(
                &cg_at(&model, &ship, &times, Method::Rk4 { dt }),
                &reference,
            )
        })
        .collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        // Asymptotic order 4; the pre-asymptotic range and the reference's own error
        // (16^2 smaller than the finest) keep the observed order within 3.5..4.5.
        assert!(
            (3.5..4.5).contains(&order),
            "observed order {order} from {errs:?}"
        );
    }
}

/// The adaptive integrator agrees with fine-step RK4 over the whole paper scenario.
#[test]
fn adaptive_agrees_with_fine_rk4() {
    let model = paper_model(20, 6, 1.0, DragLaw::Morison);
    let sc = Scenario::paper();
    let ship = sc.schedule().unwrap();
    let times: Vec<f64> = sc.output_times().collect();
    let fine = cg_at(&model, &ship, &times, Method::Rk4 { dt: 0.05 });
    let adaptive = cg_at(&model, &ship, &times, sc.integrator_settings_for(2).method);
    let d = max_dist(&fine, &adaptive);
    // Tolerance 1e-6 (rad, rad/s) on ~1000 m of chain: ~1 mm per unit of accumulated error;
    // the integration accumulates over ~3500 steps but the chain is strongly damped, so the
    // global error stays at the centimetre level. Fine RK4 at dt = 0.05 s is ~1e-6 m accurate.
    assert!(d < 0.05, "adaptive vs fine RK4: {d} m");
    let dp = cg_at(
        &model,
        &ship,
        &times,
        Method::Dopri5 {
            rel_tol: 1e-6,
            abs_tol: 1e-6,
            max_step: 10.0,
        },
    );
    assert!(max_dist(&fine, &dp) < 0.05);
    // The Rosenbrock-W method is second order: at tolerance 1e-6 it is within 1 mm of the
    // fine RK4 path (measured 0.001 m), at 1e-5 within 2 cm (measured 0.014 m).
    for (tol, bound) in [(1e-6, 0.005), (1e-5, 0.05)] {
        let im = cg_at(
            &model,
            &ship,
            &times,
            Method::Implicit {
                rel_tol: tol,
                abs_tol: tol,
                max_step: 10.0,
            },
        );
        let d = max_dist(&fine, &im);
        assert!(d < bound, "implicit at {tol}: {d} m");
    }
}

/// The linearly implicit method is stable where explicit ones are not: a fine chain (200 +
/// 60 links, link transverse frequencies ~30 rad/s) on a straight tow takes steps of the
/// maximum size, and through the turn it agrees with the explicit adaptive method.
#[test]
fn implicit_method_takes_large_steps_on_fine_chains() {
    let model = paper_model(200, 60, 1.0, DragLaw::Morison);
    let ship = straight_schedule(140.0);
    let times = [0.0, 300.0];
    let settings = IntegratorSettings {
        method: Method::Implicit {
            rel_tol: 1e-6,
            abs_tol: 1e-6,
            max_step: 10.0,
        },
        ..Default::default()
    };
    let run = simulate(&model, &ship, &times, &settings).unwrap();
    // An explicit method needs ~2.8 / 30 s steps here (>3000 steps); the W-method's stable
    // steps grow geometrically to the 10 s maximum.
    assert!(run.stats.steps < 60, "{:?}", run.stats);
    let sc = Scenario::paper();
    let turn = sc.schedule().unwrap();
    let times: Vec<f64> = (0..=8).map(|i| 700.0 + f64::from(i) * 40.0).collect();
    let coarse = paper_model(100, 30, 1.0, DragLaw::Morison);
    let a = cg_at(&coarse, &turn, &times, sc.integrator_settings_for(2).method);
    let b = cg_at(&coarse, &turn, &times, settings.method);
    // Both integrate the same model to ~1e-6 tolerance: within 1 cm.
    assert!(max_dist(&a, &b) < 0.01, "{}", max_dist(&a, &b));
}

/// Refining the links converges the array CG path: the error against a fine chain falls
/// monotonically and roughly at second order.
#[test]
fn refining_links_converges_the_array_cg_path() {
    let sc = Scenario::paper();
    let ship = sc.schedule().unwrap();
    let times: Vec<f64> = (0..=60).map(|i| f64::from(i) * 30.0).collect();
    let method = sc.integrator_settings_for(2).method;
    let reference = cg_at(
        &paper_model(160, 48, 1.0, DragLaw::Morison),
        &ship,
        &times,
        method,
    );
    let errs: Vec<f64> = [(5, 2), (10, 3), (20, 6), (40, 12)]
        .iter()
        .map(|&(c, a)| {
            max_dist(
                &cg_at(
                    &paper_model(c, a, 1.0, DragLaw::Morison),
                    &ship,
                    &times,
                    method,
                ),
                &reference,
            )
        })
        .collect();
    for w in errs.windows(2) {
        assert!(w[1] < w[0], "not converging: {errs:?}");
    }
    // Doubling the links divides the error by ~4 (second order in the link length); allow
    // an observed ratio above 2.5 (the ratios of section links are not exactly 2).
    let ratio = errs[2] / errs[3];
    assert!(ratio > 2.5, "convergence ratio {ratio} from {errs:?}");
}

/// On a straight course the wake-following model coincides with the cable model.
#[test]
fn wake_model_is_exact_on_a_straight_course() {
    let model = paper_model(20, 6, 1.0, DragLaw::Morison);
    let ship = straight_schedule(37.0);
    for t in [0.0, 100.0, 1000.0] {
        let pose = wake_pose(&model, &ship, t);
        let run = simulate(&model, &ship, &[t], &IntegratorSettings::default()).unwrap();
        let cable = run.pose(&model, 0);
        assert!((pose.cg - cable.cg).norm() < 1e-6);
        assert!(units::wrap_pi(pose.heading - cable.heading).abs() < 1e-9);
    }
}

/// After a turn the cable-model array cuts the corner and lags the ship's wake: the two
/// models differ by tens of metres, the reason the cable model exists.
#[test]
fn wake_and_cable_models_differ_after_the_turn() {
    let sc = Scenario::paper();
    let model = sc.chain_model();
    let ship = sc.schedule().unwrap();
    let times = [900.0, 1000.0, 1100.0, 1200.0];
    let settings = sc.integrator_settings_for(2);
    let cab = cable::array_track(&model, &ship, &times, cable::TowModel::Cable, &settings).unwrap();
    let wk = cable::array_track(&model, &ship, &times, cable::TowModel::Wake, &settings).unwrap();
    let worst = cab
        .poses
        .iter()
        .zip(&wk.poses)
        .map(|(a, b)| (a.cg - b.cg).norm())
        .fold(0.0, f64::max);
    assert!(worst > 20.0, "only {worst} m apart");
}

/// The ship schedule's closed form: position is the integral of velocity, velocity of
/// acceleration (checked by Gauss-Legendre integration across the turn), and the turn ends on
/// the requested course at the requested time.
#[test]
fn schedule_kinematics_are_consistent() {
    let sc = Scenario::paper();
    let ship = sc.schedule().unwrap();
    assert_eq!(ship.breakpoints(), &[720.0, 960.0]);
    let end = ship.state(960.0);
    assert!((end.course_deg() - 20.0).abs() < 1e-9);
    let gl = towed_tma::quadrature::GaussLegendre::new(20);
    let (t0, t1) = (730.0, 950.0);
    let piece = 1;
    let dx = gl.integrate(t0, t1, |t| ship.state_in(t, piece).vel.x);
    let dv = gl.integrate(t0, t1, |t| ship.state_in(t, piece).acc.y);
    let (a, b) = (ship.state(t0), ship.state(t1));
    assert!((b.pos.x - a.pos.x - dx).abs() < 1e-9);
    assert!((b.vel.y - a.vel.y - dv).abs() < 1e-12);
    // Port turn: the course decreases, the acceleration points to port of the velocity.
    let mid = ship.state(800.0);
    assert!(mid.vel.perp(&mid.acc) > 0.0);
    let starboard = Schedule::new(
        Vector2::zeros(),
        2.0,
        140.0,
        &[Leg::Turn {
            to_course_deg: 20.0,
            rate_deg_per_min: 30.0,
            direction: TurnDirection::Starboard,
        }],
    )
    .unwrap();
    // 240 deg to starboard at 30 deg/min: 8 minutes.
    assert_eq!(starboard.breakpoints(), &[0.0, 480.0]);
}

/// Far from its ends a long uniform cable lies at its critical angle, where the submerged
/// weight balances the normal drag: w cos phi_c = 1/2 rho Cdn D U^2 sin^2 phi_c.
#[test]
fn steady_state_approaches_the_critical_angle_on_a_long_cable() {
    use towed_tma::cable::steady::{critical_angle, steady_state};
    let cable = SectionProps {
        name: "long".into(),
        length: 5000.0,
        diameter: 0.041,
        mass_per_length: 2.33,
        cdn: 2.0,
        cdt: 0.015,
        ca: 1.0,
        links: 1,
        is_array: false,
    };
    // A nearly neutral tail whose critical angle (~3 deg) is far from the cable's (~11 deg):
    // the cable must relax from one to the other.
    let tail = SectionProps {
        name: "tail".into(),
        length: 300.0,
        diameter: 0.079,
        mass_per_length: 5.07,
        cdn: 1.8,
        cdt: 0.009,
        ca: 1.0,
        links: 1,
        is_array: true,
    };
    let model = ChainModel::new(
        vec![cable.clone(), tail],
        DragLaw::Morison,
        5,
        1000.0,
        Vector2::zeros(),
    );
    let u = units::knots_to_mps(5.0);
    let g = units::STANDARD_GRAVITY;
    let st = steady_state(&model, u, g).unwrap();
    let w = (cable.mass_per_length - 1000.0 * std::f64::consts::PI * 0.041f64.powi(2) / 4.0) * g;
    let kn = 0.5 * 1000.0 * cable.cdn * cable.diameter;
    let phic = critical_angle(w, kn * u * u);
    // The defining equation holds at the computed root (bisection to 1e-15 rad).
    assert!((w * phic.cos() - kn * u * u * phic.sin().powi(2)).abs() < 1e-9 * w);
    assert!((st.critical_deg[0] - phic.to_degrees()).abs() < 1e-12);
    // The relaxation length T / (d Dn / d phi) is ~100 m here; 4700 m up from the tail the
    // deviation has decayed by exp(-40): the tow-point pitch equals phi_c to 1e-6 deg.
    let top = st.points[0].pitch_deg;
    assert!(
        (top - phic.to_degrees()).abs() < 1e-6,
        "{top} vs {}",
        phic.to_degrees()
    );
    // And the approach is monotone going up from the array.
    let cable_pts: Vec<f64> = st
        .points
        .iter()
        .filter(|p| p.section == 0)
        .map(|p| p.pitch_deg)
        .collect();
    assert!(cable_pts.windows(2).all(|w| w[0] >= w[1] - 1e-12));
    // Global equilibrium: the tow-point tension balances the total drag horizontally and
    // the submerged weight minus the normal drag's lift vertically (trapezoid rule over the
    // output points, ~2.6 m apart: relative error ~1e-6).
    let (mut fx, mut fz) = (0.0, 0.0);
    for pair in st.points.windows(2) {
        let ds = pair[1].s_from_tow_m - pair[0].s_from_tow_m;
        // A point on a section boundary is labelled with the aft section; the cell takes the
        // section of its interior, the smaller index of its two ends.
        let sec = &model.sections()[pair[0].section.min(pair[1].section)];
        let f = |p: &towed_tma::cable::steady::SteadyPoint| {
            let phi = p.pitch_deg.to_radians();
            let w = (sec.mass_per_length
                - 1000.0 * std::f64::consts::PI * sec.diameter.powi(2) / 4.0)
                * g;
            let dn = 0.5 * 1000.0 * sec.cdn * sec.diameter * u * u * phi.sin() * phi.sin().abs();
            let dt = 0.5
                * 1000.0
                * std::f64::consts::PI
                * sec.cdt
                * sec.diameter
                * u
                * u
                * phi.cos().powi(2);
            // Drag and weight per length: x forward, z up.
            (
                -dt * phi.cos() - dn * phi.sin(),
                -dt * phi.sin() + dn * phi.cos() - w,
            )
        };
        let (a, b) = (f(&pair[0]), f(&pair[1]));
        fx += 0.5 * (a.0 + b.0) * ds;
        fz += 0.5 * (a.1 + b.1) * ds;
    }
    let t0 = st.tow_tension_n;
    let phi0 = st.points[0].pitch_deg.to_radians();
    assert!(
        (t0 * phi0.cos() + fx).abs() < 1e-4 * t0,
        "x balance {} vs {}",
        t0 * phi0.cos(),
        -fx
    );
    assert!(
        (t0 * phi0.sin() + fz).abs() < 1e-4 * t0,
        "z balance {} vs {}",
        t0 * phi0.sin(),
        -fz
    );
}
