"""Sweeps as labelled data: an ``xarray.Dataset`` whose dimensions and coordinates are the
swept inputs and whose variables are the outputs, with units (needs the optional
``xarray``; NetCDF through h5netcdf or netCDF4, Zarr through zarr)."""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from .files import FIELD_DOCS

#: (unit, long name) of every output of a solve, in the core's column order
OUTPUT_DOCS: dict[str, tuple[str, str]] = {
    "sinkage": ("m", "maximum sinkage s, under the road-wheel axes"),
    "min_sinkage": ("m", "minimum sinkage z_m, at mid-span"),
    "junction_sinkage": ("m", "sinkage z_c where the track leaves the road wheel"),
    "log_min_sinkage_ratio": ("1", "ln(z_m / z_c)"),
    "junction_angle_deg": ("deg", "junction angle phi_c"),
    "junction_x": ("m", "junction distance x_c from mid-span"),
    "outer_contact_angle_deg": ("deg", "angle phi_s where the end wheels meet the surface"),
    "horizontal_tension": ("kN/m", "horizontal track tension H per unit width"),
    "track_tension": ("kN/m", "track tension T0s in the free spans per unit width"),
    "suspension_compression": ("m", "additional suspension compression"),
    "tensioner_compression": ("m", "additional tensioner compression"),
    "sprocket_angle_deg": ("deg", "track angle at the sprocket on the terrain"),
    "idler_angle_deg": ("deg", "track angle at the idler on the terrain"),
    "liftoff_half_length": ("m", "half length x0 of the track lying on the surface"),
    "mmp": ("kN/m^2", "mean maximum pressure k s^n"),
    "mgp": ("kN/m^2", "mean ground pressure W / (2b (L + 2r sin phi_s))"),
    "ngp": ("kN/m^2", "nominal ground pressure W / (2bL)"),
    "max_slope_deg": ("deg", "largest track slope between the wheels"),
    "average_slope_deg": ("deg", "average track slope atan((s - z_m)/l)"),
    "R1": ("kN", "reaction under the track between wheels, per half-period and track"),
    "R2": ("kN", "reaction under a road wheel, per half-period and track"),
    "R3": ("kN", "reaction outside an end wheel's axis, per track"),
    "length_gain": ("m", "growth of the lower run between the end-wheel axes"),
    "iterations": ("1", "Newton iterations"),
    "residual": ("1", "largest relative residual of eqs 18, 38, 45 at the returned state"),
}

INPUT_DOCS: dict[str, tuple[str, str]] = {
    "k": ("kN/m^(n+2)", "terrain stiffness k of p = k z^n"),
    "n": ("1", "terrain exponent n of p = k z^n"),
    **FIELD_DOCS,
}

STATUS_DOC = ("1", "0 converged, 1 invalid input, 2 not converged")


def _xarray() -> Any:
    try:
        import xarray as xr
    except ImportError as e:
        raise ImportError("labelled sweeps need xarray: pip install 'trackpressure[xarray]'") from e
    return xr


def _varying_axes(a: np.ndarray) -> tuple[int, ...]:
    """The axes along which a (broadcast) input array changes."""
    axes = []
    for ax in range(a.ndim):
        first = np.take(a, [0], axis=ax)
        if a.shape[ax] > 1 and not np.array_equal(a, np.broadcast_to(first, a.shape), equal_nan=True):
            axes.append(ax)
    return tuple(axes)


def dimensions(
    shape: tuple[int, ...], inputs: dict[str, np.ndarray], lead: list[tuple[str, list[Any]]]
) -> tuple[list[str], dict[str, Any]]:
    """(dimension names, coordinates) for a sweep of ``shape`` whose leading axes are the
    list axes ``lead`` [(name, labels)], the rest spanned by the broadcast ``inputs``: an
    input that changes along one axis only names that axis and is its coordinate (the
    first such input in order k, n, fields names it, the others become coordinates on it);
    an input that changes along several axes is a coordinate over those."""
    dims = [name for name, _ in lead] + [f"axis_{i}" for i in range(len(lead), len(shape))]
    coords: dict[str, Any] = {name: (name, list(labels)) for name, labels in lead}
    multi = []
    for name, a in inputs.items():
        if name in ("track_index", "terrain_index"):
            continue
        a = np.broadcast_to(a, shape)
        axes = _varying_axes(a)
        if len(axes) == 1 and axes[0] >= len(lead):
            ax = axes[0]
            index: list[Any] = [0] * len(shape)
            index[ax] = slice(None)
            values = np.asarray(a[tuple(index)])
            if dims[ax].startswith("axis_"):
                dims[ax] = name
            coords[name] = (dims[ax], values)
        elif axes:
            multi.append((name, a, axes))
        else:
            coords[name] = np.asarray(a.reshape(-1)[0]) if a.size else np.nan
    for name, a, axes in multi:
        where = tuple(slice(None) if ax in axes else 0 for ax in range(len(shape)))
        coords[name] = (tuple(dims[ax] for ax in axes), np.asarray(a[where]))
    for name, c in coords.items():
        unit, meaning = INPUT_DOCS.get(name, ("", ""))
        if unit and isinstance(c, tuple):
            coords[name] = (c[0], c[1], {"units": unit, "long_name": meaning})
    return dims, coords


def dataset(
    shape: tuple[int, ...],
    inputs: dict[str, np.ndarray],
    variables: dict[str, Any],
    lead: list[tuple[str, list[Any]]],
    attrs: dict[str, Any],
) -> Any:
    """An xarray.Dataset of the sweep (variables numpy or dask arrays of ``shape``)."""
    xr = _xarray()
    dims, coords = dimensions(shape, inputs, lead)
    data = {}
    for name, v in variables.items():
        if name == "status":
            unit, meaning = STATUS_DOC
        elif name == "warning_flags":
            unit, meaning = ("1", "bit 1: sinkage >= wheel radius, bit 2: slope > 20 deg")
        else:
            unit, meaning = OUTPUT_DOCS[name]
        data[name] = (dims, v, {"units": unit, "long_name": meaning})
    return xr.Dataset(data, coords=coords, attrs={"source": f"trackpressure {_core.__version__}", **attrs})


def track_labels(tracks: list[Any]) -> list[str]:
    """Names for the track systems of a list axis: a paper vehicle's name where it is one,
    else 'track <i>'."""
    from .model import PAPER_VEHICLES, paper_vehicle

    presets = {name: paper_vehicle(name) for name in PAPER_VEHICLES}
    out = []
    for i, t in enumerate(tracks):
        match = [name for name, p in presets.items() if p == t]
        out.append(match[0] if match else f"track {i}")
    return out
