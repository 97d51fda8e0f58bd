//! A solve from starting points: the given ones, then the generic ones, then a
//! continuation in k from soft terrain; the attempts and the failure they add up to.

use super::{
    finish, Converged, NewtonFailure, NewtonResult, Problem, Solution, Start, State, TOLERANCE,
};
use crate::error::{Error, Result};
use crate::params::Terrain;
use crate::section::Accuracy;

/// The attempts of one solve: iterations spent, the best failure, and the best run that
/// ended within [`ACCEPT`] but not [`TOLERANCE`] (taken only if no start does better).
struct Attempts {
    iterations: usize,
    failure: Option<NewtonFailure>,
    fallback: Option<Converged>,
}

impl Attempts {
    /// Record a run; a converged run below [`TOLERANCE`] is returned for the caller to finish.
    fn record(&mut self, run: NewtonResult) -> Option<Converged> {
        match run {
            Ok(c) => {
                self.iterations += c.iterations;
                if c.state.residual() < TOLERANCE {
                    return Some(c);
                }
                let better = self
                    .fallback
                    .as_ref()
                    .is_none_or(|f| c.state.residual() < f.state.residual());
                if better {
                    self.fallback = Some(c);
                }
            }
            Err(e) => {
                self.iterations += e.iterations;
                if self
                    .failure
                    .as_ref()
                    .is_none_or(|f| e.residual < f.residual)
                {
                    self.failure = Some(e);
                }
            }
        }
        None
    }

    fn error(&self, p: &Problem, reason: String) -> Error {
        Error::NoConvergence {
            iterations: self.iterations,
            residual: self.failure.as_ref().map_or(f64::INFINITY, |f| f.residual),
            reason: format!("{reason}{}", geometry_diagnosis(p)),
        }
    }

    fn failure_reason(&self) -> String {
        self.failure
            .as_ref()
            .map_or_else(String::new, |f| f.reason.to_string())
    }
}

/// Solve trying the given starting points first (each for a few iterations), then the
/// generic ones, then a continuation in k.
pub fn solve_from(p: &Problem, starts: &[Start]) -> Result<Solution> {
    solve_from_budget(p, starts, 15, Accuracy::FULL, None)
}

/// [`solve_from`] with `budget` Newton iterations for each given start, `first` the
/// accuracy of a given start's first evaluation (coarse for a rough start, see
/// [`Problem::newton_from`]; the generic starts always begin coarse), and `near` a nearby
/// solution whose suspension state the given starts' first evaluation starts from
/// ([`Problem::newton_near`]).
pub fn solve_from_budget(
    p: &Problem,
    starts: &[Start],
    budget: usize,
    first: Accuracy,
    near: Option<&State>,
) -> Result<Solution> {
    let sol = solve_any(p, starts, budget, first, near)?;
    belly_clear(p.track, &sol)?;
    Ok(sol)
}

/// The periodic model has no belly: a solution whose hull sinks past its
/// `ground_clearance` (s + Δa from hard ground) is outside it.
fn belly_clear(t: &crate::params::TrackSystem, sol: &Solution) -> Result<()> {
    let Some(clearance) = t.ground_clearance else {
        return Ok(());
    };
    let hull = sol.state.s + sol.state.susp.da;
    if hull <= clearance {
        return Ok(());
    }
    Err(crate::error::Error::OutsideModel {
        iterations: sol.iterations,
        residual: sol.residual,
        reason: crate::error::OutsideReason::BellyOnTerrain,
        wheel: None,
        detail: format!(
            "the hull sinks {hull:.4} m from hard ground, past its ground_clearance = \
             {clearance} m: the belly is on the terrain, which the periodic model does not \
             include (solve with model='general')"
        ),
    })
}

fn solve_any(
    p: &Problem,
    starts: &[Start],
    budget: usize,
    first: Accuracy,
    near: Option<&State>,
) -> Result<Solution> {
    let mut tries = Attempts {
        iterations: 0,
        failure: None,
        fallback: None,
    };
    // the generic starting points are only worked out when the given ones fail
    let rough = Accuracy::relative(Accuracy::COARSEST);
    let given = starts.iter().map(|&s| (s, budget, first, near));
    let generic = std::iter::once(()).flat_map(|_| {
        p.starting_points()
            .into_iter()
            .map(|y| (Start { y }, 60, rough, None))
    });
    for (s0, max_iter, acc, near) in given.chain(generic) {
        if let Some(c) = tries.record(p.newton_near(s0.y, max_iter, acc, near)) {
            return Ok(finish(c, tries.iterations, false));
        }
    }
    if let Some(c) = tries.fallback.take() {
        return Ok(finish(c, tries.iterations, false));
    }
    // continuation in k from soft terrain (uniform sinkage of half the wheel radius)
    let t = p.track;
    let n = p.terrain.n;
    let k_target = p.terrain.k;
    let k_soft = t.nominal_pressure() / (0.5 * t.road_wheel_radius).powf(n);
    let mut k = k_soft.min(k_target);
    let at_k = |k: f64| Problem {
        track: t,
        terrain: Terrain { k, n },
        geometry: p.geometry,
        susp: p.susp.clone(),
        l: p.l,
        liftoff_branch: p.liftoff_branch,
    };
    let soft = at_k(k);
    let mut y = None;
    for y0 in soft.starting_points() {
        match soft.newton_from(y0, 80, rough) {
            Ok(c) => {
                tries.iterations += c.iterations;
                y = Some(c.y);
                break;
            }
            Err(e) => tries.iterations += e.iterations,
        }
    }
    let Some(mut y) = y else {
        return Err(tries.error(
            p,
            format!(
                "no solution from the generic starting points ({}) nor on softer terrain; the \
             uniform-pressure sinkage (NGP/k)^(1/n) is {:.4e} m for a road-wheel radius of {} m",
                tries.failure_reason(),
                (t.nominal_pressure() / k_target).powf(1.0 / n),
                t.road_wheel_radius
            ),
        ));
    };
    let mut ratio: f64 = 2.0;
    let mut steps = 0;
    while (k - k_target).abs() > 1e-15 * k_target {
        let k_next = if k < k_target {
            (k * ratio).min(k_target)
        } else {
            (k / ratio).max(k_target)
        };
        match at_k(k_next).newton_from(y, 40, rough) {
            Ok(c) => {
                tries.iterations += c.iterations;
                y = c.y;
                k = k_next;
                ratio = (ratio * 1.5).min(4.0);
            }
            Err(e) => {
                tries.iterations += e.iterations;
                ratio = ratio.sqrt();
                if ratio < 1.0001 {
                    let why = format!("continuation in k stalled at k = {k:.6e} ({})", e.reason);
                    tries.failure = Some(e);
                    return Err(tries.error(p, why));
                }
            }
        }
        steps += 1;
        if steps > 400 {
            return Err(tries.error(p, "continuation in k took too many steps".into()));
        }
    }
    let run = p.newton(y, 40);
    if let Some(c) = tries.record(run) {
        return Ok(finish(c, tries.iterations, true));
    }
    match tries.fallback.take() {
        Some(c) => Ok(finish(c, tries.iterations, true)),
        None => Err(tries.error(p, tries.failure_reason())),
    }
}

/// Where a solve fails because the suspension geometry leaves the model on the way (soft
/// springs on soft ground), say so: the span tension above which the geometry has no
/// admissible state and the track angles there.
fn geometry_diagnosis(p: &Problem) -> String {
    let Some((limit, x)) = p.susp.tension_limit(p.geometry) else {
        return String::new();
    };
    let (alpha, beta) = p.susp.angles(&x);
    format!(
        "; the suspension geometry has no admissible state above a span tension of {limit:.4} \
         kN/m ({:.3} T0), where the track angle is {:.2} deg at the sprocket and {:.2} deg at \
         the idler and the suspension compressed by {:.4} m (the model needs both angles in \
         (0, 90) deg and the track rising from the end road wheels to both): this design on \
         this terrain probably leaves the model",
        limit / p.track.initial_tension,
        alpha.to_degrees(),
        beta.to_degrees(),
        x.da
    )
}
