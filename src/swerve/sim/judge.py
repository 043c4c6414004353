"""The judge: what a run executed, against the obstacles and the road, as a summary.

The outcome is judged on what was *executed*: the ego footprint against every obstacle
footprint (:mod:`swerve.sim.clearance`), whatever was planned. :class:`RunResult` is everything
a run produced; its ``summary`` (:class:`RunSummary`) is ``summary.json``.
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass, field

import numpy as np

from swerve.control.trackers import DEFAULT_TRACKER, MODELLED
from swerve.planning import Avoid, Brake, RoadLimits
from swerve.planning.kernels import V_STEER_MIN
from swerve.planning.margin import MARGIN_TOL
from swerve.planning.obstacles import ObstacleTrack, road_box
from swerve.road import ReferencePath
from swerve.scenarios.case import ROAD_BACK, Case, CommonRoadCase
from swerve.scenarios.schema import Scenario
from swerve.sim.clearance import collisions, densify, footprint_clearance, rectangles
from swerve.sim.result import SimResult
from swerve.sim.supervisor import PlanEvent, PlanningLog, planning_log
from swerve.units import G

SUMMARY_SCHEMA_VERSION = 2
"""Version of ``summary.json``'s layout (2: ``collisions``, ``ended_by``, ``oracles.agree``)."""
MAP_END_TOL = 0.1
"""The footprint is beyond the mapped road once its front is this close [m] to the station where
the map ends: the lanelets' end edge need not be normal to the centre line, and a yawed
footprint's front corner leads its centre (at ZAM_Over's end the front-left corner of a car in
the left lane touches the end edge 2 cm before its centre does)."""


@dataclass
class RunResult:
    """Everything a run produced: summary numbers, the logs and the plans."""

    scenario: Scenario
    summary: RunSummary
    sim: SimResult
    design: object
    road: ReferencePath
    ego_centre: tuple[np.ndarray, np.ndarray, np.ndarray]
    obstacle_log: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]]
    tracks: list[ObstacleTrack]
    events: list[PlanEvent] = field(default_factory=list)
    latencies_us: list[float] = field(default_factory=list)
    frame: tuple[float, float, float] = (0.0, 0.0, 0.0)  # output frame's origin pose (world)
    limits: RoadLimits | None = None
    commonroad: CommonRoadCase | None = None  # None for a TOML scenario
    s_front0: float = ROAD_BACK  # road station of the ego front bumper at t = 0 [m]
    planning: PlanningLog | None = None  # what the planning layer did (typed)
    tracker_design: object = None  # the tracker's design (LQRDesign; the CPC's for cpc)

    def to_output(self, x, y, yaw):
        """World (simulation) coordinates to the output frame (see :class:`Case`; the
        identity for a CommonRoad case)."""
        x0, y0, p0 = self.frame
        c, s = np.cos(p0), np.sin(p0)
        dx, dy = np.asarray(x) - x0, np.asarray(y) - y0
        return c * dx + s * dy, -s * dx + c * dy, np.asarray(yaw) - p0


class RunSummary(dict):
    """``summary.json`` as a typed result in the style of SciPy's ``OptimizeResult``: a dict
    (what JSON and users' scripts read, key for key) whose keys are also attributes
    (``run.summary.outcome``); :data:`SUMMARY_FIELDS` says what each one is."""

    def __getattr__(self, name: str):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None

    def __setattr__(self, name: str, value) -> None:
        self[name] = value

    def __dir__(self):
        return list(self.keys())

    def to_dict(self) -> dict:
        """A plain dict (what ``summary.json`` holds)."""
        return dict(self)


SUMMARY_FIELDS = {
    "schema_version": "version of this layout (SUMMARY_SCHEMA_VERSION)",
    "scenario": "the scenario's name",
    "outcome": "avoided, braked, no_threat, collision, lost_control (spun or left the road by "
               "more than LEFT_ROAD_M) or plant_error: what was executed",
    "verdict": "the last plan's verdict: avoid, brake or no_threat (None: never planned)",
    "policy": "steer-first or brake-first",
    "side": "left or right for an Avoid",
    "ttc_s": "time to collision at the first plan [s]",
    "last_point_to_brake_m": "gap at which braking alone still avoids, at the first plan [m]",
    "last_point_to_steer_m": "gap at which steering still avoids, at the first plan [m]",
    "max_tracking_error_m": "largest executed lateral error of the CoG from its reference [m]",
    "predicted_tracking_error_m": "the tracker's closed-loop model's peak error for the plans",
    "rms_tracking_error_m": "RMS executed tracking error [m]",
    "peak_lateral_accel_g": "largest executed lateral acceleration [g]",
    "peak_sideslip_deg": "largest executed side-slip angle [deg]",
    "min_clearance_m": "smallest executed footprint distance to any obstacle [m]",
    "road_departure_m": "how far the footprint crossed a road limit [m] (0: never)",
    "replans": "plans after the first",
    "plan_latency_us": "median and max compute time of a plan [us]",
    "braking_deceleration_mps2": "what this car's brakes deliver, as the planner assumed",
    "brake_released_s": "times [s] a brake was released once the threat was gone",
    "planner_latency_ms": "the latency a plan takes effect after [ms] ([planner] latency_ms)",
    "planner_impl": "python (swerve's numba kernels) or c (the exported C planner) planned",
    "warnings": "what the reader must know (least-bad swerves, slow plans, lost grip)",
    "vehicle": "the ego footprint: length_m, width_m",
    "plant": "the plant the run flew",
    "controller": "the tracker",
    "y_safe_m": "the safety margin planned with [m]",
    "tracking_margin_m": "the error-aware margin added to y_safe [m]",
    "tracking_margin_needed_m": "the largest margin a plan needed (beyond what fitted) [m]",
    "T_min_s": "the planner's quickest sinusoid period [s]",
    "rho_rate_max_1pms": "the planner's curvature-rate bound [1/(m s)]",
    "T_r_s": "the CPC's preview time [s]",
    "duration_s": "simulated time [s]",
    "first_contact_s": "time of the first executed contact [s]",
    "peak_steer_rate_radps": "largest road-wheel rate [rad/s]",
    "steer_limited_s": "time at the steering angle or rate limit [s]",
    "impact_speed_mps": "the Brake verdict's predicted impact speed [m/s]",
    "plant_error": "why the plant left its modelled range",
    "obstacles_not_passed": "ids of road users the ego did not get past",
    "collisions": "every executed contact: obstacle id, time, speeds",
    "ended_by": "what ended the run (duration, passed, map_end, standstill, lost_control, ...)",
    "beyond_map_from_s": "when the footprint left the mapped road [s]",
    "on_map_from_s": "when the footprint got onto the mapped road [s]",
    "goal_reached": "whether the CommonRoad planning problem's goal was reached",
}
"""The keys of a run's summary (a CommonRoad case adds its own ``commonroad`` entries, the run
adds ``accel_ceiling``, ``accel_ceiling_validated`` and ``oracles``)."""


def judge(case: Case, res: SimResult, design, vehicle, sup, plant_name, tdesign=None):
    """Executed footprints against obstacles and road limits, as a :class:`RunResult` with its
    :class:`RunSummary`. The planning layer is read through its typed
    :class:`~swerve.sim.supervisor.PlanningLog`."""
    log = planning_log(sup)
    road, tracks = case.road, list(case.tracks)
    off = vehicle.cog_to_centre
    cx = res.x + off * np.cos(res.psi)
    cy = res.y + off * np.sin(res.psi)
    yaw = res.psi
    obs_log = _obstacle_log(case, res.t)
    clr, hits = _executed_check(case, res.t, cx, cy, yaw, vehicle)
    summary = _summary(case, res, design, vehicle, log, plant_name, tdesign, (cx, cy, yaw),
                       clr, hits)
    summary.update(case.summary_extra)
    if case.frame is None:  # the ego front bumper at t = 0, x along its heading
        p0 = float(res.psi[0])
        frame = (float(res.x[0]) + vehicle.cog_to_front * math.cos(p0),
                 float(res.y[0]) + vehicle.cog_to_front * math.sin(p0), p0)
    else:
        frame = case.frame
    return RunResult(scenario=case.scenario, summary=summary, sim=res, design=design,
                     tracker_design=tdesign or design, road=road,
                     ego_centre=(cx, cy, yaw), obstacle_log=obs_log, tracks=tracks,
                     events=list(log.events), latencies_us=list(log.latencies_us), frame=frame,
                     limits=case.limits, commonroad=case.commonroad, s_front0=case.s_front0,
                     planning=log)


def _obstacle_log(case: Case, t) -> dict:
    """Every road user of the scenario, tracked or not, while it is on the map (the truth:
    recorded motion where there is one); NaN in the log where it is not there."""
    obs_log = {}
    for tr in case.tracks:
        xw, yw, pw = _world_footprint(case.road, tr, t, case.s_front0)
        gone = ~tr.exists(t)
        obs_log[tr.id] = tuple(np.where(gone, np.nan, a) for a in (xw, yw, pw))
    return obs_log


def _executed_check(case: Case, t, cx, cy, yaw, vehicle):
    """(clearance, collisions) of the executed footprint on a 4x finer time grid (2.5 ms at
    100 Hz logging)."""
    tf, fx, fy, fyaw = densify(t, 4, cx, cy, np.unwrap(yaw))
    r_ego = 0.5 * math.hypot(vehicle.length, vehicle.width)
    worlds, near = {}, np.zeros(len(tf), dtype=bool)
    for tr in case.tracks:
        xw, yw, pw = _world_footprint(case.road, tr, tf, case.s_front0)
        there = tr.exists(tf)
        worlds[tr.id] = (xw, yw, pw, there)
        near |= _within_reach(fx, fy, xw, yw, there, r_ego + 0.5 * math.hypot(tr.length,
                                                                               tr.width))
    # footprints only where a contact or the closest approach can be (None elsewhere: no
    # polygon, no contact, no distance)
    ego_poly = _polygons_at(near, fx, fy, fyaw, vehicle.length, vehicle.width)
    obs_geo = {}  # id -> (polygons, x, y, present) on the fine grid
    for tr in case.tracks:
        xw, yw, pw, there = worlds[tr.id]
        obs_geo[tr.id] = (_polygons_at(near, xw, yw, pw, tr.length, tr.width), xw, yw,
                          there & near)
    clr = footprint_clearance(ego_poly, {k: g[0] for k, g in obs_geo.items()}, tf,
                              {k: g[3] for k, g in obs_geo.items()})
    hits = collisions(tf, (fx, fy, fyaw), ego_poly, obs_geo, vehicle.length, vehicle.width)
    return clr, hits


def _within_reach(ex, ey, ox, oy, there, r_sum: float) -> np.ndarray:
    """The times at which two footprints (centres (ex, ey) and (ox, oy), circumradii summing
    to ``r_sum``) can be at the smallest distance they reach while ``there``: their distance
    is at most the centres' and at least that less ``r_sum``."""
    dc = np.hypot(ox - ex, oy - ey)
    dc = np.where(there & np.isfinite(dc), dc, np.inf)
    ub = float(np.min(dc)) if dc.size else np.inf
    return dc - r_sum <= ub + 1e-9


def _polygons_at(mask, cx, cy, yaw, length: float, width: float) -> np.ndarray:
    """Footprint rectangles where ``mask`` holds, None elsewhere (an object array)."""
    out = np.full(len(mask), None, dtype=object)
    if mask.any():
        out[mask] = rectangles(cx[mask], cy[mask], yaw[mask], length, width)
    return out


LEFT_ROAD_M = 0.5
"""A footprint that crossed a road limit by more than this [m] left the road: the run is
``lost_control``, not a success (a corner over the edge line by less gets a warning)."""


def _outcome(collided: bool, res: SimResult, log, departure_m: float) -> tuple[str, str]:
    """(outcome, ended_by) of what was executed: a collision, else a car that spun or left the
    road (``lost_control``), else what the planning layer did."""
    if collided:
        outcome = "collision"
    elif not res.success:
        outcome = "plant_error"  # the plant left its modelled range before the end: no verdict
    elif res.message == "lost_control" or departure_m > LEFT_ROAD_M:
        outcome = "lost_control"
    elif log.braked:
        outcome = "braked"
    elif log.steered:
        outcome = "avoided"
    else:
        outcome = "no_threat"
    ended_by = ("plant_error" if not res.success else
                {"completed": "duration"}.get(res.message, res.message))
    return outcome, ended_by


def _on_map(case: Case, t, cx, cy, vehicle) -> tuple[float | None, float | None]:
    """(beyond_map_from_s, on_map_from_s): the part of the run on the mapped road, from when
    the ego rear is on it (a planning problem may start the car at the very start of the map)
    until its front bumper reaches the map's end; beyond the map there is no road to judge."""
    beyond, on_map = None, None
    if math.isfinite(case.map_end) or math.isfinite(case.map_start):
        s_c, _ = case.road.to_frenet(cx, cy)
        s_c = np.asarray(s_c)
        past = np.flatnonzero(s_c + 0.5 * vehicle.length >= case.map_end - MAP_END_TOL)
        beyond = float(t[past[0]]) if past.size else None
        if s_c[0] - 0.5 * vehicle.length < case.map_start:
            on = np.flatnonzero(s_c - 0.5 * vehicle.length >= case.map_start)
            on_map = float(t[on[0]]) if on.size else float(t[-1])
    return beyond, on_map


def _summary(case, res, design, vehicle, log, plant_name, tdesign, ego, clr, hits):
    """The run's :class:`RunSummary` (:data:`SUMMARY_FIELDS`)."""
    sc, t = case.scenario, res.t
    cx, cy, yaw = ego
    departure = _road_departure(case.road, cx, cy, yaw, vehicle, case.limits)
    outcome, ended_by = _outcome(bool(hits), res, log, departure)
    beyond, on_map = _on_map(case, t, cx, cy, vehicle)
    controller = sc.controller.name or DEFAULT_TRACKER
    needs = _margins_needed(log)
    last = log.events[-1].verdict if log.events else None
    first = log.first.verdict if log.first else None
    metrics = res.metrics()
    lat = list(log.latencies_us)
    return RunSummary({
        "schema_version": SUMMARY_SCHEMA_VERSION,
        "scenario": sc.scenario.name,
        "outcome": outcome,
        "verdict": _kind(last),
        "policy": sc.planner.policy,
        "side": last.side if isinstance(last, Avoid) else None,
        "ttc_s": _num(first.ttc_s) if first is not None else None,
        "last_point_to_brake_m": _num(first.last_point_to_brake_m) if first else None,
        "last_point_to_steer_m": _num(first.last_point_to_steer_m) if first else None,
        "max_tracking_error_m": metrics.max_error_m,
        "predicted_tracking_error_m": (_predicted_error(tdesign or design, log.events)
                                       if controller in MODELLED else None),
        "rms_tracking_error_m": metrics.rms_error_m,
        "peak_lateral_accel_g": metrics.peak_ay_g,
        "peak_sideslip_deg": metrics.peak_beta_deg,
        "min_clearance_m": _num(clr.min_distance_m),
        "road_departure_m": departure,
        "replans": max(0, sum(1 for e in log.events
                              if e.verdict is None or isinstance(e.verdict, Avoid | Brake)) - 1),
        "plan_latency_us": {"median": statistics.median(lat) if lat else None,
                            "max": max(lat) if lat else None},
        "braking_deceleration_mps2": _num(log.a_brake_car),
        "brake_released_s": list(log.released_at),
        "planner_latency_ms": (None if log.latency_s is None
                               else 1000.0 * log.latency_s),
        "planner_impl": "python" if log.config.kernels is None else "c",
        "warnings": (_start_warning(case.v0) + _map_warning(on_map, t)
                     + _warnings(log, lat, needs) + _slip_warning(res, log, sc.road.friction)
                     + _promise_warnings(outcome, log, clr.min_distance_m, departure, last,
                                         hits)),
        "vehicle": {"length_m": vehicle.length, "width_m": vehicle.width},
        "plant": plant_name,
        "controller": controller,
        "y_safe_m": log.config.y_safe,
        "tracking_margin_m": _tracking_margin(log.events),
        "tracking_margin_needed_m": max((n for _, n in needs), default=None),
        "T_min_s": log.config.T_min,
        "rho_rate_max_1pms": _num(log.config.rho_rate_max),
        "T_r_s": design.T_r,
        "duration_s": float(t[-1]),
        "first_contact_s": hits[0].t_s if hits else None,
        "peak_steer_rate_radps": metrics.peak_steer_rate_radps,
        "steer_limited_s": _steer_limited_s(res, vehicle),
        "impact_speed_mps": (_num(last.impact_speed_mps) if isinstance(last, Brake) else None),
        "plant_error": None if res.success else res.message,
        "obstacles_not_passed": _not_passed(case.road, list(case.tracks), case.s_front0, t, cx,
                                            cy, res.v, vehicle),
        "collisions": [c.to_dict() for c in hits],
        "ended_by": ended_by,
        "beyond_map_from_s": beyond,
        "on_map_from_s": on_map,
        "goal_reached": None,
    })


def _predicted_error(design, events) -> float | None:
    """The largest peak tracking error the design's linear closed loop predicts for the plans
    the car executed (:mod:`swerve.control.design.tracking`); None without one."""
    from swerve.control.design.tracking import TrackingPredictor

    peaks = [TrackingPredictor(design, ev.ego.v).peak_error(ev.verdict.path)
             for ev in events if isinstance(getattr(ev, "verdict", None), Avoid)
             and getattr(ev, "t_effect", None) is not None and hasattr(design, "loops")]
    return max(peaks) if peaks else None


def _tracking_margin(events) -> float | None:
    """The largest margin [m] beyond y_safe the executed plans were made with (error-aware
    planning, :mod:`swerve.planning.margin`); None when no Avoid was executed."""
    ms = [ev.margin for ev in events if isinstance(getattr(ev, "verdict", None), Avoid)
          and getattr(ev, "t_effect", None) is not None]
    return max(ms) if ms else None


def _margins_needed(log) -> list[tuple[PlanEvent, float]]:
    """Every executed Avoid with the tracking margin [m] it needed (its predicted footprint
    error); above its ``margin`` only where braking could not avoid the collision and the
    planner swerved with what fitted. Empty without error-aware planning."""
    predict = log.predict
    return [(ev, predict(ev.verdict.path, ev.ego.v)) for ev in log.events
            if predict is not None and isinstance(ev.verdict, Avoid)
            and ev.t_effect is not None]


def _map_warning(on_map: float | None, t) -> list[str]:
    """A run whose ego rear never got onto the mapped road: CommonRoad's road check has nothing
    to judge (:func:`swerve.scenarios.commonroad_export.commonroad_oracles`)."""
    if on_map is None or on_map < float(t[-1]):
        return []
    return ["the ego car's rear never got onto the mapped road (the planning problem starts it "
            "at the map's start): the drivability checker's road check had nothing to judge; "
            "swerve's road limits were judged over the whole run"]


def _start_warning(v0: float) -> list[str]:
    """What a run from rest or at walking pace simulated (the car has no drive: its speed only
    falls, by braking)."""
    if v0 >= V_STEER_MIN:
        return []
    if v0 < 0.5:
        return [f"the ego car starts at rest ({v0:g} m/s, the planning problem's initial "
                f"state); swerve models no drive (the car holds its speed and can only brake), "
                f"so it stood at its initial pose for the whole run: the outcome says whether "
                f"other road users reached it there, not how a start or a merge would go "
                f"(give a speed to run it moving)"]
    return [f"the ego car starts at walking pace ({3.6 * v0:.3g} km/h, below the planner's "
            f"{3.6 * V_STEER_MIN:g} km/h floor for a swerve): it holds that speed and can only "
            f"brake, never swerve"]


SLIP_LOST_DEG = 10.0
"""Side slip [deg] beyond which a car is out of its stable range (ESC intervenes near 5 deg at
speed; beyond 10 deg a driver no longer catches it)."""


def _slip_warning(res: SimResult, log, mu: float) -> list[str]:
    """A warning when the car's side slip left its stable range, whatever the outcome: from
    when, and, if no swerve had taken effect by then, that it slid keeping its lane (with what
    share of mu g the lane's curvature there needs at the car's speed)."""
    beta = np.degrees(np.abs(res.beta))
    over = np.flatnonzero(beta > SLIP_LOST_DEG)
    if over.size == 0:
        return []
    i = int(over[0])
    t_slip, peak = float(res.t[i]), float(beta.max())
    head = (f"the car's side slip reached {peak:.0f} deg (beyond {SLIP_LOST_DEG:.0f} deg) "
            + (f"from {t_slip:.2f} s" if i > 0 else "from the start (it did not settle into "
               "steady cornering on the start curve)"))
    swerved = [ev for ev in log.events if isinstance(getattr(ev, "verdict", None), Avoid)
               and getattr(ev, "t_effect", None) is not None and ev.t_effect <= t_slip + 1e-9]
    if swerved or not hasattr(res, "kappa"):
        return [f"{head}: it slid or spun, so the manoeuvre was not flown as planned even where "
                f"it cleared every obstacle"]
    braking = any(isinstance(getattr(ev, "verdict", None), Brake)
                  and getattr(ev, "t_effect", None) is not None and ev.t_effect <= t_slip + 1e-9
                  for ev in log.events)
    # the lane's curvature over the next 0.1 s (the first row's projection may fall just
    # before the lane's first sample, where it reads straight)
    v, near = float(res.v[i]), res.kappa[i:i + 11]
    k = float(near[int(np.argmax(np.abs(near)))])
    share = 100.0 * v * v * abs(k) / (mu * G)
    return [f"{head}, before any swerve: it slid or spun keeping its lane"
            f"{' with the brake requested' if braking else ''} (at {3.6 * v:.0f} km/h the "
            f"lane's curvature there, {k:.4f} 1/m, needs {share:.0f} % of mu g on mu {mu:.2g})"]


def _warnings(log, latencies_us, needs: list[tuple[PlanEvent, float]]) -> list[str]:
    """What the user must know about a run that its numbers do not say."""
    out = []
    for ev, need in needs:
        if ev.margin < need - MARGIN_TOL:
            out.append(
                f"the plan at {ev.t:.2f} s needed a {need:.2f} m tracking margin beyond "
                f"y_safe but only {ev.margin:.2f} m fitted; braking could not avoid the "
                f"collision, so it swerved: expect up to {need - ev.margin:.2f} m less "
                f"clearance, or that much beyond the road edge")
    lat_s = log.latency_s
    if lat_s is not None and latencies_us and max(latencies_us) > 1e6 * lat_s:
        out.append(f"a plan took {max(latencies_us) / 1e3:.2f} ms to compute, more than the "
                   f"planner latency of {1e3 * lat_s:.0f} ms the run assumed ([planner] "
                   f"latency_ms): on the car it would have taken effect later")
    return out


CLEARANCE_TOL_M = 1e-3
"""An executed Avoid's clearance may fall this much [m] short of y_safe before it is said."""
IMPACT_TOL_MPS = 0.5
"""A contact this much [m/s] faster than the Brake predicted is said: about what 50 ms of full
braking takes off (the contact's time resolution and the brake's jerk ramp)."""


def _promise_warnings(outcome: str, log, clearance, departure: float, last, hits) -> list[str]:
    """What a run promised and did not deliver, where its outcome does not already say it: an
    avoided run closer than y_safe or over a road limit, a Brake that hit harder than the
    impact speed it predicted, a contact before any plan (the verdict is a later plan's)."""
    out = []
    y_safe = log.config.y_safe
    if (outcome == "avoided" and clearance is not None and math.isfinite(clearance)
            and clearance < y_safe - CLEARANCE_TOL_M):
        out.append(f"the executed manoeuvre came {clearance:.3f} m from an obstacle, closer "
                   f"than y_safe ({y_safe:g} m) it was planned with")
    if outcome in ("avoided", "braked", "no_threat") and departure > 0.0:
        out.append(f"the footprint crossed a road limit by {departure:.3f} m (a corner over "
                   f"the edge; beyond {LEFT_ROAD_M:g} m the run is lost_control)")
    if isinstance(last, Brake) and hits:
        predicted = last.impact_speed_mps
        # the prediction is of the road user the Brake was for: its first contact with it
        c = last.critical
        oid = log.events[-1].obstacles[c].id if c is not None else hits[0].obstacle_id
        own = [h for h in hits if h.obstacle_id == oid]
        hit = own[0].relative_speed_mps if own else None
        if (hit is not None and predicted is not None and math.isfinite(predicted)
                and hit > predicted + IMPACT_TOL_MPS):
            out.append(f"the Brake predicted an impact at {predicted:.1f} m/s; the contact "
                       f"was at {hit:.1f} m/s")
    if hits:
        before = [e for e in log.events if e.t <= hits[0].t_s + 1e-9]
        if not before:  # the verdict reported was made after the contact, not before it
            out.append(f"the first contact (obstacle {hits[0].obstacle_id}, {hits[0].kind}, "
                       f"at {hits[0].t_s:.2f} s) came before any plan: the planner had not "
                       f"acted on that road user (faster, from behind or cutting in); the "
                       f"verdict reported is of a plan made after it")
    return out


def _world_footprint(road, tr: ObstacleTrack, t, s_f0: float):
    """World-frame centre and yaw of a road user's true footprint at times t."""
    s_c, y, yaw_rel = tr.footprint(t)
    xw, yw = road.from_frenet(s_c + s_f0, y)
    _, _, pw = road.pose(s_c + s_f0)
    return np.asarray(xw, dtype=float), np.asarray(yw, dtype=float), pw + yaw_rel


def _steer_limited_s(res: SimResult, vehicle) -> float:
    """Time [s] the road-wheel angle or its rate sat at (within 2 % of) its limit, or the
    plant flagged a limit: the tracked path asked for more than the steering gives."""
    a = res.arrays
    t = a["t"]
    if t.size < 2:
        return 0.0
    at = ((a["steer_limited"] > 0.5)
          | (np.abs(a["delta_rate"]) >= 0.98 * vehicle.max_steer_rate)
          | (np.abs(a["delta"]) >= 0.98 * vehicle.max_steer))
    return float(np.sum(at) * (t[1] - t[0]))


def _not_passed(road, tracks, s_f0: float, t, cx, cy, v, vehicle) -> list[int]:
    """Ids of the obstacles in its lane the ego car was still closing on, its rear not yet past
    their front, when the run ended: an outcome judged before the car got there."""
    s_ego, e_ego = road.to_frenet(np.array([cx[-1]]), np.array([cy[-1]]))
    rear = float(s_ego[0]) - 0.5 * vehicle.length
    out = []
    for tr in tracks:  # on the map, in the ego car's lane band, ahead of its rear, closing
        t_end = np.array([t[-1]])
        if not bool(tr.exists(t_end[0])):
            continue
        s_c, y, yaw = tr.footprint(t_end)
        _, _, vx, _ = tr.states(t_end)
        half_l, half_w = road_box(tr.length, tr.width, yaw)
        if abs(float(y[0]) - float(e_ego[0])) >= float(half_w[0]) + 0.5 * vehicle.width:
            continue
        if float(s_c[0]) + s_f0 + float(half_l[0]) > rear and float(v[-1]) > float(vx[0]) + 0.5:
            out.append(int(tr.id))
    return out


def _road_departure(road, cx, cy, yaw, vehicle, limits) -> float:
    """Largest excursion [m] of a footprint corner beyond a road limit (0 if none)."""
    c, s = np.cos(yaw), np.sin(yaw)
    hl, hw = 0.5 * vehicle.length, 0.5 * vehicle.width
    corners = ((hl, hw), (hl, -hw), (-hl, hw), (-hl, -hw))
    px = np.concatenate([cx + c * dx - s * dy for dx, dy in corners])
    py = np.concatenate([cy + s * dx + c * dy for dx, dy in corners])
    _, e = road.to_frenet(px, py)  # every corner of every row, in one global projection
    return max(float(np.max(e - limits.left)), float(np.max(limits.right - e)), 0.0)


def _kind(v) -> str | None:
    if v is None:
        return None
    return {"Avoid": "avoid", "Brake": "brake", "NoThreat": "no_threat"}[type(v).__name__]


def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


__all__ = ["MAP_END_TOL", "SUMMARY_FIELDS", "SUMMARY_SCHEMA_VERSION", "RunResult", "RunSummary",
           "judge"]
