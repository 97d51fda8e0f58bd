//! Fixed quadrature rules: Gauss–Legendre (for smooth integrands on panels) and
//! tanh–sinh (for integrands with an algebraic singularity at an end point).
//! Nodes are computed once and cached.

use std::sync::OnceLock;

/// Gauss–Legendre rule on [0, 1]: (nodes, weights).
pub struct GaussLegendre {
    pub x: Vec<f64>,
    pub w: Vec<f64>,
}

impl GaussLegendre {
    /// Compute the n-point rule by Newton iteration on P_n (accurate to ~1e-16).
    pub fn new(n: usize) -> Self {
        let mut x = vec![0.0; n];
        let mut w = vec![0.0; n];
        let nf = n as f64;
        for i in 0..n.div_ceil(2) {
            let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, z);
                for j in 2..=n {
                    let jf = j as f64;
                    let p2 = ((2.0 * jf - 1.0) * z * p1 - (jf - 1.0) * p0) / jf;
                    p0 = p1;
                    p1 = p2;
                }
                let pn = if n == 1 { z } else { p1 };
                let pnm1 = if n == 1 { 1.0 } else { p0 };
                dp = nf * (z * pn - pnm1) / (z * z - 1.0);
                let dz = pn / dp;
                z -= dz;
                if dz.abs() < 1e-16 {
                    break;
                }
            }
            let wi = 2.0 / ((1.0 - z * z) * dp * dp);
            // map [-1, 1] -> [0, 1]
            x[i] = 0.5 * (1.0 - z);
            x[n - 1 - i] = 0.5 * (1.0 + z);
            w[i] = 0.5 * wi;
            w[n - 1 - i] = 0.5 * wi;
        }
        GaussLegendre { x, w }
    }

    /// ∫_a^b f.
    #[inline]
    pub fn integrate(&self, a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
        let h = b - a;
        let mut s = 0.0;
        for (xi, wi) in self.x.iter().zip(&self.w) {
            s += wi * f(a + h * xi);
        }
        s * h
    }

    /// ∫_a^b of N integrands evaluated together (sharing their costly parts).
    #[inline]
    pub fn integrate_n<const N: usize>(
        &self,
        a: f64,
        b: f64,
        mut f: impl FnMut(f64) -> [f64; N],
    ) -> [f64; N] {
        let h = b - a;
        let mut s = [0.0; N];
        for (xi, wi) in self.x.iter().zip(&self.w) {
            let v = f(a + h * xi);
            for (acc, vi) in s.iter_mut().zip(v) {
                *acc += wi * vi;
            }
        }
        s.map(|v| v * h)
    }
}

/// The cached n-point Gauss–Legendre rules on [0, 1], one function each.
macro_rules! gauss_legendre_rules {
    ($($name:ident = $n:literal: $doc:literal;)*) => {$(
        #[doc = $doc]
        pub fn $name() -> &'static GaussLegendre {
            static R: OnceLock<GaussLegendre> = OnceLock::new();
            R.get_or_init(|| GaussLegendre::new($n))
        }
    )*};
}

gauss_legendre_rules! {
    gl4 = 4: "4-point Gauss–Legendre on [0, 1] (rough evaluations).";
    gl5 = 5: "5-point Gauss–Legendre on [0, 1] (coarse evaluations).";
    gl6 = 6: "6-point Gauss–Legendre on [0, 1] (coarse evaluations).";
    gl8 = 8: "8-point Gauss–Legendre on [0, 1].";
    gl10 = 10: "10-point Gauss–Legendre on [0, 1].";
    gl12 = 12: "12-point Gauss–Legendre on [0, 1].";
    gl16 = 16: "16-point Gauss–Legendre on [0, 1].";
}

/// Tanh–sinh rule on [0, 1]; each node carries its distance to both ends, computed
/// without cancellation, so integrands singular at an end point can be evaluated exactly.
pub struct TanhSinh {
    /// (x, 1 − x, weight)
    pub nodes: Vec<(f64, f64, f64)>,
}

impl TanhSinh {
    /// Step h, truncated at |t| ≤ t_max.
    pub fn new(h: f64, t_max: f64) -> Self {
        let half_pi = std::f64::consts::FRAC_PI_2;
        let kmax = (t_max / h).ceil() as i64;
        let mut nodes = Vec::with_capacity((2 * kmax + 1) as usize);
        for k in -kmax..=kmax {
            let t = k as f64 * h;
            let u = half_pi * t.sinh();
            // x = (1 + tanh u)/2 = 1/(1 + e^{-2u}); 1 - x = 1/(1 + e^{2u})
            let x = 1.0 / (1.0 + (-2.0 * u).exp());
            let xc = 1.0 / (1.0 + (2.0 * u).exp());
            let cu = u.cosh();
            let w = h * 0.5 * half_pi * t.cosh() / (cu * cu);
            if w > 1e-300 && x > 0.0 && xc > 0.0 {
                nodes.push((x, xc, w));
            }
        }
        TanhSinh { nodes }
    }

    /// ∫_a^b f(x, x − a, b − x) dx.
    #[inline]
    pub fn integrate(&self, a: f64, b: f64, mut f: impl FnMut(f64, f64, f64) -> f64) -> f64 {
        let h = b - a;
        let mut s = 0.0;
        for &(x, xc, w) in &self.nodes {
            let da = h * x;
            let db = h * xc;
            let xx = if x < 0.5 { a + da } else { b - db };
            s += w * f(xx, da, db);
        }
        s * h
    }

    /// ∫_a^b of N integrands f(x, x − a, b − x) evaluated together.
    #[inline]
    pub fn integrate_n<const N: usize>(
        &self,
        a: f64,
        b: f64,
        mut f: impl FnMut(f64, f64, f64) -> [f64; N],
    ) -> [f64; N] {
        let h = b - a;
        let mut s = [0.0; N];
        for &(x, xc, w) in &self.nodes {
            let da = h * x;
            let db = h * xc;
            let xx = if x < 0.5 { a + da } else { b - db };
            for (acc, vi) in s.iter_mut().zip(f(xx, da, db)) {
                *acc += w * vi;
            }
        }
        s.map(|v| v * h)
    }
}

/// The default tanh–sinh rule (h = 0.15, |t| ≤ 3.0), accurate to ~1e-13 on end-point
/// algebraic singularities.
pub fn tanh_sinh() -> &'static TanhSinh {
    static R: OnceLock<TanhSinh> = OnceLock::new();
    R.get_or_init(|| TanhSinh::new(0.15, 3.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        let g = GaussLegendre::new(10);
        // degree 19 is exact for 10 points
        let v = g.integrate(0.0, 2.0, |x| x.powi(19));
        assert!((v - 2f64.powi(20) / 20.0).abs() / v < 1e-14);
        let wsum: f64 = g.w.iter().sum();
        assert!((wsum - 1.0).abs() < 1e-15);
    }

    #[test]
    fn tanh_sinh_handles_endpoint_singularities() {
        let ts = tanh_sinh();
        // ∫_0^1 x^{0.2} dx = 1/1.2 ; ∫_0^1 (1-x)^{0.3} dx = 1/1.3
        let v = ts.integrate(0.0, 1.0, |_, da, _| da.powf(0.2));
        assert!((v - 1.0 / 1.2).abs() < 1e-14, "{v}");
        // an integrable blow-up needs a longer tail: ∫_0^1 x^{-1/2} dx = 2
        let long = TanhSinh::new(0.1, 4.0);
        let v = long.integrate(0.0, 1.0, |_, da, _| da.powf(-0.5));
        assert!((v - 2.0).abs() < 1e-13, "{v}");
        let v = ts.integrate(0.0, 1.0, |_, _, db| db.powf(0.3));
        assert!((v - 1.0 / 1.3).abs() < 1e-14, "{v}");
        let v = ts.integrate(0.0, std::f64::consts::PI, |x, _, _| x.sin());
        assert!((v - 2.0).abs() < 1e-14, "{v}");
    }
}
