"""The planner's lateral-acceleration ceiling: where the CPC on the car is validated to track.

The quickest manoeuvre at the ceiling is flown in closed loop on the car as simulated and must
stray from its plan no more than the error-aware margin promises, without the steering at its
rate limit or a slide; above the ceiling it does not. The built-in plant (the design's own
car) validates the paper's 0.94 mu g; the CommonRoad MB car at mu 0.5 slides below it.
"""

import json

import pytest
from typer.testing import CliRunner

from swerve.cli import app
from swerve.control.design import design_cpc
from swerve.experiments.run import case_from_scenario, run_case
from swerve.scenarios.schema import Scenario, ScenarioError
from swerve.sim.ceiling import U_MAX, U_TOL, trial, validated_ceiling
from swerve.units import G
from swerve.vehicle import COMPACT_SEDAN, ActuatorParams


def _design(kmh, mu):
    return design_cpc(COMPACT_SEDAN, ActuatorParams(), kmh / 3.6, mu)


@pytest.mark.parametrize("kmh, mu", [(90.0, 0.9), (30.0, 0.9), (70.0, 0.3)])
def test_the_design_s_own_car_is_validated_at_the_paper_s_budget(kmh, mu):
    """At 30 km/h the car slips 5 deg kinematically at the peak: that is not a slide."""
    c = validated_ceiling(_design(kmh, mu))
    assert c.u == U_MAX and len(c.trials) == 1
    t = c.trials[0]
    assert t.ok and t.executed_m <= t.promised_m and not t.steer_limited


def test_the_mb_car_at_low_friction_gets_a_lower_ceiling():
    """At 90 km/h on mu 0.5 the MB car slides in the quickest swerve at 0.94 mu g: the ceiling
    is where it still tracks as promised, and just above it it does not (bisection to U_TOL)."""
    d = _design(90.0, 0.5)
    c = validated_ceiling(d, "commonroad-mb")
    assert 0.5 < c.u < U_MAX
    assert not c.trials[0].ok  # at U_MAX
    above = min((t for t in c.trials if not t.ok), key=lambda t: t.u)
    assert above.u - c.u <= U_TOL + 1e-9
    at = trial(d, c.u, plant="commonroad-mb")
    assert at.ok and at.executed_m <= at.promised_m + 0.005


def test_a_run_plans_within_its_car_s_ceiling():
    """swerve run plans with the ceiling of its own plant (summary accel_ceiling), and the
    swerve it flies does not slide."""
    sc = Scenario.from_dict({"scenario": {"name": "mb-low-mu", "duration_s": 6.0},
                             "road": {"friction": 0.5}, "obstacle": [{"x_m": 60.0}],
                             "controller": {"name": "cpc"},
                             "plant": {"model": "commonroad-mb"}})
    s = run_case(case_from_scenario(sc), oracles=False).summary
    assert s["accel_ceiling"] < U_MAX
    assert s["accel_ceiling_validated"]["plant"] == "commonroad-mb"
    assert s["peak_lateral_accel_g"] <= s["accel_ceiling"] * 0.5 + 0.02
    assert s["peak_sideslip_deg"] < 10.0
    # a bend within the default budget (the scenario loads) but beyond this car's ceiling: the
    # run is refused before it starts, naming the plant (it used to stop at the first plan)
    k = 0.5 * (s["accel_ceiling"] + U_MAX) * 0.5 * G / 25.0 ** 2
    bend = Scenario.from_dict({"scenario": {"name": "mb-low-mu-bend", "duration_s": 6.0},
                               "road": {"friction": 0.5, "curvature_1pm": k},
                               "obstacle": [{"x_m": 60.0}], "controller": {"name": "cpc"},
                               "plant": {"model": "commonroad-mb"}})
    with pytest.raises(ScenarioError, match="validated for the tracker on the commonroad-mb"):
        run_case(case_from_scenario(bend), oracles=False)
    paper = Scenario.from_dict({"scenario": {"name": "paper-planner", "duration_s": 2.0},
                                "planner": {"error_aware": False},
                                "obstacle": [{"x_m": 60.0}]})
    sp = run_case(case_from_scenario(paper), oracles=False).summary
    assert sp["accel_ceiling"] == U_MAX and sp["accel_ceiling_validated"] is None


def test_swerve_design_states_the_ceiling():
    res = CliRunner().invoke(app, ["design", "--json"])
    assert res.exit_code == 0, res.output
    c = json.loads(res.output)["planner_ceiling"]
    assert c["accel_ceiling"] == U_MAX and c["plant"] == "single-track"
    assert c["g"] == pytest.approx(U_MAX * 0.9)
    assert "validated on the single-track plant" in c["text"]
    bad = CliRunner().invoke(app, ["design", "--plant", "bicycle"])
    assert bad.exit_code == 2 and "--plant" in bad.output


def test_where_the_margin_itself_misses_the_ceiling_says_so():
    """At 8 km/h the quickest lane shift (T_min 14 s, far below any cap) strays more than the
    linear margin promises whatever the ceiling: lowering it would change nothing, so the
    ceiling stays at the paper's budget, ``holds`` is False, and a run warns."""
    c = validated_ceiling(_design(8.0, 0.9))
    assert c.u == U_MAX and not c.holds
    assert all(not t.ok for t in c.trials) and "NOT validated" in c.describe(0.9)
    sc = Scenario.from_dict({"scenario": {"name": "slow", "duration_s": 3.0},
                             "ego": {"speed_kmh": 8.0}, "controller": {"name": "cpc"},
                             "obstacle": [{"x_m": 30.0}]})
    s = run_case(case_from_scenario(sc), oracles=False).summary
    assert s["accel_ceiling_validated"]["holds"] is False
    assert any("not validated" in w for w in s["warnings"])
