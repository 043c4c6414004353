"""CommonRoad's multi-body model (MB) as a swerve plant: ``solve_ivp`` (RK23) per interval.

Its right-hand side switches (kinematic below 0.1 m/s, wheel-spin clamps), so it is integrated
adaptively over each control interval, the positions relative to the interval start so that
atol governs them. See :mod:`swerve.vehicle.commonroad_plants`.
"""

from __future__ import annotations

import math

import numpy as np

from swerve.errors import PlantError, check_range
from swerve.vehicle.actuator import ActuatorParams, BrakeParams
from swerve.vehicle.commonroad_base import (
    _ABS_HI,
    _ABS_LO,
    _BG,
    _RMAX,
    K_SERVO,
    K_V,
    V_STOP,
    _abs_factor,
    _CommonRoadPlant,
)
from swerve.vehicle.params import VehicleParams
from swerve.vehicle.plant import (
    AX,
    AY,
    DELTA,
    DELTA_RATE,
    DELTA_RATE_PEAK,
    LIMITED,
    N_OUT,
    PSI,
    VX,
    VY,
    X,
    Y,
)
from swerve.vehicle.plant import R as R_OUT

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

EVAL_BUDGET = 20_000
"""Most model evaluations one control interval's integration may take (a normal interval takes
about 8, the most seen on the built-ins about 500): beyond it the model is stiff there for RK23,
and the run ends as a ``plant_error`` instead of creeping on at a fraction of a millisecond a
step (a campaign's point would hold its worker for minutes)."""


class _OverBudget(Exception):
    """Raised from the right-hand side once an interval has used :data:`EVAL_BUDGET`."""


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
        self._nfev = 0  # model evaluations of the interval being integrated (EVAL_BUDGET)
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
        self._nfev += 1
        if self._nfev > EVAL_BUDGET:
            raise _OverBudget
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
        self._nfev = 0
        try:
            sol = solve_ivp(self._f, (0.0, T), z, method="RK23", rtol=self.rtol, atol=_MB_ATOL,
                            args=args, events=events, t_eval=t_eval)
        except _OverBudget:
            raise PlantError(
                f"CommonRoad MB integration needed more than {EVAL_BUDGET} model evaluations "
                f"over the {1e3 * T:.0f} ms from t = {self.t:.3f} s: the model is stiff there "
                "(RK23's steps fell below a fraction of a millisecond)") from None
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
