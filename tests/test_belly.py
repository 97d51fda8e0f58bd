"""The hull's belly on the terrain (general model): where the hull sinks past its
ground_clearance the belly is pressed in, carries part of the weight and drags — checked
from the public outputs against an independent integration of the belly's pressure."""

from __future__ import annotations

import math

import numpy as np
import pytest

import trackpressure as tp

SOFT = tp.Terrain(k=300.0, n=1.0)
WIDTH = 2.0


def heavy_front(clearance: float | None) -> tp.GeneralResult:
    t = tp.paper_vehicle("I").replace(cg_offset=1.0)
    if clearance is not None:
        t = t.replace(ground_clearance=clearance, belly_width=WIDTH)
    return tp.solve(t, SOFT, model="general")


def belly_pressure(res: tp.GeneralResult, x: np.ndarray) -> np.ndarray:
    """k z_b^n from the hull's heave and pitch: the hull sinks heave + tan(pitch)(L/2 − x)."""
    t = res.track
    hull = res.heave + math.tan(math.radians(res.pitch_deg)) * (t.road_wheel_span / 2 - x)
    z = hull - t.ground_clearance
    return np.where(z > 0, res.k * np.abs(z) ** res.n, 0.0)


@pytest.mark.parametrize("clearance", [0.5, 0.3, 0.2])
def test_the_belly_carries_its_share_and_the_balance_holds(clearance: float) -> None:
    res = heavy_front(clearance)
    t = res.track
    assert res.residual < 1e-12 and res.belly_load > 0 and res.belly_contact_length > 0
    xb = np.linspace(0.0, t.road_wheel_span, 200001)
    pb = belly_pressure(res, xb)
    assert res.belly_load == pytest.approx(WIDTH * np.trapezoid(pb, xb), rel=1e-6)
    assert res.belly_max_pressure == pytest.approx(pb.max(), rel=1e-9)
    assert res.belly_contact_length == pytest.approx(float(np.ptp(xb[pb > 0])), abs=1e-4)
    pr = res.profile(points_per_span=3000)
    tracks = 2 * t.track_width * np.trapezoid(pr.p, pr.x)
    assert (tracks + res.belly_load) / t.weight == pytest.approx(1.0, abs=1e-6)
    x_g = t.road_wheel_span / 2 - t.cg_offset
    moment = 2 * t.track_width * np.trapezoid(pr.p * (pr.x - x_g), pr.x) + WIDTH * np.trapezoid(pb * (xb - x_g), xb)
    assert abs(moment) < 1e-6 * t.weight * t.road_wheel_span
    assert "belly load" in res.summary()


def test_the_belly_load_vanishes_continuously_as_the_clearance_grows() -> None:
    free = heavy_front(None)
    t = free.track
    # the hull's deepest point without a belly: the clearance at which the belly just touches
    deepest = free.heave + math.tan(math.radians(free.pitch_deg)) * t.road_wheel_span / 2
    loads = [heavy_front(deepest - d).belly_load for d in (0.04, 0.02, 0.01, 0.005, 0.0025)]
    assert all(a > b > 0 for a, b in zip(loads, loads[1:]))
    # for n = 1 the load of a wedge pressed in by d goes like d²: halving d quarters it
    assert loads[-1] / loads[-2] == pytest.approx(0.25, rel=0.05)
    clear = heavy_front(deepest + 0.01)
    assert clear.belly_load == 0.0 and clear.belly_contact_length == 0.0
    for name in ("mmp", "pitch_deg", "heave"):
        assert getattr(clear, name) == pytest.approx(getattr(free, name), rel=1e-12, abs=1e-15)
    np.testing.assert_allclose(clear.wheel_load, free.wheel_load, rtol=1e-12)
    assert math.isnan(free.belly_load) and math.isnan(free.belly_max_pressure)


def test_the_periodic_model_refuses_a_belly_on_the_terrain() -> None:
    t = tp.paper_vehicle("I").replace(ground_clearance=0.2, belly_width=WIDTH)
    with pytest.raises(tp.OutsideModelError) as info:
        tp.solve(t, SOFT)
    assert info.value.reason == "belly_on_terrain" and "model='general'" in str(info.value)
    clear = t.replace(ground_clearance=0.9)
    assert tp.solve(clear, SOFT).mmp == tp.solve(tp.paper_vehicle("I"), SOFT).mmp
    res = tp.sweep(t, k=[300.0, 3000.0], n=1.0)
    assert res.status.tolist() == [tp.OUTSIDE_MODEL, tp.CONVERGED]


def test_a_belly_needs_both_its_height_and_its_width() -> None:
    t = tp.paper_vehicle("I")
    with pytest.raises(tp.InvalidParameterError) as info:
        tp.solve(t.replace(belly_width=2.0, cg_offset=0.1), SOFT, model="general")
    assert info.value.name == "ground_clearance"
    with pytest.raises(tp.InvalidParameterError) as info:
        tp.solve(t.replace(ground_clearance=0.4, cg_offset=0.1), SOFT, model="general")
    assert info.value.name == "belly_width"
    with pytest.raises(tp.InvalidParameterError, match="ground_clearance"):
        t.replace(ground_clearance=-0.1)


def test_belly_drag_is_subtracted_from_the_drawbar_pull() -> None:
    terrain = tp.Terrain.bekker(k_c=5.27, k_phi=1515.04 / 5, n=1.0, c=1.72, phi_deg=29.0, K=0.025)
    t = tp.paper_vehicle("I").replace(cg_offset=1.0)
    slips = np.array([0.1, 0.3])
    free = tp.traction(t, terrain, slips, model="general")
    belly = tp.traction(t.replace(ground_clearance=0.3, belly_width=WIDTH), terrain, slips, model="general")
    res = belly.pressure
    assert res.belly_load > 0
    c, tan_phi, _ = terrain.shear()
    drag = WIDTH * c * res.belly_contact_length + tan_phi * res.belly_load
    assert belly.belly_drag == pytest.approx(drag, rel=1e-12) and free.belly_drag == 0.0
    np.testing.assert_allclose(belly.drawbar_pull, belly.thrust - belly.compaction_resistance - drag, rtol=1e-12)


def test_a_general_sweep_over_the_clearance_equals_cold_solves() -> None:
    t = tp.paper_vehicle("I").replace(cg_offset=1.0, ground_clearance=0.5, belly_width=WIDTH)
    clearances = np.linspace(0.2, 0.8, 13)
    sw = tp.sweep(t, k=300.0, n=1.0, ground_clearance=clearances, model="general")
    assert np.all(sw.status == tp.CONVERGED)
    for i in (0, 6, 12):
        cold = tp.solve(t.replace(ground_clearance=float(clearances[i])), SOFT, model="general")
        assert sw.belly_load[i] == pytest.approx(cold.belly_load, rel=1e-10, abs=1e-12)
        assert sw.mmp[i] == pytest.approx(cold.mmp, rel=1e-10)
    assert sw.belly_load[0] > sw.belly_load[6] > 0 and sw.belly_load[12] == 0.0


def test_a_belly_sweep_is_the_same_streamed_and_on_dask(tmp_path) -> None:
    import trackpressure.dask as tpd

    t = tp.paper_vehicle("I").replace(cg_offset=1.0, ground_clearance=0.5, belly_width=WIDTH)
    clearances = np.linspace(0.2, 0.8, 7)
    local = tp.sweep(t, k=300.0, n=1.0, ground_clearance=clearances, model="general")
    streamed = tp.sweep(t, k=300.0, n=1.0, ground_clearance=clearances, model="general", out=tmp_path / "b.zarr")
    for name in ("belly_load", "belly_contact_length", "mmp"):
        np.testing.assert_array_equal(streamed[name], getattr(local, name))
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        on_dask = tpd.sweep(t, 300.0, 1.0, client=client, ground_clearance=clearances, model="general")
        for name in ("belly_load", "belly_max_pressure", "mmp"):
            np.testing.assert_array_equal(getattr(on_dask, name), getattr(local, name))
