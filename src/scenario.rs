//! Scenario files: schema, defaults, validation, and the embedded default.
//!
//! A scenario is a TOML file. Every table rejects unknown keys; every value is validated once,
//! when the file is loaded, and an error names the file, the field (as a dotted path such as
//! `cable.sections[1].length_m`) and what is allowed. Units are in the key names; at this
//! interface speeds are in knots and angles in nautical degrees (clockwise from north),
//! everything else SI.
//!
//! ```toml
//! [water]
//! density_kg_m3 = 1000.0        # default 1025 (sea water)
//! current_speed_kn = 0.0        # default 0: no current
//! current_toward_deg = 0.0      # nautical direction the current flows towards; default 0
//!
//! [ship]
//! x_m = 0.0                     # start position at t = 0; default 0
//! y_m = 0.0
//! speed_kn = 5.0                # required unless track_file is given
//! course_deg = 140.0            # required unless track_file is given
//! # track_file = "nav.csv"      # optional recorded track (t_s,x_m,y_m), relative to this file
//! # track_sigma_m = 0.0         # standard deviation of the recorded fixes; 0 interpolates
//! [[ship.legs]]
//! kind = "hold"                 # hold the course ...
//! duration_s = 720.0            # ... for this long
//! [[ship.legs]]
//! kind = "turn"                 # turn at a constant rate ...
//! to_course_deg = 20.0          # ... to this course,
//! rate_deg_per_min = 30.0       # ... at this rate (> 0),
//! direction = "port"            # "port" | "starboard" | "shortest" (default "shortest")
//!
//! [cable]
//! drag = "morison"              # "morison" (default) | "paper"
//! quadrature_points = 5         # Gauss-Legendre points per link, 1..=64; default 5
//! [[cable.sections]]            # from the tow point aft
//! name = "tow cable"
//! length_m = 723.0
//! diameter_m = 0.041
//! mass_per_length_kg_m = 2.33
//! cdn = 2.0                     # normal drag coefficient
//! cdt = 0.015                   # tangential drag coefficient (on pi D)
//! ca = 1.0                      # normal added-mass coefficient; default 1
//! links = 20                    # equal rigid links; default 10
//! array = false                 # exactly one section is the array; default false
//!
//! [integrator]
//! method = "adaptive"           # "adaptive" (RK4 with embedded 3rd-order error control,
//!                               # default) | "dopri5" (Dormand-Prince 5(4)) | "rk4" (fixed)
//! rel_tol = 1e-6                # adaptive: relative tolerance; default 1e-6
//! abs_tol = 1e-6                # adaptive: absolute tolerance, rad and rad/s; default 1e-6
//! max_step_s = 10.0             # adaptive: largest step, s; default 10
//! dt_s = 0.1                    # rk4: fixed step, s; default 0.1
//! max_angular_rate_rad_s = 10.0 # a link rate above this is a divergence; default 10
//!
//! [simulation]
//! duration_s = 1800.0           # default 1800
//! every_s = 10.0                # output interval of `simulate`; default 10
//!
//! [planner]                     # optional: the manoeuvre planner (every key defaulted,
//!                               # see `PlannerSpec`)
//! decision_time_s = 720.0       # when the manoeuvre is chosen; default 720
//! start_window_s = 240.0        # latest turn start after the decision, s; default 240
//! max_turn_rate_deg_per_min = 30.0
//! keep_out_m = 500.0            # minimum range to the estimated target; default 500
//! # sea_room_m = [[-5000.0, -5000.0], [8000.0, -5000.0], [8000.0, 5000.0], [-5000.0, 5000.0]]
//! criterion = "a"               # "a" (default) | "d"
//! ```

use std::path::{Path, PathBuf};

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::cable::{ChainModel, DragLaw, IntegratorSettings, Method, SectionProps};
use crate::error::{Error, Result};
use crate::quadrature;
use crate::ship::{FieldError, Leg, NavTrack, Schedule, Trajectory, TurnDirection};
use crate::units;

/// The seed paper's scenario, embedded in the binary as the default.
pub const PAPER_TOML: &str = include_str!("../scenarios/paper.toml");

/// Name used in messages for the embedded default scenario.
pub const PAPER_NAME: &str = "<embedded scenarios/paper.toml>";

/// Water properties.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WaterSpec {
    /// Density, kg/m^3 (default 1025, sea water; the paper uses 1000).
    #[serde(default = "default_density")]
    pub density_kg_m3: f64,
    /// Uniform current speed, knots (default 0).
    #[serde(default)]
    pub current_speed_kn: f64,
    /// Direction the current flows towards, nautical degrees (default 0).
    #[serde(default)]
    pub current_toward_deg: f64,
}

fn default_density() -> f64 {
    1025.0
}

impl Default for WaterSpec {
    fn default() -> Self {
        WaterSpec {
            density_kg_m3: default_density(),
            current_speed_kn: 0.0,
            current_toward_deg: 0.0,
        }
    }
}

/// A leg of the ship's schedule.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum LegSpec {
    /// Hold the current course.
    Hold {
        /// Duration, s.
        duration_s: f64,
    },
    /// Turn at a constant rate to a new course.
    Turn {
        /// Final course, nautical degrees.
        to_course_deg: f64,
        /// Turn rate, degrees per minute (> 0).
        rate_deg_per_min: f64,
        /// Turn direction (default shortest).
        #[serde(default = "default_direction")]
        direction: TurnDirection,
    },
}

impl LegSpec {
    /// The schedule leg this table describes.
    pub fn to_leg(&self) -> Leg {
        match *self {
            LegSpec::Hold { duration_s } => Leg::Hold { duration_s },
            LegSpec::Turn {
                to_course_deg,
                rate_deg_per_min,
                direction,
            } => Leg::Turn {
                to_course_deg,
                rate_deg_per_min,
                direction,
            },
        }
    }
}

fn default_direction() -> TurnDirection {
    TurnDirection::Shortest
}

/// The ship (tow point).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ShipSpec {
    /// Start position east, m (default 0).
    #[serde(default)]
    pub x_m: f64,
    /// Start position north, m (default 0).
    #[serde(default)]
    pub y_m: f64,
    /// Speed, knots.
    #[serde(default)]
    pub speed_kn: Option<f64>,
    /// Initial course, nautical degrees.
    #[serde(default)]
    pub course_deg: Option<f64>,
    /// Legs flown in order from t = 0; the last course is held afterwards.
    #[serde(default)]
    pub legs: Vec<LegSpec>,
    /// A recorded navigation track (CSV `t_s,x_m,y_m`) used instead of the legs; a relative
    /// path is relative to the scenario file.
    #[serde(default)]
    pub track_file: Option<PathBuf>,
    /// Standard deviation of the recorded fixes, m (default 0: interpolate).
    #[serde(default)]
    pub track_sigma_m: f64,
}

/// One section of the towed system.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SectionSpec {
    /// Name (default "section N").
    #[serde(default)]
    pub name: Option<String>,
    /// Length, m (> 0).
    pub length_m: f64,
    /// Diameter, m (> 0).
    pub diameter_m: f64,
    /// Mass per unit length in air, kg/m (> 0).
    pub mass_per_length_kg_m: f64,
    /// Normal drag coefficient (>= 0).
    pub cdn: f64,
    /// Tangential drag coefficient (>= 0).
    pub cdt: f64,
    /// Normal added-mass coefficient (>= 0, default 1).
    #[serde(default = "default_ca")]
    pub ca: f64,
    /// Number of equal rigid links (>= 1, default 10).
    #[serde(default = "default_links")]
    pub links: usize,
    /// True for the sensor array (exactly one section; default false).
    #[serde(default)]
    pub array: bool,
}

fn default_ca() -> f64 {
    1.0
}

fn default_links() -> usize {
    10
}

/// The towed cable and array.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CableSpec {
    /// Drag law (default Morison).
    #[serde(default = "default_drag")]
    pub drag: DragLaw,
    /// Gauss-Legendre points per link (default 5, the paper's).
    #[serde(default = "default_quadrature")]
    pub quadrature_points: usize,
    /// Sections from the tow point aft.
    pub sections: Vec<SectionSpec>,
}

fn default_drag() -> DragLaw {
    DragLaw::Morison
}

fn default_quadrature() -> usize {
    5
}

/// Integration method name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MethodName {
    /// RK4 with an embedded third-order error estimate and step-size control (default).
    Adaptive,
    /// Dormand-Prince 5(4) with error control.
    Dopri5,
    /// Linearly implicit Rosenbrock-W (ROS2) with error control, for fine chains.
    Implicit,
    /// Fixed-step classical RK4 (the seed paper's).
    Rk4,
}

impl MethodName {
    /// Name as written in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            MethodName::Adaptive => "adaptive",
            MethodName::Dopri5 => "dopri5",
            MethodName::Implicit => "implicit",
            MethodName::Rk4 => "rk4",
        }
    }
}

/// Integrator settings.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorSpec {
    /// Method (default adaptive).
    #[serde(default = "default_method")]
    pub method: MethodName,
    /// Relative tolerance (adaptive; default 1e-6).
    #[serde(default = "default_tol")]
    pub rel_tol: f64,
    /// Absolute tolerance, rad and rad/s (adaptive; default 1e-6).
    #[serde(default = "default_tol")]
    pub abs_tol: f64,
    /// Largest step, s (adaptive; default 10).
    #[serde(default = "default_max_step")]
    pub max_step_s: f64,
    /// Fixed step, s (rk4; default 0.1).
    #[serde(default = "default_dt")]
    pub dt_s: f64,
    /// Divergence bound on link angular rates, rad/s (default 10).
    #[serde(default = "default_max_rate")]
    pub max_angular_rate_rad_s: f64,
}

fn default_method() -> MethodName {
    MethodName::Adaptive
}
fn default_tol() -> f64 {
    1e-6
}
fn default_max_step() -> f64 {
    10.0
}
fn default_dt() -> f64 {
    0.1
}
fn default_max_rate() -> f64 {
    10.0
}

impl Default for IntegratorSpec {
    fn default() -> Self {
        IntegratorSpec {
            method: default_method(),
            rel_tol: default_tol(),
            abs_tol: default_tol(),
            max_step_s: default_max_step(),
            dt_s: default_dt(),
            max_angular_rate_rad_s: default_max_rate(),
        }
    }
}

/// Simulation span and output.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Duration from t = 0, s (default 1800).
    #[serde(default = "default_duration")]
    pub duration_s: f64,
    /// Output interval of `simulate`, s (default 10).
    #[serde(default = "default_every")]
    pub every_s: f64,
}

fn default_duration() -> f64 {
    1800.0
}
fn default_every() -> f64 {
    10.0
}

impl Default for SimulationSpec {
    fn default() -> Self {
        SimulationSpec {
            duration_s: default_duration(),
            every_s: default_every(),
        }
    }
}

/// The truth target: nearly constant velocity from a start state.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Position east at t = 0, m.
    pub x_m: f64,
    /// Position north at t = 0, m.
    pub y_m: f64,
    /// Speed, knots (>= 0).
    pub speed_kn: f64,
    /// Course, nautical degrees.
    pub course_deg: f64,
    /// Continuous white-acceleration intensity of the truth's process noise, m^2/s^3
    /// (default 0: a straight constant-velocity target).
    #[serde(default)]
    pub process_noise_m2_s3: f64,
}

/// Where the sensor is mounted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorMount {
    /// A towed array: bearings are measured at the array CG of the truth cable model.
    Towed,
    /// A hull-mounted sensor: bearings are measured at the ship (the literature's benchmark).
    Hull,
}

/// The bearing sensor.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Towed array or hull-mounted (default towed).
    #[serde(default = "default_mount")]
    pub mount: SensorMount,
    /// Standard deviation of the bearing noise, degrees (> 0).
    pub bearing_sigma_deg: f64,
    /// Sampling interval, s (> 0).
    pub interval_s: f64,
    /// Number of samples (>= 2), the first at `start_s`.
    pub samples: usize,
    /// Time of the first sample, s (default 0).
    #[serde(default)]
    pub start_s: f64,
}

fn default_mount() -> SensorMount {
    SensorMount::Towed
}

/// How the prior means are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PriorMeans {
    /// Drawn per run around the truth, as in the literature: range ~ N(r_true, sigma_r^2),
    /// speed ~ N(s_true, sigma_s^2), redrawn below the minima.
    Drawn,
    /// Fixed at `prior_range_m` and `prior_speed_kn`.
    Fixed,
}

/// UKF sigma points used in the update.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SigmaPointsSpec {
    /// Redrawn from the predicted mean and covariance (Stone Soup, FilterPy 2).
    Redraw,
    /// The predicted sigma points themselves (FilterPy 1.4).
    Propagate,
}

/// The tracker's own cable model: every key optional, the default being the truth's
/// `[cable]` table.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TrackerCableSpec {
    /// Links of every cable (non-array) section.
    #[serde(default)]
    pub cable_links: Option<usize>,
    /// Links of the array section.
    #[serde(default)]
    pub array_links: Option<usize>,
    /// Drag law.
    #[serde(default)]
    pub drag: Option<DragLaw>,
    /// Normal added-mass coefficient of every section.
    #[serde(default)]
    pub ca: Option<f64>,
    /// Factor on every section's normal drag coefficient (default 1).
    #[serde(default)]
    pub cdn_scale: Option<f64>,
    /// Factor on every section's tangential drag coefficient (default 1).
    #[serde(default)]
    pub cdt_scale: Option<f64>,
    /// The current the tracker believes in, knots (default: the truth's).
    #[serde(default)]
    pub current_speed_kn: Option<f64>,
    /// Direction of that current, nautical degrees towards (default: the truth's).
    #[serde(default)]
    pub current_toward_deg: Option<f64>,
}

/// UKF parameters (scaled unscented transform, Julier 2002).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct UkfSpec {
    /// Spread alpha (> 0; default 1).
    #[serde(default = "one")]
    pub alpha: f64,
    /// Prior-knowledge beta (default 2, optimal for Gaussians).
    #[serde(default = "two")]
    pub beta: f64,
    /// Secondary scaling kappa (default -1, i.e. 3 - n for n = 4).
    #[serde(default = "minus_one")]
    pub kappa: f64,
    /// Sigma points of the update (default redraw).
    #[serde(default = "default_sigma_points")]
    pub sigma_points: SigmaPointsSpec,
}

fn one() -> f64 {
    1.0
}
fn two() -> f64 {
    2.0
}
fn minus_one() -> f64 {
    -1.0
}
fn default_sigma_points() -> SigmaPointsSpec {
    SigmaPointsSpec::Redraw
}

impl Default for UkfSpec {
    fn default() -> Self {
        UkfSpec {
            alpha: 1.0,
            beta: 2.0,
            kappa: -1.0,
            sigma_points: SigmaPointsSpec::Redraw,
        }
    }
}

/// The tracker: prior, process noise, track loss, UKF parameters, own cable model.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TrackerSpec {
    /// Prior range mean, m (default 5000; with `prior_means = "drawn"` it is only used by
    /// `track`, which has no truth).
    #[serde(default = "default_prior_range")]
    pub prior_range_m: f64,
    /// Prior range standard deviation, m (default 2000).
    #[serde(default = "default_prior_range_sigma")]
    pub prior_range_sigma_m: f64,
    /// Prior speed mean, knots (default 4; see `prior_range_m`).
    #[serde(default = "default_prior_speed")]
    pub prior_speed_kn: f64,
    /// Prior speed standard deviation, knots (default 2).
    #[serde(default = "two")]
    pub prior_speed_sigma_kn: f64,
    /// Prior course standard deviation, degrees (default 180/sqrt(12) = 51.96, a uniform
    /// course over 180 degrees).
    #[serde(default = "default_course_sigma")]
    pub prior_course_sigma_deg: f64,
    /// Drawn per run (default, the literature's) or fixed.
    #[serde(default = "default_prior_means")]
    pub prior_means: PriorMeans,
    /// Drawn ranges at or below this are redrawn, m (default 600).
    #[serde(default = "default_min_range")]
    pub prior_min_range_m: f64,
    /// Drawn speeds at or below this are redrawn, knots (default 0.6).
    #[serde(default = "default_min_speed")]
    pub prior_min_speed_kn: f64,
    /// Continuous white-acceleration intensity of the filter's motion model, m^2/s^3
    /// (default 9e-6, the benchmark's).
    #[serde(default = "default_q")]
    pub process_noise_m2_s3: f64,
    /// A run whose final position error exceeds this has lost track, m (default 1000).
    #[serde(default = "default_track_loss")]
    pub track_loss_m: f64,
    /// UKF parameters.
    #[serde(default)]
    pub ukf: UkfSpec,
    /// The tracker's own cable model (default: the truth's).
    #[serde(default)]
    pub cable: TrackerCableSpec,
}

fn default_prior_range() -> f64 {
    5000.0
}
fn default_prior_range_sigma() -> f64 {
    2000.0
}
fn default_prior_speed() -> f64 {
    4.0
}
fn default_course_sigma() -> f64 {
    180.0 / 12f64.sqrt()
}
fn default_prior_means() -> PriorMeans {
    PriorMeans::Drawn
}
fn default_min_range() -> f64 {
    600.0
}
fn default_min_speed() -> f64 {
    0.6
}
fn default_q() -> f64 {
    9e-6
}
fn default_track_loss() -> f64 {
    1000.0
}

impl Default for TrackerSpec {
    fn default() -> Self {
        TrackerSpec {
            prior_range_m: default_prior_range(),
            prior_range_sigma_m: default_prior_range_sigma(),
            prior_speed_kn: default_prior_speed(),
            prior_speed_sigma_kn: 2.0,
            prior_course_sigma_deg: default_course_sigma(),
            prior_means: default_prior_means(),
            prior_min_range_m: default_min_range(),
            prior_min_speed_kn: default_min_speed(),
            process_noise_m2_s3: default_q(),
            track_loss_m: default_track_loss(),
            ukf: UkfSpec::default(),
            cable: TrackerCableSpec::default(),
        }
    }
}

/// A whole scenario as written in the file.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name.
    #[serde(default)]
    pub name: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
    /// Water.
    #[serde(default)]
    pub water: WaterSpec,
    /// Ship.
    pub ship: ShipSpec,
    /// Towed cable and array.
    pub cable: CableSpec,
    /// Integrator.
    #[serde(default)]
    pub integrator: IntegratorSpec,
    /// Simulation span.
    #[serde(default)]
    pub simulation: SimulationSpec,
    /// The truth target (needed by tracking commands).
    #[serde(default)]
    pub target: Option<TargetSpec>,
    /// The sensor (needed by tracking commands).
    #[serde(default)]
    pub sensor: Option<SensorSpec>,
    /// The tracker's settings.
    #[serde(default)]
    pub tracker: TrackerSpec,
    /// The manoeuvre planner's settings (optional; defaults when absent).
    #[serde(default)]
    pub planner: Option<PlannerSpec>,
    /// Where the file came from (for messages and relative paths); not part of the file.
    #[serde(skip)]
    pub source: Source,
}

/// Where a scenario came from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Source {
    /// Name used in error messages.
    pub name: String,
    /// Directory relative paths are resolved against.
    pub dir: Option<PathBuf>,
}

impl Scenario {
    /// The embedded default: the seed paper's engagement (`scenarios/paper.toml`).
    pub fn paper() -> Scenario {
        Scenario::from_toml_str(PAPER_TOML, PAPER_NAME).expect("embedded scenario is valid")
    }

    /// Reads and validates a scenario file.
    pub fn from_path(path: &Path) -> Result<Scenario> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, &e))?;
        let mut sc = Scenario::parse(&text, &path.display().to_string())?;
        sc.source.dir = path.parent().map(Path::to_path_buf);
        sc.validate()?;
        Ok(sc)
    }

    /// Parses and validates scenario text; `name` is used in error messages.
    pub fn from_toml_str(text: &str, name: &str) -> Result<Scenario> {
        let sc = Scenario::parse(text, name)?;
        sc.validate()?;
        Ok(sc)
    }

    fn parse(text: &str, name: &str) -> Result<Scenario> {
        let de = toml::Deserializer::parse(text)
            .map_err(|e| Error::invalid(name, "(syntax)", e.to_string().trim_end().to_string()))?;
        let mut sc: Scenario = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let field = if path == "." || path.is_empty() {
                "(top level)".to_string()
            } else {
                path
            };
            Error::invalid(name, field, e.into_inner().message().trim_end().to_string())
        })?;
        sc.source = Source {
            name: name.to_string(),
            dir: None,
        };
        Ok(sc)
    }

    fn err(&self, field: impl Into<String>, message: impl Into<String>) -> Error {
        Error::invalid(&self.source.name, field, message)
    }

    /// Validates every field (called by the loaders; call again after editing a scenario in
    /// code). Errors name the field and what is allowed.
    pub fn validate(&self) -> Result<()> {
        let w = &self.water;
        positive(self, "water.density_kg_m3", w.density_kg_m3, "kg/m^3")?;
        finite_nonneg(self, "water.current_speed_kn", w.current_speed_kn, "knots")?;
        finite(
            self,
            "water.current_toward_deg",
            w.current_toward_deg,
            "degrees",
        )?;

        let s = &self.ship;
        finite(self, "ship.x_m", s.x_m, "m")?;
        finite(self, "ship.y_m", s.y_m, "m")?;
        finite_nonneg(self, "ship.track_sigma_m", s.track_sigma_m, "m")?;
        if s.track_file.is_some() {
            if !s.legs.is_empty() {
                return Err(self.err(
                    "ship.legs",
                    "give either a recorded track (ship.track_file) or legs, not both",
                ));
            }
        } else {
            match s.speed_kn {
                None => {
                    return Err(
                        self.err("ship.speed_kn", "missing: the ship's speed in knots (> 0)")
                    );
                }
                Some(v) => positive(self, "ship.speed_kn", v, "knots")?,
            }
            match s.course_deg {
                None => {
                    return Err(self.err(
                        "ship.course_deg",
                        "missing: the initial course in nautical degrees",
                    ));
                }
                Some(c) => finite(self, "ship.course_deg", c, "degrees")?,
            }
            self.schedule()?;
        }

        let c = &self.cable;
        if !(1..=quadrature::MAX_POINTS).contains(&c.quadrature_points) {
            return Err(self.err(
                "cable.quadrature_points",
                format!(
                    "must be an integer in 1..={} (got {})",
                    quadrature::MAX_POINTS,
                    c.quadrature_points
                ),
            ));
        }
        if c.sections.is_empty() {
            return Err(self.err("cable.sections", "at least one section is required"));
        }
        for (i, sec) in c.sections.iter().enumerate() {
            let f = |k: &str| format!("cable.sections[{i}].{k}");
            positive(self, &f("length_m"), sec.length_m, "m")?;
            positive(self, &f("diameter_m"), sec.diameter_m, "m")?;
            positive(
                self,
                &f("mass_per_length_kg_m"),
                sec.mass_per_length_kg_m,
                "kg/m",
            )?;
            finite_nonneg(self, &f("cdn"), sec.cdn, "(dimensionless)")?;
            finite_nonneg(self, &f("cdt"), sec.cdt, "(dimensionless)")?;
            finite_nonneg(self, &f("ca"), sec.ca, "(dimensionless)")?;
            if sec.links == 0 || sec.links > 100_000 {
                return Err(self.err(
                    f("links"),
                    format!("must be an integer in 1..=100000 (got {})", sec.links),
                ));
            }
        }
        let arrays = c.sections.iter().filter(|s| s.array).count();
        if arrays != 1 {
            return Err(self.err(
                "cable.sections",
                format!("exactly one section must have array = true (found {arrays})"),
            ));
        }

        let g = &self.integrator;
        positive(self, "integrator.rel_tol", g.rel_tol, "")?;
        positive(self, "integrator.abs_tol", g.abs_tol, "")?;
        positive(self, "integrator.max_step_s", g.max_step_s, "s")?;
        positive(self, "integrator.dt_s", g.dt_s, "s")?;
        positive(
            self,
            "integrator.max_angular_rate_rad_s",
            g.max_angular_rate_rad_s,
            "rad/s",
        )?;

        let m = &self.simulation;
        positive(self, "simulation.duration_s", m.duration_s, "s")?;
        positive(self, "simulation.every_s", m.every_s, "s")?;
        self.validate_tracking()?;
        self.validate_planner()
    }

    fn validate_tracking(&self) -> Result<()> {
        if let Some(t) = &self.target {
            finite(self, "target.x_m", t.x_m, "m")?;
            finite(self, "target.y_m", t.y_m, "m")?;
            finite_nonneg(self, "target.speed_kn", t.speed_kn, "knots")?;
            finite(self, "target.course_deg", t.course_deg, "degrees")?;
            finite_nonneg(
                self,
                "target.process_noise_m2_s3",
                t.process_noise_m2_s3,
                "m^2/s^3",
            )?;
        }
        if let Some(s) = &self.sensor {
            positive(
                self,
                "sensor.bearing_sigma_deg",
                s.bearing_sigma_deg,
                "degrees",
            )?;
            if s.bearing_sigma_deg >= 90.0 {
                return Err(self.err(
                    "sensor.bearing_sigma_deg",
                    format!("must be below 90 degrees (got {})", s.bearing_sigma_deg),
                ));
            }
            positive(self, "sensor.interval_s", s.interval_s, "s")?;
            finite_nonneg(self, "sensor.start_s", s.start_s, "s")?;
            if !(2..=1_000_000).contains(&s.samples) {
                return Err(self.err(
                    "sensor.samples",
                    format!("must be an integer in 2..=1000000 (got {})", s.samples),
                ));
            }
        }
        let k = &self.tracker;
        positive(self, "tracker.prior_range_m", k.prior_range_m, "m")?;
        positive(
            self,
            "tracker.prior_range_sigma_m",
            k.prior_range_sigma_m,
            "m",
        )?;
        finite_nonneg(self, "tracker.prior_speed_kn", k.prior_speed_kn, "knots")?;
        positive(
            self,
            "tracker.prior_speed_sigma_kn",
            k.prior_speed_sigma_kn,
            "knots",
        )?;
        positive(
            self,
            "tracker.prior_course_sigma_deg",
            k.prior_course_sigma_deg,
            "degrees",
        )?;
        finite_nonneg(self, "tracker.prior_min_range_m", k.prior_min_range_m, "m")?;
        finite_nonneg(
            self,
            "tracker.prior_min_speed_kn",
            k.prior_min_speed_kn,
            "knots",
        )?;
        finite_nonneg(
            self,
            "tracker.process_noise_m2_s3",
            k.process_noise_m2_s3,
            "m^2/s^3",
        )?;
        positive(self, "tracker.track_loss_m", k.track_loss_m, "m")?;
        positive(self, "tracker.ukf.alpha", k.ukf.alpha, "")?;
        finite(self, "tracker.ukf.beta", k.ukf.beta, "")?;
        finite(self, "tracker.ukf.kappa", k.ukf.kappa, "")?;
        // The scaled transform needs n + lambda = alpha^2 (n + kappa) > 0 with n = 4.
        if k.ukf.alpha * k.ukf.alpha * (4.0 + k.ukf.kappa) <= 0.0 {
            return Err(self.err(
                "tracker.ukf.kappa",
                format!(
                    "must be > -4 so that alpha^2 (n + kappa) > 0 (got {})",
                    k.ukf.kappa
                ),
            ));
        }
        let c = &k.cable;
        for (name, v) in [
            ("cable_links", c.cable_links),
            ("array_links", c.array_links),
        ] {
            if let Some(v) = v {
                if v == 0 || v > 100_000 {
                    return Err(self.err(
                        format!("tracker.cable.{name}"),
                        format!("must be an integer in 1..=100000 (got {v})"),
                    ));
                }
            }
        }
        for (name, v) in [
            ("ca", c.ca),
            ("cdn_scale", c.cdn_scale),
            ("cdt_scale", c.cdt_scale),
            ("current_speed_kn", c.current_speed_kn),
        ] {
            if let Some(v) = v {
                finite_nonneg(self, &format!("tracker.cable.{name}"), v, "")?;
            }
        }
        if let Some(v) = c.current_toward_deg {
            finite(self, "tracker.cable.current_toward_deg", v, "degrees")?;
        }
        Ok(())
    }

    /// The legs as a closed-form schedule (when no recorded track is given).
    pub fn schedule(&self) -> Result<Schedule> {
        let s = &self.ship;
        let legs: Vec<Leg> = s.legs.iter().map(LegSpec::to_leg).collect();
        Schedule::new(
            Vector2::new(s.x_m, s.y_m),
            units::knots_to_mps(s.speed_kn.unwrap_or(f64::NAN)),
            s.course_deg.unwrap_or(f64::NAN),
            &legs,
        )
        .map_err(|FieldError { field, message }| self.err(format!("ship.{field}"), message))
    }

    /// The ship trajectory: the recorded track when `ship.track_file` is set, else the legs.
    pub fn trajectory(&self) -> Result<Box<dyn Trajectory>> {
        match &self.ship.track_file {
            Some(file) => {
                let path = match &self.source.dir {
                    Some(dir) if file.is_relative() => dir.join(file),
                    _ => file.clone(),
                };
                Ok(Box::new(NavTrack::from_csv_path(
                    &path,
                    self.ship.track_sigma_m,
                )?))
            }
            None => Ok(Box::new(self.schedule()?)),
        }
    }

    /// The uniform current as a velocity, m/s.
    pub fn current(&self) -> Vector2<f64> {
        units::velocity_from_nautical(
            units::knots_to_mps(self.water.current_speed_kn),
            self.water.current_toward_deg,
        )
    }

    /// The chain model of the `[cable]` table.
    pub fn chain_model(&self) -> ChainModel {
        chain_model_from(&self.cable, self.water.density_kg_m3, self.current())
    }

    /// The tracker's own cable model: the `[cable]` table with `[tracker.cable]`'s overrides.
    pub fn tracker_chain_model(&self) -> ChainModel {
        let o = &self.tracker.cable;
        let mut spec = self.cable.clone();
        if let Some(d) = o.drag {
            spec.drag = d;
        }
        for s in &mut spec.sections {
            if s.array {
                if let Some(n) = o.array_links {
                    s.links = n;
                }
            } else if let Some(n) = o.cable_links {
                s.links = n;
            }
            if let Some(ca) = o.ca {
                s.ca = ca;
            }
            s.cdn *= o.cdn_scale.unwrap_or(1.0);
            s.cdt *= o.cdt_scale.unwrap_or(1.0);
        }
        let current = units::velocity_from_nautical(
            units::knots_to_mps(o.current_speed_kn.unwrap_or(self.water.current_speed_kn)),
            o.current_toward_deg
                .unwrap_or(self.water.current_toward_deg),
        );
        chain_model_from(&spec, self.water.density_kg_m3, current)
    }

    /// The `[target]` table, or an error naming it when the scenario has none.
    pub fn target_spec(&self) -> Result<&TargetSpec> {
        self.target
            .as_ref()
            .ok_or_else(|| self.err("target", "missing: tracking needs a [target] table"))
    }

    /// The `[sensor]` table, or an error naming it when the scenario has none.
    pub fn sensor_spec(&self) -> Result<&SensorSpec> {
        self.sensor
            .as_ref()
            .ok_or_else(|| self.err("sensor", "missing: tracking needs a [sensor] table"))
    }

    /// Sample times of the sensor: `start + k interval`, k = 0 .. samples - 1.
    pub fn sample_times(&self) -> Result<Vec<f64>> {
        let s = self.sensor_spec()?;
        Ok((0..s.samples)
            .map(|k| s.start_s + k as f64 * s.interval_s)
            .collect())
    }

    /// The integrator settings of the `[integrator]` table.
    pub fn integrator_settings(&self) -> IntegratorSettings {
        let g = &self.integrator;
        IntegratorSettings {
            method: match g.method {
                MethodName::Adaptive => Method::Adaptive {
                    rel_tol: g.rel_tol,
                    abs_tol: g.abs_tol,
                    max_step: g.max_step_s,
                },
                MethodName::Dopri5 => Method::Dopri5 {
                    rel_tol: g.rel_tol,
                    abs_tol: g.abs_tol,
                    max_step: g.max_step_s,
                },
                MethodName::Implicit => Method::Implicit {
                    rel_tol: g.rel_tol,
                    abs_tol: g.abs_tol,
                    max_step: g.max_step_s,
                },
                MethodName::Rk4 => Method::Rk4 { dt: g.dt_s },
            },
            max_angular_rate: g.max_angular_rate_rad_s,
        }
    }

    /// Output times of `simulate`: 0, every, 2 every, ..., duration (the last always
    /// included).
    pub fn output_times(&self) -> Vec<f64> {
        let m = &self.simulation;
        regular_times(m.duration_s, m.every_s)
    }

    /// The scenario as TOML text (its resolved form, defaults filled in).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("scenario serialises")
    }
}

/// Times `0, every, 2 every, ...` up to and including `duration`.
pub fn regular_times(duration: f64, every: f64) -> Vec<f64> {
    let n = (duration / every + 1e-9).floor() as usize;
    let mut t: Vec<f64> = (0..=n).map(|i| i as f64 * every).collect();
    if t.last()
        .is_some_and(|&l| duration - l > 1e-9 * duration.max(1.0))
    {
        t.push(duration);
    }
    t
}

/// Builds a chain model from a `[cable]` table.
pub fn chain_model_from(c: &CableSpec, rho: f64, current: Vector2<f64>) -> ChainModel {
    let sections = c
        .sections
        .iter()
        .enumerate()
        .map(|(i, s)| SectionProps {
            name: s
                .name
                .clone()
                .unwrap_or_else(|| format!("section {}", i + 1)),
            length: s.length_m,
            diameter: s.diameter_m,
            mass_per_length: s.mass_per_length_kg_m,
            cdn: s.cdn,
            cdt: s.cdt,
            ca: s.ca,
            links: s.links,
            is_array: s.array,
        })
        .collect();
    ChainModel::new(sections, c.drag, c.quadrature_points, rho, current)
}

fn finite(sc: &Scenario, field: &str, v: f64, unit: &str) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(sc.err(field, format!("must be a finite number {unit} (got {v})")))
    }
}

fn finite_nonneg(sc: &Scenario, field: &str, v: f64, unit: &str) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(sc.err(
            field,
            format!("must be a finite number >= 0 {unit} (got {v})"),
        ))
    }
}

fn positive(sc: &Scenario, field: &str, v: f64, unit: &str) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(sc.err(
            field,
            format!("must be a finite number > 0 {unit} (got {v})"),
        ))
    }
}

// ---------------------------------------------------------------------------------------
// [planner]: the manoeuvre planner's settings (src/planner).

/// The manoeuvre planner (`[planner]`, optional; every key has a default). Times are
/// seconds from the scenario's t = 0, angles nautical degrees, distances metres.
///
/// The candidate manoeuvres are: turn to port or starboard by `k course_step_deg`
/// (k = 1, 2, ... up to `max_course_change_deg`), at one of `rate_levels` rates
/// `max_turn_rate_deg_per_min i / rate_levels` (i = 1 ..= rate_levels), starting
/// `0, start_step_s, 2 start_step_s, ...` seconds after `decision_time_s`, up to
/// `start_window_s`. Each is flown by the planning cable model (the tracker's,
/// `[tracker.cable]`, with `cable_links` and `array_links` links) from the decision time to
/// the last sample time.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerSpec {
    /// Decision time, s (default 720, the paper's turn start). The estimate handed to the
    /// planner must be at this time.
    #[serde(default = "default_decision_time")]
    pub decision_time_s: f64,
    /// Latest turn start after the decision time, s (>= 0; default 240).
    #[serde(default = "default_start_window")]
    pub start_window_s: f64,
    /// Step of the turn-start grid, s (> 0; default 60).
    #[serde(default = "default_start_step")]
    pub start_step_s: f64,
    /// The ship's largest turn rate, degrees per minute (> 0; default 30).
    #[serde(default = "default_max_turn_rate")]
    pub max_turn_rate_deg_per_min: f64,
    /// Number of turn rates in the grid, 1..=10 (default 2: half and full rate).
    #[serde(default = "default_rate_levels")]
    pub rate_levels: usize,
    /// Step of the course-change grid, degrees, in (0, 180] (default 20).
    #[serde(default = "default_course_step")]
    pub course_step_deg: f64,
    /// Largest course change, degrees, in [course_step_deg, 180] (default 180; larger
    /// changes reach the same courses turning the other way).
    #[serde(default = "default_max_course_change")]
    pub max_course_change_deg: f64,
    /// Minimum range from the ship to the estimated target at every check time, m (>= 0;
    /// default 500).
    #[serde(default = "default_keep_out")]
    pub keep_out_m: f64,
    /// Optional sea room: the vertices `[x_m, y_m]` of a convex polygon (either
    /// orientation, at least 3) the ship must stay in.
    #[serde(default)]
    pub sea_room_m: Option<Vec<[f64; 2]>>,
    /// Design criterion, "a" (A-optimal on the end-time position block, default) or "d"
    /// (D-optimal).
    #[serde(default)]
    pub criterion: crate::planner::Criterion,
    /// Number of range hypotheses the criterion is averaged over: 1, 3 (default) or 5.
    #[serde(default = "default_hypotheses")]
    pub hypotheses: usize,
    /// Use the worst hypothesis instead of the weighted mean (default false).
    #[serde(default)]
    pub worst_case: bool,
    /// Combine the hypotheses by the weighted geometric mean of the A-criterion instead of
    /// the arithmetic mean, so far-range hypotheses do not dominate (default false).
    #[serde(default)]
    pub geometric_mean: bool,
    /// Array bend at which a bearing's weight has fallen to 1/e, degrees (> 0; default 10).
    #[serde(default = "default_bend_spread0")]
    pub bend_spread0_deg: f64,
    /// Floor of the endfire factor sin^2(beta), in (0, 1] (default 0.05).
    #[serde(default = "default_endfire_floor")]
    pub endfire_floor: f64,
    /// Links of every cable section of the planning cable model, 1..=1000 (default 4).
    #[serde(default = "default_planner_cable_links")]
    pub cable_links: usize,
    /// Links of the array of the planning cable model, 2..=1000 (default 3).
    #[serde(default = "default_planner_array_links")]
    pub array_links: usize,
    /// A candidate replaces the scenario's own manoeuvre only when its predicted bound is
    /// lower by more than this fraction of the scenario manoeuvre's, in [0, 1) (default 0:
    /// always take the best candidate). The prediction rests on an estimate whose range is
    /// barely observed before the manoeuvre; a margin keeps noise in it from switching to a
    /// manoeuvre that is only predicted to be better.
    #[serde(default)]
    pub switch_margin: f64,
}

fn default_decision_time() -> f64 {
    720.0
}
fn default_start_window() -> f64 {
    240.0
}
fn default_start_step() -> f64 {
    60.0
}
fn default_max_turn_rate() -> f64 {
    30.0
}
fn default_rate_levels() -> usize {
    2
}
fn default_course_step() -> f64 {
    20.0
}
fn default_max_course_change() -> f64 {
    180.0
}
fn default_keep_out() -> f64 {
    500.0
}
fn default_hypotheses() -> usize {
    3
}
fn default_bend_spread0() -> f64 {
    10.0
}
fn default_endfire_floor() -> f64 {
    0.05
}
fn default_planner_cable_links() -> usize {
    4
}
fn default_planner_array_links() -> usize {
    3
}

impl Default for PlannerSpec {
    fn default() -> Self {
        PlannerSpec {
            decision_time_s: default_decision_time(),
            start_window_s: default_start_window(),
            start_step_s: default_start_step(),
            max_turn_rate_deg_per_min: default_max_turn_rate(),
            rate_levels: default_rate_levels(),
            course_step_deg: default_course_step(),
            max_course_change_deg: default_max_course_change(),
            keep_out_m: default_keep_out(),
            sea_room_m: None,
            criterion: crate::planner::Criterion::A,
            hypotheses: default_hypotheses(),
            worst_case: false,
            geometric_mean: false,
            bend_spread0_deg: default_bend_spread0(),
            endfire_floor: default_endfire_floor(),
            cable_links: default_planner_cable_links(),
            array_links: default_planner_array_links(),
            switch_margin: 0.0,
        }
    }
}

impl Scenario {
    /// The `[planner]` table, or its defaults when the scenario has none.
    pub fn planner_spec(&self) -> PlannerSpec {
        self.planner.clone().unwrap_or_default()
    }

    fn validate_planner(&self) -> Result<()> {
        let Some(p) = &self.planner else {
            return Ok(());
        };
        finite_nonneg(self, "planner.decision_time_s", p.decision_time_s, "s")?;
        finite_nonneg(self, "planner.start_window_s", p.start_window_s, "s")?;
        positive(self, "planner.start_step_s", p.start_step_s, "s")?;
        positive(
            self,
            "planner.max_turn_rate_deg_per_min",
            p.max_turn_rate_deg_per_min,
            "deg/min",
        )?;
        if !(1..=10).contains(&p.rate_levels) {
            return Err(self.err(
                "planner.rate_levels",
                format!("must be an integer in 1..=10 (got {})", p.rate_levels),
            ));
        }
        positive(
            self,
            "planner.course_step_deg",
            p.course_step_deg,
            "degrees",
        )?;
        if p.course_step_deg > 180.0 {
            return Err(self.err(
                "planner.course_step_deg",
                format!("must be at most 180 degrees (got {})", p.course_step_deg),
            ));
        }
        if !(p.max_course_change_deg.is_finite()
            && p.max_course_change_deg >= p.course_step_deg
            && p.max_course_change_deg <= 180.0)
        {
            return Err(self.err(
                "planner.max_course_change_deg",
                format!(
                    "must be in [course_step_deg = {}, 180] degrees (got {})",
                    p.course_step_deg, p.max_course_change_deg
                ),
            ));
        }
        finite_nonneg(self, "planner.keep_out_m", p.keep_out_m, "m")?;
        if let Some(v) = &p.sea_room_m {
            let pts: Vec<Vector2<f64>> = v.iter().map(|a| Vector2::new(a[0], a[1])).collect();
            crate::planner::SeaRoom::new(&pts)
                .map_err(|msg| self.err("planner.sea_room_m", msg))?;
        }
        if ![1, 3, 5].contains(&p.hypotheses) {
            return Err(self.err(
                "planner.hypotheses",
                format!("must be 1, 3 or 5 (got {})", p.hypotheses),
            ));
        }
        positive(
            self,
            "planner.bend_spread0_deg",
            p.bend_spread0_deg,
            "degrees",
        )?;
        if !(p.switch_margin.is_finite() && (0.0..1.0).contains(&p.switch_margin)) {
            return Err(self.err(
                "planner.switch_margin",
                format!("must be in [0, 1) (got {})", p.switch_margin),
            ));
        }
        if !(p.endfire_floor.is_finite() && p.endfire_floor > 0.0 && p.endfire_floor <= 1.0) {
            return Err(self.err(
                "planner.endfire_floor",
                format!("must be in (0, 1] (got {})", p.endfire_floor),
            ));
        }
        if !(1..=1000).contains(&p.cable_links) {
            return Err(self.err(
                "planner.cable_links",
                format!("must be an integer in 1..=1000 (got {})", p.cable_links),
            ));
        }
        if !(2..=1000).contains(&p.array_links) {
            return Err(self.err(
                "planner.array_links",
                format!(
                    "must be an integer in 2..=1000 (got {}): a one-link array cannot \
                     show its bend",
                    p.array_links
                ),
            ));
        }
        Ok(())
    }
}
