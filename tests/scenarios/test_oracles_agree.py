"""The two oracles agree on every CommonRoad file swerve plans, and a run loses nothing.

Shipped files (``swerve/scenarios/commonroad_files``) and the recorded-traffic files of
``tests/data/commonroad`` (SOURCES.md there): the outcome agrees with swerve's own judge and the
drivability checker, ``collisions`` names any contact the checker sees, and the run says what
ended it. Then the failure paths: an oracle that fails on one obstacle, or altogether, costs
neither the outcome nor the files.
"""

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

pytest.importorskip("commonroad_dc")

from swerve.cli import app  # noqa: E402
from swerve.experiments.run import run_case  # noqa: E402
from swerve.scenarios import commonroad_export as cx  # noqa: E402
from swerve.scenarios.commonroad_import import UnsupportedScenario, load_commonroad  # noqa: E402

runner = CliRunner()
SHIPPED = Path(__file__).parents[2] / "src" / "swerve" / "scenarios" / "commonroad_files"
DATA = Path(__file__).parents[1] / "data" / "commonroad"
SPEED_KMH = {"ZAM-Ramp-1_1-T-1": 50.0}  # its planning problem starts at rest
FILES = sorted(SHIPPED.glob("*.xml")) + sorted(DATA.glob("*.xml"))
ENDINGS = {"duration", "map_end", "recording_end", "standstill", "passed", "plant_error",
           "lost_control"}


@pytest.fixture(scope="module")
def runs():
    cache = {}

    def get(path: Path):
        if path not in cache:
            try:
                cache[path] = run_case(load_commonroad(path,
                                                       speed_kmh=SPEED_KMH.get(path.stem)))
            except UnsupportedScenario as e:
                cache[path] = e
        return cache[path]
    return get


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_outcome_agrees_with_both_oracles(runs, path):
    run = runs(path)
    assert not isinstance(run, UnsupportedScenario), run  # every shipped road plans
    s = run.summary
    o = s["oracles"]
    assert o["agree"] is True, o.get("disagreement")
    assert o["commonroad_collision_free"] == (s["outcome"] != "collision")
    assert o["commonroad_on_road"] == (s["road_departure_m"] == 0.0)
    cr = o["commonroad"]["collision"]
    if s["collisions"]:
        first = s["collisions"][0]
        assert first["obstacle_id"] == cr["obstacle_id"]
        assert first["t_s"] == pytest.approx(cr["first_contact_s"], abs=0.02)
    assert s["ended_by"] in ENDINGS
    assert s["schema_version"] >= 2 and "goal_reached" in s


def test_us101_car_alongside_is_a_road_user(runs):
    """Obstacle 399 starts alongside the ego car; the importer used to drop it, and the checker
    then saw a contact swerve did not: now it is tracked and judged, and there is none."""
    run = runs(DATA / "USA_US101-3_3_T-1.xml")
    assert 399 in {tr.id for tr in run.tracks}
    info = {o["commonroad_id"]: o for o in run.summary["commonroad"]["obstacles"]}
    assert info[399]["at_start"] == "alongside"
    assert run.summary["collisions"] == []
    assert run.summary["oracles"]["commonroad_collision_free"] is True


def test_tutorial_ends_on_the_map(runs):
    """The map ends about 180 m ahead: the run ends with the map or the recording, not 148 m
    beyond it, and the checker finds it on the road."""
    s = runs(DATA / "ZAM_Tutorial-1_2_T-1.xml").summary
    assert s["ended_by"] in ("map_end", "recording_end")
    assert s["beyond_map_from_s"] is None
    assert s["oracles"]["commonroad_on_road"] is True


def test_beyond_the_map_is_reported_not_a_departure():
    """--duration-s longer than the map: the part beyond it is reported (beyond_map_from_s), the
    road check stops there, and the oracles still agree."""
    case = load_commonroad(DATA / "ZAM_Tutorial-1_2_T-1.xml", duration_s=12.0,
                           file_obstacles=False)
    s = run_case(case).summary
    assert s["ended_by"] == "duration" and s["duration_s"] == pytest.approx(12.0)
    assert s["beyond_map_from_s"] is not None and s["beyond_map_from_s"] < 12.0
    road = s["oracles"]["commonroad"]["road"]
    assert road["checked_until_s"] == pytest.approx(s["beyond_map_from_s"], abs=0.011)
    assert s["oracles"]["commonroad_on_road"] is True and s["oracles"]["agree"] is True


def test_a_start_behind_the_map_is_reported_not_a_departure():
    """The ramp's planning problem puts the ego rear behind the start of the lanelets: that part
    is off the map (on_map_from_s), not off the road, and the oracles agree."""
    s = run_case(load_commonroad(DATA / "ZAM-Ramp-1_1-T-1.xml", speed_kmh=50.0)).summary
    assert s["on_map_from_s"] is not None and 0.0 < s["on_map_from_s"] < 1.0
    road = s["oracles"]["commonroad"]["road"]
    assert road["checked_from_s"] == pytest.approx(s["on_map_from_s"])
    assert s["oracles"]["agree"] is True and s["oracles"]["commonroad_on_road"] is True


def test_an_obstacle_the_checker_cannot_take_is_named(monkeypatch):
    real = cx._Obstacle

    class Picky(real):
        def __init__(self, obs, *a, **kw):
            if int(obs.obstacle_id) == 399:
                raise RuntimeError("unsupported shape")
            super().__init__(obs, *a, **kw)

    monkeypatch.setattr(cx, "_Obstacle", Picky)
    s = run_case(load_commonroad(DATA / "USA_US101-3_3_T-1.xml")).summary
    assert "obstacle 399" in s["oracles"]["commonroad_error"]
    assert s["outcome"] in ("braked", "avoided", "no_threat")  # swerve's own judge still rules


def test_a_failing_checker_loses_nothing(monkeypatch, tmp_path):
    def boom(*a, **kw):
        raise TypeError("add_collision_object(): incompatible function arguments (None)")

    monkeypatch.setattr(cx, "commonroad_oracles", boom)
    out = tmp_path / "run"
    res = runner.invoke(app, ["run", str(DATA / "USA_US101-3_3_T-1.xml"), "--out", str(out),
                              "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout.strip().splitlines()[-1])
    assert "drivability checker failed" in s["oracles"]["commonroad_error"]
    assert s["oracles"]["agree"] is False
    for f in ("summary.json", "trajectory.csv", "obstacles.csv", "report.html"):
        assert (out / f).stat().st_size > 0, f


def test_solution_names_the_simulated_vehicle(tmp_path):
    from commonroad.common.solution import CommonRoadSolutionReader

    out = tmp_path / "run"
    res = runner.invoke(app, ["run", str(SHIPPED / "ZAM_Over-1_1.xml"), "--out", str(out)])
    assert res.exit_code == 0, res.output
    text = (out / "commonroad_solution.xml").read_text()
    assert "simulated vehicle compact-sedan" in text
    sol = CommonRoadSolutionReader.open(str(out / "commonroad_solution.xml"))
    assert sol.planning_problem_solutions  # still a valid solution file
    s = json.loads((out / "summary.json").read_text())
    assert isinstance(s["goal_reached"], bool)


def test_a_start_at_rest_is_an_answer_not_a_refusal():
    """The ramp's planning problem starts the car at rest: it runs at its own start (swerve
    models no drive: it stands there, which the run says), and since its rear never gets onto
    the mapped road, the drivability checker's road check says it had nothing to judge rather
    than reading a departure into it."""
    s = run_case(load_commonroad(DATA / "ZAM-Ramp-1_1-T-1.xml")).summary
    assert s["outcome"] in ("no_threat", "braked", "collision")
    assert (s["outcome"] == "collision") == bool(s["collisions"])
    assert any("starts at rest" in w for w in s["warnings"]), s["warnings"]
    assert any("never got onto the mapped road" in w for w in s["warnings"]), s["warnings"]
    o = s["oracles"]
    assert o["agree"] is True, o.get("disagreement")
    assert o["commonroad"]["road"]["checked"] is False
