//! Fast, accurate elementary functions for the hot loops (the cable right-hand side, the
//! filters' bearing predictions), where the C library's correctly rounded routines were a
//! third of the time. Each agrees with the standard library to a couple of units in the last
//! place (tested over millions of arguments) and falls back to it outside its range.
//! [`atan2_many`] is [`atan2`] over slices, four lanes at a time with AVX2 where the
//! processor has it, with the scalar function's bits.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI};

mod batch;
pub mod lanes;
pub use batch::{atan2_many, atan2_many_portable};

/// `(sin x, cos x)` for the hot loop: reduction by multiples of pi/2 with a two-part
/// Cody-Waite split of pi/2, then Taylor polynomials on [-pi/4, pi/4] (through x^15 for sin,
/// x^16 for cos; the first omitted terms are below 5e-17 there). Agrees with the standard
/// library to a few ulp for |x| < 1e5 (link angles are a few radians); falls back to it
/// beyond. About four times cheaper than `f64::sin_cos`, which was a third of the
/// right-hand side.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= 1e5 {
        return x.sin_cos();
    }
    // pi/2 = P1 + P2 + O(4e-27): P1 has 33 significant bits, so q P1 is exact for
    // |q| < 2^20, and the split's residual times q stays below 1e-21 for |x| < 1e5.
    const P1: f64 = 1.570_796_326_734_125_614_166_259_765_625;
    const P2: f64 = 6.077_100_506_506_192e-11;
    // Round to nearest by the 1.5 * 2^52 trick (exact for |t| < 2^51; `f64::round` is a
    // software routine on baseline x86-64).
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    let q = (x * std::f64::consts::FRAC_2_PI + MAGIC) - MAGIC;
    let r = (x - q * P1) - q * P2;
    let r2 = r * r;
    // sin r = r (1 - r^2/3! + r^4/5! - ...), cos r = 1 - r^2/2! + r^4/4! - ...
    let sp = -r2 / 1_307_674_368_000.0 + 1.0 / 6_227_020_800.0;
    let sp = r2 * sp + -1.0 / 39_916_800.0;
    let sp = r2 * sp + 1.0 / 362_880.0;
    let sp = r2 * sp + -1.0 / 5040.0;
    let sp = r2 * sp + 1.0 / 120.0;
    let sp = r2 * sp + -1.0 / 6.0;
    let sn = r * r2 * sp + r;
    let cp = r2 * 1.0 / 20_922_789_888_000.0 + -1.0 / 87_178_291_200.0;
    let cp = r2 * cp + 1.0 / 479_001_600.0;
    let cp = r2 * cp + -1.0 / 3_628_800.0;
    let cp = r2 * cp + 1.0 / 40_320.0;
    let cp = r2 * cp + -1.0 / 720.0;
    let cp = r2 * cp + 1.0 / 24.0;
    let cs = r2 * r2 * cp + (1.0 - 0.5 * r2);
    match (q as i64).rem_euclid(4) {
        0 => (sn, cs),
        1 => (cs, -sn),
        2 => (-sn, -cs),
        _ => (-cs, sn),
    }
}

/// `sqrt 3`, of [`atan2`]'s reduction (shared with its batch and lane forms).
pub(crate) const ATAN_SQRT3: f64 = 1.732_050_807_568_877_2;

/// `tan(pi/12)`, where [`atan2`]'s reduction starts (shared with its batch and lane forms).
pub(crate) const ATAN_TAN_PI_12: f64 = 0.267_949_192_431_122_7;

/// The coefficients of [`atan2`]'s Horner chain in `u^2`, in the order it uses them: `1/25`,
/// then `(-1)^k / (2k + 1)` for `k = 11` down to `0` (shared with its batch and lane forms,
/// which must use the same values in the same order).
pub(crate) const ATAN_HORNER: [f64; 13] = atan_horner();

const fn atan_horner() -> [f64; 13] {
    let mut c = [1.0 / 25.0; 13];
    let mut i = 1;
    while i < 13 {
        let k = 12 - i;
        let v = 1.0 / (2 * k + 1) as f64;
        c[i] = if k % 2 == 0 { v } else { -v };
        i += 1;
    }
    c
}

/// `atan2(y, x)` in (-pi, pi]: octant reduction to `t = min(|x|, |y|) / max(|x|, |y|)` in
/// [0, 1], then `atan t = pi/6 + atan((sqrt 3 t - 1) / (sqrt 3 + t))` for
/// `t > tan(pi/12)`, leaving `|u| <= 2 - sqrt 3 = 0.268`, where the Taylor series through
/// `u^25` is exact to 1.3e-17 (the first omitted term `u^27/27`). Signed zeros, infinities
/// and NaN go to the standard library.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    if !(ax < f64::INFINITY && ay < f64::INFINITY) || (ax == 0.0 && ay == 0.0) {
        return y.atan2(x);
    }
    let swap = ay > ax;
    let t = if swap { ax / ay } else { ay / ax };
    let (u, base) = if t > ATAN_TAN_PI_12 {
        ((t * ATAN_SQRT3 - 1.0) / (t + ATAN_SQRT3), FRAC_PI_6)
    } else {
        (t, 0.0)
    };
    let u2 = u * u;
    // atan u = u (1 - u^2/3 + u^4/5 - ... + u^24/25), Horner in u^2.
    let mut p = ATAN_HORNER[0];
    for &c in &ATAN_HORNER[1..] {
        p = c + u2 * p;
    }
    let mut a = base + u * p;
    if swap {
        a = FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = PI - a;
    }
    if y.is_sign_negative() { -a } else { a }
}

/// Awkward arguments for the tests of [`atan2`] and its batch and lane forms: signed zeros,
/// +-1, either side of the `tan(pi/12)` cut, the smallest normal and subnormals, the largest
/// finite value, infinities, NaN and two ordinary magnitudes.
#[cfg(test)]
pub(crate) fn atan2_specials() -> [f64; 16] {
    let t12 = 0.267_949_192_431_122_7f64;
    [
        0.0,
        -0.0,
        1.0,
        -1.0,
        t12,
        f64::from_bits(t12.to_bits() + 1),
        f64::from_bits(t12.to_bits() - 1),
        f64::MIN_POSITIVE,
        5e-324,
        -5e-324,
        f64::MAX,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        1e300,
        -3.5,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_sin_cos_matches_std() {
        let mut worst = 0.0f64;
        for i in -200_000..=200_000 {
            let x = i as f64 * 1.234_567e-4 * 7.0;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        assert!(worst < 4e-16, "worst {worst}");
        assert!(sin_cos(f64::NAN).0.is_nan());
    }

    #[test]
    fn fast_atan2_matches_std() {
        // A deterministic scan of directions and magnitudes, plus the axes and diagonals.
        let mut worst = 0.0f64;
        for i in 0..400_000 {
            let ang = -PI + (i as f64 + 0.37) * (2.0 * PI / 400_000.0);
            let r = 10f64.powf(((i % 97) as f64 - 48.0) / 8.0);
            let (y, x) = (r * ang.sin(), r * ang.cos());
            let e = (atan2(y, x) - y.atan2(x)).abs();
            worst = worst.max(e);
        }
        // Two units in the last place of pi.
        assert!(worst <= 9e-16, "worst {worst:e}");
        for (y, x) in [
            (0.0, 1.0),
            (1.0, 0.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (-1.0, 0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (0.0, 0.0),
            (-0.0, -0.0),
            (1.0, f64::INFINITY),
            (f64::NAN, 1.0),
        ] {
            let (a, b) = (atan2(y, x), y.atan2(x));
            assert!(
                a == b || (a.is_nan() && b.is_nan()) || (a - b).abs() < 5e-16,
                "atan2({y}, {x}) = {a} vs {b}"
            );
        }
    }
}
