use super::*;
use crate::tracking::BearingModel;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::{FRAC_PI_2, PI};

fn pose(x: f64, y: f64, heading: f64) -> SensorPose {
    SensorPose {
        t: 0.0,
        position: Vector2::new(x, y),
        heading,
        depth: 0.0,
        pitch: 0.0,
    }
}

fn state(x: f64, y: f64) -> StateVector {
    StateVector::new(x, y, 1.0, -2.0)
}

/// Poses and targets spread over the plane and all headings (a fixed LCG, no randomness).
fn cases() -> Vec<(SensorPose, Vector2<f64>)> {
    let mut s: u64 = 12345;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..200)
        .map(|_| {
            let p = pose(
                4000.0 * next() - 2000.0,
                4000.0 * next() - 2000.0,
                2.0 * PI * next() - PI,
            );
            let r = 200.0 + 9000.0 * next();
            let b = 2.0 * PI * next();
            (p, p.position + r * Vector2::new(b.cos(), b.sin()))
        })
        .collect()
}

#[test]
fn on_the_axis_is_zero_abeam_is_ninety_astern_is_pi() {
    let p = pose(100.0, -50.0, 0.7);
    let m = LineArrayModel::new(&p, 0.0, 0.01).unwrap();
    let a = Vector2::new(0.7f64.cos(), 0.7f64.sin());
    let n = Vector2::new(-a.y, a.x);
    let ahead = p.position + 3000.0 * a;
    assert!(m.cone_to(&ahead).abs() < 1e-15, "{}", m.cone_to(&ahead));
    assert!((m.cone_to(&(p.position - 3000.0 * a)) - PI).abs() < 1e-15);
    for side in [1.0, -1.0] {
        let abeam = p.position + side * 2500.0 * n;
        assert!((m.cone_to(&abeam) - FRAC_PI_2).abs() < 1e-15);
    }
    // A hand case: heading east, target at 30 deg left of the bow.
    let m0 = LineArrayModel::new(&pose(0.0, 0.0, 0.0), 0.0, 0.01).unwrap();
    let t = Vector2::new(3f64.sqrt(), 1.0);
    assert!((m0.cone_to(&t) - PI / 6.0).abs() < 1e-15);
}

/// A target and its mirror in the array axis give the same cone, bit for bit in the axis
/// frame and to rounding in any other.
#[test]
fn mirror_images_give_the_same_cone() {
    for (p, t) in cases() {
        let m = LineArrayModel::new(&p, 0.0, 0.01).unwrap();
        let a = crate::sensor::array_axis(&p);
        let d = t - p.position;
        let mirror = p.position + 2.0 * a.dot(&d) * a - d;
        let (b1, b2) = (m.cone_to(&t), m.cone_to(&mirror));
        assert!((b1 - b2).abs() < 1e-12, "{b1} {b2}");
    }
    let m0 = LineArrayModel::new(&pose(0.0, 0.0, 0.0), 0.0, 0.01).unwrap();
    for (_, t) in cases() {
        assert_eq!(
            m0.cone_to(&t).to_bits(),
            m0.cone_to(&Vector2::new(t.x, -t.y)).to_bits()
        );
    }
}

/// Without noise one of the two bearings is the true one (to rounding), the other its
/// mirror `2 psi - theta`, and the side of the target names which.
#[test]
fn the_two_bearings_recover_the_true_one() {
    for (p, t) in cases() {
        let m = LineArrayModel::new(&p, 0.0, 0.01).unwrap();
        let beta = m.cone_to(&t);
        let (port, stbd) = branch_bearings(p.heading, beta);
        let d = t - p.position;
        let theta = d.y.atan2(d.x);
        let side = Side::of(&crate::sensor::array_axis(&p), &d).unwrap();
        let (hit, other) = match side {
            Side::Port => (port, stbd),
            Side::Starboard => (stbd, port),
        };
        assert!(units::wrap_pi(hit - theta).abs() < 1e-12, "{hit} {theta}");
        let mirror = units::wrap_pi(2.0 * p.heading - theta);
        assert!(units::wrap_pi(other - mirror).abs() < 1e-12);
    }
}

/// The bearing model is the special case of a fixed-heading array on the known side:
/// `h_bearing = psi + s h_cone` and `H_bearing = s H_cone`, s = +1 port, -1 starboard.
#[test]
fn the_bearing_model_is_the_special_case() {
    for (p, t) in cases() {
        let cone = LineArrayModel::new(&p, 0.0, 0.01).unwrap();
        let bearing = BearingModel::new(p.position, 0.01).unwrap();
        let x = state(t.x, t.y);
        let s = Side::of(&crate::sensor::array_axis(&p), &(t - p.position))
            .unwrap()
            .sign();
        let hb = bearing.predict(&x)[0];
        let hc = cone.predict(&x)[0];
        assert!(units::wrap_pi(hb - (p.heading + s * hc)).abs() < 1e-12);
        let (jb, jc) = (bearing.jacobian(&x), cone.jacobian(&x));
        assert!((jb - s * jc).norm() <= 1e-15 * jb.norm(), "{jb} {jc}");
        assert_eq!(bearing.noise(), cone.noise());
    }
}

/// The model's Jacobian at `x` against central differences of step `h`, within the
/// rounding of the differences plus their truncation error `h^2 / r^3` (`r` the range).
fn assert_jacobian_matches(m: &LineArrayModel, x: &StateVector, r: f64, h: f64, what: &str) {
    let jac = m.jacobian(x);
    for i in 0..4 {
        let mut xp = *x;
        let mut xm = *x;
        xp[i] += h;
        xm[i] -= h;
        let fd = (m.predict(&xp)[0] - m.predict(&xm)[0]) / (2.0 * h);
        let tol = 4.0 * f64::EPSILON * PI / h + h * h / r.powi(3);
        assert!((fd - jac[i]).abs() < tol, "{what}i {i}: {fd} vs {}", jac[i]);
    }
}

/// The Jacobian against central differences (step h = 1e-3 m: truncation ~h^2 / r^3,
/// rounding ~2 eps pi / h = 1.4e-12 rad/m, bounded by 4 eps pi / h + h^2 / r^3), away from
/// the axis; on it, finite (zero across: the kink) and no NaN, with one-sided differences
/// matching the side's gradient.
#[test]
fn jacobian_matches_finite_differences_and_is_finite_at_endfire() {
    let h = 1e-3;
    for (p, t) in cases() {
        let m = LineArrayModel::new(&p, 0.0, 0.01).unwrap();
        let x = state(t.x, t.y);
        let beta = m.predict(&x)[0];
        if beta.min(PI - beta) < 1e-3 {
            continue;
        }
        assert_jacobian_matches(&m, &x, (t - p.position).norm(), h, "");
    }
    // Exactly on the axis, ahead and astern.
    let p = pose(10.0, 20.0, 0.0);
    let m = LineArrayModel::new(&p, 0.0, 0.01).unwrap();
    for x in [state(5010.0, 20.0), state(-4990.0, 20.0)] {
        let j = m.jacobian(&x);
        assert!(j.iter().all(|v| v.is_finite()), "{j}");
        assert_eq!(j[1], 0.0);
        // Off the axis by +/- e the cone moves by e / r on either side (|dbeta/dy| = 1/r).
        let e = 1e-4;
        let r = (x[0] - 10.0).abs();
        let up = m.predict(&StateVector::new(x[0], 20.0 + e, 0.0, 0.0))[0];
        let dn = m.predict(&StateVector::new(x[0], 20.0 - e, 0.0, 0.0))[0];
        let b0 = m.predict(&x)[0];
        assert!(((up - b0) - (dn - b0)).abs() < 4.0 * f64::EPSILON * PI);
        // Rounding: beta near pi carries eps pi absolute.
        assert!(((up - b0).abs() - e / r).abs() < 4.0 * f64::EPSILON * PI);
    }
    // At the sensor itself: zeros, not NaN.
    assert!(m.jacobian(&state(10.0, 20.0)).iter().all(|v| *v == 0.0));
}

#[test]
fn noise_laws_follow_their_formulas() {
    let sd = units::deg_to_rad(1.5);
    let c = ConeNoise::Constant { sd_rad: sd };
    let u = ConeNoise::Cosine {
        sd_u: sd,
        cap_rad: units::deg_to_rad(10.0),
    };
    for b in [0.0, 0.3, FRAC_PI_2, 3.0, PI] {
        assert_eq!(c.sd_at(b), sd);
    }
    assert!((u.sd_at(FRAC_PI_2) - sd).abs() < 1e-18);
    assert!((u.sd_at(PI / 6.0) - 2.0 * sd).abs() < 1e-15);
    assert!((u.sd_at(5.0 * PI / 6.0) - 2.0 * sd).abs() < 1e-15);
    // Capped near endfire (sin beta < sd_u / cap), and exactly at it.
    for b in [0.0, 0.01, PI - 0.01, PI] {
        assert_eq!(u.sd_at(b), units::deg_to_rad(10.0));
    }
    assert!(c.validate().is_ok() && u.validate().is_ok());
    assert!(ConeNoise::Constant { sd_rad: 0.0 }.validate().is_err());
    assert!(
        ConeNoise::Cosine {
            sd_u: 0.1,
            cap_rad: 0.05
        }
        .validate()
        .is_err()
    );
}

/// Sample variance of `noisy(beta) - beta` over N = 20000 draws against `sd_at(beta)^2`:
/// `(N - 1) s^2 / sd^2 ~ chi^2(N - 1)`, whose 1e-6 two-sided quantiles are
/// `(N - 1)(1 +/- 4.89 sqrt(2 / (N - 1)))` to the normal approximation (relative error of
/// the approximation ~1e-3 at this N): the ratio must lie within 1 +/- 0.049. Angles at
/// least six standard deviations from endfire, where the fold never acts.
#[test]
fn noise_variance_within_chi_square_bounds() {
    let n = 20_000usize;
    let bound = 4.89 * (2.0 / (n as f64 - 1.0)).sqrt();
    let sd = units::deg_to_rad(1.5);
    let laws = [
        ConeNoise::Constant { sd_rad: sd },
        ConeNoise::Cosine {
            sd_u: sd,
            cap_rad: units::deg_to_rad(10.0),
        },
    ];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2026);
    for law in laws {
        for beta in [PI / 6.0, 1.0, FRAC_PI_2, 2.5] {
            let want = law.sd_at(beta);
            assert!(beta.min(PI - beta) > 6.0 * want);
            let e: Vec<f64> = (0..n)
                .map(|_| law.noisy(beta, StandardNormal.sample(&mut rng)) - beta)
                .collect();
            let mean = e.iter().sum::<f64>() / n as f64;
            let var = e.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0);
            let ratio = var / (want * want);
            assert!((ratio - 1.0).abs() < bound, "{law:?} beta {beta}: {ratio}");
        }
    }
}

#[test]
fn fold_keeps_cones_in_range() {
    assert_eq!(fold_cone(-0.1), 0.1);
    assert!((fold_cone(PI + 0.1) - (PI - 0.1)).abs() < 1e-15);
    assert_eq!(fold_cone(1.0), 1.0);
    let law = ConeNoise::Constant { sd_rad: 0.2 };
    for k in -40..=40 {
        let b = law.noisy(0.01, k as f64 * 0.25);
        assert!((0.0..=PI).contains(&b));
    }
}

#[test]
fn rejects_bad_poses() {
    assert!(LineArrayModel::new(&pose(f64::NAN, 0.0, 0.0), 0.0, 0.1).is_err());
    assert!(LineArrayModel::new(&pose(0.0, 0.0, f64::INFINITY), 0.0, 0.1).is_err());
    assert!(LineArrayModel::new(&pose(0.0, 0.0, 0.0), 0.0, 0.0).is_err());
    assert!(LineArrayModel::new(&pose(0.0, 0.0, 0.0), f64::NAN, 0.1).is_err());
}

/// A pose with a depth and a pitch.
fn pose3(x: f64, y: f64, heading: f64, depth: f64, pitch: f64) -> SensorPose {
    SensorPose {
        depth,
        pitch,
        ..pose(x, y, heading)
    }
}

/// The planar cone model as it was before the 3-D axis (an independent copy of the
/// horizontal formulas): `beta = atan2(|a x d|, a . d)` in 2-D and `H = sign(a x d) [-d_y,
/// d_x, 0, 0] / |d|^2`.
fn planar(p: &SensorPose, x: &StateVector) -> (f64, SMatrix<f64, 1, 4>) {
    let (s, c) = p.heading.sin_cos();
    let (dx, dy) = (x[0] - p.position.x, x[1] - p.position.y);
    let cross = c * dy - s * dx;
    let dot = c * dx + s * dy;
    let beta = crate::fastmath::atan2(cross.abs(), dot);
    let r2 = dx * dx + dy * dy;
    let sg = if cross > 0.0 {
        1.0
    } else if cross < 0.0 {
        -1.0
    } else {
        0.0
    };
    (
        beta,
        SMatrix::<f64, 1, 4>::new(-sg * dy / r2, sg * dx / r2, 0.0, 0.0),
    )
}

/// Pitch 0 and the target at the array's depth (0 and 0, and 120 and 120 m): the 3-D
/// model gives the planar model's bits, cone and Jacobian.
#[test]
fn level_array_at_the_target_depth_is_the_planar_cone_bit_for_bit() {
    for depth in [0.0, 120.0] {
        for (p, t) in cases() {
            let p = pose3(p.position.x, p.position.y, p.heading, depth, 0.0);
            let m = LineArrayModel::new(&p, depth, 0.01).unwrap();
            let x = state(t.x, t.y);
            let (beta, jac) = planar(&p, &x);
            assert_eq!(m.predict(&x)[0].to_bits(), beta.to_bits());
            let j = m.jacobian(&x);
            for i in 0..4 {
                assert_eq!(j[i].to_bits(), jac[i].to_bits(), "{i}: {} {}", j[i], jac[i]);
            }
            let truth = crate::sensor::cone_geometry(&p, &t, depth);
            assert_eq!(truth.to_bits(), beta.to_bits());
        }
    }
}

/// A target on the 3-D axis (ahead and astern, pitched array, its depth on the axis) gives
/// 0 and pi to rounding (the cross product of two parallel vectors: ~eps |d|, so ~1e-15 rad).
#[test]
fn a_target_on_the_3d_axis_is_at_endfire() {
    for (heading, pitch) in [(0.7, 0.1), (-2.0, -0.05), (3.0, 0.2)] {
        let p = pose3(100.0, -50.0, heading, 150.0, pitch);
        let a = p.axis();
        for (l, want) in [(3000.0, 0.0), (-2500.0, PI)] {
            let t = p.position + l * Vector2::new(a.x, a.y);
            let depth = p.depth + l * a.z;
            let m = LineArrayModel::new(&p, depth, 0.01).unwrap();
            let beta = m.cone_to(&t);
            assert!((beta - want).abs() < 1e-14, "{heading} {pitch} {l}: {beta}");
            // The Jacobian is finite there (zero across the kink or not: never NaN).
            assert!(m.jacobian(&state(t.x, t.y)).iter().all(|v| v.is_finite()));
        }
    }
}

/// Closed forms for an array pitched by theta (head up) at depth D: a target dead ahead in
/// the horizontal at the array's depth is at `beta = theta`; a target abeam at horizontal
/// range R and depth `D + dz` is at `cos beta = -sin theta dz / sqrt(R^2 + dz^2)` (the axis
/// is `(cos theta cos psi, cos theta sin psi, -sin theta)`, z down).
#[test]
fn pitched_array_closed_forms() {
    for (heading, pitch) in [(0.0, 0.1), (1.1, -0.2), (-2.5, 0.3)] {
        let p = pose3(-300.0, 700.0, heading, 140.0, pitch);
        let (s, c) = f64::sin_cos(heading);
        let ahead = p.position + 4000.0 * Vector2::new(c, s);
        let m = LineArrayModel::new(&p, 140.0, 0.01).unwrap();
        assert!((m.cone_to(&ahead) - pitch.abs()).abs() < 1e-14);
        for (side, r, dz) in [
            (1.0, 3000.0, -140.0),
            (-1.0, 5000.0, 60.0),
            (1.0, 800.0, 400.0),
        ] {
            let abeam = p.position + side * r * Vector2::new(-s, c);
            let m = LineArrayModel::new(&p, 140.0 + dz, 0.01).unwrap();
            let want = (-pitch.sin() * dz / f64::hypot(r, dz)).acos();
            assert!(
                (m.cone_to(&abeam) - want).abs() < 1e-13,
                "{}",
                m.cone_to(&abeam) - want
            );
        }
    }
}

/// The 3-D Jacobian against central differences (as the planar test: step 1e-3 m, bound 4
/// eps pi / h + h^2 / r^3), for pitched arrays and targets off the array's depth.
#[test]
fn jacobian_with_pitch_and_depth_matches_finite_differences() {
    let h = 1e-3;
    for (k, (p, t)) in cases().into_iter().enumerate() {
        let pitch = 0.3 * ((k % 7) as f64 / 3.0 - 1.0);
        let p = pose3(p.position.x, p.position.y, p.heading, 150.0, pitch);
        let target_depth = [0.0, 50.0, 300.0][k % 3];
        let m = LineArrayModel::new(&p, target_depth, 0.01).unwrap();
        let x = state(t.x, t.y);
        let beta = m.predict(&x)[0];
        if beta.min(PI - beta) < 1e-3 {
            continue;
        }
        assert_jacobian_matches(&m, &x, (t - p.position).norm(), h, &format!("{k} "));
    }
}

/// In the axis frame (heading 0) a pitched array still sees a target and its mirror `y ->
/// -y` at the same cone, bit for bit, with the mirrored Jacobian: the mirror the
/// two-hypothesis trackers rely on.
#[test]
fn pitched_array_keeps_the_exact_mirror_in_its_axis_frame() {
    let p = pose3(0.0, 0.0, 0.0, 150.0, 0.06);
    let m = LineArrayModel::new(&p, 20.0, 0.01).unwrap();
    for (_, t) in cases() {
        let (x, xm) = (state(t.x, t.y), state(t.x, -t.y));
        assert_eq!(m.predict(&x)[0].to_bits(), m.predict(&xm)[0].to_bits());
        let (j, jm) = (m.jacobian(&x), m.jacobian(&xm));
        assert_eq!(j[0].to_bits(), jm[0].to_bits());
        assert_eq!(j[1].to_bits(), (-jm[1]).to_bits());
    }
}
