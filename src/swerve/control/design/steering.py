"""What the steering rate limit allows the planner: the largest curvature rate the CPC follows.

The previewed curvature reaches the road-wheel angle through the yaw-rate loop (Fig. 3):
delta_w = v G R_r / (1 + G R_r P_r) rho (the slow lateral loop left out). The same transfer
takes the curvature *rate* to the steering *rate*, and an eq. (15) manoeuvre starts each
quarter wave at its full curvature rate (a step in d rho / dt), so the steering rate peaks at
that rate times the peak of this transfer's step response, overshoot of the lightly damped
actuator included. The planner's bound (``PlannerConfig.rho_rate_max``) is the vehicle's
road-wheel rate limit over that peak, less ``STEER_RATE_USE``'s reserve for the lateral loop
and for the tyres near the grip limit.
"""

from __future__ import annotations

import numpy as np

STEER_RATE_USE = 0.75
"""Share of the road-wheel rate limit a planned manoeuvre may ask for. The linear transfer
under-predicts near the grip limit: for the 50 km/h swerve 20 m before an obstacle (0.82 g,
compact sedan, mu 0.9) it predicts 1.05 rad/s where the nonlinear plant needs 1.33 rad/s
(measured with the limit raised to 3 rad/s): a 27 % excess, the reserve kept here."""


def steer_rate_per_curvature_rate(design, pade_order: int = 5, t_end: float = 5.0) -> float:
    """Peak steering rate [rad/s] per unit step in the previewed curvature rate [1/(m s)] (a
    design with its own closed loop, the LQ preview tracker's, answers for itself)."""
    if hasattr(design, "steer_rate_per_curvature_rate"):
        return design.steer_rate_per_curvature_rate()
    # cached per controller and plant: a sweep's runs share a design, and the step response
    # takes ~30 ms
    key = (design.vehicle, design.actuator, design.v, design.mu, design.kp, design.ki,
           design.leak, design.lead_zero, design.lead_pole, pade_order, t_end)
    if key not in _PEAKS:
        import control as ct

        from swerve.vehicle.linear import error_model

        act = design.actuator
        g = ct.ss(act.tf_rational()) if act.delay_s <= 0.0 else act.ss_pade(pade_order)
        em = error_model(design.vehicle, design.v, design.mu)
        p_r = ct.ss(em.A, em.B[:, :1], em.C[:1, :], np.zeros((1, 1)))
        h = design.v * ct.feedback(g * ct.ss(design.R_r_tf()), p_r)
        y = ct.step_response(h, T=np.linspace(0.0, t_end, 5001)).outputs
        _PEAKS[key] = float(np.max(np.abs(y)))
    return _PEAKS[key]


_PEAKS: dict[tuple, float] = {}


def curvature_rate_limit(design, max_steer_rate: float | None = None,
                         use: float = STEER_RATE_USE) -> float:
    """rho_rate_max [1/(m s)]: ``use`` x the road-wheel rate limit (default the design
    vehicle's ``max_steer_rate``) over :func:`steer_rate_per_curvature_rate`."""
    rate = design.vehicle.max_steer_rate if max_steer_rate is None else max_steer_rate
    return use * rate / steer_rate_per_curvature_rate(design)


STEER_LOCK_USE = 0.8
"""Share of the road-wheel angle limit a planned curvature may ask for: the rest is the lateral
loop's, to correct an error while the manoeuvre is at its peak."""


def curvature_lock_limit(design, use: float = STEER_LOCK_USE) -> float:
    """rho_lock [1/m]: the steady-state curvature at ``use`` x the steering lock, at the
    design's speed and friction: tan(use delta_max) / (L + K_us v^2), K_us the understeer
    gradient of eq. (1) [rad s^2/m]. It binds below about 20 km/h (walking pace: rho_max =
    0.94 mu g / v^2 would exceed what the wheels can turn)."""
    from swerve.vehicle.linear import steady_steer

    per_curvature = steady_steer(design.vehicle, design.v, design.mu, 1.0)
    return float(np.tan(use * design.vehicle.max_steer) / max(per_curvature, 1e-3))


__all__ = ["STEER_LOCK_USE", "STEER_RATE_USE", "curvature_lock_limit", "curvature_rate_limit",
           "steer_rate_per_curvature_rate"]
