"""``swerve sweep``: one scenario over a grid of ego speeds, obstacle gaps and frictions.

The question it answers: from how far, at which speed and on which road, can this car swerve
around this obstacle, and where does it have to brake? Every grid point is a full closed-loop
run (detection, plan, re-plans, tracking on the scenario's plant, braking), judged on the
executed footprints like ``swerve run``, so the map shows what the car did, not only what the
planner predicted; the planner's own last points to steer and to brake go beside it.

A sweep is a campaign over three axes (``speed_kmh``, ``gap_m``, ``mu``: a
:class:`~swerve.experiments.campaign.Campaign`), run by the campaign engine
(:func:`~swerve.experiments.campaign.run_points`): its points and rows are a campaign's
(:mod:`swerve.experiments.points` says how a point is made from the scenario: the first
obstacle's gap, a CommonRoad file's injected obstacle, a refused point, the run's end), one
CPC design per (speed, friction), shared by its gaps. ``workers`` > 1 runs on an in-process
Dask ``LocalCluster`` (the ``campaign`` extra); ``workers = 1`` runs in this process without
Dask. A sweep's rows are kept in memory (``sweep.json`` holds them all: at most
:data:`MAX_POINTS`); a campaign streams them to Parquet. Sweep-only: a TOML ``[planner]
min_period_s`` is dropped (a point's T_min is its own design's) unless ``keep_min_period``
(``--keep-min-period``; ``sweep.json``'s ``T_min_source`` says which, ``design`` or
``scenario``, the rows' ``T_min_s`` the value), and ``controller`` tracks every point. The
CommonRoad drivability-checker oracle is not run per point (``swerve run`` does it).
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from swerve.errors import ScenarioError, check_range
from swerve.experiments.points import (  # noqa: F401 - re-exported: sweep's public names
    MAX_VALUES,
    MIN_CLOSING_MPS,
    OUTCOMES,
    ROW_KEYS,
    SETTLE_S,
    XML_VEHICLE,
    _is_xml,
    _row,
    check_source,
    default_mu,
    parse_values,
    point_case,
)

MAX_POINTS = 100_000
GRID_LIMITS = {"speeds_kmh": ("--speeds-kmh", 0.0, 250.0, True),
               "gaps_m": ("--gaps-m", 0.0, 1000.0, False),
               "mus": ("--mu", 0.0, 1.5, True)}
"""Per grid axis: (CLI option, low, high, low bound open)."""


@dataclass(frozen=True)
class SweepGrid:
    """Ego speeds [km/h], obstacle gaps [m] (ego front bumper to obstacle rear), frictions."""

    speeds_kmh: tuple[float, ...]
    gaps_m: tuple[float, ...]
    mus: tuple[float, ...]

    def __post_init__(self) -> None:
        for name, (_, lo, hi, lo_open) in GRID_LIMITS.items():
            vals = getattr(self, name)
            if not vals:
                raise ScenarioError(f"sweep {name}: no values")
            for x in vals:
                check_range(f"sweep {name}", x, lo, hi, lo_open=lo_open, err=ScenarioError)
        if self.size > MAX_POINTS:
            raise ScenarioError(f"sweep: {self.size} points (at most {MAX_POINTS})")

    @property
    def size(self) -> int:
        """Number of grid points."""
        return len(self.speeds_kmh) * len(self.gaps_m) * len(self.mus)


def run_group(source: str, speed_kmh: float, mu: float, gaps_m: Sequence[float],
              plant: str | None = None, keep_min_period: bool = False,
              controller: str | None = None, planner_impl: str = "python") -> list[dict]:
    """Every gap at one speed and friction, in this process: one design, one closed-loop run
    per gap (tracked by ``controller``, None: the scenario's; planned by ``planner_impl``,
    python or c); the rows in the gaps' order."""
    grid = SweepGrid((float(speed_kmh),), tuple(float(g) for g in gaps_m), (float(mu),))
    return _run(source, grid, plant, 1, None, keep_min_period, controller, planner_impl)


def sweep_campaign(source: str, grid: SweepGrid, *, plant: str | None = None,
                   keep_min_period: bool = False, controller: str | None = None,
                   planner_impl: str = "python"):
    """The :class:`~swerve.experiments.campaign.Campaign` of a sweep: its three axes."""
    from swerve.experiments.campaign import DEFAULT_CHUNK, Campaign

    return Campaign(scenario=str(source), plant=plant,
                    axes={"speed_kmh": tuple(grid.speeds_kmh), "gap_m": tuple(grid.gaps_m),
                          "mu": tuple(grid.mus)},
                    chunk_size=DEFAULT_CHUNK, name=check_source(source),
                    planner_impl=planner_impl, keep_min_period=keep_min_period,
                    controller=controller)


def _run(source: str, grid: SweepGrid, plant, workers: int, tick, keep_min_period: bool,
         controller, planner_impl: str) -> list[dict]:
    """The rows of every grid point (``ROW_KEYS`` only), friction outermost, then speed, then
    gap; ``tick()`` after each (speed, friction) group's last point."""
    from swerve.experiments.campaign import run_points

    camp = sweep_campaign(source, grid, plant=plant, keep_min_period=keep_min_period,
                          controller=controller, planner_impl=planner_impl)
    rows: list[dict] = []
    left = {(v, mu): len(grid.gaps_m) for v in grid.speeds_kmh for mu in grid.mus}

    def sink(chunk: list[dict]) -> None:
        for r in chunk:
            rows.append({k: r[k] for k in ROW_KEYS})
            g = (r["speed_kmh"], r["mu"])
            left[g] -= 1
            if left[g] == 0 and tick is not None:
                tick()

    run_points(camp, sink, workers=workers, in_process=workers == 1)
    order = {(mu, v, g): i for i, (mu, v, g) in enumerate(
        (mu, v, g) for mu in grid.mus for v in grid.speeds_kmh for g in grid.gaps_m)}
    return sorted(rows, key=lambda r: order[(r["mu"], r["speed_kmh"], r["gap_m"])])


def _by_speed(rows: list[dict]) -> list[dict]:
    """Per (friction, speed): the planner's last points and the executed avoidance boundary."""
    out = []
    keys = sorted({(r["mu"], r["speed_kmh"]) for r in rows})
    for mu, v in keys:
        rs = sorted((r for r in rows if r["mu"] == mu and r["speed_kmh"] == v),
                    key=lambda r: r["gap_m"])

        def med(k, rs=rs):
            xs = [r[k] for r in rs if r[k] is not None and math.isfinite(r[k])]
            return statistics.median(xs) if xs else None

        avoided = [r["gap_m"] for r in rs if r["outcome"] == "avoided"]
        hits = [r["gap_m"] for r in rs if r["outcome"] == "collision"]
        out.append({"mu": mu, "speed_kmh": v,
                    "last_point_to_steer_m": med("last_point_to_steer_m"),
                    "last_point_to_brake_m": med("last_point_to_brake_m"),
                    "shortest_avoided_gap_m": min(avoided) if avoided else None,
                    "longest_collision_gap_m": max(hits) if hits else None})
    return out


def sweep(source: str, grid: SweepGrid, *, plant: str | None = None, workers: int = 1,
          progress: Callable[[int, int], None] | None = None,
          keep_min_period: bool = False, controller: str | None = None,
          planner_impl: str = "python") -> dict:
    """Run every grid point; the ``sweep.json`` object (rows, counts, per-speed boundaries).

    Each point's T_min is its own design's (``T_min_source = "design"``), unless
    ``keep_min_period`` keeps a TOML scenario's ``[planner] min_period_s`` at every point
    (``"scenario"``; points of a scenario without one use their design's). ``controller``:
    the tracker of every point (None: the scenario's ``[controller] name``, or the default).
    ``planner_impl``: every point planned by swerve's numba kernels (python) or the exported C
    planner (c; each worker builds or loads it from the user's cache). ``workers`` > 1 starts
    worker processes that re-import the calling script: call it under ``if __name__ ==
    "__main__":`` (without, a ScenarioError says so).
    """
    from swerve.experiments.run import PLANNER_IMPLS

    name = check_source(source)
    if planner_impl not in PLANNER_IMPLS:
        raise ScenarioError(f"--planner-impl must be one of {', '.join(PLANNER_IMPLS)}, got "
                            f"{planner_impl!r}")
    if controller is not None:
        from swerve.control.trackers import check_tracker

        controller = check_tracker(controller)
    workers = int(check_range("--workers", workers, 1, 256, err=ScenarioError))
    if workers > 1:
        try:
            import dask.distributed  # noqa: F401
        except ImportError as e:
            raise ScenarioError(f"--workers {workers} needs Dask distributed (pip install "
                                f"'swerve[campaign]'), or use --workers 1: {e}") from None
    groups = len(grid.speeds_kmh) * len(grid.mus)
    t0 = time.perf_counter()
    done = [0]

    def tick() -> None:
        done[0] += 1
        if progress is not None:
            progress(done[0], groups)

    rows = _run(source, grid, plant, workers, tick, keep_min_period, controller, planner_impl)
    counts = {k: sum(r["outcome"] == k for r in rows) for k in OUTCOMES}
    return {"scenario": name, "source": str(source), "plant": plant,
            "controller": controller or _scenario_tracker(source), "planner_impl": planner_impl,
            "points": len(rows),
            "T_min_source": _t_min_source(source, keep_min_period),
            "grid": {"speeds_kmh": list(grid.speeds_kmh), "gaps_m": list(grid.gaps_m),
                     "mus": list(grid.mus)},
            "counts": counts, "by_speed": _by_speed(rows), "rows": rows,
            "workers": workers, "wall_time_s": time.perf_counter() - t0}


def _t_min_source(source: str, keep_min_period: bool) -> str:
    """Where the points' T_min came from: "design" (each point's own) or "scenario" (the
    scenario's min_period_s at every point)."""
    if not keep_min_period or _is_xml(source):
        return "design"
    from swerve.scenarios.builtin import load

    return "scenario" if load(source).planner.min_period_s is not None else "design"


def _scenario_tracker(source: str) -> str:
    """The tracker a point of ``source`` follows without ``--controller``."""
    from swerve.control.trackers import DEFAULT_TRACKER

    if _is_xml(source):
        return DEFAULT_TRACKER
    from swerve.scenarios.builtin import load

    return load(source).controller.name or DEFAULT_TRACKER


def write_sweep(res: dict, out_dir) -> list:
    """``sweep.json``, ``sweep.csv`` and the figures (``sweep_map.png``,
    ``sweep_tracking.png``, ``sweep_clearance.png``) in ``out_dir``; the paths written."""
    import csv
    import json
    from pathlib import Path

    from swerve.report.sweep_plots import plot_sweep

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    js = out / "sweep.json"
    js.write_text(json.dumps(res, indent=1, allow_nan=False) + "\n")
    cs = out / "sweep.csv"
    with cs.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=ROW_KEYS)
        w.writeheader()
        for r in res["rows"]:
            w.writerow({k: ("" if r[k] is None else r[k]) for k in ROW_KEYS})
    return [js, cs, *plot_sweep(res, out)]


__all__ = ["GRID_LIMITS", "OUTCOMES", "ROW_KEYS", "SETTLE_S", "SweepGrid", "check_source",
           "default_mu", "parse_values", "point_case", "run_group", "sweep", "sweep_campaign",
           "write_sweep"]
