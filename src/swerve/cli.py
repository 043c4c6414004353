"""The ``swerve`` command line. km/h and degrees live here; everything below is SI.

Every ``--json`` flag prints exactly one compact JSON object on one line of stdout; progress
and logs go to stderr. Invalid input exits with code 2 and a one-line message naming the field.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from swerve.errors import SwerveError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Bandwidth-aware evasive steering: plan, track, validate.")
bench_app = typer.Typer(no_args_is_help=True, help="Benchmarks (ratios against a baseline run "
                        "in the same process).")
app.add_typer(bench_app, name="bench")
err = Console(stderr=True)


def _fail(e: Exception) -> None:
    typer.echo(f"error: {e}", err=True)  # one line, never wrapped
    raise typer.Exit(2)


def _print_json(obj: dict) -> None:
    sys.stdout.write(json.dumps(obj, separators=(",", ":"), allow_nan=False) + "\n")


@app.command()
def demo(
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("out/demo"),
    speed_kmh: Annotated[float, typer.Option(help="Test speed [km/h].")] = 90.0,
) -> None:
    """Closed-loop double lane change on the default plant; writes a figure and a CSV."""
    from swerve.demo import run_demo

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
        help="The tracker the planner's T_min and ceiling are for: cpc (swerve run's "
             "default), lqr-preview or cpc-ff.")] = None,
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
        d = design_cpc(veh, act, v=speed_kmh / 3.6, mu=mu)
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
        t.add_row(f"tracker {tr['name']} (swerve run's)",
                  f"valid bandwidth {tr['valid_bandwidth_hz']:.3f} Hz, T_min {tr['T_min_s']:.3f} "
                  f"s; rho_rate_max {tr['rho_rate_max_1pms']:.3g} 1/(m s)")
    c = s.get("planner_ceiling")
    if c:
        t.add_row("planner ceiling", c["text"])
    Console().print(t)
    for n in s.get("notes", []):
        Console().print(f"- {n}")


@app.command()
def run(
    scenario: Annotated[str, typer.Argument(help="A scenario TOML file, a built-in name or a "
                                                 "CommonRoad XML file.")]
    = "paper-scenario-1",
    out: Annotated[Path | None, typer.Option(help="Output folder (default out/NAME).")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
    plant: Annotated[str | None, typer.Option(help="Plant model override.")] = None,
    speed_kmh: Annotated[float | None, typer.Option(
        help="CommonRoad: ego speed [km/h] (default: the planning problem's).")] = None,
    obstacle_at_m: Annotated[list[float] | None, typer.Option(
        help="CommonRoad: inject a static obstacle this far [m] from the ego front bumper "
             "along the lane (repeatable).")] = None,
    obstacle_lane: Annotated[list[str] | None, typer.Option(
        help="Lane of the injected obstacles: ego, left or right (once for all, or once per "
             "--obstacle-at-m).")] = None,
    obstacle_size: Annotated[list[str] | None, typer.Option(
        help="LENGTHxWIDTH [m] of the injected obstacles, default 4.5x1.8 (once for all, or "
             "once per --obstacle-at-m).")] = None,
    no_file_obstacles: Annotated[bool, typer.Option(
        "--no-file-obstacles", help="CommonRoad: leave out the file's own obstacles.")] = False,
    duration_s: Annotated[float | None, typer.Option(
        help="CommonRoad: simulated time [s] (default: until the ego front bumper reaches the "
             "end of the map or the recording ends, at most 15 s).")] = None,
    trigger: Annotated[str | None, typer.Option(
        help="When to act: detection (plan when a threat is first seen; TOML default) or "
             "last-point (act when the last point to brake or steer is about to pass; "
             "CommonRoad default).")] = None,
    controller: Annotated[str | None, typer.Option(
        help="Tracker: cpc (the paper's CPC, the default), lqr-preview (the speed-scheduled "
             "LQ preview law: tighter on the design's car, far less robust to another) or "
             "cpc-ff (the CPC around a model-inversion feedforward); default: the scenario's "
             "[controller] name.")] = None,
    error_aware: Annotated[bool | None, typer.Option(
        "--error-aware/--no-error-aware",
        help="Widen y_safe and the road-edge margin by the tracker's predicted tracking error "
             "(default: the scenario's [planner] error_aware, true unless it says "
             "otherwise).")] = None,
) -> None:
    """Run a scenario: design, detect, plan, re-plan, track, brake; write the report.

    Exit code 0 for avoided, braked or no_threat; 1 for a collision (or a plant that left its
    modelled range before the end, outcome plant_error); 2 for invalid input, or a CommonRoad
    scenario the planner cannot represent.
    """
    from swerve.scenarios.run import run_case
    from swerve.vehicle import PLANTS

    try:
        if plant is not None and plant not in PLANTS:
            raise SwerveError(f"--plant must be one of {', '.join(PLANTS)}, got {plant!r}")
        cr_options = {"--speed-kmh": speed_kmh, "--obstacle-at-m": obstacle_at_m,
                      "--obstacle-lane": obstacle_lane, "--obstacle-size": obstacle_size,
                      "--no-file-obstacles": no_file_obstacles or None,
                      "--duration-s": duration_s}
        if Path(scenario).suffix.lower() == ".xml":
            case = _commonroad_case(scenario, plant, speed_kmh, obstacle_at_m or [],
                                    obstacle_lane or [], obstacle_size or [],
                                    no_file_obstacles, duration_s)
        else:
            given = [k for k, v in cr_options.items() if v is not None]
            if given:
                raise SwerveError(f"{given[0]}: only for a CommonRoad scenario (.xml); a TOML "
                                  f"scenario sets it in its file")
            from swerve.scenarios.builtin import load_case

            case = load_case(scenario)
        if trigger is not None:
            case = _with_trigger(case, trigger)
        if controller is not None:
            case = case.with_controller(controller)
        if error_aware is not None:
            case = case.with_planner(error_aware=error_aware)
    except SwerveError as e:
        _fail(e)
    name = case.name
    try:
        from swerve.scenarios.names import safe_name

        out_dir = out if out is not None else Path("out") / safe_name(name)
    except SwerveError as e:
        _fail(e)
    try:
        from swerve.scenarios.output import write_data

        with _Progress(name) as prog:
            res = run_case(case, plant, progress=prog.update,
                           on_judged=lambda r: write_data(r, out_dir))
            static = None
            if case.commonroad is None and name == "paper-fig20":
                static = run_case(case, plant, static_only=True, progress=prog.update)
    except SwerveError as e:
        _fail(e)
    report = _write_run(res, out_dir, static)
    for w in res.summary.get("warnings") or ():
        err.print(f"warning: {w}")
    if json_out:
        _print_json(res.summary)
    else:
        _print_run(res.summary, report, static.summary if static is not None else None)
    raise typer.Exit(1 if res.summary["outcome"] in ("collision", "plant_error") else 0)


def _with_trigger(case, trigger: str):
    """The case with ``[planner] trigger`` set from ``--trigger``."""
    triggers = ("detection", "last-point")
    if trigger not in triggers:
        raise SwerveError(f"--trigger must be one of {', '.join(triggers)}, got {trigger!r}")
    return case.with_planner(trigger=trigger)


def _commonroad_case(path: str, plant, speed_kmh, at_m: list[float], lanes: list[str],
                     sizes: list[str], no_file_obstacles: bool, duration_s):
    """The case of a CommonRoad file with the command line's options (checked, SI)."""
    import math

    from swerve.scenarios.commonroad_import import LANES, InjectedObstacle, load_commonroad

    if speed_kmh is not None and not (math.isfinite(speed_kmh) and 0.0 < speed_kmh <= 250.0):
        raise SwerveError(f"--speed-kmh must be in (0, 250] km/h, got {speed_kmh!r}")
    if duration_s is not None and not (math.isfinite(duration_s) and 0.0 < duration_s <= 600.0):
        raise SwerveError(f"--duration-s must be in (0, 600] s, got {duration_s!r}")
    for x in at_m:
        if not (math.isfinite(x) and x >= 0.0):
            raise SwerveError(f"--obstacle-at-m must be a finite gap >= 0 m, got {x!r}")
    n = len(at_m)
    for opt, vals in (("--obstacle-lane", lanes), ("--obstacle-size", sizes)):
        if vals and not at_m:
            raise SwerveError(f"{opt}: needs --obstacle-at-m")
        if len(vals) not in (0, 1, n):
            raise SwerveError(f"{opt}: give it once, or once per --obstacle-at-m ({n}), got "
                              f"{len(vals)}")
    for lane in lanes:
        if lane not in LANES:
            raise SwerveError(f"--obstacle-lane must be one of {', '.join(LANES)}, got "
                              f"{lane!r}")
    dims = [_size(v) for v in sizes]
    obstacles = []
    for i, x in enumerate(at_m):
        lane = lanes[i if len(lanes) > 1 else 0] if lanes else "ego"
        length, width = dims[i if len(dims) > 1 else 0] if dims else (4.5, 1.8)
        obstacles.append(InjectedObstacle(x, lane, length, width))
    return load_commonroad(path, speed_kmh=speed_kmh, obstacles=obstacles,
                           file_obstacles=not no_file_obstacles, duration_s=duration_s,
                           plant=plant)


def _size(text: str) -> tuple[float, float]:
    """LENGTHxWIDTH [m] of an --obstacle-size."""
    import math

    parts = text.lower().split("x")
    try:
        length, width = (float(p) for p in parts)
    except ValueError:
        raise SwerveError(f"--obstacle-size must be LENGTHxWIDTH in m (e.g. 4.5x1.8), got "
                          f"{text!r}") from None
    if not (math.isfinite(length) and math.isfinite(width) and 0.0 < length <= 50.0
            and 0.0 < width <= 50.0):
        raise SwerveError(f"--obstacle-size must have a length and a width in (0, 50] m, got "
                          f"{text!r}")
    return length, width


def _write_run(res, out_dir: Path, static) -> Path:
    """The run's files, figures and report.html."""
    from swerve.scenarios.output import write_all

    return write_all(res, out_dir, static_run=static)


class _Progress:
    """A rich progress bar on stderr that appears only for runs longer than a second."""

    def __init__(self, name: str) -> None:
        import time

        self.name = name
        self._time = time.perf_counter
        self.t0 = 0.0
        self.bar = None
        self.task = None

    def __enter__(self) -> _Progress:
        self.t0 = self._time()
        return self

    def update(self, t: float, total: float) -> None:
        if self.bar is None:
            if self._time() - self.t0 < 1.0:
                return
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

            self.bar = Progress(TextColumn("{task.description}"), BarColumn(),
                                TextColumn("{task.completed:.1f}/{task.total:.1f} s"),
                                TimeRemainingColumn(), console=err, transient=True)
            self.bar.start()
            self.task = self.bar.add_task(f"simulating {self.name}", total=total)
        self.bar.update(self.task, completed=t, total=total)

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.bar.stop()


def _print_run(s: dict, report: Path, static: dict | None) -> None:
    from rich.table import Table

    colour = {"avoided": "green", "no_threat": "green", "braked": "yellow",
              "collision": "red", "plant_error": "red"}[s["outcome"]]
    t = Table(title=f"{s['scenario']}: [{colour}]{s['outcome']}[/{colour}]")
    t.add_column("quantity")
    t.add_column("value")
    rows = [("verdict / side", f"{s['verdict']} / {s['side']}"),
            ("time to collision at the first plan", _opt(s["ttc_s"], "s")),
            ("last point to brake / to steer", f"{_opt(s['last_point_to_brake_m'], 'm')} / "
                                                f"{_opt(s['last_point_to_steer_m'], 'm')}"),
            ("max / RMS tracking error", f"{100 * s['max_tracking_error_m']:.1f} / "
                                         f"{100 * s['rms_tracking_error_m']:.1f} cm"),
            ("peak lateral acceleration", f"{s['peak_lateral_accel_g']:.2f} g"),
            ("min clearance / y_safe", f"{_opt(s['min_clearance_m'], 'm')} / "
                                       f"{_opt(s['y_safe_m'], 'm')}"),
            ("tracking margin / needed", f"{_opt(s.get('tracking_margin_m'), 'm')} / "
                                         f"{_opt(s.get('tracking_margin_needed_m'), 'm')}"),
            ("road departure", f"{s['road_departure_m']:.2f} m"),
            ("re-plans", str(s["replans"])),
            ("plan latency median / max", f"{_opt(s['plan_latency_us']['median'], 'us')} / "
                                          f"{_opt(s['plan_latency_us']['max'], 'us')}")]
    if s.get("plant_error"):
        rows.append(("plant stopped early", s["plant_error"]))
    if s.get("obstacles_not_passed"):
        ids = ", ".join(str(i) for i in s["obstacles_not_passed"])
        rows.append(("[yellow]not passed at the end[/yellow]",
                     f"obstacle {ids}: the run ended before the car got past it (a longer "
                     f"duration judges the whole manoeuvre)"))
    for o in s.get("ignored_obstacles", []):
        rows.append((f"obstacle {o['id']} left out", o["reason"]))
    if static is not None:
        rows.append(("static-only plan", f"{static['outcome']}, max error "
                                         f"{100 * static['max_tracking_error_m']:.1f} cm"))
    from swerve.report.key_numbers import DISAGREE, key_lines

    # what happened, in the report's words: contacts, what ended the run, the oracles
    for label, text, css in key_lines(s):
        if label in ("collision", "note", "run ended", "swerve oracle",
                     "CommonRoad drivability checker", "oracles disagree", "warning"):
            red = css == DISAGREE or label == "collision"
            rows.append((f"[red]{label}[/red]" if red else label, text))
    for a, b in rows:
        t.add_row(a, b)
    Console().print(t)
    Console().print(f"report: {report}")


def _opt(x, unit: str) -> str:
    return "-" if x is None else f"{x:.3g} {unit}"


@app.command()
def validate(
    controllers: Annotated[str, typer.Option(help="Comma-separated controller names.")]
    = "cpc,cpc-ff,cpc+,lookahead,pure-pursuit,stanley,lqr-preview,mpc",
    plant: Annotated[str, typer.Option(help="Plant model.")] = "single-track",
    speeds: Annotated[str | None, typer.Option(help="Comma-separated speeds [km/h] for every "
                                                    "manoeuvre (default: each its own).")] = None,
    maneuvers: Annotated[str, typer.Option(help="Comma-separated manoeuvres.")]
    = "wide-bend,dlc,iso3888-1",
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("out/validate"),
    json_out: Annotated[bool, typer.Option("--json", help="Print validation.json.")] = False,
) -> None:
    """The paper's tracking experiments: every controller on the wide bend, dlc, ISO 3888-1."""
    from swerve.validation.report import write_validation

    try:
        names = [c.strip() for c in controllers.split(",") if c.strip()]
        mans = [m.strip() for m in maneuvers.split(",") if m.strip()]
        sp = None
        if speeds is not None:
            try:
                sp = [float(x) for x in speeds.split(",") if x.strip()]
            except ValueError:
                raise SwerveError(f"--speeds must be numbers in km/h, got {speeds!r}") from None
        from swerve.control.baselines.factory import check_name
        from swerve.vehicle import PLANTS

        for n in names:
            check_name(n)
        if plant not in PLANTS:
            raise SwerveError(f"--plant must be one of {', '.join(PLANTS)}, got {plant!r}")
        from rich.progress import Progress

        with Progress(console=err, transient=True) as bar:
            task = bar.add_task("validating", total=None)
            doc = write_validation(names, mans, sp, plant, out,
                                   progress=lambda msg: bar.update(task, description=msg))
    except SwerveError as e:
        _fail(e)
    if json_out:
        _print_json(doc)
    else:
        err.print(f"wrote {out / 'validation.json'}, {out / 'validation.md'} and figures")


@app.command()
def sweep(
    scenario: Annotated[str, typer.Argument(help="A scenario TOML file, a built-in name or a "
                                                 "CommonRoad XML file.")]
    = "paper-scenario-1",
    speeds_kmh: Annotated[str, typer.Option(
        help="Ego speeds [km/h]: START:STOP:STEP or a comma-separated list.")] = "50:130:10",
    gaps_m: Annotated[str, typer.Option(
        help="Obstacle gaps at detection [m] (ego front bumper to obstacle rear): "
             "START:STOP:STEP or a list. TOML: the first obstacle's x_m; XML: an injected "
             "static obstacle in the ego lane.")] = "10:80:5",
    mu: Annotated[str | None, typer.Option(
        help="Road frictions: a list or START:STOP:STEP (default: the scenario's).")] = None,
    plant: Annotated[str | None, typer.Option(help="Plant model override.")] = None,
    workers: Annotated[int | None, typer.Option(
        help="Parallel processes (Dask); 1 runs in this process (default: the CPU count, or 1 "
         "without Dask).")]
    = None,
    out: Annotated[Path | None, typer.Option(
        help="Output folder (default out/sweep-NAME).")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print sweep.json's object.")] = False,
    keep_min_period: Annotated[bool, typer.Option(
        "--keep-min-period", help="Keep a TOML scenario's [planner] min_period_s at every "
                                  "point (default: each point's own design's T_min).")] = False,
    controller: Annotated[str | None, typer.Option(
        help="Tracker of every point: cpc, lqr-preview or cpc-ff (default: the scenario's "
             "[controller] name).")] = None,
) -> None:
    """Closed-loop runs of one scenario over speeds, obstacle gaps and frictions: where can
    the car swerve, where must it brake? Writes sweep.json, sweep.csv and three maps."""
    from swerve.scenarios.sweep import (
        GRID_LIMITS,
        SweepGrid,
        check_source,
        default_mu,
        parse_values,
        write_sweep,
    )
    from swerve.scenarios.sweep import sweep as run_sweep
    from swerve.vehicle import PLANTS

    try:
        if plant is not None and plant not in PLANTS:
            raise SwerveError(f"--plant must be one of {', '.join(PLANTS)}, got {plant!r}")
        from swerve.scenarios.names import safe_name

        name = safe_name(check_source(scenario))

        def values(axis: str, spec: str) -> tuple:
            opt, lo, hi, lo_open = GRID_LIMITS[axis]
            return parse_values(spec, opt, lo, hi, lo_open=lo_open)

        mus = (default_mu(scenario),) if mu is None else values("mus", mu)
        grid = SweepGrid(values("speeds_kmh", speeds_kmh), values("gaps_m", gaps_m), mus)
        n = workers if workers is not None else _default_workers()
    except SwerveError as e:
        _fail(e)
    err.print(f"{name}: {grid.size} runs ({len(grid.speeds_kmh)} speeds x {len(grid.gaps_m)} "
              f"gaps x {len(grid.mus)} frictions), {n} worker(s)")

    def progress(done: int, total: int) -> None:
        err.print(f"[{done}/{total}] speed/friction groups done")

    try:
        res = run_sweep(scenario, grid, plant=plant, workers=n, progress=progress,
                        keep_min_period=keep_min_period, controller=controller)
    except SwerveError as e:
        _fail(e)
    files = write_sweep(res, out if out is not None else Path("out") / f"sweep-{name}")
    if json_out:
        _print_json(res)
        return
    from rich.table import Table

    tab = Table(title=f"{name}: {res['points']} runs in {res['wall_time_s']:.1f} s")
    for col in ("mu", "speed km/h", "last point to steer m", "shortest avoided gap m",
                "last point to brake m", "longest collision gap m"):
        tab.add_column(col)
    for b in res["by_speed"]:
        tab.add_row(f"{b['mu']:g}", f"{b['speed_kmh']:g}", _ms(b["last_point_to_steer_m"]),
                    _ms(b["shortest_avoided_gap_m"]), _ms(b["last_point_to_brake_m"]),
                    _ms(b["longest_collision_gap_m"]))
    err.print(tab)
    err.print(", ".join(f"{k} {v}" for k, v in res["counts"].items() if v))
    for f in files:
        err.print(f"wrote {f}")


def _default_workers() -> int:
    import importlib.util
    import os

    return (os.cpu_count() or 1) if importlib.util.find_spec("dask") else 1


@app.command()
def campaign(
    campaign_file: Annotated[Path, typer.Argument(help="The campaign TOML: [campaign] scenario "
                                                       "(and plant), [axes].")],
    out: Annotated[Path | None, typer.Option(
        help="Output folder (default out/campaign-NAME): rows/ (Parquet), campaign.json, "
             "campaign.html; a re-run resumes it.")] = None,
    workers: Annotated[int | None, typer.Option(
        help="Worker processes of the in-process Dask LocalCluster (default: the CPU "
             "count).")] = None,
    scheduler: Annotated[str | None, typer.Option(
        help="Run on an existing Dask cluster: tcp://HOST:PORT.")] = None,
    oracles: Annotated[bool, typer.Option(
        "--oracles", help="Also judge every point with the CommonRoad drivability "
                          "checker.")] = False,
    json_out: Annotated[bool, typer.Option(
        "--json", help='Print {"points", "done", "counts", "wall_time_s"}.')] = False,
) -> None:
    """Closed-loop runs of a scenario over many axes (speed, gap, friction, design mismatch,
    actuator, tyres, sensors, tracks, plant) on a Dask cluster, streamed to Parquet."""
    from swerve.scenarios.campaign import load_campaign, run_campaign
    from swerve.scenarios.names import safe_name

    try:
        camp = load_campaign(campaign_file)
        n = workers if workers is not None else (os.cpu_count() or 1)
        if not 1 <= n <= 256:
            raise SwerveError(f"--workers must be in [1, 256], got {n}")
        if scheduler is not None and not scheduler.startswith(("tcp://", "tls://", "inproc://")):
            raise SwerveError(f"--scheduler must be an address like tcp://HOST:PORT, got "
                              f"{scheduler!r}")
        folder = out or Path("out") / f"campaign-{safe_name(camp.name)}"
    except SwerveError as e:
        _fail(e)
    err.print(f"{camp.name}: {camp.n_points} points over {', '.join(camp.axes) or 'no axes'}"
              f"; {'scheduler ' + scheduler if scheduler else f'{n} local worker(s)'}")
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("{task.fields[rate]}"), TimeRemainingColumn(), console=err,
                  transient=True) as bar:
        task = bar.add_task(f"campaign {camp.name}", total=camp.n_points, rate="")
        t0 = [None, 0]

        def progress(done: int, total: int) -> None:
            import time

            if t0[0] is None:
                t0[0], t0[1] = time.perf_counter(), done
            dt = time.perf_counter() - t0[0]
            rate = f"{(done - t0[1]) / dt:.1f} points/s" if dt > 0 and done > t0[1] else ""
            bar.update(task, completed=done, total=total, rate=rate)

        try:
            res = run_campaign(camp, folder, workers=n, scheduler=scheduler, oracles=oracles,
                               progress=progress)
        except SwerveError as e:
            _fail(e)
    if json_out:
        _print_json(res)
    else:
        err.print(f"{res['done']}/{res['points']} points: "
                  + ", ".join(f"{k} {v}" for k, v in res["counts"].items() if v)
                  + f"; wrote {folder}")


@app.command()
def scenarios() -> None:
    """List the built-in scenarios, one line each."""
    from swerve.scenarios.builtin import builtin_names, describe

    for n in builtin_names():
        typer.echo(f"{n:20s} {describe(n)}")


@bench_app.command("sim")
def bench_sim(
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    repeats: Annotated[int, typer.Option(min=1, help="Runs per plant (median taken).")] = 7,
) -> None:
    """10 s closed loop (1 kHz plant, 100 Hz controller): built-in vs CommonRoad STD plant."""
    from swerve.bench import bench_sim as run

    res = run(repeats=repeats)
    if json_out:
        _print_json(res)
        return
    err.print(f"built-in plant:   {res['builtin']['median_s'] * 1e3:8.2f} ms for "
              f"{res['sim_seconds']} s ({res['realtime_factor_builtin']:.0f}x real time)")
    if res["commonroad_std"] is not None:
        err.print(f"CommonRoad STD:   {res['commonroad_std']['median_s'] * 1e3:8.2f} ms "
                  f"(built-in is {res['speedup_vs_commonroad_std']:.1f}x faster)")


@bench_app.command("campaign")
def bench_campaign(
    workers: Annotated[int, typer.Option(min=1, max=256, help="Dask worker processes.")] = 1,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Campaign throughput: 405 closed-loop points of paper-scenario-1 (single-track plant,
    speed x gap x friction) per second of wall time, the designs timed apart."""
    from swerve.scenarios.campaign import bench_campaign as run

    res = run(workers)
    if json_out:
        _print_json(res)
        return
    err.print(f"{res['points']} points on {workers} worker(s): {res['runs_per_s']:.1f} runs/s "
              f"({res['runs_per_s_per_worker']:.1f} per worker); {res['designs']} designs in "
              f"{res['design_s_total']:.1f} s")


@bench_app.command("plan")
def bench_plan(
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    plans: Annotated[int, typer.Option(min=100, help="Random threat scenarios.")] = 10_000,
    seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
) -> None:
    """Full plans (detection to chosen manoeuvre, Algorithm 1) over random threat scenarios."""
    from swerve.planning.bench import bench_plan as run

    res = run(n=plans, seed=seed)
    if json_out:
        _print_json(res)
        return
    err.print(f"{res['plans']} plans: median {res['median_us']:.1f} us, p99 "
              f"{res['p99_us']:.1f} us, max {res['max_us']:.1f} us per plan")
    if res.get("batch_plans_per_s"):
        err.print(f"batch: {res['batch_plans_per_s']:.0f} plans/s")


@bench_app.command("planners")
def bench_planners(
    scenarios: Annotated[Path | None, typer.Option(
        help="A folder of CommonRoad .xml (each also with injected obstacles) and scenario "
             ".toml files (default: the shipped set and the built-ins).")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    planner: Annotated[list[str] | None, typer.Option(
        help="Planners to run (repeatable; default: swerve, nmpc, reactive).")] = None,
    out: Annotated[Path | None, typer.Option(
        help="Also write bench_planners.json and the figures (plan_latency.png, outcomes.png) "
             "here.")] = None,
) -> None:
    """swerve's planner against the NMPC and the reactive planner on the same cases."""
    from swerve.bench_planners import PLANNERS, bench_planners, cases_from_dir, default_cases

    try:
        cases = default_cases() if scenarios is None else cases_from_dir(scenarios)
        names = list(planner) if planner else list(PLANNERS)
        for n in names:
            if n not in PLANNERS:
                raise SwerveError(f"--planner must be one of {', '.join(PLANNERS)}, got {n!r}")
    except SwerveError as e:
        _fail(e)
    done = [0]

    def progress(case: str, name: str) -> None:
        done[0] += 1
        err.print(f"[{done[0]}/{len(cases) * len(names)}] {case}: {name}")

    try:
        res = bench_planners(cases, names, progress=progress, out_dir=out)
    except SwerveError as e:
        _fail(e)
    if json_out:
        _print_json(res)
        return
    from rich.table import Table

    tab = Table(title=f"{res['cases']} cases")
    for col in ("planner", "success", "median ms", "p99 ms", "max ms", "plans",
                "max tracking error m", "latency ratio"):
        tab.add_column(col)
    for n, r in res["planners"].items():
        ratio = res["latency_ratio"].get(n)
        tab.add_row(n, f"{r['successes']}/{res['cases']}", _ms(r["median_latency_ms"]),
                    _ms(r["p99_latency_ms"]), _ms(r["max_latency_ms"]), str(r["plans"]),
                    _ms(r["max_tracking_error_m"]), "1" if n == "swerve" else _ms(ratio))
    err.print(tab)
    for c in res["refused"]:
        err.print(f"refused: {c}")
    for c in res["peer_only_successes"]:
        err.print(f"{c['planner']} succeeded where swerve did not: {c['case']}")


def _ms(x) -> str:
    return "-" if x is None else f"{x:.4g}"


def main() -> None:
    """Entry point of the console script."""
    try:
        app()
    except SwerveError as e:  # pragma: no cover - commands catch their own
        typer.echo(f"error: {e}", err=True)
        sys.exit(2)


if __name__ == "__main__":
    main()
