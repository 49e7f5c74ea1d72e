//! Drawing the picture: the RMSE panel with the PCRLB, the ANEES panel with its band, and
//! the legend with each series' track loss.

use plotters::coord::combinators::WithKeyPoints;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::{STATE_DOF, Study, StudySeries, anees_band};
use crate::error::{Error, Result};
use crate::report::plot::geom::{log_range, log_ticks, tick_label};
use crate::report::plot::style::{self, pair_class};
use crate::report::plot::svg::{SvgDoc, Tag, TaggedSvg};
use crate::report::plot::{
    Area, LABEL_PX, LEGEND_ROW, LegendEntry, PANEL_TITLE_PX, Swatch, bold, draw_centered,
    draw_legend, draw_page, font, house_mesh,
};

impl Study {
    fn validate(&self) -> Result<()> {
        if self.series.is_empty() {
            return Err(Error::invalid(
                "study picture",
                "series",
                "no series to draw",
            ));
        }
        for (i, s) in self.series.iter().enumerate() {
            let n = s.t_s.len();
            if n == 0
                || s.runs_kept.len() != n
                || s.rmse_pos_m.len() != n
                || s.pcrlb_pos_m.len() != n
                || s.anees.len() != n
            {
                return Err(Error::invalid(
                    "study picture",
                    format!("series[{i}]"),
                    "needs at least one step and one value of each metric per step",
                ));
            }
            if s.t_s.iter().any(|t| !t.is_finite()) {
                return Err(Error::invalid(
                    "study picture",
                    format!("series[{i}].t_s"),
                    "times must be finite",
                ));
            }
        }
        Ok(())
    }

    /// The distinct PCRLB curves and the series indices that share each.
    fn pcrlb_curves(&self) -> Vec<(usize, Vec<usize>)> {
        let mut out: Vec<(usize, Vec<usize>)> = Vec::new();
        for (i, s) in self.series.iter().enumerate() {
            if s.pcrlb_pos_m.iter().all(Option::is_none) {
                continue;
            }
            let same = |j: usize| {
                let o = &self.series[j];
                o.t_s == s.t_s && o.pcrlb_pos_m == s.pcrlb_pos_m
            };
            match out.iter_mut().find(|(j, _)| same(*j)) {
                Some((_, members)) => members.push(i),
                None => out.push((i, vec![i])),
            }
        }
        out
    }

    /// The band at every time any series has, from the fewest runs kept there.
    fn band(&self) -> (Vec<BandStep>, u64, u64) {
        let mut times: Vec<f64> = self.series.iter().flat_map(|s| s.t_s.clone()).collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        let (mut lo_m, mut hi_m) = (u64::MAX, 0u64);
        let band = times
            .iter()
            .map(|&t| {
                let m = self
                    .series
                    .iter()
                    .filter_map(|s| {
                        let i = s.t_s.iter().position(|&u| u == t)?;
                        s.anees[i].map(|_| s.runs_kept[i])
                    })
                    .filter(|&m| m > 0)
                    .inspect(|&m| {
                        lo_m = lo_m.min(m);
                        hi_m = hi_m.max(m);
                    })
                    .min();
                (t, m.and_then(|m| anees_band(m, STATE_DOF)))
            })
            .collect();
        (band, lo_m, hi_m)
    }

    fn legend(&self, pcrlb: &[(usize, Vec<usize>)], m_range: (u64, u64)) -> Vec<LegendEntry> {
        let mut v: Vec<LegendEntry> = self
            .series
            .iter()
            .map(|s| LegendEntry {
                swatch: Swatch::Line {
                    color: style::sensor_color(&s.sensor).to_rgba(),
                    width: 2,
                    dash: style::filter_dash(&s.filter),
                },
                label: format!(
                    "{}, {}: track loss {}% ({} of {})",
                    style::display_filter(&s.filter),
                    style::display_sensor(&s.sensor),
                    format_pct(s.track_loss_pct),
                    s.runs_lost,
                    s.runs
                ),
                class: pair_class(&s.filter, &s.sensor),
            })
            .collect();
        for (_, members) in pcrlb {
            let label = if pcrlb.len() == 1 {
                "PCRLB (position)".to_string()
            } else {
                let who: Vec<String> = members
                    .iter()
                    .map(|&i| {
                        let s = &self.series[i];
                        format!(
                            "{} {}",
                            style::display_filter(&s.filter),
                            style::display_sensor(&s.sensor)
                        )
                    })
                    .collect();
                format!("PCRLB: {}", who.join("; "))
            };
            v.push(LegendEntry {
                swatch: Swatch::Line {
                    color: style::TRUTH.to_rgba(),
                    width: 2,
                    dash: None,
                },
                label,
                class: "pcrlb".to_string(),
            });
        }
        if m_range.1 > 0 {
            let runs = if m_range.0 == m_range.1 {
                format!("M = {} runs", m_range.0)
            } else {
                format!("M = {}-{}, widest", m_range.0, m_range.1)
            };
            v.push(LegendEntry {
                swatch: Swatch::Band { color: BAND },
                label: format!("ANEES 95% \u{03c7}\u{00b2} band, {STATE_DOF} dof, {runs}"),
                class: "anees-band".to_string(),
            });
        }
        v.push(LegendEntry {
            swatch: Swatch::Line {
                color: EXPECTED.to_rgba(),
                width: 1,
                dash: Some("5 4"),
            },
            label: format!("ANEES = {STATE_DOF}: consistent"),
            class: "anees-expected".to_string(),
        });
        v
    }

    /// Renders the picture as an SVG document: position RMSE with the PCRLB (top) and ANEES
    /// with its band (bottom) against time in minutes, log axes, the legend at the right.
    pub fn to_svg(&self) -> Result<String> {
        self.validate()?;
        let pcrlb = self.pcrlb_curves();
        let (band, m_lo, m_hi) = self.band();
        let legend = self.legend(&pcrlb, (m_lo, m_hi));
        let (width, left_w, top, panel_h) = (1360u32, 900u32, 46u32, 410u32);
        let height = top + 2 * panel_h + 12;
        let (t0, t1) = self
            .series
            .iter()
            .flat_map(|s| s.t_s.iter())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
                (a.min(t), b.max(t))
            });
        let (mut x0, mut x1) = (t0 / 60.0, t1 / 60.0);
        if x1 <= x0 {
            (x0, x1) = (x0 - 0.5, x1 + 0.5);
        }

        let (doc, backend) = SvgDoc::new(width, height);
        {
            let root = backend.into_drawing_area();
            draw_page(&doc, &root, &self.title, width)?;
            let (_, rest) = root.split_vertically(top);
            let (upper, lower) = rest.split_vertically(panel_h);
            let (upper, _) = upper.split_horizontally(left_w);
            let (lower, _) = lower.split_horizontally(left_w);

            // Position RMSE and PCRLB.
            let mut vals: Vec<f64> = Vec::new();
            for s in &self.series {
                vals.extend(s.rmse_pos_m.iter().flatten().filter(|v| **v > 0.0));
                vals.extend(s.pcrlb_pos_m.iter().flatten().filter(|v| **v > 0.0));
            }
            let body = titled(
                &doc,
                &upper,
                "Position RMSE over the runs that kept track, and the PCRLB",
            )?;
            let chart = log_chart(
                &doc,
                &body,
                "rmse-panel",
                (x0, x1),
                &vals,
                "position RMSE (m), log scale",
            )?;
            for (i, members) in &pcrlb {
                let s = &self.series[*i];
                let class = if pcrlb.len() == 1 {
                    "pcrlb".to_string()
                } else {
                    let m: Vec<String> = members
                        .iter()
                        .map(|&k| pair_class(&self.series[k].filter, &self.series[k].sensor))
                        .collect();
                    format!("pcrlb {}", m.join(" "))
                };
                curve(
                    &doc,
                    &chart,
                    &s.t_s,
                    &s.pcrlb_pos_m,
                    &style::TRUTH.to_rgba(),
                    2,
                    Tag::solid(class),
                )?;
            }
            series_curves(&doc, &chart, &self.series, "rmse", |s| &s.rmse_pos_m)?;
            drop(chart);

            // ANEES and its band.
            let mut vals: Vec<f64> = vec![f64::from(STATE_DOF)];
            for s in &self.series {
                vals.extend(s.anees.iter().flatten().filter(|v| **v > 0.0));
            }
            for (_, b) in &band {
                if let Some((lo, hi)) = b {
                    vals.push(*lo);
                    vals.push(*hi);
                }
            }
            let body = titled(
                &doc,
                &lower,
                "ANEES over the runs that kept track, with its two-sided 95% \u{03c7}\u{00b2} band",
            )?;
            let chart = log_chart(
                &doc,
                &body,
                "anees-panel",
                (x0, x1),
                &vals,
                "ANEES (4 dof), log scale",
            )?;
            for run in band_runs(&band) {
                let mut ring: Vec<(f64, f64)> =
                    run.iter().map(|(t, _, hi)| (t / 60.0, *hi)).collect();
                ring.extend(run.iter().rev().map(|(t, lo, _)| (t / 60.0, *lo)));
                doc.tagged(Tag::solid("anees-band"), || {
                    chart
                        .plotting_area()
                        .draw(&Polygon::new(ring, BAND.filled()))
                })?;
            }
            let expected = f64::from(STATE_DOF);
            doc.tagged(Tag::dashed("anees-expected", Some("5 4")), || {
                chart.plotting_area().draw(&PathElement::new(
                    vec![(x0, expected), (x1, expected)],
                    EXPECTED.stroke_width(1),
                ))
            })?;
            series_curves(&doc, &chart, &self.series, "anees", |s| &s.anees)?;
            drop(chart);

            let (lx, ly) = (left_w as i32 + 10, top as i32 + 40);
            draw_legend(&doc, &root, (lx, ly), 1, 440, &legend)?;
            doc.tagged(Tag::solid("legend-note"), || {
                root.draw(&Text::new(
                    "Hue: sensor-position model. Line style: filter.",
                    (lx, ly + legend.len() as i32 * LEGEND_ROW + 14),
                    font(LABEL_PX),
                ))
            })?;
            root.present()?;
        }
        Ok(doc.finish(&self.title))
    }
}

/// The ANEES band at one time: (t, [lo, hi]) or no band (no run kept track).
type BandStep = (f64, Option<(f64, f64)>);

/// The band's fill: translucent grey.
const BAND: RGBAColor = RGBAColor(0x70, 0x70, 0x70, 0.22);
/// The ANEES = n line.
const EXPECTED: RGBColor = RGBColor(0x60, 0x60, 0x60);

type LogChart<'a> =
    ChartContext<'a, TaggedSvg, Cartesian2d<RangedCoordf64, WithKeyPoints<LogCoord<f64>>>>;

/// Draws a panel's title above it and returns the area left for the chart.
fn titled(doc: &SvgDoc, area: &Area, title: &str) -> Result<Area> {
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
    Ok(body)
}

/// A chart with time (min) across and a log axis up covering `vals`, with grid and frame.
fn log_chart<'a>(
    doc: &SvgDoc,
    body: &'a Area,
    panel: &str,
    (x0, x1): (f64, f64),
    vals: &[f64],
    y_desc: &str,
) -> Result<LogChart<'a>> {
    let (lo, hi) = vals
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let (y0, y1) = log_range(lo, hi);
    let mut chart = ChartBuilder::on(body)
        .margin_top(4)
        .margin_right(20)
        .margin_left(8)
        .margin_bottom(6)
        .x_label_area_size(46)
        .y_label_area_size(70)
        .build_cartesian_2d(
            x0..x1,
            (y0..y1).log_scale().with_key_points(log_ticks(y0, y1)),
        )?;
    let fx = |v: &f64| tick_label(*v);
    let fy = |v: &f64| tick_label(*v);
    doc.tagged(Tag::solid(format!("axes {panel}")), || {
        house_mesh(
            chart
                .configure_mesh()
                .x_desc("time (min)")
                .y_desc(y_desc)
                .x_label_formatter(&fx)
                .y_label_formatter(&fy)
                .x_labels(12)
                .y_labels(10),
        )
        .draw()
    })?;
    doc.tagged(Tag::solid(format!("frame {panel}")), || {
        chart.plotting_area().draw(&Rectangle::new(
            [(x0, y1), (x1, y0)],
            style::INK.stroke_width(1),
        ))
    })?;
    Ok(chart)
}

/// Draws a metric against time (min), one polyline per run of defined positive values.
fn curve(
    doc: &SvgDoc,
    chart: &LogChart<'_>,
    t_s: &[f64],
    v: &[Option<f64>],
    color: &RGBAColor,
    width: u32,
    tag: Tag,
) -> Result<()> {
    doc.set_tag(Some(tag));
    let mut run: Vec<(f64, f64)> = Vec::new();
    let flush = |run: &mut Vec<(f64, f64)>| -> Result<()> {
        if !run.is_empty() {
            chart.plotting_area().draw(&PathElement::new(
                std::mem::take(run),
                color.stroke_width(width),
            ))?;
        }
        Ok(())
    };
    for (t, x) in t_s.iter().zip(v) {
        match x {
            Some(x) if *x > 0.0 => run.push((t / 60.0, *x)),
            _ => flush(&mut run)?,
        }
    }
    flush(&mut run)?;
    doc.set_tag(None);
    Ok(())
}

/// Draws one metric of every series in its sensor model's hue and its filter's line style,
/// classed `METRIC FILTER-SENSOR`.
fn series_curves(
    doc: &SvgDoc,
    chart: &LogChart<'_>,
    series: &[StudySeries],
    metric: &str,
    values: fn(&StudySeries) -> &[Option<f64>],
) -> Result<()> {
    for s in series {
        curve(
            doc,
            chart,
            &s.t_s,
            values(s),
            &style::sensor_color(&s.sensor).to_rgba(),
            2,
            Tag::dashed(
                format!("{metric} {}", pair_class(&s.filter, &s.sensor)),
                style::filter_dash(&s.filter),
            ),
        )?;
    }
    Ok(())
}

/// Maximal runs of times with a band: (t, lo, hi).
fn band_runs(band: &[BandStep]) -> Vec<Vec<(f64, f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for (t, b) in band {
        match b {
            Some((lo, hi)) => cur.push((*t, *lo, *hi)),
            None => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// A percentage with one decimal, or none when whole.
fn format_pct(p: f64) -> String {
    let r = (p * 10.0).round() / 10.0;
    if r.fract() == 0.0 {
        format!("{r:.0}")
    } else {
        format!("{r:.1}")
    }
}
