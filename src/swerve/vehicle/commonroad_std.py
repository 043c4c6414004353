"""CommonRoad's single-track drift model (STD) as a swerve plant: a numba port, fixed-step RK4.

:func:`_std_rhs_nb` is a line-by-line port of vehiclemodels' ``vehicle_dynamics_std`` (zero
camber); :func:`_std_integrate` runs it with RK4 at the plant step, split into sub-steps at low
speed where the wheel-spin modes get stiff. Backend ``"python"`` runs the same integrator
around vehiclemodels' own right-hand side. See :mod:`swerve.vehicle.commonroad_plants`.
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba import njit

from swerve.errors import ParameterError
from swerve.units import G
from swerve.vehicle.actuator import ActuatorParams, BrakeParams
from swerve.vehicle.commonroad_base import (
    _ABS_HI,
    _ABS_LO,
    _BG,
    _JB,
    _KS,
    _KV,
    _LAMA,
    _LAMW,
    _RMAX,
    _TB,
    _VSTOP,
    _abs_factor,
    _CommonRoadPlant,
)
from swerve.vehicle.kernels import brake_ramp
from swerve.vehicle.params import VehicleParams
from swerve.vehicle.plant import LIMITED

_RK4_STAB = 1.5  # |lambda h| kept below this (RK4's real-axis limit is 2.78)
_MAX_SUB = 400

# STD parameter vector p (only what vehicle_dynamics_std reads, zero camber)
(_A, _B, _M, _IZ, _HS, _RW, _IYW, _TSB, _TSE, _SMIN, _SMAX, _SVMIN, _SVMAX, _LVMIN, _LVMAX,
 _LVSW, _LAMAX, _PCX1, _PDX1, _PEX1, _PKX1, _PHX1, _PVX1, _RBX1, _RBX2, _RCX1, _REX1, _RHX1,
 _PCY1, _PDY1, _PEY1, _PKY1, _RBY1, _RBY2, _RBY3, _RCY1, _REY1, _RHY1, _RVY1, _RVY4, _RVY5,
 _RVY6) = range(42)
_N_STD_P = 42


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
    g = G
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
            a_b = brake_ramp(t_abs - t_req, q[_TB], q[_JB], a_lim)
            if q[_ABS_HI] > 0.0 and a_b > 0.0:
                a_b *= _abs_factor(_std_max_slip(x, p), q[_ABS_LO], q[_ABS_HI])
            u1 = -a_b * q[_BG]
        else:
            u1 = q[_KV] * (vref - x[3])
        _std_rhs_nb(x, u0, u1, p, f)
    if f[2] != u0:
        lim = 1.0
    return lim


@njit(cache=True, inline="always")
def _std_out(s, f, out):
    """Pose, body-frame velocities, steering and accelerations of STD state s, derivative f."""
    v, beta, r = s[3], s[6], s[5]
    cb, sb = math.cos(beta), math.sin(beta)
    out[0] = s[0]
    out[1] = s[1]
    out[2] = s[4]
    out[3] = v * cb
    out[4] = v * sb
    out[5] = r
    out[6] = s[2]
    out[7] = f[2]
    out[8] = f[3] * cb - v * sb * (f[6] + r)
    out[9] = f[3] * sb + v * cb * (f[6] + r)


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
    _std_out(s, k1, out)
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

    stage = _rebind(_std_stage, _std_rhs_nb=rhs, brake_ramp=brake_ramp.py_func,
                    _steering_constraints=_steering_constraints.py_func)
    return _rebind(_std_integrate, _std_stage=stage, _std_out=_std_out.py_func)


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
