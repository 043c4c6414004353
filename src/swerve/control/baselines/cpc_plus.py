"""``cpc+``: the paper's CPC with a model-based steady-state steering feedforward (2-DOF).

delta = R_r (v kappa(s + v T_b) - r) + R_e (0 - e_cg) + (L + K_us v^2) kappa(s + v (T_b + T_lag))

R_r, R_e, eq. (11) and the anti-windup are the paper's CPC unchanged (``cpc`` stays available
beside it). T_lag is the model's low-frequency lag from the steering command to the yaw rate
(:func:`steer_lag`: dead time + actuator + yaw-model first moment, 0.12-0.15 s), so the
feedforward alone makes r follow the yaw reference; T_b = -beta_ss / (v kappa) =
(M l_f v^2 / (L C_r) - l_r) / v is the lead of the yaw rate that builds the steady heading
error dpsi_ss = -beta_ss without a lateral offset (-0.03 s at 60 km/h, +0.05 s at 100 km/h;
computed from the measured speed). The yaw loop's reference is the yaw rate the feedforward
produces, so R_r only corrects the model error (a 2-DOF structure).
Why: the CPC's yaw PI has a leaky integrator, so in a steady curve the steering is built by
the integrators of R_r and R_e, slowly (0.10 m in a 100 m curve at 72 km/h, 0.013 m here).
Adding the feedforward to the CPC's own loop (``two_dof=False``, feedforward at
kappa(s + v T_lag), yaw reference with the paper's T_r) is *not* an improvement: the yaw PI
still integrates the T_r lead and the steering doubles (training cost 0.47 m against 0.13 m for
the CPC); the choice is the 2-candidate grid of ``cpc+`` in :mod:`tuning`.
"""

from __future__ import annotations

from swerve.control.baselines._common import (
    sideslip_gain,
    steer_lag,
    understeer_gradient,
)
from swerve.control.cpc import CurvaturePreviewController
from swerve.road.kernels import curvature_uniform


class CurvaturePreviewPlus(CurvaturePreviewController):
    """The CPC plus the steady-state steering feedforward, yaw loop around its response."""

    name = "cpc+"

    def __init__(self, *args, wheelbase: float, K_us: float, T_lag: float, beta_a: float,
                 beta_b: float, two_dof: bool = True, k_ff: float = 1.0, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.L, self.K_us = float(wheelbase), float(K_us)
        self.T_lag, self.k_ff = float(T_lag), float(k_ff)
        self.beta_a, self.beta_b = float(beta_a), float(beta_b)
        self.two_dof = bool(two_dof)
        self.delta_ff = 0.0

    @classmethod
    def from_design(cls, design, dt: float = 0.01, two_dof: bool = True,
                    k_ff: float = 1.0) -> CurvaturePreviewPlus:
        """Build from a :class:`swerve.control.design.CPCDesign` (its vehicle, actuator, mu)."""
        veh = design.vehicle
        a, b = sideslip_gain(veh, design.mu)
        return cls(design.kp, design.ki, design.leak, design.T_r, design.K_e_ref, design.f_z,
                   design.f_p, design.v_ref, veh.max_steer, veh.max_steer_rate, dt,
                   design.lead_zero, design.lead_pole, wheelbase=veh.wheelbase,
                   K_us=understeer_gradient(veh, design.mu),
                   T_lag=steer_lag(veh, design.actuator, design.v, design.mu),
                   beta_a=a, beta_b=b, two_dof=two_dof, k_ff=k_ff)

    @classmethod
    def from_vehicle(cls, vehicle, actuator, v: float, mu: float, dt: float = 0.01,
                     two_dof: bool = True, k_ff: float = 1.0) -> CurvaturePreviewPlus:
        """Design the CPC with :func:`design_cpc` at ``v`` and ``mu``, then add the feedforward."""
        from swerve.control.design import design_cpc

        return cls.from_design(design_cpc(vehicle, actuator, v, mu), dt, two_dof, k_ff)

    def reset(self, path, v: float) -> None:
        super().reset(path, v)
        self.delta_ff = 0.0

    def T_b(self, v: float) -> float:
        """Yaw-reference lead T_b = (b v^2 - a) / v [s] (beta_ss = (a - b v^2) kappa)."""
        return (self.beta_b * v * v - self.beta_a) / v

    def step(self, m) -> float:
        v = m.v
        ps, pk = self._ps, self._pk
        if self.two_dof:
            t_b = self.T_b(v if v > 1.0 else 1.0)
            kappa = curvature_uniform(ps, pk, m.s + v * t_b)
            k_ff = curvature_uniform(ps, pk, m.s + v * (t_b + self.T_lag))
        else:
            kappa = curvature_uniform(ps, pk, m.s + v * self.T_r)
            k_ff = curvature_uniform(ps, pk, m.s + v * self.T_lag)
        r_ref = v * kappa
        d_ff = self.k_ff * (self.L + self.K_us * v * v) * k_ff
        self.kappa_ref = kappa
        self.r_ref = r_ref
        self.delta_ff = d_ff
        return self._close(r_ref - m.r, -self.K_e(v) * m.e_cg, d_ff)
