"""The curvature preview controller at run time (paper Fig. 3, eq. 8-11).

delta = R_r(z) (r_ref - r) + R_e(z) (0 - e_cg), with the yaw-rate reference read v T_r
ahead on the path: r_ref = v rho(s + v T_r) (F_rho = e^{s T_r}, eq. 8). R_r is the designed
PI with a leaky integrator (the remedy for the integrator pair at s = 0: only R_e owns a pure
integrator, so a yaw-rate sensor bias leaves e_cg at 0 with every state bounded), R_e is
eq. (10) with the speed-scheduled gain of eq. (11) applied at its input (bumpless when v
changes). Both are discretised with Tustin at the control rate. Anti-windup: when the command
hits the steering angle or rate limit the filter states are held (conditional integration).
This module never imports python-control or matplotlib.
"""

from __future__ import annotations

import math

from swerve.control.base import Controller, Measurement
from swerve.control.discrete import DiscreteSS
from swerve.road.kernels import curvature_uniform

V_SCHED_MIN = 5.0
"""Lowest speed [m/s] used in the eq. (11) gain schedule (the gain is held below it)."""


class CurvaturePreviewController(Controller):
    """The CPC: preview yaw-rate loop plus the slow lateral-error loop."""

    name = "cpc"

    def __init__(self, kp: float, ki: float, leak: float, T_r: float, K_e_ref: float,
                 f_z: float, f_p: float, v_ref: float, max_steer: float, max_steer_rate: float,
                 dt: float = 0.01, lead_zero: float | None = None,
                 lead_pole: float | None = None) -> None:
        super().__init__(dt)
        # plain floats: numpy scalars would make every operation of the step ~10x slower
        kp, ki, leak, T_r = float(kp), float(ki), float(leak), float(T_r)
        self.kp, self.ki, self.leak = kp, ki, leak
        self.T_r = T_r
        self.K_e_ref, self.v_ref = float(K_e_ref), float(v_ref)
        self.max_steer, self.max_rate = float(max_steer), float(max_steer_rate)
        self.dt = float(dt)
        # R_r(s) = (kp (s + leak) + ki) / (s + leak), optionally times (s/z + 1)/(s/p + 1)
        num_r = [kp, kp * leak + ki]
        den_r = [1.0, leak]
        if lead_zero is not None and lead_pole is not None:
            num_r = _polymul(num_r, [1.0 / lead_zero, 1.0])
            den_r = _polymul(den_r, [1.0 / lead_pole, 1.0])
        self._Rr = DiscreteSS(num_r, den_r, dt)
        wz, wp = 2.0 * math.pi * f_z, 2.0 * math.pi * f_p
        # R_e(s)/K_e = (s + wz)^2 / (s (s + wp)^2)  (eq. 10)
        self._Re = DiscreteSS([1.0, 2.0 * wz, wz * wz], [1.0, 2.0 * wp, wp * wp, 0.0], dt)
        self._prev = 0.0
        self.delta_r = 0.0
        self.delta_e = 0.0

    @classmethod
    def from_design(cls, design, dt: float = 0.01) -> CurvaturePreviewController:
        """Build the runtime from a :class:`swerve.control.design.CPCDesign`."""
        return cls(design.kp, design.ki, design.leak, design.T_r, design.K_e_ref, design.f_z,
                   design.f_p, design.v_ref, design.vehicle.max_steer,
                   design.vehicle.max_steer_rate, dt, design.lead_zero, design.lead_pole)

    def K_e(self, v: float) -> float:
        """Eq. (11): K_e(v) = K_e,ref v_ref / v."""
        return self.K_e_ref * self.v_ref / max(v, V_SCHED_MIN)

    def reset(self, path, v: float) -> None:
        self.set_path(path)
        self._Rr.reset()
        self._Re.reset()
        self._prev = 0.0
        self.r_ref = 0.0
        self.kappa_ref = 0.0
        self.delta_r = 0.0
        self.delta_e = 0.0

    def step(self, m: Measurement) -> float:
        v = m.v
        kappa = curvature_uniform(self._ps, self._pk, m.s + v * self.T_r)
        r_ref = v * kappa
        self.kappa_ref = kappa
        self.r_ref = r_ref
        return self._close(r_ref - m.r, -self.K_e(v) * m.e_cg)

    def _close(self, u_r: float, u_e: float, d_ff: float = 0.0) -> float:
        """R_r(u_r) + R_e(u_e) + d_ff through the angle and rate limits; the filters integrate
        only while the command is not limited (conditional integration anti-windup)."""
        d_r = self._Rr.output(u_r)
        d_e = self._Re.output(u_e)
        d = d_r + d_e + d_ff
        lo = self._prev - self.max_rate * self.dt
        hi = self._prev + self.max_rate * self.dt
        if lo < -self.max_steer:
            lo = -self.max_steer
        if hi > self.max_steer:
            hi = self.max_steer
        if d > hi:
            d = hi
        elif d < lo:
            d = lo
        else:
            self._Rr.update(u_r)
            self._Re.update(u_e)
        self._prev = d
        self.delta_r = d_r
        self.delta_e = d_e
        return d


    def prime(self, delta: float) -> None:
        """Steady cornering: R_e's integrator holds ``delta`` (R_r's leaky integral decays to 0
        at zero yaw-rate error, so in steady state the steering is the lateral loop's)."""
        self._Re.set_steady(delta)
        self._prev = delta

    def set_path(self, path) -> None:
        """Track a new reference path, keeping the filter states (re-planning)."""
        self.path = path
        self._ps, self._pk = path.s, path.kappa


def _polymul(a: list[float], b: list[float]) -> list[float]:
    out = [0.0] * (len(a) + len(b) - 1)
    for i, ai in enumerate(a):
        for j, bj in enumerate(b):
            out[i + j] += ai * bj
    return out
