"""The tanh-shaped double lane change of the MPC literature, scaled to a peak lateral acceleration.

Falcone et al. (2007), "Predictive active steering control for autonomous vehicle systems",
IEEE TCST 15(3), use the reference (published constants, x in m)::

    y(x) = dy1/2 (1 + tanh z1) - dy2/2 (1 + tanh z2)
    z1 = 2.4/25 (x - 27.19) - 1.2,  z2 = 2.4/21.95 (x - 56.46) - 1.2
    dx1 = 25, dx2 = 21.95, dy1 = 4.05, dy2 = 5.7

Measured here (exact derivatives): with those constants the path's peak curvature is
0.02713 1/m, i.e. v^2 max|kappa| = 1.73 g at 90 km/h (the often quoted "about 1.7 g"); it ends
1.65 m right of where it started and peaks 3.53 m left. :func:`double_lane_change` uses a
symmetric out-and-back (dy1 = dy2 = A, back to y = 0). With the published x constants the two
tanh transitions overlap, so ``A = 3.5`` m would only reach a 3.11 m peak (1.13 g at 90 km/h);
the amplitude is therefore set so that the *peak lateral offset* equals ``shift``
(A = 1.1242 shift). All longitudinal lengths (x positions and dx) are then scaled by a factor
lambda, ``y(x) = f(x / lambda)``, with lambda found by ``brentq`` such that the path's own peak
lateral acceleration ``v^2 max|kappa|`` equals ``a_peak_g * g`` at the given speed.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from swerve.errors import ParameterError, check_range
from swerve.road.path import ReferencePath
from swerve.road.sampling import resample_parametric
from swerve.units import G, kmh_to_mps

_A1 = 2.4 / 25.0
_A2 = 2.4 / 21.95
_X1 = 27.19
_X2 = 56.46
_Z_TAIL = 7.0  # |tanh argument| at the manoeuvre's ends: 1 - |tanh| = 1.7e-6 there
XI_START = _X1 + (1.2 - _Z_TAIL) / _A1
"""Start of the manoeuvre in unscaled x [m] (z1 = -7; -33.23 m before the published x = 0)."""
XI_END = _X2 + (1.2 + _Z_TAIL) / _A2
"""End of the manoeuvre in unscaled x [m] (z2 = +7; 131.46 m)."""


def _shape(xi: np.ndarray, amp: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unscaled symmetric profile f(xi) = amp/2 (tanh z1 - tanh z2) and its two derivatives."""
    z1 = _A1 * (xi - _X1) - 1.2
    z2 = _A2 * (xi - _X2) - 1.2
    t1, t2 = np.tanh(z1), np.tanh(z2)
    c1, c2 = 1.0 - t1 * t1, 1.0 - t2 * t2
    f = 0.5 * amp * (t1 - t2)
    f1 = 0.5 * amp * (_A1 * c1 - _A2 * c2)
    f2 = amp * (-_A1 * _A1 * c1 * t1 + _A2 * _A2 * c2 * t2)
    return f, f1, f2


def _refined_max(fun, lo: float, hi: float, n: int = 16001) -> float:
    """Maximum of a smooth scalar function on [lo, hi]: dense grid, then bounded refinement."""
    xs = np.linspace(lo, hi, n)
    vals = fun(xs)
    j = int(np.argmax(vals))
    h = xs[1] - xs[0]
    res = minimize_scalar(lambda v: -float(fun(np.array([v]))[0]),
                          bounds=(xs[j] - h, xs[j] + h), method="bounded",
                          options={"xatol": 1e-10})
    return max(float(vals[j]), -float(res.fun))


def dlc_amplitude(shift: float) -> float:
    """Amplitude dy1 = dy2 of the symmetric profile whose peak lateral offset is ``shift`` [m]."""
    peak = _refined_max(lambda xi: _shape(xi, 1.0)[0], XI_START, XI_END)
    return shift / peak


def _peak_curvature(lam: float, amp: float) -> float:
    """max |kappa| of y(x) = f(x / lam) (exact: kappa = y'' / (1 + y'^2)^1.5)."""

    def kap(xi: np.ndarray) -> np.ndarray:
        _, f1, f2 = _shape(xi, amp)
        return np.abs(f2 / lam**2) / (1.0 + (f1 / lam) ** 2) ** 1.5

    return _refined_max(kap, XI_START, XI_END)


def dlc_scale(speed_kmh: float, shift: float = 3.5, a_peak_g: float = 0.8) -> float:
    """Length scale lambda of the double lane change giving ``v^2 max|kappa| = a_peak_g g``."""
    v = kmh_to_mps(check_range("speed_kmh", speed_kmh, 0.0, 300.0, lo_open=True, unit="km/h"))
    shift = check_range("shift", shift, -20.0, 20.0, unit="m")
    if shift == 0.0:
        raise ParameterError("shift must be nonzero (left > 0, right < 0), got 0.0 m")
    a = check_range("a_peak_g", a_peak_g, 0.0, 2.0, lo_open=True, unit="g") * G
    amp = dlc_amplitude(shift)
    # small-slope closed form: kappa ~ f'' / lambda^2, so lambda0 = sqrt(v^2 max|f''| / a)
    k0 = _refined_max(lambda xi: np.abs(_shape(xi, amp)[2]), XI_START, XI_END)
    lam0 = math.sqrt(v * v * k0 / a)
    # the slope only lowers the curvature, so the root lies below lam0 (and not far below)
    return brentq(lambda lam: v * v * _peak_curvature(lam, amp) - a, 0.3 * lam0, 1.01 * lam0,
                  xtol=1e-12, rtol=1e-12)


def double_lane_change(speed_kmh: float, shift: float = 3.5, a_peak_g: float = 0.8,
                       lead_in: float = 50.0, lead_out: float = 100.0,
                       ds: float = 0.1) -> ReferencePath:
    """Symmetric tanh double lane change (Falcone et al. 2007) scaled to ``a_peak_g`` at speed.

    The path starts at (0, 0) heading along +x. The manoeuvre spans unscaled x in
    [``XI_START``, ``XI_END``] = [-33.23, 131.46] m of the published profile (the tanh
    arguments reach -7 and +7 there), i.e. ``lambda * 164.69`` m, starting at x = ``lead_in``;
    ``lead_out`` metres follow. Lead-in and lead-out are the profile's exponential tanh tails,
    straight to within |y| < 4e-6 m, |psi| < 1e-6 rad and |kappa| < 4e-7 1/m (measured at
    50-90 km/h and 0.8 g; the tail curvature scales as 1 / lambda^2).
    ``shift`` > 0 goes left first.
    """
    lam = dlc_scale(speed_kmh, shift, a_peak_g)
    lead_in = check_range("lead_in", lead_in, 0.0, None, unit="m")
    lead_out = check_range("lead_out", lead_out, 0.0, None, unit="m")
    amp = dlc_amplitude(shift)
    x_end = lead_in + lam * (XI_END - XI_START) + lead_out

    def fn(u: np.ndarray) -> tuple[np.ndarray, ...]:
        f, f1, f2 = _shape(XI_START + (u - lead_in) / lam, amp)
        return u, f, np.ones_like(u), f1 / lam, np.zeros_like(u), f2 / lam**2

    ds = check_range("ds", ds, 0.0, 10.0, lo_open=True, unit="m")
    return ReferencePath(*resample_parametric(fn, np.array([0.0, x_end]), ds, du_max=ds))


dlc = double_lane_change
"""Short name of :func:`double_lane_change`."""
