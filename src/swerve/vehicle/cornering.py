"""Braking on a bend, compiled: the largest deceleration each axle's friction ellipse leaves
for the lateral force the path needs (:meth:`swerve.vehicle.actuator.BrakeParams.cornering_limit`,
asked every control step of a run while the car follows a plan)."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def _axles_ok(a_b, a_y, a_max, mu, g, l_f, l_r, h):
    """Does each axle keep the lateral force ``a_y`` needs under braking ``a_b``?"""
    u = min(a_b / a_max, 0.9539)  # the plant keeps >= 30 % lateral grip
    ell = math.sqrt(1.0 - u * u)
    front = mu * ell * (g * l_r + a_b * h) >= a_y * l_r
    rear = mu * ell * (g * l_f - a_b * h) >= a_y * l_f
    return front and rear


@njit(cache=True)
def cornering_limit(a_y, a_max, mu, g, l_f, l_r, h):
    """:meth:`swerve.vehicle.actuator.BrakeParams.cornering_limit` past its straight-path
    case: the largest braking both axles allow (bisection, 30 steps)."""
    if _axles_ok(a_max, a_y, a_max, mu, g, l_f, l_r, h):
        return a_max
    if not _axles_ok(0.0, a_y, a_max, mu, g, l_f, l_r, h):
        return 0.0
    lo, hi = 0.0, a_max
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if _axles_ok(mid, a_y, a_max, mu, g, l_f, l_r, h):
            lo = mid
        else:
            hi = mid
    return lo


__all__ = ["cornering_limit"]
