//! The periodic model's side of the Newton driver ([`crate::newton`]): its evaluations
//! with the analytic Jacobian at the accuracy each step needs, and the value-only last
//! steps to round-off.

use super::{Problem, State};
use crate::error::Error;
use crate::linalg::solve3;
use crate::newton::{self, FailureReason, Purpose, System};
use crate::numerics::step_scale;
use crate::section::Accuracy;
use nalgebra::{Matrix3, Vector3};

impl Problem<'_> {
    /// Newton's iteration from y0 with the analytic Jacobian and a backtracking line search
    /// on the sum of squared scaled residuals. Once the residual is below
    /// [`TOLERANCE`](newton::TOLERANCE) one last step is taken by a value-only evaluation
    /// (kept if it is better), so that the root is reached to round-off and different
    /// starts give the same digits; the iteration stops at once at round-off
    /// ([`Problem::polished`]).
    ///
    /// Every state it returns is an evaluation at the returned unknowns, with that
    /// evaluation's residuals, at full accuracy; a run that ends without reaching the
    /// tolerance (line search failed, stagnation, iteration limit) returns its last
    /// iterate only if that is within [`ACCEPT`](newton::ACCEPT), and fails otherwise.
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
        let run = PeriodicRun {
            p: self,
            near,
            first,
        };
        newton::solve(&run, y0, max_iter, &mut None)
    }
}

/// One periodic Newton run: the problem, the state the first evaluation's geometry starts
/// from, and the first evaluation's accuracy.
struct PeriodicRun<'r, 'a> {
    p: &'r Problem<'a>,
    near: Option<&'r State>,
    first: Accuracy,
}

impl System for PeriodicRun<'_, '_> {
    type Y = Vector3<f64>;
    type State = State;
    type Lin = Matrix3<f64>;

    fn start(&self, y: &Vector3<f64>) -> Result<(State, Option<Matrix3<f64>>), String> {
        self.p
            .evaluate_with_jacobian_acc(y, self.near, self.first)
            .map(|(s, j)| (s, Some(j)))
            .map_err(|e| reason_of(&e))
    }

    #[inline(always)]
    fn evaluate(
        &self,
        y: &Vector3<f64>,
        near: &State,
        purpose: Purpose,
    ) -> Option<(State, Option<Matrix3<f64>>)> {
        match purpose {
            Purpose::Step { residual } => self
                .p
                .evaluate_with_jacobian_acc(y, Some(near), next_accuracy(residual))
                .ok()
                .map(|(s, j)| (s, Some(j))),
            Purpose::Value => self.p.evaluate(y, Some(near)).ok().map(|s| (s, None)),
        }
    }

    #[inline]
    fn residual(&self, st: &State) -> f64 {
        st.residual()
    }

    fn patience(&self) -> Option<(usize, f64)> {
        Some(newton::PATIENCE)
    }

    #[inline]
    fn merit(&self, st: &State) -> f64 {
        st.f.iter().map(|v| v * v).sum::<f64>()
    }

    fn linearize(&self, y: &Vector3<f64>, st: &State) -> Result<Matrix3<f64>, FailureReason> {
        self.p
            .evaluate_with_jacobian_acc(y, Some(st), st.accuracy)
            .map(|(_, j)| j)
            .map_err(|e| FailureReason::StartNotAdmissible(reason_of(&e)))
    }

    #[inline]
    fn direction(&self, lin: &Matrix3<f64>, st: &State) -> Option<Vector3<f64>> {
        solve3(lin, &Vector3::new(st.f[0], st.f[1], st.f[2])).map(|d| -d)
    }

    #[inline]
    fn step_scale(&self, dy: &Vector3<f64>) -> f64 {
        step_scale(dy.iter(), &[1.0, 3.0, 2.0])
    }

    fn finish(&self, y: &Vector3<f64>, st: &mut State) -> bool {
        // judged at full accuracy only
        if st.accuracy.is_full() {
            return true;
        }
        match self.p.evaluate(y, Some(st)) {
            Ok(s) => {
                *st = s;
                true
            }
            Err(_) => false,
        }
    }

    #[inline]
    fn polished(&self, st: &State) -> bool {
        self.p.polished(st)
    }

    fn refine(
        &self,
        y: &Vector3<f64>,
        st: &State,
    ) -> Option<Result<(State, Option<Matrix3<f64>>), String>> {
        // (a polished state is returned: at full accuracy only)
        let vague = st.residual() < 10.0 * st.accuracy.tolerance() || self.p.polished(st);
        (!st.accuracy.is_full() && vague).then(|| {
            self.p
                .evaluate_with_jacobian_acc(y, Some(st), next_accuracy(st.residual()))
                .map(|(s, j)| (s, Some(j)))
                .map_err(|e| reason_of(&e))
        })
    }

    fn value_steps(&self) -> bool {
        true
    }

    fn settled(&self, st: &State) -> bool {
        st.accuracy.is_full()
    }

    #[inline]
    fn accept_short(&self, lam: f64, _residual: f64, m: f64, m0: f64) -> bool {
        lam < 1e-3 && m < m0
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

/// The short reason of a core error (without the "did not converge" preamble).
pub(super) fn reason_of(e: &Error) -> String {
    match e {
        Error::NoConvergence { reason, .. } => reason.clone(),
        Error::OutsideModel { detail, .. } => detail.clone(),
        other => other.to_string(),
    }
}

/// A converged periodic Newton run: the unknowns, the state evaluated there (at full
/// accuracy) and the iterations. (The Jacobian is not carried: the last step to round-off
/// is taken by a value-only evaluation, so the last Jacobian is of the point before; what
/// needs the one at the solution, the sensitivities, evaluates it there.)
pub type Converged = newton::Converged<Vector3<f64>, State>;

/// How a periodic Newton run failed.
pub type NewtonFailure = newton::Failure<Vector3<f64>, State>;

/// A periodic Newton run's outcome.
pub type NewtonResult = newton::Outcome<Vector3<f64>, State>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::newton::{ACCEPT, TOLERANCE};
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
