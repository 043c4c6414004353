"""The lateral-acceleration ceiling where this controller on this car is validated to track.

The planner's budget is ``accel_margin`` x mu g (the paper's 0.94, section III-D.1), and its
error-aware margin (:func:`swerve.control.design.tracking.tracking_model`) promises how far the
executed footprint strays from the plan. :func:`validated_ceiling` checks that promise with the
design on the car as simulated (the run's plant; the design's own car with its nonlinear tyres
is the built-in plant): it flies the planner's quickest manoeuvre (eq. 15-16 at T_min, a
lane's shift, the curvature capped at u mu g / v^2 and its rate at the design's steering-rate
bound) in closed loop and keeps the largest u at which

- the executed footprint excursion (:func:`~swerve.control.design.tracking.bumper_excursion` of
  the logged e_cg and dpsi) is within the margin the planner keeps for that plan
  (+ ``MARGIN_TOL``),
- the steering never reaches its rate limit,
- the side slip stays within ``SLIP_MAX_DEG`` of the linear car's steady slip at the plan's
  peak curvature (at walking pace a car slips kinematically), and the model stays in its
  range.

It tries ``U_MAX`` first (a design that tracks there keeps the paper's budget) and bisects below
it to ``U_TOL``. ``swerve run`` plans with ``accel_margin`` = the ceiling on its own plant,
``swerve design`` states it. On the built-in plant the compact sedan's designs validate 0.94 at
the points tried (15-130 km/h on mu 0.9, 50-70 km/h on mu 0.3, 90 km/h on mu 0.5; with the
steering-rate bound); the CommonRoad MB car at mu 0.5 and 90 km/h slides at 0.85 (27 deg of
side slip) and spins at 0.94, so there the ceiling is lower.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from swerve.control.design.steering import curvature_lock_limit, curvature_rate_limit
from swerve.control.design.tracking import TrackingPredictor, bumper_excursion
from swerve.control.trackers import tracker
from swerve.planning.maneuver import solve_maneuver
from swerve.planning.margin import MARGIN_TOL
from swerve.road import ReferencePath
from swerve.units import G
from swerve.vehicle import make_plant

U_MAX = 0.94
"""The paper's budget over mu g: the ceiling is at most this."""
U_MIN = 0.3
"""Lowest ceiling searched (below it the planner's manoeuvres are in the tyres' linear range)."""
U_TOL = 0.02
"""Resolution of the bisection."""
SHIFT_M = 3.5
"""The validating manoeuvre's lateral shift [m]: a lane."""
SLIP_MAX_DEG = 5.0
"""Side slip [deg] beyond the linear car's steady slip at which a manoeuvre is not validated
(ESC's threshold at speed)."""
LEAD_M = 20.0
"""Straight lead-in [m] of the validating reference before the manoeuvre."""
SETTLE_S = 3.0
"""Time [s] the validating run goes on after the manoeuvre (the error settles)."""

_CACHE: dict[tuple, Ceiling] = {}


@dataclass(frozen=True)
class Trial:
    """One validating run: the planned peak over mu g, what was promised and what was flown."""

    u: float
    promised_m: float
    executed_m: float
    steer_limited: bool
    peak_slip_deg: float
    slip_allowed_deg: float  # the linear car's steady slip at the plan's peak + SLIP_MAX_DEG
    u_peak: float = math.nan  # the manoeuvre's own peak over mu g (below u: not capped by it)

    @property
    def ok(self) -> bool:
        return (self.executed_m <= self.promised_m + MARGIN_TOL and not self.steer_limited
                and self.peak_slip_deg < self.slip_allowed_deg)

    def to_dict(self) -> dict:
        return {"u": self.u, "promised_m": self.promised_m,
                "executed_m": self.executed_m if math.isfinite(self.executed_m) else None,
                "steer_limited": self.steer_limited, "peak_slip_deg": self.peak_slip_deg,
                "slip_allowed_deg": self.slip_allowed_deg, "u_peak": self.u_peak,
                "validated": self.ok}


@dataclass(frozen=True)
class Ceiling:
    """The validated ceiling over mu g and the runs that decided it."""

    u: float
    plant: str
    trials: tuple[Trial, ...]
    holds: bool = True  # False: the promise fails at every ceiling (not a grip limit)

    @property
    def deciding(self) -> Trial:
        """The validated trial at the ceiling (or the lowest one tried)."""
        ok = [t for t in self.trials if t.ok and t.u <= self.u + 1e-9]
        return max(ok, key=lambda t: t.u) if ok else min(self.trials, key=lambda t: t.u)

    def to_dict(self) -> dict:
        return {"accel_ceiling": self.u, "plant": self.plant, "holds": self.holds,
                "trials": [t.to_dict() for t in self.trials]}

    def describe(self, mu: float) -> str:
        if not self.holds:
            t = self.trials[0]
            return (f"{self.u:.2f} x mu g = {self.u * mu:.2f} g, NOT validated on the "
                    f"{self.plant} plant: the quickest lane shift strayed {t.executed_m:.2f} m "
                    f"from its plan, {t.promised_m:.2f} m promised, at every ceiling down to "
                    f"{U_MIN:g} mu g (the margin model, not the grip, misses here)")
        if not self.trials:
            return (f"{self.u:.2f} x mu g = {self.u * mu:.2f} g (the paper's budget: no lane "
                    f"shift fits these limits, nothing to validate)")
        t = self.deciding
        flown = "did not fly" if not math.isfinite(t.executed_m) else (
            f"strayed {t.executed_m:.2f} m")
        return (f"{self.u:.2f} x mu g = {self.u * mu:.2f} g, validated on the {self.plant} "
                f"plant: the quickest lane shift at {t.u:.2f} mu g {flown} from its plan, "
                f"{t.promised_m:.2f} m promised" + (
                    "" if self.u >= U_MAX else f" (above it: {self._above()})"))

    def _above(self) -> str:
        bad = [t for t in self.trials if not t.ok]
        t = min(bad, key=lambda t: t.u) if bad else None
        if t is None:
            return "not tried"
        if not math.isfinite(t.executed_m):
            return f"at {t.u:.2f} the model left its range"
        why = ("the steering reached its rate limit" if t.steer_limited else
               f"side slip {t.peak_slip_deg:.0f} deg" if t.peak_slip_deg >= t.slip_allowed_deg else
               f"strayed {t.executed_m:.2f} m, {t.promised_m:.2f} m promised")
        return f"at {t.u:.2f}: {why}"


def _reference(man, vehicle) -> ReferencePath:
    """The CoG reference of a manoeuvre on a straight road, as ``swerve run`` builds it: the
    footprint centre's path, the CoG ``cog_to_centre`` behind it, a straight lead-in and the
    target lane after."""
    p = man.path
    d = vehicle.cog_to_centre
    ts = np.arange(0.0, p.t_finish + 0.005, 0.01)
    y, psi = np.asarray(p.y(ts)), np.asarray(p.psi(ts))
    x = p.v * ts - d * np.cos(psi)
    y_cg = y - d * np.sin(psi)
    x_lead = np.arange(-LEAD_M, x[0] - 0.05, 0.5)
    x_tail = np.arange(x[-1] + 0.5, x[-1] + p.v * (SETTLE_S + 2.0), 0.5)
    xs = np.concatenate([x_lead, x, x_tail])
    ys = np.concatenate([np.zeros_like(x_lead), y_cg, np.full_like(x_tail, y_cg[-1])])
    return ReferencePath.from_waypoints(xs, ys, ds=0.1)


def quickest(design, u: float):
    """The planner's quickest lane shift at a ceiling of u mu g: eq. 15-16 at T_min, its
    period lengthened (by 2 %) until its curvature rate keeps the design's steering-rate
    bound, as the planner's ``rho_rate_max`` does."""
    v = design.v
    rho_max = min(u * design.mu * G / (v * v), curvature_lock_limit(design))
    rate = curvature_rate_limit(design)
    T_c = design.T_min
    man = solve_maneuver(v, T_c, SHIFT_M, rho_max)
    while man is not None and man.rho_rate_peak > rate and T_c < 60.0:
        T_c *= 1.02
        man = solve_maneuver(v, T_c, SHIFT_M, rho_max)
    return man  # None: no lane shift within these limits (nothing to validate)


def trial(design, u: float, predictor: TrackingPredictor | None = None,
          plant: str = "single-track") -> Trial | None:
    """Fly the planner's quickest lane shift at a ceiling of ``u`` mu g with the design's CPC
    on ``plant`` (the design's own car: the built-in plant) and compare with the margin
    promised for it."""
    v, veh = design.v, design.vehicle
    man = quickest(design, u)
    if man is None:
        return None
    pred = predictor or TrackingPredictor(design, v, robust=True)
    promised = pred.margin(man.path)
    ref = _reference(man, veh)
    # a car at walking pace slips kinematically (beta = l_r rho): only slip beyond the linear
    # car's steady slip at the plan's peak curvature is a slide
    ts = np.arange(0.0, man.path.t_finish, 0.01)
    rho_peak = float(np.max(np.abs(man.path.rho(ts)))) if ts.size else 0.0
    allowed = SLIP_MAX_DEG + math.degrees(abs(pred.yaw_dc()) * rho_peak)
    u_peak = rho_peak * v * v / (design.mu * G)
    pl = make_plant(plant, veh, design.actuator, mu=design.mu)
    from swerve.sim import simulate  # the loop lives beside this module

    t_lead = LEAD_M / v
    ctrl = tracker(getattr(design, "name", "cpc"), design)  # the design's own tracker
    res = simulate(pl, ctrl, ref, duration=t_lead + man.path.t_finish + SETTLE_S, v0=v,
                   lateral_offset=0.0, stop_at_standstill=False)
    a = res.arrays
    # the model left its range (a wheel lifted): not flown
    executed = (float(np.max(bumper_excursion(a["e_cg"], a["dpsi"], veh))) if res.success
                else math.inf)
    return Trial(u=u, promised_m=float(promised), executed_m=executed,
                 steer_limited=bool(np.any(a["steer_limited"] > 0.5)),
                 peak_slip_deg=float(np.degrees(np.max(np.abs(a["beta"])))),
                 slip_allowed_deg=allowed, u_peak=u_peak)


def validated_ceiling(design, plant: str = "single-track", T_min: float | None = None) -> Ceiling:
    """The largest u <= U_MAX (to U_TOL) at which the design's quickest manoeuvre (period
    ``T_min``, None: the design's) is tracked on ``plant`` as the planner promises (see the
    module docstring). If not even U_MIN is, the promise fails for another reason than the grip
    (a lower ceiling would not help): U_MAX with ``holds`` False."""
    T = design.T_min if T_min is None else T_min
    cpc = getattr(design, "cpc", design)
    key = (getattr(design, "name", "cpc"), design.vehicle, design.actuator, round(design.v, 3),
           design.mu, T, cpc.kp, cpc.ki, cpc.K_e_ref, plant)
    if key in _CACHE:
        return _CACHE[key]
    d = design if T == design.T_min else dataclasses.replace(design, T_min=T)
    pred = TrackingPredictor(design, design.v, robust=True)
    first = trial(d, U_MAX, pred, plant)
    trials = [first]
    if first is None:  # the planner cannot make a lane shift here: nothing it could fly
        out = Ceiling(U_MAX, plant, ())
    elif first.ok:
        out = Ceiling(U_MAX, plant, tuple(trials))
    else:
        # a failed trial whose manoeuvre stays below its cap fails the same at every ceiling
        # above its own peak: search below that
        lo, hi = U_MIN, min(U_MAX, first.u_peak)
        ok_found = False
        while hi - lo > U_TOL:
            mid = 0.5 * (lo + hi)
            t = trial(d, mid, pred, plant)
            if t is None:
                break
            trials.append(t)
            if t.ok:
                lo, ok_found = mid, True
            else:
                hi = min(mid, t.u_peak)
        if not ok_found:  # nothing validated: is the floor itself tracked as promised?
            t = trial(d, U_MIN, pred, plant)
            if t is not None:
                trials.append(t)
            ok_found = t is not None and t.ok
        out = (Ceiling(round(lo, 3), plant, tuple(trials)) if ok_found
               else Ceiling(U_MAX, plant, tuple(trials), holds=False))
    _CACHE[key] = out
    return out


__all__ = ["Ceiling", "Trial", "U_MAX", "quickest", "trial", "validated_ceiling"]
