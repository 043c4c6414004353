"""The independent shapely check."""

import numpy as np
import pytest

from swerve.planning import EgoState, Obstacle, ObstacleTrack, independent_check, solve_maneuver

EGO = EgoState(v=20.0, length=4.0, width=2.0)


def straight(t_end=5.0):
    return solve_maneuver(EGO.v, 100.0, 0.0, 0.01, t0=t_end)  # holds y = 0 for t < t0


def test_straight_path_into_a_static_obstacle_collides():
    c = independent_check(straight(), EGO, [Obstacle(s=30.0, y=0.0, length=4.0, width=2.0)])
    assert c.collision and c.min_distance == 0.0
    assert c.t_min == pytest.approx(30.0 / 20.0, abs=0.011)


def test_lateral_clearance_is_measured():
    c = independent_check(straight(), EGO, [Obstacle(s=30.0, y=3.0, length=4.0, width=2.0)])
    assert not c.collision
    assert c.min_distance == pytest.approx(3.0 - 2.0, abs=1e-9)


def test_moving_and_rotated_obstacles():
    o = Obstacle(s=30.0, y=-10.0, length=4.0, width=2.0, v_x=0.0, v_y=10.0 / 1.5)
    assert independent_check(straight(), EGO, [o], dt=0.002).collision  # crosses in front
    # a rotated obstacle's true footprint (not its bounding box) is measured
    r = Obstacle(s=30.0, y=3.0, length=4.0, width=2.0, heading=np.pi / 2)
    c = independent_check(straight(), EGO, [r])
    assert c.min_distance == pytest.approx(3.0 - 2.0 - 1.0, abs=1e-9)


def test_velocity_changes_of_a_track():
    o = Obstacle(s=30.0, y=3.0, length=4.0, width=2.0)
    assert not independent_check(straight(), EGO, [o]).collision
    # steps into the lane
    track = ObstacleTrack.from_obstacle(o, ((0.5, 0.0, -3.0), (1.3, 0.0, 0.0)))
    s, y = track.pose(np.array([0.0, 0.5, 1.0, 2.0]))
    assert y == pytest.approx([3.0, 3.0, 1.5, 0.6])
    assert independent_check(straight(), EGO, [track]).collision
    assert track.report(1.0, 0.0).v_y == -3.0 and track.report(2.0, 0.0).v_y == 0.0
