"""The general model through every sweep path, as the periodic one: labelled output with
a ``wheel`` dimension, pandas columns per wheel, progress and chunking, ``outputs=``,
streaming to Zarr with resume, Dask bit-for-bit; and the typed error of a design that
leaves the model, in a solve and as a sweep status."""

from __future__ import annotations

import numpy as np
import pytest
import zarr  # noqa: F401  (in the test extra: a missing zarr fails, it does not skip)

import trackpressure as tp
from trackpressure import _core
from trackpressure import dask as tpd

xr = pytest.importorskip("xarray")  # the [test] extra installs it: never skipped in CI
pd = pytest.importorskip("pandas")

T = tp.paper_vehicle("I")
KS = np.geomspace(400.0, 8000.0, 40)
CGS = np.array([-0.3, 0.0, 0.25])


def _grid(**kw):
    return tp.sweep(T, k=KS[None, :], n=0.9, cg_offset=CGS[:, None], model="general", **kw)


@pytest.fixture(scope="module")
def grid():
    return _grid()


def test_general_sweep_to_xarray_has_wheel_and_span_dimensions(grid):
    ds = grid.to_xarray()
    assert grid.model == "general" and ds.attrs["model"] == "general"
    assert ds.mmp.dims == ("cg_offset", "k")
    assert ds.wheel_sinkage.dims == ("cg_offset", "k", "wheel") and ds.sizes["wheel"] == T.road_wheels
    assert ds.span_horizontal_tension.dims == ("cg_offset", "k", "span") and ds.sizes["span"] == T.road_wheels - 1
    assert list(ds.wheel.values) == list(range(1, T.road_wheels + 1))
    np.testing.assert_array_equal(ds.wheel_sinkage.values, grid.wheel_sinkage)
    np.testing.assert_array_equal(ds.pitch_deg.values, grid.pitch_deg)
    assert ds.wheel_load.attrs["units"] == "kN" and ds.pitch_deg.attrs["units"] == "deg"
    assert ds.peak_pressure.attrs["units"] == "kN/m^2" and ds.peak_pressure.attrs["long_name"]
    # a value read through the labels is the cold solve's
    cold = tp.solve(T.replace(cg_offset=0.25), tp.Terrain(k=float(KS[7]), n=0.9), model="general")
    got = ds.wheel_load.sel(cg_offset=0.25, k=KS[7]).values
    np.testing.assert_allclose(got, cold.wheel_load, rtol=1e-11)
    assert float(ds.peak_pressure.sel(cg_offset=0.25, k=KS[7])) == pytest.approx(cold.peak_pressure, rel=1e-11)


def test_general_sweep_to_pandas_has_a_column_per_wheel(grid):
    df = grid.to_pandas()
    assert len(df) == grid.size
    wheels = [f"wheel_sinkage_{i}" for i in range(1, T.road_wheels + 1)]
    assert all(c in df.columns for c in wheels) and "wheel_sinkage" not in df.columns
    assert f"span_min_sinkage_{T.road_wheels - 1}" in df.columns
    np.testing.assert_array_equal(df[wheels].to_numpy(), grid.wheel_sinkage.reshape(-1, T.road_wheels))
    np.testing.assert_array_equal(df["cg_offset"].to_numpy(), grid.inputs["cg_offset"].ravel())
    np.testing.assert_array_equal(df["mmp"].to_numpy(), grid.mmp.ravel())


def test_general_sweep_honours_progress_chunks_and_outputs(grid):
    calls = []
    res = _grid(progress=lambda done, total: calls.append((done, total)), chunk_size=1)
    # chunks of one warm-start line (a general sweep's: 512 points): the 120 points in one call
    line = _core.BATCH_GENERAL_LINE
    assert calls == [(grid.size, grid.size)]
    np.testing.assert_array_equal(res.wheel_sinkage, grid.wheel_sinkage)
    ks = np.geomspace(400.0, 8000.0, 2 * line + 76)
    flat = tp.sweep(T, k=ks, n=0.9, cg_offset=0.1, model="general")
    # (a chunk of a periodic grid's line is rounded up to a whole general line)
    for size in (line, _core.BATCH_LINE):
        calls.clear()
        chunked = tp.sweep(
            T, k=ks, n=0.9, cg_offset=0.1, model="general", chunk_size=size, progress=lambda d, t: calls.append(d)
        )
        assert calls == [line, 2 * line, ks.size]
        np.testing.assert_array_equal(chunked.mmp, flat.mmp)  # lines do not depend on chunking
    some = _grid(outputs=("mmp", "wheel_load"))
    assert some.outputs == ("mmp", "wheel_load") and some.wheel_load.shape == grid.wheel_load.shape
    np.testing.assert_array_equal(some.wheel_load, grid.wheel_load)
    with pytest.raises(AttributeError, match="not kept"):
        _ = some.pitch_deg
    assert "wheel_load" in dir(some) and "mmp" in dir(grid)


def test_general_sweep_streams_to_zarr_and_resumes(tmp_path, grid):
    path = tmp_path / "g.zarr"
    kw = dict(k=KS[None, :], n=0.9, cg_offset=CGS[:, None], model="general", out=path, chunk_size=128)
    res = tp.sweep(T, **kw)
    assert isinstance(res, tp.StreamedSweep) and res.complete and res.model == "general"
    np.testing.assert_array_equal(res.wheel_sinkage, grid.wheel_sinkage)
    np.testing.assert_array_equal(res.mmp, grid.mmp)
    ds = res.to_xarray()
    assert ds.wheel_sinkage.dims == ("dim_0", "dim_1", "wheel")
    np.testing.assert_array_equal(ds.wheel_sinkage.values, grid.wheel_sinkage)
    # interrupted after the first chunk: the same call computes only the rest
    path2 = tmp_path / "h.zarr"
    kw2 = dict(kw, out=path2, k=np.geomspace(400.0, 8000.0, 2 * _core.BATCH_GENERAL_LINE + 76), cg_offset=0.1)
    full = tp.sweep(T, **kw2)

    class Stop(Exception):
        pass

    def stop_after_first(done, total):
        raise Stop

    with pytest.raises(Stop):
        tp.sweep(T, **dict(kw2, out=tmp_path / "i.zarr"), progress=stop_after_first)
    part = tp.StreamedSweep(tmp_path / "i.zarr")
    assert part.chunks_done == 1 and not part.complete
    seen = []
    again = tp.sweep(T, **dict(kw2, out=tmp_path / "i.zarr"), progress=lambda d, t: seen.append(d))
    assert again.complete and len(seen) == part.chunks - 1
    np.testing.assert_array_equal(again.wheel_load, full.wheel_load)
    # the same inputs with the other model are another sweep
    periodic = {key: v for key, v in kw2.items() if key not in ("cg_offset", "model")}
    with pytest.raises(ValueError, match="different sweep"):
        tp.sweep(T, **dict(periodic, out=tmp_path / "i.zarr"))


def test_general_sweep_on_dask_equals_the_local_sweep(grid):
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        res = tpd.sweep(T, KS[None, :], 0.9, client=client, chunk_points=128, cg_offset=CGS[:, None], model="general")
        assert res.model == "general"
        for name in ("mmp", "pitch_deg", "wheel_sinkage", "wheel_load", "span_min_sinkage"):
            np.testing.assert_array_equal(getattr(res, name), getattr(grid, name))
        np.testing.assert_array_equal(res.status, grid.status)
        lazy = tpd.sweep_lazy(T, KS[None, :], 0.9, cg_offset=CGS[:, None], model="general", as_dataset=True)
        assert lazy.wheel_sinkage.dims == ("cg_offset", "k", "wheel")
        np.testing.assert_array_equal(lazy.wheel_sinkage.values, grid.wheel_sinkage)
        np.testing.assert_array_equal(lazy.mmp.values, grid.mmp)


def test_a_design_leaving_the_model_is_an_outside_model_error_and_a_sweep_status():
    # soft ground, the CG far forward: the heavy end's wheels sink past their radius
    t = T.replace(cg_offset=1.2)
    terrain = tp.Terrain(k=100.0, n=1.0)
    with pytest.raises(tp.OutsideModelError) as info:
        tp.solve(t, terrain, model="general")
    e = info.value
    assert isinstance(e, tp.ConvergenceError) and e.reason == "hull_meets_terrain"
    assert isinstance(e.wheel, int) and 1 <= e.wheel <= t.road_wheels
    # the heavy (sprocket) end
    assert "deeper than its radius" in str(e) and e.wheel <= t.road_wheels // 2
    assert type(e).__module__ == "trackpressure" and type(e).__name__ == "OutsideModelError"
    assert e.iterations > 0 and e.reason in tp.errors.OUTSIDE_REASONS
    res = tp.sweep(t.replace(cg_offset=0.0), k=100.0, n=1.0, cg_offset=[0.0, 1.2, 5.0], model="general")
    assert res.status.tolist() == [tp.CONVERGED, tp.OUTSIDE_MODEL, tp.INVALID_INPUT]
    assert "deeper than its radius" in res.messages[(1,)]
    assert "outside the model" in repr(res)
    for name in ("mmp", "wheel_sinkage"):
        assert np.all(np.isnan(getattr(res, name)[1]))
    assert res.iterations[1] > 0


def test_exceptions_live_in_the_package():
    for exc in (tp.ConvergenceError, tp.OutsideModelError, tp.InvalidParameterError):
        assert exc.__module__ == "trackpressure", exc
    assert issubclass(tp.InvalidParameterError, ValueError)
    with pytest.raises(tp.InvalidParameterError) as info:
        tp.Terrain(k=-1.0, n=1.0)
    assert "trackpressure.InvalidParameterError" in repr(type(info.value))


def test_modules_are_not_shadowed_by_the_functions():
    import importlib

    for name in ("batching", "streaming", "labelled", "dask"):
        assert importlib.import_module(f"trackpressure.{name}").__name__ == f"trackpressure.{name}"
    assert callable(tp.sweep) and callable(tp.sensitivity) and callable(tp.traction)
    assert tp.sweep.__module__ == "trackpressure._sweep"


@pytest.mark.parametrize("model", ["periodic", "general"])
def test_both_results_share_one_protocol(model):
    t = T.replace(cg_offset=0.2) if model == "general" else T
    res = tp.solve(t, tp.Terrain(k=2000.0, n=0.9), model=model)
    assert isinstance(res, tp.model._ResultBase) and res.model == model
    names = res.outputs
    assert {"sinkage", "mmp", "residual", "iterations"} <= set(names)
    assert set(names) <= set(dir(res))  # real attributes: tab completion sees them
    assert type(res.iterations) is int and res.iterations > 0
    d = res.as_dict()
    assert list(d) == list(names)
    assert all(isinstance(v, (int, float, str, bool, list)) for v in d.values()), d
    import json

    json.dumps(d, allow_nan=True)  # plain values throughout
    assert res.converged and res.warnings == tuple(res.warnings)
    lo, hi = res.contact_extent
    prof = res.profile(50)
    assert prof.x[0] == pytest.approx(lo) and prof.x[-1] == pytest.approx(hi)
    np.testing.assert_allclose(res.sinkage_at(prof.x[::7]), prof.z[::7], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(res.pressure_at(prof.x[::7]), prof.p[::7], rtol=1e-9, atol=1e-9)
    with pytest.raises(AttributeError):
        _ = res.no_such_output
    with pytest.raises(ValueError, match="points_per_span"):
        res.profile(3)
    assert repr(res).startswith(f"<trackpressure.{type(res).__name__}")


def test_a_general_sweep_takes_the_exact_wrap_tension_on_every_path(tmp_path):
    ks = np.geomspace(500.0, 6000.0, 5)
    res = tp.sweep(T, k=ks, n=1.0, cg_offset=0.2, model="general", wrap_tension="exact")
    plain = tp.sweep(T, k=ks, n=1.0, cg_offset=0.2, model="general")
    for i in (0, 4):
        cold = tp.solve(
            T.replace(cg_offset=0.2), tp.Terrain(k=float(ks[i]), n=1.0), model="general", wrap_tension="exact"
        )
        assert res.mmp[i] == pytest.approx(cold.mmp, rel=1e-12)
        np.testing.assert_allclose(res.wheel_load[i], cold.wheel_load, rtol=1e-11)
    assert not np.allclose(res.mmp, plain.mmp, rtol=1e-6, atol=0)  # the choice matters
    streamed = tp.sweep(T, k=ks, n=1.0, cg_offset=0.2, model="general", wrap_tension="exact", out=tmp_path / "w.zarr")
    np.testing.assert_array_equal(streamed.mmp, res.mmp)
    with pytest.raises(ValueError, match="model='general'"):
        tp.sweep(T, k=ks, n=1.0, wrap_tension="exact")
    with pytest.raises(tp.InvalidParameterError, match="wrap_tension"):
        tp.sweep(T, k=ks, n=1.0, model="general", wrap_tension="loose")


def test_a_traction_result_prints_as_a_table():
    terrain = tp.terrain("sandy-loam").replace(K=0.025)
    tr = tp.traction(T, terrain, slip=np.array([0.1, 0.3]))
    text = repr(tr)
    assert text.startswith("<trackpressure.TractionResult") and "array(" not in text
    rows = text.splitlines()[3:5]
    assert [float(r.split()[0]) for r in rows] == [0.1, 0.3]
    assert float(rows[1].split()[3]) == pytest.approx(tr.drawbar_pull[1], abs=0.01)


def test_a_general_sweep_gives_the_sensitivities_of_its_points():
    t = T.replace(cg_offset=0.2)
    ks = np.array([800.0, 3000.0])
    res = tp.sweep(t, k=ks, n=1.0, model="general", sensitivities=True)
    assert set(res.sensitivities) == set(tp._sensitivity.GENERAL_SENS_OUTPUTS)
    for i, k in enumerate(ks):
        s = tp.sensitivity(t, tp.Terrain(k=float(k), n=1.0), model="general")
        for out in ("mmp", "pitch_deg", "idler_tension"):
            for p in ("k", "cg_offset", "weight", "wheel_stiffness[3]"):
                assert res.sensitivities[out][p][i] == pytest.approx(s.d(out, p), rel=1e-9, abs=1e-12), (out, p)
        want = s.e("mmp", "weight")
        assert res.elasticities["mmp"]["weight"][i] == pytest.approx(want, rel=1e-9)


def test_an_unstructured_general_sweep_solves_each_far_point_as_its_cold_solve(tmp_path):
    """Random designs, each far from the one before it (k a decade away, n, weight and the
    CG changed): every point equals its cold solve, at the cold solve's own cost (the line's
    warm start is not tried from a design that far), locally, streamed and on Dask."""
    rng = np.random.default_rng(5)
    t = tp.paper_vehicle("II")
    m = 10
    k = np.where(np.arange(m) % 2 == 0, 500.0, 5000.0) * rng.uniform(0.9, 1.1, m)
    n = rng.uniform(0.5, 1.3, m)
    weight = t.weight * rng.uniform(0.7, 1.3, m)
    cg = rng.uniform(-0.1, 0.1, m) * t.road_wheel_span
    sw = tp.sweep(t, k=k, n=n, weight=weight, cg_offset=cg, model="general", threads=1)
    assert np.all(sw.status == tp.CONVERGED)
    for i in range(m):
        cold = tp.solve(
            t.replace(weight=float(weight[i]), cg_offset=float(cg[i])), tp.Terrain(k=k[i], n=n[i]), model="general"
        )
        assert sw.mmp[i] == pytest.approx(cold.mmp, rel=1e-10)
        np.testing.assert_allclose(sw.wheel_sinkage[i], cold.wheel_sinkage, rtol=1e-10)
        assert sw.iterations[i] == cold.iterations
    streamed = tp.sweep(t, k=k, n=n, weight=weight, cg_offset=cg, model="general", out=tmp_path / "u.zarr")
    np.testing.assert_array_equal(streamed["mmp"], sw.mmp)
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        on_dask = tpd.sweep(t, k, n, client=client, weight=weight, cg_offset=cg, model="general")
        np.testing.assert_array_equal(on_dask.mmp, sw.mmp)


def test_a_run_to_the_sprocket_turning_down_is_an_outside_model_error():
    # the hull pitched ~16 deg: the track's run from road wheel 1 to the sprocket level
    t = tp.paper_vehicle("IV").replace(
        weight=199.39,
        track_width=0.4466,
        initial_tension=14.555,
        suspension_stiffness=191.15,
        wheel_stiffness=[21.091, 44.405, 35.642, 23.510, 31.727],
    )
    terrain = tp.Terrain(k=9152.6, n=1.72708)
    near = tp.solve(t.replace(cg_offset=0.855), terrain, model="general")
    assert 0.0 < near.sprocket_angle_deg < 0.5 and near.pitch_deg > 15.0
    with pytest.raises(tp.OutsideModelError) as info:
        tp.solve(t.replace(cg_offset=0.86), terrain, model="general")
    e = info.value
    assert e.reason == "end_run_turns_down" and e.wheel == 1 and e.reason in tp.errors.OUTSIDE_REASONS
    assert "run to the sprocket would turn downward" in str(e)
    res = tp.sweep(t, k=terrain.k, n=terrain.n, cg_offset=[0.855, 0.86], model="general")
    assert res.status.tolist() == [tp.CONVERGED, tp.OUTSIDE_MODEL]


def _refused_at_a_hitch(t, terrain, hitch_height, reason, wheel, stated):
    """The OutsideModelError of tp.traction at a hitch: its reason and wheel, and the two
    numbers the message states by the pattern `stated` (the value reached, the limit)."""
    import re

    with pytest.raises(tp.OutsideModelError) as info:
        tp.traction(t, terrain, np.linspace(0.0, 0.8, 9), model="general", hitch_height=hitch_height)
    e = info.value
    assert e.reason == reason and e.wheel == wheel and e.reason in tp.errors.OUTSIDE_REASONS
    value, limit = map(float, re.search(stated, str(e)).groups())
    return value, limit


def test_an_end_wheel_pushed_up_to_the_sprocket_is_an_outside_model_error():
    # a drawbar pull at a hitch pitches the hull with a moment the hard-ground spring forces
    # do not carry: road wheel 1's spring is compressed up to the height between its centre
    # and the sprocket's, past which the track would no longer run up to the sprocket
    t = tp.paper_vehicle("IV").replace(
        weight=142.18, track_width=0.3659, initial_tension=10.71, suspension_stiffness=209.83, cg_offset=0.5
    )
    terrain = tp.Terrain(k=6917.1, n=0.5702, c=1.0, phi_deg=30.0, K=0.025)
    compressed, limit = _refused_at_a_hitch(
        t, terrain, 0.8, "end_wheel_overcompressed", 1, r"compressed ([\d.]+) m, past the ([\d.]+) m"
    )
    d0 = t.idler_height + t.idler_radius - t.sprocket_radius
    assert compressed > limit and limit == pytest.approx(d0, abs=1e-4)


def test_a_hull_pitched_past_the_model_is_an_outside_model_error():
    # a high hitch's pull pitches the hull of a soft-sprung design with its CG far forward
    # past the largest slope the model evaluates, 0.5 (26.57 deg)
    import math

    t = tp.paper_vehicle("I").replace(
        weight=493.302,
        track_width=0.71061,
        initial_tension=54.011,
        suspension_stiffness=524.40,
        wheel_stiffness=[111.258, 113.838, 57.930, 116.456, 138.503, 109.109, 110.873],
        cg_offset=1.45,
    )
    terrain = tp.Terrain(k=505.653, n=0.571581, c=1.0, phi_deg=30.0, K=0.025)
    pitch, limit = _refused_at_a_hitch(
        t, terrain, 1.5, "hull_pitch_too_steep", None, r"pitch would be ([\d.]+)°, past the ([\d.]+)°"
    )
    assert pitch > limit and limit == pytest.approx(math.degrees(math.atan(0.5)), abs=0.01)
