"""The error hierarchy: every message names the offending field and the accepted range."""

from __future__ import annotations

import math


class SwerveError(ValueError):
    """Base class of every error swerve raises on bad input."""


class ParameterError(SwerveError):
    """A model parameter (vehicle, actuator, road, path) is out of range."""


class DesignError(SwerveError):
    """A controller specification cannot be met, or a design input is out of range."""


class ScenarioError(SwerveError):
    """A scenario file or scenario value is invalid."""


class ActuatorError(ParameterError, DesignError):
    """An actuator parameter is out of range: both a model and a design input error."""


class PlantError(RuntimeError):
    """A plant left the range it models during a run (not an input error): the run stops there
    and its result says so."""


class PlanningError(SwerveError):
    """A planner input is invalid (never raised for an unavoidable obstacle: that is Brake)."""


def check_finite(name: str, value: float, err: type[SwerveError] = ParameterError) -> float:
    """Return ``float(value)``; raise ``err`` naming ``name`` if it is not a finite number."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise err(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(x):
        raise err(f"{name} must be a finite number, got {value!r}")
    return x


def check_range(
    name: str,
    value: float,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
    err: type[SwerveError] = ParameterError,
) -> float:
    """Return ``float(value)`` if finite and inside the range, else raise ``err`` naming it."""
    # a float is checked inline (a control step validates a few dozen of them)
    x = value if type(value) is float and value - value == 0.0 else check_finite(name, value,
                                                                                   err)
    bad_lo = lo is not None and (x <= lo if lo_open else x < lo)
    bad_hi = hi is not None and (x >= hi if hi_open else x > hi)
    if bad_lo or bad_hi:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        lo_s = "-inf" if lo is None else f"{lo:g}"
        hi_s = "inf" if hi is None else f"{hi:g}"
        u = f" {unit}" if unit else ""
        raise err(f"{name} must be in {left}{lo_s}, {hi_s}{right}{u}, got {value!r}")
    return x
