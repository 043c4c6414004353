"""The peer-planner interface: what ``swerve bench planners`` gives a planner and wants back.

Every planner of the benchmark (swerve's own, the CasADi NMPC, the CommonRoad reactive planner)
sees the same case: the ego lane's centre line as a world-frame
:class:`swerve.road.ReferencePath`, the drivable lateral limits around it
(:class:`swerve.planning.RoadLimits`), the vehicle and the planner configuration (mu, T_min,
T_r, y_safe), and -- at each call -- the ego state and the tracked obstacles exactly as swerve's
own planner gets them (Frenet frame, gaps from the ego front bumper, constant-velocity
prediction). A planner may not look at the scenario's ground
truth future. It returns a reference for the **footprint centre** of the ego car in the world
frame, sampled against time from now, or ``feasible=False`` (the harness then brakes). The same
tracking controller (the CPC) then follows it on the same plant, and the same independent
checks judge what was executed.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from swerve.errors import PlanningError
from swerve.planning.types import EgoState, Obstacle, PlannerConfig, RoadLimits
from swerve.road import ReferencePath
from swerve.scenarios.case import CommonRoadCase
from swerve.vehicle.params import VehicleParams


@dataclass(frozen=True)
class PlanningContext:
    """What a planner knows about a case for the whole run (world frame, SI)."""

    road: ReferencePath  # the ego lane's centre line in the world frame
    s_front0: float  # road station of the ego front bumper at t = 0 [m]
    limits: RoadLimits  # roadway edges [m] left/right of the centre line, road curvature
    config: PlannerConfig
    vehicle: VehicleParams
    commonroad: CommonRoadCase | None = None
    dt: float = 0.1  # time step [s] of a planned trajectory's samples (CommonRoad's 0.1 s)


@dataclass(frozen=True)
class EgoPose:
    """The ego car's measured world-frame state at its CoG."""

    x: float
    y: float
    psi: float  # heading [rad]
    v: float  # speed [m/s]
    r: float = 0.0  # yaw rate [rad/s]
    beta: float = 0.0  # sideslip angle at the CoG [rad]
    delta: float = 0.0  # front wheel steering angle [rad]


@dataclass(frozen=True)
class PeerPlan:
    """A planned reference of the ego footprint centre, world frame, against time from now.

    ``feasible=False`` means the planner found no collision-free path: the harness brakes.
    """

    feasible: bool
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    y: np.ndarray = field(default_factory=lambda: np.zeros(0))
    v: np.ndarray = field(default_factory=lambda: np.zeros(0))  # planned speed [m/s]
    message: str = ""
    info: dict = field(default_factory=dict)  # solver statistics (iterations, cost, status)

    def __post_init__(self) -> None:
        n = len(self.t)
        for name in ("x", "y", "v"):
            if len(getattr(self, name)) != n:
                raise PlanningError(f"PeerPlan.{name}: {len(getattr(self, name))} samples, "
                                    f"t has {n}")
        if self.feasible:
            if n < 2:
                raise PlanningError("PeerPlan: a feasible plan needs at least 2 samples")
            if not (np.all(np.isfinite(self.x)) and np.all(np.isfinite(self.y))):
                raise PlanningError("PeerPlan: x and y must be finite")
            if np.any(np.diff(self.t) <= 0.0):
                raise PlanningError("PeerPlan.t must increase")


class PeerPlanner(ABC):
    """An evasive planner behind the benchmark harness."""

    name: str = "peer"
    setup_s: float = 0.0
    """Of the last ``plan`` call's wall time, the seconds of one-time setup in it (a solver
    built on first need): not the plan's latency, which the harness measures without it."""

    def reset(self, ctx: PlanningContext) -> None:  # noqa: B027 (optional hook)
        """Prepare for a new case (build models, solvers, coordinate systems)."""
        self.ctx = ctx

    @abstractmethod
    def plan(self, t: float, ego: EgoState, pose: EgoPose,
             obstacles: Sequence[Obstacle]) -> PeerPlan:
        """Plan from the current state; ``obstacles`` as swerve's planner sees them."""


def obstacle_world_box(ctx: PlanningContext, ego: EgoState, o: Obstacle,
                       tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World centre (x, y) and heading of a tracked obstacle ``tau`` s from now (constant velocity).

    The obstacle's gap is measured from the ego front bumper at station ``ego.s`` (relative to
    ``ctx.s_front0`` = 0 at t = 0); the road station of its centre is s_front0 + ego.s + gap +
    L/2 along ``ctx.road``.
    """
    tau = np.asarray(tau, dtype=float)
    L, _ = o.bbox
    s_c = ctx.s_front0 + ego.s + o.s + 0.5 * L + o.v_x * tau
    e = o.y + o.v_y * tau
    x, y = ctx.road.from_frenet(s_c, e)
    _, _, p = ctx.road.pose(s_c)
    yaw = p + o.heading
    return np.asarray(x), np.asarray(y), np.asarray(yaw)


def straight_ahead(ego: EgoState, pose: EgoPose, horizon: float, dt: float) -> PeerPlan:
    """A plan that keeps the current heading at the current speed (used by tests)."""
    t = np.arange(0.0, horizon + 0.5 * dt, dt)
    c, s = math.cos(pose.psi), math.sin(pose.psi)
    return PeerPlan(True, t, pose.x + c * pose.v * t, pose.y + s * pose.v * t,
                    np.full_like(t, pose.v))
