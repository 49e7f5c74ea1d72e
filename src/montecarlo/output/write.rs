//! The writers: `per_step.csv` and `summary.csv`, the table printed by `mc`, and the
//! output directory with its three files.

use std::fmt::Write as _;
use std::path::Path;

use super::{PairSummary, PairedComparison, StudyFile, StudyReport};
use crate::csvio::{fmt_f64, write_atomic};
use crate::error::{Error, Result};

/// The contract columns of `per_step.csv`, then extras (`mse_pos_m2`, `sd_sq_pos_m2`: mean
/// and standard deviation over kept runs of the squared position error, from which the
/// Monte Carlo standard error of the RMSE follows; `pcrlb_vel_mps`).
pub const PER_STEP_COLUMNS: [&str; 10] = [
    "filter",
    "sensor",
    "step",
    "t_s",
    "runs_kept",
    "rmse_pos_m",
    "rmse_vel_mps",
    "pcrlb_pos_m",
    "anees",
    "anis",
];

/// The contract columns of `summary.csv`, then extras (`anees_lo`, `anees_hi`: its
/// two-sided 95 % chi-square interval; `rmse_over_pcrlb`; `se_final_rmse_pos_m`;
/// `runs_failed`).
pub const SUMMARY_COLUMNS: [&str; 9] = [
    "filter",
    "sensor",
    "runs",
    "runs_lost",
    "track_loss_pct",
    "final_rmse_pos_m",
    "mean_rmse_pos_m",
    "final_pcrlb_pos_m",
    "anees",
];
fn plan_name(planned: bool) -> &'static str {
    if planned { "planned" } else { "fixed" }
}

fn opt(v: Option<f64>) -> String {
    v.map(fmt_f64).unwrap_or_default()
}

impl StudyReport {
    /// `per_step.csv`.
    pub fn per_step_csv(&self) -> String {
        let mut o = PER_STEP_COLUMNS.join(",");
        o.push_str(",mse_pos_m2,sd_sq_pos_m2,pcrlb_vel_mps,plan\n");
        for p in &self.pairs {
            for s in &p.steps {
                let _ = writeln!(
                    o,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    p.filter,
                    p.sensor.name(),
                    s.step,
                    fmt_f64(s.t_s),
                    s.runs_kept,
                    opt(s.rmse_pos_m),
                    opt(s.rmse_vel_mps),
                    fmt_f64(s.pcrlb_pos_m),
                    opt(s.anees),
                    opt(s.anis),
                    opt(s.mse_pos_m2),
                    opt(s.sd_sq_pos_m2),
                    fmt_f64(s.pcrlb_vel_mps),
                    plan_name(p.planned),
                );
            }
        }
        o
    }

    /// `summary.csv`.
    pub fn summary_csv(&self) -> String {
        let mut o = SUMMARY_COLUMNS.join(",");
        o.push_str(
            ",anees_lo,anees_hi,rmse_over_pcrlb,se_final_rmse_pos_m,runs_failed,plan,plan_fallbacks\n",
        );
        for p in &self.pairs {
            let ratio = p.final_rmse_pos_m.map(|r| r / p.final_pcrlb_pos_m);
            let _ = writeln!(
                o,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                p.filter,
                p.sensor.name(),
                p.runs,
                p.runs_lost,
                fmt_f64(p.track_loss_pct()),
                opt(p.final_rmse_pos_m),
                opt(p.mean_rmse_pos_m),
                fmt_f64(p.final_pcrlb_pos_m),
                opt(p.anees),
                opt(p.anees_interval.map(|i| i.0)),
                opt(p.anees_interval.map(|i| i.1)),
                opt(ratio),
                opt(p.se_final_rmse_pos_m),
                p.runs_failed,
                plan_name(p.planned),
                p.plan_fallbacks,
            );
        }
        o
    }
}

/// The table printed by `mc`.
pub fn summary_table(r: &StudyReport) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{} runs (runs {}..{} of seed {}), scenario {}; RMSE over runs that kept track (final error <= {} m)",
        r.accum.runs,
        r.spec.runs.start,
        r.spec.runs.end,
        r.spec.seed,
        r.scenario.name.as_deref().unwrap_or("(unnamed)"),
        r.scenario.tracker.track_loss_m
    );
    // The tracker column is as wide as its longest name (at least 6).
    let w = r
        .pairs
        .iter()
        .map(|p| p.filter.chars().count())
        .fold(6, usize::max);
    // The sensor column is as wide as its longest label ("cable+plan" for planned rows).
    let label = |p: &PairSummary| {
        if p.planned {
            format!("{}+plan", p.sensor.name())
        } else {
            p.sensor.name().to_string()
        }
    };
    let ws = r
        .pairs
        .iter()
        .map(|p| label(p).chars().count())
        .fold(6, usize::max);
    let _ = writeln!(
        o,
        "{:<w$} {:<ws$} {:>7} {:>7} {:>7} {:>12} {:>11} {:>12} {:>11} {:>25}",
        "filter",
        "sensor",
        "runs",
        "kept",
        "loss %",
        "final RMSE",
        "mean RMSE",
        "final PCRLB",
        "RMSE/PCRLB",
        "ANEES [95% interval]"
    );
    let mut few = false;
    for p in &r.pairs {
        // An RMSE over fewer than MIN_KEPT kept runs is marked.
        let kept_final = p.steps.last().map_or(0, |s| s.runs_kept);
        let mark = if kept_final < MIN_KEPT {
            few = true;
            "*"
        } else {
            ""
        };
        let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.1} m{mark}"));
        let _ = writeln!(
            o,
            "{:<w$} {:<ws$} {:>7} {:>7} {:>7.1} {:>12} {:>11} {:>10.1} m {:>11} {:>25}",
            p.filter,
            label(p),
            p.runs,
            p.runs - p.runs_lost,
            p.track_loss_pct(),
            f(p.final_rmse_pos_m),
            f(p.mean_rmse_pos_m),
            p.final_pcrlb_pos_m,
            p.final_rmse_pos_m.map_or("-".to_string(), |x| format!(
                "{:.2}",
                x / p.final_pcrlb_pos_m
            )),
            match (p.anees, p.anees_interval) {
                (Some(a), Some((lo, hi))) => format!("{a:.2} [{lo:.3}, {hi:.3}]"),
                (Some(a), None) => format!("{a:.2}"),
                _ => "-".to_string(),
            }
        );
    }
    // Paired comparisons of the sensor models, per filter, on the same runs.
    let mut lines = Vec::new();
    for f in &r.spec.filters {
        for (i, &sa) in r.spec.sensors.iter().enumerate() {
            for &sb in &r.spec.sensors[..i] {
                let (Some(ia), Some(ib)) = (r.pair_index(f, sa), r.pair_index(f, sb)) else {
                    continue;
                };
                if let Some(c) = r.paired(ia, ib) {
                    lines.push(paired_line(f, sa.name(), sb.name(), &c));
                }
            }
        }
    }
    // Paired comparisons of the filters, per sensor model, on the same runs.
    for &sn in &r.spec.sensors {
        for (i, fa) in r.spec.filters.iter().enumerate() {
            for fb in &r.spec.filters[..i] {
                let (Some(ia), Some(ib)) = (r.pair_index(fa, sn), r.pair_index(fb, sn)) else {
                    continue;
                };
                if let Some(c) = r.paired(ia, ib) {
                    lines.push(paired_line(sn.name(), fa, fb, &c));
                }
            }
        }
    }
    // Planned against fixed manoeuvre, per filter and sensor model.
    for f in &r.spec.filters {
        for &sn in &r.spec.sensors {
            let (Some(ip), Some(ix)) = (
                r.pair_index_plan(f, sn, true),
                r.pair_index_plan(f, sn, false),
            ) else {
                continue;
            };
            if let Some(c) = r.paired(ip, ix) {
                let rmse = |i: usize| r.pairs[i].final_rmse_pos_m.unwrap_or(f64::NAN);
                lines.push(format!(
                    "  {}/{}: planned vs the scenario's manoeuvre: final RMSE {:.1} m vs {:.1} m \
                     ({:+.1} %), mean(e(planned)^2 - e(fixed)^2) = {:.0} m^2 +/- {:.0} ({}); \
                     lost only when planned: {}, only when fixed: {} (McNemar {}); {} runs kept \
                     the scenario's manoeuvre (no feasible plan)",
                    f,
                    sn.name(),
                    rmse(ip),
                    rmse(ix),
                    100.0 * (rmse(ip) / rmse(ix) - 1.0),
                    c.mean_d_m2,
                    c.se_d_m2,
                    p_value(c.p_error),
                    c.a_only_lost,
                    c.b_only_lost,
                    p_value(c.p_loss),
                    r.pairs[ip].plan_fallbacks,
                ));
            }
        }
    }
    if few {
        let _ = writeln!(
            o,
            "* RMSE over fewer than {MIN_KEPT} runs that kept track: not a meaningful estimate"
        );
    }
    if !lines.is_empty() {
        let _ = writeln!(
            o,
            "Paired on the same runs (final errors capped at the loss threshold; one-sided p of \
             'the first is no better'):"
        );
        for l in lines {
            let _ = writeln!(o, "{l}");
        }
    }
    o
}

/// The table marks an RMSE over fewer kept runs than this.
pub const MIN_KEPT: u64 = 10;

/// A p-value as the study tables print it: `p = 2.4e-32`, or `p < 1e-300` where it
/// underflows (the normal tail of a difference of tens of standard errors); used by the
/// bearing study's paired lines and the line-array study's ([`super::super::cones`]).
pub fn p_value(p: f64) -> String {
    if p < 1e-300 {
        "p < 1e-300".to_string()
    } else {
        format!("p = {p:.1e}")
    }
}

/// One paired line: `what: a vs b: mean(e(a)^2 - e(b)^2) = ...; lost only by a: ...`.
fn paired_line(what: &str, a: &str, b: &str, c: &PairedComparison) -> String {
    format!(
        "  {what}: {a} vs {b}: mean(e({a})^2 - e({b})^2) = {:.0} m^2 +/- {:.0} ({}); lost only \
         by {a}: {}, only by {b}: {} (McNemar {})",
        c.mean_d_m2,
        c.se_d_m2,
        p_value(c.p_error),
        c.a_only_lost,
        c.b_only_lost,
        p_value(c.p_loss)
    )
}

/// Checks that `dir` can take the outputs (creating it if needed) before a study runs.
pub fn prepare_out_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, &e))?;
    let probe = dir.join(format!(".towed-tma-write-test.{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| Error::io(dir, &e))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Writes `per_step.csv`, `summary.csv` and `study.toml` into `dir`, each whole or not at all.
pub fn write_study(dir: &Path, r: &StudyReport) -> Result<()> {
    prepare_out_dir(dir)?;
    let study = toml::to_string(&StudyFile::from_report(r))
        .map_err(|e| Error::invalid("study", "study.toml", e.to_string()))?;
    // The CSVs first, the study file (which merge reads) last.
    write_atomic(&dir.join("per_step.csv"), r.per_step_csv().as_bytes())?;
    write_atomic(&dir.join("summary.csv"), r.summary_csv().as_bytes())?;
    write_atomic(&dir.join("study.toml"), study.as_bytes())?;
    Ok(())
}
