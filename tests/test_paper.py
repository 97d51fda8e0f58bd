"""The paper's numbers (docs/model.md §8) through the Python API."""

import itertools
import math

import pytest

import trackpressure as tp

TABLE2 = {
    "I": (89.3, 238.1, 195.2),
    "II": (78.8, 259.5, 249.8),
    "III": (99.4, 278.9, 269.7),
    "IV": (55.3, 164.3, 134.2),
    "V": (39.4, 119.1, 89.7),
}


@pytest.mark.parametrize("name", list(TABLE2))
@pytest.mark.parametrize("geometry,tol", [("exact", 0.005), ("linearized", 0.01)])
def test_table2_mmp(name, geometry, tol):
    track = tp.paper_vehicle(name)
    for k, want in zip((350.0, 8500.0), TABLE2[name][:2]):
        res = tp.solve(track, tp.Terrain(k=k, n=1.0), geometry=geometry)
        assert abs(res.mmp / want - 1) < tol, (name, k, res.mmp, want)


@pytest.mark.parametrize("name", list(TABLE2))
def test_table2_rowland(name):
    track = tp.paper_vehicle(name)
    assert abs(tp.rowland_mmp(track) - TABLE2[name][2]) <= 0.1
    # the formula itself, eq. 69
    w, nw, b, r, tp_ = (
        track.weight,
        track.road_wheels,
        track.track_width,
        track.road_wheel_radius,
        track.track_pitch,
    )
    assert tp.rowland_mmp(track) == pytest.approx(1.26 * w / (2 * nw * b * math.sqrt(tp_ * 2 * r)), rel=1e-14)


def test_quoted_numbers():
    def s(name, k):
        return tp.solve(tp.paper_vehicle(name), tp.Terrain(k=k, n=1.0))

    r = s("I", 350)
    assert round(r.mmp / r.mgp, 2) == 1.17
    r = s("II", 8500)
    assert r.mmp / r.mgp == pytest.approx(3.7, abs=0.05)
    r3 = s("III", 350)
    assert (r3.ngp - r3.mgp) / r3.mgp * 100 == pytest.approx(28.9, abs=0.1)
    assert s("II", 8500).mmp / s("II", 350).mmp == pytest.approx(3.3, abs=0.05)


@pytest.mark.parametrize("name", tp.PAPER_VEHICLES)
def test_slope_below_11_deg_and_mmp_rises_with_k(name):
    track = tp.paper_vehicle(name)
    ks = [350 * (8500 / 350) ** (i / 15) for i in range(16)]
    res = [tp.solve(track, tp.Terrain(k=k, n=1.0)) for k in ks]
    assert all(r.average_slope_deg < 11 for r in res)
    # the average slope as docs/model.md §8 defines it
    l = track.road_wheel_span / (2 * (track.road_wheels - 1))
    for r in res:
        assert r.average_slope_deg == pytest.approx(math.degrees(math.atan((r.sinkage - r.min_sinkage) / l)))
    mmps = [r.mmp for r in res]
    assert all(b > a for a, b in itertools.pairwise(mmps))


def test_pressure_definitions():
    track = tp.paper_vehicle("III")
    r = tp.solve(track, tp.Terrain(k=2000.0, n=0.8))
    assert r.mmp == pytest.approx(2000.0 * r.sinkage**0.8, rel=1e-14)
    assert r.ngp == pytest.approx(track.weight / (2 * track.track_width * track.road_wheel_span), rel=1e-14)
    phis = math.acos(1 - r.sinkage / track.road_wheel_radius)
    assert r.outer_contact_angle_deg == pytest.approx(math.degrees(phis), rel=1e-12)
    area = 2 * track.track_width * (track.road_wheel_span + 2 * track.road_wheel_radius * math.sin(phis))
    assert r.mgp == pytest.approx(track.weight / area, rel=1e-12)
