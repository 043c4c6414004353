"""Braking (BrakeParams model): delay, jerk ramp, then constant deceleration.

The model's distance and speed (:func:`brake_state`, :func:`brake_time_to`) are the vehicle's,
written once in :mod:`swerve.vehicle.actuator` and compiled inline here
(:mod:`swerve.vehicle.kernels`); this module adds what braking does against an obstacle."""

from __future__ import annotations

import numpy as np
from numba import njit

from swerve.vehicle.kernels import brake_state, brake_time_to


@njit(cache=True)
def brake_outcome(gap, v, vo, a, d, J):
    """(relative distance used while slowing to the obstacle's speed, impact closing speed)."""
    # The obstacle is taken to stay ahead in the ego's path at constant speed vo. The distance
    # is inf for an oncoming obstacle (vo < 0: braking alone never avoids it), and when no
    # deceleration is available (a = 0: a bend that takes all the grip).
    if a <= 0.0:
        return np.inf, max(v - vo, 0.0)
    vt = max(vo, 0.0)
    ts = brake_time_to(v, vt, a, d, J)
    xs, _ = brake_state(ts, v, a, d, J)
    drel = xs - vo * ts
    if vo < 0.0:
        if gap >= drel:
            return np.inf, -vo
        lim = np.inf
    else:
        lim = drel
        if gap >= drel:
            return drel, 0.0
    lo = 0.0
    hi = ts
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        xm, _ = brake_state(mid, v, a, d, J)
        if xm - vo * mid < gap:
            lo = mid
        else:
            hi = mid
    _, vi = brake_state(hi, v, a, d, J)
    return lim, vi - vo
