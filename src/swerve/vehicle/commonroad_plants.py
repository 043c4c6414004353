"""CommonRoad's single-track drift (STD) and multi-body (MB) models as swerve plants.

Both wrap the models of commonroad-vehicle-models (``vehiclemodels``) behind the
:class:`~swerve.vehicle.plant.Plant` interface and fill ``out`` like :class:`SingleTrackPlant`
(CoG position and body-frame velocities; for MB the sprung mass's, with a_y the total lateral
force over the total mass).

Parameters. ``parameter_set`` picks the vehiclemodels set; by default the matching one when
``vehicle.name`` is a CommonRoad preset (ford-escort 1, bmw-320i 2, vw-vanagon 3), else set 2
(BMW 320i). The vehicle's mass, yaw inertia, l_f, l_r and CoG height then always overwrite the
set's values (a no-op for the presets); for MB the sprung and unsprung masses, roll / pitch
inertias and the suspension and tyre spring and damper rates scale with the mass ratio, so the
suspension frequencies stay. The steering limits are the vehicle's (the presets carry
CommonRoad's, 0.4 rad/s). The tyres stay CommonRoad's (cornering stiffness 21.9 /rad times the
load), so only a CommonRoad preset has the same C_f, C_r as ``vehicle``. Friction mu scales the
whole tyre characteristic: p_dy1, p_dx1 (peaks) and, with ``mu_scales_stiffness`` (default),
p_ky1, p_kx1 (slopes): the convention of the built-in tyres and :func:`cornering_stiffness`.

Steering. The swerve actuator (eq. 5: delay line at the plant step, second order, angle and
rate limits) runs at the plant step with its exact zero-order-hold discretisation and gives the
reference angle delta_w and rate delta_w' (linear between steps). A servo turns them into the
models' input, the steering rate: v_delta = clip(delta_w' + K_SERVO (delta_w - delta), +-rate
limit). The feed-forward makes the model's wheel follow the actuator exactly while no limit is
hit; the proportional part (10 ms time constant) removes the error left by a clip. The models
apply their own ``steering_constraints`` (angle stop, rate clip) on top; any clip sets LIMITED.

Longitudinal. A speed controller holds the reset speed: acceleration input K_V (v_ref - v).
Once a deceleration is requested the input is -a_b from the brake actuator (ramp to min(request,
mu g)), times 1 + n I_y_w / (m R_w^2) because CommonRoad turns the input into wheel torque
m R_w a and part of it spins the wheels down. v_ref follows the speed while braking, so the car
holds its speed when the request ends. CommonRoad's brake split is fixed (``T_sb``) and it has
no ABS: braking near mu g locks the rear wheels and the car spins. ``abs_brake`` (default) adds
a select-low ABS that scales the input down while the largest wheel slip is inside ABS_SLIP;
with the BMW's split this caps straight-line braking near 0.9 mu g. Below V_STOP under braking
the car is stopped and its states frozen (the models would creep backwards at standstill).

Integration. STD: fixed-step RK4 at the plant step, split into sub-steps at low speed where the
wheel-spin modes get stiff (eigenvalue R_w^2 p_kx1 F_z / (I_y_w v), plus the ABS gain). Backend
``"numba"`` (default) runs a line-by-line compiled port of ``vehicle_dynamics_std`` (zero
camber), checked against the original in the tests; ``"python"`` calls the original itself,
~40x slower. MB: ``scipy.integrate.solve_ivp`` (RK23, rtol 1e-3, per-state atol) over each
control interval, because its right-hand side switches (kinematic below 0.1 m/s, wheel-spin
clamps); the positions are integrated relative to the interval start so that atol governs
them. MB does not model wheel lift-off (a tyre load turns negative near 0.9 g for the BMW):
the plant raises ParameterError when it happens. The models change their state argument in
place, so they only ever see copies. STD is valid while |beta| < 90 deg.
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba import njit

from swerve.errors import ParameterError, PlantError, check_range
from swerve.vehicle.actuator import ActuatorParams, BrakeParams, DelayLine
from swerve.vehicle.commonroad_presets import load_parameter_set, require_vehiclemodels
from swerve.vehicle.params import COMMONROAD_PRESETS, G, VehicleParams
from swerve.vehicle.plant import (
    AX,
    AY,
    DELTA,
    DELTA_DES,
    DELTA_RATE,
    DELTA_RATE_PEAK,
    LIMITED,
    N_OUT,
    PSI,
    VX,
    VY,
    Plant,
    X,
    Y,
)
from swerve.vehicle.plant import R as R_OUT

K_SERVO = 100.0
"""Proportional gain [1/s] of the steering servo (time constant 10 ms)."""
K_V = 5.0
"""Gain [1/s] of the speed controller that holds the reset speed."""
V_STOP = 0.1
"""Speed [m/s] below which a braking car is stopped (its states frozen)."""
ABS_SLIP = (0.10, 0.15)
"""ABS band of longitudinal slip: full brake input below the first, none above the second."""
DEFAULT_PARAMETER_SET = 2
"""vehiclemodels set for vehicles that are not CommonRoad presets (BMW 320i)."""
_RK4_STAB = 1.5  # |lambda h| kept below this (RK4's real-axis limit is 2.78)
_MAX_SUB = 400

# actuator / loop parameter vector q
(_F00, _F01, _F10, _F11, _G0, _G1, _DMAX, _RMAX, _KS, _KV, _TB, _JB, _VSTOP, _LAMW, _LAMA,
 _ABS_LO, _ABS_HI, _BG) = range(18)

# STD parameter vector p (only what vehicle_dynamics_std reads, zero camber)
(_A, _B, _M, _IZ, _HS, _RW, _IYW, _TSB, _TSE, _SMIN, _SMAX, _SVMIN, _SVMAX, _LVMIN, _LVMAX,
 _LVSW, _LAMAX, _PCX1, _PDX1, _PEX1, _PKX1, _PHX1, _PVX1, _RBX1, _RBX2, _RCX1, _REX1, _RHX1,
 _PCY1, _PDY1, _PEY1, _PKY1, _RBY1, _RBY2, _RBY3, _RCY1, _REY1, _RHY1, _RVY1, _RVY4, _RVY5,
 _RVY6) = range(42)
_N_STD_P = 42


# --------------------------------------------------------------------------------------------
# parameters


def _scale_mass(p, ratio: float) -> None:
    for f in ("m", "m_s", "m_uf", "m_ur", "I_Phi_s", "I_y_s", "I_xz_s", "I_uf", "I_ur",
              "K_sf", "K_sdf", "K_sr", "K_sdr", "K_zt", "K_ras", "K_rad", "K_tsf", "K_tsr"):
        setattr(p, f, getattr(p, f) * ratio)
    p.K_lt = p.K_lt / ratio


def commonroad_parameters(vehicle: VehicleParams, parameter_set: int | None = None,
                          mu: float = 1.0, mu_scales_stiffness: bool = True):
    """The vehiclemodels parameter object a CommonRoad plant uses for ``vehicle`` at ``mu``."""
    require_vehiclemodels()
    if parameter_set is None:
        parameter_set = COMMONROAD_PRESETS.get(vehicle.name, DEFAULT_PARAMETER_SET)
    p = load_parameter_set(parameter_set)
    ratio = vehicle.mass / p.m
    if abs(ratio - 1.0) > 1e-12:
        _scale_mass(p, ratio)
    p.m = vehicle.mass
    p.I_z = vehicle.yaw_inertia
    p.a = vehicle.l_f
    p.b = vehicle.l_r
    dh = vehicle.h_cg - p.h_cg
    p.h_cg = vehicle.h_cg
    p.h_s = p.h_s + dh
    p.steering.max = vehicle.max_steer
    p.steering.min = -vehicle.max_steer
    p.steering.v_max = vehicle.max_steer_rate
    p.steering.v_min = -vehicle.max_steer_rate
    t = p.tire
    t.p_dy1 *= mu
    t.p_dx1 *= mu
    if mu_scales_stiffness:
        t.p_ky1 *= mu
        t.p_kx1 *= mu
    return p


def _std_vector(p) -> np.ndarray:
    t, s, lo = p.tire, p.steering, p.longitudinal
    v = np.array([
        p.a, p.b, p.m, p.I_z, p.h_s, p.R_w, p.I_y_w, p.T_sb, p.T_se, s.min, s.max, s.v_min,
        s.v_max, lo.v_min, lo.v_max, lo.v_switch, lo.a_max, t.p_cx1, t.p_dx1, t.p_ex1, t.p_kx1,
        t.p_hx1, t.p_vx1, t.r_bx1, t.r_bx2, t.r_cx1, t.r_ex1, t.r_hx1, t.p_cy1, t.p_dy1,
        t.p_ey1, t.p_ky1, t.r_by1, t.r_by2, t.r_by3, t.r_cy1, t.r_ey1, t.r_hy1, t.r_vy1,
        t.r_vy4, t.r_vy5, t.r_vy6,
    ], dtype=float)
    assert v.shape[0] == _N_STD_P
    return v


def _actuator_zoh(a: ActuatorParams, dt: float) -> tuple[float, ...]:
    """Exact zero-order-hold discretisation (Phi, Gamma) of eq. (5)'s second-order part."""
    from scipy.linalg import expm

    w, z = a.omega, a.damping
    m = np.zeros((3, 3))
    m[0, 1] = 1.0
    m[1, 0] = -w * w
    m[1, 1] = -2.0 * z * w
    m[1, 2] = w * w
    e = expm(m * dt)
    return e[0, 0], e[0, 1], e[1, 0], e[1, 1], e[0, 2], e[1, 2]


# --------------------------------------------------------------------------------------------
# compiled kernels


@njit(cache=True)
def _actuator_knots(act, buf, bi, cmd, n, q, kd, kdd):
    """n actuator steps (delay line, ZOH, limits); fills knots; returns (bi, d_des, limited)."""
    nbuf = buf.shape[0]
    dmax, rmax = q[_DMAX], q[_RMAX]
    limited = 0.0
    d_des = cmd
    kd[0] = act[0]
    kdd[0] = act[1]
    for k in range(n):
        if nbuf > 0:
            d_des = buf[bi]
            buf[bi] = cmd
            bi += 1
            if bi == nbuf:
                bi = 0
        d, dd = act[0], act[1]
        d1 = q[_F00] * d + q[_F01] * dd + q[_G0] * d_des
        dd1 = q[_F10] * d + q[_F11] * dd + q[_G1] * d_des
        if dd1 > rmax:
            dd1 = rmax
            limited = 1.0
        elif dd1 < -rmax:
            dd1 = -rmax
            limited = 1.0
        if d1 > dmax:
            d1 = dmax
            if dd1 > 0.0:
                dd1 = 0.0
            limited = 1.0
        elif d1 < -dmax:
            d1 = -dmax
            if dd1 < 0.0:
                dd1 = 0.0
            limited = 1.0
        act[0] = d1
        act[1] = dd1
        kd[k + 1] = d1
        kdd[k + 1] = dd1
    return bi, d_des, limited


@njit(cache=True, inline="always")
def _steering_constraints(delta, v, p):
    if (delta <= p[_SMIN] and v <= 0.0) or (delta >= p[_SMAX] and v >= 0.0):
        return 0.0
    if v <= p[_SVMIN]:
        return p[_SVMIN]
    if v >= p[_SVMAX]:
        return p[_SVMAX]
    return v


@njit(cache=True, inline="always")
def _acceleration_constraints(v, a, p):
    pos_limit = p[_LAMAX]
    if v > p[_LVSW]:
        pos_limit = p[_LAMAX] * p[_LVSW] / v
    if (v <= p[_LVMIN] and a <= 0.0) or (v >= p[_LVMAX] and a >= 0.0):
        return 0.0
    if a <= -p[_LAMAX]:
        return -p[_LAMAX]
    if a >= pos_limit:
        return pos_limit
    return a


@njit(cache=True, inline="always")
def _mf(B, C, D, E, x):
    bx = B * x
    return D * math.sin(C * math.atan(bx - E * (bx - math.atan(bx))))


@njit(cache=True, inline="always")
def _pure_x(slip, fz, p):
    """formula_longitudinal at zero camber (its S_vx sits inside the sine, as there)."""
    kappa = -slip + p[_PHX1]
    B = (fz * p[_PKX1]) / (p[_PCX1] * (p[_PDX1] * fz))
    bx = B * kappa
    return p[_PDX1] * fz * math.sin(
        p[_PCX1] * math.atan(bx - p[_PEX1] * (bx - math.atan(bx))) + fz * p[_PVX1])


@njit(cache=True, inline="always")
def _comb_x(slip, alpha, f0x, p):
    """formula_longitudinal_comb."""
    sh = p[_RHX1]
    B = p[_RBX1] * math.cos(math.atan(p[_RBX2] * slip))
    C, E = p[_RCX1], p[_REX1]
    bs = B * sh
    d = f0x / math.cos(C * math.atan(bs - E * (bs - math.atan(bs))))
    ba = B * (alpha + sh)
    return d * math.cos(C * math.atan(ba - E * (ba - math.atan(ba))))


@njit(cache=True, inline="always")
def _comb_y(slip, alpha, mu_y, fz, f0y, p):
    """formula_lateral_comb at zero camber."""
    sh = p[_RHY1]
    B = p[_RBY1] * math.cos(math.atan(p[_RBY2] * (alpha - p[_RBY3])))
    C, E = p[_RCY1], p[_REY1]
    bs = B * sh
    d = f0y / math.cos(C * math.atan(bs - E * (bs - math.atan(bs))))
    dv = mu_y * fz * p[_RVY1] * math.cos(math.atan(p[_RVY4] * alpha))
    sv = dv * math.sin(p[_RVY5] * math.atan(p[_RVY6] * slip))
    bk = B * (slip + sh)
    return d * math.cos(C * math.atan(bk - E * (bk - math.atan(bk)))) + sv


@njit(cache=True, error_model="numpy")
def _std_rhs_nb(x, u0, u1, p, f):
    """Port of vehiclemodels.vehicle_dynamics_std (zero camber); writes f, keeps x."""
    g = 9.81
    lf, lr = p[_A], p[_B]
    lwb = lf + lr
    m, I = p[_M], p[_IZ]
    v_s, v_b = 0.2, 0.05
    v_min = v_s / 2.0
    delta, v, psi, r, beta, wf, wr = x[2], x[3], x[4], x[5], x[6], x[7], x[8]
    us = _steering_constraints(delta, u0, p)
    ua = _acceleration_constraints(v, u1, p)
    sb, cb = math.sin(beta), math.cos(beta)
    sd, cd = math.sin(delta), math.cos(delta)
    if v > v_min:
        alpha_f = math.atan((v * sb + r * lf) / (v * cb)) - delta
        alpha_r = math.atan((v * sb - r * lr) / (v * cb))
    else:
        alpha_f = 0.0
        alpha_r = 0.0
    fzf = m * (-ua * p[_HS] + g * lr) / lwb
    fzr = m * (ua * p[_HS] + g * lf) / lwb
    u_wf = max(0.0, v * cb * cd + (v * sb + lf * r) * sd)
    u_wr = max(0.0, v * cb)
    s_f = 1.0 - p[_RW] * wf / max(u_wf, v_min)
    s_r = 1.0 - p[_RW] * wr / max(u_wr, v_min)
    # tyre forces: pure slip, then combined slip (tire_model.py, gamma = 0)
    f0xf = _pure_x(s_f, fzf, p)
    f0xr = _pure_x(s_r, fzr, p)
    mu_y = p[_PDY1]
    f0yf = _mf((fzf * p[_PKY1]) / (p[_PCY1] * (mu_y * fzf)), p[_PCY1], mu_y * fzf, p[_PEY1],
               alpha_f)
    f0yr = _mf((fzr * p[_PKY1]) / (p[_PCY1] * (mu_y * fzr)), p[_PCY1], mu_y * fzr, p[_PEY1],
               alpha_r)
    fxf = _comb_x(s_f, alpha_f, f0xf, p)
    fxr = _comb_x(s_r, alpha_r, f0xr, p)
    fyf = _comb_y(s_f, alpha_f, mu_y, fzf, f0yf, p)
    fyr = _comb_y(s_r, alpha_r, mu_y, fzr, f0yr, p)
    if ua > 0.0:
        t_b = 0.0
        t_e = m * p[_RW] * ua
    else:
        t_b = m * p[_RW] * ua
        t_e = 0.0
    sdb, cdb = math.sin(delta - beta), math.cos(delta - beta)
    d_v = (-fyf * sdb + fyr * sb + fxr * cb + fxf * cdb) / m
    dd_psi = (fyf * cd * lf - fyr * lr + fxf * sd * lf) / I
    if v > v_min:
        d_beta = -r + (fyf * cdb + fyr * cb - fxr * sb + fxf * sdb) / (m * v)
    else:
        d_beta = 0.0
    d_wf = (-p[_RW] * fxf + p[_TSB] * t_b + p[_TSE] * t_e) / p[_IYW] if wf >= 0.0 else 0.0
    wf = max(0.0, wf)
    d_wr = ((-p[_RW] * fxr + (1.0 - p[_TSB]) * t_b + (1.0 - p[_TSE]) * t_e) / p[_IYW]
            if wr >= 0.0 else 0.0)
    wr = max(0.0, wr)
    # kinematic model (vehicle_dynamics_ks_cog) and the blend at low speed
    td = math.tan(delta)
    beta_ks = math.atan(td * lr / lwb)
    f_ks4 = v * math.cos(beta_ks) * td / lwb
    d_beta_ks = (lr * us) / (lwb * cd ** 2 * (1.0 + (td ** 2 * lr / lwb) ** 2))
    dd_psi_ks = (ua * cb * td - v * sb * d_beta_ks * td + v * cb * us / cd ** 2) / lwb
    d_wf_ks = (1.0 / 0.02) * (u_wf / p[_RW] - wf)
    d_wr_ks = (1.0 / 0.02) * (u_wr / p[_RW] - wr)
    w_std = 0.5 * (math.tanh((v - v_s) / v_b) + 1.0)
    w_ks = 1.0 - w_std
    f[0] = v * math.cos(beta + psi)
    f[1] = v * math.sin(beta + psi)
    f[2] = us
    f[3] = w_std * d_v + w_ks * ua
    f[4] = w_std * r + w_ks * f_ks4
    f[5] = w_std * dd_psi + w_ks * dd_psi_ks
    f[6] = w_std * d_beta + w_ks * d_beta_ks
    f[7] = w_std * d_wf + w_ks * d_wf_ks
    f[8] = w_std * d_wr + w_ks * d_wr_ks


@njit(cache=True, inline="always")
def _abs_factor(slip, lo, hi):
    """Select-low ABS: the share of the brake request passed at the largest wheel slip."""
    if slip <= lo:
        return 1.0
    if slip >= hi:
        return 0.0
    return (hi - slip) / (hi - lo)


@njit(cache=True)
def _std_max_slip(x, p):
    """The larger longitudinal slip of the STD model's two wheels (as the model computes it)."""
    delta, v, r, beta = x[2], x[3], x[5], x[6]
    u_wf = v * math.cos(beta) * math.cos(delta) + (v * math.sin(beta) + p[_A] * r) * math.sin(delta)
    u_wr = v * math.cos(beta)
    s_f = 1.0 - p[_RW] * x[7] / max(u_wf, 0.1)
    s_r = 1.0 - p[_RW] * x[8] / max(u_wr, 0.1)
    return max(s_f, s_r)


@njit(cache=True, error_model="numpy")
def _std_stage(x, tau, dt, kd0, kd1, kdd0, kdd1, t_abs, t_req, a_lim, braking, vref, frozen,
               q, p, f):
    """Servo and speed/brake inputs at one RK stage, then the STD right-hand side into f."""
    w = tau / dt
    u0 = kdd0 + (kdd1 - kdd0) * w + q[_KS] * (kd0 + (kd1 - kd0) * w - x[2])
    lim = 0.0
    if u0 > q[_RMAX]:
        u0 = q[_RMAX]
        lim = 1.0
    elif u0 < -q[_RMAX]:
        u0 = -q[_RMAX]
        lim = 1.0
    if frozen:
        for i in range(9):
            f[i] = 0.0
        f[2] = _steering_constraints(x[2], u0, p)
    else:
        if braking:
            a_b = q[_JB] * (t_abs - t_req - q[_TB])
            if a_b < 0.0:
                a_b = 0.0
            elif a_b > a_lim:
                a_b = a_lim
            if q[_ABS_HI] > 0.0 and a_b > 0.0:
                a_b *= _abs_factor(_std_max_slip(x, p), q[_ABS_LO], q[_ABS_HI])
            u1 = -a_b * q[_BG]
        else:
            u1 = q[_KV] * (vref - x[3])
        _std_rhs_nb(x, u0, u1, p, f)
    if f[2] != u0:
        lim = 1.0
    return lim


@njit(cache=True, error_model="numpy")
def _std_integrate(s, kd, kdd, n, dt, t0, t_req, a_lim, braking, aux, q, p, out):
    """n plant steps of RK4 (sub-stepped at low speed); fills ``out``; returns limited."""
    vref = aux[0]
    limited = 0.0
    rate_peak = 0.0
    k1 = np.zeros(9)
    k2 = np.zeros(9)
    k3 = np.zeros(9)
    k4 = np.zeros(9)
    tmp = np.zeros(9)
    frozen = False
    for k in range(n):
        frozen = s[3] <= q[_VSTOP] and (braking or vref <= q[_VSTOP])
        if frozen:
            s[3] = 0.0
            s[5] = 0.0
            s[7] = 0.0
            s[8] = 0.0
            vref = 0.0
            m_sub = 1
        else:
            u = s[3] * math.cos(s[6])
            if u < 0.1:
                u = 0.1
            lam = q[_LAMW] + q[_LAMA] * a_lim if braking else q[_LAMW]
            m_sub = int(dt * lam / (u * _RK4_STAB)) + 1
            if m_sub > _MAX_SUB:
                m_sub = _MAX_SUB
        h = dt / m_sub
        kd0, kd1, kdd0, kdd1 = kd[k], kd[k + 1], kdd[k], kdd[k + 1]
        tk = t0 + k * dt
        for j in range(m_sub):
            tau = j * h
            lim = _std_stage(s, tau, dt, kd0, kd1, kdd0, kdd1, tk + tau, t_req, a_lim,
                             braking, vref, frozen, q, p, k1)
            if lim > limited:
                limited = lim
            if abs(k1[2]) > rate_peak:
                rate_peak = abs(k1[2])
            for i in range(9):
                tmp[i] = s[i] + 0.5 * h * k1[i]
            _std_stage(tmp, tau + 0.5 * h, dt, kd0, kd1, kdd0, kdd1, tk + tau + 0.5 * h, t_req,
                       a_lim, braking, vref, frozen, q, p, k2)
            for i in range(9):
                tmp[i] = s[i] + 0.5 * h * k2[i]
            _std_stage(tmp, tau + 0.5 * h, dt, kd0, kd1, kdd0, kdd1, tk + tau + 0.5 * h, t_req,
                       a_lim, braking, vref, frozen, q, p, k3)
            for i in range(9):
                tmp[i] = s[i] + h * k3[i]
            _std_stage(tmp, tau + h, dt, kd0, kd1, kdd0, kdd1, tk + tau + h, t_req, a_lim,
                       braking, vref, frozen, q, p, k4)
            for i in range(9):
                s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if s[7] < 0.0:  # negative wheel spin forbidden (the model clamps its argument)
                s[7] = 0.0
            if s[8] < 0.0:
                s[8] = 0.0
            if s[3] < 0.0:
                s[3] = 0.0
        if braking:
            vref = s[3]
    # final derivative for the accelerations and the applied steering rate
    tk = t0 + (n - 1) * dt
    _std_stage(s, dt, dt, kd[n - 1], kd[n], kdd[n - 1], kdd[n], tk + dt, t_req, a_lim, braking,
               vref, frozen, q, p, k1)
    v, beta, r = s[3], s[6], s[5]
    cb, sb = math.cos(beta), math.sin(beta)
    out[0] = s[0]
    out[1] = s[1]
    out[2] = s[4]
    out[3] = v * cb
    out[4] = v * sb
    out[5] = r
    out[6] = s[2]
    out[7] = k1[2]
    out[8] = k1[3] * cb - v * sb * (k1[6] + r)
    out[9] = k1[3] * sb + v * cb * (k1[6] + r)
    out[11] = rate_peak
    aux[0] = vref
    return limited


def _rebind(fn, **names):
    """A pure-Python copy of the numba function ``fn`` with some globals replaced."""
    py = fn.py_func
    g = dict(py.__globals__)
    g.update(names)
    return types.FunctionType(py.__code__, g, py.__name__, py.__defaults__, py.__closure__)


def _reference_std_integrator(p_obj):
    """The STD integrator calling vehiclemodels' own right-hand side (backend "python")."""
    from vehiclemodels.vehicle_dynamics_std import vehicle_dynamics_std

    def rhs(x, u0, u1, p, f):
        f[:] = vehicle_dynamics_std(x.tolist(), [u0, u1], p_obj)  # a copy: it clamps x in place

    stage = _rebind(_std_stage, _std_rhs_nb=rhs,
                    _steering_constraints=_steering_constraints.py_func)
    return _rebind(_std_integrate, _std_stage=stage)


# --------------------------------------------------------------------------------------------
# plants


class _CommonRoadPlant(Plant):
    """Shared actuator, servo, brake and parameter handling of the CommonRoad plants."""

    _n_wheels = 2

    def __init__(
        self,
        vehicle: VehicleParams,
        actuator: ActuatorParams | None = None,
        mu: float = 1.0,
        dt: float = 1e-3,
        brake: BrakeParams | None = None,
        *,
        parameter_set: int | None = None,
        mu_scales_stiffness: bool = True,
        abs_brake: bool = True,
    ) -> None:
        super().__init__(vehicle, actuator, mu, dt, brake)
        self.abs_brake = bool(abs_brake)
        require_vehiclemodels()
        self.params = commonroad_parameters(vehicle, parameter_set, self.mu, mu_scales_stiffness)
        self.parameter_set = (parameter_set if parameter_set is not None
                              else COMMONROAD_PRESETS.get(vehicle.name, DEFAULT_PARAMETER_SET))
        n_delay = DelayLine(self.actuator.delay_s, self.dt).n  # validates the step multiple
        self._buf = np.zeros(n_delay)
        self._bi = 0
        p = self.params
        fz_bound = p.m * (G * max(p.a, p.b) + p.longitudinal.a_max * p.h_s) / (p.a + p.b)
        lam_w = p.R_w ** 2 * abs(p.tire.p_kx1) * fz_bound / p.I_y_w  # times 1/v
        # the ABS band sits below the tyres' peak slip, which moves with mu unless the slope does
        band = np.array(ABS_SLIP) * (1.0 if mu_scales_stiffness else self.mu)
        lam_a = p.m * p.R_w ** 2 / ((band[1] - band[0]) * p.I_y_w)  # times a_b / v
        brake_gain = 1.0 + self._n_wheels * p.I_y_w / (p.m * p.R_w ** 2)
        self._q = np.array([
            *_actuator_zoh(self.actuator, self.dt), vehicle.max_steer, vehicle.max_steer_rate,
            K_SERVO, K_V, self.brake.delay_s, self.brake.jerk_mps3, V_STOP, lam_w, lam_a,
            band[0], band[1] if abs_brake else 0.0, brake_gain,
        ])
        self._act = np.zeros(2)
        self._aux = np.zeros(1)  # v_ref
        self._kd = np.zeros(1)
        self._kdd = np.zeros(1)

    def _knots(self, n: int) -> None:
        if self._kd.shape[0] != n + 1:
            self._kd = np.zeros(n + 1)
            self._kdd = np.zeros(n + 1)

    _POSE = (0, 1, 4)  # vehiclemodels' states: x, y, steering, speed, yaw, ...

    def _initial_state(self, x: float, y: float, psi: float, v: float) -> list:
        raise NotImplementedError

    def reset(self, x: float = 0.0, y: float = 0.0, psi: float = 0.0, v: float = 25.0) -> None:
        v = self._check_reset(v)
        self._s = np.array(self._initial_state(float(x), float(y), float(psi), v), dtype=float)
        self._act[:] = 0.0
        self._aux[0] = v
        self._buf[:] = 0.0
        self._bi = 0
        self.t = 0.0
        self._t_brake = -1.0
        self.out[:] = 0.0
        self.out[X], self.out[Y], self.out[PSI], self.out[VX] = x, y, psi, v

    def _steer(self, delta_cmd: float, n: int) -> float:
        """Clip the command, run the actuator for n steps into the knots; returns limited."""
        dmax = self.vehicle.max_steer
        cmd = float(delta_cmd)
        lim = 0.0
        if cmd > dmax:
            cmd, lim = dmax, 1.0
        elif cmd < -dmax:
            cmd, lim = -dmax, 1.0
        self._knots(n)
        self._bi, d_des, lim_a = _actuator_knots(self._act, self._buf, self._bi, cmd, n,
                                                 self._q, self._kd, self._kdd)
        self.out[DELTA_DES] = d_des
        return max(lim, lim_a)

    def _prepare(self, delta_cmd: float, duration: float, decel_cmd: float):
        n = int(round(duration / self.dt))
        if n < 1 or not (decel_cmd >= 0.0) or delta_cmd != delta_cmd:
            self._check_step(delta_cmd, duration, decel_cmd)
        t_req = self._brake_request_time(decel_cmd)
        braking = decel_cmd > 0.0
        a_lim = min(float(decel_cmd), self.mu * G)
        lim = self._steer(delta_cmd, n)
        return n, t_req, braking, a_lim, lim


class CommonRoadSTDPlant(_CommonRoadPlant):
    """CommonRoad's single-track drift model (vehicle_dynamics_std), fixed-step RK4."""

    name = "commonroad-std"

    def __init__(
        self,
        vehicle: VehicleParams,
        actuator: ActuatorParams | None = None,
        mu: float = 1.0,
        dt: float = 1e-3,
        brake: BrakeParams | None = None,
        *,
        parameter_set: int | None = None,
        mu_scales_stiffness: bool = True,
        abs_brake: bool = True,
        backend: str = "numba",
    ) -> None:
        super().__init__(vehicle, actuator, mu, dt, brake, parameter_set=parameter_set,
                         mu_scales_stiffness=mu_scales_stiffness, abs_brake=abs_brake)
        if backend not in ("python", "numba"):
            raise ParameterError(f"backend must be 'python' or 'numba', got {backend!r}")
        self.backend = backend
        self._p = _std_vector(self.params)
        self._integrate = (_std_integrate if backend == "numba"
                           else _reference_std_integrator(self.params))
        self.reset()

    def _initial_state(self, x, y, psi, v):
        from vehiclemodels.init_std import init_std

        return init_std([x, y, 0.0, v, psi, 0.0, 0.0], self.params)

    def advance(self, delta_cmd: float, duration: float, decel_cmd: float = 0.0) -> None:
        n, t_req, braking, a_lim, lim = self._prepare(delta_cmd, duration, decel_cmd)
        lim_m = self._integrate(self._s, self._kd, self._kdd, n, self.dt, self.t, t_req, a_lim,
                                braking, self._aux, self._q, self._p, self.out)
        self.out[LIMITED] = max(lim, lim_m)
        self.t += n * self.dt


# MB state indices
_MB_VX, _MB_PSI, _MB_R, _MB_VY = 3, 4, 5, 10
_MB_WHEELS = (23, 24, 25, 26)
_MB_ATOL = np.array([
    1e-4, 1e-4, 1e-6, 1e-4, 1e-6, 1e-5,  # x, y, delta, v_x, psi, r
    1e-6, 1e-5, 1e-6, 1e-5, 1e-4, 1e-6, 1e-5,  # roll, roll rate, pitch, pitch rate, v_y, z, v_z
    1e-6, 1e-5, 1e-4, 1e-6, 1e-5,  # front unsprung: roll, rate, v_y, z, v_z
    1e-6, 1e-5, 1e-4, 1e-6, 1e-5,  # rear unsprung
    1e-3, 1e-3, 1e-3, 1e-3,  # wheel speeds
    1e-7, 1e-7,  # compliant-joint deflections
])


class CommonRoadMBPlant(_CommonRoadPlant):
    """CommonRoad's multi-body model (vehicle_dynamics_mb), solve_ivp RK23 per interval."""

    name = "commonroad-mb"
    _n_wheels = 4

    def __init__(
        self,
        vehicle: VehicleParams,
        actuator: ActuatorParams | None = None,
        mu: float = 1.0,
        dt: float = 1e-3,
        brake: BrakeParams | None = None,
        *,
        parameter_set: int | None = None,
        mu_scales_stiffness: bool = True,
        abs_brake: bool = True,
        rtol: float = 1e-3,
    ) -> None:
        super().__init__(vehicle, actuator, mu, dt, brake, parameter_set=parameter_set,
                         mu_scales_stiffness=mu_scales_stiffness, abs_brake=abs_brake)
        from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb

        self._rhs_mb = vehicle_dynamics_mb
        self.rtol = check_range("MB rtol", rtol, 0.0, 0.1, lo_open=True)
        p = self.params
        self._mass = (p.m_s, p.m_uf, p.m_ur, p.m)
        self._stopped = False
        self._inf = np.full(29, np.inf)
        self.reset()

    def _initial_state(self, x, y, psi, v):
        from vehiclemodels.init_mb import init_mb

        self._stopped = v <= V_STOP
        return init_mb([x, y, 0.0, v, psi, 0.0, 0.0], self.params)

    def _inputs(self, t, x, n, t_req, a_lim, braking):
        """(steering-rate input, acceleration input, servo clipped) at interval time t."""
        q, dt = self._q, self.dt
        k = min(int(t / dt), n - 1)
        w = t / dt - k
        kd, kdd = self._kd, self._kdd
        ref = kd[k] + (kd[k + 1] - kd[k]) * w
        u0 = kdd[k] + (kdd[k + 1] - kdd[k]) * w + K_SERVO * (ref - x[2])
        rmax = q[_RMAX]
        lim = u0 > rmax or u0 < -rmax
        u0 = min(max(u0, -rmax), rmax)
        if braking:
            u1 = -self.brake.deceleration(self.t + t - t_req, a_lim) * q[_BG]
            if q[_ABS_HI] > 0.0 and u1 < 0.0:
                u1 *= _abs_factor.py_func(self._mb_max_slip(x), q[_ABS_LO], q[_ABS_HI])
        else:
            u1 = K_V * (self._aux[0] - x[_MB_VX])
        return u0, u1, lim

    def _mb_min_fz(self, x) -> float:
        """The smallest tyre load [N] (negative once a wheel lifts off), NaN-safe."""
        p = self.params
        fz = [(x[16] + p.R_w * (math.cos(x[13]) - 1.0) - 0.5 * p.T_f * math.sin(x[13])) * p.K_zt,
              (x[16] + p.R_w * (math.cos(x[13]) - 1.0) + 0.5 * p.T_f * math.sin(x[13])) * p.K_zt,
              (x[21] + p.R_w * (math.cos(x[18]) - 1.0) - 0.5 * p.T_r * math.sin(x[18])) * p.K_zt,
              (x[21] + p.R_w * (math.cos(x[18]) - 1.0) + 0.5 * p.T_r * math.sin(x[18])) * p.K_zt]
        m = min(fz)
        return m if m == m else -1.0

    def _mb_max_slip(self, x) -> float:
        """The largest longitudinal slip of the four wheels (as the MB model computes it)."""
        if abs(x[3]) < 0.1:
            return 0.0
        p = self.params
        cd, sd = math.cos(x[2]), math.sin(x[2])
        lat = (x[10] + p.a * x[5]) * sd
        u_w = ((x[3] + 0.5 * p.T_f * x[5]) * cd + lat, (x[3] - 0.5 * p.T_f * x[5]) * cd + lat,
               x[3] + 0.5 * p.T_r * x[5], x[3] - 0.5 * p.T_r * x[5])
        s_max = 0.0
        for u, i in zip(u_w, _MB_WHEELS, strict=True):
            if u > 0.0:
                s_max = max(s_max, 1.0 - p.R_w * max(x[i], 0.0) / u)
            else:
                s_max = max(s_max, 1.0)
        return s_max

    def _f(self, t, y, n, t_req, a_lim, braking):
        x = y.tolist()  # a copy: the model clamps wheel speeds of its argument in place
        for i in _MB_WHEELS:
            if x[i] < 0.0:
                x[i] = 0.0
        u0, u1, _ = self._inputs(t, x, n, t_req, a_lim, braking)
        try:
            f = self._rhs_mb(x, [u0, u1], self.params)
        except (ZeroDivisionError, ValueError):  # zero wheel speed, math domain: reject the step
            return self._inf
        for i in _MB_WHEELS:
            if y[i] <= 0.0 and f[i] < 0.0:
                f[i] = 0.0
        return f

    def advance(self, delta_cmd: float, duration: float, decel_cmd: float = 0.0) -> None:
        from scipy.integrate import solve_ivp

        n, t_req, braking, a_lim, lim = self._prepare(delta_cmd, duration, decel_cmd)
        T = n * self.dt
        s = self._s
        if s[_MB_VX] <= V_STOP and (braking or self._aux[0] <= V_STOP):
            self._stopped = True
        if self._stopped:
            s[2] = float(np.clip(self._kd[n], -self.vehicle.max_steer, self.vehicle.max_steer))
            self._fill(s, None, 0.0, lim)
            self.t += T
            return
        x0, y0 = s[0], s[1]
        z = s.copy()
        z[0] = z[1] = 0.0  # positions relative to the interval start: absolute tolerances apply
        args = (n, t_req, a_lim, braking)
        events = None
        if braking:
            def stop(t, y, *a):
                return y[_MB_VX] - V_STOP
            stop.terminal = True
            stop.direction = -1.0
            events = stop
        t_eval = np.arange(n + 1) * self.dt
        t_eval[-1] = T
        sol = solve_ivp(self._f, (0.0, T), z, method="RK23", rtol=self.rtol, atol=_MB_ATOL,
                        args=args, events=events, t_eval=t_eval)
        if not sol.success:
            raise PlantError(f"CommonRoad MB integration failed at t = {self.t:.3f} s: "
                                 f"{sol.message}")
        if self._mb_min_fz(sol.y[:, -1]) < 0.0:
            raise PlantError(
                f"CommonRoad MB model left its range at t = {self.t:.3f} s: a wheel lifted off, "
                "which it does not model (lower mu or the lateral acceleration)"
            )
        s[:] = sol.y_events[0][0] if sol.status == 1 else sol.y[:, -1]
        s[0] += x0
        s[1] += y0
        for i in _MB_WHEELS:
            s[i] = max(s[i], 0.0)
        peak = 0.0
        for j in range(sol.t.shape[0]):  # applied steering rate at the plant steps
            u0, _, _ = self._inputs(sol.t[j], sol.y[:, j], *args)
            peak = max(peak, abs(u0))
        if braking and sol.status == 1:  # stopped inside the interval
            self._stopped = True
            s[_MB_VX] = 0.0
            s[_MB_R] = 0.0
            s[_MB_VY] = 0.0
            self._aux[0] = 0.0
            s[2] = float(np.clip(self._kd[n], -self.vehicle.max_steer, self.vehicle.max_steer))
            self._fill(s, None, peak, lim)
            self.t += T
            return
        if braking:
            self._aux[0] = s[_MB_VX]
        zc = s.copy()
        zc[0] = zc[1] = 0.0
        f = self._f(T, zc, *args)
        u0, _, lim_s = self._inputs(T, s, *args)
        lim_m = 1.0 if (lim_s or f[2] != u0) else 0.0
        self._fill(s, f, max(peak, abs(f[2])), max(lim, lim_m))
        self.t += T

    def _fill(self, s, f, rate, lim) -> None:
        o = self.out
        o[X], o[Y], o[PSI] = s[0], s[1], s[_MB_PSI]
        o[VX], o[VY], o[R_OUT] = s[_MB_VX], s[_MB_VY], s[_MB_R]
        o[DELTA] = s[2]
        if f is None:
            o[DELTA_RATE] = o[AX] = o[AY] = 0.0
        else:
            m_s, m_uf, m_ur, m = self._mass
            r, vx = s[_MB_R], s[_MB_VX]
            o[DELTA_RATE] = f[2]
            o[AX] = f[3] - r * s[_MB_VY]
            o[AY] = (m_s * (f[10] + r * vx) + m_uf * (f[15] + r * vx)
                     + m_ur * (f[20] + r * vx)) / m
        o[LIMITED] = lim
        o[DELTA_RATE_PEAK] = rate


assert N_OUT == 13
