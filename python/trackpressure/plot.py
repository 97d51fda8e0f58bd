"""Pictures (matplotlib, the ``trackpressure[plot]`` extra).

Every function draws on a given Axes (or makes a new Figure) and returns what it drew on;
none calls ``plt.show()``. Axes are labelled with units.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .errors import invalid
from .model import GeneralResult, Result, TrackSystem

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


def _plt() -> Any:
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - exercised only without the extra
        raise ImportError("plotting needs matplotlib: pip install 'trackpressure[plot]'") from e
    return plt


def _new_ax(ax: Any, figsize: tuple[float, float] = (8, 4)) -> Any:
    if ax is not None:
        return ax
    fig = _plt().figure(figsize=figsize)
    return fig.add_subplot(111)


def plot_pressure(
    results: Result | Sequence[Result],
    *,
    period: bool = False,
    ax: Any = None,
    labels: Sequence[str] | None = None,
    points_per_span: int = 400,
    name: str | None = None,
) -> Any:
    """Pressure under the track for one or several solutions (the paper's Fig. 7); ``name``
    (the vehicle's) heads the title.

    Args:
        results: one result or several (e.g. one vehicle at several k).
        period: False for the whole contact, True for one period between two adjacent
            road-wheel axes (the second and third wheels when there are more than two).
        ax: Axes to draw on (default: a new figure).
        labels: legend labels (default: the terrain stiffness).
        points_per_span: sampling of the profile.

    Returns: the Axes; the mean ground pressure of each result is drawn dashed.
    """
    if isinstance(results, (Result, GeneralResult)):
        results = [results]
    ax = _new_ax(ax)
    for i, r in enumerate(results):
        pr = r.profile(points_per_span=points_per_span)
        t = r.track
        two_l = t.road_wheel_span / (t.road_wheels - 1)
        if period:
            first = 1 if t.road_wheels > 2 else 0
            lo, hi = first * two_l, (first + 1) * two_l
            sel = (pr.x >= lo - 1e-12) & (pr.x <= hi + 1e-12)
            x, p = pr.x[sel] - lo, pr.p[sel]
        else:
            x, p = pr.x, pr.p
        label = labels[i] if labels is not None else f"k = {r.k:g}"
        (line,) = ax.plot(x, p, label=label)
        ax.axhline(r.mgp, color=line.get_color(), linestyle="--", linewidth=0.9)
    general = any(isinstance(r, GeneralResult) for r in results)
    origin = "wheel axis" if period else ("sprocket-end road-wheel axis" if general else "front road-wheel axis")
    ax.set_xlabel(f"distance from the {origin} x (m)")
    ax.set_ylabel(f"ground pressure p ({PRESSURE_UNIT})")
    ax.set_ylim(bottom=0)
    ax.set_title(_title(name, "pressure over one period" if period else "pressure under the track"))
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)
    return ax


_QUANTITIES: dict[str, tuple[str, str, Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]]] = {
    "mmp": (f"MMP ({PRESSURE_UNIT})", "mean maximum pressure", lambda mmp, mgp, s: mmp),
    "mmp/mgp": ("MMP / MGP (–)", "non-uniformity of the pressure", lambda mmp, mgp, s: mmp / mgp),
    "sinkage": ("maximum sinkage s (cm)", "maximum sinkage", lambda mmp, mgp, s: s * 100),
}


def plot_curves_vs_k(
    k_values: Any,
    curves: Mapping[str, tuple[Any, Any, Any]],
    *,
    quantities: Sequence[str] = ("mmp", "mmp/mgp", "sinkage"),
    k_unit: str | None = None,
    fig: Any = None,
) -> tuple[Any, Any]:
    """Panels of MMP, MMP/MGP and sinkage against k from computed values: ``curves`` maps a
    label to arrays (mmp, mgp, sinkage) over ``k_values``. Returns (Figure, Axes array)."""
    for q in quantities:
        if q not in _QUANTITIES:
            raise ValueError(f"quantity {q!r} is invalid: must be one of {tuple(_QUANTITIES)}")
    if fig is None:
        fig = _plt().figure(figsize=(4.2 * len(quantities), 3.8))
    axes = np.atleast_1d(fig.subplots(1, len(quantities)))
    ks = np.asarray(k_values, dtype=float)
    for label, (mmp, mgp, sink) in curves.items():
        mmp, mgp, sink = (np.asarray(v, dtype=float) for v in (mmp, mgp, sink))
        for ax, q in zip(axes, quantities):
            ax.plot(ks, _QUANTITIES[q][2](mmp, mgp, sink), label=label)
    for ax, q in zip(axes, quantities):
        ylab, title, _ = _QUANTITIES[q]
        ax.set_xlabel(f"terrain stiffness k ({k_unit or stiffness_unit()})")
        ax.set_ylabel(ylab)
        ax.set_title(title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small")
    fig.tight_layout()
    return fig, axes


def plot_vs_k(
    tracks: Mapping[str, TrackSystem],
    k_values: Sequence[float] | np.ndarray,
    n: float = 1.0,
    *,
    quantities: Sequence[str] = ("mmp", "mmp/mgp", "sinkage"),
    geometry: str = "exact",
    fig: Any = None,
) -> tuple[Any, Any]:
    """MMP, MMP/MGP and maximum sinkage against k for several vehicles (Figs. 8, 9, 10),
    solved in one sweep.

    Args:
        tracks: name -> track system (one line each).
        k_values: terrain stiffnesses, kN/m^(n+2).
        n: terrain exponent.
        quantities: which panels, from "mmp", "mmp/mgp", "sinkage".

    Returns: (Figure, array of Axes, one per quantity).
    """
    from ._sweep import sweep

    for q in quantities:  # before any work
        if q not in _QUANTITIES:
            raise ValueError(f"quantity {q!r} is invalid: must be one of {tuple(_QUANTITIES)}")
    ks = np.asarray(k_values, dtype=float)
    res = sweep(list(tracks.values()), k=ks, n=n, geometry=geometry)
    curves = {name: (res.mmp[i], res.mgp[i], res.sinkage[i]) for i, name in enumerate(tracks)}
    return plot_curves_vs_k(ks, curves, quantities=quantities, k_unit=stiffness_unit(n), fig=fig)


def _belt_tangent(a: Any, ra: float, b: Any, rb: float) -> Any:
    """Tangent points of the belt from circle a to circle b, both on the belt's left
    (the loop runs counter-clockwise)."""
    d = np.subtract(b, a)
    dist = float(np.hypot(*d))
    u = d / dist
    right = np.array([u[1], -u[0]])
    c = (ra - rb) / dist
    nrm = c * u + math.sqrt(max(0.0, 1 - c * c)) * right
    return np.asarray(a) + ra * nrm, np.asarray(b) + rb * nrm


def _arc(center: Any, radius: float, p_from: Any, p_to: Any, num: int = 40) -> Any:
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


def _pressure_scale_bar(ax: Any, x: float, base: float, scale: float, p_top: float, color: str) -> None:
    """A vertical bar giving the drawn pressure's scale: the largest round pressure (1, 2 or
    5 × 10^k) not above the largest drawn, downward from ``base`` at ``x`` (``scale`` m per
    kN/m²)."""
    if not (p_top > 0 and math.isfinite(p_top)):
        return
    ref = _nice_step(p_top)
    ax.plot([x, x], [base, base - scale * ref], color=color, lw=2.5, solid_capstyle="butt")
    ax.annotate(
        f"{ref:g} {PRESSURE_UNIT}",
        (x, base - scale * ref / 2),
        xytext=(5, 0),
        textcoords="offset points",
        va="center",
        fontsize="small",
        color=color,
    )


def _draw_loop(
    ax: Any,
    *,
    first: Any,
    last: Any,
    r: float,
    left: Any,
    r_left: float,
    right: Any,
    r_right: float,
    supports_x: Sequence[float],
    sag: float,
    roller_r: float,
) -> None:
    """The track around the end wheels and over the top, the lower run between the end
    wheels' lowest points drawn by the caller: the last road wheel up to the right-hand end
    wheel (sprocket or tensioning wheel), over its top, the upper run over the supporting
    rollers (x of every support from the right end to the left, the ends included; a
    catenary-like sag ``sag`` × (x − x_a)(x_b − x) between them), the left end wheel down
    to the first road wheel. The loop runs counter-clockwise."""
    plt = _plt()
    kw = {"color": "k", "lw": 2.2}
    p1, p2 = _belt_tangent(last, r, right, r_right)
    ax.plot(*_arc(last, r, (last[0], last[1] - r), p1), **kw)
    ax.plot([p1[0], p2[0]], [p1[1], p2[1]], **kw)
    top_r = np.asarray(right) + [0, r_right]
    top_l = np.asarray(left) + [0, r_left]
    ax.plot(*_arc(right, r_right, p2, top_r), **kw)
    total = top_r[0] - top_l[0]

    def y_line(x: Any) -> Any:
        return top_r[1] + (top_l[1] - top_r[1]) * (top_r[0] - x) / total

    for x in supports_x[1:-1]:
        ax.add_patch(plt.Circle((x, y_line(x) - roller_r), roller_r, fc="#bbbbbb", ec="k", lw=1))
    for xa, xb in zip(supports_x[:-1], supports_x[1:]):
        xx = np.linspace(xa, xb, 50)
        ax.plot(xx, y_line(xx) - sag * (xa - xx) * (xx - xb), **kw)
    q1, q2 = _belt_tangent(left, r_left, first, r)
    ax.plot(*_arc(left, r_left, top_l, q1), **kw)
    ax.plot([q1[0], q2[0]], [q1[1], q2[1]], **kw)
    ax.plot(*_arc(first, r, q2, (first[0], first[1] - r)), **kw)


def _supports(track: TrackSystem, x_from: float, x_to: float) -> list[float]:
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


def _title(name: str | None, text: str) -> str:
    return f"{name}: {text}" if name else text


def _finish(ax: Any, own_figure: bool) -> None:
    """The legend below the drawing (it covers nothing), the layout tightened only on a
    figure made here (a caller's figure keeps its own layout)."""
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize="small", ncol=6, frameon=False)
    if own_figure:
        ax.figure.tight_layout()


def plot_side_view(
    result: Result | GeneralResult,
    *,
    exaggeration: float = 1.0,
    ax: Any = None,
    show_pressure: bool = True,
    pressure_scale: float | None = None,
    idler_end: str = "front",
    name: str | None = None,
) -> Any:
    """The track system to scale, loaded on the terrain: road wheels, sprocket, tensioning
    wheel (at the front or the rear end, ``idler_end``; the model is the same either way),
    supporting rollers, the track with its deflection (sinkages multiplied by
    ``exaggeration``), the terrain surface and the pressure drawn under it with its scale.
    A general-model result is drawn by :func:`plot_general_side_view`. ``name`` (the
    vehicle's) heads the title.

    Returns: the Axes.
    """
    if isinstance(result, GeneralResult):
        return plot_general_side_view(result, exaggeration=exaggeration, ax=ax, show_pressure=show_pressure, name=name)
    if not (exaggeration > 0 and math.isfinite(exaggeration)):
        raise invalid("exaggeration", exaggeration, "a finite number > 0")
    if idler_end not in ("front", "rear"):
        raise invalid("idler_end", idler_end, "'front' or 'rear'")
    first = (len(ax.lines), len(ax.patches), len(ax.collections), len(ax.texts)) if ax is not None else (0, 0, 0, 0)
    own_figure = ax is None
    plt = _plt()
    t = result.track
    ax = _new_ax(ax, figsize=(11, 4.2))
    E = exaggeration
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

    # terrain
    x_lo, x_hi = idler[0] - rt - 0.3, sprocket[0] + rs + 0.3
    ax.fill_between([x_lo, x_hi], [0, 0], [-(E * s + 0.15 * r)] * 2, color="#d9c9a3", alpha=0.5, lw=0)
    ax.axhline(0, color="#8a6d3b", lw=1.2)

    # lower run between the end-wheel axes from the profile; the track on the outer parts
    # of the end wheels follows the (lowered) wheel circle
    pr = result.profile(points_per_span=300)
    inner = pr.segment != 0
    ax.plot(pr.x[inner], -E * pr.z[inner], color="k", lw=2.2, label="track")
    supports = _supports(t, float(sprocket[0] + 0.0), float(idler[0]))
    _draw_loop(
        ax,
        first=wheels[0],
        last=wheels[-1],
        r=r,
        left=idler,
        r_left=rt,
        right=sprocket,
        r_right=rs,
        supports_x=supports,
        sag=t.track_weight / (2 * t.track_width * result.track_tension),
        roller_r=0.25 * r,
    )

    for w in wheels:
        ax.add_patch(plt.Circle(tuple(w), r, fc="#e8e8e8", ec="#333333", lw=1.2))
        ax.plot(*w, "k+", ms=6)
    ax.add_patch(plt.Circle(tuple(idler), rt, fc="#cfe0f3", ec="#1f4e79", lw=1.2, label="tensioning wheel"))
    ax.add_patch(plt.Circle(tuple(sprocket), rs, fc="#f3d9cf", ec="#7a2e0e", lw=1.2, label="sprocket"))

    if show_pressure:
        base = -(E * s + 0.2 * r)
        scale = pressure_scale if pressure_scale is not None else 0.6 * r / max(result.mmp, 1e-300)
        ax.fill_between(pr.x, base, base - scale * pr.p, color="#c0392b", alpha=0.55, lw=0, label="pressure")
        ax.plot([pr.x[0], pr.x[-1]], [base - scale * result.mgp] * 2, "--", color="#7b241c", lw=1, label="MGP")
        ax.annotate(
            f"MMP {result.mmp:.0f} {PRESSURE_UNIT}",
            (0.0, base - scale * result.mmp),
            xytext=(4, -10),
            textcoords="offset points",
            fontsize="small",
            color="#7b241c",
        )
        _pressure_scale_bar(ax, float(pr.x[-1]) + 0.15, base, scale, float(np.max(pr.p)), "#7b241c")
    if idler_end == "rear":
        # mirror everything drawn here about the middle of the wheel span: x -> L - x
        from matplotlib.transforms import Affine2D

        mirror = Affine2D().scale(-1, 1).translate(L, 0) + ax.transData
        for line in list(ax.lines)[first[0] :]:
            if line.get_transform() == ax.transData:  # not the axhline (axes coordinates in x)
                line.set_transform(mirror)
        for artists, start in ((ax.patches, first[1]), (ax.collections, first[2])):
            for a in list(artists)[start:]:
                a.set_transform(mirror)
        for txt in list(ax.texts)[first[3] :]:
            x, y = txt.xy
            txt.xy = (L - x, y)
        x_lo, x_hi = L - x_hi, L - x_lo
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlim(x_lo, x_hi)
    ax.set_xlabel("x (m) from the front road-wheel axis")
    ax.set_ylabel("height (m)")
    ex = "" if E == 1 else f", sinkage ×{E:g}"
    ax.set_title(
        _title(
            name,
            f"k = {result.k:g} {stiffness_unit(result.n)}, n = {result.n:g}: s = {s * 1000:.1f} mm, "
            f"MMP = {result.mmp:.1f} {PRESSURE_UNIT}{ex}",
        )
    )
    _finish(ax, own_figure)
    return ax


def plot_tornado(sens: Any, output: str = "mmp", *, top: int = 12, ax: Any = None) -> Any:
    """Tornado chart of the elasticities of one output (a :class:`trackpressure.Sensitivity`),
    the largest on top. Returns the Axes."""
    rows = [r for r in sens.ranking(output) if math.isfinite(r[1])][:top]
    ax = _new_ax(ax, figsize=(7, 0.35 * len(rows) + 1.5))
    names = [r[0] for r in rows][::-1]
    vals = [r[1] for r in rows][::-1]
    colors = ["#c0392b" if v > 0 else "#2e86c1" for v in vals]
    ax.barh(names, vals, color=colors)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlabel(f"elasticity of {output}: (parameter / {output}) d{output}/dparameter (–)")
    ax.set_title(f"what moves {output}")
    ax.grid(axis="x", alpha=0.3)
    ax.figure.tight_layout()
    return ax


def plot_general_side_view(
    result: Any,
    *,
    exaggeration: float = 3.0,
    ax: Any = None,
    show_pressure: bool = True,
    name: str | None = None,
) -> Any:
    """The general model's solution to scale (sinkages and spring travel multiplied by
    ``exaggeration``): each road wheel at its own sinkage, the sprocket and the tensioning
    wheel on the hull (heaved and pitched with it), the supporting rollers and the upper
    run, the hull line and the CG, the track's lower run from the profile, the terrain
    surface and the pressure drawn under the track with its scale; where the track leaves
    the ground it is drawn straight above the surface and the wheels in the air dashed; a
    belly (``ground_clearance``) is drawn with its imprint. x from the sprocket-end
    road-wheel axis; ``name`` (the vehicle's) heads the title.

    Returns: the Axes.
    """
    if not (exaggeration > 0 and math.isfinite(exaggeration)):
        raise invalid("exaggeration", exaggeration, "a finite number > 0")
    plt = _plt()
    own_figure = ax is None
    t = result.track
    ax = _new_ax(ax, figsize=(11, 4.2))
    E = exaggeration
    r, rt, rs, L = t.road_wheel_radius, t.idler_radius, t.sprocket_radius, t.road_wheel_span
    xs = np.asarray(result.wheel_positions)
    sink = np.asarray(result.wheel_sinkage)
    comp = np.asarray(result.spring_compression)
    yc = r - E * sink  # wheel centres
    tan_p = math.tan(math.radians(result.pitch_deg))

    def hull_drop(x: Any) -> Any:  # the hull's sinkage from hard ground, drawn ×E
        return E * (result.heave + tan_p * (L / 2 - np.asarray(x)))

    # the sprocket on the hull at the sprocket end (x < 0), the tensioning wheel at the other;
    # their offsets from the end wheels from the loaded angles (the hull's frame)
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
    ax.fill_between([x_lo, x_hi], [0, 0], [-depth] * 2, color="#d9c9a3", alpha=0.5, lw=0)
    ax.axhline(0.0, color="#8a6d3b", lw=1.2)

    prof = result.profile(points_per_span=300)
    ax.plot(prof.x, -E * prof.z, color="k", lw=2.2, label="track")
    _draw_loop(
        ax,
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
        ax.add_patch(plt.Circle((x, y), r, fc="#e8e8e8", ec="#333333", lw=1.2, ls="--" if up else "-"))
        ax.plot([x], [y], "k+", ms=6)
    if in_air.any():
        ax.plot([], [], ls="--", color="#333333", label="wheel in the air")
    ax.add_patch(plt.Circle(tuple(sprocket), rs, fc="#f3d9cf", ec="#7a2e0e", lw=1.2, label="sprocket"))
    ax.add_patch(plt.Circle(tuple(idler), rt, fc="#cfe0f3", ec="#1f4e79", lw=1.2, label="tensioning wheel"))

    # the hull line above the wheels, through their mounts; the CG on it
    xh = np.array([sprocket[0], idler[0]])
    top = r + t.idler_height + max(rt, rs) + 0.15 * r
    ax.plot(xh, top - hull_drop(xh), color="C1", lw=2.0, label=f"hull, pitch {result.pitch_deg:.2f}°")
    x_g = L / 2 - t.cg_offset
    ax.plot([x_g], [top - hull_drop(x_g)], marker="v", ms=10, color="C3", ls="none", label="CG")
    if t.ground_clearance is not None:
        # the belly: the hull's bottom between the end wheels, its imprint where below 0
        xb = np.linspace(0.0, L, 200)
        yb = E * t.ground_clearance - hull_drop(xb)
        ax.plot(xb, yb, color="C4", lw=2.0, label=f"belly, {result.belly_load:.1f} kN")
        ax.fill_between(xb, yb, 0.0, where=yb < 0, color="C4", alpha=0.35, lw=0)
    if show_pressure:
        p_top = float(np.max(prof.p))
        scale = 0.6 * r / max(p_top, 1e-300)
        y0 = -E * prof.z
        ax.fill_between(prof.x, y0, y0 - scale * prof.p, color="#c0392b", alpha=0.55, lw=0, label="pressure")
        base = -E * float(np.max(prof.z)) - 0.05 * r
        _pressure_scale_bar(ax, float(prof.x[-1]) + r + 0.15, base, scale, p_top, "#7b241c")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlim(x_lo, x_hi)
    ax.set_xlabel("x (m) from the sprocket-end road-wheel axis")
    ax.set_ylabel("height (m)")
    up = result.wheels_in_the_air
    air = f", wheel{'s' if len(up) > 1 else ''} {', '.join(map(str, up))} in the air" if up else ""
    ax.set_title(
        _title(
            name,
            f"general model, cg_offset = {t.cg_offset:g} m: MMP = {result.mmp:.1f} {PRESSURE_UNIT}, "
            f"pitch {result.pitch_deg:.2f}°{air}, sinkage ×{E:g}",
        )
    )
    _finish(ax, own_figure)
    return ax


def plot_vs_cg_offset(
    cg_offset: Any, wheel_max_pressure: Any, mmp: Any, *, ax: Any = None, name: str | None = None
) -> Any:
    """Each road wheel's maximum pressure and MMP (their mean) against the CG offset; the
    offsets that did not solve (NaN in ``mmp``) are marked on the axis and counted in the
    legend, not dropped silently.

    Args:
        cg_offset: the offsets, m (positive toward the sprocket end).
        wheel_max_pressure: array (len(cg_offset), N), kN/m², sprocket end first.
        mmp: array (len(cg_offset),), kN/m².
        name: the vehicle's, heading the title.

    Returns: the Axes.
    """
    ax = _new_ax(ax)
    cg = np.asarray(cg_offset, dtype=float)
    w = np.asarray(wheel_max_pressure, dtype=float)
    m = np.asarray(mmp, dtype=float)
    for i in range(w.shape[1]):
        ax.plot(cg, w[:, i], linewidth=1.0, color=_plt().cm.viridis(i / max(1, w.shape[1] - 1)), label=f"wheel {i + 1}")
    ax.plot(cg, m, color="k", linewidth=2.2, label="MMP (mean)")
    ax.set_ylim(bottom=0)
    failed = ~np.isfinite(m)
    if failed.any():
        ax.plot(
            cg[failed],
            np.zeros(int(failed.sum())),
            "x",
            color="#c0392b",
            ms=9,
            mew=2,
            clip_on=False,
            label=f"no solution ({int(failed.sum())} of {len(cg)})",
        )
    ax.set_xlabel("CG offset toward the sprocket end (m)")
    ax.set_ylabel(f"maximum pressure ({PRESSURE_UNIT})")
    ax.set_title(_title(name, "per-wheel maximum pressure and MMP against the CG position"))
    ax.legend(fontsize="small", ncol=2)
    ax.grid(alpha=0.3)
    return ax


def plot_soil_stress(
    stress: Any,
    *,
    ax: Any = None,
    levels: Sequence[float] | None = None,
    mean: bool = False,
) -> Any:
    """Isobars of the stress in the soil on a vertical plane: a :class:`~trackpressure.SoilStress`
    on a grid ``np.ix_(depth, x, [y])`` (along the track) or ``np.ix_(depth, [x], y)``
    (across the vehicle), depth drawn downward.

    Args:
        stress: the stress on the plane.
        ax: Axes to draw on (default: a new figure).
        levels: the isobars, kN/m² (default: 10 between 0 and the largest stress).
        mean: draw the mean normal stress instead of σ_z.

    Returns: the Axes (with a colour bar of the stress, kN/m²).
    """
    axes = stress._axes()
    if axes is None:
        raise ValueError("plot_soil_stress needs a grid: stress of np.ix_(depth, x, y) with one x or one y")
    depth, x, y = axes
    if len(y) == 1:
        across, horiz, label = False, x, "x along the vehicle (m)"
        where = f"along a track, y = {y[0]:.2f} m"
    elif len(x) == 1:
        across, horiz, label = True, y, "y across from the centre line (m)"
        where = f"across the vehicle, x = {x[0]:.2f} m"
    else:
        raise ValueError(f"plot_soil_stress draws one vertical plane: one x or one y, got {len(x)} x and {len(y)} y")
    values = (stress.mean_stress if mean else stress.sigma_z).reshape(len(depth), len(horiz))
    ax = _new_ax(ax, figsize=(8, 4.5))
    top = float(np.nanmax(values)) if values.size else 1.0
    lv = np.linspace(0.0, top, 11)[1:] if levels is None else np.asarray(levels, dtype=float)
    filled = ax.contourf(horiz, depth, values, levels=np.concatenate([[0.0], lv]), cmap="viridis", extend="max")
    lines = ax.contour(horiz, depth, values, levels=lv, colors="white", linewidths=0.6)
    ax.clabel(lines, fmt="%.0f", fontsize=7)
    ax.figure.colorbar(filled, ax=ax, label=("mean normal stress" if mean else "σ_z") + " (kN/m²)")
    ax.set_ylim(float(depth.max()), float(depth.min()))
    ax.set_xlabel(label)
    ax.set_ylabel("depth (m)")
    name = "mean normal stress" if mean else "vertical stress σ_z"
    ax.set_title(f"{name} in the soil, {where} (ξ = {stress.concentration:g})", fontsize=10)
    if across:
        ax.axhline(float(depth.min()), color="k", lw=0.5)
    return ax


def plot_stress_with_depth(
    top: Any,
    *,
    precompression: Any = None,
    ax: Any = None,
) -> Any:
    """The largest σ_z under a track against depth (a :class:`~trackpressure.SoilStressMax`),
    beside the precompression stress σ_pc where given (kN/m²: a number, an array per depth
    or a function of depth); depths where σ_z exceeds it are shaded.

    Returns: the Axes.
    """
    ax = _new_ax(ax, figsize=(4.5, 5))
    d = np.asarray(top.depth, dtype=float)
    s = np.asarray(top.sigma_z_max, dtype=float)
    ax.plot(s, d, "-", color="C0", label="largest σ_z under a track")
    if precompression is not None:
        pc = np.asarray(precompression(d) if callable(precompression) else precompression, dtype=float)
        pc = np.broadcast_to(pc, d.shape)
        ax.plot(pc, d, "--", color="C3", label="precompression stress σ_pc")
        ax.fill_betweenx(d, pc, s, where=s > pc, interpolate=True, color="C3", alpha=0.25, label="σ_z > σ_pc")
    ax.set_ylim(float(d.max()), float(d.min()))
    ax.set_xlim(left=0.0)
    ax.set_xlabel("stress (kN/m²)")
    ax.set_ylabel("depth (m)")
    ax.set_title(f"stress with depth (ξ = {top.concentration:g})", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    return ax
