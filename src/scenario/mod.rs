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
//! gravity_m_s2 = 9.80665        # 3-D only; default 9.80665; 0 gives the planar model
//!
//! [ship]
//! x_m = 0.0                     # start position at t = 0; default 0
//! y_m = 0.0
//! speed_kn = 5.0                # required unless track_file is given
//! course_deg = 140.0            # required unless track_file is given
//! # track_file = "nav.csv"      # optional recorded track (t_s,x_m,y_m), relative to this file
//! # track_sigma_m = 0.0         # standard deviation of the recorded fixes; 0 interpolates
//! # beyond_track = "refuse"     # times outside the recorded track: "refuse" (default) |
//!                               # "extend" (straight lines, with a warning on stderr)
//! tow_depth_m = 5.0             # 3-D only: tow point depth below the surface; default 5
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
//! dimensions = 3                # 3 (default: weight, buoyancy, depth) | 2 (planar)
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
//! method = "implicit"           # "adaptive" (RK4 with embedded 3rd-order error control,
//!                               # the planar default) | "implicit" (Rosenbrock-W ROS2, the
//!                               # 3-D default) | "dopri5" (Dormand-Prince 5(4)) | "rk4"
//! rel_tol = 1e-5                # relative tolerance; default 1e-6 planar, 1e-5 3-D
//! abs_tol = 1e-5                # absolute tolerance, rad and rad/s; same defaults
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
//!
//! [truth_spread]                # optional: each run's truth drawn about the nominal one
//! current_speed_kn = [0.0, 0.5] # added current's speed, uniform [min, max]; default [0, 0]
//! current_toward_deg = [0.0, 360.0]  # its direction, uniform; default [0, 360]
//! cdn_log_sd = 0.2              # sd of ln(factor) on each section's cdn; default 0
//! cdt_log_sd = 0.3              # the same on cdt; default 0
//! nav_fix_sd_m = 3.0            # white noise of the navigation fixes, per axis; default 0
//! nav_bias_sd_m = 2.0           # their Gauss-Markov bias, per axis; default 0
//! nav_bias_time_s = 600.0       # its correlation time (> 0); default 600
//! nav_fix_interval_s = 1.0      # fix interval (> 0); default 1
//! spin_up_s = 0.0               # the per-run truth cable starts this long earlier; default 0
//! ```
//!
//! # Layout
//! One file per table, each holding that table's schema, its defaults and its validation:
//! [`water`], [`ship`] (with the legs), [`cable`], [`integrator`], [`simulation`],
//! [`target`], [`sensor`], [`tracker`], [`planner`] and [`spread`] (`[truth_spread]`); this file holds the [`Scenario`]
//! itself, loading, the embedded default ([`PAPER_TOML`]) and the shared validation helpers
//! (every message names the field by its dotted path). A table whose keys are all optional
//! takes its defaults from its `Default` impl (serde's container default), so each default
//! is written once.
//!
//! The scenario is plain data at the bottom of the import graph: it imports only from the
//! ground floor (`error`, `units`, `quadrature`). The plain-data types the schema needs live
//! here and their consumers re-export them ([`DragLaw`] as `cable::DragLaw`,
//! [`TurnDirection`], [`Leg`] and [`FieldError`] as `ship::...`, [`Criterion`] as
//! `planner::Criterion`). Validation that the consumers share is data-level and lives here
//! too: [`resolve_legs`] (the course changes of a leg list, which the ship's schedule is
//! built from) and [`convex_polygon_orientation`] (the sea-room polygon, which the planner's
//! `SeaRoom` is built from), so a bad file fails when it is loaded, with the same message
//! the consumer would give.
//!
//! The builders that turn tables into runtime objects live with the runtime types, as
//! inherent `impl Scenario` blocks in the consumer modules (Rust allows an inherent impl
//! anywhere in the crate), so they are still called as methods of the scenario:
//! `Scenario::schedule` and `Scenario::trajectory` in `ship`, `Scenario::chain_model`,
//! `Scenario::tracker_chain_model` and `Scenario::integrator_settings` in `cable` (with the
//! free function `cable::chain_model_from`).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

pub mod cable;
pub mod integrator;
pub mod limits;
pub mod overrides;
pub mod planner;
pub mod sensor;
pub mod ship;
pub mod simulation;
pub mod spread;
pub mod target;
pub mod tracker;
pub mod trackers;
pub mod water;

/// The largest start coordinate of the ship or the target, m (a quarter of the way to the
/// Moon, as for recorded positions): `ship.x_m = 1e308` put infinities in `simulate`'s
/// output (found by the fuzz harness, issue 16).
pub const MAX_POSITION_M: f64 = 1e8;

pub use cable::{CableSpec, DragLaw, MAX_CA, MAX_CDN, MAX_CDT, MAX_TOWED_LENGTH_M, SectionSpec};
pub use integrator::{IntegratorSpec, MethodName};
pub use overrides::Overrides;
pub use planner::{Criterion, PlannerSpec, convex_polygon_orientation};
pub use sensor::{ConeNoiseLaw, LineArraySettings, MeasurementKind, SensorMount, SensorSpec};
pub use ship::{BeyondTrack, Leg, LegSpec, ResolvedLeg, ShipSpec, TurnDirection, resolve_legs};
pub use simulation::{RegularTimes, SimulationSpec, regular_times, try_regular_times};
pub use spread::TruthSpreadSpec;
pub use target::TargetSpec;
pub use tracker::{PriorMeans, SigmaPointsSpec, TrackerCableSpec, TrackerSpec, UkfSpec};
pub use trackers::{BankSpec, GsCkfSpec, MapSpec, MpEkfSpec, PfSpec};
pub use water::WaterSpec;

/// The seed paper's scenario, embedded in the binary as the default.
pub const PAPER_TOML: &str = include_str!("../../scenarios/paper.toml");

/// Name used in messages for the embedded default scenario.
pub const PAPER_NAME: &str = "<embedded scenarios/paper.toml>";

/// The literature's bearing-only benchmark with a hull-mounted sensor
/// (`scenarios/hull-benchmark.toml`, docs/tracking.md, *The benchmark engagement*), embedded.
pub const HULL_BENCHMARK_TOML: &str = include_str!("../../scenarios/hull-benchmark.toml");

/// Name used in messages for the embedded hull benchmark.
pub const HULL_BENCHMARK_NAME: &str = "<embedded scenarios/hull-benchmark.toml>";

/// A field-level validation failure: the field path (relative to the object validated) and
/// what is wrong. Scenario loading turns it into [`Error::Invalid`] with the file name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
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
    /// Ship (optional at load time: [`ShipSpec::is_absent`]; the commands that need it say
    /// so).
    #[serde(default)]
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
    /// The spread of the per-run truth (optional; absent or all zero: every run has the
    /// nominal truth). Not written when every spread is zero.
    #[serde(default, skip_serializing_if = "TruthSpreadSpec::skip")]
    pub truth_spread: Option<TruthSpreadSpec>,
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

    /// The embedded hull-mounted benchmark (`scenarios/hull-benchmark.toml`): the paper's
    /// engagement with the sensor at the ship.
    pub fn hull_benchmark() -> Scenario {
        Scenario::from_toml_str(HULL_BENCHMARK_TOML, HULL_BENCHMARK_NAME)
            .expect("embedded scenario is valid")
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

    /// An [`Error::Invalid`] naming this scenario's source and the dotted `field`.
    fn err(&self, field: impl Into<String>, message: impl Into<String>) -> Error {
        Error::invalid(&self.source.name, field, message)
    }

    /// A [`FieldError`] of the table `table` (its field relative to the table) as an
    /// [`Error::Invalid`] naming this scenario and the field `table.field`.
    pub(crate) fn field_err(&self, table: &str, e: FieldError) -> Error {
        self.table(table).field_err(e)
    }

    fn table<'a>(&'a self, name: &'a str) -> Table<'a> {
        Table { sc: self, name }
    }

    /// Validates every field (called by the loaders; call again after editing a scenario in
    /// code). Errors name the field and what is allowed.
    pub fn validate(&self) -> Result<()> {
        self.water.validate(&self.table("water"))?;
        self.ship.validate(&self.table("ship"))?;
        self.cable.validate(&self.table("cable"))?;
        self.integrator.validate(&self.table("integrator"))?;
        self.simulation.validate(&self.table("simulation"))?;
        if let Some(target) = &self.target {
            target.validate(&self.table("target"))?;
        }
        if let Some(sensor) = &self.sensor {
            sensor.validate(&self.table("sensor"))?;
        }
        self.tracker.validate(&self.table("tracker"))?;
        self.check_tracker_drag()?;
        if let Some(spread) = &self.truth_spread {
            spread.validate(&self.table("truth_spread"))?;
        }
        self.validate_dimensions()?;
        match &self.planner {
            Some(planner) => planner.validate(&self.table("planner")),
            None => Ok(()),
        }
    }

    /// The 3-D-only keys (`[ship] tow_depth_m`, `[water] gravity_m_s2`) are refused when
    /// neither the truth nor the tracker's cable model is 3-D: they would be silently
    /// ignored.
    fn validate_dimensions(&self) -> Result<()> {
        if self.cable.dimensions == 3 || self.tracker_dimensions() == 3 {
            return Ok(());
        }
        let keys = [
            ("ship.tow_depth_m", self.ship.tow_depth_m.is_some()),
            ("water.gravity_m_s2", self.water.gravity_m_s2.is_some()),
        ];
        match keys.iter().find(|(_, given)| *given) {
            Some((field, _)) => Err(self.err(
                *field,
                "is a key of the 3-D cable model, but the cable is planar (cable.dimensions = \
                 2, and so is the tracker's): remove it, or set dimensions = 3",
            )),
            None => Ok(()),
        }
    }

    /// The scenario as TOML text (its resolved form, defaults filled in).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("scenario serialises")
    }
}

/// One table of a scenario being validated: its checks name the field as `table.field`
/// (`field` may itself be a path, `sections[1].length_m`) and say what is allowed.
struct Table<'a> {
    sc: &'a Scenario,
    name: &'a str,
}

impl Table<'_> {
    fn err(&self, field: &str, message: impl Into<String>) -> Error {
        self.sc.err(format!("{}.{field}", self.name), message)
    }

    fn field_err(&self, e: FieldError) -> Error {
        self.err(&e.field, e.message)
    }

    /// `v` must be finite; the message names `unit`.
    fn finite(&self, field: &str, v: f64, unit: &str) -> Result<()> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(self.err(field, format!("must be a finite number {unit} (got {v})")))
        }
    }

    /// `v` must be finite and `>= 0`.
    fn finite_nonneg(&self, field: &str, v: f64, unit: &str) -> Result<()> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            let message = format!("must be a finite number >= 0 {unit} (got {v})");
            Err(self.err(field, message))
        }
    }

    /// `v` must be finite and `> 0`.
    fn positive(&self, field: &str, v: f64, unit: &str) -> Result<()> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            let message = format!("must be a finite number > 0 {unit} (got {v})");
            Err(self.err(field, message))
        }
    }
}
