"""Planner benchmark: a pytest-benchmark case and the bench_plan entry point."""

import pytest

from swerve.bench.plan import bench_plan, threat_scenarios
from swerve.planning import plan
from swerve.planning.verdict import Avoid, Brake, NoThreat

SCENARIOS = threat_scenarios(300, seed=1)


def test_scenarios_are_all_threats():
    assert all(not isinstance(plan(*sc), NoThreat) for sc in SCENARIOS)


def test_bench_plan_keys():
    r = bench_plan(n=200, seed=2, passes=2)
    assert set(r) == {"plans", "median_us", "p99_us", "max_us", "batch_plans_per_s", "passes"}
    assert r["plans"] == 200 and r["batch_plans_per_s"] is None and r["passes"] == 2
    assert 0 < r["median_us"] <= r["p99_us"] <= r["max_us"]
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="passes"):
            bench_plan(n=100, passes=bad)


def test_plan_benchmark(benchmark):
    """Full plans (detection to chosen manoeuvre, Algorithm 1 with the default steps)."""
    state = {"i": 0}

    def one():
        sc = SCENARIOS[state["i"] % len(SCENARIOS)]
        state["i"] += 1
        return plan(*sc)

    v = benchmark(one)  # the last call's verdict (the one run when benchmarks are disabled)
    assert state["i"] >= 1
    sc = SCENARIOS[(state["i"] - 1) % len(SCENARIOS)]
    assert isinstance(v, Avoid | Brake), v  # a threat: a chosen manoeuvre, not NoThreat
    again = plan(*sc)  # the plan of that scenario, the same manoeuvre
    assert type(again) is type(v) and again.ttc_s == v.ttc_s and again.critical == v.critical
    if isinstance(v, Avoid):
        assert again.side == v.side and again.maneuver.T_c == v.maneuver.T_c
