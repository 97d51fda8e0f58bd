"""Unstructured sweeps (random designs, no grid): solved along a Morton order of their
inputs, returned in the user's order; equal to cold solves, to a permutation of themselves
and across thread counts."""

from __future__ import annotations

import numpy as np
import pytest

import trackpressure as tp
from trackpressure import _core

T = tp.paper_vehicle("I")


@pytest.fixture(scope="module")
def designs():
    rng = np.random.default_rng(1615)
    m = 10_000

    def vary(v):
        return v * rng.uniform(0.7, 1.3, m)

    d = {
        "weight": vary(T.weight),
        "track_width": vary(T.track_width),
        "initial_tension": vary(T.initial_tension),
        "road_wheel_radius": np.minimum(vary(T.road_wheel_radius), 0.37),
    }
    k = np.exp(rng.uniform(np.log(300.0), np.log(1e4), m))
    n = rng.uniform(0.3, 1.6, m)
    return k, n, d


def test_random_designs_equal_cold_solves(designs):
    k, n, d = designs
    res = tp.sweep(T, k=k, n=n, **d)
    assert np.all(res.status == 0)
    # lift-off (n < 1 on firm ground: the track on the surface) and soft terrain included
    assert np.any(res.liftoff_half_length > 0) and np.any(res.sinkage > 0.3 * d["road_wheel_radius"])
    rng = np.random.default_rng(7)
    for i in rng.choice(len(k), 250, replace=False):
        t = T.replace(**{f: float(v[i]) for f, v in d.items()})
        cold = tp.solve(t, tp.Terrain(k=float(k[i]), n=float(n[i])))
        for name in ("sinkage", "mmp", "track_tension"):
            assert getattr(res, name)[i] == pytest.approx(getattr(cold, name), rel=1e-12), (i, name)


def test_a_permutation_gives_the_same_results_permuted(designs):
    k, n, d = designs
    res = tp.sweep(T, k=k, n=n, outputs=("mmp", "sinkage", "track_tension"), **d)
    perm = np.random.default_rng(11).permutation(len(k))
    again = tp.sweep(
        T, k=k[perm], n=n[perm], outputs=("mmp", "sinkage", "track_tension"), **{f: v[perm] for f, v in d.items()}
    )
    for name in ("mmp", "sinkage", "track_tension"):
        np.testing.assert_allclose(getattr(again, name), getattr(res, name)[perm], rtol=1e-12)
    np.testing.assert_array_equal(again.inputs["k"], k[perm])


def test_threads_and_chunks_do_not_change_unstructured_results(designs):
    k, n, d = designs
    a = tp.sweep(T, k=k, n=n, threads=1, outputs=("mmp",), **d)
    b = tp.sweep(T, k=k, n=n, threads=2, chunk_size=1024, outputs=("mmp",), **d)
    np.testing.assert_array_equal(a.mmp, b.mmp)
    # a chunk that is not a whole number of the core's unstructured lines is rounded up to one
    c = tp.sweep(T, k=k, n=n, threads=2, chunk_size=3 * _core.BATCH_LINE, outputs=("mmp",), **d)
    assert _core.BATCH_NEIGHBOUR_LINE % (3 * _core.BATCH_LINE) != 0
    np.testing.assert_array_equal(a.mmp, c.mmp)


def test_bad_points_keep_their_place(designs):
    k, n, d = designs
    w = d["weight"][:500].copy()
    w[123] = -5.0
    res = tp.sweep(T, k=k[:500], n=n[:500], weight=w)
    assert res.status[123] == 1 and "weight" in res.messages[(123,)]
    assert np.sum(res.status != 0) == 1


def test_sensitivities_of_unstructured_points_keep_their_place(designs):
    """The derivatives of a reordered sweep land at their own points (they are written
    straight to the user's order, like the outputs)."""
    k, n, d = designs
    m = 300  # above two lines: solved in the Morton order
    w, r = d["weight"][:m], d["road_wheel_radius"][:m]
    res = tp.sweep(T, k=k[:m], n=n[:m], weight=w, road_wheel_radius=r, sensitivities=True)
    assert np.all(res.status == 0)
    for i in (0, 17, 150, 299):
        t = T.replace(weight=float(w[i]), road_wheel_radius=float(r[i]))
        single = tp.sensitivity(t, tp.Terrain(k=float(k[i]), n=float(n[i])))
        for p in ("weight", "k", "initial_tension"):
            assert res.sensitivities["mmp"][p][i] == pytest.approx(single.d("mmp", p), rel=1e-6), (i, p)


def test_inputs_that_are_not_finite_mark_their_points_only(designs):
    """NaN or infinite per-point inputs in an unstructured sweep are refused point by point
    (the Morton order counts them as their input's lowest); the other points are solved as
    without them."""
    k, n, d = designs
    m = 400
    kk, nn, w = k[:m].copy(), n[:m].copy(), d["weight"][:m].copy()
    kk[5], w[7], nn[300] = np.nan, np.inf, -np.inf
    res = tp.sweep(T, k=kk, n=nn, weight=w, outputs=("mmp", "sinkage"))
    bad = [5, 7, 300]
    assert list(np.flatnonzero(res.status != 0)) == bad
    assert all(res.status[i] == 1 for i in bad)
    assert "k" in res.messages[(5,)] and "weight" in res.messages[(7,)] and "n" in res.messages[(300,)]
    good = np.setdiff1d(np.arange(m), bad)
    for i in good[::37]:
        cold = tp.solve(T.replace(weight=float(w[i])), tp.Terrain(k=float(kk[i]), n=float(nn[i])))
        assert res.mmp[i] == pytest.approx(cold.mmp, rel=1e-12), i


def test_the_order_resolves_the_terrain_more_finely(designs):
    """The solve order gives n and ln k three bits a round of the Morton interleaving, the
    weight and width two, the other fields one: along it, consecutive points are closer in
    n and ln k than with equal weights, and further apart in a field of weight one (the
    trade the weighting makes); bad weights are refused by name."""
    from trackpressure.batching import ORDER_WEIGHTS, points_order

    k, n, d = designs
    flat = {"n": n, "k": k, **d}
    names = ["n", "k", *d]
    order = points_order(flat, names, None)
    cols = [n, np.log(k), *d.values()]
    plain = _core.morton_order([np.ascontiguousarray(c) for c in cols])
    assert [ORDER_WEIGHTS.get(v, 1) for v in names] == [3, 3, 2, 2, 1, 1]
    assert sorted(order) == list(range(len(n)))

    def step(o, c):
        c = (c - c.min()) / np.ptp(c)
        return float(np.median(np.abs(np.diff(c[o]))))

    for c in cols[:2]:
        assert step(order, c) < 0.7 * step(plain, c)
    assert step(order, d["initial_tension"]) > step(plain, d["initial_tension"])
    with pytest.raises(ValueError, match=r"weights\[1\] = 0 is outside the valid range 1 to 16"):
        _core.morton_order([n, n], None, [1, 0])
    with pytest.raises(ValueError, match="weights: 1 values for 2 columns"):
        _core.morton_order([n, n], None, [1])


def test_a_batch_read_through_an_index_equals_the_gathered_batch_and_refuses_bad_indices():
    t = tp.paper_vehicle("I")
    rng = np.random.default_rng(3)
    m = 3000
    k = np.exp(rng.uniform(np.log(300.0), np.log(1e4), m))
    n = rng.uniform(0.3, 1.6, m)
    w = t.weight * rng.uniform(0.7, 1.3, m)
    idx = rng.permutation(m)[:2000].astype(np.int64)
    base = t._core_dict()
    through = _core.solve_batch(base, {"weight": w}, k, n, "exact", 2, False, ["mmp", "sinkage"], True, idx)
    gathered = _core.solve_batch(base, {"weight": w[idx]}, k[idx], n[idx], "exact", 2, False, ["mmp", "sinkage"], True)
    np.testing.assert_array_equal(through["table"], gathered["table"])
    np.testing.assert_array_equal(through["status"], gathered["status"])
    assert through["table"].shape == (2, 2000)
    for bad, valid in ((m, r"in \[0, 3000\)"), (-1, ">= 0")):
        with pytest.raises(ValueError, match=rf"index = {bad} is invalid: must be integers {valid}"):
            _core.solve_batch(base, {"weight": w}, k, n, "exact", 2, False, None, True, np.array([0, bad]))
