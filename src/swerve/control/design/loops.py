"""The CPC loops of Fig. 3 as exact frequency responses, and their Pade-pole closed loop.

Signals (eq. 1-5, Fig. 3): delta = R_r (r_ref - r) + R_e (0 - e_cg), delta_w = G_steer delta,
r_ref = v rho(t + T_r). With P_r, P_beta, P_e the responses of r, beta, e_cg to delta_w:

- yaw loop       L_r = R_r G P_r,  T = L_r / (1 + L_r)
- preview ratio  H = G_rho^CL / G_rho = T (1 + s P_beta / P_r),  G_rho = v^2 / s^2 (eq. 6-7)
- lateral loop   L_e = R_e G P_e / (1 + L_r)  (yaw loop closed, eq. 9-10)
- input loop     L_in = G (R_r P_r + R_e P_e)  (broken at the steering command)
- tracking error e_cg / rho = (e^{s T_r} G_rho^CL - G_rho) / (1 + L_e)  (both loops, eq. 9)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from swerve.control.design.frequency import lateral_response, pi_response, plant_response
from swerve.vehicle.actuator import PADE_ORDER, ActuatorParams
from swerve.vehicle.params import VehicleParams


@dataclass(frozen=True)
class CPCLoops:
    """The loops of one controller (gains as given) on one plant (vehicle, actuator, v, mu)."""

    vehicle: VehicleParams
    actuator: ActuatorParams
    v: float
    mu: float
    kp: float
    ki: float
    leak: float
    lead_zero: float | None = None
    lead_pole: float | None = None
    K_e: float = 0.0  # gain at this speed (already scheduled by eq. 11)
    w_z: float = 1.0
    w_p: float = 1.0

    def parts(self, w: np.ndarray):
        """(G_steer, P_beta, P_r, P_e, R_r, R_e) at j w (eq. 1-5, 10)."""
        w = np.asarray(w, dtype=float)
        g = self.actuator.frequency_response(w)
        pb, pr, pe = plant_response(self.vehicle, self.v, self.mu, w)
        rr = pi_response(self.kp, self.ki, self.leak, w, self.lead_zero, self.lead_pole)
        re = (lateral_response(self.K_e, self.w_z, self.w_p, w) if self.K_e != 0.0
              else np.zeros_like(rr))
        return g, pb, pr, pe, rr, re

    def yaw(self, w: np.ndarray) -> np.ndarray:
        """Yaw-rate open loop L_r = R_r G_steer P_r."""
        g, _, pr, _, rr, _ = self.parts(w)
        return rr * g * pr

    def yaw_closed(self, w: np.ndarray) -> np.ndarray:
        """Yaw-rate closed loop T = r / r_ref with the lateral loop open."""
        L = self.yaw(w)
        return L / (1.0 + L)

    def preview_ratio(self, w: np.ndarray) -> np.ndarray:
        """H = G_rho^CL / G_rho: rho -> own lateral displacement, yaw loop only (eq. 6-7)."""
        g, pb, pr, _, rr, _ = self.parts(w)
        L = rr * g * pr
        return L / (1.0 + L) * (1.0 + 1j * np.asarray(w) * pb / pr)

    def lateral_plant(self, w: np.ndarray) -> np.ndarray:
        """e_cg / delta_e with the yaw-rate loop closed: G P_e / (1 + L_r)."""
        g, _, pr, pe, rr, _ = self.parts(w)
        return g * pe / (1.0 + rr * g * pr)

    def lateral(self, w: np.ndarray) -> np.ndarray:
        """Lateral-error open loop L_e = R_e G P_e / (1 + L_r) (yaw loop closed, eq. 10)."""
        g, _, pr, pe, rr, re = self.parts(w)
        return re * g * pe / (1.0 + rr * g * pr)

    def input_loop(self, w: np.ndarray) -> np.ndarray:
        """Loop broken at the steering command: L_in = G (R_r P_r + R_e P_e)."""
        g, _, pr, pe, rr, re = self.parts(w)
        return g * (rr * pr + re * pe)

    def error_per_rho(self, w: np.ndarray, T_r: float, both: bool = True) -> np.ndarray:
        """e_cg / rho with preview T_r (eq. 9); with ``both`` the lateral loop is closed too."""
        w = np.asarray(w, dtype=float)
        s = 1j * w
        g, pb, pr, pe, rr, re = self.parts(w)
        Lr = rr * g * pr
        g_rho = self.v**2 / s**2
        e = (np.exp(s * T_r) * Lr / (1.0 + Lr) * (1.0 + s * pb / pr) - 1.0) * g_rho
        if both:
            e = e / (1.0 + re * g * pe / (1.0 + Lr))
        return e

    def yaw_error_per_rho(self, w: np.ndarray, T_r: float) -> np.ndarray:
        """dpsi / rho, both loops closed with preview T_r: the body's yaw error relative to the
        path heading (eq. 4's dpsi). The course error is de_cg/ds = s e / v; the body is turned
        from its course by the side slip beta = P_beta u, and the car's own lateral
        displacement y = e + v^2 / s^2 rho = G v (s P_beta + P_r) / s^2 u gives the command u:
        dpsi / rho = s E / v - P_beta (s^2 E + v^2) / (v (s P_beta + P_r)), E = e / rho."""
        w = np.asarray(w, dtype=float)
        s = 1j * w
        _, pb, pr, _, _, _ = self.parts(w)
        E = self.error_per_rho(w, T_r)
        v = self.v
        return s * E / v - pb * (s * s * E + v * v) / (v * (s * pb + pr))

    def error_per_rref(self, w: np.ndarray) -> np.ndarray:
        """e_cg / r_ref with both loops closed, r_ref an independent input (Fig. 10)."""
        g, _, pr, pe, rr, re = self.parts(w)
        return pe * g * rr / (1.0 + g * (rr * pr + re * pe))

    # ---------------------------------------------------------------- rational (Pade) model
    def closed_loop_ss(self, pade_order: int = PADE_ORDER):
        """Both loops closed, Pade delay: input steering disturbance [rad], outputs (r, e_cg)."""
        # the input is added to the steering command; a yaw-rate sensor bias b enters there
        # as -R_r b, so the DC response to it is the bias response of the remedy
        import control as ct

        from swerve.vehicle.linear import error_model

        act = self.actuator.ss_pade(pade_order) if self.actuator.delay_s > 0 else ct.ss(
            self.actuator.tf_rational())
        em = error_model(self.vehicle, self.v, self.mu)
        plant = ct.ss(em.A, em.B[:, :1], em.C, em.D[:, :1]) * act
        num_r = [self.kp, self.kp * self.leak + self.ki]
        rr = ct.tf(num_r, [1.0, self.leak])
        if self.lead_zero is not None and self.lead_pole is not None:
            rr = rr * ct.tf([1.0 / self.lead_zero, 1.0], [1.0 / self.lead_pole, 1.0])
        sr = ct.ss(rr)
        ctrl_a = [sr.A]
        ctrl_b = [sr.B]
        ctrl_c = [sr.C]
        ctrl_d = [float(sr.D[0, 0]), 0.0]
        if self.K_e != 0.0:
            wz, wp = self.w_z, self.w_p
            re = ct.tf(self.K_e * np.array([1.0, 2 * wz, wz * wz]), [1.0, 2 * wp, wp * wp, 0.0])
            se = ct.ss(re)
            ctrl_a.append(se.A)
            ctrl_b.append(se.B)
            ctrl_c.append(se.C)
            ctrl_d[1] = float(se.D[0, 0])
        n = [a.shape[0] for a in ctrl_a]
        A = np.zeros((sum(n), sum(n)))
        B = np.zeros((sum(n), 2))
        C = np.zeros((1, sum(n)))
        k = 0
        for j, (a, b, c) in enumerate(zip(ctrl_a, ctrl_b, ctrl_c, strict=True)):
            A[k:k + n[j], k:k + n[j]] = a
            B[k:k + n[j], j] = b[:, 0]
            C[0, k:k + n[j]] = c[0]
            k += n[j]
        ctrl = ct.ss(A, B, C, np.array([ctrl_d]))
        return ct.feedback(plant, ctrl, sign=-1)

    def closed_loop_poles(self, pade_order: int = PADE_ORDER) -> np.ndarray:
        """Poles of both loops closed, delay as a Pade approximant of ``pade_order``."""
        return np.linalg.eigvals(self.closed_loop_ss(pade_order).A)

    def is_stable(self, pade_order: int = PADE_ORDER) -> tuple[bool, float]:
        """(stable, largest real part of the closed-loop poles [1/s]) from Pade poles."""
        p = self.closed_loop_poles(pade_order)
        m = float(np.max(p.real))
        return bool(m < -1e-9), m


def hz(w: float) -> float:
    """rad/s -> Hz (for summary fields named *_hz)."""
    return w / (2.0 * math.pi)
