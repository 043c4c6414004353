"""Error-aware planning: y_safe and the road-edge margin kept beyond the predicted error."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swerve.control.design.tracking import E_LIMIT, U_CEILING, U_LINEAR, near_limit_excess
from swerve.planning import Avoid, Brake, EgoState, Obstacle, PlannerConfig, RoadLimits, plan
from swerve.planning.check import independent_check
from swerve.planning.margin import MARGIN_TOL, plan_with_margin, with_margin

ROAD = RoadLimits(left=5.25, right=-1.75)
CFG = PlannerConfig(mu=0.9, T_min=1.25, T_r=0.2)
EGO = EgoState(v=25.0, length=4.671, width=1.83)


def _plan(gap: float):
    obs = [Obstacle(s=gap, y=0.0, length=4.5, width=1.8)]
    return obs, (lambda cfg: plan(EGO, ROAD, obs, cfg))


@settings(max_examples=25, deadline=None)
@given(gap=st.floats(35.0, 80.0), e=st.floats(0.0, 0.4))
def test_a_constant_error_is_kept_beyond_y_safe(gap, e):
    """With a tracking error e the Avoid clears by y_safe + e and keeps e from the road
    edges; or, where that does not fit, the verdict is Brake."""
    obs, fn = _plan(gap)
    verdict, margin = plan_with_margin(fn, CFG, lambda path, v: e, EGO.v)
    if isinstance(verdict, Avoid):
        assert margin >= e - MARGIN_TOL
        clr = independent_check(verdict, EGO, obs)
        assert not clr.collision
        assert clr.min_distance >= CFG.y_safe + margin - 0.02  # the checker's 10 ms grid
        ts = [0.01 * k for k in range(int(verdict.path.t_finish / 0.01) + 1)]
        ys = verdict.path.y(ts)
        half = 0.5 * EGO.width
        assert max(ys) <= ROAD.left - half - margin + 1e-6
        assert min(ys) >= ROAD.right + half + margin - 1e-6
    else:
        assert isinstance(verdict, Brake)
        assert isinstance(fn(with_margin(CFG, max(margin, e))), Brake)


def test_no_model_plans_on_y_safe_alone():
    _, fn = _plan(40.0)
    verdict, margin = plan_with_margin(fn, CFG, None, EGO.v)
    again = fn(CFG)
    assert margin == 0.0 and verdict.maneuver == again.maneuver and verdict.side == again.side


def test_a_margin_that_does_not_fit_brakes():
    _, fn = _plan(40.0)
    assert isinstance(fn(CFG), Avoid)
    verdict, margin = plan_with_margin(fn, CFG, lambda path, v: 2.0, EGO.v)
    assert isinstance(verdict, Brake) and margin == pytest.approx(2.0)


def test_a_growing_error_settles_or_brakes():
    """An error that grows with the manoeuvre's peak curvature: the accepted plan's own
    error is covered by the margin it was planned with."""
    _, fn = _plan(45.0)

    def predict(path, v):
        return 0.05 + 8.0 * max(abs(float(r)) for r in path.rho([0.01 * k for k in range(300)]))

    verdict, margin = plan_with_margin(fn, CFG, predict, EGO.v)
    if isinstance(verdict, Avoid):
        assert predict(verdict.path, EGO.v) <= margin + MARGIN_TOL


@given(u=st.floats(0.0, 2.0), du=st.floats(0.0, 1.0))
def test_near_limit_excess_is_monotonic_and_bounded(u, du):
    assert 0.0 <= near_limit_excess(u) <= near_limit_excess(u + du) <= E_LIMIT
    if u <= U_LINEAR:
        assert near_limit_excess(u) == 0.0
    if u >= U_CEILING:
        assert near_limit_excess(u) == pytest.approx(E_LIMIT)
