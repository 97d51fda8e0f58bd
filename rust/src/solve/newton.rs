//! Newton's iteration with a backtracking line search, and its named outcome: a converged
//! run or a failure with a [`FailureReason`].

use super::{Problem, State, ACCEPT, TOLERANCE};
use crate::error::Error;
use crate::linalg::solve3;
use crate::numerics::{backtrack, step_scale};
use crate::section::Accuracy;
use nalgebra::Vector3;

impl Problem<'_> {
    /// Newton's iteration from y0 with the analytic Jacobian and a backtracking line search
    /// on the sum of squared scaled residuals. Once the residual is below [`TOLERANCE`] one
    /// last step is taken by a value-only evaluation (kept if it is better), so that the
    /// root is reached to round-off and different starts give the same digits; the
    /// iteration stops at once at round-off ([`Problem::polished`]).
    ///
    /// Every state it returns is an evaluation at the returned unknowns, with that
    /// evaluation's residuals, at full accuracy; a run that ends without reaching
    /// [`TOLERANCE`] (line search failed, stagnation, iteration limit) returns its last
    /// iterate only if that is within [`ACCEPT`], and fails otherwise.
    pub fn newton(&self, y0: Vector3<f64>, max_iter: usize) -> NewtonResult {
        self.newton_from(y0, max_iter, Accuracy::FULL)
    }

    /// [`Problem::newton`] whose first evaluation is at accuracy `first` (a rough start: a
    /// local model's prediction, a generic start). After it, each iterate is evaluated as
    /// accurately as the step from it needs: the residual r of an iterate predicts about r²
    /// at the next (quadratic convergence), and the step from there needs the residuals to
    /// a few hundredths of its own error, so the next evaluation asks for 1e-3 r⁴ (round-off
    /// from r ≈ 3e-4 on; no finer than the coarse rules while two more steps are needed in
    /// any case, see [`next_accuracy`]). A coarse state whose residual is within ten times its
    /// accuracy says too little and is evaluated again, as accurately as that residual
    /// needs; so is a coarse state that is already polished: a coarse state is never
    /// returned.
    pub fn newton_from(&self, y0: Vector3<f64>, max_iter: usize, first: Accuracy) -> NewtonResult {
        self.newton_near(y0, max_iter, first, None)
    }

    /// [`Problem::newton_from`] whose first evaluation solves the suspension geometry from
    /// `near`'s (a nearby solution's: the previous point of a sweep) instead of from the
    /// hard-ground state (on random designs the geometry takes 1.35 Newton steps an
    /// evaluation on average instead of 1.48).
    pub fn newton_near(
        &self,
        y0: Vector3<f64>,
        max_iter: usize,
        first: Accuracy,
        near: Option<&State>,
    ) -> NewtonResult {
        let mut y = y0;
        let (mut st, mut jac) = match self.evaluate_with_jacobian_acc(&y, near, first) {
            Ok(s) => s,
            Err(e) => {
                return Err(NewtonFailure {
                    iterations: 0,
                    residual: f64::INFINITY,
                    reason: FailureReason::StartNotAdmissible(reason_of(&e)),
                })
            }
        };
        let merit = |s: &State| s.f.iter().map(|v| v * v).sum::<f64>();
        let mut it = 0;
        let reason = loop {
            // (a polished state is returned: at full accuracy only)
            let vague = st.residual() < 10.0 * st.accuracy.tolerance() || self.polished(&st);
            if !st.accuracy.is_full() && vague {
                match self.evaluate_with_jacobian_acc(&y, Some(&st), next_accuracy(st.residual())) {
                    Ok((s, j)) => (st, jac) = (s, j),
                    Err(e) => break FailureReason::StartNotAdmissible(reason_of(&e)),
                }
                continue;
            }
            if self.polished(&st) {
                return Ok(Converged::new(y, st, it));
            }
            if it == max_iter {
                break FailureReason::IterationLimit;
            }
            let worst = st.residual();
            let fv = Vector3::new(st.f[0], st.f[1], st.f[2]);
            let Some(mut dy) = solve3(&jac, &fv).map(|d| -d) else {
                break FailureReason::SingularJacobian;
            };
            it += 1;
            if worst < TOLERANCE {
                // the last step to round-off: its value alone decides
                if let Ok(next) = self.evaluate(&(y + dy), Some(&st)) {
                    if next.residual() < worst {
                        return Ok(Converged::new(y + dy, next, it));
                    }
                }
                return Ok(Converged::new(y, st, it));
            }
            if worst < LAST_STEP && st.accuracy.is_full() {
                // a full step from here is expected at round-off (~r²/2 < 1e-14): tried by
                // its value alone, kept if polished; otherwise the step is taken as usual
                // (the one case where an evaluation is spent twice)
                if let Ok(next) = self.evaluate(&(y + dy), Some(&st)) {
                    if self.polished(&next) {
                        return Ok(Converged::new(y + dy, next, it));
                    }
                }
            }
            dy *= step_scale(dy.iter(), &[1.0, 3.0, 2.0]);
            let m0 = merit(&st);
            let acc = next_accuracy(worst);
            let accepted = backtrack(
                1.0,
                m0,
                |lam| {
                    let yt = y + dy * lam;
                    let trial = self.evaluate_with_jacobian_acc(&yt, Some(&st), acc).ok()?;
                    let m = merit(&trial.0);
                    Some(((yt, trial), m))
                },
                |lam, m| lam < 1e-3 && m < m0,
                |_| false,
            );
            let Some((_, (yt, (s, j)))) = accepted else {
                break FailureReason::LineSearchFailed;
            };
            let tiny = (yt - y).amax() < 1e-15;
            y = yt;
            st = s;
            jac = j;
            if tiny && !self.polished(&st) && st.residual() >= TOLERANCE {
                break FailureReason::Stagnated;
            }
        };
        // judged at full accuracy only
        if !st.accuracy.is_full() {
            match self.evaluate(&y, Some(&st)) {
                Ok(s) => st = s,
                Err(_) => {
                    return Err(NewtonFailure {
                        iterations: it,
                        residual: f64::INFINITY,
                        reason,
                    })
                }
            }
        }
        let worst = st.residual();
        if worst <= ACCEPT {
            return Ok(Converged::new(y, st, it));
        }
        Err(NewtonFailure {
            iterations: it,
            residual: worst,
            reason,
        })
    }
}

/// The accuracy the next iterate needs after one with relative residual r: 1e-3 r⁴ (see
/// [`Problem::newton_from`]), clamped to [`Accuracy::relative`]'s range; but no finer
/// than [`Accuracy::COARSE_RULES`] while r > [`TWO_STEPS_LEFT`]: the next iterate (~r²/2)
/// and the one after (~r⁴/8 > 2e-12) are then both above round-off, so the step from the
/// next iterate need only land within one step of round-off, which an error of 1e-7
/// leaves it (~1e-7 → ~1e-14), and the coarse quadrature rules serve it: fewer
/// instructions for the same iterations.
fn next_accuracy(r: f64) -> Accuracy {
    let r2 = r * r;
    let tol = 1e-3 * r2 * r2;
    Accuracy::relative(if r > TWO_STEPS_LEFT {
        tol.max(Accuracy::COARSE_RULES)
    } else {
        tol
    })
}

/// The residual above which two more Newton steps are needed in any case (see
/// [`next_accuracy`]).
const TWO_STEPS_LEFT: f64 = 2e-3;

/// The residual below which a full Newton step is expected to reach round-off (~r²/2 <
/// 1e-14 < [`POLISHED`](super::POLISHED)): the step is tried by a value-only evaluation.
const LAST_STEP: f64 = 1e-7;

/// The short reason of a core error (without the "did not converge" preamble).
pub(super) fn reason_of(e: &Error) -> String {
    match e {
        Error::NoConvergence { reason, .. } => reason.clone(),
        Error::OutsideModel { detail, .. } => detail.clone(),
        other => other.to_string(),
    }
}
/// A converged Newton run: the unknowns, the state evaluated there (at full accuracy) and
/// the iterations. (The Jacobian is not carried: the last step to round-off is taken by a
/// value-only evaluation, so the last Jacobian is of the point before; what needs the one
/// at the solution, the sensitivities, evaluates it there.)
#[derive(Debug, Clone)]
pub struct Converged {
    pub y: Vector3<f64>,
    pub state: State,
    pub iterations: usize,
}

impl Converged {
    fn new(y: Vector3<f64>, state: State, iterations: usize) -> Self {
        Converged {
            y,
            state,
            iterations,
        }
    }
}

/// Why a Newton run stopped short of a solution.
#[derive(Debug, Clone, PartialEq)]
pub enum FailureReason {
    /// The start could not be evaluated (outside the domain, the geometry failing there).
    StartNotAdmissible(String),
    /// The Jacobian could not be factored.
    SingularJacobian,
    /// No step along the Newton direction reduced the residuals.
    LineSearchFailed,
    /// The steps became vanishingly small above the tolerance.
    Stagnated,
    /// The iteration budget ran out.
    IterationLimit,
}

impl std::fmt::Display for FailureReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FailureReason::StartNotAdmissible(why) => {
                write!(f, "start point not admissible ({why})")
            }
            FailureReason::SingularJacobian => f.write_str("singular Jacobian"),
            FailureReason::LineSearchFailed => f.write_str("line search failed"),
            FailureReason::Stagnated => f.write_str("stagnated"),
            FailureReason::IterationLimit => f.write_str("iteration limit"),
        }
    }
}

/// How a Newton run failed.
#[derive(Debug, Clone)]
pub struct NewtonFailure {
    /// Iterations spent.
    pub iterations: usize,
    /// Largest relative residual at the last iterate.
    pub residual: f64,
    /// What went wrong.
    pub reason: FailureReason,
}

/// Newton's outcome.
pub type NewtonResult = std::result::Result<Converged, NewtonFailure>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Geometry, Terrain};
    use crate::presets::paper_vehicle;

    /// Newton's outcomes are named: a start outside the domain, a budget of no iterations
    /// from a start that is not a solution; a converged run's state is a fresh evaluation.
    #[test]
    fn newton_names_its_outcome() {
        let t = paper_vehicle("I").unwrap();
        let p = Problem::new(&t, Terrain { k: 2000.0, n: 0.8 }, Geometry::Exact).unwrap();
        let bad = p.newton(Vector3::new(f64::NAN, 0.0, 0.0), 10).unwrap_err();
        assert!(
            matches!(bad.reason, FailureReason::StartNotAdmissible(_)),
            "{bad:?}"
        );
        assert!(bad
            .to_owned()
            .reason
            .to_string()
            .starts_with("start point not admissible"));
        let y0 = p.starting_points()[0];
        let none = p.newton(y0, 0).unwrap_err();
        assert_eq!(none.reason, FailureReason::IterationLimit);
        assert!(none.residual > ACCEPT);
        let ok = p.newton(y0, 60).unwrap();
        let fresh = p.evaluate(&ok.y, None).unwrap();
        assert!(ok.state.residual() < TOLERANCE && fresh.residual() < TOLERANCE);
        assert!((ok.state.s / fresh.s - 1.0).abs() < 1e-13);
    }

    /// A run whose first iterates are evaluated coarsely returns a full-accuracy state (a
    /// fresh evaluation agrees), at the root the full-accuracy run finds; the coarse
    /// evaluations really are coarse (the test can fail).
    #[test]
    fn coarse_first_iterates_are_never_returned() {
        let t = paper_vehicle("I").unwrap();
        let rough = Accuracy::relative(Accuracy::COARSEST);
        for &(k, n) in &[(2000.0, 0.8), (600.0, 1.3), (8000.0, 0.4), (2000.0, 1.0)] {
            let p = Problem::new(&t, Terrain { k, n }, Geometry::Exact).unwrap();
            let y0 = p.starting_points()[0];
            let coarse = p.newton_from(y0, 60, rough).unwrap();
            let full = p.newton(y0, 60).unwrap();
            assert_eq!(coarse.state.accuracy, Accuracy::FULL);
            let fresh = p.evaluate(&coarse.y, None).unwrap();
            assert!(
                fresh.residual() < TOLERANCE,
                "{k} {n}: {}",
                fresh.residual()
            );
            // the returned state is an evaluation: quantities computed through it (the
            // integrals, the geometry) agree with a fresh one to round-off
            for (a, b) in [
                (fresh.h, coarse.state.h),
                (fresh.length_gain, coarse.state.length_gain),
                (fresh.length_take_up, coarse.state.length_take_up),
                (fresh.r2, coarse.state.r2),
            ] {
                assert!((a / b - 1.0).abs() < 1e-13, "{k} {n}: {a} vs {b}");
            }
            assert!((coarse.state.s / full.state.s - 1.0).abs() < 1e-13);
            assert!((coarse.state.t0s / full.state.t0s - 1.0).abs() < 1e-12);
            let (st, _) = p.evaluate_with_jacobian_acc(&y0, None, rough).unwrap();
            let exact = p.evaluate(&y0, None).unwrap();
            assert!(!st.accuracy.is_full());
            if n != 1.0 {
                assert_ne!(st.f, exact.f, "{k} {n}");
            }
            for i in 0..3 {
                assert!((st.f[i] - exact.f[i]).abs() < 1e-5 * (1.0 + exact.f[i].abs()));
            }
        }
    }
}
