//! Sweeps of the general model (docs/model.md §11.6): points in fixed lines of
//! [`GENERAL_LINE`], each started from its line's previous solution (a secant prediction and the
//! previous point's factorized Jacobian, chord steps), cold where that fails; lines in
//! parallel. Lines do not depend on threads or chunking, so neither do the results.

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use crate::batch::{BatchInput, PointResult, GENERAL_LINE};
use crate::error::Result;
use crate::general::{
    leave_guess, needs_switch, rescale_sinkages, run_off, settle, sinkage_scale, solve_general,
    GeneralOutputs, GeneralProblem, GeneralSolution, Layout, Memory, Regime, SpanMode,
};
use crate::general_sensitivity::{parameter_names, point_sensitivity, GENERAL_SENS_OUTPUTS};
use crate::linalg::JacobianInverse;
use crate::params::{Field, Terrain, TrackSystem};

/// The degree of the extrapolation along a line while its history is short: exact through
/// the last d + 1 solutions. Measured on 100 cg_offset × 1000 k (vehicle I): degree 2 4.2
/// Newton iterations a point, 3 2.5, 4 1.5, 5 1.45; on a coarse line (128 k over 300 … 10⁴)
/// 8.4, 7.2, 6.2, 5.3.
const EXTRAPOLATION_DEGREE: usize = 5;

/// The least-squares rules (degree, points) a line's start chooses among once its history
/// allows: the one that would have predicted the line's last point best (as the periodic
/// sweeps choose theirs). A line's solutions carry little round-off once corrected by the
/// chord step they point to, so the rules' truncation error decides: on 100 cg_offset ×
/// 1000 k (vehicle I) the fit of degree 5 through 12 points alone starts 49 % of the
/// points polished, of degree 6 through 20 89 %, of degree 7 through 28 85 % — and a
/// coarser line favours the lower degrees.
const FITS: [(usize, usize); 3] = [(5, 12), (6, 20), (7, 28)];

/// How often a line compares its rules: every eighth point, the chosen one alone in between
/// (a comparison costs three extrapolations). On 12 cg_offset × 1000 k (vehicle I),
/// comparing at every point took 6.4 % more instructions and 0.8 % more Newton iterations;
/// every 16th point, 19 % more iterations (a line then keeps the first fit for its first 16
/// points).
const RECHOOSE: usize = 8;

/// The longest history a line keeps: what its widest rule reads.
const HISTORY: usize = 28;

/// The weights of [`FITS`] (oldest first).
fn fit_rules() -> &'static [Vec<f64>; 3] {
    static RULES: std::sync::OnceLock<[Vec<f64>; 3]> = std::sync::OnceLock::new();
    RULES.get_or_init(|| FITS.map(|(d, w)| crate::predictor::least_squares_extrapolation(d, w)))
}

/// The next point of a line by the weights `w` (oldest first: prev[d − 1], …, prev[0], y).
fn extrapolate_by(w: &[f64], y: &DVector<f64>, prev: &[DVector<f64>]) -> DVector<f64> {
    let d = w.len() - 1;
    let mut out = y * w[d];
    let o = out.as_mut_slice();
    for (p, &c) in prev[..d].iter().zip(w[..d].iter().rev()) {
        for (x, v) in o.iter_mut().zip(p.as_slice()) {
            *x += c * v;
        }
    }
    out
}

/// The predictions of the [`FITS`] the history `prev` (most recent first, before `y`)
/// allows, by index.
fn fit_predictions(y: &DVector<f64>, prev: &[DVector<f64>]) -> Vec<(usize, DVector<f64>)> {
    fit_rules()
        .iter()
        .enumerate()
        .filter(|(_, w)| w.len() <= prev.len() + 1)
        .map(|(i, w)| (i, extrapolate_by(w, y, prev)))
        .collect()
}

/// The next point of a line by polynomial extrapolation through `y` and the solutions
/// before it (`prev`, most recent first): the fit `rule` of [`FITS`] where the history
/// allows it, else the exact rule of the highest degree it allows up to
/// [`EXTRAPOLATION_DEGREE`] ([`crate::predictor::exact_extrapolation`]).
fn extrapolate(y: &DVector<f64>, prev: &[DVector<f64>], rule: usize) -> DVector<f64> {
    let fit = fit_rules()
        .get(rule)
        .map(|w| w.as_slice())
        .filter(|w| w.len() <= prev.len() + 1);
    match fit
        .or_else(|| crate::predictor::exact_extrapolation(prev.len().min(EXTRAPOLATION_DEGREE)))
    {
        Some(w) => extrapolate_by(w, y, prev),
        None => y.clone(),
    }
}

const _: () = assert!(
    EXTRAPOLATION_DEGREE <= 5,
    "the predictor's exact rules go to degree 5"
);

/// What a point hands the next one in its line.
#[derive(Clone, Debug)]
struct Warm {
    y: DVector<f64>,
    /// The line's solutions before `y` (most recent first), in the same modes.
    prev: Vec<DVector<f64>>,
    /// The rule of [`FITS`] the next point starts by (where the history allows it), and
    /// the points since it was chosen.
    rule: usize,
    since: usize,
    modes: Vec<SpanMode>,
    /// The wheels off the track in `y` (its unknowns' meaning at those wheels).
    off: Vec<bool>,
    lu: Option<JacobianInverse>,
    wheels: u32,
    /// The sinkage scale `y` and `prev` are read in ([`GeneralProblem::sinkage_scale`]): the
    /// line start's, so that the history is not re-read at every point.
    s_ref: f64,
    /// The design `y` solves ([`design_of`]).
    design: Vec<f64>,
    /// Where a wheel on the track is nearly unloaded in `y`: the wheels off the track with
    /// it off too ([`leave_guess`]), the start past where its load passes zero.
    leaving: Option<Vec<bool>>,
}

/// The largest step between a line's consecutive designs ([`distance`]) that the next point
/// starts from the last: beyond it (an unstructured sweep's neighbours) a cold solve is
/// cheaper. Measured on 3000 random designs of vehicle I (weight, width, initial tension,
/// suspension stiffness ±30 %, CG ±0.1 L, k 300–10,000, n 0.3–1.6): 3.6 × the rate of
/// starting each from the last; the structured sweeps (the grid, a line through the
/// lift-offs, a coarse 20 k × 25 CG grid) never step this far.
const FAR: f64 = 0.5;

/// A point's design as numbers a line's steps can be measured in: every field of the
/// track system, the CG offset over L, and k and n (lists and absent fields NaN).
fn design_of(t: &TrackSystem, terrain: Terrain) -> Vec<f64> {
    let l = t.road_wheel_span;
    Field::ALL
        .iter()
        .map(|&f| {
            let v = f.get(t);
            if f == Field::CgOffset {
                v / l
            } else {
                v
            }
        })
        .chain([terrain.k, terrain.n])
        .collect()
}

/// The largest step between two designs ([`design_of`]) in any of their numbers: in the
/// CG offset over L itself, in the logarithm of each other (the numbers that are not both
/// positive left out; a logarithm only where the two differ: along a line most are equal).
fn distance(a: &[f64], b: &[f64]) -> f64 {
    let cg = Field::ALL.iter().position(|&f| f == Field::CgOffset);
    a.iter()
        .zip(b)
        .enumerate()
        .map(|(i, (&x, &y))| {
            if x == y {
                0.0
            } else if Some(i) == cg {
                (x - y).abs()
            } else if x > 0.0 && y > 0.0 {
                (x / y).ln().abs()
            } else {
                f64::NAN
            }
        })
        .filter(|d| d.is_finite())
        .fold(0.0, f64::max)
}

impl Warm {
    /// A line restarting at a solution (no history, no Jacobian).
    fn fresh(sol: &GeneralSolution, wheels: u32, s_ref: f64, design: Vec<f64>) -> Self {
        Warm {
            prev: Vec::new(),
            rule: 0,
            since: 0,
            y: sol.unknowns.clone(),
            modes: sol.modes.clone(),
            off: sol.state.on_track.iter().map(|&o| !o).collect(),
            lu: None,
            wheels,
            s_ref,
            design,
            leaving: leave_guess(&sol.state),
        }
    }
}

/// Point i of a general sweep: its track system (validated), its layout and its terrain.
fn point(inp: &BatchInput, i: usize, exact_wraps: bool) -> Result<(TrackSystem, Layout, Terrain)> {
    point_after(inp, i, exact_wraps, &mut None)
}

/// [`point`] after a point whose track system and layout `known` holds: where the track
/// system is the same (a line along k or n), validated and laid out once (validating one
/// solves its hard-ground geometry).
fn point_after(
    inp: &BatchInput,
    i: usize,
    exact_wraps: bool,
    known: &mut Option<(TrackSystem, Layout)>,
) -> Result<(TrackSystem, Layout, Terrain)> {
    let t = inp.track(i)?;
    let terrain = inp.terrain(i);
    if let Some((_, layout)) = known.as_ref().filter(|(kt, _)| *kt == t) {
        terrain.validate()?;
        return Ok((t, layout.clone(), terrain));
    }
    *known = None;
    t.validate()?;
    terrain.validate()?;
    let layout = Layout::of(&t)?.with_exact_wraps(exact_wraps);
    *known = Some((t.clone(), layout.clone()));
    Ok((t, layout, terrain))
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
                !(n < 1.0 && s.regime == Regime::Valley && s.c < 1e-3 * zs && s.law.is_virgin())
            }
        })
}

/// Where a solution of one problem starts a nearby one (the same track system with a
/// changed pitch moment, terrain or layout, as in the drawbar pull's iteration at a hitch):
/// a line's start with no history behind it.
#[derive(Clone, Debug)]
pub struct NearStart(Warm);

impl NearStart {
    /// The start a solution of `t` on `terrain` gives.
    pub fn of(sol: &GeneralSolution, t: &TrackSystem, terrain: Terrain) -> Self {
        NearStart(Warm::fresh(
            sol,
            t.road_wheels,
            sinkage_scale(t, terrain),
            Vec::new(),
        ))
    }
}

/// Solve from a nearby problem's solution (Newton from it; past a wheel's lift-off from
/// the start just past it), cold where that fails: the same solution as a cold solve, to
/// its tolerance, at the cost of a few iterations.
pub fn solve_general_near(
    t: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
    near: &NearStart,
) -> Result<GeneralSolution> {
    t.validate()?;
    solve_warm(t, layout, terrain, Some(near.0.clone())).map(|(sol, _)| sol)
}

/// One point from its line's previous solution; cold where that fails (`t` validated).
fn solve_warm(
    t: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
    warm: Option<Warm>,
) -> Result<(GeneralSolution, Warm)> {
    let (sol, next) = solve_warm_any(t, layout, terrain, warm)?;
    let sol = settle(t, layout, terrain, sol)?;
    // a wheel switched on or off the track: its unknown means another thing now
    let next = if sol
        .state
        .on_track
        .iter()
        .zip(&next.off)
        .any(|(&on, &off)| on == off)
    {
        Warm::fresh(&sol, next.wheels, next.s_ref, next.design)
    } else {
        next
    };
    Ok((sol, next))
}

fn solve_warm_any(
    t: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
    warm: Option<Warm>,
) -> Result<(GeneralSolution, Warm)> {
    let wheels = t.road_wheels;
    let design = design_of(t, terrain);
    let near = |w: &Warm| w.wheels == wheels && distance(&w.design, &design) <= FAR;
    if let Some(w) = warm.filter(near) {
        let p = GeneralProblem::of_valid(t, layout.clone(), terrain)?.with_off(&w.off);
        let s_ref = p.sinkage_scale();
        // polynomial extrapolation in the point index through the last solutions (kept in
        // the sinkage scale of the line's start), read in this point's scale
        // (the rules compared every RECHOOSE points: between, the chosen one alone)
        let fits = if w.since + 1 >= RECHOOSE {
            fit_predictions(&w.y, &w.prev)
        } else {
            Vec::new()
        };
        let mut guess = match fits.iter().find(|(i, _)| *i == w.rule) {
            Some((_, g)) => g.clone(),
            None => extrapolate(&w.y, &w.prev, w.rule),
        };
        p.rescale_sinkage(&mut guess, w.s_ref);
        let (out, lu) = p.newton_lu(guess.clone(), &w.modes, 20, w.lu);
        let sol = out
            .ok()
            .map(|c| GeneralSolution::direct(c, w.modes.clone()));
        if let Some(sol) = sol.filter(|s| consistent(s, terrain.n)) {
            let mut prev = w.prev;
            prev.insert(0, w.y);
            prev.truncate(HISTORY - 1);
            // the line's history keeps the root the chord step from this solution points to
            // (the carried inverse on its residuals, no evaluation): a polished solution is
            // still off by its residual, ~10⁻¹⁴, which the extrapolation amplifies ~12 ×
            let mut y = sol.unknowns.clone();
            if let Some(d) = lu.as_ref().and_then(|inv| inv.apply(&sol.state.f)) {
                y -= d;
            }
            rescale_sinkages(&mut y, wheels as usize, s_ref, w.s_ref);
            // the fit that would have predicted this point best starts the next
            let (rule, since) = fits
                .iter()
                .map(|(i, g)| (i, (g - &y).amax()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map_or((w.rule, w.since + 1), |(&i, _)| (i, 0));
            let next = Warm {
                prev,
                rule,
                since,
                y,
                modes: sol.modes.clone(),
                off: w.off,
                lu,
                wheels,
                s_ref: w.s_ref,
                design,
                leaving: leave_guess(&sol.state),
            };
            return Ok((sol, next));
        }
        // from the previous solution; past a wheel's lift-off (n < 1: a corner Newton cannot
        // cross), from the start just past it
        let mut last = w.y.clone();
        p.rescale_sinkage(&mut last, w.s_ref);
        let again = p
            .run(last.clone(), w.modes.clone(), 30)
            .map(|out| (out, None))
            .or_else(
                |e| match p.lift_guess(&guess, &w.modes, crate::general::LIFT_NEAR) {
                    Some((yl, ml)) => p.run(yl, ml, 30).map(|out| (out, None)),
                    None => Err(e),
                },
            )
            .or_else(|e| match &w.leaving {
                // a wheel nearly unloaded at the last point: from it with the wheel off
                Some(off) => run_off((t, layout.clone(), terrain), off, last, w.modes.clone(), e)
                    .map(|(out, q)| (out, Some(q))),
                None => Err(e),
            });
        // (a wheel run off the track that the track would cut there has not left it: the
        // cold solve follows)
        let again = again
            .ok()
            .filter(|((_, st, _, _), q)| q.is_none() || !needs_switch(t, st));
        if let Some(((y, st, it, modes), q)) = again {
            let sol = q.as_ref().unwrap_or(&p).finish(st, y, modes, it, 0);
            let next = Warm::fresh(&sol, wheels, s_ref, design);
            return Ok((sol, next));
        }
    }
    let sol = solve_general(t, layout, terrain)?;
    let s_ref = sinkage_scale(t, terrain);
    let next = Warm::fresh(&sol, wheels, s_ref, design);
    Ok((sol, next))
}

/// The parameters a general sweep's sensitivities are laid out on: [`parameter_names`] of
/// its first point (none where that point is invalid).
pub fn sensitivity_parameters(inp: &BatchInput, exact_wraps: bool) -> Vec<String> {
    match inp.len() {
        0 => Vec::new(),
        _ => point(inp, 0, exact_wraps)
            .map(|(t, layout, terrain)| parameter_names(&t, &layout, terrain))
            .unwrap_or_default(),
    }
}

/// Solve every point of `inp` (its geometry and neighbours are the periodic model's choices
/// and are not read; `exact_wraps`: the general model's wrap tension); with
/// `inp.sensitivities`, each converged point also carries the derivatives of
/// [`GENERAL_SENS_OUTPUTS`] with respect to the base track system's parameters
/// ([`parameter_names`] of the first point: NaN where a parameter does not enter a point, or
/// where its perturbed solves fail). Results in the batch's order. Fails only where the
/// inputs do not have one length.
pub fn solve_general_batch(
    inp: &BatchInput,
    exact_wraps: bool,
) -> Result<Vec<PointResult<GeneralOutputs>>> {
    solve_general_batch_with(inp, exact_wraps, None)
}

/// [`solve_general_batch`] under the terrain's memory (`memory`: its parameters and the
/// number of passes; None: the static law): each point solved pass by pass, each pass over
/// the history the one before left and started from the same pass of the line's previous
/// point; the last pass's outputs, with the multi-pass coefficient.
pub fn solve_general_batch_with(
    inp: &BatchInput,
    exact_wraps: bool,
    memory: Option<(Memory, usize)>,
) -> Result<Vec<PointResult<GeneralOutputs>>> {
    let len = inp.checked_len()?;
    let passes = memory.map_or(1, |(_, p)| p.max(1));
    let base_params = if inp.sensitivities {
        sensitivity_parameters(inp, exact_wraps)
    } else {
        Vec::new()
    };
    let sensitivities = |t: &TrackSystem, layout: &Layout, terrain: Terrain| {
        let nout = GENERAL_SENS_OUTPUTS.len();
        let mut m = DMatrix::from_element(nout, base_params.len(), f64::NAN);
        if let Ok(s) = point_sensitivity(t, layout, terrain) {
            for (j, name) in base_params.iter().enumerate() {
                if let Some(jj) = s.params.iter().position(|q| q == name) {
                    for i in 0..nout {
                        m[(i, j)] = s.derivative[i * s.params.len() + jj];
                    }
                }
            }
        }
        Box::new(m)
    };
    let lines: Vec<usize> = (0..len).step_by(GENERAL_LINE).collect();
    let per_line: Vec<Vec<PointResult<GeneralOutputs>>> = lines
        .par_iter()
        .map(|&lo| {
            let hi = (lo + GENERAL_LINE).min(len);
            let mut warm: Vec<Option<Warm>> = vec![None; passes];
            let mut known = None;
            (lo..hi)
                .map(|i| {
                    let at = point_after(inp, i, exact_wraps, &mut known);
                    let solved = at.and_then(|(t, mut layout, terrain)| {
                        let mut prior = 0.0;
                        let mut first = f64::NAN;
                        let mut out = None;
                        for w in warm.iter_mut() {
                            layout.memory = memory.map(|(m, _)| Memory { prior, ..m });
                            let (sol, next) = solve_warm(&t, &layout, terrain, w.take())?;
                            *w = Some(next);
                            let o = GeneralOutputs::new(&t, &layout, terrain, &sol);
                            prior = o.max_terrain_sinkage;
                            if first.is_nan() {
                                first = o.compaction_resistance;
                            }
                            out = Some(o);
                        }
                        let mut o = out.expect("at least one pass");
                        if memory.is_some() {
                            o.multipass_coefficient = o.compaction_resistance / first;
                        }
                        let sens = inp
                            .sensitivities
                            .then(|| sensitivities(&t, &layout, terrain));
                        Ok((o, sens))
                    });
                    match solved {
                        Ok((o, sens)) => PointResult::Ok(o, sens),
                        Err(e) => {
                            warm.iter_mut().for_each(|w| *w = None);
                            PointResult::Failed(e)
                        }
                    }
                })
                .collect()
        })
        .collect();
    Ok(per_line.into_iter().flatten().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A line whose track system changes mid-way (an invalid one among valid ones, then
    /// the first again) answers each point as a cold solve of its own design would: the
    /// validated track system and layout a line keeps are reused only for the same design.
    #[test]
    fn a_line_reuses_a_validated_design_only_for_the_same_design() {
        let base = crate::presets::paper_vehicle("I").unwrap();
        // (the CG offset enters the layout: a layout kept past a change would misplace it)
        let cg = [0.0, 0.0, 5.0, 0.0, 0.3];
        let k = [2000.0, 2100.0, 2200.0, 2300.0, 2400.0];
        let input = BatchInput {
            base: &base,
            overrides: vec![(Field::CgOffset, &cg[..])],
            k: &k,
            n: &[1.0],
            geometry: crate::params::Geometry::Exact,
            sensitivities: false,
            neighbours: false,
            index: None,
        };
        let out = solve_general_batch(&input, false).unwrap();
        for (i, res) in out.iter().enumerate() {
            let t = TrackSystem {
                cg_offset: cg[i],
                ..base.clone()
            };
            let terrain = Terrain { k: k[i], n: 1.0 };
            match (res, i) {
                (PointResult::Failed(e), 2) => assert!(e.to_string().contains("cg_offset"), "{e}"),
                (PointResult::Ok(o, _), _) => {
                    let layout = Layout::of(&t).unwrap();
                    let cold = solve_general(&t, &layout, terrain).unwrap();
                    let want = GeneralOutputs::new(&t, &layout, terrain, &cold);
                    assert!((o.mmp - want.mmp).abs() <= 1e-12 * want.mmp, "point {i}");
                    assert!(
                        (o.sinkage - want.sinkage).abs() <= 1e-12 * want.sinkage,
                        "point {i}"
                    );
                }
                _ => panic!("point {i}: {res:?}"),
            }
        }
    }

    /// The extrapolation reproduces polynomials up to its degree exactly (and only those).
    #[test]
    fn extrapolation_is_exact_for_polynomials_of_its_degree() {
        for d in 0..=EXTRAPOLATION_DEGREE {
            let f = |x: f64, p: i32| DVector::from_vec(vec![x.powi(p), 1.0 + 2.0 * x.powi(p)]);
            // the newest is x = 0, the ones before x = -1, -2, ...; the next is x = 1
            let prev: Vec<_> = (1..=d).map(|i| f(-(i as f64), d as i32)).collect();
            let got = extrapolate(&f(0.0, d as i32), &prev, 0);
            assert!((got - f(1.0, d as i32)).amax() < 1e-9, "degree {d}");
            if d > 0 {
                let q = |x: f64| DVector::from_vec(vec![x.powi(d as i32 + 1)]);
                let prev: Vec<_> = (1..=d).map(|i| q(-(i as f64))).collect();
                assert!(
                    (extrapolate(&q(0.0), &prev, 0) - q(1.0)).amax() > 1e-3,
                    "degree {d}"
                );
            }
        }
        // with each fit's history: polynomials of the fit's degree exactly, not one above,
        // and noisy data with the fit's smaller amplification of the noise
        for (rule, &(d, w)) in FITS.iter().enumerate() {
            let line = |x: f64, p: i32| DVector::from_vec(vec![x.powi(p) / 10f64.powi(p)]);
            let prev = |p: i32| (1..w).map(|i| line(-(i as f64), p)).collect::<Vec<_>>();
            let got = extrapolate(&line(0.0, d as i32), &prev(d as i32), rule);
            assert!((got - line(1.0, d as i32)).amax() < 1e-9, "{d} {w}");
            let got = extrapolate(&line(0.0, d as i32 + 1), &prev(d as i32 + 1), rule);
            assert!((got - line(1.0, d as i32 + 1)).amax() > 1e-9, "{d} {w}");
            // the fits' predictions are the rules'
            let all = fit_predictions(&line(0.0, d as i32), &prev(d as i32));
            let mine = all.iter().find(|(i, _)| *i == rule).unwrap();
            assert!((&mine.1 - line(1.0, d as i32)).amax() < 1e-9);
        }
        let noise = |i: usize| DVector::from_vec(vec![if i % 2 == 0 { 1.0 } else { -1.0 }]);
        let prev: Vec<_> = (1..FITS[0].1).map(noise).collect();
        let amplified = extrapolate(&noise(0), &prev, 0).amax();
        assert!(amplified < 12.0, "{amplified}");
        assert!(extrapolate(&noise(0), &prev[..EXTRAPOLATION_DEGREE], 0).amax() > 30.0);
    }
}
