//! The residuals (18), (38), (45) at a value of the unknowns, and their analytic Jacobian
//! (docs/model.md §6).

use super::{length_scale, Problem, State};
use crate::error::{Error, Result};
use crate::numerics::x_minus_sin;
use crate::params::Terrain;
use crate::section::{shape_integral_dlq, span_integrals_acc, Accuracy, Wheel};
use crate::suspension::SuspensionState;
use nalgebra::{Matrix3, Vector3};

impl Problem<'_> {
    /// Evaluate the system at y (the suspension geometry solved from `near`'s, when given).
    pub fn evaluate(&self, y: &Vector3<f64>, near: Option<&State>) -> Result<State> {
        self.evaluate_impl(y, near.map(Seed::from_state), false, Accuracy::FULL)
            .map(|(st, _)| st)
    }

    /// Evaluate the system and its Jacobian ∂f/∂y (analytic: the derivatives of the
    /// integrals come from the same quadrature nodes, the suspension's by implicit
    /// differentiation), falling back to differences where the analytic one is not finite.
    pub fn evaluate_with_jacobian(
        &self,
        y: &Vector3<f64>,
        near: Option<&State>,
    ) -> Result<(State, Matrix3<f64>)> {
        self.evaluate_with_jacobian_acc(y, near, Accuracy::FULL)
    }

    /// [`Problem::evaluate_with_jacobian`] at an accuracy: the state records it, and only
    /// a full one is ever returned as a solution.
    pub fn evaluate_with_jacobian_acc(
        &self,
        y: &Vector3<f64>,
        near: Option<&State>,
        acc: Accuracy,
    ) -> Result<(State, Matrix3<f64>)> {
        let (st, j) = self.evaluate_impl(y, near.map(Seed::from_state), true, acc)?;
        match j {
            Some(j) if j.iter().all(|v| v.is_finite()) => Ok((st, j)),
            _ => {
                let j = self
                    .jacobian(y, &st)
                    .map_err(|reason| Error::NoConvergence {
                        iterations: 0,
                        residual: st.residual(),
                        reason,
                    })?;
                Ok((st, j))
            }
        }
    }

    fn evaluate_impl(
        &self,
        y: &Vector3<f64>,
        seed: Option<Seed>,
        want_jacobian: bool,
        acc: Accuracy,
    ) -> Result<(State, Option<Matrix3<f64>>)> {
        let bad = |why: &str| Error::NoConvergence {
            iterations: 0,
            residual: f64::NAN,
            reason: why.to_string(),
        };
        let (s, theta, omt, lq, x0) = self
            .decode(y)
            .ok_or_else(|| bad("iterate left the domain"))?;
        let t = self.track;
        let Terrain { k, n } = self.terrain;
        let np1 = n + 1.0;
        let r = t.road_wheel_radius;
        let b = t.track_width;
        let nm1 = t.road_wheels as f64 - 1.0;
        let wheel = Wheel::new(r, s);
        let phi_s = wheel.phi_s;
        let phi_c = theta * phi_s;
        let (sin_c, cos_c) = phi_c.sin_cos();
        let tan_c = sin_c / cos_c;
        let z_c = if s < r {
            2.0 * r * (0.5 * phi_s * (1.0 + theta)).sin() * (0.5 * phi_s * omt).sin()
        } else {
            (s - r) + r * cos_c
        };
        let q = lq.exp();
        let qn1 = (np1 * lq).exp(); // q^{n+1}
        let omq = -(np1 * lq).exp_m1(); // 1 − q^{n+1}
        let zcn = z_c.powf(n); // z_c^n
        let h = 2.0 * k * zcn * z_c * omq / (np1 * tan_c * tan_c);
        let c = omq.sqrt() / tan_c;
        let [i_shape, e_hat, e_lq, e_c] = span_integrals_acc(n, lq, c, acc);
        let x_curve = z_c * c * i_shape;
        let x_c = self.l - r * sin_c;
        let f18 = (x_c - x0 - x_curve) / self.l;
        let t0s = h / cos_c;
        // the geometry's Newton error is of order its last step squared
        let step_tol = (0.1 * acc.tolerance().sqrt()).max(1e-9);
        let (susp, trig) = self.susp.solve_with_trig_tol(
            t0s,
            self.geometry,
            seed.map(|s| s.guess(t0s)),
            step_tol,
        )?;
        let take_up = self.susp.take_up(t0s, &susp, &trig);
        let (slope, susp_rate) = self.susp.take_up_slope(t0s, self.geometry, &susp, &trig)?;
        let e = z_c * e_hat;
        let gain = 2.0 * nm1 * (e + r * x_minus_sin(phi_c));
        let k3 = wheel.k3_d_acc(n, acc);
        let k2 = wheel.k2_d_acc(n, phi_c, k3, acc);
        let r1 = b * h * tan_c;
        let r2 = b * k * r * k2.0;
        let r3 = b * k * r * k3.0;
        let load = 4.0 * (nm1 * (r1 + r2) + r3);
        let big_l = t.road_wheel_span;
        let w = t.weight;
        let f = [f18, (gain - take_up) / big_l, (load - w) / w];
        let scale = length_scale(gain, t0s, slope);
        let rel = [f18.abs(), (gain - take_up).abs() / scale, f[2].abs()];
        if !(f.iter().all(|v| v.is_finite())) {
            return Err(bad("non-finite residual"));
        }
        let jac = if want_jacobian {
            // partial derivatives in the physical variables (s, φ_c, ln q, x0) ...
            let sec2 = 1.0 + tan_c * tan_c;
            let (dz_s, dz_phi) = (1.0, -r * sin_c);
            let domq = -np1 * qn1; // ∂(1 − q^{n+1})/∂ln q
            let dh = [
                h * np1 / z_c * dz_s,
                h * (np1 / z_c * dz_phi - 2.0 * sec2 / tan_c),
                h * domq / omq,
            ];
            let di = shape_integral_dlq(n, lq, i_shape);
            let dxcurve = [
                x_curve / z_c * dz_s,
                x_curve * (dz_phi / z_c - sec2 / tan_c),
                z_c / tan_c * (0.5 * domq / omq.sqrt() * i_shape + omq.sqrt() * di),
            ];
            let dt0s = [dh[0] / cos_c, dh[1] / cos_c + t0s * tan_c, dh[2] / cos_c];
            let dc = [0.0, -c * sec2 / tan_c, 0.5 * c * domq / omq];
            let de = [
                e_hat * dz_s,
                e_hat * dz_phi + z_c * e_c * dc[1],
                z_c * (e_lq + e_c * dc[2]),
            ];
            let dgain = [
                2.0 * nm1 * de[0],
                2.0 * nm1 * (de[1] + r * (1.0 - cos_c)),
                2.0 * nm1 * de[2],
            ];
            let dr1 = [
                b * dh[0] * tan_c,
                b * (dh[1] * tan_c + h * sec2),
                b * dh[2] * tan_c,
            ];
            let dr2 = [b * k * r * k2.1, b * k * r * zcn * cos_c, 0.0];
            let dr3 = [b * k * r * k3.1, 0.0, 0.0];
            let mut dp = Matrix3::zeros(); // rows: residuals; columns: s, φ_c, ln q
            for jj in 0..3 {
                dp[(0, jj)] = -dxcurve[jj] / self.l;
                dp[(1, jj)] = (dgain[jj] - slope * dt0s[jj]) / big_l;
                dp[(2, jj)] = 4.0 * (nm1 * (dr1[jj] + dr2[jj]) + dr3[jj]) / w;
            }
            dp[(0, 1)] -= r * cos_c / self.l;
            // ... and the physical variables in the unknowns y
            let dphis_ds = if s < r {
                1.0 / (r * wheel.sin_phi_s())
            } else {
                0.0
            };
            let (dlq_dv, dx0_dv) = self.shape_derivatives(y[2]);
            let mut dy = Matrix3::zeros();
            dy[(0, 0)] = s;
            dy[(1, 0)] = theta * dphis_ds * s;
            dy[(1, 1)] = phi_s * theta * omt;
            dy[(2, 2)] = if lq == f64::NEG_INFINITY { 0.0 } else { dlq_dv };
            let mut j = dp * dy;
            // x0 enters (18) only
            j[(0, 2)] -= dx0_dv / self.l;
            Some(j)
        } else {
            None
        };
        Ok((
            State {
                s,
                phi_s,
                phi_c,
                ln_q: lq,
                z_m: z_c * q,
                z_c,
                x0,
                x_c,
                h,
                t0s,
                susp,
                susp_rate,
                r1,
                r2,
                r3,
                length_gain: gain,
                length_take_up: take_up,
                f,
                rel,
                accuracy: acc,
            },
            jac,
        ))
    }
}

/// Where the suspension solve starts: a nearby state, moved along dx/dT0s when known.
#[derive(Debug, Clone, Copy)]
pub(super) struct Seed {
    x: SuspensionState,
    t0s: f64,
    rate: [f64; 4],
}

impl Seed {
    pub(super) fn from_state(st: &State) -> Self {
        Seed {
            x: st.susp,
            t0s: st.t0s,
            rate: st.susp_rate,
        }
    }

    /// The first-order prediction at t0s (the nearby state itself without a rate).
    pub(super) fn guess(&self, t0s: f64) -> SuspensionState {
        let dt = t0s - self.t0s;
        if !dt.is_finite() || self.rate == [0.0; 4] {
            return self.x;
        }
        // (a prediction outside the model falls back to hard ground in the geometry solve)
        SuspensionState {
            da: self.x.da + self.rate[0] * dt,
            dc: self.x.dc + self.rate[1] * dt,
            dalpha: self.x.dalpha + self.rate[2] * dt,
            dbeta: self.x.dbeta + self.rate[3] * dt,
        }
    }
}
