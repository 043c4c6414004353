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


def _every_sample(path, ego, obstacles, dt):
    """The check measured at every sample (no pruning): (min distance, collision, t_min, j)."""
    import shapely

    from swerve.geometry import rectangle_corners
    from swerve.planning.check import _track, default_horizon

    ts = np.arange(0.0, default_horizon(path, ego, obstacles) + 0.5 * dt, dt)
    e = shapely.polygons(rectangle_corners(path.v * ts - 0.5 * ego.length, path.y(ts),
                                           path.psi(ts), ego.length, ego.width))
    best = (np.inf, False, np.nan, None)
    hit_any = False
    for j, o in enumerate(obstacles):
        tr = _track(o)
        s, y, yaw = tr.footprint(ts)
        p = shapely.polygons(rectangle_corners(s, y, yaw, tr.length, tr.width))
        d = np.where(tr.exists(ts), shapely.distance(e, p), np.inf)
        hit_any |= bool((shapely.intersects(e, p) & tr.exists(ts)).any())
        i = int(np.argmin(d))
        if d[i] < best[0]:
            best = (float(d[i]), False, float(ts[i]), j)
    return best[0], hit_any, best[2], best[3]


def test_measuring_only_the_samples_that_can_be_closest_is_measuring_them_all():
    """independent_check skips the samples whose centres are too far apart to be the closest:
    on random plans (moving, yawed road users, collisions among them) it is the all-samples
    measurement."""
    from swerve.bench.plan import threat_scenarios
    from swerve.planning.planner import plan
    from swerve.planning.verdict import Avoid

    n_hit = n = 0
    for ego, road, obs, cfg in threat_scenarios(60, seed=11):
        v = plan(ego, road, obs, cfg)
        subjects = [v] if isinstance(v, Avoid) else [m for m in v.extremes if m is not None]
        for m in subjects:
            n += 1
            c = independent_check(m, ego, obs, dt=0.005)
            ref = _every_sample(m.path, ego, obs, 0.005)
            assert (c.min_distance, c.collision, c.obstacle) == (ref[0], ref[1], ref[3])
            assert c.t_min == ref[2] or (np.isnan(c.t_min) and np.isnan(ref[2]))
            n_hit += c.collision
    assert n > 60 and n_hit > 0  # collisions were among them
