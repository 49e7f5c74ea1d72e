//! Tests of the trackers that handle both sides of a line array natively: the GS-CKF's
//! two-sided mixture, the particle filter's labelled set and the two-hypothesis batch MAP
//! (against the two-hypothesis EKF of [`super::ambiguity`]).

use std::f64::consts::PI;

use nalgebra::Vector2;
use rand::SeedableRng;

use super::ambiguity::tests::{cones, law, motion, prior, ship_poses, target};
use super::ambiguity::{ConeObservation, SidePoint, run_two_sided};
use super::gsckf::run_gsckf_cones;
use super::pf::cones::folded_log_likelihood;
use super::{
    Ekf, GsCkf, GsCkfConfig, MapConfig, ParticleFilter, PfConfig, Side, run_map_cones, run_pf_cones,
};
use crate::sensor::SensorPose;
use crate::units;

fn gsckf(obs: &[ConeObservation]) -> Vec<SidePoint> {
    let gs = GsCkf::new("gsckf", GsCkfConfig::default()).unwrap();
    let mut out = Vec::new();
    run_gsckf_cones(&gs, &motion(), &prior(), &law(), obs, &mut out).unwrap();
    out
}

fn map(obs: &[ConeObservation]) -> Vec<SidePoint> {
    let mut out = Vec::new();
    run_map_cones(
        &MapConfig::default(),
        &motion(),
        &prior(),
        &law(),
        obs,
        &mut out,
    )
    .unwrap();
    out
}

fn pf(obs: &[ConeObservation], particles: usize, seed: u64) -> Vec<SidePoint> {
    let f = ParticleFilter::new("pf", PfConfig::with_particles(particles)).unwrap();
    let mut seeder = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    run_pf_cones(&f, &mut seeder, &motion(), &prior(), &law(), obs, &mut out).unwrap();
    out
}

fn ekf(obs: &[ConeObservation]) -> Vec<SidePoint> {
    let mut out = Vec::new();
    run_two_sided(&Ekf::new(), &motion(), &prior(), &law(), obs, &mut out).unwrap();
    out
}

/// Mirror of a world-frame position in the line through `p` along its heading.
fn mirror_in(p: &SensorPose, x: &Vector2<f64>) -> Vector2<f64> {
    let a = units::unit(p.heading);
    let d = x - p.position;
    p.position + 2.0 * a.dot(&d) * a - d
}

/// The weights are a probability and the merged estimate is the weights' mixture of the
/// two sides' estimates (the MMSE merge with weights summing to one): its mean is
/// `(1 - p) m_port + p m_stbd` to rounding.
fn check_weights(name: &str, pts: &[SidePoint]) {
    for p in pts {
        assert!(
            (0.0..=1.0).contains(&p.p_starboard),
            "{name} t {}: p = {}",
            p.t_s,
            p.p_starboard
        );
        let mix = p.port().mean * (1.0 - p.p_starboard) + p.starboard().mean * p.p_starboard;
        let scale = 1.0 + p.merged.mean.norm();
        assert!(
            (mix - p.merged.mean).norm() < 1e-9 * scale,
            "{name} t {}: merged {} vs mixture {}",
            p.t_s,
            p.merged.mean,
            mix
        );
    }
}

/// On a straight tow (course 140 deg) the GS-CKF mixture and the two MAPs stay exact
/// mirrors: the side weights are 1/2 *exactly* at every sample (both sides compute the
/// same bits, module documentation of `gsckf::cones` and `map::cones`), for 5 noisy
/// seeds; the starboard estimate is the mirror of the port one (to 1e-6 m: the frame's
/// rotation back to east-north).
#[test]
fn gsckf_and_map_weights_stay_exactly_half_on_a_straight_tow() {
    let poses = ship_poses(false);
    for seed in 0..5 {
        let obs = cones(&poses, seed, false);
        for (name, pts) in [("gsckf", gsckf(&obs)), ("map", map(&obs))] {
            assert_eq!(pts.len(), obs.len());
            check_weights(name, &pts);
            for (p, o) in pts.iter().zip(&obs) {
                assert_eq!(p.p_starboard, 0.5, "{name} seed {seed} t {}", p.t_s);
                let ghost = mirror_in(&o.pose, &p.port().position());
                assert!(
                    (ghost - p.starboard().position()).norm() < 1e-6,
                    "{name} seed {seed} t {}",
                    p.t_s
                );
            }
        }
    }
}

/// The particle filter on a straight tow: its set starts as mirror pairs, so the first
/// weight is exactly 1/2; after that the process noise and resampling draws differ
/// between the sides, so 1/2 holds in distribution only. Over 60 independent runs (512
/// particles, one noisy cone sequence each) the mean of `p_starboard - 1/2` at the end is
/// zero within four standard errors (a side bias would fail it), and every weight is a
/// probability with the merged mean the mixture of the sides'.
#[test]
fn pf_weights_are_half_in_distribution_on_a_straight_tow() {
    let poses = ship_poses(false);
    let mut d = Vec::new();
    for seed in 0..60 {
        let obs = cones(&poses, seed, false);
        let pts = pf(&obs, 512, 1000 + seed);
        assert_eq!(pts[0].p_starboard, 0.5);
        check_weights("pf", &pts);
        d.push(pts.last().unwrap().p_starboard - 0.5);
    }
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(sd > 0.0, "the runs differ");
    assert!(
        mean.abs() < 4.0 * sd / n.sqrt(),
        "mean deviation {mean} (sd {sd})"
    );
}

/// After the paper's turn every native tracker resolves the true side (port) on the
/// noise-free cones, as the two-hypothesis EKF does, and ends near the truth; on 10 noisy
/// seeds each resolves the true side at least as often as the EKF bank.
#[test]
fn the_turn_resolves_the_true_side_as_the_ekf_bank_does() {
    let poses = ship_poses(true);
    let obs = cones(&poses, 0, true);
    let runs = [
        ("ekf", ekf(&obs)),
        ("gsckf", gsckf(&obs)),
        ("map", map(&obs)),
        ("pf", pf(&obs, 4096, 5)),
    ];
    for (name, pts) in &runs {
        check_weights(name, pts);
        let last = pts.last().unwrap();
        assert!(
            last.p_side(Side::Port) > 0.99,
            "{name}: {}",
            last.p_starboard
        );
        let truth = target(last.t_s);
        let e = (last.merged.position() - Vector2::new(truth[0], truth[1])).norm();
        assert!(e < 300.0, "{name}: {e}");
    }
    let mut right = [0usize; 4];
    for seed in 1..=10 {
        let obs = cones(&poses, seed, false);
        let ends = [
            ekf(&obs),
            gsckf(&obs),
            map(&obs),
            pf(&obs, 4096, 100 + seed),
        ]
        .map(|p| p.last().unwrap().p_side(Side::Port));
        for (r, p) in right.iter_mut().zip(ends) {
            *r += usize::from(p > 0.5);
        }
    }
    for (k, name) in ["gsckf", "map", "pf"].iter().enumerate() {
        assert!(
            right[k + 1] >= right[0],
            "{name}: {} of 10 right, ekf {}",
            right[k + 1],
            right[0]
        );
    }
}

/// A blind sample is a prediction: no tracker's weights move; a first sample without a
/// cone is refused at step 0.
#[test]
fn blind_samples_leave_the_weights() {
    let poses = ship_poses(true);
    let mut obs = cones(&poses, 3, false);
    for o in obs.iter_mut().skip(16).take(3) {
        o.cone = None;
    }
    for (name, pts) in [
        ("gsckf", gsckf(&obs)),
        ("map", map(&obs)),
        ("pf", pf(&obs, 1024, 3)),
    ] {
        for k in 16..19 {
            assert_eq!(pts[k].p_starboard, pts[15].p_starboard, "{name} {k}");
            assert!(pts[k].innovation.is_none(), "{name} {k}");
        }
        assert!(pts[19].innovation.is_some(), "{name}");
    }
    obs[0].cone = None;
    let gs = GsCkf::new("gsckf", GsCkfConfig::default()).unwrap();
    let mut out = Vec::new();
    let e = run_gsckf_cones(&gs, &motion(), &prior(), &law(), &obs, &mut out).unwrap_err();
    assert_eq!(e.step, 0);
    let e = run_map_cones(
        &MapConfig::default(),
        &motion(),
        &prior(),
        &law(),
        &obs,
        &mut out,
    )
    .unwrap_err();
    assert_eq!(e.step, 0);
}

/// The folded Gaussian is a density on `[0, pi]`: it integrates to one (Simpson, 20 000
/// panels, to 1e-9) near endfire, at broadside and near the back endfire, where the
/// reflections carry real mass; and away from the ends it is the plain Gaussian.
#[test]
fn the_folded_likelihood_is_a_density_on_the_cone() {
    for (beta, s) in [(0.02, 0.1), (1.3, 0.05), (PI - 0.05, 0.2), (0.0, 0.17)] {
        let n = 20_000;
        let h = PI / n as f64;
        let f = |z: f64| folded_log_likelihood(z, beta, s).exp();
        let mut acc = f(0.0) + f(PI);
        for i in 1..n {
            acc += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        let integral = acc * h / 3.0;
        assert!((integral - 1.0).abs() < 1e-9, "beta {beta}: {integral}");
    }
    let (z, beta, s): (f64, f64, f64) = (1.31, 1.3, 0.05);
    let plain = -0.5 * ((z - beta) / s).powi(2) - s.ln() - 0.5 * (2.0 * PI).ln();
    assert!((folded_log_likelihood(z, beta, s) - plain).abs() < 1e-12);
}

/// An odd particle count cannot be split into mirror pairs: a clear error.
#[test]
fn the_pf_needs_an_even_count() {
    let obs = cones(&ship_poses(false), 0, false);
    let f = ParticleFilter::new("pf", PfConfig::with_particles(101)).unwrap();
    let mut seeder = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut out = Vec::new();
    let e = run_pf_cones(&f, &mut seeder, &motion(), &prior(), &law(), &obs, &mut out).unwrap_err();
    assert!(e.error.to_string().contains("particles"), "{}", e.error);
}
