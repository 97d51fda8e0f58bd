//! The solved track as a curve along x: profiles and pointwise sinkage.

use super::*;
use crate::params::{Terrain, TrackSystem};
use crate::profile::{Curve, Profile, Segment};

/// One piece of the contact along x.
#[derive(Debug, Clone, Copy)]
enum Piece {
    /// Road wheel `i`'s wrap (the outer side of an end wheel included).
    Wrap { i: usize },
    /// A curved part of span j on the terrain, given as the curve from its (possibly
    /// virtual) minimum: z at x is `curve.z_of_xi(xi0 + dir (x − x0))`.
    Curve {
        curve: Curve,
        x0: f64,
        xi0: f64,
        dir: f64,
    },
    /// A monotone span with C ≤ 0 (no minimum at all): z from ∫ (u^{n+1} − C)^{−1/2} du.
    Rising {
        c: f64,
        a: f64,
        z_lo: f64,
        z_hi: f64,
        x_lo: f64,
        dir: f64,
    },
    /// A part of a span on the unloading line (the terrain's memory):
    /// z = z_b + amp cosh(u) (a valley, `cosh`) or z_b + amp sinh(u), u = u0 + ω dir (x − x0);
    /// `ln_amp` = ln amp where amp is tiny (it may underflow in a deep valley).
    Line {
        zb: f64,
        amp: f64,
        ln_amp: Option<f64>,
        cosh: bool,
        x0: f64,
        u0: f64,
        omega: f64,
        dir: f64,
    },
    /// The flat part of a span on the surface.
    Flat,
    /// A straight part above the surface (`top`: 0, or the rebounded surface under the
    /// terrain's memory): z = z0 + slope dir (x − x0).
    Straight {
        x0: f64,
        z0: f64,
        slope: f64,
        dir: f64,
        top: f64,
    },
}

/// A monotone span read from its shallow (negative-angle) end: (whether that is the left
/// end, z there, z at the deep end, x there, the direction along x toward the deep end).
fn shallow_end(s: &Span) -> (bool, f64, f64, f64, f64) {
    if s.phi_l < 0.0 {
        (true, s.z_l, s.z_r, s.x_l, 1.0)
    } else {
        (false, s.z_r, s.z_l, s.x_r, -1.0)
    }
}

/// The solved contact of the general model, for sampling: pieces in order along x.
#[derive(Debug, Clone)]
pub struct GeneralCurve {
    pub k: f64,
    pub n: f64,
    pub r: f64,
    sinkage: Vec<f64>,
    stations: Vec<f64>,
    /// (x_start, x_end, piece)
    pieces: Vec<(f64, f64, Piece)>,
    /// The terrain's memory, where the solve had it.
    memory: Option<Memory>,
}

impl GeneralCurve {
    pub fn new(track: &TrackSystem, layout: &Layout, terrain: Terrain, st: &GeneralState) -> Self {
        let (k, n) = (terrain.k, terrain.n);
        let r = track.road_wheel_radius;
        let xs = &layout.stations;
        let nw = xs.len();
        let mut pieces = Vec::new();
        let wrap_end = |i: usize, angle: f64| xs[i] + r * angle.sin();
        // the end wheels' wraps split at their axes: the outer part, down from the surface,
        // is sampled graded toward it
        let start = wrap_end(0, -st.outer_angle[0]);
        let first = st.spans[0].x_l;
        if first > xs[0] && start < xs[0] {
            pieces.push((start, xs[0], Piece::Wrap { i: 0 }));
            pieces.push((xs[0], first, Piece::Wrap { i: 0 }));
        } else if start < first {
            pieces.push((start, first, Piece::Wrap { i: 0 }));
        }
        // the wrap after span j (an interior wheel's split at its axis under the terrain's
        // memory: its lowest point, where z_u may grow, is a profile point)
        let memory = layout.memory.is_some();
        let wrap_after = |pieces: &mut Vec<(f64, f64, Piece)>, j: usize| {
            let s = &st.spans[j];
            if j + 1 < nw - 1 {
                let (a, b, x) = (s.x_r, st.spans[j + 1].x_l, xs[j + 1]);
                if memory && a < x && x < b {
                    pieces.push((a, x, Piece::Wrap { i: j + 1 }));
                    pieces.push((x, b, Piece::Wrap { i: j + 1 }));
                } else if a < b {
                    // (none at a wheel off the track: its spans meet in a point)
                    pieces.push((a, b, Piece::Wrap { i: j + 1 }));
                }
            } else {
                let end = wrap_end(nw - 1, st.outer_angle[1]);
                let last = xs[nw - 1];
                if s.x_r < last && end > last {
                    pieces.push((s.x_r, last, Piece::Wrap { i: j + 1 }));
                    pieces.push((last, end, Piece::Wrap { i: j + 1 }));
                } else if s.x_r < end {
                    pieces.push((s.x_r, end, Piece::Wrap { i: j + 1 }));
                }
            }
        };
        for (j, s) in st.spans.iter().enumerate() {
            let a = ((n + 1.0) * s.h / (2.0 * k)).sqrt();
            if !s.law.is_virgin() {
                memory_pieces(&mut pieces, s, a, r);
                wrap_after(&mut pieces, j);
                continue;
            }
            let curve = |z_end: f64, z_m: f64, extent: f64| Curve {
                k,
                n,
                r,
                l: 1.0,
                wheels: 2,
                s: st.sinkage[j],
                z_m,
                z_c: z_end,
                ln_q: if z_m > 0.0 {
                    (z_m / z_end).ln()
                } else {
                    f64::NEG_INFINITY
                },
                x_c: extent,
                x0: 0.0,
                h: s.h,
                phi_s: 0.0,
            };
            match s.regime {
                Regime::Valley | Regime::Surface => {
                    let z_m = if s.regime == Regime::Valley {
                        s.c.powf(1.0 / (n + 1.0))
                    } else {
                        0.0
                    };
                    let c = if z_m > 0.0 { s.c } else { 0.0 };
                    let gl = a * valley_half(n, c, a, s.z_l).map_or(f64::NAN, |v| v.0);
                    let gr = a * valley_half(n, c, a, s.z_r).map_or(f64::NAN, |v| v.0);
                    let x_min_l = s.x_l + gl;
                    let x_min_r = s.x_r - gr;
                    pieces.push((
                        s.x_l,
                        x_min_l,
                        Piece::Curve {
                            curve: curve(s.z_l, z_m, gl),
                            x0: x_min_l,
                            xi0: 0.0,
                            dir: -1.0,
                        },
                    ));
                    if s.regime == Regime::Surface && s.flat > 0.0 {
                        pieces.push((x_min_l, x_min_r, Piece::Flat));
                    }
                    pieces.push((
                        x_min_r,
                        s.x_r,
                        Piece::Curve {
                            curve: curve(s.z_r, z_m, gr),
                            x0: x_min_r,
                            xi0: 0.0,
                            dir: 1.0,
                        },
                    ));
                }
                Regime::Leaves | Regime::Rejoins | Regime::OffGround => {
                    // straight in the air from the shallow (negative-angle) end, over `air`
                    let (descending, z_lo, z_hi, x_lo, dir) = shallow_end(s);
                    let air = Piece::Straight {
                        x0: x_lo,
                        z0: z_lo,
                        slope: (-s.c).sqrt() / a,
                        dir,
                        top: 0.0,
                    };
                    if s.regime == Regime::OffGround {
                        pieces.push((s.x_l, s.x_r, air));
                    } else {
                        let x_c = x_lo + dir * s.air;
                        let rising = Piece::Rising {
                            c: s.c,
                            a,
                            z_lo: 0.0,
                            z_hi,
                            x_lo: x_c,
                            dir,
                        };
                        if descending {
                            pieces.push((s.x_l, x_c, air));
                            pieces.push((x_c, s.x_r, rising));
                        } else {
                            pieces.push((s.x_l, x_c, rising));
                            pieces.push((x_c, s.x_r, air));
                        }
                    }
                }
                Regime::Monotone => {
                    let (_, z_lo, z_hi, x_lo, dir) = shallow_end(s);
                    let piece = if s.c > 0.0 {
                        let z_m = s.c.powf(1.0 / (n + 1.0));
                        let g = |z: f64| a * valley_half(n, s.c, a, z).map_or(f64::NAN, |v| v.0);
                        Piece::Curve {
                            curve: curve(z_hi, z_m, g(z_hi)),
                            x0: x_lo,
                            xi0: g(z_lo),
                            dir,
                        }
                    } else {
                        Piece::Rising {
                            c: s.c,
                            a,
                            z_lo,
                            z_hi,
                            x_lo,
                            dir,
                        }
                    };
                    pieces.push((s.x_l, s.x_r, piece));
                }
            }
            wrap_after(&mut pieces, j);
        }
        if layout.memory.is_some() {
            pieces = split_wraps_at_laws(pieces, xs, r, st);
        }
        GeneralCurve {
            k,
            n,
            r,
            sinkage: st.sinkage.clone(),
            stations: xs.clone(),
            pieces,
            memory: layout.memory,
        }
    }

    /// (x_min, x_max) of the contact.
    pub fn extent(&self) -> (f64, f64) {
        (self.pieces[0].0, self.pieces[self.pieces.len() - 1].1)
    }

    fn z_in(&self, piece: &Piece, x: f64) -> (f64, Segment) {
        match *piece {
            Piece::Wrap { i } => {
                let d = x - self.stations[i];
                let root = (self.r * self.r - d * d).max(0.0).sqrt();
                let z = self.sinkage[i] - d * d / (self.r + root);
                let outer = (i == 0 && d < 0.0) || (i == self.stations.len() - 1 && d > 0.0);
                // the outer sides end at the surface: no lower than 0 there
                let seg = if outer {
                    Segment::OuterWheel
                } else if z <= 0.0 {
                    Segment::Air
                } else {
                    Segment::Wheel
                };
                (if outer { z.max(0.0) } else { z }, seg)
            }
            Piece::Curve {
                curve,
                x0,
                xi0,
                dir,
            } => {
                let xi = (xi0 + dir * (x - x0)).clamp(0.0, curve.x_c);
                (curve.z_of_xi(xi, None), Segment::Terrain)
            }
            Piece::Rising {
                c,
                a,
                z_lo,
                z_hi,
                x_lo,
                dir,
            } => {
                let target = dir * (x - x_lo);
                let n = self.n;
                let x_of = |z: f64| a * monotone_integrals(n, c, a, z_lo, z).map_or(0.0, |v| v.0);
                // safeguarded Newton in z, dx/dz = A (z^{n+1} − C)^{−1/2}
                let (mut lo, mut hi) = (z_lo, z_hi);
                let mut z = z_lo + (z_hi - z_lo) * (target / x_of(z_hi)).clamp(0.0, 1.0);
                for _ in 0..100 {
                    let f = if z <= z_lo { -target } else { x_of(z) - target };
                    if f > 0.0 {
                        hi = z;
                    } else {
                        lo = z;
                    }
                    let d = f * (z.powf(n + 1.0) - c).sqrt() / a;
                    let mut next = z - d;
                    if !(next > lo && next < hi) {
                        next = 0.5 * (lo + hi);
                    }
                    if (next - z).abs() <= 1e-15 * z_hi || hi - lo <= 1e-15 * z_hi {
                        z = next;
                        break;
                    }
                    z = next;
                }
                (z, Segment::Terrain)
            }
            Piece::Line {
                zb,
                amp,
                ln_amp,
                cosh,
                x0,
                u0,
                omega,
                dir,
            } => {
                let u = (u0 + omega * dir * (x - x0)).max(if cosh { 0.0 } else { f64::MIN });
                let z = zb + super::memory::scaled_hyp(amp, ln_amp, !cosh, u).0;
                (z.max(zb), Segment::Terrain)
            }
            Piece::Flat => (0.0, Segment::Flat),
            Piece::Straight {
                x0,
                z0,
                slope,
                dir,
                top,
            } => ((z0 + slope * dir * (x - x0)).min(top), Segment::Air),
        }
    }

    /// Sinkage and segment at x (m from the sprocket-end road-wheel axis); 0 outside.
    pub fn sinkage_at(&self, x: f64) -> (f64, Segment) {
        if x.is_nan() {
            return (f64::NAN, Segment::Terrain);
        }
        let (lo, hi) = self.extent();
        if x < lo || x > hi {
            return (0.0, Segment::OuterWheel);
        }
        let idx = self
            .pieces
            .partition_point(|p| p.1 < x)
            .min(self.pieces.len() - 1);
        self.z_in(&self.pieces[idx].2, x)
    }

    /// The whole contact sampled with about `points_per_span` points per wheel spacing,
    /// shared between the pieces by length (each with its ends, at least 3 points).
    pub fn profile(&self, points_per_span: usize) -> Profile {
        let (lo, hi) = self.extent();
        let spans = (self.stations.len() - 1) as f64;
        let mean_gap = self.stations[self.stations.len() - 1] / spans;
        let density = points_per_span as f64 / mean_gap;
        let mut p = Profile::default();
        for &(a, b, ref piece) in &self.pieces {
            // by length, and a quarter span's worth at least on every piece that is not
            // flat (the curved parts near the surface are short, their pressure steep)
            let least = match piece {
                Piece::Flat => 3,
                _ => (points_per_span / 4).max(3),
            };
            let m = (((b - a) * density) as usize).max(least);
            // graded toward an end where the pressure falls to zero (it does so like a
            // power of the distance: n at the outer ends of the contact, 2n/(1 − n) where a
            // curve comes down to the surface), so that the profile integrates accurately
            let zero_end = match *piece {
                Piece::Wrap { .. } if a == lo => Some(true),
                Piece::Wrap { .. } if b == hi => Some(false),
                Piece::Curve { curve, dir, .. } if curve.z_m == 0.0 => Some(dir > 0.0),
                _ => None,
            };
            // on the unloading line the pressure grows like e^{ω|x|} toward one end: points
            // spaced evenly in e^{(u − u_top)/3} (their spacing in u, ∝ x, ∝ p^{-1/3}: the
            // trapezoid's error, ∝ p h³, spread evenly)
            let line = match *piece {
                Piece::Line {
                    x0, u0, omega, dir, ..
                } => {
                    let (ua, ub) = (u0 + omega * dir * (a - x0), u0 + omega * dir * (b - x0));
                    Some((ua, ub, omega * dir))
                }
                _ => None,
            };
            for i in 0..m {
                let u = i as f64 / (m - 1) as f64;
                let x = if i == m - 1 {
                    b
                } else if let Some((ua, ub, slope)) = line {
                    let (top, span) = (ua.max(ub), (ub - ua).abs());
                    let lowest = (-span / 3.0).exp();
                    // from the low end (v = e^{-span/3}) to the high one (v = 1)
                    let t = if ub >= ua { u } else { 1.0 - u };
                    let v = lowest + (1.0 - lowest) * t;
                    let uu = top + 3.0 * v.ln();
                    (a + (uu - ua) / slope).clamp(a, b)
                } else {
                    match zero_end {
                        Some(true) => a + (b - a) * u * u * u,
                        Some(false) => b - (b - a) * (1.0 - u).powi(3),
                        None => a + (b - a) * u,
                    }
                };
                let (z, seg) = self.z_in(piece, x);
                p.push_point(x, z, self.k, self.n, seg);
            }
        }
        if let Some(m) = self.memory {
            self.remember(&mut p, &m);
        }
        p
    }

    /// A profile's pressures under the terrain's memory, from its own sinkage history:
    /// z_u the running maximum of z from the front (from the earlier pass's), p the law
    /// at (z, z_u), and the branch each point is on.
    fn remember(&self, p: &mut Profile, m: &Memory) {
        let count = p.x.len();
        p.zu = vec![0.0; count];
        p.branch = vec![0; count];
        let order: Vec<usize> = match m.front {
            Front::Sprocket => (0..count).collect(),
            Front::Idler => (0..count).rev().collect(),
        };
        let mut zu = m.prior;
        let mut last = f64::NEG_INFINITY;
        for i in order {
            let z = p.z[i];
            let virgin = z >= m.scale * zu;
            let law = Law::of(self.k, self.n, m.scale * zu, m);
            zu = zu.max(z);
            let pressure = if virgin {
                Law::virgin(self.k, self.n).p(z)
            } else {
                law.p(z)
            };
            p.p[i] = pressure;
            p.zu[i] = zu;
            p.branch[i] = if pressure <= 0.0 {
                3
            } else if virgin {
                0
            } else if z < last {
                1
            } else {
                2
            };
            last = z;
        }
    }
}

/// The pieces of a span under a law with memory, in order along x: from each end toward
/// the valley's lowest point (or from the shallow end to the deep one), by level: straight
/// above the rebounded surface, the unloading line, the virgin curve above z_u.
fn memory_pieces(pieces: &mut Vec<(f64, f64, Piece)>, s: &Span, a: f64, r: f64) {
    let law = s.law;
    let (e, ln_neg_e) = (s.energy, s.ln_neg_energy);
    let om = (law.ku / s.h).sqrt();
    let q2 = 2.0 * e / law.ku;
    let cosh = e < 0.0 || ln_neg_e > f64::NEG_INFINITY;
    let amp = if cosh { (-q2).sqrt() } else { q2.sqrt() };
    // (amp and z/amp out of range in a deep valley: through ln amp)
    let ln_amp = super::memory::ln_if_tiny(
        amp,
        (ln_neg_e > f64::NEG_INFINITY)
            .then(|| 0.5 * (std::f64::consts::LN_2 + ln_neg_e - law.ku.ln())),
    );
    let u_of = |z: f64| {
        if let Some(la) = ln_amp {
            let lv = (z - law.zb).ln() - la;
            return if cosh {
                super::memory::acosh_exp(lv)
            } else {
                super::memory::asinh_exp(lv)
            };
        }
        let v = (z - law.zb) / amp;
        if cosh {
            v.max(1.0).acosh()
        } else {
            v.asinh()
        }
    };
    let c_v = law.c_virgin(e);
    // the pieces of one monotone branch from (x_lo, z_lo) toward z_hi along dir, appended in
    // the branch's order (reversed afterwards where dir < 0); `from_min`: z_lo its minimum
    let branch_pieces = |x_lo: f64, z_lo: f64, z_hi: f64, dir: f64, from_min: bool| {
        let mut out: Vec<(f64, f64, Piece)> = Vec::new();
        let mut x = x_lo;
        let mut z = z_lo;
        let push = |out: &mut Vec<(f64, f64, Piece)>, x0: f64, x1: f64, p: Piece| {
            if x1 != x0 {
                out.push((x0.min(x1), x0.max(x1), p));
            }
        };
        if z < law.zb {
            let slope = (2.0 * e / s.h).sqrt();
            let top = z_hi.min(law.zb);
            let x1 = x + dir * (top - z) / slope;
            push(
                &mut out,
                x,
                x1,
                Piece::Straight {
                    x0: x,
                    z0: z,
                    slope,
                    dir,
                    top: law.zb,
                },
            );
            x = x1;
            z = top;
        }
        if z < law.zu && z_hi > z {
            let top = z_hi.min(law.zu);
            let (u0, u1) = (if from_min { 0.0 } else { u_of(z) }, u_of(top));
            let x1 = x + dir * (u1 - u0) / om;
            push(
                &mut out,
                x,
                x1,
                Piece::Line {
                    zb: law.zb,
                    amp,
                    ln_amp,
                    cosh,
                    x0: x,
                    u0,
                    omega: om,
                    dir,
                },
            );
            x = x1;
            z = top;
        }
        if z_hi > z {
            let piece = if from_min && z_lo >= law.zu {
                let z_m = z_lo;
                let g = a * valley_half(law.n, c_v, a, z_hi).map_or(f64::NAN, |v| v.0);
                Piece::Curve {
                    curve: Curve {
                        k: law.k,
                        n: law.n,
                        r,
                        l: 1.0,
                        wheels: 2,
                        s: z_hi,
                        z_m,
                        z_c: z_hi,
                        ln_q: (z_m / z_hi).ln(),
                        x_c: g,
                        x0: 0.0,
                        h: s.h,
                        phi_s: 0.0,
                    },
                    x0: x,
                    xi0: 0.0,
                    dir,
                }
            } else {
                Piece::Rising {
                    c: c_v,
                    a,
                    z_lo: z,
                    z_hi,
                    x_lo: x,
                    dir,
                }
            };
            let ext = if from_min && z_lo >= law.zu {
                a * valley_half(law.n, c_v, a, z_hi).map_or(f64::NAN, |v| v.0)
            } else {
                a * monotone_integrals(law.n, c_v, a, z, z_hi).map_or(f64::NAN, |v| v.0)
            };
            push(&mut out, x, x + dir * ext, piece);
        }
        if dir < 0.0 {
            out.reverse();
        }
        out
    };
    match s.regime {
        Regime::Valley => {
            let zm = law.min_of(e);
            let dl = super::memory::branch(&law, s.h, (e, ln_neg_e), zm, s.z_l, true)
                .map_or(f64::NAN, |v| v.0);
            let x_min = s.x_l + dl;
            pieces.extend(branch_pieces(x_min, zm, s.z_l, -1.0, true));
            pieces.extend(branch_pieces(x_min, zm, s.z_r, 1.0, true));
        }
        _ => {
            let (_, z_lo, z_hi, x_lo, dir) = shallow_end(s);
            pieces.extend(branch_pieces(x_lo, z_lo, z_hi, dir, false));
        }
    }
}

/// Under the terrain's memory, each wheel's wrap pieces split where its laws change branch
/// (z = z_u: the virgin curve meets the line; z = z_b: the line meets the rebounded
/// surface): the pressure has kinks there, steep between them, so they are profile points.
fn split_wraps_at_laws(
    pieces: Vec<(f64, f64, Piece)>,
    xs: &[f64],
    r: f64,
    st: &GeneralState,
) -> Vec<(f64, f64, Piece)> {
    let mut out = Vec::with_capacity(pieces.len() + 4 * xs.len());
    for (a, b, piece) in pieces {
        let Piece::Wrap { i } = piece else {
            out.push((a, b, piece));
            continue;
        };
        let s = st.sinkage[i];
        let (neg, pos) = st.wheel_laws[i];
        // the rim's horizontal offset from the axis at sinkage z (none above the rim's
        // lowest point or deeper than its axis)
        let offset = |z: f64| {
            let d = s - z;
            (d > 0.0 && d < r).then(|| (d * (2.0 * r - d)).sqrt())
        };
        let mut cuts: Vec<f64> = [(neg, -1.0), (pos, 1.0)]
            .iter()
            .filter(|(law, _)| !law.is_virgin())
            .flat_map(|&(law, side)| [law.zu, law.zb].map(|z| offset(z).map(|o| xs[i] + side * o)))
            .flatten()
            .filter(|&x| x > a && x < b)
            .collect();
        cuts.sort_by(f64::total_cmp);
        let mut from = a;
        for x in cuts {
            out.push((from, x, piece));
            from = x;
        }
        out.push((from, b, piece));
    }
    out
}
