"""``swerve bench planners``: swerve's planner against its peers on the same cases, in one process.

Every case runs once per planner on the same plant with the same tracking controller (the CPC
of the case's own design) and the same braking fallback; only the planning layer changes.
swerve plans on detection and re-plans on obstacle changes (its :class:`Replanner`); the peers
re-plan in receding horizon every ``PEER_REPLAN_S`` while an obstacle is ahead
(:mod:`swerve.bench.peer_run`). A case is a success for a planner when its executed run is
collision-free and on the road by both oracles: swerve's own footprint check
(:mod:`swerve.sim.clearance`, ``road_departure_m``) and the CommonRoad drivability checker
(:func:`swerve.scenarios.commonroad_export.commonroad_oracles`), and the two agree (a case
where they disagree is a failure). Every planner meets every road user of the case: the
injected-obstacle cases keep the file's own traffic. Plan latency is the wall time
of each planner call (median, p99, max over all calls of all cases).

Default cases (shipped in the package): the built-in paper scenarios and the CommonRoad files
in ``swerve/scenarios/commonroad_files`` at their own speed and with an injected static
obstacle in the ego lane at several speeds and distances (:func:`default_cases`).
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path as FilePath

import numpy as np

from swerve.errors import ScenarioError

PLANNERS = ("swerve", "nmpc", "reactive")
PEER_REPLAN_S = 0.1
"""Receding-horizon period [s] of the peers (10 Hz, a usual rate for an NMPC or lattice)."""
INJECTED_SPEEDS_KMH = (60.0, 90.0)
INJECTED_GAPS_M = (40.0, 60.0)
INJECTION_FILES = ("ZAM_Tutorial-1_1_T-1.xml", "ZAM_Over-1_1.xml", "DEU_A9-3_1_T-1.xml")
"""Files that get injected obstacles (two-lane roads with room to swerve, and the A9's
motorway of varying curvature with its recorded traffic)."""
BUILTIN_CASES = ("paper-scenario-1", "paper-scenario-2", "paper-fig20", "s-bend")


@dataclass(frozen=True)
class BenchCase:
    """One benchmark case: a built-in/TOML scenario or a CommonRoad file with options."""

    name: str
    source: str  # built-in name, TOML path or CommonRoad XML path
    speed_kmh: float | None = None
    obstacle_at_m: float | None = None  # an injected static obstacle in the ego lane

    def load(self):
        """The :class:`swerve.scenarios.case.Case` of this benchmark case."""
        from swerve.experiments.run import case_from_scenario

        if self.source.endswith(".xml"):
            from swerve.scenarios.commonroad_import import InjectedObstacle, load_commonroad

            if self.obstacle_at_m is None:
                return load_commonroad(self.source, speed_kmh=self.speed_kmh, name=self.name)
            # the injected obstacle joins the file's own traffic: every planner meets every
            # road user of the file
            return load_commonroad(self.source, speed_kmh=self.speed_kmh,
                                   obstacles=(InjectedObstacle(self.obstacle_at_m),),
                                   name=self.name)
        from swerve.scenarios.builtin import load

        return case_from_scenario(load(self.source))


def commonroad_dir() -> FilePath:
    """The folder of the shipped CommonRoad files."""
    return FilePath(str(resources.files("swerve.scenarios") / "commonroad_files"))


def default_cases() -> list[BenchCase]:
    """The default test set: built-ins, shipped files as they are, and with injected obstacles."""
    cases = [BenchCase(n, n) for n in BUILTIN_CASES]
    cases += cases_from_dir(commonroad_dir(), inject=False)
    for f in INJECTION_FILES:
        cases += _injected(commonroad_dir() / f)
    return cases


def _injected(path: FilePath) -> list[BenchCase]:
    """A CommonRoad file with an obstacle at each of INJECTED_GAPS_M and INJECTED_SPEEDS_KMH."""
    return [BenchCase(f"{path.stem}+obstacle@{gap:g}m@{kmh:g}kmh", str(path), kmh, gap)
            for kmh in INJECTED_SPEEDS_KMH for gap in INJECTED_GAPS_M]


def cases_from_dir(folder: str | FilePath, inject: bool = True) -> list[BenchCase]:
    """Every CommonRoad XML (and scenario TOML) in ``folder``; with ``inject`` each XML also
    with an injected obstacle at each of INJECTED_GAPS_M and INJECTED_SPEEDS_KMH."""
    folder = FilePath(folder)
    if not folder.is_dir():
        raise ScenarioError(f"--scenarios: {folder} is not a folder")
    cases = []
    for p in sorted(folder.iterdir()):
        if p.suffix == ".toml":
            cases.append(BenchCase(p.stem, str(p)))
        elif p.suffix == ".xml":
            cases.append(BenchCase(p.stem, str(p)))
            if inject:
                cases += _injected(p)
    if not cases:
        raise ScenarioError(f"--scenarios: no .xml or .toml scenario files in {folder}")
    return cases


@dataclass
class CaseResult:
    """One planner on one case."""

    case: str
    planner: str
    status: str  # "ok", "refused" (the case cannot be represented) or "error"
    success: bool = False
    outcome: str | None = None
    latencies_us: list[float] = field(default_factory=list)
    max_tracking_error_m: float | None = None
    peak_lateral_accel_g: float | None = None
    min_clearance_m: float | None = None
    swerve_collision_free: bool | None = None
    swerve_on_road: bool | None = None
    commonroad_collision_free: bool | None = None
    commonroad_on_road: bool | None = None
    oracles_agree: bool | None = None  # False: the oracles disagree, a failure
    message: str = ""

    def row(self) -> dict:
        """JSON-able row (latencies summarised)."""
        d = {k: getattr(self, k) for k in (
            "case", "planner", "status", "success", "outcome", "max_tracking_error_m",
            "peak_lateral_accel_g", "min_clearance_m", "swerve_collision_free",
            "swerve_on_road", "commonroad_collision_free", "commonroad_on_road",
            "oracles_agree", "message")}
        d["plans"] = len(self.latencies_us)
        d["median_latency_ms"] = (statistics.median(self.latencies_us) / 1e3
                                  if self.latencies_us else None)
        return d


def make_peer(name: str):
    """A fresh peer planner by name (ScenarioError naming the extra when it is missing)."""
    try:
        if name == "nmpc":
            from swerve.bench.peers.nmpc import NMPCPlanner

            return NMPCPlanner()
        if name == "reactive":
            from swerve.bench.peers.reactive import ReactivePeer

            return ReactivePeer()
    except ImportError as e:
        raise ScenarioError(f"planner {name!r} needs the peers extra (pip install "
                            f"'swerve[peers]'): {e}") from None
    raise ScenarioError(f"planner must be one of {', '.join(PLANNERS)}, got {name!r}")


def _road_case(case):
    """The CommonRoad scenario a peer sees as its road: the file's, or one built for a TOML."""
    from swerve.scenarios.case import CommonRoadCase

    if case.commonroad is not None:
        return case.commonroad
    from commonroad.scenario.scenario import Scenario

    from swerve.scenarios.commonroad_build import lanelet_network_for_road, scenario_id_for

    net = lanelet_network_for_road(case.road, case.limits.left, case.limits.right)
    sc = Scenario(dt=0.1, scenario_id=scenario_id_for(case.name))
    sc.add_objects(net)
    return CommonRoadCase(sc, None, f"built from {case.name}")


def _peer_factory(name: str):
    """A ``supervisor_factory`` for run_case that puts peer ``name`` in the loop."""
    from swerve.bench.peer_run import PeerSupervisor
    from swerve.bench.peers import PlanningContext

    def factory(case, vehicle, design, config, ctrl):
        ctx = PlanningContext(road=case.road, s_front0=case.s_front0, limits=case.limits,
                              config=config, vehicle=vehicle, commonroad=_road_case(case))
        return PeerSupervisor(make_peer(name), ctx, case.tracks, ctrl, case.v0, case.duration,
                              replan_period=PEER_REPLAN_S)

    return factory


def run_one(bcase: BenchCase, planner: str, case=None) -> CaseResult:
    """Run ``planner`` on one case and judge it with both oracles."""
    from swerve.experiments.run import run_case
    from swerve.scenarios.commonroad_import import UnsupportedScenario

    try:
        case = case if case is not None else bcase.load()
    except UnsupportedScenario as e:
        return CaseResult(bcase.name, planner, "refused", message=str(e))
    factory = None if planner == "swerve" else _peer_factory(planner)
    run = run_case(case, supervisor_factory=factory)
    s = run.summary
    orc = s["oracles"]
    res = CaseResult(
        bcase.name, planner, "ok", outcome=s["outcome"], latencies_us=list(run.latencies_us),
        max_tracking_error_m=s["max_tracking_error_m"],
        peak_lateral_accel_g=s["peak_lateral_accel_g"], min_clearance_m=s["min_clearance_m"],
        swerve_collision_free=orc["swerve_collision_free"], swerve_on_road=orc["swerve_on_road"],
        commonroad_collision_free=orc["commonroad_collision_free"],
        commonroad_on_road=orc["commonroad_on_road"])
    res.oracles_agree = bool(orc.get("agree"))
    res.success = bool(res.swerve_collision_free and res.swerve_on_road
                       and res.commonroad_collision_free and res.commonroad_on_road
                       and res.oracles_agree and s["outcome"] != "plant_error")
    return res


def bench_planners(cases: Sequence[BenchCase], planners: Sequence[str] = PLANNERS,
                   progress: Callable[[str, str], None] | None = None,
                   out_dir: str | FilePath | None = None) -> dict:
    """Every planner on every case; the JSON object of ``swerve bench planners --json``.

    With ``out_dir``, also writes it there as ``bench_planners.json`` with the figures
    ``plan_latency.png`` and ``outcomes.png``.
    """
    for p in planners:
        if p not in PLANNERS:
            raise ScenarioError(f"planner must be one of {', '.join(PLANNERS)}, got {p!r}")
    try:  # one BLAS/OpenMP thread for every planner: latencies compare like with like
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - part of the peers extra
        import contextlib

        limits = contextlib.nullcontext()
    else:
        limits = threadpool_limits(1)
    with limits:
        results = _run_all(cases, planners, progress)
    out = summarise(results, planners)
    if out_dir is not None:
        import json

        from swerve.report.bench_plots import plot_bench

        d = FilePath(out_dir)
        d.mkdir(parents=True, exist_ok=True)
        (d / "bench_planners.json").write_text(json.dumps(out, indent=2, allow_nan=False))
        plot_bench(results, planners, d)
    return out


def _run_all(cases, planners, progress) -> list[CaseResult]:
    results: list[CaseResult] = []
    for bc in cases:
        for p in planners:
            if progress is not None:
                progress(bc.name, p)
            # a fresh case each run (planners may not share it); a refusal is a result
            results.append(run_one(bc, p))
    return results


def _stats(lat_us: list[float]) -> tuple[float | None, float | None, float | None]:
    if not lat_us:
        return None, None, None
    a = np.asarray(lat_us) / 1e3
    return float(np.median(a)), float(np.percentile(a, 99)), float(np.max(a))


def summarise(results: list[CaseResult], planners: Sequence[str]) -> dict:
    """The benchmark table: per planner success rate, latency stats, worst tracking error."""
    ran = [r for r in results if r.status == "ok"]
    case_names = sorted({r.case for r in ran})
    out: dict = {"cases": len(case_names), "planners": {}, "latency_ratio": {},
                 "refused": sorted({r.case for r in results if r.status == "refused"})}
    for p in planners:
        rs = [r for r in ran if r.planner == p]
        lat = [x for r in rs for x in r.latencies_us]
        med, p99, mx = _stats(lat)
        errs = [r.max_tracking_error_m for r in rs if r.max_tracking_error_m is not None]
        ays = [r.peak_lateral_accel_g for r in rs if r.peak_lateral_accel_g is not None]
        out["planners"][p] = {
            "success_rate": (sum(r.success for r in rs) / len(rs)) if rs else None,
            "successes": sum(r.success for r in rs),
            "median_latency_ms": med, "p99_latency_ms": p99, "max_latency_ms": mx,
            "plans": len(lat),
            "max_tracking_error_m": max(errs) if errs else None,
            "peak_lateral_accel_g": max(ays) if ays else None,
        }
    base = out["planners"].get("swerve", {}).get("median_latency_ms")
    for p in planners:
        if p == "swerve":
            continue
        m = out["planners"][p]["median_latency_ms"]
        out["latency_ratio"][p] = (m / base) if (m is not None and base) else None
    by_case: dict[str, dict[str, CaseResult]] = {}
    for r in ran:
        by_case.setdefault(r.case, {})[r.planner] = r
    out["peer_only_successes"] = [
        {"case": c, "planner": p} for c, d in by_case.items() for p, r in d.items()
        if p != "swerve" and r.success and "swerve" in d and not d["swerve"].success]
    out["results"] = [r.row() for r in results]
    return out


__all__ = ["BenchCase", "CaseResult", "PLANNERS", "bench_planners", "cases_from_dir",
           "default_cases", "run_one", "summarise"]
