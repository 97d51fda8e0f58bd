"""Cross-checks against evaluations that share no code with the Rust core: the SciPy
reference of tests/reference.py, ODE integration of the track shape, quadrature of the
pressure over the whole contact, and the track length."""

import math

import numpy as np
import pytest
from scipy import integrate

import reference as ref
import trackpressure as tp

# (vehicle, k, n): soft and firm, n below, at and above 1, z_m/z_c tiny, lift-off
POINTS = [
    ("I", 350.0, 1.0),
    ("II", 8500.0, 1.0),
    ("III", 2000.0, 0.7),
    ("IV", 900.0, 1.6),
    ("V", 5000.0, 1.1),
    ("I", 20000.0, 0.5),  # lift-off
    ("II", 60000.0, 1.0),  # z_m / z_c ~ 1e-8
    ("V", 3.0e7, 2.0),
]


def _solve(name, k, n, geometry="exact"):
    return tp.solve(tp.paper_vehicle(name), tp.Terrain(k=k, n=n), geometry=geometry)


@pytest.mark.parametrize("name,k,n", POINTS)
def test_residuals_of_reference_vanish_at_solution(name, k, n):
    """The solution plugged into the independently coded equations 18-23, 31, 32, 38, 45."""
    r = _solve(name, k, n)
    p = ref.params_from_track(r.track)
    res, out = ref.residuals(
        p, k, n, r.sinkage, math.radians(r.junction_angle_deg), r.min_sinkage, x0=r.liftoff_half_length
    )
    assert np.max(np.abs(res)) < 1e-9, res
    # suspension state from the reference's own fsolve of (22, 23, 31, 32)
    assert out["T0s"] == pytest.approx(r.track_tension, rel=1e-12)
    assert out["da"] == pytest.approx(r.suspension_compression, rel=1e-8, abs=1e-13)
    assert out["dc"] == pytest.approx(r.tensioner_compression, rel=1e-8, abs=1e-13)
    assert math.degrees(out["alpha"]) == pytest.approx(r.sprocket_angle_deg, rel=1e-10)
    assert math.degrees(out["beta"]) == pytest.approx(r.idler_angle_deg, rel=1e-10)
    assert out["z_c"] == pytest.approx(r.junction_sinkage, rel=1e-10)
    assert out["H"] == pytest.approx(r.horizontal_tension, rel=1e-10)


@pytest.mark.parametrize("name,k,n", POINTS)
def test_reference_solver_finds_same_root(name, k, n):
    """SciPy's root finder, started 5-10 % away, lands on the same solution: every quantity
    agrees to 1e-9 (in practice ~1e-13), including the lift-off and z_m/z_c ~ 1e-8 points."""
    r = _solve(name, k, n)
    p = ref.params_from_track(r.track)
    phic = math.radians(r.junction_angle_deg)
    if r.liftoff_half_length > 0:
        out = ref.solve(p, k, n, (r.sinkage * 1.05, phic * 0.95, r.liftoff_half_length * 0.9), liftoff=True)
        assert out["x0"] == pytest.approx(r.liftoff_half_length, rel=1e-9)
    else:
        out = ref.solve(p, k, n, (r.sinkage * 1.07, phic * 0.93, r.min_sinkage * 0.9))
        assert out["z_m"] == pytest.approx(r.min_sinkage, rel=1e-9)
    assert out["success"], out
    assert out["s"] == pytest.approx(r.sinkage, rel=1e-9)
    assert out["z_c"] == pytest.approx(r.junction_sinkage, rel=1e-9)
    assert out["H"] == pytest.approx(r.horizontal_tension, rel=1e-9)
    assert out["T0s"] == pytest.approx(r.track_tension, rel=1e-9)
    assert out["da"] == pytest.approx(r.suspension_compression, rel=1e-9)
    assert math.degrees(out["beta"]) == pytest.approx(r.idler_angle_deg, rel=1e-9)


def _shape_ode(r, k, n):
    """Integrate H z'' = k z^n from mid-span (z_m, 0) to x_c; also arc length and ∫ p dx."""
    H = r.horizontal_tension
    x0 = r.liftoff_half_length

    def rhs(x, y):
        z, dz = y[0], y[1]
        zz = max(z, 0.0)
        return [dz, k * zz**n / H, math.sqrt(1 + dz * dz), k * zz**n]

    if x0 > 0:
        # start just past x0 on the closed form (the ODE is not unique at z = 0 for n < 1)
        c = (1 - n) / 2 * math.sqrt(2 * k / ((n + 1) * H))
        e = 2 / (1 - n)
        xs = x0 + 1e-2 * (r.junction_x - x0)
        z0 = (c * (xs - x0)) ** e
        dz0 = e * c * (c * (xs - x0)) ** (e - 1)

        def zf(x):
            return (c * (x - x0)) ** e

        def dzf(x):
            return e * c * (c * (x - x0)) ** (e - 1)

        arc0 = integrate.quad(lambda x: math.sqrt(1 + dzf(x) ** 2), x0, xs, epsabs=0, epsrel=1e-13)[0]
        p0 = integrate.quad(lambda x: k * zf(x) ** n, x0, xs, epsabs=0, epsrel=1e-13)[0]
        y0 = [z0, dz0, x0 + arc0, p0]  # the flat part carries no pressure
        lo = xs
    else:
        y0 = [r.min_sinkage, 0.0, 0.0, 0.0]
        lo = 0.0
    sol = integrate.solve_ivp(rhs, (lo, r.junction_x), y0, rtol=1e-12, atol=1e-18, method="DOP853")
    return sol.y[:, -1]


@pytest.mark.parametrize("name,k,n", POINTS)
def test_track_shape_ode_reaches_junction(name, k, n):
    r = _solve(name, k, n)
    z, dz, _, _ = _shape_ode(r, k, n)
    assert z == pytest.approx(r.junction_sinkage, rel=1e-7)
    assert dz == pytest.approx(math.tan(math.radians(r.junction_angle_deg)), rel=1e-7)


def _wheel_pressure_integral(s, rr, k, n, x_from, x_to):
    """∫ k z^n dx along a road wheel, x measured from the wheel axis (z = s - r + sqrt(r² - x²))."""

    def f(x):
        return k * max(s - rr + math.sqrt(rr * rr - x * x), 0.0) ** n

    return integrate.quad(f, x_from, x_to, epsabs=0, epsrel=1e-12, limit=200)[0]


@pytest.mark.parametrize("name,k,n", POINTS)
def test_pressure_integrates_to_weight(name, k, n):
    r = _solve(name, k, n)
    t = r.track
    rr = t.road_wheel_radius
    l = t.road_wheel_span / (2 * (t.road_wheels - 1))
    _, _, _, p1 = _shape_ode(r, k, n)  # ∫_0^{x_c} p dx between wheels (flat part carries 0)
    p2 = _wheel_pressure_integral(r.sinkage, rr, k, n, 0.0, l - r.junction_x)
    x_s = rr * math.sin(math.radians(r.outer_contact_angle_deg))
    p3 = _wheel_pressure_integral(r.sinkage, rr, k, n, 0.0, x_s)
    total = 2 * t.track_width * (2 * (t.road_wheels - 1) * (p1 + p2) + 2 * p3)
    assert total == pytest.approx(t.weight, rel=1e-7)
    # and the reactions the solver reports add up the same way (eq. 44)
    assert 4 * ((t.road_wheels - 1) * (r.R1 + r.R2) + r.R3) == pytest.approx(t.weight, rel=1e-11)
    assert r.R1 == pytest.approx(t.track_width * p1, rel=1e-7)


@pytest.mark.parametrize("name,k,n", POINTS)
def test_track_length_is_conserved(name, k, n):
    """Loaded track between the end-wheel axes (ODE arc length + wheel arcs) grows by
    exactly what the rest of the loop (AE, FJ, EF from reference.py) gives up."""
    r = _solve(name, k, n)
    t = r.track
    p = ref.params_from_track(t)
    _, _, arc, _ = _shape_ode(r, k, n)
    phic = math.radians(r.junction_angle_deg)
    l = t.road_wheel_span / (2 * (t.road_wheels - 1))
    loaded = 2 * (t.road_wheels - 1) * (arc + t.road_wheel_radius * phic)  # arc includes x0
    gain = loaded - t.road_wheel_span
    alpha, beta = math.radians(r.sprocket_angle_deg), math.radians(r.idler_angle_deg)
    da, dc = r.suspension_compression, r.tensioner_compression
    d0 = p.a0 + p.rt - p.rs
    lam = ref.spans(p)
    lam_s = lam.copy()
    lam_s[-1] -= dc
    take_up = (
        ref.AE(p, p.a0, p.beta0)
        - ref.AE(p, p.a0 - da, beta)
        + ref.FJ(p, d0, p.alpha0)
        - ref.FJ(p, d0 - da, alpha)
        + ref.EF(p, p.T0, lam)
        - ref.EF(p, r.track_tension, lam_s)
    )
    assert gain > 0
    assert gain == pytest.approx(take_up, rel=1e-7)
    assert r.length_gain == pytest.approx(gain, rel=1e-7)
    assert l > r.junction_x


def test_exact_and_linearized_agree_to_about_one_percent():
    for name in tp.PAPER_VEHICLES:
        for k in (350.0, 2000.0, 8500.0):
            a = _solve(name, k, 1.0)
            b = _solve(name, k, 1.0, "linearized")
            assert a.mmp == pytest.approx(b.mmp, rel=0.015)
            assert a.sprocket_angle_deg != b.sprocket_angle_deg
