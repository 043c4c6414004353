"""The trackers ``swerve run`` can follow a plan with, built from a CPC design, by name.

``cpc`` is the paper's curvature preview controller (:mod:`swerve.control.cpc`); ``cpc-ff`` adds
the model-inversion feedforward (:mod:`swerve.control.cpc_ff`). Both close the designed loops,
so the design's bandwidth, and so T_min, holds for either. The default is ``cpc``: measured on
the sweep grid of ``paper-scenario-1``, ``cpc-ff`` tracks to millimetres on the default plant
in the tyres' linear range, but on the CommonRoad MB plant (other tyres, roll) its errors are
larger than the CPC's and it lifts a wheel on the paper's 0.85 g manoeuvre, so it is not the
better default on every plant.
"""

from __future__ import annotations

from swerve.control.base import Controller
from swerve.errors import ParameterError

TRACKERS = ("cpc", "cpc-ff")
"""Tracker names ``[controller] name`` and ``swerve run --controller`` accept."""
DEFAULT_TRACKER = "cpc"
"""The tracker of a run that names none."""


def check_tracker(name: str) -> str:
    """``name`` if it is a tracker name, else ParameterError listing the valid names."""
    if name not in TRACKERS:
        raise ParameterError(f"controller must be one of {', '.join(TRACKERS)}, got {name!r}")
    return name


def tracker(name: str | None, design, dt: float = 0.01) -> Controller:
    """The tracker ``name`` (None: :data:`DEFAULT_TRACKER`) built from a CPC ``design``."""
    name = check_tracker(DEFAULT_TRACKER if name is None else name)
    if name == "cpc-ff":
        from swerve.control.cpc_ff import CurvaturePreviewFF

        return CurvaturePreviewFF.from_design(design, dt)
    from swerve.control.cpc import CurvaturePreviewController

    return CurvaturePreviewController.from_design(design, dt)


__all__ = ["DEFAULT_TRACKER", "TRACKERS", "check_tracker", "tracker"]
