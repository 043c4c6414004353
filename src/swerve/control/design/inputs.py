"""The CPC design's inputs checked: vehicle, actuator, design speed and road friction.

Every design step (and the sensitivity studies) takes its plant through these, so bad input
fails once, at the edge, as a :class:`~swerve.errors.DesignError`.
"""

from __future__ import annotations

from swerve.errors import DesignError, ParameterError, check_range
from swerve.vehicle.actuator import ActuatorParams
from swerve.vehicle.linear import V_MIN
from swerve.vehicle.params import VehicleParams, get_preset


def as_vehicle(vehicle) -> VehicleParams:
    """A VehicleParams from a VehicleParams, preset name or dict; bad input -> DesignError."""
    try:
        if isinstance(vehicle, VehicleParams):
            return vehicle
        if isinstance(vehicle, str):
            return get_preset(vehicle)
        if isinstance(vehicle, dict):
            return VehicleParams(**vehicle)
    except ParameterError as exc:
        raise DesignError(f"design input: {exc}") from None
    except TypeError as exc:
        raise DesignError(f"design input: vehicle: {exc}") from None
    raise DesignError(f"vehicle must be VehicleParams, a preset name or a dict, got {vehicle!r}")


def as_actuator(actuator) -> ActuatorParams:
    """An ActuatorParams from None (paper's), ActuatorParams or dict; bad -> DesignError."""
    if actuator is None:
        return ActuatorParams()
    try:
        if isinstance(actuator, dict):
            actuator = ActuatorParams(**actuator)
    except ParameterError as exc:
        raise DesignError(f"design input: {exc}") from None
    except TypeError as exc:
        raise DesignError(f"design input: actuator: {exc}") from None
    if not isinstance(actuator, ActuatorParams):
        raise DesignError(f"actuator must be ActuatorParams or a dict, got {actuator!r}")
    # re-checked (a frozen dataclass can still be forced): a negative delay or damping <= 0
    return actuator.validate(err=DesignError)


def check_speed(v: float) -> float:
    """Design / analysis speed [m/s]: > 0 and at least the linear model's V_MIN."""
    v = check_range("design speed v", v, 0.0, 150.0, lo_open=True, unit="m/s", err=DesignError)
    if v < V_MIN:
        raise DesignError(f"design speed v must be >= {V_MIN:g} m/s for the linear model, got {v}")
    return v


def check_mu(mu: float) -> float:
    """Road friction mu in (0, 1.5]."""
    return check_range("road friction mu", mu, 0.0, 1.5, lo_open=True, err=DesignError)


__all__ = ["as_actuator", "as_vehicle", "check_mu", "check_speed"]
