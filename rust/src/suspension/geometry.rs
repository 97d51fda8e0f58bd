//! The suspension's state and its geometry solve: hard ground, the exact (22, 23, 31, 32)
//! and linearized (46–57) geometry, the tension limit, the general model's ends.

use super::*;
use crate::error::{Error, Result};
use crate::numerics::{sinhc_drop, sinhc_m1, small_cosh};
use crate::params::{Geometry, TrackSystem};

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
    pub(super) fn over_spans(&self, f: impl Fn(f64) -> f64, g: impl Fn(f64) -> f64) -> f64 {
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
    pub(super) fn system(
        &self,
        t0s: f64,
        x: &SuspensionState,
        trig: &Trig,
    ) -> ([f64; 4], GeometryJacobian) {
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
    pub(super) fn admissible(&self, x: &SuspensionState, trig: &Trig) -> bool {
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
