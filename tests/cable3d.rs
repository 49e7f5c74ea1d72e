//! The 3-D chain (issue 13): reduction to the planar chain, symmetry, closed forms,
//! conservation (the recursion against a dense joint-space solve: tests/cable3d_dense.rs; MoorDyn and the
//! scenario's 3-D chain: tests/cable3d_moordyn.rs). Every tolerance is derived in a comment
//! next to it.

use nalgebra::{DMatrix, Rotation3, Vector2, Vector3};

use towed_tma::cable::integrate::integrate;
use towed_tma::cable::steady::critical_angle;
use towed_tma::cable::{
    Chain3Model, Chain3System, ChainModel, Chart, DragLaw, IntegratorSettings, Method,
    SectionProps, Start3, Workspace3, equilibrium, simulate, simulate3, steady3,
};
use towed_tma::scenario::Scenario;
use towed_tma::ship::{Leg, Schedule, ShipState, Trajectory, TurnDirection};
use towed_tma::units;

mod chain3;
use chain3::{G, model3, paper};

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

fn straight_schedule(course: f64, speed_kn: f64) -> Schedule {
    Schedule::new(
        Vector2::zeros(),
        units::knots_to_mps(speed_kn),
        course,
        &[Leg::Hold { duration_s: 1800.0 }],
    )
    .unwrap()
}

// ---------------------------------------------------------------------------------------
// Reduction to the planar chain
// ---------------------------------------------------------------------------------------

/// With gravity 0 the chain started in the horizontal plane stays there and its yaw obeys
/// the planar recursion formula for formula (the pitch rows decouple exactly, see
/// `chain3d`'s docs). Integrated with the same step sequence (fixed-step RK4) the node
/// positions agree to rounding: ~1e-16 relative per operation, different operation order,
/// grown through 36 000 evaluations of a lightly damped system, stays far below 1e-9 m over
/// 1000 m of chain (1e-12 relative). The adaptive pair cannot give both systems the same
/// steps (it runs at its stability limit, where rounding-level differences of the error
/// norm flip accept/reject decisions), so there the two agree to the integrator's own
/// accuracy: 0.05 m, the bound of the planar adaptive-versus-fine-RK4 test.
#[test]
fn gravity_zero_reproduces_the_planar_chain() {
    let sc = paper(20, 6);
    let planar = sc.chain_model();
    let m3 = model3(&sc, 0.0, 5.0);
    let ship = sc.trajectory().unwrap();
    let times: Vec<f64> = sc.output_times().collect();
    for (method, bound) in [
        (Method::Rk4 { dt: 0.2 }, 1e-9),
        (sc.integrator_settings_for(2).method, 0.05),
    ] {
        let settings = IntegratorSettings {
            method,
            max_angular_rate: 10.0,
        };
        let r2 = simulate(&planar, ship.as_ref(), &times, &settings).unwrap();
        let r3 = simulate3(&m3, ship.as_ref(), &times, &settings, Start3::Straight).unwrap();
        let mut worst = 0.0f64;
        let mut off_plane = 0.0f64;
        for i in 0..times.len() {
            let n2 = r2.nodes(&planar, i);
            let n3 = r3.nodes(&m3, i);
            for (a, b) in n2.iter().zip(&n3) {
                worst = worst.max((a.x - b.x).hypot(a.y - b.y));
                off_plane = off_plane.max((b.z - 5.0).abs());
            }
        }
        eprintln!("{method:?}: nodes differ by {worst:e} m, {off_plane:e} m off the plane");
        assert!(worst < bound, "{method:?}: nodes differ by {worst:e} m");
        // Nothing pushes the chain out of the horizontal plane: exactly zero.
        assert_eq!(off_plane, 0.0);
    }
}

/// A neutrally buoyant chain (`mu = rho pi D^2/4`: no weight in water) towed by a tow point
/// at depth, on a straight course and through the paper's turn, stays in the horizontal
/// plane of the tow point: no force has a vertical component when every link is horizontal.
/// The submerged weight computed in floating point is below 1e-15 N/m, so the pitch it can
/// produce is below 1e-12 rad: 1e-9 m over 1000 m.
#[test]
fn neutrally_buoyant_chain_stays_in_its_plane() {
    let mut sc = paper(20, 6);
    for s in &mut sc.cable.sections {
        s.mass_per_length_kg_m = 1000.0 * std::f64::consts::PI * s.diameter_m.powi(2) / 4.0;
    }
    let m3 = model3(&sc, G, 30.0);
    assert!(m3.submerged_weights().iter().all(|w| w.abs() < 1e-15));
    let settings = sc.integrator_settings_for(2);
    let times: Vec<f64> = sc.output_times().collect();
    let turning = sc.trajectory().unwrap();
    let straight = straight_schedule(140.0, 5.0);
    for ship in [turning.as_ref(), &straight as &dyn Trajectory] {
        let run = simulate3(&m3, ship, &times, &settings, Start3::Straight).unwrap();
        let worst = (0..times.len())
            .flat_map(|i| run.nodes(&m3, i))
            .map(|p| (p.z - 30.0).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "left the plane by {worst:e} m");
    }
}

// ---------------------------------------------------------------------------------------
// Hanging and swinging on a fixed tow point
// ---------------------------------------------------------------------------------------

fn hanging_sections(cdn: f64, cdt: f64, ca: f64) -> Vec<SectionProps> {
    vec![
        SectionProps {
            name: "a".into(),
            length: 100.0,
            diameter: 0.05,
            mass_per_length: 4.0,
            cdn,
            cdt,
            ca,
            links: 5,
            is_array: false,
        },
        SectionProps {
            name: "b".into(),
            length: 60.0,
            diameter: 0.08,
            mass_per_length: 8.0,
            cdn,
            cdt,
            ca,
            links: 3,
            is_array: true,
        },
    ]
}

/// A heavy chain released from an inclined, bent, out-of-plane attitude on a fixed tow point
/// in still water settles hanging straight down (the chart with a horizontal pole, whose
/// singularity is a horizontal north-south link). Drag damps the swing; after 2 h every
/// node is within 1e-3 m of the vertical below the tow point (the slowest pendulum mode,
/// period ~ 2 pi sqrt(L/g) ~ 25 s, decays by drag; measured residual reported on failure)
/// and the tension at the top equals the chain's submerged weight to 1e-6 relative.
#[test]
fn heavy_chain_settles_hanging_vertically() {
    let base = ChainModel::new(
        hanging_sections(1.5, 0.01, 1.0),
        DragLaw::Morison,
        5,
        1000.0,
        Vector2::zeros(),
    );
    let m = Chain3Model::new(base, G, 10.0)
        .unwrap()
        .with_chart(Chart::horizontal_pole());
    let n = m.len();
    let mut y0 = vec![0.0; 4 * n];
    for k in 0..n {
        y0[k] = 0.4 + 0.1 * k as f64; // from 23 deg below east, bending down
        y0[n + k] = 0.3 * ((k as f64) * 0.9).sin(); // out of the east-down plane
    }
    let mut sys = Chain3System::new(&m, &Fixed, 10.0);
    let outs = [7200.0];
    let mut last = Vec::new();
    integrate(
        &mut sys,
        0.0,
        &y0,
        &[],
        &outs,
        Method::Adaptive {
            rel_tol: 1e-8,
            abs_tol: 1e-8,
            max_step: 5.0,
        },
        |_, y| last = y.to_vec(),
    )
    .unwrap();
    let nodes = m.nodes(Vector3::new(0.0, 0.0, 10.0), &last[..2 * n]);
    let off = nodes.iter().map(|p| p.x.hypot(p.y)).fold(0.0, f64::max);
    assert!(off < 1e-3, "largest horizontal offset {off} m");
    let depth_tail = nodes[n].z;
    assert!((depth_tail - 170.0).abs() < 1e-6, "tail at {depth_tail} m");
    let mut ws = Workspace3::default();
    let mut acc = vec![0.0; 2 * n];
    m.accelerations(
        Vector3::zeros(),
        Vector3::zeros(),
        &last[..2 * n],
        &last[2 * n..],
        &mut ws,
        &mut acc,
    );
    let weight: f64 = m
        .planar()
        .links()
        .iter()
        .zip(m.submerged_weights())
        .map(|(l, w)| l.length * w)
        .sum();
    let t = ws.tow_force().norm();
    assert!((t - weight).abs() < 1e-6 * weight, "{t} vs {weight}");
}

/// Without drag (and without added mass, whose Morison form is not a Lagrangian inertia)
/// the heavy chain swings in 3-D about the fixed tow point conserving kinetic plus
/// potential energy to the integrator's tolerance: local error 1e-10 per unit state over
/// ~1e4 steps bounds the relative drift by ~1e-6.
#[test]
fn drag_free_heavy_chain_conserves_energy() {
    let base = ChainModel::new(
        hanging_sections(0.0, 0.0, 0.0),
        DragLaw::Morison,
        5,
        1000.0,
        Vector2::zeros(),
    );
    let m = Chain3Model::new(base, G, 10.0)
        .unwrap()
        .with_chart(Chart::horizontal_pole());
    let n = m.len();
    let mut y0 = vec![0.0; 4 * n];
    for k in 0..n {
        y0[k] = 0.6 + 0.15 * k as f64;
        y0[n + k] = 0.2 * ((k as f64) * 1.3).cos();
        y0[2 * n + k] = 0.01 * ((k as f64) * 1.7).sin();
        y0[3 * n + k] = 0.02;
    }
    let energy = |y: &[f64]| {
        let (k, p) = m.energy(Vector3::zeros(), &y[..2 * n], &y[2 * n..]);
        k + p
    };
    let e0 = energy(&y0);
    // Scale: the potential energy range of the swing (the total can be near zero).
    let (k0, p0) = m.energy(Vector3::zeros(), &y0[..2 * n], &y0[2 * n..]);
    let scale = k0.abs() + p0.abs();
    let mut sys = Chain3System::new(&m, &Fixed, 10.0);
    let outs: Vec<f64> = (1..=20).map(|i| f64::from(i) * 30.0).collect();
    let mut worst = 0.0f64;
    let mut moved = 0.0f64;
    integrate(
        &mut sys,
        0.0,
        &y0,
        &[],
        &outs,
        Method::Adaptive {
            rel_tol: 1e-10,
            abs_tol: 1e-10,
            max_step: 1.0,
        },
        |_, y| {
            worst = worst.max(((energy(y) - e0) / scale).abs());
            moved = moved.max((y[n] - y0[n]).abs());
        },
    )
    .unwrap();
    assert!(moved > 0.1, "the chain barely swung ({moved} rad)");
    assert!(worst < 1e-6, "relative energy drift {worst:e}");
}

// ---------------------------------------------------------------------------------------
// Steady state
// ---------------------------------------------------------------------------------------

/// The settled dynamics equal the exact equilibrium of the discretised chain: towed on a
/// straight course from the horizontal start, the chain sinks to the equilibrium computed
/// link by link (`steady3d`); after 1 h the nodes agree to 1e-3 m (the slowest mode, the
/// vertical swing of the whole chain, decays with time constant ~ a few minutes against the
/// normal drag) and the equilibrium is a true rest point: the recursion's accelerations
/// there vanish to rounding (1e-12 relative to g / L).
#[test]
fn settled_dynamics_equal_the_equilibrium() {
    let sc = paper(20, 6);
    let m = model3(&sc, G, 5.0);
    let n = m.len();
    let ship = straight_schedule(140.0, 5.0);
    let st = ship.state(3600.0);
    let eq = equilibrium(&m, &st).unwrap();
    let mut ws = Workspace3::default();
    let mut acc = vec![0.0; 2 * n];
    let (_, vel, a) = m.tow_point(&st);
    m.accelerations(vel, a, &eq.q, &vec![0.0; 2 * n], &mut ws, &mut acc);
    let amax = acc.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(amax < 1e-12, "accelerations at the equilibrium {amax:e}");
    // Tensions agree with the recursion's hinge forces.
    assert!((ws.tow_force().norm() - eq.tow_tension_n).abs() < 1e-6 * eq.tow_tension_n);
    let run = simulate3(
        &m,
        &ship,
        &[0.0, 3600.0],
        &sc.integrator_settings_for(2),
        Start3::Straight,
    )
    .unwrap();
    let nodes = run.nodes(&m, 1);
    let d = nodes
        .iter()
        .zip(&eq.nodes)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(d < 1e-3, "settled nodes {d} m from the equilibrium");
}

/// Far from its ends a long uniform cable lies at its critical angle,
/// `w cos phi_c = 1/2 rho Cdn D U^2 sin^2 phi_c`: the discrete chain's equilibrium with a
/// 5 km cable over a light array relaxes from the array's angle to the cable's (relaxation
/// length ~100 m of cable, so 4.7 km up the deviation is below exp(-40)): the top link is at
/// phi_c to 1e-9 rad. The classical continuous solution agrees at the top to 1e-6 deg.
#[test]
fn long_cable_lies_at_the_critical_angle() {
    let mut sc = paper(200, 6);
    sc.cable.sections[0].length_m = 5000.0;
    let m = model3(&sc, G, 5.0);
    let u = units::knots_to_mps(5.0);
    let s = steady3(&m, u).unwrap();
    let sec = &m.planar().sections()[0];
    let w = (sec.mass_per_length - 1000.0 * std::f64::consts::PI * sec.diameter.powi(2) / 4.0) * G;
    let phic = critical_angle(w, 0.5 * 1000.0 * sec.cdn * sec.diameter * u * u);
    let top = s.chain.pitch[0];
    assert!(
        (top - phic).abs() < 1e-9,
        "{} vs {}",
        top.to_degrees(),
        phic.to_degrees()
    );
    assert!((s.classical.points[0].pitch_deg - phic.to_degrees()).abs() < 1e-6);
    // And the array tail link sits at the array's own critical angle exactly.
    let asec = &m.planar().sections()[1];
    let wa =
        (asec.mass_per_length - 1000.0 * std::f64::consts::PI * asec.diameter.powi(2) / 4.0) * G;
    let phia = critical_angle(wa, 0.5 * 1000.0 * asec.cdn * asec.diameter * u * u);
    let tail = *s.chain.pitch.last().unwrap();
    assert!((tail - phia).abs() < 1e-12, "{tail} vs {phia}");
}

// ---------------------------------------------------------------------------------------
// Symmetry
// ---------------------------------------------------------------------------------------

/// Rotating the ship's course (and the current) about the vertical axis rotates the 3-D
/// result and leaves every depth unchanged. The two integrations take different step
/// sequences (the error norm is not rotation invariant), so they agree to the integrator
/// tolerance: 1e-6 rad over ~1000 m of chain gives < 1e-3 m.
#[test]
fn rotating_about_the_vertical_rotates_the_result() {
    let angle = 0.7f64;
    let mk = |course: f64, cur: Vector2<f64>| {
        let sc = paper(20, 6);
        let mut secs = sc.chain_model().sections().to_vec();
        secs.iter_mut().for_each(|s| s.links = s.links.max(1));
        let base = ChainModel::new(secs, DragLaw::Morison, 5, 1000.0, cur);
        let ship = Schedule::new(
            Vector2::zeros(),
            units::knots_to_mps(5.0),
            course,
            &[
                Leg::Hold { duration_s: 720.0 },
                Leg::Turn {
                    to_course_deg: course - 120.0,
                    rate_deg_per_min: 30.0,
                    direction: TurnDirection::Port,
                },
            ],
        )
        .unwrap();
        (Chain3Model::new(base, G, 5.0).unwrap(), ship)
    };
    let cur = Vector2::new(0.2, -0.1);
    let rot2 = nalgebra::Rotation2::new(angle);
    let (ma, sa) = mk(140.0, cur);
    let (mb, sb) = mk(140.0 - angle.to_degrees(), rot2 * cur);
    let times: Vec<f64> = (0..=18).map(|i| f64::from(i) * 100.0).collect();
    let settings = Scenario::paper().integrator_settings_for(2);
    let ra = simulate3(&ma, &sa, &times, &settings, Start3::Settled).unwrap();
    let rb = simulate3(&mb, &sb, &times, &settings, Start3::Settled).unwrap();
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), angle);
    for (i, t) in times.iter().enumerate() {
        let (pa, pb) = (ra.pose(&ma, i), rb.pose(&mb, i));
        let d = (r * pa.cg - pb.cg).norm();
        assert!(d < 1e-3, "t = {t}: rotated CG off by {d} m");
        assert!((pa.cg.z - pb.cg.z).abs() < 1e-3);
        assert!((pa.pitch - pb.pitch).abs() < 1e-6);
        let t = (ra.samples[i].tow_tension_n - rb.samples[i].tow_tension_n).abs();
        assert!(
            t < 1e-3 * ra.samples[i].tow_tension_n,
            "tension off by {t} N"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Integrators and stability
// ---------------------------------------------------------------------------------------

fn cg_path(
    m: &Chain3Model,
    ship: &dyn Trajectory,
    times: &[f64],
    method: Method,
) -> Vec<Vector3<f64>> {
    let settings = IntegratorSettings {
        method,
        max_angular_rate: 10.0,
    };
    simulate3(m, ship, times, &settings, Start3::Settled)
        .unwrap()
        .poses(m)
        .iter()
        .map(|p| p.cg)
        .collect()
}

fn max_dist(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max)
}

/// Every integrator runs the 3-D chain with weight on the whole paper scenario and agrees
/// with fine-step RK4, with the bounds of the planar chain's test (tolerance 1e-6 on ~1000 m
/// of a strongly damped chain: centimetres; ROS2 second order: 5 mm at 1e-6, 5 cm at 1e-5).
#[test]
fn every_integrator_runs_the_3d_chain() {
    let sc = paper(20, 6);
    let m = model3(&sc, G, 5.0);
    let ship = sc.trajectory().unwrap();
    let times: Vec<f64> = sc.output_times().collect();
    let fine = cg_path(&m, ship.as_ref(), &times, Method::Rk4 { dt: 0.05 });
    let cases = [
        (sc.integrator_settings_for(2).method, 0.05),
        (
            Method::Dopri5 {
                rel_tol: 1e-6,
                abs_tol: 1e-6,
                max_step: 10.0,
            },
            0.05,
        ),
        (
            Method::Implicit {
                rel_tol: 1e-6,
                abs_tol: 1e-6,
                max_step: 10.0,
            },
            0.005,
        ),
        (
            Method::Implicit {
                rel_tol: 1e-5,
                abs_tol: 1e-5,
                max_step: 10.0,
            },
            0.05,
        ),
    ];
    for (method, bound) in cases {
        let d = max_dist(&fine, &cg_path(&m, ship.as_ref(), &times, method));
        eprintln!("{method:?}: {d:.2e} m from fine RK4");
        assert!(d < bound, "{method:?}: {d} m from fine RK4");
    }
}

/// Largest real part of the eigenvalues of the right-hand side's Jacobian (central
/// differences, step 1e-7) at the settled state of the paper chain with `nc + na` links.
fn largest_growth_rate(nc: usize, na: usize) -> f64 {
    let sc = paper(nc, na);
    let m = model3(&sc, G, 5.0);
    let ship = straight_schedule(140.0, 5.0);
    let st = ship.state(100.0);
    let y0 = towed_tma::cable::initial_state3(&m, &st, Start3::Settled).unwrap();
    let mut sys = Chain3System::new(&m, &ship, 10.0);
    let n = y0.len();
    let mut jac = DMatrix::<f64>::zeros(n, n);
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    use towed_tma::cable::OdeSystem;
    for c in 0..n {
        let h = 1e-7;
        let mut y = y0.clone();
        y[c] += h;
        sys.rhs(100.0, 0, &y, &mut fp);
        y[c] -= 2.0 * h;
        sys.rhs(100.0, 0, &y, &mut fm);
        for r in 0..n {
            jac[(r, c)] = (fp[r] - fm[r]) / (2.0 * h);
        }
    }
    jac.complex_eigenvalues()
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The settled chain is linearly stable (every eigenvalue's real part below zero; the
/// slowest mode, the vertical swing of the whole chain, decays at ~0.009 /s, far above the
/// ~1e-6 /s error of the difference quotients) at the benchmark's and the converged
/// comparison's discretisations. Before `A_k` was re-symmetrised in the recursion, rounding
/// made the settled 60 + 23 chain grow at +0.9 /s: this is the check that it can fail.
#[test]
fn settled_chain_is_linearly_stable() {
    for (nc, na) in [(20, 6), (60, 23)] {
        let r = largest_growth_rate(nc, na);
        assert!(r < -1e-3, "{nc}+{na}: largest growth rate {r} /s");
    }
}
