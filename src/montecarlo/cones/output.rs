//! The line-array study's outputs: `summary.csv`, `line_array_summary.csv`,
//! `line_array_p_true.csv` and the table `mc` prints (the study file and the merge are in
//! `file`).

use super::{ConePair, ConeStudy};
use crate::error::Result;

/// The columns of [`cone_summary_csv`].
pub const CONE_SUMMARY_COLUMNS: &str = "filter,sensor,runs,kept,track_loss_pct,final_rmse_pos_m,\
resolved_correct_frac,resolved_wrong_frac,unresolved_frac,resolution_median_min,\
resolution_p90_min,pcrlb_cone_final_pos_m";

/// The study as CSV: one row per pair ([`CONE_SUMMARY_COLUMNS`]); times to resolution in
/// minutes from the first sample, empty when no run resolved; RMSE empty with no kept run.
pub fn cone_summary_csv(s: &ConeStudy) -> String {
    let mut out = String::from(CONE_SUMMARY_COLUMNS);
    out.push('\n');
    let t0 = s.times.first().copied().unwrap_or(0.0);
    let minutes =
        |k: Option<usize>| k.map_or(String::new(), |k| format!("{}", (s.times[k] - t0) / 60.0));
    for p in &s.pairs {
        let n = p.n().max(1) as f64;
        let (c, w, u) = p.verdicts();
        let rmse = p.final_rmse_m();
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}\n",
            p.filter,
            p.model.name(),
            p.n(),
            p.kept(),
            100.0 * (p.n() - p.kept()) as f64 / n,
            if rmse.is_finite() {
                format!("{rmse}")
            } else {
                String::new()
            },
            c as f64 / n,
            w as f64 / n,
            u as f64 / n,
            minutes(p.resolution_quantile(0.5)),
            minutes(p.resolution_quantile(0.9)),
            s.pcrlb_final_pos_m,
        ));
    }
    out
}

/// The final RMSE as the table prints it: metres to the unit, `-` when no run kept track.
fn rmse_cell(r: f64) -> String {
    if r.is_finite() {
        format!("{r:.0}")
    } else {
        "-".to_string()
    }
}

/// The study as a text table, with the paired comparisons of each filter's models in
/// table order (`e(a)^2 - e(b)^2` of the capped final errors).
pub fn cone_summary_table(s: &ConeStudy) -> String {
    let mut out = format!(
        "{:<6} {:<8} {:>5} {:>7} {:>11} {:>9} {:>8} {:>11} {:>11} {:>9}\n",
        "filter",
        "sensor",
        "runs",
        "loss %",
        "RMSE end m",
        "right %",
        "wrong %",
        "unresolved %",
        "t_res med",
        "t_res p90"
    );
    let t0 = s.times.first().copied().unwrap_or(0.0);
    let minutes = |k: Option<usize>| {
        k.map_or("-".to_string(), |k| {
            format!("{:.0} min", (s.times[k] - t0) / 60.0)
        })
    };
    for p in &s.pairs {
        let n = p.n().max(1) as f64;
        let (c, w, u) = p.verdicts();
        out.push_str(&format!(
            "{:<6} {:<8} {:>5} {:>7.1} {:>11} {:>9.1} {:>8.1} {:>12.1} {:>11} {:>9}\n",
            p.filter,
            p.model.name(),
            p.n(),
            100.0 * (p.n() - p.kept()) as f64 / n,
            rmse_cell(p.final_rmse_m()),
            100.0 * c as f64 / n,
            100.0 * w as f64 / n,
            100.0 * u as f64 / n,
            minutes(p.resolution_quantile(0.5)),
            minutes(p.resolution_quantile(0.9)),
        ));
    }
    out.push_str(&format!(
        "PCRLB of the cone measurement, side known (nominal truth), final position: {:.0} m\n",
        s.pcrlb_final_pos_m
    ));
    for f in &s.spec.filters {
        let ps: Vec<&ConePair> = s.pairs.iter().filter(|p| &p.filter == f).collect();
        for w in ps.windows(2) {
            let (a, b) = (w[1], w[0]);
            let c = s.paired(a, b);
            if c.runs < 2 {
                continue; // a paired test needs two runs, as in the bearing study
            }
            out.push_str(&format!(
                "paired {f}: e({})^2 - e({})^2 = {:.0} +/- {:.0} m^2 (one-sided {})\n",
                a.model.name(),
                b.model.name(),
                c.mean_d_m2,
                c.se_d_m2,
                super::super::p_value(c.p)
            ));
        }
    }
    out
}

/// The mean posterior of the true side per sample, per pair: `t_s` then one column
/// `p_true_<filter>_<sensor>` per pair.
pub fn cone_p_true_csv(s: &ConeStudy) -> String {
    let mut out = String::from("t_s");
    for p in &s.pairs {
        out.push_str(&format!(",p_true_{}_{}", p.filter, p.model.name()));
    }
    out.push('\n');
    let means: Vec<Vec<f64>> = s.pairs.iter().map(ConePair::mean_p_true).collect();
    for (k, t) in s.times.iter().enumerate() {
        out.push_str(&format!("{t}"));
        for m in &means {
            out.push_str(&format!(",{}", m[k]));
        }
        out.push('\n');
    }
    out
}

/// The study's `summary.csv`: every column of the bearing study's `summary.csv`
/// ([`super::super::SUMMARY_COLUMNS`] and its extras, the PCRLB being the cone's with the side
/// known, `plan` always `fixed`), then the resolution columns of [`cone_summary_csv`]
/// (`kept` onwards, `track_loss_pct` and `final_rmse_pos_m` not repeated).
pub fn cone_study_summary_csv(s: &ConeStudy) -> String {
    use crate::csvio::fmt_f64;
    let opt = |v: f64| {
        if v.is_finite() {
            fmt_f64(v)
        } else {
            String::new()
        }
    };
    let mut out = super::super::SUMMARY_COLUMNS.join(",");
    out.push_str(
        ",anees_lo,anees_hi,rmse_over_pcrlb,se_final_rmse_pos_m,runs_failed,plan,plan_fallbacks,\
kept,resolved_correct_frac,resolved_wrong_frac,unresolved_frac,resolution_median_min,\
resolution_p90_min,pcrlb_cone_final_pos_m\n",
    );
    let t0 = s.times.first().copied().unwrap_or(0.0);
    let minutes = |k: Option<usize>| k.map_or(String::new(), |k| fmt_f64((s.times[k] - t0) / 60.0));
    for p in &s.pairs {
        let n = p.n().max(1) as f64;
        let (c, w, u) = p.verdicts();
        let rmse = p.final_rmse_m();
        let (anees, iv) = p.anees();
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},fixed,0,{},{},{},{},{},{},{}\n",
            p.filter,
            p.model.name(),
            p.n(),
            p.n() - p.kept(),
            fmt_f64(100.0 * (p.n() - p.kept()) as f64 / n),
            opt(rmse),
            opt(p.mean_rmse_m()),
            fmt_f64(s.pcrlb_final_pos_m),
            opt(anees),
            iv.map_or(String::new(), |i| fmt_f64(i.0)),
            iv.map_or(String::new(), |i| fmt_f64(i.1)),
            opt(rmse / s.pcrlb_final_pos_m),
            p.se_final_rmse_m().map_or(String::new(), fmt_f64),
            p.failed(),
            p.kept(),
            fmt_f64(c as f64 / n),
            fmt_f64(w as f64 / n),
            fmt_f64(u as f64 / n),
            minutes(p.resolution_quantile(0.5)),
            minutes(p.resolution_quantile(0.9)),
            fmt_f64(s.pcrlb_final_pos_m),
        ));
    }
    out
}

/// Writes `summary.csv` ([`cone_study_summary_csv`]: the bearing study's columns, then the
/// resolution columns), `line_array_summary.csv` ([`cone_summary_csv`], kept as it was) and
/// `line_array_p_true.csv` ([`cone_p_true_csv`]) into `dir`, each whole or not at all;
/// [`super::write_cone_outputs`] writes them and the study file `study.toml` (what `mc` and
/// `merge` write).
pub fn write_cone_study(dir: &std::path::Path, s: &ConeStudy) -> Result<()> {
    super::super::prepare_out_dir(dir)?;
    crate::csvio::write_atomic(
        &dir.join("summary.csv"),
        cone_study_summary_csv(s).as_bytes(),
    )?;
    crate::csvio::write_atomic(
        &dir.join("line_array_summary.csv"),
        cone_summary_csv(s).as_bytes(),
    )?;
    crate::csvio::write_atomic(
        &dir.join("line_array_p_true.csv"),
        cone_p_true_csv(s).as_bytes(),
    )?;
    Ok(())
}
