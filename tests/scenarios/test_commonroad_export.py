"""CommonRoad export of runs and the drivability-checker oracles beside swerve's own check."""

import dataclasses
import json
import math
import tomllib
import types
import warnings
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("commonroad_dc")

from commonroad.common.file_reader import CommonRoadFileReader  # noqa: E402
from commonroad.common.solution import (  # noqa: E402
    CommonRoadSolutionReader,
    VehicleModel,
    VehicleType,
)
from commonroad.geometry.shape import Rectangle  # noqa: E402
from commonroad.prediction.prediction import TrajectoryPrediction  # noqa: E402
from commonroad.scenario.obstacle import (  # noqa: E402
    DynamicObstacle,
    ObstacleType,
    StaticObstacle,
)
from commonroad.scenario.scenario import Scenario as CRScenario  # noqa: E402
from commonroad.scenario.state import CustomState, InitialState  # noqa: E402
from commonroad.scenario.trajectory import Trajectory  # noqa: E402

from swerve.bench.peers.base import CommonRoadCase  # noqa: E402
from swerve.errors import ParameterError  # noqa: E402
from swerve.experiments.run import run_scenario  # noqa: E402
from swerve.geometry import rectangle_corners  # noqa: E402
from swerve.planning import RoadLimits  # noqa: E402
from swerve.road import ReferencePath  # noqa: E402
from swerve.scenarios.builtin import builtin_file, load  # noqa: E402
from swerve.scenarios.commonroad_build import (  # noqa: E402
    EDGE_TOL,
    OBSTACLE_ID0,
    build_case,
    commonroad_case_for_run,
    lane_edges,
    lanelet_network_for_road,
    solution_trajectory,
    vehicle_type_for,
)
from swerve.scenarios.commonroad_export import (  # noqa: E402
    RESOLUTION,
    SCENARIO_FILE,
    SOLUTION_FILE,
    EgoMotion,
    check_collisions,
    check_road,
    commonroad_oracles,
    ego_motion,
    write_commonroad,
)
from swerve.scenarios.schema import Scenario  # noqa: E402

pytestmark = pytest.mark.commonroad

BUILTINS = ("paper-scenario-1", "paper-scenario-2", "paper-fig20", "s-bend")
SWERVE_STEP = 0.0025  # swerve's own footprint check runs on a 2.5 ms grid (4x the log rate)
ORACLE_BUDGET_S = 0.5  # per run, for a benchmark of dozens of runs
XML_PRECISION = 0.5e-6 * math.sqrt(2)  # the scenario XML is written with 6 decimals


def _variant(name: str, **changes) -> Scenario:
    """A built-in scenario with some keys changed (``section__key`` or ``obstacle__key``)."""
    data = tomllib.loads(builtin_file(name).read_text())
    for k, v in changes.items():
        section, key = k.split("__")
        (data["obstacle"][0] if section == "obstacle" else data[section])[key] = v
    return Scenario.from_dict(data)


def _cr_file(name: str):
    """A shipped CommonRoad file read with commonroad-io: (scenario, its planning problem)."""
    path = resources.files("swerve.scenarios") / "commonroad_files" / f"{name}.xml"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # 2018b files: "deprecated format"
        sc, pps = CommonRoadFileReader(str(path)).open()
    return sc, next(iter(pps.planning_problem_dict.values()))


@pytest.fixture(scope="module")
def builtin_runs(scenario1_run):
    return {name: scenario1_run if name == "paper-scenario-1" else run_scenario(load(name))
            for name in BUILTINS}


@pytest.fixture(scope="module")
def collision_run():
    # a 5 m wide obstacle across both lanes 25 m ahead at 90 km/h: no escape, no stop
    return run_scenario(_variant("paper-scenario-1", obstacle__width_m=5.0, obstacle__y_m=1.75))


# ----------------------------------------------------------------------------------- road
def test_lane_edges_split_the_road_around_the_ego_lane():
    for left, right in ((5.25, -1.75), (1.0, -1.75), (9.0, -5.3), (8.0, 2.0), (1.9, -1.8)):
        edges, ego = lane_edges(left, right)
        assert edges[0] == right and edges[-1] == left
        assert np.all(np.diff(edges) > 0.0)
        if right < 0.0 < left:
            assert edges[ego] <= 0.0 <= edges[ego + 1]
        widths = np.diff(edges)
        assert np.all(widths[np.arange(len(widths)) != ego] >= 0.5 * 3.5 - 1e-12)
    assert lane_edges(5.25, -1.75) == ([-1.75, 1.75, 5.25], 0)
    with pytest.raises(ParameterError, match="road.left"):
        lane_edges(-1.0, 1.0)


def test_lanelet_network_follows_a_curved_road():
    k = 0.02  # R = 50 m, both edges sampled to EDGE_TOL
    road = ReferencePath.from_curvature([0.0, 150.0], [k, k], x0=3.0, y0=-2.0, psi0=0.3)
    net = lanelet_network_for_road(road, 5.25, -1.75)
    ego, left_lane = net.find_lanelet_by_id(1), net.find_lanelet_by_id(2)
    assert ego.adj_left == 2 and left_lane.adj_right == 1 and ego.adj_right is None
    for lanelet, (er, el) in ((ego, (-1.75, 1.75)), (left_lane, (1.75, 5.25))):
        for verts, e in ((lanelet.left_vertices, el), (lanelet.right_vertices, er)):
            _, ev = road.to_frenet(verts[:, 0], verts[:, 1])
            assert np.max(np.abs(ev - e)) < 1e-6  # vertices on the edge curve
            mid = 0.5 * (verts[1:] + verts[:-1])
            _, em = road.to_frenet(mid[:, 0], mid[:, 1])
            assert np.max(np.abs(em - e)) <= EDGE_TOL  # chords within EDGE_TOL of it
            assert np.max(np.abs(em - e)) > 0.1 * EDGE_TOL  # and not needlessly dense
    # adjacent lanelets share their boundary exactly: no gap in the drivable area
    assert np.array_equal(ego.left_vertices, left_lane.right_vertices)


# ------------------------------------------------------------------------ built-in runs
@pytest.mark.parametrize("name", BUILTINS)
def test_builtin_runs_pass_both_oracles_and_agree_with_swerve(builtin_runs, name):
    run = builtin_runs[name]
    assert run.summary["outcome"] == "avoided"
    assert run.summary["min_clearance_m"] > 0.0 and run.summary["road_departure_m"] == 0.0
    o = commonroad_oracles(run)
    assert o["commonroad_collision_free"] is True
    assert o["commonroad_on_road"] is True
    d = o["commonroad"]
    assert d["collision"]["discrete_collision_free"] is True
    assert d["collision"]["first_contact_s"] is None and d["road"]["first_departure_s"] is None
    assert d["scenario_id"].startswith("ZAM_Swerve") and d["dt_s"] == 0.1
    json.dumps(o)  # summary.json material


def test_oracle_benchmark(builtin_runs, benchmark):
    """The drivability checker on one run's logs (a benchmark of dozens of runs wants it well
    under ORACLE_BUDGET_S per run: `pytest --benchmark-enable` reports it; not a test)."""
    run = builtin_runs["paper-scenario-1"]
    commonroad_oracles(run)  # warm up
    o = benchmark(commonroad_oracles, run)
    assert o["commonroad_collision_free"] is True and o["commonroad_on_road"] is True


def test_collision_case_agrees_with_swerve(collision_run):
    run = collision_run
    assert run.summary["outcome"] == "collision"
    o = commonroad_oracles(run)
    c = o["commonroad"]["collision"]
    assert o["commonroad_collision_free"] is False
    assert c["swerve_obstacle_id"] == 0 and c["obstacle_id"] == OBSTACLE_ID0
    assert c["contact_confirmed"] is True  # the boxes were seen overlapping
    # swerve samples the same linearly interpolated motion every 2.5 ms: its first contact
    # is the first sample at or after the continuous one
    t_sw = run.summary["first_contact_s"]
    v_rel = float(np.interp(t_sw, run.sim.t, run.sim.v))  # the obstacle stands
    assert t_sw - SWERVE_STEP - RESOLUTION / v_rel <= c["first_contact_s"] <= t_sw + 1e-9
    assert o["commonroad_on_road"] is (run.summary["road_departure_m"] == 0.0)


@pytest.mark.parametrize("margin", [0.05, -0.05])
def test_road_departure_agrees_with_swerve_on_both_sides_of_the_edge(builtin_runs, margin):
    # paper-scenario-1 shifts to the left limit: move that edge 5 cm beyond, then 5 cm inside,
    # the executed footprint's outermost corner (swerve's road_departure_m: the corner excursion)
    run = builtin_runs["paper-scenario-1"]
    veh = run.summary["vehicle"]
    corners = rectangle_corners(*run.ego_centre, veh["length_m"], veh["width_m"])
    _, e = run.road.to_frenet(corners[..., 0].ravel(), corners[..., 1].ravel())
    left = float(np.max(e)) + margin
    fake = dataclasses.replace(run, limits=RoadLimits(left=left, right=-1.75))
    o = commonroad_oracles(fake)
    departure = max(0.0, float(np.max(e)) - left)  # swerve's measure on the new edge
    assert o["commonroad_on_road"] is (departure == 0.0)
    assert o["commonroad_collision_free"] is True
    r = o["commonroad"]["road"]
    if departure > 0.0:
        assert r["boundary_contact_s"] is not None and r["contact_confirmed"] is True
        # the footprint touches the edge before it stops being enclosed, within one log step
        assert 0.0 <= r["not_enclosed_s"] - r["boundary_contact_s"] <= 0.01 + 1e-9


def test_a_footprint_sliding_off_the_road_leaves_it_when_its_corner_crosses_the_edge(
        builtin_runs):
    run = builtin_runs["paper-scenario-1"]
    t = np.asarray(run.sim.t)
    cx, _, _ = run.ego_centre
    v_lat, W = 1.0, run.summary["vehicle"]["width_m"]
    left = run.scenario.road.left_limit_m
    cy = v_lat * t  # straight, heading along the road, drifting left at 1 m/s
    fake = dataclasses.replace(run, ego_centre=(cx, cy, np.zeros_like(t)))
    r = commonroad_oracles(fake)["commonroad"]["road"]
    t_cross = (left - 0.5 * W) / v_lat
    assert abs(r["boundary_contact_s"] - t_cross) <= RESOLUTION / v_lat
    assert r["not_enclosed_s"] == pytest.approx(t[np.searchsorted(t, t_cross)], abs=1e-9)
    assert r["contact_confirmed"] is True


@pytest.mark.parametrize(("curvature", "left"), [(-0.005, 5.25), (-0.005, 4.0)])
def test_curved_roads_oracles_agree_with_swerve(curvature, left):
    run = run_scenario(_variant("paper-scenario-1", road__curvature_1pm=curvature,
                                road__left_limit_m=left))
    o = commonroad_oracles(run)
    assert o["commonroad_collision_free"] is (run.summary["outcome"] != "collision")
    assert o["commonroad_on_road"] is (run.summary["road_departure_m"] == 0.0)
    assert o["commonroad"]["check_time_s"] > 0.0  # reported; its budget is the benchmark's


def test_a_road_only_case_is_judged_on_the_run_logs(collision_run):
    run = collision_run
    road_only = CommonRoadCase(build_case(run).scenario, None, "road only")
    for o in list(road_only.scenario.obstacles):
        road_only.scenario.remove_obstacle(o)
    fake = types.SimpleNamespace(**{**vars(run), "commonroad": road_only})
    case = commonroad_case_for_run(fake)
    assert case.source.startswith("built from swerve run") and len(case.scenario.obstacles) == 1
    assert commonroad_oracles(fake)["commonroad_collision_free"] is False


# ------------------------------------------------------------------------------ export
def test_solution_file_round_trips_with_the_executed_states(builtin_runs, tmp_path):
    run = builtin_runs["paper-scenario-2"]
    files = write_commonroad(run, tmp_path)
    assert [f.name for f in files] == [SOLUTION_FILE, SCENARIO_FILE]
    sol = CommonRoadSolutionReader.open(str(tmp_path / SOLUTION_FILE))
    (pps,) = sol.planning_problem_solutions
    assert pps.vehicle_model == VehicleModel.ST
    assert pps.vehicle_type == vehicle_type_for(run) == VehicleType.BMW_320i
    case = commonroad_case_for_run(run)
    assert pps.planning_problem_id == case.planning_problem.planning_problem_id
    assert str(sol.scenario_id) == str(case.scenario.scenario_id)
    want = solution_trajectory(run, case).state_list
    got = pps.trajectory.state_list
    assert len(got) == len(want) == int(round(run.sim.t[-1] / 0.1)) + 1
    for a, b in zip(got, want, strict=True):
        assert a.time_step == b.time_step
        for f in ("position", "steering_angle", "velocity", "orientation", "yaw_rate",
                  "slip_angle"):
            assert np.allclose(getattr(a, f), getattr(b, f), rtol=1e-12, atol=1e-12), f
    # the ST reference point is the CoG: cog_to_centre ahead of it lies the footprint centre
    veh = run.scenario.vehicle.params()
    k = np.array([s.time_step for s in got])
    idx = np.searchsorted(run.sim.t, 0.1 * k - 1e-9)
    pos = np.array([s.position for s in got])
    psi = np.array([s.orientation for s in got])
    cx, cy, _ = run.ego_centre
    assert np.allclose(pos[:, 0] + veh.cog_to_centre * np.cos(psi), cx[idx], atol=1e-9)
    assert np.allclose(pos[:, 1] + veh.cog_to_centre * np.sin(psi), cy[idx], atol=1e-9)
    speed = np.array([s.velocity for s in got])
    assert np.allclose(speed * np.cos([s.slip_angle for s in got]), run.sim.v[idx], rtol=1e-12)


def test_built_scenario_xml_round_trips_with_the_run_limits(builtin_runs, tmp_path):
    run = builtin_runs["paper-scenario-2"]
    write_commonroad(run, tmp_path)
    sc, pps = CommonRoadFileReader(str(tmp_path / SCENARIO_FILE)).open()
    lim = run.scenario.road
    lanelets = sc.lanelet_network.lanelets
    leftmost = [la for la in lanelets if la.adj_left is None]
    rightmost = [la for la in lanelets if la.adj_right is None]
    assert len(leftmost) == len(rightmost) == 1
    for verts, e in ((leftmost[0].left_vertices, lim.left_limit_m),
                     (rightmost[0].right_vertices, lim.right_limit_m)):
        _, ev = run.road.to_frenet(verts[:, 0], verts[:, 1])
        assert np.max(np.abs(ev - e)) <= XML_PRECISION + 1e-9
        s, _ = run.road.to_frenet(verts[[0, -1], 0], verts[[0, -1], 1])
        assert s[0] == pytest.approx(run.road.s[0], abs=1e-6)
        assert s[1] == pytest.approx(run.road.s[-1], abs=1e-6)
    # the obstacle: its logged footprint centre at every 0.1 s step
    (obs,) = sc.dynamic_obstacles
    assert obs.obstacle_id == OBSTACLE_ID0
    x, y, yaw = run.obstacle_log[0]
    states = [obs.initial_state, *obs.prediction.trajectory.state_list]
    idx = np.searchsorted(run.sim.t, 0.1 * np.array([s.time_step for s in states]) - 1e-9)
    assert len(states) == len(run.sim.t[::10])
    assert np.allclose([s.position for s in states], np.column_stack([x[idx], y[idx]]),
                       atol=XML_PRECISION)
    assert np.allclose([s.orientation for s in states], yaw[idx], atol=1e-6)
    assert obs.obstacle_shape.length == run.tracks[0].length
    (pp,) = pps.planning_problem_dict.values()
    assert np.allclose(pp.initial_state.position, [run.sim.x[0], run.sim.y[0]],
                       atol=XML_PRECISION)
    # the re-read scenario gives the same verdicts
    ego = ego_motion(run)
    assert check_collisions(sc, ego)["collision_free"] is True
    assert check_road(sc, ego)["on_road"] is True


def test_exported_pair_loads_in_the_commonroad_solution_checker(builtin_runs, collision_run,
                                                                tmp_path):
    from commonroad_dc.feasibility import solution_checker as checker

    def load_pair(run, out):
        write_commonroad(run, out)
        sc, pps = CommonRoadFileReader(str(out / SCENARIO_FILE)).open()
        return sc, pps, CommonRoadSolutionReader.open(str(out / SOLUTION_FILE))

    sc, pps, sol = load_pair(builtin_runs["paper-scenario-1"], tmp_path / "avoided")
    assert checker.starts_at_correct_state(sol, pps) is True
    assert checker.solved_all_problems(pps, sol) is True
    assert checker.goal_reached(sc, pps, sol) is True
    # CommonRoad's own check centres its vehicle-type box on the CoG: a different footprint
    # from the oracle's, but a run that drives into the obstacle collides for both
    sc, pps, sol = load_pair(collision_run, tmp_path / "collision")
    with pytest.raises(checker.CollisionException):
        checker.obstacle_collision(sc, pps, sol)


def test_static_obstacle_is_static(builtin_runs):
    sc = build_case(builtin_runs["paper-scenario-1"]).scenario
    assert len(sc.static_obstacles) == 1 and not sc.dynamic_obstacles
    (o,) = sc.static_obstacles
    x, y, _ = builtin_runs["paper-scenario-1"].obstacle_log[0]
    assert np.allclose(o.initial_state.position, [x[0], y[0]])


# ------------------------------------------------------------- CommonRoad scenario files
def _lane_path(sc, lanelet_id: int) -> ReferencePath:
    lan = sc.lanelet_network.find_lanelet_by_id(lanelet_id)
    return ReferencePath.from_waypoints(lan.center_vertices[:, 0], lan.center_vertices[:, 1])


def test_zam_over_straight_through_the_obstacle_collides():
    sc, pp = _cr_file("ZAM_Over-1_1")
    p0, h0 = pp.initial_state.position, pp.initial_state.orientation
    t = np.arange(0.0, 3.0 + 1e-9, 0.01)
    v = pp.initial_state.velocity
    ego = EgoMotion(t, p0[0] + v * t * math.cos(h0), p0[1] + v * t * math.sin(h0),
                    np.full_like(t, h0), 4.508, 1.61)
    c = check_collisions(sc, ego)
    (obs,) = sc.static_obstacles
    assert c["collision_free"] is False and c["obstacle_id"] == obs.obstacle_id
    # first contact: the ego front reaches the obstacle's rear (both centred on the lane)
    lane = _lane_path(sc, 1000)
    s_obs, _ = lane.to_frenet(*obs.initial_state.position)
    s_ego, _ = lane.to_frenet(p0[0], p0[1])
    gap = float(s_obs - s_ego) - 0.5 * obs.obstacle_shape.length - 0.5 * 4.508
    assert c["first_contact_s"] == pytest.approx(gap / v, abs=0.05)  # path vs straight line
    assert check_road(sc, ego)["on_road"] is False  # the straight line leaves the bend


def test_zam_over_braking_in_lane_is_clear_and_on_road():
    sc, pp = _cr_file("ZAM_Over-1_1")
    lane = _lane_path(sc, 1000)
    s0, _ = lane.to_frenet(*pp.initial_state.position)
    t = np.arange(0.0, 4.0 + 1e-9, 0.01)
    v, a = pp.initial_state.velocity, 10.0  # 20 m/s to a stop in 20 m, 5 m behind the obstacle
    tb = v / a
    s = s0 + np.where(t < tb, v * t - 0.5 * a * t**2, 0.5 * v * tb)
    x, y, psi = lane.pose(s)
    ego = EgoMotion(t, x, y, psi, 4.508, 1.61)
    c = check_collisions(sc, ego)
    assert c["collision_free"] is True and c["discrete_collision_free"] is True
    assert check_road(sc, ego)["on_road"] is True
    # the same stop 6 m later runs into it
    s_late = s + np.where(t < tb, 0.0, 6.0) * np.clip((t - tb) / 0.5, 0.0, 1.0)
    x, y, psi = lane.pose(s_late)
    assert check_collisions(sc, EgoMotion(t, x, y, psi, 4.508, 1.61))["collision_free"] is False


def test_a_collision_between_the_scenario_steps_is_found():
    # a 0.5 m object crossing at 30 m/s jumps 3 m per 0.1 s step: over a standing 1.61 m car
    sc = CRScenario(dt=0.1)
    shape = Rectangle(0.5, 0.5)
    ys = -1.5 + 30.0 * 0.1 * np.arange(3)  # -1.5, 1.5, 4.5: never on the car at a step
    states = [CustomState(position=np.array([0.0, y]), orientation=math.pi / 2, velocity=30.0,
                          time_step=k) for k, y in enumerate(ys)]
    init = InitialState(position=states[0].position, orientation=math.pi / 2, velocity=30.0,
                        acceleration=0.0, yaw_rate=0.0, slip_angle=0.0, time_step=0)
    sc.add_objects(DynamicObstacle(7, ObstacleType.BICYCLE, shape, init,
                                   TrajectoryPrediction(Trajectory(1, states[1:]), shape)))
    t = np.arange(0.0, 0.2 + 1e-9, 0.01)
    ego = EgoMotion(t, np.zeros_like(t), np.zeros_like(t), np.zeros_like(t), 4.508, 1.61)
    c = check_collisions(sc, ego)
    assert c["discrete_collision_free"] is True  # the plain 0.1 s check misses it
    assert c["collision_free"] is False and c["obstacle_id"] == 7
    t_hit = (-0.5 * 1.61 - 0.25 - ys[0]) / 30.0  # its top edge reaches the car's right side
    assert c["first_contact_s"] == pytest.approx(t_hit, abs=RESOLUTION / 30.0)


@pytest.mark.parametrize("gap", [2.0 * RESOLUTION, -0.5 * RESOLUTION])
def test_a_rotating_corner_is_resolved_to_the_contact_resolution(gap):
    # the ego turns in place at 1 rad/s; its front-left corner sweeps past a wall ``gap`` away
    L, W = 4.5, 1.8
    r, phi = 0.5 * math.hypot(L, W), math.atan2(W, L)
    t = np.arange(0.0, 1.0 + 1e-9, 0.01)
    yaw = -phi - 0.5 + t  # the corner points along +x at t = 0.5 s
    sc = CRScenario(dt=0.1)
    sc.add_objects(StaticObstacle(9, ObstacleType.UNKNOWN, Rectangle(1.0, 1.0),
                                  InitialState(position=np.array([r + gap + 0.5, 0.0]),
                                               orientation=0.0, time_step=0)))
    c = check_collisions(sc, EgoMotion(t, 0.0 * t, 0.0 * t, yaw, L, W))
    assert c["collision_free"] is (gap > 0.0)
    assert c["candidate_intervals"] > 0  # the OBB sums of the turning car reach the wall
    if gap < 0.0:
        assert c["contact_confirmed"] is True
        # first contact: the corner comes within RESOLUTION of the wall (r (1 - cos dpsi))
        assert abs(c["first_contact_s"] - 0.5) <= math.sqrt(2.0 * (RESOLUTION - gap) / r)


@pytest.mark.parametrize(("length", "width"), [(2.785, 2.938), (0.5, 1.8), (4.5, 1.8)])
@pytest.mark.parametrize("gap", [0.3, 2.0 * RESOLUTION, -0.5 * RESOLUTION])
def test_a_box_as_wide_as_long_beside_the_car_is_judged_by_its_gap(length, width, gap):
    """An obstacle at 0.4 rad moving beside the ego car, whose long side runs parallel to it at
    ``gap``: contact exactly when the gap closes, whatever the box's proportions (the
    drivability checker's own OBB merge is axis-aligned for a box at least as wide as long,
    which declared a contact 1.1 m away)."""
    o, v, L, W = 0.4, 7.2, 4.5, 1.8
    ux, uy = math.cos(o), math.sin(o)
    off = 0.5 * W + 0.5 * width + gap  # lateral distance of the centres
    sc = CRScenario(dt=0.1)
    shape = Rectangle(length, width)
    pos = [np.array([-off * -uy + v * k * 0.1 * ux, -off * ux + v * k * 0.1 * uy])
           for k in range(12)]
    states = [CustomState(position=p, orientation=o, velocity=v, time_step=k)
              for k, p in enumerate(pos)]
    init = InitialState(position=pos[0], orientation=o, velocity=v, acceleration=0.0,
                        yaw_rate=0.0, slip_angle=0.0, time_step=0)
    sc.add_objects(DynamicObstacle(5, ObstacleType.CAR, shape, init,
                                   TrajectoryPrediction(Trajectory(1, states[1:]), shape)))
    t = np.arange(0.0, 1.0 + 1e-9, 0.01)
    ego = EgoMotion(t, 15.0 * t * ux - 4.0 * ux, 15.0 * t * uy - 4.0 * uy, np.full_like(t, o),
                    L, W)
    c = check_collisions(sc, ego)
    assert c["collision_free"] is (gap > 0.0)


def test_the_swept_box_encloses_both_boxes():
    import commonroad_dc.pycrcc as pycrcc

    from swerve.scenarios.commonroad_export import _obb_sum

    rng = np.random.default_rng(3)
    for _ in range(200):
        a, b = (pycrcc.RectOBB(*rng.uniform(0.2, 3.0, 2), rng.uniform(-4.0, 4.0),
                               *rng.uniform(-5.0, 5.0, 2)) for _ in range(2))
        m = _obb_sum(a, b)
        mu = (math.cos(m.orientation()), math.sin(m.orientation()))
        for box in (a, b):
            bu = (math.cos(box.orientation()), math.sin(box.orientation()))
            for su in (-1.0, 1.0):
                for sv in (-1.0, 1.0):
                    px = box.center()[0] + su * box.r_x() * bu[0] - sv * box.r_y() * bu[1]
                    py = box.center()[1] + su * box.r_x() * bu[1] + sv * box.r_y() * bu[0]
                    dx, dy = px - m.center()[0], py - m.center()[1]
                    assert abs(dx * mu[0] + dy * mu[1]) <= m.r_x() + 1e-9
                    assert abs(-dx * mu[1] + dy * mu[0]) <= m.r_y() + 1e-9
    a = pycrcc.RectOBB(1.39, 1.47, 0.4, 3.0, 2.0)
    m = _obb_sum(a, a)  # a box with itself is itself
    assert (m.r_x(), m.r_y(), m.orientation()) == pytest.approx((1.39, 1.47, 0.4))
    assert tuple(m.center()) == pytest.approx((3.0, 2.0))


def test_a_departure_well_inside_the_lanelets_is_said_to_be_the_checker_s_boundary():
    """ZAM-Ramp's merging lanelet (4) starts inside the ego lane at x = 160 m: the checker's
    road boundary closes a piece across the ego lane there. A car driving straight down its
    lane meets it 4.3 m inside the lanelets' union, which the road verdict carries and the
    report says; a car leaving over the true edge is 0 m inside."""
    from swerve.report.key_numbers import INSIDE_LANELETS_M, _cr_off_road

    path = Path(__file__).resolve().parent.parent / "data" / "commonroad" / "ZAM-Ramp-1_1-T-1.xml"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc, _ = CommonRoadFileReader(str(path)).open()
    t = np.arange(0.0, 0.5 + 1e-9, 0.01)
    down = EgoMotion(t, 150.0 + 30.0 * t, np.full_like(t, 1.75), 0.0 * t, 4.671, 1.83)
    road = check_road(sc, down)
    assert road["on_road"] is False and road["inside_lanelets_m"] > 4.0
    text = _cr_off_road({"commonroad": {"road": road}})
    assert "inside the union of the lanelets" in text
    off = EgoMotion(t, 100.0 + 30.0 * t, 1.0 - 12.0 * t, np.full_like(t, -0.38), 4.671, 1.83)
    edge = check_road(sc, off)  # over the right edge of the ramp lane (y = -3.5 m)
    assert edge["on_road"] is False and edge["inside_lanelets_m"] <= INSIDE_LANELETS_M
    assert "inside the union" not in _cr_off_road({"commonroad": {"road": edge}})


def test_uncertain_states_are_swept_conservatively():
    sc, pp = _cr_file("DEU_A9-3_1_T-1")
    obs = sc.dynamic_obstacles[0]
    k = obs.prediction.final_time_step // 2
    c = obs.occupancy_at_time(k).shape.shapely_object.centroid  # its states are intervals
    t = np.arange(0.0, 2.0 * k * sc.dt + 1e-9, 0.01)
    ego = EgoMotion(t, np.full_like(t, c.x), np.full_like(t, c.y),
                    np.full_like(t, pp.initial_state.orientation), 4.508, 1.61)
    c = check_collisions(sc, ego, k0=0)
    assert "hull" in c["method"]
    assert c["collision_free"] is False and c["discrete_collision_free"] is False
    assert c["first_contact_s"] <= k * sc.dt


def test_a_commonroad_run_is_judged_against_its_own_scenario(builtin_runs):
    run = builtin_runs["paper-scenario-1"]
    own = build_case(run)
    cr_run = types.SimpleNamespace(**{**vars(run), "commonroad": CommonRoadCase(
        own.scenario, own.planning_problem, "file.xml")})
    assert commonroad_case_for_run(cr_run) is cr_run.commonroad
    o = commonroad_oracles(cr_run)
    assert o["commonroad_collision_free"] is True and o["commonroad_on_road"] is True
    assert "swerve_obstacle_id" not in o["commonroad"]["collision"]
    # a run that is not in its scenario's frame is refused, naming the field
    pp = own.planning_problem
    moved = InitialState(position=pp.initial_state.position + 100.0, orientation=0.0,
                         velocity=25.0, yaw_rate=0.0, slip_angle=0.0, time_step=0)
    bad = types.SimpleNamespace(**{**vars(run), "commonroad": CommonRoadCase(
        own.scenario, type(pp)(pp.planning_problem_id, moved, pp.goal), "file.xml")})
    with pytest.raises(ParameterError, match="run.sim.x/y"):
        commonroad_oracles(bad)


def test_ego_motion_rejects_bad_input():
    t = np.array([0.0, 0.01, 0.03])
    z = np.zeros(3)
    with pytest.raises(ParameterError, match="ego.t"):
        EgoMotion(t, z, z, z, 4.5, 1.8)
    with pytest.raises(ParameterError, match="ego.width"):
        EgoMotion(np.arange(3) * 0.01, z, z, z, 4.5, 0.0)
    with pytest.raises(ParameterError, match="ego.y"):
        EgoMotion(np.arange(3) * 0.01, z, np.array([0.0, np.nan, 0.0]), z, 4.5, 1.8)


# ----------------------------------------------------------------- imported CommonRoad runs
@pytest.mark.parametrize(("name", "options"), [
    ("ZAM_Over-1_1", {}),                     # its own 20 m/s: avoided
    ("ZAM_Over-1_1", {"speed_kmh": 90.0}),    # 90 km/h, 30 m ahead: no room, collision
    ("DEU_Test-1_1_T-1", {}),
])
def test_imported_runs_oracles_agree_with_swerve(name, options, tmp_path):
    imp = pytest.importorskip("swerve.scenarios.commonroad_import")
    from swerve.experiments.run import run_case

    path = resources.files("swerve.scenarios") / "commonroad_files" / f"{name}.xml"
    run = run_case(imp.load_commonroad(str(path), **options))
    o = commonroad_oracles(run)
    assert o["commonroad"]["source"] == run.commonroad.source
    assert o["commonroad_collision_free"] is (run.summary["outcome"] != "collision")
    assert o["commonroad_on_road"] is (run.summary["road_departure_m"] == 0.0)
    if run.summary["outcome"] == "collision":
        # swerve's track of a file obstacle is its road-aligned bounding box, which holds the
        # exact shape the drivability checker sees: contact with it comes no earlier
        c = o["commonroad"]["collision"]
        v_rel = float(np.max(run.sim.v))
        assert c["first_contact_s"] >= (run.summary["first_contact_s"] - SWERVE_STEP
                                        - RESOLUTION / v_rel)
    # the exported pair loads in commonroad-io; the solution starts at the planning problem
    write_commonroad(run, tmp_path)
    sc, pps = CommonRoadFileReader(str(tmp_path / SCENARIO_FILE)).open()
    sol = CommonRoadSolutionReader.open(str(tmp_path / SOLUTION_FILE))
    (pps_sol,) = sol.planning_problem_solutions
    pp = pps.planning_problem_dict[pps_sol.planning_problem_id]
    first = pps_sol.trajectory.state_list[0]
    assert first.time_step == pp.initial_state.time_step
    assert np.allclose(first.position, pp.initial_state.position, atol=XML_PRECISION)
    assert len(sc.obstacles) == len(run.commonroad.scenario.obstacles)
