"""The CommonRoad cars as swerve presets, read from commonroad-vehicle-models.

``commonroad_vehicle(name)`` builds a :class:`VehicleParams` from parameter set 1 (Ford Escort),
2 (BMW 320i) or 3 (VW Vanagon) of ``vehiclemodels`` (Althoff & Wuersching, "CommonRoad: Vehicle
Models", 2020). Where each number comes from:

- ``mass`` = ``m`` (total mass), ``yaw_inertia`` = ``I_z``, ``l_f`` = ``a``, ``l_r`` = ``b``,
  ``h_cg`` = ``h_cg``, ``length`` = ``l``, ``width`` = ``w``: copied.
- ``max_steer`` = ``steering.max``, ``max_steer_rate`` = ``steering.v_max``: copied (the sets are
  symmetric, min = -max). All three cars have a 0.4 rad/s road-wheel rate limit.
- ``front_overhang`` = ``rear_overhang`` = (l - a - b) / 2: CommonRoad gives only the overall
  length, so the body beyond the wheelbase is split equally (an assumption, not data).
- ``C_f``, ``C_r``: axle cornering stiffness at mu = 1 from the shared PAC2002-like tyre set
  (``parameters_tire.yaml``, ADAMS handbook). CommonRoad's ``formula_lateral`` simplifies the
  stiffness to K_y = p_ky1 F_z (no p_ky2 load saturation), so the slope of one tyre at zero slip
  and camber is p_ky1 F_z; it is measured here by a central difference of their own
  ``formula_lateral`` at the static per-tyre load m g l_r / L / 2 (front) or m g l_f / L / 2
  (rear), and doubled per axle. p_ky1 = -21.92 is negative because CommonRoad's slip angle is
  atan(v_y / v_x) - delta, the opposite of swerve's; the stiffness is the magnitude.
  Results: Ford Escort 166.2 / 97.4 kN/rad, BMW 320i 129.7 / 105.4 kN/rad, VW Vanagon
  170.0 / 148.1 kN/rad (front / rear). Being proportional to load, they make each car neutral
  steering (K_us = 0) at small slip.
- ``tyre_C`` = ``p_cy1`` (1.3507) and ``tyre_E`` = ``p_ey1`` (-0.0075) clipped to <= 1: the same
  shape for swerve's magic formula. CommonRoad's peak D = p_dy1 F_z (p_dy1 = 1.0489) is ~5 %
  above the D = mu F_z of swerve's built-in tyres.
"""

from __future__ import annotations

import copy
import functools

from swerve.errors import ParameterError
from swerve.units import G
from swerve.vehicle.params import COMMONROAD_PRESETS, VehicleParams, register_preset_loader

INSTALL_HINT = "pip install swerve[commonroad]"
"""How to get commonroad-vehicle-models."""

_CAR_NAMES = {1: "Ford Escort", 2: "BMW 320i", 3: "VW Vanagon"}
_SLIP_STEP = 1e-6  # central-difference step [rad] for the cornering stiffness


def require_vehiclemodels():
    """The ``vehiclemodels`` package, or a ParameterError telling how to install it."""
    try:
        import vehiclemodels
    except ImportError:
        raise ParameterError(
            "the CommonRoad models need commonroad-vehicle-models: " + INSTALL_HINT
        ) from None
    return vehiclemodels


@functools.cache
def _parameter_set_cached(number: int):
    require_vehiclemodels()
    from vehiclemodels.vehicle_parameters import setup_vehicle_parameters

    return setup_vehicle_parameters(vehicle_id=number)


def load_parameter_set(number: int):
    """A private (deep) copy of vehiclemodels parameter set ``number`` (1, 2 or 3)."""
    if number not in _CAR_NAMES:
        raise ParameterError(
            f"CommonRoad parameter_set must be one of 1, 2, 3, got {number!r}"
        )
    require_vehiclemodels()
    return copy.deepcopy(_parameter_set_cached(number))


def tyre_cornering_stiffness(fz: float, tire) -> float:
    """Cornering stiffness [N/rad] of one CommonRoad tyre at load ``fz`` [N], zero camber."""
    from vehiclemodels.utils.tire_model import formula_lateral

    h = _SLIP_STEP
    slope = (formula_lateral(h, 0.0, fz, tire)[0] - formula_lateral(-h, 0.0, fz, tire)[0]) / (2 * h)
    return -slope  # CommonRoad's slip angle has the opposite sign of swerve's


def axle_cornering_stiffness(p) -> tuple[float, float]:
    """Axle cornering stiffnesses (C_f, C_r) [N/rad] of a vehiclemodels parameter set, mu = 1."""
    L = p.a + p.b
    fz_tyre_f = p.m * G * p.b / L / 2.0
    fz_tyre_r = p.m * G * p.a / L / 2.0
    return (2.0 * tyre_cornering_stiffness(fz_tyre_f, p.tire),
            2.0 * tyre_cornering_stiffness(fz_tyre_r, p.tire))


@functools.cache
def commonroad_vehicle(name: str) -> VehicleParams:
    """The CommonRoad car ``name`` (ford-escort, bmw-320i, vw-vanagon) as VehicleParams."""
    if name not in COMMONROAD_PRESETS:
        raise ParameterError(
            f"CommonRoad vehicle must be one of {', '.join(COMMONROAD_PRESETS)}, got {name!r}"
        )
    require_vehiclemodels()
    p = _parameter_set_cached(COMMONROAD_PRESETS[name])
    c_f, c_r = axle_cornering_stiffness(p)
    if not (c_f > 0.0 and c_r > 0.0):
        raise ParameterError(f"CommonRoad tyre data give a non-positive stiffness for {name}")
    overhang = 0.5 * (p.l - p.a - p.b)
    return VehicleParams(
        name=name,
        mass=float(p.m),
        yaw_inertia=float(p.I_z),
        l_f=float(p.a),
        l_r=float(p.b),
        C_f=c_f,
        C_r=c_r,
        length=float(p.l),
        width=float(p.w),
        front_overhang=overhang,
        rear_overhang=overhang,
        max_steer=float(p.steering.max),
        max_steer_rate=float(p.steering.v_max),
        h_cg=float(p.h_cg),
        tyre_C=float(p.tire.p_cy1),
        tyre_E=min(float(p.tire.p_ey1), 1.0),
    )


register_preset_loader(COMMONROAD_PRESETS, commonroad_vehicle)  # get_preset builds them
