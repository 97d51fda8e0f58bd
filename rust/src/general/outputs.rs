//! What a general solve reports, and the table of its outputs (name, unit, meaning,
//! shape) that the Python layer and the docs take their names and units from.

use super::{GeneralSolution, Law, Layout};
use crate::numerics::pw;
use crate::outputs::{warning_flags, warnings};
use crate::params::{Terrain, TrackSystem};
use crate::schema::{point, OutputSpec, Per};

/// Everything the general model reports, in the units of the public API (lengths m,
/// forces kN per track, tensions kN/m, pressures kN/m², angles degrees).
#[derive(Debug, Clone)]
pub struct GeneralOutputs {
    /// Largest wheel sinkage, m.
    pub sinkage: f64,
    /// Smallest sinkage of the free track between wheels (0 where it lies on the surface), m.
    pub min_sinkage: f64,
    /// Rowland's mean maximum pressure: the mean of `wheel_max_pressure`, kN/m².
    pub mmp: f64,
    /// Largest pressure anywhere, k (max s_i)^n, kN/m².
    pub peak_pressure: f64,
    /// W / (2 b × contact length), kN/m²; NGP = W / (2 b L).
    pub mgp: f64,
    pub ngp: f64,
    /// Hull pitch, positive: sprocket end down, deg; hull sinkage at mid-L from hard ground, m.
    pub pitch_deg: f64,
    pub heave: f64,
    /// Track tension at the sprocket-side and tensioning-wheel-side ends of the lower run
    /// (the upper run carries the latter), kN/m.
    pub sprocket_tension: f64,
    pub idler_tension: f64,
    /// Torque the parked sprocket holds, b (T_sprocket − T_idler) r_s, kN m per track.
    pub sprocket_torque: f64,
    /// Track angles to the horizontal at the sprocket and idler (world frame), deg.
    pub sprocket_angle_deg: f64,
    pub idler_angle_deg: f64,
    /// Additional tensioner compression Δc, m.
    pub tensioner_compression: f64,
    /// Growth of the lower run between the end wheel axes, m.
    pub length_gain: f64,
    /// The loaded lower run from x_min to x_max, m from the sprocket-end wheel axis (a part
    /// above the surface may lie between), and its length in or on the terrain, m.
    pub contact_start: f64,
    pub contact_end: f64,
    pub contact_length: f64,
    /// 1 where the wheel's lowest point is below the surface, 0 where it runs in the air.
    pub wheel_in_contact: Vec<f64>,
    /// 1 where the wheel presses on the track, 0 where it has left it (its spring force
    /// would be negative: it hangs at zero force, the track straight beneath it).
    pub wheel_on_track: Vec<f64>,
    /// How far each wheel off the track clears the track beneath it, m (0 on the track).
    pub wheel_clearance: Vec<f64>,
    pub wheel_positions: Vec<f64>,
    pub wheel_sinkage: Vec<f64>,
    pub wheel_load: Vec<f64>,
    pub wheel_max_pressure: Vec<f64>,
    pub spring_compression: Vec<f64>,
    /// The neglected tension change across each wheel's wrap, kN/m (see
    /// [`GeneralState::wrap_tension_jump`](crate::general::GeneralState::wrap_tension_jump)).
    pub wrap_tension_jump: Vec<f64>,
    pub span_min_sinkage: Vec<f64>,
    pub span_horizontal_tension: Vec<f64>,
    pub span_left_angle_deg: Vec<f64>,
    pub span_right_angle_deg: Vec<f64>,
    pub span_flat_length: Vec<f64>,
    /// Horizontal length of each span's part above the surface, m.
    pub span_free_length: Vec<f64>,
    /// What the hull's belly carries (the whole vehicle), kN; its length in contact, m;
    /// its largest pressure, kN/m² (NaN without a belly).
    pub belly_load: f64,
    pub belly_contact_length: f64,
    pub belly_max_pressure: f64,
    /// 0 valley (interior minimum), 1 on the surface, 2 monotone (no interior minimum).
    pub span_regime: Vec<u8>,
    /// The largest sinkage the terrain has seen once the vehicle has passed (z_u behind
    /// it), m; the rut's depth after the elastic rebound (NaN without the terrain's
    /// memory), m; the compaction resistance of one track, the work lost per unit travel
    /// (b ∮ p dz along each element's history; b k z_max^(n+1)/(n+1) without memory), kN.
    pub max_terrain_sinkage: f64,
    pub rut_depth: f64,
    pub compaction_resistance: f64,
    /// A sweep's multi-pass coefficient under the terrain's memory: the last pass's
    /// compaction resistance over the first's (1 for one pass; NaN without memory).
    pub multipass_coefficient: f64,
    pub residual: f64,
    pub iterations: usize,
    pub continuation_steps: usize,
    /// Warning flags, as the periodic model's: [`crate::outputs::WARN_HULL`], [`crate::outputs::WARN_SLOPE`].
    pub flags: u8,
}

impl GeneralOutputs {
    pub fn new(
        track: &TrackSystem,
        layout: &Layout,
        terrain: Terrain,
        sol: &GeneralSolution,
    ) -> Self {
        let st = &sol.state;
        let (k, n) = (terrain.k, terrain.n);
        let r = track.road_wheel_radius;
        let contact = st.contact(&layout.stations, r);
        let (x0, x1) = match (contact.first(), contact.last()) {
            (Some(a), Some(b)) => (a.0, b.1),
            _ => (f64::NAN, f64::NAN),
        };
        let contact_length: f64 = contact.iter().map(|(a, b)| b - a).sum();
        let b = track.track_width;
        let pmax: Vec<f64> = st
            .wrap_max_sinkage
            .iter()
            .map(|z| k * pw(z.max(0.0), n))
            .collect();
        let smax = st.sinkage.iter().cloned().fold(0.0, f64::max);
        let deepest = st.wrap_max_sinkage.iter().cloned().fold(0.0, f64::max);
        // the wheels' maxima on the laws their elements have reached them by (under the
        // terrain's memory a shallower wheel reloads: less than k s^n)
        let pmax: Vec<f64> = match layout.memory {
            Some(_) => st
                .wrap_max_sinkage
                .iter()
                .zip(&st.wheel_laws)
                .map(|(&z, (a, b))| a.p(z).max(b.p(z)))
                .collect(),
            None => pmax,
        };
        let (max_terrain_sinkage, rut_depth, compaction) = match layout.memory {
            Some(m) => {
                let zu = deepest.max(m.prior);
                let before = Law::of(k, n, m.prior, &m);
                let after = Law::of(k, n, zu, &m);
                (zu, after.zb, before.work_to(&after))
            }
            None => (deepest, f64::NAN, k * pw(deepest, n + 1.0) / (n + 1.0)),
        };
        let span_min: Vec<f64> = st.spans.iter().map(|s| s.min_sinkage(n)).collect();
        let mut out = GeneralOutputs {
            max_terrain_sinkage,
            rut_depth,
            compaction_resistance: b * compaction,
            multipass_coefficient: if layout.memory.is_some() {
                1.0
            } else {
                f64::NAN
            },
            sinkage: smax,
            min_sinkage: span_min.iter().cloned().fold(f64::INFINITY, f64::min),
            mmp: pmax.iter().sum::<f64>() / pmax.len() as f64,
            peak_pressure: if layout.memory.is_some() {
                pmax.iter().cloned().fold(0.0, f64::max)
            } else {
                k * pw(smax, n)
            },
            mgp: track.weight / (2.0 * b * contact_length),
            ngp: track.nominal_pressure(),
            pitch_deg: st.slope.atan().to_degrees(),
            heave: st.heave,
            sprocket_tension: st.tension_sprocket,
            idler_tension: st.tension_idler,
            sprocket_torque: b * (st.tension_sprocket - st.tension_idler) * track.sprocket_radius,
            sprocket_angle_deg: st.sprocket_angle.to_degrees(),
            idler_angle_deg: st.idler_angle.to_degrees(),
            tensioner_compression: st.ends.dc,
            length_gain: st.length_gain,
            contact_start: x0,
            contact_end: x1,
            contact_length,
            wheel_in_contact: st
                .wheel_sinkage
                .iter()
                .map(|&s| if s > 0.0 { 1.0 } else { 0.0 })
                .collect(),
            wheel_on_track: st
                .on_track
                .iter()
                .map(|&o| if o { 1.0 } else { 0.0 })
                .collect(),
            wheel_clearance: st.clearance.clone(),
            span_free_length: st.spans.iter().map(|s| s.air).collect(),
            belly_load: if layout.belly.is_some() {
                st.belly_load
            } else {
                f64::NAN
            },
            belly_contact_length: if layout.belly.is_some() {
                st.belly_contact_length
            } else {
                f64::NAN
            },
            belly_max_pressure: if layout.belly.is_some() {
                k * st.belly_max_sinkage.max(0.0).powf(n)
            } else {
                f64::NAN
            },
            wheel_positions: layout.stations.clone(),
            wheel_sinkage: st.wheel_sinkage.clone(),
            wheel_load: st.load.clone(),
            wheel_max_pressure: pmax,
            spring_compression: st.spring_compression.clone(),
            wrap_tension_jump: st.wrap_tension_jump.clone(),
            span_min_sinkage: span_min,
            span_horizontal_tension: st.spans.iter().map(|s| s.h).collect(),
            span_left_angle_deg: st.spans.iter().map(|s| s.phi_l.to_degrees()).collect(),
            span_right_angle_deg: st.spans.iter().map(|s| s.phi_r.to_degrees()).collect(),
            span_flat_length: st.spans.iter().map(|s| s.flat.max(0.0)).collect(),
            span_regime: st.spans.iter().map(|s| s.regime.code()).collect(),
            residual: sol.residual,
            iterations: sol.iterations,
            continuation_steps: sol.continuation_steps,
            flags: 0,
        };
        let steepest = out.max_slope_deg();
        out.flags = warning_flags(smax >= r, steepest);
        out
    }

    /// The steepest junction angle of the spans, deg.
    pub fn max_slope_deg(&self) -> f64 {
        self.span_left_angle_deg
            .iter()
            .chain(&self.span_right_angle_deg)
            .fold(0.0, |m: f64, a| m.max(a.abs()))
    }

    /// The warnings in words.
    pub fn warnings(&self, road_wheel_radius: f64) -> Vec<String> {
        warnings(
            self.flags,
            self.sinkage,
            road_wheel_radius,
            self.max_slope_deg(),
        )
    }
}

/// How a row of [`GENERAL_COLUMNS`] reads its value(s) from the outputs.
#[derive(Clone, Copy)]
pub enum GeneralValue {
    /// One value.
    Point(fn(&GeneralOutputs) -> f64),
    /// One value a wheel or a span (as the row's [`Per`] says).
    Many(fn(&GeneralOutputs) -> &[f64]),
}

const fn many(
    name: &'static str,
    unit: &'static str,
    meaning: &'static str,
    per: Per,
) -> OutputSpec {
    OutputSpec {
        name,
        unit,
        meaning,
        per,
    }
}

/// The general model's numeric outputs (the span regimes, names, are not among them).
pub const GENERAL_COLUMNS: [(OutputSpec, GeneralValue); 43] = {
    use GeneralValue::{Many, Point};
    use Per::{Span, Wheel};
    [
        (
            point(
                "max_terrain_sinkage",
                "m",
                "largest sinkage the terrain has seen once the vehicle has passed",
            ),
            Point(|o| o.max_terrain_sinkage),
        ),
        (
            point(
                "rut_depth",
                "m",
                "rut depth behind the vehicle after the elastic rebound (terrain memory)",
            ),
            Point(|o| o.rut_depth),
        ),
        (
            point(
                "compaction_resistance",
                "kN",
                "compaction resistance of one track: the work lost per unit travel",
            ),
            Point(|o| o.compaction_resistance),
        ),
        (
            point(
                "multipass_coefficient",
                "1",
                "the last pass's compaction resistance over the first's (terrain memory)",
            ),
            Point(|o| o.multipass_coefficient),
        ),
        (
            point("sinkage", "m", "largest road-wheel sinkage"),
            Point(|o| o.sinkage),
        ),
        (
            point(
                "min_sinkage",
                "m",
                "smallest sinkage of the track between wheels",
            ),
            Point(|o| o.min_sinkage),
        ),
        (
            point(
                "mmp",
                "kN/m^2",
                "mean maximum pressure: the mean of the wheels' maxima",
            ),
            Point(|o| o.mmp),
        ),
        (
            point("peak_pressure", "kN/m^2", "largest pressure anywhere"),
            Point(|o| o.peak_pressure),
        ),
        (
            point(
                "mgp",
                "kN/m^2",
                "mean ground pressure W / (2b x contact length)",
            ),
            Point(|o| o.mgp),
        ),
        (
            point("ngp", "kN/m^2", "nominal ground pressure W / (2bL)"),
            Point(|o| o.ngp),
        ),
        (
            point("pitch_deg", "deg", "hull pitch, positive sprocket end down"),
            Point(|o| o.pitch_deg),
        ),
        (
            point("heave", "m", "hull sinkage at mid-length from hard ground"),
            Point(|o| o.heave),
        ),
        (
            point(
                "sprocket_tension",
                "kN/m",
                "track tension at the sprocket end of the lower run",
            ),
            Point(|o| o.sprocket_tension),
        ),
        (
            point(
                "idler_tension",
                "kN/m",
                "track tension at the idler end of the lower run",
            ),
            Point(|o| o.idler_tension),
        ),
        (
            point(
                "sprocket_torque",
                "kN m",
                "torque the parked sprocket holds, per track",
            ),
            Point(|o| o.sprocket_torque),
        ),
        (
            point(
                "sprocket_angle_deg",
                "deg",
                "track angle to the horizontal at the sprocket",
            ),
            Point(|o| o.sprocket_angle_deg),
        ),
        (
            point(
                "idler_angle_deg",
                "deg",
                "track angle to the horizontal at the idler",
            ),
            Point(|o| o.idler_angle_deg),
        ),
        (
            point(
                "tensioner_compression",
                "m",
                "additional tensioner compression",
            ),
            Point(|o| o.tensioner_compression),
        ),
        (
            point(
                "length_gain",
                "m",
                "growth of the lower run between the end-wheel axes",
            ),
            Point(|o| o.length_gain),
        ),
        (
            point(
                "contact_start",
                "m",
                "front end of the contact, from the sprocket-end wheel axis",
            ),
            Point(|o| o.contact_start),
        ),
        (
            point(
                "contact_end",
                "m",
                "rear end of the contact, from the sprocket-end wheel axis",
            ),
            Point(|o| o.contact_end),
        ),
        (
            point(
                "contact_length",
                "m",
                "length of the lower run in or on the terrain",
            ),
            Point(|o| o.contact_length),
        ),
        (
            point(
                "belly_load",
                "kN",
                "load the hull's belly carries, the whole vehicle (NaN: no belly)",
            ),
            Point(|o| o.belly_load),
        ),
        (
            point(
                "belly_contact_length",
                "m",
                "length of the belly pressed into the terrain",
            ),
            Point(|o| o.belly_contact_length),
        ),
        (
            point(
                "belly_max_pressure",
                "kN/m^2",
                "largest pressure under the belly",
            ),
            Point(|o| o.belly_max_pressure),
        ),
        (
            point(
                "residual",
                "1",
                "largest relative residual at the returned state",
            ),
            Point(|o| o.residual),
        ),
        (
            point("iterations", "1", "Newton iterations"),
            Point(|o| o.iterations as f64),
        ),
        (
            point(
                "continuation_steps",
                "1",
                "steps of the continuation in the layout",
            ),
            Point(|o| o.continuation_steps as f64),
        ),
        (
            many(
                "wheel_positions",
                "m",
                "road-wheel stations from the sprocket-end axis",
                Wheel,
            ),
            Many(|o| &o.wheel_positions),
        ),
        (
            many("wheel_sinkage", "m", "sinkage under each road wheel", Wheel),
            Many(|o| &o.wheel_sinkage),
        ),
        (
            many(
                "wheel_in_contact",
                "1",
                "1 where the wheel's lowest point is below the surface, 0 in the air",
                Wheel,
            ),
            Many(|o| &o.wheel_in_contact),
        ),
        (
            many(
                "wheel_on_track",
                "1",
                "1 where the wheel presses on the track, 0 where it has left it (hanging at zero spring force above the straight track)",
                Wheel,
            ),
            Many(|o| &o.wheel_on_track),
        ),
        (
            many(
                "wheel_clearance",
                "m",
                "how far a wheel off the track clears the track beneath it (0 on the track)",
                Wheel,
            ),
            Many(|o| &o.wheel_clearance),
        ),
        (
            many(
                "wheel_load",
                "kN",
                "vertical load each road wheel carries, per track",
                Wheel,
            ),
            Many(|o| &o.wheel_load),
        ),
        (
            many(
                "wheel_max_pressure",
                "kN/m^2",
                "largest pressure under each road wheel",
                Wheel,
            ),
            Many(|o| &o.wheel_max_pressure),
        ),
        (
            many(
                "spring_compression",
                "m",
                "additional compression of each wheel's spring",
                Wheel,
            ),
            Many(|o| &o.spring_compression),
        ),
        (
            many(
                "wrap_tension_jump",
                "kN/m",
                "tension change across each wheel's wrap that the continuous tension neglects",
                Wheel,
            ),
            Many(|o| &o.wrap_tension_jump),
        ),
        (
            many(
                "span_min_sinkage",
                "m",
                "smallest sinkage of each span",
                Span,
            ),
            Many(|o| &o.span_min_sinkage),
        ),
        (
            many(
                "span_horizontal_tension",
                "kN/m",
                "horizontal tension of each span",
                Span,
            ),
            Many(|o| &o.span_horizontal_tension),
        ),
        (
            many(
                "span_left_angle_deg",
                "deg",
                "signed junction angle of each span on its sprocket-side wheel",
                Span,
            ),
            Many(|o| &o.span_left_angle_deg),
        ),
        (
            many(
                "span_right_angle_deg",
                "deg",
                "signed junction angle of each span on its idler-side wheel",
                Span,
            ),
            Many(|o| &o.span_right_angle_deg),
        ),
        (
            many(
                "span_flat_length",
                "m",
                "length of each span lying on the surface",
                Span,
            ),
            Many(|o| &o.span_flat_length),
        ),
        (
            many(
                "span_free_length",
                "m",
                "horizontal length of each span above the surface",
                Span,
            ),
            Many(|o| &o.span_free_length),
        ),
    ]
};
