"""The model-inversion feedforward: the steering command that makes the model drive the path.

For a reference path of curvature kappa(s) at speed v the CoG's lateral acceleration is
v^2 kappa. The single-track model (eq. 1) with the nonlinear tyres of the default plant then
fixes the axle forces up to the car's own (zero) dynamics, which are integrated forward:

    J_z r' = l_f M v^2 kappa - L F_yr(alpha_r),   v_y' = v^2 kappa - v r,
    alpha_r = -atan((v_y - l_r r) / v)

(stable: the rear axle's restoring moment, the zeros of the lateral acceleration at the CoG).
The front axle must give F_yf cos(delta) = M v^2 kappa - F_yr, so the road-wheel angle is
delta = F_yf^{-1} + atan((v_y + l_f r) / v) with the magic formula inverted (clamped at its
peak: beyond it no steering helps). Finally the steering actuator (eq. 5) is inverted: the
command at t is delta + 2 xi/w delta' + delta''/w^2 at t + T_act.

Tyres: the magic formula of :mod:`swerve.vehicle.single_track_plant` with the design's mu,
the static axle loads and B C D = mu C (cornering stiffness), so on the default plant the
feedforward is the exact inverse up to the plant's small-angle terms and the control step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swerve.road.kernels import curvature_uniform
from swerve.vehicle.single_track_plant import _pacejka  # the plant's own magic formula

N_PAR = 12
"""Length of the parameter vector :func:`model_params` packs for :func:`inverse_table`."""
_M, _JZ, _LF, _LR, _CF, _CR, _TC, _TE, _DF, _DR, _W, _Z = range(N_PAR)
PEAK_USE = 0.999
"""Fraction of an axle's peak force the inverse asks at most (the peak itself has no slope)."""
V_MIN = 2.0
"""Below this speed [m/s] the feedforward is kinematic (delta = atan(L kappa))."""


def model_params(vehicle, actuator, mu: float) -> np.ndarray:
    """Pack the vehicle, its actuator and the friction for :func:`inverse_table`."""
    fzf, fzr = vehicle.static_axle_loads
    p = np.zeros(N_PAR)
    p[_M], p[_JZ] = vehicle.mass, vehicle.yaw_inertia
    p[_LF], p[_LR] = vehicle.l_f, vehicle.l_r
    p[_CF], p[_CR] = mu * vehicle.C_f, mu * vehicle.C_r
    p[_TC], p[_TE] = vehicle.tyre_C, vehicle.tyre_E
    p[_DF], p[_DR] = mu * fzf, mu * fzr
    p[_W], p[_Z] = actuator.omega, actuator.damping
    return p


@njit(cache=True, inline="always")
def _shape(x, E):
    return x - E * (x - math.atan(x))


@njit(cache=True)
def _pacejka_inv(F, K, C, E, D):
    """The slip angle that gives axle force F (clamped to PEAK_USE of the peak)."""
    q = F / D
    if q > PEAK_USE:
        q = PEAK_USE
    elif q < -PEAK_USE:
        q = -PEAK_USE
    target = math.tan(math.asin(q) / C)  # = x - E (x - atan x), monotonic in x for E <= 1
    x = target
    for _ in range(30):  # Newton on g(x) = shape(x) - target, g' = 1 - E x^2 / (1 + x^2)
        g = _shape(x, E) - target
        dg = 1.0 - E * x * x / (1.0 + x * x)
        step = g / dg
        x -= step
        if abs(step) < 1e-12:
            break
    return x * C * D / K


@njit(cache=True)
def _accel(vy, r, ay, v, p):
    """(v_y', r', F_yr) of the zero dynamics at lateral acceleration ay."""
    a_r = -math.atan2(vy - p[_LR] * r, v)
    fyr = _pacejka(a_r, p[_CR] / (p[_TC] * p[_DR]), p[_TC], p[_TE], p[_DR])
    L = p[_LF] + p[_LR]
    return ay - v * r, (p[_LF] * p[_M] * ay - L * fyr) / p[_JZ], fyr


@njit(cache=True)
def inverse_table(ps, pk, s0, v, dt, n, vy0, r0, p, delay, cmd, r_out):
    """Fill ``cmd[k]`` (steering command [rad]) and ``r_out[k]`` (model yaw rate [rad/s]) for
    the CoG at station ``s0 + v k dt`` on the path (``ps``, ``pk``), k < n, from the model
    state (``vy0``, ``r0``); ``delay`` is the actuator dead time [s]."""
    nd = int(math.ceil(delay / dt)) + 3
    m = n + nd
    delta = np.empty(m)
    L = p[_LF] + p[_LR]
    vy, r = vy0, r0
    if v < V_MIN:  # kinematic: no slip dynamics to invert
        for k in range(m):
            kap = curvature_uniform(ps, pk, s0 + v * k * dt)
            delta[k] = math.atan(L * kap)
            if k < n:
                r_out[k] = v * kap
    else:
        v2 = v * v
        for k in range(m):
            s = s0 + v * k * dt
            ay = v2 * curvature_uniform(ps, pk, s)
            dvy, dr, fyr = _accel(vy, r, ay, v, p)
            ffc = p[_M] * ay - fyr  # F_yf cos(delta)
            a_f = _pacejka_inv(ffc, p[_CF], p[_TC], p[_TE], p[_DF])
            delta[k] = a_f + math.atan2(vy + p[_LF] * r, v)
            if k < n:
                r_out[k] = r
            # midpoint step to the next sample (curvature at the half step)
            ay_h = v2 * curvature_uniform(ps, pk, s + 0.5 * v * dt)
            dvy2, dr2, _ = _accel(vy + 0.5 * dt * dvy, r + 0.5 * dt * dr, ay_h, v, p)
            vy += dt * dvy2
            r += dt * dr2
    # invert the actuator: u = delta + 2 xi / w delta' + delta'' / w^2, read T_act ahead
    w, z = p[_W], p[_Z]
    u = np.empty(m)
    for k in range(m):
        km, kp = (k - 1 if k > 0 else 0), (k + 1 if k < m - 1 else m - 1)
        d1 = (delta[kp] - delta[km]) / ((kp - km) * dt) if kp > km else 0.0
        d2 = 0.0
        if 0 < k < m - 1:
            d2 = (delta[k + 1] - 2.0 * delta[k] + delta[k - 1]) / (dt * dt)
        u[k] = delta[k] + 2.0 * z / w * d1 + d2 / (w * w)
    for k in range(n):
        q = k + delay / dt
        i = int(q)
        f = q - i
        cmd[k] = u[i] + f * (u[i + 1] - u[i])


__all__ = ["N_PAR", "PEAK_USE", "V_MIN", "inverse_table", "model_params"]
