//! A scalar measurement evaluated at a batch of points: the GS-CKF's cubature points (nine
//! per nonlinearity measure, twenty-seven per three-way split) in one call, so that the
//! bearing's `atan2` runs four points at a time ([`crate::fastmath::atan2_many`], the same
//! bits as the scalar [`crate::fastmath::atan2`] that [`BearingModel`] uses one point at a
//! time).

use super::super::bearing::BearingModel;
use super::super::line_array::LineArrayModel;
use super::super::models::MeasurementModel;
use super::super::state::StateVector;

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
