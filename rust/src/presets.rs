//! The five track systems of the paper's Table 1 (docs/model.md §8), with the track pitch of
//! Table 2 for Rowland's formula.

use crate::params::{Field, TrackSystem};

/// Names of the paper's track systems.
pub const PAPER_VEHICLES: [&str; 5] = ["I", "II", "III", "IV", "V"];

/// The columns of [`TABLE1`]: parameters at the edge (angles in degrees as printed). The
/// parameters not listed keep their defaults.
const COLUMNS: [Field; 16] = [
    Field::Weight,
    Field::TrackWidth,
    Field::RoadWheelSpan,
    Field::RoadWheelRadius,
    Field::RoadWheels,
    Field::SprocketAngleDeg,
    Field::IdlerAngleDeg,
    Field::IdlerHeight,
    Field::SprocketRadius,
    Field::IdlerRadius,
    Field::SuspensionStiffness,
    Field::TensionerStiffness,
    Field::TrackWeight,
    Field::Rollers,
    Field::InitialTension,
    Field::TrackPitch,
];

const INF: f64 = f64::INFINITY;

/// Table 1, one row a vehicle in [`COLUMNS`] order (β0 of II is printed "28.Y'" in the
/// source and taken as 28.5°, docs/model.md §8), with the track pitch of Table 2.
#[rustfmt::skip]
const TABLE1: [(&str, [f64; 16]); 5] = [
    //      W      b     L     r     N  α0    β0    a0     r_s    r_t    k_s     k_t     ρ     m    T0    t_p
    ("I",   [514.0, 0.65, 4.50, 0.35,  7.0, 45.0, 35.0, 0.525, 0.28,  0.30,  1500.0, 1000.0, 1.2,  4.0, 44.0, 0.19]),
    ("II",  [370.0, 0.57, 4.38, 0.335, 5.0, 22.0, 28.5, 0.335, 0.335, 0.285, 1075.0, INF,    0.9,  5.0, 25.0, 0.16]),
    ("III", [370.0, 0.67, 2.65, 0.40,  4.0, 37.0, 45.0, 0.34,  0.24,  0.22,  1250.0, 1250.0, 1.1,  2.0, 35.5, 0.13]),
    ("IV",  [138.0, 0.50, 2.50, 0.28,  5.0, 33.0, 28.0, 0.22,  0.17,  0.11,  545.0,  INF,    0.55, 3.0, 12.8, 0.12]),
    ("V",   [78.0,  0.43, 2.50, 0.295, 5.0, 30.0, 32.0, 0.175, 0.175, 0.175, 215.0,  500.0,  0.3,  0.0, 21.0, 0.11]),
];

/// The given parameters of a paper vehicle at the edge (angles in degrees, as printed), or
/// None for an unknown name.
pub fn paper_values(name: &str) -> Option<impl Iterator<Item = (Field, f64)>> {
    let (_, row) = TABLE1.iter().find(|(n, _)| *n == name)?;
    Some(COLUMNS.iter().copied().zip(row.iter().copied()))
}

/// Track pitch (m) of the paper's vehicles, from Table 2.
pub fn paper_track_pitch(name: &str) -> Option<f64> {
    paper_vehicle(name)?.track_pitch
}

/// One of the paper's five track systems (Table 1), or None for an unknown name.
pub fn paper_vehicle(name: &str) -> Option<TrackSystem> {
    let mut t = TrackSystem::defaults();
    for (f, v) in paper_values(name)? {
        f.apply(&mut t, v).ok()?;
    }
    Some(t)
}
