//! The unknowns: the state they determine, their decoding into (s, θ, ln q, x0) and the
//! generic starting points (docs/model.md §6).

use super::Problem;
use crate::params::Terrain;
use crate::section::Accuracy;
use crate::suspension::SuspensionState;
use nalgebra::Vector3;

/// Everything derived from one value of the unknowns.
#[derive(Debug, Clone)]
pub struct State {
    /// s, maximum sinkage (under the road-wheel axes), m.
    pub s: f64,
    /// φ_s, angle at which the outer wheel meets the surface (eq. 43), rad.
    pub phi_s: f64,
    /// φ_c, junction angle, rad.
    pub phi_c: f64,
    /// ln(z_m / z_c); −∞ when the track lies on the surface between wheels.
    pub ln_q: f64,
    /// z_m, minimum sinkage (mid-span), m.
    pub z_m: f64,
    /// z_c, sinkage at the junction, m.
    pub z_c: f64,
    /// x0, half-length of the part lying on the surface with zero pressure, m.
    pub x0: f64,
    /// x_c, horizontal position of the junction from mid-span, m.
    pub x_c: f64,
    /// H, horizontal track tension, kN/m.
    pub h: f64,
    /// T0s, track tension in the free spans, kN/m.
    pub t0s: f64,
    /// Suspension state (Δa, Δc, α, β).
    pub susp: SuspensionState,
    /// d(Δa, Δc, δα, δβ)/dT0s: predicts the suspension state of the next iterate.
    pub susp_rate: [f64; 4],
    /// R1, R2, R3 reactions, kN.
    pub r1: f64,
    pub r2: f64,
    pub r3: f64,
    /// Growth of the track between the front and rear wheel axes, m (eq. 37).
    pub length_gain: f64,
    /// Shortening of the rest of the track, m (eq. 24).
    pub length_take_up: f64,
    /// Scaled residuals used by Newton: (18)/l, (38)/L, (45)/W.
    pub f: [f64; 3],
    /// Relative residuals: (18) relative to l, (45) to W, (38) relative to the larger of the
    /// length gain and T0s |d(take-up)/dT0s| (the relative change of T0s that would close
    /// the length balance, where that is the larger; see [`length_scale`]).
    pub rel: [f64; 3],
    /// The accuracy the state was evaluated at ([`Accuracy::FULL`] for every state a solve
    /// returns; coarser only for the first iterates of a solve).
    pub accuracy: Accuracy,
}

/// The size that the residual of (38) is relative to: the larger of the length gain and
/// T0s |du/dT0s|, u the take-up. The second is the change of the take-up for a relative
/// change of one in T0s, so a residual below ε·(this) means T0s is known to ~ε relative;
/// it keeps the measure meaningful where T0s is close to T0 (the length change is then
/// small, but T0s is still determined to full precision).
pub fn length_scale(gain: f64, t0s: f64, slope: f64) -> f64 {
    gain.abs().max((t0s * slope).abs()).max(f64::MIN_POSITIVE)
}

impl State {
    /// The largest relative residual of (18), (38), (45).
    pub fn residual(&self) -> f64 {
        self.rel.iter().cloned().fold(0.0, f64::max)
    }
}

impl Problem<'_> {
    /// (s, θ, 1 − θ, ln q, x0) from the unknowns; None if outside the physical domain.
    pub(super) fn decode(&self, y: &Vector3<f64>) -> Option<(f64, f64, f64, f64, f64)> {
        let s = y[0].exp();
        // θ = 1/(1 + e^{−y1}), 1 − θ = e^{−y1} θ (both without cancellation)
        let e = (-y[1]).exp();
        let theta = 1.0 / (1.0 + e);
        let omt = e * theta;
        let n = self.terrain.n;
        let (lq, x0) = if self.liftoff_capable() {
            let v = y[2];
            if v.is_nan() {
                return None;
            }
            if v > 0.0 {
                // ln w = ln(1 − e^{−v})
                (2.0 / (1.0 - n) * (-(-v).exp()).ln_1p(), 0.0)
            } else {
                (f64::NEG_INFINITY, (-v).exp_m1() * self.l)
            }
        } else {
            (-(y[2].exp()), 0.0)
        };
        if !(s.is_finite() && s > 0.0 && theta > 0.0 && omt > 0.0) || lq.is_nan() || lq >= 0.0 {
            return None;
        }
        Some((s, theta, omt, lq, x0))
    }

    /// Generic starting points, tried in turn: the uniform-pressure sinkage and a
    /// moderately curved track first, then a softer and a firmer variant.
    ///
    /// For small n the uniform-pressure sinkage (NGP/k)^(1/n) is orders of magnitude below
    /// the wheels' (heavy clay, n = 0.13: 2·10⁻¹⁰ m against 2 mm): where the sinkage of a
    /// wheel carrying its share alone on its own contact, `W/(2N) = b k √(2 r) s^(n+1/2)
    /// · 2/(2n+1)` (a start: the factor is ∫(1 − u²)^n du within 30 % for n ≤ 1/2), is more
    /// than ten times it, the points are taken about that one instead.
    pub fn starting_points(&self) -> Vec<Vector3<f64>> {
        let t = self.track;
        let Terrain { k, n } = self.terrain;
        let np1 = n + 1.0;
        let r = t.road_wheel_radius;
        let uniform = (t.nominal_pressure() / k).powf(1.0 / n);
        let share = 0.5 * t.weight / f64::from(t.road_wheels);
        let alone = (share * (2.0 * n + 1.0) / (2.0 * t.track_width * k * (2.0 * r).sqrt()))
            .powf(1.0 / (n + 0.5));
        let zbar = if alone > 10.0 * uniform && alone.is_finite() {
            alone / 1.5
        } else {
            uniform
        };
        let shape_var = |q: f64| self.shape_variable(q.ln(), 0.0);
        let point = |f: f64, theta: f64, q: f64| {
            Vector3::new((f * zbar).ln(), (theta / (1.0 - theta)).ln(), shape_var(q))
        };
        let mut pts: Vec<Vector3<f64>> = [(1.3, 0.4, 0.3), (1.0, 0.25, 0.7), (2.5, 0.6, 0.05)]
            .iter()
            .map(|&(f, theta, q)| point(f, theta, q))
            .collect();
        // tension-consistent starts: q chosen so that the span tension is 1.2 T0 by eq. (20)
        for &(f, theta) in &[(1.2, 0.4), (1.0, 0.2), (2.0, 0.6)] {
            let s = f * zbar;
            let phi_s = crate::section::Wheel::new(r, s).phi_s;
            let phi_c: f64 = theta * phi_s;
            let z_c = r * phi_c.cos() - r + s;
            let h = 1.2 * t.initial_tension * phi_c.cos();
            let omq = h * np1 * phi_c.tan().powi(2) / (2.0 * k * z_c.powf(np1));
            let q = (1.0 - omq.clamp(1e-6, 1.0 - 1e-12)).powf(1.0 / np1);
            pts.push(point(f, theta, q));
        }
        pts
    }

    /// The shape unknown v for ln q (and x0 when q = 0).
    pub(super) fn shape_variable(&self, lq: f64, x0: f64) -> f64 {
        if self.liftoff_capable() {
            if x0 > 0.0 {
                -(x0 / self.l).ln_1p()
            } else {
                // v = −ln(1 − w), w = q^{(1−n)/2}
                -(-(0.5 * (1.0 - self.terrain.n) * lq).exp_m1()).ln()
            }
        } else {
            (-lq).max(1e-300).ln()
        }
    }

    /// (d ln q / dv, d x0 / dv) for the shape unknown v (see [`Problem::decode`]).
    pub(super) fn shape_derivatives(&self, v: f64) -> (f64, f64) {
        if !self.liftoff_capable() {
            (-v.exp(), 0.0)
        } else if v > 0.0 {
            // ln q = 2/(1−n) ln(1 − e^{−v})
            (2.0 / (1.0 - self.terrain.n) / v.exp_m1(), 0.0)
        } else {
            // x0 = (e^{−v} − 1) l
            (0.0, -(-v).exp() * self.l)
        }
    }
}
