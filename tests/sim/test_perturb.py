"""Perturbations: the car, its sensors and the tracks differ from what the design assumed."""

import pytest

from swerve.control.design import design_cpc
from swerve.errors import ScenarioError
from swerve.experiments.campaign import Campaign
from swerve.experiments.run import run_case
from swerve.report.campaign_plots import guarantees
from swerve.scenarios.builtin import load_case
from swerve.sim.perturb import Perturbation
from swerve.vehicle import COMPACT_SEDAN, ActuatorParams


@pytest.fixture(scope="module")
def case():
    return load_case("paper-scenario-2")


def _run(case, **kw):
    return run_case(case, oracles=False, **kw)


def test_no_perturbation_is_the_plain_run(case):
    a, b = _run(case), _run(case, perturb=Perturbation())
    for k in ("min_clearance_m", "max_tracking_error_m", "outcome", "replans"):
        assert a.summary[k] == b.summary[k]


def test_a_gyro_bias_and_position_noise_reach_the_controller(case):
    case = case.with_controller("cpc")  # the CPC's yaw loop turns a bias into a transient
    plain = _run(case).summary["max_tracking_error_m"]
    biased = _run(case, perturb=Perturbation(gyro_bias=0.01)).summary["max_tracking_error_m"]
    noisy = _run(case, perturb=Perturbation(position_noise=0.05, seed=3))
    assert biased > plain + 0.05
    again = _run(case, perturb=Perturbation(position_noise=0.05, seed=3))
    assert noisy.summary["max_tracking_error_m"] == again.summary["max_tracking_error_m"]


def test_the_car_s_actuator_differs_the_design_s_does_not(case):
    slow = _run(case, perturb=Perturbation(actuator=ActuatorParams(delay_s=0.16)))
    assert slow.design.actuator == ActuatorParams(delay_s=0.06)
    assert slow.summary["max_tracking_error_m"] > _run(case).summary["max_tracking_error_m"]


def test_a_flickering_track_re_plans(case):
    """Dropped reports make the obstacle 'new' when it reappears: the planner re-plans (its
    Replanner keeps a still-clear reference), and the verdict stays the same side."""
    r = _run(case, perturb=Perturbation(track_dropout=0.3, track_jitter=0.05, seed=1))
    assert r.summary["outcome"] == "avoided" and r.summary["side"] == "left"
    assert len(r.events) >= len(_run(case).events)


def test_design_for_another_friction_is_what_the_planner_assumes(case):
    d = design_cpc(COMPACT_SEDAN, ActuatorParams(), case.v0, 0.6)
    r = _run(case, design=d, perturb=Perturbation())
    assert r.planning.config.mu == 0.6 and r.design.mu == 0.6
    with pytest.raises(ValueError, match="design is for"):
        _run(case, design=d)  # a mismatch only as a stated perturbation


@pytest.mark.parametrize("kw, key", [({"stiffness_scale": 0.0}, "stiffness_scale"),
                                     ({"track_dropout": 1.5}, "track_dropout"),
                                     ({"position_noise": -1.0}, "position_noise_m")])
def test_bad_perturbations_name_the_field(kw, key):
    with pytest.raises(ScenarioError, match=key):
        Perturbation(**kw)


def test_guarantees_table():
    camp = Campaign(scenario="paper-scenario-1", plant=None,
                    axes={"actuator_delay_s": (0.06, 0.16)})
    rows = [{"actuator_delay_s": 0.06, "outcome": "avoided", "verdict": "avoid",
             "min_clearance_m": 0.35},
            {"actuator_delay_s": 0.16, "outcome": "collision", "verdict": "avoid",
             "min_clearance_m": 0.0},
            {"actuator_delay_s": 0.16, "outcome": "avoided", "verdict": "avoid",
             "min_clearance_m": 0.2}]
    g = guarantees(rows, camp, 0.3)
    assert [(r["value"], r["points"], r["avoid_ended_in_collision"], r["avoided_below_y_safe"],
             r["holds"]) for r in g] == [(0.06, 1, 0, 0, True), (0.16, 2, 1, 1, False)]
