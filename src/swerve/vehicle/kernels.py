"""Compiled forms of the actuator functions, for the numba plants.

The functions of :mod:`swerve.vehicle.actuator` and :mod:`swerve.vehicle.delay`, compiled by
numba as they are and inlined (``inline="always"``) into the kernels that call them, so each
is compiled with its caller's flags (the single-track plant's ``fastmath``) exactly as if it
were written there. Plus :func:`steer_knots`: the discrete steering actuator (delay line, exact
ZOH step, limits) that the CommonRoad plants run at the plant step.

Numba's on-disk cache (``cache=True``) checks a kernel's own source file only: after changing
one of these functions, clear the ``__pycache__`` folders (or touch the plant modules), or the
cached plant kernels keep the old version.
"""

from __future__ import annotations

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
    "steer_accel",
    "steer_knots",
    "zoh_step",
]
