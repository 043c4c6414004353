"""The closed loop's quiet stretches, compiled: the steps where the planning layer only watches.

Most control steps of a run change nothing the planner knows: an ``Avoid`` is being executed
and every tracked road user moves as it did when it was planned for, or the car is braking
between two looks of the planner. At those steps :class:`~swerve.sim.supervisor.Supervisor`
projects the car on the road, builds the tracker's report and finds nothing new; the LQ
tracker steps; :class:`~swerve.sim.run_end.RunEnd` finds no reason to stop; the plant
advances. :func:`quiet_loop` runs such a stretch in one numba call, step by step the same
arithmetic in the same order, so the run is bit for bit the one the Python loop makes
(``tests/sim/test_quiet_loop.py``). It hands a step back to the Python loop at the first sign
that the step may do anything else (a road user new, changed or uncertain to the last bit, the
ego speed off the plan's, the brake's next look, a gain re-read off the schedule's ends, a
reason to end the run, a non-finite command): the Python loop then runs that step as always.

It applies to swerve's own planning layer with the default tracker (``lqr-preview``) on the
single-track plant, without recorded (sampled) tracks; anything else runs as before
(:func:`quiet_loop` returns None). A flickering tracker (:class:`swerve.sim.perturb.Flicker`)
changes no quiet step: it drops and jitters reports, never their velocities or ids, and its
draws depend on the time, not on the steps looked at before.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swerve.control.baselines._common import V_FLOOR, limit, preview_dot
from swerve.control.lqr import V_TOL, ScheduledLQRPreview
from swerve.planning import Avoid
from swerve.planning.obstacles import STOPPED_MPS, YAW_MIN_SPEED
from swerve.planning.obstacles import _box as _box_py
from swerve.road.kernels import project_index
from swerve.sim.run_end import PASS_SETTLE_S, STANDSTILL_MPS, RunEnd
from swerve.sim.simulate import _C_DC, _C_KR, _C_RR, _sense_log
from swerve.sim.supervisor import RELEASE_CHECK_S, Supervisor
from swerve.vehicle.actuator import G as GRAVITY
from swerve.vehicle.cornering import cornering_limit
from swerve.vehicle.single_track_plant import SingleTrackPlant, _advance

HALF_PI = 0.5 * math.pi
NEAR = 1e-9
"""A threshold test closer than this [m/s] hands the step back (the libm and CPython
``hypot`` may differ in the last bit)."""

# mutable state (``st``), read and written by the kernel
(S_ROAD, S_HAS_ROAD, S_COGX, S_COGY, S_COGS, S_RUN, S_HAS_RUN, S_PASSED, S_ISEG, S_DCMD,
 S_PREV, S_DD, S_VG, S_BI, S_PT, S_TB, S_N) = range(17)
# parameters (``pa``)
(P_BRAKING, P_ACTIVE, P_FRONT, P_SF0, P_LEN, P_VPLAN, P_DVEGO, P_DVTHR, P_TREL, P_MU, P_LF,
 P_LR, P_HCG, P_ENDMAP, P_MAPEND, P_RECEND, P_PASSING, P_GAM, P_ND, P_MAXS, P_STEPMAX, P_CDT,
 P_NSUB, P_PDT, P_DTC, P_BIAS, P_STOP, P_DS, P_N) = range(29)
# track table columns (``tk``): one row per track
T_DET, T_APP, T_VAN, T_LEN, T_WID, T_HEAD, T_REM, T_RVX, T_RVY, T_G0, T_G1, T_N = range(12)


_box = njit(cache=True, inline="always")(_box_py)
""":func:`swerve.planning.obstacles._box`, compiled."""
_limit = njit(cache=True, inline="always")(limit)
""":func:`swerve.control.baselines._common.limit`, compiled."""


@njit(cache=True)
def _state(G, g0, g1, t):
    """:meth:`ObstacleTrack.state` of a track whose pieces are rows g0..g1-1 of G."""
    j = g0
    for i in range(g0, g1):  # bisect_right(T, t) - 1, at least the first piece
        if G[i, 0] <= t:
            j = i
        else:
            break
    dt = t - G[j, 0]
    return G[j, 1] + G[j, 3] * dt, G[j, 2] + G[j, 4] * dt, G[j, 3], G[j, 4]


@njit(cache=True)
def _yaw(vx, vy, heading):
    """:meth:`ObstacleTrack._yaw` (heading NaN: none given)."""
    if heading == heading:
        return heading
    if vx > YAW_MIN_SPEED:
        return math.atan2(vy, max(vx, 1e-9))
    return 0.0


@njit(cache=True)
def _project(rs, rx, ry, rpsi, rk, ds, px, py, hint, has_hint):
    """:meth:`ReferencePath.project`'s station, from the hint (``has_hint``) or global."""
    i = -1
    if has_hint:
        g = (hint - rs[0]) / ds
        i = 0 if g < 0.0 else int(g)
    return project_index(rs, rx, ry, rpsi, rk, px, py, i)[1]


@njit(cache=True)
def _quiet_report(t, s_front, v_ego, length_e, tk, G, pa):
    """The supervisor's step at t with an Avoid executing: True if the tracker's report holds
    nothing the replanner would act on (every road user reported is remembered, moving as
    then; the ego speed as planned)."""
    if abs(v_ego - pa[P_VPLAN]) > pa[P_DVEGO] - NEAR:
        return False
    for i in range(tk.shape[0]):
        if t < tk[i, T_DET]:
            continue
        if not (tk[i, T_APP] - 1e-9 <= t <= tk[i, T_VAN] + 1e-9):
            continue
        s_c, _, vx, vy = _state(G, int(tk[i, T_G0]), int(tk[i, T_G1]), t)
        if abs(vx) < STOPPED_MPS:
            vx = 0.0
        L = _box(tk[i, T_LEN], tk[i, T_WID], _yaw(vx, vy, tk[i, T_HEAD]))[0]
        gap = s_c - 0.5 * L - s_front
        if gap + L < -length_e and vx <= v_ego:
            continue  # behind and not closing: not reported
        if tk[i, T_REM] == 0.0:
            return False
        if math.hypot(vx - tk[i, T_RVX], vy - tk[i, T_RVY]) > pa[P_DVTHR] - NEAR:
            return False
    return True


@njit(cache=True)
def _gains(v, sp, SK, SH, K, h):
    """:meth:`LQRDesign.gains` at v into K, h (held beyond the schedule's ends)."""
    n = sp.shape[0]
    if v <= sp[0] or v >= sp[n - 1]:
        i = 0 if v <= sp[0] else n - 1
        for j in range(K.shape[0]):
            K[j] = SK[i, j]
        for j in range(h.shape[0]):
            h[j] = SH[i, j]
        return
    i = np.searchsorted(sp, v) - 1
    f = (v - sp[i]) / (sp[i + 1] - sp[i])
    for j in range(K.shape[0]):
        K[j] = (1 - f) * SK[i, j] + f * SK[i + 1, j]
    for j in range(h.shape[0]):
        h[j] = (1 - f) * SH[i, j] + f * SH[i + 1, j]


@njit(cache=True)
def _end_reason(t, out, dpsi, st, pa, road, ds, tk, G, cog_now):
    """:class:`RunEnd` at t: True when it would end the run (or may); else its new station
    hint and pass time in st (committed by the caller)."""
    if not abs(dpsi) < HALF_PI:
        return True
    passing = int(pa[P_PASSING])
    if pa[P_ENDMAP] != 0.0 or passing >= 0:
        if cog_now:
            s_run = st[S_COGS]
        else:
            s_run = _project(road[0], road[1], road[2], road[3], road[4], ds, out[0], out[1],
                             st[S_RUN], st[S_HAS_RUN] != 0.0)
        st[S_RUN] = s_run
        st[S_HAS_RUN] = 1.0
        s_front = s_run + pa[P_FRONT]
        if pa[P_ENDMAP] != 0.0 and s_front >= pa[P_MAPEND]:
            return True
        if pa[P_ENDMAP] != 0.0 and t >= pa[P_RECEND] - 1e-9:
            return True
        if passing >= 0:
            s_c, _, vx, vy = _state(G, int(tk[passing, T_G0]), int(tk[passing, T_G1]), t)
            yaw = _yaw(vx, vy, tk[passing, T_HEAD])
            front = s_c + 0.5 * _box(tk[passing, T_LEN], tk[passing, T_WID], yaw)[0]
            if st[S_PASSED] != st[S_PASSED] and s_front - pa[P_LEN] - pa[P_SF0] > front:
                st[S_PASSED] = t
            if st[S_PASSED] == st[S_PASSED] and t >= st[S_PASSED] + PASS_SETTLE_S:
                return True
    if pa[P_BRAKING] != 0.0 and out[3] <= STANDSTILL_MPS:
        return True
    return False


@njit(cache=True)
def _steps(k, n, pa, st, path, L, noise, road, tk, G, cx, K, h, ctl, SK, SH, sp, plant, buf,
           out):
    """Run quiet steps from k (see the module docstring); returns the first step the Python
    loop must run. Long because the closed loop's step is one frame: supervisor, run end,
    tracker, plant, in the Python loop's order of arithmetic."""
    ps, px, py, ppsi, pk = path[0], path[1], path[2], path[3], path[4]
    ds = pa[P_DS]
    dtc = pa[P_DTC]
    x_old = np.empty(cx.shape[0])
    tmp = np.empty(S_N)
    while k < n:
        t = k * dtc
        (i_seg, s_p, e, dpsi, kappa, mx, my, mpsi, mv, mvy, r, mdelta,
         may) = _sense_log(out, ps, px, py, ppsi, pk, int(st[S_ISEG]), L, k, t)
        m_r = r + pa[P_BIAS] + noise[k, 0]
        m_e = e + noise[k, 1]
        m_dpsi = dpsi + noise[k, 2]
        for j in range(S_N):
            tmp[j] = st[j]
        tmp[S_ISEG] = i_seg
        if pa[P_BRAKING] != 0.0:  # Supervisor._release's early return, then _brake(m)
            if not t < pa[P_TREL] + RELEASE_CHECK_S - 1e-9:
                return k
            v_b = max(mv, 0.0)
            a_y = 2.0 * v_b * v_b * abs(kappa)
            a_max = pa[P_MU] * GRAVITY
            decel = a_max if a_y <= 1e-9 else cornering_limit(
                a_y, a_max, pa[P_MU], GRAVITY, pa[P_LF], pa[P_LR], pa[P_HCG])
        else:
            detected = False
            for i in range(tk.shape[0]):
                if t >= tk[i, T_DET]:
                    detected = True
            decel = 0.0
            if detected:
                if pa[P_ACTIVE] == 0.0:
                    return k
                s_r = _project(road[0], road[1], road[2], road[3], road[4], ds, mx, my,
                               st[S_ROAD], st[S_HAS_ROAD] != 0.0)
                tmp[S_ROAD] = s_r
                tmp[S_HAS_ROAD] = 1.0
                tmp[S_COGX] = mx
                tmp[S_COGY] = my
                tmp[S_COGS] = s_r
                s_front = s_r + pa[P_FRONT] - pa[P_SF0]
                v_ego = max(mv, 0.5)
                if not _quiet_report(t, s_front, v_ego, pa[P_LEN], tk, G, pa):
                    return k
        if not decel >= 0.0:
            return k
        cog_now = tmp[S_COGX] == mx and tmp[S_COGY] == my
        if _end_reason(t, out, m_dpsi, tmp, pa, road, ds, tk, G, cog_now):
            return k
        if pa[P_STOP] != 0.0 and out[3] <= 0.0 and decel > 0.0:
            return k
        # the tracker (ScheduledLQRPreview.step): gains re-read off the design speed
        if abs(mv - tmp[S_VG]) > V_TOL:
            _gains(mv, sp, SK, SH, K, h)
            tmp[S_VG] = mv
        for j in range(cx.shape[0]):
            x_old[j] = cx[j]
        v = mv if mv > V_FLOOR else V_FLOOR
        cx[0] = mvy / v
        cx[1] = m_r
        cx[2] = m_dpsi
        cx[3] = m_e
        cx[4] = mdelta
        cx[5] = tmp[S_DD]
        u = preview_dot(ps, pk, s_p, v * pa[P_CDT], h)
        for j in range(cx.shape[0]):
            u -= K[j] * cx[j]
        u = _limit(u, tmp[S_PREV], pa[P_MAXS], pa[P_STEPMAX])
        if u != u:
            for j in range(cx.shape[0]):
                cx[j] = x_old[j]
            return k
        tmp[S_PREV] = u
        dd = pa[P_GAM] * u
        for j in range(4, cx.shape[0]):
            dd += ctl[j] * cx[j]
        tmp[S_DD] = dd
        nd = int(pa[P_ND])
        if nd:
            for j in range(5 + nd, 6, -1):
                cx[j] = cx[j - 1]
            cx[6] = u
        L[k, _C_DC] = u
        L[k, _C_RR] = v * kappa
        L[k, _C_KR] = kappa
        tmp[S_DCMD] = u
        # the plant (SingleTrackPlant.advance)
        if decel > 0.0 and tmp[S_TB] < 0.0:
            tmp[S_TB] = tmp[S_PT]
        n_sub = int(pa[P_NSUB])
        tmp[S_BI] = _advance(plant[0], plant[1], buf, int(tmp[S_BI]), u, n_sub, pa[P_PDT],
                             tmp[S_PT], tmp[S_TB], decel, out)
        tmp[S_PT] += n_sub * pa[P_PDT]
        for j in range(S_N):
            st[j] = tmp[j]
        k += 1
    return k


class QuietLoop:
    """:func:`swerve.sim.simulate`'s ``quiet``: runs the quiet stretches of a run of swerve's
    :class:`Supervisor` with the scheduled LQ tracker on the single-track plant."""

    def __init__(self, sup: Supervisor, ctrl: ScheduledLQRPreview, plant: SingleTrackPlant,
                 end: RunEnd, progress=None) -> None:
        self.sup, self.ctrl, self.plant, self.end = sup, ctrl, plant, end
        self.progress = progress  # progress(t): told where a quiet stretch ended
        case, veh = sup.case, sup.vehicle
        road = case.road
        self.road = (road._s, road._x, road._y, road._psi, road._kappa)
        self.ds = float(road._ds)
        rows, g_rows = [], []
        self.track_ids = [tr.id for tr in sup.tracks]
        for tr in sup.tracks:
            g0 = len(g_rows)
            g_rows.extend(tr._P)
            head = math.nan if tr.heading is None else float(tr.heading)
            rows.append([tr.detected_at, tr.t_appear, tr.t_vanish, tr.length, tr.width, head,
                         0.0, 0.0, 0.0, g0, len(g_rows)])
        self.tk = np.array(rows, dtype=float).reshape(len(rows), T_N)
        self.G = np.array(g_rows, dtype=float).reshape(len(g_rows), 5)
        passing = -1
        if case.stop_when_passed is not None:
            passing = next(i for i, tr in enumerate(sup.tracks)
                           if tr.id == case.stop_when_passed)
        d = ctrl.design
        self.sched = (np.ascontiguousarray(d.K, dtype=float),
                      np.ascontiguousarray(d.h, dtype=float),
                      np.ascontiguousarray(d.speeds, dtype=float))
        self.ctl = np.array(ctrl._row, dtype=float)
        pa = np.zeros(P_N)
        pa[P_FRONT], pa[P_SF0], pa[P_LEN] = veh.cog_to_front, case.s_front0, veh.length
        pa[P_MU], pa[P_LF], pa[P_LR], pa[P_HCG] = sup.config.mu, veh.l_f, veh.l_r, veh.h_cg
        pa[P_ENDMAP] = 1.0 if case.end_at_map else 0.0
        pa[P_MAPEND] = case.map_end if case.end_at_map else 0.0
        pa[P_RECEND] = case.recording_end if case.end_at_map else 0.0
        pa[P_PASSING] = passing
        pa[P_GAM], pa[P_ND] = ctrl._gam, ctrl._nd
        pa[P_MAXS], pa[P_STEPMAX], pa[P_CDT] = ctrl.max_steer, ctrl._step_max, ctrl.dt
        pa[P_PDT], pa[P_DS] = plant.dt, self.ds
        self.pa = pa
        self.st = np.zeros(S_N)
        self.steps = 0  # control steps run compiled
        self.t_detect = min((tr.detected_at for tr in sup.tracks), default=math.inf)

    def _ready(self, t: float, dt_control: float) -> bool:
        """Whether the supervisor, the run end and the plant are in a state a quiet stretch
        can start from at t."""
        sup, rp = self.sup, self.sup.replanner
        if sup._pending or sup.lost_control_at is not None:
            return False
        if self.plant._last_duration != dt_control or self.plant._n < 1:
            return False
        if sup.braking:
            return True
        if sup.active is None:  # nothing executed: quiet only until the first detection
            return t < self.t_detect - 1e-9
        return isinstance(rp.active, Avoid)

    def __call__(self, k: int, n: int, dt_control: float, path, i_seg: int, L,
                 stop_at_standstill: bool, noise: np.ndarray,
                 bias: float) -> tuple[int, int, float]:
        """Run the quiet steps from k (``noise``: the run's (n + 1, 3) sensor noise, ``bias``
        its yaw-rate bias): (the step the Python loop goes on at, the projection hint on
        ``path``, the last steering command; NaN if no step was run)."""
        if not self._ready(k * dt_control, dt_control):
            return k, i_seg, math.nan
        sup, ctrl, pl, end, pa, st = self.sup, self.ctrl, self.plant, self.end, self.pa, self.st
        rp = sup.replanner
        pa[P_DTC], pa[P_STOP] = dt_control, 1.0 if stop_at_standstill else 0.0
        pa[P_BIAS] = bias
        pa[P_BRAKING] = 1.0 if sup.braking else 0.0
        pa[P_ACTIVE] = 1.0 if (sup.active is not None and isinstance(rp.active, Avoid)) else 0.0
        pa[P_VPLAN], pa[P_DVEGO], pa[P_DVTHR] = rp._v_plan, rp.dv_ego_threshold, rp.dv_threshold
        pa[P_TREL], pa[P_NSUB] = sup._t_release_check, pl._n
        tk = self.tk
        for i, key in enumerate(self.track_ids):
            old = rp._tracked.get(key)
            tk[i, T_REM] = 0.0 if old is None else 1.0
            if old is not None:
                tk[i, T_RVX], tk[i, T_RVY] = old
        st[S_ROAD] = 0.0 if sup._s_road is None else sup._s_road
        st[S_HAS_ROAD] = 0.0 if sup._s_road is None else 1.0
        st[S_COGX], st[S_COGY], st[S_COGS] = sup.cog_at
        st[S_RUN] = 0.0 if end._s is None else end._s
        st[S_HAS_RUN] = 0.0 if end._s is None else 1.0
        st[S_PASSED] = math.nan if end.t_passed is None else end.t_passed
        st[S_ISEG], st[S_DCMD] = i_seg, math.nan
        st[S_PREV], st[S_DD], st[S_VG] = ctrl._prev, ctrl._dd, ctrl._v_gains
        st[S_BI], st[S_PT], st[S_TB] = pl._bi, pl.t, pl._t_brake
        cx = np.array(ctrl._x, dtype=float)
        K = np.array(ctrl.K, dtype=float)
        h = np.array(ctrl.h, dtype=float)
        paths = (path.s, path.x, path.y, path.psi, path.kappa)
        k1 = _steps(k, n, pa, st, paths, L, noise, self.road, tk, self.G, cx, K, h, self.ctl,
                    *self.sched, (pl._s, pl._p), pl._buf, pl.out)
        if k1 == k:
            return k, i_seg, math.nan
        self.steps += k1 - k
        # the Python objects take the kernel's states
        if st[S_HAS_ROAD]:
            sup._s_road = float(st[S_ROAD])
        sup.cog_at = (float(st[S_COGX]), float(st[S_COGY]), float(st[S_COGS]))
        if st[S_HAS_RUN]:
            end._s = float(st[S_RUN])
        end.t_passed = None if math.isnan(st[S_PASSED]) else float(st[S_PASSED])
        ctrl._x[:] = cx.tolist()
        ctrl._prev, ctrl._dd = float(st[S_PREV]), float(st[S_DD])
        if st[S_VG] != ctrl._v_gains:
            ctrl.K = K.tolist()
            ctrl.h = h
            ctrl._v_gains = float(st[S_VG])
        ctrl.kappa_ref = float(L[k1 - 1, _C_KR])
        ctrl.r_ref = float(L[k1 - 1, _C_RR])
        pl._bi, pl.t, pl._t_brake = int(st[S_BI]), float(st[S_PT]), float(st[S_TB])
        if self.progress is not None:
            self.progress((k1 - 1) * dt_control)
        return k1, int(st[S_ISEG]), float(st[S_DCMD])


def quiet_loop(sup, ctrl, plant, end, progress=None) -> QuietLoop | None:
    """A :class:`QuietLoop` for this run, or None where it does not apply (see the module
    docstring)."""
    if not (type(sup) is Supervisor and type(ctrl) is ScheduledLQRPreview
            and type(plant) is SingleTrackPlant and type(end) is RunEnd):
        return None
    if sup.transform is not None:
        return None
    if any(tr.samples is not None for tr in sup.tracks):
        return None
    ids = [tr.id for tr in sup.tracks]
    if any(i is None for i in ids) or len(set(ids)) != len(ids):
        return None
    return QuietLoop(sup, ctrl, plant, end, progress)

__all__ = ["QuietLoop", "quiet_loop"]
