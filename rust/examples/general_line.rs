//! One sweep line of the general model (vehicle I, cg 0.3 m, 128 k values), for profiling:
//! `valgrind --tool=callgrind target/release/examples/general_line 5`.
use trackpressure_core::batch::{BatchInput, Field, PointResult};
use trackpressure_core::general_batch::solve_general_batch;
use trackpressure_core::presets::paper_vehicle;
use trackpressure_core::Geometry;

fn main() {
    let reps: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(20);
    let track = paper_vehicle("I").unwrap();
    let k: Vec<f64> = (0..128)
        .map(|i| 300.0 * (1e4f64 / 300.0).powf(i as f64 / 127.0))
        .collect();
    let cg = [0.3];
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
    let mut it = 0;
    for _ in 0..reps {
        let out = solve_general_batch(&input, false).expect("one length");
        it = out
            .iter()
            .map(|o| match o {
                PointResult::Ok(o, _) => o.iterations,
                PointResult::Failed(e) => panic!("{e}"),
            })
            .sum::<usize>();
    }
    println!(
        "{:.1} us a point, {:.2} iterations a point",
        t.elapsed().as_secs_f64() * 1e6 / (reps * k.len()) as f64,
        it as f64 / k.len() as f64
    );
}
