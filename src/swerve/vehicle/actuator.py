"""Steering actuator (eq. 5), its exact delay, and the brake actuator: written once here.

G_steer(s) = w^2 / (s^2 + 2 xi w s + w^2) e^{-T_act s}. The delay is kept exact wherever it
can be: ``frequency_response`` multiplies by e^{-j w T_act}; time simulation uses a ring buffer
at the plant step (:mod:`swerve.vehicle.delay`). A rational (Pade) delay is only built where
poles are needed (:meth:`ActuatorParams.ss_pade`), with order 5 by default: at 0.06 s its phase
error stays below 0.1 deg up to 10 Hz, past every crossover swerve designs.

Every model of the actuator uses the pieces below, each written once:

- :func:`steer_accel`, the second-order part's right-hand side; its state-space matrices
  (:meth:`ActuatorParams.matrices`) are read off it, and its exact zero-order-hold
  discretisation (:meth:`ActuatorParams.zoh`, stepped by :func:`zoh_step`) is built from them;
- :func:`clip_command` (the command to the angle limit) and :func:`limit_state` (rate limit,
  then the angle stop);
- :func:`brake_target` (min(request, mu g)) and :func:`brake_ramp` (dead time, then the jerk-
  limited ramp to it), which :class:`BrakeParams` uses too; :func:`brake_state` (distance and
  speed after a braking request: that ramp integrated in closed form) and
  :func:`brake_time_to`, which :meth:`BrakeParams.stopping_distance`, the planner's braking
  kernels (:mod:`swerve.planning.kernels.braking`) and the plants' brake calibration
  (:mod:`swerve.sim.braking`) all use.

The functions are plain Python that numba compiles as they are: the numba plants inline them
through :mod:`swerve.vehicle.kernels`, so this module does not import numba.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from swerve.errors import ActuatorError, check_range
from swerve.units import G
from swerve.vehicle.delay import DelayLine

PADE_ORDER = 5
"""Order of the Pade approximation of e^{-T_act s} where a rational model is required."""


def steer_accel(d_des, d, dd, w, z):
    """delta_w'' of eq. (5)'s second-order part: w^2 (delta_des - delta_w) - 2 xi w delta_w'."""
    return w * w * (d_des - d) - 2.0 * z * w * dd


def zoh_step(phi_gam, d, dd, u):
    """(delta_w, delta_w') one step on, holding ``u``: ``phi_gam`` = [Phi | Gamma] of
    :meth:`ActuatorParams.zoh` (2 x 3)."""
    return (phi_gam[0, 0] * d + phi_gam[0, 1] * dd + phi_gam[0, 2] * u,
            phi_gam[1, 0] * d + phi_gam[1, 1] * dd + phi_gam[1, 2] * u)


def clip_command(cmd, dmax):
    """The steering command clipped to +-dmax, and 1.0 if it was clipped (else 0.0)."""
    if cmd > dmax:
        return dmax, 1.0
    if cmd < -dmax:
        return -dmax, 1.0
    return cmd, 0.0


def limit_state(d, dd, dmax, rmax):
    """The actuator's limits on its state: the rate to +-rmax, then the angle to +-dmax, where
    the rate may not push beyond the stop. Returns (d, dd, 1.0 if a limit acted else 0.0)."""
    lim = 0.0
    if dd > rmax:
        dd = rmax
        lim = 1.0
    elif dd < -rmax:
        dd = -rmax
        lim = 1.0
    if d > dmax:
        d = dmax
        if dd > 0.0:
            dd = 0.0
        lim = 1.0
    elif d < -dmax:
        d = -dmax
        if dd < 0.0:
            dd = 0.0
        lim = 1.0
    return d, dd, lim


def brake_target(request, mu):
    """The deceleration [m/s^2] the brake builds up to: min(request, mu g)."""
    a = mu * G
    if request < a:
        return request
    return a


def brake_ramp(t_since, delay, jerk, a_max):
    """Deceleration [m/s^2] ``t_since`` s after the request: none for the dead time ``delay``,
    then ``jerk`` [m/s^3] up to ``a_max``."""
    tau = t_since - delay
    if tau <= 0.0:
        return 0.0
    a = jerk * tau
    if a > a_max:
        return a_max
    return a


def brake_state(t, v, a, d, J):
    """(distance [m], speed [m/s]) of a car at v, t [s] after a full-braking request: dead time
    d, then :func:`brake_ramp`'s jerk J up to the deceleration a (the integral in closed form)."""
    if t <= d:
        return v * t, v
    tr = a / J
    tau = t - d
    x = v * d
    if 0.5 * J * tr * tr >= v:  # stops inside the ramp
        ts = math.sqrt(2.0 * v / J)
        tau = min(tau, ts)
        return x + v * tau - J * tau ** 3 / 6.0, max(v - 0.5 * J * tau * tau, 0.0)
    if tau <= tr:
        return x + v * tau - J * tau ** 3 / 6.0, v - 0.5 * J * tau * tau
    x += v * tr - J * tr ** 3 / 6.0
    v1 = v - 0.5 * J * tr * tr
    tau2 = min(tau - tr, v1 / a)
    return x + v1 * tau2 - 0.5 * a * tau2 * tau2, v1 - a * tau2


def brake_time_to(v, vt, a, d, J):
    """Time [s] from a full-braking request until the speed is down from v to vt (>= 0): dead
    time d, jerk J, then deceleration a (:func:`brake_state`'s model)."""
    if vt >= v:
        return 0.0
    tr = a / J
    if 0.5 * J * tr * tr >= v - vt:
        return d + math.sqrt(2.0 * (v - vt) / J)
    return d + tr + (v - 0.5 * J * tr * tr - vt) / a


@dataclass(frozen=True, slots=True)
class ActuatorParams:
    """Second-order-plus-delay steering actuator (eq. 5); defaults are the paper's values."""

    natural_freq_hz: float = 4.1
    damping: float = 0.203
    delay_s: float = 0.06

    def __post_init__(self) -> None:
        self.validate()

    def validate(self, err: type[Exception] = ActuatorError) -> ActuatorParams:
        """Raise ``err`` naming the field for a value out of its range; else ``self``."""
        check_range("actuator.natural_freq_hz", self.natural_freq_hz, 0.0, 100.0, lo_open=True,
                    unit="Hz", err=err)
        check_range("actuator.damping", self.damping, 0.0, 10.0, lo_open=True, err=err)
        check_range("actuator.delay_s", self.delay_s, 0.0, 1.0, unit="s", err=err)
        return self

    @property
    def omega(self) -> float:
        """w_steer = 2 pi f [rad/s]."""
        return 2.0 * math.pi * self.natural_freq_hz

    @property
    def lag_s(self) -> float:
        """Low-frequency lag [s], -G'(0)/G(0) of eq. (5): the dead time plus 2 xi / w."""
        return self.delay_s + 2.0 * self.damping / self.omega

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) of the second-order part: states (delta_w, delta_w'), input delta_des.

        Read off :func:`steer_accel` (it is linear; the products with 0 and 1 are exact, so
        A = [[0, 1], [-w^2, -2 xi w]], B = [0, w^2] to the last bit).
        """
        w, z = self.omega, self.damping
        A = np.array([[0.0, 1.0],
                      [steer_accel(0.0, 1.0, 0.0, w, z), steer_accel(0.0, 0.0, 1.0, w, z)]])
        B = np.array([[0.0], [steer_accel(1.0, 0.0, 0.0, w, z)]])
        return A, B

    def zoh(self, dt: float) -> np.ndarray:
        """[Phi | Gamma] (2 x 3): the exact zero-order-hold discretisation of
        :meth:`matrices` at step ``dt``, for :func:`zoh_step`."""
        from scipy.linalg import expm

        A, B = self.matrices()
        m = np.zeros((3, 3))
        m[:2, :2] = A
        m[:2, 2:] = B
        return np.ascontiguousarray(expm(m * dt)[:2, :])

    def tf_rational(self):
        """The delay-free part w^2/(s^2 + 2 xi w s + w^2) as a python-control TransferFunction."""
        import control as ct

        w = self.omega
        return ct.tf([w * w], [1.0, 2.0 * self.damping * w, w * w])

    def frequency_response(self, omega: np.ndarray) -> np.ndarray:
        """Exact complex response G_steer(j w), delay included as e^{-j w T_act} (eq. 5)."""
        s = 1j * np.asarray(omega, dtype=float)
        w = self.omega
        return w * w / (s * s + 2.0 * self.damping * w * s + w * w) * np.exp(-s * self.delay_s)

    def ss_pade(self, order: int = PADE_ORDER):
        """A rational state-space model with the delay as a Pade approximant of ``order``."""
        import control as ct

        g = self.tf_rational()
        if self.delay_s > 0.0:
            num, den = ct.pade(self.delay_s, order)
            g = g * ct.tf(num, den)
        return ct.ss(g)


@dataclass(frozen=True, slots=True)
class BrakeParams:
    """Brake actuator: dead time, then deceleration built up at a jerk limit to mu g.

    Defaults: 0.1 s from the brake request to the first pressure (brake-by-wire pre-fill), then
    30 m/s^3, so full braking at 0.9 g is reached 0.4 s after the request, typical of an
    emergency-braking system with a pre-filled hydraulic unit.
    """

    delay_s: float = 0.1
    jerk_mps3: float = 30.0

    def __post_init__(self) -> None:
        check_range("brake.delay_s", self.delay_s, 0.0, 2.0, unit="s")
        check_range("brake.jerk_mps3", self.jerk_mps3, 0.0, None, lo_open=True, unit="m/s^3")

    def deceleration(self, t_since_request: float, a_max: float) -> float:
        """Deceleration [m/s^2] a given time after the request, ramping to ``a_max``."""
        return brake_ramp(t_since_request, self.delay_s, self.jerk_mps3, a_max)

    @staticmethod
    def cornering_limit(v: float, kappa: float, mu: float, vehicle, reserve: float = 2.0,
                        g: float = G) -> float:
        """Largest deceleration [m/s^2] leaving each axle ``reserve`` x the lateral force the path
        (curvature ``kappa``) needs at speed ``v`` (friction ellipse, longitudinal load
        transfer): how an AEB with ESC brakes on a bend. mu g on a straight path.

        ``reserve`` = 2 keeps the axles in the near-linear part of the magic formula: at 90
        km/h on a 200 m bend (mu 0.9), 1.25 and 1.5 still let the unloaded rear axle saturate
        and the car spin under braking; 2 keeps the side slip within 0.5 deg to standstill.
        """
        a_y = reserve * v * v * abs(kappa)
        a_max = mu * g
        if a_y <= 1e-9:
            return a_max
        from swerve.vehicle.cornering import cornering_limit  # numba: loaded when needed

        return cornering_limit(float(a_y), float(a_max), float(mu), float(g),
                               float(vehicle.l_f), float(vehicle.l_r), float(vehicle.h_cg))

    def stopping_distance(self, v: float, a_max: float) -> float:
        """Distance [m] to stop from ``v`` with the delay and jerk ramp, then ``a_max``
        (:func:`brake_state` at :func:`brake_time_to` standstill)."""
        if v <= 0.0:
            return 0.0
        d, J = self.delay_s, self.jerk_mps3
        return float(brake_state(brake_time_to(v, 0.0, a_max, d, J), v, a_max, d, J)[0])


__all__ = [
    "PADE_ORDER",
    "ActuatorParams",
    "BrakeParams",
    "DelayLine",
    "brake_ramp",
    "brake_state",
    "brake_target",
    "brake_time_to",
    "clip_command",
    "limit_state",
    "steer_accel",
    "zoh_step",
]
