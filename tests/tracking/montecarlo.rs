//! Monte Carlo agreement with FilterPy on the hull benchmark (1000 runs).
//!
//! Our runs draw from rand_chacha (ChaCha8Rng seeded with 20040601, run i on stream i),
//! FilterPy's from numpy: the two ensembles are independent samples of the same
//! experiment, so the statistics must agree within their sampling errors. Each run draws,
//! in order: process noise (29 x 4 standard normals), bearing noise (30), r0 (redrawn while
//! <= 600 m), s0 (redrawn while <= 0.6 kn), as the Python study does.
//!
//! Tests (all with the reference's definitions, tools/crosscheck/python/README.md):
//! - final position RMSE over kept runs: |ours - theirs| <= 3 sqrt(se_ours^2 + se_theirs^2),
//!   delta-method se = sd(e^2) / (2 sqrt(n) RMSE) (a 3-sigma test: false alarm 0.27% per
//!   comparison);
//! - every sample's RMSE within 4 combined se (30 correlated samples per filter; with
//!   Bonferroni the family-wise false-alarm rate is below 30 x 6.3e-5 = 0.2%);
//! - track losses (final error > 1 km): the exact conditional binomial test of equal loss
//!   probabilities: given m = a + b losses in two samples of equal size, a ~ Bin(m, 1/2)
//!   under H0; two-sided p = min(1, 2 min(P[X <= a], P[X >= a])) must be >= 0.0027 (the
//!   3-sigma level). Counts this small make a normal two-proportion z test unreliable.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use towed_tma::metrics::{TrackLoss, evaluate_run};
use towed_tma::tracking::{
    Ekf, Filter, PriorDraw, SigmaPointKf, UpdatePoints, run_bearings, truth,
};
use towed_tma::units;

use crate::common::{self, Table};

const RUNS: u32 = 1000;
const SEED: u64 = 20040601;

/// Streaming mean and variance of e^2 per sample over kept runs (Welford 1962).
#[derive(Clone)]
struct Stats {
    n: Vec<f64>,
    mean: Vec<f64>,
    m2: Vec<f64>,
    lost: u32,
    failed: u32,
}

impl Stats {
    fn new() -> Self {
        Stats {
            n: vec![0.0; common::N],
            mean: vec![0.0; common::N],
            m2: vec![0.0; common::N],
            lost: 0,
            failed: 0,
        }
    }
    fn add(&mut self, e2: &[f64]) {
        for (k, &x) in e2.iter().enumerate() {
            self.n[k] += 1.0;
            let d = x - self.mean[k];
            self.mean[k] += d / self.n[k];
            self.m2[k] += d * (x - self.mean[k]);
        }
    }
    fn rmse(&self, k: usize) -> f64 {
        self.mean[k].sqrt()
    }
    fn se(&self, k: usize) -> f64 {
        let sd = (self.m2[k] / (self.n[k] - 1.0)).sqrt();
        sd / (2.0 * self.n[k].sqrt() * self.rmse(k))
    }
}

struct Reference {
    runs_kept: f64,
    rmse: Vec<f64>,
    se: Vec<f64>,
    lost: u32,
}

fn reference(filter: &str) -> Reference {
    let s = Table::read("hull_mc_summary.csv");
    let row = (0..s.rows.len())
        .find(|&r| s.s(r, "library") == "filterpy" && s.s(r, "filter") == filter)
        .unwrap();
    let lost = s.f(row, "runs_lost") as u32;
    let p = Table::read("hull_mc_per_step.csv");
    let rows: Vec<usize> = (0..p.rows.len())
        .filter(|&r| p.s(r, "library") == "filterpy" && p.s(r, "filter") == filter)
        .collect();
    assert_eq!(rows.len(), common::N);
    let n = p.f(rows[0], "runs_kept");
    let rmse: Vec<f64> = rows.iter().map(|&r| p.f(r, "rmse_pos_m")).collect();
    let se = rows
        .iter()
        .zip(&rmse)
        .map(|(&r, m)| p.f(r, "sd_sq_pos_m2") / (2.0 * n.sqrt() * m))
        .collect::<Vec<_>>();
    // Our reading of se agrees with the summary's.
    let se_final = s.f(row, "se_final_rmse_pos_m");
    assert!((se[common::N - 1] - se_final).abs() < 1e-9 * se_final);
    Reference {
        runs_kept: n,
        rmse,
        se,
        lost,
    }
}

/// Two-sided exact conditional binomial p-value for `a` vs `b` events in equal samples.
fn binomial_p(a: u32, b: u32) -> f64 {
    let m = a + b;
    if m == 0 {
        return 1.0;
    }
    // P[X = k] for X ~ Bin(m, 1/2), by logs.
    let ln_choose = |k: u32| -> f64 {
        (1..=k)
            .map(|i| f64::from(m - k + i).ln() - f64::from(i).ln())
            .sum()
    };
    let pk = |k: u32| (ln_choose(k) - f64::from(m) * std::f64::consts::LN_2).exp();
    let lower: f64 = (0..=a).map(pk).sum();
    let upper: f64 = (a..=m).map(pk).sum();
    (2.0 * lower.min(upper)).min(1.0)
}

fn one_filter<F: Filter>(filter: &F, stats: &mut Stats, ctx: &RunInputs) {
    let loss = TrackLoss::default();
    match run_bearings(filter, &common::motion(), &ctx.prior, &ctx.bearings) {
        Ok(track) => {
            let m = evaluate_run(&track, &ctx.truth, &loss).unwrap();
            if m.lost {
                stats.lost += 1;
            } else {
                let e2: Vec<f64> = m.samples.iter().map(|s| s.pos_err_m.powi(2)).collect();
                stats.add(&e2);
            }
        }
        Err(_) => {
            stats.lost += 1;
            stats.failed += 1;
        }
    }
}

struct RunInputs {
    truth: Vec<towed_tma::tracking::StateVector>,
    bearings: Vec<towed_tma::tracking::BearingMeasurement>,
    prior: towed_tma::tracking::BearingPrior,
}

#[test]
fn monte_carlo_agrees_with_filterpy() {
    let times = common::times();
    let sensors = common::hull_sensors();
    let x0 = common::target0();
    let motion = common::motion();
    let r_true = (x0.xy() - sensors[0]).norm();
    let s_true = units::knots_to_mps(4.0);
    let sd = common::sd();

    let ekf = Ekf::new();
    let ukf = SigmaPointKf::unscented(1.0, 2.0, -1.0).unwrap();
    let ukf_p = ukf.with_update_points(UpdatePoints::Propagate);
    let ckf = SigmaPointKf::cubature();
    let mut stats = vec![Stats::new(); 4];
    let start = std::time::Instant::now();
    for i in 0..RUNS {
        let mut rng = ChaCha8Rng::seed_from_u64(SEED);
        rng.set_stream(u64::from(i));
        let truth = truth::random_trajectory(&motion, &x0, &times, &mut rng).unwrap();
        let bearings =
            truth::bearing_measurements(&times, &truth, &sensors, &sensors, sd, sd, &mut rng)
                .unwrap();
        let (r0, s0) = PriorDraw::default().draw(&mut rng, r_true, s_true).unwrap();
        let ctx = RunInputs {
            truth,
            bearings,
            prior: common::prior(r0, s0),
        };
        one_filter(&ekf, &mut stats[0], &ctx);
        one_filter(&ukf, &mut stats[1], &ctx);
        one_filter(&ukf_p, &mut stats[2], &ctx);
        one_filter(&ckf, &mut stats[3], &ctx);
    }
    let elapsed = start.elapsed();

    let last = common::N - 1;
    println!(
        "Monte Carlo, {RUNS} runs x 4 filters in {:.1} ms",
        elapsed.as_secs_f64() * 1e3
    );
    println!(
        "{:<14} {:>5} {:>10} {:>8} | {:<14} {:>5} {:>10} {:>8} | {:>6} {:>7}",
        "ours", "lost", "final RMSE", "se", "FilterPy", "lost", "final RMSE", "se", "z", "p(loss)"
    );
    let pairs = [
        (0usize, "EKF", "ekf"),
        (1, "UKF redraw", "ukf_redraw"),
        (2, "UKF propagate", "ukf_propagate"),
    ];
    let mut failures = Vec::new();
    for (j, ours, theirs) in pairs {
        let s = &stats[j];
        let r = reference(theirs);
        assert_eq!(s.failed, 0, "{ours}: filter failures");
        assert_eq!(r.runs_kept as u32 + r.lost, RUNS);
        let comb = |k: usize| (s.se(k).powi(2) + r.se[k].powi(2)).sqrt();
        let z = (s.rmse(last) - r.rmse[last]) / comb(last);
        let p = binomial_p(s.lost, r.lost);
        println!(
            "{ours:<14} {:>5} {:>10.2} {:>8.2} | {theirs:<14} {:>5} {:>10.2} {:>8.2} | {z:>6.2} \
             {p:>7.3}",
            s.lost,
            s.rmse(last),
            s.se(last),
            r.lost,
            r.rmse[last],
            r.se[last]
        );
        if z.abs() > 3.0 {
            failures.push(format!("{ours}: final RMSE z = {z:.2}"));
        }
        if p < 0.0027 {
            failures.push(format!(
                "{ours}: losses {} vs {} (p = {p:.2e})",
                s.lost, r.lost
            ));
        }
        let mut zmax = 0.0f64;
        for k in 0..common::N {
            let zk = (s.rmse(k) - r.rmse[k]) / comb(k);
            zmax = zmax.max(zk.abs());
            if zk.abs() > 4.0 {
                failures.push(format!("{ours}: sample {k} RMSE z = {zk:.2}"));
            }
        }
        println!("{:<14} max |z| over the 30 samples: {zmax:.2}", "");
    }
    let c = &stats[3];
    println!(
        "{:<14} {:>5} {:>10.2} {:>8.2} | (no reference)",
        "CKF",
        c.lost,
        c.rmse(last),
        c.se(last)
    );
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn binomial_p_value_sanity() {
    assert_eq!(binomial_p(0, 0), 1.0);
    assert!((binomial_p(3, 3) - 1.0).abs() < 1e-12);
    // Bin(10, 1/2): P[X <= 1] = 11/1024.
    assert!((binomial_p(1, 9) - 22.0 / 1024.0).abs() < 1e-12);
}
