//! The general model's Jacobian in closed form (docs/model.md §11.6) where every element
//! allows it — each span a valley under the static law with its halves modelled (C read
//! from ω or from an end's tangency), or on the surface (n < 1), each wheel on the track
//! and in the terrain, no belly, the paper's continuous tension — from each element's
//! derivatives in its own inputs and the chain rule through the residuals' assembly; the
//! suspension ends' four inputs by differences. Elsewhere the caller takes the difference
//! Jacobian.

use nalgebra::DMatrix;

use super::*;
use crate::numerics::pw;

/// A span's outputs that the residuals read, each with its derivatives in the span's
/// inputs (ln H, φL, φR, ω, s_L, s_R).
#[derive(Clone, Copy, Default)]
struct SpanD {
    f: [[f64; 6]; 3],
    h: [f64; 6],
    tan_l: [f64; 6],
    tan_r: [f64; 6],
    ln_t_l: [f64; 6],
    ln_t_r: [f64; 6],
    x_l: [f64; 6],
    x_r: [f64; 6],
    z_l: [f64; 6],
    z_r: [f64; 6],
    /// excess + arc growth
    growth: [f64; 6],
}

/// A wheel's wrap integrals' derivatives in (s, the angle of the span before it at this
/// wheel φR, the angle of the span after it φL).
#[derive(Clone, Copy, Default)]
struct WheelD {
    kf: [f64; 3],
    km: [f64; 3],
}

fn lin(a: f64, x: &[f64; 6], b: f64, y: &[f64; 6]) -> [f64; 6] {
    std::array::from_fn(|i| a * x[i] + b * y[i])
}

/// v times the unit vector of a span's input i (0 ln H, 1 φL, 2 φR, 3 ω, 4 s_L, 5 s_R).
fn unit(i: usize, v: f64) -> [f64; 6] {
    std::array::from_fn(|q| if q == i { v } else { 0.0 })
}

/// ∂/∂s at fixed z and ∂/∂z of [`wrap_moment`].
fn wrap_moment_d(r: f64, s: f64, z: f64, n: f64) -> (f64, f64) {
    let zc = z.max(0.0);
    let (sn, zn) = (pw(s, n), pw(zc, n));
    let (sp, zp) = (sn * s, zn * zc);
    let ds = (sp - (sp - zp) / (n + 1.0) + (r - s) * sn) / (r * r);
    let dz = -zn * (zc + r - s) / (r * r);
    (ds, dz)
}

impl GeneralProblem<'_> {
    /// Span j's derivatives at its base element `sp` (read in `mode`) with its halves'
    /// models `m`.
    fn span_d(&self, j: usize, sp: &Span, mode: SpanMode, m: &[HalfModel; 2]) -> SpanD {
        let (k, n) = (self.terrain.k, self.terrain.n);
        let np1 = n + 1.0;
        let r = self.track.road_wheel_radius;
        let gap = self.layout.stations[j + 1] - self.layout.stations[j];
        let (h, c, zl, zr) = (sp.h, sp.c, sp.z_l, sp.z_r);
        // on the surface (n < 1): C = 0 and ln q = −∞ throughout, ω the flat part's share
        // of the gap
        let surface = sp.regime == Regime::Surface;
        let (sl, cl) = sp.phi_l.sin_cos();
        let (sr, cr) = sp.phi_r.sin_cos();
        let (tl, tr) = (sp.tan_l, sp.tan_r);
        let a = (np1 * h / (2.0 * k)).sqrt();
        let a2 = a * a;
        let dzl = lin(1.0, &unit(1, -r * sl), 1.0, &unit(4, 1.0));
        let dzr = lin(1.0, &unit(2, -r * sr), 1.0, &unit(5, 1.0));
        let da = unit(0, 0.5 * a);
        let da2 = unit(0, a2);
        let dtl = unit(1, 1.0 + tl * tl);
        let dtr = unit(2, 1.0 + tr * tr);
        // C from ω: e^ω (z_L z_R)^((n+1)/2); from an anchor end's tangency: z^(n+1) − A² tan²φ
        // there; 0 on the surface
        let from_tangency = |t: f64, dt: &[f64; 6], z: f64, dz: &[f64; 6]| -> [f64; 6] {
            let dp = np1 * pw(z, np1) / z;
            std::array::from_fn(|q| dp * dz[q] - da2[q] * t * t - 2.0 * a2 * t * dt[q])
        };
        let dc: [f64; 6] = match mode {
            SpanMode::Surface => [0.0; 6],
            SpanMode::Left => from_tangency(tl, &dtl, zl, &dzl),
            SpanMode::Right => from_tangency(tr, &dtr, zr, &dzr),
            SpanMode::Omega => std::array::from_fn(|q| {
                c * (unit(3, 1.0)[q] + 0.5 * np1 * (dzl[q] / zl + dzr[q] / zr))
            }),
        };
        let tangency = |t: f64, dt: &[f64; 6], z: f64, dz: &[f64; 6]| -> [f64; 6] {
            let p = pw(z, np1);
            let num = a2 * t * t + c;
            std::array::from_fn(|q| {
                let dp = np1 * p / z * dz[q];
                let dnum = da2[q] * t * t + 2.0 * a2 * t * dt[q] + dc[q];
                dnum / p - num * dp / (p * p)
            })
        };
        // the other end's tangency relative to (A² tan²φ + |C| + z^(n+1)) (the
        // evaluation's `anchored`; C > 0 in a valley)
        let anchored = |t: f64, dt: &[f64; 6], z: f64, dz: &[f64; 6]| -> [f64; 6] {
            let p = pw(z, np1);
            let (num, den) = (a2 * t * t + c - p, a2 * t * t + c + p);
            std::array::from_fn(|q| {
                let dp = np1 * p / z * dz[q];
                let dt2 = da2[q] * t * t + 2.0 * a2 * t * dt[q];
                (dt2 + dc[q] - dp) / den - num * (dt2 + dc[q] + dp) / (den * den)
            })
        };
        // (read from an anchor end, the span's second residual is ω itself)
        let (f_a, f_b) = match mode {
            SpanMode::Left => (anchored(tr, &dtr, zr, &dzr), unit(3, 1.0)),
            SpanMode::Right => (anchored(tl, &dtl, zl, &dzl), unit(3, 1.0)),
            _ => (tangency(tl, &dtl, zl, &dzl), tangency(tr, &dtr, zr, &dzr)),
        };
        // a half at z: shape g = z^((1−n)/2) I(ln q), excess e = z Ê(ln q, c),
        // ln q = ln C/(n+1) − ln z, c = A / z^((n+1)/2)
        let half = |hm: &HalfModel, z: f64, dz: &[f64; 6]| -> (f64, [f64; 6], [f64; 6]) {
            let zf = pw(z, 0.5 * (1.0 - n));
            let g = zf * hm.i;
            let mut dg = [0.0; 6];
            let mut de = [0.0; 6];
            for q in 0..6 {
                let dlq = if surface {
                    0.0
                } else {
                    dc[q] / (c * np1) - dz[q] / z
                };
                let dcc = hm.cc * (da[q] / a - 0.5 * np1 * dz[q] / z);
                dg[q] = g * 0.5 * (1.0 - n) * dz[q] / z + zf * hm.i_lq * dlq;
                de[q] = hm.e * dz[q] + z * (hm.e_lq * dlq + hm.e_cc * dcc);
            }
            (g, dg, de)
        };
        let (gl, dgl, del) = half(&m[0], zl, &dzl);
        let (gr, dgr, der) = half(&m[1], zr, &dzr);
        let dx_l = unit(1, r * cl);
        let dx_r = unit(2, -r * cr);
        // (on the surface the flat part ω·gap adds to the extent)
        let d_flat = if surface { gap } else { 0.0 };
        let f_ext = std::array::from_fn(|q| {
            (da[q] * (gl + gr) + a * (dgl[q] + dgr[q]) - dx_r[q] + dx_l[q] + unit(3, d_flat)[q])
                / gap
        });
        let growth = std::array::from_fn(|q| {
            del[q] + der[q] + unit(1, r * (1.0 - cl))[q] + unit(2, r * (1.0 - cr))[q]
        });
        SpanD {
            f: [f_a, f_b, f_ext],
            h: unit(0, h),
            tan_l: dtl,
            tan_r: dtr,
            ln_t_l: lin(1.0, &unit(0, 1.0), 1.0, &unit(1, tl)),
            ln_t_r: lin(1.0, &unit(0, 1.0), 1.0, &unit(2, tr)),
            x_l: dx_l,
            x_r: dx_r,
            z_l: dzl,
            z_r: dzr,
            growth,
        }
    }

    /// Wheel i's derivatives at sinkage s (> 0) with the angles φR of the span before it
    /// and φL of the span after it (NaN at the end wheels' outer sides), from its element
    /// `w` at them (its φ_s, and the wrap integrals' derivatives in s it carries).
    fn wheel_d(&self, i: usize, s: f64, phi_before: f64, phi_after: f64, w: &WheelPart) -> WheelD {
        let n = self.terrain.n;
        let r = self.track.road_wheel_radius;
        let [dk2_before, dk2_after, dk3] = w.dk_ds;
        // ±K2 to the angle |φ| (clipped to φ_s): ∂/∂s (`ds`, the element's), ∂/∂φ
        let side = |phi: f64, ds: f64| -> (f64, f64) {
            let m = phi.abs().min(w.phi_s);
            let z = s - r * (1.0 - m.cos());
            let dphi = if phi.abs() < w.phi_s {
                pw(z.max(0.0), n) * phi.cos()
            } else {
                0.0
            };
            (ds * phi.signum(), dphi)
        };
        // the moment to the angle φ: W(z(φ)), z = s − r(1 − cos φ)
        let mom = |phi: f64| -> (f64, f64) {
            let z = s - r * (1.0 - phi.cos());
            let (ws, wz) = wrap_moment_d(r, s, z, n);
            (ws + wz, -wz * r * phi.sin())
        };
        let nw = self.wheels();
        let mut d = WheelD::default();
        // (an end wheel's outer wrap ends at φ_s, where z = 0 — or for s ≥ r at φ_s = π/2,
        // where z = s − r moves with s)
        let (ws, wz) = wrap_moment_d(r, s, (s - r).max(0.0), n);
        let outer = (dk3, ws + wz);
        if i > 0 {
            let (ks, kp) = side(phi_before, dk2_before);
            let (ms, mp) = mom(phi_before);
            d.kf[0] += ks;
            d.kf[1] += kp;
            d.km[0] -= ms;
            d.km[1] -= mp;
        } else {
            d.kf[0] += outer.0;
            d.km[0] -= outer.1;
        }
        if i < nw - 1 {
            let (ks, kp) = side(phi_after, dk2_after);
            let (ms, mp) = mom(phi_after);
            d.kf[0] += ks;
            d.kf[2] += kp;
            d.km[0] += ms;
            d.km[2] += mp;
        } else {
            d.kf[0] += outer.0;
            d.km[0] += outer.1;
        }
        d
    }

    /// Whether the closed form may apply in `modes` (no memory, no belly, the continuous
    /// tension, every wheel on the track); the elements at a point decide the rest (each
    /// span a valley, or on the surface).
    pub(super) fn closed_form_may_apply(&self, modes: &[SpanMode]) -> bool {
        self.layout.memory.is_none()
            && self.layout.belly.is_none()
            && !self.layout.exact_wraps
            && !self.off.iter().any(|&o| o)
            && modes.len() >= self.wheels() - 1
    }

    /// The Jacobian in closed form at the base `parts` (their halves' `models`; `f` their
    /// residuals at the length scale `scale`); None where an element does not allow it.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn jacobian_closed(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        parts: &Parts,
        models: &[Option<[HalfModel; 2]>],
        f: &DVector<f64>,
        ends_start: SuspensionState,
        scale: f64,
    ) -> Option<DMatrix<f64>> {
        let t = self.track;
        let nw = self.wheels();
        let ns = nw - 1;
        if !self.closed_form_may_apply(modes) || models.len() < ns {
            return None;
        }
        let mut spans = Vec::with_capacity(ns);
        for j in 0..ns {
            let (sp, _) = &parts.spans[j];
            let ok = match modes[j] {
                SpanMode::Surface => sp.regime == Regime::Surface,
                _ => sp.regime == Regime::Valley,
            };
            let m = models[j].as_ref().filter(|_| ok)?;
            spans.push(self.span_d(j, sp, modes[j], m));
        }
        let sink = &parts.sink;
        // (every wheel in the terrain, its element carrying its wrap's derivatives)
        if sink.iter().any(|&s| s.is_nan() || s <= 0.0)
            || parts.wheels.iter().any(|w| w.dk_ds[2].is_nan())
        {
            return None;
        }
        let sp = |j: usize| &parts.spans[j].0;
        let wheels: Vec<WheelD> = (0..nw)
            .map(|i| {
                let before = if i > 0 { sp(i - 1).phi_r } else { f64::NAN };
                let after = if i < ns { sp(i).phi_l } else { f64::NAN };
                self.wheel_d(i, sink[i], before, after, &parts.wheels[i])
            })
            .collect();
        // the ends by differences in (c0, cn, T_idler, slope)
        let xs = &self.layout.stations;
        let l = t.road_wheel_span;
        let e0 = &parts.ends;
        let c0 = parts.heave + parts.slope * (0.5 * l - xs[0]) - sink[0];
        let cn = parts.heave + parts.slope * (0.5 * l - xs[nw - 1]) - sink[nw - 1];
        let base_in = [c0, cn, e0.t_idl, parts.slope];
        let mut d_ends = [[0.0; 4]; 3]; // (sin αw, sin βw, take-up) × inputs
        for q in 0..4 {
            let hq = 1e-7 * (1.0 + base_in[q].abs());
            let mut v = base_in;
            let mut out = None;
            for step in [hq, -hq] {
                v[q] = base_in[q] + step;
                if let Some(p) = self.ends_at(v[0], v[1], v[2], v[3], Some(ends_start)) {
                    out = Some((p, step));
                    break;
                }
            }
            let (p, step) = out?;
            d_ends[0][q] = (p.sin_aw - e0.sin_aw) / step;
            d_ends[1][q] = (p.sin_bw - e0.sin_bw) / step;
            d_ends[2][q] = (p.take_up - e0.take_up) / step;
        }
        // the unknowns' columns
        let m = y.len();
        let base = 4 * ns;
        let (col_s, col_heave, col_slope) = (|i: usize| base + i, base + nw, base + nw + 1);
        let ds_dy: Vec<f64> = (0..nw)
            .map(|i| self.sinkage_scale() * y[base + i].cosh())
            .collect();
        let r = t.road_wheel_radius;
        // a span's local input q as (column, factor)
        let span_col = |j: usize, q: usize| -> (usize, f64) {
            match q {
                0..=3 => (4 * j + q, 1.0),
                4 => (col_s(j), ds_dy[j]),
                _ => (col_s(j + 1), ds_dy[j + 1]),
            }
        };
        let mut jac = DMatrix::zeros(m, m);
        let add_span = |jac: &mut DMatrix<f64>, row: usize, j: usize, d: &[f64; 6], w: f64| {
            for (q, &v) in d.iter().enumerate() {
                if v != 0.0 {
                    let (c, f) = span_col(j, q);
                    jac[(row, c)] += w * v * f;
                }
            }
        };
        // a wheel's local input (s, φR before, φL after) as (column, factor)
        let wheel_col = |i: usize, q: usize| -> Option<(usize, f64)> {
            match q {
                0 => Some((col_s(i), ds_dy[i])),
                1 => (i > 0).then(|| (4 * (i - 1) + 2, 1.0)),
                _ => (i < ns).then(|| (4 * i + 1, 1.0)),
            }
        };
        let add_wheel = |jac: &mut DMatrix<f64>, row: usize, i: usize, d: &[f64; 3], w: f64| {
            for (q, &v) in d.iter().enumerate() {
                if v != 0.0 {
                    if let Some((c, f)) = wheel_col(i, q) {
                        jac[(row, c)] += w * v * f;
                    }
                }
            }
        };
        // the ends' inputs (c0, cn, T_idler, slope) in the unknowns
        let add_ends = |jac: &mut DMatrix<f64>, row: usize, d: &[f64; 4], w: f64| {
            let tl = e0.t_idl; // T = exp(ln_t_r of the last span)
            let last = &spans[ns - 1];
            for (q, &v) in d.iter().enumerate() {
                if v == 0.0 {
                    continue;
                }
                let v = w * v;
                match q {
                    0 | 1 => {
                        let (i, x) = if q == 0 {
                            (0, xs[0])
                        } else {
                            (nw - 1, xs[nw - 1])
                        };
                        jac[(row, col_heave)] += v * r;
                        jac[(row, col_slope)] += v * (0.5 * l - x);
                        jac[(row, col_s(i))] -= v * ds_dy[i];
                    }
                    2 => {
                        for (p, &dv) in last.ln_t_r.iter().enumerate() {
                            if dv != 0.0 {
                                let (c, f) = span_col(ns - 1, p);
                                jac[(row, c)] += v * tl * dv * f;
                            }
                        }
                    }
                    _ => jac[(row, col_slope)] += v,
                }
            }
        };
        // span rows
        for (j, d) in spans.iter().enumerate() {
            for k in 0..3 {
                add_span(&mut jac, 3 * j + k, j, &d.f[k], 1.0);
            }
        }
        // tension continuity
        let fb = 3 * ns;
        for i in 1..ns {
            add_span(&mut jac, fb + i - 1, i - 1, &spans[i - 1].ln_t_r, 1.0);
            add_span(&mut jac, fb + i - 1, i, &spans[i].ln_t_l, -1.0);
        }
        // loads, reaction, moment
        let (b, k) = (t.track_width, self.terrain.k);
        let fw = fb + ns - 1;
        let half_w = 0.5 * t.weight;
        let (row_react, row_mom, row_len) = (fw + nw, fw + nw + 1, fw + nw + 2);
        let mom_scale = 1.0 / (half_w * l);
        let t_spr = sp(0).ln_t_l.exp();
        // d(load_i) into a scratch row, then the spring rows
        let mut load_rows = DMatrix::zeros(nw, m);
        for i in 0..nw {
            let wf = b * k * r;
            add_wheel(&mut load_rows, i, i, &wheels[i].kf, wf);
            add_wheel(&mut jac, row_react, i, &wheels[i].kf, wf / half_w);
            add_wheel(
                &mut jac,
                row_mom,
                i,
                &wheels[i].kf,
                wf * (xs[i] - self.x_g) * mom_scale,
            );
            add_wheel(
                &mut jac,
                row_mom,
                i,
                &wheels[i].km,
                b * k * r * r * mom_scale,
            );
            if i > 0 {
                let s = sp(i - 1);
                // b h tan φR
                let d = lin(b * s.tan_r, &spans[i - 1].h, b * s.h, &spans[i - 1].tan_r);
                add_span(&mut load_rows, i, i - 1, &d, 1.0);
            }
            if i < ns {
                let s = sp(i);
                let d = lin(b * s.tan_l, &spans[i].h, b * s.h, &spans[i].tan_l);
                add_span(&mut load_rows, i, i, &d, 1.0);
            }
            if i == 0 {
                // b T_spr sin αw, T_spr = exp(ln_t_l of span 0)
                add_span(
                    &mut load_rows,
                    0,
                    0,
                    &spans[0].ln_t_l,
                    b * t_spr * e0.sin_aw,
                );
                add_ends(&mut load_rows, 0, &d_ends[0], b * t_spr);
            }
            if i == nw - 1 {
                add_ends(&mut load_rows, i, &d_ends[1], b * e0.t_idl);
                let mut dt = [0.0; 4];
                dt[2] = b * e0.sin_bw;
                add_ends(&mut load_rows, i, &dt, 1.0);
            }
        }
        for (j, d) in spans.iter().enumerate() {
            let s = sp(j);
            let (tl, tr) = (s.tan_l, s.tan_r);
            let react: [f64; 6] = std::array::from_fn(|q| {
                b * (d.h[q] * (tl + tr) + s.h * (d.tan_l[q] + d.tan_r[q])) / half_w
            });
            add_span(&mut jac, row_react, j, &react, 1.0);
            let arm = tr * (s.x_r - self.x_g) + tl * (s.x_l - self.x_g) - (s.z_r - s.z_l);
            let mom: [f64; 6] = std::array::from_fn(|q| {
                let darm = d.tan_r[q] * (s.x_r - self.x_g)
                    + tr * d.x_r[q]
                    + d.tan_l[q] * (s.x_l - self.x_g)
                    + tl * d.x_l[q]
                    - (d.z_r[q] - d.z_l[q]);
                b * (d.h[q] * arm + s.h * darm) * mom_scale
            });
            add_span(&mut jac, row_mom, j, &mom, 1.0);
        }
        // spring rows: (compression − (load − F⁰)/k) / S(s)
        for i in 0..nw {
            let row = fw + i;
            let s = sink[i];
            let sc = (s * s + self.sinkage_scale().powi(2)).sqrt();
            let ki = self.layout.stiffness[i];
            let inv_k = if ki.is_finite() { 1.0 / ki } else { 0.0 };
            for c in 0..m {
                let dl = load_rows[(i, c)];
                if dl != 0.0 {
                    jac[(row, c)] -= inv_k * dl / sc;
                }
            }
            jac[(row, col_heave)] += r / sc;
            jac[(row, col_slope)] += (0.5 * l - xs[i]) / sc;
            // the compression's −s and the divisor's s
            jac[(row, col_s(i))] += (-1.0 / sc - f[row] * s / (sc * sc)) * ds_dy[i];
        }
        // the length: (Σ growth − chord − take-up) / scale
        for (j, d) in spans.iter().enumerate() {
            add_span(&mut jac, row_len, j, &d.growth, 1.0 / scale);
        }
        let dz = sink[nw - 1] - sink[0];
        let dd = cn - c0;
        let (rz, rd) = ((l * l + dz * dz).sqrt(), (l * l + dd * dd).sqrt());
        // chord = R(dz) − R(dd)
        let (gz, gd) = (-dz / rz / scale, dd / rd / scale);
        jac[(row_len, col_s(nw - 1))] += gz * ds_dy[nw - 1];
        jac[(row_len, col_s(0))] -= gz * ds_dy[0];
        // dd = cn − c0 = slope (x0 − x_{N−1}) − s_{N−1} + s_0
        jac[(row_len, col_slope)] += gd * (xs[0] - xs[nw - 1]);
        jac[(row_len, col_s(nw - 1))] -= gd * ds_dy[nw - 1];
        jac[(row_len, col_s(0))] += gd * ds_dy[0];
        add_ends(&mut jac, row_len, &d_ends[2], -1.0 / scale);
        jac.as_slice().iter().all(|v| v.is_finite()).then_some(jac)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::general::solve_general;
    use crate::general::tests::assert_central_differences;
    use crate::params::Terrain;
    use crate::presets::paper_vehicle;

    /// The closed-form Jacobian against central differences of whole evaluations, at
    /// solutions and at points off them (where the spring rows' divisor's derivative
    /// counts), over the five vehicles, terrains with n from 0.13 to 1.6 (below 1 with spans
    /// on the surface; soft ones with wheels sunk deeper than their radius) and CG offsets,
    /// spans read from ω and from an end's tangency.
    #[test]
    fn closed_form_jacobian_matches_central_differences() {
        let (mut checked, mut on_surface, mut anchored, mut buried) = (0, 0, 0, 0);
        for v in ["I", "II", "III", "IV", "V"] {
            let t = paper_vehicle(v).unwrap();
            for &(k, n) in &[
                (2000.0, 1.0),
                (1525.0, 0.7),
                (700.0, 0.5),
                (250.0, 1.6),
                (303.0, 1.2),
                (1575.0, 0.13),
                (1750.0, 0.2),
            ] {
                for &frac in &[-0.1, 0.0, 0.05, 0.12] {
                    let terrain = Terrain { k, n };
                    let layout = Layout::new(&t, frac * t.road_wheel_span, None, None).unwrap();
                    let Ok(sol) = solve_general(&t, &layout, terrain) else {
                        continue;
                    };
                    let p = GeneralProblem::new(&t, layout, terrain).unwrap();
                    let modes = &sol.modes;
                    // the solution, scaled, and moved by ~1 % unknown by unknown (each
                    // residual then off zero: a quotient's every term counts)
                    for shift in [0.0, 0.02, -0.01] {
                        let y = DVector::from_iterator(
                            sol.unknowns.len(),
                            sol.unknowns.iter().enumerate().map(|(i, v)| {
                                let wobble = if shift < 0.0 {
                                    (7.0 * i as f64).sin()
                                } else {
                                    1.0
                                };
                                v * (1.0 + shift * wobble) + 1e-3 * shift * wobble
                            }),
                        );
                        let Some(st) = p.evaluate(&y, modes, None) else {
                            continue;
                        };
                        let scale = st.length_scale;
                        let (parts, models) = p.parts_with(&y, modes, Some(st.ends), true).unwrap();
                        let f = p.terms(&parts, Some(scale)).f;
                        let Some(jac) =
                            p.jacobian_closed(&y, modes, &parts, &models, &f, st.ends, scale)
                        else {
                            continue;
                        };
                        let what = format!("{v} k {k} n {n} cg {frac} L shift {shift}");
                        assert_central_differences(&p, &y, modes, &st, &jac, 1e-7, 1e-5, &what);
                        checked += 1;
                        if modes.contains(&SpanMode::Surface) {
                            on_surface += 1;
                        }
                        if modes
                            .iter()
                            .any(|&m| m == SpanMode::Left || m == SpanMode::Right)
                        {
                            anchored += 1;
                        }
                        if parts.sink.iter().any(|&s| s >= t.road_wheel_radius) {
                            buried += 1;
                        }
                    }
                }
            }
        }
        assert!(checked >= 40, "only {checked} states in closed form");
        assert!(
            on_surface >= 20,
            "only {on_surface} states with spans on the surface"
        );
        assert!(
            anchored >= 20,
            "only {anchored} states with spans read from an end's tangency"
        );
        assert!(
            buried >= 4,
            "only {buried} states with a wheel deeper than its radius"
        );
    }
}
