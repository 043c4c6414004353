"""``swerve bench campaign``: closed-loop points per second of a fixed campaign on Dask."""

from __future__ import annotations

import time

from swerve.experiments.campaign import (
    DEFAULT_CHUNK,
    Campaign,
    _client,
    _design_key,
    design_for,
    run_chunk,
)


def _by_design(source: str, points) -> dict[tuple, list[dict]]:
    """The points grouped by their design point (one design each)."""
    groups: dict[tuple, list[dict]] = {}
    for p in points:
        groups.setdefault(_design_key(source, p), []).append(p)
    return groups


BENCH_AXES = {"speed_kmh": tuple(float(v) for v in range(50, 131, 10)),
              "gap_m": tuple(float(g) for g in range(10, 81, 5)),
              "mu": (0.5, 0.7, 0.9)}
"""``swerve bench campaign``'s fixed campaign: paper-scenario-1 on the single-track plant over
9 speeds x 15 gaps x 3 frictions = 405 points (27 design points)."""


def bench_campaign(workers: int = 1, *, limit: int | None = None,
                   scheduler: str | None = None) -> dict:
    """Closed-loop points per second of wall time on a Dask cluster of ``workers`` processes:
    the designs are computed first and timed apart (``design_s_total``: the wall time of that
    phase), the cluster's start-up is excluded; ``limit`` runs only the first points (tests)."""
    from dask.distributed import wait

    camp = Campaign(scenario="paper-scenario-1", plant="single-track", axes=BENCH_AXES,
                    chunk_size=DEFAULT_CHUNK, name="bench")
    pts = list(camp.points())[:limit]
    with _client(workers, scheduler) as client:
        client.wait_for_workers(workers)
        groups = _by_design(camp.scenario, pts)
        # warm every worker (imports, numba caches) on one throw-away point
        warm = client.submit(design_for, camp.scenario, next(iter(groups)),
                             plant="single-track", pure=False)
        # (through run_chunk: its first chunk also freezes the worker's heap)
        wait([client.submit(run_chunk, camp.scenario, pts[:1], warm, "single-track", False,
                            pure=False, workers=[w]) for w in client.scheduler_info()["workers"]])
        t0 = time.perf_counter()
        # a design: the CPC's, the tracker's and its validated ceiling (swerve design's)
        designs = {k: client.submit(design_for, camp.scenario, k, plant="single-track",
                                    pure=False) for k in groups}
        wait(list(designs.values()))
        t_design = time.perf_counter() - t0
        t1 = time.perf_counter()
        futs = [client.submit(run_chunk, camp.scenario, ps[i:i + camp.chunk_size], designs[k],
                              "single-track", False, pure=False)
                for k, ps in groups.items() for i in range(0, len(ps), camp.chunk_size)]
        n = sum(len(f.result()) for f in futs)
        wall = time.perf_counter() - t1
    rate = n / wall
    return {"points": n, "workers": workers, "runs_per_s": rate,
            "runs_per_s_per_worker": rate / workers, "design_s_total": t_design,
            "designs": len(groups)}


__all__ = ["BENCH_AXES", "bench_campaign"]
