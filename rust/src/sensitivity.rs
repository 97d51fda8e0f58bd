//! Sensitivities of the outputs to every input, by implicit differentiation of the
//! converged system: with F(y, θ) = 0 the residuals (18, 38, 45) in the unknowns y and the
//! parameters θ, dy/dθ = −F_y⁻¹ F_θ and dg/dθ = g_y dy/dθ + g_θ for every output g(y, θ).
//! F_y is Newton's analytic Jacobian at the converged y; F_θ, g_y and g_θ are partial
//! derivatives of the residual and output functions there, by fourth-order (Richardson)
//! central differences of those functions — no re-solving, truncation ~h⁴ with h ~ 1e−3
//! relative, so ~1e−12, and round-off ~ε/h —: not exact, but accurate to ~1e−10 (tested
//! against sixth-order differences of full solves to 1e−9, docs/model.md §7). The
//! suspension geometry inside F is solved to round-off at each evaluation, so it is
//! differentiated implicitly too. Count fields (road wheels, rollers) get the finite
//! change to the next integer (a second solve) instead.

use crate::batch::Field;
use crate::error::{Error, Result};
use crate::numerics::richardson;
use crate::outputs::{Outputs, COLUMN_NAMES};
use crate::params::{Geometry, Terrain, TrackSystem};
use crate::solve::{solve_problem, Problem, Solution, State};
use nalgebra::{DMatrix, Vector3};

/// The outputs differentiated, by their public names.
pub const SENS_OUTPUTS: [&str; 11] = [
    "sinkage",
    "min_sinkage",
    "junction_sinkage",
    "mmp",
    "mgp",
    "horizontal_tension",
    "track_tension",
    "suspension_compression",
    "tensioner_compression",
    "max_slope_deg",
    "average_slope_deg",
];

/// A parameter the outputs of either model are differentiated with respect to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Param {
    /// A numeric field of the track system (the CG offset among them).
    Track(Field),
    /// One of the given upper-run support spacings.
    Span(usize),
    /// The spring of road wheel i (the general model).
    Stiffness(usize),
    K,
    N,
}

impl Param {
    pub fn name(&self) -> String {
        match self {
            Param::Track(f) => f.name().to_string(),
            Param::Span(i) => format!("upper_spans[{i}]"),
            Param::Stiffness(i) => format!("wheel_stiffness[{i}]"),
            Param::K => "k".into(),
            Param::N => "n".into(),
        }
    }

    fn get(&self, t: &TrackSystem, terrain: &Terrain) -> f64 {
        match self {
            Param::Track(f) => f.get(t),
            Param::Span(i) => t.upper_spans.as_ref().map_or(f64::NAN, |s| s[*i]),
            Param::Stiffness(i) => t
                .wheel_stiffness
                .as_ref()
                .map_or(t.suspension_stiffness, |s| s[*i]),
            Param::K => terrain.k,
            Param::N => terrain.n,
        }
    }

    pub(crate) fn set(&self, t: &mut TrackSystem, terrain: &mut Terrain, v: f64) -> Result<()> {
        match self {
            Param::Track(f) => f.apply(t, v)?,
            Param::Span(i) => {
                if let Some(s) = t.upper_spans.as_mut() {
                    s[*i] = v;
                }
            }
            Param::Stiffness(i) => {
                let n = t.road_wheels as usize;
                let springs = t
                    .wheel_stiffness
                    .get_or_insert_with(|| vec![t.suspension_stiffness; n]);
                springs[*i] = v;
            }
            Param::K => terrain.k = v,
            Param::N => terrain.n = v,
        }
        Ok(())
    }
}

/// The finite changes of the outputs for one more / one fewer of a count field.
#[derive(Debug, Clone)]
pub struct CountStep {
    pub field: Field,
    /// y(N + 1) − y(N), per output.
    pub up: Option<Vec<f64>>,
    /// y(N − 1) − y(N), per output.
    pub down: Option<Vec<f64>>,
}

/// Sensitivities of one solved state.
#[derive(Debug, Clone)]
pub struct Sensitivity {
    /// The base values of the outputs, in the order of [`SENS_OUTPUTS`].
    pub values: Vec<f64>,
    /// The continuous parameters (those that enter: finite stiffnesses only).
    pub params: Vec<Param>,
    /// Their base values (angles in degrees).
    pub param_values: Vec<f64>,
    /// d output / d parameter, outputs × params (per degree for the angles).
    pub derivative: DMatrix<f64>,
    /// The count fields and the change of every output from N to N + 1 and to N − 1
    /// (None where that count is not a valid design or does not solve).
    pub steps: Vec<CountStep>,
    /// The base solution.
    pub solution: Solution,
}

/// Where each of [`SENS_OUTPUTS`] stands in [`COLUMN_NAMES`], looked up once.
fn output_columns() -> &'static [usize] {
    static IDX: std::sync::OnceLock<Vec<usize>> = std::sync::OnceLock::new();
    IDX.get_or_init(|| {
        SENS_OUTPUTS
            .iter()
            .map(|name| {
                COLUMN_NAMES
                    .iter()
                    .position(|c| c == name)
                    .expect("every sensitivity output is a column")
            })
            .collect()
    })
}

fn output_vector(track: &TrackSystem, terrain: Terrain, st: &State) -> Vec<f64> {
    let cols = Outputs::from_state(track, terrain, st).columns();
    output_columns().iter().map(|&i| cols[i]).collect()
}

/// The continuous parameters of a track system and terrain.
pub fn parameters(track: &TrackSystem) -> Vec<Param> {
    let mut ps: Vec<Param> = Field::sweepable(false)
        .filter(|f| !f.is_count())
        .filter(|f| f.get(track).is_finite())
        .map(Param::Track)
        .collect();
    if let Some(s) = &track.upper_spans {
        ps.extend((0..s.len()).map(Param::Span));
    }
    ps.push(Param::K);
    ps.push(Param::N);
    ps
}

/// Sensitivities of the outputs of `track` on `terrain`.
pub fn sensitivity(
    track: &TrackSystem,
    terrain: Terrain,
    geometry: Geometry,
) -> Result<Sensitivity> {
    let base = Problem::new(track, terrain, geometry)?;
    let sol = solve_problem(&base, None)?;
    sensitivity_at(&base, sol, true)
}

/// The relative step of the partial derivatives: ~ε^{1/5}, where the fourth-order
/// difference's truncation (~h⁴) and round-off (~ε/h) balance.
const STEP: f64 = 1e-3;

/// Sensitivities around an already converged solution.
/// `with_steps`: also the finite changes for one more road wheel / roller (two solves).
pub fn sensitivity_at(base: &Problem, sol: Solution, with_steps: bool) -> Result<Sensitivity> {
    let (track, terrain, geometry) = (base.track, base.terrain, base.geometry);
    let y = sol.unknowns;
    let g0 = output_vector(track, terrain, &sol.state);
    let nout = g0.len();
    let fail = |what: &str| Error::NoConvergence {
        iterations: sol.iterations,
        residual: sol.residual,
        reason: format!("sensitivity: cannot evaluate the system {what}"),
    };
    // F_y: the analytic Jacobian, evaluated at the solution (Newton's last step to
    // round-off is value-only, so it carries none); g_y by Richardson differences
    let (_, fy) = base
        .evaluate_with_jacobian(&y, Some(&sol.state))
        .map_err(|_| fail("at the solution"))?;
    let mut gy = DMatrix::zeros(nout, 3);
    for j in 0..3 {
        let h = STEP * (1.0 + y[j].abs());
        let g_at = |d: f64| -> Result<Vec<f64>> {
            let mut yd = y;
            yd[j] += d;
            let st = base
                .evaluate(&yd, Some(&sol.state))
                .map_err(|_| fail("near the solution"))?;
            Ok(output_vector(track, terrain, &st))
        };
        let d = richardson(h, g_at)?;
        for i in 0..nout {
            gy[(i, j)] = d[i];
        }
    }
    let lu = fy.lu();
    let params = parameters(track);
    let mut derivative = DMatrix::zeros(nout, params.len());
    let mut param_values = Vec::with_capacity(params.len());
    for (j, p) in params.iter().enumerate() {
        let v = p.get(track, &terrain);
        param_values.push(v);
        let mut h = STEP * v.abs().max(1e-3);
        if *p == Param::N && base.liftoff_capable() {
            h = h.min(0.25 * (1.0 - terrain.n)); // stay on this side of n = 1
        }
        // the residuals (3) and the outputs, as one vector, at the parameter moved by d
        let f_and_g = |d: f64| -> Result<Vec<f64>> {
            let val = v + d;
            let mut t = track.clone();
            let mut te = terrain;
            p.set(&mut t, &mut te, val)?;
            let pr = Problem::new(&t, te, geometry)?.with_branch_of(base);
            let st = pr
                .evaluate(&y, Some(&sol.state))
                .map_err(|_| fail(&format!("at {} = {val}", p.name())))?;
            let mut out = st.f.as_slice().to_vec();
            out.extend(output_vector(&t, te, &st));
            Ok(out)
        };
        let d = richardson(h, f_and_g)?;
        let ft = Vector3::new(d[0], d[1], d[2]);
        let dy = lu.solve(&ft).ok_or_else(|| fail("(singular Jacobian)"))? * -1.0;
        for i in 0..nout {
            let gt = d[3 + i];
            derivative[(i, j)] = gt + (0..3).map(|c| gy[(i, c)] * dy[c]).sum::<f64>();
        }
    }
    // count fields: the finite change to the next integer above and below
    let mut steps = Vec::new();
    let counts: &[Field] = if with_steps {
        &[Field::RoadWheels, Field::Rollers]
    } else {
        &[]
    };
    let start = crate::solve::Start { y: sol.unknowns };
    let change_at = |f: Field, delta: f64| -> Option<Vec<f64>> {
        let mut t = track.clone();
        f.apply(&mut t, f.get(track) + delta).ok()?;
        if f == Field::Rollers {
            // a given set of spans fixes the roller count; another count means equal spans
            t.upper_spans = None;
        }
        // warm start from the base solution: the shape changes little
        let p = Problem::new(&t, terrain, geometry).ok()?;
        let s = solve_problem(&p, Some(start)).ok()?;
        Some(
            output_vector(&t, terrain, &s.state)
                .iter()
                .zip(&g0)
                .map(|(a, b)| a - b)
                .collect(),
        )
    };
    for &f in counts {
        steps.push(CountStep {
            field: f,
            up: change_at(f, 1.0),
            down: change_at(f, -1.0),
        });
    }
    Ok(Sensitivity {
        values: g0,
        params,
        param_values,
        derivative,
        steps,
        solution: sol,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::paper_vehicle;

    /// Every derivative against sixth-order differences of full solves (each warm-started
    /// from the base solution, so that all share its digits).
    fn check(track: &TrackSystem, terrain: Terrain) {
        let sens = sensitivity(track, terrain, Geometry::Exact).unwrap();
        let base = Problem::new(track, terrain, Geometry::Exact).unwrap();
        let start = crate::solve::Start {
            y: sens.solution.unknowns,
        };
        let mut worst: f64 = 0.0;
        for (j, p) in sens.params.iter().enumerate() {
            let v = sens.param_values[j];
            let mut h = 5e-3 * v.abs().max(1e-2);
            if *p == Param::N && base.liftoff_capable() {
                h = h.min(0.1 * (1.0 - terrain.n));
            }
            let solve_at = |val: f64| {
                let mut t = track.clone();
                let mut te = terrain;
                p.set(&mut t, &mut te, val).unwrap();
                let pr = Problem::new(&t, te, Geometry::Exact).unwrap();
                let s = solve_problem(&pr, Some(start)).unwrap();
                output_vector(&t, te, &s.state)
            };
            let (p3, p2, p1) = (
                solve_at(v + 3.0 * h),
                solve_at(v + 2.0 * h),
                solve_at(v + h),
            );
            let (m1, m2, m3) = (
                solve_at(v - h),
                solve_at(v - 2.0 * h),
                solve_at(v - 3.0 * h),
            );
            for i in 0..sens.values.len() {
                // sixth order: truncation ~h⁶, round-off of the solves ~1e-13 / h
                let fd =
                    (45.0 * (p1[i] - m1[i]) - 9.0 * (p2[i] - m2[i]) + (p3[i] - m3[i])) / (60.0 * h);
                let an = sens.derivative[(i, j)];
                // compare as elasticities (θ/y) dy/dθ: relative 1e-9, and 1e-11 absolute for
                // effects too small to resolve relatively (and identically zero outputs)
                let y = sens.values[i].abs();
                if y == 0.0 {
                    assert!(
                        an.abs() <= 1e-12 && fd.abs() <= 1e-9,
                        "{}: {an} {fd}",
                        SENS_OUTPUTS[i]
                    );
                    continue;
                }
                let (ea, ef) = (an * v / y, fd * v / y);
                let err = (ea - ef).abs();
                worst = worst.max(err / ef.abs().max(1e-2));
                assert!(
                    err <= 1e-9 * ef.abs() + 1e-11,
                    "d {} / d {}: implicit {an:e} vs solves {fd:e} (elasticities {ea:e} {ef:e}, error {err:e})",
                    SENS_OUTPUTS[i],
                    p.name()
                );
            }
        }
        eprintln!("worst relative deviation: {worst:e}");
    }

    #[test]
    fn derivatives_match_finite_differences_of_solves() {
        check(&paper_vehicle("I").unwrap(), Terrain { k: 2000.0, n: 1.0 });
        check(&paper_vehicle("III").unwrap(), Terrain { k: 900.0, n: 0.7 });
        check(
            &paper_vehicle("II").unwrap(),
            Terrain { k: 20000.0, n: 0.5 },
        ); // lift-off, fixed tensioner
        let mut spans = paper_vehicle("V").unwrap();
        spans.upper_spans = Some(vec![3.1]);
        check(&spans, Terrain { k: 3000.0, n: 1.3 });
    }

    #[test]
    fn signs_for_the_paper_vehicles() {
        for name in crate::presets::PAPER_VEHICLES {
            let t = paper_vehicle(name).unwrap();
            let s = sensitivity(&t, Terrain { k: 2000.0, n: 1.0 }, Geometry::Exact).unwrap();
            let mmp = SENS_OUTPUTS.iter().position(|&o| o == "mmp").unwrap();
            let w = s
                .params
                .iter()
                .position(|p| *p == Param::Track(Field::Weight))
                .unwrap();
            assert!(s.derivative[(mmp, w)] > 0.0, "{name}");
            let st = &s.steps[0];
            assert_eq!(st.field, Field::RoadWheels);
            if let Some(up) = &st.up {
                assert!(
                    up[mmp] < 0.0,
                    "{name}: one more road wheel should lower the MMP"
                );
            }
            let down = st
                .down
                .as_ref()
                .expect("one fewer road wheel is a valid design here");
            assert!(
                down[mmp] > 0.0,
                "{name}: one fewer road wheel should raise the MMP"
            );
        }
    }

    #[test]
    fn infinite_stiffness_has_no_derivative() {
        let t = paper_vehicle("II").unwrap(); // fixed tensioning wheel
        let s = sensitivity(&t, Terrain { k: 2000.0, n: 1.0 }, Geometry::Exact).unwrap();
        assert!(!s.params.contains(&Param::Track(Field::TensionerStiffness)));
        assert!(s.params.contains(&Param::Track(Field::SuspensionStiffness)));
        let dc = SENS_OUTPUTS
            .iter()
            .position(|&o| o == "tensioner_compression")
            .unwrap();
        for j in 0..s.params.len() {
            assert_eq!(s.derivative[(dc, j)], 0.0);
        }
    }
}
