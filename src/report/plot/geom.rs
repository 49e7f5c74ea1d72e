//! Plane geometry for the pictures: clipping, covariance ellipses, equal-scale ranges and
//! axis ranges.

use nalgebra::{Matrix2, Vector2};

/// An axis-aligned rectangle in data coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Smallest x.
    pub x0: f64,
    /// Largest x.
    pub x1: f64,
    /// Smallest y.
    pub y0: f64,
    /// Largest y.
    pub y1: f64,
}

impl Rect {
    /// The empty rectangle (extends to anything).
    pub fn empty() -> Self {
        Rect {
            x0: f64::INFINITY,
            x1: f64::NEG_INFINITY,
            y0: f64::INFINITY,
            y1: f64::NEG_INFINITY,
        }
    }

    /// True when nothing was added.
    pub fn is_empty(&self) -> bool {
        !(self.x0 <= self.x1 && self.y0 <= self.y1)
    }

    /// Grows to include `p`.
    pub fn add(&mut self, p: Vector2<f64>) {
        self.x0 = self.x0.min(p.x);
        self.x1 = self.x1.max(p.x);
        self.y0 = self.y0.min(p.y);
        self.y1 = self.y1.max(p.y);
    }

    /// Grows to include every point.
    pub fn add_all<'a>(&mut self, pts: impl IntoIterator<Item = &'a Vector2<f64>>) {
        for p in pts {
            self.add(*p);
        }
    }

    /// Width.
    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }

    /// Height.
    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }

    /// The rectangle grown by `frac` of its larger side on every side (at least `min_pad`).
    pub fn padded(&self, frac: f64, min_pad: f64) -> Rect {
        let pad = (self.width().max(self.height()) * frac).max(min_pad);
        Rect {
            x0: self.x0 - pad,
            x1: self.x1 + pad,
            y0: self.y0 - pad,
            y1: self.y1 + pad,
        }
    }

    /// True when `p` is inside (boundary included).
    pub fn contains(&self, p: Vector2<f64>) -> bool {
        (self.x0..=self.x1).contains(&p.x) && (self.y0..=self.y1).contains(&p.y)
    }

    /// The rectangle scaled by `f` about the origin (a unit change).
    pub fn scaled(&self, f: f64) -> Rect {
        Rect {
            x0: self.x0 * f,
            x1: self.x1 * f,
            y0: self.y0 * f,
            y1: self.y1 * f,
        }
    }
}

/// Grows `r` about its centre to the aspect ratio of a `w` x `h` pixel area, so that one
/// unit is the same number of pixels along both axes (equal axis scales).
pub fn fit_equal_scale(r: &Rect, w: u32, h: u32) -> Rect {
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let per_px = (r.width() / w).max(r.height() / h).max(f64::MIN_POSITIVE);
    let (cx, cy) = (0.5 * (r.x0 + r.x1), 0.5 * (r.y0 + r.y1));
    let (hw, hh) = (0.5 * per_px * w, 0.5 * per_px * h);
    Rect {
        x0: cx - hw,
        x1: cx + hw,
        y0: cy - hh,
        y1: cy + hh,
    }
}

/// Clips a polyline to `r` (Liang-Barsky on each segment): the visible pieces, each with at
/// least two points.
pub fn clip_polyline(pts: &[Vector2<f64>], r: &Rect) -> Vec<Vec<Vector2<f64>>> {
    let mut out: Vec<Vec<Vector2<f64>>> = Vec::new();
    let mut cur: Vec<Vector2<f64>> = Vec::new();
    if pts.len() == 1 && r.contains(pts[0]) {
        return vec![vec![pts[0], pts[0]]];
    }
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], r) {
            Some((a, b, a_cut, b_cut)) => {
                if cur.is_empty() || a_cut {
                    if cur.len() >= 2 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(a);
                }
                cur.push(b);
                if b_cut {
                    out.push(std::mem::take(&mut cur));
                }
            }
            None => {
                if cur.len() >= 2 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() >= 2 {
        out.push(cur);
    }
    out
}

/// The visible part of segment `p`-`q` and whether each end was cut.
fn clip_segment(
    p: Vector2<f64>,
    q: Vector2<f64>,
    r: &Rect,
) -> Option<(Vector2<f64>, Vector2<f64>, bool, bool)> {
    let d = q - p;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (den, num) in [
        (-d.x, p.x - r.x0),
        (d.x, r.x1 - p.x),
        (-d.y, p.y - r.y0),
        (d.y, r.y1 - p.y),
    ] {
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
        } else {
            let t = num / den;
            if den < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    Some((p + d * t0, p + d * t1, t0 > 0.0, t1 < 1.0))
}

/// Closed polygon (first point repeated last) of the `k`-sigma ellipse of a 2x2 position
/// covariance about `mean`, with `n` vertices. `Err` with a message when the covariance is
/// not symmetric positive semi-definite.
pub fn covariance_ellipse(
    mean: Vector2<f64>,
    cov: &Matrix2<f64>,
    k: f64,
    n: usize,
) -> Result<Vec<Vector2<f64>>, String> {
    if cov.iter().any(|v| !v.is_finite()) || !mean.iter().all(|v| v.is_finite()) {
        return Err("covariance and mean must be finite".to_string());
    }
    let (a, b, c) = (cov[(0, 0)], cov[(0, 1)], cov[(1, 1)]);
    let scale = a.abs().max(c.abs()).max(f64::MIN_POSITIVE);
    if (cov[(0, 1)] - cov[(1, 0)]).abs() > 1e-9 * scale {
        return Err(format!(
            "covariance is not symmetric (P_xy = {}, P_yx = {})",
            cov[(0, 1)],
            cov[(1, 0)]
        ));
    }
    // Eigenvalues of [[a, b], [b, c]] in closed form; theta is the major axis direction.
    let mid = 0.5 * (a + c);
    let rad = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let (l1, l2) = (mid + rad, mid - rad);
    if l2 < -1e-9 * scale {
        return Err(format!(
            "covariance is not positive semi-definite (eigenvalues {l1:.6e}, {l2:.6e} m^2)"
        ));
    }
    let theta = 0.5 * (2.0 * b).atan2(a - c);
    let (s1, s2) = (k * l1.max(0.0).sqrt(), k * l2.max(0.0).sqrt());
    let (st, ct) = theta.sin_cos();
    let n = n.max(8);
    let mut pts: Vec<Vector2<f64>> = (0..n)
        .map(|i| {
            let u = std::f64::consts::TAU * i as f64 / n as f64;
            let (su, cu) = u.sin_cos();
            let (ex, ey) = (s1 * cu, s2 * su);
            mean + Vector2::new(ct * ex - st * ey, st * ex + ct * ey)
        })
        .collect();
    pts.push(pts[0]);
    Ok(pts)
}

/// A logarithmic axis range covering `[lo, hi]` (both > 0), widened to the nearest 1, 2 or
/// 5 times a power of ten below and above.
pub fn log_range(lo: f64, hi: f64) -> (f64, f64) {
    let (lo, hi) = if lo > 0.0 && hi >= lo {
        (lo, hi)
    } else {
        (1.0, 10.0)
    };
    let down = |v: f64| {
        let p = 10f64.powf(v.log10().floor());
        [5.0, 2.0, 1.0]
            .iter()
            .map(|m| m * p)
            .find(|c| *c <= v * (1.0 + 1e-12))
            .unwrap_or(p)
    };
    let up = |v: f64| {
        let p = 10f64.powf(v.log10().floor());
        [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * p)
            .find(|c| *c >= v * (1.0 - 1e-12))
            .unwrap_or(10.0 * p)
    };
    let (a, mut b) = (down(lo), up(hi));
    if b <= a {
        b = a * 10.0;
    }
    (a, b)
}

/// Tick values of a logarithmic axis over `[lo, hi]`: 1, 2 and 5 times the powers of ten
/// when the range spans at most three and a half decades, the powers of ten alone beyond.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Vec::new();
    }
    let mantissas: &[f64] = if hi / lo <= 10f64.powf(3.5) {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0]
    };
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let mut out = Vec::new();
    for k in k0..=k1 {
        let p = 10f64.powi(k);
        for m in mantissas {
            let v = m * p;
            if v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12) {
                out.push(v);
            }
        }
    }
    out
}

/// Formats an axis value compactly: up to 6 significant digits, no trailing zeros, no `-0`.
pub fn tick_label(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return "0".to_string();
    }
    let a = v.abs();
    if !(1e-4..1e6).contains(&a) {
        let s = format!("{v:.2e}");
        // "1.00e4" -> "1e4"
        return match s.split_once('e') {
            Some((m, e)) => {
                let m = m.trim_end_matches('0').trim_end_matches('.');
                format!("{m}e{e}")
            }
            None => s,
        };
    }
    let decimals = (5 - a.log10().floor() as i32).clamp(0, 9) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".to_string() } else { s }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    const R: Rect = Rect {
        x0: 0.0,
        x1: 10.0,
        y0: 0.0,
        y1: 10.0,
    };

    #[test]
    fn clipping_keeps_inside_cuts_crossings_and_splits_excursions() {
        // Wholly inside: unchanged.
        let inside = [v(1.0, 1.0), v(5.0, 5.0), v(9.0, 2.0)];
        assert_eq!(clip_polyline(&inside, &R), vec![inside.to_vec()]);
        // Wholly outside.
        assert!(clip_polyline(&[v(-5.0, -1.0), v(-1.0, -5.0)], &R).is_empty());
        // Leaves and comes back: two pieces, cut on the boundary.
        let out = clip_polyline(&[v(5.0, 5.0), v(15.0, 5.0), v(15.0, 8.0), v(5.0, 8.0)], &R);
        assert_eq!(out.len(), 2);
        assert_eq!(out[0], vec![v(5.0, 5.0), v(10.0, 5.0)]);
        assert_eq!(out[1], vec![v(10.0, 8.0), v(5.0, 8.0)]);
        // Crosses the whole rectangle.
        let out = clip_polyline(&[v(-10.0, 5.0), v(20.0, 5.0)], &R);
        assert_eq!(out, vec![vec![v(0.0, 5.0), v(10.0, 5.0)]]);
    }

    #[test]
    fn ellipse_axes_follow_the_covariance() {
        // Diagonal: semi-axes 2 sigma along x and y.
        let e =
            covariance_ellipse(v(1.0, 2.0), &Matrix2::new(9.0, 0.0, 0.0, 4.0), 2.0, 64).unwrap();
        assert_eq!(e.first(), e.last());
        let max_dx = e.iter().map(|p| (p.x - 1.0).abs()).fold(0.0, f64::max);
        let max_dy = e.iter().map(|p| (p.y - 2.0).abs()).fold(0.0, f64::max);
        assert!((max_dx - 6.0).abs() < 1e-9 && (max_dy - 4.0).abs() < 1e-9);
        // Rotated by 45 deg: variance 5 +- 4 along the diagonals; every vertex satisfies
        // d^T P^-1 d = k^2.
        let p = Matrix2::new(5.0, 4.0, 4.0, 5.0);
        let pinv = p.try_inverse().unwrap();
        for q in covariance_ellipse(v(0.0, 0.0), &p, 2.0, 36).unwrap() {
            let m = (q.transpose() * pinv * q)[(0, 0)];
            assert!((m - 4.0).abs() < 1e-9, "{m}");
        }
        // Not PSD, not symmetric, not finite.
        assert!(
            covariance_ellipse(v(0.0, 0.0), &Matrix2::new(1.0, 2.0, 2.0, 1.0), 2.0, 8).is_err()
        );
        assert!(
            covariance_ellipse(v(0.0, 0.0), &Matrix2::new(1.0, 0.5, 0.0, 1.0), 2.0, 8).is_err()
        );
        assert!(
            covariance_ellipse(v(0.0, 0.0), &Matrix2::new(f64::NAN, 0.0, 0.0, 1.0), 2.0, 8)
                .is_err()
        );
    }

    #[test]
    fn equal_scale_ranges_have_the_pixel_aspect() {
        let r = Rect {
            x0: -1.0,
            x1: 5.0,
            y0: -2.0,
            y1: 1.0,
        };
        for (w, h) in [(800, 400), (400, 800), (600, 600), (1000, 300)] {
            let f = fit_equal_scale(&r, w, h);
            let (sx, sy) = (f.width() / f64::from(w), f.height() / f64::from(h));
            assert!((sx - sy).abs() < 1e-12 * sx, "{w}x{h}: {sx} vs {sy}");
            assert!(f.x0 <= r.x0 && f.x1 >= r.x1 && f.y0 <= r.y0 && f.y1 >= r.y1);
        }
    }

    #[test]
    fn log_ranges_and_tick_labels() {
        assert_eq!(log_range(37.0, 1800.0), (20.0, 2000.0));
        assert_eq!(log_range(1.0, 10.0), (1.0, 10.0));
        assert_eq!(log_range(3.3, 4.6), (2.0, 5.0));
        assert_eq!(
            log_ticks(2.0, 100.0),
            vec![2.0, 5.0, 10.0, 20.0, 50.0, 100.0]
        );
        assert_eq!(
            log_ticks(1.0, 1e6),
            vec![1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6]
        );
        assert!(log_ticks(0.0, 1.0).is_empty());
        assert_eq!(tick_label(2.0), "2");
        assert_eq!(tick_label(0.5), "0.5");
        assert_eq!(tick_label(-0.000_000_000_1), "-1e-10");
        assert_eq!(tick_label(1500.0), "1500");
        assert_eq!(tick_label(0.1 + 0.2), "0.3");
        assert_eq!(tick_label(2e6), "2e6");
    }
}
