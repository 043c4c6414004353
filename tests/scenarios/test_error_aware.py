"""``[planner] error_aware``: the clearance the planner promises is the clearance the car gets
on the default plant, or the verdict is Brake."""

import functools

import numpy as np
import pytest

from swerve.experiments.run import case_from_scenario, run_case
from swerve.planning import Avoid, Brake
from swerve.scenarios.schema import Scenario
from swerve.units import G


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


def test_a_slide_is_a_warning_saying_when_and_whether_a_swerve_was_flown():
    import types

    from swerve.sim.judge import SLIP_LOST_DEG, _slip_warning
    from swerve.sim.result import SimResult

    t = np.arange(0.0, 3.0, 0.01)
    beta = np.radians(np.where(t < 1.5, 0.2, 1.0) * np.minimum(t / 1.5, 1.0) * 28.0)
    res = SimResult(arrays={"t": t, "beta": beta, "v": np.full_like(t, 30.0),
                            "kappa": np.full_like(t, 0.003)})
    calm = SimResult(arrays={**res.arrays, "beta": 0.5 * np.radians(SLIP_LOST_DEG) + 0 * t})
    avoid = types.SimpleNamespace(verdict=Avoid.__new__(Avoid), t_effect=1.0)
    swerved = types.SimpleNamespace(events=[avoid])
    brake = types.SimpleNamespace(verdict=Brake.__new__(Brake), t_effect=0.5)
    kept = types.SimpleNamespace(events=[brake])
    assert _slip_warning(calm, kept, 0.3) == []
    (w,) = _slip_warning(res, swerved, 0.3)
    assert "28 deg" in w and "from 1.50 s" in w and "manoeuvre was not flown" in w
    (w,) = _slip_warning(res, kept, 0.3)
    share = 100.0 * 30.0 ** 2 * 0.003 / (0.3 * G)
    assert "before any swerve" in w and "with the brake requested" in w
    assert f"{share:.0f} % of mu g" in w
    late = types.SimpleNamespace(events=[types.SimpleNamespace(verdict=avoid.verdict,
                                                                t_effect=2.0)])
    (w,) = _slip_warning(res, late, 0.3)  # the swerve came after the slide began
    assert "before any swerve" in w and "brake" not in w
    # sliding from the first row (a start curve the settle could not hold); that row's
    # projection reads the lane straight (before its first sample): the next rows' curvature
    spun = SimResult(arrays={**res.arrays, "beta": np.radians(28.0) + 0 * t,
                             "kappa": np.where(t > 0.0, 0.003, 0.0)})
    (w,) = _slip_warning(spun, kept, 0.3)
    assert "from the start (it did not settle" in w and f"{share:.0f} % of mu g" in w


def test_a_car_that_cannot_hold_its_lane_is_said_to_have_slid_before_any_swerve():
    """124 km/h on a 300 m bend at mu 0.46 (86 % of mu g to corner): the default tracker
    loses the car in its lane before the planner acts; the report says so, not that a
    manoeuvre was flown badly."""
    sc = Scenario.from_dict({
        "scenario": {"name": "edge", "duration_s": 4.0},
        "road": {"friction": 0.46, "left_limit_m": 5.25, "right_limit_m": -1.75,
                 "curvature_1pm": -0.0033},
        "ego": {"speed_kmh": 124.0}, "obstacle": [{"x_m": 200.0}]})
    s = run_case(case_from_scenario(sc), oracles=False).summary
    slid = [w for w in s["warnings"] if "side slip" in w]
    assert s["peak_sideslip_deg"] > 10.0 and len(slid) == 1
    assert "before any swerve" in slid[0] and "keeping its lane" in slid[0]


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
