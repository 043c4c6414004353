"""The sampling-based peer: commonroad-reactive-planner (Frenet lattice, Werling et al.).

How the wrapper drives ``commonroad_rp`` 2025.1 (``reset`` once per case, ``plan`` per call):

- Road. The reference path is ``ctx.road`` (the ego lane's centre line) resampled at 1 m and
  extended straight by ``EXTEND_M`` at both ends; its curvilinear frame is built with an
  explicit ``CLCSParams()`` (workaround 1: ``CoordinateSystem(ref)`` with ``clcs_params=None``
  hands ``None`` to the path pre-processor and fails). The road boundary collision object is
  built once per case, from a scenario holding only the case's lanelet network (**no
  obstacles**).
- Obstacles. The scenario's own obstacles (and their ground-truth future) are never used: at
  each call the tracked ``obstacles`` are turned into time-variant oriented boxes along their
  constant-velocity prediction (:func:`~swerve.bench.peers.base.obstacle_world_box`),
  grown by ``config.y_safe`` on every side (swerve's own margin), one box per planner step.
  The cost-optimal sample grazes that grown box, so after a re-plan with a tracking error the
  car may start inside it and every sample would collide at step 0: then that obstacle's
  margin shrinks to what the car has now (``d / sqrt 2 - 2 cm``; ``info["margin_m"]``).
- Vehicle. Swerve's footprint (length, width), wheelbase and steering limits; the planner's
  states refer to the rear axle and its collision box is centred ``wb_rear_axle`` ahead of it,
  so ``wb_rear_axle`` is the rear-axle-to-footprint-centre distance (``l_r + cog_to_centre``)
  and ``wb_front_axle`` the rest of the wheelbase. ``a_max = mu g``. The planner has no
  friction model: with ``friction_limit`` its steering limit is lowered at each call to the
  curvature ``accel_margin mu g / v^2`` -- swerve's own rho_max (lateral acceleration
  0.94 mu g at the current speed) -- but never below 1.05 x the current curvature (else every
  sample fails its first step).
- Horizon. One planner per horizon in ``horizons`` (default 30 and 20 steps at 0.1 s); each
  call uses the longest whose fastest sample (current speed + 2 m/s) keeps the car's front on
  the map (``ctx.road``'s end). The road boundary closes the map at its ends, so a horizon
  running off a short map makes every sample collide with the end cap (workaround 3: 20 steps
  there). 3 s, not the planner's default 6 s: it covers 75 m at 25 m/s (twice the stopping
  distance), and the latency grows with the horizon squared (time samples x steps).
  Samples shorter than the horizon are continued by the planner in a straight line
  (``enlarge``), which drifts off a curved lane by ``kappa s^2 / 2``.
- Collision checks. The stock ``pycrcc`` checker copies the road boundary (hundreds of
  rectangles) at each per-step ``time_slice`` query, > 90 % of a plan; ``sliced_checker``
  (default) hands the planner a checker with the same answers whose slices are precomputed:
  the shared road boundary plus that step's obstacle boxes. ``sliced_checker=False`` is the
  stock way (a clone of the road checker plus time-variant obstacles).
- Sampling. Lateral end offsets span the drivable width ``ctx.limits`` (minus half the ego
  width and ``edge_margin``), plus the lane centre and the current offset; end times from
  ``T_MIN_S`` to the horizon, plus the horizon itself (the planner's grid stops 0.1 s short of
  it, so every sample would be continued in a straight line); end speeds from
  ``v - MAX_DECEL_RATIO * horizon * a_max`` (the planner's default ratio 0.125 allows only
  ~3 m/s less in 3 s) to ``v + 2`` m/s, plus the current speed; the desired speed is the
  current speed. Levels 1..3 of the planner's four (5 / 9 / 17 lateral and speed values, end
  times every 0.5 / 0.3 / 0.2 s) are tried in turn until one holds a feasible sample; a case
  with none costs all three levels.
- Result. ``plan()`` returns ``(trajectory, lon, lat)`` (workaround 2); the rear-axle states are
  shifted to the footprint centre for the harness. No feasible sample -> ``feasible=False``.
- Cost: the planner's ``DefaultCostFunction`` unchanged (see ``COST_WEIGHTS``).
- Release. ``close()`` drops the planners and their drivability-checker objects. A collision
  checker (or shape group) that is freed only during interpreter shutdown leaves its shapes
  alive, and the checker's nanobind bindings then print them (and their types and methods) as
  leaked. The planners sit in reference cycles (commonroad_rp's configuration), so they go with
  a cyclic collection, not with their last reference, and a peer held by a cache or a global
  lives until shutdown: every peer still open at exit is closed by an ``atexit`` hook, followed
  by one collection, while the interpreter still runs.
"""

from __future__ import annotations

import atexit
import gc
import logging
import math
import weakref
from collections.abc import Sequence
from types import SimpleNamespace

import numpy as np

from swerve.bench.peers.base import (
    EgoPose,
    PeerPlan,
    PeerPlanner,
    PlanningContext,
    obstacle_world_box,
)
from swerve.errors import PlanningError
from swerve.geometry import rectangles
from swerve.planning.types import EgoState, Obstacle
from swerve.units import G

HORIZONS = (30, 20)  # planner steps tried, longest first (3 s / 2 s at 0.1 s)
V_FAST_MPS = 2.0  # the planner's fastest end-speed sample is the current speed + 2 m/s
T_MIN_S = 0.4  # shortest sampled manoeuvre duration [s] (the planner's default)
MAX_DECEL_RATIO = 0.5  # lowest sampled end speed: v - ratio * horizon * a_max
EXTEND_M = 50.0  # straight extension of the reference path at both ends [m]
REF_STEP_M = 1.0  # reference path resampling step [m]
EDGE_EPS_M = 0.05  # lateral samples stay this far inside the road edge [m]
V_FLOOR = 1.0  # speed floor [m/s] for the friction-limited curvature
SWERVE_M = 0.5  # a plan shifting the lateral offset by more is reported as a swerve [m]
BRAKE_MPS = 1.0  # a plan ending slower by more is reported as braking [m/s]
MARGIN_EPS_M = 0.02  # a shrunk margin stays this far below the car's distance [m]
KAPPA0_SLACK = 1.05  # the curvature limit never falls below 1.05 x the current curvature
COST_WEIGHTS = {  # DefaultCostFunction of commonroad_rp 2025.1 (documentation only)
    "acceleration": "sum (5 a)^2",
    "velocity": "sum (5 dv)^2 + 50 dv_end^2 + 100 dv_mid^2",
    "lateral offset": "sum (0.25 d)^2 + (20 d_end)^2",
    "orientation": "sum (0.25 theta)^2 + (5 theta_end)^2",
}


def _import_rp():
    """commonroad_rp and friends, or PlanningError naming the missing extra."""
    try:
        import commonroad_dc.pycrcc as pycrcc
        from commonroad.scenario.scenario import Scenario
        from commonroad_clcs.config import CLCSParams
        from commonroad_rp.reactive_planner import ReactivePlanner
        from commonroad_rp.sampling.implementation.sampling_space_fixed import (
            FixedIntervalSampling,
        )
        from commonroad_rp.state import ReactivePlannerState
        from commonroad_rp.utility.config import ReactivePlannerConfiguration
        from commonroad_rp.utility.utils_coordinate_system import CoordinateSystem
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise PlanningError(f"the reactive peer needs the 'peers' extra "
                            f"(commonroad-reactive-planner): {exc}") from exc
    return SimpleNamespace(
        pycrcc=pycrcc, Scenario=Scenario, CLCSParams=CLCSParams, ReactivePlanner=ReactivePlanner,
        FixedIntervalSampling=FixedIntervalSampling, ReactivePlannerState=ReactivePlannerState,
        ReactivePlannerConfiguration=ReactivePlannerConfiguration,
        CoordinateSystem=CoordinateSystem)


class ReactivePeer(PeerPlanner):
    """commonroad-reactive-planner behind the peer interface (see the module docstring)."""

    name = "reactive"

    def __init__(self, horizons: Sequence[int] = HORIZONS, friction_limit: bool = True,
                 max_decel_ratio: float = MAX_DECEL_RATIO, t_min: float = T_MIN_S,
                 sliced_checker: bool = True) -> None:
        hs = tuple(horizons)
        if not hs or any(isinstance(n, bool) or not isinstance(n, int) or not 5 <= n <= 200
                         for n in hs):
            raise PlanningError(f"reactive.horizons must be ints in [5, 200] (planner steps), "
                                f"got {horizons!r}")
        if not 0.0 < max_decel_ratio <= 1.0:
            raise PlanningError(f"reactive.max_decel_ratio must be in (0, 1], "
                                f"got {max_decel_ratio!r}")
        if not t_min > 0.0:
            raise PlanningError(f"reactive.t_min must be > 0 s, got {t_min!r}")
        self.horizons = tuple(sorted(set(hs), reverse=True))
        self.friction_limit = bool(friction_limit)
        self.max_decel_ratio = float(max_decel_ratio)
        self.t_min = float(t_min)
        self.sliced_checker = bool(sliced_checker)
        self._planners: dict[int, object] = {}
        self._cc_road = self._co = None
        self._margins: list[float] = []

    # ------------------------------------------------------------------ setup
    def _configuration(self, steps: int, road_sc, t_min: float):
        """The planner configuration for a horizon of ``steps`` steps (swerve's vehicle)."""
        conf = self._rp_mod.ReactivePlannerConfiguration()
        veh, cfg, dt = self.ctx.vehicle, self.ctx.config, float(self.ctx.dt)
        conf.planning.dt = dt
        conf.planning.time_steps_computation = steps
        conf.planning.planning_horizon = dt * steps
        conf.planning.continuous_collision_check = False
        conf.sampling.t_min = t_min
        conf.sampling.max_deceleration_ratio = self.max_decel_ratio
        conf.debug.multiproc = False  # 2 cores; worker start-up would dominate the latency
        conf.debug.logging_level = "ERROR"
        conf.debug.show_plots = conf.debug.save_plots = conf.debug.draw_traj_set = False
        v_conf = conf.vehicle
        v_conf.length, v_conf.width = veh.length, veh.width
        v_conf.wb_rear_axle = self._wb_rear
        v_conf.wb_front_axle = veh.wheelbase - self._wb_rear
        v_conf.a_max = cfg.mu * G
        v_conf.delta_min, v_conf.delta_max = -veh.max_steer, veh.max_steer
        v_conf.v_delta_min, v_conf.v_delta_max = -veh.max_steer_rate, veh.max_steer_rate
        v_conf._update_computed_params()
        conf.update(scenario=road_sc, planning_problem=None)
        return conf

    def reset(self, ctx: PlanningContext) -> None:
        """Build the planners (one per horizon), the curvilinear frame and the road boundary."""
        self._rp_mod = mod = _import_rp()
        if ctx.commonroad is None or ctx.commonroad.scenario is None:
            raise PlanningError("ctx.commonroad.scenario: the reactive peer needs the case's "
                                "CommonRoad lanelet network")
        dt = float(ctx.dt)
        if not 0.0 < dt <= 1.0:
            raise PlanningError(f"ctx.dt must be in (0, 1] s, got {dt!r}")
        t_min = max(self.t_min, 2.0 * dt)
        if t_min >= min(self.horizons) * dt:
            raise PlanningError(f"reactive.t_min ({t_min:g} s) must be below the shortest "
                                f"horizon ({min(self.horizons) * dt:g} s)")
        self.ctx = ctx
        veh, cfg = ctx.vehicle, ctx.config
        self._wb_rear = veh.l_r + veh.cog_to_centre  # rear axle -> footprint centre
        self._kappa_geom = math.tan(veh.max_steer) / veh.wheelbase
        lim = ctx.limits
        half_w = 0.5 * veh.width + cfg.edge_margin + EDGE_EPS_M
        d_lo, d_hi = lim.right + half_w, lim.left - half_w
        if d_hi < d_lo:
            raise PlanningError(f"ctx.limits: the road ({lim.right:g} .. {lim.left:g} m) is "
                                f"narrower than the ego car ({veh.width:g} m)")

        # the road only: a scenario holding the case's lanelet network and no obstacle
        road_sc = mod.Scenario(dt=dt)
        road_sc.add_objects(ctx.commonroad.scenario.lanelet_network)
        logging.getLogger("RP_LOGGER").setLevel(logging.ERROR)

        # reference path: the lane centre line, 1 m steps, extended straight at both ends
        road = ctx.road
        s0, s1 = float(road.s[0]) - EXTEND_M, float(road.s[-1]) + EXTEND_M
        n = int(math.ceil((s1 - s0) / REF_STEP_M)) + 1
        xs, ys = road.from_frenet(np.linspace(s0, s1, n), 0.0)
        self._co = mod.CoordinateSystem(np.column_stack([xs, ys]), preprocess_reference=True,
                                        clcs_params=mod.CLCSParams())
        sampling = _lane_sampling(mod.FixedIntervalSampling)
        self._planners = {}
        for steps in self.horizons:
            conf = self._configuration(steps, road_sc, t_min)
            rp = mod.ReactivePlanner(conf)  # builds the road boundary checker (no obstacles)
            rp.set_sampling_space(sampling(conf))
            rp.set_reference_path(coordinate_system=self._co)
            rp.set_d_sampling_parameters(d_lo, d_hi)
            self._planners[steps] = rp
        self._cc_road = self._planners[self.horizons[0]].collision_checker
        self._s_end = float(road.s[-1])
        _OPEN.add(self)

    def close(self) -> None:
        """Drop the planners, the road checker and the curvilinear frame (``reset`` rebuilds).

        The planners are in reference cycles: their checker objects go with the next cyclic
        collection (``gc.collect()`` for at once).
        """
        self._planners = {}
        self._cc_road = self._co = None
        self._margins = []
        _OPEN.discard(self)

    def _pick_horizon(self, ego: EgoState, v: float) -> int:
        """The longest horizon whose fastest sample keeps the car's front on the map."""
        s_front = self.ctx.s_front0 + ego.s
        v_fast = v + V_FAST_MPS
        for steps in self.horizons:
            if s_front + v_fast * steps * self.ctx.dt <= self._s_end:
                return steps
        return self.horizons[-1]

    # ------------------------------------------------------------------- plan
    def _margin(self, pose: EgoPose, o: Obstacle, x0: float, y0: float, yaw0: float) -> float:
        """``y_safe``, or less when the car is already inside the grown box (else no sample)."""
        m = self.ctx.config.y_safe
        veh = self.ctx.vehicle
        c = veh.cog_to_centre
        ego_box = rectangles(pose.x + c * math.cos(pose.psi), pose.y + c * math.sin(pose.psi),
                             pose.psi, veh.length, veh.width)[0]
        if not ego_box.intersects(rectangles(x0, y0, yaw0, o.length + 2 * m,
                                             o.width + 2 * m)[0]):
            return m
        # the box grown by m lies within m sqrt(2) of the box: shrink m below d / sqrt(2)
        d = ego_box.distance(rectangles(x0, y0, yaw0, o.length, o.width)[0])
        return max(0.0, d / math.sqrt(2.0) - MARGIN_EPS_M)

    def _collision_checker(self, ego: EgoState, pose: EgoPose, obstacles: Sequence[Obstacle],
                           steps: int):
        """Road boundary plus the tracked obstacles' constant-velocity boxes, per step."""
        pycrcc = self._rp_mod.pycrcc
        tau = np.arange(steps + 1) * self.ctx.dt
        boxes, margins = [], []
        for o in obstacles:
            x, y, yaw = obstacle_world_box(self.ctx, ego, o, tau)
            m = self._margin(pose, o, float(x[0]), float(y[0]), float(yaw[0]))
            margins.append(m)
            boxes.append((0.5 * o.length + m, 0.5 * o.width + m, x, y, yaw))
        self._margins = margins
        if not self.sliced_checker:  # the planner's own way: one checker, sliced per query
            cc = self._cc_road.clone()
            for hl, hw, x, y, yaw in boxes:
                tvo = pycrcc.TimeVariantCollisionObject(0)
                for k in range(tau.shape[0]):
                    tvo.append_obstacle(pycrcc.RectOBB(hl, hw, float(yaw[k]), float(x[k]),
                                                       float(y[k])))
                cc.add_collision_object(tvo)
            return cc
        steps_cc = []
        for k in range(tau.shape[0]):
            cc_k = pycrcc.CollisionChecker()
            for hl, hw, x, y, yaw in boxes:
                cc_k.add_collision_object(pycrcc.RectOBB(hl, hw, float(yaw[k]), float(x[k]),
                                                         float(y[k])))
            steps_cc.append(cc_k)
        return _SlicedChecker(self._cc_road, steps_cc)

    def plan(self, t: float, ego: EgoState, pose: EgoPose,
             obstacles: Sequence[Obstacle]) -> PeerPlan:
        """Sample, check and pick the cheapest feasible lattice trajectory from ``pose``."""
        if not self._planners:
            raise PlanningError("reactive.plan: call reset(ctx) first")
        veh = self.ctx.vehicle
        L = veh.wheelbase
        v = float(pose.v)
        c, s = math.cos(pose.psi), math.sin(pose.psi)
        kappa0 = pose.r / max(v, V_FLOOR)
        kappa_max = self._kappa_geom
        if self.friction_limit:
            cfg = self.ctx.config
            kappa_fr = cfg.accel_margin * cfg.mu * G / max(v, V_FLOOR) ** 2
            kappa_max = min(kappa_max, max(kappa_fr, KAPPA0_SLACK * abs(kappa0)))
        steps = self._pick_horizon(ego, v)
        rp = self._planners[steps]
        rp.vehicle_params.delta_max = math.atan(L * kappa_max)
        rp.vehicle_params.delta_min = -rp.vehicle_params.delta_max
        x0 = self._rp_mod.ReactivePlannerState(
            time_step=0,
            position=np.array([pose.x - veh.l_r * c, pose.y - veh.l_r * s]),  # rear axle
            orientation=float(pose.psi), velocity=v, acceleration=0.0,
            yaw_rate=float(pose.r), steering_angle=math.atan(L * kappa0))
        try:
            rp.reset(initial_state_cart=x0, collision_checker=self._collision_checker(
                ego, pose, obstacles, steps), coordinate_system=self._co)
        except ValueError as exc:
            return PeerPlan(False, message=f"reactive: ego pose outside the curvilinear "
                                           f"frame ({exc})")
        rp.set_desired_velocity(desired_velocity=v, current_speed=v)
        result, level, n_samples = None, None, 0
        for lev in range(1, rp.sampling_level):
            result = rp.plan(lev)  # -> (trajectory, lon, lat) or None
            n_samples += rp.total_count_samples
            if result is not None:
                level = lev
                break
        if result is None:
            return PeerPlan(False, message=f"reactive: no feasible sample of {n_samples} "
                                           f"(levels 1-{rp.sampling_level - 1})",
                            info={"samples": n_samples, "horizon_s": steps * self.ctx.dt})
        traj, lon, lat = result
        states = traj.state_list
        th = np.array([st.orientation for st in states])
        px = np.array([st.position[0] for st in states]) + self._wb_rear * np.cos(th)
        py = np.array([st.position[1] for st in states]) + self._wb_rear * np.sin(th)
        vv = np.array([st.velocity for st in states], dtype=float)
        tt = np.array([st.time_step for st in states], dtype=float) * self.ctx.dt
        d = np.array([q[0] for q in lat])
        d_shift = float(np.max(np.abs(d - d[0])))
        dv = float(vv[-1] - v)
        kind = "swerve" if d_shift > SWERVE_M else ("brake" if dv < -BRAKE_MPS else "keep")
        info = {"level": level, "samples": n_samples, "horizon_s": steps * self.ctx.dt,
                "manoeuvre": kind, "lateral_shift_m": d_shift, "end_speed_mps": float(vv[-1]),
                "kappa_max": kappa_max,
                "margin_m": min(self._margins, default=self.ctx.config.y_safe),
                "infeasible_kinematics": int(rp.infeasible_count_kinematics),
                "infeasible_collision": int(rp.infeasible_count_collision)}
        return PeerPlan(True, tt, px, py, vv, info=info)


_OPEN: weakref.WeakSet[ReactivePeer] = weakref.WeakSet()
"""Peers holding planners (``reset`` and not ``close``d): closed at interpreter exit."""


@atexit.register
def _close_open_peers() -> None:
    """Close every open peer and collect, while the interpreter still runs (module doc)."""
    peers = list(_OPEN)
    for peer in peers:
        peer.close()
    if peers:
        gc.collect()


def _lane_sampling(base):
    """The planner's fixed-interval sampling with a few samples always added."""

    class LaneSampling(base):
        """Fixed-interval sampling: lane centre, current speed and full horizon always in."""

        def _get_time_samples(self, level_sampling: int, **kwargs):
            # a full-horizon sample needs no straight-line continuation (``enlarge``)
            return set(super()._get_time_samples(level_sampling, **kwargs)) | {
                round(self.horizon, 6)}

        def _get_lat_samples(self, level_sampling: int, **kwargs):
            return set(super()._get_lat_samples(level_sampling, **kwargs)) | {0.0}

        def _get_lon_samples(self, level_sampling: int, longitudinal_mode: str, **kwargs):
            samples = set(super()._get_lon_samples(level_sampling, longitudinal_mode, **kwargs))
            x_0 = kwargs.get("x_0")
            if longitudinal_mode == "velocity_keeping" and x_0 is not None:
                samples.add(float(x_0[1]))  # keep the current speed
            return samples

    return LaneSampling


class _Slice:
    """One time step of :class:`_SlicedChecker`: the road boundary or that step's boxes."""

    __slots__ = ("road", "step")

    def __init__(self, road, step) -> None:
        self.road, self.step = road, step

    def collide(self, obj) -> bool:
        """True when ``obj`` hits the road boundary or an obstacle at this step."""
        return self.road.collide(obj) or self.step.collide(obj)


class _SlicedChecker:
    """A collision checker whose ``time_slice(k)`` is precomputed (same answers, no copies).

    ``pycrcc.CollisionChecker.time_slice`` copies every static object -- the road boundary's
    hundreds of rectangles -- at each of the planner's per-step queries (~0.4 ms each, over 90 %
    of a plan); here the road boundary is shared and each step holds only the obstacle boxes.
    """

    def __init__(self, road, steps) -> None:
        self._road = road
        self._slices = [_Slice(road, cc) for cc in steps]

    def time_slice(self, k: int) -> _Slice:
        """The checker at planner step ``k`` (the last step beyond the horizon)."""
        return self._slices[min(int(k), len(self._slices) - 1)]

    def collide(self, obj) -> bool:
        """True when ``obj`` hits the road boundary or any step's boxes."""
        return self._road.collide(obj) or any(s.step.collide(obj) for s in self._slices)

    def add_collision_object(self, obj) -> None:
        """Add a static object (the planner adds prohibited lanelets this way)."""
        self._road = self._road.clone()
        self._road.add_collision_object(obj)
        self._slices = [_Slice(self._road, s.step) for s in self._slices]
