"""The terrain's memory (docs/model.md §15): every check from the public output alone.

The law is re-implemented here independently (unloading and reloading on the line
p = p_u - k_u (z_u - z), k_u = max(k0 + Au z_u, k z_u^(n-1)), the virgin curve above z_u) and
evaluated on the profile's own sinkage history; the balances come from a fine profile.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import trackpressure as tp
from checks import length_gain_of_profile
from trackpressure import _core

#: the five paper vehicles x three library terrains (each with its own unloading law) x
#: both travel directions x two CG offsets, and three made-up terrains over n
TERRAINS = {"sandy-loam": (0.0, 5e5), "clayey-soil": (1e4, 2e5), "dry-sand": (0.0, 2e6)}
CASES = [
    (v, name, k0, au, cgf, travel)
    for v in ("I", "II", "III", "IV", "V")
    for name, (k0, au) in TERRAINS.items()
    for travel in ("sprocket-first", "idler-first")
    for cgf in (-0.1, 0.15)
] + [
    ("I", (2000.0, 0.8), 0.0, 5e5, 0.1, "idler-first"),
    ("III", (5000.0, 0.5), 0.0, 1e6, 0.0, "idler-first"),
    ("IV", (1500.0, 1.3), 5e3, 5e4, 0.05, "sprocket-first"),
    # changed paper vehicles at the edges of the continuation in the memory's share:
    # a light, soft-sprung vehicle V whose leading wheel barely touches stiff ground (the
    # valley behind it lies on a rebounded rut, its energy far below the doubles' range)
    (
        ("V", "light", {"weight": 62.17, "suspension_stiffness": 257.48}),
        (5183.9, 0.367),
        1261.4,
        9.43e5,
        0.13696,
        "idler-first",
    ),
    # a rear wheel coming down from the air into a rut that rebounds to the original surface
    (
        ("II", "rear-down", {"weight": 327.852, "suspension_stiffness": 589.24}),
        (4720.2, 0.30395),
        0.0,
        1.26195e6,
        0.96573 / 4.38,
        "sprocket-first",
    ),
    # a rear wheel coming back into a rut whose line is far stiffer than k0 + Au z_u
    (
        ("II", "rear-in", {"weight": 287.116, "suspension_stiffness": 1560.64}),
        (5508.37, 0.376168),
        2105.12,
        1.09469e6,
        -0.95749 / 4.38,
        "idler-first",
    ),
    # a rear wheel in the air above a rut 0.13 m deep passing the original surface's level
    (
        ("I", "rear-high", {"weight": 369.283, "suspension_stiffness": 965.89}),
        (828.87, 0.4558),
        12894.4,
        126415.0,
        1.22872 / 4.5,
        "sprocket-first",
    ),
]


def law(z: np.ndarray, zu: np.ndarray, k: float, n: float, k0: float, au: float) -> np.ndarray:
    """The memory law at sinkage z for elements whose largest sinkage is zu."""
    z = np.asarray(z, dtype=float)
    zu = np.asarray(zu, dtype=float)
    virgin = k * np.clip(z, 0.0, None) ** n
    with np.errstate(divide="ignore", invalid="ignore"):
        pu = k * np.clip(zu, 0.0, None) ** n
        ku = np.maximum(k0 + au * zu, np.where(zu > 0, pu / zu, np.inf))
        line = np.clip(pu - ku * (zu - z), 0.0, None)
    return np.where((z >= zu) | (zu <= 0), virgin, line)


def history(z: np.ndarray, travel: str, prior: float = 0.0) -> np.ndarray:
    """z_u recomputed: the running maximum of z from the front (and the prior pass's)."""
    if travel == "sprocket-first":
        return np.maximum.accumulate(np.maximum(z, prior))
    return np.maximum.accumulate(np.maximum(z, prior)[::-1])[::-1]


def solved(case):
    v, terrain, k0, au, cgf, travel = case
    v, _, changes = (v, None, {}) if isinstance(v, str) else v
    t = tp.paper_vehicle(v).replace(**changes)
    t = t.replace(cg_offset=cgf * t.road_wheel_span)
    if isinstance(terrain, str):
        ter = tp.terrain(terrain).replace(k0=k0, Au=au)
    else:
        ter = tp.Terrain(k=terrain[0], n=terrain[1], k0=k0, Au=au)
    return t, ter, tp.solve(t, ter, model="general", travel=travel)


@pytest.fixture(
    scope="module",
    params=CASES,
    ids=lambda c: f"{c[0] if isinstance(c[0], str) else '-'.join(c[0][:2])}-{c[1]}-{c[5]}-cg{c[4]:.3g}",
)
def case(request):
    return request.param, *solved(request.param)


def test_pressure_is_the_law_on_the_profiles_own_history(case):
    (_, _, k0, au, _, travel), t, ter, res = case
    k, n = res.k, res.n
    assert res.converged and res.residual <= 1e-10
    prof = res.profile(400)
    assert isinstance(prof, tp.MemoryProfile)
    zu = history(prof.z, travel)
    np.testing.assert_allclose(prof.z_u, zu, rtol=0, atol=1e-15)
    expected = law(prof.z, zu, k, n, k0, au)
    scale = expected.max()
    assert np.all(np.abs(prof.p - expected) <= 1e-9 * scale)
    # branches: free where p = 0, virgin where z is at the running maximum
    free = prof.branch == 3
    assert np.all(prof.p[free] == 0) and np.all(prof.p[~free] > 0)
    virgin = prof.branch == 0
    assert np.all(prof.z[virgin] >= zu[virgin] - 1e-15)
    # every kind of element history occurs under a moving vehicle
    assert set(np.unique(prof.branch)) >= {0, 1, 2}


def test_weight_and_moment_balance_from_a_fine_profile(case):
    _, t, ter, res = case
    prof = res.profile(6000)
    x, p = prof.x, prof.p
    b, w = t.track_width, t.weight
    force = 2 * b * np.trapezoid(p, x)
    x_g = 0.5 * t.road_wheel_span - t.cg_offset
    moment = 2 * b * np.trapezoid(p * (x - x_g), x)
    assert abs(force - w) <= 1e-6 * w
    assert abs(moment) <= 1e-6 * w * t.road_wheel_span


def test_loaded_parts_satisfy_the_track_equation(case):
    """H z'' = p on the track between wheels (second differences on a fine profile, within
    one branch of the law: away from its kinks at z_u and the rebounded surface)."""
    _, t, ter, res = case
    prof = res.profile(3000)
    h = res.span_horizontal_tension
    xs = res.wheel_positions
    checked = 0
    for j in range(len(h)):
        on = (prof.segment == 1) & (prof.x > xs[j]) & (prof.x < xs[j + 1])
        idx = np.flatnonzero(on)
        idx = idx[(idx > 0) & (idx < len(prof.x) - 1)]
        for i in idx[::7]:
            if not (on[i - 1] and on[i + 1]) or len(set(prof.branch[i - 1 : i + 2])) > 1:
                continue
            x0, x1, x2 = prof.x[i - 1 : i + 2]
            z0, z1, z2 = prof.z[i - 1 : i + 2]
            h0, h1 = x1 - x0, x2 - x1
            if min(h0, h1) <= 0 or max(h0, h1) > 1.2 * min(h0, h1):
                continue
            curv = 2 * ((z2 - z1) / h1 - (z1 - z0) / h0) / (x2 - x0)
            scale = max(prof.p[i], 1e-3 * prof.p.max())
            assert abs(h[j] * curv - prof.p[i]) <= 2e-3 * scale + 1e-6 * prof.p.max(), (j, i)
            checked += 1
    assert checked > 20


def test_compaction_resistance_is_the_loop_work(case):
    """b ∮ p dz along each element's history: the elements all follow the same path (the
    profile from front to rear, then unloading to the rebounded surface behind)."""
    (_, _, k0, au, _, travel), t, ter, res = case
    k, n = res.k, res.n
    prof = res.profile(6000)
    z, p = prof.z, prof.p
    if travel == "idler-first":
        z, p = z[::-1], p[::-1]
    work = np.trapezoid(p, z)
    # the final unloading behind the last contact point, from its z down to z_b
    zu = res.max_terrain_sinkage
    z_end = z[-1]
    zz = np.linspace(res.rut_depth, max(z_end, res.rut_depth), 2001)
    tail = np.trapezoid(law(zz, np.full_like(zz, zu), k, n, k0, au), zz)
    assert abs(t.track_width * (work - tail) - res.compaction_resistance) <= 1e-5 * res.compaction_resistance
    # and closed form: virgin loading to z_u less the elastic energy returned
    pu = k * zu**n
    ku = max(k0 + au * zu, pu / zu)
    closed = t.track_width * (k * zu ** (n + 1) / (n + 1) - pu**2 / (2 * ku))
    assert res.compaction_resistance == pytest.approx(closed, rel=1e-12)
    assert res.rut_depth == pytest.approx(zu - pu / ku, rel=1e-12)


def test_track_length_and_springs_hold(case):
    """The lower run's growth between the end-wheel axes is the profile's arc length (less
    the pitch's chord correction, as for the static model): the line's shape and length
    integrals from the public output; the springs: F_i - F_i^0 = k_i da_i with the
    hard-ground forces linear in the station; no wheel pulls on the track."""
    _, t, ter, res = case
    assert np.all(res.wheel_load >= 0)
    if res.span_left_angle_deg[0] >= 0 and res.span_right_angle_deg[-1] >= 0:
        # (where an end wheel meets the track past its lowest point the lower run does not
        # pass below that wheel's axis, and the growth is not this arc's)
        assert length_gain_of_profile(t, res, 6000) == pytest.approx(res.length_gain, rel=1e-4)
    big_l = t.road_wheel_span
    nw = t.road_wheels
    b = t.track_width
    xw = res.wheel_positions
    x_g = big_l / 2 - t.cg_offset
    pa = b * t.initial_tension * np.sin(np.radians(t.sprocket_angle_deg))
    pb = b * t.initial_tension * np.sin(np.radians(t.idler_angle_deg))
    total, mom = t.weight / 2 + pa + pb, -pa * x_g + pb * (big_l - x_g)
    f0 = total / nw
    f1 = (mom - f0 * nw * (xw.mean() - x_g)) / np.sum((xw - xw.mean()) ** 2)
    hard = f0 + f1 * (xw - xw.mean())
    stiff = t.suspension_stiffness / nw
    np.testing.assert_allclose(res.wheel_load - hard, stiff * res.spring_compression, rtol=1e-9, atol=1e-9)


def test_static_without_memory_is_unchanged():
    t = tp.paper_vehicle("I").replace(cg_offset=0.3)
    plain = tp.Terrain(k=2000.0, n=1.0)
    with_params = tp.Terrain(k=2000.0, n=1.0, k0=0.0, Au=5e5)
    a = tp.solve(t, plain, model="general")
    b = tp.solve(t, with_params, model="general")
    for name in a.outputs:
        va, vb = getattr(a, name), getattr(b, name)
        if isinstance(va, np.ndarray):
            assert np.array_equal(va, vb, equal_nan=True), name
        elif isinstance(va, float):
            assert va == vb or (np.isnan(va) and np.isnan(vb)), name
    assert np.isnan(a.rut_depth)
    # without memory the compaction resistance is the static b k z_max^(n+1)/(n+1)
    zmax = a.max_terrain_sinkage
    assert a.compaction_resistance == pytest.approx(t.track_width * 2000.0 * zmax**2 / 2, rel=1e-14)


def test_reversing_travel_mirrors_a_symmetric_layout():
    """Equal sprocket and idler geometry, a fixed idler, a straight upper run: the travel
    reversed with the CG mirrored mirrors every wheel, the pitch, the profile."""
    base = tp.paper_vehicle("IV")
    t = base.replace(
        sprocket_radius=base.idler_radius,
        sprocket_angle_deg=base.idler_angle_deg,
        tensioner_stiffness=math.inf,
        track_weight=0.0,
    )
    ter = tp.Terrain(k=800.0, n=0.7, k0=0.0, Au=2e5)
    for cg in (0.0, 0.4):
        a = tp.solve(t.replace(cg_offset=cg), ter, model="general", travel="sprocket-first")
        b = tp.solve(t.replace(cg_offset=-cg), ter, model="general", travel="idler-first")
        for name in ("wheel_sinkage", "wheel_load", "wheel_max_pressure"):
            np.testing.assert_allclose(getattr(a, name), getattr(b, name)[::-1], rtol=1e-8, err_msg=name)
        assert a.pitch_deg == pytest.approx(-b.pitch_deg, rel=1e-8, abs=1e-10)
        for name in ("mmp", "compaction_resistance", "rut_depth", "max_terrain_sinkage"):
            assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-9), name
        # the deeper end follows the travel: the trailing wheels sink further
        if cg == 0.0:
            assert a.wheel_sinkage[-1] > a.wheel_sinkage[0]
        pa, pb = a.profile(400), b.profile(400)
        span = t.road_wheel_span
        np.testing.assert_allclose(np.interp(span - pb.x[::-1], pa.x, pa.p), pb.p[::-1], atol=1e-3 * pa.p.max())


def test_a_second_pass_sinks_less_and_resists_less():
    t = tp.paper_vehicle("I")
    ter = tp.Terrain(k=2000.0, n=1.0, k0=0.0, Au=5e5)
    res = tp.solve(t, ter, model="general", travel="sprocket-first", passes=3)
    assert len(res.pass_results) == 3 and res.pass_results[-1] is res
    first, second = res.pass_results[:2]
    # each pass sinks further (from the original surface) but adds less
    assert second.sinkage > first.sinkage
    assert second.sinkage - first.max_terrain_sinkage < first.sinkage
    assert second.compaction_resistance < first.compaction_resistance
    assert np.all(np.diff(res.pass_multipass_coefficient) < 0) and res.pass_multipass_coefficient[0] == 1
    assert res.multipass_coefficient == res.pass_multipass_coefficient[-1]
    # the second pass starts from the first pass's history: its profile's z_u from it
    prof = second.profile(200)
    assert prof.z_u.min() >= first.max_terrain_sinkage
    np.testing.assert_allclose(prof.z_u, history(prof.z, "sprocket-first", first.max_terrain_sinkage), atol=1e-15)
    # one pass equals the first pass of several
    one = tp.solve(t, ter, model="general", travel="sprocket-first")
    assert np.array_equal(one.wheel_sinkage, first.wheel_sinkage)


def test_stiffer_unloading_rebounds_less():
    t = tp.paper_vehicle("I")
    depth = []
    for au in (5e4, 5e5, 5e6):
        ter = tp.Terrain(k=2000.0, n=1.0, k0=0.0, Au=au)
        r = tp.solve(t, ter, model="general", travel="sprocket-first")
        depth.append(r.max_terrain_sinkage - r.rut_depth)
        prof = r.profile(200)
        # behind each wheel the soil unloads: some of the lower run carries no pressure or
        # is on the unloading line
        assert np.any(prof.branch == 1)
    assert depth[0] > depth[1] > depth[2] > 0


def test_errors_name_the_parameter():
    t = tp.paper_vehicle("I")
    with pytest.raises(ValueError, match="k0, Au are missing"):
        tp.solve(t, tp.Terrain(k=2000.0, n=1.0), model="general", travel="sprocket-first")
    ter = tp.Terrain(k=2000.0, n=1.0, k0=0.0, Au=5e5)
    with pytest.raises(ValueError, match="needs model='general'"):
        tp.solve(t, ter, travel="sprocket-first")
    with pytest.raises(ValueError, match="travel = 'forward' is invalid"):
        tp.solve(t, ter, model="general", travel="forward")
    with pytest.raises(ValueError, match="passes = 0 is invalid"):
        tp.solve(t, ter, model="general", travel="idler-first", passes=0)
    with pytest.raises(ValueError, match="Au = -1 is invalid"):
        tp.Terrain(k=2000.0, n=1.0, k0=0.0, Au=-1)
    with pytest.raises(ValueError, match="must be positive"):
        tp.solve(t, tp.Terrain(k=2000.0, n=1.0, k0=0.0, Au=0.0), model="general", travel="idler-first")
    res = tp.solve(t, ter, model="general", travel="sprocket-first")
    with pytest.raises(ValueError, match="profile"):
        res.pressure_at([1.0])


def test_a_terrain_file_carries_the_unloading_parameters(tmp_path):
    f = tmp_path / "t.toml"
    f.write_text("[terrains.rutted]\nk = 2000.0\nn = 1.0\nk0 = 100.0\nAu = 5e5\n")
    ter = tp.load_terrains(f)["rutted"]
    assert (ter.k0, ter.Au) == (100.0, 5e5)
    b = tp.Terrain.bekker(k_c=100.0, k_phi=1500.0, n=1.0, k0=0.0, Au=5e5)
    assert b.memory() == (0.0, 5e5)


MEM = dict(model="general", travel="sprocket-first", k0=0.0, Au=5e5)
SWEEP_KS = np.linspace(1500.0, 2600.0, 12)
SWEEP_CG = np.array([-0.2, 0.0, 0.3])


@pytest.fixture(scope="module")
def mem_grid():
    t = tp.paper_vehicle("I")
    return t, tp.sweep(t, k=SWEEP_KS[None, :], n=0.9, cg_offset=SWEEP_CG[:, None], passes=2, **MEM)


def test_a_sweep_with_memory_equals_its_single_solves(mem_grid):
    """Every point (warm-started along its line, pass by pass) equals tp.solve of it."""
    t, grid = mem_grid
    assert np.all(grid.status == tp.CONVERGED) and np.all(grid.residual <= 1e-11)
    for i, j in [(0, 0), (1, 5), (2, 11)]:
        ter = tp.Terrain(k=float(SWEEP_KS[j]), n=0.9, k0=0.0, Au=5e5)
        one = tp.solve(t.replace(cg_offset=float(SWEEP_CG[i])), ter, model="general", travel="sprocket-first", passes=2)
        np.testing.assert_allclose(grid.wheel_sinkage[i, j], one.wheel_sinkage, rtol=1e-9, atol=1e-12)
        for name in ("mmp", "compaction_resistance", "rut_depth", "max_terrain_sinkage"):
            assert getattr(grid, name)[i, j] == pytest.approx(getattr(one, name), rel=1e-9), name
        assert grid.multipass_coefficient[i, j] == pytest.approx(one.multipass_coefficient, rel=1e-9)
    # labelled output works for it
    ds = grid.to_xarray()
    assert ds.rut_depth.dims == ("cg_offset", "k")
    assert len(grid.to_pandas()) == grid.mmp.size


def test_a_sweep_without_travel_has_no_memory_outputs():
    t = tp.paper_vehicle("I")
    sw = tp.sweep(t, k=SWEEP_KS, n=0.9, model="general")
    assert np.all(np.isnan(sw.rut_depth)) and np.all(np.isnan(sw.multipass_coefficient))
    with pytest.raises(ValueError, match="need travel"):
        tp.sweep(t, k=SWEEP_KS, n=0.9, model="general", passes=2)
    with pytest.raises(ValueError, match="needs model='general'"):
        tp.sweep(t, k=SWEEP_KS, n=0.9, travel="idler-first", k0=0.0, Au=5e5)
    with pytest.raises(ValueError, match="Au is missing"):
        tp.sweep(t, k=SWEEP_KS, n=0.9, model="general", travel="idler-first", k0=0.0)
    # from the terrain
    ter = tp.Terrain(k=2000.0, n=0.9, k0=0.0, Au=5e5)
    a = tp.sweep(t, terrain=[ter, ter.replace(k=2100.0)], model="general", travel="sprocket-first")
    b = tp.sweep(t, k=np.array([2000.0, 2100.0]), n=0.9, model="general", travel="sprocket-first", k0=0.0, Au=5e5)
    np.testing.assert_allclose(a.mmp, b.mmp, rtol=1e-12)  # (terrains solved apart: cold)


def test_a_streamed_sweep_with_memory_equals_the_local_one(tmp_path, mem_grid):
    t, grid = mem_grid
    kw = dict(k=SWEEP_KS[None, :], n=0.9, cg_offset=SWEEP_CG[:, None], passes=2, **MEM)
    res = tp.sweep(t, out=tmp_path / "m.zarr", chunk_size=128, **kw)
    assert res.complete
    np.testing.assert_array_equal(res.wheel_sinkage, grid.wheel_sinkage)
    np.testing.assert_array_equal(res.multipass_coefficient, grid.multipass_coefficient)
    # the same inputs without memory are another sweep
    plain = {key: v for key, v in kw.items() if key not in ("travel", "k0", "Au", "passes")}
    with pytest.raises(ValueError, match="different sweep"):
        tp.sweep(t, out=tmp_path / "m.zarr", chunk_size=128, **plain)


def test_a_dask_sweep_with_memory_equals_the_local_one(mem_grid):
    import distributed

    from trackpressure import dask as tpd

    t, grid = mem_grid
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        kw = dict(cg_offset=SWEEP_CG[:, None], passes=2, **MEM)
        res = tpd.sweep(t, SWEEP_KS[None, :], 0.9, client=client, chunk_points=128, **kw)
        for name in ("mmp", "wheel_sinkage", "compaction_resistance", "multipass_coefficient", "rut_depth"):
            np.testing.assert_array_equal(getattr(res, name), getattr(grid, name))
        lazy = tpd.sweep_lazy(t, SWEEP_KS[None, :], 0.9, as_dataset=True, **kw)
        np.testing.assert_array_equal(lazy.rut_depth.values, grid.rut_depth)


def test_traction_with_memory_uses_the_memory_pressure_and_loop_work():
    t = tp.paper_vehicle("I")
    ter = tp.terrain("sandy-loam").replace(K=0.025, k0=0.0, Au=5e5)
    slips = np.linspace(0.0, 0.6, 7)
    tr = tp.traction(t, ter, slips, model="general", travel="sprocket-first")
    res = tp.solve(t, ter, model="general", travel="sprocket-first")
    assert np.all(tr.compaction_resistance == 2 * res.compaction_resistance)
    assert tr.pressure.travel == "sprocket-first"
    # the thrust from the memory pressure: the same as integrating it from pressure=
    again = tp.traction(t, ter, slips, model="general", travel="sprocket-first", pressure=res)
    np.testing.assert_array_equal(again.thrust, tr.thrust)
    # the static solve is not this design's memory pressure
    with pytest.raises(ValueError, match="travel"):
        tp.traction(t, ter, slips, model="general", travel="sprocket-first", pressure=tp.solve(t, ter, model="general"))
    # the leading end is one idea
    with pytest.raises(ValueError, match="contradicts"):
        tp.traction(t, ter, slips, model="general", travel="sprocket-first", front="idler")
    # memory costs drawbar pull: more compaction work than the static pressure
    static = tp.traction(t, ter, slips, model="general", front="sprocket")
    assert np.all(tr.drawbar_pull < static.drawbar_pull)


def test_traction_with_memory_at_a_hitch_balances_the_pull():
    t = tp.paper_vehicle("I")
    ter = tp.terrain("sandy-loam").replace(K=0.025, k0=0.0, Au=5e5)
    tr = tp.traction(t, ter, [0.1, 0.3], model="general", travel="idler-first", hitch_height=0.6)
    for dp, res in zip(tr.drawbar_pull, tr.pressures):
        assert res.travel == "idler-first"
        prof = res.profile(3000)
        x_g = 0.5 * t.road_wheel_span - t.cg_offset
        moment = t.track_width * np.trapezoid(prof.p * (prof.x - x_g), prof.x)
        # the idler leads: the pull's moment moves the resultant toward the sprocket end
        assert moment == pytest.approx(-dp * (0.6 + res.sinkage) / 2, rel=1e-4, abs=1e-6 * t.weight)


def test_traction_at_a_hitch_says_where_the_moment_balance_jumps():
    """Vehicle V, light and soft-sprung, sprocket first: at slip 0.136 the hitch's moment
    lies at the leading wheel's lift-off, where the balance changes sign across a sliver of
    moments the memory's pressure does not solve in. The error gives the bracket and the
    balance on its two sides, each a solved state."""
    t = tp.paper_vehicle("V").replace(weight=65.8473, suspension_stiffness=165.2955, cg_offset=0.093551)
    ter = tp.terrain("sandy-loam").replace(k0=47179.5, Au=4.63307e6, K=0.0378159)
    with pytest.raises(tp.ConvergenceError, match="its pitch moment lies between") as info:
        tp.traction(
            t, ter, [0.136], model="general", hitch_height=0.749245, travel="sprocket-first", points_per_span=300
        )
    lo, hi = (float(v) for v in re.search(r"between (\S+) and (\S+) kN m", str(info.value)).groups())
    assert 0 < hi - lo <= 1e-5 * abs(hi)
    core, k = t._checked(), ter.k_for(t.track_width)
    memory = (*ter.memory(), "sprocket-first", 0.0)
    for m in (lo, hi):
        _core.solve_general(core, k, ter.n, m, False, None, memory)


def test_the_element_history_figure_draws_the_profiles_path():
    import matplotlib

    matplotlib.use("Agg")
    from trackpressure.plot import plot_element_history, plot_memory_pressure

    t = tp.paper_vehicle("I")
    ter = tp.Terrain(k=2000.0, n=1.0, k0=0.0, Au=5e5)
    res = tp.solve(t, ter, model="general", travel="idler-first")
    ax = plot_element_history(res)
    prof = res.profile(600)
    drawn = np.concatenate([ln.get_xdata() for ln in ax.lines if len(ln.get_xdata()) > 0 and ln.get_linestyle() != ":"])
    # every profile point is on the drawn path (in mm), the path run from the idler end
    assert np.all(np.isin(np.round(1e3 * prof.z, 9), np.round(drawn, 9)))
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "virgin loading" in labels and "unloading" in labels
    ax2 = plot_memory_pressure(res)
    texts = [ln.get_label() for ln in ax2.lines]
    assert any(f"MMP {res.mmp:.0f}" in s for s in texts)
    with pytest.raises(ValueError, match="memory"):
        plot_element_history(tp.solve(t, ter, model="general"))


def test_the_memory_command(capsys, tmp_path):
    import json

    from trackpressure.cli import main

    args = ["memory", "I", "--terrain", "sandy-loam", "--k0", "0", "--Au", "5e5", "--passes", "2"]
    assert main(args + ["--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    ter = tp.terrain("sandy-loam").replace(k0=0.0, Au=5e5)
    res = tp.solve(tp.paper_vehicle("I"), ter, model="general", travel="sprocket-first", passes=2)
    static = tp.solve(tp.paper_vehicle("I"), ter, model="general")
    assert [r["pass"] for r in rows] == [0, 1, 2]
    assert rows[0]["mmp"] == static.mmp
    assert rows[2]["compaction_resistance"] == res.compaction_resistance
    assert rows[2]["multipass_coefficient"] == res.multipass_coefficient
    png = tmp_path / "m.png"
    assert main(args + ["--plot", str(png)]) == 0 and png.stat().st_size > 10_000
    assert "R_p/R_1" in capsys.readouterr().out
    assert main(["memory", "I", "--terrain", "sandy-loam"]) == 2
    assert "k0, Au are missing" in capsys.readouterr().err


def test_a_sweeps_sensitivities_with_memory_are_the_solves_differences():
    t = tp.paper_vehicle("I")
    sw = tp.sweep(t, k=np.array([2000.0]), n=1.0, sensitivities=True, **MEM)

    def mmp(k=2000.0, cg=0.0):
        ter = tp.Terrain(k=k, n=1.0, k0=0.0, Au=5e5)
        return tp.solve(t.replace(cg_offset=cg), ter, model="general", travel="sprocket-first").mmp

    d_k = (mmp(k=2002.0) - mmp(k=1998.0)) / 4.0
    d_cg = (mmp(cg=1e-3) - mmp(cg=-1e-3)) / 2e-3
    assert sw.sensitivities["mmp"]["k"][0] == pytest.approx(d_k, rel=1e-5)
    assert sw.sensitivities["mmp"]["cg_offset"][0] == pytest.approx(d_cg, rel=1e-5)


def test_the_solve_command_takes_the_memory(capsys):
    import json

    from trackpressure.cli import main

    args = ["solve", "I", "--terrain", "sandy-loam", "--model", "general", "--k0", "0", "--Au", "5e5"]
    assert main(args + ["--travel", "idler-first", "--passes", "2", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    ter = tp.terrain("sandy-loam").replace(k0=0.0, Au=5e5)
    res = tp.solve(tp.paper_vehicle("I"), ter, model="general", travel="idler-first", passes=2)
    assert d["mmp"] == res.mmp and d["rut_depth"] == res.rut_depth
    assert main(args[:-4] + ["--travel", "idler-first"]) == 2
    assert "k0, Au are missing" in capsys.readouterr().err
    assert main(["solve", "I", "--terrain", "sandy-loam", "--travel", "idler-first"]) == 2
    assert "--model general" in capsys.readouterr().err


def test_a_design_sunk_past_the_radius_with_memory_is_an_outside_model_error():
    # the static solution already sinks a wheel past its radius (r 0.35 m); with instant
    # unloading the ruts deepen as the memory grows and the continuation stops short
    t = tp.paper_vehicle("I").replace(weight=820.0, suspension_stiffness=1491.2, cg_offset=-0.85)
    terrain = tp.Terrain(k=560.0, n=1.3168, k0=0.0, Au=4.528e6)
    assert tp.solve(t, tp.Terrain(k=terrain.k, n=terrain.n), model="general").sinkage >= t.road_wheel_radius
    with pytest.raises(tp.OutsideModelError) as info:
        tp.solve(t, terrain, model="general", travel="idler-first")
    e = info.value
    assert e.reason == "hull_meets_terrain" and 1 <= e.wheel <= t.road_wheels
    assert "deeper than its radius" in str(e)
    res = tp.sweep(t, k=terrain.k, n=terrain.n, k0=0.0, Au=4.528e6, travel="idler-first", model="general")
    assert int(res.status) == tp.OUTSIDE_MODEL
