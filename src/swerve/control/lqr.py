"""``lqr-preview`` at run time: the LQ preview law, speed-scheduled.

u = -K(v) x + sum_i h_i(v) kappa(s + i v dt) (:mod:`swerve.control.baselines.lqr`, the gains of
:class:`swerve.control.design.lqr.LQRDesign` interpolated at the measured speed, re-read when
the speed has moved by more than V_TOL), through the angle and rate limits.
"""

from __future__ import annotations

from swerve.control.baselines.lqr import LQRPreviewController

V_TOL = 0.05
"""Speed change [m/s] that re-reads the gain schedule."""


class ScheduledLQRPreview(LQRPreviewController):
    """The LQ preview tracker with its gains scheduled over the measured speed."""

    name = "lqr-preview"

    def __init__(self, design) -> None:
        K, h = design.gains(design.v)  # its model (with the dead-time allowance), the gains
        super().__init__(design.controller_model(), K, h, design.vehicle.max_steer,
                         design.vehicle.max_steer_rate)
        self.design = design
        self._v_gains = design.v

    @classmethod
    def from_design(cls, design) -> ScheduledLQRPreview:
        """From a :class:`swerve.control.design.lqr.LQRDesign`."""
        return cls(design)

    def prime(self, delta: float) -> None:
        """Steady cornering: the commands still inside the dead time are ``delta`` too (the law
        is static in the measured state and its own past commands)."""
        self._prev = delta
        for j in range(6, len(self._x)):
            self._x[j] = delta

    def step(self, m) -> float:
        v = m.v
        if abs(v - self._v_gains) > V_TOL:
            K, h = self.design.gains(v)
            self.K = [float(k) for k in K]
            self.h = h.copy()
            self._v_gains = v
        return super().step(m)


__all__ = ["V_TOL", "ScheduledLQRPreview"]
