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


def test_max_abs_curvature_is_the_largest_on_the_stretch():
    """The road's curvature is linear between its samples: the largest |kappa| on a stretch is
    at an end or a sample, the largest of a dense sampling that includes them."""
    import numpy as np

    from swerve.road import ReferencePath

    rng = np.random.default_rng(4)
    for _ in range(20):
        sk = np.sort(np.r_[0.0, rng.uniform(0.0, 300.0, 4), 300.0])
        road = ReferencePath.from_curvature(sk, rng.uniform(-0.01, 0.01, sk.size), ds=0.5)
        a, b = np.sort(rng.uniform(-20.0, 320.0, 2))
        xs = np.r_[np.linspace(a, b, 2001), road.s[(road.s > a) & (road.s < b)]]
        assert road.max_abs_curvature(a, b) == pytest.approx(
            np.abs(road.curvature(xs)).max(), rel=1e-12, abs=1e-15)


def test_the_planners_braking_holds_over_the_whole_stop_on_a_road_that_tightens():
    """The deceleration the planner is told full braking gives (Supervisor._braking_ahead) is
    what the brake request (the cornering limit at each point's curvature) gives at every
    point of the stop it implies: on a straight that tightens into a 300 m bend within the
    braking distance it is the bend's (6.33 m/s^2 at 90 km/h on mu 0.9), not the straight's
    mu g; a car that brakes less than that anyway (6 m/s^2) keeps its own."""
    from types import SimpleNamespace

    import numpy as np

    from swerve.planning import PlannerConfig
    from swerve.road import ReferencePath
    from swerve.sim.supervisor import Supervisor
    from swerve.vehicle import COMPACT_SEDAN
    from swerve.vehicle.actuator import BrakeParams

    v, mu = 25.0, 0.9
    cfg = PlannerConfig(mu=mu, T_min=1.25, T_r=0.2)
    bend = ReferencePath.from_curvature([0.0, 20.0, 35.0, 400.0],
                                        [0.0, 0.0, 1.0 / 300.0, 1.0 / 300.0])
    for road, a_car, lowered in ((bend, np.inf, True), (bend, 6.0, False),
                                 (ReferencePath.straight(400.0), np.inf, False)):
        sup = SimpleNamespace(vehicle=COMPACT_SEDAN, config=cfg, road=road, a_brake_car=a_car)
        a = Supervisor._braking_ahead(sup, v, 0.0, 0.0)
        here = min(BrakeParams.cornering_limit(v, 0.0, mu, COMPACT_SEDAN), a_car)
        xs = np.linspace(0.0, cfg.brake.stopping_distance(v, a), 400)
        limits = [min(BrakeParams.cornering_limit(v, k, mu, COMPACT_SEDAN), a_car)
                  for k in road.curvature(xs)]
        assert a <= min(limits) + 1e-12  # held at every point of the stop
        if lowered:
            assert a < here - 2.0  # the bend ahead takes grip the straight here does not
            assert a == pytest.approx(min(limits), rel=1e-9)  # and no more than the bend's
        else:
            assert a == here  # nothing ahead brakes less than here (or the car's own limit)
