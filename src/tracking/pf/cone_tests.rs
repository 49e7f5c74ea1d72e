//! Statistical tests of the particle filter on cones ([`super::cones`]) on a small seeded
//! study whose truth is drawn from the filter's own model: the initial state from the
//! filter's initial port Gaussian given the first cone, the motion from the
//! nearly-constant-velocity model with its process noise, the later cones from the noise
//! law (the paper's hull line array, its turn at 12 min; `ambiguity::tests` fixtures). On
//! such a study the exact posterior is consistent: its NEES has mean 4 at every sample.
//! (A truth drawn on the port side only is no loss of generality: the filter and the cone
//! are symmetric in the array axis.)

use nalgebra::Vector2;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

use super::super::ambiguity::tests::{SD, law, motion, ship_poses};
use super::super::ambiguity::{AxisFrame, ConeObservation, SidePoint};
use super::super::gsckf::run_gsckf_cones;
use super::super::models::MotionModel;
use super::super::state::{GaussianState, StateMatrix, StateVector, cholesky, spd_inverse};
use super::super::{
    BearingPrior, GsCkf, GsCkfConfig, LineArrayModel, ParticleFilter, PfConfig, Side, run_pf_cones,
};
use crate::units;

/// `(x - m)^T P^-1 (x - m)`.
fn nees(g: &GaussianState, x: &StateVector) -> f64 {
    let e = g.mean - x;
    e.dot(&(spd_inverse(&g.cov, "nees").unwrap() * e))
}

/// The two-sided `prob` band of the average of `runs` chi-square(4) variables.
fn chi2_band(runs: u32, prob: f64) -> (f64, f64) {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    let k = f64::from(4 * runs);
    let d = ChiSquared::new(k).unwrap();
    let a = (1.0 - prob) / 2.0;
    (
        d.inverse_cdf(a) / f64::from(runs),
        d.inverse_cdf(1.0 - a) / f64::from(runs),
    )
}

fn prior() -> BearingPrior {
    BearingPrior::literature(5000.0, units::knots_to_mps(4.0), SD)
}

/// One run of the study (seed `seed`): the observations and the truth at each sample.
fn draw_run(seed: u64) -> (Vec<ConeObservation>, Vec<StateVector>) {
    let poses = ship_poses(true);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
    let p0 = &poses[0];
    let z1 = LineArrayModel::new(p0, 0.0, 1.0)
        .unwrap()
        .cone_to(&Vector2::new(4928.6, 842.0));
    let pr = BearingPrior {
        bearing_sd_rad: law().sd_at(z1),
        ..prior()
    };
    let g = AxisFrame::of(p0).world_of(&pr.initiate(z1, &Vector2::zeros()).unwrap());
    let l = *cholesky(g.cov, "prior").unwrap().l();
    let mut x = g.mean + l * StateVector::from_fn(|_, _| normal());
    let m = motion();
    let (mut obs, mut truth) = (Vec::new(), Vec::new());
    for (k, p) in poses.iter().enumerate() {
        if k > 0 {
            let dt = p.t - poses[k - 1].t;
            let q = m.predict_covariance(&x, &StateMatrix::zeros(), dt);
            let lq = *cholesky(q, "Q").unwrap().l();
            x = m.propagate(&x, dt) + lq * StateVector::from_fn(|_, _| normal());
        }
        truth.push(x);
        let cone = if k == 0 {
            z1
        } else {
            let beta = LineArrayModel::new(p, 0.0, 1.0)
                .unwrap()
                .cone_to(&Vector2::new(x[0], x[1]));
            law().noisy(beta, normal())
        };
        obs.push(ConeObservation {
            t_s: p.t,
            pose: *p,
            target_depth_m: 0.0,
            cone: Some(cone),
        });
    }
    (obs, truth)
}

/// The PF's run, `None` if it failed (a degenerate set: a lost track).
fn try_pf(obs: &[ConeObservation], particles: usize, seed: u64) -> Option<Vec<SidePoint>> {
    let f = ParticleFilter::new("pf", PfConfig::with_particles(particles)).unwrap();
    let mut seeder = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    run_pf_cones(&f, &mut seeder, &motion(), &prior(), &law(), obs, &mut out).ok()?;
    Some(out)
}

fn pf(obs: &[ConeObservation], particles: usize, seed: u64) -> Vec<SidePoint> {
    try_pf(obs, particles, seed).expect("the particle filter failed")
}

fn gsckf(obs: &[ConeObservation]) -> Vec<SidePoint> {
    let gs = GsCkf::new("gsckf", GsCkfConfig::default()).unwrap();
    let mut out = Vec::new();
    run_gsckf_cones(&gs, &motion(), &prior(), &law(), obs, &mut out).unwrap();
    out
}

/// The PF's NEES (merged estimate) on the study: the time average of each run, averaged
/// over `R = 60` runs (2048 particles), lies in the two-sided 99 % band of the average of
/// `R` chi-square(4) variables, its lower end divided by `1 + h^2` for the bandwidth `h`
/// of a side's kernel (`N_s = 1024` particles, the larger `h`). A consistent filter's
/// ANEES is 4; the band is conservative for time averages (a run's time average varies
/// less than one sample's NEES), and the regularisation kernel without shrinkage (the
/// default, Musso et al. 2001) widens the set's covariance by `1 + h^2` at a resampling,
/// which scales the NEES down by as much (the filter's known conservative side). The
/// filter before progressive correction failed the upper end by orders of magnitude
/// (single particles carrying all the weight, covariances singular to rounding).
#[test]
fn the_pf_anees_is_inside_the_chi_square_band() {
    let runs = 60u32;
    let mut total = 0.0;
    for seed in 0..runs {
        let (obs, truth) = draw_run(u64::from(seed));
        let pts = pf(&obs, 2048, 7000 + u64::from(seed));
        let run_mean = pts
            .iter()
            .zip(&truth)
            .map(|(p, x)| nees(&p.merged, x))
            .sum::<f64>()
            / pts.len() as f64;
        total += run_mean;
    }
    let anees = total / f64::from(runs);
    let (lo, hi) = chi2_band(runs, 0.99);
    let h = PfConfig::with_particles(1024).bandwidth();
    let lo = lo / (1.0 + h * h);
    assert!(
        (lo..=hi).contains(&anees),
        "ANEES {anees} outside the 99 % band [{lo}, {hi}]"
    );
}

/// With the side resolved (the true side's probability above 0.99 at the end, as it is
/// after the turn) the PF and the cone GS-CKF estimate the same posterior: on 40 runs of the
/// study (4096 particles) their final position RMSEs agree within 15 % plus four Monte Carlo
/// standard errors of the ratio (delta method on the paired squared errors,
/// `se(r) = r sd(d) / (2 sqrt(R) mean(e_g^2))` with `d = e_p^2 / r^2 - e_g^2`, 15 % the
/// difference allowed between two approximations of one posterior; runs where both kept
/// their tracks), and the PF resolves the true side in at least as many runs as the GS-CKF
/// minus two. The PF may lose a track (a degenerate set, a typed failure) in at most 2 of
/// the 40 runs (this study draws targets from the whole prior, down to a few hundred metres
/// of range).
#[test]
fn with_the_side_known_the_pf_agrees_with_the_gsckf() {
    let runs = 40;
    let (mut ep, mut eg) = (Vec::new(), Vec::new());
    let (mut right_p, mut right_g, mut lost) = (0, 0, 0);
    for seed in 0..runs {
        let (obs, truth) = draw_run(100 + seed);
        let x = truth.last().unwrap();
        let t = Vector2::new(x[0], x[1]);
        let g = gsckf(&obs);
        let Some(p) = try_pf(&obs, 4096, 9000 + seed) else {
            lost += 1;
            continue;
        };
        let (lp, lg) = (p.last().unwrap(), g.last().unwrap());
        right_p += usize::from(lp.p_side(Side::Port) > 0.99);
        right_g += usize::from(lg.p_side(Side::Port) > 0.99);
        ep.push((lp.merged.position() - t).norm_squared());
        eg.push((lg.merged.position() - t).norm_squared());
    }
    assert!(lost <= 2, "the pf lost {lost} of {runs} tracks");
    let n = ep.len() as f64;
    let (mp, mg) = (ep.iter().sum::<f64>() / n, eg.iter().sum::<f64>() / n);
    let r = (mp / mg).sqrt();
    let d: Vec<f64> = ep.iter().zip(&eg).map(|(a, b)| a / (r * r) - b).collect();
    let md = d.iter().sum::<f64>() / n;
    let sd = (d.iter().map(|v| (v - md).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let se = r * sd / (2.0 * n.sqrt() * mg);
    assert!(
        (r - 1.0).abs() < 0.15 + 4.0 * se,
        "RMSE ratio pf / gsckf {r} (se {se}; pf {} m, gsckf {} m)",
        mp.sqrt(),
        mg.sqrt()
    );
    assert!(
        right_p + 2 >= right_g,
        "pf resolved {right_p}, gsckf {right_g}"
    );
}

/// The filter is deterministic given its seed (the same bits twice), and a different seed
/// gives a different run.
#[test]
fn the_pf_is_deterministic_in_its_seed() {
    let (obs, _) = draw_run(3);
    let a = pf(&obs, 1024, 11);
    let b = pf(&obs, 1024, 11);
    let c = pf(&obs, 1024, 12);
    assert_eq!(a, b);
    assert_ne!(a, c);
}
