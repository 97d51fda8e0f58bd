//! Fuzzing the core over raw f64 inputs (proptest): whatever the inputs, no panic, no hang,
//! and no NaN returned as a number — an invalid input is an `InvalidParameter` error, a
//! failed solve a `NoConvergence` error, and every solution's outputs are finite (but
//! ln(z_m/z_c), which is −∞ where the track lies on the surface) with its residual within
//! [`trackpressure_core::solve::ACCEPT`]. The number of cases is PROPTEST_CASES (default 256; CI runs
//! the default, a long run sets it higher).

use proptest::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use trackpressure_core::batch::{solve_batch, BatchInput, Field, PointResult};
use trackpressure_core::outputs::{Outputs, COLUMN_NAMES};
use trackpressure_core::params::{Geometry, Terrain, TrackSystem};
use trackpressure_core::section::{shape_integral, span_integrals, Wheel};
use trackpressure_core::solve::{solve, ACCEPT};
use trackpressure_core::Error;

/// Solves that returned a solution (the test checks that the fuzzing reaches the solver).
static SOLVED: AtomicUsize = AtomicUsize::new(0);

/// A value that is usually plausible (within `lo..hi`, log-uniform) and sometimes any f64
/// bit pattern at all (NaN, ±inf, subnormal, huge, negative): one field in 16 (so that
/// about a third of the drawn track systems are valid throughout and get solved).
fn value(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        30 => (lo.ln()..hi.ln()).prop_map(f64::exp),
        1 => any::<f64>(),
        1 => prop_oneof![Just(0.0), Just(-1.0), Just(f64::INFINITY), Just(f64::NAN), Just(1e300)],
    ]
}

fn count(lo: u32, hi: u32) -> impl Strategy<Value = u32> {
    prop_oneof![15 => lo..hi, 1 => any::<u32>()]
}

prop_compose! {
    fn track()(
        weight in value(10.0, 2000.0),
        track_width in value(0.2, 1.2),
        spacing_ratio in value(2.1, 5.0),
        road_wheel_radius in value(0.15, 0.6),
        road_wheels in count(2, 11),
        sprocket_angle in value(0.17, 1.4),
        idler_angle in value(0.17, 1.4),
        idler_height in value(0.1, 1.0),
        sprocket_radius in value(0.1, 0.5),
        idler_radius in value(0.05, 0.5),
        suspension_stiffness in value(20.0, 20000.0),
        tensioner_stiffness in value(100.0, 10000.0),
        track_weight in value(0.001, 3.0),
        rollers in count(0, 7),
        initial_tension in value(3.0, 200.0),
    ) -> TrackSystem {
        let n = road_wheels.clamp(2, 10_000) as f64;
        TrackSystem {
            weight,
            track_width,
            road_wheel_span: spacing_ratio * road_wheel_radius * (n - 1.0),
            road_wheel_radius,
            road_wheels,
            sprocket_angle,
            idler_angle,
            idler_height,
            sprocket_radius,
            idler_radius,
            suspension_stiffness,
            tensioner_stiffness,
            track_weight,
            rollers,
            initial_tension,
            ..TrackSystem::defaults()
        }
    }
}

/// The outputs of a solution: finite, and its residual within ACCEPT.
fn check_outputs(o: &Outputs) -> std::result::Result<(), TestCaseError> {
    for (name, v) in COLUMN_NAMES.iter().zip(o.columns()) {
        let ok = v.is_finite() || (*name == "log_min_sinkage_ratio" && v == f64::NEG_INFINITY);
        prop_assert!(ok, "{} = {} returned as a number", name, v);
    }
    prop_assert!(o.residual <= ACCEPT, "residual {}", o.residual);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn solve_never_panics_nor_returns_nan(
        t in track(),
        zbar in value(0.001, 0.3),
        n in value(0.05, 10.0),
        linearized in any::<bool>(),
    ) {
        let k = t.nominal_pressure() / zbar.powf(n);
        let geometry = if linearized { Geometry::Linearized } else { Geometry::Exact };
        let terrain = Terrain { k, n };
        match solve(&t, terrain, geometry) {
            Ok(sol) => {
                SOLVED.fetch_add(1, Ordering::Relaxed);
                check_outputs(&Outputs::new(&t, terrain, &sol))?
            }
            Err(Error::InvalidParameter { .. }) => {}
            Err(Error::NoConvergence { residual, reason: detail, .. })
            | Err(Error::OutsideModel { residual, detail, .. }) => {
                prop_assert!(!detail.is_empty());
                prop_assert!(residual.is_nan() || residual > ACCEPT, "a failure with residual {}", residual);
            }
        }
    }

    #[test]
    fn batches_never_panic(
        t in track(),
        ks in prop::collection::vec(value(1.0, 1e7), 1..40),
        n in value(0.1, 3.0),
        weights in prop::collection::vec(value(10.0, 2000.0), 1..3),
        wheels in prop::collection::vec(any::<f64>(), 1..3),
    ) {
        let len = ks.len();
        let widen = |v: &Vec<f64>| if v.len() == 1 { v.clone() } else { vec![v[0]; len] };
        let (w, nw) = (widen(&weights), widen(&wheels));
        let input = BatchInput {
            base: &t,
            overrides: vec![(Field::Weight, &w), (Field::RoadWheels, &nw)],
            k: &ks,
            n: &[n],
            geometry: Geometry::Exact,
            sensitivities: false,
            neighbours: false,
            index: None,
        };
        for r in solve_batch(&input, None).unwrap() {
            if let PointResult::Ok(o, _) = r {
                check_outputs(&o)?;
            }
        }
    }

    #[test]
    fn integrals_never_panic(
        n in value(0.01, 10.0),
        lq in prop_oneof![(-800.0f64..0.0), any::<f64>(), Just(f64::NEG_INFINITY)],
        c in value(1e-3, 1e3),
        r in value(0.05, 1.0),
        s_ratio in value(1e-6, 2.0),
        theta in 0.0f64..1.0,
    ) {
        let domain = n > 0.0 && n <= 10.0 && lq <= 0.0 && !lq.is_nan();
        let clock = std::time::Instant::now();
        let i = shape_integral(n, lq);
        let span = span_integrals(n, lq, c);
        prop_assert!(clock.elapsed().as_millis() < 100, "slow: n={} lq={} c={}", n, lq, c);
        if domain && lq < 0.0 && c.is_finite() && c > 0.0 {
            // for n > 1, I grows like q^((1-n)/2) as q -> 0 and may overflow to +inf
            prop_assert!(i.is_finite() || (n > 1.0 && i == f64::INFINITY), "I({}, {}) = {}", n, lq, i);
            prop_assert!(span[1].is_finite(), "E({}, {}, {}) = {:?}", n, lq, c, span);
        }
        let s = s_ratio * r;
        if r.is_finite() && r > 0.0 && s.is_finite() && s > 0.0 {
            let w = Wheel::new(r, s);
            let phi_c = theta * w.phi_s;
            // finite wherever r^n and s^n are (lengths of metres, not 1e127)
            let sizes = (1e-3..1e3).contains(&r) && (1e-6..1e3).contains(&s);
            if sizes && n.is_finite() && n > 0.0 && n <= 10.0 && phi_c > 0.0 {
                let k3 = w.k3_d(n);
                let k2 = w.k2_d(n, phi_c, k3);
                prop_assert!(k3.0.is_finite() && k2.0.is_finite(), "n={} r={} s={} phi_c={}", n, r, s, phi_c);
            }
        }
    }
}

/// The fuzzing reaches the solver: a fair share of the drawn cases are solved.
#[test]
fn fuzzing_reaches_the_solver() {
    solve_never_panics_nor_returns_nan();
    let cases = ProptestConfig::default().cases as usize;
    let solved = SOLVED.load(Ordering::Relaxed);
    assert!(solved * 10 >= cases, "{solved} of {cases} cases solved");
}
