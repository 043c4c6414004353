"""Built-in reference paths (straight road, the paper's wide bend, the tanh double lane change).

``BUILTIN_PATHS`` maps a name to the factory; :func:`builtin_path` builds one by name. The cone
course of ISO 3888-1 (:func:`iso3888_1_course`) is re-exported from :mod:`swerve.road.cones`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from types import MappingProxyType

import numpy as np

from swerve.errors import ParameterError, check_range
from swerve.road.cones import ConeCourse, iso3888_1_course
from swerve.road.dlc import dlc, double_lane_change
from swerve.road.path import ReferencePath
from swerve.units import G, kmh_to_mps

__all__ = [
    "BUILTIN_PATHS",
    "ConeCourse",
    "builtin_path",
    "dlc",
    "double_lane_change",
    "iso3888_1_course",
    "straight_road",
    "wide_bend",
    "wide_bend_radius",
]


def straight_road(length: float = 500.0, ds: float = 0.1) -> ReferencePath:
    """Straight road of ``length`` metres from the origin along +x."""
    return ReferencePath.straight(length, ds=ds)


def wide_bend_radius(v_kmh: float, a_lat_g: float) -> float:
    """Design radius R = v^2 / (a_lat g) [m]; 90 km/h at 0.9 g gives R = 70.8 m."""
    v = kmh_to_mps(check_range("v_kmh", v_kmh, 0.0, 300.0, lo_open=True, unit="km/h"))
    a = check_range("a_lat_g", a_lat_g, 0.0, 2.0, lo_open=True, unit="g")
    return v * v / (a * G)


def wide_bend(v_design_kmh: float = 90.0, a_lat_g: float = 0.9, mu: float = 1.0,
              straight_in: float = 100.0, clothoid: float = 100.0,
              arc_angle_deg: float = 90.0, straight_out: float = 100.0,
              ds: float = 0.1) -> ReferencePath:
    """The paper's wide left bend: straight, clothoid, arc of radius R, clothoid, straight.

    Geometry (s from the origin, heading +x, turning left): ``straight_in`` m of straight; a
    clothoid of ``clothoid`` m whose curvature ramps linearly from 0 to 1/R; a circular arc of
    radius ``R = wide_bend_radius(v_design_kmh, a_lat_g)`` (70.8 m at the default 90 km/h and
    0.9 g) turning ``arc_angle_deg`` by itself; the mirror clothoid back to 0; ``straight_out``
    m of straight. Each clothoid turns ``clothoid / (2 R)`` rad, so the whole bend turns
    ``arc_angle + clothoid / R`` (171 deg with the defaults). The paper drives it at
    70-90 km/h on mu = 1, i.e. 0.9 g steady state at 90 km/h. ``mu`` does not change the
    geometry: it only checks that the design acceleration is within the friction
    (``a_lat_g <= mu``).
    """
    radius = wide_bend_radius(v_design_kmh, a_lat_g)
    mu = check_range("mu", mu, 0.0, 2.0, lo_open=True)
    if a_lat_g > mu:
        raise ParameterError(f"a_lat_g ({a_lat_g:g} g) must not exceed mu ({mu:g})")
    arc = radius * math.radians(check_range("arc_angle_deg", arc_angle_deg, 0.0, 360.0,
                                            lo_open=True, unit="deg"))
    clothoid = check_range("clothoid", clothoid, 0.0, None, unit="m")
    k = 1.0 / radius
    pieces = (  # (length, curvature at start, curvature at end)
        (check_range("straight_in", straight_in, 0.0, None, unit="m"), 0.0, 0.0),
        (clothoid, 0.0, k),
        (arc, k, k),
        (clothoid, k, 0.0),
        (check_range("straight_out", straight_out, 0.0, None, unit="m"), 0.0, 0.0),
    )
    s_knots, k_knots = [0.0], [0.0]
    for length, k0, k1 in pieces:
        if length == 0.0:
            continue
        if k0 != k_knots[-1]:  # curvature step (no clothoid): repeated knot
            if s_knots[-1] == 0.0:
                k_knots[-1] = k0
            else:
                s_knots.append(s_knots[-1])
                k_knots.append(k0)
        s_knots.append(s_knots[-1] + length)
        k_knots.append(k1)
    return ReferencePath.from_curvature(np.array(s_knots), np.array(k_knots), ds=ds)


BUILTIN_PATHS: MappingProxyType[str, Callable[..., ReferencePath]] = MappingProxyType({
    "straight": straight_road,
    "wide-bend": wide_bend,
    "dlc": double_lane_change,
})
"""Built-in path factories by name (``"dlc"`` needs ``speed_kmh``)."""


def builtin_path(name: str, **kwargs: float) -> ReferencePath:
    """Build the built-in path ``name`` (a key of ``BUILTIN_PATHS``) with keyword arguments."""
    try:
        factory = BUILTIN_PATHS[name]
    except KeyError:
        raise ParameterError(f"path name must be one of {sorted(BUILTIN_PATHS)}, "
                             f"got {name!r}") from None
    return factory(**kwargs)
