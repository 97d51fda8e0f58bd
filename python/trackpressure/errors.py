"""The package's exceptions: ``InvalidParameterError`` (a ``ValueError``, with the
parameter's ``name``, its ``value`` and the ``valid`` range) and ``ConvergenceError`` (with
``residual`` and ``iterations``), raised by the Rust core and the Python layer alike."""

from __future__ import annotations

from typing import Any

from . import _core

InvalidParameterError = _core.InvalidParameterError
ConvergenceError = _core.ConvergenceError


def invalid(name: str, value: Any, valid: str) -> InvalidParameterError:
    """An InvalidParameterError "NAME = VALUE is invalid: must be VALID" with its fields."""
    e = InvalidParameterError(f"{name} = {value!r} is invalid: must be {valid}")
    e.name, e.value, e.valid = name, value, valid
    return e
