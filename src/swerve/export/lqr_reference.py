"""The ``lqr-preview`` tracker's gain schedule as a table, and that schedule in Python: the
reference the generated C (``swerve_lqr_*``, :mod:`swerve.export.c_lqr`) is proven equal to.

The table (:func:`build_lqr_table`). The LQ preview gains at a speed v depend on v, the
friction, the car, the actuator (with its dead-time allowance), the weights and the window, not
on the speed the design was made at (that only picks the schedule's speeds). So, per friction
mu_j of the export, one :class:`~swerve.control.design.lqr.LQRDesign` is made, beside
``design_cpc(vehicle, actuator, v_top, mu_j)`` with v_top the export's top speed: its schedule
(``SCHEDULE_RATIOS`` x v_top, 0.04-1.15 v_top) spans every speed of the export. The export's
own speeds (``--schedule`` / ``--speed-kmh``) are added to it, each with the gains the design's
own math gives there (``lq_preview_gains`` on ``controller_model(v)``, the design's weights and
window: what :func:`~swerve.control.design.lqr.design_lqr` computes at that speed, bit for
bit, so that at an export speed the gains are those of the design made at that speed). The
speed axis is then the same at every friction. With one export speed (``--speed-kmh``) nothing
is added: the table at mu_j *is* the design ``swerve run`` flies at that speed and friction.

The schedule (:func:`lqr_schedule`), what ``swerve_lqr_schedule`` computes: at a friction node,
the node design's own :meth:`LQRDesign.gains` (linear in v between the speeds, the ends held);
between two friction nodes, linear in mu between the two nodes' gains at v, (1 - w) g_0 + w g_1;
outside the nodes the end node held. The law's model row (its prediction of delta_w' from its
state and command, ``LQRPreviewController._advance``) is the node design's controller model's,
interpolated in mu the same way (it is the actuator's alone: the nodes differ only in rounding).

:class:`TableDesign` is the table at one friction as the design
:class:`~swerve.control.lqr.ScheduledLQRPreview` is built from (``gains``, ``controller_model``,
``vehicle``, ``v``): :func:`reference_controller` is then swerve's own run-time tracker (the same
measurement, preview read, re-read rule, limits and delay states) with the table's gains, the
reference of the C.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from swerve.control.baselines.lqr import lq_preview_gains, lq_weights
from swerve.control.design import design_cpc
from swerve.control.design.lqr import LQRDesign, design_lqr
from swerve.control.lqr import ScheduledLQRPreview
from swerve.errors import DesignError
from swerve.units import mps_to_kmh
from swerve.vehicle.actuator import ActuatorParams
from swerve.vehicle.params import VehicleParams

SAME_SPEED = 1e-9
"""Relative gap [-] below which an export speed is the design schedule's speed (not added)."""


@dataclass(frozen=True, eq=False)
class LQRTable:
    """The LQ preview gains over (friction, speed), one design per friction."""

    vehicle: VehicleParams
    actuator: ActuatorParams  # the car's (the gains are for it plus the dead-time allowance)
    dt: float
    v_design: float  # the designs' speed [m/s] (the export's top speed)
    speeds: tuple[float, ...]  # the speed axis [m/s], ascending
    mus: tuple[float, ...]  # the friction nodes, ascending
    designs: tuple[LQRDesign, ...]  # [i_mu]: the design each friction node is made with
    K: np.ndarray  # (n_mu, n_v, n_states) feedback rows
    h: np.ndarray  # (n_mu, n_v, n_preview + 1) preview gains
    row: np.ndarray  # (n_mu, n_states): the controller model's delta_w' row (Phi)
    gam: np.ndarray  # (n_mu,): its input gain (Gam)
    added: tuple[bool, ...]  # [i_v]: an export speed added to the design's schedule

    @property
    def n_states(self) -> int:
        """States of the law: beta, r, dpsi, e_cg, delta_w, delta_w', then the past commands."""
        return int(self.K.shape[2])

    @property
    def n_delay(self) -> int:
        """Past commands the law keeps (its model's dead time, with the allowance)."""
        return self.n_states - 6

    @property
    def n_h(self) -> int:
        """Preview samples, kappa at s + i v dt for i = 0..n_h - 1."""
        return int(self.h.shape[2])

    @property
    def size(self) -> int:
        """Number of LQ designs (one per friction)."""
        return len(self.mus)

    def node_design(self, j: int) -> LQRDesign:
        """Friction node j as an :class:`LQRDesign` (its ``gains`` the control package's own):
        the design itself when no speed was added, else the design with the table's speeds."""
        return self._node_designs[j]

    @functools.cached_property
    def _node_designs(self) -> tuple[LQRDesign, ...]:
        if not any(self.added):
            return self.designs
        return tuple(dataclasses.replace(d, speeds=np.array(self.speeds), K=self.K[j],
                                         h=self.h[j]) for j, d in enumerate(self.designs))


def _gains_at(design: LQRDesign, v: float) -> tuple[np.ndarray, np.ndarray]:
    """(K, h) the design's own math gives at speed v: ``_design_lqr``'s loop body, on
    :meth:`LQRDesign.controller_model` (a test proves it equal at the design's own speeds)."""
    model = design.controller_model(float(v))
    n_prev = design.h.shape[1] - 1
    K, h, _ = lq_preview_gains(model, *lq_weights(model, **design.weights), n_prev)
    return K, h


def _merged_speeds(design_speeds: Sequence[float], extra: Sequence[float]):
    """The design's schedule with the export speeds added (ascending), and which were added."""
    out = [(float(v), False) for v in design_speeds]
    for v in sorted(set(map(float, extra))):
        if not any(abs(v - s) <= SAME_SPEED * max(abs(v), abs(s)) for s, _ in out):
            out.append((v, True))
    out.sort()
    return tuple(v for v, _ in out), tuple(a for _, a in out)


def table_from_lqr_designs(designs: Sequence[LQRDesign], speeds: Sequence[float] = ()
                           ) -> LQRTable:
    """The table of one LQ design per friction (one vehicle, actuator and design speed), with
    the export speeds ``speeds`` [m/s] added to their schedule."""
    designs = tuple(designs)
    if not designs:
        raise DesignError("an LQ table needs at least one friction")
    d0 = designs[0]
    mus = tuple(float(d.mu) for d in designs)
    if any(b <= a for a, b in zip(mus, mus[1:], strict=False)):
        raise DesignError(f"the table's frictions must be strictly ascending, got {mus}")
    for d in designs:
        if (d.vehicle != d0.vehicle or d.actuator != d0.actuator or d.v != d0.v
                or not np.array_equal(d.speeds, d0.speeds) or d.K.shape != d0.K.shape
                or d.h.shape != d0.h.shape or d.dt != d0.dt):
            raise DesignError("every design of an LQ table must have one vehicle, actuator, "
                              "design speed, schedule and state dimension")
    axis, added = _merged_speeds(d0.speeds, speeds)
    n_mu, n_v = len(designs), len(axis)
    K = np.zeros((n_mu, n_v, d0.K.shape[1]))
    h = np.zeros((n_mu, n_v, d0.h.shape[1]))
    row = np.zeros((n_mu, d0.K.shape[1]))
    gam = np.zeros(n_mu)
    for j, d in enumerate(designs):
        own = {float(v): i for i, v in enumerate(d.speeds)}
        for i, v in enumerate(axis):
            if v in own:
                K[j, i], h[j, i] = d.K[own[v]], d.h[own[v]]
            else:
                K[j, i], h[j, i] = _gains_at(d, v)
        model = d.controller_model()
        if model.n != K.shape[2]:
            raise DesignError("the controller model's states are not the gains'")
        row[j] = model.Phi[model.I_DDELTA]
        gam[j] = model.Gam[model.I_DDELTA]
    for name, arr in (("K", K), ("h", h), ("row", row), ("gam", gam)):
        if not np.all(np.isfinite(arr)):
            raise DesignError(f"LQ design at {mps_to_kmh(d0.v):g} km/h: {name} is not finite")
    return LQRTable(d0.vehicle, d0.actuator, float(d0.dt), float(d0.v), axis, mus, designs, K,
                    h, row, gam, added)


def build_lqr_table(vehicle, actuator, speeds: Sequence[float], mus: Sequence[float],
                    progress: Callable[[int, int], None] | None = None) -> LQRTable:
    """Design ``lqr-preview`` at the top of ``speeds`` [m/s] for each friction of ``mus``
    (beside the CPC design there, as ``swerve run`` does) and tabulate it over ``speeds``."""
    speeds, mus = sorted(set(map(float, speeds))), sorted(set(map(float, mus)))
    if not speeds or not mus:
        raise DesignError("a table needs at least one speed and one friction")
    designs = []
    for j, mu in enumerate(mus):
        designs.append(design_lqr(design_cpc(vehicle, actuator, speeds[-1], mu)))
        if progress is not None:
            progress(j + 1, len(mus))
    return table_from_lqr_designs(designs, speeds)


# --------------------------------------------------------------------------- the schedule
def mu_axis(nodes: Sequence[float], mu: float) -> tuple[int, int, float]:
    """(j0, j1, w): mu between nodes j0 < j1 at weight w in (0, 1] of j1, nodes[j0] < mu <=
    nodes[j1]; (j, j, 0) at or beyond an end (the end held). ``swerve_lqr_axis``'s order."""
    n = len(nodes)
    if n < 2 or not mu > nodes[0]:
        return 0, 0, 0.0
    if mu >= nodes[n - 1]:
        return n - 1, n - 1, 0.0
    j = 0
    while j + 2 < n and mu > nodes[j + 1]:
        j += 1
    return j, j + 1, (mu - nodes[j]) / (nodes[j + 1] - nodes[j])


def lqr_schedule(table: LQRTable, v: float, mu: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(K, h, row, gam) at speed v [m/s] and friction mu: the node designs' ``gains(v)``,
    linear in mu between two nodes (``swerve_lqr_schedule``)."""
    j0, j1, w = mu_axis(table.mus, mu)
    K0, h0 = table.node_design(j0).gains(v)
    if j1 == j0:
        return K0, h0, table.row[j0], float(table.gam[j0])
    K1, h1 = table.node_design(j1).gains(v)
    return ((1.0 - w) * K0 + w * K1, (1.0 - w) * h0 + w * h1,
            (1.0 - w) * table.row[j0] + w * table.row[j1],
            float((1.0 - w) * table.gam[j0] + w * table.gam[j1]))


class TableDesign:
    """The table at friction ``mu`` as the design :class:`ScheduledLQRPreview` is made from:
    ``gains(v)`` is :func:`lqr_schedule`'s, ``controller_model()`` the node design's model with
    the mu-interpolated delta_w' row, ``v`` the speed the first gains are read at."""

    name = "lqr-preview"

    def __init__(self, table: LQRTable, mu: float, v: float | None = None) -> None:
        self.table = table
        self.mu = float(mu)
        self.v = table.v_design if v is None else float(v)
        self.vehicle = table.vehicle
        self.dt = table.dt

    def gains(self, v: float) -> tuple[np.ndarray, np.ndarray]:
        K, h, _, _ = lqr_schedule(self.table, v, self.mu)
        return K, h

    def controller_model(self, v: float | None = None):
        """The node design's controller model, its delta_w' row and gain the table's at mu."""
        j0, _, _ = mu_axis(self.table.mus, self.mu)
        model = copy.copy(self.table.designs[j0].controller_model(v))
        _, _, row, gam = lqr_schedule(self.table, self.v, self.mu)
        model.Phi = model.Phi.copy()
        model.Gam = model.Gam.copy()
        model.Phi[model.I_DDELTA] = row
        model.Gam[model.I_DDELTA] = gam
        return model


def reference_controller(table: LQRTable, mu: float, v: float | None = None,
                         max_steer: float | None = None,
                         max_steer_rate: float | None = None) -> ScheduledLQRPreview:
    """swerve's run-time ``lqr-preview`` on the table at friction mu, its first gains read at
    speed v (None: the designs'), optionally other limits: what ``swerve_lqr_step`` computes."""
    ctl = ScheduledLQRPreview(TableDesign(table, mu, v))
    if max_steer is not None:
        ctl.max_steer = float(max_steer)
    if max_steer_rate is not None:
        ctl.max_rate = float(max_steer_rate)
        ctl._step_max = ctl.max_rate * ctl.dt
    return ctl


__all__ = ["LQRTable", "TableDesign", "build_lqr_table", "lqr_schedule", "mu_axis",
           "reference_controller", "table_from_lqr_designs"]
