//! The loops of the line-array particle filter ([`super::cones`]) over its structure of
//! arrays: the folded cone log-likelihood of every particle (3-D cone by the branch-free
//! [`atan2_lane`], `exp` by [`exp_neg`], `ln` by [`ln_lane`]), the sums behind the
//! predicted-cone moments, the correlated Gaussian move of a block of particles, and
//! systematic resampling that keeps the particles of each side contiguous. Every loop is
//! branch-free over plain slices, so that the compiler vectorises it (the callers compile
//! them a second time with AVX2 enabled and choose at run time, as the bearing path does).

use super::super::state::StateMatrix;
use super::cloud::{atan2_lane, exp_neg};

/// `ln x` for a positive normal `x` (no zero, subnormal, infinity or NaN: the callers
/// guarantee it), branch-free: `x = 2^e m` with `m` in `[sqrt(1/2), sqrt 2)`, `ln m = 2
/// atanh(f) = 2 (f + f^3/3 + ... + f^19/19)`, `f = (m - 1) / (m + 1)`, `|f| <= 0.1716`
/// (first omitted term `2 f^21 / 21` below `3e-17` of the sum), and `e ln 2` with fdlibm's
/// two-part `ln 2` (its high part has 32 significant bits, so `e LN2_HI` is exact). Within a
/// few ulp of `f64::ln` (tested).
#[inline(always)]
pub(crate) fn ln_lane(x: f64) -> f64 {
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    let bits = x.to_bits();
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let big = m > std::f64::consts::SQRT_2;
    let m = if big { 0.5 * m } else { m };
    let e = ((bits >> 52) as i64 - if big { 1022 } else { 1023 }) as f64;
    let f = (m - 1.0) / (m + 1.0);
    let f2 = f * f;
    // sum_k f2^k / (2k + 1), k = 0..9, by Estrin's scheme.
    const C: [f64; 10] = [
        1.0,
        1.0 / 3.0,
        1.0 / 5.0,
        1.0 / 7.0,
        1.0 / 9.0,
        1.0 / 11.0,
        1.0 / 13.0,
        1.0 / 15.0,
        1.0 / 17.0,
        1.0 / 19.0,
    ];
    let f4 = f2 * f2;
    let f8 = f4 * f4;
    let q: [f64; 5] = std::array::from_fn(|i| C[2 * i] + C[2 * i + 1] * f2);
    let p = (q[0] + q[1] * f4) + (q[2] + q[3] * f4) * f8 + q[4] * (f8 * f8);
    e * LN2_HI + (e * LN2_LO + 2.0 * f * p)
}

/// The cone geometry of one sample in the axis frame: unit 3-D axis `a`, the acoustic
/// centre `(s_x, s_y)` and the target's depth below it `dz` (the line of sight to a particle
/// is `d = (x - s_x, y - s_y, dz)`), and the measured cone `z`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ConeSample {
    pub(crate) axis: [f64; 3],
    pub(crate) sensor: [f64; 2],
    pub(crate) dz: f64,
    pub(crate) z: f64,
}

/// The noise law in the form the loop uses: `sd(beta) = sd` (constant), or `sd(beta) = sd /
/// max(sin beta, sin_min)` with `sin_min = sd_u / cap` (constant in `cos beta`, capped).
#[derive(Debug, Clone, Copy)]
pub(crate) enum LoopLaw {
    /// Constant standard deviation `sd` rad.
    Constant { sd: f64 },
    /// `sd / max(sin beta, sin_min)`.
    Cosine { sd: f64, sin_min: f64 },
}

/// For every particle `i`: the residual `res[i] = z - beta_i` and the log-likelihood
/// `ll[i] = ln p(z | beta_i)` of the folded Gaussian up to a constant common to all
/// particles (module documentation of [`super::cones`]): with `s = sd(beta_i)`,
///
/// ```text
/// ln p = -(z - beta)^2 / (2 s^2) - ln s + ln(1 + e^(-2 z beta / s^2) + e^(-2 (pi - z)(pi - beta) / s^2))
/// ```
///
/// (the three preimages' exponents relative to the first, which is the largest for `z,
/// beta` in `[0, pi]`), `- ln s` kept only for the law that varies with `beta`.
/// `beta_i = atan2(|a x d|, a . d)` and `sin beta_i = |a x d| / |d|` (`0` for a particle at
/// the acoustic centre).
#[inline(always)]
pub(crate) fn cone_log_likelihood(
    c: &ConeSample,
    law: LoopLaw,
    x: &[f64],
    y: &[f64],
    res: &mut [f64],
    ll: &mut [f64],
) {
    use std::f64::consts::PI;
    let [ax, ay, az] = c.axis;
    let [sx, sy] = c.sensor;
    let (dz, z) = (c.dz, c.z);
    let n = x.len();
    let (y, res, ll) = (&y[..n], &mut res[..n], &mut ll[..n]);
    let (cosine, sd, sin_min) = match law {
        LoopLaw::Constant { sd } => (false, sd, 0.0),
        LoopLaw::Cosine { sd, sin_min } => (true, sd, sin_min),
    };
    let (pz, inv_c) = (PI - z, 1.0 / sd);
    for i in 0..n {
        let dx = x[i] - sx;
        let dy = y[i] - sy;
        let cx = ay * dz - az * dy;
        let cy = az * dx - ax * dz;
        let cz = ax * dy - ay * dx;
        let cr = (cx * cx + cy * cy + cz * cz).sqrt();
        let dot = ax * dx + ay * dy + az * dz;
        let beta = atan2_lane(cr, dot);
        let (inv_s, ln_s) = if cosine {
            let r = (cr * cr + dot * dot).sqrt();
            let sin_b = if r > 0.0 { cr / r } else { 0.0 };
            let sc = if sin_b > sin_min { sin_b } else { sin_min };
            // s = sd / sc: 1 / s = sc / sd, ln s = ln sd - ln sc (ln sd dropped: common).
            (sc * inv_c, -ln_lane(sc))
        } else {
            (inv_c, 0.0)
        };
        let r = z - beta;
        let a = r * inv_s;
        let i2 = inv_s * inv_s;
        let t = exp_neg(-2.0 * z * beta * i2) + exp_neg(-2.0 * pz * (PI - beta) * i2);
        res[i] = r;
        ll[i] = -0.5 * a * a - ln_s + ln_lane(1.0 + t);
    }
}

/// `max_i (l_i + s ll_i)` with four running maxima (NaN-free input).
#[inline(always)]
pub(crate) fn max_tempered(l: &[f64], ll: &[f64], s: f64) -> f64 {
    let mut acc = [f64::NEG_INFINITY; 4];
    let (cl, cll) = (l.chunks_exact(4), ll.chunks_exact(4));
    let (rl, rll) = (cl.remainder(), cll.remainder());
    for (a, b) in cl.zip(cll) {
        for k in 0..4 {
            let v = a[k] + s * b[k];
            acc[k] = if v > acc[k] { v } else { acc[k] };
        }
    }
    let m = acc[0].max(acc[1]).max(acc[2].max(acc[3]));
    rl.iter().zip(rll).fold(m, |m, (a, b)| m.max(a + s * b))
}

/// The effective sample size `(sum v)^2 / sum v^2` of the weights
/// `v_i = exp(l_i + s ll_i - max)` (the set's log-weights `l` with the log-likelihoods `ll`
/// tempered by `s`), without storing them.
#[inline(always)]
pub(crate) fn tempered_ess(l: &[f64], ll: &[f64], s: f64) -> f64 {
    let m = max_tempered(l, ll, s);
    let (mut a1, mut a2) = ([0.0f64; 4], [0.0f64; 4]);
    let (cl, cll) = (l.chunks_exact(4), ll.chunks_exact(4));
    let (rl, rll) = (cl.remainder(), cll.remainder());
    for (a, b) in cl.zip(cll) {
        for k in 0..4 {
            let v = exp_neg(a[k] + s * b[k] - m);
            a1[k] += v;
            a2[k] += v * v;
        }
    }
    let (mut t1, mut t2) = (0.0, 0.0);
    for (a, b) in rl.iter().zip(rll) {
        let v = exp_neg(a + s * b - m);
        t1 += v;
        t2 += v * v;
    }
    let s1 = (a1[0] + a1[1]) + (a1[2] + a1[3]) + t1;
    let s2 = (a2[0] + a2[1]) + (a2[2] + a2[3]) + t2;
    s1 * s1 / s2
}

/// `x^i += L e^i` for the particles of the block (`cols` its four columns, `e` the block's
/// four columns of normals), `L` lower triangular.
#[inline(always)]
pub(crate) fn add_correlated(cols: [&mut [f64]; 4], e: [&[f32]; 4], l: &StateMatrix) {
    let [x, y, vx, vy] = cols;
    let n = x.len();
    let (y, vx, vy) = (&mut y[..n], &mut vx[..n], &mut vy[..n]);
    let (e0, e1, e2, e3) = (&e[0][..n], &e[1][..n], &e[2][..n], &e[3][..n]);
    let (l00, l10, l11) = (l[(0, 0)], l[(1, 0)], l[(1, 1)]);
    let (l20, l21, l22) = (l[(2, 0)], l[(2, 1)], l[(2, 2)]);
    let (l30, l31, l32, l33) = (l[(3, 0)], l[(3, 1)], l[(3, 2)], l[(3, 3)]);
    for i in 0..n {
        let (a, b, c, d) = (
            f64::from(e0[i]),
            f64::from(e1[i]),
            f64::from(e2[i]),
            f64::from(e3[i]),
        );
        x[i] += l00 * a;
        y[i] += l10 * a + l11 * b;
        vx[i] += l20 * a + l21 * b + l22 * c;
        vy[i] += l30 * a + l31 * b + l32 * c + l33 * d;
    }
}

/// Systematic resampling (Kitagawa 1996) of the set `cols` with normalised weights `w` and
/// the uniform `shift` in `[0, 1)`, into `out` (the same layout), branch-free as in the
/// bearing path: the copies of particle `j` end at `e_j = ceil(N C_j - shift)` (clamped to
/// `[0, N]`, `C_j` the cumulative weight), and the `k`-th new particle is `#{j : e_j <= k}`
/// (a running sum of `marks`). The new set is in the order of the old one, so the particles
/// `0 .. split` (port) are copied to `0 .. e_(split - 1)`: returns the new split.
#[inline(always)]
pub(crate) fn resample_split(
    cols: [&[f64]; 4],
    w: &[f64],
    shift: f64,
    split: usize,
    marks: &mut [u32],
    out: [&mut [f64]; 4],
) -> usize {
    let n = w.len();
    let nf = n as f64;
    marks[..=n].fill(0);
    let mut cum = 0.0;
    let mut end_port = 0u32;
    for (j, &wj) in w.iter().enumerate() {
        cum += wj;
        let y = (cum * nf - shift).clamp(0.0, nf);
        let t = y as u32;
        let e = t + u32::from((t as f64) < y);
        marks[e as usize] += 1;
        if j + 1 == split {
            end_port = e;
        }
    }
    let [ox, oy, ovx, ovy] = out;
    let mut j = 0u32;
    let last = (n - 1) as u32;
    for (k, &m) in marks[..n].iter().enumerate() {
        j += m;
        let i = j.min(last) as usize;
        ox[k] = cols[0][i];
        oy[k] = cols[1][i];
        ovx[k] = cols[2][i];
        ovy[k] = cols[3][i];
    }
    if split == 0 {
        0
    } else if split >= n {
        n
    } else {
        (end_port as usize).min(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_lane_matches_std() {
        let mut worst = 0.0f64;
        let mut x = 1e-300f64;
        while x < 1e300 {
            for f in [1.0, 1.1, 1.3, 1.41, 1.42, 1.7, 1.99] {
                let v = x * f;
                let (a, b) = (ln_lane(v), v.ln());
                worst = worst.max((a - b).abs() / b.abs().max(1.0));
            }
            x *= 7.3;
        }
        for k in 0..=2000 {
            let v = 1.0 + k as f64 / 1000.0; // ln(1 + t), t in [0, 2]
            let (a, b) = (ln_lane(v), v.ln());
            worst = worst.max((a - b).abs() / b.abs().max(1e-300));
        }
        // A few ulp (2^-52 = 2.2e-16) relative.
        assert!(worst < 1e-15, "worst relative error {worst:e}");
        assert_eq!(ln_lane(1.0), 0.0);
    }

    /// The loop's log-likelihood against the folded density of `super::super::cones`
    /// evaluated with the library's cone and noise law, up to one constant.
    #[test]
    fn the_loop_likelihood_is_the_folded_density() {
        use super::super::cones::folded_log_likelihood;
        use crate::sensor::{SensorPose, cone_geometry};
        use crate::tracking::ConeNoise;
        use nalgebra::Vector2;
        let pose = SensorPose {
            t: 0.0,
            position: Vector2::new(10.0, -20.0),
            heading: 0.3,
            depth: 150.0,
            pitch: 0.05,
        };
        let axis = pose.axis();
        for (noise, law) in [
            (
                ConeNoise::Constant { sd_rad: 0.03 },
                LoopLaw::Constant { sd: 0.03 },
            ),
            (
                ConeNoise::Cosine {
                    sd_u: 0.026,
                    cap_rad: 0.17,
                },
                LoopLaw::Cosine {
                    sd: 0.026,
                    sin_min: 0.026 / 0.17,
                },
            ),
        ] {
            let pts: Vec<(f64, f64)> = (0..37)
                .map(|k| {
                    let b = k as f64 * 0.17;
                    (3000.0 * b.cos() + 10.0, 2500.0 * b.sin() - 20.0)
                })
                .collect();
            let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
            let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
            for z in [0.01, 0.4, 1.5, 2.9, 3.13] {
                let c = ConeSample {
                    axis: [axis.x, axis.y, axis.z],
                    sensor: [10.0, -20.0],
                    dz: -150.0,
                    z,
                };
                let (mut res, mut ll) = (vec![0.0; 37], vec![0.0; 37]);
                cone_log_likelihood(&c, law, &x, &y, &mut res, &mut ll);
                let mut offset = None;
                for i in 0..37 {
                    let beta = cone_geometry(&pose, &Vector2::new(x[i], y[i]), 0.0);
                    assert!((res[i] - (z - beta)).abs() < 1e-14, "residual {i}");
                    let exact = folded_log_likelihood(z, beta, noise.sd_at(beta));
                    let d = ll[i] - exact;
                    let o = *offset.get_or_insert(d);
                    assert!(
                        (d - o).abs() < 1e-9 * (1.0 + exact.abs()),
                        "{noise:?} z {z} particle {i}: {} against {exact}",
                        ll[i]
                    );
                }
            }
        }
    }

    #[test]
    fn resampling_keeps_the_sides_contiguous() {
        let n = 64;
        let w: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13 + 1) as f64).collect();
        let t: f64 = w.iter().sum();
        let w: Vec<f64> = w.iter().map(|v| v / t).collect();
        let src: Vec<f64> = (0..n).map(|i| i as f64).collect();
        for split in [0, 1, 20, 63, 64] {
            for shift in [0.0, 0.3, 0.999] {
                let mut marks = vec![0u32; n + 1];
                let mut out = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
                let [a, b, c, d] = &mut out;
                let s = resample_split(
                    [&src, &src, &src, &src],
                    &w,
                    shift,
                    split,
                    &mut marks,
                    [a, b, c, d],
                );
                // Every copy of a port particle (index < split) comes first.
                for (k, v) in out[0].iter().enumerate() {
                    assert_eq!(
                        (*v as usize) < split,
                        k < s,
                        "split {split} shift {shift} k {k}"
                    );
                }
                assert!(out[0].windows(2).all(|p| p[0] <= p[1]));
            }
        }
    }
}
