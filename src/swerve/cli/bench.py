"""``swerve bench``: the benchmarks (ratios against a baseline run in the same process)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from swerve.cli.app import _fail, _ms, _print_json, bench_app, err
from swerve.errors import SwerveError


@bench_app.command("sim")
def bench_sim(
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    repeats: Annotated[int, typer.Option(min=1, help="Runs per plant (median taken).")] = 7,
) -> None:
    """10 s closed loop (1 kHz plant, 100 Hz controller): built-in vs CommonRoad STD plant."""
    from swerve.bench.sim import bench_sim as run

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
    from swerve.bench.campaign import bench_campaign as run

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
    impl: Annotated[str, typer.Option(
        help="The planner: python (swerve's numba kernel and verdict) or c (the exported C "
             "planner, each plan timed inside C).")] = "python",
    passes: Annotated[int, typer.Option(
        min=1, help="Passes over the scenarios: each plan's time is its fastest pass (a "
                    "preemption of the machine is not the planner's time).")] = 3,
) -> None:
    """Full plans (detection to chosen manoeuvre, Algorithm 1) over random threat scenarios."""
    from swerve.bench.plan import IMPLS, bench_plan_c
    from swerve.bench.plan import bench_plan as run

    if impl not in IMPLS:
        _fail(SwerveError(f"--impl must be one of {', '.join(IMPLS)}, got {impl!r}"))
    ops = None
    try:
        if impl == "c":
            res, ops = bench_plan_c(n=plans, seed=seed, passes=passes)
        else:
            res = run(n=plans, seed=seed, passes=passes)
    except SwerveError as e:
        _fail(e)
    if json_out:
        _print_json(res)
        return
    err.print(f"{res['plans']} plans ({impl}): median {res['median_us']:.1f} us, p99 "
              f"{res['p99_us']:.1f} us, max {res['max_us']:.1f} us per plan (each its fastest of "
              f"{res['passes']} passes)")
    if ops is not None:
        err.print("worst case per plan: " + ", ".join(
            f"{o['max']} {name}" + (f" (bound {o['bound']})" if o["bound"] is not None else "")
            for name, o in ops.items()))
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
    from swerve.bench.planners import PLANNERS, bench_planners, cases_from_dir, default_cases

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
