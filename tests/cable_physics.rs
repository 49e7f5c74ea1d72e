//! Physics checks of the cable-array engine: closed forms, conservation, symmetry
//! (convergence orders, the wake model, kinematics and the steady state:
//! tests/cable_convergence.rs). Every tolerance is derived in a comment next to it.

use nalgebra::{Rotation2, Vector2};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use towed_tma::cable::integrate::integrate;
use towed_tma::cable::{
    ChainModel, ChainSystem, DragLaw, IntegratorSettings, Method, SectionProps, Workspace, simulate,
};
use towed_tma::scenario::Scenario;
use towed_tma::ship::{ShipState, Trajectory};
use towed_tma::units;

mod chain2;
use chain2::{paper_model, straight_schedule};

fn random_sections(rng: &mut ChaCha8Rng, ca: f64) -> Vec<SectionProps> {
    (0..3)
        .map(|i| SectionProps {
            name: format!("s{i}"),
            length: rng.random_range(10.0..300.0),
            diameter: rng.random_range(0.01..0.1),
            mass_per_length: rng.random_range(0.5..8.0),
            cdn: rng.random_range(0.5..2.5),
            cdt: rng.random_range(0.0..0.03),
            ca,
            links: rng.random_range(1..6),
            is_array: i == 1,
        })
        .collect()
}

/// The closed form of M for Ca = 0 (docs/physics.md, *The mass matrix without added mass*):
/// M_jj = mu_j l_j^3/3 + l_j^2 B_j, M_ij = l_i (mu_j l_j^2/2 + l_j B_j) cos(th_j - th_i), i < j,
/// B_j the mass downstream of link j.
#[test]
fn mass_matrix_matches_closed_form_on_random_configurations() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..20 {
        let model = ChainModel::new(
            random_sections(&mut rng, 0.0),
            DragLaw::Morison,
            5,
            1025.0,
            Vector2::zeros(),
        );
        let n = model.len();
        let theta: Vec<f64> = (0..n).map(|_| rng.random_range(-10.0..10.0)).collect();
        let m = model.mass_matrix(&theta);
        let links = model.links();
        let b: Vec<f64> = (0..n)
            .map(|j| links[j + 1..].iter().map(|l| l.mu * l.length).sum())
            .collect();
        let scale = m.amax();
        for i in 0..n {
            for j in 0..n {
                let (lo, hi) = (i.min(j), i.max(j));
                let lj = links[hi].length;
                let expect = if i == j {
                    links[j].mu * lj.powi(3) / 3.0 + lj * lj * b[j]
                } else {
                    links[lo].length
                        * (links[hi].mu * lj * lj / 2.0 + lj * b[hi])
                        * (theta[hi] - theta[lo]).cos()
                };
                // Two-point Gauss-Legendre integrates the quadratic inertia terms exactly:
                // only rounding remains, ~1e-15 of the largest entry.
                assert!(
                    (m[(i, j)] - expect).abs() <= 1e-12 * scale,
                    "M[{i},{j}] = {} vs closed form {expect}",
                    m[(i, j)]
                );
            }
        }
    }
}

/// The O(N) recursion solves exactly the dense joint-space system M thddot = Q, with added
/// mass, both drag laws and a current.
#[test]
fn recursion_equals_dense_joint_space_solve() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for trial in 0..40 {
        let drag = if trial % 2 == 0 {
            DragLaw::Morison
        } else {
            DragLaw::Paper
        };
        let current = Vector2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        let ca = rng.random_range(0.0..1.5);
        let model = ChainModel::new(
            random_sections(&mut rng, ca),
            drag,
            rng.random_range(1..8),
            1025.0,
            current,
        );
        let n = model.len();
        let theta: Vec<f64> = (0..n).map(|_| rng.random_range(-4.0..4.0)).collect();
        let thetadot: Vec<f64> = (0..n).map(|_| rng.random_range(-0.05..0.05)).collect();
        let v = Vector2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
        let a = Vector2::new(rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1));
        let mut ws = Workspace::default();
        let mut fast = vec![0.0; n];
        model.accelerations(v, a, &theta, &thetadot, &mut ws, &mut fast);
        let m = model.mass_matrix(&theta);
        let q = model.generalized_forces(v, a, &theta, &thetadot);
        let dense = m.clone().cholesky().expect("M is SPD").solve(&q);
        // Both solve the same well-conditioned system; agreement to ~1e-9 relative covers
        // the condition number of M for these link-length ratios (< 1e5) times rounding.
        let scale = dense.amax().max(1e-12);
        for k in 0..n {
            assert!(
                (fast[k] - dense[k]).abs() <= 1e-9 * scale,
                "trial {trial} link {k}: recursion {} dense {}",
                fast[k],
                dense[k]
            );
        }
    }
}

/// With N = 1 the system is the paper's single-body equation:
/// (mu l^3/3) thddot + (mu l^2/2)(yddot_A cos th - xddot_A sin th) = int_0^l s (f . n) ds.
/// The right-hand side is evaluated independently here (the drag laws written out, a fine
/// midpoint rule), and compared with the model run with a 64-point rule.
#[test]
fn single_link_is_the_papers_equation() {
    let sec = SectionProps {
        name: "one".into(),
        length: 273.9,
        diameter: 0.079,
        mass_per_length: 5.07,
        cdn: 1.8,
        cdt: 0.009,
        ca: 0.0,
        links: 1,
        is_array: true,
    };
    for drag in [DragLaw::Morison, DragLaw::Paper] {
        // v_n = v . n changes sign along the link (w l ~ 1.1 m/s against v_n(0) ~ -0.3 m/s).
        let (th, w) = (2.3, 0.004);
        let v = Vector2::new(1.9, -1.7);
        let acc = Vector2::new(0.01, 0.02);
        let model = ChainModel::new(vec![sec.clone()], drag, 64, 1000.0, Vector2::zeros());
        let mut out = [0.0];
        model.accelerations(v, acc, &[th], &[w], &mut Workspace::default(), &mut out);
        let (s_, c_) = th.sin_cos();
        let (e, n) = (Vector2::new(c_, s_), Vector2::new(-s_, c_));
        let (l, mu) = (sec.length, sec.mass_per_length);
        let k = 0.5 * 1000.0 * sec.diameter;
        let cells = 200_000;
        let mut moment = 0.0;
        for i in 0..cells {
            let s = (i as f64 + 0.5) * l / cells as f64;
            let vr = v + n * (s * w);
            let (vt, vn) = (vr.dot(&e), vr.dot(&n));
            let f = match drag {
                DragLaw::Morison => {
                    -(n * (k * sec.cdn * vn.abs() * vn)
                        + e * (k * std::f64::consts::PI * sec.cdt * vt.abs() * vt))
                }
                DragLaw::Paper => {
                    -vr * (k * (sec.cdn * vn * vn + std::f64::consts::PI * sec.cdt * vt * vt)
                        / vr.norm())
                }
            };
            moment += s * f.dot(&n) * l / cells as f64;
        }
        let expect =
            (moment - mu * l * l / 2.0 * (acc.y * c_ - acc.x * s_)) / (mu * l.powi(3) / 3.0);
        // The midpoint rule's error is ~(h^2/24) max|f''| ~ 1e-10 relative away from the kink,
        // and O(h^2) at the kink too (the integrand is C1); the 64-point Gauss rule's error
        // on a C1 integrand with one kink is ~1e-6 relative. Allow 1e-5.
        assert!(
            (out[0] - expect).abs() <= 1e-5 * expect.abs(),
            "{drag:?}: model {} vs paper equation {expect}",
            out[0]
        );
    }
}

/// Five-point Gauss-Legendre (the paper's rule) is exact for the Morison moment when v_n
/// keeps its sign along the link: the integrand s |v_n| v_n is then a cubic polynomial.
#[test]
fn five_point_rule_is_exact_for_morison_without_sign_change() {
    let sec = SectionProps {
        name: "one".into(),
        length: 100.0,
        diameter: 0.05,
        mass_per_length: 3.0,
        cdn: 2.0,
        cdt: 0.01,
        ca: 0.0,
        links: 1,
        is_array: true,
    };
    let (th, w) = (0.4, 0.002);
    let v = Vector2::new(-0.5, 1.5);
    let f5 = ChainModel::new(
        vec![sec.clone()],
        DragLaw::Morison,
        5,
        1000.0,
        Vector2::zeros(),
    );
    let f2 = ChainModel::new(vec![sec], DragLaw::Morison, 2, 1000.0, Vector2::zeros());
    let (mut a, mut b) = ([0.0], [0.0]);
    f5.accelerations(
        v,
        Vector2::zeros(),
        &[th],
        &[w],
        &mut Workspace::default(),
        &mut a,
    );
    f2.accelerations(
        v,
        Vector2::zeros(),
        &[th],
        &[w],
        &mut Workspace::default(),
        &mut b,
    );
    // Both rules integrate a cubic exactly (2 points: degree 3): equal to rounding.
    assert!(
        (a[0] - b[0]).abs() < 1e-13 * a[0].abs(),
        "{} vs {}",
        a[0],
        b[0]
    );
}

/// A straight constant-speed tow is an equilibrium: the chain stays straight behind the ship
/// and trails at exactly the section lengths.
///
/// With fixed-step RK4 well inside its stability region the state does not move beyond
/// rounding. The adaptive integrator runs at its stability limit on this stiff chain (the
/// error estimate of an exact equilibrium is zero, so the step grows until rounding noise is
/// amplified up to the tolerance and the controller pulls back): its deviations are bounded
/// by the tolerance, 1e-6 rad, not by rounding.
#[test]
fn straight_tow_stays_straight_at_the_section_lengths() {
    let model = paper_model(20, 6, 1.0, DragLaw::Morison);
    let ship = straight_schedule(140.0);
    let times: Vec<f64> = (0..=18).map(|i| f64::from(i) * 100.0).collect();
    let behind = units::nautical_deg_to_math_rad(140.0) + std::f64::consts::PI;
    let rk4 = IntegratorSettings {
        method: Method::Rk4 { dt: 0.1 },
        ..Default::default()
    };
    let exact = simulate(&model, &ship, &times, &rk4).unwrap();
    for s in &exact.samples {
        for th in &s.theta {
            assert!((th - behind).abs() < 1e-12, "RK4: {th} vs {behind}");
        }
    }
    let run = simulate(&model, &ship, &times, &IntegratorSettings::default()).unwrap();
    for (i, s) in run.samples.iter().enumerate() {
        for th in &s.theta {
            assert!(
                (th - behind).abs() < 1e-5,
                "t = {}: {th} vs {behind}",
                times[i]
            );
        }
        let nodes = run.nodes(&model, i);
        let mut d = 0.0;
        for (k, l) in model.links().iter().enumerate() {
            d += l.length;
            // Rigid links: the k-th node is exactly sum(l) behind (rounding only).
            assert!(((nodes[k + 1] - nodes[0]).norm() - d).abs() < 1e-9);
        }
        let pose = run.pose(&model, i);
        let expect_cg = 723.0 + 273.9 / 2.0;
        // 1e-5 rad of wiggle at most moves the CG along the line by ~l theta^2 ~ 1e-7 m.
        assert!(((pose.cg - s.ship.pos).norm() - expect_cg).abs() < 1e-6);
    }
}

/// Rotating the whole scenario (ship track and current) rotates the result.
#[test]
fn rotating_the_scenario_rotates_the_result() {
    let sc = Scenario::paper();
    let ship = sc.schedule().unwrap();
    let current = Vector2::new(0.2, -0.1);
    let angle = 1.234;
    let r = Rotation2::new(angle);
    let mk = |cur: Vector2<f64>| {
        let mut spec = sc.cable.clone();
        spec.sections[0].links = 8;
        spec.sections[1].links = 3;
        towed_tma::cable::chain_model_from(&spec, 1000.0, cur)
    };
    let (m0, m1) = (mk(current), mk(r * current));
    let rotated = ship.rotated(angle);
    let times: Vec<f64> = (0..=30).map(|i| f64::from(i) * 60.0).collect();
    let settings = IntegratorSettings {
        method: Method::Adaptive {
            rel_tol: 1e-9,
            abs_tol: 1e-9,
            max_step: 5.0,
        },
        ..Default::default()
    };
    let a = simulate(&m0, &ship, &times, &settings).unwrap();
    let b = simulate(&m1, &rotated, &times, &settings).unwrap();
    for (i, t) in times.iter().enumerate() {
        let (pa, pb) = (a.pose(&m0, i), b.pose(&m1, i));
        // The two integrations take different step sequences (the error norm is not
        // rotation invariant), so they agree to the integrator tolerance: 1e-9 rad over
        // ~1000 m of chain accumulated over ~3000 steps gives < 1e-3 m.
        let d = (r * pa.cg - pb.cg).norm();
        assert!(d < 1e-3, "t = {t}: rotated CG off by {d} m");
        let dh = units::wrap_pi(pa.heading + angle - pb.heading).abs();
        assert!(dh < 1e-6, "heading off by {dh} rad");
    }
}

/// A stationary tow point.
struct Fixed;
impl Trajectory for Fixed {
    fn state_in(&self, t: f64, _p: usize) -> ShipState {
        ShipState {
            t,
            pos: Vector2::zeros(),
            vel: Vector2::zeros(),
            acc: Vector2::zeros(),
        }
    }
    fn breakpoints(&self) -> &[f64] {
        &[]
    }
    fn distance_run(&self, _t: f64) -> f64 {
        0.0
    }
    fn time_at_distance(&self, _s: f64) -> f64 {
        0.0
    }
}

/// A drag-free chain swinging about a fixed tow point conserves its kinetic energy (the only
/// energy in the horizontal plane) to the integrator's tolerance.
#[test]
fn drag_free_chain_conserves_energy() {
    let secs = vec![
        SectionProps {
            name: "a".into(),
            length: 100.0,
            diameter: 0.05,
            mass_per_length: 2.0,
            cdn: 0.0,
            cdt: 0.0,
            ca: 0.0,
            links: 5,
            is_array: false,
        },
        SectionProps {
            name: "b".into(),
            length: 60.0,
            diameter: 0.08,
            mass_per_length: 5.0,
            cdn: 0.0,
            cdt: 0.0,
            ca: 0.0,
            links: 3,
            is_array: true,
        },
    ];
    let model = ChainModel::new(secs, DragLaw::Morison, 5, 1000.0, Vector2::zeros());
    let n = model.len();
    let mut y0 = vec![0.0; 2 * n];
    for k in 0..n {
        y0[k] = 0.3 * k as f64;
        y0[n + k] = 0.02 * ((k as f64) * 1.7).sin();
    }
    let e0 = model.kinetic_energy(Vector2::zeros(), &y0[..n], &y0[n..]);
    for (method, tol) in [
        (
            Method::Adaptive {
                rel_tol: 1e-10,
                abs_tol: 1e-10,
                max_step: 1.0,
            },
            // Local error 1e-10 per unit state over ~1e4 steps: relative energy drift < 1e-6.
            1e-6,
        ),
        (
            Method::Rk4 { dt: 0.05 },
            // RK4 error constant ~ (w dt)^4 with w ~ 0.1 rad/s: ~1e-9 per step, ~1e-5 total.
            1e-5,
        ),
    ] {
        let mut sys = ChainSystem::new(&model, &Fixed, 100.0);
        let outs: Vec<f64> = (1..=10).map(|i| f64::from(i) * 60.0).collect();
        let mut worst = 0.0f64;
        integrate(&mut sys, 0.0, &y0, &[], &outs, method, |_, y| {
            let e = model.kinetic_energy(Vector2::zeros(), &y[..n], &y[n..]);
            worst = worst.max(((e - e0) / e0).abs());
        })
        .unwrap();
        assert!(worst < tol, "{method:?}: relative energy drift {worst:e}");
    }
}
