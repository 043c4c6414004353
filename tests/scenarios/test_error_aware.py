"""``[planner] error_aware``: the clearance the planner promises is the clearance the car gets
on the default plant, or the verdict is Brake."""

import functools

import pytest

from swerve.experiments.run import case_from_scenario, run_case
from swerve.scenarios.schema import Scenario


def _case(kmh: float, gap: float, mu: float, error_aware: bool, controller: str | None = None):
    return case_from_scenario(Scenario.from_dict({
        "scenario": {"name": "p", "duration_s": 6.0}, "road": {"friction": mu,
                                                               "left_limit_m": 5.25},
        "ego": {"speed_kmh": kmh}, "planner": {"error_aware": error_aware},
        "controller": {"name": controller}, "obstacle": [{"x_m": gap}]}))


@functools.cache
def _plain(kmh: float, gap: float, mu: float) -> dict:
    return run_case(_case(kmh, gap, mu, False, "cpc"), oracles=False).summary


# points of the paper-scenario-1 grid where the paper's planner and CPC (no margin) cleared by
# less than y_safe - 0.01 m on the default plant (measured: 0.20 and 0.23 m)
@pytest.mark.parametrize("controller", ["cpc", "lqr-preview"])
@pytest.mark.parametrize("kmh, gap, mu", [(70, 25, 0.5), (90, 40, 0.5)])
def test_error_aware_clearance_holds_or_it_brakes(kmh, gap, mu, controller):
    plain = _plain(kmh, gap, mu)
    s = run_case(_case(kmh, gap, mu, True, controller), oracles=False).summary
    assert plain["outcome"] == "avoided" and plain["tracking_margin_m"] == 0.0
    assert plain["min_clearance_m"] < plain["y_safe_m"] - 0.01  # what the margin is for
    if s["verdict"] == "avoid":
        assert s["outcome"] == "avoided"
        # where the margin it needed did not fit (braking could not avoid the collision), the
        # run warns and the shortfall is what it may lose in clearance or beyond the road edge
        short = s["tracking_margin_needed_m"] - s["tracking_margin_m"]
        assert (short > 0.005) == any("tracking margin" in w for w in s["warnings"])
        if short > 0.005:  # the least bad swerve: its own predicted error still clears
            assert s["predicted_tracking_error_m"] <= s["y_safe_m"] + s["tracking_margin_m"]
        else:
            assert s["tracking_margin_m"] >= s["predicted_tracking_error_m"] - 0.005
        assert s["min_clearance_m"] >= s["y_safe_m"] - 0.01 - max(short, 0.0)
        assert s["road_departure_m"] <= max(short, 0.0)
    else:
        assert s["verdict"] == "brake"


def test_cpc_ff_plans_without_the_cpc_model():
    case = _case(90, 60, 0.9, True).with_controller("cpc-ff")
    s = run_case(case, oracles=False).summary
    assert s["controller"] == "cpc-ff" and s["tracking_margin_m"] == 0.0
    assert s["predicted_tracking_error_m"] is None


def test_a_slide_is_a_warning():
    from swerve.sim.judge import SLIP_LOST_DEG, _slip_warning

    assert _slip_warning(0.5 * SLIP_LOST_DEG) == []
    (w,) = _slip_warning(28.5)
    assert "28 deg" in w and "slid or spun" in w


def test_the_run_table_shows_the_margin(tmp_path):
    from typer.testing import CliRunner

    from swerve.cli import app

    f = tmp_path / "p.toml"
    f.write_text('[scenario]\nduration_s = 3.0\n[[obstacle]]\nx_m = 50.0\n')
    res = CliRunner().invoke(app, ["run", str(f), "--out", str(tmp_path / "out")],
                             env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    line = next(ln for ln in res.output.splitlines() if "tracking margin / needed" in ln)
    s = __import__("json").loads((tmp_path / "out" / "summary.json").read_text())
    assert f"{s['tracking_margin_m']:.3g} m" in line and s["tracking_margin_m"] > 0.0
