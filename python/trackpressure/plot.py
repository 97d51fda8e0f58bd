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
) -> Any:
    """Pressure under the track for one or several solutions (the paper's Fig. 7).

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
    ax.set_ylabel("ground pressure p (kN/m²)")
    ax.set_ylim(bottom=0)
    ax.set_title("pressure over one period" if period else "pressure under the track")
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)
    return ax


_QUANTITIES: dict[str, tuple[str, str, Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]]] = {
    "mmp": ("MMP (kN/m²)", "mean maximum pressure", lambda mmp, mgp, s: mmp),
    "mmp/mgp": ("MMP / MGP (–)", "non-uniformity of the pressure", lambda mmp, mgp, s: mmp / mgp),
    "sinkage": ("maximum sinkage s (cm)", "maximum sinkage", lambda mmp, mgp, s: s * 100),
}


def plot_curves_vs_k(
    k_values: Any,
    curves: Mapping[str, tuple[Any, Any, Any]],
    *,
    quantities: Sequence[str] = ("mmp", "mmp/mgp", "sinkage"),
    k_unit: str = "kN/m^(n+2)",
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
        ax.set_xlabel(f"terrain stiffness k ({k_unit})")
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
    return plot_curves_vs_k(ks, curves, quantities=quantities, k_unit=f"kN/m^{n + 2:g}", fig=fig)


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


def plot_side_view(
    result: Result | GeneralResult,
    *,
    exaggeration: float = 1.0,
    ax: Any = None,
    show_pressure: bool = True,
    pressure_scale: float | None = None,
    idler_end: str = "front",
) -> Any:
    """The track system to scale, loaded on the terrain: road wheels, sprocket, tensioning
    wheel (at the front or the rear end, ``idler_end``; the model is the same either way),
    supporting rollers, the track with its deflection (sinkages multiplied by
    ``exaggeration``), the terrain surface and the pressure drawn under it.

    Returns: the Axes.
    """
    if isinstance(result, GeneralResult):
        return plot_general_side_view(result, exaggeration=exaggeration, ax=ax, show_pressure=show_pressure)
    if not (exaggeration > 0 and math.isfinite(exaggeration)):
        raise invalid("exaggeration", exaggeration, "a finite number > 0")
    if idler_end not in ("front", "rear"):
        raise invalid("idler_end", idler_end, "'front' or 'rear'")
    first = (len(ax.lines), len(ax.patches), len(ax.collections), len(ax.texts)) if ax is not None else (0, 0, 0, 0)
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

    # belt: rear wheel -> sprocket -> (upper run) -> idler -> front wheel
    rear, front = wheels[-1], wheels[0]
    p1, p2 = _belt_tangent(rear, r, sprocket, rs)
    ax.plot(*_arc(rear, r, (L, yc - r), p1), color="k", lw=2.2)
    ax.plot([p1[0], p2[0]], [p1[1], p2[1]], color="k", lw=2.2)
    top_s = sprocket + [0, rs]
    top_i = idler + [0, rt]
    ax.plot(*_arc(sprocket, rs, p2, top_s), color="k", lw=2.2)
    # rollers on the line between the tops, at the span positions (last span next to the idler)
    spans = list(t.upper_spans) if t.upper_spans is not None else None
    m = t.rollers
    total = sprocket[0] - idler[0]
    if spans is None:
        spans = [total / (m + 1)] * (m + 1)
    xs_sup = [sprocket[0]]
    for lam in spans[:-1]:
        xs_sup.append(xs_sup[-1] - lam)
    xs_sup.append(idler[0])

    def y_line(x: Any) -> Any:
        return top_s[1] + (top_i[1] - top_s[1]) * (sprocket[0] - x) / total

    roller_r = 0.25 * r
    for x in xs_sup[1:-1]:
        ax.add_patch(plt.Circle((x, y_line(x) - roller_r), roller_r, fc="#bbbbbb", ec="k", lw=1))
    tension = result.track_tension
    for xa, xb in zip(xs_sup[:-1], xs_sup[1:]):
        xx = np.linspace(xa, xb, 50)
        sag = t.track_weight / (2 * t.track_width * tension) * (xa - xx) * (xx - xb)
        ax.plot(xx, y_line(xx) - sag, color="k", lw=2.2)
    q1, q2 = _belt_tangent(idler, rt, front, r)
    ax.plot(*_arc(idler, rt, top_i, q1), color="k", lw=2.2)
    ax.plot([q1[0], q2[0]], [q1[1], q2[1]], color="k", lw=2.2)
    ax.plot(*_arc(front, r, q2, (0.0, yc - r)), color="k", lw=2.2)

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
            f"MMP {result.mmp:.0f} kN/m²",
            (0.0, base - scale * result.mmp),
            xytext=(4, -10),
            textcoords="offset points",
            fontsize="small",
            color="#7b241c",
        )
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
        for t in list(ax.texts)[first[3] :]:
            x, y = t.xy
            t.xy = (L - x, y)
        x_lo, x_hi = L - x_hi, L - x_lo
    ax.set_aspect("equal")
    ax.set_xlim(x_lo, x_hi)
    ax.set_xlabel("x (m) from the front road-wheel axis")
    ax.set_ylabel("height (m)")
    ex = "" if E == 1 else f", sinkage ×{E:g}"
    ax.set_title(f"k = {result.k:g}, n = {result.n:g}: s = {s * 1000:.1f} mm, MMP = {result.mmp:.1f} kN/m²{ex}")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize="small", ncol=5, frameon=False)
    ax.figure.tight_layout()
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
    result: Any, *, exaggeration: float = 3.0, ax: Any = None, show_pressure: bool = True
) -> Any:
    """The general model's solution to scale (sinkages multiplied by ``exaggeration``):
    each road wheel at its own sinkage, the hull line through the wheel mounts (pitched),
    the CG, the track's lower run from the profile, the terrain surface and the pressure
    drawn under it; where the track leaves the ground it is drawn straight above the surface
    and the wheels in the air dashed; a belly (``ground_clearance``) is drawn with its
    imprint. x from the sprocket-end road-wheel axis.

    Returns: the Axes.
    """
    if not (exaggeration > 0 and math.isfinite(exaggeration)):
        raise invalid("exaggeration", exaggeration, "a finite number > 0")
    plt = _plt()
    t = result.track
    ax = _new_ax(ax, figsize=(11, 4.2))
    E = exaggeration
    r = t.road_wheel_radius
    xs = np.asarray(result.wheel_positions)
    yc = r - E * np.asarray(result.wheel_sinkage)  # wheel centres
    mounts = yc + E * np.asarray(result.spring_compression)
    in_air = ~np.asarray(result.wheel_in_contact, dtype=bool)
    for x, y, up in zip(xs, yc, in_air):
        # a wheel whose lowest point is above the surface: dashed
        ax.add_patch(plt.Circle((x, y), r, fill=False, color="0.25", linewidth=1.2, linestyle="--" if up else "-"))
        ax.plot([x], [y], marker="+", color="0.25")
    if in_air.any():
        ax.plot([], [], linestyle="--", color="0.25", label="wheel in the air")
    hull = np.polyfit(xs, mounts, 1)
    xh = np.array([xs[0] - r, xs[-1] + r])
    ax.plot(xh, np.polyval(hull, xh) + 1.2 * r, color="C1", linewidth=2.0, label=f"hull, pitch {result.pitch_deg:.2f}°")
    x_g = t.road_wheel_span / 2 - t.cg_offset
    ax.plot(
        [x_g], [np.polyval(hull, x_g) + 1.2 * r], marker="v", markersize=10, color="C3", linestyle="none", label="CG"
    )
    prof = result.profile(points_per_span=300)
    ax.plot(prof.x, -E * prof.z, color="k", linewidth=1.6, label="track (lower run)")
    if t.ground_clearance is not None:
        # the belly: the hull's bottom between the end wheels, its imprint where below 0
        xb = np.linspace(0.0, t.road_wheel_span, 200)
        hull = result.heave + math.tan(math.radians(result.pitch_deg)) * (t.road_wheel_span / 2 - xb)
        yb = E * (t.ground_clearance - hull)
        ax.plot(xb, yb, color="C4", linewidth=2.0, label=f"belly, {result.belly_load:.1f} kN")
        ax.fill_between(xb, yb, 0.0, where=yb < 0, color="C4", alpha=0.35, lw=0)
    ax.axhline(0.0, color="0.5", linewidth=0.8)
    if show_pressure:
        scale = 0.6 * r / max(float(np.max(prof.p)), 1e-300)
        ax.fill_between(prof.x, -E * prof.z, -E * prof.z - scale * prof.p, color="C0", alpha=0.3, label="pressure")
    ax.set_aspect("equal")
    ax.set_xlabel("x from the sprocket-end road-wheel axis (m)")
    ax.set_ylabel(f"height (m), sinkage ×{E:g}")
    ax.set_title(f"general model: cg_offset = {t.cg_offset:g} m, MMP = {result.mmp:.1f} kN/m²")
    ax.legend(fontsize="small", loc="upper right")
    return ax


def plot_vs_cg_offset(cg_offset: Any, wheel_max_pressure: Any, mmp: Any, *, ax: Any = None) -> Any:
    """Each road wheel's maximum pressure and MMP (their mean) against the CG offset.

    Args:
        cg_offset: the offsets, m (positive toward the sprocket end).
        wheel_max_pressure: array (len(cg_offset), N), kN/m², sprocket end first.
        mmp: array (len(cg_offset),), kN/m².

    Returns: the Axes.
    """
    ax = _new_ax(ax)
    cg = np.asarray(cg_offset, dtype=float)
    w = np.asarray(wheel_max_pressure, dtype=float)
    for i in range(w.shape[1]):
        ax.plot(cg, w[:, i], linewidth=1.0, color=_plt().cm.viridis(i / max(1, w.shape[1] - 1)), label=f"wheel {i + 1}")
    ax.plot(cg, np.asarray(mmp, dtype=float), color="k", linewidth=2.2, label="MMP (mean)")
    ax.set_xlabel("CG offset toward the sprocket end (m)")
    ax.set_ylabel("maximum pressure (kN/m²)")
    ax.set_title("per-wheel maximum pressure and MMP against the CG position")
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
