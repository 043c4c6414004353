"""From walking pace to 250 km/h: the speed floor, the steering-lock cap on rho_max, and the
side choice on curves (the lower peak of the real curvature, ego curvature included)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swerve.control.design import design_cpc
from swerve.control.design.steering import STEER_LOCK_USE, curvature_lock_limit
from swerve.planning import Avoid, Brake, EgoState, Obstacle, PlannerConfig, RoadLimits, plan
from swerve.planning import kernels as kn
from swerve.vehicle.linear import single_track_matrices

G = 9.81
CFG = PlannerConfig(mu=0.9, T_min=1.25, T_r=0.2)
ROAD = RoadLimits(left=5.25, right=-5.25)


@settings(max_examples=300, deadline=None)
@given(kappa=st.floats(-0.004, 0.004), rho_rel=st.floats(-0.5, 0.5),
       y_obs=st.floats(-0.6, 0.6), gap=st.floats(25.0, 70.0))
def test_side_with_the_lower_peak_curvature_is_chosen(kappa, rho_rel, y_obs, gap):
    # the ego car already curving (rho != kappa): its own curvature counts the same on both
    # sides, so the chosen side's peak |rho| is never above the other side's (ties go left)
    ego = EgoState(v=25.0, rho=kappa + rho_rel * CFG.rho_max(25.0))
    road = RoadLimits(left=5.25, right=-5.25, curvature=kappa)
    v = plan(ego, road, [Obstacle(s=gap, y=y_obs, length=4.5, width=1.8)], CFG)
    if not isinstance(v, Avoid) or v.alternative is None:
        return
    assert v.maneuver.rho_peak <= v.alternative.rho_peak * (1 + 1e-12)
    if v.side == "right":
        assert v.maneuver.rho_peak < v.alternative.rho_peak


def test_curving_ego_car_does_not_bias_the_side():
    # a car on a left bend (kappa > 0) holding it: the ego term |rho0| is the same for both
    # sides, so a centred obstacle on a symmetric road is decided by the manoeuvre alone
    kappa = 0.003
    ego = EgoState(v=25.0, rho=kappa)
    road = RoadLimits(left=5.25, right=-5.25, curvature=kappa)
    v = plan(ego, road, [Obstacle(s=40.0, y=0.0, length=4.5, width=1.8)], CFG)
    peaks = [c.rho_peak for c in v.candidates]
    assert v.side == ("left" if peaks[0] <= peaks[1] else "right")


@pytest.mark.parametrize("kmh", [1.8, 3.0, 4.9])
def test_below_walking_pace_the_answer_is_to_brake(kmh):
    v = plan(EgoState(v=kmh / 3.6), ROAD, [Obstacle(s=20.0, y=0.0, length=4.5, width=1.8)],
             CFG)
    assert isinstance(v, Brake)
    assert "5 km/h" in v.reason
    assert v.impact_speed_mps == 0.0  # it stops long before the obstacle
    assert v.last_point_to_steer_m is None or math.isnan(v.last_point_to_steer_m)


def test_walking_pace_swerves_when_the_lock_allows():
    ego = EgoState(v=5.0 / 3.6)
    v = plan(ego, ROAD, [Obstacle(s=20.0, y=0.0, length=4.5, width=1.8)],
             PlannerConfig(mu=0.9, T_min=20.0, T_r=0.0))
    assert isinstance(v, Avoid)


def test_rho_lock_caps_rho_max():
    lock = 0.05
    cfg = PlannerConfig(mu=0.9, T_min=2.5, T_r=0.0, rho_lock=lock)
    assert cfg.rho_max(4.0) == lock  # friction alone would allow 0.94 * 0.9 * 9.81 / 16
    assert cfg.rho_max(25.0) == pytest.approx(0.94 * 0.9 * G / 625.0)
    v = plan(EgoState(v=4.0), ROAD, [Obstacle(s=20.0, y=0.0, length=4.5, width=1.8)], cfg)
    assert v.rho_max == lock
    if isinstance(v, Avoid):
        assert v.maneuver.rho_peak <= lock * (1 + 1e-9)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, True])
def test_rho_lock_must_be_positive(bad):
    with pytest.raises(Exception, match="config.rho_lock"):
        PlannerConfig(mu=0.9, T_min=1.25, T_r=0.2, rho_lock=bad)


@pytest.mark.parametrize("kmh", [5, 10, 15, 20])
def test_low_speed_design_has_a_non_negative_preview_and_a_lock_bound(kmh):
    d = design_cpc("compact-sedan", None, v=kmh / 3.6, mu=0.9)
    assert d.T_r >= 0.0
    assert d.T_min > 0.0 and math.isfinite(d.T_min)
    lock = curvature_lock_limit(d)
    veh = d.vehicle
    # the steady-state curvature per steering angle of eq. (1) at the design's speed and mu
    A, B = single_track_matrices(veh, d.v, d.mu)
    r_per_delta = float(-(np.linalg.solve(A, B))[1, 0])
    assert lock == pytest.approx(math.tan(STEER_LOCK_USE * veh.max_steer) * r_per_delta / d.v,
                                 rel=1e-9)
    assert lock < 0.94 * 0.9 * G / d.v ** 2  # the lock binds at walking pace
    if d.T_r == 0.0:
        assert any("preview time clamped to 0" in n for n in d.notes)


def test_floor_is_walking_pace():
    assert kn.V_STEER_MIN == pytest.approx(5.0 / 3.6)
