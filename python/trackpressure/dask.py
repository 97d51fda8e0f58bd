"""Sweeps beyond one machine: the Rust batch engine on a Dask cluster.

Nothing here imports dask until it is used; install the extra with
``pip install 'trackpressure[dask]'``.

The broadcast grid is cut into chunks of whole warm-start lines (so results are
bit-for-bit those of a local :func:`trackpressure.sweep`); each chunk is one task that
rebuilds its own points from the small, un-broadcast input arrays (scattered to the
workers once) and solves them in Rust with the GIL released. Tasks are pure: those of a
worker lost mid-sweep are rerun by Dask, and those whose inputs it took along are submitted
again with the inputs scattered afresh.
"""

from __future__ import annotations

from concurrent.futures import CancelledError
from typing import Any

import numpy as np

from ._sweep import SweepResult
from .batching import ENGINES, Collector, memory_spec, plan, solve_points, unstructured_inputs, whole_lines
from .model import TrackSystem

#: Default points per task: a few seconds of work on one core.
DEFAULT_CHUNK_POINTS = 128 * 1024
#: Rounds of resubmitting the tasks whose inputs a lost worker took along.
MAX_ROUNDS = 3


def _chunk_points(chunk_points: int | None, model: str) -> int:
    return whole_lines(chunk_points, DEFAULT_CHUNK_POINTS, "chunk_points", ENGINES[model].line)


def _solve_chunk(
    base: dict[str, Any],
    arrays: dict[str, np.ndarray],
    shape: tuple[int, ...],
    lo: int,
    hi: int,
    geometry: str,
    threads: int,
    model: str = "periodic",
    kept: tuple[str, ...] | None = None,
    wheels: int | None = None,
    wrap_tension: str = "continuous",
    memory: Any = None,
) -> dict[str, Any]:
    """Solve the points lo..hi of the C-ordered grid `shape` (runs on a worker); random
    designs (a 1-D sweep of several per-point inputs) of the periodic model in a Morton
    order of the task's own points."""
    idx = np.unravel_index(np.arange(lo, hi), shape) if shape else ()
    pts = {}
    for name, a in arrays.items():
        b = np.broadcast_to(a, shape)
        # an aligned, contiguous float64 copy: arrays that come through pickling (scattered
        # 0-d inputs) can be misaligned, which the core refuses
        pts[name] = np.require(b[idx] if shape else np.array(b).reshape(1), np.float64, ["C", "A", "O"])
    ordered_by = unstructured_inputs(arrays, shape) if model == "periodic" else []
    kept = ENGINES[model].outputs if kept is None else kept
    return solve_points(base, pts, ordered_by, geometry, threads, kept, model, wheels, wrap_tension, memory)


def sweep(
    track: TrackSystem,
    k: Any,
    n: Any,
    *,
    client: Any,
    geometry: str = "exact",
    chunk_points: int | None = None,
    threads_per_task: int = 1,
    model: str = "periodic",
    outputs: Any = None,
    wrap_tension: str = "continuous",
    travel: str | None = None,
    passes: int = 1,
    k0: float | None = None,
    Au: float | None = None,
    **vary: Any,
) -> SweepResult:
    """A :func:`trackpressure.sweep` computed on a ``distributed.Client``; gathers the
    results into the same :class:`~trackpressure.SweepResult` as a local sweep.

    Args:
        track, k, n, geometry, **vary: as for :func:`trackpressure.sweep`.
        client: a ``distributed.Client``.
        chunk_points: points per task (default 131072, seconds of work), rounded up to
            whole warm-start lines.
        threads_per_task: Rust threads per task; the default 1 lets Dask's worker threads
            (one per core by default) provide the parallelism.
        model, outputs, wrap_tension, travel, passes, k0, Au: as for :func:`trackpressure.sweep`.
    """
    p = plan(
        track,
        k,
        n,
        vary,
        model=model,
        geometry=geometry,
        wrap_tension=wrap_tension,
        outputs=outputs,
        what="the Dask sweep",
        memory=memory_spec(model, travel, passes, k0, Au),
    )
    arrays, shape, kept, wheels = p.arrays, p.shape, p.kept, p.wheels
    total = int(np.prod(shape, dtype=np.int64))
    chunk = _chunk_points(chunk_points, model)
    base = track._core_dict()
    # one scatter per array (a scattered dict would use its keys, "k", "n", as the data keys
    # and collide with a previous call's); unique keys, as a content hash could collide too
    bounds = [(lo, min(total, lo + chunk)) for lo in range(0, total, chunk)]
    collected = Collector(total, shape, kept, model, wheels)
    pending = list(range(len(bounds)))
    # a worker lost mid-sweep takes its tasks along, which Dask reruns, and possibly the
    # last copy of the scattered inputs, which it cannot: the tasks cancelled for that are
    # submitted again with the inputs scattered afresh
    for _ in range(MAX_ROUNDS):
        arrays_f = {name: client.scatter(a, broadcast=True, hash=False) for name, a in arrays.items()}
        futures = {
            i: client.submit(
                _solve_chunk,
                base,
                arrays_f,
                shape,
                bounds[i][0],
                bounds[i][1],
                geometry,
                threads_per_task,
                model,
                kept,
                wheels,
                wrap_tension,
                p.memory,
                pure=True,
            )
            for i in pending
        }
        lost = []
        for i, future in futures.items():
            try:
                out = future.result()
            except CancelledError:
                lost.append(i)
                continue
            lo, hi = bounds[i]
            collected.add(lo, hi - lo, out)
        if not lost:
            break
        pending = lost
    else:
        raise RuntimeError(f"the Dask sweep lost {len(pending)} tasks in each of {MAX_ROUNDS} rounds")
    inputs = {name: np.broadcast_to(a, shape).copy() for name, a in arrays.items()}
    return collected.result(inputs, track, None, geometry)


def sweep_lazy(
    track: TrackSystem,
    k: Any,
    n: Any,
    *,
    geometry: str = "exact",
    chunk_points: int | None = None,
    threads_per_task: int = 1,
    as_dataset: bool = False,
    model: str = "periodic",
    outputs: Any = None,
    wrap_tension: str = "continuous",
    travel: str | None = None,
    passes: int = 1,
    k0: float | None = None,
    Au: float | None = None,
    **vary: Any,
) -> Any:
    """The sweep as dask arrays, one per output (plus ``status``), of the broadcast shape,
    nothing computed yet: reduce them (``.min()``, quantiles, argmin over designs) or store
    them (``to_zarr``) without materialising the grid. Chunks are blocks of the leading
    axis holding about ``chunk_points`` points each; runs on whatever scheduler is active
    (a ``distributed.Client`` when one exists). Values agree with a local sweep to ~1e-11
    (warm-start lines restart at block edges; see README, Sweeps). With ``as_dataset=True``
    the same as an ``xarray.Dataset`` backed by the dask arrays, labelled like
    :meth:`trackpressure.SweepResult.to_xarray` (``.to_zarr(...)`` streams it to disk)."""
    import dask.array as da
    from dask.delayed import delayed

    p = plan(
        track,
        k,
        n,
        vary,
        model=model,
        geometry=geometry,
        wrap_tension=wrap_tension,
        outputs=outputs,
        what="the Dask sweep",
        memory=memory_spec(model, travel, passes, k0, Au),
    )
    arrays, shape, kept, wheels, engine = p.arrays, p.shape, p.kept, p.wheels, p.engine
    if not shape:
        raise ValueError("the lazy sweep needs at least one array input")
    chunk = _chunk_points(chunk_points, model)
    row = int(np.prod(shape[1:], dtype=np.int64))
    rows_per_block = max(1, chunk // max(row, 1))
    base = track._core_dict()
    small = {name: a for name, a in arrays.items()}
    names = list(kept) + ["status", "warning_flags"]
    blocks: dict[str, list[Any]] = {name: [] for name in names}
    for r0 in range(0, shape[0], rows_per_block):
        r1 = min(shape[0], r0 + rows_per_block)
        part = delayed(_solve_chunk, pure=True)(
            base,
            small,
            shape,
            r0 * row,
            r1 * row,
            geometry,
            threads_per_task,
            model,
            kept,
            wheels,
            wrap_tension,
            p.memory,
        )
        bshape = (r1 - r0,) + tuple(shape[1:])
        for name in names:
            dtype = np.uint8 if name in ("status", "warning_flags") else float
            full = bshape + (engine.extra(name, wheels) if name in kept else ())
            item = delayed(_reshaped, pure=True)(part, name, full)
            blocks[name].append(da.from_delayed(item, shape=full, dtype=dtype))
    lazy = {name: da.concatenate(b, axis=0) for name, b in blocks.items()}
    if not as_dataset:
        return lazy
    from .labelled import dataset

    return dataset(shape, arrays, lazy, [], {"geometry": geometry}, model)


def _reshaped(out: dict[str, Any], name: str, shape: tuple[int, ...]) -> np.ndarray:
    if name == "status":
        column = out["status"]
    elif name == "warning_flags":
        column = out["flags"]
    else:
        column = out["columns"][name]
    return np.asarray(column).reshape(shape)
