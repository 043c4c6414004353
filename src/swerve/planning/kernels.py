"""Numba kernels of the planner: eq. (12)-(18) and Algorithm 1 on plain float arrays.

Frame (relative): t = 0 is the planning instant, s = 0 the ego front bumper at t = 0, y lateral
(left +). The ego front is at s = v t, its footprint centre at (v t - L/2, y(t)) with heading
psi(t) relative to the road (small-angle Frenet model of eq. 16, road curvature kappa):
psi' = v (rho - kappa), y' = v psi.

A path is a table of segments, one row ``[t_k, D_k, a, b, c, w, psi_k, y_k]``: on
``tau = t - t_k in [0, D_k]`` the *relative* curvature is ``r = a sin(w tau) + b cos(w tau) + c``
(``w = 0``: constant ``c``), and psi, y follow in closed form (docs/paper.md). The last row is the
tail (``D = inf``). Every segment we build is monotone in r (quarter waves and plateaus).

The manoeuvre solver works in the side-normalised frame (a right manoeuvre is a mirrored left
one): unknowns rho1, rho2 (amplitudes of the two half waves of eq. 15) and T12, T22 (plateaus),
limits rho1 <= R1 = rho_max - kappa_n, rho2 <= R2 = rho_max + kappa_n.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

NCOL = 8
C_T, C_D, C_A, C_B, C_C, C_W, C_PSI, C_Y = range(NCOL)
MAXV = 12  # vertices of a collision polygon (swept octagon: <= 10)
PMETA = 8  # per polygon: n, valid, xmin, xmax, ymin, ymax, t_lo, t_hi
PIECE_S = 0.5  # initial station interval of the footprint test [s]
T_CAP = 60.0  # horizon of a collision window [s]
STACK = 256
G = 9.81
T_RATE_CAP = 30.0  # longest period [s] tried for a steerable quickest manoeuvre
SQ2M1 = math.sqrt(2.0) - 1.0

# ---------------------------------------------------------------- analytic segments (docs/paper.md)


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
def _prop(y, psi, v, a, b, c, w, d):
    i1, i2 = seg_integrals(a, b, c, w, d)
    return y + v * psi * d + v * v * i2, psi + v * i1


@njit(cache=True)
def _quarter(y, psi, v, a, b, c, w, q):
    """_prop over a quarter period (w q = pi/2: sin = 1, cos = 0 exactly)."""
    iw = 1.0 / w
    i1 = (a + b) * iw + c * q
    i2 = a * (q - iw) * iw + b * iw * iw + 0.5 * c * q * q
    return y + v * psi * q + v * v * i2, psi + v * i1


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


# ---------------------------------------------------------------- closed-form solve (eq. 15-16)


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


# ---------------------------------------------------------------- path properties


@njit(cache=True)
def psi_peak(segs, n, v):
    """max |psi| of a path over t >= 0 (segment ends and interior zeros of r), closed form."""
    pk = 0.0
    for k in range(n):
        t_k = segs[k, C_T]
        d = segs[k, C_D]
        pk = max(pk, abs(segs[k, C_PSI]))
        if k == n - 1 or not math.isfinite(d):
            break
        a = segs[k, C_A]
        b = segs[k, C_B]
        c = segs[k, C_C]
        w = segs[k, C_W]
        lo = max(0.0, -t_k)  # only t >= 0
        if w > 0.0:
            rr = math.hypot(a, b)
            if rr > 0.0 and abs(c) <= rr:
                phi = math.atan2(b, a)
                s0 = math.asin(-c / rr)
                for base in (s0 - phi, math.pi - s0 - phi):
                    for kk in range(-1, 2):
                        x = base + 2.0 * math.pi * kk
                        tau = x / w
                        if lo < tau < d:
                            i1, _ = seg_integrals(a, b, c, w, tau)
                            pk = max(pk, abs(segs[k, C_PSI] + v * i1))
        i1, _ = seg_integrals(a, b, c, w, d)
        pk = max(pk, abs(segs[k, C_PSI] + v * i1))
    return pk


@njit(cache=True)
def r_zeros(a, b, c, w, lo, d, out):
    """Zeros of r = a sin(w tau) + b cos(w tau) + c inside (lo, d), ascending; their count."""
    m = 0
    if w > 0.0:
        rr = math.hypot(a, b)
        if rr > 0.0 and abs(c) <= rr:
            phi = math.atan2(b, a)
            s0 = math.asin(-c / rr)
            for base in (s0 - phi, math.pi - s0 - phi):
                for kk in range(-1, 2):
                    tau = (base + 2.0 * math.pi * kk) / w
                    if lo < tau < d and m < out.shape[0]:
                        out[m] = tau
                        m += 1
    if m == 2 and out[1] < out[0]:
        out[0], out[1] = out[1], out[0]
    return m


@njit(cache=True)
def _psi_seg(segs, k, v, tau):
    i1, _ = seg_integrals(segs[k, C_A], segs[k, C_B], segs[k, C_C], segs[k, C_W], tau)
    return segs[k, C_PSI] + v * i1


@njit(cache=True)
def _y_seg(segs, k, v, tau):
    _, i2 = seg_integrals(segs[k, C_A], segs[k, C_B], segs[k, C_C], segs[k, C_W], tau)
    return segs[k, C_Y] + v * segs[k, C_PSI] * tau + v * v * i2


@njit(cache=True)
def _psi_zero(segs, k, v, a_, b_, pa):
    """Zero of psi in [a_, b_] of segment k (psi monotone there): safeguarded Newton."""
    # The zero of psi inside [a_, b_] of segment k, where psi is monotone and changes sign:
    # safeguarded Newton (psi' = v r is analytic), to 1e-13 s.
    x = 0.5 * (a_ + b_)
    for _ in range(50):
        px = _psi_seg(segs, k, v, x)
        if px == 0.0:
            return x
        if (px < 0.0) == (pa < 0.0):
            a_ = x
        else:
            b_ = x
        dp = v * seg_r(segs[k, C_A], segs[k, C_B], segs[k, C_C], segs[k, C_W], x)
        xn = x - px / dp if dp != 0.0 else 0.5 * (a_ + b_)
        if not (a_ < xn < b_):
            xn = 0.5 * (a_ + b_)
        if abs(xn - x) < 1e-13 or b_ - a_ < 1e-13:
            return xn
        x = xn
    return x


@njit(cache=True)
def envelope(segs, n, v, t_from, t_to):
    """(min y, max y, max |psi|) of a path over [t_from, t_to], closed form (no sampling)."""
    # Inside a segment r has at most two zeros (closed form): psi is extremal only there or at
    # the ends; between them psi is monotone, so y has at most one extremum, at the zero of psi
    # (bisection to 1e-12 s).
    ymin = np.inf
    ymax = -np.inf
    pmax = 0.0
    zs = np.empty(4)
    cuts = np.empty(6)
    for k in range(n):
        t_k = segs[k, C_T]
        if t_k > t_to:
            break
        d = segs[k, C_D]
        lo = max(0.0, t_from - t_k)
        hi = min(d, t_to - t_k)
        if lo > hi:
            continue
        nz = r_zeros(segs[k, C_A], segs[k, C_B], segs[k, C_C], segs[k, C_W], lo, hi, zs)
        nc = 0
        cuts[nc] = lo
        nc += 1
        for i in range(nz):
            cuts[nc] = zs[i]
            nc += 1
        cuts[nc] = hi
        nc += 1
        for i in range(nc):
            yy = _y_seg(segs, k, v, cuts[i])
            ymin = min(ymin, yy)
            ymax = max(ymax, yy)
            pmax = max(pmax, abs(_psi_seg(segs, k, v, cuts[i])))
        for i in range(nc - 1):
            a_ = cuts[i]
            b_ = cuts[i + 1]
            pa = _psi_seg(segs, k, v, a_)
            pb = _psi_seg(segs, k, v, b_)
            if pa * pb < 0.0 and abs(pa) > 1e-13 and abs(pb) > 1e-13:
                yy = _y_seg(segs, k, v, _psi_zero(segs, k, v, a_, b_, pa))
                ymin = min(ymin, yy)
                ymax = max(ymax, yy)
    return ymin, ymax, pmax


@njit(cache=True)
def psi_minmax(segs, n, v, t_from, t_to):
    """Signed (min psi, max psi) over [t_from, t_to]: segment ends and zeros of r."""
    pmin = np.inf
    pmax = -np.inf
    zs = np.empty(4)
    for k in range(n):
        t_k = segs[k, C_T]
        if t_k > t_to:
            break
        lo = max(0.0, t_from - t_k)
        hi = min(segs[k, C_D], t_to - t_k)
        if lo > hi:
            continue
        nz = r_zeros(segs[k, C_A], segs[k, C_B], segs[k, C_C], segs[k, C_W], lo, hi, zs)
        for i in range(nz + 2):
            tau = lo if i == 0 else (hi if i == 1 else zs[i - 2])
            p = _psi_seg(segs, k, v, tau)
            pmin = min(pmin, p)
            pmax = max(pmax, p)
    return pmin, pmax


@njit(cache=True)
def man_psi(segs, k0, v):
    """Signed (min psi, max psi) of the manoeuvre rows k0..k0+6 (T1..T6, tail), closed form."""
    # The zeros of r in T3, T4, T6 are at their ends; only T1 (rho0 -> rho1) may have one
    # inside, at sin(w tau) = -rho0 / (rho1 - rho0).
    pmin = np.inf
    pmax = -np.inf
    for k in range(k0, k0 + 7):
        p = segs[k, C_PSI]
        pmin = min(pmin, p)
        pmax = max(pmax, p)
    a = segs[k0, C_A]
    c = segs[k0, C_C]
    if a != 0.0:
        z = -c / a
        if 0.0 < z < 1.0:
            w = segs[k0, C_W]
            tau = math.asin(z) / w
            p = segs[k0, C_PSI] + v * (a * (1.0 - math.cos(w * tau)) / w + c * tau)
            pmin = min(pmin, p)
            pmax = max(pmax, p)
    return pmin, pmax


@njit(cache=True)
def y_range(segs, n, v, t_from):
    """(min y, max y) of a path over t >= t_from (the tail up to T_CAP later)."""
    ymin, ymax, _ = envelope(segs, n, v, t_from, t_from + T_CAP)
    return ymin, ymax


@njit(cache=True)
def r_ends(segs, n, out):
    """out[k] = (|r| at the start, |r| at the end) of every segment."""
    for k in range(n):
        a = segs[k, C_A]
        b = segs[k, C_B]
        c = segs[k, C_C]
        w = segs[k, C_W]
        out[k, 0] = abs(seg_r(a, b, c, w, 0.0))
        d = segs[k, C_D]
        out[k, 1] = abs(seg_r(a, b, c, w, d)) if math.isfinite(d) else abs(c)


@njit(cache=True)
def rel_peak(segs, n):
    """max |r| (relative curvature) over the path."""
    pk = 0.0
    for k in range(n):
        a = segs[k, C_A]
        b = segs[k, C_B]
        c = segs[k, C_C]
        w = segs[k, C_W]
        d = segs[k, C_D]
        pk = max(pk, abs(seg_r(a, b, c, w, 0.0)))
        if math.isfinite(d):
            pk = max(pk, abs(seg_r(a, b, c, w, d)))
    return pk


# ---------------------------------------------------------------- collision polygons (eq. 12-14)


@njit(cache=True)
def window(gap_g, Lg, v, vx, L_e, e, t_cap):
    """Times when the (grown) obstacle and the ego (extended by e fore and aft) overlap in s."""
    dv = v - vx
    lo_num = gap_g - e
    hi_num = gap_g + Lg + L_e + e
    if abs(dv) < 1e-9:
        if lo_num < 0.0 < hi_num:
            return 0.0, t_cap
        return np.nan, np.nan
    if dv > 0.0:
        t1 = lo_num / dv
        t2 = hi_num / dv
    else:
        t1 = hi_num / dv
        t2 = lo_num / dv
    t1 = max(t1, 0.0)
    t2 = min(t2, t_cap)
    if t2 <= t1:
        return np.nan, np.nan
    return t1, t2


@njit(cache=True)
def _octagon(x0, x1, y0, y1, g, px, py, o):
    c = g * SQ2M1
    px[o + 0] = x0 - c
    py[o + 0] = y0 - g
    px[o + 1] = x1 + c
    py[o + 1] = y0 - g
    px[o + 2] = x1 + g
    py[o + 2] = y0 - c
    px[o + 3] = x1 + g
    py[o + 3] = y1 + c
    px[o + 4] = x1 + c
    py[o + 4] = y1 + g
    px[o + 5] = x0 - c
    py[o + 5] = y1 + g
    px[o + 6] = x0 - g
    py[o + 6] = y1 + c
    px[o + 7] = x0 - g
    py[o + 7] = y0 - c


@njit(cache=True)
def _cross(ox, oy, ax, ay, bx, by):
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


@njit(cache=True)
def convex_hull(px, py, m, hx, hy):
    """Counter-clockwise convex hull (monotone chain, collinear points dropped); vertex count."""
    idx = np.empty(m, np.int64)
    for i in range(m):
        idx[i] = i
    for i in range(1, m):  # insertion sort by (x, y)
        j = i
        while j > 0:
            a = idx[j - 1]
            b = idx[j]
            if px[a] > px[b] or (px[a] == px[b] and py[a] > py[b]):
                idx[j - 1] = b
                idx[j] = a
                j -= 1
            else:
                break
    k = 0
    for ii in range(m):
        i = idx[ii]
        while k >= 2 and _cross(hx[k - 2], hy[k - 2], hx[k - 1], hy[k - 1], px[i], py[i]) <= 0.0:
            k -= 1
        hx[k] = px[i]
        hy[k] = py[i]
        k += 1
    lower = k + 1
    for ii in range(m - 2, -1, -1):
        i = idx[ii]
        while k >= lower and _cross(hx[k - 2], hy[k - 2], hx[k - 1], hy[k - 1],
                                    px[i], py[i]) <= 0.0:
            k -= 1
        hx[k] = px[i]
        hy[k] = py[i]
        k += 1
    return k - 1 if k > 1 else k


@njit(cache=True)
def swept_octagon(x0, x1, y0, y1, g, dx, dy, hx, hy):
    """Vertices (ccw) of the octagon around [x0,x1]x[y0,y1] grown by g, swept along (dx, dy)."""
    # The octagon circumscribes the box grown by a disc of radius g (chamfers tangent to the
    # corner arcs), so a shape outside it is at least g from the box. The sweep is the Minkowski
    # sum with the segment [0, d] (= the convex hull of the octagon at both ends), built by
    # merging the edge directions by angle: no sorting of points, at most 10 vertices.
    c = g * SQ2M1
    ea = np.empty(10)
    ex = np.empty(10)
    ey = np.empty(10)
    eid = np.empty(10, np.int64)
    ch = (g - c) * math.sqrt(2.0)
    lens = (x1 - x0 + 2.0 * c, ch, y1 - y0 + 2.0 * c, ch)
    m = 0
    step = math.sqrt(0.5)
    for k in range(8):
        ln = lens[k % 4]
        ca = (1.0, step, 0.0, -step, -1.0, -step, 0.0, step)[k]
        sa = (0.0, step, 1.0, step, 0.0, -step, -1.0, -step)[k]
        ea[m] = k * 0.25 * math.pi
        ex[m] = ln * ca
        ey[m] = ln * sa
        eid[m] = k
        m += 1
    if math.hypot(dx, dy) > 1e-12:
        th = math.atan2(dy, dx)
        if th < 0.0:
            th += 2.0 * math.pi
        th2 = th + math.pi
        if th2 >= 2.0 * math.pi:
            th2 -= 2.0 * math.pi
        ea[m] = th
        ex[m] = dx
        ey[m] = dy
        eid[m] = 8
        ea[m + 1] = th2
        ex[m + 1] = -dx
        ey[m + 1] = -dy
        eid[m + 1] = 9
        m += 2
        for i in range(1, m):  # insertion sort by angle (nearly sorted)
            j = i
            while j > 0 and ea[j - 1] > ea[j]:
                ea[j - 1], ea[j] = ea[j], ea[j - 1]
                ex[j - 1], ex[j] = ex[j], ex[j - 1]
                ey[j - 1], ey[j] = ey[j], ey[j - 1]
                eid[j - 1], eid[j] = eid[j], eid[j - 1]
                j -= 1
    # start vertex: the sweep offset runs 0 -> d -> 0 (or d -> 0 -> d) along the walk; the
    # octagon's bottom edge starts at its corner (x0 - c, y0 - g) plus the offset there
    plus_first = True
    for i in range(m):
        if eid[i] == 8:
            break
        if eid[i] == 9:
            plus_first = False
            break
    ox = 0.0 if plus_first else dx
    oy = 0.0 if plus_first else dy
    px = x0 - c
    py = y0 - g
    for i in range(m):
        if eid[i] == 0:
            break
        if eid[i] == 8:
            ox += dx
            oy += dy
        elif eid[i] == 9:
            ox -= dx
            oy -= dy
        px -= ex[i]
        py -= ey[i]
    px += ox
    py += oy
    n = 0
    for i in range(m):
        if abs(ex[i]) + abs(ey[i]) <= 1e-12:
            continue
        hx[n] = px
        hy[n] = py
        n += 1
        px += ex[i]
        py += ey[i]
    return n


@njit(cache=True)
def build_poly(obs_row, ys, v, L_e, e, t_cap, P, meta, j):
    """Collision polygon j: the obstacle bbox grown by ys (octagon), swept over its window."""
    # ``obs_row`` = (gap to bbox rear, L_bb, W_bb, y centre, v_x, v_y). The window is that of the
    # grown obstacle against the ego extended by ``e`` fore and aft, so the obstacle stays inside
    # the polygon whenever the rotated ego footprint can overlap it longitudinally.
    gap = obs_row[0]
    L = obs_row[1]
    Wd = obs_row[2]
    y = obs_row[3]
    vx = obs_row[4]
    vy = obs_row[5]
    # an obstacle behind the ego car that is not faster has no window (t2 <= 0); one coming
    # from behind, or alongside, has one like any other
    t1, t2 = window(gap - ys, L + 2.0 * ys, v, vx, L_e, e, t_cap)
    if t1 != t1:
        meta[j, 1] = 0.0
        return
    hx = np.empty(12)
    hy = np.empty(12)
    x0 = gap + vx * t1
    yc = y + vy * t1
    nh = swept_octagon(x0, x0 + L, yc - 0.5 * Wd, yc + 0.5 * Wd, ys, vx * (t2 - t1),
                       vy * (t2 - t1), hx, hy)
    xmin = np.inf
    xmax = -np.inf
    ymin = np.inf
    ymax = -np.inf
    for i in range(nh):
        P[j, i, 0] = hx[i]
        P[j, i, 1] = hy[i]
        xmin = min(xmin, hx[i])
        xmax = max(xmax, hx[i])
        ymin = min(ymin, hy[i])
        ymax = max(ymax, hy[i])
    for i in range(nh):
        i2 = (i + 1) % nh
        dx = hx[i2] - hx[i]
        dy = hy[i2] - hy[i]
        ln = math.hypot(dx, dy)
        nx = dy / ln
        ny = -dx / ln
        P[j, i, 2] = nx
        P[j, i, 3] = ny
        mx = -np.inf
        mn = np.inf
        for q in range(nh):
            pr = hx[q] * nx + hy[q] * ny
            mx = max(mx, pr)
            mn = min(mn, pr)
        P[j, i, 4] = mx
        P[j, i, 5] = mn
    meta[j, 0] = nh
    meta[j, 1] = 1.0
    meta[j, 2] = xmin
    meta[j, 3] = xmax
    meta[j, 4] = ymin
    meta[j, 5] = ymax
    meta[j, 6] = t1
    meta[j, 7] = t2


@njit(cache=True)
def rect_hits_poly(cx, cy, ux, uy, hl, hw, P, meta, j):
    """Separating-axis test: does the oriented rectangle overlap polygon j (touching: no)?"""
    ex = hl * abs(ux) + hw * abs(uy)
    ey = hl * abs(uy) + hw * abs(ux)
    if cx + ex <= meta[j, 2] or cx - ex >= meta[j, 3]:
        return False
    if cy + ey <= meta[j, 4] or cy - ey >= meta[j, 5]:
        return False
    nh = int(meta[j, 0])
    for i in range(nh):
        nx = P[j, i, 2]
        ny = P[j, i, 3]
        c = cx * nx + cy * ny
        r = hl * abs(ux * nx + uy * ny) + hw * abs(ux * ny - uy * nx)
        if c - r >= P[j, i, 4] or c + r <= P[j, i, 5]:
            return False
    for ax in range(2):
        if ax == 0:
            nx = ux
            ny = uy
            h = hl
        else:
            nx = -uy
            ny = ux
            h = hw
        c = cx * nx + cy * ny
        mn = np.inf
        mx = -np.inf
        for i in range(nh):
            pr = P[j, i, 0] * nx + P[j, i, 1] * ny
            mn = min(mn, pr)
            mx = max(mx, pr)
        if c - h >= mx or c + h <= mn:
            return False
    return True


@njit(cache=True)
def _band(segs, n, v, t1, t2, t_mono, pm_loc):
    """(min y, max y, max |psi|) over [t1, t2]: end values where y is monotone (t >= t_mono)."""
    if t1 >= t_mono:
        y1, _, _ = state_at(segs, n, v, t1)
        y2, _, _ = state_at(segs, n, v, t2)
        # the heading bound over [t1, t2] itself (closed form), not only the caller's cap:
        # with the cap alone a path judged in its mirrored frame (psi >= 0, the monotone
        # shortcut) was judged more harshly than in its own (no shortcut, exact envelope)
        pmin, pmax = psi_minmax(segs, n, v, t1, t2)
        return min(y1, y2), max(y1, y2), min(pm_loc, max(abs(pmin), abs(pmax)))
    return envelope(segs, n, v, t1, t2)


@njit(cache=True)
def path_clear(segs, n, v, L_e, W_e, tol, P, meta, K, t_mono, psi_pk):
    """:func:`path_clear_w` with its own work arrays."""
    rend = np.empty((n, 2))
    r_ends(segs, n, rend)
    return path_clear_w(segs, n, v, L_e, W_e, tol, P, meta, K, t_mono, psi_pk, rend,
                        np.empty((STACK, 2)))


@njit(cache=True)
def man_r_ends(segs, k0, rend):
    """rend rows of the manoeuvre (T1..T6, tail at k0..k0+6) from its amplitudes, no trig."""
    r0 = abs(segs[k0, C_C])
    r1 = abs(segs[k0 + 1, C_C])
    r2 = abs(segs[k0 + 4, C_C])
    vals = ((r0, r1), (r1, r1), (r1, 0.0), (0.0, r2), (r2, r2), (r2, 0.0), (0.0, 0.0))
    for i in range(7):
        rend[k0 + i, 0] = vals[i][0]
        rend[k0 + i, 1] = vals[i][1]


@njit(cache=True)
def path_clear_w(segs, n, v, L_e, W_e, tol, P, meta, K, t_mono, psi_pk, rend, stack):
    """True if the ego footprint along the path clears every valid polygon (sound test)."""
    # Each station interval [t1, t2] is covered by the footprint at its midpoint, lengthened along
    # its heading by the motion and widened by a bound on the rotation and the curvature of the
    # path over the interval (so a pass is a pass in continuous time); an interval that touches a
    # polygon is then tested by the exact lateral band of the footprint over it, and halved until
    # the widening is below ``tol``, where a touch is a collision. ``t_mono``: y is nondecreasing
    # (psi >= 0) from then on; ``psi_pk``: max |psi| of the path; ``rend`` = :func:`r_ends`.
    for k in range(K):
        if meta[k, 1] == 0.0:
            continue
        ta = meta[k, 6]
        tb = meta[k, 7]
        ymn, ymx, pm = _band(segs, n, v, ta, tb, t_mono, psi_pk)
        half = 0.5 * W_e + 0.5 * L_e * math.sin(min(pm, 0.5 * math.pi))
        if ymn - half >= meta[k, 5] or ymx + half <= meta[k, 4]:
            continue
        # initial intervals: the window cut at segment ends, pieces of <= PIECE_S inside each
        # curved segment, one piece over the straight tail
        sp = 0
        for q in range(n - 1, -1, -1):
            s0 = max(segs[q, C_T], ta)
            s1 = min(segs[q, C_T] + segs[q, C_D], tb)
            if s1 <= s0:
                continue
            straight = rend[q, 0] == 0.0 and rend[q, 1] == 0.0
            m = 1 if straight else max(1, min(int(math.ceil((s1 - s0) / PIECE_S)), 64))
            if sp + m > STACK - 64:
                m = max(1, STACK - 64 - sp)
            piece = (s1 - s0) / m
            for jp in range(m - 1, -1, -1):
                stack[sp, 0] = s0 + jp * piece
                stack[sp, 1] = s0 + (jp + 1) * piece if jp < m - 1 else s1
                sp += 1
        while sp > 0:
            sp -= 1
            t1 = stack[sp, 0]
            t2 = stack[sp, 1]
            h = 0.5 * (t2 - t1)
            tm = t1 + h
            y, psi, _ = state_at(segs, n, v, tm)
            rl = 0.0
            for q in range(n):
                s0 = segs[q, C_T]
                if s0 > t2:
                    break
                if s0 + segs[q, C_D] >= t1:
                    rl = max(rl, max(rend[q, 0], rend[q, 1]))
            vrh = v * rl * h
            pm = min(abs(psi) + vrh, psi_pk)
            dlat = (v * h * pm * pm * pm / 3.0 + 0.5 * v * v * rl * h * h
                    + 0.5 * L_e * vrh + 0.25 * W_e * vrh * vrh)
            dlon = (v * h * (1.0 + pm * pm) + 0.5 * v * v * rl * h * h
                    + 0.25 * L_e * vrh * vrh + 0.5 * W_e * vrh)
            cx = v * tm - 0.5 * L_e
            if rect_hits_poly(cx, y, math.cos(psi), math.sin(psi), 0.5 * L_e + dlon,
                              0.5 * W_e + dlat, P, meta, k):
                ymn, ymx, pb = _band(segs, n, v, t1, t2, t_mono, pm)
                half = 0.5 * W_e + 0.5 * L_e * math.sin(min(pb, 0.5 * math.pi))
                if ymn - half >= meta[k, 5] or ymx + half <= meta[k, 4]:
                    continue
                if dlat <= tol or h < 1e-6 or sp + 2 > STACK:
                    return False
                stack[sp, 0] = tm
                stack[sp, 1] = t2
                stack[sp + 1, 0] = t1
                stack[sp + 1, 1] = tm
                sp += 2
    return True


@njit(cache=True)
def path_props(segs, n, v):
    """(max |psi|, t_mono) of a whole path: t_mono = 0 if psi >= 0 throughout, else inf."""
    # (max |psi|, t_mono) of a whole path (t >= 0): t_mono = 0 if psi >= 0 throughout, else
    # inf (no monotone shortcut).
    pmin, pmax = psi_minmax(segs, n, v, 0.0, segs[n - 1, C_T])
    pmin = min(pmin, segs[n - 1, C_PSI])
    pmax = max(pmax, segs[n - 1, C_PSI])
    return max(abs(pmin), abs(pmax)), 0.0 if pmin >= -1e-15 else np.inf


@njit(cache=True)
def e_of_psi(W_e, psi_pk):
    """How far the rotated footprint reaches beyond the front (and rear) bumper stations."""
    return 0.5 * W_e * math.sin(min(psi_pk, 0.5 * math.pi))


@njit(cache=True)
def check_path(segs, n, v, L_e, W_e, ys, tol, obs, K):
    """Polygons for e from the path's own heading peak, then :func:`path_clear`."""
    pk, t_mono = path_props(segs, n, v)
    e = e_of_psi(W_e, pk)
    P = np.empty((max(K, 1), MAXV, 6))
    meta = np.zeros((max(K, 1), PMETA))
    for j in range(K):
        build_poly(obs[j], ys, v, L_e, e, T_CAP, P, meta, j)
    return path_clear(segs, n, v, L_e, W_e, tol, P, meta, K, t_mono, pk)


# ---------------------------------------------------------------- Algorithm 1 (one side)

O_FOUND, O_T, O_Y, O_CASE, O_R1, O_R2, O_T12, O_T22, O_NIT, O_PSI = range(10)
O_XCASE, O_XR1, O_XR2, O_XT12, O_XT22, O_XCLEAR, O_XPSI, O_XT, O_XY = range(10, 19)
O_YSH, O_NSEQ = 19, 20
SIDE_OUT = 24


@njit(cache=True)
def man_rho_rate(segs, k0, nr):
    """Largest |d rho / dt| [1/(m s)] on rows k0..nr-1: w sqrt(a^2 + b^2) per sinusoid row."""
    # On an eq. (15) manoeuvre this is (2 pi / T) max(|rho1 - rho0|, rho1, rho2): each quarter
    # wave reaches its amplitude's rate at one end.
    m = 0.0
    for k in range(k0, nr):
        if segs[k, C_W] > 0.0 and segs[k, C_D] > 0.0:
            m = max(m, segs[k, C_W] * math.hypot(segs[k, C_A], segs[k, C_B]))
    return m


@njit(cache=True)
def _steerable(segs, n_pre, nr, case, rate_max):
    """A solved candidate (case != 0) whose curvature rate fits rate_max."""
    return case != 0 and man_rho_rate(segs, n_pre, nr) <= rate_max * (1.0 + 1e-9)


@njit(cache=True)
def _cand(pre, n_pre, t0, y0, psi0, r0, v, T, y_lim, R1, R2, segs):
    """Solve one candidate and fill its path; (case, r1, r2, T12, T22, n_rows)."""
    case, r1, r2, t12, t22 = solve(y0, psi0, r0, v, T, y_lim, R1, R2, False)
    if case == 0:
        return 0, r1, r2, t12, t22, 0
    for k in range(n_pre):
        for c in range(NCOL):
            segs[k, c] = pre[k, c]
    nr = fill_maneuver(segs, n_pre, t0, y0, psi0, r0, v, T, r1, r2, t12, t22)
    return case, r1, r2, t12, t22, nr


@njit(cache=True)
def in_road(segs, nr, v, t0, y_lo, y_hi):
    """Does the centre line stay within [y_lo, y_hi] (to 1e-9 m) from t0 on?"""
    ymin, ymax = y_range(segs, nr, v, t0)
    return ymin >= y_lo - 1e-9 and ymax <= y_hi + 1e-9


@njit(cache=True)
def man_t_mono(segs, k0, v, pre_pmin, t_pmin):
    """Time after which psi >= 0 (y nondecreasing) on an eq. (15) manoeuvre, or inf."""
    # Time from which psi >= 0 for good (y nondecreasing) on a manoeuvre with rho1, rho2 >= 0,
    # or inf. psi falls (if rho0 < 0) then rises through T1..T3 and falls to exactly 0 over
    # T4..T6, so it has at most one upward zero, found in its segment (Newton).
    if segs[k0 + 1, C_C] < 0.0 or segs[k0 + 4, C_C] > 0.0:
        return np.inf
    if segs[k0 + 3, C_PSI] < 0.0:  # the heading peak (end of T3) is negative
        return np.inf
    pmin, _ = man_psi(segs, k0, v)
    if pmin >= -1e-15:
        return 0.0 if pre_pmin >= -1e-15 else t_pmin
    for k in range(k0 + 2, k0 - 1, -1):  # T3, T2, T1: the last segment starting below zero
        if segs[k, C_PSI] < 0.0 or k == k0:
            d = segs[k, C_D]
            a_ = 0.0
            if k == k0:  # start after T1's minimum of psi
                a = segs[k0, C_A]
                c = segs[k0, C_C]
                if a != 0.0 and 0.0 < -c / a < 1.0:
                    a_ = math.asin(-c / a) / segs[k0, C_W]
            pa = _psi_seg(segs, k, v, a_)
            pb = _psi_seg(segs, k, v, d)
            if pb <= 0.0:
                return segs[k, C_T] + d
            if pa >= 0.0:
                return segs[k, C_T] + a_
            return segs[k, C_T] + _psi_zero(segs, k, v, a_, d, pa)
    return np.inf


@njit(cache=True)
def _judge(segs, nr, n_pre, v, t0, y_lo, y_hi, pre_pmin, pre_pmax):
    """(inside the road, max |psi|, t_mono) of a candidate, mostly from its row table."""
    pmin, pmax = man_psi(segs, n_pre, v)
    t_mono = man_t_mono(segs, n_pre, v, pre_pmin, t0)
    y_a = segs[n_pre, C_Y]
    y_b = segs[n_pre + 6, C_Y]
    if pmin >= -1e-15:  # y nondecreasing after t0
        lo = y_a
        hi = y_b
    elif pmax <= 1e-15:
        lo = y_b
        hi = y_a
    elif segs[n_pre, C_PSI] <= 0.0 and t_mono < np.inf:
        # psi <= 0 until its one upward zero, >= 0 after it: y falls, then rises to y_lim
        lo, _, _ = state_at(segs, nr, v, t_mono)
        hi = max(y_a, y_b)
    else:
        lo, hi = y_range(segs, nr, v, t0)
    ok = lo >= y_lo - 1e-9 and hi <= y_hi + 1e-9
    pk = max(max(abs(pre_pmin), abs(pre_pmax)), max(abs(pmin), abs(pmax)))
    return ok, pk, t_mono


@njit(cache=True)
def _cand_ok(pre, n_pre, t0, y0, psi0, r0, v, T, y_lim, R1, R2, segs, obs, K, ys, L_e, W_e,
             tol, P, meta, psi_cap, Pt, mt, y_lo, y_hi, pre_pmin, pre_pmax, rend, stack,
             rate_max):
    """Is candidate (T, y_lim) solvable, steerable, inside the road and collision free?"""
    # ``rend`` holds :func:`r_ends` of the prefix rows; ``stack`` is work space; ``rate_max``
    # bounds the manoeuvre's curvature rate (the steering rate limit; inf: none).
    case, r1, r2, t12, t22, nr = _cand(pre, n_pre, t0, y0, psi0, r0, v, T, y_lim, R1, R2, segs)
    if not _steerable(segs, n_pre, nr, case, rate_max):
        return False
    ok, pk, t_mono = _judge(segs, nr, n_pre, v, t0, y_lo, y_hi, pre_pmin, pre_pmax)
    if not ok:
        return False
    man_r_ends(segs, n_pre, rend)
    if pk <= psi_cap:
        return path_clear_w(segs, nr, v, L_e, W_e, tol, P, meta, K, t_mono, pk, rend, stack)
    e = e_of_psi(W_e, pk)  # heading beyond the extreme's: its own (larger) windows
    for j in range(K):
        build_poly(obs[j], ys, v, L_e, e, T_CAP, Pt, mt, j)
    return path_clear_w(segs, nr, v, L_e, W_e, tol, Pt, mt, K, t_mono, pk, rend, stack)


@njit(cache=True)
def quickest_steerable(pre, n_pre, t0, y0, psi0, r0, v, T_min, y_lim, R1, R2, rate_max, segs):
    """Shortest period T >= T_min (to 1 ms) whose manoeuvre to y_lim keeps its curvature rate
    within rate_max, or nan (none up to T_RATE_CAP)."""
    case, r1, r2, t12, t22, nr = _cand(pre, n_pre, t0, y0, psi0, r0, v, T_min, y_lim, R1, R2,
                                       segs)
    if case == 0 or _steerable(segs, n_pre, nr, case, rate_max):
        return T_min
    lo = T_min
    hi = T_min
    found = False
    while hi < T_RATE_CAP:
        hi = min(hi * 1.25, T_RATE_CAP)
        case, r1, r2, t12, t22, nr = _cand(pre, n_pre, t0, y0, psi0, r0, v, hi, y_lim, R1,
                                           R2, segs)
        if _steerable(segs, n_pre, nr, case, rate_max):
            found = True
            break
        lo = hi
    if not found:
        return np.nan
    while hi - lo > 1e-3:
        mid = 0.5 * (lo + hi)
        case, r1, r2, t12, t22, nr = _cand(pre, n_pre, t0, y0, psi0, r0, v, mid, y_lim, R1,
                                           R2, segs)
        if _steerable(segs, n_pre, nr, case, rate_max):
            hi = mid
        else:
            lo = mid
    return hi


@njit(cache=True)
def algorithm1(pre, n_pre, t0, y0, psi0, r0, v, R1, R2, T_min, T_step, T_hi, y_road, y_sh,
               y_step, n_max, obs, K, ys, L_e, W_e, tol, search, y_lo, y_hi, out, rate_max):
    """Algorithm 1 (side-normalised): shrink y_lim towards y_sh, then lengthen T_c."""
    # Candidates c_j: (y_road - j y_step, T_min) while the shift stays above y_sh, then
    # (y_K, T_min + m T_step) while T_c < T_hi = s_c,start / v; at most n_max. The candidate just
    # computed is the one tested (docs/paper.md, misprint 3); the answer is the last candidate
    # of the collision-free prefix. ``search`` 0: linear (the paper); 1: bisection for the end
    # of that prefix (the same answer where the test is monotone along the sequence).
    for i in range(SIDE_OUT):
        out[i] = np.nan
    out[O_FOUND] = 0.0
    out[O_YSH] = y_sh
    segs = np.empty((n_pre + 7, NCOL))
    Km = max(K, 1)
    P = np.empty((Km, MAXV, 6))
    meta = np.zeros((Km, PMETA))
    Pt = np.empty((Km, MAXV, 6))
    mt = np.zeros((Km, PMETA))
    rend = np.empty((n_pre + 7, 2))
    r_ends(pre, n_pre, rend)
    stack = np.empty((STACK, 2))
    pre_pmin, pre_pmax = psi_minmax(pre, n_pre, v, 0.0, t0)
    pre_pmin = min(pre_pmin, psi0)
    pre_pmax = max(pre_pmax, psi0)
    # the extreme manoeuvre (c_0): quickest to the road limit, and no faster than the steering
    # follows (``rate_max``: its period grows from T_min until its curvature rate fits)
    if rate_max < np.inf:
        T_min = quickest_steerable(pre, n_pre, t0, y0, psi0, r0, v, T_min, y_road, R1, R2,
                                   rate_max, segs)
        if T_min != T_min:  # no period up to T_RATE_CAP: this side has no manoeuvre
            out[O_XCASE] = 0.0
            out[O_XCLEAR] = 0.0
            out[O_NIT] = 1.0
            return
    case, r1, r2, t12, t22, nr = _cand(pre, n_pre, t0, y0, psi0, r0, v, T_min, y_road, R1, R2,
                                       segs)
    out[O_XCASE] = case
    out[O_XT] = T_min
    out[O_XY] = y_road
    out[O_NIT] = 1.0
    if case == 0:
        out[O_XCLEAR] = 0.0
        return
    out[O_XR1] = r1
    out[O_XR2] = r2
    out[O_XT12] = t12
    out[O_XT22] = t22
    ok0, psi_cap, t_mono = _judge(segs, nr, n_pre, v, t0, y_lo, y_hi, pre_pmin, pre_pmax)
    out[O_XPSI] = psi_cap
    e = e_of_psi(W_e, psi_cap)
    for j in range(K):
        build_poly(obs[j], ys, v, L_e, e, T_CAP, P, meta, j)
    man_r_ends(segs, n_pre, rend)
    ok0 = ok0 and path_clear_w(segs, nr, v, L_e, W_e, tol, P, meta, K, t_mono, psi_cap, rend,
                               stack)
    out[O_XCLEAR] = 1.0 if ok0 else 0.0
    if not ok0:
        return
    # the candidate sequence (y and T from integer multiples: no accumulated rounding)
    kk = 0
    while kk < n_max and y_road - (kk + 1) * y_step > y_sh:
        kk += 1
    mm = 0
    while mm < n_max and T_min + (mm + 1) * T_step < T_hi:
        mm += 1
    nseq = min(n_max, kk + 1 + mm)
    out[O_NSEQ] = nseq
    n_it = 1
    best = 0
    if search == 0:
        for j in range(1, nseq):
            yj = y_road - min(j, kk) * y_step
            Tj = T_min + max(0, j - kk) * T_step
            n_it += 1
            if _cand_ok(pre, n_pre, t0, y0, psi0, r0, v, Tj, yj, R1, R2, segs, obs, K, ys, L_e,
                        W_e, tol, P, meta, psi_cap, Pt, mt, y_lo, y_hi, pre_pmin, pre_pmax,
                        rend, stack, rate_max):
                best = j
            else:
                break
    else:
        lo = 0
        hi = nseq  # first index known (or assumed) to fail
        if nseq > 1:
            j = nseq - 1
            yj = y_road - min(j, kk) * y_step
            Tj = T_min + max(0, j - kk) * T_step
            n_it += 1
            if _cand_ok(pre, n_pre, t0, y0, psi0, r0, v, Tj, yj, R1, R2, segs, obs, K, ys, L_e,
                        W_e, tol, P, meta, psi_cap, Pt, mt, y_lo, y_hi, pre_pmin, pre_pmax,
                        rend, stack, rate_max):
                lo = j
            else:
                hi = j
        while hi - lo > 1:
            j = (lo + hi) // 2
            yj = y_road - min(j, kk) * y_step
            Tj = T_min + max(0, j - kk) * T_step
            n_it += 1
            if _cand_ok(pre, n_pre, t0, y0, psi0, r0, v, Tj, yj, R1, R2, segs, obs, K, ys, L_e,
                        W_e, tol, P, meta, psi_cap, Pt, mt, y_lo, y_hi, pre_pmin, pre_pmax,
                        rend, stack, rate_max):
                lo = j
            else:
                hi = j
        best = lo
    yb = y_road - min(best, kk) * y_step
    Tb = T_min + max(0, best - kk) * T_step
    case, r1, r2, t12, t22, nr = _cand(pre, n_pre, t0, y0, psi0, r0, v, Tb, yb, R1, R2, segs)
    out[O_FOUND] = 1.0
    out[O_T] = Tb
    out[O_Y] = yb
    out[O_CASE] = case
    out[O_R1] = r1
    out[O_R2] = r2
    out[O_T12] = t12
    out[O_T22] = t22
    out[O_NIT] = n_it
    _, pk, _ = _judge(segs, nr, n_pre, v, t0, y_lo, y_hi, pre_pmin, pre_pmax)
    out[O_PSI] = pk


# ---------------------------------------------------------------- braking (BrakeParams model)


@njit(cache=True)
def brake_state(t, v, a, d, J):
    """(distance, speed) of the ego t after a full-braking request: delay d, jerk J, then a."""
    if t <= d:
        return v * t, v
    tr = a / J
    tau = t - d
    x = v * d
    if 0.5 * J * tr * tr >= v:  # stops inside the ramp
        ts = math.sqrt(2.0 * v / J)
        tau = min(tau, ts)
        return x + v * tau - J * tau ** 3 / 6.0, max(v - 0.5 * J * tau * tau, 0.0)
    if tau <= tr:
        return x + v * tau - J * tau ** 3 / 6.0, v - 0.5 * J * tau * tau
    x += v * tr - J * tr ** 3 / 6.0
    v1 = v - 0.5 * J * tr * tr
    tau2 = min(tau - tr, v1 / a)
    return x + v1 * tau2 - 0.5 * a * tau2 * tau2, v1 - a * tau2


@njit(cache=True)
def brake_time_to(v, vt, a, d, J):
    """Time from the request until the ego speed is down to vt (>= 0)."""
    if vt >= v:
        return 0.0
    tr = a / J
    if 0.5 * J * tr * tr >= v - vt:
        return d + math.sqrt(2.0 * (v - vt) / J)
    return d + tr + (v - 0.5 * J * tr * tr - vt) / a


@njit(cache=True)
def brake_outcome(gap, v, vo, a, d, J):
    """(relative distance used while slowing to the obstacle's speed, impact closing speed)."""
    # The obstacle is taken to stay ahead in the ego's path at constant speed vo. The distance
    # is inf for an oncoming obstacle (vo < 0: braking alone never avoids it), and when no
    # deceleration is available (a = 0: a bend that takes all the grip).
    if a <= 0.0:
        return np.inf, max(v - vo, 0.0)
    vt = max(vo, 0.0)
    ts = brake_time_to(v, vt, a, d, J)
    xs, _ = brake_state(ts, v, a, d, J)
    drel = xs - vo * ts
    if vo < 0.0:
        if gap >= drel:
            return np.inf, -vo
        lim = np.inf
    else:
        lim = drel
        if gap >= drel:
            return drel, 0.0
    lo = 0.0
    hi = ts
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        xm, _ = brake_state(mid, v, a, d, J)
        if xm - vo * mid < gap:
            lo = mid
        else:
            hi = mid
    _, vi = brake_state(hi, v, a, d, J)
    return lim, vi - vo


# ---------------------------------------------------------------- the whole plan

H_CODE, H_SIDE, H_CRIT, H_TTC, H_LB, H_LS, H_IMP, H_RHOMAX, H_THI, H_Y0, H_P0, H_R0 = range(12)
H_NTHREAT, H_NSLOW = 12, 13
HEAD = 16
OBS_OUT = 12
A_SLOW, A_SCS, A_SCE, A_YS, A_YE, A_TS, A_TE, A_THREAT, A_TTC, A_BEHIND = range(10)

CODE_NO_SLOWER, CODE_NOT_ON_PATH, CODE_AVOID, CODE_BRAKE_NONE, CODE_BRAKE_POLICY = range(5)
V_STEER_MIN = 5.0 / 3.6
"""Lowest ego speed [m/s] at which a swerve is planned: below walking pace (5 km/h) the car
stops within a few decimetres, and the single-track model's slip dynamics (which divide by v)
no longer describe it, so the answer is to brake."""


@njit(cache=True)
def _mirror_rows(src, n, s, dst):
    for k in range(n):
        for c in range(NCOL):
            dst[k, c] = src[k, c]
        dst[k, C_A] *= s
        dst[k, C_B] *= s
        dst[k, C_C] *= s
        dst[k, C_PSI] *= s
        dst[k, C_Y] *= s


@njit(cache=True)
def make_segments(pre, n_pre, t0, v, sign, T, r1, r2, T12, T22):
    """The full path (prefix, T1..T6, tail) of a side-normalised solution, in the real frame."""
    pn = np.empty((n_pre, NCOL))
    _mirror_rows(pre, n_pre, sign, pn)
    if n_pre > 0:
        y0, p0, r0 = state_at(pn, n_pre, v, t0)
    else:
        y0, p0, r0 = 0.0, 0.0, 0.0
    segs = np.empty((n_pre + 7, NCOL))
    for k in range(n_pre):
        for c in range(NCOL):
            segs[k, c] = pn[k, c]
    nr = fill_maneuver(segs, n_pre, t0, y0, p0, r0, v, T, r1, r2, T12, T22)
    out = np.empty((nr, NCOL))
    _mirror_rows(segs, nr, sign, out)
    return out


@njit(cache=True)
def _lateral_overlap(yo, vy, t1, t2, y0, half):
    """Does |yo + vy t - y0| < half for some t in [t1, t2]?"""
    ya = yo + vy * t1 - y0
    yb = yo + vy * t2 - y0
    return min(ya, yb) < half and max(ya, yb) > -half


@njit(cache=True)
def _contact_time(gap, Lo, Wo, yo, vx, vy, v, y0, L_e, W_e):
    """First t >= 0 at which the straight-ahead ego (y0, constant v) overlaps the bbox, or inf."""
    dv = v - vx
    if abs(dv) < 1e-12:
        if not (gap < 0.0 < gap + Lo + L_e):
            return np.inf
        ta, tb = 0.0, np.inf
    else:
        ta = gap / dv
        tb = (gap + Lo + L_e) / dv
        if dv < 0.0:
            ta, tb = tb, ta
    ta = max(ta, 0.0)
    if tb <= ta:
        return np.inf
    half = 0.5 * (Wo + W_e)
    d = yo - y0
    if abs(vy) < 1e-12:
        if abs(d) < half:
            return ta
        return np.inf
    la = (-half - d) / vy
    lb = (half - d) / vy
    if la > lb:
        la, lb = lb, la
    t1 = max(ta, la)
    t2 = min(tb, lb)
    if t2 > t1:
        return t1
    return np.inf


@njit(cache=True)
def _clear_at(segs, n, v, L_e, W_e, ys, tol, row, e, gap, P, meta, t_mono, pk):
    row[0] = gap
    build_poly(row, ys, v, L_e, e, T_CAP, P, meta, 0)
    return path_clear(segs, n, v, L_e, W_e, tol, P, meta, 1, t_mono, pk)


@njit(cache=True)
def _steer_point(segs, n, v, L_e, W_e, ys, tol, orow, psi_pk, clear_now, g_hi, ub):
    """Smallest gap (to 2 cm) at which this path clears the obstacle, by bisection, or nan."""
    # ``clear_now``: the path is known to clear it at its current gap; ``ub``: a gap already
    # found for another path (nan when this path does not beat it).
    P = np.empty((1, MAXV, 6))
    meta = np.zeros((1, PMETA))
    pk, t_mono = path_props(segs, n, v)
    psi_pk = max(psi_pk, pk)
    e = e_of_psi(W_e, psi_pk)
    row = orow.copy()
    g_now = orow[0]
    if clear_now or _clear_at(segs, n, v, L_e, W_e, ys, tol, row, e, g_now, P, meta, t_mono,
                              psi_pk):
        lo = 0.0
        hi = g_now
    else:
        lo = g_now
        hi = g_hi
        if ub < hi:
            hi = ub
        if not _clear_at(segs, n, v, L_e, W_e, ys, tol, row, e, hi, P, meta, t_mono, psi_pk):
            return np.nan
    if ub < hi:
        if not _clear_at(segs, n, v, L_e, W_e, ys, tol, row, e, ub, P, meta, t_mono, psi_pk):
            return np.nan
        hi = ub
    if lo <= 0.0:
        lo = 0.0
        if _clear_at(segs, n, v, L_e, W_e, ys, tol, row, e, 0.0, P, meta, t_mono, psi_pk):
            return 0.0
    while hi - lo > 0.02:
        mid = 0.5 * (lo + hi)
        if _clear_at(segs, n, v, L_e, W_e, ys, tol, row, e, mid, P, meta, t_mono, psi_pk):
            hi = mid
        else:
            lo = mid
    return hi


@njit(cache=True)
def plan_kernel(ego, road, cfg, obs, pre, n_pre, t0, force_threat, prefer_side, out,
                segs_out):
    """Detection to verdict: collision areas, threats, both sides of Algorithm 1, braking."""
    # ego = (v, y, psi, rho, L, W); road = (left, right, kappa);
    # cfg = (mu, T_min, y_safe, y_step, T_step, n_max, accel_margin, edge_margin, brake delay,
    # brake jerk, station tol, search, policy, side_hysteresis, rho_rate_max, rho_lock,
    # lateral_horizon); obs
    # rows = (gap
    # to bbox rear, L_bb, W_bb, y, v_x, v_y); pre = prefix rows on [0, t0] (real frame,
    # relative curvature).
    v, y0e, psi0e, rho0e, L_e, W_e = ego[0], ego[1], ego[2], ego[3], ego[4], ego[5]
    left, right, kappa = road[0], road[1], road[2]
    mu, T_min, ys, y_step, T_step = cfg[0], cfg[1], cfg[2], cfg[3], cfg[4]
    n_max = int(cfg[5])
    margin, em, bd, bj, tol = cfg[6], cfg[7], cfg[8], cfg[9], cfg[10]
    search = int(cfg[11])
    policy = int(cfg[12])
    hyst = cfg[13]
    rate_max = cfg[14]
    K = obs.shape[0]
    for i in range(out.shape[0]):
        out[i] = np.nan
    rho_max = min(margin * mu * G / (v * v), cfg[15])
    out[H_RHOMAX] = rho_max
    # state at the manoeuvre start (end of the prefix)
    if n_pre > 0:
        yt0, pt0, rt0 = state_at(pre, n_pre, v, t0)
    else:
        yt0, pt0, rt0 = y0e, psi0e, rho0e - kappa
    out[H_Y0] = yt0
    out[H_P0] = pt0
    out[H_R0] = rt0
    # collision areas (eq. 12-14, raw), threats (collision check phase), time to collision
    nthreat = 0
    nslow = 0
    crit = -1
    ttc_min = np.inf
    T_hi = np.inf
    for j in range(K):
        base = HEAD + 2 * SIDE_OUT + OBS_OUT * j
        gap, Lo, Wo, yo, vx, vy = obs[j, 0], obs[j, 1], obs[j, 2], obs[j, 3], obs[j, 4], obs[j, 5]
        behind = gap + Lo <= 0.0
        out[base + A_BEHIND] = 1.0 if behind else 0.0
        slower = vx < v and not behind
        out[base + A_SLOW] = 1.0 if slower else 0.0
        out[base + A_THREAT] = 0.0
        tc = np.inf if behind else _contact_time(gap, Lo, Wo, yo, vx, vy, v, y0e, L_e, W_e)
        out[base + A_TTC] = tc
        ttc_min = min(ttc_min, tc)
        if not slower:
            continue
        nslow += 1
        dv = v - vx
        ts = gap / dv
        te = (gap + Lo + L_e) / dv
        out[base + A_SCS] = v * ts  # eq. (12)
        out[base + A_SCE] = v * te - L_e  # eq. (13)
        out[base + A_TS] = ts
        out[base + A_TE] = te
        out[base + A_YS] = yo + vy * ts
        out[base + A_YE] = yo + vy * te
        tg1 = max((gap - ys) / dv, 0.0)
        tg2 = (gap + Lo + ys + L_e) / dv
        half = 0.5 * (Wo + W_e) + ys
        threat = force_threat != 0 or _lateral_overlap(yo, vy, tg1, tg2, y0e, half)
        if threat and force_threat == 0 and abs(yo - y0e) >= half:
            # it must move into the ego car's corridor first: its tracked lateral speed is
            # believed for cfg[16] s (the lateral horizon), so a car drifting 0.1 m/s inside
            # the next lane, which would enter the corridor only later, is no threat yet
            threat = (abs(yo - y0e) - half) / max(abs(vy), 1e-12) <= cfg[16]
        if threat:
            out[base + A_THREAT] = 1.0
            nthreat += 1
            T_hi = min(T_hi, ts)
    out[H_NTHREAT] = nthreat
    out[H_NSLOW] = nslow
    out[H_TTC] = ttc_min
    if nthreat == 0:
        out[H_CODE] = CODE_NO_SLOWER if nslow == 0 else CODE_NOT_ON_PATH
        return
    # critical obstacle: earliest contact, else earliest collision-area start
    best = np.inf
    for j in range(K):
        base = HEAD + 2 * SIDE_OUT + OBS_OUT * j
        if out[base + A_THREAT] == 1.0:
            key = out[base + A_TTC] * 1e6 if out[base + A_TTC] < np.inf else 1e18
            key += out[base + A_TS]
            if key < best:
                best = key
                crit = j
    out[H_CRIT] = crit
    out[H_THI] = T_hi
    # both sides, side-normalised; the road's curvature over the stretch in [k_lo, k_hi]
    k_lo, k_hi = road[3], road[4]
    yx = max(abs(left), abs(right))
    ak = max(abs(k_lo), abs(k_hi))
    dk_lane = ak * ak * yx / max(1.0 - ak * yx, 1e-6)
    pre_n = np.empty((max(n_pre, 1), NCOL))
    obs_n = obs.copy()
    for side in range(2):
        sg = 1.0 if side == 0 else -1.0
        _mirror_rows(pre, n_pre, sg, pre_n)
        for j in range(K):
            obs_n[j, 3] = sg * obs[j, 3]
            obs_n[j, 5] = sg * obs[j, 5]
        kn = sg * kappa
        # the executed curvature is the plan's relative one plus the road's (anywhere in
        # [k_lo, k_hi] along the manoeuvre), and at offset y the lane's kappa / (1 - kappa y),
        # not kappa: the bound keeps the worst road curvature and the largest offset difference
        # on the road, |kappa|^2 y / (1 - |kappa| y)
        kn_hi = max(sg * k_lo, sg * k_hi)
        kn_lo = min(sg * k_lo, sg * k_hi)
        R1 = rho_max - kn_hi - dk_lane
        R2 = rho_max + kn_lo - dk_lane
        y_road = (left - 0.5 * W_e - em) if side == 0 else -(right + 0.5 * W_e + em)
        y_sh = -np.inf
        for j in range(K):  # eq. (17)-(18), side-normalised: the far edge of each threat
            base = HEAD + 2 * SIDE_OUT + OBS_OUT * j
            if out[base + A_THREAT] == 1.0:
                yy = max(sg * out[base + A_YS], sg * out[base + A_YE])
                y_sh = max(y_sh, yy + 0.5 * obs[j, 2] + 0.5 * W_e + ys)
        so = out[HEAD + SIDE_OUT * side: HEAD + SIDE_OUT * (side + 1)]
        y_lo = (right + 0.5 * W_e + em) if side == 0 else -(left - 0.5 * W_e - em)
        y_lo = min(y_lo, sg * yt0)
        y_hi = max(y_road, sg * yt0)
        if v < V_STEER_MIN:  # walking pace: no swerve, brake
            for i in range(SIDE_OUT):
                so[i] = np.nan
            so[O_FOUND] = 0.0
            so[O_XCASE] = 0.0
            so[O_XCLEAR] = 0.0
            so[O_NIT] = 0.0
            continue
        algorithm1(pre_n, n_pre, t0, sg * yt0, sg * pt0, sg * rt0, v, R1, R2, T_min, T_step,
                   T_hi, y_road, y_sh, y_step, n_max, obs_n, K, ys, L_e, W_e, tol, search, y_lo,
                   y_hi, so, rate_max)
    # side choice: lower peak curvature (tie: left); hysteresis towards prefer_side
    peaks = np.full(2, np.inf)
    for side in range(2):
        so = out[HEAD + SIDE_OUT * side: HEAD + SIDE_OUT * (side + 1)]
        if so[O_FOUND] == 1.0:
            sg = 1.0 if side == 0 else -1.0  # side-normalised ego and road curvatures
            kn = sg * kappa
            pk = max(abs(sg * rt0 + kn), abs(so[O_R1] + kn), abs(-so[O_R2] + kn), abs(kn))
            peaks[side] = pk
    chosen = -1
    if peaks[0] < np.inf or peaks[1] < np.inf:
        chosen = 0 if peaks[0] <= peaks[1] else 1
        if prefer_side >= 0 and peaks[prefer_side] < np.inf:
            other = 1 - prefer_side
            if not peaks[other] < (1.0 - hyst) * peaks[prefer_side]:
                chosen = prefer_side
    out[H_SIDE] = chosen
    # braking numbers (critical obstacle) and the policy: full braking at mu g, or less when
    # the ego state says so (ego[6], a cornering-limited brake)
    a_max = mu * G
    if ego[6] == ego[6]:
        a_max = min(a_max, ego[6])
    brake_ok = True
    t_imp = np.inf
    imp = 0.0
    for j in range(K):
        base = HEAD + 2 * SIDE_OUT + OBS_OUT * j
        if out[base + A_THREAT] != 1.0:
            continue
        drel, vi = brake_outcome(obs[j, 0], v, obs[j, 4], a_max, bd, bj)
        if j == crit:
            out[H_LB] = drel
        if not obs[j, 0] >= drel + ys:
            brake_ok = False
        if vi > 0.0:
            tt = out[base + A_TTC]
            if tt < t_imp or imp == 0.0:
                t_imp = tt
                imp = vi
    out[H_IMP] = imp
    if policy == 1 and brake_ok:
        out[H_CODE] = CODE_BRAKE_POLICY
    elif chosen >= 0:
        out[H_CODE] = CODE_AVOID
    else:
        out[H_CODE] = CODE_BRAKE_NONE
    if chosen >= 0:  # the chosen manoeuvre's path, real frame
        so = out[HEAD + SIDE_OUT * chosen: HEAD + SIDE_OUT * (chosen + 1)]
        sg = 1.0 if chosen == 0 else -1.0
        _mirror_rows(pre, n_pre, sg, pre_n)
        segs = np.empty((n_pre + 7, NCOL))
        for k in range(n_pre):
            for c in range(NCOL):
                segs[k, c] = pre_n[k, c]
        nr = fill_maneuver(segs, n_pre, t0, sg * yt0, sg * pt0, sg * rt0, v, so[O_T], so[O_R1],
                           so[O_R2], so[O_T12], so[O_T22])
        _mirror_rows(segs, nr, sg, segs_out)


@njit(cache=True)
def steer_point_kernel(ego, road, cfg, obs, pre, n_pre, t0, out):
    """last_point_to_steer: smallest gap the quickest swerve of either side still clears."""
    # last_point_to_steer: smallest gap of the critical obstacle that the quickest manoeuvre
    # (c_0) of either side still clears (bisection, 2 cm); nan if none does at any gap.
    v, L_e, W_e = ego[0], ego[4], ego[5]
    ys, tol = cfg[2], cfg[10]
    left, right, em = road[0], road[1], cfg[7]
    crit = int(out[H_CRIT])
    yt0, pt0, rt0 = out[H_Y0], out[H_P0], out[H_R0]
    ls = np.inf
    orow = obs[crit].copy()
    pre_n = np.empty((max(n_pre, 1), NCOL))
    for side in range(2):
        so = out[HEAD + SIDE_OUT * side: HEAD + SIDE_OUT * (side + 1)]
        if so[O_XCASE] == 0:
            continue
        sg = 1.0 if side == 0 else -1.0
        _mirror_rows(pre, n_pre, sg, pre_n)
        segs = np.empty((n_pre + 7, NCOL))
        for k in range(n_pre):
            for c in range(NCOL):
                segs[k, c] = pre_n[k, c]
        T_x = so[O_XT]  # the extreme's period: T_min, or longer for the steering rate
        nr = fill_maneuver(segs, n_pre, t0, sg * yt0, sg * pt0, sg * rt0, v, T_x, so[O_XR1],
                           so[O_XR2], so[O_XT12], so[O_XT22])
        y_hi = (left - 0.5 * W_e - em) if side == 0 else -(right + 0.5 * W_e + em)
        y_lo = (right + 0.5 * W_e + em) if side == 0 else -(left - 0.5 * W_e - em)
        if not in_road(segs, nr, v, t0, min(y_lo, sg * yt0), max(y_hi, sg * yt0)):
            continue
        rown = orow.copy()
        rown[3] = sg * orow[3]
        rown[5] = sg * orow[5]
        t_fin = t0 + T_x + so[O_XT12] + so[O_XT22]
        g_hi = max(obs[crit, 0], 0.0) + (v - min(obs[crit, 4], 0.0)) * t_fin + 2.0 * (
            L_e + obs[crit, 1]) + 1.0
        sp = _steer_point(segs, nr, v, L_e, W_e, ys, tol, rown, so[O_XPSI],
                          so[O_XCLEAR] == 1.0, g_hi, ls)
        if sp == sp:
            ls = min(ls, sp)
    return ls if ls < np.inf else np.nan


def out_size(K: int) -> int:
    """Length of the ``out`` array of :func:`plan_kernel` for K obstacles."""
    return HEAD + 2 * SIDE_OUT + OBS_OUT * K
