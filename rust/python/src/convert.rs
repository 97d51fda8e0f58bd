//! Conversions at the edge: track systems from and to dicts of the API's field names, the
//! parameter and output tables, validated core tracks, the varied fields of a sweep, profiles.

use super::*;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::types::PyDict;
use trackpressure_core::batch::Field;
use trackpressure_core::error::Error;
use trackpressure_core::general::Layout;
use trackpressure_core::outputs::{rowland_mmp as core_rowland, Outputs, COLUMN_NAMES};
use trackpressure_core::params::{
    Default as ParamDefault, Geometry, Kind, PeriodicTrack, Sweep, Terrain, TrackSystem, PARAMETERS,
};
use trackpressure_core::presets;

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
        set_field(py, &mut t, f, &v)?;
    }
    Ok(t)
}

/// Field `f` of `t` set from the Python value `v` (converted by its kind, the unit the
/// edge's).
fn set_field(py: Python<'_>, t: &mut TrackSystem, f: Field, v: &Bound<'_, PyAny>) -> PyResult<()> {
    let spec = f.spec();
    let bad = || to_pyerr(py, Error::invalid(spec.name, v, &spec.valid()));
    let set = match spec.kind {
        Kind::List | Kind::OptionalReal if v.is_none() => f.apply_list(t, None),
        Kind::List => {
            let list = v.extract::<Vec<f64>>().map_err(|_| bad())?;
            f.apply_list(t, Some(list))
        }
        Kind::Count => {
            let n = v.extract::<i64>().map_err(|_| bad())?;
            f.apply(t, n as f64)
        }
        _ => f.apply(t, v.extract::<f64>().map_err(|_| bad())?),
    };
    set.map_err(|e| to_pyerr(py, e))
}

/// The fields of a track system as a dict with the Python API's names and edge units.
pub(crate) fn track_to_dict<'py>(py: Python<'py>, t: &TrackSystem) -> PyResult<Bound<'py, PyDict>> {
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
pub(crate) fn parameters(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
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

pub(crate) fn outputs_to_dict<'py>(
    py: Python<'py>,
    o: &Outputs,
    r: f64,
) -> PyResult<Bound<'py, PyDict>> {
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
pub(crate) fn inputs(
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
pub(crate) fn validate_terrain(py: Python<'_>, k: f64, n: f64) -> PyResult<()> {
    Terrain { k, n }.validate().map_err(|e| to_pyerr(py, e))
}

/// A validated track system held on the Rust side, so that repeated solves of the same
/// track system skip the dict conversion and the checks (`TrackSystem` keeps one).
#[pyclass(frozen, module = "trackpressure._core", name = "CoreTrack")]
pub(crate) struct CoreTrack {
    pub(crate) t: TrackSystem,
    /// The same, checked for the periodic model (None: only the general model takes it).
    pub(crate) periodic: Option<PeriodicTrack>,
}

#[pymethods]
impl CoreTrack {
    /// Whether the periodic model represents this track system exactly.
    #[getter]
    pub(crate) fn is_periodic(&self) -> bool {
        self.periodic.is_some()
    }

    /// The fields, as a dict of the edge's units (degrees).
    pub(crate) fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        track_to_dict(py, &self.t)
    }

    /// This track system with the fields of `changes` (name → value) set, validated as a
    /// new one is (only the changed fields are converted).
    pub(crate) fn replaced(
        &self,
        py: Python<'_>,
        changes: &Bound<'_, PyDict>,
    ) -> PyResult<CoreTrack> {
        let mut set = Vec::with_capacity(changes.len());
        for (name, v) in changes.iter() {
            let name: String = name.extract()?;
            let f = Field::from_name(&name).ok_or_else(|| {
                PyValueError::new_err(format!("{name:?} is not a track system field"))
            })?;
            set.push((f, v));
        }
        // in the table's order, as a dict's fields are set
        set.sort_by_key(|(f, _)| *f as usize);
        let mut t = self.t.clone();
        for (f, v) in &set {
            set_field(py, &mut t, *f, v)?;
        }
        checked(py, t)
    }
}

/// The track system of a dict, validated, as a [`CoreTrack`].
#[pyfunction]
pub(crate) fn core_track(py: Python<'_>, track: &Bound<'_, PyDict>) -> PyResult<CoreTrack> {
    checked(py, track_from_dict(py, track)?)
}

/// `t` validated once: as a periodic track system, or else (a layout the periodic model
/// cannot represent, or an invalid field) by the plain check that names the field.
fn checked(py: Python<'_>, t: TrackSystem) -> PyResult<CoreTrack> {
    let periodic = match PeriodicTrack::new(t.clone()) {
        Ok(p) => Some(p),
        Err(_) => {
            t.validate().map_err(|e| to_pyerr(py, e))?;
            None
        }
    };
    Ok(CoreTrack { t, periodic })
}

/// Rowland's empirical MMP (eq. 69), kN/m².
#[pyfunction]
pub(crate) fn rowland_mmp(
    py: Python<'_>,
    track: &Bound<'_, PyDict>,
    track_pitch: f64,
) -> PyResult<f64> {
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
pub(crate) fn paper_vehicle<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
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
pub(crate) fn profile_arrays(
    py: Python<'_>,
    p: trackpressure_core::profile::Profile,
) -> ProfileArrays<'_> {
    (
        p.x.into_pyarray(py),
        p.z.into_pyarray(py),
        p.p.into_pyarray(py),
        p.segment.into_pyarray(py),
    )
}

/// Sinkage and segment at each x, by `at` (the GIL released).
pub(crate) fn sinkage_arrays<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    at: impl Fn(f64) -> (f64, u8) + Sync,
) -> PyResult<SinkageArrays<'py>> {
    let xs = x.as_slice()?.to_vec();
    let (z, seg): (Vec<f64>, Vec<u8>) = py.detach(|| xs.iter().map(|&xi| at(xi)).unzip());
    Ok((z.into_pyarray(py), seg.into_pyarray(py)))
}

pub(crate) type ProfileArrays<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<u8>>,
);

pub(crate) type SinkageArrays<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<u8>>);

/// The general model's layout from the track system's fields, validated.
pub(crate) fn layout_of(py: Python<'_>, t: &TrackSystem) -> PyResult<Layout> {
    Layout::of(t).map_err(|e| to_pyerr(py, e))
}

/// The varied track fields of a sweep, by their public names (a ValueError for any other;
/// `general`: the general model's sweep, which may vary its layout's numbers too).
pub(crate) fn field_arrays<'py>(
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

/// The outputs of a model ("periodic" or "general"): one dict a row (name, unit,
/// long_name, per: "" for one value a solve, "wheel" or "span").
#[pyfunction]
pub(crate) fn output_table<'py>(py: Python<'py>, model: &str) -> PyResult<Vec<Bound<'py, PyDict>>> {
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

/// The varied fields' arrays as slices (contiguous arrays; others are refused by numpy's error).
pub(crate) fn field_slices<'a>(
    arrays: &'a [(Field, PyReadonlyArray1<'_, f64>)],
) -> PyResult<Vec<(Field, &'a [f64])>> {
    arrays
        .iter()
        .map(|(f, a)| Ok((*f, a.as_slice()?)))
        .collect()
}
