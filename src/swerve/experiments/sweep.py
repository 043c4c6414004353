"""``swerve sweep``: one scenario over a grid of ego speeds, obstacle gaps and frictions.

The question it answers: from how far, at which speed and on which road, can this car swerve
around this obstacle, and where does it have to brake? Every grid point is a full closed-loop
run (detection, plan, re-plans, tracking on the scenario's plant, braking), judged on the
executed footprints like ``swerve run``, so the map shows what the car did, not only what the
planner predicted; the planner's own last points to steer and to brake go beside it.

How a point is made from the scenario:
- TOML scenario or built-in: ``ego.speed_kmh``, ``road.friction`` and the *first* obstacle's
  ``x_m`` (the gap from the ego front bumper to its rear) are replaced; every other obstacle
  and key stays, but ``[planner] min_period_s``: a point's T_min is its own design's (its
  speed and friction), unless ``keep_min_period`` (``--keep-min-period``); ``sweep.json``'s
  ``T_min_source`` says which (``design`` or ``scenario``), the rows' ``T_min_s`` the value.
- CommonRoad XML: the file's own obstacles are left out and a static 4.5 m x 1.8 m box is
  injected in the ego lane at the gap, at the given speed and friction (as ``swerve run
  FILE.xml --speed-kmh V --no-file-obstacles --obstacle-at-m X``); beyond the mapped road the
  road keeps its last cross-section (the importer's rule). A point the planner cannot
  represent (an intersection or a bend on the stretch it drives) is ``refused``, with the
  importer's reason.
- Either way the run ends ``PASS_SETTLE_S`` (2 s) after the ego rear has passed the (first)
  obstacle's front (``ended_by = passed``), at the latest when it would have at the initial
  speeds plus ``SETTLE_S`` (at least the TOML's own duration): a run that ended before the
  obstacle would pass for avoided.

One CPC design per (speed, friction), shared by its gaps (the design is ~1 s; a run of a few
seconds of driving is ~50 ms). Groups run in parallel processes with Dask's local scheduler
(``workers`` > 1, the ``sweep`` extra); ``workers = 1`` runs in this process without Dask.
The CommonRoad drivability-checker oracle is not run per point (``swerve run`` does it).
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from swerve.errors import ScenarioError, check_range
from swerve.units import kmh_to_mps

SETTLE_S = 2.0
"""Driving time [s] a TOML point keeps after the ego rear has passed the obstacle's front."""
OUTCOMES = ("avoided", "braked", "collision", "no_threat", "plant_error", "refused")
ROW_KEYS = ("speed_kmh", "gap_m", "mu", "outcome", "verdict", "side", "ttc_s",
            "last_point_to_steer_m", "last_point_to_brake_m", "max_tracking_error_m",
            "min_clearance_m", "peak_lateral_accel_g", "road_departure_m", "first_contact_s",
            "impact_speed_mps", "T_min_s", "replans", "peak_steer_rate_radps", "steer_limited_s",
            "obstacles_not_passed", "ended_by", "message")
"""Columns of ``sweep.csv`` and keys of each ``rows`` entry of ``sweep.json``."""
MAX_POINTS = 100_000
GRID_LIMITS = {"speeds_kmh": ("--speeds-kmh", 0.0, 250.0, True),
               "gaps_m": ("--gaps-m", 0.0, 1000.0, False),
               "mus": ("--mu", 0.0, 1.5, True)}
"""Per grid axis: (CLI option, low, high, low bound open)."""
XML_VEHICLE = "compact-sedan"
"""The vehicle preset of a CommonRoad point (the importer's default)."""
MIN_CLOSING_MPS = 0.5
"""Below this closing speed [m/s] on the first obstacle a point keeps the scenario's duration."""


def parse_values(spec: str, name: str, lo: float, hi: float, *, lo_open: bool = False) -> tuple:
    """Values from ``"a:b:step"`` (a to b inclusive) or ``"x,y,z"``; errors name the option."""
    text = str(spec).strip()
    try:
        parts = [float(p) for p in text.split(":")] if ":" in text else None
        values = None if parts else [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        parts = values = None
    if (parts is None and values is None) or (parts is not None and len(parts) != 3):
        raise ScenarioError(f"{name}: {spec!r} is neither START:STOP:STEP nor a comma-separated "
                            f"list of numbers")
    if parts is not None:
        a, b, step = parts
        if not (math.isfinite(step) and step > 0.0 and math.isfinite(a) and math.isfinite(b)
                and b >= a):
            raise ScenarioError(f"{name}: {spec!r} needs start <= stop and a step > 0")
        n = int(math.floor((b - a) / step + 1e-9)) + 1
        if n > MAX_POINTS:
            raise ScenarioError(f"{name}: {spec!r} makes {n} values (at most {MAX_POINTS})")
        values = [a + i * step for i in range(n)]
    if not values:
        raise ScenarioError(f"{name}: no values in {spec!r}")
    for x in values:
        check_range(name, x, lo, hi, lo_open=lo_open, err=ScenarioError)
    return tuple(sorted(set(round(x, 9) for x in values)))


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


def _is_xml(source: str) -> bool:
    return str(source).lower().endswith(".xml")


def check_source(source: str) -> str:
    """The scenario's name; ScenarioError if it cannot be swept (checked before any work)."""
    if _is_xml(source):
        from pathlib import Path

        if not Path(source).is_file():
            raise ScenarioError(f"scenario: {source} is not a file")
        return Path(source).stem
    from swerve.scenarios.builtin import load

    return load(source).scenario.name


def default_mu(source: str) -> float:
    """The scenario's own friction (a CommonRoad file's: from its underground, else 0.9)."""
    if _is_xml(source):
        from swerve.scenarios.commonroad_import import _friction, read_commonroad

        return _friction(read_commonroad(source)[0], None)
    from swerve.scenarios.builtin import load

    return load(source).road.friction


def _duration(gap_m: float, obstacle_length_m: float, obstacle_speed_mps: float, v: float,
              ego_length_m: float, at_least: float = 0.0) -> float:
    """Until the ego rear has passed the obstacle's front (at the initial speeds), then
    SETTLE_S; at least ``at_least``, at most 600 s. An obstacle the ego car does not close on
    (by MIN_CLOSING_MPS) is never passed: ``at_least`` (or the TOML default 6 s) then."""
    closing = v - obstacle_speed_mps
    if closing < MIN_CLOSING_MPS:
        return at_least or 6.0
    t_pass = (gap_m + obstacle_length_m + ego_length_m) / closing
    return min(max(at_least, t_pass + SETTLE_S), 600.0)


def point_case(source: str, speed_kmh: float, gap_m: float, mu: float, *,
               keep_min_period: bool = False):
    """The :class:`~swerve.scenarios.case.Case` of one grid point (see the module docstring);
    a TOML ``[planner] min_period_s`` is dropped (the point's own design gives T_min) unless
    ``keep_min_period``."""
    point = f"@{speed_kmh:g}kmh+{gap_m:g}m,mu{mu:g}"
    v = kmh_to_mps(speed_kmh)
    if _is_xml(source):
        from pathlib import Path

        from swerve.scenarios.commonroad_import import InjectedObstacle, load_commonroad
        from swerve.vehicle.params import get_preset

        ob = InjectedObstacle(gap_m)
        length = get_preset(XML_VEHICLE).length
        case = load_commonroad(source, speed_kmh=speed_kmh, friction=mu, obstacles=(ob,),
                               file_obstacles=False, vehicle=XML_VEHICLE,
                               name=Path(source).stem + point,
                               duration_s=_duration(gap_m, ob.length_m, 0.0, v, length))
        return dataclasses.replace(case, stop_when_passed=case.tracks[-1].id)
    from swerve.experiments.run import case_from_scenario
    from swerve.scenarios.builtin import load
    from swerve.scenarios.schema import Scenario

    sc = load(source)
    name = sc.scenario.name + point
    d = sc.to_dict()
    d["ego"]["speed_kmh"] = speed_kmh
    d["road"]["friction"] = mu
    if not keep_min_period:  # the point's own speed and friction give its own T_min
        d["planner"]["min_period_s"] = None
    first = d["obstacle"][0]
    first["x_m"] = gap_m
    v_obs = kmh_to_mps(first["speed_kmh"])
    d["scenario"]["duration_s"] = _duration(gap_m, first["length_m"], v_obs,
                                            v, sc.vehicle.params().length,
                                            at_least=d["scenario"]["duration_s"])
    d["scenario"]["name"] = name
    case = case_from_scenario(Scenario.from_dict(d, name))
    return dataclasses.replace(case, stop_when_passed=case.tracks[0].id)


def _row(speed_kmh: float, gap_m: float, mu: float, summary: dict | None,
         message: str = "") -> dict:
    row = dict.fromkeys(ROW_KEYS)
    row.update(speed_kmh=speed_kmh, gap_m=gap_m, mu=mu, message=message)
    if summary is None:
        row["outcome"] = "refused"
        return row
    for k in ROW_KEYS[3:-1]:
        x = summary.get(k)
        row[k] = None if isinstance(x, float) and not math.isfinite(x) else x
    row["obstacles_not_passed"] = len(summary.get("obstacles_not_passed") or ())
    if summary.get("plant_error"):
        row["message"] = str(summary["plant_error"])
    return row


def run_group(source: str, speed_kmh: float, mu: float, gaps_m: Sequence[float],
              plant: str | None = None, keep_min_period: bool = False,
              controller: str | None = None, planner_impl: str = "python") -> list[dict]:
    """Every gap at one speed and friction: one design, one closed-loop run per gap (tracked
    by ``controller``, None: the scenario's; planned by ``planner_impl``, python or c)."""
    from swerve.control.design import design_cpc
    from swerve.experiments.run import run_case
    from swerve.vehicle.actuator import ActuatorParams

    rows, design = [], None
    for gap in gaps_m:
        try:
            case = point_case(source, speed_kmh, gap, mu, keep_min_period=keep_min_period)
            if controller is not None:
                case = case.with_controller(controller)
        except ScenarioError as e:  # this point cannot be represented: a refusal is a result
            rows.append(_row(speed_kmh, gap, mu, None, str(e)))
            continue
        sc = case.scenario
        if design is None:
            act = ActuatorParams(sc.actuator.natural_freq_hz, sc.actuator.damping,
                                 sc.actuator.delay_s)
            design = design_cpc(sc.vehicle.params(), act, v=case.v0, mu=sc.road.friction)
        run = run_case(case, plant, oracles=False, design=design, planner_impl=planner_impl)
        rows.append(_row(speed_kmh, gap, mu, run.summary))
    return rows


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
    planner (c; each worker builds or loads it from the user's cache).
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
    groups = [(v, mu) for mu in grid.mus for v in grid.speeds_kmh]
    t0 = time.perf_counter()
    done = [0]

    def tick() -> None:
        done[0] += 1
        if progress is not None:
            progress(done[0], len(groups))

    if workers == 1:
        parts = []
        for v, mu in groups:
            parts.append(run_group(source, v, mu, grid.gaps_m, plant, keep_min_period,
                                   controller, planner_impl))
            tick()
    else:
        parts = _dask_groups(source, groups, grid.gaps_m, plant, workers, tick,
                             keep_min_period, controller, planner_impl)
    rows = [r for part in parts for r in part]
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


def _dask_groups(source, groups, gaps, plant, workers: int, tick,
                 keep_min_period: bool = False, controller: str | None = None,
                 planner_impl: str = "python") -> list[list[dict]]:
    try:
        import dask
        from dask.callbacks import Callback
    except ImportError as e:
        raise ScenarioError(f"--workers {workers} needs Dask (pip install 'swerve[sweep]'), or "
                            f"use --workers 1: {e}") from None
    tasks = [dask.delayed(run_group, pure=False)(source, v, mu, tuple(gaps), plant,
                                                 keep_min_period, controller, planner_impl)
             for v, mu in groups]

    class _Tick(Callback):
        def _posttask(self, key, result, dsk, state, id):  # noqa: A002 - Dask's signature
            if isinstance(result, list):
                tick()

    with _Tick():
        return list(dask.compute(*tasks, scheduler="processes", num_workers=workers))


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


__all__ = ["GRID_LIMITS", "OUTCOMES", "ROW_KEYS", "SweepGrid", "default_mu", "parse_values",
           "point_case", "run_group", "sweep", "write_sweep"]
