"""``cpc-ff``: the paper's CPC around a model-inversion feedforward.

delta = delta_ff(s) + R_r(z) (r_model(s) - r) + R_e(z) (0 - e_cg)

delta_ff is the command that makes the single-track model with the plant's nonlinear tyres and
the steering actuator drive the reference path exactly (:mod:`swerve.control.inverse`), and
r_model the yaw rate the model has doing so; R_r, R_e, eq. (11) and the anti-windup are the
paper's CPC unchanged (a 2-DOF structure: the feedback only corrects what the model misses, so
the yaw loop needs no preview). The table covers WINDOW_S ahead from the measured state (v_y,
r) and is rebuilt when the path changes (a re-plan), when the car is near its end, and when the
speed has moved by more than V_TOL from the one it was built at (braking).
Why: the CPC builds its steering through the yaw loop's lag, so at the paper's limit manoeuvre
it leaves 0.15 m of error (0.10 m of it the linear loop, the rest the tyres near their peak);
the inverse knows both, and the loops close only around the model's error.
"""

from __future__ import annotations

import numpy as np

from swerve.control.cpc import CurvaturePreviewController
from swerve.control.inverse import inverse_table, model_params

WINDOW_S = 4.0
"""Time [s] of driving one feedforward table covers."""
REBUILD_S = 1.0
"""The table is rebuilt when less than this [s] of it is left ahead."""
V_TOL = 0.02
"""Relative speed change that rebuilds the table."""


class CurvaturePreviewFF(CurvaturePreviewController):
    """The CPC plus the model-inversion feedforward, yaw loop around the model's yaw rate."""

    name = "cpc-ff"

    def __init__(self, *args, params: np.ndarray, delay_s: float, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._p = np.ascontiguousarray(params, dtype=float)
        self.delay_s = float(delay_s)
        self._n = int(round(WINDOW_S / self.dt))
        self._cmd = np.zeros(self._n)
        self._rm = np.zeros(self._n)
        self._s0 = 0.0
        self._v_tab = -1.0  # < 0: no table
        self.delta_ff = 0.0

    @classmethod
    def from_design(cls, design, dt: float = 0.01) -> CurvaturePreviewFF:
        """Build from a :class:`swerve.control.design.CPCDesign` (its vehicle, actuator, mu)."""
        veh = design.vehicle
        return cls(design.kp, design.ki, design.leak, design.T_r, design.K_e_ref, design.f_z,
                   design.f_p, design.v_ref, veh.max_steer, veh.max_steer_rate, dt,
                   design.lead_zero, design.lead_pole,
                   params=model_params(veh, design.actuator, design.mu),
                   delay_s=design.actuator.delay_s)

    def reset(self, path, v: float) -> None:
        super().reset(path, v)
        self._v_tab = -1.0
        self.delta_ff = 0.0

    def prime(self, delta: float) -> None:
        """Steady cornering: the feedforward holds the steering, the loops start at rest."""
        self._prev = delta

    def set_path(self, path) -> None:
        super().set_path(path)
        self._v_tab = -1.0  # a new path: rebuild at the next step

    def _table(self, m, v: float) -> None:
        vy0 = m.v_y if v > 0.5 else 0.0
        inverse_table(self._ps, self._pk, m.s, v, self.dt, self._n, vy0, m.r, self._p,
                      self.delay_s, self._cmd, self._rm)
        self._s0, self._v_tab = m.s, v

    def step(self, m) -> float:
        v = m.v if m.v > 0.0 else 0.0
        vt = self._v_tab
        step_s = vt * self.dt
        q = (m.s - self._s0) / step_s if vt > 0.0 else 0.0
        if (vt < 0.0 or abs(v - vt) > V_TOL * max(vt, 1.0) or q < 0.0
                or q > self._n - 1 - REBUILD_S / self.dt):
            self._table(m, v)
            q = 0.0
        i = int(q)
        if i > self._n - 2:
            i = self._n - 2
        f = q - i
        d_ff = self._cmd[i] + f * (self._cmd[i + 1] - self._cmd[i])
        r_m = self._rm[i] + f * (self._rm[i + 1] - self._rm[i])
        self.kappa_ref = r_m / v if v > 1.0 else 0.0
        self.r_ref = r_m
        self.delta_ff = d_ff
        return self._close(r_m - m.r, -self.K_e(v) * m.e_cg, d_ff)


__all__ = ["REBUILD_S", "V_TOL", "WINDOW_S", "CurvaturePreviewFF"]
