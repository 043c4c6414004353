"""The trackers ``swerve run`` can follow a plan with, built from a CPC design, by name.

``lqr-preview`` (the default) is the speed-scheduled LQ preview law designed beside the CPC
(:mod:`swerve.control.design.lqr`): on the default plant it meets the paper's tracking claims
(wide bend < 0.25 m at 70-90 km/h, the double lane change no worse than the look-ahead
baseline) and tracks the paper's limit manoeuvre (``paper-scenario-1``) to 0.09 m where the
CPC leaves 0.18 m. ``cpc`` is the paper's curvature preview controller
(:mod:`swerve.control.cpc`); ``cpc-ff`` adds the model-inversion feedforward
(:mod:`swerve.control.cpc_ff`), exact in the tyres' linear range but violent at the limit (its
inverse of the CoG path asks the car's lightly damped zero dynamics, 0.27 m on scenario 1).
Each has its own bandwidth, and so T_min, computed the same way (eq. 9's relative error);
``lqr-preview`` and ``cpc`` their closed-loop model for the error-aware margin.
"""

from __future__ import annotations

from swerve.control.base import Controller
from swerve.errors import ParameterError

TRACKERS = ("lqr-preview", "cpc", "cpc-ff")
"""Tracker names ``[controller] name`` and ``swerve run --controller`` accept."""
DEFAULT_TRACKER = "lqr-preview"
"""The tracker of a run that names none."""
MODELLED = ("lqr-preview", "cpc")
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
