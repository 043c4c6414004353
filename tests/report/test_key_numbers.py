"""report.html's key numbers read as words with units; the oracles' disagreement is a red row."""

import re

import pytest

from swerve.report.html import write_report
from swerve.report.key_numbers import DISAGREE, key_lines

FULL = {
    "outcome": "avoided", "verdict": "avoid", "policy": "steer-first", "side": "left",
    "ttc_s": 1.0, "last_point_to_brake_m": 32.06, "last_point_to_steer_m": 11.83,
    "max_tracking_error_m": 0.1484, "rms_tracking_error_m": 0.0521,
    "peak_lateral_accel_g": 0.7213, "peak_sideslip_deg": 2.09, "min_clearance_m": 0.1912,
    "road_departure_m": 0.0, "replans": 3, "plan_latency_us": {"median": 45.2, "max": 120.4},
    "T_min_s": 1.2631, "T_r_s": 0.2029, "plant": "single-track", "planner": {"y_safe_m": 0.3},
    "ended_by": "map_end", "duration_s": 8.27,
    "oracles": {"swerve_collision_free": True, "swerve_on_road": True,
                "commonroad_collision_free": True, "commonroad_on_road": True, "agree": True,
                "commonroad": {"collision": {"first_contact_s": None, "obstacle_id": None},
                               "road": {"first_departure_s": None}}},
}
DISAGREEING = {
    "outcome": "avoided", "min_clearance_m": 0.02, "road_departure_m": 0.0,
    "oracles": {"swerve_collision_free": True, "swerve_on_road": True,
                "commonroad_collision_free": False, "commonroad_on_road": True, "agree": False,
                "disagreement": {"swerve": "collision-free", "commonroad": "contact",
                                 "obstacle_id": 399, "t_s": 0.97},
                "commonroad": {"collision": {"first_contact_s": 0.9712, "obstacle_id": 399,
                                             "contact_confirmed": True},
                               "road": {"first_departure_s": None}}},
}
REAR_ENDED = {
    "outcome": "collision", "road_departure_m": 0.0, "first_contact_s": 3.4,
    "collisions": [{"obstacle_id": 12, "t_s": 3.4, "kind": "struck_from_behind",
                    "relative_speed_mps": 4.21},
                   {"obstacle_id": 7, "t_s": 2.5, "kind": "side", "relative_speed_mps": None}],
    "oracles": {"swerve_collision_free": False, "swerve_on_road": True,
                "commonroad_collision_free": None, "commonroad_on_road": None,
                "commonroad_error": "not run"},
}
SPARSE = {
    "outcome": "no_threat", "verdict": None, "side": None, "ttc_s": None,
    "last_point_to_brake_m": None, "last_point_to_steer_m": None, "min_clearance_m": None,
    "replans": 0, "plan_latency_us": {"median": None, "max": None}, "T_min_s": None,
    "plant": None, "oracles": {"swerve_collision_free": True, "swerve_on_road": True,
                               "commonroad_collision_free": None, "commonroad_on_road": None,
                               "commonroad_error": "commonroad extra not installed (x)"},
}
SUMMARIES = [FULL, DISAGREEING, REAR_ENDED, SPARSE, {}]


def _rows(s) -> dict[str, str]:
    return {label: text for label, text, _ in key_lines(s)}


def test_the_key_numbers_read_as_words_with_units():
    r = _rows(FULL)
    assert r["clearance"] == "min clearance 0.19 m, planned 0.30 m"
    assert r["tracking"] == "max tracking error 0.148 m, RMS 0.052 m"
    assert r["time to collision"] == "1.00 s at the first plan"
    assert r["last points"] == "last point to brake 32.1 m, to steer 11.8 m"
    assert r["lateral"] == "peak lateral acceleration 0.72 g, peak side slip 2.1 deg"
    assert r["plans"] == "3 re-plans, plan latency median 45 us, max 120 us"
    assert r["controller"] == "T_min 1.263 s, T_r 0.203 s"
    assert r["run ended"] == "end of the mapped road at 8.3 s"
    assert r["road"] == "stayed inside the road limits"
    assert r["outcome"].startswith("avoided by steering left")
    assert r["swerve oracle"] == "collision-free, on the road"
    assert r["CommonRoad drivability checker"] == "collision-free, on the road"
    assert "oracles disagree" not in r


def test_planned_margin_from_the_top_level_or_omitted():
    assert _rows({"min_clearance_m": 0.5, "y_safe_m": 0.25})["clearance"] == \
        "min clearance 0.50 m, planned 0.25 m"
    assert _rows({"min_clearance_m": 0.5})["clearance"] == "min clearance 0.50 m"


def test_a_disagreement_names_who_said_what_when():
    lines = key_lines(DISAGREEING)
    rows = {label: (text, css) for label, text, css in lines}
    assert rows["CommonRoad drivability checker"][0] == "contact with obstacle 399 at 0.97 s"
    assert rows["swerve oracle"][0] == "collision-free, on the road"
    text, css = rows["oracles disagree"]
    assert css == DISAGREE
    assert "CommonRoad" in text and "swerve" in text
    assert "obstacle 399" in text and "0.97 s" in text


def test_an_off_road_disagreement():
    s = {"road_departure_m": 0.0,
         "oracles": {"swerve_collision_free": True, "swerve_on_road": True,
                     "commonroad_collision_free": True, "commonroad_on_road": False,
                     "agree": False, "commonroad": {"road": {"first_departure_s": 8.271}}}}
    r = _rows(s)
    assert r["CommonRoad drivability checker"] == "off the road from 8.27 s"
    assert "off the road from 8.27 s" in r["oracles disagree"]


def test_no_disagreement_row_unless_both_ran():
    s = {"oracles": {"swerve_collision_free": True, "swerve_on_road": True,
                     "commonroad_collision_free": None, "commonroad_on_road": None,
                     "agree": False, "commonroad_error": "not run"}}
    r = _rows(s)
    assert "oracles disagree" not in r
    assert r["CommonRoad drivability checker"] == "not run"


@pytest.mark.parametrize("err,text", [
    ("not run", "not run"),
    ("not run (--no-oracles)", "not run: --no-oracles"),
    ("commonroad extra not installed (No module named 'commonroad')",
     "not run: commonroad extra not installed (No module named 'commonroad')"),
    ("ValueError: bad lanelet 3", "error: ValueError: bad lanelet 3"),
])
def test_a_checker_that_gave_no_verdict(err, text):
    s = {"oracles": {"swerve_collision_free": True, "swerve_on_road": True,
                     "commonroad_collision_free": None, "commonroad_on_road": None,
                     "commonroad_error": err}}
    assert _rows(s)["CommonRoad drivability checker"] == text


def test_collisions_one_line_each_and_the_follower_note():
    lines = key_lines(REAR_ENDED)
    coll = [text for label, text, _ in lines if label == "collision"]
    assert coll == ["side contact with obstacle 7 at 2.50 s",
                    "struck from behind by obstacle 12 at 3.40 s, 4.2 m/s relative"]
    notes = [text for label, text, _ in lines if label == "note"]
    assert len(notes) == 1 and "do not react to the ego car" in notes[0]
    r = _rows(REAR_ENDED)
    assert r["swerve oracle"] == "collision with obstacle 7 at 2.50 s"
    assert "note" not in _rows({"collisions": [{"obstacle_id": 1, "t_s": 1.0, "kind": "front"}]})


@pytest.mark.parametrize("by,text", [
    ("duration", "end of the scenario duration at 8.3 s"),
    ("recording_end", "end of the recorded obstacle data at 8.3 s"),
    ("standstill", "the ego car at a standstill at 8.3 s"),
    ("passed", "the ego car past the obstacle (a sweep point) at 8.3 s"),
    ("plant_error", "the plant left its modelled range at 8.3 s (beta 40 deg)"),
])
def test_how_the_run_ended(by, text):
    s = {"ended_by": by, "duration_s": 8.27, "plant_error": "beta 40 deg"}
    assert _rows(s)["run ended"] == text


@pytest.mark.parametrize("s", SUMMARIES)
def test_no_none_and_no_dict_dumps(s):
    for label, text, css in key_lines(s):
        assert text and label
        assert "None" not in text and "{" not in text and "}" not in text, (label, text)
        assert "nan" not in text and "inf" not in text.replace("inside", "")
        assert css in ("", "disagree", "note")


@pytest.mark.parametrize("s", SUMMARIES)
def test_numbers_carry_units(s):
    unitless = {"plans": r"\d+ re-plans?"}  # a count has no unit
    for label, text, _ in key_lines(s):
        body = re.sub(r"obstacle \d+", "obstacle", text)  # an id has no unit
        body = re.sub(unitless.get(label, "^$"), "", body)
        body = body.replace("T_min", "").replace("T_r", "").replace("A9", "")
        for m in re.finditer(r"\d+(\.\d+)?(?P<rest>\S*\s*\S*)", body):
            rest = m.group("rest").strip(" ,;()")
            assert re.match(r"(m/s|m|s|g|deg|us)\b", rest), (label, text)


def test_sparse_summary_is_worded():
    r = _rows(SPARSE)
    assert r["time to collision"].startswith("none")
    assert r["last points"].startswith("none")
    assert r["clearance"] == "min clearance none"
    assert r["plans"] == "no re-plans, plan latency none (no plan made)"
    assert "plant" not in r
    assert key_lines({}) == []


def _html(tmp_path, **kw):
    out = write_report(tmp_path / "report.html", "swerve run: t", "avoided", {"outcome": "x"},
                       [], **kw)
    return out.read_text()


def test_the_disagreement_row_is_red_in_the_html(tmp_path):
    page = _html(tmp_path, key_lines=key_lines(DISAGREEING))
    row = re.search(r"<tr class='disagree'><th>oracles disagree</th><td>([^<]*)</td></tr>", page)
    assert row and "obstacle 399" in row.group(1)
    css = re.search(r"tr\.disagree th,tr\.disagree td\{([^}]*)\}", page)
    assert css and "color:#b3261e" in css.group(1)
    assert "contact with obstacle 399 at 0.97 s" in page
    assert page.count("<table class='key-lines'>") == 1
    assert "<details>" in page  # the raw summary, folded away


def test_text_is_escaped_and_the_old_table_stays_without_key_lines(tmp_path):
    page = _html(tmp_path, key_lines=[("a<b", "x & <y>", "")])
    assert "a&lt;b" in page and "x &amp; &lt;y&gt;" in page
    old = _html(tmp_path)
    assert "<table class='key-lines'>" not in old
    assert "<caption>Key numbers</caption><tr><th>outcome" in old


def test_a_section_may_carry_key_lines(tmp_path):
    page = _html(tmp_path, sections=[("static", key_lines(FULL), []), ("raw", {"k": 1.5}, [])])
    assert page.count("<table class='key-lines'>") == 1
    assert "<th>k</th><td>1.5</td>" in page


def test_numpy_scalars_are_numbers():
    np = pytest.importorskip("numpy")
    r = _rows({"replans": np.int64(2), "min_clearance_m": np.float32(0.25)})
    assert r["plans"] == "2 re-plans"
    assert r["clearance"] == "min clearance 0.25 m"


def test_a_released_brake_is_said_in_the_outcome_row():
    r = _rows({"outcome": "braked", "verdict": "brake", "brake_released_s": [2.314]})
    assert r["outcome"] == ("braked, last plan: braking, brake released at 2.31 s (down to the "
                            "threat's speed)")
    assert "released" not in _rows({"outcome": "braked", "brake_released_s": []})["outcome"]


def test_the_planner_ceiling_is_said_with_the_controller():
    r = _rows({"T_min_s": 1.26, "T_r_s": 0.2, "accel_ceiling": 0.83,
               "accel_ceiling_validated": {"plant": "commonroad-mb", "trials": []}})
    assert r["controller"] == ("T_min 1.260 s, T_r 0.200 s; planner ceiling 0.83 x mu g "
                               "(validated on the commonroad-mb plant)")
    r = _rows({"T_min_s": 1.26, "T_r_s": 0.2, "accel_ceiling": 0.94,
               "accel_ceiling_validated": None})
    assert r["controller"].endswith("planner ceiling 0.94 x mu g (the paper's budget)")
