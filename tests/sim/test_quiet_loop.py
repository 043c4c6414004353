"""The closed loop's quiet stretches run compiled (swerve.sim.quiet): the run is the Python
loop's, bit for bit, whatever the traffic, the car, its sensors and the road."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import swerve.experiments.run as R
from swerve.experiments.run import case_from_scenario, run_case
from swerve.scenarios.builtin import load
from swerve.scenarios.schema import Scenario
from swerve.sim.perturb import Perturbation

F = dict(allow_nan=False, allow_infinity=False)


def _strip(d):
    """The summary without wall times (the planner's latencies, and the warning of a plan that
    took longer to compute than the latency the run assumed: a loaded machine's)."""
    if isinstance(d, dict):
        return {k: _strip(v) for k, v in d.items() if "latency_us" not in k}
    if isinstance(d, list | tuple):
        return [_strip(v) for v in d
                if not (isinstance(v, str) and v.startswith("a plan took"))]
    return d


def _same_run(case, **kw):
    """Run the case in Python and with its quiet stretches compiled: the same run. Returns
    the share of control steps run compiled."""
    counted = []
    make = R.quiet_loop

    def counting(*a, **k):
        q = make(*a, **k)
        counted.append(q)
        return q

    py = run_case(case, oracles=False, compiled=False, **kw)
    R.quiet_loop = counting
    try:
        cc = run_case(case, oracles=False, compiled=True, **kw)
    finally:
        R.quiet_loop = make
    a, b = py.sim.arrays, cc.sim.arrays
    assert a.keys() == b.keys()
    for name in a:
        assert np.array_equal(a[name], b[name], equal_nan=True), name
    assert (py.sim.message, py.sim.success) == (cc.sim.message, cc.sim.success)
    assert _strip(py.summary) == _strip(cc.summary)
    q = counted[0] if counted else None
    return 0.0 if q is None else q.steps / max(len(a["t"]) - 1, 1)


@pytest.mark.parametrize("name,speed,gap,mu", [
    ("paper-scenario-1", 90.0, 45.0, 0.9),  # swerves
    ("paper-scenario-1", 90.0, 22.0, 0.9),  # brakes, and hits
    ("paper-scenario-1", 60.0, 30.0, 0.5),
    ("paper-scenario-2", 90.0, None, None),  # the obstacle moves: re-plans
    ("paper-fig20", 90.0, None, None),
    ("s-bend", 70.0, None, None),  # a bend: varying road curvature
])
def test_builtins_are_the_python_loops_runs(name, speed, gap, mu):
    sc = load(name)
    d = sc.model_dump(exclude_defaults=True)
    d.setdefault("ego", {})["speed_kmh"] = speed
    if gap is not None:
        d["obstacle"][0]["x_m"] = gap
    if mu is not None:
        d.setdefault("road", {})["friction"] = mu
    share = _same_run(case_from_scenario(Scenario.model_validate(d)))
    assert share > 0.5, f"only {share:.0%} of the steps ran compiled"


@st.composite
def _traffic(draw):
    """An obstacle ahead (perhaps moving, across too, perhaps seen late, perhaps changing its
    motion) and 0-3 road users in the adjacent lanes, behind, alongside or ahead."""
    speed = draw(st.floats(30.0, 130.0, **F))
    first = {"x_m": draw(st.floats(15.0, 80.0, **F)), "y_m": draw(st.floats(-0.8, 0.8, **F)),
             "speed_kmh": draw(st.sampled_from([0.0, draw(st.floats(-30.0, 60.0, **F))])),
             "lateral_speed_mps": draw(st.sampled_from([0.0, draw(st.floats(-1.5, 1.5, **F))])),
             "detected_at_s": draw(st.sampled_from([0.0, draw(st.floats(0.0, 1.0, **F))]))}
    if draw(st.booleans()):
        first["change"] = [{"at_s": draw(st.floats(0.2, 2.0, **F)),
                            "lateral_speed_mps": draw(st.floats(-1.0, 1.0, **F))}]
    obs = [first]
    for _ in range(draw(st.integers(0, 3))):
        x = draw(st.floats(-60.0, 40.0, **F))
        obs.append({"x_m": x, "y_m": draw(st.sampled_from([3.5, -3.5])),
                    "speed_kmh": max(0.0, speed + draw(st.floats(-30.0, 40.0, **F)))})
    planner = {"trigger": draw(st.sampled_from(["detection", "last-point"])),
               "error_aware": draw(st.booleans())}
    sc = Scenario.from_dict({
        "scenario": {"name": "quiet", "duration_s": draw(st.floats(3.0, 6.0, **F))},
        "road": {"friction": draw(st.floats(0.3, 1.0, **F)), "left_limit_m": 5.25,
                 "right_limit_m": -5.25},
        "ego": {"speed_kmh": speed}, "planner": planner, "obstacle": obs})
    pert = Perturbation(gyro_bias=draw(st.sampled_from([0.0, 0.01])),
                        position_noise=draw(st.sampled_from([0.0, 0.05])),
                        stiffness_scale=draw(st.sampled_from([1.0, 0.8])),
                        track_dropout=draw(st.sampled_from([0.0, 0.2])),
                        track_jitter=draw(st.sampled_from([0.0, 0.1])),
                        seed=draw(st.integers(0, 3)))
    return sc, pert


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_traffic())
def test_random_traffic_cars_and_sensors_are_the_python_loops_runs(sc_pert):
    sc, pert = sc_pert
    _same_run(case_from_scenario(sc), perturb=pert)


def test_it_stands_aside_where_it_does_not_apply():
    """Another tracker or another plant: every step in Python."""
    case = case_from_scenario(load("paper-scenario-1"))
    assert _same_run(case.with_controller("cpc")) == 0.0
    assert _same_run(case, plant="commonroad-mb") == 0.0


def test_a_flickering_tracker_runs_compiled():
    """Dropped and jittered reports (the paper's flickering tracks) change no quiet step."""
    case = case_from_scenario(load("paper-scenario-1"))
    share = _same_run(case, perturb=Perturbation(track_dropout=0.3, track_jitter=0.1, seed=2))
    assert share > 0.5, f"only {share:.0%} of the steps ran compiled"


def test_a_flickering_report_depends_on_its_time_alone():
    """The same road user at the same time flickers the same, whatever was asked before."""
    from swerve.planning import Obstacle

    f = Perturbation(track_dropout=0.3, track_jitter=0.1, seed=5).tracker()
    obs = [Obstacle(s=30.0, y=0.0, length=4.0, width=1.8, id=i) for i in range(4)]
    first = [f(obs, 0.01 * k) for k in range(50)]
    again = [f(obs, 0.01 * k) for k in range(49, -1, -1)][::-1]
    assert first == again
    kept = sum(len(r) for r in first) / (4 * 50)
    assert 0.5 < kept < 0.9  # 70 % expected: 140 of 200 reports, a binomial std of 6.5
    assert any(r and r[0].s != 30.0 for r in first)
