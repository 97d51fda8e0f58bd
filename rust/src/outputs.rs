//! What a solve reports (docs/model.md §7), in SI units with kN; angles in radians.

use crate::params::{Terrain, TrackSystem};
use crate::schema::{point, OutputSpec};
use crate::solve::{Solution, State};

/// Named outputs of one solve. Field names follow the Python API.
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    /// s, maximum sinkage under the road-wheel axes, m.
    pub sinkage: f64,
    /// z_m, minimum sinkage at mid-span, m (0 where the track lies on the surface).
    pub min_sinkage: f64,
    /// z_c, sinkage at the junction of track and wheel, m.
    pub junction_sinkage: f64,
    /// ln(z_m / z_c) (−∞ where the track lies on the surface): the track's shape between
    /// the wheels also where z_m underflows (firm ground, n ≥ 1).
    pub log_min_sinkage_ratio: f64,
    /// φ_c, junction angle, rad.
    pub junction_angle: f64,
    /// x_c, horizontal distance mid-span → junction, m.
    pub junction_x: f64,
    /// φ_s, angle where the outer wheel rim meets the surface (eq. 43), rad.
    pub outer_contact_angle: f64,
    /// H, horizontal track tension, kN/m.
    pub horizontal_tension: f64,
    /// T0s, track tension in the free spans, kN/m.
    pub track_tension: f64,
    /// Δa, additional compression of the suspension springs, m.
    pub suspension_compression: f64,
    /// Δc, additional compression of the tensioner spring, m.
    pub tensioner_compression: f64,
    /// α, track angle on the sprocket side on the terrain, rad.
    pub sprocket_angle: f64,
    /// β, track angle on the tensioning-wheel side on the terrain, rad.
    pub idler_angle: f64,
    /// x0, half-length of the track lying on the surface between wheels, m.
    pub liftoff_half_length: f64,
    /// MMP = k s^n, kN/m².
    pub mmp: f64,
    /// MGP = W / (2b (L + 2 r sin φ_s)), kN/m².
    pub mgp: f64,
    /// NGP = W / (2bL), kN/m².
    pub ngp: f64,
    /// Largest track slope between the front and rear road wheels (= φ_c), rad.
    pub max_slope: f64,
    /// atan((s − z_m)/l), rad.
    pub average_slope: f64,
    /// R1, R2 (per half-period) and R3 (outer part of an end wheel), kN, per track.
    pub r1: f64,
    pub r2: f64,
    pub r3: f64,
    /// Growth of the track length between the front and rear road-wheel axes, m.
    pub length_gain: f64,
    /// Newton iterations (all attempts).
    pub iterations: usize,
    /// Largest relative residual of eqs (18), (38), (45), evaluated at the returned state
    /// (at most [`crate::solve::ACCEPT`]).
    pub residual: f64,
    /// Whether a continuation in k was needed.
    pub continuation: bool,
    /// Warning flags: [`WARN_HULL`], [`WARN_SLOPE`] (see [`Outputs::warnings`]).
    pub flags: u8,
}

/// s ≥ r: the hull would meet the terrain (outside the model).
pub const WARN_HULL: u8 = 1;
/// The track slope between wheels exceeds 20°: the vertical-reaction assumption is stretched.
pub const WARN_SLOPE: u8 = 2;
/// Slope above which [`WARN_SLOPE`] is raised, degrees.
const SLOPE_LIMIT_DEG: f64 = 20.0;

impl Outputs {
    pub fn new(track: &TrackSystem, terrain: Terrain, sol: &Solution) -> Self {
        let mut o = Self::from_state(track, terrain, &sol.state);
        o.iterations = sol.iterations;
        o.residual = sol.residual;
        o.continuation = sol.continuation;
        o
    }

    /// The outputs of a state (solver fields zero): also used to differentiate them.
    pub fn from_state(track: &TrackSystem, terrain: Terrain, st: &State) -> Self {
        let r = track.road_wheel_radius;
        let l = track.half_spacing();
        let b = track.track_width;
        let flags = warning_flags(st.s >= r, st.phi_c.to_degrees());
        Outputs {
            sinkage: st.s,
            min_sinkage: st.z_m,
            junction_sinkage: st.z_c,
            log_min_sinkage_ratio: st.ln_q,
            junction_angle: st.phi_c,
            junction_x: st.x_c,
            outer_contact_angle: st.phi_s,
            horizontal_tension: st.h,
            track_tension: st.t0s,
            suspension_compression: st.susp.da,
            tensioner_compression: st.susp.dc,
            sprocket_angle: track.sprocket_angle + st.susp.dalpha,
            idler_angle: track.idler_angle + st.susp.dbeta,
            liftoff_half_length: st.x0,
            mmp: terrain.k * st.s.powf(terrain.n),
            mgp: track.weight / (2.0 * b * (track.road_wheel_span + 2.0 * r * st.phi_s.sin())),
            ngp: track.nominal_pressure(),
            max_slope: st.phi_c,
            average_slope: ((st.s - st.z_m) / l).atan(),
            r1: st.r1,
            r2: st.r2,
            r3: st.r3,
            length_gain: st.length_gain,
            iterations: 0,
            residual: 0.0,
            continuation: false,
            flags,
        }
    }

    /// The warnings in words.
    pub fn warnings(&self, road_wheel_radius: f64) -> Vec<String> {
        warnings(
            self.flags,
            self.sinkage,
            road_wheel_radius,
            self.max_slope.to_degrees(),
        )
    }
}

/// The warning flags of a solution: the hull meeting the terrain (the deepest sinkage at
/// least the road-wheel radius), a track slope above [`SLOPE_LIMIT_DEG`].
pub fn warning_flags(hull: bool, max_slope_deg: f64) -> u8 {
    let mut flags = 0;
    if hull {
        flags |= WARN_HULL;
    }
    if max_slope_deg > SLOPE_LIMIT_DEG {
        flags |= WARN_SLOPE;
    }
    flags
}

/// The warnings of `flags` in words (both models').
pub fn warnings(
    flags: u8,
    sinkage: f64,
    road_wheel_radius: f64,
    max_slope_deg: f64,
) -> Vec<String> {
    let mut w = Vec::new();
    if flags & WARN_HULL != 0 {
        w.push(format!(
            "sinkage s = {sinkage:.4} m is not below the road-wheel radius r = {road_wheel_radius} m: the hull would meet the terrain, which the model does not include"
        ));
    }
    if flags & WARN_SLOPE != 0 {
        w.push(format!(
            "the track slope reaches {max_slope_deg:.1} deg between the wheels; the model assumes a vertical terrain reaction, reasonable for small slopes"
        ));
    }
    w
}

/// The numeric outputs, one row (public name, unit, meaning, getter) each: names, units and
/// values come from the same table, so they cannot drift apart. Angles in degrees, as in
/// the Python API.
#[allow(clippy::type_complexity)]
const COLUMNS: [(OutputSpec, fn(&Outputs) -> f64); 25] = [
    (
        point(
            "sinkage",
            "m",
            "maximum sinkage s, under the road-wheel axes",
        ),
        |o| o.sinkage,
    ),
    (
        point("min_sinkage", "m", "minimum sinkage z_m, at mid-span"),
        |o| o.min_sinkage,
    ),
    (
        point(
            "junction_sinkage",
            "m",
            "sinkage z_c where the track leaves the road wheel",
        ),
        |o| o.junction_sinkage,
    ),
    (point("log_min_sinkage_ratio", "1", "ln(z_m / z_c)"), |o| {
        o.log_min_sinkage_ratio
    }),
    (
        point("junction_angle_deg", "deg", "junction angle phi_c"),
        |o| o.junction_angle.to_degrees(),
    ),
    (
        point("junction_x", "m", "junction distance x_c from mid-span"),
        |o| o.junction_x,
    ),
    (
        point(
            "outer_contact_angle_deg",
            "deg",
            "angle phi_s where the end wheels meet the surface",
        ),
        |o| o.outer_contact_angle.to_degrees(),
    ),
    (
        point(
            "horizontal_tension",
            "kN/m",
            "horizontal track tension H per unit width",
        ),
        |o| o.horizontal_tension,
    ),
    (
        point(
            "track_tension",
            "kN/m",
            "track tension T0s in the free spans per unit width",
        ),
        |o| o.track_tension,
    ),
    (
        point(
            "suspension_compression",
            "m",
            "additional suspension compression",
        ),
        |o| o.suspension_compression,
    ),
    (
        point(
            "tensioner_compression",
            "m",
            "additional tensioner compression",
        ),
        |o| o.tensioner_compression,
    ),
    (
        point(
            "sprocket_angle_deg",
            "deg",
            "track angle at the sprocket on the terrain",
        ),
        |o| o.sprocket_angle.to_degrees(),
    ),
    (
        point(
            "idler_angle_deg",
            "deg",
            "track angle at the idler on the terrain",
        ),
        |o| o.idler_angle.to_degrees(),
    ),
    (
        point(
            "liftoff_half_length",
            "m",
            "half length x0 of the track lying on the surface",
        ),
        |o| o.liftoff_half_length,
    ),
    (point("mmp", "kN/m^2", "mean maximum pressure k s^n"), |o| {
        o.mmp
    }),
    (
        point(
            "mgp",
            "kN/m^2",
            "mean ground pressure W / (2b (L + 2r sin phi_s))",
        ),
        |o| o.mgp,
    ),
    (
        point("ngp", "kN/m^2", "nominal ground pressure W / (2bL)"),
        |o| o.ngp,
    ),
    (
        point(
            "max_slope_deg",
            "deg",
            "largest track slope between the wheels",
        ),
        |o| o.max_slope.to_degrees(),
    ),
    (
        point(
            "average_slope_deg",
            "deg",
            "average track slope atan((s - z_m)/l)",
        ),
        |o| o.average_slope.to_degrees(),
    ),
    (
        point(
            "R1",
            "kN",
            "reaction under the track between wheels, per half-period and track",
        ),
        |o| o.r1,
    ),
    (
        point(
            "R2",
            "kN",
            "reaction under a road wheel, per half-period and track",
        ),
        |o| o.r2,
    ),
    (
        point(
            "R3",
            "kN",
            "reaction outside an end wheel's axis, per track",
        ),
        |o| o.r3,
    ),
    (
        point(
            "length_gain",
            "m",
            "growth of the lower run between the end-wheel axes",
        ),
        |o| o.length_gain,
    ),
    (point("iterations", "1", "Newton iterations"), |o| {
        o.iterations as f64
    }),
    (
        point(
            "residual",
            "1",
            "largest relative residual of eqs 18, 38, 45 at the returned state",
        ),
        |o| o.residual,
    ),
];

/// The periodic model's outputs (the rows of [`Outputs::columns`]).
pub const PERIODIC_OUTPUTS: [OutputSpec; 25] = {
    let mut rows = [COLUMNS[0].0; 25];
    let mut i = 0;
    while i < 25 {
        rows[i] = COLUMNS[i].0;
        i += 1;
    }
    rows
};

/// Names of the numeric outputs in [`Outputs::columns`] (the Python API's, angles in degrees).
pub const COLUMN_NAMES: [&str; 25] = {
    let mut names = [""; 25];
    let mut i = 0;
    while i < 25 {
        names[i] = COLUMNS[i].0.name;
        i += 1;
    }
    names
};

impl Outputs {
    /// The numeric outputs in the order of [`COLUMN_NAMES`], angles in degrees.
    pub fn columns(&self) -> [f64; 25] {
        COLUMNS.map(|(_, get)| get(self))
    }

    /// Output j of [`Outputs::columns`] alone.
    pub fn column(&self, j: usize) -> f64 {
        (COLUMNS[j].1)(self)
    }
}

/// Rowland's empirical MMP (eq. 69): 1.26 W / (2 N b sqrt(t_p · 2r)), kN/m².
pub fn rowland_mmp(track: &TrackSystem, track_pitch: f64) -> f64 {
    1.26 * track.weight
        / (2.0
            * track.road_wheels as f64
            * track.track_width
            * (track_pitch * 2.0 * track.road_wheel_radius).sqrt())
}
