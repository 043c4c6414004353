"""A road that turns through a full circle within its length (a skid pad, a tight loop): the
run follows the car lap by lap instead of projecting it onto a later lap (where the planner saw
no obstacle ahead and drove into a stopped car), and the road is cut before it comes back on
itself where the run's reach allows (the drivability checker found the car off its invalid
road polygon from the start)."""

import math

import pytest

from swerve.experiments.run import case_from_scenario, run_case
from swerve.scenarios.case import LAP_SHARE, ROAD_AHEAD, ROAD_AHEAD_MIN, ROAD_BACK, _road_length
from swerve.scenarios.schema import Scenario


def _circle(trigger, k=0.04, duration=8.0):
    return Scenario.from_dict({
        "scenario": {"name": "circle", "duration_s": duration},
        "road": {"friction": 1.0, "left_limit_m": 1.75, "right_limit_m": -1.75,
                 "curvature_1pm": k},
        "ego": {"speed_kmh": 20.0},
        "obstacle": [{"x_m": 17.9, "y_m": 0.0}],
        "planner": {"trigger": trigger}})


@pytest.mark.parametrize("trigger", ["detection", "last-point"])
def test_a_stopped_car_on_a_25_m_circle_is_braked_for(trigger):
    """One lane on a 25 m radius at 20 km/h, a stopped car 17.9 m ahead: a Brake (no room to
    swerve) that stops short of it, with y_safe left at the last point."""
    s = run_case(case_from_scenario(_circle(trigger)), oracles=False).summary
    assert s["verdict"] == "brake" and s["impact_speed_mps"] == 0.0, s
    assert s["outcome"] == "braked" and s["collisions"] == []
    assert s["min_clearance_m"] > 0.0


@pytest.mark.parametrize("duration", [50.0, 100.0])
def test_laps_are_followed_lap_by_lap(duration):
    """50 and 100 s runs on the 25 m circle (2 and 4 laps of road): the car is followed from
    where it starts (a global projection put it on a later lap, 0.84 m off its lane, and the
    planner refused the run) and stops short of the car ahead."""
    s = run_case(case_from_scenario(_circle("detection", duration=duration)),
                 oracles=False).summary
    assert s["verdict"] == "brake" and s["outcome"] == "braked" and s["collisions"] == [], s


def test_the_drivability_checker_agrees_on_the_circle():
    pytest.importorskip("commonroad_dc")
    s = run_case(case_from_scenario(_circle("detection"))).summary
    assert s["oracles"]["agree"] is True, s["oracles"]


def test_road_length():
    """250 m beyond the car's reach on a gentle road; cut at LAP_SHARE of a full turn on a
    tight one, but never within ROAD_AHEAD_MIN of the reach; segments' turns add up."""
    assert _road_length(100.0, [0.0], [0.001]) == 100.0 + ROAD_AHEAD
    lap = 2.0 * math.pi / 0.04
    assert _road_length(74.0, [0.0], [0.04]) == pytest.approx(LAP_SHARE * lap)
    assert _road_length(130.0, [0.0], [-0.04]) == pytest.approx(130.0 + ROAD_AHEAD_MIN)
    # a straight 100 m from the bumper, then the tight bend: the turn starts there
    s = _road_length(60.0, [0.0, 100.0, 100.0], [0.0, 0.0, 0.04])
    assert s == pytest.approx(ROAD_BACK + 100.0 + LAP_SHARE * lap)
