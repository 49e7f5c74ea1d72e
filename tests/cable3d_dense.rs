//! The 3-D chain's O(N) recursion against a dense joint-space solve (issue 13): the
//! accelerations of random and paper chains equal those of the mass matrix assembled and
//! solved directly (split from tests/cable3d.rs). Every tolerance is derived in a comment
//! next to it.

use nalgebra::{DMatrix, DVector, Vector2, Vector3};

use towed_tma::cable::{Chain3Model, ChainModel, DragLaw, SectionProps, Start3, Workspace3};

mod chain3;
use chain3::{G, model3, paper};
// ---------------------------------------------------------------------------------------
// The recursion against a dense joint-space solve
// ---------------------------------------------------------------------------------------

/// Direction and its first and second partial derivatives in the default chart, written
/// out in Cartesian components (independently of the recursion's normal-plane basis).
fn dir_derivs(psi: f64, phi: f64) -> [Vector3<f64>; 6] {
    let (sp, cp) = psi.sin_cos();
    let (sf, cf) = phi.sin_cos();
    [
        Vector3::new(cf * cp, cf * sp, sf),    // e
        Vector3::new(-cf * sp, cf * cp, 0.0),  // de/dpsi
        Vector3::new(-sf * cp, -sf * sp, cf),  // de/dphi
        Vector3::new(-cf * cp, -cf * sp, 0.0), // d2e/dpsi2
        Vector3::new(sf * sp, -sf * cp, 0.0),  // d2e/dpsi dphi
        Vector3::new(-cf * cp, -cf * sp, -sf), // d2e/dphi2
    ]
}

/// `M(q) qddot = Q` assembled densely: `M = sum_k int J_k^T Lambda_k J_k ds` with
/// `J_k(s)` the 3 x 2N Jacobian of the point at `s` on link k (columns `l_j de_j/dq_j`
/// upstream, `s de_k/dq_k` on the link), `Q = sum_k int J_k^T (f - Lambda c) ds` with
/// `c` the velocity-product part of the acceleration and `f` drag plus submerged weight.
fn dense_accelerations(
    m: &Chain3Model,
    tow_vel: Vector3<f64>,
    tow_acc: Vector3<f64>,
    q: &[f64],
    qd: &[f64],
) -> DVector<f64> {
    let n = m.len();
    let links = m.planar().links();
    let d: Vec<[Vector3<f64>; 6]> = (0..n).map(|k| dir_derivs(q[k], q[n + k])).collect();
    let rho = m.planar().rho();
    let mut mass = DMatrix::<f64>::zeros(2 * n, 2 * n);
    let mut force = DVector::<f64>::zeros(2 * n);
    let rule = towed_tma::quadrature::GaussLegendre::new(m.planar().quadrature_points());
    let mut vbase = tow_vel;
    let mut cbase = tow_acc;
    for k in 0..n {
        let lk = &links[k];
        let e = d[k][0];
        let lam = nalgebra::Matrix3::identity() * lk.mu
            + (nalgebra::Matrix3::identity() - e * e.transpose()) * lk.added;
        let edot = d[k][1] * qd[k] + d[k][2] * qd[n + k];
        let evel = d[k][3] * qd[k].powi(2)
            + d[k][4] * (2.0 * qd[k] * qd[n + k])
            + d[k][5] * qd[n + k].powi(2);
        let sec = &m.planar().sections()[lk.section];
        let w = (lk.mu - rho * std::f64::consts::PI * sec.diameter.powi(2) / 4.0) * m.gravity();
        for (x, wq) in rule.nodes.iter().zip(&rule.weights) {
            let s = lk.length * x;
            let wl = wq * lk.length;
            let mut jac = DMatrix::<f64>::zeros(3, 2 * n);
            for j in 0..=k {
                let f = if j < k { links[j].length } else { s };
                for r in 0..3 {
                    jac[(r, j)] = f * d[j][1][r];
                    jac[(r, n + j)] = f * d[j][2][r];
                }
            }
            let v = vbase + edot * s;
            let f = m.drag_force(k, &e, &(v - m.current())) + Vector3::z() * w;
            let c = cbase + evel * s;
            let lam_d = DMatrix::from_fn(3, 3, |r, cc| lam[(r, cc)]);
            mass += jac.transpose() * &lam_d * &jac * wl;
            let g = f - lam * c;
            force += jac.transpose() * DVector::from_column_slice(g.as_slice()) * wl;
        }
        vbase += edot * lk.length;
        cbase += evel * lk.length;
    }
    mass.lu().solve(&force).unwrap()
}

fn random_model(seed: u64, g: f64, drag: DragLaw) -> Chain3Model {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let secs = (0..3)
        .map(|i| SectionProps {
            name: format!("s{i}"),
            length: rng.random_range(10.0..300.0),
            diameter: rng.random_range(0.01..0.1),
            mass_per_length: rng.random_range(0.5..8.0),
            cdn: rng.random_range(0.5..2.5),
            cdt: rng.random_range(0.0..0.03),
            ca: rng.random_range(0.0..1.2),
            links: rng.random_range(1..6),
            is_array: i == 1,
        })
        .collect();
    let base = ChainModel::new(secs, drag, 5, 1025.0, Vector2::new(0.3, -0.2));
    Chain3Model::new(base, g, 12.0).unwrap()
}

/// The O(N) recursion equals the dense O(N^3) solve of the same equations on random chains,
/// attitudes and rates, with weight, current, added mass and both drag laws. Both solve
/// the same linear system with condition number ~1e4 (link-length and mass ratios): 1e-9
/// relative to the largest acceleration.
#[test]
fn recursion_equals_dense_joint_space_solve() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for seed in 0..12 {
        let drag = if seed % 2 == 0 {
            DragLaw::Morison
        } else {
            DragLaw::Paper
        };
        let m = random_model(seed, G, drag);
        let n = m.len();
        let mut q = vec![0.0; 2 * n];
        let mut qd = vec![0.0; 2 * n];
        for k in 0..n {
            q[k] = rng.random_range(-4.0..4.0);
            q[n + k] = rng.random_range(-1.2..1.2);
            qd[k] = rng.random_range(-0.05..0.05);
            qd[n + k] = rng.random_range(-0.05..0.05);
        }
        let vel = Vector3::new(
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
            0.0,
        );
        let acc = Vector3::new(
            rng.random_range(-0.1..0.1),
            rng.random_range(-0.1..0.1),
            0.0,
        );
        let mut ws = Workspace3::default();
        let mut out = vec![0.0; 2 * n];
        m.accelerations(vel, acc, &q, &qd, &mut ws, &mut out);
        let dense = dense_accelerations(&m, vel, acc, &q, &qd);
        let scale = dense.amax();
        for i in 0..2 * n {
            assert!(
                (out[i] - dense[i]).abs() < 1e-9 * scale,
                "seed {seed}, coordinate {i}: {} vs {}",
                out[i],
                dense[i]
            );
        }
    }
}

/// The recursion equals the dense solve on the paper chain itself near its settled state, at
/// a fine discretisation (60 + 23 links, 166 coordinates; the dense mass matrix has
/// condition number ~7e4, so the dense LU solution is accurate to ~1e-12 relative):
/// agreement to 1e-10 of the largest acceleration.
#[test]
fn recursion_equals_dense_solve_on_a_fine_paper_chain() {
    let sc = paper(60, 23);
    let m = model3(&sc, G, 5.0);
    let ship = sc.trajectory().unwrap();
    let st = ship.state(800.0);
    let y0 = towed_tma::cable::initial_state3(&m, &st, Start3::Settled).unwrap();
    let n = m.len();
    let mut q = y0[..2 * n].to_vec();
    let mut qd = vec![0.0; 2 * n];
    for k in 0..n {
        q[k] += 1e-3 * ((k as f64) * 0.37).sin();
        q[n + k] += 1e-3 * ((k as f64) * 0.71).cos();
        qd[k] = 1e-3 * ((k as f64) * 1.1).sin();
        qd[n + k] = 1e-3 * ((k as f64) * 0.5).cos();
    }
    let (_, vel, acc) = m.tow_point(&st);
    let mut ws = Workspace3::default();
    let mut out = vec![0.0; 2 * n];
    m.accelerations(vel, acc, &q, &qd, &mut ws, &mut out);
    let dense = dense_accelerations(&m, vel, acc, &q, &qd);
    let scale = dense.amax();
    let err = (0..2 * n)
        .map(|i| (out[i] - dense[i]).abs())
        .fold(0.0f64, f64::max);
    assert!(err < 1e-10 * scale, "{err:e} vs scale {scale:e}");
}
