"""Footprint clearance of an executed run: ego rectangles against obstacle rectangles.

Independent of the planner's collision area: oriented rectangles are built from logged poses,
densified in time by linear interpolation, and measured with shapely's vectorised distance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from swerve.geometry import rectangles, track_rate  # noqa: F401  (rectangles re-exported)


@dataclass(frozen=True)
class ExecutedClearance:
    """Smallest footprint distance over a run (0 at contact), and when and with whom."""

    min_distance_m: float
    collision: bool
    t_min_s: float
    obstacle_id: int | None
    t_first_contact_s: float | None


def densify(t: np.ndarray, factor: int, *cols: np.ndarray) -> list[np.ndarray]:
    """Linear interpolation of ``cols`` on a time grid ``factor`` times finer (angles unwrapped)."""
    if factor <= 1 or len(t) < 2:
        return [t, *cols]
    tf = np.linspace(t[0], t[-1], (len(t) - 1) * factor + 1)
    return [tf, *[np.interp(tf, t, c) for c in cols]]


def footprint_clearance(ego_poly: np.ndarray, obstacle_polys: dict[int, np.ndarray],
                        t: np.ndarray, present: dict[int, np.ndarray] | None = None
                        ) -> ExecutedClearance:
    """Min distance between the ego polygons and each obstacle's polygons at the same times
    (only where ``present[id]`` is True, when given: an obstacle off the map is nowhere; and
    where both have a polygon: a None is no footprint)."""
    best, t_best, who, first = np.inf, float(t[0]), None, None
    for oid, polys in obstacle_polys.items():
        d = shapely.distance(ego_poly, polys)
        d = np.where(np.isnan(d), np.inf, d)
        if present is not None and oid in present:
            d = np.where(present[oid], d, np.inf)
        k = int(np.argmin(d))
        if d[k] < best:
            best, t_best, who = float(d[k]), float(t[k]), oid
        hit = np.flatnonzero(d <= 0.0)
        if hit.size and (first is None or t[hit[0]] < first):
            first = float(t[hit[0]])
    return ExecutedClearance(min_distance_m=float(best), collision=bool(best <= 0.0),
                             t_min_s=t_best, obstacle_id=who, t_first_contact_s=first)


COLLISION_KINDS = ("front", "side", "struck_from_behind")


@dataclass(frozen=True)
class Collision:
    """A contact of the ego footprint with an obstacle: when, where on the ego car, how fast."""

    obstacle_id: int
    t_s: float
    kind: str  # one of COLLISION_KINDS: the ego footprint's edge the contact lies on
    relative_speed_mps: float  # |v_obstacle - v_ego| at contact, world frame

    def to_dict(self) -> dict:
        """The ``summary.json`` entry."""
        return {"obstacle_id": self.obstacle_id, "t_s": self.t_s, "kind": self.kind,
                "relative_speed_mps": self.relative_speed_mps}


def contact_kind(ego_poly, obs_poly, cx: float, cy: float, yaw: float, length: float,
                 width: float) -> str:
    """Which edge of the ego footprint a contact lies on: front, side or rear (struck from
    behind), from the contact region's centre in the ego frame, scaled by the half sizes."""
    inter = shapely.intersection(ego_poly, obs_poly)
    if inter.is_empty or inter.area <= 0.0:  # touching: the obstacle's point nearest the ego
        p = shapely.shortest_line(ego_poly, obs_poly).coords[1]
    else:
        c = inter.centroid
        p = (c.x, c.y)
    dx, dy = p[0] - cx, p[1] - cy
    xl = math.cos(yaw) * dx + math.sin(yaw) * dy
    yl = -math.sin(yaw) * dx + math.cos(yaw) * dy
    if abs(xl) / (0.5 * length) >= abs(yl) / (0.5 * width):
        return "front" if xl > 0.0 else "struck_from_behind"
    return "side"


def collisions(t: np.ndarray, ego_xy: tuple[np.ndarray, np.ndarray, np.ndarray], ego_poly,
               obstacles: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
               length: float, width: float) -> list[Collision]:
    """First contact with each obstacle (``obstacles[id] = (polygons, x, y, present)`` on the
    grid t), in time order."""
    ex, ey, eyaw = ego_xy
    vex, vey = track_rate(ex, t), track_rate(ey, t)
    out = []
    for oid, (polys, ox, oy, there) in obstacles.items():
        hit = np.flatnonzero(there & shapely.intersects(ego_poly, polys))
        if not hit.size:
            continue
        k = int(hit[0])
        vx, vy = track_rate(ox, t)[k], track_rate(oy, t)[k]
        kind = contact_kind(ego_poly[k], polys[k], float(ex[k]), float(ey[k]), float(eyaw[k]),
                            length, width)
        out.append(Collision(int(oid), float(t[k]), kind,
                             float(math.hypot(vx - vex[k], vy - vey[k]))))
    return sorted(out, key=lambda c: (c.t_s, c.obstacle_id))
