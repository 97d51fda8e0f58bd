//! Traction from a predicted pressure distribution (docs/model.md §12): the Janosi–Hanamoto
//! shear stress `τ = (c + p tan φ)(1 − e^(−j/K))` with shear displacement `j = i x'`, x'
//! counted from the front of the contact, integrated over a sampled profile.

use crate::profile::Curve;
use crate::quadrature::{gl16, GaussLegendre};

/// ∫ τ dx over the contact per unit track width (kN/m), for slip `slip` ∈ [0, 1]: the
/// pressure `p` (kN/m²) sampled at increasing `x` (m) and taken linear between samples, the
/// shear factor integrated by a 4-point Gauss rule on every interval (exact for a uniform
/// pressure up to the rule's error in e^(−i x'/K) over one interval, ~(i h/K)^8).
/// `front_at_max`: the front of the contact (where x' = 0) is the largest x.
pub fn thrust_per_width(
    x: &[f64],
    p: &[f64],
    cohesion: f64,
    tan_phi: f64,
    shear_modulus: f64,
    slip: f64,
    front_at_max: bool,
) -> f64 {
    if x.len() < 2 || slip == 0.0 {
        return 0.0;
    }
    let g = gl4();
    let front = if front_at_max { x[x.len() - 1] } else { x[0] };
    let rate = slip / shear_modulus;
    let mut total = 0.0;
    for w in 0..x.len() - 1 {
        let (a, b) = (x[w], x[w + 1]);
        if b <= a {
            continue;
        }
        let (pa, pb) = (p[w], p[w + 1]);
        total += g.integrate(a, b, |xi| {
            let pr = pa + (pb - pa) * (xi - a) / (b - a);
            let dist = (xi - front).abs();
            (cohesion + pr * tan_phi) * -(-rate * dist).exp_m1()
        });
    }
    total
}

/// 4-point Gauss–Legendre on [0, 1].
fn gl4() -> &'static GaussLegendre {
    static G: std::sync::OnceLock<GaussLegendre> = std::sync::OnceLock::new();
    G.get_or_init(|| GaussLegendre::new(4))
}

/// Wong's closed form for a uniform pressure over a contact of length `length` (m) and
/// width `width` (m) carrying `load` (kN): `(A c + W tan φ)[1 − (K/(i ℓ))(1 − e^(−iℓ/K))]`,
/// A = b ℓ (kN).
pub fn uniform_thrust(
    width: f64,
    length: f64,
    load: f64,
    cohesion: f64,
    tan_phi: f64,
    shear_modulus: f64,
    slip: f64,
) -> f64 {
    let full = width * length * cohesion + load * tan_phi;
    if slip == 0.0 {
        return 0.0;
    }
    let u = slip * length / shear_modulus;
    // 1 − (1 − e^{−u})/u without cancellation for small u
    let factor = if u < 1e-4 {
        u * (0.5 - u / 6.0)
    } else {
        1.0 + (-u).exp_m1() / u
    };
    full * factor
}

/// Quadrature nodes of one piece of the contact: (distance coordinate, p × weight).
type Nodes = Vec<(f64, f64)>;

/// The contact of a periodic solution laid out for the thrust integral (docs/model.md
/// §12.2): the pressure of one end wheel's outer side against the distance d from its axis,
/// and of one half-period against the distance u from mid-span, each on fixed nodes, so
/// that any slip costs only the exponentials of the shear factor.
pub struct PeriodicContact {
    /// outer side of an end wheel: (d, p w), d ∈ [0, r sin φ_s]
    outer: Nodes,
    /// one half-period: (u, p w), u ∈ [0, l] from mid-span
    half: Nodes,
    xs: f64,
    l: f64,
    periods: f64,
    /// contact length and ∫ p dx over it (per unit width)
    pub length: f64,
    pub load: f64,
}

impl PeriodicContact {
    pub fn new(c: &Curve) -> Self {
        let g = gl16();
        let (k, n, r, s) = (c.k, c.n, c.r, c.s);
        let xs = r * c.phi_s.sin();
        let p_wheel = |d: f64| {
            let z = c.z_wheel(d);
            if z > 0.0 {
                k * z.powf(n)
            } else {
                0.0
            }
        };
        // graded toward the zero-pressure end: xs − d = xs w^γ, p ∝ w^{γ n} there
        let gamma = (4.0 / n).clamp(2.0, 40.0);
        let mut outer = Vec::new();
        for panel in 0..2 {
            let (a, b) = (0.5 * panel as f64, 0.5 * (panel + 1) as f64);
            for (xi, wi) in g.x.iter().zip(&g.w) {
                let w = a + (b - a) * xi;
                let d = xs * (1.0 - w.powf(gamma));
                let jac = xs * gamma * w.powf(gamma - 1.0) * (b - a);
                outer.push((d, p_wheel(d) * jac * wi));
            }
        }
        if s >= r {
            outer.clear();
            for (xi, wi) in g.x.iter().zip(&g.w) {
                let d = xs * xi;
                outer.push((d, p_wheel(d) * xs * wi));
            }
        }
        let l = c.l;
        let mut half = Vec::new();
        // the wheel part, u ∈ [x_c, l]: smooth
        for (xi, wi) in g.x.iter().zip(&g.w) {
            let u = c.x_c + (l - c.x_c) * xi;
            half.push((u, p_wheel(l - u) * (l - c.x_c) * wi));
        }
        // the terrain part, u ∈ [x0, x_c]
        if c.ln_q == f64::NEG_INFINITY {
            // on the surface: z = [((1−n)/2) (u − x0)/A]^{2/(1−n)}, graded toward x0
            let span = c.x_c - c.x0;
            let gam = (4.0 * (1.0 - n) / (2.0 * n)).clamp(1.0, 40.0);
            for panel in 0..2 {
                let (a, b) = (0.5 * panel as f64, 0.5 * (panel + 1) as f64);
                for (xi, wi) in g.x.iter().zip(&g.w) {
                    let w = a + (b - a) * xi;
                    let u = c.x0 + span * w.powf(gam);
                    let jac = span * gam * w.powf(gam - 1.0) * (b - a);
                    let z = c.z_of_xi(u, None);
                    half.push((u, k * z.powf(n) * jac * wi));
                }
            }
        } else {
            // a valley: z = z_m + (z_c − z_m) t⁴, u = ξ(z), du = A dz / sqrt(z^{n+1} − z_m^{n+1}):
            // the integrand is smooth in t both where z − z_m ≪ z_m (like t) and where
            // z_m ≪ z − z_m, a valley close to the surface (like t^{2n+1})
            let a_coef = ((n + 1.0) * c.h / (2.0 * k)).sqrt();
            let z_m = c.z_m;
            let dz = c.z_c - z_m;
            for panel in 0..3 {
                let (a, b) = (panel as f64 / 3.0, (panel + 1) as f64 / 3.0);
                for (xi, wi) in g.x.iter().zip(&g.w) {
                    let t = a + (b - a) * xi;
                    let t2 = t * t;
                    let delta = dz * t2 * t2;
                    let z = z_m + delta;
                    // z^{n+1} − z_m^{n+1} without cancellation
                    let diff = if z_m > 0.0 && delta < z_m {
                        z_m.powf(n + 1.0) * ((n + 1.0) * (delta / z_m).ln_1p()).exp_m1()
                    } else {
                        z.powf(n + 1.0) - z_m.powf(n + 1.0)
                    };
                    let u = c.xi_of_z(z);
                    let jac = a_coef * 4.0 * dz * t2 * t / diff.sqrt() * (b - a);
                    half.push((u, k * z.powf(n) * jac * wi));
                }
            }
        }
        let periods = (c.wheels - 1) as f64;
        let mut pc = PeriodicContact {
            outer,
            half,
            xs,
            l,
            periods,
            length: 2.0 * l * periods + 2.0 * xs,
            load: 0.0,
        };
        pc.load = pc.laplace(0.0);
        pc
    }

    /// Q(λ) = ∫ p(x) e^{−λ x'} dx over the contact, x' from its front end (§12.2): the two
    /// outer sides and the periods summed as a geometric series.
    fn laplace(&self, lam: f64) -> f64 {
        let (xs, l) = (self.xs, self.l);
        let total = 2.0 * l * self.periods;
        let front: f64 = self
            .outer
            .iter()
            .map(|&(d, pw)| pw * (-lam * (xs - d)).exp())
            .sum();
        let rear: f64 = self
            .outer
            .iter()
            .map(|&(d, pw)| pw * (-lam * d).exp())
            .sum();
        // one period from its front axis, ξ = l ∓ u: e^{−λ(l−u)} + e^{−λ(l+u)}
        let period: f64 = self
            .half
            .iter()
            .map(|&(u, pw)| pw * ((-lam * (l - u)).exp() + (-lam * (l + u)).exp()))
            .sum();
        let series = if lam == 0.0 {
            self.periods
        } else {
            (-lam * total).exp_m1() / (-lam * 2.0 * l).exp_m1()
        };
        front + (-lam * xs).exp() * series * period + (-lam * (xs + total)).exp() * rear
    }

    /// [`PeriodicContact::thrust_per_width`] at every slip of `slips`. Equally spaced slips
    /// (the usual sweep) take the nodes' exponentials by a recurrence, e^{−λ_j a} =
    /// e^{−λ_0 a} (e^{−Δλ a})^j, one multiplication a node and slip (its round-off grows
    /// like j ε); others one exponential a node and slip.
    pub fn thrust_many(
        &self,
        cohesion: f64,
        tan_phi: f64,
        shear_modulus: f64,
        slips: &[f64],
    ) -> Vec<f64> {
        let m = slips.len();
        let spaced = m > 2 && {
            let d = slips[1] - slips[0];
            d > 0.0
                && slips
                    .windows(2)
                    .all(|w| ((w[1] - w[0]) - d).abs() <= 1e-12 * slips[m - 1].abs())
        };
        if !spaced {
            return slips
                .iter()
                .map(|&i| self.thrust_per_width(cohesion, tan_phi, shear_modulus, i))
                .collect();
        }
        let (xs, l) = (self.xs, self.l);
        let total = 2.0 * l * self.periods;
        let lam0 = slips[0] / shear_modulus;
        let dlam = (slips[1] - slips[0]) / shear_modulus;
        // every node's term as (value at λ_0, ratio per step), the three groups apart
        let terms = |a: &dyn Fn(f64) -> f64, nodes: &Nodes| -> Vec<(f64, f64)> {
            nodes
                .iter()
                .flat_map(|&(x, pw)| {
                    let e = a(x);
                    [(pw * (-lam0 * e).exp(), (-dlam * e).exp())]
                })
                .collect()
        };
        let mut front = terms(&|d| xs - d, &self.outer);
        let mut rear = terms(&|d| d, &self.outer);
        let mut period = terms(&|u| l - u, &self.half);
        period.extend(terms(&|u| l + u, &self.half));
        let len = self.length;
        let mut out = Vec::with_capacity(m);
        for &slip in slips {
            let sum = |v: &[(f64, f64)]| v.iter().map(|t| t.0).sum::<f64>();
            let lam = slip / shear_modulus;
            let q = if lam == 0.0 {
                self.load
            } else {
                let series = (-lam * total).exp_m1() / (-lam * 2.0 * l).exp_m1();
                sum(&front)
                    + (-lam * xs).exp() * series * sum(&period)
                    + (-lam * (xs + total)).exp() * sum(&rear)
            };
            out.push(if slip == 0.0 {
                0.0
            } else {
                let u = lam * len;
                let shear_len = if u < 1e-4 {
                    len * u * (0.5 - u / 6.0)
                } else {
                    len * (1.0 + (-u).exp_m1() / u)
                };
                cohesion * shear_len + tan_phi * (self.load - q)
            });
            for v in [&mut front, &mut rear, &mut period] {
                for t in v.iter_mut() {
                    t.0 *= t.1;
                }
            }
        }
        out
    }

    /// ∫ τ dx per unit width at slip `slip`: `c ℓ + tan φ Q(0) − [c E(λ) + tan φ Q(λ)]`,
    /// λ = i/K, E(λ) = ∫_0^ℓ e^{−λx'} dx'.
    pub fn thrust_per_width(
        &self,
        cohesion: f64,
        tan_phi: f64,
        shear_modulus: f64,
        slip: f64,
    ) -> f64 {
        if slip == 0.0 {
            return 0.0;
        }
        let lam = slip / shear_modulus;
        let len = self.length;
        // ∫_0^ℓ (1 − e^{−λx}) dx = ℓ (1 + (e^{−λℓ} − 1)/(λℓ)), the bracket by its series
        // where λℓ is small
        let u = lam * len;
        let shear_len = if u < 1e-4 {
            len * u * (0.5 - u / 6.0)
        } else {
            len * (1.0 + (-u).exp_m1() / u)
        };
        cohesion * shear_len + tan_phi * (self.load - self.laplace(lam))
    }
}

/// One point of a traction batch: per track, the thrust at every slip and the compaction
/// resistance (kN), with the point's track width and weight; or why there is none.
#[derive(Debug, Clone)]
pub enum TractionPoint {
    Ok {
        thrust: Vec<f64>,
        resistance: f64,
        weight: f64,
    },
    Failed {
        status: u8,
        message: String,
    },
}

/// Traction over a batch of periodic solutions (design × terrain points of `input`) at
/// every slip of `slips`: the pressure sweep in the core's lines, then each point's thrust
/// from its solved curve (§12.2), in parallel.
pub fn traction_batch(
    input: &crate::batch::BatchInput,
    pool: Option<&rayon::ThreadPool>,
    cohesion: f64,
    tan_phi: f64,
    shear_modulus: f64,
    slips: &[f64],
) -> Result<Vec<TractionPoint>, crate::error::Error> {
    use crate::batch::PointResult;
    use rayon::prelude::*;
    let solved = crate::batch::solve_batch(input, pool)?;
    let work = || {
        solved
            .par_iter()
            .enumerate()
            .map(|(i, r)| match r {
                PointResult::Ok(o, _) => match input.track(i) {
                    Ok(t) => {
                        let terrain = input.terrain(i);
                        let contact = PeriodicContact::new(&Curve::of(&t, terrain, o));
                        let b = t.track_width;
                        let (k, n) = (terrain.k, terrain.n);
                        TractionPoint::Ok {
                            thrust: contact
                                .thrust_many(cohesion, tan_phi, shear_modulus, slips)
                                .into_iter()
                                .map(|f| b * f)
                                .collect(),
                            resistance: b * k * o.sinkage.powf(n + 1.0) / (n + 1.0),
                            weight: t.weight,
                        }
                    }
                    Err(e) => TractionPoint::Failed {
                        status: crate::batch::Status::of(&e) as u8,
                        message: e.to_string(),
                    },
                },
                PointResult::Failed(e) => TractionPoint::Failed {
                    status: crate::batch::Status::of(e) as u8,
                    message: e.to_string(),
                },
            })
            .collect()
    };
    Ok(match pool {
        Some(p) => p.install(work),
        None => work(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_pressure_gives_the_closed_form() {
        // a uniform pressure on a fine grid: the routine against Wong's closed form
        let (b, l, w) = (0.5, 4.0, 100.0);
        let p0 = w / (b * l);
        let x: Vec<f64> = (0..=4000).map(|i| l * i as f64 / 4000.0).collect();
        let p = vec![p0; x.len()];
        for slip in [1e-6, 0.01, 0.1, 0.5, 1.0] {
            for front in [true, false] {
                let f = b * thrust_per_width(&x, &p, 2.0, 0.5, 0.025, slip, front);
                let want = uniform_thrust(b, l, w, 2.0, 0.5, 0.025, slip);
                assert!((f / want - 1.0).abs() < 1e-10, "slip {slip}: {f} vs {want}");
            }
        }
        assert_eq!(thrust_per_width(&x, &p, 2.0, 0.5, 0.025, 0.0, true), 0.0);
        // i l / K → ∞: the full A c + W tan φ
        let big = uniform_thrust(b, l, w, 2.0, 0.5, 1e-9, 1.0);
        assert!((big / (b * l * 2.0 + w * 0.5) - 1.0).abs() < 1e-9);
    }
}
