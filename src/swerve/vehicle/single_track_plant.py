"""The default nonlinear plant: a single-track model with magic-formula lateral tyres.

States (x, y, psi, v_x, v_y, r) of the body plus (delta_w, delta_w') of the steering actuator
(eq. 5: second order, exact delay as a delay line at the plant step, angle and rate limits).
Tyres: F_y = D sin(C atan(B a - E (B a - atan(B a)))) per axle, with peak D = mu F_z on the
axle's current load, and B = mu C_axle / (C D) so that the slope at zero slip, B C D, is
always mu times the axle cornering stiffness: exactly the linear model's value at that mu
(:func:`swerve.vehicle.params.cornering_stiffness`). Axle loads carry the longitudinal load
transfer M a_x h / L, which moves the saturation limit of each axle, not its slope (a load-
proportional slope would make the car oversteer and spin under full braking, which an ESC
car does not). During braking each axle's lateral peak shrinks on the friction ellipse,
keeping at least 30 % (what an ABS keeps at full braking). Speed is held constant (an ideal
speed controller) unless a deceleration is requested; then the brake actuator
(:class:`BrakeParams`) builds it up to min(request, mu g).
Below 1.5 m/s the lateral states blend into the kinematic model, so the car comes to a clean
standstill without dividing by v_x. Fixed-step RK4, 1 kHz by default, compiled with numba.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swerve.units import G
from swerve.vehicle.actuator import ActuatorParams, BrakeParams
from swerve.vehicle.delay import delay_steps
from swerve.vehicle.kernels import (
    brake_ramp,
    brake_target,
    clip_command,
    delay_push,
    limit_state,
    steer_accel,
)
from swerve.vehicle.params import VehicleParams
from swerve.vehicle.plant import N_OUT, Plant

# parameter vector layout for the compiled kernel
(_M, _JZ, _LF, _LR, _H, _KF, _CSH, _E, _KR, _MU, _DMAX, _RMAX, _W, _Z, _TB, _JB) = range(16)
V_BLEND_LO = 0.5  # below this speed [m/s] the lateral states are purely kinematic
V_BLEND_HI = 1.5  # above this speed the dynamic model applies alone
TAU_KIN = 0.05  # time constant [s] of the pull towards the kinematic lateral states


@njit(cache=True, fastmath=True, inline="always")
def _pacejka(alpha, B, C, E, D):
    x = B * alpha
    return D * math.sin(C * math.atan(x - E * (x - math.atan(x))))


@njit(cache=True, fastmath=True, error_model="numpy")
def _deriv(s, d_des, a_b, p, ds):
    """Right-hand side; writes d(state)/dt into ds and returns (a_x, a_y)."""
    psi, vx, vy, r, d, dd = s[2], s[3], s[4], s[5], s[6], s[7]
    m, lf, lr, h = p[_M], p[_LF], p[_LR], p[_H]
    L = lf + lr
    # steering actuator (eq. 5, delay handled by the caller)
    w = p[_W]
    ds[6] = dd
    ds[7] = steer_accel(d_des, d, dd, w, p[_Z])
    # loads with longitudinal transfer (a_x = -a_b)
    fzf = m * G * lr / L + m * a_b * h / L
    fzr = m * G * lf / L - m * a_b * h / L
    if fzr < 0.0:
        fzr = 0.0
    mu = p[_MU]
    u = a_b / (mu * G)
    if u > 0.9539:  # keep >= 30 % of lateral grip at full braking
        u = 0.9539
    ell = math.sqrt(1.0 - u * u)
    vxe = vx if vx > V_BLEND_LO else V_BLEND_LO
    af = d - math.atan2(vy + lf * r, vxe)
    ar = -math.atan2(vy - lr * r, vxe)
    csh = p[_CSH]
    dyf = mu * fzf * ell + 1.0  # +1 N keeps B finite on an unloaded axle
    dyr = mu * fzr * ell + 1.0
    fyf = _pacejka(af, mu * p[_KF] / (csh * dyf), csh, p[_E], dyf)
    fyr = _pacejka(ar, mu * p[_KR] / (csh * dyr), csh, p[_E], dyr)
    cd = math.cos(d)
    ay = (fyf * cd + fyr) / m
    vy_dot = ay - vx * r
    r_dot = (lf * fyf * cd - lr * fyr) / p[_JZ]
    if vx < V_BLEND_HI:  # blend into the kinematic model near standstill
        wdyn = (vx - V_BLEND_LO) / (V_BLEND_HI - V_BLEND_LO)
        if wdyn < 0.0:
            wdyn = 0.0
        t = math.tan(d)
        vy_k = vx * lr / L * t
        r_k = vx / L * t
        vy_dot = wdyn * vy_dot + (1.0 - wdyn) * (vy_k - vy) / TAU_KIN
        r_dot = wdyn * r_dot + (1.0 - wdyn) * (r_k - r) / TAU_KIN
        ay = vy_dot + vx * r
    vx_dot = 0.0
    if a_b > 0.0:
        vx_dot = -a_b
        if vx <= 0.0:
            vx_dot = 0.0
    c, sn = math.cos(psi), math.sin(psi)
    ds[0] = vx * c - vy * sn
    ds[1] = vx * sn + vy * c
    ds[2] = r
    ds[3] = vx_dot
    ds[4] = vy_dot
    ds[5] = r_dot
    return vx_dot - vy * r, ay


@njit(cache=True, fastmath=True, error_model="numpy")
def _advance(s, p, buf, bi, delta_cmd, n, dt, t0, t_req, decel_cmd, out):
    """n RK4 steps of dt; returns the new ring-buffer index. Fills ``out``."""
    dmax, rmax = p[_DMAX], p[_RMAX]
    k1 = np.empty(8)
    k2 = np.empty(8)
    k3 = np.empty(8)
    k4 = np.empty(8)
    tmp = np.empty(8)
    rate_peak = 0.0
    cmd, limited = clip_command(delta_cmd, dmax)
    a_lim = brake_target(decel_cmd, p[_MU])
    d_des = cmd
    a_b = 0.0
    ax = 0.0
    ay = 0.0
    for k in range(n):
        d_des, bi = delay_push(buf, bi, cmd)  # the exact delay, at the plant step
        t = t0 + k * dt
        a_b = 0.0
        if t_req >= 0.0:
            a_b = brake_ramp(t + 0.5 * dt - t_req, p[_TB], p[_JB], a_lim)
        _deriv(s, d_des, a_b, p, k1)
        for i in range(8):
            tmp[i] = s[i] + 0.5 * dt * k1[i]
        _deriv(tmp, d_des, a_b, p, k2)
        for i in range(8):
            tmp[i] = s[i] + 0.5 * dt * k2[i]
        _deriv(tmp, d_des, a_b, p, k3)
        for i in range(8):
            tmp[i] = s[i] + dt * k3[i]
        _deriv(tmp, d_des, a_b, p, k4)
        for i in range(8):
            s[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if s[3] < 0.0:
            s[3] = 0.0
        s[6], s[7], lim = limit_state(s[6], s[7], dmax, rmax)  # rate, then angle
        if lim > limited:
            limited = lim
        if abs(s[7]) > rate_peak:
            rate_peak = abs(s[7])
        # flush decaying lateral states before they turn subnormal (a 10x slower FPU path)
        for i in range(4, 8):
            if abs(s[i]) < 1e-150:
                s[i] = 0.0
    ax, ay = _deriv(s, d_des, a_b, p, k1)
    for i in range(8):
        out[i] = s[i]
    out[8] = ax
    out[9] = ay
    out[10] = limited
    out[11] = rate_peak
    out[12] = d_des
    return bi


class SingleTrackPlant(Plant):
    """Nonlinear single-track plant with magic-formula tyres (the default plant)."""

    name = "single-track"

    def __init__(
        self,
        vehicle: VehicleParams,
        actuator: ActuatorParams | None = None,
        mu: float = 1.0,
        dt: float = 1e-3,
        brake: BrakeParams | None = None,
    ) -> None:
        super().__init__(vehicle, actuator, mu, dt, brake)
        self._buf = np.zeros(delay_steps(self.actuator.delay_s, self.dt))
        self._bi = 0
        C = vehicle.tyre_C
        a = self.actuator
        self._p = np.array([
            vehicle.mass, vehicle.yaw_inertia, vehicle.l_f, vehicle.l_r, vehicle.h_cg,
            vehicle.C_f, C, vehicle.tyre_E, vehicle.C_r, self.mu,
            vehicle.max_steer, vehicle.max_steer_rate, a.omega, a.damping,
            self.brake.delay_s, self.brake.jerk_mps3,
        ])
        self._s = np.zeros(8)
        self._last_duration = -1.0
        self._n = 0
        self.reset()

    def lateral_force(self, alpha: np.ndarray, axle: str = "front") -> np.ndarray:
        """Axle lateral force [N] at slip ``alpha`` [rad], static load, this plant's mu."""
        fzf, fzr = self.vehicle.static_axle_loads
        k = self._p[_KF] if axle == "front" else self._p[_KR]
        E, C = self._p[_E], self._p[_CSH]
        D = self.mu * (fzf if axle == "front" else fzr) + 1.0
        x = self.mu * k / (C * D) * np.asarray(alpha, dtype=float)
        return D * np.sin(C * np.arctan(x - E * (x - np.arctan(x))))

    def reset(self, x: float = 0.0, y: float = 0.0, psi: float = 0.0, v: float = 25.0) -> None:
        v = self._check_reset(v)
        self._s[:] = (x, y, psi, v, 0.0, 0.0, 0.0, 0.0)
        self._buf[:] = 0.0
        self._bi = 0
        self.t = 0.0
        self._t_brake = -1.0
        self.out[:] = 0.0
        self.out[:8] = self._s

    def advance(self, delta_cmd: float, duration: float, decel_cmd: float = 0.0) -> None:
        if duration != self._last_duration:
            self._check_step(delta_cmd, duration, decel_cmd)
            self._n = max(1, int(round(duration / self.dt)))
            self._last_duration = duration
        if not (decel_cmd >= 0.0) or delta_cmd != delta_cmd:
            self._check_step(delta_cmd, duration, decel_cmd)
        t_req = self._brake_request_time(decel_cmd)
        n = self._n
        self._bi = _advance(self._s, self._p, self._buf, self._bi, delta_cmd, n, self.dt, self.t,
                            t_req, decel_cmd, self.out)
        self.t += n * self.dt

assert N_OUT == 13
