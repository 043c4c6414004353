"""Stopping on a path whose curvature varies, compiled: the constant deceleration the planner's
braking predictions can count on when a bend ahead holds the brake back (:func:`stop_limit`).

The brake executes :func:`swerve.vehicle.cornering.cornering_limit` where the car is, at its
speed there; the predictions use one deceleration in the stop model of
:func:`swerve.vehicle.actuator.brake_state`. :func:`stop_deceleration` is the largest such
deceleration whose predicted stop is nowhere slower than the brake's, so the predicted impact
speeds bound the executed ones.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swerve.units import G
from swerve.vehicle.cornering import _axles_ok, cornering_limit
from swerve.vehicle.kernels import brake_state, brake_time_to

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
    """v^2 at distance x of the planner's stop model from v0 (:func:`brake_state`: dead time,
    jerk ramp to a, then a): by bisection on the time inside the ramp, closed form after it."""
    if x <= v0 * delay:
        return v0 * v0
    t_r = delay + min(a / jerk, math.sqrt(2.0 * v0 / jerk))  # the ramp's end (or a stop in it)
    x_r, v_r = brake_state(t_r, v0, a, delay, jerk)
    if x < x_r:  # the distance grows with the time
        lo, hi = delay, t_r
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if brake_state(mid, v0, a, delay, jerk)[0] < x:
                lo = mid
            else:
                hi = mid
        v = brake_state(hi, v0, a, delay, jerk)[1]
        return v * v
    return max(v_r * v_r - 2.0 * a * (x - x_r), 0.0)


@njit(cache=True)
def stop_deceleration(s, kappa, s0, v0, a_top, mu, g, l_f, l_r, h, reserve, delay, jerk,
                      share=1.0):
    """The largest constant deceleration a <= a_top whose stop in the planner's model (dead
    time, jerk ramp, then a) from v0 at station s0 is nowhere slower, at any distance, than
    what the brake executes: jerk up to a_top, held at the cornering limit where the car is, at
    its speed there, on the path (s, kappa), of which the car delivers ``share``. a_top itself
    unless that limit binds somewhere on the stop (a bend ahead): then the one the bend,
    reached slower, allows."""
    a_max = mu * g
    if a_top <= 0.0:
        return 0.0
    # nothing to hold back if each axle keeps the lateral force of the sharpest curvature of
    # the whole stop at v0 (the lateral force only falls as the car slows) at no braking and
    # at a_top: the front axle's margin is concave in the braking, the rear's falls with it
    x_stop = brake_state(brake_time_to(v0, 0.0, a_top, delay, jerk), v0, a_top, delay, jerk)[0]
    a_y = reserve * v0 * v0 * _k_max(s, kappa, s0 + v0 * delay, s0 + x_stop + STOP_DT * v0)
    if a_y <= 1e-9 or (_axles_ok(a_top / share, a_y, a_max, mu, g, l_f, l_r, h)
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
        if a_y > 1e-9 and not _axles_ok(a / share, a_y, a_max, mu, g, l_f, l_r, h):
            a = min(a, share * cornering_limit(a_y, a_max, mu, g, l_f, l_r, h))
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


def stop_limit(brake, path, s0: float, v: float, mu: float, vehicle, a_top: float = math.inf,
               lead_s: float = 0.0, reserve: float = 2.0, g: float = G) -> float:
    """The constant deceleration [m/s^2] the braking predictions can count on from ``v`` at
    station ``s0`` of ``path`` (a :class:`~swerve.road.path.ReferencePath`), in the dead time
    of ``brake`` (a :class:`~swerve.vehicle.actuator.BrakeParams`, plus ``lead_s``) and its jerk:
    :meth:`~swerve.vehicle.actuator.BrakeParams.cornering_limit` here (at most ``a_top``), less
    where a bend ahead holds the brake back (:func:`stop_deceleration`: the predicted stop is
    then nowhere slower than the brake's, so its impact speeds bound the executed ones).

    A car whose full braking delivers ``a_top`` < mu g (its calibrated share of a mu g
    request, :func:`swerve.sim.braking.braking_deceleration`) is taken to deliver the same
    share of the cornering limit: the MB car (7.49 of 8.83 m/s^2 at mu 0.9) braked as on a
    straight on a 455 m bend at 90 km/h hit a car the prediction stopped short of, at 5.3 m/s,
    and at 2.6 m/s on a 278 m bend at 70 km/h, mu 1."""
    kappa = float(path.curvature_at(s0))
    share = min(float(a_top), mu * g) / (mu * g) if mu > 0.0 else 1.0
    a0 = min(float(a_top), share * brake.cornering_limit(v, kappa, mu, vehicle, reserve, g))
    if a0 <= 0.0:
        return 0.0
    return float(stop_deceleration(path.s, path.kappa, float(s0), float(v), a0, float(mu),
                                   float(g), float(vehicle.l_f), float(vehicle.l_r),
                                   float(vehicle.h_cg), float(reserve),
                                   brake.delay_s + float(lead_s), brake.jerk_mps3, share))


__all__ = ["STOP_DT", "STOP_DV", "STOP_T_CAP", "stop_deceleration", "stop_limit"]
