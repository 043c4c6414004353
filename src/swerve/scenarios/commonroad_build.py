"""CommonRoad objects for swerve runs: lanelet networks, obstacles, planning problems, solutions.

A TOML run has no CommonRoad scenario of its own; :func:`commonroad_case_for_run` builds the one it
is judged against, in the run's world frame (the frame of ``run.sim``, ``run.road``,
``run.ego_centre`` and ``run.obstacle_log``):

- **road**: :func:`lanelet_network_for_road` covers exactly the roadway between the run's right
  and left edges along ``run.road``, one lanelet per lane (``LANE_WIDTH``; the ego lane is the
  first lanelet id), edges sampled so that the polyline chords stay within ``EDGE_TOL`` of the
  true edge curve;
- **obstacles**: each track as a ``DynamicObstacle`` (or a ``StaticObstacle`` when it never moves)
  whose ``TrajectoryPrediction`` holds its logged footprint centre and yaw at every scenario time
  step (``DT`` = 0.1 s unless asked otherwise), with CommonRoad id ``OBSTACLE_ID0 + track id``;
- **planning problem**: the ego CoG state at t = 0 (the reference point of CommonRoad's
  single-track state, see :func:`solution_trajectory`) and a goal that is only "reach the last
  time step of the run".

A CommonRoad run (``run.commonroad`` set by the importer) is judged against its own scenario.
Sim time t corresponds to CommonRoad time step ``k0 + t / dt``, ``k0`` the planning problem's
initial time step.
"""

from __future__ import annotations

import math
import re

import numpy as np

try:
    from commonroad.common.common_lanelet import LaneletType, LineMarking
    from commonroad.common.solution import (
        CostFunction,
        PlanningProblemSolution,
        Solution,
        VehicleModel,
        VehicleType,
    )
    from commonroad.common.util import Interval
    from commonroad.geometry.shape import Rectangle
    from commonroad.planning.goal import GoalRegion
    from commonroad.planning.planning_problem import PlanningProblem
    from commonroad.prediction.prediction import TrajectoryPrediction
    from commonroad.scenario.lanelet import Lanelet, LaneletNetwork
    from commonroad.scenario.obstacle import DynamicObstacle, ObstacleType, StaticObstacle
    from commonroad.scenario.scenario import Scenario, ScenarioID, Tag
    from commonroad.scenario.state import CustomState, InitialState, STState
    from commonroad.scenario.trajectory import Trajectory
except ImportError as e:  # pragma: no cover - the commonroad extra is missing
    raise ImportError(f"swerve's CommonRoad export needs the commonroad extra "
                      f"(pip install swerve[commonroad]): {e}") from None

from swerve.errors import ParameterError, check_range
from swerve.geometry import track_rate
from swerve.planning import RoadLimits
from swerve.road import ReferencePath
from swerve.scenarios.case import CommonRoadCase
from swerve.vehicle.params import COMMONROAD_PRESETS

DT = 0.1
"""Time step [s] of a built CommonRoad scenario (CommonRoad's usual 0.1 s)."""
LANE_WIDTH = 3.5
"""Nominal lane width [m] when a road is split into lanelets."""
EDGE_TOL = 1e-3
"""Largest distance [m] between a lanelet polyline chord and the true (curved) edge."""
MAX_VERTEX_SPACING = 5.0
"""Largest spacing [m] of lanelet vertices along the road, even on a straight one."""
OBSTACLE_ID0 = 1000
"""CommonRoad id of swerve obstacle track 0 (track i gets OBSTACLE_ID0 + i)."""
DEFAULT_VEHICLE_TYPE = VehicleType.BMW_320i
"""Solution vehicle type for swerve's own presets (the parameter set its CommonRoad plants use)."""
BUILT_SOURCE = "built from swerve run"
"""``CommonRoadCase.source`` prefix of a case built from a run's logs."""
STATIC_TOL = 1e-6
"""An obstacle whose footprint centre moves less than this [m] (and never turns) is static."""


def _limits(run) -> RoadLimits:
    """The run's road edges: ``run.limits`` when the run has them, else the scenario's road."""
    lim = getattr(run, "limits", None)
    if lim is not None:
        return lim
    road = run.scenario.road
    return RoadLimits(left=road.left_limit_m, right=road.right_limit_m,
                      curvature=road.curvature_1pm)


def lane_edges(left: float, right: float, lane_width: float = LANE_WIDTH) -> tuple[list, int]:
    """Lane boundaries from right to left [m] covering [right, left], and the ego lane index.

    The ego lane is centred on the reference line (offset 0) where the road allows, the rest of
    the road is split into lanes as close to ``lane_width`` as fits.
    """
    check_range("lane_width", lane_width, 0.0, lo_open=True, unit="m")
    if not left > right:
        raise ParameterError(f"road.left ({left!r} m) must be greater than road.right "
                             f"({right!r} m)")
    h = 0.5 * lane_width
    if right < 0.0 < left:
        lo, hi = max(right, -h), min(left, h)
        hi = left if left - hi < h else hi  # a sliver narrower than half a lane joins the ego lane
        lo = right if lo - right < h else lo
        n_l = max(1, round((left - hi) / lane_width)) if hi < left else 0
        n_r = max(1, round((lo - right) / lane_width)) if right < lo else 0
        lefts = list(np.linspace(hi, left, n_l + 1)[1:]) if n_l else []
        rights = list(np.linspace(right, lo, n_r + 1)[:-1]) if n_r else []
        return [float(e) for e in (*rights, lo, hi, *lefts)], len(rights)
    n = max(1, round((left - right) / lane_width))
    edges = [float(e) for e in np.linspace(right, left, n + 1)]
    mids = [0.5 * (a + b) for a, b in zip(edges[:-1], edges[1:], strict=True)]
    return edges, int(np.argmin(np.abs(mids)))


def _stations(road: ReferencePath, edges: list[float], s_from: float, s_to: float) -> np.ndarray:
    """Road stations of the lanelet vertices: chords within EDGE_TOL of every edge curve."""
    k = np.abs(road.curvature(road.s))
    k_max = 0.0
    for e in edges:
        denom = 1.0 - e * road.curvature(road.s)
        if np.any(denom <= 0.0):
            raise ParameterError(f"road edge at {e:g} m lies beyond the centre of curvature of "
                                 f"the road (|kappa| up to {float(k.max()):g} 1/m)")
        k_max = max(k_max, float(np.max(k / np.abs(denom))))
    ds = MAX_VERTEX_SPACING if k_max == 0.0 else min(MAX_VERTEX_SPACING,
                                                     math.sqrt(8.0 * EDGE_TOL / k_max))
    n = max(2, math.ceil((s_to - s_from) / ds) + 1)
    return np.linspace(s_from, s_to, n)


def lanelet_network_for_road(road: ReferencePath, left: float, right: float, *,
                             lane_width: float = LANE_WIDTH, first_id: int = 1,
                             s_range: tuple[float, float] | None = None) -> LaneletNetwork:
    """A lanelet network whose drivable area is the road between ``right`` and ``left`` [m] of
    ``road`` (one lanelet per lane, the ego lane has id ``first_id``, lanes to its left the
    next ids, then lanes to its right), over ``s_range`` (default: the whole path)."""
    edges, ego = lane_edges(left, right, lane_width)
    s0, s1 = (float(road.s[0]), float(road.s[-1])) if s_range is None else map(float, s_range)
    if not s1 > s0:
        raise ParameterError(f"s_range must increase, got {s_range!r}")
    s = _stations(road, edges, s0, s1)
    n = len(edges) - 1
    order = [ego, *range(ego + 1, n), *range(ego - 1, -1, -1)]  # lane index by id offset
    ids = {lane: first_id + i for i, lane in enumerate(order)}
    net = LaneletNetwork()
    for lane in range(n):
        er, el = edges[lane], edges[lane + 1]
        lv = np.column_stack(road.from_frenet(s, np.full_like(s, el)))
        rv = np.column_stack(road.from_frenet(s, np.full_like(s, er)))
        cv = np.column_stack(road.from_frenet(s, np.full_like(s, 0.5 * (el + er))))
        left_id = ids[lane + 1] if lane + 1 < n else None
        right_id = ids[lane - 1] if lane > 0 else None
        net.add_lanelet(Lanelet(
            lv, cv, rv, ids[lane],
            adjacent_left=left_id, adjacent_left_same_direction=True if left_id else None,
            adjacent_right=right_id, adjacent_right_same_direction=True if right_id else None,
            line_marking_left_vertices=LineMarking.DASHED if left_id else LineMarking.SOLID,
            line_marking_right_vertices=LineMarking.DASHED if right_id else LineMarking.SOLID,
            lanelet_type={LaneletType.MAIN_CARRIAGE_WAY}))
    return net


def scenario_id_for(name: str) -> ScenarioID:
    """A CommonRoad scenario id for a swerve scenario name (``paper-scenario-1`` ->
    ``ZAM_SwervePaperScenario1-1_1_T-1``)."""
    words = [w for w in re.split(r"[^0-9A-Za-z]+", name) if w]
    if not words:
        raise ParameterError(f"scenario.name {name!r} has no letters or digits for a CommonRoad id")
    return ScenarioID(country_id="ZAM", map_name="Swerve" + "".join(w[:1].upper() + w[1:]
                                                                    for w in words),
                      map_id=1, configuration_id=1, obstacle_behavior="T", prediction_id=1)


def _step_times(t_end: float, dt: float) -> np.ndarray:
    """Scenario step times 0, dt, ... up to ``t_end`` (inclusive within 1e-9 s)."""
    return dt * np.arange(int(math.floor(t_end / dt + 1e-9)) + 1)


def _sample(t_log: np.ndarray, t: np.ndarray, *cols: np.ndarray) -> list[np.ndarray]:
    """Columns sampled at times ``t`` (linear; angles must come unwrapped)."""
    return [np.interp(t, t_log, np.asarray(c, dtype=float)) for c in cols]


def _obstacle(oid: int, length: float, width: float, t_log: np.ndarray, x, y, yaw,
              t: np.ndarray):
    """A CommonRoad obstacle from a logged footprint-centre track, sampled at times ``t``."""
    yaw = np.unwrap(np.asarray(yaw, dtype=float))
    vx, vy = track_rate(x, t_log), track_rate(y, t_log)
    xs, ys, ps, vs = _sample(t_log, t, x, y, yaw, np.hypot(vx, vy))
    shape = Rectangle(length=float(length), width=float(width))
    init = InitialState(position=np.array([xs[0], ys[0]]), orientation=float(ps[0]),
                        velocity=float(vs[0]), acceleration=0.0, yaw_rate=0.0, slip_angle=0.0,
                        time_step=0)
    moves = (np.max(np.hypot(xs - xs[0], ys - ys[0])) > STATIC_TOL
             or np.max(np.abs(ps - ps[0])) > STATIC_TOL)
    if not moves:
        return StaticObstacle(oid, ObstacleType.CAR, shape, init)
    states = [CustomState(position=np.array([xs[k], ys[k]]), orientation=float(ps[k]),
                          velocity=float(vs[k]), time_step=k) for k in range(1, len(t))]
    pred = TrajectoryPrediction(Trajectory(1, states), shape)
    return DynamicObstacle(oid, ObstacleType.CAR, shape, init, pred)


def _speed(run) -> np.ndarray:
    """Ego speed at the CoG [m/s]: longitudinal speed / cos(side slip)."""
    return np.asarray(run.sim.v) / np.cos(np.asarray(run.sim.beta))


def build_case(run, dt: float = DT, lane_width: float = LANE_WIDTH) -> CommonRoadCase:
    """The CommonRoad scenario and planning problem of a (TOML) run, built from its logs."""
    check_range("dt", dt, 0.0, 10.0, lo_open=True, unit="s")
    lim = _limits(run)
    name = run.summary.get("scenario") or run.scenario.scenario.name
    net = lanelet_network_for_road(run.road, lim.left, lim.right, lane_width=lane_width)
    lanes = Tag.SINGLE_LANE if len(net.lanelets) == 1 else Tag.MULTI_LANE
    sc = Scenario(dt=dt, scenario_id=scenario_id_for(name), author="swerve",
                  affiliation="swerve", source=f"swerve run {name}",
                  tags={Tag.SIMULATED, Tag.EVASIVE, Tag.CRITICAL, lanes})
    sc.add_objects(net)
    t_log = np.asarray(run.sim.t, dtype=float)
    t = _step_times(float(t_log[-1] - t_log[0]), dt) + t_log[0]
    sizes = {tr.id: (tr.length, tr.width) for tr in run.tracks}
    for tid, (x, y, yaw) in sorted(run.obstacle_log.items()):
        if tid not in sizes:
            raise ParameterError(f"obstacle_log id {tid}: no track with this id in run.tracks")
        sc.add_objects(_obstacle(OBSTACLE_ID0 + tid, *sizes[tid], t_log, x, y, yaw, t))
    pp = ego_planning_problem(run, sc)
    return CommonRoadCase(scenario=sc, planning_problem=pp, source=f"{BUILT_SOURCE} {name}")


def ego_planning_problem(run, scenario: Scenario, k0: int = 0) -> PlanningProblem:
    """A planning problem (new id in ``scenario``) starting at the run's ego CoG state at step
    ``k0``, whose goal is only to reach the run's last time step."""
    sim = run.sim
    init = InitialState(position=np.array([float(sim.x[0]), float(sim.y[0])]),
                        orientation=float(sim.psi[0]), velocity=float(_speed(run)[0]),
                        acceleration=0.0, yaw_rate=float(sim.r[0]),
                        slip_angle=float(sim.beta[0]), time_step=k0)
    n = len(_step_times(float(sim.t[-1] - sim.t[0]), float(scenario.dt)))
    goal = GoalRegion([CustomState(time_step=Interval(k0 + n - 1, k0 + n - 1))])
    return PlanningProblem(scenario.generate_object_id(), init, goal)


def commonroad_case_for_run(run, dt: float = DT) -> CommonRoadCase:
    """The CommonRoad case a run is judged against: its own for a CommonRoad run, else (a TOML
    run, or a road-only case without planning problem) built from the run's logs."""
    case = getattr(run, "commonroad", None)
    if case is None or case.planning_problem is None:  # TOML, or a road-only case (a peer's)
        return build_case(run, dt)
    return case


def initial_step(case: CommonRoadCase) -> int:
    """CommonRoad time step of sim time 0 (the planning problem's initial time step)."""
    pp = case.planning_problem
    if pp is None:
        return 0
    k = pp.initial_state.time_step
    return int(k.start if hasattr(k, "start") else k)  # an interval starts the problem


def vehicle_type_for(run) -> VehicleType:
    """The CommonRoad vehicle type of the run's vehicle: its own for a CommonRoad preset,
    else BMW 320i (the parameter set swerve's CommonRoad plants use for its own presets)."""
    try:
        name = run.scenario.vehicle.params().name
    except AttributeError:
        return DEFAULT_VEHICLE_TYPE
    return VehicleType(COMMONROAD_PRESETS.get(name, DEFAULT_VEHICLE_TYPE.value))


def solution_trajectory(run, case: CommonRoadCase) -> Trajectory:
    """The executed ego motion as a CommonRoad single-track (ST) trajectory at the scenario's
    time steps: position at the **CoG** (the ST model's reference point), road-wheel steering
    angle, speed at the CoG (not its longitudinal component), heading, yaw rate, side slip."""
    sim = run.sim
    t_log = np.asarray(sim.t, dtype=float)
    dt = float(case.scenario.dt)
    t = _step_times(float(t_log[-1] - t_log[0]), dt) + t_log[0]
    x, y, psi, delta, v, r, beta = _sample(t_log, t, sim.x, sim.y, np.unwrap(sim.psi),
                                           sim.delta, _speed(run), sim.r, sim.beta)
    k0 = initial_step(case)
    states = [STState(position=np.array([x[k], y[k]]), steering_angle=float(delta[k]),
                      velocity=float(v[k]), orientation=float(psi[k]), yaw_rate=float(r[k]),
                      slip_angle=float(beta[k]), time_step=k0 + k) for k in range(len(t))]
    return Trajectory(k0, states)


def solution_for_run(run, case: CommonRoadCase | None = None) -> Solution:
    """A CommonRoad solution holding the executed ego trajectory (ST model, cost JB1)."""
    case = case or commonroad_case_for_run(run)
    pps = PlanningProblemSolution(
        planning_problem_id=case.planning_problem.planning_problem_id,
        vehicle_model=VehicleModel.ST, vehicle_type=vehicle_type_for(run),
        cost_function=CostFunction.JB1, trajectory=solution_trajectory(run, case))
    return Solution(case.scenario.scenario_id, [pps])


__all__ = ["BUILT_SOURCE", "DT", "EDGE_TOL", "LANE_WIDTH", "OBSTACLE_ID0", "build_case",
           "commonroad_case_for_run", "ego_planning_problem", "initial_step", "lane_edges",
           "lanelet_network_for_road", "scenario_id_for", "solution_for_run",
           "solution_trajectory", "vehicle_type_for"]
