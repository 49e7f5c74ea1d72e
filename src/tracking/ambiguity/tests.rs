use super::*;
use crate::tracking::{Ekf, SigmaPointKf};
use crate::units;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::PI;

pub(crate) const SD: f64 = 1.5 * PI / 180.0;

pub(crate) fn law() -> ConeNoise {
    ConeNoise::Cosine {
        sd_u: SD,
        cap_rad: 10.0 * PI / 180.0,
    }
}

pub(crate) fn motion() -> NearlyConstantVelocity {
    NearlyConstantVelocity::new(9e-6).unwrap()
}

/// A hull line array (heading = course) on the paper's ship track, 30 samples a minute
/// apart: course 140 deg (nautical) until 12 min, a 30 deg/min port turn to 20 deg, then
/// straight; `turn = false` keeps it on 140 deg. Poses integrated at 1 s.
pub(crate) fn ship_poses(turn: bool) -> Vec<SensorPose> {
    let v = units::knots_to_mps(5.0);
    let mut pos = Vector2::zeros();
    let mut out = Vec::new();
    let mut course: f64 = 140.0;
    for s in 0..=(29 * 60) {
        let t = s as f64;
        if s % 60 == 0 {
            out.push(SensorPose {
                t,
                position: pos,
                heading: units::nautical_deg_to_math_rad(course),
                depth: 0.0,
                pitch: 0.0,
            });
        }
        if turn && (720.0..960.0).contains(&t) {
            course -= 0.5;
        }
        pos += units::unit(units::nautical_deg_to_math_rad(course)) * v;
    }
    out
}

/// The paper's target from t = 0, constant velocity.
pub(crate) fn target(t: f64) -> StateVector {
    let v = units::velocity_from_nautical(units::knots_to_mps(4.0), 220.0);
    StateVector::new(4928.6 + v.x * t, 842.0 + v.y * t, v.x, v.y)
}

pub(crate) fn cones(poses: &[SensorPose], seed: u64, noise_free: bool) -> Vec<ConeObservation> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    poses
        .iter()
        .map(|p| {
            let x = target(p.t);
            let m = LineArrayModel::new(p, 0.0, 1.0).unwrap();
            let beta = m.cone_to(&Vector2::new(x[0], x[1]));
            let n: f64 = StandardNormal.sample(&mut rng);
            let z = if noise_free {
                beta
            } else {
                law().noisy(beta, n)
            };
            ConeObservation {
                t_s: p.t,
                pose: *p,
                target_depth_m: 0.0,
                cone: Some(z),
            }
        })
        .collect()
}

pub(crate) fn prior() -> BearingPrior {
    BearingPrior::literature(5000.0, units::knots_to_mps(4.0), SD)
}

fn filters() -> (Ekf, SigmaPointKf, SigmaPointKf) {
    (
        Ekf::new(),
        SigmaPointKf::unscented(1.0, 2.0, -1.0).unwrap(),
        SigmaPointKf::cubature(),
    )
}

fn run<F: Filter>(f: &F, obs: &[ConeObservation]) -> Vec<SidePoint> {
    let mut out = Vec::new();
    run_two_sided(f, &motion(), &prior(), &law(), obs, &mut out).unwrap();
    out
}

/// Mirror of a world-frame position in the line through `p` along its heading.
fn mirror_in(p: &SensorPose, x: &Vector2<f64>) -> Vector2<f64> {
    let a = units::unit(p.heading);
    let d = x - p.position;
    p.position + 2.0 * a.dot(&d) * a - d
}

/// On a straight tow (course 140 deg, the axis not along a frame axis) the two hypotheses
/// stay mirror images and the weights stay at 1/2 exactly: for the EKF, UKF and CKF, over 30
/// noisy samples of each of 5 seeds (the sensor positions rotated into the axis frame are
/// ~1e-13 m off the axis and snapped onto it; the starboard side is then the port side's
/// mirror by construction, whatever the order of a sigma-point filter's sums).
#[test]
fn weights_stay_half_on_a_straight_tow() {
    let poses = ship_poses(false);
    let (ekf, ukf, ckf) = filters();
    for seed in 0..5 {
        let obs = cones(&poses, seed, false);
        let runs = [run(&ekf, &obs), run(&ukf, &obs), run(&ckf, &obs)];
        for (name, pts) in ["ekf", "ukf", "ckf"].iter().zip(&runs) {
            for (p, o) in pts.iter().zip(&obs) {
                assert!(
                    p.p_starboard == 0.5,
                    "{name} seed {seed} t {}: {}",
                    p.t_s,
                    p.p_starboard
                );
                let ghost = mirror_in(&o.pose, &p.port().position());
                assert!((ghost - p.starboard().position()).norm() < 1e-6);
            }
        }
    }
}

/// After the paper's turn the true side wins (the port side: the target bears 80 deg with
/// the array heading 140 deg), and the merged estimate follows the true hypothesis. Noise
/// free, so the verdict is deterministic.
#[test]
fn the_turn_resolves_the_true_side() {
    let poses = ship_poses(true);
    let obs = cones(&poses, 0, true);
    let x0 = target(0.0);
    assert_eq!(
        Side::of(
            &crate::sensor::array_axis(&poses[0]),
            &(Vector2::new(x0[0], x0[1]) - poses[0].position)
        ),
        Some(Side::Port)
    );
    let (ekf, ukf, ckf) = filters();
    for pts in [run(&ekf, &obs), run(&ukf, &obs), run(&ckf, &obs)] {
        // Exactly 1/2 before the turn (samples 0..=12), resolved by the end.
        assert!((pts[12].p_starboard - 0.5).abs() < 1e-12);
        let last = pts.last().unwrap();
        assert!(last.p_side(Side::Port) > 0.99, "{}", last.p_starboard);
        let truth = target(last.t_s);
        let e = (last.merged.position() - Vector2::new(truth[0], truth[1])).norm();
        assert!(e < 200.0, "{e}");
    }
}

/// The target crosses the forward endfire of a straight tow: the hypothesis started on
/// port follows it through the axis onto the starboard side (its state is continuous; a
/// fixed-side bearing conversion would reflect it back), and the other follows the ghost.
#[test]
fn a_hypothesis_follows_its_target_through_endfire() {
    // Array heading east at 2.5 m/s; target 4 km ahead and 1 km to port, crossing to
    // starboard at 3 m/s southward.
    let poses: Vec<SensorPose> = (0..30)
        .map(|k| {
            let t = 60.0 * k as f64;
            SensorPose {
                t,
                position: Vector2::new(2.5 * t, 0.0),
                heading: 0.0,
                depth: 0.0,
                pitch: 0.0,
            }
        })
        .collect();
    let tgt = |t: f64| StateVector::new(4000.0, 1000.0 - 1.2 * t, 0.0, -1.2);
    let obs: Vec<ConeObservation> = poses
        .iter()
        .map(|p| {
            let x = tgt(p.t);
            let m = LineArrayModel::new(p, 0.0, 1.0).unwrap();
            ConeObservation {
                t_s: p.t,
                pose: *p,
                target_depth_m: 0.0,
                cone: Some(m.cone_to(&Vector2::new(x[0], x[1]))),
            }
        })
        .collect();
    // The truth crosses the axis at t = 833 s.
    let p = BearingPrior {
        range_sd_m: 100.0,
        speed_sd_mps: 0.2,
        course_sd_rad: 0.05,
        ..BearingPrior::literature(4000f64.hypot(1000.0), 1.2, SD)
    };
    let mut out = Vec::new();
    let noise = ConeNoise::Constant { sd_rad: SD };
    // The prior's course is z1 + pi (towards the sensor): give the filter the truth's
    // velocity instead by a small motion noise and a tight prior is not possible through
    // `initiate`, so accept its course and check the side and continuity only.
    run_two_sided(&Ekf::new(), &motion(), &p, &noise, &obs, &mut out).unwrap();
    let last = out.last().unwrap();
    let truth = tgt(last.t_s);
    // The port-started hypothesis is now on the starboard side (y < 0), near the truth.
    assert!(last.port().mean[1] < -200.0, "{}", last.port().mean);
    assert!(
        (last.port().position() - Vector2::new(truth[0], truth[1])).norm() < 500.0,
        "{} vs {}",
        last.port().mean,
        truth
    );
    // And the other one is its mirror on the port side.
    assert!(last.starboard().mean[1] > 200.0);
    for w in out.windows(2) {
        assert!((w[1].port().position() - w[0].port().position()).norm() < 300.0);
    }
}

/// A blind sample predicts without updating: the weights do not move.
#[test]
fn blind_samples_are_predictions() {
    let poses = ship_poses(true);
    let mut obs = cones(&poses, 3, false);
    for o in obs.iter_mut().skip(16).take(3) {
        o.cone = None;
    }
    let pts = run(&Ekf::new(), &obs);
    for k in 16..19 {
        assert_eq!(pts[k].p_starboard, pts[15].p_starboard);
        assert!(pts[k].innovation.is_none());
    }
    let mut out = Vec::new();
    obs[0].cone = None;
    let e = run_two_sided(&Ekf::new(), &motion(), &prior(), &law(), &obs, &mut out).unwrap_err();
    assert_eq!(e.step, 0);
}

#[test]
fn frame_round_trip_and_exact_mirror() {
    let pose = SensorPose {
        t: 0.0,
        position: Vector2::new(120.0, -40.0),
        heading: 2.2,
        depth: 0.0,
        pitch: 0.0,
    };
    let g = prior().initiate(0.4, &Vector2::new(3.0, 4.0)).unwrap();
    let f = AxisFrame::of(&pose);
    let back = f.world_of(&f.frame_of(&g));
    assert!((back.mean - g.mean).norm() < 1e-9);
    assert!((back.cov - g.cov).norm() < 1e-9 * g.cov.norm());
    let m = mirror_state(&mirror_state(&g));
    assert_eq!(m, g);
}

/// Every bit of a run's output (signed zeros told apart).
fn bits(pts: &[SidePoint]) -> Vec<u64> {
    let mut out = Vec::new();
    for p in pts {
        out.push(p.t_s.to_bits());
        out.push(p.p_starboard.to_bits());
        for g in [&p.merged, &p.port(), &p.starboard()] {
            out.extend(g.mean.iter().chain(g.cov.iter()).map(|v| v.to_bits()));
        }
        if let Some(i) = p.innovation {
            out.extend([
                i.value[0].to_bits(),
                i.cov[(0, 0)].to_bits(),
                i.nis.to_bits(),
            ]);
        }
    }
    out
}

/// The one-filter-per-side run ([`pair::run_pair`]) gives the general bank's bits with one
/// component per side, with the exact-mirror rule (the starboard update of an exact mirror
/// pair on the first axis computed as the port one's mirror) and without it; for the EKF
/// ([`Filter::mirror_exact`]) the rule gives the bits of the full computation: straight and
/// turning tows, noisy and noise-free cones, 5 seeds, a blind sample in the middle. The
/// test can fail: for the UKF and the CKF (whose mirrored sigma points come in another
/// order) the rule does change bits, which is why it is a rule for them.
#[test]
fn one_filter_per_side_and_its_mirror_rule_give_the_general_banks_bits() {
    let (ekf, ukf, ckf) = filters();
    let (m, pr, n, one) = (motion(), prior(), law(), SideBankConfig::single());
    let mut sigma_rule_differs = [false, false];
    for turn in [false, true] {
        let poses = ship_poses(turn);
        for seed in 0..5 {
            for noise_free in [false, true] {
                let mut obs = cones(&poses, seed, noise_free);
                obs[7].cone = None;
                let case = format!("turn {turn} seed {seed} noise-free {noise_free}");
                // (general with the rule, pair with it, general without, pair without)
                fn four<F: Filter>(
                    f: &F,
                    m: &NearlyConstantVelocity,
                    pr: &BearingPrior,
                    n: &ConeNoise,
                    one: &SideBankConfig,
                    obs: &[ConeObservation],
                ) -> [Vec<u64>; 4] {
                    let mut out: [Vec<u64>; 4] = Default::default();
                    for (k, mirror) in [true, false].into_iter().enumerate() {
                        let mut g = Vec::new();
                        run_bank_with(f, m, pr, n, one, obs, &mut g, mirror).unwrap();
                        assert_eq!(g.len(), obs.len());
                        let mut a = Vec::new();
                        pair::run_pair_with(f, m, pr, n, obs, &mut a, mirror).unwrap();
                        out[2 * k] = bits(&g);
                        out[2 * k + 1] = bits(&a);
                    }
                    out
                }
                let [g, a, g0, a0] = four(&ekf, &m, &pr, &n, &one, &obs);
                assert!(g == a && g0 == a0 && g == g0, "ekf {case}");
                let mut public = Vec::new();
                run_two_sided(&ukf, &m, &pr, &n, &obs, &mut public).unwrap();
                for (k, [g, a, g0, a0]) in [
                    four(&ukf, &m, &pr, &n, &one, &obs),
                    four(&ckf, &m, &pr, &n, &one, &obs),
                ]
                .into_iter()
                .enumerate()
                {
                    assert!(g == a && g0 == a0, "sigma-point filter {k} {case}");
                    if k == 0 {
                        assert_eq!(bits(&public), g, "the public run takes the rule: {case}");
                    }
                    sigma_rule_differs[k] |= g != g0;
                }
            }
        }
    }
    assert!(!ukf.mirror_exact() && !ckf.mirror_exact() && ekf.mirror_exact());
    assert_eq!(sigma_rule_differs, [true, true]);
}

/// The pair's merge written entry by entry gives the general merge's bits, on states with
/// signed zeros, tiny and large entries, for weights 0, 1, 1/2 and in between.
#[test]
fn the_pairs_merge_gives_the_general_merges_bits() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let mut state = |zeros: bool| {
        let mut v = [0.0f64; 20];
        for (i, x) in v.iter_mut().enumerate() {
            let n: f64 = StandardNormal.sample(&mut rng);
            *x = n * 10f64.powi((i % 7) as i32 * 40 - 120);
            if zeros && i % 3 == 0 {
                *x = if i % 2 == 0 { -0.0 } else { 0.0 };
            }
        }
        GaussianState {
            mean: StateVector::from_column_slice(&v[..4]),
            cov: Matrix4::from_column_slice(&v[4..]),
        }
    };
    let to_bits = |g: &GaussianState| -> Vec<u64> {
        g.mean
            .iter()
            .chain(g.cov.iter())
            .map(|v| v.to_bits())
            .collect()
    };
    for k in 0..200 {
        let (a, b) = (state(k % 2 == 0), state(k % 3 == 0));
        let b = if k % 5 == 0 { mirror_state(&a) } else { b };
        for w in [0.0, 1.0, 0.5, 0.25, 1e-300, 0.7] {
            let w = [1.0 - w, w];
            let general = merge(&[(w[0], &a), (w[1], &b)]);
            let pair = pair::merge_pair(w, &[a, b]);
            assert_eq!(to_bits(&general), to_bits(&pair), "case {k} weights {w:?}");
        }
        // The mirror's half-cost merge, on states whose terms overflow too.
        let mut big = a;
        big.mean[k % 4] = 1e200 * if k % 2 == 0 { 1.0 } else { -1.0 };
        big.cov[(k % 4, (k / 4) % 4)] = f64::MAX;
        for g in [a, b, big] {
            let w = [0.5, 0.5];
            let general = merge(&[(0.5, &g), (0.5, &mirror_state(&g))]);
            let pair = pair::merge_pair(w, &[g, mirror_state(&g)]);
            let half = pair::merge_mirror(&g);
            assert_eq!(to_bits(&general), to_bits(&half), "mirror case {k}");
            assert_eq!(to_bits(&pair), to_bits(&half), "mirror case {k}");
        }
    }
}

/// The side's probability without the call where its value is known is the value with it.
#[test]
fn the_probabilitys_shortcuts_are_its_bits() {
    let mut d = vec![
        0.0, -0.0, 40.0, -40.0, 709.7, 709.8, 710.0, -745.0, -746.0, 1e308,
    ];
    d.extend([f64::INFINITY, f64::NEG_INFINITY, f64::MAX, -f64::MAX]);
    for k in 0..200_000 {
        let x = (k as f64 - 100_000.0) * 0.011;
        d.extend([x, x * 1e3]);
    }
    for x in d {
        let want = 1.0 / (1.0 + x.exp());
        assert_eq!(
            pair::p_of_difference(x).to_bits(),
            want.to_bits(),
            "d = {x}"
        );
    }
    assert!(pair::p_of_difference(f64::NAN).is_nan());
}
