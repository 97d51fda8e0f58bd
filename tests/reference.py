"""An independent, deliberately straightforward SciPy implementation of the model (docs/model.md).

It shares no code with the Rust core: the unknowns are the paper's own (s, phi_c, z_m),
the improper integrals go through ``scipy.integrate.quad`` with its algebraic weight
(split at geometric points so the boundary layer near z_m is resolved), the exact
geometry (22, 23, 31, 32) is solved by ``scipy.optimize.fsolve`` as it stands, and the
three remaining equations (18, 38, 45) by ``scipy.optimize.root``.

It is slow (milliseconds to seconds a solve) and is used in two places: the test suite,
as an independent cross-check of the Rust solver on a few points, and
``benches/bench_scipy.py``, as the baseline the speed targets are measured against.
Only the regime z_m > 0 is covered (plus, for n < 1, the lift-off regime with x0 > 0
through ``liftoff=True``).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import mpmath
import numpy as np
from scipy import integrate, optimize


@dataclass
class Params:
    W: float
    b: float
    L: float
    r: float
    N: int
    alpha0: float  # rad
    beta0: float  # rad
    a0: float
    rs: float
    rt: float
    ks: float
    kt: float
    rho: float
    m: int
    T0: float
    spans: tuple[float, ...] | None = None


def params_from_track(track) -> Params:
    """Build from a ``trackpressure.TrackSystem`` (duck-typed, only attribute reads)."""
    return Params(
        W=track.weight,
        b=track.track_width,
        L=track.road_wheel_span,
        r=track.road_wheel_radius,
        N=track.road_wheels,
        alpha0=math.radians(track.sprocket_angle_deg),
        beta0=math.radians(track.idler_angle_deg),
        a0=track.idler_height,
        rs=track.sprocket_radius,
        rt=track.idler_radius,
        ks=track.suspension_stiffness,
        kt=track.tensioner_stiffness,
        rho=track.track_weight,
        m=track.rollers,
        T0=track.initial_tension,
        spans=None if track.upper_spans is None else tuple(track.upper_spans),
    )


def c_fn(p: Params, a, beta):
    return (a + (p.r - p.rt) / math.cos(beta)) / math.tan(beta)


def e_fn(p: Params, d, alpha):
    return (d + (p.r - p.rs) / math.cos(alpha)) / math.tan(alpha)


def AE(p: Params, a, beta):
    return (a + (p.r - p.rt) * math.cos(beta)) / math.sin(beta) + p.r * beta + p.rt * (math.pi - beta)


def FJ(p: Params, d, alpha):
    return (d + (p.r - p.rs) * math.cos(alpha)) / math.sin(alpha) + p.r * alpha + p.rs * (math.pi - alpha)


def spans(p: Params):
    if p.spans is not None:
        return np.array(p.spans, dtype=float)
    d0 = p.a0 + p.rt - p.rs
    total = p.L + c_fn(p, p.a0, p.beta0) + e_fn(p, d0, p.alpha0)
    return np.full(p.m + 1, total / (p.m + 1))


def EF(p: Params, T, lam):
    if p.rho == 0:
        return float(np.sum(lam))
    return float(np.sum(2 * p.b * T / p.rho * np.sinh(p.rho * lam / (2 * p.b * T))))


def geometry_exact(p: Params, T0s):
    """Solve (22, 23, 31, 32) for (da, dc, alpha, beta) on the branch that the hard-ground
    state (T0s = T0) continues into: each of (31), (32) is a tangent to two circles with two
    roots in the angle, told apart by the sign of d(c)/d(beta) and d(e)/d(alpha); fsolve
    from hard ground, and where it lands on the other root, a continuation in T0s."""
    d0 = p.a0 + p.rt - p.rs
    c0 = c_fn(p, p.a0, p.beta0)
    e0 = e_fn(p, d0, p.alpha0)
    S0 = math.sin(p.alpha0) + math.sin(p.beta0)
    C0 = 1 + math.cos(p.beta0)
    iks = 0.0 if math.isinf(p.ks) else 1.0 / p.ks
    ikt = 0.0 if math.isinf(p.kt) else 1.0 / p.kt

    def eqs(x, T):
        da, dc, al, be = x
        return [
            da - iks * p.b * (T * (math.sin(al) + math.sin(be)) - p.T0 * S0),
            dc - ikt * p.b * (T * (1 + math.cos(be)) - p.T0 * C0),
            dc - (c0 - c_fn(p, p.a0 - da, be)),
            e_fn(p, d0 - da, al) - e0,
        ]

    def branch(x):
        da, _, al, be = x
        return (d0 - da + (p.r - p.rs) * math.cos(al) > 0, p.a0 - da + (p.r - p.rt) * math.cos(be) > 0)

    hard = [0.0, 0.0, p.alpha0, p.beta0]
    want = branch(hard)

    def solve_at(T, start):
        x, _info, ier, msg = optimize.fsolve(eqs, start, args=(T,), full_output=True, xtol=1e-14)
        ok = max(abs(v) for v in eqs(x, T)) <= 1e-12 and 0 < x[2] < math.pi / 2 and 0 < x[3] < math.pi / 2
        return x, ok and branch(x) == want

    x, ok = solve_at(T0s, hard)
    if not ok:
        x = np.array(hard)
        for T in np.linspace(p.T0, T0s, 65)[1:]:
            x, ok = solve_at(T, x)
            if not ok:
                raise RuntimeError(f"geometry: no solution on the hard-ground branch at T0s={T}")
    return x


def _split_points(zm, zc):
    """Geometric split points above z_m, so quad sees the boundary layer at z - z_m ~ z_m."""
    pts = [zm]
    if zm > 0:
        d = zm
        while zm + d < zc:
            pts.append(zm + d)
            d *= 4.0
    pts.append(zc)
    return pts


def shape_integrals(zm, zc, n, A):
    """Return (int F dz, int (sqrt(1 + A^2 F^2) - A F) dz) over (z_m, z_c),
    F = (z^(n+1) - z_m^(n+1))^-1/2: the horizontal extent of the track on the terrain is
    A times the first, and the second is how much longer the track is than that extent
    (written as 1 / (sqrt(1 + A^2 F^2) + A F), so nothing cancels)."""

    def log_p(z):
        """ln P, P = z^(n+1) - z_m^(n+1): without cancellation next to z_m, and without the
        underflow of z_m^(n+1) where z_m is tiny (1e-172 m on firm ground at n just below 1,
        where q^((1-n)/2) is still ~1e-3)."""
        if zm == 0:
            return (n + 1) * math.log(z)
        if z >= 2 * zm:
            return (n + 1) * math.log(z) + math.log(-math.expm1((n + 1) * math.log(zm / z)))
        return (n + 1) * math.log(zm) + math.log(math.expm1((n + 1) * math.log1p((z - zm) / zm)))

    def inv_sqrt_p(z):
        return math.exp(-0.5 * log_p(z))

    def excess(z):
        if z <= zm:
            return 0.0
        af = A * inv_sqrt_p(z)
        if math.isinf(af):
            return 0.0
        return 1.0 / (math.sqrt(1 + af * af) + af)

    opts = dict(epsabs=0, epsrel=1e-13, limit=200)
    if zm == 0:
        # track on the surface (n < 1): F = z^(-(n+1)/2); in u = z^((1-n)/2) the first
        # integral is 2/(1-n) du (exact), the second smooth
        e = (1 - n) / 2
        i_f = zc**e / e
        i_ex = integrate.quad(lambda u: excess(u ** (1 / e)) * u ** (1 / e - 1) / e, 0.0, zc**e, **opts)[0]
        return i_f, i_ex

    g0 = 1.0 / math.sqrt((n + 1) * zm**n)

    def g(z):  # F sqrt(z - z_m), finite at z_m
        return math.exp(0.5 * (math.log(z - zm) - log_p(z))) if z > zm else g0

    pts = _split_points(zm, zc)
    i_f = 0.0
    i_ex = 0.0
    for j, (lo, hi) in enumerate(itertools.pairwise(pts)):
        if j == 0:
            # weight (z - z_m)^(-1/2) handled exactly by QAWS
            i_f += integrate.quad(g, lo, hi, weight="alg", wvar=(-0.5, 0.0), **opts)[0]
        else:
            i_f += integrate.quad(inv_sqrt_p, lo, hi, **opts)[0]
        i_ex += integrate.quad(excess, lo, hi, **opts)[0]
    return i_f, i_ex


def wheel_integral(r, s, n, phi_end, phi_s):
    """int_0^phi_end (r cos(phi) - r + s)^n cos(phi) dphi, with the endpoint zero at phi_s handled by QAWS."""

    def f(ph):
        return (r * math.cos(ph) - r + s) ** n * math.cos(ph)

    if phi_end < phi_s - 1e-12 or s >= r:
        return integrate.quad(f, 0.0, phi_end, epsabs=0, epsrel=1e-13, limit=200)[0]

    def g(ph):
        d = phi_s - ph
        if d <= 0:
            return (r * math.sin(phi_s)) ** n * math.cos(phi_s)
        return ((r * math.cos(ph) - r + s) / d) ** n * math.cos(ph)

    return integrate.quad(g, 0.0, phi_s, weight="alg", wvar=(0.0, n), epsabs=0, epsrel=1e-13, limit=200)[0]


def take_up(p: Params, T0s, geometry=geometry_exact):
    """Shortening dAE + dFJ + dEF of the track outside the wheel span at span tension T0s.

    The lengths are differences of metre-long lengths that can be nanometres apart (firm
    ground, stiff springs), so they are worked out in 40-digit arithmetic (mpmath) from the
    double-precision geometry state."""
    da, dc, al, be = (mpmath.mpf(float(v)) for v in geometry(p, T0s))
    with mpmath.workdps(40):
        m = mpmath.mpf
        a0, rt, rs, r = m(p.a0), m(p.rt), m(p.rs), m(p.r)
        alpha0, beta0 = m(p.alpha0), m(p.beta0)

        def ae(a, beta):
            return (a + (r - rt) * mpmath.cos(beta)) / mpmath.sin(beta) + r * beta + rt * (mpmath.pi - beta)

        def fj(d, alpha):
            return (d + (r - rs) * mpmath.cos(alpha)) / mpmath.sin(alpha) + r * alpha + rs * (mpmath.pi - alpha)

        def ef(T, lam):
            if p.rho == 0:
                return sum(lam)
            c = 2 * m(p.b) * T / m(p.rho)
            return sum(c * mpmath.sinh(x / c) for x in lam)

        d0 = a0 + rt - rs
        lam = [m(float(x)) for x in spans(p)]
        lam_s = lam[:-1] + [lam[-1] - dc]
        u = ae(a0, beta0) - ae(a0 - da, be) + fj(d0, alpha0) - fj(d0 - da, al)
        u += ef(m(p.T0), lam) - ef(m(float(T0s)), lam_s)
        return float(u)


def relative_residuals(p: Params, k, n, s, phic, zm, geometry=geometry_exact, x0=0.0):
    """Residuals of (18), (38), (45), each relative to the size of what it balances.

    (18) relative to l and (45) to W, as in :func:`residuals`; (38) relative to the larger
    of the length gain and T0s |d(take-up)/dT0s| (the take-up's change for a relative
    change of the tension of one: so the residual is the relative change of T0s that
    would close the length balance, and it does not blow up where T0s is close to T0).
    """
    res, out = residuals(p, k, n, s, phic, zm, geometry=geometry, x0=x0)
    T0s = out["T0s"]
    h = 1e-4 * T0s
    slope = (take_up(p, T0s + h, geometry) - take_up(p, T0s - h, geometry)) / (2 * h)
    gain = out["length_gain"]
    scale = max(abs(gain), abs(T0s * slope))
    rel = np.array([res[0], res[1] * p.L / scale if scale > 0 else math.inf, res[2]])
    return rel, out


def residuals(p: Params, k, n, s, phic, zm, geometry=geometry_exact, x0=0.0):
    l = p.L / (2 * (p.N - 1))
    zc = p.r * math.cos(phic) - p.r + s
    H = 2 * k * (zc ** (n + 1) - zm ** (n + 1)) / ((n + 1) * math.tan(phic) ** 2)
    A = math.sqrt((n + 1) * H / (2 * k))
    i_f, i_ex = shape_integrals(zm, zc, n, A)
    res18 = (l - p.r * math.sin(phic) - x0 - A * i_f) / l
    T0s = H / math.cos(phic)
    da, dc, al, be = geometry(p, T0s)
    # the loaded lower run is longer than L by the excess of the terrain parts over their
    # horizontal extent and of the wrapped arcs over their chords (given (18))
    with mpmath.workdps(40):  # phi - sin(phi) without cancellation at small angles
        arc_excess = float(mpmath.mpf(phic) - mpmath.sin(mpmath.mpf(phic)))
    dL = 2 * (p.N - 1) * (i_ex + p.r * arc_excess)
    res38 = (dL - take_up(p, T0s, geometry)) / p.L
    phis = math.acos(1 - s / p.r) if s < p.r else math.pi / 2
    R1 = p.b * H * math.tan(phic)
    R2 = p.b * k * p.r * wheel_integral(p.r, s, n, phic, phis)
    R3 = p.b * k * p.r * wheel_integral(p.r, s, n, phis, phis)
    res45 = (4 * ((p.N - 1) * (R1 + R2) + R3) - p.W) / p.W
    out = {
        "s": s,
        "phi_c": phic,
        "z_m": zm,
        "z_c": zc,
        "H": H,
        "T0s": T0s,
        "da": da,
        "dc": dc,
        "alpha": al,
        "beta": be,
        "R1": R1,
        "R2": R2,
        "R3": R3,
        "x0": x0,
        "length_gain": dL,
    }
    return np.array([res18, res38, res45]), out


def solve(p: Params, k, n, guess, liftoff=False):
    """Solve (18, 38, 45). guess = (s, phi_c, z_m) or, with liftoff, (s, phi_c, x0).

    Unknowns are passed as (log s, logit(phi_c / phi_s), logit(z_m / z_c)) (or x0 / l) to keep
    iterates physical.
    """
    l = p.L / (2 * (p.N - 1))
    s0, ph0, third = guess

    def unpack(y):
        s = math.exp(y[0])
        phis = math.acos(1 - s / p.r) if s < p.r else math.pi / 2
        phic = phis / (1 + math.exp(-y[1]))
        return s, phic, y[2]

    phis0 = math.acos(1 - s0 / p.r) if s0 < p.r else math.pi / 2
    t0 = ph0 / phis0
    zc0 = p.r * math.cos(ph0) - p.r + s0
    y0 = [math.log(s0), math.log(t0 / (1 - t0)), third / l if liftoff else math.log(third / (zc0 - third))]

    def zm_of(s, phic, v):
        zc = p.r * math.cos(phic) - p.r + s
        return zc / (1 + math.exp(-v))

    def fun(y):
        s, phic, v = unpack(y)
        if liftoff:
            return residuals(p, k, n, s, phic, 0.0, x0=v * l)[0]
        return residuals(p, k, n, s, phic, zm_of(s, phic, v))[0]

    sol = optimize.root(fun, y0, method="hybr", options={"xtol": 1e-13})
    s, phic, v = unpack(sol.x)
    if liftoff:
        res, out = residuals(p, k, n, s, phic, 0.0, x0=v * l)
    else:
        res, out = residuals(p, k, n, s, phic, zm_of(s, phic, v))
    out["residual"] = float(np.max(np.abs(res)))
    out["success"] = bool(sol.success) and out["residual"] < 1e-9
    return out
