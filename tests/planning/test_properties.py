"""Property tests over thousands of random scenarios (hypothesis).

Speed 30-150 km/h, mu 0.2-1, road width, obstacle size, position and lateral speed, a second
obstacle, initial heading and curvature, road curvature. Stated tolerance of the independent
check: clearance >= y_safe - 1e-6 m (the planner's test is sound in continuous time; the
independent check samples every 5 ms, which can only over-estimate the clearance).
"""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swerve.planning import (
    Avoid,
    Brake,
    EgoState,
    NoThreat,
    Obstacle,
    PlannerConfig,
    RoadLimits,
    independent_check,
    plan,
)
from swerve.planning import kernels as kn
from swerve.planning.planner import obstacle_rows

F = dict(allow_nan=False, allow_infinity=False)
CLEARANCE_TOL = 1e-6


@st.composite
def scenarios(draw, static_only=False):
    v = draw(st.floats(30.0, 150.0, **F)) / 3.6
    mu = draw(st.floats(0.2, 1.0, **F))
    W_e = draw(st.floats(1.6, 2.0, **F))
    L_e = draw(st.floats(3.8, 5.2, **F))
    right = -draw(st.floats(0.5 * W_e + 0.05, 6.0, **F))
    left = draw(st.floats(0.5 * W_e + 0.05, 9.0, **F))
    cfg = PlannerConfig(mu=mu, T_min=draw(st.floats(0.8, 2.0, **F)),
                        T_r=draw(st.floats(0.0, 0.3, **F)), y_safe=draw(st.sampled_from(
                            [0.0, 0.15, 0.3, 0.5])))
    rho_max = cfg.rho_max(v)
    kappa = draw(st.sampled_from([0.0, 0.0, draw(st.floats(-0.5, 0.5, **F)) * rho_max]))
    y0 = draw(st.floats(right + 0.5 * W_e, left - 0.5 * W_e, **F))
    psi0 = draw(st.sampled_from([0.0, draw(st.floats(-0.03, 0.03, **F))]))
    rho0 = kappa + draw(st.sampled_from([0.0, draw(st.floats(-0.5, 0.5, **F))])) * rho_max
    ego = EgoState(v=v, y=y0, psi=psi0, rho=rho0, length=L_e, width=W_e)
    road = RoadLimits(left=left, right=right, curvature=kappa)
    obs = []
    for j in range(draw(st.integers(1, 2))):
        L = draw(st.floats(0.3, 8.0, **F))
        W = draw(st.floats(0.3, 3.0, **F))
        gap = draw(st.floats(0.5, 130.0, **F))
        vx = 0.0 if static_only else draw(st.sampled_from(
            [0.0, draw(st.floats(-10.0, v + 3.0, **F))]))
        vy = 0.0 if static_only else draw(st.sampled_from([0.0, draw(st.floats(-3.0, 3.0,
                                                                               **F))]))
        heading = 0.0 if static_only else draw(st.sampled_from([0.0, draw(st.floats(
            -0.5, 0.5, **F))]))
        if j == 0 and vx < v:  # aim at the current path
            dv = v - vx
            t = draw(st.floats(0.0, 1.0, **F)) * (L + L_e) / dv + gap / dv
            y = y0 - vy * t + draw(st.floats(-1.0, 1.0, **F)) * 0.5 * (W + W_e)
        else:
            y = draw(st.floats(right - 3.0, left + 3.0, **F))
        obs.append(Obstacle(gap, y, L, W, vx, vy, heading))
    return ego, road, obs, cfg


def check_avoid(v: Avoid, ego, road, obs, cfg, oracles):
    m = v.maneuver
    path = m.path
    y_e, psi_e, rho_e = oracles.path_end_state(path)
    assert abs(psi_e) <= 1e-9
    assert abs(y_e - m.y_lim) <= 1e-9
    assert m.T_c >= cfg.T_min
    ts = oracles.sample_times(path, m.t0)
    assert np.max(np.abs(path.rho(ts))) <= max(m.rho_max, abs(ego.rho)) * (1 + 1e-9) + 1e-15
    # inside the road limits (centre line, footprint width) from the manoeuvre start on
    y0 = path.y(m.t0)
    lo = min(road.right + 0.5 * ego.width, y0) - 1e-9
    hi = max(road.left - 0.5 * ego.width, y0) + 1e-9
    ys = path.y(ts)
    assert ys.min() >= lo and ys.max() <= hi
    c = independent_check(v, ego, obs, dt=0.005)
    assert not c.collision
    assert c.min_distance >= cfg.y_safe - CLEARANCE_TOL, c


def extreme_passes(m, ego, road, obs, cfg) -> bool:
    segs = m.path.segs
    n = segs.shape[0]
    ymin, ymax = kn.y_range(segs, n, ego.v, m.t0)
    y0 = m.path.y(m.t0)
    if ymin < min(road.right + 0.5 * ego.width, y0) - 1e-9:
        return False
    if ymax > max(road.left - 0.5 * ego.width, y0) + 1e-9:
        return False
    return kn.check_path(segs, n, ego.v, ego.length, ego.width, cfg.y_safe, cfg.station_tol,
                         obstacle_rows(obs), len(obs))


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_every_plan_is_valid(plan_oracles, sc):
    ego, road, obs, cfg = sc
    v = plan(ego, road, obs, cfg)
    assert isinstance(v, Avoid | Brake | NoThreat)
    if isinstance(v, Avoid):
        check_avoid(v, ego, road, obs, cfg, plan_oracles)
        assert v.critical is not None
    elif isinstance(v, Brake):
        assert v.impact_speed_mps >= 0.0
        for m in v.extremes:  # steer-first: neither quickest manoeuvre passes
            assert m is None or not extreme_passes(m, ego, road, obs, cfg)
    else:
        assert v.critical is None


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(static_only=True))
def test_static_brake_verdicts_agree_with_the_independent_check(sc):
    """Static, road-aligned obstacles: a rejected extreme really comes closer than y_safe, up
    to the test's conservatism (octagon chamfers 8.24 % of y_safe, station_tol, sampling)."""
    ego, road, obs, cfg = sc
    v = plan(ego, road, obs, cfg)
    if not isinstance(v, Brake):
        return
    for m in v.extremes:
        if m is None:
            continue
        segs = m.path.segs
        ymin, ymax = kn.y_range(segs, segs.shape[0], ego.v, m.t0)
        y0 = m.path.y(m.t0)
        if (ymin < min(road.right + 0.5 * ego.width, y0) - 1e-9
                or ymax > max(road.left - 0.5 * ego.width, y0) + 1e-9):
            continue  # rejected for leaving the road
        c = independent_check(m, ego, obs, dt=0.002)
        assert c.min_distance < 1.0824 * cfg.y_safe + cfg.station_tol + 0.02, c
