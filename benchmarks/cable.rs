//! Cable-engine benchmarks: the whole paper scenario at several discretisations, and one
//! right-hand-side evaluation against the number of links (the recursion is O(N)).
//!
//! Run: `cargo bench --bench cable`. Targets (issue 2): 20 + 6 links over 1800 s in under
//! 20 ms; one evaluation at N = 1000 no more than 12 times N = 100.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use towed_tma::cable::{Workspace, simulate};
use towed_tma::scenario::Scenario;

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
    whole_scenario_with(
        c,
        "paper_scenario_1800s",
        None,
        &[(2, 1), (20, 6), split(100), split(1000)],
    );
    // The linearly implicit Rosenbrock-W method, whose steps do not shrink with N (tolerance
    // 1e-5: within 2 cm of fine RK4 on 20 + 6 links, far below the discretisation error).
    whole_scenario_with(
        c,
        "paper_scenario_1800s_implicit_tol1e-5",
        Some(1e-5),
        &[(20, 6), split(100), split(1000)],
    );
}

fn whole_scenario_with(
    c: &mut Criterion,
    name: &str,
    implicit_tol: Option<f64>,
    sizes: &[(usize, usize)],
) {
    let mut g = c.benchmark_group(name);
    g.sample_size(10);
    for &(nc, na) in sizes {
        let mut sc = paper(nc, na);
        if let Some(tol) = implicit_tol {
            sc.integrator.method = Some(towed_tma::scenario::MethodName::Implicit);
            sc.integrator.rel_tol = Some(tol);
            sc.integrator.abs_tol = Some(tol);
        }
        let model = sc.chain_model();
        let ship = sc.trajectory().unwrap();
        let times: Vec<f64> = sc.output_times().collect();
        // The planar chain's settings (adaptive 1e-6 unless overridden above).
        let settings = sc.integrator_settings_for(2);
        if nc + na >= 1000 {
            g.measurement_time(Duration::from_secs(1));
        }
        g.bench_with_input(
            BenchmarkId::from_parameter(format!("{nc}+{na}")),
            &(),
            |b, _| {
                b.iter(|| simulate(&model, ship.as_ref(), black_box(&times), &settings).unwrap())
            },
        );
    }
    g.finish();
}

fn one_evaluation(c: &mut Criterion) {
    let mut g = c.benchmark_group("rhs_evaluation");
    for n in [10, 100, 1000] {
        let (nc, na) = split(n);
        let sc = paper(nc, na);
        let model = sc.chain_model();
        let ship = sc.trajectory().unwrap();
        let st = ship.state(800.0);
        // A bent, moving chain (mid-turn-like), so every branch of the drag law is exercised.
        let theta: Vec<f64> = (0..n).map(|k| 2.0 + 0.3 * (k as f64 / n as f64)).collect();
        let thetadot: Vec<f64> = (0..n).map(|k| 0.002 * ((k as f64) * 0.7).sin()).collect();
        let mut ws = Workspace::default();
        let mut out = vec![0.0; n];
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                model.accelerations(
                    black_box(st.vel),
                    black_box(st.acc),
                    black_box(&theta),
                    black_box(&thetadot),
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
