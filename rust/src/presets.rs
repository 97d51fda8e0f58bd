//! The five track systems of the paper's Table 1 (MODEL.md §8), with the track pitch of
//! Table 2 for Rowland's formula.

use crate::params::TrackSystem;

/// Names of the paper's track systems.
pub const PAPER_VEHICLES: [&str; 5] = ["I", "II", "III", "IV", "V"];

/// Track pitch (m) of the paper's vehicles, from Table 2.
pub fn paper_track_pitch(name: &str) -> Option<f64> {
    Some(match name {
        "I" => 0.19,
        "II" => 0.16,
        "III" => 0.13,
        "IV" => 0.12,
        "V" => 0.11,
        _ => return None,
    })
}

/// One of the paper's five track systems (Table 1), or None for an unknown name.
/// β0 of II is printed "28.Y'" in the source and taken as 28.5° (MODEL.md §8).
pub fn paper_vehicle(name: &str) -> Option<TrackSystem> {
    #[allow(clippy::type_complexity)]
    let row: (
        f64,
        f64,
        f64,
        f64,
        u32,
        f64,
        f64,
        f64,
        f64,
        f64,
        f64,
        f64,
        f64,
        u32,
        f64,
    ) = match name {
        "I" => (
            514.0, 0.65, 4.50, 0.35, 7, 45.0, 35.0, 0.525, 0.28, 0.30, 1500.0, 1000.0, 1.2, 4, 44.0,
        ),
        "II" => (
            370.0,
            0.57,
            4.38,
            0.335,
            5,
            22.0,
            28.5,
            0.335,
            0.335,
            0.285,
            1075.0,
            f64::INFINITY,
            0.9,
            5,
            25.0,
        ),
        "III" => (
            370.0, 0.67, 2.65, 0.40, 4, 37.0, 45.0, 0.34, 0.24, 0.22, 1250.0, 1250.0, 1.1, 2, 35.5,
        ),
        "IV" => (
            138.0,
            0.50,
            2.50,
            0.28,
            5,
            33.0,
            28.0,
            0.22,
            0.17,
            0.11,
            545.0,
            f64::INFINITY,
            0.55,
            3,
            12.8,
        ),
        "V" => (
            78.0, 0.43, 2.50, 0.295, 5, 30.0, 32.0, 0.175, 0.175, 0.175, 215.0, 500.0, 0.3, 0, 21.0,
        ),
        _ => return None,
    };
    let (w, b, l, r, nw, a0, b0, ah, rs, rt, ks, kt, rho, m, t0) = row;
    Some(TrackSystem {
        weight: w,
        track_width: b,
        road_wheel_span: l,
        road_wheel_radius: r,
        road_wheels: nw,
        sprocket_angle: a0.to_radians(),
        idler_angle: b0.to_radians(),
        idler_height: ah,
        sprocket_radius: rs,
        idler_radius: rt,
        suspension_stiffness: ks,
        tensioner_stiffness: kt,
        track_weight: rho,
        rollers: m,
        initial_tension: t0,
        upper_spans: None,
    })
}
