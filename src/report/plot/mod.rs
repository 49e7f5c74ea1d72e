//! Pictures: the engagement (ship, towed cable and array, target, estimates) and the Monte
//! Carlo study (RMSE against the PCRLB, ANEES against its chi-square band), as SVG.
//!
//! Both are data-driven: the caller fills a plain struct ([`Engagement`], [`Study`]) and
//! gets an SVG document as a `String`; [`Engagement::from_scenario`] and
//! [`Study::from_dir`] fill them from a scenario and from an `mc` output directory.
//!
//! ## How the SVG is made
//!
//! plotters (SVG only, no font feature) lays out the axes, ticks and labels; a small backend
//! of our own (`plot/svg.rs`) writes the elements. Text is written as SVG `<text>` elements and
//! drawn by whatever renders the SVG with its own sans-serif font, so neither the build nor
//! the run needs a font file or a system font library. Layout needs text widths, which the
//! backend estimates from average sans-serif glyph widths; the pictures leave room for the
//! difference between faces. Every series carries a `class` (e.g. `rmse f-ekf s-cable`), and
//! a dashed series stays one `<polyline>` with a `stroke-dasharray`, so a picture can be
//! checked by reading it. Output is a pure function of the input: the same data give the
//! same bytes.
//!
//! Why no font feature: plotters' `ttf` feature needs the system's font libraries
//! (font-kit, fontconfig), and its `ab_glyph` feature needs a font file embedded in the
//! binary (with its licence) — yet with either, an SVG backend still writes `<text>`
//! elements that the viewer draws in a font of its choosing: the font backend would only
//! sharpen the width estimates, for a face the viewer may not use. Without a font feature
//! plotters' own width estimate is a flat 0.7 em per byte, hence our backend's per-glyph
//! estimate. Why our own backend rather than plotters' `SVGBackend`: that one cannot tag
//! elements, turns a dashed line into one element per dash, and writes the font family on
//! every text element.
//!
//! ## Conventions
//!
//! Positions are metres, x east and y north (as everywhere in the library); the engagement
//! is drawn north up with equal scales on both axes, in metres or, above 4 km, kilometres.
//! One hue per sensor model and one line style per filter, the same in both pictures (see
//! [`style`]).

mod engagement;
pub mod geom;
mod study;
pub mod style;
mod svg;

pub use engagement::{
    Engagement, EngagementOptions, Estimate, EstimateSeries, GhostSeries, RunEstimates, Snapshot,
    TimeWindow, Track, run_estimates,
};
pub use study::{PER_STEP_COLUMNS, SUMMARY_COLUMNS, Study, StudySeries, anees_band, plot_study};

use plotters::coord::Shift;
use plotters::drawing::DrawingAreaErrorKind;
use plotters::prelude::*;

use crate::error::Error;
use svg::{SvgDoc, Tag, TaggedSvg};

/// A drawing area of our backend in pixel coordinates.
type Area = DrawingArea<TaggedSvg, Shift>;

impl From<DrawingAreaErrorKind<std::fmt::Error>> for Error {
    fn from(e: DrawingAreaErrorKind<std::fmt::Error>) -> Self {
        Error::Plot {
            message: e.to_string(),
        }
    }
}

/// Writes an SVG document whole or not at all (see [`crate::csvio::write_atomic`]).
pub fn write_svg(path: &std::path::Path, svg: &str) -> crate::Result<()> {
    crate::csvio::write_atomic(path, svg.as_bytes())
}

/// Font sizes, px.
const TITLE_PX: f64 = 19.0;
const PANEL_TITLE_PX: f64 = 15.0;
const LABEL_PX: f64 = 13.0;
const DESC_PX: f64 = 14.0;
const LEGEND_PX: f64 = 13.0;

/// The house style of every chart's axes (tick labels, axis descriptions, grid, axis lines),
/// applied to a mesh whose descriptions, formatters and label counts are set.
fn house_mesh<'m, 'a, 'b, X: Ranged, Y: Ranged, DB: DrawingBackend>(
    mesh: &'m mut plotters::chart::MeshStyle<'a, 'b, X, Y, DB>,
) -> &'m mut plotters::chart::MeshStyle<'a, 'b, X, Y, DB> {
    mesh.label_style(font(LABEL_PX))
        .axis_desc_style(font(DESC_PX))
        .bold_line_style(style::GRID.stroke_width(1))
        .light_line_style(TRANSPARENT)
        .axis_style(style::INK.stroke_width(1))
}

fn font(px: f64) -> TextStyle<'static> {
    ("sans-serif", px).into_font().color(&style::INK)
}

fn bold(px: f64) -> TextStyle<'static> {
    ("sans-serif", px)
        .into_font()
        .style(FontStyle::Bold)
        .color(&style::INK)
}

/// What a legend entry shows beside its label.
#[derive(Debug, Clone)]
enum Swatch {
    /// A line segment.
    Line {
        color: RGBAColor,
        width: u32,
        dash: Option<&'static str>,
    },
    /// A thick array segment after a thin cable segment (the snapshots).
    CableArray { cable: RGBColor, array: RGBColor },
    /// A line through a small ellipse outline (estimates and their ellipses).
    Estimate {
        color: RGBAColor,
        ellipse: RGBAColor,
        dash: Option<&'static str>,
    },
    /// A filled band.
    Band { color: RGBAColor },
}

/// One legend line.
#[derive(Debug, Clone)]
struct LegendEntry {
    swatch: Swatch,
    label: String,
    /// Class tokens of the series it describes (the swatch gets `legend` plus these).
    class: String,
}

const SWATCH_W: i32 = 38;
const LEGEND_ROW: i32 = 22;

/// Width a legend entry needs, px.
fn legend_entry_width(e: &LegendEntry) -> i32 {
    SWATCH_W + 10 + svg::text_width_px(&e.label, LEGEND_PX).ceil() as i32 + 18
}

/// Draws legend entries in `cols` columns of `col_w` px from the top-left corner `(x, y)`.
fn draw_legend(
    doc: &SvgDoc,
    root: &Area,
    (x, y): (i32, i32),
    cols: usize,
    col_w: i32,
    entries: &[LegendEntry],
) -> crate::Result<()> {
    for (i, e) in entries.iter().enumerate() {
        let (c, r) = ((i % cols.max(1)) as i32, (i / cols.max(1)) as i32);
        let x0 = x + c * col_w;
        let yc = y + r * LEGEND_ROW + LEGEND_ROW / 2;
        let class = format!("legend {}", e.class);
        match &e.swatch {
            Swatch::Line { color, width, dash } => {
                doc.tagged(Tag::dashed(class, *dash), || {
                    root.draw(&PathElement::new(
                        vec![(x0, yc), (x0 + SWATCH_W, yc)],
                        color.stroke_width(*width),
                    ))
                })?;
            }
            Swatch::CableArray { cable, array } => {
                doc.tagged(Tag::solid(class), || -> crate::Result<()> {
                    root.draw(&PathElement::new(
                        vec![(x0, yc), (x0 + SWATCH_W / 2, yc)],
                        cable.stroke_width(1),
                    ))?;
                    root.draw(&PathElement::new(
                        vec![(x0 + SWATCH_W / 2, yc), (x0 + SWATCH_W, yc)],
                        array.stroke_width(3),
                    ))?;
                    Ok(())
                })?;
            }
            Swatch::Estimate {
                color,
                ellipse,
                dash,
            } => {
                let ring: Vec<(i32, i32)> = (0..=24)
                    .map(|k| {
                        let u = std::f64::consts::TAU * f64::from(k) / 24.0;
                        (
                            x0 + SWATCH_W / 2 + (11.0 * u.cos()).round() as i32,
                            yc + (7.0 * u.sin()).round() as i32,
                        )
                    })
                    .collect();
                doc.tagged(Tag::dashed(class, *dash), || -> crate::Result<()> {
                    root.draw(&PathElement::new(ring, ellipse.stroke_width(1)))?;
                    root.draw(&PathElement::new(
                        vec![(x0, yc), (x0 + SWATCH_W, yc)],
                        color.stroke_width(2),
                    ))?;
                    Ok(())
                })?;
            }
            Swatch::Band { color } => {
                doc.tagged(Tag::solid(class), || {
                    root.draw(&Rectangle::new(
                        [(x0, yc - 6), (x0 + SWATCH_W, yc + 6)],
                        color.filled(),
                    ))
                })?;
            }
        }
        doc.tagged(Tag::solid("legend-label"), || {
            root.draw(&Text::new(
                e.label.clone(),
                (x0 + SWATCH_W + 10, yc),
                font(LEGEND_PX).pos(Pos::new(HPos::Left, VPos::Center)),
            ))
        })?;
    }
    Ok(())
}

/// Draws `text` centred at `(x, y)` (top of the text at `y`).
fn draw_centered(
    doc: &SvgDoc,
    root: &Area,
    text: &str,
    (x, y): (i32, i32),
    style: TextStyle<'static>,
    class: &str,
) -> crate::Result<()> {
    doc.tagged(Tag::solid(class), || {
        root.draw(&Text::new(
            text.to_string(),
            (x, y),
            style.pos(Pos::new(HPos::Center, VPos::Top)),
        ))
    })?;
    Ok(())
}

/// A page's white background and its centred bold title, shared by every picture.
fn draw_page(doc: &SvgDoc, root: &Area, title: &str, width: u32) -> crate::Result<()> {
    doc.tagged(Tag::solid("background"), || root.fill(&WHITE))?;
    draw_centered(
        doc,
        root,
        title,
        (width as i32 / 2, 12),
        bold(TITLE_PX),
        "title",
    )
}

use plotters::style::text_anchor::{HPos, Pos, VPos};
