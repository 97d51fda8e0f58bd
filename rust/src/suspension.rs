//! Springs, tensioner and the geometry of the suspended track (docs/model.md §4, eqs 22–36).

use crate::error::{Error, Result};
use crate::numerics::{sinhc_drop, sinhc_m1, sinhc_prime, small_cosh, small_sin_cos};
use crate::params::{Geometry, TrackSystem};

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

impl<'a> Suspension<'a> {
    pub fn new(t: &'a TrackSystem) -> Self {
        let HardGround {
            d0,
            sin_a0,
            cos_a0,
            sin_b0,
            cos_b0,
            c0,
            e0,
        } = HardGround::of(t);
        let spans = Spans::of(t, c0, e0);
        let equal_head = match spans {
            Spans::Given(v) => v[..v.len() - 1].windows(2).all(|w| w[0] == w[1]),
            Spans::Equal { .. } => true,
        };
        Suspension {
            t,
            d0,
            c0,
            e0,
            s0: sin_a0 + sin_b0,
            cb0: 1.0 + cos_b0,
            sin_a0,
            cos_a0,
            sin_b0,
            cos_b0,
            inv_ks: 1.0 / t.suspension_stiffness,
            inv_kt: 1.0 / t.tensioner_stiffness,
            spans,
            equal_head,
        }
    }

    /// Σ f(λ_i) over the upper-run spans before the last, plus g(λ_last); equal spans
    /// before the last (the default) are counted, not summed one by one.
    fn over_spans(&self, f: impl Fn(f64) -> f64, g: impl Fn(f64) -> f64) -> f64 {
        let tail = g(self.spans.last());
        match self.spans {
            Spans::Equal { span, count } if count > 1 => (count - 1) as f64 * f(span) + tail,
            Spans::Equal { .. } => tail,
            Spans::Given(v) => {
                let head = &v[..v.len() - 1];
                match head.first() {
                    Some(&lam) if self.equal_head => head.len() as f64 * f(lam) + tail,
                    _ => head.iter().map(|&lam| f(lam)).sum::<f64>() + tail,
                }
            }
        }
    }

    /// The hard-ground state (T0s = T0).
    pub fn hard_ground(&self) -> SuspensionState {
        SuspensionState {
            da: 0.0,
            dc: 0.0,
            dalpha: 0.0,
            dbeta: 0.0,
        }
    }

    /// The track angles (α, β) of a state, rad.
    pub fn angles(&self, x: &SuspensionState) -> (f64, f64) {
        (
            self.t.sprocket_angle + x.dalpha,
            self.t.idler_angle + x.dbeta,
        )
    }

    /// The sines and cosines a state's evaluation needs.
    pub fn trig(&self, x: &SuspensionState) -> Trig {
        Trig {
            a: Angle::new(self.sin_a0, self.cos_a0, x.dalpha),
            b: Angle::new(self.sin_b0, self.cos_b0, x.dbeta),
        }
    }

    /// Residuals of (22), (23), (31), (32) and their Jacobian in (Δa, Δc, δα, δβ), the
    /// differences from hard ground written without cancellation.
    fn system(&self, t0s: f64, x: &SuspensionState, trig: &Trig) -> ([f64; 4], GeometryJacobian) {
        let t = self.t;
        let b = t.track_width;
        let dt = t0s - t.initial_tension;
        let a = t.idler_height - x.da;
        let d = self.d0 - x.da;
        let Trig { a: ta, b: tb } = *trig;
        let r = t.road_wheel_radius;
        let (di, ds) = (r - t.idler_radius, r - t.sprocket_radius);
        let f = [
            x.da - self.inv_ks * b * (dt * self.s0 + t0s * (ta.sin_diff + tb.sin_diff)),
            x.dc - self.inv_kt * b * (dt * self.cb0 + t0s * tb.cos_diff),
            x.dc - wheel_distance_drop(t.idler_height, x.da, di, &tb),
            -wheel_distance_drop(self.d0, x.da, ds, &ta),
        ];
        let j = GeometryJacobian {
            j02: -self.inv_ks * b * t0s * ta.cos,
            j03: -self.inv_ks * b * t0s * tb.cos,
            j13: self.inv_kt * b * t0s * tb.sin,
            j20: -tb.cos / tb.sin,
            j23: wheel_distance_dangle(a, di, tb.sin, tb.cos),
            j30: -ta.cos / ta.sin,
            j32: wheel_distance_dangle(d, ds, ta.sin, ta.cos),
        };
        (f, j)
    }

    /// Whether a state is inside the model: both angles in (0°, 90°) by at least
    /// [`ANGLE_MARGIN`], the suspension not compressed past the idler height, and the
    /// track rising from the end road wheel to the sprocket and to the tensioning wheel
    /// ([`track_rise`] > 0: the root of (31), (32) that the hard-ground state is on).
    fn admissible(&self, x: &SuspensionState, trig: &Trig) -> bool {
        let t = self.t;
        let (alpha, beta) = self.angles(x);
        let r = t.road_wheel_radius;
        angle_in_model(alpha)
            && angle_in_model(beta)
            && x.da < t.idler_height
            && x.da.is_finite()
            && x.dc.is_finite()
            && track_rise(self.d0 - x.da, r - t.sprocket_radius, trig.a.cos) > 0.0
            && track_rise(t.idler_height - x.da, r - t.idler_radius, trig.b.cos) > 0.0
    }

    /// Solve (22, 23, 31, 32) for the state at span tension `t0s` (kN/m).
    pub fn solve(
        &self,
        t0s: f64,
        geometry: Geometry,
        start: Option<SuspensionState>,
    ) -> Result<SuspensionState> {
        self.solve_with_trig(t0s, geometry, start).map(|(x, _)| x)
    }

    /// [`Suspension::solve`] and the state's [`Trig`], which the solve has worked out
    /// already (the evaluation needs it for the take-up and its slope).
    pub fn solve_with_trig(
        &self,
        t0s: f64,
        geometry: Geometry,
        start: Option<SuspensionState>,
    ) -> Result<(SuspensionState, Trig)> {
        self.solve_with_trig_tol(t0s, geometry, start, 1e-9)
    }

    /// [`Suspension::solve_with_trig`], the exact geometry's Newton iteration stopping at
    /// a full step below `step_tol` (its error is then of order `step_tol`²; 1e-9 gives
    /// round-off, a coarse evaluation of the track system takes a larger one).
    pub fn solve_with_trig_tol(
        &self,
        t0s: f64,
        geometry: Geometry,
        start: Option<SuspensionState>,
        step_tol: f64,
    ) -> Result<(SuspensionState, Trig)> {
        let fail = |why: &str| Error::NoConvergence {
            iterations: 0,
            residual: f64::NAN,
            reason: format!("suspension geometry at track tension {t0s} kN/m: {why}"),
        };
        let outside = "no state with both track angles in (0, 90) degrees and the track rising \
                       from the end road wheel to the sprocket and the tensioning wheel";
        match geometry {
            Geometry::Linearized => {
                // one Newton step from the hard-ground state = first order in δα, δβ, Δa
                let x0 = self.hard_ground();
                let (f, j) = self.system(t0s, &x0, &self.trig(&x0));
                let dx = j.solve(f).ok_or_else(|| fail("singular linearization"))?;
                let (dalpha, dbeta) = (-dx[2], -dx[3]);
                let t = self.t;
                let b = t.track_width;
                let dt = t0s - t.initial_tension;
                let tr = self.trig(&SuspensionState {
                    dalpha,
                    dbeta,
                    ..x0
                });
                // (56), (57): Δa and Δc from (22), (23) with the updated angles
                let x = SuspensionState {
                    da: self.inv_ks * b * (dt * self.s0 + t0s * (tr.a.sin_diff + tr.b.sin_diff)),
                    dc: self.inv_kt * b * (dt * self.cb0 + t0s * tr.b.cos_diff),
                    dalpha,
                    dbeta,
                };
                if self.admissible(&x, &tr) {
                    Ok((x, tr))
                } else {
                    Err(fail(outside))
                }
            }
            Geometry::Exact => {
                let mut x = self.hard_ground();
                let mut trig = self.trig(&x);
                if let Some(s) = start {
                    let ts = self.trig(&s);
                    if self.admissible(&s, &ts) {
                        (x, trig) = (s, ts);
                    }
                }
                for _ in 0..60 {
                    let (f, j) = self.system(t0s, &x, &trig);
                    let dx = j.solve(f).ok_or_else(|| fail("singular Jacobian"))?;
                    let mut lam = 1.0;
                    let (mut next, mut next_trig);
                    loop {
                        next = SuspensionState {
                            da: x.da - lam * dx[0],
                            dc: x.dc - lam * dx[1],
                            dalpha: x.dalpha - lam * dx[2],
                            dbeta: x.dbeta - lam * dx[3],
                        };
                        next_trig = self.trig(&next);
                        if self.admissible(&next, &next_trig) || lam < 1e-6 {
                            break;
                        }
                        lam *= 0.5;
                    }
                    if !self.admissible(&next, &next_trig) {
                        return Err(fail(outside));
                    }
                    let step = (dx[0].abs() + dx[1].abs()) / self.t.road_wheel_radius
                        + dx[2].abs()
                        + dx[3].abs();
                    x = next;
                    trig = next_trig;
                    // a full step this small leaves an error of order step² (quadratic
                    // convergence): round-off
                    if step * lam < 1e-15 || (lam == 1.0 && step < step_tol) {
                        return Ok((x, trig));
                    }
                }
                Err(fail("Newton iteration did not converge in 60 steps"))
            }
        }
    }

    /// The span tension above which the geometry (22, 23, 31, 32) has no admissible state
    /// continuing the hard-ground one (angles in (0°, 90°), the track rising to both
    /// wheels), with the state there; None if there is none up to 1000 T0. A diagnostic for
    /// failed solves (a continuation in T0s from T0: steps of 25 %, then bisection).
    pub fn tension_limit(&self, geometry: Geometry) -> Option<(f64, SuspensionState)> {
        let t0 = self.t.initial_tension;
        let (mut lo, mut x) = (t0, self.hard_ground());
        while lo < 1e3 * t0 {
            let hi = 1.25 * lo;
            match self.solve(hi, geometry, Some(x)) {
                Ok(next) => {
                    lo = hi;
                    x = next;
                }
                Err(_) => {
                    let mut hi = hi;
                    for _ in 0..40 {
                        let mid = 0.5 * (lo + hi);
                        match self.solve(mid, geometry, Some(x)) {
                            Ok(next) => {
                                lo = mid;
                                x = next;
                            }
                            Err(_) => hi = mid,
                        }
                    }
                    return Some((lo, x));
                }
            }
        }
        None
    }

    /// The suspension ends of the general model (docs/model.md §11): the sprocket side
    /// follows the compression `da_s` of its end road wheel, the tensioning-wheel side the
    /// compression `da_i` of its own, the tensioner the upper-run tension `t_u`; the
    /// geometry is that of the hull (pitch moves it as a whole). Solves (31) for δβ and Δc
    /// with (23), and (32) for δα, by Newton from hard ground (or `start`). Exact geometry
    /// only.
    pub fn solve_ends(
        &self,
        da_s: f64,
        da_i: f64,
        t_u: f64,
        start: Option<SuspensionState>,
    ) -> Result<(SuspensionState, Trig)> {
        let t = self.t;
        let fail = |why: &str| Error::NoConvergence {
            iterations: 0,
            residual: f64::NAN,
            reason: format!(
                "suspension ends at compressions {da_s} m / {da_i} m and tension {t_u} kN/m: {why}"
            ),
        };
        let b = t.track_width;
        let r = t.road_wheel_radius;
        let (di, ds) = (r - t.idler_radius, r - t.sprocket_radius);
        let dt = t_u - t.initial_tension;
        let ok = |x: &SuspensionState, tr: &Trig| {
            let (alpha, beta) = self.angles(x);
            angle_in_model(alpha)
                && angle_in_model(beta)
                && da_s < self.d0
                && da_i < t.idler_height
                && x.dc.is_finite()
                && track_rise(self.d0 - da_s, ds, tr.a.cos) > 0.0
                && track_rise(t.idler_height - da_i, di, tr.b.cos) > 0.0
        };
        let mut x = match start {
            Some(s) => SuspensionState { da: da_s, ..s },
            None => SuspensionState {
                da: da_s,
                ..self.hard_ground()
            },
        };
        let mut trig = self.trig(&x);
        if !ok(&x, &trig) {
            x = SuspensionState {
                da: da_s,
                ..self.hard_ground()
            };
            trig = self.trig(&x);
        }
        for _ in 0..60 {
            let Trig { a: ta, b: tb } = trig;
            // (32): the sprocket fixed to the hull; (31) with (23): the idler on its spring
            let f_a = -wheel_distance_drop(self.d0, da_s, ds, &ta);
            let f_c = x.dc - self.inv_kt * b * (dt * self.cb0 + t_u * tb.cos_diff);
            let f_b = x.dc - wheel_distance_drop(t.idler_height, da_i, di, &tb);
            let j_a = wheel_distance_dangle(self.d0 - da_s, ds, ta.sin, ta.cos);
            let j_c = self.inv_kt * b * t_u * tb.sin; // ∂f_c/∂δβ (∂f_c/∂Δc = 1)
            let j_b = wheel_distance_dangle(t.idler_height - da_i, di, tb.sin, tb.cos);
            // [1 j_c; 1 j_b] (Δc, δβ) = (f_c, f_b)
            let det = j_b - j_c;
            if j_a == 0.0 || det == 0.0 || !det.is_finite() || !j_a.is_finite() {
                return Err(fail("singular Jacobian"));
            }
            let d_alpha = f_a / j_a;
            let d_beta = (f_b - f_c) / det;
            let d_c = f_c - j_c * d_beta;
            let mut lam = 1.0;
            let (mut next, mut next_trig);
            loop {
                next = SuspensionState {
                    da: da_s,
                    dc: x.dc - lam * d_c,
                    dalpha: x.dalpha - lam * d_alpha,
                    dbeta: x.dbeta - lam * d_beta,
                };
                next_trig = self.trig(&next);
                if ok(&next, &next_trig) || lam < 1e-6 {
                    break;
                }
                lam *= 0.5;
            }
            if !ok(&next, &next_trig) {
                return Err(fail(
                    "no state with both track angles in (0, 90) degrees and the track rising \
                     from the end road wheels to the sprocket and the tensioning wheel",
                ));
            }
            let step = d_c.abs() / r + d_alpha.abs() + d_beta.abs();
            x = next;
            trig = next_trig;
            if step * lam < 1e-15 || (lam == 1.0 && step < 1e-9) {
                return Ok((x, trig));
            }
        }
        Err(fail("Newton iteration did not converge in 60 steps"))
    }

    /// The take-up of the general model: ΔAE at the tensioning-wheel side's compression
    /// `da_i`, ΔFJ at the sprocket side's `x.da`, ΔEF at the upper-run tension `t_u`.
    pub fn take_up_ends(&self, t_u: f64, da_i: f64, x: &SuspensionState, trig: &Trig) -> f64 {
        let t = self.t;
        let r = t.road_wheel_radius;
        let dae = wheel_length_drop(t.idler_height, da_i, r - t.idler_radius, &trig.b);
        let dfj = wheel_length_drop(self.d0, x.da, r - t.sprocket_radius, &trig.a);
        dae + dfj + self.ef_drop(t_u, x.dc)
    }

    /// The shortening ΔAE + ΔFJ + ΔEF of the track outside the wheel span (eqs 24, 29, 30,
    /// 36), each a difference from hard ground written without cancellation: the length
    /// gain it balances can be nanometres where the lengths are metres.
    pub fn take_up(&self, t0s: f64, x: &SuspensionState, trig: &Trig) -> f64 {
        let t = self.t;
        let r = t.road_wheel_radius;
        let dae = wheel_length_drop(t.idler_height, x.da, r - t.idler_radius, &trig.b);
        let dfj = wheel_length_drop(self.d0, x.da, r - t.sprocket_radius, &trig.a);
        dae + dfj + self.ef_drop(t0s, x.dc)
    }

    /// EF(T0, λ) − EF(T0s, λ with the last span shortened by Δc) (eq. 35), without
    /// cancellation.
    pub(crate) fn ef_drop(&self, t0s: f64, dc: f64) -> f64 {
        let t = self.t;
        let t0 = t.initial_tension;
        let rho = t.track_weight;
        if rho == 0.0 {
            return dc;
        }
        let c = rho / (2.0 * t.track_width);
        // x = c λ / T on hard ground and on the terrain; x0 − x1 = c λ (T0s − T0)/(T0 T0s)
        let rel = (t0s - t0) / (t0 * t0s);
        let tension_drop = |lam: f64| lam * sinhc_drop(c * lam / t0, c * lam / t0s, c * lam * rel);
        // the last span at T0s: (2bT/ρ)[sinh y − sinh(y − δ)] = Δc sinhc(δ/2) cosh(y − δ/2)
        let last = |lam: f64| {
            let (y, d) = (c * lam / t0s, c * dc / t0s);
            tension_drop(lam) + dc * (1.0 + sinhc_m1(0.5 * d)) * small_cosh(y - 0.5 * d)
        };
        self.over_spans(tension_drop, last)
    }

    /// d(take-up)/dT0s along the solution x(T0s) of the geometry (for Newton's Jacobian
    /// and the scale of the residual of (38)), and dx/dT0s (for the exact geometry; by
    /// differences for the linearized one).
    ///
    /// Exact geometry: dx/dT0s = −G_x⁻¹ G_T by implicit differentiation of (22, 23, 31, 32)
    /// at the converged state x; linearized: a central difference (the state is explicit).
    pub fn take_up_slope(
        &self,
        t0s: f64,
        geometry: Geometry,
        x: &SuspensionState,
        trig: &Trig,
    ) -> Result<(f64, [f64; 4])> {
        let t = self.t;
        if geometry == Geometry::Linearized {
            // central differences (the linearized state is explicit in T0s)
            let h = 1e-6 * t0s;
            let at = |tt: f64| -> Result<(f64, SuspensionState)> {
                let xs = self.solve(tt, geometry, None)?;
                Ok((self.take_up(tt, &xs, &self.trig(&xs)), xs))
            };
            let ((up, xp), (um, xm)) = (at(t0s + h)?, at(t0s - h)?);
            let d = |a: f64, b: f64| (a - b) / (2.0 * h);
            let rate = [
                d(xp.da, xm.da),
                d(xp.dc, xm.dc),
                d(xp.dalpha, xm.dalpha),
                d(xp.dbeta, xm.dbeta),
            ];
            return Ok((d(up, um), rate));
        }
        let b = t.track_width;
        let (_, j) = self.system(t0s, x, trig);
        let Trig { a: ta, b: tb } = *trig;
        let (sa, ca, sb, cb) = (ta.sin, ta.cos, tb.sin, tb.cos);
        let g_t = [
            -self.inv_ks * b * (sa + sb),
            -self.inv_kt * b * (1.0 + cb),
            0.0,
            0.0,
        ];
        let dx = j.solve(g_t).ok_or_else(|| Error::NoConvergence {
            iterations: 0,
            residual: f64::NAN,
            reason: format!("suspension geometry at track tension {t0s} kN/m: singular Jacobian"),
        })?;
        let (dda, ddc, dalpha, dbeta) = (-dx[0], -dx[1], -dx[2], -dx[3]);
        let r = t.road_wheel_radius;
        let a = t.idler_height - x.da;
        let d = self.d0 - x.da;
        let (di, ds) = (r - t.idler_radius, r - t.sprocket_radius);
        // AE(a, β), FJ(d, α) with a = a0 − Δa, d = d0 − Δa (eqs 25, 26)
        // (their first terms are wheel_distance with the roles of h and δ exchanged)
        let ae_beta = wheel_distance_dangle(di, a, sb, cb) + di;
        let fj_alpha = wheel_distance_dangle(ds, d, sa, ca) + ds;
        let d_ae = -dda / sb + ae_beta * dbeta;
        let d_fj = -dda / sa + fj_alpha * dalpha;
        // EF(T, Δc) (eq. 35): the last span is λ_m − Δc
        let ef_t = self.over_spans(
            |lam| catenary_length_dtension(t, t0s, lam),
            |lam| catenary_length_dtension(t, t0s, lam - x.dc),
        );
        let d_ef = ef_t - catenary_length_dspan(t, t0s, self.spans.last() - x.dc) * ddc;
        Ok((-(d_ae + d_fj + d_ef), [dda, ddc, dalpha, dbeta]))
    }
}

#[cfg(test)]
mod tests {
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
}
