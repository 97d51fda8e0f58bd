//! A fixed amount of sweep work for profilers: a paper vehicle (I) over `points` values of
//! k (350-8500, log-spaced) at one n, `reps` times, on one thread. Instruction counts are
//! stable where timings are not (this machine has no hardware counters):
//!
//! ```text
//! cargo build --release --example profile_sweep
//! valgrind --tool=callgrind target/release/examples/profile_sweep 1.3 1000 2
//! ```
//!
//! Arguments: n points reps [vehicle k_lo k_hi] (defaults 1.0 1000 2 I 350 8500).

use trackpressure_core::batch::{solve_batch, BatchInput};
use trackpressure_core::presets::paper_vehicle;
use trackpressure_core::Geometry;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, default: &str| args.get(i).cloned().unwrap_or(default.to_string());
    let n: f64 = arg(1, "1.0").parse().expect("n: a number");
    let m: usize = arg(2, "1000").parse().expect("points: a whole number >= 2");
    let reps: usize = arg(3, "2").parse().expect("reps: a whole number");
    let t = paper_vehicle(&arg(4, "I")).expect("vehicle: one of I ... V");
    let k_lo: f64 = arg(5, "350").parse().expect("k_lo: a number");
    let k_hi: f64 = arg(6, "8500").parse().expect("k_hi: a number");
    let ks: Vec<f64> = (0..m)
        .map(|i| k_lo * (k_hi / k_lo).powf(i as f64 / (m - 1) as f64))
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a thread pool");
    let input = BatchInput {
        base: &t,
        overrides: vec![],
        k: &ks,
        n: &[n],
        geometry: Geometry::Exact,
        sensitivities: false,
        neighbours: false,
        index: None,
    };
    for _ in 0..reps {
        std::hint::black_box(solve_batch(&input, Some(&pool)).expect("a batch"));
    }
}
