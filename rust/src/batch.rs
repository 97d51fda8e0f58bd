//! Many solves at once (parametric sweeps): every point is a track system (a base with
//! some fields overridden per point) on a terrain (k, n). Points are cut into fixed lines
//! of [`LINE`] consecutive points, solved in parallel with rayon; inside a line each point
//! starts from its predecessor's solution (a warm start), falling back to the cold solve.
//! Because the lines do not depend on the thread count or on how a caller chunks the
//! index range (chunks of whole lines), results are the same bit for bit either way.

use crate::error::Error;
use crate::outputs::Outputs;
use crate::params::{Geometry, Terrain, TrackSystem};
use crate::predictor::{LocalLinear, Predictor};
use crate::section::Accuracy;
use crate::solve::{solve_from_budget, Problem, State};
use rayon::prelude::*;

/// Points per line (warm-start chain). Callers chunking a sweep must use multiples of it.
pub const LINE: usize = 128;

/// The line of an unstructured sweep (`neighbours`: points in a Morton order): longer,
/// since each line's local model starts empty and needs dim + 2 solutions before it
/// predicts (the first points of a line cost 4.3–5.5 iterations against 3.4 after).
pub const NEIGHBOUR_LINE: usize = 4 * LINE;

/// The line of a general sweep: longer, since each line's first point is a cold solve (~10
/// Newton iterations of ~0.1·10⁶ instructions each) and its next ones extrapolate from a
/// short history (the fits need 12–28 solutions); on 24 cg_offset × 1000 k (vehicle I) 8.7 %
/// fewer instructions than lines of [`LINE`].
pub const GENERAL_LINE: usize = 4 * LINE;

/// Per-point status of a batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Status {
    Converged = 0,
    InvalidInput = 1,
    NotConverged = 2,
    /// The design leaves the model ([`Error::OutsideModel`]).
    OutsideModel = 3,
}

impl Status {
    /// The status of a point that failed with `e`.
    pub fn of(e: &Error) -> Status {
        match e {
            Error::InvalidParameter { .. } => Status::InvalidInput,
            Error::NoConvergence { .. } => Status::NotConverged,
            Error::OutsideModel { .. } => Status::OutsideModel,
        }
    }
}

pub use crate::params::Field;

/// The points of a batch: per-point values have length P; length 1 broadcasts.
pub struct BatchInput<'a> {
    pub base: &'a TrackSystem,
    pub overrides: Vec<(Field, &'a [f64])>,
    pub k: &'a [f64],
    pub n: &'a [f64],
    pub geometry: Geometry,
    /// Also the derivatives of the outputs with respect to the parameters of the base
    /// track system (see [`crate::sensitivity`]), per point.
    pub sensitivities: bool,
    /// The points are neighbours in the input space (an unstructured sweep in a Morton
    /// order), not a line: each starts from the previous solution only, with a short
    /// budget, instead of from an extrapolation along the line.
    pub neighbours: bool,
    /// Point i of the batch is entry `index[i]` of the per-point inputs (None: entry i):
    /// the inputs can then be a whole sweep's and the batch a chunk of its solve order,
    /// read in place instead of gathered first.
    pub index: Option<&'a [usize]>,
}

impl BatchInput<'_> {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.index.map_or_else(|| self.inputs_len(), |ix| ix.len())
    }

    /// The per-point inputs' common length (the longest).
    fn inputs_len(&self) -> usize {
        let mut p = self.k.len().max(self.n.len());
        for (_, v) in &self.overrides {
            p = p.max(v.len());
        }
        p
    }

    /// Check that every per-point input has one common length or length 1, and that the
    /// index (if any) stays within it; the number of points.
    pub fn checked_len(&self) -> Result<usize, Error> {
        let len = self.inputs_len();
        let inputs = [("k", self.k.len()), ("n", self.n.len())]
            .into_iter()
            .chain(self.overrides.iter().map(|(f, v)| (f.name(), v.len())));
        for (name, l) in inputs {
            if l != len && l != 1 {
                return Err(Error::invalid(
                    name,
                    format!("{l} values"),
                    &format!("{len} values or 1"),
                ));
            }
        }
        if let Some(ix) = self.index {
            if let Some(&bad) = ix.iter().find(|&&i| i >= len) {
                return Err(Error::invalid(
                    "index",
                    bad,
                    &format!("integers in [0, {len}) (the inputs' length)"),
                ));
            }
        }
        Ok(self.len())
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Point i's value of a per-point input (through the index; a length-1 input is every
    /// point's).
    #[inline]
    fn at(&self, v: &[f64], i: usize) -> f64 {
        if v.len() == 1 {
            v[0]
        } else {
            v[self.index.map_or(i, |ix| ix[i])]
        }
    }

    /// The track system of point i (the base with its overrides).
    pub fn track(&self, i: usize) -> Result<TrackSystem, Error> {
        let mut t = self.base.clone();
        for (f, v) in &self.overrides {
            f.apply(&mut t, self.at(v, i))?;
        }
        Ok(t)
    }

    /// The inputs that change from point to point, as the local model of an unstructured
    /// sweep sees them: n, ln k and the overridden fields.
    fn features(&self, i: usize, out: &mut Vec<f64>) {
        out.clear();
        out.push(self.at(self.n, i));
        out.push(self.at(self.k, i).ln());
        out.extend(self.overrides.iter().map(|(_, v)| self.at(v, i)));
    }

    /// The terrain of point i.
    pub fn terrain(&self, i: usize) -> Terrain {
        Terrain {
            k: self.at(self.k, i),
            n: self.at(self.n, i),
        }
    }
}

/// An order of unstructured points (several inputs different from point to point) along a
/// Morton (Z-order) curve over their inputs, `columns[0]` the most significant: each input
/// scaled to its range over the points (its finite values; a value that is not finite counts
/// as the lowest, and its point is refused when it is solved), quantized, the bits
/// interleaved. Points are sorted by their codes, ties by position, so neighbours in the
/// order are neighbours in the input space and the order depends on the set of points (up
/// to ties: points within one quantum of each other in every input).
///
/// `weights[i]` (1 where missing or zero) is how many bits column i gives to each round of
/// the interleaving: a column of weight 2 is resolved twice as finely (in bits) as one of
/// weight 1 over the same stretch of the curve, so consecutive points are closer in it. The
/// rounds fill up to 63 bits, a column at most 16 (beyond 63 bits a round, the last columns
/// are left out of the code).
pub fn morton_order(columns: &[&[f64]], weights: &[usize]) -> Vec<usize> {
    let m = columns.first().map_or(0, |c| c.len());
    let w: Vec<usize> = (0..columns.len())
        .map(|i| weights.get(i).copied().unwrap_or(1).clamp(1, 16))
        .collect();
    let per_round: usize = w.iter().sum::<usize>().max(1);
    // (no column beyond 16 bits: the rounds stop where the heaviest column has them)
    let rounds = (63 / per_round)
        .min(16 / w.iter().max().copied().unwrap_or(1))
        .max(1);
    let mut code = vec![0u64; m];
    // the columns after i take the lower positions of each round
    let mut offset = per_round;
    for (i, c) in columns.iter().enumerate() {
        offset -= w[i];
        let bits = w[i] * rounds;
        let levels = 1u64 << bits;
        // bit j of a level (0 the least significant) goes to round j / w (from the bottom),
        // place j % w of the column's share of it
        let place = |j: usize| (j / w[i]) * per_round + offset + j % w[i];
        let table: Vec<u64> = (0..levels)
            .map(|v| {
                (0..bits)
                    .filter(|&j| place(j) < 64)
                    .fold(0, |acc, j| acc | (((v >> j) & 1) << place(j)))
            })
            .collect();
        let (lo, hi) = c
            .par_iter()
            .filter(|v| v.is_finite())
            .fold(
                || (f64::INFINITY, f64::NEG_INFINITY),
                |(lo, hi), &v| (lo.min(v), hi.max(v)),
            )
            .reduce(
                || (f64::INFINITY, f64::NEG_INFINITY),
                |a, b| (a.0.min(b.0), a.1.max(b.1)),
            );
        let scale = if hi > lo {
            (levels - 1) as f64 / (hi - lo)
        } else {
            0.0
        };
        code.par_iter_mut()
            .zip(c.par_iter())
            .with_min_len(1 << 14)
            .for_each(|(code, &v)| {
                // (truncation, as the level of the value's quantum; not finite: level 0)
                let q = if v.is_finite() {
                    (((v - lo) * scale) as u64).min(levels - 1)
                } else {
                    0
                };
                *code |= table[q as usize];
            });
    }
    // (code, position) pairs sorted in place: contiguous, where sorting positions by their
    // codes would look each code up at random
    let mut keyed: Vec<(u64, usize)> = code.into_iter().zip(0..m).collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, j)| j).collect()
}

/// One point's outcome (the outputs held in place: a batch's results are one allocation,
/// not one a point).
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub enum PointResult<O = Outputs> {
    /// The point's outputs (a periodic point's sensitivities where asked for).
    Ok(O, Option<Box<nalgebra::DMatrix<f64>>>),
    /// The point's error: its status is [`Status::of`] it.
    Failed(Error),
}

impl<O> PointResult<O> {
    pub fn status(&self) -> Status {
        match self {
            PointResult::Ok(..) => Status::Converged,
            PointResult::Failed(e) => Status::of(e),
        }
    }
}

/// Solve the points `range` of a line, each result written to its slot of `out` (as long
/// as the range).
fn solve_line(input: &BatchInput, range: std::ops::Range<usize>, out: &mut [PointResult]) {
    assert_eq!(out.len(), range.len(), "a slot for each point of the line");
    if let Some(index) = input.index {
        // the line's inputs gathered first: in a tight loop many loads are in flight at
        // once, where read point by point between solves each would miss the cache alone
        // (on 1e6 random designs: ~4 % of the solve time)
        let ix = &index[range];
        let pick = |v: &[f64]| -> Vec<f64> {
            if v.len() == 1 {
                v.to_vec()
            } else {
                ix.iter().map(|&i| v[i]).collect()
            }
        };
        let (k, n) = (pick(input.k), pick(input.n));
        let fields: Vec<(Field, Vec<f64>)> =
            input.overrides.iter().map(|(f, v)| (*f, pick(v))).collect();
        let line = BatchInput {
            overrides: fields.iter().map(|(f, v)| (*f, &v[..])).collect(),
            k: &k,
            n: &n,
            index: None,
            ..*input
        };
        return solve_line(&line, 0..ix.len(), out);
    }
    let first = range.start;
    // the unknowns of the last solutions of the line, reset at a failure or when the
    // shape variable changes meaning (n crossing 1)
    let mut prev = Predictor::default();
    let mut local = LocalLinear::new(2 + input.overrides.len());
    // the last solution's state: the suspension geometry of a point's first evaluation
    // starts from its
    let mut last: Option<State> = None;
    let mut x = Vec::with_capacity(2 + input.overrides.len());
    let base_params = if input.sensitivities {
        crate::sensitivity::parameters(input.base)
    } else {
        Vec::new()
    };
    // sweeps over terrains alone share one problem set-up (validation, hard ground)
    let mut shared = if input.overrides.is_empty() {
        let first = input.terrain(range.start);
        Some(Problem::new(input.base, first, input.geometry))
    } else {
        None
    };
    for i in range {
        let terrain = input.terrain(i);
        if input.neighbours {
            input.features(i, &mut x);
        }
        let mut near = Near {
            prev: &mut prev,
            local: &mut local,
            x: &x,
            last: &mut last,
        };
        let result = match &mut shared {
            Some(Ok(p)) => match p.set_terrain(terrain) {
                Ok(()) => solve_point(input, p, &mut near, &base_params),
                Err(e) => PointResult::Failed(e),
            },
            Some(Err(_)) => {
                // the base track system or the first terrain is invalid: judge each point
                match Problem::new(input.base, terrain, input.geometry) {
                    Ok(p) => solve_point(input, &p, &mut near, &base_params),
                    Err(e) => PointResult::Failed(e),
                }
            }
            None => match input.track(i) {
                Ok(t) => match Problem::new(&t, terrain, input.geometry) {
                    Ok(p) => solve_point(input, &p, &mut near, &base_params),
                    Err(e) => PointResult::Failed(e),
                },
                Err(e) => PointResult::Failed(e),
            },
        };
        if !matches!(result, PointResult::Ok(..)) {
            prev.clear();
            local.clear();
            last = None;
        }
        out[i - first] = result;
    }
}

/// What a point of a line starts from: the line's predictor, and for neighbours (an
/// unstructured sweep) the local linear model with the point's inputs.
struct Near<'a> {
    prev: &'a mut Predictor,
    local: &'a mut LocalLinear,
    x: &'a [f64],
    last: &'a mut Option<State>,
}

/// Solve one point of a line from the predictor's starts, and record its solution.
fn solve_point(
    input: &BatchInput,
    p: &Problem,
    near: &mut Near,
    base_params: &[crate::sensitivity::Param],
) -> PointResult {
    let liftoff = p.liftoff_capable();
    let prev = &mut *near.prev;
    if liftoff != prev.liftoff {
        prev.clear();
        near.local.clear();
    }
    let result = if input.neighbours {
        // the local model's prediction, then the previous solution, each for a few
        // iterations, then the generic starts
        // (on the stack: at most two)
        let mut starts = [crate::solve::Start {
            y: Default::default(),
        }; 2];
        let mut given = 0;
        for s in [near.local.predict_reusing(near.x), prev.last_start()]
            .into_iter()
            .flatten()
        {
            starts[given] = s;
            given += 1;
        }
        let rough = Accuracy::relative(Accuracy::COARSEST);
        solve_from_budget(p, &starts[..given], 8, rough, near.last.as_ref())
    } else {
        solve_from_budget(p, &prev.starts(), 15, Accuracy::FULL, near.last.as_ref())
    };
    match result {
        Ok(sol) => {
            prev.liftoff = liftoff;
            if input.neighbours {
                prev.push_last(sol.unknowns);
                near.local.push(near.x, sol.unknowns);
            } else {
                prev.push(sol.unknowns);
            }
            let outputs = Outputs::new(p.track, p.terrain, &sol);
            // the state seeds the next point's geometry (moved, copied only where the
            // sensitivities take the solution)
            let sens = if input.sensitivities {
                *near.last = Some(sol.state.clone());
                Some(Box::new(point_sensitivities(base_params, p, sol)))
            } else {
                *near.last = Some(sol.state);
                None
            };
            PointResult::Ok(outputs, sens)
        }
        Err(e) => PointResult::Failed(e),
    }
}

/// The derivative matrix of one point laid out on the base track system's parameters
/// (NaN where a parameter does not enter this point, e.g. an infinite stiffness).
fn point_sensitivities(
    base_params: &[crate::sensitivity::Param],
    p: &Problem,
    sol: crate::solve::Solution,
) -> nalgebra::DMatrix<f64> {
    let nout = crate::sensitivity::SENS_OUTPUTS.len();
    let mut m = nalgebra::DMatrix::from_element(nout, base_params.len(), f64::NAN);
    if let Ok(s) = crate::sensitivity::sensitivity_at(p, sol, false) {
        for (j, bp) in base_params.iter().enumerate() {
            if let Some(jj) = s.params.iter().position(|q| q == bp) {
                for i in 0..nout {
                    m[(i, j)] = s.derivative[(i, jj)];
                }
            }
        }
    }
    m
}

/// Solve every point; `pool` runs the lines (None: rayon's global pool, which respects
/// RAYON_NUM_THREADS).
///
/// Fails only when the inputs do not have one common length (see [`BatchInput::checked_len`]).
pub fn solve_batch(
    input: &BatchInput,
    pool: Option<&rayon::ThreadPool>,
) -> Result<Vec<PointResult>, Error> {
    let p = input.checked_len()?;
    let line = if input.neighbours {
        NEIGHBOUR_LINE
    } else {
        LINE
    };
    // the results written in place, line by line: one allocation for the batch, no copy
    // (each slot starts as an empty failure, which allocates nothing)
    let mut results: Vec<PointResult> = std::iter::repeat_with(|| {
        PointResult::Failed(Error::NoConvergence {
            iterations: 0,
            residual: f64::NAN,
            reason: String::new(),
        })
    })
    .take(p)
    .collect();
    let slots = &mut results[..];
    let run = |slots: &mut [PointResult]| {
        slots
            .par_chunks_mut(line)
            .enumerate()
            .with_max_len(1)
            .for_each(|(j, out)| solve_line(input, j * line..j * line + out.len(), out));
    };
    // one thread (this pool's, or the global one's: RAYON_NUM_THREADS=1), or one line: on
    // the caller's, which saves handing the work to a pool thread and waiting for it to
    // wake (tens of µs: most of a one-point sweep); the lines are independent, so the
    // results are the same
    let threads = pool.map_or_else(rayon::current_num_threads, |p| p.current_num_threads());
    if threads == 1 || p <= line {
        for (j, out) in slots.chunks_mut(line).enumerate() {
            solve_line(input, j * line..j * line + out.len(), out);
        }
    } else {
        match pool {
            Some(pool) => pool.install(|| run(slots)),
            None => run(slots),
        }
    }
    Ok(results)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::paper_vehicle;

    #[test]
    fn batch_matches_single_solves_and_marks_bad_points() {
        let t = paper_vehicle("IV").unwrap();
        let ks: Vec<f64> = (0..70).map(|i| 300.0 * 1.06f64.powi(i)).collect();
        let mut ns = vec![1.0; 70];
        ns[5] = -1.0; // invalid
        ns[40] = 0.6;
        let input = BatchInput {
            base: &t,
            overrides: vec![],
            k: &ks,
            n: &ns,
            geometry: Geometry::Exact,
            sensitivities: false,
            neighbours: false,
            index: None,
        };
        let out = solve_batch(&input, None).unwrap();
        assert_eq!(out.len(), 70);
        assert_eq!(out[5].status(), Status::InvalidInput);
        for (i, r) in out.iter().enumerate() {
            if i == 5 {
                continue;
            }
            let PointResult::Ok(o, _) = r else {
                panic!("{i}: {r:?}")
            };
            let single =
                crate::solve::solve(&t, Terrain { k: ks[i], n: ns[i] }, Geometry::Exact).unwrap();
            let so = Outputs::new(&t, Terrain { k: ks[i], n: ns[i] }, &single);
            assert!(
                (o.mmp / so.mmp - 1.0).abs() < 1e-12,
                "{i}: {} vs {}",
                o.mmp,
                so.mmp
            );
            assert!((o.sinkage / so.sinkage - 1.0).abs() < 1e-12);
            assert!((o.track_tension / so.track_tension - 1.0).abs() < 1e-12);
        }
    }

    /// A terrain-only sweep whose first terrain is invalid still solves the other points,
    /// and an invalid track system marks every point.
    #[test]
    fn shared_setup_handles_invalid_points() {
        let t = paper_vehicle("I").unwrap();
        let ks = [-5.0, 1000.0, 2000.0, f64::NAN, 3000.0];
        let input = BatchInput {
            base: &t,
            overrides: vec![],
            k: &ks,
            n: &[1.0],
            geometry: Geometry::Exact,
            sensitivities: false,
            neighbours: false,
            index: None,
        };
        let st: Vec<Status> = solve_batch(&input, None)
            .unwrap()
            .iter()
            .map(PointResult::status)
            .collect();
        use Status::*;
        assert_eq!(
            st,
            [InvalidInput, Converged, Converged, InvalidInput, Converged]
        );
        let mut bad = t.clone();
        bad.weight = -1.0;
        let input = BatchInput {
            base: &bad,
            ..input
        };
        let out = solve_batch(&input, None).unwrap();
        for r in &out {
            match r {
                PointResult::Failed(e @ Error::InvalidParameter { .. }) => {
                    assert!(e.to_string().contains("weight"), "{e}")
                }
                other => panic!("{other:?}"),
            }
        }
    }

    /// The Morton order: the most significant input decides first, the next breaks its
    /// ties, equal codes keep their positions; inputs that are not finite count as the
    /// lowest; any permutation of the points gives the same points in the same order.
    #[test]
    fn morton_order_follows_the_inputs() {
        let a = [0.9, 0.1, 0.5, 0.1, f64::NAN, 0.5];
        let b = [0.0, 1.0, 0.0, 0.0, 0.5, 2.0];
        let order = morton_order(&[&a, &b], &[]);
        // codes: a's bit above b's at every level; NaN at a's lowest level
        assert_eq!(order.len(), 6);
        let pos = |i: usize| order.iter().position(|&j| j == i).unwrap();
        assert!(pos(3) < pos(1), "{order:?}"); // same a, lower b first
        assert!(
            pos(1) < pos(2) && pos(2) < pos(5) && pos(5) < pos(0),
            "{order:?}"
        );
        assert!(pos(4) < pos(2), "{order:?}");
        let perm = [5, 3, 0, 4, 1, 2];
        let pa: Vec<f64> = perm.iter().map(|&i| a[i]).collect();
        let pb: Vec<f64> = perm.iter().map(|&i| b[i]).collect();
        let again: Vec<usize> = morton_order(&[&pa, &pb], &[])
            .iter()
            .map(|&j| perm[j])
            .collect();
        assert_eq!(again, order);
        assert!(morton_order(&[], &[]).is_empty());
    }

    /// A column of weight 2 takes two bits of each round: its second bit outranks the
    /// other column's first, where with equal weights the other column's first decides.
    #[test]
    fn morton_weights_resolve_a_column_more_finely() {
        // a: the top two bits 00, 01 (1 is just below half its range) and 11; b: 0 or 1
        let a = [1.0, 0.0, 2.0, 0.0];
        let b = [0.0, 1.0, 0.0, 0.0];
        // equal weights, a's top bit, b's, a's second: (0, 0), (1, 0), (0, 1), (2, 0)
        assert_eq!(morton_order(&[&a, &b], &[1, 1]), vec![3, 0, 1, 2]);
        // a of weight 2: both of a's bits before b's first
        assert_eq!(morton_order(&[&a, &b], &[2, 1]), vec![3, 1, 0, 2]);
        // missing weights are 1; an absurd round (beyond 63 bits) still orders, no panic
        assert_eq!(morton_order(&[&a, &b], &[1]), morton_order(&[&a, &b], &[]));
        let many: Vec<&[f64]> = (0..40).map(|_| &a[..]).collect();
        assert_eq!(morton_order(&many, &[2; 40]).len(), 4);
    }

    /// A batch read through an index gives the bits of the batch over the inputs gathered
    /// at it (a neighbour sweep and a line sweep alike); an entry out of range is refused
    /// by name, not read.
    #[test]
    fn an_index_reads_the_inputs_in_place() {
        let t = paper_vehicle("I").unwrap();
        let m = 700;
        let k: Vec<f64> = (0..m)
            .map(|i| 400.0 + 13.0 * ((i * 37) % m) as f64)
            .collect();
        let n: Vec<f64> = (0..m)
            .map(|i| 0.5 + 0.001 * ((i * 53) % m) as f64)
            .collect();
        let w: Vec<f64> = (0..m)
            .map(|i| 480.0 + 0.1 * ((i * 91) % m) as f64)
            .collect();
        let index: Vec<usize> = (0..m).map(|i| (i * 241) % m).rev().take(600).collect();
        let gather = |v: &[f64]| index.iter().map(|&i| v[i]).collect::<Vec<f64>>();
        let (gk, gn, gw) = (gather(&k), gather(&n), gather(&w));
        // the batch of vehicle I at weights w on terrains (k, n), read through `index`
        fn through<'a>(
            t: &'a TrackSystem,
            [w, k, n]: [&'a [f64]; 3],
            neighbours: bool,
            index: &'a [usize],
        ) -> BatchInput<'a> {
            BatchInput {
                base: t,
                overrides: vec![(Field::Weight, w)],
                k,
                n,
                geometry: Geometry::Exact,
                sensitivities: false,
                neighbours,
                index: Some(index),
            }
        }
        for neighbours in [true, false] {
            let through = through(&t, [&w, &k, &n], neighbours, &index);
            let gathered = BatchInput {
                overrides: vec![(Field::Weight, &gw)],
                k: &gk,
                n: &gn,
                index: None,
                ..through
            };
            let a = solve_batch(&through, None).unwrap();
            let b = solve_batch(&gathered, None).unwrap();
            assert_eq!(a.len(), 600);
            for (x, y) in a.iter().zip(&b) {
                let (PointResult::Ok(x, _), PointResult::Ok(y, _)) = (x, y) else {
                    panic!("{x:?} {y:?}")
                };
                assert_eq!(x.mmp.to_bits(), y.mmp.to_bits());
                assert_eq!(x.sinkage.to_bits(), y.sinkage.to_bits());
            }
        }
        let bad = [3, m];
        match solve_batch(&through(&t, [&w, &k, &n], true, &bad), None) {
            Err(crate::Error::InvalidParameter { name, .. }) => assert_eq!(name, "index"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn inputs_of_different_lengths_are_refused_not_indexed() {
        let t = paper_vehicle("I").unwrap();
        let input = BatchInput {
            base: &t,
            overrides: vec![(Field::Weight, &[500.0, 510.0, 520.0])],
            k: &[1000.0, 2000.0],
            n: &[1.0],
            geometry: Geometry::Exact,
            sensitivities: false,
            neighbours: false,
            index: None,
        };
        match solve_batch(&input, None) {
            Err(crate::Error::InvalidParameter { name, .. }) => assert_eq!(name, "k"),
            other => panic!("{other:?}"),
        }
    }

    /// Five warm-start lines (more than one per thread, so the two pools really run them
    /// in different orders and on different threads): bit-for-bit the same results.
    #[test]
    fn thread_count_does_not_change_results() {
        let t = paper_vehicle("II").unwrap();
        let points = 5 * LINE + 17;
        let ks: Vec<f64> = (0..points).map(|i| 350.0 + 13.0 * i as f64).collect();
        let tw: Vec<f64> = (0..points).map(|i| 20.0 + (i % 7) as f64 * 5.0).collect();
        let input = BatchInput {
            base: &t,
            overrides: vec![(Field::InitialTension, &tw)],
            k: &ks,
            n: &[0.9],
            geometry: Geometry::Exact,
            sensitivities: false,
            neighbours: false,
            index: None,
        };
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let a = solve_batch(&input, Some(&one)).unwrap();
        let b = solve_batch(&input, Some(&two)).unwrap();
        assert_eq!(a.len(), points);
        for (x, y) in a.iter().zip(&b) {
            let (PointResult::Ok(x, _), PointResult::Ok(y, _)) = (x, y) else {
                panic!()
            };
            assert_eq!(x.mmp.to_bits(), y.mmp.to_bits());
            assert_eq!(x.sinkage.to_bits(), y.sinkage.to_bits());
        }
    }
}
