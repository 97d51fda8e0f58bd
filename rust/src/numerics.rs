//! Elementary functions the integrals and the suspension geometry need without
//! cancellation: relative exponentials, x − sin x, powers of positive numbers, the sine and
//! cosine of small angles, cosh and sinh(x)/x near 0 by their series.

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
    if x.abs() < 0.25 {
        // x^3/6 - x^5/120 + x^7/5040 - x^9/362880 + x^11/39916800
        let x2 = x * x;
        x * x2
            * (1.0 / 6.0
                - x2 * (1.0 / 120.0
                    - x2 * (1.0 / 5040.0 - x2 * (1.0 / 362_880.0 - x2 / 39_916_800.0))))
    } else {
        x - x.sin()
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
