"""``swerve demo``: the curvature preview controller on the built-in double lane change."""

from __future__ import annotations

import json
from pathlib import Path

from swerve.control.cpc import CurvaturePreviewController
from swerve.control.design import design_cpc
from swerve.road import double_lane_change
from swerve.sim import simulate
from swerve.units import kmh_to_mps
from swerve.vehicle import COMPACT_SEDAN, ActuatorParams, make_plant


def run_demo(out: Path, speed_kmh: float = 90.0, mu: float = 1.0) -> list[Path]:
    """Design the CPC for the speed, drive the 0.8 g ``dlc`` on the default plant, write files."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    v = kmh_to_mps(speed_kmh)
    actuator = ActuatorParams()
    design = design_cpc(COMPACT_SEDAN, actuator, v=v, mu=mu)
    ctrl = CurvaturePreviewController.from_design(design)
    path = double_lane_change(speed_kmh)
    plant = make_plant("single-track", COMPACT_SEDAN, actuator, mu=mu)
    res = simulate(plant, ctrl, path, duration=min(path.length / v, 30.0), v0=v)
    from swerve.report.sim_plots import plot_tracking

    fig = plot_tracking(res, path, out / "dlc_tracking.png",
                        title=f"CPC on the 0.8 g double lane change at {speed_kmh:g} km/h, "
                              f"mu {mu:g} (single-track plant)")
    csv = res.to_csv(out / "trajectory.csv")
    summary = {"maneuver": "dlc", "speed_kmh": speed_kmh, "mu": mu, "controller": "cpc",
               "plant": plant.name, **res.metrics().to_dict(),
               "T_r_s": design.T_r, "T_min_s": design.T_min}
    js = out / "summary.json"
    js.write_text(json.dumps(summary, indent=2))
    return [fig, csv, js]
