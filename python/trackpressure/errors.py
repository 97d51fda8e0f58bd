"""The package's exceptions, raised by the Rust core and the Python layer alike:
``InvalidParameterError`` (a ``ValueError``, with the parameter's ``name``, its ``value``
and the ``valid`` range), ``ConvergenceError`` (a ``RuntimeError``, with ``residual`` and
``iterations``) and its subclass ``OutsideModelError``: the design leaves what the model
represents, ``reason`` saying which limit (one of ``OUTSIDE_REASONS``) and ``wheel`` the
road wheel concerned (from 1 at the sprocket end, or None)."""

from __future__ import annotations

from typing import Any

from . import _core

InvalidParameterError = _core.InvalidParameterError
ConvergenceError = _core.ConvergenceError
OutsideModelError = _core.OutsideModelError
#: the limits of the model an ``OutsideModelError`` names
OUTSIDE_REASONS: tuple[str, ...] = tuple(_core.OUTSIDE_REASONS)


def invalid(name: str, value: Any, valid: str) -> InvalidParameterError:
    """An InvalidParameterError "NAME = VALUE is invalid: must be VALID" with its fields."""
    e = InvalidParameterError(f"{name} = {value!r} is invalid: must be {valid}")
    e.name, e.value, e.valid = name, value, valid
    return e
