"""Algorithm 1, side choice, several obstacles, the paper's scenario 1."""

import dataclasses

import numpy as np
import pytest

from swerve.bench.plan import random_scenario
from swerve.planning import (
    Avoid,
    Brake,
    EgoState,
    Obstacle,
    PlannerConfig,
    RoadLimits,
    independent_check,
    plan,
    solve_maneuver,
)
from swerve.planning import kernels as kn
from swerve.planning.planner import obstacle_rows

G = 9.81
EGO = EgoState(v=25.0)  # compact sedan footprint, 90 km/h
ROAD = RoadLimits(left=5.25, right=-1.75)  # ego lane centred at 0, one lane to the left
CFG = PlannerConfig(mu=0.9, T_min=1.25, T_r=0.2)
STATIC = [Obstacle(s=25.0, y=0.0, length=4.5, width=1.8)]


def candidate_ok(ego, road, obstacles, cfg, side, T, y_lim):
    """The planner's acceptance test, re-assembled from the public pieces (static obstacles)."""
    sg = 1 if side == "left" else -1
    m = solve_maneuver(ego.v, T, y_lim, cfg.rho_max(ego.v), y0=ego.y, psi0=ego.psi,
                       rho0=ego.rho, kappa=road.curvature, t0=cfg.T_r, side=side)
    if m is None:
        return False
    segs = m.path.segs
    ymin, ymax = kn.y_range(segs, segs.shape[0], ego.v, cfg.T_r)
    lo, hi = road.right + ego.width / 2, road.left - ego.width / 2
    if ymin < lo - 1e-9 or ymax > hi + 1e-9:
        return False
    obs = obstacle_rows(obstacles)
    del sg
    return kn.check_path(segs, segs.shape[0], ego.v, ego.length, ego.width, cfg.y_safe,
                         cfg.station_tol, obs, len(obstacles))


def reference_algorithm1(ego, road, obstacles, cfg, side):
    """Algorithm 1 as printed (testing rho_tmp, docs/paper.md, misprint 3), in plain Python."""
    y_edge = road.left - ego.width / 2 if side == "left" else road.right + ego.width / 2
    sg = 1 if side == "left" else -1
    v = ego.v
    a = [ar for ar in plan(ego, road, obstacles, cfg).areas if ar is not None and ar.threat]
    y_sh = max(sg * (max(sg * ar.y_obs_start, sg * ar.y_obs_end) * 1.0) for ar in a)
    w = max(ar.width for ar in a)
    y_sh = sg * y_sh + w / 2 + ego.width / 2 + cfg.y_safe  # normalised
    T_hi = min(ar.s_c_start - ego.s for ar in a) / v
    k = m = n = 0
    best = None
    while n < cfg.n_max:
        y, T = sg * (sg * y_edge - k * cfg.y_step), cfg.T_min + m * cfg.T_step
        n += 1
        if not candidate_ok(ego, road, obstacles, cfg, side, T, y):
            break
        best = (T, y)
        if sg * y_edge - (k + 1) * cfg.y_step > y_sh:
            k += 1
        elif cfg.T_min + (m + 1) * cfg.T_step < T_hi:
            m += 1
        else:
            break
    return best


def test_scenario_1_static_obstacle_at_25_m():
    """Paper scenario 1: 90 km/h, mu 0.9, y_safe 0.3, T_min 1.25 s, static obstacle at 25 m.

    The swerve is left, at T_min, with constant-curvature sections (case 1) at 0.85 g, and a
    smaller shift would not have been feasible.
    """
    v = plan(EGO, ROAD, STATIC, CFG)
    assert isinstance(v, Avoid) and v.side == "left"
    m = v.maneuver
    assert m.T_c == CFG.T_min and m.case == 1 and m.T12 > 0 and m.T22 > 0
    assert m.rho_peak * EGO.v**2 / G == pytest.approx(0.94 * 0.9, rel=1e-9)  # 0.85 g
    c = independent_check(v, EGO, STATIC, dt=0.002)
    assert not c.collision and c.min_distance >= CFG.y_safe
    # a smaller shift is rejected, and rightly so up to the test's stated conservatism (octagon
    # chamfers: 8.2 % of y_safe; station tolerance)
    assert not candidate_ok(EGO, ROAD, STATIC, CFG, "left", m.T_c, m.y_lim - CFG.y_step)
    smaller = solve_maneuver(EGO.v, m.T_c, m.y_lim - CFG.y_step, m.rho_max, t0=CFG.T_r)
    c2 = independent_check(smaller, EGO, STATIC, dt=0.002)
    assert c2.min_distance < 1.0824 * CFG.y_safe + CFG.station_tol
    # the centre line alone would say this swerve collides: the footprint credits the heading
    assert m.y(STATIC[0].s / EGO.v) < STATIC[0].width / 2 + EGO.width / 2 + CFG.y_safe


def test_algorithm1_matches_the_printed_algorithm():
    for gap in (22.0, 25.0, 35.0, 60.0):
        obs = [Obstacle(s=gap, y=0.2, length=4.5, width=1.8)]
        v = plan(EGO, ROAD, obs, CFG)
        for i, side in enumerate(("left", "right")):
            ref = reference_algorithm1(EGO, ROAD, obs, CFG, side)
            got = v.candidates[i]
            if ref is None:
                assert got is None
            else:
                assert (got.T_c, got.y_lim) == (pytest.approx(ref[0]), pytest.approx(ref[1]))


def test_far_obstacle_lengthens_the_period_up_to_the_area():
    obs = [Obstacle(s=80.0, y=0.0, length=4.5, width=1.8)]
    v = plan(EGO, ROAD, obs, CFG)
    m = v.maneuver
    assert m.T_c > CFG.T_min
    assert m.T_c < v.areas[0].s_c_start / EGO.v
    # the shift was reduced first, to within one step of the needed shift
    y_sh = 0.9 + EGO.width / 2 + CFG.y_safe
    assert y_sh < m.y_lim <= y_sh + CFG.y_step + 1e-9


def test_lower_peak_curvature_side_wins_and_ties_go_left():
    tie = plan(EGO, RoadLimits(3.5, -3.5), [Obstacle(s=40.0, y=0.0, length=4.5, width=1.8)],
               CFG)
    assert tie.side == "left"
    assert tie.maneuver.rho_peak == pytest.approx(tie.alternative.rho_peak)
    off = plan(EGO, RoadLimits(3.5, -3.5), [Obstacle(s=40.0, y=0.3, length=4.5, width=1.8)],
               CFG)
    assert off.side == "right"
    assert off.maneuver.rho_peak < off.alternative.rho_peak


def test_several_obstacles_every_area_is_cleared():
    obs = [Obstacle(s=40.0, y=0.0, length=4.5, width=1.8),
           Obstacle(s=45.0, y=3.5, length=4.5, width=1.8, v_x=10.0)]
    v = plan(EGO, RoadLimits(5.25, -5.25), obs, CFG)
    assert isinstance(v, Avoid) and v.side == "right"
    assert independent_check(v, EGO, obs, dt=0.002).min_distance >= CFG.y_safe
    # block the right as well: nothing in the family clears both -> brake
    obs.append(Obstacle(s=38.0, y=-3.5, length=4.5, width=1.8, v_x=5.0))
    b = plan(EGO, RoadLimits(5.25, -5.25), obs, CFG)
    assert isinstance(b, Brake)


def test_obstacle_too_close_is_a_brake_with_an_impact_speed():
    b = plan(EGO, ROAD, [Obstacle(s=8.0, y=0.0, length=4.5, width=1.8)], CFG)
    assert isinstance(b, Brake)
    assert 0.0 < b.impact_speed_mps < EGO.v
    assert b.last_point_to_steer_m > 8.0
    assert all(m is None or m.T_c == CFG.T_min for m in b.extremes)


def test_bisection_returns_the_linear_answer_on_static_obstacles():
    """Equivalence on the monotone part: single static obstacles (3000 random scenarios)."""
    rng = np.random.default_rng(7)
    n = 0
    for _ in range(1500):
        ego, road, obs, cfg = random_scenario(rng, n_obstacles=1, curvature=False,
                                              initial_state=False)
        o = obs[0]
        obs = [Obstacle(o.s, o.y, o.length, o.width, 0.0, 0.0, o.heading)]
        a = plan(ego, road, obs, cfg)
        b = plan(ego, road, obs, dataclasses.replace(cfg, search="bisect"))
        if a.critical is None:
            continue
        for x, y in zip(a.candidates, b.candidates, strict=True):
            n += 1
            assert (x is None) == (y is None)
            if x is not None:
                assert (x.T_c, x.y_lim) == (y.T_c, y.y_lim)
        assert type(a) is type(b)
    assert n > 1500
