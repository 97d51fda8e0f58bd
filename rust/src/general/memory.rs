//! The terrain's memory (docs/model.md §15): unloading and reloading on a straight line,
//! `p = p_u − k_u (z_u − z)`, `k_u = k_0 + A_u z_u`, back to the virgin curve `k z^n`
//! above the largest sinkage z_u an element has seen; z_u the running maximum of the
//! sinkage from the front of the contact.
//!
//! Within a span z_u is one constant (the deepest point ahead: the track between wheels is
//! convex, its maxima are on the wheels), so the span's pressure is a fixed function of z
//! and its first integral holds: `H z'²/2 = Φ(z) + E`, Φ = ∫ p dz. On the line Φ is
//! quadratic and the track a cosh (a valley) or sinh (leaving the soil where it has
//! rebounded); above z_u it is the virgin curve's power-law first integral with a shifted
//! constant; above the rebounded surface (p = 0) straight.

// the negated comparisons are NaN-aware on purpose: a NaN input fails them
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::newton::{halved_step, outside_at_stop, Reached};
use super::*;
use crate::error::{Error, Result};
use crate::numerics::{cosh_fast, sinh_fast, x_minus_sin};
use crate::params::{Terrain, TrackSystem};
use crate::section::Wheel;

/// Which end of the track meets the terrain first: the direction of travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Front {
    /// The sprocket end leads (terrain elements meet the road wheel at x = 0 first).
    Sprocket,
    /// The idler (tensioning-wheel) end leads.
    Idler,
}

impl Front {
    /// From the public word: "sprocket-first" / "idler-first".
    pub fn parse(word: &str) -> Result<Self> {
        match word {
            "sprocket-first" => Ok(Front::Sprocket),
            "idler-first" => Ok(Front::Idler),
            other => Err(Error::invalid(
                "travel",
                other,
                "\"sprocket-first\" or \"idler-first\" (which end of the track meets the \
                 terrain first)",
            )),
        }
    }

    pub fn word(self) -> &'static str {
        match self {
            Front::Sprocket => "sprocket-first",
            Front::Idler => "idler-first",
        }
    }
}

/// The terrain's memory for one solve: its unloading parameters, the travel direction and
/// what an earlier pass left.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Memory {
    /// k_0, kN/m³, and A_u, kN/m⁴: the unloading line's slope k_u = k_0 + A_u z_u.
    pub k0: f64,
    pub au: f64,
    pub front: Front,
    /// The largest sinkage the terrain has seen before this vehicle (an earlier pass's), m;
    /// 0 for virgin terrain.
    pub prior: f64,
    /// The share of the memory the solve is at (a continuation from the static solution:
    /// every z_u scaled by it); 1 for the model itself.
    pub scale: f64,
}

impl Memory {
    /// Checked parameters; the error names the parameter, its value and the valid range.
    pub fn new(k0: f64, au: f64, front: Front, prior: f64) -> Result<Self> {
        if !(k0.is_finite() && k0 >= 0.0) {
            return Err(Error::invalid("k0", k0, "a finite number >= 0 kN/m^3"));
        }
        if !(au.is_finite() && au >= 0.0) {
            return Err(Error::invalid("Au", au, "a finite number >= 0 kN/m^4"));
        }
        if k0 + au <= 0.0 {
            return Err(Error::invalid(
                "k0",
                k0,
                "k0 > 0 or Au > 0 (the unloading line's slope k0 + Au z_u must be positive)",
            ));
        }
        if !(prior.is_finite() && prior >= 0.0) {
            return Err(Error::invalid(
                "prior_sinkage",
                prior,
                "a finite number >= 0 m (the largest sinkage an earlier pass left)",
            ));
        }
        Ok(Memory {
            k0,
            au,
            front,
            prior,
            scale: 1.0,
        })
    }
}

/// The pressure–sinkage law of terrain elements whose largest sinkage so far is z_u:
/// the virgin curve k z^n at and above z_u, the unloading line below it down to the
/// rebounded surface z_b = z_u − p_u/k_u, nothing above that. The line is never softer than
/// the virgin curve's secant to the origin (k_u ≥ k z_u^(n−1)): an element does not rebound
/// above the original surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Law {
    pub k: f64,
    pub n: f64,
    /// z_u, m (0: virgin terrain, the static law).
    pub zu: f64,
    /// p_u = k z_u^n, kN/m².
    pub pu: f64,
    /// k_u, kN/m³.
    pub ku: f64,
    /// z_b, m: where the unloading line reaches zero pressure.
    pub zb: f64,
}

impl Law {
    /// The static law: every element on its virgin curve.
    pub fn virgin(k: f64, n: f64) -> Law {
        Law {
            k,
            n,
            zu: 0.0,
            pu: 0.0,
            ku: f64::INFINITY,
            zb: 0.0,
        }
    }

    /// The law after a largest sinkage z_u (the static one for z_u ≤ 0).
    pub fn of(k: f64, n: f64, zu: f64, m: &Memory) -> Law {
        if !(zu > 0.0) {
            return Law::virgin(k, n);
        }
        let pu = k * pw(zu, n);
        let ku = (m.k0 + m.au * zu).max(pu / zu);
        Law {
            k,
            n,
            zu,
            pu,
            ku,
            zb: (zu - pu / ku).max(0.0),
        }
    }

    #[inline]
    pub fn is_virgin(&self) -> bool {
        !(self.zu > 0.0)
    }

    /// The pressure at sinkage z, kN/m².
    #[inline]
    pub fn p(&self, z: f64) -> f64 {
        if z >= self.zu {
            if z > 0.0 {
                self.k * pw(z, self.n)
            } else {
                0.0
            }
        } else if z > self.zb {
            (self.pu - self.ku * (self.zu - z)).max(0.0)
        } else {
            0.0
        }
    }

    /// Φ(z) = ∫ p dz from the rebounded surface, kN/m.
    #[inline]
    pub fn phi(&self, z: f64) -> f64 {
        if z <= self.zb {
            0.0
        } else if z <= self.zu {
            0.5 * self.ku * (z - self.zb) * (z - self.zb)
        } else {
            let np1 = self.n + 1.0;
            self.phi_u() + self.k * (pw(z, np1) - pw(self.zu, np1)) / np1
        }
    }

    /// Φ at z_u: the elastic energy the line returns, p_u² / (2 k_u).
    #[inline]
    fn phi_u(&self) -> f64 {
        if self.is_virgin() {
            0.0
        } else {
            0.5 * self.pu * self.pu / self.ku
        }
    }

    /// The lowest point of a valley of energy E < 0: where Φ = −E.
    pub fn min_of(&self, e: f64) -> f64 {
        let np1 = self.n + 1.0;
        if -e <= self.phi_u() {
            self.zb + (-2.0 * e / self.ku).sqrt()
        } else {
            (pw(self.zu, np1) + np1 * (-e - self.phi_u()) / self.k).powf(1.0 / np1)
        }
    }

    /// The virgin part's constant C of `z'² = (2k/((n+1)H)) (z^(n+1) − C)` at energy E.
    #[inline]
    pub(super) fn c_virgin(&self, e: f64) -> f64 {
        let np1 = self.n + 1.0;
        pw(self.zu, np1) - np1 * (self.phi_u() + e) / self.k
    }

    /// The compaction work per unit area an element absorbs going from this law's state
    /// to `next`'s along its history (virgin loading from z_u to next's z_u, less the
    /// elastic energy returned), kN/m: ∮ p dz from z_b back to next's z_b.
    pub fn work_to(&self, next: &Law) -> f64 {
        let np1 = self.n + 1.0;
        let virgin = |z: f64| self.k * pw(z.max(0.0), np1) / np1;
        (virgin(next.zu) - virgin(self.zu)).max(0.0) + self.phi_u() - next.phi_u()
    }
}

/// GL16 on [a, b] in panels no wider than `width(u)` at their start.
fn panels<const N: usize>(
    a: f64,
    b: f64,
    width: impl Fn(f64) -> f64,
    f: impl Fn(f64) -> [f64; N],
) -> [f64; N] {
    let g = gl16();
    let mut acc = [0.0; N];
    let mut u = a;
    while u < b {
        let next = (u + width(u)).min(b);
        let v = g.integrate_n(u, next, &f);
        for (s, vi) in acc.iter_mut().zip(v) {
            *s += vi;
        }
        u = next;
    }
    acc
}

/// The deepest valley's ω a start is fitted with under a law with memory, where −700 is
/// not deep enough: E = −e^ω (…) is read through its logarithm ([`branch`]), so a valley on
/// a stiff rebounded rut may lie e^{−1000} of its depth above its lowest point across its
/// gap.
const DEEPEST_OMEGA: f64 = -1e4;

/// Up to this slope the line part's length excess is taken by its series (the terms fall
/// by ~w² each: ~25 to 1e-17 at 0.5), beyond it by Gauss–Legendre panels.
const SERIES_SLOPE: f64 = 0.5;

/// The series' terms at most: a guard (at the slope 1/2 the sum settles in ~25).
const SERIES_MAX_TERMS: usize = 200;

/// Below this a, a sinh u and a cosh u are taken through ln a ([`scaled_hyp`]): a valley on
/// a stiff unloading line may lie e^{−1000} of its depth above its lowest point across most
/// of its gap, where a underflows and cosh u overflows.
const TINY: f64 = 1e-130;

/// ln a where a is below [`TINY`] (None otherwise): `ln_a` if given, else ln a.
#[inline]
pub(super) fn ln_if_tiny(a: f64, ln_a: Option<f64>) -> Option<f64> {
    (!(a >= TINY)).then(|| ln_a.unwrap_or_else(|| a.ln()))
}

/// a sinh u (`hyp`) or a cosh u, and its companion a cosh u (a sinh u); where a is tiny,
/// from `la` = ln a as (e^{la + u} ∓ e^{la − u})/2, neither factor formed (`a` may be 0).
#[inline]
pub(super) fn scaled_hyp(a: f64, la: Option<f64>, hyp: bool, u: f64) -> (f64, f64) {
    let (s, c) = match la {
        None => (a * u.sinh(), a * u.cosh()),
        Some(la) => {
            let (p, q) = (0.5 * (la + u).exp(), 0.5 * (la - u).exp());
            (p - q, p + q)
        }
    };
    if hyp {
        (s, c)
    } else {
        (c, s)
    }
}

/// acosh(e^{lx}) (0 for lx ≤ 0) and asinh(e^{lx}), through ln 2 + lx where e^{lx} is so
/// large that the next term, e^{−2 lx}/4, is below round-off (and e^{lx} may overflow).
#[inline]
pub(super) fn acosh_exp(lx: f64) -> f64 {
    if lx > 20.0 {
        std::f64::consts::LN_2 + lx
    } else {
        lx.exp().max(1.0).acosh()
    }
}

#[inline]
pub(super) fn asinh_exp(lx: f64) -> f64 {
    if lx > 20.0 {
        std::f64::consts::LN_2 + lx
    } else {
        lx.exp().asinh()
    }
}

/// ∫ (sqrt(1 + w²) − 1) du = Σ_{k≥1} (1/2 choose k) J_k, J_k = ∫ w^{2k} du, at u for
/// w = a sinh u (`hyp`) or a cosh u, |w| < 1 (`la`: [`scaled_hyp`]), from u = 0 (the cosh
/// form: from its lowest point) — written through w and its companion c = a cosh u
/// (a sinh u), so that nothing overflows where a is tiny and u large: d(w^{2k−1} c)/du =
/// (2k − 1) w^{2k−2} c² + w^{2k} with c² = w² ± a² gives J_k = (w^{2k−1} c ∓ (2k − 1) a²
/// J_{k−1}) / (2k), J_0 = u (both J_k vanish at u = 0). Summed until a term is below 1e-17
/// of the sum.
#[inline]
fn series_excess(a: f64, la: Option<f64>, hyp: bool, u: f64) -> f64 {
    let (w, c) = scaled_hyp(a, la, hyp, u);
    let sign = if hyp { -1.0 } else { 1.0 };
    let (a2, w2) = (a * a, w * w);
    let (mut j, mut wp, mut b) = (u, w, 0.5);
    let mut sum = 0.0;
    for k in 1..=SERIES_MAX_TERMS {
        let kf = k as f64;
        j = (wp * c + sign * (2.0 * kf - 1.0) * a2 * j) / (2.0 * kf);
        let term = b * j;
        sum += term;
        if k > 1 && term.abs() <= 1e-17 * sum.abs() {
            break;
        }
        wp *= w2;
        // (1/2 choose k + 1) = (1/2 choose k) (1/2 − k) / (k + 1)
        b *= (0.5 - kf) / (kf + 1.0);
    }
    sum
}

/// The energies |E| below which a span carries ln(−E) too (a deep valley's E, read from
/// its ω, may underflow while its logarithm is exact).
pub(super) const E_TINY: f64 = 1e-280;

/// One monotone branch of a span under `law` (not virgin) at tension h and energy e
/// (`H z'²/2 = Φ(z) + E`), with `ln_neg_e` = ln(−E) where E is a tiny negative ([`E_TINY`];
/// NaN otherwise), from z1 up to z2 ≥ z1; `from_min`: z1 is the lowest point of a valley.
/// Returns (horizontal extent, length excess, extent above the rebounded surface).
pub(super) fn branch(
    law: &Law,
    h: f64,
    (e, ln_neg_e): (f64, f64),
    z1: f64,
    z2: f64,
    from_min: bool,
) -> Option<(f64, f64, f64)> {
    if !(z2 >= z1) || law.is_virgin() {
        return None;
    }
    let (mut dx, mut exc, mut air) = (0.0, 0.0, 0.0);
    // straight above the rebounded surface, slope sqrt(2E/H)
    if z1 < law.zb {
        if !(e > 0.0) {
            return None;
        }
        let sig2 = 2.0 * e / h;
        let d = (z2.min(law.zb) - z1) / sig2.sqrt();
        dx += d;
        air += d;
        exc += d * sig2 / ((1.0 + sig2).sqrt() + 1.0);
    }
    // on the line: H z'² = k_u ((z − z_b)² + 2E/k_u)
    let (l1, l2) = (z1.max(law.zb), z2.min(law.zu));
    if l2 > l1 {
        let om = (law.ku / h).sqrt();
        let (s1, s2) = (l1 - law.zb, l2 - law.zb);
        // u: s = m cosh u (E < 0, m = sqrt(−2E/k_u) = e^{lm}) or q sinh u (E > 0);
        // x = u / ω along the branch; wa = ω m or ω q, la its logarithm where it is tiny
        let (u1, u2, wa, la, hyp) = if e < 0.0 || ln_neg_e > f64::NEG_INFINITY {
            let m = (-2.0 * e / law.ku).sqrt();
            if s1 * s1 - m * m < -1e-10 * s1 * s1 && !from_min {
                return None;
            }
            if m > 1e-200 {
                let u = |s: f64| (s / m).max(1.0).acosh();
                let u1 = if from_min { 0.0 } else { u(s1) };
                (u1, u(s2), om * m, ln_if_tiny(om * m, None), true)
            } else {
                // (m, s/m and cosh u out of range: through ln m)
                let ln_neg_e = if ln_neg_e.is_nan() {
                    (-e).ln()
                } else {
                    ln_neg_e
                };
                let lm = 0.5 * (std::f64::consts::LN_2 + ln_neg_e - law.ku.ln());
                let u = |s: f64| acosh_exp(s.ln() - lm);
                let u1 = if from_min { 0.0 } else { u(s1) };
                (u1, u(s2), om * m, Some(om.ln() + lm), true)
            }
        } else if e > 0.0 {
            let q = (2.0 * e / law.ku).sqrt();
            (
                (s1 / q).asinh(),
                (s2 / q).asinh(),
                om * q,
                ln_if_tiny(om * q, None),
                false,
            )
        } else {
            return None;
        };
        let d = (u2 - u1) / om;
        dx += d;
        // the excess ∫ (sqrt(1 + z'²) − 1) dx = (1/ω) ∫ w² / (sqrt(1 + w²) + 1) du,
        // w = z' = ω amp sinh u (cosh u); the integrand's nearest singularity (w = ±i) lies
        // ~asinh(1/(ω amp)) off u = 0 for E < 0, π/2 off the real axis otherwise
        // where the slope is below SERIES_SLOPE (a valley's part but near steep junctions)
        // the integrand's series in w² integrates term by term in closed form
        let u_small = match (hyp, la) {
            (true, None) => (SERIES_SLOPE / wa).asinh(),
            (true, Some(la)) => asinh_exp(SERIES_SLOPE.ln() - la),
            (false, Some(la)) => acosh_exp(SERIES_SLOPE.ln() - la),
            (false, None) if wa < SERIES_SLOPE => (SERIES_SLOPE / wa).acosh(),
            _ => f64::NEG_INFINITY,
        };
        let ub = u2.min(u_small);
        if ub > u1 {
            exc += (series_excess(wa, la, hyp, ub) - series_excess(wa, la, hyp, u1)) / om;
        }
        let d0 = match (hyp, la) {
            (true, None) => (1.0 / wa).asinh(),
            (true, Some(la)) => asinh_exp(-la),
            _ => 1.5,
        };
        let [v] = panels(
            u1.max(u_small),
            u2,
            |u| (u * u + d0 * d0).sqrt().clamp(1e-3, 1.5),
            |u| {
                let w = match la {
                    Some(_) => scaled_hyp(wa, la, hyp, u).0,
                    None => wa * if hyp { sinh_fast(u) } else { cosh_fast(u) },
                };
                let w2 = w * w;
                [w2 / ((1.0 + w2).sqrt() + 1.0)]
            },
        );
        exc += v / om;
    }
    // the virgin curve above z_u
    if z2 > law.zu {
        let (k, n) = (law.k, law.n);
        let a = ((n + 1.0) * h / (2.0 * k)).sqrt();
        let c = law.c_virgin(e);
        let (g, ex) = if from_min && z1 > law.zu {
            valley_half(n, c, a, z2)?
        } else {
            monotone_integrals(n, c, a, z1.max(law.zu), z2)?
        };
        dx += a * g;
        exc += ex;
    }
    Some((dx, exc, air))
}

/// ∫ q cos φ dφ and ∫ q sin φ cos φ dφ over [a, b] for the rim's pressure on an unloading
/// line, q = c (d − 2r sin²(φ/2)) = c (d − r + r cos φ) (c = k_u/k, d the wheel's depth below
/// the rebounded surface; q ≥ 0 on [a, b]), in closed form:
/// c [(d − r) sin φ + r (φ/2 + sin 2φ/4)] and c [(d − r) sin²φ/2 − r cos³φ/3], each difference
/// written through products of sines of (b − a)/2 and (b + a)/2 (no cancellation where the
/// interval is short or near φ = 0).
fn line_wrap(c: f64, d: f64, r: f64, a: f64, b: f64) -> [f64; 2] {
    let (sh, ch) = (0.5 * (b + a)).sin_cos();
    let (sd, cd) = (0.5 * (b - a)).sin_cos();
    let (ca, cb) = (a.cos(), b.cos());
    let e = d - r;
    // Δ sin φ, Δ(φ/2 + sin 2φ/4) = Δφ/2 + cos(a + b) sin(b − a)/2, Δ sin²φ = sin(a + b) sin(b − a),
    // Δ cos³φ = Δ cos φ (cos² b + cos b cos a + cos² a), Δ cos φ = −2 sin((a + b)/2) sin((b − a)/2)
    let d_sin = 2.0 * ch * sd;
    let (s_sum, c_sum) = (2.0 * sh * ch, (ch - sh) * (ch + sh));
    let s_diff = 2.0 * sd * cd;
    let d_half = 0.5 * (b - a) + 0.5 * c_sum * s_diff;
    let d_sin2 = s_sum * s_diff;
    let d_cos3 = -2.0 * sh * sd * (cb * cb + cb * ca + ca * ca);
    [
        c * (e * d_sin + r * d_half),
        c * (0.5 * e * d_sin2 - r * d_cos3 / 3.0),
    ]
}

/// The laws of one evaluation: per span, and per wheel its sides (toward the sprocket,
/// toward the idler).
#[derive(Debug, Clone)]
pub(super) struct Laws {
    pub spans: Vec<Law>,
    pub wheels: Vec<(Law, Law)>,
}

impl GeneralProblem<'_> {
    /// The largest sinkage on each wheel's wrap at the unknowns y (from its junction
    /// angles: the lowest point where the wrap holds it, else the junction nearer to it).
    fn wrap_maxima(&self, y: &DVector<f64>, sink: &[f64]) -> Vec<f64> {
        let nw = self.wheels();
        (0..nw)
            .map(|i| {
                let before = (i > 0).then(|| y[4 * (i - 1) + 2]);
                let after = (i < nw - 1).then(|| y[4 * i + 1]);
                self.wrap_max(sink[i], before, after)
            })
            .collect()
    }

    /// The largest sinkage on a wheel's wrap at sinkage s, from the angle φR of the span
    /// before it and φL of the span after it (none at an end wheel's outer side).
    fn wrap_max(&self, s: f64, before: Option<f64>, after: Option<f64>) -> f64 {
        let r = self.track.road_wheel_radius;
        let lo = before.map_or(f64::NEG_INFINITY, |phi| -phi);
        let hi = after.unwrap_or(f64::INFINITY);
        if lo <= 0.0 && hi >= 0.0 {
            s
        } else {
            s - 2.0 * r * (0.5 * lo.abs().min(hi.abs())).sin().powi(2)
        }
    }

    /// Every element's law at the unknowns y: z_u the running maximum of the wraps'
    /// largest sinkages from the front, starting from the prior pass's.
    pub(super) fn laws(&self, y: &DVector<f64>, sink: &[f64], m: &Memory) -> Laws {
        let nw = self.wheels();
        let (k, n) = (self.terrain.k, self.terrain.n);
        let wmax = self.wrap_maxima(y, sink);
        let law = |z: f64| Law::of(k, n, m.scale * z, m);
        // each wheel's law before and after it (in the travel's order), each distinct
        // running maximum's law made once: the law after a wheel is the one before the next
        let mut zu = m.prior;
        let mut current = law(zu);
        let (mut before, mut after) = (vec![current; nw], vec![current; nw]);
        let order: Vec<usize> = match m.front {
            Front::Sprocket => (0..nw).collect(),
            Front::Idler => (0..nw).rev().collect(),
        };
        for i in order {
            before[i] = current;
            if wmax[i] > zu {
                zu = wmax[i];
                current = law(zu);
            }
            after[i] = current;
        }
        match m.front {
            Front::Sprocket => Laws {
                spans: after[..nw - 1].to_vec(),
                wheels: (0..nw).map(|i| (before[i], after[i])).collect(),
            },
            Front::Idler => Laws {
                spans: after[1..].to_vec(),
                wheels: (0..nw).map(|i| (after[i], before[i])).collect(),
            },
        }
    }

    /// Span j under a law with memory: as [`GeneralProblem::span_element`], the energy E
    /// read from ω (a valley: E = −e^ω sqrt(Φ_L Φ_R)) or from one end's tangency.
    pub(super) fn memory_span(
        &self,
        j: usize,
        y: &DVector<f64>,
        sink: &[f64],
        mode: SpanMode,
        law: Law,
    ) -> Option<(Span, [f64; 3])> {
        let r = self.track.road_wheel_radius;
        let xs = &self.layout.stations;
        let h = y[4 * j].exp();
        let (phi_l, phi_r, omega) = (y[4 * j + 1], y[4 * j + 2], y[4 * j + 3]);
        let lim = 0.49 * std::f64::consts::PI;
        if phi_l.abs() > lim || phi_r.abs() > lim || mode == SpanMode::Surface {
            return None;
        }
        let ((sl, cl), (sr, cr)) = (phi_l.sin_cos(), phi_r.sin_cos());
        let z_l = sink[j] - r * sl * sl / (1.0 + cl);
        let z_r = sink[j + 1] - r * sr * sr / (1.0 + cr);
        if z_l.is_nan() || z_r.is_nan() {
            return None;
        }
        let gap = xs[j + 1] - xs[j];
        let (tl, tr) = (sl / cl, sr / cr);
        let (pl, pr) = (law.phi(z_l), law.phi(z_r));
        // Φ + E = H t²/2 at each end, relative to a scale that stays positive
        let tangency = |t: f64, p: f64, e: f64| {
            let k2 = 0.5 * h * t * t;
            (p + e - k2) / (p + e.abs() + k2).max(1e-300)
        };
        // (ln(−E) where E is a tiny negative, [`E_TINY`]: a valley's E read from ω may
        // underflow, its logarithm not)
        let ln_neg = |e: f64| {
            if e < 0.0 && e > -E_TINY {
                (-e).ln()
            } else {
                f64::NAN
            }
        };
        let (e, ln_neg_e, f_a, f_b) = match mode {
            SpanMode::Left => {
                let e = 0.5 * h * tl * tl - pl;
                (e, ln_neg(e), tangency(tr, pr, e), omega)
            }
            SpanMode::Right => {
                let e = 0.5 * h * tr * tr - pr;
                (e, ln_neg(e), tangency(tl, pl, e), omega)
            }
            _ => {
                if !(pl > 0.0 && pr > 0.0) {
                    return None;
                }
                let e = -omega.exp() * (pl * pr).sqrt();
                let ln_neg_e = if e > -E_TINY {
                    omega + 0.5 * (pl * pr).ln()
                } else {
                    f64::NAN
                };
                (e, ln_neg_e, tangency(tl, pl, e), tangency(tr, pr, e))
            }
        };
        let energy = (e, ln_neg_e);
        let (regime, extent, excess, air) = if phi_l >= 0.0 && phi_r >= 0.0 {
            if !(e < 0.0 || ln_neg_e > f64::NEG_INFINITY) {
                return None;
            }
            let zm = law.min_of(e);
            if !(zm <= z_l.min(z_r)) {
                return None;
            }
            let (dl, el, _) = branch(&law, h, energy, zm, z_l, true)?;
            let (dr, er, _) = branch(&law, h, energy, zm, z_r, true)?;
            (Regime::Valley, dl + dr, el + er, 0.0)
        } else if phi_l < 0.0 && phi_r < 0.0 {
            return None;
        } else {
            let (lo, hi) = if phi_l < 0.0 { (z_l, z_r) } else { (z_r, z_l) };
            let (d, ex, air) = branch(&law, h, energy, lo, hi, false)?;
            let regime = if z_l > law.zb && z_r > law.zb {
                Regime::Monotone
            } else if z_l > law.zb {
                Regime::Leaves
            } else if z_r > law.zb {
                Regime::Rejoins
            } else {
                Regime::OffGround
            };
            (regime, d, ex, air)
        };
        let x_l = xs[j] + r * sl;
        let x_r = xs[j + 1] - r * sr;
        let f_ext = (extent - (x_r - x_l)) / gap;
        let np1 = law.n + 1.0;
        let span = Span {
            regime,
            h,
            phi_l,
            phi_r,
            c: -np1 * e / law.k,
            z_l,
            z_r,
            flat: 0.0,
            extent,
            air,
            excess,
            x_l,
            x_r,
            tan_l: tl,
            tan_r: tr,
            ln_t_l: y[4 * j] - cl.ln(),
            ln_t_r: y[4 * j] - cr.ln(),
            arc_growth: r * (x_minus_sin(phi_l) + x_minus_sin(phi_r)),
            energy: e,
            ln_neg_energy: ln_neg_e,
            law,
        };
        Some((span, [f_a, f_b, f_ext]))
    }

    /// Wheel i's wrap under its two sides' laws (toward the sprocket, toward the idler):
    /// the pressure's force and moment integrals as [`GeneralProblem::wheel_element`]; an
    /// end wheel's outer side down to where its law's pressure ends.
    pub(super) fn memory_wheel(
        &self,
        i: usize,
        s: f64,
        spans: &[(Span, [f64; 3])],
        (neg, pos): (Law, Law),
    ) -> Option<WheelPart> {
        if neg.is_virgin() && pos.is_virgin() {
            return self.wheel_element(i, s, spans);
        }
        let (k, n) = (self.terrain.k, self.terrain.n);
        let r = self.track.road_wheel_radius;
        let nw = self.wheels();
        let half_pi = std::f64::consts::FRAC_PI_2;
        // the angle at which the rim is at sinkage z (0 where s ≤ z, π/2 at most)
        let angle_at = |z: f64| {
            let q = (s - z) / (2.0 * r);
            if q <= 0.0 {
                0.0
            } else if q >= 0.5 {
                half_pi
            } else {
                2.0 * q.sqrt().asin()
            }
        };
        // an end wheel's outer side reaches down to where its law's pressure ends (none
        // where the wheel is above that: the wrap then ends at the inner junction)
        let (lo, hi) = match i {
            0 => {
                let hi = spans[0].0.phi_l;
                ((-angle_at(neg.zb)).min(hi), hi)
            }
            _ if i == nw - 1 => {
                let lo = -spans[nw - 2].0.phi_r;
                (lo, angle_at(pos.zb).max(lo))
            }
            _ => (-spans[i - 1].0.phi_r, spans[i].0.phi_l),
        };
        if hi <= lo && i > 0 && i < nw - 1 {
            return None;
        }
        let z_at = |phi: f64| s - 2.0 * r * (0.5 * phi).sin().powi(2);
        let wrap_max = self.wrap_max(s, Some(-lo), Some(hi));
        let wh = if s > 0.0 {
            Some(Wheel::new(r, s))
        } else {
            None
        };
        let k3 = wh.map(|w| w.k3(n));
        // ∫ p/k cos φ dφ and ∫ p/k sin φ cos φ dφ over |φ| in [a, b] on one side
        let side = |law: &Law, a: f64, b: f64| -> Option<(f64, f64)> {
            if !(b > a) {
                return Some((0.0, 0.0));
            }
            let (mut f, mut m) = (0.0, 0.0);
            // virgin where z ≥ z_u
            let pu = if law.is_virgin() {
                wh.map_or(0.0, |w| w.phi_s)
            } else {
                angle_at(law.zu)
            };
            let (va, vb) = (a, b.min(pu));
            if vb > va {
                let (w, k3) = (wh?, k3?);
                // (to the rim's end of contact the whole integral, K3: the partial one's
                // series is not defined at its end point)
                let k2 = |phi: f64| {
                    if phi >= w.phi_s {
                        k3
                    } else {
                        w.k2(n, phi, k3)
                    }
                };
                let mom = |phi: f64| wrap_moment(r, s, z_at(phi), n);
                f += k2(vb) - k2(va);
                m += mom(vb) - mom(va);
            }
            // the line between z_u and the rebounded surface
            if !law.is_virgin() {
                let (la, lb) = (a.max(pu), b.min(angle_at(law.zb)));
                if lb > la {
                    let [lf, lm] = line_wrap(law.ku / k, s - law.zb, r, la, lb);
                    f += lf;
                    m += lm;
                }
            }
            if f.is_finite() && m.is_finite() {
                Some((f, m))
            } else {
                None
            }
        };
        // the side toward the sprocket, φ in [lo, min(hi, 0)]: the moment's sin φ < 0
        let (fn_, mn) = side(&neg, (-hi).max(0.0), (-lo).max(0.0))?;
        let (fp, mp) = side(&pos, lo.max(0.0), hi.max(0.0))?;
        let outer = match i {
            0 => -lo,
            _ if i == nw - 1 => hi,
            _ => 0.0,
        };
        Some(WheelPart {
            kf: fn_ + fp,
            km: mp - mn,
            phi_s: outer,
            wrap_max,
            dk_ds: [f64::NAN; 3],
        })
    }
}

/// [`GeneralProblem::ruts_picked`]: the wheel sinkages, the law each wheel meets its
/// terrain elements with, the laws, and the wheels picked.
type RutsPicked = (Vec<f64>, Vec<Law>, Laws, Vec<bool>);

impl GeneralProblem<'_> {
    /// [`RutsPicked`] at `y`: the wheels `pick(s, law)` chooses by their sinkage s and the
    /// law they meet their terrain elements with (the rut the wheels ahead of them left);
    /// None where it chooses none.
    fn ruts_picked(
        &self,
        y: &DVector<f64>,
        m: &Memory,
        pick: impl Fn(f64, Law) -> bool,
    ) -> Option<RutsPicked> {
        let nw = self.wheels();
        let sink = self.sinks_of(y);
        let laws = self.laws(y, &sink, m);
        let ahead: Vec<Law> = laws
            .wheels
            .iter()
            .map(|&(neg, pos)| match m.front {
                Front::Sprocket => neg,
                Front::Idler => pos,
            })
            .collect();
        let picked: Vec<bool> = (0..nw).map(|i| pick(sink[i], ahead[i])).collect();
        picked
            .iter()
            .any(|&p| p)
            .then_some((sink, ahead, laws, picked))
    }

    /// A start just past the point where the wheels in `y` that run barely below the rut
    /// the wheels ahead of them left (their sinkage within `near` of the rut's depth below
    /// its rebounded surface z_b) rise out of it: the valley behind the wheel ahead then
    /// closes to the rut's surface (E → 0⁻, its lowest point's distance from z_b → 0: a
    /// corner Newton cannot cross in ω), so the start is put on the far side — each such
    /// wheel just above z_b, its spans meeting it past its lowest point and read from that
    /// end (E from its tangency, > 0: the track leaving the rut). None where no wheel is
    /// near its rut's surface.
    pub(super) fn rut_lift_guess(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        m: &Memory,
        near: f64,
    ) -> Option<(DVector<f64>, Vec<SpanMode>)> {
        let nw = self.wheels();
        let base = 4 * (nw - 1);
        let (sink, ahead, _, up) = self.ruts_picked(y, m, |s, l| {
            !l.is_virgin() && s < l.zu && s - l.zb < near * l.zu
        })?;
        let mut y = y.clone();
        let mut modes = modes.to_vec();
        for i in 0..nw {
            if up[i] {
                let l = ahead[i];
                y[base + i] = self.unknown_of_sink(l.zb - (1e-3 * l.zu).max(sink[i] - l.zb).abs());
            }
        }
        super::problem::read_from_lifted_ends(&mut y, &mut modes, &up, &sink);
        Some((y, modes))
    }
}

impl GeneralProblem<'_> {
    /// `y` with each wheel no deeper than the rut the wheels ahead left (their largest
    /// sinkage z_u rebounded to z_b: on the reloading line it would carry nothing) started
    /// halfway down that line, at (z_b + z_u)/2 — the static solution's rear wheels, which
    /// sink less than the front ones on virgin terrain; None where no wheel is.
    pub(super) fn started_in_the_rut(&self, y: &DVector<f64>, m: &Memory) -> Option<DVector<f64>> {
        let nw = self.wheels();
        let base = 4 * (nw - 1);
        let sink = self.sinks_of(y);
        let laws = self.laws(y, &sink, m);
        let mut out = None;
        for i in 0..nw {
            // (the law on the side the terrain comes from)
            let ahead = match m.front {
                Front::Sprocket => laws.wheels[i].0,
                Front::Idler => laws.wheels[i].1,
            };
            if !ahead.is_virgin() && sink[i] <= ahead.zb {
                let v = out.get_or_insert_with(|| y.clone());
                v[base + i] = self.unknown_of_sink(0.5 * (ahead.zb + ahead.zu));
            }
        }
        out
    }

    /// `y` with every valley's junctions moved into the terrain: under a stiff unloading
    /// line the rut behind a wheel rebounds by p_u/k_u only, so a junction angle a start
    /// carries from another share of the memory (another z_b) can put the junction above
    /// the rebounded surface, where a valley cannot begin. Such a junction is moved to half
    /// the wheel's depth below z_b (none is moved where the wheel itself is above z_b).
    pub(super) fn admissible_start(&self, y: &DVector<f64>, m: &Memory) -> DVector<f64> {
        let nw = self.wheels();
        let r = self.track.road_wheel_radius;
        let sink = self.sinks_of(y);
        let laws = self.laws(y, &sink, m);
        let mut out = y.clone();
        for j in 0..nw - 1 {
            let law = laws.spans[j];
            let (pl, pr) = (y[4 * j + 1], y[4 * j + 2]);
            if law.is_virgin() || pl < 0.0 || pr < 0.0 {
                continue;
            }
            for (idx, s, phi) in [(4 * j + 1, sink[j], pl), (4 * j + 2, sink[j + 1], pr)] {
                let z = s - 2.0 * r * (0.5 * phi).sin().powi(2);
                if z <= law.zb && s > law.zb {
                    // z = zb + (s − zb)/2 on the rim: 2 r sin²(φ/2) = (s − zb)/2
                    let q = (0.25 * (s - law.zb) / r).min(0.5);
                    out[idx] = 2.0 * q.sqrt().asin();
                }
            }
        }
        out
    }
}

impl GeneralProblem<'_> {
    /// `y` with the ω of every valley read in `Omega` mode under a law with memory set so
    /// that the valley spans its gap at the other unknowns (bisection in ω on the extent
    /// residual, which falls as the valley deepens): a start from a state whose valleys
    /// were another law's (the static solution, a span on the surface) has no use for its
    /// old ω, whose meaning the law has changed.
    pub(super) fn fit_omegas(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        m: &Memory,
    ) -> DVector<f64> {
        let nw = self.wheels();
        let sink = self.sinks_of(y);
        let laws = self.laws(y, &sink, m);
        let mut out = y.clone();
        for j in 0..nw - 1 {
            let law = laws.spans[j];
            if law.is_virgin() || modes[j] != SpanMode::Omega {
                continue;
            }
            let ext = |w: f64, out: &mut DVector<f64>| {
                out[4 * j + 3] = w;
                self.memory_span(j, out, &sink, SpanMode::Omega, law)
                    .map(|(_, f)| f[2])
            };
            if let Some(w) = fit_by_extent(&[-700.0, DEEPEST_OMEGA], |w| ext(w, &mut out)) {
                out[4 * j + 3] = w;
            } else {
                out[4 * j + 3] = y[4 * j + 3];
            }
        }
        out
    }
}

impl GeneralProblem<'_> {
    /// The reverse of [`GeneralProblem::rut_lift_guess`]: the wheels in `y` just above the
    /// rut ahead of them (within `near` z_u of its surface z_b, the span toward them leaving
    /// the rut with E → 0⁺) put into it, `depth` of the way down its unloading line, their
    /// spans valleys read by ω, fitted to their gaps. None where no wheel is just above its
    /// rut.
    pub(super) fn rut_rejoin_guess(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        m: &Memory,
        near: f64,
        depth: f64,
    ) -> Option<(DVector<f64>, Vec<SpanMode>)> {
        let nw = self.wheels();
        let base = 4 * (nw - 1);
        let (_, ahead, laws, down) = self.ruts_picked(y, m, |s, l| {
            !l.is_virgin() && s <= l.zb && l.zb - s < near * l.zu
        })?;
        let mut y = y.clone();
        let mut modes = modes.to_vec();
        for i in 0..nw {
            if down[i] {
                let l = ahead[i];
                y[base + i] = self.unknown_of_sink(l.zb + depth * (l.zu - l.zb));
            }
        }
        let moved = self.sinks_of(&y);
        for j in 0..nw - 1 {
            if !(down[j] || down[j + 1]) {
                continue;
            }
            let zb = laws.spans[j].zb;
            if moved[j] > zb && moved[j + 1] > zb {
                // both wheels in the rut: a valley between them
                for idx in [4 * j + 1, 4 * j + 2] {
                    y[idx] = y[idx].abs().max(5e-3);
                }
                modes[j] = SpanMode::Omega;
            } else {
                // toward a wheel still in the air: leaving the rut, read from the air end
                let left_low = moved[j] <= moved[j + 1];
                let (lo, hi) = if left_low {
                    (4 * j + 1, 4 * j + 2)
                } else {
                    (4 * j + 2, 4 * j + 1)
                };
                y[lo] = -y[lo].abs().max(5e-3);
                y[hi] = y[hi].abs().max(5e-3);
                modes[j] = if left_low {
                    SpanMode::Left
                } else {
                    SpanMode::Right
                };
                y[4 * j + 3] = 0.0;
            }
        }
        let y = self.admissible_start(&y, m);
        let y = self.fit_omegas(&y, &modes, m);
        Some((y, modes))
    }
}

impl GeneralProblem<'_> {
    /// The elements of `base` (at the Jacobian's point) with unknown `c` changed to
    /// `yp[c]`, under the terrain's memory: the laws evaluated afresh, and only the elements
    /// whose inputs changed recomputed — a span whose own unknowns, end sinkages or law
    /// changed, a wheel whose sinkage, spans or laws did, the suspension ends where theirs
    /// did (a wheel's sinkage moves the laws behind it only where it is the deepest so far).
    /// Written into `p` (a working copy whose storage is reused); None outside the domain.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn memory_perturbed(
        &self,
        base: &Parts,
        yp: &DVector<f64>,
        c: usize,
        modes: &[SpanMode],
        ends_start: SuspensionState,
        m: &Memory,
        p: &mut Parts,
    ) -> Option<()> {
        let nw = self.wheels();
        let ns = nw - 1;
        let hull = 4 * ns;
        p.clone_from(base);
        let wheel = (c >= hull && c < hull + nw).then(|| c - hull);
        if let Some(i) = wheel {
            p.sink[i] = self.sink_of(yp[c]);
        } else if c == hull + nw {
            p.heave = yp[c] * self.track.road_wheel_radius;
        } else if c == hull + nw + 1 {
            p.slope = yp[c];
            if p.slope.abs() > problem::SLOPE_LIMIT {
                return None;
            }
        }
        // the laws follow the wraps' largest sinkages, which only the sinkages and the
        // junction angles move: a tension's, an ω's, the heave's or the slope's column keeps
        // the base's, and so does an angle's that leaves its wheel's largest sinkage as it
        // was (the wrap holding the wheel's lowest point before and after)
        let moves_wraps = wheel.is_some()
            || (c < hull && matches!(c % 4, 1 | 2) && {
                // the wheel at the angle's end: its angles at the base and here
                let i = c / 4 + usize::from(c % 4 == 2);
                let s = base.sink[i];
                let before = (i > 0).then(|| base.spans[i - 1].0.phi_r);
                let after = (i < ns).then(|| base.spans[i].0.phi_l);
                let here = self.wrap_max(
                    s,
                    (i > 0).then(|| yp[4 * i - 2]),
                    (i < ns).then(|| yp[4 * i + 1]),
                );
                self.wrap_max(s, before, after) != here
            });
        let laws = if moves_wraps {
            self.laws(yp, &p.sink, m)
        } else {
            Laws {
                spans: base.spans.iter().map(|(s, _)| s.law).collect(),
                wheels: base.laws.clone(),
            }
        };
        let mut span_changed = vec![false; ns];
        for j in 0..ns {
            let own = (c < hull && c / 4 == j) || wheel.is_some_and(|i| i == j || i == j + 1);
            let law = laws.spans[j];
            if own || law != base.spans[j].0.law {
                p.spans[j] = if law.is_virgin() {
                    self.span_element(j, yp, &p.sink, modes[j])?
                } else {
                    self.memory_span(j, yp, &p.sink, modes[j], law)?
                };
                span_changed[j] = true;
            }
        }
        let mut last_wheel_changed = false;
        for i in 0..nw {
            // (a wrap reads its sinkage, its laws and the two angles at it: the φR of the
            // span before, the φL of the span after)
            let angle = c < hull && ((i > 0 && c == 4 * (i - 1) + 2) || (i < ns && c == 4 * i + 1));
            if wheel == Some(i) || angle || laws.wheels[i] != base.laws[i] {
                p.wheels[i] = self.memory_wheel(i, p.sink[i], &p.spans, laws.wheels[i])?;
                last_wheel_changed |= i == nw - 1;
            }
        }
        p.laws = laws.wheels;
        let ends = c >= hull + nw
            || wheel.is_some_and(|i| i == 0 || i == nw - 1)
            || span_changed[ns - 1]
            || last_wheel_changed;
        if ends {
            p.ends = self.ends_element(
                &p.sink,
                p.heave,
                p.slope,
                &p.spans,
                &p.wheels,
                Some(ends_start),
            )?;
        }
        Some(())
    }
}

/// Wheels whose sinkage is within this fraction of z_u above the rut's rebounded surface
/// are near leaving it: [`GeneralProblem::rut_lift_guess`] starts past that.
const RUT_NEAR: f64 = 0.05;

/// The depths into the rut, as fractions of the line's height z_u − z_b, at which
/// [`GeneralProblem::rut_rejoin_guess`] starts a wheel coming back into it, in turn.
const REJOIN_DEPTHS: [f64; 2] = [0.5, 0.01];

/// The general model under the terrain's memory: the static solution first, then a
/// continuation in the memory's share λ (every z_u scaled by λ: at 0 the static law, at 1
/// the model), each step from the last secant-predicted, halved where it fails.
pub fn solve_memory(
    track: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
) -> Result<GeneralSolution> {
    let Some(memory) = layout.memory else {
        return solve_general(track, layout, terrain);
    };
    let mut stat = layout.clone();
    stat.memory = None;
    let base = solve_general(track, &stat, terrain)?;
    let mut iterations = base.iterations;
    let at = |lam: f64| {
        let mut l = layout.clone();
        l.memory = Some(Memory {
            scale: lam,
            ..memory
        });
        GeneralProblem::new(track, l, terrain)
    };
    let mut lam = 0.0;
    let mut step: f64 = 1.0;
    let mut y = base.unknowns.clone();
    // a span on the surface (n < 1) has no flat part under the line's law: a deep valley
    let mut modes: Vec<SpanMode> = base
        .modes
        .iter()
        .map(|&m| {
            if m == SpanMode::Surface {
                SpanMode::Omega
            } else {
                m
            }
        })
        .collect();
    if modes != base.modes {
        y = at(0.0)?.remap(&base.unknowns, &base.state, &modes);
        for (j, &m) in base.modes.iter().enumerate() {
            if m == SpanMode::Surface {
                y[4 * j + 3] = -20.0;
            }
        }
    }
    let mut prev: Option<(f64, DVector<f64>)> = None;
    let mut steps = 0;
    let mut last_residual = f64::NAN;
    let mut why = String::from("no step taken");
    // the shares reached (the failure's diagnosis), from the static solution
    let mut trail = vec![Reached::of(0.0, &base.state)];
    while lam < 1.0 {
        let next = (lam + step).min(1.0);
        let p = at(next)?;
        let guess = match &prev {
            Some((lp, yp)) => {
                let ratio = (next - lam) / (lam - lp);
                let secant = &y + (&y - yp) * ratio;
                // a wheel above the surface at either share: its sinkage read from the
                // predicted hull, as in the layout's continuation (its unknown, scaled to
                // the sinkages on the terrain, extrapolates a height above it poorly)
                p.air_wheels_from_hull(&secant, &y, yp, ratio)
                    .unwrap_or(secant)
            }
            None => y.clone(),
        };
        let here = Memory {
            scale: next,
            ..memory
        };
        let guess = p.admissible_start(&guess, &here);
        let guess = if prev.is_none() {
            // (no secant behind it: its ω read afresh under this share's law)
            p.fit_omegas(&guess, &modes, &here)
        } else {
            guess
        };
        let lift = p.rut_lift_guess(&guess, &modes, &here, RUT_NEAR);
        let guess_kept = guess.clone();
        let rejoin = |depth| p.rut_rejoin_guess(&guess_kept, &modes, &here, RUT_NEAR, depth);
        // a leading wheel leaving the virgin surface (n < 1), as in the static model
        let surface_lift = p.lift_guess(&guess, &modes, LIFT_NEAR);
        let from_last = p.admissible_start(&y, &here);
        // a run that stopped close to a solution, continued from where it stopped (the
        // share's first step from a span on the surface converges slowly)
        let go_on = |e: Stop| match e.last {
            Some(last) if e.residual < 1e-2 => {
                let (yl, sl) = *last;
                p.run(yl, p.modes_of_state(&sl), 60)
            }
            _ => Err(e),
        };
        let into_rut = p
            .started_in_the_rut(&guess, &here)
            .map(|g| p.admissible_start(&g, &here));
        let attempt = p
            .run(guess, modes.clone(), 30)
            .or_else(go_on)
            .or_else(|e| match into_rut {
                // a wheel above the rut ahead of it: started in it
                Some(g) => p.run(g, modes.clone(), 30).or_else(go_on),
                None => Err(e),
            })
            .or_else(|e| match lift {
                // a wheel rising out of the rut ahead of it: start past it
                Some((yl, ml)) => p.run(yl, ml, 30).or_else(go_on),
                None => Err(e),
            })
            .or_else(|mut e| {
                // a wheel coming back into the rut: start past it, halfway down the line,
                // else just into it (on a stiff line the halfway start carries far more
                // than the wheel does)
                for depth in REJOIN_DEPTHS {
                    if let Some((yr, mr)) = rejoin(depth) {
                        match p.run(yr, mr, 30).or_else(go_on) {
                            Ok(v) => return Ok(v),
                            Err(f) => e = f,
                        }
                    }
                }
                Err(e)
            })
            .or_else(|e| match surface_lift {
                Some((ys, ms)) => p.run(ys, ms, 30).or_else(go_on),
                None => Err(e),
            })
            .or_else(|_| p.run(from_last, modes.clone(), 30));
        match attempt {
            Ok((yn, st, it, run_modes)) => {
                iterations += it;
                steps += 1;
                if next >= 1.0 {
                    return Ok(p.finish(st, yn, run_modes, iterations, steps));
                }
                let next_modes = p.modes_of_state(&st);
                trail.push(Reached::of(next, &st));
                if next_modes == run_modes {
                    prev = Some((lam, y));
                    y = yn;
                } else {
                    prev = None;
                    y = p.remap(&yn, &st, &next_modes);
                }
                modes = next_modes;
                lam = next;
                step = (step * 1.5).min(0.5);
            }
            Err(stop) => {
                iterations += stop.iterations;
                last_residual = stop.residual;
                why = stop.reason.to_string();
                step = halved_step(step, lam, next);
                if step < 1e-3 {
                    break;
                }
            }
        }
    }
    let mut reason = format!(
        "general model with the terrain's memory: the continuation from the static \
         solution stopped at {:.1} % of the memory ({why})",
        100.0 * lam
    );
    // (the memory deepens the ruts as it grows: the hull may meet the terrain, or pitch
    // past the model, before the memory is whole)
    Err(match outside_at_stop(track, &trail, "the whole memory") {
        Some((why_out, wheel, words)) => {
            reason.push_str(&words);
            Error::OutsideModel {
                iterations,
                residual: last_residual,
                reason: why_out,
                wheel,
                detail: reason,
            }
        }
        None => Error::NoConvergence {
            iterations,
            residual: last_residual,
            reason,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::super::tests::simpson;
    use super::*;

    /// A branch on the unloading line against its closed-form shape integrated in x: the
    /// extent where z reaches z2, the length excess ∫ (sqrt(1 + z'²) − 1) dx by Simpson's
    /// rule — deep and shallow valleys (E < 0, from the lowest point), a track leaving the
    /// rebounded surface (E > 0, with its straight part above it).
    #[test]
    fn line_branches_against_a_fine_rule() {
        let m = Memory::new(0.0, 5e5, Front::Sprocket, 0.0).unwrap();
        let law = Law::of(2000.0, 1.0, 0.08, &m);
        // (tensions giving end slopes ~0.12, all by the series, and ~1.2, the series to 0.5
        // and panels beyond)
        for h in [30.0, 0.3] {
            let om = (law.ku / h).sqrt();
            let z2 = law.zb + 0.8 * (law.zu - law.zb);
            let s2 = z2 - law.zb;
            for &q in &[1e-40, 1e-12, 1e-4, 0.3] {
                // a valley of lowest point z_b + q s2: z = z_b + m cosh(ω x)
                let mm = q * s2;
                let e = -0.5 * law.ku * mm * mm;
                let (dx, exc, air) =
                    branch(&law, h, (e, (-e).ln()), law.zb + mm, z2, true).unwrap();
                let x2 = (s2 / mm).acosh() / om;
                assert!((dx - x2).abs() <= 1e-12 * x2, "{h} {q}: {dx} {x2}");
                assert_eq!(air, 0.0);
                let slope = |x: f64| mm * om * (om * x).sinh();
                let reference = simpson(0.0, x2, 200_000, |x| {
                    let w = slope(x);
                    w * w / ((1.0 + w * w).sqrt() + 1.0)
                });
                assert!(
                    (exc - reference).abs() <= 1e-12 * reference,
                    "{h} {q}: {exc} {reference}"
                );
            }
            // leaving the rut: straight above z_b from z1, then z = z_b + q sinh(ω x)
            for &f in &[1e-3, 0.5] {
                let qq = f * s2;
                let e = 0.5 * law.ku * qq * qq;
                let z1 = law.zb - 0.002;
                let (dx, exc, air) = branch(&law, h, (e, f64::NAN), z1, z2, false).unwrap();
                let sig = (2.0 * e / h).sqrt();
                let x_line = (s2 / qq).asinh() / om;
                assert!((air - 0.002 / sig).abs() <= 1e-12 * air);
                assert!((dx - air - x_line).abs() <= 1e-12 * x_line);
                let reference = air * sig * sig / ((1.0 + sig * sig).sqrt() + 1.0)
                    + simpson(0.0, x_line, 200_000, |x| {
                        let w = qq * om * (om * x).cosh();
                        w * w / ((1.0 + w * w).sqrt() + 1.0)
                    });
                assert!(
                    (exc - reference).abs() <= 1e-12 * reference,
                    "{h} {f}: {exc} {reference}"
                );
            }
            // a valley far deeper than E's range: its lowest point e^{-1000} s2 above z_b,
            // E ~ e^{-2000} read from its logarithm; across all but the last ~40/ω of the
            // branch z − z_b = s2 e^{ω (x − x2)} to far below round-off
            let lm = s2.ln() - 1000.0;
            let ln_neg_e = 2.0 * lm + (0.5 * law.ku).ln();
            let (dx, exc, air) =
                branch(&law, h, (-ln_neg_e.exp(), ln_neg_e), law.zb, z2, true).unwrap();
            let x2 = ((2.0 * s2).ln() - lm) / om;
            assert!((dx - x2).abs() <= 1e-12 * x2, "{h}: {dx} {x2}");
            assert_eq!(air, 0.0);
            let reference = simpson(-40.0 / om, 0.0, 200_000, |x| {
                let w = s2 * om * (om * x).exp();
                w * w / ((1.0 + w * w).sqrt() + 1.0)
            });
            assert!(
                (exc - reference).abs() <= 1e-12 * reference,
                "{h}: {exc} {reference}"
            );
        }
    }

    /// The unloading line's wrap integrals in closed form against a fine rule, over short
    /// and long intervals, near φ = 0 and far from it.
    #[test]
    fn line_wrap_against_a_fine_rule() {
        let (c, r) = (25.0, 0.3);
        for &(a, b) in &[
            (0.0, 0.4),
            (0.1, 0.1 + 1e-7),
            (-0.2, 0.05),
            (0.3, 1.2),
            (1e-9, 2e-9),
        ] {
            let (a, b): (f64, f64) = (a, b);
            // the depth at which the line's pressure ends at b
            let d = 2.0 * r * (0.5 * b).sin().powi(2) + 0.01;
            let q = |p: f64| c * (d - 2.0 * r * (0.5 * p).sin().powi(2));
            let f = simpson(a, b, 20_000, |p| q(p) * p.cos());
            let m = simpson(a, b, 20_000, |p| q(p) * p.sin() * p.cos());
            let [lf, lm] = line_wrap(c, d, r, a, b);
            assert!(
                (lf - f).abs() <= 1e-12 * f.abs().max(1e-300),
                "{a} {b}: {lf} {f}"
            );
            assert!(
                (lm - m).abs() <= 1e-11 * m.abs() + 1e-14 * f.abs(),
                "{a} {b}: {lm} {m}"
            );
        }
    }

    /// The Jacobian's columns that recompute only the elements a perturbation reaches
    /// equal columns that evaluate everything afresh, bit for bit; from the evaluation's own
    /// parts, to the round-off of the suspension ends.
    #[test]
    fn selective_jacobian_equals_whole_evaluations() {
        let t = crate::presets::paper_vehicle("II").unwrap();
        let terrain = Terrain { k: 1500.0, n: 0.8 };
        for front in [Front::Sprocket, Front::Idler] {
            let mut layout = Layout::new(&t, 0.3, None, None).unwrap();
            layout.memory = Some(Memory::new(100.0, 4e5, front, 0.0).unwrap());
            let sol = solve_general(&t, &layout, terrain).unwrap();
            let p = GeneralProblem::new(&t, layout, terrain).unwrap();
            let (y, modes) = (&sol.unknowns, &sol.modes);
            let st = p.evaluate(y, modes, None).unwrap();
            let scale = Some(st.length_scale);
            // from parts evaluated afresh, and from the evaluation's own (a memory run's
            // Jacobian at its last evaluation)
            let fresh = p.parts(y, modes, Some(st.ends)).unwrap();
            let own = p.parts(y, modes, None).unwrap();
            // (the own parts' suspension ends are solved from no start, the columns' from
            // theirs: the same to round-off, which a difference of 1e-7 makes ~1e-9)
            let at_own = p
                .jacobian_at(y, modes, st.ends, st.length_scale, Some(&own))
                .unwrap();
            for (base, jac, tol) in [
                (&fresh, p.jacobian(y, modes, &st).unwrap(), 0.0),
                (&own, at_own, 1e-7),
            ] {
                let f0 = p.terms(base, scale).f;
                for c in 0..y.len() {
                    let h = 1e-7 * (1.0 + y[c].abs());
                    let mut yp = y.clone();
                    yp[c] += h;
                    let col = match p.parts(&yp, modes, Some(st.ends)) {
                        Some(parts) => (p.terms(&parts, scale).f - &f0) / h,
                        None => {
                            yp[c] = y[c] - h;
                            (p.terms(&p.parts(&yp, modes, Some(st.ends)).unwrap(), scale)
                                .f
                                - &f0)
                                / -h
                        }
                    };
                    for r in 0..y.len() {
                        let err = (jac[(r, c)] - col[r]).abs();
                        assert!(
                            err <= tol * (1.0 + col[r].abs()),
                            "{front:?}: row {r} column {c}: {} against {}",
                            jac[(r, c)],
                            col[r]
                        );
                    }
                }
            }
        }
    }
}
