"""The planner's braking is what the car's brakes deliver: a Brake verdict that promises a stop
is a stop, on the built-in plant and on the CommonRoad MB car."""

import pytest

from swerve.experiments.run import case_from_scenario, make_plant, run_case
from swerve.scenarios.schema import Scenario
from swerve.sim.braking import braking_deceleration, measured_stop_distance, model_stop_distance
from swerve.vehicle import ActuatorParams, get_preset

VEH = get_preset("compact-sedan")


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
