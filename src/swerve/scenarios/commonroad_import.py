"""CommonRoad import: a scenario and planning problem (commonroad-io) as a :class:`Case`.

:func:`load_commonroad` reads an XML file; :func:`case_from_commonroad` takes commonroad-io
objects. What becomes what, and the rules:

- **Ego point.** The planning problem's initial ``position`` is the ego **CoG**: the reference
  point of CommonRoad's single-track (ST) model, swerve's plant, so that the executed trajectory
  written as an ST solution starts at the planning problem's initial state. ``orientation`` is
  the heading, ``velocity`` the speed (``speed_kmh`` overrides it); the front bumper is
  ``cog_to_front`` ahead of the CoG along the heading. Side slip and yaw rate are not carried
  over: on a curved lane the run starts in steady cornering (``[ego] steady_cornering``; the
  recorded orientation is then the CoG's course). Interval-valued states take their midpoint.
- **Road.** The ego lanelet is the lanelet under the ego CoG whose direction is closest to the
  ego heading (none: :class:`UnsupportedScenario`). Its centre line, joined with its
  predecessors behind and successors ahead (at a fork the one on the route to the planning
  problem's goal lanelet where it has one, :func:`goal_lanelets`, else the one whose heading
  changes least: straight on), continues straight where the map ends; it becomes a
  world-frame :class:`swerve.road.ReferencePath` (cubic spline, ds 0.1 m) starting ``ROAD_BACK`` m
  behind the ego front bumper, so that the bumper's station ``s_front0`` (CoG station +
  ``cog_to_front``) is about ``ROAD_BACK``. The ego keeps its lateral offset at t = 0; its
  heading relative to the lane is the heading offset.
- **Stretch.** The road the run uses: from the ego's rear at t = 0 to where its front bumper is
  at the end of the run at its initial speed.
- **Limits.** From each lanelet of the chain, the adjacent lanelets are walked left and right
  (either driving direction: an opposite-direction neighbour has its left and right bounds
  swapped, and its own right neighbour lies further left) to the outermost ones; their outer
  bounds, as lateral offsets from the reference path, give the limits: the tightest over the
  mapped part of the stretch (the road is assumed to keep its last cross-section beyond it).
- **Curvature.** The road's curvature varies: the planner plans in the road's own frame (a
  manoeuvre is a lateral shift relative to the road), with the curvature at the ego car's
  station (``swerve run`` updates it at each plan) and, for its curvature bound, the range of
  the road's curvature averaged over ``CURVATURE_WINDOW`` over the stretch
  (``RoadLimits.curvature_min`` / ``curvature_max``); the references follow the real road.
  A road is refused only where that cannot hold (:func:`check_road_bounds`): a curvature at
  or beyond the planner's budget ``accel_margin mu g / v0^2``, or |kappa| y beyond
  ``KAPPA_Y_MAX``.
- **Junctions.** A route through an intersection plans on the chain's corridor (the chain
  and its neighbours); crossing and oncoming traffic are obstacles like any other. Only a
  route that turns inside one (its lanelet an incoming's left or right successor) is refused,
  saying so; ``commonroad.route`` in the summary names the intersections crossed.
- **Obstacles**: every obstacle of the file, ahead, alongside and behind, in every lane, is
  a track (:class:`swerve.planning.obstacles.ObstacleTrack`, id = its CommonRoad id; road
  coordinates: gap from the ego front bumper at t = 0, centre offset). Its truth is its
  recorded motion (``samples``: the footprint centre and yaw at each state, a rectangle exactly
  as the drivability checker places it, any other shape as its road-aligned box); a dynamic obstacle
  exists from its first to its last state (recorded traffic enters and leaves the map), a
  static one throughout. What the tracker reports to the planner is that position with a
  velocity from a piecewise-constant fit of the prediction: a new segment (a
  ``MotionChange``, swerve re-plans on it) wherever the predicted velocity departs by more
  than ``REPLAN_SPEED_TOL`` from the segment's constant velocity (the secant over the
  segment), constant velocity after the prediction ends (and from its initial state when it
  has none: the checker, and so the judge, sees such an obstacle only at that state). One that
  appears later is detected when it appears. An obstacle that overlaps the ego car at t = 0 is
  refused.
- **Injected obstacles** (:class:`InjectedObstacle`): static boxes ``at_m`` from the ego front
  bumper along the lane, centred on the ego lane or the lane left or right of it; they are
  also added to the commonroad-io scenario as ``StaticObstacle``s with new ids.
- **Duration** (unless given): the run ends when the ego front bumper reaches the end of the
  mapped road (``ended_by = map_end``: off the map the lanelet network, and so the drivability
  checker, has no road) or the recording ends (``recording_end``: the last state of the
  file's dynamic obstacles), whichever is first, at the latest after ``MAX_DURATION_S``; it
  does not end early once the obstacles are passed (a follower may still close in). A given
  duration runs in full.
- **Friction**: 0.9 unless ``friction`` is given or the scenario's environment names its
  underground (``UNDERGROUND_FRICTION``).
- **Frame**: the outputs are in the scenario's own Cartesian frame (``Case.frame`` identity);
  sim time t is CommonRoad time step ``k0 + t / dt``, ``k0`` the planning problem's.

The road and its limits are built in :mod:`swerve.scenarios.commonroad_road`, the tracks in
:mod:`swerve.scenarios.commonroad_tracks`; this module reads the file and the planning problem
and puts the case together.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path as FilePath

from swerve.errors import ScenarioError, check_range
from swerve.planning import RoadLimits
from swerve.scenarios.case import Case, CommonRoadCase
from swerve.scenarios.commonroad_common import (
    UnsupportedScenario,
    _point,
    _scalar,
    _time_step,
)
from swerve.scenarios.commonroad_road import (
    CURVATURE_WINDOW,
    MAX_HEADING_OFFSET,
    _check_intersections,
    _ego_lanelet,
    _limits_and_curvature,
    _road,
    _route,
    check_road_bounds,
    goal_lanelets,
)
from swerve.scenarios.commonroad_tracks import (
    LANES,
    MOVING_SPEED,
    REPLAN_SPEED_TOL,
    InjectedObstacle,
    _file_tracks,
    _injected_tracks,
    recording_end,
)
from swerve.scenarios.schema import (
    ActuatorTable,
    EgoTable,
    PlannerTable,
    PlantTable,
    RoadTable,
    Scenario,
    ScenarioMeta,
    VehicleTable,
)
from swerve.units import kmh_to_mps, mps_to_kmh

MAX_DURATION_S = 15.0
"""Longest default duration [s] (a long map with static obstacles only)."""
DEFAULT_FRICTION = 0.9
UNDERGROUND_FRICTION = {"wet": 0.6, "snow": 0.3, "ice": 0.1}
"""Typical peak tyre-road friction of a named underground (dry asphalt: DEFAULT_FRICTION)."""


def load_commonroad(path: str | FilePath, **options) -> Case:
    """The case of a CommonRoad XML file (options: see :func:`case_from_commonroad`)."""
    scenario, pps = read_commonroad(path)
    try:
        return case_from_commonroad(scenario, pps, source=str(path), **options)
    except ScenarioError as e:
        raise type(e)(f"{FilePath(path).name}: {e}") from None


def read_commonroad(path: str | FilePath):
    """(scenario, planning problem set) of a CommonRoad file; ScenarioError if unreadable."""
    from xml.etree.ElementTree import ParseError, XMLPullParser

    from commonroad.common.file_reader import CommonRoadFileReader
    from commonroad.common.util import FileFormat

    p = FilePath(path)
    if p.is_dir():
        raise ScenarioError(f"{p}: a directory, not a CommonRoad file")
    if not p.is_file():
        raise ScenarioError(f"{p}: no such CommonRoad file" if not p.exists()
                            else f"{p}: not a regular file (a device, FIFO or socket)")
    fmt = FileFormat.PROTOBUF if p.suffix.lower() == ".pb" else FileFormat.XML
    if fmt is FileFormat.XML:  # sniff: the root element, before commonroad-io parses it all
        root, why = None, None
        try:
            with p.open("rb") as fh:
                parser = XMLPullParser(events=("start",))
                while root is None:
                    chunk = fh.read(65536)
                    if not chunk:
                        if fh.tell() == 0:
                            why = "empty file"
                        else:
                            parser.close()  # raises: no element, or an unclosed one
                            why = "no root element"
                        break
                    parser.feed(chunk)
                    root = next((el.tag for _, el in parser.read_events()), None)
        except ParseError as e:
            why = f"not XML: {e}"
        except OSError as e:
            raise ScenarioError(f"{p}: cannot read the CommonRoad file ({type(e).__name__}: "
                                f"{e.strerror or e})") from None
        if root is not None and root.rpartition("}")[2] != "commonRoad":
            why = f"root element <{root.rpartition('}')[2]}>, expected <commonRoad>"
        if why is not None:
            raise ScenarioError(f"{p}: not a CommonRoad XML file ({why})")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # old formats warn that they are deprecated
            return CommonRoadFileReader(str(p), file_format=fmt).open()
    except Exception as e:  # noqa: BLE001 - any parser failure is a bad input file
        raise ScenarioError(f"{p}: not a readable CommonRoad file ({type(e).__name__}: "
                            f"{e})") from None


def case_from_commonroad(scenario, planning_problems, *, source: str = "",
                         planning_problem_id: int | None = None, speed_kmh: float | None = None,
                         obstacles: Sequence[InjectedObstacle] = (),
                         file_obstacles: bool = True, duration_s: float | None = None,
                         plant: str | None = None, friction: float | None = None,
                         vehicle: str = "compact-sedan", name: str | None = None) -> Case:
    """The case of a commonroad-io scenario and planning problem (set), see the module doc.

    ``scenario`` is modified: injected obstacles are added to it, and with
    ``file_obstacles=False`` its own obstacles are removed first.
    """
    pp = _planning_problem(planning_problems, planning_problem_id)
    veh = VehicleTable(preset=vehicle).params()
    k0, cog, psi, v0 = _ego_start(pp, speed_kmh)  # cog: CommonRoad's ST reference point
    if duration_s is not None:
        duration_s = check_range("duration_s", duration_s, 0.0, 600.0, lo_open=True, unit="s",
                                 err=ScenarioError)
    mu = _friction(scenario, friction)
    injected = [o if isinstance(o, InjectedObstacle) else InjectedObstacle(**o)
                for o in obstacles]

    net = scenario.lanelet_network
    ego_ll = _ego_lanelet(net, cog, psi)
    t_max = duration_s if duration_s is not None else MAX_DURATION_S
    goals = goal_lanelets(net, pp)
    route = _route(net, ego_ll, goals)
    road, chain, s_front0, y_off, dpsi, beyond_map, map_start = _road(
        net, ego_ll, cog, psi, veh, v0 * t_max + 250.0, route)
    s_rear0 = s_front0 - veh.length
    if not file_obstacles:
        _remove_obstacles(scenario)
    tracks, ignored, info = _file_tracks(scenario, road, s_front0, s_rear0, y_off, veh, k0)
    more, more_info, injected_ids = _injected_tracks(
        scenario, net, chain, road, s_front0, injected, k0,
        _planning_problem_ids(planning_problems))
    tracks += more
    info += more_info
    duration, stretch = _duration_and_stretch(duration_s, v0, s_front0, s_rear0, beyond_map)
    crossed = _check_intersections(net, chain, road, stretch)
    limits, dk = _limits_and_curvature(net, chain, road, stretch, v0, mu)
    _check_ego_fits(limits, y_off, veh.width, ego_ll)

    settings = _settings(name or str(scenario.scenario_id), source, duration, vehicle, mu,
                         limits, v0, y_off, plant)
    extra = {
        "source": source,
        "commonroad": {
            "scenario_id": str(scenario.scenario_id),
            "planning_problem_id": int(pp.planning_problem_id),
            "initial_time_step": k0,
            "ego_lanelet_id": int(ego_ll.lanelet_id),
            "road_curvature_1pm": limits.curvature,
            "road_curvature_departure_1pm": dk,
            "road_curvature_range_1pm": list(limits.curvature_range),
            "route": {"goal_lanelet_ids": sorted(goals), "follows_goal": bool(route),
                      "lanelet_ids": [int(ll.lanelet_id) for ll in chain],
                      "intersections_crossed": crossed},
            "road_beyond_map_m": max(0.0, stretch[1] - beyond_map),
            "map_ahead_m": beyond_map - s_front0,  # mapped road ahead of the ego front at t = 0
            "injected_obstacle_ids": injected_ids,
            "obstacles": info,
        },
        "ignored_obstacles": ignored,
    }
    return Case(scenario=settings, road=road, s_front0=s_front0, limits=limits,
                tracks=tuple(tracks), lateral_offset=y_off, heading_offset=dpsi,
                frame=(0.0, 0.0, 0.0), constant_curvature=False,
                commonroad=CommonRoadCase(scenario, pp, source), summary_extra=extra,
                map_end=beyond_map, map_start=map_start, recording_end=recording_end(tracks),
                end_at_map=duration_s is None)


def _ego_start(pp, speed_kmh: float | None):
    """(k0, CoG position, heading, speed [m/s]) of the planning problem's initial state."""
    st = pp.initial_state
    k0 = _time_step(st)
    pos = _point(_attr(st, "position", pp))
    psi = _scalar(_attr(st, "orientation", pp))
    if speed_kmh is not None:
        v0 = kmh_to_mps(check_range("speed_kmh", speed_kmh, 0.0, 250.0, lo_open=True,
                                    unit="km/h", err=ScenarioError))
    else:
        v0 = _scalar(_attr(st, "velocity", pp))
        if not 0.0 <= v0 <= kmh_to_mps(250.0):  # at rest (0) is a start like any other
            raise UnsupportedScenario(
                f"planning problem {pp.planning_problem_id}: initial velocity {v0:g} m/s: "
                f"swerve runs a car from rest up to 69.4 m/s; give speed_kmh")
    return k0, pos, psi, v0


def _remove_obstacles(scenario) -> None:
    """Remove the scenario's own obstacles (static and dynamic)."""
    for o in list(scenario.static_obstacles) + list(scenario.dynamic_obstacles):
        scenario.remove_obstacle(o)


def _duration_and_stretch(duration_s: float | None, v0: float, s_front0: float,
                          s_rear0: float, beyond_map: float):
    """(duration [s], stretch of road the run uses: (from, to) stations)."""
    if duration_s is not None:
        return duration_s, (s_rear0, s_front0 + v0 * duration_s)
    # the default run also ends where the ego front bumper reaches the end of the mapped
    # road, or where the recording ends (``Case.map_end``, ``Case.recording_end``)
    duration = MAX_DURATION_S
    return duration, (s_rear0, min(s_front0 + v0 * duration, max(beyond_map, s_front0 + 1.0)))


def _check_ego_fits(limits: RoadLimits, y_off: float, width: float, ego_ll) -> None:
    """Refuse an ego car that does not fit between the road limits at t = 0."""
    if not limits.right + 0.5 * width <= y_off <= limits.left - 0.5 * width:
        raise UnsupportedScenario(
            f"the ego car (width {width:g} m at {y_off:.2f} m from the centre line of "
            f"lanelet {ego_ll.lanelet_id}) does not fit between the road limits "
            f"({limits.right:.2f}, {limits.left:.2f}) m")


# --- planning problem, friction, settings ------------------------------------------------
def _planning_problem(pps, pp_id):
    """The planning problem with ``pp_id`` (default: the lowest id) of a set, or the problem."""
    d = getattr(pps, "planning_problem_dict", None)
    if d is None:
        return pps
    if not d:
        raise UnsupportedScenario("the file has no planning problem (no ego car)")
    if pp_id is None:
        return d[min(d)]
    if pp_id not in d:
        raise ScenarioError(f"planning_problem_id {pp_id!r}: not in the file "
                            f"({', '.join(str(k) for k in sorted(d))})")
    return d[pp_id]


def _planning_problem_ids(pps) -> set[int]:
    """The ids of a planning problem set's problems (or of the one problem)."""
    d = getattr(pps, "planning_problem_dict", None)
    return {int(k) for k in d} if d is not None else {int(pps.planning_problem_id)}


def _attr(state, name: str, pp):
    """A state's attribute ``name``; UnsupportedScenario if it has none."""
    v = getattr(state, name, None)
    if v is None:
        raise UnsupportedScenario(f"planning problem {pp.planning_problem_id}: the initial "
                                  f"state has no {name}")
    return v


def _friction(scenario, friction) -> float:
    """The friction: ``friction`` if given, else the scenario's underground's or the default."""
    if friction is not None:
        return check_range("friction", friction, 0.0, 1.5, lo_open=True, err=ScenarioError)
    env = getattr(getattr(scenario, "location", None), "environment", None)
    ug = getattr(getattr(env, "underground", None), "value", None)
    return UNDERGROUND_FRICTION.get(ug, DEFAULT_FRICTION)


def _ego_table(speed_kmh: float, y_off: float) -> EgoTable:
    """``[ego]`` of an imported case: the offset validated, the speed the importer checked (a
    CommonRoad start may be below a TOML scenario's 5 km/h floor: at rest or walking pace)."""
    return EgoTable(lateral_offset_m=y_off).model_copy(update={"speed_kmh": speed_kmh})


def _settings(name, source, duration, vehicle, mu, limits: RoadLimits, v0, y_off, plant):
    """The case's settings as a Scenario (no obstacle tables: the obstacles are tracks)."""
    from pydantic import ValidationError

    from swerve.scenarios.schema import _first_error

    try:
        tables = {
            "scenario": ScenarioMeta(name=name, duration_s=duration,
                                     description=f"CommonRoad {source}".strip()),
            "vehicle": VehicleTable(preset=vehicle),
            "actuator": ActuatorTable(),
            "road": RoadTable(friction=mu, left_limit_m=limits.left,
                              right_limit_m=limits.right, curvature_1pm=limits.curvature),
            "ego": _ego_table(mps_to_kmh(v0), y_off),
            "planner": PlannerTable(),
            "plant": PlantTable(model=plant or "single-track"),
        }
    except ValidationError as e:
        raise ScenarioError(f"{source or name}: {_first_error(e)}") from None
    return Scenario.model_construct(obstacle=[], **tables)


# the names below stay importable from here (the road and track ones are re-exported)
__all__ = ["CURVATURE_WINDOW", "DEFAULT_FRICTION", "InjectedObstacle", "LANES",
           "MAX_DURATION_S", "MAX_HEADING_OFFSET", "MOVING_SPEED", "REPLAN_SPEED_TOL",
           "UNDERGROUND_FRICTION", "UnsupportedScenario", "case_from_commonroad",
           "check_road_bounds", "goal_lanelets", "load_commonroad", "read_commonroad",
           "recording_end"]
