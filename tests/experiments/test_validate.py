import json

import pytest
from typer.testing import CliRunner

from swerve.cli import app
from swerve.experiments.validation import iso3888_path
from swerve.vehicle import COMPACT_SEDAN

KEYS = {"controller", "maneuver", "speed_kmh", "max_error_m", "rms_error_m", "peak_ay_g",
        "peak_beta_deg", "peak_steer_rate_radps", "passed"}


def test_validation_json_matches_the_schema(tmp_path):
    res = CliRunner().invoke(app, ["validate", "--controllers", "cpc,lqr-preview", "--maneuvers",
                                   "dlc,iso3888-1", "--speeds", "60", "--out", str(tmp_path),
                                   "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout.strip())
    assert doc == json.loads((tmp_path / "validation.json").read_text())
    rows = doc["results"]
    assert len(rows) == 4
    for r in rows:
        assert KEYS <= set(r)
        assert r["speed_kmh"] == 60 and isinstance(r["speed_kmh"], int)
        assert r["controller"] in ("cpc", "lqr-preview")
        assert (r["passed"] is None) == (r["maneuver"] == "dlc")
        assert 0.0 < r["max_error_m"] < 1.0
        assert r["default"] is (r["controller"] == "lqr-preview")  # swerve run's tracker
    for f in ("validation.md", "validation.html", "max_error_dlc.png", "iso3888_speed.png"):
        assert (tmp_path / f).exists(), f


def test_unknown_controller_exits_2():
    res = CliRunner().invoke(app, ["validate", "--controllers", "cpc,fuzzy"])
    assert res.exit_code == 2 and "fuzzy" in res.output


@pytest.mark.parametrize("kmh", [50.0, 80.0])
def test_iso_path_threads_the_gates_itself(kmh):
    course, path = iso3888_path(COMPACT_SEDAN, kmh / 3.6, T_min=1.27)
    g = course.gates()
    for x0, x1, yl, yr in g:
        ss = path.s[(path.x >= x0) & (path.x <= x1)]
        _, ys, _ = path.pose(ss)
        # the reference centre line stays inside every gate with room for half the car
        assert ys.max() <= yl - 0.5 * COMPACT_SEDAN.width + 0.25
        assert ys.min() >= yr + 0.5 * COMPACT_SEDAN.width - 0.25
