//! Cold general solves of vehicle I (k = 2000, n = 1, cg 0.3 m), for profiling:
//! `valgrind --tool=callgrind target/release/examples/general_cold 50`.
use trackpressure_core::general::{solve_general, GeneralCurve, GeneralOutputs, Layout};
use trackpressure_core::params::Terrain;
use trackpressure_core::presets::paper_vehicle;

fn main() {
    let reps: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200);
    let track = paper_vehicle("I").unwrap();
    let layout = Layout::new(&track, 0.3, None, None).unwrap();
    let terrain = Terrain { k: 2000.0, n: 1.0 };
    let t = std::time::Instant::now();
    let mut it = 0;
    for _ in 0..reps {
        it = solve_general(&track, &layout, terrain).unwrap().iterations;
    }
    println!(
        "{:.1} us a cold solve, {it} iterations",
        t.elapsed().as_secs_f64() * 1e6 / reps as f64
    );
    // what the binding adds: the outputs and the curve of the solution
    let sol = solve_general(&track, &layout, terrain).unwrap();
    let t = std::time::Instant::now();
    for _ in 0..reps {
        std::hint::black_box(GeneralOutputs::new(&track, &layout, terrain, &sol));
        std::hint::black_box(GeneralCurve::new(&track, &layout, terrain, &sol.state));
    }
    println!(
        "{:.2} us its outputs and curve",
        t.elapsed().as_secs_f64() * 1e6 / reps as f64
    );
}
