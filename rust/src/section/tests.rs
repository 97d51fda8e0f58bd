//! Tests of the span and wheel integrals: closed forms, independent quadratures, limits.

use super::*;
use crate::quadrature::{GaussLegendre, TanhSinh};
use approx::assert_relative_eq;

/// n = 1 forms P = u² − q² without powers: the general rule next to n = 1 agrees.
#[test]
fn length_excess_n1_matches_the_general_rule() {
    for &lq in &[-1e-3, -0.1, -1.0, -3.0, -20.0] {
        for &c in &[0.3, 1.0, 2.5, 10.0] {
            let [e1, e1q, e1c, i1] = span_quadrature(1.0, lq, c, Accuracy::FULL);
            let [e, eq, ec, i] = span_quadrature(1.0 + 1e-13, lq, c, Accuracy::FULL);
            // (the derivatives relative to Ê's size: ∂Ê/∂ln q ~ q² vanishes with q;
            // I is only meant on these nodes for q ≥ 1/4)
            let i_meant = lq >= Q_SHARED_NODES.ln();
            let (i1, i) = if i_meant { (i1, i) } else { (1.0, 1.0) };
            for (a, b, scale) in [(e1, e, e), (e1q, eq, e), (e1c, ec, e), (i1, i, i)] {
                assert!(
                    (a - b).abs() < 1e-11 * scale.max(b.abs()),
                    "lq={lq} c={c}: {a} vs {b}"
                );
            }
        }
    }
}

#[test]
fn shape_integral_n1_is_arccosh() {
    // n = 1: ∫_q^1 du / sqrt(u² − q²) = arccosh(1/q)
    for &q in &[0.999, 0.9, 0.5, 0.2, 0.05, 1e-3, 1e-9, 1e-15, 1e-40] {
        let v = shape_integral(1.0, f64::ln(q));
        assert_relative_eq!(v, (1.0 / q).acosh(), max_relative = 1e-13);
    }
}

#[test]
fn shape_integral_n0_closed_form() {
    // n → 0 (limit; n = 0 itself is outside the model): ∫_q^1 (u − q)^{-1/2} du = 2 sqrt(1 − q)
    for &q in &[0.9, 0.5, 1e-3, 1e-12] {
        let v = shape_integral(1e-12, f64::ln(q));
        assert_relative_eq!(v, 2.0 * (1.0 - q).sqrt(), max_relative = 1e-10);
    }
}

#[test]
fn shape_integral_n3_closed_form_limit() {
    // n = 3, q → 0: q^{-1} ∫_1^∞ (v^4 − 1)^{-1/2} dv = q^{-1} B(1/4, 1/2)/4 ... compare
    // I(q) q  with its limit K(1/sqrt 2)/sqrt 2 = 1.31102877714606 (lemniscate-type constant)
    let q: f64 = 1e-20;
    let v = shape_integral(3.0, q.ln()) * q;
    assert_relative_eq!(v, 1.311_028_777_146_059_9, max_relative = 1e-12);
}

#[test]
fn shape_integral_liftoff_limit_continuous() {
    for &n in &[0.2, 0.5, 0.9] {
        let lim = shape_integral(n, f64::NEG_INFINITY);
        let near = shape_integral(n, -700.0);
        assert!((near - lim).abs() < 1e-6 * lim, "{n}: {near} vs {lim}");
    }
}

#[test]
fn near_part_of_the_shape_integral_is_converged() {
    let fine = GaussLegendre::new(30);
    for &n in &[0.2, 0.5, 0.9, 1.0, 1.5, 2.0, 3.0] {
        for &ym in &[1e-6, 1e-3, 0.1, 0.5, 1.0, 2.0, 3.0] {
            let a = j_near(n + 1.0, ym);
            let b = j_near_with(n + 1.0, ym, &fine, 4);
            assert!((a / b - 1.0).abs() < 1e-14, "n={n} ym={ym}: {a} vs {b}");
        }
    }
}

/// The fast rules against slow, much finer ones over the whole parameter range.
#[test]
fn fast_rules_match_fine_rules() {
    let fine_gl = GaussLegendre::new(30);
    let fine_ts = TanhSinh::new(0.025, 4.5);
    let mut worst: f64 = 0.0;
    for &n in &[
        0.05, 0.2, 0.35, 0.5, 0.7, 0.9, 0.99, 1.0, 1.01, 1.3, 1.6, 2.0, 4.0,
    ] {
        let mut lqs = vec![
            -1e-4, -0.01, -0.1, -0.106, -0.2, -0.224, -0.4, -0.431, -0.5, -1.0, -1.386, -3.0, -8.0,
            -20.0, -45.0, -100.0, -700.0,
        ];
        if n < 1.0 {
            lqs.push(f64::NEG_INFINITY);
        }
        for &lq in &lqs {
            // c = sqrt(1 − q^(n+1)) / tan φ_c: 0.3 is a 73° junction, far steeper than any solution
            for &c in &[0.3, 0.99, 1.0, 1.2, 1.7, 2.0, 3.0, 10.0, 40.0] {
                let fast = length_excess(n, lq, c);
                let fine = length_excess_with(n, lq, c, &fine_gl, 1.5, 1e-12)[0];
                let rel = (fast / fine - 1.0).abs();
                worst = worst.max(rel);
                assert!(
                    rel < 1e-12,
                    "E n={n} lq={lq} c={c}: {fast} vs {fine} ({rel:e})"
                );
            }
        }
        for &(r, s) in &[
            (0.35, 1e-4),
            (0.35, 0.001),
            (0.35, 0.03),
            (0.3, 0.2),
            (0.3, 0.299),
            (0.3, 0.3),
            (0.3, 0.45),
        ] {
            let w = Wheel::new(r, s);
            let k3 = w.k3(n);
            let k3f = w.k3_with(n, &fine_ts)[0];
            assert!(
                (k3 / k3f - 1.0).abs() < 1e-12,
                "k3 n={n} s={s}: {k3} vs {k3f}"
            );
            // K2 and ∂K2/∂s at x_c = sin(φ_c/2)/sin(φ_s/2): the series of s < r switch at
            // x_c² = 1/2; not closer to φ_s than x_c = 0.999, where the integrals are
            // ill-conditioned in φ_s − φ_c (for the reference as for the series)
            let sw = std::f64::consts::FRAC_1_SQRT_2;
            // (both from the same K3: its own check is above, its derivative's by
            // differences below)
            let k3d = w.k3_d(n);
            for &xc in &[
                1e-3,
                0.05,
                0.3,
                0.5,
                sw - 1e-6,
                sw + 1e-6,
                0.8,
                0.9,
                0.99,
                0.999,
            ] {
                let phi = 2.0 * (xc * (0.5 * w.phi_s).sin()).asin();
                let (k2, dk2) = w.k2_d(n, phi, k3d);
                let [k2f, dk2f] = w.k2_with(n, phi, k3d, &fine_gl, &fine_ts);
                for (a, b, what) in [(k2, k2f, "K2"), (dk2, dk2f, "dK2/ds")] {
                    let rel = (a / b - 1.0).abs();
                    worst = worst.max(rel);
                    assert!(
                        rel < 1e-12,
                        "{what} n={n} s={s} x_c={xc}: {a} vs {b} ({rel:e})"
                    );
                }
            }
        }
    }
    eprintln!("worst relative deviation of the fast rules: {worst:e}");
}

/// Every integral of a span and a wheel at a coarse accuracy against the full one, over
/// the scan above: within ten times the tolerance asked for (the coarse rules start at
/// [`Accuracy::COARSE_RULES`]), and the full accuracy is what the plain functions give.
#[test]
fn coarse_accuracies_keep_their_tolerance() {
    let mut worst = [0.0f64; 3];
    for (slot, &tol) in [1e-6, 1e-7, 1e-11].iter().enumerate() {
        let acc = Accuracy::relative(tol);
        // the coarse rules' own error is below 1e-7 (≤ the tolerances that use them), a
        // series' tail a few times its last term
        let bound = 10.0 * tol;
        let mut check = |a: f64, b: f64, what: &str| {
            // derivatives enter the Jacobian only (the direction of a step), and K2's for
            // x_c² > 1/2 is a difference of K3's and the remainder's: looser
            let bound = if what.starts_with('d') {
                1e4 * bound
            } else {
                bound
            };
            if a == b {
                return; // (infinite where I diverges, n > 1 and q → 0)
            }
            let rel = (a / b - 1.0).abs();
            if !what.starts_with('d') {
                worst[slot] = worst[slot].max(rel);
            }
            assert!(
                rel < bound,
                "{what} at tolerance {tol:e}: {a} vs {b} ({rel:e})"
            );
        };
        for &n in &[
            0.05, 0.2, 0.35, 0.5, 0.7, 0.9, 0.99, 1.01, 1.3, 1.6, 2.0, 4.0, 7.0,
        ] {
            let mut lqs = vec![
                -1e-4, -0.01, -0.1, -0.106, -0.2, -0.224, -0.4, -0.431, -0.5, -1.0, -1.386, -1.4,
                -3.0, -8.0, -20.0, -45.0, -100.0, -700.0,
            ];
            if n < 1.0 {
                lqs.push(f64::NEG_INFINITY);
            }
            for &lq in &lqs {
                for &c in &[0.3, 0.99, 1.0, 1.2, 1.7, 2.0, 3.0, 10.0, 40.0] {
                    let coarse = span_integrals_acc(n, lq, c, acc);
                    let full = span_integrals(n, lq, c);
                    check(coarse[0], full[0], &format!("I n={n} lq={lq}"));
                    check(coarse[1], full[1], &format!("E n={n} lq={lq} c={c}"));
                }
            }
            for &(r, s) in &[(0.35, 1e-4), (0.35, 0.03), (0.3, 0.2), (0.3, 0.299)] {
                let w = Wheel::new(r, s);
                let (k3, dk3) = w.k3_d_acc(n, acc);
                let k3f = w.k3_d(n);
                check(k3, k3f.0, &format!("K3 n={n} s={s}"));
                check(dk3, k3f.1, &format!("dK3/ds n={n} s={s}"));
                for &xc in &[1e-3, 0.3, 0.7, 0.72, 0.9, 0.99] {
                    let phi = 2.0 * (xc * (0.5 * w.phi_s).sin()).asin();
                    let (k2, dk2) = w.k2_d_acc(n, phi, (k3, dk3), acc);
                    let (k2f, dk2f) = w.k2_d(n, phi, k3f);
                    check(k2, k2f, &format!("K2 n={n} s={s} x_c={xc}"));
                    check(dk2, dk2f, &format!("dK2/ds n={n} s={s} x_c={xc}"));
                }
            }
        }
    }
    eprintln!("worst relative deviation at 1e-6, 1e-7, 1e-11: {worst:?}");
    // the coarse tolerance does change something (the test can fail), and 1e-6 takes
    // the rough rules, rougher than the coarse ones
    assert!(worst[0] > 1e-13, "{worst:?}");
    assert!(worst[0] > 2.0 * worst[1], "{worst:?}");
    assert_eq!(Accuracy::relative(0.0), Accuracy::FULL);
    assert_eq!(Accuracy::relative(1.0).tolerance(), Accuracy::COARSEST);
}

/// I on the nodes of Ê (q ≥ 1/4) against the exact [`shape_integral`].
#[test]
fn shape_integral_on_the_length_excess_nodes() {
    let mut worst: f64 = 0.0;
    for &n in &[0.2, 0.5, 0.9, 1.0, 1.3, 2.0, 3.0, 6.0, 10.0] {
        for &q in &[
            0.25, 0.3, 0.5, 0.62, 0.66, 0.79, 0.8, 0.81, 0.89, 0.91, 0.95, 0.999, 0.999_999,
        ] {
            for &c in &[0.3, 1.0, 1.2, 2.0, 5.0, 40.0] {
                let lq = f64::ln(q);
                let shared = span_integrals(n, lq, c)[0];
                let exact = shape_integral(n, lq);
                let rel = (shared / exact - 1.0).abs();
                worst = worst.max(rel);
                assert!(rel < 1e-13, "n={n} q={q} c={c}: {shared} vs {exact}");
            }
        }
    }
    eprintln!("I on shared nodes: worst {worst:e}");
}

/// The derivatives of the integrals against central differences of the values.
#[test]
fn integral_derivatives_match_finite_differences() {
    let close = |a: f64, b: f64, scale: f64, what: &str| {
        assert!((a - b).abs() <= 1e-6 * scale, "{what}: {a} vs {b}");
    };
    for &n in &[0.3, 0.7, 1.0, 1.6] {
        for &lq in &[-0.05, -0.15, -0.3, -0.7, -3.0, -12.0] {
            let i = shape_integral(n, lq);
            let h = 1e-5;
            let fd = (shape_integral(n, lq + h) - shape_integral(n, lq - h)) / (2.0 * h);
            let an = shape_integral_dlq(n, lq, i);
            close(an, fd, an.abs().max(1e-3 * i), &format!("dI n={n} lq={lq}"));
            for &c in &[0.5, 1.3, 3.0, 20.0] {
                let [e, de_lq, de_c] = length_excess_d(n, lq, c);
                let fd_lq = (length_excess(n, lq + h, c) - length_excess(n, lq - h, c)) / (2.0 * h);
                let hc = 1e-5 * c;
                let fd_c =
                    (length_excess(n, lq, c + hc) - length_excess(n, lq, c - hc)) / (2.0 * hc);
                close(
                    de_lq,
                    fd_lq,
                    e.max(de_lq.abs()),
                    &format!("dE/dlq n={n} lq={lq} c={c}"),
                );
                close(
                    de_c,
                    fd_c,
                    (e / c).max(de_c.abs()),
                    &format!("dE/dc n={n} lq={lq} c={c}"),
                );
            }
        }
        for &(r, s) in &[(0.35, 0.01), (0.35, 0.1), (0.3, 0.32)] {
            let hs = 1e-6 * s;
            let w = Wheel::new(r, s);
            let (wp, wm) = (Wheel::new(r, s + hs), Wheel::new(r, s - hs));
            let k3 = w.k3_d(n);
            let fd = (wp.k3(n) - wm.k3(n)) / (2.0 * hs);
            close(k3.1, fd, k3.1.abs(), &format!("dK3/ds n={n} s={s}"));
            for &th in &[0.2, 0.5, 0.8] {
                let phi = th * w.phi_s;
                let (_, dk2) = w.k2_d(n, phi, k3);
                let fd = (wp.k2(n, phi, wp.k3(n)) - wm.k2(n, phi, wm.k3(n))) / (2.0 * hs);
                close(dk2, fd, dk2.abs(), &format!("dK2/ds n={n} s={s} th={th}"));
            }
        }
    }
}

/// sin φ_s from σ_s = sin(φ_s/2) agrees with the sine of φ_s over the contact angles
/// s < r gives (φ_s < 90°).
#[test]
fn the_sine_of_the_contact_angle_from_its_half_angle() {
    let mut worst: f64 = 0.0;
    for i in 1..=10_000 {
        let w = Wheel::new(0.3, 0.3 * i as f64 / 10_001.0);
        worst = worst.max((w.sin_phi_s() / w.phi_s.sin() - 1.0).abs());
    }
    assert!(worst < 1e-15, "{worst:e}");
    let tiny = Wheel::new(0.3, 1e-12);
    assert!((tiny.sin_phi_s() / tiny.phi_s.sin() - 1.0).abs() < 1e-15);
}

#[test]
fn wheel_integrals_closed_form_n1() {
    // n = 1: ∫_0^φ (r cos φ − r + s) cos φ dφ = r(φ/2 + sin 2φ/4) + (s − r) sin φ, used
    // by k2/k3 at n = 1; against that formula as printed and the general rules
    let fine_gl = GaussLegendre::new(30);
    let fine_ts = TanhSinh::new(0.025, 4.5);
    for &(r, s) in &[(0.35, 0.02), (0.35, 0.0005), (0.3, 0.2), (0.3, 0.33)] {
        let w = Wheel::new(r, s);
        let cf = |p: f64| r * (p / 2.0 + (2.0 * p).sin() / 4.0) + (s - r) * p.sin();
        let k3 = w.k3_d(1.0);
        let k3_rule = w.k3_with(1.0, &fine_ts);
        assert_relative_eq!(k3.0, cf(w.phi_s), max_relative = 1e-9);
        assert_relative_eq!(k3.0, k3_rule[0], max_relative = 1e-13);
        assert_relative_eq!(k3.1, k3_rule[1], max_relative = 1e-10);
        for &th in &[0.2, 0.5, 0.7, 0.99] {
            let phi = th * w.phi_s;
            let k2 = w.k2_d(1.0, phi, k3);
            let k2_rule = w.k2_with(1.0, phi, (k3_rule[0], k3_rule[1]), &fine_gl, &fine_ts);
            assert_relative_eq!(k2.0, k2_rule[0], max_relative = 1e-12);
            assert_relative_eq!(k2.1, k2_rule[1], max_relative = 1e-9);
        }
    }
    // and I(q, 1) against the general method
    for &q in &[0.999, 0.9, 0.5, 0.2, 0.05, 1e-3, 1e-9, 1e-15, 1e-40] {
        let lq = f64::ln(q);
        assert_relative_eq!(
            shape_integral(1.0, lq),
            shape_integral_any(1.0, lq, Accuracy::FULL),
            max_relative = 1e-13
        );
    }
}

/// Ê alone ([`length_excess`], the plain evaluation's) equals the value of Ê with its
/// derivatives ([`length_excess_d`], a Jacobian's base) to the bit: the general model's
/// halves read from either must agree exactly.
#[test]
fn length_excess_alone_is_the_value_with_derivatives() {
    let mut checked = 0;
    for n in [0.2, 0.7, 1.0, 1.3, 2.5, 4.0, 6.0] {
        for lq in [
            0.0,
            -1e-9,
            -0.05,
            -0.2,
            -0.5,
            -1.5,
            -4.0,
            -12.0,
            -40.0,
            f64::NEG_INFINITY,
        ] {
            for c in [0.3, 1.0, 1.7, 2.5, 9.0, 60.0] {
                let alone = length_excess(n, lq, c);
                let with = length_excess_d(n, lq, c)[0];
                if with.is_nan() {
                    assert!(alone.is_nan(), "n {n} ln q {lq} c {c}");
                    continue;
                }
                assert_eq!(alone.to_bits(), with.to_bits(), "n {n} ln q {lq} c {c}");
                checked += 1;
            }
        }
    }
    assert!(checked > 300, "{checked}");
}
