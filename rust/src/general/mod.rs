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
//! length conserved. Newton with a difference Jacobian and Broyden updates, from the periodic
//! solution, with a continuation in the layout where a direct solve fails.

mod curve;
mod foundation;
mod jacobian;
mod memory;
mod newton;
pub mod outputs;
mod problem;

pub use curve::GeneralCurve;
pub use memory::{solve_memory, Front, Law, Memory};
pub(crate) use newton::{leave_guess, needs_switch, run_off, settle};
pub use newton::{
    solve_general, GeneralSolution, NewtonOutcome, RunOk, RunOutcome, Stop, LIFT_NEAR,
};
pub use outputs::GeneralOutputs;

pub(crate) use problem::rescale_sinkages;
pub use problem::{sinkage_scale, unknown_count, GeneralProblem, SLOPE_LIMIT};

use nalgebra::DVector;

use crate::error::{Error, Result};
use crate::numerics::pw;
use crate::params::TrackSystem;
use crate::quadrature::gl16;
use crate::section::{length_excess, length_excess_d, shape_integral, shape_integral_dlq};
use crate::suspension::SuspensionState;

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
    /// The hull's flat belly, where one is given (`ground_clearance`, `belly_width`).
    pub belly: Option<Belly>,
    /// The terrain's memory of the wheels ahead (§15), where asked for.
    pub memory: Option<Memory>,
}

/// The hull's flat belly between the end road-wheel axes: its height above the wheels'
/// lowest points on hard ground and its width (the whole vehicle's), m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Belly {
    pub clearance: f64,
    pub width: f64,
}

/// What the belly carries: over x in [0, L] its sinkage is z_b(x) = a0 + a1 x (the hull's,
/// less the clearance), the pressure k z_b^n where positive. Returns (∫ z_b₊^n dx,
/// ∫ z_b₊^n x dx, the length in contact, the largest z_b).
pub fn belly_integrals(a0: f64, a1: f64, l: f64, n: f64) -> (f64, f64, f64, f64) {
    let (z0, z1) = (a0, a0 + a1 * l);
    let zmax = z0.max(z1);
    if zmax <= 0.0 {
        return (0.0, 0.0, 0.0, zmax);
    }
    // the part in contact, [x0, x1]
    let (x0, x1) = if z0 > 0.0 && z1 > 0.0 {
        (0.0, l)
    } else if z0 > 0.0 {
        (0.0, -a0 / a1)
    } else {
        (-a0 / a1, l)
    };
    let (za, zb) = (a0 + a1 * x0, a0 + a1 * x1);
    if za.min(zb) > 0.1 * zmax {
        // smooth and bounded away from 0 over the contact: Gauss–Legendre
        let v = gl16().integrate_n(x0, x1, |x| {
            let p = pw(a0 + a1 * x, n);
            [p, p * x]
        });
        return (v[0], v[1], x1 - x0, zmax);
    }
    // one end at (or near) the surface: closed forms, no cancellation (|a1| (x1 − x0) is
    // at least 0.9 z_max)
    let np1 = n + 1.0;
    let f0 = (pw(zb.max(0.0), np1) - pw(za.max(0.0), np1)) / (np1 * a1);
    // ∫ x z^n dx = ∫ (z − a0)/a1 z^n dz / a1
    let g = |z: f64| {
        let z = z.max(0.0);
        pw(z, n + 2.0) / (n + 2.0) - a0 * pw(z, np1) / np1
    };
    let f1 = (g(zb) - g(za)) / (a1 * a1);
    (f0, f1, x1 - x0, zmax)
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
            belly: None,
            memory: None,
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
        let mut out = Layout::new(
            track,
            track.cg_offset,
            track.wheel_positions.clone(),
            track.wheel_stiffness.clone(),
        )?;
        out.belly = match (track.ground_clearance, track.belly_width) {
            (Some(clearance), Some(width)) => Some(Belly { clearance, width }),
            (None, None) => None,
            (Some(_), None) => {
                return Err(Error::invalid(
                    "belly_width",
                    "None",
                    "a width > 0 m where ground_clearance is given (the belly's)",
                ))
            }
            (None, Some(_)) => {
                return Err(Error::invalid(
                    "ground_clearance",
                    "None",
                    "a height > 0 m where belly_width is given (the belly's above the road \
                     wheels' lowest points on hard ground)",
                ))
            }
        };
        Ok(out)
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
            && self.memory.is_none()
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
            belly: self.belly,
            memory: self.memory,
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
    Valley = 0,
    /// n < 1: the middle lies on the surface (C = 0) over a flat part of zero pressure.
    Surface,
    /// No interior minimum: the track runs monotonically from the shallower wheel down to
    /// the deeper one.
    Monotone,
    /// Monotone, the track leaving the terrain toward the idler end: in the terrain at the
    /// left (sprocket-side) wheel, straight in the air from where it crosses the surface on.
    Leaves,
    /// Monotone, the track coming back into the terrain toward the idler end: straight in
    /// the air at the left wheel, in the terrain at the right one.
    Rejoins,
    /// The whole span above the surface: a straight segment between its two wheels.
    OffGround,
}

impl Regime {
    /// The regime's name in the public outputs.
    pub fn name(self) -> &'static str {
        REGIMES[self as usize]
    }

    /// The regime's code in the outputs' `span_regime` (its index in [`REGIMES`]).
    pub fn code(self) -> u8 {
        self as u8
    }

    /// Whether some of the span is above the surface.
    pub fn lifted(self) -> bool {
        matches!(self, Regime::Leaves | Regime::Rejoins | Regime::OffGround)
    }
}

/// The regimes' names, by their codes in `span_regime` (the order of [`Regime`]).
pub const REGIMES: [&str; 6] = [
    "valley",
    "surface",
    "monotone",
    "leaves",
    "rejoins",
    "off-ground",
];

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

/// What one Jacobian's columns reuse: the span elements computed, by their inputs, with
/// the station they were computed at; and each valley span's halves modelled at the base
/// (its columns read them to first order instead of running the quadrature again).
#[derive(Default)]
struct SpanMemo {
    spans: Vec<(SpanKey, (Span, [f64; 3]), f64)>,
    models: Vec<Option<[HalfModel; 2]>>,
}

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
    /// Horizontal extent of the curved part(s) on the terrain and of the straight part in
    /// the air, m.
    pub extent: f64,
    /// Horizontal extent of the straight part above the surface, m (0 where there is none).
    pub air: f64,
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
    /// The first integral's energy E of `H z'²/2 = Φ(z) + E` under a law with memory, kN/m
    /// (NaN under the static law, which reads C).
    pub energy: f64,
    /// ln(−E) where E is a tiny negative (|E| < 1e-280), NaN otherwise (a deep valley's E
    /// may underflow to −0 where its logarithm, the one its shape is read from, is exact).
    pub ln_neg_energy: f64,
    /// The span's pressure–sinkage law (the static one without memory).
    pub law: Law,
}

impl Span {
    /// The smallest sinkage along the span's free part, m (0 on the surface).
    /// Negative where the span rises above the surface (its highest point's height).
    pub fn min_sinkage(&self, n: f64) -> f64 {
        if !self.law.is_virgin() {
            return match self.regime {
                Regime::Valley => self.law.min_of(self.energy),
                _ => self.z_l.min(self.z_r),
            };
        }
        match self.regime {
            Regime::Surface => 0.0,
            Regime::Valley => pw(self.c, 1.0 / (n + 1.0)),
            _ => self.z_l.min(self.z_r),
        }
    }
}

/// Everything derived from one value of the unknowns.
#[derive(Debug, Clone)]
pub struct GeneralState {
    pub spans: Vec<Span>,
    /// Wheel sinkages s_i, m (at a wheel off the track, its virtual wheel's: tangent to the
    /// track from above at its station, §11.7).
    pub sinkage: Vec<f64>,
    /// Whether each wheel presses on the track (false: off the track, §11.7).
    pub on_track: Vec<bool>,
    /// Each wheel's lowest point's sinkage, m (s_i, or an off wheel's at its spring's
    /// length at zero force).
    pub wheel_sinkage: Vec<f64>,
    /// Each spring's compression from hard ground, m (Δa_i; −F_i⁰/k_i off the track).
    pub spring_compression: Vec<f64>,
    /// How far each wheel off the track clears the straight track beneath it (the distance
    /// from its centre to the track's tangent at its station, less r), m; 0 on the track.
    pub clearance: Vec<f64>,
    /// Vertical force the track transmits to each wheel (= its spring force), kN per track.
    pub load: Vec<f64>,
    /// Additional spring compression from hard ground Δa_i, m (at a wheel off the track,
    /// its virtual wheel's: what the ends' geometry and the pitch's chord read there).
    pub compression: Vec<f64>,
    /// Largest sinkage on each wheel's wrap, m (s_i where the wheel's lowest point is on the
    /// track).
    pub wrap_max_sinkage: Vec<f64>,
    /// Each wheel's sides' pressure–sinkage laws (toward the sprocket, toward the idler)
    /// under the terrain's memory; empty without it.
    pub wheel_laws: Vec<(Law, Law)>,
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
    /// What the length balance's residual is relative to, m ([`length_scale`](crate::solve::length_scale)).
    pub length_scale: f64,
    /// Total terrain reaction per track (the belly's half included), kN, and its moment
    /// about the CG, kN m.
    pub reaction: f64,
    pub moment: f64,
    /// What the belly carries, the whole vehicle, kN; its length in contact, m; its largest
    /// sinkage, m (negative: its lowest point's height above the surface; NaN: no belly).
    pub belly_load: f64,
    pub belly_contact_length: f64,
    pub belly_max_sinkage: f64,
    /// Scaled residuals (Newton's), equal to the relative ones.
    pub f: DVector<f64>,
}

impl GeneralState {
    /// The parts of the lower run in or on the terrain, in order along x (m from the
    /// sprocket-end wheel axis): each wheel's wrap where it is below the surface, each span
    /// but its part in the air (a flat part on the surface counts as contact).
    pub fn contact(&self, stations: &[f64], r: f64) -> Vec<(f64, f64)> {
        let nw = stations.len();
        let mut out: Vec<(f64, f64)> = Vec::new();
        let mut push = |a: f64, b: f64| {
            if b > a {
                match out.last_mut() {
                    Some(last) if a <= last.1 + 1e-12 * r => last.1 = last.1.max(b),
                    _ => out.push((a, b)),
                }
            }
        };
        for (i, &x_i) in stations.iter().enumerate() {
            let s_i = self.sinkage[i];
            if s_i > 0.0 && self.on_track[i] {
                // φ_s, from the wheel's lowest point to where its rim meets the surface
                let ps = crate::section::Wheel::new(r, s_i).phi_s;
                // the wrap from −lo to hi, its part below the surface
                let lo = if i == 0 {
                    ps
                } else {
                    self.spans[i - 1].phi_r.min(ps)
                };
                let hi = if i == nw - 1 {
                    ps
                } else {
                    self.spans[i].phi_l.min(ps)
                };
                push(x_i - r * lo.sin(), x_i + r * hi.sin());
            }
            if let Some(s) = self.spans.get(i) {
                match s.regime {
                    Regime::OffGround => {}
                    Regime::Leaves => push(s.x_l, s.x_r - s.air),
                    Regime::Rejoins => push(s.x_l + s.air, s.x_r),
                    _ => push(s.x_l, s.x_r),
                }
            }
        }
        out
    }

    /// Largest relative residual.
    pub fn residual(&self) -> f64 {
        largest(&self.f)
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
    /// ∂/∂s of K2 to the wrap's angles on its two sides (toward the sprocket, toward the
    /// idler; |φ| clipped to φ_s) and of K3, from the series that gave their values: what
    /// the closed-form Jacobian reads (NaN where not computed: a wheel off the track, in the
    /// air, under the terrain's memory, or an end wheel's outer side).
    dk_ds: [f64; 3],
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
    /// The belly's load (whole vehicle), contact length and largest sinkage.
    belly: (f64, f64, f64),
    t_spr: f64,
    gain: f64,
    scale: f64,
    /// Whether `scale` is this state's own (computed here, not kept from a run's start).
    own: bool,
}

/// One evaluation: its elements and the residuals they make. A Newton run's state: the
/// full [`GeneralState`] is assembled from it once, where the run ends (an evaluation
/// allocates its elements' and residuals' vectors only), and a difference Jacobian at it
/// starts from its elements.
struct Evaluation {
    parts: Parts,
    terms: Terms,
}

impl Evaluation {
    /// Largest relative residual.
    fn residual(&self) -> f64 {
        largest(&self.terms.f)
    }
}

/// The largest |f_i| of scaled residuals (a state's, an evaluation's).
fn largest(f: &DVector<f64>) -> f64 {
    f.as_slice().iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Every element of one evaluation, so that a difference Jacobian recomputes only the
/// elements an unknown enters.
#[derive(Debug)]
struct Parts {
    spans: Vec<(Span, [f64; 3])>,
    /// Each wheel's sides' laws (toward the sprocket, toward the idler) under the terrain's
    /// memory; empty without it.
    laws: Vec<(Law, Law)>,
    wheels: Vec<WheelPart>,
    ends: EndsPart,
    sink: Vec<f64>,
    heave: f64,
    slope: f64,
}

impl Clone for Parts {
    fn clone(&self) -> Self {
        Parts {
            spans: self.spans.clone(),
            laws: self.laws.clone(),
            wheels: self.wheels.clone(),
            ends: self.ends,
            sink: self.sink.clone(),
            heave: self.heave,
            slope: self.slope,
        }
    }

    /// (in place: a difference Jacobian's working copy keeps its vectors' storage)
    fn clone_from(&mut self, source: &Self) {
        self.spans.clone_from(&source.spans);
        self.laws.clone_from(&source.laws);
        self.wheels.clone_from(&source.wheels);
        self.ends = source.ends;
        self.sink.clone_from(&source.sink);
        self.heave = source.heave;
        self.slope = source.slope;
    }
}

/// ∫_0^φ z^n sin φ cos φ dφ for z = s − r(1 − cos φ) (the moment arm r sin φ of the wrap
/// pressure about the wheel axis), in closed form through dz = −r sin φ dφ.
fn wrap_moment(r: f64, s: f64, z: f64, n: f64) -> f64 {
    let z = z.max(0.0);
    let (sp, zp) = (pw(s, n + 1.0), pw(z, n + 1.0));
    ((sp * s - zp * z) / (n + 2.0) + (r - s) * (sp - zp) / (n + 1.0)) / (r * r)
}

/// The ω at which a valley's extent residual `ext(ω)` vanishes, in [ω_deep, 0], ω_deep the
/// first of `deepest` at which the valley is long enough (−700 under the static law, where
/// C = e^ω (…) underflows below it): the residual
/// falls as the valley deepens — too long deep (ω low), too short shallow (ω high, the
/// valley's lowest point rising to its junctions). Regula falsi with the Illinois halving
/// where both ends have values, bisection where the shallow end has none (outside the
/// domain); None where the deep end has no value or the bracket does not hold a root.
pub(super) fn fit_by_extent(
    deepest: &[f64],
    mut ext: impl FnMut(f64) -> Option<f64>,
) -> Option<f64> {
    // the deep end: the first of `deepest` at which the valley is long enough
    let mut deep = None;
    for &w in deepest {
        match ext(w) {
            Some(f) if f >= 0.0 => {
                deep = Some((w, f));
                break;
            }
            Some(_) => {}
            None => return None,
        }
    }
    let (mut lo, f_lo) = deep?;
    let mut hi = 0.0;
    let f_hi = ext(hi);
    if f_hi.is_some_and(|f| f > 0.0) {
        return None;
    }
    let (mut f_lo, mut f_hi) = (f_lo, f_hi);
    let mut kept = 0;
    for _ in 0..60 {
        if hi - lo <= 1e-12 * (1.0 + lo.abs()) {
            break;
        }
        let mid = match f_hi {
            Some(fh) if fh < 0.0 => {
                let m = (lo * fh - hi * f_lo) / (fh - f_lo);
                if m > lo && m < hi {
                    m
                } else {
                    0.5 * (lo + hi)
                }
            }
            _ => 0.5 * (lo + hi),
        };
        match ext(mid) {
            Some(f) if f > 0.0 => {
                (lo, f_lo) = (mid, f);
                if kept == 1 {
                    f_hi = f_hi.map(|v| 0.5 * v);
                }
                kept = 1;
            }
            Some(f) if f < 0.0 => {
                (hi, f_hi) = (mid, Some(f));
                if kept == -1 {
                    f_lo *= 0.5;
                }
                kept = -1;
            }
            Some(_) => {
                (lo, hi) = (mid, mid);
            }
            None => {
                (hi, f_hi, kept) = (mid, None, 0);
            }
        }
    }
    Some(match f_hi {
        Some(fh) if fh.abs() < f_lo.abs() => hi,
        _ => lo,
    })
}

/// The track's growth from the curved parts: ∫ (u^{n+1} − C)^{−1/2} du and
/// ∫ sqrt(P)/(sqrt(P + A²) + A) du, P = u^{n+1} − C, from z_lo to z_hi (a monotone span).
/// Where C is well below z_lo^{n+1} both integrands are smooth in w = ln u and are taken by
/// Gauss–Legendre panels in w; otherwise as differences of the valley forms.
fn monotone_integrals(n: f64, c: f64, a: f64, z_lo: f64, z_hi: f64) -> Option<(f64, f64)> {
    let np1 = n + 1.0;
    if z_lo <= 0.0 {
        return lifted_integrals(n, c, a, z_lo, z_hi).map(|v| (v.0, v.1));
    }
    let (lo_p, hi_p) = (pw(z_lo, np1), pw(z_hi, np1));
    if c.is_nan() || c >= lo_p || c >= hi_p {
        return None;
    }
    if c < 0.0 && z_lo < SURFACE_TAIL * (-c).powf(1.0 / np1) {
        // the shallow end near the surface: from the surface, less the part below z_lo
        let (g_hi, e_hi) = from_surface(n, c, a, z_hi);
        let (g_lo, e_lo) = from_surface(n, c, a, z_lo);
        return Some((g_hi - g_lo, e_hi - e_lo));
    }
    let theta = (-0.5 * np1).exp();
    if c > theta * lo_p {
        let um = (c.ln() / np1).exp();
        if near_minimum_applies(um, a, z_hi, hi_p - c) {
            return near_minimum_integrals(n, um, a, z_lo, z_hi);
        }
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
            let p = power_at_log(u, w, np1) - c;
            let sp = p.sqrt();
            [u / sp, u * sp / ((p + a * a).sqrt() + a)]
        });
        acc[0] += v[0];
        acc[1] += v[1];
    }
    Some((acc[0], acc[1]))
}

/// u^e at u = e^w given both: u² by a product, otherwise exp(e w) (an exponential, where a
/// power of u would cost a logarithm more).
#[inline]
fn power_at_log(u: f64, w: f64, e: f64) -> f64 {
    if e == 2.0 {
        u * u
    } else {
        (e * w).exp()
    }
}

/// Up to this multiple of the virtual minimum's depth u_m = C^{1/(n+1)} a monotone part
/// near it may be integrated by [`near_minimum_integrals`].
const NEAR_MINIMUM_REACH: f64 = 3.0;

/// Whether [`near_minimum_integrals`] applies to a part reaching z_hi, where P = p_hi: its
/// integrands' singularities in v lie at v = ±i sqrt(u_m) (D(y) at y = −1) and, for the
/// excess, where P = −A² (v ≈ ±i A / sqrt((n+1) u_m^n)); z_hi ≤ 3 u_m keeps the first and
/// P(z_hi) ≤ A²/4 (the track's slope there at most 1/2) the second far enough from the
/// rule's interval (v in [0, sqrt(2 u_m)] at most: its Bernstein ellipse through them has
/// ρ ≥ 3.5, so 16 nodes reach round-off).
fn near_minimum_applies(um: f64, a: f64, z_hi: f64, p_hi: f64) -> bool {
    z_hi <= NEAR_MINIMUM_REACH * um && p_hi <= 0.25 * a * a
}

/// [`monotone_integrals`] from z_lo to z_hi of a part just above its virtual minimum u_m
/// (C = u_m^{n+1}, u_m < z_lo ≤ z_hi ≤ [`NEAR_MINIMUM_REACH`] u_m): with u = u_m + v² the
/// square-root singularity at u_m is removed, P = u^{n+1} − C = v² u_m^n D(v²/u_m),
/// D(y) = ((1 + y)^{n+1} − 1)/y, and the integrands 2/sqrt(u_m^n D) and
/// 2 v sqrt(P)/(sqrt(P + A²) + A) are analytic in v: one 16-node Gauss–Legendre rule over
/// [sqrt(z_lo − u_m), sqrt(z_hi − u_m)] (where the difference of two valley halves, each
/// integrated from u_m, costs ~6 times as much).
fn near_minimum_integrals(n: f64, um: f64, a: f64, z_lo: f64, z_hi: f64) -> Option<(f64, f64)> {
    let np1 = n + 1.0;
    let (d_lo, d_hi) = (z_lo - um, z_hi - um);
    if !(d_lo >= 0.0 && d_hi >= d_lo && um > 0.0) {
        return None;
    }
    let un = pw(um, n);
    // the interval in v from z_hi − z_lo, not as a difference of square roots (a short part
    // would lose digits)
    let (v_lo, v_hi) = (d_lo.sqrt(), d_hi.sqrt());
    let h = (z_hi - z_lo) / (v_hi + v_lo);
    let rule = gl16();
    let (mut g, mut e) = (0.0, 0.0);
    for (x, w) in rule.x.iter().zip(&rule.w) {
        let v = v_lo + h * x;
        let v2 = v * v;
        let q = un * crate::section::d_ratio(np1, v2 / um);
        let p = v2 * q;
        let sq = q.sqrt();
        g += w * 2.0 / sq;
        e += w * 2.0 * v * v * sq / ((p + a * a).sqrt() + a);
    }
    let (g, e) = (g * h, e * h);
    (g.is_finite() && e.is_finite()).then_some((g, e))
}

/// Below this fraction of (−C)^{1/(n+1)} the integrands of a span with C < 0 are nearly
/// constant in u: [`monotone_integrals`] takes such a shallow end from the surface.
const SURFACE_TAIL: f64 = 0.05;

/// [`monotone_integrals`] of a span whose shallow end z_lo ≤ 0 is above the surface (C < 0):
/// the curved part from the surface down to z_hi (none if z_hi ≤ 0) and the straight part
/// in the air, of slope sqrt(−C)/A, from z_lo up to min(z_hi, 0). Returns (∫ du/√P over the
/// curve + the air part's Δz/√(−C), the excess of both, the air part's share of the first).
fn lifted_integrals(n: f64, c: f64, a: f64, z_lo: f64, z_hi: f64) -> Option<(f64, f64, f64)> {
    if c.is_nan() || c >= 0.0 || z_hi < z_lo {
        return None;
    }
    let (g, e) = if z_hi > 0.0 {
        from_surface(n, c, a, z_hi)
    } else {
        (0.0, 0.0)
    };
    let g_air = (z_hi.min(0.0) - z_lo) / (-c).sqrt();
    // excess of a straight segment: Δx (sqrt(1 + t²) − 1), t² = −C/A²
    let e_air = g_air * (-c) / ((a * a - c).sqrt() + a);
    Some((g + g_air, e + e_air, g_air))
}

/// ∫_0^z (u^{n+1} − C)^{−1/2} du and ∫_0^z sqrt(P)/(sqrt(P + A²) + A) du, P = u^{n+1} − C,
/// for C < 0 (the curve from where it meets the surface at slope sqrt(−C)/A). Up to
/// u^{n+1} = [`SERIES_TAU`] (−C) by their series ([`from_surface_series`]); above
/// it in w = ln u, where the integrands are analytic but near the two points w where P or
/// P + A² would vanish for a complex u (Re w = ln(−C)/(n+1) and ln(A² − C)/(n+1), Im w =
/// π/(n+1)): Gauss–Legendre panels of 0.5 near them, wider away (the distance to the nearer
/// one grows).
fn from_surface(n: f64, c: f64, a: f64, z: f64) -> (f64, f64) {
    let np1 = n + 1.0;
    let a2 = a * a;
    let knee = (-c).ln() / np1;
    let knee_a = (a2 - c).ln() / np1;
    let w_end = z.ln();
    let w_mid = (knee + SERIES_TAU.ln() / np1).min(w_end);
    let (g0, e0) = from_surface_series(n, c, a, w_mid.exp());
    let mut acc = [g0, e0];
    let g = gl16();
    let mut add = |w0: f64, w1: f64| {
        let v = g.integrate_n(w0, w1, |w| {
            let u = w.exp();
            let p = power_at_log(u, w, np1) - c;
            let sp = p.sqrt();
            [u / sp, u * sp / ((p + a2).sqrt() + a)]
        });
        acc[0] += v[0];
        acc[1] += v[1];
    };
    let mut w = w_mid;
    while w < w_end {
        let d = (w - knee).abs().min((w - knee_a).abs());
        let next = (w + 0.5 + 0.3 * d).min(w_end);
        add(w, next);
        w = next;
    }
    (acc[0], acc[1])
}

/// The largest t = u^{n+1}/(−C) up to which [`from_surface`] takes its integrals by their
/// series ([`from_surface_series`]): ~24 terms there. Measured over the 390 cold solves of
/// five vehicles × six terrains × 13 CG offsets: 0.05 and 0.35 within 0.3 % of it, the
/// Gauss–Legendre panels in ln u below t = e^{−3(n+1)} (in place of the series) 6 % more.
const SERIES_TAU: f64 = 0.2;

/// [`from_surface`]'s integrals from the surface up to u₁ with τ = u₁^{n+1}/(−C) ≤
/// [`SERIES_TAU`], term by term: with t = u^{n+1}/(−C) ≤ τ, (u^{n+1} − C)^{−1/2} =
/// (−C)^{−1/2} Σ b_k t^k (b_k of (1 + t)^{−1/2}) and sqrt(P)/(sqrt(P + A²) + A) = Σ e_k t^k
/// (the quotient of sqrt(−C) sqrt(1 + t) by sqrt(A² − C) sqrt(1 + r t) + A, r = −C/(A² − C)
/// ≤ 1: radius 1 in t), and ∫_0^{u₁} t^k du = u₁ τ^k / ((n + 1) k + 1). Terms to 1e-17 of
/// the sums.
fn from_surface_series(n: f64, c: f64, a: f64, u1: f64) -> (f64, f64) {
    const TERMS: usize = 40;
    let np1 = n + 1.0;
    let sc2 = -c;
    let sc = sc2.sqrt();
    let q = (a * a + sc2).sqrt();
    let r = sc2 / (a * a + sc2);
    let tau = pw(u1, np1) / sc2;
    // b: (1 + t)^{−1/2}; s: sqrt(1 + t); d: the denominator's series; e: the quotient's
    let (mut b, mut s, mut rk) = (1.0, 1.0, 1.0);
    let mut d = [0.0; TERMS];
    let mut e = [0.0; TERMS];
    d[0] = q + a;
    e[0] = sc / d[0];
    let (mut sum_g, mut sum_e) = (1.0, e[0]);
    let mut tk = 1.0;
    for k in 1..TERMS {
        let kf = k as f64;
        b *= (0.5 - kf) / kf;
        s *= (1.5 - kf) / kf;
        rk *= r;
        d[k] = q * s * rk;
        let conv: f64 = (1..=k).map(|j| d[j] * e[k - j]).sum();
        e[k] = (sc * s - conv) / d[0];
        tk *= tau;
        let w = tk / (np1 * kf + 1.0);
        let (tg, te) = (b * w, e[k] * w);
        sum_g += tg;
        sum_e += te;
        if tg.abs() <= 1e-17 * sum_g.abs() && te.abs() <= 1e-17 * sum_e.abs() {
            break;
        }
    }
    (u1 * sum_g / sc, u1 * sum_e)
}

/// ∫_{z_m}^{z} (u^{n+1} − C)^{−1/2} du and the length excess over the same part, for
/// C = z_m^{n+1} > 0 or C = 0 (the surface, n < 1), with A = sqrt((n+1)H/(2k)).
fn valley_half(n: f64, c: f64, a: f64, z: f64) -> Option<(f64, f64)> {
    let (lq, cc) = half_variables(n, c, a, z)?;
    half_of(n, z, shape_integral(n, lq), length_excess(n, lq, cc))
}

/// A valley half's integrals at one point with their partial derivatives in ln q and in
/// c = A / z^{(n+1)/2} — the shape's I in closed form ([`shape_integral_dlq`]), the length
/// excess's Ê on its own nodes ([`length_excess_d`]) — for the difference Jacobian, whose
/// columns move a half by ~1e-7 relative: read to first order there ([`valley_half_near`]),
/// the quadrature's value and its derivative exact to O(step²), without running the rules.
#[derive(Debug, Clone, Copy)]
pub(super) struct HalfModel {
    lq: f64,
    cc: f64,
    i: f64,
    i_lq: f64,
    e: f64,
    e_lq: f64,
    e_cc: f64,
}

/// The variables of a valley half: ln q (−∞ on the surface) and c; None outside the half's
/// domain (as [`valley_half`]).
#[inline]
fn half_variables(n: f64, c: f64, a: f64, z: f64) -> Option<(f64, f64)> {
    let np1 = n + 1.0;
    let lq = if c == 0.0 {
        f64::NEG_INFINITY
    } else {
        c.ln() / np1 - z.ln()
    };
    if lq > 0.0 || (c == 0.0 && n >= 1.0) {
        return None;
    }
    Some((lq.min(0.0), a / pw(z, 0.5 * np1)))
}

/// The shape and excess of a half from its I and Ê at z.
#[inline]
fn half_of(n: f64, z: f64, i: f64, e: f64) -> Option<(f64, f64)> {
    let shape = pw(z, 0.5 * (1.0 - n)) * i;
    let excess = z * e;
    (shape.is_finite() && excess.is_finite()).then_some((shape, excess))
}

/// [`valley_half`] at (c, a, z), and its model there where its derivatives are finite
/// (the same integrals: the value is [`valley_half`]'s to the bit).
pub(super) fn valley_half_modelled(
    n: f64,
    c: f64,
    a: f64,
    z: f64,
) -> Option<((f64, f64), Option<HalfModel>)> {
    let (lq, cc) = half_variables(n, c, a, z)?;
    let i = shape_integral(n, lq);
    let [e, e_lq, e_cc] = length_excess_d(n, lq, cc);
    let value = half_of(n, z, i, e)?;
    let m = HalfModel {
        lq,
        cc,
        i,
        i_lq: shape_integral_dlq(n, lq, i),
        e,
        e_lq,
        e_cc,
    };
    let finite = [m.i_lq, m.e_lq, m.e_cc].iter().all(|v| v.is_finite());
    Some((value, finite.then_some(m)))
}

/// How a span's valley halves are integrated.
#[derive(Clone, Copy)]
pub(super) enum Halves<'m> {
    /// By the quadrature.
    Integrate,
    /// Read to first order from their models at a nearby state (a Jacobian's column).
    Read(&'m [HalfModel; 2]),
    /// By the quadrature, their models kept (a Jacobian's base).
    Record(&'m std::cell::Cell<[Option<HalfModel>; 2]>),
}

/// [`valley_half`] at (c, a, z) read from a model at a nearby point, to first order in
/// (ln q, c); None outside the half's domain, or where the point leaves the model's
/// surface or valley (ln q finite at one, −∞ at the other).
pub(super) fn valley_half_near(
    m: &HalfModel,
    n: f64,
    c: f64,
    a: f64,
    z: f64,
) -> Option<(f64, f64)> {
    let (lq, cc) = half_variables(n, c, a, z)?;
    let dlq = if m.lq == f64::NEG_INFINITY {
        if lq != f64::NEG_INFINITY {
            return None;
        }
        0.0
    } else {
        if lq == f64::NEG_INFINITY {
            return None;
        }
        lq - m.lq
    };
    let dcc = cc - m.cc;
    half_of(n, z, m.i + m.i_lq * dlq, m.e + m.e_lq * dlq + m.e_cc * dcc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Geometry, Terrain};
    use crate::solve;

    /// A fine composite Simpson rule of f over [a, b] (the independent reference).
    pub(super) fn simpson(a: f64, b: f64, m: usize, f: impl Fn(f64) -> f64) -> f64 {
        let h = (b - a) / m as f64;
        let mut acc = f(a) + f(b);
        for i in 1..m {
            acc += f(a + h * i as f64) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        acc * h / 3.0
    }

    /// The curve from the surface (C < 0) against Simpson's rule in u, which the integrands
    /// allow there (bounded, smooth but for u^{n+1} at 0: graded by u = U v²).
    #[test]
    fn integrals_from_the_surface_against_a_fine_rule() {
        for &(n, c, a, z) in &[
            (0.7, -1e-4, 0.05, 0.03),
            (1.0, -2e-3, 0.2, 0.1),
            (0.3, -1e-9, 0.01, 0.2),
            (1.6, -1e-6, 0.3, 0.004),
            (0.5, -0.5, 0.1, 0.05),
            // below the series' reach (t ≤ 0.2): the series alone, the last two near its top
            (0.7, -1e-4, 0.05, 1e-4),
            (1.0, -2e-3, 0.2, 0.019),
            (0.3, -1e-2, 0.05, 0.008),
            (1.0, -2e-3, 0.2, 1e-3),
            (0.3, -1e-9, 0.01, 1e-8),
            (9.0, -1e-3, 0.02, 0.3),
            // just above it, and a steep end (A small: the quotient's series at its widest)
            (1.0, -2e-3, 0.2, 0.021),
            (0.2, -1e-2, 1e-4, 0.05),
        ] {
            let (g, e) = from_surface(n, c, a, z);
            let np1 = n + 1.0;
            let shape = |u: f64| 1.0 / (u.powf(np1) - c).sqrt();
            let excess = |u: f64| {
                let p = u.powf(np1) - c;
                p.sqrt() / ((p + a * a).sqrt() + a)
            };
            // u = z v²: du = 2 z v dv, smooth in v
            let rg = simpson(0.0, 1.0, 400_000, |v| shape(z * v * v) * 2.0 * z * v);
            let re = simpson(0.0, 1.0, 400_000, |v| excess(z * v * v) * 2.0 * z * v);
            assert!((g - rg).abs() <= 1e-12 * rg, "{n} {c} {z}: {g} {rg}");
            assert!((e - re).abs() <= 1e-12 * re, "{n} {c} {z}: {e} {re}");
        }
    }

    /// The belly's force and moment integrals against Simpson's rule, in both branches
    /// (contact over the whole length; one end at the surface) and clear of the terrain.
    #[test]
    fn belly_integrals_against_a_fine_rule() {
        let l = 4.5;
        for &(a0, a1, n) in &[
            (0.05, -0.001, 0.7),
            (0.05, -0.02, 1.0),
            (-0.01, 0.01, 0.5),
            (0.2, 0.0, 1.3),
            (-0.1, 0.001, 1.0),
        ] {
            let (f0, f1, len, zmax) = belly_integrals(a0, a1, l, n);
            let p = |x: f64| (a0 + a1 * x).max(0.0).powf(n);
            // the kink where the belly leaves the terrain split off, each side graded toward
            // it (x = xc ± d v²: the power of the distance made smooth)
            let xc = if a1 != 0.0 {
                (-a0 / a1).clamp(0.0, l)
            } else {
                l
            };
            let side = |end: f64, f: &dyn Fn(f64) -> f64| {
                let d = end - xc;
                simpson(0.0, 1.0, 200_000, |v| f(xc + d * v * v) * 2.0 * d * v)
            };
            let (r0, r1) = (
                side(l, &p) - side(0.0, &p),
                side(l, &|x| x * p(x)) - side(0.0, &|x| x * p(x)),
            );
            let tol = 1e-9 * r0.abs().max(1e-12);
            assert!((f0 - r0).abs() <= tol, "{a0} {a1}: {f0} {r0}");
            assert!((f1 - r1).abs() <= l * tol, "{a0} {a1}: {f1} {r1}");
            assert!(zmax == a0.max(a0 + a1 * l));
            if zmax <= 0.0 {
                assert_eq!((f0, f1, len), (0.0, 0.0, 0.0));
            }
        }
    }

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
        let sink: Vec<f64> = (0..=ns).map(|i| p.sink_of(y[4 * ns + i])).collect();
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
        assert_eq!(memo.spans.len(), 1);
    }

    /// A monotone part just above its virtual minimum (by one rule in v = sqrt(u − u_m)
    /// where that applies) against the difference of the two valley halves from u_m, and
    /// against a fine Simpson rule of the integrands in u away from the minimum
    /// (u − u_m ≥ 0.2 u_m), over n, the part's place and length and the tension's A.
    #[test]
    fn near_minimum_part_against_valley_halves_and_a_fine_rule() {
        let (mut checked, mut near) = (0, 0);
        for &n in &[0.13, 0.5, 1.0, 1.6, 3.0] {
            let np1 = n + 1.0;
            let um: f64 = 0.07;
            let c = um.powf(np1);
            for &a in &[0.02, 0.5, 5.0] {
                for &lo in &[1.0 + 1e-9, 1.001, 1.05, 1.2, 1.6] {
                    for &hi in &[lo * (1.0 + 1e-6), lo + 0.01, 1.25, 2.0, 3.0] {
                        if hi < lo {
                            continue;
                        }
                        let (z_lo, z_hi) = (lo * um, hi * um);
                        checked += 1;
                        let (g, e) = monotone_integrals(n, c, a, z_lo, z_hi).unwrap();
                        // (elsewhere the halves' difference itself)
                        if !near_minimum_applies(um, a, z_hi, z_hi.powf(np1) - c) {
                            continue;
                        }
                        near += 1;
                        let (g1, e1) = valley_half(n, c, a, z_hi).unwrap();
                        let (g0, e0) = valley_half(n, c, a, z_lo).unwrap();
                        // (the halves carry their own round-off, relative to them, and that
                        // of reading z − u_m through ln z: ~1e-16 u_m times the integrand at
                        // each end, large next to the minimum)
                        let what = format!("n {n} a {a} lo {lo} hi {hi}");
                        let at = |z: f64| 1.0 / (z.powf(np1) - c).sqrt();
                        let tol_g = 1e-13 * g1 + 4e-16 * um * (at(z_lo) + at(z_hi));
                        assert!((g - (g1 - g0)).abs() <= tol_g, "{what}: {g} {}", g1 - g0);
                        // (a half's excess is z Ê: Ê's round-off is absolute, ~1e-18)
                        let tol_e = 1e-13 * e1 + 1e-18 * z_hi;
                        assert!((e - (e1 - e0)).abs() <= tol_e, "{what}: {e} {}", e1 - e0);
                        if lo >= 1.2 {
                            let pp = |u: f64| u.powf(np1) - c;
                            let gs = simpson(z_lo, z_hi, 20_000, |u| 1.0 / pp(u).sqrt());
                            let es = simpson(z_lo, z_hi, 20_000, |u| {
                                let p = pp(u);
                                p.sqrt() / ((p + a * a).sqrt() + a)
                            });
                            assert!((g - gs).abs() <= 1e-12 * gs, "{what}: {g} {gs}");
                            assert!((e - es).abs() <= 1e-12 * es, "{what}: {e} {es}");
                        }
                    }
                }
            }
        }
        assert!(
            checked > 300 && near > 100,
            "{checked} parts, {near} by the rule in v"
        );
    }

    /// A valley half read from its model at a nearby point is the quadrature's value to
    /// second order: the error falls fourfold as the displacement halves, and at the
    /// Jacobian's steps (~1e-7 relative) it is ~1e-14–1e-13; at the model's own point it is
    /// the value itself.
    #[test]
    fn valley_half_model_is_second_order() {
        for &(n, c_rel, a, z) in &[
            (0.8, 0.3, 0.05, 0.04f64),
            (1.0, 0.9, 0.2, 0.1),
            (0.3, 0.01, 0.02, 0.2),
            (1.6, 0.6, 0.3, 0.004),
            (0.5, 0.0, 0.1, 0.05),
        ] {
            let c = c_rel * z.powf(n + 1.0);
            let (value, m) = valley_half_modelled(n, c, a, z).unwrap();
            let m = m.unwrap();
            let exact = valley_half(n, c, a, z).unwrap();
            assert_eq!(value, exact);
            assert_eq!(valley_half_near(&m, n, c, a, z).unwrap(), exact);
            let err = |d: f64| {
                let (cd, ad, zd) = (c * (1.0 + d), a * (1.0 - d), z * (1.0 + 0.7 * d));
                let (g, e) = valley_half(n, cd, ad, zd).unwrap();
                let (gn, en) = valley_half_near(&m, n, cd, ad, zd).unwrap();
                ((gn - g) / g).abs().max(((en - e) / e).abs())
            };
            let (e1, e2) = (err(1e-3), err(5e-4));
            assert!(
                e1 > 0.0 && (3.0..5.0).contains(&(e1 / e2)),
                "{n}: {e1:e} {e2:e}"
            );
            // (a shallow valley's I has a large second derivative: 1.6e-13 at n = 1, q near
            // 1 — the forward difference's own truncation error over the same step)
            assert!(err(1e-7) < 1e-12, "{n}: {:e}", err(1e-7));
            // (the surface stays the surface: a valley point is not read from its model)
            if c == 0.0 {
                assert!(valley_half_near(&m, n, 1e-9, a, z).is_none());
            }
        }
    }

    /// Designs whose Jacobians the tests read (vehicle, k, n, CG offset in m): a tilted hull
    /// over valleys, spans on the surface (n < 1), wheels in the air.
    const JACOBIAN_CASES: &[(&str, f64, f64, f64)] = &[
        ("I", 2000.0, 1.0, 0.3),
        ("II", 1578.0, 0.13, -0.4),
        ("I", 1523.0, 0.7, 1.35),
        ("IV", 700.0, 1.3, 0.5),
    ];

    /// The difference Jacobian whose valley columns read the halves' models agrees with
    /// central differences of whole evaluations, on a tilted hull over valleys, over
    /// spans on the surface (n < 1) and with wheels in the air (spans not modelled).
    #[test]
    fn jacobian_with_modelled_halves_matches_central_differences() {
        for &(v, k, n, cg) in JACOBIAN_CASES {
            let t = crate::presets::paper_vehicle(v).unwrap();
            let terrain = Terrain { k, n };
            let layout = Layout::new(&t, cg, None, None).unwrap();
            let sol = solve_general(&t, &layout, terrain).unwrap();
            let p = GeneralProblem::new(&t, layout, terrain).unwrap();
            let (y, modes) = (&sol.unknowns, &sol.modes);
            let st = p.evaluate(y, modes, None).unwrap();
            let scale = Some(st.length_scale);
            // the base that records the models is the plain evaluation, bit for bit
            let (recorded, models) = p.parts_with(y, modes, Some(st.ends), true).unwrap();
            let plain = p.parts(y, modes, Some(st.ends)).unwrap();
            assert_eq!(p.terms(&recorded, scale).f, p.terms(&plain, scale).f, "{v}");
            let modelled = models.iter().filter(|m| m.is_some()).count();
            assert!(modelled > 0, "{v}");
            let jac = p.jacobian(y, modes, &st).unwrap();
            assert_central_differences(
                &p,
                y,
                modes,
                &st,
                &jac,
                1e-5,
                2e-5,
                &format!("{v} cg {cg}"),
            );
        }
    }

    /// The Jacobian `jac` of `p` at y (in `modes`, the ends and the length scale of `st`)
    /// against central differences of whole evaluations of relative step `h`: every entry
    /// within `tol` (1 + |difference|).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn assert_central_differences(
        p: &GeneralProblem,
        y: &DVector<f64>,
        modes: &[SpanMode],
        st: &GeneralState,
        jac: &nalgebra::DMatrix<f64>,
        h: f64,
        tol: f64,
        what: &str,
    ) {
        let scale = Some(st.length_scale);
        let at = |yp: &DVector<f64>| {
            p.terms(&p.parts(yp, modes, Some(st.ends)).unwrap(), scale)
                .f
        };
        for c in 0..y.len() {
            let step = h * (1.0 + y[c].abs());
            let (mut yp, mut ym) = (y.clone(), y.clone());
            yp[c] += step;
            ym[c] -= step;
            let col = (at(&yp) - at(&ym)) / (2.0 * step);
            for r in 0..y.len() {
                assert!(
                    (jac[(r, c)] - col[r]).abs() <= tol * (1.0 + col[r].abs()),
                    "{what}: row {r} column {c}: {} {}",
                    jac[(r, c)],
                    col[r]
                );
            }
        }
    }

    /// The model's Jacobians have the structure the bordered inverse reads (each span's
    /// residuals against its angles and ω, zero in every other span's), on a tilted hull
    /// over valleys, over spans on the surface, with wheels in the air and a wheel off the
    /// track: inverted that way they equal Gauss–Jordan's inverse. Under the terrain's
    /// memory a law reads the wraps ahead (their angles where a wrap lies on one side of its
    /// lowest point): whichever way it is inverted, the inverse is Gauss–Jordan's.
    #[test]
    fn jacobians_invert_by_their_blocks() {
        use crate::linalg::{invert, Block, BorderedLu};
        let blocks = |ns: usize| -> Vec<Block> {
            (0..ns)
                .map(|j| {
                    (
                        [3 * j, 3 * j + 1, 3 * j + 2],
                        [4 * j + 1, 4 * j + 2, 4 * j + 3],
                    )
                })
                .collect()
        };
        let check =
            |t: &TrackSystem, layout: Layout, terrain: Terrain, structured: Option<bool>| {
                let sol = solve_general(t, &layout, terrain).unwrap();
                let off: Vec<bool> = sol.state.on_track.iter().map(|&o| !o).collect();
                let p = GeneralProblem::new(t, layout, terrain)
                    .unwrap()
                    .with_off(&off);
                let st = p.evaluate(&sol.unknowns, &sol.modes, None).unwrap();
                let jac = p.jacobian(&sol.unknowns, &sol.modes, &st).unwrap();
                let ns = t.road_wheels as usize - 1;
                if let Some(want) = structured {
                    assert_eq!(BorderedLu::new(jac.clone(), &blocks(ns)).is_ok(), want);
                }
                let want = invert(jac.clone()).unwrap();
                // the factorization solves as Gauss–Jordan's inverse does
                let f = DVector::from_fn(want.nrows(), |i, _| 1.0 + (i % 5) as f64);
                let got = p.factorized(jac.clone()).unwrap().apply(&f).unwrap();
                let err = (got - &want * &f).amax();
                assert!(err <= 1e-9 * (&want * &f).amax(), "{err:e}");
                off.iter().any(|&o| o)
            };
        for &(v, k, n, cg) in JACOBIAN_CASES {
            let t = crate::presets::paper_vehicle(v).unwrap();
            let layout = Layout::new(&t, cg, None, None).unwrap();
            check(&t, layout, Terrain { k, n }, Some(true));
        }
        // a wheel off the track: vehicle II on soft springs on lean clay, its CG far toward
        // the idler
        let mut t = crate::presets::paper_vehicle("II").unwrap();
        t.suspension_stiffness *= 0.2;
        let layout = Layout::new(&t, -0.3 * t.road_wheel_span, None, None).unwrap();
        let terrain = Terrain {
            k: 16.43 / t.track_width + 1724.69,
            n: 0.2,
        };
        assert!(
            check(&t, layout, terrain, Some(true)),
            "no wheel off the track"
        );
        // the terrain's memory
        let t = crate::presets::paper_vehicle("I").unwrap();
        let mut layout = Layout::new(&t, 0.3, None, None).unwrap();
        layout.memory = Some(memory::Memory::new(0.0, 5e5, memory::Front::Sprocket, 0.0).unwrap());
        check(&t, layout, Terrain { k: 1523.0, n: 0.7 }, None);
    }
}
