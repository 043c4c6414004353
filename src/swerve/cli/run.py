"""``swerve run``: a scenario (TOML, built-in or CommonRoad) through the closed loop."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from swerve.cli.app import _fail, _print_json, app, err
from swerve.errors import SwerveError

FAILED = ("collision", "lost_control", "plant_error")
"""Outcomes ``swerve run`` exits 1 on: nothing was avoided, or the car did not stay in
control or on the road, or the plant gave up."""


MuOption = Annotated[float | None, typer.Option(
    help="Road friction (CommonRoad default: the file's underground's, else 0.9; TOML: with "
         "--until-passed).")]
UntilPassedOption = Annotated[bool, typer.Option(
    "--until-passed", help="Run a sweep or campaign point: end the run 2 s after the ego rear "
                           "has passed the first obstacle (CommonRoad: the first injected one, "
                           "its road that stretch's; TOML: the file's first, at --speed-kmh, "
                           "--gap-m and --mu, the others the file's).")]
ErrorAwareOption = Annotated[bool | None, typer.Option(
    "--error-aware/--no-error-aware",
    help="Widen y_safe and the road-edge margin by the tracker's predicted tracking error "
         "(default: the scenario's [planner] error_aware, true unless it says otherwise).")]
GapOption = Annotated[float | None, typer.Option(
    help="TOML, with --until-passed: the first obstacle's gap [m] (its x_m), a sweep point's "
         "(default: the file's).")]
KeepMinPeriodOption = Annotated[bool, typer.Option(
    "--keep-min-period", help="TOML, with --until-passed: keep the file's [planner] "
                              "min_period_s (a sweep point's T_min is its own design's).")]
ControllerOption = Annotated[str | None, typer.Option(
    help="Tracker: lqr-preview (the speed-scheduled LQ preview law with a 30 ms dead-time "
         "allowance, the default), cpc (the paper's CPC) or cpc-ff (the CPC around a "
         "model-inversion feedforward); default: the scenario's [controller] name.")]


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
    mu: MuOption = None,
    until_passed: UntilPassedOption = False,
    gap_m: GapOption = None,
    keep_min_period: KeepMinPeriodOption = False,
    trigger: Annotated[str | None, typer.Option(
        help="When to act: detection (plan when a threat is first seen; TOML default) or "
             "last-point (act when the last point to brake, y_safe short, or to steer is "
             "about to pass; "
             "CommonRoad default).")] = None,
    controller: ControllerOption = None,
    error_aware: ErrorAwareOption = None,
    planner_impl: Annotated[str, typer.Option(help="The planner: python (numba kernels) or c "
                                              "(the exported C, compiled once).")] = "python",
) -> None:
    """Run a scenario: design, detect, plan, re-plan, track, brake; write the report.

    Exit code 0 for avoided, braked or no_threat; 1 for a collision, a car that spun or left
    the road (lost_control), or a plant that left its modelled range before the end
    (plant_error); 2 for invalid input, or a CommonRoad
    scenario the planner cannot represent.
    """
    from swerve.experiments.run import PLANNER_IMPLS, run_case

    if planner_impl not in PLANNER_IMPLS:
        _fail(SwerveError(f"--planner-impl must be one of {', '.join(PLANNER_IMPLS)}, got "
                          f"{planner_impl!r}"))
    case = _load_case(scenario, plant, speed_kmh, obstacle_at_m, obstacle_lane, obstacle_size,
                      no_file_obstacles, duration_s, trigger, controller, error_aware, mu,
                      until_passed, gap_m, keep_min_period)
    name = case.name
    try:
        from swerve.scenarios.names import safe_name

        out_dir = out if out is not None else Path("out") / safe_name(name)
    except SwerveError as e:
        _fail(e)
    try:
        from swerve.report.output import write_data

        with _Progress(name) as prog:
            res = run_case(case, plant, progress=prog.update, planner_impl=planner_impl,
                           on_judged=lambda r: write_data(r, out_dir))
            static = None
            if case.commonroad is None and name == "paper-fig20":
                static = run_case(case, plant, static_only=True, progress=prog.update,
                                  planner_impl=planner_impl)
    except SwerveError as e:
        _fail(e)
    report = _write_run(res, out_dir, static)
    for w in res.summary.get("warnings") or ():
        err.print(f"warning: {w}")
    if json_out:
        _print_json(res.summary)
    else:
        _print_run(res.summary, report, static.summary if static is not None else None)
    raise typer.Exit(1 if res.summary["outcome"] in FAILED else 0)


def _load_case(scenario, plant, speed_kmh, obstacle_at_m, obstacle_lane, obstacle_size,
               no_file_obstacles, duration_s, trigger, controller, error_aware, mu=None,
               until_passed=False, gap_m=None, keep_min_period=False):
    """The case ``swerve run``'s arguments name (exit 2 on invalid input)."""
    from swerve.vehicle import PLANTS

    try:
        if plant is not None and plant not in PLANTS:
            raise SwerveError(f"--plant must be one of {', '.join(PLANTS)}, got {plant!r}")
        point = {"--speed-kmh": speed_kmh, "--mu": mu, "--gap-m": gap_m,
                 "--keep-min-period": keep_min_period or None}  # a sweep point's
        cr_options = {"--obstacle-at-m": obstacle_at_m, "--obstacle-lane": obstacle_lane,
                      "--obstacle-size": obstacle_size,
                      "--no-file-obstacles": no_file_obstacles or None,
                      "--duration-s": duration_s}
        _check_speed_mu(speed_kmh, mu)
        if Path(scenario).suffix.lower() == ".xml":
            for k in ("--gap-m", "--keep-min-period"):
                if point[k] is not None:
                    raise SwerveError(f"{k}: only for a TOML scenario's first obstacle and "
                                      f"[planner] (a CommonRoad run injects its obstacle: "
                                      f"--obstacle-at-m)")
            case = _commonroad_case(scenario, plant, speed_kmh, obstacle_at_m or [],
                                    obstacle_lane or [], obstacle_size or [],
                                    no_file_obstacles, duration_s, mu, until_passed)
        else:
            case = _toml_case(scenario, point, cr_options, until_passed)
        if trigger is not None:
            case = _with_trigger(case, trigger)
        if controller is not None:
            case = case.with_controller(controller)
        if error_aware is not None:
            case = case.with_planner(error_aware=error_aware)
    except SwerveError as e:
        _fail(e)
    return case


def _toml_case(scenario: str, point: dict, cr_options: dict, until_passed: bool):
    """A TOML scenario's case: the file's, or with --until-passed a sweep point's (the
    file's speed, first gap and friction where --speed-kmh, --gap-m or --mu is not given)."""
    import math

    given = [k for k, v in cr_options.items() if v is not None]
    if given:
        raise SwerveError(f"{given[0]}: only for a CommonRoad scenario (.xml); a TOML "
                          f"scenario sets it in its file")
    if not until_passed:
        given = [k for k, v in point.items() if v is not None]
        if given:
            raise SwerveError(f"{given[0]}: for a TOML scenario only with --until-passed (the "
                              f"run of a sweep point); otherwise its file sets it")
        from swerve.scenarios.builtin import load_case

        return load_case(scenario)
    gap = point["--gap-m"]
    if gap is not None and not (math.isfinite(gap) and 0.0 <= gap <= 1000.0):
        raise SwerveError(f"--gap-m must be a gap in [0, 1000] m, got {gap!r}")
    from swerve.experiments.points import scenario_point_case

    return scenario_point_case(scenario, point["--speed-kmh"], gap, point["--mu"],
                               keep_min_period=bool(point["--keep-min-period"]))


def _check_speed_mu(speed_kmh, mu) -> None:
    """--speed-kmh and --mu, where given: a speed in (0, 250] km/h, a friction in (0, 1.5]."""
    import math

    if speed_kmh is not None and not (math.isfinite(speed_kmh) and 0.0 < speed_kmh <= 250.0):
        raise SwerveError(f"--speed-kmh must be in (0, 250] km/h, got {speed_kmh!r}")
    if mu is not None and not (math.isfinite(mu) and 0.0 < mu <= 1.5):
        raise SwerveError(f"--mu must be a road friction in (0, 1.5], got {mu!r}")


def _with_trigger(case, trigger: str):
    """The case with ``[planner] trigger`` set from ``--trigger``."""
    triggers = ("detection", "last-point")
    if trigger not in triggers:
        raise SwerveError(f"--trigger must be one of {', '.join(triggers)}, got {trigger!r}")
    return case.with_planner(trigger=trigger)


def _commonroad_case(path: str, plant, speed_kmh, at_m: list[float], lanes: list[str],
                     sizes: list[str], no_file_obstacles: bool, duration_s, mu=None,
                     until_passed: bool = False):
    """The case of a CommonRoad file with the command line's options (checked, SI)."""
    import math

    from swerve.scenarios.commonroad_import import LANES, InjectedObstacle, load_commonroad

    if duration_s is not None and not (math.isfinite(duration_s) and 0.0 < duration_s <= 600.0):
        raise SwerveError(f"--duration-s must be in (0, 600] s, got {duration_s!r}")
    if until_passed and duration_s is not None:
        raise SwerveError("--until-passed: the run's end is its own; give it or --duration-s, "
                          "not both")
    if until_passed and not at_m:
        raise SwerveError("--until-passed: needs --obstacle-at-m (the obstacle to pass)")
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
    options = dict(speed_kmh=speed_kmh, obstacles=obstacles, friction=mu,
                   file_obstacles=not no_file_obstacles, plant=plant)
    if until_passed:
        from swerve.experiments.points import passing_case

        return passing_case(path, **options)
    return load_commonroad(path, duration_s=duration_s, **options)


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
    from swerve.report.output import write_all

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
              "collision": "red", "lost_control": "red", "plant_error": "red"}[s["outcome"]]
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
