//! The difference Jacobian, where the analytic one is not finite.

use super::newton::reason_of;
use super::{Problem, State};
use nalgebra::{Matrix3, Vector3};

impl Problem<'_> {
    /// Forward-difference Jacobian of the scaled residuals at (y, st): the fallback where
    /// the analytic one is not finite.
    pub(super) fn jacobian(
        &self,
        y: &Vector3<f64>,
        st: &State,
    ) -> std::result::Result<Matrix3<f64>, String> {
        let mut jac = Matrix3::zeros();
        for j in 0..3 {
            let hstep = 1e-7 * (1.0 + y[j].abs());
            let mut yp = *y;
            yp[j] += hstep;
            let (sp, sign) = match self.evaluate(&yp, Some(st)) {
                Ok(s) => (s, 1.0),
                Err(_) => {
                    yp[j] = y[j] - hstep;
                    match self.evaluate(&yp, Some(st)) {
                        Ok(s) => (s, -1.0),
                        Err(e) => return Err(format!("Jacobian: {}", reason_of(&e))),
                    }
                }
            };
            for i in 0..3 {
                jac[(i, j)] = sign * (sp.f[i] - st.f[i]) / hstep;
            }
        }
        Ok(jac)
    }
}
