//! O(N) linear solves for linearly implicit (Rosenbrock-W) integration of the chain.
//!
//! Fine chains are stiff for two reasons: transverse waves (tension acting on short, light
//! links: frequencies grow like N) and drag damping (rates up to `rho Cdn D |v_n| / mu`). A
//! W-method handles both if its matrix `W = I - h gamma J~` carries an approximation `J~` of
//! the Jacobian that contains them. With `y = [theta; omega]` we take
//!
//! ```text
//! J~ = [ 0        I      ]      K = diag(l_k T_k)      (tension stiffness)
//!      [ -M^-1 K  -M^-1 C ]     C = sum_k int J_k^T D_k(s) J_k ds   (drag damping)
//! ```
//!
//! where `T_k` is the tension in the hinge below link k (the joint-space linearisation of a
//! string in absolute angles: rotating link k by `d` against the downstream pull `T_k` gives
//! the restoring moment `-l_k T_k d`), and `D_k(s) = -df/dv_r` is the drag law's velocity
//! Jacobian (Morison: `2 kn |v_n| n n^T + 2 kt |v_t| e e^T`). A W-method keeps its order for
//! *any* `J~`; the approximation only decides which stiff modes are damped stably.
//!
//! Solving `W x = b` reduces to `(M + h gamma C + (h gamma)^2 K) x_w = M b_w - h gamma K b_th`,
//! `x_th = b_th + h gamma x_w`. The matrix on the left is the mass matrix of the same chain
//! with the inertia density `Lambda + h gamma D(s)` and an extra joint-space diagonal
//! `(h gamma)^2 K`, so the articulated-body recursion of [`super::chain`] solves it in O(N)
//! (with joint "torques" `r` in place of the drag moments), and `M b_w` is an O(N)
//! inverse-dynamics sweep.

use nalgebra::{Matrix2, Vector2};

use super::chain::{ChainModel, DragLaw, Workspace};

/// Per-link data of the shifted recursion: [`ShiftedSolver::linearize`] at a state, then
/// [`ShiftedSolver::factor`] for a step size, then any number of [`ShiftedSolver::solve`]s.
#[derive(Debug, Clone, Default)]
pub struct ShiftedSolver {
    n: Vec<Vector2<f64>>,
    e: Vec<Vector2<f64>>,
    vbase: Vec<Vector2<f64>>,
    thetadot: Vec<f64>,
    l: Vec<f64>,
    stiff: Vec<f64>,
    u: Vec<Vector2<f64>>,
    dinv: Vec<f64>,
    hg: f64,
    // Scratch for the solve.
    c: Vec<f64>,
    rhs: Vec<f64>,
    base: Vec<Vector2<f64>>,
}

impl ShiftedSolver {
    /// Records the linearisation point: the state whose right-hand side was just evaluated
    /// with `ws` (link directions, hinge velocities and tensions) and its rates.
    pub fn linearize(&mut self, model: &ChainModel, ws: &Workspace, thetadot: &[f64]) {
        let nl = model.len();
        self.n.clear();
        self.e.clear();
        self.vbase.clear();
        self.l.clear();
        self.stiff.clear();
        self.thetadot.clear();
        self.thetadot.extend_from_slice(thetadot);
        for (k, lk) in model.links().iter().enumerate() {
            self.n.push(ws.n[k]);
            self.e.push(ws.e[k]);
            self.vbase.push(ws.vbase[k]);
            self.l.push(lk.length);
            self.stiff.push(lk.length * ws.tension[k].max(0.0));
        }
        self.u.resize(nl, Vector2::zeros());
        self.dinv.resize(nl, 0.0);
        self.c.resize(nl, 0.0);
        self.rhs.resize(nl, 0.0);
    }

    /// Builds the recursion for `W = I - hg J~` at the linearisation point.
    pub fn factor(&mut self, model: &ChainModel, hg: f64) {
        let nl = self.n.len();
        self.hg = hg;
        let rule = model.rule();
        let current = model.current();
        let mut a_next = Matrix2::zeros();
        for k in (0..nl).rev() {
            let lk = &model.links()[k];
            let (e, n) = (self.e[k], self.n[k]);
            let l = lk.length;
            let lam = Matrix2::identity() * lk.mu + n * n.transpose() * lk.added;
            // Moments of the shifted inertia density over the link.
            let mut i0 = lam * l;
            let mut i1n = lam * n * (0.5 * l * l);
            let mut i2nn = (lk.mu + lk.added) * l * l * l / 3.0;
            let vb = self.vbase[k] - current;
            let vt = vb.dot(&e);
            let vn0 = vb.dot(&n);
            for (x, wq) in rule.nodes.iter().zip(&rule.weights) {
                let s = l * x;
                let vn = vn0 + s * self.thetadot[k];
                let (dn, dt) = match model.drag_law() {
                    DragLaw::Morison => (2.0 * lk.kn * vn.abs(), 2.0 * lk.kt * vt.abs()),
                    // The paper's law has a non-symmetric Jacobian; the Morison form with the
                    // same coefficients is an adequate W-matrix approximation.
                    DragLaw::Paper => {
                        let sp = (vt * vt + vn * vn).sqrt().max(1e-12);
                        (
                            2.0 * lk.kn * vn.abs() + lk.kt * vt * vt / sp,
                            2.0 * lk.kt * vt.abs(),
                        )
                    }
                };
                let d = n * n.transpose() * (hg * dn) + e * e.transpose() * (hg * dt);
                let w = wq * l;
                i0 += d * w;
                i1n += d * n * (w * s);
                i2nn += n.dot(&(d * n)) * (w * s * s);
            }
            let an = a_next * n;
            let dd = i2nn + hg * hg * self.stiff[k] + l * l * n.dot(&an);
            let u = -(i1n + an * l);
            let dinv = 1.0 / dd;
            self.u[k] = u;
            self.dinv[k] = dinv;
            a_next = i0 + a_next - u * u.transpose() * dinv;
        }
    }

    /// `M v` by an inverse-dynamics sweep (zero rates, fixed tow point).
    fn mass_times(&mut self, model: &ChainModel, v: &[f64], out: &mut [f64]) {
        let nl = self.n.len();
        // Forward: hinge accelerations a_{k-1}; backward: downstream inertial force.
        let mut a = Vector2::zeros();
        let mut base = std::mem::take(&mut self.base);
        base.clear();
        for ((n, l), vk) in self.n.iter().zip(&self.l).zip(v) {
            base.push(a);
            a += n * (l * vk);
        }
        let mut f_down = Vector2::zeros();
        for k in (0..nl).rev() {
            let lk = &model.links()[k];
            let (n, l) = (self.n[k], self.l[k]);
            let lam = Matrix2::identity() * lk.mu + n * n.transpose() * lk.added;
            let mn = lk.mu + lk.added;
            let ak = base[k];
            out[k] = mn * (0.5 * l * l * n.dot(&ak) + l * l * l / 3.0 * v[k]) + l * n.dot(&f_down);
            f_down += lam * (ak * l + n * (0.5 * l * l * v[k]));
        }
        self.base = base;
    }

    /// Solves `(I - hg J~) x = b` (both `[theta; omega]`, length 2N).
    pub fn solve(&mut self, model: &ChainModel, b: &[f64], x: &mut [f64]) {
        let nl = self.n.len();
        let (bth, bw) = b.split_at(nl);
        let mut r = std::mem::take(&mut self.rhs);
        self.mass_times(model, bw, &mut r);
        for k in 0..nl {
            r[k] -= self.hg * self.stiff[k] * bth[k];
        }
        // Backward sweep of the bias, forward sweep of the solution.
        let mut b_next = Vector2::zeros();
        for k in (0..nl).rev() {
            let c = -self.l[k] * self.n[k].dot(&b_next) + r[k];
            self.c[k] = c;
            b_next -= self.u[k] * (c * self.dinv[k]);
        }
        let (xth, xw) = x.split_at_mut(nl);
        let mut a = Vector2::zeros();
        for k in 0..nl {
            let w = (self.u[k].dot(&a) + self.c[k]) * self.dinv[k];
            xw[k] = w;
            a += self.n[k] * (self.l[k] * w);
            xth[k] = bth[k] + self.hg * w;
        }
        self.rhs = r;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cable::chain::SectionProps;
    use nalgebra::{DMatrix, DVector};

    fn model() -> ChainModel {
        let sec = |name: &str, l: f64, d: f64, mu: f64, links: usize, arr: bool| SectionProps {
            name: name.into(),
            length: l,
            diameter: d,
            mass_per_length: mu,
            cdn: 1.9,
            cdt: 0.012,
            ca: 0.8,
            links,
            is_array: arr,
        };
        ChainModel::new(
            vec![
                sec("c", 300.0, 0.04, 2.3, 4, false),
                sec("a", 120.0, 0.08, 5.0, 3, true),
            ],
            DragLaw::Morison,
            5,
            1000.0,
            Vector2::new(0.1, -0.2),
        )
    }

    /// The O(N) solve of `(I - hg J~) x = b` against a dense assembly of the same `J~`
    /// (M from `mass_matrix`, K = diag(l T), C assembled here by quadrature of
    /// `J^T D J` with the Morison velocity Jacobian written out independently).
    #[test]
    fn shifted_solve_matches_dense_assembly() {
        let m = model();
        let n = m.len();
        let theta: Vec<f64> = (0..n).map(|k| 2.0 + 0.15 * (k as f64).sin()).collect();
        let thetadot: Vec<f64> = (0..n).map(|k| 0.01 * (1.3 * k as f64).cos()).collect();
        let (vel, acc) = (Vector2::new(1.5, -2.0), Vector2::new(0.01, 0.005));
        let mut ws = Workspace::default();
        let mut out = vec![0.0; n];
        m.accelerations(vel, acc, &theta, &thetadot, &mut ws, &mut out);
        let hg = 0.7;
        let mut solver = ShiftedSolver::default();
        solver.linearize(&m, &ws, &thetadot);
        solver.factor(&m, hg);
        // Dense pieces.
        let mass = m.mass_matrix(&theta);
        let tens = m.tensions(&ws);
        let kdiag: Vec<f64> = (0..n)
            .map(|k| m.links()[k].length * tens[k].max(0.0))
            .collect();
        let mut c = DMatrix::<f64>::zeros(n, n);
        let dirs: Vec<(Vector2<f64>, Vector2<f64>)> = theta
            .iter()
            .map(|&t| {
                (
                    Vector2::new(t.cos(), t.sin()),
                    Vector2::new(-t.sin(), t.cos()),
                )
            })
            .collect();
        let mut vb = vel;
        for (k, lk) in m.links().iter().enumerate() {
            let (e, nn) = dirs[k];
            for (x, wq) in m.rule().nodes.iter().zip(&m.rule().weights) {
                let s = lk.length * x;
                let v = vb + nn * (s * thetadot[k]) - m.current();
                let d = nn * nn.transpose() * (2.0 * lk.kn * v.dot(&nn).abs())
                    + e * e.transpose() * (2.0 * lk.kt * v.dot(&e).abs());
                let col = |j: usize| {
                    if j < k {
                        dirs[j].1 * m.links()[j].length
                    } else {
                        nn * s
                    }
                };
                for i in 0..=k {
                    for j in 0..=k {
                        c[(i, j)] += wq * lk.length * col(i).dot(&(d * col(j)));
                    }
                }
            }
            vb += nn * (lk.length * thetadot[k]);
        }
        let minv = mass.clone().try_inverse().unwrap();
        let mut w = DMatrix::<f64>::identity(2 * n, 2 * n);
        let kmat = DMatrix::from_diagonal(&DVector::from_vec(kdiag));
        let jt = -&minv * &kmat;
        let jw = -&minv * &c;
        for i in 0..n {
            w[(i, n + i)] -= hg;
            for j in 0..n {
                w[(n + i, j)] -= hg * jt[(i, j)];
                w[(n + i, n + j)] -= hg * jw[(i, j)];
            }
        }
        let b: Vec<f64> = (0..2 * n).map(|i| ((i as f64) * 0.37).sin()).collect();
        let dense = w.lu().solve(&DVector::from_vec(b.clone())).unwrap();
        let mut x = vec![0.0; 2 * n];
        solver.solve(&m, &b, &mut x);
        let scale = dense.amax();
        for i in 0..2 * n {
            // Same linear system, conditioned like M (link-length ratios ~3): 1e-9 relative.
            assert!(
                (x[i] - dense[i]).abs() < 1e-9 * scale,
                "{i}: {} vs {}",
                x[i],
                dense[i]
            );
        }
    }
}
