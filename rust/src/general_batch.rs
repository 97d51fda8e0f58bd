//! Sweeps of the general model (docs/model.md §11.6): points in fixed lines of
//! [`LINE`], each started from its line's previous solution (a secant prediction and the
//! previous point's factorized Jacobian, chord steps), cold where that fails; lines in
//! parallel. Lines do not depend on threads or chunking, so neither do the results.

use nalgebra::DVector;
use rayon::prelude::*;

use crate::batch::{Field, LINE};
use crate::error::{Error, Result};
use crate::general::{
    solve_general, GeneralOutputs, GeneralProblem, GeneralSolution, Layout, Lu, Regime, SpanMode,
};
use crate::params::{Terrain, TrackSystem};

/// The inputs of a general sweep: per-point arrays of length 1 (broadcast) or `len`. The
/// layout is the track system's own (`cg_offset` may be one of the fields varied).
pub struct GeneralBatchInput<'a> {
    pub track: &'a TrackSystem,
    pub k: &'a [f64],
    pub n: &'a [f64],
    pub fields: Vec<(Field, &'a [f64])>,
    pub len: usize,
}

/// What a point hands the next one in its line.
struct Warm {
    y: DVector<f64>,
    /// The line's solutions before `y` (most recent first), in the same modes.
    prev: Vec<DVector<f64>>,
    modes: Vec<SpanMode>,
    lu: Option<Lu>,
    wheels: u32,
}

impl Warm {
    /// A line restarting at a solution (no history, no Jacobian).
    fn fresh(sol: &GeneralSolution, wheels: u32) -> Self {
        Warm {
            prev: Vec::new(),
            y: sol.unknowns.clone(),
            modes: sol.modes.clone(),
            lu: None,
            wheels,
        }
    }
}

fn at(a: &[f64], i: usize) -> f64 {
    if a.len() == 1 {
        a[0]
    } else {
        a[i]
    }
}

impl GeneralBatchInput<'_> {
    fn point(&self, i: usize) -> Result<(TrackSystem, Layout, Terrain)> {
        let mut t = self.track.clone();
        for (f, a) in &self.fields {
            f.apply(&mut t, at(a, i))?;
        }
        t.validate()?;
        let terrain = Terrain {
            k: at(self.k, i),
            n: at(self.n, i),
        };
        terrain.validate()?;
        let layout = Layout::of(&t)?;
        Ok((t, layout, terrain))
    }
}

/// Whether a run's modes still read its solution (the checks of [`GeneralProblem::run`]).
fn consistent(sol: &GeneralSolution, n: f64) -> bool {
    sol.state
        .spans
        .iter()
        .zip(&sol.modes)
        .all(|(s, m)| match m {
            SpanMode::Surface => s.flat >= 0.0,
            _ => {
                let zs = (s.z_l * s.z_r).powf(0.5 * (n + 1.0));
                !(n < 1.0 && s.regime == Regime::Valley && s.c < 1e-3 * zs)
            }
        })
}

/// One point from its line's previous solution; cold where that fails.
fn solve_warm(
    t: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
    warm: Option<Warm>,
) -> Result<(GeneralSolution, Warm)> {
    let wheels = t.road_wheels;
    if let Some(w) = warm.filter(|w| w.wheels == wheels) {
        let p = GeneralProblem::new(t, layout.clone(), terrain)?;
        // polynomial extrapolation in the point index: quadratic from three, linear from two
        let guess = match w.prev.as_slice() {
            [p1, p2, ..] => &w.y * 3.0 - p1 * 3.0 + p2,
            [p1] => &w.y * 2.0 - p1,
            [] => w.y.clone(),
        };
        let (out, lu) = p.newton_lu(guess, &w.modes, 20, w.lu);
        let sol = out.ok().map(|(y, st, it)| GeneralSolution {
            residual: st.residual(),
            state: st,
            unknowns: y,
            modes: w.modes.clone(),
            iterations: it,
            continuation_steps: 0,
        });
        if let Some(sol) = sol.filter(|s| consistent(s, terrain.n)) {
            let mut prev = w.prev;
            prev.insert(0, w.y);
            prev.truncate(2);
            let next = Warm {
                prev,
                y: sol.unknowns.clone(),
                modes: sol.modes.clone(),
                lu,
                wheels,
            };
            return Ok((sol, next));
        }
        if let Ok((y, st, it, modes)) = p.run(w.y.clone(), w.modes.clone(), 30) {
            let sol = GeneralSolution {
                residual: st.residual(),
                state: st,
                unknowns: y,
                modes,
                iterations: it,
                continuation_steps: 0,
            };
            let next = Warm::fresh(&sol, wheels);
            return Ok((sol, next));
        }
    }
    let sol = solve_general(t, layout, terrain)?;
    let next = Warm::fresh(&sol, wheels);
    Ok((sol, next))
}

/// Solve every point; results in input order.
pub fn solve_general_batch(inp: &GeneralBatchInput) -> Vec<Result<GeneralOutputs>> {
    let lines: Vec<usize> = (0..inp.len).step_by(LINE).collect();
    let per_line: Vec<Vec<Result<GeneralOutputs>>> = lines
        .par_iter()
        .map(|&lo| {
            let hi = (lo + LINE).min(inp.len);
            let mut warm: Option<Warm> = None;
            (lo..hi)
                .map(|i| {
                    let (t, layout, terrain) = match inp.point(i) {
                        Ok(v) => v,
                        Err(e) => {
                            warm = None;
                            return Err(e);
                        }
                    };
                    match solve_warm(&t, &layout, terrain, warm.take()) {
                        Ok((sol, next)) => {
                            warm = Some(next);
                            Ok(GeneralOutputs::new(&t, &layout, terrain, &sol))
                        }
                        Err(e) => Err(e),
                    }
                })
                .collect()
        })
        .collect();
    per_line.into_iter().flatten().collect()
}

/// Whether an error is a bad input (status 1) rather than a failed solve (status 2).
pub fn is_invalid(e: &Error) -> bool {
    matches!(e, Error::InvalidParameter { .. })
}
