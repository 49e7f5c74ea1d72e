//! 3-D cable-chain benchmarks (issue 13): the whole paper scenario with weight and buoyancy
//! at 20 + 6 links beside the planar chain, and one right-hand-side evaluation against the
//! number of links (the 3 x 3 articulated-body recursion is O(N)).
//!
//! Run: `cargo bench --bench cable3d`. Targets: the 3-D 20 + 6 scenario in at most 3 times
//! the planar chain's time; one evaluation at N = 1000 no more than 12 times N = 100.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use towed_tma::cable::{Chain3Model, Start3, Workspace3, simulate, simulate3};
use towed_tma::scenario::Scenario;
use towed_tma::units::STANDARD_GRAVITY;

fn paper(cable_links: usize, array_links: usize) -> Scenario {
    let mut sc = Scenario::paper();
    sc.cable.sections[0].links = cable_links;
    sc.cable.sections[1].links = array_links;
    sc
}

/// N links split between cable and array in proportion to their lengths (77 : 23).
fn split(n: usize) -> (usize, usize) {
    let a = (n * 23).div_ceil(100);
    (n - a, a)
}

fn whole_scenario(c: &mut Criterion) {
    let mut g = c.benchmark_group("paper_scenario_1800s_3d");
    g.sample_size(10);
    let sc = paper(20, 6);
    let planar = sc.chain_model();
    let m3 = match sc.cable_model().unwrap() {
        towed_tma::cable::CableModel::Spatial(m) => m,
        towed_tma::cable::CableModel::Planar(_) => unreachable!("the paper scenario is 3-D"),
    };
    assert_eq!((m3.gravity(), m3.tow_depth()), (STANDARD_GRAVITY, 5.0));
    let ship = sc.trajectory().unwrap();
    let times: Vec<f64> = sc.output_times().collect();
    // The planar chain's default (adaptive RK4(3), tolerance 1e-6) and the 3-D chain's
    // (implicit ROS2, tolerance 1e-5: on this chain as close to MoorDyn as the adaptive pair
    // at 1e-6, see tests/cable3d.rs), both from the scenario's [integrator] table.
    let planar_settings = sc.integrator_settings_for(2);
    let settings3 = sc.integrator_settings();
    g.bench_function("planar_20+6", |b| {
        b.iter(|| simulate(&planar, ship.as_ref(), black_box(&times), &planar_settings).unwrap())
    });
    g.bench_function("3d_20+6_settled", |b| {
        b.iter(|| {
            simulate3(
                &m3,
                ship.as_ref(),
                black_box(&times),
                &settings3,
                Start3::Settled,
            )
            .unwrap()
        })
    });
    // The adaptive pair at the planar default's tolerance: its steps are capped by the
    // inclined chain's drag damping.
    g.bench_function("3d_20+6_settled_adaptive_tol1e-6", |b| {
        b.iter(|| {
            simulate3(
                &m3,
                ship.as_ref(),
                black_box(&times),
                &planar_settings,
                Start3::Settled,
            )
            .unwrap()
        })
    });
    g.finish();
}

fn one_evaluation(c: &mut Criterion) {
    let mut g = c.benchmark_group("rhs_evaluation_3d");
    for n in [10, 100, 1000] {
        let (nc, na) = split(n);
        let sc = paper(nc, na);
        let m = Chain3Model::new(sc.chain_model(), STANDARD_GRAVITY, 5.0).unwrap();
        let ship = sc.trajectory().unwrap();
        let (_, vel, acc) = m.tow_point(&ship.state(800.0));
        // A bent, moving, inclined chain (mid-turn-like).
        let mut q = vec![0.0; 2 * n];
        let mut qd = vec![0.0; 2 * n];
        for k in 0..n {
            let x = k as f64 / n as f64;
            q[k] = 2.0 + 0.3 * x;
            q[n + k] = 0.18 - 0.1 * x;
            qd[k] = 0.002 * ((k as f64) * 0.7).sin();
            qd[n + k] = 0.001 * ((k as f64) * 0.3).cos();
        }
        let mut ws = Workspace3::default();
        let mut out = vec![0.0; 2 * n];
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                m.accelerations(
                    black_box(vel),
                    black_box(acc),
                    black_box(&q),
                    black_box(&qd),
                    &mut ws,
                    &mut out,
                );
                black_box(out[n - 1])
            })
        });
    }
    g.finish();
}

criterion_group!(benches, one_evaluation, whole_scenario);
criterion_main!(benches);
