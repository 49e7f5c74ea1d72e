//! The study pictures: they parse as XML, contain the curves they claim (found by their
//! `class`), are byte-for-byte deterministic, and bad study input is a clear error with
//! nothing written; and the CLI's `plot` subcommands. The engagement pictures are tested in
//! `tests/plots_engagement.rs`.

mod svg;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use svg::{El, estimates_on_target, paper_engagement, parse, series, texts};
use towed_tma::Error;
use towed_tma::report::plot::{Study, anees_band, plot_study};

const FILTERS: [&str; 2] = ["ekf", "ukf"];
const SENSORS: [&str; 3] = ["ship", "wake", "cable"];
const STEPS: usize = 30;

fn lost(f: &str, s: &str) -> u64 {
    let base = match s {
        "ship" => 35,
        "wake" => 8,
        _ => 2,
    };
    base + u64::from(f == "ukf")
}

/// A synthetic `mc` output: the contract columns in a shuffled order, with extra columns.
fn per_step_csv() -> String {
    let mut o = String::from(
        "step,sensor,filter,t_s,rmse_vel_mps,runs_kept,rmse_pos_m,pcrlb_pos_m,anees,anis,extra\n",
    );
    for f in FILTERS {
        for s in SENSORS {
            let kept = 100 - lost(f, s);
            for k in 0..STEPS {
                let pcrlb = 2004.0 * (-(k as f64) / 6.0).exp() + 60.0;
                let bias = match s {
                    "ship" => 4.0,
                    "wake" => 1.6,
                    _ => 1.05,
                } * if f == "ekf" { 1.1 } else { 1.0 };
                o.push_str(&format!(
                    "{k},{s},{f},{},{:.4},{kept},{:.3},{pcrlb:.3},{:.4},1.0,x\n",
                    60 * k,
                    pcrlb * bias / 500.0,
                    pcrlb * bias,
                    4.0 * bias * bias
                ));
            }
        }
    }
    o
}

fn summary_csv() -> String {
    let mut o = String::from(
        "filter,sensor,runs,runs_lost,track_loss_pct,final_rmse_pos_m,mean_rmse_pos_m,\
         final_pcrlb_pos_m,anees,more\n",
    );
    for f in FILTERS {
        for s in SENSORS {
            let l = lost(f, s);
            o.push_str(&format!("{f},{s},100,{l},{l}.0,1,1,1,4,y\n"));
        }
    }
    o
}

fn study_dir(per_step: &str, summary: Option<&str>) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("per_step.csv"), per_step).unwrap();
    if let Some(s) = summary {
        std::fs::write(d.path().join("summary.csv"), s).unwrap();
    }
    d
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn study_has_one_curve_per_filter_and_sensor_model_plus_the_pcrlb_and_band() {
    let d = study_dir(&per_step_csv(), Some(&summary_csv()));
    let study = Study::from_dir(d.path()).unwrap();
    assert_eq!(study.series.len(), 6);
    let els = parse(&study.to_svg().unwrap());

    let mut hues = BTreeMap::new();
    for f in FILTERS {
        for s in SENSORS {
            let (fc, sc) = (format!("f-{f}"), format!("s-{s}"));
            for metric in ["rmse", "anees"] {
                let c = series(&els, &[metric, &fc, &sc]);
                assert_eq!(c.len(), 1, "{metric} {f} {s}");
                assert_eq!(c[0].name, "polyline");
                assert_eq!(c[0].points(), STEPS, "{metric} {f} {s}");
                assert_eq!(
                    c[0].attrs.contains_key("stroke-dasharray"),
                    f == "ukf",
                    "line style per filter"
                );
                hues.entry(s)
                    .or_insert_with(|| c[0].attr("stroke").to_string());
                assert_eq!(hues[s], c[0].attr("stroke"), "one hue per sensor model");
            }
            // The legend swatch matches.
            let sw: Vec<&El> = els
                .iter()
                .filter(|e| e.class_has("legend") && e.class_has(&fc) && e.class_has(&sc))
                .collect();
            assert_eq!(sw.len(), 1);
            assert_eq!(sw[0].attr("stroke"), hues[s]);
        }
    }
    let distinct: std::collections::BTreeSet<&String> = hues.values().collect();
    assert_eq!(distinct.len(), 3, "the sensor models' hues differ");

    let pcrlb = series(&els, &["pcrlb"]);
    assert_eq!(pcrlb.len(), 1, "one PCRLB (shared by every series)");
    assert_eq!(pcrlb[0].points(), STEPS);
    let band = series(&els, &["anees-band"]);
    assert_eq!(band.len(), 1);
    assert_eq!(band[0].name, "polygon");
    assert_eq!(band[0].points(), 2 * STEPS);
    assert_eq!(series(&els, &["anees-expected"]).len(), 1);

    let t = texts(&els);
    for needle in [
        "EKF, ship-mounted: track loss 35% (35 of 100)",
        "UKF, cable model: track loss 3% (3 of 100)",
        "EKF, wake-following: track loss 8% (8 of 100)",
        "PCRLB (position)",
        "ANEES 95% \u{3c7}\u{b2} band, 4 dof, M = 64-98, widest",
        "time (min)",
        "position RMSE (m), log scale",
        "ANEES (4 dof), log scale",
    ] {
        assert!(t.contains(&needle), "missing text '{needle}' in {t:?}");
    }
    // Log axes: tick labels 1-2-5 per decade.
    let rmse_ticks: Vec<&str> = els
        .iter()
        .filter(|e| e.name == "text" && e.class_has("axes") && e.class_has("rmse-panel"))
        .filter(|e| e.attr("text-anchor") == "end")
        .map(|e| e.text.as_str())
        .collect();
    for v in ["100", "200", "500", "1000"] {
        assert!(rmse_ticks.contains(&v), "{rmse_ticks:?}");
    }
}

#[test]
fn the_same_pair_looks_the_same_in_both_pictures() {
    let d = study_dir(&per_step_csv(), Some(&summary_csv()));
    let study = parse(&Study::from_dir(d.path()).unwrap().to_svg().unwrap());
    let mut e = paper_engagement();
    for (f, s) in [("ekf", "cable"), ("ukf", "wake"), ("ukf", "ship")] {
        e.estimates.push(estimates_on_target(&e, f, s, 1));
    }
    let eng = parse(&e.to_svg().unwrap());
    for (f, s) in [("ekf", "cable"), ("ukf", "wake"), ("ukf", "ship")] {
        let (fc, sc) = (format!("f-{f}"), format!("s-{s}"));
        let a = series(&study, &["rmse", &fc, &sc])[0];
        let b = series(&eng, &["estimate-track", &fc, &sc])[0];
        assert_eq!(a.attr("stroke"), b.attr("stroke"), "{f} {s}: hue");
        assert_eq!(
            a.attr("stroke-dasharray"),
            b.attr("stroke-dasharray"),
            "{f} {s}: line style"
        );
    }
}

#[test]
fn plot_study_writes_the_picture_deterministically() {
    let d = study_dir(&per_step_csv(), Some(&summary_csv()));
    let out = plot_study(d.path(), None).unwrap();
    assert_eq!(out, d.path().join("study.svg"));
    let first = std::fs::read(&out).unwrap();
    parse(std::str::from_utf8(&first).unwrap());
    let other = d.path().join("again.svg");
    plot_study(d.path(), Some(&other)).unwrap();
    assert_eq!(
        std::fs::read(&other).unwrap(),
        first,
        "same input, same bytes"
    );
}

#[test]
fn undefined_values_are_gaps_and_no_kept_run_leaves_no_band() {
    // Step 10 of ekf/ship: no run kept track, metrics empty and nan.
    let text: String = per_step_csv()
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            if f[0] == "10" && f[1] == "ship" && f[2] == "ekf" {
                format!("10,ship,ekf,600,,0,,{},nan,,x", f[7])
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    // The band at step 10 is the fewest runs kept among the others: still drawn.
    let d = study_dir(&text, Some(&summary_csv()));
    let study = Study::from_dir(d.path()).unwrap();
    assert_eq!(study.series[0].rmse_pos_m[10], None);
    assert_eq!(study.series[0].anees[10], None);
    let els = parse(&study.to_svg().unwrap());
    let c = series(&els, &["rmse", "f-ekf", "s-ship"]);
    assert_eq!(c.len(), 2, "the gap splits the curve");
    assert_eq!(c[0].points() + c[1].points(), STEPS - 1);
    assert_eq!(series(&els, &["anees-band"]).len(), 1);

    // With a single series and no kept run at step 10, the band has a hole there.
    let one: String = text
        .lines()
        .filter(|l| l.starts_with("step") || l.contains(",ship,ekf,"))
        .collect::<Vec<_>>()
        .join("\n");
    let d = study_dir(&one, Some(&summary_csv()));
    let els = parse(&Study::from_dir(d.path()).unwrap().to_svg().unwrap());
    assert_eq!(series(&els, &["anees-band"]).len(), 2);
}

#[test]
fn anees_band_matches_chi_square_quantiles() {
    // scipy.stats.chi2.ppf(p, 4 M) / M.
    for (m, lo, hi) in [
        (1, 0.484_418_557_087_929_9, 11.143_286_781_877_796),
        (10, 2.443_303_917_080_789, 5.934_170_714_317_117),
        (100, 3.464_817_653_629_146_4, 4.573_054_819_660_649_5),
        (1000, 3.826_597_419_251_261, 4.177_191_056_286_184),
    ] {
        let (a, b) = anees_band(m, 4).unwrap();
        assert!((a - lo).abs() < 1e-7 * lo, "M = {m}: {a} vs {lo}");
        assert!((b - hi).abs() < 1e-7 * hi, "M = {m}: {b} vs {hi}");
    }
    assert_eq!(anees_band(0, 4), None);
}

#[test]
fn names_with_markup_are_escaped() {
    let text = per_step_csv().replace(",ekf,", ",a<b&c,");
    let summary = summary_csv().replace("ekf,", "a<b&c,");
    let d = study_dir(&text, Some(&summary));
    let els = parse(&Study::from_dir(d.path()).unwrap().to_svg().unwrap());
    assert!(
        texts(&els)
            .iter()
            .any(|t| t.starts_with("a<b&c, ship-mounted: track loss"))
    );
}

/// Asserts `plot_study` fails with `check`, writing nothing.
fn assert_fails_writing_nothing(dir: &Path, check: impl Fn(&Error)) {
    let before = listing(dir);
    let out = dir.join("out.svg");
    let err = plot_study(dir, Some(&out)).expect_err("bad input must fail");
    check(&err);
    assert!(err.is_input(), "{err}");
    assert!(!out.exists(), "nothing written");
    assert_eq!(listing(dir), before, "nothing written");
    let err2 = plot_study(dir, None).expect_err("bad input must fail");
    assert_eq!(err, err2);
    assert_eq!(listing(dir), before, "nothing written");
}

#[test]
fn a_missing_directory_is_an_io_error() {
    let d = tempfile::tempdir().unwrap();
    let missing = d.path().join("no-such-study");
    let out = d.path().join("out.svg");
    match plot_study(&missing, Some(&out)) {
        Err(Error::Io { path, .. }) => assert!(path.ends_with("no-such-study"), "{path}"),
        other => panic!("expected Error::Io, got {other:?}"),
    }
    assert!(!out.exists());
    assert!(listing(d.path()).is_empty());
    // A file where the directory should be.
    let file = d.path().join("file");
    std::fs::write(&file, "x").unwrap();
    match Study::from_dir(&file) {
        Err(Error::Io { message, .. }) => assert!(message.contains("not a directory"), "{message}"),
        other => panic!("expected Error::Io, got {other:?}"),
    }
}

#[test]
fn a_missing_file_is_an_io_error_naming_it() {
    let d = tempfile::tempdir().unwrap();
    assert_fails_writing_nothing(d.path(), |e| {
        assert!(
            matches!(e, Error::Io { path, .. } if path.ends_with("per_step.csv")),
            "{e}"
        );
    });
    let d = study_dir(&per_step_csv(), None);
    assert_fails_writing_nothing(d.path(), |e| {
        assert!(
            matches!(e, Error::Io { path, .. } if path.ends_with("summary.csv")),
            "{e}"
        );
    });
}

fn assert_csv_error(e: &Error, file: &str, want_line: u64, want_col: &str, needle: &str) {
    match e {
        Error::Csv {
            path,
            line,
            column,
            message,
        } => {
            assert!(path.ends_with(file), "{path}");
            assert_eq!(*line, want_line, "{e}");
            assert_eq!(column, want_col, "{e}");
            assert!(message.contains(needle), "{message}");
        }
        other => panic!("expected Error::Csv, got {other:?}"),
    }
}

#[test]
fn a_missing_column_is_a_csv_error_on_the_header() {
    let text = per_step_csv().replace(",anees,", ",aneesx,");
    let d = study_dir(&text, Some(&summary_csv()));
    assert_fails_writing_nothing(d.path(), |e| {
        assert_csv_error(e, "per_step.csv", 1, "header", "missing column 'anees'");
    });
    let summary = summary_csv().replace("track_loss_pct", "loss");
    let d = study_dir(&per_step_csv(), Some(&summary));
    assert_fails_writing_nothing(d.path(), |e| {
        assert_csv_error(
            e,
            "summary.csv",
            1,
            "header",
            "missing column 'track_loss_pct'",
        );
    });
}

/// `per_step_csv()` with line `line` (1-based, header = 1) edited by `f`.
fn edit_line(line: usize, f: impl Fn(&str) -> String) -> String {
    per_step_csv()
        .lines()
        .enumerate()
        .map(|(i, l)| if i + 1 == line { f(l) } else { l.to_string() })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Replaces field `k` (0-based) of a CSV line.
fn set_field(l: &str, k: usize, v: &str) -> String {
    let mut f: Vec<&str> = l.split(',').collect();
    f[k] = v;
    f.join(",")
}

#[test]
fn a_malformed_value_is_a_csv_error_naming_line_and_column() {
    // Columns: step,sensor,filter,t_s,rmse_vel_mps,runs_kept,rmse_pos_m,pcrlb_pos_m,anees
    let cases: [(usize, usize, &str, &str, &str); 6] = [
        (5, 6, "abc", "rmse_pos_m", "not a number: 'abc'"),
        (7, 7, "-3", "pcrlb_pos_m", "finite number >= 0"),
        (9, 8, "inf", "anees", "finite number >= 0"),
        (11, 5, "2.5", "runs_kept", "not a whole number"),
        (13, 3, "", "t_s", "not a number"),
        (15, 2, "", "filter", "empty"),
    ];
    for (line, field, value, col, needle) in cases {
        let d = study_dir(
            &edit_line(line, |l| set_field(l, field, value)),
            Some(&summary_csv()),
        );
        assert_fails_writing_nothing(d.path(), |e| {
            assert_csv_error(e, "per_step.csv", line as u64, col, needle);
        });
    }
    // A row with too few fields.
    let d = study_dir(
        &edit_line(4, |_| "1,ship".to_string()),
        Some(&summary_csv()),
    );
    assert_fails_writing_nothing(d.path(), |e| {
        assert_csv_error(e, "per_step.csv", 4, "row", "")
    });
    // Times out of order within one filter x sensor model.
    let d = study_dir(
        &edit_line(6, |l| set_field(l, 3, "0")),
        Some(&summary_csv()),
    );
    assert_fails_writing_nothing(d.path(), |e| {
        assert_csv_error(e, "per_step.csv", 6, "t_s", "must increase");
    });
    // No data rows.
    let d = study_dir(
        "filter,sensor,t_s,runs_kept,rmse_pos_m,pcrlb_pos_m,anees\n",
        Some(&summary_csv()),
    );
    assert_fails_writing_nothing(d.path(), |e| {
        assert_csv_error(e, "per_step.csv", 2, "row", "no data rows");
    });
}

#[test]
fn a_pair_without_its_summary_row_is_an_error() {
    let summary: String = summary_csv()
        .lines()
        .filter(|l| !l.starts_with("ukf,wake"))
        .collect::<Vec<_>>()
        .join("\n");
    let d = study_dir(&per_step_csv(), Some(&summary));
    // ukf/wake's first row: header + 3 x 30 (ekf) + 30 (ukf ship) + 1.
    assert_fails_writing_nothing(d.path(), |e| {
        assert_csv_error(
            e,
            "per_step.csv",
            (1 + 4 * STEPS + 1) as u64,
            "filter,sensor",
            "filter 'ukf', sensor 'wake' has no row in",
        );
    });
    let summary = summary_csv().replace("ekf,cable,100,2,2.0", "ekf,cable,100,200,2.0");
    let d = study_dir(&per_step_csv(), Some(&summary));
    assert_fails_writing_nothing(d.path(), |e| {
        assert_csv_error(
            e,
            "summary.csv",
            4,
            "runs_lost",
            "200 runs lost of only 100",
        );
    });
}

// ----------------------------------------------------------------------------------------
// The command line.

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_towed-tma"))
}

#[test]
fn cli_plot_study_of_a_missing_directory_exits_2_writing_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("s.svg");
    let o = bin()
        .args(["plot", "study"])
        .arg(d.path().join("nowhere"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("nowhere"), "{err}");
    assert!(!out.exists());
}

#[test]
fn cli_plot_engagement_and_study_write_svgs() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("e.svg");
    let o = bin()
        .args(["plot", "engagement", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        svg,
        paper_engagement().to_svg().unwrap(),
        "the CLI draws the library's picture"
    );

    let s = study_dir(&per_step_csv(), Some(&summary_csv()));
    let o = bin()
        .args(["plot", "study"])
        .arg(s.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    parse(&std::fs::read_to_string(s.path().join("study.svg")).unwrap());
}
