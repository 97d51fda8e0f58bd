use _core::{presets, solve, Geometry, Terrain};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: f64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(1.0);
    for name in presets::PAPER_VEHICLES {
        let t = presets::paper_vehicle(name).unwrap();
        let pbar = t.nominal_pressure();
        let kmin = pbar / t.road_wheel_radius.powf(n);
        let kmax = pbar / 0.001f64.powf(n);
        let ks: Vec<f64> = if args.len() > 2 {
            (0..=20)
                .map(|i| kmin * (kmax / kmin).powf(i as f64 / 20.0))
                .collect()
        } else {
            vec![350.0, 8500.0]
        };
        for k in ks {
            let t0 = std::time::Instant::now();
            match solve(&t, Terrain { k, n }, Geometry::Exact) {
                Ok(s) => println!("{name} k={k:.4e} mmp={:.4} s={:.5} q={:.3e} x0={:.3e} it={} res={:.1e} cont={} {:?}", k * s.state.s.powf(n), s.state.s, s.state.ln_q.exp(), s.state.x0, s.iterations, s.residual, s.continuation, t0.elapsed()),
                Err(e) => println!("{name} k={k:.4e} ERR {e}"),
            }
        }
    }
}
