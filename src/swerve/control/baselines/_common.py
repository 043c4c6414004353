"""Shared pieces of the baseline trackers: model quantities, the command limiter, kernels.

Design-time helpers (numpy/scipy, run once): the understeer gradient at mu, the steady-state
side slip, the model's steering-to-yaw-rate lag, and the discrete error model of eq. (4) with
the steering actuator's second-order states and its dead time as input-delay states. Run-time
helpers (plain floats or numba): the angle/rate limiter every baseline applies to its command
and the curvature-sampling kernels of the preview controllers.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit
from scipy.linalg import expm

from swerve.control.base import Controller
from swerve.vehicle.actuator import ActuatorParams
from swerve.vehicle.linear import error_model_matrices, single_track_matrices
from swerve.vehicle.params import VehicleParams, cornering_stiffness

V_FLOOR = 1.0
"""Lowest speed [m/s] the run-time speed schedules use (the command is held below it)."""


def understeer_gradient(vehicle: VehicleParams, mu: float) -> float:
    """K_us = M/L (l_r/C_f - l_f/C_r) at friction mu [rad/(m/s^2)]."""
    Cf, Cr = cornering_stiffness(vehicle, mu)
    return vehicle.mass / vehicle.wheelbase * (vehicle.l_r / Cf - vehicle.l_f / Cr)


def sideslip_gain(vehicle: VehicleParams, mu: float) -> tuple[float, float]:
    """(a, b) with the steady-state CoG side slip beta_ss = (a - b v^2) kappa."""
    _, Cr = cornering_stiffness(vehicle, mu)
    return vehicle.l_r, vehicle.mass * vehicle.l_f / (vehicle.wheelbase * Cr)


def front_slip_gain(vehicle: VehicleParams, mu: float) -> float:
    """c with the steady-state front slip alpha_f = c v^2 kappa (M l_r / (L C_f))."""
    Cf, _ = cornering_stiffness(vehicle, mu)
    return vehicle.mass * vehicle.l_r / (vehicle.wheelbase * Cf)


def steer_lag(vehicle: VehicleParams, actuator: ActuatorParams, v: float, mu: float) -> float:
    """Low-frequency lag [s] of r/delta_cmd: dead time + 2 xi / w + the yaw model's first moment."""
    # For G(s) = N(s)/D(s), the lag is -G'(0)/G(0) = D'(0)/D(0) - N'(0)/N(0): a feedforward read
    # this long ahead makes the yaw rate follow v kappa(s) without phase lag at low frequency.
    A, B = single_track_matrices(vehicle, v, mu)
    # r/delta = (b1 s + b0) / (s^2 + a1 s + a0)
    a1, a0 = -np.trace(A), np.linalg.det(A)
    b1 = B[1, 0]
    b0 = B[0, 0] * A[1, 0] - B[1, 0] * A[0, 0]
    yaw = a1 / a0 - b1 / b0
    return float(actuator.lag_s + yaw)


def _zoh(A: np.ndarray, B: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """(e^{A t}, int_0^t e^{A s} ds B) by one matrix exponential."""
    n, m = A.shape[0], B.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = expm(M * t)
    return E[:n, :n], E[:n, n:]


def actuated_error_model(vehicle: VehicleParams, actuator: ActuatorParams, v: float, mu: float):
    """Continuous (A, B, E): states (beta, r, dpsi, e_cg, delta_w, delta_w'), input delta_des."""
    Ae, Be, _ = error_model_matrices(vehicle, v, mu)
    Aa, Ba = actuator.matrices()  # the actuator's second-order part (eq. 5)
    A = np.zeros((6, 6))
    A[:4, :4] = Ae
    A[:4, 4] = Be[:, 0]
    A[4:, 4:] = Aa
    B = np.zeros(6)
    B[4:] = Ba[:, 0]
    E = np.zeros(6)
    E[:4] = Be[:, 1]
    return A, B, E


class DelayedModel:
    """Discrete error model at step dt with the actuator dead time as input-delay states."""
    # State x = (beta, r, dpsi, e_cg, delta_w, delta_w', u_{k-1}, ..., u_{k-m}); x+ = Phi x +
    # Gam u_k + Ew rho_k with the curvature rho held over the step (ZOH, exact). A dead time
    # tau = n dt + f (0 <= f < dt) splits the step between u_{k-n-1} and u_{k-n}, so it need
    # not be a multiple of dt; m = n, or n + 1 when f > 0 (at least 1: the rate weight needs
    # u_{k-1}).

    N_PLANT = 6
    I_E, I_DPSI, I_DELTA, I_DDELTA, I_UPREV = 3, 2, 4, 5, 6

    def __init__(self, vehicle: VehicleParams, actuator: ActuatorParams, v: float, mu: float,
                 dt: float) -> None:
        A, B, E = actuated_error_model(vehicle, actuator, v, mu)
        nx = self.N_PLANT
        tau = actuator.delay_s
        n = int(math.floor(tau / dt + 1e-9))
        f = tau - n * dt
        if f < 1e-9 * dt:
            f = 0.0
        m = max(1, n + (1 if f > 0.0 else 0))  # >= 1: u_{k-1} is needed for rate weights
        N = nx + m
        Phi = np.zeros((N, N))
        Gam = np.zeros(N)
        Ew = np.zeros(N)
        Ad, _ = _zoh(A, B[:, None], dt)
        Phi[:nx, :nx] = Ad
        a_rest, g0 = _zoh(A, B[:, None], dt - f)
        if n == 0:
            Gam[:nx] += g0[:, 0]
        else:
            Phi[:nx, nx + n - 1] += g0[:, 0]
        if f > 0.0:
            _, g1 = _zoh(A, B[:, None], f)
            Phi[:nx, nx + n] += (a_rest @ g1)[:, 0]
        if m > 0:
            Gam[nx] = 1.0
            for i in range(1, m):
                Phi[nx + i, nx + i - 1] = 1.0
        Ew[:nx] = _zoh(A, E[:, None], dt)[1][:, 0]
        self.Phi, self.Gam, self.Ew = Phi, Gam, Ew
        self.n, self.n_delay, self.dt, self.v = N, m, dt, v
        # steady state per unit curvature with e_cg = 0: [Phi - I, Gam; c_e, 0] [x; u] = [-Ew; 0]
        M = np.zeros((N + 1, N + 1))
        M[:N, :N] = Phi - np.eye(N)
        M[:N, N] = Gam
        M[N, self.I_E] = 1.0
        rhs = np.zeros(N + 1)
        rhs[:N] = -Ew
        sol = np.linalg.solve(M, rhs)
        self.Xs, self.Us = sol[:N], float(sol[N])
        for a in (self.Phi, self.Gam, self.Ew, self.Xs):
            a.setflags(write=False)  # shared by :func:`delayed_model`: copy to change


@functools.lru_cache(maxsize=512)
def delayed_model(vehicle: VehicleParams, actuator: ActuatorParams, v: float, mu: float,
                  dt: float) -> DelayedModel:
    """The :class:`DelayedModel` of these arguments, built once (its arrays are read-only).

    A campaign builds the same few models for every point of a design (the law's model, its
    car's, the margin's variants): each costs three matrix exponentials (~1 ms)."""
    return DelayedModel(vehicle, actuator, float(v), float(mu), float(dt))


def estimator_row(est: DelayedModel, n: int) -> np.ndarray:
    """The actuator row of ``est`` (delta_w' at the next step from delta_w, delta_w' and the
    past commands) on a law's state of n entries: zero on the vehicle states and past est's
    command memory."""
    row = np.zeros(n)
    m = min(n, est.n)
    row[4:m] = est.Phi[est.I_DDELTA, 4:m]
    return row


def limit(d: float, prev: float, max_steer: float, max_step: float) -> float:
    """``d`` clipped to +/-max_steer and to +/-max_step around ``prev``."""
    lo = prev - max_step
    hi = prev + max_step
    if lo < -max_steer:
        lo = -max_steer
    if hi > max_steer:
        hi = max_steer
    if d > hi:
        return hi
    if d < lo:
        return lo
    return d


class LimitedController(Controller):
    """A controller whose command goes through the common angle/rate limiter."""

    def __init__(self, max_steer: float, max_steer_rate: float, dt: float) -> None:
        super().__init__(float(dt))
        self.max_steer = float(max_steer)
        self.max_rate = float(max_steer_rate)
        self._step_max = self.max_rate * self.dt
        self._prev = 0.0

    def reset(self, path, v: float) -> None:
        self.set_path(path)
        self._prev = 0.0
        self.r_ref = 0.0
        self.kappa_ref = 0.0

    def set_path(self, path) -> None:
        """Track a new reference path, keeping the internal states (re-planning)."""
        self.path = path
        self._ps, self._px, self._py = path.s, path.x, path.y
        self._ppsi, self._pk = path.psi, path.kappa

    def _out(self, d: float) -> float:
        d = limit(d, self._prev, self.max_steer, self._step_max)
        self._prev = d
        return d


@njit(cache=True, inline="always")
def _kappa_at(pk, s_first, inv_ds, n, s):
    """curvature_uniform with the grid constants hoisted: linear, 0 beyond the ends."""
    q = (s - s_first) * inv_ds
    if q < 0.0 or q > n - 1:
        return 0.0
    j = int(q)
    if j > n - 2:
        j = n - 2
    return pk[j] + (q - j) * (pk[j + 1] - pk[j])


@njit(cache=True)
def preview_dot(ps, pk, s0, step, gains):
    """sum_i gains[i] kappa(s0 + i step): the preview term of the LQ preview law."""
    n = ps.shape[0]
    inv = (n - 1) / (ps[n - 1] - ps[0])
    acc = 0.0
    for i in range(gains.shape[0]):
        acc += gains[i] * _kappa_at(pk, ps[0], inv, n, s0 + i * step)
    return acc


@njit(cache=True)
def sample_curvature(ps, pk, s0, step, out):
    """out[i] = kappa(s0 + i step), in place."""
    n = ps.shape[0]
    inv = (n - 1) / (ps[n - 1] - ps[0])
    for i in range(out.shape[0]):
        out[i] = _kappa_at(pk, ps[0], inv, n, s0 + i * step)


def wrap(a: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))
