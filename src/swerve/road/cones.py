"""The ISO 3888-1 and 3888-2 lane-change cone courses as gate corridors (pass/fail by footprint).

Numbers used (ISO 3888-1:2018 "Passenger cars - Test track for a severe lane-change manoeuvre -
Part 1: Double lane-change", Table 1; W is the vehicle width in m; the standard itself could not
be consulted here, the numbers below are the widely reproduced table, cross-checked against
Project Chrono's ``demo_VEH_HMMWV_DoubleLaneChange`` and MathWorks' Simscape Vehicle Templates):

=========  ==========  ============================  =====================================
section    length [m]  lane width [m]                lateral position
=========  ==========  ============================  =====================================
1          15          1.1 W + 0.25                  centred on y = 0 (the entry lane)
2          30          (free)                        -
3          25          1.2 W + 0.25                  right edge ``lane_offset`` = 3.5 m left
                                                     of section 1's right edge
4          25          (free)                        -
5          15          1.3 W + 0.25                  right edge aligned with section 1's
6          15          1.3 W + 0.25                  as section 5
=========  ==========  ============================  =====================================

Total length 125 m. The standard's figure dimensions the 3.5 m offset between cone lines on the
same (right-hand) side; other implementations differ (Chrono puts section 3's right edge 3.5 m
left of section 1's centre line, MathWorks puts the lane centres 3.5 m apart), so
``lane_offset`` and ``x_start`` are parameters. Pass/fail follows the standard's intent (no
cone touched): inside every gate's x range the vehicle footprint must stay between the gate's
right and left edges; the cones themselves (:meth:`ConeCourse.cones`) are for plotting.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from swerve.errors import ParameterError, check_range

Gate = tuple[float, float, float, float]  # (x_start, x_end, y_left, y_right) [m]

_FAR = 1.0e3  # lateral extent of the forbidden half-strips beside a gate [m]


@dataclass(frozen=True, slots=True)
class ConeCourse:
    """A cone course as a sequence of gates ``(x_start, x_end, y_left, y_right)`` [m]."""

    name: str
    vehicle_width: float
    gate_table: tuple[Gate, ...]

    @property
    def length(self) -> float:
        """From the first gate's entry to the last gate's exit [m]."""
        return self.gate_table[-1][1] - self.gate_table[0][0]

    def gates(self) -> list[Gate]:
        """The gates as a list of ``(x_start, x_end, y_left, y_right)``."""
        return list(self.gate_table)

    def cones(self, spacing: float = 1.5) -> np.ndarray:
        """(N, 2) cone positions along both edges of every gate, ends included, <= spacing apart."""
        spacing = check_range("spacing", spacing, 0.0, None, lo_open=True, unit="m")
        pts = []
        for x0, x1, yl, yr in self.gate_table:
            n = max(1, int(np.ceil((x1 - x0) / spacing - 1e-9)))
            xs = np.linspace(x0, x1, n + 1)
            pts.append(np.column_stack((xs, np.full_like(xs, yl))))
            pts.append(np.column_stack((xs, np.full_like(xs, yr))))
        return np.concatenate(pts)

    def _forbidden(self) -> shapely.Geometry:
        """Union of the half-strips left and right of every gate."""
        parts = []
        for x0, x1, yl, yr in self.gate_table:
            parts.append(box(x0, yl, x1, yl + _FAR))
            parts.append(box(x0, yr - _FAR, x1, yr))
        return shapely.union_all(parts)

    def footprint_violations(self, polygons: Sequence[Polygon]) -> list[int]:
        """Indices of the footprints that cross a gate edge (touching an edge is allowed)."""
        polys = np.asarray(list(polygons), dtype=object)
        if polys.size == 0:
            return []
        forbidden = self._forbidden()
        shapely.prepare(forbidden)
        bad = shapely.intersects(forbidden, polys) & ~shapely.touches(forbidden, polys)
        return [int(i) for i in np.flatnonzero(bad)]

    def contains_footprint(self, polygons: Sequence[Polygon]) -> bool:
        """True if every footprint stays inside every gate it overlaps in x (a clean run)."""
        return not self.footprint_violations(polygons)


def iso3888_1_course(vehicle_width: float, x_start: float = 0.0,
                     lane_offset: float = 3.5) -> ConeCourse:
    """ISO 3888-1 double lane-change gates for a vehicle of width W (see the module table)."""
    w = check_range("vehicle_width", vehicle_width, 0.0, 3.0, lo_open=True, unit="m")
    x0 = check_range("x_start", x_start, None, None, unit="m")
    off = check_range("lane_offset", lane_offset, 0.0, 20.0, lo_open=True, unit="m")
    b1, b3, b5 = 1.1 * w + 0.25, 1.2 * w + 0.25, 1.3 * w + 0.25
    right = -0.5 * b1  # right edge of sections 1, 5 and 6
    gates = (
        (x0, x0 + 15.0, 0.5 * b1, right),
        (x0 + 45.0, x0 + 70.0, right + off + b3, right + off),
        (x0 + 95.0, x0 + 110.0, right + b5, right),
        (x0 + 110.0, x0 + 125.0, right + b5, right),
    )
    return ConeCourse("ISO 3888-1", w, gates)


ISO3888_2_SECTIONS = (12.0, 13.5, 11.0, 12.5, 12.0)
"""ISO 3888-2 section lengths in driving order [m]: entry, lane change, side lane, lane change
back, exit (61 m in all)."""


def iso3888_2_course(vehicle_width: float, x_start: float = 0.0, side_gap: float = 1.0,
                     exit_align: str = "right") -> ConeCourse:
    """ISO 3888-2 obstacle-avoidance (severe lane change, part 2) gates for a car of width W.

    Source: the public descriptions of ISO 3888-2:2011 gathered in the project's protocol notes
    (the standard's own text was not consulted). Sections, in driving order: the entry lane,
    12 m long and 1.1 W + 0.25 m wide, centred on y = 0; a free lane change of 13.5 m; the side
    lane, 11 m long and W + 1 m wide, to the left, its right limit ``side_gap`` = 1 m left of
    the entry lane's left limit; a free lane change back of 12.5 m; the exit lane, 12 m long and
    max(1.3 W + 0.25, 3) m wide, on the entry lane's line: ``exit_align`` "right" (default)
    puts its right limit on the entry lane's right limit (as the ISO 3888-1 course here does),
    "centre" centres it on y = 0. The lane limits are the cones' base tangents, so a gate's
    edges are where the footprint must not cross.
    """
    w = check_range("vehicle_width", vehicle_width, 0.0, 3.0, lo_open=True, unit="m")
    x0 = check_range("x_start", x_start, None, None, unit="m")
    gap = check_range("side_gap", side_gap, 0.0, 20.0, unit="m")
    if exit_align not in ("right", "centre"):
        raise ParameterError(f"exit_align must be 'right' or 'centre', got {exit_align!r}")
    b1, b3, b5 = 1.1 * w + 0.25, w + 1.0, max(1.3 * w + 0.25, 3.0)
    l1, l2, l3, l4, l5 = ISO3888_2_SECTIONS
    s3 = x0 + l1 + l2
    s5 = s3 + l3 + l4
    side_right = 0.5 * b1 + gap
    exit_right = -0.5 * b1 if exit_align == "right" else -0.5 * b5
    gates = (
        (x0, x0 + l1, 0.5 * b1, -0.5 * b1),
        (s3, s3 + l3, side_right + b3, side_right),
        (s5, s5 + l5, exit_right + b5, exit_right),
    )
    return ConeCourse("ISO 3888-2", w, gates)
