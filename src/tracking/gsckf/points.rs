//! A scalar measurement evaluated at a batch of points: the GS-CKF's cubature points (nine
//! per nonlinearity measure, twenty-seven per three-way split) in one call, so that the
//! bearing's `atan2` runs four points at a time ([`crate::fastmath::atan2_many`], the same
//! bits as the scalar [`crate::fastmath::atan2`] that [`BearingModel`] uses one point at a
//! time).

use std::f64::consts::PI;

use super::super::bearing::BearingModel;
use super::super::line_array::LineArrayModel;
use super::super::models::MeasurementModel;
use super::super::state::StateVector;
use crate::units;

/// A one-dimensional measurement model that can predict many points at once, with the bits
/// of [`MeasurementModel::predict`] at each.
pub(crate) trait BatchPredict: MeasurementModel<1> {
    /// `out[i] = h(pts[i])` for `i` below the shorter length (`predict` point by point
    /// unless the model has something faster with the same bits).
    #[inline]
    fn predict_many(&self, pts: &[StateVector], out: &mut [f64]) {
        for (o, p) in out.iter_mut().zip(pts) {
            *o = self.predict(p)[0];
        }
    }
}

/// [`units::wrap_pi`] of every element in place, with a single test of the common case
/// that all are already in (-pi, pi] (which the wrap returns unchanged): the bits of the
/// element-by-element wrap.
#[inline(always)]
pub(super) fn wrap_all<const N: usize>(d: &mut [f64; N]) {
    if !all_inside(d) {
        for a in d.iter_mut() {
            *a = units::wrap_pi(*a);
        }
    }
}

/// Whether every element is in (-pi, pi] (false for a NaN): two lanes at a time with SSE2
/// (part of every x86-64 processor, so its run-time check is a constant), element by
/// element otherwise.
#[inline(always)]
fn all_inside<const N: usize>(d: &[f64; N]) -> bool {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("sse2") {
        // SAFETY: the processor supports SSE2 (checked just above).
        return unsafe { all_inside_sse2(d) };
    }
    all_inside_portable(d)
}

/// [`all_inside`] element by element.
#[inline(always)]
fn all_inside_portable(d: &[f64]) -> bool {
    let mut inside = true;
    for &a in d {
        inside &= (a > -PI) & (a <= PI);
    }
    inside
}

/// [`all_inside`] with SSE2: both comparisons are ordered, so a NaN lane fails them.
///
/// # Safety
/// The processor must support SSE2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "sse2")]
#[inline]
unsafe fn all_inside_sse2<const N: usize>(d: &[f64; N]) -> bool {
    use std::arch::x86_64::{
        _mm_and_pd, _mm_cmpgt_pd, _mm_cmple_pd, _mm_movemask_pd, _mm_set_pd, _mm_set1_pd,
    };
    let (lo, hi) = (_mm_set1_pd(-PI), _mm_set1_pd(PI));
    let pairs = d.chunks_exact(2);
    let mut ok = if all_inside_portable(pairs.remainder()) {
        3
    } else {
        0
    };
    for p in pairs {
        let v = _mm_set_pd(p[1], p[0]);
        ok &= _mm_movemask_pd(_mm_and_pd(_mm_cmpgt_pd(v, lo), _mm_cmple_pd(v, hi)));
    }
    ok == 3
}

/// The points a batch holds at most on the stack (the bearing's offsets from the sensor);
/// longer batches go in several.
const CHUNK: usize = 28;

impl BatchPredict for BearingModel {
    /// The offsets `(y - y_s, x - x_s)` exactly as [`BearingModel::predict`] forms them,
    /// then [`crate::fastmath::atan2_many`].
    #[inline]
    fn predict_many(&self, pts: &[StateVector], out: &mut [f64]) {
        for (pc, oc) in pts.chunks(CHUNK).zip(out.chunks_mut(CHUNK)) {
            let n = pc.len().min(oc.len());
            let (mut dy, mut dx) = ([0.0; CHUNK], [0.0; CHUNK]);
            for (i, p) in pc[..n].iter().enumerate() {
                dy[i] = p[1] - self.sensor.y;
                dx[i] = p[0] - self.sensor.x;
            }
            crate::fastmath::atan2_many(&dy[..n], &dx[..n], &mut oc[..n]);
        }
    }
}

/// The conical angle keeps the point-by-point default.
impl BatchPredict for LineArrayModel {}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn wrap_all_is_the_elementwise_wrap() {
        let vals = [
            0.0,
            -0.0,
            PI,
            -PI,
            3.2,
            -3.2,
            7.0,
            -7.0,
            1e-300,
            100.0,
            f64::NAN,
            f64::INFINITY,
        ];
        for (i, &a) in vals.iter().enumerate() {
            for &b in &vals[i..] {
                let mut d = [0.1, a, -2.0, b];
                wrap_all(&mut d);
                for (x, y) in d.iter().zip([0.1, a, -2.0, b]) {
                    let want = units::wrap_pi(y);
                    assert!(x.to_bits() == want.to_bits(), "{a} {b}: {x} vs {want}");
                }
                // An odd length (the element outside the pairs).
                let mut e = [a, 0.5, b];
                wrap_all(&mut e);
                for (x, y) in e.iter().zip([a, 0.5, b]) {
                    assert!(x.to_bits() == units::wrap_pi(y).to_bits(), "{a} {b}");
                }
                let inside = |v: f64| v > -PI && v <= PI;
                let want = inside(a) && inside(b);
                assert_eq!(all_inside(&[a, b]), want, "{a} {b}");
                assert_eq!(all_inside(&[0.2, a, b]), want, "{a} {b}");
                assert_eq!(all_inside_portable(&[a, b]), want, "{a} {b}");
            }
        }
    }

    #[test]
    fn bearing_batch_matches_predict_bit_for_bit() {
        let model = BearingModel::new(Vector2::new(-1234.5, 987.25), 0.01).unwrap();
        // Points around the sensor in every direction, on it, and over several batches.
        let pts: Vec<StateVector> = (0..70)
            .map(|i| {
                let a = i as f64 * 0.37;
                let r = if i == 5 { 0.0 } else { 10f64.powi(i % 7) };
                StateVector::new(
                    model.sensor.x + r * a.cos(),
                    model.sensor.y + r * a.sin(),
                    1.0,
                    -2.0,
                )
            })
            .collect();
        for n in [0, 1, 9, 27, 28, 29, 70] {
            let mut out = vec![f64::NAN; n];
            model.predict_many(&pts[..n], &mut out);
            for (o, p) in out.iter().zip(&pts) {
                assert_eq!(o.to_bits(), model.predict(p)[0].to_bits());
            }
        }
    }
}
