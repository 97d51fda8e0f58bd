//! The track between two road wheels (docs/model.md §3, §5): the improper shape integrals of
//! portion 1 and the wheel integrals of portion 2.
//!
//! Everything is written in the ratio q = z_m / z_c ∈ [0, 1), passed as `lq = ln q`
//! (`-inf` for q = 0, the lift-off regime of n < 1), so that z_m ≪ z_c loses no accuracy.

use crate::numerics::{exprel, pow_pos, pw, x_minus_sin};
use crate::quadrature::{gl10, gl12, gl16, gl4, gl5, gl6, gl8, tanh_sinh, GaussLegendre, TanhSinh};

/// How accurately the integrals of an evaluation are wanted. [`Accuracy::FULL`] (round-off)
/// is what every public function gives; a solve asks for less on its first iterates, whose
/// only use is the direction of the next step (docs/model.md §6, "Accuracy of the first
/// iterates"): the power series stop at the tolerance instead of at 1e-17 and, from
/// [`Accuracy::COARSE_RULES`] on, the quadratures take rules of fewer nodes (their error is
/// below 1e-7 relative over the domain, as tested).
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
pub struct Accuracy(f64);

impl Accuracy {
    /// Round-off: the series run to 1e-17 of their sums and the rules are the fine ones.
    pub const FULL: Accuracy = Accuracy(1e-17);
    /// The tolerance from which the coarse quadrature rules are used.
    pub const COARSE_RULES: f64 = 1e-7;
    /// The coarsest accuracy an evaluation may ask for.
    pub const COARSEST: f64 = 1e-6;
    /// The tolerance from which the rough quadrature rules are used (the first evaluation
    /// of a rough start: error ~2e-6 at most, as tested).
    pub const ROUGH_RULES: f64 = 1e-6;

    /// A relative tolerance, clamped to [1e-17, [`Accuracy::COARSEST`]].
    pub fn relative(tol: f64) -> Self {
        Accuracy(if tol.is_nan() {
            1e-17
        } else {
            tol.clamp(1e-17, Self::COARSEST)
        })
    }

    /// The relative tolerance.
    pub fn tolerance(self) -> f64 {
        self.0
    }

    /// Whether this is round-off accuracy.
    pub fn is_full(self) -> bool {
        self.0 <= 1e-17
    }

    /// Whether the quadratures may take their coarse rules.
    #[inline]
    fn coarse(self) -> bool {
        self.0 >= Self::COARSE_RULES
    }

    /// Whether the quadratures may take their rough rules.
    #[inline]
    fn rough(self) -> bool {
        self.0 >= Self::ROUGH_RULES
    }
}

/// Terms the power series below may take (they stop at 1e-17 long before: ≤ ~60).
const SERIES_TERMS: usize = 400;

/// 1/(i + 1), so that the series multiply where they would divide.
const RECIP: [f64; 2 * SERIES_TERMS + 2] = {
    let mut a = [0.0; 2 * SERIES_TERMS + 2];
    let mut i = 0;
    while i < a.len() {
        a[i] = 1.0 / (i as f64 + 1.0);
        i += 1;
    }
    a
};

/// Coefficients a_j of h(u) = 2(1 − 2u)/sqrt(1 − u) = Σ a_j u^j: a_j = 2(c_j − 2c_{j−1}) with
/// c_j = c_{j−1}(2j − 1)/(2j) those of (1 − u)^{−1/2}.
const H_COEFFS: [f64; SERIES_TERMS] = {
    let mut a = [0.0; SERIES_TERMS];
    a[0] = 2.0;
    let mut c = 1.0;
    let mut j = 1;
    while j < SERIES_TERMS {
        let c_prev = c;
        c *= (2.0 * j as f64 - 1.0) / (2.0 * j as f64);
        a[j] = 2.0 * (c - 2.0 * c_prev);
        j += 1;
    }
    a
};

/// (v^{n+1} − 1)/(v − 1) at v = 1 + y, without cancellation.
#[inline]
fn d_ratio(np1: f64, y: f64) -> f64 {
    if y > 0.5 {
        ((1.0 + y).powf(np1) - 1.0) / y
    } else {
        (np1 * y.ln_1p()).exp_m1() / y
    }
}

/// ∫_1^{1+ym} (v^{n+1} − 1)^{-1/2} dv, with v = 1 + ym t² removing the end-point singularity.
fn j_near(np1: f64, ym: f64) -> f64 {
    j_near_with(np1, ym, gl16(), 1)
}

/// [`j_near`] at an accuracy: 8 nodes instead of 16 for a coarse one up to n = 4.
fn j_near_acc(np1: f64, ym: f64, acc: Accuracy) -> f64 {
    let g = if np1 > 5.0 {
        gl16()
    } else if acc.rough() {
        gl6()
    } else if acc.coarse() {
        gl8()
    } else {
        gl16()
    };
    j_near_with(np1, ym, g, 1)
}

/// [`j_near`] with a given rule on `panels` equal panels.
fn j_near_with(np1: f64, ym: f64, g: &GaussLegendre, panels: usize) -> f64 {
    let f = |t: f64| 1.0 / d_ratio(np1, ym * t * t).sqrt();
    let h = 1.0 / panels as f64;
    let sum: f64 = (0..panels)
        .map(|i| g.integrate(i as f64 * h, (i + 1) as f64 * h, f))
        .sum();
    2.0 * ym.sqrt() * sum
}

const V0: f64 = 4.0;

/// The shape integral I(q, n) = ∫_q^1 (u^{n+1} − q^{n+1})^{-1/2} du, so that
/// `∫_{z_m}^{z_c} F dz = z_c^{(1−n)/2} I(q, n)` (eqs 10–12).
///
/// Written as q^{(1−n)/2} ∫_1^{1/q} (v^{n+1} − 1)^{-1/2} dv: the part up to v = 4 by
/// Gauss–Legendre after v = 1 + y t², the rest by the binomial series of
/// (1 − v^{−(n+1)})^{−1/2} integrated term by term in closed form. Exact for every q,
/// including q → 0 (where I → 2/(1−n) for n < 1 and diverges for n ≥ 1).
pub fn shape_integral(n: f64, lq: f64) -> f64 {
    shape_integral_acc(n, lq, Accuracy::FULL)
}

/// [`shape_integral`] at an accuracy.
pub fn shape_integral_acc(n: f64, lq: f64, acc: Accuracy) -> f64 {
    if !in_domain(n, lq, 1.0) {
        return f64::NAN;
    }
    if n == 1.0 {
        // arccosh(1/q) = ln((1 + sqrt(1 − q²)) / q)
        return -lq + (-(2.0 * lq).exp_m1()).sqrt().ln_1p();
    }
    shape_integral_any(n, lq, acc)
}

/// A value that depends on n alone, kept for the last n asked for on this thread: a solve
/// (and a sweep point) evaluates its system many times at one n, so the n-only parts of
/// the integrals are worked out once. The value is a function of n only, so the cache
/// cannot change a result.
struct PerN(std::cell::Cell<(f64, f64)>);

impl PerN {
    const fn new() -> Self {
        PerN(std::cell::Cell::new((f64::NAN, f64::NAN)))
    }

    #[inline]
    fn get(&self, n: f64, f: impl FnOnce(f64) -> f64) -> f64 {
        let (n0, v0) = self.0.get();
        if n0 == n {
            return v0;
        }
        let v = f(n);
        self.0.set((n, v));
        v
    }
}

thread_local! {
    /// ∫_1^{V0} (v^{n+1} − 1)^{-1/2} dv of [`shape_integral_any`].
    static J_V0: PerN = const { PerN::new() };
    /// M_0 = (√π / 2) Γ(n+1) / Γ(n+3/2) of [`Wheel::k3_d`].
    static BETA_M0: PerN = const { PerN::new() };
    /// V0^{1 − 3(n+1)/2} and V0^{−(n+1)}: the first term's factor and the ratio of the
    /// series of [`shape_integral_any`].
    static V0_FIRST: PerN = const { PerN::new() };
    static V0_RATIO: PerN = const { PerN::new() };
}

/// [`shape_integral`] without the closed form of n = 1.
fn shape_integral_any(n: f64, lq: f64, acc: Accuracy) -> f64 {
    let np1 = n + 1.0;
    if lq == f64::NEG_INFINITY {
        return 2.0 / (1.0 - n);
    }
    let xm1 = (-lq).exp_m1(); // 1/q − 1
    let half1mn = 0.5 * (1.0 - n);
    if half1mn * lq > 709.0 {
        // n > 1: I ~ q^{(1−n)/2} J(∞) overflows
        return f64::INFINITY;
    }
    if xm1 <= V0 - 1.0 {
        return (half1mn * lq).exp() * j_near_acc(np1, xm1, acc);
    }
    let lnv0 = V0.ln();
    let big_l = -lq - lnv0; // ln(X / V0) > 0
    let j_v0 = J_V0.with(|c| c.get(n, |n| j_near(n + 1.0, V0 - 1.0)));
    let q_half = (half1mn * lq).exp(); // q^{(1−n)/2}
    let mut total = q_half * j_v0;
    // j = 0: q^{(1−n)/2} ∫_{V0}^{X} v^{-(n+1)/2} dv
    total += big_l * exprel(-half1mn * big_l);
    // term j: c_j q^{(1−n)/2} V0^{1−e} (1 − e^{−(e−1)L}) / (e − 1), e = (n+1)(j + 1/2); the two
    // exponentials are geometric in j (ratios V0^{−(n+1)} and e^{−(n+1)L}), so they are
    // carried by multiplication (each term's relative rounding grows ~j ε, on terms that
    // shrink at least as fast as (1/2)^j); 1 − e^{−x} is taken by expm1 while x < 1
    let mut cj = 1.0;
    let e1 = 1.5 * np1;
    // (V0^{1−e1} and V0^{−(n+1)} depend on n alone)
    let mut a = q_half * V0_FIRST.with(|c| c.get(n, |_| ((1.0 - e1) * lnv0).exp()));
    let a_ratio = V0_RATIO.with(|c| c.get(n, |_| (-np1 * lnv0).exp()));
    let mut x = (e1 - 1.0) * big_l;
    let mut d = (-x).exp();
    let d_ratio = (-np1 * big_l).exp();
    let mut e = e1;
    for j in 1..200 {
        let jf = j as f64;
        cj *= (2.0 * jf - 1.0) / (2.0 * jf);
        let one_minus_d = if x < 1.0 { -(-x).exp_m1() } else { 1.0 - d };
        let term = cj * a * one_minus_d / (e - 1.0);
        total += term;
        if term.abs() <= acc.0 * total.abs() {
            break;
        }
        a *= a_ratio;
        d *= d_ratio;
        x += np1 * big_l;
        e += np1;
    }
    total
}

/// u^{n+1} − q^{n+1} at u = q + δ, without cancellation.
#[inline]
fn p_of(np1: f64, q: f64, qn1: f64, u: f64, delta: f64) -> f64 {
    if delta > q {
        // u > 2q: the plain difference loses at most a couple of bits
        pow_pos(u, np1) - qn1
    } else {
        // q^{n+1} ((1 + δ/q)^{n+1} − 1)
        qn1 * (np1 * (delta / q).ln_1p()).exp_m1()
    }
}

/// ∂I/∂ln q of the shape integral, given I = [`shape_integral`]`(n, lq)`:
/// I = q^{(1−n)/2} J(1/q) with J(X) = ∫_1^X (v^{n+1} − 1)^{-1/2} dv, so
/// ∂I/∂ln q = (1−n)/2 · I − (1 − q^{n+1})^{-1/2} (zero at q = 0, where I is constant).
pub fn shape_integral_dlq(n: f64, lq: f64, i_shape: f64) -> f64 {
    if lq == f64::NEG_INFINITY {
        return 0.0;
    }
    0.5 * (1.0 - n) * i_shape - 1.0 / (-((n + 1.0) * lq).exp_m1()).sqrt()
}

/// The length excess integral Ê(q, n, c) = ∫_q^1 sqrt(P)/(sqrt(P + c²) + c) du with
/// P = u^{n+1} − q^{n+1}; the track arc length of portion 1 exceeds its chord x_c by
/// z_c Ê (the integrand is sqrt(1 + y²) − y of eq. 38, y = sqrt((n+1)H/2k) F).
pub fn length_excess(n: f64, lq: f64, c: f64) -> f64 {
    length_excess_d(n, lq, c)[0]
}

/// [Ê, ∂Ê/∂ln q, ∂Ê/∂c] of [`length_excess`], on the same nodes.
///
/// With g(P) = sqrt(P)/(S + c), S = sqrt(P + c²): ∂g/∂P = c / (2 sqrt(P) S (S + c)) and
/// ∂g/∂c = −sqrt(P) / (S (S + c)); the lower limit contributes nothing (g(0) = 0), so
/// ∂Ê/∂ln q = −(n+1) q^{n+1} ∫ ∂g/∂P du.
pub fn length_excess_d(n: f64, lq: f64, c: f64) -> [f64; 3] {
    if !in_domain(n, lq, c) {
        return [f64::NAN; 3];
    }
    excess_and_shape(n, lq, c, Accuracy::FULL).0
}

/// Where the span integrals are defined: 0 < n ≤ 10 (the terrain's valid range: the
/// rules' panels are laid out for it), ln q ≤ 0 (−∞ included), c > 0 finite. Outside, the
/// public functions return NaN at once instead of running their rules.
#[inline]
fn in_domain(n: f64, lq: f64, c: f64) -> bool {
    n > 0.0 && n <= 10.0 && lq <= 0.0 && c > 0.0 && c.is_finite()
}

/// The integrals of a span, I = [`shape_integral`] and [Ê, ∂Ê/∂ln q, ∂Ê/∂c] of
/// [`length_excess_d`]: [I, Ê, ∂Ê/∂ln q, ∂Ê/∂c].
pub fn span_integrals(n: f64, lq: f64, c: f64) -> [f64; 4] {
    span_integrals_acc(n, lq, c, Accuracy::FULL)
}

/// [`span_integrals`] at an accuracy.
pub fn span_integrals_acc(n: f64, lq: f64, c: f64, acc: Accuracy) -> [f64; 4] {
    if !in_domain(n, lq, c) {
        return [f64::NAN; 4];
    }
    let ([e, e_lq, e_c], i) = excess_and_shape(n, lq, c, acc);
    [
        i.unwrap_or_else(|| shape_integral_acc(n, lq, acc)),
        e,
        e_lq,
        e_c,
    ]
}

/// q from which I rides on the nodes of Ê: 1/sqrt(P) is then smooth on them (the
/// boundary-layer width sqrt(q/(1−q)) is ≥ 0.58); below, I has a boundary layer those
/// nodes do not resolve and comes from [`shape_integral`].
const Q_SHARED_NODES: f64 = 0.25;

/// [Ê, ∂Ê/∂ln q, ∂Ê/∂c], and I where it comes on the shared nodes (None: I needs its
/// own evaluation).
fn excess_and_shape(n: f64, lq: f64, c: f64, acc: Accuracy) -> ([f64; 3], Option<f64>) {
    if let Some([e, e_c]) = length_excess_on_surface(n, lq, c, acc) {
        return ([e, 0.0, e_c], None);
    }
    let [e, e_lq, e_c, i] = span_quadrature(n, lq, c, acc);
    // (for n > 4 the panels of Ê are not sized for 1/sqrt(P): I on its own)
    let shared = lq >= Q_SHARED_NODES.ln() && n <= 4.0;
    ([e, e_lq, e_c], shared.then_some(i))
}

/// [Ê, ∂Ê/∂c] at q = 0 (the track lies on the surface between wheels, n < 1) for c ≥ 3/2,
/// in closed form: with P = u^{2α}, α = (n+1)/2, the integrand is (S − c)/sqrt(P) =
/// c Σ_{m≥1} C(1/2, m) (P/c²)^m / sqrt(P), so Ê = Σ_{m≥1} C(1/2, m) c^{1−2m} / (α(2m−1) + 1),
/// a series in 1/c² ≤ 4/9. None where it does not apply.
fn length_excess_on_surface(n: f64, lq: f64, c: f64, acc: Accuracy) -> Option<[f64; 2]> {
    if lq != f64::NEG_INFINITY || c < 1.5 {
        return None;
    }
    let alpha = 0.5 * (n + 1.0);
    let y = 1.0 / (c * c);
    let mut b = 0.5; // C(1/2, m)
    let mut cp = 1.0 / c; // c^{1−2m}
    let (mut e, mut e_c) = (0.0, 0.0);
    for m in 1..400 {
        let mf = m as f64;
        let term = b * cp / (alpha * (2.0 * mf - 1.0) + 1.0);
        e += term;
        e_c += (1.0 - 2.0 * mf) * term / c;
        if term.abs() <= acc.0 * e.abs() {
            break;
        }
        b *= (0.5 - mf) / (mf + 1.0);
        cp *= y;
    }
    Some([e, e_c])
}

/// [Ê, ∂Ê/∂ln q, ∂Ê/∂c, I on the same nodes (valid for q ≥ [`Q_SHARED_NODES`] only)].
fn span_quadrature(n: f64, lq: f64, c: f64, acc: Accuracy) -> [f64; 4] {
    // a coarse accuracy takes each rule's coarse partner (error below 1e-7, as tested), a
    // rough one (the first evaluation of a rough start) its rough one (~2e-6 at most)
    let (coarse, rough) = (acc.coarse(), acc.rough());
    let pick = |fine: &'static GaussLegendre,
                partner: &'static GaussLegendre,
                rougher: &'static GaussLegendre| {
        if rough {
            rougher
        } else if coarse {
            partner
        } else {
            fine
        }
    };
    // one panel where the nearest singularities (u = 0 at t = ±i sqrt(q/(1−q)), P = −c²)
    // are far enough from [0, 1]; the rules and their ranges from a scan against a 40-point
    // rule with panels over 0.05 ≤ n ≤ 4, 1 ≤ c ≤ 60: worst 1e-14 (8 points, q ≥ 0.9),
    // 3e-15 (10, q ≥ 0.8), 6e-15 (12, q ≥ 0.65); 16 points for q ≥ 1/4 once c ≥ 2
    if n <= 4.0 {
        if c >= 1.0 {
            // (ln q from which the rule applies: ln 0.9, ln 0.8, ln 0.65)
            let single = [
                (-0.105_360_515_657_826_3, pick(gl8(), gl5(), gl4())),
                (-0.223_143_551_314_209_7, pick(gl10(), gl6(), gl5())),
                (-0.430_782_916_092_454_2, pick(gl12(), gl6(), gl5())),
            ];
            if let Some(&(_, g)) = single.iter().find(|(lq0, _)| lq >= *lq0) {
                return length_excess_with(n, lq, c, g, 2.0, 1.0);
            }
        }
        if lq >= Q_SHARED_NODES.ln() && c >= 2.0 {
            return length_excess_with(n, lq, c, pick(gl16(), gl8(), gl6()), 2.0, 1.0);
        }
    }
    // Geometric panels from the boundary layer up (below t = 10^(-16/(n+3)) the integrand,
    // ~ t^(n+2), carries < 1e-16 of the total): coarser when c is large (the singularity
    // at P = −c² is then far away), finer for n > 1, where that singularity, at
    // t ≈ c^{1/(n+1)} e^{iπ/(2(n+1))}, comes closer to the real axis. Ratios and rules from
    // a scan against a 40-point rule with panels of ratio 1.1 over 1 ≤ n ≤ 10, q ≥ 1e-17,
    // 0.3 ≤ c ≤ 100: worst 4e-14 (10 points up to n = 4, 16 beyond)
    // (coarse: the panels start where the integrand's part below carries 1e-9 of the total,
    // not 1e-16, and grow twice as fast)
    let base: f64 = if c < 2.0 { 2.0 } else { 4.0 }
        * if rough && c >= 2.0 {
            4.0
        } else if coarse {
            2.0
        } else {
            1.0
        };
    // (10^x as e^{x ln 10}, and c^{1/(n+1)} below likewise: panel ends, for which pow's
    // last bit does not matter)
    let digits = if rough {
        -7.0
    } else if coarse {
        -9.0
    } else {
        -16.0
    };
    let floor = (std::f64::consts::LN_10 * digits / (n + 3.0)).exp();
    if n <= 1.0 {
        return length_excess_with(n, lq, c, pick(gl10(), gl6(), gl5()), base, floor);
    }
    let (k, g) = if n <= 4.0 {
        ([0.8, 1.5], pick(gl10(), gl6(), gl5()))
    } else {
        ([1.5, 3.0], pick(gl16(), gl8(), gl6()))
    };
    let k = if c < 2.0 { k[0] } else { k[1] };
    let ratio = base.min(1.0 + k * (std::f64::consts::FRAC_PI_2 / (n + 1.0)).sin());
    length_excess_with(n, lq, c, g, ratio, floor)
}

/// [`span_quadrature`] with a given rule, panel ratio and smallest panel.
pub fn length_excess_with(
    n: f64,
    lq: f64,
    c: f64,
    g: &GaussLegendre,
    ratio: f64,
    floor: f64,
) -> [f64; 4] {
    let np1 = n + 1.0;
    let q = lq.exp();
    let qn1 = (np1 * lq).exp();
    let omq = -lq.exp_m1();
    let f = |t: f64| {
        let delta = omq * t * t;
        let u = q + delta;
        // n = 1: u² − q² = δ (u + q), without transcendental functions
        let p = if n == 1.0 {
            delta * (u + q)
        } else {
            p_of(np1, q, qn1, u, delta)
        };
        let sp = p.sqrt();
        let big_s = (p + c * c).sqrt();
        let dt = 2.0 * omq * t; // du/dt
        let w = dt / (big_s + c);
        let inv_sp = 1.0 / sp;
        [
            w * sp,
            w * 0.5 * c * inv_sp / big_s,
            -w * sp / big_s,
            dt * inv_sp,
        ]
    };
    // geometric panels in t from the boundary-layer width sqrt(q / (1 − q)) up, or from
    // where P ~ c² (the integrand's near singularity at P = −c²) if that is lower
    let mut a = 0.0;
    let mut tau = if floor < 1.0 {
        (q / omq).sqrt().min(0.5 * pow_pos(c, 1.0 / np1)).max(floor)
    } else {
        1.0 // one panel
    };
    let mut total = [0.0; 4];
    let mut add = |v: [f64; 4]| {
        for (t, x) in total.iter_mut().zip(v) {
            *t += x;
        }
    };
    while tau < 1.0 {
        add(g.integrate_n(a, tau, f));
        a = tau;
        tau *= ratio;
    }
    add(g.integrate_n(a, 1.0, f));
    let d_lq = if qn1 > 0.0 {
        -np1 * qn1 * total[1]
    } else {
        0.0
    };
    [total[0], d_lq, total[2], total[3]]
}

/// Road-wheel geometry at sinkage s: φ_s (eq. 43), and the wheel integrals of eqs 40–42
/// written in σ = sin(φ/2), where z = r cos φ − r + s = s − 2rσ², cos φ = 1 − 2σ² and
/// dφ = 2 dσ / sqrt(1 − σ²): no trigonometric function per node.
#[derive(Debug, Clone, Copy)]
pub struct Wheel {
    pub r: f64,
    pub s: f64,
    pub phi_s: f64,
    /// sin(φ_s / 2)
    sigma_s: f64,
}

impl Wheel {
    /// Where the wheel integrals are defined: r, s > 0 finite, 0 < n ≤ 10, 0 ≤ φ ≤ φ_s;
    /// outside, they are NaN at once.
    #[inline]
    fn in_domain(&self, n: f64, phi: f64) -> bool {
        let finite_pos = |v: f64| v > 0.0 && v.is_finite();
        finite_pos(self.r)
            && finite_pos(self.s)
            && n > 0.0
            && n <= 10.0
            && phi >= 0.0
            && phi <= self.phi_s
    }

    pub fn new(r: f64, s: f64) -> Self {
        let (phi_s, sigma_s) = if s < r {
            let sig = (0.5 * s / r).sqrt();
            (2.0 * sig.asin(), sig)
        } else {
            (std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_1_SQRT_2)
        };
        Wheel {
            r,
            s,
            phi_s,
            sigma_s,
        }
    }

    /// sin φ_s = 2 σ_s sqrt(1 − σ_s²) (σ_s = sin(φ_s/2) ≤ 1/√2: no cancellation), without
    /// a sine.
    #[inline]
    pub fn sin_phi_s(&self) -> f64 {
        2.0 * self.sigma_s * (1.0 - self.sigma_s * self.sigma_s).sqrt()
    }

    /// z at σ = σ_s − d (d ≥ 0 the distance to the end of the contact), accurate for small d.
    #[inline]
    fn z_from_end(&self, d: f64) -> f64 {
        if self.s < self.r {
            2.0 * self.r * d * (2.0 * self.sigma_s - d)
        } else {
            let sq2 = std::f64::consts::SQRT_2;
            (self.s - self.r) + self.r * (2.0 * sq2 * d - 2.0 * d * d)
        }
    }

    /// The integrand in σ: z^n cos φ dφ/dσ.
    #[inline]
    fn integrand(&self, n: f64, sigma: f64, z: f64) -> f64 {
        let s2 = sigma * sigma;
        pow_pos(z, n) * (1.0 - 2.0 * s2) * 2.0 / (1.0 - s2).sqrt()
    }

    /// ∫_0^{φ_s} z^n cos φ dφ (eq. 42 / (b k r)).
    ///
    /// For s < r, with σ = σ_s x: z = s (1 − x²) and the integral is
    /// s^n σ_s ∫_0^1 (1 − x²)^n h(σ_s² x²) dx, h(u) = 2(1 − 2u)/sqrt(1 − u); h's power
    /// series against the moments M_j = ∫_0^1 (1 − x²)^n x^{2j} dx (a Beta-function
    /// recurrence) gives it exactly, without quadrature. For s ≥ r, tanh–sinh.
    pub fn k3(&self, n: f64) -> f64 {
        self.k3_d(n).0
    }

    /// ([`Wheel::k3`], ∂/∂s). The upper limit φ_s moves with s but z(φ_s) = 0, so
    /// ∂K3/∂s = n ∫_0^{φ_s} z^{n−1} cos φ dφ; from the series, with u = s/(2r):
    /// K3 = s^n u^{1/2} S(u) and ∂K3/∂s = n K3 / s + s^n (S / (2 u^{1/2}) + u^{1/2} S′) / (2r).
    pub fn k3_d(&self, n: f64) -> (f64, f64) {
        self.k3_d_acc(n, Accuracy::FULL)
    }

    /// [`Wheel::k3_d`] at an accuracy (the series' stopping point).
    pub fn k3_d_acc(&self, n: f64, acc: Accuracy) -> (f64, f64) {
        if !self.in_domain(n, self.phi_s) {
            return (f64::NAN, f64::NAN);
        }
        if n == 1.0 {
            return self.linear(self.phi_s);
        }
        if self.s >= self.r {
            let [k3, dk] = self.k3_with(n, tanh_sinh());
            return (k3, n * dk);
        }
        let u = self.sigma_s * self.sigma_s; // = s / (2r) < 1/2
                                             // M_0 = (√π / 2) Γ(n+1) / Γ(n+3/2)
        let mut m = BETA_M0.with(|c| {
            c.get(n, |n| {
                0.5 * std::f64::consts::PI.sqrt()
                    * (libm::lgamma(n + 1.0) - libm::lgamma(n + 1.5)).exp()
            })
        });
        let mut up = 1.0; // u^j
        let mut sum = H_COEFFS[0] * m;
        let mut dsum = 0.0; // u S'(u)
        for (j, &a_j) in H_COEFFS.iter().enumerate().skip(1) {
            let jf = j as f64;
            m *= (2.0 * jf - 1.0) / (2.0 * jf + 2.0 * n + 1.0);
            up *= u;
            let term = a_j * up * m;
            sum += term;
            dsum += jf * term;
            if term.abs() <= acc.0 * sum.abs() {
                break;
            }
        }
        let sn = pw(self.s, n);
        let k3 = sn * self.sigma_s * sum;
        let dk3 = n * k3 / self.s + sn * (0.5 * sum + dsum) / (self.sigma_s * 2.0 * self.r);
        (k3, dk3)
    }

    /// n = 1 in closed form: ∫_0^φ z cos φ dφ = r(φ/2 + sin 2φ / 4) + (s − r) sin φ, written
    /// r (4 (φ − sin φ) − (2φ − sin 2φ)) / 4 + s sin φ so that small angles lose nothing;
    /// ∂/∂s = sin φ.
    fn linear(&self, phi: f64) -> (f64, f64) {
        let sp = phi.sin();
        let k = 0.25 * self.r * (4.0 * x_minus_sin(phi) - x_minus_sin(2.0 * phi)) + self.s * sp;
        (k, sp)
    }

    /// [∫_0^{φ_s} z^n cos φ dφ, ∫_0^{φ_s} z^{n−1} cos φ dφ] with a given rule.
    pub fn k3_with(&self, n: f64, ts: &TanhSinh) -> [f64; 2] {
        ts.integrate_n(0.0, self.sigma_s, |sig, _, db| {
            let z = self.z_from_end(db);
            let v = self.integrand(n, sig, z);
            [v, v / z]
        })
    }

    /// ∫_0^{φ_c} z^n cos φ dφ (eq. 40 / (b k r)), given k3 = [`Wheel::k3`].
    pub fn k2(&self, n: f64, phi_c: f64, k3: f64) -> f64 {
        self.k2_d(n, phi_c, (k3, 0.0)).0
    }

    /// ([`Wheel::k2`], ∂/∂s at fixed φ_c) given ([`Wheel::k3`], ∂/∂s):
    /// ∂K2/∂s = n ∫_0^{φ_c} z^{n−1} cos φ dφ (∂K2/∂φ_c = z_c^n cos φ_c needs no integral).
    pub fn k2_d(&self, n: f64, phi_c: f64, k3: (f64, f64)) -> (f64, f64) {
        self.k2_d_acc(n, phi_c, k3, Accuracy::FULL)
    }

    /// [`Wheel::k2_d`] at an accuracy (the series' stopping point).
    pub fn k2_d_acc(&self, n: f64, phi_c: f64, k3: (f64, f64), acc: Accuracy) -> (f64, f64) {
        if !self.in_domain(n, phi_c) {
            return (f64::NAN, f64::NAN);
        }
        if n == 1.0 {
            return self.linear(phi_c);
        }
        if self.s < self.r {
            return self.k2_series(n, phi_c, k3, acc.0);
        }
        let [k2, dk2] = self.k2_with(n, phi_c, k3, gl12(), tanh_sinh());
        (k2, dk2)
    }

    /// [`Wheel::k2_d`] for s < r by power series, no transcendental function per term.
    ///
    /// With σ = σ_s x, a = σ_s² = s/(2r) < 1/2 and h(u) = 2(1 − 2u)/sqrt(1 − u):
    /// ∫_0^{φ_c} z^m cos φ dφ = s^m σ_s ∫_0^{x_c} (1 − x²)^m h(a x²) dx, x_c = sin(φ_c/2)/σ_s,
    /// for m = n (K2) and m = n − 1 (∂K2/∂s / n).
    /// * x_c² ≤ 1/2: the integrand is a power series in y = x² (radius 1, from (1 − y)^m):
    ///   (1 − y)^{n−1} (1 − a y)^{−1/2} = Σ g_j y^j by the recurrence its logarithmic
    ///   derivative gives, times 2(1 − 2ay), and times (1 − y) once more for m = n;
    ///   integrated term by term, Σ c_j x_c^{2j+1}/(2j+1).
    /// * x_c² > 1/2: K2 = K3 − ∫_{x_c}^1, and with w = 1 − x² the remainder is
    ///   ∫_0^{w_c} w^m Q(w) dw, Q(w) = (1 − 2a + 2aw)/(sqrt(1 − a + aw) sqrt(1 − w)) =
    ///   Σ q_j w^j (radius 1, positive terms), = Σ q_j w_c^{m+j+1}/(m+j+1).
    ///
    /// Either way the ratio of the series is at most 1/2: ≤ 60 terms to 1e-17.
    fn k2_series(&self, n: f64, phi_c: f64, k3: (f64, f64), tol: f64) -> (f64, f64) {
        let a = self.sigma_s * self.sigma_s;
        let sigma_c = (0.5 * phi_c).sin();
        let xc2 = (sigma_c / self.sigma_s).powi(2);
        let sn1 = pow_pos(self.s, n - 1.0); // s^{n−1}
        let scale = sn1 * self.sigma_s;
        if xc2 <= 0.5 {
            let m = n - 1.0;
            let xc = xc2.sqrt();
            // g_j of (1 − y)^m (1 − a y)^{−1/2}
            let (mut g_prev, mut g) = (0.0, 1.0);
            let mut e_prev = 0.0; // e_{j−1}, e_j = 2(g_j − 2a g_{j−1})
            let mut xp = xc; // x_c^{2j+1}
            let (mut i_n, mut i_m) = (0.0, 0.0);
            for j in 0..SERIES_TERMS {
                let jf = j as f64;
                let e = 2.0 * (g - 2.0 * a * g_prev);
                let d = e - e_prev; // coefficients of (1 − y) times the series
                let w = xp * RECIP[2 * j];
                let (tn, tm) = (d * w, e * w);
                i_n += tn;
                i_m += tm;
                if j > 2 && tn.abs() <= tol * i_n.abs() && tm.abs() <= tol * i_m.abs() {
                    break;
                }
                let g_next = (((1.0 + a) * jf - m + 0.5 * a) * g
                    + (m * a - 0.5 * a - a * (jf - 1.0)) * g_prev)
                    * RECIP[j];
                g_prev = g;
                g = g_next;
                e_prev = e;
                xp *= xc2;
            }
            (self.s * scale * i_n, n * scale * i_m)
        } else {
            // (1 − x_c² carries the rounding of σ_s, relatively ~1e-16/w_c: K2 near φ_s is
            // that ill-conditioned in φ_s − φ_c for any method, and φ_c ≤ 0.9 φ_s in practice)
            let wc = 1.0 - xc2;
            let beta = a / (1.0 - a);
            // p_j of (1 + βw)^{−1/2} (1 − w)^{−1/2} (1 − a)^{−1/2}; q_j = (1−2a) p_j + 2a p_{j−1}
            let (mut p_prev, mut p) = (0.0, 1.0 / (1.0 - a).sqrt());
            let mut wp = pow_pos(wc, n); // w_c^{n+j}
            let (mut r_n, mut r_m) = (0.0, 0.0);
            let mut inv = 1.0 / n; // 1/(n + j)
            for (j, &recip) in RECIP.iter().enumerate().take(SERIES_TERMS) {
                let jf = j as f64;
                let q = (1.0 - 2.0 * a) * p + 2.0 * a * p_prev;
                let inv_next = 1.0 / (n + jf + 1.0);
                let tm = q * wp * inv;
                let tn = q * wp * wc * inv_next;
                inv = inv_next;
                r_n += tn;
                r_m += tm;
                if tn <= tol * r_n && tm <= tol * r_m {
                    break;
                }
                let p_next = ((1.0 - beta) * (jf + 0.5) * p + beta * jf * p_prev) * recip;
                p_prev = p;
                p = p_next;
                wp *= wc;
            }
            (k3.0 - self.s * scale * r_n, k3.1 - n * scale * r_m)
        }
    }

    /// [`Wheel::k2_d`] with given rules.
    pub fn k2_with(
        &self,
        n: f64,
        phi_c: f64,
        k3: (f64, f64),
        g: &GaussLegendre,
        ts: &TanhSinh,
    ) -> [f64; 2] {
        let sigma_c = (0.5 * phi_c).sin();
        if phi_c <= 0.5 * self.phi_s {
            let [v, dv] = g.integrate_n(0.0, sigma_c, |sig| {
                let z = self.z_from_end(self.sigma_s - sig);
                let v = self.integrand(n, sig, z);
                [v, v / z]
            });
            [v, n * dv]
        } else {
            // n ∫_{φc}^{φs} z^{n−1} cos φ dφ = (cot φ_c z_c^n − ∫_{φc}^{φs} z^n / sin²φ dφ) / r
            // by parts (z′ = −r sin φ; the end term vanishes at φ_s), which keeps the
            // integrand as regular as z^n where z → 0
            let [rem, by_parts] = ts.integrate_n(sigma_c, self.sigma_s, |sig, _, db| {
                let s2 = sig * sig;
                let zn = pow_pos(self.z_from_end(db), n);
                let dphi = 2.0 / (1.0 - s2).sqrt();
                [
                    zn * (1.0 - 2.0 * s2) * dphi,
                    zn * dphi / (4.0 * s2 * (1.0 - s2)),
                ]
            });
            let zcn = pw(self.z_from_end(self.sigma_s - sigma_c), n);
            let drem = (zcn / phi_c.tan() - by_parts) / self.r;
            [k3.0 - rem, k3.1 - drem]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
                -1e-4, -0.01, -0.1, -0.106, -0.2, -0.224, -0.4, -0.431, -0.5, -1.0, -1.386, -3.0,
                -8.0, -20.0, -45.0, -100.0, -700.0,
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
                    -1e-4, -0.01, -0.1, -0.106, -0.2, -0.224, -0.4, -0.431, -0.5, -1.0, -1.386,
                    -1.4, -3.0, -8.0, -20.0, -45.0, -100.0, -700.0,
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
                    let fd_lq =
                        (length_excess(n, lq + h, c) - length_excess(n, lq - h, c)) / (2.0 * h);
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
}
