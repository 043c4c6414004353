"""Pieces the CommonRoad import modules share: the refusal, state values, angles, polylines.

See :mod:`swerve.scenarios.commonroad_import` for what the import does.
"""

from __future__ import annotations

import math

import numpy as np

from swerve.errors import ScenarioError

_SAMPLE = 0.5  # spacing [m] of resampled centre lines and bounds


class UnsupportedScenario(ScenarioError):
    """A CommonRoad scenario the planner cannot represent (refused, not planned)."""


def _time_step(state) -> int:
    """A state's time step (the start of an interval-valued one)."""
    ts = state.time_step
    return int(ts.start if hasattr(ts, "start") else ts)


def _scalar(v) -> float:
    """A number, or the midpoint of an interval."""
    if hasattr(v, "start") and hasattr(v, "end"):
        return 0.5 * (float(v.start) + float(v.end))
    return float(v)


def _point(p) -> np.ndarray:
    """A position, or the centre of an uncertain (shape-valued) one."""
    if hasattr(p, "center"):
        p = p.center
    return np.asarray(p, dtype=float).reshape(2)


def _wrap(a: float) -> float:
    """An angle [rad] wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _densify(v: np.ndarray, step: float = _SAMPLE) -> np.ndarray:
    """A polyline with extra vertices so that no segment is longer than ``step``."""
    out = [v[:1]]
    for a, b in zip(v[:-1], v[1:], strict=True):
        n = max(1, int(math.ceil(float(np.hypot(*(b - a))) / step)))
        u = np.linspace(0.0, 1.0, n + 1)[1:, None]
        out.append(a + u * (b - a))
    return np.concatenate(out)


__all__ = ["UnsupportedScenario"]
