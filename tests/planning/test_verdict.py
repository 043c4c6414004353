"""Verdicts: policies, time to collision, last points to brake and to steer, impact speed."""

import dataclasses
import math

import numpy as np
import pytest

from swerve.errors import PlanningError
from swerve.planning import (
    Avoid,
    Brake,
    EgoState,
    NoThreat,
    Obstacle,
    PlannerConfig,
    RoadLimits,
    plan,
)
from swerve.vehicle.actuator import BrakeParams

G = 9.81
EGO = EgoState(v=25.0)
ROAD = RoadLimits(left=5.25, right=-1.75)
CFG = PlannerConfig(mu=0.9, T_min=1.25, T_r=0.2)


def brake_history(v, t_end, a, bp: BrakeParams, n=200001):
    """Times, ego distances and speeds after a full-braking request (fine trapezoidal steps)."""
    ts = np.linspace(0.0, t_end, n)
    tau = ts - bp.delay_s
    acc = np.clip(bp.jerk_mps3 * tau, 0.0, a)
    dt = ts[1] - ts[0]
    vs = np.maximum(v - np.concatenate([[0.0], np.cumsum(0.5 * (acc[1:] + acc[:-1]) * dt)]),
                    0.0)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (vs[1:] + vs[:-1]) * dt)])
    return ts, x, vs


def brake_travel(v, t, a, bp):
    """Ego distance and speed t after a full-braking request."""
    _, x, vs = brake_history(v, t, a, bp)
    return x[-1], vs[-1]


def test_no_obstacle_and_not_on_path_are_no_threat():
    v = plan(EGO, ROAD, [], CFG)
    assert isinstance(v, NoThreat) and v.ttc_s == math.inf and v.critical is None
    assert v.last_point_to_brake_m is None and v.last_point_to_steer_m is None
    v = plan(EGO, ROAD, [Obstacle(s=30.0, y=3.5, length=4.5, width=1.8)], CFG)
    assert isinstance(v, NoThreat) and "current path" in v.reason


def test_obstacle_behind_the_front_bumper_is_no_threat():
    v = plan(EGO, ROAD, [Obstacle(s=-6.0, y=0.0, length=4.5, width=1.8, v_x=30.0)], CFG)
    assert isinstance(v, NoThreat)
    assert v.areas == (None,)


def test_time_to_collision_at_current_speeds():
    v = plan(EGO, ROAD, [Obstacle(s=50.0, y=0.0, length=4.5, width=1.8, v_x=15.0)], CFG)
    assert v.ttc_s == pytest.approx(50.0 / 10.0)
    # merging: contact starts when the lateral overlap begins (after the longitudinal one)
    o = Obstacle(s=30.0, y=-3.5, length=4.5, width=1.8, v_x=5.0, v_y=1.0)
    v = plan(EGO, ROAD, [o], CFG)
    t_lat = 3.5 - 0.9 - EGO.width / 2  # its left side (y + 0.9) reaches the ego right side
    t_lon = 30.0 / 20.0
    assert v.ttc_s == pytest.approx(max(t_lat, t_lon))


def test_last_point_to_brake_static_is_the_stopping_distance():
    v = plan(EGO, ROAD, [Obstacle(s=30.0, y=0.0, length=4.5, width=1.8)], CFG)
    assert v.last_point_to_brake_m == pytest.approx(
        CFG.brake.stopping_distance(EGO.v, CFG.mu * G), rel=1e-12)


def test_last_point_to_brake_moving_is_slowing_to_its_speed():
    vo = 10.0
    v = plan(EGO, ROAD, [Obstacle(s=30.0, y=0.0, length=4.5, width=1.8, v_x=vo)], CFG)
    a = CFG.mu * G
    bp = CFG.brake
    tr = a / bp.jerk_mps3
    t_star = bp.delay_s + tr + (EGO.v - 0.5 * bp.jerk_mps3 * tr**2 - vo) / a
    x, vv = brake_travel(EGO.v, t_star, a, bp)
    assert vv == pytest.approx(vo, abs=1e-3)
    assert v.last_point_to_brake_m == pytest.approx(x - vo * t_star, rel=1e-5)
    # oncoming: braking alone never avoids it
    v = plan(EGO, ROAD, [Obstacle(s=60.0, y=0.0, length=4.5, width=1.8, v_x=-5.0)], CFG)
    assert v.last_point_to_brake_m is None


def test_impact_speed_under_full_braking():
    gap = 20.0
    v = plan(EGO, ROAD, [Obstacle(s=gap, y=0.0, length=4.5, width=1.8)],
             dataclasses.replace(CFG, T_min=3.0))
    assert isinstance(v, Brake)
    a = CFG.mu * G
    ts, x, vs = brake_history(EGO.v, 3.0, a, CFG.brake)
    i = int(np.searchsorted(x, gap))
    assert v.impact_speed_mps == pytest.approx(vs[i], abs=1e-3)
    # inside the brake delay nothing slows the car yet
    v = plan(EGO, ROAD, [Obstacle(s=1.0, y=0.0, length=4.5, width=1.8)], CFG)
    assert v.impact_speed_mps == pytest.approx(EGO.v)


def test_braking_predictions_use_the_ego_brake_deceleration():
    """ego.a_brake (a cornering-limited brake) replaces mu g in every braking prediction."""
    gap, a = 20.0, 4.0
    o = [Obstacle(s=gap, y=0.0, length=4.5, width=1.8)]
    cfg = dataclasses.replace(CFG, T_min=3.0)
    v = plan(dataclasses.replace(EGO, a_brake=a), ROAD, o, cfg)
    assert isinstance(v, Brake)
    assert v.last_point_to_brake_m == pytest.approx(CFG.brake.stopping_distance(EGO.v, a),
                                                    rel=1e-12)
    ts, x, vs = brake_history(EGO.v, 3.0, a, CFG.brake)
    assert v.impact_speed_mps == pytest.approx(vs[int(np.searchsorted(x, gap))], abs=1e-3)
    full = plan(EGO, ROAD, o, cfg)
    assert v.impact_speed_mps > full.impact_speed_mps
    # more than mu g is capped at mu g
    assert plan(dataclasses.replace(EGO, a_brake=20.0), ROAD, o, cfg).impact_speed_mps == (
        full.impact_speed_mps)
    # none at all (a bend taking all the grip): braking never stops the car, impact at full speed
    v = plan(dataclasses.replace(EGO, a_brake=0.0), ROAD, o, cfg)
    assert v.last_point_to_brake_m is None and v.impact_speed_mps == EGO.v
    # brake-first then swerves: braking cannot stop before an obstacle it otherwise stops for
    far = [Obstacle(s=60.0, y=0.0, length=4.5, width=1.8)]
    slow = EgoState(v=15.0)
    bf = dataclasses.replace(CFG, policy="brake-first")
    assert isinstance(plan(slow, ROAD, far, bf), Brake)
    assert isinstance(plan(dataclasses.replace(slow, a_brake=1.0), ROAD, far, bf), Avoid)


@pytest.mark.parametrize("bad", [math.nan, -1.0, 25.0])
def test_bad_brake_deceleration_names_the_field(bad):
    with pytest.raises(PlanningError, match="ego.a_brake"):
        EgoState(v=25.0, a_brake=bad)


def test_last_point_to_steer_brackets_the_avoid_brake_switch():
    o = Obstacle(s=30.0, y=0.0, length=4.5, width=1.8)
    v = plan(EGO, ROAD, [o], CFG)
    lps = v.last_point_to_steer_m
    assert 15.0 < lps < 30.0
    far = plan(EGO, ROAD, [dataclasses.replace(o, s=lps + 0.05)], CFG)
    near = plan(EGO, ROAD, [dataclasses.replace(o, s=lps - 0.05)], CFG)
    assert isinstance(far, Avoid) and isinstance(near, Brake)


def test_policies():
    o = [Obstacle(s=60.0, y=0.0, length=4.5, width=1.8)]
    slow = EgoState(v=15.0)
    assert isinstance(plan(slow, ROAD, o, CFG), Avoid)  # steer-first (default)
    b = plan(slow, ROAD, o, dataclasses.replace(CFG, policy="brake-first"))
    assert isinstance(b, Brake) and "full stop" in b.reason and b.impact_speed_mps == 0.0
    # brake-first swerves when braking cannot avoid contact with the margin
    short = [Obstacle(s=30.0, y=0.0, length=4.5, width=1.8)]  # stopping needs 41.5 m
    assert isinstance(plan(EGO, ROAD, short, dataclasses.replace(CFG, policy="brake-first")),
                      Avoid)
    moving = [Obstacle(s=15.0, y=0.0, length=4.5, width=1.8, v_x=12.0)]
    b = plan(slow, ROAD, moving, dataclasses.replace(CFG, policy="brake-first"))
    assert isinstance(b, Brake) and "obstacle's speed" in b.reason


def test_every_verdict_carries_the_common_fields():
    # nothing, a car 30 m ahead (a swerve), 5 m ahead (too close to swerve: brake)
    verdicts = {}
    for gap, kind in ((None, NoThreat), (30.0, Avoid), (5.0, Brake)):
        o = [] if gap is None else [Obstacle(s=gap, y=0.0, length=4.5, width=1.8)]
        v = plan(EGO, ROAD, o, CFG)
        assert isinstance(v, kind), (gap, v)
        assert v.rho_max == pytest.approx(CFG.rho_max(EGO.v), rel=1e-12)
        assert len(v.areas) == len(o) and all(a is not None and a.threat for a in v.areas)
        if gap is None:  # nothing threatens: no time to collision, no last points
            assert v.ttc_s == math.inf and v.critical is None
            assert v.last_point_to_brake_m is None and v.last_point_to_steer_m is None
        else:  # the static car, straight ahead at the current speed
            assert v.ttc_s == pytest.approx(gap / EGO.v) and v.critical == 0
            verdicts[gap] = v
    near, far = verdicts[5.0], verdicts[30.0]
    # both last points belong to the obstacle, not to its gap: the same for both verdicts
    assert far.last_point_to_brake_m == pytest.approx(
        CFG.brake.stopping_distance(EGO.v, CFG.mu * G), rel=1e-12)
    assert near.last_point_to_brake_m == far.last_point_to_brake_m
    assert near.last_point_to_steer_m == pytest.approx(far.last_point_to_steer_m, abs=0.02)
    # the swerve clears at 30 m, not at 5 m; braking needs more than 30 m
    assert 5.0 < far.last_point_to_steer_m <= 30.0 < far.last_point_to_brake_m
