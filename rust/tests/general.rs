//! The general model (CG anywhere, a spring per wheel) against the periodic solver, exact
//! linearity, mirror symmetry, continuity, physics and its regimes.

use trackpressure_core::error::Error;
use trackpressure_core::general::{solve_general, GeneralProblem, Layout, Regime};
use trackpressure_core::params::{Geometry, Terrain, TrackSystem};
use trackpressure_core::presets::{paper_vehicle, PAPER_VEHICLES};
use trackpressure_core::solve::{solve, ACCEPT};

mod common;
use common::uniform_from;

fn rigid(name: &str) -> TrackSystem {
    let mut t = paper_vehicle(name).unwrap();
    t.suspension_stiffness = f64::INFINITY;
    t
}

fn general(
    t: &TrackSystem,
    cg: f64,
    k: f64,
    n: f64,
) -> trackpressure_core::general::GeneralSolution {
    let layout = Layout::new(t, cg, None, None).unwrap();
    solve_general(t, &layout, Terrain { k, n })
        .unwrap_or_else(|e| panic!("cg={cg} k={k} n={n}: {e}"))
}

/// A paper vehicle with its weight (kN), track width (m), initial tension (kN/m) and
/// suspension stiffness (kN/m) replaced, and a stiffness for each wheel (kN/m).
fn changed(name: &str, [w, b, t0, ks]: [f64; 4], wheels: &[f64]) -> TrackSystem {
    let mut t = paper_vehicle(name).unwrap();
    (t.weight, t.track_width, t.initial_tension) = (w, b, t0);
    t.suspension_stiffness = ks;
    t.wheel_stiffness = Some(wheels.to_vec());
    t
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn rigid_cg_middle_is_the_periodic_solution() {
    for name in PAPER_VEHICLES {
        let t = rigid(name);
        for (k, n) in [
            (350.0, 1.0),
            (8500.0, 1.0),
            (2000.0, 0.5),
            (3000.0, 1.4),
            (20000.0, 0.3),
        ] {
            let p = solve(&t, Terrain { k, n }, Geometry::Exact).unwrap().state;
            let g = general(&t, 0.0, k, n).state;
            for (i, &s) in g.sinkage.iter().enumerate() {
                assert!(
                    rel(s, p.s) < 1e-9,
                    "{name} k={k} n={n} wheel {i}: {s} vs {}",
                    p.s
                );
            }
            for sp in &g.spans {
                assert!(
                    rel(sp.h, p.h) < 1e-9,
                    "{name} k={k} n={n}: H {} vs {}",
                    sp.h,
                    p.h
                );
                assert!((sp.phi_l - p.phi_c).abs() < 1e-9 && (sp.phi_r - p.phi_c).abs() < 1e-9);
            }
            assert!(rel(g.tension_idler, p.t0s) < 1e-9);
            assert!(rel(g.tension_sprocket, p.t0s) < 1e-9);
            assert!(
                g.slope.abs() < 1e-9,
                "{name} k={k} n={n}: pitch {}",
                g.slope
            );
        }
    }
}

#[test]
fn rigid_suspension_sinkage_exactly_linear_in_the_station() {
    for (name, cg, k, n) in [
        ("I", 0.4, 2000.0, 1.0),
        ("II", -0.5, 800.0, 0.7),
        ("III", 0.3, 5000.0, 1.5),
    ] {
        let t = rigid(name);
        let g = general(&t, cg, k, n).state;
        let s = &g.sinkage;
        let slope = (s[s.len() - 1] - s[0]) / t.road_wheel_span;
        let xs = Layout::new(&t, cg, None, None).unwrap().stations;
        for (i, (&si, &x)) in s.iter().zip(&xs).enumerate() {
            let line = s[0] + slope * x;
            assert!(
                (si - line).abs() < 1e-12 * s[0].max(1e-3),
                "{name} wheel {i}: {si} vs {line}"
            );
        }
        // the hull's slope is the sinkage's: tan ψ = −ds/dx
        assert!((g.slope + slope).abs() < 1e-12, "{} vs {}", g.slope, -slope);
    }
}

#[test]
fn equilibrium_and_the_springs_hold_at_the_returned_state() {
    for (name, cg, k, n, stiff) in [
        ("I", 0.3, 2000.0, 1.0, true),
        ("I", 0.6, 300.0, 0.5, false),
        ("II", -0.5, 8500.0, 1.0, false),
        ("V", -0.3, 600.0, 1.2, false),
    ] {
        let t = if stiff {
            rigid(name)
        } else {
            paper_vehicle(name).unwrap()
        };
        let layout = Layout::new(&t, cg, None, None).unwrap();
        let sol = solve_general(&t, &layout, Terrain { k, n }).unwrap();
        let st = &sol.state;
        assert!(
            rel(st.reaction, 0.5 * t.weight) < 1e-12,
            "{name}: {}",
            st.reaction
        );
        assert!(
            st.moment.abs() < 1e-11 * t.weight * t.road_wheel_span,
            "{name}: {}",
            st.moment
        );
        // the state is a fresh evaluation at the returned unknowns
        let p = GeneralProblem::new(&t, layout.clone(), Terrain { k, n }).unwrap();
        let again = p.evaluate(&sol.unknowns, &sol.modes, None).unwrap();
        assert!(again.residual() <= ACCEPT, "{name}: {}", again.residual());
        assert!(sol.residual <= 1e-12, "{name}: {}", sol.residual);
        // every finite spring carries its wheel's load: k_i Δa_i = F_i − F_i⁰ is a
        // residual; here the load total: Σ F_i = W/2 + pulls at the sprocket and idler
        let b = t.track_width;
        let pulls = b
            * (st.tension_sprocket * st.sprocket_angle.sin()
                + st.tension_idler * st.idler_angle.sin());
        let total: f64 = st.load.iter().sum();
        assert!(
            rel(total, 0.5 * t.weight + pulls) < 1e-10,
            "{name}: {total}"
        );
        // track length: the lower run's growth is the take-up
        assert!((st.length_gain - st.length_take_up).abs() < 1e-11 * t.road_wheel_span);
    }
}

#[test]
fn mirror_image_for_a_symmetric_layout() {
    // equal sprocket and idler geometry, a fixed idler, a straight upper run
    let mut t = paper_vehicle("IV").unwrap();
    t.sprocket_radius = t.idler_radius;
    t.sprocket_angle = t.idler_angle;
    t.tensioner_stiffness = f64::INFINITY;
    t.track_weight = 0.0;
    for (cg, k, n) in [(0.3, 1500.0, 1.0), (0.2, 400.0, 0.6)] {
        let a = general(&t, cg, k, n).state;
        let b = general(&t, -cg, k, n).state;
        let nw = a.sinkage.len();
        for i in 0..nw {
            assert!(rel(a.sinkage[i], b.sinkage[nw - 1 - i]) < 1e-9, "wheel {i}");
            assert!(rel(a.load[i], b.load[nw - 1 - i]) < 1e-9, "wheel {i}");
        }
        assert!(rel(a.slope, -b.slope) < 1e-9);
    }
}

#[test]
fn continuous_through_zero_and_monotone_in_the_offset() {
    let t = paper_vehicle("I").unwrap();
    let (k, n) = (2000.0, 1.0);
    let z = general(&t, 0.0, k, n).state;
    let eps = 1e-6;
    let p = general(&t, eps, k, n).state;
    let m = general(&t, -eps, k, n).state;
    for i in 0..z.sinkage.len() {
        let (a, b, c) = (m.sinkage[i], z.sinkage[i], p.sinkage[i]);
        // first-order change, no jump: the centred second difference is O(eps²)
        assert!((a - 2.0 * b + c).abs() < 1e-10, "wheel {i}: {a} {b} {c}");
        assert!((c - a).abs() < 1e-4 * eps.max(1e-12) * 1e4, "wheel {i}");
    }
    // the CG toward the sprocket end: the sprocket-end wheel sinks deeper and carries more
    let far = general(&t, 0.4, k, n).state;
    assert!(far.sinkage[0] > z.sinkage[0] && far.load[0] > z.load[0]);
    let nw = z.sinkage.len();
    assert!(far.sinkage[nw - 1] < z.sinkage[nw - 1] && far.load[nw - 1] < z.load[nw - 1]);
    assert!(far.slope > 0.0, "sprocket end down");
}

#[test]
fn every_span_regime_occurs() {
    // valley everywhere on moderate ground
    let g = general(&paper_vehicle("I").unwrap(), 0.3, 2000.0, 1.0).state;
    assert!(g.spans.iter().all(|s| s.regime == Regime::Valley));
    // on the surface between wheels: n < 1 on firm ground
    let g = general(&paper_vehicle("I").unwrap(), 0.5, 20000.0, 0.3).state;
    assert!(g
        .spans
        .iter()
        .any(|s| s.regime == Regime::Surface && s.flat > 0.0));
    // no interior minimum: the tensioning-end wheel shallow, with C > 0 and with C < 0
    let g = general(&rigid("I"), 0.96, 1000.0, 1.0).state;
    let last = g.spans.last().unwrap();
    assert_eq!(last.regime, Regime::Monotone);
    assert!(last.c > 0.0 && last.phi_r < 0.0);
    let g = general(&rigid("I"), 0.985, 1000.0, 1.0).state;
    let last = g.spans.last().unwrap();
    assert!(last.regime == Regime::Monotone && last.c < 0.0);
}

#[test]
fn a_wheel_rising_out_of_the_terrain_runs_in_the_air() {
    // rigid: the sinkage stays exactly linear in the station, above the surface too
    let t = rigid("I");
    let terrain = Terrain { k: 1000.0, n: 1.0 };
    let layout = Layout::new(&t, 1.2, None, None).unwrap();
    let sol = solve_general(&t, &layout, terrain).unwrap();
    let st = &sol.state;
    let s = &st.sinkage;
    let nw = s.len();
    assert!(s[nw - 1] < 0.0, "{s:?}");
    let last = st.spans.last().unwrap();
    assert_eq!(last.regime, Regime::Leaves);
    assert!(last.c < 0.0 && last.air > 0.0 && last.phi_r < 0.0);
    let xs = &layout.stations;
    for i in 1..nw - 1 {
        let lin = s[0] + (s[nw - 1] - s[0]) * xs[i] / xs[nw - 1];
        assert!((s[i] - lin).abs() < 1e-12, "{i}: {} {lin}", s[i]);
    }
    // from the sampled curve: the pressure carries W/2 with its resultant under the CG,
    // the track above the surface is straight and carries none
    let curve = trackpressure_core::general::GeneralCurve::new(&t, &layout, terrain, st);
    let prof = curve.profile(4000);
    let (x, z, p) = (&prof.x, &prof.z, &prof.p);
    let x_g = 0.5 * t.road_wheel_span - 1.2;
    let (mut f, mut m) = (0.0, 0.0);
    for i in 1..x.len() {
        let dx = x[i] - x[i - 1];
        f += 0.5 * dx * (p[i] + p[i - 1]);
        m += 0.5 * dx * (p[i] * (x[i] - x_g) + p[i - 1] * (x[i - 1] - x_g));
    }
    let b = t.track_width;
    assert!(rel(b * f, 0.5 * t.weight) < 1e-5, "{}", b * f);
    assert!((b * m).abs() < 1e-5 * t.weight * t.road_wheel_span, "{m}");
    let air: Vec<usize> = (0..x.len()).filter(|&i| z[i] < 0.0).collect();
    assert!(air.len() > 10);
    for w in air.windows(3) {
        let (i, j, k) = (w[0], w[1], w[2]);
        if k == i + 2 && x[k] > x[i] && x[i] > last.x_l {
            let lin = z[i] + (z[k] - z[i]) * (x[j] - x[i]) / (x[k] - x[i]);
            assert!((z[j] - lin).abs() < 1e-12, "{} {} {}", x[j], z[j], lin);
            assert_eq!(p[j], 0.0);
        }
    }
}

#[test]
fn layout_validation_names_the_parameter() {
    let t = paper_vehicle("I").unwrap();
    let name = |e: Error| match e {
        Error::InvalidParameter { name, .. } => name,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        name(Layout::new(&t, 3.0, None, None).unwrap_err()),
        "cg_offset"
    );
    assert_eq!(
        name(Layout::new(&t, f64::NAN, None, None).unwrap_err()),
        "cg_offset"
    );
    let n = t.road_wheels as usize;
    assert_eq!(
        name(Layout::new(&t, 0.0, Some(vec![0.0; n - 1]), None).unwrap_err()),
        "wheel_positions"
    );
    let mut xs = Layout::periodic(&t).stations;
    xs[1] = xs[2] - 0.1; // overlapping wheels
    assert_eq!(
        name(Layout::new(&t, 0.0, Some(xs), None).unwrap_err()),
        "wheel_positions"
    );
    assert_eq!(
        name(Layout::new(&t, 0.0, None, Some(vec![-1.0; n])).unwrap_err()),
        "wheel_stiffness"
    );
    assert!(Layout::new(&t, 0.0, None, Some(vec![f64::INFINITY; n])).is_ok());
}

#[test]
fn unequal_stations_and_stiffnesses_solve() {
    let t = paper_vehicle("I").unwrap();
    let mut xs = Layout::periodic(&t).stations;
    xs[1] += 0.04;
    xs[4] -= 0.03;
    let n = xs.len();
    let mut ks: Vec<f64> = vec![t.suspension_stiffness / n as f64; n];
    ks[0] *= 2.0;
    ks[3] = f64::INFINITY;
    let layout = Layout::new(&t, 0.2, Some(xs), Some(ks)).unwrap();
    let sol = solve_general(&t, &layout, Terrain { k: 1500.0, n: 0.9 }).unwrap();
    assert!(sol.residual <= 1e-12);
    assert!(
        sol.state.compression[3].abs() < 1e-12,
        "the rigid wheel does not compress"
    );
}

/// Random designs over a wide domain (the five vehicles, rigid or sprung, the CG within
/// ±0.3 L, n 0.3–1.6, k from soft to firm): every returned solution, the lifted ones
/// included, is a solution when its equations are evaluated afresh at its unknowns, with
/// the weight carried and no wheel pulling the track up.
#[test]
fn random_designs_are_solutions_evaluated_afresh() {
    let mut uniform = uniform_from(0x2545_F491_4F6C_DD1D);
    let (mut solved, mut lifted, mut tried) = (0, 0, 0);
    for _ in 0..80 {
        let name = PAPER_VEHICLES[(uniform() * 5.0) as usize % 5];
        let mut t = paper_vehicle(name).unwrap();
        if uniform() < 0.3 {
            t.suspension_stiffness = f64::INFINITY;
        }
        let n = 0.3 + 1.3 * uniform();
        let ngp = t.nominal_pressure();
        let (lo, hi) = (
            (ngp / (0.5 * t.road_wheel_radius).powf(n)).ln(),
            (ngp / 0.002f64.powf(n)).ln(),
        );
        let terrain = Terrain {
            k: (lo + (hi - lo) * uniform()).exp(),
            n,
        };
        let cg = (uniform() - 0.5) * 0.6 * t.road_wheel_span;
        let layout = Layout::new(&t, cg, None, None).unwrap();
        tried += 1;
        let Ok(sol) = solve_general(&t, &layout, terrain) else {
            continue;
        };
        solved += 1;
        // (in the problem with the solution's wheels off the track off it)
        let off: Vec<bool> = sol.state.on_track.iter().map(|&o| !o).collect();
        let p = GeneralProblem::new(&t, layout.clone(), terrain)
            .unwrap()
            .with_off(&off);
        let again = p.evaluate(&sol.unknowns, &sol.modes, None).unwrap();
        assert!(
            again.residual() <= ACCEPT,
            "{name} cg {cg} {terrain:?}: {}",
            again.residual()
        );
        assert!(rel(again.reaction, 0.5 * t.weight) < 1e-9);
        assert!(again.load.iter().all(|&f| f >= 0.0), "{:?}", again.load);
        lifted += usize::from(again.sinkage.iter().any(|&s| s <= 0.0));
    }
    assert!(solved * 20 >= tried * 19, "{solved} of {tried}");
    assert!(lifted >= 5, "{lifted} lifted of {solved}");
}

/// A solve started from a nearby design's solution (`solve_general_near`: the explorer's
/// slider, the pitch moment's iteration at a hitch) is a solution when its equations are
/// evaluated afresh, over random designs and random steps in CG offset, terrain stiffness
/// and pitch moment — and the cold solve's where both converge.
#[test]
fn solves_from_a_nearby_solution_are_solutions_evaluated_afresh() {
    use trackpressure_core::general_batch::{solve_general_near, NearStart};
    let mut uniform = uniform_from(0x9E37_79B9_7F4A_7C15);
    let (mut checked, mut lifted) = (0, 0);
    for _ in 0..60 {
        let name = PAPER_VEHICLES[(uniform() * 5.0) as usize % 5];
        let t = paper_vehicle(name).unwrap();
        let n = 0.3 + 1.3 * uniform();
        let ngp = t.nominal_pressure();
        let k = ngp / (0.005 + 0.1 * uniform()).powf(n);
        let cg = (uniform() - 0.5) * 0.5 * t.road_wheel_span;
        let Ok(first) = solve_general(
            &t,
            &Layout::new(&t, cg, None, None).unwrap(),
            Terrain { k, n },
        ) else {
            continue;
        };
        let near = NearStart::of(&first, &t, Terrain { k, n });
        // the next design: a step in each
        let terrain = Terrain {
            k: k * (0.3 * (uniform() - 0.5)).exp(),
            n,
        };
        let moment = (uniform() - 0.5) * 0.05 * t.weight * t.road_wheel_span;
        let layout = Layout::new(
            &t,
            cg + (uniform() - 0.5) * 0.1 * t.road_wheel_span,
            None,
            None,
        )
        .unwrap()
        .with_pitch_moment(moment)
        .unwrap();
        let Ok(sol) = solve_general_near(&t, &layout, terrain, &near) else {
            continue;
        };
        let off: Vec<bool> = sol.state.on_track.iter().map(|&o| !o).collect();
        let p = GeneralProblem::new(&t, layout.clone(), terrain)
            .unwrap()
            .with_off(&off);
        let again = p.evaluate(&sol.unknowns, &sol.modes, None).unwrap();
        assert!(again.residual() <= ACCEPT, "{name}: {}", again.residual());
        assert!(again.load.iter().all(|&f| f >= 0.0), "{:?}", again.load);
        if let Ok(cold) = solve_general(&t, &layout, terrain) {
            for (a, b) in sol.state.sinkage.iter().zip(&cold.state.sinkage) {
                assert!(
                    (a - b).abs() <= 1e-9 * t.road_wheel_radius,
                    "{name}: {a} vs {b}"
                );
            }
        }
        checked += 1;
        lifted += usize::from(again.sinkage.iter().any(|&s| s <= 0.0));
    }
    assert!(checked >= 50, "{checked} checked");
    assert!(lifted >= 3, "{lifted} lifted");
}

/// A design whose light end lifts so far that an inner wheel in the air loses its load:
/// vehicle I, lighter and narrower, with soft and unequal springs, on a stiff terrain of
/// n 0.449, its CG 1.41–1.5 m forward. Near 1.421 m road wheel 5's spring force passes
/// zero; over a wheel in the air the track's bend there vanishes, and a run with the wheel
/// on the track cannot cross it: beyond it the wheel leaves the track (load 0, clear of
/// it). Each cold solve, and each point of a sweep along the CG starting from the last,
/// is a solution when its equations are evaluated afresh, carries the weight, and the
/// branch is continuous across the switch.
#[test]
fn an_inner_wheel_in_the_air_unloaded_leaves_the_track() {
    use trackpressure_core::batch::{BatchInput, Field, PointResult};
    use trackpressure_core::general_batch::solve_general_batch;
    let t = changed(
        "I",
        [355.49, 0.8381, 55.78, 2314.9],
        &[500.36, 257.95, 221.43, 205.94, 538.12, 348.82, 563.72],
    );
    let terrain = Terrain {
        k: 5083.6,
        n: 0.449,
    };
    let cgs: Vec<f64> = (0..19).map(|i| 1.41 + 0.005 * i as f64).collect();
    let mut sinkages = Vec::new();
    // road wheel 5's load and clearance along the CG
    let mut wheel5 = Vec::new();
    for &cg in &cgs {
        let mut tc = t.clone();
        tc.cg_offset = cg;
        let layout = Layout::of(&tc).unwrap();
        let sol = solve_general(&tc, &layout, terrain).unwrap_or_else(|e| panic!("cg {cg}: {e}"));
        let st = &sol.state;
        let off: Vec<bool> = st.on_track.iter().map(|&o| !o).collect();
        assert_eq!(
            off[4],
            cg > 1.421,
            "cg {cg}: on the track {:?}",
            st.on_track
        );
        assert!(off.iter().enumerate().all(|(i, &o)| !o || i == 4));
        let p = GeneralProblem::new(&tc, layout.clone(), terrain)
            .unwrap()
            .with_off(&off);
        let again = p.evaluate(&sol.unknowns, &sol.modes, None).unwrap();
        assert!(again.residual() <= ACCEPT, "cg {cg}: {}", again.residual());
        assert!(rel(again.reaction, 0.5 * tc.weight) < 1e-9);
        assert!(st.load.iter().all(|&f| f >= 0.0), "cg {cg}: {:?}", st.load);
        if off[4] {
            assert_eq!(st.load[4], 0.0);
            assert!(st.clearance[4] > 0.0, "cg {cg}: {}", st.clearance[4]);
        }
        sinkages.push(st.wheel_sinkage.clone());
        wheel5.push((st.load[4], st.clearance[4]));
    }
    // the switch where the wheel's load reaches zero: the load extrapolated linearly from
    // the last two CG offsets on the track, and the clearance from the first two off it,
    // both reach zero within the step the switch falls in
    let first_off = wheel5.iter().position(|&(f, _)| f == 0.0).unwrap();
    assert!(first_off >= 2 && first_off + 2 <= cgs.len());
    let zero = |i: usize, j: usize, v: fn((f64, f64)) -> f64| {
        let (a, b) = (v(wheel5[i]), v(wheel5[j]));
        cgs[j] - b * (cgs[j] - cgs[i]) / (b - a)
    };
    let by_load = zero(first_off - 2, first_off - 1, |w| w.0);
    let by_clearance = zero(first_off + 1, first_off, |w| w.1);
    for x in [by_load, by_clearance] {
        assert!(
            cgs[first_off - 1] <= x && x <= cgs[first_off],
            "{x} outside {} … {}",
            cgs[first_off - 1],
            cgs[first_off]
        );
    }
    // continuous: no step across the switch larger than twice the largest step beside it
    let step = |i: usize| {
        sinkages[i]
            .iter()
            .zip(&sinkages[i + 1])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let across = step(first_off - 1);
    let beside = (first_off..first_off + 3).map(step).fold(0.0, f64::max);
    assert!(across <= 2.0 * beside, "{across} across, {beside} beside");
    // a sweep along the CG, each point from the last: the cold solves' answers
    let input = BatchInput {
        base: &t,
        overrides: vec![(Field::CgOffset, &cgs)],
        k: &[terrain.k],
        n: &[terrain.n],
        geometry: Geometry::Exact,
        sensitivities: false,
        neighbours: false,
        index: None,
    };
    let out = solve_general_batch(&input, false).unwrap();
    for (i, r) in out.iter().enumerate() {
        let PointResult::Ok(o, _) = r else {
            panic!("cg {}: failed", cgs[i]);
        };
        for (a, b) in o.wheel_sinkage.iter().zip(&sinkages[i]) {
            assert!(
                (a - b).abs() <= 1e-9 * t.road_wheel_radius,
                "cg {}: {a} vs {b}",
                cgs[i]
            );
        }
    }
}

/// A design whose hull pitches so far that the track's run from the first road wheel to
/// the sprocket turns level (vehicle IV, heavier and narrower, soft unequal springs, on a
/// firm terrain of n 1.73, the CG 0.86 m forward: the run's angle falls to 0.24° at a CG of
/// 0.855 m, 16° of pitch): past it the ends' geometry has no solution, and the solve says
/// so by name (the sprocket end's wheel) rather than that it did not converge.
#[test]
fn a_run_to_the_sprocket_turning_down_is_refused_by_name() {
    use trackpressure_core::error::OutsideReason;
    let t = changed(
        "IV",
        [199.39, 0.4466, 14.555, 191.15],
        &[21.091, 44.405, 35.642, 23.510, 31.727],
    );
    let terrain = Terrain {
        k: 9152.6,
        n: 1.72708,
    };
    let at = |cg: f64| {
        let mut tc = t.clone();
        tc.cg_offset = cg;
        solve_general(&tc, &Layout::of(&tc).unwrap(), terrain)
    };
    let near = at(0.855).unwrap();
    assert!(near.state.sprocket_angle > 0.0 && near.state.sprocket_angle < 0.01);
    match at(0.86) {
        Err(Error::OutsideModel {
            reason: OutsideReason::EndRunTurnsDown,
            wheel: Some(1),
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
}

/// A design whose sprocket-end road wheel is pushed up to the sprocket's height (vehicle IV,
/// narrower, with softer springs, on k 6917, n 0.570, with a pitching moment of −14.3 kN m, as a
/// drawbar pull at a hitch gives, the CG forward): its spring's compression grows linearly
/// with the CG to the height between the two centres, d0 = a0 + r_t − r_s (0.16 m), where
/// the track would no longer run up from the wheel to the sprocket. The solutions end there,
/// and past it the solve says so by name (the sprocket end's wheel), not that it did not
/// converge.
#[test]
fn an_end_wheel_pushed_up_to_the_sprocket_is_refused_by_name() {
    use trackpressure_core::error::OutsideReason;
    let mut t = paper_vehicle("IV").unwrap();
    (t.weight, t.track_width, t.initial_tension) = (142.18, 0.3659, 10.71);
    t.suspension_stiffness = 209.83;
    let terrain = Terrain {
        k: 6917.1,
        n: 0.5702,
    };
    let d0 = t.idler_height + t.idler_radius - t.sprocket_radius;
    let at = |cg: f64| {
        let layout = Layout::new(&t, cg, None, None)
            .unwrap()
            .with_pitch_moment(-14.34)
            .unwrap();
        solve_general(&t, &layout, terrain)
    };
    // the compression of road wheel 1 along the CG, linear near the end, reaches d0 within
    // 1e-4 m of CG past the last converged design
    let cgs = [0.649, 0.6495, 0.65];
    let c: Vec<f64> = cgs
        .iter()
        .map(|&cg| at(cg).unwrap().state.compression[0])
        .collect();
    assert!(c.iter().all(|&v| v < d0), "{c:?} vs {d0}");
    let slope = (c[2] - c[0]) / (cgs[2] - cgs[0]);
    let curvature = (c[2] - 2.0 * c[1] + c[0]) / (c[2] - c[0]);
    assert!(curvature.abs() < 0.02, "{c:?}");
    let reaches = cgs[2] + (d0 - c[2]) / slope;
    assert!(reaches > 0.65 && reaches < 0.6501, "{reaches}");
    for cg in [0.6502, 0.655] {
        match at(cg) {
            Err(Error::OutsideModel {
                reason: OutsideReason::EndWheelOvercompressed,
                wheel: Some(1),
                detail,
                ..
            }) => assert!(detail.contains("road wheel 1's spring"), "{detail}"),
            other => panic!("cg {cg}: {other:?}"),
        }
    }
}

/// A design whose hull pitches past the slope the model evaluates (vehicle I on soft ground,
/// unequal springs, with a pitching moment of −44.6 kN m and the CG 1.55 m forward: the
/// idler end's wheels 0.2–1.8 m in the air): the hull's slope grows to 0.5 (26.6°), where
/// the solutions end, and past it the solve says so by name.
#[test]
fn a_hull_pitched_past_the_model_is_refused_by_name() {
    use trackpressure_core::error::OutsideReason;
    use trackpressure_core::general::SLOPE_LIMIT;
    let t = changed(
        "I",
        [493.302, 0.71061, 54.011, 524.40],
        &[111.258, 113.838, 57.930, 116.456, 138.503, 109.109, 110.873],
    );
    let terrain = Terrain {
        k: 505.653,
        n: 0.571581,
    };
    let at = |cg: f64| {
        let layout = Layout::new(&t, cg, None, t.wheel_stiffness.clone())
            .unwrap()
            .with_pitch_moment(-44.568)
            .unwrap();
        solve_general(&t, &layout, terrain)
    };
    let cgs = [1.55, 1.552];
    let slopes: Vec<f64> = cgs.iter().map(|&c| at(c).unwrap().state.slope).collect();
    assert!(slopes.iter().all(|&s| s < SLOPE_LIMIT), "{slopes:?}");
    let reaches = cgs[1] + (SLOPE_LIMIT - slopes[1]) * (cgs[1] - cgs[0]) / (slopes[1] - slopes[0]);
    assert!(reaches > 1.552 && reaches < 1.5525, "{reaches}");
    for cg in [1.5525, 1.56] {
        match at(cg) {
            Err(Error::OutsideModel {
                reason: OutsideReason::HullPitchTooSteep,
                detail,
                ..
            }) => assert!(detail.contains("the hull's pitch would be"), "{detail}"),
            other => panic!("cg {cg}: {other:?}"),
        }
    }
}
