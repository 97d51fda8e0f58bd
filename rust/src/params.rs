//! Inputs of the model (docs/model.md §1): the track system, the terrain and the geometry choice.
//! SI units with kN; angles in radians inside the core.

use crate::error::{Error, Result};

/// One track system (both tracks of the vehicle are identical), docs/model.md §1 and Table 1.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackSystem {
    /// W, vehicle weight, kN.
    pub weight: f64,
    /// b, track width, m.
    pub track_width: f64,
    /// L, distance between the centres of the front and rear road wheels, m.
    pub road_wheel_span: f64,
    /// r, road wheel radius, m.
    pub road_wheel_radius: f64,
    /// N, road wheels per track (≥ 2).
    pub road_wheels: u32,
    /// α0, track angle on the sprocket side on hard ground, rad.
    pub sprocket_angle: f64,
    /// β0, track angle on the tensioning-wheel side on hard ground, rad.
    pub idler_angle: f64,
    /// a0, vertical distance from the road-wheel centre up to the tensioning-wheel centre, m.
    pub idler_height: f64,
    /// r_s, sprocket radius, m.
    pub sprocket_radius: f64,
    /// r_t, tensioning-wheel radius, m.
    pub idler_radius: f64,
    /// k_s, combined suspension stiffness of one track, kN/m (`f64::INFINITY` = rigid).
    pub suspension_stiffness: f64,
    /// k_t, track-tensioner stiffness, kN/m (`f64::INFINITY` = fixed tensioning wheel).
    pub tensioner_stiffness: f64,
    /// ρ, track weight per unit track length, kN/m (0 = straight upper run).
    pub track_weight: f64,
    /// m, number of supporting rollers.
    pub rollers: u32,
    /// T0, initial track tension per unit width on hard ground, kN/m.
    pub initial_tension: f64,
    /// λ_1..λ_{m+1}, horizontal spacings of the upper-run supports, sprocket → idler, m.
    /// `None`: m+1 equal spans over the sprocket–idler distance (docs/model.md §4).
    pub upper_spans: Option<Vec<f64>>,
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

fn positive_finite(name: &str, v: f64, unit: &str) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            name,
            v,
            &format!("a finite number > 0 {unit}"),
        ))
    }
}

fn positive_or_inf(name: &str, v: f64, unit: &str) -> Result<()> {
    if v > 0.0 && !v.is_nan() {
        Ok(())
    } else {
        Err(Error::invalid(
            name,
            v,
            &format!("> 0 {unit} (inf for an infinitely stiff element)"),
        ))
    }
}

fn angle(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 && v < std::f64::consts::FRAC_PI_2 {
        Ok(())
    } else {
        Err(Error::invalid(
            name,
            v.to_degrees(),
            "an angle strictly between 0 and 90 degrees",
        ))
    }
}

impl TrackSystem {
    /// Check every field against its valid range; the error names the field.
    pub fn validate(&self) -> Result<()> {
        positive_finite("weight", self.weight, "kN")?;
        positive_finite("track_width", self.track_width, "m")?;
        positive_finite("road_wheel_span", self.road_wheel_span, "m")?;
        positive_finite("road_wheel_radius", self.road_wheel_radius, "m")?;
        if !(2..=MAX_COUNT).contains(&self.road_wheels) {
            return Err(Error::invalid(
                "road_wheels",
                self.road_wheels,
                &format!("an integer in [2, {MAX_COUNT}]"),
            ));
        }
        if self.rollers > MAX_COUNT {
            return Err(Error::invalid(
                "rollers",
                self.rollers,
                &format!("an integer in [0, {MAX_COUNT}]"),
            ));
        }
        angle("sprocket_angle_deg", self.sprocket_angle)?;
        angle("idler_angle_deg", self.idler_angle)?;
        positive_finite("idler_height", self.idler_height, "m")?;
        positive_finite("sprocket_radius", self.sprocket_radius, "m")?;
        positive_finite("idler_radius", self.idler_radius, "m")?;
        positive_or_inf("suspension_stiffness", self.suspension_stiffness, "kN/m")?;
        positive_or_inf("tensioner_stiffness", self.tensioner_stiffness, "kN/m")?;
        if !(self.track_weight.is_finite() && self.track_weight >= 0.0) {
            return Err(Error::invalid(
                "track_weight",
                self.track_weight,
                "a finite number >= 0 kN/m",
            ));
        }
        positive_finite("initial_tension", self.initial_tension, "kN/m")?;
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
            for (i, &s) in spans.iter().enumerate() {
                positive_finite(&format!("upper_spans[{i}]"), s, "m")?;
            }
        }
        // hard-ground horizontal distances road wheel -> idler / sprocket must be positive
        let c0 = crate::suspension::idler_distance(self, self.idler_height, self.idler_angle);
        if c0.is_nan() || c0 <= 0.0 {
            return Err(Error::invalid(
                "idler_height",
                self.idler_height,
                &format!("such that the idler lies ahead of the end road wheel: c(a0, beta0) = {c0} m must be > 0"),
            ));
        }
        let d0 = self.idler_height + self.idler_radius - self.sprocket_radius;
        let e0 = crate::suspension::sprocket_distance(self, d0, self.sprocket_angle);
        if e0.is_nan() || e0 <= 0.0 {
            return Err(Error::invalid(
                "sprocket_radius",
                self.sprocket_radius,
                &format!("such that the sprocket lies beyond the end road wheel: e(d0, alpha0) = {e0} m must be > 0"),
            ));
        }
        // the track must rise from the end road wheel to the sprocket and to the idler:
        // on the other root of eqs 27, 28 it would run backwards between them
        let r = self.road_wheel_radius;
        let ends = [
            (
                "sprocket",
                "sprocket_angle_deg",
                self.sprocket_angle,
                d0,
                self.sprocket_radius,
                "d0 + (r - r_s) cos(alpha0)",
            ),
            (
                "idler",
                "idler_angle_deg",
                self.idler_angle,
                self.idler_height,
                self.idler_radius,
                "a0 + (r - r_t) cos(beta0)",
            ),
        ];
        for (wheel, name, angle, height, radius, formula) in ends {
            let rise = crate::suspension::track_rise(height, r - radius, angle.cos());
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
        Ok(())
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

impl Terrain {
    /// Check k and n.
    pub fn validate(&self) -> Result<()> {
        positive_finite("k", self.k, "kN/m^(n+2)")?;
        if !(self.n.is_finite() && self.n > 0.0 && self.n <= 10.0) {
            return Err(Error::invalid("n", self.n, "a number in (0, 10]"));
        }
        Ok(())
    }
}
