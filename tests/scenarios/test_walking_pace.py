"""`swerve run` from walking pace: a plan (avoid or brake), never an input error."""

import json

import pytest
from typer.testing import CliRunner

from swerve.cli import app

runner = CliRunner()


@pytest.mark.parametrize("kmh", [5, 10, 15, 20])
def test_low_speed_run_plans(tmp_path, kmh):
    f = tmp_path / "slow.toml"
    f.write_text(f"[scenario]\nduration_s = 4.0\n[ego]\nspeed_kmh = {kmh}\n"
                 f"[[obstacle]]\nx_m = 8.0\n")
    res = runner.invoke(app, ["run", str(f), "--out", str(tmp_path / "out"), "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout.strip())
    assert s["verdict"] in ("avoid", "brake")
    # 8 m ahead at <= 20 km/h: either the swerve or the stop keeps the car off the obstacle,
    # and both oracles say so
    assert s["outcome"] in ("avoided", "braked"), s["outcome"]
    assert s["collisions"] == []
    o = s["oracles"]
    assert o["swerve_collision_free"] and o["commonroad_collision_free"] and o["agree"]


def test_below_the_floor_is_an_input_error_naming_the_field(tmp_path):
    f = tmp_path / "crawl.toml"
    f.write_text("[ego]\nspeed_kmh = 3\n")
    res = runner.invoke(app, ["run", str(f), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2
    assert "ego.speed_kmh" in res.output and "5" in res.output
