"""Parametric sweeps: many solves in the Rust core, in parallel, in one call."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from . import _core
from .batching import (
    CONVERGED,
    ENGINES,
    INVALID_INPUT,
    NOT_CONVERGED,
    OUTSIDE_MODEL,
    STATUS_NAMES,
    Collector,
    as_array,
    broadcast_shape,
    check_geometry_and_fields,
    check_model_choices,
    check_threads,
    check_wrap_tension,
    kept_outputs,
    memory_spec,
    most_wheels,
    points_order,
    unstructured_inputs,
    whole_lines,
)
from .model import Terrain, TrackSystem, check_model

__all__ = ["CONVERGED", "INVALID_INPUT", "NOT_CONVERGED", "OUTSIDE_MODEL", "SweepResult", "sweep"]


class SweepResult:
    """Outputs of a sweep: one numpy array per output of :func:`trackpressure.solve` (same
    names and units), of :attr:`shape` (a general sweep's per-wheel outputs of shape
    ``(*shape, wheels)``, its per-span ones ``(*shape, wheels - 1)``, NaN-padded where the
    wheel count varies); failed points hold NaN.

    Attributes:
        model: "periodic" or "general".
        shape: (tracks?, terrains?, *broadcast shape of k, n and the varied fields); the
            leading axes exist only when a list of track systems / terrains was given.
        status: uint8 array, 0 converged, 1 invalid input, 2 not converged, 3 outside the
            model (the design leaves what the model represents: see ``messages``).
        warning_flags: uint8 array, bit 1 sinkage >= wheel radius, bit 2 slope > 20 deg.
        messages: {index tuple: message} for every failed point.
        inputs: {name: array of :attr:`shape`} of k, n and every varied field (plus
            ``track_index`` / ``terrain_index`` for list axes).
        tracks, terrains: the track systems and terrains of the list axes (or the single ones).
    """

    def __init__(
        self,
        shape: tuple[int, ...],
        columns: dict[str, np.ndarray],
        status: np.ndarray,
        flags: np.ndarray,
        messages: dict[tuple[int, ...], str],
        inputs: dict[str, np.ndarray],
        tracks: Any,
        terrains: Any,
        geometry: str,
        model: str = "periodic",
    ) -> None:
        self.model = model
        self.shape = shape
        self._columns = columns
        self.status = status
        self.warning_flags = flags
        self.messages = messages
        self.inputs = inputs
        self.tracks = tracks
        self.terrains = terrains
        self.geometry = geometry
        #: with ``sensitivities=True``: {output: {parameter: array}} of derivatives and of
        #: elasticities; None otherwise
        self.sensitivities: dict[str, Any] | None = None
        self.elasticities: dict[str, Any] | None = None

    def __getattr__(self, name: str) -> np.ndarray:
        """The output arrays, by name (``res.mmp``)."""
        if not name.startswith("_"):
            columns = self.__dict__.get("_columns", {})
            if name in columns:
                return np.asarray(columns[name])
            model = self.__dict__.get("model", "periodic")
            if name in ENGINES[model].outputs:
                raise AttributeError(f"output {name!r} was not kept by this sweep (outputs={tuple(columns)})")
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __getitem__(self, name: str) -> np.ndarray:
        """An output array by name, also those no attribute can name
        (``res["sigma_z_max@0.4"]``)."""
        if name in self._columns:
            return np.asarray(self._columns[name])
        raise KeyError(f"{name!r}: not an output this sweep kept (outputs={tuple(self._columns)})")

    @property
    def outputs(self) -> tuple[str, ...]:
        """The outputs this sweep kept."""
        return tuple(self._columns)

    @property
    def converged(self) -> np.ndarray:
        """Boolean array: the point converged."""
        return np.asarray(self.status == CONVERGED)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64))

    def __len__(self) -> int:
        return self.size

    def __dir__(self) -> list[str]:
        return sorted(set(super().__dir__()) | set(self._columns))

    def __repr__(self) -> str:
        counts = {STATUS_NAMES[s]: int(np.sum(self.status == s)) for s in STATUS_NAMES}
        return f"<trackpressure.SweepResult model={self.model} shape={self.shape} {counts}>"

    def to_xarray(self, track_names: Sequence[str] | None = None) -> Any:
        """The sweep as an ``xarray.Dataset`` (needs xarray): one dimension per sweep axis,
        named after the input that spans it (``k``, ``n``, a varied field; ``track`` and
        ``terrain`` for list axes, labelled with the vehicles' names — a paper vehicle's, or
        ``track_names`` — and the terrains' names), the inputs as coordinates, and every
        output, ``status`` and ``warning_flags`` as variables with ``units`` and
        ``long_name`` attributes; a general sweep's per-wheel outputs on a ``wheel``
        dimension (1 … N from the sprocket end), its per-span ones on ``span``.
        ``ds.mmp.sel(n=1.0, method="nearest")`` gives the k curves; ``ds.to_netcdf(...)``,
        ``ds.to_zarr(...)`` store it."""
        from .labelled import dataset, track_labels

        lead = []
        if isinstance(self.tracks, list):
            names = list(track_names) if track_names is not None else track_labels(self.tracks)
            if len(names) != len(self.tracks):
                raise ValueError(f"track_names = {track_names!r} is invalid: must have {len(self.tracks)} names")
            lead.append(("track", names))
        if isinstance(self.terrains, list):
            lead.append(("terrain", [t.name or f"terrain {i}" for i, t in enumerate(self.terrains)]))
        variables = dict(self._columns)
        variables["status"] = self.status
        variables["warning_flags"] = self.warning_flags
        return dataset(
            self.shape, self.inputs, variables, lead, {"geometry": self.geometry, "model": self.model}, self.model
        )

    def to_pandas(self) -> Any:
        """A DataFrame with one row per point: inputs, outputs, status and warning flags
        (needs pandas). Per-wheel and per-span outputs are columns of their own,
        ``wheel_sinkage_1`` … ``wheel_sinkage_N`` (from the sprocket end)."""
        try:
            import pandas as pd  # type: ignore[import-untyped]
        except ImportError as e:
            raise ImportError("SweepResult.to_pandas needs pandas: pip install 'trackpressure[pandas]'") from e
        data = {k: np.ravel(v) for k, v in self.inputs.items()}
        for name, v in self._columns.items():
            v = np.asarray(v)
            if v.ndim > len(self.shape):
                flat = v.reshape(-1, v.shape[-1])
                data.update({f"{name}_{j + 1}": flat[:, j] for j in range(v.shape[-1])})
            else:
                data[name] = np.ravel(v)
        data["status"] = np.ravel(self.status)
        data["warning_flags"] = np.ravel(self.warning_flags)
        return pd.DataFrame(data)


def _terrain_k_n(terr: Terrain | None, flat: dict[str, np.ndarray], tr: TrackSystem) -> tuple[np.ndarray, np.ndarray]:
    """k and n of a block of points: the given arrays, or a terrain's (a Bekker terrain's k
    for each point's track width)."""
    if terr is None:
        return flat["k"], flat["n"]
    nn = np.array([terr.n])
    if terr.k is not None:
        return np.array([terr.k]), nn
    width = flat.get("track_width", np.array([tr.track_width]))
    assert terr.k_c is not None and terr.k_phi is not None
    return np.ascontiguousarray(terr.k_c / width + terr.k_phi), nn


def _inputs(
    k_used: np.ndarray,
    n_used: np.ndarray,
    arrays: dict[str, np.ndarray],
    shape: tuple[int, ...],
    inner: tuple[int, ...],
    tracks: int,
    terrains: int,
    track_axis: bool,
    terrain_axis: bool,
) -> dict[str, np.ndarray]:
    """The inputs of every point, shaped: k and n as used, the varied fields, and the
    indices of the list axes."""
    inputs = {"k": k_used.reshape(shape), "n": n_used.reshape(shape)}
    for name, a in arrays.items():
        if name not in inputs:
            inputs[name] = np.broadcast_to(a, shape).copy()
    if track_axis:
        inputs["track_index"] = np.broadcast_to(
            np.arange(tracks).reshape((tracks,) + (1,) * (len(shape) - 1)), shape
        ).copy()
    if terrain_axis:
        idx = np.arange(terrains).reshape((1,) * bool(track_axis) + (terrains,) + (1,) * len(inner))
        inputs["terrain_index"] = np.broadcast_to(idx, shape).copy()
    return inputs


def _progress_bar(progress: Any, total: int) -> tuple[Any, Any]:
    if callable(progress) and not isinstance(progress, bool):
        return None, progress
    show = progress if progress is not None else (total >= 200_000 and sys.stderr.isatty())
    if not show:
        return None, None
    try:
        from tqdm import tqdm  # type: ignore[import-untyped]
    except ImportError:
        return None, None
    return tqdm(total=total, unit="solve", unit_scale=True, desc="trackpressure sweep"), None


def sweep(
    track: TrackSystem | Sequence[TrackSystem],
    k: Any = None,
    n: Any = None,
    *,
    geometry: str = "exact",
    progress: bool | Callable[[int, int], None] | None = None,
    terrain: Terrain | Sequence[Terrain] | None = None,
    threads: int | None = None,
    chunk_size: int | None = None,
    sensitivities: bool = False,
    outputs: Sequence[str] | None = None,
    model: str = "periodic",
    wrap_tension: str = "continuous",
    out: Any = None,
    travel: str | None = None,
    passes: int = 1,
    k0: float | None = None,
    Au: float | None = None,
    **vary: Any,
) -> Any:
    """Solve many points in the Rust core, in parallel.

    Args:
        track: a track system, or a list of them (a leading sweep axis).
        k, n: terrain stiffness (kN/m^(n+2)) and exponent: scalars or arrays.
        geometry: "exact" or "linearized" (the periodic model's choice).
        progress: None shows a progress bar (tqdm) for long sweeps on a terminal; True /
            False force it on / off; a callable ``f(done, total)`` is called after each chunk.
        terrain: instead of k and n, a Terrain or a list of them (a sweep axis after the
            tracks); Bekker terrains get k = k_c/b + k_phi for each point's track width.
        threads: worker threads (default: RAYON_NUM_THREADS, else all cores).
        chunk_size: points per call into the core (progress and Ctrl-C granularity;
            default 16,384, 65,536 for unstructured points); rounded up to a multiple of
            the core's warm-start line, so results do not depend on it.
        sensitivities: also the derivatives of the outputs of ``trackpressure.sensitivity``
            with respect to the continuous parameters, per point (``.sensitivities[output][param]``,
            ``.elasticities[output][param]``, arrays of the sweep's shape), computed in Rust
            (the general model: the outputs of ``GENERAL_SENS_OUTPUTS``, by differences of
            warm-started solves, about as costly as 50 solves a point).
        outputs: the outputs to keep (names of the model's output table; default all), and
            the soil stress ``"sigma_z_max@DEPTH"``: the largest vertical stress under a track
            at DEPTH m (:func:`trackpressure.soil_stress_max`, concentration 4; the track
            system needs ``track_gauge``; read it as ``res["sigma_z_max@0.4"]``; each
            converged point solved once more in Python for it, ~0.3 ms a point). The
            others are not stored, so a sweep's memory scales with what it keeps (8 bytes a
            point per output, per wheel for per-wheel ones, plus 2 for status and flags and
            8 per input array).
        model: "periodic" (default) or "general" (the CG anywhere; ``cg_offset`` can then be
            varied too). A general sweep keeps the outputs of :class:`GeneralResult`, the
            per-wheel ones as arrays of shape ``(*shape, road_wheels)`` and the per-span ones
            ``(*shape, road_wheels - 1)``.
        wrap_tension: the general model's choice, as for :func:`trackpressure.solve`.
        travel, passes: the terrain's memory for every point (general model; as for
            :func:`trackpressure.solve`): each point solved pass by pass, each pass started
            from the same pass of the previous point; the last pass's outputs, with the
            ``multipass_coefficient``. k0, Au: its unloading parameters (kN/m^3, kN/m^4),
            where ``terrain=`` does not carry them.
        out: a path: stream the sweep chunk by chunk into this Zarr store instead of
            holding it in memory, and return a :class:`~trackpressure.streaming.StreamedSweep`
            (one track system, k and n given, no sensitivities). An interrupted streamed
            sweep resumes: the same call computes only the chunks the store does not hold
            yet. ``chunk_size`` (default 262,144 points) bounds the memory.
        **vary: TrackSystem fields with arrays of values, e.g. ``initial_tension=np.linspace(10, 80, 50)``.

    k, n and the varied fields broadcast together by numpy's rules. One bad point never
    aborts the sweep: it gets a status and a message. Ctrl-C stops between chunks.
    """
    check_model(model)
    check_wrap_tension(wrap_tension, model)
    given = [terrain] if isinstance(terrain, Terrain) else list(terrain) if terrain is not None else []
    memory = memory_spec(model, travel, passes, k0, Au, [t for t in given if isinstance(t, Terrain)])
    if out is not None:
        from .streaming import stream_sweep

        if terrain is not None or sensitivities:
            raise ValueError("a streamed sweep (out=...) takes k and n and no sensitivities")
        if not isinstance(track, TrackSystem):
            raise ValueError("a streamed sweep (out=...) takes one track system, not a list")
        if k is None or n is None:
            raise ValueError("give k and n")
        cb = progress if callable(progress) and not isinstance(progress, bool) else None
        return stream_sweep(
            track,
            k,
            n,
            geometry,
            out,
            threads=threads,
            chunk_size=chunk_size,
            outputs=outputs,
            progress=cb,
            model=model,
            wrap_tension=wrap_tension,
            memory=memory,
            **vary,
        )
    tracks: list[TrackSystem]
    if isinstance(track, TrackSystem):
        tracks, track_axis = [track], False
    else:
        tracks, track_axis = list(track), True
        if not tracks or not all(isinstance(t, TrackSystem) for t in tracks):
            raise TypeError("track must be a trackpressure.TrackSystem or a non-empty list of them")
    terrains: list[Terrain | None]
    if terrain is not None:
        if k is not None or n is not None:
            raise ValueError("give either terrain=... or k and n, not both")
        terrain_axis = not isinstance(terrain, Terrain)
        terrains = [terrain] if isinstance(terrain, Terrain) else list(terrain)
        if not terrains or not all(isinstance(t, Terrain) for t in terrains):
            raise TypeError("terrain must be a trackpressure.Terrain or a non-empty list of them")
    else:
        if k is None or n is None:
            raise ValueError("give k and n (or terrain=...)")
        terrain_axis = False
        terrains = [None]
    check_geometry_and_fields(geometry, vary, model)
    threads = check_threads(threads)
    check_model_choices(tracks, model, geometry)

    # one point of plain numbers (the common call in a loop or an optimizer): straight to
    # the core, without the broadcasting and chunking that arrays need
    if (
        terrain is None
        and not track_axis
        and not sensitivities
        and model == "periodic"
        and chunk_size is None
        and not progress
        and _plain_real(k)
        and _plain_real(n)
        and all(_plain_real(v) for v in vary.values())
    ):
        fields = {name: float(v) for name, v in vary.items()}
        return _one_point(tracks[0], float(k), float(n), fields, geometry, threads, outputs)
    arrays = {name: as_array(name, v) for name, v in vary.items()}
    if terrain is None:
        arrays = {"k": as_array("k", k), "n": as_array("n", n), **arrays}
    inner = broadcast_shape(arrays)
    lead = ((len(tracks),) if track_axis else ()) + ((len(terrains),) if terrain_axis else ())
    shape = lead + inner
    m = math.prod(inner)
    total = m * len(tracks) * len(terrains)

    # unstructured points (several inputs varying from point to point, no grid): solved in
    # a Morton order over the inputs so that warm starts follow neighbours, in the core's
    # longer lines of such points (chunks of whole lines: the results do not depend on them)
    ordered_by = unstructured_inputs(arrays, inner) if model == "periodic" else []
    line = _core.BATCH_NEIGHBOUR_LINE if ordered_by else ENGINES[model].line
    # (unstructured: 64k points a call, ~0.2 s: 32 lines of 512 for the threads to share)
    chunk = whole_lines(chunk_size, 64 * 1024 if ordered_by else 16 * 1024, "chunk_size", line)

    flat = {
        name: np.require(np.broadcast_to(a, inner), np.float64, ["C", "A"]).reshape(-1) for name, a in arrays.items()
    }
    engine = ENGINES[model]
    kept = kept_outputs(outputs, model)
    wheels = most_wheels(tracks, flat.get("road_wheels"))
    collected = Collector(total, shape, kept, model, wheels)
    k_used = np.empty(total)
    n_used = np.empty(total)
    # (the core reads each chunk of the order from the inputs in place: nothing gathered)
    order = points_order(flat, ordered_by, threads)
    bar, callback = _progress_bar(progress, total)
    done = 0
    try:
        for ti, tr in enumerate(tracks):
            base = tr._checked()
            for ei, terr in enumerate(terrains):
                offset = (ti * len(terrains) + ei) * m
                kk, nn = _terrain_k_n(terr, flat, tr)
                k_used[offset : offset + m] = kk
                n_used[offset : offset + m] = nn
                over = {name: a for name, a in flat.items() if name not in ("k", "n")}
                for lo in range(0, m, chunk):
                    hi = min(m, lo + chunk)

                    def part(a: np.ndarray, lo: int = lo, hi: int = hi) -> np.ndarray:
                        # (points solved in an order: the whole inputs, read through it)
                        return a if len(a) == 1 or order is not None else a[lo:hi]

                    answer = engine.solve(
                        base,
                        {name: part(a) for name, a in over.items()},
                        part(kk),
                        part(nn),
                        geometry,
                        threads,
                        kept,
                        order=None if order is None else order[lo:hi],
                        sensitivities=sensitivities,
                        wheels=wheels,
                        wrap_tension=wrap_tension,
                        memory=memory,
                    )
                    width = hi - lo
                    # results go straight to the user's order (points solved in the Morton one)
                    positions = None if order is None else offset + order[lo:hi]
                    collected.add(offset + lo, width, answer, positions)
                    done += width
                    if bar is not None:
                        bar.update(width)
                    if callback is not None:
                        callback(done, total)
    finally:
        if bar is not None:
            bar.close()
    inputs = _inputs(k_used, n_used, arrays, shape, inner, len(tracks), len(terrains), track_axis, terrain_axis)
    res = collected.result(
        inputs,
        tracks if track_axis else tracks[0],
        (terrains if terrain_axis else terrains[0]) if terrain is not None else None,
        geometry,
    )
    sens_flat, sens_params = collected.sens, collected.sens_params
    if sensitivities and sens_flat is not None:
        res.sensitivities = {
            o: {p: sens_flat[:, i, j].reshape(shape) for j, p in enumerate(sens_params)}
            for i, o in enumerate(engine.sens_outputs)
        }
        res.elasticities = {}
        for o in engine.sens_outputs:
            if o not in kept:
                continue  # its value was not kept: derivatives only
            y = getattr(res, o)
            res.elasticities[o] = {}
            for p, dv in res.sensitivities[o].items():
                theta = inputs.get(p)
                if theta is None:
                    theta = _param_value(tracks, p, shape, track_axis)
                with np.errstate(divide="ignore", invalid="ignore"):
                    res.elasticities[o][p] = np.where(y != 0, dv * theta / y, np.nan)
    return res


def _plain_real(v: Any) -> bool:
    """Whether a sweep input is a plain real number (a Python or numpy float, or an integer
    that converts exactly), which a one-point sweep takes without numpy's broadcasting."""
    if type(v) is float or isinstance(v, np.floating):
        return True
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_)) and abs(int(v)) <= 2**53


def _one_point(
    track: TrackSystem,
    k: float,
    n: float,
    fields: dict[str, float],
    geometry: str,
    threads: int | None,
    outputs: Any,
) -> SweepResult:
    """The sweep of one point given by scalars: the core's batch of that point and the
    result the general path builds for shape (), without the broadcasting and chunking it
    needs for arrays, which would cost several times the solve itself. The same core call
    as any sweep's, so the same numbers."""
    kept = kept_outputs(outputs)
    one = {name: np.array([v]) for name, v in fields.items()}
    kk, nn = np.array([k]), np.array([n])
    out = _core.solve_batch(
        track._checked(), one, kk, nn, geometry, threads, False, None if outputs is None else list(kept), False, None
    )
    # (the SweepResult built here, not by a Collector, whose set-up would be a third of the call)
    messages: dict[tuple[int, ...], str] = {(): out["messages"][0][1]} if out["messages"] else {}
    inputs = {"k": kk.reshape(()), "n": nn.reshape(()), **{name: a.reshape(()) for name, a in one.items()}}
    return SweepResult(
        (),
        dict(zip(kept, out["table"].reshape(len(kept)))),
        out["status"].reshape(()),
        out["flags"].reshape(()),
        messages,
        inputs,
        track,
        None,
        geometry,
    )


def _param_value(tracks: list[TrackSystem], p: str, shape: tuple[int, ...], track_axis: bool) -> np.ndarray:
    """The value of a non-varied parameter at every point (from the track of each point)."""
    if p.startswith("upper_spans["):
        i = int(p[len("upper_spans[") : -1])
        vals = [t.upper_spans[i] if t.upper_spans is not None else np.nan for t in tracks]
    elif p.startswith("wheel_stiffness["):
        i = int(p[len("wheel_stiffness[") : -1])
        vals = [t.wheel_stiffness[i] if t.wheel_stiffness is not None else t.suspension_stiffness for t in tracks]
    else:
        vals = [float(getattr(t, p)) for t in tracks]
    v = np.array(vals)
    if track_axis:
        return np.broadcast_to(v.reshape((len(tracks),) + (1,) * (len(shape) - 1)), shape)
    return np.broadcast_to(v[0], shape)
