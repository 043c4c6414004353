"""On a curved road the lane at offset y curves kappa / (1 - kappa y): the curvature a plan
asks of the car there stays within rho_max."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from swerve.planning import Avoid, EgoState, Obstacle, PlannerConfig, RoadLimits, plan

CFG = PlannerConfig(mu=0.9, T_min=1.25, T_r=0.2)


@settings(max_examples=200, deadline=None)
@given(kappa=st.floats(-0.008, 0.008), gap=st.floats(22.0, 60.0), y_obs=st.floats(-0.5, 0.5),
       v=st.floats(15.0, 30.0))
def test_executed_curvature_at_the_offset_stays_within_rho_max(kappa, gap, y_obs, v):
    road = RoadLimits(left=5.25, right=-5.25, curvature=kappa)
    ego = EgoState(v=v, rho=kappa)
    verdict = plan(ego, road, [Obstacle(s=gap, y=y_obs, length=4.5, width=1.8)], CFG)
    if not isinstance(verdict, Avoid):
        return
    p = verdict.path
    t = np.linspace(0.0, p.t_finish, 4000)
    rel = np.asarray(p.rho(t)) - kappa
    exe = rel + kappa / (1.0 - kappa * np.asarray(p.y(t)))  # the reference swerve run builds
    assert np.max(np.abs(exe)) <= CFG.rho_max(v) * (1 + 1e-9)
