//! The general problem: its unknowns, the elements of its residuals (spans, wraps, the
//! suspension ends) and their assembly, and the span modes that read the unknowns.

use nalgebra::DVector;

use super::*;
use crate::error::Result;
use crate::numerics::{asinh_fast, pw, sinh_fast, x_minus_sin};
use crate::params::{Terrain, TrackSystem};
use crate::section::Wheel;
use crate::solve::{self};
use crate::suspension::{Suspension, SuspensionState};

/// The general problem: a track system, its layout, a terrain, and what every evaluation
/// needs computed once.
pub struct GeneralProblem<'a> {
    pub track: &'a TrackSystem,
    pub layout: Layout,
    pub terrain: Terrain,
    susp: Suspension<'a>,
    /// Hard-ground spring forces F_i⁰, kN per track.
    pub(super) f0: Vec<f64>,
    /// x_G = L/2 − cg_offset, m.
    pub(super) x_g: f64,
    /// The scale of the wheel-sinkage unknowns: s_i = s_ref sinh(y_i) (like ln s above a
    /// few s_ref, linear through 0 where a wheel rises out of the terrain), m.
    s_ref: f64,
    /// The wheels off the track (docs/model.md §11.7): each hangs at its spring's length
    /// at zero force, the track passing straight beneath it; its unknown is then the
    /// sinkage of a virtual wheel of its radius at its station, tangent to the track from
    /// above, whose wrap carries nothing and transmits no force.
    pub(super) off: Vec<bool>,
}

/// The unknowns of a layout of `wheels` road wheels read in the sinkage scale `from` (m)
/// re-read in the scale `to`: the same sinkages.
pub fn rescale_sinkages(y: &mut DVector<f64>, wheels: usize, from: f64, to: f64) {
    if from == to {
        return;
    }
    let base = 4 * (wheels - 1);
    for i in 0..wheels {
        y[base + i] = asinh_fast(from * sinh_fast(y[base + i]) / to);
    }
}

/// The largest hull slope (tan of its pitch, 26.6°) the model evaluates: far past where its
/// vertical reactions and small track slopes hold (the outputs warn from a 20° track slope).
pub const SLOPE_LIMIT: f64 = 0.5;

/// The scale of a general problem's sinkage unknowns, m: a twentieth of the sinkage of the
/// weight spread evenly over b × L (within 1e-9 r … 0.05 r).
pub fn sinkage_scale(track: &TrackSystem, terrain: Terrain) -> f64 {
    let b_l = track.track_width * track.road_wheel_span;
    let s_flat = (0.5 * track.weight / (b_l * terrain.k)).powf(1.0 / terrain.n);
    let r = track.road_wheel_radius;
    (0.05 * s_flat).clamp(1e-9 * r, 0.05 * r)
}

/// The hard-ground spring forces at the stations `xs` with the CG at `x_g` (m from the
/// first wheel), kN per track: linear in the station, fixed by the terrain carrying the
/// weight with its resultant under the CG; the end wheels also carry the pulls of the runs
/// to the sprocket and idler (docs/model.md §11.2).
pub(super) fn hard_ground_forces(track: &TrackSystem, xs: &[f64], x_g: f64) -> Vec<f64> {
    let n = xs.len();
    let l = track.road_wheel_span;
    let b = track.track_width;
    let t0 = track.initial_tension;
    let (pa, pb) = (
        b * t0 * track.sprocket_angle.sin(),
        b * t0 * track.idler_angle.sin(),
    );
    let sum = 0.5 * track.weight + pa + pb;
    let mom = -pa * x_g + pb * (l - x_g);
    let mean = xs.iter().sum::<f64>() / n as f64;
    let sxx: f64 = xs.iter().map(|x| (x - mean) * (x - mean)).sum();
    let f0c = sum / n as f64;
    let f1 = (mom - f0c * n as f64 * (mean - x_g)) / sxx;
    xs.iter().map(|x| f0c + f1 * (x - mean)).collect()
}

/// The track's angle at wheel i off the track (rad; only its cosine is read): the junction
/// angle of the span after it, or of the span before it at the last wheel (a virtual wheel
/// passes the track on without a kink).
fn track_angle_at(i: usize, spans: &[(Span, [f64; 3])]) -> f64 {
    match spans.get(i) {
        Some((sp, _)) => sp.phi_l,
        None => spans[i - 1].0.phi_r,
    }
}

/// Number of unknowns for N wheels: 4(N−1) + N + 2.
pub fn unknown_count(wheels: usize) -> usize {
    5 * wheels - 2
}

impl<'a> GeneralProblem<'a> {
    pub fn new(track: &'a TrackSystem, layout: Layout, terrain: Terrain) -> Result<Self> {
        track.validate()?;
        Self::of_valid(track, layout, terrain)
    }

    /// [`GeneralProblem::new`] for a track system its caller has validated (a sweep's
    /// points along k or n share one: validating it again solves its hard-ground geometry
    /// again).
    pub(crate) fn of_valid(
        track: &'a TrackSystem,
        layout: Layout,
        terrain: Terrain,
    ) -> Result<Self> {
        debug_assert!(track.validate().is_ok());
        terrain.validate()?;
        let susp = Suspension::new(track);
        let x_g = 0.5 * track.road_wheel_span - layout.cg_offset;
        let layout_wheels = layout.stations.len();
        let f0 = hard_ground_forces(track, &layout.stations, x_g);
        let s_ref = sinkage_scale(track, terrain);
        Ok(GeneralProblem {
            track,
            layout,
            terrain,
            susp,
            off: vec![false; layout_wheels],
            f0,
            x_g,
            s_ref,
        })
    }

    /// The same problem with the wheels `off` off the track.
    pub fn with_off(mut self, off: &[bool]) -> Self {
        self.off = off.to_vec();
        self
    }

    /// The wheel sinkage an unknown stands for, m.
    #[inline]
    pub(super) fn sink_of(&self, y: f64) -> f64 {
        self.s_ref * sinh_fast(y)
    }

    /// The scale of this problem's sinkage unknowns, m (it follows the terrain's k).
    pub fn sinkage_scale(&self) -> f64 {
        self.s_ref
    }

    /// Unknowns of a problem whose sinkage scale was `from` (m) re-read in this one's: the
    /// same sinkages (a sweep's neighbours have other k, so other scales).
    pub fn rescale_sinkage(&self, y: &mut DVector<f64>, from: f64) {
        rescale_sinkages(y, self.wheels(), from, self.s_ref);
    }

    /// The unknown of a wheel sinkage s (m).
    #[inline]
    pub(super) fn unknown_of_sink(&self, s: f64) -> f64 {
        asinh_fast(s / self.s_ref)
    }

    /// ds/dy at a wheel sinkage s: what the spring balance's residual is relative to.
    #[inline]
    fn sink_scale(&self, s: f64) -> f64 {
        (s * s + self.s_ref * self.s_ref).sqrt()
    }

    pub(super) fn wheels(&self) -> usize {
        self.track.road_wheels as usize
    }

    /// Evaluate everything at the unknowns y; None outside the model's domain.
    pub fn evaluate(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        ends_start: Option<SuspensionState>,
    ) -> Option<GeneralState> {
        self.evaluate_with(y, modes, ends_start, None)
    }

    /// [`GeneralProblem::evaluate`] with the length balance's scale given (Newton keeps it
    /// fixed within a run: the zero set is the same, and it saves a geometry solve per
    /// evaluation) or computed (None).
    pub(super) fn evaluate_with(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        ends_start: Option<SuspensionState>,
        length_scale: Option<f64>,
    ) -> Option<GeneralState> {
        let parts = self.parts(y, modes, ends_start)?;
        Some(self.state_of(self.evaluation(parts, length_scale)))
    }

    /// The wheel sinkages of the unknowns y, m.
    pub(super) fn sinks_of(&self, y: &DVector<f64>) -> Vec<f64> {
        let nw = self.wheels();
        let base = 4 * (nw - 1);
        (0..nw).map(|i| self.sink_of(y[base + i])).collect()
    }

    /// The wheel sinkages, hull heave and slope of the unknowns; None if not finite.
    pub(super) fn hull_unknowns(&self, y: &DVector<f64>) -> Option<(Vec<f64>, f64, f64)> {
        let nw = self.wheels();
        let base = 4 * (nw - 1);
        if y.as_slice().iter().any(|v| !v.is_finite()) {
            return None;
        }
        let slope = y[base + nw + 1];
        if slope.abs() > SLOPE_LIMIT {
            return None;
        }
        Some((
            self.sinks_of(y),
            y[base + nw] * self.track.road_wheel_radius,
            slope,
        ))
    }

    /// Every element of one evaluation (spans, wheels, the suspension ends) at y; under the
    /// terrain's memory the laws first (from the wraps' largest sinkages), each span and
    /// wrap under its own.
    pub(super) fn parts(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        ends_start: Option<SuspensionState>,
    ) -> Option<Parts> {
        self.parts_with(y, modes, ends_start, false).map(|(p, _)| p)
    }

    /// [`GeneralProblem::parts`], with each span's valley halves' models where `record`
    /// (a Jacobian's base: its columns read them, [`Halves::Read`]); None for a span of
    /// another regime or under a law with memory.
    pub(super) fn parts_with(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        ends_start: Option<SuspensionState>,
        record: bool,
    ) -> Option<(Parts, Vec<Option<[HalfModel; 2]>>)> {
        let ns = self.wheels() - 1;
        let (sink, heave, slope) = self.hull_unknowns(y)?;
        let laws = self.layout.memory.map(|m| self.laws(y, &sink, &m));
        let mut models = Vec::new();
        let mut spans = Vec::with_capacity(ns);
        for (j, &mode) in modes.iter().take(ns).enumerate() {
            spans.push(match &laws {
                Some(l) if !l.spans[j].is_virgin() => {
                    if record {
                        models.push(None);
                    }
                    self.memory_span(j, y, &sink, mode, l.spans[j])?
                }
                _ if record => {
                    let kept = std::cell::Cell::new([None, None]);
                    let out = self.span_element_with(j, y, &sink, mode, Halves::Record(&kept))?;
                    models.push(match kept.get() {
                        [Some(a), Some(b)] => Some([a, b]),
                        _ => None,
                    });
                    out
                }
                _ => self.span_element(j, y, &sink, mode)?,
            });
        }
        let wheels = sink
            .iter()
            .enumerate()
            .map(|(i, &s)| match &laws {
                Some(l) => self.memory_wheel(i, s, &spans, l.wheels[i]),
                None => self.wheel_element(i, s, &spans),
            })
            .collect::<Option<Vec<_>>>()?;
        let ends = self.ends_element(&sink, heave, slope, &spans, &wheels, ends_start)?;
        let parts = Parts {
            laws: laws.map_or_else(Vec::new, |l| l.wheels),
            spans,
            wheels,
            ends,
            sink,
            heave,
            slope,
        };
        Some((parts, models))
    }

    /// Span j: its shape and its three residuals (two tangencies, the extent).
    /// [`GeneralProblem::span_element`] through a memo of the element's inputs (its four
    /// unknowns, end sinkages, spacing and mode): spans alike — every span of the periodic
    /// start a cold solve begins from — are computed once a Jacobian, the copies moved to
    /// their stations; a span whose valley halves the memo models is read from them.
    pub(super) fn span_element_memo(
        &self,
        j: usize,
        y: &DVector<f64>,
        sink: &[f64],
        mode: SpanMode,
        memo: &mut SpanMemo,
    ) -> Option<(Span, [f64; 3])> {
        if let Some(Some(m)) = memo.models.get(j) {
            return self.span_element_with(j, y, sink, mode, Halves::Read(m));
        }
        let xs = &self.layout.stations;
        let key = SpanKey {
            mode,
            bits: [
                y[4 * j].to_bits(),
                y[4 * j + 1].to_bits(),
                y[4 * j + 2].to_bits(),
                y[4 * j + 3].to_bits(),
                sink[j].to_bits(),
                sink[j + 1].to_bits(),
                (xs[j + 1] - xs[j]).to_bits(),
            ],
        };
        if let Some((_, (span, f), x0)) = memo.spans.iter().find(|(k, _, _)| *k == key) {
            let shift = xs[j] - x0;
            let mut span = *span;
            span.x_l += shift;
            span.x_r += shift;
            return Some((span, *f));
        }
        let out = self.span_element(j, y, sink, mode)?;
        memo.spans.push((key, out, xs[j]));
        Some(out)
    }

    pub(super) fn span_element(
        &self,
        j: usize,
        y: &DVector<f64>,
        sink: &[f64],
        mode: SpanMode,
    ) -> Option<(Span, [f64; 3])> {
        self.span_element_with(j, y, sink, mode, Halves::Integrate)
    }

    /// [`GeneralProblem::span_element`] with its valley halves integrated, read from their
    /// models or recorded as `halves` says.
    pub(super) fn span_element_with(
        &self,
        j: usize,
        y: &DVector<f64>,
        sink: &[f64],
        mode: SpanMode,
        halves: Halves,
    ) -> Option<(Span, [f64; 3])> {
        let (k, n) = (self.terrain.k, self.terrain.n);
        let np1 = n + 1.0;
        let r = self.track.road_wheel_radius;
        let xs = &self.layout.stations;
        let h = y[4 * j].exp();
        let (phi_l, phi_r, omega) = (y[4 * j + 1], y[4 * j + 2], y[4 * j + 3]);
        let lim = 0.49 * std::f64::consts::PI;
        if phi_l.abs() > lim || phi_r.abs() > lim {
            return None;
        }
        // one sin_cos an angle: 2 sin²(φ/2) = sin²φ / (1 + cos φ) (no cancellation)
        let ((sl, cl), (sr, cr)) = (phi_l.sin_cos(), phi_r.sin_cos());
        let z_l = sink[j] - r * sl * sl / (1.0 + cl);
        let z_r = sink[j + 1] - r * sr * sr / (1.0 + cr);
        // a junction above the surface (z ≤ 0): the span leaves or rejoins the terrain
        let lifted = !(z_l > 0.0 && z_r > 0.0);
        if z_l.is_nan() || z_r.is_nan() || (lifted && mode == SpanMode::Surface) {
            return None;
        }
        let a = (np1 * h / (2.0 * k)).sqrt();
        let a2 = a * a;
        let gap = xs[j + 1] - xs[j];
        let (tl, tr) = (sl / cl, sr / cr);
        let (pl, pr) = (pw(z_l.max(0.0), np1), pw(z_r.max(0.0), np1));
        let tangency = |t: f64, c: f64, p: f64| (a2 * t * t + c - p) / p;
        // read from the other end's tangency: relative to a scale that stays positive where
        // that end is at or above the surface too (p = 0; = 2(p − C) at a root with C ≤ 0)
        let anchored =
            |t: f64, c: f64, p: f64| (a2 * t * t + c - p) / (a2 * t * t + c.abs() + p).max(1e-300);
        let mut air = 0.0;
        // the left (0) or right (1) valley half at (c, z)
        let half = |side: usize, c: f64, z: f64| match halves {
            Halves::Integrate => valley_half(n, c, a, z),
            Halves::Read(m) => valley_half_near(&m[side], n, c, a, z),
            Halves::Record(kept) => {
                let (value, model) = valley_half_modelled(n, c, a, z)?;
                let mut k = kept.get();
                k[side] = model;
                kept.set(k);
                Some(value)
            }
        };
        let (regime, c, flat, extent, excess, f_a, f_b) = match mode {
            SpanMode::Surface => {
                if phi_l < 0.0 || phi_r < 0.0 || n >= 1.0 {
                    return None;
                }
                let (gl, el) = half(0, 0.0, z_l)?;
                let (gr, er) = half(1, 0.0, z_r)?;
                let fa = tangency(tl, 0.0, pl);
                let fb = tangency(tr, 0.0, pr);
                (
                    Regime::Surface,
                    0.0,
                    omega * gap,
                    a * (gl + gr),
                    el + er,
                    fa,
                    fb,
                )
            }
            mode => {
                // C from ω, or from the anchor end's tangency: then never above that
                // end's z^{n+1}
                let (c, fa, fb) = match mode {
                    SpanMode::Left => {
                        let c = pl - a2 * tl * tl;
                        (c, anchored(tr, c, pr), omega)
                    }
                    SpanMode::Right => {
                        let c = pr - a2 * tr * tr;
                        (c, anchored(tl, c, pl), omega)
                    }
                    _ => {
                        if lifted {
                            return None;
                        }
                        let c = omega.exp() * pw(z_l * z_r, 0.5 * np1);
                        (c, tangency(tl, c, pl), tangency(tr, c, pr))
                    }
                };
                if phi_l >= 0.0 && phi_r >= 0.0 {
                    if lifted || c.is_nan() || c <= 0.0 {
                        return None;
                    }
                    let (gl, el) = half(0, c, z_l)?;
                    let (gr, er) = half(1, c, z_r)?;
                    (Regime::Valley, c, 0.0, a * (gl + gr), el + er, fa, fb)
                } else if phi_l < 0.0 && phi_r < 0.0 {
                    return None;
                } else {
                    let (lo, hi) = if phi_l < 0.0 { (z_l, z_r) } else { (z_r, z_l) };
                    let (g, e) = if lo > 0.0 {
                        monotone_integrals(n, c, a, lo, hi)?
                    } else {
                        let (g, e, g_air) = lifted_integrals(n, c, a, lo, hi)?;
                        air = a * g_air;
                        (g, e)
                    };
                    let regime = if z_l > 0.0 && z_r > 0.0 {
                        Regime::Monotone
                    } else if z_l > 0.0 {
                        Regime::Leaves
                    } else if z_r > 0.0 {
                        Regime::Rejoins
                    } else {
                        Regime::OffGround
                    };
                    (regime, c, 0.0, a * g, e, fa, fb)
                }
            }
        };
        let x_l = xs[j] + r * sl;
        let x_r = xs[j + 1] - r * sr;
        let f_ext = (extent + flat - (x_r - x_l)) / gap;
        let span = Span {
            regime,
            h,
            phi_l,
            phi_r,
            c,
            z_l,
            z_r,
            flat,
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
            energy: f64::NAN,
            ln_neg_energy: f64::NAN,
            law: Law::virgin(k, n),
        };
        Some((span, [f_a, f_b, f_ext]))
    }

    /// Wheel i's wrap from angle −a (toward the sprocket) to +b (toward the idler): the
    /// pressure's force and moment integrals; None if the wrap is empty (lift-off).
    pub(super) fn wheel_element(
        &self,
        i: usize,
        s: f64,
        spans: &[(Span, [f64; 3])],
    ) -> Option<WheelPart> {
        let n = self.terrain.n;
        let r = self.track.road_wheel_radius;
        let nw = self.wheels();
        let ns = nw - 1;
        if self.off[i] {
            // off the track: a virtual wheel at sinkage s, its wrap (of zero width at a
            // solution) carrying nothing; the track's depth at the station is where its
            // straight part passes, r (sec φ − 1) below the virtual wheel's lowest point
            let phi = track_angle_at(i, spans);
            return Some(WheelPart {
                kf: 0.0,
                km: 0.0,
                phi_s: 0.0,
                wrap_max: s + r * (1.0 / phi.cos() - 1.0),
                dk_ds: [f64::NAN; 3],
            });
        }
        // the wrap from −lo to hi (toward the sprocket, toward the idler)
        let (lo, hi) = match i {
            0 => (f64::NAN, spans[0].0.phi_l),
            _ if i == nw - 1 => (-spans[ns - 1].0.phi_r, f64::NAN),
            _ => (-spans[i - 1].0.phi_r, spans[i].0.phi_l),
        };
        if hi <= lo {
            return None; // the track pulls the wheel up: it would leave the track
        }
        let z_at = |phi: f64| s - 2.0 * r * (0.5 * phi).sin().powi(2);
        if s <= 0.0 {
            // the wheel's lowest point above the surface: its wrap carries no pressure
            let wrap_max = match i {
                0 => z_at(hi.min(0.0)),
                _ if i == nw - 1 => z_at(lo.max(0.0)),
                _ if lo <= 0.0 && hi >= 0.0 => s,
                _ => z_at(lo.abs().min(hi.abs())),
            };
            return Some(WheelPart {
                kf: 0.0,
                km: 0.0,
                phi_s: 0.0,
                wrap_max,
                dk_ds: [f64::NAN; 3],
            });
        }
        let wh = Wheel::new(r, s);
        // (K3 and K2 with their derivatives in s: the series yields both at once)
        let k3d = wh.k3_d(n);
        let k3 = k3d.0;
        // the wrap's part in the terrain: |φ| ≤ φ_s; ±K2 and ∂K2/∂s
        let signed = |phi: f64| {
            let m = phi.abs().min(wh.phi_s);
            let (v, ds) = wh.k2_d(n, m, k3d);
            (if phi >= 0.0 { v } else { -v }, ds)
        };
        let mom_at = |phi: f64| wrap_moment(r, s, z_at(phi), n);
        let (kf, km, lo, hi, dk_ds) = match i {
            0 => {
                let (after, d_after) = signed(hi);
                (
                    k3 + after,
                    mom_at(hi) - mom_at(wh.phi_s),
                    -wh.phi_s,
                    hi,
                    [f64::NAN, d_after, k3d.1],
                )
            }
            _ if i == nw - 1 => {
                let (before, d_before) = signed(-lo);
                (
                    k3 + before,
                    mom_at(wh.phi_s) - mom_at(-lo),
                    lo,
                    wh.phi_s,
                    [d_before, f64::NAN, k3d.1],
                )
            }
            _ => {
                let ((before, d_before), (after, d_after)) = (signed(-lo), signed(hi));
                (
                    before + after,
                    mom_at(hi) - mom_at(-lo),
                    lo,
                    hi,
                    [d_before, d_after, k3d.1],
                )
            }
        };
        if !kf.is_finite() {
            return None;
        }
        let wrap_max = if lo <= 0.0 && hi >= 0.0 {
            s
        } else {
            z_at(lo.abs().min(hi.abs()))
        };
        Some(WheelPart {
            kf,
            km,
            phi_s: wh.phi_s,
            wrap_max,
            dk_ds,
        })
    }

    /// The terrain's push along a wheel's wrapped track toward the idler, kN/m, where the
    /// exact wrap tension is chosen (0 with the paper's continuous tension).
    pub(super) fn wrap_push(&self, w: &WheelPart) -> f64 {
        if self.layout.exact_wraps {
            self.terrain.k * self.track.road_wheel_radius * w.km
        } else {
            0.0
        }
    }

    /// The suspension ends at the end wheels' compressions and the upper-run tension.
    pub(super) fn ends_element(
        &self,
        sink: &[f64],
        heave: f64,
        slope: f64,
        spans: &[(Span, [f64; 3])],
        wheels: &[WheelPart],
        ends_start: Option<SuspensionState>,
    ) -> Option<EndsPart> {
        let nw = self.wheels();
        let xs = &self.layout.stations;
        let l = self.track.road_wheel_span;
        let last = &spans[nw - 2].0;
        // the run to the idler leaves the last wheel's wrap: less that wrap's push (exact)
        let t_idl = last.ln_t_r.exp() - self.wrap_push(&wheels[nw - 1]);
        if t_idl.is_nan() || t_idl <= 0.0 {
            return None;
        }
        let c0 = heave + slope * (0.5 * l - xs[0]) - sink[0];
        let cn = heave + slope * (0.5 * l - xs[nw - 1]) - sink[nw - 1];
        self.ends_at(c0, cn, t_idl, slope, ends_start)
    }

    /// The suspension ends at the end wheels' spring compressions `c0`, `cn` (m), the
    /// upper-run tension `t_idl` (kN/m) and the hull's slope.
    pub(super) fn ends_at(
        &self,
        c0: f64,
        cn: f64,
        t_idl: f64,
        slope: f64,
        ends_start: Option<SuspensionState>,
    ) -> Option<EndsPart> {
        let (ends, trig) = self.susp.solve_ends(c0, cn, t_idl, ends_start).ok()?;
        let (sa, ca) = trig.alpha_sin_cos();
        let (sb, cb) = trig.beta_sin_cos();
        let (sp, cp) = {
            let c = 1.0 / (1.0 + slope * slope).sqrt();
            (slope * c, c)
        };
        // α_w = α − ψ, β_w = β + ψ
        let (sin_aw, sin_bw) = (sa * cp - ca * sp, sb * cp + cb * sp);
        if !(sin_aw > 0.0 && sin_bw > 0.0) {
            return None;
        }
        let take_up = self.susp.take_up_ends(t_idl, cn, &ends, &trig);
        Some(EndsPart {
            ends,
            sin_aw,
            sin_bw,
            take_up,
            t_idl,
        })
    }

    /// The residuals and what they are made of, from the elements (`length_scale` None:
    /// computed).
    pub(super) fn terms(&self, parts: &Parts, length_scale: Option<f64>) -> Terms {
        let t = self.track;
        let nw = self.wheels();
        let ns = nw - 1;
        let k = self.terrain.k;
        let r = t.road_wheel_radius;
        let b = t.track_width;
        let l = t.road_wheel_span;
        let xs = &self.layout.stations;
        let Parts {
            spans: sp,
            laws: _,
            wheels,
            ends: e,
            sink,
            heave,
            slope,
        } = parts;
        let (heave, slope) = (*heave, *slope);
        let mut f = DVector::zeros(unknown_count(nw));
        for (j, (_, fj)) in sp.iter().enumerate() {
            f[3 * j] = fj[0];
            f[3 * j + 1] = fj[1];
            f[3 * j + 2] = fj[2];
        }
        // tension magnitude continuous across every interior wheel
        let fb = 3 * ns;
        for i in 1..ns {
            f[fb + i - 1] = if self.layout.exact_wraps {
                // the tension drops across the wrap by the terrain's push along it
                (sp[i - 1].0.ln_t_r.exp() - self.wrap_push(&wheels[i])).ln() - sp[i].0.ln_t_l
            } else {
                sp[i - 1].0.ln_t_r - sp[i].0.ln_t_l
            };
        }
        let t_spr = sp[0].0.ln_t_l.exp() + self.wrap_push(&wheels[0]);
        let t_idl = e.t_idl;
        let compression: Vec<f64> = (0..nw)
            .map(|i| heave + slope * (0.5 * l - xs[i]) - sink[i])
            .collect();
        let mut load = vec![0.0; nw];
        let mut reaction = 0.0;
        let mut moment = 0.0;
        for (i, w) in wheels.iter().enumerate() {
            let force = b * k * r * w.kf;
            reaction += force;
            moment += force * (xs[i] - self.x_g) + b * k * r * r * w.km;
            let mut q = force;
            if i > 0 {
                let s = &sp[i - 1].0;
                q += b * s.h * s.tan_r;
            }
            if i < ns {
                let s = &sp[i].0;
                q += b * s.h * s.tan_l;
            }
            if i == 0 {
                q += b * t_spr * e.sin_aw;
            }
            if i == nw - 1 {
                q += b * t_idl * e.sin_bw;
            }
            load[i] = q;
        }
        for (s, _) in sp {
            let (tl, tr) = (s.tan_l, s.tan_r);
            reaction += b * s.h * (tl + tr);
            moment +=
                b * s.h * (tr * (s.x_r - self.x_g) + tl * (s.x_l - self.x_g) - (s.z_r - s.z_l));
        }
        // the belly: pressed in where the hull sinks past its clearance (§11.8)
        let mut belly = (0.0, 0.0, f64::NAN);
        if let Some(bl) = self.layout.belly {
            let a0 = heave + slope * 0.5 * l - bl.clearance;
            let (f0, f1, len, zmax) = belly_integrals(a0, -slope, l, self.terrain.n);
            let force = bl.width * k * f0;
            reaction += 0.5 * force;
            moment += 0.5 * bl.width * k * (f1 - self.x_g * f0);
            belly = (force, len, zmax);
        }
        let fw = fb + ns - 1;
        for i in 0..nw {
            if self.off[i] {
                // off the track: the track passes its station without a kink
                f[fw + i] = load[i] * nw as f64 / (0.5 * t.weight);
                continue;
            }
            let ki = self.layout.stiffness[i];
            let spring = if ki.is_finite() {
                (load[i] - self.f0[i]) / ki
            } else {
                0.0
            };
            f[fw + i] = (compression[i] - spring) / self.sink_scale(sink[i]);
        }
        let half_w = 0.5 * t.weight;
        f[fw + nw] = (reaction - half_w) / half_w;
        f[fw + nw + 1] = (moment - self.layout.pitch_moment) / (half_w * l);
        // the lower run's growth over the horizontal distance L between the end wheels,
        // less the growth of the chord between their centres that the vertical-displacement
        // description of the pitch adds and a rigid hull does not have (docs/model.md §11.4)
        let dz = sink[nw - 1] - sink[0];
        let dd = compression[nw - 1] - compression[0];
        let chord = (dz - dd) * (dz + dd) / ((l * l + dz * dz).sqrt() + (l * l + dd * dd).sqrt());
        let gain: f64 = sp.iter().map(|(s, _)| s.excess + s.arc_growth).sum::<f64>() - chord;
        let scale = match length_scale {
            Some(v) => v,
            None => self.length_scale_at(
                compression[0],
                compression[nw - 1],
                t_idl,
                &e.ends,
                e.take_up,
                gain,
            ),
        };
        f[fw + nw + 2] = (gain - e.take_up) / scale;
        Terms {
            f,
            load,
            compression,
            reaction,
            moment,
            belly,
            t_spr,
            gain,
            scale,
            own: length_scale.is_none(),
        }
    }

    /// What the length balance's residual is relative to at a state: the larger of the
    /// gain and T |d(take-up)/dT| at the upper-run tension T (§6), the slope by a difference.
    pub(super) fn length_scale_at(
        &self,
        da_s: f64,
        da_i: f64,
        t_idl: f64,
        ends: &SuspensionState,
        take_up: f64,
        gain: f64,
    ) -> f64 {
        let dt = 1e-6 * t_idl;
        let slope_u = match self.susp.solve_ends(da_s, da_i, t_idl + dt, Some(*ends)) {
            Ok((e2, tr2)) => (self.susp.take_up_ends(t_idl + dt, da_i, &e2, &tr2) - take_up) / dt,
            Err(_) => 0.0,
        };
        solve::length_scale(gain, t_idl, slope_u).max(1e-15 * self.track.road_wheel_span)
    }

    /// The evaluation with its own length scale (one evaluated at a fixed scale, as Newton
    /// does, differs from the fresh evaluation only in the length residual's divisor).
    pub(super) fn own_scale(&self, ev: &mut Evaluation) {
        if ev.terms.own {
            return;
        }
        let nw = self.wheels();
        let (tm, e) = (&mut ev.terms, &ev.parts.ends);
        let scale = self.length_scale_at(
            tm.compression[0],
            tm.compression[nw - 1],
            e.t_idl,
            &e.ends,
            e.take_up,
            tm.gain,
        );
        let last = tm.f.len() - 1;
        tm.f[last] = (tm.gain - e.take_up) / scale;
        tm.scale = scale;
        tm.own = true;
    }

    /// The evaluation of the elements (`length_scale` None: computed).
    pub(super) fn evaluation(&self, parts: Parts, length_scale: Option<f64>) -> Evaluation {
        let terms = self.terms(&parts, length_scale);
        Evaluation { parts, terms }
    }

    /// The state of an evaluation.
    pub(super) fn state_of(&self, ev: Evaluation) -> GeneralState {
        let Evaluation { parts, terms: tm } = ev;
        let k = self.terrain.k;
        let r = self.track.road_wheel_radius;
        let nw = self.wheels();
        let (wheels, e) = (&parts.wheels, &parts.ends);
        // a wheel off the track: at its spring's length at zero force above the track's
        // straight tangent at its station
        let xs = &self.layout.stations;
        let half_l = 0.5 * self.track.road_wheel_span;
        let mut wheel_sinkage = parts.sink.clone();
        let mut spring_compression = tm.compression.clone();
        let mut clearance = vec![0.0; nw];
        for i in (0..nw).filter(|&i| self.off[i]) {
            let ki = self.layout.stiffness[i];
            let c = if ki.is_finite() {
                -self.f0[i] / ki
            } else {
                0.0
            };
            let hull = parts.heave + parts.slope * (half_l - xs[i]);
            let s_w = hull - c;
            let phi = track_angle_at(i, &parts.spans);
            wheel_sinkage[i] = s_w;
            spring_compression[i] = c;
            // the virtual wheel tangent to the track lies (s − s_w) below the wheel
            clearance[i] = (parts.sink[i] - s_w) * phi.cos();
        }
        // (an off wheel's load is zero by its residual: reported as such)
        let load = tm
            .load
            .iter()
            .zip(&self.off)
            .map(|(&q, &o)| if o { 0.0 } else { q })
            .collect();
        GeneralState {
            spans: parts.spans.iter().map(|(s, _)| *s).collect(),
            sinkage: parts.sink.clone(),
            on_track: self.off.iter().map(|&o| !o).collect(),
            wheel_sinkage,
            spring_compression,
            clearance,
            load,
            compression: tm.compression,
            wrap_max_sinkage: wheels.iter().map(|w| w.wrap_max).collect(),
            wheel_laws: parts.laws.clone(),
            wrap_tension_jump: wheels.iter().map(|w| k * r * w.km).collect(),
            heave: parts.heave,
            slope: parts.slope,
            tension_sprocket: tm.t_spr,
            tension_idler: e.t_idl,
            ends: e.ends,
            sprocket_angle: e.sin_aw.asin(),
            idler_angle: e.sin_bw.asin(),
            outer_angle: [wheels[0].phi_s, wheels[nw - 1].phi_s],
            length_gain: tm.gain,
            length_take_up: e.take_up,
            length_scale: tm.scale,
            reaction: tm.reaction,
            moment: tm.moment,
            belly_load: tm.belly.0,
            belly_contact_length: tm.belly.1,
            belly_max_sinkage: tm.belly.2,
            f: tm.f,
        }
    }

    /// The unknowns of the periodic solution `st` (for the same track on the same terrain)
    /// laid out for this problem: every span alike, the hull level.
    pub fn unknowns_from_periodic(&self, st: &solve::State) -> DVector<f64> {
        let nw = self.wheels();
        let ns = nw - 1;
        let mut y = DVector::zeros(unknown_count(nw));
        for j in 0..ns {
            let gap = self.layout.stations[j + 1] - self.layout.stations[j];
            y[4 * j] = st.h.ln();
            y[4 * j + 1] = st.phi_c;
            y[4 * j + 2] = st.phi_c;
            y[4 * j + 3] = if st.ln_q == f64::NEG_INFINITY {
                2.0 * st.x0 / gap
            } else {
                0.0
            };
        }
        let base = 4 * ns;
        for i in 0..nw {
            y[base + i] = self.unknown_of_sink(st.s);
        }
        y[base + nw] = (st.s + st.susp.da) / self.track.road_wheel_radius;
        y[base + nw + 1] = 0.0;
        y
    }

    /// Per-unknown step sizes for the difference Jacobian and caps for Newton's steps.
    pub(super) fn step_caps(&self) -> DVector<f64> {
        let nw = self.wheels();
        let ns = nw - 1;
        let mut c = DVector::zeros(unknown_count(nw));
        // (under the terrain's memory a valley's ω, the logarithm of its energy, spans
        // tens: a deep valley on a stiff unloading line has E ~ e^{-100} of its ends' Φ)
        let omega_cap = if self.layout.memory.is_some() {
            30.0
        } else {
            2.0
        };
        for j in 0..ns {
            c[4 * j] = 1.0;
            c[4 * j + 1] = 0.2;
            c[4 * j + 2] = 0.2;
            c[4 * j + 3] = omega_cap;
        }
        let base = 4 * ns;
        for i in 0..nw {
            c[base + i] = 1.0;
        }
        c[base + nw] = 0.2;
        c[base + nw + 1] = 0.05;
        c
    }

    /// The modes that read a state best, from each span's (φL, φR, C, z_L, z_R, on the
    /// surface): on the surface where it is (n < 1); C from the shallower junction's
    /// tangency where C is above half that junction's z^(n+1) (near a regime change);
    /// and where C ≤ 0 (a monotone span without even a virtual minimum); C from ω otherwise.
    pub fn modes_for(&self, spans: &[(f64, f64, f64, f64, f64, bool)]) -> Vec<SpanMode> {
        let np1 = self.terrain.n + 1.0;
        spans
            .iter()
            .map(|&(_, _, c, z_l, z_r, surface)| {
                if surface && self.terrain.n < 1.0 {
                    SpanMode::Surface
                } else if c <= 0.0 || c > 0.5 * z_l.min(z_r).powf(np1) {
                    if z_l <= z_r {
                        SpanMode::Left
                    } else {
                        SpanMode::Right
                    }
                } else {
                    SpanMode::Omega
                }
            })
            .collect()
    }

    pub(super) fn modes_of_state(&self, st: &GeneralState) -> Vec<SpanMode> {
        if st.spans.iter().any(|s| !s.law.is_virgin()) {
            return st.spans.iter().map(memory_mode).collect();
        }
        let v: Vec<_> = st
            .spans
            .iter()
            .map(|s| {
                (
                    s.phi_l,
                    s.phi_r,
                    s.c,
                    s.z_l,
                    s.z_r,
                    s.regime == Regime::Surface,
                )
            })
            .collect();
        self.modes_for(&v)
    }

    /// A start just past the point where the wheels nearly out of the terrain in `y` (sinkage
    /// below `near` × the deepest) leave it: for n < 1 a span reaches the surface with zero
    /// slope there (C = 0, its curve's extent ∝ z^{(1−n)/2}: Newton cannot cross it), so the
    /// start is put on the far side — each such wheel just above the surface, its spans
    /// meeting it past its lowest point and read from that end (C from its tangency, ≤ 0).
    /// None where no wheel is near the surface.
    pub fn lift_guess(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        near: f64,
    ) -> Option<(DVector<f64>, Vec<SpanMode>)> {
        self.lifted_at(y, modes, |sink, smax| {
            Some(sink.iter().map(|&s| s < near * smax).collect())
        })
    }

    /// A start in which the wheels in the air at `y` and the next one inward of each lifted
    /// end leave the terrain (the next wheel to lift where the last layout's wheels in the
    /// air stay so); None where no end wheel is in the air or every wheel would be.
    pub fn next_lift_guess(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
    ) -> Option<(DVector<f64>, Vec<SpanMode>)> {
        self.lifted_at(y, modes, |sink, _| {
            let mut up: Vec<bool> = sink.iter().map(|&s| s <= 0.0).collect();
            let first_in = up.iter().position(|&u| !u)?;
            let last_in = up.iter().rposition(|&u| !u)?;
            if first_in == 0 && last_in == up.len() - 1 {
                return None;
            }
            // (inward of a lifted end only)
            let n = up.len();
            if first_in > 0 {
                up[first_in] = true;
            }
            if last_in < n - 1 {
                up[last_in] = true;
            }
            Some(up)
        })
    }

    /// `y` with the wheels `pick` puts up (from the sinkages and the deepest) just above the
    /// surface (sinkage −|s|, at least 1e-3 of the deepest), their spans read from their
    /// lifted ends; None where it picks none, or every wheel.
    fn lifted_at(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        pick: impl FnOnce(&[f64], f64) -> Option<Vec<bool>>,
    ) -> Option<(DVector<f64>, Vec<SpanMode>)> {
        let nw = self.wheels();
        let base = 4 * (nw - 1);
        let sink = self.sinks_of(y);
        let smax = sink.iter().cloned().fold(0.0, f64::max);
        if smax <= 0.0 {
            return None;
        }
        let up = pick(&sink, smax)?;
        if !up.iter().any(|&u| u) || up.iter().all(|&u| u) {
            return None;
        }
        let mut y = y.clone();
        let mut modes = modes.to_vec();
        for i in 0..nw {
            if up[i] {
                y[base + i] = self.unknown_of_sink(-sink[i].abs().max(1e-3 * smax));
            }
        }
        read_from_lifted_ends(&mut y, &mut modes, &up, &sink);
        Some((y, modes))
    }

    /// The secant prediction `secant` (`ratio` × (y − prev) past `y`) with the sinkage of
    /// each wheel in the air at either point read from the predicted hull instead; None where
    /// no wheel is in the air. The unknown of a height above the surface (like −ln|s| there)
    /// extrapolates it geometrically; the wheel's spring compression is extrapolated instead
    /// (constant with a rigid suspension, smooth with springs).
    pub(super) fn air_wheels_from_hull(
        &self,
        secant: &DVector<f64>,
        y: &DVector<f64>,
        prev: &DVector<f64>,
        ratio: f64,
    ) -> Option<DVector<f64>> {
        let nw = self.wheels();
        let base = 4 * (nw - 1);
        let r = self.track.road_wheel_radius;
        let half = 0.5 * self.track.road_wheel_span;
        // the compression at station x_i: heave + slope (L/2 − x_i) − s_i (§11.2)
        let hull = |v: &DVector<f64>, x: f64| r * v[base + nw] + v[base + nw + 1] * (half - x);
        let mut out = None;
        for i in 0..nw {
            let (s, sp) = (self.sink_of(y[base + i]), self.sink_of(prev[base + i]));
            if s <= 0.0 || sp <= 0.0 {
                let x = self.layout.stations[i];
                let (c, cp) = (hull(y, x) - s, hull(prev, x) - sp);
                let v = out.get_or_insert_with(|| secant.clone());
                v[base + i] = self.unknown_of_sink(hull(secant, x) - (c + (c - cp) * ratio));
            }
        }
        out
    }

    /// `guess` with its wheel sinkages replaced by the linear extrapolation s + (s − s_prev)
    /// × `ratio` from the unknowns `y` and `prev`.
    pub(super) fn sinkages_extrapolated(
        &self,
        guess: &DVector<f64>,
        y: &DVector<f64>,
        prev: &DVector<f64>,
        ratio: f64,
    ) -> DVector<f64> {
        let nw = self.wheels();
        let base = 4 * (nw - 1);
        let mut out = guess.clone();
        for i in base..base + nw {
            let (s, sp) = (self.sink_of(y[i]), self.sink_of(prev[i]));
            out[i] = self.unknown_of_sink(s + (s - sp) * ratio);
        }
        out
    }

    /// The unknown ω of span j read in `mode`, from its state.
    pub(super) fn omega_for(&self, s: &Span, mode: SpanMode, gap: f64) -> f64 {
        if !s.law.is_virgin() {
            return match mode {
                SpanMode::Omega => {
                    let pp = s.law.phi(s.z_l) * s.law.phi(s.z_r);
                    if s.energy < -1e-300 {
                        (-s.energy / pp.sqrt()).ln()
                    } else {
                        // (E underflowed: read from its logarithm)
                        s.ln_neg_energy - 0.5 * pp.ln()
                    }
                }
                _ => 0.0,
            };
        }
        match mode {
            SpanMode::Surface => s.flat / gap,
            SpanMode::Omega => (s.c / (s.z_l * s.z_r).powf(0.5 * (self.terrain.n + 1.0))).ln(),
            _ => 0.0,
        }
    }

    /// The unknowns `y` of state `st` re-read in new modes (only ω changes).
    pub(super) fn remap(
        &self,
        y: &DVector<f64>,
        st: &GeneralState,
        modes: &[SpanMode],
    ) -> DVector<f64> {
        let mut y = y.clone();
        for (j, s) in st.spans.iter().enumerate() {
            let gap = self.layout.stations[j + 1] - self.layout.stations[j];
            y[4 * j + 3] = self.omega_for(s, modes[j], gap);
        }
        y
    }
}

/// The mode that reads a span under a law with memory best: E from ω in a valley whose
/// energy is well below both ends' Φ (a deep valley, where E as a difference of the
/// tangency terms would lose digits); from the shallower end's tangency otherwise. A span
/// under the static law is read in the static way.
fn memory_mode(s: &Span) -> SpanMode {
    let (pl, pr) = (s.law.phi(s.z_l), s.law.phi(s.z_r));
    if s.regime == Regime::Surface {
        return SpanMode::Surface;
    }
    if s.law.is_virgin() {
        // the static reading (see [`GeneralProblem::modes_for`]): a span ahead of every
        // loaded wheel
        let np1 = s.law.n + 1.0;
        return if s.c <= 0.0 || s.c > 0.5 * s.z_l.min(s.z_r).powf(np1) {
            if s.z_l <= s.z_r {
                SpanMode::Left
            } else {
                SpanMode::Right
            }
        } else {
            SpanMode::Omega
        };
    }
    if s.regime == Regime::Valley && -s.energy < 0.5 * pl.min(pr) {
        SpanMode::Omega
    } else if s.z_l <= s.z_r {
        SpanMode::Left
    } else {
        SpanMode::Right
    }
}

/// The spans next to the wheels `up` (just lifted past a surface: the terrain's, or a rut's)
/// met past those wheels' lowest points and read from that end: its angle negative (at
/// least 5e-3 rad), the other end's positive where it is lifted too, C (or E) from the
/// shallow end's tangency.
pub(super) fn read_from_lifted_ends(
    y: &mut DVector<f64>,
    modes: &mut [SpanMode],
    up: &[bool],
    sink: &[f64],
) {
    let least = 5e-3;
    for j in 0..up.len() - 1 {
        let (l, r) = (up[j], up[j + 1]);
        if !(l || r) {
            continue;
        }
        let (pl, pr) = (y[4 * j + 1], y[4 * j + 2]);
        // the shallow end: the lifted one, or of two lifted the higher
        let left_low = l && (!r || sink[j] <= sink[j + 1]);
        let m = if left_low { pl } else { pr }.abs().max(least);
        if left_low {
            y[4 * j + 1] = -m;
            if r {
                y[4 * j + 2] = m;
            }
            modes[j] = SpanMode::Left;
        } else {
            y[4 * j + 2] = -m;
            if l {
                y[4 * j + 1] = m;
            }
            modes[j] = SpanMode::Right;
        }
        y[4 * j + 3] = 0.0;
    }
}
