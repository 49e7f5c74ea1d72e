//! The Monte Carlo study picture: position RMSE against time for every filter x sensor
//! model with the PCRLB, and the ANEES against time with its chi-square band, both on log
//! axes; track loss in the legend. Read from an `mc` output directory.

use std::path::{Path, PathBuf};

use plotters::coord::combinators::WithKeyPoints;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use statrs::distribution::{ChiSquared, ContinuousCDF};

use super::geom::{log_range, log_ticks, tick_label};
use super::style::{self, pair_class};
use super::svg::{SvgDoc, Tag, TaggedSvg};
use super::{
    Area, LABEL_PX, LegendEntry, PANEL_TITLE_PX, Swatch, bold, draw_centered, draw_legend,
    draw_page, font,
};
use crate::error::{Error, Result};

/// Degrees of freedom of the NEES: the state is [x, y, vx, vy].
const STATE_DOF: u32 = 4;

/// Columns of `per_step.csv` the picture reads (the file may have more, in any order).
pub const PER_STEP_COLUMNS: [&str; 7] = [
    "filter",
    "sensor",
    "t_s",
    "runs_kept",
    "rmse_pos_m",
    "pcrlb_pos_m",
    "anees",
];

/// Columns of `summary.csv` the picture reads (the file may have more, in any order).
pub const SUMMARY_COLUMNS: [&str; 5] = ["filter", "sensor", "runs", "runs_lost", "track_loss_pct"];

/// One filter x sensor model of a study: its per-step metrics and its track loss.
#[derive(Debug, Clone, PartialEq)]
pub struct StudySeries {
    /// Filter name (`ekf`, `ukf`, ...).
    pub filter: String,
    /// Sensor-position model (`ship`, `wake`, `cable`, ...).
    pub sensor: String,
    /// Sample times, s (increasing).
    pub t_s: Vec<f64>,
    /// Runs that kept track, per step.
    pub runs_kept: Vec<u64>,
    /// Position RMSE over the runs that kept track, m (`None`: undefined, not drawn).
    pub rmse_pos_m: Vec<Option<f64>>,
    /// Position PCRLB, m.
    pub pcrlb_pos_m: Vec<Option<f64>>,
    /// Average NEES over the runs that kept track.
    pub anees: Vec<Option<f64>>,
    /// Runs in the study.
    pub runs: u64,
    /// Runs that lost track.
    pub runs_lost: u64,
    /// Track loss, per cent.
    pub track_loss_pct: f64,
}

/// A Monte Carlo study's results, as the picture needs them.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// The picture's title.
    pub title: String,
    /// Every filter x sensor model, in the order they first appear in `per_step.csv`.
    pub series: Vec<StudySeries>,
}

/// The two-sided 95% band of the ANEES over `runs_kept` runs of a `dof`-dimensional state:
/// `[chi2inv(0.025, dof M) / M, chi2inv(0.975, dof M) / M]` (Bar-Shalom, Li & Kirubarajan
/// 2001, sec. 5.4.2). `None` for M = 0.
pub fn anees_band(runs_kept: u64, dof: u32) -> Option<(f64, f64)> {
    if runs_kept == 0 || dof == 0 {
        return None;
    }
    let m = runs_kept as f64;
    let chi = ChiSquared::new(f64::from(dof) * m).ok()?;
    Some((chi.inverse_cdf(0.025) / m, chi.inverse_cdf(0.975) / m))
}

/// Reads an `mc` output directory and writes the study picture to `out` (default
/// `DIR/study.svg`), whole or not at all; returns the path written. Nothing is written when
/// the directory, a file or a value is missing or malformed.
pub fn plot_study(dir: &Path, out: Option<&Path>) -> Result<PathBuf> {
    let study = Study::from_dir(dir)?;
    let svg = study.to_svg()?;
    let out = out.map_or_else(|| dir.join("study.svg"), Path::to_path_buf);
    super::write_svg(&out, &svg)?;
    Ok(out)
}

/// A CSV file's header index, with line-numbered errors.
struct Columns {
    name: String,
    index: Vec<usize>,
}

impl Columns {
    fn new(name: &str, headers: &csv::StringRecord, required: &[&str]) -> Result<Columns> {
        let mut index = Vec::with_capacity(required.len());
        for col in required {
            match headers.iter().position(|h| h == *col) {
                Some(i) => index.push(i),
                None => {
                    return Err(Error::csv(
                        name,
                        1,
                        "header",
                        format!(
                            "missing column '{col}' (needed: {}; found: {})",
                            required.join(","),
                            headers.iter().collect::<Vec<_>>().join(",")
                        ),
                    ));
                }
            }
        }
        Ok(Columns {
            name: name.to_string(),
            index,
        })
    }

    fn text<'r>(&self, rec: &'r csv::StringRecord, k: usize) -> &'r str {
        rec.get(self.index[k]).unwrap_or("")
    }

    fn err(&self, line: u64, col: &str, message: impl Into<String>) -> Error {
        Error::csv(&self.name, line, col, message)
    }

    /// A non-empty name.
    fn name_at(&self, rec: &csv::StringRecord, k: usize, col: &str, line: u64) -> Result<String> {
        let v = self.text(rec, k);
        if v.is_empty() {
            return Err(self.err(line, col, "empty: every row needs a name here"));
        }
        Ok(v.to_string())
    }

    /// A finite number >= 0, or `None` for an empty field or `nan` (undefined, e.g. no run
    /// kept track).
    fn metric(
        &self,
        rec: &csv::StringRecord,
        k: usize,
        col: &str,
        line: u64,
    ) -> Result<Option<f64>> {
        let raw = self.text(rec, k);
        if raw.is_empty() {
            return Ok(None);
        }
        let v: f64 = raw
            .parse()
            .map_err(|_| self.err(line, col, format!("not a number: '{raw}'")))?;
        if v.is_nan() {
            return Ok(None);
        }
        if !v.is_finite() || v < 0.0 {
            return Err(self.err(
                line,
                col,
                format!("must be a finite number >= 0, empty or nan (got '{raw}')"),
            ));
        }
        Ok(Some(v))
    }

    /// A finite number.
    fn number(&self, rec: &csv::StringRecord, k: usize, col: &str, line: u64) -> Result<f64> {
        let raw = self.text(rec, k);
        match raw.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(self.err(line, col, format!("must be a finite number (got '{raw}')"))),
            Err(_) => Err(self.err(line, col, format!("not a number: '{raw}'"))),
        }
    }

    /// A whole number >= 0.
    fn count(&self, rec: &csv::StringRecord, k: usize, col: &str, line: u64) -> Result<u64> {
        let raw = self.text(rec, k);
        raw.parse::<u64>()
            .map_err(|_| self.err(line, col, format!("not a whole number >= 0: '{raw}'")))
    }
}

/// Reads a CSV file's header and records, each with its line number.
fn read_csv(path: &Path, required: &[&str]) -> Result<(Columns, Vec<(u64, csv::StringRecord)>)> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, &e))?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| Error::csv(&name, 1, "header", e.to_string()))?
        .clone();
    let cols = Columns::new(&name, &headers, required)?;
    let mut rows = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            Error::csv(&name, line, "row", e.to_string())
        })?;
        let line = rec.position().map_or(0, |p| p.line());
        rows.push((line, rec));
    }
    if rows.is_empty() {
        return Err(Error::csv(&name, 2, "row", "no data rows"));
    }
    Ok((cols, rows))
}

/// The index of the optional `plan` column (`fixed` / `planned`, from `mc --plan`).
fn plan_column(path: &Path) -> Result<Option<usize>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, &e))?;
    let header = text.lines().next().unwrap_or("");
    Ok(header.split(',').position(|h| h.trim() == "plan"))
}

/// A closed-loop row's filter name gets the suffix `+plan`, so it is a series of its own.
fn with_plan(filter: String, plan: Option<usize>, rec: &csv::StringRecord) -> String {
    match plan.and_then(|i| rec.get(i)) {
        Some("planned") => format!("{filter}+plan"),
        _ => filter,
    }
}

impl Study {
    /// Reads `per_step.csv` and `summary.csv` of an `mc` output directory (columns by
    /// name: [`PER_STEP_COLUMNS`], [`SUMMARY_COLUMNS`]; others are ignored). A missing
    /// directory or file is an [`Error::Io`]; a missing column, a value that is not a
    /// number, times out of order, or a filter x sensor model without its summary row is an
    /// [`Error::Csv`] naming the file, line and column. An empty field or `nan` in a metric
    /// column is a gap in the curve.
    pub fn from_dir(dir: &Path) -> Result<Study> {
        match std::fs::metadata(dir) {
            Err(e) => return Err(Error::io(dir, &e)),
            Ok(m) if !m.is_dir() => {
                return Err(Error::Io {
                    path: dir.display().to_string(),
                    message: "not a directory: give the output directory of `mc`, holding \
                              per_step.csv and summary.csv"
                        .to_string(),
                });
            }
            Ok(_) => {}
        }
        let mut series: Vec<StudySeries> = Vec::new();
        let mut first_line: Vec<u64> = Vec::new();
        let (c, rows) = read_csv(&dir.join("per_step.csv"), &PER_STEP_COLUMNS)?;
        let plan_col = plan_column(&dir.join("per_step.csv"))?;
        for (line, rec) in &rows {
            let line = *line;
            let filter = with_plan(c.name_at(rec, 0, "filter", line)?, plan_col, rec);
            let sensor = c.name_at(rec, 1, "sensor", line)?;
            let t = c.number(rec, 2, "t_s", line)?;
            let kept = c.count(rec, 3, "runs_kept", line)?;
            let rmse = c.metric(rec, 4, "rmse_pos_m", line)?;
            let pcrlb = c.metric(rec, 5, "pcrlb_pos_m", line)?;
            let anees = c.metric(rec, 6, "anees", line)?;
            let k = match series
                .iter()
                .position(|s| s.filter == filter && s.sensor == sensor)
            {
                Some(k) => k,
                None => {
                    series.push(StudySeries {
                        filter,
                        sensor,
                        t_s: Vec::new(),
                        runs_kept: Vec::new(),
                        rmse_pos_m: Vec::new(),
                        pcrlb_pos_m: Vec::new(),
                        anees: Vec::new(),
                        runs: 0,
                        runs_lost: 0,
                        track_loss_pct: 0.0,
                    });
                    first_line.push(line);
                    series.len() - 1
                }
            };
            let s = &mut series[k];
            if let Some(&prev) = s.t_s.last() {
                if t <= prev {
                    return Err(c.err(
                        line,
                        "t_s",
                        format!(
                            "times of filter '{}', sensor '{}' must increase ({t} follows {prev})",
                            s.filter, s.sensor
                        ),
                    ));
                }
            }
            s.t_s.push(t);
            s.runs_kept.push(kept);
            s.rmse_pos_m.push(rmse);
            s.pcrlb_pos_m.push(pcrlb);
            s.anees.push(anees);
        }

        let (sc, srows) = read_csv(&dir.join("summary.csv"), &SUMMARY_COLUMNS)?;
        let splan_col = plan_column(&dir.join("summary.csv"))?;
        let mut seen = vec![false; series.len()];
        for (line, rec) in &srows {
            let line = *line;
            let filter = with_plan(sc.name_at(rec, 0, "filter", line)?, splan_col, rec);
            let sensor = sc.name_at(rec, 1, "sensor", line)?;
            let runs = sc.count(rec, 2, "runs", line)?;
            let lost = sc.count(rec, 3, "runs_lost", line)?;
            let pct = sc.number(rec, 4, "track_loss_pct", line)?;
            if lost > runs {
                return Err(sc.err(
                    line,
                    "runs_lost",
                    format!("{lost} runs lost of only {runs} runs"),
                ));
            }
            if !(0.0..=100.0).contains(&pct) {
                return Err(sc.err(
                    line,
                    "track_loss_pct",
                    format!("must be a percentage in [0, 100] (got {pct})"),
                ));
            }
            // A summary row of a pair without per-step rows has nothing to draw.
            let Some(k) = series
                .iter()
                .position(|s| s.filter == filter && s.sensor == sensor)
            else {
                continue;
            };
            if seen[k] {
                return Err(sc.err(
                    line,
                    "filter,sensor",
                    format!("a second row for filter '{filter}', sensor '{sensor}'"),
                ));
            }
            seen[k] = true;
            let s = &mut series[k];
            s.runs = runs;
            s.runs_lost = lost;
            s.track_loss_pct = pct;
        }
        if let Some(k) = seen.iter().position(|s| !s) {
            return Err(c.err(
                first_line[k],
                "filter,sensor",
                format!(
                    "filter '{}', sensor '{}' has no row in {}",
                    series[k].filter,
                    series[k].sensor,
                    dir.join("summary.csv").display()
                ),
            ));
        }
        let runs: Vec<u64> = series.iter().map(|s| s.runs).collect();
        let runs_words = if runs.windows(2).all(|w| w[0] == w[1]) {
            format!("{} runs", runs[0])
        } else {
            format!(
                "{} to {} runs",
                runs.iter().min().unwrap_or(&0),
                runs.iter().max().unwrap_or(&0)
            )
        };
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| dir.display().to_string());
        Ok(Study {
            title: format!("Monte Carlo study '{name}' ({runs_words}): accuracy and consistency"),
            series,
        })
    }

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
            for s in &self.series {
                curve(
                    &doc,
                    &chart,
                    &s.t_s,
                    &s.rmse_pos_m,
                    &style::sensor_color(&s.sensor).to_rgba(),
                    2,
                    Tag::dashed(
                        format!("rmse {}", pair_class(&s.filter, &s.sensor)),
                        style::filter_dash(&s.filter),
                    ),
                )?;
            }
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
            for s in &self.series {
                curve(
                    &doc,
                    &chart,
                    &s.t_s,
                    &s.anees,
                    &style::sensor_color(&s.sensor).to_rgba(),
                    2,
                    Tag::dashed(
                        format!("anees {}", pair_class(&s.filter, &s.sensor)),
                        style::filter_dash(&s.filter),
                    ),
                )?;
            }
            drop(chart);

            let (lx, ly) = (left_w as i32 + 10, top as i32 + 40);
            draw_legend(&doc, &root, (lx, ly), 1, 440, &legend)?;
            doc.tagged(Tag::solid("legend-note"), || {
                root.draw(&Text::new(
                    "Hue: sensor-position model. Line style: filter.",
                    (lx, ly + legend.len() as i32 * super::LEGEND_ROW + 14),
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
        chart
            .configure_mesh()
            .x_desc("time (min)")
            .y_desc(y_desc)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .x_labels(12)
            .y_labels(10)
            .label_style(font(LABEL_PX))
            .axis_desc_style(font(super::DESC_PX))
            .bold_line_style(style::GRID.stroke_width(1))
            .light_line_style(TRANSPARENT)
            .axis_style(style::INK.stroke_width(1))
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
