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
  world-frame :class:`swerve.road.Path` (cubic spline, ds 0.1 m) starting ``ROAD_BACK`` m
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
  a track (:class:`swerve.obstacles.ObstacleTrack`, id = its CommonRoad id; road coordinates:
  gap from the ego front bumper at t = 0, centre offset). Its truth is its recorded motion
  (``samples``: the footprint centre and yaw at each state, a rectangle exactly as the
  drivability checker places it, any other shape as its road-aligned box); a dynamic obstacle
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
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path as FilePath

import numpy as np

from swerve.errors import ScenarioError, check_range
from swerve.obstacles import MotionChange, ObstacleTrack, TrackSamples, road_box
from swerve.planning import RoadLimits
from swerve.planning.peers.base import CommonRoadCase
from swerve.planning.types import road_frame_violation
from swerve.road import Path
from swerve.scenarios.run import CURVATURE_WINDOW_M, ROAD_BACK, Case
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

REPLAN_SPEED_TOL = 0.3
"""A predicted velocity departing this much [m/s] from the track's is a motion change."""
MOVING_SPEED = 0.1
"""A dynamic obstacle predicted slower than this [m/s] throughout is treated as static."""
CURVATURE_WINDOW = CURVATURE_WINDOW_M
"""Length [m] over which the road's curvature is averaged for its range (``swerve run``'s)."""
MAX_DURATION_S = 15.0
"""Longest default duration [s] (a long map with static obstacles only)."""
MAX_HEADING_OFFSET = math.radians(30.0)
"""Largest ego heading [rad] relative to its lanelet: beyond it the ego is not following it."""
DEFAULT_FRICTION = 0.9
UNDERGROUND_FRICTION = {"wet": 0.6, "snow": 0.3, "ice": 0.1}
"""Typical peak tyre-road friction of a named underground (dry asphalt: DEFAULT_FRICTION)."""
LANES = ("ego", "left", "right")
_SAMPLE = 0.5  # spacing [m] of resampled centre lines and bounds


class UnsupportedScenario(ScenarioError):
    """A CommonRoad scenario the planner cannot represent (refused, not planned)."""


@dataclass(frozen=True)
class InjectedObstacle:
    """A static box ``at_m`` [m] from the ego front bumper to its rear, along the lane."""

    at_m: float
    lane: str = "ego"  # centre of the ego lane, or of the lane left / right of it
    length_m: float = 4.5
    width_m: float = 1.8

    def __post_init__(self) -> None:
        check_range("obstacle at_m", self.at_m, 0.0, None, unit="m", err=ScenarioError)
        check_range("obstacle length_m", self.length_m, 0.0, 50.0, lo_open=True, unit="m",
                    err=ScenarioError)
        check_range("obstacle width_m", self.width_m, 0.0, 50.0, lo_open=True, unit="m",
                    err=ScenarioError)
        if self.lane not in LANES:
            raise ScenarioError(f"obstacle lane must be one of {', '.join(LANES)}, "
                                f"got {self.lane!r}")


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
    st = pp.initial_state
    k0 = int(st.time_step.start if hasattr(st.time_step, "start") else st.time_step)
    pos = _point(_attr(st, "position", pp))
    psi = _scalar(_attr(st, "orientation", pp))
    if speed_kmh is not None:
        v0 = check_range("speed_kmh", speed_kmh, 0.0, 250.0, lo_open=True, unit="km/h",
                         err=ScenarioError) / 3.6
    else:
        v0 = _scalar(_attr(st, "velocity", pp))
        if not 0.5 <= v0 <= 250.0 / 3.6:
            raise UnsupportedScenario(
                f"planning problem {pp.planning_problem_id}: initial velocity {v0:g} m/s: "
                f"swerve plans for a moving car (0.5 to 69.4 m/s); give speed_kmh")
    if duration_s is not None:
        duration_s = check_range("duration_s", duration_s, 0.0, 600.0, lo_open=True, unit="s",
                                 err=ScenarioError)
    mu = _friction(scenario, friction)
    injected = [o if isinstance(o, InjectedObstacle) else InjectedObstacle(**o)
                for o in obstacles]

    net = scenario.lanelet_network
    cog = pos  # CommonRoad's ST reference point
    ego_ll = _ego_lanelet(net, cog, psi)
    t_max = duration_s if duration_s is not None else MAX_DURATION_S
    goals = goal_lanelets(net, pp)
    route = _route(net, ego_ll, goals)
    road, chain, s_front0, y_off, dpsi, beyond_map, map_start = _road(
        net, ego_ll, cog, psi, veh, v0 * t_max + 250.0, route)
    s_rear0 = s_front0 - veh.length
    if not file_obstacles:
        for o in list(scenario.static_obstacles) + list(scenario.dynamic_obstacles):
            scenario.remove_obstacle(o)
    tracks, ignored, info = _file_tracks(scenario, road, s_front0, s_rear0, y_off, veh, k0)
    injected_ids = []
    for ob in injected:
        tr, oid = _inject(scenario, net, chain, road, s_front0, ob, len(tracks), k0,
                          _planning_problem_ids(planning_problems))
        tracks.append(tr)
        injected_ids.append(oid)
        info.append({"track": tr.id, "commonroad_id": oid, "kind": "injected",
                     "length_m": tr.length, "width_m": tr.width, "gap_m": tr.s0, "y_m": tr.y0,
                     "heading_rad": 0.0})
    if duration_s is not None:
        duration = duration_s
        stretch = (s_rear0, s_front0 + v0 * duration)
    else:
        # the default run also ends where the ego front bumper reaches the end of the mapped
        # road, or where the recording ends (``Case.map_end``, ``Case.recording_end``)
        duration = MAX_DURATION_S
        stretch = (s_rear0, min(s_front0 + v0 * duration, max(beyond_map, s_front0 + 1.0)))
    crossed = _check_intersections(net, chain, road, stretch)
    limits, dk = _limits_and_curvature(net, chain, road, stretch, v0, mu)
    if not limits.right + 0.5 * veh.width <= y_off <= limits.left - 0.5 * veh.width:
        raise UnsupportedScenario(
            f"the ego car (width {veh.width:g} m at {y_off:.2f} m from the centre line of "
            f"lanelet {ego_ll.lanelet_id}) does not fit between the road limits "
            f"({limits.right:.2f}, {limits.left:.2f}) m")

    sc_name = name or str(scenario.scenario_id)
    settings = _settings(sc_name, source, duration, vehicle, mu, limits, v0, y_off, plant)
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


# --- planning problem and states ---------------------------------------------------------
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
    d = getattr(pps, "planning_problem_dict", None)
    return {int(k) for k in d} if d is not None else {int(pps.planning_problem_id)}


def _attr(state, name: str, pp):
    v = getattr(state, name, None)
    if v is None:
        raise UnsupportedScenario(f"planning problem {pp.planning_problem_id}: the initial "
                                  f"state has no {name}")
    return v


def _scalar(v) -> float:
    """A number, or the midpoint of an interval."""
    if hasattr(v, "start") and hasattr(v, "end"):
        return 0.5 * (float(v.start) + float(v.end))
    return float(v)


def _point(p) -> np.ndarray:
    """A position, or the centre of an uncertain (shape-valued) one."""
    if hasattr(p, "center"):
        p = p.center
    return np.asarray(p, dtype=float).reshape(2)


def _friction(scenario, friction) -> float:
    if friction is not None:
        return check_range("friction", friction, 0.0, 1.5, lo_open=True, err=ScenarioError)
    env = getattr(getattr(scenario, "location", None), "environment", None)
    ug = getattr(getattr(env, "underground", None), "value", None)
    return UNDERGROUND_FRICTION.get(ug, DEFAULT_FRICTION)


# --- road --------------------------------------------------------------------------------
def _ego_lanelet(net, cog: np.ndarray, psi: float):
    """The lanelet under the ego CoG that points closest to its heading."""
    ids = net.find_lanelet_by_position([cog])[0]
    if not ids:
        raise UnsupportedScenario(f"no lanelet under the ego car at ({cog[0]:.2f}, "
                                  f"{cog[1]:.2f})")
    best, best_d = None, math.inf
    for i in ids:
        ll = net.find_lanelet_by_id(i)
        d = abs(_wrap(psi - ll.orientation_by_position(cog)))
        if d < best_d:
            best, best_d = ll, d
    if best_d > MAX_HEADING_OFFSET:
        raise UnsupportedScenario(
            f"the ego heading is {math.degrees(best_d):.0f} deg off lanelet "
            f"{best.lanelet_id} under it (at most {math.degrees(MAX_HEADING_OFFSET):.0f} deg)")
    return best


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _heading(v: np.ndarray) -> np.ndarray:
    d = np.diff(v, axis=0)
    return np.arctan2(d[:, 1], d[:, 0])


def _pick(net, ids, ref_heading: float, forward: bool):
    """Of several successors (predecessors), the one whose heading changes least."""
    best, best_d = None, math.inf
    for i in ids:
        ll = net.find_lanelet_by_id(i)
        c = ll.center_vertices
        h = _heading(c)
        d = abs(_wrap(float(h[-1] if forward else h[0]) - ref_heading))
        if d < best_d:
            best, best_d = ll, d
    return best


def _route(net, ego_ll, goal_ids: set[int], max_hops: int = 200) -> set[int]:
    """Lanelet ids of the shortest successor chain from the ego lanelet to a goal lanelet
    (breadth first), or the empty set when no goal is reachable."""
    if not goal_ids:
        return set()
    parent = {ego_ll.lanelet_id: None}
    frontier = [ego_ll.lanelet_id]
    for _ in range(max_hops):
        nxt = []
        for i in frontier:
            if i in goal_ids:
                out = set()
                while i is not None:
                    out.add(i)
                    i = parent[i]
                return out
            for j in net.find_lanelet_by_id(i).successor or ():
                if j not in parent:
                    parent[j] = i
                    nxt.append(j)
        if not nxt:
            break
        frontier = nxt
    return set()


def goal_lanelets(net, pp) -> set[int]:
    """The planning problem's goal lanelets: those it names, else those under its goal
    positions' centres (empty when the goal has no position)."""
    ids: set[int] = set()
    named = getattr(pp.goal, "lanelets_of_goal_position", None) or {}
    for v in named.values():
        ids.update(int(i) for i in v)
    if ids:
        return ids
    for st in pp.goal.state_list:
        pos = getattr(st, "position", None)
        c = getattr(pos, "center", None)
        if c is None:
            continue
        for found in net.find_lanelet_by_position([np.asarray(c, dtype=float)]):
            ids.update(int(i) for i in found)
    return ids


def _chain(net, ego_ll, back: float, ahead: float, route: set[int] | None = None):
    """Lanelets from behind the ego lanelet to ahead of it, at least ``back``/``ahead`` m: at a
    fork the successor on ``route`` (towards the goal), else the one going straight on."""
    chain = [ego_ll]
    seen = {ego_ll.lanelet_id}
    length = float(np.sum(np.hypot(*np.diff(ego_ll.center_vertices, axis=0).T)))
    got = length
    cur = ego_ll
    while got < ahead + length and cur.successor:
        on_route = [i for i in cur.successor if route and i in route]
        nxt = _pick(net, on_route or cur.successor,
                    float(_heading(cur.center_vertices)[-1]), True)
        if nxt is None or nxt.lanelet_id in seen:
            break
        seen.add(nxt.lanelet_id)
        chain.append(nxt)
        got += float(np.sum(np.hypot(*np.diff(nxt.center_vertices, axis=0).T)))
        cur = nxt
    got, cur = length, ego_ll
    while got < back + length and cur.predecessor:
        prv = _pick(net, cur.predecessor, float(_heading(cur.center_vertices)[0]), False)
        if prv is None or prv.lanelet_id in seen:
            break
        seen.add(prv.lanelet_id)
        chain.insert(0, prv)
        got += float(np.sum(np.hypot(*np.diff(prv.center_vertices, axis=0).T)))
        cur = prv
    return chain


def _road(net, ego_ll, cog, psi, veh, ahead: float, route: set[int] | None = None):
    """(road, chain, s_front0, lateral offset, heading offset, stations where the map ends and
    where it starts)."""
    chain = _chain(net, ego_ll, ROAD_BACK + 50.0, ahead, route)
    pts = [chain[0].center_vertices]
    for ll in chain[1:]:
        c = ll.center_vertices
        pts.append(c[1:] if np.allclose(c[0], pts[-1][-1], atol=1e-6) else c)
    pts = np.concatenate(pts)
    full = Path.from_waypoints(pts[:, 0], pts[:, 1], ds=0.1)
    s_cg = full.project(cog[0], cog[1]).s
    s0 = s_cg + veh.cog_to_front - ROAD_BACK
    s = np.arange(s0, s_cg + veh.cog_to_front + ahead + 0.5 * _SAMPLE, _SAMPLE)
    x, y, _ = full.pose(s)
    road = Path.from_waypoints(x, y, ds=0.1)
    pr = road.project(cog[0], cog[1])
    map_end = float(full.s[-1]) - s0
    map_start = float(full.s[0]) - s0
    return (road, chain, pr.s + veh.cog_to_front, pr.e, _wrap(psi - pr.psi_path), map_end,
            map_start)


def _densify(v: np.ndarray, step: float = _SAMPLE) -> np.ndarray:
    """A polyline with extra vertices so that no segment is longer than ``step``."""
    out = [v[:1]]
    for a, b in zip(v[:-1], v[1:], strict=True):
        n = max(1, int(math.ceil(float(np.hypot(*(b - a))) / step)))
        u = np.linspace(0.0, 1.0, n + 1)[1:, None]
        out.append(a + u * (b - a))
    return np.concatenate(out)


def _outer(net, ll, side: str):
    """The ego-``side`` bound of the outermost lanelet beside ``ll`` (any driving direction)."""
    cur, same, seen = ll, True, {ll.lanelet_id}
    while True:
        go_left = (side == "left") == same  # the neighbour on the ego's side of ``cur``
        nid = cur.adj_left if go_left else cur.adj_right
        if nid is None or nid in seen:
            break
        nsame = cur.adj_left_same_direction if go_left else cur.adj_right_same_direction
        seen.add(nid)
        cur, same = net.find_lanelet_by_id(nid), same == bool(nsame)
    left_bound = (side == "left") == same
    return cur, same, cur.left_vertices if left_bound else cur.right_vertices


def _neighbour(net, ll, side: str):
    """The lanelet directly ``side`` of ``ll`` (ego's sense), or None."""
    nid = ll.adj_left if side == "left" else ll.adj_right
    return None if nid is None else net.find_lanelet_by_id(nid)


def _limits_and_curvature(net, chain, road: Path, stretch, v0: float, mu: float):
    """(RoadLimits over the stretch, largest departure [1/m] of the windowed curvature)."""
    lo, hi = stretch
    lefts, rights = [], []
    for ll in chain:
        a, b = _stations(road, ll)
        if b < lo or a > hi:
            continue
        for side, acc in (("left", lefts), ("right", rights)):
            _, _, bound = _outer(net, ll, side)
            s, e = road.to_frenet(*_densify(bound).T)
            keep = (s >= lo) & (s <= hi)
            acc.append(e[keep])
    left = np.concatenate(lefts)
    right = np.concatenate(rights)
    if left.size == 0 or right.size == 0:
        raise UnsupportedScenario("road: no lanelet bound along the stretch the run uses")
    # the planner's constant curvature: the mean over the stretch
    _, _, p_lo = road.pose_at(lo)
    _, _, p_hi = road.pose_at(hi)
    kappa = (p_hi - p_lo) / (hi - lo)
    h = 0.5 * CURVATURE_WINDOW
    s = np.arange(lo + h, max(hi - h, lo + h) + 1e-9, 1.0)
    kw = road.mean_curvature(s, CURVATURE_WINDOW)
    dk = float(np.max(np.abs(kw - kappa)))
    k_lo, k_hi = float(min(np.min(kw), kappa)), float(max(np.max(kw), kappa))
    left, right = float(np.min(left)), float(np.max(right))
    check_road_bounds(k_lo, k_hi, left, right, v0, mu)
    return RoadLimits(left=left, right=right, curvature=float(kappa), curvature_min=k_lo,
                      curvature_max=k_hi), dk


def check_road_bounds(k_lo: float, k_hi: float, left: float, right: float, v0: float,
                      mu: float) -> None:
    """Refuse a road where the planner's closed form cannot hold
    (:func:`swerve.planning.types.road_frame_violation`)."""
    why = road_frame_violation(k_lo, k_hi, left, right, v0, mu)
    if why is not None:
        raise UnsupportedScenario(f"road: {why}")


def _stations(road: Path, ll) -> tuple[float, float]:
    """Road stations of a lanelet's centre line start and end."""
    s, _ = road.to_frenet(ll.center_vertices[[0, -1], 0], ll.center_vertices[[0, -1], 1])
    return float(s[0]), float(s[1])


def _check_intersections(net, chain, road: Path, stretch) -> list[int]:
    """The intersections the route runs straight through (ids); refuse a route that turns
    inside one (the planner plans a lateral shift on a lane that goes on, not a turn)."""
    turn: dict[int, tuple[int, str]] = {}
    through: dict[int, int] = {}
    for inter in net.intersections:
        for inc in inter.incomings:
            for kind in ("left", "right"):
                for i in getattr(inc, f"successors_{kind}") or set():
                    turn[i] = (inter.intersection_id, kind)
            for i in (inc.successors_straight or set()) | (inc.incoming_lanelets or set()):
                through[i] = inter.intersection_id
        for i in inter.crossings or set():
            through[i] = inter.intersection_id
    lo, hi = stretch
    crossed: list[int] = []
    for ll in chain:
        a, b = _stations(road, ll)
        if b < lo or a > hi:
            continue
        i = ll.lanelet_id
        if i in turn:
            inter, kind = turn[i]
            raise UnsupportedScenario(
                f"road: the route turns {kind} inside intersection {inter} (lanelet {i}) "
                f"within the {hi - lo:.0f} m the run uses: the planner plans a lateral shift "
                f"on a lane that goes on, not a turn")
        if i in through and through[i] not in crossed:
            crossed.append(through[i])
    return crossed


# --- obstacles ---------------------------------------------------------------------------
def _shape_points(shape) -> np.ndarray:
    """Boundary points (world frame) of a commonroad-io shape, edges densified."""
    from commonroad.geometry.shape import Circle, ShapeGroup

    if isinstance(shape, ShapeGroup):
        return np.concatenate([_shape_points(s) for s in shape.shapes])
    if isinstance(shape, Circle):
        a = np.linspace(0.0, 2.0 * math.pi, 65)
        return np.asarray(shape.center) + shape.radius * np.column_stack((np.cos(a), np.sin(a)))
    v = np.asarray(shape.vertices, dtype=float)
    if not np.allclose(v[0], v[-1]):
        v = np.vstack([v, v[:1]])
    return _densify(v, 0.25)


def _frenet_box(road: Path, shape):
    """(s_min, s_max, y_min, y_max) of a world-frame shape on the road."""
    p = _shape_points(shape)
    s, e = road.to_frenet(p[:, 0], p[:, 1])
    return float(np.min(s)), float(np.max(s)), float(np.min(e)), float(np.max(e))


def _states(o, k0: int):
    """(time steps, centres, orientations) of an obstacle from its initial state on."""
    sts = [o.initial_state]
    pred = getattr(o, "prediction", None)
    traj = getattr(pred, "trajectory", None)
    if traj is not None:
        sts += list(traj.state_list)
    ks, ps, hs = [], [], []
    for st in sts:
        k = int(st.time_step.start if hasattr(st.time_step, "start") else st.time_step)
        if k < k0 or (ks and k <= ks[-1]):
            continue
        ks.append(k)
        ps.append(_point(st.position))
        hs.append(_scalar(getattr(st, "orientation", 0.0) or 0.0))
    return np.array(ks), np.array(ps).reshape(-1, 2), np.array(hs)


def _piecewise(t: np.ndarray, P: np.ndarray, tol: float = REPLAN_SPEED_TOL):
    """Segments (t_start, v) of a piecewise-constant velocity through the samples P(t)."""
    n = len(t) - 1
    v = np.diff(P, axis=0) / np.diff(t)[:, None]  # interval velocities
    segs = []
    a = 0
    while a < n:
        b = a + 1
        while b < n:
            sec = (P[b + 1] - P[a]) / (t[b + 1] - t[a])
            if np.max(np.hypot(*(v[a:b + 1] - sec).T)) > tol:
                break
            b += 1
        segs.append((float(t[a]), (P[b] - P[a]) / (t[b] - t[a])))
        a = b
    if np.hypot(*(v[-1] - segs[-1][1])) > tol:  # constant velocity after the prediction
        segs.append((float(t[-1]), v[-1]))
    return segs


def _file_tracks(scenario, road: Path, s_front0: float, s_rear0: float, y_off: float, veh,
                 k0: int):
    """Tracks of every obstacle of the file (ahead, alongside and behind), the ones left out
    (no state in the run's time), and a description of each track."""
    from commonroad.geometry.shape import Rectangle

    dt = float(scenario.dt)
    tracks, ignored, info = [], [], []
    for o in list(scenario.static_obstacles) + list(scenario.dynamic_obstacles):
        oid = int(o.obstacle_id)
        ks, P, hs = _states(o, k0)
        if len(ks) == 0:
            ignored.append({"id": oid, "reason": "no state at or after the planning problem's "
                                                 "initial time step"})
            continue
        t = (ks - k0) * dt
        shape = o.obstacle_shape
        rect = isinstance(shape, Rectangle)
        dynamic = hasattr(o, "prediction")  # a DynamicObstacle (recorded or predicted)
        # the footprint centre and yaw at each state (a rectangle's own offset and orientation,
        # as the drivability checker places it)
        if rect:
            c, so = np.asarray(shape.center, dtype=float), float(shape.orientation)
            ca, sa = np.cos(hs), np.sin(hs)
            C = np.column_stack((P[:, 0] + ca * c[0] - sa * c[1], P[:, 1] + sa * c[0] + ca * c[1]))
            yaw_w = np.unwrap(hs + so)
        else:
            C, yaw_w = P, np.unwrap(hs)
        S, E = road.to_frenet(C[:, 0], C[:, 1])
        F = np.column_stack((S, E))
        V = np.diff(F, axis=0) / np.diff(t)[:, None] if len(t) > 1 else np.zeros((0, 2))
        moving = len(ks) > 1 and float(np.max(np.hypot(V[:, 0], V[:, 1]))) > MOVING_SPEED
        _, _, p_road = road.pose(S)
        yaw_rel = np.unwrap(np.asarray(yaw_w - p_road, dtype=float))
        heading = _wrap(float(yaw_rel[0]))
        if rect:  # the exact rectangle
            L, W = float(shape.length), float(shape.width)
        else:  # any other shape: its road-aligned box at its first state (conservative)
            world = shape.rotate_translate_local(P[0], float(hs[0]))
            s_min, s_max, y_min, y_max = _frenet_box(road, world)
            L, W = s_max - s_min, y_max - y_min
            F[:, 0] += 0.5 * (s_min + s_max) - F[0, 0]
            F[:, 1] += 0.5 * (y_min + y_max) - F[0, 1]
            yaw_rel = np.zeros_like(yaw_rel)
            heading = 0.0
        vx0 = vy0 = 0.0
        changes = ()
        s_c0, y_c0 = float(F[0, 0]), float(F[0, 1])
        if moving:
            segs = _piecewise(t, F)
            vx0, vy0 = (float(c) for c in segs[0][1])
            s_c0 -= vx0 * t[0]  # the model back to t = 0 if it appears later
            y_c0 -= vy0 * t[0]
            changes = tuple(MotionChange(ts, float(vv[0]), float(vv[1])) for ts, vv in segs[1:])
        elif dynamic and len(ks) == 1:  # no prediction: constant velocity from its state
            speed = _scalar(getattr(o.initial_state, "velocity", 0.0) or 0.0)
            vx0, vy0 = speed * math.cos(yaw_rel[0]), speed * math.sin(yaw_rel[0])
            s_c0 -= vx0 * t[0]
            y_c0 -= vy0 * t[0]
        samples = TrackSamples(t=t, s=F[:, 0] - s_front0, y=F[:, 1], yaw=yaw_rel)
        # the checker's rule: a dynamic obstacle exists from its first to its last state
        t_vanish = float(t[-1]) if dynamic else math.inf
        t_appear = float(t[0]) if dynamic else 0.0
        half_l, half_w = (0.5 * float(d) for d in road_box(L, W, yaw_rel[0]))
        if (t_appear <= 0.0 and F[0, 0] - half_l < s_front0 and F[0, 0] + half_l > s_rear0
                and F[0, 1] - half_w < y_off + 0.5 * veh.width
                and F[0, 1] + half_w > y_off - 0.5 * veh.width):
            raise UnsupportedScenario(f"obstacle {oid} overlaps the ego car at t = 0")
        tr = ObstacleTrack(id=oid, length=L, width=W, s0=s_c0 - 0.5 * L - s_front0,
                           y0=y_c0, v_x=vx0, v_y=vy0, detected_at=t_appear, changes=changes,
                           heading=None if moving else heading, t_appear=t_appear,
                           t_vanish=t_vanish, samples=samples)
        tracks.append(tr)
        where = ("behind" if F[0, 0] + half_l < s_rear0 else
                 "alongside" if F[0, 0] - half_l < s_front0 else "ahead")
        info.append({"track": tr.id, "commonroad_id": oid,
                     "kind": "dynamic" if moving else "static", "length_m": L, "width_m": W,
                     "gap_m": tr.s0, "y_m": tr.y0, "heading_rad": heading, "at_start": where,
                     "t_appear_s": t_appear,
                     "t_vanish_s": t_vanish if math.isfinite(t_vanish) else None})
    return tracks, ignored, info


def recording_end(tracks) -> float:
    """When the file's recorded time ends [s]: the last state of its dynamic obstacles (inf
    when it records none)."""
    ends = [tr.t_vanish for tr in tracks if math.isfinite(tr.t_vanish)]
    return max(ends) if ends else math.inf


def _inject(scenario, net, chain, road: Path, s_front0: float, ob: InjectedObstacle,
            index: int, k0: int, reserved: set[int]):
    """An injected static obstacle: its track, and its StaticObstacle added to ``scenario``."""
    from commonroad.geometry.shape import Rectangle
    from commonroad.scenario.obstacle import ObstacleType, StaticObstacle
    from commonroad.scenario.state import InitialState

    s_c = s_front0 + ob.at_m + 0.5 * ob.length_m
    y = 0.0
    if ob.lane != "ego":
        host = None
        for ll in chain:
            a, b = _stations(road, ll)
            if a <= s_c <= b:
                host = ll
                break
        if host is None:
            raise ScenarioError(f"obstacle at_m {ob.at_m:g}: beyond the end of the map")
        nb = _neighbour(net, host, ob.lane)  # a chain lanelet runs the ego's way
        if nb is None:
            raise ScenarioError(f"obstacle lane {ob.lane!r}: no lane {ob.lane} of the ego lane "
                                f"(lanelet {host.lanelet_id}) at at_m {ob.at_m:g} m")
        cs, ce = road.to_frenet(*_densify(nb.center_vertices).T)
        order = np.argsort(cs)
        y = float(np.interp(s_c, cs[order], ce[order]))
    x_w, y_w = road.from_frenet(s_c, y)
    _, _, p_w = road.pose_at(s_c)
    oid = scenario.generate_object_id()
    while oid in reserved:  # planning problem ids share the id space
        oid = scenario.generate_object_id()
    scenario.add_objects(StaticObstacle(
        oid, ObstacleType.UNKNOWN, Rectangle(ob.length_m, ob.width_m),
        InitialState(time_step=k0, position=np.array([float(x_w), float(y_w)]),
                     orientation=float(p_w), velocity=0.0, acceleration=0.0, yaw_rate=0.0,
                     slip_angle=0.0)))
    tr = ObstacleTrack(id=int(oid), length=ob.length_m, width=ob.width_m, s0=ob.at_m, y0=y)
    return tr, int(oid)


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
            "ego": EgoTable(speed_kmh=3.6 * v0, lateral_offset_m=y_off),
            "planner": PlannerTable(),
            "plant": PlantTable(model=plant or "single-track"),
        }
    except ValidationError as e:
        raise ScenarioError(f"{source or name}: {_first_error(e)}") from None
    return Scenario.model_construct(obstacle=[], **tables)


__all__ = ["InjectedObstacle", "LANES", "REPLAN_SPEED_TOL", "UnsupportedScenario",
           "case_from_commonroad", "load_commonroad", "read_commonroad"]
