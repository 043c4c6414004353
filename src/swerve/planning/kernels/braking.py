"""Braking (BrakeParams model): delay, jerk ramp, then a deceleration that may rise as the car
slows.

The model's distance and speed (:func:`brake_state`, :func:`brake_time_to`) are the vehicle's,
written once in :mod:`swerve.vehicle.actuator` and compiled inline here
(:mod:`swerve.vehicle.kernels`). After the ramp the deceleration is a + b (v_r^2 - v^2) up to
mu g (v_r: the speed at the ramp's end; ``b`` = ``EgoState.a_brake_rise``, 0: constant a): a
brake held at the cornering limit on a bend gets stronger as the car slows
(:mod:`swerve.vehicle.stopping` fits b). This module adds what braking does against an
obstacle."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swerve.vehicle.kernels import brake_state, brake_time_to, rise_state, rise_time_to

IMPACT_ITER = 60
"""Bisection steps of an impact time at a rising deceleration (b > 0): 2^-60 of the stop."""


@njit(cache=True, inline="always")
def _ramp_end(v, a, d, J):
    """(t, x, v) at the end of the jerk ramp, or t = inf if the car stops inside it."""
    tr = a / J
    if 0.5 * J * tr * tr >= v:
        return np.inf, 0.0, 0.0
    x, v1 = brake_state(d + tr, v, a, d, J)
    return d + tr, x, v1


@njit(cache=True)
def brake_state_b(t, v, a, b, a_cap, d, J):
    """(distance, speed) t after the request: :func:`brake_state`, the deceleration rising by
    b (v_r^2 - v^2) after the ramp, up to a_cap."""
    t_r, x_r, v_r = _ramp_end(v, a, d, J)
    if b <= 0.0 or t <= t_r:
        return brake_state(t, v, a, d, J)
    x2, v2 = rise_state(t - t_r, v_r, a, b, a_cap)
    return x_r + x2, v2


@njit(cache=True)
def brake_time_to_b(v, vt, a, b, a_cap, d, J):
    """Time from the request until the speed is down to vt: :func:`brake_time_to`, the
    deceleration rising by b (v_r^2 - v^2) after the ramp, up to a_cap."""
    t_r, _, v_r = _ramp_end(v, a, d, J)
    if b <= 0.0 or vt >= v or t_r == np.inf or vt >= v_r:
        return brake_time_to(v, vt, a, d, J)
    return t_r + rise_time_to(v_r, vt, a, b, a_cap)


@njit(cache=True)
def impact_speed(gap, v, vo, a, b, a_cap, d, J, ts):
    """Closing speed as the braking ego's lead over vo first reaches gap (t <= ts)."""
    # The relative distance x(t) - vo t rises on [0, ts] (the ego is faster until ts), piecewise:
    # linear over the dead time d, a cubic over the jerk ramp (tau = t - d <= a / J), then the
    # full deceleration; the piece holding gap gives the speed at the first contact: v - vo, the
    # cubic's smallest root (trigonometric form) put into v - J tau^2 / 2, or (constant a)
    # sqrt(w^2 - 2 a (gap - x_r)) from the relative speed w and lead x_r at the ramp's end; at a
    # rising deceleration (b > 0) the time after the ramp by bisection.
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
    if b <= 0.0:
        w2 = (vb - vo) * (vb - vo) - 2.0 * a * (gap - xr)
        return math.sqrt(max(w2, 0.0))
    lo = 0.0
    hi = max(ts - d - tau_b, 0.0)
    for _ in range(IMPACT_ITER):  # the lead x2 - vo tau rises with tau up to ts
        mid = 0.5 * (lo + hi)
        x2, _ = rise_state(mid, vb, a, b, a_cap)
        if xr + x2 - vo * mid < gap:
            lo = mid
        else:
            hi = mid
    _, v2 = rise_state(hi, vb, a, b, a_cap)
    return max(v2 - vo, 0.0)


@njit(cache=True)
def brake_outcome(gap, v, vo, a, b, a_cap, d, J):
    """(relative distance used while slowing to the obstacle's speed, impact closing speed)."""
    # The obstacle is taken to stay ahead in the ego's path at constant speed vo. The distance
    # is inf for an oncoming obstacle (vo < 0: braking alone never avoids it), and when no
    # deceleration is available (a = 0: a bend that takes all the grip).
    if a <= 0.0:
        return np.inf, max(v - vo, 0.0)
    vt = max(vo, 0.0)
    ts = brake_time_to_b(v, vt, a, b, a_cap, d, J)
    xs, _ = brake_state_b(ts, v, a, b, a_cap, d, J)
    drel = xs - vo * ts
    if vo < 0.0:
        if gap >= drel:
            return np.inf, -vo
        lim = np.inf
    else:
        lim = drel
        if gap >= drel:
            return drel, 0.0
    return lim, impact_speed(gap, v, vo, a, b, a_cap, d, J, ts)
