//! The work estimates a scenario implies ([`crate::limits`]): the cable integration and the
//! output of `simulate`, and the span of an engagement (the truth cable and the tracker's
//! own cable model simulated over the sensor's samples).
//!
//! Steps are estimated as the span over `min(step, 1 s)` (the step being `dt_s` for `rk4`
//! and the largest step `max_step_s` for the adaptive methods, which on the shipped
//! scenarios average about 1.4 steps per simulated second), plus one per output time (every
//! output time ends a step).

use super::{MethodName, Scenario};
use crate::limits::{self, Estimate, num};

/// Columns of `simulate`'s CSV before the node columns.
const SIMULATE_BASE_COLUMNS: f64 = 11.0;

impl Scenario {
    /// Links of the truth cable (every section).
    pub fn truth_links(&self) -> f64 {
        self.cable.sections.iter().map(|s| s.links as f64).sum()
    }

    /// Links of the tracker's own cable model.
    pub fn tracker_links(&self) -> f64 {
        self.tracker_cable()
            .sections
            .iter()
            .map(|s| s.links as f64)
            .sum()
    }

    /// The step of the estimate, s, and the key it comes from.
    fn step_bound(&self) -> (f64, &'static str) {
        let g = &self.integrator;
        let (step, key) = match g.method {
            Some(MethodName::Rk4) => (g.dt_s, "[integrator] dt_s"),
            _ => (g.max_step_s, "[integrator] max_step_s"),
        };
        (step.min(1.0), key)
    }

    /// The cable integration over `span_s` seconds with `outputs` output times and `links`
    /// links; `span_key` names what set the span (for the slip).
    fn integration_estimate(
        &self,
        span_s: f64,
        outputs: f64,
        links: f64,
        span_key: &str,
    ) -> Estimate {
        let (step, step_key) = self.step_bound();
        let steps = span_s / step + outputs;
        let slip = if step < 1e-3 {
            format!(
                "a step of {} s: is {step_key} in another unit than seconds?",
                num(step)
            )
        } else if outputs > span_s / step {
            format!(
                "{} output times: is the output interval in another unit than seconds?",
                num(outputs)
            )
        } else {
            format!(
                "{} s is {} days: is {span_key} in milliseconds? it is in seconds",
                num(span_s),
                num((span_s / 86400.0).round())
            )
        };
        Estimate {
            what: format!("{}: cable integration", self.source.name),
            unit: "link-steps",
            value: steps * links,
            limit: limits::LINK_STEPS,
            how: format!(
                "{} s / {} s per step + {} outputs = {} steps, x {} links",
                num(span_s),
                num(step),
                num(outputs),
                num(steps),
                num(links)
            ),
            slip,
        }
    }

    /// The estimates of `simulate` with this scenario's `[simulation]` span and interval:
    /// the cable integration (`cable_model`: false for the wake model, which integrates
    /// nothing) and the output values (`nodes`: with the node columns).
    pub fn simulate_work(&self, cable_model: bool, nodes: bool) -> Vec<Estimate> {
        let m = &self.simulation;
        let rows = (m.duration_s / m.every_s).floor() + 2.0;
        let links = self.truth_links();
        let columns = SIMULATE_BASE_COLUMNS + if nodes { 2.0 * (links + 1.0) } else { 0.0 };
        let slip = if m.every_s < 1e-3 {
            format!(
                "an output interval of {} s: is [simulation] every_s (or --every) in another \
                 unit than seconds?",
                num(m.every_s)
            )
        } else {
            format!(
                "{} s is {} days: is [simulation] duration_s (or --duration) in milliseconds? \
                 it is in seconds",
                num(m.duration_s),
                num((m.duration_s / 86400.0).round())
            )
        };
        let mut out = vec![Estimate {
            what: format!("{}: simulate output", self.source.name),
            unit: "values",
            value: rows * columns,
            limit: limits::OUTPUT_VALUES,
            how: format!(
                "{} s / {} s + 1 = {} rows x {} columns",
                num(m.duration_s),
                num(m.every_s),
                num(rows - 1.0),
                num(columns)
            ),
            slip,
        }];
        if cable_model {
            out.push(self.integration_estimate(
                m.duration_s,
                rows,
                links,
                "[simulation] duration_s (or --duration)",
            ));
        }
        out
    }

    /// The cable integration of tracking recorded bearings at `times` (the truth chain and
    /// the tracker's own cable model over their span): the `track` command's estimate.
    pub fn recorded_work(&self, times: &[f64]) -> Vec<Estimate> {
        let (first, last) = match (times.first(), times.last()) {
            (Some(&a), Some(&b)) => (a.min(0.0), b),
            _ => return Vec::new(),
        };
        vec![self.integration_estimate(
            last - first,
            times.len() as f64,
            self.truth_links() + self.tracker_links(),
            "the bearings file's t_s column",
        )]
    }

    /// The estimates of building an engagement: the truth cable and the tracker's cable
    /// model integrated over the sensor's span (`[sensor] start_s + (samples - 1)
    /// interval_s`). Empty without a `[sensor]` table (the engagement then fails with its
    /// own error).
    pub fn engagement_work(&self) -> Vec<Estimate> {
        let Some(s) = &self.sensor else {
            return Vec::new();
        };
        let span = s.start_s + (s.samples as f64 - 1.0) * s.interval_s;
        vec![self.integration_estimate(
            span,
            s.samples as f64,
            self.truth_links() + self.tracker_links(),
            "[sensor] interval_s (or start_s)",
        )]
    }
}
