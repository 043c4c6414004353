"""``swerve run``: a case through detection, planning, re-planning, tracking and braking.

A :class:`Case` is what a run needs: the settings (a :class:`Scenario`), the ego lane's centre
line as a world-frame :class:`swerve.road.Path`, the ego front bumper's station ``s_front0`` on
it, the road limits and the obstacle tracks (road coordinates from the ego front bumper at
t = 0). A TOML scenario becomes one with :func:`case_from_scenario`: a road of constant
curvature starting ``ROAD_BACK`` m behind the ego front bumper, the CoG on it, heading along
it, and outputs in the frame with its origin at the ego front bumper at t = 0 and x along the
initial heading (:meth:`RunResult.to_output`: the world frame itself on a straight road, a
rotation by the road's turn over the front overhang on a curved one). A CommonRoad file
becomes one with :func:`swerve.scenarios.commonroad_import.load_commonroad`: its own road, its
outputs in the scenario's Cartesian frame.
The controller tracks a reference path for its CoG: the lane at the initial offset until a plan
replaces it; each plan (closed form, eq. 15-16: a lateral shift relative to the road) becomes a
new reference, the plan mapped through the road's own Frenet frame from its state at the CoG's
station: its curvature is the road's at each station (a road's curvature may vary), corrected
for the offset (kappa / (1 - kappa y)), plus the shift's, and once the manoeuvre is over it is
the target lane itself, the road's parallel, so it cannot drift across the lanes.
The run's outcome is judged on what was *executed*: the ego footprint against every obstacle
footprint (:mod:`swerve.sim.clearance`), whatever was planned.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from swerve.control.design import design_cpc
from swerve.control.design.steering import curvature_lock_limit, curvature_rate_limit
from swerve.control.trackers import DEFAULT_TRACKER, MODELLED, tracker, tracker_design
from swerve.errors import ScenarioError
from swerve.obstacles import MotionChange, ObstacleTrack, road_box
from swerve.planning import (
    Avoid,
    Brake,
    PlannerConfig,
    RoadLimits,
)
from swerve.planning.margin import MARGIN_TOL
from swerve.planning.peers.base import CommonRoadCase
from swerve.planning.types import road_frame_violation
from swerve.road import Path
from swerve.scenarios.schema import Scenario
from swerve.sim import simulate
from swerve.sim.braking import braking_deceleration
from swerve.sim.ceiling import U_MAX, validated_ceiling
from swerve.sim.clearance import collisions, densify, footprint_clearance, rectangles
from swerve.sim.perturb import Perturbation
from swerve.sim.result import SimResult
from swerve.sim.supervisor import (  # noqa: F401  (re-exported: the run's public names)
    CURVATURE_WINDOW_M,
    DT_CONTROL,
    RELEASE_CHECK_S,
    RELEASE_DV_MPS,
    PlanEvent,
    PlanningLog,
    Supervisor,
    SupervisorFactory,
    planning_log,
    tracker_report,
)
from swerve.vehicle import ActuatorParams, make_plant

SUMMARY_SCHEMA_VERSION = 2
"""Version of ``summary.json``'s layout (2: ``collisions``, ``ended_by``, ``oracles.agree``)."""
ROAD_BACK = 30.0
"""A TOML scenario's road path starts this far [m] behind the ego front bumper at t = 0."""


@dataclass(frozen=True)
class Case:
    """What a run needs: settings, world-frame road, ego start, road limits, obstacle tracks.

    ``scenario`` holds the settings (name, duration, vehicle, actuator, friction, ego speed,
    planner, plant); for a CommonRoad case its ``obstacle`` list is empty (the obstacles are
    ``tracks``). ``lateral_offset`` is the lane offset the ego keeps (its CoG's at t = 0),
    ``heading_offset`` its heading relative to the road at the CoG at t = 0. ``frame`` is the output
    frame's origin pose in the world (None: the ego front bumper at t = 0).
    ``constant_curvature`` says the road has ``limits.curvature`` everywhere (TOML roads).
    """

    scenario: Scenario
    road: Path
    s_front0: float  # road station of the ego front bumper at t = 0 [m]
    limits: RoadLimits
    tracks: tuple[ObstacleTrack, ...]
    lateral_offset: float = 0.0
    heading_offset: float = 0.0
    frame: tuple[float, float, float] | None = None
    constant_curvature: bool = True
    commonroad: CommonRoadCase | None = None
    summary_extra: dict = field(default_factory=dict)  # extra summary entries (CommonRoad)
    map_end: float = math.inf  # road station where the mapped road ends [m]
    map_start: float = -math.inf  # road station where the mapped road starts [m]
    recording_end: float = math.inf  # time [s] the file's recorded traffic ends
    end_at_map: bool = False  # the run ends when the front bumper reaches map_end
    stop_when_passed: int | None = None  # a sweep point ends once past this track (+ SETTLE)

    def with_planner(self, **updates) -> Case:
        """This case with ``[planner]`` keys replaced (e.g. ``trigger="last-point"``)."""
        import dataclasses

        sc = self.scenario
        planner = sc.planner.model_copy(update=updates)
        return dataclasses.replace(self, scenario=sc.model_copy(update={"planner": planner}))

    def with_controller(self, name: str) -> Case:
        """This case tracked by ``name`` (``[controller] name``, e.g. ``"cpc"``)."""
        import dataclasses

        from swerve.control.trackers import check_tracker

        sc = self.scenario
        table = sc.controller.model_copy(update={"name": check_tracker(name)})
        return dataclasses.replace(self, scenario=sc.model_copy(update={"controller": table}))

    @property
    def name(self) -> str:
        """The case's name (the output folder's default name)."""
        return self.scenario.scenario.name

    @property
    def v0(self) -> float:
        """Initial ego speed [m/s]."""
        return self.scenario.v0

    @property
    def duration(self) -> float:
        """Simulated time [s]."""
        return self.scenario.scenario.duration_s


@dataclass
class RunResult:
    """Everything a run produced: summary numbers, the logs and the plans."""

    scenario: Scenario
    summary: dict
    sim: SimResult
    design: object
    road: Path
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


def road_path(curvature: float, length: float, knots=None) -> Path:
    """The ego lane's centre line, through the origin with heading 0 at s = ROAD_BACK: of
    constant ``curvature``, or of the piecewise-linear curvature ``knots`` = (stations,
    curvatures) whose first ROAD_BACK m have ``curvature``."""
    k = curvature
    if k == 0.0:
        x0, y0, p0 = -ROAD_BACK, 0.0, 0.0
    else:
        p0 = -k * ROAD_BACK
        x0, y0 = math.sin(p0) / k, (1.0 - math.cos(p0)) / k
    s_k, k_k = ([0.0, length], [k, k]) if knots is None else knots
    return Path.from_curvature(s_k, k_k, x0=x0, y0=y0, psi0=p0, ds=0.1)


def tracks_of(sc: Scenario) -> list[ObstacleTrack]:
    """Ground-truth obstacle tracks of the scenario (SI)."""
    out = []
    for i, o in enumerate(sc.obstacle):
        changes = tuple(
            MotionChange(c.at_s, None if c.speed_kmh is None else c.speed_kmh / 3.6,
                         c.lateral_speed_mps) for c in o.change)
        out.append(ObstacleTrack(id=i, length=o.length_m, width=o.width_m, s0=o.x_m, y0=o.y_m,
                                 v_x=o.speed_kmh / 3.6, v_y=o.lateral_speed_mps,
                                 detected_at=o.detected_at_s, changes=changes))
    return out


def case_from_scenario(sc: Scenario) -> Case:
    """The case of a TOML scenario: its road from ROAD_BACK m behind the bumper, of constant
    curvature or of ``[[road.segment]]``s joined by clothoids."""
    length = ROAD_BACK + sc.v0 * sc.scenario.duration_s + 250.0
    s_k, k_k = sc.road.curvature_knots()
    k0 = k_k[0]
    constant = all(k == k0 for k in k_k)
    if constant:
        road = road_path(k0, length)
    else:
        # the first segment's curvature behind the bumper, the last's beyond the segments
        s_k = [0.0] + [ROAD_BACK + s for s in s_k]
        k_k = [k0] + list(k_k)
        if s_k[-1] < length:
            s_k.append(length)
            k_k.append(k_k[-1])
        road = road_path(k0, length, knots=(s_k, k_k))
    lo, hi = min(k_k), max(k_k)
    why = road_frame_violation(lo, hi, sc.road.left_limit_m, sc.road.right_limit_m, sc.v0,
                               sc.road.friction)
    if why is not None:
        raise ScenarioError(f"road: {why}")
    limits = RoadLimits(left=sc.road.left_limit_m, right=sc.road.right_limit_m, curvature=k0,
                        curvature_min=lo, curvature_max=hi)
    return Case(scenario=sc, road=road, s_front0=ROAD_BACK, limits=limits,
                tracks=tuple(tracks_of(sc)), lateral_offset=sc.ego.lateral_offset_m,
                constant_curvature=constant)


def _initial_reference(case: Case, vehicle) -> Path:
    """The lane at the ego's lateral offset, from the CoG at t = 0 (the first CoG reference)."""
    road, y_off = case.road, case.lateral_offset
    s_cg0 = case.s_front0 - vehicle.cog_to_front
    xr, yr, pr = road.pose_at(s_cg0)
    if case.constant_curvature:
        k = case.limits.curvature
        return Path.from_curvature([0.0, road.length - s_cg0], [k / (1 - k * y_off)] * 2,
                                   x0=xr - y_off * math.sin(pr), y0=yr + y_off * math.cos(pr),
                                   psi0=pr, ds=0.1)
    s = np.arange(s_cg0, road.s[-1], 0.5)
    x, y = road.from_frenet(s, np.full_like(s, y_off))
    return Path.from_waypoints(x, y, ds=0.1)


def run_case(case: Case, plant: str | None = None, *, static_only: bool = False,
             supervisor_factory: SupervisorFactory | None = None,
             progress=None, oracles: bool = True, design=None,
             on_judged: Callable[[RunResult], object] | None = None,
             perturb: Perturbation | None = None) -> RunResult:
    """Design, simulate and judge one case; ``static_only`` swaps in the Fig. 20 plan.

    ``supervisor_factory`` replaces swerve's planning layer (None: :class:`Supervisor`).
    With ``oracles`` the summary's ``oracles`` entry also holds the CommonRoad drivability
    checker's verdicts (:func:`run_oracles`). ``design``: a CPC design made for this case's
    vehicle, actuator, speed and friction (a sweep reuses one across obstacle gaps); None
    designs it here. ``on_judged(run)`` is called once the run is judged, before the oracles
    (``swerve run`` writes its files there, so that nothing is lost if an oracle fails).
    ``perturb``: how the car, its sensors and the tracks differ from the design's
    (:class:`swerve.sim.perturb.Perturbation`, a campaign's mismatch axes); with it ``design``
    may be for another friction than the road's (the controller and the planner assume the
    design's).
    """
    sc = case.scenario
    vehicle = sc.vehicle.params()
    act = ActuatorParams(sc.actuator.natural_freq_hz, sc.actuator.damping, sc.actuator.delay_s)
    mu = sc.road.friction
    v0 = case.v0
    if design is None:
        design = design_cpc(vehicle, act, v=v0, mu=mu)
    elif (design.vehicle != vehicle or design.actuator != act
          or not math.isclose(design.v, v0, rel_tol=1e-9)
          or (design.mu != mu and perturb is None)):
        raise ValueError(f"design is for v = {design.v:g} m/s, mu = {design.mu:g} and its own "
                         f"vehicle and actuator, not this case's (v = {v0:g} m/s, mu = {mu:g})")
    mu = design.mu  # what the controller and the planner assume (the road's, unperturbed)
    name = sc.controller.name or DEFAULT_TRACKER
    # the tracker's own design (its bandwidth, T_min and closed-loop model), beside the CPC's
    tdesign = tracker_design(name, design)
    T_min = sc.planner.min_period_s or tdesign.T_min
    plant_name = plant or sc.plant.model
    # the error-aware planner's ceiling: where the tracker on this car (the run's plant) is
    # validated to track as the planner promises (swerve.sim.ceiling); the paper's planner
    # (error_aware = false) and a tracker without a closed-loop model keep 0.94 mu g
    ceiling = (validated_ceiling(tdesign, plant_name, T_min)
               if sc.planner.error_aware and name in MODELLED else None)
    config = PlannerConfig(mu=mu, T_min=T_min, T_r=tdesign.T_r,
                           y_safe=sc.planner.safety_margin_m,
                           accel_margin=ceiling.u if ceiling is not None else U_MAX,
                           policy=sc.planner.policy, rho_rate_max=curvature_rate_limit(tdesign),
                           rho_lock=curvature_lock_limit(tdesign), latency_s=planner_latency(sc),
                           lateral_horizon_s=sc.planner.lateral_horizon_s)
    duration = case.duration
    lane = _initial_reference(case, vehicle)
    ctrl = tracker(name, tdesign)
    if supervisor_factory is None:
        transform = None
        if static_only:
            from swerve.scenarios.static_plan import static_only_avoid

            transform = static_only_avoid
        sup = Supervisor(case, vehicle, tdesign, config, ctrl, transform)
    elif static_only:
        raise ValueError("static_only is swerve's own Fig. 20 plan: not with a "
                         "supervisor_factory")
    else:
        sup = supervisor_factory(case, vehicle, tdesign, config, ctrl)
    pert = perturb or Perturbation()
    pl = make_plant(plant_name, pert.car(vehicle, plant_name), pert.actuator or act,
                    mu=sc.road.friction)
    if isinstance(sup, Supervisor):
        sup.flicker = pert.tracker()
    if isinstance(sup, Supervisor):  # the planner's braking is what this car's brakes deliver
        # (the car as designed for: a perturbed car's own brakes are what the planner misjudges)
        sup.a_brake_car = braking_deceleration(
            pl if perturb is None else make_plant(plant_name, vehicle, act, mu=design.mu))

    def hook(t, out, m):
        if progress is not None:
            progress(t, duration)
        return sup(t, out, m)

    # heading_offset is relative to the road at the CoG: the lane's own start may differ by
    # its spline's end effect (0 for a TOML road)
    _, _, p_road = case.road.pose_at(case.s_front0 - vehicle.cog_to_front)
    heading0 = case.heading_offset + (p_road - float(lane.psi[0]))
    res = simulate(pl, ctrl, lane, duration=duration, v0=v0, heading_offset=heading0,
                   hook=hook, hook_path=True, stop_at_standstill=False,
                   until=_RunEnd(case, vehicle, sup), sensor=pert.sensor(),
                   settle=SETTLE_S if sc.ego.steady_cornering else 0.0)
    run = _judge(case, res, design, vehicle, sup, pl.name, tdesign)
    run.summary["accel_ceiling"] = config.accel_margin
    run.summary["accel_ceiling_validated"] = None if ceiling is None else ceiling.to_dict()
    if ceiling is not None and not ceiling.holds:
        run.summary["warnings"].append(
            f"the error-aware margin is not validated for this design on this car: "
            f"{ceiling.describe(design.mu)}; its promised clearances may not be kept")
    if on_judged is not None:  # e.g. write the run's files before any oracle can fail
        on_judged(run)
    run.summary["oracles"] = run_oracles(run, commonroad=oracles)
    return run


SETTLE_S = 6.0
"""How long [s] the closed loop settles on the lead-in arc before a run that starts on a curve
(``[ego] steady_cornering``): lane keeping on a 250 m radius at 90 km/h then starts within
2 cm of the lane (0.29 m of start-up transient without it)."""
MAP_END_TOL = 0.1
"""The footprint is beyond the mapped road once its front is this close [m] to the station where
the map ends: the lanelets' end edge need not be normal to the centre line, and a yawed
footprint's front corner leads its centre (at ZAM_Over's end the front-left corner of a car in
the left lane touches the end edge 2 cm before its centre does)."""
STANDSTILL_MPS = 0.05
"""Below this speed [m/s] under braking the ego car is at a standstill."""
PASS_SETTLE_S = 2.0
"""A sweep point (``Case.stop_when_passed``) ends this long [s] after the ego car got past."""


class _RunEnd:
    """What ends a run before its duration: the front bumper at the end of the mapped road,
    the end of the recording, a standstill with nothing closing on the ego car in its lane,
    or (a sweep point) the ego car past its obstacle; the reason, or None to go on."""

    def __init__(self, case: Case, vehicle, sup) -> None:
        self.case, self.vehicle, self.sup = case, vehicle, sup
        self.t_passed = None
        self._s = None
        self._passing = (None if case.stop_when_passed is None else
                         next(tr for tr in case.tracks if tr.id == case.stop_when_passed))

    def __call__(self, t: float, out, m) -> str | None:
        case, veh = self.case, self.vehicle
        if case.end_at_map or case.stop_when_passed is not None:
            self._s = case.road.project(out[0], out[1], self._s).s
            s_front = self._s + veh.cog_to_front  # road station of the front bumper
            if case.end_at_map and s_front >= case.map_end:
                return "map_end"
        if case.end_at_map and t >= case.recording_end - 1e-9:
            return "recording_end"
        if self._passing is not None:
            tr = self._passing
            s_c, _, yaw = tr.footprint(np.array([t]))
            front = float(s_c[0]) + 0.5 * float(road_box(tr.length, tr.width, yaw[0])[0])
            if self.t_passed is None and s_front - veh.length - case.s_front0 > front:
                self.t_passed = t
            if self.t_passed is not None and t >= self.t_passed + PASS_SETTLE_S:
                return "passed"
        if getattr(self.sup, "braking", False) and float(out[3]) <= STANDSTILL_MPS:
            if not self._closing(t, out):
                return "standstill"
        return None

    def _closing(self, t: float, out) -> bool:
        """Whether a road user on the map is in the ego car's lane band and closing on it."""
        veh, case = self.vehicle, self.case
        pr = case.road.project(out[0], out[1], self._s)
        s_ego, y_ego = pr.s - case.s_front0 + veh.cog_to_centre, pr.e
        for tr in case.tracks:
            if not bool(tr.exists(t)):
                continue
            s_c, y, vx, vy = tr.state(t)
            if abs(y - y_ego) > 0.5 * (tr.width + veh.width) + 0.5:
                continue  # another lane
            if (s_c - s_ego) * vx < 0.0 and abs(vx) > STANDSTILL_MPS:
                return True
        return False


def planner_latency(sc: Scenario) -> float:
    """``[planner] latency_ms`` [s], rounded up to the control step (None: one step)."""
    ms = sc.planner.latency_ms
    lat = DT_CONTROL if ms is None else ms / 1000.0
    return math.ceil(lat / DT_CONTROL - 1e-9) * DT_CONTROL


def run_oracles(run: RunResult, commonroad: bool = True) -> dict:
    """Both independent verdicts on what was executed: swerve's own footprint check and,
    with ``commonroad``, the CommonRoad drivability checker's (None where not available).

    ``agree`` is True only when both ran and agree on collision and on road compliance; when
    they do not, ``disagreement`` says who said what, when. A checker that fails (on some
    obstacle shape, say) gives ``commonroad_error`` naming it; the run keeps its outcome."""
    s = run.summary
    out = {"swerve_collision_free": s["outcome"] != "collision",
           "swerve_on_road": not s["road_departure_m"] > 0.0,
           "commonroad_collision_free": None, "commonroad_on_road": None, "agree": False}
    if not commonroad:
        out["commonroad_error"] = "not run"
        return out
    try:
        from swerve.scenarios.commonroad_export import commonroad_oracles
    except ImportError as e:  # the commonroad extra is optional for swerve run
        out["commonroad_error"] = f"commonroad extra not installed ({e})"
        return out
    try:  # beyond the mapped road there is no road to judge: that part is reported as such
        o = commonroad_oracles(run, road_until_s=s.get("beyond_map_from_s"),
                               road_from_s=s.get("on_map_from_s"))
    except Exception as e:  # noqa: BLE001 - the checker's failure is reported, not fatal
        out["commonroad_error"] = f"the drivability checker failed: {type(e).__name__}: {e}"
        return out
    s["goal_reached"] = o.get("goal_reached")
    out["commonroad_collision_free"] = bool(o["commonroad_collision_free"])
    out["commonroad_on_road"] = bool(o["commonroad_on_road"])
    out["commonroad"] = o["commonroad"]
    errors = o["commonroad"]["collision"].get("errors") or []
    if errors:
        out["commonroad_error"] = "; ".join(f"obstacle {e['obstacle_id']}: {e['error']}"
                                            for e in errors)
    out["agree"] = (out["commonroad_collision_free"] == out["swerve_collision_free"]
                    and out["commonroad_on_road"] == out["swerve_on_road"])
    if not out["agree"]:
        out["disagreement"] = _disagreement(s, o["commonroad"])
    return out


def _disagreement(s: dict, cr: dict) -> dict:
    """Who said what, when: swerve's judge against the drivability checker."""
    col, road = cr["collision"], cr["road"]
    first = (s.get("collisions") or [None])[0]
    return {
        "swerve": {"collision_free": s["outcome"] != "collision",
                   "obstacle_id": None if first is None else first["obstacle_id"],
                   "t_s": None if first is None else first["t_s"],
                   "road_departure_m": s["road_departure_m"]},
        "commonroad": {"collision_free": col["collision_free"],
                       "obstacle_id": col.get("swerve_obstacle_id", col["obstacle_id"]),
                       "commonroad_obstacle_id": col["obstacle_id"],
                       "t_s": col["first_contact_s"], "on_road": road["on_road"],
                       "first_departure_s": road["first_departure_s"]},
    }


def run_scenario(sc: Scenario, plant: str | None = None, *, static_only: bool = False,
                 progress=None) -> RunResult:
    """Design, simulate and judge one TOML scenario (:func:`run_case` of its case)."""
    return run_case(case_from_scenario(sc), plant, static_only=static_only, progress=progress)


def _judge(case: Case, res: SimResult, design, vehicle, sup, plant_name, tdesign=None):
    """Executed footprints against obstacles and road limits; the summary dict. The planning
    layer is read through its typed :class:`~swerve.sim.supervisor.PlanningLog`."""
    log = planning_log(sup)
    sc, road, limits, tracks = case.scenario, case.road, case.limits, list(case.tracks)
    s_f0 = case.s_front0
    t = res.t
    off = vehicle.cog_to_centre
    cx = res.x + off * np.cos(res.psi)
    cy = res.y + off * np.sin(res.psi)
    yaw = res.psi
    # every road user of the scenario, tracked or not, while it is on the map (the truth:
    # recorded motion where there is one); NaN in the log where it is not there
    obs_log = {}
    for tr in tracks:
        xw, yw, pw = _world_footprint(road, tr, t, s_f0)
        gone = ~tr.exists(t)
        obs_log[tr.id] = tuple(np.where(gone, np.nan, a) for a in (xw, yw, pw))
    # executed footprint check on a 4x finer time grid (2.5 ms at 100 Hz logging)
    tf, fx, fy, fyaw = densify(t, 4, cx, cy, np.unwrap(yaw))
    ego_poly = rectangles(fx, fy, fyaw, vehicle.length, vehicle.width)
    obs_geo = {}  # id -> (polygons, x, y, present) on the fine grid
    for tr in tracks:
        xw, yw, pw = _world_footprint(road, tr, tf, s_f0)
        obs_geo[tr.id] = (rectangles(xw, yw, pw, tr.length, tr.width), xw, yw, tr.exists(tf))
    clr = footprint_clearance(ego_poly, {k: g[0] for k, g in obs_geo.items()}, tf,
                              {k: g[3] for k, g in obs_geo.items()})
    hits = collisions(tf, (fx, fy, fyaw), ego_poly, obs_geo, vehicle.length, vehicle.width)
    departure = _road_departure(road, cx, cy, yaw, vehicle, limits)
    not_passed = _not_passed(road, tracks, s_f0, t, cx, cy, res.v, vehicle)
    collided = bool(hits)
    braked, steered = log.braked, log.steered
    if collided:
        outcome = "collision"
    elif not res.success:
        outcome = "plant_error"  # the plant left its modelled range before the end: no verdict
    elif braked:
        outcome = "braked"
    elif steered:
        outcome = "avoided"
    else:
        outcome = "no_threat"
    ended_by = ("plant_error" if not res.success else
                {"completed": "duration"}.get(res.message, res.message))
    # the part of the run on the mapped road: from when the ego rear is on it (a planning
    # problem may start the car at the very start of the map) until its front bumper reaches
    # the map's end; beyond the map there is no road to judge
    beyond, on_map = None, None
    if math.isfinite(case.map_end) or math.isfinite(case.map_start):
        s_c, _ = road.to_frenet(cx, cy)
        s_c = np.asarray(s_c)
        past = np.flatnonzero(s_c + 0.5 * vehicle.length >= case.map_end - MAP_END_TOL)
        beyond = float(t[past[0]]) if past.size else None
        if s_c[0] - 0.5 * vehicle.length < case.map_start:
            on = np.flatnonzero(s_c - 0.5 * vehicle.length >= case.map_start)
            on_map = float(t[on[0]]) if on.size else float(t[-1])
    controller = sc.controller.name or DEFAULT_TRACKER
    needs = _margins_needed(log)
    last = log.events[-1].verdict if log.events else None
    first = log.first.verdict if log.first else None
    metrics = res.metrics()
    lat = list(log.latencies_us)
    summary = {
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
        "warnings": _warnings(log, lat, needs) + _slip_warning(metrics.peak_beta_deg),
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
        "obstacles_not_passed": not_passed,
        "collisions": [c.to_dict() for c in hits],
        "ended_by": ended_by,
        "beyond_map_from_s": beyond,
        "on_map_from_s": on_map,
        "goal_reached": None,
    }
    summary.update(case.summary_extra)
    if case.frame is None:  # the ego front bumper at t = 0, x along its heading
        p0 = float(res.psi[0])
        frame = (float(res.x[0]) + vehicle.cog_to_front * math.cos(p0),
                 float(res.y[0]) + vehicle.cog_to_front * math.sin(p0), p0)
    else:
        frame = case.frame
    return RunResult(scenario=sc, summary=summary, sim=res, design=design,
                     tracker_design=tdesign or design, road=road,
                     ego_centre=(cx, cy, yaw), obstacle_log=obs_log, tracks=tracks,
                     events=list(log.events), latencies_us=lat, frame=frame, limits=limits,
                     commonroad=case.commonroad, s_front0=s_f0, planning=log)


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


SLIP_LOST_DEG = 10.0
"""Side slip [deg] beyond which a car is out of its stable range (ESC intervenes near 5 deg at
speed; beyond 10 deg a driver no longer catches it)."""


def _slip_warning(peak_beta_deg: float) -> list[str]:
    """A warning when the car's side slip left its stable range, whatever the outcome."""
    if not peak_beta_deg > SLIP_LOST_DEG:
        return []
    return [f"the car's side slip reached {peak_beta_deg:.0f} deg (beyond {SLIP_LOST_DEG:.0f} "
            f"deg): it slid or spun, so the manoeuvre was not flown as planned even where it "
            f"cleared every obstacle"]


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
    worst = 0.0
    for dx, dy in ((hl, hw), (hl, -hw), (-hl, hw), (-hl, -hw)):
        px = cx + c * dx - s * dy
        py = cy + s * dx + c * dy
        _, e = road.to_frenet(px, py)
        worst = max(worst, float(np.max(e - limits.left)), float(np.max(limits.right - e)))
    return max(worst, 0.0)


def _kind(v) -> str | None:
    if v is None:
        return None
    return {"Avoid": "avoid", "Brake": "brake", "NoThreat": "no_threat"}[type(v).__name__]


def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


__all__ = ["ROAD_BACK", "Case", "RunResult", "case_from_scenario", "road_path", "run_case",
           "run_oracles", "run_scenario", "tracks_of"]
