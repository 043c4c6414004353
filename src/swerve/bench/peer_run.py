"""A peer planner in swerve's closed loop: the supervisor ``swerve bench planners`` plugs in.

It replaces swerve's own planning layer and nothing else: the same detection (obstacles as the
tracker reports them, gaps from the ego front bumper, constant velocity), the same tracking
controller (the CPC of the run's design) and plant, the same braking fallback and the same
judgement of what was executed. A peer re-plans in receding horizon, every ``replan_period``
s while a tracked obstacle is ahead of the ego rear; each feasible plan (footprint-centre
samples in the world frame) becomes the CPC's new CoG reference, joined to the current one
``BACK`` m behind the CoG and continued along the lane at the plan's final offset. When a
re-plan finds nothing feasible the car keeps following the last feasible plan (the usual
fallback of a receding-horizon planner); only when the peer has never found a feasible plan
does the car brake, fully, to the end of the run.
"""

from __future__ import annotations

import math
import time

import numpy as np

from swerve.bench.peers.base import (
    EgoPose,
    PeerPlan,
    PeerPlanner,
    PlanningContext,
)
from swerve.errors import PlanningError
from swerve.geometry import footprint_to_cog
from swerve.planning import EgoState, Obstacle
from swerve.road import ReferencePath
from swerve.sim.supervisor import tracker_report
from swerve.vehicle.actuator import BrakeParams

BACK = 2.0
"""A new reference starts this far [m] behind the CoG, on the old one."""


class PeerEvent:
    """One peer planner call."""

    __slots__ = ("t", "plan", "latency_us", "feasible", "verdict", "trigger")

    def __init__(self, t: float, plan: PeerPlan, latency_us: float, trigger: str) -> None:
        self.t = t
        self.plan = plan
        self.latency_us = latency_us
        self.feasible = plan.feasible
        self.trigger = trigger
        self.verdict = None  # swerve's verdict type does not apply to a peer


class PeerSupervisor:
    """The planning layer of a run, played by a :class:`PeerPlanner`."""

    def __init__(self, planner: PeerPlanner, ctx: PlanningContext, tracks, controller, v0: float,
                 duration: float, *, replan_period: float = 0.1) -> None:
        if not replan_period > 0.0:
            raise PlanningError(f"replan_period must be > 0 s, got {replan_period!r}")
        self.planner, self.ctx, self.tracks, self.ctrl = planner, ctx, tracks, controller
        self.config = ctx.config
        self.v0, self.duration, self.period = v0, duration, replan_period
        self.events: list[PeerEvent] = []
        self.latencies: list[float] = []
        self.braking = False
        self.active: PeerEvent | None = None  # the feasible plan being followed
        self.n_kept = 0  # infeasible re-plans that kept the last feasible plan
        self.first: PeerEvent | None = None
        self._t_next = -math.inf
        self._s_road: float | None = None
        planner.reset(ctx)

    # ------------------------------------------------------------------ what the peer sees
    def _ego(self, out) -> tuple[EgoState, EgoPose]:
        """The measured ego state: Frenet (footprint centre line) and world (CoG)."""
        veh, road = self.ctx.vehicle, self.ctx.road
        x, y, psi, vx, vy, r, delta = (float(out[0]), float(out[1]), float(out[2]),
                                       float(out[3]), float(out[4]), float(out[5]),
                                       float(out[6]))
        off = veh.cog_to_centre
        cx, cy = x + off * math.cos(psi), y + off * math.sin(psi)
        pr = road.project(cx, cy, self._s_road)
        self._s_road = pr.s
        _, _, p_road = road.pose_at(pr.s)
        dpsi = math.remainder(psi - p_road, 2.0 * math.pi)
        s_front = pr.s + 0.5 * veh.length - self.ctx.s_front0
        v = max(vx, 0.5)
        rho = r / v
        ego = EgoState(v=v, y=float(pr.e), psi=max(-1.5, min(1.5, dpsi)),
                       rho=max(-1.0, min(1.0, rho)), length=veh.length, width=veh.width,
                       s=s_front)
        beta = math.atan2(vy, vx) if vx > 0.1 else 0.0
        return ego, EgoPose(x=x, y=y, psi=psi, v=vx, r=r, beta=beta, delta=delta)

    def _obstacles(self, t: float, ego: EgoState) -> list[Obstacle]:
        return tracker_report(self.tracks, t, ego)

    def _threat(self, ego: EgoState, obs: list[Obstacle]) -> bool:
        """Some tracked obstacle's rear-to-front extent is not yet behind the ego rear."""
        return any(o.s + o.bbox[0] > -ego.length for o in obs)

    # ------------------------------------------------------------------ the loop hook
    def _brake(self, m) -> float:
        """Full braking, less on a bend: each axle keeps lateral grip for the path (ESC-like)."""
        return BrakeParams.cornering_limit(max(m.v, 0.0), m.kappa, self.config.mu,
                                           self.ctx.vehicle)

    def __call__(self, t: float, out, m) -> float:
        if self.braking:
            return self._brake(m)
        if not any(t >= tr.detected_at for tr in self.tracks):
            return 0.0
        if t + 1e-9 < self._t_next:
            return 0.0
        ego, pose = self._ego(out)
        obs = self._obstacles(t, ego)
        if not self._threat(ego, obs):
            return 0.0
        self._t_next = t + self.period
        t0 = time.perf_counter()
        plan = self.planner.plan(t, ego, pose, obs)
        lat = (time.perf_counter() - t0 - getattr(self.planner, "setup_s", 0.0)) * 1e6
        self.latencies.append(lat)
        ev = PeerEvent(t, plan, lat, "first detection" if self.first is None else "re-plan")
        self.first = self.first or ev
        self.events.append(ev)
        if not plan.feasible:
            if self.active is not None:
                self.n_kept += 1
                ev.trigger += " (infeasible: last plan kept)"
                return 0.0
            self.braking = True
            return self._brake(m)
        self.ctrl.set_path(self._reference(plan, m))
        self.active = ev
        return 0.0

    @property
    def steered(self) -> bool:
        """Whether a feasible plan was ever followed."""
        return self.active is not None

    def _reference(self, plan: PeerPlan, m) -> ReferencePath:
        """The CoG reference of a plan: BACK m of the old one, the plan, then the lane."""
        veh, road = self.ctx.vehicle, self.ctx.road
        px, py = np.asarray(plan.x, dtype=float), np.asarray(plan.y, dtype=float)
        # heading from the plan's tangent
        gx, gy = footprint_to_cog(plan.x, plan.y, veh.cog_to_centre)
        old = self.ctrl.path
        s_b = np.linspace(m.s - BACK, m.s - 0.5, 4)
        bx, by, _ = old.pose(s_b)
        # drop plan samples behind the CoG's current position (the plan starts at the footprint
        # centre's projection, a little ahead of the CoG)
        c, s = math.cos(m.psi), math.sin(m.psi)
        ahead = (gx - m.x) * c + (gy - m.y) * s > 0.5
        gx, gy = gx[ahead], gy[ahead]
        # continue along the lane at the plan's final lateral offset
        s_end, e_end = road.to_frenet(np.array([px[-1]]), np.array([py[-1]]))
        s_end, e_end = float(s_end[0]), float(e_end[0])
        tail_len = max(self.v0 * self.duration, 50.0) + 100.0
        s_t = s_end + np.arange(5.0, tail_len, 5.0)
        s_t = s_t[s_t < road.length]
        tx, ty = road.from_frenet(s_t, np.full_like(s_t, e_end))
        tx, ty = np.asarray(tx), np.asarray(ty)
        xs = np.concatenate([np.atleast_1d(bx), gx, tx])
        ys = np.concatenate([np.atleast_1d(by), gy, ty])
        keep = np.concatenate([[True], np.hypot(np.diff(xs), np.diff(ys)) > 0.05])
        return ReferencePath.from_waypoints(xs[keep], ys[keep], ds=0.1)


__all__ = ["BACK", "PeerEvent", "PeerSupervisor"]
