"""The predicted tracking error (the design's linear closed loop) against the executed one.

In the tyres' linear range (planned peak lateral acceleration at most 35 % of mu g) the
nonlinear single-track plant is its tangent model, so the prediction must be the executed
peak error within 10 %; the cases are single swerves that stay within the steering rate.
"""

import pytest

from swerve.control.design.tracking import TrackingPredictor
from swerve.experiments.run import case_from_scenario, run_case
from swerve.planning import Avoid
from swerve.scenarios.schema import Scenario
from swerve.units import G


def _swerve(kmh: float, gap: float, mu: float, controller: str = "cpc"):
    # the paper's planner (no tracking margin): the cases are chosen in the linear range
    sc = Scenario.from_dict({"scenario": {"name": "p", "duration_s": 8.0},
                             "road": {"friction": mu}, "ego": {"speed_kmh": kmh},
                             "planner": {"error_aware": False},
                             "controller": {"name": controller}, "obstacle": [{"x_m": gap}]})
    return run_case(case_from_scenario(sc), oracles=False)


@pytest.mark.parametrize("kmh, gap, mu", [(70, 70, 0.5), (90, 70, 0.9), (110, 70, 0.9),
                                          (130, 70, 0.9)])
def test_linear_range_prediction_is_the_executed_error(kmh, gap, mu):
    """The CPC in a whole run (the default tracker's errors here are millimetres, where the
    reference's spline through the plan's knots differs from the plan by as much: it is checked
    on the planned manoeuvre itself, ``test_default_tracker_prediction_on_random_manoeuvres``)."""
    run = _swerve(kmh, gap, mu)
    s = run.summary
    (ev,) = [e for e in run.events if isinstance(e.verdict, Avoid)]
    path = ev.verdict.path
    p = TrackingPredictor(run.tracker_design, ev.ego.v)
    ts, _ = p.linear_error(path)
    u = ev.ego.v ** 2 * max(abs(float(r)) for r in path.rho(ts)) / (mu * G)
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
    nominal = TrackingPredictor(run.tracker_design, ev.ego.v)
    robust = TrackingPredictor(run.tracker_design, ev.ego.v, robust=True)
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
    p = TrackingPredictor(run.tracker_design, ev.ego.v)
    ts, _ = p.linear_error(path)
    u = ev.ego.v ** 2 * max(abs(float(r)) for r in path.rho(ts)) / (mu * G)
    assert u <= 0.35 and run.summary["steer_limited_s"] == 0.0
    a = run.sim.arrays
    executed = float(np.max(bumper_excursion(a["e_cg"], a["dpsi"], run.design.vehicle)))
    assert p.footprint_error(path) == pytest.approx(executed, rel=0.10, abs=0.003)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("controller", ["lqr-preview", "cpc"])
def test_prediction_is_the_executed_error_on_random_manoeuvres(controller, seed):
    """Random lane shifts (speed, period, shift, peak lateral acceleration 0.05-0.15 mu g: the
    tyres' linear range) flown on the nonlinear single-track plant from a straight lead-in: the
    predicted peak error and footprint excursion are the executed ones within 10 %. (Above it
    the tyres' own curvature changes the LQ preview law's millimetre errors by more than that,
    in the safe direction: executed / predicted 0.98, 0.92, 0.81 at 0.1, 0.2, 0.3 mu g, 2.5 m
    at 34.6 m/s; the near-limit excess of the margin is the stated correction above.)"""
    import numpy as np

    from swerve.control.design import design_cpc
    from swerve.control.design.tracking import bumper_excursion
    from swerve.control.trackers import tracker, tracker_design
    from swerve.planning.maneuver import solve_maneuver
    from swerve.sim import simulate
    from swerve.sim.ceiling import LEAD_M, _reference
    from swerve.vehicle import COMPACT_SEDAN, ActuatorParams, make_plant

    rng = np.random.default_rng(seed)
    v = rng.uniform(12.0, 36.0)
    mu = rng.choice([0.5, 0.9])
    act = ActuatorParams()
    d = tracker_design(controller, design_cpc(COMPACT_SEDAN, act, v, mu))
    u = rng.uniform(0.05, 0.15)
    man = solve_maneuver(v, rng.uniform(1.0, 1.2) * d.T_min, rng.uniform(1.0, 3.5),
                         u * mu * G / v**2)
    assert man is not None
    pred = TrackingPredictor(d, v)
    # the prediction from rest at the start of the lead-in, as the car flies it (the LQ
    # preview law sees the manoeuvre coming through its window)
    planned = _AfterLeadIn(man.path, LEAD_M / v)
    _, e = pred.linear_error(planned)
    res = simulate(make_plant("single-track", COMPACT_SEDAN, act, mu=mu), tracker(controller, d),
                   _reference(man, COMPACT_SEDAN), duration=LEAD_M / v + man.path.t_finish + 3.0,
                   v0=v, lateral_offset=0.0, stop_at_standstill=False)
    a = res.arrays
    assert res.success and not np.any(a["steer_limited"] > 0.5)
    assert float(np.max(np.abs(a["e_cg"]))) == pytest.approx(float(np.max(np.abs(e))), rel=0.10)
    executed = float(np.max(bumper_excursion(a["e_cg"], a["dpsi"], COMPACT_SEDAN)))
    assert pred.footprint_error(planned) == pytest.approx(executed, rel=0.10)


class _AfterLeadIn:
    """A planner path's curvature ``t_lead`` later, straight before (what the predictor reads)."""

    def __init__(self, path, t_lead: float) -> None:
        self.path, self.t_lead = path, t_lead
        self.t_finish = path.t_finish + t_lead

    def rho(self, t):
        import numpy as np

        t = np.asarray(t, dtype=float)
        return np.where(t < self.t_lead, 0.0, self.path.rho(np.maximum(t - self.t_lead, 0.0)))
