"""Exact frequency responses of the CPC loops and margin / bandwidth measurements on them.

Everything here works on complex responses evaluated at s = j w, with the actuator delay kept
exact as e^{-j w T_act} (eq. 5). Crossings are found on a log-spaced grid and, where the result
is reported, refined with brentq on the exact response.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

from swerve.vehicle.linear import single_track_matrices
from swerve.vehicle.params import VehicleParams

TWO_PI = 2.0 * math.pi
"""2 pi: rad/s per Hz."""
F_MIN_HZ = 0.01
F_MAX_HZ = 50.0
N_GRID = 2000
GRID_HZ = np.logspace(math.log10(F_MIN_HZ), math.log10(F_MAX_HZ), N_GRID)
"""The default analysis grid: 2000 log-spaced points, 0.01-50 Hz."""
GRID_W = 2.0 * math.pi * GRID_HZ
"""The default analysis grid in rad/s."""
SEARCH_W = GRID_W[::4]
"""A 500-point sub-grid used inside design searches (results are re-measured on GRID_W)."""

Response = Callable[[np.ndarray], np.ndarray]
"""A loop or transfer function: rad/s (array) -> complex response (array)."""


def wrap_deg(x):
    """Wrap an angle in degrees into [-180, 180)."""
    return (np.asarray(x) + 180.0) % 360.0 - 180.0


@lru_cache(maxsize=256)
def _matrices(vehicle: VehicleParams, v: float, mu: float):
    return single_track_matrices(vehicle, v, mu)


def plant_response(vehicle: VehicleParams, v: float, mu: float, w: np.ndarray):
    """(P_beta, P_r, P_e)(j w): beta, r and e_cg per road-wheel angle delta_w (eq. 1-4)."""
    A, B = _matrices(vehicle, float(v), float(mu))
    s = 1j * np.asarray(w, dtype=float)
    a, b, c, d = A[0, 0], A[0, 1], A[1, 0], A[1, 1]
    det = (s - a) * (s - d) - b * c
    p_beta = ((s - d) * B[0, 0] + b * B[1, 0]) / det
    p_r = (c * B[0, 0] + (s - a) * B[1, 0]) / det
    p_e = v * (p_beta + p_r / s) / s  # e_cg' = v (beta + dpsi), dpsi' = r (eq. 2-3, rho = 0)
    return p_beta, p_r, p_e


def pi_response(kp: float, ki: float, leak: float, w: np.ndarray,
                lead_zero: float | None = None, lead_pole: float | None = None) -> np.ndarray:
    """R_r(j w) = kp + ki/(s + leak), times (s/z + 1)/(s/p + 1) if a lead is given."""
    s = 1j * np.asarray(w, dtype=float)
    r = kp + ki / (s + leak)
    if lead_zero is not None and lead_pole is not None:
        r = r * (s / lead_zero + 1.0) / (s / lead_pole + 1.0)
    return r


def lateral_response(K_e: float, w_z: float, w_p: float, w: np.ndarray) -> np.ndarray:
    """R_e(j w) = K_e (s + w_z)^2 / (s (s + w_p)^2) (eq. 10)."""
    s = 1j * np.asarray(w, dtype=float)
    return K_e * (s + w_z) ** 2 / (s * (s + w_p) ** 2)


@dataclass(frozen=True)
class Margins:
    """Crossovers [rad/s] and stability margins of a loop L (negative feedback)."""

    crossover: float  # highest gain crossover |L| = 1 [rad/s], nan if none
    crossovers: tuple[float, ...]  # every gain crossover [rad/s]
    phase_margin_deg: float  # min over the gain crossovers of 180 + arg L, inf if none
    gain_margin_db: float  # -20 log10 |L| at the phase crossovers with |L| < 1 (min), inf if none
    phase_crossover: float  # phase crossover [rad/s] giving gain_margin_db, nan if none
    lower_gain_margin_db: float  # 20 log10 |L| at phase crossovers with |L| > 1 (min), inf if none

    @property
    def crossover_hz(self) -> float:
        """Highest gain crossover [Hz]."""
        return self.crossover / (2.0 * math.pi)


def _refine(fun: Callable[[float], float], a: float, b: float) -> float:
    """brentq on a bracketing pair, falling back to the bracket midpoint."""
    try:
        fa, fb = fun(a), fun(b)
        if fa == 0.0:
            return a
        if fb == 0.0:
            return b
        if fa * fb > 0.0:
            return 0.5 * (a + b)
        return brentq(fun, a, b, xtol=1e-10, rtol=1e-10)
    except (ValueError, RuntimeError):
        return 0.5 * (a + b)


def margins(L: np.ndarray, w: np.ndarray = GRID_W, fun: Response | None = None) -> Margins:
    """Margins of the loop sampled as L on w; with ``fun`` every crossing is refined exactly."""
    L = np.asarray(L)
    mag = np.abs(L)
    lm = np.log(mag)
    gc = np.nonzero(np.sign(lm[:-1]) * np.sign(lm[1:]) < 0)[0]
    xs, pms = [], []
    for i in gc:
        if fun is not None:
            wx = _refine(lambda x: float(np.log(np.abs(fun(np.array([x]))[0]))), w[i], w[i + 1])
            lx = complex(fun(np.array([wx]))[0])
        else:
            t = lm[i] / (lm[i] - lm[i + 1])
            wx = float(np.exp(np.log(w[i]) + t * (np.log(w[i + 1]) - np.log(w[i]))))
            dph = np.angle(L[i + 1] / L[i])
            lx = np.exp(1j * (np.angle(L[i]) + t * dph))
        xs.append(float(wx))
        pms.append(float(wrap_deg(math.degrees(np.angle(lx)) + 180.0)))
    im = L.imag
    pc = np.nonzero((np.sign(im[:-1]) * np.sign(im[1:]) < 0) & (L.real[:-1] + L.real[1:] < 0))[0]
    gm, gm_w, lgm = math.inf, math.nan, math.inf
    for i in pc:
        if fun is not None:
            wx = _refine(lambda x: float(fun(np.array([x]))[0].imag), w[i], w[i + 1])
            mx = float(np.abs(fun(np.array([wx]))[0]))
        else:
            t = im[i] / (im[i] - im[i + 1])
            wx = float(w[i] + t * (w[i + 1] - w[i]))
            mx = float(np.exp(lm[i] + t * (lm[i + 1] - lm[i])))
        db = 20.0 * math.log10(mx)
        if db < 0.0:
            if -db < gm:
                gm, gm_w = -db, wx
        else:
            lgm = min(lgm, db)
    return Margins(
        crossover=max(xs) if xs else math.nan,
        crossovers=tuple(xs),
        phase_margin_deg=min(pms) if pms else math.inf,
        gain_margin_db=gm,
        phase_crossover=gm_w,
        lower_gain_margin_db=lgm,
    )


def first_crossing(y: np.ndarray, level: float, w: np.ndarray = GRID_W,
                   fun: Callable[[np.ndarray], np.ndarray] | None = None,
                   rising: bool = True) -> float:
    """First w where y crosses ``level`` (upward if ``rising``), refined with ``fun``; else nan."""
    d = (y - level) if rising else (level - y)
    idx = np.nonzero((d[:-1] < 0.0) & (d[1:] >= 0.0))[0]
    if d[0] >= 0.0:
        return float(w[0])
    if idx.size == 0:
        return math.nan
    i = int(idx[0])
    if fun is None:
        t = d[i] / (d[i] - d[i + 1])
        return float(w[i] + t * (w[i + 1] - w[i]))
    return _refine(lambda x: float(fun(np.array([x]))[0]) - level, w[i], w[i + 1])


def bandwidth_3db(T: np.ndarray, w: np.ndarray = GRID_W, fun: Response | None = None) -> float:
    """Closed-loop -3 dB bandwidth [rad/s]: first w where |T| falls below 1/sqrt(2)."""
    g = None if fun is None else (lambda x: np.abs(fun(x)))
    return first_crossing(np.abs(T), 1.0 / math.sqrt(2.0), w, g, rising=False)


def peak(y: np.ndarray, w: np.ndarray = GRID_W) -> tuple[float, float]:
    """(max of y, w at the max) on the grid, with a parabolic refinement in log w."""
    i = int(np.argmax(y))
    if 0 < i < len(y) - 1:
        x = np.log(w[i - 1:i + 2])
        c = np.polyfit(x, y[i - 1:i + 2], 2)
        if c[0] < 0.0:
            xm = -c[1] / (2.0 * c[0])
            if x[0] <= xm <= x[2]:
                return float(np.polyval(c, xm)), float(np.exp(xm))
    return float(y[i]), float(w[i])
