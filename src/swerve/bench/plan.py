"""Planner benchmark: full plans (detection to chosen manoeuvre) over random threat scenarios."""

from __future__ import annotations

import gc
import time

import numpy as np

from swerve.planning.planner import plan
from swerve.planning.types import EgoState, Obstacle, PlannerConfig, RoadLimits
from swerve.planning.verdict import NoThreat
from swerve.units import kmh_to_mps


def random_scenario(rng: np.random.Generator, *, n_obstacles: int | None = None,
                    curvature: bool = True, initial_state: bool = True):
    """A random threat scenario (ego, road, obstacles, config); obstacle 0 is on the path."""
    # Speed 30-150 km/h, mu 0.2-1, T_min 0.8-2 s, T_r 0.1-0.3 s, road 1-3 lanes either side,
    # obstacles 0.5-6 m long, 0.5-2.5 m wide, 5-120 m ahead, static or moving (oncoming to
    # nearly the ego's speed, lateral -2..2 m/s), some with a heading.
    v = kmh_to_mps(rng.uniform(30.0, 150.0))
    L_e = rng.uniform(3.8, 5.2)
    W_e = rng.uniform(1.6, 2.0)
    right = -rng.uniform(0.5 * W_e + 0.2, 2.5)
    left = rng.uniform(0.5 * W_e + 0.2, 9.0)
    kappa = 0.0
    mu = rng.uniform(0.2, 1.0)
    cfg = PlannerConfig(mu=mu, T_min=rng.uniform(0.8, 2.0), T_r=rng.uniform(0.1, 0.3))
    if curvature and rng.random() < 0.3:
        kappa = rng.uniform(-0.4, 0.4) * cfg.rho_max(v)
    y0 = float(np.clip(rng.uniform(-0.3, 0.3), right + 0.5 * W_e, left - 0.5 * W_e))
    psi0 = rho0 = 0.0
    if initial_state and rng.random() < 0.3:
        psi0 = rng.uniform(-0.02, 0.02)
        rho0 = kappa + rng.uniform(-0.3, 0.3) * cfg.rho_max(v)
    ego = EgoState(v=v, y=y0, psi=psi0, rho=rho0, length=L_e, width=W_e)
    road = RoadLimits(left=left, right=right, curvature=kappa)
    n = int(rng.integers(1, 4)) if n_obstacles is None else n_obstacles
    obs = []
    for j in range(n):
        L = rng.uniform(0.5, 6.0)
        W = rng.uniform(0.5, 2.5)
        gap = rng.uniform(5.0, 120.0)
        u = rng.random()
        vx = 0.0 if u < 0.4 else (rng.uniform(-5.0, v - 1.0) if j == 0 else
                                  rng.uniform(-5.0, v + 5.0))
        vy = 0.0 if rng.random() < 0.4 else rng.uniform(-2.0, 2.0)
        heading = 0.0 if rng.random() < 0.7 else rng.uniform(-0.4, 0.4)
        o = Obstacle(gap, 0.0, L, W, vx, vy, heading, id=j)
        Lb, Wb = o.bbox
        if j == 0:  # on the straight path at some time of its collision window
            dv = v - vx
            t_s, t_e = gap / dv, (gap + Lb + L_e) / dv
            t = rng.uniform(t_s, t_e)
            y = y0 - vy * t + rng.uniform(-0.9, 0.9) * 0.5 * (Wb + W_e)
        else:
            y = rng.uniform(right - 2.0, left + 2.0)
        obs.append(Obstacle(gap, y, L, W, vx, vy, heading, id=j))
    return ego, road, obs, cfg


def threat_scenarios(n: int, seed: int = 0, **kw) -> list:
    """n random scenarios, each one a threat (the collision check triggers)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        sc = random_scenario(rng, **kw)
        if not isinstance(plan(*sc), NoThreat):
            out.append(sc)
    return out


IMPLS = ("python", "c")
"""The planners ``bench_plan`` times: swerve's own (numba kernel and verdict), the exported C."""


PASSES = 3
"""Passes over the scenarios: each plan's time is its fastest pass, so that a preemption of the
(virtual) machine, which is not the planner's time, does not land in its p99 or max."""


def bench_plan(n: int = 10000, seed: int = 0, impl: str = "python", passes: int = PASSES) -> dict:
    """Time full plans (Algorithm 1 included, default steps) over n random threat scenarios,
    each its fastest of ``passes``; ``impl`` "c": the exported C planner (:func:`bench_plan_c`),
    the same keys."""
    _check_passes(passes)
    if impl == "c":
        return bench_plan_c(n, seed, passes=passes)[0]
    if impl != "python":
        raise ValueError(f"impl must be one of {', '.join(IMPLS)}, got {impl!r}")
    scenarios = threat_scenarios(n, seed)
    for sc in scenarios[:50]:  # warm-up (numba's cache loads on first call)
        plan(*sc)
    times = np.full(len(scenarios), np.inf)
    clock = time.perf_counter_ns
    # what a real-time loop does after its set-up: the long-lived objects (here the 10 000
    # scenarios) leave the collector's view, so no full collection lands in a cycle
    gc.collect()
    gc.freeze()
    try:
        for _ in range(passes):
            for i, sc in enumerate(scenarios):
                t = clock()
                plan(*sc)
                times[i] = min(times[i], clock() - t)
    finally:
        gc.unfreeze()
    return _timing(times / 1000.0, passes)


def _check_passes(passes) -> None:
    if isinstance(passes, bool) or not isinstance(passes, int) or passes < 1:
        raise ValueError(f"passes must be an int >= 1, got {passes!r}")


def _timing(us: np.ndarray, passes: int) -> dict:
    """:func:`bench_plan`'s keys from each plan's time [us] (its fastest of ``passes``)."""
    return {"plans": len(us), "median_us": float(np.median(us)),
            "p99_us": float(np.percentile(us, 99)), "max_us": float(us.max()),
            "batch_plans_per_s": None, "passes": passes}


def bench_plan_c(n: int = 10000, seed: int = 0, planner=None,
                 passes: int = PASSES) -> tuple[dict, dict]:
    """:func:`bench_plan` on the exported C planner: each ``swerve_plan`` call timed inside C
    (the harness ``swerve_planner_bench.c``, ``clock_gettime``; the planner itself makes no
    system call) over the same scenarios, after a warm-up pass, each plan its fastest of
    ``passes``; (the timing, with :func:`bench_plan`'s keys, and the worst case over the plans
    of each operation count with its bound: ``{name: {"max": ..., "bound": ...}}``, see
    :func:`swerve.export.c_planner.op_bounds`). ``planner``: a CPlanner built with
    ``bench=True`` (default: built here)."""
    from swerve.export.c_planner import COUNTS, CPlanner, op_bounds
    from swerve.planning.planner import obstacle_rows, straight_prefix

    _check_passes(passes)
    scenarios = threat_scenarios(n, seed)
    planner = CPlanner.build(bench=True) if planner is None else planner
    ego = np.array([sc[0]._row for sc in scenarios])
    road = np.array([sc[1]._row for sc in scenarios])
    cfg = np.array([sc[3]._row for sc in scenarios])
    obs = [obstacle_rows(sc[2]) for sc in scenarios]
    pre = [straight_prefix(sc[0], sc[1], sc[3].t_start) for sc in scenarios]
    t0 = np.array([sc[3].t_start for sc in scenarios])
    k = min(50, len(scenarios))  # warm-up: the code and the work block in the caches
    planner.time_plans(ego[:k], road[:k], cfg[:k], obs[:k], pre[:k], t0[:k])
    ns, _, counts = planner.time_plans(ego, road, cfg, obs, pre, t0)
    for _ in range(passes - 1):
        ns = np.minimum(ns, planner.time_plans(ego, road, cfg, obs, pre, t0)[0])
    res = _timing(ns / 1000.0, passes)
    bounds = [op_bounds(cfg[i], obs[i].shape[0]) for i in range(len(scenarios))]
    ops = {name: {"max": int(counts[:, i].max()),
                  "bound": max(b[name] for b in bounds) if name in bounds[0] else None}
           for i, name in enumerate(COUNTS)}
    return res, ops


if __name__ == "__main__":  # pragma: no cover
    import json

    print(json.dumps(bench_plan(), indent=1))
