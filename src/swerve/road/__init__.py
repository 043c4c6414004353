"""Arc-length parametrised reference paths, built-in roads and the ISO 3888 cone courses.

:class:`ReferencePath` holds uniform samples ``s, x, y, psi, kappa`` and projects points onto them
(:class:`Projection`); :mod:`swerve.road.kernels` has the numba kernels for hot loops.
"""

from swerve.road.builtin import (
    BUILTIN_PATHS,
    builtin_path,
    straight_road,
    wide_bend,
    wide_bend_radius,
)
from swerve.road.cones import ISO3888_2_SECTIONS, ConeCourse, iso3888_1_course, iso3888_2_course
from swerve.road.dlc import dlc, dlc_amplitude, dlc_scale, double_lane_change
from swerve.road.kernels import interp_uniform, pose_uniform, project_index
from swerve.road.path import Projection, ReferencePath

__all__ = [
    "BUILTIN_PATHS",
    "ISO3888_2_SECTIONS",
    "ConeCourse",
    "ReferencePath",
    "Projection",
    "builtin_path",
    "dlc",
    "dlc_amplitude",
    "dlc_scale",
    "double_lane_change",
    "interp_uniform",
    "iso3888_1_course",
    "iso3888_2_course",
    "pose_uniform",
    "project_index",
    "straight_road",
    "wide_bend",
    "wide_bend_radius",
]
