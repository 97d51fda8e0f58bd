"""Sweeps streamed to Zarr: equal to the in-memory sweep, resumable after an interruption,
recomputing only the missing chunks; a store holding another sweep is refused."""

from __future__ import annotations

import numpy as np
import pytest
import zarr  # noqa: F401  (in the test extra: a missing zarr fails, it does not skip)

import trackpressure as tp
from trackpressure import _core

T = tp.paper_vehicle("I")
KS = np.geomspace(300.0, 9000.0, 700)
NS = np.array([0.6, 1.0, 1.4])[:, None]


def test_streamed_equals_in_memory(tmp_path):
    mem = tp.sweep(T, k=KS, n=NS)
    res = tp.sweep(T, k=KS, n=NS, out=tmp_path / "s.zarr", chunk_size=256)
    assert isinstance(res, tp.StreamedSweep) and res.complete and res.shape == (3, 700)
    assert res.chunks == -(-2100 // 256)
    for name in ("mmp", "sinkage", "track_tension", "residual"):
        np.testing.assert_array_equal(getattr(res, name), getattr(mem, name))
    np.testing.assert_array_equal(res.status, mem.status)
    np.testing.assert_array_equal(res.k, mem.inputs["k"])
    ds = res.to_xarray()
    np.testing.assert_array_equal(ds.mmp.values, mem.mmp)


def test_resume_computes_only_the_missing_chunks(tmp_path, monkeypatch):
    path = tmp_path / "r.zarr"
    calls = []
    real = _core.solve_batch

    def counting(*args, **kw):
        calls.append(len(args[2]))
        return real(*args, **kw)

    monkeypatch.setattr(_core, "solve_batch", counting)

    def stop_after_two(done, total):
        if len(calls) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        tp.sweep(T, k=KS, n=NS, out=path, chunk_size=256, progress=stop_after_two, outputs=("mmp", "sinkage"))
    part = tp.streaming.StreamedSweep(path)
    assert part.chunks_done == 2 and not part.complete
    assert np.isnan(part.mmp.ravel()[-1]) and np.isfinite(part.mmp.ravel()[:512]).all()
    calls.clear()
    res = tp.sweep(T, k=KS, n=NS, out=path, chunk_size=256, outputs=("mmp", "sinkage"))
    assert res.complete and len(calls) == res.chunks - 2
    mem = tp.sweep(T, k=KS, n=NS, outputs=("mmp", "sinkage"))
    np.testing.assert_array_equal(res.mmp, mem.mmp)
    # a different sweep into the same store is refused
    with pytest.raises(ValueError, match="different sweep"):
        tp.sweep(T, k=KS * 2, n=NS, out=path, chunk_size=256, outputs=("mmp", "sinkage"))


def test_failed_points_and_messages_are_stored(tmp_path):
    res = tp.sweep(T, k=[2000.0, -1.0, 3000.0], n=1.0, out=tmp_path / "m.zarr")
    assert res.status.tolist() == [0, 1, 0]
    assert "k" in res.messages[(1,)]


def test_streamed_sweep_restrictions(tmp_path):
    with pytest.raises(ValueError, match="one track system"):
        tp.sweep([T, T], k=KS, n=1.0, out=tmp_path / "x.zarr")
    with pytest.raises(ValueError, match="model='general'"):
        tp.sweep(T.replace(cg_offset=0.2), k=KS, n=1.0, out=tmp_path / "x.zarr")
    with pytest.raises(ValueError, match="sensitivities"):
        tp.sweep(T, k=KS, n=1.0, out=tmp_path / "y.zarr", sensitivities=True)


def test_streamed_unstructured_sweep_follows_neighbours(tmp_path):
    """Random designs streamed to disk are solved, chunk by chunk, in a Morton order of the
    chunk's points: as accurate as the in-memory sweep (to round-off: the orders differ),
    with its few iterations instead of those of the input order, the same whatever the
    order of the points within a chunk, and resumed to the same digits."""
    rng = np.random.default_rng(161)
    m = 3000
    k = np.exp(rng.uniform(np.log(300.0), np.log(1e4), m))
    n = rng.uniform(0.3, 1.6, m)
    w = T.weight * rng.uniform(0.7, 1.3, m)
    b = T.track_width * rng.uniform(0.7, 1.3, m)
    outs = ("mmp", "sinkage", "track_tension", "iterations")
    mem = tp.sweep(T, k=k, n=n, weight=w, track_width=b, outputs=outs)
    res = tp.sweep(T, k=k, n=n, weight=w, track_width=b, outputs=outs, out=tmp_path / "u.zarr", chunk_size=1024)
    assert np.all(res.status == 0)
    for name in ("mmp", "sinkage", "track_tension"):
        np.testing.assert_allclose(getattr(res, name), getattr(mem, name), rtol=1e-12)
    # neighbours, not the input order (which takes ~6.6 iterations a point)
    assert np.mean(res.iterations) < 1.25 * np.mean(mem.iterations)
    # a permutation within each chunk: the same results, permuted
    perm = np.concatenate([lo + rng.permutation(min(1024, m - lo)) for lo in range(0, m, 1024)])
    again = tp.sweep(
        T,
        k=k[perm],
        n=n[perm],
        weight=w[perm],
        track_width=b[perm],
        outputs=outs,
        out=tmp_path / "p.zarr",
        chunk_size=1024,
    )
    np.testing.assert_allclose(again.mmp, res.mmp[perm], rtol=1e-12)

    # interrupted after the first chunk and resumed: bit for bit the uninterrupted store
    def stop_after_one(done, total):
        if done >= 1024:
            raise KeyboardInterrupt

    path = tmp_path / "r.zarr"
    with pytest.raises(KeyboardInterrupt):
        tp.sweep(T, k=k, n=n, weight=w, track_width=b, outputs=outs, out=path, chunk_size=1024, progress=stop_after_one)
    resumed = tp.sweep(T, k=k, n=n, weight=w, track_width=b, outputs=outs, out=path, chunk_size=1024)
    assert resumed.complete
    np.testing.assert_array_equal(resumed.mmp, res.mmp)
