"""What ``swerve run`` writes: summary.json, trajectory.csv, obstacles.csv, figures, report."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

TRAJECTORY_COLUMNS = ("t_s", "x_m", "y_m", "yaw_rad", "v_mps", "beta_rad", "yaw_rate_radps",
                      "yaw_rate_ref_radps", "steer_rad", "e_cg_m", "ay_mps2",
                      "curvature_ref_1pm")
OBSTACLE_COLUMNS = ("t_s", "id", "x_m", "y_m", "yaw_rad", "length_m", "width_m")


def write_trajectory(run, path: Path) -> Path:
    """trajectory.csv: the ego footprint centre and the loop's signals, one row per log time."""
    a = run.sim.arrays
    cx, cy, yaw = run.to_output(*run.ego_centre)
    cols = [a["t"], cx, cy, yaw, a["v"], a["beta"], a["r"], a["r_ref"], a["delta"], a["e_cg"],
            a["a_y"], a["kappa"]]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(TRAJECTORY_COLUMNS)
        w.writerows(np.column_stack(cols).tolist())
    return path


def write_obstacles(run, path: Path) -> Path:
    """obstacles.csv: every obstacle of the scenario, tracked or not, its footprint centre and
    yaw at every row time of trajectory.csv at which it is on the map."""
    t = run.sim.arrays["t"]
    logs = {tr.id: run.to_output(*run.obstacle_log[tr.id]) for tr in run.tracks}
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(OBSTACLE_COLUMNS)
        for k in range(len(t)):
            for tr in run.tracks:
                x, y, yaw = logs[tr.id]
                if not np.isfinite(x[k]):
                    continue  # not on the map at this time
                w.writerow([float(t[k]), tr.id, float(x[k]), float(y[k]), float(yaw[k]),
                            tr.length, tr.width])
    return path


def write_summary(run, out_dir: str | Path) -> Path:
    """summary.json of a run."""
    js = Path(out_dir) / "summary.json"
    js.write_text(json.dumps(run.summary, indent=2, allow_nan=False))
    return js


def write_data(run, out_dir: str | Path) -> Path:
    """summary.json, trajectory.csv and obstacles.csv: what a run must never lose (written
    before any oracle runs)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    js = write_summary(run, out)
    write_trajectory(run, out / "trajectory.csv")
    write_obstacles(run, out / "obstacles.csv")
    return js


def write_run(run, out_dir: str | Path, label: str = "") -> tuple[list[tuple[Path, str]], Path]:
    """Write the files of one run into ``out_dir``; returns the figures and summary path."""
    from swerve.report.run_plots import plot_run

    out = Path(out_dir)
    js = write_data(run, out)
    write_commonroad_files(run, out)
    figs = plot_run(run, out, label=label)
    return figs, js


def write_commonroad_files(run, out: Path) -> list[Path]:
    """commonroad_solution.xml and commonroad_scenario.xml (skipped without the extra)."""
    try:
        from swerve.scenarios.commonroad_export import write_commonroad
    except ImportError:
        return []
    return write_commonroad(run, out)


def write_all(run, out_dir: str | Path, static_run=None) -> Path:
    """Files, figures and report.html of a run (and of the Fig. 20 static-only run)."""
    from swerve.control.design import design_summary_json
    from swerve.report.html import write_report
    from swerve.report.key_numbers import key_lines

    out = Path(out_dir)
    figs, _ = write_run(run, out)
    sections = []
    if static_run is not None:
        sfigs, _ = write_run(static_run, out / "static-only", label="static constraints only")
        sections.append(("Static-constraints-only plan (piecewise-constant curvature, same "
                         "shift, same controller)", key_lines(static_run.summary), sfigs))
    title = f"swerve run: {run.scenario.scenario.name}"
    return write_report(out / "report.html", title, run.summary["outcome"],
                        _key_numbers(run.summary), figs, design=design_summary_json(run.design),
                        sections=sections, key_lines=key_lines(run.summary))


def _key_numbers(s: dict) -> dict:
    keys = ("outcome", "verdict", "policy", "side", "ttc_s", "last_point_to_brake_m",
            "last_point_to_steer_m", "max_tracking_error_m", "rms_tracking_error_m",
            "peak_lateral_accel_g", "peak_sideslip_deg", "min_clearance_m", "road_departure_m",
            "replans", "plan_latency_us", "T_min_s", "T_r_s", "plant", "ended_by")
    return {k: s.get(k) for k in keys}
