//! Solving the general problem: the difference Jacobian, Newton with Broyden updates and
//! mode switching, and the continuation in the layout from the periodic solution.

use nalgebra::{DMatrix, DVector};

use super::*;
use crate::error::{Error, OutsideReason, Result};
use crate::linalg::{invert, Block, BorderedLu, JacobianInverse};
use crate::newton::{self, FailureReason, Purpose, System};
use crate::numerics::step_scale;
use crate::params::{Geometry, Terrain, TrackSystem};
use crate::solve::{self, TOLERANCE};
use crate::suspension::Suspension;

impl GeneralProblem<'_> {
    /// The Jacobian of the residuals by forward differences (backward where the forward
    /// side leaves the domain), at the length scale of `st`: each column recomputes only
    /// the elements its unknown enters (a span; a wheel's wrap; the suspension ends) and
    /// reassembles the residuals.
    pub(crate) fn jacobian(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        st: &GeneralState,
    ) -> Option<DMatrix<f64>> {
        self.jacobian_at(y, modes, st.ends, st.length_scale, None)
    }

    /// [`GeneralProblem::jacobian`] at the suspension ends' state `ends` and the length
    /// scale of an evaluation at y; from that evaluation's parts `at` where they are given
    /// (its columns then read no halves' models: what a run under the terrain's memory
    /// hands it, whose spans have none).
    pub(super) fn jacobian_at(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        ends: SuspensionState,
        length_scale: f64,
        at: Option<&Parts>,
    ) -> Option<DMatrix<f64>> {
        let m = y.len();
        let scale = Some(length_scale);
        // (each valley span's halves modelled on the way: its columns read them)
        let evaluated;
        let (base, models) = match at {
            Some(parts) => (parts, Vec::new()),
            None => {
                let (parts, models) = self.parts_with(y, modes, Some(ends), true)?;
                evaluated = parts;
                (&evaluated, models)
            }
        };
        let f0 = self.terms(base, scale).f;
        // in closed form where every element allows it (jacobian.rs)
        if let Some(jac) = self.jacobian_closed(y, modes, base, &models, &f0, ends, length_scale) {
            return Some(jac);
        }
        let mut jac = DMatrix::zeros(m, m);
        let mut yp = y.clone();
        // one working copy, perturbed in place and restored from `base` after each column
        let mut work = base.clone();
        let mut memo = SpanMemo {
            spans: Vec::new(),
            models,
        };
        // under the terrain's memory a law follows every wheel ahead: each column evaluates
        // the laws afresh and the elements whose inputs they changed
        let memory = self.layout.memory;
        for c in 0..m {
            let h = 1e-7 * (1.0 + y[c].abs());
            let y0 = y[c];
            let mut column = None;
            for step in [h, -h] {
                yp[c] = y0 + step;
                let ok = if let Some(m) = &memory {
                    self.memory_perturbed(base, &yp, c, modes, ends, m, &mut work)
                        .is_some()
                } else {
                    self.perturb(&mut work, &yp, c, modes, ends, &mut memo)
                        .is_some()
                };
                if ok {
                    column = Some((self.terms(&work, scale).f - &f0) / step);
                }
                // (under memory each column's elements are built from `base` afresh)
                if memory.is_none() {
                    self.restore(&mut work, base, c);
                }
                if ok {
                    break;
                }
            }
            yp[c] = y0;
            jac.set_column(c, &column?);
        }
        Some(jac)
    }

    /// A Jacobian factorized by its block structure ([`BorderedLu`]: each span's two
    /// tangencies and extent against its angles and ω, the rest a border), for Newton's own
    /// steps and Broyden's updates in product form; inverted by Gauss–Jordan on the whole
    /// where that fails (under the terrain's memory a span's law may also depend on the
    /// wraps ahead, so on other spans' angles).
    pub(crate) fn factorized(&self, jac: DMatrix<f64>) -> Option<JacobianInverse> {
        match BorderedLu::new(jac, &self.span_blocks()) {
            Ok(lu) => Some(JacobianInverse::factored(lu)),
            Err(jac) => invert(jac).map(JacobianInverse::Dense),
        }
    }

    /// Each span's residual rows and its angles' and ω's columns ([`BorderedLu`]).
    pub(crate) fn span_blocks(&self) -> Vec<Block> {
        (0..self.wheels() - 1)
            .map(|j| {
                (
                    [3 * j, 3 * j + 1, 3 * j + 2],
                    [4 * j + 1, 4 * j + 2, 4 * j + 3],
                )
            })
            .collect()
    }

    /// An evaluation at y with the Jacobian there in closed form, factorized, where every
    /// element allows it and the state is not yet within a last step of round-off
    /// ([`LAST_STEP`](crate::newton::LAST_STEP); None for it otherwise).
    fn evaluate_linearized(
        &self,
        y: &DVector<f64>,
        modes: &[SpanMode],
        ends_start: Option<SuspensionState>,
        length_scale: Option<f64>,
    ) -> Option<(Evaluation, Option<JacobianInverse>)> {
        if !self.closed_form_may_apply(modes) {
            let parts = self.parts(y, modes, ends_start)?;
            return Some((self.evaluation(parts, length_scale), None));
        }
        let (parts, models) = self.parts_with(y, modes, ends_start, true)?;
        let ev = self.evaluation(parts, length_scale);
        // none below the last-step residual: from here chord steps with the last iterate's
        // linearization (Broyden-updated, as where the closed form does not apply) reach
        // round-off in one or two evaluations, which cost less than a Jacobian and its
        // factorization (renewed as usual where a step falls short)
        if ev.residual() < newton::LAST_STEP {
            return Some((ev, None));
        }
        let (ends, scale) = (ev.parts.ends.ends, ev.terms.scale);
        let lin = self
            .jacobian_closed(y, modes, &ev.parts, &models, &ev.terms.f, ends, scale)
            .and_then(|j| self.factorized(j));
        Some((ev, lin))
    }

    /// The elements of `p` (equal to the base) with unknown `c` changed to `yp[c]`,
    /// recomputing in place only those it enters; None outside the domain (then `p` is
    /// partly changed: [`GeneralProblem::restore`] puts it back).
    pub(super) fn perturb(
        &self,
        p: &mut Parts,
        yp: &DVector<f64>,
        c: usize,
        modes: &[SpanMode],
        ends_start: SuspensionState,
        memo: &mut SpanMemo,
    ) -> Option<()> {
        let nw = self.wheels();
        let ns = nw - 1;
        let hull = 4 * ns;
        let ends = if c < hull {
            let j = c / 4;
            p.spans[j] = self.span_element_memo(j, yp, &p.sink, modes[j], memo)?;
            match c % 4 {
                1 => p.wheels[j] = self.wheel_element(j, p.sink[j], &p.spans)?,
                2 => p.wheels[j + 1] = self.wheel_element(j + 1, p.sink[j + 1], &p.spans)?,
                _ => {}
            }
            // the upper-run tension is the last span's
            j == ns - 1 && c % 4 != 1
        } else if c < hull + nw {
            let i = c - hull;
            p.sink[i] = self.sink_of(yp[c]);
            for j in [i.wrapping_sub(1), i] {
                if j < ns {
                    p.spans[j] = self.span_element_memo(j, yp, &p.sink, modes[j], memo)?;
                }
            }
            p.wheels[i] = self.wheel_element(i, p.sink[i], &p.spans)?;
            i == 0 || i == nw - 1
        } else if c == hull + nw {
            p.heave = yp[c] * self.track.road_wheel_radius;
            true
        } else {
            p.slope = yp[c];
            if p.slope.abs() > problem::SLOPE_LIMIT {
                return None;
            }
            true
        };
        if ends {
            p.ends = self.ends_element(
                &p.sink,
                p.heave,
                p.slope,
                &p.spans,
                &p.wheels,
                Some(ends_start),
            )?;
        }
        Some(())
    }

    /// Undo [`GeneralProblem::perturb`] of unknown `c`: every element it may have changed,
    /// copied back from `base`.
    pub(super) fn restore(&self, p: &mut Parts, base: &Parts, c: usize) {
        let nw = self.wheels();
        let ns = nw - 1;
        let hull = 4 * ns;
        if c < hull {
            let j = c / 4;
            p.spans[j] = base.spans[j];
            p.wheels[j] = base.wheels[j];
            p.wheels[j + 1] = base.wheels[j + 1];
        } else if c < hull + nw {
            let i = c - hull;
            p.sink[i] = base.sink[i];
            for j in [i.wrapping_sub(1), i] {
                if j < ns {
                    p.spans[j] = base.spans[j];
                }
            }
            p.wheels[i] = base.wheels[i];
        } else {
            p.heave = base.heave;
            p.slope = base.slope;
        }
        p.ends = base.ends;
    }

    /// Newton from y0 in fixed modes ([`crate::newton::solve`]): a difference Jacobian,
    /// kept (chord steps, Broyden-updated) after the first step from it and then while a
    /// step reduces the residuals fourfold, renewed otherwise. Ok: the unknowns and the state
    /// evaluated afresh there, at most [`ACCEPT`](crate::newton::ACCEPT) (as a rule
    /// [`POLISHED`](crate::newton::POLISHED)); Err: the last iterate and why.
    pub fn newton(&self, y0: DVector<f64>, modes: &[SpanMode], max_iter: usize) -> NewtonOutcome {
        self.newton_lu(y0, modes, max_iter, None).0
    }

    /// [`GeneralProblem::newton`] starting from a factorized Jacobian (a nearby point's, in
    /// a sweep: chord steps with it first), handing back the last factorization.
    pub fn newton_lu(
        &self,
        y0: DVector<f64>,
        modes: &[SpanMode],
        max_iter: usize,
        lu_in: Option<JacobianInverse>,
    ) -> (NewtonOutcome, Option<JacobianInverse>) {
        self.newton_patient(y0, modes, max_iter, lu_in, newton::PATIENCE)
    }

    /// [`GeneralProblem::newton_lu`] ended where `patience` = (w, q) iterates in a row do not
    /// bring the smallest residual below q times what it was.
    fn newton_patient(
        &self,
        y0: DVector<f64>,
        modes: &[SpanMode],
        max_iter: usize,
        lu_in: Option<JacobianInverse>,
        patience: (usize, f64),
    ) -> (NewtonOutcome, Option<JacobianInverse>) {
        let exact = lu_in.is_none();
        let mut lu = lu_in;
        let run = GeneralRun {
            p: self,
            modes,
            caps: self.step_caps(),
            patience,
            exact,
        };
        // the run's states are evaluations; the state of the one it ends at is assembled
        let out = match newton::solve(&run, y0, max_iter, &mut lu) {
            Ok(c) => Ok(newton::Converged {
                y: c.y,
                state: self.state_of(c.state),
                iterations: c.iterations,
            }),
            Err(f) => Err(newton::Failure {
                iterations: f.iterations,
                residual: f.residual,
                reason: f.reason,
                last: f.last.map(|b| {
                    let (y, ev) = *b;
                    Box::new((y, self.state_of(ev)))
                }),
            }),
        };
        (out, lu)
    }

    /// Newton with the modes re-chosen where a run ends outside its mode's range (a flat
    /// part of negative length, a valley whose C falls to 0 for n < 1): at most a few
    /// switches, each continuing from the last iterate.
    pub fn run(&self, y0: DVector<f64>, modes: Vec<SpanMode>, max_iter: usize) -> RunOutcome {
        self.run_lu(y0, modes, max_iter, None).0
    }

    /// [`GeneralProblem::run`] starting from a Jacobian's inverse (a nearby layout's, read in
    /// the same modes), handing back the last one where the run converges without a switch
    /// of modes.
    pub fn run_lu(
        &self,
        y0: DVector<f64>,
        modes: Vec<SpanMode>,
        max_iter: usize,
        lu_in: Option<JacobianInverse>,
    ) -> (RunOutcome, Option<JacobianInverse>) {
        self.run_patient(y0, modes, max_iter, lu_in, newton::PATIENCE)
    }

    /// [`GeneralProblem::run_lu`] with its Newton runs' patience given
    /// ([`GeneralProblem::newton_patient`]).
    fn run_patient(
        &self,
        y0: DVector<f64>,
        modes: Vec<SpanMode>,
        max_iter: usize,
        lu_in: Option<JacobianInverse>,
        patience: (usize, f64),
    ) -> (RunOutcome, Option<JacobianInverse>) {
        let mut lu_in = lu_in;
        let mut y = y0;
        let mut modes = modes;
        let mut spent = 0;
        let n = self.terrain.n;
        // the spans already moved off the surface once in this run
        let mut off_surface = vec![false; modes.len()];
        for _ in 0..6 {
            let (out, lu) =
                self.newton_patient(y.clone(), &modes, max_iter, lu_in.take(), patience);
            match out {
                Ok(newton::Converged {
                    y: yn,
                    state: st,
                    iterations: it,
                }) => {
                    spent += it;
                    // a flat part of negative length: the span is a valley
                    let mut next = modes.clone();
                    for (j, s) in st.spans.iter().enumerate() {
                        if modes[j] == SpanMode::Surface && s.flat < 0.0 {
                            next[j] = SpanMode::Omega;
                        }
                    }
                    if next == modes {
                        return (Ok((yn, st, spent, modes)), lu);
                    }
                    y = self.remap(&yn, &st, &next);
                    if let Some(m) = &self.layout.memory {
                        // (a valley's ω under a law with memory read afresh: its old
                        // reading's value may be far, and Newton caps its steps)
                        y = self.fit_omegas(&y, &next, m);
                    }
                    for j in 0..next.len() {
                        if modes[j] == SpanMode::Surface && next[j] == SpanMode::Omega {
                            // just off the surface: C a small fraction of the ends' z^{n+1};
                            // where the span has come back to the surface once already, a
                            // far smaller one (for n < 1 a valley barely off the surface has
                            // C ~ e^{-80} of it: starting at e^{-8} cycles between the modes)
                            y[4 * j + 3] = if off_surface[j] { -80.0 } else { -8.0 };
                            off_surface[j] = true;
                            if self.layout.memory.is_none() {
                                // (under the static law: the ω at which the valley spans
                                // its gap at the other unknowns, where there is one)
                                if let Some(w) = self.omega_spanning(j, &y) {
                                    y[4 * j + 3] = w;
                                }
                            }
                        }
                    }
                    modes = next;
                }
                Err(stop) => {
                    spent += stop.iterations;
                    let Some(last) = &stop.last else {
                        return (
                            Err(Stop {
                                iterations: spent,
                                ..stop
                            }),
                            None,
                        );
                    };
                    let (yl, sl) = &**last;
                    // a valley whose C is heading for 0 with n < 1: the span is on the
                    // surface; a span near a regime change read from its shallower end
                    let mut next = self.modes_of_state(sl);
                    for (j, s) in sl.spans.iter().enumerate() {
                        let zs = (s.z_l * s.z_r).powf(0.5 * (n + 1.0));
                        if n < 1.0
                            && s.regime == Regime::Valley
                            && s.c < 1e-3 * zs
                            && s.law.is_virgin()
                        {
                            next[j] = SpanMode::Surface;
                        }
                    }
                    if next == modes {
                        return (
                            Err(Stop {
                                iterations: spent,
                                ..stop
                            }),
                            None,
                        );
                    }
                    y = self.remap(yl, sl, &next);
                    if let Some(m) = &self.layout.memory {
                        y = self.fit_omegas(&y, &next, m);
                    }
                    modes = next;
                }
            }
        }
        (
            Err(Stop {
                iterations: spent,
                residual: f64::NAN,
                last: None,
                reason: FailureReason::RegimesKeptChanging,
            }),
            None,
        )
    }
}

impl GeneralProblem<'_> {
    /// Span j's ω, read in `Omega` mode under the static law, at which its extent residual
    /// vanishes at the other unknowns of `y` ([`fit_by_extent`]).
    fn omega_spanning(&self, j: usize, y: &DVector<f64>) -> Option<f64> {
        let sink = self.sinks_of(y);
        let mut yw = y.clone();
        fit_by_extent(&[-700.0], |w| {
            yw[4 * j + 3] = w;
            self.span_element(j, &yw, &sink, SpanMode::Omega)
                .map(|(_, f)| f[2])
        })
    }
}

impl GeneralProblem<'_> {
    /// The solution from a run's last state. A solution reached in modes that read it
    /// poorly (a span read from its deep end, as a start past a lift-off may leave it: it may
    /// not polish to round-off, and a sweep's next points start in its modes) — or one a run
    /// accepted above round-off (a stiff line under the terrain's memory, a run ended for
    /// want of progress between 1e-13 and 1e-9: ~3 % of the cold solves over the paper
    /// vehicles, library terrains, CG offsets and spring stiffnesses) — polished again in the
    /// modes that read it best, kept where that is at least as good.
    pub(crate) fn finish(
        &self,
        st: GeneralState,
        y: DVector<f64>,
        modes: Vec<SpanMode>,
        iterations: usize,
        steps: usize,
    ) -> GeneralSolution {
        let best = self.modes_of_state(&st);
        let rough = st.residual() > newton::POLISHED;
        let (st, y, modes, iterations) = if best != modes || rough {
            let y1 = self.remap(&y, &st, &best);
            // re-read: one evaluation; polished again only where the new reading is not
            // already a solution to round-off
            let again = self.evaluate(&y1, &best, Some(st.ends));
            match again {
                Some(st1) if st1.residual() <= st.residual().max(newton::POLISHED) && !rough => {
                    (st1, y1, best, iterations)
                }
                _ => match self.run(y1, best, 10) {
                    Ok((y1, st1, it, m1)) if st1.residual() <= st.residual() => {
                        (st1, y1, m1, iterations + it)
                    }
                    _ => (st, y, modes, iterations),
                },
            }
        } else {
            (st, y, modes, iterations)
        };
        GeneralSolution {
            residual: st.residual(),
            state: st,
            unknowns: y,
            modes,
            iterations,
            continuation_steps: steps,
        }
    }
}

/// The iterations a Newton run from the reduced model's start may take (as the
/// continuation's steps), and its patience: ended where five iterates in a row do not halve
/// the smallest residual. A start on the wrong side of a wheel's lift-off creeps: with the
/// runs' usual patience (ten iterates, 1 %) such a run costs 1–2 ms, with this ~0.3 ms, and
/// the 390 cold solves of the five paper vehicles on the library terrains with the CG at
/// −0.3 … 0.3 L take a quarter less time ((4, 0.3) and (3, 0.3) alike).
const FOUNDATION_ITERATIONS: usize = 30;
const FOUNDATION_PATIENCE: (usize, f64) = (5, 0.5);

/// A wheel whose sinkage is below this fraction of the deepest is near the surface: where
/// the continuation stops there, [`GeneralProblem::lift_guess`] starts it past the lift-off.
pub const LIFT_NEAR: f64 = 0.05;

/// One general Newton run: the problem, the modes its spans are read in, the step caps, its
/// patience.
struct GeneralRun<'r, 'a> {
    p: &'r GeneralProblem<'a>,
    modes: &'r [SpanMode],
    caps: DVector<f64>,
    patience: (usize, f64),
    /// Newton's own steps: each step's evaluation brings the Jacobian there in closed form,
    /// factorized, where every element allows it (a run without a carried inverse);
    /// otherwise chord and Broyden steps from the last one.
    exact: bool,
}

impl GeneralRun<'_, '_> {
    /// Whether each evaluation brings its Jacobian in closed form (Newton's own steps where
    /// every element allows it).
    fn linearized(&self) -> bool {
        self.exact && self.p.closed_form_may_apply(self.modes)
    }

    /// An evaluation at y (no Jacobian).
    fn evaluate_plain(
        &self,
        y: &DVector<f64>,
        ends: Option<SuspensionState>,
        scale: Option<f64>,
    ) -> Option<Evaluation> {
        let parts = self.p.parts(y, self.modes, ends)?;
        Some(self.p.evaluation(parts, scale))
    }
}

impl System for GeneralRun<'_, '_> {
    type Y = DVector<f64>;
    type State = Evaluation;
    type Lin = JacobianInverse;

    fn start(
        &self,
        y: &DVector<f64>,
    ) -> std::result::Result<(Evaluation, Option<JacobianInverse>), String> {
        if self.linearized() {
            return self
                .p
                .evaluate_linearized(y, self.modes, None, None)
                .ok_or_else(String::new);
        }
        self.evaluate_plain(y, None, None)
            .map(|s| (s, None))
            .ok_or_else(String::new)
    }

    fn evaluate(
        &self,
        y: &DVector<f64>,
        near: &Evaluation,
        _purpose: Purpose,
    ) -> Option<(Evaluation, Option<JacobianInverse>)> {
        // the length balance's scale kept from the run's start: the zero set is the same,
        // and it saves a geometry solve per evaluation
        let (ends, scale) = (Some(near.parts.ends.ends), Some(near.terms.scale));
        if self.linearized() {
            return self.p.evaluate_linearized(y, self.modes, ends, scale);
        }
        self.evaluate_plain(y, ends, scale).map(|s| (s, None))
    }

    fn residual(&self, st: &Evaluation) -> f64 {
        st.residual()
    }

    fn merit(&self, st: &Evaluation) -> f64 {
        st.terms.f.norm_squared()
    }

    fn linearize(
        &self,
        y: &DVector<f64>,
        st: &Evaluation,
    ) -> std::result::Result<JacobianInverse, FailureReason> {
        // (under the terrain's memory the difference Jacobian starts from the evaluation's
        // own parts instead of evaluating them again; without it, from parts evaluated
        // again with the valley halves' models its columns read)
        let at = self.p.layout.memory.is_some().then_some(&st.parts);
        let jac = self
            .p
            .jacobian_at(y, self.modes, st.parts.ends.ends, st.terms.scale, at)
            .ok_or(FailureReason::JacobianUnavailable)?;
        self.p
            .factorized(jac)
            .ok_or(FailureReason::SingularJacobian)
    }

    fn direction(&self, inv: &JacobianInverse, st: &Evaluation) -> Option<DVector<f64>> {
        inv.apply(&st.terms.f).map(|x| -x)
    }

    fn step_scale(&self, dy: &DVector<f64>) -> f64 {
        step_scale(dy.as_slice().iter(), self.caps.as_slice())
    }

    fn finish(&self, _y: &DVector<f64>, st: &mut Evaluation) -> bool {
        // the state returned is the evaluation at y with its own length scale
        self.p.own_scale(st);
        true
    }

    fn accept_short(&self, _lam: f64, residual: f64, m: f64, m0: f64) -> bool {
        residual < TOLERANCE && m <= m0
    }

    fn patience(&self) -> Option<(usize, f64)> {
        Some(self.patience)
    }

    fn shortest_step(&self) -> f64 {
        // (measured on the cold solves of the five vehicles × library terrains × CG offsets:
        // below a millionth of the step no search that went on succeeded usefully)
        1e-6
    }

    fn secant_update(
        &self,
        inv: &mut JacobianInverse,
        y0: &DVector<f64>,
        y1: &DVector<f64>,
        st0: &Evaluation,
        st1: &Evaluation,
    ) {
        // (a run ends at a polished state: its last linearization is handed on as it is —
        // the next point of a sweep's line, the next run — without the update of the last
        // step; measured on 4 cg_offset × 1000 k, vehicle I: 4 % more evaluations, 3.4 %
        // fewer instructions a point)
        if st1.residual() < newton::POLISHED {
            return;
        }
        inv.broyden_update(&(y1 - y0), &(&st1.terms.f - &st0.terms.f));
    }
}

/// Why a general Newton run stopped short, with its last iterate.
pub type Stop = newton::Failure<DVector<f64>, GeneralState>;

/// A general Newton run's outcome.
pub type NewtonOutcome = newton::Outcome<DVector<f64>, GeneralState>;

/// [`GeneralProblem::run`]'s outcome: a Newton outcome with the modes it ended in.
pub type RunOutcome = std::result::Result<RunOk, Stop>;

/// A solved general problem.
#[derive(Debug, Clone)]
pub struct GeneralSolution {
    pub state: GeneralState,
    pub unknowns: DVector<f64>,
    /// How each span's unknowns are read ([`GeneralProblem::evaluate`] at `unknowns` in
    /// these modes gives `state` again).
    pub modes: Vec<SpanMode>,
    pub iterations: usize,
    pub residual: f64,
    /// Continuation steps in the layout from the periodic one (0: direct).
    pub continuation_steps: usize,
}

impl GeneralSolution {
    /// A Newton run's solution in the modes it was run in, without continuation.
    pub fn direct(c: newton::Converged<DVector<f64>, GeneralState>, modes: Vec<SpanMode>) -> Self {
        GeneralSolution {
            residual: c.state.residual(),
            state: c.state,
            unknowns: c.y,
            modes,
            iterations: c.iterations,
            continuation_steps: 0,
        }
    }
}

/// Solve the general model: from the periodic solution of the same track system (its
/// layout with the CG at the middle, equal spacing and springs), directly, and where that
/// fails by a continuation in the layout from the periodic one.
pub fn solve_general(
    track: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
) -> Result<GeneralSolution> {
    match solve_any(track, layout, terrain) {
        Ok(sol) => settle(track, layout, terrain, sol),
        // (under the terrain's memory the static solve it starts from has had this already)
        Err(Error::NoConvergence {
            iterations,
            residual,
            reason,
        }) if layout.memory.is_none() => {
            by_tension(track, layout, terrain, iterations).map_err(|(iterations, how)| {
                Error::NoConvergence {
                    iterations,
                    residual,
                    reason: format!("{reason}; {how}"),
                }
            })
        }
        Err(e) => Err(e),
    }
}

/// The shares of the initial tension a continuation in it starts from ([`by_tension`]): the
/// first at which the design solves.
const TENSION_STARTS: [f64; 2] = [0.5, 0.25];

/// The solution by a continuation in the track's initial tension, where the solve at the
/// full tension failed (`spent` iterations): from the solution at a share of it
/// ([`TENSION_STARTS`]) up to the whole, each step from the last two solutions
/// secant-predicted (past a wheel's lift-off from the start just past it), halved where it
/// fails, the wheels settled on and off the track at each. The pulls of the runs to the
/// sprocket and idler grow with the tension and press on the end wheels' springs: a high
/// tension lifts those wheels out of the terrain, a solution far from the periodic start
/// (every wheel alike) that the layout's continuation does not reach — at the CG's middle it
/// has no way to go. Err: the iterations spent and how far it came.
fn by_tension(
    track: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
    spent: usize,
) -> std::result::Result<GeneralSolution, (usize, String)> {
    let mut iterations = spent;
    let at = |share: f64| {
        let mut t = track.clone();
        t.initial_tension *= share;
        t
    };
    let mut from = None;
    for share in TENSION_STARTS {
        let t = at(share);
        let solved = t
            .validate()
            .and_then(|_| solve_any(&t, layout, terrain))
            .and_then(|s| settle(&t, layout, terrain, s));
        match solved {
            Ok(sol) => {
                iterations += sol.iterations;
                from = Some((share, sol));
                break;
            }
            Err(e) => iterations += e.progress().map_or(0, |(it, _)| it),
        }
    }
    let Some((first, sol)) = from else {
        return Err((
            iterations,
            format!(
                "nor at {:.0} % of the initial tension, where a continuation in it would start",
                100.0 * TENSION_STARTS[TENSION_STARTS.len() - 1]
            ),
        ));
    };
    let mut share = first;
    let mut step = 0.25 * (1.0 - first);
    let mut prev: Option<(f64, DVector<f64>)> = None;
    let mut off: Vec<bool> = sol.state.on_track.iter().map(|&o| !o).collect();
    let mut leaving = leave_guess(&sol.state);
    let (mut y, mut modes) = (sol.unknowns, sol.modes);
    let mut steps = 0;
    while share < 1.0 {
        let next = (share + step).min(1.0);
        let t = at(next);
        let stepped = GeneralProblem::new(&t, layout.clone(), terrain)
            .ok()
            .and_then(|p| {
                let p = p.with_off(&off);
                let guess = match &prev {
                    Some((sp, yp)) => &y + (&y - yp) * ((next - share) / (share - sp)),
                    None => y.clone(),
                };
                let run = p
                    .run(guess.clone(), modes.clone(), 30)
                    .or_else(|e| match p.lift_guess(&guess, &modes, LIFT_NEAR) {
                        Some((yl, ml)) => p.run(yl, ml, 30),
                        None => Err(e),
                    })
                    .or_else(|e| match p.next_lift_guess(&guess, &modes) {
                        Some((yl, ml)) => p.run(yl, ml, 30),
                        None => Err(e),
                    })
                    .or_else(|e| match &prev {
                        Some(_) => p.run(y.clone(), modes.clone(), 30),
                        None => Err(e),
                    })
                    .map(|out| (out, None))
                    .or_else(|e| match &leaving {
                        // a wheel nearly unloaded at the last share: from it with the
                        // wheel off the track (as the layout's continuation does)
                        Some(off_next) => run_off(
                            (&t, layout.clone(), terrain),
                            off_next,
                            y.clone(),
                            modes.clone(),
                            e,
                        )
                        .map(|(out, q)| (out, Some(q))),
                        None => Err(e),
                    });
                match run {
                    Ok(((yn, st, it, m), q)) => {
                        iterations += it;
                        let sol = q
                            .as_ref()
                            .unwrap_or(&p)
                            .finish(st, yn, m, iterations, steps + 1);
                        match settle(&t, layout, terrain, sol) {
                            Ok(sol) => Some(sol),
                            Err(e) => {
                                iterations = e.progress().map_or(iterations, |(it, _)| it);
                                None
                            }
                        }
                    }
                    Err(stop) => {
                        iterations += stop.iterations;
                        None
                    }
                }
            });
        match stepped {
            Some(sol) => {
                steps += 1;
                if next >= 1.0 {
                    return Ok(sol);
                }
                let switched = sol.state.on_track.iter().zip(&off).any(|(&on, &o)| on == o);
                if sol.modes == modes && !switched {
                    prev = Some((share, y));
                } else {
                    prev = None;
                }
                off = sol.state.on_track.iter().map(|&o| !o).collect();
                leaving = leave_guess(&sol.state);
                (y, modes) = (sol.unknowns, sol.modes);
                share = next;
                step = (step * 1.5).min(0.25);
            }
            None => {
                step *= 0.5;
                if step < 1e-3 {
                    break;
                }
            }
        }
    }
    Err((
        iterations,
        format!(
            "a continuation in the initial tension from {:.0} % of it stopped at {:.1} %",
            100.0 * first,
            100.0 * share
        ),
    ))
}

/// The solution with each wheel on the track or off it as its spring force and its
/// clearance say (docs/model.md §11.7): the lightest wheel on the track whose spring force
/// is negative leaves it (it hangs at zero force, the track straight beneath it), a wheel off
/// it that the track would cut rejoins it; solved again from the solution so switched, until
/// none switches. Under the terrain's memory a wheel off the track is not modelled: refused
/// by name ([`on_track`]).
pub(crate) fn settle(
    track: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
    sol: GeneralSolution,
) -> Result<GeneralSolution> {
    let nw = track.road_wheels as usize;
    let (least_load, least_clearance) = switch_limits(track);
    let mut sol = sol;
    for _ in 0..2 * nw {
        if !needs_switch(track, &sol.state) {
            return Ok(sol);
        }
        let st = &sol.state;
        let mut off: Vec<bool> = st.on_track.iter().map(|&o| !o).collect();
        let lightest = (0..nw)
            .filter(|&i| st.on_track[i])
            .min_by(|&a, &b| st.load[a].total_cmp(&st.load[b]))
            .filter(|&i| st.load[i] < least_load);
        let rejoining: Vec<usize> = (0..nw)
            .filter(|&i| !st.on_track[i] && st.clearance[i] < least_clearance)
            .collect();
        if layout.memory.is_some() {
            return on_track(track, sol);
        }
        if let Some(i) = lightest {
            off[i] = true;
        }
        for &i in &rejoining {
            off[i] = false;
        }
        let p = GeneralProblem::new(track, layout.clone(), terrain)?.with_off(&off);
        // (a wheel leaving the track is where its virtual wheel starts; one rejoining it
        // starts at the virtual wheel tangent to the track)
        match p.run(sol.unknowns.clone(), sol.modes.clone(), 30) {
            Ok((y, st, it, modes)) => {
                sol = p.finish(st, y, modes, sol.iterations + it, sol.continuation_steps);
            }
            Err(stop) => {
                let which = lightest.map_or_else(
                    || format!("road wheel {} rejoining", rejoining[0] + 1),
                    |i| format!("road wheel {} leaving", i + 1),
                );
                return Err(Error::NoConvergence {
                    iterations: sol.iterations + stop.iterations,
                    residual: stop.residual,
                    reason: format!("general model: {which} the track: {}", stop.reason),
                });
            }
        }
    }
    Err(Error::NoConvergence {
        iterations: sol.iterations,
        residual: sol.residual,
        reason: "general model: the wheels kept leaving and rejoining the track".to_string(),
    })
}

/// A solution of the full layout settled on and off the track ([`settle`]), or where that
/// fails the iterations spent (the continuation follows: it switches wheels near where their
/// loads pass zero).
fn settled_or_not(
    track: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
    sol: GeneralSolution,
) -> std::result::Result<GeneralSolution, usize> {
    if !needs_switch(track, &sol.state) || layout.memory.is_some() {
        return Ok(sol);
    }
    let spent = sol.iterations;
    settle(track, layout, terrain, sol)
        .map_err(|e| e.progress().map_or(spent, |(it, _)| it.max(spent)))
}

/// The share of the mean wheel load below which the lightest wheel on the track is tried
/// off it where a run on it fails ([`leave_guess`]).
const LEAVE_NEAR: f64 = 0.05;

/// The wheels off the track in `st` and its lightest wheel on the track too, where that
/// one's load is below [`LEAVE_NEAR`] of the wheels' mean: the start of a run past where
/// its load passes zero (over a wheel in the air the track's bend vanishes there, and a
/// run with the wheel on the track cannot cross it). None where no wheel is that light.
pub(crate) fn leave_guess(st: &GeneralState) -> Option<Vec<bool>> {
    let nw = st.on_track.len();
    let mean = st.load.iter().sum::<f64>() / nw as f64;
    let lightest = (0..nw)
        .filter(|&i| st.on_track[i])
        .min_by(|&a, &b| st.load[a].total_cmp(&st.load[b]))?;
    (st.load[lightest] < LEAVE_NEAR * mean).then(|| {
        let mut off: Vec<bool> = st.on_track.iter().map(|&o| !o).collect();
        off[lightest] = true;
        off
    })
}

/// The run from `y` in `modes` with the wheels `off` off the track ([`leave_guess`]'s start),
/// in a problem of its own for `track` on `layout` and `terrain` — handed back with the
/// run's solution, which it reads; `Err(failed)` where the problem cannot be made or the
/// run fails.
pub(crate) fn run_off<'a>(
    (track, layout, terrain): (&'a TrackSystem, Layout, Terrain),
    off: &[bool],
    y: DVector<f64>,
    modes: Vec<SpanMode>,
    failed: Stop,
) -> std::result::Result<(RunOk, GeneralProblem<'a>), Stop> {
    let Ok(q) = GeneralProblem::new(track, layout, terrain) else {
        return Err(failed);
    };
    let q = q.with_off(off);
    q.run(y, modes, 30).map(|out| (out, q))
}

/// A converged run: its unknowns, state, iterations and modes ([`RunOutcome`]).
pub type RunOk = (DVector<f64>, GeneralState, usize, Vec<SpanMode>);

/// The load (kN) below which a wheel on the track leaves it, and the clearance (m) below
/// which one off it rejoins it: −10⁻⁹ W/2 and −10⁻⁹ r (round-off of the solutions).
fn switch_limits(track: &TrackSystem) -> (f64, f64) {
    (-1e-9 * 0.5 * track.weight, -1e-9 * track.road_wheel_radius)
}

/// Whether a state has a wheel on the track with a negative spring force or one off it that
/// the track would cut ([`settle`]'s tests).
pub(crate) fn needs_switch(track: &TrackSystem, st: &GeneralState) -> bool {
    let (least_load, least_clearance) = switch_limits(track);
    st.on_track
        .iter()
        .zip(st.load.iter().zip(&st.clearance))
        .any(|(&on, (&q, &g))| {
            if on {
                q < least_load
            } else {
                g < least_clearance
            }
        })
}

/// The solution, unless a wheel in it would need a negative spring force: the track would
/// have to pull that wheel down, so the wheel leaves the track (load 0, the track straight
/// beneath it) — under the terrain's memory a state the model does not include, refused by
/// name rather than returned.
pub(crate) fn on_track(track: &TrackSystem, sol: GeneralSolution) -> Result<GeneralSolution> {
    let tolerance = -switch_limits(track).0;
    let lightest = sol
        .state
        .load
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1));
    match lightest {
        Some((i, &load)) if load < -tolerance => Err(Error::OutsideModel {
            iterations: sol.iterations,
            residual: sol.residual,
            reason: OutsideReason::WheelLeavesTrack,
            wheel: Some(i + 1),
            detail: format!(
                "road wheel {} would need a spring force of {load:.4} kN (< 0): the track would \
                 have to pull it down, so it would leave the track and hang free; the model \
                 with the terrain's memory does not include a wheel off the track",
                i + 1
            ),
        }),
        _ => Ok(sol),
    }
}

fn solve_any(track: &TrackSystem, layout: &Layout, terrain: Terrain) -> Result<GeneralSolution> {
    if layout.memory.is_some() {
        return super::solve_memory(track, layout, terrain);
    }
    let periodic = solve::solve(&track.without_layout(), terrain, Geometry::Exact)?;
    let target = GeneralProblem::new(track, layout.clone(), terrain)?;
    let mut iterations = periodic.iterations;
    let y0 = target.unknowns_from_periodic(&periodic.state);
    let ns = track.road_wheels as usize - 1;
    let ps = &periodic.state;
    let surface = ps.ln_q == f64::NEG_INFINITY;
    let c0 = if surface {
        0.0
    } else {
        ps.z_c.powf(target.terrain.n + 1.0) * ((target.terrain.n + 1.0) * ps.ln_q).exp()
    };
    let modes0 = target.modes_for(&vec![(ps.phi_c, ps.phi_c, c0, ps.z_c, ps.z_c, surface); ns]);
    let y0 = {
        let mut y = y0;
        for j in 0..ns {
            if modes0[j] == SpanMode::Omega {
                y[4 * j + 3] = (target.terrain.n + 1.0) * ps.ln_q;
            }
        }
        y
    };
    let done = |st, y, modes, iterations, steps| target.finish(st, y, modes, iterations, steps);
    // a direct attempt, unless the weight's resultant lies outside the middle third of the
    // wheel span (a rigid hull on a linear foundation would lift its light end: the direct
    // attempt from the level periodic start then fails, and failing is the costly part)
    let lever = layout.cg_offset.abs() + layout.pitch_moment.abs() / (0.5 * track.weight);
    let direct = lever <= track.road_wheel_span / 6.0;
    // a run's solution settled on and off the track; None (its iterations counted) where
    // it failed
    let settled = |out: RunOutcome, iterations: &mut usize| match out {
        Ok((y, st, it, m)) => {
            let sol = done(st, y, m, *iterations + it, 0);
            settled_or_not(track, layout, terrain, sol)
                .map_err(|spent| *iterations = spent)
                .ok()
        }
        Err(stop) => {
            *iterations += stop.iterations;
            None
        }
    };
    if direct {
        if let Some(s) = settled(target.run(y0.clone(), modes0.clone(), 40), &mut iterations) {
            return Ok(s);
        }
    }
    // then from the reduced model of the rigid hull on the terrain (foundation.rs), which
    // predicts which wheels lift and how far the hull pitches; a wheel it puts barely in the
    // air is tried in the terrain first. Such a run ends early where it stops making
    // progress: a start on the wrong side of a wheel's lift-off does not converge, and the
    // continuation is then the cheaper way
    if let Some(e) = target.foundation_estimate(ps) {
        let variant = e.marginal_in_contact(ps.s);
        for est in variant.iter().chain(std::iter::once(&e)) {
            let Some((ys, ms)) = target.foundation_start(est, ps, &y0, &modes0) else {
                continue;
            };
            let out = target.run_patient(ys, ms, FOUNDATION_ITERATIONS, None, FOUNDATION_PATIENCE);
            if let Some(s) = settled(out.0, &mut iterations) {
                return Ok(s);
            }
        }
    }
    // continuation from the periodic layout, secant-predicted, the step halved on failure
    let start = Layout::periodic(track);
    let mut lam: f64 = 0.0;
    let mut step: f64 = 0.25;
    let (y_start, modes_start) = (y0.clone(), modes0.clone());
    let mut y = y0;
    let mut modes = modes0;
    let mut prev: Option<(f64, DVector<f64>)> = None;
    let mut carried: Option<JacobianInverse> = None;
    let mut steps = 0;
    let mut last: Option<(GeneralState, Stop)> = None;
    // the smallest residual a failed step's run reached (the diagnosis where none succeeded)
    let mut least = f64::INFINITY;
    let mut reached: Option<GeneralState> = None;
    // the layouts reached, for the failure's diagnosis
    let mut trail = vec![Reached {
        lam: 0.0,
        sinkage: vec![periodic.state.s; ns + 1],
        ends: None,
    }];
    // the wheels off the track at the last layout reached (switched there: §11.7)
    let mut off = vec![false; ns + 1];
    while lam < 1.0 {
        let next = (lam + step).min(1.0);
        let p = GeneralProblem::new(track, layout.blend(&start, next), terrain)?.with_off(&off);
        // the secant prediction, and where a wheel is in the air the same with its sinkage
        // read from the predicted hull (the secant's wheel in the air is a fallback's start)
        let (guess, hull_read) = match &prev {
            Some((lp, yp)) => {
                let ratio = (next - lam) / (lam - lp);
                let secant = &y + (&y - yp) * ratio;
                let hull_read = p.air_wheels_from_hull(&secant, &y, yp, ratio);
                (secant, hull_read)
            }
            None => (y.clone(), None),
        };
        // from the prediction, from the last layout's solution, and from the periodic start
        // itself (past a span's change of regime — a valley reaching the surface — the
        // carried modes can cycle where a start in the periodic modes does not)
        // (near a lift-off the last solution unpredicted gets a short run and the periodic
        // start none: where the prediction and the start past the lift-off failed, a
        // shorter step is what helps)
        let lift = prev
            .as_ref()
            .and_then(|(lp, yp)| {
                // the unknowns extrapolate a sinkage like its logarithm, which never reaches
                // the surface: a wheel whose sinkage extrapolated linearly in itself passes
                // below it is about to lift (read first: a wheel already in the air would
                // make the prediction's own guess, which misses the next one to lift)
                let linear = p.sinkages_extrapolated(&guess, &y, yp, (next - lam) / (lam - lp));
                p.lift_guess(&linear, &modes, LIFT_NEAR)
            })
            .or_else(|| p.lift_guess(&guess, &modes, LIFT_NEAR));
        let near_lift = lift.is_some();
        // (a start past the lift-off that is the prediction itself: tried already)
        let lift = lift.filter(|(yl, ml)| *yl != guess || *ml != modes);
        let lift_modes = lift.as_ref().map(|(_, m)| m.clone());
        // a start past a wheel's lift-off that the last layout's modes do not read yet: run
        // first where its residual is well below the prediction's (each failing run costs a
        // difference Jacobian an iteration; two evaluations decide which to run first)
        let lift_first = match &lift {
            Some((yl, ml)) if *ml != modes => {
                let worst = |y: &DVector<f64>, m: &[SpanMode]| {
                    p.evaluate(y, m, None)
                        .map_or(f64::INFINITY, |s| s.residual())
                };
                worst(yl, ml) < 0.5 * worst(&guess, &modes)
            }
            _ => false,
        };
        let mut lu_first = None;
        let mut first_ok = false;
        let mut predicted_run = |carried: Option<JacobianInverse>| {
            let (out, lu) = p.run_lu(guess.clone(), modes.clone(), 30, carried);
            first_ok = out.is_ok();
            lu_first = lu;
            out
        };
        let lift_run = |(yl, ml): (DVector<f64>, Vec<SpanMode>)| p.run(yl, ml, 30);
        let carried_in = carried.take();
        let mut predicted_runs = |carried| {
            predicted_run(carried).or_else(|e| match &hull_read {
                Some(g) => p.run(g.clone(), modes.clone(), 30),
                None => Err(e),
            })
        };
        let attempt = match lift {
            Some(l) if lift_first => lift_run(l).or_else(|_| predicted_runs(carried_in)),
            // a wheel reaching the surface: start past it
            Some(l) => predicted_runs(carried_in).or_else(|_| lift_run(l)),
            None => predicted_runs(carried_in),
        };
        let attempt = attempt
            .or_else(|e| {
                // a wheel in the air already: the next one inward may be lifting too
                match p.next_lift_guess(hull_read.as_ref().unwrap_or(&guess), &modes) {
                    Some(l) if lift_modes.as_ref() != Some(&l.1) => lift_run(l),
                    _ => Err(e),
                }
            })
            .or_else(|e| {
                // (without a secant the prediction is the last solution: tried already)
                if prev.is_none() {
                    Err(e)
                } else {
                    p.run(y.clone(), modes.clone(), if near_lift { 12 } else { 30 })
                }
            })
            .or_else(|e| {
                // (at the full layout the periodic start's run is the direct attempt's)
                if near_lift || (direct && next >= 1.0) {
                    Err(e)
                } else {
                    p.run(y_start.clone(), modes_start.clone(), 40)
                }
            })
            .or_else(|e| {
                // a wheel nearly unloaded at the last layout: its load may pass zero in this
                // step, where the run on the track cannot follow (a wheel in the air, the
                // track's bend over it vanishing): from the last solution with it off
                match reached.as_ref().and_then(leave_guess) {
                    Some(off_next) => {
                        let here = (track, layout.blend(&start, next), terrain);
                        run_off(here, &off_next, y.clone(), modes.clone(), e).map(|(out, _)| out)
                    }
                    None => Err(e),
                }
            });
        // a wheel leaving or rejoining the track at this layout: settled here, near where
        // its load or clearance passes zero (from far past it the switched run may not
        // converge)
        let attempt = attempt.and_then(|(yn, st, it, run_modes)| {
            if !needs_switch(track, &st) {
                // (switched where a wheel left the track by the run above)
                let switched = st.on_track.iter().zip(&off).any(|(&on, &o)| on == o);
                return Ok((yn, st, it, run_modes, switched));
            }
            let sol = p.finish(st, yn, run_modes, it, 0);
            match settle(track, &layout.blend(&start, next), terrain, sol) {
                Ok(s) => Ok((s.unknowns, s.state, s.iterations, s.modes, true)),
                Err(e) => {
                    // (its iterations count this step's run's)
                    let (spent, residual) = e.progress().unwrap_or((it, f64::NAN));
                    Err(Stop {
                        iterations: spent,
                        residual,
                        last: None,
                        reason: FailureReason::RegimesKeptChanging,
                    })
                }
            }
        });
        match attempt {
            Ok((yn, st, it, run_modes, switched)) => {
                iterations += it;
                steps += 1;
                if next >= 1.0 {
                    // (finished in this step's problem, or switched and settled in its own)
                    if switched {
                        return Ok(GeneralSolution {
                            residual: st.residual(),
                            state: st,
                            unknowns: yn,
                            modes: run_modes,
                            iterations,
                            continuation_steps: steps,
                        });
                    }
                    return Ok(p.finish(st, yn, run_modes, iterations, steps));
                }
                if switched {
                    off = st.on_track.iter().map(|&o| !o).collect();
                }
                modes = run_modes;
                let next_modes = p.modes_of_state(&st);
                if next_modes == modes && !switched {
                    prev = Some((lam, y));
                    y = yn;
                    // the prediction's run's last inverse: the next one's first
                    carried = if first_ok { lu_first } else { None };
                } else {
                    // ω means something else now: no secant across the change
                    prev = None;
                    y = p.remap(&yn, &st, &next_modes);
                    modes = next_modes;
                }
                lam = next;
                step = (step * 1.5).min(0.5);
                trail.push(Reached::of(lam, &st));
                reached = Some(st);
            }
            Err(stop) => {
                iterations += stop.iterations;
                least = least.min(stop.residual);
                last = reached.clone().map(|st| (st, stop));
                step = halved_step(step, lam, next);
                if step < 1e-3 {
                    break;
                }
            }
        }
    }
    let (residual, why) = match &last {
        Some((_, stop)) => (stop.residual, stop.reason.to_string()),
        None if least.is_finite() => (least, "no step taken".to_string()),
        None => (f64::NAN, "no step taken".to_string()),
    };
    let mut reason = format!(
        "general model: the continuation in the layout from the periodic one stopped at {:.1} % \
         of the way ({why})",
        100.0 * lam
    );
    let outside = outside_at_stop(track, &trail, "the full layout").map(|(why, wheel, words)| {
        reason.push_str(&words);
        (why, wheel)
    });
    Err(match outside {
        Some((why, wheel)) => Error::OutsideModel {
            iterations,
            residual,
            reason: why,
            wheel,
            detail: reason,
        },
        None => Error::NoConvergence {
            iterations,
            residual,
            reason,
        },
    })
}

/// A continuation's step after a failed one from `lam` to `next`: half of it, and less
/// where that would try the same share again (a step cut short at the end, 1).
pub(super) fn halved_step(step: f64, lam: f64, next: f64) -> f64 {
    let half = 0.5 * step;
    if lam + half >= next {
        0.5 * (next - lam)
    } else {
        half
    }
}

/// A state a continuation reached, as the diagnosis of its stop reads it: its parameter (the
/// share of the layout or of the memory), the wheel sinkages, and the track's run angles to
/// the sprocket and the tensioning wheel (world frame), the end wheels' spring compressions
/// and the hull's slope (none at a start that does not have them).
pub(super) struct Reached {
    pub lam: f64,
    pub sinkage: Vec<f64>,
    pub ends: Option<[f64; 5]>,
}

impl Reached {
    pub(super) fn of(lam: f64, st: &GeneralState) -> Self {
        let last = st.compression.len() - 1;
        Reached {
            lam,
            sinkage: st.sinkage.clone(),
            ends: Some([
                st.sprocket_angle,
                st.idler_angle,
                st.compression[0],
                st.compression[last],
                st.slope,
            ]),
        }
    }
}

/// What a continuation toward `what` ("the full layout", "the whole memory") that stopped
/// after the states `trail` (its start first) says of the design: the limit of the model it
/// reaches, at the state reached or extrapolated linearly from the last two to the end — a
/// wheel deeper than its radius; the track's run to the sprocket or the tensioning wheel
/// turning downward (the hull pitched past the end wheel's level run); an end wheel's spring
/// compressed to the height between its centre and the sprocket's or tensioning wheel's (the
/// track no longer runs up from it); the hull pitched past [`problem::SLOPE_LIMIT`] (the ends'
/// geometry or the model has no state past any of them) — with the words that say so. None
/// where no step was reached or no limit is.
pub(super) fn outside_at_stop(
    track: &TrackSystem,
    trail: &[Reached],
    what: &str,
) -> Option<(OutsideReason, Option<usize>, String)> {
    let [.., before, reached] = trail else {
        return None;
    };
    let r = track.road_wheel_radius;
    let nw = reached.sinkage.len();
    let to_end = |l0: f64, l1: f64, x0: f64, x1: f64| {
        if l1 > l0 {
            x1 + (x1 - x0) / (l1 - l0) * (1.0 - l1)
        } else {
            x1
        }
    };
    let deepest = |s: &[f64]| {
        let m = s.iter().cloned().fold(0.0, f64::max);
        (m >= r).then(|| s.iter().position(|&v| v == m).map(|i| i + 1))
    };
    if let Some(wheel) = deepest(&reached.sinkage) {
        let words = "; a wheel sinks deeper than its radius (the hull meets the terrain)";
        return Some((OutsideReason::HullMeetsTerrain, wheel, words.to_string()));
    }
    let at_end: Vec<f64> = (before.sinkage.iter().zip(&reached.sinkage))
        .map(|(&a, &b)| to_end(before.lam, reached.lam, a, b))
        .collect();
    if let Some(wheel) = deepest(&at_end) {
        let words = format!(
            "; extrapolated to {what}, a wheel would sink deeper than its radius: probably \
             outside the model"
        );
        return Some((OutsideReason::HullMeetsTerrain, wheel, words));
    }
    let with_ends: Vec<(f64, [f64; 5])> = trail
        .iter()
        .filter_map(|t| t.ends.map(|e| (t.lam, e)))
        .collect();
    let [a, b, c0, cn, slope] = match with_ends.as_slice() {
        [.., (l0, x0), (l1, x1)] => std::array::from_fn(|i| to_end(*l0, *l1, x0[i], x1[i])),
        [(_, x1)] => *x1,
        [] => return None,
    };
    if a.min(b) <= 0.0 {
        let (which, wheel) = if a <= b {
            ("sprocket", 1)
        } else {
            ("tensioning wheel", nw)
        };
        let words = format!(
            "; extrapolated to {what}, the track's run to the {which} would turn downward (the \
             hull pitches past the end wheel's level run): outside the model"
        );
        return Some((OutsideReason::EndRunTurnsDown, Some(wheel), words));
    }
    let (d_spr, d_idl) = (Suspension::new(track).d0, track.idler_height);
    if c0 >= d_spr || cn >= d_idl {
        let (which, wheel, c, d) = if c0 / d_spr >= cn / d_idl {
            ("sprocket", 1, c0, d_spr)
        } else {
            ("tensioning wheel", nw, cn, d_idl)
        };
        let words = format!(
            "; extrapolated to {what}, road wheel {wheel}'s spring would be compressed {c:.4} m, \
             past the {d:.4} m between its centre and the {which}'s: outside the model"
        );
        return Some((OutsideReason::EndWheelOvercompressed, Some(wheel), words));
    }
    if slope.abs() >= problem::SLOPE_LIMIT {
        let words = format!(
            "; extrapolated to {what}, the hull's pitch would be {:.2}°, past the {:.2}° the \
             model represents",
            slope.atan().to_degrees(),
            problem::SLOPE_LIMIT.atan().to_degrees()
        );
        return Some((OutsideReason::HullPitchTooSteep, None, words));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::paper_vehicle;

    /// A valley's ω fitted to its gap at a solution's other unknowns is the solution's own
    /// (the extent residual falls monotonically in ω: one root): vehicles on terrains with
    /// n < 1 and n > 1, the span started far from it, as a span just off the surface is.
    #[test]
    fn omega_fitted_to_the_gap_is_the_solutions() {
        let mut fitted = 0;
        for (v, k, n, cg) in [
            ("I", 1523.0, 0.7, 0.05),
            ("II", 800.0, 1.2, -0.1),
            ("III", 3000.0, 0.8, 0.0),
            ("V", 6500.0, 0.72, 0.01),
        ] {
            let t = paper_vehicle(v).unwrap();
            let terrain = Terrain { k, n };
            let layout = Layout::new(&t, cg * t.road_wheel_span, None, None).unwrap();
            let sol = solve_general(&t, &layout, terrain).unwrap();
            let p = GeneralProblem::new(&t, layout, terrain).unwrap();
            for (j, m) in sol.modes.iter().enumerate() {
                if *m != SpanMode::Omega {
                    continue;
                }
                let want = sol.unknowns[4 * j + 3];
                let mut y = sol.unknowns.clone();
                y[4 * j + 3] = -8.0;
                let got = p.omega_spanning(j, &y).unwrap();
                assert!(
                    (got - want).abs() <= 1e-8 * (1.0 + want.abs()),
                    "{v} span {j}: {got} against {want}"
                );
                fitted += 1;
            }
        }
        assert!(fitted >= 12, "only {fitted} valleys");
    }

    /// A track tension whose pulls to the sprocket and idler lift both end wheels of
    /// vehicle V out of a firm terrain (its weight and width changed, the CG at the middle):
    /// the periodic start, every wheel alike, is far from it and the layout's continuation has
    /// no way to go, so the solve continues in the tension. Its solution is one when
    /// evaluated afresh, has both end wheels above the surface and the inner ones in it; the
    /// half tension it continues from has them all in it.
    #[test]
    fn a_tension_that_lifts_the_end_wheels_is_reached_in_the_tension() {
        let mut t = paper_vehicle("V").unwrap();
        t.weight = 42.27;
        t.track_width = 0.527;
        t.initial_tension = 31.37;
        t.suspension_stiffness = 261.8;
        let terrain = Terrain {
            k: 18578.0,
            n: 1.118,
        };
        let layout = Layout::new(&t, 0.0, None, None).unwrap();
        let sol = solve_general(&t, &layout, terrain).unwrap();
        assert!(sol.continuation_steps > 0);
        let again = GeneralProblem::new(&t, layout.clone(), terrain)
            .unwrap()
            .evaluate(&sol.unknowns, &sol.modes, None)
            .unwrap();
        assert!(again.residual() < 1e-12, "{}", again.residual());
        let s = &sol.state.wheel_sinkage;
        let nw = s.len();
        assert!(s[0] < 0.0 && s[nw - 1] < 0.0, "{s:?}");
        assert!(s[1..nw - 1].iter().all(|&v| v > 0.0), "{s:?}");
        let mut half = t.clone();
        half.initial_tension *= 0.5;
        let low = solve_general(&half, &layout, terrain).unwrap();
        assert!(low.state.wheel_sinkage.iter().all(|&v| v > 0.0));
    }
}
