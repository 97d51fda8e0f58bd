"""The general model (CG anywhere, a spring per road wheel), checked from its public output
alone: equilibrium from the profile, every span against an independent ODE integration,
the wheel loads against the pressure under each wheel, the track length from the profile's
arc length, and the periodic model where both apply."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

import trackpressure as tp
from checks import length_gain_of_profile
from trackpressure import _core

# (vehicle, cg_offset as a fraction of L, k, n, rigid suspension, other changes)
CASES = [
    ("I", 0.1, 2000.0, 1.0, False, {}),
    ("I", -0.15, 600.0, 0.6, True, {}),
    ("II", 0.12, 5000.0, 1.4, False, {}),
    ("III", -0.1, 1200.0, 0.8, False, {}),
    ("IV", 0.1, 20000.0, 0.3, False, {}),
    ("V", -0.12, 900.0, 1.1, True, {}),
    # a track tension whose pulls to the sprocket and idler lift both end wheels out of
    # the terrain (the solve continues in the tension from half of it)
    (
        "V",
        0.0,
        18578.0,
        1.118,
        False,
        {"weight": 42.27, "track_width": 0.527, "initial_tension": 31.37, "suspension_stiffness": 261.8},
    ),
    # the light end lifted so far that road wheel 5, in the air, has left the track (its
    # spring force would pass zero near a CG of 1.421 m; here 1.45 m)
    (
        "I",
        1.45 / 4.5,
        5083.6,
        0.449,
        False,
        {
            "weight": 355.49,
            "track_width": 0.8381,
            "initial_tension": 55.78,
            "suspension_stiffness": 2314.9,
            "wheel_stiffness": [500.36, 257.95, 221.43, 205.94, 538.12, 348.82, 563.72],
        },
    ),
]


def _track(name: str, frac: float, rigid: bool, changes: dict | None = None) -> tp.TrackSystem:
    t = tp.paper_vehicle(name).replace(**(changes or {}))
    if rigid:
        t = t.replace(suspension_stiffness=math.inf)
    return t.replace(cg_offset=frac * t.road_wheel_span)


def _case_id(c) -> str:
    return f"{c[0]}-cg{c[1]}-k{c[2]:g}-n{c[3]}-{'rigid' if c[4] else 'springs'}{'-changed' if c[5] else ''}"


@pytest.fixture(scope="module", params=CASES, ids=[_case_id(c) for c in CASES])
def solved(request):
    name, frac, k, n, rigid, changes = request.param
    t = _track(name, frac, rigid, changes)
    return t, tp.solve(t, tp.Terrain(k=k, n=n), model="general")


def _junctions(t: tp.TrackSystem, res: tp.GeneralResult):
    """Per span: (x_L, z_L, slope_L, x_R, z_R, slope_R, H) from the public outputs."""
    r = t.road_wheel_radius
    out = []
    for j in range(t.road_wheels - 1):
        pl = math.radians(res.span_left_angle_deg[j])
        pr = math.radians(res.span_right_angle_deg[j])
        xl = res.wheel_positions[j] + r * math.sin(pl)
        xr = res.wheel_positions[j + 1] - r * math.sin(pr)
        # (a wheel off the track: the span meets the virtual wheel tangent to the track
        # beneath it, lower by its clearance)
        sl = res.wheel_sinkage[j] + res.wheel_clearance[j] / math.cos(pl)
        sr = res.wheel_sinkage[j + 1] + res.wheel_clearance[j + 1] / math.cos(pr)
        zl = sl - r * (1 - math.cos(pl))
        zr = sr - r * (1 - math.cos(pr))
        out.append((xl, zl, -math.tan(pl), xr, zr, math.tan(pr), res.span_horizontal_tension[j]))
    return out


def test_weight_and_moment_from_the_profile(solved):
    t, res = solved
    assert res.converged and res.residual < 1e-12
    prof = res.profile(4000)
    b = t.track_width
    w = 2 * b * np.trapezoid(prof.p, prof.x)
    assert abs(w / t.weight - 1) < 1e-6, w
    x_g = t.road_wheel_span / 2 - t.cg_offset
    m = 2 * b * np.trapezoid(prof.p * (prof.x - x_g), prof.x)
    assert abs(m) < 1e-6 * t.weight * t.road_wheel_span, m
    # the profile covers the contact from the surface to the surface, and the track in the
    # air beyond it round an end wheel clear of the terrain (no pressure there)
    first, last = res.wheel_in_contact[0], res.wheel_in_contact[-1]
    assert prof.x[0] == pytest.approx(res.contact_start) if first else prof.x[0] < res.contact_start
    assert prof.x[-1] == pytest.approx(res.contact_end) if last else prof.x[-1] > res.contact_end
    assert np.all(prof.p[(prof.x < res.contact_start) | (prof.x > res.contact_end)] == 0)
    assert np.all(np.diff(prof.x) >= 0)


def test_every_span_satisfies_the_shape_ode(solved):
    """H z'' = k z^n from one junction to the other, integrated independently."""
    t, res = solved
    k, n = res.k, res.n
    for j, (xl, zl, dl, xr, zr, dr, h) in enumerate(_junctions(t, res)):

        def rhs(_x, y, h=h):
            return [y[1], k * max(y[0], 0.0) ** n / h]

        if res.span_regime[j] == "surface":
            # each curved part comes down to the surface with zero slope (n < 1): H z'' =
            # k z^n times z', integrated from that touchdown (z = z' = 0), is the first
            # integral H z'^2 / 2 = k z^(n+1) / (n+1), which each junction's slope must
            # satisfy; the part's length is the integral of dz / |z'| from the surface up
            # to its junction (by quadrature; shooting the ODE to its touchdown misplaces
            # it by ~1e-4 of the gap for n ~ 0.45, where the curve meets the surface as
            # (x - x0)^(2 / (1 - n)) and the right-hand side is not Lipschitz), and the
            # flat part fills the gap between
            a = 2 * k / (h * (n + 1))
            for z_end, d in ((zl, dl), (zr, dr)):
                assert abs(d) == pytest.approx(math.sqrt(a * z_end ** (n + 1)), rel=1e-9), j

            def extent(z0, a=a):
                return quad(lambda u: (a * u ** (n + 1)) ** -0.5, 0, z0, epsabs=0, epsrel=1e-12, limit=200)[0]

            gap = res.wheel_positions[j + 1] - res.wheel_positions[j]
            assert (xr - extent(zr)) - (xl + extent(zl)) == pytest.approx(res.span_flat_length[j], abs=1e-9 * gap)
            continue
        sol = solve_ivp(rhs, (xl, xr), [zl, dl], rtol=1e-12, atol=1e-16, method="DOP853")
        z_end, dz_end = sol.y[0, -1], sol.y[1, -1]
        assert z_end == pytest.approx(zr, rel=1e-7), (j, res.span_regime[j])
        assert dz_end == pytest.approx(dr, rel=1e-6, abs=1e-9), (j, res.span_regime[j])


def test_wheel_loads_are_the_pressure_under_them_and_the_pulls(solved):
    t, res = solved
    b, r = t.track_width, t.road_wheel_radius
    nw = t.road_wheels
    js = _junctions(t, res)
    for i in range(nw):
        lo = res.contact_start if i == 0 else js[i - 1][3]
        hi = res.contact_end if i == nw - 1 else js[i][0]
        force = b * quad(lambda x: float(res.pressure_at(x)), lo, hi, epsabs=0, epsrel=1e-12, limit=200)[0]
        if i > 0:
            force += b * js[i - 1][6] * js[i - 1][5]
        if i < nw - 1:
            force += b * js[i][6] * -js[i][2]
        if i == 0:
            force += b * res.sprocket_tension * math.sin(math.radians(res.sprocket_angle_deg))
        if i == nw - 1:
            force += b * res.idler_tension * math.sin(math.radians(res.idler_angle_deg))
        assert force == pytest.approx(res.wheel_load[i], rel=1e-8), i
        # the terrain's push along the wrapped track, p sin(phi) with sin(phi) = (x - x_i)/r
        x_i = res.wheel_positions[i]
        tiny = 1e-13 * res.wheel_load[i] / b

        def tangential(a, c, x_i=x_i, tiny=tiny):
            return quad(lambda x: float(res.pressure_at(x)) * (x - x_i) / r, a, c, epsabs=tiny, epsrel=1e-12)[0]

        push = tangential(lo, x_i) + tangential(x_i, hi) if lo < x_i < hi else tangential(lo, hi)
        assert push == pytest.approx(res.wrap_tension_jump[i], rel=1e-7, abs=1e-9 * res.idler_tension), i
    # the spring forces: F_i - F_i^0 = k_i da_i with the hard-ground forces linear in the
    # station, the terrain carrying the weight under the CG (docs/model.md §11.2)
    stiff = np.full(nw, t.suspension_stiffness / nw) if t.wheel_stiffness is None else np.asarray(t.wheel_stiffness)
    if np.all(np.isfinite(stiff)):
        x = res.wheel_positions
        x_g = t.road_wheel_span / 2 - t.cg_offset
        pa = b * t.initial_tension * math.sin(math.radians(t.sprocket_angle_deg))
        pb = b * t.initial_tension * math.sin(math.radians(t.idler_angle_deg))
        total, mom = t.weight / 2 + pa + pb, -pa * x_g + pb * (t.road_wheel_span - x_g)
        f0 = total / nw
        f1 = (mom - f0 * nw * (x.mean() - x_g)) / np.sum((x - x.mean()) ** 2)
        hard = f0 + f1 * (x - x.mean())
        np.testing.assert_allclose(res.wheel_load - hard, stiff * res.spring_compression, rtol=1e-9, atol=1e-9)
    else:
        np.testing.assert_allclose(res.spring_compression, 0.0, atol=1e-15)


def test_length_gain_is_the_arc_length_of_the_profile(solved):
    """The lower run between the end-wheel axes, from a fine profile's arc length, less the
    chord correction of the pitch (docs/model.md §11.4)."""
    t, res = solved
    assert length_gain_of_profile(t, res, 20000) == pytest.approx(res.length_gain, rel=1e-4)


def test_mmp_is_the_mean_of_the_wheel_maxima(solved):
    _, res = solved
    assert res.mmp == pytest.approx(np.mean(res.wheel_max_pressure), rel=1e-15)
    assert res.peak_pressure == pytest.approx(res.k * res.wheel_sinkage.max() ** res.n, rel=1e-15)
    assert res.peak_pressure >= res.wheel_max_pressure.max() * (1 - 1e-15)


@pytest.mark.parametrize("name", tp.PAPER_VEHICLES)
def test_rigid_cg_middle_equals_the_periodic_solver(name):
    t = tp.paper_vehicle(name).replace(suspension_stiffness=math.inf)
    for k, n in [(350.0, 1.0), (8500.0, 1.0), (1500.0, 0.5), (4000.0, 1.5)]:
        terrain = tp.Terrain(k=k, n=n)
        p = tp.solve(t, terrain)
        g = tp.solve(t, terrain, model="general")
        np.testing.assert_allclose(g.wheel_sinkage, p.sinkage, rtol=1e-9)
        assert g.mmp == pytest.approx(p.mmp, rel=1e-9)
        assert g.idler_tension == pytest.approx(p.track_tension, rel=1e-9)
        assert g.sprocket_tension == pytest.approx(p.track_tension, rel=1e-9)
        assert g.mgp == pytest.approx(p.mgp, rel=1e-9)
        np.testing.assert_allclose(g.wheel_load, p.wheel_load, rtol=1e-9)
        assert abs(g.pitch_deg) < 1e-9


def test_rigid_offset_sinkage_is_linear_and_the_cg_side_sinks_deeper():
    t = tp.paper_vehicle("II").replace(suspension_stiffness=math.inf)
    terrain = tp.Terrain(k=3000.0, n=1.0)
    res = tp.solve(t.replace(cg_offset=0.4), terrain, model="general")
    mid = tp.solve(t, terrain, model="general")
    fit = np.polyfit(res.wheel_positions, res.wheel_sinkage, 1)
    np.testing.assert_allclose(np.polyval(fit, res.wheel_positions), res.wheel_sinkage, rtol=1e-11)
    assert fit[0] < 0 and res.pitch_deg > 0  # the sprocket end (x = 0) down
    assert res.wheel_sinkage[0] > mid.wheel_sinkage[0] and res.wheel_load[0] > mid.wheel_load[0]
    assert res.wheel_sinkage[-1] < mid.wheel_sinkage[-1] and res.wheel_load[-1] < mid.wheel_load[-1]


def test_the_periodic_result_has_the_general_outputs():
    t = tp.paper_vehicle("I")
    res = tp.solve(t, tp.Terrain(k=2000.0, n=1.0))
    assert res.model == "periodic" and res.pitch_deg == 0.0 and res.peak_pressure == res.mmp
    assert res.wheel_sinkage.shape == (7,) and res.span_horizontal_tension.shape == (6,)
    # the loads carry the weight and the pulls of the runs to the sprocket and idler
    b = t.track_width
    pulls = (
        b
        * res.track_tension
        * (math.sin(math.radians(res.sprocket_angle_deg)) + math.sin(math.radians(res.idler_angle_deg)))
    )
    assert res.wheel_load.sum() == pytest.approx(t.weight / 2 + pulls, rel=1e-12)


def test_flexible_springs_at_the_middle_differ_from_the_papers_equal_compression():
    """The paper's equal spring compression is an assumption; the general model gives the
    end wheels their own loads. Both carry the same weight; the difference is reported."""
    t = tp.paper_vehicle("I")
    terrain = tp.Terrain(k=2000.0, n=1.0)
    p, g = tp.solve(t, terrain), tp.solve(t, terrain, model="general")
    assert not np.allclose(g.wheel_sinkage, p.sinkage, rtol=1e-3)
    assert g.spring_compression[0] > g.spring_compression[3]  # the pull of the end runs


def test_model_choice_and_layout_errors():
    t = tp.paper_vehicle("I")
    off = t.replace(cg_offset=0.2)
    with pytest.raises(ValueError, match="use model='general'"):
        tp.solve(off, tp.Terrain(k=2000.0, n=1.0))
    with pytest.raises(tp.InvalidParameterError) as e:
        tp.solve(t, tp.Terrain(k=2000.0, n=1.0), model="banana")
    assert e.value.name == "model"
    with pytest.raises(tp.InvalidParameterError) as e:
        tp.solve(t, tp.Terrain(k=2000.0, n=1.0), geometry="linearized", model="general")
    assert e.value.name == "geometry"
    for field, value in [
        ("cg_offset", 3.0),
        ("cg_offset", math.nan),
        ("wheel_positions", (0.0, 1.0, 4.5)),
        ("wheel_positions", (0.0, 0.5, 1.5, 2.25, 3.0, 3.75, 4.5)),
        ("wheel_stiffness", (1.0,) * 6 + (-1.0,)),
    ]:
        with pytest.raises(tp.InvalidParameterError) as e:
            t.replace(**{field: value})
        assert e.value.name == field, (field, value)
    with pytest.raises(ValueError, match="wheel_positions"):
        t.replace(wheel_positions="0 1 2")
    # equal stations and springs given explicitly are still the paper's vehicle
    same = t.replace(
        wheel_positions=tuple(np.linspace(0, t.road_wheel_span, 7)),
        wheel_stiffness=(t.suspension_stiffness / 7,) * 7,
    )
    assert same.is_periodic and not off.is_periodic


def test_vehicle_files_carry_the_layout(tmp_path):
    t = tp.paper_vehicle("I").replace(
        cg_offset=-0.25,
        wheel_positions=(0.0, 0.78, 1.5, 2.25, 3.0, 3.72, 4.5),
        wheel_stiffness=(300.0, 250.0, 250.0, math.inf, 250.0, 250.0, 300.0),
    )
    path = tmp_path / "v.toml"
    path.write_text(t.to_toml())
    back = tp.TrackSystem.from_toml(path)
    assert back == t
    res = tp.solve(back, tp.Terrain(k=1500.0, n=0.9), model="general")
    assert res.converged
    assert res.spring_compression[3] == pytest.approx(0.0, abs=1e-15)
    np.testing.assert_array_equal(res.wheel_positions, t.wheel_positions)


def test_sinkage_at_matches_the_profile_and_is_zero_outside():
    t = tp.paper_vehicle("III").replace(cg_offset=0.2)
    res = tp.solve(t, tp.Terrain(k=1500.0, n=0.7), model="general")
    prof = res.profile(300)
    np.testing.assert_allclose(res.sinkage_at(prof.x), prof.z, rtol=1e-12, atol=1e-15)
    assert res.sinkage_at(res.contact_start - 1e-3) == 0.0
    assert res.sinkage_at(res.contact_end + 1e-3) == 0.0
    np.testing.assert_allclose(res.sinkage_at(res.wheel_positions[1:-1]), res.wheel_sinkage[1:-1], rtol=1e-12)


def test_a_rigid_tracks_light_end_runs_in_the_air():
    t = tp.paper_vehicle("I").replace(suspension_stiffness=math.inf, cg_offset=1.2)
    res = tp.solve(t, tp.Terrain(k=1000.0, n=1.0), model="general")
    s, x = res.wheel_sinkage, res.wheel_positions
    assert s[-1] < 0 and res.wheel_in_contact.tolist() == [True] * 6 + [False]
    # a rigid hull: the sinkage linear in the station, above the surface too
    np.testing.assert_allclose(s, s[0] + (s[-1] - s[0]) * x / x[-1], atol=1e-12)
    assert res.span_regime[-1] == "leaves" and res.contact_end < x[-1]


def test_general_sweep_equals_cold_solves_and_ignores_threads():
    t = tp.paper_vehicle("I")
    # more than one warm-start line: the second starts at row 1, column 212
    ks = np.geomspace(400.0, 8000.0, 300)
    assert 300 < _core.BATCH_GENERAL_LINE < 600
    cgs = np.array([-0.3, 0.25])
    res = tp.sweep(t, k=ks[None, :], n=0.9, cg_offset=cgs[:, None], model="general", threads=2)
    one = tp.sweep(t, k=ks[None, :], n=0.9, cg_offset=cgs[:, None], model="general", threads=1)
    assert res.shape == (2, 300) and np.all(res.status == 0)
    for name in ("mmp", "sinkage", "pitch_deg", "idler_tension", "wheel_sinkage", "wheel_load"):
        np.testing.assert_array_equal(getattr(res, name), getattr(one, name))
    assert res.wheel_sinkage.shape == (2, 300, 7)
    for i, j in [(0, 0), (0, 299), (1, 0), (1, 211), (1, 212), (1, 299)]:
        cold = tp.solve(t.replace(cg_offset=float(cgs[i])), tp.Terrain(k=float(ks[j]), n=0.9), model="general")
        assert res.mmp[i, j] == pytest.approx(cold.mmp, rel=1e-12)
        np.testing.assert_allclose(res.wheel_sinkage[i, j], cold.wheel_sinkage, rtol=1e-12)
        assert res.idler_tension[i, j] == pytest.approx(cold.idler_tension, rel=1e-12)


def test_general_sweep_statuses_and_choices():
    t = tp.paper_vehicle("I")
    res = tp.sweep(t, k=2000.0, n=1.0, cg_offset=[0.0, 5.0, 0.2], model="general", outputs=("mmp", "wheel_load"))
    assert res.status.tolist() == [0, 1, 0]
    assert "cg_offset" in res.messages[(1,)]
    assert np.isnan(res.mmp[1]) and res.outputs == ("mmp", "wheel_load")
    with pytest.raises(ValueError, match="model='general'"):
        tp.sweep(t, k=2000.0, n=1.0, cg_offset=[0.0, 0.2])
    with pytest.raises(ValueError, match="model='general'"):
        tp.sweep(t.replace(cg_offset=0.1), k=2000.0, n=1.0)
    with pytest.raises(ValueError, match="not an output"):
        tp.sweep(t, k=2000.0, n=1.0, model="general", outputs=("R1",))


def test_random_designs_converge_or_say_they_leave_the_model():
    """Random designs over the whole domain (the five vehicles, rigid or sprung, cg_offset
    within +-0.25 L, n 0.2-2, k from soft - uniform sinkage r/2 - to firm - 1 mm): every
    solve converges to round-off, or fails saying that a wheel leaves the model."""
    rng = np.random.default_rng(20261215)
    solved = out = 0
    regimes = set()
    for _ in range(60):
        v = tp.paper_vehicle(str(rng.choice(tp.PAPER_VEHICLES)))
        if rng.random() < 0.3:
            v = v.replace(suspension_stiffness=math.inf)
        n = float(rng.uniform(0.2, 2.0))
        ngp = v.nominal_ground_pressure
        lo, hi = math.log(ngp / (v.road_wheel_radius / 2) ** n), math.log(ngp / 1e-3**n)
        k = math.exp(rng.uniform(lo, hi))
        t = v.replace(cg_offset=float(rng.uniform(-0.25, 0.25)) * v.road_wheel_span)
        try:
            res = tp.solve(t, tp.Terrain(k=k, n=n), model="general")
        except tp.ConvergenceError as e:
            assert "deeper than its radius" in str(e), str(e)
            out += 1
            continue
        assert res.converged and res.residual < 1e-12
        # and a solution by an independent measure: the weight and its moment from the
        # profile (the trapezoid's own error at this sampling is ~1e-6)
        prof = res.profile(1500)
        b, big_l = t.track_width, t.road_wheel_span
        assert 2 * b * np.trapezoid(prof.p, prof.x) == pytest.approx(t.weight, rel=2e-5)
        moment = 2 * b * np.trapezoid(prof.p * (prof.x - (big_l / 2 - t.cg_offset)), prof.x)
        assert abs(moment) < 2e-5 * t.weight * big_l
        regimes.update(res.span_regime)
        solved += 1
    assert solved >= 55 and {"valley", "surface", "monotone", "leaves"} <= regimes, (solved, out, regimes)
    assert regimes <= set(tp.model.REGIMES)


def test_general_sensitivities_against_differences_of_cold_solves():
    t = tp.paper_vehicle("I").replace(cg_offset=0.3)
    terrain = tp.Terrain(k=2000.0, n=0.9)
    s = tp.sensitivity(t, terrain, model="general")
    assert {"cg_offset", "k", "n", "weight", "wheel_stiffness[0]", "wheel_stiffness[6]"} <= set(s.parameters)

    def out(name, **change):
        k = change.pop("k", terrain.k)
        return getattr(tp.solve(t.replace(**change), tp.Terrain(k=k, n=terrain.n), model="general"), name)

    def five_point(f, x, h):
        return (-f(x + 2 * h) + 8 * f(x + h) - 8 * f(x - h) + f(x - 2 * h)) / (12 * h)

    for output in ("mmp", "pitch_deg", "sinkage"):
        d = five_point(lambda c, o=output: out(o, cg_offset=c), 0.3, 1e-3)
        assert s.d(output, "cg_offset") == pytest.approx(d, rel=1e-7)
        d = five_point(lambda k, o=output: out(o, k=k), 2000.0, 2.0)
        assert s.d(output, "k") == pytest.approx(d, rel=1e-7)
    k0 = t.suspension_stiffness / t.road_wheels

    def with_first(k, o):
        return out(o, wheel_stiffness=(k,) + (k0,) * (t.road_wheels - 1))

    d = five_point(lambda k: with_first(k, "pitch_deg"), k0, 1e-3 * k0)
    assert s.d("pitch_deg", "wheel_stiffness[0]") == pytest.approx(d, rel=1e-6)
    with pytest.raises(ValueError, match="model='general'"):
        tp.sensitivity(t, terrain)


@pytest.mark.parametrize("wrap_tension", ["continuous", "exact"])
def test_the_tension_across_the_wraps(wrap_tension):
    """Continuous (the paper's choice): the magnitude H/cos(phi) is the same on both sides of
    every wheel; exact: it drops across each wrap by the terrain's push along it."""
    t = tp.paper_vehicle("III").replace(cg_offset=0.15)
    res = tp.solve(t, tp.Terrain(k=800.0, n=0.8), model="general", wrap_tension=wrap_tension)
    assert res.converged
    h = res.span_horizontal_tension
    t_left = h / np.cos(np.radians(res.span_left_angle_deg))
    t_right = h / np.cos(np.radians(res.span_right_angle_deg))
    push = res.wrap_tension_jump if wrap_tension == "exact" else np.zeros(t.road_wheels)
    np.testing.assert_allclose(t_left[1:], t_right[:-1] - push[1:-1], rtol=1e-12)
    assert res.sprocket_tension == pytest.approx(t_left[0] + push[0], rel=1e-12)
    assert res.idler_tension == pytest.approx(t_right[-1] - push[-1], rel=1e-12)
    prof = res.profile(3000)
    assert 2 * t.track_width * np.trapezoid(prof.p, prof.x) == pytest.approx(t.weight, rel=1e-6)
    with pytest.raises(tp.InvalidParameterError):
        tp.solve(t, tp.Terrain(k=800.0, n=0.8), model="general", wrap_tension="sometimes")


def test_two_wheels_in_the_air_on_a_terrain_with_n_well_below_one():
    """The continuation in the layout passes the points where a span reaches the surface
    with zero slope (n < 1: Newton cannot cross them) and starts past them."""
    t = tp.paper_vehicle("II").replace(suspension_stiffness=math.inf, cg_offset=1.056)
    res = tp.solve(t, tp.Terrain(k=167.3, n=0.387), model="general")
    assert res.wheel_in_contact.tolist() == [True, True, True, False, False]
    assert res.span_regime[-2:] == ("leaves", "off-ground") and res.residual < 1e-12
    s, x = res.wheel_sinkage, res.wheel_positions
    np.testing.assert_allclose(s, s[0] + (s[-1] - s[0]) * x / x[-1], atol=1e-12)
    assert res.span_free_length[-1] == pytest.approx(x[-1] - x[-2], rel=0.2)


def _solved_along_cg(t: tp.TrackSystem, terrain: tp.Terrain, offsets, rel: float) -> set:
    """Cold solves at every offset, each checked by its weight and moment from the profile
    (to `rel`), and a sweep along cg_offset equal to them; the span regimes met."""
    big_l, b = t.road_wheel_span, t.track_width
    swept = tp.sweep(t, terrain=terrain, cg_offset=np.asarray(offsets, dtype=float), model="general")
    assert np.all(swept.status == 0)
    regimes: set = set()
    for i, c in enumerate(offsets):
        res = tp.solve(t.replace(cg_offset=float(c)), terrain, model="general")
        # (a valley e^-80 of its ends' z^(n+1) deep polishes to ~1e-10, within ACCEPT)
        assert res.converged and res.residual <= 1e-9
        regimes |= set(res.span_regime)
        prof = res.profile(2000)
        weight = 2 * b * np.trapezoid(prof.p, prof.x)
        moment = 2 * b * np.trapezoid(prof.p * (prof.x - (big_l / 2 - c)), prof.x)
        assert weight == pytest.approx(t.weight, rel=rel)
        assert abs(moment) < rel * t.weight * big_l
        assert swept.mmp[i] == pytest.approx(res.mmp, rel=1e-10)
    return regimes


def test_continuation_across_a_span_reaching_the_surface():
    """Vehicle IV on firm ground with n < 1: moving the CG ~0.1 L makes the last span reach
    the surface on the way; the continuation in the layout used to cycle between the two
    regimes there and fail (though a sweep along cg_offset reached these points). Every
    offset solves, each solution checked by its weight and moment from the profile, and a
    sweep along cg_offset agrees with the cold solves."""
    regimes = _solved_along_cg(
        tp.paper_vehicle("IV"), tp.Terrain(k=8000.0, n=0.8), [-0.35, -0.3, -0.25, 0.25, 0.3, 0.325], rel=2e-5
    )
    assert "surface" in regimes


def test_spans_just_off_the_surface_are_reached():
    """Vehicle II on firm ground with n < 1: between ~0.03 L and ~0.11 L of CG offset a span
    leaves the surface with C a tiny fraction of its ends' z^(n+1); started at e^-8 of it,
    Newton cycled between the surface and valley readings, and a whole band of offsets
    failed, cold and in sweeps. Every offset of the band solves now, each checked by its
    weight and moment from the profile, and a sweep through it agrees with the cold solves."""
    t = tp.paper_vehicle("II")
    offsets = np.linspace(0.03, 0.12, 7) * t.road_wheel_span
    _solved_along_cg(t, tp.Terrain(k=8000.0, n=0.8), np.concatenate([-offsets, offsets]), rel=5e-5)


def test_a_sweep_along_the_cg_through_a_wheel_leaving_the_track_equals_cold_solves():
    """Road wheel 5 of the last CASES design leaves the track near a CG of 1.421 m: a sweep
    along the CG (each point from the last) gives the cold solves' answers on both sides."""
    name, _, k, n, rigid, changes = CASES[-1]
    t = _track(name, 0.0, rigid, changes)
    terrain = tp.Terrain(k=k, n=n)
    cgs = np.array([1.40, 1.41, 1.42, 1.425, 1.43, 1.45])
    sw = tp.sweep(t, k=k, n=n, cg_offset=cgs, model="general")
    assert np.all(sw.status == 0)
    np.testing.assert_array_equal(sw.wheel_on_track[:, 4], cgs < 1.421)
    for i, cg in enumerate(cgs):
        cold = tp.solve(t.replace(cg_offset=float(cg)), terrain, model="general")
        np.testing.assert_array_equal(sw.wheel_on_track[i] == 1, cold.wheel_on_track)
        np.testing.assert_allclose(sw.wheel_sinkage[i], cold.wheel_sinkage, rtol=1e-9, atol=1e-12)
        assert sw.mmp[i] == pytest.approx(cold.mmp, rel=1e-9)
