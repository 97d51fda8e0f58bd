"""Sweeps larger than memory: finished chunks streamed to a Zarr store, resumable.

``tp.sweep(track, k=..., n=..., out="big.zarr")`` computes the sweep chunk by chunk (inputs
of a chunk are built from the broadcast views, never the whole flattened grid), writes every
chunk's outputs, status and inputs into the store and only then marks the chunk done. An
interrupted sweep (Ctrl-C, a crash) leaves a readable store that says which chunks are
done; running the same sweep into the same store again computes only the missing chunks.
Peak memory is bounded by the chunk size (about 230 bytes a point of a chunk, plus the
store's own buffers), not by the sweep.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .batching import ENGINES, FLAGS_DOC, STATUS_DOC, check_threads, plan, solve_points, whole_lines
from .model import TrackSystem

#: the store format's version (group attribute ``trackpressure_sweep``)
FORMAT = 1
#: points per chunk of a streamed sweep unless chunk_size says otherwise
DEFAULT_CHUNK = 262_144


def _zarr() -> Any:
    try:
        import zarr
    except ImportError as e:  # pragma: no cover - zarr is in the [xarray] and [test] extras
        raise ImportError("a streamed sweep (out=...) needs zarr: pip install 'trackpressure[xarray]'") from e
    return zarr


class StreamedSweep:
    """A sweep stored in a Zarr group (see :func:`trackpressure.sweep` with ``out=``).

    Attributes:
        path: the store.
        shape: the sweep's shape; outputs: the output names stored; inputs: the input names.
        chunk: points per chunk; chunks: their number; chunks_done: how many are written.

    ``res.mmp`` (any output, ``status``, ``warning_flags``, an input) reads that array
    whole, shaped; ``res.group`` is the Zarr group for chunked access; ``res.messages``
    the failed points' messages; ``res.to_xarray()`` a lazy ``xarray.Dataset``.
    """

    def __init__(self, path: str):
        zarr = _zarr()
        self.path = os.fspath(path)
        self.group = zarr.open_group(self.path, mode="r")
        a = self.group.attrs
        if a.get("trackpressure_sweep") != FORMAT:
            raise ValueError(f"{self.path} is not a trackpressure sweep store (format {FORMAT})")
        self.shape = tuple(a["shape"])
        self.outputs = tuple(a["outputs"])
        self.inputs = tuple(a["inputs"])
        self.chunk = int(a["chunk"])
        self.model = str(a.get("model", "periodic"))

    @property
    def chunks(self) -> int:
        return int(self.group["chunk_done"].shape[0])

    @property
    def done(self) -> np.ndarray:
        """Boolean array: chunk i is written."""
        return np.asarray(self.group["chunk_done"][:], dtype=bool)

    @property
    def chunks_done(self) -> int:
        return int(np.sum(self.done))

    @property
    def complete(self) -> bool:
        return self.chunks_done == self.chunks

    @property
    def size(self) -> int:
        return int(math.prod(self.shape))

    def __getattr__(self, name: str) -> np.ndarray:
        if name.startswith("_") or name in ("group", "shape", "outputs", "inputs", "chunk", "path", "model"):
            raise AttributeError(name)
        if name in self.outputs or name in self.inputs or name in ("status", "warning_flags"):
            a = np.asarray(self.group[name][:])
            return a.reshape(self.shape + a.shape[1:])
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __getitem__(self, name: str) -> np.ndarray:
        """An array by name, also those no attribute can name (``s["sigma_z_max@0.4"]``)."""
        try:
            return self.__getattr__(name)
        except AttributeError:
            raise KeyError(f"{name!r}: not an array of this store (outputs={tuple(self.outputs)})") from None

    @property
    def messages(self) -> dict[tuple[int, ...], str]:
        """{index tuple: message} of the failed points of the written chunks."""
        out: dict[tuple[int, ...], str] = {}
        for i in np.flatnonzero(self.done):
            with open(_messages_file(self.path, int(i)), encoding="utf-8") as fh:
                for flat, msg in json.load(fh):
                    out[tuple(int(v) for v in np.unravel_index(flat, self.shape))] = msg
        return out

    def to_xarray(self) -> Any:
        """A lazy ``xarray.Dataset`` over the store (needs xarray and dask): every output,
        ``status`` and the inputs as variables of the sweep's dimensions ``dim_0, ...``
        (a per-wheel or per-span output with a ``wheel`` or ``span`` dimension more), with
        ``units`` and ``long_name``."""
        import dask.array as da
        import xarray as xr

        from .labelled import INPUT_DOCS

        engine = ENGINES[self.model]
        dims = [f"dim_{i}" for i in range(len(self.shape))]
        data = {}
        coords = {}
        for name in self.outputs + ("status", "warning_flags") + self.inputs:
            arr = da.from_zarr(self.group[name])
            arr = arr.reshape(self.shape + arr.shape[1:])
            extra: list[str] = []
            if name in self.outputs:
                unit, meaning = engine.doc(name)
                per = engine.per_of(name)
                if per:
                    extra = [per]
                    coords[per] = (per, np.arange(1, arr.shape[-1] + 1))
            elif name == "status":
                unit, meaning = STATUS_DOC
            elif name == "warning_flags":
                unit, meaning = FLAGS_DOC
            else:
                unit, meaning = INPUT_DOCS.get(name, ("", ""))
            data[name] = (dims + extra, arr, {"units": unit, "long_name": meaning})
        return xr.Dataset(data, coords=coords, attrs={"complete": int(self.complete), "model": self.model})

    def __repr__(self) -> str:
        return f"<trackpressure.StreamedSweep {self.path} shape={self.shape} chunks {self.chunks_done}/{self.chunks}>"


def _messages_file(path: str, chunk: int) -> str:
    return os.path.join(path, "_messages", f"{chunk}.json")


def _fingerprint(
    base: dict[str, Any],
    arrays: dict[str, np.ndarray],
    geometry: str,
    kept: tuple[str, ...],
    chunk: int,
    model: str = "periodic",
    wrap_tension: str = "continuous",
    memory: Any = None,
) -> str:
    h = hashlib.sha256()
    h.update(json.dumps(base, sort_keys=True, default=str).encode())
    # (the periodic model's fingerprint as it always was: its stores resume; so does a
    # general sweep's without memory)
    extra: list[Any] = [] if model == "periodic" else [model, wrap_tension]
    if memory is not None:
        extra.append(list(memory))
    h.update(json.dumps([geometry, list(kept), chunk] + extra).encode())
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name], dtype=np.float64)
        h.update(name.encode())
        h.update(json.dumps(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def stream_sweep(
    track: TrackSystem,
    k: Any,
    n: Any,
    geometry: str,
    out: str | os.PathLike[str],
    *,
    threads: int | None = None,
    chunk_size: int | None = None,
    outputs: Sequence[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
    model: str = "periodic",
    wrap_tension: str = "continuous",
    memory: Any = None,
    **vary: Any,
) -> StreamedSweep:
    """A sweep of one track system over k, n and varied fields with either model, streamed
    chunk by chunk into the Zarr store ``out`` (resuming an interrupted one)."""
    zarr = _zarr()
    p = plan(
        track,
        k,
        n,
        vary,
        model=model,
        geometry=geometry,
        wrap_tension=wrap_tension,
        outputs=outputs,
        what="a streamed sweep",
        memory=memory,
    )
    threads = check_threads(threads)
    arrays, shape, kept, engine, wheels = p.arrays, p.shape, p.kept, p.engine, p.wheels
    total = math.prod(shape)
    chunk = whole_lines(
        chunk_size if chunk_size is not None else DEFAULT_CHUNK, DEFAULT_CHUNK, "chunk_size", engine.line
    )
    base = track._core_dict()
    fingerprint = _fingerprint(base, arrays, geometry, kept, chunk, model, wrap_tension, memory)
    path = os.fspath(out)
    nchunks = max(1, -(-total // chunk))
    views = {name: np.broadcast_to(a, shape) for name, a in arrays.items()}
    group = zarr.open_group(path, mode="a")
    if group.attrs.get("trackpressure_sweep") is not None:
        if group.attrs.get("fingerprint") != fingerprint:
            raise ValueError(
                f"{path} holds a different sweep (other inputs, outputs or chunk size): give another path, "
                "or remove it to start over"
            )
    else:
        if len(list(group.keys())) > 0:
            raise ValueError(f"{path} is a Zarr group that is not a trackpressure sweep store")
        for name in kept:
            extra = engine.extra(name, wheels)
            group.create_array(name, shape=(total,) + extra, chunks=(chunk,) + extra, dtype="f8", fill_value=np.nan)
        for name in arrays:
            group.create_array(name, shape=(total,), chunks=(chunk,), dtype="f8", fill_value=np.nan)
        group.create_array("status", shape=(total,), chunks=(chunk,), dtype="u1", fill_value=255)
        group.create_array("warning_flags", shape=(total,), chunks=(chunk,), dtype="u1", fill_value=0)
        group.create_array("chunk_done", shape=(nchunks,), chunks=(max(1, min(nchunks, 65536)),), dtype="bool")
        os.makedirs(os.path.join(path, "_messages"), exist_ok=True)
        group.attrs.update(
            {
                "trackpressure_sweep": FORMAT,
                "shape": list(shape),
                "outputs": list(kept),
                "inputs": list(arrays),
                "chunk": chunk,
                "geometry": geometry,
                "model": model,
                "wrap_tension": wrap_tension,
                "memory": None if memory is None else list(memory),
                "fingerprint": fingerprint,
                "track": {key: (None if v is None else v) for key, v in track.to_dict().items()},
            }
        )
    # unstructured points: each chunk solved in a Morton order of its own points (results
    # depend on the chunk size, which the store records, not on the order of the points)
    ordered_by = p.ordered_by
    done_flags = np.asarray(group["chunk_done"][:], dtype=bool)
    done_points = sum(min(chunk, total - int(i) * chunk) for i in np.flatnonzero(done_flags))
    for c in range(nchunks):
        if done_flags[c]:
            continue
        lo, hi = c * chunk, min(total, (c + 1) * chunk)
        idx = np.unravel_index(np.arange(lo, hi), shape) if shape else ()
        part = {
            name: np.ascontiguousarray(v[idx] if shape else v.reshape(1), dtype=np.float64) for name, v in views.items()
        }
        answer = solve_points(base, part, ordered_by, geometry, threads, kept, model, wheels, wrap_tension, memory)
        width = hi - lo
        status = np.broadcast_to(answer["status"], (width,))
        flags = np.broadcast_to(answer["flags"], (width,))
        messages = [(int(i), msg) for i, msg in answer["messages"]]
        for name, v in answer["columns"].items():
            group[name][lo:hi] = np.broadcast_to(v, (width,) + v.shape[1:])
        for name, a in part.items():
            group[name][lo:hi] = np.broadcast_to(a, (width,))
        group["status"][lo:hi] = status
        group["warning_flags"][lo:hi] = flags
        with open(_messages_file(path, c), "w", encoding="utf-8") as fh:
            json.dump([[lo + i, msg] for i, msg in messages], fh)
        group["chunk_done"][c] = True  # last: the chunk counts only once all of it is written
        done_points += width
        if progress is not None:
            progress(done_points, total)
    return StreamedSweep(path)


__all__ = ["DEFAULT_CHUNK", "StreamedSweep", "stream_sweep"]
