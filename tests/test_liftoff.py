"""The general model where the track leaves the ground: the light end's wheels in the air,
the track straight above the surface, contact ending inside a span — checked from the
public outputs alone against the equations (an independent ODE integration of each span),
the balance of forces and moments, and continuity through each lift-off."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import trackpressure as tp

VEHICLES = ("I", "II", "III", "IV", "V")
OFFSETS = (0.05, 0.1, 0.15, 0.2, 0.25, 0.3)


def lifted(vehicle: str = "I", terrain: str = "sandy-loam", frac: float = 0.3) -> tp.GeneralResult:
    t = tp.paper_vehicle(vehicle)
    return tp.solve(t.replace(cg_offset=frac * t.road_wheel_span), tp.terrain(terrain), model="general")


@pytest.mark.parametrize("frac", [s * f for f in OFFSETS for s in (1, -1)])
def test_every_paper_vehicle_on_every_library_terrain_solves(frac: float) -> None:
    lifts = 0
    for v in VEHICLES:
        t = tp.paper_vehicle(v)
        for name in tp.TERRAINS:
            res = tp.solve(t.replace(cg_offset=frac * t.road_wheel_span), tp.terrain(name), model="general")
            assert res.residual < 1e-9, (v, name)
            assert np.all(res.wheel_load >= 0.0), (v, name, res.wheel_load)
            lifts += int(not res.wheel_in_contact.all())
            # the light end is the one that lifts
            if not res.wheel_in_contact.all():
                air = np.flatnonzero(~res.wheel_in_contact)
                light_end = 0 if frac < 0 else t.road_wheels - 1
                assert light_end in air, (v, name, air)
    if abs(frac) >= 0.2:
        assert lifts > 0


def junction(res: tp.GeneralResult, j: int, side: str) -> tuple[float, float, float]:
    """x, z and dz/dx of span j's junction on its left or right wheel, from the outputs."""
    r = res.track.road_wheel_radius
    if side == "left":
        phi = math.radians(res.span_left_angle_deg[j])
        i, sign = j, 1.0
    else:
        phi = math.radians(res.span_right_angle_deg[j])
        i, sign = j + 1, -1.0
    x = res.wheel_positions[i] + sign * r * math.sin(phi)
    # (a wheel off the track: the span meets the virtual wheel tangent to the track beneath
    # it, its clearance lower)
    s = res.wheel_sinkage[i] + res.wheel_clearance[i] / math.cos(phi)
    z = s - r * (1.0 - math.cos(phi))
    # a positive angle: the track rises (z falls) toward the span's interior
    return x, z, -sign * math.tan(phi)


@pytest.mark.parametrize(
    "vehicle, terrain, frac",
    [("I", "sandy-loam", 0.3), ("I", "sandy-loam", -0.2), ("III", "dry-sand", 0.25), ("V", "snow", -0.3)],
)
def test_each_span_is_a_solution_of_its_equation_integrated_afresh(vehicle: str, terrain: str, frac: float) -> None:
    res = lifted(vehicle, terrain, frac)
    assert not res.wheel_in_contact.all()
    spans_solve_their_equations(res)


def test_each_span_next_to_a_wheel_off_the_track_is_a_solution_of_its_equation() -> None:
    # (lean clay, n = 0.2: the spans with a flat part on the surface are left out — from the
    # surface with zero slope the ODE's solution is not unique — the span from the wheel off
    # the track is in the air)
    t, terrain = soft_springs()
    res = tp.solve(t.replace(cg_offset=-0.3 * t.road_wheel_span), terrain, model="general")
    assert not res.wheel_on_track[0] and res.span_regime[0] == "off-ground"
    spans_solve_their_equations(res, skip=("surface",))


def spans_solve_their_equations(res: tp.GeneralResult, skip: tuple[str, ...] = ()) -> None:
    """Each span from its left junction integrated as H z'' = k z₊ⁿ (SciPy) reaches its
    right junction with its slope, and the profile follows the same curve."""
    k, n = res.k, res.n
    for j, h in enumerate(res.span_horizontal_tension):
        if res.span_regime[j] in skip:
            continue
        x0, z0, d0 = junction(res, j, "left")
        x1, z1, d1 = junction(res, j, "right")

        def rhs(_x: float, y: np.ndarray, h: float = h) -> list[float]:
            return [y[1], k * max(y[0], 0.0) ** n / h]

        sol = solve_ivp(rhs, (x0, x1), [z0, d0], rtol=1e-11, atol=1e-13, dense_output=True)
        scale = max(abs(z0), abs(z1), 1e-3)
        assert abs(sol.y[0, -1] - z1) < 1e-6 * scale, (j, res.span_regime[j], sol.y[0, -1], z1)
        assert abs(sol.y[1, -1] - d1) < 1e-5 * max(abs(d0), abs(d1), 1e-2), (j, sol.y[1, -1], d1)
        # the profile follows the same curve
        pr = res.profile(points_per_span=400)
        inside = (pr.x > x0) & (pr.x < x1)
        np.testing.assert_allclose(pr.z[inside], sol.sol(pr.x[inside])[0], atol=2e-6 * scale)


def test_the_profile_covers_the_lifted_track_and_balances_the_weight() -> None:
    for frac in (0.3, -0.3, 0.2):
        res = lifted(frac=frac)
        t = res.track
        pr = res.profile(points_per_span=3000)
        above = pr.z <= 0
        assert above.any() and np.all(pr.p[above] == 0.0)
        below = pr.z > 0
        np.testing.assert_allclose(pr.p[below], res.k * pr.z[below] ** res.n, rtol=1e-13)
        assert set(np.unique(pr.segment[pr.z < 0])) <= {tp.SEGMENTS.index("air")}
        load = 2 * t.track_width * np.trapezoid(pr.p, pr.x)
        assert abs(load / t.weight - 1) < 1e-6
        x_g = t.road_wheel_span / 2 - t.cg_offset
        moment = 2 * t.track_width * np.trapezoid(pr.p * (pr.x - x_g), pr.x)
        assert abs(moment) < 1e-6 * t.weight * t.road_wheel_span
        # the contact's ends and length are where the profile is in the terrain
        xin = pr.x[pr.z > 0]
        assert res.contact_start == pytest.approx(xin.min(), abs=2e-3)
        assert res.contact_end == pytest.approx(xin.max(), abs=2e-3)
        assert res.contact_length < res.contact_end - res.contact_start + 1e-12
        assert res.mgp == pytest.approx(t.weight / (2 * t.track_width * res.contact_length), rel=1e-12)


def test_free_parts_are_straight_and_tangent() -> None:
    res = lifted(frac=0.3)
    pr = res.profile(points_per_span=500)
    air = pr.segment == tp.SEGMENTS.index("air")
    xs = res.wheel_positions
    for j, free in enumerate(res.span_free_length):
        x0, _, d0 = junction(res, j, "left")
        x1, _, d1 = junction(res, j, "right")
        part = air & (pr.x > x0) & (pr.x < x1)
        if free == 0.0:
            assert not part.any()
            continue
        assert part.sum() > 5 and res.span_regime[j] in ("leaves", "rejoins", "off-ground")
        x, z = pr.x[part], pr.z[part]
        fit = np.polyfit(x, z, 1)
        assert np.max(np.abs(np.polyval(fit, x) - z)) < 1e-12
        # the straight part has the slope the span meets its wheel in the air with
        end_slope = d1 if res.span_regime[j] == "leaves" else d0
        assert fit[0] == pytest.approx(end_slope, rel=1e-9)
        assert free == pytest.approx(x.max() - x.min(), abs=(x1 - x0) / 100)
        assert xs[j] < x.min() and x.max() < xs[j + 1] + res.track.road_wheel_radius


def test_continuous_through_the_lift_off() -> None:
    t = tp.paper_vehicle("I")
    terrain = tp.terrain("sandy-loam")

    def at(f: float) -> tp.GeneralResult:
        return tp.solve(t.replace(cg_offset=f * t.road_wheel_span), terrain, model="general")

    fracs = np.linspace(0.12, 0.18, 61)
    rows = [at(f) for f in fracs]
    air = [bool(r.wheel_in_contact[-1]) for r in rows]
    assert air[0] and not air[-1], "the sweep runs through the last wheel's lift-off"
    for name in ("mmp", "pitch_deg", "wheel_load", "wheel_sinkage", "wheel_max_pressure"):
        v = np.array([np.asarray(getattr(r, name), dtype=float).ravel() for r in rows])
        d = np.abs(np.diff(v, axis=0)).max(axis=1)
        # where the largest step is, halving the step again and again shrinks it: no jump
        # (k s^n with n < 1 is continuous with an infinite slope at s = 0: it shrinks like
        # 2^-n a halving, a jump would not shrink at all)
        i = int(np.argmax(d))
        lo, hi, vlo, vhi = fracs[i], fracs[i + 1], v[i], v[i + 1]
        for _ in range(6):
            mid = 0.5 * (lo + hi)
            vm = np.asarray(getattr(at(mid), name), dtype=float).ravel()
            if np.abs(vm - vlo).max() >= np.abs(vhi - vm).max():
                hi, vhi = mid, vm
            else:
                lo, vlo = mid, vm
        assert np.abs(vhi - vlo).max() < 0.2 * d[i], (name, d[i], np.abs(vhi - vlo).max())


def test_summary_says_which_wheels_are_in_the_air() -> None:
    res = lifted(frac=0.3)
    air = res.wheels_in_the_air
    assert air and air[-1] == res.track.road_wheels
    text = res.summary()
    assert "wheels in the air" in text and ", ".join(map(str, air)) in text
    assert "off-ground" in text or "leaves" in text
    assert "wheels in the air" not in lifted(frac=0.05).summary()


@pytest.mark.parametrize("terrain", ["sandy-loam", "clayey-soil", "dry-sand"])
def test_traction_at_any_hitch_height_and_slip_solves(terrain: str) -> None:
    """A pull at a high hitch unloads the front until its wheels leave the ground: the
    drawbar pull keeps coming (it saturates with slip) instead of the solve failing."""
    t = tp.paper_vehicle("I")
    ground = tp.terrain(terrain).replace(K=0.025)
    slips = np.array([0.0, 0.4, 0.8])
    for h in (0.0, 0.75, 1.5):
        tr = tp.traction(t, ground, slips, model="general", hitch_height=h)
        dp = np.asarray(tr.drawbar_pull)
        assert np.all(np.isfinite(dp)), (terrain, h, dp)
        assert dp[1] > dp[0] and dp[2] >= dp[1] - 1e-9 * abs(dp[1]), (terrain, h, dp)


def test_a_sweep_through_the_lift_off_keeps_its_warm_starts_on_every_path(tmp_path) -> None:
    """Along cg_offset through the last wheel's lift-off (n < 1): every point equals its
    cold solve, at a fraction of the cold solves' Newton iterations; streamed to Zarr and on
    Dask the same numbers, bit for bit."""
    import trackpressure.dask as tpd

    t = tp.paper_vehicle("I")
    terrain = tp.terrain("sandy-loam")
    cgs = np.linspace(0.0, 0.3, 41) * t.road_wheel_span
    k = terrain.k_for(t.track_width)
    sw = tp.sweep(t, k=k, n=terrain.n, cg_offset=cgs, model="general", threads=1)
    assert np.all(sw.status == tp.CONVERGED)
    lifted = sw.wheel_in_contact[:, -1] == 0
    assert 0 < lifted.sum() < len(cgs)
    cold = [tp.solve(t.replace(cg_offset=float(c)), terrain, model="general") for c in cgs]
    for i, r in enumerate(cold):
        assert sw.mmp[i] == pytest.approx(r.mmp, rel=1e-12)
        np.testing.assert_allclose(sw.wheel_sinkage[i], r.wheel_sinkage, rtol=1e-10, atol=1e-13)
        np.testing.assert_array_equal(sw.span_free_length[i] > 0, r.span_free_length > 0)
    # (the cold solves' iterations are Newton's own steps, each with its Jacobian, where the
    # sweep's are mostly chord steps from its line's last inverse: fewer, dearer ones)
    assert sw.iterations.sum() < 0.6 * sum(r.iterations for r in cold)
    streamed = tp.sweep(t, k=k, n=terrain.n, cg_offset=cgs, model="general", out=tmp_path / "l.zarr")
    for name in ("mmp", "wheel_in_contact", "span_free_length", "contact_length"):
        np.testing.assert_array_equal(streamed[name], getattr(sw, name))
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        on_dask = tpd.sweep(t, k, terrain.n, client=client, cg_offset=cgs, model="general")
        for name in ("mmp", "wheel_in_contact", "span_free_length"):
            np.testing.assert_array_equal(getattr(on_dask, name), getattr(sw, name))


def test_continuous_along_the_hitch_height_through_the_lift_off() -> None:
    t = tp.paper_vehicle("I").replace(cg_offset=0.1 * tp.paper_vehicle("I").road_wheel_span)
    ground = tp.terrain("sandy-loam").replace(K=0.025)

    def at(h: float) -> tuple[np.ndarray, bool]:
        tr = tp.traction(t, ground, 0.3, model="general", hitch_height=h)
        res = tr.pressure
        row = np.concatenate([[res.mmp, res.pitch_deg, float(np.ravel(tr.drawbar_pull)[0])], res.wheel_load])
        return row, bool(res.wheel_in_contact.all())

    hs = np.linspace(0.0, 1.5, 13)
    rows = [at(float(h)) for h in hs]
    assert rows[0][1] and not rows[-1][1], "the pull lifts the front within the sweep"
    v = np.array([r[0] for r in rows])
    d = np.abs(np.diff(v, axis=0)).max(axis=1)
    i = int(np.argmax(d))
    lo, hi, vlo, vhi = hs[i], hs[i + 1], v[i], v[i + 1]
    for _ in range(5):
        mid = 0.5 * (lo + hi)
        vm = at(mid)[0]
        if np.abs(vm - vlo).max() >= np.abs(vhi - vm).max():
            hi, vhi = mid, vm
        else:
            lo, vlo = mid, vm
    assert np.abs(vhi - vlo).max() < 0.2 * d[i], (d[i], np.abs(vhi - vlo).max())


def test_a_solve_from_a_nearby_design_is_the_cold_solve_through_the_lift_offs():
    # tp.solve(..., near=previous): each design of a line through two lift-offs started from
    # the one before (as the explorer's slider does) equals its cold solve
    base = tp.paper_vehicle("I")
    terrain = tp.terrain("sandy-loam")
    prev = None
    for cg in np.linspace(0.0, 1.3, 27):
        t = base.replace(cg_offset=float(cg))
        warm = tp.solve(t, terrain, model="general", near=prev)
        cold = tp.solve(t, terrain, model="general")
        assert warm.residual <= 1e-10
        assert warm.wheels_in_the_air == cold.wheels_in_the_air
        for name in ("sinkage", "mmp", "pitch_deg", "contact_end", "sprocket_tension"):
            assert getattr(warm, name) == pytest.approx(getattr(cold, name), rel=1e-9, abs=1e-12), (cg, name)
        np.testing.assert_allclose(warm.wheel_load, cold.wheel_load, rtol=1e-9, atol=1e-9)
        prev = warm
    assert prev.wheels_in_the_air == (6, 7)
    with pytest.raises(TypeError, match="near"):
        tp.solve(base, terrain, model="general", near="the last one")
    with pytest.raises(ValueError, match="near"):
        tp.solve(base, terrain, near=prev)


def soft_springs() -> tuple[tp.TrackSystem, tp.Terrain]:
    """Vehicle II at a fifth of its spring stiffness on lean clay: with the CG far toward the
    idler the first wheel's spring force falls through zero near 0.29 L."""
    base = tp.paper_vehicle("II")
    return base.replace(suspension_stiffness=0.2 * base.suspension_stiffness), tp.terrain("lean-clay")


def off_track_checks(res: tp.GeneralResult) -> None:
    """A wheel off the track, from the public outputs: it carries nothing, its spring is at
    zero force, it clears the track (the profile's nearest point to its centre is r plus its
    clearance away), and the track runs on beneath it without a kink (at the first wheel: in
    line with the run to the sprocket)."""
    t = res.track
    r = t.road_wheel_radius
    pr = res.profile(points_per_span=400)
    # the profile as a polyline, its end segments extended along the runs to the sprocket
    # and the tensioning wheel
    x, z = pr.x, pr.z
    ends = [
        (x[0], z[0], -1.0, math.radians(res.sprocket_angle_deg)),
        (x[-1], z[-1], 1.0, math.radians(res.idler_angle_deg)),
    ]
    for i in np.flatnonzero(~res.wheel_on_track):
        assert res.wheel_load[i] == 0.0
        assert res.wheel_clearance[i] >= 0.0
        cx, cz = res.wheel_positions[i], res.wheel_sinkage[i] - r
        keep = np.hypot(np.diff(x), np.diff(z)) > 0
        ax, az, bx, bz = x[:-1][keep], z[:-1][keep], x[1:][keep], z[1:][keep]
        u = np.clip(((cx - ax) * (bx - ax) + (cz - az) * (bz - az)) / ((bx - ax) ** 2 + (bz - az) ** 2), 0.0, 1.0)
        nearest = np.min(np.hypot(ax + u * (bx - ax) - cx, az + u * (bz - az) - cz))
        for x0, z0, side, angle in ends:
            # the run rises from the profile's end at its angle: the distance to its line
            dx, dz = side * math.cos(angle), -math.sin(angle)
            along = max((cx - x0) * dx + (cz - z0) * dz, 0.0)
            nearest = min(nearest, math.hypot(x0 + along * dx - cx, z0 + along * dz - cz))
        assert nearest == pytest.approx(r + res.wheel_clearance[i], rel=1e-9, abs=1e-9), (i, nearest)
        if i == 0:
            assert res.sprocket_angle_deg == pytest.approx(-res.span_left_angle_deg[0], rel=1e-9)
        elif i == t.road_wheels - 1:
            assert res.idler_angle_deg == pytest.approx(-res.span_right_angle_deg[-1], rel=1e-9)
        else:
            assert res.span_left_angle_deg[i] == pytest.approx(-res.span_right_angle_deg[i - 1], rel=1e-9)
    on = res.wheel_on_track
    assert np.all(res.wheel_clearance[on] == 0.0) and np.all(res.wheel_load[on] >= 0.0)


def test_a_wheel_leaves_the_track_and_the_solution_goes_on_on_every_path(tmp_path) -> None:
    """Soft springs, the CG far toward the idler: the first wheel's spring force falls to zero
    and the wheel leaves the track (it hangs at zero force, the track straight beneath it in
    line with the run to the sprocket). Every design solves, alone and in every sweep path,
    the same numbers; the wheel leaves where its force reaches zero; past it the balance of
    forces and moments holds from the profile, and each span is a solution of its equation."""
    import trackpressure.dask as tpd

    t, terrain = soft_springs()
    k = terrain.k_for(t.track_width)
    cgs = np.linspace(-0.2, -0.3, 41) * t.road_wheel_span
    sw = tp.sweep(t, k=k, n=terrain.n, cg_offset=cgs, model="general", threads=1)
    assert np.all(sw.status == tp.CONVERGED)
    on = sw.wheel_on_track[:, 0].astype(bool)
    assert on[0] and not on[-1] and np.all(sw.wheel_on_track[:, 1:] == 1)
    first = int(np.argmin(on))
    assert np.all(on[:first]) and not np.any(on[first:])
    # its force, extrapolated linearly from the last two designs on the track, is < 0 at the
    # first one off it
    w = sw.wheel_load[:, 0]
    assert w[first - 1] > 0.0 and w[first - 1] + (w[first - 1] - w[first - 2]) < 0.0
    assert np.all(w[first:] == 0.0)
    for i in (first - 1, first, len(cgs) - 1):
        cold = tp.solve(t.replace(cg_offset=float(cgs[i])), terrain, model="general")
        np.testing.assert_array_equal(cold.wheel_on_track, sw.wheel_on_track[i] == 1)
        np.testing.assert_allclose(sw.wheel_load[i], cold.wheel_load, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(sw.wheel_sinkage[i], cold.wheel_sinkage, rtol=1e-9, atol=1e-12)
        assert sw.mmp[i] == pytest.approx(cold.mmp, rel=1e-9)
        off_track_checks(cold)
    res = tp.solve(t.replace(cg_offset=float(cgs[-1])), terrain, model="general")
    assert res.wheels_off_the_track == (1,) and "wheels off the track" in res.summary()
    from trackpressure._sideview import side_view

    assert "(1 off the track)" in side_view(res).title
    pr = res.profile(points_per_span=200000)
    load = 2 * t.track_width * np.trapezoid(pr.p, pr.x)
    assert abs(load / t.weight - 1) < 1e-6
    x_g = t.road_wheel_span / 2 - t.cg_offset - float(cgs[-1])
    moment = 2 * t.track_width * np.trapezoid(pr.p * (pr.x - x_g), pr.x)
    assert abs(moment) < 1e-6 * t.weight * t.road_wheel_span
    streamed = tp.sweep(t, k=k, n=terrain.n, cg_offset=cgs, model="general", out=tmp_path / "w.zarr")
    for name in ("status", "wheel_on_track", "wheel_load", "mmp"):
        np.testing.assert_array_equal(np.asarray(streamed[name]), getattr(sw, name))
    # back the other way the wheel rejoins the track where it left it
    back = tp.sweep(t, k=k, n=terrain.n, cg_offset=cgs[::-1], model="general", threads=1)
    np.testing.assert_array_equal(back.wheel_on_track[::-1], sw.wheel_on_track)
    np.testing.assert_allclose(back.wheel_load[::-1], sw.wheel_load, rtol=1e-9, atol=1e-9)
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        on_dask = tpd.sweep(t, k, terrain.n, client=client, cg_offset=cgs, model="general")
        for name in ("status", "wheel_on_track", "wheel_load", "mmp"):
            np.testing.assert_array_equal(getattr(on_dask, name), getattr(sw, name))
    # the static solve under the terrain's memory does not include a wheel off the track
    with pytest.raises(tp.OutsideModelError, match="wheel_leaves_track"):
        tp.solve(
            t.replace(cg_offset=float(cgs[-1])),
            terrain.replace(k0=0.0, Au=5e5),
            model="general",
            travel="sprocket-first",
        )


def test_continuous_where_a_wheel_leaves_the_track() -> None:
    """Every output passes the point where the first wheel leaves the track without a jump:
    halving the step around it eight times shrinks every change like the step (a kink, not a
    jump) — the off-track formulation (the run from the sprocket through a point beneath the
    wheel, its length and the pitch's chord read there) meets the on-track one exactly."""
    t, terrain = soft_springs()
    big_l = t.road_wheel_span

    def at(f: float) -> np.ndarray:
        r = tp.solve(t.replace(cg_offset=f * big_l), terrain, model="general")
        scalars = [
            r.mmp,
            r.pitch_deg,
            r.heave,
            r.sprocket_tension,
            r.idler_tension,
            r.length_gain,
            r.tensioner_compression,
            r.sprocket_angle_deg,
            r.contact_length,
        ]
        return np.concatenate([scalars, r.wheel_load, r.wheel_sinkage, r.spring_compression, r.wheel_max_pressure])

    def on(f: float) -> bool:
        return bool(tp.solve(t.replace(cg_offset=f * big_l), terrain, model="general").wheel_on_track[0])

    lo, hi = -0.28, -0.30
    assert on(lo) and not on(hi)
    v_lo, v_hi = at(lo), at(hi)
    d0 = np.abs(v_hi - v_lo)
    for _ in range(8):
        mid = 0.5 * (lo + hi)
        if on(mid):
            lo = mid
        else:
            hi = mid
    d = np.abs(at(hi) - at(lo))
    assert np.all(d <= 0.02 * d0 + 1e-12), np.max(d / np.maximum(d0, 1e-300))


def test_sensitivities_with_a_wheel_off_the_track() -> None:
    """The derivatives of a design whose first wheel is off the track are those of its own
    state (the perturbed solves keep the wheel off): against five-point differences of
    cold solves."""
    t, terrain = soft_springs()
    cg = -0.3 * t.road_wheel_span
    base = t.replace(cg_offset=cg)
    s = tp.sensitivity(base, terrain, model="general")

    def five_point(f, x, h):
        return (-f(x + 2 * h) + 8 * f(x + h) - 8 * f(x - h) + f(x - 2 * h)) / (12 * h)

    def out(name, c):
        res = tp.solve(t.replace(cg_offset=c), terrain, model="general")
        assert not res.wheel_on_track[0]
        return getattr(res, name)

    for output in ("mmp", "pitch_deg", "sinkage"):
        d = five_point(lambda c, o=output: out(o, c), cg, 1e-3)
        assert s.d(output, "cg_offset") == pytest.approx(d, rel=1e-5), output
