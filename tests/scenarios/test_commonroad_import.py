"""CommonRoad import: road, limits, ego start and obstacles from the files, checked against the
lanelet vertices directly; swerve runs on them; refusals exit 2 with one line."""

import csv
import json
import math
import warnings
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from commonroad.common.file_reader import CommonRoadFileReader
from commonroad.geometry.shape import Rectangle
from typer.testing import CliRunner

from swerve.cli import app
from swerve.control.design import design_cpc
from swerve.errors import ScenarioError
from swerve.experiments.run import run_case
from swerve.scenarios.builtin import load_case
from swerve.scenarios.commonroad_import import (
    REPLAN_SPEED_TOL,
    InjectedObstacle,
    UnsupportedScenario,
    case_from_commonroad,
    load_commonroad,
    read_commonroad,
)
from swerve.vehicle import COMPACT_SEDAN, ActuatorParams

runner = CliRunner()
FILES = Path(str(resources.files("swerve.scenarios") / "commonroad_files"))
ZAM = FILES / "ZAM_Over-1_1.xml"
DEU = FILES / "DEU_Test-1_1_T-1.xml"
TUT = FILES / "ZAM_Tutorial-1_1_T-1.xml"
A9 = FILES / "DEU_A9-3_1_T-1.xml"
VEH = COMPACT_SEDAN
Y_SAFE = 0.3  # the planner's default safety margin [m]


def _read(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return CommonRoadFileReader(str(path)).open()


def _polyline_frenet(poly: np.ndarray, pts: np.ndarray):
    """Station along a polyline and signed offset (left +) of points (nearest segment)."""
    a, d = poly[:-1], np.diff(poly, axis=0)
    seg = np.hypot(d[:, 0], d[:, 1])
    s_start = np.concatenate([[0.0], np.cumsum(seg)])[:-1]
    ss, es = [], []
    for p in np.atleast_2d(pts):
        u = np.clip(np.sum((p - a) * d, axis=1) / seg**2, 0.0, 1.0)
        q = a + u[:, None] * d
        dist = np.hypot(*(p - q).T)
        i = int(np.argmin(dist))
        side = np.sign(d[i, 0] * (p[1] - a[i, 1]) - d[i, 1] * (p[0] - a[i, 0]))
        ss.append(s_start[i] + u[i] * seg[i])
        es.append(side * dist[i])
    return np.array(ss), np.array(es)


def _expected_limits(path, ego_id, left_id, case):
    """Tightest offsets of the outer edges over the run's stretch, from the raw vertices: the
    bound of ``left_id`` farther left, and the ego lanelet's bound farther right."""
    sc, pps = _read(path)
    net = sc.lanelet_network
    ego = net.find_lanelet_by_id(ego_id)
    centre = ego.center_vertices
    pp = next(iter(pps.planning_problem_dict.values()))
    s_cg, _ = _polyline_frenet(centre, pp.initial_state.position)
    front = s_cg[0] + VEH.cog_to_front
    lo, hi = front - VEH.length, front + case.v0 * case.duration
    nb = net.find_lanelet_by_id(left_id)
    lefts = [_polyline_frenet(centre, b) for b in (nb.left_vertices, nb.right_vertices)]
    rights = [_polyline_frenet(centre, b) for b in (ego.left_vertices, ego.right_vertices)]
    s, e = max(lefts, key=lambda c: np.mean(c[1]))
    left = float(np.min(e[(s >= lo) & (s <= hi)]))
    s, e = min(rights, key=lambda c: np.mean(c[1]))
    right = float(np.max(e[(s >= lo) & (s <= hi)]))
    return (left, right), centre, front


def test_zam_over_imports_its_road_limits_and_obstacle():
    case = load_commonroad(ZAM)
    assert case.v0 == pytest.approx(20.0)
    # 2 lanes of 3.25 m: the ego lanelet 1000 and the opposite-direction lanelet 1001 left of it
    (left, right), centre, front = _expected_limits(ZAM, 1000, 1001, case)
    assert case.limits.left == pytest.approx(left, abs=0.01)
    assert case.limits.right == pytest.approx(right, abs=0.01)
    assert 4.8 < case.limits.left < 4.95 and -1.7 < case.limits.right < -1.55
    # the obstacle: a 6 x 3.5 m rectangle, its road-aligned box on the ego lane's centre line
    sc, _ = _read(ZAM)
    o = sc.obstacle_by_id(1402)
    rect = Rectangle(o.obstacle_shape.length, o.obstacle_shape.width,
                     o.initial_state.position, o.initial_state.orientation)
    s, e = _polyline_frenet(centre, rect.vertices[:4])
    (tr,) = case.tracks
    assert tr.length == pytest.approx(np.ptp(s), abs=0.02)
    assert tr.width == pytest.approx(np.ptp(e), abs=0.02)
    assert tr.s0 == pytest.approx(np.min(s) - front, abs=0.05)
    assert tr.y0 == pytest.approx(0.5 * (np.min(e) + np.max(e)), abs=0.02)
    assert (tr.v_x, tr.v_y, tr.changes) == (0.0, 0.0, ())
    assert case.summary_extra["commonroad"]["obstacles"][0]["commonroad_id"] == 1402
    # the planner's constant curvature: the mean heading change of the centre line
    h = np.unwrap(np.arctan2(*np.diff(centre, axis=0).T[::-1]))
    s_mid = np.cumsum(np.hypot(*np.diff(centre, axis=0).T)) - 0.5
    lo = front - VEH.length
    hi = min(front + case.v0 * case.duration,  # the run ends at the map's end
             front + case.summary_extra["commonroad"]["map_ahead_m"])
    k_mean = (np.interp(hi, s_mid, h) - np.interp(lo, s_mid, h)) / (hi - lo)
    assert case.limits.curvature == pytest.approx(k_mean, abs=2e-5)


def test_deu_test_imports_its_limits_the_parked_car_and_the_car_behind():
    case = load_commonroad(DEU)
    (left, right), _, front = _expected_limits(DEU, 1, 2, case)
    assert (case.limits.left, case.limits.right) == pytest.approx((left, right), abs=1e-6)
    assert (left, right) == pytest.approx((6.0, -2.0))  # two 4 m lanes, ego lane centre y = 2
    assert case.lateral_offset == pytest.approx(0.1)  # the ego at y = 2.1
    # the parked car: 4.5 x 2 m at (65, 2.25), 0.3 rad to the road: its exact rectangle, and
    # its road-aligned box for the planner
    a = 0.3
    L, W = 4.5 * math.cos(a) + 2.0 * math.sin(a), 4.5 * math.sin(a) + 2.0 * math.cos(a)
    tracks = {tr.id: tr for tr in case.tracks}
    assert set(tracks) == {6, 7}  # every obstacle of the file, the car behind included
    tr = tracks[7]
    assert (tr.length, tr.width, tr.heading) == pytest.approx((4.5, 2.0, a), abs=1e-9)
    assert tr.y0 == pytest.approx(0.25, abs=1e-6)
    seen = tr.report(0.0, 0.0)
    assert seen.bbox == pytest.approx((L, W), abs=1e-6)
    assert seen.s == pytest.approx(65.0 - L / 2 - (35.1 + VEH.cog_to_front), abs=1e-6)
    info = {o["commonroad_id"]: o for o in case.summary_extra["commonroad"]["obstacles"]}
    assert info[7]["heading_rad"] == pytest.approx(a, abs=1e-9)
    assert info[7]["at_start"] == "ahead" and info[6]["at_start"] == "behind"
    assert case.summary_extra["ignored_obstacles"] == []


def _cli_json(args, tmp_path):
    res = runner.invoke(app, ["run", *map(str, args), "--out", str(tmp_path), "--json"])
    return res, (json.loads(res.stdout.strip().splitlines()[-1]) if res.exit_code in (0, 1)
                 else None)


@pytest.fixture(scope="module")
def zam_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("zam")
    res, s = _cli_json([ZAM], out)
    return res, s, out


def test_zam_over_avoided_at_its_own_speed(zam_run):
    res, s, _ = zam_run
    assert res.exit_code == 0, res.output
    assert s["outcome"] == "avoided" and s["verdict"] == "avoid"
    assert s["min_clearance_m"] > 0.0
    assert s["road_departure_m"] == 0.0
    assert s["ignored_obstacles"] == []
    assert s["commonroad"]["scenario_id"] == "ZAM_Over-1_1"
    _check_oracles(s, collision_free=True, on_road=True)
    assert (zam_run[2] / "commonroad_solution.xml").is_file()


def _check_oracles(s: dict, collision_free: bool, on_road: bool) -> None:
    """Both independent oracles (swerve's check, the drivability checker) give this verdict."""
    o = s["oracles"]
    assert o["swerve_collision_free"] is collision_free and o["swerve_on_road"] is on_road
    assert o["commonroad_collision_free"] is collision_free
    assert o["commonroad_on_road"] is on_road
    assert o["agree"] is True


def test_outputs_are_in_the_scenarios_cartesian_frame(zam_run):
    _, _, out = zam_run
    sc, pps = _read(ZAM)
    st = pps.planning_problem_dict[1].initial_state
    with (out / "trajectory.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    # the position is the CoG; trajectory.csv holds the footprint centre, cog_to_centre ahead
    # along the body's yaw. The run starts in steady cornering on the file's curved lane: the
    # recorded orientation is the CoG's course, and the body yaws inside it by the side slip
    # (here under a milliradian: 20 m/s on a gentle bend)
    yaw0 = float(rows[0]["yaw_rad"])
    c, s = math.cos(yaw0), math.sin(yaw0)
    assert float(rows[0]["x_m"]) == pytest.approx(st.position[0] + VEH.cog_to_centre * c,
                                                  abs=1e-6)
    assert float(rows[0]["y_m"]) == pytest.approx(st.position[1] + VEH.cog_to_centre * s,
                                                  abs=1e-6)
    assert yaw0 == pytest.approx(st.orientation, abs=1e-3)
    with (out / "obstacles.csv").open() as fh:
        orow = next(csv.DictReader(fh))
    o = sc.obstacle_by_id(1402).initial_state
    # the road-aligned box of a rectangle 0.8 mrad off the road: centres within a few mm
    assert float(orow["x_m"]) == pytest.approx(o.position[0], abs=0.02)
    assert float(orow["y_m"]) == pytest.approx(o.position[1], abs=0.02)
    assert float(orow["yaw_rad"]) == pytest.approx(o.orientation, abs=2e-3)


def _avoidable_gap(v: float, obstacle_width: float, mu: float = 0.9) -> float:
    """A gap [m] at which a swerve past an obstacle centred in the ego lane fits: the preview
    time plus one full sinusoidal shift (period >= T_min, peak 0.94 mu g), times 1.5."""
    d = design_cpc(VEH, ActuatorParams(), v=v, mu=mu)
    dy = 0.5 * obstacle_width + 0.5 * VEH.width + Y_SAFE
    T = max(d.T_min, math.sqrt(2.0 * math.pi * dy / (0.94 * mu * 9.81)))
    return math.ceil(1.5 * v * (d.T_r + T))


def _check_avoided_injected(s: dict, gap: float) -> None:
    assert s["outcome"] == "avoided" and s["min_clearance_m"] > 0.0
    assert s["road_departure_m"] == 0.0
    _check_oracles(s, collision_free=True, on_road=True)
    assert s["last_point_to_steer_m"] < gap  # the planner agrees that it was avoidable
    (o,) = s["commonroad"]["obstacles"]
    assert o["kind"] == "injected" and o["gap_m"] == gap
    assert s["commonroad"]["injected_obstacle_ids"] == [o["commonroad_id"]]


def test_zam_over_at_90_kmh_avoids_an_injected_obstacle(tmp_path):
    gap = _avoidable_gap(25.0, 1.8)
    res, s = _cli_json([ZAM, "--speed-kmh", "90", "--no-file-obstacles", "--obstacle-at-m",
                        gap], tmp_path)
    assert res.exit_code == 0, res.output
    _check_avoided_injected(s, gap)


def test_deu_test_at_90_kmh_avoids_an_injected_obstacle():
    gap = _avoidable_gap(25.0, 1.8)
    case = load_commonroad(DEU, speed_kmh=90.0, file_obstacles=False,
                           obstacles=[InjectedObstacle(gap)])
    assert [o.obstacle_id for o in case.commonroad.scenario.obstacles] == \
        case.summary_extra["commonroad"]["injected_obstacle_ids"]  # the file's are gone
    _check_avoided_injected(run_case(case).summary, gap)


def test_zam_over_at_90_kmh_cannot_avoid_its_own_obstacle():
    # 24.9 m ahead at 25 m/s: braking needs v^2 / (2 mu g) = 35 m, a 3 m swerve about 37 m
    r = run_case(load_commonroad(ZAM, speed_kmh=90.0))
    s = r.summary
    assert s["verdict"] == "brake" and s["outcome"] == "collision"
    _check_oracles(s, collision_free=False, on_road=True)
    assert s["last_point_to_brake_m"] > r.tracks[0].s0 and s["last_point_to_steer_m"] > \
        r.tracks[0].s0


def test_deu_test_avoided_at_its_own_speed():
    """Planned at detection (the paper's trigger) it swerves on the road; with the CommonRoad
    default, the last point, the swerve is the quickest one to the road edge and the car's
    tracking error takes a corner beyond it: both oracles say so."""
    det = load_commonroad(DEU).with_planner(trigger="detection")
    s = run_case(det).summary
    assert s["outcome"] == "avoided" and s["min_clearance_m"] > 0.0
    assert s["road_departure_m"] == 0.0
    _check_oracles(s, collision_free=True, on_road=True)
    late = run_case(load_commonroad(DEU)).summary
    assert late["outcome"] == "avoided" and late["collisions"] == []
    assert late["oracles"]["agree"] is True
    _check_oracles(late, collision_free=True, on_road=late["road_departure_m"] == 0.0)



def test_injected_obstacles_join_the_commonroad_scenario():
    sc0, _ = _read(ZAM)
    old = {o.obstacle_id for o in sc0.obstacles}
    case = load_commonroad(ZAM, obstacles=[InjectedObstacle(50.0), InjectedObstacle(
        40.0, "left", 4.0, 2.0)])
    ids = case.summary_extra["commonroad"]["injected_obstacle_ids"]
    sc = case.commonroad.scenario
    assert len(ids) == 2 and not set(ids) & old
    assert case.commonroad.planning_problem.planning_problem_id not in ids
    centre = sc.lanelet_network.find_lanelet_by_id(1000).center_vertices
    opposite = sc.lanelet_network.find_lanelet_by_id(1001).center_vertices
    front = _polyline_frenet(centre, case.commonroad.planning_problem.initial_state.position)[
        0][0] + VEH.cog_to_front
    for oid, (gap, length, width), track in zip(ids, ((50.0, 4.5, 1.8), (40.0, 4.0, 2.0)),
                                                case.tracks[1:], strict=True):
        o = sc.obstacle_by_id(oid)
        assert (o.obstacle_shape.length, o.obstacle_shape.width) == (length, width)
        s, e = _polyline_frenet(centre, o.initial_state.position)
        assert s[0] == pytest.approx(front + gap + length / 2, abs=0.05)
        assert (track.s0, track.length, track.width) == (gap, length, width)
        assert track.y0 == pytest.approx(e[0], abs=0.01)
    # the left one sits on the centre line of the opposite-direction lane
    o = sc.obstacle_by_id(ids[1]).initial_state.position
    assert _polyline_frenet(opposite, o)[1][0] == pytest.approx(0.0, abs=0.01)
    assert case.tracks[2].y0 == pytest.approx(3.25, abs=0.02)


def test_a_predicted_lane_change_becomes_a_piecewise_constant_track():
    # the tutorial's car, moved 40 m forward: it changes into the ego lane ahead of the ego
    sc, pps = read_commonroad(TUT)
    o = sc.obstacle_by_id(42)
    shift = np.array([40.0, 0.0])
    o.initial_state.position = o.initial_state.position + shift
    for st in o.prediction.trajectory.state_list:
        st.position = st.position + shift
    case = case_from_commonroad(sc, pps)
    (tr,) = case.tracks
    states = [o.initial_state, *o.prediction.trajectory.state_list]
    t = np.array([st.time_step for st in states]) * sc.dt
    P = np.array([st.position for st in states])
    # the prediction in the ego lane's frame (a straight lanelet along x at y = 0)
    front = 15.0 + VEH.cog_to_front
    s_pred = P[:, 0] - front
    y_pred = P[:, 1]
    v_pred = np.diff(np.column_stack((s_pred, y_pred)), axis=0) / np.diff(t)[:, None]
    assert len(tr.changes) >= 3  # it speeds up sideways, then straightens
    for k in range(len(t) - 1):
        tm = 0.5 * (t[k] + t[k + 1])
        _, _, vx, vy = tr.state(tm)
        assert math.hypot(vx - v_pred[k, 0], vy - v_pred[k, 1]) <= REPLAN_SPEED_TOL + 1e-9
    for c in tr.changes:  # the track meets the prediction at every change
        k = int(round(c.at_s / sc.dt))
        s_c, y, _, _ = tr.state(c.at_s)
        assert (s_c, y) == pytest.approx((s_pred[k], y_pred[k]), abs=1e-6)
    _, _, vx, vy = tr.state(t[-1] + 5.0)  # constant velocity after the prediction
    assert math.hypot(vx - v_pred[-1, 0], vy - v_pred[-1, 1]) <= REPLAN_SPEED_TOL + 1e-9
    s = run_case(case).summary
    assert s["outcome"] in ("no_threat", "avoided", "braked")  # it is faster than the ego
    assert s["min_clearance_m"] > 0.0


def test_no_threat_commonroad_case(tmp_path):
    res, s = _cli_json([TUT], tmp_path)
    assert res.exit_code == 0, res.output
    assert s["outcome"] == "no_threat"
    assert s["ignored_obstacles"] == []  # the car behind is a road user like any other
    assert [o["commonroad_id"] for o in s["commonroad"]["obstacles"]] == [42]
    assert s["collisions"] == [] and s["oracles"]["agree"] is True
    for f in ("summary.json", "trajectory.csv", "obstacles.csv", "report.html"):
        assert (tmp_path / f).stat().st_size > 0, f


def _one_line_exit_2(res, *words):
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    for w in words:
        assert w in lines[0], (w, lines[0])


def _modified(tmp_path, src: Path, old: str, new: str) -> Path:
    text = src.read_text()
    assert text.count(old) == 1
    p = tmp_path / src.name
    p.write_text(text.replace(old, new))
    return p


def test_refused_without_a_lanelet_under_the_ego(tmp_path):
    bad = _modified(tmp_path, DEU, "<x>35.1</x>\n          <y>2.1</y>",
                    "<x>35.1</x>\n          <y>20.0</y>")
    _one_line_exit_2(runner.invoke(app, ["run", str(bad)]), "no lanelet under the ego car",
                     "(35.10, 20.00)")


def test_straight_through_an_intersection_plans_and_a_turn_is_refused(tmp_path):
    inter = ('<intersection id="100"><incoming id="101"><incomingLanelet ref="1"/>'
             '<successors{kind} ref="3"/></incoming></intersection>\n  <planningProblem')
    straight = _modified(tmp_path, DEU, "<planningProblem", inter.format(kind="Straight"))
    sc, _ = _read(straight)
    assert len(sc.lanelet_network.intersections) == 1
    case = load_commonroad(straight)
    assert case.summary_extra["commonroad"]["route"]["intersections_crossed"] == [100]
    turn = _modified(tmp_path, DEU, "<planningProblem", inter.format(kind="Left"))
    _one_line_exit_2(runner.invoke(app, ["run", str(turn)]), "turns left inside intersection 100")
    with pytest.raises(UnsupportedScenario):
        load_commonroad(turn)


def test_a_road_of_varying_curvature_plans_with_its_range():
    # the A9's lanelet joints bend its centre line by up to 3e-3 1/m over 10 m: the planner
    # plans in the road's frame and keeps that range in its curvature bound
    case = load_commonroad(A9)
    lo, hi = case.limits.curvature_range
    assert lo < case.limits.curvature < hi and hi - lo > 4e-3
    assert not case.constant_curvature


def test_refused_where_the_bends_take_the_whole_budget():
    # at 250 km/h, 0.94 mu g / v^2 is 1.7e-3 1/m: less than the A9's bends
    _one_line_exit_2(runner.invoke(app, ["run", str(A9), "--speed-kmh", "250"]),
                     "curvature", "no manoeuvre has room", "DEU_A9-3_1_T-1.xml")


def test_alongside_obstacles_are_road_users_and_an_overlapping_one_refused(tmp_path):
    pos = "<x>65.0</x>\n          <y>2.25</y>"
    assert pos in DEU.read_text()
    beside = _modified(tmp_path, DEU, pos, "<x>36.0</x>\n          <y>6.0</y>")
    case = load_commonroad(beside)
    info = {o["commonroad_id"]: o for o in case.summary_extra["commonroad"]["obstacles"]}
    assert info[7]["at_start"] == "alongside" and 7 in {tr.id for tr in case.tracks}
    assert case.summary_extra["ignored_obstacles"] == []
    on_ego = _modified(tmp_path, DEU, pos, "<x>36.0</x>\n          <y>2.1</y>")
    with pytest.raises(UnsupportedScenario, match="obstacle 7 overlaps the ego car"):
        load_commonroad(on_ego)


@pytest.mark.parametrize("args, word", [
    (["--speed-kmh", "nan"], "--speed-kmh"),
    (["--speed-kmh", "-10"], "--speed-kmh"),
    (["--obstacle-at-m", "-5"], "--obstacle-at-m"),
    (["--obstacle-at-m", "inf"], "--obstacle-at-m"),
    (["--obstacle-at-m", "40", "--obstacle-size", "4.5"], "--obstacle-size"),
    (["--obstacle-at-m", "40", "--obstacle-size", "0x1.8"], "--obstacle-size"),
    (["--obstacle-at-m", "40", "--obstacle-lane", "middle"], "--obstacle-lane"),
    (["--obstacle-at-m", "40", "--obstacle-at-m", "60", "--obstacle-lane", "ego",
      "--obstacle-lane", "left", "--obstacle-lane", "right"], "--obstacle-lane"),
    (["--duration-s", "0"], "--duration-s"),
])
def test_bad_options_exit_2_naming_the_option(args, word):
    _one_line_exit_2(runner.invoke(app, ["run", str(ZAM), *args]), word)


def test_commonroad_options_are_refused_for_a_toml_scenario():
    _one_line_exit_2(runner.invoke(app, ["run", "paper-scenario-1", "--obstacle-at-m", "30"]),
                     "--obstacle-at-m", ".xml")


def test_no_lane_there_for_an_injected_obstacle():
    with pytest.raises(ScenarioError, match="no lane right"):
        load_commonroad(ZAM, obstacles=[InjectedObstacle(40.0, "right")])


def test_a_neighbour_lane_past_the_map_is_refused_naming_the_lane():
    """Past the mapped road only the ego lane goes on (straight): an obstacle there in a
    neighbour lane is refused naming the lane; in the ego lane it is placed."""
    base = load_commonroad(DEU, obstacles=[InjectedObstacle(40.0)])
    far = base.summary_extra["commonroad"]["map_ahead_m"] + 20.0
    with pytest.raises(ScenarioError, match="in lane 'left': beyond the end of the map"):
        load_commonroad(DEU, obstacles=[InjectedObstacle(far, "left")])
    case = load_commonroad(DEU, obstacles=[InjectedObstacle(far)])
    assert any(t.s0 == pytest.approx(far) for t in case.tracks)


def test_friction_from_the_underground_unless_given():
    from commonroad.scenario.scenario import Environment, Location, Underground

    sc, pps = read_commonroad(DEU)
    assert case_from_commonroad(sc, pps).scenario.road.friction == 0.9  # no environment
    sc.location = Location(environment=Environment(underground=Underground.WET))
    assert case_from_commonroad(sc, pps).scenario.road.friction == 0.6
    assert case_from_commonroad(sc, pps, friction=0.75).scenario.road.friction == 0.75


def test_load_case_reads_both_formats():
    assert load_case("paper-scenario-1").commonroad is None
    case = load_case(DEU, speed_kmh=50.0)
    assert case.commonroad is not None and case.v0 == pytest.approx(50.0 / 3.6)
    with pytest.raises(ScenarioError, match="speed_kmh"):
        load_case("paper-scenario-1", speed_kmh=50.0)
