"""``swerve export c``: one line of JSON naming the files, exit 2 naming the bad option."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from swerve.cli import app
from swerve.control.trackers import DEFAULT_TRACKER
from swerve.export.c_controller import FILES
from swerve.export.c_lqr import LQR_FILES
from swerve.export.c_planner import PLANNER_FILES

runner = CliRunner()


def test_export_c_json_names_the_files(table, tmp_path):
    # table: the session's designs are made first (90 km/h, mu 0.9 among them), so this reads
    out = tmp_path / "c"
    res = runner.invoke(app, ["export", "c", "--speed-kmh", "90", "--mu", "0.9", "--out",
                              str(out), "--json", "--controller", "cpc"])
    assert res.exit_code == 0, res.output
    lines = [ln for ln in res.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1
    obj = json.loads(lines[0])
    files = FILES + PLANNER_FILES  # the controller, and the planner beside it
    assert obj == {"out": str(out), "files": [str(out / f) for f in files], "designs": 1}
    assert sorted(p.name for p in out.iterdir()) == sorted(files)
    tables = (out / "swerve_cpc_tables.h").read_text()
    assert "90 km/h, mu 0.9" in tables and "compact-sedan" in tables


@pytest.mark.parametrize("how", ["default", "named"])
def test_export_c_lqr_preview_json_names_its_files(tmp_path, how):
    # the default tracker is swerve run's: lqr-preview, its files beside the planner's
    assert DEFAULT_TRACKER == "lqr-preview"
    out = tmp_path / "c"
    named = ["--controller", "lqr-preview"] if how == "named" else []
    res = runner.invoke(app, ["export", "c", "--speed-kmh", "90", "--mu", "0.8,0.9", "--out",
                              str(out), "--json", *named])
    assert res.exit_code == 0, res.output
    lines = [ln for ln in res.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1
    files = LQR_FILES + PLANNER_FILES
    assert json.loads(lines[0]) == {"out": str(out), "files": [str(out / f) for f in files],
                                    "designs": 2}
    assert sorted(p.name for p in out.iterdir()) == sorted(files)  # no swerve_cpc file
    tables = (out / "swerve_lqr_tables.h").read_text()
    assert "mu 0.8" in tables and "mu 0.9" in tables and "compact-sedan" in tables
    assert "#define SWERVE_LQR_N_MU 2 " in (out / "swerve_lqr.h").read_text()


@pytest.mark.parametrize(("args", "option"), [
    (["--speed-kmh", "nan"], "--speed-kmh"),
    (["--speed-kmh", "0"], "--speed-kmh"),
    (["--schedule", "30:20:10"], "--schedule"),
    (["--speed-kmh", "90", "--schedule", "30:160:10"], "--schedule"),
    (["--mu", "-0.1"], "--mu"),
    (["--mu", "0.5,x"], "--mu"),
    (["--vehicle", "tractor"], "--vehicle"),
    (["--actuator-delay", "-0.1"], "--actuator-delay"),
    (["--controller", "cpc-ff"], "--controller"),
    (["--controller", "pid"], "--controller"),
    (["--controller", "lqr-preview", "--mu", "2"], "--mu"),
])
def test_bad_input_exits_2_naming_the_option(tmp_path, args, option):
    res = runner.invoke(app, ["export", "c", "--out", str(tmp_path / "c"), *args])
    assert res.exit_code == 2, res.output
    msg = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert len(msg) == 1 and option in msg[0], res.output
    assert not (tmp_path / "c").exists()
