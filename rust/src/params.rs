//! Inputs of the model (docs/model.md §1): the track system, the terrain and the geometry choice.
//! SI units with kN; angles in radians inside the core.

use crate::error::{Error, Result};

/// How a parameter is held and read at the edge (Python, TOML, sweeps).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A real number.
    Real,
    /// A real number given in degrees at the edge and held in radians in the core.
    Angle,
    /// A whole number.
    Count,
    /// A real number or nothing.
    OptionalReal,
    /// A list of real numbers or nothing (its length is the physics' to check).
    List,
}

/// The valid range of a parameter (of each element, for a list).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// A finite number > 0.
    Positive,
    /// A number > 0, `inf` allowed (an infinitely stiff element).
    PositiveOrInf,
    /// A finite number >= 0.
    NonNegative,
    /// Any finite number (the physics bounds it further).
    Finite,
    /// An angle strictly between 0 and 90 degrees.
    AcuteAngle,
    /// A whole number in `[min, max]`.
    Whole { min: u32, max: u32 },
}

/// What a parameter is when it is not given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Default {
    /// It must be given.
    Required,
    /// This number.
    Number(f64),
    /// Nothing: the physics derives it (the text says how).
    Derived(&'static str),
}

/// Which sweeps may vary a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sweep {
    /// None (lists, and what only sizes a plot or an empirical formula).
    No,
    /// Every model's.
    Yes,
    /// The general model's only (the periodic one holds it fixed).
    General,
}

/// One row of the parameter table: everything the edges need to know about a parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spec {
    /// The public name (Python, TOML, sweeps, error messages).
    pub name: &'static str,
    /// The symbol in docs/model.md.
    pub symbol: &'static str,
    /// The unit at the edge ("-" for counts).
    pub unit: &'static str,
    pub kind: Kind,
    pub range: Range,
    pub default: Default,
    pub sweep: Sweep,
    /// What it is, in a line.
    pub meaning: &'static str,
}

impl Spec {
    /// The valid range in words, as error messages give it.
    pub fn valid(&self) -> String {
        let unit = self.unit;
        let range = match self.range {
            Range::Positive => format!("a finite number > 0 {unit}"),
            Range::PositiveOrInf => {
                format!("> 0 {unit} (inf for an infinitely stiff element)")
            }
            Range::NonNegative => format!("a finite number >= 0 {unit}"),
            Range::Finite => format!("a finite number ({unit})"),
            Range::AcuteAngle => "an angle strictly between 0 and 90 degrees".to_string(),
            Range::Whole { min, max } => format!("an integer in [{min}, {max}]"),
        };
        match self.kind {
            Kind::OptionalReal => format!("None or {range}"),
            Kind::List => format!("None or a list, each element {range}"),
            _ => range,
        }
    }

    /// Whether `v` (at the edge: degrees for angles) is in range.
    #[inline]
    pub fn admits(&self, v: f64) -> bool {
        match self.range {
            Range::Positive => v.is_finite() && v > 0.0,
            Range::PositiveOrInf => v > 0.0 && !v.is_nan(),
            Range::NonNegative => v.is_finite() && v >= 0.0,
            Range::Finite => v.is_finite(),
            Range::AcuteAngle => v.is_finite() && v > 0.0 && v < 90.0,
            Range::Whole { min, max } => {
                v.is_finite() && v.fract() == 0.0 && v >= min as f64 && v <= max as f64
            }
        }
    }

    #[inline]
    fn check(&self, v: f64) -> Result<()> {
        if self.admits(v) {
            Ok(())
        } else {
            self.refuse(v)
        }
    }

    /// The error for a value out of range (out of line: the check runs for every point of
    /// a sweep, the error almost never).
    #[cold]
    #[inline(never)]
    fn refuse(&self, v: f64) -> Result<()> {
        Err(Error::invalid(self.name, v, &self.valid()))
    }
}

/// A value as the core holds it, read or written through the table.
trait Slot {
    fn number(&self, kind: Kind) -> Option<f64>;
    fn set_number(&mut self, kind: Kind, v: f64) -> bool;
    fn list(&self) -> Option<&[f64]>;
    fn set_list(&mut self, v: Option<Vec<f64>>) -> bool;
    fn initial(d: Default) -> Self
    where
        Self: Sized;
    /// Check the value against the parameter's row (each element, for a list).
    #[inline]
    fn check(&self, spec: &Spec) -> Result<()> {
        match self.list() {
            Some(list) => match list.iter().position(|&v| !spec.admits(v)) {
                Some(i) => {
                    let shown = format!("{list:?} (element {i} = {})", list[i]);
                    Err(Error::invalid(spec.name, shown, &spec.valid()))
                }
                None => Ok(()),
            },
            None => match self.number(spec.kind) {
                Some(v) => spec.check(v),
                None => Ok(()),
            },
        }
    }
}

impl Slot for f64 {
    fn number(&self, kind: Kind) -> Option<f64> {
        Some(if kind == Kind::Angle {
            self.to_degrees()
        } else {
            *self
        })
    }
    fn set_number(&mut self, kind: Kind, v: f64) -> bool {
        *self = if kind == Kind::Angle {
            v.to_radians()
        } else {
            v
        };
        true
    }
    fn list(&self) -> Option<&[f64]> {
        None
    }
    fn set_list(&mut self, _: Option<Vec<f64>>) -> bool {
        false
    }
    fn initial(d: Default) -> Self {
        match d {
            Default::Number(v) => v,
            _ => f64::NAN,
        }
    }
}

impl Slot for u32 {
    fn number(&self, _: Kind) -> Option<f64> {
        Some(*self as f64)
    }
    fn set_number(&mut self, _: Kind, v: f64) -> bool {
        // the range check (whole, within u32) comes first: see `TrackSystem::set`
        *self = v as u32;
        true
    }
    fn list(&self) -> Option<&[f64]> {
        None
    }
    fn set_list(&mut self, _: Option<Vec<f64>>) -> bool {
        false
    }
    fn initial(d: Default) -> Self {
        match d {
            Default::Number(v) => v as u32,
            _ => 0,
        }
    }
}

impl Slot for Option<f64> {
    fn number(&self, _: Kind) -> Option<f64> {
        *self
    }
    fn set_number(&mut self, _: Kind, v: f64) -> bool {
        *self = Some(v);
        true
    }
    fn list(&self) -> Option<&[f64]> {
        None
    }
    fn set_list(&mut self, v: Option<Vec<f64>>) -> bool {
        // nothing (None) is the only list an optional number takes
        if v.is_none() {
            *self = None;
        }
        v.is_none()
    }
    fn initial(d: Default) -> Self {
        match d {
            Default::Number(v) => Some(v),
            _ => None,
        }
    }
}

impl Slot for Option<Vec<f64>> {
    fn number(&self, _: Kind) -> Option<f64> {
        None
    }
    fn set_number(&mut self, _: Kind, _: f64) -> bool {
        false
    }
    fn list(&self) -> Option<&[f64]> {
        self.as_deref()
    }
    fn set_list(&mut self, v: Option<Vec<f64>>) -> bool {
        *self = v;
        true
    }
    fn initial(_: Default) -> Self {
        None
    }
}

/// The parameter table. Each row is one parameter of a track system: the field of
/// [`TrackSystem`] and its type, the [`Field`] naming it, its public name, symbol, unit,
/// kind, range, default, sweepability and meaning. The struct, [`Field`], [`PARAMETERS`],
/// reading and writing by name ([`TrackSystem::get`], [`TrackSystem::set`]), the range
/// checks of [`TrackSystem::validate`] and, through the binding, the Python dataclass, the
/// vehicle files and the sweeps all follow from it (docs/model.md §13).
macro_rules! parameters {
    ($( $field:ident : $ty:ty, $variant:ident, $name:literal, $symbol:literal, $unit:literal,
        $kind:ident, $range:expr, $default:expr, $sweep:ident, $meaning:literal; )*) => {
        /// One track system (both tracks of the vehicle are identical): the parameter table's
        /// fields, SI units with kN, angles in radians (degrees at the edge).
        #[derive(Debug, Clone, PartialEq)]
        pub struct TrackSystem {
            $( #[doc = concat!($symbol, ", ", $meaning, ", ", $unit, ".")] pub $field: $ty, )*
        }

        /// A parameter of [`TrackSystem`], by its row of the table.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Field {
            $( #[doc = $meaning] $variant, )*
        }

        /// The parameter table, in [`Field`] order.
        pub const PARAMETERS: &[Spec] = &[
            $( Spec {
                name: $name, symbol: $symbol, unit: $unit, kind: Kind::$kind,
                range: $range, default: $default, sweep: Sweep::$sweep, meaning: $meaning,
            }, )*
        ];

        impl Field {
            /// Every parameter, in table order.
            pub const ALL: &'static [Field] = &[ $( Field::$variant, )* ];

            fn slot(self, t: &TrackSystem) -> &dyn Slot {
                match self { $( Field::$variant => &t.$field, )* }
            }

            fn slot_mut(self, t: &mut TrackSystem) -> &mut dyn Slot {
                match self { $( Field::$variant => &mut t.$field, )* }
            }
        }

        impl TrackSystem {
            /// Every parameter against its row's range (statically dispatched: it runs
            /// for every point of a sweep).
            fn check_ranges(&self) -> Result<()> {
                $( Slot::check(&self.$field, &PARAMETERS[Field::$variant as usize])?; )*
                Ok(())
            }

            /// A track system with every parameter at its default (required ones NaN or 0:
            /// set them before use; [`TrackSystem::validate`] names any left out).
            pub fn defaults() -> Self {
                TrackSystem { $( $field: <$ty as Slot>::initial($default), )* }
            }
        }
    };
}

use Range::*;

#[rustfmt::skip]
parameters! {
    weight: f64, Weight, "weight", "W", "kN",
        Real, Positive, Default::Required, Yes, "vehicle weight";
    track_width: f64, TrackWidth, "track_width", "b", "m",
        Real, Positive, Default::Required, Yes, "track width";
    road_wheel_span: f64, RoadWheelSpan, "road_wheel_span", "L", "m",
        Real, Positive, Default::Required, Yes,
        "distance between the centres of the end road wheels";
    road_wheel_radius: f64, RoadWheelRadius, "road_wheel_radius", "r", "m",
        Real, Positive, Default::Required, Yes, "road-wheel radius";
    road_wheels: u32, RoadWheels, "road_wheels", "N", "-",
        Count, Whole { min: 2, max: MAX_COUNT }, Default::Required, Yes, "road wheels per track";
    sprocket_angle: f64, SprocketAngleDeg, "sprocket_angle_deg", "α0", "deg",
        Angle, AcuteAngle, Default::Required, Yes,
        "angle of the track to the horizontal on the sprocket side, vehicle on hard ground";
    idler_angle: f64, IdlerAngleDeg, "idler_angle_deg", "β0", "deg",
        Angle, AcuteAngle, Default::Required, Yes,
        "the same on the tensioning-wheel (idler) side";
    idler_height: f64, IdlerHeight, "idler_height", "a0", "m",
        Real, Positive, Default::Required, Yes,
        "vertical distance from the road-wheel centre up to the tensioning-wheel centre, hard ground";
    sprocket_radius: f64, SprocketRadius, "sprocket_radius", "r_s", "m",
        Real, Positive, Default::Required, Yes, "sprocket radius";
    idler_radius: f64, IdlerRadius, "idler_radius", "r_t", "m",
        Real, Positive, Default::Required, Yes, "tensioning-wheel radius";
    suspension_stiffness: f64, SuspensionStiffness, "suspension_stiffness", "k_s", "kN/m",
        Real, PositiveOrInf, Default::Required, Yes,
        "combined suspension stiffness of one track (inf: rigid)";
    tensioner_stiffness: f64, TensionerStiffness, "tensioner_stiffness", "k_t", "kN/m",
        Real, PositiveOrInf, Default::Required, Yes,
        "track-tensioner spring stiffness (inf: fixed tensioning wheel)";
    track_weight: f64, TrackWeight, "track_weight", "ρ", "kN/m",
        Real, NonNegative, Default::Required, Yes,
        "track weight per unit track length (0: straight upper run)";
    rollers: u32, Rollers, "rollers", "m", "-",
        Count, Whole { min: 0, max: MAX_COUNT }, Default::Required, Yes, "supporting rollers";
    initial_tension: f64, InitialTension, "initial_tension", "T0", "kN/m",
        Real, Positive, Default::Required, Yes,
        "initial track tension per unit track width, hard ground";
    upper_spans: Option<Vec<f64>>, UpperSpans, "upper_spans", "λ_1..λ_{m+1}", "m",
        List, Positive, Default::Derived("m + 1 equal spans over the hard-ground sprocket-idler distance"), No,
        "horizontal spacings of the upper-run supports from the sprocket to the tensioning wheel";
    track_pitch: Option<f64>, TrackPitch, "track_pitch", "t_p", "m",
        OptionalReal, Positive, Default::Derived("None (Rowland's formula then asks for it)"), No,
        "track pitch, for Rowland's formula and the drawn links only";
    cg_offset: f64, CgOffset, "cg_offset", "L/2 − x_G", "m",
        Real, Finite, Default::Number(0.0), General,
        "horizontal distance of the centre of gravity from the middle of L, positive toward the sprocket-end road wheel (general model)";
    wheel_positions: Option<Vec<f64>>, WheelPositions, "wheel_positions", "x_i", "m",
        List, Finite, Default::Derived("equal spacing"), No,
        "the N road-wheel stations from the sprocket-end road-wheel axis, first 0 and last L (general model)";
    wheel_stiffness: Option<Vec<f64>>, WheelStiffness, "wheel_stiffness", "k_i", "kN/m",
        List, PositiveOrInf, Default::Derived("suspension_stiffness / N each"), No,
        "the N road-wheel spring stiffnesses (inf: rigid; general model)";
    track_gauge: Option<f64>, TrackGauge, "track_gauge", "g", "m",
        OptionalReal, Positive, Default::Derived("None (needed only for the soil stress)"), No,
        "centre distance of the two tracks, for the stress in the soil below the vehicle";
    ground_clearance: Option<f64>, GroundClearance, "ground_clearance", "h_b", "m",
        OptionalReal, Positive, Default::Derived("None (no belly: the hull never meets the terrain)"), General,
        "height of the hull's flat belly above the road wheels' lowest points, vehicle on hard ground (general model)";
    belly_width: Option<f64>, BellyWidth, "belly_width", "B_b", "m",
        OptionalReal, Positive, Default::Derived("None (needed with ground_clearance)"), General,
        "width of the hull's belly, the whole vehicle (general model)";
}

impl Field {
    /// Look a parameter up by its public name.
    pub fn from_name(name: &str) -> Option<Field> {
        Field::ALL.iter().copied().find(|f| f.name() == name)
    }

    /// The parameter's row of the table.
    pub fn spec(self) -> &'static Spec {
        &PARAMETERS[self as usize]
    }

    /// The public name.
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// Whether the field is a count (road wheels, rollers).
    pub fn is_count(self) -> bool {
        self.spec().kind == Kind::Count
    }

    /// The parameters a sweep of the periodic model may vary (the general model's also
    /// [`Sweep::General`] ones).
    pub fn sweepable(general: bool) -> impl Iterator<Item = Field> {
        Field::ALL
            .iter()
            .copied()
            .filter(move |f| match f.spec().sweep {
                Sweep::Yes => true,
                Sweep::General => general,
                Sweep::No => false,
            })
    }

    /// The value of this number of `t` at the edge (angles in degrees); NaN for a list or
    /// an optional number that is not given.
    pub fn get(self, t: &TrackSystem) -> f64 {
        self.slot(t).number(self.spec().kind).unwrap_or(f64::NAN)
    }

    /// Set this number of `t` to `v` (angles in degrees); a count must be a whole number
    /// in its range, and a list cannot be set from a number.
    pub fn apply(self, t: &mut TrackSystem, v: f64) -> Result<()> {
        let spec = self.spec();
        if spec.kind == Kind::Count {
            spec.check(v)?;
        }
        if self.slot_mut(t).set_number(spec.kind, v) {
            Ok(())
        } else {
            Err(Error::invalid(spec.name, v, &spec.valid()))
        }
    }

    /// The list this parameter holds in `t` (None if it is not given or not a list).
    pub fn list(self, t: &TrackSystem) -> Option<&[f64]> {
        self.slot(t).list()
    }

    /// Set this list (or optional number, to None) of `t`.
    pub fn apply_list(self, t: &mut TrackSystem, v: Option<Vec<f64>>) -> Result<()> {
        let spec = self.spec();
        if self.slot_mut(t).set_list(v) {
            Ok(())
        } else {
            Err(Error::invalid(spec.name, "a list", &spec.valid()))
        }
    }
}

/// Bekker terrain `p = k z^n`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Terrain {
    /// k, kN/m^(n+2).
    pub k: f64,
    /// n > 0, dimensionless.
    pub n: f64,
}

/// How equations (22, 23, 31, 32) of the suspension geometry are solved (docs/model.md §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Geometry {
    /// As they stand (default).
    Exact,
    /// The paper's linearization in δα, δβ, Δa (eqs 46–57).
    Linearized,
}

impl Geometry {
    /// Parse "exact" / "linearized".
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "exact" => Ok(Geometry::Exact),
            "linearized" => Ok(Geometry::Linearized),
            other => Err(Error::invalid(
                "geometry",
                format!("{other:?}"),
                "\"exact\" or \"linearized\"",
            )),
        }
    }
}

/// The largest road-wheel or roller count accepted.
pub const MAX_COUNT: u32 = 10_000;

impl TrackSystem {
    /// Check every field against its valid range; the error names the field.
    pub fn validate(&self) -> Result<()> {
        // each parameter against its range (the table's); the physics' own checks follow
        self.check_ranges()?;
        let l = self.half_spacing();
        if 2.0 * self.road_wheel_radius >= 2.0 * l {
            return Err(Error::invalid(
                "road_wheel_radius",
                self.road_wheel_radius,
                &format!(
                    "smaller than half the road-wheel spacing L/(N-1)/2 = {l} m (wheels must not overlap)"
                ),
            ));
        }
        if let Some(spans) = &self.upper_spans {
            let want = self.rollers as usize + 1;
            if spans.len() != want {
                return Err(Error::invalid(
                    "upper_spans",
                    format!("{} values", spans.len()),
                    &format!("rollers + 1 = {want} values"),
                ));
            }
        }
        // hard-ground horizontal distances road wheel -> idler / sprocket must be positive
        let crate::suspension::HardGround {
            d0,
            cos_a0,
            cos_b0,
            c0,
            e0,
            ..
        } = crate::suspension::HardGround::of(self);
        let r = self.road_wheel_radius;
        if c0.is_nan() || c0 <= 0.0 {
            return Err(Error::invalid(
                "idler_height",
                self.idler_height,
                &format!("such that the idler lies ahead of the end road wheel: c(a0, beta0) = {c0} m must be > 0"),
            ));
        }
        if e0.is_nan() || e0 <= 0.0 {
            return Err(Error::invalid(
                "sprocket_radius",
                self.sprocket_radius,
                &format!("such that the sprocket lies beyond the end road wheel: e(d0, alpha0) = {e0} m must be > 0"),
            ));
        }
        // the track must rise from the end road wheel to the sprocket and to the idler:
        // on the other root of eqs 27, 28 it would run backwards between them
        let ends = [
            (
                "sprocket",
                "sprocket_angle_deg",
                self.sprocket_angle,
                cos_a0,
                d0,
                self.sprocket_radius,
                "d0 + (r - r_s) cos(alpha0)",
            ),
            (
                "idler",
                "idler_angle_deg",
                self.idler_angle,
                cos_b0,
                self.idler_height,
                self.idler_radius,
                "a0 + (r - r_t) cos(beta0)",
            ),
        ];
        for (wheel, name, angle, cos, height, radius, formula) in ends {
            let rise = crate::suspension::track_rise(height, r - radius, cos);
            if rise.is_nan() || rise <= 0.0 {
                return Err(Error::invalid(
                    name,
                    angle.to_degrees(),
                    &format!(
                        "such that the track rises from the end road wheel to the {wheel}: \
                         {formula} = {rise} m must be > 0 (d0 = idler_height + idler_radius - \
                         sprocket_radius)"
                    ),
                ));
            }
        }
        // the upper run must not sag below the ground on hard ground
        let clearance = r + self.idler_height + self.idler_radius;
        let longest = crate::suspension::longest_span(self, c0, e0);
        let sag = crate::suspension::catenary_sag(self, self.initial_tension, longest);
        if sag.is_nan() || sag >= clearance {
            return Err(Error::invalid(
                "initial_tension",
                self.initial_tension,
                &format!(
                    "large enough that the upper run, {} kN/m of track over spans of up to {} m, \
                     stays above the ground: it would sag {sag:.4e} m between its supports, \
                     which are {clearance} m above the ground",
                    self.track_weight, longest
                ),
            ));
        }
        // the general model's layout (CG within the contact, stations, springs)
        if self.has_layout() {
            crate::general::Layout::of(self)?;
        }
        Ok(())
    }

    /// Whether any of the general model's layout fields is given (a CG offset, stations or
    /// per-wheel stiffnesses).
    pub fn has_layout(&self) -> bool {
        self.cg_offset != 0.0
            || self.wheel_positions.is_some()
            || self.wheel_stiffness.is_some()
            || self.ground_clearance.is_some()
            || self.belly_width.is_some()
    }

    /// [`TrackSystem::validate`], and an error naming `cg_offset` where the periodic model
    /// cannot represent the track system ([`TrackSystem::is_periodic`]).
    pub fn check_periodic(&self) -> Result<()> {
        self.validate()?;
        if self.is_periodic() {
            Ok(())
        } else {
            Err(Error::invalid(
                "cg_offset",
                self.cg_offset,
                "0 with equal wheel spacing and equal springs for the periodic model \
                 (this track system needs the general model)",
            ))
        }
    }

    /// The same track system with the layout fields at their defaults (the periodic
    /// vehicle the general model starts from).
    pub fn without_layout(&self) -> TrackSystem {
        TrackSystem {
            cg_offset: 0.0,
            wheel_positions: None,
            wheel_stiffness: None,
            ground_clearance: None,
            belly_width: None,
            ..self.clone()
        }
    }

    /// Whether the paper's periodic model represents this track system exactly: CG at the
    /// middle, equal spacing, equal springs adding up to `suspension_stiffness`.
    pub fn is_periodic(&self) -> bool {
        !self.has_layout() || crate::general::Layout::of(self).is_ok_and(|l| l.is_periodic(self))
    }

    /// l = L / (2(N−1)), half the road-wheel spacing, m.
    pub fn half_spacing(&self) -> f64 {
        self.road_wheel_span / (2.0 * (self.road_wheels as f64 - 1.0))
    }

    /// Nominal ground pressure W/(2bL), kN/m².
    pub fn nominal_pressure(&self) -> f64 {
        self.weight / (2.0 * self.track_width * self.road_wheel_span)
    }
}

/// A track system checked once for the periodic model ([`TrackSystem::validate`] and
/// [`TrackSystem::is_periodic`]): repeated solves of it skip the checks.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicTrack(TrackSystem);

impl PeriodicTrack {
    /// Check `track` for the periodic model.
    pub fn new(track: TrackSystem) -> Result<Self> {
        track.check_periodic()?;
        Ok(PeriodicTrack(track))
    }

    /// The track system.
    pub fn get(&self) -> &TrackSystem {
        &self.0
    }
}

impl Terrain {
    /// Check k and n.
    pub fn validate(&self) -> Result<()> {
        if !(self.k.is_finite() && self.k > 0.0) {
            return Err(Error::invalid(
                "k",
                self.k,
                "a finite number > 0 kN/m^(n+2)",
            ));
        }
        if !(self.n.is_finite() && self.n > 0.0 && self.n <= 10.0) {
            return Err(Error::invalid("n", self.n, "a number in (0, 10]"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::paper_vehicle;

    #[test]
    fn the_table_and_the_fields_agree() {
        assert_eq!(PARAMETERS.len(), Field::ALL.len());
        for (i, &f) in Field::ALL.iter().enumerate() {
            assert_eq!(f as usize, i);
            assert_eq!(Field::from_name(f.name()), Some(f));
            assert!(PARAMETERS[i + 1..].iter().all(|s| s.name != f.name()));
        }
    }

    #[test]
    fn numbers_round_trip_through_the_table() {
        let t = paper_vehicle("I").unwrap();
        let mut u = TrackSystem::defaults();
        for &f in Field::ALL {
            match f.spec().kind {
                Kind::List => f
                    .apply_list(&mut u, f.list(&t).map(|l| l.to_vec()))
                    .unwrap(),
                _ if f.get(&t).is_nan() => f.apply_list(&mut u, None).unwrap(),
                _ => f.apply(&mut u, f.get(&t)).unwrap(),
            }
        }
        assert_eq!(u, t);
        assert!((Field::SprocketAngleDeg.get(&t) - 45.0).abs() < 1e-12);
        assert!((t.sprocket_angle - 45f64.to_radians()).abs() < 1e-15);
    }

    #[test]
    fn each_required_parameter_left_out_is_named() {
        let t = paper_vehicle("I").unwrap();
        for &f in Field::ALL {
            if f.spec().default != Default::Required {
                continue;
            }
            let mut u = t.clone();
            let blank = TrackSystem::defaults();
            f.apply(&mut u, f.get(&blank)).unwrap_or(());
            if f.is_count() {
                // the default of a count (0) is out of range only for the road wheels
                continue;
            }
            match u.validate() {
                Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, f.name()),
                other => panic!("{}: {other:?}", f.name()),
            }
        }
    }

    #[test]
    fn the_periodic_model_refuses_a_layout_it_cannot_represent() {
        let t = paper_vehicle("I").unwrap();
        let terrain = Terrain { k: 2000.0, n: 0.9 };
        let checked = PeriodicTrack::new(t.clone()).unwrap();
        let a = crate::solve::solve_periodic(&checked, terrain, Geometry::Exact).unwrap();
        let b = crate::solve::solve(&t, terrain, Geometry::Exact).unwrap();
        assert_eq!(a.unknowns, b.unknowns);
        let off = TrackSystem {
            cg_offset: 0.2,
            ..t.clone()
        };
        for e in [
            PeriodicTrack::new(off.clone()).unwrap_err(),
            crate::solve::solve(&off, terrain, Geometry::Exact).unwrap_err(),
        ] {
            match e {
                Error::InvalidParameter { name, valid, .. } => {
                    assert_eq!(name, "cg_offset");
                    assert!(valid.contains("general model"), "{valid}");
                }
                other => panic!("{other:?}"),
            }
        }
        // explicit equal stations and equal springs are the periodic vehicle
        let explicit = TrackSystem {
            wheel_positions: Some((0..7).map(|i| 0.75 * i as f64).collect()),
            wheel_stiffness: Some(vec![1500.0 / 7.0; 7]),
            ..t
        };
        assert!(PeriodicTrack::new(explicit).is_ok());
    }

    #[test]
    fn lists_and_counts_refuse_what_they_cannot_hold() {
        let mut t = paper_vehicle("I").unwrap();
        assert!(Field::UpperSpans.apply(&mut t, 1.0).is_err());
        assert!(Field::Weight.apply_list(&mut t, Some(vec![1.0])).is_err());
        assert!(Field::RoadWheels.apply(&mut t, 2.5).is_err());
        assert!(Field::Rollers.apply(&mut t, -1.0).is_err());
        assert!(Field::TrackPitch.apply_list(&mut t, None).is_ok());
        assert_eq!(t.track_pitch, None);
    }
}
