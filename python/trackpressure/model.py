"""Parameter objects and the single-solve API.

Units: lengths m, forces kN, pressures kN/m² (= kPa), tensions per unit track width kN/m,
stiffnesses kN/m, angles in degrees at this edge (radians inside the Rust core).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, NamedTuple, overload

import numpy as np

from . import _core
from ._params import FIELDS_DOC, PARAMETERS, TrackFields
from .errors import InvalidParameterError, invalid

ConvergenceError = _core.ConvergenceError


#: (name, kind, valid range) of every track-system field, in table order
_KINDS = tuple((name, spec.kind, spec.valid) for name, spec in PARAMETERS.items())
_FIELD_NAMES = tuple(PARAMETERS)
_REAL_KINDS = ("real", "angle", "optional real")
#: {field: (kind, valid range in words)}
_KIND_OF = {name: (kind, valid) for name, kind, valid in _KINDS}


@dataclass(frozen=True)
class TrackSystem(TrackFields):
    __doc__ = (
        """One track system of a tracked vehicle (both tracks identical), docs/model.md §1.

    The fields, their units, valid ranges and defaults are the core's parameter table
    (docs/model.md §13; as data: ``trackpressure.PARAMETERS``). Angles in degrees;
    ``math.inf`` for an infinitely stiff spring. Only the general model
    (``model="general"``) represents ``cg_offset``, ``wheel_positions`` and
    ``wheel_stiffness`` other than their defaults.

"""
        + FIELDS_DOC
    )

    def __post_init__(self) -> None:
        # the Python types of the table's kinds; the ranges are the core's to check
        fields = self.__dict__
        for name, kind, valid in _KINDS:
            v = fields[name]
            if type(v) is not float or kind not in _REAL_KINDS:
                fields[name] = _converted(name, v, kind, valid)
        self._seal()

    def _seal(self) -> None:
        """Validate the fields in the core once (it keeps its own copy for repeated
        solves), and keep them as the core's dict."""
        fields = self.__dict__
        core = {name: fields[name] for name in _FIELD_NAMES}
        fields["_core_track"] = _core.core_track(core)
        fields["_core"] = core

    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        # the cached core objects are not pickled: rebuilt on load
        return (_rebuild_track, (self.to_dict(),))

    @property
    def is_periodic(self) -> bool:
        """Whether the paper's periodic model represents this track system exactly (CG at
        the middle, equal wheel spacing, equal springs adding up to the suspension
        stiffness)."""
        return self._checked().is_periodic

    def _checked(self) -> _core.CoreTrack:
        """The core's copy of this track system, checked at construction."""
        return self.__dict__["_core_track"]  # type: ignore[no-any-return]

    def _core_dict(self) -> dict[str, Any]:
        return dict(self._core)  # type: ignore[attr-defined]

    @classmethod
    def from_toml(cls, path: Any, name: str | None = None) -> TrackSystem:
        """Read a track system from a vehicle file (see ``trackpressure.files``)."""
        from .files import load_vehicle

        return load_vehicle(path, name)

    def to_toml(self, name: str | None = None) -> str:
        """This track system as vehicle-file TOML (units in a comment on every line)."""
        from .files import to_toml

        return to_toml(self, name)

    def replace(self, **changes: Any) -> TrackSystem:
        """A copy with some fields changed (validated like a new one)."""
        # the unchanged fields are converted already: only the changed ones are, then the
        # whole is validated in the core as a new one is (a frozen dataclass's __init__
        # would set every field again through its guarded setattr)
        core = dict(self._core)  # type: ignore[attr-defined]
        for name, v in changes.items():
            spec = _KIND_OF.get(name)
            if spec is None:
                return dataclasses.replace(self, **changes)  # (its TypeError names the field)
            kind, valid = spec
            if type(v) is not float or kind not in _REAL_KINDS:
                v = changes[name] = _converted(name, v, kind, valid)
            core[name] = v
        # the core's copy changed in the changed fields only
        checked = self._checked().replaced(changes)
        new = object.__new__(TrackSystem)
        fields = new.__dict__
        fields.update(core)
        fields["_core_track"] = checked
        fields["_core"] = core
        return new

    def to_dict(self) -> dict[str, Any]:
        """All fields as a plain dict."""
        return dict(self._core)  # type: ignore[attr-defined]

    @property
    def nominal_ground_pressure(self) -> float:
        """NGP = W / (2 b L), kN/m²."""
        return self.weight / (2 * self.track_width * self.road_wheel_span)


def _table(rows: list[tuple[str, str, str]], warnings: tuple[str, ...]) -> str:
    """A summary's rows (label, value, unit) aligned, the warnings after them."""
    w = max(len(r[0]) for r in rows)
    lines = [f"{a:<{w}}  {b} {c}".rstrip() for a, b, c in rows]
    lines += [f"warning: {m}" for m in warnings]
    return "\n".join(lines)


def _pressure(z: np.ndarray, k: float, n: float) -> np.ndarray:
    """k z^n where z > 0, 0 elsewhere, NaN for NaN."""
    with np.errstate(invalid="ignore"):
        return np.where(np.isnan(z), np.nan, np.where(z > 0, k * np.abs(z) ** n, 0.0))


def _rebuild_track(fields: dict[str, Any]) -> TrackSystem:
    return TrackSystem(**fields)


#: the most points a profile may have (~25 bytes each)
PROFILE_MAX_POINTS = 20_000_000


def _count(name: str, v: Any, valid: str) -> int:
    """A whole number as an int (a float with an integral value too)."""
    if isinstance(v, float) and v.is_integer():
        return int(v)
    if isinstance(v, bool) or not isinstance(v, numbers.Integral):
        raise invalid(name, v, valid)
    return int(v)


def _sequence(name: str, v: Any, valid: str) -> tuple[float, ...]:
    """A sequence of real numbers as a tuple of floats."""
    bad = ValueError(f"{name} = {v!r} is invalid: must be {valid}")
    if isinstance(v, (str, bytes)):
        raise bad
    try:
        return tuple(_number(name, x) for x in v)
    except (TypeError, ValueError):
        raise bad from None


def _converted(name: str, v: Any, kind: str, valid: str) -> Any:
    """A field's value as its kind's Python type (the range is the core's to check)."""
    if kind == "count":
        return _count(name, v, valid)
    if kind == "list":
        return None if v is None else _sequence(name, v, valid)
    if v is None and kind == "optional real":
        return None
    return _number(name, v)


def _number(name: str, v: Any) -> float:
    if type(v) is float:  # (the common case, without the ABC check's cost)
        return v
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise invalid(name, v, "a real number")
    try:
        return float(v)
    except OverflowError:
        raise invalid(name, v, "a number below 1.8e308 (a float)") from None


#: the shear parameters' ranges: (test, the valid range in words)
_SHEAR_CHECKS: dict[str, tuple[Callable[[float], bool], str]] = {
    "c": (lambda v: math.isfinite(v) and v >= 0, "a finite number >= 0 kPa"),
    "phi_deg": (lambda v: 0 < v < 90, "an angle strictly between 0 and 90 degrees"),
    "K": (lambda v: math.isfinite(v) and v > 0, "a finite number > 0 m"),
    "k0": (lambda v: math.isfinite(v) and v >= 0, "a finite number >= 0 kN/m^3"),
    "Au": (lambda v: math.isfinite(v) and v >= 0, "a finite number >= 0 kN/m^4"),
}


@dataclass(frozen=True, init=False)
class Terrain:
    """Bekker terrain ``p = k z^n`` (k in kN/m^(n+2), n > 0 dimensionless).

    Build it with a given ``k``, or with Bekker's split ``k = k_c / b + k_phi``
    (:meth:`Terrain.bekker`), resolved for the track width b at solve time. The shear
    parameters, needed only for traction (:func:`trackpressure.traction`): ``c`` the
    cohesion (kPa, >= 0), ``phi_deg`` the angle of internal shear resistance (degrees,
    strictly between 0 and 90), ``K`` the shear deformation modulus (m, > 0). The unloading
    parameters, needed only for the terrain's memory (``solve(..., travel=...)``): ``k0``
    (kN/m^3, >= 0) and ``Au`` (kN/m^4, >= 0), the unloading line's slope k0 + Au z_u.
    """

    k: float | None
    n: float
    k_c: float | None = None
    k_phi: float | None = None
    name: str | None = field(default=None, compare=False)
    c: float | None = None
    phi_deg: float | None = None
    K: float | None = None
    k0: float | None = None
    Au: float | None = None

    def __init__(
        self,
        k: float | None,
        n: float,
        k_c: float | None = None,
        k_phi: float | None = None,
        name: str | None = None,
        c: float | None = None,
        phi_deg: float | None = None,
        K: float | None = None,
        k0: float | None = None,
        Au: float | None = None,
    ) -> None:
        # (the fields written straight into the instance's dict: a frozen dataclass's own
        # __init__ pays a guarded setattr a field, more than the checks below together)
        n = _number("n", n)
        if k is None:
            if k_c is None or k_phi is None:
                raise ValueError("k = None is invalid: give k, or use Terrain.bekker(k_c=..., k_phi=..., n=...)")
            k_c = _number("k_c", k_c)
            k_phi = _number("k_phi", k_phi)
            if not (math.isfinite(k_c) and math.isfinite(k_phi)):
                raise ValueError(f"k_c = {k_c}, k_phi = {k_phi} are invalid: must be finite numbers")
            _core.validate_terrain(1.0, n)
        else:
            k = _number("k", k)
            _core.validate_terrain(k, n)
        d = self.__dict__
        d["k"], d["n"], d["k_c"], d["k_phi"], d["name"] = k, n, k_c, k_phi, name
        d["c"], d["phi_deg"], d["K"] = c, phi_deg, K
        d["k0"], d["Au"] = k0, Au
        if c is None and phi_deg is None and K is None and k0 is None and Au is None:
            return
        for key, (ok, valid) in _SHEAR_CHECKS.items():
            v = d[key]
            if v is not None:
                x = _number(key, v)
                if not ok(x):
                    raise invalid(key, v, valid)
                d[key] = x

    def memory(self) -> tuple[float, float]:
        """(k0 kN/m^3, Au kN/m^4), the unloading line's slope k_u = k0 + Au z_u, for the
        terrain's memory; a ValueError naming what is missing."""
        missing = [name for name in ("k0", "Au") if getattr(self, name) is None]
        if missing:
            raise ValueError(
                f"the terrain's memory (travel=...) needs its unloading parameters: "
                f"{', '.join(missing)} {'is' if len(missing) == 1 else 'are'} missing "
                "(Terrain(..., k0=kN/m^3, Au=kN/m^4))"
            )
        assert self.k0 is not None and self.Au is not None
        if self.k0 + self.Au <= 0:
            raise ValueError(
                f"k0 = {self.k0}, Au = {self.Au} are invalid: the unloading line's slope "
                "k0 + Au z_u must be positive (k0 > 0 or Au > 0)"
            )
        return self.k0, self.Au

    def shear(self) -> tuple[float, float, float]:
        """(c kPa, tan phi, K m) for traction; a ValueError naming what is missing."""
        missing = [name for name in ("c", "phi_deg", "K") if getattr(self, name) is None]
        if missing:
            raise ValueError(
                f"traction needs the terrain's shear parameters: {', '.join(missing)} "
                f"{'is' if len(missing) == 1 else 'are'} missing (Terrain(..., c=kPa, phi_deg=deg, K=m))"
            )
        assert self.c is not None and self.phi_deg is not None and self.K is not None
        return self.c, math.tan(math.radians(self.phi_deg)), self.K

    def replace(self, **changes: Any) -> Terrain:
        """A copy with some fields changed (validated like a new one)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def bekker(
        cls,
        k_c: float,
        k_phi: float,
        n: float,
        name: str | None = None,
        *,
        c: float | None = None,
        phi_deg: float | None = None,
        K: float | None = None,
        k0: float | None = None,
        Au: float | None = None,
    ) -> Terrain:
        """Terrain with k = k_c / b + k_phi (k_c in kN/m^(n+1), k_phi in kN/m^(n+2)); the
        optional shear and unloading parameters as for :class:`Terrain`."""
        return cls(k=None, n=n, k_c=k_c, k_phi=k_phi, name=name, c=c, phi_deg=phi_deg, K=K, k0=k0, Au=Au)

    def k_for(self, track_width: float) -> float:
        """The stiffness k (kN/m^(n+2)) for a track of width b (m)."""
        if self.k is not None:
            return self.k
        assert self.k_c is not None and self.k_phi is not None  # set by __post_init__ when k is None
        k = self.k_c / track_width + self.k_phi
        if not (k > 0):
            raise ValueError(
                f"k = k_c/b + k_phi = {self.k_c}/{track_width} + {self.k_phi} = {k} is invalid: must be > 0"
            )
        return k


#: how eqs (22, 23, 31, 32) are solved: as they stand, or the paper's linearization
GEOMETRIES = ("exact", "linearized")


def check_geometry(geometry: Any) -> str:
    """The geometry name, checked (an InvalidParameterError naming it otherwise)."""
    if geometry not in GEOMETRIES:
        raise invalid("geometry", geometry, f"one of {GEOMETRIES}")
    return str(geometry)


SEGMENTS = ("outer wheel", "terrain", "wheel", "flat", "air")


class Profile(NamedTuple):
    """Track shape and pressure over the whole contact.

    x: position along the vehicle, m, from the front road-wheel axis (x = 0) to the rear one
    (x = L), extended by the outer parts of the end wheels to -r sin(phi_s) and
    L + r sin(phi_s). z: sinkage, m (positive down). p: pressure k z^n, kN/m².
    segment: 0 outer part of an end wheel, 1 track on the terrain between wheels, 2 track
    on a road wheel, 3 track lying on the surface (lift-off, p = 0), 4 track above the
    surface (z < 0, p = 0: the general model's free track and wheels in the air); see
    ``SEGMENTS``.
    """

    x: np.ndarray
    z: np.ndarray
    p: np.ndarray
    segment: np.ndarray


class MemoryProfile(NamedTuple):
    """A :class:`Profile` under the terrain's memory, with each point's history:
    z_u the largest sinkage its terrain element has seen (m, the running maximum of z from
    the front, from an earlier pass's), branch the part of the law its pressure is on
    (0 virgin, 1 unloading, 2 reloading, 3 free: p = 0; see ``BRANCHES``)."""

    x: np.ndarray
    z: np.ndarray
    p: np.ndarray
    segment: np.ndarray
    z_u: np.ndarray
    branch: np.ndarray


#: the branches of the pressure-sinkage law under the terrain's memory, by code
BRANCHES = ("virgin", "unloading", "reloading", "free")

#: the travel directions (which end meets the terrain first)
TRAVELS = ("sprocket-first", "idler-first")


class _ResultBase:
    """What the results of both models share: the solved track system and terrain, the
    outputs as attributes (named in :attr:`outputs`, documented in docs/outputs.md), the
    profile and pointwise queries, ``converged``, ``warnings``, ``summary`` and
    ``as_dict``. Positions x in m along the vehicle (see each model's :class:`Profile`)."""

    #: "periodic" or "general"
    model: str
    #: the outputs, by name: attributes of the result and keys of :meth:`as_dict`
    outputs: tuple[str, ...]
    #: profile points a span at the most for every ``points_per_span`` asked (its pieces)
    _PIECES: int
    track: TrackSystem
    terrain: Terrain
    k: float
    n: float
    residual: float
    _solution: Any

    @property
    def converged(self) -> bool:
        """The residuals evaluated afresh at the returned state are within the acceptance
        level (1e-9); a solve that cannot reach it raises ConvergenceError instead."""
        return bool(self.residual <= _core.ACCEPT_RESIDUAL)

    def profile(self, points_per_span: int = 200) -> Profile:
        """Shape and pressure over the whole contact (see :class:`Profile`), sampled with
        about ``points_per_span`` points between two adjacent road-wheel axes; exact at the
        landmarks (wheel axes, junctions, the ends of the contact)."""
        if isinstance(points_per_span, bool) or not isinstance(points_per_span, numbers.Integral):
            raise invalid("points_per_span", points_per_span, "an integer >= 6")
        spans = self.track.road_wheels - 1
        most = max(6, PROFILE_MAX_POINTS // (self._PIECES * spans + 2))
        if not 6 <= points_per_span <= most:
            raise ValueError(
                f"points_per_span = {points_per_span} is invalid: must be in [6, {most}] for "
                f"{self.track.road_wheels} road wheels (at most {PROFILE_MAX_POINTS} profile points)"
            )
        x, z, p, seg = self._solution.profile(int(points_per_span))
        return Profile(x, z, p, seg)

    def sinkage_at(self, x: Any) -> np.ndarray:
        """Sinkage z (m) at positions x (m, the profile's coordinate); 0 outside the contact."""
        xa = np.require(np.asarray(x, dtype=float).ravel(), np.float64, ["C", "A"])
        z, _ = self._solution.sinkage_at(xa)
        return np.asarray(z.reshape(np.shape(x)))

    def pressure_at(self, x: Any) -> np.ndarray:
        """Pressure p = k z^n (kN/m²) at positions x (m, the profile's coordinate)."""
        return _pressure(self.sinkage_at(x), self.k, self.n)

    @property
    def contact_extent(self) -> tuple[float, float]:
        """(x_min, x_max) of the contact, m in the profile's coordinate."""
        raise NotImplementedError

    def as_dict(self) -> dict[str, Any]:
        """The outputs as plain values (numbers, and lists for per-wheel, per-span and text
        outputs), as JSON takes them."""
        out = {}
        for name in self.outputs:
            v = getattr(self, name)
            out[name] = v.tolist() if isinstance(v, np.ndarray) else (list(v) if isinstance(v, tuple) else v)
        return out

    def summary(self) -> str:
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<trackpressure.{type(self).__name__}\n{self.summary()}\n>"


def _with_outputs(cls: Any, names: tuple[str, ...], read: Any, docs: dict[str, tuple[str, str]]) -> None:
    """The outputs ``names`` as properties of ``cls`` (those it does not define itself),
    each reading its value with ``read(self, name)``, documented from the core's table."""
    for name in names:
        if name in cls.__dict__:
            continue
        unit, meaning = docs.get(name, ("", ""))

        def get(self: Any, name: str = name) -> Any:
            return read(self, name)

        setattr(cls, name, property(get, doc=f"{meaning} ({unit})" if meaning else None))
    cls.outputs = names


class Result(_ResultBase):
    """The solved state of one track system on one terrain.

    Lengths m, tensions kN/m (per unit track width), pressures kN/m², angles degrees,
    reactions kN (per track: R1, R2 per half-period between wheels, R3 outside an end wheel).

    ``residual`` is the largest relative residual of eqs (18), (38), (45), evaluated at the
    returned state: (18) relative to the half wheel spacing l, (45) to the weight W, and
    (38) relative to the larger of the length gain and T0s·|d(take-up)/dT0s| (so it is the
    relative change of T0s that would close the length balance where that is the larger).
    It is below 1e-12 as a rule and never above 1e-9 (``converged``).
    """

    sinkage: float
    min_sinkage: float
    junction_sinkage: float
    log_min_sinkage_ratio: float
    junction_angle_deg: float
    junction_x: float
    outer_contact_angle_deg: float
    horizontal_tension: float
    track_tension: float
    suspension_compression: float
    tensioner_compression: float
    sprocket_angle_deg: float
    idler_angle_deg: float
    liftoff_half_length: float
    mmp: float
    mgp: float
    ngp: float
    max_slope_deg: float
    average_slope_deg: float
    R1: float
    R2: float
    R3: float
    length_gain: float
    iterations: int
    residual: float
    continuation: bool
    warnings: tuple[str, ...]

    model = "periodic"
    _PIECES = 1

    def __init__(self, track: TrackSystem, terrain: Terrain, k: float, geometry: str, solution: _core.Solution):
        self.track = track
        self.terrain = terrain
        self.k = k
        self.n = terrain.n
        self.geometry = geometry
        #: the core's solution: it holds the outputs and answers profiles and sinkage
        #: queries itself
        self._solution = solution

    @property
    def rowland_mmp(self) -> float | None:
        """Rowland's empirical MMP for this track system (None without a track pitch)."""
        return None if self.track.track_pitch is None else rowland_mmp(self.track)

    # the general model's per-wheel and per-span outputs, for the periodic solution (all
    # wheels alike; the end wheels carry the outer contact and the pulls of the end runs)

    @property
    def wheel_sinkage(self) -> np.ndarray:
        """Sinkage s_i under each road wheel, m (sprocket end first): all equal."""
        return np.full(self.track.road_wheels, self.sinkage)

    @property
    def wheel_max_pressure(self) -> np.ndarray:
        """Largest pressure under each road wheel, k s_i^n, kN/m²: all equal to MMP."""
        return np.full(self.track.road_wheels, self.mmp)

    @property
    def wheel_load(self) -> np.ndarray:
        """Vertical force the track transmits to each road wheel, kN per track: 2 (R1 + R2)
        between wheels; at the ends R1 + R2 + R3 and the pull b T0s sin α (sin β) of the run
        to the sprocket (idler)."""
        inner = 2.0 * (self.R1 + self.R2)
        loads = np.full(self.track.road_wheels, inner)
        pull = self.track.track_width * self.track_tension
        end = self.R1 + self.R2 + self.R3
        loads[0] = end + pull * math.sin(math.radians(self.sprocket_angle_deg))
        loads[-1] = end + pull * math.sin(math.radians(self.idler_angle_deg))
        return loads

    @property
    def spring_compression(self) -> np.ndarray:
        """Additional spring compression from hard ground, m: the paper's equal Δa."""
        return np.full(self.track.road_wheels, self.suspension_compression)

    @property
    def span_min_sinkage(self) -> np.ndarray:
        """Smallest sinkage of each span, m: all equal to z_m."""
        return np.full(self.track.road_wheels - 1, self.min_sinkage)

    @property
    def span_horizontal_tension(self) -> np.ndarray:
        """Horizontal tension H of each span, kN/m: all equal."""
        return np.full(self.track.road_wheels - 1, self.horizontal_tension)

    @property
    def pitch_deg(self) -> float:
        """Hull pitch, deg: 0 in the periodic model."""
        return 0.0

    @property
    def peak_pressure(self) -> float:
        """Largest pressure anywhere, kN/m²: MMP in the periodic model."""
        return self.mmp

    @property
    def contact_extent(self) -> tuple[float, float]:
        """(x_min, x_max) of the contact, m from the front road-wheel axis."""
        xs = self.track.road_wheel_radius * math.sin(math.radians(self.outer_contact_angle_deg))
        return (-xs, self.track.road_wheel_span + xs)

    def summary(self) -> str:
        """A readable table of the solution."""
        rows = [
            ("terrain", f"k = {self.k:.6g} kN/m^{self.n + 2:g}, n = {self.n:g}", ""),
            ("geometry", self.geometry, ""),
            ("sinkage s", f"{self.sinkage * 1e3:.3f}", "mm"),
            ("min sinkage z_m", f"{self.min_sinkage * 1e3:.4g}", "mm"),
            ("junction sinkage z_c", f"{self.junction_sinkage * 1e3:.4g}", "mm"),
            ("junction angle phi_c", f"{self.junction_angle_deg:.3f}", "deg"),
            ("MMP", f"{self.mmp:.2f}", "kN/m^2"),
            ("MGP", f"{self.mgp:.2f}", "kN/m^2"),
            ("NGP", f"{self.ngp:.2f}", "kN/m^2"),
            ("MMP / MGP", f"{self.mmp / self.mgp:.3f}", ""),
        ]
        if self.track.track_pitch is not None:
            rows.append(("Rowland MMP", f"{self.rowland_mmp:.2f}", "kN/m^2"))
        rows += [
            ("horizontal tension H", f"{self.horizontal_tension:.3f}", "kN/m"),
            ("track tension T0s", f"{self.track_tension:.3f}", "kN/m"),
            ("initial tension T0", f"{self.track.initial_tension:.3f}", "kN/m"),
            ("suspension compression", f"{self.suspension_compression * 1e3:.3f}", "mm"),
            ("tensioner compression", f"{self.tensioner_compression * 1e3:.3f}", "mm"),
            ("sprocket / idler angle", f"{self.sprocket_angle_deg:.3f} / {self.idler_angle_deg:.3f}", "deg"),
            ("lift-off half length x0", f"{self.liftoff_half_length * 1e3:.3f}", "mm"),
            ("max / average slope", f"{self.max_slope_deg:.2f} / {self.average_slope_deg:.2f}", "deg"),
            ("solver", f"{self.iterations} iterations, residual {self.residual:.1e}", ""),
        ]
        return _table(rows, self.warnings)


_with_outputs(
    Result,
    tuple(Result.__annotations__),
    lambda self, name: getattr(self._solution, name),
    {r["name"]: (r["unit"], r["long_name"]) for r in _core.output_table("periodic")},
)


#: the models: the paper's periodic one, and the general one (CG anywhere)
MODELS = ("periodic", "general")


def check_model(model: Any) -> str:
    """The model name, checked (an InvalidParameterError naming it otherwise)."""
    if model not in MODELS:
        raise invalid("model", model, f"one of {MODELS}")
    return str(model)


#: how the general model passes the tension across a wheel's wrap
WRAP_TENSIONS = ("continuous", "exact")


@overload
def solve(
    track: TrackSystem,
    terrain: Terrain,
    *,
    geometry: str = ...,
    model: Literal["periodic"] = ...,
    wrap_tension: str = ...,
    near: None = ...,
    travel: str | None = ...,
    passes: int = ...,
) -> Result: ...


@overload
def solve(
    track: TrackSystem,
    terrain: Terrain,
    *,
    geometry: str = ...,
    model: Literal["general"],
    wrap_tension: str = ...,
    near: GeneralResult | None = ...,
    travel: str | None = ...,
    passes: int = ...,
) -> GeneralResult: ...


@overload
def solve(
    track: TrackSystem,
    terrain: Terrain,
    *,
    geometry: str = ...,
    model: str,
    wrap_tension: str = ...,
    near: GeneralResult | None = ...,
    travel: str | None = ...,
    passes: int = ...,
) -> Result | GeneralResult: ...


def solve(
    track: TrackSystem,
    terrain: Terrain,
    *,
    geometry: str = "exact",
    model: str = "periodic",
    wrap_tension: str = "continuous",
    near: GeneralResult | None = None,
    travel: str | None = None,
    passes: int = 1,
) -> Result | GeneralResult:
    """Solve the Garber & Wong model for one track system on one terrain.

    Args:
        track: the track system.
        terrain: the terrain; a Bekker terrain gets k = k_c / b + k_phi for this track.
        geometry: "exact" (default) solves the suspension geometry (22, 23, 31, 32) as it
            stands; "linearized" uses the paper's first-order version (46-57).
        model: "periodic" (default), the paper's model: CG at the middle, every wheel
            sinking alike; "general": the CG anywhere (``track.cg_offset``), a spring per
            road wheel, the hull heaving and pitching (docs/model.md §11). A track system
            the periodic model cannot represent is a ValueError with ``model="periodic"``.
        wrap_tension: general model only: "continuous" (default, the paper's choice: the
            tension magnitude continuous across every wheel's wrap) or "exact" (less the
            terrain's push along the wrapped track, as a free wheel passes it).
        near: general model only: the solution of a nearby design (a slider's last position,
            the previous design of a loop) to start from: the same solution, in a few
            iterations where a cold solve may need a continuation (a design whose wheels
            leave the ground); cold where that start fails.
        travel: general model only: the terrain's memory (docs/model.md §15) with this end
            meeting the terrain first, "sprocket-first" or "idler-first": each element
            unloads and reloads on the line ``k_u = k0 + Au z_u`` between wheels (the
            terrain needs ``k0`` and ``Au``); None (default): every element on its virgin
            curve, the static answer.
        passes: with ``travel``, the number of passes over the same terrain (each over the
            rut and the largest sinkage the one before left); the result is the last pass's,
            every pass in ``pass_results``.

    Returns:
        :class:`Result` (periodic) or :class:`GeneralResult` (general).

    Raises:
        ValueError: an input outside its valid range (the message names it).
        ConvergenceError: the solve failed; ``.residual`` and ``.iterations`` tell how far it got.
    """
    if not isinstance(track, TrackSystem):
        raise TypeError(f"track must be a trackpressure.TrackSystem, not {type(track).__name__}")
    if not isinstance(terrain, Terrain):
        raise TypeError(f"terrain must be a trackpressure.Terrain, not {type(terrain).__name__}")
    k = terrain.k_for(track.track_width)
    if travel is not None or passes != 1:
        return _solve_memory(track, terrain, k, model, wrap_tension, near, travel, passes)
    if model == "periodic" and wrap_tension == "continuous" and near is None:
        # the single-solve path: the core checks the geometry name and whether the track
        # system is periodic (its CoreTrack knows), the message is made here on failure
        try:
            solution = _core.solve_core(track._checked(), k, terrain.n, geometry)
        except InvalidParameterError as e:
            if e.name == "cg_offset" and not track.is_periodic:
                raise _not_periodic(track) from None
            raise
        return Result(track, terrain, k, geometry, solution)
    check_geometry(geometry)
    check_model(model)
    if wrap_tension not in WRAP_TENSIONS:
        raise invalid("wrap_tension", wrap_tension, f"one of {WRAP_TENSIONS}")
    if model == "general":
        if geometry != "exact":
            raise invalid("geometry", geometry, '"exact" with model="general"')
        if near is not None and not isinstance(near, GeneralResult):
            raise TypeError(f"near must be a trackpressure.GeneralResult or None, not {type(near).__name__}")
        start = near._solution if near is not None else None
        sol = _core.solve_general(track._checked(), k, terrain.n, 0.0, wrap_tension == "exact", start)
        return GeneralResult(track, terrain, k, sol)
    if near is not None:
        raise ValueError("near (a nearby design's solution to start from) needs model='general'")
    raise ValueError("wrap_tension = 'exact' needs model='general' (the periodic model is the paper's)")


def _solve_memory(
    track: TrackSystem,
    terrain: Terrain,
    k: float,
    model: str,
    wrap_tension: str,
    near: GeneralResult | None,
    travel: str | None,
    passes: int,
) -> GeneralResult:
    """:func:`solve` under the terrain's memory, pass by pass."""
    if travel not in TRAVELS:
        raise invalid("travel", travel, f"one of {TRAVELS} (the end that meets the terrain first)")
    if isinstance(passes, bool) or not isinstance(passes, numbers.Integral) or passes < 1:
        raise invalid("passes", passes, "an integer >= 1")
    if model != "general":
        raise ValueError(
            f"travel = {travel!r} (the terrain's memory) needs model='general': under memory the "
            "front wheel sinks differently from the rest, which the periodic model cannot represent"
        )
    if wrap_tension not in WRAP_TENSIONS:
        raise invalid("wrap_tension", wrap_tension, f"one of {WRAP_TENSIONS}")
    if near is not None:
        raise ValueError("near (a nearby design's solution to start from) is not available with travel=")
    k0, au = terrain.memory()
    checked = track._checked()
    prior = 0.0
    results: list[GeneralResult] = []
    for _ in range(int(passes)):
        sol = _core.solve_general(checked, k, terrain.n, 0.0, wrap_tension == "exact", None, (k0, au, travel, prior))
        res = GeneralResult(track, terrain, k, sol, travel=travel, prior_sinkage=prior)
        results.append(res)
        prior = res.max_terrain_sinkage
    last = results[-1]
    last.pass_results = tuple(results)
    first = results[0].compaction_resistance
    for r in results:
        # each pass's resistance over the first's (the core's one-pass value is 1)
        r._outputs()["multipass_coefficient"] = r.compaction_resistance / first
    return last


def _not_periodic(track: TrackSystem) -> ValueError:
    return ValueError(
        f"model = 'periodic' cannot represent this track system (cg_offset = {track.cg_offset} m, "
        f"wheel_positions = {track.wheel_positions}, wheel_stiffness = {track.wheel_stiffness}): "
        "the paper's model has the CG at the middle, equal spacing and equal springs; "
        "use model='general'"
    )


#: the general model's span regimes: valley (an interior minimum), surface (a flat part on
#: the surface, n < 1), monotone (no interior minimum), leaves / rejoins (the track leaves the
#: terrain toward the idler end / comes back into it, straight in the air), off-ground
REGIMES = tuple(_core.GENERAL_REGIMES)


class GeneralResult(_ResultBase):
    """The solved state of the general model (docs/model.md §11) for one track system on one
    terrain. Positions x in m from the sprocket-end road-wheel axis; per-wheel arrays are
    sprocket end first (N values), per-span arrays between adjacent wheels (N − 1 values).
    Forces kN per track, tensions kN/m, pressures kN/m², angles degrees.
    """

    model = "general"
    _PIECES = 4
    sinkage: float
    min_sinkage: float
    mmp: float
    peak_pressure: float
    mgp: float
    ngp: float
    pitch_deg: float
    heave: float
    sprocket_tension: float
    idler_tension: float
    sprocket_torque: float
    sprocket_angle_deg: float
    idler_angle_deg: float
    tensioner_compression: float
    length_gain: float
    contact_start: float
    contact_end: float
    contact_length: float
    belly_load: float
    belly_contact_length: float
    belly_max_pressure: float
    residual: float
    iterations: int
    continuation_steps: int
    wheel_positions: np.ndarray
    wheel_sinkage: np.ndarray
    wheel_in_contact: np.ndarray
    wheel_on_track: np.ndarray
    wheel_clearance: np.ndarray
    wheel_load: np.ndarray
    wheel_max_pressure: np.ndarray
    spring_compression: np.ndarray
    wrap_tension_jump: np.ndarray
    span_min_sinkage: np.ndarray
    span_horizontal_tension: np.ndarray
    span_left_angle_deg: np.ndarray
    span_right_angle_deg: np.ndarray
    span_flat_length: np.ndarray
    span_free_length: np.ndarray
    span_regime: tuple[str, ...]
    max_terrain_sinkage: float
    rut_depth: float
    compaction_resistance: float
    multipass_coefficient: float

    #: the travel direction of the terrain's memory (None: the static law)
    travel: str | None
    #: the largest sinkage the terrain had seen before this pass, m (0: virgin terrain)
    prior_sinkage: float
    #: every pass of a multi-pass solve, first to last (this one last); (self,) otherwise
    pass_results: tuple[GeneralResult, ...]

    def __init__(
        self,
        track: TrackSystem,
        terrain: Terrain,
        k: float,
        solution: Any,
        travel: str | None = None,
        prior_sinkage: float = 0.0,
    ):
        self.track = track
        self.terrain = terrain
        self.k = k
        self.n = terrain.n
        self._solution = solution
        self._values: dict[str, Any] | None = None
        self.travel = travel
        self.prior_sinkage = prior_sinkage
        self.pass_results = (self,)

    def profile(self, points_per_span: int = 200) -> Profile:
        """Shape and pressure over the whole contact (see :class:`Profile`); under the
        terrain's memory a :class:`MemoryProfile` (with each point's z_u and branch)."""
        prof = super().profile(points_per_span)
        if self.travel is None:
            return prof
        z_u, branch = self._solution.history(int(points_per_span))
        return MemoryProfile(prof.x, prof.z, prof.p, prof.segment, z_u, branch)  # type: ignore[return-value]

    def pressure_at(self, x: Any) -> np.ndarray:
        """Pressure p = k z^n (kN/m²) at positions x (m); under the terrain's memory the
        pressure follows each element's history: read it from :meth:`profile`."""
        if self.travel is not None:
            raise ValueError(
                "pressure_at is the static law k z^n: under the terrain's memory the pressure "
                "depends on each element's history; use profile() (its p, z_u and branch)"
            )
        return super().pressure_at(x)

    def _per_pass(self, name: str) -> np.ndarray:
        out = np.array([getattr(r, name) for r in self.pass_results], dtype=float)
        out.setflags(write=False)
        return out

    @property
    def pass_sinkage(self) -> np.ndarray:
        """The largest wheel sinkage of each pass (from the original surface), m."""
        return self._per_pass("sinkage")

    @property
    def pass_rut_depth(self) -> np.ndarray:
        """The rut depth after the elastic rebound behind each pass, m."""
        return self._per_pass("rut_depth")

    @property
    def pass_compaction_resistance(self) -> np.ndarray:
        """The compaction resistance of one track in each pass, kN."""
        return self._per_pass("compaction_resistance")

    @property
    def pass_multipass_coefficient(self) -> np.ndarray:
        """Each pass's compaction resistance over the first pass's (``multipass_coefficient``
        of each pass)."""
        return self._per_pass("multipass_coefficient")

    def _outputs(self) -> dict[str, Any]:
        # the core solution's outputs, read once (on first use), arrays read-only
        if self._values is None:
            values = self._solution.outputs()
            for v in values.values():
                if isinstance(v, np.ndarray):
                    v.setflags(write=False)
            values["span_regime"] = tuple(REGIMES[int(i)] for i in values["span_regime"])
            for name in ("wheel_in_contact", "wheel_on_track"):
                flags = np.asarray(values[name]) > 0.5
                flags.setflags(write=False)
                values[name] = flags
            self._values = values
        return self._values

    @property
    def warnings(self) -> tuple[str, ...]:
        """Where the result stretches the model (the core's words, as for the periodic
        model): a wheel deeper than its radius, a track slope above 20 degrees."""
        return tuple(self._outputs()["warnings"])

    @property
    def contact_extent(self) -> tuple[float, float]:
        """(x_min, x_max) of the contact, m from the sprocket-end road-wheel axis."""
        return (self.contact_start, self.contact_end)

    def summary(self) -> str:
        """A readable table of the solution."""

        def mm(a: np.ndarray) -> str:
            return " ".join(f"{v * 1e3:.2f}" for v in a)

        rows = [
            ("terrain", f"k = {self.k:.6g} kN/m^{self.n + 2:g}, n = {self.n:g}", ""),
            ("model", f"general, cg_offset = {self.track.cg_offset:g} m", ""),
            ("wheel sinkage", mm(self.wheel_sinkage), "mm"),
            ("wheel load", " ".join(f"{v:.1f}" for v in self.wheel_load), "kN"),
            ("wheel max pressure", " ".join(f"{v:.1f}" for v in self.wheel_max_pressure), "kN/m^2"),
            ("MMP (mean of wheel maxima)", f"{self.mmp:.2f}", "kN/m^2"),
            ("peak pressure", f"{self.peak_pressure:.2f}", "kN/m^2"),
            ("MGP / NGP", f"{self.mgp:.2f} / {self.ngp:.2f}", "kN/m^2"),
            ("pitch (sprocket end down)", f"{self.pitch_deg:.4f}", "deg"),
            ("span regimes", " ".join(self.span_regime), ""),
            ("contact", f"{self.contact_start:.3f} ... {self.contact_end:.3f}, {self.contact_length:.3f} long", "m"),
            ("tension sprocket / idler side", f"{self.sprocket_tension:.3f} / {self.idler_tension:.3f}", "kN/m"),
            ("sprocket holding torque", f"{self.sprocket_torque:.4f}", "kN m"),
            ("spring compression", mm(self.spring_compression), "mm"),
            ("solver", f"{self.iterations} iterations, residual {self.residual:.1e}", ""),
        ]
        if self.travel is not None:
            memory = (
                f"{self.travel}, k0 = {self.terrain.k0:g} kN/m^3, Au = {self.terrain.Au:g} kN/m^4, "
                f"pass {len(self.pass_results)}"
            )
            rows.insert(1, ("terrain memory", memory, ""))
            rows.insert(
                -1,
                (
                    "rut depth / compaction resistance",
                    f"{self.rut_depth * 1e3:.2f} mm / {self.compaction_resistance:.3f} kN",
                    "",
                ),
            )
        if self.track.ground_clearance is not None:
            rows.insert(
                -1,
                (
                    "belly load / contact / max pressure",
                    f"{self.belly_load:.2f} kN / {self.belly_contact_length:.3f} m / "
                    f"{self.belly_max_pressure:.1f} kN/m^2",
                    "",
                ),
            )
        air = [i + 1 for i, c in enumerate(self.wheel_in_contact) if not c]
        if air:
            which = ", ".join(map(str, air))
            rows.insert(
                3,
                ("wheels in the air", f"{which} (from the sprocket end: above the surface)", ""),
            )
        off = self.wheels_off_the_track
        if off:
            which = ", ".join(map(str, off))
            rows.insert(
                4 if air else 3,
                ("wheels off the track", f"{which} (hanging at zero spring force above it)", ""),
            )
        return _table(rows, self.warnings)

    @property
    def wheels_off_the_track(self) -> tuple[int, ...]:
        """The road wheels that have left the track (their spring force would be negative:
        each hangs at zero force above the straight track), counted from 1 at the sprocket
        end."""
        return tuple(i + 1 for i, on in enumerate(self.wheel_on_track) if not on)

    @property
    def wheels_in_the_air(self) -> tuple[int, ...]:
        """The road wheels whose lowest point is above the surface, counted from 1 at the
        sprocket end."""
        return tuple(i + 1 for i, c in enumerate(self.wheel_in_contact) if not c)


_with_outputs(
    GeneralResult,
    tuple(
        name
        for name in GeneralResult.__annotations__
        if name not in ("model", "travel", "prior_sinkage", "pass_results")
    ),
    lambda self, name: self._outputs()[name],
    {r["name"]: (r["unit"], r["long_name"]) for r in _core.output_table("general")},
)


def rowland_mmp(track: TrackSystem, track_pitch: float | None = None) -> float:
    """Rowland's empirical MMP, 1.26 W / (2 N b sqrt(t_p 2r)) (eq. 69), kN/m².

    Uses ``track.track_pitch`` unless a pitch (m) is given.
    """
    pitch = track.track_pitch if track_pitch is None else track_pitch
    if pitch is None:
        raise ValueError("track_pitch = None is invalid: Rowland's formula needs the track pitch (m)")
    return _core.rowland_mmp(track._core_dict(), _number("track_pitch", pitch))


PAPER_VEHICLES: Sequence[str] = tuple(_core.PAPER_VEHICLES)


def paper_vehicle(name: str) -> TrackSystem:
    """One of the five track systems of the paper's Table 1: "I", "II", "III", "IV", "V"."""
    return TrackSystem(**_core.paper_vehicle(name))
