//! Springs, tensioner and the geometry of the suspended track (docs/model.md §4, eqs 22–36).

mod geometry;
#[cfg(test)]
mod tests;

#[cfg(test)]
use crate::numerics::sinhc_m1;
use crate::numerics::{sinhc_prime, small_cosh, small_sin_cos};
use crate::params::TrackSystem;

/// c(a, β): horizontal distance road-wheel centre → tensioning-wheel centre (eq. 27). The
/// solver uses its change from hard ground ([`HardGround`], the geometry's residuals); this
/// plain form (like [`sprocket_distance`]) is compiled for the tests that check against it.
#[cfg(test)]
pub fn idler_distance(t: &TrackSystem, a: f64, beta: f64) -> f64 {
    let (sb, cb) = beta.sin_cos();
    wheel_distance(a, t.road_wheel_radius - t.idler_radius, sb, cb)
}

/// e(d, α): horizontal distance road-wheel centre → sprocket centre (eq. 28).
#[cfg(test)]
pub fn sprocket_distance(t: &TrackSystem, d: f64, alpha: f64) -> f64 {
    let (sa, ca) = alpha.sin_cos();
    wheel_distance(d, t.road_wheel_radius - t.sprocket_radius, sa, ca)
}

/// (sin, cos) of a track system's hard-ground angle, the last two asked for on this thread
/// kept: a sweep of track systems validates and sets up every point's, and its angles
/// seldom change from point to point (sin_cos of the same value: the memo cannot change a
/// result).
fn end_angle_sin_cos(x: f64) -> (f64, f64) {
    type Memo = std::cell::Cell<[(f64, (f64, f64)); 2]>;
    thread_local! {
        static LAST: Memo = const { std::cell::Cell::new([(f64::NAN, (0.0, 0.0)); 2]) };
    }
    LAST.with(|m| {
        let [a, b] = m.get();
        if a.0 == x {
            return a.1;
        }
        if b.0 == x {
            return b.1;
        }
        let v = x.sin_cos();
        m.set([(x, v), a]);
        v
    })
}

/// A track system's hard-ground geometry: d0 = a0 + r_t − r_s, the angles' sines and
/// cosines, and c(a0, β0), e(d0, α0) of eqs 27, 28; worked out once for the validation and
/// once for the suspension's set-up (each point of a sweep of track systems runs both).
#[derive(Debug, Clone, Copy)]
pub(crate) struct HardGround {
    pub d0: f64,
    pub sin_a0: f64,
    pub cos_a0: f64,
    pub sin_b0: f64,
    pub cos_b0: f64,
    pub c0: f64,
    pub e0: f64,
}

impl HardGround {
    pub fn of(t: &TrackSystem) -> Self {
        let d0 = t.idler_height + t.idler_radius - t.sprocket_radius;
        let (sin_a0, cos_a0) = end_angle_sin_cos(t.sprocket_angle);
        let (sin_b0, cos_b0) = end_angle_sin_cos(t.idler_angle);
        let r = t.road_wheel_radius;
        HardGround {
            d0,
            sin_a0,
            cos_a0,
            sin_b0,
            cos_b0,
            c0: wheel_distance(t.idler_height, r - t.idler_radius, sin_b0, cos_b0),
            e0: wheel_distance(d0, r - t.sprocket_radius, sin_a0, cos_a0),
        }
    }
}

/// h / tan θ + δ / sin θ, the form of eqs 27 and 28 (h the height, δ the radius
/// difference), given sin θ and cos θ.
#[inline]
fn wheel_distance(h: f64, delta: f64, sin: f64, cos: f64) -> f64 {
    (h * cos + delta) / sin
}

/// ∂/∂θ of [`wheel_distance`]: −(h + δ cos θ) / sin²θ.
#[inline]
fn wheel_distance_dangle(h: f64, delta: f64, sin: f64, cos: f64) -> f64 {
    -(h + delta * cos) / (sin * sin)
}

/// W(h0, θ0) − W(h0 − Δh, θ0 + δθ) for W = [`wheel_distance`], written so that nothing
/// cancels when Δh and δθ are small: with s0 = sin θ0, s = sin θ,
/// `[h0 sin δθ + δ (s − s0)] / (s0 s) + Δh cot θ`.
#[inline]
fn wheel_distance_drop(h0: f64, dh: f64, delta: f64, at: &Angle) -> f64 {
    (h0 * at.sin_d + delta * at.sin_diff) / (at.sin0 * at.sin) + dh * at.cos / at.sin
}

/// AE(h0, θ0) − AE(h0 − Δh, θ0 + δθ) for the length form of eqs 25 and 26,
/// `(h + δ cos θ)/sin θ + r θ + r_w (π − θ)` (δ = r − r_w): the roles of h and δ in
/// [`wheel_distance_drop`] exchanged, less δ δθ from the arcs.
#[inline]
fn wheel_length_drop(h0: f64, dh: f64, delta: f64, at: &Angle) -> f64 {
    (delta * at.sin_d + h0 * at.sin_diff) / (at.sin0 * at.sin) + dh / at.sin - delta * at.d
}

/// An angle θ = θ0 + δθ of the suspended track with what the differences from θ0 need.
#[derive(Debug, Clone, Copy)]
struct Angle {
    /// δθ
    d: f64,
    sin0: f64,
    sin: f64,
    cos: f64,
    /// sin δθ
    sin_d: f64,
    /// sin θ − sin θ0 and cos θ − cos θ0, without cancellation
    sin_diff: f64,
    cos_diff: f64,
}

impl Angle {
    /// θ0 + δθ from sin θ0, cos θ0 and δθ: one sin_cos of δθ/2 gives the differences.
    fn new(sin0: f64, cos0: f64, d: f64) -> Self {
        let (sh, ch) = small_sin_cos(0.5 * d);
        let sin_d = 2.0 * sh * ch;
        let vers = 2.0 * sh * sh; // 1 − cos δθ
        let sin_diff = cos0 * sin_d - sin0 * vers;
        let cos_diff = -sin0 * sin_d - cos0 * vers;
        Angle {
            d,
            sin0,
            sin: sin0 + sin_diff,
            cos: cos0 + cos_diff,
            sin_d,
            sin_diff,
            cos_diff,
        }
    }
}

/// How close (rad) a track angle may come to 0° or 90° in an admissible state. At the
/// limit the run to the sprocket or tensioning wheel is horizontal or vertical, 1/sin or
/// 1/cos of the angle enters (27)–(32) and the residuals are too ill-conditioned to judge
/// a solution: a random design once converged there with α = 9e-16 rad (α0 + δα at the
/// rounding of α0), a state the independent equations cannot evaluate. 1e-6 rad
/// (5.7e-5°) leaves out no design inside the model.
pub const ANGLE_MARGIN: f64 = 1e-6;

/// Whether a track angle (rad) is inside the model: in (0°, 90°) by [`ANGLE_MARGIN`].
#[inline]
fn angle_in_model(v: f64) -> bool {
    v > ANGLE_MARGIN && v < std::f64::consts::FRAC_PI_2 - ANGLE_MARGIN
}

/// How far the track rises from its tangent point on the end road wheel to its tangent
/// point on the sprocket or tensioning wheel, `h + δ cos θ` (h the height of that wheel's
/// centre above the road wheel's, δ = r − r_w). Eqs 27, 28 (and 31, 32) have a second root
/// in θ at which this is negative: the track would run backwards from the road wheel to
/// the other wheel. The model holds only where it is positive.
#[inline]
pub fn track_rise(h: f64, delta: f64, cos: f64) -> f64 {
    h + delta * cos
}

/// AE(a, β): track length from the bottom of the end road wheel to the top of the
/// tensioning wheel (eq. 25). The solver uses its change from hard ground
/// ([`Suspension::take_up`]); this plain form (like [`length_fj`], [`length_ef`]) is
/// compiled for the tests that check the differences against it.
#[cfg(test)]
pub fn length_ae(t: &TrackSystem, a: f64, beta: f64) -> f64 {
    let r = t.road_wheel_radius;
    let rt = t.idler_radius;
    (a + (r - rt) * beta.cos()) / beta.sin() + r * beta + rt * (std::f64::consts::PI - beta)
}

/// FJ(d, α): the same on the sprocket side (eq. 26).
#[cfg(test)]
pub fn length_fj(t: &TrackSystem, d: f64, alpha: f64) -> f64 {
    let r = t.road_wheel_radius;
    let rs = t.sprocket_radius;
    (d + (r - rs) * alpha.cos()) / alpha.sin() + r * alpha + rs * (std::f64::consts::PI - alpha)
}

/// The angles α, β of a suspension state with what the take-up, its slope and the
/// geometry's residuals and Jacobian need, worked out once per state.
#[derive(Debug, Clone, Copy)]
pub struct Trig {
    a: Angle,
    b: Angle,
}

impl Trig {
    /// (sin α, cos α) of the state.
    pub fn alpha_sin_cos(&self) -> (f64, f64) {
        (self.a.sin, self.a.cos)
    }

    /// (sin β, cos β) of the state.
    pub fn beta_sin_cos(&self) -> (f64, f64) {
        (self.b.sin, self.b.cos)
    }
}

/// Length of one catenary span of horizontal extent λ under tension T (per unit width)
/// (eq. 34): (2bT/ρ) sinh(ρλ/(2bT)).
#[cfg(test)]
#[inline]
fn catenary_length(t: &TrackSystem, tension: f64, lambda: f64) -> f64 {
    lambda * (1.0 + sinhc_m1(t.track_weight * lambda / (2.0 * t.track_width * tension)))
}

/// ∂/∂T of [`catenary_length`]: −(λ/T) x sinhc'(x) with x = ρλ/(2bT).
#[inline]
fn catenary_length_dtension(t: &TrackSystem, tension: f64, lambda: f64) -> f64 {
    let x = t.track_weight * lambda / (2.0 * t.track_width * tension);
    -lambda / tension * x * sinhc_prime(x)
}

/// ∂/∂λ of [`catenary_length`]: cosh(ρλ/(2bT)).
#[inline]
fn catenary_length_dspan(t: &TrackSystem, tension: f64, lambda: f64) -> f64 {
    small_cosh(t.track_weight * lambda / (2.0 * t.track_width * tension))
}

/// The mid-span sag of a catenary span of horizontal extent λ at tension T (kN/m), m:
/// (2bT/ρ)(cosh(ρλ/(4bT)) − 1), written as 2 sinh²(ρλ/(8bT)) (2bT/ρ) (no cancellation);
/// it grows with λ.
pub fn catenary_sag(t: &TrackSystem, tension: f64, lambda: f64) -> f64 {
    let c = t.track_weight / (2.0 * t.track_width * tension);
    if c == 0.0 {
        return 0.0;
    }
    2.0 * (0.25 * c * lambda).sinh().powi(2) / c
}

/// The longest upper-run span, m: of the given spans, or the default equal spans'
/// (L + c(a0, β0) + e(d0, α0)) / (m + 1) given c0 and e0.
pub fn longest_span(t: &TrackSystem, c0: f64, e0: f64) -> f64 {
    match &t.upper_spans {
        Some(v) => v.iter().cloned().fold(0.0, f64::max),
        None => (t.road_wheel_span + c0 + e0) / (t.rollers as f64 + 1.0),
    }
}

/// The m + 1 upper-run spans λ_i: given (borrowed from the track system), or m + 1 equal
/// spans over the hard-ground sprocket–idler distance L + c(a0, β0) + e(d0, α0), held as
/// that one value (a suspension is set up for every point of a sweep of track systems:
/// no allocation).
#[derive(Debug, Clone, Copy)]
pub enum Spans<'a> {
    Given(&'a [f64]),
    Equal { span: f64, count: usize },
}

impl<'a> Spans<'a> {
    fn of(t: &'a TrackSystem, c0: f64, e0: f64) -> Self {
        match &t.upper_spans {
            Some(v) => Spans::Given(v),
            None => {
                let m1 = t.rollers as usize + 1;
                Spans::Equal {
                    span: (t.road_wheel_span + c0 + e0) / m1 as f64,
                    count: m1,
                }
            }
        }
    }

    /// The spans, λ_0 first (for the tests' plain sums).
    #[cfg(test)]
    pub fn to_vec(&self) -> Vec<f64> {
        match *self {
            Spans::Given(v) => v.to_vec(),
            Spans::Equal { span, count } => vec![span; count],
        }
    }

    /// The last span (the one the tensioner shortens).
    pub fn last(&self) -> f64 {
        match *self {
            Spans::Given(v) => v[v.len() - 1],
            Spans::Equal { span, .. } => span,
        }
    }
}

/// Upper-run length EF (eq. 35) with the last span shortened by `dc`.
#[cfg(test)]
pub fn length_ef(t: &TrackSystem, spans: &[f64], tension: f64, dc: f64) -> f64 {
    let last = spans.len() - 1;
    spans
        .iter()
        .enumerate()
        .map(|(i, &lam)| catenary_length(t, tension, if i == last { lam - dc } else { lam }))
        .sum()
}

/// The Jacobian of (22, 23, 31, 32) in (Δa, Δc, δα, δβ): ones on the diagonal of the
/// spring rows, the rest zero except these entries, so it is solved by elimination.
#[derive(Debug, Clone, Copy)]
struct GeometryJacobian {
    j02: f64,
    j03: f64,
    j13: f64,
    j20: f64,
    j23: f64,
    j30: f64,
    j32: f64,
}

impl GeometryJacobian {
    /// x with J x = f: x0, x1 from the spring rows, then a 2×2 system in (x2, x3).
    fn solve(&self, f: [f64; 4]) -> Option<[f64; 4]> {
        let GeometryJacobian {
            j02,
            j03,
            j13,
            j20,
            j23,
            j30,
            j32,
        } = *self;
        let (a11, a12, b1) = (-j20 * j02, j23 - j13 - j20 * j03, f[2] - j20 * f[0] - f[1]);
        let (a21, a22, b2) = (j32 - j30 * j02, -j30 * j03, f[3] - j30 * f[0]);
        let det = a11 * a22 - a12 * a21;
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let x2 = (b1 * a22 - a12 * b2) / det;
        let x3 = (a11 * b2 - a21 * b1) / det;
        Some([f[0] - j02 * x2 - j03 * x3, f[1] - j13 * x3, x2, x3])
    }

    #[cfg(test)]
    fn dense(&self) -> nalgebra::Matrix4<f64> {
        #[rustfmt::skip]
        let m = nalgebra::Matrix4::new(
            1.0, 0.0, self.j02, self.j03,
            0.0, 1.0, 0.0, self.j13,
            self.j20, 1.0, 0.0, self.j23,
            self.j30, 0.0, self.j32, 0.0,
        );
        m
    }
}

/// The loaded state of the suspension for a given span tension T0s, as changes from the
/// hard-ground state (so that the small differences the take-up is made of keep their
/// precision).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuspensionState {
    /// Δa, additional suspension compression, m.
    pub da: f64,
    /// Δc, additional tensioner compression, m.
    pub dc: f64,
    /// δα = α − α0, change of the track angle on the sprocket side, rad.
    pub dalpha: f64,
    /// δβ = β − β0, the same on the tensioning-wheel side, rad.
    pub dbeta: f64,
}

/// Hard-ground quantities that every evaluation needs, computed once per track system.
#[derive(Debug, Clone)]
pub struct Suspension<'a> {
    pub t: &'a TrackSystem,
    /// d0 = a0 + r_t − r_s, the sprocket centre's height above the road wheel's, m.
    pub d0: f64,
    /// c(a0, β0), e(d0, α0): hard-ground horizontal distances to the idler and sprocket, m.
    pub c0: f64,
    pub e0: f64,
    /// sin α0 + sin β0, 1 + cos β0
    pub s0: f64,
    pub cb0: f64,
    sin_a0: f64,
    cos_a0: f64,
    sin_b0: f64,
    cos_b0: f64,
    pub inv_ks: f64,
    pub inv_kt: f64,
    pub spans: Spans<'a>,
    /// Whether the spans before the last are all equal.
    equal_head: bool,
}
