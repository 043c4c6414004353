"""Re-planning (issue item 5, section III-B "cornering and re-planning", footnote 2).

A :class:`Replanner` holds the active verdict. On every control cycle ``update`` compares the
tracked obstacles with those the active plan was made for; it re-plans only when an obstacle is
new or its velocity changed by more than ``dv_threshold`` (or the ego speed by more than
``dv_ego_threshold``); a NoThreat is also re-checked every ``recheck_s`` (a drifting road user
comes within the planner's lateral horizon as time goes by). Even then an active manoeuvre that
still clears every collision area (and stays on the road) is kept: a noisy track alone never
changes the reference. When it must change, the new plan starts from the active reference: its
prefix is the old reference on [now, now + T_r] and the new manoeuvre starts from the old (y,
psi, rho) at now + T_r, so the previewed curvature stays continuous. The committed side is kept
unless it has become infeasible (``config.side_hysteresis`` = 1, the default; below 1 also when
the other side's peak curvature is lower by more than that fraction), and Algorithm 1 gives the
softest collision-free candidate of the new situation, never a harder manoeuvre than it needs.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Sequence

import numpy as np

from swerve.errors import PlanningError, check_range
from swerve.planning import kernels as kn
from swerve.planning.margin import TrackingModel, plan_with_margin
from swerve.planning.planner import check_inputs, obstacle_rows, plan, plan_from
from swerve.planning.types import EgoState, Obstacle, PlannedPath, PlannerConfig, RoadLimits
from swerve.planning.verdict import Avoid, Brake, NoThreat


def _ids(obstacles: Sequence[Obstacle]) -> list[Hashable]:
    return [o.id if o.id is not None else ("#", i) for i, o in enumerate(obstacles)]


def clip_rows(rows: np.ndarray, t_end: float) -> np.ndarray:
    """The rows of a path table on [0, t_end] (the last one shortened); at least one row."""
    keep = [r.copy() for r in rows if r[kn.C_T] < t_end or r is rows[0]]
    if not keep:
        keep = [rows[0].copy()]
    last = keep[-1]
    last[kn.C_D] = max(0.0, min(last[kn.C_D], t_end - last[kn.C_T]))
    return np.array(keep)


class Replanner:
    """Holds the active plan and re-plans on obstacle changes, continuously and with hysteresis."""
    # Stations are absolute (``EgoState.s`` = front bumper station); obstacle gaps are measured
    # from the current front bumper, as a tracker reports them.

    def __init__(self, road: RoadLimits, config: PlannerConfig, *, dv_threshold: float = 0.3,
                 dv_ego_threshold: float = 1.0, predict: TrackingModel | None = None,
                 recheck_s: float = 0.1) -> None:
        if not isinstance(road, RoadLimits):
            raise PlanningError(f"road must be a RoadLimits, got {type(road).__name__}")
        if not isinstance(config, PlannerConfig):
            raise PlanningError(f"config must be a PlannerConfig, got {type(config).__name__}")
        self.road = road
        self.config = config
        self.dv_threshold = check_range("replanner.dv_threshold", dv_threshold, 0.0, 10.0,
                                        unit="m/s", err=PlanningError)
        self.dv_ego_threshold = check_range("replanner.dv_ego_threshold", dv_ego_threshold, 0.0,
                                            20.0, unit="m/s", err=PlanningError)
        # a NoThreat is re-checked this often [s] even when nothing changed: the planner
        # believes a tracked lateral speed only over ``config.lateral_horizon_s``
        self.recheck_s = check_range("replanner.recheck_s", recheck_s, 0.0, 10.0, lo_open=True,
                                     unit="s", err=PlanningError)
        self.active: Avoid | Brake | NoThreat | None = None
        self.reference: PlannedPath | None = None  # the last Avoid path (kept while braking)
        self.t_plan = math.nan
        self.n_plans = 0
        self.n_kept = 0  # re-plans avoided because the active reference was still clear
        self._tracked: dict[Hashable, tuple[float, float]] = {}
        self._v_plan = math.nan
        # error-aware planning (:mod:`swerve.planning.margin`): the tracking model, and the
        # margin beyond y_safe the active plan was made with
        self.predict = predict
        self.margin = 0.0

    # ------------------------------------------------------------------ helpers
    def _changed(self, ego: EgoState, obstacles: Sequence[Obstacle]) -> bool:
        if self.active is None or abs(ego.v - self._v_plan) > self.dv_ego_threshold:
            return True
        for key, o in zip(_ids(obstacles), obstacles, strict=True):
            old = self._tracked.get(key)
            if old is None:
                return True
            if math.hypot(o.v_x - old[0], o.v_y - old[1]) > self.dv_threshold:
                return True
        return False

    def _remember(self, t: float, ego: EgoState, obstacles: Sequence[Obstacle], verdict) -> None:
        self.active = verdict
        self.t_plan = t
        self._v_plan = ego.v
        self._tracked = {k: (o.v_x, o.v_y) for k, o in zip(_ids(obstacles), obstacles,
                                                             strict=True)}
        if isinstance(verdict, Avoid):
            self.reference = verdict.path
        self.n_plans += 1

    # ------------------------------------------------------------------ API
    def update(self, t: float, ego: EgoState, obstacles: Sequence[Obstacle]):
        """The verdict for this control cycle at time t (re-planning only when needed)."""
        t = check_range("t", t, unit="s", err=PlanningError)
        obstacles = tuple(obstacles)
        check_inputs(ego, self.road, obstacles, self.config)
        if not self._changed(ego, obstacles):
            if not (isinstance(self.active, NoThreat) and t - self.t_plan >= self.recheck_s):
                return self.active
            # nothing changed, but a threat may have come within the lateral horizon
            verdict, margin = plan_with_margin(
                lambda cfg: plan(ego, self.road, obstacles, cfg), self.config, self.predict,
                ego.v, self._room(ego))
            if isinstance(verdict, NoThreat):
                self.t_plan = t
                return self.active
            self.margin = margin
            self._remember(t, ego, obstacles, verdict)
            return verdict
        if isinstance(self.active, Avoid) and abs(ego.v - self._v_plan) <= self.dv_ego_threshold:
            verdict, ego_ref = self._replan(t, ego, obstacles)
            if verdict is self.active:  # still clear: keep it, remember the new velocities
                self._tracked = {k: (o.v_x, o.v_y) for k, o in zip(_ids(obstacles), obstacles,
                                                                     strict=True)}
                self.n_kept += 1
                return verdict
        else:
            verdict, self.margin = plan_with_margin(
                lambda cfg: plan(ego, self.road, obstacles, cfg), self.config, self.predict,
                ego.v, self._room(ego))
            ego_ref = ego
        self._remember(t, ego_ref, obstacles, verdict)
        return verdict

    def _replan(self, t: float, ego: EgoState, obstacles: tuple[Obstacle, ...]):
        old = self.active.path
        cfg = self.config
        tau = t - self.t_plan
        rows = old.rebased(tau)
        s_path = old.s0 + old.v * tau
        shift = ego.s - s_path  # obstacle gaps from the reference's front bumper
        obs = obstacle_rows(obstacles, shift)
        y, psi, rho = old.state(tau)
        ego_ref = EgoState(v=old.v, y=y, psi=psi, rho=rho, length=ego.length, width=ego.width,
                           s=s_path, a_brake=ego.a_brake)
        n = rows.shape[0]
        ymin, ymax = kn.y_range(rows, n, old.v, 0.0)
        lo = self.road.right + 0.5 * ego.width + cfg.edge_margin + self.margin
        hi = self.road.left - 0.5 * ego.width - cfg.edge_margin - self.margin
        inside = ymin >= min(lo, y) - 1e-9 and ymax <= max(hi, y) + 1e-9
        if inside and kn.check_path(rows, n, old.v, ego.length, ego.width,
                                    cfg.y_safe + self.margin, cfg.station_tol, obs,
                                    obs.shape[0]):
            return self.active, ego_ref  # still collision free: keep the reference
        moved = tuple(Obstacle(o.s + shift, o.y, o.length, o.width, o.v_x, o.v_y, o.heading,
                               o.id) for o in obstacles)
        prefix = clip_rows(rows, cfg.t_start)
        verdict, margin = plan_with_margin(
            lambda c: plan_from(ego_ref, self.road, moved, c, prefix=prefix, force_threat=True,
                                prefer_side=self.active.side, validate=False),
            cfg, self.predict, old.v, self._room(ego))
        if verdict is not self.active:
            self.margin = margin
        return verdict, ego_ref

    def _room(self, ego: EgoState) -> float:
        """The widest road-edge margin [m] the road has for the ego car (see
        :func:`swerve.planning.margin.with_margin`)."""
        return 0.5 * (self.road.left - self.road.right - ego.width) - 1e-6

    def curvature_at(self, s: float) -> float:
        """Reference curvature [1/m] at front-bumper station s (road curvature if none planned)."""
        # Reference curvature [1/m] at front-bumper station s: the active (or last) manoeuvre's
        # reference, the road curvature when none was planned.
        if self.reference is None:
            return self.road.curvature
        return float(self.reference.rho(self.reference.t_of_s(s)))
