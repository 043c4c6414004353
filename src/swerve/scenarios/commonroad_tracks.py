"""CommonRoad import, the obstacles: the file's obstacles and injected ones as tracks.

Every obstacle of the file becomes an :class:`swerve.planning.obstacles.ObstacleTrack` in road
coordinates (gap from the ego front bumper at t = 0, centre offset): its truth its recorded
motion, what the tracker reports a piecewise-constant velocity fit of it. An
:class:`InjectedObstacle` is a static box added to the scenario too. The rules are in
:mod:`swerve.scenarios.commonroad_import`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from swerve.errors import ScenarioError, check_range
from swerve.planning.obstacles import MotionChange, ObstacleTrack, TrackSamples, road_box
from swerve.road import ReferencePath
from swerve.scenarios.commonroad_common import (
    UnsupportedScenario,
    _densify,
    _point,
    _scalar,
    _time_step,
    _wrap,
)
from swerve.scenarios.commonroad_road import _neighbour, _stations

REPLAN_SPEED_TOL = 0.3
"""A predicted velocity departing this much [m/s] from the track's is a motion change."""
MOVING_SPEED = 0.1
"""A dynamic obstacle predicted slower than this [m/s] throughout is treated as static."""
LANES = ("ego", "left", "right")
"""Lanes an injected obstacle is centred on: the ego lane, or the lane left / right of it."""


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


def _frenet_box(road: ReferencePath, shape):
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
        k = _time_step(st)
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




@dataclass(frozen=True)
class _EgoAtStart:
    """The ego car at t = 0 on the road: front and rear bumper stations, offset and width."""

    s_front0: float
    s_rear0: float
    y_off: float
    width: float

    def overlaps(self, s_c, y_c, half_l: float, half_w: float) -> bool:
        """Whether a road-aligned box (centre, half length and width) overlaps the ego car."""
        return (s_c - half_l < self.s_front0 and s_c + half_l > self.s_rear0
                and y_c - half_w < self.y_off + 0.5 * self.width
                and y_c + half_w > self.y_off - 0.5 * self.width)


def _file_tracks(scenario, road: ReferencePath, s_front0: float, s_rear0: float, y_off: float, veh,
                 k0: int):
    """Tracks of every obstacle of the file (ahead, alongside and behind), the ones left out
    (no state in the run's time), and a description of each track."""
    dt = float(scenario.dt)
    ego = _EgoAtStart(s_front0, s_rear0, y_off, veh.width)
    tracks, ignored, info = [], [], []
    for o in list(scenario.static_obstacles) + list(scenario.dynamic_obstacles):
        ks, P, hs = _states(o, k0)
        if len(ks) == 0:
            ignored.append({"id": int(o.obstacle_id),
                            "reason": "no state at or after the planning problem's initial "
                                      "time step"})
            continue
        tr, desc = _file_track(o, road, (ks - k0) * dt, P, hs, ego)
        tracks.append(tr)
        info.append(desc)
    return tracks, ignored, info


def _file_track(o, road: ReferencePath, t: np.ndarray, P: np.ndarray, hs: np.ndarray,
                ego: _EgoAtStart):
    """The track of one file obstacle (its states at times ``t``) and its description."""
    oid = int(o.obstacle_id)
    shape = o.obstacle_shape
    dynamic = hasattr(o, "prediction")  # a DynamicObstacle (recorded or predicted)
    C, yaw_w = _footprint_centres(shape, P, hs)
    S, E = road.to_frenet(C[:, 0], C[:, 1])
    F = np.column_stack((S, E))
    moving = _is_moving(t, F)
    _, _, p_road = road.pose(S)
    yaw_rel = np.unwrap(np.asarray(yaw_w - p_road, dtype=float))
    L, W, F, yaw_rel, heading = _footprint_size(road, shape, P, hs, F, yaw_rel)
    s_c0, y_c0, vx0, vy0, changes = _tracker_motion(o, t, F, yaw_rel, moving, dynamic)
    samples = TrackSamples(t=t, s=F[:, 0] - ego.s_front0, y=F[:, 1], yaw=yaw_rel)
    # the checker's rule: a dynamic obstacle exists from its first to its last state
    t_vanish = float(t[-1]) if dynamic else math.inf
    t_appear = float(t[0]) if dynamic else 0.0
    half_l, half_w = (0.5 * float(d) for d in road_box(L, W, yaw_rel[0]))
    if t_appear <= 0.0 and ego.overlaps(F[0, 0], F[0, 1], half_l, half_w):
        raise UnsupportedScenario(f"obstacle {oid} overlaps the ego car at t = 0")
    tr = ObstacleTrack(id=oid, length=L, width=W, s0=s_c0 - 0.5 * L - ego.s_front0,
                       y0=y_c0, v_x=vx0, v_y=vy0, detected_at=t_appear, changes=changes,
                       heading=None if moving else heading, t_appear=t_appear,
                       t_vanish=t_vanish, samples=samples)
    where = ("behind" if F[0, 0] + half_l < ego.s_rear0 else
             "alongside" if F[0, 0] - half_l < ego.s_front0 else "ahead")
    return tr, {"track": tr.id, "commonroad_id": oid,
                "kind": "dynamic" if moving else "static", "length_m": L, "width_m": W,
                "gap_m": tr.s0, "y_m": tr.y0, "heading_rad": heading, "at_start": where,
                "t_appear_s": t_appear,
                "t_vanish_s": t_vanish if math.isfinite(t_vanish) else None}


def _footprint_centres(shape, P: np.ndarray, hs: np.ndarray):
    """World-frame footprint centres and yaws at each state (a rectangle with its own offset
    and orientation, as the drivability checker places it)."""
    from commonroad.geometry.shape import Rectangle

    if not isinstance(shape, Rectangle):
        return P, np.unwrap(hs)
    c, so = np.asarray(shape.center, dtype=float), float(shape.orientation)
    ca, sa = np.cos(hs), np.sin(hs)
    C = np.column_stack((P[:, 0] + ca * c[0] - sa * c[1], P[:, 1] + sa * c[0] + ca * c[1]))
    return C, np.unwrap(hs + so)


def _is_moving(t: np.ndarray, F: np.ndarray) -> bool:
    """Whether road-frame centres ``F`` at times ``t`` move faster than ``MOVING_SPEED``."""
    V = np.diff(F, axis=0) / np.diff(t)[:, None] if len(t) > 1 else np.zeros((0, 2))
    return len(t) > 1 and float(np.max(np.hypot(V[:, 0], V[:, 1]))) > MOVING_SPEED


def _footprint_size(road: ReferencePath, shape, P: np.ndarray, hs: np.ndarray, F: np.ndarray,
                    yaw_rel: np.ndarray):
    """(length, width, centres, relative yaws, heading): a rectangle's own, any other shape's
    road-aligned box at its first state (conservative, centres moved onto the box)."""
    from commonroad.geometry.shape import Rectangle

    if isinstance(shape, Rectangle):  # the exact rectangle
        return (float(shape.length), float(shape.width), F, yaw_rel,
                _wrap(float(yaw_rel[0])))
    world = shape.rotate_translate_local(P[0], float(hs[0]))
    s_min, s_max, y_min, y_max = _frenet_box(road, world)
    F[:, 0] += 0.5 * (s_min + s_max) - F[0, 0]
    F[:, 1] += 0.5 * (y_min + y_max) - F[0, 1]
    return s_max - s_min, y_max - y_min, F, np.zeros_like(yaw_rel), 0.0


def _tracker_motion(o, t: np.ndarray, F: np.ndarray, yaw_rel: np.ndarray, moving: bool,
                    dynamic: bool):
    """(s, y) of the reported centre at t = 0, its velocity (v_x, v_y) and its motion changes."""
    vx0 = vy0 = 0.0
    changes = ()
    s_c0, y_c0 = float(F[0, 0]), float(F[0, 1])
    if moving:
        segs = _piecewise(t, F)
        vx0, vy0 = (float(c) for c in segs[0][1])
        s_c0 -= vx0 * t[0]  # the model back to t = 0 if it appears later
        y_c0 -= vy0 * t[0]
        changes = tuple(MotionChange(ts, float(vv[0]), float(vv[1])) for ts, vv in segs[1:])
    elif dynamic and len(t) == 1:  # no prediction: constant velocity from its state
        speed = _scalar(getattr(o.initial_state, "velocity", 0.0) or 0.0)
        vx0, vy0 = speed * math.cos(yaw_rel[0]), speed * math.sin(yaw_rel[0])
        s_c0 -= vx0 * t[0]
        y_c0 -= vy0 * t[0]
    return s_c0, y_c0, vx0, vy0, changes


def recording_end(tracks) -> float:
    """When the file's recorded time ends [s]: the last state of its dynamic obstacles (inf
    when it records none)."""
    ends = [tr.t_vanish for tr in tracks if math.isfinite(tr.t_vanish)]
    return max(ends) if ends else math.inf


def _injected_tracks(scenario, net, chain, road: ReferencePath, s_front0: float,
                     injected, k0: int, reserved: set[int]):
    """(tracks, descriptions, new CommonRoad ids) of the injected obstacles, each added to
    ``scenario``."""
    tracks, info, ids = [], [], []
    for ob in injected:
        tr, oid = _inject(scenario, net, chain, road, s_front0, ob, k0, reserved)
        tracks.append(tr)
        ids.append(oid)
        info.append({"track": tr.id, "commonroad_id": oid, "kind": "injected",
                     "length_m": tr.length, "width_m": tr.width, "gap_m": tr.s0, "y_m": tr.y0,
                     "heading_rad": 0.0})
    return tracks, info, ids


def _inject(scenario, net, chain, road: ReferencePath, s_front0: float, ob: InjectedObstacle,
            k0: int, reserved: set[int]):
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
            raise ScenarioError(f"obstacle at_m {ob.at_m:g} in lane {ob.lane!r}: beyond the end "
                                f"of the map (only the ego lane goes on past it, straight)")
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


__all__ = ["LANES", "MOVING_SPEED", "REPLAN_SPEED_TOL", "InjectedObstacle", "recording_end"]
