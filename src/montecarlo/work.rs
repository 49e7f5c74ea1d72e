//! The work a study is asked to do, estimated before it starts ([`crate::limits`]): filter
//! updates (runs x samples x filters x sensor models, the planned rows counted again), the
//! engagement's cable integration, and the particle filter's sizes.

use super::StudySpec;
use super::cones::ConeStudySpec;
use crate::engagement::registry;
use crate::limits::{self, Estimate, num};
use crate::scenario::Scenario;

impl StudySpec {
    /// Every estimate of running this study on scenario `sc` (its `[sensor]` samples).
    pub fn work(&self, sc: &Scenario) -> Vec<Estimate> {
        let runs = (self.runs.end - self.runs.start) as f64;
        let samples = sc.sensor.as_ref().map_or(0.0, |s| s.samples as f64);
        let sensors = self.sensors.len() as f64;
        let planned = if self.plan { 2.0 } else { 1.0 };
        let per_filter = runs * samples * sensors * planned;
        let filters = self.filters.len() as f64;
        let mut out = vec![Estimate {
            what: format!("{}: Monte Carlo study", sc.source.name),
            unit: "filter updates",
            value: per_filter * filters,
            limit: limits::FILTER_UPDATES,
            how: format!(
                "{} runs x {} samples x {} filters x {} sensor models{}",
                num(runs),
                num(samples),
                num(filters),
                num(sensors),
                if self.plan { " x 2 (--plan)" } else { "" }
            ),
            slip: format!(
                "--runs {}: a few digits too many? 1000 runs give the table's figures to a few \
                 per cent, 100000 to a few per mille",
                num(runs)
            ),
        }];
        out.extend(sc.engagement_work());
        out.extend(registry::tracker_work(sc, &self.filters, per_filter));
        out
    }
}

impl ConeStudySpec {
    /// Every estimate of running this line-array study on scenario `sc`: filter updates
    /// (runs x samples x trackers x array-pose models), the engagement's cable integration
    /// and the particle filter's sizes. Its memory is flat in the runs (exact sums, no
    /// per-run records), so it has no estimate.
    pub fn work(&self, sc: &Scenario) -> Vec<Estimate> {
        let runs = (self.runs.end - self.runs.start) as f64;
        let samples = sc.sensor.as_ref().map_or(0.0, |s| s.samples as f64);
        let models = self.models.len() as f64;
        let filters = self.filters.len() as f64;
        let per_filter = runs * samples * models;
        let slip = format!(
            "--runs {}: a few digits too many? 1000 runs give the table's figures to a few \
             per cent, 100000 to a few per mille",
            num(runs)
        );
        let mut out = vec![Estimate {
            what: format!("{}: line-array study", sc.source.name),
            unit: "filter updates",
            value: per_filter * filters,
            limit: limits::FILTER_UPDATES,
            how: format!(
                "{} runs x {} samples x {} trackers x {} array-pose models",
                num(runs),
                num(samples),
                num(filters),
                num(models)
            ),
            slip,
        }];
        out.extend(sc.engagement_work());
        out.extend(registry::tracker_work(sc, &self.filters, per_filter));
        out
    }
}
