"""The closed-form manoeuvre of eq. (15)-(16) alone, and the collision area of eq. (12)-(14)."""

from __future__ import annotations

import numpy as np

from swerve.errors import PlanningError, check_range
from swerve.planning import kernels as kn
from swerve.planning.types import CollisionArea, EgoState, Maneuver, Obstacle, PlannedPath, _fast


def _chk(name, value, lo=None, hi=None, **kw):
    return check_range(name, value, lo, hi, err=PlanningError, **kw)


def solve_maneuver(v: float, T_c: float, y_lim: float, rho_max: float, *, y0: float = 0.0,
                   psi0: float = 0.0, rho0: float = 0.0, kappa: float = 0.0, t0: float = 0.0,
                   s0: float = 0.0, side: str | None = None,
                   paper_order: bool = False) -> Maneuver | None:
    """Eq. (15)-(16) in closed form from (y0, psi0, rho0) at t0 to (y_lim, psi = 0, rho = kappa)."""
    # ``side`` 'left' or 'right' (default: towards y_lim); a right manoeuvre is solved as the
    # mirrored left one. The limits are |rho| <= rho_max (so rho1 <= rho_max - kappa_n and
    # rho2 <= rho_max + kappa_n in the side-normalised frame). ``paper_order`` tries case 1, 2, 3
    # (the paper) instead of 3, 2, 1; both give the same answer. None if no case is feasible.
    # Before t0 the reference holds rho0 (the preview segment).
    v = _chk("v", v, 0.0, None, lo_open=True, unit="m/s")
    T_c = _chk("T_c", T_c, 0.0, None, lo_open=True, unit="s")
    y_lim = _chk("y_lim", y_lim, unit="m")
    rho_max = _chk("rho_max", rho_max, 0.0, None, lo_open=True, unit="1/m")
    y0, psi0, rho0, kappa = (_chk(n, x) for n, x in
                             (("y0", y0), ("psi0", psi0), ("rho0", rho0), ("kappa", kappa)))
    t0 = _chk("t0", t0, 0.0, unit="s")
    if side is None:
        side = "left" if y_lim >= y0 else "right"
    if side not in ("left", "right"):
        raise PlanningError(f"side must be 'left' or 'right', got {side!r}")
    sg = 1.0 if side == "left" else -1.0
    kn_ = sg * kappa
    R1, R2 = rho_max - kn_, rho_max + kn_
    yn0, pn0, rn0 = sg * y0, sg * psi0, sg * (rho0 - kappa)
    # state at t0 after the preview segment (constant rho0)
    pre = np.array([[0.0, t0, 0.0, 0.0, rn0, 0.0, pn0, yn0]])
    ys, ps, rs = kn.state_at(pre, 1, v, t0)
    case, r1, r2, t12, t22 = kn.solve(ys, ps, rs, v, T_c, sg * y_lim, R1, R2, paper_order)
    if case == 0:
        return None
    segs = kn.make_segments(pre * np.array([1, 1, sg, sg, sg, 1, sg, sg]), 1, t0, v, sg, T_c,
                            r1, r2, t12, t22)
    path = PlannedPath(segs, v, kappa, s0, t0)
    peak = max(abs(rs + kn_), abs(r1 + kn_), abs(-r2 + kn_), abs(kn_))
    return _fast(Maneuver, side=side, case=int(case), T_c=T_c, T12=t12, T22=t22, rho1=r1,
                 rho2=r2, rho0=rho0, y_lim=y_lim, t0=t0, s_start=s0 + v * t0,
                 t_end=T_c + t12 + t22, rho_peak=peak, rho_max=rho_max,
                 psi_peak=path.psi_peak(), path=path)


def collision_area(ego: EgoState, obstacle: Obstacle, index: int = 0,
                   threat: bool = False) -> CollisionArea | None:
    """Eq. (12)-(14) for one obstacle, absolute stations; None if not slower or behind."""
    # Eq. (12)-(14) for one obstacle (absolute stations); None if it is not slower than the
    # ego car or lies entirely behind its front bumper.
    #
    # s_obs (distance to the obstacle front) = obstacle.s + L_obs; the window runs from
    # t_start = s_c,start / v (ego front at the obstacle rear) to t_end = (s_c,end + L_ego) / v
    # (ego rear at the obstacle front); y_obs,start/end = y + v_y t.
    L, W = obstacle.bbox
    v, vx = ego.v, obstacle.v_x
    if not vx < v or obstacle.s + L <= 0.0:
        return None
    s_obs = obstacle.s + L
    scs = v * (s_obs - L) / (v - vx)  # eq. (12)
    sce = v * (s_obs + ego.length) / (v - vx) - ego.length  # eq. (13)
    ts, te = scs / v, (sce + ego.length) / v
    ys_, ye_ = obstacle.y + obstacle.v_y * ts, obstacle.y + obstacle.v_y * te
    h = 0.5 * W
    if vx < 0.0:
        px = np.array([scs, scs + L, scs + L, scs, sce - L, sce, sce, sce - L])
        py = np.array([ys_ - h, ys_ - h, ys_ + h, ys_ + h, ye_ - h, ye_ - h, ye_ + h, ye_ + h])
        hx, hy = np.empty(9), np.empty(9)
        n = kn.convex_hull(px, py, 8, hx, hy)
        verts = tuple(zip(hx[:n].tolist(), hy[:n].tolist(), strict=True))
        direction = "left" if obstacle.v_y > 0 else ("right" if obstacle.v_y < 0 else "static")
    elif obstacle.v_y > 0.0:  # eq. (14)
        direction = "left"
        verts = ((scs, ys_ - h), (scs + L, ys_ - h), (sce, ye_ - h), (sce, ye_ + h),
                 (sce - L, ye_ + h), (scs, ys_ + h))
    elif obstacle.v_y < 0.0:  # the mirrored set
        direction = "right"
        verts = ((scs, ys_ + h), (scs + L, ys_ + h), (sce, ye_ + h), (sce, ye_ - h),
                 (sce - L, ye_ - h), (scs, ys_ - h))
    else:
        direction = "static"
        verts = ((scs, ys_ - h), (sce, ys_ - h), (sce, ys_ + h), (scs, ys_ + h))
    s0 = ego.s
    return CollisionArea(
        index=index, direction=direction, s_c_start=scs + s0, s_c_end=sce + s0,
        y_obs_start=ys_, y_obs_end=ye_, t_start=ts, t_end=te, length=L, width=W,
        vertices=tuple((float(s + s0), float(y)) for s, y in verts), threat=threat)


def needed_shift(area: CollisionArea, ego: EgoState, y_safe: float) -> tuple[float, float]:
    """(y_sh,right, y_sh,left) of eq. (17)-(18) (the near edge of either extreme position)."""
    lo = min(area.y_obs_start, area.y_obs_end) - 0.5 * area.width
    hi = max(area.y_obs_start, area.y_obs_end) + 0.5 * area.width
    return lo - 0.5 * ego.width - y_safe, hi + 0.5 * ego.width + y_safe


