//! The engagement picture: the ship's track with the towed cable and array drawn every few
//! minutes (as in the seed paper's figure of the towed body), the array CG path, the
//! target's track, optionally a run's estimates with 2-sigma ellipses, and a second panel
//! enlarged on the manoeuvre.

use nalgebra::{Matrix2, Vector2};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::geom::{Rect, clip_polyline, covariance_ellipse, fit_equal_scale, tick_label};
use super::style::{self, pair_class};
use super::svg::{SvgDoc, Tag, TaggedSvg};
use super::{
    Area, LABEL_PX, LegendEntry, PANEL_TITLE_PX, Swatch, bold, draw_centered, draw_legend,
    draw_page, font, legend_entry_width,
};
use crate::cable::{self, TowModel};
use crate::error::{Error, Result};
use crate::scenario::{Scenario, regular_times};
use crate::ship::{ShipState, Trajectory};
use crate::units;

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
}

impl Snapshot {
    fn cable_parts(&self) -> Vec<&[Vector2<f64>]> {
        let (a, b) = self.array_nodes;
        let mut parts = Vec::new();
        if a > 0 {
            parts.push(&self.nodes[..=a]);
        }
        if b + 1 < self.nodes.len() {
            parts.push(&self.nodes[b..]);
        }
        parts
    }

    fn array_part(&self) -> &[Vector2<f64>] {
        &self.nodes[self.array_nodes.0..=self.array_nodes.1]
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

/// Turn rates below this are not a manoeuvre: 0.5 deg/min, rad/s.
const MANOEUVRE_RATE: f64 = 0.5 / 60.0 * std::f64::consts::PI / 180.0;

/// The manoeuvre window: from the first to the last kink of the trajectory (a scheduled
/// turn's start and end) or, for a smooth recorded track, the first and last sample turning
/// faster than 0.5 deg/min; extended by `after` s and clipped to the samples' span.
fn manoeuvre_window(traj: &dyn Trajectory, states: &[ShipState], after: f64) -> Option<TimeWindow> {
    let (first, last) = (states.first()?.t, states.last()?.t);
    let bp = traj.breakpoints();
    let (a, b) = if let (Some(a), Some(b)) = (bp.first(), bp.last()) {
        (*a, *b)
    } else {
        let turning: Vec<f64> = states
            .iter()
            .filter(|s| {
                let v2 = s.vel.norm_squared();
                v2 > 0.0 && ((s.vel.x * s.acc.y - s.vel.y * s.acc.x) / v2).abs() > MANOEUVRE_RATE
            })
            .map(|s| s.t)
            .collect();
        (*turning.first()?, *turning.last()?)
    };
    if a >= last || b + after <= first {
        return None;
    }
    let w = TimeWindow {
        start_s: a.max(first),
        end_s: (b + after).min(last),
    };
    (w.end_s > w.start_s).then_some(w)
}

impl Engagement {
    /// The engagement of a scenario: the ship's trajectory, the cable model's nodes and array
    /// CG (by [`cable::array_track`] with the scenario's integrator), the wake-following CG,
    /// the target's nominal straight-line track from `[target]` (when the scenario has one),
    /// and the manoeuvre window, over `[0, simulation.duration_s]`. No estimates: add them
    /// to [`Engagement::estimates`].
    pub fn from_scenario(sc: &Scenario, opts: &EngagementOptions) -> Result<Engagement> {
        opts.validate()?;
        let model = sc.chain_model();
        let ship = sc.trajectory()?;
        let duration = sc.simulation.duration_s;
        let every = opts
            .sample_every_s
            .unwrap_or(sc.simulation.every_s)
            .min(opts.snapshot_every_s);
        let snap_times = regular_times(duration, opts.snapshot_every_s);
        let mut times = regular_times(duration, every);
        times.extend_from_slice(&snap_times);
        times.sort_by(f64::total_cmp);
        times.dedup_by(|a, b| (*a - *b).abs() <= 1e-6);
        let settings = sc.integrator_settings();
        let track = cable::array_track(&model, ship.as_ref(), &times, TowModel::Cable, &settings)?;
        let arr = model.array_links();
        let snapshots = snap_times
            .iter()
            .filter_map(|&ts| {
                let i = times.iter().position(|&t| (t - ts).abs() <= 1e-6)?;
                Some(Snapshot {
                    t_s: times[i],
                    nodes: track.nodes[i].clone(),
                    array_nodes: (arr.start, arr.end),
                })
            })
            .collect();
        let wake_cg = if opts.wake_cg {
            let w = cable::array_track(&model, ship.as_ref(), &times, TowModel::Wake, &settings)?;
            Some(Track {
                t_s: times.clone(),
                pos: w.poses.iter().map(|p| p.cg).collect(),
            })
        } else {
            None
        };
        let target = sc.target.as_ref().map(|t| {
            let p0 = Vector2::new(t.x_m, t.y_m);
            let v = units::velocity_from_nautical(units::knots_to_mps(t.speed_kn), t.course_deg);
            Track {
                t_s: times.clone(),
                pos: times.iter().map(|&s| p0 + v * s).collect(),
            }
        });
        let name = sc.name.clone().unwrap_or_else(|| sc.source.name.clone());
        Ok(Engagement {
            title: format!("Engagement '{name}': ship, towed cable and array, target"),
            ship: Track {
                t_s: times.clone(),
                pos: track.ship.iter().map(|s| s.pos).collect(),
            },
            snapshots,
            array_cg: Track {
                t_s: times.clone(),
                pos: track.poses.iter().map(|p| p.cg).collect(),
            },
            wake_cg,
            target,
            target_label: "target track (nominal, constant velocity)".to_string(),
            estimates: Vec::new(),
            zoom: manoeuvre_window(ship.as_ref(), &track.ship, opts.zoom_after_s),
        })
    }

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
            if !s.t_s.is_finite()
                || s.nodes
                    .iter()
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

    /// Everything's extent, m.
    fn overview_extent(&self) -> Rect {
        let mut r = Rect::empty();
        r.add_all(&self.ship.pos);
        r.add_all(&self.array_cg.pos);
        for s in &self.snapshots {
            r.add_all(&s.nodes);
        }
        if let Some(w) = &self.wake_cg {
            r.add_all(&w.pos);
        }
        if let Some(t) = &self.target {
            r.add_all(&t.pos);
        }
        for e in &self.estimates {
            r.add_all(e.estimates.iter().map(|x| &x.pos));
        }
        r
    }

    /// The extent of what happens in the zoom window, m: ship, CG paths and the arrays.
    fn zoom_extent(&self, w: &TimeWindow) -> Rect {
        let mut r = Rect::empty();
        r.add_all(self.ship.within(w));
        r.add_all(self.array_cg.within(w));
        if let Some(t) = &self.wake_cg {
            r.add_all(t.within(w));
        }
        for s in self.snapshots.iter().filter(|s| w.contains(s.t_s)) {
            r.add_all(s.array_part());
        }
        r
    }

    /// The snapshot interval in words ("every 2 min"), or the count when irregular.
    fn snapshot_words(&self) -> String {
        let t: Vec<f64> = self.snapshots.iter().map(|s| s.t_s).collect();
        if t.len() >= 2 {
            let d = t[1] - t[0];
            if d > 0.0 && t.windows(2).all(|w| ((w[1] - w[0]) - d).abs() <= 1e-6 * d) {
                return if d >= 60.0 {
                    format!("every {} min", tick_label(d / 60.0))
                } else {
                    format!("every {} s", tick_label(d))
                };
            }
        }
        format!("at {} instants", t.len())
    }

    fn legend(&self) -> Vec<LegendEntry> {
        let mut v = vec![LegendEntry {
            swatch: Swatch::Line {
                color: style::SHIP_BLUE.to_rgba(),
                width: 2,
                dash: None,
            },
            label: "ship track (tow point)".to_string(),
            class: "ship-track".to_string(),
        }];
        if !self.snapshots.is_empty() {
            v.push(LegendEntry {
                swatch: Swatch::CableArray {
                    cable: style::CABLE_GREY,
                    array: ARRAY_TINT,
                },
                label: format!("tow cable and array, {}", self.snapshot_words()),
                class: "snapshot".to_string(),
            });
        }
        if !self.array_cg.pos.is_empty() {
            v.push(LegendEntry {
                swatch: Swatch::Line {
                    color: style::CABLE_GREEN.to_rgba(),
                    width: 2,
                    dash: None,
                },
                label: "array CG, cable model".to_string(),
                class: "cg-path".to_string(),
            });
        }
        if self.wake_cg.is_some() {
            v.push(LegendEntry {
                swatch: Swatch::Line {
                    color: style::WAKE_ORANGE.to_rgba(),
                    width: 4,
                    dash: None,
                },
                label: "array CG, wake-following model".to_string(),
                class: "wake-cg".to_string(),
            });
        }
        if self.target.is_some() {
            v.push(LegendEntry {
                swatch: Swatch::Line {
                    color: style::TRUTH.to_rgba(),
                    width: 2,
                    dash: None,
                },
                label: self.target_label.clone(),
                class: "target-track".to_string(),
            });
        }
        for e in &self.estimates {
            let hue = style::sensor_color(&e.sensor);
            let dash = style::filter_dash(&e.filter);
            let who = format!(
                "{}, {}",
                style::display_filter(&e.filter),
                style::display_sensor(&e.sensor)
            );
            v.push(LegendEntry {
                swatch: Swatch::Estimate {
                    color: hue.to_rgba(),
                    ellipse: hue.mix(ELLIPSE_ALPHA),
                    dash,
                },
                label: format!("{who}: estimates, 2\u{03c3} ellipses"),
                class: format!(
                    "estimate-track ellipse {}",
                    pair_class(&e.filter, &e.sensor)
                ),
            });
        }
        v
    }

    /// Renders the picture as an SVG document.
    ///
    /// Left (or only) panel: the whole engagement. Right panel, when [`Engagement::zoom`]
    /// is set: the manoeuvre window enlarged, with the snapshots of that window and the
    /// times marked along the ship track. North up, equal scales, metres or (above 4 km)
    /// kilometres. Errors: [`Error::Invalid`] for data that cannot be drawn (see
    /// [`Engagement::validate`]).
    pub fn to_svg(&self) -> Result<String> {
        self.validate()?;
        let zoom = self.zoom.and_then(|w| {
            let r = self.zoom_extent(&w);
            (!r.is_empty()).then_some((w, r))
        });
        let width: u32 = if zoom.is_some() { 1500 } else { 1000 };
        let left_w: u32 = if zoom.is_some() { 880 } else { width };
        let legend = self.legend();
        let col_w = legend
            .iter()
            .map(legend_entry_width)
            .max()
            .unwrap_or(100)
            .min(width as i32 - 40);
        let cols = ((width as i32 - 40) / col_w).max(1) as usize;
        let rows = legend.len().div_ceil(cols) as u32;
        let (top, panel_h) = (46u32, 650u32);
        let legend_top = top + panel_h + 6;
        let height = legend_top + rows * super::LEGEND_ROW as u32 + 14;

        let (doc, backend) = SvgDoc::new(width, height);
        {
            let root = backend.into_drawing_area();
            draw_page(&doc, &root, &self.title, width)?;
            let (_, rest) = root.split_vertically(top);
            let (panels, _) = rest.split_vertically(panel_h);
            let (left, right) = panels.split_horizontally(left_w);
            let overview = self.overview_extent().padded(0.03, 50.0);
            let t_end = self.ship.t_s.last().copied().unwrap_or(0.0);
            let t_start = self.ship.t_s.first().copied().unwrap_or(0.0);
            self.draw_panel(
                &doc,
                &left,
                &format!(
                    "Whole engagement, t = {} to {} min",
                    tick_label(t_start / 60.0),
                    tick_label(t_end / 60.0)
                ),
                &overview,
                zoom.as_ref().map(|(_, r)| r.padded(0.05, 20.0)),
                None,
            )?;
            if let Some((w, r)) = &zoom {
                self.draw_panel(
                    &doc,
                    &right,
                    &format!(
                        "Manoeuvre enlarged, t = {} to {} min",
                        tick_label(w.start_s / 60.0),
                        tick_label(w.end_s / 60.0)
                    ),
                    &r.padded(0.05, 20.0),
                    None,
                    Some(w),
                )?;
            }
            draw_legend(&doc, &root, (20, legend_top as i32), cols, col_w, &legend)?;
            root.present()?;
        }
        Ok(doc.finish(&self.title))
    }

    /// Draws one panel. `extent` (m) is what must be visible; `outline` (m) is a region to
    /// frame (the zoom panel's, on the overview); `zoom` selects the zoom panel's content.
    fn draw_panel(
        &self,
        doc: &SvgDoc,
        area: &Area,
        title: &str,
        extent: &Rect,
        outline: Option<Rect>,
        zoom: Option<&TimeWindow>,
    ) -> Result<()> {
        let (aw, _) = area.dim_in_pixel();
        let (cap, body) = area.split_vertically(30);
        draw_centered(
            doc,
            &cap,
            title,
            (aw as i32 / 2, 6),
            bold(PANEL_TITLE_PX),
            "panel-title",
        )?;
        let (f, unit) = if extent.width().max(extent.height()) > 4000.0 {
            (1e-3, "km")
        } else {
            (1.0, "m")
        };
        let ext = extent.scaled(f);
        let build = |r: &Rect| -> Result<XyChart<'_>> {
            Ok(ChartBuilder::on(&body)
                .margin_top(4)
                .margin_right(20)
                .margin_left(8)
                .margin_bottom(6)
                .x_label_area_size(46)
                .y_label_area_size(64)
                .build_cartesian_2d(r.x0..r.x1, r.y0..r.y1)?)
        };
        let dims = build(&ext)?.plotting_area().dim_in_pixel();
        let vis = fit_equal_scale(&ext, dims.0, dims.1);
        let mut chart = build(&vis)?;
        let fmt = |v: &f64| tick_label(*v);
        let panel = if zoom.is_some() { "zoom" } else { "overview" };
        doc.tagged(Tag::solid(format!("axes {panel}")), || {
            chart
                .configure_mesh()
                .x_desc(format!("east ({unit})"))
                .y_desc(format!("north ({unit})"))
                .x_label_formatter(&fmt)
                .y_label_formatter(&fmt)
                .x_labels(8)
                .y_labels(8)
                .label_style(font(LABEL_PX))
                .axis_desc_style(font(super::DESC_PX))
                .bold_line_style(style::GRID.stroke_width(1))
                .light_line_style(TRANSPARENT)
                .axis_style(style::INK.stroke_width(1))
                .draw()
        })?;
        let p = Painter {
            doc,
            chart: &chart,
            f,
            vis,
            panel,
        };

        // The snapshots (in the zoom panel only those inside its window), then the paths, the
        // ship's on top: on straight legs the cable, the array and both CG paths lie on the
        // ship's track, and the wider paths below show as fringes.
        for s in self
            .snapshots
            .iter()
            .filter(|s| zoom.is_none_or(|w| w.contains(s.t_s)))
        {
            for part in s.cable_parts() {
                p.path(
                    part,
                    &style::CABLE_GREY.to_rgba(),
                    1,
                    Tag::solid("snapshot-cable"),
                )?;
            }
            p.path(
                s.array_part(),
                &ARRAY_TINT.to_rgba(),
                3,
                Tag::solid("snapshot-array"),
            )?;
        }
        if let Some(w) = &self.wake_cg {
            p.path(
                &w.pos,
                &style::WAKE_ORANGE.to_rgba(),
                4,
                Tag::solid("wake-cg"),
            )?;
        }
        p.path(
            &self.array_cg.pos,
            &style::CABLE_GREEN.to_rgba(),
            2,
            Tag::solid("cg-path"),
        )?;
        p.path(
            &self.ship.pos,
            &style::SHIP_BLUE.to_rgba(),
            2,
            Tag::solid("ship-track"),
        )?;
        if let Some(t) = &self.target {
            p.path(
                &t.pos,
                &style::TRUTH.to_rgba(),
                2,
                Tag::solid("target-track"),
            )?;
        }
        // Estimates in the overview only: the zoom panel is about the towed system.
        if zoom.is_none() {
            for e in &self.estimates {
                self.draw_estimates(&p, e)?;
            }
        }

        // Markers and words.
        match zoom {
            None => {
                if let Some(p0) = self.ship.pos.first() {
                    p.marker(*p0, style::SHIP_BLUE, "ship, t = 0", "ship-start")?;
                }
                if let Some(t0) = self.target.as_ref().and_then(|t| t.pos.first()) {
                    p.marker(*t0, style::TRUTH, "target, t = 0", "target-start")?;
                }
                if let Some(o) = outline {
                    let o = o.scaled(f);
                    let ring = [
                        Vector2::new(o.x0, o.y0),
                        Vector2::new(o.x1, o.y0),
                        Vector2::new(o.x1, o.y1),
                        Vector2::new(o.x0, o.y1),
                        Vector2::new(o.x0, o.y0),
                    ];
                    p.path_units(
                        &ring,
                        &style::INK.mix(0.7),
                        1,
                        Tag::dashed("zoom-frame", Some("4 3")),
                    )?;
                    p.label(
                        Vector2::new(o.x0, o.y1),
                        "enlarged at right",
                        "zoom-label",
                        (2, -4),
                    )?;
                }
            }
            Some(_) => {
                for s in self
                    .snapshots
                    .iter()
                    .filter(|s| zoom.is_some_and(|w| w.contains(s.t_s)))
                {
                    if let Some(c) = self.array_cg.at(s.t_s) {
                        p.dot(c, style::CABLE_GREEN, "cg-time")?;
                    }
                    if let Some(sp) = self.ship.at(s.t_s) {
                        p.dot(sp, style::SHIP_BLUE, "ship-time")?;
                        p.label(
                            sp * f,
                            &format!("{} min", tick_label(s.t_s / 60.0)),
                            "time-label",
                            (7, -3),
                        )?;
                    }
                }
            }
        }
        p.frame()?;
        Ok(())
    }

    fn draw_estimates(&self, p: &Painter<'_, '_>, e: &EstimateSeries) -> Result<()> {
        let hue = style::sensor_color(&e.sensor);
        let dash = style::filter_dash(&e.filter);
        let class = pair_class(&e.filter, &e.sensor);
        let n = e.estimates.len();
        for (k, est) in e.estimates.iter().enumerate() {
            if k % e.ellipse_every != 0 && k + 1 != n {
                continue;
            }
            let ring = covariance_ellipse(est.pos, &est.cov, 2.0, 72)
                .map_err(|m| Error::invalid(SOURCE, "estimates", m))?;
            p.path(
                &ring,
                &hue.mix(ELLIPSE_ALPHA),
                1,
                Tag::dashed(format!("ellipse {class}"), dash),
            )?;
        }
        let means: Vec<Vector2<f64>> = e.estimates.iter().map(|x| x.pos).collect();
        p.path(
            &means,
            &hue.to_rgba(),
            2,
            Tag::dashed(format!("estimate-track {class}"), dash),
        )?;
        for m in &means {
            p.dot(*m, hue, &format!("estimate-point {class}"))?;
        }
        Ok(())
    }
}

/// The snapshots' array: the cable-model hue, lighter.
const ARRAY_TINT: RGBColor = RGBColor(0x7f, 0xce, 0xb9);

/// Opacity of the ellipses.
const ELLIPSE_ALPHA: f64 = 0.75;

type XyChart<'a> = ChartContext<'a, TaggedSvg, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws in one panel: data in metres, scaled by `f` to the panel's unit, clipped to `vis`.
struct Painter<'a, 'b> {
    doc: &'a SvgDoc,
    chart: &'a XyChart<'b>,
    f: f64,
    vis: Rect,
    /// Class token of the panel: `overview` or `zoom`.
    panel: &'static str,
}

impl Painter<'_, '_> {
    /// `tag` with the panel's class token added.
    fn in_panel(&self, tag: Tag) -> Tag {
        Tag {
            class: format!("{} {}", tag.class, self.panel),
            dash: tag.dash,
        }
    }

    /// A solid tag of `class` in this panel.
    fn class(&self, class: &str) -> Tag {
        self.in_panel(Tag::solid(class))
    }

    /// A frame around the plotting area.
    fn frame(&self) -> Result<()> {
        let v = &self.vis;
        self.doc.tagged(self.class("frame"), || {
            self.chart.plotting_area().draw(&Rectangle::new(
                [(v.x0, v.y1), (v.x1, v.y0)],
                style::INK.stroke_width(1),
            ))
        })?;
        Ok(())
    }

    /// A polyline in metres.
    fn path(&self, pts: &[Vector2<f64>], color: &RGBAColor, width: u32, tag: Tag) -> Result<()> {
        let scaled: Vec<Vector2<f64>> = pts.iter().map(|p| p * self.f).collect();
        self.path_units(&scaled, color, width, tag)
    }

    /// A polyline already in the panel's unit.
    fn path_units(
        &self,
        pts: &[Vector2<f64>],
        color: &RGBAColor,
        width: u32,
        tag: Tag,
    ) -> Result<()> {
        if pts.is_empty() {
            return Ok(());
        }
        self.doc.set_tag(Some(self.in_panel(tag)));
        for piece in clip_polyline(pts, &self.vis) {
            let xy: Vec<(f64, f64)> = piece.iter().map(|p| (p.x, p.y)).collect();
            self.chart
                .plotting_area()
                .draw(&PathElement::new(xy, color.stroke_width(width)))?;
        }
        self.doc.set_tag(None);
        Ok(())
    }

    /// A small filled dot at a position in metres, when visible.
    fn dot(&self, at: Vector2<f64>, color: RGBColor, class: &str) -> Result<()> {
        let q = at * self.f;
        if !self.vis.contains(q) {
            return Ok(());
        }
        self.doc.tagged(self.class(class), || {
            self.chart
                .plotting_area()
                .draw(&Circle::new((q.x, q.y), 3, color.filled()))
        })?;
        Ok(())
    }

    /// A labelled start marker at a position in metres.
    fn marker(&self, at: Vector2<f64>, color: RGBColor, text: &str, class: &str) -> Result<()> {
        let q = at * self.f;
        if !self.vis.contains(q) {
            return Ok(());
        }
        self.doc.tagged(self.class(class), || {
            self.chart.plotting_area().draw(&Circle::new(
                (q.x, q.y),
                5,
                ShapeStyle::from(&color).stroke_width(2),
            ))
        })?;
        self.label(q, text, class, (8, -4))
    }

    /// Text at a position in the panel's unit, offset by `dxy` pixels to the right (to the
    /// left when it would leave the plotting area).
    fn label(&self, q: Vector2<f64>, text: &str, class: &str, dxy: (i32, i32)) -> Result<()> {
        if !self.vis.contains(q) {
            return Ok(());
        }
        let (px, _) = self.chart.backend_coord(&(q.x, q.y));
        let right = self.chart.plotting_area().get_pixel_range().0.end;
        let w = super::svg::text_width_px(text, LABEL_PX).ceil() as i32;
        let (h, dx) = if px + dxy.0 + w > right - 2 {
            (HPos::Right, -dxy.0)
        } else {
            (HPos::Left, dxy.0)
        };
        self.doc.tagged(self.class(class), || {
            self.chart.plotting_area().draw(
                &(EmptyElement::at((q.x, q.y))
                    + Text::new(
                        text.to_string(),
                        (dx, dxy.1),
                        font(LABEL_PX).pos(Pos::new(h, VPos::Bottom)),
                    )),
            )
        })?;
        Ok(())
    }
}

/// One simulated run's truth and the estimates of some filters told some sensor-position
/// models, ready for an [`Engagement`] picture.
#[derive(Debug, Clone)]
pub struct RunEstimates {
    /// The run's truth target track at the sample times.
    pub truth: Track,
    /// One series per filter x sensor model.
    pub series: Vec<EstimateSeries>,
}

/// Runs run `run` of seed `seed` of the scenario's engagement (the same run as `mc --seed`
/// and `measure`) and collects the estimates of every filter x sensor pair. A filter that
/// fails numerically contributes the estimates up to the failure.
pub fn run_estimates(
    sc: &Scenario,
    seed: u64,
    run: u64,
    filters: &[crate::engagement::FilterKind],
    sensors: &[crate::sensor::SensorModel],
) -> Result<RunEstimates> {
    let e = crate::engagement::Engagement::from_scenario(sc)?;
    let draw = e.draw(&mut crate::engagement::run_rng(seed, run))?;
    let truth = Track {
        t_s: e.times.clone(),
        pos: draw
            .truth
            .iter()
            .map(|x| Vector2::new(x[0], x[1]))
            .collect(),
    };
    let mut series = Vec::new();
    for &f in filters {
        for &s in sensors {
            let mut track = Vec::new();
            // A failure leaves the estimates made so far in `track`.
            let _ = e.track(&draw, f, s, &mut track);
            series.push(EstimateSeries {
                filter: f.name().to_string(),
                sensor: s.name().to_string(),
                estimates: track
                    .iter()
                    .map(|p| Estimate {
                        t_s: p.t_s,
                        pos: p.state.position(),
                        cov: p.state.cov.fixed_view::<2, 2>(0, 0).into_owned(),
                    })
                    .collect(),
                ellipse_every: 3,
            });
        }
    }
    Ok(RunEstimates { truth, series })
}
