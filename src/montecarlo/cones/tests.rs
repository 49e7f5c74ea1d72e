//! Unit tests of the line-array study's sums: the histogram quantile against the sorted
//! definition, and the fold's exact merging.

use super::run::{ConeRun, Ran, fold, representable};
use super::*;
use rand::{RngExt, SeedableRng};

/// The nearest-rank quantile the study used before its histogram: sort, take rank
/// `ceil(q n)` clamped to `1..=n`.
fn sorted_quantile(v: &[usize], q: f64) -> Option<usize> {
    let mut v = v.to_vec();
    if v.is_empty() {
        return None;
    }
    v.sort_unstable();
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    Some(v[rank - 1])
}

#[test]
fn the_histogram_quantile_is_the_sorted_nearest_rank() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let qs = [
        0.0,
        1e-9,
        0.1,
        0.25,
        0.5,
        0.9,
        0.9999,
        1.0,
        1.5,
        -0.5,
        f64::NAN,
    ];
    for trial in 0..2000 {
        let bins = rng.random_range(1..40usize);
        let n = if trial % 50 == 0 {
            0
        } else {
            rng.random_range(1..300usize)
        };
        // Skewed draws: many ties, empty bins, the last bin too.
        let v: Vec<usize> = (0..n)
            .map(|_| {
                let u: f64 = rng.random();
                ((u * u) * bins as f64) as usize
            })
            .collect();
        let mut counts = vec![0u64; bins];
        for &k in &v {
            counts[k] += 1;
        }
        for &q in &qs {
            let r: f64 = rng.random();
            for q in [q, r] {
                assert_eq!(
                    histogram_quantile(&counts, q),
                    sorted_quantile(&v, q),
                    "trial {trial}, q {q}, {v:?}"
                );
            }
        }
    }
    assert_eq!(histogram_quantile(&[], 0.5), None);
    assert_eq!(histogram_quantile(&[0, 0], 0.5), None);
    assert_eq!(histogram_quantile(&[0, 3, 0, 1], 0.9), Some(3));
    assert_eq!(histogram_quantile(&[0, 3, 0, 1], 0.75), Some(1));
}

/// One pair's draw in a run: final error, final posterior, kind (0 failed, 1 lost at 1/2,
/// 2 kept, 3 lost), resolution sample.
type Draw = (f64, f64, u8, Option<usize>);

fn run(capped: f64, p_end: f64, kept: bool, resolved: Option<usize>) -> ConeRun {
    ConeRun {
        ran: Some(Ran {
            p_true: vec![0.5, 0.25 + p_end / 2.0, p_end],
            resolved_from: resolved,
            kept: kept.then(|| vec![(capped, 1.5), (capped * 0.5, 2.0), (capped * capped, 3.25)]),
        }),
        capped,
    }
}

fn failed(threshold: f64) -> ConeRun {
    ConeRun {
        ran: None,
        capped: threshold,
    }
}

/// Folding runs in any grouping and merging gives the same bits; the counts are the
/// verdicts' definitions; the paired sums are signed by the order of the pairs.
#[test]
fn folds_merge_exactly_in_any_grouping() {
    let spec = ConeStudySpec {
        seed: 1,
        runs: 0..40,
        filters: vec!["ekf".into()],
        models: vec![ArrayPoseModel::Ship, ArrayPoseModel::Cable],
    };
    let times = [0.0, 60.0, 120.0];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let runs: Vec<Vec<Draw>> = (0..40)
        .map(|_| {
            (0..2)
                .map(|_| {
                    let e: f64 = rng.random::<f64>() * 1000.0;
                    let p: f64 = rng.random();
                    let kind: u8 = rng.random_range(0..4);
                    let res = (rng.random::<f64>() < 0.7).then(|| rng.random_range(0..3usize));
                    (e, p, kind, res)
                })
                .collect()
        })
        .collect();
    let make = |r: &Vec<Draw>| -> Vec<ConeRun> {
        r.iter()
            .map(|&(e, p, kind, res)| match kind {
                0 => failed(1000.0),
                1 => run(1000.0, 0.5, false, None),
                _ => run(e, p, kind == 2, res),
            })
            .collect()
    };
    let mut whole = ConeStudy::empty(&spec, &times, 72.0);
    for r in &runs {
        fold(&mut whole, make(r));
    }
    let mut parts = [
        ConeStudy::empty(&spec, &times, 72.0),
        ConeStudy::empty(&spec, &times, 72.0),
        ConeStudy::empty(&spec, &times, 72.0),
    ];
    for (i, r) in runs.iter().enumerate().rev() {
        fold(&mut parts[i % 3], make(r));
    }
    let mut merged = ConeStudy::empty(&spec, &times, 72.0);
    for p in parts.iter().rev() {
        merged.merge(p);
    }
    assert_eq!(whole, merged);
    for (i, p) in whole.pairs.iter().enumerate() {
        let kinds: Vec<u8> = runs.iter().map(|r| r[i].2).collect();
        assert_eq!(p.n(), 40);
        assert_eq!(p.failed(), kinds.iter().filter(|&&k| k == 0).count());
        assert_eq!(p.kept(), kinds.iter().filter(|&&k| k == 2).count());
        let (c, w, u) = p.verdicts();
        assert_eq!(c + w + u, 40);
        assert!(u >= p.failed());
    }
    let (a, b) = (&whole.pairs[0], &whole.pairs[1]);
    let ab = whole.paired(a, b);
    let ba = whole.paired(b, a);
    assert_eq!((ab.mean_d_m2, ab.se_d_m2), (-ba.mean_d_m2, ba.se_d_m2));
    assert!((ab.p + ba.p - 1.0).abs() < 1e-12);
    let aa = whole.paired(a, a);
    assert_eq!((aa.mean_d_m2, aa.se_d_m2, aa.p), (0.0, 0.0, 0.5));
    // The paired mean by hand.
    let d: f64 = runs
        .iter()
        .zip(0..)
        .map(|(r, _)| {
            let c = |x: &Draw| if x.2 < 2 { 1000.0 } else { x.0 };
            c(&r[0]).powi(2) - c(&r[1]).powi(2)
        })
        .sum::<f64>()
        / 40.0;
    assert!(
        (ab.mean_d_m2 - d).abs() <= 1e-9 * d.abs().max(1.0),
        "{} {d}",
        ab.mean_d_m2
    );
}

/// A non-finite posterior or error cannot be summed: the run counts as failed.
#[test]
fn unrepresentable_runs_are_not_representable() {
    let mut r = run(10.0, 0.9, true, Some(1));
    let Some(ran) = &mut r.ran else {
        unreachable!()
    };
    assert!(representable(ran, 10.0));
    ran.p_true[1] = f64::NAN;
    assert!(!representable(ran, 10.0));
    ran.p_true[1] = 0.5;
    ran.kept.as_mut().unwrap()[0].1 = f64::INFINITY;
    assert!(!representable(ran, 10.0));
    ran.kept = None;
    assert!(representable(ran, 10.0));
    ran.resolved_from = Some(3);
    assert!(!representable(ran, 10.0));
}

/// The threshold check: the shipped 1 km fits any plausible study; a threshold whose
/// fourth power summed over the runs could overflow the `i128` is refused, naming the key.
#[test]
fn the_sums_fit_check_refuses_thresholds_that_could_overflow() {
    assert!(check_sums_fit(1000.0, 100_000).is_ok());
    assert!(check_sums_fit(1000.0, 1 << 45).is_ok());
    assert!(check_sums_fit(1000.0, 1 << 47).is_err());
    assert!(check_sums_fit(150e3, 100_000).is_ok());
    let e = check_sums_fit(200e3, 100_000).unwrap_err().to_string();
    assert!(e.contains("tracker.track_loss_m"), "{e}");
    assert!(check_sums_fit(f64::INFINITY, 1).is_err());
}
