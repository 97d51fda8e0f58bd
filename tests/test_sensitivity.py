"""Sensitivities (implicit differentiation) against finite differences of solves."""

import math
import subprocess
import sys

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import trackpressure as tp  # noqa: E402
from trackpressure.plot import plot_tornado  # noqa: E402

CASES = [("III", 2000.0, 1.0), ("IV", 20000.0, 0.6), ("V", 1500.0, 1.4)]


def _set(track, terrain, name, value):
    if name == "k":
        return track, tp.Terrain(k=value, n=terrain.n)
    if name == "n":
        return track, tp.Terrain(k=terrain.k, n=value)
    return track.replace(**{name: value}), terrain


@pytest.mark.parametrize("name,k,n", CASES)
def test_every_derivative_matches_finite_differences_of_full_solves(name, k, n):
    track, terrain = tp.paper_vehicle(name), tp.Terrain(k=k, n=n)
    s = tp.sensitivity(track, terrain)
    assert "k" in s.parameters and "n" in s.parameters and "weight" in s.parameters
    for j, p in enumerate(s.parameters):
        v = s.param_values[j]
        h = 1e-4 * max(abs(v), 1e-2)
        rp = tp.solve(*_set(track, terrain, p, v + h))
        rm = tp.solve(*_set(track, terrain, p, v - h))
        for i, o in enumerate(s.outputs):
            fd = (getattr(rp, o) - getattr(rm, o)) / (2 * h)
            y = s.values[i]
            if y == 0:
                assert s.derivative[i, j] == 0 and abs(fd) < 1e-9
                continue
            ea, ef = s.derivative[i, j] * v / y, fd * v / y
            assert abs(ea - ef) <= 1e-5 * abs(ef) + 1e-7, (o, p, ea, ef)


def test_elasticities_are_dimensionless():
    """Forces in N instead of kN (weight, stiffnesses, tensions, track weight, k): the
    elasticities of every output stay the same."""
    t = tp.paper_vehicle("I")
    f = 1000.0
    scaled = t.replace(
        weight=t.weight * f,
        suspension_stiffness=t.suspension_stiffness * f,
        tensioner_stiffness=t.tensioner_stiffness * f,
        initial_tension=t.initial_tension * f,
        track_weight=t.track_weight * f,
    )
    a = tp.sensitivity(t, tp.Terrain(k=2000.0, n=0.9))
    b = tp.sensitivity(scaled, tp.Terrain(k=2000.0 * f, n=0.9))
    assert a.parameters == b.parameters
    assert np.allclose(a.elasticity, b.elasticity, rtol=1e-6, atol=1e-9, equal_nan=True)
    assert b.d("mmp", "weight") == pytest.approx(a.d("mmp", "weight"), rel=1e-6)  # kN/m² per kN, N/m² per N


@pytest.mark.parametrize("name", tp.PAPER_VEHICLES)
def test_signs_for_the_paper_vehicles(name):
    track = tp.paper_vehicle(name)
    s = tp.sensitivity(track, tp.Terrain(k=2000.0, n=1.0))
    assert s.d("mmp", "weight") > 0
    step = s.steps["road_wheels"]
    if step is None:  # one more wheel would overlap its neighbours on this span
        l_next = track.road_wheel_span / (2 * track.road_wheels)
        assert l_next <= track.road_wheel_radius
    else:
        assert step["mmp"] < 0
    # one fewer road wheel is a valid design for all five, and raises the MMP
    assert s.steps_down["road_wheels"]["mmp"] > 0
    label, e, d = next(r for r in s.ranking("mmp") if r[0].startswith("road_wheels"))
    assert d < 0 and e < 0 and label.endswith("(+1)" if step is not None else "(-1)")


def test_parameters_that_do_not_enter():
    s = tp.sensitivity(tp.paper_vehicle("II"), tp.Terrain(k=2000.0, n=1.0))  # fixed tensioning wheel
    assert "tensioner_stiffness" not in s.parameters
    assert np.all(s.derivative[s.outputs.index("tensioner_compression")] == 0)
    rigid = tp.paper_vehicle("I").replace(suspension_stiffness=math.inf)
    s = tp.sensitivity(rigid, tp.Terrain(k=2000.0, n=1.0))
    assert "suspension_stiffness" not in s.parameters
    with pytest.raises(ValueError, match="does not enter"):
        s.d("mmp", "suspension_stiffness")
    spans = tp.paper_vehicle("V").replace(upper_spans=(3.1,))
    s = tp.sensitivity(spans, tp.Terrain(k=2000.0, n=1.0))
    assert "upper_spans[0]" in s.parameters


def test_sweep_sensitivities_match_single():
    track = tp.paper_vehicle("IV")
    ks = np.array([800.0, 3000.0])
    r = tp.sweep(track, k=ks, n=1.1, sensitivities=True, initial_tension=[[10.0], [20.0]])
    single = tp.sensitivity(track.replace(initial_tension=20.0), tp.Terrain(k=3000.0, n=1.1))
    for p in ("weight", "k", "initial_tension", "road_wheel_radius"):
        assert r.sensitivities["mmp"][p][1, 1] == pytest.approx(single.d("mmp", p), rel=1e-6)
        assert r.elasticities["sinkage"][p][1, 1] == pytest.approx(single.e("sinkage", p), rel=1e-6)
    assert r.sensitivities["mmp"]["weight"].shape == (2, 2)
    plain = tp.sweep(track, k=ks, n=1.1)
    assert plain.sensitivities is None


def test_tornado_chart_and_ranking():
    s = tp.sensitivity(tp.paper_vehicle("I"), tp.Terrain(k=2000.0, n=1.0))
    ranking = s.ranking("mmp")
    el = [abs(e) for _, e, _ in ranking if math.isfinite(e)]
    assert el == sorted(el, reverse=True)
    ax = plot_tornado(s, "mmp", top=6)
    assert len(ax.patches) == 6
    labels = [t.get_text() for t in ax.get_yticklabels()]
    assert labels[-1] == ranking[0][0]
    assert "elasticity" in ax.get_xlabel()
    plt.close(ax.figure)
    assert "weight" in s.table("mmp")


def test_cli_sensitivity(tmp_path):
    out = tmp_path / "t.png"
    p = subprocess.run(
        [sys.executable, "-m", "trackpressure", "sensitivity", "III", "--terrain", "k=2000,n=1", "--plot", str(out)],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    assert "elasticity" in p.stdout and out.exists()
    p = subprocess.run(
        [sys.executable, "-m", "trackpressure", "sensitivity", "III", "--terrain", "k=2000,n=1", "--output", "x"],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 2 and "output 'x' is invalid" in p.stderr


def test_sweep_over_vehicles_with_different_parameters():
    """II has no tensioner_stiffness parameter (its idler is fixed): its derivatives must
    still be there for every parameter it has, whatever the order of the list."""
    one, two = tp.paper_vehicle("I"), tp.paper_vehicle("II")
    for order in ([one, two], [two, one]):
        r = tp.sweep(order, k=[2000.0, 3000.0], n=1.0, sensitivities=True)
        assert np.all(r.status == tp.CONVERGED)
        for i, t in enumerate(order):
            for j, k in enumerate((2000.0, 3000.0)):
                s = tp.sensitivity(t, tp.Terrain(k=k, n=1.0))
                for p in ("weight", "track_width", "initial_tension", "k"):
                    assert r.sensitivities["mmp"][p][i, j] == pytest.approx(s.d("mmp", p), rel=1e-9)
                fixed = math.isinf(t.tensioner_stiffness)
                assert np.isnan(r.sensitivities["mmp"]["tensioner_stiffness"][i, j]) == fixed
