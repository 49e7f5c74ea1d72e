//! The cones the line-array benchmark times (and `examples/line_array_profile.rs` profiles):
//! those of a hull line array (heading = the ship's course) on the hull benchmark's truth,
//! with the same normals as the bearings' noise (1.5 deg, constant in cos beta, capped at 10
//! deg), and the single-hypothesis runs on the same cones with the side known. Shared
//! through `#[path]` with `hull_run.rs`.
#![allow(dead_code)]

use nalgebra::Vector2;
use towed_tma::sensor::SensorPose;
use towed_tma::ship::{Leg, Schedule, Trajectory, TurnDirection};
use towed_tma::tracking::ambiguity::ConeObservation;
use towed_tma::tracking::{
    BearingMeasurement, BearingModel, ConeMeasurement, ConeNoise, LineArrayModel, Side,
};
use towed_tma::units;

use super::hull_run::HullRun;

/// The cones of `run` (the hull run) and their noise law.
pub fn cones(run: &HullRun) -> (Vec<ConeObservation>, ConeNoise) {
    let ship = Schedule::new(
        Vector2::zeros(),
        units::knots_to_mps(5.0),
        140.0,
        &[
            Leg::Hold { duration_s: 720.0 },
            Leg::Turn {
                to_course_deg: 20.0,
                rate_deg_per_min: 30.0,
                direction: TurnDirection::Port,
            },
        ],
    )
    .unwrap();
    let sd = units::deg_to_rad(1.5);
    let noise = ConeNoise::Cosine {
        sd_u: sd,
        cap_rad: units::deg_to_rad(10.0),
    };
    let obs = run
        .bearings
        .iter()
        .zip(&run.truth)
        .map(|(b, x)| {
            let s = ship.state(b.t_s);
            let pose = SensorPose {
                t: b.t_s,
                position: s.pos,
                heading: s.course_math(),
                depth: 0.0,
                pitch: 0.0,
            };
            let m = LineArrayModel::new(&pose, 0.0, 1.0).unwrap();
            let beta = m.cone_to(&Vector2::new(x[0], x[1]));
            // The bearing's own noise normal, recovered from the measurement.
            let n = units::wrap_pi(b.value[0] - b.model.bearing_to(&Vector2::new(x[0], x[1]))) / sd;
            ConeObservation {
                t_s: b.t_s,
                pose,
                target_depth_m: 0.0,
                cone: Some(noise.noisy(beta, n)),
            }
        })
        .collect();
    (obs, noise)
}

/// The cones turned into bearings on the side the target is on (known from the truth):
/// `psi + beta` on port, `psi - beta` on starboard, each with the law's standard deviation
/// at its cone (the bearing filter is the same filter on the same data with the side
/// known).
pub fn known_side_bearings(
    run: &HullRun,
    obs: &[ConeObservation],
    noise: &ConeNoise,
) -> Vec<BearingMeasurement> {
    let mut out = Vec::with_capacity(obs.len());
    bearings_on_side(obs, noise, &known_sides(run, obs), &mut out);
    out
}

/// The side each cone's target is on (from the truth).
pub fn known_sides(run: &HullRun, obs: &[ConeObservation]) -> Vec<Side> {
    obs.iter()
        .zip(&run.truth)
        .map(|(o, x)| {
            let los = Vector2::new(x[0], x[1]) - o.pose.position;
            Side::of(&towed_tma::sensor::array_axis(&o.pose), &los).unwrap()
        })
        .collect()
}

/// [`known_side_bearings`] from the sides given, into `out` (cleared first): per cone the
/// law's standard deviation at it and the bearing `psi + beta` (port) or `psi - beta`
/// (starboard); the same bearings and models, bit for bit.
pub fn bearings_on_side(
    obs: &[ConeObservation],
    noise: &ConeNoise,
    sides: &[Side],
    out: &mut Vec<BearingMeasurement>,
) {
    out.clear();
    out.extend(obs.iter().zip(sides).map(|(o, side)| {
        let beta = o.cone.unwrap();
        BearingModel::new(o.pose.position, noise.sd_at(beta))
            .unwrap()
            .measurement(o.t_s, units::wrap_pi(o.pose.heading + side.sign() * beta))
    }));
}

/// The cones as measurements of the cone model (east-north frame), for one filter started
/// on the known side (the first of [`known_side_bearings`]).
pub fn cone_measurements(obs: &[ConeObservation], noise: &ConeNoise) -> Vec<ConeMeasurement> {
    obs.iter()
        .map(|o| {
            let beta = o.cone.unwrap();
            LineArrayModel::new(&o.pose, o.target_depth_m, noise.sd_at(beta))
                .unwrap()
                .measurement(o.t_s, beta)
        })
        .collect()
}
