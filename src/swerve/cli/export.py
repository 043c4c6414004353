"""``swerve export c``: the designed tracker's run-time (``lqr-preview``, swerve run's default,
or the paper's CPC) as dependency-free C99, the planner beside it."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from swerve.cli.app import _fail, _print_json, app, err
from swerve.control.trackers import DEFAULT_TRACKER
from swerve.errors import SwerveError
from swerve.units import mps_to_kmh

export_app = typer.Typer(no_args_is_help=True, help="The designed controller for the car: "
                         "generated code, equal to swerve's own runtime.")
app.add_typer(export_app, name="export")

DEFAULT_SCHEDULE = "30:160:10"
"""Speeds [km/h] of the gain schedule unless --speed-kmh or --schedule says otherwise."""
DEFAULT_MU = "0.3:1.0:0.1"
"""Frictions of the gain schedule unless --mu says otherwise."""
EXPORTABLE = ("lqr-preview", "cpc")
"""The trackers ``swerve export c`` can write (the default: swerve run's, DEFAULT_TRACKER)."""


@export_app.command("c")
def export_c(
    out: Annotated[Path, typer.Option(help="Output folder (the files are written flat in it).")],
    vehicle: Annotated[str, typer.Option(help="Vehicle preset.")] = "compact-sedan",
    speed_kmh: Annotated[float | None, typer.Option(
        help="One design speed [km/h] (instead of --schedule).")] = None,
    schedule: Annotated[str | None, typer.Option(
        help=f"Design speeds [km/h] of the gain schedule: START:STOP:STEP or a list "
             f"(default {DEFAULT_SCHEDULE}).")] = None,
    mu: Annotated[str, typer.Option(
        help="Road frictions of the schedule: START:STOP:STEP or a list.")] = DEFAULT_MU,
    actuator_delay: Annotated[float, typer.Option(help="Actuator delay T_act [s].")] = 0.06,
    controller: Annotated[str, typer.Option(
        help=f"The tracker to export: {' or '.join(EXPORTABLE)} (default: swerve run's, "
             f"{DEFAULT_TRACKER}).")] = DEFAULT_TRACKER,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Write the tracker's run-time as C99. lqr-preview (swerve run's default): swerve_lqr.h,
    swerve_lqr.c and swerve_lqr_tables.h, one LQ preview design per friction at the top speed
    (its schedule spans the speeds), its gains at the design's speeds and at every speed given,
    linear in speed and in friction between them; one swerve_lqr_step per 10 ms control
    period. cpc: the CPC's (Fig. 3, eq. 8-11) swerve_cpc.h, swerve_cpc.c and
    swerve_cpc_tables.h, one design per (speed, friction), the gains scheduled between them;
    one swerve_cpc_step per period. Beside either the planner (section III, Algorithm 1):
    swerve_planner.h and swerve_planner.c, one swerve_plan per detection, its configuration
    (friction, T_min, T_r, the car, the limits) given at run time."""
    from swerve.export import (
        build_lqr_table,
        build_table,
        write_c,
        write_lqr,
        write_planner,
    )
    from swerve.units import kmh_to_mps

    try:
        veh, act, speeds, mus = _inputs(vehicle, speed_kmh, schedule, mu, actuator_delay,
                                        controller)
        vs = [kmh_to_mps(v) for v in speeds]
        if controller == "lqr-preview":
            table = _designed(f"designing {len(mus)} LQ preview trackers",
                              lambda p: build_lqr_table(veh, act, vs, mus, progress=p))
            files = write_lqr(table, out) + write_planner(out)
            done = (f"{table.size} LQ preview design(s) at {mps_to_kmh(table.v_design):g} "
                    f"km/h, one per friction; gains at {len(table.speeds)} speed(s), "
                    f"{table.n_states} states, {table.n_h} preview samples")
        else:
            table = _designed(f"designing {len(speeds) * len(mus)} CPCs",
                              lambda p: build_table(veh, act, vs, mus, progress=p))
            files = write_c(table, out) + write_planner(out)
            done = (f"{table.size} designs: {len(speeds)} speed(s) x {len(mus)} friction(s); "
                    f"R_r of order {table.nr}")
    except SwerveError as e:
        _fail(e)
    except OSError as e:
        _fail(SwerveError(f"--out: cannot write {out}: {e}"))
    if json_out:
        _print_json({"out": str(out), "files": [str(f) for f in files],
                     "designs": table.size})
        return
    for f in files:
        err.print(f"wrote {f}")
    err.print(done)


def _designed(what: str, build):
    """``build(progress)`` under a transient progress bar titled ``what``."""
    from rich.progress import Progress

    with Progress(console=err, transient=True) as bar:
        task = bar.add_task(what, total=None)

        def progress(n: int, total: int) -> None:
            bar.update(task, total=total, completed=n, description=f"designing: {n}/{total}")

        return build(progress)


def _inputs(vehicle, speed_kmh, schedule, mu, actuator_delay, controller):
    """(vehicle, actuator, speeds [km/h], frictions) of the arguments; SwerveError naming the
    option on invalid input."""
    from swerve.experiments.sweep import parse_values
    from swerve.units import mps_to_kmh
    from swerve.vehicle import ActuatorParams, get_preset
    from swerve.vehicle.linear import V_MIN

    if controller not in EXPORTABLE:
        raise SwerveError(f"--controller must be one of {', '.join(EXPORTABLE)}, got "
                          f"{controller!r}")
    try:
        veh = get_preset(vehicle)
    except SwerveError as e:
        raise SwerveError(f"--vehicle: {e}") from None
    lo, hi = mps_to_kmh(V_MIN), 540.0
    if speed_kmh is not None and schedule is not None:
        raise SwerveError("--speed-kmh and --schedule: give one of them, not both")
    if speed_kmh is not None:
        if not (math.isfinite(speed_kmh) and lo <= speed_kmh <= hi):
            raise SwerveError(f"--speed-kmh must be in [{lo:g}, {hi:g}] km/h, got {speed_kmh!r}")
        speeds = (float(speed_kmh),)
    else:
        speeds = parse_values(schedule or DEFAULT_SCHEDULE, "--schedule", lo, hi)
    mus = parse_values(mu, "--mu", 0.0, 1.5, lo_open=True)
    try:
        act = ActuatorParams(delay_s=actuator_delay)
    except SwerveError as e:
        raise SwerveError(f"--actuator-delay: {e}") from None
    return veh, act, speeds, mus
