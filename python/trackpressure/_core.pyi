"""Type stubs of the Rust extension module (the binding layer of the core)."""

from typing import Any, NotRequired, TypedDict, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "CONCENTRATION_RANGE",
    "SOIL_PANELS",
    "GENERAL_REGIMES",
    "soil_stress",
    "soil_stress_max",
    "parameters",
    "__version__",
    "ACCEPT_RESIDUAL",
    "BATCH_LINE",
    "BATCH_NEIGHBOUR_LINE",
    "BATCH_GENERAL_LINE",
    "ConvergenceError",
    "CoreTrack",
    "OUTSIDE_REASONS",
    "OutsideModelError",
    "output_table",
    "GENERAL_SENS_OUTPUTS",
    "GeneralSolution",
    "InvalidParameterError",
    "general_sensitivity",
    "morton_order",
    "OUTPUT_COLUMNS",
    "PAPER_VEHICLES",
    "SENS_OUTPUTS",
    "paper_vehicle",
    "sensitivity",
    "Solution",
    "rowland_mmp",
    "core_track",
    "solve_batch",
    "solve_core",
    "solve_general",
    "solve_general_batch",
    "thrust_per_width",
    "traction_batch",
    "uniform_thrust",
    "validate_terrain",
]

PAPER_VEHICLES: list[str]
ACCEPT_RESIDUAL: float
__version__: str
BATCH_LINE: int
BATCH_NEIGHBOUR_LINE: int
BATCH_GENERAL_LINE: int
OUTPUT_COLUMNS: list[str]
SENS_OUTPUTS: list[str]
OUTSIDE_REASONS: list[str]
SOIL_PANELS: int
#: the general model's span regimes, by their codes in `span_regime`
GENERAL_REGIMES: list[str]
CONCENTRATION_RANGE: tuple[float, float]
GENERAL_SENS_OUTPUTS: list[str]

class _ParameterRow(TypedDict):
    """One row of the parameter table."""

    name: str
    symbol: str
    unit: str
    kind: str
    valid: str
    required: bool
    default: float | None
    default_text: str
    sweep: str
    meaning: str

class _BatchOutput(TypedDict):
    """What ``solve_batch`` returns: the (columns x points) table and the per-point status."""

    table: npt.NDArray[np.float64]
    status: npt.NDArray[np.uint8]
    flags: npt.NDArray[np.uint8]
    messages: list[tuple[int, str]]
    sensitivities: NotRequired[npt.NDArray[np.float64]]
    sensitivity_params: NotRequired[list[str]]

class _SensitivityOutput(TypedDict):
    """What ``sensitivity`` returns."""

    outputs: list[str]
    params: list[str]
    param_values: npt.NDArray[np.float64]
    values: npt.NDArray[np.float64]
    derivative: list[list[float]]
    steps: dict[str, list[float] | None]
    steps_down: dict[str, list[float] | None]

class _GeneralSensitivityOutput(TypedDict):
    """What ``general_sensitivity`` returns."""

    outputs: list[str]
    params: list[str]
    values: list[float]
    param_values: list[float]
    derivative: list[list[float]]

class _TractionBatchOutput(TypedDict):
    """What ``traction_batch`` returns: (points x slips) tables and per-point values."""

    thrust: npt.NDArray[np.float64]
    drawbar_pull: npt.NDArray[np.float64]
    compaction_resistance: npt.NDArray[np.float64]
    weight: npt.NDArray[np.float64]
    status: npt.NDArray[np.uint8]
    messages: list[tuple[int, str]]

class InvalidParameterError(ValueError):
    """An input outside its valid range; `name`, `value` and `valid` say which, what and why."""

    name: str
    value: object
    valid: str

class ConvergenceError(RuntimeError):
    """The solver did not converge; `residual` and `iterations` say how far it got."""

    residual: float
    iterations: int

class OutsideModelError(ConvergenceError):
    """The design leaves what the model represents; `reason` names the limit reached
    (one of `OUTSIDE_REASONS`: "hull_meets_terrain", "belly_on_terrain",
    "wheel_leaves_track", "end_run_turns_down", "end_wheel_overcompressed",
    "hull_pitch_too_steep") and `wheel` the road wheel concerned (from 1 at the sprocket
    end, or None)."""

    reason: str
    wheel: int | None

class _OutputRow(TypedDict):
    """One row of a model's output table."""

    name: str
    unit: str
    long_name: str
    per: str

def soil_stress(
    x_load: npt.NDArray[np.float64],
    p_load: npt.NDArray[np.float64],
    width: float,
    gauge: float,
    depth: npt.NDArray[np.float64],
    x: npt.NDArray[np.float64],
    y: npt.NDArray[np.float64],
    concentration: float,
    panels: int = ...,
    grid: bool = ...,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def soil_stress_max(
    x_load: npt.NDArray[np.float64],
    p_load: npt.NDArray[np.float64],
    width: float,
    gauge: float,
    depth: npt.NDArray[np.float64],
    concentration: float,
    panels: int = ...,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def output_table(model: str) -> list[_OutputRow]:
    """The outputs of a model ("periodic" or "general"): one dict a row (name, unit,
    long_name, per: "" for one value a solve, "wheel" or "span")."""

def validate_terrain(k: float, n: float) -> None: ...

@final
class Solution:
    """A solved periodic model: its outputs and its curve, which answers profiles and
    sinkage queries without a round trip."""

    def outputs(self) -> dict[str, Any]: ...
    def profile(
        self, points_per_span: int
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.uint8]]: ...
    def sinkage_at(self, x: npt.NDArray[np.float64]) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.uint8]]: ...

def rowland_mmp(track: dict[str, Any], track_pitch: float) -> float: ...
def paper_vehicle(name: str) -> dict[str, Any]: ...
def solve_batch(
    track: CoreTrack | dict[str, Any],
    overrides: dict[str, npt.NDArray[np.float64]],
    k: npt.NDArray[np.float64],
    n: npt.NDArray[np.float64],
    geometry: str = "exact",
    threads: int | None = None,
    sensitivities: bool = False,
    columns: list[str] | None = None,
    neighbours: bool = False,
    index: npt.NDArray[np.int64] | None = None,
) -> _BatchOutput: ...
def morton_order(
    columns: list[npt.NDArray[np.float64]], threads: int | None = None, weights: list[int] | None = None
) -> npt.NDArray[np.int64]:
    """The order an unstructured sweep solves its points in (a Morton curve over the
    columns, the first the most significant, ``weights[i]`` bits of column i a round of
    the interleaving; values that are not finite count as the lowest)."""

def sensitivity(track: dict[str, Any], k: float, n: float, geometry: str = "exact") -> _SensitivityOutput: ...
def parameters() -> list[_ParameterRow]:
    """The parameter table: one dict a parameter (name, symbol, unit, kind, valid, default,
    default_text, required, sweep, meaning), in table order."""

@final
class GeneralSolution:
    """A solved general model: its outputs and its curve, which answers profiles and sinkage
    queries without a round trip."""

    def outputs(self) -> dict[str, Any]: ...
    def profile(
        self, points_per_span: int
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.uint8]]: ...
    def history(self, points_per_span: int) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.uint8]]: ...
    def sinkage_at(self, x: npt.NDArray[np.float64]) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.uint8]]: ...

def solve_general(
    track: CoreTrack,
    k: float,
    n: float,
    pitch_moment: float = 0.0,
    exact_wraps: bool = False,
    near: GeneralSolution | None = None,
    memory: tuple[float, float, str, float] | None = None,
) -> GeneralSolution: ...
def solve_general_batch(
    track: CoreTrack | dict[str, Any],
    overrides: dict[str, npt.NDArray[np.float64]],
    k: npt.NDArray[np.float64],
    n: npt.NDArray[np.float64],
    threads: int | None = None,
    columns: list[str] | None = None,
    wheels: int | None = None,
    exact_wraps: bool = False,
    sensitivities: bool = False,
    memory: tuple[float, float, str, int] | None = None,
) -> dict[str, Any]:
    """A sweep of the general model: status, flags, messages and ``columns`` {output:
    array of the points, per-wheel and per-span ones as (points x width) tables}."""

def general_sensitivity(
    track: dict[str, Any],
    k: float,
    n: float,
) -> _GeneralSensitivityOutput: ...
def thrust_per_width(
    x: npt.NDArray[np.float64],
    p: npt.NDArray[np.float64],
    cohesion: float,
    tan_phi: float,
    shear_modulus: float,
    slip: npt.NDArray[np.float64],
    front_at_max: bool,
) -> npt.NDArray[np.float64]: ...
def uniform_thrust(
    width: float, length: float, load: float, cohesion: float, tan_phi: float, shear_modulus: float, slip: float
) -> float: ...

@final
class CoreTrack:
    """A validated track system held on the Rust side."""

    @property
    def is_periodic(self) -> bool: ...
    def as_dict(self) -> dict[str, Any]:
        """The fields, in the edge's units (degrees)."""
    def replaced(self, changes: dict[str, Any]) -> CoreTrack:
        """This track system with the fields of `changes` set, validated as a new one."""

def core_track(track: dict[str, Any]) -> CoreTrack: ...
def solve_core(track: CoreTrack, k: float, n: float, geometry: str = "exact") -> Solution: ...
def traction_batch(
    track: dict[str, Any],
    overrides: dict[str, npt.NDArray[np.float64]],
    k: npt.NDArray[np.float64],
    n: npt.NDArray[np.float64],
    slips: npt.NDArray[np.float64],
    cohesion: float,
    tan_phi: float,
    shear_modulus: float,
    geometry: str = "exact",
    threads: int | None = None,
) -> _TractionBatchOutput: ...
