"""The steering rate as a planning constraint: PlannerConfig.rho_rate_max (the issue of
``swerve sweep``'s low-speed swerves) and the design's curvature-rate limit behind it."""

import dataclasses
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swerve.control.design import design_cpc
from swerve.control.design.steering import (
    STEER_RATE_USE,
    curvature_rate_limit,
    steer_rate_per_curvature_rate,
)
from swerve.errors import PlanningError
from swerve.planning import Avoid, Brake, EgoState, Obstacle, PlannerConfig, RoadLimits, plan
from swerve.vehicle import COMPACT_SEDAN, ActuatorParams
from swerve.vehicle.linear import yaw_rate_gain

ROAD = RoadLimits(left=5.25, right=-1.75)
V50 = 50.0 / 3.6


@pytest.fixture(scope="module")
def d50():
    return design_cpc(COMPACT_SEDAN, ActuatorParams(), v=V50, mu=0.9)


def test_steer_rate_per_curvature_rate_is_the_steady_steer_plus_overshoot(d50):
    k = steer_rate_per_curvature_rate(d50)
    steady = V50 / yaw_rate_gain(COMPACT_SEDAN, V50, 0.9)  # L + K_us v^2 [rad per 1/m]
    assert k > steady  # the lightly damped actuator overshoots on a curvature-rate step
    assert curvature_rate_limit(d50) == pytest.approx(
        STEER_RATE_USE * COMPACT_SEDAN.max_steer_rate / k)


def test_the_predicted_steering_rate_is_the_closed_loops(d50):
    """A curvature ramp (0.004 1/(m s) for 1 s, 0.08 g at the end: the linear range) tracked by
    the CPC on the nonlinear plant: the peak road-wheel rate is the prediction's, to the 5 %
    the left-out lateral loop may add (measured 1.6 %)."""
    from swerve.control.cpc import CurvaturePreviewController
    from swerve.road import ReferencePath
    from swerve.sim import simulate
    from swerve.vehicle import make_plant

    rate, s1 = 0.004, 60.0
    path = ReferencePath.from_curvature([0.0, s1, s1 + V50, 400.0], [0.0, 0.0, rate, rate])
    res = simulate(make_plant("single-track", COMPACT_SEDAN, mu=0.9),
                   CurvaturePreviewController.from_design(d50), path, duration=12.0, v0=V50)
    peak = float(max(abs(res.arrays["delta_rate"])))
    assert peak == pytest.approx(steer_rate_per_curvature_rate(d50) * rate, rel=0.05)


def test_a_steerable_quickest_swerve_is_slower_and_needs_more_room(d50):
    cfg = PlannerConfig(mu=0.9, T_min=d50.T_min, T_r=d50.T_r)
    lim = curvature_rate_limit(d50)
    ego = EgoState(v=V50)
    o = [Obstacle(s=20.0, y=0.0, length=4.5, width=1.8)]
    free = plan(ego, ROAD, o, cfg)
    bound = plan(ego, ROAD, o, dataclasses.replace(cfg, rho_rate_max=lim))
    assert isinstance(free, Avoid) and isinstance(bound, Avoid)
    assert free.maneuver.rho_rate_peak > lim  # the paper's planner asks for more
    assert bound.maneuver.rho_rate_peak <= lim * (1 + 1e-9)
    assert bound.maneuver.T_c > free.maneuver.T_c
    lps = bound.last_point_to_steer_m
    assert lps > free.last_point_to_steer_m
    # and the last point to steer still splits Avoid from Brake under the bound
    cb = dataclasses.replace(cfg, rho_rate_max=lim)
    far = plan(ego, ROAD, [dataclasses.replace(o[0], s=lps + 0.05)], cb)
    near = plan(ego, ROAD, [dataclasses.replace(o[0], s=lps - 0.05)], cb)
    assert isinstance(far, Avoid) and isinstance(near, Brake)


def test_an_unreachable_rate_is_a_brake_not_an_error():
    cfg = PlannerConfig(mu=0.9, T_min=1.0, T_r=0.2, rho_rate_max=1e-9)
    v = plan(EgoState(v=20.0), ROAD, [Obstacle(s=30.0, y=0.0, length=4.5, width=1.8)], cfg)
    assert isinstance(v, Brake)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, "fast", True])
def test_bad_rate_names_the_field(bad):
    with pytest.raises(PlanningError, match="config.rho_rate_max"):
        PlannerConfig(mu=0.9, T_min=1.0, T_r=0.2, rho_rate_max=bad)


@settings(max_examples=300, deadline=None)
@given(v=st.floats(8.0, 40.0), gap=st.floats(5.0, 80.0), y=st.floats(-1.0, 1.0),
       rate=st.floats(0.02, 1.0), T_min=st.floats(0.6, 2.5), vx=st.floats(0.0, 0.6))
def test_every_avoid_keeps_its_curvature_rate(v, gap, y, rate, T_min, vx):
    cfg = PlannerConfig(mu=0.9, T_min=T_min, T_r=0.2, rho_rate_max=rate)
    o = [Obstacle(s=gap, y=y, length=4.5, width=1.8, v_x=vx * v)]
    res = plan(EgoState(v=v), ROAD, o, cfg)
    if isinstance(res, Avoid):
        assert res.maneuver.rho_rate_peak <= rate * (1 + 1e-9)
        assert res.maneuver.T_c >= T_min - 1e-12
        alt = res.alternative
        if alt is not None:
            assert alt.rho_rate_peak <= rate * (1 + 1e-9)
