"""Benchmarks, reported as ratios against a baseline run in the same process."""

from __future__ import annotations

import statistics
import time

SIM_SECONDS = 10


def _closed_loop_run(plant_name: str, design, path, v: float) -> float:
    from swerve.control.cpc import CurvaturePreviewController
    from swerve.sim import simulate
    from swerve.vehicle import make_plant

    plant = make_plant(plant_name, design.vehicle, design.actuator, mu=design.mu)
    ctrl = CurvaturePreviewController.from_design(design)
    t0 = time.perf_counter()
    simulate(plant, ctrl, path, duration=SIM_SECONDS, v0=v)
    return time.perf_counter() - t0


def bench_sim(repeats: int = 7) -> dict:
    """10 s closed loop (1 kHz plant, 100 Hz CPC) on the dlc: built-in plant vs CommonRoad STD."""
    from swerve.control.design import design_cpc
    from swerve.road import double_lane_change
    from swerve.vehicle import COMPACT_SEDAN, ActuatorParams

    v = 25.0
    design = design_cpc(COMPACT_SEDAN, ActuatorParams(), v=v, mu=1.0)
    path = double_lane_change(90.0)
    _closed_loop_run("single-track", design, path, v)  # warm-up: numba compilation
    builtin = [_closed_loop_run("single-track", design, path, v) for _ in range(repeats)]
    res: dict = {"sim_seconds": SIM_SECONDS,
                 "builtin": {"median_s": statistics.median(builtin), "runs": repeats}}
    try:
        std = [_closed_loop_run("commonroad-std", design, path, v)
               for _ in range(max(1, min(repeats, 3)))]
        res["commonroad_std"] = {"median_s": statistics.median(std), "runs": len(std)}
    except (ImportError, ValueError):  # the commonroad extra is not installed
        res["commonroad_std"] = None
    b = res["builtin"]["median_s"]
    res["realtime_factor_builtin"] = SIM_SECONDS / b
    res["speedup_vs_commonroad_std"] = (
        res["commonroad_std"]["median_s"] / b if res["commonroad_std"] else None
    )
    return res
