//! The Python binding of `trackpressure-core`: the only crate that knows pyo3. It converts dicts of named fields
//! to the core's types, releases the GIL around the work, and maps core errors onto
//! `trackpressure.InvalidParameterError`, `ConvergenceError` and `OutsideModelError`.

use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use trackpressure_core::batch::{
    morton_order as core_morton_order, solve_batch as core_batch, BatchInput, Field, PointResult,
    LINE, NEIGHBOUR_LINE,
};
use trackpressure_core::error::Error;
use trackpressure_core::general::{
    solve_general as core_general, GeneralCurve, GeneralOutputs, Layout,
};
use trackpressure_core::outputs::{rowland_mmp as core_rowland, Outputs, COLUMN_NAMES};
use trackpressure_core::params::{
    Default as ParamDefault, Geometry, Kind, PeriodicTrack, Sweep, Terrain, TrackSystem, PARAMETERS,
};
use trackpressure_core::presets;
use trackpressure_core::profile::{profile as core_profile, sinkage_at, Curve};

pyo3::create_exception!(
    trackpressure,
    ConvergenceError,
    PyRuntimeError,
    "The solver did not converge; `residual` and `iterations` say how far it got."
);

pyo3::create_exception!(
    trackpressure,
    OutsideModelError,
    ConvergenceError,
    "The design leaves what the model represents; `reason` names the limit reached \
     (\"wheel_lifts_off\", \"hull_meets_terrain\") and `wheel` the road \
     wheel concerned (from 1 at the sprocket end, or None)."
);

pyo3::create_exception!(
    trackpressure,
    InvalidParameterError,
    PyValueError,
    "An input outside its valid range; `name`, `value` and `valid` say which, what and why."
);

fn to_pyerr(py: Python<'_>, e: Error) -> PyErr {
    match &e {
        Error::InvalidParameter { name, value, valid } => {
            let err = InvalidParameterError::new_err(e.to_string());
            let v = err.value(py);
            let _ = v.setattr("name", name);
            // the value as a number where it is one (the core formats it)
            let _ = match value.parse::<f64>() {
                Ok(x) => v.setattr("value", x),
                Err(_) => v.setattr("value", value),
            };
            let _ = v.setattr("valid", valid);
            err
        }
        Error::NoConvergence {
            iterations,
            residual,
            ..
        } => {
            let err = ConvergenceError::new_err(e.to_string());
            let v = err.value(py);
            let _ = v.setattr("residual", *residual);
            let _ = v.setattr("iterations", *iterations);
            err
        }
        Error::OutsideModel {
            iterations,
            residual,
            reason,
            wheel,
            ..
        } => {
            let err = OutsideModelError::new_err(e.to_string());
            let v = err.value(py);
            let _ = v.setattr("residual", *residual);
            let _ = v.setattr("iterations", *iterations);
            let _ = v.setattr("reason", reason.name());
            let _ = v.setattr("wheel", *wheel);
            err
        }
    }
}

/// Build a core track system from a dict with the Python API's field names (angles in
/// degrees), one parameter table row at a time: what a row is (a number, a count, an
/// optional number or list) decides how it is read; a missing required one is an error,
/// a missing optional one its default.
pub fn track_from_dict(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<TrackSystem> {
    let mut t = TrackSystem::defaults();
    for &f in Field::ALL {
        let spec = f.spec();
        let Some(v) = d.get_item(spec.name)? else {
            if spec.default == ParamDefault::Required {
                return Err(PyValueError::new_err(format!(
                    "missing track system field {:?} ({}, {})",
                    spec.name, spec.meaning, spec.unit
                )));
            }
            continue;
        };
        let bad = || to_pyerr(py, Error::invalid(spec.name, &v, &spec.valid()));
        let set = match spec.kind {
            Kind::List | Kind::OptionalReal if v.is_none() => f.apply_list(&mut t, None),
            Kind::List => {
                let list = v.extract::<Vec<f64>>().map_err(|_| bad())?;
                f.apply_list(&mut t, Some(list))
            }
            Kind::Count => {
                let n = v.extract::<i64>().map_err(|_| bad())?;
                f.apply(&mut t, n as f64)
            }
            _ => f.apply(&mut t, v.extract::<f64>().map_err(|_| bad())?),
        };
        set.map_err(|e| to_pyerr(py, e))?;
    }
    Ok(t)
}

/// The fields of a track system as a dict with the Python API's names and edge units.
fn track_to_dict<'py>(py: Python<'py>, t: &TrackSystem) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for &f in Field::ALL {
        let name = f.name();
        match f.spec().kind {
            Kind::List => d.set_item(name, f.list(t).map(|l| l.to_vec()))?,
            Kind::Count => d.set_item(name, f.get(t) as u64)?,
            Kind::OptionalReal => {
                let v = f.get(t);
                d.set_item(name, (!v.is_nan()).then_some(v))?
            }
            _ => d.set_item(name, f.get(t))?,
        }
    }
    Ok(d)
}

/// The parameter table: one dict a parameter (name, symbol, unit, kind, valid, default,
/// required, sweep, meaning), in table order.
#[pyfunction]
fn parameters(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    PARAMETERS
        .iter()
        .map(|s| {
            let d = PyDict::new(py);
            d.set_item("name", s.name)?;
            d.set_item("symbol", s.symbol)?;
            d.set_item("unit", s.unit)?;
            let kind = match s.kind {
                Kind::Real => "real",
                Kind::Angle => "angle",
                Kind::Count => "count",
                Kind::OptionalReal => "optional real",
                Kind::List => "list",
            };
            d.set_item("kind", kind)?;
            d.set_item("valid", s.valid())?;
            match s.default {
                ParamDefault::Required => {
                    d.set_item("required", true)?;
                    d.set_item("default", py.None())?;
                    d.set_item("default_text", "")?;
                }
                ParamDefault::Number(v) => {
                    d.set_item("required", false)?;
                    d.set_item("default", v)?;
                    d.set_item("default_text", format!("{v}"))?;
                }
                ParamDefault::Derived(text) => {
                    d.set_item("required", false)?;
                    d.set_item("default", py.None())?;
                    d.set_item("default_text", text)?;
                }
            }
            let sweep = match s.sweep {
                Sweep::No => "no",
                Sweep::Yes => "yes",
                Sweep::General => "general",
            };
            d.set_item("sweep", sweep)?;
            d.set_item("meaning", s.meaning)?;
            Ok(d)
        })
        .collect()
}

fn outputs_to_dict<'py>(py: Python<'py>, o: &Outputs, r: f64) -> PyResult<Bound<'py, PyDict>> {
    // the keys made once (a dict of 27 outputs per solve: its string keys were a third of
    // the binding's cost)
    static KEYS: pyo3::sync::PyOnceLock<Vec<Py<pyo3::types::PyString>>> =
        pyo3::sync::PyOnceLock::new();
    let keys = KEYS.get_or_init(py, || {
        COLUMN_NAMES
            .iter()
            .map(|n| pyo3::types::PyString::intern(py, n).unbind())
            .collect()
    });
    let d = PyDict::new(py);
    for (key, v) in keys.iter().zip(o.columns()) {
        d.set_item(key.bind(py), v)?;
    }
    d.set_item("iterations", o.iterations)?;
    d.set_item("continuation", o.continuation)?;
    d.set_item("warnings", o.warnings(r))?;
    Ok(d)
}

/// The core inputs of one solve from its Python arguments.
fn inputs(
    py: Python<'_>,
    track: &Bound<'_, PyDict>,
    k: f64,
    n: f64,
    geometry: &str,
) -> PyResult<(TrackSystem, Terrain, Geometry)> {
    let t = track_from_dict(py, track)?;
    let g = Geometry::parse(geometry).map_err(|e| to_pyerr(py, e))?;
    Ok((t, Terrain { k, n }, g))
}

/// Check terrain parameters; raises ValueError naming the bad one.
#[pyfunction]
fn validate_terrain(py: Python<'_>, k: f64, n: f64) -> PyResult<()> {
    Terrain { k, n }.validate().map_err(|e| to_pyerr(py, e))
}

/// A solved periodic model: its outputs and its curve, which answers profiles and sinkage
/// queries without a round trip.
#[pyclass(frozen, module = "trackpressure._core", name = "Solution")]
struct PySolution {
    out: Outputs,
    curve: Curve,
    radius: f64,
}

impl PySolution {
    fn new(t: &TrackSystem, terrain: Terrain, out: Outputs) -> Self {
        PySolution {
            curve: Curve::of(t, terrain, &out),
            radius: t.road_wheel_radius,
            out,
        }
    }
}

#[pymethods]
impl PySolution {
    /// The outputs (OUTPUT_COLUMNS, iterations, continuation, warnings) as a dict.
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        outputs_to_dict(py, &self.out, self.radius)
    }

    /// One output by its name (OUTPUT_COLUMNS, iterations, continuation, warnings).
    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        match name {
            // (a count, not the float of its column)
            "iterations" => Ok(self.out.iterations.into_pyobject(py)?.into_any()),
            "continuation" => Ok(pyo3::types::PyBool::new(py, self.out.continuation)
                .to_owned()
                .into_any()),
            "warnings" => {
                Ok(pyo3::types::PyTuple::new(py, self.out.warnings(self.radius))?.into_any())
            }
            _ => match COLUMN_NAMES.iter().position(|&c| c == name) {
                Some(i) => Ok(self.out.column(i).into_pyobject(py)?.into_any()),
                None => Err(pyo3::exceptions::PyAttributeError::new_err(format!(
                    "a solution has no output {name:?}"
                ))),
            },
        }
    }

    /// Sampled profile over the whole contact: (x, z, p, segment).
    fn profile<'py>(&self, py: Python<'py>, points_per_span: usize) -> ProfileArrays<'py> {
        let c = self.curve;
        profile_arrays(py, py.detach(|| core_profile(&c, points_per_span)))
    }

    /// Sinkage and segment at positions x (m from the front road-wheel axis).
    fn sinkage_at<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<SinkageArrays<'py>> {
        let c = self.curve;
        sinkage_arrays(py, x, |xi| {
            let (z, s) = sinkage_at(&c, xi);
            (z, s as u8)
        })
    }
}

fn solve_track(
    py: Python<'_>,
    t: &TrackSystem,
    k: f64,
    n: f64,
    geometry: &str,
) -> PyResult<PySolution> {
    let g = Geometry::parse(geometry).map_err(|e| to_pyerr(py, e))?;
    let terrain = Terrain { k, n };
    let out = py.detach(|| {
        trackpressure_core::solve::solve(t, terrain, g).map(|sol| Outputs::new(t, terrain, &sol))
    });
    let out = out.map_err(|e| to_pyerr(py, e))?;
    Ok(PySolution::new(t, terrain, out))
}

/// A validated track system held on the Rust side, so that repeated solves of the same
/// track system skip the dict conversion and the checks (`TrackSystem` keeps one).
#[pyclass(frozen, module = "trackpressure._core", name = "CoreTrack")]
struct CoreTrack {
    t: TrackSystem,
    /// The same, checked for the periodic model (None: only the general model takes it).
    periodic: Option<PeriodicTrack>,
}

#[pymethods]
impl CoreTrack {
    /// Whether the periodic model represents this track system exactly.
    #[getter]
    fn is_periodic(&self) -> bool {
        self.periodic.is_some()
    }
}

/// The track system of a dict, validated, as a [`CoreTrack`].
#[pyfunction]
fn core_track(py: Python<'_>, track: &Bound<'_, PyDict>) -> PyResult<CoreTrack> {
    let t = track_from_dict(py, track)?;
    // validated once: as a periodic track system, or else (a layout the periodic model
    // cannot represent, or an invalid field) by the plain check that names the field
    let periodic = match PeriodicTrack::new(t.clone()) {
        Ok(p) => Some(p),
        Err(_) => {
            t.validate().map_err(|e| to_pyerr(py, e))?;
            None
        }
    };
    Ok(CoreTrack { t, periodic })
}

/// [`solve`] for a [`CoreTrack`].
#[pyfunction]
#[pyo3(signature = (track, k, n, geometry = "exact"))]
fn solve_core(
    py: Python<'_>,
    track: &CoreTrack,
    k: f64,
    n: f64,
    geometry: &str,
) -> PyResult<PySolution> {
    let Some(periodic) = &track.periodic else {
        // not periodic: the plain path says why
        return solve_track(py, &track.t, k, n, geometry);
    };
    let g = Geometry::parse(geometry).map_err(|e| to_pyerr(py, e))?;
    let terrain = Terrain { k, n };
    let t = periodic.get();
    let out = py.detach(|| {
        trackpressure_core::solve::solve_periodic(periodic, terrain, g)
            .map(|sol| Outputs::new(t, terrain, &sol))
    });
    let out = out.map_err(|e| to_pyerr(py, e))?;
    Ok(PySolution::new(t, terrain, out))
}

/// Rowland's empirical MMP (eq. 69), kN/m².
#[pyfunction]
fn rowland_mmp(py: Python<'_>, track: &Bound<'_, PyDict>, track_pitch: f64) -> PyResult<f64> {
    let t = track_from_dict(py, track)?;
    t.validate().map_err(|e| to_pyerr(py, e))?;
    if !(track_pitch.is_finite() && track_pitch > 0.0) {
        return Err(PyValueError::new_err(format!(
            "track_pitch = {track_pitch} is invalid: must be a finite number > 0 m"
        )));
    }
    Ok(core_rowland(&t, track_pitch))
}

/// The fields of one of the paper's five track systems ("I" … "V"), angles in degrees as
/// printed (not through radians and back).
#[pyfunction]
fn paper_vehicle<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
    let unknown = || {
        PyValueError::new_err(format!(
            "paper vehicle {name:?} is unknown: must be one of {:?}",
            presets::PAPER_VEHICLES
        ))
    };
    let t = presets::paper_vehicle(name).ok_or_else(unknown)?;
    let d = track_to_dict(py, &t)?;
    for (f, v) in presets::paper_values(name).ok_or_else(unknown)? {
        if f.spec().kind != Kind::Count {
            d.set_item(f.name(), v)?;
        }
    }
    Ok(d)
}

/// A profile's arrays for Python.
fn profile_arrays(py: Python<'_>, p: trackpressure_core::profile::Profile) -> ProfileArrays<'_> {
    (
        p.x.into_pyarray(py),
        p.z.into_pyarray(py),
        p.p.into_pyarray(py),
        p.segment.into_pyarray(py),
    )
}

/// Sinkage and segment at each x, by `at` (the GIL released).
fn sinkage_arrays<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    at: impl Fn(f64) -> (f64, u8) + Sync,
) -> PyResult<SinkageArrays<'py>> {
    let xs = x.as_slice()?.to_vec();
    let (z, seg): (Vec<f64>, Vec<u8>) = py.detach(|| xs.iter().map(|&xi| at(xi)).unzip());
    Ok((z.into_pyarray(py), seg.into_pyarray(py)))
}

type ProfileArrays<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<u8>>,
);

type SinkageArrays<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<u8>>);

/// The general model's layout from the track system's fields, validated.
fn layout_of(py: Python<'_>, t: &TrackSystem) -> PyResult<Layout> {
    Layout::of(t).map_err(|e| to_pyerr(py, e))
}

/// A solved general model: its outputs and its curve, which answers profiles and sinkage
/// queries without a round trip.
#[pyclass(frozen, module = "trackpressure._core", name = "GeneralSolution")]
struct PyGeneralSolution {
    out: GeneralOutputs,
    curve: GeneralCurve,
    /// The road-wheel radius, for the warnings' words.
    radius: f64,
}

#[pymethods]
impl PyGeneralSolution {
    /// The outputs: scalars, per-wheel and per-span arrays (sprocket end first), the
    /// span regimes (codes), the counts as integers and the warnings in words.
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        use trackpressure_core::general::outputs::{GeneralValue, GENERAL_COLUMNS};
        let o = &self.out;
        let d = PyDict::new(py);
        for (spec, value) in GENERAL_COLUMNS.iter() {
            match value {
                GeneralValue::Point(get) => d.set_item(spec.name, get(o))?,
                GeneralValue::Many(get) => {
                    d.set_item(spec.name, get(o).to_vec().into_pyarray(py))?
                }
            }
        }
        d.set_item("span_regime", o.span_regime.clone().into_pyarray(py))?;
        d.set_item("iterations", o.iterations)?;
        d.set_item("continuation_steps", o.continuation_steps)?;
        d.set_item("warnings", o.warnings(self.radius))?;
        Ok(d)
    }

    /// (x, z, p, segment) over the whole contact, about `points_per_span` points per
    /// wheel spacing.
    fn profile<'py>(&self, py: Python<'py>, points_per_span: usize) -> ProfileArrays<'py> {
        profile_arrays(py, py.detach(|| self.curve.profile(points_per_span)))
    }

    /// Sinkage and segment at positions x (m from the sprocket-end road-wheel axis).
    fn sinkage_at<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<SinkageArrays<'py>> {
        sinkage_arrays(py, x, |xi| {
            let (z, s) = self.curve.sinkage_at(xi);
            (z, s as u8)
        })
    }
}

/// Solve the general model for a [`CoreTrack`] (CG anywhere, a spring per road wheel; `pitch_moment`: an
/// external pitching moment per track, kN m, that the terrain's resultant balances).
#[pyfunction]
#[pyo3(signature = (track, k, n, pitch_moment = 0.0, exact_wraps = false))]
fn solve_general(
    py: Python<'_>,
    track: &CoreTrack,
    k: f64,
    n: f64,
    pitch_moment: f64,
    exact_wraps: bool,
) -> PyResult<PyGeneralSolution> {
    let t = &track.t;
    let terrain = Terrain { k, n };
    let layout = layout_of(py, t)?
        .with_pitch_moment(pitch_moment)
        .map_err(|e| to_pyerr(py, e))?
        .with_exact_wraps(exact_wraps);
    let solved = py.detach(|| {
        core_general(t, &layout, terrain).map(|sol| {
            (
                GeneralOutputs::new(t, &layout, terrain, &sol),
                GeneralCurve::new(t, &layout, terrain, &sol.state),
            )
        })
    });
    let (out, curve) = solved.map_err(|e| to_pyerr(py, e))?;
    Ok(PyGeneralSolution {
        out,
        curve,
        radius: t.road_wheel_radius,
    })
}

/// The varied track fields of a sweep, by their public names (a ValueError for any other;
/// `general`: the general model's sweep, which may vary its layout's numbers too).
fn field_arrays<'py>(
    overrides: &Bound<'py, PyDict>,
    general: bool,
) -> PyResult<Vec<(Field, PyReadonlyArray1<'py, f64>)>> {
    overrides
        .iter()
        .map(|(key, v)| {
            let name: String = key.extract()?;
            let f = Field::from_name(&name)
                .filter(|f| Field::sweepable(general).any(|g| g == *f))
                .ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "{name:?} is not a TrackSystem field that a sweep can vary: must be one of {:?}",
                        Field::sweepable(general).map(|f| f.name()).collect::<Vec<_>>()
                    ))
                })?;
            Ok((f, v.extract()?))
        })
        .collect()
}

/// The pool for `threads` (None: rayon's global one), checked against 4 x the cores.
fn checked_pool(threads: Option<usize>) -> PyResult<Option<std::sync::Arc<rayon::ThreadPool>>> {
    // the cores, asked once: std reads the cgroup limits from /proc each time (~30 µs,
    // most of a one-point sweep)
    static CORES: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    let cores = *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let most = 4 * cores;
    if let Some(t) = threads {
        if t == 0 || t > most {
            return Err(PyValueError::new_err(format!(
                "threads = {t} is invalid: must be None or an integer in [1, {most}] (4 x the cores)"
            )));
        }
    }
    threads.map(pool).transpose()
}

fn pool(threads: usize) -> PyResult<std::sync::Arc<rayon::ThreadPool>> {
    use std::collections::HashMap;
    use std::sync::{Arc, Mutex, OnceLock};
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    let mut pools = POOLS
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    if let Some(p) = pools.get(&threads) {
        return Ok(p.clone());
    }
    let p = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start {threads} threads: {e}")))?;
    let p = Arc::new(p);
    pools.insert(threads, p.clone());
    Ok(p)
}

/// Solve many points of `track` (a CoreTrack, or a dict of TrackSystem fields): `overrides`
/// maps TrackSystem field names to per-point values (1-D float arrays of the batch length,
/// or length 1); `k`, `n` likewise. Returns a dict with `table`, a (len(OUTPUT_COLUMNS),
/// points) float array, 1-D `status` and `flags`, and `messages`, a list of (index,
/// message) for the points that failed. Runs on `threads` threads (None: RAYON_NUM_THREADS
/// or all cores).
/// `index` (int64): point i of the batch is entry `index[i]` of the per-point inputs (a
/// chunk of a sweep's solve order read from the whole sweep's inputs, without gathering
/// them first); the answer is in the batch's order.
#[pyfunction]
#[pyo3(signature = (track, overrides, k, n, geometry = "exact", threads = None, sensitivities = false, columns = None, neighbours = false, index = None))]
#[allow(clippy::too_many_arguments)]
fn solve_batch<'py>(
    py: Python<'py>,
    track: &Bound<'py, PyAny>,
    overrides: &Bound<'py, PyDict>,
    k: PyReadonlyArray1<'py, f64>,
    n: PyReadonlyArray1<'py, f64>,
    geometry: &str,
    threads: Option<usize>,
    sensitivities: bool,
    columns: Option<Vec<String>>,
    neighbours: bool,
    index: Option<PyReadonlyArray1<'py, i64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let base = batch_track(py, track)?;
    // (the core refuses an entry beyond the inputs by name; a negative one is refused here)
    let index: Option<Vec<usize>> = match index {
        None => None,
        Some(ix) => Some(
            ix.as_slice()?
                .iter()
                .map(|&i| {
                    usize::try_from(i).map_err(|_| {
                        PyValueError::new_err(format!(
                            "index = {i} is invalid: must be integers >= 0 (positions in the inputs)"
                        ))
                    })
                })
                .collect::<PyResult<_>>()?,
        ),
    };
    // the output columns to keep (all by default): the table holds only those
    let keep = kept_columns(&COLUMN_NAMES, columns.as_deref(), "periodic")?;
    let g = Geometry::parse(geometry).map_err(|e| to_pyerr(py, e))?;
    let arrays = field_arrays(overrides, false)?;
    let slices: Vec<(Field, &[f64])> = arrays
        .iter()
        .map(|(f, a)| Ok((*f, a.as_slice()?)))
        .collect::<PyResult<_>>()?;
    let input = BatchInput {
        base: &base,
        overrides: slices,
        k: k.as_slice()?,
        n: n.as_slice()?,
        geometry: g,
        sensitivities,
        neighbours,
        index: index.as_deref(),
    };
    let len = input.checked_len().map_err(|e| to_pyerr(py, e))?;
    let pool = checked_pool(threads)?;
    let ncol = keep.len();
    let params = trackpressure_core::sensitivity::parameters(&base);
    let nsens = trackpressure_core::sensitivity::SENS_OUTPUTS.len() * params.len();
    // the solve and the answer's arrays without the GIL; a large batch's table filled (and
    // its results freed) on the pool's threads too (serial, they cost ~4 % of an
    // unstructured sweep), a small one's on the caller's (see `core_batch`: handing a
    // one-point sweep to the pool costs most of it)
    let parallel = len >= 4 * PARALLEL_ANSWER;
    let answer = py.detach(|| {
        let work = |pool: Option<&rayon::ThreadPool>| -> Result<BatchAnswer, Error> {
            let results = core_batch(&input, pool)?;
            let answer = batch_answer(&results, &keep, sensitivities.then_some(nsens), parallel);
            if parallel {
                results.into_par_iter().for_each(drop);
            }
            Ok(answer)
        };
        match pool.as_deref() {
            Some(p) if parallel => p.install(|| work(None)),
            p => work(p),
        }
    });
    let BatchAnswer {
        table,
        status,
        flags,
        messages,
        sens,
    } = answer.map_err(|e| to_pyerr(py, e))?;
    let d = PyDict::new(py);
    let table = PyArray1::from_vec(py, table).reshape([ncol, len])?;
    d.set_item("table", table)?;
    d.set_item("status", status.into_pyarray(py))?;
    d.set_item("flags", flags.into_pyarray(py))?;
    d.set_item("messages", messages)?;
    if sensitivities {
        d.set_item("sensitivities", sens.into_pyarray(py))?;
        d.set_item(
            "sensitivity_params",
            params.iter().map(|p| p.name()).collect::<Vec<_>>(),
        )?;
    }
    Ok(d)
}

/// A batch's track system: a [`CoreTrack`] (checked when it was made) or a dict of the fields.
fn batch_track(py: Python<'_>, track: &Bound<'_, PyAny>) -> PyResult<TrackSystem> {
    match track.extract::<PyRef<'_, CoreTrack>>() {
        Ok(c) => Ok(c.t.clone()),
        Err(_) => track_from_dict(py, &track.extract::<Bound<'_, PyDict>>()?),
    }
}

/// The indices into `names` of the output columns a batch keeps (all without `wanted`).
fn kept_columns(names: &[&str], wanted: Option<&[String]>, model: &str) -> PyResult<Vec<usize>> {
    match wanted {
        None => Ok((0..names.len()).collect()),
        Some(cs) => cs
            .iter()
            .map(|c| {
                names.iter().position(|n| n == c).ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "outputs: {c:?} is not an output of the {model} model: must be among {names:?}"
                    ))
                })
            })
            .collect(),
    }
}

/// A batch's answer as the Python side takes it: the kept columns (columns x points), the
/// status and warning flags of each point, the messages of the points that have one, and
/// the sensitivities (points x outputs x parameters, row-major) when asked for.
struct BatchAnswer {
    table: Vec<f64>,
    status: Vec<u8>,
    flags: Vec<u8>,
    messages: Vec<(usize, String)>,
    sens: Vec<f64>,
}

/// Points a thread fills at a time in a parallel [`batch_answer`].
const PARALLEL_ANSWER: usize = 4096;

/// [`BatchAnswer`] of `results`, the columns `keep` (indices into `COLUMN_NAMES`), the
/// table filled in parallel (on the current pool) if `parallel`; `nsens`: the
/// sensitivities' values a point, when asked for.
fn batch_answer(
    results: &[PointResult],
    keep: &[usize],
    nsens: Option<usize>,
    parallel: bool,
) -> BatchAnswer {
    let len = results.len();
    // column j of some points
    let fill = |col: &mut [f64], rs: &[PointResult], j: usize| {
        for (v, r) in col.iter_mut().zip(rs) {
            *v = match r {
                PointResult::Ok(o, _) => o.column(j),
                PointResult::Failed(e) => match (COLUMN_NAMES[j], e.progress()) {
                    ("iterations", Some((it, _))) => it as f64,
                    ("residual", Some((_, res))) => res,
                    _ => f64::NAN,
                },
            }
        }
    };
    let mut table = vec![f64::NAN; keep.len() * len];
    if len > 0 {
        let columns = table.chunks_mut(len).zip(keep);
        if parallel {
            columns.par_bridge().for_each(|(col, &j)| {
                col.par_chunks_mut(PARALLEL_ANSWER)
                    .zip(results.par_chunks(PARALLEL_ANSWER))
                    .for_each(|(c, rs)| fill(c, rs, j))
            });
        } else {
            columns.for_each(|(col, &j)| fill(col, results, j));
        }
    }
    let status = results.iter().map(|r| r.status() as u8).collect();
    let flags = results
        .iter()
        .map(|r| match r {
            PointResult::Ok(o, _) => o.flags,
            _ => 0,
        })
        .collect();
    let messages = results
        .iter()
        .enumerate()
        .filter_map(|(i, r)| match r {
            PointResult::Ok(..) => None,
            PointResult::Failed(e) => Some((i, e.to_string())),
        })
        .collect();
    let mut sens = Vec::new();
    if let Some(nsens) = nsens {
        sens.reserve(len * nsens);
        for r in results {
            match r {
                // row-major: outputs x parameters
                PointResult::Ok(_, Some(m)) => sens.extend(m.transpose().iter()),
                _ => sens.extend(std::iter::repeat_n(f64::NAN, nsens)),
            }
        }
    }
    BatchAnswer {
        table,
        status,
        flags,
        messages,
        sens,
    }
}

/// The slices of 1-D float arrays (contiguous ones; others are refused by numpy's error).
fn as_slices<'a>(columns: &'a [PyReadonlyArray1<'_, f64>]) -> PyResult<Vec<&'a [f64]>> {
    columns
        .iter()
        .map(|c| c.as_slice().map_err(PyErr::from))
        .collect()
}

/// `f` without the GIL, on `threads` threads (None: rayon's global pool).
fn detached_in_pool<T: Send>(
    py: Python<'_>,
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let pool = checked_pool(threads)?;
    Ok(py.detach(|| match pool.as_deref() {
        Some(p) => p.install(f),
        None => f(),
    }))
}

/// The order an unstructured sweep solves its points in: along a Morton curve over the
/// given inputs (1-D float arrays of one length, the first the most significant), sorted on
/// `threads` threads; `weights[i]` bits of column i in each round of the interleaving
/// (default 1 each: a column of weight 2 is resolved twice as finely). Returns the point
/// indices (int64) in that order.
#[pyfunction]
#[pyo3(signature = (columns, threads = None, weights = None))]
fn morton_order<'py>(
    py: Python<'py>,
    columns: Vec<PyReadonlyArray1<'py, f64>>,
    threads: Option<usize>,
    weights: Option<Vec<usize>>,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let weights = weights.unwrap_or_default();
    if !weights.is_empty() && weights.len() != columns.len() {
        return Err(PyValueError::new_err(format!(
            "weights: {} values for {} columns: one for each column",
            weights.len(),
            columns.len()
        )));
    }
    if let Some(bad) = weights.iter().position(|&w| !(1..=16).contains(&w)) {
        return Err(PyValueError::new_err(format!(
            "weights: weights[{bad}] = {} is outside the valid range 1 to 16",
            weights[bad]
        )));
    }
    let slices = as_slices(&columns)?;
    if let Some(bad) = slices.iter().position(|c| c.len() != slices[0].len()) {
        return Err(PyValueError::new_err(format!(
            "columns: column {bad} has {} values, column 0 {}: must have one length",
            slices[bad].len(),
            slices[0].len()
        )));
    }
    let order = detached_in_pool(py, threads, || core_morton_order(&slices, &weights))?;
    Ok(order
        .into_iter()
        .map(|i| i as i64)
        .collect::<Vec<_>>()
        .into_pyarray(py))
}

/// Sensitivities of one solve: outputs, parameters, their values, the derivative matrix
/// (outputs x parameters; per degree for angles), and the finite changes for one more
/// road wheel / roller.
#[pyfunction]
#[pyo3(signature = (track, k, n, geometry = "exact"))]
fn sensitivity<'py>(
    py: Python<'py>,
    track: &Bound<'py, PyDict>,
    k: f64,
    n: f64,
    geometry: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let (t, terrain, g) = inputs(py, track, k, n, geometry)?;
    let s = py
        .detach(|| trackpressure_core::sensitivity::sensitivity(&t, terrain, g))
        .map_err(|e| to_pyerr(py, e))?;
    let d = PyDict::new(py);
    d.set_item(
        "outputs",
        trackpressure_core::sensitivity::SENS_OUTPUTS.to_vec(),
    )?;
    d.set_item(
        "params",
        s.params.iter().map(|p| p.name()).collect::<Vec<_>>(),
    )?;
    d.set_item("param_values", s.param_values.clone().into_pyarray(py))?;
    d.set_item("values", s.values.clone().into_pyarray(py))?;
    let rows: Vec<Vec<f64>> = (0..s.derivative.nrows())
        .map(|i| s.derivative.row(i).iter().copied().collect())
        .collect();
    d.set_item("derivative", rows)?;
    let up = PyDict::new(py);
    let down = PyDict::new(py);
    for st in &s.steps {
        up.set_item(st.field.name(), st.up.clone())?;
        down.set_item(st.field.name(), st.down.clone())?;
    }
    d.set_item("steps", up)?;
    d.set_item("steps_down", down)?;
    Ok(d)
}

/// A sweep of the general model: per-point arrays (length 1 broadcasts) of k, n,
/// cg_offset and track fields. Returns status, warning flags, messages and
/// `columns`: the kept outputs (`columns=` names of the general output table, default
/// all) as arrays of the points, per-wheel and per-span ones as (points x wheels) and
/// (points x wheels - 1) tables, NaN-padded to `wheels` (default: the most any point has).
#[pyfunction]
#[pyo3(signature = (track, overrides, k, n, threads = None, columns = None, wheels = None, exact_wraps = false, sensitivities = false))]
#[allow(clippy::too_many_arguments)]
fn solve_general_batch<'py>(
    py: Python<'py>,
    track: &Bound<'py, PyAny>,
    overrides: &Bound<'py, PyDict>,
    k: PyReadonlyArray1<'py, f64>,
    n: PyReadonlyArray1<'py, f64>,
    threads: Option<usize>,
    columns: Option<Vec<String>>,
    wheels: Option<usize>,
    exact_wraps: bool,
    sensitivities: bool,
) -> PyResult<Bound<'py, PyDict>> {
    use trackpressure_core::general::outputs::{GeneralValue, GENERAL_COLUMNS};
    use trackpressure_core::general_batch::{
        sensitivity_parameters, solve_general_batch as core_gb,
    };
    use trackpressure_core::general_sensitivity::GENERAL_SENS_OUTPUTS;
    use trackpressure_core::schema::Per;
    let base = batch_track(py, track)?;
    let names: Vec<&str> = GENERAL_COLUMNS.iter().map(|(s, _)| s.name).collect();
    let keep = kept_columns(&names, columns.as_deref(), "general")?;
    let arrays = field_arrays(overrides, true)?;
    let fields: Vec<(Field, &[f64])> = arrays
        .iter()
        .map(|(f, a)| Ok((*f, a.as_slice()?)))
        .collect::<PyResult<_>>()?;
    let input = BatchInput {
        base: &base,
        overrides: fields,
        k: k.as_slice()?,
        n: n.as_slice()?,
        geometry: Geometry::Exact,
        sensitivities,
        neighbours: false,
        index: None,
    };
    let len = input.checked_len().map_err(|e| to_pyerr(py, e))?;
    let pool = checked_pool(threads)?;
    let results = py
        .detach(|| match &pool {
            Some(p) => p.install(|| core_gb(&input, exact_wraps)),
            None => core_gb(&input, exact_wraps),
        })
        .map_err(|e| to_pyerr(py, e))?;
    let wheels = wheels.unwrap_or_else(|| {
        results
            .iter()
            .filter_map(|r| match r {
                PointResult::Ok(o, _) => Some(o.wheel_sinkage.len()),
                PointResult::Failed(_) => None,
            })
            .max()
            .unwrap_or(base.road_wheels as usize)
    });
    let d = PyDict::new(py);
    let cols = PyDict::new(py);
    for &c in &keep {
        let (spec, value) = &GENERAL_COLUMNS[c];
        let width = match spec.per {
            Per::Point => 1,
            Per::Wheel => wheels,
            Per::Span => wheels.saturating_sub(1),
        };
        let mut a = vec![f64::NAN; len * width];
        for (i, r) in results.iter().enumerate() {
            match (r, value) {
                (PointResult::Ok(o, _), GeneralValue::Point(get)) => a[i] = get(o),
                (PointResult::Ok(o, _), GeneralValue::Many(get)) => {
                    let v = get(o);
                    let m = v.len().min(width);
                    a[i * width..i * width + m].copy_from_slice(&v[..m]);
                }
                (PointResult::Failed(e), GeneralValue::Point(_)) => {
                    a[i] = match (spec.name, e.progress()) {
                        ("iterations", Some((it, _))) => it as f64,
                        ("residual", Some((_, res))) => res,
                        _ => f64::NAN,
                    }
                }
                (PointResult::Failed(_), GeneralValue::Many(_)) => {}
            }
        }
        let arr = a.into_pyarray(py);
        match spec.per {
            Per::Point => cols.set_item(spec.name, arr)?,
            _ => cols.set_item(spec.name, arr.reshape([len, width])?)?,
        }
    }
    let status: Vec<u8> = results.iter().map(|r| r.status() as u8).collect();
    let flags: Vec<u8> = results
        .iter()
        .map(|r| match r {
            PointResult::Ok(o, _) => o.flags,
            PointResult::Failed(_) => 0,
        })
        .collect();
    let messages: Vec<(usize, String)> = results
        .iter()
        .enumerate()
        .filter_map(|(i, r)| match r {
            PointResult::Ok(..) => None,
            PointResult::Failed(e) => Some((i, e.to_string())),
        })
        .collect();
    if sensitivities {
        // points x outputs x parameters, row-major, as the periodic batch's
        let params = sensitivity_parameters(&input, exact_wraps);
        let nsens = GENERAL_SENS_OUTPUTS.len() * params.len();
        let mut sens = Vec::with_capacity(len * nsens);
        for r in &results {
            match r {
                PointResult::Ok(_, Some(m)) => sens.extend(m.transpose().iter()),
                _ => sens.extend(std::iter::repeat_n(f64::NAN, nsens)),
            }
        }
        d.set_item("sensitivities", sens.into_pyarray(py))?;
        d.set_item("sensitivity_params", params)?;
    }
    d.set_item("columns", cols)?;
    d.set_item("status", status.into_pyarray(py))?;
    d.set_item("flags", flags.into_pyarray(py))?;
    d.set_item("messages", messages)?;
    Ok(d)
}

/// The outputs of a model ("periodic" or "general"): one dict a row (name, unit,
/// long_name, per: "" for one value a solve, "wheel" or "span").
#[pyfunction]
fn output_table<'py>(py: Python<'py>, model: &str) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let rows = trackpressure_core::schema::outputs_of(model).ok_or_else(|| {
        PyValueError::new_err(format!(
            "model = {model:?} is invalid: must be \"periodic\" or \"general\""
        ))
    })?;
    rows.iter()
        .map(|r| {
            let d = PyDict::new(py);
            d.set_item("name", r.name)?;
            d.set_item("unit", r.unit)?;
            d.set_item("long_name", r.meaning)?;
            d.set_item("per", r.per.name())?;
            Ok(d)
        })
        .collect()
}

/// Sensitivities of the general model's scalar outputs (see the core's
/// `general_sensitivity`): outputs, params, values, param_values, derivative (outputs x params).
#[pyfunction]
fn general_sensitivity<'py>(
    py: Python<'py>,
    track: &Bound<'py, PyDict>,
    k: f64,
    n: f64,
) -> PyResult<Bound<'py, PyDict>> {
    use trackpressure_core::general_sensitivity::{
        general_sensitivity as core_gs, GENERAL_SENS_OUTPUTS,
    };
    let (t, terrain, _) = inputs(py, track, k, n, "exact")?;
    let (dp, ds) = (t.wheel_positions.is_none(), t.wheel_stiffness.is_none());
    let layout = layout_of(py, &t)?;
    let out = py
        .detach(|| core_gs(&t, &layout, terrain, dp, ds))
        .map_err(|e| to_pyerr(py, e))?;
    let d = PyDict::new(py);
    let np = out.params.len();
    d.set_item("outputs", GENERAL_SENS_OUTPUTS.to_vec())?;
    d.set_item("params", out.params)?;
    d.set_item("values", out.values)?;
    d.set_item("param_values", out.param_values)?;
    let rows: Vec<Vec<f64>> = out
        .derivative
        .chunks(np.max(1))
        .map(|c| c.to_vec())
        .collect();
    d.set_item("derivative", rows)?;
    Ok(d)
}

/// Thrust per unit track width (kN/m) over a sampled pressure profile, one value per slip
/// (see the core's `traction::thrust_per_width`).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn thrust_per_width<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    p: PyReadonlyArray1<'py, f64>,
    cohesion: f64,
    tan_phi: f64,
    shear_modulus: f64,
    slip: PyReadonlyArray1<'py, f64>,
    front_at_max: bool,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (x, p, slip) = (x.as_slice()?, p.as_slice()?, slip.as_slice()?);
    if x.len() != p.len() {
        return Err(PyValueError::new_err("x and p must have the same length"));
    }
    let out: Vec<f64> = py.detach(|| {
        slip.iter()
            .map(|&i| {
                trackpressure_core::traction::thrust_per_width(
                    x,
                    p,
                    cohesion,
                    tan_phi,
                    shear_modulus,
                    i,
                    front_at_max,
                )
            })
            .collect()
    });
    Ok(out.into_pyarray(py))
}

/// Traction over a batch of periodic design x terrain points at every slip: status,
/// messages, and per point (both tracks, kN) the thrust and drawbar pull at each slip
/// (points x slips) and the compaction resistance.
#[pyfunction]
#[pyo3(signature = (track, overrides, k, n, slips, cohesion, tan_phi, shear_modulus, geometry = "exact", threads = None))]
#[allow(clippy::too_many_arguments)]
fn traction_batch<'py>(
    py: Python<'py>,
    track: &Bound<'py, PyDict>,
    overrides: &Bound<'py, PyDict>,
    k: PyReadonlyArray1<'py, f64>,
    n: PyReadonlyArray1<'py, f64>,
    slips: PyReadonlyArray1<'py, f64>,
    cohesion: f64,
    tan_phi: f64,
    shear_modulus: f64,
    geometry: &str,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    use trackpressure_core::traction::{traction_batch as core_tb, TractionPoint};
    let base = track_from_dict(py, track)?;
    let g = Geometry::parse(geometry).map_err(|e| to_pyerr(py, e))?;
    let arrays = field_arrays(overrides, false)?;
    let fields: Vec<(Field, &[f64])> = arrays
        .iter()
        .map(|(f, a)| Ok((*f, a.as_slice()?)))
        .collect::<PyResult<_>>()?;
    let input = BatchInput {
        base: &base,
        overrides: fields,
        k: k.as_slice()?,
        n: n.as_slice()?,
        geometry: g,
        sensitivities: false,
        neighbours: false,
        index: None,
    };
    let len = input.checked_len().map_err(|e| to_pyerr(py, e))?;
    let slips = slips.as_slice()?.to_vec();
    let pool = checked_pool(threads)?;
    let results = py
        .detach(|| {
            core_tb(
                &input,
                pool.as_deref(),
                cohesion,
                tan_phi,
                shear_modulus,
                &slips,
            )
        })
        .map_err(|e| to_pyerr(py, e))?;
    let ns = slips.len();
    let mut thrust = vec![f64::NAN; len * ns];
    let mut pull = vec![f64::NAN; len * ns];
    let mut resistance = vec![f64::NAN; len];
    let mut weight = vec![f64::NAN; len];
    let mut status = vec![0u8; len];
    let mut messages: Vec<(usize, String)> = Vec::new();
    for (i, r) in results.iter().enumerate() {
        match r {
            TractionPoint::Ok {
                thrust: f,
                resistance: rc,
                weight: w,
            } => {
                for (j, fj) in f.iter().enumerate() {
                    thrust[i * ns + j] = 2.0 * fj;
                    pull[i * ns + j] = 2.0 * (fj - rc);
                }
                resistance[i] = 2.0 * rc;
                weight[i] = *w;
            }
            TractionPoint::Failed {
                status: st,
                message,
            } => {
                status[i] = *st;
                messages.push((i, message.clone()));
            }
        }
    }
    let d = PyDict::new(py);
    d.set_item("thrust", thrust.into_pyarray(py).reshape([len, ns])?)?;
    d.set_item("drawbar_pull", pull.into_pyarray(py).reshape([len, ns])?)?;
    d.set_item("compaction_resistance", resistance.into_pyarray(py))?;
    d.set_item("weight", weight.into_pyarray(py))?;
    d.set_item("status", status.into_pyarray(py))?;
    d.set_item("messages", messages)?;
    Ok(d)
}

/// Wong's closed-form thrust for a uniform pressure (kN).
#[pyfunction]
fn uniform_thrust(
    width: f64,
    length: f64,
    load: f64,
    cohesion: f64,
    tan_phi: f64,
    shear_modulus: f64,
    slip: f64,
) -> f64 {
    trackpressure_core::traction::uniform_thrust(
        width,
        length,
        load,
        cohesion,
        tan_phi,
        shear_modulus,
        slip,
    )
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ConvergenceError", m.py().get_type::<ConvergenceError>())?;
    m.add(
        "InvalidParameterError",
        m.py().get_type::<InvalidParameterError>(),
    )?;
    m.add_function(wrap_pyfunction!(validate_terrain, m)?)?;
    m.add_function(wrap_pyfunction!(solve_core, m)?)?;
    m.add_function(wrap_pyfunction!(core_track, m)?)?;
    m.add_class::<CoreTrack>()?;
    m.add_function(wrap_pyfunction!(solve_general, m)?)?;
    m.add_function(wrap_pyfunction!(solve_general_batch, m)?)?;
    m.add_function(wrap_pyfunction!(general_sensitivity, m)?)?;
    m.add_function(wrap_pyfunction!(thrust_per_width, m)?)?;
    m.add_function(wrap_pyfunction!(uniform_thrust, m)?)?;
    m.add_function(wrap_pyfunction!(traction_batch, m)?)?;
    m.add_function(wrap_pyfunction!(output_table, m)?)?;
    m.add("OutsideModelError", m.py().get_type::<OutsideModelError>())?;
    m.add(
        "OUTSIDE_REASONS",
        trackpressure_core::error::OutsideReason::ALL
            .iter()
            .map(|r| r.name())
            .collect::<Vec<_>>(),
    )?;
    m.add(
        "GENERAL_SENS_OUTPUTS",
        trackpressure_core::general_sensitivity::GENERAL_SENS_OUTPUTS.to_vec(),
    )?;
    m.add_function(wrap_pyfunction!(parameters, m)?)?;
    m.add_class::<PyGeneralSolution>()?;
    m.add_function(wrap_pyfunction!(rowland_mmp, m)?)?;
    m.add_function(wrap_pyfunction!(paper_vehicle, m)?)?;
    m.add_class::<PySolution>()?;
    m.add_function(wrap_pyfunction!(solve_batch, m)?)?;
    m.add_function(wrap_pyfunction!(morton_order, m)?)?;
    m.add_function(wrap_pyfunction!(sensitivity, m)?)?;
    m.add("BATCH_LINE", LINE)?;
    m.add("BATCH_NEIGHBOUR_LINE", NEIGHBOUR_LINE)?;
    m.add("ACCEPT_RESIDUAL", trackpressure_core::solve::ACCEPT)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("OUTPUT_COLUMNS", COLUMN_NAMES.to_vec())?;
    m.add(
        "SENS_OUTPUTS",
        trackpressure_core::sensitivity::SENS_OUTPUTS.to_vec(),
    )?;
    m.add("PAPER_VEHICLES", presets::PAPER_VEHICLES.to_vec())?;
    Ok(())
}
