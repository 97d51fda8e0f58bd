//! A fixed amount of unstructured sweep work for profilers: points read from a raw
//! little-endian f64 file of six rows (n, k, weight, track_width, initial_tension,
//! road_wheel_radius), each `total` long, in the order the sweep solves them (the Python
//! layer's Morton order); `points` of them, as whole lines of the sweep spread evenly over
//! the file (a sample of the whole input space), are solved on one thread, `reps` times.
//!
//! The file of `benches/bench_unstructured.py`'s designs, in that order:
//!
//! ```text
//! python - <<'PY'
//! import numpy as np, trackpressure as tp
//! from trackpressure.batching import ORDER_WEIGHTS, solve_order
//! t, m, rng = tp.paper_vehicle("I"), 10**6, np.random.default_rng(16)
//! f = ["weight", "track_width", "initial_tension", "road_wheel_radius"]
//! d = {x: getattr(t, x) * rng.uniform(0.7, 1.3, m) for x in f}
//! d["road_wheel_radius"] = np.minimum(d["road_wheel_radius"], 0.37)
//! k = np.exp(rng.uniform(np.log(300.0), np.log(1e4), m)); n = rng.uniform(0.3, 1.6, m)
//! o = solve_order([n, np.log(k)] + [d[x] for x in f], None, [ORDER_WEIGHTS.get(v, 1) for v in ["n", "k"] + f])
//! np.stack([n[o], k[o]] + [d[x][o] for x in f]).astype("<f8").tofile("designs.bin")
//! PY
//! cargo build --release --example profile_unstructured
//! valgrind --tool=callgrind target/release/examples/profile_unstructured designs.bin 30000
//! ```
//!
//! Arguments: file [points reps] (defaults: all points, 1 rep).

use trackpressure_core::batch::{solve_batch, BatchInput, Field, PointResult};
use trackpressure_core::presets::paper_vehicle;
use trackpressure_core::Geometry;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let bytes = std::fs::read(args.get(1).expect("a file of designs")).expect("readable");
    let all: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect();
    let total = all.len() / 6;
    let m: usize = args
        .get(2)
        .map_or(total, |s| s.parse().expect("points: a whole number"))
        .min(total);
    let reps: usize = args.get(3).map_or(1, |s| s.parse().expect("reps"));
    // whole lines, evenly spread
    let line = trackpressure_core::batch::NEIGHBOUR_LINE;
    let lines = m.div_ceil(line).max(1);
    let stride = ((total / line) / lines).max(1);
    let pick: Vec<usize> = (0..lines)
        .flat_map(|j| (j * stride * line..(j * stride + 1) * line).take_while(|&i| i < total))
        .take(m)
        .collect();
    let m = pick.len();
    let rows: Vec<Vec<f64>> = (0..6)
        .map(|r| pick.iter().map(|&i| all[r * total + i]).collect())
        .collect();
    let row = |r: usize| rows[r].as_slice();
    let t = paper_vehicle("I").expect("vehicle I");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a thread pool");
    let input = BatchInput {
        base: &t,
        overrides: vec![
            (Field::Weight, row(2)),
            (Field::TrackWidth, row(3)),
            (Field::InitialTension, row(4)),
            (Field::RoadWheelRadius, row(5)),
        ],
        k: row(1),
        n: row(0),
        geometry: Geometry::Exact,
        sensitivities: false,
        neighbours: true,
        index: None,
    };
    for _ in 0..reps {
        let t0 = std::time::Instant::now();
        let out = solve_batch(&input, Some(&pool)).expect("a batch");
        let dt = t0.elapsed().as_secs_f64();
        let (mut ok, mut it) = (0usize, 0usize);
        for r in &out {
            if let PointResult::Ok(o, _) = r {
                ok += 1;
                it += o.iterations;
            }
        }
        if std::env::var("BYPOS").is_ok() {
            let mut by = [(0usize, 0usize); 10];
            for (i, r) in out.iter().enumerate() {
                if let PointResult::Ok(o, _) = r {
                    let b = (i % line).min(9);
                    by[b].0 += 1;
                    by[b].1 += o.iterations;
                }
            }
            for (b, (c, it)) in by.iter().enumerate() {
                println!("position {b}: {:.2} iterations", *it as f64 / *c as f64);
            }
        }
        println!(
            "{m} points: {:.0} solves/s on one thread, {:.3} iterations a point, {ok} converged",
            m as f64 / dt,
            it as f64 / ok.max(1) as f64
        );
    }
}
