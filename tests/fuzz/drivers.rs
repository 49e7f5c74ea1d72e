//! The fuzz harness's in-process drivers of the commands: each runs a case the way the
//! command does (the limit check first) and checks its outputs ([`super::finite`]).

use rand_chacha::ChaCha8Rng;
use towed_tma::cable::{self, TowModel};
use towed_tma::engagement::Engagement;
use towed_tma::limits;
use towed_tma::montecarlo::{self, StudyReport, StudySpec};
use towed_tma::planner::{Estimate, Planner};
use towed_tma::recorded::{self, PriorPins, RecordedBearings, SensorChoice};
use towed_tma::scenario::Scenario;
use towed_tma::sensor::SensorModel;
use towed_tma::{report, units};

use super::mutate::csv_cases;
use super::{Failures, finite, typed};

/// `simulate` and `steady` in process: the limit check, the track and its CSV.
pub fn simulate_and_steady(sc: &Scenario) -> std::result::Result<(), String> {
    let model = sc.chain_model();
    if let Some(ship) = typed(sc.trajectory())? {
        let v = ship.state(0.0).vel - sc.current();
        if let Some(st) = typed(cable::steady::steady_state(
            &model,
            v.norm(),
            units::STANDARD_GRAVITY,
        ))? {
            finite("steady table", &report::steady_table(&model, &st))?;
        }
        let work = sc.simulate_work(true, false);
        if limits::check(&work, false).is_ok() {
            if let Some(times) = typed(sc.try_output_times())? {
                let r = cable::array_track(
                    &model,
                    ship.as_ref(),
                    &times,
                    TowModel::Cable,
                    &sc.integrator_settings(),
                );
                if let Some(track) = typed(r)? {
                    steps_within_estimate(&work, &track, model.len())?;
                    let track = cable::ArrayTrack3::from_planar(&track, &vec![0.0; times.len()]);
                    finite("simulate csv", &report::simulate_csv(&track, false))?;
                }
            }
        }
    }
    Ok(())
}

/// How many times the estimate of the cable integration a case's real work may be: the
/// load-independent check that replaced the clock (a case whose integration the estimate
/// does not see, like the 1e9-m array that took 2.7 million steps for an estimated 1800,
/// fails it on any machine). The estimate is a lower bound; the shipped scenarios take
/// about 1.4 times it.
const STEPS_OVER_ESTIMATE: f64 = 100.0;

/// The integrator's link-steps (accepted steps x links) within [`STEPS_OVER_ESTIMATE`]
/// times the estimate `work` the case was admitted on.
fn steps_within_estimate(
    work: &[limits::Estimate],
    track: &cable::ArrayTrack,
    links: usize,
) -> std::result::Result<(), String> {
    let Some(est) = work.iter().find(|e| e.unit == "link-steps") else {
        return Ok(());
    };
    let steps = track.stats.map_or(0, |s| s.steps) as f64 * links as f64;
    if steps > STEPS_OVER_ESTIMATE * est.value {
        return Err(format!(
            "the integration took {steps:.3e} link-steps, over {STEPS_OVER_ESTIMATE} x the \
             estimate ({})",
            est.describe()
        ));
    }
    Ok(())
}

/// `mc --runs 2` in process (the default trackers and every sensor model): its table and
/// its CSVs.
pub fn mc_two_runs(sc: &Scenario, filters: &[&str]) -> std::result::Result<(), String> {
    let spec = StudySpec {
        seed: 1,
        runs: 0..2,
        filters: filters.iter().map(|s| s.to_string()).collect(),
        sensors: vec![SensorModel::Ship, SensorModel::Wake, SensorModel::Cable],
        plan: false,
    };
    if limits::check(&spec.work(sc), false).is_err() {
        return Ok(());
    }
    let Some(e) = typed(Engagement::from_scenario(sc))? else {
        return Ok(());
    };
    let Some(acc) = typed(montecarlo::run_study(&e, &spec, 1, &|_| {}))? else {
        return Ok(());
    };
    if let Some(r) = typed(StudyReport::new(&e, sc, &spec, acc))? {
        finite("mc table", &montecarlo::summary_table(&r))?;
        finite("summary.csv", &r.summary_csv())?;
        finite("per_step.csv", &r.per_step_csv())?;
    }
    Ok(())
}

/// `plan` in process: one run's estimate at the decision time and the plan from it.
pub fn plan(sc: &Scenario) -> std::result::Result<(), String> {
    if limits::check(&sc.engagement_work(), false).is_err() {
        return Ok(());
    }
    let spec = sc.planner_spec();
    let Some(planner) = typed(Planner::from_scenario(sc))? else {
        return Ok(());
    };
    let Some(e) = typed(Engagement::from_scenario(sc))? else {
        return Ok(());
    };
    let Some(draw) = typed(e.draw_run(1, 0))? else {
        return Ok(());
    };
    let Some(tr) = typed(e.builtin("ekf"))? else {
        return Ok(());
    };
    let r = e.estimate_at(&draw, tr, SensorModel::Cable, spec.decision_time_s);
    if let Some(est) = typed(r)? {
        let d = planner.plan(&Estimate {
            time_s: spec.decision_time_s,
            mean: est.mean,
            cov: est.cov,
        });
        if let Some(d) = typed(d)? {
            finite("plan", &format!("{d:?}"))?;
        }
    }
    Ok(())
}

/// `track`'s bearings file (with and without the recorded navigation and sensor columns),
/// mutated, parsed and tracked (EKF) against the embedded scenario.
pub fn check_bearings(fails: &mut Failures, name: &str, text: &str, rng: &mut ChaCha8Rng) -> usize {
    let sc = Scenario::paper();
    let e = Engagement::from_scenario(&sc).unwrap();
    let tracker = e.builtin("ekf").unwrap();
    let cases = csv_cases(text, 8, rng);
    for (i, c) in cases.iter().enumerate() {
        fails.run(&format!("{name}: {}", c.what), || {
            let Ok(text) = std::str::from_utf8(&c.bytes) else {
                return Ok(()); // read_to_string refuses it: an Io error
            };
            let Some(input) = typed(RecordedBearings::parse(text, name))? else {
                return Ok(());
            };
            if limits::check(&sc.recorded_work(&input.t), false).is_err() {
                return Ok(()); // `track` refuses it
            }
            let sensor = if input.sensor.is_some() {
                SensorChoice::Recorded
            } else if i % 8 == 0 {
                SensorChoice::Model(SensorModel::Cable) // `track`'s default, the costly one
            } else {
                SensorChoice::Model(SensorModel::Ship)
            };
            let r = recorded::track_recorded(&sc, &input, tracker, sensor, PriorPins::default());
            if let Some(t) = typed(r)? {
                finite("track csv", &recorded::track_csv(&t))?;
            }
            Ok(())
        });
    }
    cases.len()
}
