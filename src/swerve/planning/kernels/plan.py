"""The whole plan: collision areas (eq. 12-14), threats, both sides of Algorithm 1, braking.

:func:`plan_kernel` writes one output vector: a head (indices ``H_*``, ``HEAD`` long), the two
sides' Algorithm 1 answers (``SIDE_OUT`` each, :mod:`.algorithm`'s ``O_*``) and per obstacle its
collision area (``OBS_OUT`` each, indices ``A_*``); :func:`out_size` gives its length.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from swerve.planning.kernels.algorithm import (
    O_FOUND,
    O_NIT,
    O_R1,
    O_R2,
    O_T,
    O_T12,
    O_T22,
    O_XCASE,
    O_XCLEAR,
    O_XPSI,
    O_XR1,
    O_XR2,
    O_XT,
    O_XT12,
    O_XT22,
    S_LE,
    S_PSI0,
    S_R0,
    S_R1,
    S_R2,
    S_RATE,
    S_T0,
    S_THI,
    S_TMIN,
    S_TOL,
    S_TSTEP,
    S_V,
    S_WE,
    S_Y0,
    S_YHI,
    S_YLO,
    S_YROAD,
    S_YS,
    S_YSH,
    S_YSTEP,
    SIDE_N,
    SIDE_OUT,
    algorithm1,
    in_road,
)
from swerve.planning.kernels.braking import brake_outcome
from swerve.planning.kernels.clearance import e_of_psi, path_clear, path_props
from swerve.planning.kernels.layout import C_A, C_B, C_C, C_PSI, C_Y, MAXV, NCOL, PMETA, T_CAP
from swerve.planning.kernels.polygons import build_poly
from swerve.planning.kernels.segments import fill_maneuver, state_at
from swerve.units import G, kmh_to_mps

H_CODE, H_SIDE, H_CRIT, H_TTC, H_LB, H_LS, H_IMP, H_RHOMAX, H_THI, H_Y0, H_P0, H_R0 = range(12)
H_NTHREAT, H_NSLOW = 12, 13
HEAD = 16
OBS_OUT = 12
OBS0 = HEAD + 2 * SIDE_OUT  # obstacle j's entries (A_*) start at OBS0 + OBS_OUT j
A_SLOW, A_SCS, A_SCE, A_YS, A_YE, A_TS, A_TE, A_THREAT, A_TTC, A_BEHIND = range(10)

CODE_NO_SLOWER, CODE_NOT_ON_PATH, CODE_AVOID, CODE_BRAKE_NONE, CODE_BRAKE_POLICY = range(5)
V_STEER_MIN = kmh_to_mps(5.0)
"""Lowest ego speed [m/s] at which a swerve is planned: below walking pace (5 km/h) the car
stops within a few decimetres, and the single-track model's slip dynamics (which divide by v)
no longer describe it, so the answer is to brake."""


@njit(cache=True)
def _mirror_rows(src, n, s, dst):
    """dst[:n] = rows src[:n] mirrored by s (+1: copied; -1: a, b, c, psi and y negated)."""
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
    segs = np.empty((n_pre + 7, NCOL))
    _mirror_rows(pre, n_pre, sign, segs)
    if n_pre > 0:
        y0, p0, r0 = state_at(segs, n_pre, v, t0)
    else:
        y0, p0, r0 = 0.0, 0.0, 0.0
    nr = fill_maneuver(segs, n_pre, t0, y0, p0, r0, v, T, r1, r2, T12, T22)
    out = np.empty((nr, NCOL))
    _mirror_rows(segs, nr, sign, out)
    return out


@njit(cache=True, inline="always")
def _side_path(pre, n_pre, sg, t0, v, st0, man):
    """(rows, count) of a side's manoeuvre man = (T, r1, r2, T12, T22), side-normalised."""
    # ``st0`` = (y, psi, r) at t0 in the real frame: the prefix and the start are mirrored by sg
    yt0, pt0, rt0 = st0
    T, r1, r2, t12, t22 = man
    segs = np.empty((n_pre + 7, NCOL))
    _mirror_rows(pre, n_pre, sg, segs)
    nr = fill_maneuver(segs, n_pre, t0, sg * yt0, sg * pt0, sg * rt0, v, T, r1, r2, t12, t22)
    return segs, nr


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


@njit(cache=True, inline="always")
def _area(ego, cfg, orow, force_threat, out, b):
    """Collision area (eq. 12-13) of one obstacle into out[b:]; (contact, slower, threat, t_s)."""
    # ego = (v, y, psi, rho, L, W, ...); orow = (gap to bbox rear, L_bb, W_bb, y, v_x, v_y)
    v, y0e, L_e, W_e = ego[0], ego[1], ego[4], ego[5]
    ys = cfg[2]
    gap, Lo, Wo, yo, vx, vy = orow[0], orow[1], orow[2], orow[3], orow[4], orow[5]
    behind = gap + Lo <= 0.0
    out[b + A_BEHIND] = 1.0 if behind else 0.0
    slower = vx < v and not behind
    out[b + A_SLOW] = 1.0 if slower else 0.0
    out[b + A_THREAT] = 0.0
    tc = np.inf if behind else _contact_time(gap, Lo, Wo, yo, vx, vy, v, y0e, L_e, W_e)
    out[b + A_TTC] = tc
    if not slower:
        return tc, False, False, np.nan
    dv = v - vx
    ts = gap / dv
    te = (gap + Lo + L_e) / dv
    out[b + A_SCS] = v * ts  # eq. (12)
    out[b + A_SCE] = v * te - L_e  # eq. (13)
    out[b + A_TS] = ts
    out[b + A_TE] = te
    out[b + A_YS] = yo + vy * ts
    out[b + A_YE] = yo + vy * te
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
        out[b + A_THREAT] = 1.0
    return tc, slower, threat, ts


@njit(cache=True, inline="always")
def _threats(ego, cfg, obs, force_threat, out):
    """Collision areas, threats (collision check phase), time to collision; (threats, T_hi)."""
    nthreat = 0
    nslow = 0
    ttc_min = np.inf
    T_hi = np.inf
    for j in range(obs.shape[0]):
        tc, slower, threat, ts = _area(ego, cfg, obs[j], force_threat, out, OBS0 + OBS_OUT * j)
        ttc_min = min(ttc_min, tc)
        if slower:
            nslow += 1
        if threat:
            nthreat += 1
            T_hi = min(T_hi, ts)
    out[H_NTHREAT] = nthreat
    out[H_NSLOW] = nslow
    out[H_TTC] = ttc_min
    if nthreat == 0:
        out[H_CODE] = CODE_NO_SLOWER if nslow == 0 else CODE_NOT_ON_PATH
    return nthreat, T_hi


@njit(cache=True, inline="always")
def _critical(out, K):
    """The critical obstacle: the earliest contact, else the earliest collision-area start."""
    best = np.inf
    crit = -1
    for j in range(K):
        b = OBS0 + OBS_OUT * j
        if out[b + A_THREAT] == 1.0:
            key = out[b + A_TTC] * 1e6 if out[b + A_TTC] < np.inf else 1e18
            key += out[b + A_TS]
            if key < best:
                best = key
                crit = j
    return crit


@njit(cache=True, inline="always")
def _needed_shift(out, obs, sg, W_e, ys):
    """y_sh of eq. (17)-(18), side-normalised: the far edge of every threat, grown."""
    y_sh = -np.inf
    for j in range(obs.shape[0]):
        b = OBS0 + OBS_OUT * j
        if out[b + A_THREAT] == 1.0:
            yy = max(sg * out[b + A_YS], sg * out[b + A_YE])
            y_sh = max(y_sh, yy + 0.5 * obs[j, 2] + 0.5 * W_e + ys)
    return y_sh


@njit(cache=True, inline="always")
def _side_problem(ego, road, cfg, obs, t0, st0, lim, side, out, sp):
    """sp (:mod:`.algorithm`'s S_*) of one side: mirrored start, limits, road band, sequence."""
    # ``lim`` = (rho_max, dk_lane). The executed curvature is the plan's relative one plus the
    # road's (anywhere in [k_lo, k_hi] along the manoeuvre), and at offset y the lane's
    # kappa / (1 - kappa y), not kappa: the bound keeps the worst road curvature and the largest
    # offset difference on the road, |kappa|^2 y / (1 - |kappa| y) (dk_lane).
    v, W_e = ego[0], ego[5]
    left, right, k_lo, k_hi = road[0], road[1], road[3], road[4]
    ys, em = cfg[2], cfg[7]
    rho_max, dk_lane = lim
    yt0, pt0, rt0 = st0
    sg = 1.0 if side == 0 else -1.0
    kn_hi = max(sg * k_lo, sg * k_hi)
    kn_lo = min(sg * k_lo, sg * k_hi)
    y_road = (left - 0.5 * W_e - em) if side == 0 else -(right + 0.5 * W_e + em)
    y_lo = (right + 0.5 * W_e + em) if side == 0 else -(left - 0.5 * W_e - em)
    sp[S_T0] = t0
    sp[S_Y0] = sg * yt0
    sp[S_PSI0] = sg * pt0
    sp[S_R0] = sg * rt0
    sp[S_V] = v
    sp[S_R1] = rho_max - kn_hi - dk_lane
    sp[S_R2] = rho_max + kn_lo - dk_lane
    sp[S_YS] = ys
    sp[S_LE] = ego[4]
    sp[S_WE] = W_e
    sp[S_TOL] = cfg[10]
    sp[S_YLO] = min(y_lo, sg * yt0)
    sp[S_YHI] = max(y_road, sg * yt0)
    sp[S_RATE] = cfg[14]
    sp[S_TMIN] = cfg[1]
    sp[S_TSTEP] = cfg[4]
    sp[S_THI] = out[H_THI]
    sp[S_YROAD] = y_road
    sp[S_YSH] = _needed_shift(out, obs, sg, W_e, ys)
    sp[S_YSTEP] = cfg[3]


@njit(cache=True, inline="always")
def _no_swerve(so):
    """A side's answer below V_STEER_MIN: nothing planned, nothing computed."""
    for i in range(SIDE_OUT):
        so[i] = np.nan
    so[O_FOUND] = 0.0
    so[O_XCASE] = 0.0
    so[O_XCLEAR] = 0.0
    so[O_NIT] = 0.0


@njit(cache=True, inline="always")
def _both_sides(ego, road, cfg, obs, pre, n_pre, t0, st0, rho_max, out):
    """Algorithm 1 on both sides, side-normalised (prefix, obstacles and road mirrored)."""
    left, right = road[0], road[1]
    k_lo, k_hi = road[3], road[4]
    yx = max(abs(left), abs(right))
    ak = max(abs(k_lo), abs(k_hi))
    dk_lane = ak * ak * yx / max(1.0 - ak * yx, 1e-6)
    pre_n = np.empty((max(n_pre, 1), NCOL))
    obs_n = obs.copy()
    sp = np.empty(SIDE_N)
    for side in range(2):
        so = out[HEAD + SIDE_OUT * side: HEAD + SIDE_OUT * (side + 1)]
        if ego[0] < V_STEER_MIN:  # walking pace: no swerve, brake
            _no_swerve(so)
            continue
        sg = 1.0 if side == 0 else -1.0
        _mirror_rows(pre, n_pre, sg, pre_n)
        for j in range(obs.shape[0]):
            obs_n[j, 3] = sg * obs[j, 3]
            obs_n[j, 5] = sg * obs[j, 5]
        _side_problem(ego, road, cfg, obs, t0, st0, (rho_max, dk_lane), side, out, sp)
        algorithm1(pre_n, n_pre, obs_n, sp, int(cfg[5]), int(cfg[11]), so)


@njit(cache=True, inline="always")
def _choose_side(out, rt0, kappa, prefer_side, hyst):
    """Side with the lower peak curvature (tie: left), hysteresis towards prefer_side; or -1."""
    peaks = np.full(2, np.inf)
    for side in range(2):
        so = out[HEAD + SIDE_OUT * side: HEAD + SIDE_OUT * (side + 1)]
        if so[O_FOUND] == 1.0:
            sg = 1.0 if side == 0 else -1.0  # side-normalised ego and road curvatures
            k_n = sg * kappa
            pk = max(abs(sg * rt0 + k_n), abs(so[O_R1] + k_n), abs(-so[O_R2] + k_n), abs(k_n))
            peaks[side] = pk
    chosen = -1
    if peaks[0] < np.inf or peaks[1] < np.inf:
        chosen = 0 if peaks[0] <= peaks[1] else 1
        if prefer_side >= 0 and peaks[prefer_side] < np.inf:
            other = 1 - prefer_side
            if not peaks[other] < (1.0 - hyst) * peaks[prefer_side]:
                chosen = prefer_side
    return chosen


@njit(cache=True, inline="always")
def _braking(ego, cfg, obs, crit, out):
    """Braking numbers (H_LB of the critical obstacle, H_IMP); does braking avoid every threat?"""
    # full braking at mu g, or less when the ego state says so (ego[6], a cornering-limited
    # brake)
    v, ys, bd, bj = ego[0], cfg[2], cfg[8], cfg[9]
    a_max = cfg[0] * G
    if ego[6] == ego[6]:
        a_max = min(a_max, ego[6])
    brake_ok = True
    t_imp = np.inf
    imp = 0.0
    for j in range(obs.shape[0]):
        b = OBS0 + OBS_OUT * j
        if out[b + A_THREAT] != 1.0:
            continue
        drel, vi = brake_outcome(obs[j, 0], v, obs[j, 4], a_max, bd, bj)
        if j == crit:
            out[H_LB] = drel
        if not obs[j, 0] >= drel + ys:
            brake_ok = False
        if vi > 0.0:
            tt = out[b + A_TTC]
            if tt < t_imp or imp == 0.0:
                t_imp = tt
                imp = vi
    out[H_IMP] = imp
    return brake_ok


@njit(cache=True)
def plan_kernel(ego, road, cfg, obs, pre, n_pre, t0, force_threat, prefer_side, out,
                segs_out):
    """Detection to verdict: collision areas, threats, both sides of Algorithm 1, braking."""
    # ego = (v, y, psi, rho, L, W, a_brake); road = (left, right, kappa, k_lo, k_hi);
    # cfg = (mu, T_min, y_safe, y_step, T_step, n_max, accel_margin, edge_margin, brake delay,
    # brake jerk, station tol, search, policy, side_hysteresis, rho_rate_max, rho_lock,
    # lateral_horizon); obs rows = (gap to bbox rear, L_bb, W_bb, y, v_x, v_y); pre = prefix
    # rows on [0, t0] (real frame, relative curvature).
    v = ego[0]
    kappa = road[2]
    for i in range(out.shape[0]):
        out[i] = np.nan
    rho_max = min(cfg[6] * cfg[0] * G / (v * v), cfg[15])
    out[H_RHOMAX] = rho_max
    # state at the manoeuvre start (end of the prefix)
    if n_pre > 0:
        yt0, pt0, rt0 = state_at(pre, n_pre, v, t0)
    else:
        yt0, pt0, rt0 = ego[1], ego[2], ego[3] - kappa
    out[H_Y0] = yt0
    out[H_P0] = pt0
    out[H_R0] = rt0
    # collision areas (eq. 12-14, raw), threats, time to collision
    nthreat, T_hi = _threats(ego, cfg, obs, force_threat, out)
    if nthreat == 0:
        return
    crit = _critical(out, obs.shape[0])
    out[H_CRIT] = crit
    out[H_THI] = T_hi
    st0 = (yt0, pt0, rt0)
    _both_sides(ego, road, cfg, obs, pre, n_pre, t0, st0, rho_max, out)
    chosen = _choose_side(out, rt0, kappa, prefer_side, cfg[13])
    out[H_SIDE] = chosen
    brake_ok = _braking(ego, cfg, obs, crit, out)
    if int(cfg[12]) == 1 and brake_ok:
        out[H_CODE] = CODE_BRAKE_POLICY
    elif chosen >= 0:
        out[H_CODE] = CODE_AVOID
    else:
        out[H_CODE] = CODE_BRAKE_NONE
    if chosen >= 0:  # the chosen manoeuvre's path, real frame
        so = out[HEAD + SIDE_OUT * chosen: HEAD + SIDE_OUT * (chosen + 1)]
        sg = 1.0 if chosen == 0 else -1.0
        segs, nr = _side_path(pre, n_pre, sg, t0, v, st0,
                              (so[O_T], so[O_R1], so[O_R2], so[O_T12], so[O_T22]))
        _mirror_rows(segs, nr, sg, segs_out)


@njit(cache=True, inline="always")
def _clear_at(segs, n, fp, row, gap, P, meta):
    """Does the path clear obstacle ``row`` moved to ``gap`` (fp: footprint, e, t_mono, psi_pk)?"""
    v, L_e, W_e, ys, tol, e, t_mono, pk = fp
    row[0] = gap
    build_poly(row, ys, v, L_e, e, T_CAP, P, meta, 0)
    return path_clear(segs, n, v, L_e, W_e, tol, P, meta, 1, t_mono, pk)


@njit(cache=True)
def _steer_point(segs, n, foot, orow, psi_pk, clear_now, g_hi, ub):
    """Smallest gap (to 2 cm) at which this path clears the obstacle, by bisection, or nan."""
    # ``foot`` = (v, L_e, W_e, ys, tol); ``clear_now``: the path is known to clear it at its
    # current gap; ``ub``: a gap already found for another path (nan when this path does not
    # beat it).
    v, L_e, W_e, ys, tol = foot
    P = np.empty((1, MAXV, 6))
    meta = np.zeros((1, PMETA))
    pk, t_mono = path_props(segs, n, v)
    psi_pk = max(psi_pk, pk)
    e = e_of_psi(W_e, psi_pk)
    fp = (v, L_e, W_e, ys, tol, e, t_mono, psi_pk)
    row = orow.copy()
    g_now = orow[0]
    if clear_now or _clear_at(segs, n, fp, row, g_now, P, meta):
        lo = 0.0
        hi = g_now
    else:
        lo = g_now
        hi = g_hi
        if ub < hi:
            hi = ub
        if not _clear_at(segs, n, fp, row, hi, P, meta):
            return np.nan
    if ub < hi:
        if not _clear_at(segs, n, fp, row, ub, P, meta):
            return np.nan
        hi = ub
    if lo <= 0.0:
        lo = 0.0
        if _clear_at(segs, n, fp, row, 0.0, P, meta):
            return 0.0
    while hi - lo > 0.02:
        mid = 0.5 * (lo + hi)
        if _clear_at(segs, n, fp, row, mid, P, meta):
            hi = mid
        else:
            lo = mid
    return hi


@njit(cache=True)
def steer_point_kernel(ego, road, cfg, obs, pre, n_pre, t0, out):
    """last_point_to_steer: smallest gap the quickest swerve of either side still clears."""
    # last_point_to_steer: smallest gap of the critical obstacle that the quickest manoeuvre
    # (c_0) of either side still clears (bisection, 2 cm); nan if none does at any gap.
    v, L_e, W_e = ego[0], ego[4], ego[5]
    left, right, em = road[0], road[1], cfg[7]
    foot = (v, L_e, W_e, cfg[2], cfg[10])
    crit = int(out[H_CRIT])
    st0 = (out[H_Y0], out[H_P0], out[H_R0])
    ls = np.inf
    orow = obs[crit].copy()
    for side in range(2):
        so = out[HEAD + SIDE_OUT * side: HEAD + SIDE_OUT * (side + 1)]
        if so[O_XCASE] == 0:
            continue
        sg = 1.0 if side == 0 else -1.0
        T_x = so[O_XT]  # the extreme's period: T_min, or longer for the steering rate
        segs, nr = _side_path(pre, n_pre, sg, t0, v, st0,
                              (T_x, so[O_XR1], so[O_XR2], so[O_XT12], so[O_XT22]))
        y_hi = (left - 0.5 * W_e - em) if side == 0 else -(right + 0.5 * W_e + em)
        y_lo = (right + 0.5 * W_e + em) if side == 0 else -(left - 0.5 * W_e - em)
        if not in_road(segs, nr, v, t0, min(y_lo, sg * st0[0]), max(y_hi, sg * st0[0])):
            continue
        rown = orow.copy()
        rown[3] = sg * orow[3]
        rown[5] = sg * orow[5]
        t_fin = t0 + T_x + so[O_XT12] + so[O_XT22]
        g_hi = max(obs[crit, 0], 0.0) + (v - min(obs[crit, 4], 0.0)) * t_fin + 2.0 * (
            L_e + obs[crit, 1]) + 1.0
        sp = _steer_point(segs, nr, foot, rown, so[O_XPSI], so[O_XCLEAR] == 1.0, g_hi, ls)
        if sp == sp:
            ls = min(ls, sp)
    return ls if ls < np.inf else np.nan


def out_size(K: int) -> int:
    """Length of the ``out`` array of :func:`plan_kernel` for K obstacles."""
    return HEAD + 2 * SIDE_OUT + OBS_OUT * K
