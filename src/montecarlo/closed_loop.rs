//! The closed loop of a study with planning: see [`ClosedLoop`].

use crate::engagement::Engagement;
use crate::error::{Error, Result};
use crate::sensor::SensorModel;
use crate::tracking::Tracker;

type ManoeuvreKey = [u64; 4];

/// The closed loop of a study with planning: the planner (its candidate geometry computed
/// once and shared) and, per planned manoeuvre, the engagement along it (the truth cable and
/// the trackers' sensor models flown along the plan), cached: every run that chooses the same
/// manoeuvre reuses it, and the results do not depend on which run computed it first.
pub struct ClosedLoop {
    scenario: crate::scenario::Scenario,
    planner: crate::planner::Planner,
    /// The engagement along the scenario's own manoeuvre.
    keep: std::sync::Arc<Engagement>,
    cache: std::sync::Mutex<std::collections::HashMap<ManoeuvreKey, std::sync::Arc<Engagement>>>,
}

/// How one planned row of one run went.
pub(super) enum Planned {
    /// The ship flew this engagement's manoeuvre (a plan, or the scenario's own when no
    /// candidate beat it by the switch margin).
    Flew(std::sync::Arc<Engagement>),
    /// No feasible plan, or the tracker failed before the decision: the scenario's own
    /// manoeuvre, counted as a fallback.
    Fallback,
}

impl ClosedLoop {
    /// The closed loop of a scenario (its `[planner]` table or the defaults). A scenario
    /// whose `[truth_spread]` draws anything is refused: its per-run truth is defined along
    /// the scenario's own ship track, not along the plans.
    pub fn new(scenario: &crate::scenario::Scenario) -> Result<ClosedLoop> {
        if scenario.truth_spread.as_ref().is_some_and(|s| !s.is_zero()) {
            return Err(Error::invalid(
                &scenario.source.name,
                "truth_spread",
                "the closed loop (mc --plan) flies the planned ship tracks, along which no \
                 per-run truth is defined yet: set every spread of [truth_spread] to zero or \
                 remove the table to plan",
            ));
        }
        Ok(ClosedLoop {
            scenario: scenario.clone(),
            planner: crate::planner::Planner::from_scenario(scenario)?,
            keep: std::sync::Arc::new(Engagement::from_scenario(scenario)?),
            cache: Default::default(),
        })
    }

    /// The decision time, s.
    pub fn decision_time(&self) -> f64 {
        self.planner.spec().decision_time_s
    }

    /// The engagement along manoeuvre `m`.
    fn engagement_for(&self, m: &crate::planner::Manoeuvre) -> Result<std::sync::Arc<Engagement>> {
        let key = [
            m.direction as u64,
            m.new_course_deg.to_bits(),
            m.rate_deg_per_min.to_bits(),
            m.start_s.to_bits(),
        ];
        if let Some(e) = self
            .cache
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .get(&key)
        {
            return Ok(e.clone());
        }
        let schedule = self.planner.schedule_for(m)?;
        let geometry = crate::sensor::SensorGeometry::new(&self.scenario, &schedule)?;
        let e = std::sync::Arc::new(Engagement::with_geometry(&self.scenario, geometry)?);
        Ok(self
            .cache
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .entry(key)
            .or_insert(e)
            .clone())
    }

    /// Plans for one tracker of one run from its estimate at the decision time.
    pub(super) fn plan_for<R: rand::Rng + Clone>(
        &self,
        e: &Engagement,
        draw: &crate::engagement::RunDraw<R>,
        tracker: &dyn Tracker,
        sensor: SensorModel,
    ) -> Planned {
        let t_d = self.decision_time();
        let Ok(est) = e.estimate_at(draw, tracker, sensor, t_d) else {
            return Planned::Fallback;
        };
        let estimate = crate::planner::Estimate {
            time_s: t_d,
            mean: est.mean,
            cov: est.cov,
        };
        let Ok(decision) = self.planner.plan(&estimate) else {
            return Planned::Fallback;
        };
        let margin = self.planner.spec().switch_margin;
        match decision.plan {
            // Not enough predicted gain: keep the scenario's manoeuvre.
            Some(p)
                if p.reference_bound_m
                    .is_some_and(|r| p.bound_m > (1.0 - margin) * r) =>
            {
                Planned::Flew(self.keep.clone())
            }
            Some(p) => match self.engagement_for(&p.manoeuvre) {
                Ok(ep) => Planned::Flew(ep),
                Err(_) => Planned::Fallback,
            },
            None => Planned::Fallback,
        }
    }
}
