//! The side view of the engagement picture (a 3-D cable): every snapshot's cable and array
//! as depth against along-track distance, below the plan panels.

use nalgebra::Vector2;
use plotters::prelude::*;

use super::Engagement;
use super::draw::ARRAY_TINT;
use crate::error::Result;
use crate::report::plot::geom::{Rect, tick_label};
use crate::report::plot::style;
use crate::report::plot::svg::{SvgDoc, Tag};
use crate::report::plot::{Area, PANEL_TITLE_PX, bold, draw_centered, house_mesh};

impl Engagement {
    /// True when some snapshot has a side view (a 3-D cable).
    pub(super) fn has_side_view(&self) -> bool {
        self.snapshots.iter().any(|s| !s.side.is_empty())
    }

    /// The side view: every snapshot's cable and array as depth (down) against along-track
    /// distance, metres, the vertical exaggerated.
    pub(super) fn draw_side(&self, doc: &SvgDoc, area: &Area) -> Result<()> {
        let (aw, _) = area.dim_in_pixel();
        let (cap, body) = area.split_vertically(30);
        let mut r = Rect::empty();
        for s in &self.snapshots {
            r.add_all(&s.side);
        }
        if r.is_empty() {
            return Ok(());
        }
        let depth_max = r.y1.max(1.0) * 1.08;
        let pad = 0.02 * r.width().max(1.0);
        let (x0, x1) = (r.x0 - pad, r.x1 + pad);
        let exaggeration = ((x1 - x0) / depth_max) / (f64::from(aw) / 220.0);
        draw_centered(
            doc,
            &cap,
            &format!(
                "Side view {}: depth against along-track distance (vertical exaggerated {}x)",
                self.snapshot_words(),
                tick_label(exaggeration.round().max(1.0))
            ),
            (aw as i32 / 2, 6),
            bold(PANEL_TITLE_PX),
            "panel-title",
        )?;
        // y is minus the depth, so that the surface is at the top.
        let mut chart = ChartBuilder::on(&body)
            .margin_top(4)
            .margin_right(20)
            .margin_left(8)
            .margin_bottom(6)
            .x_label_area_size(46)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, -depth_max..0.0)?;
        let fmt = |v: &f64| tick_label(*v);
        let fmt_depth = |v: &f64| tick_label(-*v + 0.0);
        doc.tagged(Tag::solid("axes side"), || {
            house_mesh(
                chart
                    .configure_mesh()
                    .x_desc("along-track distance (m)")
                    .y_desc("depth (m)")
                    .x_label_formatter(&fmt)
                    .y_label_formatter(&fmt_depth)
                    .x_labels(10)
                    .y_labels(5),
            )
            .draw()
        })?;
        let draw = |pts: &[Vector2<f64>], color: RGBAColor, width: u32, class: &str| {
            doc.set_tag(Some(Tag::solid(format!("{class} side"))));
            let xy: Vec<(f64, f64)> = pts.iter().map(|p| (p.x, -p.y)).collect();
            let r = chart
                .plotting_area()
                .draw(&PathElement::new(xy, color.stroke_width(width)));
            doc.set_tag(None);
            r
        };
        for s in &self.snapshots {
            let (cable, array) = s.side_parts();
            for part in cable {
                draw(part, style::CABLE_GREY.to_rgba(), 1, "snapshot-cable")?;
            }
            if !array.is_empty() {
                draw(array, ARRAY_TINT.to_rgba(), 3, "snapshot-array")?;
            }
        }
        Ok(())
    }
}
