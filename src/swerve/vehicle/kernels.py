"""Compiled forms of the actuator functions, for the numba plants.

The functions of :mod:`swerve.vehicle.actuator` and :mod:`swerve.vehicle.delay`, compiled by
numba as they are and inlined (``inline="always"``) into the kernels that call them, so each
is compiled with its caller's flags (the single-track plant's ``fastmath``) exactly as if it
were written there. Plus :func:`steer_knots`: the discrete steering actuator (delay line, exact
ZOH step, limits) that the CommonRoad plants run at the plant step, and the braking stop after
its jerk ramp at a deceleration that rises as the car slows (:func:`rise_state`,
:func:`rise_time_to`, :func:`rise_v2`: the planner's braking on a bend).

Numba's on-disk cache (``cache=True``) checks a kernel's own source file only: after changing
one of these functions, clear the ``__pycache__`` folders (or touch the plant modules), or the
cached plant kernels keep the old version.
"""

from __future__ import annotations

import math

from numba import njit

from swerve.vehicle import actuator as _act
from swerve.vehicle import delay as _delay

_inline = njit(inline="always")

steer_accel = _inline(_act.steer_accel)
zoh_step = _inline(_act.zoh_step)
clip_command = _inline(_act.clip_command)
limit_state = _inline(_act.limit_state)
brake_target = _inline(_act.brake_target)
brake_ramp = _inline(_act.brake_ramp)
brake_state = _inline(_act.brake_state)
brake_time_to = _inline(_act.brake_time_to)
delay_push = _inline(_delay.delay_push)


# After the jerk ramp of a braking stop: a deceleration that rises as the car slows (the
# planner's braking on a bend, swerve.vehicle.stopping), compiled only.
@njit(inline="always")
def _rise_cap(v1, a, b, a_cap):
    """(v_c^2, x_c, t_c): where :func:`rise_state`'s deceleration reaches a_cap (speed squared,
    distance and time from the ramp's end; v_c^2 = 0 if it does not before a standstill)."""
    A = a + b * v1 * v1
    k = math.sqrt(b / A)
    vc2 = max(v1 * v1 - (a_cap - a) / b, 0.0)
    vc = math.sqrt(vc2)
    x_c = math.log1p(b * (v1 * v1 - vc2) / a) / (2.0 * b)
    t_c = (math.atanh(k * v1) - math.atanh(k * vc)) / math.sqrt(A * b)
    return vc2, x_c, t_c


@njit(cache=True)
def rise_state(tau, v1, a, b, a_cap):
    """(distance [m], speed [m/s]) tau [s] after a braking ramp's end at v1, at a deceleration
    that rises as the car slows: a + b (v1^2 - v^2) up to a_cap (b [1/m] >= 0; b = 0: a
    constant a), in closed form (dv/dt = -(A - b v^2), A = a + b v1^2: a tanh; then constant
    a_cap), to a standstill."""
    if b <= 0.0 or a >= a_cap:
        tau = min(tau, v1 / a)
        return v1 * tau - 0.5 * a * tau * tau, v1 - a * tau
    vc2, x_c, t_c = _rise_cap(v1, a, b, a_cap)
    if tau >= t_c:
        vc = math.sqrt(vc2)
        t2 = min(tau - t_c, vc / a_cap)
        return x_c + vc * t2 - 0.5 * a_cap * t2 * t2, vc - a_cap * t2
    A = a + b * v1 * v1
    k = math.sqrt(b / A)
    v = math.tanh(math.atanh(k * v1) - math.sqrt(A * b) * tau) / k
    return math.log1p(b * (v1 * v1 - v * v) / a) / (2.0 * b), v


@njit(cache=True)
def rise_time_to(v1, vt, a, b, a_cap):
    """Time [s] from a braking ramp's end at v1 down to vt <= v1 at :func:`rise_state`'s
    deceleration."""
    if b <= 0.0 or a >= a_cap:
        return (v1 - vt) / a
    vc2, _, t_c = _rise_cap(v1, a, b, a_cap)
    if vt * vt <= vc2:
        return t_c + (math.sqrt(vc2) - vt) / a_cap
    A = a + b * v1 * v1
    k = math.sqrt(b / A)
    return (math.atanh(k * v1) - math.atanh(k * vt)) / math.sqrt(A * b)


@njit(cache=True)
def rise_v2(x, v1, a, b, a_cap):
    """v^2 [m^2/s^2] x [m] past a braking ramp's end at v1 at :func:`rise_state`'s deceleration
    (0 once stopped)."""
    if b <= 0.0 or a >= a_cap:
        return max(v1 * v1 - 2.0 * a * x, 0.0)
    vc2, x_c, _ = _rise_cap(v1, a, b, a_cap)
    if x >= x_c:
        return max(vc2 - 2.0 * a_cap * (x - x_c), 0.0)
    return max(v1 * v1 - a / b * math.expm1(2.0 * b * x), 0.0)


@njit(cache=True)
def steer_knots(act, buf, bi, cmd, n, phi_gam, dmax, rmax, kd, kdd):
    """n plant steps of the steering actuator from its state ``act`` = (delta_w, delta_w'),
    in place: the delay line ``buf`` (next index ``bi``), the exact ZOH step ``phi_gam`` and the
    limits. Fills the knots kd, kdd (n + 1: the start, then after each step); returns
    (next index, the delayed command of the last step, 1.0 if a limit acted else 0.0)."""
    limited = 0.0
    d_des = cmd
    kd[0] = act[0]
    kdd[0] = act[1]
    for k in range(n):
        d_des, bi = delay_push(buf, bi, cmd)
        d1, dd1 = zoh_step(phi_gam, act[0], act[1], d_des)
        d1, dd1, lim = limit_state(d1, dd1, dmax, rmax)
        if lim > limited:
            limited = lim
        act[0] = d1
        act[1] = dd1
        kd[k + 1] = d1
        kdd[k + 1] = dd1
    return bi, d_des, limited


__all__ = [
    "brake_ramp",
    "brake_state",
    "brake_time_to",
    "brake_target",
    "clip_command",
    "delay_push",
    "limit_state",
    "rise_state",
    "rise_time_to",
    "rise_v2",
    "steer_accel",
    "steer_knots",
    "zoh_step",
]
