"""Closed loop with every road user: what ``swerve run`` reports is what happened.

TOML scenarios with cars alongside and behind (``x_m < 0``), a faster car from behind in the
target lane, a follower that rear-ends the braking ego car (a replayed follower does not
react), an obstacle that leaves the map mid-run and a barrier across the whole road. Each is
judged against every obstacle, tracked or not (``collisions``).
"""

import csv
import dataclasses
import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from swerve.cli import app
from swerve.experiments.run import case_from_scenario, run_case
from swerve.scenarios.schema import Scenario

runner = CliRunner()
F = dict(allow_nan=False, allow_infinity=False)
LANE = 3.5
ROAD = {"friction": 0.9, "left_limit_m": 5.25, "right_limit_m": -5.25}  # three lanes


def _scenario(obstacles, speed=90.0, duration=5.0, name="road-users", **planner):
    return Scenario.from_dict({"scenario": {"name": name, "duration_s": duration},
                               "road": ROAD, "ego": {"speed_kmh": speed},
                               "planner": planner, "obstacle": obstacles})


def _run(sc, **kw):
    return run_case(case_from_scenario(sc), oracles=False, **kw).summary


AHEAD = {"x_m": 30.0, "y_m": 0.0}


def test_car_alongside_in_the_left_lane_the_car_swerves_right():
    s = _run(_scenario([AHEAD, {"x_m": -3.0, "y_m": LANE, "speed_kmh": 90.0}]))
    assert s["outcome"] == "avoided" and s["side"] == "right", s
    assert s["collisions"] == []
    free = _run(_scenario([AHEAD]))
    assert free["side"] == "left"  # without the car alongside the swerve goes left


def test_faster_car_from_behind_in_the_target_lane():
    fast = {"x_m": -30.0, "y_m": LANE, "speed_kmh": 140.0}
    s = _run(_scenario([AHEAD, fast]))
    assert s["outcome"] == "avoided" and s["side"] == "right", s
    assert s["collisions"] == []


def test_both_sides_held_is_a_brake_and_a_truthful_collision_report():
    """Trucks alongside in both lanes: the car brakes; the obstacle 30 m ahead at 90 km/h is
    then hit, and the summary says so (front, at the closing speed)."""
    trucks = [{"x_m": -10.0, "y_m": y, "length_m": 40.0, "width_m": 2.5, "speed_kmh": 90.0}
              for y in (LANE, -LANE)]
    s = _run(_scenario([AHEAD, *trucks]))
    assert s["verdict"] == "brake"
    assert s["outcome"] == "collision"
    front = [c for c in s["collisions"] if c["obstacle_id"] == 0]
    assert front and front[0]["kind"] == "front" and front[0]["relative_speed_mps"] > 0.0


def test_rear_ended_while_braking_is_a_collision_struck_from_behind():
    """A barrier across the whole road far enough ahead to stop before it, and a follower at
    the same speed 12 m behind that does not brake: the ego car stops in time but is struck
    from behind; outcome collision, exit 1."""
    barrier = {"x_m": 60.0, "y_m": 0.0, "length_m": 1.0, "width_m": 30.0}
    follower = {"x_m": -16.0, "y_m": 0.0, "speed_kmh": 60.0}
    sc = _scenario([barrier, follower], speed=60.0, duration=8.0, name="rear-end")
    s = _run(sc)
    assert s["verdict"] == "brake"
    hits = {c["obstacle_id"]: c for c in s["collisions"]}
    assert 0 not in hits  # it stopped before the barrier
    assert hits[1]["kind"] == "struck_from_behind"
    assert hits[1]["relative_speed_mps"] > 5.0
    assert s["outcome"] == "collision"


def test_barrier_across_the_road_is_valid_and_brakes(tmp_path):
    p = tmp_path / "barrier.toml"
    p.write_text('[scenario]\nname = "barrier"\nduration_s = 8.0\n[ego]\nspeed_kmh = 50.0\n'
                 '[[obstacle]]\nx_m = 40.0\nlength_m = 1.0\nwidth_m = 30.0\n')
    res = runner.invoke(app, ["run", str(p), "--out", str(tmp_path / "o"), "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout.strip().splitlines()[-1])
    assert s["outcome"] == "braked" and s["collisions"] == []
    assert s["ended_by"] in ("standstill", "duration")
    assert s["oracles"]["agree"] is True


def test_obstacle_that_leaves_the_map_mid_run():
    """A parked car in the ego lane that is removed from the map at 0.5 s (t_vanish): the
    ego car drives through where it was; no contact, and obstacles.csv stops listing it."""
    sc = _scenario([{"x_m": 40.0, "y_m": 0.0}], speed=50.0, duration=5.0)
    case = case_from_scenario(sc)
    tr = dataclasses.replace(case.tracks[0], t_vanish=0.5, detected_at=10.0)  # never seen
    run = run_case(dataclasses.replace(case, tracks=(tr,)), oracles=False)
    s = run.summary
    assert s["outcome"] == "no_threat" and s["collisions"] == []
    x, _, _ = run.obstacle_log[tr.id]
    t = run.sim.t
    assert np.all(np.isfinite(x[t <= 0.5])) and np.all(np.isnan(x[t > 0.51]))
    # present for its whole time, the same car is hit
    stays = run_case(dataclasses.replace(case, tracks=(dataclasses.replace(tr, t_vanish=np.inf),
                                                       )), oracles=False)
    assert stays.summary["outcome"] == "collision"


def test_obstacles_csv_lists_only_times_an_obstacle_exists(tmp_path):
    from swerve.report.output import write_data

    sc = _scenario([{"x_m": 40.0, "y_m": LANE}], speed=50.0, duration=2.0)
    case = case_from_scenario(sc)
    tr = dataclasses.replace(case.tracks[0], t_vanish=1.0)
    run = run_case(dataclasses.replace(case, tracks=(tr,)), oracles=False)
    write_data(run, tmp_path)
    with (tmp_path / "obstacles.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    ts = [float(r["t_s"]) for r in rows]
    assert ts and max(ts) <= 1.0 + 1e-9 and min(ts) == 0.0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["schema_version"] >= 2 and "collisions" in summary


@pytest.mark.parametrize("bad, key", [
    ({"x_m": -250.0}, "obstacle[0].x_m"),
    ({"width_m": 60.0}, "obstacle[0].width_m"),
    ({"length_m": 0.0}, "obstacle[0].length_m"),
    ({"x_m": -2.0, "y_m": 0.0}, "obstacle[0] overlaps the ego car"),
])
def test_bad_obstacles_exit_2_naming_the_key(tmp_path, bad, key):
    body = "".join(f"{k} = {v}\n" for k, v in bad.items())
    p = tmp_path / "bad.toml"
    p.write_text(f"[[obstacle]]\n{body}")
    res = runner.invoke(app, ["run", str(p), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert key in res.output and len(res.output.strip().splitlines()) == 1


def test_trigger_option_is_checked():
    res = runner.invoke(app, ["run", "paper-scenario-1", "--trigger", "whenever"])
    assert res.exit_code == 2 and "--trigger" in res.output


def test_last_point_trigger_waits_and_acts_before_the_last_point():
    """Detection at 80 m, 90 km/h: with ``last-point`` the car drives on until the last point
    to brake with y_safe left (the larger of the two) is about to pass, then plans; it still
    avoids."""
    obs = [{"x_m": 80.0, "y_m": 0.0}]
    det = _run(_scenario(obs, duration=6.0))
    late = _run(_scenario(obs, duration=6.0, trigger="last-point"))
    assert det["outcome"] == late["outcome"] == "avoided"
    lb, ls = late["last_point_to_brake_m"], late["last_point_to_steer_m"]
    assert det["ttc_s"] > late["ttc_s"]  # the first plan came later
    gap_at_plan = late["ttc_s"] * 25.0
    step = 25.0 * 0.01  # one control step at 90 km/h
    # it acts at the step after which the last point would be passed: the last point (to
    # brake: y_safe short of the obstacle) lies within the one step the plan takes to take
    # effect
    assert gap_at_plan - step - 1e-6 <= max(lb + 0.3, ls) < gap_at_plan + 1e-6


@st.composite
def _traffic(draw):
    """An obstacle ahead in the ego lane (a car, or a box as wide as long or wider: a crate, a
    car across the lane) and 1-3 cars in the adjacent lanes, behind, alongside or ahead,
    slower or faster."""
    speed = draw(st.floats(50.0, 120.0, **F))
    length, width = draw(st.sampled_from([(4.5, 1.8), (2.0, 2.0), (0.5, 1.8), (1.8, 4.5)]))
    obs = [{"x_m": draw(st.floats(20.0, 70.0, **F)), "y_m": 0.0,
            "speed_kmh": draw(st.sampled_from([0.0, draw(st.floats(0.0, 40.0, **F))])),
            "length_m": length, "width_m": width}]
    for _ in range(draw(st.integers(1, 3))):
        x = draw(st.floats(-60.0, 40.0, **F))
        if -4.5 - 4.671 < x < 0.0:
            x -= 10.0  # not on top of the ego car... it is in another lane anyway
        obs.append({"x_m": x, "y_m": draw(st.sampled_from([LANE, -LANE])),
                    "speed_kmh": max(0.0, speed + draw(st.floats(-30.0, 40.0, **F)))})
    return _scenario(obs, speed=speed, duration=6.0, name="random-traffic")


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_traffic())
def test_random_traffic_the_report_is_what_happened(sc):
    """Whatever the traffic: outcome collision exactly when ``collisions`` is not empty, the
    drivability checker agrees, and an Avoid verdict is never followed by a contact with a car
    the planner saw (every road user was in its view)."""
    pytest.importorskip("commonroad_dc")
    s = run_case(case_from_scenario(sc)).summary
    assert (s["outcome"] == "collision") == bool(s["collisions"])
    o = s["oracles"]
    assert o["agree"] is True, o.get("disagreement")
    if s["verdict"] == "avoid":
        assert s["collisions"] == [], s["collisions"]


def test_oncoming_car_in_the_left_lane():
    """An oncoming car in the left lane (speed_kmh < 0) closing at 170 km/h: the swerve goes
    right; with the last-point trigger an oncoming car in the ego lane, which no braking
    avoids, is acted on at once."""
    s = _run(_scenario([AHEAD, {"x_m": 60.0, "y_m": LANE, "speed_kmh": -80.0}]))
    assert s["outcome"] == "avoided" and s["side"] == "right" and s["collisions"] == []
    late = _run(_scenario([{"x_m": 120.0, "y_m": 0.0, "speed_kmh": -60.0}], duration=4.0,
                          trigger="last-point"))
    assert late["last_point_to_brake_m"] is None
    assert late["ttc_s"] == pytest.approx(120.0 / (25.0 + 60.0 / 3.6), rel=1e-6)  # at t = 0
    assert late["outcome"] == "avoided" and late["collisions"] == []


def test_braking_is_to_the_threat_speed_not_to_a_standstill():
    """Trucks alongside in both lanes and a car 40 m ahead at 50 km/h: no side is free, the
    car brakes, as the planner's braking predictions assume, to that car's speed: the brake is
    released once nothing is a threat, and the car goes on behind it (not stopped in the lane
    ahead of its followers)."""
    trucks = [{"x_m": -10.0, "y_m": y, "length_m": 40.0, "width_m": 2.5, "speed_kmh": 90.0}
              for y in (LANE, -LANE)]
    slow = {"x_m": 40.0, "y_m": 0.0, "speed_kmh": 50.0}
    res = run_case(case_from_scenario(_scenario([slow, *trucks], duration=6.0)), oracles=False)
    s = res.summary
    assert s["verdict"] == "brake" and s["outcome"] == "braked", s
    assert s["collisions"] == []
    assert s["brake_released_s"], s
    v_end = float(res.sim.v[-1])
    # down to the car's speed, and no lower than what the brake takes off in one re-check
    # period plus its release (7.5 m/s^2 x 0.2 s)
    assert 50.0 / 3.6 - 1.5 <= v_end <= 50.0 / 3.6 + 0.05, v_end
    assert s["ended_by"] == "duration"


def test_a_queue_far_ahead_does_not_stop_the_car_behind_a_slow_one():
    """Last-point trigger, trucks alongside in both lanes, a car 8 m ahead at 4 km/h and a
    stopped one 45 m ahead: the car brakes for the slow one and the brake is released as it
    was engaged (when nothing must be acted on before the next decision), so it rolls on
    behind it; below the planner's 5 km/h swerve floor every slower car in the lane is a
    Brake, and a release on NoThreat alone held the brake to a standstill (a recorded
    follower then rear-ends it: USA_US101-4_1_T-1)."""
    trucks = [{"x_m": -15.0, "y_m": y, "length_m": 50.0, "width_m": 2.5, "speed_kmh": 4.0}
              for y in (LANE, -LANE)]
    obs = [{"x_m": 8.0, "y_m": 0.0, "speed_kmh": 4.0}, {"x_m": 45.0, "y_m": 0.0}, *trucks]
    res = run_case(case_from_scenario(_scenario(obs, speed=20.0, duration=8.0,
                                                trigger="last-point")), oracles=False)
    s = res.summary
    assert s["outcome"] == "braked" and s["collisions"] == [], s
    assert s["brake_released_s"], s
    assert s["ended_by"] != "standstill" and float(res.sim.v[-1]) > 0.05


def test_a_stopped_road_user_is_reported_stopped():
    """A recorded standing car's positions jitter by millimetres: a tracked speed below
    STOPPED_MPS is reported as 0 (-0.006 m/s read as an oncoming car made the planner brake
    at once for a parked car 24 m ahead)."""
    from swerve.planning.obstacles import STOPPED_MPS, ObstacleTrack

    for vx in (-0.006, 0.004, -0.9 * STOPPED_MPS):
        o = ObstacleTrack(id=1, length=4.5, width=1.8, s0=30.0, y0=0.0, v_x=vx).report(0.5, 0.0)
        assert o.v_x == 0.0
    assert ObstacleTrack(id=1, length=4.5, width=1.8, s0=30.0, y0=0.0,
                         v_x=-2 * STOPPED_MPS).report(0.5, 0.0).v_x < 0.0
