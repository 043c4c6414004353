"""The typed result of a plan: ``Avoid``, ``Brake`` or ``NoThreat`` (issue item 4).

Every verdict carries the time to collision at the current speeds (``ttc_s``, inf when the
current path never touches an obstacle), the last gap at which full braking still avoids the
critical obstacle (``last_point_to_brake_m``: relative distance used while slowing to its
speed, or to a stop; None for an oncoming obstacle or when nothing threatens), and the last
gap at which the quickest swerve still clears it (``last_point_to_steer_m``, None if no swerve
clears it at any distance or when nothing threatens). Collision areas and the alternative
manoeuvres are built on first access.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from swerve.planning import kernels as kn
from swerve.planning.types import CollisionArea, Maneuver, PlannedPath

SIDES = ("left", "right")


class _Ctx:
    """What the lazy properties of a verdict need: inputs and the kernel's raw output."""

    __slots__ = ("ego", "road", "obstacles", "config", "out", "pre", "t0", "obs", "_steer",
                 "head")

    def __init__(self, ego, road, obstacles, config, out, pre, t0, obs, head=None) -> None:
        self.head = out[:kn.HEAD].tolist() if head is None else head
        self.ego = ego
        self.road = road
        self.obstacles = obstacles
        self.config = config
        self.out = out
        self.pre = pre
        self.t0 = t0
        self.obs = obs
        self._steer = None

    def steer_point(self) -> float | None:
        """last_point_to_steer_m, computed on first use (a bisection on the gap)."""
        if self._steer is None:
            if self.out[kn.H_CRIT] != self.out[kn.H_CRIT]:
                self._steer = math.nan
            else:
                kernels = kn if self.config.kernels is None else self.config.kernels
                self._steer = float(kernels.steer_point_kernel(
                    self.ego._row, self.road._row, self.config._row, self.obs, self.pre,
                    self.pre.shape[0], self.t0, self.out))
        return _none_if_nan(self._steer)

    def side_out(self, side: int) -> np.ndarray:
        return self.out[kn.HEAD + kn.SIDE_OUT * side: kn.HEAD + kn.SIDE_OUT * (side + 1)]

    def maneuver(self, side: int, extreme: bool = False, segs=None) -> Maneuver | None:
        """The accepted (or the extreme, c_0) manoeuvre of one side, or None."""
        b = kn.HEAD + kn.SIDE_OUT * side
        so = self.out[b: b + kn.SIDE_OUT].tolist()
        if extreme:
            if not so[kn.O_XCASE] > 0:
                return None
            T, yn, case = so[kn.O_XT], so[kn.O_XY], int(so[kn.O_XCASE])
            r1, r2, t12, t22 = so[kn.O_XR1], so[kn.O_XR2], so[kn.O_XT12], so[kn.O_XT22]
            pk = so[kn.O_XPSI]
        else:
            if so[kn.O_FOUND] != 1.0:
                return None
            T, yn, case = so[kn.O_T], so[kn.O_Y], int(so[kn.O_CASE])
            r1, r2, t12, t22 = so[kn.O_R1], so[kn.O_R2], so[kn.O_T12], so[kn.O_T22]
            pk = so[kn.O_PSI]
        sg = 1.0 if side == 0 else -1.0
        ego = self.ego
        v = ego.v
        kappa = self.road.curvature
        t0 = self.t0
        if segs is None:
            segs = kn.make_segments(self.pre, self.pre.shape[0], t0, v, sg, T, r1, r2, t12, t22)
        t_end = T + t12 + t22
        path = PlannedPath(segs, v, kappa, ego.s, t0, t0 + t_end)
        knrm = sg * kappa
        r0 = self.head[kn.H_R0]
        rt0 = sg * r0
        peak = max(abs(rt0 + knrm), abs(r1 + knrm), abs(r2 - knrm), abs(knrm))
        m = object.__new__(Maneuver)
        m.__dict__.update({
            "side": SIDES[side], "case": case, "T_c": T, "T12": t12, "T22": t22, "rho1": r1,
            "rho2": r2, "rho0": r0 + kappa, "y_lim": sg * yn, "t0": t0,
            "s_start": ego.s + v * t0, "t_end": t_end, "rho_peak": peak,
            "rho_max": self.head[kn.H_RHOMAX], "psi_peak": pk, "path": path})
        return m

    def areas(self) -> tuple[CollisionArea | None, ...]:
        from swerve.planning.maneuver import collision_area

        res = []
        for j, o in enumerate(self.obstacles):
            b = kn.HEAD + 2 * kn.SIDE_OUT + kn.OBS_OUT * j
            res.append(collision_area(self.ego, o, j, bool(self.out[b + kn.A_THREAT] == 1.0)))
        return tuple(res)


def _none_if_nan(x: float) -> float | None:
    return None if not math.isfinite(x) else float(x)


@dataclass(frozen=True, kw_only=True)
class _Verdict:
    ttc_s: float
    last_point_to_brake_m: float | None
    critical: int | None
    rho_max: float
    _ctx: Any = field(default=None, repr=False, compare=False)

    @property
    def last_point_to_steer_m(self) -> float | None:
        """Smallest gap [m] at which the quickest swerve still clears the critical obstacle."""
        # Smallest gap [m] to the critical obstacle at which the quickest swerve (either side,
        # T_min, to the road limit) still clears it (to 2 cm); None if none does. Lazy.
        if self._ctx is None or self.critical is None:
            return None
        return self._ctx.steer_point()

    @property
    def areas(self) -> tuple[CollisionArea | None, ...]:
        """Collision area of every obstacle (eq. 12-14); None if not slower or entirely behind."""
        # Collision area of every obstacle (eq. 12-14); None where the obstacle is not slower
        # than the ego car (or entirely behind its front bumper).
        return self._ctx.areas()

    @property
    def extremes(self) -> tuple[Maneuver | None, Maneuver | None]:
        """(left, right) quickest manoeuvres to the road limits (c_0 of Algorithm 1)."""
        if self._ctx is None or self.critical is None:
            return None, None
        return self._ctx.maneuver(0, True), self._ctx.maneuver(1, True)

    @property
    def candidates(self) -> tuple[Maneuver | None, Maneuver | None]:
        """(left, right) manoeuvres accepted by Algorithm 1 (None: that side cannot avoid)."""
        if self._ctx is None or self.critical is None:
            return None, None
        return self._ctx.maneuver(0), self._ctx.maneuver(1)

    @property
    def n_iter(self) -> tuple[int, int]:
        """Candidates Algorithm 1 computed on the (left, right) side."""
        if self._ctx is None or self.critical is None:
            return 0, 0
        return tuple(int(self._ctx.side_out(i)[kn.O_NIT]) for i in range(2))


@dataclass(frozen=True, kw_only=True)
class Avoid(_Verdict):
    """Swerve: the chosen side, its manoeuvre (eq. 15 parameters) and reference path."""

    side: str
    maneuver: Maneuver
    path: PlannedPath = field(repr=False)

    @property
    def alternative(self) -> Maneuver | None:
        """The other side's accepted manoeuvre, if any."""
        return self.candidates[1 if self.side == "left" else 0]


@dataclass(frozen=True, kw_only=True)
class Brake(_Verdict):
    """Brake: why, and the predicted closing speed at impact under full braking (0: none)."""

    reason: str
    impact_speed_mps: float


@dataclass(frozen=True, kw_only=True)
class NoThreat(_Verdict):
    """Nothing to do: no obstacle slower than the ego car crosses its current path."""

    reason: str


Verdict = Avoid | Brake | NoThreat
