"""Bad input raises a PlanningError naming the field (or is a documented NoThreat)."""

import math

import pytest

from swerve.errors import PlanningError, SwerveError
from swerve.planning import (
    EgoState,
    NoThreat,
    Obstacle,
    ObstacleTrack,
    PlannerConfig,
    Replanner,
    RoadLimits,
    plan,
)

NAN = float("nan")
EGO = EgoState(v=25.0)
ROAD = RoadLimits(5.25, -1.75)
CFG = PlannerConfig(mu=0.9, T_min=1.25, T_r=0.2)


@pytest.mark.parametrize("field,value", [("v", NAN), ("v", -3.0), ("v", 0.0), ("y", NAN),
                                         ("psi", 2.0), ("rho", math.inf), ("length", -4.0),
                                         ("width", 0.0), ("s", NAN)])
def test_bad_ego(field, value):
    kw = dict(v=25.0)
    kw[field] = value
    with pytest.raises(PlanningError, match=f"ego.{field}"):
        EgoState(**kw)


@pytest.mark.parametrize("field,value", [("s", NAN), ("y", math.inf), ("length", -1.0),
                                         ("width", 0.0), ("v_x", NAN), ("v_y", math.inf),
                                         ("heading", 7.0)])
def test_bad_obstacle(field, value):
    kw = dict(s=20.0, y=0.0, length=4.0, width=2.0)
    kw[field] = value
    with pytest.raises(PlanningError, match=f"obstacle.{field}"):
        Obstacle(**kw)


@pytest.mark.parametrize("field,value", [("mu", 0.0), ("mu", NAN), ("T_min", 0.0),
                                         ("T_min", -1.0), ("T_r", -0.1), ("y_safe", -0.1),
                                         ("y_step", 0.0), ("T_step", NAN), ("n_max", 0),
                                         ("n_max", 2.5), ("policy", "swerve"),
                                         ("accel_margin", 1.5), ("edge_margin", -1.0),
                                         ("search", "magic"), ("side_hysteresis", 1.5)])
def test_bad_config(field, value):
    kw = dict(mu=0.9, T_min=1.25, T_r=0.2)
    kw[field] = value
    with pytest.raises(PlanningError, match=f"config.{field}"):
        PlannerConfig(**kw)


def test_bad_road():
    with pytest.raises(PlanningError, match="road.left"):
        RoadLimits(left=-2.0, right=1.0)
    with pytest.raises(PlanningError, match="road.curvature"):
        RoadLimits(left=2.0, right=-2.0, curvature=NAN)
    with pytest.raises(PlanningError, match="exclude the ego car"):
        plan(EGO, RoadLimits(left=0.5, right=-2.0), [], CFG)
    with pytest.raises(PlanningError, match="exclude the ego car"):
        plan(EgoState(v=25.0, y=4.9), ROAD, [], CFG)
    with pytest.raises(PlanningError, match="edge_margin"):
        plan(EGO, RoadLimits(1.0, -1.0), [], PlannerConfig(mu=0.9, T_min=1.25, T_r=0.2,
                                                           edge_margin=0.5))
    with pytest.raises(PlanningError, match="friction limit"):
        plan(EGO, RoadLimits(5.0, -5.0, curvature=0.02), [], CFG)


def test_wrong_types_name_the_argument():
    with pytest.raises(PlanningError, match="ego"):
        plan({"v": 25.0}, ROAD, [], CFG)
    with pytest.raises(PlanningError, match=r"obstacles\[1\]"):
        plan(EGO, ROAD, [Obstacle(20.0, 0.0, 4.0, 2.0), (20.0, 0.0)], CFG)
    with pytest.raises(PlanningError, match="config"):
        plan(EGO, ROAD, [], None)
    with pytest.raises(PlanningError, match="road"):
        Replanner(None, CFG)


def test_obstacle_behind_is_no_threat_not_an_error():
    v = plan(EGO, ROAD, [Obstacle(s=-20.0, y=0.0, length=4.0, width=2.0)], CFG)
    assert isinstance(v, NoThreat)


def test_track_changes_must_be_ordered():
    o = Obstacle(20.0, 0.0, 4.0, 2.0)
    with pytest.raises(SwerveError, match="must not decrease"):
        ObstacleTrack.from_obstacle(o, ((2.0, 1.0, 0.0), (1.0, 1.0, 0.0)))
    with pytest.raises(SwerveError, match=r"change\[0\].v_y"):
        ObstacleTrack.from_obstacle(o, ((1.0, 1.0, NAN),))
