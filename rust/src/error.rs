//! Typed errors of the core. The Python binding maps them onto `ValueError` and
//! `trackpressure.ConvergenceError`; nothing in the core panics on user input.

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
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;
