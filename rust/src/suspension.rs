//! Springs, tensioner and the geometry of the suspended track (MODEL.md §4, eqs 22–36).

use crate::error::{Error, Result};
use crate::params::{Geometry, TrackSystem};

/// c(a, β): horizontal distance road-wheel centre → tensioning-wheel centre (eq. 27).
#[inline]
pub fn idler_distance(t: &TrackSystem, a: f64, beta: f64) -> f64 {
    let (sb, cb) = beta.sin_cos();
    wheel_distance(a, t.road_wheel_radius - t.idler_radius, sb, cb)
}

/// e(d, α): horizontal distance road-wheel centre → sprocket centre (eq. 28).
#[inline]
pub fn sprocket_distance(t: &TrackSystem, d: f64, alpha: f64) -> f64 {
    let (sa, ca) = alpha.sin_cos();
    wheel_distance(d, t.road_wheel_radius - t.sprocket_radius, sa, ca)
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

/// AE(a, β): track length from the bottom of the end road wheel to the top of the
/// tensioning wheel (eq. 25).
#[inline]
pub fn length_ae(t: &TrackSystem, a: f64, beta: f64) -> f64 {
    let (sb, cb) = beta.sin_cos();
    length_ae_trig(t, a, beta, sb, cb)
}

/// [`length_ae`] given sin β and cos β.
#[inline]
fn length_ae_trig(t: &TrackSystem, a: f64, beta: f64, sb: f64, cb: f64) -> f64 {
    let r = t.road_wheel_radius;
    let rt = t.idler_radius;
    (a + (r - rt) * cb) / sb + r * beta + rt * (std::f64::consts::PI - beta)
}

/// FJ(d, α): the same on the sprocket side (eq. 26).
#[inline]
pub fn length_fj(t: &TrackSystem, d: f64, alpha: f64) -> f64 {
    let (sa, ca) = alpha.sin_cos();
    length_fj_trig(t, d, alpha, sa, ca)
}

/// [`length_fj`] given sin α and cos α.
#[inline]
fn length_fj_trig(t: &TrackSystem, d: f64, alpha: f64, sa: f64, ca: f64) -> f64 {
    let r = t.road_wheel_radius;
    let rs = t.sprocket_radius;
    (d + (r - rs) * ca) / sa + r * alpha + rs * (std::f64::consts::PI - alpha)
}

/// sin and cos of a suspension state's angles α and β, worked out once for the take-up,
/// its slope and the geometry's Jacobian at that state.
#[derive(Debug, Clone, Copy)]
pub struct Trig {
    sa: f64,
    ca: f64,
    sb: f64,
    cb: f64,
}

impl Trig {
    pub fn of(x: &SuspensionState) -> Self {
        let (sa, ca) = x.alpha.sin_cos();
        let (sb, cb) = x.beta.sin_cos();
        Trig { sa, ca, sb, cb }
    }
}

/// sinh(x)/x.
#[inline]
fn sinhc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 + x * x / 6.0
    } else {
        x.sinh() / x
    }
}

/// Length of one catenary span of horizontal extent λ under tension T (per unit width)
/// (eq. 34): (2bT/ρ) sinh(ρλ/(2bT)).
#[inline]
pub fn catenary_length(t: &TrackSystem, tension: f64, lambda: f64) -> f64 {
    lambda * sinhc(t.track_weight * lambda / (2.0 * t.track_width * tension))
}

/// ∂/∂T of [`catenary_length`]: (λ/T)(sinh x − x cosh x)/x with x = ρλ/(2bT).
#[inline]
fn catenary_length_dtension(t: &TrackSystem, tension: f64, lambda: f64) -> f64 {
    let x = t.track_weight * lambda / (2.0 * t.track_width * tension);
    let g = if x.abs() < 0.1 {
        // −x²/3 − x⁴/30 − x⁶/840 − x⁸/45360
        let x2 = x * x;
        -x2 * (1.0 / 3.0 + x2 * (1.0 / 30.0 + x2 * (1.0 / 840.0 + x2 / 45_360.0)))
    } else {
        (x.sinh() - x * x.cosh()) / x
    };
    lambda / tension * g
}

/// ∂/∂λ of [`catenary_length`]: cosh(ρλ/(2bT)).
#[inline]
fn catenary_length_dspan(t: &TrackSystem, tension: f64, lambda: f64) -> f64 {
    (t.track_weight * lambda / (2.0 * t.track_width * tension)).cosh()
}

/// The m + 1 upper-run spans λ_i (given, or the default of MODEL.md §4).
pub fn upper_spans(t: &TrackSystem) -> Vec<f64> {
    let d0 = t.idler_height + t.idler_radius - t.sprocket_radius;
    spans_with(
        t,
        idler_distance(t, t.idler_height, t.idler_angle),
        sprocket_distance(t, d0, t.sprocket_angle),
    )
}

/// [`upper_spans`] given the hard-ground distances c(a0, β0) and e(d0, α0).
fn spans_with(t: &TrackSystem, c0: f64, e0: f64) -> Vec<f64> {
    match &t.upper_spans {
        Some(v) => v.clone(),
        None => {
            let m1 = t.rollers as usize + 1;
            vec![(t.road_wheel_span + c0 + e0) / m1 as f64; m1]
        }
    }
}

/// Upper-run length EF (eq. 35) with the last span shortened by `dc`.
pub fn length_ef(t: &TrackSystem, spans: &[f64], tension: f64, dc: f64) -> f64 {
    let last = spans.len() - 1;
    spans
        .iter()
        .enumerate()
        .map(|(i, &lam)| catenary_length(t, tension, if i == last { lam - dc } else { lam }))
        .sum()
}

/// The Jacobian of (22, 23, 31, 32) in (Δa, Δc, α, β): ones on the diagonal of the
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

/// The loaded state of the suspension for a given span tension T0s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuspensionState {
    /// Δa, additional suspension compression, m.
    pub da: f64,
    /// Δc, additional tensioner compression, m.
    pub dc: f64,
    /// α, track angle on the sprocket side, rad.
    pub alpha: f64,
    /// β, track angle on the tensioning-wheel side, rad.
    pub beta: f64,
}

/// Hard-ground quantities that every evaluation needs, computed once per track system.
#[derive(Debug, Clone)]
pub struct Suspension<'a> {
    pub t: &'a TrackSystem,
    pub d0: f64,
    pub c0: f64,
    pub e0: f64,
    pub s0: f64,
    pub cb0: f64,
    pub inv_ks: f64,
    pub inv_kt: f64,
    pub spans: Vec<f64>,
    pub ae0: f64,
    pub fj0: f64,
    pub ef0: f64,
    /// Whether the spans before the last are all equal.
    equal_head: bool,
}

impl<'a> Suspension<'a> {
    pub fn new(t: &'a TrackSystem) -> Self {
        let d0 = t.idler_height + t.idler_radius - t.sprocket_radius;
        let c0 = idler_distance(t, t.idler_height, t.idler_angle);
        let e0 = sprocket_distance(t, d0, t.sprocket_angle);
        let spans = spans_with(t, c0, e0);
        let ef0 = length_ef(t, &spans, t.initial_tension, 0.0);
        let equal_head = spans[..spans.len() - 1].windows(2).all(|w| w[0] == w[1]);
        Suspension {
            t,
            d0,
            c0,
            e0,
            s0: t.sprocket_angle.sin() + t.idler_angle.sin(),
            cb0: 1.0 + t.idler_angle.cos(),
            inv_ks: 1.0 / t.suspension_stiffness,
            inv_kt: 1.0 / t.tensioner_stiffness,
            spans,
            ae0: length_ae(t, t.idler_height, t.idler_angle),
            fj0: length_fj(t, d0, t.sprocket_angle),
            ef0,
            equal_head,
        }
    }

    /// Σ f(λ_i) over the upper-run spans with the last shortened by `dc` (eq. 35); equal
    /// spans before the last (the default) are counted, not summed one by one.
    fn over_spans(&self, dc: f64, f: impl Fn(f64) -> f64) -> f64 {
        let (head, last) = self.spans.split_at(self.spans.len() - 1);
        let tail = f(last[0] - dc);
        match head.first() {
            Some(&lam) if self.equal_head => head.len() as f64 * f(lam) + tail,
            _ => head.iter().map(|&lam| f(lam)).sum::<f64>() + tail,
        }
    }

    /// The hard-ground state (T0s = T0).
    pub fn hard_ground(&self) -> SuspensionState {
        SuspensionState {
            da: 0.0,
            dc: 0.0,
            alpha: self.t.sprocket_angle,
            beta: self.t.idler_angle,
        }
    }

    /// Residuals of (22), (23), (31), (32) and their Jacobian in (Δa, Δc, α, β).
    fn system(&self, t0s: f64, x: &SuspensionState) -> ([f64; 4], GeometryJacobian) {
        self.system_trig(t0s, x, &Trig::of(x))
    }

    /// [`Suspension::system`] given the angles' sines and cosines.
    fn system_trig(
        &self,
        t0s: f64,
        x: &SuspensionState,
        trig: &Trig,
    ) -> ([f64; 4], GeometryJacobian) {
        let t = self.t;
        let b = t.track_width;
        let t0 = t.initial_tension;
        let a = t.idler_height - x.da;
        let d = self.d0 - x.da;
        let Trig { sa, ca, sb, cb } = *trig;
        let r = t.road_wheel_radius;
        let (di, ds) = (r - t.idler_radius, r - t.sprocket_radius);
        let f = [
            x.da - self.inv_ks * b * (t0s * (sa + sb) - t0 * self.s0),
            x.dc - self.inv_kt * b * (t0s * (1.0 + cb) - t0 * self.cb0),
            x.dc - self.c0 + wheel_distance(a, di, sb, cb),
            wheel_distance(d, ds, sa, ca) - self.e0,
        ];
        let j = GeometryJacobian {
            j02: -self.inv_ks * b * t0s * ca,
            j03: -self.inv_ks * b * t0s * cb,
            j13: self.inv_kt * b * t0s * sb,
            j20: -cb / sb,
            j23: wheel_distance_dangle(a, di, sb, cb),
            j30: -ca / sa,
            j32: wheel_distance_dangle(d, ds, sa, ca),
        };
        (f, j)
    }

    /// Solve (22, 23, 31, 32) for the state at span tension `t0s` (kN/m).
    pub fn solve(
        &self,
        t0s: f64,
        geometry: Geometry,
        start: Option<SuspensionState>,
    ) -> Result<SuspensionState> {
        let fail = |why: &str| Error::NoConvergence {
            iterations: 0,
            residual: f64::NAN,
            reason: format!("suspension geometry at track tension {t0s} kN/m: {why}"),
        };
        let valid = |x: &SuspensionState| {
            x.alpha > 0.0
                && x.alpha < std::f64::consts::FRAC_PI_2
                && x.beta > 0.0
                && x.beta < std::f64::consts::FRAC_PI_2
                && x.da < self.t.idler_height
                && x.da.is_finite()
                && x.dc.is_finite()
        };
        match geometry {
            Geometry::Linearized => {
                // one Newton step from the hard-ground state = first order in δα, δβ, Δa
                let x0 = self.hard_ground();
                let (f, j) = self.system(t0s, &x0);
                let dx = j.solve(f).ok_or_else(|| fail("singular linearization"))?;
                let alpha = x0.alpha - dx[2];
                let beta = x0.beta - dx[3];
                let t = self.t;
                let b = t.track_width;
                // (56), (57): Δa and Δc from (22), (23) with the updated angles
                let x = SuspensionState {
                    da: self.inv_ks
                        * b
                        * (t0s * (alpha.sin() + beta.sin()) - t.initial_tension * self.s0),
                    dc: self.inv_kt * b * (t0s * (1.0 + beta.cos()) - t.initial_tension * self.cb0),
                    alpha,
                    beta,
                };
                if valid(&x) {
                    Ok(x)
                } else {
                    Err(fail("angles leave (0, 90) degrees"))
                }
            }
            Geometry::Exact => {
                let mut x = match start {
                    Some(s) if valid(&s) => s,
                    _ => self.hard_ground(),
                };
                for _ in 0..60 {
                    let (f, j) = self.system(t0s, &x);
                    let dx = j.solve(f).ok_or_else(|| fail("singular Jacobian"))?;
                    let mut lam = 1.0;
                    let mut next;
                    loop {
                        next = SuspensionState {
                            da: x.da - lam * dx[0],
                            dc: x.dc - lam * dx[1],
                            alpha: x.alpha - lam * dx[2],
                            beta: x.beta - lam * dx[3],
                        };
                        if valid(&next) || lam < 1e-6 {
                            break;
                        }
                        lam *= 0.5;
                    }
                    if !valid(&next) {
                        return Err(fail("angles leave (0, 90) degrees"));
                    }
                    let step = (dx[0].abs() + dx[1].abs()) / self.t.road_wheel_radius
                        + dx[2].abs()
                        + dx[3].abs();
                    x = next;
                    // a full step this small leaves an error of order step² (quadratic
                    // convergence): round-off
                    if step * lam < 1e-15 || (lam == 1.0 && step < 1e-9) {
                        return Ok(x);
                    }
                }
                Err(fail("Newton iteration did not converge in 60 steps"))
            }
        }
    }

    /// The size of the lengths the take-up is a difference of (AE + FJ + EF on hard
    /// ground): the take-up is known to about ε times this.
    pub fn take_up_scale(&self) -> f64 {
        self.ae0.abs() + self.fj0.abs() + self.ef0.abs()
    }

    /// The shortening ΔAE + ΔFJ + ΔEF of the track outside the wheel span (eqs 24, 29, 30, 36).
    pub fn take_up(&self, t0s: f64, x: &SuspensionState) -> f64 {
        self.take_up_trig(t0s, x, &Trig::of(x))
    }

    /// [`Suspension::take_up`] given the angles' sines and cosines.
    pub fn take_up_trig(&self, t0s: f64, x: &SuspensionState, trig: &Trig) -> f64 {
        let t = self.t;
        let a = t.idler_height - x.da;
        let d = self.d0 - x.da;
        let dae = self.ae0 - length_ae_trig(t, a, x.beta, trig.sb, trig.cb);
        let dfj = self.fj0 - length_fj_trig(t, d, x.alpha, trig.sa, trig.ca);
        let def = self.ef0 - self.over_spans(x.dc, |lam| catenary_length(t, t0s, lam));
        dae + dfj + def
    }

    /// d(take-up)/dT0s along the solution x(T0s) of the geometry (for Newton's Jacobian),
    /// and dx/dT0s (for the exact geometry; zero for the linearized one).
    ///
    /// Exact geometry: dx/dT0s = −G_x⁻¹ G_T by implicit differentiation of (22, 23, 31, 32)
    /// at the converged state x; linearized: a central difference (the state is explicit).
    pub fn take_up_slope(
        &self,
        t0s: f64,
        geometry: Geometry,
        x: &SuspensionState,
    ) -> Result<(f64, [f64; 4])> {
        self.take_up_slope_trig(t0s, geometry, x, &Trig::of(x))
    }

    /// [`Suspension::take_up_slope`] given the angles' sines and cosines.
    pub fn take_up_slope_trig(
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
                Ok((self.take_up(tt, &xs), xs))
            };
            let ((up, xp), (um, xm)) = (at(t0s + h)?, at(t0s - h)?);
            let d = |a: f64, b: f64| (a - b) / (2.0 * h);
            let rate = [
                d(xp.da, xm.da),
                d(xp.dc, xm.dc),
                d(xp.alpha, xm.alpha),
                d(xp.beta, xm.beta),
            ];
            return Ok((d(up, um), rate));
        }
        let b = t.track_width;
        let (_, j) = self.system_trig(t0s, x, trig);
        let Trig { sa, ca, sb, cb } = *trig;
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
        let ef_t = self.over_spans(x.dc, |lam| catenary_length_dtension(t, t0s, lam));
        let last = self.spans.len() - 1;
        let d_ef = ef_t - catenary_length_dspan(t, t0s, self.spans[last] - x.dc) * ddc;
        Ok((-(d_ae + d_fj + d_ef), [dda, ddc, dalpha, dbeta]))
    }

    /// Residuals of (22), (23), (31), (32) (for checks).
    pub fn residuals(&self, t0s: f64, x: &SuspensionState) -> [f64; 4] {
        self.system(t0s, x).0
    }
}

#[cfg(test)]
mod tests {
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
                alpha: t.sprocket_angle * 0.9,
                beta: t.idler_angle * 1.1,
            };
            let t0s = 1.5 * t.initial_tension;
            let (f, j) = s.system(t0s, &x);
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
                    let mut y = [x.da, x.dc, x.alpha, x.beta];
                    y[col] += d;
                    let st = SuspensionState {
                        da: y[0],
                        dc: y[1],
                        alpha: y[2],
                        beta: y[3],
                    };
                    s.system(t0s, &st).0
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
                    let (slope, rate) = s.take_up_slope(t0s, geometry, &x).unwrap();
                    let h = 1e-4 * t0s;
                    let at = |tt: f64| s.take_up(tt, &s.solve(tt, geometry, None).unwrap());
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
                        let fd_alpha = (xp.alpha - xm.alpha) / (2.0 * h);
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
}
