"""The collision test judges a path and its mirror image alike (left and right are one
problem, side-normalised in the planner)."""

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
from swerve.planning import kernels as kn
from swerve.planning.planner import obstacle_rows

CFG = PlannerConfig(mu=1.0, T_min=1.25, T_r=0.0)


def _mirrored(segs, rows):
    s, r = segs.copy(), rows.copy()
    for c in (kn.C_Y, kn.C_PSI, kn.C_A, kn.C_B, kn.C_C):
        s[:, c] *= -1.0
    r[:, 3] *= -1.0
    r[:, 5] *= -1.0
    return s, r


def _judged(ego, obs, segs):
    rows = obstacle_rows(obs)
    ms, mr = _mirrored(segs, rows)
    args = (ego.v, ego.length, ego.width, CFG.y_safe, CFG.station_tol)
    return (kn.check_path(segs, segs.shape[0], *args, rows, len(obs)),
            kn.check_path(ms, ms.shape[0], *args, mr, len(obs)))


def test_a_swerve_past_a_car_alongside_is_found_on_either_side():
    # found by the property test on a fresh machine: the right-side quickest swerve clears the
    # parked car on the left by 0.313 m (y_safe 0.3), which the real frame accepted and the
    # planner's side-normalised (mirrored) frame refused, so the verdict was Brake
    ego = EgoState(v=100 / 3, length=4.625, width=1.77734375)
    road = RoadLimits(left=1.0, right=-4.0)
    obs = [Obstacle(s=23.0, y=0.0, length=1.0, width=1.0),
           Obstacle(s=1.0, y=1.953125, length=1.0, width=1.48828125)]
    v = plan(ego, road, obs, CFG)
    assert isinstance(v, Avoid) and v.side == "right"
    c = independent_check(v, ego, obs, dt=0.001)
    assert not c.collision and c.min_distance >= CFG.y_safe - 0.01
    assert _judged(ego, obs, v.path.segs) == (True, True)


@settings(max_examples=300, deadline=None)
@given(gap=st.floats(15.0, 60.0), y1=st.floats(-0.8, 0.8), gap2=st.floats(-6.0, 30.0),
       y2=st.floats(-4.0, 4.0), w2=st.floats(0.5, 2.5), v=st.floats(10.0, 35.0))
def test_mirror_images_are_judged_alike(gap, y1, gap2, y2, w2, v):
    ego = EgoState(v=v)
    road = RoadLimits(left=5.25, right=-5.25)
    obs = [Obstacle(s=gap, y=y1, length=4.5, width=1.8),
           Obstacle(s=gap2, y=y2, length=4.5, width=w2)]
    if any(abs(o.y) < 0.5 * (o.width + ego.width) and o.s < 0.0 < o.s + o.length + ego.length
           for o in obs):
        return  # overlapping the ego car at t = 0
    verdict = plan(ego, road, obs, CFG)
    for m in verdict.extremes if not isinstance(verdict, Avoid) else (verdict.maneuver,):
        if m is None:
            continue
        real, mirrored = _judged(ego, obs, np.ascontiguousarray(m.path.segs))
        assert real == mirrored
