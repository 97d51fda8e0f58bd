//! The terrain's memory (docs/model.md §15) in the core: solutions over random designs and
//! unloading laws evaluated afresh, the limits of the law, and the static model untouched.

use trackpressure_core::general::{
    solve_general, Front, GeneralCurve, GeneralOutputs, GeneralProblem, GeneralSolution, Law,
    Layout, Memory, Regime,
};
use trackpressure_core::params::{Terrain, TrackSystem};
use trackpressure_core::presets::{paper_vehicle, PAPER_VEHICLES};
use trackpressure_core::solve::ACCEPT;

mod common;
use common::uniform_from;

fn with_memory(t: &TrackSystem, cg: f64, m: Memory) -> Layout {
    let mut l = Layout::new(t, cg, None, None).unwrap();
    l.memory = Some(m);
    l
}

/// A paper vehicle with its weight and springs changed, the CG at `cg`, under the memory
/// `(k0, A_u, front)` on `(k, n)`; and the wheel sinkages of its static solution.
fn changed_design(
    (v, weight, springs): (&str, f64, f64),
    (k, n): (f64, f64),
    (k0, au, front): (f64, f64, Front),
    cg: f64,
) -> (TrackSystem, Layout, Terrain, Vec<f64>) {
    let mut t = paper_vehicle(v).unwrap();
    t.weight = weight;
    t.suspension_stiffness = springs;
    let terrain = Terrain { k, n };
    let layout = with_memory(&t, cg, Memory::new(k0, au, front, 0.0).unwrap());
    let mut stat = layout.clone();
    stat.memory = None;
    let s = solve_general(&t, &stat, terrain).unwrap().state.sinkage;
    (t, layout, terrain, s)
}

/// Random designs (the five vehicles, n 0.5–1.4, k from deep to shallow sinkage, CG
/// ±0.25 L, both directions) on random unloading laws (k0 0 … 10⁴, A_u over two decades,
/// 5·10⁴ … 5·10⁶): every one solves, and every solution is one when its equations are
/// evaluated afresh; no wheel pulls on the track; the profile's pressure carries the weight.
#[test]
fn random_designs_and_laws_are_solutions_evaluated_afresh() {
    let mut uniform = uniform_from(0x9E37_79B9_7F4A_7C15);
    let mut failed = Vec::new();
    let tried = 80;
    for _ in 0..tried {
        let name = PAPER_VEHICLES[(uniform() * 5.0) as usize % 5];
        let t = paper_vehicle(name).unwrap();
        let n = 0.5 + 0.9 * uniform();
        let ngp = t.nominal_pressure();
        let (lo, hi) = (
            (ngp / (0.4 * t.road_wheel_radius).powf(n)).ln(),
            (ngp / 0.005f64.powf(n)).ln(),
        );
        let terrain = Terrain {
            k: (lo + (hi - lo) * uniform()).exp(),
            n,
        };
        let k0 = if uniform() < 0.5 {
            0.0
        } else {
            1e4 * uniform()
        };
        let au = (5e4f64.ln() + (5e6f64.ln() - 5e4f64.ln()) * uniform()).exp();
        let front = if uniform() < 0.5 {
            Front::Sprocket
        } else {
            Front::Idler
        };
        let cg = (uniform() - 0.5) * 0.5 * t.road_wheel_span;
        let m = Memory::new(k0, au, front, 0.0).unwrap();
        let layout = with_memory(&t, cg, m);
        let sol = match solve_general(&t, &layout, terrain) {
            Ok(s) => s,
            Err(e) => {
                failed.push(format!(
                    "{name} cg {cg:.3} {terrain:?} k0 {k0:.0} Au {au:.0} {front:?}: {e}"
                ));
                continue;
            }
        };
        let p = GeneralProblem::new(&t, layout.clone(), terrain).unwrap();
        let again = p.evaluate(&sol.unknowns, &sol.modes, None).unwrap();
        assert!(
            again.residual() <= ACCEPT,
            "{name} {terrain:?}: {}",
            again.residual()
        );
        assert!((again.reaction / (0.5 * t.weight) - 1.0).abs() < 1e-9);
        assert!(again.load.iter().all(|&f| f >= 0.0), "{:?}", again.load);
        // the sampled pressure (the law on the profile's own history) carries the weight
        let w = profile_weight(&t, &layout, terrain, &sol);
        assert!(
            (w / t.weight - 1.0).abs() < 1e-5,
            "{name} {terrain:?}: {w} of {}",
            t.weight
        );
    }
    assert!(
        failed.is_empty(),
        "{} of {tried} failed:\n{}",
        failed.len(),
        failed.join("\n")
    );
}

/// The law: continuous, the virgin curve at and above z_u, zero at and above the
/// rebounded surface, its first integral Φ' = p (by differences), the loop work the
/// area between loading and unloading.
#[test]
fn the_law_and_its_first_integral() {
    let m = Memory::new(0.0, 5e5, Front::Sprocket, 0.0).unwrap();
    for &(k, n, zu) in &[(2000.0, 1.0, 0.05), (800.0, 0.6, 0.12), (5000.0, 1.4, 0.02)] {
        let law = Law::of(k, n, zu, &m);
        assert!(law.zb > 0.0 && law.zb < zu);
        assert_eq!(law.p(law.zb), 0.0);
        assert!((law.p(zu) - k * zu.powf(n)).abs() < 1e-12 * k);
        assert!((law.p(1.5 * zu) - k * (1.5 * zu).powf(n)).abs() < 1e-12 * k);
        for &z in &[
            0.5 * law.zb,
            law.zb + 0.3 * (zu - law.zb),
            0.9 * zu,
            1.2 * zu,
        ] {
            let h = 1e-7 * zu;
            let d = (law.phi(z + h) - law.phi(z - h)) / (2.0 * h);
            assert!(
                (d - law.p(z)).abs() <= 1e-6 * law.pu,
                "{k} {n} {z}: {d} {}",
                law.p(z)
            );
        }
        // virgin loading from 0 to z_u less the elastic energy the line returns
        let w = Law::virgin(k, n).work_to(&law);
        let expect = k * zu.powf(n + 1.0) / (n + 1.0) - 0.5 * law.pu * law.pu / law.ku;
        assert!((w - expect).abs() <= 1e-14 * expect);
        // no new loading, no loss
        assert_eq!(law.work_to(&law), 0.0);
    }
}

/// With the unloading ever stiffer (A_u → ∞) the rebound p_u/k_u vanishes: the track leaves
/// the soil behind each wheel (most of every span carries almost nothing), and the
/// compaction work approaches the virgin work of pressing to the deepest sinkage.
#[test]
fn instant_unloading_limit() {
    let t = paper_vehicle("I").unwrap();
    let terrain = Terrain { k: 2000.0, n: 1.0 };
    let mut last_share = 1.0;
    for au in [5e4, 5e5, 5e6] {
        let layout = with_memory(&t, 0.0, Memory::new(0.0, au, Front::Sprocket, 0.0).unwrap());
        let sol = solve_general(&t, &layout, terrain).unwrap();
        let out = GeneralOutputs::new(&t, &layout, terrain, &sol);
        let rebound = out.max_terrain_sinkage - out.rut_depth;
        let virgin = t.track_width * terrain.k * out.max_terrain_sinkage.powi(2) / 2.0;
        assert!(out.compaction_resistance < virgin);
        assert!(
            (virgin - out.compaction_resistance) / virgin < 4.0 * rebound / out.max_terrain_sinkage
        );
        // the share of the lower run between the wheels' wraps that carries more than a
        // hundredth of the mean pressure falls as the unloading stiffens
        let prof = GeneralCurve::new(&t, &layout, terrain, &sol.state).profile(2000);
        let mean = t.weight / (2.0 * t.track_width * t.road_wheel_span);
        let r = t.road_wheel_radius;
        // by length: each profile interval between the wheels' wraps, loaded where its
        // midpoint pressure is
        let (mut loaded, mut total) = (0.0, 0.0);
        for i in 1..prof.x.len() {
            let xm = 0.5 * (prof.x[i] + prof.x[i - 1]);
            if layout.stations.iter().all(|&s| (xm - s).abs() > 0.5 * r) {
                let dx = prof.x[i] - prof.x[i - 1];
                total += dx;
                if 0.5 * (prof.p[i] + prof.p[i - 1]) > 1e-2 * mean {
                    loaded += dx;
                }
            }
        }
        let share = loaded / total;
        assert!(
            share < last_share,
            "Au {au}: {share} not below {last_share}"
        );
        last_share = share;
    }
    assert!(last_share < 0.15, "{last_share}");
}

/// A symmetric layout (equal sprocket and idler geometry, a fixed idler, a straight upper
/// run): reversing the travel direction with the CG mirrored mirrors the whole result.
#[test]
fn reversing_travel_mirrors_a_symmetric_layout() {
    let mut t = paper_vehicle("IV").unwrap();
    t.sprocket_radius = t.idler_radius;
    t.sprocket_angle = t.idler_angle;
    t.tensioner_stiffness = f64::INFINITY;
    t.track_weight = 0.0;
    for (cg, k, n, au) in [
        (0.0, 1500.0, 1.0, 5e5),
        (0.2, 800.0, 0.7, 2e5),
        (-0.3, 3000.0, 1.2, 2e6),
    ] {
        let solve = |cg: f64, front: Front| {
            let layout = with_memory(&t, cg, Memory::new(0.0, au, front, 0.0).unwrap());
            let terrain = Terrain { k, n };
            let sol = solve_general(&t, &layout, terrain).unwrap();
            GeneralOutputs::new(&t, &layout, terrain, &sol)
        };
        let a = solve(cg, Front::Sprocket);
        let b = solve(-cg, Front::Idler);
        let nw = a.wheel_sinkage.len();
        let rel = |x: f64, y: f64| (x - y).abs() / y.abs().max(1e-12);
        for i in 0..nw {
            let j = nw - 1 - i;
            assert!(
                rel(a.wheel_sinkage[i], b.wheel_sinkage[j]) < 1e-8,
                "cg {cg} wheel {i}"
            );
            assert!(
                rel(a.wheel_load[i], b.wheel_load[j]) < 1e-8,
                "cg {cg} wheel {i}"
            );
            assert!(
                rel(a.wheel_max_pressure[i], b.wheel_max_pressure[j]) < 1e-8,
                "cg {cg} wheel {i}"
            );
        }
        assert!((a.pitch_deg + b.pitch_deg).abs() < 1e-8 * a.pitch_deg.abs().max(1e-3));
        assert!(rel(a.compaction_resistance, b.compaction_resistance) < 1e-9);
        assert!(rel(a.rut_depth, b.rut_depth) < 1e-9);
        assert!(rel(a.mmp, b.mmp) < 1e-9);
    }
}

/// Passes: a second pass over the first's rut and history sinks less below it and resists
/// less; a pass over terrain without history (prior 0) is the first pass.
#[test]
fn a_second_pass_over_the_first_s_rut() {
    let t = paper_vehicle("II").unwrap();
    let terrain = Terrain { k: 1200.0, n: 0.9 };
    let first_layout = with_memory(&t, 0.1, Memory::new(500.0, 3e5, Front::Idler, 0.0).unwrap());
    let first = solve_general(&t, &first_layout, terrain).unwrap();
    let o1 = GeneralOutputs::new(&t, &first_layout, terrain, &first);
    let second_layout = with_memory(
        &t,
        0.1,
        Memory::new(500.0, 3e5, Front::Idler, o1.max_terrain_sinkage).unwrap(),
    );
    let second = solve_general(&t, &second_layout, terrain).unwrap();
    let o2 = GeneralOutputs::new(&t, &second_layout, terrain, &second);
    assert!(o2.sinkage > o1.sinkage);
    assert!(o2.sinkage - o1.max_terrain_sinkage < o1.sinkage);
    assert!(o2.compaction_resistance < o1.compaction_resistance);
    assert!(o2.max_terrain_sinkage >= o1.max_terrain_sinkage);
}

/// A design whose static solution already sinks a wheel past its radius (vehicle I at 1.6 ×
/// its weight on k 560, n 1.32, the CG 0.85 m toward the idler): with instant unloading the
/// ruts deepen as the memory grows, and the continuation to the whole memory stops short; it
/// says the hull meets the terrain, by name, rather than that it did not converge. (Lighter
/// designs converge, sunk more than twice the radius, and carry the warning instead: at
/// 1.27 × the weight, 0.92 m against a radius of 0.35 m.)
#[test]
fn a_design_sunk_past_the_radius_is_refused_by_name() {
    use trackpressure_core::error::{Error, OutsideReason};
    use trackpressure_core::general::solve_memory;
    let (t, layout, terrain, s) = changed_design(
        ("I", 820.0, 1491.2),
        (560.0, 1.3168),
        (0.0, 4.528e6, Front::Idler),
        -0.85,
    );
    assert!(s.iter().cloned().fold(0.0, f64::max) >= t.road_wheel_radius);
    match solve_memory(&t, &layout, terrain) {
        Err(Error::OutsideModel {
            reason: OutsideReason::HullMeetsTerrain,
            wheel: Some(_),
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
}

/// The weight the sampled profile's pressure carries (the law on the profile's own history,
/// by the trapezoid over 4000 points a span, both tracks), every sinkage in it finite.
fn profile_weight(
    t: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
    sol: &GeneralSolution,
) -> f64 {
    let prof = GeneralCurve::new(t, layout, terrain, &sol.state).profile(4000);
    assert!(prof.z.iter().all(|z| z.is_finite()));
    let force: f64 = prof
        .x
        .windows(2)
        .zip(prof.p.windows(2))
        .map(|(x, q)| 0.5 * (x[1] - x[0]) * (q[0] + q[1]))
        .sum();
    2.0 * t.track_width * force
}

/// Solves `layout` and checks the solution afresh: a solution of its equations evaluated
/// anew, its sampled profile finite and carrying the weight.
fn solved_afresh(t: &TrackSystem, layout: &Layout, terrain: Terrain) -> GeneralSolution {
    let sol = solve_general(t, layout, terrain).unwrap();
    let p = GeneralProblem::new(t, layout.clone(), terrain).unwrap();
    let again = p.evaluate(&sol.unknowns, &sol.modes, None).unwrap();
    assert!(again.residual() <= ACCEPT, "{}", again.residual());
    assert!(again.load.iter().all(|&f| f >= 0.0), "{:?}", again.load);
    let w = profile_weight(t, layout, terrain, &sol);
    assert!((w / t.weight - 1.0).abs() < 1e-5, "{w} of {}", t.weight);
    sol
}

/// A leading wheel that barely touches (vehicle V, light and soft-sprung, on stiff ground
/// with n 0.37, the idler first): its rut, 10⁻⁷ m deep, rebounds to the original surface on a
/// line of k_u = k z_u^(n−1) ~ 10⁸, and the span behind it is a valley whose lowest point
/// lies ~e^{−800} of its depth above that surface, its energy E ~ e^{−1600} below the
/// doubles' range. It solves, read through ln(−E).
#[test]
fn a_valley_deeper_than_its_energy_s_range() {
    let (t, layout, terrain, _) = changed_design(
        ("V", 62.17, 257.48),
        (5183.9, 0.367),
        (1261.4, 9.43e5, Front::Idler),
        0.3424,
    );
    let sol = solved_afresh(&t, &layout, terrain);
    let last = sol.state.spans.last().unwrap();
    assert!(sol.state.sinkage.last().unwrap() < &1e-6);
    assert!(
        last.energy == 0.0 && last.ln_neg_energy < -1000.0,
        "{last:?}"
    );
}

/// A rear wheel that comes back into the rut as the memory grows (vehicle II, the idler
/// first, the CG 0.96 m toward the sprocket, n 0.38: the rut rebounds to the original
/// surface on a line ~13 × stiffer than k_0 + A_u z_u). Halfway down that stiff line it
/// would carry far more than it does: it is started just into it, and it ends in the rut,
/// its span a valley.
#[test]
fn a_wheel_back_into_a_stiff_rut() {
    let (t, layout, terrain, s) = changed_design(
        ("II", 287.116, 1560.64),
        (5508.37, 0.376168),
        (2105.12, 1.09469e6, Front::Idler),
        -0.95749,
    );
    assert!(s[0] < 0.0);
    let sol = solved_afresh(&t, &layout, terrain);
    let first = &sol.state.spans[0];
    assert!(
        sol.state.sinkage[0] > first.law.zb,
        "{:?}",
        sol.state.sinkage
    );
    assert_eq!(first.regime, Regime::Valley);
}

/// A rear wheel in the air above a deep rut (vehicle I, the CG 1.23 m toward the sprocket, on
/// soft ground: the ruts 0.13 m deep) that passes the original surface's level as the memory
/// grows: that level means nothing there, but the sinkage's unknown is scaled to it, and the
/// continuation predicts that wheel's sinkage from the hull instead.
#[test]
fn a_wheel_in_the_air_passing_the_surface_s_level() {
    let (t, layout, terrain, s) = changed_design(
        ("I", 369.283, 965.89),
        (828.87, 0.4558),
        (12894.4, 126415.0, Front::Sprocket),
        1.22872,
    );
    assert!(s[6] < -0.1);
    let sol = solved_afresh(&t, &layout, terrain);
    let (s, law) = (sol.state.sinkage[6], sol.state.wheel_laws[6].0);
    assert!(s > 0.0 && s < law.zb, "{s} {law:?}");
}
