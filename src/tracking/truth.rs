//! Truth trajectories and noisy bearings for simulation studies.
//!
//! Sensor positions are inputs: the caller supplies them from the ship, wake-following or
//! cable-array models. Randomness is an explicit `&mut impl Rng`; the order of the draws is
//! documented so that a run is reproducible from its stream.

use nalgebra::Vector2;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::error::{Error, Result};
use crate::units;

use super::bearing::{BearingMeasurement, BearingModel};
use super::models::MotionModel;
use super::state::{STATE_DIM, StateMatrix, StateVector, cholesky};

/// The noise-free trajectory `x_{k+1} = f(x_k, t_{k+1} - t_k)` from `x0` at `times[0]`;
/// one state per time.
pub fn nominal_trajectory<Mo: MotionModel + ?Sized>(
    motion: &Mo,
    x0: &StateVector,
    times: &[f64],
) -> Vec<StateVector> {
    let mut out = Vec::with_capacity(times.len());
    let mut x = *x0;
    for (k, &t) in times.iter().enumerate() {
        if k > 0 {
            x = motion.propagate(&x, t - times[k - 1]);
        }
        out.push(x);
    }
    out
}

/// A random truth trajectory `x_{k+1} = f(x_k, T_k) + w_k`, `w_k = L n_k ~ N(0, Q)`, with
/// `L` the lower Cholesky factor of `Q(x_k, T_k)` and `n_k` four standard normals drawn
/// from `rng` in the order `x, y, vx, vy`, step after step (`times.len() - 1` steps, so
/// `4 (times.len() - 1)` normals). The normals are drawn even where `Q = 0` (no process
/// noise), so that what a run draws afterwards does not depend on `q`.
///
/// For the nearly-constant-velocity model this samples the exact discretisation of
/// continuous white acceleration (Bar-Shalom et al. 2001, sec. 6.2.2). `Err` if `Q` is
/// neither zero nor positive definite.
pub fn random_trajectory<Mo: MotionModel + ?Sized, R: Rng + ?Sized>(
    motion: &Mo,
    x0: &StateVector,
    times: &[f64],
    rng: &mut R,
) -> Result<Vec<StateVector>> {
    let mut out = Vec::with_capacity(times.len());
    let mut x = *x0;
    for (k, &t) in times.iter().enumerate() {
        if k > 0 {
            let dt = t - times[k - 1];
            let q = motion.process_noise(&x, dt);
            let mut n = StateVector::zeros();
            for i in 0..STATE_DIM {
                n[i] = StandardNormal.sample(rng);
            }
            let w = if q == StateMatrix::zeros() {
                StateVector::zeros()
            } else {
                cholesky(q, "truth: process noise Q")?.l() * n
            };
            x = motion.propagate(&x, dt) + w;
            if !x.iter().all(|v| v.is_finite()) {
                return Err(Error::NonFinite {
                    context: format!("truth: state at sample {k}"),
                });
            }
        }
        out.push(x);
    }
    Ok(out)
}

/// The true bearing (mathematical, rad in (-pi, pi]) of a target at `target` from a sensor
/// at `sensor`: `atan2(dy, dx)`.
pub fn true_bearing(target: &Vector2<f64>, sensor: &Vector2<f64>) -> f64 {
    let d = target - sensor;
    d.y.atan2(d.x)
}

/// A noisy bearing `wrap(atan2(dy, dx) + sd_rad n)`, `n` one standard normal from `rng`.
pub fn noisy_bearing<R: Rng + ?Sized>(
    target: &Vector2<f64>,
    sensor: &Vector2<f64>,
    sd_rad: f64,
    rng: &mut R,
) -> f64 {
    let n: f64 = StandardNormal.sample(rng);
    units::wrap_pi(true_bearing(target, sensor) + sd_rad * n)
}

/// Noisy bearings of the target `truth[k]` from the true sensor positions `true_sensors[k]`
/// at `times[k]` (one standard normal per sample, in order), each packaged with a
/// [`BearingModel`] at the sensor position the tracker *believes*, `believed_sensors[k]`,
/// and the filter's noise `filter_sd_rad`. Pass the same slice twice for a tracker that
/// knows where its sensor is.
pub fn bearing_measurements<R: Rng + ?Sized>(
    times: &[f64],
    truth: &[StateVector],
    true_sensors: &[Vector2<f64>],
    believed_sensors: &[Vector2<f64>],
    sd_rad: f64,
    filter_sd_rad: f64,
    rng: &mut R,
) -> Result<Vec<BearingMeasurement>> {
    let n = times.len();
    if truth.len() != n || true_sensors.len() != n || believed_sensors.len() != n {
        return Err(Error::invalid(
            "bearing_measurements",
            "lengths",
            format!(
                "times, truth, true_sensors and believed_sensors must have equal lengths (got \
                 {n}, {}, {}, {})",
                truth.len(),
                true_sensors.len(),
                believed_sensors.len()
            ),
        ));
    }
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let pos = Vector2::new(truth[k][0], truth[k][1]);
        let z = noisy_bearing(&pos, &true_sensors[k], sd_rad, rng);
        let model = BearingModel::new(believed_sensors[k], filter_sd_rad)?;
        out.push(model.measurement(times[k], z));
    }
    Ok(out)
}
