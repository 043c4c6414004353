"""Planning on a road of varying curvature: the plan is a shift relative to the road, and its
curvature bound holds wherever in the road's curvature range the manoeuvre runs."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from swerve.planning import (
    Avoid,
    EgoState,
    Obstacle,
    PlannerConfig,
    RoadLimits,
    independent_check,
    plan,
)
from swerve.planning.types import KAPPA_Y_MAX, road_frame_violation

CFG = PlannerConfig(mu=0.9, T_min=1.25, T_r=0.2)


@settings(max_examples=300, deadline=None)
@given(k0=st.floats(-0.004, 0.004), spread=st.floats(0.0, 0.004), v=st.floats(15.0, 35.0),
       gap=st.floats(20.0, 80.0), y_obs=st.floats(-0.6, 0.6), vy=st.floats(-1.0, 1.0))
def test_every_avoid_ends_parallel_at_its_offset_and_clears(k0, spread, v, gap, y_obs, vy):
    road = RoadLimits(left=5.25, right=-5.25, curvature=k0, curvature_min=k0 - spread,
                      curvature_max=k0 + spread)
    if road_frame_violation(k0 - spread, k0 + spread, 5.25, -5.25, v, CFG.mu) is not None:
        return  # outside the stated bound: refused before planning
    ego = EgoState(v=v, rho=k0)
    obs = [Obstacle(s=gap, y=y_obs, length=4.5, width=1.8, v_y=vy)]
    verdict = plan(ego, road, obs, CFG)
    if not isinstance(verdict, Avoid):
        return
    m, p = verdict.maneuver, verdict.path
    t_end = p.t_finish + 1.0
    assert abs(p.psi(t_end)) <= 1e-9 and abs(p.y(t_end) - m.y_lim) <= 1e-9  # parallel
    c = independent_check(verdict, ego, obs, dt=0.005)
    assert not c.collision and c.min_distance >= CFG.y_safe - 0.01
    # the executed curvature (relative + the lane's at the offset) within rho_max for every
    # road curvature in the range
    t = np.linspace(0.0, p.t_finish, 3000)
    rel = np.asarray(p.rho(t)) - k0
    y = np.asarray(p.y(t))
    for k in (k0 - spread, k0 + spread):
        assert np.max(np.abs(rel + k / (1.0 - k * y))) <= CFG.rho_max(v) * (1 + 1e-9)


def test_the_bound_names_what_fails():
    assert "no manoeuvre has room" in road_frame_violation(-0.003, 0.003, 3.0, -3.0, 69.0, 0.9)
    why = road_frame_violation(-0.01, 0.0, 12.0, -2.0, 10.0, 0.9)
    assert str(KAPPA_Y_MAX) in why and "small-offset" in why
    assert road_frame_violation(-0.003, 0.003, 5.25, -1.75, 25.0, 0.9) is None


def test_curvature_range_must_hold_the_curvature():
    import pytest

    from swerve.errors import PlanningError

    with pytest.raises(PlanningError, match="curvature_min"):
        RoadLimits(left=3.0, right=-3.0, curvature=0.004, curvature_min=0.005)
