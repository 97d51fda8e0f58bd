//! Criterion benchmarks of the core: the integrals, one evaluation of the system (with and
//! without its Jacobian), a cold solve, a solve along a continuation (warm start from the
//! neighbouring k), and a batch.
//! Run: cargo bench --bench core

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use trackpressure_core::batch::{solve_batch, BatchInput};
use trackpressure_core::presets::paper_vehicle;
use trackpressure_core::section::{length_excess, shape_integral, Wheel};
use trackpressure_core::sensitivity::sensitivity;
use trackpressure_core::solve::{solve_problem, Problem, Start};
use trackpressure_core::{Geometry, Terrain};

fn integrals(c: &mut Criterion) {
    c.bench_function("shape_integral n=0.7 q=1e-3", |b| {
        b.iter(|| shape_integral(black_box(0.7), black_box(-6.9)))
    });
    c.bench_function("length_excess n=0.7 q=1e-3", |b| {
        b.iter(|| length_excess(black_box(0.7), black_box(-6.9), black_box(3.0)))
    });
    let w = Wheel::new(0.35, 0.03);
    c.bench_function("wheel k3+k2 n=0.7", |b| {
        b.iter(|| {
            let k3 = w.k3(black_box(0.7));
            w.k2(0.7, 0.6 * w.phi_s, k3)
        })
    });
}

fn solves(c: &mut Criterion) {
    let t = paper_vehicle("I").unwrap();
    let p = Problem::new(&t, Terrain { k: 2000.0, n: 0.8 }, Geometry::Exact).unwrap();
    let sol = solve_problem(&p, None).unwrap();
    let y = sol.unknowns;
    c.bench_function("problem setup (validate + hard-ground geometry)", |b| {
        b.iter(|| {
            Problem::new(
                black_box(&t),
                Terrain { k: 2000.0, n: 0.8 },
                Geometry::Exact,
            )
            .unwrap()
        })
    });
    c.bench_function("evaluate system (vehicle I, n=0.8)", |b| {
        b.iter(|| p.evaluate(black_box(&y), Some(&sol.state)).unwrap())
    });
    c.bench_function(
        "evaluate system and analytic Jacobian (vehicle I, n=0.8)",
        |b| {
            b.iter(|| {
                p.evaluate_with_jacobian(black_box(&y), Some(&sol.state))
                    .unwrap()
            })
        },
    );
    c.bench_function(
        "sensitivity with count steps (vehicle I, k=2000, n=0.8)",
        |b| {
            b.iter(|| {
                sensitivity(
                    black_box(&t),
                    Terrain { k: 2000.0, n: 0.8 },
                    Geometry::Exact,
                )
                .unwrap()
            })
        },
    );
    c.bench_function("solve cold (vehicle I, k=2000, n=0.8)", |b| {
        b.iter(|| solve_problem(black_box(&p), None).unwrap())
    });
    let p2 = Problem::new(&t, Terrain { k: 2010.0, n: 0.8 }, Geometry::Exact).unwrap();
    c.bench_function("solve warm from k=2000 (k=2010, n=0.8)", |b| {
        b.iter(|| solve_problem(black_box(&p2), Some(Start { y })).unwrap())
    });
}

/// The benchmark grid: vehicle I, 1000 values of k (350-8500, log-spaced) x 100
/// values of n (0.3-1.6), k varying fastest; throughput in solves per second.
fn batch(c: &mut Criterion) {
    let t = paper_vehicle("I").unwrap();
    let (nk, nn) = (1000usize, 100usize);
    let ks: Vec<f64> = (0..nk)
        .map(|i| 350.0 * (8500.0f64 / 350.0).powf(i as f64 / (nk - 1) as f64))
        .collect();
    let ns: Vec<f64> = (0..nn)
        .map(|j| 0.3 + 1.3 * j as f64 / (nn - 1) as f64)
        .collect();
    let kk: Vec<f64> = (0..nk * nn).map(|i| ks[i % nk]).collect();
    let nv: Vec<f64> = (0..nk * nn).map(|i| ns[i / nk]).collect();
    let mut g = c.benchmark_group("batch");
    g.sample_size(10);
    g.throughput(criterion::Throughput::Elements((nk * nn) as u64));
    g.bench_function("vehicle I, 1000 k x 100 n, all cores", |b| {
        b.iter(|| {
            let input = BatchInput {
                base: &t,
                overrides: vec![],
                k: &kk,
                n: &nv,
                geometry: Geometry::Exact,
                sensitivities: false,
                neighbours: false,
                index: None,
            };
            solve_batch(&input, None).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, integrals, solves, batch);
criterion_main!(benches);
