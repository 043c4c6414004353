"""CommonRoad export of a run and the commonroad-drivability-checker oracles.

**Export** (:func:`write_commonroad`): the executed ego trajectory as a CommonRoad solution file
(single-track ``ST`` states: the CoG position, see :func:`.commonroad_build.solution_trajectory`)
and the scenario it was judged against (built from the run for a TOML run), so that both load in
CommonRoad tools.

**Oracles** (:func:`commonroad_oracles`), independent of swerve's own footprint check: the ego
footprint (the vehicle's length x width rectangle at the logged footprint centre, with its yaw)
against the CommonRoad scenario with commonroad-drivability-checker objects.

- *Collision* is checked **continuously**, not at the scenario's 0.1 s steps (at 25 m/s the car
  moves 2.5 m per step, more than a parked car's width): the ego footprint and each obstacle on
  the run's log grid (10 ms), obstacles interpolated linearly between their CommonRoad states,
  each consecutive pair of boxes merged into the drivability checker's OBB sum
  (``trajectory_preprocess_obb_sum``: one oriented box enclosing both), and the swept boxes put
  through one ``CollisionChecker`` query. OBB sums over-approximate the swept area, so no contact
  is missed (a rotating corner leaves the sum of its end boxes by at most r dpsi^2 / 8 < 1e-5 m on
  a 10 ms step); an interval whose swept boxes touch is bisected, testing exact boxes at the ends
  and smaller OBB sums between (``_obb_sum``: in the first box's orientation, as the checker's
  own merge is axis-aligned for a box as wide as long), until the boxes move less than
  ``RESOLUTION`` over it: contact is
  then declared when they still touch (a gap below 1 mm may count as contact;
  ``contact_confirmed`` is False when no overlap of the exact boxes was seen). Obstacles that
  are not exact-state rectangles (uncertain states, other shapes, set-based predictions) are
  swept conservatively by the convex hull of consecutive occupancies (their contacts are never
  "confirmed"). The plain 0.1 s check (``create_collision_checker`` on
  the scenario, the ego at the scenario steps) is reported beside it as ``discrete_collision_free``.
- *Road compliance*: the swept ego boxes against the road boundary of the lanelet network
  (``create_road_boundary_obstacle``, method ``obb_rectangles``: thin boxes along the contour of
  the union of all lanelets, so no false contacts between adjacent lanelets; open lane ends), and
  the ego footprint enclosed in the road polygon (``create_road_polygons``, ``whole_polygon``) at
  every log step, which also catches a start off the road or an exit through an open lane end.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely

try:
    import commonroad_dc.pycrcc as pycrcc
    from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
    from commonroad.common.solution import CommonRoadSolutionWriter
    from commonroad.geometry.shape import Polygon, Rectangle, ShapeGroup
    from commonroad.planning.planning_problem import PlanningProblemSet
    from commonroad.prediction.prediction import TrajectoryPrediction
    from commonroad.scenario.obstacle import DynamicObstacle
    from commonroad.scenario.scenario import Location
    from commonroad_dc.boundary.boundary import (
        create_road_boundary_obstacle,
        create_road_polygons,
    )
    from commonroad_dc.collision.collision_detection.pycrcc_collision_dispatch import (
        create_collision_checker,
        create_collision_object,
    )
    from commonroad_dc.collision.trajectory_queries.trajectory_queries import (
        trajectory_enclosure_polygons_static,
        trajectory_preprocess_obb_sum,
    )
except ImportError as e:  # pragma: no cover - the commonroad extra is missing
    raise ImportError(f"swerve's CommonRoad oracles need the commonroad extra "
                      f"(pip install swerve[commonroad]): {e}") from None

from swerve.errors import ParameterError
from swerve.geometry import rectangle_corners, rectangles
from swerve.scenarios.case import CommonRoadCase
from swerve.scenarios.commonroad_build import (
    BUILT_SOURCE,
    OBSTACLE_ID0,
    commonroad_case_for_run,
    initial_step,
    solution_for_run,
    vehicle_type_for,
)

RESOLUTION = 1e-3
"""Contact resolution [m]: swept boxes still touching when they move less than this count as
contact."""
BOUNDARY_METHOD = "obb_rectangles"
"""``create_road_boundary_obstacle`` method of the road compliance check."""
SOLUTION_FILE = "commonroad_solution.xml"
SCENARIO_FILE = "commonroad_scenario.xml"
_T_EPS = 1e-9  # [s], time comparisons on the log grid


@dataclass(frozen=True)
class EgoMotion:
    """The executed ego footprint: centre and yaw on a uniform time grid, and its size (SI)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    length: float
    width: float

    def __post_init__(self) -> None:
        n = len(self.t)
        if n < 2:
            raise ParameterError(f"ego.t: need at least 2 samples, got {n}")
        for name in ("t", "x", "y", "yaw"):
            a = getattr(self, name)
            if len(a) != n:
                raise ParameterError(f"ego.{name}: {len(a)} samples, ego.t has {n}")
            if not np.all(np.isfinite(a)):
                raise ParameterError(f"ego.{name} must be finite")
        dt = np.diff(self.t)
        if np.any(dt <= 0.0) or np.max(np.abs(dt - dt[0])) > 1e-6 * dt[0]:
            raise ParameterError("ego.t must increase uniformly")
        for name in ("length", "width"):
            if not getattr(self, name) > 0.0:
                raise ParameterError(f"ego.{name} must be > 0, got {getattr(self, name)!r}")

    @property
    def h(self) -> float:
        """Grid step [s]."""
        return float(self.t[1] - self.t[0])

    @property
    def radius(self) -> float:
        """Half diagonal of the footprint [m]."""
        return 0.5 * math.hypot(self.length, self.width)

    def pose(self, t: float) -> tuple[float, float, float]:
        """Footprint centre and yaw at ``t`` (linear between samples)."""
        return (float(np.interp(t, self.t, self.x)), float(np.interp(t, self.t, self.y)),
                float(np.interp(t, self.t, self.yaw)))

    def box(self, t: float) -> pycrcc.RectOBB:
        """The footprint at ``t``."""
        x, y, p = self.pose(t)
        return pycrcc.RectOBB(0.5 * self.length, 0.5 * self.width, p, x, y)

    def tvo(self) -> pycrcc.TimeVariantCollisionObject:
        """The footprint at every grid step (time index = grid index)."""
        out = pycrcc.TimeVariantCollisionObject(0)
        hl, hw = 0.5 * self.length, 0.5 * self.width
        for x, y, p in zip(self.x.tolist(), self.y.tolist(), self.yaw.tolist(), strict=True):
            out.append_obstacle(pycrcc.RectOBB(hl, hw, p, x, y))
        return out


def ego_motion(run) -> EgoMotion:
    """The executed ego footprint of a run (``run.ego_centre`` at the log times)."""
    cx, cy, yaw = (np.asarray(a, dtype=float) for a in run.ego_centre)
    t = np.asarray(run.sim.t, dtype=float)
    veh = run.summary["vehicle"]
    return EgoMotion(t - t[0], cx, cy, np.unwrap(yaw), float(veh["length_m"]),
                     float(veh["width_m"]))


def _sweep(tvo):
    """Drivability checker's OBB sum of a box trajectory (index k encloses steps k and k+1)."""
    if tvo.time_end_idx() == tvo.time_start_idx():
        return tvo
    return trajectory_preprocess_obb_sum(tvo)[0]


class _Obstacle:
    """One CommonRoad obstacle on the ego grid: its boxes, their sweep, its pose at any time."""

    def __init__(self, obs, ego: EgoMotion, k0: int, dt: float):
        self.id = int(obs.obstacle_id)
        self.kind = "static"
        self.h = ego.h
        self.static_obj = None
        self.tvo = self.swept = None
        t_grid = ego.t
        if not isinstance(obs, DynamicObstacle):
            self.static_obj = create_collision_object(obs)
            return
        states = [obs.initial_state]
        pred = obs.prediction
        if isinstance(pred, TrajectoryPrediction):
            states += list(pred.trajectory.state_list)
            steps = np.array([s.time_step for s in states], dtype=float)
        else:  # no prediction, or a set-based one: occupancies only
            steps = np.array([obs.initial_state.time_step]
                             + ([] if pred is None else [o.time_step for o in pred.occupancy_set]),
                             dtype=float)
        ts = (steps - k0) * dt
        inside = (t_grid >= ts[0] - _T_EPS) & (t_grid <= ts[-1] + _T_EPS)
        self.j0 = int(np.argmax(inside)) if inside.any() else None
        if self.j0 is None:
            return  # never present while the ego drives
        jj = np.flatnonzero(inside)
        shape = obs.obstacle_shape
        exact = isinstance(shape, Rectangle) and len(states) == len(steps) and all(
            isinstance(s.position, np.ndarray) and isinstance(s.orientation, float | int)
            for s in states)
        if exact:
            self.kind = "pose"
            c = np.array([s.position for s in states], dtype=float)
            o = np.unwrap(np.array([float(s.orientation) for s in states]))
            cx, cy = shape.center
            o_shape = float(shape.orientation)
            self.ts = ts
            self.x = c[:, 0] + np.cos(o) * cx - np.sin(o) * cy
            self.y = c[:, 1] + np.sin(o) * cx + np.cos(o) * cy
            self.yaw = o + o_shape
            self.hl, self.hw = 0.5 * shape.length, 0.5 * shape.width
            self.radius = math.hypot(self.hl, self.hw)
            self.tvo = pycrcc.TimeVariantCollisionObject(self.j0)
            for t in t_grid[jj].tolist():
                self.tvo.append_obstacle(self.box(t))
        else:
            # conservative: the convex hull of the occupancies at the two steps around each time
            self.kind = "hull"
            occ = {}
            for s in steps.astype(int).tolist():
                o = obs.occupancy_at_time(s)
                occ[s] = None if o is None else _shapely(o.shape)
            self.tvo = pycrcc.TimeVariantCollisionObject(self.j0)
            ks = np.floor(t_grid[jj] / dt + _T_EPS).astype(int) + k0
            ks = np.maximum(np.minimum(ks, int(steps[-1]) - 1), int(steps[0]))
            hulls = {}
            for k in ks.tolist():
                if k not in hulls:
                    geo = [g for g in (occ.get(k), occ.get(k + 1)) if g is not None]
                    hull = geo[0].union(geo[-1]).convex_hull
                    hulls[k] = create_collision_object(
                        Polygon(np.asarray(hull.exterior.coords)[:-1]))
                self.tvo.append_obstacle(hulls[k])
        self.swept = _sweep(self.tvo) if self.kind == "pose" else self.tvo

    def collision_object(self):
        """What goes into the collision checker (swept boxes, hulls, or the static shape)."""
        return self.static_obj if self.kind == "static" else self.swept

    def present(self, t: float) -> bool:
        """Whether the obstacle exists at ``t``."""
        if self.kind == "static":
            return True
        if self.tvo is None:
            return False
        return self.tvo.time_start_idx() <= self._index(t) <= self.tvo.time_end_idx()

    def _index(self, t: float) -> int:
        return int(math.floor(t / self.h + _T_EPS))

    def box(self, t: float):
        """The obstacle at ``t``: an exact box (``pose``), its hull or its static shape."""
        if self.kind == "static":
            return self.static_obj
        if self.kind == "hull":
            return self.tvo.obstacle_at_time(self._index(t))
        x, y, p = (float(np.interp(t, self.ts, a)) for a in (self.x, self.y, self.yaw))
        return pycrcc.RectOBB(self.hl, self.hw, p, x, y)

    def motion(self, ta: float, tb: float) -> float:
        """Upper bound [m] on how far any point of the obstacle moves over [ta, tb]."""
        if self.kind != "pose":
            return 0.0
        xa, ya, pa = (float(np.interp(ta, self.ts, a)) for a in (self.x, self.y, self.yaw))
        xb, yb, pb = (float(np.interp(tb, self.ts, a)) for a in (self.x, self.y, self.yaw))
        return math.hypot(xb - xa, yb - ya) + self.radius * abs(pb - pa)


def _shapely(shape):
    """A commonroad-io shape (a shape group too) as one shapely geometry."""
    if isinstance(shape, ShapeGroup):
        return shapely.unary_union([_shapely(s) for s in shape.shapes])
    return shape.shapely_object


def _ego_motion_bound(ego: EgoMotion, ta: float, tb: float) -> float:
    """Upper bound [m] on how far any point of the ego footprint moves over [ta, tb]."""
    xa, ya, pa = ego.pose(ta)
    xb, yb, pb = ego.pose(tb)
    return math.hypot(xb - xa, yb - ya) + ego.radius * abs(pb - pa)


def _obb_sum(a, b):
    """One oriented box enclosing boxes a and b (pycrcc RectOBBs), in a's orientation: over a
    log step a box turns little, so this is tight. (The drivability checker's own
    ``RectOBB.merge`` is axis-aligned for a box at least as wide as long: a 2.8 x 2.9 m box at
    0.4 rad came out 3.8 x 3.7 m, a contact 1.1 m away.)"""
    o = a.orientation()
    ux, uy = math.cos(o), math.sin(o)
    pts = np.concatenate([rectangle_corners(*box.center(), box.orientation(), 2.0 * box.r_x(),
                                            2.0 * box.r_y())[0] for box in (a, b)])
    pu, pv = pts @ np.array([ux, uy]), pts @ np.array([-uy, ux])
    mu_, mv = 0.5 * (pu.min() + pu.max()), 0.5 * (pv.min() + pv.max())
    return pycrcc.RectOBB(0.5 * float(pu.max() - pu.min()), 0.5 * float(pv.max() - pv.min()), o,
                          float(mu_ * ux - mv * uy), float(mu_ * uy + mv * ux))


def _first_contact(ego: EgoMotion, other_at, other_motion, ta: float, tb: float):
    """Contacts in [ta, tb] by bisection on OBB sums: (first time the boxes overlap or come
    within RESOLUTION, first time they are seen overlapping or None); None if neither."""
    first = None
    stack = [(ta, tb)]
    while stack:
        a, b = stack.pop()
        ea, oa = ego.box(a), other_at(a)
        if ea.collide(oa):
            return (a if first is None else first), a
        eb, ob = ego.box(b), other_at(b)
        swept_o = _obb_sum(oa, ob) if isinstance(oa, pycrcc.RectOBB) and oa is not ob else oa
        if not _obb_sum(ea, eb).collide(swept_o):
            continue
        if _ego_motion_bound(ego, a, b) + other_motion(a, b) <= RESOLUTION:
            if eb.collide(ob):
                return (b if first is None else first), b
            first = a if first is None else first  # within RESOLUTION: contact, unless...
            continue  # ...a real overlap follows, keep looking
        m = 0.5 * (a + b)
        stack += [(m, b), (a, m)]  # earlier half first
    return None if first is None else (first, None)


def _scan(ego: EgoMotion, hits) -> tuple[float | None, object, bool | None]:
    """First contact over candidate intervals ``(j, target, at, motion, ta_only)`` in time
    order: its time, its target, and whether overlapping boxes were seen (None: no contact)."""
    first, who, j_seen = None, None, None
    for j, target, at, motion, ta_only in hits:
        if j_seen is not None and j > j_seen:
            break  # overlap seen in an earlier interval: the earliest contact is known
        ta = float(ego.t[j])
        tb = ta if ta_only else float(ego.t[j + 1])
        res = _first_contact(ego, at, motion, ta, tb)
        if res is None:
            continue
        if first is None or res[0] < first:
            first, who = res[0], target
        if res[1] is not None and j_seen is None:
            j_seen = j
    return first, who, None if first is None else j_seen is not None


def _step_objects(obj, j: int):
    """The object of a TVO (or a static object) at grid index j."""
    if isinstance(obj, pycrcc.TimeVariantCollisionObject):
        if obj.time_start_idx() <= j <= obj.time_end_idx():
            return obj.obstacle_at_time(j)
        return None
    return obj


def check_collisions(scenario, ego: EgoMotion, k0: int = 0) -> dict:
    """Continuous collision check of the ego footprint against every obstacle of ``scenario``
    (sim time t is CommonRoad step ``k0 + t / dt``)."""
    dt = float(scenario.dt)
    obstacles, errors = [], []
    for o in scenario.obstacles:
        try:  # one obstacle the checker cannot take must not cost the others
            ob = _Obstacle(o, ego, k0, dt)
            if ob.kind == "static" or ob.tvo is not None:
                if ob.collision_object() is None:
                    raise ParameterError("no collision object for its shape")
                obstacles.append(ob)
        except Exception as e:  # noqa: BLE001 - reported per obstacle
            errors.append({"obstacle_id": int(o.obstacle_id),
                           "error": f"{type(e).__name__}: {e}"})
    ego_tvo = ego.tvo()
    ego_swept = _sweep(ego_tvo)
    cc = pycrcc.CollisionChecker()
    for ob in obstacles:
        cc.add_collision_object(ob.collision_object())
    first, who, confirmed, candidates = None, None, None, 0
    if cc.collide(ego_swept):
        hits = []
        for ob in obstacles:
            obj = ob.collision_object()
            if not obj.collide(ego_swept):
                continue
            for j in range(len(ego.t) - 1):
                other = _step_objects(obj, j)
                if other is not None and ego_swept.obstacle_at_time(j).collide(other):
                    ta, tb = float(ego.t[j]), float(ego.t[j + 1])
                    # an obstacle's last (or first) step: exact check only
                    hits.append((j, ob, ob.box, ob.motion,
                                 not (ob.present(ta) and ob.present(tb))))
        hits.sort(key=lambda h: (h[0], h[1].id))
        candidates = len(hits)
        first, who, confirmed = _scan(ego, hits)
        if who is not None and who.kind == "hull":
            confirmed = False  # an over-approximated occupancy
    # the plain check at the scenario's time steps, for comparison
    steps = np.arange(0.0, float(ego.t[-1]) + _T_EPS, dt)
    coarse = pycrcc.TimeVariantCollisionObject(k0)
    for t in steps.tolist():
        coarse.append_obstacle(ego.box(t))
    try:
        discrete_free = bool(not create_collision_checker(scenario).collide(coarse))
    except Exception as e:  # noqa: BLE001 - the plain check is a comparison only
        discrete_free = None
        errors.append({"obstacle_id": None, "error": f"plain 0.1 s check: {type(e).__name__}: "
                                                     f"{e}"})
    methods = sorted({ob.kind for ob in obstacles})
    return {
        "collision_free": first is None,
        "first_contact_s": first,
        "obstacle_id": None if who is None else who.id,
        "contact_confirmed": confirmed,
        "candidate_intervals": candidates,
        "discrete_collision_free": discrete_free,
        "errors": errors,
        "method": (f"OBB-sum swept boxes on the {ego.h * 1e3:g} ms log grid, bisection to "
                   f"{RESOLUTION * 1e3:g} mm; obstacle kinds: {', '.join(methods) or 'none'}"),
    }


def check_road(scenario, ego: EgoMotion) -> dict:
    """Road compliance of the ego footprint: no contact with the road boundary over the swept
    trajectory, and enclosed in the road polygon at every grid step."""
    boundary = create_road_boundary_obstacle(scenario, method=BOUNDARY_METHOD,
                                             return_scenario_obstacle=False)
    ego_swept = _sweep(ego.tvo())
    contact, confirmed = None, None
    cc = pycrcc.CollisionChecker()
    cc.add_collision_object(boundary)
    if cc.collide(ego_swept):
        hits = [(j, "boundary", lambda t: boundary, lambda a, b: 0.0, False)
                for j in range(len(ego.t) - 1)
                if boundary.collide(ego_swept.obstacle_at_time(j))]
        contact, _, confirmed = _scan(ego, hits)
    polys = create_road_polygons(scenario, method="whole_polygon", triangulate=False)
    traj = [np.array([x, y, p]) for x, y, p in
            zip(ego.x.tolist(), ego.y.tolist(), ego.yaw.tolist(), strict=True)]
    k_out = int(trajectory_enclosure_polygons_static(polys, 0.5 * ego.length, 0.5 * ego.width,
                                                     traj))
    left = None if k_out < 0 else float(ego.t[k_out])
    times = [t for t in (contact, left) if t is not None]
    return {
        "on_road": not times,
        "first_departure_s": min(times) if times else None,
        "boundary_contact_s": contact,
        "contact_confirmed": confirmed,
        "not_enclosed_s": left,
        "inside_lanelets_m": _inside_lanelets(scenario, ego, min(times)) if times else None,
        "method": (f"create_road_boundary_obstacle({BOUNDARY_METHOD}) against OBB-sum swept "
                   f"boxes; enclosure in create_road_polygons(whole_polygon) every "
                   f"{ego.h * 1e3:g} ms"),
    }


def _inside_lanelets(scenario, ego: EgoMotion, t: float) -> float:
    """How far [m] the ego footprint at ``t`` is inside the union of the scenario's lanelet
    polygons (shapely; 0 if it is not inside): a cross-check of a departure the checker found.
    A footprint well inside the lanelets that touches the checker's road boundary touches a
    piece of it across the lanes (a lanelet end it closed where the map's topology is
    irregular), not the road's edge."""
    union = shapely.unary_union([ll.polygon.shapely_object
                                 for ll in scenario.lanelet_network.lanelets])
    foot = rectangles(*ego.pose(t), ego.length, ego.width)[0]
    if not union.contains(foot):
        return 0.0
    return float(foot.distance(union.boundary))


def _check_frame(case: CommonRoadCase, ego: EgoMotion, run) -> None:
    """A CommonRoad run must be in its scenario's frame: the ego starts at the planning problem."""
    pos = getattr(case.planning_problem.initial_state, "position", None)
    if not isinstance(pos, np.ndarray):
        return
    d = math.hypot(float(run.sim.x[0]) - pos[0], float(run.sim.y[0]) - pos[1])
    if d > ego.length:
        raise ParameterError(
            f"run.sim.x/y: the ego starts {d:.1f} m from planning problem "
            f"{case.planning_problem.planning_problem_id}'s initial position: the run is not in "
            f"the scenario's frame")


def commonroad_oracles(run, case: CommonRoadCase | None = None,
                       road_until_s: float | None = None,
                       road_from_s: float | None = None) -> dict:
    """The drivability checker's verdicts on a run: ``commonroad_collision_free``,
    ``commonroad_on_road`` and the details under ``commonroad``; road compliance only from
    ``road_from_s`` (the ego rear enters the mapped road) up to ``road_until_s`` (its front
    bumper leaves it), when given."""
    t0 = time.perf_counter()
    case = case or commonroad_case_for_run(run)
    built = case.source.startswith(BUILT_SOURCE)
    ego = ego_motion(run)
    if case is getattr(run, "commonroad", None):
        _check_frame(case, ego, run)
    coll = check_collisions(case.scenario, ego, initial_step(case))
    if built and coll["obstacle_id"] is not None:
        coll["swerve_obstacle_id"] = coll["obstacle_id"] - OBSTACLE_ID0
    if road_from_s is not None and road_from_s >= float(ego.t[-1]) - _T_EPS:
        road = _road_not_checked(float(ego.t[-1]))  # the rear never got onto the map
    else:
        road = _road_from_until(case, ego, road_until_s, road_from_s)
    return {
        "commonroad_collision_free": coll["collision_free"],
        "commonroad_on_road": road["on_road"],
        "goal_reached": goal_reached(run, case),
        "commonroad": {
            "scenario_id": str(case.scenario.scenario_id),
            "source": case.source,
            "dt_s": float(case.scenario.dt),
            "ego_reference": "footprint centre, vehicle length x width, logged yaw",
            "collision": coll,
            "road": road,
            "check_time_s": time.perf_counter() - t0,
        },
    }


def _road_not_checked(t_end: float) -> dict:
    """check_road's answer for a run whose footprint was never wholly on the mapped road: no
    departure seen, because there was nothing to check (``checked`` False says so)."""
    return {"on_road": True, "first_departure_s": None, "boundary_contact_s": None,
            "contact_confirmed": None, "not_enclosed_s": None, "inside_lanelets_m": None,
            "checked": False,
            "method": "not checked: the ego rear never got onto the mapped road",
            "checked_from_s": t_end, "checked_until_s": t_end}


def _road_from_until(case, ego, road_until_s, road_from_s) -> dict:
    """check_road from ``road_from_s`` up to ``road_until_s`` (None: the run's ends), its times
    in run time."""
    road_ego = ego
    if road_until_s is not None or road_from_s is not None:
        k1 = len(ego.t) if road_until_s is None else int(np.searchsorted(ego.t, road_until_s
                                                                          + _T_EPS))
        k0 = 0 if road_from_s is None else int(np.searchsorted(ego.t, road_from_s - _T_EPS))
        k0 = min(k0, max(k1 - 2, 0))
        k1 = max(k1, k0 + 2)
        sl = slice(k0, k1)
        road_ego = EgoMotion(ego.t[sl] - ego.t[k0], ego.x[sl], ego.y[sl], ego.yaw[sl],
                             ego.length, ego.width)
    road = check_road(case.scenario, road_ego)
    t_off = float(ego.t[0] if road_from_s is None else road_from_s)
    for key in ("first_departure_s", "boundary_contact_s", "not_enclosed_s"):
        if road.get(key) is not None:
            road[key] += t_off  # back to run time
    road["checked_from_s"] = t_off
    road["checked_until_s"] = float(road_ego.t[-1]) + t_off
    road["checked"] = True
    return road


def goal_reached(run, case: CommonRoadCase) -> bool | None:
    """Whether a state of the executed (ST) trajectory lies in the planning problem's goal
    region (commonroad-io ``GoalRegion.is_reached``); None when there is no goal to check."""
    from swerve.scenarios.commonroad_build import solution_trajectory

    goal = getattr(case.planning_problem, "goal", None)
    if goal is None or not goal.state_list:
        return None
    try:
        states = solution_trajectory(run, case).state_list
        return any(goal.is_reached(st) for st in states)
    except (ValueError, AttributeError, TypeError):  # a goal on fields ST states lack
        return None


def _name_vehicle(path: Path, run) -> None:
    """Say in the solution file which vehicle was simulated: CommonRoad's solution format only
    names one of its own vehicle types (the nearest is written as ``vehicle_type``)."""
    try:
        veh = run.scenario.vehicle.params()
        name = f"{run.scenario.vehicle.preset} ({veh.name}: {veh.length:g} m x {veh.width:g} m)"
    except Exception:  # noqa: BLE001 - a run without swerve vehicle settings
        return
    text = path.read_text()
    comment = (f"<!-- swerve: simulated vehicle {name}; the solution's vehicle_type is the "
               f"CommonRoad vehicle type {vehicle_type_for(run).name} (CommonRoad names only "
               f"its own vehicle types) -->")
    head, sep, rest = text.partition("?>")
    path.write_text(f"{head}{sep}\n{comment}{rest}" if sep else f"{comment}\n{text}")


def write_commonroad(run, out_dir, case: CommonRoadCase | None = None) -> list[Path]:
    """Write the solution file and the scenario it was judged against into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    case = case or commonroad_case_for_run(run)
    sol = solution_for_run(run, case)
    CommonRoadSolutionWriter(sol).write_to_file(output_path=str(out), filename=SOLUTION_FILE,
                                                 overwrite=True)
    _name_vehicle(out / SOLUTION_FILE, run)
    sc = case.scenario
    path = out / SCENARIO_FILE
    path.unlink(missing_ok=True)  # the writer prints "Replace file" otherwise
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # old files: "no lanelet type, default used"
        writer = CommonRoadFileWriter(sc, PlanningProblemSet([case.planning_problem]),
                                      author=sc.author or "swerve",
                                      affiliation=sc.affiliation or "swerve",
                                      source=sc.source or case.source, tags=sc.tags or set(),
                                      location=sc.location or Location(), decimal_precision=6)
        writer.write_to_file(str(path), OverwriteExistingFile.ALWAYS)
    return [out / SOLUTION_FILE, out / SCENARIO_FILE]


__all__ = ["BOUNDARY_METHOD", "RESOLUTION", "SCENARIO_FILE", "SOLUTION_FILE", "EgoMotion",
           "check_collisions", "check_road", "commonroad_oracles", "ego_motion",
           "write_commonroad"]
