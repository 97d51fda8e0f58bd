//! The reduced system and its solution (docs/model.md §6).
//!
//! Unknowns y = (ln s, logit θ, v) with φ_c = θ φ_s, 0 < θ < 1, and the shape variable v:
//! * n ≥ 1: v = ln(−ln q), q = z_m / z_c ∈ (0, 1);
//! * n < 1: the signed variable w = 1 − e^{−v} of docs/model.md §6: q = w^{2/(1−n)} for w ≥ 0
//!   and, for w < 0, q = 0 with the track lying on the surface over |x| ≤ x0 = −w l
//!   ("beyond the paper"). Writing w through v keeps full precision in 1 − w, which
//!   matters for n close to 1 where w = q^{(1−n)/2} is close to 1 for every q.
//!
//! H follows from (20); the residuals are (18), (38) and (45). Every iterate is physical by
//! construction. Newton's iteration (analytic Jacobian, backtracking line search)
//! converges from generic starts over the whole domain tested;
//! where it does not, a continuation in k from soft terrain takes over.

use crate::error::{Error, Result};
use crate::params::{Geometry, Terrain, TrackSystem};
use crate::section::{shape_integral_dlq, span_integrals, x_minus_sin, Wheel};
use crate::suspension::{Suspension, SuspensionState};
use nalgebra::{Matrix3, Vector3};

/// Relative residual at which Newton's iteration counts as converged (it then goes on
/// while the residual still shrinks, down to [`POLISHED`]).
pub const TOLERANCE: f64 = 1e-12;

/// Relative residual at which the polishing after [`TOLERANCE`] stops (round-off level).
pub const POLISHED: f64 = 1e-13;

/// The largest relative residual, evaluated afresh at the returned unknowns, of any
/// solution the solver returns: above it a solve is a failure whatever else happened.
pub const ACCEPT: f64 = 1e-9;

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

/// The problem: track system, terrain, geometry and the precomputed hard-ground quantities.
pub struct Problem<'a> {
    pub track: &'a TrackSystem,
    pub terrain: Terrain,
    pub geometry: Geometry,
    pub susp: Suspension<'a>,
    l: f64,
    /// Which meaning the shape unknown has: the signed w of n < 1 (true) or ln(−ln q).
    liftoff_branch: bool,
}

impl<'a> Problem<'a> {
    /// Validate and set up.
    pub fn new(track: &'a TrackSystem, terrain: Terrain, geometry: Geometry) -> Result<Self> {
        track.validate()?;
        terrain.validate()?;
        if !track.is_periodic() {
            return Err(Error::invalid(
                "cg_offset",
                track.cg_offset,
                "0 with equal wheel spacing and equal springs for the periodic model \
                 (this track system needs the general model)",
            ));
        }
        Ok(Problem {
            track,
            terrain,
            geometry,
            susp: Suspension::new(track),
            l: track.half_spacing(),
            liftoff_branch: terrain.n < 1.0,
        })
    }

    /// The same track system on another terrain (validated), keeping the hard-ground
    /// set-up: a sweep over terrains alone builds it once.
    pub fn set_terrain(&mut self, terrain: Terrain) -> Result<()> {
        terrain.validate()?;
        self.terrain = terrain;
        self.liftoff_branch = terrain.n < 1.0;
        Ok(())
    }

    /// The same problem with other parameters but the unknowns' meaning kept (for
    /// differentiating at fixed unknowns across n = 1).
    pub fn with_branch_of(mut self, other: &Problem) -> Self {
        self.liftoff_branch = other.liftoff_branch;
        self
    }

    /// Whether the residuals of a state are at round-off (below [`POLISHED`]): Newton stops
    /// there (a further step would only follow the noise).
    pub fn polished(&self, st: &State) -> bool {
        st.residual() < POLISHED
    }

    /// Whether the shape unknown is the signed w of n < 1 (lift-off possible) rather than
    /// ln(−ln q); warm starts and derivatives must stay on one branch.
    pub fn liftoff_capable(&self) -> bool {
        self.liftoff_branch
    }

    /// (s, θ, 1 − θ, ln q, x0) from the unknowns; None if outside the physical domain.
    fn decode(&self, y: &Vector3<f64>) -> Option<(f64, f64, f64, f64, f64)> {
        let s = y[0].exp();
        let theta = 1.0 / (1.0 + (-y[1]).exp());
        let omt = 1.0 / (1.0 + y[1].exp());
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

    /// Evaluate the system at y (the suspension geometry solved from `near`'s, when given).
    pub fn evaluate(&self, y: &Vector3<f64>, near: Option<&State>) -> Result<State> {
        self.evaluate_impl(y, near.map(Seed::from_state), false)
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
        let (st, j) = self.evaluate_impl(y, near.map(Seed::from_state), true)?;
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
        let z_c = if s < r {
            2.0 * r * (0.5 * phi_s * (1.0 + theta)).sin() * (0.5 * phi_s * omt).sin()
        } else {
            (s - r) + r * phi_c.cos()
        };
        let q = lq.exp();
        let qn1 = (np1 * lq).exp(); // q^{n+1}
        let omq = -(np1 * lq).exp_m1(); // 1 − q^{n+1}
        let tan_c = phi_c.tan();
        let zcn = z_c.powf(n); // z_c^n
        let h = 2.0 * k * zcn * z_c * omq / (np1 * tan_c * tan_c);
        let c = omq.sqrt() / tan_c;
        let [i_shape, e_hat, e_lq, e_c] = span_integrals(n, lq, c);
        let x_curve = z_c * c * i_shape;
        let x_c = self.l - r * phi_c.sin();
        let f18 = (x_c - x0 - x_curve) / self.l;
        let cos_c = phi_c.cos();
        let t0s = h / cos_c;
        let (susp, trig) =
            self.susp
                .solve_with_trig(t0s, self.geometry, seed.map(|s| s.guess(t0s)))?;
        let take_up = self.susp.take_up(t0s, &susp, &trig);
        let (slope, susp_rate) = self.susp.take_up_slope(t0s, self.geometry, &susp, &trig)?;
        let e = z_c * e_hat;
        let gain = 2.0 * nm1 * (e + r * x_minus_sin(phi_c));
        let k3 = wheel.k3_d(n);
        let k2 = wheel.k2_d(n, phi_c, k3);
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
            let (dz_s, dz_phi) = (1.0, -r * phi_c.sin());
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
            let dphis_ds = if s < r { 1.0 / (r * phi_s.sin()) } else { 0.0 };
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
            },
            jac,
        ))
    }

    /// (d ln q / dv, d x0 / dv) for the shape unknown v (see [`Problem::decode`]).
    fn shape_derivatives(&self, v: f64) -> (f64, f64) {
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

    /// Generic starting points, tried in turn: the uniform-pressure sinkage and a
    /// moderately curved track first, then a softer and a firmer variant.
    pub fn starting_points(&self) -> Vec<Vector3<f64>> {
        let t = self.track;
        let Terrain { k, n } = self.terrain;
        let np1 = n + 1.0;
        let zbar = (t.nominal_pressure() / k).powf(1.0 / n);
        let r = t.road_wheel_radius;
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
    fn shape_variable(&self, lq: f64, x0: f64) -> f64 {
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

    /// Forward-difference Jacobian of the scaled residuals at (y, st): the fallback where
    /// the analytic one is not finite.
    fn jacobian(&self, y: &Vector3<f64>, st: &State) -> std::result::Result<Matrix3<f64>, String> {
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

    /// Newton's iteration from y0 with the analytic Jacobian and a backtracking line search
    /// on the sum of squared scaled residuals. Once the residual is below [`TOLERANCE`] one
    /// last step is taken by a value-only evaluation (kept if it is better), so that the
    /// root is reached to round-off and different starts give the same digits; the
    /// iteration stops at once at round-off ([`Problem::polished`]).
    ///
    /// Every state it returns is an evaluation at the returned unknowns, with that
    /// evaluation's residuals; a run that ends without reaching [`TOLERANCE`] (line search
    /// failed, stagnation, iteration limit) returns its last iterate only if that is within
    /// [`ACCEPT`], and fails otherwise.
    pub fn newton(&self, y0: Vector3<f64>, max_iter: usize) -> NewtonResult {
        let mut y = y0;
        let (mut st, mut jac) = match self.evaluate_with_jacobian(&y, None) {
            Ok(s) => s,
            Err(e) => {
                return Err(NewtonFailure {
                    iterations: 0,
                    residual: f64::INFINITY,
                    reason: FailureReason::StartNotAdmissible(reason_of(&e)),
                })
            }
        };
        let merit = |s: &State| s.f.iter().map(|v| v * v).sum::<f64>();
        let mut it = 0;
        let reason = loop {
            if self.polished(&st) {
                return Ok(Converged::new(y, st, it, jac));
            }
            if it == max_iter {
                break FailureReason::IterationLimit;
            }
            let worst = st.residual();
            let fv = Vector3::new(st.f[0], st.f[1], st.f[2]);
            let Some(mut dy) = jac.lu().solve(&fv).map(|d| -d) else {
                break FailureReason::SingularJacobian;
            };
            it += 1;
            if worst < TOLERANCE {
                // the last step to round-off: its value alone decides
                if let Ok(next) = self.evaluate(&(y + dy), Some(&st)) {
                    if next.residual() < worst {
                        return Ok(Converged::new(y + dy, next, it, jac));
                    }
                }
                return Ok(Converged::new(y, st, it, jac));
            }
            let caps = [1.0, 3.0, 2.0];
            let mut scale: f64 = 1.0;
            for i in 0..3 {
                if dy[i].abs() > caps[i] {
                    scale = scale.min(caps[i] / dy[i].abs());
                }
            }
            dy *= scale;
            let m0 = merit(&st);
            let mut lam = 1.0;
            let mut accepted = None;
            for _ in 0..40 {
                let yt = y + dy * lam;
                if let Ok(trial) = self.evaluate_with_jacobian(&yt, Some(&st)) {
                    let m = merit(&trial.0);
                    if m < (1.0 - 1e-4 * lam) * m0 || (lam < 1e-3 && m < m0) {
                        accepted = Some((yt, trial));
                        break;
                    }
                }
                lam *= 0.5;
            }
            let Some((yt, (s, j))) = accepted else {
                break FailureReason::LineSearchFailed;
            };
            let tiny = (yt - y).amax() < 1e-15;
            y = yt;
            st = s;
            jac = j;
            if tiny && !self.polished(&st) && st.residual() >= TOLERANCE {
                break FailureReason::Stagnated;
            }
        };
        let worst = st.residual();
        if worst <= ACCEPT {
            return Ok(Converged::new(y, st, it, jac));
        }
        Err(NewtonFailure {
            iterations: it,
            residual: worst,
            reason,
        })
    }
}

/// Where the suspension solve starts: a nearby state, moved along dx/dT0s when known.
#[derive(Debug, Clone, Copy)]
struct Seed {
    x: SuspensionState,
    t0s: f64,
    rate: [f64; 4],
}

impl Seed {
    fn from_state(st: &State) -> Self {
        Seed {
            x: st.susp,
            t0s: st.t0s,
            rate: st.susp_rate,
        }
    }

    /// The first-order prediction at t0s (the nearby state itself without a rate).
    fn guess(&self, t0s: f64) -> SuspensionState {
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

/// The short reason of a core error (without the "did not converge" preamble).
fn reason_of(e: &Error) -> String {
    match e {
        Error::NoConvergence { reason, .. } => reason.clone(),
        other => other.to_string(),
    }
}

/// A converged Newton run: the unknowns, the state evaluated there, the iterations, and
/// the Jacobian at the last evaluation that had one (the returned point, or the point a
/// last value-only step started from).
#[derive(Debug, Clone)]
pub struct Converged {
    pub y: Vector3<f64>,
    pub state: State,
    pub iterations: usize,
    pub jacobian: Matrix3<f64>,
}

impl Converged {
    fn new(y: Vector3<f64>, state: State, iterations: usize, jacobian: Matrix3<f64>) -> Self {
        Converged {
            y,
            state,
            iterations,
            jacobian,
        }
    }
}

/// Why a Newton run stopped short of a solution.
#[derive(Debug, Clone, PartialEq)]
pub enum FailureReason {
    /// The start could not be evaluated (outside the domain, the geometry failing there).
    StartNotAdmissible(String),
    /// The Jacobian could not be factored.
    SingularJacobian,
    /// No step along the Newton direction reduced the residuals.
    LineSearchFailed,
    /// The steps became vanishingly small above the tolerance.
    Stagnated,
    /// The iteration budget ran out.
    IterationLimit,
}

impl std::fmt::Display for FailureReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FailureReason::StartNotAdmissible(why) => {
                write!(f, "start point not admissible ({why})")
            }
            FailureReason::SingularJacobian => f.write_str("singular Jacobian"),
            FailureReason::LineSearchFailed => f.write_str("line search failed"),
            FailureReason::Stagnated => f.write_str("stagnated"),
            FailureReason::IterationLimit => f.write_str("iteration limit"),
        }
    }
}

/// How a Newton run failed.
#[derive(Debug, Clone)]
pub struct NewtonFailure {
    /// Iterations spent.
    pub iterations: usize,
    /// Largest relative residual at the last iterate.
    pub residual: f64,
    /// What went wrong.
    pub reason: FailureReason,
}

/// Newton's outcome.
pub type NewtonResult = std::result::Result<Converged, NewtonFailure>;

/// The outcome of a solve: the state plus the solver's account of itself.
#[derive(Debug, Clone)]
pub struct Solution {
    pub state: State,
    /// The unknowns y = (ln s, logit θ, v) at the solution.
    pub unknowns: Vector3<f64>,
    /// The Jacobian of the scaled residuals in y at the last evaluation that had one (the
    /// solution, or the point a last value-only step started from).
    pub jacobian: Matrix3<f64>,
    pub iterations: usize,
    /// Largest relative residual of (18), (38), (45) of the state, which is an evaluation
    /// at [`Solution::unknowns`]: at most [`ACCEPT`], as a rule below [`TOLERANCE`].
    pub residual: f64,
    /// Whether a continuation in k was needed.
    pub continuation: bool,
}

/// A starting point: the unknowns of a nearby solution (or a prediction from several).
#[derive(Debug, Clone, Copy)]
pub struct Start {
    pub y: Vector3<f64>,
}

/// Solve one track system on one terrain, from no starting point.
pub fn solve(track: &TrackSystem, terrain: Terrain, geometry: Geometry) -> Result<Solution> {
    let p = Problem::new(track, terrain, geometry)?;
    solve_problem(&p, None)
}

fn finish(c: Converged, iterations: usize, continuation: bool) -> Solution {
    let residual = c.state.residual();
    Solution {
        state: c.state,
        unknowns: c.y,
        jacobian: c.jacobian,
        iterations,
        residual,
        continuation,
    }
}

/// Solve with an optional starting point (the unknowns of a nearby solution).
pub fn solve_problem(p: &Problem, start: Option<Start>) -> Result<Solution> {
    let starts: Vec<Start> = start.into_iter().collect();
    solve_from(p, &starts)
}

/// The attempts of one solve: iterations spent, the best failure, and the best run that
/// ended within [`ACCEPT`] but not [`TOLERANCE`] (taken only if no start does better).
struct Attempts {
    iterations: usize,
    failure: Option<NewtonFailure>,
    fallback: Option<Converged>,
}

impl Attempts {
    /// Record a run; a converged run below [`TOLERANCE`] is returned for the caller to finish.
    fn record(&mut self, run: NewtonResult) -> Option<Converged> {
        match run {
            Ok(c) => {
                self.iterations += c.iterations;
                if c.state.residual() < TOLERANCE {
                    return Some(c);
                }
                let better = self
                    .fallback
                    .as_ref()
                    .is_none_or(|f| c.state.residual() < f.state.residual());
                if better {
                    self.fallback = Some(c);
                }
            }
            Err(e) => {
                self.iterations += e.iterations;
                if self
                    .failure
                    .as_ref()
                    .is_none_or(|f| e.residual < f.residual)
                {
                    self.failure = Some(e);
                }
            }
        }
        None
    }

    fn error(&self, p: &Problem, reason: String) -> Error {
        Error::NoConvergence {
            iterations: self.iterations,
            residual: self.failure.as_ref().map_or(f64::INFINITY, |f| f.residual),
            reason: format!("{reason}{}", geometry_diagnosis(p)),
        }
    }

    fn failure_reason(&self) -> String {
        self.failure
            .as_ref()
            .map_or_else(String::new, |f| f.reason.to_string())
    }
}

/// Solve trying the given starting points first (each for a few iterations), then the
/// generic ones, then a continuation in k.
pub fn solve_from(p: &Problem, starts: &[Start]) -> Result<Solution> {
    solve_from_budget(p, starts, 15)
}

/// [`solve_from`] with `budget` Newton iterations for each given start.
pub fn solve_from_budget(p: &Problem, starts: &[Start], budget: usize) -> Result<Solution> {
    let mut tries = Attempts {
        iterations: 0,
        failure: None,
        fallback: None,
    };
    // the generic starting points are only worked out when the given ones fail
    let given = starts.iter().map(|&s| (s, budget));
    let generic = std::iter::once(())
        .flat_map(|_| p.starting_points().into_iter().map(|y| (Start { y }, 60)));
    for (s0, max_iter) in given.chain(generic) {
        if let Some(c) = tries.record(p.newton(s0.y, max_iter)) {
            return Ok(finish(c, tries.iterations, false));
        }
    }
    if let Some(c) = tries.fallback.take() {
        return Ok(finish(c, tries.iterations, false));
    }
    // continuation in k from soft terrain (uniform sinkage of half the wheel radius)
    let t = p.track;
    let n = p.terrain.n;
    let k_target = p.terrain.k;
    let k_soft = t.nominal_pressure() / (0.5 * t.road_wheel_radius).powf(n);
    let mut k = k_soft.min(k_target);
    let at_k = |k: f64| Problem {
        track: t,
        terrain: Terrain { k, n },
        geometry: p.geometry,
        susp: p.susp.clone(),
        l: p.l,
        liftoff_branch: p.liftoff_branch,
    };
    let soft = at_k(k);
    let mut y = None;
    for y0 in soft.starting_points() {
        match soft.newton(y0, 80) {
            Ok(c) => {
                tries.iterations += c.iterations;
                y = Some(c.y);
                break;
            }
            Err(e) => tries.iterations += e.iterations,
        }
    }
    let Some(mut y) = y else {
        return Err(tries.error(
            p,
            format!(
                "no solution from the generic starting points ({}) nor on softer terrain; the \
             uniform-pressure sinkage (NGP/k)^(1/n) is {:.4e} m for a road-wheel radius of {} m",
                tries.failure_reason(),
                (t.nominal_pressure() / k_target).powf(1.0 / n),
                t.road_wheel_radius
            ),
        ));
    };
    let mut ratio: f64 = 2.0;
    let mut steps = 0;
    while (k - k_target).abs() > 1e-15 * k_target {
        let k_next = if k < k_target {
            (k * ratio).min(k_target)
        } else {
            (k / ratio).max(k_target)
        };
        match at_k(k_next).newton(y, 40) {
            Ok(c) => {
                tries.iterations += c.iterations;
                y = c.y;
                k = k_next;
                ratio = (ratio * 1.5).min(4.0);
            }
            Err(e) => {
                tries.iterations += e.iterations;
                ratio = ratio.sqrt();
                if ratio < 1.0001 {
                    let why = format!("continuation in k stalled at k = {k:.6e} ({})", e.reason);
                    tries.failure = Some(e);
                    return Err(tries.error(p, why));
                }
            }
        }
        steps += 1;
        if steps > 400 {
            return Err(tries.error(p, "continuation in k took too many steps".into()));
        }
    }
    let run = p.newton(y, 40);
    if let Some(c) = tries.record(run) {
        return Ok(finish(c, tries.iterations, true));
    }
    match tries.fallback.take() {
        Some(c) => Ok(finish(c, tries.iterations, true)),
        None => Err(tries.error(p, tries.failure_reason())),
    }
}

/// Where a solve fails because the suspension geometry leaves the model on the way (soft
/// springs on soft ground), say so: the span tension above which the geometry has no
/// admissible state and the track angles there.
fn geometry_diagnosis(p: &Problem) -> String {
    let Some((limit, x)) = p.susp.tension_limit(p.geometry) else {
        return String::new();
    };
    let (alpha, beta) = p.susp.angles(&x);
    format!(
        "; the suspension geometry has no admissible state above a span tension of {limit:.4} \
         kN/m ({:.3} T0), where the track angle is {:.2} deg at the sprocket and {:.2} deg at \
         the idler and the suspension compressed by {:.4} m (the model needs both angles in \
         (0, 90) deg and the track rising from the end road wheels to both): this design on \
         this terrain probably leaves the model",
        limit / p.track.initial_tension,
        alpha.to_degrees(),
        beta.to_degrees(),
        x.da
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::paper_vehicle;

    /// Newton's outcomes are named: a start outside the domain, a budget of no iterations
    /// from a start that is not a solution; a converged run's state is a fresh evaluation.
    #[test]
    fn newton_names_its_outcome() {
        let t = paper_vehicle("I").unwrap();
        let p = Problem::new(&t, Terrain { k: 2000.0, n: 0.8 }, Geometry::Exact).unwrap();
        let bad = p.newton(Vector3::new(f64::NAN, 0.0, 0.0), 10).unwrap_err();
        assert!(
            matches!(bad.reason, FailureReason::StartNotAdmissible(_)),
            "{bad:?}"
        );
        assert!(bad
            .to_owned()
            .reason
            .to_string()
            .starts_with("start point not admissible"));
        let y0 = p.starting_points()[0];
        let none = p.newton(y0, 0).unwrap_err();
        assert_eq!(none.reason, FailureReason::IterationLimit);
        assert!(none.residual > ACCEPT);
        let ok = p.newton(y0, 60).unwrap();
        let fresh = p.evaluate(&ok.y, None).unwrap();
        assert!(ok.state.residual() < TOLERANCE && fresh.residual() < TOLERANCE);
        assert!((ok.state.s / fresh.s - 1.0).abs() < 1e-13);
    }
}
