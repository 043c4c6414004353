"""``swerve campaign CAMPAIGN.toml``: a scenario over many axes, on a Dask cluster, streamed.

A campaign file names a scenario (built-in name, TOML path or CommonRoad XML) and axes, each a
list or ``"START:STOP:STEP"``; the points are their Cartesian product, each a full closed-loop
run judged like ``swerve run`` (without the drivability checker unless ``oracles``)::

    [campaign]
    scenario = "paper-scenario-1"
    plant = "single-track"            # default: the scenario's
    controller = "cpc"                # the tracker of every point (default: the scenario's)
    keep_min_period = false           # true: a TOML scenario's min_period_s at every point
    [axes]                            # an axis left out keeps the scenario's value
    speed_kmh = "50:130:20"
    gap_m = [20, 40, 60]
    mu = [0.5, 0.9]                   # the road's
    design_mu = [0.9]                 # what the controller and the planner were designed for
    actuator_delay_s = [0.06, 0.16]   # the car's (the design keeps the scenario's)
    gyro_bias_radps = [0.0, 0.01]
    seed = "0:4:1"

The axes (:data:`AXES`): ``scenario`` (scenario names or paths, relative to the campaign
file: a campaign over several scenarios; then ``[campaign] scenario`` may be left out),
``speed_kmh``, ``gap_m`` (the first obstacle's), ``overlap`` (the
first obstacle's lateral offset from the ego car's centre line as a fraction of the ego car's
width, > 0 to the left: Euro NCAP's +-50 % is +-0.5; TOML scenarios), ``mu`` (the road's),
``design_mu``, ``obstacle_lateral_speed_mps`` and ``detection_delay_s`` (the first
obstacle's; TOML scenarios), ``actuator_delay_s``, ``actuator_hz`` and ``stiffness_scale`` (the
car's against the design's), ``gyro_bias_radps``, ``position_noise_m``, ``track_dropout``,
``track_jitter_m`` (seeded by ``seed``: :class:`swerve.sim.perturb.Perturbation`) and
``plant``. A point's design is for its own speed and friction unless ``design_mu`` says
otherwise; designs are computed once per distinct design point, on the cluster, and shared.

Execution: Dask distributed, an in-process ``LocalCluster`` of ``workers`` processes by
default (one worker: this process, no cluster), or an existing cluster (``scheduler`` =
``tcp://HOST:PORT``). Points run in chunks
(``chunk_size``, one design each); each finished chunk is appended to the Parquet dataset
``rows/`` (pyarrow: one ``part-*.parquet`` per chunk, written whole then renamed), so a re-run of
an interrupted campaign skips the points already there (by ``point_key``, among the rows of
its own ``setup_key``: the scenario files' contents, plant, tracker, planner and oracles, so
that a folder resumed with an edited file runs its points again and never mixes the two in
its summary; ``campaign.json`` says how many rows of other setups it left alone). The points are
generated lazily, design point by design point (:func:`design_groups`), and at most
:data:`IN_FLIGHT_PER_WORKER` chunks per worker are queued at a time: memory holds those chunks
and 8 bytes per point already done (:func:`done_keys`), never the grid. ``campaign.json``
(points, done, counts, wall time, the file, the swerve version) and ``campaign.html`` (counts,
an outcome map over the first two varied axes) are written at the end. The engine
(:func:`run_points`: the chunks, their designs, :func:`run_chunk`, each finished chunk's rows
to a sink) also runs ``swerve sweep``, a campaign over ``speed_kmh``, ``gap_m`` and ``mu``
whose rows it keeps (in this process for one worker); a point (its case, design, run and
row) is :mod:`swerve.experiments.points`'. The rows carry the
axes' values, ``swerve sweep``'s row columns (its ``impact_speed_mps`` is a Brake verdict's
*predicted* impact speed) and ``contact_speed_mps``, the executed impact: the largest relative
speed at a first contact, None without one.

Built-in campaigns (:data:`BUILTIN_CAMPAIGNS`, the test protocols, each file documenting its
source and what it simplifies) are files in ``swerve/experiments/protocols/``:
``load_campaign("euroncap-aes")`` (and ``swerve campaign euroncap-aes``) loads one by name.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import math
import os
import time
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from swerve.errors import ScenarioError
from swerve.experiments.campaign_store import (
    append_rows,
    done_keys,
    is_done,
    point_key,
    read_rows,
)
from swerve.experiments.points import (  # noqa: F401 - _base, _case: importable from here
    OUTCOMES,
    ROW_KEYS,
    _base,
    _case,
    _design_key,
    _scenario,
    check_source,
    design_for,
    parse_values,
    run_point,
)

AXES = ("scenario", "speed_kmh", "gap_m", "overlap", "mu", "design_mu",
        "obstacle_lateral_speed_mps", "detection_delay_s", "actuator_delay_s", "actuator_hz",
        "stiffness_scale", "gyro_bias_radps", "position_noise_m", "track_dropout",
        "track_jitter_m", "seed", "plant")
"""Campaign axes, in the order points are enumerated."""
TOML_ONLY = ("overlap", "obstacle_lateral_speed_mps", "detection_delay_s")
"""Axes that change a TOML scenario's first obstacle (a CommonRoad point injects its own)."""
CAMPAIGN_KEYS = ("scenario", "plant", "name", "chunk_size", "planner_impl", "controller",
                 "keep_min_period")
DEFAULT_CHUNK = 8
MAX_POINTS = 10_000_000


@dataclass(frozen=True)
class Campaign:
    """A parsed campaign file: the scenario, the plant override and the axes' values."""

    scenario: str
    plant: str | None
    axes: dict[str, tuple]
    chunk_size: int = DEFAULT_CHUNK
    name: str = ""
    text: str = ""
    planner_impl: str = "python"  # every point planned by the numba kernels, or "c"
    # a ``scenario`` axis: each value as written in the file -> the source it names
    sources: dict = field(default_factory=dict)
    keep_min_period: bool = False  # a TOML scenario's [planner] min_period_s at every point
    controller: str | None = None  # the tracker of every point (None: the scenario's)

    def source_of(self, point: dict) -> str:
        """The scenario source of a point: its ``scenario`` axis value's, else the campaign's."""
        return self.sources.get(point.get("scenario"), self.scenario)

    def points(self):
        """Every point (an axis -> value dict), in a fixed order."""
        names = list(self.axes)
        for values in itertools.product(*(self.axes[n] for n in names)):
            yield dict(zip(names, values, strict=True))

    @property
    def n_points(self) -> int:
        return math.prod(len(v) for v in self.axes.values()) if self.axes else 1


PROTOCOLS = Path(__file__).with_name("protocols")
"""Where the built-in campaigns (and their base scenarios) live."""
BUILTIN_CAMPAIGNS = ("euroncap-aes", "euroncap-ccfhol", "euroncap-ccfhol-50",
                     "euroncap-ccfhol-70")
"""Built-in campaign names: ``protocols/NAME.toml``."""


def campaign_file(name_or_path: str | os.PathLike) -> Path:
    """The file of a campaign: a path as given, else a built-in campaign's by name."""
    p = Path(name_or_path)
    if not p.exists() and str(name_or_path) in BUILTIN_CAMPAIGNS:
        return PROTOCOLS / f"{name_or_path}.toml"
    return p


def load_campaign(path: str | os.PathLike) -> Campaign:
    """Parse and check a campaign file (or a built-in campaign by name, :data:`BUILTIN_CAMPAIGNS`);
    ScenarioError naming the key on bad input."""
    p = campaign_file(path)
    try:
        text = p.read_text(encoding="utf-8")
        d = tomllib.loads(text)
    except FileNotFoundError:
        raise ScenarioError(f"{p}: no such campaign file (built-in campaigns: "
                            f"{', '.join(BUILTIN_CAMPAIGNS)})") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise ScenarioError(f"{p}: not a TOML campaign file: {e}") from None
    unknown = set(d) - {"campaign", "axes"}
    if unknown:
        raise ScenarioError(f"{p}: unknown table(s) {', '.join(sorted(unknown))} (a campaign "
                            f"has [campaign] and [axes])")
    c = d.get("campaign")
    axes_in = d.get("axes", {})
    if not isinstance(axes_in, dict):
        raise ScenarioError(f"{p}: [axes] must be a table")
    sources = _sources(p, axes_in.get("scenario"))
    if not isinstance(c, dict) or ("scenario" not in c and not sources):
        raise ScenarioError(f"{p}: [campaign] scenario (or an axes.scenario) is required")
    bad = set(c) - set(CAMPAIGN_KEYS)
    if bad:
        raise ScenarioError(f"{p}: unknown key campaign.{sorted(bad)[0]} (known: "
                            f"{', '.join(CAMPAIGN_KEYS)})")
    source = _source(p, c["scenario"]) if "scenario" in c else next(iter(sources.values()))
    from swerve.vehicle import PLANTS

    plant = c.get("plant")
    if plant is not None and plant not in PLANTS:
        raise ScenarioError(f"{p}: campaign.plant must be one of {', '.join(PLANTS)}, got "
                            f"{plant!r}")
    chunk = c.get("chunk_size", DEFAULT_CHUNK)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or not 1 <= chunk <= 10_000:
        raise ScenarioError(f"{p}: campaign.chunk_size must be an int in [1, 10000], got "
                            f"{chunk!r}")
    from swerve.experiments.run import PLANNER_IMPLS

    impl = c.get("planner_impl", "python")
    if impl not in PLANNER_IMPLS:
        raise ScenarioError(f"{p}: campaign.planner_impl must be one of "
                            f"{', '.join(PLANNER_IMPLS)}, got {impl!r}")
    from swerve.control.trackers import TRACKERS

    controller = c.get("controller")
    if controller is not None and controller not in TRACKERS:
        raise ScenarioError(f"{p}: campaign.controller must be one of {', '.join(TRACKERS)}, "
                            f"got {controller!r}")
    keep = c.get("keep_min_period", False)
    if not isinstance(keep, bool):
        raise ScenarioError(f"{p}: campaign.keep_min_period must be true or false, got "
                            f"{keep!r}")
    axes = {}
    for k in axes_in:
        if k not in AXES:
            raise ScenarioError(f"{p}: unknown axis axes.{k} (known: {', '.join(AXES)})")
    is_xml = any(s.lower().endswith(".xml") for s in [source, *sources.values()])
    for k in AXES:  # enumerated in AXES order, whatever the file's
        if k not in axes_in:
            continue
        axes[k] = tuple(sources) if k == "scenario" else _axis(p, k, axes_in[k])
        if is_xml and k in TOML_ONLY:
            raise ScenarioError(f"{p}: axes.{k} changes a TOML scenario's first obstacle; a "
                                f"CommonRoad point injects a static one")
    camp = Campaign(scenario=source, plant=plant, axes=axes, chunk_size=chunk,
                    name=str(c.get("name") or p.stem), text=text, planner_impl=impl,
                    sources=sources, keep_min_period=keep, controller=controller)
    if camp.n_points > MAX_POINTS:
        raise ScenarioError(f"{p}: {camp.n_points} points, more than {MAX_POINTS}")
    return camp


def _source(p: Path, raw) -> str:
    """A scenario source as the campaign file names it: a path relative to the file's folder
    (if there), a built-in name, a TOML or CommonRoad path; checked."""
    source = str(raw)
    if not Path(source).is_absolute() and (p.parent / source).exists():
        source = str(p.parent / source)
    try:
        check_source(source)
    except ScenarioError as e:
        raise ScenarioError(f"{p}: {e}") from None
    return source


def _sources(p: Path, raw) -> dict[str, str]:
    """An ``axes.scenario`` (a name or a list of them): each value -> its source."""
    if raw is None:
        return {}
    vals = [raw] if isinstance(raw, str) else raw
    if (not isinstance(vals, list) or not vals or any(not isinstance(v, str) for v in vals)
            or len(set(vals)) != len(vals)):
        raise ScenarioError(f"{p}: axes.scenario must be distinct scenario names or paths, got "
                            f"{raw!r}")
    return {v: _source(p, v) for v in vals}


_RANGES = {"speed_kmh": (5.0, 250.0), "gap_m": (0.0, 1000.0), "overlap": (-1.0, 1.0),
           "mu": (0.05, 1.5),
           "design_mu": (0.05, 1.5), "obstacle_lateral_speed_mps": (-20.0, 20.0),
           "detection_delay_s": (0.0, 60.0), "actuator_delay_s": (0.0, 1.0),
           "actuator_hz": (0.1, 100.0), "stiffness_scale": (0.2, 5.0),
           "gyro_bias_radps": (-1.0, 1.0), "position_noise_m": (0.0, 10.0),
           "track_dropout": (0.0, 1.0), "track_jitter_m": (0.0, 10.0), "seed": (0, 2**31)}


def _axis(p: Path, k: str, raw) -> tuple:
    name = f"axes.{k}"
    if k == "plant":
        from swerve.vehicle import PLANTS

        vals = [raw] if isinstance(raw, str) else raw
        if not isinstance(vals, list) or not vals or any(v not in PLANTS for v in vals):
            raise ScenarioError(f"{p}: {name} must be plant names ({', '.join(PLANTS)}), got "
                                f"{raw!r}")
        return tuple(vals)
    lo, hi = _RANGES[k]
    if isinstance(raw, str):
        try:
            vals = parse_values(raw, name, lo, hi)
        except ScenarioError as e:
            raise ScenarioError(f"{p}: {e}") from None
    else:
        vals = raw if isinstance(raw, list) else [raw]
        if not vals or any(isinstance(v, bool) or not isinstance(v, int | float) for v in vals):
            raise ScenarioError(f"{p}: {name} must be a list of numbers or "
                                f"\"START:STOP:STEP\", got {raw!r}")
        if len(set(vals)) != len(vals):
            raise ScenarioError(f"{p}: {name} repeats a value: {raw!r}")
    for v in vals:
        if not (math.isfinite(v) and lo <= v <= hi):
            raise ScenarioError(f"{p}: {name} values must be in [{lo:g}, {hi:g}], got {v!r}")
    if k == "seed":
        if any(v != int(v) for v in vals):
            raise ScenarioError(f"{p}: {name} values must be integers, got {list(vals)!r}")
        return tuple(int(v) for v in vals)
    return tuple(float(v) for v in vals)


def run_chunk(source: str, points: list[dict], design, plant, oracles: bool,
              planner_impl: str = "python", *, keep_min_period: bool = False,
              controller: str | None = None, freeze: bool = True) -> list[dict]:
    """A chunk of points sharing one design (:func:`~swerve.experiments.points.run_point`);
    ``freeze``: a worker's heap is frozen after its first chunk (not in a caller's process)."""
    if freeze:
        _freeze_once()
    return [run_point(source, p, design, plant, oracles, planner_impl,
                      keep_min_period=keep_min_period, controller=controller) for p in points]


_FROZEN = False


def _freeze_once() -> None:
    """Once per worker process, after its first design: what is alive then (the modules, the
    compiled kernels) leaves the garbage collector's view. A full collection of a worker's
    heap otherwise costs about 90 ms, paid every ~15 points; the points' own garbage is
    collected as before."""
    global _FROZEN
    if not _FROZEN:
        import gc

        gc.collect()
        gc.freeze()
        _FROZEN = True


# ---------------------------------------------------------------------------------- storage
def _columns(camp: Campaign) -> list[str]:
    return [*camp.axes, *(k for k in ROW_KEYS if k not in camp.axes), "oracles_agree",
            "contact_speed_mps", "point_key", "setup_key"]


def setup_key(camp: Campaign, oracles: bool = False) -> str:
    """A stable id of what a point's row depends on besides its axes' values: the scenario
    files' contents (a built-in's name), the plant, tracker, planner, min-period rule, the
    oracles and swerve's version. A folder's rows of another setup (the file edited, another
    plant) are neither skipped by a resumed campaign nor counted in its summary."""
    import hashlib

    from swerve import __version__

    def content(src: str) -> str:
        path = Path(src)
        if path.is_file():
            return hashlib.sha1(path.read_bytes()).hexdigest()
        return src

    setup = {"scenario": content(camp.scenario),
             "sources": {k: content(v) for k, v in sorted(camp.sources.items())},
             "plant": camp.plant, "controller": camp.controller,
             "planner_impl": camp.planner_impl, "keep_min_period": camp.keep_min_period,
             "oracles": bool(oracles), "swerve_version": __version__}
    return hashlib.sha1(json.dumps(setup, sort_keys=True).encode()).hexdigest()[:16]


SUMMARY_COLUMNS = ["outcome", "verdict", "min_clearance_m", "max_tracking_error_m",
                   "last_point_to_steer_m"]
"""The row columns the summary, its table and figures read (with the campaign's axes)."""


# ---------------------------------------------------------------------------------- running
DASK_LOG_LENGTH = 50
"""Entries of Dask's low-level logs (``distributed.admin.low-level-log-length``, Dask's
default 1000) in this process: the scheduler's transition log and its per-worker and
per-client message logs, the client's: each entry holds a chunk's task (its points), so that
at Dask's default the main process grew by ~2 KB a point for the first ~8000 points."""


@contextlib.contextmanager
def _client(workers: int, scheduler: str | None):
    """A Dask client: on an in-process LocalCluster of ``workers`` processes, or on the
    cluster at ``scheduler``; closed (with the local cluster) on exit. Dask's low-level logs
    in this process are kept short (:data:`DASK_LOG_LENGTH`)."""
    import dask
    from dask.distributed import Client, LocalCluster

    cluster = None
    # read when the scheduler, the client and each worker's stream are made: set throughout
    with dask.config.set({"distributed.admin.low-level-log-length": DASK_LOG_LENGTH}):
        if scheduler is None:
            # no statistical profiler in the workers: its per-task call trees cost a worker
            # about 13 KB a point (kept for the last 1000 s) and a stack sample every 10 ms;
            # and glibc's own malloc trimming (the nanny's MALLOC_TRIM_THRESHOLD_ fixes the
            # threshold, so every array over 128 KiB is mmapped and unmapped anew: a point
            # took 1.5x as long in a worker as in this process)
            with dask.config.set({"distributed.worker.profile.enabled": False,
                                  "distributed.nanny.pre-spawn-environ": _worker_environ()}):
                cluster = _local_cluster(LocalCluster, workers)
            client = Client(cluster)
        else:
            client = Client(scheduler)
        try:
            yield client
        finally:
            client.close()
            if cluster is not None:
                cluster.close()


def _local_cluster(LocalCluster, workers: int):
    """A LocalCluster of ``workers`` processes; a ScenarioError saying why when its workers
    cannot start, most often a script without a main guard (each worker process re-imports
    the script that started it, which then starts a cluster of its own)."""
    import multiprocessing

    if getattr(multiprocessing.current_process(), "_inheriting", False):
        raise ScenarioError(_GUARD)  # in such a worker, importing the script: say why
    try:
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                            dashboard_address=None)
    except RuntimeError as e:
        raise ScenarioError(f"Dask could not start {workers} local worker processes ({e}). "
                            f"{_GUARD}") from e


_GUARD = ("Worker processes re-import the script that starts them: a script that runs a sweep "
          "or campaign on several workers must do so under `if __name__ == \"__main__\":` "
          "(or use workers=1, which runs in this process).")


def _worker_environ() -> dict:
    """The environment a local cluster's nanny gives its workers: Dask's, without
    ``MALLOC_TRIM_THRESHOLD_`` (see :func:`_client`)."""
    import dask

    env = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}))
    env.pop("MALLOC_TRIM_THRESHOLD_", None)
    return env


def design_groups(camp: Campaign):
    """``((source, design key), points)`` of every design point, its points generated lazily:
    the design's axes (the scenario, the speed, and the friction designed for: ``design_mu``,
    else ``mu``) outermost, so that a grid of any size is never held."""
    names = list(camp.axes)
    outer = [n for n in ("scenario", "speed_kmh", "design_mu" if "design_mu" in names else "mu")
             if n in names]
    inner = [n for n in names if n not in outer]

    def group(fixed: dict):
        for vals in itertools.product(*(camp.axes[n] for n in inner)):
            p = {**fixed, **dict(zip(inner, vals, strict=True))}
            yield {n: p[n] for n in names}

    for vals in itertools.product(*(camp.axes[n] for n in outer)):
        fixed = dict(zip(outer, vals, strict=True))
        src = camp.source_of(fixed)
        yield (src, _design_key(src, fixed)), group(fixed)


def _todo_chunks(camp: Campaign, done):
    """``(design key, chunk)`` of the points not in ``done``, lazily, chunk by chunk."""
    for key, pts in design_groups(camp):
        chunk: list[dict] = []
        for p in pts:
            if not is_done(done, p):
                chunk.append(p)
                if len(chunk) == camp.chunk_size:
                    yield key, chunk
                    chunk = []
        if chunk:
            yield key, chunk


IN_FLIGHT_PER_WORKER = 3
"""Chunks queued per worker at a time: the cluster stays busy, the queue stays bounded."""


def run_campaign(camp: Campaign, out: Path, *, workers: int = 1, scheduler: str | None = None,
                 oracles: bool = False,
                 progress: Callable[[int, int], None] | None = None) -> dict:
    """Run (or resume) a campaign into ``out``; the ``--json`` object. One worker and no
    ``scheduler``: in this process (no cluster), as ``swerve sweep`` does."""
    here = workers == 1 and scheduler is None
    try:
        import pyarrow  # noqa: F401 - checked before any work

        if not here:
            import dask.distributed  # noqa: F401
    except ImportError as e:
        raise ScenarioError(f"swerve campaign needs Dask distributed and pyarrow (pip install "
                            f"'swerve[campaign]'): {e}") from None
    out.mkdir(parents=True, exist_ok=True)
    (out / "campaign.toml").write_text(camp.text, encoding="utf-8")
    setup = setup_key(camp, oracles)
    done = done_keys(out, setup)
    columns = _columns(camp)
    # the campaign's points already done (the folder may hold another campaign's rows too,
    # and rows of these points run in another setup: neither skipped nor counted)
    n_done = 0 if done.size == 0 else sum(1 for _, pts in design_groups(camp) for p in pts
                                          if is_done(done, p))
    t0 = time.perf_counter()

    def sink(rows: list[dict]) -> None:
        append_rows(out, [{**r, "setup_key": setup} for r in rows], columns)

    run_points(camp, sink, workers=workers, scheduler=scheduler, oracles=oracles, done=done,
               n_done=n_done, in_process=here, progress=progress)
    stats = campaign_stats(out, camp, setup)
    counts = {k: stats.counts.get(k, 0) for k in OUTCOMES}
    res = {"points": camp.n_points, "done": stats.done, "counts": counts,
           "wall_time_s": time.perf_counter() - t0, "setup_key": setup,
           "rows_of_other_setups": stats.other_rows}
    _write_summary(camp, out, res, stats, workers if scheduler is None else None, scheduler)
    return res


def run_points(camp: Campaign, sink: Callable[[list[dict]], object], *, workers: int = 1,
               scheduler: str | None = None, oracles: bool = False, done=None, n_done: int = 0,
               in_process: bool = False,
               progress: Callable[[int, int], None] | None = None) -> int:
    """The campaign engine: every point of ``camp`` not in ``done`` (:func:`done_keys`) run,
    chunk by chunk, each finished chunk's rows passed to ``sink(rows)`` (in completion order);
    ``progress(points done, points)`` after each. On a Dask cluster (:func:`_client`), or
    with ``in_process`` in this process (the same chunks, designs and :func:`run_chunk`).
    Returns the points done."""
    import numpy as np

    done = np.zeros(0, dtype=np.uint64) if done is None else done
    total = camp.n_points
    if progress is not None:
        progress(n_done, total)
    if n_done >= total:
        return n_done
    if in_process:
        return _stream_here(camp, sink, done, oracles, n_done, total, progress)
    with _client(workers, scheduler) as client:
        return _stream(client, camp, sink, done, oracles, n_done, total, progress)


def _design_options(camp: Campaign) -> dict:
    """:func:`design_for`'s options for this campaign's points: its design phase also makes the
    tracker designs and ceilings its runs derive."""
    from swerve.experiments.points import scenario_tables

    plant = camp.plant or scenario_tables(camp.scenario)[2]
    return {"plant": plant, "controller": camp.controller,
            "keep_min_period": camp.keep_min_period}


def _stream_here(camp: Campaign, sink, done, oracles, n_done: int, total: int,
                 progress) -> int:
    """:func:`run_points` in this process: one design at a time."""
    key = design = None
    for k, pts in _todo_chunks(camp, done):
        if k != key:
            key, design = k, design_for(*k, **_design_options(camp))
        rows = run_chunk(k[0], pts, design, camp.plant, oracles, camp.planner_impl,
                         keep_min_period=camp.keep_min_period, controller=camp.controller,
                         freeze=False)
        sink(rows)
        n_done += len(rows)
        if progress is not None:
            progress(n_done, total)
    return n_done


def _stream(client, camp: Campaign, sink, done, oracles, n_done: int, total: int,
            progress) -> int:
    """Keep a bounded queue of chunks on the cluster, passing each finished chunk's rows to
    ``sink``; a design is submitted with its first chunk and released after its last. Returns
    the points done."""
    from dask.distributed import as_completed

    def slots() -> int:  # re-read: a cluster's workers may join (or leave) as it runs
        return IN_FLIGHT_PER_WORKER * max(1, len(client.scheduler_info().get("workers", {})))

    chunks = _todo_chunks(camp, done)
    designs: dict[tuple, list] = {}  # key -> [design future, chunks outstanding]
    of_chunk: dict[str, tuple] = {}  # chunk future key -> design key
    queue = as_completed()
    current = [None]  # the design key whose chunks are being submitted

    def submit() -> bool:
        nxt = next(chunks, None)
        if nxt is None:
            current[0] = None
            _release_idle(designs, current[0])
            return False
        key, pts = nxt
        if key != current[0]:
            current[0] = key
            _release_idle(designs, key)
        if key not in designs:
            designs[key] = [client.submit(design_for, *key, **_design_options(camp),
                                          pure=True), 0]
        designs[key][1] += 1
        fut = client.submit(run_chunk, key[0], pts, designs[key][0], camp.plant,
                            oracles, camp.planner_impl, keep_min_period=camp.keep_min_period,
                            controller=camp.controller, pure=False)
        of_chunk[fut.key] = key
        queue.add(fut)
        return True

    for _ in range(slots()):
        if not submit():
            break
    for fut in queue:
        rows = fut.result()
        sink(rows)
        n_done += len(rows)
        if progress is not None:
            progress(n_done, total)
        designs[of_chunk.pop(fut.key)][1] -= 1
        fut.release()
        while queue.count() < slots() and submit():
            pass
        _release_idle(designs, current[0])
    return n_done


def _release_idle(designs: dict, current) -> None:
    """Drop the designs no queued chunk needs and no later chunk will (all but ``current``)."""
    for k in [k for k, (_, n) in designs.items() if n == 0 and k != current]:
        designs.pop(k)[0].release()


def campaign_stats(out: Path, camp: Campaign, setup: str | None = None):
    """The :class:`~swerve.report.campaign_stats.CampaignStats` of the rows in ``out`` that
    are this campaign's points (every axis value one of its axis's, and with ``setup`` of that
    :func:`setup_key`; a folder may hold rows of an earlier, other campaign: counted in its
    ``other_rows``), read batch by batch, only the summary's columns: memory is bounded by the
    batch and the axes, not by the grid."""
    import pyarrow.parquet as pq

    from swerve.report.campaign_stats import CampaignStats

    stats = CampaignStats(camp.axes, _scenario(camp.scenario).planner.safety_margin_m)
    if not (out / "rows").is_dir():
        return stats
    # one part file at a time, closed after (a dataset object keeps every file's metadata:
    # memory that grows with the number of chunks)
    for f in sorted((out / "rows").glob("*.parquet")):
        with pq.ParquetFile(f) as pf:
            have = set(pf.schema_arrow.names)
            if setup is not None and "setup_key" not in have:  # written before setup keys
                stats.other_rows += pf.metadata.num_rows
                continue
            keys = SUMMARY_COLUMNS + list(camp.axes) + ([] if setup is None else ["setup_key"])
            cols = [c for c in dict.fromkeys(keys) if c in have]
            allowed = {k: set(v) for k, v in camp.axes.items() if k in have}
            if setup is not None:
                allowed["setup_key"] = {setup}
            for batch in pf.iter_batches(batch_size=STATS_BATCH, columns=cols,
                                         use_threads=False):
                rows = batch.to_pylist()
                mine = [r for r in rows if all(r[k] in vals for k, vals in allowed.items())]
                stats.other_rows += len(rows) - len(mine)
                stats.add(mine)
    return stats


STATS_BATCH = 4096
"""Rows the summary reads at a time."""


def _write_summary(camp: Campaign, out: Path, res: dict, stats, workers, scheduler):
    from swerve import __version__
    from swerve.report.campaign_plots import (
        plot_boundary,
        plot_distributions,
        plot_outcome_map,
        write_campaign_html,
    )

    info = {**res, "scenario": camp.scenario, "plant": camp.plant, "name": camp.name,
            "planner_impl": camp.planner_impl, "controller": camp.controller,
            "keep_min_period": camp.keep_min_period,
            "guarantees": stats.guarantees(),
            "axes": {k: list(v) for k, v in camp.axes.items()}, "chunk_size": camp.chunk_size,
            "workers": workers, "scheduler": scheduler, "swerve_version": __version__,
            "campaign_file": camp.text}
    (out / "campaign.json").write_text(json.dumps(info, indent=2), encoding="utf-8")
    figs = (plot_outcome_map(stats, camp, out) + plot_boundary(stats, camp, out)
            + plot_distributions(stats, camp, out))
    write_campaign_html(info, figs, out / "campaign.html")


__all__ = ["AXES", "Campaign", "append_rows", "design_groups", "done_keys", "is_done",
           "load_campaign", "point_key", "read_rows", "run_campaign", "run_chunk", "run_point",
           "run_points", "setup_key"]
