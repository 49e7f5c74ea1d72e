//! Ship (tow point) trajectories.
//!
//! Two kinds, both implementing [`Trajectory`]:
//!
//! - [`Schedule`]: constant speed, a list of legs (hold a course for a duration; turn at a
//!   constant rate to a new course). Closed form: on a hold leg `p(t) = p0 + V u(phi0) (t -
//!   t0)`; on a turn at signed mathematical rate `w` (counter-clockwise positive, i.e. a port
//!   turn) `phi(t) = phi0 + w (t - t0)`, `p(t) = p0 + (V / w) (sin phi - sin phi0,
//!   cos phi0 - cos phi)`, `v = V u(phi)`, `a = V w (-sin phi, cos phi)`. The acceleration
//!   jumps where a turn starts or ends: those instants are the trajectory's breakpoints, and
//!   integrators land their steps on them.
//! - [`NavTrack`]: a recorded navigation track (CSV `t_s,x_m,y_m`) through a cubic smoothing
//!   spline (Reinsch 1967; Green & Silverman 1994, ch. 2), so velocity and acceleration are
//!   the spline's derivatives, not finite differences of noisy fixes.
//!
//! Before the first time a trajectory extends backwards along its initial velocity, and after
//! the last time forwards along its final velocity: the ship's "past track" before t = 0 is
//! a straight line, which is what the wake-following model and the straight initial cable
//! state assume.

use std::path::Path;

use nalgebra::Vector2;

use crate::error::{Error, Result};
use crate::quadrature::GaussLegendre;
use crate::units;

/// Position, velocity and acceleration of the tow point at one instant (SI, x east, y north).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShipState {
    /// Time, s.
    pub t: f64,
    /// Position, m.
    pub pos: Vector2<f64>,
    /// Velocity, m/s.
    pub vel: Vector2<f64>,
    /// Acceleration, m/s^2.
    pub acc: Vector2<f64>,
}

impl ShipState {
    /// Course over ground as a mathematical angle (radians, counter-clockwise from east).
    pub fn course_math(&self) -> f64 {
        self.vel.y.atan2(self.vel.x)
    }

    /// Course over ground in nautical degrees, [0, 360).
    pub fn course_deg(&self) -> f64 {
        units::math_rad_to_nautical_deg(self.course_math())
    }
}

/// A tow point trajectory.
///
/// The time axis is split into pieces by [`Trajectory::breakpoints`] (piece `i` is
/// `[b_{i-1}, b_i]`, with `b_{-1} = -inf` and `b_n = +inf`). Inside a piece the kinematics are
/// smooth; [`Trajectory::state_in`] evaluates the formula of a given piece, even at its end
/// points, so that an integrator working on one piece sees one-sided limits.
pub trait Trajectory: Send + Sync {
    /// Kinematics at `t` using the formula of piece `piece`.
    fn state_in(&self, t: f64, piece: usize) -> ShipState;

    /// Sorted instants where the acceleration is discontinuous.
    fn breakpoints(&self) -> &[f64];

    /// Distance run along the track from t = 0 to `t` (negative before 0), m.
    fn distance_run(&self, t: f64) -> f64;

    /// The time at which the distance run equals `s` (inverse of [`Trajectory::distance_run`]).
    fn time_at_distance(&self, s: f64) -> f64;

    /// The piece containing `t` (right-continuous: a breakpoint belongs to the later piece).
    fn piece_at(&self, t: f64) -> usize {
        self.breakpoints().partition_point(|&b| b <= t)
    }

    /// Kinematics at `t` (right-continuous at breakpoints).
    fn state(&self, t: f64) -> ShipState {
        self.state_in(t, self.piece_at(t))
    }
}

/// Direction of a turn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TurnDirection {
    /// To port: course decreasing (counter-clockwise seen from above).
    Port,
    /// To starboard: course increasing (clockwise seen from above).
    Starboard,
    /// Whichever is shorter (port on a tie of exactly 180 deg).
    Shortest,
}

/// One leg of a [`Schedule`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Leg {
    /// Hold the current course for `duration_s` seconds.
    Hold {
        /// Duration, s (> 0).
        duration_s: f64,
    },
    /// Turn at a constant rate until the course is `to_course_deg`.
    Turn {
        /// Final course, nautical degrees.
        to_course_deg: f64,
        /// Turn rate magnitude, degrees per minute (> 0).
        rate_deg_per_min: f64,
        /// Direction.
        direction: TurnDirection,
    },
}

/// A field-level validation failure: the field path (relative to the object validated) and
/// what is wrong. Scenario loading turns it into [`Error::Invalid`] with the file name.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// Dotted field path.
    pub field: String,
    /// Message.
    pub message: String,
}

impl FieldError {
    /// Builds a field error.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        FieldError {
            field: field.into(),
            message: message.into(),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    t0: f64,
    p0: Vector2<f64>,
    /// Mathematical course at t0.
    phi0: f64,
    /// Signed mathematical turn rate (rad/s, counter-clockwise positive); 0 on a hold.
    omega: f64,
}

/// A constant-speed schedule of legs (closed form).
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    speed: f64,
    pieces: Vec<Piece>,
    breakpoints: Vec<f64>,
}

impl Schedule {
    /// Builds a schedule starting at `start` (m) at t = 0 with speed `speed_mps` on nautical
    /// course `course_deg`, flying `legs` in order and holding the last course afterwards.
    ///
    /// Errors name the offending field (`legs[2].rate_deg_per_min`, ...).
    pub fn new(
        start: Vector2<f64>,
        speed_mps: f64,
        course_deg: f64,
        legs: &[Leg],
    ) -> std::result::Result<Self, FieldError> {
        if !(start.x.is_finite() && start.y.is_finite()) {
            return Err(FieldError::new("x_m/y_m", "start position must be finite"));
        }
        if !(speed_mps.is_finite() && speed_mps > 0.0) {
            return Err(FieldError::new(
                "speed_kn",
                format!("must be a finite speed > 0 knots (got {speed_mps} m/s)"),
            ));
        }
        if !course_deg.is_finite() {
            return Err(FieldError::new("course_deg", "must be finite (degrees)"));
        }
        let mut pieces = vec![Piece {
            t0: 0.0,
            p0: start,
            phi0: units::nautical_deg_to_math_rad(course_deg),
            omega: 0.0,
        }];
        let mut breakpoints = Vec::new();
        let mut t = 0.0;
        let mut p = start;
        let mut phi = pieces[0].phi0;
        let mut course = units::wrap_deg_360(course_deg);
        for (i, leg) in legs.iter().enumerate() {
            match *leg {
                Leg::Hold { duration_s } => {
                    if !(duration_s.is_finite() && duration_s > 0.0) {
                        return Err(FieldError::new(
                            format!("legs[{i}].duration_s"),
                            format!("must be a finite duration > 0 s (got {duration_s})"),
                        ));
                    }
                    let last = pieces.last_mut().expect("at least one piece");
                    if last.omega != 0.0 {
                        breakpoints.push(t);
                        pieces.push(Piece {
                            t0: t,
                            p0: p,
                            phi0: phi,
                            omega: 0.0,
                        });
                    }
                    p += units::unit(phi) * (speed_mps * duration_s);
                    t += duration_s;
                }
                Leg::Turn {
                    to_course_deg,
                    rate_deg_per_min,
                    direction,
                } => {
                    if !to_course_deg.is_finite() {
                        return Err(FieldError::new(
                            format!("legs[{i}].to_course_deg"),
                            "must be finite (nautical degrees)",
                        ));
                    }
                    let target = units::wrap_deg_360(to_course_deg);
                    // Clockwise (starboard) change in [0, 360).
                    let cw = units::wrap_deg_360(target - course);
                    if cw == 0.0 {
                        return Err(FieldError::new(
                            format!("legs[{i}].to_course_deg"),
                            format!(
                                "a turn must change the course (already on {course} deg); use a \
                                 hold leg instead"
                            ),
                        ));
                    }
                    if !(rate_deg_per_min.is_finite() && rate_deg_per_min > 0.0) {
                        return Err(FieldError::new(
                            format!("legs[{i}].rate_deg_per_min"),
                            format!(
                                "must be a finite turn rate > 0 deg/min for a course change of \
                                 {cw:.3} deg to starboard / {:.3} deg to port (got \
                                 {rate_deg_per_min})",
                                360.0 - cw
                            ),
                        ));
                    }
                    let (change_deg, sign) = match direction {
                        TurnDirection::Starboard => (cw, -1.0),
                        TurnDirection::Port => (360.0 - cw, 1.0),
                        TurnDirection::Shortest if cw < 180.0 => (cw, -1.0),
                        TurnDirection::Shortest => (360.0 - cw, 1.0),
                    };
                    let omega = sign * units::deg_per_min_to_rad_per_s(rate_deg_per_min);
                    let duration = change_deg / rate_deg_per_min * 60.0;
                    breakpoints.push(t);
                    pieces.push(Piece {
                        t0: t,
                        p0: p,
                        phi0: phi,
                        omega,
                    });
                    let phi1 = phi + omega * duration;
                    p += turn_displacement(speed_mps, phi, omega, duration);
                    // Snap to the exact final course to avoid drift over many legs.
                    phi = phi1 + units::wrap_pi(units::nautical_deg_to_math_rad(target) - phi1);
                    course = target;
                    t += duration;
                }
            }
        }
        if pieces.last().is_some_and(|pc| pc.omega != 0.0) {
            breakpoints.push(t);
            pieces.push(Piece {
                t0: t,
                p0: p,
                phi0: phi,
                omega: 0.0,
            });
        }
        Ok(Schedule {
            speed: speed_mps,
            pieces,
            breakpoints,
        })
    }

    /// Speed, m/s.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Time at which the last leg ends, s.
    pub fn end_of_legs(&self) -> f64 {
        self.breakpoints.last().copied().unwrap_or(0.0)
    }

    /// The same schedule rotated by `angle` (radians, counter-clockwise) about the origin.
    pub fn rotated(&self, angle: f64) -> Schedule {
        let r = nalgebra::Rotation2::new(angle);
        Schedule {
            speed: self.speed,
            pieces: self
                .pieces
                .iter()
                .map(|pc| Piece {
                    p0: r * pc.p0,
                    phi0: pc.phi0 + angle,
                    ..*pc
                })
                .collect(),
            breakpoints: self.breakpoints.clone(),
        }
    }
}

fn turn_displacement(v: f64, phi0: f64, omega: f64, dt: f64) -> Vector2<f64> {
    let phi = phi0 + omega * dt;
    let (s0, c0) = phi0.sin_cos();
    let (s1, c1) = phi.sin_cos();
    Vector2::new(s1 - s0, c0 - c1) * (v / omega)
}

impl Trajectory for Schedule {
    fn state_in(&self, t: f64, piece: usize) -> ShipState {
        let pc = &self.pieces[piece.min(self.pieces.len() - 1)];
        let dt = t - pc.t0;
        if pc.omega == 0.0 {
            ShipState {
                t,
                pos: pc.p0 + units::unit(pc.phi0) * (self.speed * dt),
                vel: units::unit(pc.phi0) * self.speed,
                acc: Vector2::zeros(),
            }
        } else {
            let phi = pc.phi0 + pc.omega * dt;
            let u = units::unit(phi);
            ShipState {
                t,
                pos: pc.p0 + turn_displacement(self.speed, pc.phi0, pc.omega, dt),
                vel: u * self.speed,
                acc: Vector2::new(-u.y, u.x) * (self.speed * pc.omega),
            }
        }
    }

    fn breakpoints(&self) -> &[f64] {
        &self.breakpoints
    }

    fn distance_run(&self, t: f64) -> f64 {
        self.speed * t
    }

    fn time_at_distance(&self, s: f64) -> f64 {
        s / self.speed
    }
}

/// One coordinate of a cubic smoothing spline: values `g` and second derivatives `gamma` at
/// the knots (natural end conditions, `gamma_0 = gamma_{n-1} = 0`).
#[derive(Debug, Clone, PartialEq)]
struct SplineAxis {
    g: Vec<f64>,
    gamma: Vec<f64>,
}

impl SplineAxis {
    /// Value, first and second derivative on interval `i` (knots `t[i]`, `t[i+1]`).
    fn eval(&self, t: &[f64], i: usize, x: f64) -> (f64, f64, f64) {
        let h = t[i + 1] - t[i];
        let a = t[i + 1] - x;
        let b = x - t[i];
        let (g0, g1) = (self.g[i], self.g[i + 1]);
        let (c0, c1) = (self.gamma[i], self.gamma[i + 1]);
        let f = (a * g0 + b * g1) / h
            + ((a * a * a - h * h * a) * c0 + (b * b * b - h * h * b) * c1) / (6.0 * h);
        let d =
            (g1 - g0) / h + ((h * h - 3.0 * a * a) * c0 + (3.0 * b * b - h * h) * c1) / (6.0 * h);
        let dd = (a * c0 + b * c1) / h;
        (f, d, dd)
    }
}

/// A recorded navigation track through a cubic smoothing spline.
///
/// With knots `t_1 < ... < t_n`, `h_i = t_{i+1} - t_i`, the natural cubic spline with knot
/// values `g` and second derivatives `gamma` satisfies `Q^T g = R gamma` (Green & Silverman
/// 1994, sec. 2.1.2), where `Q` is n x (n-2) with `q_{j-1,j} = 1/h_{j-1}`,
/// `q_{jj} = -1/h_{j-1} - 1/h_j`, `q_{j+1,j} = 1/h_j`, and `R` is the (n-2) x (n-2)
/// tridiagonal matrix `r_jj = (h_{j-1} + h_j)/3`, `r_{j,j+1} = h_j/6`. Minimising
/// `sum (y_i - g_i)^2 + lambda int g''^2` gives the pentadiagonal system
/// `(R + lambda Q^T Q) gamma = Q^T y`, `g = y - lambda Q gamma` (Reinsch 1967). `lambda = 0`
/// interpolates. Given the fixes' standard deviation sigma, lambda is chosen (shared by both
/// axes) so that the residual sum of squares is `2 n sigma^2` (Reinsch's criterion `S = n` per
/// axis).
#[derive(Debug, Clone, PartialEq)]
pub struct NavTrack {
    t: Vec<f64>,
    x: SplineAxis,
    y: SplineAxis,
    /// Cumulative distance run at each knot, measured from t = 0.
    dist: Vec<f64>,
    lambda: f64,
}

impl NavTrack {
    /// Builds the track from fixes `(t_s, x_m, y_m)` with strictly increasing times.
    /// `position_sigma_m` is the standard deviation of the fixes (0: interpolate them).
    pub fn new(
        fixes: &[(f64, f64, f64)],
        position_sigma_m: f64,
    ) -> std::result::Result<Self, FieldError> {
        if fixes.len() < 2 {
            return Err(FieldError::new(
                "rows",
                format!(
                    "a navigation track needs at least 2 fixes (got {})",
                    fixes.len()
                ),
            ));
        }
        for (i, w) in fixes.windows(2).enumerate() {
            if w[1].0.partial_cmp(&w[0].0) != Some(std::cmp::Ordering::Greater) {
                return Err(FieldError::new(
                    format!("rows[{}].t_s", i + 1),
                    format!(
                        "times must increase strictly (t = {} s follows t = {} s)",
                        w[1].0, w[0].0
                    ),
                ));
            }
        }
        if !(position_sigma_m.is_finite() && position_sigma_m >= 0.0) {
            return Err(FieldError::new(
                "position_sigma_m",
                format!("must be a finite standard deviation >= 0 m (got {position_sigma_m})"),
            ));
        }
        let t: Vec<f64> = fixes.iter().map(|f| f.0).collect();
        let xs: Vec<f64> = fixes.iter().map(|f| f.1).collect();
        let ys: Vec<f64> = fixes.iter().map(|f| f.2).collect();
        let n = t.len();
        let lambda = if position_sigma_m == 0.0 || n < 3 {
            0.0
        } else {
            let target = 2.0 * n as f64 * position_sigma_m * position_sigma_m;
            let rss = |lam: f64| {
                let sx = smoothing_spline(&t, &xs, lam);
                let sy = smoothing_spline(&t, &ys, lam);
                rss(&sx.g, &xs) + rss(&sy.g, &ys)
            };
            // Bracket in log(lambda) around the scale where the penalty matters (~ h^3).
            let hmean = (t[n - 1] - t[0]) / (n - 1) as f64;
            let mut lo = (hmean.powi(3) * 1e-8).ln();
            let mut hi = (hmean.powi(3) * (n as f64).powi(4) * 1e6).ln();
            if rss(hi.exp()) <= target {
                hi.exp()
            } else if rss(lo.exp()) >= target {
                lo.exp()
            } else {
                for _ in 0..80 {
                    let mid = 0.5 * (lo + hi);
                    if rss(mid.exp()) < target {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                (0.5 * (lo + hi)).exp()
            }
        };
        let x = smoothing_spline(&t, &xs, lambda);
        let y = smoothing_spline(&t, &ys, lambda);
        let mut track = NavTrack {
            t,
            x,
            y,
            dist: Vec::new(),
            lambda,
        };
        track.tabulate_distance();
        Ok(track)
    }

    /// Reads a CSV with columns `t_s,x_m,y_m` (others ignored) and builds the track.
    pub fn from_csv_path(path: &Path, position_sigma_m: f64) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, &e))?;
        Self::from_csv_str(&text, &path.display().to_string(), position_sigma_m)
    }

    /// Parses CSV text (see [`NavTrack::from_csv_path`]); `name` is used in error messages.
    pub fn from_csv_str(text: &str, name: &str, position_sigma_m: f64) -> Result<Self> {
        let table = crate::csvio::NumericTable::parse(text, name, &["t_s", "x_m", "y_m"], &[])?;
        let fixes: Vec<(f64, f64, f64)> = (0..table.rows())
            .map(|r| {
                (
                    table.get(r, "t_s"),
                    table.get(r, "x_m"),
                    table.get(r, "y_m"),
                )
            })
            .collect();
        table.check_increasing("t_s")?;
        NavTrack::new(&fixes, position_sigma_m)
            .map_err(|e| Error::invalid(name, e.field, e.message))
    }

    /// The smoothing parameter chosen (0 when interpolating), m^2 s^3 units.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// Knot times, s.
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    fn eval(&self, t: f64) -> ShipState {
        let n = self.t.len();
        let (t0, t1) = (self.t[0], self.t[n - 1]);
        // Linear extrapolation outside the fixes (natural end conditions make it C2).
        let (te, i) = if t < t0 {
            (t0, 0)
        } else if t > t1 {
            (t1, n - 2)
        } else {
            (t, (self.t.partition_point(|&k| k <= t)).clamp(1, n - 1) - 1)
        };
        let (fx, dx, ddx) = self.x.eval(&self.t, i, te);
        let (fy, dy, ddy) = self.y.eval(&self.t, i, te);
        let dt = t - te;
        let (acc, pos) = if dt == 0.0 {
            (Vector2::new(ddx, ddy), Vector2::new(fx, fy))
        } else {
            (Vector2::zeros(), Vector2::new(fx + dx * dt, fy + dy * dt))
        };
        ShipState {
            t,
            pos,
            vel: Vector2::new(dx, dy),
            acc,
        }
    }

    fn speed_at(&self, t: f64) -> f64 {
        self.eval(t).vel.norm()
    }

    fn tabulate_distance(&mut self) {
        let gl = GaussLegendre::new(8);
        let mut cum = vec![0.0; self.t.len()];
        for i in 1..self.t.len() {
            let seg = gl.integrate(self.t[i - 1], self.t[i], |s| self.speed_at(s));
            cum[i] = cum[i - 1] + seg;
        }
        // Shift so that the distance is measured from t = 0.
        let at0 = self.distance_from_table(&cum, 0.0);
        for c in &mut cum {
            *c -= at0;
        }
        self.dist = cum;
    }

    fn distance_from_table(&self, cum: &[f64], t: f64) -> f64 {
        let n = self.t.len();
        if t <= self.t[0] {
            return cum[0] - self.speed_at(self.t[0]) * (self.t[0] - t);
        }
        if t >= self.t[n - 1] {
            return cum[n - 1] + self.speed_at(self.t[n - 1]) * (t - self.t[n - 1]);
        }
        let i = self.t.partition_point(|&k| k <= t).clamp(1, n - 1) - 1;
        let gl = GaussLegendre::new(8);
        cum[i] + gl.integrate(self.t[i], t, |s| self.speed_at(s))
    }
}

fn rss(g: &[f64], y: &[f64]) -> f64 {
    g.iter().zip(y).map(|(a, b)| (a - b) * (a - b)).sum()
}

/// Solves the Reinsch system for one axis.
fn smoothing_spline(t: &[f64], y: &[f64], lambda: f64) -> SplineAxis {
    let n = t.len();
    if n < 3 {
        return SplineAxis {
            g: y.to_vec(),
            gamma: vec![0.0; n],
        };
    }
    let m = n - 2;
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    // Q column j (j = 0..m, interior knot j+1) has entries at rows j, j+1, j+2.
    let q = |j: usize| -> [f64; 3] {
        let a = 1.0 / h[j];
        let b = 1.0 / h[j + 1];
        [a, -a - b, b]
    };
    // Pentadiagonal symmetric matrix A = R + lambda Q^T Q, stored as three diagonals.
    let mut d0 = vec![0.0; m];
    let mut d1 = vec![0.0; m.saturating_sub(1)];
    let mut d2 = vec![0.0; m.saturating_sub(2)];
    let mut rhs = vec![0.0; m];
    for j in 0..m {
        let qj = q(j);
        d0[j] = (h[j] + h[j + 1]) / 3.0 + lambda * (qj[0] * qj[0] + qj[1] * qj[1] + qj[2] * qj[2]);
        rhs[j] = qj[0] * y[j] + qj[1] * y[j + 1] + qj[2] * y[j + 2];
        if j + 1 < m {
            let qk = q(j + 1);
            // Columns j and j+1 overlap in rows j+1, j+2.
            d1[j] = h[j + 1] / 6.0 + lambda * (qj[1] * qk[0] + qj[2] * qk[1]);
        }
        if j + 2 < m {
            let qk = q(j + 2);
            // Columns j and j+2 overlap in row j+2.
            d2[j] = lambda * (qj[2] * qk[0]);
        }
    }
    let gamma_in = solve_pentadiagonal_spd(&d0, &d1, &d2, &rhs);
    let mut gamma = vec![0.0; n];
    gamma[1..=m].copy_from_slice(&gamma_in);
    let mut g = y.to_vec();
    if lambda > 0.0 {
        for j in 0..m {
            let qj = q(j);
            g[j] -= lambda * qj[0] * gamma_in[j];
            g[j + 1] -= lambda * qj[1] * gamma_in[j];
            g[j + 2] -= lambda * qj[2] * gamma_in[j];
        }
    }
    SplineAxis { g, gamma }
}

/// Solves `A x = b` for a symmetric positive definite pentadiagonal `A` given by its main
/// diagonal `d0`, first super-diagonal `d1` and second super-diagonal `d2`, by a banded
/// LDL^T factorisation (bandwidth 2), O(n).
fn solve_pentadiagonal_spd(d0: &[f64], d1: &[f64], d2: &[f64], b: &[f64]) -> Vec<f64> {
    let m = d0.len();
    // L has unit diagonal and sub-diagonals l1 (i, i-1) and l2 (i, i-2).
    let mut d = vec![0.0; m];
    let mut l1 = vec![0.0; m];
    let mut l2 = vec![0.0; m];
    for i in 0..m {
        let a_ii = d0[i];
        let a_i_im1 = if i >= 1 { d1[i - 1] } else { 0.0 };
        let a_i_im2 = if i >= 2 { d2[i - 2] } else { 0.0 };
        if i >= 2 {
            l2[i] = a_i_im2 / d[i - 2];
        }
        if i >= 1 {
            let corr = if i >= 2 {
                l2[i] * l1[i - 1] * d[i - 2]
            } else {
                0.0
            };
            l1[i] = (a_i_im1 - corr) / d[i - 1];
        }
        let mut di = a_ii;
        if i >= 1 {
            di -= l1[i] * l1[i] * d[i - 1];
        }
        if i >= 2 {
            di -= l2[i] * l2[i] * d[i - 2];
        }
        d[i] = di;
    }
    let mut z = b.to_vec();
    for i in 0..m {
        if i >= 1 {
            z[i] -= l1[i] * z[i - 1];
        }
        if i >= 2 {
            z[i] -= l2[i] * z[i - 2];
        }
    }
    for i in 0..m {
        z[i] /= d[i];
    }
    for i in (0..m).rev() {
        if i + 1 < m {
            z[i] -= l1[i + 1] * z[i + 1];
        }
        if i + 2 < m {
            z[i] -= l2[i + 2] * z[i + 2];
        }
    }
    z
}

impl Trajectory for NavTrack {
    fn state_in(&self, t: f64, _piece: usize) -> ShipState {
        self.eval(t)
    }

    fn breakpoints(&self) -> &[f64] {
        // The natural cubic spline has continuous acceleration, zero at both ends where
        // the linear extrapolation takes over: no kinks.
        &[]
    }

    fn distance_run(&self, t: f64) -> f64 {
        self.distance_from_table(&self.dist, t)
    }

    fn time_at_distance(&self, s: f64) -> f64 {
        let n = self.t.len();
        let (t0, t1) = (self.t[0], self.t[n - 1]);
        if s <= self.dist[0] {
            return t0 - (self.dist[0] - s) / self.speed_at(t0).max(f64::MIN_POSITIVE);
        }
        if s >= self.dist[n - 1] {
            return t1 + (s - self.dist[n - 1]) / self.speed_at(t1).max(f64::MIN_POSITIVE);
        }
        let i = self.dist.partition_point(|&d| d <= s).clamp(1, n - 1) - 1;
        // Newton on distance_run(t) = s inside the interval, safeguarded by bisection.
        let (mut lo, mut hi) = (self.t[i], self.t[i + 1]);
        let frac = (s - self.dist[i]) / (self.dist[i + 1] - self.dist[i]).max(f64::MIN_POSITIVE);
        let mut t = lo + frac * (hi - lo);
        for _ in 0..60 {
            let f = self.distance_run(t) - s;
            if f.abs() < 1e-9 {
                break;
            }
            if f > 0.0 {
                hi = t;
            } else {
                lo = t;
            }
            let v = self.speed_at(t);
            let newton = t - f / v.max(f64::MIN_POSITIVE);
            t = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
        }
        t
    }
}
