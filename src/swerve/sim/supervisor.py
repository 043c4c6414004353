"""The planning layer in the closed loop: detection, (re-)planning, the reference switch, braking.

:class:`Supervisor` is what :func:`swerve.sim.simulate` calls every control step (its ``hook``):
it reports the tracked road users to the planner (:func:`tracker_report`), asks the
:class:`~swerve.planning.Replanner` for a verdict (at detection, or when the last point would
pass: ``[planner] trigger``), and executes it: an ``Avoid`` becomes the controller's new CoG
reference (the plan mapped through the road's own Frenet frame), a ``Brake`` full braking,
released once nothing is a threat any more. Each plan takes effect ``config.latency_s`` after
it was asked for, from the measured state. What it did is a typed :class:`PlanningLog`
(:meth:`Supervisor.log`), which the run's judge reads. The case it runs is a
:class:`swerve.scenarios.case.Case` (the scenarios are the floor below the closed loop).
"""

from __future__ import annotations

import collections
import math
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from swerve.control.design.tracking import tracking_model
from swerve.control.trackers import MODELLED
from swerve.planning import (
    Avoid,
    Brake,
    EgoState,
    NoThreat,
    Obstacle,
    PlannerConfig,
    Replanner,
    RoadLimits,
    plan,
)
from swerve.planning.kernels import V_STEER_MIN
from swerve.planning.margin import plan_with_margin
from swerve.planning.types import CURVATURE_WINDOW_M
from swerve.road import ReferencePath
from swerve.scenarios.case import Case
from swerve.vehicle.actuator import BrakeParams
from swerve.vehicle.stopping import stop_limit

BACK = 2.0
"""A new reference starts this far [m] behind the CoG (straight, so the CoG projects on it)."""
DT_CONTROL = 0.01
"""The closed loop's control step [s] (:func:`swerve.sim.simulate`'s default)."""
KNOT_DT = 0.01
"""Time step [s] at which a plan's closed-form curvature is sampled into the reference path."""
ROAD_KNOT_DS = 1.0
"""Station step [m] at which a varying road's curvature is sampled into a reference's tail."""
RELEASE_CHECK_S = 0.1
"""How often [s] the planner looks again under braking, to release the brake once no road user
is a threat (braking to the threat's speed, not to a standstill behind a moving car)."""
RELEASE_DV_MPS = 0.1
"""The brake is released only once the ego car is no more than this [m/s] faster than the road
user it braked for (which it may have passed through after a contact: then it stops)."""


WARMED_KEPT = 64
"""Warm-ups a process remembers (:meth:`Supervisor._warm_up`)."""
_WARMED: collections.OrderedDict = collections.OrderedDict()


@dataclass
class PlanEvent:
    """One planner call that changed what the car does."""

    t: float
    verdict: Avoid | Brake | NoThreat
    latency_us: float
    trigger: str
    ego: EgoState
    obstacles: tuple[Obstacle, ...]
    reference: ReferencePath | None = None  # the CoG reference built from an Avoid
    t_effect: float | None = None  # when it took effect (t + the planner latency)
    margin: float = 0.0  # tracking margin [m] beyond y_safe it was planned with


def tracker_report(tracks, t: float, ego: EgoState) -> list[Obstacle]:
    """The tracker's report at t: every detected road user on the map that can still meet the
    ego car (ahead, alongside, or behind and faster), gap from the current ego front bumper."""
    obs = []
    for tr in tracks:
        if t < tr.detected_at:
            continue
        o = tr.report(t, ego.s)
        if o is None:
            continue  # not on the map now
        if o.s + o.bbox[0] < -ego.length and o.v_x <= ego.v:
            continue  # behind the ego car and not closing: it cannot meet the manoeuvre
        obs.append(o)
    return obs


class LostControl(Exception):
    """The car spun: its course crosses the road, so it has no lateral state to plan from."""


class Supervisor:
    """The planning layer in the loop: detection, the :class:`Replanner`, reference switch,
    braking. ``transform`` turns a new ``Avoid`` into the one executed (Fig. 20's static plan)."""

    def __init__(self, case: Case, vehicle, design, config: PlannerConfig, controller,
                 transform=None):
        self.case, self.vehicle, self.design, self.config = case, vehicle, design, config
        self.road, self.limits, self.tracks, self.ctrl = (case.road, case.limits,
                                                          list(case.tracks), controller)
        self.transform = transform
        # a flickering tracker (swerve.sim.perturb.Perturbation.tracker): None reports exactly
        self.flicker = None
        self.v0 = case.v0
        # a car at rest warms the planner up at its lowest swerving speed
        self._v_warm = max(case.v0, V_STEER_MIN)
        self.events: list[PlanEvent] = []
        self.latencies: list[float] = []
        self.braking = False
        self.released_at: list[float] = []  # when braking stopped: no threat left
        self._t_release_check = -math.inf
        self._brake_for = None  # the id of the road user the active brake is for
        self.active: PlanEvent | None = None  # the Avoid being executed
        # the CoG's road station, each projection's start (a road that comes back on itself,
        # a circle's laps, is then followed lap by lap): at first, where the car starts
        self._s_road = case.s_front0 - vehicle.cog_to_front
        self.lost_control_at: float | None = None  # when the car spun (the run ends there)
        self.cog_at = (math.nan, math.nan, math.nan)  # the last (x, y) projected, its station
        self.road_now = case.limits  # the planner's road where the ego car is
        # full braking as the car delivers it (:func:`swerve.sim.braking.braking_deceleration`,
        # set by run_case once the plant exists); mu g until then
        self.a_brake_car = math.inf
        self.first: PlanEvent | None = None
        self.trigger = case.scenario.planner.trigger or (
            "detection" if case.commonroad is None else "last-point")
        self.dt_control = DT_CONTROL
        # a plan takes effect this many control steps after the step that asked for it
        self.latency_s = config.latency_s
        self.latency_steps = round(self.latency_s / self.dt_control)
        self._pending: list[PlanEvent] = []
        # error-aware planning: the tracker's predicted tracking error widens y_safe (the model
        # is of its own closed loop; a tracker without one plans on y_safe alone)
        self.predict = (tracking_model(design) if case.scenario.planner.error_aware
                        and getattr(controller, "name", "") in MODELLED
                        and getattr(design, "name", "cpc") == controller.name
                        and hasattr(design, "loops") else None)
        self._warm_up()
        self.replanner = Replanner(self.limits, config, predict=self.predict)

    def _warm_up(self) -> None:
        """One throw-away plan, so that latencies measure planning, not numba dispatch (nor
        the tracking model's transforms at the initial speed); once per process for the same
        planner, road, tracking model and start (a campaign's points of one design): what it
        warms stays warm, and it changes no plan (every cache it fills is of pure functions)."""
        key = (id(self.predict), self.config, self.limits, self._v_warm,
               self.case.lateral_offset, self.vehicle.length, self.vehicle.width)
        ref = _WARMED.get(key, False)
        if ref is not False and (ref() if ref is not None else None) is self.predict:
            _WARMED.move_to_end(key)  # (a model gone, its id reused, is warmed anew)
            return
        # the tracking model by a weak reference: a campaign's process keeps no design alive
        _WARMED[key] = None if self.predict is None else weakref.ref(self.predict)
        while len(_WARMED) > WARMED_KEPT:
            _WARMED.popitem(last=False)
        if self.predict is not None:
            self.predict.warm(self._v_warm)
        y0 = self.case.lateral_offset
        ego = EgoState(v=self._v_warm, length=self.vehicle.length, width=self.vehicle.width, y=y0)
        rp = Replanner(self.limits, self.config, predict=self.predict)
        for k, vy in enumerate((0.0, 0.5, -0.5)):  # a first plan and re-plans
            rp.update(0.1 * k, ego, [Obstacle(s=30.0, y=y0, length=4.0, width=1.8, v_y=vy)])
        # and a Brake (an obstacle too close to steer around), whose kernels compile apart
        Replanner(self.limits, self.config).update(
            0.0, ego, [Obstacle(s=0.5, y=y0, length=4.0, width=1.8)])

    def _watch(self, ego: EgoState, obs: list[Obstacle]) -> str | None:
        """The last-point trigger: why to act now, or None to keep watching. Acts when the last
        point to brake (to the obstacle's speed if it moves the same way) with ``y_safe`` of
        the gap left, or the last point to steer (whose swerve clears by ``y_safe``), would be
        passed by the next control step, where a plan would come too late (the last points hold
        the planner latency and the T_r preview); at once when it is already passed (a cut-in
        seen late) or the obstacle cannot be braked to (oncoming). The brake's y_safe is the
        margin brake-first keeps, and the swerve's: without it a Brake at the last point to
        brake stops within millimetres on the planner's own model, and touches on a car that
        brakes a few centimetres longer than the model (a 1-2 m/s contact on the MB plant)."""
        if not obs:
            return None
        v, _ = plan_with_margin(lambda cfg: plan(ego, self.road_now, obs, cfg), self.config,
                                self.predict, ego.v)
        if isinstance(v, NoThreat) or v.critical is None:
            return None
        o = obs[v.critical]
        gap = o.s - max(ego.v - o.v_x, 0.0) * self.dt_control  # at the next decision
        lb = v.last_point_to_brake_m
        if lb is None:
            return "last point: an obstacle it cannot brake to"
        ls = v.last_point_to_steer_m
        if gap <= lb + self.config.y_safe:
            return f"last point to brake ({lb:.1f} m, and y_safe {self.config.y_safe:g} m)"
        if ls is not None and gap <= ls:
            return f"last point to steer ({ls:.1f} m)"
        return None

    def _ego_state(self, t: float, out, m) -> EgoState:
        """Ego at its front-bumper station: the measured lateral state (footprint centre line
        offset, heading relative to the road, path curvature r / v) until a plan is executed;
        then the executed reference's, from which a re-plan continues (the previewed
        curvature stays continuous)."""
        veh = self.vehicle
        pr = self.road.project(out[0], out[1], self._s_road)
        self._s_road = pr.s
        self.cog_at = (out[0], out[1], pr.s)
        self.road_now = self._limits_at(pr.s + veh.cog_to_centre)
        s_front = pr.s + veh.cog_to_front - self.case.s_front0
        v = max(float(out[3]), 0.5)
        if self.active is not None:
            path = self.active.verdict.path
            y, psi, rho = path.state(t - self.active.t)
            # the plan's curvature relative to the road it was planned on, on the road here
            rho += self.road_now.curvature - path.kappa
        else:
            off = veh.cog_to_centre
            fc = self.road.project(out[0] + off * math.cos(out[2]),
                                   out[1] + off * math.sin(out[2]), pr.s)
            y = fc.e
            # the path's heading is the course of the footprint centre, where y is measured
            # (yaw plus that point's slip: its lateral speed is v_y + r d), not the body's yaw
            course = float(out[2]) + math.atan2(float(out[4]) + float(out[5]) * off,
                                                max(float(out[3]), 0.5))
            psi = (course - fc.psi_path + math.pi) % (2.0 * math.pi) - math.pi
            if not abs(psi) < 0.5 * math.pi:  # across the road or backwards: no lateral state
                raise LostControl(f"the ego car's course is {psi:.2f} rad off the road")
            rho = float(out[5]) / v
            if not abs(rho) <= 1.0:  # a radius under 1 m: spinning (beyond the planner's range)
                raise LostControl(f"the ego car turns on a {1.0 / abs(rho):.2f} m radius at "
                                  f"{float(out[3]):.2f} m/s: it is spinning")
        # what full braking would deliver from now on the path the brake keeps to (the
        # controller's: the lane, or the plan being executed; m.s is the CoG's station on it):
        # the brake request below executes the cornering limit where the car is, at its speed
        # there, so the planner's braking predictions (one constant deceleration) use the
        # largest that limit allows all along the stop they predict (a bend ahead, reached
        # slower)
        cfg = self.config
        a_brake = stop_limit(cfg.brake, self.ctrl.path, m.s, v, cfg.mu, veh,
                             a_top=self.a_brake_car, lead_s=cfg.latency_s)
        return EgoState(v=v, y=y, psi=psi, rho=rho, length=veh.length, width=veh.width,
                        s=s_front, a_brake=a_brake)

    def _limits_at(self, s: float) -> RoadLimits:
        """The planner's road at road station s: the case's limits, with the road's curvature
        there (averaged over ``CURVATURE_WINDOW_M``, within the case's range) on a road whose
        curvature varies."""
        if self.case.constant_curvature:
            return self.limits
        lo, hi = self.limits.curvature_range
        k = min(max(self.road.mean_curvature(s, CURVATURE_WINDOW_M), lo), hi)
        return RoadLimits(left=self.limits.left, right=self.limits.right, curvature=k,
                          curvature_min=lo, curvature_max=hi)

    def _obstacles(self, t: float, ego: EgoState) -> list[Obstacle]:
        obs = tracker_report(self.tracks, t, ego)
        return obs if self.flicker is None else self.flicker(obs, t)

    def _brake(self, m) -> float:
        """Full braking, less on a bend: each axle keeps lateral grip for the path (ESC-like)."""
        return BrakeParams.cornering_limit(max(m.v, 0.0), m.kappa, self.config.mu, self.vehicle)

    def _apply(self, ev: PlanEvent, t: float, m) -> None:
        """A plan takes effect: the controller follows its reference, or braking starts."""
        ev.t_effect = t
        if isinstance(ev.verdict, Brake):
            self.braking = True
            c = ev.verdict.critical
            self._brake_for = ev.obstacles[c].id if c is not None else None
            return
        if self.transform is not None:
            ev.verdict = self.transform(ev.verdict)
        ev.reference = self._reference(ev.verdict, m, tau=t - ev.t)
        self.ctrl.set_path(ev.reference)
        self.active = ev

    def _release(self, t: float, out, m) -> bool:
        """Braking is to the threat's speed, as the planner's braking predictions assume:
        every ``RELEASE_CHECK_S`` under braking the planner looks again, and when nothing is a
        threat any more (the ego car is down to the speed of every slower road user on its
        path) the brake is released; the car goes on at that speed, watched as before."""
        if t < self._t_release_check + RELEASE_CHECK_S - 1e-9:
            return False
        self._t_release_check = t
        ego = self._ego_state(t, out, m)
        obs = self._obstacles(t, ego)
        for tr in self.tracks:  # down to the speed of what it braked for, even once that is
            # behind it (passed through after a contact: then it stops)
            if (tr.id == self._brake_for and tr.exists_at(t)
                    and ego.v > tr.state(t)[2] + RELEASE_DV_MPS):
                return False
        if self.trigger == "last-point":
            # released as it was engaged: once nothing must be acted on before the next
            # decision (a walking-pace Brake for a queue 20 m ahead is no reason to stop)
            if self._watch(ego, obs) is not None:
                return False
        elif obs and not isinstance(plan(ego, self.road_now, obs, self.config), NoThreat):
            return False
        self.braking = False
        self.released_at.append(t)
        self.active = None
        self.replanner = Replanner(self.road_now, self.config, predict=self.predict)
        if self.trigger != "last-point":  # remembered: re-checked as time goes by
            self.replanner.update(t, ego, obs)
        return True

    def __call__(self, t: float, out, m) -> float:
        try:
            return self._decide(t, out, m)
        except LostControl:  # the run ends here (RunEnd: "lost_control"), braking
            self.lost_control_at = t
            return self._brake(m)

    def _decide(self, t: float, out, m) -> float:
        if self.braking and not self._release(t, out, m):
            return self._brake(m)
        if not any(t >= tr.detected_at for tr in self.tracks):
            return 0.0
        ego = self._ego_state(t, out, m)
        while self._pending and self._pending[0].t + self.latency_s <= t + 1e-9:
            self._apply(self._pending.pop(0), t, m)  # a plan asked for latency_s ago
            if self.braking:
                return self._brake(m)
        obs = self._obstacles(t, ego)
        self.replanner.road = self.road_now
        before = self.replanner.active
        watch = None
        if before is None and self.trigger == "last-point":
            watch = self._watch(ego, obs)
            if watch is None:
                return 0.0  # nothing to act on yet
        n0 = self.replanner.n_plans
        t0 = time.perf_counter()
        verdict = self.replanner.update(t, ego, obs)
        lat = (time.perf_counter() - t0) * 1e6
        if self.replanner.n_plans == n0:
            return 0.0  # nothing changed: no plan was made
        self.latencies.append(lat)
        trigger = (watch or "first detection") if before is None else "obstacle change: re-plan"
        if verdict is before:
            trigger += " (active plan kept)"
        ev = PlanEvent(t=t, verdict=verdict, latency_us=lat, trigger=trigger, ego=ego,
                       obstacles=tuple(obs), margin=self.replanner.margin)
        self.first = self.first or ev
        self.events.append(ev)
        if (isinstance(verdict, Avoid) and verdict is not before) or isinstance(verdict, Brake):
            if self.latency_steps == 0:
                self._apply(ev, t, m)
                if self.braking:
                    return self._brake(m)
            else:
                self._pending.append(ev)
        return 0.0

    def _reference(self, verdict: Avoid, m, tau: float = 0.0) -> ReferencePath:
        """The CoG reference of a plan from ``tau`` after its planning instant (the latency):
        the plan itself in the road's own frame, then the target lane.

        The plan is a lateral shift relative to the road (eq. 16): at time t its footprint
        centre is at road station s_c(t) = s_c0 + v t with offset y(t) and heading psi(t) to
        the road, so the CoG, cog_to_centre d behind it, is at (s_c - d cos psi, y - d sin psi).
        Those road coordinates, through the road's Frenet frame, are the reference: its
        curvature is the road's at each station, corrected for the offset (kappa / (1 - kappa
        y)), plus the shift's, exactly, and once the manoeuvre is over it is the road's
        parallel at the plan's final offset, so it cannot drift across the lanes."""
        p = verdict.path
        d = self.vehicle.cog_to_centre
        t_m = max(p.t_finish - tau, 0.0)
        ts = np.arange(0.0, t_m + KNOT_DT, KNOT_DT)
        y = np.asarray(p.y(ts + tau))
        psi = np.asarray(p.psi(ts + tau))
        s_c0 = self._s_road + d  # the centre's road station now (the CoG's plus d)
        s_cg = s_c0 + p.v * ts - d * np.cos(psi)
        y_cg = y - d * np.sin(psi)
        # BACK m before the CoG on the CoG curve's own initial slope and bend (the quadratic
        # through its first points: the CoG path's heading is not the centre's), so that the
        # CoG projects inside the new path and the curvature is continuous at it; then the
        # manoeuvre, then the target lane at its final offset
        s_b = s_cg[0] + np.linspace(-BACK, 0.0, 9)[:-1]
        q = np.polyfit(s_cg[:3] - s_cg[0], y_cg[:3], 2)
        y_b = np.polyval(q, s_b - s_cg[0])
        tail = max(self.v0 * self.case.duration, 50.0) + 100.0
        s_end = min(s_cg[-1] + tail, float(self.road.s[-1]) - 0.1)
        s_t = np.arange(s_cg[-1] + ROAD_KNOT_DS, s_end, ROAD_KNOT_DS)
        s_all = np.concatenate([s_b, s_cg, s_t])
        y_all = np.concatenate([y_b, y_cg, np.full_like(s_t, y_cg[-1])])
        x, yw = self.road.from_frenet(s_all, y_all)
        return ReferencePath.from_waypoints(x, yw, ds=0.1)


SupervisorFactory = Callable[..., object]
"""``factory(case, vehicle, design, config, controller)`` -> an object with
``__call__(t, out, m) -> deceleration request [m/s^2]`` and the attributes ``events``,
``latencies``, ``braking``, ``first`` and ``config`` (see :class:`Supervisor`)."""


@dataclass(frozen=True)
class PlanningLog:
    """What the planning layer of a run did: the typed record its judge reads."""

    events: tuple  # PlanEvent (or a peer's events), in time order
    latencies_us: tuple[float, ...]  # the wall time of each planner call that planned
    first: object | None  # the first event (None: nothing was ever planned)
    braked: bool  # full braking was requested at some point
    braking: bool  # and is still on at the end
    released_at: tuple[float, ...]  # when braking stopped: no threat left
    steered: bool  # an Avoid was executed
    config: PlannerConfig
    a_brake_car: float | None  # the car's full braking the planner used [m/s^2]
    latency_s: float | None  # the planner latency the loop applied [s]
    predict: Callable | None = None  # the error-aware planner's tracking model (None: off)


def planning_log(sup) -> PlanningLog:
    """The :class:`PlanningLog` of a supervisor: swerve's own or a peer's (whose attributes
    ``events``, ``latencies``, ``braking``, ``first``, ``config`` and, optionally,
    ``steered``, ``released_at``, ``a_brake_car``, ``latency_s``, ``predict`` are read)."""
    released = tuple(getattr(sup, "released_at", ()))
    steered = getattr(sup, "steered", None)
    if steered is None:
        steered = any(isinstance(e.verdict, Avoid) for e in sup.events)
    return PlanningLog(events=tuple(sup.events), latencies_us=tuple(sup.latencies),
                       first=sup.first, braked=bool(sup.braking or released),
                       braking=bool(sup.braking), released_at=released, steered=bool(steered),
                       config=sup.config, a_brake_car=getattr(sup, "a_brake_car", None),
                       latency_s=getattr(sup, "latency_s", None),
                       predict=getattr(sup, "predict", None))


__all__ = ["CURVATURE_WINDOW_M", "DT_CONTROL", "RELEASE_CHECK_S", "RELEASE_DV_MPS", "PlanEvent",
           "PlanningLog", "Supervisor", "SupervisorFactory", "planning_log", "tracker_report"]
