//! A recorded navigation track through a cubic smoothing spline (module docs of
//! [`crate::ship`]).

use std::path::Path;

use nalgebra::Vector2;

use super::{FieldError, ShipState, Trajectory};
use crate::error::{Error, Result};
use crate::quadrature::GaussLegendre;

/// One coordinate of a cubic smoothing spline: values `g` and second derivatives `gamma` at
/// the knots (natural end conditions, `gamma_0 = gamma_{n-1} = 0`).
#[derive(Debug, Clone, PartialEq)]
struct SplineAxis {
    g: Vec<f64>,
    gamma: Vec<f64>,
}

impl SplineAxis {
    /// Value, first and second derivative on interval `i` (knots `t[i]`, `t[i+1]`).
    fn eval(&self, t: &[f64], i: usize, x: f64) -> (f64, f64, f64) {
        let h = t[i + 1] - t[i];
        let a = t[i + 1] - x;
        let b = x - t[i];
        let (g0, g1) = (self.g[i], self.g[i + 1]);
        let (c0, c1) = (self.gamma[i], self.gamma[i + 1]);
        let f = (a * g0 + b * g1) / h
            + ((a * a * a - h * h * a) * c0 + (b * b * b - h * h * b) * c1) / (6.0 * h);
        let d =
            (g1 - g0) / h + ((h * h - 3.0 * a * a) * c0 + (3.0 * b * b - h * h) * c1) / (6.0 * h);
        let dd = (a * c0 + b * c1) / h;
        (f, d, dd)
    }
}

/// A recorded navigation track through a cubic smoothing spline.
///
/// With knots `t_1 < ... < t_n`, `h_i = t_{i+1} - t_i`, the natural cubic spline with knot
/// values `g` and second derivatives `gamma` satisfies `Q^T g = R gamma` (Green & Silverman
/// 1994, sec. 2.1.2), where `Q` is n x (n-2) with `q_{j-1,j} = 1/h_{j-1}`,
/// `q_{jj} = -1/h_{j-1} - 1/h_j`, `q_{j+1,j} = 1/h_j`, and `R` is the (n-2) x (n-2)
/// tridiagonal matrix `r_jj = (h_{j-1} + h_j)/3`, `r_{j,j+1} = h_j/6`. Minimising
/// `sum (y_i - g_i)^2 + lambda int g''^2` gives the pentadiagonal system
/// `(R + lambda Q^T Q) gamma = Q^T y`, `g = y - lambda Q gamma` (Reinsch 1967). `lambda = 0`
/// interpolates. Given the fixes' standard deviation sigma, lambda is chosen (shared by both
/// axes) so that the residual sum of squares is `2 n sigma^2` (Reinsch's criterion `S = n` per
/// axis).
#[derive(Debug, Clone, PartialEq)]
pub struct NavTrack {
    t: Vec<f64>,
    x: SplineAxis,
    y: SplineAxis,
    /// Cumulative distance run at each knot, measured from t = 0.
    dist: Vec<f64>,
    lambda: f64,
}

/// The largest speed two consecutive fixes may imply, m/s (about 194 kn): beyond it a
/// recorded track is a unit slip or a corrupt fix, and the cable integration behind it would
/// crawl through steps of nanoseconds.
pub const MAX_FIX_SPEED_MPS: f64 = 100.0;

impl NavTrack {
    /// Builds the track from fixes `(t_s, x_m, y_m)` with strictly increasing times.
    /// `position_sigma_m` is the standard deviation of the fixes (0: interpolate them).
    pub fn new(
        fixes: &[(f64, f64, f64)],
        position_sigma_m: f64,
    ) -> std::result::Result<Self, FieldError> {
        if fixes.len() < 2 {
            return Err(FieldError::new(
                "rows",
                format!(
                    "a navigation track needs at least 2 fixes (got {})",
                    fixes.len()
                ),
            ));
        }
        for (i, w) in fixes.windows(2).enumerate() {
            if w[1].0.partial_cmp(&w[0].0) != Some(std::cmp::Ordering::Greater) {
                return Err(FieldError::new(
                    format!("rows[{}].t_s", i + 1),
                    format!(
                        "times must increase strictly (t = {} s follows t = {} s)",
                        w[1].0, w[0].0
                    ),
                ));
            }
        }
        for (i, w) in fixes.windows(2).enumerate() {
            let v = (w[1].1 - w[0].1).hypot(w[1].2 - w[0].2) / (w[1].0 - w[0].0);
            if v.is_nan() || v > MAX_FIX_SPEED_MPS {
                return Err(FieldError::new(
                    format!("rows[{}]", i + 1),
                    format!(
                        "the fixes at t = {} s and t = {} s imply a speed of {v:.3e} m/s, beyond \
                         {MAX_FIX_SPEED_MPS} m/s (about 194 kn): are the positions in metres and \
                         the times in seconds?",
                        w[0].0, w[1].0
                    ),
                ));
            }
        }
        if !(position_sigma_m.is_finite() && position_sigma_m >= 0.0) {
            return Err(FieldError::new(
                "position_sigma_m",
                format!("must be a finite standard deviation >= 0 m (got {position_sigma_m})"),
            ));
        }
        let t: Vec<f64> = fixes.iter().map(|f| f.0).collect();
        let xs: Vec<f64> = fixes.iter().map(|f| f.1).collect();
        let ys: Vec<f64> = fixes.iter().map(|f| f.2).collect();
        let n = t.len();
        let lambda = if position_sigma_m == 0.0 || n < 3 {
            0.0
        } else {
            let target = 2.0 * n as f64 * position_sigma_m * position_sigma_m;
            let rss = |lam: f64| {
                let sx = smoothing_spline(&t, &xs, lam);
                let sy = smoothing_spline(&t, &ys, lam);
                rss(&sx.g, &xs) + rss(&sy.g, &ys)
            };
            // Bracket in log(lambda) around the scale where the penalty matters (~ h^3).
            let hmean = (t[n - 1] - t[0]) / (n - 1) as f64;
            let mut lo = (hmean.powi(3) * 1e-8).ln();
            let mut hi = (hmean.powi(3) * (n as f64).powi(4) * 1e6).ln();
            if rss(hi.exp()) <= target {
                hi.exp()
            } else if rss(lo.exp()) >= target {
                lo.exp()
            } else {
                for _ in 0..80 {
                    let mid = 0.5 * (lo + hi);
                    if rss(mid.exp()) < target {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                (0.5 * (lo + hi)).exp()
            }
        };
        Ok(NavTrack::build(t, &xs, &ys, lambda))
    }

    /// Builds the track from fixes `(t_s, x_m, y_m)` with strictly increasing times and a
    /// given smoothing parameter `lambda >= 0` (0 interpolates), for many tracks of the same
    /// noise and spacing (what [`NavTrack::new`] chose for one of them, [`NavTrack::lambda`]).
    pub fn with_lambda(
        fixes: &[(f64, f64, f64)],
        lambda: f64,
    ) -> std::result::Result<Self, FieldError> {
        if fixes.len() < 2 {
            return Err(FieldError::new(
                "rows",
                format!(
                    "a navigation track needs at least 2 fixes (got {})",
                    fixes.len()
                ),
            ));
        }
        if let Some(i) = fixes
            .windows(2)
            .position(|w| w[1].0.partial_cmp(&w[0].0) != Some(std::cmp::Ordering::Greater))
        {
            return Err(FieldError::new(
                format!("rows[{}].t_s", i + 1),
                "times must increase strictly",
            ));
        }
        if !(lambda.is_finite() && lambda >= 0.0) {
            return Err(FieldError::new(
                "lambda",
                format!("must be a finite smoothing parameter >= 0 (got {lambda})"),
            ));
        }
        let t: Vec<f64> = fixes.iter().map(|f| f.0).collect();
        let xs: Vec<f64> = fixes.iter().map(|f| f.1).collect();
        let ys: Vec<f64> = fixes.iter().map(|f| f.2).collect();
        Ok(NavTrack::build(t, &xs, &ys, lambda))
    }

    fn build(t: Vec<f64>, xs: &[f64], ys: &[f64], lambda: f64) -> NavTrack {
        let x = smoothing_spline(&t, xs, lambda);
        let y = smoothing_spline(&t, ys, lambda);
        let mut track = NavTrack {
            t,
            x,
            y,
            dist: Vec::new(),
            lambda,
        };
        track.tabulate_distance();
        track
    }

    /// Reads a CSV with columns `t_s,x_m,y_m` (others ignored) and builds the track.
    pub fn from_csv_path(path: &Path, position_sigma_m: f64) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, &e))?;
        Self::from_csv_str(&text, &path.display().to_string(), position_sigma_m)
    }

    /// Parses CSV text (see [`NavTrack::from_csv_path`]); `name` is used in error messages.
    pub fn from_csv_str(text: &str, name: &str, position_sigma_m: f64) -> Result<Self> {
        let table = crate::csvio::NumericTable::parse(text, name, &["t_s", "x_m", "y_m"], &[])?;
        let fixes: Vec<(f64, f64, f64)> = (0..table.rows())
            .map(|r| {
                (
                    table.get(r, "t_s"),
                    table.get(r, "x_m"),
                    table.get(r, "y_m"),
                )
            })
            .collect();
        table.check_increasing("t_s")?;
        NavTrack::new(&fixes, position_sigma_m)
            .map_err(|e| Error::invalid(name, e.field, e.message))
    }

    /// The smoothing parameter chosen (0 when interpolating), m^2 s^3 units.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// Knot times, s.
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    fn eval(&self, t: f64) -> ShipState {
        let n = self.t.len();
        let (t0, t1) = (self.t[0], self.t[n - 1]);
        // Linear extrapolation outside the fixes (natural end conditions make it C2).
        let (te, i) = if t < t0 {
            (t0, 0)
        } else if t > t1 {
            (t1, n - 2)
        } else {
            (t, (self.t.partition_point(|&k| k <= t)).clamp(1, n - 1) - 1)
        };
        let (fx, dx, ddx) = self.x.eval(&self.t, i, te);
        let (fy, dy, ddy) = self.y.eval(&self.t, i, te);
        let dt = t - te;
        let (acc, pos) = if dt == 0.0 {
            (Vector2::new(ddx, ddy), Vector2::new(fx, fy))
        } else {
            (Vector2::zeros(), Vector2::new(fx + dx * dt, fy + dy * dt))
        };
        ShipState {
            t,
            pos,
            vel: Vector2::new(dx, dy),
            acc,
        }
    }

    fn speed_at(&self, t: f64) -> f64 {
        self.eval(t).vel.norm()
    }

    fn tabulate_distance(&mut self) {
        let gl = GaussLegendre::new(8);
        let mut cum = vec![0.0; self.t.len()];
        for i in 1..self.t.len() {
            let seg = gl.integrate(self.t[i - 1], self.t[i], |s| self.speed_at(s));
            cum[i] = cum[i - 1] + seg;
        }
        // Shift so that the distance is measured from t = 0.
        let at0 = self.distance_from_table(&cum, 0.0);
        for c in &mut cum {
            *c -= at0;
        }
        self.dist = cum;
    }

    fn distance_from_table(&self, cum: &[f64], t: f64) -> f64 {
        let n = self.t.len();
        if t <= self.t[0] {
            return cum[0] - self.speed_at(self.t[0]) * (self.t[0] - t);
        }
        if t >= self.t[n - 1] {
            return cum[n - 1] + self.speed_at(self.t[n - 1]) * (t - self.t[n - 1]);
        }
        let i = self.t.partition_point(|&k| k <= t).clamp(1, n - 1) - 1;
        let gl = GaussLegendre::new(8);
        cum[i] + gl.integrate(self.t[i], t, |s| self.speed_at(s))
    }
}

fn rss(g: &[f64], y: &[f64]) -> f64 {
    g.iter().zip(y).map(|(a, b)| (a - b) * (a - b)).sum()
}

/// Solves the Reinsch system for one axis.
fn smoothing_spline(t: &[f64], y: &[f64], lambda: f64) -> SplineAxis {
    let n = t.len();
    if n < 3 {
        return SplineAxis {
            g: y.to_vec(),
            gamma: vec![0.0; n],
        };
    }
    let m = n - 2;
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    // Q column j (j = 0..m, interior knot j+1) has entries at rows j, j+1, j+2.
    let q = |j: usize| -> [f64; 3] {
        let a = 1.0 / h[j];
        let b = 1.0 / h[j + 1];
        [a, -a - b, b]
    };
    // Pentadiagonal symmetric matrix A = R + lambda Q^T Q, stored as three diagonals.
    let mut d0 = vec![0.0; m];
    let mut d1 = vec![0.0; m.saturating_sub(1)];
    let mut d2 = vec![0.0; m.saturating_sub(2)];
    let mut rhs = vec![0.0; m];
    for j in 0..m {
        let qj = q(j);
        d0[j] = (h[j] + h[j + 1]) / 3.0 + lambda * (qj[0] * qj[0] + qj[1] * qj[1] + qj[2] * qj[2]);
        rhs[j] = qj[0] * y[j] + qj[1] * y[j + 1] + qj[2] * y[j + 2];
        if j + 1 < m {
            let qk = q(j + 1);
            // Columns j and j+1 overlap in rows j+1, j+2.
            d1[j] = h[j + 1] / 6.0 + lambda * (qj[1] * qk[0] + qj[2] * qk[1]);
        }
        if j + 2 < m {
            let qk = q(j + 2);
            // Columns j and j+2 overlap in row j+2.
            d2[j] = lambda * (qj[2] * qk[0]);
        }
    }
    let gamma_in = solve_pentadiagonal_spd(&d0, &d1, &d2, &rhs);
    let mut gamma = vec![0.0; n];
    gamma[1..=m].copy_from_slice(&gamma_in);
    let mut g = y.to_vec();
    if lambda > 0.0 {
        for j in 0..m {
            let qj = q(j);
            g[j] -= lambda * qj[0] * gamma_in[j];
            g[j + 1] -= lambda * qj[1] * gamma_in[j];
            g[j + 2] -= lambda * qj[2] * gamma_in[j];
        }
    }
    SplineAxis { g, gamma }
}

/// Solves `A x = b` for a symmetric positive definite pentadiagonal `A` given by its main
/// diagonal `d0`, first super-diagonal `d1` and second super-diagonal `d2`, by a banded
/// LDL^T factorisation (bandwidth 2), O(n).
fn solve_pentadiagonal_spd(d0: &[f64], d1: &[f64], d2: &[f64], b: &[f64]) -> Vec<f64> {
    let m = d0.len();
    // L has unit diagonal and sub-diagonals l1 (i, i-1) and l2 (i, i-2).
    let mut d = vec![0.0; m];
    let mut l1 = vec![0.0; m];
    let mut l2 = vec![0.0; m];
    for i in 0..m {
        let a_ii = d0[i];
        let a_i_im1 = if i >= 1 { d1[i - 1] } else { 0.0 };
        let a_i_im2 = if i >= 2 { d2[i - 2] } else { 0.0 };
        if i >= 2 {
            l2[i] = a_i_im2 / d[i - 2];
        }
        if i >= 1 {
            let corr = if i >= 2 {
                l2[i] * l1[i - 1] * d[i - 2]
            } else {
                0.0
            };
            l1[i] = (a_i_im1 - corr) / d[i - 1];
        }
        let mut di = a_ii;
        if i >= 1 {
            di -= l1[i] * l1[i] * d[i - 1];
        }
        if i >= 2 {
            di -= l2[i] * l2[i] * d[i - 2];
        }
        d[i] = di;
    }
    let mut z = b.to_vec();
    for i in 0..m {
        if i >= 1 {
            z[i] -= l1[i] * z[i - 1];
        }
        if i >= 2 {
            z[i] -= l2[i] * z[i - 2];
        }
    }
    for i in 0..m {
        z[i] /= d[i];
    }
    for i in (0..m).rev() {
        if i + 1 < m {
            z[i] -= l1[i + 1] * z[i + 1];
        }
        if i + 2 < m {
            z[i] -= l2[i + 2] * z[i + 2];
        }
    }
    z
}

impl Trajectory for NavTrack {
    fn state_in(&self, t: f64, _piece: usize) -> ShipState {
        self.eval(t)
    }

    fn breakpoints(&self) -> &[f64] {
        // The natural cubic spline has continuous acceleration, zero at both ends where
        // the linear extrapolation takes over: no kinks.
        &[]
    }

    fn distance_run(&self, t: f64) -> f64 {
        self.distance_from_table(&self.dist, t)
    }

    fn time_at_distance(&self, s: f64) -> f64 {
        let n = self.t.len();
        let (t0, t1) = (self.t[0], self.t[n - 1]);
        if s <= self.dist[0] {
            return t0 - (self.dist[0] - s) / self.speed_at(t0).max(f64::MIN_POSITIVE);
        }
        if s >= self.dist[n - 1] {
            return t1 + (s - self.dist[n - 1]) / self.speed_at(t1).max(f64::MIN_POSITIVE);
        }
        let i = self.dist.partition_point(|&d| d <= s).clamp(1, n - 1) - 1;
        // Newton on distance_run(t) = s inside the interval, safeguarded by bisection.
        let (mut lo, mut hi) = (self.t[i], self.t[i + 1]);
        let frac = (s - self.dist[i]) / (self.dist[i + 1] - self.dist[i]).max(f64::MIN_POSITIVE);
        let mut t = lo + frac * (hi - lo);
        for _ in 0..60 {
            let f = self.distance_run(t) - s;
            if f.abs() < 1e-9 {
                break;
            }
            if f > 0.0 {
                hi = t;
            } else {
                lo = t;
            }
            let v = self.speed_at(t);
            let newton = t - f / v.max(f64::MIN_POSITIVE);
            t = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
        }
        t
    }
}
