"""Footprint geometry shared by the planner's independent check and the run's clearance."""

from __future__ import annotations

import numpy as np
import shapely


def rectangle_corners(cx, cy, yaw, length, width) -> np.ndarray:
    """(N, 4, 2) corners of oriented rectangles centred at (cx, cy), counter-clockwise."""
    cx, cy, yaw = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (cx, cy, yaw))
    c, s = np.cos(yaw), np.sin(yaw)
    hl, hw = 0.5 * length, 0.5 * width
    dx = np.array([hl, -hl, -hl, hl])
    dy = np.array([hw, hw, -hw, -hw])
    X = cx[:, None] + c[:, None] * dx - s[:, None] * dy
    Y = cy[:, None] + s[:, None] * dx + c[:, None] * dy
    return np.stack([X, Y], axis=-1)


def rectangles(cx, cy, yaw, length, width) -> np.ndarray:
    """Shapely polygons of oriented rectangles centred at (cx, cy) (vectorised)."""
    return shapely.polygons(rectangle_corners(cx, cy, yaw, length, width))


def footprint_to_cog(x, y, cog_to_centre: float) -> tuple[np.ndarray, np.ndarray]:
    """The CoG positions of a footprint-centre path (x, y) (heading from the path's tangent)."""
    dx, dy = np.gradient(x), np.gradient(y)
    psi = np.arctan2(dy, dx)
    return x - cog_to_centre * np.cos(psi), y - cog_to_centre * np.sin(psi)


def track_rate(x, t) -> np.ndarray:
    """dx/dt of a track sampled at times t (central differences); zero for a track of one
    sample (a run that ended at its first step)."""
    x = np.asarray(x, dtype=float)
    return np.gradient(x, t) if np.shape(t)[0] > 1 else np.zeros_like(x)
