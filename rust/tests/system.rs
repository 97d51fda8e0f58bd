//! System-level tests of the core against the paper, closed forms and physics.

use trackpressure_core::outputs::{rowland_mmp, Outputs};
use trackpressure_core::params::{Geometry, Terrain, TrackSystem};
use trackpressure_core::presets::{paper_track_pitch, paper_vehicle, PAPER_VEHICLES};
use trackpressure_core::solve::solve;

fn run(t: &TrackSystem, k: f64, n: f64, g: Geometry) -> Outputs {
    let terrain = Terrain { k, n };
    let sol = solve(t, terrain, g).unwrap_or_else(|e| panic!("k={k} n={n}: {e}"));
    Outputs::new(t, terrain, &sol)
}

/// Table 2 of the paper (n = 1): MMP at k = 350 and 8500, and Rowland's MMP.
const TABLE2: [(&str, f64, f64, f64); 5] = [
    ("I", 89.3, 238.1, 195.2),
    ("II", 78.8, 259.5, 249.8),
    ("III", 99.4, 278.9, 269.7),
    ("IV", 55.3, 164.3, 134.2),
    ("V", 39.4, 119.1, 89.7),
];

/// Every MMP of Table 2 within `tol` (relative) with the given geometry.
fn check_table2(geometry: Geometry, tol: f64) {
    for (name, soft, firm, _) in TABLE2 {
        let t = paper_vehicle(name).unwrap();
        for (k, want) in [(350.0, soft), (8500.0, firm)] {
            let o = run(&t, k, 1.0, geometry);
            let dev = (o.mmp / want - 1.0).abs();
            assert!(
                dev < tol,
                "{name} k={k} {geometry:?}: MMP {} vs {want} ({:.2} %)",
                o.mmp,
                dev * 100.0
            );
        }
    }
}

#[test]
fn table2_exact_within_half_percent() {
    check_table2(Geometry::Exact, 0.005);
}

#[test]
fn table2_linearized_within_one_percent() {
    check_table2(Geometry::Linearized, 0.01);
}

#[test]
fn table2_rowland() {
    for (name, _, _, want) in TABLE2 {
        let t = paper_vehicle(name).unwrap();
        let v = rowland_mmp(&t, paper_track_pitch(name).unwrap());
        assert!((v - want).abs() <= 0.1, "{name}: Rowland {v} vs {want}");
    }
}

#[test]
fn quoted_ratios() {
    let i = paper_vehicle("I").unwrap();
    let ii = paper_vehicle("II").unwrap();
    let iii = paper_vehicle("III").unwrap();
    let o = run(&i, 350.0, 1.0, Geometry::Exact);
    assert!(
        (o.mmp / o.mgp - 1.17).abs() < 0.005,
        "I MMP/MGP = {}",
        o.mmp / o.mgp
    );
    let o2 = run(&ii, 8500.0, 1.0, Geometry::Exact);
    assert!(
        (o2.mmp / o2.mgp - 3.7).abs() < 0.05,
        "II MMP/MGP = {}",
        o2.mmp / o2.mgp
    );
    let o3 = run(&iii, 350.0, 1.0, Geometry::Exact);
    let rel = (o3.ngp - o3.mgp) / o3.mgp * 100.0;
    assert!((rel - 28.9).abs() < 0.1, "III (NGP-MGP)/MGP = {rel} %");
    let o4 = run(&ii, 350.0, 1.0, Geometry::Exact);
    assert!(
        (o2.mmp / o4.mmp - 3.3).abs() < 0.05,
        "II ratio = {}",
        o2.mmp / o4.mmp
    );
}

#[test]
fn slopes_small_and_mmp_increasing_in_k() {
    for name in PAPER_VEHICLES {
        let t = paper_vehicle(name).unwrap();
        let mut last = 0.0;
        for i in 0..=20 {
            let k = 350.0 * (8500.0f64 / 350.0).powf(i as f64 / 20.0);
            let o = run(&t, k, 1.0, Geometry::Exact);
            assert!(
                o.average_slope.to_degrees() < 11.0,
                "{name} k={k}: {}",
                o.average_slope.to_degrees()
            );
            assert!(o.mmp > last, "{name}: MMP not increasing at k={k}");
            last = o.mmp;
        }
    }
}

/// n = 1: the track between wheels is z = z_m cosh(sqrt(k/H) x) (eq. 14), and the wheel
/// integrals have closed forms; the solution must satisfy them.
#[test]
fn n1_closed_forms() {
    for name in PAPER_VEHICLES {
        let t = paper_vehicle(name).unwrap();
        for k in [350.0, 2000.0, 8500.0, 50000.0] {
            let terrain = Terrain { k, n: 1.0 };
            let sol = solve(&t, terrain, Geometry::Exact).unwrap();
            let st = &sol.state;
            let a = (k / st.h).sqrt();
            let zc = st.z_m * (a * st.x_c).cosh();
            let slope = st.z_m * a * (a * st.x_c).sinh();
            assert!(
                (zc / st.z_c - 1.0).abs() < 1e-9,
                "{name} {k}: z_c {zc} vs {}",
                st.z_c
            );
            assert!(
                (slope / st.phi_c.tan() - 1.0).abs() < 1e-9,
                "{name} {k}: slope"
            );
            // R2 / (b k r) = ∫_0^φc (r cos φ − r + s) cos φ dφ
            let r = t.road_wheel_radius;
            let w = |p: f64| r * (p / 2.0 + (2.0 * p).sin() / 4.0) + (st.s - r) * p.sin();
            let r2 = t.track_width * k * r * w(st.phi_c);
            let r3 = t.track_width * k * r * w(st.phi_s);
            assert!((r2 / st.r2 - 1.0).abs() < 1e-10);
            assert!((r3 / st.r3 - 1.0).abs() < 1e-10);
            // R1 = bH tan φc = b k ∫_0^{xc} z dx = b k z_m sinh(a xc)/a
            let r1 = t.track_width * k * st.z_m * (a * st.x_c).sinh() / a;
            assert!((r1 / st.r1 - 1.0).abs() < 1e-9);
            let load = 4.0 * ((t.road_wheels as f64 - 1.0) * (r1 + r2) + r3);
            assert!((load / t.weight - 1.0).abs() < 1e-9);
        }
    }
}

/// n < 1 on firm terrain: the track lies on the surface over |x| ≤ x0, and beyond it
/// z = [((1−n)/2) sqrt(2k/((n+1)H)) (x − x0)]^{2/(1−n)} (docs/model.md §6).
#[test]
fn liftoff_closed_form() {
    let mut seen = 0;
    for name in PAPER_VEHICLES {
        let t = paper_vehicle(name).unwrap();
        for n in [0.2, 0.5, 0.7] {
            let k = t.nominal_pressure() / 0.002f64.powf(n);
            let terrain = Terrain { k, n };
            let st = solve(&t, terrain, Geometry::Exact).unwrap().state;
            if st.x0 <= 0.0 {
                continue;
            }
            seen += 1;
            assert_eq!(st.z_m, 0.0);
            let c = (1.0 - n) / 2.0 * (2.0 * k / ((n + 1.0) * st.h)).sqrt();
            let e = 2.0 / (1.0 - n);
            let z = (c * (st.x_c - st.x0)).powf(e);
            let dz = e * c * (c * (st.x_c - st.x0)).powf(e - 1.0);
            assert!(
                (z / st.z_c - 1.0).abs() < 1e-9,
                "{name} n={n}: {z} vs {}",
                st.z_c
            );
            assert!(
                (dz / st.phi_c.tan() - 1.0).abs() < 1e-9,
                "{name} n={n}: slope"
            );
        }
    }
    assert!(seen >= 10, "lift-off seen only {seen} times");
}

/// Lift-off is continuous: solving across the transition gives a smooth MMP in k.
#[test]
fn liftoff_transition_is_continuous() {
    let t = paper_vehicle("I").unwrap();
    let n = 0.5;
    let ks: Vec<f64> = (0..60).map(|i| 900.0 + 10.0 * i as f64).collect();
    let outs: Vec<Outputs> = ks.iter().map(|&k| run(&t, k, n, Geometry::Exact)).collect();
    assert!(outs.first().unwrap().liftoff_half_length == 0.0);
    assert!(outs.last().unwrap().liftoff_half_length > 0.0);
    // second differences of MMP stay small (no jump at the transition)
    for w in outs.windows(3) {
        let d2 = w[0].mmp - 2.0 * w[1].mmp + w[2].mmp;
        assert!(d2.abs() < 0.05, "second difference {d2}");
    }
}

/// It converges over the whole domain of the parameters without a starting point.
#[test]
fn converges_over_the_domain() {
    let mut failures = Vec::new();
    let mut tiny_q = 0;
    for name in PAPER_VEHICLES {
        let t = paper_vehicle(name).unwrap();
        let pbar = t.nominal_pressure();
        for &n in &[0.2, 0.35, 0.5, 0.7, 0.9, 0.99, 1.0, 1.01, 1.3, 1.6, 2.0] {
            let kmin = pbar / t.road_wheel_radius.powf(n);
            let kmax = pbar / 0.001f64.powf(n);
            for i in 0..=12 {
                let k = kmin * (kmax / kmin).powf(i as f64 / 12.0);
                for g in [Geometry::Exact, Geometry::Linearized] {
                    match solve(&t, Terrain { k, n }, g) {
                        Ok(s) => {
                            assert!(
                                s.residual < 1e-10,
                                "{name} n={n} k={k}: residual {}",
                                s.residual
                            );
                            if s.state.ln_q < (1e-9f64).ln() {
                                tiny_q += 1;
                            }
                        }
                        Err(e) => failures.push(format!("{name} n={n} k={k} {g:?}: {e}")),
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
    assert!(tiny_q > 0, "the domain should include z_m/z_c < 1e-9");
}

#[test]
fn special_cases_rigid_fixed_weightless() {
    let base = paper_vehicle("I").unwrap();
    let mut rigid = base.clone();
    rigid.suspension_stiffness = f64::INFINITY;
    rigid.tensioner_stiffness = f64::INFINITY;
    let o = run(&rigid, 2000.0, 1.0, Geometry::Exact);
    assert_eq!(o.suspension_compression, 0.0);
    assert_eq!(o.tensioner_compression, 0.0);
    assert!((o.sprocket_angle - rigid.sprocket_angle).abs() < 1e-15);
    let mut light = base.clone();
    light.track_weight = 0.0;
    light.rollers = 0;
    let o = run(&light, 2000.0, 1.0, Geometry::Exact);
    assert!(o.residual < 1e-10);
    let mut spans = base.clone();
    spans.upper_spans = Some(vec![0.9, 1.1, 1.2, 1.0, 1.3]);
    let o = run(&spans, 2000.0, 1.0, Geometry::Exact);
    assert!(o.residual < 1e-10);
    let mut two = base.clone();
    two.road_wheels = 2;
    two.road_wheel_span = 1.5;
    let o = run(&two, 2000.0, 0.8, Geometry::Exact);
    assert!(o.residual < 1e-10);
}

#[test]
fn exact_and_linearized_agree_to_about_one_percent() {
    for name in PAPER_VEHICLES {
        let t = paper_vehicle(name).unwrap();
        for k in [350.0, 2000.0, 8500.0] {
            let a = run(&t, k, 1.0, Geometry::Exact);
            let b = run(&t, k, 1.0, Geometry::Linearized);
            assert!(
                (a.mmp / b.mmp - 1.0).abs() < 0.015,
                "{name} {k}: {} vs {}",
                a.mmp,
                b.mmp
            );
            assert!(a.mmp != b.mmp);
        }
    }
}

#[test]
fn invalid_inputs_are_named() {
    let t = paper_vehicle("I").unwrap();
    let cases: Vec<(TrackSystem, &str)> = vec![
        (
            TrackSystem {
                weight: -1.0,
                ..t.clone()
            },
            "weight",
        ),
        (
            TrackSystem {
                track_width: 0.0,
                ..t.clone()
            },
            "track_width",
        ),
        (
            TrackSystem {
                road_wheels: 1,
                ..t.clone()
            },
            "road_wheels",
        ),
        (
            TrackSystem {
                sprocket_angle: 0.0,
                ..t.clone()
            },
            "sprocket_angle_deg",
        ),
        (
            TrackSystem {
                idler_angle: 2.0,
                ..t.clone()
            },
            "idler_angle_deg",
        ),
        (
            TrackSystem {
                suspension_stiffness: f64::NAN,
                ..t.clone()
            },
            "suspension_stiffness",
        ),
        (
            TrackSystem {
                tensioner_stiffness: -5.0,
                ..t.clone()
            },
            "tensioner_stiffness",
        ),
        (
            TrackSystem {
                track_weight: f64::INFINITY,
                ..t.clone()
            },
            "track_weight",
        ),
        (
            TrackSystem {
                upper_spans: Some(vec![1.0]),
                ..t.clone()
            },
            "upper_spans",
        ),
        (
            TrackSystem {
                road_wheel_radius: 0.5,
                ..t.clone()
            },
            "road_wheel_radius",
        ),
    ];
    for (bad, name) in cases {
        match solve(&bad, Terrain { k: 1000.0, n: 1.0 }, Geometry::Exact) {
            Err(trackpressure_core::Error::InvalidParameter { name: got, .. }) => {
                assert_eq!(got, name)
            }
            other => panic!("{name}: {other:?}"),
        }
    }
    for (k, n, name) in [
        (0.0, 1.0, "k"),
        (f64::NAN, 1.0, "k"),
        (100.0, 0.0, "n"),
        (100.0, -1.0, "n"),
    ] {
        match solve(&t, Terrain { k, n }, Geometry::Exact) {
            Err(trackpressure_core::Error::InvalidParameter { name: got, .. }) => {
                assert_eq!(got, name)
            }
            other => panic!("{name}: {other:?}"),
        }
    }
}

/// The analytic Jacobian against central differences of the residuals, at solutions and
/// away from them, over vehicles, n (both branches, lift-off included), k and geometries.
#[test]
fn analytic_jacobian_matches_central_differences() {
    let mut worst: f64 = 0.0;
    let (mut count, mut liftoff) = (0, 0);
    for name in ["I", "II", "III", "IV", "V"] {
        let t = paper_vehicle(name).unwrap();
        let pbar = t.nominal_pressure();
        for &n in &[0.3, 0.7, 0.95, 1.0, 1.3, 2.0] {
            for &zbar in &[0.003, 0.03, 0.15] {
                let k = pbar / f64::powf(zbar, n);
                for geometry in [Geometry::Exact, Geometry::Linearized] {
                    let p = trackpressure_core::solve::Problem::new(&t, Terrain { k, n }, geometry)
                        .unwrap();
                    let sol = trackpressure_core::solve::solve_problem(&p, None).unwrap();
                    for shift in [[0.0, 0.0, 0.0], [0.05, -0.2, 0.3], [-0.1, 0.3, -0.4]] {
                        let y = sol.unknowns + nalgebra::Vector3::from(shift);
                        let Ok((st, jac)) = p.evaluate_with_jacobian(&y, Some(&sol.state)) else {
                            continue;
                        };
                        liftoff += usize::from(st.x0 > 0.0);
                        for j in 0..3 {
                            let h = 1e-6 * (1.0 + y[j].abs());
                            let (mut yp, mut ym) = (y, y);
                            yp[j] += h;
                            ym[j] -= h;
                            let fp = p.evaluate(&yp, Some(&st)).unwrap().f;
                            let fm = p.evaluate(&ym, Some(&st)).unwrap().f;
                            for i in 0..3 {
                                let fd = (fp[i] - fm[i]) / (2.0 * h);
                                // relative to the row's size: entries near 0 are judged by it
                                let row = (0..3).map(|c| jac[(i, c)].abs()).fold(0.0, f64::max);
                                let dev = (jac[(i, j)] - fd).abs() / row;
                                worst = worst.max(dev);
                                count += 1;
                                assert!(
                                    dev < 1e-6,
                                    "{name} n={n} zbar={zbar} {geometry:?} shift={shift:?} \
                                     J[{i},{j}] = {} vs {fd}",
                                    jac[(i, j)]
                                );
                            }
                        }
                    }
                }
            }
        }
    }
    eprintln!("analytic Jacobian: {count} entries ({liftoff} points lifted off), worst deviation {worst:e}");
    assert!(liftoff > 0, "the lift-off branch was not exercised");
}

/// A solution is the state a fresh evaluation gives at its unknowns (the geometry solved
/// from hard ground, not from the iteration's seeds), and that evaluation's residual is
/// converged.
#[test]
fn solutions_are_evaluations_at_their_unknowns() {
    let fields = |st: &trackpressure_core::solve::State| {
        let x = st.susp;
        [
            st.s,
            st.z_m,
            st.z_c,
            st.x0,
            st.h,
            st.t0s,
            x.da,
            x.dc,
            x.dalpha,
            x.dbeta,
            st.r1,
            st.r2,
            st.r3,
            st.length_gain,
            st.length_take_up,
        ]
    };
    let mut worst = 0.0f64;
    for name in ["I", "II", "IV"] {
        let t = paper_vehicle(name).unwrap();
        for &n in &[0.3, 0.8, 1.0, 1.5] {
            for &k in &[350.0, 1500.0, 8500.0] {
                for geometry in [Geometry::Exact, Geometry::Linearized] {
                    let p = trackpressure_core::solve::Problem::new(&t, Terrain { k, n }, geometry)
                        .unwrap();
                    let sol = trackpressure_core::solve::solve_problem(&p, None).unwrap();
                    let full = p.evaluate(&sol.unknowns, None).unwrap();
                    assert!(
                        full.residual() < trackpressure_core::solve::TOLERANCE
                            && sol.residual == sol.state.residual(),
                        "{name} n={n} k={k} {geometry:?}: residual {:e} at the unknowns",
                        full.residual()
                    );
                    let (a, b) = (fields(&sol.state), fields(&full));
                    for i in 0..a.len() {
                        if a[i] == b[i] {
                            continue;
                        }
                        let dev = (a[i] - b[i]).abs() / b[i].abs().max(1e-12);
                        worst = worst.max(dev);
                        assert!(
                            dev < 1e-11,
                            "{name} n={n} k={k} {geometry:?} field {i}: {} vs {}",
                            a[i],
                            b[i]
                        );
                    }
                }
            }
        }
    }
    eprintln!("solutions vs evaluations at their unknowns: worst {worst:e}");
}
