//! The general sweep of benches/bench_general.py in Rust (vehicle I, cg_offset −0.5 … 0.5 m ×
//! 1000 k, n = 1), for profiling: `valgrind --tool=callgrind
//! target/release/examples/general_grid 12` (12 cg_offset values, RAYON_NUM_THREADS=1).
use trackpressure_core::batch::{BatchInput, Field};
use trackpressure_core::general_batch::solve_general_batch;
use trackpressure_core::presets::paper_vehicle;
use trackpressure_core::Geometry;
fn main() {
    let track = paper_vehicle("I").unwrap();
    let (nc, nk) = (
        std::env::args().nth(1).map_or(100, |a| a.parse().unwrap()),
        1000usize,
    );
    let mut k = Vec::new();
    let mut cg = Vec::new();
    for i in 0..nc {
        for j in 0..nk {
            k.push(350.0 * (8500f64 / 350.0).powf(j as f64 / (nk - 1) as f64));
            cg.push(-0.5 + i as f64 / (nc - 1) as f64);
        }
    }
    let input = BatchInput {
        base: &track,
        overrides: vec![(Field::CgOffset, &cg)],
        k: &k,
        n: &[1.0],
        geometry: Geometry::Exact,
        sensitivities: false,
        neighbours: false,
        index: None,
    };
    let t = std::time::Instant::now();
    let out = solve_general_batch(&input, false).expect("one length");
    println!(
        "{:.0} solves/s ({} points)",
        out.len() as f64 / t.elapsed().as_secs_f64(),
        out.len()
    );
}
