//! Typed errors of the core. The Python binding maps them onto
//! `trackpressure.InvalidParameterError` (a `ValueError`), `trackpressure.ConvergenceError`
//! and its subclass `trackpressure.OutsideModelError`; nothing in the core panics on user
//! input.

use thiserror::Error;

/// Everything that can go wrong in a solve.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// A parameter is outside its valid range; raised before any work is done.
    #[error("{name} = {value} is invalid: must be {valid}")]
    InvalidParameter {
        /// Parameter name as in the public API (e.g. `track_width`).
        name: String,
        /// The offending value, formatted.
        value: String,
        /// The valid range, in words.
        valid: String,
    },
    /// The nonlinear solve did not reach the tolerance.
    #[error(
        "solver did not converge after {iterations} iterations (residual {residual:.3e}): {reason}"
    )]
    NoConvergence {
        /// Newton iterations spent (all attempts).
        iterations: usize,
        /// Largest relative residual of eqs (18), (38), (45) at the best iterate.
        residual: f64,
        /// What went wrong.
        reason: String,
    },
    /// The design leaves what the model represents on the way to its solution (a wheel
    /// deeper than its radius, the hull on the terrain): a statement about the design, not a
    /// numerical failure.
    #[error(
        "the design leaves the model ({}) after {iterations} iterations (residual {residual:.3e}): {detail}",
        reason.name()
    )]
    OutsideModel {
        /// Newton iterations spent (all attempts).
        iterations: usize,
        /// Largest relative residual at the best iterate.
        residual: f64,
        /// Which limit of the model is reached.
        reason: OutsideReason,
        /// The road wheel concerned, counted from 1 at the sprocket end, where there is one.
        wheel: Option<usize>,
        /// The diagnosis in words.
        detail: String,
    },
}

/// Which limit of the model a design reaches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutsideReason {
    /// A road wheel sinks deeper than its radius: the hull meets the terrain.
    HullMeetsTerrain,
    /// The hull's belly is pressed into the terrain, which the periodic model does not
    /// include (the general model does).
    BellyOnTerrain,
    /// A road wheel would need a negative spring force (the track pulling it down): it
    /// would leave the track, which the general model does not include.
    WheelLeavesTrack,
    /// The hull pitches so far that the track's run from an end road wheel to the sprocket
    /// or the tensioning wheel would turn downward (the end wheel's tangent run level):
    /// that wheel would press the track into the terrain, which the model does not include.
    EndRunTurnsDown,
    /// An end road wheel's spring is compressed so far that the wheel's centre reaches the
    /// height of the sprocket's or the tensioning wheel's above it: the track would no
    /// longer run up from it, which the ends' geometry does not include.
    EndWheelOvercompressed,
    /// The hull pitches past the slope the model evaluates (tan 0.5, 26.6°), far past where
    /// its vertical reactions and small track slopes hold.
    HullPitchTooSteep,
}

impl OutsideReason {
    /// Every reason, in the order of their codes.
    pub const ALL: [OutsideReason; 6] = [
        OutsideReason::HullMeetsTerrain,
        OutsideReason::BellyOnTerrain,
        OutsideReason::WheelLeavesTrack,
        OutsideReason::EndRunTurnsDown,
        OutsideReason::EndWheelOvercompressed,
        OutsideReason::HullPitchTooSteep,
    ];

    /// The reason's public name (`OutsideModelError.reason` in Python).
    pub fn name(self) -> &'static str {
        match self {
            OutsideReason::HullMeetsTerrain => "hull_meets_terrain",
            OutsideReason::BellyOnTerrain => "belly_on_terrain",
            OutsideReason::WheelLeavesTrack => "wheel_leaves_track",
            OutsideReason::EndRunTurnsDown => "end_run_turns_down",
            OutsideReason::EndWheelOvercompressed => "end_wheel_overcompressed",
            OutsideReason::HullPitchTooSteep => "hull_pitch_too_steep",
        }
    }
}

impl Error {
    /// The error for parameter `name` at `value`, valid: `valid` (in words).
    pub fn invalid(name: &str, value: impl std::fmt::Display, valid: &str) -> Self {
        Error::InvalidParameter {
            name: name.to_string(),
            value: value.to_string(),
            valid: valid.to_string(),
        }
    }

    /// Iterations and best residual of a failed solve (None for an invalid input).
    pub fn progress(&self) -> Option<(usize, f64)> {
        match self {
            Error::InvalidParameter { .. } => None,
            Error::NoConvergence {
                iterations,
                residual,
                ..
            }
            | Error::OutsideModel {
                iterations,
                residual,
                ..
            } => Some((*iterations, *residual)),
        }
    }
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;
