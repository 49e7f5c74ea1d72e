//! The ghost tracks of the engagement picture: each line-array tracker's mirror
//! (wrong-side) hypothesis, drawn in its estimates' hue, faded and finely dashed with a
//! hollow ring at every sample (the estimates have filled dots), in the overview panel,
//! with a legend entry of its own.

use nalgebra::Vector2;
use plotters::style::{Color, RGBAColor};

use super::Engagement;
use super::draw::Painter;
use crate::error::Result;
use crate::report::plot::geom::Rect;
use crate::report::plot::style::{self, pair_class};
use crate::report::plot::svg::Tag;
use crate::report::plot::{LegendEntry, Swatch};

/// The ghost's dash pattern (finer than every filter's).
const GHOST_DASH: &str = "1 3";

/// The ghost's opacity.
const GHOST_ALPHA: f64 = 0.7;

impl Engagement {
    fn ghost_color(sensor: &str) -> RGBAColor {
        style::sensor_color(sensor).mix(GHOST_ALPHA)
    }

    /// Grows the overview's extent `r` (of everything else) by the ghost positions that lie
    /// within its size of it: a mirror hypothesis near the engagement is shown whole,
    /// one that runs away after the true side won is clipped at the panel's edge.
    pub(super) fn add_ghost_extent(&self, r: &mut Rect) {
        if r.is_empty() {
            return;
        }
        let near = r.padded(1.0, 0.0);
        let pts: Vec<Vector2<f64>> = self
            .ghosts
            .iter()
            .flat_map(|g| g.pos.iter().copied())
            .filter(|p| near.contains(*p))
            .collect();
        r.add_all(&pts);
    }

    /// The legend entries of the ghost tracks.
    pub(super) fn ghost_legend(&self) -> Vec<LegendEntry> {
        self.ghosts
            .iter()
            .map(|g| LegendEntry {
                swatch: Swatch::Line {
                    color: Self::ghost_color(&g.sensor),
                    width: 2,
                    dash: Some(GHOST_DASH),
                },
                label: format!(
                    "{}, {}: mirror-side (ghost) hypothesis",
                    style::display_filter(&g.filter),
                    style::display_sensor(&g.sensor)
                ),
                class: format!("ghost-track {}", pair_class(&g.filter, &g.sensor)),
            })
            .collect()
    }

    /// Draws the ghost tracks in a panel.
    pub(super) fn draw_ghosts(&self, p: &Painter<'_, '_>) -> Result<()> {
        for g in &self.ghosts {
            let color = Self::ghost_color(&g.sensor);
            let class = pair_class(&g.filter, &g.sensor);
            p.path(
                &g.pos,
                &color,
                2,
                Tag::dashed(format!("ghost-track {class}"), Some(GHOST_DASH)),
            )?;
            for q in &g.pos {
                p.ring(*q, &color, &format!("ghost-point {class}"))?;
            }
        }
        Ok(())
    }
}
