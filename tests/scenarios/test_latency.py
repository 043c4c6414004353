"""An honest loop: a plan takes effect after the planner latency, and the planner starts from
the measured state (issue: the clearance swerve promises is the clearance the car gets)."""

import dataclasses

import numpy as np
import pytest

from swerve.experiments.run import case_from_scenario, run_case
from swerve.scenarios.schema import Scenario


def _case(**planner):
    return case_from_scenario(Scenario.from_dict({
        "scenario": {"name": "latency", "duration_s": 3.0}, "planner": planner,
        "obstacle": [{"x_m": 40.0}]}))


def _run(case):
    return run_case(case, oracles=False)


@pytest.mark.parametrize("latency_ms, steps", [(None, 1), (0.0, 0), (15.0, 2), (50.0, 5)])
def test_a_plan_takes_effect_after_the_latency(latency_ms, steps):
    """Rounded up to the 10 ms control step; the controller's reference changes then."""
    run = _run(_case(**({} if latency_ms is None else {"latency_ms": latency_ms})))
    ev = run.events[0]
    assert ev.t_effect - ev.t == pytest.approx(0.01 * steps)
    assert run.summary["planner_latency_ms"] == pytest.approx(10.0 * steps)
    t, k_ref = run.sim.t, run.sim.arrays["kappa_ref"]
    # the plan's curvature differs from lane keeping only after its preview prefix T_r; before
    # the reference switch the controller still previews the straight lane
    first_change = t[np.flatnonzero(np.abs(k_ref) > 1e-6)[0]]
    assert first_change >= ev.t_effect - 1e-9


def test_a_late_plan_costs_room_not_clearance():
    """The planner knows its latency: the manoeuvre starts later, so the last points move out
    by what the car covers meanwhile (v x latency; the last point to steer within its 2 cm
    bisection and the margin of a different manoeuvre), and the clearance is still kept."""
    on_time = _run(_case(latency_ms=0.0)).summary
    late = _run(_case(latency_ms=300.0)).summary
    assert on_time["outcome"] == late["outcome"] == "avoided"
    v = 25.0
    assert late["last_point_to_brake_m"] - on_time["last_point_to_brake_m"] == pytest.approx(
        v * 0.3, abs=1e-6)
    assert late["last_point_to_steer_m"] - on_time["last_point_to_steer_m"] >= v * 0.3 - 0.02
    for s in (on_time, late):
        assert s["min_clearance_m"] >= 0.3 - 0.01


def test_a_plan_slower_than_the_latency_is_a_warning():
    s = _run(_case(latency_ms=0.0)).summary  # no compute time fits in 0 ms
    assert s["warnings"] and "latency_ms" in s["warnings"][0]
    assert _run(_case(latency_ms=1000.0)).summary["warnings"] == []


def test_the_first_plan_starts_from_the_measured_state():
    """The car starts 0.05 rad off the lane heading: the first plan starts from that heading,
    not from the lane-keeping reference's 0."""
    case = dataclasses.replace(_case(), heading_offset=0.05)
    ego = _run(case).events[0].ego
    assert ego.psi == pytest.approx(0.05, abs=1e-3)
    assert ego.y == pytest.approx(0.0, abs=0.02)  # the footprint centre, on the lane centre
    straight = _run(_case()).events[0].ego
    assert straight.psi == pytest.approx(0.0, abs=1e-6)


def test_the_last_points_hold_the_latency():
    """A plan that takes effect 0.3 s later starts its manoeuvre 0.3 s later: the last point to
    steer moves out by v x 0.3 s (to the 2 cm of its bisection), and so does the one to brake."""
    from swerve.planning import EgoState, Obstacle, PlannerConfig, RoadLimits, plan

    ego, road = EgoState(v=25.0), RoadLimits(left=5.25, right=-1.75)
    obs = [Obstacle(s=60.0, y=0.0, length=4.5, width=1.8)]
    base = PlannerConfig(mu=0.9, T_min=1.25, T_r=0.2)
    late = dataclasses.replace(base, latency_s=0.3)
    assert late.t_start == pytest.approx(0.5)
    a, b = plan(ego, road, obs, base), plan(ego, road, obs, late)
    assert b.last_point_to_steer_m - a.last_point_to_steer_m == pytest.approx(25.0 * 0.3,
                                                                                abs=0.05)
    assert b.maneuver.t0 == pytest.approx(0.5)
    # a Brake takes effect as late: its last point moves out by the closing speed x 0.3 s
    assert b.last_point_to_brake_m - a.last_point_to_brake_m == pytest.approx(25.0 * 0.3,
                                                                                rel=1e-6)
