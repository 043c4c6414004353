"""Path properties in closed form: heading extremes, lateral envelope, |r| at row ends."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swerve.planning.kernels.layout import C_A, C_B, C_C, C_D, C_PSI, C_T, C_W, C_Y, T_CAP
from swerve.planning.kernels.segments import seg_integrals, seg_r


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
    """psi at tau into segment k (eq. 16)."""
    i1, _ = seg_integrals(segs[k, C_A], segs[k, C_B], segs[k, C_C], segs[k, C_W], tau)
    return segs[k, C_PSI] + v * i1


@njit(cache=True)
def _y_seg(segs, k, v, tau):
    """y at tau into segment k (eq. 16, small angle)."""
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
