//! The modified-polar-coordinates EKF: see [`MpEkf`].

use nalgebra::{Matrix4, Vector2};

use crate::error::{Error, Result};
use crate::units;

use super::bearing::BearingMeasurement;
use super::filter::Innovation;
use super::ncv::NearlyConstantVelocity;
use super::state::{GaussianState, StateMatrix, StateVector, check_spd, symmetrise};
use super::tracker::{TrackContext, Tracker, TrackerRun};

/// The configuration of the MP-EKF: its prior and process noise are the context's; the one
/// parameter is the recovery of an inverse range that an update drove to zero or below.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpEkfConfig {
    /// The updated `1/r` is projected onto `[1 / max_range_m, inf)` (the estimate
    /// projection of a constrained Kalman filter; Simon, "Kalman filtering with state
    /// constraints", IET Control Theory Appl. 4(8), 2010), m; default 100 km. An EKF update
    /// that crosses `1/r = 0` has left the region where its linearisation means anything:
    /// the projection keeps the track (at a long range, with the covariance it had) rather
    /// than failing.
    pub max_range_m: f64,
}

impl Default for MpEkfConfig {
    fn default() -> Self {
        MpEkfConfig {
            max_range_m: 100_000.0,
        }
    }
}

/// The modified-polar-coordinates extended Kalman filter (MP-EKF; Aidala & Hammel,
/// "Utilization of modified polar coordinates for bearings-only tracking", IEEE TAC 28(3),
/// 1983).
///
/// # The state
///
/// With `d = p - s` the target's position relative to the sensor, `r = |d|`, `u = d / r =
/// (cos b, sin b)` (mathematical bearing `b`), `u_perp = (-sin b, cos b)` and `v` the target
/// velocity relative to a *reference sensor velocity* `v_ref` (below), the state is
///
/// ```text
/// y = (b, b_dot, r_dot / r, 1 / r) = (atan2(d_y, d_x), (d x v) / r^2, (d . v) / r^2, 1 / r)
/// ```
///
/// and back: `d = u / y_4`, `v = (y_3 u + y_2 u_perp) / y_4`. The bearing is the first
/// component, so the measurement is linear, `H = [1, 0, 0, 0]`, with the residual wrapped
/// to (-pi, pi]. For a sensor that does not accelerate, the first three components evolve
/// without the range (`1/r` is unobservable and stays decoupled, so it cannot corrupt the
/// observable ones) until the sensor manoeuvres.
///
/// # The exact prediction, with the sensor's own motion
///
/// The target moves with constant velocity; the sensor's path enters only through its
/// displacement `D = s_{k+1} - s_k` over the step `T`. With `w = v / r` (so
/// `w = y_3 u + y_2 u_perp`), dividing the relative motion by the current range gives
/// (Aidala & Hammel 1983, sec. III, here with the observer terms written through `D`):
///
/// ```text
/// a = d_{k+1} / r_k = (1 + T y_3) u + T y_2 u_perp + y_4 c,     c = T v_ref,k - D
/// e = v_{k+1} / r_k = y_3 u + y_2 u_perp + y_4 g,               g = v_ref,k - v_ref,k+1
/// y' = (atan2(a_y, a_x), (a x e) / |a|^2, (a . e) / |a|^2, y_4 / |a|)
/// ```
///
/// exact for any sensor path, in closed form, with its Jacobian by the chain rule. The
/// terms in `y_4` are the observer's acceleration: `c = -integral of (v_s(t) - v_ref,k)`
/// over the step and `g` the change of the reference velocity; both vanish while the sensor
/// runs straight at constant speed, which is when the range decouples.
///
/// **With a towed array** the sensor is the array, whose velocity no measurement carries:
/// only its positions (each bearing's model). The filter therefore takes the reference
/// velocity to be the mean velocity over the last step, `v_ref,k+1 = (s_{k+1} - s_k) / T`
/// (and `v_ref,0 = v_ref,1`). The position prediction is exact whatever the path (it uses
/// the displacement only), and so is the velocity, since `v_ref` is only the frame the
/// state's velocity is written in and the conversions use the same `v_ref`; what the
/// choice assumes is that the array moves on a straight line at constant speed between
/// samples *for the decoupling to hold*: a weaving or turning array brings `y_4` into the
/// prediction through `c` and `g`, correctly, as it should. A zero step keeps the previous
/// reference velocity.
///
/// # Noise, initiation and summary
///
/// - Process noise: the NCV noise `Q` enters the Cartesian target state, so
///   `Q_mp = G Q G^T` with `G = dy/dx` at the predicted state.
/// - Initiation: the Gaussian the Kalman filters start from
///   ([`BearingPrior::initiate`](super::BearingPrior::initiate)) is kept as the summary
///   until the second bearing (which fixes `v_ref`), then converted: mean by the exact map,
///   covariance by its Jacobian, `P_mp = J P J^T`.
/// - Summary: the Cartesian state of the MP mean (exact map) with the covariance mapped by
///   the Jacobian of the inverse map at the mean, `P = J^-1 P_mp J^-T` (first order, as the
///   EKF itself).
/// - An update that leaves `1/r` below `1 / max_range_m` is projected back onto that bound
///   ([`MpEkfConfig::max_range_m`]). This happens here: the Cartesian prior (range sd 2 km
///   about 5 km, speed and course fairly well known) makes the bearing rate `~ speed / r`
///   strongly correlated with `1/r`, so the bearing updates move `1/r` before any
///   manoeuvre, through a linearisation of `1/r` that is poor at a 40 % range sd.
///   (Aidala & Hammel initialise the components independently instead, which is a
///   different prior from the one every tracker is given here.)
/// - A predicted relative position at the sensor, a non-finite value or a covariance that
///   lost definiteness is a typed failure (a lost track), never a NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct MpEkf {
    name: String,
    config: MpEkfConfig,
}

impl MpEkf {
    /// An MP-EKF called `name` with the default configuration.
    pub fn new(name: impl Into<String>) -> Self {
        MpEkf {
            name: name.into(),
            config: MpEkfConfig::default(),
        }
    }

    /// An MP-EKF called `name`; `Err(Invalid)` unless `max_range_m` is finite and `> 0`.
    pub fn with_config(name: impl Into<String>, config: MpEkfConfig) -> Result<Self> {
        if !(config.max_range_m.is_finite() && config.max_range_m > 0.0) {
            return Err(Error::invalid(
                "MpEkfConfig",
                "max_range_m",
                format!("must be finite and > 0 (got {})", config.max_range_m),
            ));
        }
        Ok(MpEkf {
            name: name.into(),
            config,
        })
    }
}

impl Tracker for MpEkf {
    fn name(&self) -> &str {
        &self.name
    }

    fn start<'a>(
        &'a self,
        ctx: TrackContext<'a>,
        first: &BearingMeasurement,
    ) -> Result<Box<dyn TrackerRun + 'a>> {
        let prior = ctx.prior.initiate(first.value[0], &first.model.sensor)?;
        Ok(Box::new(MpRun {
            min_inverse_range: 1.0 / self.config.max_range_m,
            motion: *ctx.motion,
            prior,
            mp: None,
            sensor: first.model.sensor,
            v_ref: Vector2::zeros(),
            t_s: first.t_s,
            summary: prior,
            innovation: None,
        }))
    }
}

/// The Cartesian state `x` (absolute) in modified polar coordinates relative to a sensor at
/// `s` with reference velocity `v_ref`, and the Jacobian `dy/dx`. `None` at the sensor.
pub(crate) fn to_mp(
    x: &StateVector,
    s: &Vector2<f64>,
    v_ref: &Vector2<f64>,
) -> Option<(StateVector, StateMatrix)> {
    let (dx, dy) = (x[0] - s.x, x[1] - s.y);
    let (vx, vy) = (x[2] - v_ref.x, x[3] - v_ref.y);
    let r2 = dx * dx + dy * dy;
    if !(r2 > 0.0 && r2.is_finite()) {
        return None;
    }
    let r = r2.sqrt();
    let r4 = r2 * r2;
    let c = dx * vy - dy * vx;
    let e = dx * vx + dy * vy;
    let y = StateVector::new(dy.atan2(dx), c / r2, e / r2, 1.0 / r);
    let j = Matrix4::new(
        -dy / r2,
        dx / r2,
        0.0,
        0.0,
        vy / r2 - 2.0 * c * dx / r4,
        -vx / r2 - 2.0 * c * dy / r4,
        -dy / r2,
        dx / r2,
        vx / r2 - 2.0 * e * dx / r4,
        vy / r2 - 2.0 * e * dy / r4,
        dx / r2,
        dy / r2,
        -dx / (r2 * r),
        -dy / (r2 * r),
        0.0,
        0.0,
    );
    Some((y, j))
}

/// The Cartesian state of the modified polar state `y` relative to a sensor at `s` with
/// reference velocity `v_ref`, and the Jacobian `dx/dy`. `None` unless `1/r > 0`.
pub(crate) fn from_mp(
    y: &StateVector,
    s: &Vector2<f64>,
    v_ref: &Vector2<f64>,
) -> Option<(StateVector, StateMatrix)> {
    if !(y[3] > 0.0 && y.iter().all(|v| v.is_finite())) {
        return None;
    }
    let r = 1.0 / y[3];
    let (sb, cb) = y[0].sin_cos();
    let (u, up) = (Vector2::new(cb, sb), Vector2::new(-sb, cb));
    let w = u * y[2] + up * y[1];
    let d = u * r;
    let v = w * r;
    let x = StateVector::new(s.x + d.x, s.y + d.y, v_ref.x + v.x, v_ref.y + v.y);
    // d = r u, v = r (y3 u + y2 u_perp), dr/dy4 = -r^2; du/db = u_perp, du_perp/db = -u.
    let dvdb = (up * y[2] - u * y[1]) * r;
    let j = Matrix4::new(
        r * up.x,
        0.0,
        0.0,
        -r * r * u.x,
        r * up.y,
        0.0,
        0.0,
        -r * r * u.y,
        dvdb.x,
        r * up.x,
        r * u.x,
        -r * r * w.x,
        dvdb.y,
        r * up.y,
        r * u.y,
        -r * r * w.y,
    );
    if x.iter().chain(j.iter()).all(|v| v.is_finite()) {
        Some((x, j))
    } else {
        None
    }
}

/// The exact MP prediction over `dt` with sensor displacement `disp` and reference
/// velocities `v_ref0` (old) and `v_ref1` (new), and its Jacobian `dy'/dy` (module
/// documentation). `None` if the predicted relative position is at the sensor.
pub(crate) fn predict_mp(
    y: &StateVector,
    dt: f64,
    disp: &Vector2<f64>,
    v_ref0: &Vector2<f64>,
    v_ref1: &Vector2<f64>,
) -> Option<(StateVector, StateMatrix)> {
    let (sb, cb) = y[0].sin_cos();
    let (u, up) = (Vector2::new(cb, sb), Vector2::new(-sb, cb));
    let c = v_ref0 * dt - disp;
    let g = v_ref0 - v_ref1;
    let a = u * (1.0 + dt * y[2]) + up * (dt * y[1]) + c * y[3];
    let e = u * y[2] + up * y[1] + g * y[3];
    let a2 = a.norm_squared();
    if !(a2 > 0.0 && a2.is_finite()) {
        return None;
    }
    let an = a2.sqrt();
    let cross = a.x * e.y - a.y * e.x;
    let dot = a.dot(&e);
    let yp = StateVector::new(a.y.atan2(a.x), cross / a2, dot / a2, y[3] / an);
    // da/dy and de/dy (2 x 4 each, columns b, b_dot, r_dot/r, 1/r).
    let da = [up * (1.0 + dt * y[2]) - u * (dt * y[1]), up * dt, u * dt, c];
    let de = [up * y[2] - u * y[1], up, u, g];
    let a4 = a2 * a2;
    // Gradients of y' with respect to a and e.
    let db_da = Vector2::new(-a.y / a2, a.x / a2);
    let dc_da = Vector2::new(e.y / a2, -e.x / a2) - a * (2.0 * cross / a4);
    let dc_de = Vector2::new(-a.y / a2, a.x / a2);
    let dd_da = e / a2 - a * (2.0 * dot / a4);
    let dd_de = a / a2;
    let di_da = -a * (y[3] / (a2 * an));
    let mut j = StateMatrix::zeros();
    for col in 0..4 {
        j[(0, col)] = db_da.dot(&da[col]);
        j[(1, col)] = dc_da.dot(&da[col]) + dc_de.dot(&de[col]);
        j[(2, col)] = dd_da.dot(&da[col]) + dd_de.dot(&de[col]);
        j[(3, col)] = di_da.dot(&da[col]);
    }
    j[(3, 3)] += 1.0 / an;
    if yp.iter().chain(j.iter()).all(|v| v.is_finite()) {
        Some((yp, j))
    } else {
        None
    }
}

/// A Cartesian Gaussian in modified polar coordinates about a sensor at `s` with reference
/// velocity `v_ref`: the mean by the exact map, `P_mp = J P J^T` (symmetrised).
pub(crate) fn cartesian_to_mp(
    g: &GaussianState,
    s: &Vector2<f64>,
    v_ref: &Vector2<f64>,
) -> Result<GaussianState> {
    let (y, j) = to_mp(&g.mean, s, v_ref).ok_or_else(|| fail("prior at the sensor"))?;
    Ok(GaussianState::new(
        y,
        symmetrise(&(j * g.cov * j.transpose())),
    ))
}

/// The MP prediction of `state` over `dt` to the sensor position `s1` (displacement
/// `disp`, reference velocities `v_ref0` and `v_ref1`): `y' = f(y)` exactly, `P' = F P F^T +
/// G Q G^T` with `G = dy/dx` at the predicted state (the type's documentation).
pub(crate) fn predict_step(
    state: &GaussianState,
    motion: &NearlyConstantVelocity,
    dt: f64,
    disp: &Vector2<f64>,
    v_ref0: &Vector2<f64>,
    v_ref1: &Vector2<f64>,
    s1: &Vector2<f64>,
) -> Result<(StateVector, StateMatrix)> {
    let (yp, f) = predict_mp(&state.mean, dt, disp, v_ref0, v_ref1)
        .ok_or_else(|| fail("predicted target at the sensor"))?;
    let q = motion.noise(dt);
    let (xp, _) = from_mp(&yp, s1, v_ref1).ok_or_else(|| fail("predicted 1/r <= 0"))?;
    let (_, g) = to_mp(&xp, s1, v_ref1).ok_or_else(|| fail("predicted target at the sensor"))?;
    let pm = symmetrise(&(f * state.cov * f.transpose() + g * q * g.transpose()));
    Ok((yp, pm))
}

/// The Cartesian summary of the MP estimate `(y, p)` about a sensor at `s1` with reference
/// velocity `v_ref1`: the exact map of the mean, `J P J^T` with `J = dx/dy` at it, checked
/// finite and positive definite.
pub(crate) fn cartesian_summary(
    y: &StateVector,
    p: &StateMatrix,
    s1: &Vector2<f64>,
    v_ref1: &Vector2<f64>,
) -> Result<GaussianState> {
    let (x, jx) = from_mp(y, s1, v_ref1).ok_or_else(|| fail("updated 1/r <= 0"))?;
    let cov = symmetrise(&(jx * p * jx.transpose()));
    let summary = GaussianState::new(x, cov);
    summary.check_finite("MP-EKF: Cartesian summary")?;
    check_spd(&cov, "MP-EKF: Cartesian summary covariance")?;
    Ok(summary)
}

struct MpRun {
    min_inverse_range: f64,
    motion: NearlyConstantVelocity,
    /// The Cartesian prior, kept until the second bearing fixes the reference velocity.
    prior: GaussianState,
    /// The MP mean and covariance (after the first step).
    mp: Option<GaussianState>,
    sensor: Vector2<f64>,
    v_ref: Vector2<f64>,
    t_s: f64,
    summary: GaussianState,
    innovation: Option<Innovation<1>>,
}

fn fail(context: &str) -> Error {
    Error::NonFinite {
        context: format!("MP-EKF: {context}"),
    }
}

impl TrackerRun for MpRun {
    fn step(&mut self, m: &BearingMeasurement) -> Result<()> {
        let dt = m.t_s - self.t_s;
        let s1 = m.model.sensor;
        let disp = s1 - self.sensor;
        let v_ref1 = if dt > 0.0 { disp / dt } else { self.v_ref };
        let state = match self.mp {
            Some(s) => s,
            None => {
                // Convert the prior with v_ref,0 = v_ref,1.
                self.v_ref = v_ref1;
                cartesian_to_mp(&self.prior, &self.sensor, &self.v_ref)?
            }
        };
        // Predict.
        let (yp, pm) = predict_step(&state, &self.motion, dt, &disp, &self.v_ref, &v_ref1, &s1)?;
        // Update: H = [1, 0, 0, 0].
        let z = m.value[0];
        if !z.is_finite() {
            return Err(fail("bearing"));
        }
        let nu = units::wrap_pi(z - yp[0]);
        let r = m.model.sd_rad * m.model.sd_rad;
        let sv = pm[(0, 0)] + r;
        if !(sv > 0.0 && sv.is_finite()) {
            return Err(fail("innovation variance"));
        }
        let k = pm.column(0) / sv;
        let mut y = yp + k * nu;
        y[0] = units::wrap_pi(y[0]);
        y[3] = y[3].max(self.min_inverse_range);
        // Joseph form: (I - K H) P (I - K H)^T + K R K^T.
        let mut a = StateMatrix::identity();
        for i in 0..4 {
            a[(i, 0)] -= k[i];
        }
        let p = symmetrise(&(a * pm * a.transpose() + k * k.transpose() * r));
        check_spd(&p, "MP-EKF: posterior covariance")?;
        let summary = cartesian_summary(&y, &p, &s1, &v_ref1)?;
        self.mp = Some(GaussianState::new(y, p));
        self.sensor = s1;
        self.v_ref = v_ref1;
        self.t_s = m.t_s;
        self.summary = summary;
        self.innovation = Some(Innovation {
            value: nalgebra::Vector1::new(nu),
            cov: nalgebra::Matrix1::new(sv),
            nis: nu * nu / sv,
        });
        Ok(())
    }

    fn summary(&self) -> GaussianState {
        self.summary
    }

    fn innovation(&self) -> Option<Innovation<1>> {
        self.innovation
    }
}

pub(crate) mod cones;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracking::{
        BearingModel, BearingPrior, Ekf, GaussianTracker, RunStream, run_tracker_into, truth,
    };

    fn sample_state() -> (StateVector, Vector2<f64>, Vector2<f64>) {
        (
            StateVector::new(4928.6, 842.0, -1.32, -1.58),
            Vector2::new(-310.0, 120.0),
            Vector2::new(1.6, -1.9),
        )
    }

    /// Central-difference Jacobian of `f` at `x` with steps `h`.
    fn fd(f: impl Fn(&StateVector) -> StateVector, x: &StateVector, h: &[f64; 4]) -> StateMatrix {
        let mut j = StateMatrix::zeros();
        for c in 0..4 {
            let mut p = *x;
            let mut m = *x;
            p[c] += h[c];
            m[c] -= h[c];
            let d = (f(&p) - f(&m)) / (2.0 * h[c]);
            j.set_column(c, &d);
        }
        j
    }

    /// Round trips both ways to rounding, the two Jacobians inverse to each other, and each
    /// against central differences (relative 1e-6: truncation O(h^2) with h 1e-4 of each
    /// component's scale).
    #[test]
    fn transforms_round_trip_and_jacobians_match() {
        let (x, s, vr) = sample_state();
        let (y, jy) = to_mp(&x, &s, &vr).unwrap();
        let (xb, jx) = from_mp(&y, &s, &vr).unwrap();
        assert!((xb - x).abs().max() < 1e-9, "{xb} vs {x}");
        assert!((jx * jy - StateMatrix::identity()).abs().max() < 1e-9);
        let hx = [0.5, 0.5, 1e-4, 1e-4];
        let jfd = fd(|x| to_mp(x, &s, &vr).unwrap().0, &x, &hx);
        assert!(
            (jfd - jy).abs().max() < 1e-6 * jy.abs().max(),
            "{jfd} vs {jy}"
        );
        let hy = [1e-6, 1e-9, 1e-9, 1e-9];
        let jfd = fd(|y| from_mp(y, &s, &vr).unwrap().0, &y, &hy);
        assert!(
            (jfd - jx).abs().max() < 1e-6 * jx.abs().max(),
            "{jfd} vs {jx}"
        );
        assert!(from_mp(&StateVector::new(0.1, 0.0, 0.0, -1e-4), &s, &vr).is_none());
        assert!(to_mp(&StateVector::new(s.x, s.y, 0.0, 0.0), &s, &vr).is_none());
    }

    /// The MP prediction is exact: for a sensor that turns and speeds up between samples
    /// (any displacement, reference velocities from finite differences), predicting in MP
    /// equals converting the Cartesian constant-velocity prediction; its Jacobian matches
    /// central differences.
    #[test]
    fn prediction_is_exact_for_an_accelerating_sensor() {
        let (x, s0, _) = sample_state();
        let dt = 60.0;
        let s_prev = s0 - Vector2::new(150.0, 40.0);
        let s1 = s0 + Vector2::new(30.0, 170.0); // a turn
        let v0 = (s0 - s_prev) / dt;
        let v1 = (s1 - s0) / dt;
        let (y, _) = to_mp(&x, &s0, &v0).unwrap();
        let (yp, jp) = predict_mp(&y, dt, &(s1 - s0), &v0, &v1).unwrap();
        let xp = NearlyConstantVelocity::transition(dt) * x;
        let (want, _) = to_mp(&xp, &s1, &v1).unwrap();
        assert!((yp - want).abs().max() < 1e-12, "{yp} vs {want}");
        let h = [1e-6, 1e-9, 1e-9, 1e-9];
        let jfd = fd(
            |y| predict_mp(y, dt, &(s1 - s0), &v0, &v1).unwrap().0,
            &y,
            &h,
        );
        assert!(
            (jfd - jp).abs().max() < 1e-6 * jp.abs().max(),
            "{jfd} vs {jp}"
        );
        // A sensor at constant velocity: the first three components do not depend on 1/r.
        let (_, jc) = predict_mp(&y, dt, &(v0 * dt), &v0, &v0).unwrap();
        assert!(jc[(0, 3)].abs() + jc[(1, 3)].abs() + jc[(2, 3)].abs() < 1e-15);
    }

    /// Both EKFs linearise where the functions are nearly linear when the noise is tiny, so
    /// they must agree to first order: the difference of their means, in units of the
    /// posterior position sd, must vanish *linearly* with the noise (`O(sd / r)`), and would
    /// stay of order one for a first-order disagreement (a wrong Jacobian, prediction or
    /// frame). Run at noise scale 1 (prior sd 3 m in range, 1 cm/s and 5 mrad in velocity,
    /// bearing sd 1e-5 rad, no process noise) and at scale 1/10: the largest ratio over the
    /// run must be below 2 % at scale 1 and fall at least fivefold at scale 1/10 (tenfold
    /// in theory). The covariances agree to 1 % likewise.
    #[test]
    fn agrees_with_the_cartesian_ekf_to_first_order_with_tiny_noise() {
        let big = mp_vs_cartesian(1.0);
        let small = mp_vs_cartesian(0.1);
        eprintln!("largest mean difference / position sd: {big:e} (scale 1), {small:e} (1/10)");
        assert!(big < 0.02, "{big}");
        assert!(small < big / 5.0, "{small} vs {big}");
    }

    fn mp_vs_cartesian(scale: f64) -> f64 {
        let sd = 1e-5 * scale;
        // The prior's course is the first bearing plus pi, so the truth must head there
        // for the prior to be consistent (otherwise a confident, wrong prior puts both
        // filters far from the linear regime).
        let x0 = StateVector::new(4000.0, 3000.0, -1.6, -1.2);
        let sensor = |t: f64| {
            if t <= 600.0 {
                Vector2::new(2.5 * t, 0.0)
            } else {
                Vector2::new(1500.0, 2.5 * (t - 600.0))
            }
        };
        let b: Vec<BearingMeasurement> = (0..25)
            .map(|k| {
                let t = 60.0 * k as f64;
                let p = Vector2::new(x0[0] + t * x0[2], x0[1] + t * x0[3]);
                let z = truth::true_bearing(&p, &sensor(t)) + sd * (((k * 7) % 5) as f64 - 2.0);
                BearingModel::new(sensor(t), sd).unwrap().measurement(t, z)
            })
            .collect();
        let r0 = (Vector2::new(x0[0], x0[1]) - sensor(0.0)).norm();
        let prior = BearingPrior {
            range_m: r0 + 2.0 * scale,
            range_sd_m: 3.0 * scale,
            speed_mps: x0[2].hypot(x0[3]),
            speed_sd_mps: 0.01 * scale,
            course_sd_rad: 0.005 * scale,
            bearing_sd_rad: sd,
        };
        let motion = NearlyConstantVelocity::new(0.0).unwrap();
        let ctx = TrackContext {
            prior: &prior,
            motion: &motion,
            stream: RunStream { seed: 0, run: 0 },
        };
        let mut a = Vec::new();
        let mut c = Vec::new();
        run_tracker_into(&MpEkf::new("mpekf"), ctx, &b, &mut a).unwrap();
        run_tracker_into(&GaussianTracker::new("ekf", Ekf::new()), ctx, &b, &mut c).unwrap();
        let mut worst = 0.0f64;
        for (p, q) in a.iter().zip(&c).skip(1) {
            let sdp = (q.state.cov[(0, 0)] + q.state.cov[(1, 1)]).sqrt();
            let d = (p.state.position() - q.state.position()).norm();
            worst = worst.max(d / sdp);
            assert!(
                d < 0.01 * sdp,
                "t = {}: means differ by {d} m, sd {sdp} m",
                p.t_s
            );
            let rel = (p.state.cov - q.state.cov).abs().max() / q.state.cov.abs().max();
            assert!(rel < 0.01, "t = {}: covariances differ by {rel}", p.t_s);
        }
        worst
    }
}
