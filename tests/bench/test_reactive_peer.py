"""The reactive peer (commonroad-reactive-planner) on ZAM_Over-1_1 and on a synthetic road."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from functools import cache
from importlib import resources

import numpy as np
import pytest

pytest.importorskip("commonroad_rp")
shapely = pytest.importorskip("shapely")

from commonroad.common.file_reader import CommonRoadFileReader  # noqa: E402
from commonroad.geometry.shape import Rectangle  # noqa: E402
from commonroad.scenario.lanelet import Lanelet, LaneletNetwork  # noqa: E402
from commonroad.scenario.obstacle import ObstacleType, StaticObstacle  # noqa: E402
from commonroad.scenario.scenario import Scenario  # noqa: E402
from commonroad.scenario.state import InitialState  # noqa: E402

from swerve.bench.peers.base import (  # noqa: E402
    CommonRoadCase,
    EgoPose,
    PeerPlan,
    PlanningContext,
)
from swerve.bench.peers.reactive import ReactivePeer  # noqa: E402
from swerve.errors import PlanningError  # noqa: E402
from swerve.geometry import rectangles  # noqa: E402
from swerve.planning.types import EgoState, Obstacle, PlannerConfig, RoadLimits  # noqa: E402
from swerve.road import ReferencePath  # noqa: E402
from swerve.vehicle.params import COMPACT_SEDAN as VEH  # noqa: E402

pytestmark = pytest.mark.commonroad

CONFIG = PlannerConfig(mu=0.9, T_min=1.0, T_r=0.2, y_safe=0.3)
LANE_W = 3.5  # synthetic road lane width [m]


class Case:
    """A hand-built planning case: context, ego, the obstacles as tracked, and the map."""

    def __init__(self, scenario, planning_problem, ego_lanelet_id, centre, psi0, v0,
                 obstacles_cr, source):
        net = scenario.lanelet_network
        lan = net.find_lanelet_by_id(ego_lanelet_id)
        road = ReferencePath.from_waypoints(lan.center_vertices[:, 0], lan.center_vertices[:, 1])
        # roadway edges: the farthest lanelet boundaries on either side of the ego lane centre
        offs = []
        for other in net.lanelets:
            for b in (other.left_vertices, other.right_vertices):
                offs.append(road.to_frenet(b[:, 0], b[:, 1])[1])
        offs = np.concatenate(offs)
        kappa = float(np.mean(road.kappa))
        self.limits = RoadLimits(left=float(np.max(offs)), right=float(np.min(offs)),
                                 curvature=kappa)
        pr = road.project(*centre)
        s_front0 = pr.s + 0.5 * VEH.length
        self.ctx = PlanningContext(road=road, s_front0=s_front0, limits=self.limits,
                                   config=CONFIG, vehicle=VEH,
                                   commonroad=CommonRoadCase(scenario, planning_problem, source))
        self.ego = EgoState.from_vehicle(VEH, v0, y=pr.e, psi=psi0 - pr.psi_path)
        c = VEH.cog_to_centre
        self.pose = EgoPose(centre[0] - c * math.cos(psi0), centre[1] - c * math.sin(psi0),
                            psi0, v0)
        self.centre = np.asarray(centre, dtype=float)
        self.obstacles = [self._tracked(o, s_front0) for o in obstacles_cr]
        self.obstacle_polys = [o.occupancy_at_time(0).shape.shapely_object for o in obstacles_cr]
        self.road_area = shapely.union_all([la.polygon.shapely_object for la in net.lanelets])
        self.ego_lane = lan.polygon.shapely_object
        self.v0 = v0

    def _tracked(self, o, s_front0) -> Obstacle:
        """A CommonRoad static obstacle as swerve's tracker reports it (gap from the bumper)."""
        st = o.initial_state
        pr = self.ctx.road.project(*st.position)
        L, W = o.obstacle_shape.length, o.obstacle_shape.width
        return Obstacle(s=pr.s - 0.5 * L - s_front0, y=pr.e, length=L, width=W,
                        heading=st.orientation - pr.psi_path, id=o.obstacle_id)


@cache
def zam_over() -> Case:
    """ZAM_Over-1_1: static 6 x 3.5 m obstacle ~25 m ahead of the bumper, v0 = 20 m/s."""
    path = resources.files("swerve.scenarios") / "commonroad_files" / "ZAM_Over-1_1.xml"
    scenario, pps = CommonRoadFileReader(str(path)).open()
    pp = next(iter(pps.planning_problem_dict.values()))
    st = pp.initial_state
    lid = scenario.lanelet_network.find_lanelet_by_position([st.position])[0][0]
    return Case(scenario, pp, lid, st.position, st.orientation, st.velocity,
                scenario.static_obstacles, "ZAM_Over-1_1")


def straight_scenario(gap: float, length: float = 300.0, obs_size=(4.5, 2.0), obs_y=0.0):
    """Two same-direction lanes, straight along x, 300 m; a static car ``gap`` m ahead."""
    xs = np.linspace(0.0, length, 31)

    def lane(lid, y_right, left_id=None, right_id=None):
        right = np.column_stack([xs, np.full_like(xs, y_right)])
        left = right + [0.0, LANE_W]
        return Lanelet(left, 0.5 * (left + right), right, lid,
                       adjacent_left=left_id,
                       adjacent_left_same_direction=True if left_id else None,
                       adjacent_right=right_id,
                       adjacent_right_same_direction=True if right_id else None)

    net = LaneletNetwork.create_from_lanelet_list([lane(1, -0.5 * LANE_W, left_id=2),
                                                   lane(2, 0.5 * LANE_W, right_id=1)])
    sc = Scenario(dt=0.1)
    sc.add_objects(net)
    ego_centre = (30.0, 0.0)
    if gap is not None:
        L, W = obs_size
        x_obs = ego_centre[0] + 0.5 * VEH.length + gap + 0.5 * L
        sc.add_objects(StaticObstacle(
            sc.generate_object_id(), ObstacleType.PARKED_VEHICLE, Rectangle(L, W),
            InitialState(time_step=0, position=np.array([x_obs, obs_y]), orientation=0.0,
                         velocity=0.0)))
    return sc, ego_centre


@cache
def straight(gap: float | None, v0: float) -> Case:
    """The synthetic straight road with its obstacle ``gap`` m ahead of the bumper."""
    sc, centre = straight_scenario(gap)
    return Case(sc, None, 1, centre, 0.0, v0, sc.static_obstacles, "synthetic-straight")


@cache
def peer_for(key: str, sliced: bool = True) -> ReactivePeer:
    """A reset planner per road (the road boundary is built once per case)."""
    case = zam_over() if key == "zam" else straight(60.0, 25.0)
    peer = ReactivePeer(sliced_checker=sliced)
    peer.reset(case.ctx)
    return peer


DENSE = 10  # footprints per plan step (linear interpolation)


def dense_times(plan) -> np.ndarray:
    """The plan's times, ``DENSE`` per step."""
    return np.linspace(plan.t[0], plan.t[-1], DENSE * (len(plan.t) - 1) + 1)


def footprints(plan):
    """The ego footprints along a plan at ``dense_times`` (heading from the path tangent)."""
    t = dense_times(plan)
    x, y = np.interp(t, plan.t, plan.x), np.interp(t, plan.t, plan.y)
    psi = np.arctan2(np.gradient(y), np.gradient(x))
    return rectangles(x, y, psi, VEH.length, VEH.width)


def clearance(plan, case: Case) -> float:
    """Least distance between the ego footprints and the (static) obstacles' footprints."""
    rects = footprints(plan)
    return min(float(np.min(shapely.distance(rects, poly))) for poly in case.obstacle_polys)


def on_road(plan, area) -> bool:
    """Every footprint of the plan inside ``area`` (1 mm tolerance)."""
    return bool(np.all(shapely.contains(area.buffer(1e-3), footprints(plan))))


def _plan(key: str, case: Case, obstacles=None):
    return peer_for(key).plan(0.0, case.ego, case.pose,
                              case.obstacles if obstacles is None else obstacles)


# ---------------------------------------------------------------------------- avoidance
@pytest.mark.parametrize("key", [pytest.param("zam", marks=pytest.mark.slow), "straight"])
def test_avoids_the_static_obstacle_on_the_road(key):
    case = zam_over() if key == "zam" else straight(60.0, 25.0)
    p = _plan(key, case)
    assert p.feasible, p.message
    gap = clearance(p, case)
    print(f"\n{key}: v0 {case.v0:g} m/s, manoeuvre {p.info['manoeuvre']}, "
          f"shift {p.info['lateral_shift_m']:.2f} m, end speed {p.info['end_speed_mps']:.2f} "
          f"m/s, clearance {gap:.3f} m (y_safe {CONFIG.y_safe} m), level {p.info['level']}, "
          f"{p.info['samples']} samples")
    assert gap > 0.0  # no contact (shapely.distance is 0 on contact, never negative)
    assert on_road(p, case.road_area)
    # the plan covers the obstacle: its last footprint is past the obstacle's front
    s_end = case.ctx.road.to_frenet(p.x[-1:], p.y[-1:])[0][0]
    o = case.obstacles[0]
    assert s_end - 0.5 * VEH.length > case.ctx.s_front0 + o.s + o.length


@pytest.mark.parametrize("key", ["zam", "straight"])
def test_plan_starts_at_the_footprint_centre(key):
    case = zam_over() if key == "zam" else straight(60.0, 25.0)
    p = _plan(key, case, obstacles=[])
    assert p.feasible, p.message
    assert p.t[0] == 0.0 and np.allclose(np.diff(p.t), case.ctx.dt)
    assert math.hypot(p.x[0] - case.centre[0], p.y[0] - case.centre[1]) < 0.01
    assert p.v[0] == pytest.approx(case.v0)


@pytest.mark.parametrize("key", ["zam", "straight"])
def test_no_obstacle_keeps_the_lane(key):
    # ZAM_Over's scenario still holds its obstacle: the peer must not see it
    case = zam_over() if key == "zam" else straight(60.0, 25.0)
    p = _plan(key, case, obstacles=[])
    assert p.feasible, p.message
    assert on_road(p, case.ego_lane)
    assert p.info["manoeuvre"] == "keep"
    assert np.all(np.abs(p.v - case.v0) < 0.5)


@pytest.mark.slow
def test_obstacle_too_close_is_refused():
    # 6 m ahead at 25 m/s: stopping needs v^2 / (2 mu g) = 35 m, a 2.9-m swerve takes > 1 s
    case = straight(6.0, 25.0)
    p = _plan("straight", case)
    print(f"\ntoo close: feasible={p.feasible} {p.message or p.info}")
    if p.feasible:  # a braking plan, and then one that still clears the obstacle
        assert p.v[-1] < case.v0 - 1.0 and clearance(p, case) > 0.0
    else:
        assert "no feasible sample" in p.message


def test_blocked_road_brakes_short_of_the_block():
    # a 2 x 6.9 m block across both lanes 45 m ahead at 20 m/s: no swerve exists, braking does
    sc, centre = straight_scenario(45.0, obs_size=(2.0, 2 * LANE_W - 0.1), obs_y=0.5 * LANE_W)
    case = Case(sc, None, 1, centre, 0.0, 20.0, sc.static_obstacles, "blocked")
    peer = ReactivePeer()
    peer.reset(case.ctx)
    p = peer.plan(0.0, case.ego, case.pose, case.obstacles)
    assert p.feasible, p.message
    print(f"\nblocked: {p.info['manoeuvre']}, end speed {p.info['end_speed_mps']:.1f} m/s, "
          f"clearance {clearance(p, case):.2f} m")
    assert p.info["manoeuvre"] == "brake" and p.v[-1] < case.v0 - 1.0
    assert np.all(np.diff(p.v) <= 1e-9)
    assert on_road(p, case.ego_lane) and p.info["margin_m"] == CONFIG.y_safe
    # straight down the lane and never backwards, the car is nearest the block at a planned
    # state, which the peer kept clear of the block grown by its margin (not merely off it)
    assert np.all(p.y == p.y[0]) and clearance(p, case) >= p.info["margin_m"]


def test_moving_obstacle_uses_the_constant_velocity_prediction():
    case = straight(None, 25.0)
    slow_car = Obstacle(s=35.0, y=0.0, length=4.5, width=2.0, v_x=10.0)
    p = _plan("straight", case, obstacles=[slow_car])
    assert p.feasible, p.message
    # the slow car, predicted at constant velocity, at the plan's times
    road, s0 = case.ctx.road, case.ctx.s_front0
    sc = s0 + slow_car.s + 0.5 * slow_car.length + slow_car.v_x * dense_times(p)
    xo, yo = road.from_frenet(sc, 0.0)
    boxes = rectangles(xo, yo, np.zeros_like(xo), slow_car.length, slow_car.width)
    gap = float(np.min(shapely.distance(footprints(p), boxes)))  # at the same instants
    print(f"\nslow car: {p.info['manoeuvre']}, clearance {gap:.3f} m")
    assert gap > 0.0  # no contact at any instant
    assert on_road(p, case.road_area)


def test_margin_shrinks_when_the_car_is_already_inside_it():
    # a parked car 8.5 cm beside the ego's left flank (y_safe 0.3 m): the grown box holds the
    # ego's current footprint, so a fixed margin would leave no sample at all
    case = straight(None, 25.0)
    flank = 0.5 * VEH.width + 0.085 + 1.0
    parked = Obstacle(s=-3.0, y=flank, length=4.5, width=2.0)
    p = _plan("straight", case, obstacles=[parked])
    assert p.feasible, p.message
    assert 0.0 <= p.info["margin_m"] < CONFIG.y_safe
    road, s0 = case.ctx.road, case.ctx.s_front0
    xo, yo = road.from_frenet(s0 + parked.s + 0.5 * parked.length, parked.y)
    box = rectangles(xo, yo, 0.0, parked.length, parked.width)[0]
    gap = float(np.min(shapely.distance(footprints(p), box)))
    print(f"\nflank: margin {p.info['margin_m']:.3f} m, {p.info['manoeuvre']}, "
          f"clearance {gap:.3f} m")
    assert gap > 0.0 and on_road(p, case.road_area)


@pytest.mark.slow
@pytest.mark.parametrize("key", ["zam", "straight"])
def test_replanning_from_its_own_plan_passes_the_obstacle(key):
    # perfect tracking: every 0.2 s the ego is where the last plan put it, and re-plans
    case = zam_over() if key == "zam" else straight(60.0, 25.0)
    peer, road, dt = peer_for(key), case.ctx.road, case.ctx.dt
    ego, pose, c, k = case.ego, case.pose, VEH.cog_to_centre, 2
    xs, ys, kinds = [], [], []
    while True:
        obstacles = [Obstacle(s=o.s - ego.s, y=o.y, length=o.length, width=o.width,
                              heading=o.heading) for o in case.obstacles]
        if obstacles[0].s < -(obstacles[0].length + VEH.length):
            break
        p = peer.plan(0.0, ego, pose, obstacles)
        assert p.feasible, p.message
        kinds.append(p.info["manoeuvre"])
        psi = np.unwrap(np.arctan2(np.gradient(p.y), np.gradient(p.x)))
        xs += list(p.x[:k])
        ys += list(p.y[:k])
        pr = road.project(p.x[k], p.y[k])
        ego = EgoState.from_vehicle(VEH, float(p.v[k]), y=pr.e, psi=float(psi[k] - pr.psi_path),
                                    s=pr.s + 0.5 * VEH.length - case.ctx.s_front0)
        pose = EgoPose(p.x[k] - c * math.cos(psi[k]), p.y[k] - c * math.sin(psi[k]),
                       float(psi[k]), float(p.v[k]), r=float((psi[k + 1] - psi[k - 1]) / (2 * dt)))
    t = np.arange(len(xs)) * dt
    run = PeerPlan(True, t, np.array(xs), np.array(ys), np.zeros_like(t))  # the executed path
    gap = clearance(run, case)
    print(f"\n{key}: {len(kinds)} plans ({', '.join(sorted(set(kinds)))}), executed clearance "
          f"{gap:.3f} m (y_safe {CONFIG.y_safe} m)")
    assert gap > 0.0 and on_road(run, case.road_area)


# ------------------------------------------------------------------- checker and latency
@pytest.mark.slow
def test_sliced_checker_gives_the_stock_checkers_plan():
    case = zam_over()
    a = peer_for("zam").plan(0.0, case.ego, case.pose, case.obstacles)
    b = peer_for("zam", sliced=False).plan(0.0, case.ego, case.pose, case.obstacles)
    assert a.feasible and b.feasible
    np.testing.assert_allclose(np.column_stack([a.x, a.y, a.v]),
                               np.column_stack([b.x, b.y, b.v]), atol=1e-9)
    assert a.info["infeasible_collision"] == b.info["infeasible_collision"]


@pytest.mark.slow
@pytest.mark.parametrize("key", ["zam", "straight"])
def test_the_same_case_gives_the_same_plan(key):
    # (its latency is `swerve bench planners`' business: a benchmark, not a test)
    case = zam_over() if key == "zam" else straight(60.0, 25.0)
    peer = peer_for(key)
    plans = [peer.plan(0.0, case.ego, case.pose, case.obstacles) for _ in range(3)]
    assert all(p.feasible for p in plans)
    for p in plans[1:]:  # the planner is deterministic: the same case, the same plan
        np.testing.assert_array_equal(p.x, plans[0].x)


# ------------------------------------------------------------------------------ errors
def test_reset_needs_a_lanelet_network():
    case = straight(60.0, 25.0)
    ctx = PlanningContext(road=case.ctx.road, s_front0=case.ctx.s_front0, limits=case.limits,
                          config=CONFIG, vehicle=VEH)
    with pytest.raises(PlanningError, match="ctx.commonroad"):
        ReactivePeer().reset(ctx)


def test_plan_before_reset_and_bad_options_name_the_field():
    case = straight(60.0, 25.0)
    with pytest.raises(PlanningError, match="reset"):
        ReactivePeer().plan(0.0, case.ego, case.pose, [])
    with pytest.raises(PlanningError, match="horizons"):
        ReactivePeer(horizons=(2,))
    with pytest.raises(PlanningError, match="max_decel_ratio"):
        ReactivePeer(max_decel_ratio=0.0)


# ----------------------------------------------------------------------------- release
def test_close_drops_the_planners():
    case = straight(60.0, 25.0)
    peer = ReactivePeer(horizons=(20,))
    peer.reset(case.ctx)
    assert peer.plan(0.0, case.ego, case.pose, case.obstacles).feasible
    peer.close()
    with pytest.raises(PlanningError, match="reset"):
        peer.plan(0.0, case.ego, case.pose, case.obstacles)
    peer.reset(case.ctx)  # and it can be used again
    assert peer.plan(0.0, case.ego, case.pose, case.obstacles).feasible
    peer.close()


def test_a_peer_still_open_at_exit_leaves_no_leak_report():
    # the drivability checker's nanobind bindings print "nanobind: leaked ..." for checker
    # objects freed only at shutdown; a peer held by a global (a cache) is closed before that
    code = (f"import sys; sys.path.insert(0, {os.path.dirname(__file__)!r}); "
            "import test_reactive_peer as T; case = T.straight(60.0, 25.0); "
            "peer = T.ReactivePeer(horizons=(20,)); peer.reset(case.ctx); "
            "assert peer.plan(0.0, case.ego, case.pose, case.obstacles).feasible")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert "nanobind: leaked" not in r.stderr, r.stderr
