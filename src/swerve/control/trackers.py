"""The trackers ``swerve run`` can follow a plan with, built from a CPC design, by name.

``cpc`` (the default) is the paper's curvature preview controller (:mod:`swerve.control.cpc`).
``lqr-preview`` is the speed-scheduled LQ preview law designed beside it
(:mod:`swerve.control.design.lqr`): on the design's own car it meets the paper's tracking
claims where the CPC does not (wide bend 11.8 cm at 90 km/h against 23.9; the double lane
change 2.4-3.7 cm against the look-ahead baseline's 7.4-10.5; ``paper-scenario-1`` 0.11 m on
the built-in plant and 0.05 m on the CommonRoad MB car against 0.18 and 0.16), but it is not
robust to a car that differs from its design: measured on ``paper-scenario-1`` (designed for
mu 0.9), an actuator 50 ms slower than designed for leaves 4.6 m of error at mu 0.9 (the CPC
0.24 m) and a road of mu 0.8 3.6 m (the CPC 0.29 m); it is also not stable on every tyre the
error-aware margin assumes (a front axle 1.5 times stiffer than designed for at 90 km/h). So
the default stays the robust CPC and ``lqr-preview`` is the choice where the car is known.
``cpc-ff`` adds the model-inversion feedforward (:mod:`swerve.control.cpc_ff`), exact in the
tyres' linear range but violent at the limit (its inverse of the CoG path asks the car's lightly
damped zero dynamics: 0.27 m on scenario 1). Each has its own bandwidth, and so T_min, computed
the same way (eq. 9's relative error); ``cpc`` and ``lqr-preview`` their closed-loop model for
the error-aware margin.
"""

from __future__ import annotations

from swerve.control.base import Controller
from swerve.errors import ParameterError

TRACKERS = ("cpc", "lqr-preview", "cpc-ff")
"""Tracker names ``[controller] name`` and ``swerve run --controller`` accept."""
DEFAULT_TRACKER = "cpc"
"""The tracker of a run that names none."""
MODELLED = ("cpc", "lqr-preview")
"""Trackers whose closed loop the error-aware planner predicts (and validates a ceiling for)."""


def check_tracker(name: str) -> str:
    """``name`` if it is a tracker name, else ParameterError listing the valid names."""
    if name not in TRACKERS:
        raise ParameterError(f"controller must be one of {', '.join(TRACKERS)}, got {name!r}")
    return name


def tracker_design(name: str | None, design):
    """The design of tracker ``name`` (None: the default) made beside the CPC ``design``: an
    :class:`~swerve.control.design.lqr.LQRDesign` for ``lqr-preview``, the CPC design itself
    for ``cpc`` and ``cpc-ff`` (a design that is already the tracker's is returned as is)."""
    name = check_tracker(DEFAULT_TRACKER if name is None else name)
    if getattr(design, "name", None) == name:
        return design
    cpc = getattr(design, "cpc", design)
    if name == "lqr-preview":
        from swerve.control.design.lqr import design_lqr

        return design_lqr(cpc)
    return cpc


def tracker(name: str | None, design, dt: float = 0.01) -> Controller:
    """The tracker ``name`` (None: :data:`DEFAULT_TRACKER`) built from a CPC ``design`` (or
    from the tracker's own design, :func:`tracker_design`)."""
    name = check_tracker(DEFAULT_TRACKER if name is None else name)
    d = tracker_design(name, design)
    if name == "lqr-preview":
        return d.controller(dt)
    if name == "cpc-ff":
        from swerve.control.cpc_ff import CurvaturePreviewFF

        return CurvaturePreviewFF.from_design(d, dt)
    from swerve.control.cpc import CurvaturePreviewController

    return CurvaturePreviewController.from_design(d, dt)


__all__ = ["DEFAULT_TRACKER", "MODELLED", "TRACKERS", "check_tracker", "tracker",
           "tracker_design"]
