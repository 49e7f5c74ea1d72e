//! The manoeuvre planner: convex programs against brute force, constraints, the A/D
//! criteria, and the paper engagement.
//!
//! `cargo test --release --test planner -- --nocapture` prints the measured numbers.

use nalgebra::{Matrix4, Vector2, Vector4};
use proptest::prelude::*;

use towed_tma::Error;
use towed_tma::planner::constraints::check_times;
use towed_tma::planner::design::{
    DForm, best_candidate, mixture_value, relaxed_design, relaxed_design_all,
};
use towed_tma::planner::information::{ArraySample, WeightModel, information};
use towed_tma::planner::rhc::{HeadingModel, RhcSettings, plan_headings};
use towed_tma::planner::{
    Aggregate, Criterion, Estimate, Objective, Outcome, Planner, Violation, legs_before,
    prior_estimate,
};
use towed_tma::scenario::{LegSpec, PlannerSpec, Scenario};
use towed_tma::sensor::{SensorModel, model_poses};
use towed_tma::ship::{Schedule, Trajectory, TurnDirection};
use towed_tma::units;

/// The paper scenario with the planner's default settings (decision at 12 min, before the
/// turn): the planner's own checks are made on this decision; `scenarios/paper.toml` itself
/// decides at 18 min (see its `[planner]` table).
fn paper_12min() -> Scenario {
    let mut sc = Scenario::paper();
    sc.planner = None;
    sc
}

// ----------------------------------------------------------------------------------------
// Fixtures

/// The estimate a tracker would have at `t_d` in the paper engagement, built with the
/// literature's prior formulas (docs/tracking.md, *The prior*) as a stand-in for a filter:
/// the true bearing
/// from the array (the tracker's cable model, here the truth's), bearing sd 1.5/sqrt(12) deg
/// (twelve bearings), the true range with the prior's 2 km sd (range is unobservable before
/// the turn), 4 kn +- 2 kn, course pointing at the sensor (bearing + 180) +- 52 deg.
fn paper_estimate(sc: &Scenario, t_d: f64) -> Estimate {
    let tg = sc.target.as_ref().unwrap();
    let v = units::velocity_from_nautical(units::knots_to_mps(tg.speed_kn), tg.course_deg);
    let p = Vector2::new(tg.x_m, tg.y_m) + v * t_d;
    let ship = sc.schedule().unwrap();
    let poses = model_poses(
        SensorModel::Cable,
        sc.sensor_spec().unwrap().mount,
        &sc.tracker_cable_model().unwrap(),
        &ship,
        &[0.0, t_d],
        &sc.tracker_integrator_settings(),
    )
    .unwrap();
    let s = poses[1].position;
    let d = p - s;
    let brg = units::math_rad_to_nautical_deg(d.y.atan2(d.x));
    prior_estimate(
        t_d,
        s,
        brg,
        1.5 / 12f64.sqrt(),
        d.norm(),
        2000.0,
        4.0,
        2.0,
        units::wrap_deg_360(brg + 180.0),
        180.0 / 12f64.sqrt(),
    )
}

fn planner_with(sc: &Scenario, f: impl FnOnce(&mut PlannerSpec)) -> Planner {
    let mut spec = sc.planner_spec();
    f(&mut spec);
    Planner::with_spec(sc, spec).unwrap()
}

/// Information of straight legs of a sensor (10 bearings a minute apart at 2.5 m/s on
/// heading `hdg`, from the origin) about a target near (4000, 1000): a small, realistic
/// design instance without any cable.
fn leg_information(x: &Vector4<f64>, hdg: f64, bend: f64) -> Matrix4<f64> {
    let wm = WeightModel {
        bend_scale: 0.17,
        endfire_floor: 0.05,
    };
    let samples: Vec<ArraySample> = (1..=10)
        .map(|k| {
            let t = 60.0 * k as f64;
            ArraySample {
                t,
                cg: units::unit(hdg) * (2.5 * t),
                heading: hdg,
                bend,
            }
        })
        .collect();
    information(x, 0.0, &samples, &wm, units::deg_to_rad(1.5))
}

fn synthetic(n: usize, hyps: usize) -> (Objective, Vec<Vec<Matrix4<f64>>>) {
    let cov = Matrix4::from_diagonal(&Vector4::new(1500f64.powi(2), 1000f64.powi(2), 1.0, 1.0));
    let base = Vector4::new(4000.0, 1000.0, -1.3, -1.6);
    let states: Vec<Vector4<f64>> = (0..hyps).map(|h| base * (0.7 + 0.3 * h as f64)).collect();
    let weights: Vec<f64> = match hyps {
        1 => vec![1.0],
        2 => vec![0.5, 0.5],
        _ => vec![1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0],
    };
    let incs = (0..n)
        .map(|i| {
            let hdg = -2.0 + 1.3 * i as f64;
            let bend = 0.05 * (i % 3) as f64;
            states
                .iter()
                .map(|x| leg_information(x, hdg, bend))
                .collect()
        })
        .collect();
    let obj = Objective::new(&cov, 900.0, &weights, Criterion::A, Aggregate::Average).unwrap();
    (obj, incs)
}

fn with(
    obj: &Objective,
    criterion: Criterion,
    aggregate: Aggregate,
    cov: &Matrix4<f64>,
) -> Objective {
    Objective::new(cov, 900.0, obj.hypothesis_weights(), criterion, aggregate).unwrap()
}

/// Every point of the simplex grid with spacing 1/m in n dimensions.
fn simplex_grid(n: usize, m: usize, f: &mut impl FnMut(&[f64])) {
    fn rec(k: usize, left: usize, m: usize, w: &mut Vec<f64>, f: &mut impl FnMut(&[f64])) {
        if k == w.len() - 1 {
            w[k] = left as f64 / m as f64;
            f(w);
            return;
        }
        for i in 0..=left {
            w[k] = i as f64 / m as f64;
            rec(k + 1, left - i, m, w, f);
        }
    }
    let mut w = vec![0.0; n];
    rec(0, m, m, &mut w, f);
}

/// The grid point nearest to `w` (largest-remainder rounding to multiples of 1/m).
fn round_to_grid(w: &[f64], m: usize) -> Vec<f64> {
    let scaled: Vec<f64> = w.iter().map(|v| v * m as f64).collect();
    let mut fl: Vec<usize> = scaled.iter().map(|v| v.floor() as usize).collect();
    let left = m - fl.iter().sum::<usize>();
    let mut order: Vec<usize> = (0..w.len()).collect();
    order.sort_by(|&a, &b| {
        (scaled[b] - scaled[b].floor()).total_cmp(&(scaled[a] - scaled[a].floor()))
    });
    for &i in order.iter().take(left) {
        fl[i] += 1;
    }
    fl.iter().map(|&v| v as f64 / m as f64).collect()
}

// ----------------------------------------------------------------------------------------
// Convex programs against brute force

#[test]
fn relaxed_designs_match_a_grid_over_the_simplex() {
    let cov = Matrix4::from_diagonal(&Vector4::new(1500f64.powi(2), 1000f64.powi(2), 1.0, 1.0));
    // (N, grid divisions m): 20301, 45526 and 46376 grid points.
    for (n, m) in [(3usize, 200usize), (4, 64), (5, 30)] {
        for hyps in [1usize, 3] {
            let (obj0, incs) = synthetic(n, hyps);
            for (criterion, aggregate) in [
                (Criterion::A, Aggregate::Average),
                (Criterion::D, Aggregate::Average),
                (Criterion::A, Aggregate::WorstCase),
                (Criterion::D, Aggregate::WorstCase),
            ] {
                if hyps == 1 && aggregate == Aggregate::WorstCase {
                    continue;
                }
                let obj = with(&obj0, criterion, aggregate, &cov);
                let forms: &[DForm] = match criterion {
                    Criterion::A => &[DForm::Auto],
                    Criterion::D => &[DForm::Exponential, DForm::PowerCone, DForm::Auto],
                };
                let mut grid_best = (f64::INFINITY, Vec::new());
                simplex_grid(n, m, &mut |w| {
                    let v = mixture_value(&obj, &incs, w);
                    if v < grid_best.0 {
                        grid_best = (v, w.to_vec());
                    }
                });
                let mut solved = Vec::new();
                for &form in forms {
                    let d = relaxed_design_all(&obj, &incs, form).unwrap();
                    if form != DForm::Auto && !d.outcome.is_solved() {
                        eprintln!(
                            "  N={n} H={hyps} {criterion:?} {aggregate:?} {form:?}: {:?}",
                            d.outcome
                        );
                        continue;
                    }
                    assert_eq!(
                        d.outcome,
                        Outcome::Solved,
                        "{criterion:?} {aggregate:?} {form:?}"
                    );
                    let w = d.weights.clone().unwrap();
                    // The solver's optimum is at least as good as every grid point (up to its
                    // tolerance, 1e-7 of the scale) ...
                    let scale = grid_best.0.abs().max(1.0);
                    assert!(
                        d.value <= grid_best.0 + 1e-7 * scale,
                        "N={n} {criterion:?} {aggregate:?} {form:?}: solver {} > grid {}",
                        d.value,
                        grid_best.0
                    );
                    // ... and the grid's best is within the grid's resolution of it: no worse
                    // than the grid point nearest the solver's weights.
                    let resolution = mixture_value(&obj, &incs, &round_to_grid(&w, m)) - d.value;
                    assert!(grid_best.0 - d.value <= resolution + 1e-9 * scale);
                    let dw = w
                        .iter()
                        .zip(&grid_best.1)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max);
                    eprintln!(
                        "N={n} H={hyps} {criterion:?} {aggregate:?} {form:?}: solver {:.9e}, grid {:.9e} \
                         (grid - solver {:.2e}, resolution {:.2e}), max |w - w_grid| {dw:.4} \
                         (grid step {:.4}), gap {:.1e}",
                        d.value,
                        grid_best.0,
                        grid_best.0 - d.value,
                        resolution,
                        1.0 / m as f64,
                        d.gap
                    );
                    solved.push(w);
                }
                // The D forms give the same design.
                for w in &solved[1..] {
                    let dv = mixture_value(&obj, &incs, w) - mixture_value(&obj, &incs, &solved[0]);
                    assert!(
                        dv.abs() < 1e-6 * grid_best.0.abs().max(1.0),
                        "forms disagree: {dv}"
                    );
                }
            }
        }
    }
}

#[test]
fn column_generation_matches_the_full_program_on_the_paper_candidates() {
    let sc = paper_12min();
    let est = paper_estimate(&sc, 720.0);
    for criterion in [Criterion::A, Criterion::D] {
        let pl = planner_with(&sc, |s| s.criterion = criterion);
        let set = pl.evaluate(&est).unwrap();
        let incs: Vec<Vec<Matrix4<f64>>> = set
            .candidates
            .iter()
            .filter(|c| c.violation.is_none())
            .map(|c| c.evaluation.information.clone())
            .collect();
        let cg = relaxed_design(&set.objective, &incs, DForm::Auto).unwrap();
        assert_eq!(cg.outcome, Outcome::Solved, "{criterion:?}");
        let best = best_candidate(&set.objective, &incs).unwrap();
        let single = set.objective.value(&incs[best]);
        // The relaxation is a lower bound on every single candidate.
        assert!(cg.value <= single);
        let full = relaxed_design_all(&set.objective, &incs, DForm::Auto).unwrap();
        eprintln!(
            "{criterion:?}: N = {}, column generation {} rounds (largest program {} variables, \
             {} rows): {:.6e} (certified gap {:.1e}); one program: {:?} {:.6e}; best single \
             candidate {:.6e}",
            incs.len(),
            cg.rounds,
            cg.variables,
            cg.rows,
            cg.value,
            cg.gap,
            full.outcome,
            full.value,
            single
        );
        if full.outcome.is_solved() {
            let tol = match criterion {
                Criterion::A => 1e-4 * cg.value,
                Criterion::D => 1e-5,
            };
            assert!((full.value - cg.value).abs() <= tol.abs());
        }
    }
}

#[test]
fn receding_horizon_qp_matches_enumeration_of_its_box() {
    // One QP of the iteration (the paper at the held course, H = 10, trust region = the
    // turn-rate box) against the 3^10 corners and centre points of the box: for a convex
    // QP every grid point that is feasible is no better than the optimum.
    let sc = paper_12min();
    let est = paper_estimate(&sc, 720.0);
    let pl = Planner::from_scenario(&sc).unwrap();
    let settings = RhcSettings {
        steps: 10,
        ..RhcSettings::default()
    };
    let model = HeadingModel::new(&pl, &est, &settings).unwrap();
    let h = model.steps();
    let dmax = model.max_increment();
    let qp = model.qp(&vec![0.0; h], dmax);
    let (outcome, d) = qp.solve().unwrap();
    assert_eq!(outcome, Outcome::Solved);
    assert!(qp.infeasibility(&d) < 1e-7);
    let opt = qp.objective(&d);
    let mut best = f64::INFINITY;
    let mut feasible = 0;
    for code in 0..3usize.pow(h as u32) {
        let mut c = code;
        let x: Vec<f64> = (0..h)
            .map(|_| {
                let v = (c % 3) as f64 - 1.0;
                c /= 3;
                v * dmax
            })
            .collect();
        if qp.infeasibility(&x) <= 0.0 {
            feasible += 1;
            best = best.min(qp.objective(&x));
        }
    }
    eprintln!("QP optimum {opt:.6e}, best of {feasible} feasible grid points {best:.6e}");
    assert!(feasible > 0);
    assert!(opt <= best + 1e-7 * best.abs().max(1e-3));
}

#[test]
fn sequential_convex_program_beats_a_coarse_heading_grid() {
    // The nonlinear problem (merit F over H = 10 increments) enumerated on the coarse grid
    // delta_k in {-max, 0, +max}: the SCP's converged plan is at least as good as the best
    // feasible grid profile.
    let sc = paper_12min();
    let est = paper_estimate(&sc, 720.0);
    let pl = Planner::from_scenario(&sc).unwrap();
    let settings = RhcSettings {
        steps: 10,
        ..RhcSettings::default()
    };
    let model = HeadingModel::new(&pl, &est, &settings).unwrap();
    let h = model.steps();
    let dmax = model.max_increment();
    let mut best = (f64::INFINITY, Vec::new());
    for code in 0..3usize.pow(h as u32) {
        let mut c = code;
        let x: Vec<f64> = (0..h)
            .map(|_| {
                let v = (c % 3) as f64 - 1.0;
                c /= 3;
                v * dmax
            })
            .collect();
        let f = model.merit(&x);
        if f < best.0 && model.violation(&x) == 0.0 {
            best = (f, x);
        }
    }
    let plan = plan_headings(&pl, &est, &settings).unwrap();
    assert_eq!(plan.outcome, Outcome::Solved);
    let grid_courses: Vec<f64> = {
        let mut c = 140.0;
        best.1
            .iter()
            .map(|d| {
                c = units::wrap_deg_360(c - units::rad_to_deg(*d));
                c.round()
            })
            .collect()
    };
    eprintln!(
        "SCP merit {:.6} ({} QPs, bound {:.1} m wake model / {:.1?} m cable model), courses {:?}; \
         best coarse-grid merit {:.6}, courses {:?}",
        plan.merit,
        plan.qps,
        plan.bound_m,
        plan.cable_bound_m,
        plan.courses_deg
            .iter()
            .map(|c| c.round())
            .collect::<Vec<_>>(),
        best.0,
        grid_courses
    );
    assert!(plan.merit <= best.0 + 1e-6, "{} > {}", plan.merit, best.0);
}

// ----------------------------------------------------------------------------------------
// Constraints

#[test]
fn infeasible_constraint_sets_are_reported_as_infeasible() {
    let sc = paper_12min();
    let est = paper_estimate(&sc, 720.0);
    let ship = sc.schedule().unwrap().state(720.0).pos;
    let range_now = (ship - Vector2::new(est.mean[0], est.mean[1])).norm();
    // Keep-out larger than the current range.
    let pl = planner_with(&sc, |s| s.keep_out_m = range_now + 100.0);
    let d = pl.plan(&est).unwrap();
    assert_eq!(d.outcome, Outcome::Infeasible);
    assert!(d.plan.is_none());
    assert_eq!(d.feasible, 0);
    assert_eq!(d.rejected.keep_out, d.candidates);
    let r = plan_headings(&pl, &est, &RhcSettings::default()).unwrap();
    assert_eq!(r.outcome, Outcome::Infeasible);
    assert!(r.legs().is_empty());
    // A sea room around the ship too small for any turn (a 400 m square: every candidate
    // leaves it within 100 s).
    let sq: Vec<[f64; 2]> = [
        (-200.0, -200.0),
        (200.0, -200.0),
        (200.0, 200.0),
        (-200.0, 200.0),
    ]
    .iter()
    .map(|(x, y)| [ship.x + x, ship.y + y])
    .collect();
    let pl = planner_with(&sc, |s| s.sea_room_m = Some(sq));
    let d = pl.plan(&est).unwrap();
    assert_eq!(d.outcome, Outcome::Infeasible);
    assert!(d.plan.is_none());
    // (A candidate counts once, at its first violation: some already break the keep-out.)
    assert_eq!(d.feasible, 0);
    assert_eq!(d.rejected.sea_room + d.rejected.keep_out, d.candidates);
    assert!(d.rejected.sea_room > 0);
    let r = plan_headings(&pl, &est, &RhcSettings::default()).unwrap();
    assert_eq!(r.outcome, Outcome::Infeasible);
}

/// Independent check of a flown schedule against the constraints at the planner's check
/// times (every 10 s and every sample from the decision to the end, where the planner
/// guarantees them), with the polygon test written from the vertices.
fn check_schedule(
    ship: &Schedule,
    spec: &PlannerSpec,
    est: &Estimate,
    t_d: f64,
    pl: &Planner,
) -> Result<(), String> {
    for t in check_times(t_d, pl.end_time(), pl.sample_times_all()) {
        let p = ship.state(t).pos;
        let m = Vector2::new(est.mean[0], est.mean[1])
            + Vector2::new(est.mean[2], est.mean[3]) * (t - t_d);
        let r = (p - m).norm();
        if r < spec.keep_out_m {
            return Err(format!("t = {t}: range {r} < keep-out {}", spec.keep_out_m));
        }
        if let Some(v) = &spec.sea_room_m {
            let n = v.len();
            let area: f64 = (0..n)
                .map(|i| v[i][0] * v[(i + 1) % n][1] - v[(i + 1) % n][0] * v[i][1])
                .sum();
            for i in 0..n {
                let (a, b) = (v[i], v[(i + 1) % n]);
                let cross = (b[0] - a[0]) * (p.y - a[1]) - (b[1] - a[1]) * (p.x - a[0]);
                // Inside is to the left of every edge of a counter-clockwise polygon.
                if cross * area.signum() < -1e-9 {
                    return Err(format!("t = {t}: outside the sea room (edge {i})"));
                }
            }
        }
    }
    Ok(())
}

/// A random estimate and constraint set around the paper's ship at `t_d`.
#[allow(clippy::too_many_arguments)]
fn random_case(
    t_d: f64,
    bearing: f64,
    range: f64,
    range_sd: f64,
    speed: f64,
    course: f64,
    keep_out: f64,
    room: Option<(f64, f64, f64, f64, f64)>,
    max_rate: f64,
) -> (Scenario, PlannerSpec, Estimate) {
    let sc = paper_12min();
    let ship = sc.schedule().unwrap();
    let p_d = ship.state(t_d).pos;
    let sensor = p_d - units::unit(ship.state(t_d).course_math()) * 850.0;
    let est = prior_estimate(
        t_d, sensor, bearing, 0.5, range, range_sd, speed, 2.0, course, 40.0,
    );
    let sea_room = room.map(|(a, b, rot, ox, oy)| {
        // A rotated rectangle containing the ship at t_d.
        let c = p_d + Vector2::new(ox * a * 0.8, oy * b * 0.8);
        let (s, co) = rot.sin_cos();
        [(-a, -b), (a, -b), (a, b), (-a, b)]
            .iter()
            .map(|&(x, y)| [c.x + co * x - s * y, c.y + s * x + co * y])
            .collect::<Vec<_>>()
    });
    let mut spec = sc.planner_spec();
    spec.decision_time_s = t_d;
    spec.keep_out_m = keep_out;
    spec.sea_room_m = sea_room;
    spec.max_turn_rate_deg_per_min = max_rate;
    spec.course_step_deg = 30.0;
    spec.start_window_s = 120.0;
    (sc, spec, est)
}

/// Flies `legs` from t = 0 and checks the plan re-uses the scenario's track before `t_d`.
fn fly(sc: &Scenario, legs: &[LegSpec], t_d: f64) -> Result<Schedule, String> {
    let mut s2 = sc.clone();
    s2.ship.legs = legs.to_vec();
    s2.validate().map_err(|e| e.to_string())?;
    let flown = s2.schedule().unwrap();
    let own = sc.schedule().unwrap();
    for k in 0..=10 {
        let t = t_d * k as f64 / 10.0;
        if (flown.state(t).pos - own.state(t).pos).norm() > 1e-6 {
            return Err(format!(
                "the plan departs from the scenario's track at t = {t}"
            ));
        }
    }
    Ok(flown)
}

proptest! {
    #![proptest_config(ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::with_cases(64)
    })]

    #[test]
    fn every_returned_plan_satisfies_every_constraint(
        t_d in prop::sample::select(vec![600.0, 720.0, 840.0]),
        bearing in 0.0..360.0f64,
        range in 1200.0..8000.0f64,
        range_sd in 200.0..3000.0f64,
        speed in 0.5..8.0f64,
        course in 0.0..360.0f64,
        keep_out in 0.0..2500.0f64,
        room in prop::option::of((500.0..6000.0f64, 500.0..6000.0f64, -0.9..0.9f64, -1.0..1.0f64, -1.0..1.0f64)),
        max_rate in 10.0..40.0f64,
    ) {
        let (sc, spec, est) =
            random_case(t_d, bearing, range, range_sd, speed, course, keep_out, room, max_rate);
        let pl = Planner::with_spec(&sc, spec.clone()).unwrap();
        let d = pl.plan(&est).unwrap();
        eprintln!("enumeration case: {:?}, {} of {} feasible", d.outcome, d.feasible, d.candidates);
        prop_assert_eq!(d.plan.is_some(), d.outcome == Outcome::Solved);
        if let Some(plan) = &d.plan {
            let m = plan.manoeuvre;
            prop_assert!(m.rate_deg_per_min <= max_rate * (1.0 + 1e-12));
            prop_assert!(m.start_s >= t_d && m.start_s <= t_d + spec.start_window_s + 1e-9);
            let flown = fly(&sc, plan.legs(), t_d).map_err(TestCaseError::fail)?;
            check_schedule(&flown, &spec, &est, t_d, &pl).map_err(TestCaseError::fail)?;
            prop_assert!(plan.bound_m.is_finite() && plan.bound_m > 0.0);
        } else {
            prop_assert_eq!(d.feasible, 0);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::with_cases(8)
    })]

    #[test]
    fn every_receding_horizon_plan_satisfies_every_constraint(
        bearing in 0.0..360.0f64,
        range in 1500.0..8000.0f64,
        speed in 0.5..8.0f64,
        course in 0.0..360.0f64,
        keep_out in 0.0..2000.0f64,
        room in prop::option::of((1500.0..6000.0f64, 1500.0..6000.0f64, -0.9..0.9f64, -1.0..1.0f64, -1.0..1.0f64)),
        max_rate in 10.0..40.0f64,
    ) {
        let (sc, spec, est) =
            random_case(720.0, bearing, range, 1500.0, speed, course, keep_out, room, max_rate);
        let pl = Planner::with_spec(&sc, spec.clone()).unwrap();
        let plan = plan_headings(&pl, &est, &RhcSettings { steps: 12, ..RhcSettings::default() })
            .unwrap();
        eprintln!("rhc case: {:?}, {} QPs", plan.outcome, plan.qps);
        if plan.outcome == Outcome::Solved {
            for r in &plan.rates_deg_per_min {
                prop_assert!(r.abs() <= max_rate * (1.0 + 1e-9));
            }
            let flown = fly(&sc, plan.legs(), 720.0).map_err(TestCaseError::fail)?;
            check_schedule(&flown, &spec, &est, 720.0, &pl).map_err(TestCaseError::fail)?;
        } else {
            prop_assert!(plan.legs().is_empty());
        }
    }
}

// ----------------------------------------------------------------------------------------
// Criteria

#[test]
fn a_and_d_optimal_criteria_can_pick_different_candidates() {
    // Constructed: unit prior, the bound taken at the reference time (T = 0). Candidate 0
    // brings much velocity information and none about position; candidate 1 a little
    // position information. D (log det) prefers 0: log det = 2 log 101 against 2 log 4;
    // A on the position block prefers 1: trace = 2 against 2/4.
    let cov = Matrix4::identity();
    let incs = vec![
        vec![Matrix4::from_diagonal(&Vector4::new(
            0.0, 0.0, 100.0, 100.0,
        ))],
        vec![Matrix4::from_diagonal(&Vector4::new(3.0, 3.0, 0.0, 0.0))],
    ];
    let a = Objective::new(&cov, 0.0, &[1.0], Criterion::A, Aggregate::Average).unwrap();
    let d = Objective::new(&cov, 0.0, &[1.0], Criterion::D, Aggregate::Average).unwrap();
    assert_eq!(best_candidate(&a, &incs), Some(1));
    assert_eq!(best_candidate(&d, &incs), Some(0));
    assert!((a.bound_m(&incs[1]) - 0.5f64.sqrt()).abs() < 1e-12);
    assert!((a.bound_m(&incs[0]) - 2f64.sqrt()).abs() < 1e-12);

    // And on the paper engagement with a tracker-like estimate.
    let sc = paper_12min();
    let est = paper_estimate(&sc, 720.0);
    let pa = planner_with(&sc, |s| s.criterion = Criterion::A)
        .plan(&est)
        .unwrap();
    let pd = planner_with(&sc, |s| s.criterion = Criterion::D)
        .plan(&est)
        .unwrap();
    let (pa, pd) = (pa.plan.unwrap(), pd.plan.unwrap());
    eprintln!("A plan: {:?}, bound {:.1} m", pa.manoeuvre, pa.bound_m);
    eprintln!("D plan: {:?}, bound {:.1} m", pd.manoeuvre, pd.bound_m);
    assert_ne!(pa.manoeuvre, pd.manoeuvre);
    // A minimises the position bound, so the D plan's is not smaller.
    assert!(pa.bound_m <= pd.bound_m);
}

// ----------------------------------------------------------------------------------------
// The paper engagement

#[test]
fn paper_plan_is_no_worse_than_the_scenarios_own_turn() {
    let sc = paper_12min();
    let est = paper_estimate(&sc, 720.0);
    let pl = Planner::from_scenario(&sc).unwrap();
    let set = pl.evaluate(&est).unwrap();
    assert!(
        set.canonical,
        "the paper's straight tow admits the symmetry shortcut"
    );
    let d = pl.decide(&set);
    assert_eq!(d.outcome, Outcome::Solved);
    let plan = d.plan.unwrap();
    let reference = plan.reference_bound_m.unwrap();
    eprintln!(
        "paper, decision at 720 s: {} candidates, {} feasible ({:?}); plan {:?}: bound {:.1} m; \
         scenario's 140 -> 20 deg port turn: {:.1} m; no further bearing: {:.1} m",
        d.candidates,
        d.feasible,
        d.rejected,
        plan.manoeuvre,
        plan.bound_m,
        reference,
        plan.prior_bound_m
    );
    assert!(plan.bound_m <= reference * (1.0 + 1e-9));
    assert!(plan.bound_m < 0.5 * plan.prior_bound_m);
    // The scenario's own turn is one of the candidates; the symmetry shortcut and the direct
    // integration of the reference agree on it.
    let own = set
        .candidates
        .iter()
        .find(|c| {
            c.manoeuvre.direction == TurnDirection::Port
                && (c.course_change_deg - 120.0).abs() < 1e-9
                && c.manoeuvre.rate_deg_per_min == 30.0
                && c.manoeuvre.start_s == 720.0
        })
        .unwrap();
    let rel = (own.evaluation.bound_m - reference).abs() / reference;
    eprintln!(
        "scenario's turn as a candidate (symmetry shortcut): {:.3} m, relative difference {rel:.1e}",
        own.evaluation.bound_m
    );
    assert!(rel < 1e-3);
    // The plan as [[ship.legs]].
    let mut flown = sc.clone();
    flown.ship.legs = plan.legs().to_vec();
    flown.validate().unwrap();
    assert!(matches!(plan.legs()[0], LegSpec::Hold { duration_s } if duration_s == 720.0));
}

#[test]
fn symmetry_shortcut_matches_direct_integration() {
    let sc = paper_12min();
    let est = paper_estimate(&sc, 720.0);
    let small = |s: &mut PlannerSpec| {
        s.course_step_deg = 60.0;
        s.start_window_s = 120.0;
    };
    let fast = planner_with(&sc, small).evaluate(&est).unwrap();
    let mut spec = sc.planner_spec();
    small(&mut spec);
    let slow = Planner::with_spec(&sc, spec)
        .unwrap()
        .with_symmetry(false)
        .evaluate(&est)
        .unwrap();
    assert!(fast.canonical && !slow.canonical);
    let (mut dp, mut dh, mut db, mut dbound) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (a, b) in fast.candidates.iter().zip(&slow.candidates) {
        assert_eq!(a.manoeuvre, b.manoeuvre);
        for (x, y) in a.evaluation.samples.iter().zip(&b.evaluation.samples) {
            dp = dp.max((x.cg - y.cg).norm());
            dh = dh.max(units::wrap_pi(x.heading - y.heading).abs());
            db = db.max((x.bend - y.bend).abs());
        }
        dbound =
            dbound.max((a.evaluation.bound_m - b.evaluation.bound_m).abs() / b.evaluation.bound_m);
    }
    eprintln!(
        "symmetry vs direct over {} candidates: CG {dp:.3} m, heading {:.2e} deg, bend {:.2e} deg, bound {dbound:.1e} relative",
        fast.candidates.len(),
        units::rad_to_deg(dh),
        units::rad_to_deg(db)
    );
    // Both integrate to rel/abs tolerance 1e-6 with different step sequences.
    assert!(dp < 0.5 && dh < 1e-3 && db < 1e-3 && dbound < 1e-3);
}

#[test]
fn coarse_planning_model_against_the_trackers_own() {
    // What the default planning discretisation (4 + 3 links) costs against the tracker's
    // 20 + 6 links, over every feasible candidate of the paper decision.
    let sc = paper_12min();
    let est = paper_estimate(&sc, 720.0);
    let coarse = Planner::from_scenario(&sc).unwrap();
    let fine = planner_with(&sc, |s| {
        s.cable_links = 20;
        s.array_links = 6;
    });
    let (a, b) = (coarse.evaluate(&est).unwrap(), fine.evaluate(&est).unwrap());
    let (mut worst, mut mean, mut n, mut dcg) = (0.0f64, 0.0, 0, 0.0f64);
    for (x, y) in a.candidates.iter().zip(&b.candidates) {
        if x.violation.is_none() {
            let r = (x.evaluation.bound_m - y.evaluation.bound_m).abs() / y.evaluation.bound_m;
            worst = worst.max(r);
            mean += r;
            n += 1;
            for (p, q) in x.evaluation.samples.iter().zip(&y.evaluation.samples) {
                dcg = dcg.max((p.cg - q.cg).norm());
            }
        }
    }
    let (pa, pb) = (
        coarse.decide(&a).plan.unwrap(),
        fine.decide(&b).plan.unwrap(),
    );
    eprintln!(
        "planning model 4+3 vs 20+6: bound differs by {:.1} % at most, {:.1} % on average over \
         {n} candidates; array CG by {dcg:.1} m at most; plans {:?} ({:.1} m) / {:?} ({:.1} m)",
        100.0 * worst,
        100.0 * mean / n as f64,
        pa.manoeuvre,
        pa.bound_m,
        pb.manoeuvre,
        pb.bound_m
    );
    assert_eq!(pa.manoeuvre, pb.manoeuvre);
    assert!(worst < 0.15);
}

// ----------------------------------------------------------------------------------------
// Plumbing

#[test]
fn legs_before_cuts_a_turn_in_progress() {
    let sc = paper_12min();
    // The paper's turn runs 720..960 s from 140 to 20 deg to port at 30 deg/min.
    let legs = legs_before(140.0, &sc.ship.legs, 840.0);
    assert_eq!(legs.len(), 2);
    assert_eq!(legs[0], LegSpec::Hold { duration_s: 720.0 });
    match legs[1] {
        LegSpec::Turn {
            to_course_deg,
            rate_deg_per_min,
            direction,
        } => {
            assert!((to_course_deg - 80.0).abs() < 1e-9);
            assert_eq!(rate_deg_per_min, 30.0);
            assert_eq!(direction, TurnDirection::Port);
        }
        _ => panic!("{legs:?}"),
    }
    assert_eq!(
        legs_before(140.0, &sc.ship.legs, 600.0),
        vec![LegSpec::Hold { duration_s: 600.0 }]
    );
    // After the legs end the last course is held.
    let l = legs_before(140.0, &sc.ship.legs, 1200.0);
    assert_eq!(l.last(), Some(&LegSpec::Hold { duration_s: 240.0 }));
    // Mid-turn decisions plan from the state reached (no symmetry shortcut: the array is
    // bent), and the plan flies the cut turn first.
    let est = paper_estimate(&sc, 840.0);
    let pl = planner_with(&sc, |s| {
        s.decision_time_s = 840.0;
        s.course_step_deg = 45.0;
        s.start_window_s = 60.0;
    });
    let set = pl.evaluate(&est).unwrap();
    assert!(!set.canonical);
    let plan = pl.decide(&set).plan.unwrap();
    assert_eq!(plan.legs()[..2], legs[..]);
}

#[test]
fn the_estimate_must_be_at_the_decision_time() {
    let sc = paper_12min();
    let mut est = paper_estimate(&sc, 720.0);
    est.time_s = 700.0;
    let e = Planner::from_scenario(&sc).unwrap().plan(&est).unwrap_err();
    assert!(e.to_string().contains("planner.decision_time_s"), "{e}");
    let mut est = paper_estimate(&sc, 720.0);
    est.cov[(0, 0)] = -1.0;
    let e = Planner::from_scenario(&sc).unwrap().plan(&est).unwrap_err();
    assert!(matches!(e, Error::NotPositiveDefinite { .. }), "{e}");
}

#[test]
fn hull_mounted_sensor_plans_without_a_cable() {
    let sc = Scenario::from_path(std::path::Path::new("scenarios/hull-benchmark.toml")).unwrap();
    let est = paper_estimate(&paper_12min(), 720.0);
    let d = Planner::from_scenario(&sc).unwrap().plan(&est).unwrap();
    let plan = d.plan.unwrap();
    assert!(plan.bound_m <= plan.reference_bound_m.unwrap() * (1.0 + 1e-9));
}

#[test]
fn planner_table_parses_validates_and_round_trips() {
    let text = format!(
        "{}\n[planner]\ndecision_time_s = 600.0\nkeep_out_m = 800.0\ncriterion = \"d\"\n\
         sea_room_m = [[-9000.0, -9000.0], [9000.0, -9000.0], [9000.0, 9000.0], [-9000.0, 9000.0]]\n",
        include_str!("../scenarios/hull-benchmark.toml")
    );
    let sc = Scenario::from_toml_str(&text, "test.toml").unwrap();
    let p = sc.planner_spec();
    assert_eq!(p.decision_time_s, 600.0);
    assert_eq!(p.criterion, Criterion::D);
    assert_eq!(p.hypotheses, 3);
    assert_eq!(p.sea_room_m.as_ref().unwrap().len(), 4);
    let again = Scenario::from_toml_str(&sc.to_toml(), "again.toml").unwrap();
    assert_eq!(again.planner, sc.planner);
    assert_eq!(paper_12min().planner_spec(), PlannerSpec::default());
    for (bad, field, needle) in [
        ("hypotheses = 2", "planner.hypotheses", "1, 3 or 5"),
        ("endfire_floor = 0.0", "planner.endfire_floor", "(0, 1]"),
        ("array_links = 1", "planner.array_links", "2..=1000"),
        ("start_step_s = 0.0", "planner.start_step_s", "> 0"),
        (
            "max_course_change_deg = 200.0",
            "planner.max_course_change_deg",
            "180",
        ),
        ("criterion = \"e\"", "planner.criterion", "unknown variant"),
        ("keep_out = 3.0", "planner", "unknown field"),
        (
            "sea_room_m = [[0.0, 0.0], [10.0, 0.0], [5.0, 2.0], [5.0, 10.0]]",
            "planner.sea_room_m",
            "convex",
        ),
    ] {
        let text = format!(
            "{}\n[planner]\n{bad}\n",
            include_str!("../scenarios/hull-benchmark.toml")
        );
        let e = Scenario::from_toml_str(&text, "test.toml").unwrap_err();
        let msg = e.to_string();
        assert!(e.is_input(), "{msg}");
        assert!(msg.contains(field) && msg.contains(needle), "{bad}: {msg}");
    }
    // The decision must leave samples to plan for.
    let text = format!(
        "{}\n[planner]\ndecision_time_s = 1740.0\n",
        include_str!("../scenarios/hull-benchmark.toml")
    );
    let sc = Scenario::from_toml_str(&text, "test.toml").unwrap();
    let e = Planner::from_scenario(&sc).unwrap_err();
    assert!(e.to_string().contains("planner.decision_time_s"), "{e}");
}

#[test]
fn violations_name_what_was_violated() {
    let sc = paper_12min();
    let est = paper_estimate(&sc, 720.0);
    let pl = planner_with(&sc, |s| s.keep_out_m = 2500.0);
    let set = pl.evaluate(&est).unwrap();
    let v = set
        .candidates
        .iter()
        .find_map(|c| match c.violation {
            Some(Violation::KeepOut { t_s, range_m }) => Some((t_s, range_m)),
            _ => None,
        })
        .unwrap();
    assert!(v.1 < 2500.0 && v.0 >= 720.0);
}

/// `towed-tma plan`: prints the choice beside the scenario's own manoeuvre, writes the plan
/// as a scenario that loads and flies, reports an infeasible constraint set as such (no plan,
/// exit 1) and a bad flag as bad input (exit 2).
#[test]
fn plan_command_end_to_end() {
    let bin = || std::process::Command::new(env!("CARGO_BIN_EXE_towed-tma"));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("planned.toml");
    let o = bin()
        .args(["plan", "--at", "12", "--write-scenario"])
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        text.contains("Chosen: turn to") && text.contains("the scenario's own manoeuvre"),
        "{text}"
    );
    let planned = Scenario::from_path(&out).unwrap();
    assert!(planned.schedule().is_ok());
    let o = bin()
        .args(["plan", "--keep-out-m", "100000"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no candidate satisfies every constraint"));
    for bad in [
        &["plan", "--at", "40"][..],
        &["plan", "--criterion", "e"][..],
        &["plan", "--max-turn-rate", "0"][..],
    ] {
        let o = bin().args(bad).output().unwrap();
        assert_eq!(
            o.status.code(),
            Some(2),
            "{bad:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
