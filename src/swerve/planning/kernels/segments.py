"""Analytic segments (docs/paper.md): closed-form psi, y of a path table; the eq. (15) rows.

Frame (relative): t = 0 is the planning instant, s = 0 the ego front bumper at t = 0, y lateral
(left +). The ego front is at s = v t, its footprint centre at (v t - L/2, y(t)) with heading
psi(t) relative to the road (small-angle Frenet model of eq. 16, road curvature kappa):
psi' = v (rho - kappa), y' = v psi. The row layout is :mod:`.layout`'s.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swerve.planning.kernels.layout import C_A, C_B, C_C, C_D, C_PSI, C_T, C_W, C_Y


@njit(cache=True)
def seg_integrals(a, b, c, w, tau):
    """(int r, double int r) over [0, tau] for r = a sin(w t) + b cos(w t) + c (docs/paper.md)."""
    if w == 0.0:
        return c * tau, 0.5 * c * tau * tau
    s = math.sin(w * tau)
    co = math.cos(w * tau)
    iw = 1.0 / w
    i1 = (a * (1.0 - co) + b * s) * iw + c * tau
    i2 = a * (tau - s * iw) * iw + b * (1.0 - co) * iw * iw + 0.5 * c * tau * tau
    return i1, i2


@njit(cache=True)
def seg_r(a, b, c, w, tau):
    """Relative curvature of a segment at tau."""
    if w == 0.0:
        return c
    return a * math.sin(w * tau) + b * math.cos(w * tau) + c


@njit(cache=True)
def locate(segs, n, t):
    """Index of the segment holding t (the first one for t < 0, the tail past the end)."""
    for k in range(n - 1):
        if t < segs[k, C_T] + segs[k, C_D]:
            return k
    return n - 1


@njit(cache=True)
def state_at(segs, n, v, t):
    """(y, psi, r) of a path at time t, closed form (eq. 16, small angle)."""
    k = locate(segs, n, t)
    tau = t - segs[k, C_T]
    a = segs[k, C_A]
    b = segs[k, C_B]
    c = segs[k, C_C]
    w = segs[k, C_W]
    i1, i2 = seg_integrals(a, b, c, w, tau)
    psi_k = segs[k, C_PSI]
    return (segs[k, C_Y] + v * psi_k * tau + v * v * i2, psi_k + v * i1, seg_r(a, b, c, w, tau))


@njit(cache=True)
def eval_many(segs, n, v, ts, out):
    """Fill out[i] = (y, psi, r) at ts[i]."""
    for i in range(ts.shape[0]):
        y, p, r = state_at(segs, n, v, ts[i])
        out[i, 0] = y
        out[i, 1] = p
        out[i, 2] = r


@njit(cache=True)
def end_state(y0, psi0, r0, v, T, r1, r2, T12, T22):
    """(y, psi) at the end of the eq. (15) manoeuvre, first quarter rho0 -> rho1 (relative)."""
    # Closed form of the six segments (docs/paper.md): with P = psi / v, each segment adds I_k (the
    # integral of r) to P and v^2 (P_start D_k + J_k) to y; over a quarter wave sin = 1, cos = 0.
    # T5 carries -rho2 (docs/paper.md, misprint 1).
    q = 0.25 * T
    iw = T / (2.0 * math.pi)
    a1 = r1 - r0
    i1 = a1 * iw + r0 * q
    j1 = a1 * (q - iw) * iw + 0.5 * r0 * q * q
    i2 = r1 * T12
    j2 = 0.5 * r1 * T12 * T12
    i3 = r1 * iw
    j3 = r1 * iw * iw
    i4 = -r2 * iw
    j4 = -r2 * (q - iw) * iw
    i5 = -r2 * T22
    j5 = -0.5 * r2 * T22 * T22
    i6 = -r2 * iw
    j6 = -r2 * iw * iw
    p0 = psi0 / v
    d6 = q
    d5 = T22 + d6
    d4 = q + d5
    d3 = q + d4
    d2 = T12 + d3
    t_end = q + d2
    s = (p0 * t_end + i1 * d2 + i2 * d3 + i3 * d4 + i4 * d5 + i5 * d6
         + j1 + j2 + j3 + j4 + j5 + j6)
    return y0 + v * v * s, psi0 + v * (i1 + i2 + i3 + i4 + i5 + i6)


@njit(cache=True)
def _put(segs, k, t, d, a, b, c, w, psi, y):
    """Write row k of a segment table."""
    segs[k, C_T] = t
    segs[k, C_D] = d
    segs[k, C_A] = a
    segs[k, C_B] = b
    segs[k, C_C] = c
    segs[k, C_W] = w
    segs[k, C_PSI] = psi
    segs[k, C_Y] = y


@njit(cache=True)
def fill_maneuver(segs, n, t0, y0, psi0, r0, v, T, r1, r2, T12, T22):
    """Append T1..T6 of eq. (15) and the tail at t0; return the new row count."""
    w = 2.0 * math.pi / T
    q = 0.25 * T
    iw = 1.0 / w
    t = t0
    y = y0
    p = psi0
    for j in range(6):
        if j == 0:
            d, a, b, c, ww = q, r1 - r0, 0.0, r0, w
        elif j == 1:
            d, a, b, c, ww = T12, 0.0, 0.0, r1, 0.0
        elif j == 2:
            d, a, b, c, ww = q, 0.0, r1, 0.0, w
        elif j == 3:
            d, a, b, c, ww = q, -r2, 0.0, 0.0, w
        elif j == 4:
            d, a, b, c, ww = T22, 0.0, 0.0, -r2, 0.0
        else:
            d, a, b, c, ww = q, 0.0, -r2, 0.0, w
        _put(segs, n + j, t, d, a, b, c, ww, p, y)
        if ww > 0.0:  # quarter wave: sin = 1, cos = 0
            i1 = (a + b) * iw + c * q
            i2 = a * (q - iw) * iw + b * iw * iw + 0.5 * c * q * q
        else:
            i1 = c * d
            i2 = 0.5 * c * d * d
        y = y + v * p * d + v * v * i2
        p = p + v * i1
        t += d
    _put(segs, n + 6, t, np.inf, 0.0, 0.0, 0.0, 0.0, p, y)
    return n + 7
