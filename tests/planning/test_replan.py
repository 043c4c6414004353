"""Re-planning: continuity, triggers, hysteresis, the paper's scenario 2."""

import numpy as np
import pytest
import shapely

from swerve.planning import (
    Avoid,
    EgoState,
    Obstacle,
    ObstacleTrack,
    PlannerConfig,
    Replanner,
    RoadLimits,
)

V = 25.0
CFG = PlannerConfig(mu=0.9, T_min=1.25, T_r=0.2)


def drive(rp: Replanner, track_list, t_end, dt=0.01, v=V, length=4.671, width=1.83):
    """Ideal tracking: the ego follows the active reference; returns the logged cycle data."""
    log = []
    y = psi = rho = 0.0
    for i in range(int(round(t_end / dt)) + 1):
        t = i * dt
        s = v * t
        ego = EgoState(v=v, y=y, psi=psi, rho=rho, length=length, width=width, s=s)
        obs = []
        for tr in track_list:
            o = tr.report(t, 0.0)
            obs.append(Obstacle(o.s - s, o.y, o.length, o.width, o.v_x, o.v_y, o.heading,
                                o.obstacle_id if hasattr(o, "obstacle_id") else o.id))
        verdict = rp.update(t, ego, obs)
        log.append((t, s, y, psi, rp.curvature_at(s), verdict))
        ref = rp.reference
        if ref is not None:
            y, psi, rho = ref.state(ref.t_of_s(s + v * dt))
    return log


def min_clearance(log, tracks, length=4.671, width=1.83):
    best = np.inf
    for t, s, y, psi, _, _ in log:
        c, sn = np.cos(psi), np.sin(psi)
        cx, cy = s - length / 2, y
        pts = [(cx + c * a - sn * b, cy + sn * a + c * b) for a, b in
               ((length / 2, width / 2), (-length / 2, width / 2), (-length / 2, -width / 2),
                (length / 2, -width / 2))]
        ego = shapely.Polygon(pts)
        for tr in tracks:
            o = tr.report(t, 0.0)
            L = o.bbox[0]
            box = shapely.box(o.s, o.y - o.width / 2, o.s + L, o.y + o.width / 2)
            best = min(best, ego.distance(box))
    return best


def test_scenario_2_merging_car_changes_its_lateral_speed():
    """A car merging from the right at 50 km/h, detected 40 m ahead; at the 53 m mark it turns
    more to the left. The first plan steers left; the change forces a new plan, continuous
    with the old reference, that still clears the car by y_safe."""
    road = RoadLimits(left=5.25, right=-5.25)
    car = Obstacle(s=40.0, y=-3.5, length=4.5, width=1.8, v_x=50 / 3.6, v_y=0.8, id="merger")
    t_turn = (53.0 - 40.0) / car.v_x  # its rear reaches the 53 m mark
    track = ObstacleTrack.from_obstacle(car, ((t_turn, car.v_x, 1.8),))
    rp = Replanner(road, CFG)
    log = drive(rp, [track], 5.0)
    first = log[0][5]
    assert isinstance(first, Avoid) and first.side == "left"
    assert rp.n_plans >= 2  # the turn triggered a new plan
    verdicts = [entry[5] for entry in log]
    assert all(isinstance(x, Avoid) for x in verdicts)
    # continuity of the previewed curvature along the driven stations
    rhos = np.array([entry[4] for entry in log])
    assert np.max(np.abs(np.diff(rhos))) < 0.1 * CFG.rho_max(V)
    assert min_clearance(log, [track]) >= CFG.y_safe - 1e-6


def test_replan_prefix_is_the_old_reference():
    road = RoadLimits(left=5.25, right=-5.25)
    rp = Replanner(road, CFG)
    ego = EgoState(v=V)
    a = rp.update(0.0, ego, [Obstacle(60.0, 0.0, 4.5, 1.8, id=1)])
    old = a.path
    assert a.side == "left"
    # at t = 0.5 s a second obstacle appears in the left lane, in the active path's way
    t = 0.5
    y, psi, rho = old.state(t)
    ego2 = EgoState(v=V, y=y, psi=psi, rho=rho, s=V * t)
    b = rp.update(t, ego2, [Obstacle(60.0 - V * t, 0.0, 4.5, 1.8, id=1),
                            Obstacle(65.0 - V * t, 3.2, 4.5, 1.8, v_x=5.0, id=2)])
    assert b is not a
    assert isinstance(b, Avoid) and b.side == "right"  # the left is blocked now
    ss = V * t + np.linspace(0.0, V * CFG.T_r, 50)
    assert rp.curvature_at(float(ss[10])) == pytest.approx(float(old.rho(old.t_of_s(ss[10]))))
    new = b.path
    assert np.allclose(new.rho(new.t_of_s(ss)), old.rho(old.t_of_s(ss)), atol=1e-12)
    assert np.allclose(new.y(new.t_of_s(ss)), old.y(old.t_of_s(ss)), atol=1e-9)
    t_r = new.t0
    assert new.rho(t_r - 1e-9) == pytest.approx(new.rho(t_r + 1e-9), abs=1e-9)


def noisy_run(cfg, sigma, seed=3, n=150):
    rp = Replanner(RoadLimits(left=5.25, right=-5.25), cfg)
    rng = np.random.default_rng(seed)
    sides = []
    y = psi = rho = 0.0
    for i in range(n):
        t = 0.01 * i
        s = V * t
        vy = rng.normal(0.0, sigma)  # a noisy tracker around a static obstacle
        o = Obstacle(45.0 - s, 0.01 * rng.normal(), 4.5, 1.8, 0.0, vy, id="x")
        v = rp.update(t, EgoState(v=V, y=y, psi=psi, rho=rho, s=s), [o])
        if isinstance(v, Avoid):
            sides.append(v.side)
            y, psi, rho = v.path.state(v.path.t_of_s(s + V * 0.01))
    flips = sum(a != b for a, b in zip(sides, sides[1:], strict=False))
    return rp.n_plans, flips


def test_noise_below_the_threshold_never_replans():
    n_plans, flips = noisy_run(CFG, 0.05)
    assert n_plans == 1 and flips == 0


def test_hysteresis_reduces_side_flips_under_a_noisy_track():
    """A static obstacle dead ahead, its lateral speed tracked with 0.3 m/s of noise: some
    re-plans are needed (the noise moves the predicted area); the hysteresis halves the side
    changes. (Filtering the track is the perception layer's job, footnote 2.)"""
    import dataclasses

    none = [noisy_run(dataclasses.replace(CFG, side_hysteresis=0.0), 0.3, k) for k in range(6)]
    some = [noisy_run(CFG, 0.3, k) for k in range(6)]
    assert sum(n for n, _ in some) > 6
    assert sum(f for _, f in some) < 0.75 * sum(f for _, f in none)


def test_side_hysteresis_rule():
    """side_hysteresis 0.2: keep the preferred side unless the other's peak curvature is lower
    by > 20 %; the default (1): keep it whenever it is feasible."""
    import dataclasses

    from swerve.planning.planner import plan_from

    road = RoadLimits(left=5.25, right=-5.25)
    ego = EgoState(v=V)
    cfg = dataclasses.replace(CFG, side_hysteresis=0.2)
    for y_obs, expect_kept in ((0.05, True), (0.6, False)):
        obs = [Obstacle(45.0, y_obs, 4.5, 1.8)]
        free = plan_from(ego, road, obs, cfg)
        assert free.side == "right"
        left, right = free.candidates
        kept = plan_from(ego, road, obs, cfg, prefer_side="left")
        ratio = right.rho_peak / left.rho_peak
        assert (ratio > 0.8) == expect_kept
        assert kept.side == ("left" if expect_kept else "right")
        committed = plan_from(ego, road, obs, CFG, prefer_side="left")
        assert committed.side == "left"  # feasible: the committed side stays


def test_committed_side_changes_only_when_infeasible():
    """A car appears alongside in the committed (left) lane: the re-plan goes right."""
    from swerve.planning.planner import plan_from

    road = RoadLimits(left=5.25, right=-5.25)
    ego = EgoState(v=V)
    obs = [Obstacle(45.0, 0.05, 4.5, 1.8), Obstacle(-3.0, 3.5, 4.5, 1.8, v_x=V)]
    v = plan_from(ego, road, obs, CFG, prefer_side="left")
    assert isinstance(v, Avoid) and v.side == "right"


def test_same_verdict_object_while_nothing_changes():
    rp = Replanner(RoadLimits(5.25, -1.75), CFG)
    o = Obstacle(40.0, 0.0, 4.5, 1.8, id=7)
    a = rp.update(0.0, EgoState(v=V), [o])
    b = rp.update(0.01, EgoState(v=V, s=0.25), [Obstacle(39.75, 0.0, 4.5, 1.8, id=7)])
    assert a is b and rp.n_plans == 1
    assert rp.curvature_at(0.0) == pytest.approx(0.0)
