import math

import pytest

from swerve.errors import ScenarioError
from swerve.scenarios.builtin import builtin_names, load
from swerve.scenarios.schema import Scenario


def _sc(**tables):
    data = {"obstacle": [{}]}
    data.update(tables)
    return data


def test_every_table_but_obstacle_may_be_omitted():
    sc = Scenario.from_dict(_sc())
    assert sc.ego.speed_kmh == 90.0 and sc.road.friction == 0.9
    assert sc.road.left_limit_m == 5.25 and sc.road.right_limit_m == -1.75
    assert sc.planner.policy == "steer-first" and sc.planner.safety_margin_m == 0.3
    assert sc.actuator.delay_s == 0.06 and sc.plant.model == "single-track"
    assert sc.obstacle[0].x_m == 25.0
    assert sc.v0 == pytest.approx(25.0)


@pytest.mark.parametrize("data,key", [
    (_sc(roadd={}), "roadd"),
    ({"obstacle": [{"lenght_m": 4.0}]}, "obstacle[0].lenght_m"),
    (_sc(road={"friction": -0.2}), "road.friction"),
    (_sc(road={"friction": 0.0}), "road.friction"),
    (_sc(road={"friction": math.nan}), "road.friction"),
    (_sc(ego={"speed_kmh": math.nan}), "ego.speed_kmh"),
    ({"obstacle": [{"width_m": -1.8}]}, "obstacle[0].width_m"),
    ({"obstacle": [{"x_m": -250.0}]}, "obstacle[0].x_m"),
    ({"obstacle": [{"speed_kmh": -300.0}]}, "obstacle[0].speed_kmh"),
    ({"obstacle": [{"change": [{"at_s": 1.0, "colour": 3}]}]}, "colour"),
    (_sc(road={"left_limit_m": 0.5, "right_limit_m": -0.5}), "road limits"),
    (_sc(planner={"policy": "swerve-always"}), "planner.policy"),
    (_sc(vehicle={"preset": "tractor"}), "vehicle.preset"),
    (_sc(vehicle={"mass": -10.0}), "vehicle.mass"),
    (_sc(vehicle={"wheels": 6}), "vehicle.wheels"),
    (_sc(plant={"model": "bicycle"}), "plant.model"),
    ({}, "obstacle"),
])
def test_bad_values_name_the_key(data, key):
    with pytest.raises(ScenarioError) as ei:
        Scenario.from_dict(data)
    msg = str(ei.value)
    assert key in msg
    assert "\n" not in msg


def test_builtins_load_and_are_listed():
    names = builtin_names()
    assert {"paper-scenario-1", "paper-scenario-2", "paper-fig20"} <= set(names)
    for n in names:
        assert load(n).scenario.name == n


def test_unknown_builtin_or_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="unknown scenario"):
        load("paper-scenario-9")
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[road\nfriction = 1")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load(bad)
