"""The trackers ``swerve run`` can follow a plan with, built from a CPC design, by name.

``lqr-preview`` (the default) is the speed-scheduled LQ preview law designed beside the CPC
(:mod:`swerve.control.design.lqr`), its gains designed for the actuator's dead time plus
``DEAD_TIME_ALLOWANCE_S`` (30 ms) with a command-rate weight. ``cpc`` is the paper's curvature
preview controller (:mod:`swerve.control.cpc`). Measured (single-track plant unless named):
the wide bend 1.5 / 4.7 / 8.7 / 18.7 cm at 70 / 80 / 85 / 90 km/h (the CPC 13.6 / 12.9 / 26.6
/ 23.9), the double lane change 7.0-7.5 cm at 50-90 km/h (the look-ahead baseline 7.4 / 8.1 /
9.3 / 10.0 / 10.5 at 50 / 60 / 70 / 80 / 90 km/h, the CPC 6.7-16.7), ``paper-scenario-1``
0.108 m on the built-in plant and 0.109 m on the CommonRoad MB car (the CPC 0.176 and 0.162).
On ``paper-scenario-1`` at 25 m with each design's own T_min (designed for mu 0.9 and the
paper's 0.06 s actuator; the car differs), the largest tracking error [m]:

=====================  =====  ===========  ===================================
car                    cpc    lqr-preview  the LQ law without the allowance
=====================  =====  ===========  ===================================
as designed            0.175  0.104        0.196
no dead time           0.224  0.154        0.126
dead time 0.09 s       0.187  0.160        6.1 (spins)
dead time 0.11 s       0.243  0.427        3.0 (spins)
dead time 0.12 s       0.318  4.8 (spins)  4.8 (spins)
road mu 0.8            0.289  0.263        3.2 (spins)
tyre stiffness x 0.7   0.448  0.366        0.631
=====================  =====  ===========  ===================================

So the default is tighter than the CPC on the design's car, on a slipperier road, on softer
tyres and up to an actuator 30 ms slower than designed for; beyond that the CPC degrades more
gracefully (``swerve design`` states the allowance).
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
DEFAULT_TRACKER = "lqr-preview"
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
