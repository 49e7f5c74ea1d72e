//! Tests of the `gsckf` module (kept apart from the algorithm).

use super::*;
use crate::tracking::BearingModel;
use crate::tracking::state::{StateMatrix, StateVector, cholesky};
use nalgebra::Vector2;

fn wide() -> GaussianState {
    let mut p = StateMatrix::zeros();
    p.fixed_view_mut::<2, 2>(0, 0)
        .copy_from(&crate::tracking::polar_covariance(0.3, 1500.0, 600.0));
    p[(2, 2)] = 1.0;
    p[(3, 3)] = 1.2;
    p[(2, 3)] = 0.3;
    p[(3, 2)] = 0.3;
    GaussianState::new(StateVector::new(1433.0, 443.0, -1.0, -1.5), p)
}

/// The three-way split keeps the mixture's mean and covariance (to rounding: 1e-12
/// relative to the largest covariance entry).
#[test]
fn three_way_split_keeps_mean_and_covariance() {
    let s = wide();
    let model = BearingModel::new(Vector2::zeros(), 0.026).unwrap();
    let nl = nonlinearity(&SigmaPointKf::cubature(), &s, &model).unwrap();
    let (nu, dir) = (nl.measure, nl.direction);
    // The shortcut Mahalanobis length agrees with a direct solve.
    let direct = dir.dot(&cholesky(s.cov, "").unwrap().solve(&dir));
    assert!((nl.direction_mahalanobis2 - direct).abs() < 1e-12 * direct);
    assert!(nu > 0.1, "a 1.5 km range sd at 1.5 km is nonlinear: {nu}");
    let (w, parts) = split_three(&s, &dir, 0.7).unwrap();
    let m = mixture::merge(&w, &parts).unwrap();
    assert!((m.mean - s.mean).amax() < 1e-9, "{}", m.mean - s.mean);
    assert!((m.cov - s.cov).amax() < 1e-12 * s.cov.amax());
    for p in &parts {
        assert!(cholesky(p.cov, "").is_ok());
    }
    // The direction of nonlinearity is (nearly) the range direction (angle 0.3 rad).
    let along = StateVector::new(0.3f64.cos(), 0.3f64.sin(), 0.0, 0.0);
    assert!(dir.dot(&along).abs() > 0.9, "{dir}");
}

#[test]
fn two_way_split_keeps_mean_and_covariance() {
    let s = wide();
    let parts = split_two(&s).unwrap();
    let m = mixture::merge(&[0.5, 0.5], &parts).unwrap();
    assert!((m.mean - s.mean).amax() < 1e-9);
    assert!((m.cov - s.cov).amax() < 1e-12 * s.cov.amax());
}

/// A tight component far away is nearly linear: no split.
#[test]
fn tight_component_is_linear() {
    let mut s = wide();
    s.cov = StateMatrix::identity() * 100.0;
    let model = BearingModel::new(Vector2::zeros(), 0.026).unwrap();
    let nu = nonlinearity(&SigmaPointKf::cubature(), &s, &model)
        .unwrap()
        .measure;
    assert!(nu < 0.01, "{nu}");
}

#[test]
fn replacement_drops_the_smallest_and_splits_the_most_nonlinear() {
    let s = wide();
    let mut states = vec![s, s, s];
    let mut lw = vec![(0.6f64).ln(), (0.39995f64).ln(), (0.00005f64).ln()];
    replace_negligible(&mut states, &mut lw, &[0.2, 0.5, 0.9], 1e-4).unwrap();
    assert_eq!(states.len(), 3);
    let w = mixture::weights_of(&lw);
    assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-14);
    // Component 1 (nonlinearity 0.5) was split: two halves of 0.39995 / 0.99995.
    assert!((w[1] - w[2]).abs() < 1e-15 && (w[1] - 0.39995 / 0.99995 / 2.0).abs() < 1e-12);
}

/// The component split after a replacement is the most nonlinear of those left, the first
/// of equals, counted after the removal: with the negligible one first, last, or between
/// two equal maxima.
#[test]
fn replacement_picks_the_most_nonlinear_of_the_rest() {
    let s = wide();
    let marked = |k: usize| {
        let mut m = s;
        m.mean[2] = k as f64;
        m
    };
    // (log-weights' negligible index, nonlinearities, index expected to be split after the
    // removal, counted among the survivors)
    let cases: [(usize, [f64; 4], usize); 4] = [
        (0, [0.9, 0.2, 0.7, 0.5], 1),
        (3, [0.2, 0.6, 0.1, 0.9], 1),
        (1, [0.8, 0.3, 0.8, 0.1], 0),
        (2, [0.1, 0.4, 0.99, 0.4], 1),
    ];
    for (worst, nonlin, pick) in cases {
        let mut states: Vec<_> = (0..4).map(marked).collect();
        let mut lw = vec![0.25f64.ln(); 4];
        lw[worst] = 1e-9f64.ln();
        replace_negligible(&mut states, &mut lw, &nonlin, 1e-4).unwrap();
        assert_eq!(states.len(), 4);
        let survivors: Vec<usize> = (0..4).filter(|&i| i != worst).collect();
        let split = survivors[pick] as f64;
        // The two halves of the split component sit at `pick` and `pick + 1`, both with
        // its marker; the others keep theirs.
        assert_eq!(states[pick].mean[2], split, "case {worst}");
        assert_eq!(states[pick + 1].mean[2], split, "case {worst}");
        assert!(
            states[pick].mean[0] != states[pick + 1].mean[0],
            "the halves are displaced"
        );
    }
}
