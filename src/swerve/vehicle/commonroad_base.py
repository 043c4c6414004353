"""What the CommonRoad plants share: parameters, the steering servo, the brake with its ABS.

:class:`_CommonRoadPlant` wraps a ``vehiclemodels`` model behind the
:class:`~swerve.vehicle.plant.Plant` interface: the vehiclemodels parameter set fitted to the
vehicle (:func:`commonroad_parameters`), the swerve steering actuator at the plant step
(:func:`swerve.vehicle.kernels.steer_knots`) whose knots the servo follows, the speed
controller, the brake actuator (:func:`swerve.vehicle.actuator.brake_ramp` to
:func:`~swerve.vehicle.actuator.brake_target`) and the select-low ABS (:func:`_abs_factor`).
:mod:`swerve.vehicle.commonroad_plants` describes the whole; the models are in
:mod:`swerve.vehicle.commonroad_std` and :mod:`swerve.vehicle.commonroad_mb`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from swerve.units import G
from swerve.vehicle.actuator import ActuatorParams, BrakeParams, brake_target, clip_command
from swerve.vehicle.commonroad_presets import load_parameter_set, require_vehiclemodels
from swerve.vehicle.delay import delay_steps
from swerve.vehicle.kernels import steer_knots
from swerve.vehicle.params import COMMONROAD_PRESETS, VehicleParams
from swerve.vehicle.plant import DELTA_DES, PSI, VX, Plant, X, Y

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

# actuator / loop parameter vector q
(_DMAX, _RMAX, _KS, _KV, _TB, _JB, _VSTOP, _LAMW, _LAMA, _ABS_LO, _ABS_HI, _BG) = range(12)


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


@njit(cache=True, inline="always")
def _abs_factor(slip, lo, hi):
    """Select-low ABS: the share of the brake request passed at the largest wheel slip."""
    if slip <= lo:
        return 1.0
    if slip >= hi:
        return 0.0
    return (hi - slip) / (hi - lo)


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
        self._buf = np.zeros(delay_steps(self.actuator.delay_s, self.dt))
        self._bi = 0
        p = self.params
        fz_bound = p.m * (G * max(p.a, p.b) + p.longitudinal.a_max * p.h_s) / (p.a + p.b)
        lam_w = p.R_w ** 2 * abs(p.tire.p_kx1) * fz_bound / p.I_y_w  # times 1/v
        # the ABS band sits below the tyres' peak slip, which moves with mu unless the slope does
        band = np.array(ABS_SLIP) * (1.0 if mu_scales_stiffness else self.mu)
        lam_a = p.m * p.R_w ** 2 / ((band[1] - band[0]) * p.I_y_w)  # times a_b / v
        brake_gain = 1.0 + self._n_wheels * p.I_y_w / (p.m * p.R_w ** 2)
        self._zoh = self.actuator.zoh(self.dt)
        self._q = np.array([
            vehicle.max_steer, vehicle.max_steer_rate,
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
        q = self._q
        cmd, lim = clip_command(float(delta_cmd), self.vehicle.max_steer)
        self._knots(n)
        self._bi, d_des, lim_a = steer_knots(self._act, self._buf, self._bi, cmd, n, self._zoh,
                                             q[_DMAX], q[_RMAX], self._kd, self._kdd)
        self.out[DELTA_DES] = d_des
        return max(lim, lim_a)

    def _prepare(self, delta_cmd: float, duration: float, decel_cmd: float):
        n = int(round(duration / self.dt))
        if n < 1 or not (decel_cmd >= 0.0) or delta_cmd != delta_cmd:
            self._check_step(delta_cmd, duration, decel_cmd)
        t_req = self._brake_request_time(decel_cmd)
        braking = decel_cmd > 0.0
        a_lim = brake_target(float(decel_cmd), self.mu)
        lim = self._steer(delta_cmd, n)
        return n, t_req, braking, a_lim, lim
