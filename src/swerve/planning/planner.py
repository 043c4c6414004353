"""``plan``: detection to verdict (section III, Algorithm 1), one numba kernel call."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from swerve.errors import PlanningError
from swerve.planning import kernels as kn
from swerve.planning.types import EgoState, Obstacle, PlannerConfig, RoadLimits
from swerve.planning.verdict import SIDES, Avoid, Brake, NoThreat, _Ctx
from swerve.units import mps_to_kmh


def check_inputs(ego, road, obstacles, config) -> None:
    """Raise PlanningError naming the field for inputs no plan can be made from."""
    if not isinstance(ego, EgoState):
        raise PlanningError(f"ego must be an EgoState, got {type(ego).__name__}")
    if not isinstance(road, RoadLimits):
        raise PlanningError(f"road must be a RoadLimits, got {type(road).__name__}")
    if not isinstance(config, PlannerConfig):
        raise PlanningError(f"config must be a PlannerConfig, got {type(config).__name__}")
    for i, o in enumerate(obstacles):
        if not isinstance(o, Obstacle):
            raise PlanningError(f"obstacles[{i}] must be an Obstacle, got {type(o).__name__}")
    h = 0.5 * ego.width
    if ego.y - h < road.right - 1e-9 or ego.y + h > road.left + 1e-9:
        raise PlanningError(
            f"road limits [{road.right:g}, {road.left:g}] m exclude the ego car (ego.y = "
            f"{ego.y:g} m, ego.width = {ego.width:g} m)")
    if road.left - road.right < ego.width + 2.0 * config.edge_margin - 1e-9:
        raise PlanningError(
            f"road width {road.left - road.right:g} m is less than ego.width + 2 "
            f"config.edge_margin ({ego.width + 2.0 * config.edge_margin:g} m)")
    k_abs = max(abs(k) for k in road.curvature_range)
    if config.rho_max(ego.v) <= k_abs:
        raise PlanningError(
            f"road curvature ({k_abs:g} 1/m at its largest) is beyond the friction limit "
            f"rho_max ({config.rho_max(ego.v):g} 1/m at ego.v = {ego.v:g} m/s, config.mu = "
            f"{config.mu:g})")


def obstacle_rows(obstacles: Sequence[Obstacle], shift: float = 0.0) -> np.ndarray:
    """Kernel rows (gap to bbox rear, L_bb, W_bb, y, v_x, v_y); gaps shifted by ``shift``."""
    if not obstacles:
        return np.zeros((0, 6))
    rows = np.array([o._row for o in obstacles], dtype=float)
    if shift:
        rows[:, 0] += shift
    return rows


def straight_prefix(ego: EgoState, road: RoadLimits, T_r: float) -> np.ndarray:
    """Reference before the manoeuvre on a first plan: the current curvature for T_r."""
    return np.array([[0.0, T_r, 0.0, 0.0, ego.rho - road.curvature, 0.0, ego.psi, ego.y]])


def plan(ego: EgoState, road: RoadLimits, obstacles: Sequence[Obstacle],
         config: PlannerConfig) -> Avoid | Brake | NoThreat:
    """Plan in closed form: collision areas (eq. 12-14), manoeuvres (eq. 15-16), Algorithm 1."""
    # Obstacles entirely behind the ego front bumper, and obstacles not slower than the ego car,
    # are no threat (no collision area), but every road user that can meet the manoeuvre
    # (alongside, faster from behind, oncoming) still constrains the swerve. Raises
    # PlanningError only on invalid input; an unavoidable obstacle is a ``Brake``.
    return plan_from(ego, road, obstacles, config)


def plan_from(ego: EgoState, road: RoadLimits, obstacles: Sequence[Obstacle],
              config: PlannerConfig, *, prefix: np.ndarray | None = None,
              force_threat: bool = False, prefer_side: str | None = None,
              validate: bool = True) -> Avoid | Brake | NoThreat:
    """:func:`plan` with a reference prefix (re-planning), a forced threat, a preferred side."""
    # :func:`plan` with a given reference prefix on [0, T_r] (re-planning), the current path
    # known to collide (``force_threat``) and a preferred side (hysteresis).
    obstacles = tuple(obstacles)
    if validate:
        check_inputs(ego, road, obstacles, config)
    t0 = config.t_start
    pre = straight_prefix(ego, road, t0) if prefix is None else np.ascontiguousarray(prefix)
    obs = obstacle_rows(obstacles)
    out = np.empty(kn.out_size(len(obstacles)))
    segs = np.empty((pre.shape[0] + 7, kn.NCOL))
    kernels = kn if config.kernels is None else config.kernels  # numba, or the exported C
    kernels.plan_kernel(ego._row, road._row, config._row, obs, pre, pre.shape[0], t0,
                        1 if force_threat else 0,
                        -1 if prefer_side is None else SIDES.index(prefer_side), out, segs)
    return decode(out, segs, ego, road, obstacles, config, pre, t0, obs)


def decode(out, segs, ego, road, obstacles, config, pre, t0, obs) -> Avoid | Brake | NoThreat:
    """Turn the kernel's output vector into a verdict."""
    head = out[:kn.HEAD].tolist()
    ctx = _Ctx(ego, road, obstacles, config, out, pre, t0, obs, head)
    code = int(head[kn.H_CODE])
    c = head[kn.H_CRIT]
    crit = int(c) if c == c else None
    lb = head[kn.H_LB]
    common = {"ttc_s": head[kn.H_TTC],
              "last_point_to_brake_m": lb if crit is not None and math.isfinite(lb) else None,
              "critical": crit, "rho_max": head[kn.H_RHOMAX], "_ctx": ctx}
    if code == kn.CODE_AVOID:
        side = int(head[kn.H_SIDE])
        m = ctx.maneuver(side, segs=segs)
        common["side"] = SIDES[side]
        common["maneuver"] = m
        common["path"] = m.path
        return _build(Avoid, common)
    if code == kn.CODE_NO_SLOWER:
        common["reason"] = ("no obstacle" if not obstacles else
                            "no obstacle ahead is slower than the ego car: no collision area")
        return _build(NoThreat, common)
    if code == kn.CODE_NOT_ON_PATH:
        common["reason"] = "no collision area crosses the current path"
        return _build(NoThreat, common)
    common["impact_speed_mps"] = head[kn.H_IMP]
    if code == kn.CODE_BRAKE_POLICY:
        o = obstacles[crit]
        what = "a full stop" if o.v_x <= 0.0 else "slowing to the obstacle's speed"
        common["reason"] = f"brake-first: {what} avoids contact with y_safe"
    elif ego.v < kn.V_STEER_MIN:
        common["reason"] = (f"ego speed {mps_to_kmh(ego.v):.3g} km/h is below the planner's "
                            f"{mps_to_kmh(kn.V_STEER_MIN):g} km/h floor for a swerve: brake")
    else:
        common["reason"] = "no collision-free manoeuvre on either side (Algorithm 1)"
    return _build(Brake, common)


def _build(cls, fields: dict):
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj
