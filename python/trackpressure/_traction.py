"""What the pressure does to mobility (docs/model.md §12): compaction resistance, thrust,
drawbar pull and tractive efficiency against slip, from the predicted pressure distribution
of the whole track-suspension system — and, beside it, from a uniform pressure over the
same contact, the usual simplification."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core
from .errors import ConvergenceError, invalid
from .model import TRAVELS, GeneralResult, Result, Terrain, TrackSystem, check_model, solve

#: which end of the contact leads
FRONTS = ("idler", "sprocket")


@dataclass(frozen=True)
class TractionResult:
    """Tractive performance of the whole vehicle (both tracks) against slip.

    Forces in kN; every array has the shape of ``slip``.

    Attributes:
        slip: the slips i, in [0, 1].
        compaction_resistance: R, the work of pressing the soil down to the largest sinkage,
            ``2 b k z_max^(n+1)/(n+1)`` (both tracks; a soil column is compacted to the
            deepest sinkage it passes under).
        thrust: 2 b ∫ τ dx over the predicted pressure, τ = (c + p tan φ)(1 − e^(−i x'/K)),
            x' from the front of the contact.
        drawbar_pull: thrust − compaction resistance − belly drag.
        belly_drag: what the hull's belly drags where it is pressed into the terrain (the
            general model with a ``ground_clearance``): ``B_b (c ℓ_b + tan φ ∫ p_b dx)``,
            soil–hull friction at the terrain's φ; 0 where the belly is clear of it.
        tractive_efficiency: drawbar_pull (1 − i) / thrust (NaN at i = 0, where thrust = 0).
        drawbar_pull_coefficient: drawbar_pull / W.
        uniform_thrust, uniform_compaction_resistance, uniform_drawbar_pull: the same from a
            uniform pressure W / (2 b ℓ) over the same contact length ℓ (Wong's closed form).
        pressure: the solved state whose pressure is used (the last one with a hitch).
        hitch_height: the drawbar's height above the terrain surface, m, or None.
        pressures: with a hitch, the solved state at each slip (the pull loads the rear).
    """

    slip: np.ndarray
    compaction_resistance: np.ndarray
    thrust: np.ndarray
    drawbar_pull: np.ndarray
    tractive_efficiency: np.ndarray
    drawbar_pull_coefficient: np.ndarray
    uniform_thrust: np.ndarray
    uniform_compaction_resistance: float
    uniform_drawbar_pull: np.ndarray
    contact_length: float
    pressure: Any
    hitch_height: float | None = None
    pressures: tuple[np.ndarray, ...] | None = None
    belly_drag: Any = 0.0

    def summary(self) -> str:
        """A table of the curve: slip, thrust, compaction resistance, drawbar pull and its
        coefficient, tractive efficiency, and the uniform-pressure drawbar pull (kN)."""
        slip = np.atleast_1d(self.slip)
        cols = [np.atleast_1d(np.broadcast_to(c, self.slip.shape)) for c in (
            self.thrust, self.compaction_resistance, self.drawbar_pull, self.drawbar_pull_coefficient,
            self.tractive_efficiency, self.uniform_drawbar_pull)]  # fmt: skip
        lines = [
            f"model {self.pressure.model}"
            + (f", hitch {self.hitch_height:g} m" if self.hitch_height is not None else "")
            + f", contact {self.contact_length:.3f} m",
            f"{'slip':>6} {'thrust kN':>10} {'R_c kN':>8} {'DP kN':>8} {'DP/W':>7} {'eff':>6} {'DP uniform':>10}",
        ]
        for i, v in enumerate(slip):
            t, r, dp, c, e, u = (float(col[i]) for col in cols)
            lines.append(f"{v:6.3f} {t:10.2f} {r:8.2f} {dp:8.2f} {c:7.3f} {e:6.3f} {u:10.2f}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<trackpressure.TractionResult\n{self.summary()}\n>"


def _slips(slip: Any) -> np.ndarray:
    try:
        a = np.asarray(slip, dtype=float)
    except (TypeError, ValueError):
        raise invalid("slip", slip, "a number or an array of numbers in [0, 1]") from None
    if isinstance(slip, bool) or a.size == 0 or not np.all((a >= 0) & (a <= 1)):
        bad = slip if a.ndim == 0 or a.size == 0 else a[~((a >= 0) & (a <= 1))][0]
        raise invalid("slip", bad, "a number or an array of numbers in [0, 1] (NaN is not a slip)")
    return a


def _parts(
    res: Any, track: TrackSystem, terrain: Terrain, slips: np.ndarray, front: str, points: int
) -> tuple[Any, ...]:
    c, tan_phi, k_shear = terrain.shear()
    b, k, n = track.track_width, res.k, res.n
    prof = res.profile(points)
    x, p = prof.x, prof.p
    belly_drag = 0.0
    if isinstance(res, GeneralResult):
        # the shear acts where the track is on the terrain: from the contact's first point
        # to its last (the track lifted at an end carries none)
        inside = (x >= res.contact_start) & (x <= res.contact_end)
        x, p = np.ascontiguousarray(x[inside]), np.ascontiguousarray(p[inside])
        if track.belly_width is not None and res.belly_load > 0:
            belly_drag = track.belly_width * c * res.belly_contact_length + tan_phi * res.belly_load
    # the general model's x runs from the sprocket-end wheel toward the idler; the periodic
    # profile is symmetric, so its direction does not matter
    front_at_max = front == "idler"
    flat = slips.ravel()
    per_width = _core.thrust_per_width(x, p, c, tan_phi, k_shear, flat, front_at_max)
    thrust = 2 * b * per_width.reshape(slips.shape)
    if isinstance(res, GeneralResult) and res.travel is not None:
        # the terrain's memory: the work of each element's loading loop, both tracks
        resistance = 2 * res.compaction_resistance
    else:
        z_max = res.sinkage
        resistance = 2 * b * k * z_max ** (n + 1) / (n + 1)
    length = float(res.contact_length) if isinstance(res, GeneralResult) else float(x[-1] - x[0])
    load = track.weight / 2
    uniform = np.array(
        [2 * _core.uniform_thrust(b, length, load, c, tan_phi, k_shear, float(i)) for i in flat]
    ).reshape(slips.shape)
    p_u = track.weight / (2 * b * length)
    z_u = (p_u / k) ** (1 / n)
    r_u = 2 * b * k * z_u ** (n + 1) / (n + 1)
    return thrust, resistance, uniform, r_u, length, belly_drag


def traction(
    track: TrackSystem,
    terrain: Terrain,
    slip: Any,
    *,
    model: str = "periodic",
    hitch_height: float | None = None,
    front: str | None = None,
    geometry: str = "exact",
    points_per_span: int = 2000,
    pressure: Result | GeneralResult | None = None,
    travel: str | None = None,
    passes: int = 1,
) -> TractionResult:
    """Motion resistance, thrust and drawbar pull against slip for one vehicle on one terrain.

    Args:
        track: the track system.
        terrain: with the shear parameters ``c``, ``phi_deg`` and ``K``.
        slip: a slip or an array of slips in [0, 1].
        model: "periodic" or "general" (the pressure the traction is computed from).
        hitch_height: the drawbar's height above the terrain surface, m. The pull's pitching
            moment then moves the load toward the rear; solved in the general model together
            with the traction at each slip (docs/model.md §12.3). None: no such moment.
        front: which end leads, "idler" (default: the sprocket at the rear) or "sprocket";
            the shear displacement is counted from the front of the contact. With
            ``travel`` it follows from it (and must agree where given).
        points_per_span: sampling of the predicted profile the thrust is integrated over.
        pressure: the solution of this design on this terrain with this model, if already
            solved (``tp.solve(track, terrain, model=model)``): its pressure is used, not
            solved again. Not with a ``hitch_height`` (the pull moves the pressure).
        travel, passes: the terrain's memory (general model; see :func:`trackpressure.solve`):
            the pressure under unloading and reloading, and the compaction resistance the
            work of each element's loading loop (``compaction_resistance`` of the solution).
            With a ``hitch_height``, one pass.

    Raises:
        ValueError: a slip outside [0, 1], missing shear parameters, a bad input.
        ConvergenceError: the pressure could not be solved.
    """
    if not isinstance(track, TrackSystem):
        raise TypeError(f"track must be a trackpressure.TrackSystem, not {type(track).__name__}")
    if not isinstance(terrain, Terrain):
        raise TypeError(f"terrain must be a trackpressure.Terrain, not {type(terrain).__name__}")
    check_model(model)
    if travel is not None:
        leads = {"sprocket-first": "sprocket", "idler-first": "idler"}.get(travel)
        if leads is None:
            raise invalid("travel", travel, f"one of {TRAVELS} (the end that meets the terrain first)")
        if front is not None and front != leads:
            raise ValueError(
                f"front = {front!r} contradicts travel = {travel!r}: the end that leads is one idea; give one of them"
            )
        front = leads
    elif front is None:
        front = "idler"
    if front not in FRONTS:
        raise invalid("front", front, f"one of {FRONTS}")
    if isinstance(points_per_span, bool) or not isinstance(points_per_span, numbers.Integral) or points_per_span < 50:
        raise invalid("points_per_span", points_per_span, "an integer >= 50")
    slips = _slips(slip)
    terrain.shear()  # the missing shear parameters named before any work
    if hitch_height is not None:
        if pressure is not None:
            raise ValueError("pressure cannot be given with a hitch_height: the pull moves the pressure")
        h = float(hitch_height)
        if not (math.isfinite(h) and h >= 0):
            raise invalid("hitch_height", hitch_height, "a finite number >= 0 m above the terrain surface")
        if model != "general":
            raise ValueError("hitch_height needs model='general' (the pull pitches the vehicle)")
        if passes != 1:
            raise invalid("passes", passes, "1 with a hitch_height (one pass, pulling)")
        return _with_hitch(track, terrain, slips, h, front, points_per_span, travel)
    if pressure is None:
        res = solve(track, terrain, geometry=geometry, model=model, travel=travel, passes=passes)
    else:
        same = pressure.track == track and pressure.terrain == terrain and pressure.model == model
        same = same and getattr(pressure, "travel", None) == travel
        same = same and len(getattr(pressure, "pass_results", (pressure,))) == passes
        if not same or (model == "periodic" and pressure.geometry != geometry):
            raise ValueError(
                "pressure is the solution of another design, terrain, model, geometry, travel or "
                "number of passes: give tp.solve(track, terrain, model=model, ...) of this one, or None"
            )
        res = pressure
    thrust, resistance, uniform, r_u, length, drag = _parts(res, track, terrain, slips, front, points_per_span)
    return _result(track, slips, thrust, np.full(slips.shape, resistance), uniform, r_u, length, res, None, None, drag)


def _result(
    track: TrackSystem,
    slips: np.ndarray,
    thrust: np.ndarray,
    resistance: Any,
    uniform: np.ndarray,
    r_u: float,
    length: float,
    res: Any,
    hitch: float | None,
    pressures: Any,
    belly_drag: Any = 0.0,
) -> TractionResult:
    dp = thrust - resistance - belly_drag
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(thrust > 0, dp * (1 - slips) / thrust, np.nan)
    return TractionResult(
        slip=slips,
        compaction_resistance=np.asarray(resistance),
        thrust=thrust,
        drawbar_pull=dp,
        tractive_efficiency=eta,
        drawbar_pull_coefficient=dp / track.weight,
        uniform_thrust=uniform,
        uniform_compaction_resistance=r_u,
        uniform_drawbar_pull=uniform - r_u,
        contact_length=length,
        pressure=res,
        hitch_height=hitch,
        pressures=pressures,
        belly_drag=belly_drag,
    )


def _with_hitch(
    track: TrackSystem,
    terrain: Terrain,
    slips: np.ndarray,
    h: float,
    front: str,
    points: int,
    travel: str | None = None,
) -> TractionResult:
    """At each slip, the drawbar pull DP at height h pitches the vehicle: the terrain's
    resultant moves toward the rear so that 2b ∫ p (x − x_G) dx = ∓ DP (h + s) (rear toward
    the smaller x when the idler leads). DP depends on the pressure through the thrust:
    the moment M that the pull of the pressure solved at M implies, by secant steps, each
    a general solve with that pitching moment started from the last, from the previous
    slip's moment."""
    sign = -1.0 if front == "idler" else 1.0
    k = terrain.k_for(track.track_width)
    thrusts, resist, uniforms, states, drags = [], [], [], [], []
    flat = slips.ravel()
    r_u = length = math.nan
    last: list[Any] = [None]
    core = track._checked()
    memory = None if travel is None else (*terrain.memory(), travel, 0.0)

    def gap(i: float, moment: float) -> tuple[float, Any]:
        """G(M) = ∓ DP(M) (h + s(M)) / 2 − M at slip i: the pitch moment per track (half the
        pull at the lever arm from the hitch to the interface) the pressure solved at M
        implies, less M; zero at the solution. Each solve starts from the last one."""
        sol = _core.solve_general(core, k, terrain.n, moment, False, last[0], memory)
        last[0] = sol
        res = GeneralResult(track, terrain, k, sol, travel=travel)
        parts = _parts(res, track, terrain, np.array([i]), front, points)
        f, r, _, _, _, drag = parts
        dp = float(f[0] - r - drag)
        lever = 0.5 * (h + res.sinkage)
        # stop where the pull it implies has settled to 1e-11 W
        return sign * dp * lever - moment, (res, parts, 1e-11 * track.weight * lever)

    m_start = 0.0  # the previous slip's moment: it moves little from one slip to the next
    for i in flat:
        # G(M) = 0 from the previous slip's moment: secant steps, the first the fixed-point
        # step M + G(M). G's slope is −1 plus the pull's weak dependence on M (|dDP/dM| ≪ 1),
        # so the secant step stays near the fixed-point step; where it does not, the
        # fixed-point step is taken. Once G has changed sign the root is kept bracketed
        # (bisection where a step would leave the bracket): the thrust's quadrature jumps by
        # its own error (~1e-5 of DP) where the contact gains or loses a piece, so G may have
        # no zero, only a sign change, there; a bracket of width 1e-12 |M| then ends it.
        x0 = m_start
        g0, state0 = gap(i, x0)
        pos = (x0, g0, state0) if g0 > 0 else None
        neg = (x0, g0, state0) if g0 < 0 else None
        x1 = x0 + g0
        failed = 0
        for _ in range(100):
            try:
                g1, state = gap(i, x1)
            except ConvergenceError as e:
                failed += 1
                if failed > 8:  # (a failed solve costs a cold one's continuation)
                    if pos is not None and neg is not None:
                        # the balance changes sign across a sliver of moments the pressure
                        # does not solve in (seen at a leading wheel's lift-off, n < 1):
                        # said so, with the bracket and its two sides
                        lo, hi = sorted((pos[:2], neg[:2]))
                        raise ConvergenceError(
                            f"the drawbar pull at hitch_height = {h} m did not settle at slip {i}: "
                            f"its pitch moment lies between {lo[0]:.9g} and {hi[0]:.9g} kN m (the "
                            f"moment balance off by {lo[1]:.3g} and {hi[1]:.3g} kN m there), where the "
                            f"pressure does not solve: {e}"
                        ) from e
                    raise
                # a moment the solver does not reach (just past a wheel's lift-off, n < 1):
                # back toward the last one it solved; where the two meet, the root lies on
                # that boundary, and the last solved state is taken if it is the root to
                # 1e-6 of its moment
                if abs(x1 - x0) > 1e-12 * max(1.0, abs(x0)):
                    x1 = 0.5 * (x0 + x1)
                    continue
                if abs(g0) > 1e-6 * max(1.0, abs(x0)):
                    raise
                x1, g1, state = x0, g0, state0
                break
            if abs(g1) <= state[2]:
                break
            if g1 > 0:
                pos = (x1, g1, state)
            else:
                neg = (x1, g1, state)
            if pos is not None and neg is not None and abs(pos[0] - neg[0]) <= 1e-12 * max(1.0, abs(x1)):
                x1, g1, state = min(pos, neg, key=lambda e: abs(e[1]))
                break
            fixed = g1  # the fixed-point step
            step = -g1 * (x1 - x0) / (g1 - g0) if g1 != g0 else fixed
            if not (math.isfinite(step) and 0.5 * abs(fixed) <= abs(step) <= 2.0 * abs(fixed) and step * fixed > 0):
                step = fixed
            x0, g0, state0 = x1, g1, state
            x1 = x1 + step
            if pos is not None and neg is not None and not (min(pos[0], neg[0]) < x1 < max(pos[0], neg[0])):
                x1 = 0.5 * (pos[0] + neg[0])
        else:
            raise ConvergenceError(
                f"the drawbar pull at hitch_height = {h} m did not settle at slip {i}: the pitch moment "
                f"{x1:.6g} kN m still changes by {g1:.3g}"
            )
        m_start = x1
        res, (f, r, u, r_u, length, drag), _ = state
        thrusts.append(float(f[0]))
        resist.append(r)
        uniforms.append(float(u[0]))
        states.append(res)
        drags.append(drag)
    shape = slips.shape
    return _result(
        track,
        slips,
        np.array(thrusts).reshape(shape),
        np.array(resist).reshape(shape),
        np.array(uniforms).reshape(shape),
        r_u,
        length,
        states[-1],
        h,
        tuple(states),
        np.array(drags).reshape(shape),
    )


@dataclass(frozen=True)
class TractionSweep:
    """Traction over design × terrain points at every slip (both tracks, kN), from either
    model's pressure (docs/model.md §12.2).

    Attributes:
        slip: the slips (1-D).
        shape: the points' shape ((terrains?,) + the broadcast shape of the varied fields).
        thrust, drawbar_pull, drawbar_pull_coefficient, tractive_efficiency: arrays of
            ``shape + (len(slip),)``; compaction_resistance: of ``shape`` (with a
            ``hitch_height``, which moves the pressure with the pull, also per slip).
        status: 0 converged, 1 invalid input, 2 not converged, 3 outside the model (NaN
            outputs there);
        messages: {index tuple: message}; inputs: {name: array of ``shape``}.
    """

    slip: np.ndarray
    shape: tuple[int, ...]
    thrust: np.ndarray
    drawbar_pull: np.ndarray
    drawbar_pull_coefficient: np.ndarray
    tractive_efficiency: np.ndarray
    compaction_resistance: np.ndarray
    status: np.ndarray
    messages: dict[tuple[int, ...], str]
    inputs: dict[str, np.ndarray]


def traction_sweep(
    track: TrackSystem,
    terrain: Terrain | list[Terrain],
    slip: Any,
    *,
    geometry: str = "exact",
    threads: int | None = None,
    model: str = "periodic",
    hitch_height: float | None = None,
    front: str = "idler",
    **vary: Any,
) -> TractionSweep:
    """Traction of many designs (TrackSystem fields varied, broadcast like ``tp.sweep``) on
    one or several terrains at every slip. With the periodic model in the Rust core: each
    point's pressure by the periodic solver in warm-started lines, its thrust integrated over
    its solved curve on fixed nodes (the periods as a geometric series), so a slip costs a
    few exponentials. With ``model="general"`` (``cg_offset`` among the fields; a
    ``hitch_height`` and the ``front`` as for :func:`traction`) each point is
    :func:`traction` of its design, point by point (milliseconds a point). A bad point gets
    a status and a message, not an exception."""
    from ._sweep import _terrain_k_n
    from .batching import as_array, broadcast_shape, check_geometry_and_fields, check_threads
    from .model import check_model

    check_model(model)
    if model == "general":
        return _general_traction_sweep(track, terrain, slip, hitch_height, front, vary)
    if hitch_height is not None:
        raise ValueError("hitch_height needs model='general' (the pull pitches the hull)")

    if not isinstance(track, TrackSystem):
        raise TypeError(f"track must be a trackpressure.TrackSystem, not {type(track).__name__}")
    terrains = [terrain] if isinstance(terrain, Terrain) else list(terrain)
    if not terrains or not all(isinstance(t, Terrain) for t in terrains):
        raise TypeError("terrain must be a trackpressure.Terrain or a non-empty list of them")
    if not track.is_periodic:
        raise ValueError("traction_sweep uses the periodic model: this track system needs model='general'")
    check_geometry_and_fields(geometry, vary)
    threads = check_threads(threads)
    slips = np.ascontiguousarray(_slips(slip), dtype=np.float64).ravel()
    for terr in terrains:
        terr.shear()
    arrays = {name: as_array(name, v) for name, v in vary.items()}
    inner = broadcast_shape(arrays)
    m = math.prod(inner)
    flat = {
        n_: np.ascontiguousarray(np.broadcast_to(a, inner), dtype=np.float64).reshape(-1) for n_, a in arrays.items()
    }
    lead = (len(terrains),) if not isinstance(terrain, Terrain) else ()
    shape = lead + inner
    ns = len(slips)
    thrust = np.full((len(terrains) * m, ns), np.nan)
    pull = np.full((len(terrains) * m, ns), np.nan)
    resist = np.full(len(terrains) * m, np.nan)
    weight = np.full(len(terrains) * m, np.nan)
    status = np.zeros(len(terrains) * m, dtype=np.uint8)
    messages: dict[tuple[int, ...], str] = {}
    for ei, terr in enumerate(terrains):
        c, tan_phi, k_shear = terr.shear()
        kk, nn = _terrain_k_n(terr, flat, track)
        out = _core.traction_batch(track._core_dict(), flat, kk, nn, slips, c, tan_phi, k_shear, geometry, threads)
        sl = slice(ei * m, (ei + 1) * m)
        thrust[sl] = np.broadcast_to(out["thrust"], (m, ns))
        pull[sl] = np.broadcast_to(out["drawbar_pull"], (m, ns))
        resist[sl] = np.broadcast_to(out["compaction_resistance"], (m,))
        weight[sl] = np.broadcast_to(out["weight"], (m,))
        status[sl] = np.broadcast_to(out["status"], (m,))
        for i, msg in out["messages"]:
            index = tuple(int(j) for j in np.unravel_index(ei * m + i, shape)) if shape else ()
            messages[index] = msg
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(thrust > 0, pull * (1 - slips) / thrust, np.nan)
    return _sweep_result(slips, shape, arrays, thrust, pull, pull / weight[:, None], eta, resist, status, messages)


def _sweep_result(
    slips: np.ndarray,
    shape: tuple[int, ...],
    arrays: dict[str, np.ndarray],
    thrust: np.ndarray,
    pull: np.ndarray,
    coef: np.ndarray,
    eta: np.ndarray,
    resist: np.ndarray,
    status: np.ndarray,
    messages: dict[tuple[int, ...], str],
) -> TractionSweep:
    """A :class:`TractionSweep` of flat per-point arrays (points x slips), shaped."""
    ns = len(slips)
    return TractionSweep(
        slip=slips,
        shape=shape,
        thrust=thrust.reshape(shape + (ns,)),
        drawbar_pull=pull.reshape(shape + (ns,)),
        drawbar_pull_coefficient=coef.reshape(shape + (ns,)),
        tractive_efficiency=eta.reshape(shape + (ns,)),
        compaction_resistance=resist.reshape(shape + resist.shape[1:]),
        status=status.reshape(shape),
        messages=messages,
        inputs={name: np.broadcast_to(a, shape).copy() for name, a in arrays.items()},
    )


def _general_traction_sweep(
    track: TrackSystem,
    terrain: Terrain | list[Terrain],
    slip: Any,
    hitch_height: float | None,
    front: str,
    vary: dict[str, Any],
) -> TractionSweep:
    """:func:`traction_sweep` with the general model: :func:`traction` point by point."""
    from .batching import (
        INVALID_INPUT,
        NOT_CONVERGED,
        OUTSIDE_MODEL,
        as_array,
        broadcast_shape,
        check_geometry_and_fields,
    )
    from .errors import ConvergenceError, OutsideModelError

    if not isinstance(track, TrackSystem):
        raise TypeError(f"track must be a trackpressure.TrackSystem, not {type(track).__name__}")
    terrains = [terrain] if isinstance(terrain, Terrain) else list(terrain)
    if not terrains or not all(isinstance(t, Terrain) for t in terrains):
        raise TypeError("terrain must be a trackpressure.Terrain or a non-empty list of them")
    check_geometry_and_fields("exact", vary, "general")
    slips = np.ascontiguousarray(_slips(slip), dtype=np.float64).ravel()
    for terr in terrains:
        terr.shear()
    arrays = {name: as_array(name, v) for name, v in vary.items()}
    inner = broadcast_shape(arrays)
    lead = (len(terrains),) if not isinstance(terrain, Terrain) else ()
    shape = lead + inner
    total, ns = math.prod(shape), len(slips)
    thrust, pull = np.full((total, ns), np.nan), np.full((total, ns), np.nan)
    coef, eta = np.full((total, ns), np.nan), np.full((total, ns), np.nan)
    # (with a hitch the pressure, and so the compaction resistance, changes with the slip)
    resist = np.full((total, ns) if hitch_height is not None else total, np.nan)
    status = np.zeros(total, dtype=np.uint8)
    messages: dict[tuple[int, ...], str] = {}
    views = {name: np.broadcast_to(a, inner) for name, a in arrays.items()}
    for flat in range(total):
        index = tuple(int(j) for j in np.unravel_index(flat, shape)) if shape else ()
        terr = terrains[index[0]] if lead else terrains[0]
        inner_index = index[len(lead) :]
        try:
            fields = {name: float(v[inner_index]) for name, v in views.items()}
            design = track.replace(**{k: (int(v) if k in ("road_wheels", "rollers") and v == int(v) else v)
                                      for k, v in fields.items()})  # fmt: skip
            tr = traction(design, terr, slips, model="general", hitch_height=hitch_height, front=front)
        except OutsideModelError as e:
            status[flat], messages[index] = OUTSIDE_MODEL, str(e)
            continue
        except ConvergenceError as e:
            status[flat], messages[index] = NOT_CONVERGED, str(e)
            continue
        except ValueError as e:
            status[flat], messages[index] = INVALID_INPUT, str(e)
            continue
        thrust[flat], pull[flat] = tr.thrust, tr.drawbar_pull
        coef[flat], eta[flat] = tr.drawbar_pull_coefficient, tr.tractive_efficiency
        r = np.broadcast_to(tr.compaction_resistance, slips.shape)
        resist[flat] = r if hitch_height is not None else r[0]
    return _sweep_result(slips, shape, arrays, thrust, pull, coef, eta, resist, status, messages)


__all__ = ["FRONTS", "TractionResult", "TractionSweep", "traction", "traction_sweep"]
