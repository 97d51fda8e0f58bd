//! Tests of the suspension: the geometry against its plain forms, hard ground, the limits.

use crate::numerics::{sinhc_drop, sinhc_m1, sinhc_prime, small_cosh, small_sin_cos};
use crate::params::Geometry;
/// The small-angle sine and cosine agree with `sin_cos` to an ulp or two over their
/// range (and are `sin_cos` beyond it).
#[test]
fn small_sin_cos_matches_sin_cos() {
    let mut worst: f64 = 0.0;
    for i in -20_000..=20_000 {
        let x = 0.13 * i as f64 / 20_000.0;
        let (s, c) = small_sin_cos(x);
        let (s0, c0) = x.sin_cos();
        if x != 0.0 {
            worst = worst.max((s / s0 - 1.0).abs());
        }
        worst = worst.max((c / c0 - 1.0).abs());
    }
    assert!(worst < 5e-16, "{worst:e}");
    assert_eq!(small_sin_cos(0.0), (0.0, 1.0));
    assert_eq!(small_sin_cos(0.3), 0.3f64.sin_cos());
}

/// The small-argument cosh agrees with `cosh` to an ulp over its range (and is `cosh`
/// beyond it).
#[test]
fn small_cosh_matches_cosh() {
    let mut worst: f64 = 0.0;
    for i in -20_000..=20_000 {
        let x = 0.13 * i as f64 / 20_000.0;
        worst = worst.max((small_cosh(x) / x.cosh() - 1.0).abs());
    }
    assert!(worst < 3e-16, "{worst:e}");
    assert_eq!(small_cosh(0.0), 1.0);
    assert_eq!(small_cosh(0.3), 0.3f64.cosh());
    assert_eq!(small_cosh(-2.0), 2.0f64.cosh());
}

use super::*;
use crate::presets::paper_vehicle;

/// The elimination solve against LU of the dense matrix, and the Jacobian against
/// differences of the residuals.
#[test]
fn geometry_jacobian_solve_and_entries() {
    for name in ["I", "II", "III", "IV", "V"] {
        let t = paper_vehicle(name).unwrap();
        let s = Suspension::new(&t);
        let x = SuspensionState {
            da: 0.01,
            dc: 0.02,
            dalpha: -0.1 * t.sprocket_angle,
            dbeta: 0.1 * t.idler_angle,
        };
        let t0s = 1.5 * t.initial_tension;
        let (f, j) = s.system(t0s, &x, &s.trig(&x));
        let fast = j.solve(f).unwrap();
        let dense = j.dense().lu().solve(&nalgebra::Vector4::from(f)).unwrap();
        for i in 0..4 {
            assert!(
                (fast[i] - dense[i]).abs() < 1e-12 * (1.0 + dense[i].abs()),
                "{name}"
            );
        }
        let m = j.dense();
        for col in 0..4 {
            let h = 1e-6;
            let shift = |d: f64| {
                let mut y = [x.da, x.dc, x.dalpha, x.dbeta];
                y[col] += d;
                let st = SuspensionState {
                    da: y[0],
                    dc: y[1],
                    dalpha: y[2],
                    dbeta: y[3],
                };
                s.system(t0s, &st, &s.trig(&st)).0
            };
            let (fp, fm) = (shift(h), shift(-h));
            for row in 0..4 {
                let fd = (fp[row] - fm[row]) / (2.0 * h);
                assert!(
                    (m[(row, col)] - fd).abs() < 1e-7 * (1.0 + fd.abs()),
                    "{name} J[{row},{col}]"
                );
            }
        }
    }
}

/// The implicit derivative of the take-up against differences of full geometry solves.
#[test]
fn take_up_slope_matches_finite_differences() {
    for name in ["I", "II", "III", "IV", "V"] {
        let mut t = paper_vehicle(name).unwrap();
        t.track_weight = 2.0; // a visible sag, so that the catenary terms count
        let s = Suspension::new(&t);
        for geometry in [Geometry::Exact, Geometry::Linearized] {
            for &t0s in &[0.5 * t.initial_tension, 2.0 * t.initial_tension, 80.0] {
                let x = s.solve(t0s, geometry, None).unwrap();
                let (slope, rate) = s.take_up_slope(t0s, geometry, &x, &s.trig(&x)).unwrap();
                let h = 1e-4 * t0s;
                let at = |tt: f64| {
                    let x = s.solve(tt, geometry, None).unwrap();
                    s.take_up(tt, &x, &s.trig(&x))
                };
                let fd = (at(t0s + h) - at(t0s - h)) / (2.0 * h);
                assert!(
                    (slope - fd).abs() < 1e-6 * fd.abs(),
                    "{name} {geometry:?} T={t0s}: {slope} vs {fd}"
                );
                if geometry == Geometry::Exact {
                    let (xp, xm) = (
                        s.solve(t0s + h, geometry, None).unwrap(),
                        s.solve(t0s - h, geometry, None).unwrap(),
                    );
                    let fd_alpha = (xp.dalpha - xm.dalpha) / (2.0 * h);
                    let fd_da = (xp.da - xm.da) / (2.0 * h);
                    assert!(
                        (rate[2] - fd_alpha).abs() < 1e-6 * fd_alpha.abs().max(1e-9),
                        "{name}"
                    );
                    assert!(
                        (rate[0] - fd_da).abs() < 1e-6 * fd_da.abs().max(1e-9),
                        "{name}"
                    );
                }
            }
        }
    }
}

/// The take-up and the geometry residuals as differences from hard ground agree with
/// the plain lengths (eqs 25, 26, 35) and distances (27, 28) where those are accurate
/// (large changes), and stay accurate where the plain difference is round-off (tiny
/// changes: against the first-order change, which they must approach).
#[test]
fn differences_from_hard_ground_match_the_plain_forms() {
    for name in ["I", "II", "III", "IV", "V"] {
        let mut t = paper_vehicle(name).unwrap();
        t.track_weight = 1.5;
        let s = Suspension::new(&t);
        let d0 = s.d0;
        let plain = |t0s: f64, x: &SuspensionState| {
            let (alpha, beta) = s.angles(x);
            length_ae(&t, t.idler_height, t.idler_angle)
                - length_ae(&t, t.idler_height - x.da, beta)
                + length_fj(&t, d0, t.sprocket_angle)
                - length_fj(&t, d0 - x.da, alpha)
                + length_ef(&t, &s.spans.to_vec(), t.initial_tension, 0.0)
                - length_ef(&t, &s.spans.to_vec(), t0s, x.dc)
        };
        let x = SuspensionState {
            da: 0.02,
            dc: -0.03,
            dalpha: -0.05,
            dbeta: 0.04,
        };
        let t0s = 1.7 * t.initial_tension;
        let got = s.take_up(t0s, &x, &s.trig(&x));
        let want = plain(t0s, &x);
        assert!((got - want).abs() < 1e-13 * 10.0, "{name}: {got} vs {want}");
        // the geometry residuals (31), (32) against the plain distances
        let (f, _) = s.system(t0s, &x, &s.trig(&x));
        let (alpha, beta) = s.angles(&x);
        let f31 = x.dc - s.c0 + idler_distance(&t, t.idler_height - x.da, beta);
        let f32 = sprocket_distance(&t, d0 - x.da, alpha) - s.e0;
        assert!((f[2] - f31).abs() < 1e-14 * 10.0 && (f[3] - f32).abs() < 1e-14 * 10.0);
        // tiny changes: the take-up is linear in them (second order ~1e-24 relative
        // 1e-12), which the plain difference cannot resolve
        let eps = 1e-12;
        let tiny = SuspensionState {
            da: x.da * eps,
            dc: x.dc * eps,
            dalpha: x.dalpha * eps,
            dbeta: x.dbeta * eps,
        };
        // tensions T0 + δ and T0 + 2δ with δ exact in floating point (so the
        // tension change itself carries no round-off)
        let t0 = t.initial_tension;
        let delta = (t0 * (1.0 + 0.7 * eps)) - t0;
        let (t_tiny, t_tiny2) = (t0 + delta, t0 + 2.0 * delta);
        assert!(t_tiny - t0 == delta && t_tiny2 - t0 == 2.0 * delta);
        let small = s.take_up(t_tiny, &tiny, &s.trig(&tiny));
        let tiny2 = SuspensionState {
            da: 2.0 * tiny.da,
            dc: 2.0 * tiny.dc,
            dalpha: 2.0 * tiny.dalpha,
            dbeta: 2.0 * tiny.dbeta,
        };
        let double = s.take_up(t_tiny2, &tiny2, &s.trig(&tiny2));
        assert!(
            small != 0.0 && (double / small - 2.0).abs() < 1e-9,
            "{name}: {small} {double}"
        );
        assert!(
            (plain(t_tiny, &tiny) / small - 1.0).abs() > 1e-6,
            "the plain form is round-off here"
        );
    }
}

/// The catenary helpers against their plain definitions.
#[test]
fn sinhc_helpers() {
    for &x in &[1e-9f64, 1e-3, 0.05, 0.3, 0.99, 1.0, 1.5, 4.0] {
        let plain = x.sinh() / x - 1.0;
        assert!(
            (sinhc_m1(x) - plain).abs() <= 1e-15 + 1e-12 * plain.abs(),
            "{x}"
        );
        // the slope against differences (for small x against its leading terms)
        let fd = if x < 0.05 {
            x / 3.0 + x * x * x / 30.0
        } else {
            let h = 1e-5 * x;
            ((x + h).sinh() / (x + h) - (x - h).sinh() / (x - h)) / (2.0 * h)
        };
        assert!((sinhc_prime(x) - fd).abs() < 1e-6 * fd.abs(), "{x}");
        for &f in &[0.999, 0.9, 0.5] {
            let x1 = f * x;
            let plain = x.sinh() / x - x1.sinh() / x1;
            let got = sinhc_drop(x, x1, x - x1);
            assert!(
                (got - plain).abs() <= 1e-14 + 1e-9 * plain.abs(),
                "{x} {f}: {got} vs {plain}"
            );
        }
    }
}

/// The sag against its plain form (2bT/ρ)(cosh(ρλ/(4bT)) − 1), and validation refuses
/// a tension just low enough to hang the track below the ground and takes one just
/// high enough not to.
#[test]
fn sag_and_its_validation() {
    let t = paper_vehicle("V").unwrap();
    for &(tension, lam) in &[(21.0, 3.4), (0.5, 3.4), (5.0, 0.2)] {
        let c = 2.0 * t.track_width * tension / t.track_weight;
        let plain = c * ((lam / (2.0 * c)).cosh() - 1.0);
        let got = catenary_sag(&t, tension, lam);
        assert!((got / plain - 1.0).abs() < 1e-9, "{got} vs {plain}");
    }
    let s = Suspension::new(&t);
    let longest = s.spans.to_vec().into_iter().fold(0.0, f64::max);
    let clearance = t.road_wheel_radius + t.idler_height + t.idler_radius;
    // the tension at which the sag equals the clearance, by bisection (sag falls with T)
    let (mut lo, mut hi) = (1e-3, t.initial_tension);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if catenary_sag(&t, mid, longest) > clearance {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let at = |tension: f64| {
        let mut u = t.clone();
        u.initial_tension = tension;
        u.validate()
    };
    assert!(
        matches!(at(0.99 * lo), Err(crate::Error::InvalidParameter { ref name, .. }) if name == "initial_tension")
    );
    assert!(at(1.01 * hi).is_ok());
}
