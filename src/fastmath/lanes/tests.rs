//! Both [`Lanes`] implementations against the scalar operations, bit for bit.

use super::*;

/// Awkward `f64`s: signed zeros, subnormals, infinities, NaN, values either side of the
/// atan2 branch points, and random bit patterns and magnitudes.
fn values() -> Vec<f64> {
    let mut v = crate::fastmath::atan2_specials().to_vec();
    v.extend([1e-150, 1e150]);
    let mut s: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    for i in 0..3000 {
        let r = 10f64.powf(((i % 61) as f64 - 30.0) / 3.0);
        let u = (next() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        v.push(r * u);
        v.push(f64::from_bits(next()));
    }
    v
}

/// Every pair `(a, b)` of [`values`] as lane 0 and lane 1 arguments, shifted so that each
/// lane sees every value against many others.
fn pairs() -> Vec<([f64; 2], [f64; 2])> {
    let v = values();
    let n = v.len();
    let mut out = Vec::new();
    for shift in [0, 1, 7, 18, 1001] {
        for i in 0..n {
            let j = (i + shift) % n;
            let k = (i * 31 + 5) % n;
            out.push(([v[i], v[j]], [v[k], v[(k + shift + 3) % n]]));
        }
    }
    out
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Each operation of `L` against the scalar one in each lane.
fn check_ops<L: Lanes>() {
    for (a, b) in pairs() {
        let (x, y) = (L::new(a[0], a[1]), L::new(b[0], b[1]));
        for l in 0..2 {
            let (p, q) = (a[l], b[l]);
            let lane = |v: L| v.to_array()[l];
            let bit = |m: L::Mask| m.bits() & (1 << l) != 0;
            assert!(same(lane(x + y), p + q), "{p:e} + {q:e}");
            assert!(same(lane(x - y), p - q), "{p:e} - {q:e}");
            assert!(same(lane(x * y), p * q), "{p:e} * {q:e}");
            assert!(same(lane(x / y), p / q), "{p:e} / {q:e}");
            assert!(same(lane(x.sqrt()), p.sqrt()), "sqrt {p:e}");
            assert!(same(lane(x.abs()), p.abs()), "abs {p:e}");
            if !p.is_nan() {
                assert!(same(lane(x.signum()), p.signum()), "signum {p:e}");
            }
            let neg = if q.is_sign_negative() { -p } else { p };
            assert!(same(lane(x.neg_where_negative(y)), neg));
            assert_eq!(bit(x.lt(y)), p < q);
            assert_eq!(bit(x.le(y)), p <= q);
            assert_eq!(bit(x.gt(y)), p > q);
            assert_eq!(bit(x.eq(y)), p == q);
            assert_eq!(
                bit(!x.lt(y)),
                p.partial_cmp(&q) != Some(std::cmp::Ordering::Less)
            );
            assert_eq!(bit(x.lt(y) & x.eq(y)), p < q && p == q);
            assert_eq!(bit(x.lt(y) | x.eq(y)), p <= q);
            let sel = L::select(x.lt(y), x, y);
            assert!(same(lane(sel), if p < q { p } else { q }));
            assert!(same(lane(L::splat(p)), p) && same(x.to_array()[l], p));
        }
        let (mut s0, mut s1) = (0.0, 0.0);
        x.store(&mut s0, &mut s1);
        assert!(same(s0, a[0]) && same(s1, a[1]));
        let m = x.lt(y);
        assert_eq!(m.all(), a[0] < b[0] && a[1] < b[1]);
    }
}

/// [`atan2_lanes`] of `L` against the scalar [`crate::fastmath::atan2`].
fn check_atan2<L: Lanes>() {
    use crate::fastmath::atan2;
    let mut checked = 0;
    for (y, x) in pairs() {
        let got = atan2_lanes(L::new(y[0], y[1]), L::new(x[0], x[1])).to_array();
        for l in 0..2 {
            let want = atan2(y[l], x[l]);
            assert!(
                same(got[l], want),
                "atan2({:e}, {:e}) lane {l}: {:e} vs {:e}",
                y[l],
                x[l],
                got[l],
                want
            );
            checked += 1;
        }
    }
    assert!(checked > 50_000);
}

#[test]
fn portable_lanes_are_the_scalar_operations() {
    check_ops::<F2>();
}

#[test]
fn best_lanes_are_the_scalar_operations() {
    check_ops::<Best>();
}

#[test]
fn portable_atan2_lanes_match_scalar_bit_for_bit() {
    check_atan2::<F2>();
}

#[test]
fn best_atan2_lanes_match_scalar_bit_for_bit() {
    check_atan2::<Best>();
}
