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
than it says (measured on the nonlinear single-track plant at 94 % of mu g: 1.3 to 3.5 times
the prediction, most at low speed), and no correction for that is applied yet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

DT = 0.01
"""Sample step [s] of the prediction (the control step)."""
PAD_S = 6.0
"""Time [s] after the end of the manoeuvre the prediction runs (the error settles in it)."""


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


__all__ = ["DT", "PAD_S", "TrackingPredictor"]
