//! The chain of rigid links: kinematics, drag, and the O(N) equations of motion.
//!
//! # Model (docs/physics.md)
//! Links k = 1..N hang from the tow point `p_0 = a(t)`; link k has length `l_k`, unit vector
//! `e_k = (cos th_k, sin th_k)` towards the tail and normal `n_k = (-sin th_k, cos th_k)`. A
//! point at `s in [0, l_k]` on link k moves with
//!
//! ```text
//! v   = pdot_{k-1} + s thdot_k n_k
//! acc = pddot_{k-1} + s thddot_k n_k - s thdot_k^2 e_k
//! ```
//!
//! and carries the inertia `Lambda_k = mu_k I + Ca_k rho pi D_k^2 / 4 n_k n_k^T` (structural mass
//! plus normal added mass) and the drag force per unit length `f_k(s)` (Morison or the
//! paper's law, see [`DragLaw`]). The joint-space equations are
//! `M(th) thddot = Q(t, th, thdot)` with `M = sum_k int J_k^T Lambda_k J_k ds` and
//! `Q = sum_k int J_k^T (f_k - Lambda_k c_k) ds`; [`ChainModel::mass_matrix`] and
//! [`ChainModel::generalized_forces`] assemble them densely (O(N^3) to solve, kept as the
//! reference the fast path is tested against).
//!
//! # The O(N) recursion
//! The hinges transmit a force and no moment, so the reaction `R_k` that link k-1 exerts on
//! link k is affine in the acceleration `a_{k-1} = pddot_{k-1}` of the hinge:
//! `R_k = A_k a_{k-1} + b_k` with a 2 x 2 articulated inertia `A_k`. With `A_{N+1} = 0`,
//! `b_{N+1} = 0` at the free tail, the moment of link k about its hinge,
//! `int s e_k x (Lambda_k acc) ds = -l_k e_k x R_{k+1} + tau_k` (with `e x v = n . v`,
//! `tau_k = int s n_k . f_k ds`, `F_k = int f_k ds`), gives
//!
//! ```text
//! D_k     = (l^3/3) m_n + l^2 n^T A_{k+1} n,           m_n = mu + Ca rho pi D^2/4
//! u_k     = -((l^2/2) m_n n + l A_{k+1} n)
//! c_k     = thdot^2 l^2 n^T A_{k+1} e - l n^T b_{k+1} + tau_k
//! thddot_k = (u_k . a_{k-1} + c_k) / D_k
//! A_k     = l Lambda_k + A_{k+1} - u_k u_k^T / D_k
//! b_k     = b_{k+1} - u_k c_k / D_k - thdot^2 ((l^2/2) mu e + l A_{k+1} e) - F_k
//! ```
//!
//! (a backward sweep from the tail, then a forward sweep from the tow point with
//! `a_k = a_{k-1} + l thddot n - l thdot^2 e`): the articulated-body method (Featherstone
//! 1983) specialised to a planar pin-jointed chain, and what the seed paper's node reaction
//! forces become when carried through for every node at once. Cost: O(N q) for q quadrature
//! points per link. With N = 1 it is the paper's single-link equation
//! `(mu l^3/3) thddot + (mu l^2/2)(yddot_A cos th - xddot_A sin th) = int s (f . n) ds`.

use std::f64::consts::PI;
use std::ops::Range;

use nalgebra::{DMatrix, DVector, Matrix2, Vector2};

use crate::quadrature::GaussLegendre;

/// The drag law (plain data of the `[cable]` table, defined with the scenario).
pub use crate::scenario::DragLaw;

/// Properties of one section of the towed system (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct SectionProps {
    /// Section name (for messages and tables).
    pub name: String,
    /// Length, m.
    pub length: f64,
    /// Hydrodynamic diameter, m.
    pub diameter: f64,
    /// Mass per unit length in air, kg/m.
    pub mass_per_length: f64,
    /// Normal drag coefficient.
    pub cdn: f64,
    /// Tangential drag coefficient (multiplies pi D, the wetted perimeter).
    pub cdt: f64,
    /// Normal added-mass coefficient (0 reproduces the paper; about 1 for a cylinder).
    pub ca: f64,
    /// Number of equal links the section is split into.
    pub links: usize,
    /// True for the sensor array section.
    pub is_array: bool,
}

/// One rigid link with precomputed coefficients.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Length, m.
    pub length: f64,
    /// Structural mass per length, kg/m.
    pub mu: f64,
    /// Normal added mass per length, `Ca rho pi D^2 / 4`, kg/m.
    pub added: f64,
    /// `1/2 rho D Cdn`, kg/m^2.
    pub kn: f64,
    /// `1/2 rho D pi Cdt`, kg/m^2.
    pub kt: f64,
    /// Index of the section the link belongs to.
    pub section: usize,
}

/// The discretised chain and its environment.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainModel {
    links: Vec<Link>,
    sections: Vec<SectionProps>,
    drag: DragLaw,
    rule: GaussLegendre,
    rho: f64,
    current: Vector2<f64>,
    array: Range<usize>,
}

/// Scratch buffers for [`ChainModel::accelerations`] (one per thread; no allocation per call).
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    pub(crate) e: Vec<Vector2<f64>>,
    pub(crate) n: Vec<Vector2<f64>>,
    pub(crate) vbase: Vec<Vector2<f64>>,
    u: Vec<Vector2<f64>>,
    c: Vec<f64>,
    dinv: Vec<f64>,
    /// Articulated inertia and bias of the sub-chain below each link (A_{k+1}, b_{k+1}).
    a_down: Vec<Matrix2<f64>>,
    b_down: Vec<Vector2<f64>>,
    /// Tension carried by the hinge at the distal end of each link, `-e_k . R_{k+1}` (N).
    pub(crate) tension: Vec<f64>,
    /// Force the chain exerts on the tow point, `-R_1 = -(A_1 a_0 + b_1)` (N).
    pub(crate) tow_force: Vector2<f64>,
}

impl Workspace {
    fn resize(&mut self, n: usize) {
        if self.e.len() != n {
            self.e = vec![Vector2::zeros(); n];
            self.n = vec![Vector2::zeros(); n];
            self.vbase = vec![Vector2::zeros(); n];
            self.u = vec![Vector2::zeros(); n];
            self.c = vec![0.0; n];
            self.dinv = vec![0.0; n];
            self.a_down = vec![Matrix2::zeros(); n];
            self.b_down = vec![Vector2::zeros(); n];
            self.tension = vec![0.0; n];
        }
    }
}

/// Pose of the sensor array at one instant (SI, mathematical angles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArrayPose {
    /// Centre of gravity of the array section's mass, m.
    pub cg: Vector2<f64>,
    /// Head of the array (the end towards the ship), m.
    pub head: Vector2<f64>,
    /// Tail of the array, m.
    pub tail: Vector2<f64>,
    /// Direction of the array axis from tail to head (the way it is towed), mathematical
    /// radians (counter-clockwise from east), in (-pi, pi].
    pub heading: f64,
}

impl ChainModel {
    /// Builds the chain from its sections (validated by the scenario loader: positive
    /// lengths, diameters, masses, at least one link each, exactly one array section).
    /// `quadrature_points` is the Gauss-Legendre rule per link; `rho` the water density
    /// (kg/m^3); `current` the uniform current (m/s, east/north).
    pub fn new(
        sections: Vec<SectionProps>,
        drag: DragLaw,
        quadrature_points: usize,
        rho: f64,
        current: Vector2<f64>,
    ) -> Self {
        let mut links = Vec::new();
        let mut array = 0..0;
        for (si, s) in sections.iter().enumerate() {
            let start = links.len();
            let nl = s.links.max(1);
            let l = s.length / nl as f64;
            for _ in 0..nl {
                links.push(Link {
                    length: l,
                    mu: s.mass_per_length,
                    added: s.ca * rho * PI * s.diameter * s.diameter / 4.0,
                    kn: 0.5 * rho * s.diameter * s.cdn,
                    kt: 0.5 * rho * s.diameter * PI * s.cdt,
                    section: si,
                });
            }
            if s.is_array {
                array = start..links.len();
            }
        }
        if array.is_empty() {
            // No array marked: treat the last section as the array.
            let last = sections.len().saturating_sub(1);
            let start = links.iter().position(|l| l.section == last).unwrap_or(0);
            array = start..links.len();
        }
        ChainModel {
            links,
            sections,
            drag,
            rule: GaussLegendre::new(quadrature_points),
            rho,
            current,
            array,
        }
    }

    /// Number of links N.
    pub fn len(&self) -> usize {
        self.links.len()
    }

    /// True when the chain has no links (never, for a validated scenario).
    pub fn is_empty(&self) -> bool {
        self.links.is_empty()
    }

    /// The links.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// The sections.
    pub fn sections(&self) -> &[SectionProps] {
        &self.sections
    }

    /// The drag law.
    pub fn drag_law(&self) -> DragLaw {
        self.drag
    }

    /// Water density, kg/m^3.
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// Uniform current, m/s.
    pub fn current(&self) -> Vector2<f64> {
        self.current
    }

    /// The quadrature rule per link (on [0, 1]).
    pub(crate) fn rule(&self) -> &GaussLegendre {
        &self.rule
    }

    /// Number of quadrature points per link.
    pub fn quadrature_points(&self) -> usize {
        self.rule.len()
    }

    /// Indices of the array's links.
    pub fn array_links(&self) -> Range<usize> {
        self.array.clone()
    }

    /// Distance along the chain from the tow point to the array head, m.
    pub fn length_to_array_head(&self) -> f64 {
        self.links[..self.array.start]
            .iter()
            .map(|l| l.length)
            .sum()
    }

    /// Length of the array section(s), m.
    pub fn array_length(&self) -> f64 {
        self.links[self.array.clone()]
            .iter()
            .map(|l| l.length)
            .sum()
    }

    /// Distance along the chain from the tow point to the array's centre of mass, m.
    pub fn length_to_array_cg(&self) -> f64 {
        let mut m = 0.0;
        let mut ms = 0.0;
        let mut s = self.length_to_array_head();
        for l in &self.links[self.array.clone()] {
            m += l.mu * l.length;
            ms += l.mu * l.length * (s + 0.5 * l.length);
            s += l.length;
        }
        ms / m
    }

    /// Total length, m.
    pub fn total_length(&self) -> f64 {
        self.links.iter().map(|l| l.length).sum()
    }

    /// Drag force per unit length on link `k` for relative water velocity `vr` (N/m).
    #[inline]
    pub fn drag_force(
        &self,
        k: usize,
        e: Vector2<f64>,
        n: Vector2<f64>,
        vr: Vector2<f64>,
    ) -> Vector2<f64> {
        let lk = &self.links[k];
        let vt = vr.dot(&e);
        let vn = vr.dot(&n);
        match self.drag {
            DragLaw::Morison => -(n * (lk.kn * vn.abs() * vn) + e * (lk.kt * vt.abs() * vt)),
            DragLaw::Paper => {
                let speed = vr.norm();
                if speed == 0.0 {
                    Vector2::zeros()
                } else {
                    -vr * ((lk.kn * vn * vn + lk.kt * vt * vt) / speed)
                }
            }
        }
    }

    /// Drag resultant `F = int f ds` and moment about the hinge `tau = int s n . f ds` of a
    /// link whose hinge moves at `vb` relative to the water and which turns at `w` rad/s,
    /// by the Gauss-Legendre rule (written on scalars: this is the hot loop).
    #[inline]
    fn drag_resultant(
        &self,
        lk: &Link,
        e: Vector2<f64>,
        n: Vector2<f64>,
        vb: Vector2<f64>,
        w: f64,
    ) -> (Vector2<f64>, f64) {
        let l = lk.length;
        // Relative velocity at s: vb + s w n; its components along e and n.
        let vt = vb.dot(&e); // constant along the link (n is normal to e)
        let vn0 = vb.dot(&n);
        let (mut fe, mut fnn, mut tau) = (0.0, 0.0, 0.0);
        match self.drag {
            DragLaw::Morison => {
                // Tangential part is uniform along the link.
                fe = -lk.kt * vt.abs() * vt * l;
                for (x, wq) in self.rule.nodes.iter().zip(&self.rule.weights) {
                    let s = l * x;
                    let vn = vn0 + s * w;
                    let f = -lk.kn * vn.abs() * vn;
                    let wl = wq * l;
                    fnn += wl * f;
                    tau += wl * s * f;
                }
            }
            DragLaw::Paper => {
                for (x, wq) in self.rule.nodes.iter().zip(&self.rule.weights) {
                    let s = l * x;
                    let vn = vn0 + s * w;
                    let sp2 = vt * vt + vn * vn;
                    if sp2 > 0.0 {
                        let mag = (lk.kn * vn * vn + lk.kt * vt * vt) / sp2.sqrt();
                        let wl = wq * l;
                        fe -= wl * mag * vt;
                        fnn -= wl * mag * vn;
                        tau -= wl * s * mag * vn;
                    }
                }
            }
        }
        (e * fe + n * fnn, tau)
    }

    /// Node positions `p_0 .. p_N` for tow point `tow` and link angles `theta`.
    pub fn nodes(&self, tow: Vector2<f64>, theta: &[f64]) -> Vec<Vector2<f64>> {
        let mut out = Vec::with_capacity(self.links.len() + 1);
        let mut p = tow;
        out.push(p);
        for (l, &th) in self.links.iter().zip(theta) {
            let (s, c) = th.sin_cos();
            p += Vector2::new(c, s) * l.length;
            out.push(p);
        }
        out
    }

    /// The array pose from node positions (as returned by [`ChainModel::nodes`]): CG is the
    /// mass-weighted mean of the array links' midpoints.
    pub fn array_pose(&self, nodes: &[Vector2<f64>]) -> ArrayPose {
        let mut m = 0.0;
        let mut mp = Vector2::zeros();
        for k in self.array.clone() {
            let w = self.links[k].mu * self.links[k].length;
            m += w;
            mp += (nodes[k] + nodes[k + 1]) * (0.5 * w);
        }
        let head = nodes[self.array.start];
        let tail = nodes[self.array.end];
        let d = head - tail;
        ArrayPose {
            cg: mp / m,
            head,
            tail,
            heading: d.y.atan2(d.x),
        }
    }

    /// Joint accelerations `thddot` by the O(N) recursion (see the module docs), for tow point
    /// velocity `tow_vel` and acceleration `tow_acc`, link angles `theta` and rates `thetadot`.
    pub fn accelerations(
        &self,
        tow_vel: Vector2<f64>,
        tow_acc: Vector2<f64>,
        theta: &[f64],
        thetadot: &[f64],
        ws: &mut Workspace,
        out: &mut [f64],
    ) {
        let nl = self.links.len();
        ws.resize(nl);
        // Re-slice everything to length nl once, so the loops index without bounds checks.
        let links = &self.links[..nl];
        let (theta, thetadot, out) = (&theta[..nl], &thetadot[..nl], &mut out[..nl]);
        let Workspace {
            e: ws_e,
            n: ws_n,
            vbase: ws_vb,
            u: ws_u,
            c: ws_c,
            dinv: ws_dinv,
            a_down: ws_ad,
            b_down: ws_bd,
            tension: ws_t,
            tow_force: ws_tow,
        } = ws;
        let (ws_e, ws_n, ws_vb) = (&mut ws_e[..nl], &mut ws_n[..nl], &mut ws_vb[..nl]);
        let (ws_u, ws_c, ws_dinv) = (&mut ws_u[..nl], &mut ws_c[..nl], &mut ws_dinv[..nl]);
        let (ws_ad, ws_bd, ws_t) = (&mut ws_ad[..nl], &mut ws_bd[..nl], &mut ws_t[..nl]);
        // Forward sweep: link directions and hinge velocities.
        let mut v = tow_vel;
        for k in 0..nl {
            let (s, c) = crate::fastmath::sin_cos(theta[k]);
            let e = Vector2::new(c, s);
            let n = Vector2::new(-s, c);
            ws_e[k] = e;
            ws_n[k] = n;
            ws_vb[k] = v;
            v += n * (links[k].length * thetadot[k]);
        }
        // Backward sweep from the free tail.
        let mut a_next = Matrix2::zeros();
        let mut b_next = Vector2::zeros();
        for k in (0..nl).rev() {
            let lk = &links[k];
            let (e, n) = (ws_e[k], ws_n[k]);
            let l = lk.length;
            let w = thetadot[k];
            // Drag resultant F and moment tau about the hinge by Gauss-Legendre.
            let vb = ws_vb[k] - self.current;
            let (ff, tau) = self.drag_resultant(lk, e, n, vb, w);
            let mn = lk.mu + lk.added;
            let an = a_next * n;
            let ae = a_next * e;
            let d = l * l * l / 3.0 * mn + l * l * n.dot(&an);
            let u = -(n * (0.5 * l * l * mn) + an * l);
            let c = w * w * l * l * n.dot(&ae) - l * n.dot(&b_next) + tau;
            let dinv = 1.0 / d;
            let lam = Matrix2::new(
                lk.mu + lk.added * n.x * n.x,
                lk.added * n.x * n.y,
                lk.added * n.x * n.y,
                lk.mu + lk.added * n.y * n.y,
            );
            ws_ad[k] = a_next;
            ws_bd[k] = b_next;
            a_next = lam * l + a_next - u * u.transpose() * dinv;
            b_next = b_next - u * (c * dinv) - (e * (0.5 * l * l * lk.mu) + ae * l) * (w * w) - ff;
            ws_u[k] = u;
            ws_c[k] = c;
            ws_dinv[k] = dinv;
        }
        *ws_tow = -(a_next * tow_acc + b_next);
        // Forward sweep: accelerations.
        let mut a = tow_acc;
        for k in 0..nl {
            let thdd = (ws_u[k].dot(&a) + ws_c[k]) * ws_dinv[k];
            out[k] = thdd;
            let l = links[k].length;
            a += ws_n[k] * (l * thdd) - ws_e[k] * (l * thetadot[k] * thetadot[k]);
            // The hinge force on link k + 1 is R = A a_k + b; its pull along -e_k is the
            // tension there.
            ws_t[k] = -ws_e[k].dot(&(ws_ad[k] * a + ws_bd[k]));
        }
    }

    /// Hinge tensions (N) at the distal end of every link from the last
    /// [`ChainModel::accelerations`] call with this workspace (0 at the free tail).
    pub fn tensions<'w>(&self, ws: &'w Workspace) -> &'w [f64] {
        &ws.tension
    }

    /// Force (N) the chain exerts on the tow point at the last [`ChainModel::accelerations`]
    /// call with this workspace; its norm is the tow tension.
    pub fn tow_force(&self, ws: &Workspace) -> Vector2<f64> {
        ws.tow_force
    }

    /// Dense joint-space mass matrix `M = sum_k int J_k^T Lambda_k J_k ds` (O(N^2) entries,
    /// assembled by quadrature; the reference the recursion is tested against).
    pub fn mass_matrix(&self, theta: &[f64]) -> DMatrix<f64> {
        let nl = self.links.len();
        let mut m = DMatrix::zeros(nl, nl);
        let rule = GaussLegendre::new(self.rule.len().max(2));
        let dirs = link_directions(theta);
        for (k, lk) in self.links.iter().enumerate() {
            let n = dirs[k].1;
            let lam = Matrix2::identity() * lk.mu + n * n.transpose() * lk.added;
            for (x, wq) in rule.nodes.iter().zip(&rule.weights) {
                let s = lk.length * x;
                let w = wq * lk.length;
                let col = |j: usize| -> Vector2<f64> {
                    if j < k {
                        dirs[j].1 * self.links[j].length
                    } else {
                        n * s
                    }
                };
                for i in 0..=k {
                    let ci = col(i);
                    for j in 0..=k {
                        m[(i, j)] += w * ci.dot(&(lam * col(j)));
                    }
                }
            }
        }
        m
    }

    /// Dense generalised forces `Q = sum_k int J_k^T (f_k - Lambda_k c_k) ds` with
    /// `c_k(s) = a_ddot - sum_{i<k} l_i thdot_i^2 e_i - s thdot_k^2 e_k`.
    pub fn generalized_forces(
        &self,
        tow_vel: Vector2<f64>,
        tow_acc: Vector2<f64>,
        theta: &[f64],
        thetadot: &[f64],
    ) -> DVector<f64> {
        let nl = self.links.len();
        let mut q = DVector::zeros(nl);
        let dirs = link_directions(theta);
        let mut vbase = tow_vel;
        let mut cbase = tow_acc;
        for (k, lk) in self.links.iter().enumerate() {
            let (e, n) = dirs[k];
            let lam = Matrix2::identity() * lk.mu + n * n.transpose() * lk.added;
            for (x, wq) in self.rule.nodes.iter().zip(&self.rule.weights) {
                let s = lk.length * x;
                let w = wq * lk.length;
                let v = vbase + n * (s * thetadot[k]);
                let f = self.drag_force(k, e, n, v - self.current);
                let c = cbase - e * (s * thetadot[k] * thetadot[k]);
                let g = f - lam * c;
                for (i, qi) in q.iter_mut().enumerate().take(k + 1) {
                    let col = if i < k {
                        dirs[i].1 * self.links[i].length
                    } else {
                        n * s
                    };
                    *qi += w * col.dot(&g);
                }
            }
            vbase += n * (lk.length * thetadot[k]);
            cbase -= e * (lk.length * thetadot[k] * thetadot[k]);
        }
        q
    }

    /// Kinetic energy `1/2 sum_k int v^T Lambda_k v ds` (J), the conserved quantity of a
    /// drag-free chain with a fixed tow point (exact for Ca = 0).
    pub fn kinetic_energy(&self, tow_vel: Vector2<f64>, theta: &[f64], thetadot: &[f64]) -> f64 {
        let rule = GaussLegendre::new(2);
        let mut v0 = tow_vel;
        let mut t = 0.0;
        for (k, lk) in self.links.iter().enumerate() {
            let (s, c) = crate::fastmath::sin_cos(theta[k]);
            let n = Vector2::new(-s, c);
            let lam = Matrix2::identity() * lk.mu + n * n.transpose() * lk.added;
            t += rule.integrate(0.0, lk.length, |s| {
                let v = v0 + n * (s * thetadot[k]);
                0.5 * v.dot(&(lam * v))
            });
            v0 += n * (lk.length * thetadot[k]);
        }
        t
    }
}

/// The unit vector `e_k = (cos th_k, sin th_k)` and normal `n_k = (-sin th_k, cos th_k)` of
/// every link.
fn link_directions(theta: &[f64]) -> Vec<(Vector2<f64>, Vector2<f64>)> {
    theta
        .iter()
        .map(|&th| {
            let (s, c) = th.sin_cos();
            (Vector2::new(c, s), Vector2::new(-s, c))
        })
        .collect()
}
