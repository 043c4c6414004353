"""End-to-end: the built-in scenarios through `swerve run`, judged on what was executed."""

import csv
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from swerve.cli import app
from swerve.experiments.run import run_scenario
from swerve.report.output import OBSTACLE_COLUMNS, TRAJECTORY_COLUMNS
from swerve.scenarios.builtin import load
from swerve.scenarios.schema import Scenario

runner = CliRunner()


@pytest.fixture(scope="module")
def run1(tmp_path_factory):
    out = tmp_path_factory.mktemp("s1")
    res = runner.invoke(app, ["run", "paper-scenario-1", "--out", str(out), "--json"])
    return res, out


def test_scenario_1_avoids_the_obstacle(run1):
    res, out = run1
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout.strip())
    assert s == json.loads((out / "summary.json").read_text())
    assert s["outcome"] == "avoided" and s["verdict"] == "avoid"
    assert s["min_clearance_m"] > 0.0
    assert s["road_departure_m"] == 0.0
    assert s["ttc_s"] == pytest.approx(25.0 / 25.0, rel=1e-6)  # 25 m at 90 km/h
    for key in ("policy", "side", "last_point_to_brake_m", "last_point_to_steer_m",
                "max_tracking_error_m", "rms_tracking_error_m", "peak_lateral_accel_g",
                "peak_sideslip_deg", "replans", "plan_latency_us", "vehicle"):
        assert key in s
    assert set(s["plan_latency_us"]) == {"median", "max"}
    assert s["vehicle"] == {"length_m": 4.671, "width_m": 1.83}


def test_scenario_1_files(run1):
    _, out = run1
    with (out / "trajectory.csv").open() as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == TRAJECTORY_COLUMNS
    t = np.array([float(r[0]) for r in rows[1:]])
    assert np.all(np.diff(t) <= 0.01 + 1e-9)  # >= 100 Hz
    x0, y0 = float(rows[1][1]), float(rows[1][2])
    # centre of the footprint at t = 0: half a car behind the front bumper at the origin
    assert x0 == pytest.approx(-4.671 / 2, abs=1e-6) and y0 == pytest.approx(0.0, abs=1e-9)
    with (out / "obstacles.csv").open() as fh:
        orows = list(csv.reader(fh))
    assert tuple(orows[0]) == OBSTACLE_COLUMNS
    assert len(orows) - 1 == len(t)  # one obstacle on every row time
    assert float(orows[1][1 + 1]) == pytest.approx(25.0 + 4.5 / 2)  # x of its centre
    for f in ("top_view.png", "yaw_rate.png", "curvature.png", "tracking_error.png",
              "steering.png", "lateral_acceleration.png", "report.html"):
        assert (out / f).stat().st_size > 5000, f


def test_scenario_2_replans_and_avoids(tmp_path):
    r = run_scenario(load("paper-scenario-2"))
    s = r.summary
    assert s["outcome"] == "avoided"
    assert s["replans"] >= 1
    assert s["min_clearance_m"] > 0.0 and s["road_departure_m"] == 0.0
    triggers = [e.trigger for e in r.events]
    assert any("re-plan" in tr for tr in triggers)
    # the re-planned reference is continuous in curvature at the switch (preview continuity)
    # one 10 ms step moves a sinusoid of period >= T_min by at most rho_max w dt (~5 %)
    rho_max = r.events[0].verdict.rho_max
    for name in ("kappa_ref", "kappa"):
        assert np.max(np.abs(np.diff(r.sim.arrays[name]))) < 0.1 * rho_max, name


def test_fig20_bandwidth_aware_tracks_markedly_better(tmp_path):
    res = runner.invoke(app, ["run", "paper-fig20", "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout.strip())
    st = json.loads((tmp_path / "static-only" / "summary.json").read_text())
    assert s["outcome"] == "avoided"
    assert st["max_tracking_error_m"] > 2.0 * s["max_tracking_error_m"]
    assert (tmp_path / "static-only" / "top_view.png").exists()


def test_a_run_that_ends_before_the_obstacle_says_so(tmp_path):
    """An outcome judged before the car got past an obstacle is flagged, not silently passed."""
    short = Scenario.from_dict({"scenario": {"duration_s": 2.0}, "obstacle": [{"x_m": 60.0}]})
    s = run_scenario(short).summary
    assert s["outcome"] == "avoided" and s["obstacles_not_passed"] == [0]
    full = Scenario.from_dict({"scenario": {"duration_s": 5.0}, "obstacle": [{"x_m": 60.0}]})
    assert run_scenario(full).summary["obstacles_not_passed"] == []
    # stopped before it (braked) is not "not passed": the car is no longer closing on it
    stop = Scenario.from_dict({"ego": {"speed_kmh": 30.0}, "planner": {"policy": "brake-first"},
                               "obstacle": [{"x_m": 40.0}]})
    s = run_scenario(stop).summary
    assert s["outcome"] == "braked" and s["obstacles_not_passed"] == []
    sc_file = tmp_path / "short.toml"
    sc_file.write_text('[scenario]\nduration_s = 2.0\n[[obstacle]]\nx_m = 60.0\n')
    res = runner.invoke(app, ["run", str(sc_file), "--out", str(tmp_path / "out")])
    assert res.exit_code == 0 and "not passed at the end" in res.output


def test_unavoidable_obstacle_brakes_not_crashes():
    sc = Scenario.from_dict({"ego": {"speed_kmh": 90.0}, "obstacle": [{"x_m": 5.0}],
                             "road": {"left_limit_m": 1.75}})
    r = run_scenario(sc)
    assert r.summary["verdict"] == "brake"
    assert r.summary["outcome"] == "collision"  # 5 m at 90 km/h: braking cannot stop it
    assert r.summary["impact_speed_mps"] > 0.0
    v = r.sim.arrays["v"]
    assert v[-1] < v[0]  # it braked, and the logs go on after the contact


def test_braking_on_a_bend_keeps_the_car_on_its_path():
    """Nothing avoids an obstacle 25 m ahead on a 200 m bend at 90 km/h: the car brakes, less
    than mu g while the bend needs grip, and stays on the road without spinning."""
    from swerve.vehicle.actuator import BrakeParams
    from swerve.vehicle.params import COMPACT_SEDAN

    sc = Scenario.from_dict({"road": {"curvature_1pm": 0.005}, "obstacle": [{"x_m": 25.0}]})
    r = run_scenario(sc)
    s = r.summary
    assert s["verdict"] == "brake"
    assert s["road_departure_m"] == 0.0
    assert s["peak_sideslip_deg"] < 2.0  # full mu g here spun the car (side slip 85 deg)
    v = r.sim.arrays["v"]
    assert v[-1] < 1.0  # to (near) standstill
    # the Brake's predicted impact speed assumes the cornering-limited brake the car gets (at
    # its speed when braking starts; the limit rises as it slows), so it is not optimistic
    i = int(np.searchsorted(r.sim.arrays["t"], s["first_contact_s"]))
    assert v[i] <= s["impact_speed_mps"] < v[0]
    # the brake request: below mu g on the bend, mu g on a straight path
    a_bend = BrakeParams.cornering_limit(25.0, 0.005, 0.9, COMPACT_SEDAN)
    assert 0.0 < a_bend < 0.9 * 9.81
    assert BrakeParams.cornering_limit(25.0, 0.0, 0.9, COMPACT_SEDAN) == 0.9 * 9.81
    assert BrakeParams.cornering_limit(25.0, 0.05, 0.9, COMPACT_SEDAN) == 0.0  # bend takes all


def test_no_threat_when_the_obstacle_is_beside_the_lane():
    sc = Scenario.from_dict({"obstacle": [{"x_m": 30.0, "y_m": -4.0}],
                             "road": {"right_limit_m": -6.0}})
    s = run_scenario(sc).summary
    assert s["outcome"] == "no_threat"


def test_invalid_file_exits_2_with_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[road]\nfriction = -1.0\n[[obstacle]]\n")
    res = runner.invoke(app, ["run", str(bad)])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "road.friction" in lines[0]


def test_scenarios_lists_the_builtins():
    res = runner.invoke(app, ["scenarios"])
    assert res.exit_code == 0
    from swerve.scenarios.builtin import builtin_names

    names = builtin_names()
    assert {"paper-scenario-1", "paper-scenario-2", "paper-fig20", "s-bend"} <= set(names)
    assert len([ln for ln in res.stdout.splitlines() if ln.strip()]) == len(names)


def test_curved_road_run_in_one_cartesian_frame():
    k = 1.0 / 300.0
    sc = Scenario.from_dict({"road": {"curvature_1pm": k}, "obstacle": [{"x_m": 40.0}],
                             "scenario": {"duration_s": 4.0}})
    r = run_scenario(sc)
    cx, cy, yaw = r.to_output(*r.ego_centre)
    # origin at the ego front bumper at t = 0, x along the initial heading
    assert cx[0] == pytest.approx(-4.671 / 2, abs=1e-9)
    assert cy[0] == pytest.approx(0.0, abs=1e-9) and yaw[0] == pytest.approx(0.0, abs=1e-12)
    assert r.summary["outcome"] in ("avoided", "braked")
    assert r.summary["min_clearance_m"] > 0.0
    # the obstacle's centre is on the lane's arc, d ahead of the bumper along the road; in the
    # bumper frame the arc starts at the bumper's station with the road heading there
    ox, oy, _ = r.to_output(*r.obstacle_log[0])
    d = 40.0 + 4.5 / 2
    assert np.hypot(ox[0], oy[0]) == pytest.approx(2 / k * np.sin(k * d / 2), abs=1e-3)
