"""Traction from the predicted pressure: the thrust routine against Wong's closed form and
an independent quadrature, its limits, the compaction resistance against the energy
integral, the hitch's moment balance from the profile, and the errors."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from scipy.integrate import quad

import trackpressure as tp
from trackpressure import _core

SANDY = tp.terrain("sandy-loam").replace(K=0.025)


def test_uniform_pressure_gives_wongs_closed_form():
    b, length, load, c, phi, k_shear = 0.6, 4.2, 120.0, 1.72, 29.0, 0.025
    x = np.linspace(0.0, length, 5001)
    p = np.full_like(x, load / (b * length))
    tan_phi = math.tan(math.radians(phi))
    slips = np.array([1e-8, 1e-3, 0.05, 0.3, 1.0])
    got = b * _core.thrust_per_width(x, p, c, tan_phi, k_shear, slips, True)
    for i, g in zip(slips, got):
        with mpmath.workdps(40):
            u = mpmath.mpf(float(i)) * length / k_shear
            want = float((b * length * c + load * tan_phi) * (1 - (1 - mpmath.exp(-u)) / u))
        assert g == pytest.approx(want, rel=1e-10)
        assert _core.uniform_thrust(b, length, load, c, tan_phi, k_shear, float(i)) == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize("model,front", [("periodic", "idler"), ("general", "idler"), ("general", "sprocket")])
def test_thrust_over_the_profile_against_scipy(model, front):
    t = tp.paper_vehicle("III")
    if model == "general":
        t = t.replace(cg_offset=0.2)
    terrain = tp.terrain("clayey-soil").replace(K=0.02)
    slips = np.array([0.02, 0.1, 0.4])
    tr = tp.traction(t, terrain, slips, model=model, front=front)
    res = tr.pressure
    c, tan_phi, k_shear = terrain.shear()
    lo, hi = res.contact_extent if model == "periodic" else (res.contact_start, res.contact_end)
    x_front = hi if front == "idler" else lo
    prof = res.profile(2000)  # the profile the thrust was integrated over
    for i, f in zip(slips, tr.thrust):

        def tau(x, i=i, p_of=lambda x: float(np.interp(x, prof.x, prof.p))):
            return (c + p_of(x) * tan_phi) * (1 - math.exp(-i * abs(x_front - x) / k_shear))

        def tau_exact(x, i=i):
            p = float(res.pressure_at(x))
            return (c + p * tan_phi) * (1 - math.exp(-i * abs(x_front - x) / k_shear))

        # over the profile's own points (SciPy's adaptive rule on the sampled pressure, a
        # few dozen profile intervals at a time)
        xs = prof.x
        want = 0.0
        for j in range(0, len(xs) - 1, 40):
            seg = xs[j : j + 41]
            want += quad(tau, seg[0], seg[-1], points=seg[1:-1], limit=200, epsrel=1e-12, epsabs=0)[0]
        want *= 2 * t.track_width
        assert f == pytest.approx(want, rel=1e-8)
        # and over the solved curve itself: the sampling's own error
        brk = list(np.linspace(lo, hi, 80))
        exact = 2 * t.track_width * quad(tau_exact, lo, hi, points=brk[1:-1], limit=500, epsrel=1e-10)[0]
        assert f == pytest.approx(exact, rel=2e-5)
    # the resistance is the same at every slip; DP and the efficiency follow
    np.testing.assert_allclose(tr.drawbar_pull, tr.thrust - tr.compaction_resistance, rtol=1e-15)
    np.testing.assert_allclose(tr.tractive_efficiency, tr.drawbar_pull * (1 - slips) / tr.thrust, rtol=1e-15)
    np.testing.assert_allclose(tr.drawbar_pull_coefficient, tr.drawbar_pull / t.weight, rtol=1e-15)


def test_limits_of_the_thrust():
    t = tp.paper_vehicle("I")
    tr0 = tp.traction(t, SANDY, [0.0, 1e-10])
    c, tan_phi, k_shear = SANDY.shear()
    full = 2 * t.track_width * tr0.contact_length * c + t.weight * tan_phi
    # i -> 0: thrust -> 0, linearly: F ~ (A c + W tan phi) i l / (2K) to first order
    assert tr0.thrust[0] == 0.0 and math.isnan(tr0.tractive_efficiency[0])
    assert 0 < tr0.thrust[1] < 1e-10 * full * tr0.contact_length / k_shear
    # i l / K -> infinity: the full shear strength A c + W tan(phi) of both tracks
    stiff = SANDY.replace(K=1e-7)
    tr = tp.traction(t, stiff, 1.0)
    c, tan_phi, _ = stiff.shear()
    full = 2 * t.track_width * tr.contact_length * c + t.weight * tan_phi
    assert tr.thrust[()] == pytest.approx(full, rel=1e-5)


@pytest.mark.parametrize("model", ["periodic", "general"])
def test_compaction_resistance_is_the_energy_integral(model):
    t = tp.paper_vehicle("II")
    if model == "general":
        t = t.replace(cg_offset=-0.3)
    tr = tp.traction(t, SANDY, 0.2, model=model)
    res = tr.pressure
    k, n, b = res.k, res.n, t.track_width
    assert tr.compaction_resistance == pytest.approx(2 * b * k * res.sinkage ** (n + 1) / (n + 1), rel=1e-14)
    # b ∫ p dz along the front of the contact, where the soil under the track is pressed
    # deeper than before (the running maximum): from the profile, integrated independently
    prof = res.profile(20000)
    z = prof.z[::-1]  # from the front (the idler end, largest x) rearward
    deepest = np.maximum.accumulate(z)
    new = np.diff(deepest) > 0
    zz = deepest[1:][new]
    z0 = deepest[:-1][new]
    work = np.sum(k * 0.5 * (zz**n + z0**n) * (zz - z0))
    assert 2 * b * work == pytest.approx(tr.compaction_resistance, rel=1e-5)


def test_a_hitch_moves_the_load_to_the_rear_by_the_moment_balance():
    t = tp.paper_vehicle("I")
    slips = np.array([0.05, 0.1, 0.2, 0.4, 0.6])
    h = 0.8
    tr = tp.traction(t, SANDY, slips, model="general", hitch_height=h)
    plain = tp.traction(t, SANDY, slips, model="general")
    b = t.track_width
    x_g = t.road_wheel_span / 2 - t.cg_offset
    for dp, res in zip(tr.drawbar_pull, tr.pressures):
        prof = res.profile(3000)
        moment = 2 * b * np.trapezoid(prof.p * (prof.x - x_g), prof.x)
        # the idler leads: the rear is toward the sprocket end, x = 0
        assert moment == pytest.approx(-dp * (h + res.sinkage), rel=1e-5, abs=1e-6 * t.weight * t.road_wheel_span)
        assert res.pitch_deg > 0 or dp < 0  # the sprocket end (the rear) down
    assert np.all(np.diff(tr.drawbar_pull) > 0)
    assert np.diff(tr.drawbar_pull)[-1] < 0.2 * np.diff(tr.drawbar_pull)[0]  # saturating
    # without a pull (pitching moment 0) the solve is the plain one, bit for bit
    res0 = tp.GeneralResult(t, SANDY, SANDY.k_for(b), _core.solve_general(t._checked(), SANDY.k_for(b), SANDY.n, 0.0))
    np.testing.assert_array_equal(res0.wheel_sinkage, plain.pressure.wheel_sinkage)


@pytest.mark.parametrize("h", [2.0, 3.0])
def test_a_high_hitch_lifts_the_front_and_the_pull_still_balances_the_moment(h):
    # the pull's moment lifts the front wheels (the idler end) off the ground; the moment
    # iteration crosses those lift-offs, each solve from the last
    t = tp.paper_vehicle("I")
    slips = np.array([0.05, 0.2, 0.4, 0.6])
    tr = tp.traction(t, SANDY, slips, model="general", hitch_height=h)
    x_g = t.road_wheel_span / 2 - t.cg_offset
    for dp, res in zip(tr.drawbar_pull, tr.pressures):
        prof = res.profile(3000)
        moment = 2 * t.track_width * np.trapezoid(prof.p * (prof.x - x_g), prof.x)
        assert moment == pytest.approx(-dp * (h + res.sinkage), rel=1e-5, abs=1e-6 * t.weight * t.road_wheel_span)
        assert res.residual <= 1e-10
    assert tr.pressures[-1].wheels_in_the_air[-1] == t.road_wheels  # the front wheel up
    assert np.all(np.diff(tr.drawbar_pull) > 0)


def test_non_uniform_pressure_costs_pull():
    """On the paper's vehicles the predicted pressure peaks under the wheels: the sinkage,
    hence the compaction resistance, is larger than a uniform pressure's."""
    for name in tp.PAPER_VEHICLES:
        tr = tp.traction(tp.paper_vehicle(name), SANDY, 0.2)
        assert tr.compaction_resistance > tr.uniform_compaction_resistance
        assert tr.drawbar_pull < tr.uniform_drawbar_pull


def test_traction_errors():
    t = tp.paper_vehicle("I")
    for bad in (-0.1, 1.1, math.nan, [0.1, 2.0]):
        with pytest.raises(tp.InvalidParameterError) as e:
            tp.traction(t, SANDY, bad)
        assert e.value.name == "slip"
    with pytest.raises(ValueError, match="K is missing"):
        tp.traction(t, tp.terrain("sandy-loam"), 0.2)
    with pytest.raises(ValueError, match="c, phi_deg, K are missing"):
        tp.traction(t, tp.Terrain(k=2000.0, n=1.0), 0.2)
    for field, value in [("K", -0.01), ("K", 0.0), ("c", -1.0), ("phi_deg", 0.0), ("phi_deg", 90.0)]:
        with pytest.raises(tp.InvalidParameterError) as e:
            SANDY.replace(**{field: value})
        assert e.value.name == field
    with pytest.raises(ValueError, match="model='general'"):
        tp.traction(t, SANDY, 0.2, hitch_height=0.5)
    with pytest.raises(tp.InvalidParameterError):
        tp.traction(t, SANDY, 0.2, model="general", hitch_height=-1.0)
    with pytest.raises(tp.InvalidParameterError):
        tp.traction(t, SANDY, 0.2, front="left")


def test_library_terrains_carry_c_and_phi_and_no_invented_k():
    for name, entry in tp.TERRAINS.items():
        terr = tp.terrain(name)
        assert terr.c == entry.cohesion and terr.phi_deg == entry.friction_angle_deg
        assert terr.K is None and entry.shear_modulus is None


def test_traction_command(tmp_path):
    import subprocess
    import sys

    png = tmp_path / "dp.png"
    cmd = [sys.executable, "-m", "trackpressure", "traction", "I", "--terrain", "sandy-loam", "--K", "0.025"]
    proc = subprocess.run(cmd + ["--slip", "0:0.6:4", "--json", "--plot", str(png)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    import json

    pts = json.loads(proc.stdout)["points"]
    api = tp.traction(tp.paper_vehicle("I"), SANDY, np.linspace(0, 0.6, 4))
    assert [p["drawbar_pull"] for p in pts] == pytest.approx(api.drawbar_pull.tolist(), rel=1e-14)
    assert pts[0]["tractive_efficiency"] is None and png.stat().st_size > 10_000
    proc = subprocess.run(cmd[:-2] + ["--slip", "0.1"], capture_output=True, text=True)
    assert proc.returncode == 2 and "K is missing" in proc.stderr and "Traceback" not in proc.stderr
    proc = subprocess.run(cmd + ["--slip", "0.1,1.5"], capture_output=True, text=True)
    assert proc.returncode == 2 and "slip" in proc.stderr


def test_traction_sweep_against_quadrature_and_single_tractions():
    t = tp.paper_vehicle("II")
    terrains = [SANDY, tp.terrain("clayey-soil").replace(K=0.01)]
    slips = np.array([0.0, 0.05, 0.3])
    w = np.array([300.0, 370.0, -1.0, 420.0])
    res = tp.traction_sweep(t, terrains, slips, weight=w)
    assert res.shape == (2, 4) and res.thrust.shape == (2, 4, 3)
    assert res.status[:, 2].tolist() == [1, 1] and "weight" in res.messages[(0, 2)]
    assert np.all(res.thrust[..., 0][res.status == 0] == 0.0)
    for ei, terr in enumerate(terrains):
        for j in (0, 3):
            tj = t.replace(weight=float(w[j]))
            one = tp.traction(tj, terr, slips, points_per_span=8000)
            # the core integrates the solved curve itself; the profile-based single
            # traction carries its sampling error (~1e-5 at most)
            np.testing.assert_allclose(res.thrust[ei, j, 1:], one.thrust[1:], rtol=2e-5)
            assert res.compaction_resistance[ei, j] == pytest.approx(one.compaction_resistance[0], rel=1e-13)
            # against SciPy's quadrature of tau over the solved pressure
            pres = one.pressure
            c, tan_phi, k_shear = terr.shear()
            lo, hi = pres.contact_extent
            for i, f in zip(slips[1:], res.thrust[ei, j, 1:]):

                def tau(x, i=i, pres=pres, c=c, tan_phi=tan_phi, lo=lo, k_shear=k_shear):
                    return (c + float(pres.pressure_at(x)) * tan_phi) * (1 - math.exp(-i * (x - lo) / k_shear))

                brk = np.linspace(lo, hi, 200)
                want = sum(quad(tau, a, b, epsrel=1e-12, epsabs=0, limit=200)[0] for a, b in zip(brk[:-1], brk[1:]))
                assert f == pytest.approx(2 * tj.track_width * want, rel=1e-8)
    np.testing.assert_allclose(
        res.drawbar_pull, res.thrust - res.compaction_resistance[..., None], rtol=1e-14, atol=1e-12
    )
    with pytest.raises(tp.InvalidParameterError):
        tp.traction_sweep(t, SANDY, [0.1, -0.2])
    with pytest.raises(ValueError, match="K is missing"):
        tp.traction_sweep(t, tp.terrain("snow"), 0.1)


def test_equally_spaced_slips_by_recurrence_equal_slip_by_slip():
    t = tp.paper_vehicle("IV")
    slips = np.linspace(0.0, 0.6, 31)
    all_at_once = tp.traction_sweep(t, SANDY, slips, weight=[120.0, 150.0])
    for j in (1, 7, 30):
        one = tp.traction_sweep(t, SANDY, slips[j], weight=[120.0, 150.0])
        np.testing.assert_allclose(all_at_once.thrust[:, j], one.thrust[:, 0], rtol=1e-12)


def test_a_general_traction_sweep_is_traction_point_by_point():
    terrain = tp.terrain("sandy-loam").replace(K=0.025)
    slips = np.array([0.05, 0.2, 0.5])
    t = tp.paper_vehicle("I")
    cgs = np.array([-0.2, 0.1, 9.0])
    sw = tp.traction_sweep(t, terrain, slips, model="general", cg_offset=cgs)
    assert sw.shape == (3,) and sw.status.tolist() == [tp.CONVERGED, tp.CONVERGED, tp.INVALID_INPUT]
    assert "cg_offset" in sw.messages[(2,)] and np.all(np.isnan(sw.drawbar_pull[2]))
    for i in (0, 1):
        one = tp.traction(t.replace(cg_offset=float(cgs[i])), terrain, slips, model="general")
        np.testing.assert_array_equal(sw.drawbar_pull[i], one.drawbar_pull)
        np.testing.assert_array_equal(sw.tractive_efficiency[i], one.tractive_efficiency)
        assert sw.compaction_resistance[i] == pytest.approx(float(np.ravel(one.compaction_resistance)[0]))
    hitched = tp.traction_sweep(t, [terrain, terrain], slips, model="general", hitch_height=0.8, cg_offset=[0.0, 0.1])
    assert hitched.shape == (2, 2) and hitched.compaction_resistance.shape == (2, 2, 3)
    one = tp.traction(t.replace(cg_offset=0.1), terrain, slips, model="general", hitch_height=0.8)
    np.testing.assert_array_equal(hitched.drawbar_pull[1, 1], one.drawbar_pull)
    # the pull unloads the front: its wheel leaves the terrain, and the point solves
    lifted = tp.traction_sweep(t, terrain, slips, model="general", hitch_height=0.8, cg_offset=[0.2])
    assert lifted.status.tolist() == [tp.CONVERGED] and np.all(np.isfinite(lifted.drawbar_pull))
    with pytest.raises(ValueError, match="model='general'"):
        tp.traction_sweep(t, terrain, slips, hitch_height=0.8)


@pytest.mark.parametrize("cg", [0.0, 0.3, 1.0])
def test_a_solve_from_a_nearby_solution_is_the_cold_solution(cg):
    # the hitch iteration starts each solve from the last (its pitch moment a little
    # different); that start must not change the answer, here also across a lift-off
    t = tp.paper_vehicle("I").replace(cg_offset=cg)
    k, n = 1523.15, 0.7
    near = _core.solve_general(t._checked(), k, n, 0.0)
    for moment in (-5.0, -60.0, -120.0):
        warm = _core.solve_general(t._checked(), k, n, moment, False, near).outputs()
        cold = _core.solve_general(t._checked(), k, n, moment).outputs()
        assert warm["residual"] <= 1e-10
        for name in ("sinkage", "mmp", "pitch_deg", "sprocket_tension", "idler_tension"):
            assert warm[name] == pytest.approx(cold[name], rel=1e-9, abs=1e-12), name
        np.testing.assert_allclose(warm["wheel_load"], cold["wheel_load"], rtol=1e-9, atol=1e-9)


def test_traction_from_a_solved_pressure_equals_traction_solving_it():
    t = tp.paper_vehicle("II").replace(cg_offset=0.2)
    terrain = tp.terrain("sandy-loam").replace(K=0.025)
    slips = np.linspace(0.0, 0.6, 7)
    res = tp.solve(t, terrain, model="general")
    a = tp.traction(t, terrain, slips, model="general", pressure=res)
    b = tp.traction(t, terrain, slips, model="general")
    np.testing.assert_array_equal(a.drawbar_pull, b.drawbar_pull)
    assert a.pressure is res
    with pytest.raises(ValueError, match="another design"):
        tp.traction(t.replace(weight=300.0), terrain, slips, model="general", pressure=res)
    with pytest.raises(ValueError, match="another design"):
        tp.traction(t, terrain, slips, model="periodic", pressure=res)
    with pytest.raises(ValueError, match="hitch_height"):
        tp.traction(t, terrain, slips, model="general", hitch_height=0.5, pressure=res)
    # the periodic model alike (its geometry must match too)
    t2 = tp.paper_vehicle("II")
    per = tp.solve(t2, terrain)
    a = tp.traction(t2, terrain, slips, pressure=per)
    np.testing.assert_array_equal(a.drawbar_pull, tp.traction(t2, terrain, slips).drawbar_pull)
    with pytest.raises(ValueError, match="another design"):
        tp.traction(t2, terrain, slips, geometry="linearized", pressure=per)
