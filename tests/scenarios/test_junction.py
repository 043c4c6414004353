"""Routes through junctions: the route runs straight on (or to the planning problem's goal),
and only a route that must turn inside the junction is refused, saying so."""

from pathlib import Path

import pytest

from swerve.scenarios.commonroad_import import UnsupportedScenario, load_commonroad

ARG = Path(__file__).resolve().parents[1] / "data" / "commonroad" / "ARG_Carcarana-4_5_T-1.xml"
GOAL_TIME = """    <goalState>
      <time>
        <intervalStart>33</intervalStart>
        <intervalEnd>33</intervalEnd>
      </time>
    </goalState>"""


def _modified(tmp_path, old: str, new: str) -> Path:
    src = ARG.read_text()
    assert old in src
    out = tmp_path / ARG.name
    out.write_text(src.replace(old, new))
    return out


def test_a_route_straight_through_an_intersection_plans():
    case = load_commonroad(ARG)
    route = case.summary_extra["commonroad"]["route"]
    assert route["intersections_crossed"] == [8476]
    assert 8354 in route["lanelet_ids"]  # intersection 8476's straight successor of 5621
    assert not route["follows_goal"]  # its goal has no position: straight on


def test_a_route_that_must_turn_is_refused_with_that_reason(tmp_path):
    bad = _modified(tmp_path, '<successorsStraight ref="8354"/>', '<successorsLeft ref="8354"/>')
    with pytest.raises(UnsupportedScenario, match="turns left inside intersection 8476"):
        load_commonroad(bad)


def test_the_route_follows_the_goal_lanelet(tmp_path):
    # a goal on the left-turn successor 8355: the route goes there, and so it turns
    goal = _modified(tmp_path, GOAL_TIME, GOAL_TIME.replace(
        "      <time>", '      <position>\n        <lanelet ref="8355"/>\n      </position>\n'
        "      <time>"))
    with pytest.raises(UnsupportedScenario, match="turns left inside intersection 8476 "
                                                  r"\(lanelet 8355\)"):
        load_commonroad(goal)
