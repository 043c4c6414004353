"""``swerve sweep``: grid parsing, points built from the scenario, the closed-loop map against
the planner's own last points, the parallel path, the files and the CLI's errors."""

import csv
import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from swerve.cli import app
from swerve.errors import ScenarioError
from swerve.experiments.run import run_case
from swerve.experiments.sweep import (
    ROW_KEYS,
    SETTLE_S,
    SweepGrid,
    default_mu,
    parse_values,
    point_case,
    run_group,
    sweep,
    write_sweep,
)
from swerve.scenarios.builtin import builtin_names, load, load_case

ZAM = str(resources.files("swerve.scenarios") / "commonroad_files" / "ZAM_Over-1_1.xml")
ARG = Path(__file__).resolve().parents[1] / "data" / "commonroad" / "ARG_Carcarana-4_5_T-1.xml"
GRID = SweepGrid(speeds_kmh=(60.0, 90.0), gaps_m=(12.0, 25.0, 40.0), mus=(0.9,))


@pytest.fixture(scope="module")
def small():
    return sweep("paper-scenario-1", GRID, workers=1)


def test_parse_values():
    assert parse_values("50:130:10", "--speeds-kmh", 0.0, 250.0) == tuple(
        float(v) for v in range(50, 131, 10))
    assert parse_values("0.9, 0.5,0.9", "--mu", 0.0, 1.5) == (0.5, 0.9)
    assert parse_values("10:12:0.5", "--gaps-m", 0.0, 1000.0) == (10.0, 10.5, 11.0, 11.5, 12.0)


@pytest.mark.parametrize("spec, word", [("a:b:c", "neither"), ("50:40:10", "start <= stop"),
                                        ("1:5:0", "step > 0"), ("1:5", "neither"),
                                        ("nan", "--mu"), ("2.0", "--mu"), ("0", "--mu"),
                                        ("", "no values")])
def test_bad_values_name_the_option(spec, word):
    with pytest.raises(ScenarioError, match="--mu") as e:
        parse_values(spec, "--mu", 0.0, 1.5, lo_open=True)
    assert word in str(e.value)


def test_bad_grid_names_the_axis():
    with pytest.raises(ScenarioError, match="speeds_kmh"):
        SweepGrid((-10.0,), (20.0,), (0.9,))
    with pytest.raises(ScenarioError, match="gaps_m"):
        SweepGrid((90.0,), (), (0.9,))


def test_a_point_replaces_speed_gap_and_friction_and_lasts_past_the_obstacle():
    base = load("paper-scenario-2")
    case = point_case("paper-scenario-2", 70.0, 80.0, 0.5)
    sc = case.scenario
    assert sc.ego.speed_kmh == 70.0 and sc.road.friction == 0.5
    assert sc.obstacle[0].x_m == 80.0
    # the other keys and obstacles stay
    assert sc.obstacle[0].change == base.obstacle[0].change
    assert len(sc.obstacle) == len(base.obstacle) and sc.road.left_limit_m == \
        base.road.left_limit_m
    o, v = sc.obstacle[0], 70.0 / 3.6
    t_pass = (80.0 + o.length_m + sc.vehicle.params().length) / (v - o.speed_kmh / 3.6)
    assert sc.scenario.duration_s == pytest.approx(t_pass + SETTLE_S)
    assert point_case("paper-scenario-2", 90.0, 10.0, 0.9).scenario.scenario.duration_s == \
        base.scenario.duration_s  # never shorter than the scenario's own
    # an obstacle as fast as the ego car is never passed: the scenario's own duration
    assert point_case("paper-scenario-2", 50.0, 80.0, 0.9).scenario.scenario.duration_s == \
        base.scenario.duration_s


@pytest.mark.parametrize("name", builtin_names())
def test_every_builtin_gives_sweep_points_its_road_kept(name):
    # a road of [[road.segment]] (s-bend) was refused: its dump also gave the constant curvature
    base = load(name)
    case = point_case(name, 80.0, 35.0, 0.7)
    sc = case.scenario
    assert sc.road.segment == base.road.segment and sc.road.friction == 0.7
    assert sc.obstacle[0].x_m == 35.0 and sc.ego.speed_kmh == 80.0
    s = np.linspace(0.0, min(case.road.length, load_case(name).road.length), 50)
    assert case.road.curvature(s) == pytest.approx(load_case(name).road.curvature(s), abs=1e-9)


def test_the_map_agrees_with_the_planners_last_point_to_steer(small):
    rows = small["rows"]
    assert small["points"] == len(rows) == GRID.size
    assert set(rows[0]) == set(ROW_KEYS)
    for r in rows:
        assert r["obstacles_not_passed"] == 0, r  # every run lasted until past the obstacle
        assert r["steer_limited_s"] is not None and r["peak_steer_rate_radps"] is not None
        lps = r["last_point_to_steer_m"]
        assert lps is not None
        # the planner swerves exactly when the gap leaves room for a manoeuvre
        assert (r["verdict"] == "avoid") == (r["gap_m"] >= lps), r
        if r["verdict"] == "avoid":
            assert r["outcome"] == "avoided" and r["min_clearance_m"] > 0.0, r
        else:  # a Brake: closer than the stopping distance, so it hits, slower
            assert r["gap_m"] < r["last_point_to_brake_m"]
            assert r["outcome"] == "collision" and 0.0 < r["impact_speed_mps"] < \
                r["speed_kmh"] / 3.6
    assert small["counts"]["avoided"] + small["counts"]["collision"] == GRID.size
    by = {b["speed_kmh"]: b for b in small["by_speed"]}
    assert by[90.0]["shortest_avoided_gap_m"] == 25.0 and by[90.0][
        "longest_collision_gap_m"] == 12.0
    # the faster car needs more room, to steer and to brake
    assert by[90.0]["last_point_to_steer_m"] > by[60.0]["last_point_to_steer_m"]
    assert by[90.0]["last_point_to_brake_m"] > by[60.0]["last_point_to_brake_m"]


def test_a_row_is_the_run_of_its_point(small):
    """Sharing one design per speed and friction changes nothing: a point run alone matches."""
    s = run_case(point_case("paper-scenario-1", 90.0, 25.0, 0.9), oracles=False).summary
    (r,) = [r for r in small["rows"] if r["speed_kmh"] == 90.0 and r["gap_m"] == 25.0]
    for k in ("outcome", "verdict", "side", "max_tracking_error_m", "min_clearance_m",
              "peak_lateral_accel_g", "last_point_to_steer_m"):
        assert r[k] == s[k], k


@pytest.mark.parametrize("controller", ["cpc", "lqr-preview"])
def test_low_speed_swerves_stay_within_the_steering_rate(monkeypatch, controller):
    """At 50 km/h a full-grip swerve 20 m ahead at T_min asks the wheel for more than its
    1 rad/s: the paper's planner (no rate bound) hits the limit, and with the CPC leaves ~0.85 m
    of tracking error (the LQ preview law, which sees the wheel's rate in its state, 0.08 m);
    with the design's curvature-rate bound the swerve is slower, within the limit and tracked to
    a few cm. (With the scenario's T_min of 1.25 s: --keep-min-period.)"""
    import swerve.experiments.run as run_mod

    def run():
        (row,) = run_group("paper-scenario-1", 50.0, 0.9, (20.0,), keep_min_period=True,
                           controller=controller)
        return row

    r = run()
    assert r["outcome"] == "avoided" and r["steer_limited_s"] == 0.0
    assert r["peak_steer_rate_radps"] < 1.0 and r["max_tracking_error_m"] < 0.1
    monkeypatch.setattr(run_mod, "curvature_rate_limit", lambda design: float("inf"))
    free = run()
    assert free["outcome"] == "avoided" and free["steer_limited_s"] > 0.0
    # on the limit (steer_limited_s) and never past it; the logged peak (10 ms samples of the
    # wheel behind its 2nd-order actuator) approaches 1 rad/s from below
    assert r["peak_steer_rate_radps"] < free["peak_steer_rate_radps"] <= 1.0 + 1e-9
    assert free["max_tracking_error_m"] > (5.0 if controller == "cpc" else 1.5) * r[
        "max_tracking_error_m"]


def test_the_steering_rate_bound_costs_room():
    """The curvature-rate bound lengthens the quickest swerve: its last point to steer is
    farther than the unbounded one's (the planner alone, same margins: in a run the error-aware
    margin of the unbounded plan, whose linear model does not see the wheel at its rate limit,
    moves it too)."""
    from swerve.control.design import design_cpc
    from swerve.control.design.steering import curvature_rate_limit
    from swerve.planning import EgoState, Obstacle, PlannerConfig, RoadLimits, plan
    from swerve.vehicle import COMPACT_SEDAN, ActuatorParams

    v = 50.0 / 3.6
    d = design_cpc(COMPACT_SEDAN, ActuatorParams(), v=v, mu=0.9)
    road = RoadLimits(left=5.25, right=-1.75)
    ego = EgoState(v=v, length=COMPACT_SEDAN.length, width=COMPACT_SEDAN.width)
    obs = [Obstacle(s=20.0, y=0.0, length=4.5, width=1.8)]
    lps = {}
    for name, rate in (("bounded", curvature_rate_limit(d)), ("free", float("inf"))):
        cfg = PlannerConfig(mu=0.9, T_min=1.25, T_r=d.T_r, rho_rate_max=rate)
        lps[name] = plan(ego, road, obs, cfg).last_point_to_steer_m
    assert lps["free"] < lps["bounded"], lps


def test_a_design_for_another_case_is_refused():
    from swerve.control.design import design_cpc
    from swerve.vehicle import COMPACT_SEDAN, ActuatorParams

    d = design_cpc(COMPACT_SEDAN, ActuatorParams(), v=20.0, mu=0.9)
    with pytest.raises(ValueError, match="design is for v = 20"):
        run_case(point_case("paper-scenario-1", 90.0, 25.0, 0.9), oracles=False, design=d)


@pytest.mark.parametrize("options", [{}, {"keep_min_period": True, "controller": "cpc"}])
def test_dask_workers_give_the_same_rows(options):
    """On the campaign engine's LocalCluster (the sweep's options travel with its chunks) as
    in this process; the rows in the grid's order, friction outermost."""
    pytest.importorskip("distributed")
    grid = SweepGrid((70.0, 90.0), (30.0, 45.0), (0.5, 0.9))
    ticks = []
    par = sweep("paper-scenario-1", grid, workers=2, progress=lambda d, n: ticks.append((d, n)),
                **options)
    ser = sweep("paper-scenario-1", grid, workers=1, **options)
    assert par["rows"] == ser["rows"]
    assert [(r["mu"], r["speed_kmh"], r["gap_m"]) for r in ser["rows"]] == [
        (mu, v, g) for mu in grid.mus for v in grid.speeds_kmh for g in grid.gaps_m]
    assert sorted(ticks) == [(i, 4) for i in range(1, 5)] and par["workers"] == 2
    assert par["T_min_source"] == ("scenario" if options else "design")


def test_a_sweep_is_the_campaign_over_its_three_axes(small, tmp_path):
    """``swerve campaign`` over speed_kmh, gap_m and mu gives the sweep's rows: the same
    points, run the same way (its Parquet rows carry every sweep column)."""
    pytest.importorskip("distributed")
    pytest.importorskip("pyarrow")
    from swerve.experiments.campaign import read_rows, run_campaign
    from swerve.experiments.sweep import sweep_campaign

    camp = sweep_campaign("paper-scenario-1", GRID)
    assert camp.n_points == GRID.size and set(camp.axes) == {"speed_kmh", "gap_m", "mu"}
    run_campaign(camp, tmp_path, workers=1)
    got = {(r["speed_kmh"], r["gap_m"], r["mu"]): {k: r[k] for k in ROW_KEYS}
           for r in read_rows(tmp_path)}
    want = {(r["speed_kmh"], r["gap_m"], r["mu"]): r for r in small["rows"]}
    assert got == want


def test_a_commonroad_file_refused_as_it_stands_gives_refused_rows(tmp_path):
    """A route that must turn inside a junction: every point refused with the importer's
    reason (the file itself is not loaded to make a point's design)."""
    bad = tmp_path / ARG.name
    text = ARG.read_text()
    assert '<successorsStraight ref="8354"/>' in text
    bad.write_text(text.replace('<successorsStraight ref="8354"/>',
                                '<successorsLeft ref="8354"/>'))
    res = sweep(str(bad), SweepGrid((50.0, 70.0), (20.0,), (0.9,)), workers=1)
    assert res["counts"]["refused"] == res["points"] == 2
    for r in res["rows"]:
        assert "turns left inside intersection 8476" in r["message"], r
        assert r["verdict"] is None and r["T_min_s"] is None


def test_commonroad_points_inject_the_obstacle_and_pass_it():
    assert default_mu(ZAM) == 0.9
    near, far = run_group(ZAM, 60.0, 0.9, (40.0, 220.0))
    assert near["outcome"] == far["outcome"] == "avoided"
    assert near["obstacles_not_passed"] == far["obstacles_not_passed"] == 0
    # 220 m is past the mapped road (169 m ahead): the run still lasts until the car has
    # passed it
    assert far["min_clearance_m"] < 1.0


@pytest.mark.parametrize("speed, gap, mu", [(60.0, 40.0, 0.9), (90.0, 25.0, 0.5)])
def test_a_commonroad_point_is_swerve_run_until_passed(tmp_path, speed, gap, mu):
    """What a sweep reports for a CommonRoad point is what the documented ``swerve run``
    gives: the same run (its road is that of the stretch the point drives, so the run needs
    the point's end, --until-passed, not the map's)."""
    (row,) = run_group(ZAM, speed, mu, (gap,))
    res = CliRunner().invoke(app, [
        "run", ZAM, "--speed-kmh", f"{speed:g}", "--mu", f"{mu:g}", "--no-file-obstacles",
        "--obstacle-at-m", f"{gap:g}", "--until-passed", "--out", str(tmp_path), "--json"])
    assert res.exit_code in (0, 1), res.output
    summary = json.loads(res.stdout[res.stdout.index("{"):])
    common = [k for k in ROW_KEYS if k in summary and k != "obstacles_not_passed"]
    assert len(common) >= 15
    assert {k: row[k] for k in common} == {k: summary[k] for k in common}
    assert row["obstacles_not_passed"] == len(summary["obstacles_not_passed"])


@pytest.mark.parametrize("args, name", [
    (["--until-passed"], "--until-passed"),
    (["--until-passed", "--obstacle-at-m", "30", "--duration-s", "5"], "--until-passed"),
    (["--mu", "nan"], "--mu"),
    (["--mu", "0"], "--mu"),
])
def test_bad_commonroad_run_options_exit_2_naming_them(args, name):
    res = CliRunner().invoke(app, ["run", ZAM, *args])
    assert res.exit_code == 2 and name in res.output, res.output


def test_the_commonroad_options_are_refused_for_a_toml_scenario():
    for args in (["--obstacle-at-m", "30"], ["--duration-s", "5"], ["--no-file-obstacles"]):
        res = CliRunner().invoke(app, ["run", "paper-scenario-1", *args])
        assert res.exit_code == 2 and args[0] in res.output and "CommonRoad" in res.output
    # a sweep point's options: only as the run of one
    for args in (["--mu", "0.5"], ["--gap-m", "30"], ["--speed-kmh", "70"],
                 ["--keep-min-period"]):
        res = CliRunner().invoke(app, ["run", "paper-scenario-1", *args])
        assert res.exit_code == 2 and args[0] in res.output and "--until-passed" in res.output
    for args in (["--until-passed", "--gap-m", "nan"], ["--until-passed", "--gap-m", "-1"],
                 ["--until-passed", "--speed-kmh", "0"], ["--until-passed", "--mu", "inf"]):
        res = CliRunner().invoke(app, ["run", "paper-scenario-1", *args])
        assert res.exit_code == 2 and args[1] in res.output, res.output
    for args in (["--gap-m", "30"], ["--keep-min-period"]):  # a TOML file's own
        res = CliRunner().invoke(app, ["run", ZAM, *args])
        assert res.exit_code == 2 and args[0] in res.output and "TOML" in res.output


@pytest.mark.parametrize("keep", [False, True])
def test_a_toml_point_is_swerve_run_until_passed(tmp_path, keep):
    """A TOML scenario's sweep point is ``swerve run SCENARIO --until-passed --speed-kmh V
    --gap-m X --mu MU`` (``--keep-min-period`` as the sweep's): the same run."""
    (row,) = run_group("paper-scenario-1", 70.0, 0.7, (30.0,), keep_min_period=keep)
    res = CliRunner().invoke(app, [
        "run", "paper-scenario-1", "--until-passed", "--speed-kmh", "70", "--gap-m", "30",
        "--mu", "0.7", *(["--keep-min-period"] if keep else []), "--out", str(tmp_path),
        "--json"])
    assert res.exit_code in (0, 1), res.output
    summary = json.loads(res.stdout[res.stdout.index("{"):])
    common = [k for k in ROW_KEYS if k in summary and k != "obstacles_not_passed"]
    assert len(common) >= 15
    assert {k: row[k] for k in common} == {k: summary[k] for k in common}
    assert summary["ended_by"] == "passed"
    # the point's T_min: its own design's, or the file's [planner] min_period_s
    assert (summary["T_min_s"] == load("paper-scenario-1").planner.min_period_s) == keep


def test_files_and_figures(small, tmp_path):
    files = write_sweep(small, tmp_path)
    names = sorted(f.name for f in files)
    assert names == ["sweep.csv", "sweep.json", "sweep_clearance.png", "sweep_map.png",
                     "sweep_tracking.png"]
    js = json.loads((tmp_path / "sweep.json").read_text())
    assert js["rows"] == small["rows"]
    with (tmp_path / "sweep.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == GRID.size and list(rows[0]) == list(ROW_KEYS)
    for f in files:
        if f.suffix == ".png":
            assert f.stat().st_size > 10_000


def test_cli_sweep_writes_the_map(tmp_path):
    res = CliRunner().invoke(app, ["sweep", "paper-scenario-1", "--speeds-kmh", "90",
                                   "--gaps-m", "12,40", "--workers", "1", "--out",
                                   str(tmp_path), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert [r["outcome"] for r in out["rows"]] == ["collision", "avoided"]
    assert (tmp_path / "sweep_map.png").is_file()


@pytest.mark.parametrize("args, word", [
    (["--gaps-m", "50:10:5"], "--gaps-m"),
    (["--speeds-kmh", "0"], "--speeds-kmh"),
    (["--mu", "1.8"], "--mu"),
    (["--workers", "0"], "--workers"),
    (["--plant", "bicycle"], "--plant"),
    (["--controller", "pid"], "controller must be one of"),
    (["no-such-scenario"], "unknown scenario"),
])
def test_cli_bad_input_exits_2_naming_it(args, word, tmp_path):
    res = CliRunner().invoke(app, ["sweep", *args, "--out", str(tmp_path)])
    assert res.exit_code == 2, res.output
    assert word in res.output and "Traceback" not in res.output


def test_cli_sweep_with_another_tracker(small, tmp_path):
    """--controller: every point tracked by it, with its own T_min; sweep.json says which."""
    from swerve.control.design import design_cpc
    from swerve.control.trackers import DEFAULT_TRACKER, tracker_design
    from swerve.vehicle import ActuatorParams

    res = CliRunner().invoke(app, ["sweep", "paper-scenario-1", "--speeds-kmh", "90",
                                   "--gaps-m", "40", "--workers", "1", "--out",
                                   str(tmp_path), "--json", "--controller", "cpc"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["controller"] == "cpc"
    sc = load("paper-scenario-1")
    act = ActuatorParams(sc.actuator.natural_freq_hz, sc.actuator.damping, sc.actuator.delay_s)
    d = tracker_design("cpc", design_cpc(sc.vehicle.params(), act, 25.0, 0.9))
    (row,) = out["rows"]
    assert row["outcome"] == "avoided" and row["T_min_s"] == pytest.approx(d.T_min)
    assert small["controller"] == DEFAULT_TRACKER == "lqr-preview"


def test_each_point_gets_its_own_design_t_min(small):
    """paper-scenario-1 sets min_period_s = 1.25 s (the paper's T_min at 90 km/h, mu 0.9): a
    sweep point at another speed plans with its own design's T_min unless --keep-min-period."""
    from swerve.control.design import design_cpc
    from swerve.control.trackers import tracker_design
    from swerve.vehicle import ActuatorParams

    sc = load("paper-scenario-1")
    assert sc.planner.min_period_s == 1.25
    assert small["T_min_source"] == "design"
    act = ActuatorParams(sc.actuator.natural_freq_hz, sc.actuator.damping, sc.actuator.delay_s)
    for v in GRID.speeds_kmh:
        d = tracker_design(None, design_cpc(sc.vehicle.params(), act, v=v / 3.6, mu=0.9))
        rows = [r for r in small["rows"] if r["speed_kmh"] == v and r["T_min_s"] is not None]
        assert rows and all(r["T_min_s"] == pytest.approx(d.T_min) for r in rows)
    kept = sweep("paper-scenario-1", SweepGrid((60.0,), (40.0,), (0.9,)), workers=1,
                 keep_min_period=True)
    assert kept["T_min_source"] == "scenario"
    assert kept["rows"][0]["T_min_s"] == pytest.approx(1.25)
    assert point_case("paper-scenario-1", 60.0, 40.0, 0.9).scenario.planner.min_period_s is None


def test_keep_min_period_option(tmp_path):
    res = CliRunner().invoke(app, ["sweep", "paper-scenario-1", "--speeds-kmh", "70", "--gaps-m",
                              "40", "--workers", "1", "--keep-min-period", "--json",
                              "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout.strip().splitlines()[-1])
    assert s["T_min_source"] == "scenario" and s["rows"][0]["T_min_s"] == pytest.approx(1.25)
    assert json.loads((tmp_path / "sweep.json").read_text())["T_min_source"] == "scenario"


def test_a_small_sweep_runs_in_this_process_by_default():
    """Below SMALL_GRID points a local cluster's start costs more than a second worker saves:
    the default is 1 worker there, the CPU count (with Dask distributed) from there on."""
    import os

    from swerve.cli.studies import SMALL_GRID, _default_workers

    assert _default_workers(1) == _default_workers(SMALL_GRID - 1) == 1
    pytest.importorskip("distributed")
    assert _default_workers(SMALL_GRID) == (os.cpu_count() or 1)
