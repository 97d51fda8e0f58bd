//! The Newton driver both models solve with: damped Newton steps with one backtracking line
//! search, from an analytic Jacobian (each trial evaluation brings its own) or from a
//! difference Jacobian kept along the run by Broyden's rank-one update while it converges
//! well, renewed when it does not.
//!
//! A model implements [`System`]: how it evaluates its residuals at a value of the
//! unknowns, how it linearizes them, how far one step may move each unknown, and the few
//! policies in which the two models differ (whether the last steps to round-off are taken
//! by value-only evaluations, whether a state evaluated coarsely must be evaluated again
//! before it is stepped from). Every state the driver returns has been passed through
//! [`System::finish`] and is within [`ACCEPT`]; a run that ends otherwise is a
//! [`Failure`] that names its [`FailureReason`] and carries its last iterate.

use nalgebra::{DVector, Vector3};

use crate::numerics::backtrack;

/// Relative residual at which Newton's iteration counts as converged (it then goes on
/// while the residual still shrinks, down to [`POLISHED`]).
pub const TOLERANCE: f64 = 1e-12;

/// Relative residual at which the polishing after [`TOLERANCE`] stops (round-off level).
pub const POLISHED: f64 = 1e-13;

/// The largest relative residual, evaluated afresh at the returned unknowns, of any
/// solution the solver returns: above it a solve is a failure whatever else happened.
pub const ACCEPT: f64 = 1e-9;

/// The residual below which a full Newton step is expected to reach round-off (~r²/2 <
/// 1e-14 < [`POLISHED`]): a model with value steps tries it by a value-only evaluation.
pub const LAST_STEP: f64 = 1e-7;

/// The residual below which a run is not ended for want of progress ([`System::patience`]).
pub const STALL_ABOVE: f64 = 1e-6;

/// The patience of both models' runs: ended where ten iterates in a row bring the smallest
/// residual down by less than 1 %. Measured over the five paper vehicles × the library
/// terrains × CG offsets ±0.3 L × spring stiffnesses 0.2–5 (1170 general solves): of the
/// iterations spent in runs that fail, 60 % came after such a stretch; of 1509 runs that
/// converge, one had one (its solve converged by another run).
pub const PATIENCE: (usize, f64) = (10, 0.99);

/// The longest patience a run keeps its smallest residuals for (less one).
const PATIENCE_RING: usize = 16;

/// The unknowns of a model: a vector the driver can step along and measure.
pub trait Unknowns: Clone {
    /// self + lam · d
    fn along(&self, d: &Self, lam: f64) -> Self;
    /// self · factor
    fn scaled(self, factor: f64) -> Self;
    /// The largest component's magnitude of self − other.
    fn distance(&self, other: &Self) -> f64;
    /// Whether every component is finite.
    fn finite(&self) -> bool;
}

impl Unknowns for Vector3<f64> {
    #[inline]
    fn along(&self, d: &Self, lam: f64) -> Self {
        self + d * lam
    }
    #[inline]
    fn scaled(self, factor: f64) -> Self {
        self * factor
    }
    #[inline]
    fn distance(&self, other: &Self) -> f64 {
        (self - other).amax()
    }
    #[inline]
    fn finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

impl Unknowns for DVector<f64> {
    fn along(&self, d: &Self, lam: f64) -> Self {
        let mut out = self.clone();
        out.axpy(lam, d, 1.0);
        out
    }
    fn scaled(self, factor: f64) -> Self {
        self * factor
    }
    fn distance(&self, other: &Self) -> f64 {
        self.as_slice()
            .iter()
            .zip(other.as_slice())
            .fold(0.0, |m, (a, b)| m.max((a - b).abs()))
    }
    fn finite(&self) -> bool {
        self.as_slice().iter().all(|v| v.is_finite())
    }
}

/// What an evaluation is for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Purpose {
    /// A trial of the line search from an iterate whose largest relative residual is the
    /// one given (a model may evaluate as accurately as the next step needs, and bring the
    /// Jacobian along).
    Step { residual: f64 },
    /// The value alone, at full accuracy (a last step to round-off).
    Value,
}

/// An evaluation and, where the model computes it with the values, its linearization.
pub type Evaluated<S> = (<S as System>::State, Option<<S as System>::Lin>);

/// A model's system of residuals, as the driver sees it.
pub trait System {
    /// The unknowns.
    type Y: Unknowns;
    /// One evaluation: the residuals and what they are made of.
    type State;
    /// What a Newton direction is solved with: a Jacobian or its inverse.
    type Lin;

    /// The evaluation at the start, with its Jacobian if the model computes it analytically;
    /// Err(why) where the start is not admissible.
    fn start(&self, y: &Self::Y) -> Result<Evaluated<Self>, String>;
    /// An evaluation at y near the current state `near`; None outside the domain.
    fn evaluate(
        &self,
        y: &Self::Y,
        near: &Self::State,
        purpose: Purpose,
    ) -> Option<Evaluated<Self>>;
    /// The largest relative residual of a state.
    fn residual(&self, st: &Self::State) -> f64;
    /// The line search's merit: the sum of squared residuals.
    fn merit(&self, st: &Self::State) -> f64;
    /// The linearization at the current iterate, where none is at hand (the first step from
    /// a start without an analytic Jacobian, or after a stale one was dropped).
    fn linearize(&self, y: &Self::Y, st: &Self::State) -> Result<Self::Lin, FailureReason>;
    /// The Newton direction −J⁻¹ f; None where the linearization is singular or the
    /// direction not finite.
    fn direction(&self, lin: &Self::Lin, st: &Self::State) -> Option<Self::Y>;
    /// The factor (at most 1) that keeps the step `dy` within the unknowns' caps.
    fn step_scale(&self, dy: &Self::Y) -> f64;
    /// Make `st` the state as returned to the caller (at full accuracy, with its own
    /// scales); false where that evaluation fails.
    fn finish(&self, y: &Self::Y, st: &mut Self::State) -> bool;

    /// Whether a state at relative residual ≤ [`POLISHED`] counts as polished; a model whose
    /// states may be evaluated coarsely refines them first ([`System::refine`]).
    fn polished(&self, st: &Self::State) -> bool {
        self.residual(st) < POLISHED
    }
    /// A state that says too little to step from (evaluated more coarsely than its residual
    /// needs), evaluated again: Some(Ok) the replacement, Some(Err) that evaluation failing;
    /// None (the default) where the state serves as it is.
    fn refine(&self, _y: &Self::Y, _st: &Self::State) -> Option<Result<Evaluated<Self>, String>> {
        None
    }
    /// Whether the run ends with value-only steps: below [`TOLERANCE`] one last step whose
    /// value alone decides (kept if better), and below [`LAST_STEP`] a full step tried by
    /// its value (kept if polished), so that different starts give the same digits.
    fn value_steps(&self) -> bool {
        false
    }
    /// Whether a state is evaluated accurately enough for a value-only step from it.
    fn settled(&self, _st: &Self::State) -> bool {
        true
    }
    /// How long a run may go without progress: Some((w, q)) ends it (stagnated) where the
    /// smallest residual of the last w iterates is not below q × the smallest before them
    /// (the current one above [`STALL_ABOVE`]); None (the default): never.
    fn patience(&self) -> Option<(usize, f64)> {
        None
    }
    /// The shortest fraction of a Newton step the line search tries before it gives up
    /// (the default: 2⁻³⁹, forty halvings).
    fn shortest_step(&self) -> f64 {
        0.0
    }
    /// Whether the line search takes a step of length `lam` (of the capped Newton step)
    /// that reduced the merit from `m0` to `m` without meeting Armijo's condition, from an
    /// iterate at relative residual `residual`.
    fn accept_short(&self, lam: f64, residual: f64, m: f64, m0: f64) -> bool;
    /// Broyden's update of the linearization after the step from (y0, st0) to (y1, st1);
    /// the default (a model with an analytic Jacobian) never needs it.
    fn secant_update(
        &self,
        _lin: &mut Self::Lin,
        _y0: &Self::Y,
        _y1: &Self::Y,
        _st0: &Self::State,
        _st1: &Self::State,
    ) {
    }
}

/// A converged run: the unknowns, the state evaluated there (as [`System::finish`] gives
/// it) and the iterations.
#[derive(Debug, Clone)]
pub struct Converged<Y, S> {
    pub y: Y,
    pub state: S,
    pub iterations: usize,
}

/// Why a Newton run stopped short of a solution.
#[derive(Debug, Clone, PartialEq)]
pub enum FailureReason {
    /// The start could not be evaluated (outside the domain, the geometry failing there).
    StartNotAdmissible(String),
    /// The difference Jacobian could not be formed (both sides of an unknown outside the
    /// domain).
    JacobianUnavailable,
    /// The Jacobian could not be factored.
    SingularJacobian,
    /// No step along the Newton direction reduced the residuals.
    LineSearchFailed,
    /// The steps became vanishingly small above the tolerance.
    Stagnated,
    /// The iteration budget ran out.
    IterationLimit,
    /// The general model's span regimes kept changing between runs.
    RegimesKeptChanging,
}

impl std::fmt::Display for FailureReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FailureReason::StartNotAdmissible(why) if why.is_empty() => {
                f.write_str("start point not admissible")
            }
            FailureReason::StartNotAdmissible(why) => {
                write!(f, "start point not admissible ({why})")
            }
            FailureReason::JacobianUnavailable => f.write_str("Jacobian not available"),
            FailureReason::SingularJacobian => f.write_str("singular Jacobian"),
            FailureReason::LineSearchFailed => f.write_str("line search failed"),
            FailureReason::Stagnated => f.write_str("stagnated"),
            FailureReason::IterationLimit => f.write_str("iteration limit"),
            FailureReason::RegimesKeptChanging => f.write_str("span regimes kept changing"),
        }
    }
}

/// How a Newton run failed.
#[derive(Debug, Clone)]
pub struct Failure<Y, S> {
    /// Iterations spent.
    pub iterations: usize,
    /// Largest relative residual at the last iterate (infinite where it has none).
    pub residual: f64,
    /// What went wrong.
    pub reason: FailureReason,
    /// The last iterate and its state (as [`System::finish`] gives it), where there is one.
    pub last: Option<Box<(Y, S)>>,
}

/// A Newton run's outcome.
pub type Outcome<Y, S> = std::result::Result<Converged<Y, S>, Failure<Y, S>>;

/// Newton's iteration on `sys` from `y0`, at most `max_iter` steps, with the linearization
/// `lin` to start from (a nearby point's, in a sweep: it counts as stale) and handing back
/// the last one.
///
/// Each step: the direction from the linearization at hand (renewed by
/// [`System::linearize`] where there is none), capped by [`System::step_scale`], then the
/// backtracking line search on the merit (Armijo, or [`System::accept_short`]); a stale
/// linearization is dropped rather than crawled with (the search gives up below a fifth of
/// the step, a singular or failed one is renewed once). After an accepted step the trial's
/// own Jacobian is taken where it brought one, otherwise Broyden's update — after a step
/// from a fresh linearization always, after one from an updated linearization while the merit
/// fell at least fourfold — else the linearization is dropped.
#[inline]
pub fn solve<S: System>(
    sys: &S,
    y0: S::Y,
    max_iter: usize,
    lin: &mut Option<S::Lin>,
) -> Outcome<S::Y, S::State> {
    let mut y = y0;
    let (mut st, first) = match sys.start(&y) {
        Ok(v) => v,
        Err(why) => {
            return Err(Failure {
                iterations: 0,
                residual: f64::INFINITY,
                reason: FailureReason::StartNotAdmissible(why),
                last: None,
            })
        }
    };
    // whether the linearization at hand is the current iterate's own
    let mut fresh = false;
    if let Some(l) = first {
        *lin = Some(l);
        fresh = true;
    }
    let mut it = 0;
    let patience = sys.patience();
    let shortest = sys.shortest_step();
    // the smallest residual up to each of the last iterates (where the run has a patience:
    // a ring, no allocation on the sweeps' path), and how many there were
    let mut best_of = [f64::INFINITY; PATIENCE_RING];
    let mut seen = 0;
    let reason = loop {
        if let Some(again) = sys.refine(&y, &st) {
            match again {
                Ok((s, l)) => {
                    st = s;
                    if let Some(l) = l {
                        *lin = Some(l);
                        fresh = true;
                    }
                    continue;
                }
                Err(why) => break FailureReason::StartNotAdmissible(why),
            }
        }
        if sys.polished(&st) {
            return conclude(sys, y, st, it, FailureReason::IterationLimit);
        }
        if it == max_iter {
            break FailureReason::IterationLimit;
        }
        it += 1;
        if lin.is_none() {
            match sys.linearize(&y, &st) {
                Ok(l) => {
                    *lin = Some(l);
                    fresh = true;
                }
                Err(r) => break r,
            }
        }
        let Some(dy) = lin.as_ref().and_then(|l| sys.direction(l, &st)) else {
            if fresh {
                break FailureReason::SingularJacobian;
            }
            *lin = None;
            continue;
        };
        let worst = sys.residual(&st);
        if let Some((w, q)) = patience {
            let w = w.min(PATIENCE_RING - 1);
            let best = if seen == 0 {
                worst
            } else {
                best_of[(seen - 1) % PATIENCE_RING].min(worst)
            };
            best_of[seen % PATIENCE_RING] = best;
            seen += 1;
            if seen > w && worst > STALL_ABOVE && best > q * best_of[(seen - 1 - w) % PATIENCE_RING]
            {
                break FailureReason::Stagnated;
            }
        }
        if sys.value_steps() {
            if worst < TOLERANCE {
                // the last step to round-off: its value alone decides
                let yn = y.along(&dy, 1.0);
                if let Some((next, _)) = sys.evaluate(&yn, &st, Purpose::Value) {
                    if sys.residual(&next) < worst {
                        return conclude(sys, yn, next, it, FailureReason::IterationLimit);
                    }
                }
                return conclude(sys, y, st, it, FailureReason::IterationLimit);
            }
            if worst < LAST_STEP && sys.settled(&st) {
                // a full step from here is expected at round-off: tried by its value alone,
                // kept if polished; otherwise the step is taken as usual
                let yn = y.along(&dy, 1.0);
                if let Some((next, _)) = sys.evaluate(&yn, &st, Purpose::Value) {
                    if sys.polished(&next) {
                        return conclude(sys, yn, next, it, FailureReason::IterationLimit);
                    }
                }
            }
        }
        let scale = sys.step_scale(&dy);
        let dy = dy.scaled(scale);
        let m0 = sys.merit(&st);
        let purpose = Purpose::Step { residual: worst };
        let accepted = backtrack(
            1.0,
            m0,
            |lam| {
                let yt = y.along(&dy, lam);
                let (s, l) = sys.evaluate(&yt, &st, purpose)?;
                let m = sys.merit(&s);
                Some(((yt, s, l, m), m))
            },
            |lam, m| sys.accept_short(lam, worst, m, m0),
            // a stale linearization: renew it rather than crawl
            |lam| (!fresh && lam < 0.2) || lam < shortest,
        );
        let Some((_, (yt, s, l, m1))) = accepted else {
            if fresh {
                break FailureReason::LineSearchFailed;
            }
            *lin = None;
            continue;
        };
        let was_fresh = fresh;
        match l {
            Some(l) => {
                *lin = Some(l);
                fresh = true;
            }
            None => {
                // a linearization taken at this step's start is carried on whatever the
                // step gained (a short or weak step from it says more about the residuals'
                // curvature than about it); one carried already only while the merit falls
                // fourfold
                if !was_fresh && m1 > 0.25 * m0 {
                    *lin = None;
                } else if let Some(l) = lin.as_mut() {
                    sys.secant_update(l, &y, &yt, &st, &s);
                }
                fresh = false;
            }
        }
        let tiny = yt.distance(&y) < 1e-15;
        y = yt;
        st = s;
        if tiny && was_fresh && !sys.polished(&st) && sys.residual(&st) >= TOLERANCE {
            break FailureReason::Stagnated;
        }
    };
    conclude(sys, y, st, it, reason)
}

/// The end of a run: the state as the caller gets it, a solution within [`ACCEPT`], a
/// failure with `reason` otherwise.
#[inline(always)]
fn conclude<S: System>(
    sys: &S,
    y: S::Y,
    mut st: S::State,
    iterations: usize,
    reason: FailureReason,
) -> Outcome<S::Y, S::State> {
    if !sys.finish(&y, &mut st) {
        return Err(Failure {
            iterations,
            residual: f64::INFINITY,
            reason,
            last: None,
        });
    };
    let residual = sys.residual(&st);
    if residual <= ACCEPT {
        return Ok(Converged {
            y,
            state: st,
            iterations,
        });
    }
    Err(Failure {
        iterations,
        residual,
        reason,
        last: Some(Box::new((y, st))),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2×2 test system written as a 3-vector (the third unknown linear): the circle
    /// x² + y² = 4 meeting the line y = x, and z = 1; by an analytic Jacobian or, with
    /// `broyden`, by differences kept along the run.
    struct Circle {
        broyden: bool,
        evaluations: std::cell::Cell<usize>,
        /// The run's patience ([`System::patience`]); None: none.
        patience: Option<(usize, f64)>,
        /// The circle's squared radius (negative: no root).
        r2: f64,
    }

    impl Circle {
        fn new(broyden: bool) -> Self {
            Circle {
                broyden,
                evaluations: Default::default(),
                patience: None,
                r2: 4.0,
            }
        }

        fn f(&self, y: &Vector3<f64>) -> Vector3<f64> {
            Vector3::new(y[0] * y[0] + y[1] * y[1] - self.r2, y[1] - y[0], y[2] - 1.0)
        }
    }

    fn jac(y: &Vector3<f64>) -> nalgebra::Matrix3<f64> {
        nalgebra::Matrix3::new(2.0 * y[0], 2.0 * y[1], 0.0, -1.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    }

    impl System for Circle {
        type Y = Vector3<f64>;
        type State = Vector3<f64>;
        type Lin = nalgebra::Matrix3<f64>;
        fn start(&self, y: &Self::Y) -> Result<(Self::State, Option<Self::Lin>), String> {
            if !y.finite() {
                return Err("not finite".into());
            }
            Ok((self.f(y), (!self.broyden).then(|| jac(y))))
        }
        fn evaluate(
            &self,
            y: &Self::Y,
            _near: &Self::State,
            _purpose: Purpose,
        ) -> Option<(Self::State, Option<Self::Lin>)> {
            self.evaluations.set(self.evaluations.get() + 1);
            Some((self.f(y), (!self.broyden).then(|| jac(y))))
        }
        fn residual(&self, st: &Self::State) -> f64 {
            st.amax()
        }
        fn merit(&self, st: &Self::State) -> f64 {
            st.norm_squared()
        }
        fn linearize(&self, y: &Self::Y, _st: &Self::State) -> Result<Self::Lin, FailureReason> {
            // forward differences
            let f0 = self.f(y);
            let mut j = nalgebra::Matrix3::zeros();
            for c in 0..3 {
                let mut yp = *y;
                yp[c] += 1e-7;
                j.set_column(c, &((self.f(&yp) - f0) / 1e-7));
            }
            Ok(j)
        }
        fn direction(&self, lin: &Self::Lin, st: &Self::State) -> Option<Self::Y> {
            crate::linalg::solve3(lin, st).map(|d| -d)
        }
        fn step_scale(&self, dy: &Self::Y) -> f64 {
            crate::numerics::step_scale(dy.iter(), &[1.0, 1.0, 1.0])
        }
        fn finish(&self, _y: &Self::Y, _st: &mut Self::State) -> bool {
            true
        }
        fn accept_short(&self, lam: f64, _residual: f64, m: f64, m0: f64) -> bool {
            lam < 1e-3 && m < m0
        }
        fn patience(&self) -> Option<(usize, f64)> {
            self.patience
        }
        fn secant_update(
            &self,
            lin: &mut Self::Lin,
            y0: &Self::Y,
            y1: &Self::Y,
            st0: &Self::State,
            st1: &Self::State,
        ) {
            // Broyden's good update of the Jacobian
            let s = y1 - y0;
            let df = st1 - st0;
            let u = (df - *lin * s) / s.norm_squared();
            *lin += u * s.transpose();
        }
    }

    /// Both linearizations reach the root (√2, √2, 1) to round-off from afar; the run
    /// with differences and Broyden's updates gets there too, and hands back its
    /// linearization; a start outside the domain and an empty budget are named failures.
    #[test]
    fn the_driver_finds_a_root_either_way() {
        let root = Vector3::new(2f64.sqrt(), 2f64.sqrt(), 1.0);
        for broyden in [false, true] {
            let sys = Circle::new(broyden);
            let mut lin = None;
            let c = solve(&sys, Vector3::new(3.0, 0.5, -2.0), 60, &mut lin).unwrap();
            assert!((c.y - root).amax() < 1e-12, "{broyden}: {:?}", c.y);
            assert!(c.state.amax() < POLISHED);
            assert!(lin.is_some());
            let bad = solve(&sys, Vector3::new(f64::NAN, 0.0, 0.0), 60, &mut None).unwrap_err();
            assert_eq!(
                bad.reason,
                FailureReason::StartNotAdmissible("not finite".into())
            );
            let none = solve(&sys, Vector3::new(3.0, 0.5, -2.0), 0, &mut None).unwrap_err();
            assert_eq!(none.reason, FailureReason::IterationLimit);
            assert!(none.last.is_some() && none.residual > ACCEPT);
        }
    }

    /// A singular linearization at the start is a named failure, not a panic or a
    /// wrong root: the circle's Jacobian at the origin is singular.
    #[test]
    fn a_singular_start_is_named() {
        let sys = Circle::new(false);
        let out = solve(&sys, Vector3::new(0.0, 0.0, 1.0), 60, &mut None).unwrap_err();
        assert_eq!(out.reason, FailureReason::SingularJacobian);
        assert_eq!(sys.evaluations.get(), 0);
    }

    /// A run without a root to find (x² + y² = −1) ends for want of progress once ten
    /// iterates bring the smallest residual down by less than 1 %, and only with a patience;
    /// one that converges is not cut by it, with either linearization.
    #[test]
    fn patience_ends_a_run_that_makes_no_progress() {
        let start = Vector3::new(3.0, 0.5, -2.0);
        for broyden in [false, true] {
            let mut sys = Circle::new(broyden);
            sys.patience = Some(PATIENCE);
            let root = solve(&sys, start, 60, &mut None).unwrap();
            assert!(root.state.amax() < POLISHED);
            sys.r2 = -1.0;
            let stalled = solve(&sys, start, 200, &mut None).unwrap_err();
            assert_eq!(stalled.reason, FailureReason::Stagnated, "{broyden}");
            assert!(stalled.iterations > PATIENCE.0 && stalled.iterations < 200);
            sys.patience = None;
            let on = solve(&sys, start, 200, &mut None).unwrap_err();
            assert_ne!(on.reason, FailureReason::Stagnated, "{broyden}");
        }
    }
}
