"""The planner (paper section III, Algorithm 1) as dependency-free C99, and its Python driver.

``swerve_planner.h`` / ``swerve_planner.c`` are static sources shipped with the package
(``swerve/export/csrc``): a function-for-function translation of the numba kernels
``swerve.planning.kernels.plan_kernel`` and ``steer_point_kernel``, the same operations in the
same order (less what need not be computed again, and a few tests decided by bounds that clear
them with room to spare: the file comment of ``swerve_planner.c``), so that a plan agrees with
the Python one to rounding (bit for bit on the tests' 10 000 plans,
``tests/export/test_c_planner.py``). The C takes the same packed rows
(``EgoState._row``, ``RoadLimits._row``, ``PlannerConfig._row``: friction, T_min, T_r, the car's
size and the limits are its run-time configuration) and writes the same output vector; its
buffers are sized at compile time (``SWERVE_MAX_OBSTACLES``, ``SWERVE_MAX_PREFIX``) and more
obstacles, or a longer prefix, return a negative code instead of a plan.

:func:`write_planner` copies the sources to a folder (``swerve export c`` does);
:func:`layout_mismatches` checks the header's output-vector layout (``HEAD``, ``OBS_OUT``,
``H_*``, ``O_*``, ``A_*``, the codes, the row columns, the constants) against the Python kernels'
so that the two cannot drift; :class:`CPlanner` compiles and drives the C through ``ctypes``;
:func:`plan_c` is :func:`swerve.planning.planner.plan_from` on the C, returning the verdict
objects its ``decode`` builds (with the last point to steer from the C too).
"""

from __future__ import annotations

import ast
import ctypes
import hashlib
import math
import operator
import os
import re
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from swerve.errors import PlanningError, SwerveError
from swerve.export.c_build import compile_source

CSRC = Path(__file__).with_name("csrc")
"""Where the planner's C sources live in the package."""
PLANNER_HEADER = "swerve_planner.h"
PLANNER_SOURCE = "swerve_planner.c"
PLANNER_FILES = (PLANNER_HEADER, PLANNER_SOURCE)
"""The planner's files ``swerve export c`` writes, in the order :func:`write_planner` returns."""
BENCH_SOURCE = "swerve_planner_bench.c"
"""The benchmark harness (``clock_gettime`` around each plan): compiled only to benchmark,
never part of the exported planner."""

OK = 0
COUNTS = ("solves", "polygons", "clears", "intervals")
"""The operation counts of a plan (``swerve_planner_counts``, the work block's first member):
closed-form solves (eq. 15-16), collision polygons built (eq. 12-14), footprint tests of a
whole path, station intervals tested against one polygon."""
ERRORS = {
    -1: "more obstacles than SWERVE_MAX_OBSTACLES",
    -2: "a reference prefix longer than SWERVE_MAX_PREFIX rows",
    -3: "a bad argument (NULL, a negative count, prefer_side > 1, no critical obstacle)",
}
"""The C's negative return codes (``SWERVE_E_*``) and what they mean."""


def write_planner(out_dir) -> list[Path]:
    """Copy ``swerve_planner.h`` and ``swerve_planner.c`` into ``out_dir`` (created)."""
    from swerve.export.c_controller import write_files

    return write_files(out_dir, {name: (CSRC / name).read_text() for name in PLANNER_FILES})


# ----------------------------------------------------------------------------- the layout
def expected_defines() -> dict[str, float]:
    """Every ``SWERVE_*`` constant of the header and the value the Python side gives it."""
    from swerve.planning import kernels as kn
    from swerve.planning.kernels import algorithm, clearance, layout, plan
    from swerve.planning.obstacles import Obstacle
    from swerve.planning.planner import obstacle_rows
    from swerve.planning.types import EgoState, PlannerConfig, RoadLimits

    d: dict[str, float] = {}
    for mod, prefixes in ((layout, ("C_",)), (plan, ("H_", "A_", "CODE_")),
                          (algorithm, ("O_",))):
        for name, value in vars(mod).items():
            if name.startswith(prefixes) and isinstance(value, int):
                d[f"SWERVE_{name}"] = value
    for name in ("NCOL", "MAXV", "PMETA", "HEAD", "SIDE_OUT", "OBS_OUT"):
        d[f"SWERVE_{name}"] = getattr(kn, name)
    d["SWERVE_OBS0"] = plan.OBS0
    d["SWERVE_STACK"] = clearance.STACK
    d["SWERVE_SIDE_N"] = algorithm.SIDE_N
    d["SWERVE_EGO_N"] = EgoState(v=10.0)._row.shape[0]
    d["SWERVE_ROAD_N"] = RoadLimits(left=2.0, right=-2.0)._row.shape[0]
    d["SWERVE_CFG_N"] = PlannerConfig(mu=1.0, T_min=1.0, T_r=0.2)._row.shape[0]
    d["SWERVE_OBS_N"] = obstacle_rows([Obstacle(10.0, 0.0, 4.0, 2.0)]).shape[1]
    d["SWERVE_G"] = kn.G
    d["SWERVE_V_STEER_MIN"] = kn.V_STEER_MIN
    d["SWERVE_T_CAP"] = kn.T_CAP
    d["SWERVE_PIECE_S"] = kn.PIECE_S
    d["SWERVE_T_RATE_CAP"] = kn.T_RATE_CAP
    return d


_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
        ast.Div: operator.truediv}


def _value(node, known: dict[str, float]) -> float:
    """An arithmetic expression of numbers and known names (a ``#define``'s value)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
        return node.value
    if isinstance(node, ast.Name) and node.id in known:
        return known[node.id]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        return -_value(node.operand, known)
    if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
        return _OPS[type(node.op)](_value(node.left, known), _value(node.right, known))
    raise ValueError(ast.dump(node))


def header_defines(text: str, prefix: str = "SWERVE_") -> dict[str, float]:
    """The object-like ``#define`` of C source whose names start with ``prefix``: numbers, and
    arithmetic of earlier ones (``(SWERVE_HEAD + 2 * SWERVE_SIDE_OUT)``) evaluated."""
    out: dict[str, float] = {}
    pattern = rf"^#define ({re.escape(prefix)}\w+)[ \t]+([^/\n]+?)[ \t]*(?:/\*.*)?$"
    for m in re.finditer(pattern, text, re.MULTILINE):
        try:
            out[m.group(1)] = _value(ast.parse(m.group(2), mode="eval").body, out)
        except (SyntaxError, ValueError, ZeroDivisionError):
            continue
    return out


def source_side_scalars(text: str) -> list[str]:
    """The names of the C's ``enum { S_T0, ... }`` in order (the ``S_*`` of one side)."""
    m = re.search(r"enum \{([^}]*)\}", text)
    return [] if m is None else [s.strip() for s in m.group(1).split(",") if s.strip()]


def layout_mismatches(src_dir=CSRC) -> list[str]:
    """Where the C's layout constants differ from the Python kernels' (empty: none): the
    header's ``SWERVE_*``, the source's literals (pi, sqrt 2, ...) and its ``S_*`` order."""
    from swerve.planning import kernels as kn
    from swerve.planning.kernels import algorithm

    src_dir = Path(src_dir)
    have = header_defines((src_dir / PLANNER_HEADER).read_text())
    bad = []
    for name, value in expected_defines().items():
        if name not in have:
            bad.append(f"{PLANNER_HEADER} defines no {name} (Python: {value!r})")
        elif have[name] != value:
            bad.append(f"{name} is {have[name]!r} in {PLANNER_HEADER}, {value!r} in Python")
    source = (src_dir / PLANNER_SOURCE).read_text()
    literals = header_defines(source, "SW_")
    for name, value in (("SW_PI", math.pi), ("SW_2PI", 2.0 * math.pi),
                        ("SW_SQRT2", math.sqrt(2.0)), ("SW_SQRT_HALF", math.sqrt(0.5)),
                        ("SW_SQ2M1", kn.SQ2M1)):
        if literals.get(name) != value:
            bad.append(f"{PLANNER_SOURCE}'s {name} is {literals.get(name)!r}, not {value!r}")
    names = source_side_scalars(source)
    py = sorted((v, n) for n, v in vars(algorithm).items()
                if n.startswith("S_") and isinstance(v, int))
    if names != [n for _, n in py]:
        bad.append(f"{PLANNER_SOURCE}'s S_* enum {names} is not Python's {[n for _, n in py]}")
    return bad


def op_bounds(cfg, n_obs: int) -> dict[str, int]:
    """The worst-case operation count of one plan (``swerve_plan``) under configuration row
    ``cfg`` with ``n_obs`` obstacles: solves, polygons and clears at most (the C counts them,
    :data:`COUNTS`; the station intervals have no bound short of the 1 us halving floor).

    Per side (two): the steering-rate search of c_0 when ``rho_rate_max`` is finite (one
    solve, at most ceil(ln(T_RATE_CAP / T_min) / ln 1.25) + 1 growth steps and 13 halvings of
    at most 6 s to 1 ms), c_0 itself (a solve, K polygons, a clear), the search of Algorithm 1 (S
    candidates: n_max - 1 linear, 1 + ceil(log2(n_max - 1)) bisecting; each a solve, at most K
    polygons and a clear) and the answer's solve."""
    from swerve.planning.kernels import T_RATE_CAP

    n_max, search, rate, T_min = int(cfg[5]), int(cfg[11]), float(cfg[14]), float(cfg[1])
    S = n_max - 1 if search == 0 else 1 + math.ceil(math.log2(max(n_max - 1, 1)))
    quick = 0
    if rate < math.inf:
        # one growth step more than the exact count: a product rounded just below the cap
        grow = max(0, math.ceil(math.log(T_RATE_CAP / T_min) / math.log(1.25))) + 1
        quick = 1 + grow + 13
    side = {"solves": quick + 1 + S + 1, "polygons": n_obs * (1 + S), "clears": 1 + S}
    return {k: 2 * v for k, v in side.items()}


# ----------------------------------------------------------------------------- the driver
def _f64(a, name: str, ndim: int) -> np.ndarray:
    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.ndim != ndim:
        raise SwerveError(f"{name} must be {ndim}-D, got shape {arr.shape}")
    return arr


class CPlanner:
    """The compiled planner through ctypes: ``swerve_plan`` and ``swerve_steer_point`` on
    numpy arrays, with the numba kernels' signatures (:meth:`plan_kernel`,
    :meth:`steer_point_kernel`). One work block (``swerve_planner_work``) per instance: not
    for concurrent use from several threads."""

    def __init__(self, lib_path, src_dir=CSRC) -> None:
        bad = layout_mismatches(src_dir)
        if bad:
            raise SwerveError("the C planner's layout differs from Python's: " + "; ".join(bad))
        defines = header_defines((Path(src_dir) / PLANNER_HEADER).read_text())
        self.max_obstacles = int(defines["SWERVE_MAX_OBSTACLES"])
        self.max_prefix = int(defines["SWERVE_MAX_PREFIX"])
        self.lib_path = Path(lib_path)
        self.lib = lib = ctypes.CDLL(str(lib_path))
        vp, i32, d = ctypes.c_void_p, ctypes.c_int32, ctypes.c_double
        lib.swerve_plan.restype = ctypes.c_int
        lib.swerve_plan.argtypes = [vp, vp, vp, vp, vp, i32, vp, i32, d, i32, i32, vp, vp]
        lib.swerve_steer_point.restype = ctypes.c_int
        lib.swerve_steer_point.argtypes = [vp, vp, vp, vp, vp, i32, vp, i32, d, vp, vp]
        lib.swerve_planner_work_size.restype = ctypes.c_size_t
        lib.swerve_planner_work_size.argtypes = []
        self.work_size = int(lib.swerve_planner_work_size())
        self._work = np.zeros(self.work_size // 8 + 1)
        self._result = np.zeros(1)

    @classmethod
    def build(cls, directory=None, cc: str | None = None, extra: tuple[str, ...] = (),
              bench: bool = False) -> CPlanner:
        """Write the sources to ``directory``, compile them with the strict flags into
        ``libswerve_planner.so`` and load it; the compiler's messages in ``.messages``.
        ``directory`` None: a temporary folder, removed once the library is loaded.
        ``bench``: with the timing harness (``BENCH_SOURCE``, for :meth:`time_plans`) in
        ``libswerve_planner_bench.so``."""
        if directory is None:
            with tempfile.TemporaryDirectory(prefix="swerve_planner_") as tmp:
                return cls.build(tmp, cc=cc, extra=extra, bench=bench)
        d = Path(directory)
        write_planner(d)
        sources: tuple[str, ...] = (PLANNER_SOURCE,)
        name = "libswerve_planner.so"
        if bench:
            shutil.copyfile(CSRC / BENCH_SOURCE, d / BENCH_SOURCE)
            sources, name = (PLANNER_SOURCE, BENCH_SOURCE), "libswerve_planner_bench.so"
        lib, messages = compile_source(d, sources, d / name, cc=cc, extra=extra)
        planner = cls(lib, d)
        planner.messages = messages
        return planner

    def time_plans(self, ego: np.ndarray, road: np.ndarray, cfg: np.ndarray,
                   obs: Sequence[np.ndarray], pre: Sequence[np.ndarray],
                   t0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Plan scenario i = (ego[i], road[i], cfg[i], obs[i], pre[i], t0[i]) for every i back
        to back in C, each call timed there (``clock_gettime``; a library built with
        ``bench=True``): (wall time [ns], verdict code, operation counts: solves, polygons,
        clears, intervals) per plan."""
        f = getattr(self.lib, "swerve_bench_plans", None)
        if f is None:
            raise SwerveError("this library has no timing harness: build it with bench=True")
        vp = ctypes.c_void_p
        f.restype, f.argtypes = ctypes.c_int, [vp, ctypes.c_int32, *[vp] * 11]
        n = len(obs)
        ego, road, cfg = (_f64(a, name, 2) for a, name in ((ego, "ego"), (road, "road"),
                                                           (cfg, "cfg")))
        if not (ego.shape == (n, 7) and road.shape == (n, 5) and cfg.shape == (n, 17)
                and len(pre) == n and len(t0) == n):
            raise SwerveError("time_plans: one row of ego, road, cfg, obs, pre, t0 per plan")
        obs_off = np.concatenate([[0], np.cumsum([o.shape[0] for o in obs])]).astype(np.int32)
        pre_off = np.concatenate([[0], np.cumsum([p.shape[0] for p in pre])]).astype(np.int32)
        obs_all = np.ascontiguousarray(np.concatenate([np.reshape(o, (-1, 6)) for o in obs]))
        pre_all = np.ascontiguousarray(np.concatenate([np.reshape(p, (-1, 8)) for p in pre]))
        t0 = _f64(t0, "t0", 1)
        ns, code = np.empty(n), np.empty(n)
        counts = np.zeros((n, 4), dtype=np.uint32)
        rc = f(self._work.ctypes.data, n, ego.ctypes.data, road.ctypes.data, cfg.ctypes.data,
               obs_all.ctypes.data, obs_off.ctypes.data, pre_all.ctypes.data,
               pre_off.ctypes.data, t0.ctypes.data, ns.ctypes.data, code.ctypes.data,
               counts.ctypes.data)
        if rc != OK:
            raise PlanningError(f"swerve_plan returned {rc}: {ERRORS.get(rc, 'unknown')}")
        return ns, code, counts

    def counts(self) -> dict[str, int]:
        """The operation count of the last call (``swerve_planner_work.counts``)."""
        c = self._work[:2].view(np.uint32)
        return dict(zip(COUNTS, (int(x) for x in c[:4]), strict=True))

    def _rows(self, ego, road, cfg, obs, pre, n_pre):
        ego, road, cfg = _f64(ego, "ego", 1), _f64(road, "road", 1), _f64(cfg, "cfg", 1)
        obs, pre = _f64(obs, "obs", 2), _f64(pre, "pre", 2)
        if ego.shape[0] < 7 or road.shape[0] < 5 or cfg.shape[0] < 17:
            raise SwerveError(f"ego, road, cfg rows too short: {ego.shape}, {road.shape}, "
                              f"{cfg.shape}")
        if obs.shape[0] and obs.shape[1] != 6:
            raise SwerveError(f"obs rows must have 6 columns, got shape {obs.shape}")
        if n_pre > pre.shape[0] or (n_pre and pre.shape[1] != 8):
            raise SwerveError(f"pre must hold n_pre = {n_pre} rows of 8, got {pre.shape}")
        return ego, road, cfg, obs, pre

    def plan_into(self, ego, road, cfg, obs, pre, n_pre, t0, force_threat, prefer_side,
                  out: np.ndarray, segs: np.ndarray) -> int:
        """``swerve_plan`` into ``out`` and ``segs`` (float64, C-contiguous, in place): its
        return code (0, or one of :data:`ERRORS`)."""
        ego, road, cfg, obs, pre = self._rows(ego, road, cfg, obs, pre, n_pre)
        from swerve.planning.kernels import out_size

        K = obs.shape[0]
        for a, name in ((out, "out"), (segs, "segs")):
            if a.dtype != np.float64 or not a.flags.c_contiguous or not a.flags.writeable:
                raise SwerveError(f"{name} must be a writeable C-contiguous float64 array")
        if out.size < out_size(K) or segs.size < 8 * (n_pre + 7):
            raise SwerveError(f"out must hold {out_size(K)} entries and segs {n_pre + 7} rows "
                              f"of 8, got {out.size} and {segs.size}")
        return self.lib.swerve_plan(
            self._work.ctypes.data, ego.ctypes.data, road.ctypes.data, cfg.ctypes.data,
            obs.ctypes.data, K, pre.ctypes.data, int(n_pre), float(t0), int(force_threat),
            int(prefer_side), out.ctypes.data, segs.ctypes.data)

    def plan_kernel(self, ego, road, cfg, obs, pre, n_pre, t0, force_threat, prefer_side,
                    out: np.ndarray, segs: np.ndarray) -> None:
        """:func:`swerve.planning.kernels.plan_kernel` in C: fills ``out`` and ``segs``; a
        negative return code raises :class:`PlanningError` naming it."""
        rc = self.plan_into(ego, road, cfg, obs, pre, n_pre, t0, force_threat, prefer_side,
                            out, segs)
        if rc != OK:
            raise PlanningError(f"swerve_plan returned {rc}: {ERRORS.get(rc, 'unknown')}")

    def plan(self, ego, road, cfg, obs, pre, t0, force_threat: int = 0,
             prefer_side: int = -1) -> tuple[np.ndarray, np.ndarray]:
        """(out, segs) of ``swerve_plan`` on fresh arrays (segs NaN unless a side is chosen)."""
        from swerve.planning.kernels import out_size

        obs = _f64(obs, "obs", 2)
        pre = _f64(pre, "pre", 2)
        out = np.empty(out_size(obs.shape[0]))
        segs = np.full((pre.shape[0] + 7, 8), np.nan)
        self.plan_kernel(ego, road, cfg, obs, pre, pre.shape[0], t0, force_threat, prefer_side,
                         out, segs)
        return out, segs

    def steer_point_kernel(self, ego, road, cfg, obs, pre, n_pre, t0, out) -> float:
        """:func:`swerve.planning.kernels.steer_point_kernel` in C (NaN: no swerve clears);
        a negative return code raises :class:`PlanningError`."""
        ego, road, cfg, obs, pre = self._rows(ego, road, cfg, obs, pre, n_pre)
        from swerve.planning.kernels import out_size

        out = _f64(out, "out", 1)
        if out.size < out_size(obs.shape[0]):
            raise SwerveError(f"out must hold {out_size(obs.shape[0])} entries")
        rc = self.lib.swerve_steer_point(
            self._work.ctypes.data, ego.ctypes.data, road.ctypes.data, cfg.ctypes.data,
            obs.ctypes.data, obs.shape[0], pre.ctypes.data, int(n_pre), float(t0),
            out.ctypes.data, self._result.ctypes.data)
        if rc != OK:
            raise PlanningError(f"swerve_steer_point returned {rc}: "
                                f"{ERRORS.get(rc, 'unknown')}")
        return float(self._result[0])


_DEFAULT: list[CPlanner] = []
CACHE_ENV = "SWERVE_CACHE_DIR"
"""Environment variable naming the cache folder of compiled code (default: ``$XDG_CACHE_HOME``
or ``~/.cache``, then ``swerve``)."""


def cache_dir() -> Path:
    """Where compiled planners are kept: ``$SWERVE_CACHE_DIR``, else ``$XDG_CACHE_HOME/swerve``,
    else ``~/.cache/swerve``."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "swerve"


def _build_key(cc: str) -> str:
    """A digest of what the library depends on: the sources, the compiler, the flags."""
    from swerve.export.c_build import CFLAGS, LIBS, SHARED

    h = hashlib.sha256()
    for name in PLANNER_FILES:
        h.update((CSRC / name).read_bytes())
    h.update(" ".join((cc, *CFLAGS, *SHARED, *LIBS)).encode())
    return h.hexdigest()[:16]


def cached_planner(cc: str | None = None, directory=None) -> CPlanner:
    """The compiled planner, built on first use into the cache (:func:`cache_dir`, or
    ``directory``) under a digest of its sources, compiler and flags, and loaded from there
    afterwards (a changed source or compiler builds anew)."""
    from swerve.export.c_build import find_cc

    cc = cc or find_cc()
    if cc is None:
        raise SwerveError("no C compiler found (set CC or install cc) for the C planner")
    root = Path(directory) if directory is not None else cache_dir()
    d = root / f"planner-{_build_key(cc)}"
    lib = d / "libswerve_planner.so"
    if lib.exists():
        return CPlanner(lib, d)
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".planner-", dir=root))  # then renamed: atomic
    try:
        CPlanner.build(tmp, cc=cc)
        try:
            tmp.rename(d)
        except OSError:  # another process got there first: use its library
            shutil.rmtree(tmp, ignore_errors=True)
        return CPlanner(lib, d)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def default_planner() -> CPlanner:
    """One planner per process: :func:`cached_planner` on first use."""
    if not _DEFAULT:
        _DEFAULT.append(cached_planner())
    return _DEFAULT[0]


def plan_c(ego, road, obstacles: Sequence, config, *, prefix: np.ndarray | None = None,
           force_threat: bool = False, prefer_side: str | None = None, validate: bool = True,
           planner: CPlanner | None = None):
    """:func:`swerve.planning.planner.plan_from` on the C planner (``config.kernels`` set to
    it): the same ``Avoid`` / ``Brake`` / ``NoThreat``, the last point to steer from the C too."""
    import dataclasses

    from swerve.planning.planner import plan_from

    planner = default_planner() if planner is None else planner
    return plan_from(ego, road, obstacles, dataclasses.replace(config, kernels=planner),
                     prefix=prefix, force_threat=force_threat, prefer_side=prefer_side,
                     validate=validate)


__all__ = ["BENCH_SOURCE", "CACHE_ENV", "COUNTS", "CSRC", "CPlanner", "ERRORS",
           "PLANNER_FILES", "PLANNER_HEADER", "PLANNER_SOURCE", "cache_dir", "cached_planner",
           "default_planner", "expected_defines", "header_defines", "layout_mismatches",
           "op_bounds", "plan_c", "write_planner"]
