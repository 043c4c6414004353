"""Braking (BrakeParams model): delay, jerk ramp, then constant deceleration.

The model's distance and speed (:func:`brake_state`, :func:`brake_time_to`) are the vehicle's,
written once in :mod:`swerve.vehicle.actuator` and compiled inline here
(:mod:`swerve.vehicle.kernels`); this module adds what braking does against an obstacle."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swerve.vehicle.kernels import brake_state, brake_time_to


@njit(cache=True)
def impact_speed(gap, v, vo, a, d, J, ts):
    """Closing speed as the braking ego's lead over vo first reaches gap (t <= ts): closed form."""
    # The relative distance x(t) - vo t rises on [0, ts] (the ego is faster until ts), piecewise:
    # linear over the dead time d, a cubic over the jerk ramp (tau = t - d <= a / J), a
    # quadratic at full deceleration; the piece holding gap gives the speed at the first
    # contact: v - vo, the cubic's smallest root (trigonometric form) put into v - J tau^2 / 2,
    # or sqrt(w^2 - 2 a (gap - x_r)) from the relative speed w and lead x_r at the ramp's end.
    dv = v - vo
    if ts <= 0.0 or gap <= dv * d:
        return dv
    tau_b = min(a / J, ts - d)
    xb, vb = brake_state(d + tau_b, v, a, d, J)
    xr = xb - vo * (d + tau_b)
    if gap <= xr:
        # J tau^3 / 6 - dv tau + (gap - dv d) = 0: tau^3 + p tau + q = 0, p < 0 <= q
        m = 2.0 * math.sqrt(2.0 * dv / J)  # 2 sqrt(-p / 3)
        arg = min(max(-3.0 * (gap - dv * d) / (dv * m), -1.0), 1.0)  # 3 q / (p m)
        tau = m * math.cos(math.acos(arg) / 3.0 - 2.0 * math.pi / 3.0)
        tau = min(max(tau, 0.0), tau_b)
        return dv - 0.5 * J * tau * tau
    w2 = (vb - vo) * (vb - vo) - 2.0 * a * (gap - xr)
    return math.sqrt(max(w2, 0.0))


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
    return lim, impact_speed(gap, v, vo, a, d, J, ts)
