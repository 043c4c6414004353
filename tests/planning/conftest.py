"""Fixtures of the planner tests: ``plan_oracles``, the independent helpers that sample and
integrate a planned path (session-scoped, so hypothesis tests may use them)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from swerve.planning import kernels as kn
from swerve.planning.types import PlannedPath


def path_end_state(path: PlannedPath) -> tuple[float, float, float]:
    """(y, psi, rho) at the start of the tail, i.e. at the end of the manoeuvre."""
    return path.state(path.t_finish)


def sample_times(path: PlannedPath, t_from: float, t_extra: float = 1.0,
                 n: int = 4000) -> np.ndarray:
    """Dense times over [t_from, end + t_extra] plus every segment boundary."""
    ts = np.linspace(t_from, path.t_finish + t_extra, n)
    bounds = path.segs[:, kn.C_T]
    return np.unique(np.concatenate([ts, bounds[bounds >= t_from]]))


def rho_numeric_integral(path: PlannedPath, t_end: float, n: int = 200001):
    """psi(t), y(t) by trapezoidal integration of rho(t) (independent of the closed form)."""
    ts = np.linspace(0.0, t_end, n)
    r = path.rho(ts) - path.kappa
    dt = ts[1] - ts[0]
    psi = path.psi(0.0) + path.v * np.concatenate([[0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * dt)])
    y = path.y(0.0) + path.v * np.concatenate([[0.0],
                                                np.cumsum(0.5 * (psi[1:] + psi[:-1]) * dt)])
    return ts, psi, y


@pytest.fixture(scope="session")
def plan_oracles():
    """The helpers above: ``path_end_state``, ``sample_times``, ``rho_numeric_integral``."""
    return SimpleNamespace(path_end_state=path_end_state, sample_times=sample_times,
                           rho_numeric_integral=rho_numeric_integral)
