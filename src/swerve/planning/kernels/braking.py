"""Braking (BrakeParams model): delay, jerk ramp, then constant deceleration."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def brake_state(t, v, a, d, J):
    """(distance, speed) of the ego t after a full-braking request: delay d, jerk J, then a."""
    if t <= d:
        return v * t, v
    tr = a / J
    tau = t - d
    x = v * d
    if 0.5 * J * tr * tr >= v:  # stops inside the ramp
        ts = math.sqrt(2.0 * v / J)
        tau = min(tau, ts)
        return x + v * tau - J * tau ** 3 / 6.0, max(v - 0.5 * J * tau * tau, 0.0)
    if tau <= tr:
        return x + v * tau - J * tau ** 3 / 6.0, v - 0.5 * J * tau * tau
    x += v * tr - J * tr ** 3 / 6.0
    v1 = v - 0.5 * J * tr * tr
    tau2 = min(tau - tr, v1 / a)
    return x + v1 * tau2 - 0.5 * a * tau2 * tau2, v1 - a * tau2


@njit(cache=True)
def brake_time_to(v, vt, a, d, J):
    """Time from the request until the ego speed is down to vt (>= 0)."""
    if vt >= v:
        return 0.0
    tr = a / J
    if 0.5 * J * tr * tr >= v - vt:
        return d + math.sqrt(2.0 * (v - vt) / J)
    return d + tr + (v - 0.5 * J * tr * tr - vt) / a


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
