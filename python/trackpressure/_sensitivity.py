"""Which design parameter matters: derivatives and elasticities of the outputs with
respect to every input, by implicit differentiation of the converged system (Rust core)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core
from .model import Terrain, TrackSystem, check_geometry, check_model

#: Outputs differentiated (names and units of :func:`trackpressure.solve`'s results).
SENS_OUTPUTS: tuple[str, ...] = tuple(_core.SENS_OUTPUTS)


@dataclass(frozen=True)
class Sensitivity:
    """Sensitivities of one solved state.

    Attributes:
        outputs: the outputs differentiated.
        parameters: the continuous inputs that enter (TrackSystem fields with finite values,
            ``upper_spans[i]`` when spans are given, the terrain's ``k`` and ``n``).
        values: the outputs' values; param_values: the parameters' values (angles in deg).
        derivative: array (outputs x parameters) of d output / d parameter, in the units
            of the API (per degree for the angles).
        elasticity: (parameter / output) * derivative, dimensionless; NaN where the output is 0.
        steps: {"road_wheels": {output: change}, "rollers": {...}}: the finite change of
            every output for one more road wheel / roller (None where that is no valid design,
            e.g. wheels that would overlap on the same span).
        steps_down: the same for one fewer.
    """

    outputs: tuple[str, ...]
    parameters: tuple[str, ...]
    values: np.ndarray
    param_values: np.ndarray
    derivative: np.ndarray
    steps: dict[str, dict[str, float] | None]
    steps_down: dict[str, dict[str, float] | None]
    counts: dict[str, int]

    @property
    def elasticity(self) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            e = self.derivative * self.param_values[None, :] / self.values[:, None]
        e[self.values == 0, :] = np.nan
        return np.asarray(e)

    def d(self, output: str, parameter: str) -> float:
        """d output / d parameter."""
        return float(self.derivative[self._oi(output), self._pi(parameter)])

    def e(self, output: str, parameter: str) -> float:
        """The elasticity (parameter / output) d output / d parameter."""
        return float(self.elasticity[self._oi(output), self._pi(parameter)])

    def _oi(self, output: str) -> int:
        if output not in self.outputs:
            raise ValueError(f"output {output!r} is invalid: must be one of {self.outputs}")
        return self.outputs.index(output)

    def _pi(self, parameter: str) -> int:
        if parameter not in self.parameters:
            raise ValueError(f"parameter {parameter!r} does not enter: the parameters are {self.parameters}")
        return self.parameters.index(parameter)

    def ranking(self, output: str = "mmp") -> list[tuple[str, float, float]]:
        """(parameter, elasticity, derivative) sorted by |elasticity|, largest first. The
        count fields appear with a discrete elasticity (relative change of the output for
        one more unit, or minus that for one fewer where one more is no valid design) * (count)."""
        i = self._oi(output)
        rows = [(p, float(self.elasticity[i, j]), float(self.derivative[i, j])) for j, p in enumerate(self.parameters)]
        y = float(self.values[i])
        for name in self.steps:
            up, down = self.steps[name], self.steps_down.get(name)
            # one more where that is a valid design, else one fewer (as a change per +1)
            if up is not None:
                label, change = f"{name} (+1)", up[output]
            elif down is not None:
                label, change = f"{name} (-1)", -down[output]
            else:
                rows.append((f"{name} (+1)", math.nan, math.nan))  # no valid neighbour
                continue
            de = change / y * self.counts[name] if y != 0 else math.nan
            rows.append((label, de, change))
        return sorted(rows, key=lambda r: -abs(r[1]) if math.isfinite(r[1]) else 0.0)

    def table(self, output: str = "mmp") -> str:
        """The ranking as text."""
        lines = [f"sensitivity of {output} = {self.values[self._oi(output)]:.6g}", ""]
        lines.append(f"{'parameter':28} {'elasticity':>11} {'derivative':>13}")
        for p, e, d in self.ranking(output):
            if math.isnan(e) and math.isnan(d):
                lines.append(f"{p:28} {'n/a':>11} {'(no valid design)':>17}")
            else:
                lines.append(f"{p:28} {e:11.4f} {d:13.5g}")
        lines.append("")
        lines.append("elasticity = (parameter / output) d output / d parameter; counts: one more unit")
        return "\n".join(lines)


#: Outputs differentiated with model="general".
GENERAL_SENS_OUTPUTS: tuple[str, ...] = tuple(_core.GENERAL_SENS_OUTPUTS)


def sensitivity(
    track: TrackSystem, terrain: Terrain, *, geometry: str = "exact", model: str = "periodic"
) -> Sensitivity:
    """Derivatives of the outputs (see ``SENS_OUTPUTS``) with respect to every continuous
    input, by implicit differentiation of the converged system (Newton's analytic Jacobian,
    fourth-order differences of the residual and output functions at the solution: accurate
    to ~1e-10, not exact), plus the finite changes for one more road wheel or roller.

    With ``model="general"``: the derivatives of ``GENERAL_SENS_OUTPUTS`` with respect to
    ``cg_offset``, every finite ``wheel_stiffness[i]``, the continuous track fields, k and n,
    by Richardson-extrapolated central differences of full solves warm-started from the
    solution (each polished to round-off: ~1e-9 relative), no count steps."""
    if not isinstance(track, TrackSystem):
        raise TypeError(f"track must be a trackpressure.TrackSystem, not {type(track).__name__}")
    if not isinstance(terrain, Terrain):
        raise TypeError(f"terrain must be a trackpressure.Terrain, not {type(terrain).__name__}")
    check_geometry(geometry)
    check_model(model)
    if model == "general":
        if geometry != "exact":
            raise ValueError(f"geometry = {geometry!r} is invalid with model='general': must be 'exact'")
        g = _core.general_sensitivity(track._core_dict(), terrain.k_for(track.track_width), terrain.n)
        return Sensitivity(
            outputs=tuple(g["outputs"]),
            parameters=tuple(g["params"]),
            values=np.asarray(g["values"]),
            param_values=np.asarray(g["param_values"]),
            derivative=np.asarray(g["derivative"], dtype=float),
            steps={},
            steps_down={},
            counts={},
        )
    if not track.is_periodic:
        raise ValueError(
            "model = 'periodic' cannot represent a track system with a CG offset, unequal wheel spacing or "
            "unequal springs: use model='general'"
        )
    d = _core.sensitivity(track._core_dict(), terrain.k_for(track.track_width), terrain.n, geometry)
    outputs = tuple(d["outputs"])

    def per_output(table: Any) -> dict[str, Any]:
        return {name: (None if ch is None else dict(zip(outputs, ch))) for name, ch in table.items()}

    steps, steps_down = per_output(d["steps"]), per_output(d["steps_down"])
    return Sensitivity(
        outputs=outputs,
        parameters=tuple(d["params"]),
        values=np.asarray(d["values"]),
        param_values=np.asarray(d["param_values"]),
        derivative=np.asarray(d["derivative"], dtype=float),
        steps=steps,
        steps_down=steps_down,
        counts={"road_wheels": track.road_wheels, "rollers": track.rollers},
    )
