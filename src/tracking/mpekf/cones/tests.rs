use super::*;
use crate::sensor::SensorPose;
use crate::tracking::ambiguity::tests::{cones, law, motion, prior, ship_poses, target};
use crate::tracking::line_array::Side;
use crate::tracking::{BearingMeasurement, TrackPoint, run_tracker_into};
use crate::tracking::{BearingModel, BearingPrior, MpEkf, RunStream, TrackContext};

use super::super::to_mp;

fn run(obs: &[ConeObservation]) -> Vec<SidePoint> {
    let mut out = Vec::new();
    run_mpekf_cones(
        &MpEkfConfig::default(),
        &motion(),
        &prior(),
        &law(),
        obs,
        &mut out,
    )
    .unwrap();
    out
}

/// `H` of the cone in modified polar coordinates against central differences of `h` (relative
/// 1e-6: truncation O(h^2) with steps 1e-6 rad in the bearing and 1e-9 in the rates and
/// `1/r`), for a pitched array above the target (the 3-D cone) and a horizontal one; in the
/// horizontal plane `H = [+-1, 0, 0, 0]` (to rounding) and `h = |wrap(b - psi)|`.
#[test]
fn cone_jacobian_in_modified_polar_coordinates_matches_finite_differences() {
    let x = StateVector::new(4928.6, 842.0, -1.32, -1.58);
    let s = Vector2::new(-310.0, 120.0);
    let v_ref = Vector2::new(1.6, -1.9);
    let (y, _) = to_mp(&x, &s, &v_ref).unwrap();
    for (pitch, depth, target_depth) in [(0.08, 60.0, 150.0), (0.0, 0.0, 0.0)] {
        for heading in [0.7, 2.9, -1.2] {
            let pose = SensorPose {
                t: 0.0,
                position: s,
                heading,
                depth,
                pitch,
            };
            let m = LineArrayModel::new(&pose, target_depth, 0.01).unwrap();
            let (hz, h) = cone_measurement_mp(&m, &y, &v_ref).unwrap();
            assert!((hz - m.cone_to(&Vector2::new(x[0], x[1]))).abs() < 1e-12);
            let steps = [1e-6, 1e-9, 1e-9, 1e-9];
            let mut fd = SMatrix::<f64, 1, 4>::zeros();
            for c in 0..4 {
                let (mut p, mut q) = (y, y);
                p[c] += steps[c];
                q[c] -= steps[c];
                let f = |y: &StateVector| cone_measurement_mp(&m, y, &v_ref).unwrap().0;
                fd[(0, c)] = (f(&p) - f(&q)) / (2.0 * steps[c]);
            }
            let scale = h.abs().max();
            assert!(
                (fd - h).abs().max() < 1e-6 * scale,
                "pitch {pitch} heading {heading}: {fd} vs {h}"
            );
            assert!(h[(0, 1)] == 0.0 && h[(0, 2)] == 0.0);
            if pitch == 0.0 {
                let r = 1.0 / y[3];
                let off = units::wrap_pi(y[0] - heading);
                assert!((h[(0, 0)] - off.signum()).abs() < 1e-12, "{h}");
                assert!(h[(0, 3)].abs() < 1e-9 * r, "{h}");
                assert!((hz - off.abs()).abs() < 1e-12);
            }
        }
    }
}

/// On a straight tow the two MP-EKFs stay mirror images and the weights stay at 1/2 (to
/// 1e-12, as the Gaussian banks' test: the rounding of the sensor positions rotated into the
/// axis frame), over 30 noisy samples of each of 5 seeds.
#[test]
fn weights_stay_half_on_a_straight_tow() {
    let poses = ship_poses(false);
    for seed in 0..5 {
        let obs = cones(&poses, seed, false);
        let pts = run(&obs);
        assert_eq!(pts.len(), obs.len());
        for (p, o) in pts.iter().zip(&obs) {
            assert!(
                (p.p_starboard - 0.5).abs() < 1e-12,
                "seed {seed} t {}: {}",
                p.t_s,
                p.p_starboard
            );
            let a = units::unit(o.pose.heading);
            let d = p.port().position() - o.pose.position;
            let ghost = o.pose.position + 2.0 * a.dot(&d) * a - d;
            assert!((ghost - p.starboard().position()).norm() < 1e-6);
        }
    }
}

/// With the side known, in the horizontal plane, the port MP-EKF is the bearing MP-EKF on
/// the bearings `psi_k + beta_k` (each with the cone law's sd at `beta_k`, the prior's
/// bearing sd at `beta_1`) while the target stays on port: a 30 deg turn, noisy cones,
/// 3 seeds. The two compute the same thing in different frames (the axis frame against
/// east-north) and with the cone's `atan2` against the bearing's linear measurement, so they
/// agree to rounding: bound 1e-6 of the position sd on the means and 1e-6 relative on the
/// covariances (a first-order disagreement would be of order one). Then the paper's turn
/// resolves the true side (port) on noise-free cones.
#[test]
fn with_the_side_known_it_is_the_bearing_mpekf() {
    // The paper's ship track with a 30 deg port turn (140 to 110 deg at 0.5 deg/s from 12
    // min), 24 samples: the target stays on port, between 43 and 85 deg off the axis (the
    // paper's full turn, to 20 deg, swings the axis across the line of sight, and later
    // samples of this one approach the aft endfire).
    let v = units::knots_to_mps(5.0);
    let mut pos = Vector2::zeros();
    let mut course: f64 = 140.0;
    let mut poses = Vec::new();
    for s in 0..=(23 * 60) {
        let t = s as f64;
        if s % 60 == 0 {
            poses.push(SensorPose {
                t,
                position: pos,
                heading: units::nautical_deg_to_math_rad(course),
                depth: 0.0,
                pitch: 0.0,
            });
        }
        if (720.0..780.0).contains(&t) {
            course -= 0.5;
        }
        pos += units::unit(units::nautical_deg_to_math_rad(course)) * v;
    }
    for seed in 0..3 {
        let obs = cones(&poses, seed, false);
        let bearings: Vec<BearingMeasurement> = obs
            .iter()
            .map(|o| {
                let x = target(o.t_s);
                let los = Vector2::new(x[0], x[1]) - o.pose.position;
                let off = units::wrap_pi(los.y.atan2(los.x) - o.pose.heading);
                assert!(
                    off > 0.7 && off < 1.5,
                    "the fixture's target must stay on port"
                );
                let z = o.cone.unwrap();
                assert!(z > 0.05 && z < 3.1);
                BearingModel::new(o.pose.position, law().sd_at(z))
                    .unwrap()
                    .measurement(o.t_s, units::wrap_pi(o.pose.heading + z))
            })
            .collect();
        let bearing_prior = BearingPrior {
            bearing_sd_rad: law().sd_at(obs[0].cone.unwrap()),
            ..prior()
        };
        let ctx = TrackContext {
            prior: &bearing_prior,
            motion: &motion(),
            stream: RunStream { seed: 0, run: 0 },
        };
        let mut single: Vec<TrackPoint<1>> = Vec::new();
        run_tracker_into(&MpEkf::new("mpekf"), ctx, &bearings, &mut single).unwrap();
        let two = run(&obs);
        assert_eq!(single.len(), two.len());
        for (a, b) in single.iter().zip(&two) {
            let (p, q) = (&a.state, &b.port());
            let sd = (p.cov[(0, 0)] + p.cov[(1, 1)]).sqrt();
            let d = (p.position() - q.position()).norm();
            assert!(d < 1e-6 * sd, "seed {seed} t {}: {d} m (sd {sd} m)", a.t_s);
            let rel = (p.cov - q.cov).abs().max() / p.cov.abs().max();
            assert!(rel < 1e-6, "seed {seed} t {}: covariances {rel}", a.t_s);
        }
    }
    let pts = run(&cones(&ship_poses(true), 0, true));
    assert!((pts[12].p_starboard - 0.5).abs() < 1e-12);
    let last = pts.last().unwrap();
    assert!(last.p_side(Side::Port) > 0.99, "{}", last.p_starboard);
}

/// A blind sample predicts both sides without an update (no innovation, the weights
/// unchanged), and a run without a first cone is refused.
#[test]
fn blind_samples_predict_only() {
    let poses = ship_poses(true);
    let mut obs = cones(&poses, 1, false);
    obs[20].cone = None;
    let pts = run(&obs);
    assert!(pts[20].innovation.is_none());
    assert_eq!(pts[20].p_starboard, pts[19].p_starboard);
    obs[0].cone = None;
    let mut out = Vec::new();
    let e = run_mpekf_cones(
        &MpEkfConfig::default(),
        &motion(),
        &prior(),
        &law(),
        &obs,
        &mut out,
    )
    .unwrap_err();
    assert_eq!(e.step, 0);
}
