//! The track between two road wheels (docs/model.md §3, §5): the improper shape integrals of
//! portion 1 and the wheel integrals of portion 2.
//!
//! Everything is written in the ratio q = z_m / z_c ∈ [0, 1), passed as `lq = ln q`
//! (`-inf` for q = 0, the lift-off regime of n < 1), so that z_m ≪ z_c loses no accuracy.

mod wheel;

pub use wheel::Wheel;
#[cfg(test)]
mod tests;

use crate::numerics::{exprel, pow_pos};
use crate::quadrature::{gl10, gl12, gl16, gl4, gl5, gl6, gl8, GaussLegendre};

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
pub(crate) fn d_ratio(np1: f64, y: f64) -> f64 {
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
    if !in_domain(n, lq, c) {
        return f64::NAN;
    }
    // (the value of [`length_excess_d`] to the bit, without its derivatives' integrands)
    if let Some([e, _]) = length_excess_on_surface(n, lq, c, Accuracy::FULL) {
        return e;
    }
    // (the first entry of [`length_excess_with`] by the same operations on the same nodes,
    // in the same order: equal to the bit)
    excess_panels(
        n,
        lq,
        c,
        span_rule(n, lq, c, Accuracy::FULL),
        |_, sp, _, w| [w * sp],
    )[0]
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
    let (g, ratio, floor) = span_rule(n, lq, c, acc);
    length_excess_with(n, lq, c, g, ratio, floor)
}

/// A length-excess quadrature: its Gauss–Legendre rule, the ratio of its geometric panels
/// and the smallest panel (≥ 1: one panel).
type Panels<'g> = (&'g GaussLegendre, f64, f64);

/// The rule, panel ratio and smallest panel of [`span_quadrature`] at (n, ln q, c).
fn span_rule(n: f64, lq: f64, c: f64, acc: Accuracy) -> Panels<'static> {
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
                return (g, 2.0, 1.0);
            }
        }
        if lq >= Q_SHARED_NODES.ln() && c >= 2.0 {
            return (pick(gl16(), gl8(), gl6()), 2.0, 1.0);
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
        return (pick(gl10(), gl6(), gl5()), base, floor);
    }
    let (k, g) = if n <= 4.0 {
        ([0.8, 1.5], pick(gl10(), gl6(), gl5()))
    } else {
        ([1.5, 3.0], pick(gl16(), gl8(), gl6()))
    };
    let k = if c < 2.0 { k[0] } else { k[1] };
    let ratio = base.min(1.0 + k * (std::f64::consts::FRAC_PI_2 / (n + 1.0)).sin());
    (g, ratio, floor)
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
    let qn1 = (np1 * lq).exp();
    let total = excess_panels(n, lq, c, (g, ratio, floor), |dt, sp, big_s, w| {
        let inv_sp = 1.0 / sp;
        [
            w * sp,
            w * 0.5 * c * inv_sp / big_s,
            -w * sp / big_s,
            dt * inv_sp,
        ]
    });
    let d_lq = if qn1 > 0.0 {
        -np1 * qn1 * total[1]
    } else {
        0.0
    };
    [total[0], d_lq, total[2], total[3]]
}

/// The panels of [`length_excess_with`] in t (u = q + (1 − q) t²) with the integrands
/// `out(du/dt, sqrt(P), sqrt(P + c²), (du/dt) / (sqrt(P + c²) + c))` at each node.
fn excess_panels<const N: usize>(
    n: f64,
    lq: f64,
    c: f64,
    (g, ratio, floor): Panels,
    out: impl Fn(f64, f64, f64, f64) -> [f64; N],
) -> [f64; N] {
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
        out(dt, sp, big_s, w)
    };
    // geometric panels in t from the boundary-layer width sqrt(q / (1 − q)) up, or from
    // where P ~ c² (the integrand's near singularity at P = −c²) if that is lower
    let mut a = 0.0;
    let mut tau = if floor < 1.0 {
        (q / omq).sqrt().min(0.5 * pow_pos(c, 1.0 / np1)).max(floor)
    } else {
        1.0 // one panel
    };
    let mut total = [0.0; N];
    let mut add = |v: [f64; N]| {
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
    total
}
