"""The planner in C (``swerve_planner.c``): it compiles without one warning, needs nothing
beyond libm, holds the Python kernels' layout, and plans as :func:`plan_kernel` does.

Equality is |c - py| <= RTOL max(|c|, |py|) + ATOL entry by entry over the whole output vector
and the chosen path's rows, NaN exactly where Python has NaN, inf where it has inf. RTOL = 1e-9
is the claim; ATOL = 1e-15 only keeps a rounding residue at zero from asking relative precision
(the translation keeps numba's operations in their order, and on this machine the two agree
bit for bit: the test counts the entries that differ at all).
"""

from __future__ import annotations

import dataclasses
import json
import re
import shutil
import subprocess

import numpy as np
import pytest

from swerve.bench.plan import bench_plan, bench_plan_c, random_scenario, threat_scenarios
from swerve.errors import PlanningError, SwerveError
from swerve.export.c_build import compile_source, find_cc
from swerve.export.c_planner import (
    COUNTS,
    CSRC,
    PLANNER_FILES,
    PLANNER_HEADER,
    PLANNER_SOURCE,
    CPlanner,
    expected_defines,
    header_defines,
    layout_mismatches,
    op_bounds,
    plan_c,
    write_planner,
)
from swerve.planning import kernels as kn
from swerve.planning.planner import obstacle_rows, plan_from, straight_prefix
from swerve.planning.replan import clip_rows
from swerve.planning.types import EgoState, Obstacle
from swerve.planning.verdict import SIDES, Avoid

CC = find_cc()
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler (cc, gcc, clang or $CC) here: "
                                "the C planner cannot be built")

RTOL = 1e-9
ATOL = 1e-15
STRICT = ("-Wconversion", "-Wshadow", "-Wstrict-prototypes", "-Wmissing-prototypes",
          "-Wdouble-promotion", "-Wcast-qual", "-Wundef", "-Wvla")
"""Warnings beyond the contract's, kept clean too (not -Wfloat-equal: the kernels compare
floats exactly on purpose, x == x for NaN, w == 0 for a constant row)."""
LIBM = {"floor", "ceil", "fabs", "sqrt", "sin", "cos", "sincos", "asin", "acos", "atan2", "hypot"}
MEM = {"memcpy", "memset"}
N_PLANS = 10_000
UNSET = -7.25e77
"""What ``out`` holds before a plan: every entry is written (NaN first), so none stays."""


@pytest.fixture(scope="module")
def cdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("swerve_planner_c")
    write_planner(d)
    return d


@pytest.fixture(scope="module")
def planner(cdir):
    return CPlanner.build(cdir, cc=CC)


# ------------------------------------------------------------------------- the build
def test_compiles_with_the_contract_flags_and_no_message(planner):
    assert planner.lib_path.exists()
    assert planner.messages == "", f"the compiler said something:\n{planner.messages}"


@pytest.fixture(scope="module")
def strict_obj(cdir):
    """The object file under the stricter warnings, and the compiler's messages."""
    return compile_source(cdir, PLANNER_SOURCE, cdir / "strict.o", cc=CC, extra=STRICT,
                          shared=False)


def test_compiles_clean_under_stricter_warnings(strict_obj):
    assert strict_obj[1] == ""


@pytest.mark.skipif(shutil.which("clang") is None, reason="clang is not installed")
def test_compiles_clean_with_clang(cdir, tmp_path):
    _, messages = compile_source(cdir, PLANNER_SOURCE, tmp_path / "clang.o", cc="clang",
                                 extra=STRICT, shared=False)
    assert messages == ""


def test_the_sizes_are_compile_time_and_bounded(cdir, tmp_path):
    _, messages = compile_source(cdir, PLANNER_SOURCE, tmp_path / "small.o", cc=CC, extra=(
        "-DSWERVE_MAX_OBSTACLES=8", "-DSWERVE_MAX_PREFIX=57"), shared=False)
    assert messages == ""
    with pytest.raises(SwerveError):  # a path of 65 rows would overrun the station stack
        compile_source(cdir, PLANNER_SOURCE, tmp_path / "big.o", cc=CC,
                       extra=("-DSWERVE_MAX_PREFIX=58",), shared=False)


def test_the_header_serves_c_and_cpp(cdir, tmp_path, compile_header_use):
    tu = tmp_path / "use.c"
    tu.write_text(f'#include "{PLANNER_HEADER}"\nstatic swerve_planner_work wk;\n'
                  "int main(void)\n{\n    double out[SWERVE_OUT_SIZE(1)];\n"
                  "    out[SWERVE_H_CODE] = 0.0;\n"
                  "    return (int)(swerve_planner_work_size() + sizeof wk.P) + (int)out[0];\n"
                  "}\n")
    for _, res in compile_header_use(CC, cdir, tu):
        assert res.returncode == 0 and not res.stderr, res.stderr


@pytest.mark.skipif(shutil.which("nm") is None, reason="no nm to list the object's symbols")
def test_references_no_symbol_beyond_libm(strict_obj, planner, undefined_symbols):
    obj = strict_obj[0]
    names, strong = undefined_symbols(obj, planner.lib_path)
    assert names <= LIBM | MEM, f"undefined beyond libm: {sorted(names - LIBM - MEM)}"
    assert strong <= LIBM | MEM, f"the library needs {sorted(strong - LIBM - MEM)}"
    defined = subprocess.run(["nm", "-g", "--defined-only", str(obj)], capture_output=True,
                             text=True, check=True).stdout.split()
    assert {d for d in defined if d.startswith("swerve_")} == {
        "swerve_plan", "swerve_steer_point", "swerve_planner_work_size"}


def _functions(code: str) -> dict[str, str]:
    """name -> body of every function defined in C source (comments removed)."""
    heads = list(re.finditer(r"^(?:static )?(?:void|double|bool|int|size_t) (\w+)\(", code,
                             re.M))
    return {m.group(1): code[m.end():].split("\n}\n")[0] for m in heads}


def test_the_sources_include_allocate_print_and_recurse_nothing():
    texts = {name: (CSRC / name).read_text() for name in PLANNER_FILES}
    includes = {m for t in texts.values() for m in re.findall(r"#include\s*<([^>]+)>", t)}
    assert includes <= {"math.h", "stdint.h", "stdbool.h", "stddef.h"}
    local = {m for t in texts.values() for m in re.findall(r'#include\s*"([^"]+)"', t)}
    assert local <= {PLANNER_HEADER}
    src = texts[PLANNER_SOURCE]
    code = re.sub(r"/\*.*?\*/", "", src, flags=re.S)
    for word in ("malloc", "calloc", "realloc", "free", "alloca", "printf", "fprintf", "puts",
                 "fopen", "exit", "abort", "goto", "float", "clock_gettime", "time"):
        assert not re.search(rf"\b{word}\b", code), word
    assert not re.search(r"^static (?!const )[^(]*[;=\[]", code, re.M)  # no file-scope state
    # every function documented in the comment just above it, citing the paper or the kernel
    heads = list(re.finditer(r"^(?:static )?(?:void|double|bool|int|size_t) (\w+)\(", src,
                             re.M))
    assert len(heads) >= 60
    for m in heads:
        above = src[:m.start()].rstrip()
        assert above.endswith("*/"), f"{m.group(1)} has no comment"
    # no recursion: the static call graph has no cycle
    funcs = _functions(code)
    calls = {f: {g for g in funcs if re.search(rf"\b{g}\(", body)} for f, body in funcs.items()}
    state: dict[str, int] = {}

    def visit(f, path):
        assert state.get(f) != 1, f"recursion: {' -> '.join([*path, f])}"
        if state.get(f) == 2:
            return
        state[f] = 1
        for g in calls[f]:
            visit(g, [*path, f])
        state[f] = 2

    for f in funcs:
        visit(f, [])
    for name, t in texts.items():
        assert max(len(ln) for ln in t.splitlines()) <= 100, name


# ------------------------------------------------------------------------- the layout
def test_the_layout_constants_are_the_python_kernels():
    assert layout_mismatches() == []
    have = header_defines((CSRC / PLANNER_HEADER).read_text())
    want = expected_defines()
    assert {k: have[k] for k in want} == want
    assert have["SWERVE_MAX_OBSTACLES"] == 64
    assert have["SWERVE_OBS0"] == kn.HEAD + 2 * kn.SIDE_OUT
    assert kn.out_size(3) == have["SWERVE_OBS0"] + 3 * have["SWERVE_OBS_OUT"]


def test_a_drifted_layout_is_refused(cdir, planner, tmp_path):
    for name in PLANNER_FILES:
        (tmp_path / name).write_text((cdir / name).read_text())
    h = tmp_path / PLANNER_HEADER
    h.write_text(h.read_text().replace("#define SWERVE_H_IMP 6", "#define SWERVE_H_IMP 7"))
    bad = layout_mismatches(tmp_path)
    assert len(bad) == 1 and "SWERVE_H_IMP" in bad[0]
    with pytest.raises(SwerveError, match="SWERVE_H_IMP"):
        CPlanner(planner.lib_path, tmp_path)
    c = tmp_path / PLANNER_SOURCE  # the source's literals and its S_* order are held too
    c.write_text(c.read_text().replace("S_T0, S_Y0,", "S_Y0, S_T0,").replace(
        "#define SW_SQ2M1 0.41421356237309515", "#define SW_SQ2M1 0.4142135623730951"))
    bad = layout_mismatches(tmp_path)
    assert len(bad) == 3 and "SW_SQ2M1" in bad[1] and "S_* enum" in bad[2], bad


# ------------------------------------------------------------------------- the cases
def _rows(ego, road, obstacles, cfg):
    return ego._row, road._row, cfg._row, obstacle_rows(obstacles)


def _variant(rng, ego, road, obstacles, cfg):
    """The scenario with a random few of the settings random_scenario keeps at defaults."""
    kw = {}
    u = rng.random(10)
    if u[0] < 0.3:  # quickest_steerable; the smallest: no period up to 30 s fits
        kw["rho_rate_max"] = float(rng.uniform(0.003, 0.1)) if u[0] < 0.28 else 1e-6
    if u[1] < 0.3:
        kw["search"] = "bisect"
    if u[2] < 0.2:
        kw["policy"] = "brake-first"
    if u[3] < 0.3:
        kw["edge_margin"] = float(rng.uniform(0.0, 0.4))
        kw["latency_s"] = float(rng.uniform(0.0, 0.2))
    if u[4] < 0.2:
        kw["rho_lock"] = float(cfg.rho_max(ego.v) * rng.uniform(0.3, 1.2))
    if u[5] < 0.3:
        kw.update(y_safe=float(rng.uniform(0.0, 1.0)), y_step=float(rng.uniform(0.05, 0.5)),
                  T_step=float(rng.uniform(0.05, 0.5)), n_max=int(rng.integers(1, 80)),
                  side_hysteresis=float(rng.uniform(0.0, 1.0)),
                  lateral_horizon_s=float(rng.uniform(0.5, 8.0)),
                  station_tol=float(rng.uniform(0.002, 0.1)))
    if u[8] < 0.05:  # no safety distance: the octagons' chamfers vanish
        kw["y_safe"] = 0.0
    cfg = dataclasses.replace(cfg, **kw)
    if u[6] < 0.2:  # a cornering-limited brake, or none at all
        ego = dataclasses.replace(ego, a_brake=float(rng.uniform(0.0, 9.0)) if u[6] < 0.18
                                  else 0.0)
    if u[7] < 0.03:  # below walking pace: no swerve
        ego = dataclasses.replace(ego, v=float(rng.uniform(0.5, 1.6)))
    if u[9] < 0.1 and obstacles:  # one obstacle at exactly the ego's speed (dv = 0) ...
        j = int(rng.integers(len(obstacles)))
        gap = -0.5 * obstacles[j].length if u[9] < 0.05 else obstacles[j].s  # ... alongside
        obstacles = [dataclasses.replace(o, v_x=ego.v, s=gap) if i == j else o
                     for i, o in enumerate(obstacles)]
    return ego, road, obstacles, cfg


def _moved(obstacles, v, tau):
    """The obstacles tau later, their gaps from a front bumper that moved v tau."""
    return tuple(Obstacle(o.s + (o.v_x - v) * tau, o.y + o.v_y * tau, o.length, o.width, o.v_x,
                          o.v_y, o.heading, o.id) for o in obstacles)


def _replan(rng, verdict, ego, road, obstacles, cfg):
    """A re-plan tau into an Avoid verdict's path: its prefix, the reference state, the
    obstacles moved; (ego, obstacles, prefix, prefer_side, kernel inputs)."""
    path = verdict.path
    tau = float(rng.uniform(0.0, min(1.5, path.t_finish)))
    prefix = clip_rows(path.rebased(tau), cfg.t_start)
    y, psi, rho = path.state(tau)
    ego_ref = EgoState(v=ego.v, y=y, psi=psi, rho=rho, length=ego.length, width=ego.width)
    moved = _moved(obstacles, ego.v, tau)
    side = SIDES.index(verdict.side)
    force = 1 if rng.random() < 0.8 else 0
    prefer = side if rng.random() < 0.8 else int(rng.integers(-1, 2))
    case = (*_rows(ego_ref, road, moved, cfg), prefix, cfg.t_start, force, prefer)
    return ego_ref, moved, prefix, prefer, force, case


def _cases(n: int, seed: int = 20261224) -> list[tuple]:
    """n kernel input tuples (ego, road, cfg, obs, pre, t0, force_threat, prefer_side): threat
    scenarios, raw random ones (threats or not), settings' variants, more obstacles,
    re-planning chains (prefixes of several rows, forced threats, a preferred side), empty
    prefixes."""
    rng = np.random.default_rng(seed)
    cases = []
    for sc in threat_scenarios(n * 35 // 100, seed=seed % 1000):
        cases.append((*_rows(*sc), straight_prefix(sc[0], sc[1], sc[3].t_start),
                      sc[3].t_start, 0, -1))
    while len(cases) < n * 6 // 10:
        sc = random_scenario(rng, n_obstacles=int(rng.integers(0, 9)) if rng.random() < 0.3
                             else None)
        ego, road, obstacles, cfg = _variant(rng, *sc)
        force = int(rng.random() < 0.1)
        prefer = int(rng.integers(-1, 2))
        cases.append((*_rows(ego, road, obstacles, cfg), straight_prefix(ego, road, cfg.t_start),
                      cfg.t_start, force, prefer))
        if rng.random() < 0.05:  # no prefix: the ego state itself
            cases.append((*_rows(ego, road, obstacles, cfg), np.zeros((0, 8)), cfg.t_start,
                          force, prefer))
    while len(cases) < n:
        ego, road, obstacles, cfg = _variant(rng, *random_scenario(rng))
        verdict = plan_from(ego, road, obstacles, cfg, validate=False)
        for _ in range(4):  # a chain of re-plans, each from the last one's path
            if not isinstance(verdict, Avoid) or len(cases) >= n:
                break
            try:
                ego, obstacles, prefix, prefer, force, case = _replan(rng, verdict, ego, road,
                                                                      obstacles, cfg)
            except PlanningError:  # walking pace: a reference curvature beyond any EgoState
                break
            cases.append(case)
            verdict = plan_from(ego, road, obstacles, cfg, prefix=prefix,
                                force_threat=bool(force),
                                prefer_side=None if prefer < 0 else SIDES[prefer],
                                validate=False)
    return cases


@pytest.fixture(scope="module")
def cases():
    return _cases(N_PLANS)


def _diff(py: np.ndarray, c: np.ndarray, what: str) -> tuple[float, int]:
    """(largest relative difference, entries not bit-equal); asserts the equality claim."""
    npy, nc = np.isnan(py), np.isnan(c)
    assert (npy == nc).all(), f"{what}: NaN at {np.flatnonzero(npy != nc)}"
    a, b = py[~npy], c[~npy]
    ne = a != b
    if not ne.any():
        return 0.0, 0
    a, b = a[ne], b[ne]
    assert np.isfinite(a).all() and np.isfinite(b).all(), f"{what}: inf differs"
    scale = np.maximum(np.abs(a), np.abs(b))
    assert (np.abs(a - b) <= RTOL * scale + ATOL).all(), f"{what}: {a} != {b}"
    return float(np.max(np.abs(a - b) / scale)), int(ne.sum())


def _run(planner, case):
    """((out, segs) of plan_kernel, (out, segs) of the C, the C's operation count)."""
    ego, road, cfg, obs, pre, t0, force, prefer = case
    outs = []
    for impl in (kn.plan_kernel, planner.plan_kernel):
        out = np.full(kn.out_size(obs.shape[0]), UNSET)
        segs = np.full((pre.shape[0] + 7, kn.NCOL), np.nan)
        impl(ego, road, cfg, obs, pre, pre.shape[0], t0, force, prefer, out, segs)
        outs.append((out, segs))
    return outs[0], outs[1], planner.counts()


# ------------------------------------------------------------------------- equality
def test_ten_thousand_plans_are_the_python_kernels(planner, cases):
    assert len(cases) >= N_PLANS
    worst, n_diff, n_entries = 0.0, 0, 0
    codes, sides, replans, steer = {}, {}, 0, 0
    worst_ops = dict.fromkeys(COUNTS, 0)
    for i, case in enumerate(cases):
        (po, ps), (co, cs), ops = _run(planner, case)
        bound = op_bounds(case[2], case[3].shape[0])
        for name, n in ops.items():  # the stated worst case holds
            assert name not in bound or n <= bound[name], (i, name, n, bound)
            worst_ops[name] = max(worst_ops[name], n)
        assert not (co == UNSET).any(), f"case {i}: an entry left unwritten"
        code = int(po[kn.H_CODE])
        assert int(co[kn.H_CODE]) == code, f"case {i}: verdict code"
        side = po[kn.H_SIDE]
        assert (side != side and co[kn.H_SIDE] != co[kn.H_SIDE]) or co[kn.H_SIDE] == side
        for s in range(2):  # the same case and candidate on both sides
            b = kn.HEAD + kn.SIDE_OUT * s
            for o in (kn.O_FOUND, kn.O_CASE, kn.O_NIT, kn.O_XCASE, kn.O_XCLEAR):
                assert np.array_equal(po[b + o], co[b + o], equal_nan=True), (i, s, o)
        for py, c, what in ((po, co, "out"), (ps, cs, "segs")):
            r, nd = _diff(py, c, f"case {i} {what}")
            worst, n_diff, n_entries = max(worst, r), n_diff + nd, n_entries + py.size
        codes[code] = codes.get(code, 0) + 1
        if side == side and side >= 0:
            sides[int(side)] = sides.get(int(side), 0) + 1
        replans += case[4].shape[0] > 1
        if po[kn.H_CRIT] == po[kn.H_CRIT]:  # the last point to steer
            ego, road, cfg, obs, pre, t0 = case[:6]
            sp = kn.steer_point_kernel(ego, road, cfg, obs, pre, pre.shape[0], t0, po)
            sc = planner.steer_point_kernel(ego, road, cfg, obs, pre, pre.shape[0], t0, co)
            assert (sp != sp and sc != sc) or abs(sp - sc) <= RTOL * abs(sp) + ATOL, (i, sp, sc)
            worst = max(worst, abs(sp - sc) / abs(sp) if sp == sp and sp != sc else 0.0)
            steer += 1
    # every verdict, both sides, prefixes of several rows, walking pace: all were met
    assert set(codes) == {kn.CODE_NO_SLOWER, kn.CODE_NOT_ON_PATH, kn.CODE_AVOID,
                          kn.CODE_BRAKE_NONE, kn.CODE_BRAKE_POLICY}, codes
    assert sides.get(0, 0) > 100 and sides.get(1, 0) > 100, sides
    assert replans > 1000 and steer > 5000
    print(f"\n{len(cases)} plans ({codes}; sides {sides}; {replans} with a re-planning "
          f"prefix; {steer} last points to steer): max relative difference {worst:.3g}, "
          f"{n_diff} of {n_entries} entries not bit-equal; worst operation count {worst_ops}")


def test_plan_c_returns_plan_froms_verdicts(planner):
    rng = np.random.default_rng(7)
    kinds = set()
    for _ in range(300):
        ego, road, obstacles, cfg = random_scenario(rng)
        py = plan_from(ego, road, obstacles, cfg)
        c = plan_c(ego, road, obstacles, cfg, planner=planner)
        assert type(c) is type(py)
        kinds.add(type(c).__name__)
        for f in dataclasses.fields(py):
            if f.name not in ("_ctx", "maneuver", "path"):
                assert getattr(c, f.name) == getattr(py, f.name) or (
                    getattr(py, f.name) != getattr(py, f.name)), f.name
        assert c.last_point_to_steer_m == py.last_point_to_steer_m
        assert c.n_iter == py.n_iter
        if isinstance(py, Avoid):
            mp, mc = py.maneuver.__dict__, c.maneuver.__dict__
            assert {k: v for k, v in mc.items() if k != "path"} == {
                k: v for k, v in mp.items() if k != "path"}
            assert np.array_equal(c.path.segs, py.path.segs)
    assert kinds == {"Avoid", "Brake", "NoThreat"}


def test_plan_c_replans_with_a_prefix_and_a_preferred_side(planner):
    rng = np.random.default_rng(8)
    n = 0
    for ego, road, obstacles, cfg in threat_scenarios(150, seed=8):
        v = plan_from(ego, road, obstacles, cfg)
        if not isinstance(v, Avoid):
            continue
        ego2, moved, prefix, prefer, force, _ = _replan(rng, v, ego, road, obstacles, cfg)
        kw = {"prefix": prefix, "force_threat": True, "prefer_side": v.side, "validate": False}
        py = plan_from(ego2, road, moved, cfg, **kw)
        c = plan_c(ego2, road, moved, cfg, planner=planner, **kw)
        assert type(c) is type(py) and c.last_point_to_steer_m == py.last_point_to_steer_m
        assert getattr(c, "side", None) == getattr(py, "side", None)
        n += 1
    assert n > 50


# ------------------------------------------------------------------------- the limits
def test_more_obstacles_than_the_buffers_hold_is_an_error_code(planner):
    ego, road, obstacles, cfg = threat_scenarios(1, seed=3)[0]
    obs = np.repeat(obstacle_rows(obstacles)[:1], 65, axis=0)
    pre = straight_prefix(ego, road, cfg.t_start)
    out = np.full(kn.out_size(65), 5.0)
    segs = np.full((8, 8), 5.0)
    args = (ego._row, road._row, cfg._row, obs, pre, 1, cfg.t_start, 0, -1, out, segs)
    assert planner.plan_into(*args) == -1
    assert (out == 5.0).all() and (segs == 5.0).all()  # nothing planned, nothing written
    with pytest.raises(PlanningError, match="SWERVE_MAX_OBSTACLES"):
        planner.plan_kernel(*args)
    # 64 obstacles plan, as Python does
    obs64 = obs[:64].copy()
    obs64[:, 0] += np.arange(64) * 3.0
    c_out, c_segs = planner.plan(ego._row, road._row, cfg._row, obs64, pre, cfg.t_start)
    p_out = np.empty(kn.out_size(64))
    p_segs = np.full_like(c_segs, np.nan)
    kn.plan_kernel(ego._row, road._row, cfg._row, obs64, pre, 1, cfg.t_start, 0, -1, p_out,
                   p_segs)
    _diff(p_out, c_out, "64 obstacles")
    _diff(p_segs, c_segs, "64 obstacles segs")
    with pytest.raises(PlanningError, match="SWERVE_MAX_OBSTACLES"):
        plan_c(ego, road, [obstacles[0]] * 65, cfg, planner=planner, validate=False)


def test_a_long_prefix_and_bad_arguments_are_error_codes(planner):
    ego, road, obstacles, cfg = threat_scenarios(1, seed=4)[0]
    obs = obstacle_rows(obstacles)
    row = straight_prefix(ego, road, cfg.t_start)
    long_pre = np.repeat(row, planner.max_prefix + 1, axis=0)
    long_pre[:, kn.C_D] = cfg.t_start / long_pre.shape[0]
    long_pre[:, kn.C_T] = np.arange(long_pre.shape[0]) * long_pre[0, kn.C_D]
    n = long_pre.shape[0]
    out = np.empty(kn.out_size(obs.shape[0]))
    segs = np.empty((n + 7, 8))
    rc = planner.plan_into(ego._row, road._row, cfg._row, obs, long_pre, n, cfg.t_start, 0, -1,
                           out, segs)
    assert rc == -2
    rc = planner.plan_into(ego._row, road._row, cfg._row, obs, row, 1, cfg.t_start, 0, 2, out,
                           segs)
    assert rc == -3
    out[kn.H_CRIT] = np.nan  # no critical obstacle: no last point to steer
    with pytest.raises(PlanningError, match="bad argument"):
        planner.steer_point_kernel(ego._row, road._row, cfg._row, obs, row, 1, cfg.t_start, out)
    with pytest.raises(SwerveError, match="out must hold"):
        planner.plan_into(ego._row, road._row, cfg._row, obs, row, 1, cfg.t_start, 0, -1,
                          out[:-1], segs)


# ------------------------------------------------------------------------- the benchmark
def test_the_bench_harness_times_the_same_plans(tmp_path):
    bench = CPlanner.build(tmp_path, cc=CC, bench=True)
    assert bench.messages == ""
    res, ops = bench_plan_c(n=200, seed=2, planner=bench)
    assert set(res) == set(bench_plan(n=100, seed=2))  # the keys of swerve bench plan --json
    assert res["plans"] == 200 and res["batch_plans_per_s"] is None
    assert 0 < res["median_us"] <= res["p99_us"] <= res["max_us"]
    assert set(ops) == set(COUNTS)
    assert all(o["bound"] is None or 0 < o["max"] <= o["bound"] for o in ops.values()), ops
    # the harness plans what swerve_plan plans
    sc = threat_scenarios(20, seed=2)
    ego, road, cfg = (np.array([s[i]._row for s in sc]) for i in (0, 1, 3))
    obs = [obstacle_rows(s[2]) for s in sc]
    pre = [straight_prefix(s[0], s[1], s[3].t_start) for s in sc]
    t0 = np.array([s[3].t_start for s in sc])
    _, code, counts = bench.time_plans(ego, road, cfg, obs, pre, t0)
    for i in range(len(sc)):
        out, _ = bench.plan(ego[i], road[i], cfg[i], obs[i], pre[i], t0[i])
        assert code[i] == out[kn.H_CODE]
        assert tuple(counts[i]) == tuple(bench.counts().values())


def test_swerve_bench_plan_impl_c_prints_the_same_keys():
    from typer.testing import CliRunner

    from swerve.cli import app

    res = CliRunner().invoke(app, ["bench", "plan", "--impl", "c", "--plans", "100", "--passes",
                                   "2", "--json"])
    assert res.exit_code == 0, res.output
    obj = json.loads(res.stdout.strip().splitlines()[-1])
    assert set(obj) == {"plans", "median_us", "p99_us", "max_us", "batch_plans_per_s", "passes"}
    assert obj["plans"] == 100 and obj["passes"] == 2
    bad = CliRunner().invoke(app, ["bench", "plan", "--impl", "rust"])
    assert bad.exit_code == 2 and "--impl" in bad.output
