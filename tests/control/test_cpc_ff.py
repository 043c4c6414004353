"""``cpc-ff``: the CPC around the model-inversion feedforward, and choosing the tracker.

On the default plant the feedforward inverts the very model the plant integrates, so in the
tyres' linear range the executed error is only what the control step and the small-angle
terms leave: a tenth of the CPC's on the same plan, and at most 1 cm (the CPC's own loop
leaves 1-3 cm on these swerves).
"""

import math

import numpy as np
import pytest

from swerve.control.design import design_cpc
from swerve.control.inverse import inverse_table, model_params
from swerve.control.trackers import DEFAULT_TRACKER, TRACKERS, tracker
from swerve.errors import ParameterError
from swerve.experiments.run import case_from_scenario, run_case
from swerve.road.path import ReferencePath
from swerve.scenarios.schema import ControllerTable, Scenario
from swerve.units import G
from swerve.vehicle.actuator import ActuatorParams
from swerve.vehicle.params import get_preset


def _case(kmh: float, gap: float, mu: float, controller: str | None = None):
    d = {"scenario": {"name": "p", "duration_s": 8.0}, "road": {"friction": mu},
         "ego": {"speed_kmh": kmh}, "obstacle": [{"x_m": gap}]}
    if controller is not None:
        d["controller"] = {"name": controller}
    return case_from_scenario(Scenario.from_dict(d))


@pytest.mark.parametrize("kmh, gap, mu", [(70, 60, 0.5), (130, 80, 0.9)])
def test_feedforward_tracks_the_linear_range_to_a_centimetre(kmh, gap, mu):
    ff = run_case(_case(kmh, gap, mu, "cpc-ff"), oracles=False).summary
    cpc = run_case(_case(kmh, gap, mu, "cpc"), oracles=False).summary
    assert ff["controller"] == "cpc-ff" and cpc["controller"] == "cpc"
    assert ff["outcome"] == cpc["outcome"] == "avoided"
    assert ff["peak_lateral_accel_g"] <= 0.5 * mu  # the tyres' linear range
    assert ff["max_tracking_error_m"] <= 0.01
    assert ff["max_tracking_error_m"] <= 0.3 * cpc["max_tracking_error_m"]


def test_steady_curve_feedforward_is_the_steady_state_steering():
    """On a constant curve from the steady state the command is constant and the model's
    yaw rate is v kappa; in the linear range the angle is L kappa + K_us v^2 kappa."""
    veh, act, mu, v, kappa = get_preset("compact-sedan"), ActuatorParams(), 0.9, 20.0, 0.002
    path = ReferencePath.from_curvature([0.0, 500.0], [kappa, kappa], ds=0.1)
    p = model_params(veh, act, mu)
    K_us = veh.mass / veh.wheelbase * (veh.l_r / (mu * veh.C_f) - veh.l_f / (mu * veh.C_r))
    beta = (veh.l_r - veh.mass * veh.l_f * v * v / (veh.wheelbase * mu * veh.C_r)) * kappa
    n = 200
    cmd, r = np.zeros(n), np.zeros(n)
    inverse_table(path.s, path.kappa, 10.0, v, 0.01, n, v * beta, v * kappa, p, act.delay_s,
                  cmd, r)
    expect = veh.wheelbase * kappa + K_us * v * v * kappa
    assert v * v * kappa / (mu * G) < 0.1
    np.testing.assert_allclose(r, v * kappa, rtol=1e-3)
    np.testing.assert_allclose(cmd, expect, rtol=0.01)


def test_tracker_names_and_the_schema_agree():
    assert DEFAULT_TRACKER in TRACKERS
    lit = ControllerTable.model_fields["name"].annotation
    assert set(TRACKERS) == {a for a in lit.__args__[0].__args__}
    d = design_cpc(get_preset("compact-sedan"), ActuatorParams(), 25.0, 0.9)
    assert tracker(None, d).name == DEFAULT_TRACKER
    assert {tracker(n, d).name for n in TRACKERS} == set(TRACKERS)
    with pytest.raises(ParameterError, match="controller must be one of"):
        tracker("lqr", d)


def test_unknown_controller_in_a_scenario_names_the_key():
    from swerve.errors import ScenarioError

    with pytest.raises(ScenarioError, match="controller.name"):
        Scenario.from_dict({"controller": {"name": "pid"}, "obstacle": [{"x_m": 30.0}]})
    with pytest.raises(ScenarioError, match="controller"):
        Scenario.from_dict({"controller": {"gain": 1.0}, "obstacle": [{"x_m": 30.0}]})


def test_walking_pace_feedforward_is_kinematic():
    veh, act = get_preset("compact-sedan"), ActuatorParams()
    kappa = 0.05
    path = ReferencePath.from_curvature([0.0, 100.0], [kappa, kappa], ds=0.1)
    n = 50
    cmd, r = np.zeros(n), np.zeros(n)
    inverse_table(path.s, path.kappa, 5.0, 1.0, 0.01, n, 0.0, 0.0, model_params(veh, act, 0.9),
                  act.delay_s, cmd, r)
    np.testing.assert_allclose(cmd, math.atan(veh.wheelbase * kappa), rtol=1e-9)
    np.testing.assert_allclose(r, kappa, rtol=1e-9)
