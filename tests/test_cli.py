import json

from typer.testing import CliRunner

from swerve.cli import app

runner = CliRunner()


def test_help_lists_the_commands():
    res = runner.invoke(app, ["--help"])
    assert res.exit_code == 0
    for cmd in ("demo", "bench"):
        assert cmd in res.output


def test_bench_sim_json_is_one_line(monkeypatch):
    import swerve.bench.sim as b

    monkeypatch.setattr(b, "SIM_SECONDS", 1)
    res = runner.invoke(app, ["bench", "sim", "--json", "--repeats", "1"])
    assert res.exit_code == 0, res.output
    lines = [ln for ln in res.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1
    obj = json.loads(lines[0])
    assert set(obj) >= {"sim_seconds", "builtin", "commonroad_std", "realtime_factor_builtin",
                        "speedup_vs_commonroad_std"}
    assert obj["builtin"]["median_s"] > 0


def test_design_json_has_the_public_keys():
    res = runner.invoke(app, ["design", "--json", "--speed-kmh", "90", "--mu", "0.9"])
    assert res.exit_code == 0, res.output
    obj = json.loads(res.stdout.strip())
    want = {
        "yaw_loop": {"kp", "ki", "crossover_hz", "phase_margin_deg", "gain_margin_db",
                     "bandwidth_hz"},
        "preview": {"T_r_s", "valid_bandwidth_hz", "T_min_s"},
        "lateral_loop": {"K_e", "f_z_hz", "f_p_hz", "crossover_hz", "phase_margin_deg"},
        "input_loop": {"crossover_hz", "phase_margin_deg", "gain_margin_db"},
    }
    for block, keys in want.items():
        assert keys <= set(obj[block]), block
    assert obj["preview"]["T_min_s"] == 1.0 / obj["preview"]["valid_bandwidth_hz"]


def test_design_bad_input_exits_2_naming_the_field():
    res = runner.invoke(app, ["design", "--actuator-delay", "-0.1"])
    assert res.exit_code == 2
    assert "delay" in res.output
    res = runner.invoke(app, ["design", "--vehicle", "tractor"])
    assert res.exit_code == 2
    assert "preset" in res.output


def test_demo_writes_a_figure(tmp_path):
    res = runner.invoke(app, ["demo", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "dlc_tracking.png").stat().st_size > 10_000
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["max_error_m"] < 0.5
