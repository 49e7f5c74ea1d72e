//! The axis frame of the first line-array sample, in which the two-hypothesis trackers run
//! ([`super`], *Exact mirrors*): a pose and a state turned into it and back, and the
//! mirror in its x axis.

use nalgebra::{Matrix4, Vector2, Vector4};

use crate::sensor::SensorPose;
use crate::tracking::state::{GaussianState, StateVector};
use crate::units;

/// A pose whose heading is within this of the first pose's (rad) and whose acoustic
/// centre is within [`SNAP_OFFSET_M`] of the first axis is taken to be on that axis.
pub const SNAP_HEADING_RAD: f64 = 1e-9;

/// See [`SNAP_HEADING_RAD`], m.
pub const SNAP_OFFSET_M: f64 = 1e-6;

/// The axis frame of a pose: origin at its position, x along its heading (also used by
/// the line-array GS-CKF, particle filter and MAP).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AxisFrame {
    origin: Vector2<f64>,
    heading: f64,
    c: f64,
    s: f64,
}

impl AxisFrame {
    pub(crate) fn of(pose: &SensorPose) -> AxisFrame {
        let (s, c) = pose.heading.sin_cos();
        AxisFrame {
            origin: pose.position,
            heading: pose.heading,
            c,
            s,
        }
    }

    /// A pose in the frame (position rotated by `-psi0`, heading `wrap(psi - psi0)`). A
    /// pose on the first axis to within [`SNAP_HEADING_RAD`] and [`SNAP_OFFSET_M`] is put on
    /// it exactly (heading 0, across-axis offset 0), so that a straight tow is exactly
    /// symmetric: a cable model's integrator leaves ~1e-12 rad of jitter in the heading of a
    /// straight-towed array, which would otherwise move the weights by ~1e-9 before a turn.
    #[inline]
    pub(crate) fn pose(&self, p: &SensorPose) -> SensorPose {
        let d = p.position - self.origin;
        let mut position = Vector2::new(self.c * d.x + self.s * d.y, -self.s * d.x + self.c * d.y);
        let mut heading = units::wrap_pi(p.heading - self.heading);
        if heading.abs() <= SNAP_HEADING_RAD && position.y.abs() <= SNAP_OFFSET_M {
            heading = 0.0;
            position.y = 0.0;
        }
        SensorPose {
            t: p.t,
            position,
            heading,
            depth: p.depth,
            pitch: p.pitch,
        }
    }

    /// A frame state in east-north: `T x + [o, 0]`, `T P T^T`, with `T = blockdiag(R, R)` and
    /// `R` the rotation by `+psi0`.
    #[inline]
    pub(crate) fn world_of(self, g: &GaussianState) -> GaussianState {
        let (c, s) = (self.c, self.s);
        let m = &g.mean;
        let mean = StateVector::new(
            c * m[0] - s * m[1] + self.origin.x,
            s * m[0] + c * m[1] + self.origin.y,
            c * m[2] - s * m[3],
            s * m[2] + c * m[3],
        );
        GaussianState {
            mean,
            cov: rotate_cov(&g.cov, c, s),
        }
    }

    /// An east-north state in the frame: the inverse of [`AxisFrame::world_of`].
    #[cfg(test)]
    pub(super) fn frame_of(self, g: &GaussianState) -> GaussianState {
        let (c, s) = (self.c, -self.s);
        let m = &g.mean;
        let (x, y) = (m[0] - self.origin.x, m[1] - self.origin.y);
        GaussianState {
            mean: StateVector::new(
                c * x - s * y,
                s * x + c * y,
                c * m[2] - s * m[3],
                s * m[2] + c * m[3],
            ),
            cov: rotate_cov(&g.cov, c, s),
        }
    }
}

/// `T P T^T` with `T = blockdiag(R, R)`, `R = [[c, -s], [s, c]]`, block by block (each
/// 2x2 block `R P_ij R^T`), exactly symmetric: the diagonal blocks take their lower
/// off-diagonal entry for both (the two come from two different sums). Written out (no
/// loops, no index checks): it runs three times per sample of a two-hypothesis run.
#[inline]
fn rotate_cov(p: &Matrix4<f64>, c: f64, s: f64) -> Matrix4<f64> {
    // R B R^T of the block at rows i.., columns j..: [[q00, q01], [q10, q11]].
    let block = |i: usize, j: usize| {
        let (a, b, cc, d) = (p[(i, j)], p[(i, j + 1)], p[(i + 1, j)], p[(i + 1, j + 1)]);
        // R B: rows (c a - s cc, c b - s d), (s a + c cc, s b + c d); then (R B) R^T.
        let (r00, r01) = (c * a - s * cc, c * b - s * d);
        let (r10, r11) = (s * a + c * cc, s * b + c * d);
        (
            c * r00 - s * r01,
            s * r00 + c * r01,
            c * r10 - s * r11,
            s * r10 + c * r11,
        )
    };
    let (p00, _, p10, p11) = block(0, 0);
    let (x00, x01, x10, x11) = block(0, 2);
    let (v00, _, v10, v11) = block(2, 2);
    Matrix4::new(
        p00, p10, x00, x01, //
        p10, p11, x10, x11, //
        x00, x10, v00, v10, //
        x01, x11, v10, v11,
    )
}

/// The mirror of a state in the x axis: `y, v_y` negated, `P_ij` times `d_i d_j` with
/// `d = (1, -1, 1, -1)`; exact in floating point.
#[inline]
pub fn mirror_state(g: &GaussianState) -> GaussianState {
    let d = Vector4::new(1.0, -1.0, 1.0, -1.0);
    let mean: StateVector = g.mean.component_mul(&d);
    let mut cov = g.cov;
    for i in 0..4 {
        for j in 0..4 {
            cov[(i, j)] *= d[i] * d[j];
        }
    }
    GaussianState { mean, cov }
}
