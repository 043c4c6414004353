"""Uniform arc-length sampling: curvature integration and parametric-curve resampling.

Both return the five arrays ``(s, x, y, psi, kappa)`` of a
:class:`swerve.road.ReferencePath`, uniform in ``s`` with a step of at most ``ds``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numba import njit

# 8-point Gauss-Legendre rule on [0, 1]: exact for polynomials of degree 15.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W

Arrays = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
# r(u) -> (x, y, dx/du, dy/du, d2x/du2, d2y/du2), vectorised over u
CurveFn = Callable[[np.ndarray], tuple[np.ndarray, ...]]


def uniform_grid(s0: float, length: float, ds: float) -> np.ndarray:
    """Uniform grid on ``[s0, s0 + length]`` with the largest step count whose step is <= ds."""
    n = max(1, math.ceil(length / ds - 1e-9))
    return s0 + (length / n) * np.arange(n + 1, dtype=np.float64)


def _heading_pieces(s_k: np.ndarray, k_k: np.ndarray, psi0: float) -> np.ndarray:
    """Heading at each knot of a piecewise-linear curvature (exact trapezoid)."""
    inc = 0.5 * (k_k[1:] + k_k[:-1]) * np.diff(s_k)
    return psi0 + np.concatenate(([0.0], np.cumsum(inc)))


def _heading_at(s: np.ndarray, s_k: np.ndarray, k_k: np.ndarray, psi_k: np.ndarray,
                piece: np.ndarray) -> np.ndarray:
    """Exact heading (quadratic per piece) at ``s`` inside the given curvature pieces."""
    t = s - s_k[piece]
    h = s_k[piece + 1] - s_k[piece]
    slope = (k_k[piece + 1] - k_k[piece]) / np.where(h > 0.0, h, 1.0)
    return psi_k[piece] + k_k[piece] * t + 0.5 * slope * t * t


@njit(cache=True)
def _gl_steps(a, h, s_k, k_k, psi_k, piece):
    """(dx, dy) of each interval [a, a + h]: 8-point Gauss-Legendre of (cos, sin) of the exact
    heading of its curvature piece (:func:`_heading_at`'s arithmetic, numpy's pairwise order
    of the 8 terms)."""
    m = a.shape[0]
    dx = np.empty(m)
    dy = np.empty(m)
    c = np.empty(8)
    sn = np.empty(8)
    for i in range(m):
        p = piece[i]
        hp = s_k[p + 1] - s_k[p]
        slope = (k_k[p + 1] - k_k[p]) / (hp if hp > 0.0 else 1.0)
        for q in range(8):
            t = (a[i] + h[i] * _GL_X[q]) - s_k[p]
            ph = psi_k[p] + k_k[p] * t + 0.5 * slope * t * t
            c[q] = math.cos(ph) * _GL_W[q]
            sn[q] = math.sin(ph) * _GL_W[q]
        dx[i] = (((c[0] + c[1]) + (c[2] + c[3])) + ((c[4] + c[5]) + (c[6] + c[7]))) * h[i]
        dy[i] = (((sn[0] + sn[1]) + (sn[2] + sn[3])) + ((sn[4] + sn[5]) + (sn[6] + sn[7]))) * h[i]
    return dx, dy


def integrate_curvature(s_knots: np.ndarray, kappa_knots: np.ndarray, x0: float, y0: float,
                        psi0: float, ds: float) -> Arrays:
    """Sample a path with curvature piecewise linear between knots (heading exact, Gauss x, y).

    Knots must be non-decreasing; a repeated knot is a curvature step.
    """
    s = uniform_grid(s_knots[0], s_knots[-1] - s_knots[0], ds)
    s[-1] = s_knots[-1]
    psi_k = _heading_pieces(s_knots, kappa_knots, psi0)
    # integrate cos/sin(psi) on every interval between consecutive samples *and* knots, so that
    # the integrand is analytic on each interval (psi quadratic) and Gauss-Legendre converges
    br = np.union1d(s, s_knots)
    a, b = br[:-1], br[1:]
    h = b - a
    mid = 0.5 * (a + b)
    piece = np.clip(np.searchsorted(s_knots, mid, side="right") - 1, 0, len(s_knots) - 2)
    dx, dy = _gl_steps(a, h, np.asarray(s_knots, dtype=float),
                       np.asarray(kappa_knots, dtype=float), psi_k, piece)
    xb = x0 + np.concatenate(([0.0], np.cumsum(dx)))
    yb = y0 + np.concatenate(([0.0], np.cumsum(dy)))
    idx = np.searchsorted(br, s)
    piece_s = np.clip(np.searchsorted(s_knots, s, side="right") - 1, 0, len(s_knots) - 2)
    psi = _heading_at(s, s_knots, kappa_knots, psi_k, piece_s)
    kappa = np.interp(s, s_knots, kappa_knots)
    return s, xb[idx], yb[idx], psi, kappa


@njit(cache=True, inline="always")
def _pp2(c, x, xv):
    """A 2-column scipy ``PPoly`` at ``xv``: its interval (extrapolating with the end ones)
    and its power sum, in its order of arithmetic."""
    k, m = c.shape[0], c.shape[1]
    i = np.searchsorted(x, xv, side="right") - 1
    i = min(max(i, 0), m - 1)
    d = xv - x[i]
    r0 = 0.0
    r1 = 0.0
    z = 1.0
    for kp in range(k):
        r0 = r0 + c[k - kp - 1, i, 0] * z
        r1 = r1 + c[k - kp - 1, i, 1] * z
        if kp < k - 1:
            z *= d
    return r0, r1


@njit(cache=True)
def _gl_speed(c, x, a, h):
    """sum_q w_q |r'(a + h x_q)| h on each interval (8-point Gauss-Legendre, numpy's pairwise
    order) of the curve whose derivative is the 2-column PPoly (c, x): :func:`_speed` and its
    weighting, compiled."""
    n = a.shape[0]
    out = np.empty(n)
    w = np.empty(8)
    for r in range(n):
        for q in range(8):
            d0, d1 = _pp2(c, x, a[r] + h[r] * _GL_X[q])
            w[q] = math.hypot(d0, d1) * _GL_W[q]
        out[r] = (((w[0] + w[1]) + (w[2] + w[3])) + ((w[4] + w[5]) + (w[6] + w[7]))) * h[r]
    return out


@njit(cache=True)
def _pp_speed(c, x, u):
    """|r'(u)| of the curve whose derivative is the 2-column PPoly (c, x)."""
    out = np.empty(u.shape[0])
    for r in range(u.shape[0]):
        d0, d1 = _pp2(c, x, u[r])
        out[r] = math.hypot(d0, d1)
    return out


def _speed(fn: CurveFn, u: np.ndarray) -> np.ndarray:
    """|dr/du| at ``u``."""
    _, _, dx, dy, _, _ = fn(u)
    return np.hypot(dx, dy)


def resample_parametric(fn: CurveFn, u_breaks: np.ndarray, ds: float,
                        du_max: float, derivative=None) -> Arrays:
    """Resample a smooth plane curve r(u) uniformly in arc length (Gauss arc length + Newton).

    ``u_breaks`` are parameter values where r may be less smooth (spline knots); each interval
    between them is split into pieces no longer than ``du_max`` in ``u``. ``derivative``: r'
    as a 2-column scipy ``PPoly``'s ``(c, x)`` (a spline's), evaluated compiled (the same
    numbers as ``fn``'s), or None.
    """
    if derivative is None:
        def gl(a, h):
            return (_speed(fn, a[:, None] + h[:, None] * _GL_X[None, :]) * _GL_W).sum(
                axis=1) * h

        def speed(u):
            return _speed(fn, u)
    else:
        c1, x1 = (np.ascontiguousarray(z, dtype=np.float64) for z in derivative)

        def gl(a, h):
            return _gl_speed(c1, x1, a, h)

        def speed(u):
            return _pp_speed(c1, x1, u)
    # each interval [a, b) in n equal pieces, a + k (b - a) / n (np.linspace's values)
    a, b = u_breaks[:-1], u_breaks[1:]
    n = np.maximum(1, np.ceil((b - a) / du_max)).astype(np.int64)
    piece = np.repeat(np.arange(len(a)), n)
    k = np.arange(piece.shape[0]) - np.repeat(np.cumsum(n) - n, n)
    u = np.concatenate([k * ((b - a) / n)[piece] + a[piece], u_breaks[-1:]])
    h = np.diff(u)
    seg = gl(u[:-1], h)
    S = np.concatenate(([0.0], np.cumsum(seg)))
    s = uniform_grid(0.0, S[-1], ds)
    s[-1] = S[-1]
    j = np.clip(np.searchsorted(S, s, side="right") - 1, 0, len(h) - 1)
    uq = u[j] + (s - S[j]) / np.where(seg[j] > 0, seg[j], 1.0) * h[j]
    for _ in range(6):  # Newton on S(u) = s; quadratic convergence, 3 steps reach 1e-15
        span = uq - u[j]
        F = S[j] + gl(u[j], span) - s
        uq = uq - F / speed(uq)
        if np.max(np.abs(F)) < 1e-13 * max(1.0, S[-1]):
            break
    uq[0], uq[-1] = u[0], u[-1]
    x, y, dx, dy, ddx, ddy = fn(uq)
    v = np.hypot(dx, dy)
    psi = np.unwrap(np.arctan2(dy, dx))
    kappa = (dx * ddy - dy * ddx) / v**3
    return s, np.asarray(x, float), np.asarray(y, float), psi, kappa


def offset_samples(s: np.ndarray, kappa: np.ndarray, d: float, ds: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Parameter ``u`` (original arc length) of a uniform grid along the curve offset by ``d``.

    The offset curve has ds_o/du = 1 - d kappa(u); with kappa linear per segment s_o(u) is
    quadratic per segment and is inverted exactly. Returns ``(s_o, u)``.
    """
    g = 1.0 - d * kappa
    h = np.diff(s)
    So = np.concatenate(([0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * h)))
    s_o = uniform_grid(0.0, So[-1], ds)
    s_o[-1] = So[-1]
    j = np.clip(np.searchsorted(So, s_o, side="right") - 1, 0, len(h) - 1)
    r = s_o - So[j]
    g0 = g[j]
    g1 = (g[j + 1] - g[j]) / h[j]
    # solve g0 t + g1 t^2 / 2 = r for the root in [0, h] (stable form)
    disc = np.sqrt(np.maximum(g0 * g0 + 2.0 * g1 * r, 0.0))
    t = 2.0 * r / (g0 + disc)
    u = s[j] + t
    u[0], u[-1] = s[0], s[-1]
    return s_o, u
