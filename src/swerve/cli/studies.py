"""``swerve validate``, ``swerve sweep``, ``swerve campaign`` and ``swerve scenarios``."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from swerve.cli.app import _fail, _ms, _print_json, app, err
from swerve.errors import SwerveError


@app.command()
def validate(
    controllers: Annotated[str, typer.Option(help="Comma-separated controller names.")]
    = "cpc,cpc-ff,cpc+,lookahead,pure-pursuit,stanley,lqr-preview,mpc",
    plant: Annotated[str, typer.Option(help="Plant model.")] = "single-track",
    speeds: Annotated[str | None, typer.Option(help="Comma-separated speeds [km/h] for every "
                                                    "manoeuvre (default: each its own).")] = None,
    maneuvers: Annotated[str, typer.Option(help="Comma-separated manoeuvres: wide-bend, dlc, "
                                                "iso3888-1, iso3888-2.")]
    = "wide-bend,dlc,iso3888-1",
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("out/validate"),
    json_out: Annotated[bool, typer.Option("--json", help="Print validation.json.")] = False,
) -> None:
    """The paper's tracking experiments: every controller on the wide bend, dlc, ISO 3888-1."""
    from swerve.experiments.validation_report import write_validation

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
        for man, per in doc["highest_passed_kmh"].items():
            err.print(f"{man}: highest speed passed " + ", ".join(
                f"{c} {'none' if v is None else f'{v:g} km/h'}" for c, v in per.items()))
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
        help="Worker processes (an in-process Dask LocalCluster, the campaign engine's); 1 runs "
             "in this process (default: the CPU count for a grid of at least "
             "24 points, else 1; 1 without Dask distributed).")]
    = None,
    out: Annotated[Path | None, typer.Option(
        help="Output folder (default out/sweep-NAME).")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print sweep.json's object.")] = False,
    keep_min_period: Annotated[bool, typer.Option(
        "--keep-min-period", help="Keep a TOML scenario's [planner] min_period_s at every "
                                  "point (default: each point's own design's T_min).")] = False,
    controller: Annotated[str | None, typer.Option(
        help="Tracker of every point: lqr-preview, cpc or cpc-ff (default: the scenario's "
             "[controller] name).")] = None,
    planner_impl: Annotated[str, typer.Option(help="The planner: python (numba kernels) or c "
                                              "(the exported C, compiled once).")] = "python",
) -> None:
    """Closed-loop runs of one scenario over speeds, obstacle gaps and frictions: where can
    the car swerve, where must it brake? Writes sweep.json, sweep.csv and three maps."""
    from swerve.experiments.sweep import sweep as run_sweep
    from swerve.experiments.sweep import write_sweep

    name, grid, n = _sweep_grid(scenario, speeds_kmh, gaps_m, mu, plant, workers)
    err.print(f"{name}: {grid.size} runs ({len(grid.speeds_kmh)} speeds x {len(grid.gaps_m)} "
              f"gaps x {len(grid.mus)} frictions), {n} worker(s)")

    def progress(done: int, total: int) -> None:
        err.print(f"[{done}/{total}] speed/friction groups done")

    try:
        res = run_sweep(scenario, grid, plant=plant, workers=n, progress=progress,
                        keep_min_period=keep_min_period, controller=controller,
                        planner_impl=planner_impl)
    except SwerveError as e:
        _fail(e)
    files = write_sweep(res, out if out is not None else Path("out") / f"sweep-{name}")
    if json_out:
        _print_json(res)
        return
    _print_sweep(name, res, files)

def _sweep_grid(scenario: str, speeds_kmh: str, gaps_m: str, mu: str | None, plant, workers):
    """(name, SweepGrid, workers) of ``swerve sweep``'s arguments (exit 2 on invalid input)."""
    from swerve.experiments.sweep import (
        GRID_LIMITS,
        SweepGrid,
        check_source,
        default_mu,
        parse_values,
    )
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
        n = workers if workers is not None else _default_workers(grid.size)
    except SwerveError as e:
        _fail(e)
    return name, grid, n


def _print_sweep(name: str, res: dict, files) -> None:
    """The sweep's table per friction and speed, its counts and its files, on stderr."""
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


SMALL_GRID = 24
"""A sweep of fewer points runs in this process by default: a local cluster's start (~5-10 s
on 2 cores) costs more than a second worker saves on a grid this small."""


def _default_workers(points: int) -> int:
    import importlib.util
    import os

    if points < SMALL_GRID or not importlib.util.find_spec("distributed"):
        return 1
    return os.cpu_count() or 1


@app.command()
def campaign(
    campaign_file: Annotated[Path, typer.Argument(help="The campaign TOML: [campaign] scenario "
                                                       "(and plant), [axes]; or a built-in: "
                                                       "euroncap-aes, euroncap-ccfhol(-50|-70).")],
    out: Annotated[Path | None, typer.Option(
        help="Output folder (default out/campaign-NAME): rows/ (Parquet), campaign.json, "
             "campaign.html; a re-run resumes it.")] = None,
    workers: Annotated[int | None, typer.Option(
        help="Worker processes of the in-process Dask LocalCluster; 1 runs in this process "
             "(default: the CPU count).")] = None,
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
    from swerve.experiments.campaign import load_campaign, run_campaign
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
        if res["rows_of_other_setups"]:
            err.print(f"{folder} also holds {res['rows_of_other_setups']} rows of another "
                      "setup (an edited file, another plant, tracker or planner): kept, not "
                      "counted")


@app.command()
def scenarios() -> None:
    """List the built-in scenarios, one line each."""
    from swerve.scenarios.builtin import builtin_names, describe

    for n in builtin_names():
        typer.echo(f"{n:20s} {describe(n)}")
