//! Tests of the `pf` module (kept apart from the algorithm).

use super::*;
use crate::tracking::state::{StateMatrix, StateVector};
use crate::tracking::{
    BearingModel, BearingPrior, Ekf, Filter, LinearMeasurement, RunStream, TrackPoint,
    run_tracker_into, truth,
};
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn exp_neg_matches_std() {
    let mut worst = 0.0f64;
    for i in 0..200_000 {
        let x = -(i as f64) * 3.4567e-3;
        let (a, b) = (exp_neg(x), x.exp());
        worst = worst.max(((a - b) / b).abs());
    }
    assert!(worst < 1e-15, "worst relative error {worst:e}");
    assert_eq!(exp_neg(0.0), 1.0);
    assert!(exp_neg(-1e6) >= 0.0 && exp_neg(-1e6) < 1e-300);
}

#[test]
fn atan2_lane_matches_std() {
    let mut worst = 0.0f64;
    for i in 0..400_000 {
        let ang =
            -std::f64::consts::PI + (i as f64 + 0.37) * (2.0 * std::f64::consts::PI / 400_000.0);
        let r = 10f64.powf(((i % 97) as f64 - 48.0) / 8.0);
        let (y, x) = (r * ang.sin(), r * ang.cos());
        worst = worst.max((atan2_lane(y, x) - y.atan2(x)).abs());
    }
    assert!(worst <= 9e-16, "worst {worst:e}");
    for (y, x) in [
        (0.0, 1.0),
        (1.0, 0.0),
        (0.0, -1.0),
        (-1.0, 0.0),
        (1.0, 1.0),
        (-1.0, -1.0),
    ] {
        assert!(
            (atan2_lane(y, x) - f64::atan2(y, x)).abs() < 5e-16,
            "({y}, {x})"
        );
    }
    assert_eq!(atan2_lane(0.0, 0.0), 0.0);
}

/// The moment sums (AVX2 where the processor has it) give the same bits as the portable
/// scalar loop, for a particle count that leaves a remainder.
#[test]
fn moment_sums_are_the_same_bits_as_the_portable_loop() {
    let n = 1003;
    let col = |a: f64, b: f64| -> Vec<f64> {
        (0..n).map(|i| a * (i as f64 * b).sin() + 1e3 * a).collect()
    };
    let (x, y, u, v) = (
        col(3.0, 0.37),
        col(-2.0, 1.1),
        col(0.5, 2.3),
        col(0.1, 0.71),
    );
    let w: Vec<f64> = (0..n).map(|i| 1.0 + (i as f64 * 0.13).cos()).collect();
    let o = [x[0], y[0], u[0], v[0]];
    let cols = [&x[..], &y[..], &u[..], &v[..]];
    let a = super::simd::moment_sums(cols, &w, o);
    let b = super::simd::moment_sums_portable(cols, &w, o);
    for (ra, rb) in a.iter().zip(&b) {
        for (p, q) in ra.iter().zip(rb) {
            assert_eq!(p.to_bits(), q.to_bits());
        }
    }
}

fn bearings() -> Vec<BearingMeasurement> {
    let sd = 0.02;
    let target = Vector2::new(3000.0, 4000.0);
    (0..30)
        .map(|k| {
            let t = 60.0 * k as f64;
            let sensor = if k < 15 {
                Vector2::new(2.5 * t, 0.0)
            } else {
                Vector2::new(2250.0, 2.5 * (t - 900.0))
            };
            let z = truth::true_bearing(&target, &sensor) + 0.01 * ((k * 7 % 5) as f64 - 2.0);
            BearingModel::new(sensor, sd).unwrap().measurement(t, z)
        })
        .collect()
}

fn run(seed: u64, run: u64, n: usize) -> Vec<TrackPoint<1>> {
    let b = bearings();
    let prior = BearingPrior::literature(6000.0, 2.0, 0.02);
    let motion = NearlyConstantVelocity::new(1e-6).unwrap();
    let ctx = TrackContext {
        prior: &prior,
        motion: &motion,
        stream: RunStream { seed, run },
    };
    let pf = ParticleFilter::new("pf", PfConfig::with_particles(n)).unwrap();
    let mut out = Vec::new();
    run_tracker_into(&pf, ctx, &b, &mut out).unwrap();
    out
}

/// The same stream gives the same track bit for bit; another run index another one.
#[test]
fn bit_identical_per_stream() {
    let a = run(7, 3, 512);
    let b = run(7, 3, 512);
    assert_eq!(a, b);
    let c = run(7, 4, 512);
    assert_ne!(a.last().unwrap().state, c.last().unwrap().state);
}

/// The run-time choice of the AVX2 build (where the processor has AVX2) gives the same bits
/// as the portable build, step by step: particles, summaries and innovations (an odd
/// particle count, so that the loops' remainders run too).
#[test]
fn the_avx2_build_gives_the_same_bits_as_the_portable_one() {
    let b = bearings();
    let prior = BearingPrior::literature(6000.0, 2.0, 0.02);
    let motion = NearlyConstantVelocity::new(1e-6).unwrap();
    let config = PfConfig::with_particles(1001);
    let start = prior.initiate(b[0].value[0], &b[0].model.sensor).unwrap();
    let mut rng = ParticleRng::from_rng(&mut ChaCha8Rng::seed_from_u64(5));
    let mut a = ParticleCloud::from_gaussian(&start, config.particles, &mut rng).unwrap();
    let (mut c, mut rc) = (a.clone(), rng.clone());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut resampled = 0;
    for w in b.windows(2) {
        let dt = w[1].t_s - w[0].t_s;
        let m = (w[1].value[0], &w[1].model.sensor, w[1].model.sd_rad);
        let (ia, sa) = a.step_bearing(&config, &motion, dt, m, &mut rng).unwrap();
        let (ic, sc) = c
            .step_bearing_generic(&config, &motion, dt, m, &mut rc)
            .unwrap();
        assert_eq!(bits(sa.mean.as_slice()), bits(sc.mean.as_slice()));
        assert_eq!(bits(sa.cov.as_slice()), bits(sc.cov.as_slice()));
        assert_eq!(ia.nis.to_bits(), ic.nis.to_bits());
        for (p, q) in [
            (&a.x, &c.x),
            (&a.y, &c.y),
            (&a.vx, &c.vx),
            (&a.vy, &c.vy),
            (&a.logw, &c.logw),
        ] {
            assert_eq!(bits(p), bits(q));
        }
        resampled += usize::from(a.ess == a.len() as f64);
    }
    assert!(resampled > 0, "the comparison covers resampling");
}

#[test]
fn rejects_bad_config() {
    assert!(ParticleFilter::new("pf", PfConfig::with_particles(4)).is_err());
    let c = PfConfig {
        resample_fraction: 0.0,
        ..PfConfig::default()
    };
    assert!(c.validate().is_err());
    let c = PfConfig {
        bandwidth_factor: f64::NAN,
        ..PfConfig::default()
    };
    assert!(c.validate().is_err());
    // The bandwidth formula: (4 / (N 6))^(1/8).
    let h = PfConfig::with_particles(4096).bandwidth();
    assert!((h - (4.0f64 / (4096.0 * 6.0)).powf(0.125)).abs() < 1e-15);
}

/// Systematic resampling: every particle is copied floor(N w) or ceil(N w) times (a
/// deterministic property), and the resampled mean is unbiased. Over R = 2000 seeded
/// resamplings the average resampled mean must equal the weighted mean within 4
/// standard errors (the standard error estimated from the same resamplings).
#[test]
fn systematic_resampling_preserves_the_mean_in_expectation() {
    let n = 200;
    let mut rng = ParticleRng::from_rng(&mut ChaCha8Rng::seed_from_u64(11));
    let state = GaussianState::new(
        StateVector::new(1.0, -2.0, 0.5, 0.25),
        StateMatrix::from_diagonal(&StateVector::new(4.0, 1.0, 0.25, 0.01)),
    );
    let mut base = ParticleCloud::from_gaussian(&state, n, &mut rng).unwrap();
    // Uneven weights.
    base.weight_with(|x, y, _, _| -0.5 * (x - 2.0).powi(2) - 0.3 * y.abs());
    base.normalise().unwrap();
    let want: f64 = base.x.iter().zip(&base.w).map(|(x, w)| x * w).sum();
    let reps = 2000;
    let mut means = Vec::with_capacity(reps);
    for r in 0..reps {
        let mut c = base.clone();
        let mut rng = ParticleRng::from_rng(&mut ChaCha8Rng::seed_from_u64(1000 + r as u64));
        c.resample_systematic(&mut rng, false);
        // Copy counts: floor or ceil of N w.
        for j in 0..n {
            let copies = c.x.iter().filter(|&&x| x == base.x[j]).count() as f64;
            let nw = n as f64 * base.w[j];
            assert!(
                copies >= nw.floor() - 1e-9 && copies <= nw.ceil() + 1e-9,
                "particle {j}: {copies} copies for N w = {nw}"
            );
        }
        means.push(c.x.iter().sum::<f64>() / n as f64);
    }
    let avg = means.iter().sum::<f64>() / reps as f64;
    let var = means.iter().map(|m| (m - avg).powi(2)).sum::<f64>() / (reps - 1) as f64;
    let se = (var / reps as f64).sqrt();
    assert!(se > 0.0);
    assert!(
        (avg - want).abs() < 4.0 * se,
        "resampled mean {avg} vs weighted mean {want} (se {se})"
    );
}

/// One run of the particle filter on a linear-Gaussian problem (NCV motion, position
/// fixes) against the Kalman filter (the EKF on a linear model): the squared
/// Mahalanobis distance of the final PF mean from the KF mean, in the KF's posterior
/// metric.
fn linear_gaussian_error(config: &PfConfig, seed: u64) -> f64 {
    let motion = NearlyConstantVelocity::new(0.01).unwrap();
    let prior = GaussianState::new(
        StateVector::new(100.0, -50.0, 2.0, 1.0),
        StateMatrix::from_diagonal(&StateVector::new(400.0, 400.0, 4.0, 4.0)),
    );
    let r = 25.0; // position-fix variance, m^2
    let model = LinearMeasurement::<2> {
        h: nalgebra::SMatrix::<f64, 2, 4>::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0),
        r: nalgebra::Matrix2::new(r, 0.0, 0.0, r),
    };
    let dt = 10.0;
    let zs = [
        (125.0, -38.0),
        (139.0, -27.0),
        (166.0, -22.0),
        (181.0, -5.0),
        (205.0, 7.0),
        (222.0, 15.0),
    ];
    let mut rng = ParticleRng::from_rng(&mut ChaCha8Rng::seed_from_u64(seed));
    let mut cloud = ParticleCloud::from_gaussian(&prior, config.particles, &mut rng).unwrap();
    let mut kf = prior;
    let mut last = None;
    let ekf = Ekf::new();
    for &(zx, zy) in &zs {
        kf = ekf
            .step(&kf, &motion, dt, &nalgebra::Vector2::new(zx, zy), &model)
            .unwrap()
            .state;
        cloud.propagate(&motion, dt, &mut rng);
        cloud.weight_with(|x, y, _, _| -0.5 * ((x - zx).powi(2) + (y - zy).powi(2)) / r);
        last = Some(cloud.finish_update(config, &mut rng).unwrap());
    }
    let pf = last.unwrap();
    let e = pf.mean - kf.mean;
    let inv = crate::tracking::spd_inverse(&kf.cov, "test").unwrap();
    e.dot(&(inv * e))
}

/// The PF's summary converges to the Kalman filter's on a linear-Gaussian problem, its
/// squared error shrinking like 1/N (the error like N^-1/2).
///
/// For each N in {2000, 8000, 32000} the mean squared Mahalanobis error `m(N)` over
/// R = 120 seeded runs is measured; the least-squares slope of `ln m` on `ln N` must be
/// -1 within 3 standard errors (delta method: `se(ln m) = sd / (m sqrt R)`, propagated
/// through the slope over the three points). The constant `N m(N)` is not tested: it
/// depends on how degenerate the importance weights of each update are (the prior is
/// much wider than the likelihood here), which has no simple closed form. The particle
/// counts are large enough for the asymptotic regime: the first update keeps an
/// effective sample size of about N/9 (prior variance 400 m^2 against a 25 m^2 fix,
/// per axis a factor `(s_p^2 + s_r^2) / (s_r sqrt(2 s_p^2 + s_r^2)) = 2.96`), and the
/// self-normalised estimator's O(1/N) bias, squared, steepens the slope at small N (at
/// N = 500, 2000, 8000 the slope measured -1.15).
///
/// Two variants: sampling-importance-resampling (no kernel) and the regularised filter
/// with the shrunk kernel, which keeps the first two moments and so has no bias on a
/// Gaussian posterior. (Musso's unshrunk kernel inflates the covariance by `1 + h^2` at
/// every resampling, a bias of order `h^2 ~ N^-1/4` that dominates N^-1/2.)
#[test]
fn converges_to_the_kalman_filter_like_n_to_the_minus_half() {
    for (label, factor, shrink) in [("sir", 0.0, false), ("rpf-shrunk", 1.0, true)] {
        let ns = [2000usize, 8000, 32000];
        let reps = 120;
        let mut lx = Vec::new();
        let mut ly = Vec::new();
        let mut se = Vec::new();
        for (i, &n) in ns.iter().enumerate() {
            let config = PfConfig {
                particles: n,
                bandwidth_factor: factor,
                shrink,
                ..PfConfig::default()
            };
            let errs: Vec<f64> = (0..reps)
                .map(|r| linear_gaussian_error(&config, 10_000 * i as u64 + r as u64))
                .collect();
            let m = errs.iter().sum::<f64>() / reps as f64;
            let sd = (errs.iter().map(|e| (e - m).powi(2)).sum::<f64>() / (reps - 1) as f64).sqrt();
            eprintln!(
                "{label}: N = {n}: m(N) = {m:.3e}, N m(N) = {:.1}",
                n as f64 * m
            );
            lx.push((n as f64).ln());
            ly.push(m.ln());
            se.push(sd / (m * (reps as f64).sqrt()));
        }
        let xbar = lx.iter().sum::<f64>() / 3.0;
        let sxx: f64 = lx.iter().map(|x| (x - xbar).powi(2)).sum();
        let ybar = ly.iter().sum::<f64>() / 3.0;
        let slope = lx
            .iter()
            .zip(&ly)
            .map(|(x, y)| (x - xbar) * (y - ybar))
            .sum::<f64>()
            / sxx;
        let slope_se = lx
            .iter()
            .zip(&se)
            .map(|(x, s)| ((x - xbar) / sxx * s).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            (slope + 1.0).abs() < 3.0 * slope_se,
            "{label}: slope {slope} (se {slope_se}), want -1"
        );
    }
}

/// The fused three-pass bearing update (`update_bearing`, what the filter runs) gives the
/// same bits as the separate passes it replaces (`weight_bearing`, then `finish_update`:
/// normalise, moments, resampling), step by step: innovations, summaries, weights,
/// log-weights, ESS and particles (an odd particle count, so that the loops' remainders
/// run too; resampling happens along the way).
#[test]
fn fused_update_gives_the_same_bits_as_the_separate_passes() {
    let b = bearings();
    let prior = BearingPrior::literature(6000.0, 2.0, 0.02);
    let motion = NearlyConstantVelocity::new(1e-6).unwrap();
    for particles in [1001, 1024] {
        let config = PfConfig::with_particles(particles);
        let start = prior.initiate(b[0].value[0], &b[0].model.sensor).unwrap();
        let mut rng = ParticleRng::from_rng(&mut ChaCha8Rng::seed_from_u64(11));
        let mut a = ParticleCloud::from_gaussian(&start, config.particles, &mut rng).unwrap();
        let (mut c, mut rc) = (a.clone(), rng.clone());
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let mut resampled = 0;
        for w in b.windows(2) {
            let dt = w[1].t_s - w[0].t_s;
            let (z, sensor, sd) = (w[1].value[0], &w[1].model.sensor, w[1].model.sd_rad);
            a.propagate(&motion, dt, &mut rng);
            c.propagate(&motion, dt, &mut rc);
            let (ia, sa) = a
                .update_bearing(&config, (z, sensor, sd), &mut rng)
                .unwrap();
            let ic = c.weight_bearing(z, sensor, sd).unwrap();
            let sc = c.finish_update(&config, &mut rc).unwrap();
            assert_eq!(ia.value[0].to_bits(), ic.value[0].to_bits());
            assert_eq!(ia.cov[(0, 0)].to_bits(), ic.cov[(0, 0)].to_bits());
            assert_eq!(ia.nis.to_bits(), ic.nis.to_bits());
            assert_eq!(bits(sa.mean.as_slice()), bits(sc.mean.as_slice()));
            assert_eq!(bits(sa.cov.as_slice()), bits(sc.cov.as_slice()));
            assert_eq!(a.ess.to_bits(), c.ess.to_bits());
            for (p, q) in [
                (&a.x, &c.x),
                (&a.y, &c.y),
                (&a.vx, &c.vx),
                (&a.vy, &c.vy),
                (&a.w, &c.w),
                (&a.logw, &c.logw),
            ] {
                assert_eq!(bits(p), bits(q));
            }
            resampled += usize::from(a.ess == particles as f64);
        }
        assert!(resampled > 0, "no resampling in the test run");
    }
}

/// The first two passes of the fused update with AVX2 intrinsics (where the processor has
/// them: what `pass1` and `pass2` run) give the same bits as the portable loops: the
/// residuals, log-weights, weights and every lane of the sums, over offsets that cover
/// every branch of `atan2_lane` (both octant swaps, the `pi/12` reduction, negative `x`,
/// signed zeros, exact zeros) and log-weights clamped at both ends of `exp_neg`.
#[test]
fn avx2_passes_give_the_same_bits_as_the_portable_ones() {
    use super::fused::{pass1, pass1_portable, pass2, pass2_portable};
    let n = 1024;
    let mut x: Vec<f64> = (0..n)
        .map(|i| 5e3 * ((i as f64 * 0.731).sin() + 0.2 * (i % 7) as f64 - 0.6))
        .collect();
    let mut y: Vec<f64> = (0..n)
        .map(|i| 4e3 * ((i as f64 * 1.37).cos() - 0.1 * (i % 5) as f64))
        .collect();
    let (sx, sy) = (120.0, -35.0);
    // Exact zeros and signed zeros of the offsets, and points on the bearing's line.
    for (i, (a, b)) in [
        (0.0, 0.0),
        (-0.0, 0.0),
        (0.0, -0.0),
        (0.0, 7.0),
        (-3.0, 0.0),
    ]
    .into_iter()
    .enumerate()
    {
        x[i] = sx + a;
        y[i] = sy + b;
    }
    let w: Vec<f64> = (0..n)
        .map(|i| (1.0 + (i as f64 * 0.37).cos()) / n as f64)
        .collect();
    let mut logw: Vec<f64> = (0..n).map(|i| -800.0 + 1.6 * i as f64 % 900.0).collect();
    logw[10] = 0.0;
    logw[11] = -1e300;
    let (uy, ux) = 0.83f64.sin_cos();
    let k = -0.5 / (0.02f64 * 0.02);
    let (mut la, mut lb) = (logw.clone(), logw.clone());
    let (mut ra, mut rb) = (vec![0.0; n], vec![0.0; n]);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    // Also fewer particles than the interleaved blocks take at once, and counts that leave
    // one to three single blocks after them.
    for n4 in [4, 8, 12, 16, 20, 32, 1012, 1016, 1020] {
        let (mut la, mut lb) = (logw.clone(), logw.clone());
        let (mut ra, mut rb) = (vec![0.0; n], vec![0.0; n]);
        let a = pass1((&x, &y, &w), &mut la, &mut ra, (sx, sy), (ux, uy), k, n4);
        let b = pass1_portable((&x, &y, &w), &mut lb, &mut rb, (sx, sy), (ux, uy), k, n4);
        assert_eq!(bits(&ra), bits(&rb), "{n4}");
        assert_eq!(bits(&la), bits(&lb), "{n4}");
        assert_eq!(bits(&a.m1), bits(&b.m1), "{n4}");
        assert_eq!(bits(&a.mx), bits(&b.mx), "{n4}");
        assert_eq!(bits(&a.fin), bits(&b.fin), "{n4}");
    }
    let a = pass1((&x, &y, &w), &mut la, &mut ra, (sx, sy), (ux, uy), k, n);
    let b = pass1_portable((&x, &y, &w), &mut lb, &mut rb, (sx, sy), (ux, uy), k, n);
    assert_eq!(bits(&ra), bits(&rb));
    assert_eq!(bits(&la), bits(&lb));
    assert_eq!(bits(&a.m1), bits(&b.m1));
    assert_eq!(bits(&a.mx), bits(&b.mx));
    assert_eq!(bits(&a.fin), bits(&b.fin));
    // Pass 2 on the log-weights before the update too (spread over the clamp at -700).
    for (l, max) in [
        (&la, a.mx.iter().fold(f64::NEG_INFINITY, |p, &q| p.max(q))),
        (&logw, 0.0),
    ] {
        let (mut wa, mut wb) = (w.clone(), w.clone());
        let m1 = 1e-3;
        let a = pass2(&ra, l, &mut wa, m1, max, n);
        let b = pass2_portable(&ra, l, &mut wb, m1, max, n);
        assert_eq!(bits(&wa), bits(&wb));
        assert_eq!(bits(&a.m2), bits(&b.m2));
        assert_eq!(bits(&a.total), bits(&b.total));
        assert_eq!(bits(&a.sq), bits(&b.sq));
    }
}

/// The AVX2 passes against the portable ones on the inputs where their selects are written
/// differently (bitwise forms, MAXPD/MINPD for the clamp): offsets that are NaN, infinite,
/// signed zeros, on the diagonal `|dy| = |dx|` and on the `tan(pi/12)` boundary, and
/// log-weights that are NaN, infinite, above zero, at and beyond the clamp at -700 (the
/// same bits, every NaN counted as one value).
#[test]
fn avx2_passes_give_the_same_bits_on_non_finite_and_edge_inputs() {
    use super::fused::{pass1, pass1_portable, pass2, pass2_portable};
    let t = 0.267_949_192_431_122_7;
    let specials = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        t,
        -t,
        1e-300,
        -1e300,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MIN_POSITIVE,
    ];
    let m = specials.len();
    let n = m * m + 4 * 7;
    let mut x = vec![0.0; n];
    let mut y = vec![0.0; n];
    for i in 0..m * m {
        (x[i], y[i]) = (specials[i % m], specials[i / m]);
    }
    for i in m * m..n {
        (x[i], y[i]) = ((i as f64 * 0.7).sin(), (i as f64 * 1.9).cos());
    }
    let w: Vec<f64> = (0..n).map(|i| (1 + i % 3) as f64 / n as f64).collect();
    let lspecial = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        5.0,
        0.0,
        -0.0,
        -700.0,
        -700.5,
        -1e308,
        -3.3,
    ];
    let logw: Vec<f64> = (0..n).map(|i| lspecial[i % lspecial.len()]).collect();
    // Every NaN as one value: which operand's NaN an operation passes on is not fixed
    // (the compiler may swap a sum's operands), and the filter stops at any NaN anyway.
    let bits = |v: &[f64]| {
        v.iter()
            .map(|x| {
                if x.is_nan() {
                    f64::NAN.to_bits()
                } else {
                    x.to_bits()
                }
            })
            .collect::<Vec<_>>()
    };
    let (uy, ux) = 0.5f64.sin_cos();
    let n4 = n / 4 * 4;
    for (s, u) in [
        ((0.0, 0.0), (1.0, 0.0)),
        ((0.0, 0.0), (ux, uy)),
        ((0.5, -0.25), (ux, -uy)),
    ] {
        let (mut la, mut lb) = (logw.clone(), logw.clone());
        let (mut ra, mut rb) = (vec![0.0; n], vec![0.0; n]);
        let a = pass1((&x, &y, &w), &mut la, &mut ra, s, u, -2.0, n4);
        let b = pass1_portable((&x, &y, &w), &mut lb, &mut rb, s, u, -2.0, n4);
        assert_eq!(bits(&ra), bits(&rb));
        assert_eq!(bits(&la), bits(&lb));
        assert_eq!(bits(&a.m1), bits(&b.m1));
        assert_eq!(bits(&a.mx), bits(&b.mx));
        assert_eq!(bits(&a.fin), bits(&b.fin));
        for max in [0.0, -1.0, 2.0] {
            let (mut wa, mut wb) = (w.clone(), w.clone());
            let a = pass2(&ra, &logw, &mut wa, 1e-3, max, n4);
            let b = pass2_portable(&ra, &logw, &mut wb, 1e-3, max, n4);
            assert_eq!(bits(&wa), bits(&wb));
            assert_eq!(bits(&a.m2), bits(&b.m2));
            assert_eq!(bits(&a.total), bits(&b.total));
            assert_eq!(bits(&a.sq), bits(&b.sq));
        }
    }
}

/// Systematic resampling with the stores and running maximum gives the same particles as
/// the counts and running sum it replaced (`resample_systematic_by_counts`), and leaves the
/// generator in the same state: over weights with long runs of zeros and of negligible
/// weights (where consecutive particles share the end of their copies), a few dominant
/// particles, a weight at the very end, equal weights, and a particle count that is not a
/// multiple of four.
#[test]
fn resampling_by_stores_gives_the_same_particles_as_by_counts() {
    let (state, bits) = super::tests_resample::resample_fixture();
    for n in [16usize, 203, 1024] {
        let mut rng = ParticleRng::from_rng(&mut ChaCha8Rng::seed_from_u64(n as u64));
        let base = ParticleCloud::from_gaussian(&state, n, &mut rng).unwrap();
        let shapes: [&dyn Fn(usize) -> f64; 5] = [
            &|i| if i % 97 == 3 { 1.0 } else { 0.0 },
            &|i| {
                if i % 13 == 0 {
                    -0.5 * (i as f64)
                } else {
                    -800.0
                }
            },
            &|i| -((i as f64 * 0.37).sin() * 6.0).powi(2),
            &|i| if i + 1 == n { 0.0 } else { -1e3 },
            &|_| 0.0,
        ];
        for (s, shape) in shapes.iter().enumerate() {
            let mut c = base.clone();
            for (i, l) in c.logw.iter_mut().enumerate() {
                *l = shape(i);
            }
            c.normalise().unwrap();
            for seed in 0..8u64 {
                let (mut a, mut b) = (c.clone(), c.clone());
                let mut ra = ParticleRng::from_rng(&mut ChaCha8Rng::seed_from_u64(100 + seed));
                let mut rb = ra.clone();
                a.resample_systematic(&mut ra, false);
                b.resample_systematic_by_counts(&mut rb);
                for (p, q) in [(&a.x, &b.x), (&a.y, &b.y), (&a.vx, &b.vx), (&a.vy, &b.vy)] {
                    assert_eq!(bits(p), bits(q), "n {n}, shape {s}, seed {seed}");
                }
                assert_eq!(bits(&a.w), bits(&b.w));
                assert_eq!(bits(&a.logw), bits(&b.logw));
                assert_eq!(a.ess.to_bits(), b.ess.to_bits());
                assert_eq!(ra.uniform().to_bits(), rb.uniform().to_bits());
            }
        }
    }
}
