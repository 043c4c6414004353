"""Independent space-time collision check, with shapely.

It shares nothing with the collision-area code: the ego footprint (an oriented rectangle
centred on the planned path, heading psi(t), front bumper at v t) and each road user's true
footprint (an ``Obstacle``: its own heading, constant velocity; or the
:class:`~swerve.planning.obstacles.ObstacleTrack` of one ahead, alongside or behind, with velocity
changes, recorded motion and a time on the map) are sampled every ``dt`` and measured with
``shapely.distance``. The frame is the plan's: t from the planning instant, s from the ego
front bumper at that instant.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from swerve.geometry import rectangle_corners
from swerve.planning.types import EgoState, Maneuver, Obstacle, ObstacleTrack, PlannedPath


@dataclass(frozen=True, slots=True)
class PlannedClearance:
    """Smallest ego-obstacle distance over the horizon [m], whether they touched, and when."""

    min_distance: float
    collision: bool
    t_min: float
    obstacle: int | None


def _track(o) -> ObstacleTrack:
    return o if isinstance(o, ObstacleTrack) else ObstacleTrack.from_obstacle(o)


def default_horizon(path: PlannedPath, ego: EgoState, obstacles) -> float:
    """Until the ego rear has passed every slower obstacle, every faster one has passed the ego
    front (and the manoeuvre is over), + 1 s."""
    t_end = path.t_finish
    for o in obstacles:
        tr = _track(o)
        vxs = tr.speeds_x()
        L = max(tr.length, tr.width)
        rear = tr.s0 + 0.5 * tr.length - 0.5 * L  # gap to the rear of any yawed footprint
        dv = path.v - min(vxs)
        if dv > 1e-6:  # slower: until the ego rear has passed its front
            t_end = max(t_end, (max(rear, 0.0) + L + ego.length) / dv)
        dv = max(vxs) - path.v
        if dv > 1e-6 and rear < 0.0:  # faster and behind: until its rear has passed the front
            t_end = max(t_end, -rear / dv)
    return min(t_end + 1.0, 60.0)


def independent_check(subject: PlannedPath | Maneuver, ego: EgoState,
                      obstacles: Sequence[Obstacle | ObstacleTrack], dt: float = 0.01,
                      t_end: float | None = None) -> PlannedClearance:
    """Space-time check of a planned path (or an ``Avoid``) against the obstacles, shapely."""
    path = getattr(subject, "path", subject)
    if not isinstance(path, PlannedPath):
        raise TypeError(f"independent_check needs a PlannedPath, Maneuver or Avoid, "
                        f"got {subject!r}")
    if t_end is None:
        t_end = default_horizon(path, ego, obstacles)
    ts = np.arange(0.0, t_end + 0.5 * dt, dt)
    ex, ey = path.v * ts - 0.5 * ego.length, path.y(ts)
    ego_xy = rectangle_corners(ex, ey, path.psi(ts), ego.length, ego.width)
    r_e = 0.5 * math.hypot(ego.length, ego.width)
    best = PlannedClearance(math.inf, False, math.nan, None)
    for j, o in enumerate(obstacles):
        tr = _track(o)
        s, y, yaw = tr.footprint(ts)
        there = tr.exists(ts)
        if not there.any():
            continue
        # shapely measures only the samples that can be the closest: two rectangles are at
        # most their centres' distance apart and at least that less both circumradii
        cd = np.hypot(s - ex, y - ey)
        lb = cd - r_e - 0.5 * math.hypot(tr.length, tr.width)
        (idx,) = np.nonzero(there & (lb <= cd[there].min() + 1e-9))
        ego_polys = shapely.polygons(ego_xy[idx])
        polys = shapely.polygons(rectangle_corners(s[idx], y[idx], yaw[idx], tr.length,
                                                   tr.width))
        hit = shapely.intersects(ego_polys, polys)
        d = np.where(hit, 0.0, shapely.distance(ego_polys, polys))
        i = int(np.argmin(d))
        if d[i] < best.min_distance:
            best = PlannedClearance(float(d[i]), bool(hit.any()), float(ts[idx[i]]), j)
        elif hit.any() and not best.collision:
            best = PlannedClearance(best.min_distance, True, best.t_min, best.obstacle)
    return best
