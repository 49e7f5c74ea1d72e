//! Drawing the picture: the page, the overview and zoom panels with their content, the
//! legend, and the painter that draws a panel's data in metres in the panel's unit.

use nalgebra::Vector2;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{Engagement, EstimateSeries, SOURCE, TimeWindow};
use crate::error::{Error, Result};
use crate::report::plot::geom::{
    Rect, clip_polyline, covariance_ellipse, fit_equal_scale, tick_label,
};
use crate::report::plot::style::{self, pair_class};
use crate::report::plot::svg::{SvgDoc, Tag, TaggedSvg, text_width_px};
use crate::report::plot::{
    Area, LABEL_PX, LEGEND_ROW, LegendEntry, PANEL_TITLE_PX, Swatch, bold, draw_centered,
    draw_legend, draw_page, font, house_mesh, legend_entry_width,
};

impl Engagement {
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
        self.add_ghost_extent(&mut r);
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
    pub(super) fn snapshot_words(&self) -> String {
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
        v.extend(self.ghost_legend());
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
        let side_h: u32 = if self.has_side_view() { 300 } else { 0 };
        let legend_top = top + panel_h + side_h + 6;
        let height = legend_top + rows * LEGEND_ROW as u32 + 14;

        let (doc, backend) = SvgDoc::new(width, height);
        {
            let root = backend.into_drawing_area();
            draw_page(&doc, &root, &self.title, width)?;
            let (_, rest) = root.split_vertically(top);
            let (panels, below) = rest.split_vertically(panel_h);
            if side_h > 0 {
                let (side, _) = below.split_vertically(side_h);
                self.draw_side(&doc, &side)?;
            }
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
            house_mesh(
                chart
                    .configure_mesh()
                    .x_desc(format!("east ({unit})"))
                    .y_desc(format!("north ({unit})"))
                    .x_label_formatter(&fmt)
                    .y_label_formatter(&fmt)
                    .x_labels(8)
                    .y_labels(8),
            )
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
        let paths = [
            (self.wake_cg.as_ref(), style::WAKE_ORANGE, 4, "wake-cg"),
            (Some(&self.array_cg), style::CABLE_GREEN, 2, "cg-path"),
            (Some(&self.ship), style::SHIP_BLUE, 2, "ship-track"),
            (self.target.as_ref(), style::TRUTH, 2, "target-track"),
        ];
        for (track, color, width, class) in paths {
            if let Some(t) = track {
                p.path(&t.pos, &color.to_rgba(), width, Tag::solid(class))?;
            }
        }
        // Estimates in the overview only: the zoom panel is about the towed system.
        if zoom.is_none() {
            self.draw_ghosts(&p)?;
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
pub(super) const ARRAY_TINT: RGBColor = RGBColor(0x7f, 0xce, 0xb9);

/// Opacity of the ellipses.
const ELLIPSE_ALPHA: f64 = 0.75;

type XyChart<'a> = ChartContext<'a, TaggedSvg, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws in one panel: data in metres, scaled by `f` to the panel's unit, clipped to `vis`.
pub(super) struct Painter<'a, 'b> {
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
    pub(super) fn path(
        &self,
        pts: &[Vector2<f64>],
        color: &RGBAColor,
        width: u32,
        tag: Tag,
    ) -> Result<()> {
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

    /// A small hollow ring at a position in metres, when visible.
    pub(super) fn ring(&self, at: Vector2<f64>, color: &RGBAColor, class: &str) -> Result<()> {
        let q = at * self.f;
        if !self.vis.contains(q) {
            return Ok(());
        }
        self.doc.tagged(self.class(class), || {
            self.chart.plotting_area().draw(&Circle::new(
                (q.x, q.y),
                3,
                ShapeStyle::from(color).stroke_width(1),
            ))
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
        let w = text_width_px(text, LABEL_PX).ceil() as i32;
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
