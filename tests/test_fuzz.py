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


def test_a_vanishing_minimum_sinkage_is_checked_too():
    """Firm ground at n just below 1 (fuzz seed 22): the span's minimum sinkage z_m is
    ~1e-172 m, yet q^((1-n)/2) ~ 1e-3 still shapes the span. The reference evaluated
    z_m^(n+1) (1e-338: underflow) and could not judge the result; in logarithms it does,
    and the result is a solution (z_m is no rounding of 0: the state at z_m = 0 misses
    eq. 18 by 7e-4)."""
    f = {
        "weight": 1281.4403944676474,
        "track_width": 0.5838785411498773,
        "road_wheel_span": 9.104432319872727,
        "road_wheel_radius": 0.4977413851707099,
        "road_wheels": 6,
        "sprocket_angle_deg": 46.438178588078046,
        "idler_angle_deg": 69.80420138062625,
        "idler_height": 0.1886752866679853,
        "sprocket_radius": 0.3208844216482943,
        "idler_radius": 0.2448725113808357,
        "suspension_stiffness": 2758.008701689834,
        "tensioner_stiffness": math.inf,
        "track_weight": 1.471929126493611,
        "rollers": 2,
        "initial_tension": 8.421950438670022,
    }
    r = tp.solve(tp.TrackSystem(**f), tp.Terrain(k=34016.20563728936, n=0.9638242209124428))
    assert 0 < r.min_sinkage < 1e-150
    assert fuzz.independent_residual(r) <= fuzz.WRONG
    p = fuzz.ref.params_from_track(r.track)
    at_zero, _ = fuzz.ref.relative_residuals(p, r.k, r.n, r.sinkage, math.radians(r.junction_angle_deg), 0.0, x0=0.0)
    assert np.max(np.abs(at_zero)) > 1e-5


def test_a_state_at_a_track_angle_of_zero_is_not_returned():
    """A soft, light design at 4.3 times its initial tension (fuzz seed 23): the geometry
    has no admissible state above T0s ~ 34.358 kN/m, where the sprocket angle reaches 0.
    One solver path once converged at that limit with alpha = 9e-16 rad (alpha0 + dalpha
    at the rounding of alpha0), a state the independent equations cannot evaluate. Angles
    within 1e-6 rad of 0 or 90 degrees are outside the model: the design is refused with
    the geometry's diagnosis, or solved at a state the reference confirms."""
    f = {
        "weight": 239.3730067482333,
        "track_width": 0.5836351925384802,
        "road_wheel_span": 7.448178923924619,
        "road_wheel_radius": 0.3538577431294488,
        "road_wheels": 9,
        "sprocket_angle_deg": 37.05194239273697,
        "idler_angle_deg": 72.87744281015244,
        "idler_height": 0.28921693217638467,
        "sprocket_radius": 0.4343144666195674,
        "idler_radius": 0.25316121064748315,
        "suspension_stiffness": 425.02737125212366,
        "tensioner_stiffness": 6340.792933164808,
        "track_weight": 1.2041019645998776,
        "rollers": 5,
        "initial_tension": 8.059349465045308,
    }
    terrain = tp.Terrain(k=92.55936513647862, n=0.41440189513107917)
    try:
        r = tp.solve(tp.TrackSystem(**f), terrain)
    except tp.ConvergenceError as e:
        assert "no admissible state above a span tension of 34.35" in str(e)
    else:
        assert r.as_dict()["sprocket_angle_deg"] > math.degrees(1e-6)
        assert fuzz.independent_residual(r) <= fuzz.WRONG
    res = tp.sweep(tp.TrackSystem(**f), k=[terrain.k], n=[terrain.n])
    assert res.status[0] != tp.CONVERGED or res.sprocket_angle_deg[0] > math.degrees(1e-6)
