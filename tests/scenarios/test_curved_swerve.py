"""After a swerve on a curved road the car holds its target lane (the reference follows the
lane at the plan's final offset, whose curvature is kappa / (1 - kappa y))."""

import numpy as np
import pytest

from swerve.experiments.run import run_scenario
from swerve.scenarios.schema import Scenario


@pytest.mark.parametrize(("plant", "ctl", "kappa"), [
    ("single-track", "cpc", 0.004), ("single-track", "cpc", -0.004),
    ("single-track", "cpc-ff", 0.004), ("single-track", "cpc-ff", -0.004),
    ("commonroad-mb", "cpc", -0.004)])
def test_target_lane_is_held_for_10_s_after_a_swerve(plant, ctl, kappa):
    # a 3.5 m lane change to the left (the obstacle leaves no room for less), 250 m radius
    sc = Scenario.from_dict({
        "road": {"curvature_1pm": kappa, "left_limit_m": 3.5 + 1.83 / 2, "right_limit_m": -1.75},
        "obstacle": [{"x_m": 45.0, "y_m": 1.0, "width_m": 2.2}],
        "scenario": {"duration_s": 15.0}, "controller": {"name": ctl}})
    r = run_scenario(sc, plant=plant)
    assert r.summary["outcome"] == "avoided"
    ev = [e for e in r.events if e.verdict.__class__.__name__ == "Avoid"][-1]
    m = ev.verdict.maneuver
    assert m.y_lim > 3.3
    a = r.sim.arrays
    _, e = r.road.to_frenet(a["x"], a["y"])
    t_end = ev.t_effect + m.t0 + m.t_end
    # from 2 s after the manoeuvre's end (the tracking error of the swerve itself has decayed)
    # for 10 s: within 0.1 m of the target offset (the CoG's; cog_to_centre x heading ~ 0)
    w = (a["t"] >= t_end + 2.0) & (a["t"] <= t_end + 12.0)
    assert a["t"][-1] >= t_end + 12.0
    assert np.max(np.abs(e[w] - m.y_lim)) < 0.1
