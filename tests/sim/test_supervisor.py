"""The planning layer lives in ``swerve.sim`` and the judge reads it through a typed record."""

import pytest

from swerve.experiments.run import case_from_scenario, run_case, run_scenario
from swerve.scenarios.builtin import load
from swerve.scenarios.schema import Scenario
from swerve.sim.supervisor import PlanningLog, Supervisor, planning_log


def test_the_supervisor_lives_in_the_closed_loop_floor():
    """The planning layer of a run is swerve.sim's: it reads the case (the floor below) and
    imports nothing from the experiments, the reports or the benchmarks above it (the whole
    tree's floors: tests/test_architecture.py)."""
    import ast
    import inspect

    import swerve.sim.supervisor as mod

    imported = {n.module for n in ast.walk(ast.parse(inspect.getsource(mod)))
                if isinstance(n, ast.ImportFrom) and n.module}
    above = {m for m in imported
             if m.split(".")[:2][-1] in ("experiments", "report", "bench", "cli")}
    assert not above
    assert "swerve.scenarios.case" in imported
    assert Supervisor.__module__ == "swerve.sim.supervisor"


def test_the_summary_is_the_planning_log():
    run = run_scenario(load("paper-scenario-2"))
    s, log = run.summary, run.planning
    assert isinstance(log, PlanningLog)
    assert log.steered and not log.braked and log.released_at == ()
    assert s["outcome"] == "avoided" and s["replans"] == len(log.events) - 1 == 1
    assert s["plan_latency_us"]["max"] == pytest.approx(max(log.latencies_us))
    assert s["y_safe_m"] == log.config.y_safe and s["T_min_s"] == log.config.T_min
    assert s["braking_deceleration_mps2"] == pytest.approx(log.a_brake_car)


def test_a_released_brake_is_in_the_log():
    lane = 3.5
    trucks = [{"x_m": -10.0, "y_m": y, "length_m": 40.0, "width_m": 2.5, "speed_kmh": 90.0}
              for y in (lane, -lane)]
    sc = Scenario.from_dict({"scenario": {"name": "release", "duration_s": 5.0},
                             "road": {"left_limit_m": 5.25, "right_limit_m": -5.25},
                             "obstacle": [{"x_m": 40.0, "speed_kmh": 50.0}, *trucks]})
    run = run_case(case_from_scenario(sc), oracles=False)
    log = run.planning
    assert log.braked and not log.braking and len(log.released_at) == 1
    assert run.summary["brake_released_s"] == list(log.released_at)
    assert run.summary["outcome"] == "braked"


def test_a_peer_supervisor_gives_the_same_record(scenario1_run):
    """planning_log reads any supervisor with the documented attributes (a peer's)."""
    run = scenario1_run

    class Peer:
        events, latencies, braking, first = run.events, run.latencies_us, False, run.events[0]
        config = run.planning.config

    log = planning_log(Peer())
    assert log.steered and not log.braked and log.released_at == ()
    assert log.a_brake_car is None and log.predict is None
    assert log.events == run.planning.events
