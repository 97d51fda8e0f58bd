"""Vehicle files: one or several track systems in TOML, with the Python API's field names."""

from __future__ import annotations

import math
import os
import sys
from typing import Any

from ._params import PARAMETERS
from .model import TrackSystem

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

#: Field -> (unit, meaning), from the parameter table: for the documented example and for
#: error messages.
FIELD_DOCS: dict[str, tuple[str, str]] = {
    name: (spec.unit, f"{spec.symbol}, {spec.meaning}" + ("" if spec.required else f" (default: {spec.default_text})"))
    for name, spec in PARAMETERS.items()
}
_LISTS = tuple(name for name, spec in PARAMETERS.items() if spec.kind == "list")
_COUNTS = tuple(name for name, spec in PARAMETERS.items() if spec.kind == "count")
_REQUIRED = [name for name, spec in PARAMETERS.items() if spec.required]
_ALL = list(PARAMETERS)


class VehicleFileError(ValueError):
    """A vehicle file is malformed; the message names the file, the vehicle and the key."""


def _read_toml(path: str | os.PathLike[str], err: type[ValueError] = VehicleFileError) -> dict[str, Any]:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise err(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as e:
        raise err(f"{path}: not valid TOML: {e}") from None
    except UnicodeDecodeError as e:
        raise err(f"{path}: not UTF-8 text (TOML files are UTF-8): {e.reason} at byte {e.start}") from None
    except OSError as e:
        raise err(f"{path}: cannot be read: {e}") from None


def _track_from_table(table: dict[str, Any], where: str) -> TrackSystem:
    unknown = [k for k in table if k not in _ALL]
    if unknown:
        raise VehicleFileError(f"{where}: unknown key(s) {unknown}; allowed: {_ALL}")
    for key, v in table.items():
        if key in _LISTS:
            ok = isinstance(v, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
            if not ok:
                unit = FIELD_DOCS[key][0]
                raise VehicleFileError(f"{where}: {key} = {v!r} must be a list of numbers ({unit})")
        elif key in _COUNTS:
            if isinstance(v, bool) or not isinstance(v, int):
                raise VehicleFileError(f"{where}: {key} = {v!r} must be an integer")
        elif isinstance(v, bool) or not isinstance(v, (int, float)):
            unit, meaning = FIELD_DOCS[key]
            raise VehicleFileError(f"{where}: {key} = {v!r} must be a number ({meaning}, {unit})")
    missing = [k for k in _REQUIRED if k not in table]
    if missing:
        raise VehicleFileError(f"{where}: missing key(s) {missing}")
    try:
        return TrackSystem(**table)
    except ValueError as e:
        raise VehicleFileError(f"{where}: {e}") from None


def load_vehicles(path: str | os.PathLike[str]) -> dict[str, TrackSystem]:
    """All track systems of a vehicle file: either the fields at the top level (one
    vehicle, named after the file) or one table ``[vehicles.NAME]`` per vehicle."""
    data = _read_toml(path)
    if "vehicles" in data:
        extra = [k for k in data if k != "vehicles"]
        if extra:
            raise VehicleFileError(f"{path}: keys {extra} outside the [vehicles.NAME] tables")
        table = data["vehicles"]
        if not isinstance(table, dict) or not table:
            raise VehicleFileError(f"{path}: [vehicles] must hold one or more [vehicles.NAME] tables")
        out = {}
        for name, t in table.items():
            if not isinstance(t, dict):
                raise VehicleFileError(f"{path}: vehicles.{name} must be a table of keys")
            out[name] = _track_from_table(t, f"{path}: [vehicles.{name}]")
        return out
    name = os.path.splitext(os.path.basename(os.fspath(path)))[0]
    return {name: _track_from_table(data, f"{path}")}


def load_vehicle(path: str | os.PathLike[str], name: str | None = None) -> TrackSystem:
    """One track system from a vehicle file (``name`` is needed when it holds several)."""
    found = load_vehicles(path)
    if name is None:
        if len(found) == 1:
            return next(iter(found.values()))
        raise VehicleFileError(f"{path}: holds vehicles {sorted(found)}; say which one")
    if name not in found:
        raise VehicleFileError(f"{path}: no vehicle {name!r}; it holds {sorted(found)}")
    return found[name]


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        raise TypeError("booleans have no place in a vehicle file")
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r}")


def to_toml(track: TrackSystem, name: str | None = None) -> str:
    """TOML text for one track system, one commented line per field (units and meaning);
    with a name, as a ``[vehicles.NAME]`` table (several such texts concatenate)."""
    lines = [f"[vehicles.{name}]"] if name else []
    for key in _ALL:
        v = getattr(track, key)
        if v is None:
            continue
        unit, meaning = FIELD_DOCS[key]
        lines.append(f"{key} = {_fmt(v)}  # {unit}: {meaning}")
    return "\n".join(lines) + "\n"
