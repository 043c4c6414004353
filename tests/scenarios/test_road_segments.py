"""TOML roads of curvature segments joined by clothoids."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from swerve.experiments.run import ROAD_BACK, case_from_scenario, run_case
from swerve.scenarios.schema import Scenario, ScenarioError

SEGMENTS = [{"length_m": 30.0, "curvature_1pm": 0.0}, {"length_m": 200.0, "curvature_1pm": 0.004},
            {"length_m": 100.0, "curvature_1pm": -0.002}]


def _scenario(segments, clothoid=40.0, **extra):
    d = {"road": {"segment": segments, "clothoid_length_m": clothoid},
         "obstacle": [{"x_m": 60.0}], "scenario": {"duration_s": 8.0}}
    d.update(extra)
    return Scenario.from_dict(d)


def test_segments_make_the_road_with_clothoids_between():
    case = case_from_scenario(_scenario(SEGMENTS))
    road = case.road
    assert not case.constant_curvature
    k = lambda x: float(road.curvature_at(ROAD_BACK + x))  # noqa: E731 (from the bumper)
    assert k(0.0) == pytest.approx(0.0, abs=1e-9)
    assert k(100.0) == pytest.approx(0.004, abs=1e-9)
    assert k(30.0) == pytest.approx(0.002, abs=1e-4)  # half-way along the first clothoid
    assert k(20.0) == pytest.approx(0.004 * 10.0 / 40.0, abs=1e-4)  # linear in s
    assert k(400.0) == pytest.approx(-0.002, abs=1e-9)  # the last segment goes on
    assert case.limits.curvature_range == (-0.002, 0.004)
    x, y, p = road.pose_at(ROAD_BACK)
    assert (x, y, p) == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)


def test_curvature_and_segments_together_are_an_input_error():
    with pytest.raises(ScenarioError, match="not both"):
        Scenario.from_dict({"road": {"curvature_1pm": 0.001, "segment": SEGMENTS},
                            "obstacle": [{"x_m": 60.0}]})


def test_a_clothoid_longer_than_its_segments_is_an_input_error():
    with pytest.raises(ScenarioError, match="clothoid_length_m"):
        _scenario(SEGMENTS, clothoid=100.0)
    with pytest.raises(ScenarioError, match="segment"):
        Scenario.from_dict({"road": {"segment": [{"length_m": 10.0}]},
                            "obstacle": [{"x_m": 60.0}]})


def test_a_bend_beyond_the_budget_is_refused_naming_it():
    with pytest.raises(ScenarioError, match="no manoeuvre has room"):
        case_from_scenario(_scenario([{"length_m": 100.0, "curvature_1pm": 0.0},
                                      {"length_m": 100.0, "curvature_1pm": 0.02}]))


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(k=st.lists(st.floats(-0.004, 0.004), min_size=2, max_size=4),
       lengths=st.lists(st.floats(40.0, 150.0), min_size=4, max_size=4),
       gap=st.floats(35.0, 70.0))
def test_random_segment_roads_avoid_and_end_on_the_target_lane(k, lengths, gap):
    segs = [{"length_m": L, "curvature_1pm": c} for c, L in zip(k, lengths, strict=False)]
    sc = _scenario(segs, clothoid=30.0, obstacle=[{"x_m": gap}])
    run = run_case(case_from_scenario(sc), oracles=False)
    for ev in run.events:
        if ev.reference is None:
            continue
        m = ev.verdict.maneuver
        ref = ev.reference
        # the reference ends on the road's parallel at the plan's final offset (the CoG's)
        s, e = run.road.to_frenet(ref.x[-50:], ref.y[-50:])
        _, _, p_road = run.road.pose(s)
        assert np.max(np.abs(e - m.y_lim)) < 1e-3
        assert np.max(np.abs(np.remainder(ref.psi[-50:] - p_road + math.pi, 2 * math.pi)
                             - math.pi)) < 1e-3
    if run.summary["verdict"] == "avoid":
        assert run.summary["outcome"] == "avoided"
        assert run.summary["min_clearance_m"] > 0.0


@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(k=st.floats(0.003, 0.007), bend_at=st.floats(5.0, 40.0), v_kmh=st.floats(80.0, 115.0),
       gap=st.floats(22.0, 32.0))
@example(k=0.006, bend_at=15.0, v_kmh=110.0, gap=30.0)  # predicted 23.3 m/s, hit at 23.9 before
def test_a_brake_into_a_tightening_bend_hits_no_harder_than_it_predicted(k, bend_at, v_kmh, gap):
    """A car too close to steer around, at the entry of a bend: the brake is held back to the
    bend's cornering limit once the car is in it, so the Brake's predicted impact speed counts
    that in (BrakeParams.stop_limit) and the contact is no harder."""
    from swerve.sim.judge import IMPACT_TOL_MPS

    segs = [{"length_m": bend_at, "curvature_1pm": 0.0}, {"length_m": 400.0, "curvature_1pm": k}]
    try:
        case = case_from_scenario(_scenario(segs, clothoid=min(20.0, bend_at),
                                            ego={"speed_kmh": v_kmh},
                                            obstacle=[{"x_m": gap}]))
    except ScenarioError:
        assume(False)  # a bend the road model refuses at that speed
    s = run_case(case, oracles=False).summary
    assume(s["verdict"] == "brake")
    assert not any("predicted an impact" in w for w in s["warnings"])
    if s["collisions"]:
        assert s["collisions"][0]["relative_speed_mps"] <= s["impact_speed_mps"] + IMPACT_TOL_MPS
