"""Braking on a bend, compiled: the largest deceleration each axle's friction ellipse leaves
for the lateral force the path needs (:meth:`swerve.vehicle.actuator.BrakeParams.cornering_limit`,
asked every control step of a run while the car follows a plan), and the constant deceleration
the braking predictions can count on when a bend ahead holds the brake back
(:func:`stop_deceleration`, :meth:`~swerve.vehicle.actuator.BrakeParams.stop_limit`)."""

from __future__ import annotations

import math

import numpy as np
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


STOP_DT = 0.01
"""Time step [s] of :func:`stop_deceleration`'s stop."""
STOP_T_CAP = 60.0
"""Longest stop [s] :func:`stop_deceleration` follows (45 m/s at 0.08 g); one that takes longer
counts on no braking."""
STOP_DV = 1e-3
"""Speed [m/s] by which :func:`stop_deceleration`'s model stop may exceed the brake's: the
rounding of its march (its error, of order jerk dt^3 in distance, is far below)."""


@njit(cache=True)
def _k_max(s, kappa, lo, hi):
    """max |kappa| over stations [lo, hi] of a uniformly sampled path (linear between the
    samples, straight beyond the ends)."""
    n = s.shape[0]
    ds = (s[n - 1] - s[0]) / (n - 1)
    if hi < s[0] or lo > s[n - 1]:
        return 0.0
    i0 = max(int(math.floor((lo - s[0]) / ds)), 0)
    i1 = min(int(math.ceil((hi - s[0]) / ds)), n - 1)
    m = 0.0
    for i in range(i0, i1 + 1):
        m = max(m, abs(kappa[i]))
    return m


@njit(cache=True)
def _model_v2(x, v0, a, delay, jerk):
    """v^2 at distance x of the planner's stop model (dead time, jerk ramp to a, then a;
    :func:`swerve.vehicle.actuator.brake_state`) from v0."""
    x_b = v0 * delay
    if x <= x_b:
        return v0 * v0
    tau_r = min(a / jerk, math.sqrt(2.0 * v0 / jerk))  # the ramp (or a stop inside it)
    x_r = x_b + v0 * tau_r - jerk * tau_r ** 3 / 6.0
    if x < x_r:  # inside the ramp: x - x_b = v0 tau - J tau^3 / 6, increasing in tau
        lo, hi = 0.0, tau_r
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if v0 * mid - jerk * mid ** 3 / 6.0 < x - x_b:
                lo = mid
            else:
                hi = mid
        v = v0 - 0.5 * jerk * hi * hi
        return v * v
    v_r = v0 - 0.5 * jerk * tau_r * tau_r
    return max(v_r * v_r - 2.0 * a * (x - x_r), 0.0)


@njit(cache=True)
def stop_deceleration(s, kappa, s0, v0, a_top, mu, g, l_f, l_r, h, reserve, delay, jerk):
    """The largest constant deceleration a <= a_top whose stop in the planner's model (dead
    time, jerk ramp, then a) from v0 at station s0 is nowhere slower, at any distance, than
    what the brake executes: jerk up to a_top, held at the cornering limit where the car is, at
    its speed there, on the path (s, kappa). a_top itself unless that limit binds somewhere on
    the stop (a bend ahead): then the one the bend, reached slower, allows."""
    a_max = mu * g
    if a_top <= 0.0:
        return 0.0
    # nothing to hold back if each axle keeps the lateral force of the sharpest curvature of
    # the whole stop at v0 (the lateral force only falls as the car slows) at no braking and
    # at a_top: the front axle's margin is concave in the braking, the rear's falls with it
    tau_r = min(a_top / jerk, math.sqrt(2.0 * v0 / jerk))
    v_r = v0 - 0.5 * jerk * tau_r * tau_r
    x_b = v0 * delay
    x_stop = x_b + v0 * tau_r - jerk * tau_r ** 3 / 6.0 + v_r * v_r / (2.0 * a_top)
    a_y = reserve * v0 * v0 * _k_max(s, kappa, s0 + x_b, s0 + x_stop + STOP_DT * v0)
    if a_y <= 1e-9 or (_axles_ok(a_top, a_y, a_max, mu, g, l_f, l_r, h)
                       and _axles_ok(0.0, a_y, a_max, mu, g, l_f, l_r, h)):
        return a_top
    n_max = int(STOP_T_CAP / STOP_DT) + 1
    xs = np.empty(n_max)
    vs = np.empty(n_max)
    x, v, t = v0 * delay, v0, delay
    n = 0
    i_bind = -1  # the first step the cornering limit holds the brake back in
    while v > 0.0 and n < n_max:  # the brake's stop: the ramp exact (its midpoint), the limit
        # at the step's start speed and its largest curvature
        a = min(jerk * (t + 0.5 * STOP_DT - delay), a_top)
        a_y = reserve * v * v * _k_max(s, kappa, s0 + x, s0 + x + v * STOP_DT)
        if a_y > 1e-9 and not _axles_ok(a, a_y, a_max, mu, g, l_f, l_r, h):
            a = min(a, cornering_limit(a_y, a_max, mu, g, l_f, l_r, h))
            if i_bind < 0:
                i_bind = n
        if v <= a * STOP_DT:
            x += 0.5 * v * v / a
            v = 0.0
        else:
            x += v * STOP_DT - 0.5 * a * STOP_DT * STOP_DT
            v -= a * STOP_DT
        t += STOP_DT
        xs[n] = x
        vs[n] = v
        n += 1
    if v > 0.0:  # held back so that it does not stop within STOP_T_CAP (a bend the car cannot
        # hold, braking or not): nothing to count on
        return 0.0
    if i_bind < 0:
        return a_top
    # up to the first held-back step the stop is a_top's, which any a <= a_top's is no slower
    # than: only the steps from there on can bind (the one that did last, first)
    lo, hi = 0.0, a_top
    i_last = i_bind
    while hi - lo > 1e-4 * a_max:
        a = 0.5 * (lo + hi)
        ok = math.sqrt(_model_v2(xs[i_last], v0, a, delay, jerk)) >= vs[i_last] - STOP_DV
        i = i_bind
        while ok and i < n:
            if math.sqrt(_model_v2(xs[i], v0, a, delay, jerk)) < vs[i] - STOP_DV:
                ok = False
                i_last = i
            i += 1
        if ok:
            lo = a
        else:
            hi = a
    return lo


__all__ = ["cornering_limit", "stop_deceleration"]
