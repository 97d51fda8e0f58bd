//! The road wheel's part of a span (portion 2): its geometry at a sinkage and the wheel
//! integrals of eqs 40–42, written in σ = sin(φ/2).

use super::*;
use crate::numerics::{pow_pos, pw, x_minus_given_sin};
use crate::quadrature::{gl12, tanh_sinh, GaussLegendre, TanhSinh};

/// Road-wheel geometry at sinkage s: φ_s (eq. 43), and the wheel integrals of eqs 40–42
/// written in σ = sin(φ/2), where z = r cos φ − r + s = s − 2rσ², cos φ = 1 − 2σ² and
/// dφ = 2 dσ / sqrt(1 − σ²): no trigonometric function per node.
#[derive(Debug, Clone, Copy)]
pub struct Wheel {
    pub r: f64,
    pub s: f64,
    pub phi_s: f64,
    /// sin(φ_s / 2)
    sigma_s: f64,
}

impl Wheel {
    /// Where the wheel integrals are defined: r, s > 0 finite, 0 < n ≤ 10, 0 ≤ φ ≤ φ_s;
    /// outside, they are NaN at once.
    #[inline]
    pub(super) fn in_domain(&self, n: f64, phi: f64) -> bool {
        let finite_pos = |v: f64| v > 0.0 && v.is_finite();
        finite_pos(self.r)
            && finite_pos(self.s)
            && n > 0.0
            && n <= 10.0
            && phi >= 0.0
            && phi <= self.phi_s
    }

    pub fn new(r: f64, s: f64) -> Self {
        let (phi_s, sigma_s) = if s < r {
            let sig = (0.5 * s / r).sqrt();
            (2.0 * sig.asin(), sig)
        } else {
            (std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_1_SQRT_2)
        };
        Wheel {
            r,
            s,
            phi_s,
            sigma_s,
        }
    }

    /// sin φ_s = 2 σ_s sqrt(1 − σ_s²) (σ_s = sin(φ_s/2) ≤ 1/√2: no cancellation), without
    /// a sine.
    #[inline]
    pub fn sin_phi_s(&self) -> f64 {
        2.0 * self.sigma_s * (1.0 - self.sigma_s * self.sigma_s).sqrt()
    }

    /// z at σ = σ_s − d (d ≥ 0 the distance to the end of the contact), accurate for small d.
    #[inline]
    pub(super) fn z_from_end(&self, d: f64) -> f64 {
        if self.s < self.r {
            2.0 * self.r * d * (2.0 * self.sigma_s - d)
        } else {
            let sq2 = std::f64::consts::SQRT_2;
            (self.s - self.r) + self.r * (2.0 * sq2 * d - 2.0 * d * d)
        }
    }

    /// The integrand in σ: z^n cos φ dφ/dσ.
    #[inline]
    pub(super) fn integrand(&self, n: f64, sigma: f64, z: f64) -> f64 {
        let s2 = sigma * sigma;
        pow_pos(z, n) * (1.0 - 2.0 * s2) * 2.0 / (1.0 - s2).sqrt()
    }

    /// ∫_0^{φ_s} z^n cos φ dφ (eq. 42 / (b k r)).
    ///
    /// For s < r, with σ = σ_s x: z = s (1 − x²) and the integral is
    /// s^n σ_s ∫_0^1 (1 − x²)^n h(σ_s² x²) dx, h(u) = 2(1 − 2u)/sqrt(1 − u); h's power
    /// series against the moments M_j = ∫_0^1 (1 − x²)^n x^{2j} dx (a Beta-function
    /// recurrence) gives it exactly, without quadrature. For s ≥ r, tanh–sinh.
    pub fn k3(&self, n: f64) -> f64 {
        self.k3_d(n).0
    }

    /// ([`Wheel::k3`], ∂/∂s). The upper limit φ_s moves with s but z(φ_s) = 0, so
    /// ∂K3/∂s = n ∫_0^{φ_s} z^{n−1} cos φ dφ; from the series, with u = s/(2r):
    /// K3 = s^n u^{1/2} S(u) and ∂K3/∂s = n K3 / s + s^n (S / (2 u^{1/2}) + u^{1/2} S′) / (2r).
    pub fn k3_d(&self, n: f64) -> (f64, f64) {
        self.k3_d_acc(n, Accuracy::FULL)
    }

    /// [`Wheel::k3_d`] at an accuracy (the series' stopping point).
    pub fn k3_d_acc(&self, n: f64, acc: Accuracy) -> (f64, f64) {
        if !self.in_domain(n, self.phi_s) {
            return (f64::NAN, f64::NAN);
        }
        if n == 1.0 {
            return self.linear(self.phi_s);
        }
        if self.s >= self.r {
            let [k3, dk] = self.k3_with(n, tanh_sinh());
            return (k3, n * dk);
        }
        let u = self.sigma_s * self.sigma_s; // = s / (2r) < 1/2
                                             // M_0 = (√π / 2) Γ(n+1) / Γ(n+3/2)
        let mut m = BETA_M0.with(|c| {
            c.get(n, |n| {
                0.5 * std::f64::consts::PI.sqrt()
                    * (libm::lgamma(n + 1.0) - libm::lgamma(n + 1.5)).exp()
            })
        });
        let mut up = 1.0; // u^j
        let mut sum = H_COEFFS[0] * m;
        let mut dsum = 0.0; // u S'(u)
        for (j, &a_j) in H_COEFFS.iter().enumerate().skip(1) {
            let jf = j as f64;
            m *= (2.0 * jf - 1.0) / (2.0 * jf + 2.0 * n + 1.0);
            up *= u;
            let term = a_j * up * m;
            sum += term;
            dsum += jf * term;
            if term.abs() <= acc.0 * sum.abs() {
                break;
            }
        }
        let sn = pw(self.s, n);
        let k3 = sn * self.sigma_s * sum;
        let dk3 = n * k3 / self.s + sn * (0.5 * sum + dsum) / (self.sigma_s * 2.0 * self.r);
        (k3, dk3)
    }

    /// n = 1 in closed form: ∫_0^φ z cos φ dφ = r(φ/2 + sin 2φ / 4) + (s − r) sin φ, written
    /// r (4 (φ − sin φ) − (2φ − sin 2φ)) / 4 + s sin φ so that small angles lose nothing;
    /// ∂/∂s = sin φ (sin 2φ as 2 sin φ cos φ: one sin_cos in all).
    pub(super) fn linear(&self, phi: f64) -> (f64, f64) {
        let (sp, cp) = phi.sin_cos();
        let k = 0.25
            * self.r
            * (4.0 * x_minus_given_sin(phi, || sp)
                - x_minus_given_sin(2.0 * phi, || 2.0 * sp * cp))
            + self.s * sp;
        (k, sp)
    }

    /// [∫_0^{φ_s} z^n cos φ dφ, ∫_0^{φ_s} z^{n−1} cos φ dφ] with a given rule.
    pub fn k3_with(&self, n: f64, ts: &TanhSinh) -> [f64; 2] {
        ts.integrate_n(0.0, self.sigma_s, |sig, _, db| {
            let z = self.z_from_end(db);
            let v = self.integrand(n, sig, z);
            [v, v / z]
        })
    }

    /// ∫_0^{φ_c} z^n cos φ dφ (eq. 40 / (b k r)), given k3 = [`Wheel::k3`].
    pub fn k2(&self, n: f64, phi_c: f64, k3: f64) -> f64 {
        self.k2_d(n, phi_c, (k3, 0.0)).0
    }

    /// ([`Wheel::k2`], ∂/∂s at fixed φ_c) given ([`Wheel::k3`], ∂/∂s):
    /// ∂K2/∂s = n ∫_0^{φ_c} z^{n−1} cos φ dφ (∂K2/∂φ_c = z_c^n cos φ_c needs no integral).
    pub fn k2_d(&self, n: f64, phi_c: f64, k3: (f64, f64)) -> (f64, f64) {
        self.k2_d_acc(n, phi_c, k3, Accuracy::FULL)
    }

    /// [`Wheel::k2_d`] at an accuracy (the series' stopping point).
    pub fn k2_d_acc(&self, n: f64, phi_c: f64, k3: (f64, f64), acc: Accuracy) -> (f64, f64) {
        if !self.in_domain(n, phi_c) {
            return (f64::NAN, f64::NAN);
        }
        if n == 1.0 {
            return self.linear(phi_c);
        }
        if self.s < self.r {
            return self.k2_series(n, phi_c, k3, acc.0);
        }
        let [k2, dk2] = self.k2_with(n, phi_c, k3, gl12(), tanh_sinh());
        (k2, dk2)
    }

    /// [`Wheel::k2_d`] for s < r by power series, no transcendental function per term.
    ///
    /// With σ = σ_s x, a = σ_s² = s/(2r) < 1/2 and h(u) = 2(1 − 2u)/sqrt(1 − u):
    /// ∫_0^{φ_c} z^m cos φ dφ = s^m σ_s ∫_0^{x_c} (1 − x²)^m h(a x²) dx, x_c = sin(φ_c/2)/σ_s,
    /// for m = n (K2) and m = n − 1 (∂K2/∂s / n).
    /// * x_c² ≤ 1/2: the integrand is a power series in y = x² (radius 1, from (1 − y)^m):
    ///   (1 − y)^{n−1} (1 − a y)^{−1/2} = Σ g_j y^j by the recurrence its logarithmic
    ///   derivative gives, times 2(1 − 2ay), and times (1 − y) once more for m = n;
    ///   integrated term by term, Σ c_j x_c^{2j+1}/(2j+1).
    /// * x_c² > 1/2: K2 = K3 − ∫_{x_c}^1, and with w = 1 − x² the remainder is
    ///   ∫_0^{w_c} w^m Q(w) dw, Q(w) = (1 − 2a + 2aw)/(sqrt(1 − a + aw) sqrt(1 − w)) =
    ///   Σ q_j w^j (radius 1, positive terms), = Σ q_j w_c^{m+j+1}/(m+j+1).
    ///
    /// Either way the ratio of the series is at most 1/2: ≤ 60 terms to 1e-17.
    pub(super) fn k2_series(&self, n: f64, phi_c: f64, k3: (f64, f64), tol: f64) -> (f64, f64) {
        let a = self.sigma_s * self.sigma_s;
        let sigma_c = (0.5 * phi_c).sin();
        let xc2 = (sigma_c / self.sigma_s).powi(2);
        let sn1 = pow_pos(self.s, n - 1.0); // s^{n−1}
        let scale = sn1 * self.sigma_s;
        if xc2 <= 0.5 {
            let m = n - 1.0;
            let xc = xc2.sqrt();
            // g_j of (1 − y)^m (1 − a y)^{−1/2}
            let (mut g_prev, mut g) = (0.0, 1.0);
            let mut e_prev = 0.0; // e_{j−1}, e_j = 2(g_j − 2a g_{j−1})
            let mut xp = xc; // x_c^{2j+1}
            let (mut i_n, mut i_m) = (0.0, 0.0);
            for j in 0..SERIES_TERMS {
                let jf = j as f64;
                let e = 2.0 * (g - 2.0 * a * g_prev);
                let d = e - e_prev; // coefficients of (1 − y) times the series
                let w = xp * RECIP[2 * j];
                let (tn, tm) = (d * w, e * w);
                i_n += tn;
                i_m += tm;
                if j > 2 && tn.abs() <= tol * i_n.abs() && tm.abs() <= tol * i_m.abs() {
                    break;
                }
                let g_next = (((1.0 + a) * jf - m + 0.5 * a) * g
                    + (m * a - 0.5 * a - a * (jf - 1.0)) * g_prev)
                    * RECIP[j];
                g_prev = g;
                g = g_next;
                e_prev = e;
                xp *= xc2;
            }
            (self.s * scale * i_n, n * scale * i_m)
        } else {
            // (1 − x_c² carries the rounding of σ_s, relatively ~1e-16/w_c: K2 near φ_s is
            // that ill-conditioned in φ_s − φ_c for any method, and φ_c ≤ 0.9 φ_s in practice)
            let wc = 1.0 - xc2;
            let beta = a / (1.0 - a);
            // p_j of (1 + βw)^{−1/2} (1 − w)^{−1/2} (1 − a)^{−1/2}; q_j = (1−2a) p_j + 2a p_{j−1}
            let (mut p_prev, mut p) = (0.0, 1.0 / (1.0 - a).sqrt());
            let mut wp = pow_pos(wc, n); // w_c^{n+j}
            let (mut r_n, mut r_m) = (0.0, 0.0);
            let mut inv = 1.0 / n; // 1/(n + j)
            for (j, &recip) in RECIP.iter().enumerate().take(SERIES_TERMS) {
                let jf = j as f64;
                let q = (1.0 - 2.0 * a) * p + 2.0 * a * p_prev;
                let inv_next = 1.0 / (n + jf + 1.0);
                let tm = q * wp * inv;
                let tn = q * wp * wc * inv_next;
                inv = inv_next;
                r_n += tn;
                r_m += tm;
                if tn <= tol * r_n && tm <= tol * r_m {
                    break;
                }
                let p_next = ((1.0 - beta) * (jf + 0.5) * p + beta * jf * p_prev) * recip;
                p_prev = p;
                p = p_next;
                wp *= wc;
            }
            (k3.0 - self.s * scale * r_n, k3.1 - n * scale * r_m)
        }
    }

    /// [`Wheel::k2_d`] with given rules.
    pub fn k2_with(
        &self,
        n: f64,
        phi_c: f64,
        k3: (f64, f64),
        g: &GaussLegendre,
        ts: &TanhSinh,
    ) -> [f64; 2] {
        let sigma_c = (0.5 * phi_c).sin();
        if phi_c <= 0.5 * self.phi_s {
            let [v, dv] = g.integrate_n(0.0, sigma_c, |sig| {
                let z = self.z_from_end(self.sigma_s - sig);
                let v = self.integrand(n, sig, z);
                [v, v / z]
            });
            [v, n * dv]
        } else {
            // n ∫_{φc}^{φs} z^{n−1} cos φ dφ = (cot φ_c z_c^n − ∫_{φc}^{φs} z^n / sin²φ dφ) / r
            // by parts (z′ = −r sin φ; the end term vanishes at φ_s), which keeps the
            // integrand as regular as z^n where z → 0
            let [rem, by_parts] = ts.integrate_n(sigma_c, self.sigma_s, |sig, _, db| {
                let s2 = sig * sig;
                let zn = pow_pos(self.z_from_end(db), n);
                let dphi = 2.0 / (1.0 - s2).sqrt();
                [
                    zn * (1.0 - 2.0 * s2) * dphi,
                    zn * dphi / (4.0 * s2 * (1.0 - s2)),
                ]
            });
            let zcn = pw(self.z_from_end(self.sigma_s - sigma_c), n);
            let drem = (zcn / phi_c.tan() - by_parts) / self.r;
            [k3.0 - rem, k3.1 - drem]
        }
    }
}
