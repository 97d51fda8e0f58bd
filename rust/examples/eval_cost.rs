use trackpressure_core::presets::paper_vehicle;
use trackpressure_core::section::Accuracy;
use trackpressure_core::solve::{solve, Problem};
use trackpressure_core::{Geometry, Terrain};
fn main() {
    let t = paper_vehicle("I").unwrap();
    for &(k, n) in &[(2000.0, 0.8), (800.0, 1.3), (5000.0, 0.5)] {
        let terr = Terrain { k, n };
        let sol = solve(&t, terr, Geometry::Exact).unwrap();
        let p = Problem::new(&t, terr, Geometry::Exact).unwrap();
        let mut y = sol.unknowns;
        y[0] += 0.003;
        y[2] -= 0.003;
        let reps = 100_000;
        for acc in [1e-6, 1e-8, 1e-11, 0.0] {
            let a = if acc == 0.0 {
                Accuracy::FULL
            } else {
                Accuracy::relative(acc)
            };
            let t0 = std::time::Instant::now();
            let mut s = 0.0;
            for _ in 0..reps {
                let (st, _) = p
                    .evaluate_with_jacobian_acc(std::hint::black_box(&y), Some(&sol.state), a)
                    .unwrap();
                s += st.f[0];
            }
            println!(
                "k {k} n {n} acc {acc:e}: {:.2} us ({s:.1e})",
                t0.elapsed().as_secs_f64() / reps as f64 * 1e6
            );
        }
        let t0 = std::time::Instant::now();
        for _ in 0..reps {
            std::hint::black_box(
                p.evaluate(std::hint::black_box(&y), Some(&sol.state))
                    .unwrap(),
            );
        }
        println!(
            "k {k} n {n} value only: {:.2} us",
            t0.elapsed().as_secs_f64() / reps as f64 * 1e6
        );
        let t0 = std::time::Instant::now();
        for _ in 0..reps {
            std::hint::black_box(
                Problem::new(&t, std::hint::black_box(terr), Geometry::Exact).unwrap(),
            );
        }
        println!(
            "Problem::new: {:.2} us",
            t0.elapsed().as_secs_f64() / reps as f64 * 1e6
        );
    }
}
