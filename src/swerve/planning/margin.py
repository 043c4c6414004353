"""Error-aware planning: ``y_safe`` kept beyond the predicted *executed* footprint.

The planner's clearance y_safe (section III-D) and its road-edge margin are measured from the
planned path; the car follows it with a tracking error. Given a tracking model
``predict(path, v) -> e`` (the peak |lateral error| [m] the controller will leave on that
plan, :mod:`swerve.control.design.tracking`), :func:`plan_with_margin` plans with y_safe + e
and iterates: a larger margin asks a harder manoeuvre, which the car tracks less well, so the
margin grows until it covers the predicted error of the very plan it was planned with (within
MARGIN_TOL). If no manoeuvre clears with the margin it needs, the verdict is the Brake of that
last planning (no trackable manoeuvre clears), unless braking cannot avoid the collision:
then the least bad swerve (:func:`_least_bad`). The planning layer never imports the
controller: the model is passed in.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

from swerve.planning.types import EDGE_MARGIN_MAX, Y_SAFE_MAX, PlannerConfig
from swerve.planning.verdict import Avoid, Brake

TrackingModel = Callable[[object, float], float]
"""``predict(path, v) -> e`` [m]: the peak tracking error on a planner Path at speed v."""
MARGIN_TOL = 0.005
"""A margin within this [m] of the predicted error of its own plan is accepted."""
MAX_ITER = 6
"""Most plannings one error-aware decision makes."""


def with_margin(config: PlannerConfig, margin: float, edge: float | None = None,
                room: float = math.inf) -> PlannerConfig:
    """``config`` with y_safe widened by ``margin`` [m] and the road-edge margin by ``edge``
    (None: by ``margin`` too; the config itself for 0): the executed footprint keeps y_safe
    from every obstacle and stays on the road. ``room`` [m]: the widest edge margin the road
    has (half its width less the car's); a margin that needs more leaves the car no lateral
    room at all, so no manoeuvre fits (the planner brakes) rather than an invalid config."""
    edge = margin if edge is None else edge
    if margin <= 0.0 and edge <= 0.0:
        return config
    return dataclasses.replace(config, y_safe=config.y_safe + margin,
                               edge_margin=min(config.edge_margin + edge, EDGE_MARGIN_MAX,
                                               max(room, config.edge_margin)))


def plan_with_margin(plan_fn: Callable[[PlannerConfig], object], config: PlannerConfig,
                     predict: TrackingModel | None, v: float, room: float = math.inf):
    """``(verdict, margin)``: ``plan_fn(config')`` with config' = ``config`` plus the tracking
    margin its own Avoid needs (none without ``predict``, or for a Brake or NoThreat); see
    :func:`_least_bad` for when the margin does not fit and braking cannot avoid the collision;
    ``room``: see :func:`with_margin`."""
    verdict = plan_fn(config)
    if predict is None or not isinstance(verdict, Avoid):
        return verdict, 0.0
    margin = 0.0
    for _ in range(MAX_ITER):
        e = float(predict(verdict.path, v))
        if e <= margin + MARGIN_TOL:
            return verdict, margin
        # grows every round, so the loop ends; y_safe stays inside its valid range
        margin = min(max(e, margin + MARGIN_TOL), Y_SAFE_MAX - config.y_safe)
        verdict = plan_fn(with_margin(config, margin, room=room))
        if not isinstance(verdict, Avoid):  # no trackable manoeuvre clears at this margin
            found = _scan(plan_fn, config, predict, v, room)
            if found is not None:
                return found
            return _least_bad(plan_fn, config, predict, v, verdict, margin, room)
    return verdict, margin  # unsettled after MAX_ITER: the plan with the largest margin


SCAN_M = (0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5)
"""Margins [m] tried, smallest first, when the iteration finds no plan: the iteration can jump
past a margin that holds (a wider margin makes the planner drop a gentle manoeuvre for the
quickest one, whose error is larger still, while a wider one yet brings a gentle one back)."""


def _scan(plan_fn, config: PlannerConfig, predict, v: float, room: float):
    """``(verdict, margin)`` for the smallest margin of SCAN_M whose own plan needs no more
    (within MARGIN_TOL), or None."""
    for m in SCAN_M:
        if config.y_safe + m > Y_SAFE_MAX:
            break
        cand = plan_fn(with_margin(config, m, room=room))
        if isinstance(cand, Avoid) and float(predict(cand.path, v)) <= m + MARGIN_TOL:
            return cand, m
    return None


def _least_bad(plan_fn, config: PlannerConfig, predict, v: float, brake, needed: float,
               room: float = math.inf):
    """The margin ``needed`` does not fit. If braking avoids the collision, brake; if it does
    not (``impact_speed_mps`` > 0), swerve with the largest obstacle margin below ``needed``
    that still fits (bisection to MARGIN_TOL), the road-edge margin kept at ``needed`` (the
    road limits are limits, y_safe a margin) or, if nothing fits so, shrunk with it; provided
    the best estimate of its own plan's error (``predict.nominal``: the design's car, not the
    envelope over tyres) leaves a clearance: y_safe + margin >= that error. A swerve predicted
    to clear beats a certain collision; the run warns. Otherwise brake."""
    nominal = getattr(predict, "nominal", None)
    if not isinstance(brake, Brake) or not brake.impact_speed_mps > 0.0 or nominal is None:
        return brake, needed
    for edge in (needed, None):  # the road limits are limits: their margin kept whole first
        lo, hi, best = 0.0, needed, None
        while hi - lo > MARGIN_TOL:
            mid = 0.5 * (lo + hi)
            cand = plan_fn(with_margin(config, mid, edge, room))
            if isinstance(cand, Avoid):
                lo, best = mid, cand
            else:
                hi = mid
        if best is not None and float(nominal(best.path, v)) <= config.y_safe + lo:
            return best, lo
    return brake, needed


__all__ = ["MARGIN_TOL", "MAX_ITER", "SCAN_M", "TrackingModel", "plan_with_margin", "with_margin"]
