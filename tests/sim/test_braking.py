"""The planner's braking is what the car's brakes deliver: a Brake verdict that promises a stop
is a stop, on the built-in plant and on the CommonRoad MB car."""

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from swerve.experiments.run import case_from_scenario, make_plant, run_case
from swerve.scenarios.schema import Scenario
from swerve.sim.braking import braking_deceleration, measured_stop_distance, model_stop_distance
from swerve.sim.judge import IMPACT_TOL_MPS
from swerve.vehicle import ActuatorParams, get_preset

VEH = get_preset("compact-sedan")
F = dict(allow_nan=False, allow_infinity=False)


def test_the_built_in_plant_brakes_as_the_planner_models():
    pl = make_plant("single-track", VEH, ActuatorParams(), mu=0.9)
    a = braking_deceleration(pl)
    assert a == pytest.approx(0.9 * 9.81, rel=1e-9)  # its brake is the model's ramp to mu g
    b = pl.brake
    assert measured_stop_distance(pl) == pytest.approx(
        model_stop_distance(25.0, a, b.delay_s, b.jerk_mps3), abs=0.05)  # one 10 ms step


@pytest.mark.parametrize("mu", [0.9, 0.5])
def test_the_mb_car_stops_where_its_calibrated_model_says(mu):
    pl = make_plant("commonroad-mb", VEH, ActuatorParams(), mu=mu)
    a = braking_deceleration(pl)
    assert 0.0 < a <= mu * 9.81
    b = pl.brake
    assert model_stop_distance(25.0, a, b.delay_s, b.jerk_mps3) == pytest.approx(
        measured_stop_distance(pl), abs=0.01)
    if mu == 0.9:
        assert a < 0.85 * mu * 9.81  # its tyres and ABS do not reach mu g


@pytest.mark.parametrize("gap", [44.0, 52.0])
def test_a_promised_stop_is_a_stop_on_the_mb_car(gap):
    sc = Scenario.from_dict({"scenario": {"duration_s": 6.0}, "planner": {"policy": "brake-first"},
                             "obstacle": [{"x_m": gap}], "plant": {"model": "commonroad-mb"}})
    s = run_case(case_from_scenario(sc), oracles=False).summary
    assert s["braking_deceleration_mps2"] < 0.9 * 9.81
    if s["verdict"] == "brake" and s["impact_speed_mps"] == 0.0:
        assert s["outcome"] == "braked" and s["collisions"] == []
    else:
        assert s["outcome"] == "avoided"


@st.composite
def _last_point_brake(draw):
    """One lane, nowhere to swerve: a stopped or slower car ahead in it, on a straight road or
    a constant bend that takes up to half the grip (radius 100 m or more: on tighter bends the
    gap between the two cars' inner corners is less than the gap along the road, which the
    planner's small-offset frame brakes for: 6 cm less on a 27 m radius), at 20-130 km/h on
    mu 0.3-1; the car acts at the last point (a Brake)."""
    # speeds and frictions from a grid: each pair is a CPC design (seconds to make), which the
    # suite's other runs share
    v = draw(st.sampled_from([20.0, 50.0, 70.0, 90.0, 110.0, 130.0]))
    mu = draw(st.sampled_from([0.3, 0.5, 0.7, 0.9, 1.0]))
    road = {"friction": mu, "left_limit_m": 1.75, "right_limit_m": -1.75}
    if draw(st.booleans()):
        k = draw(st.floats(-0.5, 0.5, **F)) * mu * 9.81 / (v / 3.6) ** 2
        road["curvature_1pm"] = min(max(k, -0.01), 0.01)
    vo = draw(st.sampled_from([0.0, draw(st.floats(0.0, 0.7, **F)) * v]))
    stop = (v / 3.6) ** 2 / (2.0 * mu * 9.81)
    gap = 1.5 * stop + v / 3.6 + 10.0  # detected well before the last point
    duration = 4.0 + gap / ((v - vo) / 3.6) + 1.2 * v / 3.6 / (mu * 9.81)  # reaches it
    return {"scenario": {"name": "last-point-brake", "duration_s": duration}, "road": road,
            "ego": {"speed_kmh": v}, "obstacle": [{"x_m": gap, "y_m": 0.0, "speed_kmh": vo}],
            "planner": {"trigger": "last-point"}}


def _last_point_run(d, plant):
    s = run_case(case_from_scenario(Scenario.from_dict(d)), plant, oracles=False).summary
    assert s["verdict"] == "brake", s
    return s


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_last_point_brake())
def test_a_last_point_brake_stops_y_safe_short_on_the_built_in_car(d):
    """The last-point trigger brakes with y_safe of the gap left (what brake-first keeps, and
    a swerve's clearance): a Brake that predicts no impact stops at least y_safe short, less
    the travel of one 10 ms control step (the brake request's time resolution). At the bare
    last point it stopped within millimetres."""
    s = _last_point_run(d, "single-track")
    if s["impact_speed_mps"] == 0.0:
        v = d["ego"]["speed_kmh"] / 3.6
        assert s["collisions"] == [] and s["outcome"] == "braked", s
        assert s["min_clearance_m"] >= 0.3 - v * 0.01, s["min_clearance_m"]


_MB_BEND = {  # braked as on a straight it hit at 5.3 m/s (stop_limit's share of the limit)
    "scenario": {"name": "last-point-brake", "duration_s": 8.46}, "ego": {"speed_kmh": 90.0},
    "road": {"friction": 0.9, "left_limit_m": 1.75, "right_limit_m": -1.75,
             "curvature_1pm": -0.0022},
    "obstacle": [{"x_m": 88.1, "y_m": 0.0, "speed_kmh": 0.0}], "planner": {"trigger": "last-point"}}


@settings(max_examples=2, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_last_point_brake())
@example(_MB_BEND)
def test_a_last_point_brake_predicted_to_stop_stops_on_the_mb_car(d):
    """On the MB car, whose brake is the planner's model calibrated from 90 km/h (within 4 %
    of its own stops from 18-130 km/h), and on a bend that share of the cornering limit: a
    last-point Brake that predicts no impact has no contact harder than ``IMPACT_TOL_MPS``
    (the y_safe it keeps covers the brake's few centimetres longer stop; at the bare last
    point it touched at 1-2 m/s)."""
    s = _last_point_run(d, "commonroad-mb")
    if s["impact_speed_mps"] == 0.0:
        assert all(c["relative_speed_mps"] <= IMPACT_TOL_MPS for c in s["collisions"]), s
        assert not any("the Brake predicted" in w for w in s["warnings"]), s["warnings"]
