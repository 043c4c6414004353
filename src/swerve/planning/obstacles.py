"""Road users: one type for an obstacle's ground-truth motion, used by every stage.

The planner's view of an obstacle at one instant is :class:`swerve.planning.Obstacle` (a tracked
state, constant-velocity prediction). What the obstacle really does is an
:class:`ObstacleTrack`: its size, its motion in road coordinates and when it exists. The
scenario builders make them, the run's tracker reports them to the planner
(:meth:`ObstacleTrack.report`), the planner's independent check samples them, the judge and the
plots draw their footprints; all through :meth:`ObstacleTrack.footprint`, the one footprint
formula, and :func:`road_box`, the one road-aligned bounding box.

Road coordinates: ``s`` along the road centre line of the ego lane, measured from the ego front
bumper at t = 0, ``y`` lateral, left positive. Motion is piecewise-constant velocity from t = 0
(``changes``), or, for a recorded obstacle, its recorded samples (``samples``: linear between
them, the truth that the judge uses), with the piecewise-constant fit kept as what a tracker
reports (its velocity estimate). An obstacle exists on ``[t_appear, t_vanish]`` (recorded
traffic enters and leaves the map); outside it it is nowhere: not reported, not judged.
Footprint yaw relative to the road: ``heading`` when given, else the velocity direction when
it moves along the road faster than :data:`YAW_MIN_SPEED`, else aligned with the road (a
pedestrian walking across keeps its length along the road).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Hashable
from dataclasses import dataclass, field

import numpy as np

from swerve.errors import PlanningError, ScenarioError, check_range

YAW_MIN_SPEED = 1.0
"""Longitudinal speed [m/s] above which the footprint yaw follows the velocity direction."""
STOPPED_MPS = 0.05
"""A tracked longitudinal speed [m/s] below which the tracker reports a road user as stopped
(a recorded standing car's positions jitter by millimetres: -0.006 m/s is no oncoming car)."""
MAX_BEHIND_M = 200.0
"""Farthest an obstacle's rear may start behind the ego front bumper [m]."""
MAX_SIZE_M = 50.0
"""Largest obstacle length or width [m] (a wall, a barrier across the whole road)."""
_INF = math.inf


def _chk(name: str, value: float, lo=None, hi=None, **kw) -> float:
    """check_range raising PlanningError (a planner input)."""
    return check_range(name, value, lo, hi, err=PlanningError, **kw)


def road_box(length, width, yaw):
    """(L, W) of the road-aligned box around a footprint of ``length`` x ``width`` at ``yaw``."""
    if isinstance(yaw, float) and isinstance(length, float) and isinstance(width, float):
        return _box(length, width, yaw)
    c = np.abs(np.cos(yaw))
    s = np.abs(np.sin(yaw))
    return length * c + width * s, length * s + width * c


def _box(length: float, width: float, yaw: float) -> tuple[float, float]:
    """:func:`road_box` of one footprint, in floats."""
    c = abs(math.cos(yaw))
    s = abs(math.sin(yaw))
    return length * c + width * s, length * s + width * c


@dataclass(frozen=True, slots=True)
class Obstacle:
    """A tracked obstacle: gap s to its bbox rear, centre y, size, road-frame velocity, heading."""
    # A tracked obstacle: gap s from the ego front bumper to its bbox rear, centre y, size,
    # road-frame velocity (v_x along, v_y across), heading relative to the road, optional id.

    s: float
    y: float
    length: float
    width: float
    v_x: float = 0.0
    v_y: float = 0.0
    heading: float = 0.0
    id: Hashable | None = None
    _row: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self._ok():  # the field-by-field checks name the first bad one
            _chk("obstacle.s", self.s, unit="m")
            _chk("obstacle.y", self.y, unit="m")
            _chk("obstacle.length", self.length, 0.0, MAX_SIZE_M, lo_open=True, unit="m")
            _chk("obstacle.width", self.width, 0.0, MAX_SIZE_M, lo_open=True, unit="m")
            _chk("obstacle.v_x", self.v_x, -100.0, 100.0, unit="m/s")
            _chk("obstacle.v_y", self.v_y, -50.0, 50.0, unit="m/s")
            _chk("obstacle.heading", self.heading, -math.pi, math.pi, unit="rad")
        L, W = self.bbox
        object.__setattr__(self, "_row", (float(self.s), L, W, float(self.y), float(self.v_x),
                                          float(self.v_y)))

    def _ok(self) -> bool:
        """Every field in range, in one expression (a run's tracker reports one per road user
        and control step); False also for NaN or a non-number."""
        try:
            return bool(-_INF < self.s < _INF and -_INF < self.y < _INF
                        and 0.0 < self.length <= MAX_SIZE_M and 0.0 < self.width <= MAX_SIZE_M
                        and -100.0 <= self.v_x <= 100.0 and -50.0 <= self.v_y <= 50.0
                        and -math.pi <= self.heading <= math.pi)
        except TypeError:
            return False

    @property
    def bbox(self) -> tuple[float, float]:
        """(L, W) of the road-aligned bounding box: the heading folded in (section III-A)."""
        return _box(self.length, self.width, self.heading)

    def moved(self, t: float) -> Obstacle:
        """The obstacle t later at constant velocity, gap measured from the ego's t=0 front."""
        return Obstacle(self.s + self.v_x * t, self.y + self.v_y * t, self.length, self.width,
                        self.v_x, self.v_y, self.heading, self.id)



@dataclass(frozen=True)
class MotionChange:
    """From ``at_s`` on, the obstacle moves with these speeds (None keeps the previous one)."""

    at_s: float
    v_x: float | None = None
    v_y: float | None = None


@dataclass(frozen=True)
class TrackSamples:
    """Recorded motion: times, centre station and offset, yaw relative to the road (linear)."""

    t: np.ndarray
    s: np.ndarray  # centre station from the ego front bumper at t = 0 [m]
    y: np.ndarray
    yaw: np.ndarray  # relative to the road [rad], unwrapped

    def __post_init__(self) -> None:
        n = len(self.t)
        if n < 1 or any(len(a) != n for a in (self.s, self.y, self.yaw)):
            raise ScenarioError("track samples: t, s, y and yaw need the same, non-zero length")
        if n > 1 and np.any(np.diff(self.t) <= 0.0):
            raise ScenarioError("track samples: t must increase")


@dataclass(frozen=True)
class ObstacleTrack:
    """A road user's size and motion; ``s0`` is the gap to its rear at t = 0 (centre s0 + L/2)."""

    id: Hashable
    length: float
    width: float
    s0: float  # gap from the ego front bumper to the obstacle's rear at t = 0 [m]
    y0: float  # lateral position of its centre at t = 0 [m]
    v_x: float = 0.0
    v_y: float = 0.0
    detected_at: float = 0.0
    changes: tuple[MotionChange, ...] = field(default_factory=tuple)
    heading: float | None = None  # fixed yaw relative to the road [rad]; None: see module doc
    t_appear: float = 0.0
    t_vanish: float = math.inf
    samples: TrackSamples | None = field(default=None, compare=False, repr=False)
    _G: np.ndarray = field(init=False, repr=False, compare=False)  # the pieces, as a table
    _P: tuple = field(init=False, repr=False, compare=False)  # ... as tuples of floats
    _T: tuple = field(init=False, repr=False, compare=False)  # their start times

    def __post_init__(self) -> None:
        name = f"obstacle[{self.id}]"
        check_range(f"{name}.length_m", self.length, 0.0, MAX_SIZE_M, lo_open=True, unit="m",
                    err=ScenarioError)
        check_range(f"{name}.width_m", self.width, 0.0, MAX_SIZE_M, lo_open=True, unit="m",
                    err=ScenarioError)
        check_range(f"{name}.x_m", self.s0, unit="m", err=ScenarioError)
        check_range(f"{name}.y_m", self.y0, unit="m", err=ScenarioError)
        check_range(f"{name}.speed", self.v_x, -100.0, 100.0, unit="m/s", err=ScenarioError)
        check_range(f"{name}.lateral_speed", self.v_y, -50.0, 50.0, unit="m/s",
                    err=ScenarioError)
        check_range(f"{name}.detected_at_s", self.detected_at, 0.0, None, unit="s",
                    err=ScenarioError)
        if self.heading is not None:
            check_range(f"{name}.heading", self.heading, -math.pi, math.pi, unit="rad",
                        err=ScenarioError)
        if not self.t_vanish >= self.t_appear >= 0.0:
            raise ScenarioError(f"{name}: needs 0 <= t_appear <= t_vanish, got "
                                f"{self.t_appear!r}, {self.t_vanish!r}")
        last = 0.0
        for i, c in enumerate(self.changes):
            check_range(f"{name}.change[{i}].at_s", c.at_s, 0.0, None, unit="s",
                        err=ScenarioError)
            for f in ("v_x", "v_y"):
                if getattr(c, f) is not None:
                    check_range(f"{name}.change[{i}].{f}", getattr(c, f), -100.0, 100.0,
                                unit="m/s", err=ScenarioError)
            if c.at_s < last:
                raise ScenarioError(f"{name}.change: at_s must not decrease")
            last = c.at_s
        object.__setattr__(self, "_G", np.array(self._segments(), dtype=float))
        object.__setattr__(self, "_P", tuple(tuple(float(x) for x in r) for r in self._G))
        object.__setattr__(self, "_T", tuple(r[0] for r in self._P))

    @classmethod
    def from_obstacle(cls, o, changes=(), **kw) -> ObstacleTrack:
        """The track of a planner :class:`~swerve.planning.Obstacle` (its own heading), with
        later velocity changes ``((t, v_x, v_y), ...)``."""
        L_bb, _ = road_box(o.length, o.width, o.heading)
        return cls(id=o.id if o.id is not None else 0, length=o.length, width=o.width,
                   s0=o.s + 0.5 * L_bb - 0.5 * o.length, y0=o.y, v_x=o.v_x, v_y=o.v_y,
                   changes=tuple(MotionChange(float(t), float(vx), float(vy))
                                 for t, vx, vy in changes), heading=o.heading, **kw)

    # ------------------------------------------------------------------ motion
    def _segments(self):
        """(t_start, s_centre, y, v_x, v_y) of each constant-velocity piece."""
        t, s, y, vx, vy = 0.0, self.s0 + 0.5 * self.length, self.y0, self.v_x, self.v_y
        segs = [(t, s, y, vx, vy)]
        for c in self.changes:
            s += vx * (c.at_s - t)
            y += vy * (c.at_s - t)
            t = c.at_s
            vx = vx if c.v_x is None else c.v_x
            vy = vy if c.v_y is None else c.v_y
            segs.append((t, s, y, vx, vy))
        return segs

    def states(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(s_centre, y_centre, v_x, v_y) of the piecewise-constant-velocity model at times t."""
        t = np.asarray(t, dtype=float)
        G = self._G
        idx = np.clip(np.searchsorted(G[:, 0], t, side="right") - 1, 0, len(G) - 1)
        dt = t - G[idx, 0]
        return (G[idx, 1] + G[idx, 3] * dt, G[idx, 2] + G[idx, 4] * dt, G[idx, 3], G[idx, 4])

    def state(self, t: float) -> tuple[float, float, float, float]:
        """(s_centre, y_centre, v_x, v_y) at time t (the tracker's view: see :meth:`report`)."""
        # :meth:`states` at one time, in floats (a run asks every control step)
        t = float(t)
        t0, s, y, vx, vy = self._P[max(bisect.bisect_right(self._T, t) - 1, 0)]
        if self.samples is not None:  # the true position, the model's velocity
            s_r, y_r, _ = self._sampled(t)
            return float(s_r), float(y_r), vx, vy
        return s + vx * (t - t0), y + vy * (t - t0), vx, vy

    def _sampled(self, t):
        sm = self.samples
        return (np.interp(t, sm.t, sm.s), np.interp(t, sm.t, sm.y), np.interp(t, sm.t, sm.yaw))

    def relative_yaw(self, v_x, v_y):
        """Footprint yaw relative to the road of the model at velocity (v_x, v_y)."""
        vx = np.asarray(v_x, dtype=float)
        vy = np.asarray(v_y, dtype=float)
        if self.heading is not None:
            return np.full(np.broadcast(vx, vy).shape, float(self.heading))
        return np.where(vx > YAW_MIN_SPEED, np.arctan2(vy, np.maximum(vx, 1e-9)), 0.0)

    def _yaw(self, v_x: float, v_y: float) -> float:
        """:meth:`relative_yaw` of one velocity, a float."""
        if self.heading is not None:
            return float(self.heading)
        return math.atan2(v_y, max(v_x, 1e-9)) if v_x > YAW_MIN_SPEED else 0.0

    def footprint_at(self, t: float) -> tuple[float, float, float]:
        """:meth:`footprint` at one time t, in floats."""
        if self.samples is not None:
            s, y, yaw = self._sampled(float(t))
            return float(s), float(y), float(yaw)
        s, y, vx, vy = self.state(t)
        return s, y, self._yaw(vx, vy)

    def exists_at(self, t: float) -> bool:
        """:meth:`exists` at one time t."""
        return self.t_appear - 1e-9 <= t <= self.t_vanish + 1e-9

    def footprint(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """True footprint centre (s, y) and yaw relative to the road at times t (the truth)."""
        t = np.asarray(t, dtype=float)
        if self.samples is not None:
            return self._sampled(t)
        s, y, vx, vy = self.states(t)
        return s, y, self.relative_yaw(vx, vy)

    def exists(self, t) -> np.ndarray:
        """Whether the obstacle is on the map at times t."""
        t = np.asarray(t, dtype=float)
        return (t >= self.t_appear - 1e-9) & (t <= self.t_vanish + 1e-9)

    def bounding_box(self, v_x: float, v_y: float) -> tuple[float, float]:
        """(length, width) of the road-aligned box around the footprint at that velocity."""
        L, W = road_box(self.length, self.width, float(self.relative_yaw(v_x, v_y)))
        return float(L), float(W)

    def change_times(self) -> list[float]:
        """Times at which the motion model changes."""
        return [c.at_s for c in self.changes]

    def speeds_x(self) -> list[float]:
        """Every longitudinal speed of the motion model."""
        out = [self.v_x]
        for c in self.changes:
            out.append(out[-1] if c.v_x is None else c.v_x)
        return out

    # ------------------------------------------------------------------ planner view
    def report(self, t: float, s_ego: float):
        """The tracker's report at t: a planner Obstacle, gap from the ego front at ``s_ego``
        (its station from the t = 0 front bumper); None when it does not exist at t."""
        if not self.exists_at(t):
            return None
        s_c, y, vx, vy = self.state(t)
        if abs(vx) < STOPPED_MPS:  # a stopped car's recorded jitter is not an oncoming car
            vx = 0.0
        if self.heading is not None:
            L_bb, _ = _box(self.length, self.width, self.heading)
            return Obstacle(s=s_c - 0.5 * L_bb - s_ego, y=y, length=self.length,
                            width=self.width, v_x=vx, v_y=vy, heading=self.heading, id=self.id)
        L, W = _box(self.length, self.width, self._yaw(vx, vy))
        return Obstacle(s=s_c - 0.5 * L - s_ego, y=y, length=L, width=W, v_x=vx, v_y=vy,
                        id=self.id)

    # compatibility with the planner's former track type ------------------------------
    def pose(self, t) -> tuple[np.ndarray, np.ndarray]:
        """(gap of the road-aligned box's rear, centre y) at times t (the truth)."""
        s, y, yaw = self.footprint(t)
        L, _ = road_box(self.length, self.width, yaw)
        return s - 0.5 * L, y


__all__ = ["MAX_BEHIND_M", "MAX_SIZE_M", "YAW_MIN_SPEED", "MotionChange", "Obstacle",
           "ObstacleTrack", "TrackSamples", "road_box"]
