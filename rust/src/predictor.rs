//! Warm starts along a sweep line: the next point's unknowns extrapolated from the line's
//! last solutions (docs/model.md §6, Sweeps).

use crate::solve::Start;
use nalgebra::Vector3;

/// Warm starts along a line: polynomial extrapolation through the last solutions (the
/// unknowns vary smoothly along a sweep). The rules are exact extrapolation of degree p
/// through the last p + 1 solutions (off by O(Δ^{p+1})) and least-squares fits of degree d
/// to the last w > d + 1 (which amplify the round-off in the solutions less: Σ|weights| is
/// 63 for the exact rule of degree 5, 11.7 for the fit of degree 5 to 12 points); the rule
/// that predicted the last point best is used next, then the last point itself.
#[derive(Default)]
pub struct Predictor {
    /// the last solutions, newest last
    hist: Vec<Vector3<f64>>,
    /// the rule to use next (an index into [`rules`])
    rule: Option<usize>,
    /// whether the solutions are on the lift-off branch of the shape unknown (n < 1)
    pub liftoff: bool,
}

/// The weights (oldest first) of the exact polynomial extrapolation of degree `d` (1 to
/// 5) through the last d + 1 equally spaced solutions, for the next one; None beyond.
/// Shared with the general model's sweeps.
pub fn exact_extrapolation(d: usize) -> Option<&'static [f64]> {
    (1..=Predictor::MAX_DEGREE)
        .contains(&d)
        .then(|| rules()[d - 1].as_slice())
}

/// Extrapolation rules: weights on the last m solutions (oldest first) for the next one.
fn rules() -> &'static [Vec<f64>] {
    static RULES: std::sync::OnceLock<Vec<Vec<f64>>> = std::sync::OnceLock::new();
    RULES.get_or_init(|| {
        let mut r: Vec<Vec<f64>> = (1..=Predictor::MAX_DEGREE)
            .map(|p| least_squares_extrapolation(p, p + 1))
            .collect();
        for &(d, w) in Predictor::FITS {
            r.push(least_squares_extrapolation(d, w));
        }
        r
    })
}

/// Weights c_i (i = 0..w, oldest first) such that Σ c_i y_i is the value at the next
/// equally spaced point of the least-squares polynomial of degree d through w points
/// (w = d + 1: the interpolating one); the general model's sweeps take their fits' from it.
/// Built from the points' orthogonal polynomials by the Stieltjes recurrence, which keeps
/// the weights accurate to round-off (the normal equations would lose ~10 digits here).
pub fn least_squares_extrapolation(d: usize, w: usize) -> Vec<f64> {
    assert!(w > d);
    let half = 0.5 * (w as f64 - 1.0);
    // abscissae scaled to [-1, 1]; the target one step beyond the newest
    let xs: Vec<f64> = (0..w).map(|i| (i as f64 - half) / half.max(1.0)).collect();
    let x0 = (w as f64 - half) / half.max(1.0);
    let mut prev = vec![0.0; w];
    let mut cur = vec![1.0; w];
    let (mut prev0, mut cur0) = (0.0, 1.0);
    let mut norm_prev = 1.0;
    let mut c = vec![0.0; w];
    for k in 0..=d {
        let norm: f64 = cur.iter().map(|v| v * v).sum();
        for i in 0..w {
            c[i] += cur[i] * cur0 / norm;
        }
        if k == d {
            break;
        }
        let a: f64 = xs.iter().zip(&cur).map(|(x, v)| x * v * v).sum::<f64>() / norm;
        let b = if k == 0 { 0.0 } else { norm / norm_prev };
        let next: Vec<f64> = (0..w).map(|i| (xs[i] - a) * cur[i] - b * prev[i]).collect();
        let next0 = (x0 - a) * cur0 - b * prev0;
        prev = std::mem::replace(&mut cur, next);
        prev0 = std::mem::replace(&mut cur0, next0);
        norm_prev = norm;
    }
    c
}

impl Predictor {
    const MAX_DEGREE: usize = 5;
    /// least-squares rules (degree, points)
    const FITS: &'static [(usize, usize)] = &[(5, 12), (7, 16)];
    /// the longest history any rule uses
    const HISTORY: usize = 16;

    /// The prediction of rule `j` (None while the history is too short for it).
    fn predict(&self, j: usize) -> Option<Vector3<f64>> {
        let c = &rules()[j];
        let h = &self.hist;
        if h.len() < c.len() {
            return None;
        }
        let tail = &h[h.len() - c.len()..];
        Some(
            tail.iter()
                .zip(c)
                .fold(Vector3::zeros(), |acc, (y, &w)| acc + y * w),
        )
    }

    /// The starts for the next point: the prediction of the chosen rule, then the last
    /// solution itself.
    pub fn starts(&self) -> Vec<Start> {
        let mut starts = Vec::with_capacity(2);
        if let Some(y) = self.rule.and_then(|j| self.predict(j)) {
            starts.push(Start { y });
        }
        if let Some(&y) = self.hist.last() {
            starts.push(Start { y });
        }
        starts
    }

    /// The last solution alone as a start (points that are neighbours, not a line).
    pub fn last_start(&self) -> Option<Start> {
        self.hist.last().map(|&y| Start { y })
    }

    /// Record a solution, and choose the rule that would have predicted it best.
    pub fn push(&mut self, y: Vector3<f64>) {
        let mut best: (f64, Option<usize>) = (f64::INFINITY, None);
        for j in 0..rules().len() {
            if let Some(pred) = self.predict(j) {
                let err = (pred - y).amax();
                if err <= best.0 {
                    best = (err, Some(j));
                }
            }
        }
        // with a single earlier solution: the linear rule
        self.rule = best.1.or((!self.hist.is_empty()).then_some(0));
        if self.hist.len() == Self::HISTORY {
            self.hist.remove(0);
        }
        self.hist.push(y);
    }

    /// Record a solution without choosing a rule (points that are neighbours, not a line:
    /// only [`Predictor::last_start`] is asked for).
    pub fn push_last(&mut self, y: Vector3<f64>) {
        self.rule = None;
        self.hist.clear();
        self.hist.push(y);
    }

    /// Forget the line (after a failure, or where the shape unknown changes meaning).
    pub fn clear(&mut self) {
        self.hist.clear();
        self.rule = None;
    }
}

/// Warm starts for points that are neighbours in the input space but not on a line (an
/// unstructured sweep in a Morton order): the unknowns as a linear function of the
/// inputs, fitted by least squares to the last solutions (a local first-order model:
/// off by O(Δ²) where the previous solution alone is off by O(Δ)). Measured on random
/// designs of vehicle I (4 fields, k, n): the prediction's largest error in the unknowns
/// 0.014 in the median, the previous solution's 0.20.
pub struct LocalLinear {
    /// the inputs' dimension
    dim: usize,
    /// the most solutions kept
    cap: usize,
    /// (inputs less `origin`, unknowns), newest last (inputs beyond `dim` unused)
    hist: std::collections::VecDeque<([f64; LocalLinear::MAX_DIM], Vector3<f64>)>,
    /// the inputs of the first solution since the last clear: the sums below are of the
    /// inputs less it, so that they do not carry the inputs' size (only their spread)
    origin: [f64; LocalLinear::MAX_DIM],
    /// Σ u, Σ y, Σ u uᵀ (lower triangle), Σ u yᵀ over the history (u = x − origin): kept as
    /// solutions come and go, so that a prediction costs O(dim³), not O(history · dim²)
    su: [f64; LocalLinear::MAX_DIM],
    sy: Vector3<f64>,
    suu: [[f64; LocalLinear::MAX_DIM]; LocalLinear::MAX_DIM],
    suy: [Vector3<f64>; LocalLinear::MAX_DIM],
    /// solutions pushed since the last clear, and the slopes of the last fit (the inputs'
    /// scales and the weights) with the count it was made at: see
    /// [`LocalLinear::predict_reusing`]
    pushes: usize,
    slopes: Option<(usize, Slopes)>,
}

/// A fit's slopes: y ≈ ȳ + Σ_j w_j (x_j − x̄_j) s_j (s_j the inverse spread of input j).
#[derive(Debug, Clone, Copy)]
struct Slopes {
    scale: [f64; LocalLinear::MAX_DIM],
    w: [Vector3<f64>; LocalLinear::MAX_DIM],
}

impl LocalLinear {
    /// Solutions after which [`LocalLinear::predict_reusing`] fits the slopes again (in
    /// between, 1–2 of the 12–24 solutions of the history have changed): a fit costs more
    /// than the few iterations a slightly stale slope adds.
    pub const REFIT_EVERY: usize = 3;
    /// The largest input dimension the model is fitted for (beyond it a fit costs more
    /// than the iterations it saves).
    pub const MAX_DIM: usize = 12;

    /// A model over `dim` inputs.
    pub fn new(dim: usize) -> Self {
        let cap = (2 * (dim + 1)).clamp(12, 24);
        const M: usize = LocalLinear::MAX_DIM;
        LocalLinear {
            dim,
            cap,
            hist: std::collections::VecDeque::with_capacity(cap),
            origin: [0.0; M],
            su: [0.0; M],
            sy: Vector3::zeros(),
            suu: [[0.0; M]; M],
            suy: [Vector3::zeros(); M],
            pushes: 0,
            slopes: None,
        }
    }

    /// Add (sign 1) or remove (sign −1) one solution's share of the sums.
    fn accumulate(&mut self, u: &[f64; LocalLinear::MAX_DIM], y: &Vector3<f64>, sign: f64) {
        let d = self.dim.min(Self::MAX_DIM);
        self.sy += y * sign;
        for a in 0..d {
            let ua = sign * u[a];
            self.su[a] += ua;
            self.suy[a] += y * ua;
            for (s, ub) in self.suu[a][..=a].iter_mut().zip(u) {
                *s += ua * ub;
            }
        }
    }

    /// Record a solution at inputs `x`.
    pub fn push(&mut self, x: &[f64], y: Vector3<f64>) {
        if x.len() != self.dim || self.dim > Self::MAX_DIM {
            return;
        }
        if self.hist.is_empty() {
            self.origin[..x.len()].copy_from_slice(x);
        }
        if self.hist.len() == self.cap {
            if let Some((u, yo)) = self.hist.pop_front() {
                self.accumulate(&u, &yo, -1.0);
            }
        }
        let mut u = [0.0; Self::MAX_DIM];
        for (j, v) in x.iter().enumerate() {
            u[j] = v - self.origin[j];
        }
        self.accumulate(&u, &y, 1.0);
        self.hist.push_back((u, y));
        self.pushes += 1;
    }

    /// Forget the history.
    pub fn clear(&mut self) {
        self.slopes = None;
        self.hist.clear();
        self.su = [0.0; Self::MAX_DIM];
        self.sy = Vector3::zeros();
        self.suu = [[0.0; Self::MAX_DIM]; Self::MAX_DIM];
        self.suy = [Vector3::zeros(); Self::MAX_DIM];
    }

    /// The unknowns predicted at inputs `x`: the least-squares plane through the history
    /// (inputs centred and scaled by the history's own spread, a small ridge on the
    /// slopes), None while the history is too short or the fit is not finite.
    pub fn predict(&self, x: &[f64]) -> Option<Start> {
        if !self.ready(x) {
            return None;
        }
        self.slopes_for().and_then(|sl| self.apply(&sl, x))
    }

    /// Whether the model predicts at inputs `x`: of its dimension, with dim + 2 solutions.
    fn ready(&self, x: &[f64]) -> bool {
        let d = self.dim;
        x.len() == d && d <= Self::MAX_DIM && self.hist.len() >= d + 2
    }

    /// [`LocalLinear::predict`], the slopes fitted afresh only every
    /// [`LocalLinear::REFIT_EVERY`] solutions: in between the last fit's slopes about the
    /// history's current means (the intercept always the current one). Deterministic in
    /// the line's solutions, so a sweep's results still do not depend on threads or
    /// chunks.
    pub fn predict_reusing(&mut self, x: &[f64]) -> Option<Start> {
        if !self.ready(x) {
            return None;
        }
        let sl = match self.slopes {
            Some((at, sl)) if self.pushes < at + Self::REFIT_EVERY => sl,
            _ => {
                let sl = self.slopes_for()?;
                self.slopes = Some((self.pushes, sl));
                sl
            }
        };
        self.apply(&sl, x)
    }

    /// The prediction at `x` from slopes: ȳ + Σ_j w_j (x_j − x̄_j) s_j over the history's
    /// current means; None if not finite.
    fn apply(&self, sl: &Slopes, x: &[f64]) -> Option<Start> {
        let mf = self.hist.len() as f64;
        let y = x
            .iter()
            .zip(&self.origin)
            .zip(&self.su)
            .zip(sl.w.iter().zip(&sl.scale))
            .fold(self.sy / mf, |y, (((xj, oj), sj), (wj, cj))| {
                y + wj * ((xj - oj - sj / mf) * cj)
            });
        y.iter().all(|v| v.is_finite()).then_some(Start { y })
    }

    /// The least-squares slopes of the history (the caller checks that it is long enough),
    /// one copy of the fit a dimension: loops of known length, unrolled and unchecked (the
    /// fit costs about half as much as with the dimension a runtime bound).
    fn slopes_for(&self) -> Option<Slopes> {
        macro_rules! by_dim {
            ($($d:literal)*) => {
                match self.dim {
                    $($d => self.fit::<$d>(),)*
                    _ => None,
                }
            };
        }
        by_dim!(1 2 3 4 5 6 7 8 9 10 11 12)
    }

    /// [`LocalLinear::slopes_for`] for D inputs (D = `self.dim`, checked by the caller).
    fn fit<const D: usize>(&self) -> Option<Slopes> {
        let mf = self.hist.len() as f64;
        let mut mean = [0.0; D];
        let mut scale = [0.0; D];
        let ymean = self.sy / mf;
        for j in 0..D {
            mean[j] = self.su[j] / mf;
            // the centred variance; below the round-off of the sums the input does not
            // vary in the history and gets no slope
            let second = self.suu[j][j] / mf;
            let var = second - mean[j] * mean[j];
            scale[j] = if var > 1e-12 * second && var > 0.0 {
                1.0 / var.sqrt()
            } else {
                0.0
            };
        }
        // normal equations of the centred, scaled problem (slopes only: the intercept is
        // the mean), ridge 1e-8 on the unit-variance columns
        let mut g = [[0.0; D]; D];
        let mut w = [Vector3::zeros(); D];
        for a in 0..D {
            w[a] = (self.suy[a] - ymean * self.su[a]) * scale[a];
            for b in 0..=a {
                g[a][b] = (self.suu[a][b] - mf * mean[a] * mean[b]) * scale[a] * scale[b];
            }
            g[a][a] += 1e-8 * mf + if scale[a] == 0.0 { 1.0 } else { 0.0 };
        }
        // Cholesky, lower triangle in place
        for a in 0..D {
            for b in 0..=a {
                let v = g[a][b] - (0..b).map(|c| g[a][c] * g[b][c]).sum::<f64>();
                if a == b {
                    if v <= 0.0 || !v.is_finite() {
                        return None;
                    }
                    g[a][a] = v.sqrt();
                } else {
                    g[a][b] = v / g[b][b];
                }
            }
        }
        // forward and back substitution for the three unknowns at once
        for a in 0..D {
            let mut v = w[a];
            for c in 0..a {
                v -= w[c] * g[a][c];
            }
            w[a] = v / g[a][a];
        }
        for a in (0..D).rev() {
            let mut v = w[a];
            for c in a + 1..D {
                v -= w[c] * g[c][a];
            }
            w[a] = v / g[a][a];
        }
        let mut sl = Slopes {
            scale: [0.0; Self::MAX_DIM],
            w: [Vector3::zeros(); Self::MAX_DIM],
        };
        sl.scale[..D].copy_from_slice(&scale);
        sl.w[..D].copy_from_slice(&w);
        Some(sl)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The local model reproduces a linear map of the inputs exactly, ignores inputs that
    /// do not vary, and says nothing before it has enough history.
    #[test]
    fn local_linear_reproduces_planes() {
        let plane = |x: &[f64]| {
            Vector3::new(
                1.0 + 2.0 * x[0] - x[2],
                -0.5 + 0.25 * x[1],
                3.0 * x[0] + x[1] + x[2],
            )
        };
        let mut m = LocalLinear::new(3);
        let mut rnd = crate::testing::uniform(1);
        for i in 0..30 {
            let x = [rnd(), 5.0 + rnd(), 100.0 * rnd()];
            if i < 5 {
                assert!(m.predict(&x).is_none(), "{i}");
            }
            m.push(&x, plane(&x));
        }
        let x = [0.3, 5.4, 42.0];
        let got = m.predict(&x).unwrap().y;
        assert!((got - plane(&x)).amax() < 1e-6, "{got} vs {}", plane(&x));
        // a constant input gets no slope; a quadratic map is not reproduced (can fail)
        let mut c = LocalLinear::new(2);
        for i in 0..20 {
            let x = [i as f64 * 0.1, 7.0];
            c.push(&x, Vector3::new(x[0] * x[0], 1.0, 2.0));
        }
        let p = c.predict(&[2.1, 7.0]).unwrap().y;
        assert!(p.iter().all(|v| v.is_finite()));
        assert!((p[0] - 2.1f64 * 2.1).abs() > 1e-3);
        assert!((p[1] - 1.0).abs() < 1e-9);
    }

    /// The reusing prediction is the fresh fit's at each refit, the last fit's slopes about
    /// the current means in between (so it differs from a fresh fit of a curved map there,
    /// and still reproduces a plane); it starts afresh after a clear.
    #[test]
    fn the_reusing_prediction_refits_every_few_solutions() {
        let curved = |x: &[f64]| Vector3::new(x[0] * x[0] + x[1], (2.0 * x[1]).sin(), x[0]);
        let plane = |x: &[f64]| Vector3::new(1.0 + 2.0 * x[0] - x[1], 0.5 * x[1], 3.0);
        for (f, curved_map) in [
            (&curved as &dyn Fn(&[f64]) -> Vector3<f64>, true),
            (&plane, false),
        ] {
            let mut m = LocalLinear::new(2);
            let (mut refits, mut between) = (0, 0);
            for i in 0..40 {
                let x = [0.05 * i as f64, (0.37 * i as f64).sin()];
                let fresh = m.predict(&x);
                let reused = m.predict_reusing(&x);
                assert_eq!(fresh.is_some(), reused.is_some(), "{i}");
                if let (Some(a), Some(b)) = (fresh, reused) {
                    let diff = (a.y - b.y).amax();
                    if m.slopes.is_some_and(|(at, _)| at == m.pushes) {
                        assert_eq!(a.y, b.y, "{i}: a refit is the fresh fit");
                        refits += 1;
                    } else if curved_map {
                        assert!(diff > 1e-12, "{i}: stale slopes differ from a fresh fit");
                        between += 1;
                    } else {
                        // (within the ridge's bias of a fit over the first few solutions:
                        // the fresh fits here are off by up to ~6e-7)
                        assert!(
                            (b.y - f(&x)).amax() < 1e-5,
                            "{i}: a plane whatever the slopes' age"
                        );
                    }
                }
                m.push(&x, f(&x));
            }
            assert!(
                refits >= 10 && (between >= 20 || !curved_map),
                "{refits} {between}"
            );
            m.clear();
            assert!(m.predict_reusing(&[0.0, 0.0]).is_none());
            assert!(m.slopes.is_none());
        }
    }

    /// Every dimension the model is fitted for (each its own copy of the fit) reproduces a
    /// plane in that many inputs; beyond the largest it says nothing.
    #[test]
    fn local_linear_fits_every_dimension() {
        let mut rnd = crate::testing::uniform(3);
        for d in 1..=LocalLinear::MAX_DIM + 1 {
            let plane = |x: &[f64]| {
                let s: f64 = x
                    .iter()
                    .enumerate()
                    .map(|(j, v)| (j as f64 + 1.0) * v)
                    .sum();
                Vector3::new(1.0 + s, 2.0 - 0.5 * s, x[0])
            };
            let mut m = LocalLinear::new(d);
            let mut x = vec![0.0; d];
            for _ in 0..2 * d + 4 {
                x.iter_mut().for_each(|v| *v = rnd());
                m.push(&x, plane(&x));
            }
            x.iter_mut().for_each(|v| *v = rnd());
            match m.predict(&x) {
                Some(p) if d <= LocalLinear::MAX_DIM => {
                    assert!(
                        (p.y - plane(&x)).amax() < 1e-6,
                        "{d}: {} vs {}",
                        p.y,
                        plane(&x)
                    )
                }
                None => assert!(d > LocalLinear::MAX_DIM, "{d}"),
                Some(_) => panic!("{d}: a prediction beyond the largest dimension"),
            }
        }
    }

    /// Every rule reproduces polynomials up to its degree (the exact ones of degree p, the
    /// least-squares ones of degree d), and the predictor moves to a rule that predicts a
    /// cubic exactly.
    #[test]
    fn predictor_extrapolates_polynomials_exactly() {
        let degrees: Vec<usize> = (1..=Predictor::MAX_DEGREE)
            .chain(Predictor::FITS.iter().map(|&(d, _)| d))
            .collect();
        assert_eq!(degrees.len(), rules().len());
        for (j, &p) in degrees.iter().enumerate() {
            let m = rules()[j].len();
            let poly = |x: f64| -> Vector3<f64> {
                Vector3::new(
                    x.powi(p as i32),
                    1.0 - x,
                    3.0 - 2.0 * x.powi(p as i32) + x.powi(p as i32 - 1),
                )
            };
            let mut pr = Predictor::default();
            assert!(pr.predict(j).is_none());
            for i in 0..m {
                pr.push(poly(0.5 + i as f64 * 0.1));
            }
            let got = pr.predict(j).unwrap();
            let want = poly(0.5 + m as f64 * 0.1);
            assert!(
                (got - want).amax() < 1e-12,
                "rule {j} (degree {p}, {m} points): {got} vs {want}"
            );
            // and one degree higher it is not exact (the test can fail)
            {
                let q = |x: f64| Vector3::new(x.powi(p as i32 + 1), 0.0, 0.0);
                let mut pr = Predictor::default();
                for i in 0..m {
                    pr.push(q(0.5 + i as f64 * 0.1));
                }
                let err = (pr.predict(j).unwrap() - q(0.5 + m as f64 * 0.1)).amax();
                assert!(err > 1e-9, "rule {j}: {err}");
            }
        }
        // a cubic: from degree 3 on the prediction is exact, and the choice settles there
        let mut pr = Predictor::default();
        for i in 0..20 {
            let x = i as f64;
            pr.push(Vector3::new(x * x * x, x, 1.0));
        }
        let j = pr.rule.unwrap();
        assert!(j >= 2, "{j}");
        pr.clear();
        assert!(pr.starts().is_empty());
    }
}
