//! Gauss-Legendre quadrature.
//!
//! The n-point rule integrates polynomials of degree 2n - 1 exactly. Nodes are the roots of
//! the Legendre polynomial P_n, found by Newton's method from the Tricomi initial guess
//! `x_i ~ cos(pi (i - 1/4) / (n + 1/2))`, with `P_n` evaluated by the three-term recurrence
//! `(k + 1) P_{k+1} = (2k + 1) x P_k - k P_{k-1}`; weights are
//! `w_i = 2 / ((1 - x_i^2) P_n'(x_i)^2)` (Abramowitz & Stegun 25.4.29; the seed paper's
//! appendix uses the same rule with n = 5).

/// A Gauss-Legendre rule mapped to the unit interval [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub struct GaussLegendre {
    /// Nodes in [0, 1], ascending.
    pub nodes: Vec<f64>,
    /// Weights summing to 1.
    pub weights: Vec<f64>,
}

/// The largest supported number of points.
pub const MAX_POINTS: usize = 64;

impl GaussLegendre {
    /// The n-point rule on [0, 1]; `n` must be in 1..=[`MAX_POINTS`] (checked by the
    /// scenario validation; this function clamps to that range).
    pub fn new(n: usize) -> Self {
        let n = n.clamp(1, MAX_POINTS);
        let mut nodes = Vec::with_capacity(n);
        let mut weights = Vec::with_capacity(n);
        let nf = n as f64;
        for i in 1..=n {
            let mut x = (std::f64::consts::PI * (i as f64 - 0.25) / (nf + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (p, d) = legendre_with_derivative(n, x);
                dp = d;
                let dx = p / d;
                x -= dx;
                if dx.abs() < 1e-16 {
                    let (_, d) = legendre_with_derivative(n, x);
                    dp = d;
                    break;
                }
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            // Map [-1, 1] -> [0, 1]: s = (1 - x) / 2 gives ascending nodes; weight halves.
            nodes.push(0.5 * (1.0 - x));
            weights.push(0.5 * w);
        }
        GaussLegendre { nodes, weights }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false: a rule has at least one point.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Integral of `f` over [a, b].
    pub fn integrate(&self, a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
        let h = b - a;
        self.nodes
            .iter()
            .zip(&self.weights)
            .map(|(&x, &w)| w * f(a + h * x))
            .sum::<f64>()
            * h
    }
}

/// P_n(x) and P_n'(x) by the three-term recurrence.
fn legendre_with_derivative(n: usize, x: f64) -> (f64, f64) {
    let mut p0 = 1.0;
    let mut p1 = x;
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 1..n {
        let kf = k as f64;
        let p2 = ((2.0 * kf + 1.0) * x * p1 - kf * p0) / (kf + 1.0);
        p0 = p1;
        p1 = p2;
    }
    let nf = n as f64;
    let d = nf * (x * p1 - p0) / (x * x - 1.0);
    (p1, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn five_point_rule_matches_published_nodes() {
        // Abramowitz & Stegun table 25.4: n = 5 nodes on [-1, 1]: 0, +/-0.538469310105683,
        // +/-0.906179845938664; weights 0.568888888888889, 0.478628670499366,
        // 0.236926885056189.
        let g = GaussLegendre::new(5);
        let x: Vec<f64> = g.nodes.iter().map(|s| 1.0 - 2.0 * s).collect();
        let expect = [
            0.906_179_845_938_664,
            0.538_469_310_105_683,
            0.0,
            -0.538_469_310_105_683,
            -0.906_179_845_938_664,
        ];
        for (a, b) in x.iter().zip(expect) {
            assert!((a - b).abs() < 1e-14, "{a} vs {b}");
        }
        let w = [
            0.236_926_885_056_189,
            0.478_628_670_499_366,
            0.568_888_888_888_889,
        ];
        assert!((2.0 * g.weights[0] - w[0]).abs() < 1e-14);
        assert!((2.0 * g.weights[1] - w[1]).abs() < 1e-14);
        assert!((2.0 * g.weights[2] - w[2]).abs() < 1e-14);
    }

    #[test]
    fn exact_for_degree_2n_minus_1_and_not_beyond() {
        for n in 1..=12 {
            let g = GaussLegendre::new(n);
            let deg = 2 * n - 1;
            // Integral of x^d over [0, 2] = 2^(d+1) / (d+1).
            let exact = |d: usize| 2f64.powi(d as i32 + 1) / (d as f64 + 1.0);
            let got = g.integrate(0.0, 2.0, |x| x.powi(deg as i32));
            assert!((got - exact(deg)).abs() < 1e-12 * exact(deg), "n={n}");
            let got = g.integrate(0.0, 2.0, |x| x.powi(deg as i32 + 1));
            assert!((got - exact(deg + 1)).abs() > 1e-10, "n={n} too exact");
        }
    }
}
