"""The paper's Fig. 20 comparison plan: static constraints only.

The same lateral shift as the bandwidth-aware plan, reached with the piecewise-constant
curvature that only respects rho_max (two arcs of maximum curvature, the static optimum of
section III-B), from the same start point (v T_r ahead). Both runs use the same controller.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from swerve.planning import kernels as kn
from swerve.planning.types import PlannedPath as PlanPath
from swerve.planning.verdict import Avoid


def bang_bang_path(bw: PlanPath, t0: float, y0: float, psi0: float, y_end: float,
                   rho_max: float) -> PlanPath:
    """Prefix of ``bw`` up to t0, then +/- rho_max arcs to ``y_end`` with zero end heading."""
    v = bw.v
    dy = y_end - y0
    sgn = 1.0 if dy >= 0.0 else -1.0
    # heading returns to 0: +rho for T_a then -rho for T_b with psi0 + v rho (T_a - T_b) = 0;
    # shift: solved in closed form for T_a (quadratic), T_b = T_a + psi0 / (v rho)
    r = sgn * rho_max
    c = psi0 / (v * r)  # T_b - T_a
    # y_end - y0 = v psi0 (T_a + T_b) + v^2 r (T_a^2/2 + T_a T_b - T_b^2/2)
    # with T_b = T_a + c: = v psi0 (2 T_a + c) + v^2 r (T_a^2 - c^2/2)
    A = v * v * r
    B = 2.0 * v * psi0
    C = v * psi0 * c - v * v * r * c * c / 2.0 - (y_end - y0)
    disc = max(B * B - 4.0 * A * C, 0.0)
    T_a = (-B + sgn * math.sqrt(disc)) / (2.0 * A)
    T_a = max(T_a, 0.0)
    T_b = max(T_a + c, 0.0)
    rows = [r_ for r_ in bw.segs if r_[kn.C_T] < t0 - 1e-12]
    rows = [np.array(r_, dtype=float) for r_ in rows]
    if rows:
        last = rows[-1]
        last[kn.C_D] = t0 - last[kn.C_T]
    psi1 = psi0 + v * r * T_a
    y1 = y0 + v * psi0 * T_a + 0.5 * v * v * r * T_a * T_a
    psi2 = psi1 - v * r * T_b
    y2 = y1 + v * psi1 * T_b - 0.5 * v * v * r * T_b * T_b
    rows.append(np.array([t0, T_a, 0.0, 0.0, r, 0.0, psi0, y0]))
    rows.append(np.array([t0 + T_a, T_b, 0.0, 0.0, -r, 0.0, psi1, y1]))
    rows.append(np.array([t0 + T_a + T_b, np.inf, 0.0, 0.0, 0.0, 0.0, psi2, y2]))
    return PlanPath(np.array(rows), v, bw.kappa, bw.s0, t0)


def static_only_avoid(v: Avoid) -> Avoid:
    """The same Avoid with its path replaced by the static-only arcs (same start, same shift)."""
    m = v.maneuver
    y0, psi0, _ = v.path.state(m.t0)
    p = bang_bang_path(v.path, m.t0, y0, psi0, m.y_lim, m.rho_max)
    return dataclasses.replace(v, path=p, maneuver=dataclasses.replace(m, path=p))
