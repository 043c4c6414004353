"""Test protocols as built-ins: ISO 3888-2 (swerve validate) and the Euro NCAP campaigns."""

import json

import numpy as np
import pytest
from shapely.geometry import box
from typer.testing import CliRunner

from swerve.cli import app
from swerve.errors import ParameterError
from swerve.experiments.validation import LEAD_IN, _room, iso3888_2_path
from swerve.road import ISO3888_2_SECTIONS, iso3888_2_course
from swerve.vehicle import COMPACT_SEDAN

# ---------------------------------------------------------------- ISO 3888-2


@pytest.mark.parametrize("w", [1.5, 1.83, 2.2])
def test_iso3888_2_course_has_the_protocol_dimensions(w):
    course = iso3888_2_course(w, x_start=5.0)
    (a0, a1, al, ar), (b0, b1, bl, br), (c0, c1, cl, cr) = course.gates()
    assert ISO3888_2_SECTIONS == (12.0, 13.5, 11.0, 12.5, 12.0)
    assert course.length == pytest.approx(61.0)
    assert (a0, a1 - a0) == pytest.approx((5.0, 12.0))  # entry lane
    assert b0 - a1 == pytest.approx(13.5) and b1 - b0 == pytest.approx(11.0)  # change, side
    assert c0 - b1 == pytest.approx(12.5) and c1 - c0 == pytest.approx(12.0)  # back, exit
    assert al - ar == pytest.approx(1.1 * w + 0.25) and al == pytest.approx(-ar)
    assert bl - br == pytest.approx(w + 1.0)
    assert br == pytest.approx(al + 1.0)  # side lane's right limit 1 m left of the entry's left
    assert cl - cr == pytest.approx(max(1.3 * w + 0.25, 3.0))
    assert cr == pytest.approx(ar)  # on the entry lane's line (right limits aligned)
    cc = iso3888_2_course(w, exit_align="centre").gates()[2]
    assert cc[2] == pytest.approx(-cc[3])


def test_iso3888_2_course_rejects_bad_input():
    with pytest.raises(ParameterError, match="vehicle_width"):
        iso3888_2_course(0.0)
    with pytest.raises(ParameterError, match="exit_align"):
        iso3888_2_course(1.8, exit_align="left")


def test_a_footprint_leaving_the_course_is_caught():
    course = iso3888_2_course(1.83)
    (_, _, al, ar), (b0, b1, bl, br), _ = course.gates()
    inside_entry = box(2.0, ar + 0.05, 6.0, al - 0.05)
    inside_side = box(b0 + 1.0, br + 0.1, b0 + 5.0, bl - 0.1)
    assert course.contains_footprint([inside_entry, inside_side])
    cut_corner = box(b0 + 1.0, br - 0.2, b0 + 5.0, br + 1.6)  # over the side lane's right cones
    too_far_left = box(2.0, al - 1.0, 6.0, al + 0.01)
    assert course.footprint_violations([inside_entry, cut_corner, too_far_left]) == [1, 2]
    # between the lanes (free section) anything goes
    assert course.contains_footprint([box(b0 - 6.0, -5.0, b0 - 5.0, 5.0)])


@pytest.mark.parametrize("kmh", [30.0, 60.0])
def test_iso3888_2_path_keeps_its_footprint_inside(kmh):
    v = kmh / 3.6
    course, path = iso3888_2_path(COMPACT_SEDAN, v, T_min=1.0)
    assert course.gates()[0][0] == LEAD_IN
    g = course.gates()
    for x0, x1, yl, yr in g:
        _, ys, _ = path.pose(path.s[(path.x >= x0) & (path.x <= x1)])
        assert ys.max() <= yl - 0.5 * COMPACT_SEDAN.width
        assert ys.min() >= yr + 0.5 * COMPACT_SEDAN.width
    assert abs(path.kappa).max() * v * v <= 0.94 * 9.81 + 1e-6  # the planner's margin


def test_iso3888_2_room_is_negative_for_an_overlap():
    from swerve.planning.maneuver import solve_maneuver

    course = iso3888_2_course(COMPACT_SEDAN.width)
    v = 50 / 3.6
    ms = [solve_maneuver(v, 1.0, 3.5, 9.0 / v**2), solve_maneuver(v, 1.0, -3.2, 9.0 / v**2)]
    room, _ = _room(ms, v, course, COMPACT_SEDAN, np.array([-10.0, 0.0, 10.0]))
    assert room[2, 0] == -np.inf  # the second would start before the first ends


def test_validate_iso3888_2_reports_the_highest_speed_passed(tmp_path):
    res = CliRunner().invoke(app, ["validate", "--controllers", "lqr-preview", "--maneuvers",
                                   "iso3888-2", "--speeds", "50,60,65", "--out", str(tmp_path),
                                   "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout.strip())
    rows = {r["speed_kmh"]: r for r in doc["results"]}
    assert [rows[s]["passed"] for s in (50, 60, 65)] == [True, True, False]
    assert all(r["maneuver"] == "iso3888-2" for r in rows.values())
    assert doc["highest_passed_kmh"] == {"iso3888-2": {"lqr-preview": 60}}
    md = (tmp_path / "validation.md").read_text()
    assert "iso3888-2: highest speed passed" in md
    assert "| lqr-preview (swerve run's default) | 60 |" in md
    assert (tmp_path / "iso3888_2_speed.png").stat().st_size > 10_000  # the course's figure
    assert "ISO 3888-2: highest speed passed" in (tmp_path / "validation.html").read_text()


def test_highest_passed_is_per_course_and_controller():
    from swerve.experiments.validation import Row, highest_passed

    def row(c, m, s, ok):
        return Row(c, m, s, 0.1, 0.1, 0.5, 1.0, 1.0, ok, False)

    rows = [row("a", "iso3888-2", 40.0, True), row("a", "iso3888-2", 45.0, True),
            row("a", "iso3888-2", 50.0, False), row("b", "iso3888-2", 40.0, False),
            row("a", "dlc", 90.0, None)]
    assert highest_passed(rows) == {"iso3888-2": {"a": 45.0, "b": None}}


# ---------------------------------------------------------------- Euro NCAP AES


def test_euroncap_aes_is_a_builtin_with_the_protocol_points():
    from swerve.experiments.campaign import BUILTIN_CAMPAIGNS, PROTOCOLS, load_campaign
    from swerve.scenarios.builtin import load

    assert "euroncap-aes" in BUILTIN_CAMPAIGNS
    camp = load_campaign("euroncap-aes")
    assert camp.name == "euroncap-aes" and camp.plant == "single-track"
    assert camp.scenario == str(PROTOCOLS / "euroncap-ccrs.toml")
    # CCRs speeds 10-80 km/h in 5 km/h steps, -50 % and +50 % overlap
    assert camp.axes == {"speed_kmh": tuple(float(v) for v in range(10, 81, 5)),
                         "overlap": (-0.5, 0.5)}
    assert camp.n_points == 30
    sc = load(camp.scenario)
    target = sc.obstacle[0]
    assert len(sc.obstacle) == 1 and target.speed_kmh == 0.0  # stationary
    assert target.y_m == sc.ego.lateral_offset_m == 0.0  # in the ego lane
    assert sc.road.friction >= 0.9
    assert sc.road.right_limit_m < -3.5 and sc.road.left_limit_m > 3.5  # room either side
    assert "Euro NCAP" in camp.text and "Simplified" in camp.text  # source and simplifications


@pytest.mark.parametrize("overlap", [-0.5, 0.5])
def test_overlap_offsets_the_target_by_a_fraction_of_the_ego_width(overlap):
    from swerve.experiments.campaign import PROTOCOLS, _case

    case = _case(str(PROTOCOLS / "euroncap-ccrs.toml"), {"speed_kmh": 50.0, "overlap": overlap})
    assert case.scenario.obstacle[0].y_m == pytest.approx(overlap * COMPACT_SEDAN.width)
    assert case.scenario.obstacle[0].x_m == 40.0


@pytest.mark.parametrize(("text", "msg"), [
    ("overlap = [1.5]", "axes.overlap values must be in [-1, 1]"),
    ("overlap = [0.5, 0.5]", "axes.overlap repeats"),
    ("overlap = 'a:b'", "axes.overlap"),
])
def test_a_bad_overlap_axis_names_it(tmp_path, text, msg):
    from swerve.errors import ScenarioError
    from swerve.experiments.campaign import load_campaign

    f = tmp_path / "c.toml"
    f.write_text(f"[campaign]\nscenario = 'paper-scenario-1'\n[axes]\n{text}\n")
    with pytest.raises(ScenarioError, match=msg.replace("[", r"\[").replace("]", r"\]")):
        load_campaign(f)


def test_an_unknown_campaign_name_lists_the_builtins():
    res = CliRunner().invoke(app, ["campaign", "euroncap-nosuch"])
    assert res.exit_code == 2 and "euroncap-aes" in res.output


def test_a_slice_of_euroncap_aes_runs_and_is_scored(tmp_path):
    """50 km/h at both overlaps (the car swerves away from the target's side, no impact), and
    one point detected too late (impact speed scored)."""
    import dataclasses

    from swerve.experiments.campaign import load_campaign, read_rows, run_campaign

    camp = load_campaign("euroncap-aes")
    tiny = dataclasses.replace(camp, axes={"speed_kmh": (50.0,), "overlap": (-0.5, 0.5),
                                           "detection_delay_s": (0.0, 2.6)})
    res = run_campaign(tiny, tmp_path, workers=1)
    assert res["points"] == res["done"] == 4
    rows = {(r["overlap"], r["detection_delay_s"]): r for r in read_rows(tmp_path)}
    for ov, side in ((-0.5, "left"), (0.5, "right")):
        r = rows[(ov, 0.0)]
        assert r["outcome"] == "avoided" and r["side"] == side, r
        assert r["contact_speed_mps"] is None and r["min_clearance_m"] > 0.0
    late = rows[(-0.5, 2.6)]
    assert late["outcome"] == "collision", late
    assert 0.0 < late["contact_speed_mps"] <= 50 / 3.6 + 1e-6  # executed, braked below 50
    assert (tmp_path / "campaign.json").exists() and (tmp_path / "campaign.html").exists()


# ---------------------------------------------------------------- Euro NCAP CCFhol


@pytest.mark.parametrize(("kmh", "shift_len"), [(50, 44.0), (70, 60.0)])
def test_euroncap_ccfhol_target_shifts_3p5_m_over_the_protocol_length(kmh, shift_len):
    from swerve.experiments.campaign import PROTOCOLS, load_campaign
    from swerve.scenarios.builtin import load

    camp = load_campaign(f"euroncap-ccfhol-{kmh}")
    assert camp.scenario == str(PROTOCOLS / f"euroncap-ccfhol-{kmh}-base.toml")
    assert camp.axes == {"speed_kmh": (float(kmh),)} and camp.n_points == 1
    sc = load(camp.scenario)
    t = sc.obstacle[0]
    v = kmh / 3.6
    assert sc.ego.speed_kmh == kmh and t.speed_kmh == -kmh  # oncoming at the same speed
    assert t.y_m == 3.5 and t.lateral_speed_mps == 0.0  # in the oncoming lane at first
    times = [c.at_s for c in t.change]
    vys = [c.lateral_speed_mps for c in t.change]
    assert vys[-1] == 0.0
    shift = sum(vy * (t1 - t0) for vy, t0, t1 in zip(vys[:-1], times[:-1], times[1:],
                                                     strict=True))
    assert shift == pytest.approx(-3.5, abs=2e-3)  # 3.5 m into the ego lane
    assert (times[-1] - times[0]) * v == pytest.approx(shift_len, abs=0.05)  # over 44 / 60 m
    steps = np.diff([0.0, *vys]) / np.diff([times[0] - (times[1] - times[0]), *times])
    assert np.abs(steps).max() <= 1.5 + 1e-3  # the 1.5 m/s^2 bound, between the steps' means
    # the shift ends when the two would meet head-on
    assert t.x_m / (2 * v) == pytest.approx(times[-1], abs=1e-3)


def test_euroncap_ccfhol_runs_both_tests_each_on_its_own_target_path(tmp_path):
    # the single campaign the protocol names: its axis is the scenario, each speed's own base
    from swerve.experiments.campaign import PROTOCOLS, load_campaign, read_rows, run_campaign

    camp = load_campaign("euroncap-ccfhol")
    assert camp.axes == {"scenario": ("euroncap-ccfhol-50-base.toml",
                                      "euroncap-ccfhol-70-base.toml")}
    assert camp.source_of({"scenario": "euroncap-ccfhol-70-base.toml"}) == str(
        PROTOCOLS / "euroncap-ccfhol-70-base.toml")
    res = run_campaign(camp, tmp_path, workers=1)
    assert res["points"] == res["done"] == 2
    rows = {r["scenario"]: r for r in read_rows(tmp_path)}
    r50, r70 = (rows[f"euroncap-ccfhol-{kmh}-base.toml"] for kmh in (50, 70))
    assert (r50["speed_kmh"], r70["speed_kmh"]) == (50.0, 70.0)  # each base's own speed
    # 50 km/h: swerves right of the target cutting into its lane, untouched, re-planning as
    # the target's path unfolds
    assert r50["outcome"] == "avoided" and r50["side"] == "right", r50
    assert r50["contact_speed_mps"] is None and r50["replans"] >= 1
    assert r70["outcome"] in ("avoided", "braked", "collision") and r70["replans"] >= 1
    assert (r70["contact_speed_mps"] is None) == (r70["outcome"] != "collision")


def test_a_scenario_axis_names_a_bad_scenario(tmp_path):
    from swerve.errors import ScenarioError
    from swerve.experiments.campaign import load_campaign

    for axis, word in (('["no-such-scenario"]', "no-such-scenario"), ("[1, 2]", "axes.scenario"),
                       ('["paper-scenario-1", "paper-scenario-1"]', "axes.scenario")):
        p = tmp_path / "c.toml"
        p.write_text(f"[campaign]\n[axes]\nscenario = {axis}\n")
        with pytest.raises(ScenarioError, match=word):
            load_campaign(p)

