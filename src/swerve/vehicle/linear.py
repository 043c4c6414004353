"""Linear models: the single-track model (eq. 1) and the augmented error model (eq. 4).

Both are python-control ``StateSpace`` objects at a given speed v and road friction mu; the
cornering stiffness at mu is ``mu * C`` (:func:`swerve.vehicle.params.cornering_stiffness`).
Eq. (4) is printed with ``(C_r l_r - C_f l_f)/(J_z v)`` in row 2, column 1; eq. (1) and the
physics give ``(C_r l_r - C_f l_f)/J_z``, which is used here.
"""

from __future__ import annotations

import numpy as np

from swerve.errors import ParameterError, check_range
from swerve.vehicle.params import VehicleParams, cornering_stiffness

V_MIN = 1.0
"""Lowest speed [m/s] at which the linear models (which divide by v) are built."""


def _check_speed(v: float) -> float:
    v = check_range("speed v", v, 0.0, None, lo_open=True, unit="m/s")
    if v < V_MIN:
        raise ParameterError(f"speed v must be >= {V_MIN:g} m/s for the linear model, got {v!r}")
    return v


def single_track_matrices(vehicle: VehicleParams, v: float, mu: float = 1.0):
    """(A, B) of eq. (1): states (beta, r), input delta_w."""
    v = _check_speed(v)
    Cf, Cr = cornering_stiffness(vehicle, mu)
    M, Jz, lf, lr = vehicle.mass, vehicle.yaw_inertia, vehicle.l_f, vehicle.l_r
    A = np.array(
        [
            [-(Cf + Cr) / (M * v), (Cr * lr - Cf * lf) / (M * v * v) - 1.0],
            [(Cr * lr - Cf * lf) / Jz, -(Cf * lf * lf + Cr * lr * lr) / (Jz * v)],
        ]
    )
    B = np.array([[Cf / (M * v)], [Cf * lf / Jz]])
    return A, B


def steady_steer(vehicle: VehicleParams, v: float, mu: float, kappa: float) -> float:
    """Road-wheel angle [rad] of steady cornering at curvature kappa (eq. 1 at rest):
    kappa (L + K_us v^2), K_us = M / L (l_r / C_f - l_f / C_r) the understeer gradient."""
    Cf, Cr = cornering_stiffness(vehicle, mu)
    L = vehicle.l_f + vehicle.l_r
    K_us = vehicle.mass / L * (vehicle.l_r / Cf - vehicle.l_f / Cr)
    return kappa * (L + K_us * v * v)


def single_track(vehicle: VehicleParams, v: float, mu: float = 1.0):
    """Eq. (1) as a StateSpace: input delta_w [rad]; outputs (beta [rad], r [rad/s])."""
    import control as ct

    A, B = single_track_matrices(vehicle, v, mu)
    return ct.ss(A, B, np.eye(2), np.zeros((2, 1)), inputs=["delta_w"],
                 outputs=["beta", "r"], states=["beta", "r"], name="single_track")


def error_model_matrices(vehicle: VehicleParams, v: float, mu: float = 1.0):
    """(A, B, C) of eq. (4): states (beta, r, dpsi, e_cg), inputs (delta_w, rho_t)."""
    A2, B2 = single_track_matrices(vehicle, v, mu)
    A = np.zeros((4, 4))
    A[:2, :2] = A2
    A[2, 1] = 1.0  # dpsi' = r - v rho  (eq. 3)
    A[3, 0] = v  # e_cg' = v (beta + dpsi)  (eq. 2)
    A[3, 2] = v
    B = np.zeros((4, 2))
    B[:2, 0] = B2[:, 0]
    B[2, 1] = -v
    C = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    return A, B, C


def error_model(vehicle: VehicleParams, v: float, mu: float = 1.0):
    """Eq. (4) as a StateSpace: inputs (delta_w, rho_t); outputs (r, e_cg)."""
    import control as ct

    A, B, C = error_model_matrices(vehicle, v, mu)
    return ct.ss(A, B, C, np.zeros((2, 2)), inputs=["delta_w", "rho_t"], outputs=["r", "e_cg"],
                 states=["beta", "r", "dpsi", "e_cg"], name="error_model")


def yaw_rate_gain(vehicle: VehicleParams, v: float, mu: float = 1.0) -> float:
    """Steady-state r/delta_w = v / (L + K_us v^2), the textbook understeer formula."""
    v = _check_speed(v)
    Cf, Cr = cornering_stiffness(vehicle, mu)
    K = vehicle.mass / vehicle.wheelbase * (vehicle.l_r / Cf - vehicle.l_f / Cr)
    return v / (vehicle.wheelbase + K * v * v)
