"""Random designs over wide ranges (tests/fuzz.py): every result trackpressure returns must
satisfy the independent equations of reference.py. A fixed, seeded set runs here; the long
campaign (python tests/fuzz.py --designs 100000) is documented in the README."""

import math

import numpy as np
import pytest

import fuzz
import trackpressure as tp


@pytest.mark.parametrize("seed", [11, 12, 13, 14])
def test_every_returned_solve_is_a_solution(seed):
    camp = fuzz.campaign(300, seed)
    counts = camp["counts"]
    assert counts["wrong"] == 0, camp["examples"]["wrong"]
    assert counts["ok"] > 200
    assert camp["worst_ok"] <= fuzz.WRONG
    # the solver finds nearly every valid design (see the README for the long run)
    valid = counts["ok"] + counts["failed"] + counts["outside"]
    assert counts["failed"] + counts["outside"] <= 0.02 * valid, camp["examples"]["failed"]


def test_sweep_points_are_solutions_and_match_cold_solves():
    """Sweep points with status 0 are solutions by the independent equations too, and agree
    with a cold solve where that succeeds; a point the sweep marks 2 is not returned."""
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(12):
        f, k, n = fuzz.design(rng)
        try:
            track = tp.TrackSystem(**f)
        except ValueError:
            continue
        ks = k * np.geomspace(0.3, 3.0, 40)
        res = tp.sweep(track, k=ks, n=n)
        for i in np.flatnonzero(res.status == tp.CONVERGED)[::7]:
            r = tp.solve(track, tp.Terrain(k=float(ks[i]), n=n))
            assert res.sinkage[i] == pytest.approx(r.sinkage, rel=1e-9)
            assert fuzz.independent_residual(r) <= fuzz.WRONG
            checked += 1
        assert np.all(np.isnan(res.sinkage[res.status != tp.CONVERGED]))
    assert checked > 20


def test_reported_example_no_longer_returns_a_wrong_number():
    """Vehicle I at 3 kN with a 0.1 kN/m initial tension and no rollers: the upper run
    would hang ~1e20 m (a catenary of 1.2 kN/m at 0.065 kN over 5.3 m): refused, naming
    the parameter; at 0.2 kN/m likewise; at a tension that keeps it above the ground,
    solved and a solution."""
    base = tp.paper_vehicle("I").replace(weight=3, rollers=0, initial_tension=5.0)
    for t0 in (0.1, 0.2):
        with pytest.raises(ValueError, match="initial_tension = "):
            base.replace(initial_tension=t0)
    r = tp.solve(base, tp.Terrain(k=600, n=1))
    assert r.converged and r.residual < 1e-12
    assert fuzz.independent_residual(r) < 1e-9


def test_backward_track_is_refused():
    """A sprocket so low that the track would run backwards from the end road wheel to it
    (the other root of eq. 28) is outside the model: a ValueError naming the angle."""
    t = tp.paper_vehicle("I")
    with pytest.raises(ValueError, match="sprocket_angle_deg = .*rises"):
        t.replace(idler_height=0.16, idler_radius=0.1, sprocket_radius=0.3, sprocket_angle_deg=45)


def test_residual_is_recomputed_not_trusted():
    """The reported residual is the one of the returned state: equal to a fresh
    evaluation of the independent equations within their own accuracy."""
    r = tp.solve(tp.paper_vehicle("II"), tp.Terrain(k=8500.0, n=1.0))
    assert r.residual < 1e-12
    assert fuzz.independent_residual(r) < 1e-11
    assert math.isfinite(r.residual)
