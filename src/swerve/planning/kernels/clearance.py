"""Is a path collision free? The ego footprint along it against the collision polygons.

The test is sound in continuous time (:func:`path_clear_w`): a pass is a pass between the
stations too, and a touch within the station tolerance is a collision.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swerve.planning.kernels.layout import C_C, C_D, C_PSI, C_T, MAXV, PMETA, T_CAP
from swerve.planning.kernels.polygons import build_poly, rect_hits_poly
from swerve.planning.kernels.properties import envelope, psi_minmax, r_ends
from swerve.planning.kernels.segments import state_at

PIECE_S = 0.5  # initial station interval of the footprint test [s]
STACK = 256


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


@njit(cache=True, inline="always")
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
