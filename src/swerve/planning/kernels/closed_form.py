"""Closed-form solve of the eq. (15) manoeuvre (eq. 15-16): cases 1, 2 and 3.

The solver works in the side-normalised frame (a right manoeuvre is a mirrored left one):
unknowns rho1, rho2 (amplitudes of the two half waves of eq. 15) and T12, T22 (plateaus),
limits rho1 <= R1 = rho_max - kappa_n, rho2 <= R2 = rho_max + kappa_n.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swerve.planning.kernels.segments import end_state


@njit(cache=True)
def _quad_roots(f0, f1, f2, h, target):
    """Roots (ascending, nan if absent) of the quadratic through (0,f0),(h,f1),(2h,f2) = target."""
    A = (f2 - 2.0 * f1 + f0) / (2.0 * h * h)
    B = (4.0 * f1 - 3.0 * f0 - f2) / (2.0 * h)
    C = f0 - target
    scale = abs(B) * h + abs(C) + abs(A) * h * h
    if scale == 0.0:
        return 0.0, np.nan
    if abs(A) * h * h <= 1e-13 * scale:
        if B == 0.0:
            return np.nan, np.nan
        return -C / B, np.nan
    disc = B * B - 4.0 * A * C
    if disc < 0.0:
        if disc > -1e-12 * (B * B + abs(4.0 * A * C)):
            disc = 0.0
        else:
            return np.nan, np.nan
    sq = math.sqrt(disc)
    qq = -0.5 * (B + (sq if B >= 0.0 else -sq))
    x1 = qq / A
    x2 = C / qq if qq != 0.0 else x1
    if x1 <= x2:
        return x1, x2
    return x2, x1


@njit(cache=True)
def case3(y0, psi0, r0, v, T, y_lim):
    """Case 3 (no plateau): psi_end, y_end are affine in (rho1, rho2): a 2x2 linear solve."""
    y00, p00 = end_state(y0, psi0, r0, v, T, 0.0, 0.0, 0.0, 0.0)
    y10, p10 = end_state(y0, psi0, r0, v, T, 1.0, 0.0, 0.0, 0.0)
    y01, p01 = end_state(y0, psi0, r0, v, T, 0.0, 1.0, 0.0, 0.0)
    a11 = p10 - p00
    a12 = p01 - p00
    a21 = y10 - y00
    a22 = y01 - y00
    det = a11 * a22 - a12 * a21
    if det == 0.0:
        return np.nan, np.nan
    b1 = -p00
    b2 = y_lim - y00
    return (b1 * a22 - a12 * b2) / det, (a11 * b2 - a21 * b1) / det


@njit(cache=True)
def case1(y0, psi0, r0, v, T, y_lim, R1, R2):
    """Case 1 (both plateaus): rho1 = R1, rho2 = R2; heading fixes T22(T12); y_end quadratic."""
    if R1 <= 0.0 or R2 <= 0.0:
        return np.nan, np.nan
    _, p0 = end_state(y0, psi0, r0, v, T, R1, R2, 0.0, 0.0)
    # psi_end = p0 + v R1 T12 - v R2 T22 = 0
    f0, _ = end_state(y0, psi0, r0, v, T, R1, R2, 0.0, p0 / (v * R2))
    f1, _ = end_state(y0, psi0, r0, v, T, R1, R2, T, (p0 + v * R1 * T) / (v * R2))
    f2, _ = end_state(y0, psi0, r0, v, T, R1, R2, 2.0 * T, (p0 + 2.0 * v * R1 * T) / (v * R2))
    x1, x2 = _quad_roots(f0, f1, f2, T, y_lim)
    for x in (x1, x2):
        if x == x and x >= -1e-12 * T:
            x = max(x, 0.0)
            t22 = (p0 + v * R1 * x) / (v * R2)
            if t22 >= -1e-12 * T:
                return x, max(t22, 0.0)
    return np.nan, np.nan


@njit(cache=True)
def case2a(y0, psi0, r0, v, T, y_lim, R1, R2):
    """Case 2 with the first plateau: rho1 = R1, T22 = 0; unknowns (T12, rho2)."""
    if R1 <= 0.0:
        return np.nan, np.nan
    _, pa = end_state(y0, psi0, r0, v, T, R1, 0.0, 0.0, 0.0)
    _, pb = end_state(y0, psi0, r0, v, T, R1, 1.0, 0.0, 0.0)
    d = pb - pa  # d psi_end / d rho2 (= -v T/pi)
    f0, _ = end_state(y0, psi0, r0, v, T, R1, -pa / d, 0.0, 0.0)
    f1, _ = end_state(y0, psi0, r0, v, T, R1, -(pa + v * R1 * T) / d, T, 0.0)
    f2, _ = end_state(y0, psi0, r0, v, T, R1, -(pa + 2.0 * v * R1 * T) / d, 2.0 * T, 0.0)
    x1, x2 = _quad_roots(f0, f1, f2, T, y_lim)
    tol = 1e-12 * (abs(R1) + abs(R2))
    for x in (x1, x2):
        if x == x and x >= -1e-12 * T:
            x = max(x, 0.0)
            rho2 = -(pa + v * R1 * x) / d
            if -R1 - tol <= rho2 <= R2 + tol:
                return x, rho2
    return np.nan, np.nan


@njit(cache=True)
def case2b(y0, psi0, r0, v, T, y_lim, R1, R2):
    """Case 2 with the second plateau: rho2 = R2, T12 = 0; unknowns (rho1, T22)."""
    if R2 <= 0.0:
        return np.nan, np.nan
    _, pa = end_state(y0, psi0, r0, v, T, 0.0, R2, 0.0, 0.0)
    _, pb = end_state(y0, psi0, r0, v, T, 1.0, R2, 0.0, 0.0)
    d = pb - pa  # d psi_end / d rho1
    f0, _ = end_state(y0, psi0, r0, v, T, -pa / d, R2, 0.0, 0.0)
    f1, _ = end_state(y0, psi0, r0, v, T, -(pa - v * R2 * T) / d, R2, 0.0, T)
    f2, _ = end_state(y0, psi0, r0, v, T, -(pa - 2.0 * v * R2 * T) / d, R2, 0.0, 2.0 * T)
    x1, x2 = _quad_roots(f0, f1, f2, T, y_lim)
    tol = 1e-12 * (abs(R1) + abs(R2))
    for x in (x1, x2):
        if x == x and x >= -1e-12 * T:
            x = max(x, 0.0)
            rho1 = -(pa - v * R2 * x) / d
            if -R2 - tol <= rho1 <= R1 + tol:
                return rho1, x
    return np.nan, np.nan


@njit(cache=True)
def solve(y0, psi0, r0, v, T, y_lim, R1, R2, paper_order):
    """Closed-form eq. (15)-(16): (case, rho1, rho2, T12, T22); case 0 if infeasible."""
    # ``paper_order`` False: case 3, then 2, then 1 (the signs/limits of each solution decide);
    # True: the paper's order 1, 2, 3. Both give the same answer (tested).
    tol = 1e-12 * (abs(R1) + abs(R2))
    if paper_order:
        t12, t22 = case1(y0, psi0, r0, v, T, y_lim, R1, R2)
        if t12 == t12:
            return 1, R1, R2, t12, t22
        for variant in range(2):
            first_a = R2 >= R1  # the smaller limit saturates (paper)
            if (variant == 0) == first_a:
                t12, r2 = case2a(y0, psi0, r0, v, T, y_lim, R1, R2)
                if t12 == t12:
                    return 2, R1, r2, t12, 0.0
            else:
                r1, t22 = case2b(y0, psi0, r0, v, T, y_lim, R1, R2)
                if r1 == r1:
                    return 2, r1, R2, 0.0, t22
        r1, r2 = case3(y0, psi0, r0, v, T, y_lim)
        if r1 == r1 and -R2 - tol <= r1 <= R1 + tol and -R1 - tol <= r2 <= R2 + tol:
            return 3, r1, r2, 0.0, 0.0
        return 0, np.nan, np.nan, np.nan, np.nan
    r1, r2 = case3(y0, psi0, r0, v, T, y_lim)
    if r1 != r1:
        return 0, np.nan, np.nan, np.nan, np.nan
    if -R2 - tol <= r1 <= R1 + tol and -R1 - tol <= r2 <= R2 + tol:
        return 3, r1, r2, 0.0, 0.0
    if r1 < -R2 - tol or r2 < -R1 - tol:
        return 0, np.nan, np.nan, np.nan, np.nan
    first_a = R2 >= R1
    for variant in range(2):
        if (variant == 0) == first_a:
            t12, rr2 = case2a(y0, psi0, r0, v, T, y_lim, R1, R2)
            if t12 == t12:
                return 2, R1, rr2, t12, 0.0
        else:
            rr1, t22 = case2b(y0, psi0, r0, v, T, y_lim, R1, R2)
            if rr1 == rr1:
                return 2, rr1, R2, 0.0, t22
    t12, t22 = case1(y0, psi0, r0, v, T, y_lim, R1, R2)
    if t12 == t12:
        return 1, R1, R2, t12, t22
    return 0, np.nan, np.nan, np.nan, np.nan
