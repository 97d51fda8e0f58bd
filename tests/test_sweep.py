"""Parametric sweeps through the Rust batch engine."""

import math

import numpy as np
import pytest

import trackpressure as tp

T = tp.paper_vehicle("IV")


def _single(track, k, n, geometry="exact"):
    return tp.solve(track, tp.Terrain(k=float(k), n=float(n)), geometry=geometry)


def test_broadcast_shapes_and_inputs_kept():
    ks = np.geomspace(400, 6000, 5)[:, None]
    r = tp.sweep(T, k=ks, n=1.0, initial_tension=[10.0, 20.0, 40.0])
    assert r.shape == (5, 3) and r.mmp.shape == (5, 3) and r.status.shape == (5, 3)
    assert np.all(r.converged)
    assert np.array_equal(r.inputs["k"], np.broadcast_to(ks, (5, 3)))
    assert np.array_equal(r.inputs["initial_tension"][0], [10.0, 20.0, 40.0])
    assert np.all(r.inputs["n"] == 1.0)
    for name in ("sinkage", "min_sinkage", "track_tension", "mgp", "ngp", "R1", "iterations", "residual"):
        assert getattr(r, name).shape == (5, 3)
    # higher initial tension spreads the load: lower MMP (the paper's Part II trend)
    assert np.all(np.diff(r.mmp, axis=1) < 0)


@pytest.mark.parametrize("vehicle", tp.PAPER_VEHICLES)
def test_agrees_with_single_solves(vehicle):
    """Warm-started sweep points agree with cold single solves to 1e-12 in the main outputs
    (both are Newton iterations polished to round-off; measured ~1e-13), and to 1e-11 in
    the quantities that are small differences: z_m = q z_c, and the compressions ∝ T0s − T0
    (measured up to 3e-12)."""
    track = tp.paper_vehicle(vehicle)
    ks = np.geomspace(350, 8500, 15)
    ns = np.array([0.5, 1.0, 1.4])
    r = tp.sweep(track, k=ks[None, :], n=ns[:, None])
    tolerance = {"mmp": 1e-12, "sinkage": 1e-12, "track_tension": 1e-12, "mgp": 1e-12}
    for i, n in enumerate(ns):
        for j, k in enumerate(ks):
            s = _single(track, k, n)
            for name in ("mmp", "sinkage", "min_sinkage", "track_tension", "suspension_compression", "mgp"):
                a, b = getattr(r, name)[i, j], getattr(s, name)
                # abs: 1e-14 m of a compression or of z_m is round-off
                assert a == pytest.approx(b, rel=tolerance.get(name, 1e-11), abs=1e-14), (name, k, n)


def test_list_of_tracks_and_terrains_as_axes():
    tracks = [tp.paper_vehicle(v) for v in tp.PAPER_VEHICLES]
    r = tp.sweep(tracks, k=np.geomspace(350, 8500, 7), n=1.0)
    assert r.shape == (5, 7)
    assert r.mmp[2, -1] == pytest.approx(_single(tracks[2], 8500, 1.0).mmp, rel=1e-10)
    assert np.array_equal(r.inputs["track_index"][:, 0], np.arange(5))
    terrains = [tp.Terrain(k=2000.0, n=0.8), tp.Terrain.bekker(k_c=5.27, k_phi=1515.04, n=0.7)]
    r = tp.sweep(tracks[:2], terrain=terrains, track_width=[0.4, 0.6])
    assert r.shape == (2, 2, 2)
    # Bekker k resolved with each point's own track width
    assert r.inputs["k"][0, 1, 0] == pytest.approx(5.27 / 0.4 + 1515.04)
    assert r.inputs["k"][0, 1, 1] == pytest.approx(5.27 / 0.6 + 1515.04)
    want = tp.solve(tracks[1].replace(track_width=0.6), terrains[1])
    assert r.mmp[1, 1, 1] == pytest.approx(want.mmp, rel=1e-10)


def test_bad_points_get_a_status_and_the_sweep_goes_on():
    ns = np.array([1.0, -1.0, 2.0, 1.2])
    weights = np.array([138.0, 138.0, 1e-6, 138.0])
    ks = np.array([2000.0, 2000.0, 1e9, 3000.0])
    r = tp.sweep(T, k=ks, n=ns, weight=weights)
    assert list(r.status) == [tp.CONVERGED, tp.INVALID_INPUT, tp.NOT_CONVERGED, tp.CONVERGED]
    assert math.isnan(r.mmp[1]) and math.isnan(r.mmp[2])
    assert "n = -1" in r.messages[(1,)]
    assert "converge" in r.messages[(2,)]
    assert r.mmp[3] == pytest.approx(_single(T, 3000.0, 1.2).mmp, rel=1e-10)
    assert r.mmp[0] == pytest.approx(_single(T, 2000.0, 1.0).mmp, rel=1e-10)
    # a count field with a fractional value is an invalid point, not a crash
    r = tp.sweep(T, k=2000.0, n=1.0, road_wheels=[4, 4.5, 5])
    assert list(r.status) == [0, 1, 0]


def test_large_and_small_calls_answer_alike():
    """A call of the core large enough to fill its answer on the pool's threads (>= 16,384
    points) gives the same table, status, flags and messages as small calls, which fill it
    on the caller's: bad points (invalid, not converged) in place, the iterations and
    residual of a failed point kept."""
    m = 20_000
    ks = np.geomspace(300.0, 9000.0, m)
    ns = np.full(m, 0.9)
    weights = np.full(m, 138.0)
    ns[[5, 17_000]] = -1.0
    ks[[9, 18_500]], weights[[9, 18_500]], ns[[9, 18_500]] = 1e8, 1e-6, 1.0
    outs = ("mmp", "sinkage", "iterations", "residual")
    big = tp.sweep(T, k=ks, n=ns, weight=weights, outputs=outs, chunk_size=m)
    small = tp.sweep(T, k=ks, n=ns, weight=weights, outputs=outs, chunk_size=1024)
    assert list(big.status[[5, 9, 17_000, 18_500]]) == [tp.INVALID_INPUT, tp.NOT_CONVERGED] * 2
    for name in outs:
        np.testing.assert_array_equal(getattr(big, name), getattr(small, name))
    np.testing.assert_array_equal(big.status, small.status)
    np.testing.assert_array_equal(big.warning_flags, small.warning_flags)
    assert big.messages == small.messages and set(big.messages) == {(5,), (9,), (17_000,), (18_500,)}
    assert big.iterations[9] > 0 and np.isfinite(big.residual[9]) and np.isnan(big.mmp[9])


def test_thread_count_and_chunking_do_not_change_results():
    ks = np.geomspace(350, 8500, 300)
    a = tp.sweep(T, k=ks, n=0.9, threads=1)
    b = tp.sweep(T, k=ks, n=0.9, threads=2)
    c = tp.sweep(T, k=ks, n=0.9, threads=2, chunk_size=1)  # rounded up to whole lines
    for name in ("mmp", "sinkage", "track_tension", "min_sinkage"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
        assert np.array_equal(getattr(a, name), getattr(c, name))


def test_interruption_leaves_no_corrupted_state():
    ks = np.geomspace(350, 8500, 1000)
    calls = []

    def stop_after_first_chunk(done, total):
        calls.append((done, total))
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        tp.sweep(T, k=ks, n=1.0, progress=stop_after_first_chunk, chunk_size=256)
    assert calls == [(256, 1000)]
    # the engine is intact: the same sweep afterwards equals an undisturbed one
    again = tp.sweep(T, k=ks, n=1.0, chunk_size=256)
    ref = tp.sweep(T, k=ks, n=1.0)
    assert np.array_equal(again.mmp, ref.mmp) and np.all(again.converged)


def test_progress_callback_and_bar():
    seen = []
    tp.sweep(T, k=np.geomspace(350, 8500, 600), n=1.0, progress=lambda d, t: seen.append((d, t)), chunk_size=256)
    assert seen == [(256, 600), (512, 600), (600, 600)]
    r = tp.sweep(T, k=[350.0, 700.0], n=1.0, progress=True)  # tqdm bar on stderr
    assert np.all(r.converged)


def test_to_pandas():
    r = tp.sweep(T, k=np.array([500.0, 5000.0]), n=1.0, initial_tension=[[10.0], [30.0]])
    df = r.to_pandas()
    assert len(df) == 4
    assert {"k", "n", "initial_tension", "mmp", "sinkage", "status"} <= set(df.columns)
    assert df["mmp"].iloc[0] == r.mmp.ravel()[0]


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(k=1.0), "give k and n"),
        (dict(k=1.0, n=1.0, terrain=tp.Terrain(k=1.0, n=1.0)), "not both"),
        (dict(k=[1.0, 2.0], n=[1.0, 2.0, 3.0]), "broadcast"),
        (dict(k=1.0, n=1.0, upper_spans=[1.0]), "cannot be varied"),
        (dict(k=1.0, n=1.0, wheel_count=3), "cannot be varied"),
        (dict(k=1.0, n=1.0, threads=0), "threads"),
        (dict(k=1.0, n=1.0, geometry="fast"), "geometry"),
        (dict(k="soft", n=1.0), "k = "),
    ],
)
def test_bad_sweep_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        tp.sweep(T, **kwargs)


def test_outputs_keeps_exactly_the_chosen_columns():
    t = tp.paper_vehicle("I")
    ks = np.geomspace(350, 8500, 300)
    full = tp.sweep(t, k=ks, n=np.array([0.8, 1.2])[:, None])
    some = tp.sweep(t, k=ks, n=np.array([0.8, 1.2])[:, None], outputs=("mmp", "sinkage", "residual"))
    assert set(some._columns) == {"mmp", "sinkage", "residual"}
    for name in ("mmp", "sinkage", "residual"):
        assert np.array_equal(getattr(some, name), getattr(full, name), equal_nan=True)
    assert np.array_equal(some.status, full.status)
    assert not hasattr(some, "track_tension") and some.outputs == ("mmp", "sinkage", "residual")
    with pytest.raises(AttributeError, match="not kept"):
        _ = some.track_tension
    # only three columns stored, each in a buffer of its own
    assert all(c.base is None or c.base.nbytes == full.size * 8 for c in some._columns.values())
    assert sum(c.nbytes for c in some._columns.values()) == 3 * full.size * 8
    with pytest.raises(tp.InvalidParameterError, match="outputs = "):
        tp.sweep(t, k=ks, n=1.0, outputs=("mmp", "nonsense"))
    with pytest.raises(tp.InvalidParameterError, match="outputs = "):
        tp.sweep(t, k=ks, n=1.0, outputs=())


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(k=2000.0, n=1.0),
        dict(k=2000, n=np.float64(0.8), initial_tension=30.0, weight=np.float32(180.5)),
        dict(k=900.0, n=0.6, outputs=("mmp", "iterations"), geometry="linearized"),
        dict(k=-5.0, n=1.0),  # an invalid point: status and message, no exception
        dict(k=2000.0, n=1.0, road_wheel_radius=5.0),  # wheels overlapping: invalid
    ],
)
def test_a_one_point_sweep_of_scalars_is_the_general_sweep_of_that_point(kwargs):
    """Scalars take a short path past the broadcasting and chunking (a one-point sweep then
    costs a few microseconds more than a solve); the same inputs as 0-d arrays take the
    general one. Everything a result holds must be the same."""
    t = tp.paper_vehicle("I")
    fast = tp.sweep(t, **kwargs)
    as_arrays = {
        name: (np.array(v, dtype=np.float64) if name not in ("outputs", "geometry") else v)
        for name, v in kwargs.items()
    }
    general = tp.sweep(t, **as_arrays)
    assert fast.shape == general.shape == ()
    assert fast.outputs == general.outputs
    for name in fast.outputs:
        a, b = getattr(fast, name), getattr(general, name)
        assert a.shape == b.shape == () and a.dtype == b.dtype
        assert np.array_equal(a, b, equal_nan=True), name
    for name in ("status", "warning_flags"):
        a, b = getattr(fast, name), getattr(general, name)
        assert a.shape == () and a.dtype == b.dtype and a == b
    assert fast.messages == general.messages
    assert fast.inputs.keys() == general.inputs.keys()
    for name, a in fast.inputs.items():
        b = general.inputs[name]
        assert a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b), name
    assert fast.tracks is general.tracks is t and fast.terrains is general.terrains is None
    assert fast.geometry == general.geometry and repr(fast) == repr(general)
    if kwargs["k"] < 0:
        assert fast.status == tp.INVALID_INPUT and "k = -5" in fast.messages[()]


def test_the_core_takes_a_checked_track_or_its_fields_alike():
    from trackpressure import _core

    t = tp.paper_vehicle("II")
    k, n = np.geomspace(400.0, 6000.0, 40), np.linspace(0.5, 1.4, 40)
    over = {"initial_tension": np.linspace(10.0, 60.0, 40)}
    a = _core.solve_batch(t._checked(), over, k, n)
    b = _core.solve_batch(t._core_dict(), over, k, n)
    assert np.array_equal(a["table"], b["table"], equal_nan=True)
    assert np.array_equal(a["status"], b["status"]) and a["messages"] == b["messages"]
    with pytest.raises(TypeError):
        _core.solve_batch([1, 2], over, k, n)
