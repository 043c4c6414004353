"""Every road user counts: cars alongside and behind, in both adjacent lanes, faster and slower.

Properties over random traffic around the ego car (hypothesis): every ``Avoid`` verdict's
manoeuvre is collision-free against all of them in the independent check (clearance >= y_safe
- 1e-6 m, the check's stated tolerance, see test_properties.py); with both adjacent lanes held
by cars alongside for the whole manoeuvre the verdict is ``Brake``. Hand cases: a car alongside
in the target lane, a faster car from behind in it, a barrier across the whole road.
"""

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swerve.planning import (
    Avoid,
    Brake,
    EgoState,
    Obstacle,
    PlannerConfig,
    RoadLimits,
    independent_check,
    plan,
)

F = dict(allow_nan=False, allow_infinity=False)
CLEARANCE_TOL = 1e-6
LANE = 3.5
ROAD = RoadLimits(left=LANE + 0.5 * LANE, right=-LANE - 0.5 * LANE)  # three lanes, ego centre
CFG = PlannerConfig(mu=0.9, T_min=1.25, T_r=0.2, y_safe=0.3)


@st.composite
def traffic(draw):
    """An obstacle ahead in the ego lane and 1-4 road users in the adjacent lanes."""
    v = draw(st.floats(50.0, 130.0, **F)) / 3.6
    ego = EgoState(v=v)
    ahead = Obstacle(s=draw(st.floats(15.0, 80.0, **F)), y=draw(st.floats(-0.5, 0.5, **F)),
                     length=4.5, width=1.8, v_x=draw(st.sampled_from(
                         [0.0, draw(st.floats(0.0, 0.6 * v, **F))])), id="ahead")
    others = []
    for k in range(draw(st.integers(1, 4))):
        lane = draw(st.sampled_from([-LANE, LANE]))
        gap = draw(st.floats(-80.0, 40.0, **F))  # behind, alongside or ahead
        vx = v + draw(st.floats(-8.0, 12.0, **F))  # slower or faster than the ego car
        others.append(Obstacle(s=gap, y=lane + draw(st.floats(-0.4, 0.4, **F)), length=4.5,
                               width=1.8, v_x=max(vx, 0.0), id=f"car{k}"))
    # no road user may overlap the ego car now (that is not a situation to plan in)
    others = [o for o in others if not (o.s < 0.0 < o.s + o.length + ego.length
                                        and abs(o.y) < 0.5 * (o.width + ego.width) + 0.3)]
    return ego, [ahead, *others]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(traffic())
def test_every_avoid_clears_every_road_user(case):
    ego, obstacles = case
    v = plan(ego, ROAD, obstacles, CFG)
    if isinstance(v, Avoid):
        c = independent_check(v, ego, obstacles)
        assert not c.collision
        assert c.min_distance >= CFG.y_safe - CLEARANCE_TOL, (v.side, c)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.floats(50.0, 130.0, **F), st.floats(20.0, 60.0, **F), st.floats(-10.0, -2.0, **F))
def test_both_lanes_held_alongside_means_brake(kmh, gap, rear):
    """Cars alongside in both adjacent lanes at the ego speed, long enough to cover the whole
    manoeuvre (trucks): no side is free, the verdict is Brake."""
    v = kmh / 3.6
    ego = EgoState(v=v)
    length = 40.0  # a truck and trailer beside the ego car, from `rear` m behind its front
    obs = [Obstacle(s=gap, y=0.0, length=4.5, width=1.8, id="ahead"),
           Obstacle(s=rear, y=LANE, length=length, width=2.5, v_x=v, id="left"),
           Obstacle(s=rear, y=-LANE, length=length, width=2.5, v_x=v, id="right")]
    assert isinstance(plan(ego, ROAD, obs, CFG), Brake)


def _sides(obstacles, v=25.0):
    ego = EgoState(v=v)
    return plan(ego, ROAD, obstacles, CFG), ego


def test_car_alongside_in_the_left_lane_sends_the_swerve_right():
    ahead = Obstacle(s=40.0, y=0.0, length=4.5, width=1.8)
    free, _ = _sides([ahead])
    assert isinstance(free, Avoid) and free.side == "left"  # the tie goes left
    v, ego = _sides([ahead, Obstacle(s=-3.0, y=LANE, length=4.5, width=1.8, v_x=25.0)])
    assert isinstance(v, Avoid) and v.side == "right"
    # without the car the left swerve would have hit it
    car = Obstacle(s=-3.0, y=LANE, length=4.5, width=1.8, v_x=25.0)
    assert independent_check(free, ego, [ahead, car]).collision


def test_faster_car_from_behind_in_the_target_lane():
    """A car 30 m behind in the left lane at 130 km/h reaches the ego car (90 km/h) while it
    is there: the left side is infeasible."""
    ahead = Obstacle(s=40.0, y=0.0, length=4.5, width=1.8)
    fast = Obstacle(s=-30.0, y=LANE, length=4.5, width=1.8, v_x=130 / 3.6)
    v, ego = _sides([ahead, fast])
    assert isinstance(v, Avoid) and v.side == "right"
    left, _ = v.candidates
    assert left is None
    c = independent_check(v, ego, [ahead, fast])
    assert c.min_distance >= CFG.y_safe - CLEARANCE_TOL
    # a slower car behind in that lane cannot meet it: the left side stays open
    slow = Obstacle(s=-30.0, y=LANE, length=4.5, width=1.8, v_x=60 / 3.6)
    v2, _ = _sides([ahead, slow])
    assert v2.candidates[0] is not None


def test_barrier_across_the_whole_road_is_a_brake():
    """A barrier 30 m wide (wider than the road) 50 m ahead: nothing avoids it."""
    barrier = Obstacle(s=50.0, y=0.0, length=1.0, width=30.0)
    v, _ = _sides([barrier])
    assert isinstance(v, Brake)
    assert v.impact_speed_mps > 0.0 or v.last_point_to_brake_m is not None
    assert math.isfinite(v.ttc_s)


# --------------------------------------------------------------- the lateral horizon
def _alongside(v_y, gap=0.7, dv=-0.03, y=LANE):
    """The ego car at 25.6 km/h, a car 0.7 m ahead of its front bumper in the left lane,
    barely slower, drifting towards the ego lane at ``v_y``."""
    ego = EgoState(v=7.12)
    return ego, [Obstacle(s=gap, y=y, length=4.9, width=2.1, v_x=ego.v + dv, v_y=v_y, id=1)]


def test_lane_keeping_drift_of_a_car_alongside_is_no_threat():
    """USA_Lanker-1_1_T-1, 0.8 s: a car alongside drifts 0.13 m/s inside its lane. Believed
    for ever, that drift takes it into the ego lane 10 s later, a threat that neither side can
    avoid, so a brake (the follower then rear-ended the car); believed over the 4 s lateral
    horizon it does not enter the corridor: no threat yet."""
    from swerve.planning import NoThreat

    ego, obs = _alongside(-0.13)
    assert isinstance(plan(ego, ROAD, obs, CFG), NoThreat)
    for_ever = PlannerConfig(mu=0.9, T_min=1.25, T_r=0.2, y_safe=0.3, lateral_horizon_s=60.0)
    assert isinstance(plan(ego, ROAD, obs, for_ever), Brake)


@given(st.floats(0.05, 3.0, **F), st.floats(2.2, 3.5, **F))
@settings(max_examples=60, deadline=None)
def test_a_lateral_move_within_the_horizon_is_a_threat(v_y, y0):
    """A road user alongside (longitudinally overlapping the ego car for the next 7 s) whose
    tracked lateral speed brings it into the ego car's corridor (its width, the ego's and
    y_safe) within the horizon is a threat; one that takes longer is not: the boundary is the
    horizon itself."""
    from swerve.planning import NoThreat

    ego = EgoState(v=20.0)
    o = Obstacle(s=-2.0, y=y0, length=4.5, width=1.8, v_x=19.0, v_y=-v_y, id=1)
    half = 0.5 * (o.width + ego.width) + CFG.y_safe
    t_in = max(y0 - half, 0.0) / v_y  # when its edge reaches the corridor
    v = plan(ego, ROAD, [o], CFG)
    if t_in < CFG.lateral_horizon_s - 1e-3:
        assert not isinstance(v, NoThreat), (t_in, v)
    elif t_in > CFG.lateral_horizon_s + 1e-3:
        assert isinstance(v, NoThreat), (t_in, v)


def test_replanner_rechecks_a_no_threat_as_the_drift_goes_on():
    """A car alongside (longitudinally overlapping the ego car for the next 7 s): at t = 0
    its drift would reach the ego car's corridor after the horizon: no threat. Nothing about
    the track changes (same velocity), but 1.5 s later its position is closer and the entry
    within the horizon: the re-check plans."""
    from swerve.planning import NoThreat, Replanner

    ego = EgoState(v=20.0)
    half = 0.5 * (1.8 + ego.width) + CFG.y_safe
    vy = -0.3
    y0 = half + 0.3 * (CFG.lateral_horizon_s + 0.5)  # enters 4.5 s from now
    rp = Replanner(ROAD, CFG)

    def obs(t):
        return [Obstacle(s=-2.0 - 1.0 * t, y=y0 + vy * t, length=4.5, width=1.8, v_x=19.0,
                         v_y=vy, id=1)]

    assert isinstance(rp.update(0.0, ego, obs(0.0)), NoThreat)
    assert rp.n_plans == 1
    assert isinstance(rp.update(0.05, ego, obs(0.05)), NoThreat)  # before the re-check
    v = rp.update(1.5, ego, obs(1.5))
    assert not isinstance(v, NoThreat) and rp.n_plans == 2


def test_a_car_crossing_the_ego_lane_far_ahead_is_no_threat():
    """Scenario 2's merging car 60 m ahead of a 70 km/h ego car: it enters the ego car's
    corridor within the horizon, but is out of it on the other side long before the ego car
    gets there (10.7 s), so it is no threat (the horizon limits what a prediction makes a
    threat, it never freezes a road user inside the ego lane)."""
    from swerve.planning import NoThreat

    ego = EgoState(v=70.0 / 3.6)
    o = Obstacle(s=60.0, y=-3.5, length=4.5, width=1.8, v_x=50.0 / 3.6, v_y=1.2, id=1)
    assert isinstance(plan(ego, ROAD, [o], CFG), NoThreat)


def test_an_obstacle_in_the_lane_far_ahead_is_a_threat_whatever_the_horizon():
    from swerve.planning import NoThreat

    ego = EgoState(v=5.0)  # 150 m at 5 m/s: 30 s away, far beyond the lateral horizon
    assert not isinstance(plan(ego, ROAD, [Obstacle(s=150.0, y=0.2, length=4.5, width=1.8)],
                               CFG), NoThreat)
