"""A case: what a closed-loop run needs, built from a TOML scenario or a CommonRoad file.

A :class:`Case` holds the settings (a :class:`~swerve.scenarios.schema.Scenario`), the ego
lane's centre line as a world-frame :class:`swerve.road.ReferencePath`, the ego front bumper's
station ``s_front0`` on it, the road limits and the obstacle tracks (road coordinates from the ego
front bumper at t = 0). A TOML scenario becomes one with :func:`case_from_scenario`: a road of
constant curvature (or of ``[[road.segment]]``s) starting ``ROAD_BACK`` m behind the ego front
bumper, the CoG on it, heading along it, and outputs in the frame with its origin at the ego
front bumper at t = 0 and x along the initial heading (the world frame itself on a straight
road, a rotation by the road's turn over the front overhang on a curved one). A CommonRoad file
becomes one with :func:`swerve.scenarios.commonroad_import.load_commonroad`: its own road, its
outputs in the scenario's Cartesian frame, and its commonroad-io objects in
:class:`CommonRoadCase`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from swerve.errors import ScenarioError
from swerve.planning.obstacles import MotionChange, ObstacleTrack
from swerve.planning.types import RoadLimits, road_frame_violation
from swerve.road import ReferencePath
from swerve.scenarios.schema import Scenario
from swerve.units import kmh_to_mps

ROAD_BACK = 30.0
"""A TOML scenario's road path starts this far [m] behind the ego front bumper at t = 0."""


@dataclass(frozen=True)
class CommonRoadCase:
    """A CommonRoad scenario and planning problem (commonroad-io objects), when the case has one.

    ``scenario`` holds the lanelet network and the obstacles the case was built from; a peer
    uses the lanelet network (the road), never the obstacles' future.
    """

    scenario: Any
    planning_problem: Any = None
    source: str = ""


@dataclass(frozen=True)
class Case:
    """What a run needs: settings, world-frame road, ego start, road limits, obstacle tracks.

    ``scenario`` holds the settings (name, duration, vehicle, actuator, friction, ego speed,
    planner, plant); for a CommonRoad case its ``obstacle`` list is empty (the obstacles are
    ``tracks``). ``lateral_offset`` is the lane offset the ego keeps (its CoG's at t = 0),
    ``heading_offset`` its heading relative to the road at the CoG at t = 0. ``frame`` is the output
    frame's origin pose in the world (None: the ego front bumper at t = 0).
    ``constant_curvature`` says the road has ``limits.curvature`` everywhere (TOML roads).
    """

    scenario: Scenario
    road: ReferencePath
    s_front0: float  # road station of the ego front bumper at t = 0 [m]
    limits: RoadLimits
    tracks: tuple[ObstacleTrack, ...]
    lateral_offset: float = 0.0
    heading_offset: float = 0.0
    frame: tuple[float, float, float] | None = None
    constant_curvature: bool = True
    commonroad: CommonRoadCase | None = None
    summary_extra: dict = field(default_factory=dict)  # extra summary entries (CommonRoad)
    map_end: float = math.inf  # road station where the mapped road ends [m]
    map_start: float = -math.inf  # road station where the mapped road starts [m]
    recording_end: float = math.inf  # time [s] the file's recorded traffic ends
    end_at_map: bool = False  # the run ends when the front bumper reaches map_end
    stop_when_passed: int | None = None  # a sweep point ends once past this track (+ SETTLE)

    def with_planner(self, **updates) -> Case:
        """This case with ``[planner]`` keys replaced (e.g. ``trigger="last-point"``)."""
        import dataclasses

        sc = self.scenario
        planner = sc.planner.model_copy(update=updates)
        return dataclasses.replace(self, scenario=sc.model_copy(update={"planner": planner}))

    def with_controller(self, name: str) -> Case:
        """This case tracked by ``name`` (``[controller] name``, e.g. ``"cpc"``)."""
        import dataclasses

        from swerve.control.trackers import check_tracker

        sc = self.scenario
        table = sc.controller.model_copy(update={"name": check_tracker(name)})
        return dataclasses.replace(self, scenario=sc.model_copy(update={"controller": table}))

    @property
    def name(self) -> str:
        """The case's name (the output folder's default name)."""
        return self.scenario.scenario.name

    @property
    def v0(self) -> float:
        """Initial ego speed [m/s]."""
        return self.scenario.v0

    @property
    def duration(self) -> float:
        """Simulated time [s]."""
        return self.scenario.scenario.duration_s


def road_path(curvature: float, length: float, knots=None) -> ReferencePath:
    """The ego lane's centre line, through the origin with heading 0 at s = ROAD_BACK: of
    constant ``curvature``, or of the piecewise-linear curvature ``knots`` = (stations,
    curvatures) whose first ROAD_BACK m have ``curvature``."""
    k = curvature
    if k == 0.0:
        x0, y0, p0 = -ROAD_BACK, 0.0, 0.0
    else:
        p0 = -k * ROAD_BACK
        x0, y0 = math.sin(p0) / k, (1.0 - math.cos(p0)) / k
    s_k, k_k = ([0.0, length], [k, k]) if knots is None else knots
    return ReferencePath.from_curvature(s_k, k_k, x0=x0, y0=y0, psi0=p0, ds=0.1)


def tracks_of(sc: Scenario) -> list[ObstacleTrack]:
    """Ground-truth obstacle tracks of the scenario (SI)."""
    out = []
    for i, o in enumerate(sc.obstacle):
        changes = tuple(
            MotionChange(c.at_s, None if c.speed_kmh is None else kmh_to_mps(c.speed_kmh),
                         c.lateral_speed_mps) for c in o.change)
        out.append(ObstacleTrack(id=i, length=o.length_m, width=o.width_m, s0=o.x_m, y0=o.y_m,
                                 v_x=kmh_to_mps(o.speed_kmh), v_y=o.lateral_speed_mps,
                                 detected_at=o.detected_at_s, changes=changes))
    return out


ROAD_AHEAD = 250.0
"""A TOML road runs this far [m] beyond where the car can get in the run ..."""
ROAD_AHEAD_MIN = 20.0
"""... but no further than it turns through LAP_SHARE of a full turn, if that leaves this much
[m] beyond the car's reach: a road that comes back on itself (a circle's laps) has no Frenet
frame, and the drivability checker's road polygon of it is invalid (on a 25 m radius at 20
km/h it found the car off the road from the start)."""
LAP_SHARE = 0.9


def _road_length(reach: float, s_k, k_k) -> float:
    """Length [m] of a TOML road from its start, ROAD_BACK behind the bumper, whose car gets
    ``reach`` m along it in the run; (s_k, k_k): its curvature knots from the bumper."""
    s = np.concatenate([[0.0], ROAD_BACK + np.asarray(s_k, dtype=float)])
    k = np.concatenate([[k_k[0]], np.asarray(k_k, dtype=float)])
    end = reach + ROAD_AHEAD
    if s[-1] < end:  # the last curvature on to the end
        s, k = np.append(s, end), np.append(k, k[-1])
    ds = np.diff(s)
    turn = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * ds)])  # heading change
    over = np.nonzero(np.abs(turn) >= LAP_SHARE * 2.0 * math.pi)[0]
    if over.size == 0:
        return end
    # where the heading change reaches the share (linear in each knot interval: near enough)
    j = int(over[0])
    f = (LAP_SHARE * 2.0 * math.pi - abs(turn[j - 1])) / max(abs(turn[j]) - abs(turn[j - 1]),
                                                             1e-12)
    s_lap = s[j - 1] + f * ds[j - 1]
    return max(min(end, s_lap), reach + ROAD_AHEAD_MIN)


def case_from_scenario(sc: Scenario) -> Case:
    """The case of a TOML scenario: its road from ROAD_BACK m behind the bumper, of constant
    curvature or of ``[[road.segment]]``s joined by clothoids."""
    s_k, k_k = sc.road.curvature_knots()
    length = _road_length(ROAD_BACK + sc.v0 * sc.scenario.duration_s, s_k, k_k)
    k0 = k_k[0]
    constant = all(k == k0 for k in k_k)
    if constant:
        road = road_path(k0, length)
    else:
        # the first segment's curvature behind the bumper, the last's beyond the segments
        s_k = [0.0] + [ROAD_BACK + s for s in s_k]
        k_k = [k0] + list(k_k)
        if s_k[-1] < length:
            s_k.append(length)
            k_k.append(k_k[-1])
        elif s_k[-1] > length:  # cut where it would come back on itself
            k_end = float(np.interp(length, s_k, k_k))
            keep = [i for i, si in enumerate(s_k) if si < length]
            s_k = [s_k[i] for i in keep] + [length]
            k_k = [k_k[i] for i in keep] + [k_end]
        road = road_path(k0, length, knots=(s_k, k_k))
    lo, hi = min(k_k), max(k_k)
    why = road_frame_violation(lo, hi, sc.road.left_limit_m, sc.road.right_limit_m, sc.v0,
                               sc.road.friction)
    if why is not None:
        raise ScenarioError(f"road: {why}")
    limits = RoadLimits(left=sc.road.left_limit_m, right=sc.road.right_limit_m, curvature=k0,
                        curvature_min=lo, curvature_max=hi)
    return Case(scenario=sc, road=road, s_front0=ROAD_BACK, limits=limits,
                tracks=tuple(tracks_of(sc)), lateral_offset=sc.ego.lateral_offset_m,
                constant_curvature=constant)


__all__ = ["ROAD_BACK", "Case", "CommonRoadCase", "case_from_scenario", "road_path",
           "tracks_of"]
