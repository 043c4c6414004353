"""The CPC's gain schedule as tables: every design of a (speed, friction) grid, discretised.

Each table node is one :func:`~swerve.control.design.design_cpc` design, turned into the
coefficients its run-time controller (:class:`~swerve.control.cpc.CurvaturePreviewController`)
steps with: R_r and R_e of eq. (10) Tustin-discretised at the control period by the runtime's
own :class:`~swerve.control.discrete.DiscreteSS` (so a node's numbers *are* the Python
controller's, to the last bit), the eq. (11) numerator K_e,ref v_ref, the preview time T_r of
eq. (8) and the direction of R_e's integrator state (for ``prime``).

Between nodes the schedule interpolates these *discrete* coefficients bilinearly in (v, mu)
(:func:`schedule`; the generated C does the same operations in the same order). At a node the
weights are exactly 0 or 1, so the coefficients are the node's bit for bit. Outside the grid the
end nodes are held. A table whose nodes mix R_r with and without the lead realises every R_r at
the second order: a node without the lead gets the pole-zero pair (s/p0 + 1)/(s/p0 + 1), the
same transfer function, with p0 the median lead pole of the table (the state coordinates then
mean the same at every node, which is what interpolating them needs).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from swerve.control.cpc import V_SCHED_MIN, CurvaturePreviewController
from swerve.control.design import CPCDesign, design_cpc
from swerve.errors import DesignError
from swerve.units import mps_to_kmh
from swerve.vehicle.actuator import ActuatorParams
from swerve.vehicle.params import VehicleParams

DT = 0.01
"""Control period [s] the filters are discretised at (the simulator's controller rate)."""
NE = 3
"""Order of R_e (eq. 10: a double zero over an integrator and a double pole)."""


def coeff_fields(nr: int) -> tuple[tuple[str, int, str], ...]:
    """(name, length, meaning) of one node's coefficient set; length 0 is a scalar."""
    return (
        ("rr_a", nr * nr, "R_r: A, row-major (Tustin, x+ = A x + B u)"),
        ("rr_b", nr, "R_r: B"),
        ("rr_c", nr, "R_r: C (y = C x + D u)"),
        ("rr_d", 0, "R_r: D"),
        ("re_a", NE * NE, "R_e / K_e (eq. 10): A, row-major"),
        ("re_b", NE, "R_e / K_e: B"),
        ("re_c", NE, "R_e / K_e: C"),
        ("re_d", 0, "R_e / K_e: D"),
        ("re_null", NE, "R_e: direction of the integrator state (x = A x), for prime"),
        ("k_ev", 0, "K_e,ref v_ref, the numerator of eq. (11) [rad/s^2]"),
        ("t_r", 0, "preview time T_r of eq. (8) [s]"),
    )


@dataclass(frozen=True)
class CPCTable:
    """Designs over a (speed, friction) grid and their discrete coefficients, node by node."""

    vehicle: VehicleParams
    actuator: ActuatorParams
    dt: float
    speeds: tuple[float, ...]  # node speeds [m/s], ascending
    mus: tuple[float, ...]  # node frictions, ascending
    designs: tuple[tuple[CPCDesign, ...], ...]  # [i_v][i_mu]
    nodes: tuple[tuple[dict, ...], ...]  # [i_v][i_mu] -> {field: list[float] | float}
    nr: int  # order of R_r (1: PI with leak, 2: with the lead)
    p0: float | None  # the pole-zero pair [rad/s] a node without the lead is given (nr = 2)

    @property
    def size(self) -> int:
        """Number of designs (nodes)."""
        return len(self.speeds) * len(self.mus)

    @property
    def fields(self) -> tuple[tuple[str, int, str], ...]:
        """The coefficient set's fields for this table's R_r order."""
        return coeff_fields(self.nr)

    def node_controller(self, i_v: int, i_mu: int) -> CurvaturePreviewController:
        """The Python run-time controller of node (i_v, i_mu), as ``swerve run`` builds it."""
        return CurvaturePreviewController.from_design(self.designs[i_v][i_mu], self.dt)


def _rr_order(designs: Sequence[CPCDesign]) -> tuple[int, float | None]:
    """R_r's order over the table and the pole-zero pair p0 of the nodes without the lead."""
    poles = [d.lead_pole for d in designs if d.lead_zero is not None and d.lead_pole is not None]
    if not poles:
        return 1, None
    if len(poles) == len(designs):
        return 2, None
    return 2, float(statistics.median(poles))


def _null(A: list[list[float]], C: list[float]) -> list[float]:
    """The state direction with x = A x, as ``DiscreteSS.set_steady`` finds it (its SVD), the
    sign chosen with C x > 0 (the steady state is x = y null / (C null): unchanged by the sign,
    and the nodes' directions then agree, which interpolating them needs)."""
    _, _, vt = np.linalg.svd(np.eye(len(A)) - np.asarray(A))
    null = [float(x) for x in vt[-1]]
    if float(np.dot(C, null)) < 0.0:
        null = [-x for x in null]
    return null


def node_coeffs(design: CPCDesign, dt: float, nr: int, p0: float | None) -> dict:
    """One node's coefficient set (see :func:`coeff_fields`) from its design.

    The filters are the runtime's own (``CurvaturePreviewController.from_design``), read off
    its DiscreteSS; a PI node in a second-order table is built with the lead z = p = p0.
    """
    ctl = CurvaturePreviewController.from_design(design, dt)
    rr = ctl._Rr  # the runtime's own Tustin filters: the node is the Python controller's
    if rr.n != nr:
        if p0 is None or nr != 2:
            raise DesignError(f"R_r of order {rr.n} cannot be realised at order {nr}")
        rr = CurvaturePreviewController(design.kp, design.ki, design.leak, design.T_r,
                                        design.K_e_ref, design.f_z, design.f_p, design.v_ref,
                                        design.vehicle.max_steer,
                                        design.vehicle.max_steer_rate, dt, p0, p0)._Rr
    re = ctl._Re
    out = {
        "rr_a": [x for row in rr.A for x in row], "rr_b": list(rr.B), "rr_c": list(rr.C),
        "rr_d": rr.D,
        "re_a": [x for row in re.A for x in row], "re_b": list(re.B), "re_c": list(re.C),
        "re_d": re.D, "re_null": _null(re.A, re.C),
        # K_e(v) = (K_e,ref v_ref) / max(v, V_SCHED_MIN): the runtime's order of operations
        "k_ev": ctl.K_e_ref * ctl.v_ref, "t_r": ctl.T_r,
    }
    for k, val in out.items():
        vals = val if isinstance(val, list) else [val]
        if not all(math.isfinite(x) for x in vals):
            raise DesignError(f"design at {mps_to_kmh(design.v):g} km/h, mu {design.mu:g}: "
                              f"coefficient {k} is not finite")
    return out


def table_from_designs(designs: Sequence[Sequence[CPCDesign]], dt: float = DT) -> CPCTable:
    """The table of a grid of designs ``designs[i_v][i_mu]`` (one vehicle and actuator)."""
    grid = tuple(tuple(row) for row in designs)
    if not grid or not grid[0] or any(len(row) != len(grid[0]) for row in grid):
        raise DesignError("designs must be a non-empty rectangular grid [speed][friction]")
    flat = [d for row in grid for d in row]
    first = flat[0]
    speeds = tuple(float(row[0].v) for row in grid)
    mus = tuple(float(d.mu) for d in grid[0])
    for i, row in enumerate(grid):
        for j, d in enumerate(row):
            if d.vehicle != first.vehicle or d.actuator != first.actuator:
                raise DesignError("every design of a table must have one vehicle and actuator")
            if d.v != speeds[i] or d.mu != mus[j]:
                raise DesignError(f"design [{i}][{j}] is at v = {d.v:g} m/s, mu = {d.mu:g}: "
                                  f"not on the grid's row speed and column friction")
    for name, axis in (("speeds", speeds), ("frictions", mus)):
        if any(b <= a for a, b in zip(axis, axis[1:], strict=False)):
            raise DesignError(f"the table's {name} must be strictly ascending, got {axis}")
    nr, p0 = _rr_order(flat)
    nodes = tuple(tuple(node_coeffs(d, dt, nr, p0) for d in row) for row in grid)
    return CPCTable(first.vehicle, first.actuator, float(dt), speeds, mus, grid, nodes, nr, p0)


def build_table(vehicle, actuator, speeds: Sequence[float], mus: Sequence[float],
                dt: float = DT, progress: Callable[[int, int], None] | None = None) -> CPCTable:
    """Design the CPC at every (speed [m/s], mu) of the grid (Sec. II-B) and tabulate it."""
    speeds, mus = sorted(set(map(float, speeds))), sorted(set(map(float, mus)))
    if not speeds or not mus:
        raise DesignError("a table needs at least one speed and one friction")
    total = len(speeds) * len(mus)
    grid = []
    for i, v in enumerate(speeds):
        row = []
        for j, mu in enumerate(mus):
            row.append(design_cpc(vehicle, actuator, v, mu))
            if progress is not None:
                progress(i * len(mus) + j + 1, total)
        grid.append(row)
    return table_from_designs(grid, dt)


# --------------------------------------------------------------------------- the schedule
def axis_weight(nodes: Sequence[float], x: float) -> tuple[int, int, float]:
    """(i, i + 1, w) with x between nodes i and i + 1 at weight w in [0, 1]; the ends held
    (the generated C's ``swerve_cpc_axis``, the same comparisons in the same order)."""
    n = len(nodes)
    if n == 1 or x <= nodes[0]:
        return 0, (1 if n > 1 else 0), 0.0
    if x >= nodes[n - 1]:
        return n - 2, n - 1, 1.0
    i = 0
    while i < n - 2 and x >= nodes[i + 1]:
        i += 1
    return i, i + 1, (x - nodes[i]) / (nodes[i + 1] - nodes[i])


def bilinear(a00: float, a10: float, a01: float, a11: float, wv: float, wm: float) -> float:
    """(1 - wm) ((1 - wv) a00 + wv a10) + wm ((1 - wv) a01 + wv a11): exact at a node."""
    return (1.0 - wm) * ((1.0 - wv) * a00 + wv * a10) + wm * ((1.0 - wv) * a01 + wv * a11)


def schedule(table: CPCTable, v: float, mu: float) -> dict:
    """The coefficient set at speed v [m/s] and friction mu: bilinear between the nodes."""
    i0, i1, wv = axis_weight(table.speeds, v)
    j0, j1, wm = axis_weight(table.mus, mu)
    n00, n10 = table.nodes[i0][j0], table.nodes[i1][j0]
    n01, n11 = table.nodes[i0][j1], table.nodes[i1][j1]
    out = {}
    for name, length, _ in table.fields:
        if length == 0:
            out[name] = bilinear(n00[name], n10[name], n01[name], n11[name], wv, wm)
        else:
            out[name] = [bilinear(n00[name][k], n10[name][k], n01[name][k], n11[name][k],
                                  wv, wm) for k in range(length)]
    return out


def scheduled_gain(coeffs: dict, v: float) -> float:
    """K_e(v) of eq. (11) from a coefficient set: (K_e,ref v_ref) / max(v, V_SCHED_MIN)."""
    return coeffs["k_ev"] / max(v, V_SCHED_MIN)


__all__ = ["DT", "NE", "CPCTable", "axis_weight", "bilinear", "build_table", "coeff_fields",
           "node_coeffs", "schedule", "scheduled_gain", "table_from_designs"]
