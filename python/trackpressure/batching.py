"""The batch layer that local, streamed and Dask sweeps share, for both models: input
checks and conversion, broadcasting, chunking in whole warm-start lines, each model's
output table and its call into the core (:class:`Engine`), and the collector that turns
the core's answers into a :class:`~trackpressure.SweepResult`."""

from __future__ import annotations

import math
import numbers
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _core
from ._params import PARAMETERS
from .errors import invalid
from .model import WRAP_TENSIONS, check_geometry

if TYPE_CHECKING:
    from ._sweep import SweepResult
    from .model import TrackSystem

#: the TrackSystem fields a sweep can vary (those of sweep "general" only with model="general")
VARIABLE = tuple(name for name, spec in PARAMETERS.items() if spec.sweep != "no")
GENERAL_ONLY = tuple(name for name, spec in PARAMETERS.items() if spec.sweep == "general")
#: the outputs of a solve, in the core's column order
OUTPUTS: tuple[str, ...] = tuple(_core.OUTPUT_COLUMNS)

#: Per-point status codes of a sweep.
CONVERGED, INVALID_INPUT, NOT_CONVERGED, OUTSIDE_MODEL = 0, 1, 2, 3
STATUS_NAMES = {
    CONVERGED: "converged",
    INVALID_INPUT: "invalid input",
    NOT_CONVERGED: "not converged",
    OUTSIDE_MODEL: "outside the model",
}
STATUS_DOC = ("1", "0 converged, 1 invalid input, 2 not converged, 3 outside the model (OutsideModelError)")
FLAGS_DOC = ("1", "bit 1: sinkage >= wheel radius, bit 2: slope > 20 deg")


#: A sweep output of the soil stress: ``sigma_z_max@0.4`` is the largest vertical stress
#: under a track at 0.4 m depth (:func:`trackpressure.soil_stress_max`, concentration
#: :data:`SOIL_CONCENTRATION`), kN/m²; it needs the track system's ``track_gauge``.
SOIL_OUTPUT = re.compile(r"^sigma_z_max@((?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)$")

#: Fröhlich's concentration factor of a sweep's soil-stress outputs.
SOIL_CONCENTRATION = 4.0


def soil_depth(name: str) -> float | None:
    """The depth (m) of a soil-stress output name, or None for any other name."""
    m = SOIL_OUTPUT.match(name)
    return float(m.group(1)) if m and math.isfinite(float(m.group(1))) else None


class Engine:
    """One model as a sweep sees it: its output table (name, unit, long name, and the
    extra dimension: none, ``wheel`` or ``span``, from the core), the soil-stress outputs
    ``sigma_z_max@DEPTH`` beside them, and its batch call."""

    def __init__(self, model: str):
        self.model = model
        table = _core.output_table(model)
        self.outputs: tuple[str, ...] = tuple(r["name"] for r in table)
        #: {output: (unit, long name)}
        self.docs: dict[str, tuple[str, str]] = {r["name"]: (r["unit"], r["long_name"]) for r in table}
        #: {output: "" | "wheel" | "span"}
        self.per: dict[str, str] = {r["name"]: r["per"] for r in table}
        #: the outputs a sweep's ``sensitivities=True`` differentiates
        self.sens_outputs: tuple[str, ...] = tuple(
            _core.SENS_OUTPUTS if model == "periodic" else _core.GENERAL_SENS_OUTPUTS
        )
        #: the points of the core's warm-start lines of a grid (chunks are whole lines)
        self.line: int = _core.BATCH_LINE if model == "periodic" else _core.BATCH_GENERAL_LINE

    def kept(self, outputs: Any) -> tuple[str, ...]:
        """The outputs a sweep keeps: all, or the named ones (each once, in the order given)."""
        if outputs is None:
            return self.outputs
        if isinstance(outputs, str):
            outputs = (outputs,)
        names = tuple(outputs)
        bad = [o for o in names if o not in self.outputs and soil_depth(o) is None]
        if bad or not names or len(set(names)) != len(names):
            raise invalid(
                "outputs",
                outputs,
                f"a non-empty sequence of distinct output names of the {self.model} model from {self.outputs} "
                "or 'sigma_z_max@DEPTH' (the soil stress at a depth in m) "
                "(not an output of it: " + ", ".join(map(repr, bad)) + ")",
            )
        return names

    def doc(self, name: str) -> tuple[str, str]:
        """(unit, long name) of an output."""
        depth = soil_depth(name)
        if depth is not None:
            return (
                "kN/m^2",
                f"largest vertical stress in the soil under a track at {depth:g} m depth "
                f"(concentration {SOIL_CONCENTRATION:g})",
            )
        return self.docs[name]

    def per_of(self, name: str) -> str:
        """The extra dimension of an output: "", "wheel" or "span"."""
        return "" if soil_depth(name) is not None else self.per[name]

    def extra(self, name: str, wheels: int) -> tuple[int, ...]:
        """The extra trailing shape of output ``name`` for track systems of at most ``wheels``
        road wheels."""
        per = self.per_of(name)
        return (wheels,) if per == "wheel" else (wheels - 1,) if per == "span" else ()

    def solve(
        self,
        base: Any,
        fields: dict[str, np.ndarray],
        k: np.ndarray,
        n: np.ndarray,
        geometry: str,
        threads: int | None,
        kept: tuple[str, ...],
        *,
        order: np.ndarray | None = None,
        sensitivities: bool = False,
        wheels: int | None = None,
        wrap_tension: str = "continuous",
        memory: Memory | None = None,
    ) -> dict[str, Any]:
        """The core's batch over the points (arrays of one length, or 1): with ``order``, the
        points ``order[i]`` of the inputs in that order (the answer in that order too).
        Returns ``columns`` {output: array of the points (x extra)}, ``status``, ``flags``,
        ``messages`` [(i, text)] and, if asked, the sensitivities."""
        soil = [o for o in kept if soil_depth(o) is not None]
        # (a sweep of soil outputs alone still needs the core's statuses: one output kept)
        core_kept = tuple(o for o in kept if o not in soil) or (self.outputs[0],)
        if self.model == "periodic":
            asked = None if core_kept == self.outputs else list(core_kept)
            out = dict(
                _core.solve_batch(base, fields, k, n, geometry, threads, sensitivities, asked, order is not None, order)
            )
            table = np.asarray(out.pop("table"))
            out["columns"] = dict(zip(core_kept, table))
        else:
            if order is not None:
                # (the general batch reads its points as given: gathered here)
                fields = {name: a if len(a) == 1 else a[order] for name, a in fields.items()}
                k = k if len(k) == 1 else k[order]
                n = n if len(n) == 1 else n[order]
                order = None
            exact = wrap_tension == "exact"
            out = dict(
                _core.solve_general_batch(
                    base, fields, k, n, threads, list(core_kept), wheels, exact, sensitivities, memory
                )
            )
        columns: dict[str, Any] = dict(out["columns"])  # type: ignore[call-overload]
        if soil:
            columns.update(self._soil(base, fields, k, n, order, out, soil, geometry, wrap_tension, memory))
        out["columns"] = {o: columns[o] for o in kept}
        return out

    def _soil(
        self,
        base: Any,
        fields: dict[str, np.ndarray],
        k: np.ndarray,
        n: np.ndarray,
        order: np.ndarray | None,
        out: dict[str, Any],
        names: list[str],
        geometry: str,
        wrap_tension: str,
        memory: Memory | None = None,
    ) -> dict[str, np.ndarray]:
        """The soil-stress outputs of the converged points of a batch answer, each point
        solved again and its profile's stress computed (NaN elsewhere; a point whose track
        system has no ``track_gauge`` gets a message)."""
        from .model import Terrain, TrackSystem, solve
        from .soil import soil_stress_max

        status = np.asarray(out["status"])
        depths = np.array([soil_depth(o) for o in names], dtype=float)
        cols = np.full((len(names), len(status)), np.nan)
        fixed = dict(base) if isinstance(base, dict) else base.as_dict()
        messages = list(out["messages"])
        for j in np.flatnonzero(status == CONVERGED):
            i = int(j if order is None else order[j])
            at = {name: float(a[0] if len(a) == 1 else a[i]) for name, a in fields.items()}
            if "road_wheels" in at:
                at["road_wheels"] = int(at["road_wheels"])
            if "rollers" in at:
                at["rollers"] = int(at["rollers"])
            track = TrackSystem(**{**fixed, **at})
            if track.track_gauge is None:
                messages.append((int(j), "sigma_z_max needs the track system's track_gauge (m)"))
                continue
            k0, au, travel, passes = memory if memory is not None else (None, None, None, 1)
            terr = Terrain(k=float(k[0] if len(k) == 1 else k[i]), n=float(n[0] if len(n) == 1 else n[i]), k0=k0, Au=au)
            res: Any = (
                solve(track, terr, geometry=geometry)
                if self.model == "periodic"
                else solve(track, terr, model="general", wrap_tension=wrap_tension, travel=travel, passes=passes)
            )
            cols[:, j] = soil_stress_max(res, depths, concentration=SOIL_CONCENTRATION).sigma_z_max
        out["messages"] = messages
        return dict(zip(names, cols))


ENGINES = {model: Engine(model) for model in ("periodic", "general")}


def as_array(name: str, v: Any) -> np.ndarray:
    """A sweep input as an aligned float64 array: real numbers only (no strings, booleans or
    complex numbers converted behind the user's back)."""

    def bad() -> ValueError:
        # (made only when raised: the repr of a large array costs more than the check)
        return ValueError(f"{name} = {v!r} is invalid: must be a real number or an array of real numbers")

    if isinstance(v, (str, bytes, bool)):
        raise bad()
    try:
        a = np.asarray(v)
    except (TypeError, ValueError, OverflowError):
        raise bad() from None
    if a.dtype.kind not in "iuf":
        if a.dtype.kind == "O":
            try:
                return as_array(name, np.array([_real(name, x) for x in a.ravel()]).reshape(a.shape))
            except ValueError:
                raise bad() from None
        raise bad()
    try:
        return np.require(a.astype(np.float64, copy=False), np.float64, ["C", "A"])
    except OverflowError:
        raise bad() from None


def _real(name: str, x: Any) -> float:
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise ValueError(name)
    return float(x)


def kept_outputs(outputs: Any, model: str = "periodic") -> tuple[str, ...]:
    """The outputs a sweep of ``model`` keeps: all, or the named ones (each once, in order)."""
    return ENGINES[model].kept(outputs)


def check_threads(threads: Any) -> int | None:
    """The thread count of a sweep: None, or an integer in [1, 4 x the cores]."""
    if threads is None:
        return None
    most = 4 * (os.cpu_count() or 1)
    if isinstance(threads, (bool, np.bool_)) or not isinstance(threads, (int, np.integer)) or not 1 <= threads <= most:
        raise invalid("threads", threads, f"None or an integer in [1, {most}] (4 x the cores)")
    return int(threads)


def check_geometry_and_fields(geometry: str, vary: dict[str, Any], model: str = "periodic") -> None:
    check_geometry(geometry)
    for name in vary:
        if name not in VARIABLE:
            raise ValueError(f"{name!r} cannot be varied in a sweep: must be one of {VARIABLE}")
    for name in GENERAL_ONLY:
        if model == "periodic" and name in vary:
            raise ValueError(
                f"{name} can only be varied with model='general' (the periodic model has the CG at the middle)"
            )


def check_model_choices(tracks: Sequence[TrackSystem], model: str, geometry: str) -> None:
    """What the model can do with these track systems: the periodic model refuses the
    designs it cannot represent (naming the general model), the general one the
    linearized geometry."""
    if model == "periodic":
        for tr in tracks:
            if not tr.is_periodic:
                raise ValueError(
                    "model = 'periodic' cannot represent a track system with a CG offset, unequal wheel "
                    "spacing or unequal springs: use model='general'"
                )
    elif geometry != "exact":
        raise ValueError(f"geometry = {geometry!r} is invalid with model='general': must be 'exact'")


#: a sweep's terrain memory: (k0 kN/m^3, Au kN/m^4, travel, passes)
Memory = tuple[float, float, str, int]


def memory_spec(
    model: str,
    travel: str | None,
    passes: int,
    k0: float | None,
    Au: float | None,
    terrains: Sequence[Any] = (),
) -> Memory | None:
    """A sweep's terrain memory, checked: None without ``travel``; its unloading parameters
    from ``k0`` and ``Au`` or, where not given, from the sweep's terrains (one pair for all)."""
    from .model import TRAVELS, Terrain

    if travel is None:
        if passes != 1 or k0 is not None or Au is not None:
            raise ValueError("passes, k0 and Au (the terrain's memory) need travel='sprocket-first' or 'idler-first'")
        return None
    if travel not in TRAVELS:
        raise invalid("travel", travel, f"one of {TRAVELS} (the end that meets the terrain first)")
    if isinstance(passes, bool) or not isinstance(passes, numbers.Integral) or passes < 1:
        raise invalid("passes", passes, "an integer >= 1")
    if model != "general":
        raise ValueError(f"travel = {travel!r} (the terrain's memory) needs model='general'")
    if k0 is None and Au is None and terrains:
        pairs = {(t.k0, t.Au) for t in terrains}
        if len(pairs) > 1:
            raise ValueError("the sweep's terrains differ in k0 and Au: give k0= and Au= for the sweep")
        k0, Au = pairs.pop()
    pair = Terrain(k=1.0, n=1.0, k0=k0, Au=Au).memory()
    return (pair[0], pair[1], travel, int(passes))


def check_wrap_tension(wrap_tension: Any, model: str) -> None:
    """The general model's wrap tension choice, checked (the periodic model's is the paper's)."""
    if wrap_tension not in WRAP_TENSIONS:
        raise invalid("wrap_tension", wrap_tension, f"one of {WRAP_TENSIONS}")
    if wrap_tension != "continuous" and model != "general":
        raise ValueError("wrap_tension = 'exact' needs model='general' (the periodic model is the paper's)")


def most_wheels(tracks: Sequence[TrackSystem], road_wheels: np.ndarray | None = None) -> int:
    """The most road wheels any point of a sweep has (the width of its per-wheel outputs)."""
    wheels = max(t.road_wheels for t in tracks)
    if road_wheels is not None:
        # (only counts the core accepts: the others are invalid points)
        valid = road_wheels[(road_wheels >= 2) & (road_wheels <= 10_000) & (road_wheels == np.round(road_wheels))]
        if valid.size:
            wheels = max(wheels, int(valid.max()))
    return wheels


@dataclass(frozen=True)
class Plan:
    """A sweep of one track system over k, n and varied fields, checked: what a streamed or
    a Dask sweep hands out in chunks."""

    track: Any
    #: k, n and the varied fields, un-broadcast
    arrays: dict[str, np.ndarray]
    shape: tuple[int, ...]
    model: str
    geometry: str
    wrap_tension: str
    #: the outputs kept
    kept: tuple[str, ...]
    #: the width of the per-wheel outputs
    wheels: int
    #: the terrain's memory (:func:`memory_spec`), or None
    memory: Memory | None = None

    @property
    def engine(self) -> Engine:
        return ENGINES[self.model]

    @property
    def ordered_by(self) -> list[str]:
        """The inputs an unstructured sweep of the periodic model is ordered by."""
        return unstructured_inputs(self.arrays, self.shape) if self.model == "periodic" else []


def plan(
    track: Any,
    k: Any,
    n: Any,
    vary: dict[str, Any],
    *,
    model: str,
    geometry: str,
    wrap_tension: str,
    outputs: Any,
    what: str,
    memory: Memory | None = None,
) -> Plan:
    """The checked :class:`Plan` of a sweep of one track system (``what`` names the sweep in
    the error for a list of them)."""
    from .model import TrackSystem, check_model

    if not isinstance(track, TrackSystem):
        raise TypeError(f"{what} takes one trackpressure.TrackSystem (vary its fields with keywords)")
    check_model(model)
    check_geometry_and_fields(geometry, vary, model)
    check_model_choices([track], model, geometry)
    check_wrap_tension(wrap_tension, model)
    arrays = {"k": as_array("k", k), "n": as_array("n", n)}
    arrays.update({name: as_array(name, v) for name, v in vary.items()})
    shape = broadcast_shape(arrays)
    wheels = most_wheels([track], np.asarray(arrays["road_wheels"]).ravel() if "road_wheels" in arrays else None)
    return Plan(track, arrays, shape, model, geometry, wrap_tension, ENGINES[model].kept(outputs), wheels, memory)


def broadcast_shape(arrays: dict[str, np.ndarray]) -> tuple[int, ...]:
    try:
        return tuple(np.broadcast_shapes(*(a.shape for a in arrays.values()))) if arrays else ()
    except ValueError:
        shapes = {name: a.shape for name, a in arrays.items()}
        raise ValueError(f"the sweep inputs do not broadcast together: shapes {shapes}") from None


def whole_lines(value: Any, default: int, name: str, line: int | None = None) -> int:
    """Points per call into the core, rounded up to whole warm-start lines (so that the
    results do not depend on it): lines of ``line`` points (default the core's lines of a
    periodic grid; an unstructured sweep's are ``_core.BATCH_NEIGHBOUR_LINE``, a general
    sweep's ``_core.BATCH_GENERAL_LINE``, each whole lines of a periodic grid's too)."""
    c = default if value is None else value
    if isinstance(c, bool) or not isinstance(c, int) or c < 1:
        raise invalid(name, value, "an integer >= 1")
    line = _core.BATCH_LINE if line is None else line
    return max(line, -(-c // line) * line)


def unstructured_inputs(arrays: dict[str, np.ndarray], shape: tuple[int, ...]) -> list[str]:
    """The inputs an unstructured sweep is ordered by: for a 1-D sweep with two or more
    per-point inputs (no grid structure to follow), their names, n first (it changes the
    solution most), then k, then the fields; otherwise none."""
    m = math.prod(shape)
    if len(shape) != 1 or m < 2 * _core.BATCH_LINE:
        return []
    varying = sorted(
        (name for name, a in arrays.items() if a.size == m and a.size > 1),
        key=lambda v: {"n": 0, "k": 1}.get(v, 2),
    )
    return varying if len(varying) >= 2 else []


def points_order(flat: dict[str, np.ndarray], names: list[str], threads: int | None) -> np.ndarray | None:
    """The order to solve the flat points in (:func:`solve_order` over the inputs ``names``,
    ln k for a positive k), or None when there are none or too few points to order."""
    if not names or len(flat[names[0]]) < 2 * _core.BATCH_LINE:
        return None
    cols = [np.log(flat[v]) if v == "k" and np.all(flat[v] > 0) else flat[v] for v in names]
    return solve_order(cols, threads, [ORDER_WEIGHTS.get(v, 1) for v in names])


def solve_points(
    base: Any,
    part: dict[str, np.ndarray],
    ordered_by: list[str],
    geometry: str,
    threads: int | None,
    kept: tuple[str, ...] = OUTPUTS,
    model: str = "periodic",
    wheels: int | None = None,
    wrap_tension: str = "continuous",
    memory: Memory | None = None,
) -> dict[str, Any]:
    """The core's batch over the points ``part`` (k, n and the varied fields, arrays of one
    length): solved in the order :func:`points_order` gives over the inputs ``ordered_by``
    (none: as given), the answer (columns, status, flags, messages) in the points' own order."""
    order = points_order(part, ordered_by, threads)
    fields = {name: a for name, a in part.items() if name not in ("k", "n")}
    answer = ENGINES[model].solve(
        base,
        fields,
        part["k"],
        part["n"],
        geometry,
        threads,
        kept,
        order=order,
        wheels=wheels,
        wrap_tension=wrap_tension,
        memory=memory,
    )
    if order is not None:
        # entry j was solved for point order[j]
        for name, solved_order in answer["columns"].items():
            own = np.empty_like(solved_order)
            own[order] = solved_order
            answer["columns"][name] = own
        for key in ("status", "flags"):
            own = np.empty_like(answer[key])
            own[order] = answer[key]
            answer[key] = own
        answer["messages"] = [(int(order[i]), msg) for i, msg in answer["messages"]]
    return answer


#: Bits a round of an unstructured sweep's Morton interleaving, by input: how finely the
#: order resolves it relative to the others. The solution curves most in the terrain (n,
#: ln k); of the track fields, those of the nominal pressure W / (2 b l) set the sinkage
#: scale and curve with the terrain (on random designs of vehicle I a quadratic fit's
#: largest field terms are ln k ln b and ln k ln W); the other fields enter nearly linearly,
#: which the local model of the warm starts follows at any spacing. Neighbours closer in
#: the inputs that curve predict better: on 1e6 random designs of vehicle I (weight, width,
#: tension, wheel radius, k, n) 3.45 iterations a point with equal weights, 3.13 with the
#: terrain at 2, 3.07 with these (terrain 3 alone is worse again).
ORDER_WEIGHTS = {"n": 3, "k": 3, "weight": 2, "track_width": 2, "road_wheel_span": 2}


def solve_order(columns: list[np.ndarray], threads: int | None = None, weights: list[int] | None = None) -> np.ndarray:
    """An order of unstructured points (several inputs different from point to point) along
    a Morton (Z-order) curve over their inputs, each scaled to its range, the first column
    the most significant: neighbours in that order are neighbours in the input space, so
    each point's warm start from the previous one works. The codes are sorted with their
    positions breaking ties, so results do not depend on the order the user gave the
    points in beyond round-off. A value that is not finite counts as its input's lowest
    (the point is refused when it is solved). ``weights[i]``: bits of column i in each
    round of the interleaving (default 1 each; a column of weight 2 is resolved twice as
    finely). Computed and sorted in the core."""
    cols = [np.require(c, np.float64, ["C", "A"]).reshape(-1) for c in columns]
    return _core.morton_order(cols, threads, weights)


class Collector:
    """Flat output arrays of a sweep, filled chunk by chunk from the core's answers."""

    def __init__(
        self,
        total: int,
        shape: tuple[int, ...],
        outputs: tuple[str, ...] = OUTPUTS,
        model: str = "periodic",
        wheels: int = 0,
    ):
        self.shape = shape
        self.outputs = outputs
        self.model = model
        eng = ENGINES[model]
        self.columns = {o: np.empty((total,) + eng.extra(o, wheels)) for o in outputs}
        self.status = np.empty(total, dtype=np.uint8)
        self.flags = np.empty(total, dtype=np.uint8)
        self.messages: dict[tuple[int, ...], str] = {}
        self.sens: np.ndarray | None = None
        self.sens_params: list[str] = []
        self.sens_outputs = eng.sens_outputs

    def add(self, lo: int, width: int, out: dict[str, Any], positions: np.ndarray | None = None) -> None:
        """The core's answer for the flat points lo .. lo + width (a length-1 answer, when
        every input was a scalar, broadcasts); with ``positions``, the answer's entry j is
        for flat point ``positions[j]`` instead (points solved in another order)."""
        sl: slice | np.ndarray = slice(lo, lo + width) if positions is None else positions
        for name, v in out["columns"].items():
            self.columns[name][sl] = v
        self.status[sl] = out["status"]
        self.flags[sl] = out["flags"]
        for i, msg in out["messages"]:
            flat = lo + i if positions is None else int(positions[i])
            self.messages[np.unravel_index(flat, self.shape) if self.shape else ()] = msg
        if "sensitivities" in out:
            # laid out by parameter name: track systems of a list may have different
            # parameter lists (an infinite stiffness is no parameter), so the columns are
            # the union, NaN where a parameter does not enter a point
            params = list(out["sensitivity_params"])
            nout = len(self.sens_outputs)
            if self.sens is None:
                self.sens = np.full((len(self.status), nout, 0), np.nan)
            new = [q for q in params if q not in self.sens_params]
            if new:
                pad = np.full(self.sens.shape[:2] + (len(new),), np.nan)
                self.sens = np.concatenate([self.sens, pad], axis=2)
                self.sens_params += new
            cols = [self.sens_params.index(q) for q in params]
            block = out["sensitivities"].reshape(-1, nout, len(params))
            block = np.broadcast_to(block, (width,) + block.shape[1:])
            if positions is None:
                self.sens[lo : lo + width][:, :, cols] = block
            else:
                self.sens[np.ix_(positions, np.arange(nout), np.asarray(cols))] = block

    def result(self, inputs: dict[str, np.ndarray], tracks: Any, terrains: Any, geometry: str) -> SweepResult:
        from ._sweep import SweepResult

        shape = self.shape
        return SweepResult(
            shape,
            {name: v.reshape(shape + v.shape[1:]) for name, v in self.columns.items()},
            self.status.reshape(shape),
            self.flags.reshape(shape),
            self.messages,
            inputs,
            tracks,
            terrains,
            geometry,
            self.model,
        )
