"""How well the CPC will track a planned path: the predicted lateral tracking error.

The design's closed loop is linear in the planned curvature: the CoG's lateral error is
``E(jw) = e_cg / rho`` with the preview ``e^{j w T_r}`` and both loops closed
(:meth:`swerve.control.design.loops.CPCLoops.error_per_rho`, eq. 9 with the exact actuator
delay). For a plan's curvature ``rho(t)`` (closed form, eq. 15) the error is the inverse
Fourier transform of ``E(jw)`` times the spectrum of the curvature *rate* over ``jw`` (the
rate starts and ends at zero, so the transform needs no window), sampled at the control step.

This is the tangent (linear) model at the road friction: in the linear range of the tyres it
is the executed error (checked against the nonlinear plant in
``tests/control/test_tracking_prediction.py``); near the grip limit the car follows less well
than it says. The planner's margin (:func:`tracking_model`) is the linear peak times
:func:`near_limit_factor` of the plan's peak lateral acceleration over mu g, u: 1 up to
U_LINEAR, rising linearly to K_LIMIT at u = 0.94 (the planner's ceiling). The factor is the
envelope of executed / linear peak error measured on the default (single-track) plant over
the ``paper-scenario-1`` grid 50-130 km/h, 20-80 m, mu 0.3-0.9 (1.0 +/- 0.1 below u = 0.4;
1.6 at 0.53, 2.1 at 0.65, 3.8 at 0.83, 4.5 at 0.94, the largest at 50 km/h). On the
CommonRoad MB plant the ratio reaches 3.4 already at u = 0.05 at 50 km/h (its own tyres and
roll; at most 0.15 m): that is not covered.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from swerve.vehicle.params import G

DT = 0.01
"""Sample step [s] of the prediction (the control step)."""
PAD_S = 6.0
"""Time [s] after the end of the manoeuvre the prediction runs (the error settles in it)."""
U_LINEAR = 0.35
"""Peak lateral acceleration over mu g up to which the linear prediction holds unscaled."""
K_LIMIT = 4.6
"""The near-limit factor at u = U_CEILING (see the module docstring for where it comes from)."""
U_CEILING = 0.94
"""The planner's lateral-acceleration ceiling over mu g (``PlannerConfig.accel_margin``)."""


def near_limit_factor(u: float) -> float:
    """The stated correction of the linear prediction at peak a_y / (mu g) = ``u``."""
    if u <= U_LINEAR:
        return 1.0
    return 1.0 + (K_LIMIT - 1.0) * min(u - U_LINEAR, U_CEILING - U_LINEAR) / (
        U_CEILING - U_LINEAR)


@dataclass
class TrackingPredictor:
    """The predicted tracking error of a design at one speed (responses cached per length)."""

    design: object
    v: float
    _cache: dict = field(default_factory=dict, repr=False)

    def _response(self, n: int) -> np.ndarray:
        """E(jw) / (jw) on the rfft grid of n samples (0 at w = 0)."""
        if n not in self._cache:
            w = 2.0 * math.pi * np.fft.rfftfreq(n, DT)
            out = np.zeros(len(w), dtype=complex)
            loops = self.design.loops(v=self.v)
            out[1:] = loops.error_per_rho(w[1:], self.design.T_r) / (1j * w[1:])
            self._cache[n] = out
        return self._cache[n]

    def linear_error(self, path) -> tuple[np.ndarray, np.ndarray]:
        """(t, e_cg(t)) of the linear closed loop following ``path`` (a planner Path), from
        the planning instant, the loop at rest on the path's initial curvature."""
        t_end = path.t_finish + PAD_S
        n = int(2 ** math.ceil(math.log2(t_end / DT + 1)))
        ts = np.arange(n) * DT
        rho = np.asarray(path.rho(ts), dtype=float)
        rate = np.diff(rho, prepend=rho[0]) / DT
        e = np.fft.irfft(np.fft.rfft(rate) * self._response(n), n)
        keep = ts <= t_end
        return ts[keep], e[keep]

    def peak_error(self, path) -> float:
        """Predicted peak |e_cg| [m] of following ``path`` (the linear closed loop)."""
        _, e = self.linear_error(path)
        return float(np.max(np.abs(e)))

    def margin(self, path) -> float:
        """The planner's tracking margin [m] for ``path``: the linear peak error times
        :func:`near_limit_factor` of the path's peak lateral acceleration."""
        t_end = path.t_finish + PAD_S
        ts = np.arange(0.0, t_end, DT)
        u = float(np.max(np.abs(path.rho(ts)))) * self.v * self.v / (self.design.mu * G)
        return self.peak_error(path) * near_limit_factor(u)


def tracking_model(design):
    """``predict(path, v) -> margin`` [m] for :func:`swerve.planning.margin.plan_with_margin`:
    :meth:`TrackingPredictor.margin` with one predictor per speed (to 0.1 m/s)."""
    cache: dict[float, TrackingPredictor] = {}

    def predict(path, v: float) -> float:
        key = round(float(v), 1)
        if key not in cache:
            cache[key] = TrackingPredictor(design, key)
        return cache[key].margin(path)

    return predict


__all__ = ["DT", "K_LIMIT", "PAD_S", "U_LINEAR", "TrackingPredictor", "near_limit_factor",
           "tracking_model"]
