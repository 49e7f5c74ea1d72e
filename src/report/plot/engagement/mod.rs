//! The engagement picture: the ship's track with the towed cable and array drawn every few
//! minutes (as in the seed paper's figure of the towed body), the array CG path, the
//! target's track, optionally a run's estimates with 2-sigma ellipses, a second panel
//! enlarged on the manoeuvre, and for a 3-D cable a side view below (depth against
//! along-track distance, the cable at the same instants).
//!
//! This module holds the picture's data and its validation; the side computations that
//! fill it from a scenario or a run are in `compute`, drawing the panels and the legend in
//! `draw`, the side view in `side`.

mod compute;
mod draw;
mod ghost;
mod side;

pub use self::compute::{RunEstimates, run_estimates};

use nalgebra::{Matrix2, Vector2};

use super::geom::covariance_ellipse;
use crate::error::{Error, Result};

/// Source name used in validation errors.
const SOURCE: &str = "engagement picture";

/// A path with a time at every vertex (positions in metres, x east, y north).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Track {
    /// Times, s (one per position, increasing).
    pub t_s: Vec<f64>,
    /// Positions, m.
    pub pos: Vec<Vector2<f64>>,
}

impl Track {
    /// The positions whose time lies in `w` (boundaries included).
    fn within(&self, w: &TimeWindow) -> impl Iterator<Item = &Vector2<f64>> {
        self.t_s
            .iter()
            .zip(&self.pos)
            .filter(move |(t, _)| w.contains(**t))
            .map(|(_, p)| p)
    }

    /// The position at `t`, linearly interpolated; `None` outside the track's times.
    fn at(&self, t: f64) -> Option<Vector2<f64>> {
        let i = self.t_s.partition_point(|&s| s < t);
        if i < self.t_s.len() && (self.t_s[i] - t).abs() <= 1e-9 * t.abs().max(1.0) {
            return Some(self.pos[i]);
        }
        if i == 0 || i >= self.t_s.len() {
            return None;
        }
        let (t0, t1) = (self.t_s[i - 1], self.t_s[i]);
        let a = (t - t0) / (t1 - t0);
        Some(self.pos[i - 1] * (1.0 - a) + self.pos[i] * a)
    }

    fn validate(&self, field: &str) -> Result<()> {
        if self.t_s.len() != self.pos.len() {
            return Err(Error::invalid(
                SOURCE,
                field,
                format!(
                    "{} times but {} positions: give one time per position",
                    self.t_s.len(),
                    self.pos.len()
                ),
            ));
        }
        if let Some(i) = self
            .pos
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(Error::invalid(
                SOURCE,
                format!("{field}.pos[{i}]"),
                "positions must be finite",
            ));
        }
        if let Some(i) = self.t_s.iter().position(|t| !t.is_finite()) {
            return Err(Error::invalid(
                SOURCE,
                format!("{field}.t_s[{i}]"),
                "times must be finite",
            ));
        }
        for i in 1..self.t_s.len() {
            if self.t_s[i] <= self.t_s[i - 1] {
                return Err(Error::invalid(
                    SOURCE,
                    format!("{field}.t_s[{i}]"),
                    format!(
                        "times must increase strictly ({} follows {})",
                        self.t_s[i],
                        self.t_s[i - 1]
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The towed system at one instant: every node from the tow point (node 0) to the tail.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Time, s.
    pub t_s: f64,
    /// Node positions, m, from the tow point aft.
    pub nodes: Vec<Vector2<f64>>,
    /// First and last node of the array section (inclusive): `nodes[first..=last]` is drawn
    /// as the array, the rest as cable.
    pub array_nodes: (usize, usize),
    /// The side view: every node's (along-track distance, depth below the surface), m; the
    /// along-track distance is the ship's distance run at this time less the node's
    /// horizontal distance behind the tow point along the cable. Empty for a planar model
    /// (no side view is drawn unless some snapshot has a depth).
    pub side: Vec<Vector2<f64>>,
}

/// The cable parts (tow point to array head, array tail to the tail) and the array part of
/// one polyline of a snapshot's nodes, split at `array_nodes` (see [`Snapshot`]).
fn split_parts<T>(pts: &[T], (a, b): (usize, usize)) -> (Vec<&[T]>, &[T]) {
    let mut parts = Vec::new();
    if a > 0 {
        parts.push(&pts[..=a]);
    }
    if b + 1 < pts.len() {
        parts.push(&pts[b..]);
    }
    (parts, &pts[a..=b])
}

impl Snapshot {
    fn cable_parts(&self) -> Vec<&[Vector2<f64>]> {
        split_parts(&self.nodes, self.array_nodes).0
    }

    fn array_part(&self) -> &[Vector2<f64>] {
        split_parts(&self.nodes, self.array_nodes).1
    }

    /// The side view's cable parts and array part, as [`Snapshot::cable_parts`] and
    /// [`Snapshot::array_part`] (empty when there is no side view).
    fn side_parts(&self) -> (Vec<&[Vector2<f64>]>, &[Vector2<f64>]) {
        if self.side.len() != self.nodes.len() {
            return (Vec::new(), &[]);
        }
        split_parts(&self.side, self.array_nodes)
    }
}

/// One position estimate with its covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Time, s.
    pub t_s: f64,
    /// Estimated target position, m.
    pub pos: Vector2<f64>,
    /// Position covariance (x, y), m^2: symmetric positive semi-definite.
    pub cov: Matrix2<f64>,
}

/// A run's estimates by one filter told one sensor-position model.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimateSeries {
    /// Filter name (`ekf`, `ukf`, ...): sets the line style.
    pub filter: String,
    /// Sensor-position model (`ship`, `wake`, `cable`, ...): sets the hue.
    pub sensor: String,
    /// The estimates, in time order.
    pub estimates: Vec<Estimate>,
    /// Draw the 2-sigma ellipse of every `ellipse_every`-th estimate (1: all), the last one
    /// always.
    pub ellipse_every: usize,
}

/// The mirror (wrong-side) hypothesis of a line-array tracker in one run: the track of the
/// hypothesis started on the side the target is *not* on, drawn dashed and faded beside
/// that tracker's estimates (the "ghost" a line array cannot tell from the target until
/// the array turns).
#[derive(Debug, Clone, PartialEq)]
pub struct GhostSeries {
    /// Filter name (as its [`EstimateSeries`]).
    pub filter: String,
    /// Array-pose model name: sets the hue, as for the estimates.
    pub sensor: String,
    /// The hypothesis's estimated positions, m, in time order.
    pub pos: Vec<Vector2<f64>>,
}

/// A time interval, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeWindow {
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
}

impl TimeWindow {
    fn contains(&self, t: f64) -> bool {
        (self.start_s - 1e-9..=self.end_s + 1e-9).contains(&t)
    }
}

/// Everything the engagement picture shows. Positions are metres, x east, y north.
///
/// The overview panel covers every track, snapshot and estimate position; the 2-sigma
/// ellipses do not widen it (a prior's ellipse kilometres across would shrink everything
/// else) and are clipped at its edge. The zoom panel covers the ship, the CG paths and the
/// arrays during [`Engagement::zoom`], and shows no estimates.
#[derive(Debug, Clone, PartialEq)]
pub struct Engagement {
    /// The picture's title.
    pub title: String,
    /// The ship's (tow point's) track.
    pub ship: Track,
    /// The cable and array at a few instants.
    pub snapshots: Vec<Snapshot>,
    /// The array CG path of the cable model.
    pub array_cg: Track,
    /// The array CG path of the wake-following model, when wanted.
    pub wake_cg: Option<Track>,
    /// The target's track.
    pub target: Option<Track>,
    /// The legend's words for the target track.
    pub target_label: String,
    /// Estimates to draw with their 2-sigma ellipses (none, one run, or several).
    pub estimates: Vec<EstimateSeries>,
    /// Mirror-hypothesis tracks of line-array trackers (empty for bearings).
    pub ghosts: Vec<GhostSeries>,
    /// The time window of the enlarged second panel (the manoeuvre); `None`: one panel.
    pub zoom: Option<TimeWindow>,
}

/// Choices of [`Engagement::from_scenario`].
#[derive(Debug, Clone, PartialEq)]
pub struct EngagementOptions {
    /// Interval between drawn cable-and-array snapshots, s (default 120).
    pub snapshot_every_s: f64,
    /// Interval of the paths' samples, s (default: the scenario's `simulation.every_s`).
    pub sample_every_s: Option<f64>,
    /// The zoom panel runs from the first manoeuvre instant to this long after the last, s
    /// (default 480: the array is still swinging well after the ship has steadied).
    pub zoom_after_s: f64,
    /// Also draw the wake-following model's array CG path (default true).
    pub wake_cg: bool,
}

impl Default for EngagementOptions {
    fn default() -> Self {
        EngagementOptions {
            snapshot_every_s: 120.0,
            sample_every_s: None,
            zoom_after_s: 480.0,
            wake_cg: true,
        }
    }
}

impl EngagementOptions {
    fn validate(&self) -> Result<()> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.snapshot_every_s) {
            return Err(Error::invalid(
                "command line",
                "snapshot_every_s",
                format!(
                    "must be a finite number > 0 s (got {})",
                    self.snapshot_every_s
                ),
            ));
        }
        if let Some(e) = self.sample_every_s {
            if !pos(e) {
                return Err(Error::invalid(
                    "command line",
                    "sample_every_s",
                    format!("must be a finite number > 0 s (got {e})"),
                ));
            }
        }
        if !(self.zoom_after_s.is_finite() && self.zoom_after_s >= 0.0) {
            return Err(Error::invalid(
                "command line",
                "zoom_after_s",
                format!("must be a finite number >= 0 s (got {})", self.zoom_after_s),
            ));
        }
        Ok(())
    }
}

impl Engagement {
    /// Checks that every field can be drawn; errors name the field.
    pub fn validate(&self) -> Result<()> {
        if self.ship.pos.is_empty() {
            return Err(Error::invalid(SOURCE, "ship", "the ship track is empty"));
        }
        self.ship.validate("ship")?;
        self.array_cg.validate("array_cg")?;
        if let Some(w) = &self.wake_cg {
            w.validate("wake_cg")?;
        }
        if let Some(t) = &self.target {
            t.validate("target")?;
        }
        for (i, s) in self.snapshots.iter().enumerate() {
            let (a, b) = s.array_nodes;
            if s.nodes.len() < 2 || a >= b || b >= s.nodes.len() {
                return Err(Error::invalid(
                    SOURCE,
                    format!("snapshots[{i}].array_nodes"),
                    format!(
                        "needs first < last < number of nodes ({}); got ({a}, {b})",
                        s.nodes.len()
                    ),
                ));
            }
            if !s.side.is_empty() && s.side.len() != s.nodes.len() {
                return Err(Error::invalid(
                    SOURCE,
                    format!("snapshots[{i}].side"),
                    format!(
                        "needs one point per node ({}) or none; got {}",
                        s.nodes.len(),
                        s.side.len()
                    ),
                ));
            }
            if !s.t_s.is_finite()
                || s.nodes
                    .iter()
                    .chain(&s.side)
                    .any(|p| !(p.x.is_finite() && p.y.is_finite()))
            {
                return Err(Error::invalid(
                    SOURCE,
                    format!("snapshots[{i}]"),
                    "time and node positions must be finite",
                ));
            }
        }
        for (i, e) in self.estimates.iter().enumerate() {
            if e.ellipse_every == 0 {
                return Err(Error::invalid(
                    SOURCE,
                    format!("estimates[{i}].ellipse_every"),
                    "must be at least 1",
                ));
            }
            for (k, est) in e.estimates.iter().enumerate() {
                covariance_ellipse(est.pos, &est.cov, 2.0, 8).map_err(|m| {
                    Error::invalid(SOURCE, format!("estimates[{i}].estimates[{k}]"), m)
                })?;
            }
        }
        for (i, g) in self.ghosts.iter().enumerate() {
            if let Some(k) = g
                .pos
                .iter()
                .position(|p| !(p.x.is_finite() && p.y.is_finite()))
            {
                return Err(Error::invalid(
                    SOURCE,
                    format!("ghosts[{i}].pos[{k}]"),
                    "positions must be finite",
                ));
            }
        }
        if let Some(w) = &self.zoom {
            if !(w.start_s.is_finite() && w.end_s.is_finite() && w.end_s > w.start_s) {
                return Err(Error::invalid(
                    SOURCE,
                    "zoom",
                    format!(
                        "needs finite start < end (got {} .. {} s)",
                        w.start_s, w.end_s
                    ),
                ));
            }
        }
        Ok(())
    }
}
