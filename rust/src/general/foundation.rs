//! A start for the general problem from a reduced model: the rigid hull on its springs over
//! the terrain, the track between two wheels taken as the chord of their lowest points
//! (docs/model.md §11.6). Where the CG lies far from the middle it predicts which wheels
//! lift and how far the hull pitches: a start from which one Newton run converges, where a
//! start from the periodic solution needs a continuation in the layout.

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};

use super::problem::{hard_ground_forces, read_from_lifted_ends};
use super::*;
use crate::solve;

/// The reduced model's pressure on a chord is `p ∝ z₊^(n + this)`: a wheel station's load
/// grows faster with its sinkage than the terrain's pressure, its contact growing too.
/// With the exponent n itself the model overrates the pitch and most of its starts fail; of
/// n + 0.5, n + 0.7, n + 1 and n + 1.5, n + 1 takes the fewest Newton iterations over the
/// 390 cold solves of the five paper vehicles on the library terrains with the CG at
/// −0.3 … 0.3 L.
const FOUNDATION_EXPONENT_EXCESS: f64 = 1.0;

/// A wheel the reduced model puts in the air by less than this fraction of the periodic
/// sinkage is as likely to touch: the solve tries a start with it in the terrain first.
/// (0.3: of the cases traced, wheels it put up to 0.39 of it in the air touched, and one at
/// 0.45 lifted; 0, 0.3, 0.5 and 1 cost the same over the 390 cold solves within the timing's
/// noise.)
pub(super) const MARGINAL_LIFT: f64 = 0.3;

fn marginal(s: f64, s0: f64) -> bool {
    s <= 0.0 && s > -MARGINAL_LIFT * s0
}

/// The reduced model's state.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct FoundationEstimate {
    /// Wheel sinkages, m (negative: the wheel's lowest point above the surface).
    pub sink: Vec<f64>,
    /// The hull's sinkage at mid-span, m, and its slope (as the unknowns').
    pub heave: f64,
    pub slope: f64,
}

impl FoundationEstimate {
    /// Whether a wheel is in the air by less than [`MARGINAL_LIFT`] × `s0` (m, the periodic
    /// sinkage).
    pub fn marginal(&self, s0: f64) -> bool {
        self.sink.iter().any(|&s| marginal(s, s0))
    }

    /// The estimate with each wheel in the air by less than [`MARGINAL_LIFT`] × `s0` put into
    /// the terrain as deep (at least 0.05 `s0`): None where there is none. For n < 1 a start
    /// on the wrong side of a wheel's lift-off does not converge (docs/model.md §11.6), and a
    /// wheel the reduced model puts barely in the air may barely touch.
    pub fn marginal_in_contact(&self, s0: f64) -> Option<Self> {
        if !self.marginal(s0) {
            return None;
        }
        let mut out = self.clone();
        for s in out.sink.iter_mut().filter(|s| marginal(**s, s0)) {
            *s = s.abs().max(0.05 * s0);
        }
        Some(out)
    }
}

/// The pressure integrals of a chord from sinkage a (u = 0) to b (u = 1) under z_+^n:
/// I0 = ∫₀¹ z₊ⁿ du and I1 = ∫₀¹ u z₊ⁿ du, and their derivatives in a and b. `za`, `zb` are
/// a₊ⁿ and b₊ⁿ.
fn chord(n: f64, a: f64, b: f64, za: f64, zb: f64) -> [f64; 6] {
    let d = b - a;
    let scale = a.abs().max(b.abs());
    if d.abs() <= 1e-6 * scale || scale == 0.0 {
        // (nearly) level: the midpoint's pressure, its slope split between the ends
        let m = 0.5 * (a + b);
        let (p, dp) = if m > 0.0 {
            let p = m.powf(n);
            (p, n * p / m)
        } else {
            (0.0, 0.0)
        };
        return [p, 0.5 * p, 0.5 * dp, 0.5 * dp, 0.25 * dp, 0.25 * dp];
    }
    let pp = |z: f64, zn: f64| if z > 0.0 { z * zn / (n + 1.0) } else { 0.0 };
    let qq = |z: f64, zn: f64| if z > 0.0 { z * z * zn / (n + 2.0) } else { 0.0 };
    let dp = pp(b, zb) - pp(a, za);
    let i0 = dp / d;
    let i1 = (qq(b, zb) - qq(a, za) - a * dp) / (d * d);
    [
        i0,
        i1,
        (i0 - za) / d,
        (zb - i0) / d,
        (2.0 * i1 - i0) / d,
        (zb - 2.0 * i1) / d,
    ]
}

/// The reduced model of a problem (see [`GeneralProblem::foundation_estimate`]): its
/// unknowns u = (s_0 … s_{N−1}, heave, slope), m, m, 1.
struct Reduced<'p, 'a> {
    p: &'p GeneralProblem<'a>,
    /// The chords' pressure exponent.
    m_exp: f64,
    /// κ k, the chords' pressure per z^m, kPa/m^m.
    k: f64,
    /// Each wheel's share of the tension's pull in the periodic state, kN.
    share: Vec<f64>,
}

impl Reduced<'_, '_> {
    fn new<'p, 'a>(p: &'p GeneralProblem<'a>, ps: &solve::State) -> Reduced<'p, 'a> {
        let nw = p.wheels();
        let xs = &p.layout.stations;
        let half_w = 0.5 * p.track.weight;
        let m_exp = p.terrain.n + FOUNDATION_EXPONENT_EXCESS;
        let span = xs[nw - 1] - xs[0];
        // the chords at the uniform sinkage s0 carry W/2, each wheel half of each next to it
        let k = half_w / (ps.s.powf(m_exp) * span);
        let uniform = |i: usize| {
            let left = if i > 0 { xs[i] - xs[i - 1] } else { 0.0 };
            let right = if i + 1 < nw { xs[i + 1] - xs[i] } else { 0.0 };
            half_w * 0.5 * (left + right) / span
        };
        // the periodic state's spring forces: the hard-ground ones with the CG at the middle
        // plus the compression's
        let f0_mid = hard_ground_forces(p.track, xs, 0.5 * p.track.road_wheel_span);
        let share = (0..nw)
            .map(|i| {
                let ki = p.layout.stiffness[i];
                let spring = if ki.is_finite() { ki * ps.susp.da } else { 0.0 };
                f0_mid[i] + spring - uniform(i)
            })
            .collect();
        Reduced { p, m_exp, k, share }
    }

    /// The residuals at u (each wheel's position against the hull's less its spring's
    /// compression, over r; the reaction against W/2; its moment about the CG against the
    /// pitch moment, over W L / 2), and their Jacobian where asked.
    fn residuals(&self, u: &DVector<f64>, jac: Option<&mut DMatrix<f64>>) -> DVector<f64> {
        let p = self.p;
        let nw = p.wheels();
        let xs = &p.layout.stations;
        let half_l = 0.5 * p.track.road_wheel_span;
        let half_w = 0.5 * p.track.weight;
        let r = p.track.road_wheel_radius;
        let zn: Vec<f64> = (0..nw)
            .map(|i| {
                if u[i] > 0.0 {
                    u[i].powf(self.m_exp)
                } else {
                    0.0
                }
            })
            .collect();
        let mut react = vec![0.0; nw];
        // ∂ react_i / ∂ s_j for j = i − 1, i, i + 1
        let mut d = vec![[0.0; 3]; nw];
        for j in 0..nw - 1 {
            let w = self.k * (xs[j + 1] - xs[j]);
            let [i0, i1, i0a, i0b, i1a, i1b] = chord(self.m_exp, u[j], u[j + 1], zn[j], zn[j + 1]);
            react[j] += w * (i0 - i1);
            react[j + 1] += w * i1;
            d[j][1] += w * (i0a - i1a);
            d[j][2] += w * (i0b - i1b);
            d[j + 1][0] += w * i1a;
            d[j + 1][1] += w * i1b;
        }
        let mut f = DVector::zeros(nw + 2);
        let (heave, slope) = (u[nw], u[nw + 1]);
        let inv_k = |i: usize| {
            let ki = p.layout.stiffness[i];
            if ki.is_finite() {
                1.0 / ki
            } else {
                0.0
            }
        };
        let mom = half_w * 2.0 * half_l;
        for i in 0..nw {
            let comp = (react[i] + self.share[i] - p.f0[i]) * inv_k(i);
            f[i] = (u[i] - heave - slope * (half_l - xs[i]) + comp) / r;
            f[nw] += react[i];
            f[nw + 1] += react[i] * (xs[i] - p.x_g);
        }
        f[nw] = (f[nw] - half_w) / half_w;
        f[nw + 1] = (f[nw + 1] - p.layout.pitch_moment) / mom;
        if let Some(jac) = jac {
            jac.fill(0.0);
            for i in 0..nw {
                jac[(i, i)] += 1.0 / r;
                jac[(i, nw)] = -1.0 / r;
                jac[(i, nw + 1)] = -(half_l - xs[i]) / r;
                for (o, &v) in d[i].iter().enumerate() {
                    let Some(j) = (i + o).checked_sub(1).filter(|&j| j < nw) else {
                        continue;
                    };
                    jac[(i, j)] += inv_k(i) * v / r;
                    jac[(nw, j)] += v / half_w;
                    jac[(nw + 1, j)] += v * (xs[i] - p.x_g) / mom;
                }
            }
        }
        f
    }
}

impl GeneralProblem<'_> {
    /// The reduced model's state: the wheel sinkages (negative: in the air), the hull's
    /// sinkage at mid-span and its slope, from the periodic solution `ps` of the same track
    /// system. The track between two wheels is the chord of their lowest points, pressed in
    /// as κ k z₊^m (m = n + [`FOUNDATION_EXPONENT_EXCESS`], κ such that the uniform sinkage
    /// s0 carries W/2); each wheel's spring carries the chords' reaction next to it by the
    /// lever rule (the resultant's moment kept) plus the tension's share it carried in the
    /// periodic state; the hull is rigid, the wheels at its sinkage less their springs'
    /// compressions; the reaction carries W/2 with its resultant under the CG (and the
    /// pitch moment). Newton on these N + 2 equations with the Jacobian in closed form,
    /// from s0 and the level hull; None where it fails (the caller goes on without it).
    pub(super) fn foundation_estimate(&self, ps: &solve::State) -> Option<FoundationEstimate> {
        if ps.s.is_nan() || ps.s <= 0.0 {
            return None;
        }
        let nw = self.wheels();
        let reduced = Reduced::new(self, ps);
        let mut u = DVector::zeros(nw + 2);
        for i in 0..nw {
            u[i] = ps.s;
        }
        u[nw] = ps.s + ps.susp.da;
        let mut jac = DMatrix::zeros(nw + 2, nw + 2);
        let mut f = reduced.residuals(&u, Some(&mut jac));
        for _ in 0..40 {
            let norm = f.amax();
            if norm < 1e-10 {
                return (u[nw + 1].abs() <= 0.5).then(|| FoundationEstimate {
                    sink: u.rows(0, nw).iter().copied().collect(),
                    heave: u[nw],
                    slope: u[nw + 1],
                });
            }
            let step = jac.clone().lu().solve(&f)?;
            // halved until the largest residual falls
            let mut lam = 1.0;
            loop {
                let trial = &u - &step * lam;
                if reduced.residuals(&trial, None).amax() < norm {
                    u = trial;
                    break;
                }
                lam *= 0.5;
                if lam < 1e-4 {
                    return None;
                }
            }
            f = reduced.residuals(&u, Some(&mut jac));
        }
        None
    }

    /// A start from a [`GeneralProblem::foundation_estimate`]: the
    /// periodic start `y0` with the estimate's sinkages and hull; the spans between wheels
    /// in the terrain with the periodic junction angle scaled as √(s/s0) (their junctions
    /// kept in the terrain), a span with an end in the air along the chord of its wheels,
    /// read from its shallow end. None where every wheel is in the air.
    pub(super) fn foundation_start(
        &self,
        est: &FoundationEstimate,
        ps: &solve::State,
        y0: &DVector<f64>,
        modes0: &[SpanMode],
    ) -> Option<(DVector<f64>, Vec<SpanMode>)> {
        let (sink, heave, slope) = (&est.sink, est.heave, est.slope);
        let nw = self.wheels();
        if sink.iter().all(|&s| s <= 0.0) {
            return None;
        }
        let base = 4 * (nw - 1);
        let xs = &self.layout.stations;
        let r = self.track.road_wheel_radius;
        let mut y = y0.clone();
        let mut modes = modes0.to_vec();
        for i in 0..nw {
            y[base + i] = self.unknown_of_sink(sink[i]);
        }
        y[base + nw] = heave / r;
        y[base + nw + 1] = slope;
        let mut up = vec![false; nw];
        for j in 0..nw - 1 {
            let (a, b) = (sink[j], sink[j + 1]);
            if a > 0.0 && b > 0.0 {
                let lim = |s: f64| (1.0 - 0.5 * s / r).clamp(0.0, 1.0).acos().min(0.45 * PI);
                let lims = [lim(a), lim(b)];
                for (side, s) in [(1, a), (2, b)] {
                    y[4 * j + side] = (ps.phi_c * (s / ps.s).sqrt()).min(lims[side - 1]);
                }
                // a valley of the periodic one's depth ratio below the shallower junction,
                // C = q^(n+1) min(z_L, z_R)^(n+1), its angles from the tangencies (unless the
                // periodic span has a flat part on the surface)
                if ps.ln_q != f64::NEG_INFINITY {
                    let np1 = self.terrain.n + 1.0;
                    let a2 = np1 * y[4 * j].exp() / (2.0 * self.terrain.k);
                    let junction = |s: f64, phi: f64| s - r * (1.0 - phi.cos());
                    for _ in 0..3 {
                        let (zl, zr) = (junction(a, y[4 * j + 1]), junction(b, y[4 * j + 2]));
                        if !(zl > 0.0 && zr > 0.0) {
                            break;
                        }
                        let lc = np1 * (ps.ln_q + zl.min(zr).ln());
                        let c = lc.exp();
                        for (side, z) in [(1, zl), (2, zr)] {
                            let t = ((z.powf(np1) - c).max(0.0) / a2).sqrt();
                            y[4 * j + side] = t.atan().min(lims[side - 1]);
                        }
                        y[4 * j + 3] = lc - 0.5 * np1 * (zl * zr).ln();
                    }
                    modes[j] = SpanMode::Omega;
                }
            } else {
                up[j] = a <= 0.0;
                up[j + 1] = b <= 0.0;
                let psi = ((b - a) / (xs[j + 1] - xs[j])).atan().abs();
                y[4 * j + 1] = psi;
                y[4 * j + 2] = psi;
            }
        }
        read_from_lifted_ends(&mut y, &mut modes, &up, sink);
        Some((y, modes))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::general::solve_general;
    use crate::params::{Geometry, Terrain};
    use crate::presets::paper_vehicle;

    /// A fine composite Simpson rule of f over [a, b].
    fn simpson(a: f64, b: f64, m: usize, f: impl Fn(f64) -> f64) -> f64 {
        let h = (b - a) / m as f64;
        let mut acc = f(a) + f(b);
        for i in 1..m {
            acc += f(a + h * i as f64) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        acc * h / 3.0
    }

    fn chord_of(m: f64, a: f64, b: f64) -> [f64; 6] {
        let zn = |z: f64| if z > 0.0 { z.powf(m) } else { 0.0 };
        chord(m, a, b, zn(a), zn(b))
    }

    /// The chord's integrals against a fine rule (split at the surface, where the
    /// integrand has its kink), their derivatives against central differences.
    #[test]
    fn chord_integrals_against_a_fine_rule() {
        for m in [0.5, 1.13, 2.6] {
            for (a, b) in [
                (0.02, 0.05),
                (0.05, 0.02),
                (-0.03, 0.04),
                (0.04, -0.01),
                (0.03, 0.03),
            ] {
                let z = |u: f64| a + (b - a) * u;
                let p = |u: f64| z(u).max(0.0).powf(m);
                // (where the chord crosses the surface, over its part below it only, graded
                // toward the crossing: u = cut + (end − cut) v²)
                let rule = |g: &dyn Fn(f64) -> f64| {
                    if (a > 0.0) == (b > 0.0) {
                        return simpson(0.0, 1.0, 4000, g);
                    }
                    let cut = -a / (b - a);
                    let end = if a > 0.0 { 0.0 } else { 1.0 };
                    let w = end - cut;
                    simpson(0.0, 1.0, 4000, |v| g(cut + w * v * v) * 2.0 * w.abs() * v)
                };
                let i0 = rule(&p);
                let i1 = rule(&|u| u * p(u));
                let c = chord_of(m, a, b);
                assert!((c[0] - i0).abs() <= 1e-9 * i0, "{m} {a} {b}: {} {i0}", c[0]);
                assert!((c[1] - i1).abs() <= 1e-9 * i1, "{m} {a} {b}: {} {i1}", c[1]);
                if a == b {
                    continue;
                }
                let h = 1e-7;
                for (k, (da, db)) in [(2, (h, 0.0)), (3, (0.0, h)), (4, (h, 0.0)), (5, (0.0, h))] {
                    let which = if k < 4 { 0 } else { 1 };
                    let fd = (chord_of(m, a + da, b + db)[which]
                        - chord_of(m, a - da, b - db)[which])
                        / (2.0 * h);
                    assert!(
                        (c[k] - fd).abs() <= 1e-6 * fd.abs().max(1e-3),
                        "{m} {a} {b} {k}: {} {fd}",
                        c[k]
                    );
                }
            }
        }
        // wholly in the air: nothing
        assert_eq!(chord_of(1.5, -0.02, -0.01)[..2], [0.0, 0.0]);
    }

    /// The reduced model's Jacobian against central differences of its residuals, at a
    /// state with a wheel in the air and springs.
    #[test]
    fn reduced_jacobian_matches_central_differences() {
        let t = paper_vehicle("I").unwrap();
        let terrain = Terrain { k: 1523.0, n: 0.7 };
        let ps = solve::solve(&t, terrain, Geometry::Exact).unwrap().state;
        let layout = Layout::new(&t, 0.3 * t.road_wheel_span, None, None).unwrap();
        let p = GeneralProblem::new(&t, layout, terrain).unwrap();
        let reduced = Reduced::new(&p, &ps);
        let nw = p.wheels();
        let mut u = DVector::from_fn(nw + 2, |i, _| {
            if i < nw {
                0.09 - 0.03 * i as f64
            } else if i == nw {
                0.03
            } else {
                0.05
            }
        });
        u[nw - 2] -= 0.001;
        let mut jac = DMatrix::zeros(nw + 2, nw + 2);
        let f = reduced.residuals(&u, Some(&mut jac));
        assert!(f.iter().all(|v| v.is_finite()));
        for c in 0..nw + 2 {
            let h = 1e-7;
            let mut up = u.clone();
            let mut dn = u.clone();
            up[c] += h;
            dn[c] -= h;
            let col = (reduced.residuals(&up, None) - reduced.residuals(&dn, None)) / (2.0 * h);
            for r in 0..nw + 2 {
                let scale = jac.column(c).amax().max(1e-12);
                assert!(
                    (jac[(r, c)] - col[r]).abs() <= 1e-6 * scale,
                    "({r}, {c}): {} {}",
                    jac[(r, c)],
                    col[r]
                );
            }
        }
    }

    /// With the CG at the middle of the periodic layout the reduced model's state is the
    /// periodic one: every wheel at s0, the hull level.
    #[test]
    fn reduced_model_of_the_periodic_layout_is_level() {
        for (v, k) in [("I", 1523.0), ("III", 700.0)] {
            let t = paper_vehicle(v).unwrap();
            let terrain = Terrain { k, n: 0.7 };
            let ps = solve::solve(&t, terrain, Geometry::Exact).unwrap().state;
            let p = GeneralProblem::new(&t, Layout::of(&t).unwrap(), terrain).unwrap();
            let e = p.foundation_estimate(&ps).unwrap();
            for s in &e.sink {
                assert!((s - ps.s).abs() <= 1e-12 * ps.s, "{v}: {s} {}", ps.s);
            }
            assert!(e.slope.abs() <= 1e-12, "{v}: {e:?} s0 {}", ps.s);
            assert!((e.heave - ps.s - ps.susp.da).abs() <= 1e-12 * ps.s);
        }
    }

    /// Where the CG lies far toward the sprocket the reduced model lifts the idler end, and
    /// the solve converges from its start without a continuation: vehicle I on sandy loam,
    /// the CG 0.3 L forward (two wheels in the air), a solution when evaluated afresh.
    #[test]
    fn lifted_design_solves_from_the_reduced_start() {
        let t = paper_vehicle("I").unwrap();
        let terrain = Terrain {
            k: 1523.1476923076923,
            n: 0.7,
        };
        let ps = solve::solve(&t, terrain, Geometry::Exact).unwrap().state;
        let layout = Layout::new(&t, 0.3 * t.road_wheel_span, None, None).unwrap();
        let p = GeneralProblem::new(&t, layout.clone(), terrain).unwrap();
        let e = p.foundation_estimate(&ps).unwrap();
        let nw = p.wheels();
        assert!(
            e.sink[nw - 1] < 0.0 && e.sink[nw - 2] < 0.0 && e.sink[0] > 0.0,
            "{e:?}"
        );
        let sol = solve_general(&t, &layout, terrain).unwrap();
        assert_eq!(sol.continuation_steps, 0);
        let fresh = p.evaluate(&sol.unknowns, &sol.modes, None).unwrap();
        assert!(fresh.residual() <= 1e-9, "{}", fresh.residual());
        assert!(fresh.sinkage[nw - 1] < 0.0 && fresh.sinkage[nw - 2] < 0.0);
    }
}
