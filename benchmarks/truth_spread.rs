//! The per-run uncertain truth (issue 14): where a run of `scenarios/paper-at-sea.toml`
//! spends its time, and the 1000-run study end to end (target: under 30 s on the 2-core
//! machine). Baseline: the same study of `scenarios/paper.toml` (its truth cached once).
//!
//! The parts of one run's geometry ([`towed_tma::sensor::RunTruth::geometry`]): the draws,
//! the navigated track (the smoothing spline of 1741 fixes), the truth cable (the run's
//! current and drag, along the true ship), the tracker's cable and the wake along the
//! navigated track.
//!
//! Run: `cargo bench --bench truth_spread`.

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use towed_tma::cable::{self, TowModel};
use towed_tma::engagement::Engagement;
use towed_tma::montecarlo::{StudySpec, run_study};
use towed_tma::scenario::Scenario;
use towed_tma::sensor::{RunTruth, SensorGeometry, SensorModel, truth_poses};
use towed_tma::ship::Trajectory;

fn at_sea() -> Scenario {
    Scenario::from_path("scenarios/paper-at-sea.toml".as_ref()).unwrap()
}

fn parts(c: &mut Criterion) {
    let sc = at_sea();
    let ship: Arc<dyn Trajectory> = sc.trajectory().unwrap().into();
    let nominal = SensorGeometry::new(&sc, ship.as_ref()).unwrap();
    let rt = RunTruth::from_scenario(&sc, ship.clone()).unwrap().unwrap();
    let times = sc.sample_times().unwrap();
    let settings = sc.integrator_settings();
    let tracker = sc.tracker_cable_model().unwrap();
    let tracker_settings = sc.tracker_integrator_settings();
    let d = rt.draw(1, 7);
    let chain = rt.truth_chain(&d).unwrap();
    let nav = rt.navigated_track(&d).unwrap().unwrap();
    let mut g = c.benchmark_group("truth_spread_run");
    g.sample_size(20);
    g.bench_function("draw", |b| b.iter(|| black_box(rt.draw(1, 7))));
    g.bench_function("navigated_track", |b| {
        b.iter(|| black_box(rt.navigated_track(&d).unwrap()))
    });
    g.bench_function("truth_cable", |b| {
        b.iter(|| black_box(truth_poses(&chain, ship.as_ref(), &times, &settings, 0.0).unwrap()))
    });
    g.bench_function("tracker_cable_along_nav", |b| {
        b.iter(|| black_box(tracker.track(&nav, &times, &tracker_settings).unwrap()))
    });
    g.bench_function("wake_along_nav", |b| {
        b.iter(|| {
            black_box(
                cable::array_track(
                    tracker.planar(),
                    &nav,
                    &times,
                    TowModel::Wake,
                    &tracker_settings,
                )
                .unwrap(),
            )
        })
    });
    g.bench_function("whole_geometry", |b| {
        b.iter(|| black_box(rt.geometry(&nominal, 1, 7).unwrap()))
    });
    g.finish();
}

fn study(c: &mut Criterion) {
    let mut g = c.benchmark_group("truth_spread_study");
    g.sample_size(10);
    for (name, sc) in [("paper", Scenario::paper()), ("paper_at_sea", at_sea())] {
        g.bench_function(format!("{name}_1000_runs"), |b| {
            b.iter(|| {
                let e = Engagement::from_scenario(&sc).unwrap();
                let spec = StudySpec {
                    seed: 1,
                    runs: 0..1000,
                    filters: vec!["ekf".into(), "ukf".into(), "gsckf".into()],
                    sensors: SensorModel::ALL.to_vec(),
                    plan: false,
                };
                black_box(run_study(&e, &spec, 0, &|_| {}).unwrap().runs)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, parts, study);
criterion_main!(benches);
