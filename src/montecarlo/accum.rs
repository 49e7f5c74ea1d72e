//! Order-independent accumulation of Monte Carlo statistics.
//!
//! A study's results must be bit-identical for any thread count and any split into shards.
//! Floating-point sums depend on their order, so every sum here is kept in **fixed point**:
//! each value is rounded once to a multiple of 2^-FRAC (see [`FixedSum`]) and the integers are
//! added exactly in an `i128`. Integer addition is associative and commutative, so any
//! grouping of the runs (rayon's work stealing, shards on other machines) gives the same
//! bits. The rounding error per value (2^-41 ~ 4.5e-13 of the unit for squared errors) is
//! far below any Monte Carlo standard error.

use std::fmt;

/// An exact sum of values rounded to multiples of `2^-FRAC`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct FixedSum<const FRAC: u32>(pub i128);

/// A single value's fixed-point magnitude must stay below 2^110: 17 bits of headroom in the
/// `i128` (1.3e5 values even at that limit; physical values are many orders smaller). With
/// FRAC = 40 the largest value accepted is 2^70 ~ 1.2e21.
const MAX_BITS: u32 = 110;

impl<const FRAC: u32> FixedSum<FRAC> {
    /// Zero.
    pub const ZERO: Self = FixedSum(0);

    /// Converts `v` to fixed point; `None` when it is not finite or too large to be summed
    /// safely (|v| 2^FRAC >= 2^110, leaving 17 bits, 1.3e5 values at the limit, and far more
    /// at physical magnitudes).
    pub fn quantize(v: f64) -> Option<i128> {
        if !v.is_finite() {
            return None;
        }
        let scaled = v * (2f64).powi(FRAC as i32);
        if scaled.abs() >= (2f64).powi(MAX_BITS as i32) {
            return None;
        }
        Some(scaled.round() as i128)
    }

    /// Adds `v`; returns false (and adds nothing) when `v` cannot be represented.
    pub fn add(&mut self, v: f64) -> bool {
        match Self::quantize(v) {
            Some(q) => {
                self.0 = self.0.saturating_add(q);
                true
            }
            None => false,
        }
    }

    /// Adds another sum.
    pub fn merge(&mut self, other: &Self) {
        self.0 = self.0.saturating_add(other.0);
    }

    /// The sum as a float.
    pub fn value(&self) -> f64 {
        self.0 as f64 / (2f64).powi(FRAC as i32)
    }
}

impl<const FRAC: u32> fmt::Display for FixedSum<FRAC> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

impl<const FRAC: u32> std::str::FromStr for FixedSum<FRAC> {
    type Err = std::num::ParseIntError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        s.parse::<i128>().map(FixedSum)
    }
}

/// Sums of errors and consistency statistics (fraction bits 40: resolution 9e-13).
pub type ErrSum = FixedSum<40>;

/// Sums of Fisher-information entries, which are small numbers in m^-2 (fraction bits 80:
/// resolution 8e-25, and room for 2^30 values of magnitude up to 2^17).
pub type InfoSum = FixedSum<80>;

/// Sums of probabilities (the line-array study's posterior of the true side, in `[0, 1]`;
/// fraction bits 80: resolution 8e-25, far below the 1.1e-16 of an `f64` near 1/2, and
/// room for 2^47 ~ 1.4e14 values of at most 1 before the `i128` could overflow).
pub type ProbSum = FixedSum<80>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_are_order_independent_and_exact() {
        let vals: Vec<f64> = (0..1000)
            .map(|i| ((i as f64) * 0.731).sin() * 1e3 + 1e-7)
            .collect();
        let mut a = ErrSum::ZERO;
        for v in &vals {
            assert!(a.add(*v));
        }
        let mut b = ErrSum::ZERO;
        for v in vals.iter().rev() {
            b.add(*v);
        }
        // Split into three chunks and merge in another order.
        let mut parts = [ErrSum::ZERO; 3];
        for (i, v) in vals.iter().enumerate() {
            parts[i % 3].add(*v);
        }
        let mut c = parts[2];
        c.merge(&parts[0]);
        c.merge(&parts[1]);
        assert_eq!(a, b);
        assert_eq!(a, c);
        let float: f64 = vals.iter().sum();
        // Each value carries at most 2^-41 of rounding: 1000 of them stay below 1e-9.
        assert!((a.value() - float).abs() < 1e-9);
    }

    #[test]
    fn refuses_non_finite_and_huge_values() {
        let mut s = ErrSum::ZERO;
        assert!(!s.add(f64::NAN));
        assert!(!s.add(f64::INFINITY));
        assert!(!s.add(1e30));
        assert!(s.add(1e20));
        assert_eq!("123".parse::<ErrSum>().unwrap().0, 123);
    }
}
