//! The work estimates a scenario implies ([`crate::limits`]): the cable integration and the
//! output of `simulate`, and the span of an engagement (the truth cable and the tracker's
//! own cable model simulated over the sensor's samples).
//!
//! Steps are estimated as the span over the step, plus one per output time (every output
//! time ends a step). The step is `dt_s` for `rk4`; for the error-controlled methods it is
//! the least of `max_step_s`, 1 s (on the shipped scenarios they average about 1.4 steps per
//! simulated second) and, for the explicit ones (`adaptive`, `dopri5`), the stable step of
//! the chain's fastest mode ([`stable_step`]): a long, heavily loaded chain is stiff, and an
//! explicit method's steps then grow with the square root of its tension (a 1e9-m array
//! behind the paper's ship took 2.7 million steps for 1800 s; `docs/limits.md`).

use std::f64::consts::{PI, SQRT_2};

use super::{CableSpec, MethodName, Scenario};
use crate::limits::{self, Estimate, num};
use crate::units;

/// Columns of `simulate`'s CSV before the node columns.
const SIMULATE_BASE_COLUMNS: f64 = 11.0;

/// RK4's stability bound on the imaginary axis, `|h lambda| <= 2 sqrt 2` (the chain's fast
/// modes are lightly damped transverse waves, eigenvalues near that axis;
/// [`crate::cable::Method::Adaptive`]). Dormand-Prince's bound there is of the same size.
const EXPLICIT_STABILITY: f64 = 2.0 * SQRT_2;

/// The factor by which the estimated stable step is enlarged, so that the estimate stays a
/// lower bound on the steps (measured: 2.7e6 steps where the enlarged bound says 7.9e5, for
/// the 1e9-m array of `docs/limits.md`).
const STABLE_STEP_MARGIN: f64 = 2.0;

/// The largest stable step of an explicit method for the chain `cable` towed at `speed`
/// m/s through water of density `rho`, s, with the name of the section that sets it; `None`
/// when no section is under tension (no speed through the water).
///
/// The fastest mode of a chain of links of length `l` and normal mass `mu_n = mu + Ca rho pi
/// D^2 / 4` per metre under tension `T` is its shortest transverse wave, of angular
/// frequency `omega = 2 c / l` with the wave speed `c = sqrt(T / mu_n)` (a string of beads,
/// e.g. Rayleigh, *The theory of sound*, sec. 120). `T` is bounded below by the tangential
/// drag of everything aft of a section's foremost link, `sum 1/2 rho pi D Cdt v^2 L` over
/// the sections aft (both drag laws; the 3-D chain's weight only adds to it). The step is
/// `STABLE_STEP_MARGIN x 2 sqrt 2 / max omega`.
pub fn stable_step(cable: &CableSpec, speed: f64, rho: f64) -> Option<(f64, String)> {
    let mut aft_tension = 0.0;
    let mut worst: Option<(f64, String)> = None;
    for (i, s) in cable.sections.iter().enumerate().rev() {
        let kt = 0.5 * rho * PI * s.diameter_m * s.cdt * speed * speed;
        let l = s.length_m / s.links as f64;
        aft_tension += kt * s.length_m;
        // An infinite tension (a drag coefficient of 1e308) stays infinite, not inf - inf.
        let tension = if aft_tension.is_finite() {
            (aft_tension - kt * l).max(0.0)
        } else {
            f64::INFINITY
        };
        let mu_n = s.mass_per_length_kg_m + s.ca * rho * PI * s.diameter_m.powi(2) / 4.0;
        let omega = 2.0 * (tension / mu_n).sqrt() / l;
        if omega > 0.0 {
            let step = STABLE_STEP_MARGIN * EXPLICIT_STABILITY / omega;
            if worst.as_ref().is_none_or(|w| step < w.0) {
                let name = s
                    .name
                    .clone()
                    .unwrap_or_else(|| format!("section {}", i + 1));
                let why = format!(
                    "the stable step of an explicit method under a tension of {} N in \
                     '{name}' ({} m links)",
                    num(tension),
                    num(l)
                );
                worst = Some((step, why));
            }
        }
    }
    worst
}

/// One cable model of an estimate: its sections, its dimensions (for the method) and the
/// current it is towed through, m/s.
struct Towed {
    cable: CableSpec,
    dimensions: u8,
    current_mps: f64,
}

/// The step of one cable's estimate, s, the key it comes from and whether the chain's
/// stiffness set it.
struct StepBound {
    step: f64,
    key: String,
    stiff: bool,
}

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

    /// The truth cable, towed through the `[water]` current.
    fn truth_towed(&self) -> Towed {
        Towed {
            cable: self.cable.clone(),
            dimensions: self.cable.dimensions,
            current_mps: self.current().norm(),
        }
    }

    /// The tracker's own cable model, towed through the current it believes in.
    fn tracker_towed(&self) -> Towed {
        Towed {
            cable: self.tracker_cable(),
            dimensions: self.tracker_dimensions(),
            current_mps: self.tracker_current().norm(),
        }
    }

    /// The step of the estimate for one cable, s, and what sets it.
    fn step_bound(&self, towed: &Towed) -> StepBound {
        let g = &self.integrator;
        let method = g.method_for(towed.dimensions);
        if method == MethodName::Rk4 {
            return StepBound {
                step: g.dt_s.min(1.0),
                key: "[integrator] dt_s".into(),
                stiff: false,
            };
        }
        let mut b = StepBound {
            step: g.max_step_s.min(1.0),
            key: "[integrator] max_step_s".into(),
            stiff: false,
        };
        // The slowest the ship goes through the water: its speed less the current (a
        // recorded track has no stated speed: no stiffness bound then).
        let speed = self.ship.speed_kn.map_or(0.0, |kn| {
            (units::knots_to_mps(kn) - towed.current_mps).max(0.0)
        });
        if matches!(method, MethodName::Adaptive | MethodName::Dopri5) && speed > 0.0 {
            if let Some((h, why)) = stable_step(&towed.cable, speed, self.water.density_kg_m3) {
                if h < b.step {
                    b = StepBound {
                        step: h,
                        key: why,
                        stiff: true,
                    };
                }
            }
        }
        b
    }

    /// The cable integration over `span_s` seconds with `outputs` output times of the
    /// cables `towed` (their link-steps summed); `span_key` names what set the span (for
    /// the slip).
    fn integration_estimate(
        &self,
        span_s: f64,
        outputs: f64,
        towed: &[Towed],
        span_key: &str,
    ) -> Estimate {
        let parts: Vec<(StepBound, f64, f64)> = towed
            .iter()
            .map(|t| {
                let b = self.step_bound(t);
                let links: f64 = t.cable.sections.iter().map(|s| s.links as f64).sum();
                let steps = span_s / b.step + outputs;
                (b, steps, links)
            })
            .collect();
        let value: f64 = parts.iter().map(|(_, steps, links)| steps * links).sum();
        // The part that sets the slip: a stiff chain first, else the smallest step.
        let lead = parts
            .iter()
            .find(|p| p.0.stiff)
            .or_else(|| parts.iter().min_by(|a, b| a.0.step.total_cmp(&b.0.step)))
            .expect("at least one cable");
        let (step, step_key) = (lead.0.step, &lead.0.key);
        let slip = if lead.0.stiff {
            format!(
                "{step_key} is {} s: is a [[cable.sections]] length_m, diameter_m or cdt in \
                 another unit? method = \"implicit\" is not limited by it",
                num(step)
            )
        } else if step < 1e-3 {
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
        let same = parts.iter().all(|p| p.0.step == step);
        let how = if same {
            let links: f64 = parts.iter().map(|p| p.2).sum();
            format!(
                "{} s / {} s per step + {} outputs = {} steps, x {} links",
                num(span_s),
                num(step),
                num(outputs),
                num(lead.1),
                num(links)
            )
        } else {
            parts
                .iter()
                .map(|(b, steps, links)| {
                    format!(
                        "{} s / {} s per step + {} outputs = {} steps, x {} links",
                        num(span_s),
                        num(b.step),
                        num(outputs),
                        num(*steps),
                        num(*links)
                    )
                })
                .collect::<Vec<_>>()
                .join(", plus ")
        };
        Estimate {
            what: format!("{}: cable integration", self.source.name),
            unit: "link-steps",
            value,
            limit: limits::LINK_STEPS,
            how,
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
                &[self.truth_towed()],
                "[simulation] duration_s (or --duration)",
            ));
        }
        out
    }

    /// The estimate of `steady`: the truth chain's links.
    pub fn steady_work(&self) -> Vec<Estimate> {
        let links = self.truth_links();
        let sections = self.cable.sections.len();
        vec![Estimate {
            what: format!("{}: steady state", self.source.name),
            unit: "links",
            value: links,
            limit: limits::STEADY_LINKS,
            how: format!("{} links in {sections} sections", num(links)),
            slip: format!(
                "{sections} [[cable.sections]]: is a section repeated, or its links given per \
                 metre?"
            ),
        }]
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
            &[self.truth_towed(), self.tracker_towed()],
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
            &[self.truth_towed(), self.tracker_towed()],
            "[sensor] interval_s (or start_s)",
        )]
    }
}
