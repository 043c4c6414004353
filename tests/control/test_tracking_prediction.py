"""The predicted tracking error (the design's linear closed loop) against the executed one.

In the tyres' linear range (planned peak lateral acceleration at most 35 % of mu g) the
nonlinear single-track plant is its tangent model, so the prediction must be the executed
peak error within 10 %; the cases are single swerves that stay within the steering rate.
"""

import pytest

from swerve.control.design.tracking import TrackingPredictor
from swerve.planning import Avoid
from swerve.scenarios.run import case_from_scenario, run_case
from swerve.scenarios.schema import Scenario


def _swerve(kmh: float, gap: float, mu: float):
    # the paper's planner (no tracking margin): the cases are chosen in the linear range
    sc = Scenario.from_dict({"scenario": {"name": "p", "duration_s": 8.0},
                             "road": {"friction": mu}, "ego": {"speed_kmh": kmh},
                             "planner": {"error_aware": False}, "obstacle": [{"x_m": gap}]})
    return run_case(case_from_scenario(sc), oracles=False)


@pytest.mark.parametrize("kmh, gap, mu", [(70, 70, 0.5), (90, 70, 0.9), (110, 70, 0.9),
                                          (130, 70, 0.9)])
def test_linear_range_prediction_is_the_executed_error(kmh, gap, mu):
    run = _swerve(kmh, gap, mu)
    s = run.summary
    (ev,) = [e for e in run.events if isinstance(e.verdict, Avoid)]
    path = ev.verdict.path
    p = TrackingPredictor(run.design, ev.ego.v)
    ts, _ = p.linear_error(path)
    u = ev.ego.v ** 2 * max(abs(float(r)) for r in path.rho(ts)) / (mu * 9.81)
    assert u <= 0.35 and s["steer_limited_s"] == 0.0 and s["outcome"] == "avoided"
    assert s["predicted_tracking_error_m"] == pytest.approx(p.peak_error(path))
    assert s["predicted_tracking_error_m"] == pytest.approx(s["max_tracking_error_m"], rel=0.10)


def test_no_plan_no_prediction():
    sc = Scenario.from_dict({"scenario": {"name": "p", "duration_s": 2.0},
                             "obstacle": [{"x_m": 30.0, "y_m": 3.5}]})
    s = run_case(case_from_scenario(sc), oracles=False).summary
    assert s["outcome"] == "no_threat" and s["predicted_tracking_error_m"] is None


def _plain(kmh: float, gap: float, mu: float, plant: str):
    sc = Scenario.from_dict({"scenario": {"name": "p", "duration_s": 8.0},
                             "road": {"friction": mu}, "ego": {"speed_kmh": kmh},
                             "planner": {"error_aware": False}, "plant": {"model": plant},
                             "obstacle": [{"x_m": gap}]})
    return run_case(case_from_scenario(sc), oracles=False)


@pytest.mark.parametrize("kmh, gap, mu", [(90, 60, 0.5), (110, 60, 0.9)])
def test_robust_margin_covers_another_car_on_the_road(kmh, gap, mu):
    """The CommonRoad MB car has its own tyres (21.9 /rad of load on both axles: 1.6 and 0.87
    times the design's stiffness): the nominal prediction misses by 2-3 times, the margin's
    envelope over the tyre range covers the executed error."""
    from swerve.control.design.tracking import CORNERING_COEFF

    assert CORNERING_COEFF[0] <= 21.9 <= CORNERING_COEFF[1]
    run = _plain(kmh, gap, mu, "commonroad-mb")
    s = run.summary
    (ev,) = [e for e in run.events if isinstance(e.verdict, Avoid)]
    nominal = TrackingPredictor(run.design, ev.ego.v)
    robust = TrackingPredictor(run.design, ev.ego.v, robust=True)
    assert s["outcome"] == "avoided"
    assert nominal.peak_error(ev.verdict.path) < 0.6 * s["max_tracking_error_m"]
    assert robust.footprint_error(ev.verdict.path) >= s["max_tracking_error_m"]
    assert robust.footprint_error(ev.verdict.path) >= nominal.footprint_error(ev.verdict.path)


@pytest.mark.parametrize("kmh, gap, mu", [(30, 25, 0.9), (40, 40, 0.9), (50, 50, 0.9),
                                          (70, 70, 0.5), (130, 70, 0.9)])
def test_footprint_prediction_is_the_executed_footprint_excursion(kmh, gap, mu):
    """The footprint's predicted excursion from the planned one (the front and rear bumpers' lateral
    offsets e_cg + l dpsi and e_cg - l' dpsi, dpsi the body's yaw error from the path heading)
    is the executed one in the linear range within 10 % or 3 mm (the CoG part alone misses by
    up to 2.5 mm at 50 km/h). At low speed the body's side slip is most of dpsi: the planned
    footprint is aligned with the path, the car's body is turned from its course by its slip
    (1.7 deg at 30 km/h here). Predicting the course error instead left DEU_Test-1_1_T-1's car
    2.6 cm off the road with a margin that promised it on.
    """
    import numpy as np

    from swerve.control.design.tracking import bumper_excursion

    run = _swerve(kmh, gap, mu)
    (ev,) = [e for e in run.events if isinstance(e.verdict, Avoid)]
    path = ev.verdict.path
    p = TrackingPredictor(run.design, ev.ego.v)
    ts, _ = p.linear_error(path)
    u = ev.ego.v ** 2 * max(abs(float(r)) for r in path.rho(ts)) / (mu * 9.81)
    assert u <= 0.35 and run.summary["steer_limited_s"] == 0.0
    a = run.sim.arrays
    executed = float(np.max(bumper_excursion(a["e_cg"], a["dpsi"], run.design.vehicle)))
    assert p.footprint_error(path) == pytest.approx(executed, rel=0.10, abs=0.003)
