"""What a side view draws, in metres, for any drawing library: the geometry of the loaded
track system (wheels, sprocket, tensioning wheel, rollers, the track around them, hull,
CG, belly, terrain, the pressure under the track with its scale). ``trackpressure.plot``
draws it with matplotlib, the explorer with Bokeh: one picture, two renderers."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import invalid

#: the unit of pressure on every picture
PRESSURE_UNIT = "kN/m²"

_SUPERSCRIPT = str.maketrans("0123456789+-()n", "⁰¹²³⁴⁵⁶⁷⁸⁹⁺⁻⁽⁾ⁿ")


def stiffness_unit(n: float | None = None) -> str:
    """The unit of k in p = k z^n, written as on every picture: kN/m³ for n = 1, kN/mⁿ⁺² for
    an unspecified n, a mathtext superscript for a fractional exponent."""
    if n is None:
        return "kN/m" + "(n+2)".translate(_SUPERSCRIPT)
    power = f"{n + 2:g}"
    if power.lstrip("-").isdigit():
        return "kN/m" + power.translate(_SUPERSCRIPT)
    return f"kN/m$^{{{power}}}$"


#: how each role is drawn: line or edge colour, fill colour, line width, dashed, opacity
STYLES: dict[str, dict[str, Any]] = {
    "terrain": {"fill": "#d9c9a3", "alpha": 0.5},
    "surface": {"color": "#8a6d3b", "width": 1.2},
    "track": {"color": "#000000", "width": 2.2},
    "road wheel": {"color": "#333333", "fill": "#e8e8e8", "width": 1.2},
    "wheel in the air": {"color": "#333333", "fill": "#e8e8e8", "width": 1.2, "dash": True},
    "sprocket": {"color": "#7a2e0e", "fill": "#f3d9cf", "width": 1.2},
    "tensioning wheel": {"color": "#1f4e79", "fill": "#cfe0f3", "width": 1.2},
    "roller": {"color": "#000000", "fill": "#bbbbbb", "width": 1.0},
    "axle": {"color": "#000000"},
    "hull": {"color": "#ff7f0e", "width": 2.0},
    "CG": {"color": "#d62728"},
    "belly": {"color": "#9467bd", "width": 2.0},
    "belly imprint": {"fill": "#9467bd", "alpha": 0.35},
    "pressure": {"fill": "#c0392b", "alpha": 0.55},
    "MGP": {"color": "#7b241c", "width": 1.0, "dash": True},
    "pressure scale": {"color": "#7b241c", "width": 2.5},
    "note": {"color": "#7b241c"},
}


@dataclass
class SideView:
    """The shapes of one side view, in metres (x along the vehicle, y up from the terrain
    surface): ``lines`` (role, x, y), ``circles`` (role, x, y, radius), ``fills`` (role, x,
    y_top, y_bottom), ``markers`` (role, x, y), ``texts`` (role, text, x, y); ``legend`` the
    label of each role in the legend; ``xlim``, ``title``, ``xlabel``."""

    lines: list[tuple[str, np.ndarray, np.ndarray]] = field(default_factory=list)
    circles: list[tuple[str, float, float, float]] = field(default_factory=list)
    fills: list[tuple[str, np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)
    markers: list[tuple[str, float, float]] = field(default_factory=list)
    texts: list[tuple[str, str, float, float]] = field(default_factory=list)
    legend: dict[str, str] = field(default_factory=dict)
    xlim: tuple[float, float] = (0.0, 1.0)
    title: str = ""
    xlabel: str = ""

    def line(self, role: str, x: Any, y: Any) -> None:
        self.lines.append((role, np.asarray(x, dtype=float), np.asarray(y, dtype=float)))

    def mirrored(self, about: float) -> SideView:
        """The same picture mirrored about x = ``about`` / 2 (x -> about − x)."""

        def m(x: Any) -> Any:
            return about - x

        return SideView(
            lines=[(r, m(x), y) for r, x, y in self.lines],
            circles=[(r, m(x), y, rad) for r, x, y, rad in self.circles],
            fills=[(r, m(x), a, b) for r, x, a, b in self.fills],
            markers=[(r, m(x), y) for r, x, y in self.markers],
            texts=[(r, t, m(x), y) for r, t, x, y in self.texts],
            legend=dict(self.legend),
            xlim=(m(self.xlim[1]), m(self.xlim[0])),
            title=self.title,
            xlabel=self.xlabel,
        )


def _belt_tangent(a: Any, ra: float, b: Any, rb: float) -> tuple[np.ndarray, np.ndarray]:
    """Tangent points of the belt from circle a to circle b, both on the belt's left
    (the loop runs counter-clockwise)."""
    d = np.subtract(b, a)
    dist = float(np.hypot(*d))
    u = d / dist
    right = np.array([u[1], -u[0]])
    c = (ra - rb) / dist
    nrm = c * u + math.sqrt(max(0.0, 1 - c * c)) * right
    return np.asarray(a) + ra * nrm, np.asarray(b) + rb * nrm


def _arc(center: Any, radius: float, p_from: Any, p_to: Any, num: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Counter-clockwise arc on a circle between the directions of two points; a point
    off the circle (the exaggerated contact end) is joined by a straight piece. A sweep
    of more than half a turn can only come from the exaggeration: join directly."""
    a0 = math.atan2(p_from[1] - center[1], p_from[0] - center[0])
    a1 = math.atan2(p_to[1] - center[1], p_to[0] - center[0])
    while a1 <= a0:
        a1 += 2 * math.pi
    if a1 - a0 > math.pi:
        return np.array([p_from[0], p_to[0]]), np.array([p_from[1], p_to[1]])
    t = np.linspace(a0, a1, num)
    x = center[0] + radius * np.cos(t)
    y = center[1] + radius * np.sin(t)
    x[0], y[0] = p_from
    x[-1], y[-1] = p_to
    return x, y


def _nice_step(value: float) -> float:
    """The largest of 1, 2, 5 × 10^k not above ``value`` (> 0)."""
    e = math.floor(math.log10(value))
    base = 10.0**e
    return max(m * base for m in (1.0, 2.0, 5.0) if m * base <= value * (1 + 1e-12))


def _pressure_scale(view: SideView, x: float, base: float, scale: float, p_top: float) -> None:
    """A vertical bar giving the drawn pressure's scale: the largest round pressure (1, 2 or
    5 × 10^k) not above the largest drawn, downward from ``base`` at ``x`` (``scale`` m per
    kN/m²)."""
    if not (p_top > 0 and math.isfinite(p_top)):
        return
    ref = _nice_step(p_top)
    view.line("pressure scale", [x, x], [base, base - scale * ref])
    view.texts.append(("pressure scale", f"{ref:g} {PRESSURE_UNIT}", x, base - scale * ref / 2))


def _loop(
    view: SideView,
    *,
    first: np.ndarray,
    last: np.ndarray,
    r: float,
    left: np.ndarray,
    r_left: float,
    right: np.ndarray,
    r_right: float,
    supports_x: Sequence[float],
    sag: float,
    roller_r: float,
) -> None:
    """The track around the end wheels and over the top (the lower run between the end
    wheels' lowest points is the caller's): the last road wheel up to the right-hand end
    wheel, over its top, the upper run over the supporting rollers (x of every support from
    the right end to the left, the ends included; a sag ``sag`` × (x − x_a)(x_b − x)
    between them), the left end wheel down to the first road wheel. Counter-clockwise."""
    p1, p2 = _belt_tangent(last, r, right, r_right)
    view.line("track", *_arc(last, r, (last[0], last[1] - r), p1))
    view.line("track", [p1[0], p2[0]], [p1[1], p2[1]])
    top_r = right + [0.0, r_right]
    top_l = left + [0.0, r_left]
    view.line("track", *_arc(right, r_right, p2, top_r))
    total = top_r[0] - top_l[0]

    def y_line(x: Any) -> Any:
        return top_r[1] + (top_l[1] - top_r[1]) * (top_r[0] - x) / total

    for x in supports_x[1:-1]:
        view.circles.append(("roller", float(x), float(y_line(x)) - roller_r, roller_r))
    for xa, xb in zip(supports_x[:-1], supports_x[1:]):
        xx = np.linspace(xa, xb, 50)
        view.line("track", xx, y_line(xx) - sag * (xa - xx) * (xx - xb))
    q1, q2 = _belt_tangent(left, r_left, first, r)
    view.line("track", *_arc(left, r_left, top_l, q1))
    view.line("track", [q1[0], q2[0]], [q1[1], q2[1]])
    view.line("track", *_arc(first, r, q2, (first[0], first[1] - r)))


def _supports(track: Any, x_from: float, x_to: float) -> list[float]:
    """The upper run's supports from the sprocket (``x_from``) to the tensioning wheel
    (``x_to``): the track's spans, or m + 1 equal ones."""
    m = track.rollers
    direction = 1.0 if x_to >= x_from else -1.0
    spans = list(track.upper_spans) if track.upper_spans is not None else [abs(x_to - x_from) / (m + 1)] * (m + 1)
    xs = [x_from]
    for lam in spans[:-1]:
        xs.append(xs[-1] + direction * lam)
    xs.append(x_to)
    return xs


def _terrain(view: SideView, x_lo: float, x_hi: float, depth: float) -> None:
    """The terrain band and its surface, reaching well past the drawing (a renderer that
    widens the x range to keep the aspect still shows ground there)."""
    x = np.array([x_lo - 0.5 * (x_hi - x_lo), x_hi + 0.5 * (x_hi - x_lo)])
    view.fills.append(("terrain", x, np.zeros(2), np.full(2, -depth)))
    view.line("surface", x, [0.0, 0.0])


def _titled(name: str | None, text: str) -> str:
    return f"{name}: {text}" if name else text


def side_view(
    result: Any,
    *,
    exaggeration: float = 1.0,
    show_pressure: bool = True,
    pressure_scale: float | None = None,
    idler_end: str = "front",
    name: str | None = None,
    profile: Any = None,
) -> SideView:
    """The shapes of the side view of a solution of either model (sinkages, and for the
    general model the spring travel, multiplied by ``exaggeration``); for the periodic model
    the tensioning wheel at the ``idler_end`` ("front": x < 0, or "rear"). ``name`` (the
    vehicle's) heads the title; ``profile``: the result's profile where the caller has it
    (default: ``result.profile(points_per_span=300)``)."""
    if not (exaggeration > 0 and math.isfinite(exaggeration)):
        raise invalid("exaggeration", exaggeration, "a finite number > 0")
    prof = profile if profile is not None else result.profile(points_per_span=300)
    if getattr(result, "model", "periodic") == "general":
        return _general(result, prof, exaggeration, show_pressure, name)
    if idler_end not in ("front", "rear"):
        raise invalid("idler_end", idler_end, "'front' or 'rear'")
    view = _periodic(result, prof, exaggeration, show_pressure, pressure_scale, name)
    return view.mirrored(result.track.road_wheel_span) if idler_end == "rear" else view


def _periodic(
    result: Any, pr: Any, E: float, show_pressure: bool, pressure_scale: float | None, name: str | None
) -> SideView:
    t = result.track
    view = SideView()
    r, rt, rs = t.road_wheel_radius, t.idler_radius, t.sprocket_radius
    L, N = t.road_wheel_span, t.road_wheels
    two_l = L / (N - 1)
    s = result.sinkage
    yc = r - E * s  # road-wheel centres
    beta = math.radians(result.idler_angle_deg)
    alpha = math.radians(result.sprocket_angle_deg)
    a = t.idler_height - result.suspension_compression
    d = a + rt - rs
    c = a / math.tan(beta) + (r - rt) / math.sin(beta)
    e = d / math.tan(alpha) + (r - rs) / math.sin(alpha)
    idler = np.array([-c, yc + a])
    sprocket = np.array([L + e, yc + d])
    wheels = [np.array([two_l * i, yc]) for i in range(N)]

    x_lo, x_hi = idler[0] - rt - 0.3, sprocket[0] + rs + 0.3
    _terrain(view, x_lo, x_hi, E * s + 0.15 * r)
    # the lower run between the end-wheel axes from the profile; on the outer parts of the
    # end wheels the track follows the (lowered) wheel circle
    inner = pr.segment != 0
    view.line("track", pr.x[inner], -E * pr.z[inner])
    _loop(
        view,
        first=wheels[0],
        last=wheels[-1],
        r=r,
        left=idler,
        r_left=rt,
        right=sprocket,
        r_right=rs,
        supports_x=_supports(t, float(sprocket[0]), float(idler[0])),
        sag=t.track_weight / (2 * t.track_width * result.track_tension),
        roller_r=0.25 * r,
    )
    for w in wheels:
        view.circles.append(("road wheel", float(w[0]), float(w[1]), r))
        view.markers.append(("axle", float(w[0]), float(w[1])))
    view.circles.append(("tensioning wheel", float(idler[0]), float(idler[1]), rt))
    view.circles.append(("sprocket", float(sprocket[0]), float(sprocket[1]), rs))
    view.legend.update({"track": "track", "tensioning wheel": "tensioning wheel", "sprocket": "sprocket"})
    if show_pressure:
        base = -(E * s + 0.2 * r)
        scale = pressure_scale if pressure_scale is not None else 0.6 * r / max(result.mmp, 1e-300)
        view.fills.append(("pressure", pr.x, np.full(pr.x.shape, base), base - scale * pr.p))
        view.line("MGP", [pr.x[0], pr.x[-1]], [base - scale * result.mgp] * 2)
        view.texts.append(("note", f"MMP {result.mmp:.0f} {PRESSURE_UNIT}", 0.05, base - scale * result.mmp))
        _pressure_scale(view, float(pr.x[-1]) + 0.15, base, scale, float(np.max(pr.p)))
        view.legend.update({"pressure": "pressure", "MGP": "MGP"})
    view.xlim = (float(x_lo), float(x_hi))
    view.xlabel = "x (m) from the front road-wheel axis"
    ex = "" if E == 1 else f", sinkage ×{E:g}"
    view.title = _titled(
        name,
        f"k = {result.k:g} {stiffness_unit(result.n)}, n = {result.n:g}: s = {s * 1000:.1f} mm, "
        f"MMP = {result.mmp:.1f} {PRESSURE_UNIT}{ex}",
    )
    return view


def _general(result: Any, prof: Any, E: float, show_pressure: bool, name: str | None) -> SideView:
    t = result.track
    view = SideView()
    r, rt, rs, L = t.road_wheel_radius, t.idler_radius, t.sprocket_radius, t.road_wheel_span
    xs = np.asarray(result.wheel_positions)
    sink = np.asarray(result.wheel_sinkage)
    comp = np.asarray(result.spring_compression)
    yc = r - E * sink  # wheel centres
    tan_p = math.tan(math.radians(result.pitch_deg))

    def hull_drop(x: Any) -> Any:  # the hull's sinkage from hard ground, drawn ×E
        return E * (result.heave + tan_p * (L / 2 - np.asarray(x, dtype=float)))

    # the sprocket on the hull at the sprocket end (x < 0), the tensioning wheel at the
    # other; their offsets from the end wheels from the loaded angles (the hull's frame)
    alpha = math.radians(result.sprocket_angle_deg)
    beta = math.radians(result.idler_angle_deg)
    d = t.idler_height + rt - rs - comp[0]
    a = t.idler_height - comp[-1]
    e = d / math.tan(alpha) + (r - rs) / math.sin(alpha)
    c = a / math.tan(beta) + (r - rt) / math.sin(beta)
    sprocket = np.array([-e, r + t.idler_height + rt - rs - float(hull_drop(-e))])
    idler = np.array([L + c, r + t.idler_height - float(hull_drop(L + c))])

    x_lo, x_hi = sprocket[0] - rs - 0.3, idler[0] + rt + 0.3
    depth = E * float(np.max(sink, initial=0.0)) + 0.15 * r
    _terrain(view, x_lo, x_hi, depth)
    view.line("track", prof.x, -E * prof.z)
    _loop(
        view,
        first=np.array([xs[0], yc[0]]),
        last=np.array([xs[-1], yc[-1]]),
        r=r,
        left=sprocket,
        r_left=rs,
        right=idler,
        r_right=rt,
        supports_x=_supports(t, float(sprocket[0]), float(idler[0]))[::-1],
        sag=t.track_weight / (2 * t.track_width * result.idler_tension),
        roller_r=0.25 * r,
    )
    in_air = ~np.asarray(result.wheel_in_contact, dtype=bool)
    for x, y, up in zip(xs, yc, in_air):
        # a wheel whose lowest point is above the surface: dashed
        view.circles.append(("wheel in the air" if up else "road wheel", float(x), float(y), r))
        view.markers.append(("axle", float(x), float(y)))
    view.circles.append(("sprocket", float(sprocket[0]), float(sprocket[1]), rs))
    view.circles.append(("tensioning wheel", float(idler[0]), float(idler[1]), rt))
    view.legend.update({"track": "track", "sprocket": "sprocket", "tensioning wheel": "tensioning wheel"})
    if in_air.any():
        view.legend["wheel in the air"] = "wheel in the air"

    # the hull line above the wheels; the CG on it
    xh = np.array([sprocket[0], idler[0]])
    top = r + t.idler_height + max(rt, rs) + 0.15 * r
    view.line("hull", xh, top - hull_drop(xh))
    x_g = L / 2 - t.cg_offset
    view.markers.append(("CG", x_g, float(top - hull_drop(x_g))))
    view.legend.update({"hull": f"hull, pitch {result.pitch_deg:.2f}°", "CG": "CG"})
    if t.ground_clearance is not None:
        # the belly: the hull's bottom between the end wheels, its imprint where below 0
        xb = np.linspace(0.0, L, 200)
        yb = E * t.ground_clearance - hull_drop(xb)
        view.line("belly", xb, yb)
        view.fills.append(("belly imprint", xb, np.minimum(yb, 0.0), np.zeros_like(xb)))
        view.legend["belly"] = f"belly, {result.belly_load:.1f} kN"
    if show_pressure:
        p_top = float(np.max(prof.p))
        scale = 0.6 * r / max(p_top, 1e-300)
        y0 = -E * prof.z
        view.fills.append(("pressure", prof.x, y0, y0 - scale * prof.p))
        base = -E * float(np.max(prof.z)) - 0.05 * r
        _pressure_scale(view, float(prof.x[-1]) + r + 0.15, base, scale, p_top)
        view.legend["pressure"] = "pressure"
    view.xlim = (float(x_lo), float(x_hi))
    view.xlabel = "x (m) from the sprocket-end road-wheel axis"
    up = result.wheels_in_the_air
    air = f", wheel{'s' if len(up) > 1 else ''} {', '.join(map(str, up))} in the air" if up else ""
    off = result.wheels_off_the_track
    if off:
        air += f" ({', '.join(map(str, off))} off the track)"
    view.title = _titled(
        name,
        f"general model, cg_offset = {t.cg_offset:g} m: MMP = {result.mmp:.1f} {PRESSURE_UNIT}, "
        f"pitch {result.pitch_deg:.2f}°{air}, sinkage ×{E:g}",
    )
    return view
