//! The engagement pictures: they parse as XML, contain the series they claim (found by
//! their `class`), keep equal axis scales, are byte-for-byte deterministic, draw the 3-D
//! cable's side view, and on a line array the ghost track of the mirror hypothesis.

mod svg;

use std::path::Path;

use nalgebra::Matrix2;
use svg::{El, estimates_on_target, paper_engagement, parse, series, texts};
use towed_tma::Error;
use towed_tma::report::plot::{Engagement, EngagementOptions};
use towed_tma::scenario::Scenario;

/// Pixels per axis unit along x and y, from the numeric tick labels of one panel.
fn pixels_per_unit(els: &[El], panel: &str) -> (f64, f64) {
    let ticks = |anchor: &str, coord: &str| -> Vec<(f64, f64)> {
        els.iter()
            .filter(|e| e.name == "text" && e.class_has("axes") && e.class_has(panel))
            .filter(|e| e.attr("text-anchor") == anchor && !e.attrs.contains_key("transform"))
            .filter_map(|e| Some((e.text.parse::<f64>().ok()?, e.attr(coord).parse().ok()?)))
            .collect()
    };
    let slope = |v: &[(f64, f64)]| {
        assert!(v.len() >= 3, "at least three tick labels: {v:?}");
        let (a, b) = (v[0], v[v.len() - 1]);
        (b.1 - a.1) / (b.0 - a.0)
    };
    let x = slope(&ticks("middle", "x"));
    let y = slope(&ticks("end", "y"));
    (x, y)
}

/// A 3-D cable gets the side view (depth against along-track distance) below the panels:
/// every snapshot's cable and array, the tow point at the ship's distance run and the tow
/// depth, the array at the settled depth before the turn; a planar cable has none.
#[test]
fn engagement_side_view_of_the_3d_cable() {
    let e = paper_engagement();
    let els = parse(&e.to_svg().unwrap());
    assert_eq!(series(&els, &["snapshot-cable", "side"]).len(), 16);
    assert_eq!(series(&els, &["snapshot-array", "side"]).len(), 16);
    let speed = towed_tma::units::knots_to_mps(5.0);
    for s in e.snapshots.iter().filter(|s| s.t_s < 720.0) {
        assert_eq!(s.side.len(), s.nodes.len());
        // Straight leg: the tow point at the distance run, 5 m deep; the array CG ~147 m
        // (the settled depth of `towed-tma steady`, 146.62 m; the CG is near node 23).
        assert!(
            (s.side[0].x - speed * s.t_s).abs() < 1e-6,
            "{:?}",
            s.side[0]
        );
        assert_eq!(s.side[0].y, 5.0);
        let tail = s.side.last().unwrap();
        assert!((tail.y - 154.73).abs() < 0.01, "tail depth {}", tail.y);
        assert!(
            (s.side[0].x - tail.x - 983.88).abs() < 0.01,
            "layback {}",
            s.side[0].x - tail.x
        );
    }
    let mut planar = Scenario::paper();
    planar.cable.dimensions = 2;
    let p = Engagement::from_scenario(&planar, &EngagementOptions::default()).unwrap();
    assert!(p.snapshots.iter().all(|s| s.side.is_empty()));
    let els = parse(&p.to_svg().unwrap());
    assert!(series(&els, &["side"]).is_empty());
}

#[test]
fn engagement_of_the_default_scenario_has_every_series() {
    let e = paper_engagement();
    assert!(e.zoom.is_some(), "the paper's turn gives a zoom window");
    let w = e.zoom.unwrap();
    assert_eq!(w.start_s, 720.0);
    assert_eq!(w.end_s, 960.0 + 480.0);
    let svg = e.to_svg().unwrap();
    let els = parse(&svg);

    // One path each in the overview, drawn whole.
    for class in ["ship-track", "cg-path", "wake-cg", "target-track"] {
        let s = series(&els, &[class, "overview"]);
        assert_eq!(s.len(), 1, "{class}");
        assert_eq!(s[0].name, "polyline");
        assert!(s[0].points() > 50, "{class}: {} points", s[0].points());
    }
    // Every 2 minutes over 30: 16 snapshots, each a cable and an array polyline.
    assert_eq!(e.snapshots.len(), 16);
    assert_eq!(series(&els, &["snapshot-cable", "overview"]).len(), 16);
    assert_eq!(series(&els, &["snapshot-array", "overview"]).len(), 16);
    // The zoom panel: the snapshots at 12, 14, ..., 24 min, and its own paths.
    let zoom_arrays = series(&els, &["snapshot-array", "zoom"]);
    assert_eq!(zoom_arrays.len(), 7);
    for class in ["ship-track", "cg-path", "wake-cg"] {
        assert!(
            !series(&els, &[class, "zoom"]).is_empty(),
            "{class} in zoom"
        );
    }
    assert_eq!(series(&els, &["time-label", "zoom"]).len(), 7);
    assert_eq!(series(&els, &["zoom-frame", "overview"]).len(), 1);
    // No estimates given: no ellipses.
    assert!(series(&els, &["ellipse"]).is_empty());
    assert!(series(&els, &["estimate-track"]).is_empty());

    // Colours: ship blue, cable-model CG green, wake-following CG orange.
    let stroke = |class: &str| {
        series(&els, &[class, "overview"])[0]
            .attr("stroke")
            .to_string()
    };
    assert_eq!(stroke("ship-track"), "#0072b2");
    assert_eq!(stroke("cg-path"), "#009e73");
    assert_eq!(stroke("wake-cg"), "#e69f00");

    // Words: units on the axes, the legend.
    let t = texts(&els);
    for needle in [
        "east (km)",
        "north (km)",
        "east (m)",
        "north (m)",
        "ship track (tow point)",
        "tow cable and array, every 2 min",
        "array CG, cable model",
        "array CG, wake-following model",
        "target track (nominal, constant velocity)",
        "ship, t = 0",
        "target, t = 0",
        "12 min",
    ] {
        assert!(t.contains(&needle), "missing text '{needle}'");
    }

    // North up and equal scales, read off the tick labels.
    for panel in ["overview", "zoom"] {
        let (px, py) = pixels_per_unit(&els, panel);
        assert!(px > 0.0, "{panel}: east to the right");
        assert!(py < 0.0, "{panel}: north up (SVG y grows downwards)");
        assert!(
            (px + py).abs() < 0.01 * px,
            "{panel}: equal scales, {px} vs {} px per unit",
            -py
        );
    }
}

#[test]
fn engagement_picture_is_deterministic() {
    let a = paper_engagement().to_svg().unwrap();
    let b = paper_engagement().to_svg().unwrap();
    assert_eq!(a, b);
    let e = paper_engagement();
    assert_eq!(e.to_svg().unwrap(), e.to_svg().unwrap());
}

#[test]
fn engagement_with_estimates_draws_them_with_their_ellipses() {
    let mut e = paper_engagement();
    e.estimates.push(estimates_on_target(&e, "ukf", "cable", 1));
    e.estimates.push(estimates_on_target(&e, "ekf", "ship", 3));
    let els = parse(&e.to_svg().unwrap());

    let ukf = series(&els, &["ellipse", "f-ukf", "s-cable", "overview"]);
    assert_eq!(ukf.len(), 10, "one closed ellipse per estimate");
    for el in &ukf {
        assert_eq!(el.name, "polyline");
        assert_eq!(el.attr("stroke"), "#009e73", "cable-model hue");
        assert!(!el.attr("stroke-dasharray").is_empty(), "UKF is dashed");
        let pts: Vec<&str> = el.attr("points").split_whitespace().collect();
        assert_eq!(pts.first(), pts.last(), "closed");
    }
    // Every third (0, 3, 6, 9).
    let ekf = series(&els, &["ellipse", "f-ekf", "s-ship", "overview"]);
    assert_eq!(ekf.len(), 4);
    assert!(ekf.iter().all(|el| el.attr("stroke") == "#0072b2"));
    assert!(
        ekf.iter()
            .all(|el| !el.attrs.contains_key("stroke-dasharray"))
    );

    let track = series(&els, &["estimate-track", "f-ukf", "s-cable", "overview"]);
    assert_eq!(track.len(), 1);
    assert_eq!(track[0].points(), 10);
    assert_eq!(
        series(&els, &["estimate-point", "f-ukf", "s-cable", "overview"]).len(),
        10
    );
    let t = texts(&els);
    assert!(t.contains(&"UKF, cable model: estimates, 2\u{3c3} ellipses"));
    assert!(t.contains(&"EKF, ship-mounted: estimates, 2\u{3c3} ellipses"));
    // The zoom panel is about the towed system: no estimates there.
    assert!(series(&els, &["ellipse", "zoom"]).is_empty());
    assert!(series(&els, &["estimate-track", "zoom"]).is_empty());
}

#[test]
fn engagement_rejects_undrawable_estimates_naming_the_field() {
    let mut e = paper_engagement();
    let mut s = estimates_on_target(&e, "ekf", "cable", 1);
    s.estimates[2].cov = Matrix2::new(1.0, 2.0, 2.0, 1.0);
    e.estimates.push(s);
    match e.to_svg() {
        Err(Error::Invalid { field, message, .. }) => {
            assert_eq!(field, "estimates[0].estimates[2]");
            assert!(message.contains("positive semi-definite"), "{message}");
        }
        other => panic!("expected Error::Invalid, got {other:?}"),
    }
    let mut e = paper_engagement();
    e.ship.t_s.pop();
    assert!(matches!(e.to_svg(), Err(Error::Invalid { field, .. }) if field == "ship"));
}

#[test]
fn an_engagement_without_target_or_zoom_draws_one_panel() {
    let mut e = paper_engagement();
    e.target = None;
    e.zoom = None;
    e.wake_cg = None;
    let els = parse(&e.to_svg().unwrap());
    assert_eq!(els[0].attr("width"), "1000");
    assert!(series(&els, &["zoom"]).is_empty());
    assert!(series(&els, &["target-track"]).is_empty());
    assert_eq!(series(&els, &["ship-track", "overview"]).len(), 1);
}

// ----------------------------------------------------------------------------------------
// The study picture.

/// `plot engagement` on a line-array scenario draws, for the drawn run, the mirror
/// (wrong-side) hypothesis of each tracker as a faded, finely dashed "ghost" polyline in
/// the overview, with its legend entry, beside the estimated track; a bearing scenario's
/// run has no ghost.
#[test]
fn a_line_array_run_draws_its_ghost_track_and_a_bearing_run_none() {
    use towed_tma::engagement::registry::builtin_tracker;
    use towed_tma::report::plot::run_estimates;
    use towed_tma::sensor::SensorModel;
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/paper-line-array.toml"
    );
    let sc = Scenario::from_path(Path::new(path)).unwrap();
    let mut e = Engagement::from_scenario(&sc, &EngagementOptions::default()).unwrap();
    let ekf = builtin_tracker("ekf", &sc).unwrap();
    let run = run_estimates(&sc, 1, 0, &[ekf.as_ref()], &[SensorModel::Cable]).unwrap();
    assert_eq!(run.ghosts.len(), 1);
    e.target = Some(run.truth);
    e.estimates = run.series;
    e.ghosts = run.ghosts;
    let els = parse(&e.to_svg().unwrap());
    let ghost = series(&els, &["ghost-track", "f-ekf", "s-cable", "overview"]);
    assert!(!ghost.is_empty(), "the ghost is drawn");
    for g in &ghost {
        assert_eq!(g.name, "polyline");
        assert_eq!(g.attr("stroke-dasharray"), "1 3");
        assert!(g.points() >= 2);
    }
    assert!(!series(&els, &["ghost-point", "f-ekf", "s-cable", "overview"]).is_empty());
    assert!(series(&els, &["ghost-track", "zoom"]).is_empty());
    assert_eq!(
        series(&els, &["estimate-track", "f-ekf", "s-cable", "overview"]).len(),
        1
    );
    let t = texts(&els);
    assert!(
        t.contains(&"EKF, cable model: mirror-side (ghost) hypothesis"),
        "{t:?}"
    );

    let paper = Scenario::paper();
    let ekf = builtin_tracker("ekf", &paper).unwrap();
    let run = run_estimates(&paper, 1, 0, &[ekf.as_ref()], &[SensorModel::Cable]).unwrap();
    assert!(run.ghosts.is_empty());
    let mut e = paper_engagement();
    e.estimates = run.series;
    e.ghosts = run.ghosts;
    let els = parse(&e.to_svg().unwrap());
    assert!(els.iter().all(|el| !el.class_has("ghost-track")));
    assert!(!texts(&els).iter().any(|t| t.contains("ghost")));
}
