"""Algorithm 1 on one side (side-normalised): the extreme manoeuvre c_0, then the candidates.

The scalars of a side's problem travel in one float64 array ``sp`` (indices ``S_*``, filled by
the caller; Algorithm 1 itself fills ``S_PREPMIN``, ``S_PREPMAX`` and ``S_PSICAP``), the work
arrays shared by its candidates in one :class:`Work`. The answer goes to a ``SIDE_OUT`` vector
(indices ``O_*``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from swerve.planning.kernels.clearance import STACK, e_of_psi, man_r_ends, path_clear_w
from swerve.planning.kernels.closed_form import solve
from swerve.planning.kernels.layout import (
    C_A,
    C_B,
    C_C,
    C_D,
    C_PSI,
    C_T,
    C_W,
    C_Y,
    MAXV,
    NCOL,
    PMETA,
    T_CAP,
)
from swerve.planning.kernels.polygons import build_poly
from swerve.planning.kernels.properties import (
    _psi_seg,
    _psi_zero,
    man_psi,
    psi_minmax,
    r_ends,
    y_range,
)
from swerve.planning.kernels.segments import fill_maneuver, state_at

O_FOUND, O_T, O_Y, O_CASE, O_R1, O_R2, O_T12, O_T22, O_NIT, O_PSI = range(10)
O_XCASE, O_XR1, O_XR2, O_XT12, O_XT22, O_XCLEAR, O_XPSI, O_XT, O_XY = range(10, 19)
O_YSH, O_NSEQ = 19, 20
SIDE_OUT = 24

# ``sp``: the start state at t0 (side-normalised), the speed and the curvature limits R1, R2 ...
S_T0, S_Y0, S_PSI0, S_R0, S_V, S_R1, S_R2 = range(7)
# ... the safety distance, the footprint, the station tolerance, the road band [y_lo, y_hi],
# the curvature-rate limit (inf: none) ...
S_YS, S_LE, S_WE, S_TOL, S_YLO, S_YHI, S_RATE = range(7, 14)
# ... the candidate sequence (T_min, T_step, T_hi; y_road, y_sh, y_step) ...
S_TMIN, S_TSTEP, S_THI, S_YROAD, S_YSH, S_YSTEP = range(14, 20)
# ... and what Algorithm 1 derives: the prefix's signed heading range, the extreme's heading peak
S_PREPMIN, S_PREPMAX, S_PSICAP = range(20, 23)
SIDE_N = 23

T_RATE_CAP = 30.0  # longest period [s] tried for a steerable quickest manoeuvre


class Work(NamedTuple):
    """Work arrays of one side of Algorithm 1, allocated once and shared by its candidates."""

    segs: np.ndarray  # the candidate's rows: prefix, T1..T6, tail
    P: np.ndarray  # collision polygons for the extreme's heading peak (S_PSICAP) ...
    meta: np.ndarray
    Pt: np.ndarray  # ... and for a candidate whose heading peak is beyond it
    mt: np.ndarray
    rend: np.ndarray  # r_ends of the rows
    stack: np.ndarray  # station intervals of path_clear_w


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
def _cand(pre, n_pre, sp, T, y_lim, segs):
    """Solve one candidate (eq. 15-16) and fill its path; (case, r1, r2, T12, T22, n_rows)."""
    t0, y0, psi0, r0, v = sp[S_T0], sp[S_Y0], sp[S_PSI0], sp[S_R0], sp[S_V]
    case, r1, r2, t12, t22 = solve(y0, psi0, r0, v, T, y_lim, sp[S_R1], sp[S_R2], False)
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
def _judge(segs, nr, n_pre, sp):
    """(inside the road, max |psi|, t_mono) of a candidate, mostly from its row table."""
    v, t0, pre_pmin, pre_pmax = sp[S_V], sp[S_T0], sp[S_PREPMIN], sp[S_PREPMAX]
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
    ok = lo >= sp[S_YLO] - 1e-9 and hi <= sp[S_YHI] + 1e-9
    pk = max(max(abs(pre_pmin), abs(pre_pmax)), max(abs(pmin), abs(pmax)))
    return ok, pk, t_mono


@njit(cache=True, inline="always")
def _clear(segs, nr, n_pre, obs, sp, wk, P, meta, pk, t_mono):
    """path_clear_w of a candidate's rows against polygons P, meta (its r_ends filled first)."""
    man_r_ends(segs, n_pre, wk.rend)
    return path_clear_w(segs, nr, sp[S_V], sp[S_LE], sp[S_WE], sp[S_TOL], P, meta, obs.shape[0],
                        t_mono, pk, wk.rend, wk.stack)


@njit(cache=True, inline="always")
def _polygons(obs, sp, pk, P, meta):
    """Collision polygons of every obstacle for a path of heading peak pk (eq. 12-14)."""
    e = e_of_psi(sp[S_WE], pk)
    for j in range(obs.shape[0]):
        build_poly(obs[j], sp[S_YS], sp[S_V], sp[S_LE], e, T_CAP, P, meta, j)


@njit(cache=True, inline="always")
def _cand_ok(pre, n_pre, obs, sp, wk, T, y_lim):
    """Is candidate (T, y_lim) solvable, steerable, inside the road and collision free?"""
    # A heading peak beyond the extreme's (S_PSICAP, whose polygons are in wk.P) needs its own,
    # larger windows (wk.Pt). S_RATE bounds the curvature rate (the steering rate limit).
    segs = wk.segs
    case, r1, r2, t12, t22, nr = _cand(pre, n_pre, sp, T, y_lim, segs)
    if not _steerable(segs, n_pre, nr, case, sp[S_RATE]):
        return False
    ok, pk, t_mono = _judge(segs, nr, n_pre, sp)
    if not ok:
        return False
    P, meta = wk.P, wk.meta
    if not pk <= sp[S_PSICAP]:  # beyond the extreme's peak (or nan): its own polygons
        P, meta = wk.Pt, wk.mt
        _polygons(obs, sp, pk, P, meta)
    return _clear(segs, nr, n_pre, obs, sp, wk, P, meta, pk, t_mono)


@njit(cache=True)
def quickest_steerable(pre, n_pre, sp, T_min, y_lim, segs):
    """Shortest period T >= T_min (to 1 ms) whose manoeuvre to y_lim fits sp[S_RATE], or nan."""
    # The curvature rate must stay within the steering rate limit; nan: no period up to
    # T_RATE_CAP does.
    rate_max = sp[S_RATE]
    case, r1, r2, t12, t22, nr = _cand(pre, n_pre, sp, T_min, y_lim, segs)
    if case == 0 or _steerable(segs, n_pre, nr, case, rate_max):
        return T_min
    lo = T_min
    hi = T_min
    found = False
    while hi < T_RATE_CAP:
        hi = min(hi * 1.25, T_RATE_CAP)
        case, r1, r2, t12, t22, nr = _cand(pre, n_pre, sp, hi, y_lim, segs)
        if _steerable(segs, n_pre, nr, case, rate_max):
            found = True
            break
        lo = hi
    if not found:
        return np.nan
    while hi - lo > 1e-3:
        mid = 0.5 * (lo + hi)
        case, r1, r2, t12, t22, nr = _cand(pre, n_pre, sp, mid, y_lim, segs)
        if _steerable(segs, n_pre, nr, case, rate_max):
            hi = mid
        else:
            lo = mid
    return hi


@njit(cache=True, inline="always")
def _work(pre, n_pre, K):
    """The work arrays of one side (r_ends of the prefix rows filled)."""
    Km = max(K, 1)
    rend = np.empty((n_pre + 7, 2))
    r_ends(pre, n_pre, rend)
    return Work(np.empty((n_pre + 7, NCOL)), np.empty((Km, MAXV, 6)), np.zeros((Km, PMETA)),
                np.empty((Km, MAXV, 6)), np.zeros((Km, PMETA)), rend, np.empty((STACK, 2)))


@njit(cache=True, inline="always")
def _prefix_psi(pre, n_pre, sp):
    """sp[S_PREPMIN], sp[S_PREPMAX]: signed heading range of the prefix on [0, t0]."""
    pre_pmin, pre_pmax = psi_minmax(pre, n_pre, sp[S_V], 0.0, sp[S_T0])
    sp[S_PREPMIN] = min(pre_pmin, sp[S_PSI0])
    sp[S_PREPMAX] = max(pre_pmax, sp[S_PSI0])


@njit(cache=True, inline="always")
def _extreme(pre, n_pre, obs, sp, wk, out):
    """c_0, the quickest manoeuvre to the road limit: (collision free, its period T_min)."""
    # No faster than the steering follows (S_RATE: its period grows from T_min until its
    # curvature rate fits). Fills the O_X* entries, sp[S_PSICAP] and the polygons wk.P.
    T_min = sp[S_TMIN]
    y_road = sp[S_YROAD]
    if sp[S_RATE] < np.inf:
        T_min = quickest_steerable(pre, n_pre, sp, T_min, y_road, wk.segs)
        if T_min != T_min:  # no period up to T_RATE_CAP: this side has no manoeuvre
            out[O_XCASE] = 0.0
            out[O_XCLEAR] = 0.0
            out[O_NIT] = 1.0
            return False, T_min
    case, r1, r2, t12, t22, nr = _cand(pre, n_pre, sp, T_min, y_road, wk.segs)
    out[O_XCASE] = case
    out[O_XT] = T_min
    out[O_XY] = y_road
    out[O_NIT] = 1.0
    if case == 0:
        out[O_XCLEAR] = 0.0
        return False, T_min
    out[O_XR1] = r1
    out[O_XR2] = r2
    out[O_XT12] = t12
    out[O_XT22] = t22
    ok0, psi_cap, t_mono = _judge(wk.segs, nr, n_pre, sp)
    out[O_XPSI] = psi_cap
    sp[S_PSICAP] = psi_cap
    _polygons(obs, sp, psi_cap, wk.P, wk.meta)
    ok0 = ok0 and _clear(wk.segs, nr, n_pre, obs, sp, wk, wk.P, wk.meta, psi_cap, t_mono)
    out[O_XCLEAR] = 1.0 if ok0 else 0.0
    return ok0, T_min


@njit(cache=True, inline="always")
def _sequence(sp, T_min, n_max):
    """(kk, nseq): kk candidates shrink y_lim by y_step, then T_c grows; nseq <= n_max in all."""
    y_road, y_sh, y_step = sp[S_YROAD], sp[S_YSH], sp[S_YSTEP]
    T_step, T_hi = sp[S_TSTEP], sp[S_THI]
    kk = 0
    while kk < n_max and y_road - (kk + 1) * y_step > y_sh:
        kk += 1
    mm = 0
    while mm < n_max and T_min + (mm + 1) * T_step < T_hi:
        mm += 1
    return kk, min(n_max, kk + 1 + mm)


@njit(cache=True, inline="always")
def _cand_at(sp, T_min, kk, j):
    """(T_c, y_lim) of candidate c_j, from integer multiples (no accumulated rounding)."""
    return T_min + max(0, j - kk) * sp[S_TSTEP], sp[S_YROAD] - min(j, kk) * sp[S_YSTEP]


@njit(cache=True, inline="always")
def _search(pre, n_pre, obs, sp, wk, T_min, kk, nseq, search):
    """(last candidate of the collision-free prefix, candidates computed incl. c_0)."""
    # ``search`` 0: linear (the paper), c_1, c_2, ... up to the first failure; 1: bisection for
    # the end of that prefix (the same answer where the test is monotone along the sequence),
    # first probing the last candidate. c_lo is known (or assumed) to pass, c_hi to fail.
    n_it = 1
    lo = 0
    hi = nseq
    j = 1 if search == 0 else nseq - 1
    while hi - lo > 1:
        n_it += 1
        T, y_lim = _cand_at(sp, T_min, kk, j)
        if _cand_ok(pre, n_pre, obs, sp, wk, T, y_lim):
            lo = j
        else:
            hi = j
        j = lo + 1 if search == 0 else (lo + hi) // 2
    return lo, n_it


@njit(cache=True)
def algorithm1(pre, n_pre, obs, sp, n_max, search, out):
    """Algorithm 1 (side-normalised): shrink y_lim towards y_sh, then lengthen T_c."""
    # Candidates c_j: (y_road - j y_step, T_min) while the shift stays above y_sh, then
    # (y_K, T_min + m T_step) while T_c < T_hi = s_c,start / v; at most n_max. The candidate just
    # computed is the one tested (docs/paper.md, misprint 3); the answer is the last candidate
    # of the collision-free prefix (``search``: see :func:`_search`). ``sp``: see the module.
    for i in range(SIDE_OUT):
        out[i] = np.nan
    out[O_FOUND] = 0.0
    out[O_YSH] = sp[S_YSH]
    wk = _work(pre, n_pre, obs.shape[0])
    _prefix_psi(pre, n_pre, sp)
    ok0, T_min = _extreme(pre, n_pre, obs, sp, wk, out)
    if not ok0:
        return
    kk, nseq = _sequence(sp, T_min, n_max)
    out[O_NSEQ] = nseq
    best, n_it = _search(pre, n_pre, obs, sp, wk, T_min, kk, nseq, search)
    Tb, yb = _cand_at(sp, T_min, kk, best)
    case, r1, r2, t12, t22, nr = _cand(pre, n_pre, sp, Tb, yb, wk.segs)
    out[O_FOUND] = 1.0
    out[O_T] = Tb
    out[O_Y] = yb
    out[O_CASE] = case
    out[O_R1] = r1
    out[O_R2] = r2
    out[O_T12] = t12
    out[O_T22] = t22
    out[O_NIT] = n_it
    _, pk, _ = _judge(wk.segs, nr, n_pre, sp)
    out[O_PSI] = pk
