"""Pressure profiles over the whole contact, and their pictures."""

import math

import numpy as np
import pytest
from scipy import integrate

import trackpressure as tp

CASES = [("I", 350.0, 1.0), ("II", 8500.0, 1.0), ("III", 2000.0, 0.7), ("IV", 20000.0, 0.5), ("V", 900.0, 1.6)]


def _solve(name, k, n):
    return tp.solve(tp.paper_vehicle(name), tp.Terrain(k=k, n=n))


@pytest.mark.parametrize("name,k,n", CASES)
def test_landmarks_exact(name, k, n):
    r = _solve(name, k, n)
    t = r.track
    pr = r.profile(points_per_span=300)
    assert np.all(np.diff(pr.x) >= 0)
    l = t.road_wheel_span / (2 * (t.road_wheels - 1))
    for i in range(t.road_wheels):
        at = np.isclose(pr.x, 2 * l * i, rtol=0, atol=1e-12)
        assert at.any()
        assert np.all(pr.p[at] == r.mmp)
    for i in range(t.road_wheels - 1):
        at = np.isclose(pr.x, 2 * l * i + l, rtol=0, atol=1e-12)
        assert at.any()
        assert np.allclose(pr.p[at], k * r.min_sinkage**n, rtol=1e-14, atol=0)
    # the ends of the contact are on the surface, and at the extent reported
    x0, x1 = r.contact_extent
    assert pr.x[0] == pytest.approx(x0) and pr.x[-1] == pytest.approx(x1)
    if r.sinkage < t.road_wheel_radius:
        assert pr.z[0] == 0 and pr.z[-1] == 0
    # continuous at the junctions: the points either side of each terrain/wheel change agree
    change = np.nonzero(np.diff(pr.segment.astype(int)) != 0)[0]
    for j in change:
        assert pr.z[j] == pytest.approx(pr.z[j + 1], rel=1e-9, abs=1e-15)
    assert set(np.unique(pr.segment)) <= {0, 1, 2, 3}
    assert (3 in pr.segment) == (r.liftoff_half_length > 0)


@pytest.mark.parametrize("name,k,n", CASES)
def test_profile_sinkage_matches_pointwise_evaluation(name, k, n):
    r = _solve(name, k, n)
    pr = r.profile(points_per_span=100)
    assert np.allclose(r.sinkage_at(pr.x), pr.z, rtol=1e-9, atol=1e-15)
    # atol: at the ends z ~ 1e-17 m from rounding of x gives p ~ 1e-8 kN/m² for n < 1
    assert np.allclose(r.pressure_at(pr.x), pr.p, rtol=1e-9, atol=1e-6)


@pytest.mark.parametrize("name,k,n", CASES)
def test_pressure_integral_over_contact_is_weight(name, k, n):
    """∫ p dx over the contact, times 2b (two tracks), equals W — adaptive quadrature of
    the profile with breakpoints at the landmarks."""
    r = _solve(name, k, n)
    t = r.track
    l = t.road_wheel_span / (2 * (t.road_wheels - 1))
    x0, x1 = r.contact_extent
    br = [x0, 0.0]
    for i in range(t.road_wheels - 1):
        a = 2 * l * i
        br += [a + l - r.junction_x, a + l - r.liftoff_half_length, a + l, a + l + r.liftoff_half_length]
        br += [a + l + r.junction_x, a + 2 * l]
    br.append(x1)
    br = sorted(set(br))
    total = 0.0
    for a, b in zip(br[:-1], br[1:]):
        if b > a:
            total += integrate.quad(
                lambda x: float(r.pressure_at(np.array([x]))[0]), a, b, epsabs=0, epsrel=1e-12, limit=200
            )[0]
    assert 2 * t.track_width * total == pytest.approx(t.weight, rel=1e-9)


def test_sampled_profile_integrates_to_weight_n1():
    """With an integer n the sampled points themselves integrate (Simpson per segment) to W."""
    r = _solve("II", 2000.0, 1.0)
    pr = r.profile(points_per_span=4001)
    seg = pr.segment.astype(int)
    cuts = np.nonzero(np.diff(seg) != 0)[0] + 1
    total = 0.0
    for xs, ps in zip(np.split(pr.x, cuts), np.split(pr.p, cuts)):
        # drop duplicated points where halves meet (zero-width pieces)
        keep = np.concatenate([[True], np.diff(xs) > 0])
        xs, ps = xs[keep], ps[keep]
        if len(xs) > 2:
            total += integrate.simpson(ps, x=xs)
        elif len(xs) == 2:
            total += np.trapezoid(ps, xs)
    assert 2 * r.track.track_width * total == pytest.approx(r.track.weight, rel=1e-6)


def test_profile_size_and_argument_check():
    r = _solve("I", 2000.0, 1.3)
    pr = r.profile(points_per_span=2000)
    assert len(pr.x) > 2000 * (r.track.road_wheels - 1)
    with pytest.raises(ValueError, match="points_per_span"):
        r.profile(points_per_span=2)


def test_liftoff_flat_part_has_zero_pressure():
    r = _solve("I", 20000.0, 0.5)
    pr = r.profile(200)
    flat = pr.segment == 3
    assert flat.any() and np.all(pr.p[flat] == 0)
    # the flat part is centred on each mid-span, half-length x0
    l = r.track.road_wheel_span / (2 * (r.track.road_wheels - 1))
    d = np.abs(((pr.x[flat] - l) + l) % (2 * l) - l)
    assert np.all(d <= r.liftoff_half_length * (1 + 1e-12))
    assert math.isclose(d.max(), r.liftoff_half_length, rel_tol=1e-12)
