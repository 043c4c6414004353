"""``swerve demo`` and ``swerve design``: the CPC design and its figures."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from swerve.cli.app import _fail, _print_json, app, err
from swerve.errors import SwerveError
from swerve.units import kmh_to_mps


@app.command()
def demo(
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("out/demo"),
    speed_kmh: Annotated[float, typer.Option(help="Test speed [km/h].")] = 90.0,
) -> None:
    """Closed-loop double lane change on the default plant; writes a figure and a CSV."""
    from swerve.experiments.demo import run_demo

    try:
        files = run_demo(out, speed_kmh)
    except SwerveError as e:
        _fail(e)
    for f in files:
        err.print(f"wrote {f}")


@app.command()
def design(
    vehicle: Annotated[str, typer.Option(help="Vehicle preset.")] = "compact-sedan",
    speed_kmh: Annotated[float, typer.Option(help="Design speed [km/h].")] = 90.0,
    mu: Annotated[float, typer.Option(help="Road friction.")] = 0.9,
    actuator_delay: Annotated[float, typer.Option(help="Actuator delay T_act [s].")] = 0.06,
    actuator_hz: Annotated[float, typer.Option(help="Actuator natural frequency [Hz].")] = 4.1,
    actuator_damping: Annotated[float, typer.Option(help="Actuator damping ratio.")] = 0.203,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    plots: Annotated[Path | None, typer.Option(help="Write the design figures here.")] = None,
    plant: Annotated[str, typer.Option(help="Plant the planner's ceiling is validated on "
                                            "(the car as simulated).")] = "single-track",
    controller: Annotated[str | None, typer.Option(
        help="The tracker the planner's T_min and ceiling are for: lqr-preview (swerve run's "
             "default), cpc or cpc-ff.")] = None,
) -> None:
    """Design the curvature preview controller: loops, margins, T_r, f_bw and T_min; the
    tracker swerve run follows the plan with (its bandwidth and T_min), and the planner's
    lateral-acceleration ceiling where that tracker is validated to track."""
    from swerve.control.design import design_cpc, design_summary_json
    from swerve.control.design.steering import curvature_rate_limit, steer_rate_per_curvature_rate
    from swerve.control.trackers import DEFAULT_TRACKER, MODELLED, check_tracker, tracker_design
    from swerve.sim.ceiling import U_MAX, validated_ceiling
    from swerve.vehicle import PLANTS, ActuatorParams, get_preset

    try:
        import math

        if not (math.isfinite(speed_kmh) and 0.0 < speed_kmh <= 540.0):
            raise SwerveError(f"--speed-kmh must be in (0, 540] km/h, got {speed_kmh!r}")
        veh = get_preset(vehicle)
        act = ActuatorParams(natural_freq_hz=actuator_hz, damping=actuator_damping,
                             delay_s=actuator_delay)
        if plant not in PLANTS:
            raise SwerveError(f"--plant must be one of {', '.join(PLANTS)}, got {plant!r}")
        name = check_tracker(controller or DEFAULT_TRACKER)
        d = design_cpc(veh, act, v=kmh_to_mps(speed_kmh), mu=mu)
        td = tracker_design(name, d)
        ceiling = validated_ceiling(td, plant) if name in MODELLED else None
    except SwerveError as e:
        _fail(e)
    summary = design_summary_json(d)
    summary["tracker"] = {
        **(td.to_dict() if td is not d else {
            "name": name, "valid_bandwidth_hz": d.f_bw, "T_min_s": d.T_min, "T_r_s": d.T_r}),
        "steer_rate_per_curvature_rate_radm": steer_rate_per_curvature_rate(td),
        "rho_rate_max_1pms": curvature_rate_limit(td)}
    summary["planner_ceiling"] = (
        {**ceiling.to_dict(), "g": ceiling.u * mu, "text": ceiling.describe(mu)}
        if ceiling is not None else
        {"accel_ceiling": U_MAX, "plant": plant, "holds": None, "trials": [], "g": U_MAX * mu,
         "text": f"{U_MAX:g} x mu g (the paper's budget: {name} has no closed-loop model to "
                 f"validate a ceiling with)"})
    if plots is not None:
        from swerve.report.design_plots import plot_design

        for f in plot_design(d, plots):
            err.print(f"wrote {f}")
    if json_out:
        _print_json(summary)
        return
    _print_design(summary)


def _print_design(s: dict) -> None:
    from rich.table import Table

    y, p, lat, inp = s["yaw_loop"], s["preview"], s["lateral_loop"], s["input_loop"]
    t = Table(title=f"CPC design: {s.get('vehicle', '')} at {s.get('speed_kmh', 0):g} km/h, "
                    f"mu {s.get('mu', 0):g}")
    t.add_column("loop")
    t.add_column("result")
    t.add_row("yaw rate R_r", f"kp {y['kp']:.4g}, ki {y['ki']:.4g}; crossover "
              f"{y['crossover_hz']:.2f} Hz, PM {y['phase_margin_deg']:.1f} deg, GM "
              f"{y['gain_margin_db']:.1f} dB, bandwidth {y['bandwidth_hz']:.2f} Hz")
    t.add_row("preview", f"T_r {p['T_r_s']:.3f} s, valid bandwidth "
              f"{p['valid_bandwidth_hz']:.3f} Hz, T_min {p['T_min_s']:.3f} s")
    t.add_row("lateral R_e", f"K_e {lat['K_e']:.4g}, f_z {lat['f_z_hz']:.3f} Hz, f_p "
              f"{lat['f_p_hz']:.3f} Hz; crossover {lat['crossover_hz']:.2f} Hz, PM "
              f"{lat['phase_margin_deg']:.1f} deg")
    t.add_row("input (broken at steering)", f"crossover {inp['crossover_hz']:.2f} Hz, PM "
              f"{inp['phase_margin_deg']:.1f} deg, GM {inp['gain_margin_db']:.1f} dB")
    st = s.get("steering")
    if st:
        t.add_row("steering rate", f"{st['steer_rate_per_curvature_rate_radm']:.3g} rad/s per "
                  f"1/(m s) of curvature rate; planner bound rho_rate_max "
                  f"{st['rho_rate_max_1pms']:.3g} 1/(m s) ({st['rate_use']:g} x "
                  f"{st['max_steer_rate_radps']:g} rad/s)")
    tr = s.get("tracker")
    if tr:
        allow = ("" if "dead_time_allowance_s" not in tr else
                 f"; gains designed for {1e3 * tr['designed_for_dead_time_s']:.0f} ms of dead "
                 f"time (the actuator's + {1e3 * tr['dead_time_allowance_s']:.0f} ms)")
        from swerve.control.trackers import DEFAULT_TRACKER

        dflt = " (swerve run's default)" if tr["name"] == DEFAULT_TRACKER else ""
        t.add_row(f"tracker {tr['name']}{dflt}",
                  f"valid bandwidth {tr['valid_bandwidth_hz']:.3f} Hz, T_min {tr['T_min_s']:.3f} "
                  f"s; rho_rate_max {tr['rho_rate_max_1pms']:.3g} 1/(m s){allow}")
    c = s.get("planner_ceiling")
    if c:
        t.add_row("planner ceiling", c["text"])
    Console().print(t)
    for n in s.get("notes", []):
        Console().print(f"- {n}")
