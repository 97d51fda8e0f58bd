//! The general model (docs/model.md §11): the centre of gravity anywhere, each road wheel on
//! its own spring, the hull heaving and pitching, every span of the lower run with its own
//! tension and shape.
//!
//! Unknowns, per span j between wheels j and j+1 (sprocket end first): ln H_j, the signed
//! junction angles φL_j (on wheel j) and φR_j (on wheel j+1), and the shape ω_j; per wheel
//! ln s_i; for the hull its sinkage at mid-span Y/r and the slope t = tan ψ (ψ the pitch,
//! positive: sprocket end down). Residuals: per span the two tangencies and the horizontal
//! extent; the tension magnitude continuous across every interior wheel; per wheel the
//! spring balance; the terrain carrying the weight, its resultant under the CG; the track
//! length conserved. Newton with a central-difference Jacobian, from the periodic
//! solution, with a continuation in the layout where a direct solve fails.

pub mod outputs;

pub use outputs::GeneralOutputs;

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, OutsideReason, Result};
use crate::params::{Geometry, Terrain, TrackSystem};
use crate::profile::{Curve, Profile, Segment};
use crate::quadrature::gl16;
use crate::section::{length_excess, pw, shape_integral, x_minus_sin, Wheel};
use crate::solve::{self, ACCEPT, POLISHED, TOLERANCE};
use crate::suspension::{Suspension, SuspensionState};

/// What the general model adds to a track system: where the CG is, where the road wheels
/// are and how stiff each spring is.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Horizontal distance of the CG from the middle of L, positive toward the sprocket-end
    /// road wheel (x = 0), m.
    pub cg_offset: f64,
    /// Road-wheel stations x_i from the sprocket-end road wheel, m: first 0, last L.
    pub stations: Vec<f64>,
    /// Spring stiffness of each road wheel, kN/m (`f64::INFINITY`: rigid).
    pub stiffness: Vec<f64>,
    /// An external pitching moment per track that the terrain's resultant must balance,
    /// kN m: `b ∫ p (x − x_G) dx` equals it (a drawbar pull at a hitch, §12); 0 otherwise.
    pub pitch_moment: f64,
    /// How the tension passes a wheel's wrap: false (the paper's choice, the default) its
    /// magnitude continuous; true exactly, less the terrain's push along the wrapped track
    /// (a free wheel passes no net tangential force, §11.3).
    pub exact_wraps: bool,
}

impl Layout {
    /// The layout the periodic model assumes: CG at the middle, equal spacing, the combined
    /// stiffness shared equally.
    pub fn periodic(track: &TrackSystem) -> Self {
        let n = track.road_wheels as usize;
        let l = track.road_wheel_span;
        Layout {
            cg_offset: 0.0,
            stations: (0..n).map(|i| l * i as f64 / (n - 1) as f64).collect(),
            stiffness: vec![track.suspension_stiffness / n as f64; n],
            pitch_moment: 0.0,
            exact_wraps: false,
        }
    }

    /// The layout with the exact tension change across the wraps (true) or the paper's
    /// continuous tension (false).
    pub fn with_exact_wraps(mut self, exact: bool) -> Self {
        self.exact_wraps = exact;
        self
    }

    /// The layout with an external pitching moment per track (kN m).
    pub fn with_pitch_moment(mut self, moment: f64) -> Result<Self> {
        if !moment.is_finite() {
            return Err(Error::invalid(
                "pitch_moment",
                moment,
                "a finite number (kN m)",
            ));
        }
        self.pitch_moment = moment;
        Ok(self)
    }

    /// The layout the track system's own fields give (`cg_offset`, `wheel_positions`,
    /// `wheel_stiffness`), checked against it.
    pub fn of(track: &TrackSystem) -> Result<Self> {
        Layout::new(
            track,
            track.cg_offset,
            track.wheel_positions.clone(),
            track.wheel_stiffness.clone(),
        )
    }

    /// A layout from the optional inputs (defaults: equal spacing, k_s / N each), checked
    /// against the track system; the error names the parameter, its value and the range.
    pub fn new(
        track: &TrackSystem,
        cg_offset: f64,
        positions: Option<Vec<f64>>,
        stiffness: Option<Vec<f64>>,
    ) -> Result<Self> {
        let mut out = Layout::periodic(track);
        let n = track.road_wheels as usize;
        let l = track.road_wheel_span;
        let r = track.road_wheel_radius;
        if !(cg_offset.is_finite() && cg_offset.abs() < 0.5 * l) {
            return Err(Error::invalid(
                "cg_offset",
                cg_offset,
                &format!(
                    "a finite number strictly between -L/2 and L/2 = ±{} m",
                    0.5 * l
                ),
            ));
        }
        out.cg_offset = cg_offset;
        if let Some(x) = positions {
            let shown = format!("{x:?}");
            let bad = |why: &str| Error::invalid("wheel_positions", &shown, why);
            if x.len() != n {
                return Err(bad(&format!(
                    "{n} stations (one per road wheel), m from the sprocket-end road wheel"
                )));
            }
            if x.iter().any(|v| !v.is_finite()) {
                return Err(bad("finite numbers (m)"));
            }
            let tol = 1e-9 * l;
            if x[0].abs() > tol || (x[n - 1] - l).abs() > tol {
                return Err(bad(&format!(
                    "first 0 and last road_wheel_span = {l} m (the end road wheels)"
                )));
            }
            let mut x = x;
            x[0] = 0.0;
            x[n - 1] = l;
            if x.windows(2).any(|w| w[1] - w[0] <= 2.0 * r) {
                return Err(bad(&format!(
                    "increasing, adjacent stations more than 2 r = {} m apart (wheels do not overlap)",
                    2.0 * r
                )));
            }
            out.stations = x;
        }
        if let Some(k) = stiffness {
            let shown = format!("{k:?}");
            if k.len() != n || k.iter().any(|&v| v.is_nan() || v <= 0.0) {
                return Err(Error::invalid(
                    "wheel_stiffness",
                    shown,
                    &format!("{n} stiffnesses (one per road wheel) > 0 kN/m, inf for rigid"),
                ));
            }
            out.stiffness = k;
        }
        Ok(out)
    }

    /// Whether the periodic model represents this layout exactly (CG at the middle, equal
    /// spacing, equal stiffnesses adding up to k_s).
    pub fn is_periodic(&self, track: &TrackSystem) -> bool {
        let p = Layout::periodic(track);
        let close = |a: f64, b: f64| a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
        self.cg_offset == 0.0
            && self.pitch_moment == 0.0
            && !self.exact_wraps
            && self
                .stations
                .iter()
                .zip(&p.stations)
                .all(|(&a, &b)| (a - b).abs() <= 1e-12 * track.road_wheel_span)
            && self
                .stiffness
                .iter()
                .zip(&p.stiffness)
                .all(|(&a, &b)| close(a, b))
    }

    /// The layout a fraction `lam` of the way from `from` to `self` (stations and CG linear,
    /// spring compliances linear so that rigid springs blend too).
    fn blend(&self, from: &Layout, lam: f64) -> Layout {
        let mix = |a: f64, b: f64| a + lam * (b - a);
        Layout {
            cg_offset: mix(from.cg_offset, self.cg_offset),
            pitch_moment: mix(from.pitch_moment, self.pitch_moment),
            exact_wraps: self.exact_wraps,
            stations: from
                .stations
                .iter()
                .zip(&self.stations)
                .map(|(&a, &b)| mix(a, b))
                .collect(),
            stiffness: from
                .stiffness
                .iter()
                .zip(&self.stiffness)
                .map(|(&a, &b)| 1.0 / mix(1.0 / a, 1.0 / b))
                .collect(),
        }
    }
}

/// How a span of the lower run meets the terrain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Regime {
    /// Both ends rising toward an interior minimum z_m = C^(1/(n+1)) > 0.
    Valley,
    /// n < 1: the middle lies on the surface (C = 0) over a flat part of zero pressure.
    Surface,
    /// No interior minimum: the track runs monotonically from the shallower wheel down to
    /// the deeper one.
    Monotone,
}

/// How a span's unknowns are read (docs/model.md §11.3): C from ω; or C from the tangency
/// at the left or the right end (the end near a regime change: C can then never exceed
/// that end's z^(n+1)); or the span on the surface with C = 0 and ω its flat length over
/// the spacing. Fixed during a Newton run, re-chosen between runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpanMode {
    /// C = e^ω (z_L z_R)^((n+1)/2): for spans whose C > 0 is well below both ends'
    /// z^(n+1) (a deep valley, where C as a difference of the tangency terms would lose
    /// digits, and C itself may be tiny: firm ground with n ≥ 1).
    Omega,
    Left,
    Right,
    Surface,
}

/// A span element's inputs, bit for bit (see [`GeneralProblem::span_element_memo`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct SpanKey {
    mode: SpanMode,
    bits: [u64; 7],
}

/// The span elements computed in one Jacobian, by their inputs, with the station they
/// were computed at.
#[derive(Default)]
struct SpanMemo(Vec<(SpanKey, (Span, [f64; 3]), f64)>);

/// One span's solved shape.
#[derive(Debug, Clone, Copy)]
pub struct Span {
    pub regime: Regime,
    /// H_j, horizontal tension, kN/m.
    pub h: f64,
    /// Signed junction angles on the left (sprocket-side) and right wheel, rad: positive
    /// where the track leaves the wheel rising toward the span's interior.
    pub phi_l: f64,
    pub phi_r: f64,
    /// First-integral constant of `z'² = (2k/((n+1)H)) (z^(n+1) − C)`, m^(n+1).
    pub c: f64,
    /// Junction sinkages, m.
    pub z_l: f64,
    pub z_r: f64,
    /// Length of the flat part on the surface (Surface regime), m.
    pub flat: f64,
    /// Horizontal extent of the curved part(s) on the terrain, m.
    pub extent: f64,
    /// Arc length minus horizontal extent, m.
    pub excess: f64,
    /// Junction abscissae from the sprocket-end wheel axis, m.
    pub x_l: f64,
    pub x_r: f64,
    /// tan φL, tan φR and the logarithms of the tension magnitude H / cos φ at both ends.
    pub tan_l: f64,
    pub tan_r: f64,
    pub ln_t_l: f64,
    pub ln_t_r: f64,
    /// r (φ − sin φ) at both ends summed: the track's growth over the wheels' arcs (once a
    /// span, not once a Jacobian column).
    pub arc_growth: f64,
}

impl Span {
    /// The smallest sinkage along the span's free part, m (0 on the surface).
    pub fn min_sinkage(&self, n: f64) -> f64 {
        match self.regime {
            Regime::Surface => 0.0,
            Regime::Valley => self.c.powf(1.0 / (n + 1.0)),
            Regime::Monotone => self.z_l.min(self.z_r),
        }
    }
}

/// Everything derived from one value of the unknowns.
#[derive(Debug, Clone)]
pub struct GeneralState {
    pub spans: Vec<Span>,
    /// Wheel sinkages s_i, m.
    pub sinkage: Vec<f64>,
    /// Vertical force the track transmits to each wheel (= its spring force), kN per track.
    pub load: Vec<f64>,
    /// Additional spring compression from hard ground Δa_i, m.
    pub compression: Vec<f64>,
    /// Largest sinkage on each wheel's wrap, m (s_i where the wheel's lowest point is on the
    /// track).
    pub wrap_max_sinkage: Vec<f64>,
    /// The terrain's push along each wheel's wrapped track toward the idler,
    /// k r ∫ z^n sin φ cos φ dφ over the wrap, kN/m: exactly, the tension on the wrap's idler
    /// side is that on its sprocket side less this (a free wheel passes no net tangential
    /// force); the paper's choice (tension continuous) neglects it.
    pub wrap_tension_jump: Vec<f64>,
    /// Hull sinkage at mid-L relative to hard ground, m, and its slope tan ψ.
    pub heave: f64,
    pub slope: f64,
    /// Track tension at the sprocket-side and tensioning-wheel-side ends of the lower run,
    /// kN/m (the upper run carries the latter).
    pub tension_sprocket: f64,
    pub tension_idler: f64,
    /// The suspension ends (δα, δβ, Δc; `da` = the sprocket-end wheel's compression).
    pub ends: SuspensionState,
    /// Track angles to the horizontal at the sprocket and idler in the world frame, rad.
    pub sprocket_angle: f64,
    pub idler_angle: f64,
    /// Angle at which each end wheel's outer side meets the surface, rad.
    pub outer_angle: [f64; 2],
    pub length_gain: f64,
    pub length_take_up: f64,
    /// What the length balance's residual is relative to, m ([`solve::length_scale`]).
    pub length_scale: f64,
    /// Total terrain reaction per track, kN, and its moment about the CG, kN m.
    pub reaction: f64,
    pub moment: f64,
    /// Scaled residuals (Newton's), equal to the relative ones.
    pub f: DVector<f64>,
}

impl GeneralState {
    /// Largest relative residual.
    pub fn residual(&self) -> f64 {
        self.f.iter().fold(0.0, |m, v| m.max(v.abs()))
    }
}

/// A wheel's part of an evaluation: its wrap integrals (over −a … b, §11.3).
#[derive(Debug, Clone, Copy)]
struct WheelPart {
    /// ∫ z^n cos φ dφ and ∫ z^n sin φ cos φ dφ over the wrap
    kf: f64,
    km: f64,
    phi_s: f64,
    wrap_max: f64,
}

/// The suspension ends' part of an evaluation.
#[derive(Debug, Clone, Copy)]
struct EndsPart {
    ends: SuspensionState,
    sin_aw: f64,
    sin_bw: f64,
    take_up: f64,
    t_idl: f64,
}

/// The residuals of one evaluation and what they are made of.
struct Terms {
    f: DVector<f64>,
    load: Vec<f64>,
    compression: Vec<f64>,
    reaction: f64,
    moment: f64,
    t_spr: f64,
    gain: f64,
    scale: f64,
}

/// Every element of one evaluation, so that a difference Jacobian recomputes only the
/// elements an unknown enters.
#[derive(Debug, Clone)]
struct Parts {
    spans: Vec<(Span, [f64; 3])>,
    wheels: Vec<WheelPart>,
    ends: EndsPart,
    sink: Vec<f64>,
    heave: f64,
    slope: f64,
}

/// ∫_0^φ z^n sin φ cos φ dφ for z = s − r(1 − cos φ) (the moment arm r sin φ of the wrap
/// pressure about the wheel axis), in closed form through dz = −r sin φ dφ.
fn wrap_moment(r: f64, s: f64, z: f64, n: f64) -> f64 {
    let z = z.max(0.0);
    let (sp, zp) = (pw(s, n + 1.0), pw(z, n + 1.0));
    ((sp * s - zp * z) / (n + 2.0) + (r - s) * (sp - zp) / (n + 1.0)) / (r * r)
}

/// The track's growth from the curved parts: ∫ (u^{n+1} − C)^{−1/2} du and
/// ∫ sqrt(P)/(sqrt(P + A²) + A) du, P = u^{n+1} − C, from z_lo to z_hi (a monotone span).
/// Where C is well below z_lo^{n+1} both integrands are smooth in w = ln u and are taken by
/// Gauss–Legendre panels in w; otherwise as differences of the valley forms.
fn monotone_integrals(n: f64, c: f64, a: f64, z_lo: f64, z_hi: f64) -> Option<(f64, f64)> {
    let np1 = n + 1.0;
    let lo_p = pw(z_lo, np1);
    if c.is_nan() || c >= lo_p || c >= pw(z_hi, np1) {
        return None;
    }
    let theta = (-0.5 * np1).exp();
    if c > theta * lo_p {
        let (g_hi, e_hi) = valley_half(n, c, a, z_hi)?;
        let (g_lo, e_lo) = valley_half(n, c, a, z_lo)?;
        return Some((g_hi - g_lo, e_hi - e_lo));
    }
    let (w0, w1) = (z_lo.ln(), z_hi.ln());
    let panels = ((w1 - w0).abs() / 0.5).ceil().max(1.0) as usize;
    let h = (w1 - w0) / panels as f64;
    let g = gl16();
    let mut acc = [0.0; 2];
    for i in 0..panels {
        let a0 = w0 + h * i as f64;
        let v = g.integrate_n(a0, a0 + h, |w| {
            let u = w.exp();
            let p = pw(u, np1) - c;
            let sp = p.sqrt();
            [u / sp, u * sp / ((p + a * a).sqrt() + a)]
        });
        acc[0] += v[0];
        acc[1] += v[1];
    }
    Some((acc[0], acc[1]))
}

/// ∫_{z_m}^{z} (u^{n+1} − C)^{−1/2} du and the length excess over the same part, for
/// C = z_m^{n+1} > 0 or C = 0 (the surface, n < 1), with A = sqrt((n+1)H/(2k)).
fn valley_half(n: f64, c: f64, a: f64, z: f64) -> Option<(f64, f64)> {
    let np1 = n + 1.0;
    let lq = if c == 0.0 {
        f64::NEG_INFINITY
    } else {
        c.ln() / np1 - z.ln()
    };
    if lq > 0.0 || (c == 0.0 && n >= 1.0) {
        return None;
    }
    let lq = lq.min(0.0);
    let shape = pw(z, 0.5 * (1.0 - n)) * shape_integral(n, lq);
    let cc = a / pw(z, 0.5 * np1);
    let excess = z * length_excess(n, lq, cc);
    if shape.is_finite() && excess.is_finite() {
        Some((shape, excess))
    } else {
        None
    }
}

/// The general problem: a track system, its layout, a terrain, and what every evaluation
/// needs computed once.
pub struct GeneralProblem<'a> {
    pub track: &'a TrackSystem,
    pub layout: Layout,
    pub terrain: Terrain,
    susp: Suspension<'a>,
    /// Hard-ground spring forces F_i⁰, kN per track.
    f0: Vec<f64>,
    /// x_G = L/2 − cg_offset, m.
    x_g: f64,
}

/// Number of unknowns for N wheels: 4(N−1) + N + 2.
pub fn unknown_count(wheels: usize) -> usize {
    5 * wheels - 2
}

impl<'a> GeneralProblem<'a> {
    pub fn new(track: &'a TrackSystem, layout: Layout, terrain: Terrain) -> Result<Self> {
        track.validate()?;
        terrain.validate()?;
        let susp = Suspension::new(track);
        let n = track.road_wheels as usize;
        let l = track.road_wheel_span;
        let x_g = 0.5 * l - layout.cg_offset;
        // hard ground: spring forces linear in the station, fixed by the terrain carrying
        // the weight with its resultant under the CG; the end wheels also carry the pulls
        // of the runs to the sprocket and idler (docs/model.md §11.2)
        let b = track.track_width;
        let t0 = track.initial_tension;
        let (pa, pb) = (
            b * t0 * track.sprocket_angle.sin(),
            b * t0 * track.idler_angle.sin(),
        );
        let sum = 0.5 * track.weight + pa + pb;
        let mom = -pa * x_g + pb * (l - x_g);
        let xs = &layout.stations;
        let mean = xs.iter().sum::<f64>() / n as f64;
        let sxx: f64 = xs.iter().map(|x| (x - mean) * (x - mean)).sum();
        let f0c = sum / n as f64;
        let f1 = (mom - f0c * n as f64 * (mean - x_g)) / sxx;
        let f0 = xs.iter().map(|x| f0c + f1 * (x - mean)).collect();
        Ok(GeneralProblem {
            track,
            layout,
            terrain,
            susp,
            f0,
            x_g,
        })
    }

    fn wheels(&self) -> usize {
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
    fn evaluate_with(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        ends_start: Option<SuspensionState>,
        length_scale: Option<f64>,
    ) -> Option<GeneralState> {
        let parts = self.parts(y, modes, ends_start)?;
        self.assemble(&parts, length_scale)
    }

    /// The wheel sinkages, hull heave and slope of the unknowns; None if not finite.
    fn hull_unknowns(&self, y: &DVector<f64>) -> Option<(Vec<f64>, f64, f64)> {
        let nw = self.wheels();
        let base = 4 * (nw - 1);
        if y.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let slope = y[base + nw + 1];
        if slope.abs() > 0.5 {
            return None;
        }
        let sink = (0..nw).map(|i| y[base + i].exp()).collect();
        Some((sink, y[base + nw] * self.track.road_wheel_radius, slope))
    }

    /// Every element of one evaluation (spans, wheels, the suspension ends) at y.
    fn parts(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        ends_start: Option<SuspensionState>,
    ) -> Option<Parts> {
        let nw = self.wheels();
        let ns = nw - 1;
        let (sink, heave, slope) = self.hull_unknowns(y)?;
        let spans = modes
            .iter()
            .take(ns)
            .enumerate()
            .map(|(j, &mode)| self.span_element(j, y, &sink, mode))
            .collect::<Option<Vec<_>>>()?;
        let wheels = sink
            .iter()
            .enumerate()
            .map(|(i, &s)| self.wheel_element(i, s, &spans))
            .collect::<Option<Vec<_>>>()?;
        let ends = self.ends_element(&sink, heave, slope, &spans, &wheels, ends_start)?;
        Some(Parts {
            spans,
            wheels,
            ends,
            sink,
            heave,
            slope,
        })
    }

    /// Span j: its shape and its three residuals (two tangencies, the extent).
    /// [`GeneralProblem::span_element`] through a memo of the element's inputs (its four
    /// unknowns, end sinkages, spacing and mode): spans alike — every span of the periodic
    /// start a cold solve begins from — are computed once a Jacobian, the copies moved to
    /// their stations.
    fn span_element_memo(
        &self,
        j: usize,
        y: &DVector<f64>,
        sink: &[f64],
        mode: SpanMode,
        memo: &mut SpanMemo,
    ) -> Option<(Span, [f64; 3])> {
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
        if let Some((_, (span, f), x0)) = memo.0.iter().find(|(k, _, _)| *k == key) {
            let shift = xs[j] - x0;
            let mut span = *span;
            span.x_l += shift;
            span.x_r += shift;
            return Some((span, *f));
        }
        let out = self.span_element(j, y, sink, mode)?;
        memo.0.push((key, out, xs[j]));
        Some(out)
    }

    fn span_element(
        &self,
        j: usize,
        y: &DVector<f64>,
        sink: &[f64],
        mode: SpanMode,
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
        if !(z_l > 0.0 && z_r > 0.0) {
            return None;
        }
        let a = (np1 * h / (2.0 * k)).sqrt();
        let a2 = a * a;
        let gap = xs[j + 1] - xs[j];
        let (tl, tr) = (sl / cl, sr / cr);
        let (pl, pr) = (pw(z_l, np1), pw(z_r, np1));
        let tangency = |t: f64, c: f64, p: f64| (a2 * t * t + c - p) / p;
        let (regime, c, flat, extent, excess, f_a, f_b) = match mode {
            SpanMode::Surface => {
                if phi_l < 0.0 || phi_r < 0.0 || n >= 1.0 {
                    return None;
                }
                let (gl, el) = valley_half(n, 0.0, a, z_l)?;
                let (gr, er) = valley_half(n, 0.0, a, z_r)?;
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
                        (c, tangency(tr, c, pr), omega)
                    }
                    SpanMode::Right => {
                        let c = pr - a2 * tr * tr;
                        (c, tangency(tl, c, pl), omega)
                    }
                    _ => {
                        let c = omega.exp() * pw(z_l * z_r, 0.5 * np1);
                        (c, tangency(tl, c, pl), tangency(tr, c, pr))
                    }
                };
                if phi_l >= 0.0 && phi_r >= 0.0 {
                    if c.is_nan() || c <= 0.0 {
                        return None;
                    }
                    let (gl, el) = valley_half(n, c, a, z_l)?;
                    let (gr, er) = valley_half(n, c, a, z_r)?;
                    (Regime::Valley, c, 0.0, a * (gl + gr), el + er, fa, fb)
                } else if phi_l < 0.0 && phi_r < 0.0 {
                    return None;
                } else {
                    let (lo, hi) = if phi_l < 0.0 { (z_l, z_r) } else { (z_r, z_l) };
                    let (g, e) = monotone_integrals(n, c, a, lo, hi)?;
                    (Regime::Monotone, c, 0.0, a * g, e, fa, fb)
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
            excess,
            x_l,
            x_r,
            tan_l: tl,
            tan_r: tr,
            ln_t_l: y[4 * j] - cl.ln(),
            ln_t_r: y[4 * j] - cr.ln(),
            arc_growth: r * (x_minus_sin(phi_l) + x_minus_sin(phi_r)),
        };
        Some((span, [f_a, f_b, f_ext]))
    }

    /// Wheel i's wrap from angle −a (toward the sprocket) to +b (toward the idler): the
    /// pressure's force and moment integrals; None if the wrap is empty (lift-off).
    fn wheel_element(&self, i: usize, s: f64, spans: &[(Span, [f64; 3])]) -> Option<WheelPart> {
        let n = self.terrain.n;
        let r = self.track.road_wheel_radius;
        let nw = self.wheels();
        let ns = nw - 1;
        let wh = Wheel::new(r, s);
        let k3 = wh.k3(n);
        let signed = |phi: f64| {
            if phi >= 0.0 {
                wh.k2(n, phi, k3)
            } else {
                -wh.k2(n, -phi, k3)
            }
        };
        let z_at = |phi: f64| s - 2.0 * r * (0.5 * phi).sin().powi(2);
        let mom_at = |phi: f64| wrap_moment(r, s, z_at(phi), n);
        let (kf, km, lo, hi) = match i {
            0 => {
                let pl = spans[0].0.phi_l;
                (
                    k3 + signed(pl),
                    mom_at(pl) - mom_at(wh.phi_s),
                    -wh.phi_s,
                    pl,
                )
            }
            _ if i == nw - 1 => {
                let pr = spans[ns - 1].0.phi_r;
                (
                    k3 + signed(pr),
                    mom_at(wh.phi_s) - mom_at(pr),
                    -pr,
                    wh.phi_s,
                )
            }
            _ => {
                let (pr, pl) = (spans[i - 1].0.phi_r, spans[i].0.phi_l);
                (signed(pr) + signed(pl), mom_at(pl) - mom_at(pr), -pr, pl)
            }
        };
        if hi <= lo || !kf.is_finite() {
            return None; // the wheel has lifted off the track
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
        })
    }

    /// The terrain's push along a wheel's wrapped track toward the idler, kN/m, where the
    /// exact wrap tension is chosen (0 with the paper's continuous tension).
    fn wrap_push(&self, w: &WheelPart) -> f64 {
        if self.layout.exact_wraps {
            self.terrain.k * self.track.road_wheel_radius * w.km
        } else {
            0.0
        }
    }

    /// The suspension ends at the end wheels' compressions and the upper-run tension.
    fn ends_element(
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
    fn terms(&self, parts: &Parts, length_scale: Option<f64>) -> Terms {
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
        let fw = fb + ns - 1;
        for i in 0..nw {
            let ki = self.layout.stiffness[i];
            let spring = if ki.is_finite() {
                (load[i] - self.f0[i]) / ki
            } else {
                0.0
            };
            f[fw + i] = (compression[i] - spring) / sink[i];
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
            t_spr,
            gain,
            scale,
        }
    }

    /// What the length balance's residual is relative to at a state: the larger of the
    /// gain and T |d(take-up)/dT| at the upper-run tension T (§6), the slope by a difference.
    fn length_scale_at(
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

    /// The state with its own length scale (a state evaluated at a fixed scale, as Newton
    /// does, differs from the fresh evaluation only in the length residual's divisor).
    fn with_own_scale(&self, mut st: GeneralState) -> GeneralState {
        let nw = self.wheels();
        let scale = self.length_scale_at(
            st.compression[0],
            st.compression[nw - 1],
            st.tension_idler,
            &st.ends,
            st.length_take_up,
            st.length_gain,
        );
        let last = st.f.len() - 1;
        st.f[last] = (st.length_gain - st.length_take_up) / scale;
        st.length_scale = scale;
        st
    }

    /// The state from the elements (`length_scale` None: computed).
    fn assemble(&self, parts: &Parts, length_scale: Option<f64>) -> Option<GeneralState> {
        let k = self.terrain.k;
        let r = self.track.road_wheel_radius;
        let nw = self.wheels();
        let tm = self.terms(parts, length_scale);
        let (wheels, e) = (&parts.wheels, &parts.ends);
        Some(GeneralState {
            spans: parts.spans.iter().map(|(s, _)| *s).collect(),
            sinkage: parts.sink.clone(),
            load: tm.load,
            compression: tm.compression,
            wrap_max_sinkage: wheels.iter().map(|w| w.wrap_max).collect(),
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
            f: tm.f,
        })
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
            y[base + i] = st.s.ln();
        }
        y[base + nw] = (st.s + st.susp.da) / self.track.road_wheel_radius;
        y[base + nw + 1] = 0.0;
        y
    }

    /// Per-unknown step sizes for the difference Jacobian and caps for Newton's steps.
    fn step_caps(&self) -> DVector<f64> {
        let nw = self.wheels();
        let ns = nw - 1;
        let mut c = DVector::zeros(unknown_count(nw));
        for j in 0..ns {
            c[4 * j] = 1.0;
            c[4 * j + 1] = 0.2;
            c[4 * j + 2] = 0.2;
            c[4 * j + 3] = 2.0;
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

    fn modes_of_state(&self, st: &GeneralState) -> Vec<SpanMode> {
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

    /// The unknown ω of span j read in `mode`, from its state.
    fn omega_for(&self, s: &Span, mode: SpanMode, gap: f64) -> f64 {
        match mode {
            SpanMode::Surface => s.flat / gap,
            SpanMode::Omega => (s.c / (s.z_l * s.z_r).powf(0.5 * (self.terrain.n + 1.0))).ln(),
            _ => 0.0,
        }
    }

    /// The unknowns `y` of state `st` re-read in new modes (only ω changes).
    fn remap(&self, y: &DVector<f64>, st: &GeneralState, modes: &[SpanMode]) -> DVector<f64> {
        let mut y = y.clone();
        for (j, s) in st.spans.iter().enumerate() {
            let gap = self.layout.stations[j + 1] - self.layout.stations[j];
            y[4 * j + 3] = self.omega_for(s, modes[j], gap);
        }
        y
    }

    /// The Jacobian of the residuals by forward differences (backward where the forward
    /// side leaves the domain), at the length scale of `st`: each column recomputes only
    /// the elements its unknown enters (a span; a wheel's wrap; the suspension ends) and
    /// reassembles the residuals.
    pub(crate) fn jacobian(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        st: &GeneralState,
    ) -> Option<DMatrix<f64>> {
        let m = y.len();
        let scale = Some(st.length_scale);
        let base = self.parts(y, modes, Some(st.ends))?;
        let f0 = self.terms(&base, scale).f;
        let mut jac = DMatrix::zeros(m, m);
        let mut yp = y.clone();
        // one working copy, perturbed in place and restored from `base` after each column
        let mut work = base.clone();
        let mut memo = SpanMemo::default();
        for c in 0..m {
            let h = 1e-7 * (1.0 + y[c].abs());
            let y0 = y[c];
            let mut column = None;
            for step in [h, -h] {
                yp[c] = y0 + step;
                let ok = self
                    .perturb(&mut work, &yp, c, modes, st, &mut memo)
                    .is_some();
                if ok {
                    column = Some((self.terms(&work, scale).f - &f0) / step);
                }
                self.restore(&mut work, &base, c);
                if ok {
                    break;
                }
            }
            yp[c] = y0;
            jac.set_column(c, &column?);
        }
        Some(jac)
    }

    /// The elements of `p` (equal to the base) with unknown `c` changed to `yp[c]`,
    /// recomputing in place only those it enters; None outside the domain (then `p` is
    /// partly changed: [`GeneralProblem::restore`] puts it back).
    fn perturb(
        &self,
        p: &mut Parts,
        yp: &DVector<f64>,
        c: usize,
        modes: &[SpanMode],
        st: &GeneralState,
        memo: &mut SpanMemo,
    ) -> Option<()> {
        let nw = self.wheels();
        let ns = nw - 1;
        let hull = 4 * ns;
        let ends = if c < hull {
            let j = c / 4;
            p.spans[j] = self.span_element_memo(j, yp, &p.sink, modes[j], memo)?;
            match c % 4 {
                1 => p.wheels[j] = self.wheel_element(j, p.sink[j], &p.spans)?,
                2 => p.wheels[j + 1] = self.wheel_element(j + 1, p.sink[j + 1], &p.spans)?,
                _ => {}
            }
            // the upper-run tension is the last span's
            j == ns - 1 && c % 4 != 1
        } else if c < hull + nw {
            let i = c - hull;
            p.sink[i] = yp[c].exp();
            for j in [i.wrapping_sub(1), i] {
                if j < ns {
                    p.spans[j] = self.span_element_memo(j, yp, &p.sink, modes[j], memo)?;
                }
            }
            p.wheels[i] = self.wheel_element(i, p.sink[i], &p.spans)?;
            i == 0 || i == nw - 1
        } else if c == hull + nw {
            p.heave = yp[c] * self.track.road_wheel_radius;
            true
        } else {
            p.slope = yp[c];
            if p.slope.abs() > 0.5 {
                return None;
            }
            true
        };
        if ends {
            p.ends = self.ends_element(
                &p.sink,
                p.heave,
                p.slope,
                &p.spans,
                &p.wheels,
                Some(st.ends),
            )?;
        }
        Some(())
    }

    /// Undo [`GeneralProblem::perturb`] of unknown `c`: every element it may have changed,
    /// copied back from `base`.
    fn restore(&self, p: &mut Parts, base: &Parts, c: usize) {
        let nw = self.wheels();
        let ns = nw - 1;
        let hull = 4 * ns;
        if c < hull {
            let j = c / 4;
            p.spans[j] = base.spans[j];
            p.wheels[j] = base.wheels[j];
            p.wheels[j + 1] = base.wheels[j + 1];
        } else if c < hull + nw {
            let i = c - hull;
            p.sink[i] = base.sink[i];
            for j in [i.wrapping_sub(1), i] {
                if j < ns {
                    p.spans[j] = base.spans[j];
                }
            }
            p.wheels[i] = base.wheels[i];
        } else {
            p.heave = base.heave;
            p.slope = base.slope;
        }
        p.ends = base.ends;
    }

    /// Newton from y0 in fixed modes: a difference Jacobian, kept (chord steps) while a full
    /// step reduces the residuals fourfold, renewed otherwise; a backtracking line search on
    /// the sum of squares. Ok: the unknowns and the state evaluated afresh there, at most
    /// [`ACCEPT`] (as a rule [`POLISHED`]); Err: the last iterate and why.
    pub fn newton(&self, y0: DVector<f64>, modes: &[SpanMode], max_iter: usize) -> NewtonOutcome {
        self.newton_lu(y0, modes, max_iter, None).0
    }

    /// [`GeneralProblem::newton`] starting from a factorized Jacobian (a nearby point's, in
    /// a sweep: chord steps with it first), handing back the last factorization.
    pub fn newton_lu(
        &self,
        y0: DVector<f64>,
        modes: &[SpanMode],
        max_iter: usize,
        lu_in: Option<Lu>,
    ) -> (NewtonOutcome, Option<Lu>) {
        let mut lu = lu_in;
        let out = self.newton_inner(y0, modes, max_iter, &mut lu);
        (out, lu)
    }

    fn newton_inner(
        &self,
        y0: DVector<f64>,
        modes: &[SpanMode],
        max_iter: usize,
        lu: &mut Option<Lu>,
    ) -> NewtonOutcome {
        let mut y = y0;
        let Some(first) = self.evaluate(&y, modes, None) else {
            return Err(Stop {
                iterations: 0,
                residual: f64::NAN,
                last: None,
                reason: "start point not admissible",
            });
        };
        let scale = Some(first.length_scale);
        let mut st = first;
        let caps = self.step_caps();
        let mut it = 0;
        let mut fresh = false;
        let finish = |y: DVector<f64>, st: GeneralState, it: usize, reason: &'static str| {
            // the state returned is the evaluation at y with its own length scale
            let st = self.with_own_scale(st);
            if st.residual() <= ACCEPT {
                Ok((y, st, it))
            } else {
                Err(Stop {
                    iterations: it,
                    residual: st.residual(),
                    last: Some(Box::new((y, st))),
                    reason,
                })
            }
        };
        while it < max_iter {
            let res = st.residual();
            if res <= POLISHED {
                return finish(y, st, it, "converged");
            }
            it += 1;
            if lu.is_none() {
                let Some(jac) = self.jacobian(&y, modes, &st) else {
                    return finish(y, st, it, "Jacobian not available");
                };
                let Some(inv) = invert(jac) else {
                    return finish(y, st, it, "singular Jacobian");
                };
                *lu = Some(inv);
                fresh = true;
            }
            let dy = match lu.as_ref() {
                Some(inv) => -(inv * &st.f),
                None => continue,
            };
            if dy.iter().any(|v| !v.is_finite()) {
                if fresh {
                    return finish(y, st, it, "singular Jacobian");
                }
                *lu = None;
                continue;
            }
            let mut cap: f64 = 1.0;
            for (d, c) in dy.iter().zip(caps.iter()) {
                if d.abs() > *c {
                    cap = cap.min(c / d.abs());
                }
            }
            let f0 = st.f.norm_squared();
            let mut lam = cap;
            let mut accepted = None;
            for _ in 0..40 {
                let yn = &y + &dy * lam;
                if let Some(sn) = self.evaluate_with(&yn, modes, Some(st.ends), scale) {
                    let f1 = sn.f.norm_squared();
                    if f1 < f0 * (1.0 - 1e-4 * lam) || (res < TOLERANCE && f1 <= f0) {
                        accepted = Some((yn, sn, f1));
                        break;
                    }
                }
                lam *= 0.5;
                if !fresh && lam < 0.2 * cap {
                    break; // a stale Jacobian: renew it rather than crawl
                }
            }
            match accepted {
                Some((yn, sn, f1)) => {
                    // Broyden's update of the inverse (Sherman–Morrison), kept while it
                    // converges well; renewed from differences otherwise
                    if f1 > 0.25 * f0 {
                        *lu = None;
                    } else if let Some(inv) = lu.as_mut() {
                        let step = &yn - &y;
                        let df = &sn.f - &st.f;
                        let h_df = &*inv * &df;
                        let denom = step.dot(&h_df);
                        if denom.abs() > 1e-300 && denom.is_finite() {
                            // H += (s − H Δf) (sᵀ H) / (sᵀ H Δf), as one rank-one update
                            // in place (no temporary matrices)
                            let row = inv.tr_mul(&step);
                            inv.ger(1.0 / denom, &(&step - &h_df), &row, 1.0);
                        }
                    }
                    fresh = false;
                    y = yn;
                    st = sn;
                }
                None if !fresh => *lu = None,
                None => return finish(y, st, it, "line search failed"),
            }
        }
        finish(y, st, it, "iteration limit")
    }

    /// Newton with the modes re-chosen where a run ends outside its mode's range (a flat
    /// part of negative length, a valley whose C falls to 0 for n < 1): at most a few
    /// switches, each continuing from the last iterate.
    pub fn run(&self, y0: DVector<f64>, modes: Vec<SpanMode>, max_iter: usize) -> RunOutcome {
        let mut y = y0;
        let mut modes = modes;
        let mut spent = 0;
        let n = self.terrain.n;
        // the spans already moved off the surface once in this run
        let mut off_surface = vec![false; modes.len()];
        for _ in 0..6 {
            match self.newton(y.clone(), &modes, max_iter) {
                Ok((yn, st, it)) => {
                    spent += it;
                    // a flat part of negative length: the span is a valley
                    let mut next = modes.clone();
                    for (j, s) in st.spans.iter().enumerate() {
                        if modes[j] == SpanMode::Surface && s.flat < 0.0 {
                            next[j] = SpanMode::Omega;
                        }
                    }
                    if next == modes {
                        return Ok((yn, st, spent, modes));
                    }
                    y = self.remap(&yn, &st, &next);
                    for j in 0..next.len() {
                        if modes[j] == SpanMode::Surface && next[j] == SpanMode::Omega {
                            // just off the surface: C a small fraction of the ends' z^{n+1};
                            // where the span has come back to the surface once already, a
                            // far smaller one (for n < 1 a valley barely off the surface has
                            // C ~ e^{-80} of it: starting at e^{-8} cycles between the modes)
                            y[4 * j + 3] = if off_surface[j] { -80.0 } else { -8.0 };
                            off_surface[j] = true;
                        }
                    }
                    modes = next;
                }
                Err(stop) => {
                    spent += stop.iterations;
                    let Some(last) = &stop.last else {
                        return Err(Stop {
                            iterations: spent,
                            ..stop
                        });
                    };
                    let (yl, sl) = &**last;
                    // a valley whose C is heading for 0 with n < 1: the span is on the
                    // surface; a span near a regime change read from its shallower end
                    let mut next = self.modes_of_state(sl);
                    for (j, s) in sl.spans.iter().enumerate() {
                        let zs = (s.z_l * s.z_r).powf(0.5 * (n + 1.0));
                        if n < 1.0 && s.regime == Regime::Valley && s.c < 1e-3 * zs {
                            next[j] = SpanMode::Surface;
                        }
                    }
                    if next == modes {
                        return Err(Stop {
                            iterations: spent,
                            ..stop
                        });
                    }
                    y = self.remap(yl, sl, &next);
                    modes = next;
                }
            }
        }
        Err(Stop {
            iterations: spent,
            residual: f64::NAN,
            last: None,
            reason: "span regimes kept changing",
        })
    }
}

/// The inverse of an (approximate) Jacobian of the general problem: a difference
/// Jacobian's, then Broyden-updated.
pub type Lu = DMatrix<f64>;

/// The inverse of a square matrix by Gauss–Jordan elimination with partial pivoting, on
/// contiguous rows (the inner loops vectorize: ~4× fewer instructions than the generic
/// column-major inverse at the general model's 5N − 2 unknowns). None if singular.
pub fn invert(a: DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    if n != a.ncols() {
        return None;
    }
    let w = 2 * n;
    // [A | I], row-major
    let mut m = vec![0.0; n * w];
    for i in 0..n {
        for j in 0..n {
            m[i * w + j] = a[(i, j)];
        }
        m[i * w + n + i] = 1.0;
    }
    for c in 0..n {
        let p = (c..n)
            .max_by(|&x, &y| m[x * w + c].abs().total_cmp(&m[y * w + c].abs()))
            .unwrap_or(c);
        let piv = m[p * w + c];
        if piv == 0.0 || !piv.is_finite() {
            return None;
        }
        if p != c {
            for j in 0..w {
                m.swap(p * w + j, c * w + j);
            }
        }
        let inv_piv = 1.0 / piv;
        for v in &mut m[c * w + c..(c + 1) * w] {
            *v *= inv_piv;
        }
        // the columns left of c are eliminated already: only c .. 2n change
        let (lo, hi) = (c, w);
        let (before, rest) = m.split_at_mut(c * w);
        let (pivot_row, after) = rest.split_at_mut(w);
        let pivot = &pivot_row[lo..hi];
        let eliminate = |row: &mut [f64]| {
            let f = row[c];
            if f != 0.0 {
                let dst = &mut row[lo..hi];
                let len = dst.len();
                // equal lengths, known to the compiler: the loop vectorizes
                for (x, &y) in dst.iter_mut().zip(&pivot[..len]) {
                    *x -= f * y;
                }
            }
        };
        before.chunks_exact_mut(w).for_each(eliminate);
        after.chunks_exact_mut(w).for_each(eliminate);
    }
    let mut out = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            out[(i, j)] = m[i * w + n + j];
        }
    }
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// Why a Newton run stopped short, with its last iterate.
#[derive(Debug, Clone)]
pub struct Stop {
    pub iterations: usize,
    pub residual: f64,
    pub last: Option<Box<(DVector<f64>, GeneralState)>>,
    pub reason: &'static str,
}

/// A Newton run's outcome: (unknowns, state, iterations) or why it stopped.
pub type NewtonOutcome = std::result::Result<(DVector<f64>, GeneralState, usize), Stop>;

/// [`GeneralProblem::run`]'s outcome: a Newton outcome with the modes it ended in.
pub type RunOutcome = std::result::Result<(DVector<f64>, GeneralState, usize, Vec<SpanMode>), Stop>;

/// A solved general problem.
#[derive(Debug, Clone)]
pub struct GeneralSolution {
    pub state: GeneralState,
    pub unknowns: DVector<f64>,
    /// How each span's unknowns are read ([`GeneralProblem::evaluate`] at `unknowns` in
    /// these modes gives `state` again).
    pub modes: Vec<SpanMode>,
    pub iterations: usize,
    pub residual: f64,
    /// Continuation steps in the layout from the periodic one (0: direct).
    pub continuation_steps: usize,
}

/// Solve the general model: from the periodic solution of the same track system (its
/// layout with the CG at the middle, equal spacing and springs), directly, and where that
/// fails by a continuation in the layout from the periodic one.
pub fn solve_general(
    track: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
) -> Result<GeneralSolution> {
    let periodic = solve::solve(&track.without_layout(), terrain, Geometry::Exact)?;
    let target = GeneralProblem::new(track, layout.clone(), terrain)?;
    let mut iterations = periodic.iterations;
    let y0 = target.unknowns_from_periodic(&periodic.state);
    let ns = track.road_wheels as usize - 1;
    let ps = &periodic.state;
    let surface = ps.ln_q == f64::NEG_INFINITY;
    let c0 = if surface {
        0.0
    } else {
        ps.z_c.powf(target.terrain.n + 1.0) * ((target.terrain.n + 1.0) * ps.ln_q).exp()
    };
    let modes0 = target.modes_for(&vec![(ps.phi_c, ps.phi_c, c0, ps.z_c, ps.z_c, surface); ns]);
    let y0 = {
        let mut y = y0;
        for j in 0..ns {
            if modes0[j] == SpanMode::Omega {
                y[4 * j + 3] = (target.terrain.n + 1.0) * ps.ln_q;
            }
        }
        y
    };
    let done = |st: GeneralState,
                y: DVector<f64>,
                modes: Vec<SpanMode>,
                iterations: usize,
                steps: usize| GeneralSolution {
        residual: st.residual(),
        state: st,
        unknowns: y,
        modes,
        iterations,
        continuation_steps: steps,
    };
    match target.run(y0.clone(), modes0.clone(), 40) {
        Ok((y, st, it, m)) => return Ok(done(st, y, m, iterations + it, 0)),
        Err(stop) => iterations += stop.iterations,
    }
    // continuation from the periodic layout, secant-predicted, the step halved on failure
    let start = Layout::periodic(track);
    let mut lam: f64 = 0.0;
    let mut step: f64 = 0.25;
    let (y_start, modes_start) = (y0.clone(), modes0.clone());
    let mut y = y0;
    let mut modes = modes0;
    let mut prev: Option<(f64, DVector<f64>)> = None;
    let mut steps = 0;
    let mut last: Option<(GeneralState, Stop)> = None;
    let mut reached: Option<GeneralState> = None;
    // the wheel sinkages at the last two layouts reached, for the failure's diagnosis
    let mut trail: Vec<(f64, Vec<f64>)> = vec![(0.0, vec![periodic.state.s; ns + 1])];
    while lam < 1.0 {
        let next = (lam + step).min(1.0);
        let p = GeneralProblem::new(track, layout.blend(&start, next), terrain)?;
        let guess = match &prev {
            Some((lp, yp)) => &y + (&y - yp) * ((next - lam) / (lam - lp)),
            None => y.clone(),
        };
        // from the prediction, from the last layout's solution, and from the periodic start
        // itself (past a span's change of regime — a valley reaching the surface — the
        // carried modes can cycle where a start in the periodic modes does not)
        let attempt = p
            .run(guess, modes.clone(), 30)
            .or_else(|_| p.run(y.clone(), modes.clone(), 30))
            .or_else(|_| p.run(y_start.clone(), modes_start.clone(), 40));
        match attempt {
            Ok((yn, st, it, run_modes)) => {
                iterations += it;
                steps += 1;
                if next >= 1.0 {
                    return Ok(done(st, yn, run_modes, iterations, steps));
                }
                modes = run_modes;
                let next_modes = p.modes_of_state(&st);
                if next_modes == modes {
                    prev = Some((lam, y));
                    y = yn;
                } else {
                    // ω means something else now: no secant across the change
                    prev = None;
                    y = p.remap(&yn, &st, &next_modes);
                    modes = next_modes;
                }
                lam = next;
                step = (step * 1.5).min(0.5);
                trail.push((lam, st.sinkage.clone()));
                reached = Some(st);
            }
            Err(stop) => {
                iterations += stop.iterations;
                last = reached.clone().map(|st| (st, stop));
                step *= 0.5;
                if step < 1e-3 {
                    break;
                }
            }
        }
    }
    let (residual, why) = match &last {
        Some((_, stop)) => (stop.residual, stop.reason),
        None => (f64::NAN, "no step taken"),
    };
    let mut reason = format!(
        "general model: the continuation in the layout from the periodic one stopped at {:.1} % \
         of the way ({why})",
        100.0 * lam
    );
    // what the design does where the continuation stopped: a wheel rising out of the
    // terrain or sinking past its radius, as reached or extrapolated to the full layout
    let mut outside: Option<(OutsideReason, Option<usize>)> = None;
    if let Some((st, _)) = &last {
        let smax = st.sinkage.iter().cloned().fold(0.0, f64::max);
        let (imin, smin) = st
            .sinkage
            .iter()
            .cloned()
            .enumerate()
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
        if smin < 0.05 * smax {
            reason.push_str(&format!(
                "; road wheel {} (from the sprocket end) is rising out of the terrain (sinkage \
                 {:.3e} m against {:.3e} m at the deepest): the contact would end before it, \
                 which the model does not represent",
                imin + 1,
                smin,
                smax
            ));
            outside = Some((OutsideReason::WheelLiftsOff, Some(imin + 1)));
        }
        if smax >= track.road_wheel_radius {
            reason.push_str("; a wheel sinks deeper than its radius (the hull meets the terrain)");
            let deepest = st.sinkage.iter().position(|&v| v == smax).map(|i| i + 1);
            outside.get_or_insert((OutsideReason::HullMeetsTerrain, deepest));
        }
        // the sinkages extrapolated from the last two layouts reached to the full one
        if let [.., (l0, s0), (l1, s1)] = trail.as_slice() {
            if smin >= 0.05 * smax && smax < track.road_wheel_radius && l1 > l0 {
                let at_full: Vec<f64> = s0
                    .iter()
                    .zip(s1)
                    .map(|(a, b)| b + (b - a) / (l1 - l0) * (1.0 - l1))
                    .collect();
                let deepest = at_full.iter().cloned().fold(0.0, f64::max);
                if let Some(i) = at_full.iter().position(|&v| v <= 0.02 * deepest) {
                    reason.push_str(&format!(
                        "; extrapolated to the full layout, road wheel {} (from the sprocket end) \
                         would rise out of the terrain: probably outside the model",
                        i + 1
                    ));
                    outside = Some((OutsideReason::WheelLiftsOff, Some(i + 1)));
                } else if deepest >= track.road_wheel_radius {
                    reason.push_str(
                        "; extrapolated to the full layout, a wheel would sink deeper than its \
                         radius: probably outside the model",
                    );
                    let i = at_full.iter().position(|&v| v == deepest).map(|i| i + 1);
                    outside = Some((OutsideReason::HullMeetsTerrain, i));
                }
            }
        }
    }
    Err(match outside {
        Some((why, wheel)) => Error::OutsideModel {
            iterations,
            residual,
            reason: why,
            wheel,
            detail: reason,
        },
        None => Error::NoConvergence {
            iterations,
            residual,
            reason,
        },
    })
}

/// One piece of the contact along x.
#[derive(Debug, Clone, Copy)]
enum Piece {
    /// Road wheel `i`'s wrap (the outer side of an end wheel included).
    Wrap { i: usize },
    /// A curved part of span j on the terrain, given as the curve from its (possibly
    /// virtual) minimum: z at x is `curve.z_of_xi(xi0 + dir (x − x0))`.
    Curve {
        curve: Curve,
        x0: f64,
        xi0: f64,
        dir: f64,
    },
    /// A monotone span with C ≤ 0 (no minimum at all): z from ∫ (u^{n+1} − C)^{−1/2} du.
    Rising {
        c: f64,
        a: f64,
        z_lo: f64,
        z_hi: f64,
        x_lo: f64,
        dir: f64,
    },
    /// The flat part of a span on the surface.
    Flat,
}

/// The solved contact of the general model, for sampling: pieces in order along x.
#[derive(Debug, Clone)]
pub struct GeneralCurve {
    pub k: f64,
    pub n: f64,
    pub r: f64,
    sinkage: Vec<f64>,
    stations: Vec<f64>,
    /// (x_start, x_end, piece)
    pieces: Vec<(f64, f64, Piece)>,
}

impl GeneralCurve {
    pub fn new(track: &TrackSystem, layout: &Layout, terrain: Terrain, st: &GeneralState) -> Self {
        let (k, n) = (terrain.k, terrain.n);
        let r = track.road_wheel_radius;
        let xs = &layout.stations;
        let nw = xs.len();
        let mut pieces = Vec::new();
        let wrap_end = |i: usize, angle: f64| xs[i] + r * angle.sin();
        // the end wheels' wraps split at their axes: the outer part, down from the surface,
        // is sampled graded toward it
        let start = wrap_end(0, -st.outer_angle[0]);
        let first = st.spans[0].x_l;
        if first > xs[0] {
            pieces.push((start, xs[0], Piece::Wrap { i: 0 }));
            pieces.push((xs[0], first, Piece::Wrap { i: 0 }));
        } else {
            pieces.push((start, first, Piece::Wrap { i: 0 }));
        }
        for (j, s) in st.spans.iter().enumerate() {
            let a = ((n + 1.0) * s.h / (2.0 * k)).sqrt();
            let curve = |z_end: f64, z_m: f64, extent: f64| Curve {
                k,
                n,
                r,
                l: 1.0,
                wheels: 2,
                s: st.sinkage[j],
                z_m,
                z_c: z_end,
                ln_q: if z_m > 0.0 {
                    (z_m / z_end).ln()
                } else {
                    f64::NEG_INFINITY
                },
                x_c: extent,
                x0: 0.0,
                h: s.h,
                phi_s: 0.0,
            };
            match s.regime {
                Regime::Valley | Regime::Surface => {
                    let z_m = if s.regime == Regime::Valley {
                        s.c.powf(1.0 / (n + 1.0))
                    } else {
                        0.0
                    };
                    let c = if z_m > 0.0 { s.c } else { 0.0 };
                    let gl = a * valley_half(n, c, a, s.z_l).map_or(f64::NAN, |v| v.0);
                    let gr = a * valley_half(n, c, a, s.z_r).map_or(f64::NAN, |v| v.0);
                    let x_min_l = s.x_l + gl;
                    let x_min_r = s.x_r - gr;
                    pieces.push((
                        s.x_l,
                        x_min_l,
                        Piece::Curve {
                            curve: curve(s.z_l, z_m, gl),
                            x0: x_min_l,
                            xi0: 0.0,
                            dir: -1.0,
                        },
                    ));
                    if s.regime == Regime::Surface && s.flat > 0.0 {
                        pieces.push((x_min_l, x_min_r, Piece::Flat));
                    }
                    pieces.push((
                        x_min_r,
                        s.x_r,
                        Piece::Curve {
                            curve: curve(s.z_r, z_m, gr),
                            x0: x_min_r,
                            xi0: 0.0,
                            dir: 1.0,
                        },
                    ));
                }
                Regime::Monotone => {
                    let descending = s.phi_l < 0.0;
                    let (z_lo, z_hi) = if descending {
                        (s.z_l, s.z_r)
                    } else {
                        (s.z_r, s.z_l)
                    };
                    let (x_lo, dir) = if descending {
                        (s.x_l, 1.0)
                    } else {
                        (s.x_r, -1.0)
                    };
                    let piece = if s.c > 0.0 {
                        let z_m = s.c.powf(1.0 / (n + 1.0));
                        let g = |z: f64| a * valley_half(n, s.c, a, z).map_or(f64::NAN, |v| v.0);
                        Piece::Curve {
                            curve: curve(z_hi, z_m, g(z_hi)),
                            x0: x_lo,
                            xi0: g(z_lo),
                            dir,
                        }
                    } else {
                        Piece::Rising {
                            c: s.c,
                            a,
                            z_lo,
                            z_hi,
                            x_lo,
                            dir,
                        }
                    };
                    pieces.push((s.x_l, s.x_r, piece));
                }
            }
            if j + 1 < nw - 1 {
                pieces.push((s.x_r, st.spans[j + 1].x_l, Piece::Wrap { i: j + 1 }));
            } else {
                let end = wrap_end(nw - 1, st.outer_angle[1]);
                let last = xs[nw - 1];
                if s.x_r < last {
                    pieces.push((s.x_r, last, Piece::Wrap { i: j + 1 }));
                    pieces.push((last, end, Piece::Wrap { i: j + 1 }));
                } else {
                    pieces.push((s.x_r, end, Piece::Wrap { i: j + 1 }));
                }
            }
        }
        GeneralCurve {
            k,
            n,
            r,
            sinkage: st.sinkage.clone(),
            stations: xs.clone(),
            pieces,
        }
    }

    /// (x_min, x_max) of the contact.
    pub fn extent(&self) -> (f64, f64) {
        (self.pieces[0].0, self.pieces[self.pieces.len() - 1].1)
    }

    fn z_in(&self, piece: &Piece, x: f64) -> (f64, Segment) {
        match *piece {
            Piece::Wrap { i } => {
                let d = x - self.stations[i];
                let root = (self.r * self.r - d * d).max(0.0).sqrt();
                let z = (self.sinkage[i] - d * d / (self.r + root)).max(0.0);
                let outer = (i == 0 && d < 0.0) || (i == self.stations.len() - 1 && d > 0.0);
                (
                    z,
                    if outer {
                        Segment::OuterWheel
                    } else {
                        Segment::Wheel
                    },
                )
            }
            Piece::Curve {
                curve,
                x0,
                xi0,
                dir,
            } => {
                let xi = (xi0 + dir * (x - x0)).clamp(0.0, curve.x_c);
                (curve.z_of_xi(xi, None), Segment::Terrain)
            }
            Piece::Rising {
                c,
                a,
                z_lo,
                z_hi,
                x_lo,
                dir,
            } => {
                let target = dir * (x - x_lo);
                let n = self.n;
                let x_of = |z: f64| a * monotone_integrals(n, c, a, z_lo, z).map_or(0.0, |v| v.0);
                // safeguarded Newton in z, dx/dz = A (z^{n+1} − C)^{−1/2}
                let (mut lo, mut hi) = (z_lo, z_hi);
                let mut z = z_lo + (z_hi - z_lo) * (target / x_of(z_hi)).clamp(0.0, 1.0);
                for _ in 0..100 {
                    let f = if z <= z_lo { -target } else { x_of(z) - target };
                    if f > 0.0 {
                        hi = z;
                    } else {
                        lo = z;
                    }
                    let d = f * (z.powf(n + 1.0) - c).sqrt() / a;
                    let mut next = z - d;
                    if !(next > lo && next < hi) {
                        next = 0.5 * (lo + hi);
                    }
                    if (next - z).abs() <= 1e-15 * z_hi || hi - lo <= 1e-15 * z_hi {
                        z = next;
                        break;
                    }
                    z = next;
                }
                (z, Segment::Terrain)
            }
            Piece::Flat => (0.0, Segment::Flat),
        }
    }

    /// Sinkage and segment at x (m from the sprocket-end road-wheel axis); 0 outside.
    pub fn sinkage_at(&self, x: f64) -> (f64, Segment) {
        if x.is_nan() {
            return (f64::NAN, Segment::Terrain);
        }
        let (lo, hi) = self.extent();
        if x < lo || x > hi {
            return (0.0, Segment::OuterWheel);
        }
        let idx = self
            .pieces
            .partition_point(|p| p.1 < x)
            .min(self.pieces.len() - 1);
        self.z_in(&self.pieces[idx].2, x)
    }

    /// The whole contact sampled with about `points_per_span` points per wheel spacing,
    /// shared between the pieces by length (each with its ends, at least 3 points).
    pub fn profile(&self, points_per_span: usize) -> Profile {
        let (lo, hi) = self.extent();
        let spans = (self.stations.len() - 1) as f64;
        let mean_gap = self.stations[self.stations.len() - 1] / spans;
        let density = points_per_span as f64 / mean_gap;
        let mut p = Profile::default();
        for &(a, b, ref piece) in &self.pieces {
            // by length, and a quarter span's worth at least on every piece that is not
            // flat (the curved parts near the surface are short, their pressure steep)
            let least = match piece {
                Piece::Flat => 3,
                _ => (points_per_span / 4).max(3),
            };
            let m = (((b - a) * density) as usize).max(least);
            // graded toward an end where the pressure falls to zero (it does so like a
            // power of the distance: n at the outer ends of the contact, 2n/(1 − n) where a
            // curve comes down to the surface), so that the profile integrates accurately
            let zero_end = match *piece {
                Piece::Wrap { .. } if a == lo => Some(true),
                Piece::Wrap { .. } if b == hi => Some(false),
                Piece::Curve { curve, dir, .. } if curve.z_m == 0.0 => Some(dir > 0.0),
                _ => None,
            };
            for i in 0..m {
                let u = i as f64 / (m - 1) as f64;
                let x = if i == m - 1 {
                    b
                } else {
                    match zero_end {
                        Some(true) => a + (b - a) * u * u * u,
                        Some(false) => b - (b - a) * (1.0 - u).powi(3),
                        None => a + (b - a) * u,
                    }
                };
                let (z, seg) = self.z_in(piece, x);
                p.push_point(x, z, self.k, self.n, seg);
            }
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Spans alike come out of the memo as they would from their own evaluation: the
    /// shape the same to the bit, the positions moved to the station and the extent
    /// residual (a difference of positions) to round-off.
    #[test]
    fn span_memo_equals_direct_evaluation() {
        let t = crate::presets::paper_vehicle("I").unwrap();
        let terrain = Terrain { k: 2000.0, n: 0.8 };
        let periodic = solve::solve(&t, terrain, Geometry::Exact).unwrap();
        let p = GeneralProblem::new(&t, Layout::of(&t).unwrap(), terrain).unwrap();
        let mut y = p.unknowns_from_periodic(&periodic.state);
        let ns = t.road_wheels as usize - 1;
        for j in 0..ns {
            // a valley read by ω, as a cold solve starts it
            y[4 * j + 3] = (terrain.n + 1.0) * periodic.state.ln_q;
        }
        let sink: Vec<f64> = (0..=ns).map(|i| y[4 * ns + i].exp()).collect();
        let mode = SpanMode::Omega;
        let mut memo = SpanMemo::default();
        for j in 0..ns {
            let (a, fa) = p.span_element(j, &y, &sink, mode).unwrap();
            let (b, fb) = p.span_element_memo(j, &y, &sink, mode, &mut memo).unwrap();
            assert_eq!((fa[0], fa[1]), (fb[0], fb[1]));
            assert!((fa[2] - fb[2]).abs() <= 1e-14, "{j}: {fa:?} {fb:?}");
            assert_eq!(
                (a.h, a.c, a.excess, a.extent),
                (b.h, b.c, b.excess, b.extent)
            );
            assert!((a.x_l - b.x_l).abs() <= 1e-14 * t.road_wheel_span, "{j}");
            assert!((a.x_r - b.x_r).abs() <= 1e-14 * t.road_wheel_span, "{j}");
        }
        // every span alike: computed once
        assert_eq!(memo.0.len(), 1);
    }

    #[test]
    fn invert_matches_the_generic_inverse_and_refuses_singular_matrices() {
        // deterministic, well-conditioned but pivoting-heavy matrices of the model's sizes
        for n in [1usize, 2, 5, 13, 33] {
            let a = DMatrix::from_fn(n, n, |i, j| {
                let x = ((i * 7 + j * 13 + 3) % 17) as f64 / 17.0 - 0.5;
                x + if (i + 3) % n == j { 2.0 } else { 0.0 }
            });
            let ours = invert(a.clone()).unwrap();
            let theirs = a.clone().try_inverse().unwrap();
            let err = (&ours - &theirs).abs().max();
            assert!(err <= 1e-12 * theirs.abs().max(), "n = {n}: {err:e}");
            let id = &a * &ours - DMatrix::identity(n, n);
            assert!(id.abs().max() <= 1e-12, "n = {n}");
        }
        let mut s = DMatrix::identity(4, 4);
        s.set_row(2, &s.row(1).clone_owned());
        assert!(invert(s).is_none());
        assert!(invert(DMatrix::zeros(3, 2)).is_none());
    }
}
