//! Sensitivities of the general model (docs/model.md §11.6): derivatives of its scalar
//! outputs with respect to the CG offset, each wheel's spring stiffness, the continuous
//! track fields and the terrain, by Richardson-extrapolated central differences of full
//! solves warm-started from the solution (its inverse Jacobian, Broyden-updated). Every
//! perturbed solve is polished to round-off, so the derivatives carry ~1e−9 relative error.

use crate::batch::Field;
use crate::error::{Error, Result};
use crate::general::{solve_general, GeneralOutputs, GeneralProblem, GeneralSolution, Layout};
use crate::numerics::richardson;
use crate::params::{Terrain, TrackSystem};
use crate::sensitivity::Param;

/// The outputs differentiated, in the units of the public API.
pub const GENERAL_SENS_OUTPUTS: [&str; 8] = [
    "sinkage",
    "min_sinkage",
    "mmp",
    "peak_pressure",
    "mgp",
    "pitch_deg",
    "idler_tension",
    "sprocket_torque",
];

fn values(o: &GeneralOutputs) -> [f64; 8] {
    [
        o.sinkage,
        o.min_sinkage,
        o.mmp,
        o.peak_pressure,
        o.mgp,
        o.pitch_deg,
        o.idler_tension,
        o.sprocket_torque,
    ]
}

/// Derivatives of [`GENERAL_SENS_OUTPUTS`] (rows) with respect to `params` (columns).
#[derive(Debug, Clone)]
pub struct GeneralSensitivity {
    pub params: Vec<String>,
    pub param_values: Vec<f64>,
    pub values: Vec<f64>,
    /// outputs × params, row-major
    pub derivative: Vec<f64>,
}

/// The inputs with a perturbation applied.
fn perturbed(
    track: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
    p: Param,
    v: f64,
    default_stations: bool,
    default_stiffness: bool,
) -> Result<(TrackSystem, Layout, Terrain)> {
    let mut t = track.clone();
    let mut l = layout.clone();
    let mut e = terrain;
    match p {
        // (the layout holds the CG offset and the springs the solve uses)
        Param::Track(Field::CgOffset) => l.cg_offset = v,
        Param::Stiffness(i) => l.stiffness[i] = v,
        Param::K => e.k = v,
        Param::N => e.n = v,
        p @ (Param::Track(_) | Param::Span(_)) => {
            p.set(&mut t, &mut e, v)?;
            t.validate()?;
            let pos = (!default_stations).then(|| l.stations.clone());
            let stiff = (!default_stiffness).then(|| l.stiffness.clone());
            // (the layout's own choices kept: the wrap tension, an external moment)
            l = Layout::new(&t, l.cg_offset, pos, stiff)?
                .with_exact_wraps(layout.exact_wraps)
                .with_pitch_moment(layout.pitch_moment)?;
        }
    }
    e.validate()?;
    Ok((t, l, e))
}

/// The inputs the general model's outputs are differentiated with respect to, with their
/// values: the CG offset, the terrain, every finite wheel spring, and the continuous track
/// fields that enter (the wheel span and the common stiffness only where the stations and
/// the springs are the defaults they set).
fn parameters(
    track: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
    default_stations: bool,
    default_stiffness: bool,
) -> Vec<(String, Param, f64)> {
    let mut params: Vec<(String, Param, f64)> = vec![
        (
            "cg_offset".into(),
            Param::Track(Field::CgOffset),
            layout.cg_offset,
        ),
        ("k".into(), Param::K, terrain.k),
        ("n".into(), Param::N, terrain.n),
    ];
    for (i, &k) in layout.stiffness.iter().enumerate() {
        if k.is_finite() {
            params.push((format!("wheel_stiffness[{i}]"), Param::Stiffness(i), k));
        }
    }
    for f in Field::sweepable(false) {
        let v = f.get(track);
        let skip = matches!(f, Field::RoadWheels | Field::Rollers)
            || !v.is_finite()
            || (f == Field::TrackWeight && v == 0.0)
            || (f == Field::RoadWheelSpan && !default_stations)
            || (f == Field::SuspensionStiffness && !default_stiffness);
        if !skip {
            params.push((f.name().to_string(), Param::Track(f), v));
        }
    }
    params
}

/// The names of the parameters [`general_sensitivity`] differentiates with respect to for
/// a track system (its own stations and springs where it gives them).
pub fn parameter_names(track: &TrackSystem, layout: &Layout, terrain: Terrain) -> Vec<String> {
    let (dp, ds) = (
        track.wheel_positions.is_none(),
        track.wheel_stiffness.is_none(),
    );
    parameters(track, layout, terrain, dp, ds)
        .into_iter()
        .map(|p| p.0)
        .collect()
}

/// [`general_sensitivity`] of a point of a sweep: its track system's own stations and
/// springs where it gives them, the defaults otherwise.
pub fn point_sensitivity(
    track: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
) -> Result<GeneralSensitivity> {
    let (dp, ds) = (
        track.wheel_positions.is_none(),
        track.wheel_stiffness.is_none(),
    );
    general_sensitivity(track, layout, terrain, dp, ds)
}

/// The sensitivities at the solution `sol` of (track, layout, terrain).
pub fn general_sensitivity(
    track: &TrackSystem,
    layout: &Layout,
    terrain: Terrain,
    default_stations: bool,
    default_stiffness: bool,
) -> Result<GeneralSensitivity> {
    let sol = solve_general(track, layout, terrain)?;
    let base = GeneralOutputs::new(track, layout, terrain, &sol);
    // (in the solution's problem: its wheels off the track stay off)
    let off: Vec<bool> = sol.state.on_track.iter().map(|&o| !o).collect();
    let problem = GeneralProblem::new(track, layout.clone(), terrain)?.with_off(&off);
    let inverse = problem
        .jacobian(&sol.unknowns, &sol.modes, &sol.state)
        .and_then(|j| problem.factorized(j));
    let params = parameters(track, layout, terrain, default_stations, default_stiffness);
    let nout = GENERAL_SENS_OUTPUTS.len();
    let mut derivative = vec![f64::NAN; nout * params.len()];
    let solve_at = |p: Param, v: f64| -> Result<[f64; 8]> {
        let (t, l, e) = perturbed(
            track,
            layout,
            terrain,
            p,
            v,
            default_stations,
            default_stiffness,
        )?;
        let prob = GeneralProblem::new(&t, l.clone(), e)?.with_off(&off);
        let (out, _) = prob.newton_lu(sol.unknowns.clone(), &sol.modes, 30, inverse.clone());
        let s = match out {
            Ok(c) => GeneralSolution::direct(c, sol.modes.clone()),
            Err(_) => solve_general(&t, &l, e)?,
        };
        Ok(values(&GeneralOutputs::new(&t, &l, e, &s)))
    };
    for (j, (_, p, v)) in params.iter().enumerate() {
        // a step of 1e-3 relative (of 1e-3 L for the offset, which may be 0)
        let h = match p {
            Param::Track(Field::CgOffset) => 1e-3 * track.road_wheel_span,
            _ => 1e-3 * v.abs().max(1e-12),
        };
        // steps 2h and h
        if let Ok(d) = richardson(2.0 * h, |dv| solve_at(*p, v + dv).map(|a| a.to_vec())) {
            for (i, di) in d.iter().enumerate() {
                derivative[i * params.len() + j] = *di;
            }
        }
    }
    if derivative.iter().all(|d| d.is_nan()) {
        return Err(Error::NoConvergence {
            iterations: sol.iterations,
            residual: sol.residual,
            reason: "general sensitivity: no perturbed solve succeeded".into(),
        });
    }
    Ok(GeneralSensitivity {
        params: params.iter().map(|p| p.0.clone()).collect(),
        param_values: params.iter().map(|p| p.2).collect(),
        values: values(&base).to_vec(),
        derivative,
    })
}
