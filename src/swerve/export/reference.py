"""The generated C controller's schedule in Python: the reference it is proven equal to.

:class:`ScheduledCPC` is swerve's own :class:`~swerve.control.cpc.CurvaturePreviewController`
(the same preview read, filters, limits and anti-windup) whose coefficients are, at every step,
the table's bilinear interpolation at the measured speed and the friction estimate
(:func:`swerve.export.table.schedule`): what ``swerve_cpc_step`` does. At a table node it is
the node's controller; between nodes it defines what the C must compute.
"""

from __future__ import annotations

from swerve.control.base import Measurement
from swerve.control.cpc import CurvaturePreviewController
from swerve.export.table import CPCTable, schedule


class ScheduledCPC(CurvaturePreviewController):
    """The CPC with the table's coefficients interpolated at (v, mu) every step (eq. 8-11)."""

    name = "cpc-scheduled"

    def __init__(self, table: CPCTable, mu: float, max_steer: float | None = None,
                 max_steer_rate: float | None = None) -> None:
        d = table.designs[0][0]
        p = table.p0 if table.nr == 2 and d.lead_zero is None else None
        veh = table.vehicle
        super().__init__(d.kp, d.ki, d.leak, d.T_r, d.K_e_ref, d.f_z, d.f_p, d.v_ref,
                         veh.max_steer if max_steer is None else max_steer,
                         veh.max_steer_rate if max_steer_rate is None else max_steer_rate,
                         table.dt, d.lead_zero if p is None else p,
                         d.lead_pole if p is None else p)
        self.table = table
        self.mu = float(mu)
        self.coeffs: dict = {}

    def schedule(self, v: float) -> None:
        """Load the filters, T_r and K_e,ref v_ref interpolated at (v, self.mu)."""
        k = schedule(self.table, v, self.mu)
        nr = self.table.nr
        rr, re = self._Rr, self._Re
        rr.A = [k["rr_a"][i * nr:(i + 1) * nr] for i in range(nr)]
        rr.B, rr.C, rr.D = k["rr_b"], k["rr_c"], k["rr_d"]
        re.A = [k["re_a"][i * 3:(i + 1) * 3] for i in range(3)]
        re.B, re.C, re.D = k["re_b"], k["re_c"], k["re_d"]
        self.T_r = k["t_r"]
        # K_e(v) = K_e_ref v_ref / max(v, V_SCHED_MIN) with v_ref = 1: x * 1.0 is exact
        self.K_e_ref, self.v_ref = k["k_ev"], 1.0
        self.coeffs = k

    def reset(self, path, v: float) -> None:
        super().reset(path, v)
        self.schedule(v)

    def step(self, m: Measurement) -> float:
        self.schedule(m.v)
        return super().step(m)

    def prime(self, delta: float, v: float | None = None) -> None:
        """Steady cornering (``swerve_cpc_prime``): R_e's state delta null / (C null) on the
        interpolated integrator direction, at speed ``v`` (default: the last scheduled)."""
        if v is not None:
            self.schedule(v)
        k = self.coeffs
        null, C = k["re_null"], k["re_c"]
        c = C[0] * null[0] + C[1] * null[1] + C[2] * null[2]
        if not abs(c) > 1e-12:
            raise ValueError("the filter has no integrator to hold a steady output")
        for i in range(3):
            self._Re.x[i] = delta * null[i] / c
        self._prev = delta


__all__ = ["ScheduledCPC"]
