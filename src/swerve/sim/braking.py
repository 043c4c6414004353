"""What full braking delivers on a plant, in the planner's brake model.

The planner predicts braking with a dead time, a jerk-limited ramp and then a constant
deceleration a (:func:`swerve.vehicle.actuator.brake_state`), a = mu g by default. A plant need not
deliver mu g: the CommonRoad MB car's tyres and ABS stop it from 90 km/h at mu 0.9 in 47.4 m,
not the 41.5 m of 0.9 g. :func:`braking_deceleration` runs the plant (a copy) to a standstill
on a straight road and returns the a for which the planner's model stops in the same
distance, so that a ``Brake`` verdict's stopping distance and impact speed are the car's.
"""

from __future__ import annotations

import copy

from swerve.planning import kernels as kn
from swerve.vehicle.actuator import BrakeParams

V_CALIBRATE = 25.0
"""Speed [m/s] the stop is measured from (90 km/h)."""
DT = 0.01
"""Control step [s] of the measuring run."""

_CACHE: dict[tuple, float] = {}


def model_stop_distance(v: float, a: float, delay: float, jerk: float) -> float:
    """Stopping distance [m] of the planner's brake model from v at deceleration a."""
    return BrakeParams(delay, jerk).stopping_distance(v, a)


def measured_stop_distance(plant, v: float = V_CALIBRATE) -> float:
    """Distance [m] a copy of ``plant`` runs from v to a standstill under full braking
    (mu g requested from t = 0, wheels straight)."""
    p = copy.deepcopy(plant)
    p.reset(0.0, 0.0, 0.0, v)
    a_req = p.mu * kn.G
    t = 0.0
    while p.out[3] > 0.01 and t < 60.0:
        p.advance(0.0, DT, a_req)
        t += DT
    return float(p.out[0])


def braking_deceleration(plant, v: float = V_CALIBRATE) -> float:
    """The constant deceleration [m/s^2] of the planner's brake model (the plant's brake delay
    and jerk) that stops from v in the distance the plant takes; at most mu g."""
    b = plant.brake
    key = (type(plant).__name__, plant.vehicle, plant.actuator, plant.mu, b, v)
    if key not in _CACHE:
        d = measured_stop_distance(plant, v)
        a_max = plant.mu * kn.G
        if d <= model_stop_distance(v, a_max, b.delay_s, b.jerk_mps3):
            _CACHE[key] = a_max
        else:
            lo, hi = 0.05 * a_max, a_max
            for _ in range(60):  # the model's distance falls with a
                mid = 0.5 * (lo + hi)
                if model_stop_distance(v, mid, b.delay_s, b.jerk_mps3) > d:
                    lo = mid
                else:
                    hi = mid
            _CACHE[key] = lo  # the slightly lower one: never a shorter stop than the car's
    return _CACHE[key]


__all__ = ["braking_deceleration", "measured_stop_distance", "model_stop_distance"]
