"""Compile swerve's numba kernels once, before the suite: ``make test`` runs this first.

Numba compiles a kernel on its first call and caches it next to its source (``cache=True``);
on a fresh clone nothing is cached yet, and every pytest-xdist worker would compile the same
kernels at the same time. Two processes here compile them once between them (the planning
and CommonRoad plants' kernels in one, the rest of the closed loops' in the other), and the
workers load them from the cache.
Not a test: a warm-up whose only effect is the cache (a kernel it misses is compiled by the
first test that calls it, as before).
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ProcessPoolExecutor


def _planning() -> str:
    """The planner's kernels: plans of random threats (their last points included)."""
    from swerve.bench.plan import threat_scenarios
    from swerve.planning import plan

    for sc in threat_scenarios(40, seed=0):
        plan(*sc)
    return "planning"


def _mb_plant() -> str:
    """The CommonRoad MB plant's kernels, in a closed loop (after the planner's: cached); the
    STD plant's and the model-inversion feedforward's."""
    from swerve.experiments.run import run_case
    from swerve.scenarios.builtin import load_case

    case = load_case("paper-scenario-1")
    run_case(case, "commonroad-mb", oracles=False)
    run_case(case.with_controller("cpc-ff"), "commonroad-std", oracles=False)
    return "CommonRoad plants"


def _planning_then_mb() -> str:
    return f"{_planning()}, {_mb_plant()}"


def _closed_loop() -> str:
    """The closed loop's kernels: the single-track plant, the trackers, the road, the judge;
    pure pursuit's and the MPC's."""
    from swerve.control.baselines.factory import make_controller
    from swerve.experiments.run import run_case
    from swerve.road import double_lane_change
    from swerve.scenarios.builtin import load_case
    from swerve.sim import simulate
    from swerve.vehicle import COMPACT_SEDAN, make_plant

    run_case(load_case("paper-scenario-1"))
    for name in ("pure-pursuit", "mpc"):
        simulate(make_plant("single-track", COMPACT_SEDAN, None, 1.0),
                 make_controller(name, COMPACT_SEDAN, None, 15.0, 1.0), double_lane_change(54.0),
                 1.0, 15.0)
    return "closed loop"


def main() -> int:
    t0 = time.perf_counter()
    with ProcessPoolExecutor(2) as pool:
        done = [f.result() for f in [pool.submit(_planning_then_mb), pool.submit(_closed_loop)]]
    print(f"numba kernels compiled ({', '.join(done)}) in {time.perf_counter() - t0:.0f} s",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
