//! Elementary functions the integrals and the suspension geometry need without
//! cancellation: relative exponentials, x − sin x, powers of positive numbers, the sine and
//! cosine of small angles, cosh and sinh(x)/x near 0 by their series; and the two
//! numerical helpers both models' solvers share: the scale that caps a Newton step, and
//! derivatives by Richardson-extrapolated central differences.

/// exprel(x) = (e^x − 1)/x, with exprel(0) = 1.
#[inline]
pub fn exprel(x: f64) -> f64 {
    if x.abs() < 1e-5 {
        1.0 + x * (0.5 + x / 6.0)
    } else {
        x.exp_m1() / x
    }
}

/// x − sin x without cancellation for small x.
#[inline]
pub fn x_minus_sin(x: f64) -> f64 {
    x_minus_given_sin(x, || x.sin())
}

/// x − sin x as [`x_minus_sin`], sin x (called only beyond the series' reach) given.
#[inline]
pub fn x_minus_given_sin(x: f64, sin_x: impl FnOnce() -> f64) -> f64 {
    if x.abs() < 0.25 {
        // x^3/6 - x^5/120 + x^7/5040 - x^9/362880 + x^11/39916800
        let x2 = x * x;
        x * x2
            * (1.0 / 6.0
                - x2 * (1.0 / 120.0
                    - x2 * (1.0 / 5040.0 - x2 * (1.0 / 362_880.0 - x2 / 39_916_800.0))))
    } else {
        x - sin_x()
    }
}

/// x^e for x ≥ 0, by multiplication or a square root for the exponents n = 1 (the paper's
/// terrain) gives (1, 2, 1/2): `powf` is the most frequent transcendental call of an
/// evaluation.
#[inline]
pub fn pw(x: f64, e: f64) -> f64 {
    if e == 2.0 {
        x * x
    } else if e == 1.0 {
        x
    } else if e == 0.5 {
        x.sqrt()
    } else {
        x.powf(e)
    }
}

/// x^a for x > 0 as exp(a ln x): about half the cost of `powf`, and as accurate here,
/// where |a ln x| is of order one (the error is that of the exponent, ~1e-16 relative).
#[inline]
pub fn pow_pos(x: f64, a: f64) -> f64 {
    (a * x.ln()).exp()
}

/// (sin x, cos x), by their Taylor polynomials where |x| ≤ 1/8 (the half-angles of the
/// suspension's small angle changes, nearly always: terms to x¹¹ and x¹², the first left
/// out below 3e-22; within an ulp or two of `sin_cos`, as tested, at a third of its
/// instructions), by `sin_cos` beyond.
#[inline]
pub fn small_sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > 0.125 {
        return x.sin_cos();
    }
    let z = x * x;
    let s = x + x
        * z
        * (-1.0 / 6.0
            + z * (1.0 / 120.0
                + z * (-1.0 / 5040.0 + z * (1.0 / 362_880.0 - z * (1.0 / 39_916_800.0)))));
    let c = 1.0
        + z * (-0.5
            + z * (1.0 / 24.0
                + z * (-1.0 / 720.0
                    + z * (1.0 / 40_320.0
                        + z * (-1.0 / 3_628_800.0 + z * (1.0 / 479_001_600.0))))));
    (s, c)
}

/// cosh x, by its Taylor polynomial where |x| ≤ 1/8 (the catenary arguments ρλ/(2bT) of
/// the upper run, nearly always: terms to x¹², the first left out below 3e-24; within an
/// ulp of `cosh`, as tested, at a fraction of its instructions), by `cosh` beyond. (The
/// cosine's polynomial of [`small_sin_cos`] at −x² gives the same bits with a sign flip
/// and a negation more: written out.)
#[inline]
pub fn small_cosh(x: f64) -> f64 {
    if x.abs() > 0.125 {
        return x.cosh();
    }
    let z = x * x;
    1.0 + z
        * (0.5
            + z * (1.0 / 24.0
                + z * (1.0 / 720.0
                    + z * (1.0 / 40_320.0 + z * (1.0 / 3_628_800.0 + z / 479_001_600.0)))))
}

/// sinh x from one exponential, (e^x − e^−x)/2, where |x| ≥ 1/2 (the difference loses at
/// most a bit there; libm's `sinh` goes through `expm1`, several times the instructions);
/// libm's below.
#[inline]
pub fn sinh_fast(x: f64) -> f64 {
    if x.abs() < 0.5 {
        x.sinh()
    } else {
        let e = x.exp();
        0.5 * (e - 1.0 / e)
    }
}

/// asinh x from one logarithm, sign(x) ln(|x| + sqrt(x² + 1)), for |x| ≥ 1/2 (the
/// logarithm's argument is then ≥ 1.6, where it is well conditioned: within a few ulps);
/// libm's below. The inverse of [`sinh_fast`] as accurately (a sweep re-reads its
/// sinkages' unknowns in each point's scale by the two: libm's pair costs ~3 × as much).
#[inline]
pub fn asinh_fast(x: f64) -> f64 {
    let a = x.abs();
    if !(0.5..=1e150).contains(&a) {
        x.asinh()
    } else {
        (a + (a * a + 1.0).sqrt()).ln().copysign(x)
    }
}

/// cosh x from one exponential, (e^x + e^−x)/2 (no cancellation anywhere).
#[inline]
pub fn cosh_fast(x: f64) -> f64 {
    let e = x.exp();
    0.5 * (e + 1.0 / e)
}

/// sinh(x)/x − 1 to full relative precision (the series below |x| = 1).
#[inline]
pub fn sinhc_m1(x: f64) -> f64 {
    let x2 = x * x;
    if x2 < 1.0 {
        // Σ_{k≥1} x^{2k}/(2k+1)!
        let mut term = x2 / 6.0;
        let mut sum = term;
        let mut k = 1.0;
        while term > 1e-17 * sum {
            k += 1.0;
            term *= x2 / ((2.0 * k) * (2.0 * k + 1.0));
            sum += term;
        }
        sum
    } else {
        (x.sinh() - x) / x
    }
}

/// d/dx sinhc(x) = (x cosh x − sinh x)/x².
#[inline]
pub fn sinhc_prime(x: f64) -> f64 {
    if x.abs() < 0.1 {
        // x/3 + x³/30 + x⁵/840 + x⁷/45360
        let x2 = x * x;
        x * (1.0 / 3.0 + x2 * (1.0 / 30.0 + x2 * (1.0 / 840.0 + x2 / 45_360.0)))
    } else {
        (x * x.cosh() - x.sinh()) / (x * x)
    }
}

/// sinhc(x0) − sinhc(x1) given dx = x0 − x1 (computed by the caller without cancellation):
/// close together, dx times the mean slope (4-point Gauss–Legendre, exact to degree 7 on
/// an interval at most a quarter of the abscissa); apart, a difference of sinhc − 1.
#[inline]
pub fn sinhc_drop(x0: f64, x1: f64, dx: f64) -> f64 {
    let (a, b) = (x0 * x0, x1 * x1);
    if a.max(b) < 0.01 {
        // Σ_k (x0^{2k} − x1^{2k})/(2k+1)!, x0^{2k} − x1^{2k} = dx (x0 + x1) Σ_{j<k} a^j b^{k−1−j}
        // (|x| < 0.1: the sixth term is below 1e-19 of the first)
        let (s1, s2) = (1.0, a + b);
        let s3 = a * s2 + b * b;
        let s4 = a * s3 + b * b * b;
        let s5 = a * s4 + b * b * b * b;
        return dx
            * (x0 + x1)
            * (s1 / 6.0 + s2 / 120.0 + s3 / 5040.0 + s4 / 362_880.0 + s5 / 39_916_800.0);
    }
    if dx.abs() <= 0.25 * x0.abs().max(x1.abs()) {
        const NODES: [(f64, f64); 4] = [
            (0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
            (0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
            (-0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
            (-0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
        ];
        let mid = 0.5 * (x0 + x1);
        0.5 * dx
            * NODES
                .iter()
                .map(|&(u, w)| w * sinhc_prime(mid + 0.5 * dx * u))
                .sum::<f64>()
    } else {
        sinhc_m1(x0) - sinhc_m1(x1)
    }
}

/// The factor (at most 1) that brings every component of a Newton step `dy` within its
/// cap, `|dy_i| <= caps_i`, keeping its direction.
#[inline]
pub fn step_scale<'a>(dy: impl IntoIterator<Item = &'a f64>, caps: &[f64]) -> f64 {
    let mut scale: f64 = 1.0;
    for (d, c) in dy.into_iter().zip(caps) {
        if d.abs() > *c {
            scale = scale.min(c / d.abs());
        }
    }
    scale
}

/// The backtracking line search both models' Newton iterations use: the step lengths
/// λ = `lam0`, λ/2, … (at most 40), each `trial(λ)` evaluated (None: outside the domain), the
/// first whose merit m (the sum of squared residuals) decreases enough is taken —
/// m < (1 − 1e-4 λ) m0, Armijo's condition, or `also(λ, m)`; `give_up(λ)` after a failed
/// trial ends the search early. Returns the λ taken and its evaluation.
#[inline]
pub fn backtrack<T>(
    lam0: f64,
    m0: f64,
    mut trial: impl FnMut(f64) -> Option<(T, f64)>,
    also: impl Fn(f64, f64) -> bool,
    give_up: impl Fn(f64) -> bool,
) -> Option<(f64, T)> {
    let mut lam = lam0;
    for _ in 0..40 {
        if let Some((t, m)) = trial(lam) {
            if m < (1.0 - 1e-4 * lam) * m0 || also(lam, m) {
                return Some((lam, t));
            }
        }
        lam *= 0.5;
        if give_up(lam) {
            break;
        }
    }
    None
}

/// d/dx of a vector function at 0 by Richardson's extrapolation of central differences
/// with steps h and h/2: (4 D(h/2) − D(h)) / 3, error O(h⁴).
pub fn richardson<E>(
    h: f64,
    f: impl Fn(f64) -> std::result::Result<Vec<f64>, E>,
) -> std::result::Result<Vec<f64>, E> {
    let (p1, m1) = (f(h)?, f(-h)?);
    let (p2, m2) = (f(0.5 * h)?, f(-0.5 * h)?);
    Ok((0..p1.len())
        .map(|i| {
            let d1 = (p1[i] - m1[i]) / (2.0 * h);
            let d2 = (p2[i] - m2[i]) / h;
            (4.0 * d2 - d1) / 3.0
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The one-logarithm asinh agrees with libm's to a few ulp over the sinkage unknowns'
    /// range (and both ways with the one-exponential sinh), odd, and libm's below 1/2.
    #[test]
    fn asinh_from_one_logarithm_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in -40_000..=40_000 {
            let x = 1e6 * (i as f64 / 40_000.0).powi(5);
            if x != 0.0 {
                worst = worst.max((asinh_fast(x) / x.asinh() - 1.0).abs());
                assert_eq!(asinh_fast(-x), -asinh_fast(x));
            }
            let y = 12.0 * i as f64 / 40_000.0;
            if y != 0.0 {
                worst = worst.max((asinh_fast(sinh_fast(y)) / y - 1.0).abs());
            }
        }
        assert!(worst < 1e-15, "{worst}");
        assert_eq!(asinh_fast(0.3), 0.3f64.asinh());
    }

    /// The one-exponential sinh and cosh agree with libm's to a few ulp over the range the
    /// memory's line branches and the sinkage unknowns use (and sinh is libm's below 1/2).
    #[test]
    fn sinh_and_cosh_from_one_exponential_match_libm() {
        let mut worst: f64 = 0.0;
        for i in -40_000..=40_000 {
            let x = 700.0 * (i as f64 / 40_000.0).powi(3);
            worst = worst.max((sinh_fast(x) / x.sinh() - 1.0).abs());
            worst = worst.max((cosh_fast(x) / x.cosh() - 1.0).abs());
        }
        assert!(worst < 1e-15, "{worst:e}");
        assert_eq!(sinh_fast(0.0), 0.0);
        assert_eq!(sinh_fast(0.3), 0.3f64.sinh());
        assert_eq!(sinh_fast(-0.49), (-0.49f64).sinh());
        assert_eq!(cosh_fast(0.0), 1.0);
    }

    /// Richardson's derivative is exact for polynomials up to degree 4 (to round-off) and
    /// fourth order beyond; the step scale caps the largest ratio and keeps small steps.
    #[test]
    fn richardson_is_fourth_order_and_step_scale_caps() {
        let poly = |x: f64| -> Result<Vec<f64>, ()> {
            Ok(vec![1.0 + 2.0 * x - x.powi(3) + 0.5 * x.powi(4)])
        };
        let d = richardson(0.1, poly).unwrap();
        assert!((d[0] - 2.0).abs() < 1e-13, "{d:?}");
        let e =
            |h: f64| (richardson(h, |x: f64| Ok::<_, ()>(vec![x.exp()])).unwrap()[0] - 1.0).abs();
        assert!(e(0.1) / e(0.05) > 14.0, "{} {}", e(0.1), e(0.05));
        assert_eq!(richardson(0.1, |_| Err::<Vec<f64>, _>("no")), Err("no"));
        assert_eq!(step_scale(&[0.5, -6.0, 1.0], &[1.0, 3.0, 2.0]), 0.5);
        assert_eq!(step_scale(&[0.5, 1.0], &[1.0, 3.0]), 1.0);
    }

    /// The line search halves until Armijo's condition holds, skips trials outside the
    /// domain, takes the extra condition, and stops where told.
    #[test]
    fn backtrack_halves_to_the_first_sufficient_decrease() {
        // merit of a step λ along a descent direction of f(y) = (y − 0.1)²: from y = 0, dy = 1
        let merit = |lam: f64| (lam - 0.1f64).powi(2);
        let m0 = merit(0.0);
        let (lam, m) = backtrack(
            1.0,
            m0,
            |l| Some((merit(l), merit(l))),
            |_, _| false,
            |_| false,
        )
        .unwrap();
        assert_eq!(lam, 0.125);
        assert!(m < m0);
        let none = backtrack(
            1.0,
            m0,
            |l| (l < 0.3).then(|| (l, merit(l))),
            |_, _| false,
            |_| false,
        );
        assert_eq!(none.map(|r| r.0), Some(0.125));
        assert!(backtrack(1.0, m0, |l| Some((l, merit(l))), |_, _| false, |l| l < 0.3).is_none());
        let took = backtrack(1.0, m0, |l| Some((l, merit(l))), |l, _| l == 1.0, |_| false);
        assert_eq!(took.map(|r| r.0), Some(1.0));
    }
}
