//! The five track systems of the paper's Table 1 (docs/model.md §8), with the track pitch of
//! Table 2 for Rowland's formula.

use crate::params::TrackSystem;

/// Names of the paper's track systems.
pub const PAPER_VEHICLES: [&str; 5] = ["I", "II", "III", "IV", "V"];

/// One column of Table 1, angles in degrees as printed (β0 of II is printed "28.Y'" in the
/// source and taken as 28.5°, docs/model.md §8), plus the track pitch of Table 2.
#[derive(Debug, Clone, Copy)]
pub struct PaperRow {
    pub name: &'static str,
    pub weight: f64,
    pub track_width: f64,
    pub road_wheel_span: f64,
    pub road_wheel_radius: f64,
    pub road_wheels: u32,
    pub sprocket_angle_deg: f64,
    pub idler_angle_deg: f64,
    pub idler_height: f64,
    pub sprocket_radius: f64,
    pub idler_radius: f64,
    pub suspension_stiffness: f64,
    pub tensioner_stiffness: f64,
    pub track_weight: f64,
    pub rollers: u32,
    pub initial_tension: f64,
    pub track_pitch: f64,
}

const INF: f64 = f64::INFINITY;

#[rustfmt::skip]
const TABLE1: [PaperRow; 5] = [
    PaperRow { name: "I", weight: 514.0, track_width: 0.65, road_wheel_span: 4.50, road_wheel_radius: 0.35,
        road_wheels: 7, sprocket_angle_deg: 45.0, idler_angle_deg: 35.0, idler_height: 0.525,
        sprocket_radius: 0.28, idler_radius: 0.30, suspension_stiffness: 1500.0, tensioner_stiffness: 1000.0,
        track_weight: 1.2, rollers: 4, initial_tension: 44.0, track_pitch: 0.19 },
    PaperRow { name: "II", weight: 370.0, track_width: 0.57, road_wheel_span: 4.38, road_wheel_radius: 0.335,
        road_wheels: 5, sprocket_angle_deg: 22.0, idler_angle_deg: 28.5, idler_height: 0.335,
        sprocket_radius: 0.335, idler_radius: 0.285, suspension_stiffness: 1075.0, tensioner_stiffness: INF,
        track_weight: 0.9, rollers: 5, initial_tension: 25.0, track_pitch: 0.16 },
    PaperRow { name: "III", weight: 370.0, track_width: 0.67, road_wheel_span: 2.65, road_wheel_radius: 0.40,
        road_wheels: 4, sprocket_angle_deg: 37.0, idler_angle_deg: 45.0, idler_height: 0.34,
        sprocket_radius: 0.24, idler_radius: 0.22, suspension_stiffness: 1250.0, tensioner_stiffness: 1250.0,
        track_weight: 1.1, rollers: 2, initial_tension: 35.5, track_pitch: 0.13 },
    PaperRow { name: "IV", weight: 138.0, track_width: 0.50, road_wheel_span: 2.50, road_wheel_radius: 0.28,
        road_wheels: 5, sprocket_angle_deg: 33.0, idler_angle_deg: 28.0, idler_height: 0.22,
        sprocket_radius: 0.17, idler_radius: 0.11, suspension_stiffness: 545.0, tensioner_stiffness: INF,
        track_weight: 0.55, rollers: 3, initial_tension: 12.8, track_pitch: 0.12 },
    PaperRow { name: "V", weight: 78.0, track_width: 0.43, road_wheel_span: 2.50, road_wheel_radius: 0.295,
        road_wheels: 5, sprocket_angle_deg: 30.0, idler_angle_deg: 32.0, idler_height: 0.175,
        sprocket_radius: 0.175, idler_radius: 0.175, suspension_stiffness: 215.0, tensioner_stiffness: 500.0,
        track_weight: 0.3, rollers: 0, initial_tension: 21.0, track_pitch: 0.11 },
];

/// The Table 1 column of a paper vehicle, or None for an unknown name.
pub fn paper_row(name: &str) -> Option<PaperRow> {
    TABLE1.iter().copied().find(|r| r.name == name)
}

/// Track pitch (m) of the paper's vehicles, from Table 2.
pub fn paper_track_pitch(name: &str) -> Option<f64> {
    paper_row(name).map(|r| r.track_pitch)
}

/// One of the paper's five track systems (Table 1), or None for an unknown name.
pub fn paper_vehicle(name: &str) -> Option<TrackSystem> {
    let r = paper_row(name)?;
    Some(TrackSystem {
        weight: r.weight,
        track_width: r.track_width,
        road_wheel_span: r.road_wheel_span,
        road_wheel_radius: r.road_wheel_radius,
        road_wheels: r.road_wheels,
        sprocket_angle: r.sprocket_angle_deg.to_radians(),
        idler_angle: r.idler_angle_deg.to_radians(),
        idler_height: r.idler_height,
        sprocket_radius: r.sprocket_radius,
        idler_radius: r.idler_radius,
        suspension_stiffness: r.suspension_stiffness,
        tensioner_stiffness: r.tensioner_stiffness,
        track_weight: r.track_weight,
        rollers: r.rollers,
        initial_tension: r.initial_tension,
        upper_spans: None,
    })
}
