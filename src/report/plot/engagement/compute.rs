//! The side computations that fill the picture from the library: a scenario's engagement
//! (the cable integration, the wake-following CG, the target's nominal track, the
//! manoeuvre window) and one simulated run's estimates.

use nalgebra::Vector2;

use super::{
    Engagement, EngagementOptions, Estimate, EstimateSeries, GhostSeries, Snapshot, TimeWindow,
    Track,
};
use crate::cable::{self, TowModel};
use crate::error::Result;
use crate::scenario::{Scenario, try_regular_times};
use crate::ship::{ShipState, Trajectory};
use crate::units;

/// Turn rates below this are not a manoeuvre: 0.5 deg/min, rad/s.
const MANOEUVRE_RATE: f64 = 0.5 / 60.0 * std::f64::consts::PI / 180.0;

/// The manoeuvre window: from the first to the last kink of the trajectory (a scheduled
/// turn's start and end) or, for a smooth recorded track, the first and last sample turning
/// faster than 0.5 deg/min; extended by `after` s and clipped to the samples' span.
fn manoeuvre_window(traj: &dyn Trajectory, states: &[ShipState], after: f64) -> Option<TimeWindow> {
    let (first, last) = (states.first()?.t, states.last()?.t);
    let bp = traj.breakpoints();
    let (a, b) = if let (Some(a), Some(b)) = (bp.first(), bp.last()) {
        (*a, *b)
    } else {
        let turning: Vec<f64> = states
            .iter()
            .filter(|s| {
                let v2 = s.vel.norm_squared();
                v2 > 0.0 && ((s.vel.x * s.acc.y - s.vel.y * s.acc.x) / v2).abs() > MANOEUVRE_RATE
            })
            .map(|s| s.t)
            .collect();
        (*turning.first()?, *turning.last()?)
    };
    if a >= last || b + after <= first {
        return None;
    }
    let w = TimeWindow {
        start_s: a.max(first),
        end_s: (b + after).min(last),
    };
    (w.end_s > w.start_s).then_some(w)
}

/// The side view of a 3-D chain: (along-track distance, depth) of every node, the tow point
/// at the ship's distance run `s_ship` and each node further back by its horizontal distance
/// along the cable.
fn side_view(s_ship: f64, nodes: &[nalgebra::Vector3<f64>]) -> Vec<Vector2<f64>> {
    let mut along = s_ship;
    let mut out = Vec::with_capacity(nodes.len());
    for (k, p) in nodes.iter().enumerate() {
        if k > 0 {
            along -= (p.xy() - nodes[k - 1].xy()).norm();
        }
        out.push(Vector2::new(along, p.z));
    }
    out
}

impl Engagement {
    /// The engagement of a scenario: the ship's trajectory, the cable model's nodes and array
    /// CG (by [`cable::CableModel::track`], planar or 3-D, with the scenario's integrator), the wake-following CG,
    /// the target's nominal straight-line track from `[target]` (when the scenario has one),
    /// and the manoeuvre window, over `[0, simulation.duration_s]`. No estimates: add them
    /// to [`Engagement::estimates`].
    pub fn from_scenario(sc: &Scenario, opts: &EngagementOptions) -> Result<Engagement> {
        opts.validate()?;
        let cable_model = sc.cable_model()?;
        let model = cable_model.planar();
        let ship = sc.trajectory()?;
        let duration = sc.simulation.duration_s;
        let every = opts
            .sample_every_s
            .unwrap_or(sc.simulation.every_s)
            .min(opts.snapshot_every_s);
        let snap_times = try_regular_times(duration, opts.snapshot_every_s)?;
        let mut times = try_regular_times(duration, every)?;
        times.extend_from_slice(&snap_times);
        times.sort_by(f64::total_cmp);
        times.dedup_by(|a, b| (*a - *b).abs() <= 1e-6);
        let settings = sc.integrator_settings();
        let track3 = cable_model.track(ship.as_ref(), &times, &settings)?;
        let track = track3.horizontal();
        let arr = model.array_links();
        let snapshots = snap_times
            .iter()
            .filter_map(|&ts| {
                let i = times.iter().position(|&t| (t - ts).abs() <= 1e-6)?;
                Some(Snapshot {
                    t_s: times[i],
                    nodes: track.nodes[i].clone(),
                    array_nodes: (arr.start, arr.end),
                    side: if cable_model.dimensions() == 3 {
                        side_view(ship.distance_run(times[i]), &track3.nodes[i])
                    } else {
                        Vec::new()
                    },
                })
            })
            .collect();
        let wake_cg = if opts.wake_cg {
            let w = cable::array_track(model, ship.as_ref(), &times, TowModel::Wake, &settings)?;
            Some(Track {
                t_s: times.clone(),
                pos: w.poses.iter().map(|p| p.cg).collect(),
            })
        } else {
            None
        };
        let target = sc.target.as_ref().map(|t| {
            let p0 = Vector2::new(t.x_m, t.y_m);
            let v = units::velocity_from_nautical(units::knots_to_mps(t.speed_kn), t.course_deg);
            Track {
                t_s: times.clone(),
                pos: times.iter().map(|&s| p0 + v * s).collect(),
            }
        });
        let name = sc.name.clone().unwrap_or_else(|| sc.source.name.clone());
        Ok(Engagement {
            title: format!("Engagement '{name}': ship, towed cable and array, target"),
            ship: Track {
                t_s: times.clone(),
                pos: track.ship.iter().map(|s| s.pos).collect(),
            },
            snapshots,
            array_cg: Track {
                t_s: times.clone(),
                pos: track.poses.iter().map(|p| p.cg).collect(),
            },
            wake_cg,
            target,
            target_label: "target track (nominal, constant velocity)".to_string(),
            estimates: Vec::new(),
            ghosts: Vec::new(),
            zoom: manoeuvre_window(ship.as_ref(), &track.ship, opts.zoom_after_s),
        })
    }
}

/// One simulated run's truth and the estimates of some filters told some sensor-position
/// models, ready for an [`Engagement`] picture.
#[derive(Debug, Clone)]
pub struct RunEstimates {
    /// The run's truth target track at the sample times.
    pub truth: Track,
    /// One series per filter x sensor model.
    pub series: Vec<EstimateSeries>,
    /// On a line-array scenario, the mirror (wrong-side) hypothesis of each series (empty
    /// for bearings).
    pub ghosts: Vec<GhostSeries>,
}

/// Runs run `run` of seed `seed` of the scenario's engagement (the same run as `mc --seed`
/// and `measure`) and collects the estimates of every tracker x sensor pair (built-in
/// trackers, [`crate::engagement::registry::builtin_tracker`], or a user's). A tracker that
/// fails numerically contributes the estimates up to the failure.
///
/// On a line-array scenario the trackers run on the run's conical angles as two-hypothesis
/// trackers ([`crate::engagement::Engagement::evaluate_cones`]: by name, so only
/// [`CONE_FILTERS`](crate::engagement::line_array::CONE_FILTERS)), told the array pose by
/// the sensor model of the same name; the series is the merged estimate and the ghost the
/// hypothesis started on the side the target is not on.
pub fn run_estimates(
    sc: &Scenario,
    seed: u64,
    run: u64,
    trackers: &[&dyn crate::tracking::Tracker],
    sensors: &[crate::sensor::SensorModel],
) -> Result<RunEstimates> {
    let e = crate::engagement::Engagement::from_scenario(sc)?;
    let draw = e.draw_run(seed, run)?;
    let truth = Track {
        t_s: e.times.clone(),
        pos: draw
            .truth
            .iter()
            .map(|x| Vector2::new(x[0], x[1]))
            .collect(),
    };
    let mut series = Vec::new();
    let mut ghosts = Vec::new();
    if e.line_array.is_some() {
        for &f in trackers {
            for &s in sensors {
                let model = match s {
                    crate::sensor::SensorModel::Ship => crate::sensor::ArrayPoseModel::Ship,
                    crate::sensor::SensorModel::Wake => crate::sensor::ArrayPoseModel::Wake,
                    crate::sensor::SensorModel::Cable => crate::sensor::ArrayPoseModel::Cable,
                };
                let o = e.evaluate_cones(&draw, f.name(), model)?;
                let wrong = o.true_side.mirror();
                series.push(EstimateSeries {
                    filter: f.name().to_string(),
                    sensor: s.name().to_string(),
                    estimates: o
                        .points
                        .iter()
                        .map(|p| Estimate {
                            t_s: p.t_s,
                            pos: p.merged.position(),
                            cov: p.merged.cov.fixed_view::<2, 2>(0, 0).into_owned(),
                        })
                        .collect(),
                    ellipse_every: 3,
                });
                ghosts.push(GhostSeries {
                    filter: f.name().to_string(),
                    sensor: s.name().to_string(),
                    pos: o
                        .points
                        .iter()
                        .map(|p| p.hypothesis(wrong).position())
                        .collect(),
                });
            }
        }
        return Ok(RunEstimates {
            truth,
            series,
            ghosts,
        });
    }
    for &f in trackers {
        for &s in sensors {
            let mut track = Vec::new();
            // A failure leaves the estimates made so far in `track`.
            let _ = e.track(&draw, f, s, &mut track);
            series.push(EstimateSeries {
                filter: f.name().to_string(),
                sensor: s.name().to_string(),
                estimates: track
                    .iter()
                    .map(|p| Estimate {
                        t_s: p.t_s,
                        pos: p.state.position(),
                        cov: p.state.cov.fixed_view::<2, 2>(0, 0).into_owned(),
                    })
                    .collect(),
                ellipse_every: 3,
            });
        }
    }
    Ok(RunEstimates {
        truth,
        series,
        ghosts,
    })
}
