"""The generated C of ``lqr-preview`` (``swerve export c``, swerve run's default tracker): it
compiles without one warning, needs nothing beyond libm, and flies swerve's closed loop exactly
as the Python :class:`~swerve.control.lqr.ScheduledLQRPreview` does.

Two tables of the same designs (90 km/h, mu 0.8 and 0.9, the paper's actuator): ``lqr_table``
with the one export speed 90 km/h (each friction node is the design ``swerve run`` flies at
90 km/h, its own schedule exactly: the paper's scenarios run through ``run_case`` are compared
with swerve run's own tracker), ``lqr_table_60`` with 60 km/h added to the schedule (an export
speed, against the Python reference :func:`swerve.export.lqr_reference.reference_controller`).
The closed loops: the paper's scenarios 1 and 2 (re-planning), a double lane change braking from
90 km/h to below 30 (the gains re-read every V_TOL of speed), at a friction node and between
two (the friction rule against its reference), and one on a rate limit the run keeps hitting.

Equality is |c - py| <= RTOL max(|c|, |py|) + ATOL (RTOL = 1e-9 is the claim; ATOL = 1e-12 rad
keeps a command crossing zero from asking relative precision of a rounding residue); measured
here: bit for bit, every step of every run.
"""

from __future__ import annotations

import ctypes
import math
import re
import shutil

import numpy as np
import pytest

from swerve.control.base import Controller, Measurement
from swerve.control.baselines._common import sample_curvature
from swerve.control.design import design_cpc
from swerve.control.design.lqr import design_lqr
from swerve.control.lqr import V_TOL, ScheduledLQRPreview
from swerve.export.c_build import CLQR, CLQRController, compile_lqr, find_cc
from swerve.export.c_lqr import LQR_FILES, LQR_HEADER, LQR_SOURCE, LQR_TABLES, write_lqr
from swerve.export.lqr_reference import (
    build_lqr_table,
    lqr_schedule,
    reference_controller,
    table_from_lqr_designs,
)
from swerve.road import double_lane_change
from swerve.sim.simulate import simulate
from swerve.units import kmh_to_mps
from swerve.vehicle import ActuatorParams, get_preset, make_plant

CC = find_cc()
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler (cc, gcc, clang or $CC) here: "
                                "the generated C cannot be built")

RTOL = 1e-9
ATOL = 1e-12
STRICT = ("-Wconversion", "-Wshadow", "-Wstrict-prototypes", "-Wmissing-prototypes",
          "-Wdouble-promotion", "-Wcast-qual", "-Wfloat-equal", "-Wundef", "-Wvla")
LIBM = {"floor", "ceil", "fabs", "sqrt", "exp", "log", "pow", "sin", "cos", "tan", "atan2",
        "fmod", "round", "trunc", "lround", "hypot", "fmin", "fmax", "copysign"}
MEM = {"memcpy", "memset"}
V90 = kmh_to_mps(90.0)
V60 = kmh_to_mps(60.0)
MUS = (0.8, 0.9)


def rel_diff(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a - b| / max(|a|, |b|) over the entries with max(|a|, |b|) > ATOL."""
    scale = np.maximum(np.abs(a), np.abs(b))
    big = scale > ATOL
    return float(np.max(np.abs(a - b)[big] / scale[big])) if big.any() else 0.0


def all_close(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.all(np.abs(a - b) <= RTOL * np.maximum(np.abs(a), np.abs(b)) + ATOL))


@pytest.fixture(scope="module")
def lqr_table():
    return build_lqr_table(get_preset("compact-sedan"), ActuatorParams(), [V90], MUS)


@pytest.fixture(scope="module")
def lqr_table_60(lqr_table):
    return table_from_lqr_designs(lqr_table.designs, [V60, V90])


def _build(table, folder) -> tuple[CLQR, str]:
    write_lqr(table, folder)
    lib, messages = compile_lqr(folder, cc=CC)
    return CLQR(lib, folder), messages


@pytest.fixture(scope="module")
def built(lqr_table, tmp_path_factory):
    """(the folder, the library through ctypes, the compiler's messages)."""
    d = tmp_path_factory.mktemp("swerve_lqr_c")
    clqr, messages = _build(lqr_table, d)
    return d, clqr, messages


@pytest.fixture(scope="module")
def clqr(built):
    return built[1]


@pytest.fixture(scope="module")
def clqr_60(lqr_table_60, tmp_path_factory):
    return _build(lqr_table_60, tmp_path_factory.mktemp("swerve_lqr_c60"))[0]


# ------------------------------------------------------------------------- the build
def test_compiles_with_the_contract_flags_and_no_message(built):
    d, _, messages = built
    assert (d / "libswerve_lqr.so").exists()
    assert messages == "", f"the compiler said something:\n{messages}"
    assert sorted(p.name for p in d.iterdir() if p.suffix in (".c", ".h")) == sorted(LQR_FILES)


def test_compiles_clean_under_stricter_warnings_and_as_cpp(built, tmp_path, compile_header_use):
    d = built[0]
    _, messages = compile_lqr(d, tmp_path / "strict.o", cc=CC, extra=STRICT, shared=False)
    assert messages == ""
    tu = tmp_path / "use.c"
    tu.write_text(f'#include "{LQR_HEADER}"\nint main(void)\n{{\n    swerve_lqr_state st;\n'
                  f"    swerve_lqr_config cfg;\n    swerve_lqr_init(&st, &cfg, 25.0, 0.9);\n"
                  f"    return st.fault ? 1 : 0;\n}}\n")
    for _, res in compile_header_use(CC, d, tu):
        assert res.returncode == 0 and not res.stderr, res.stderr


def test_a_one_friction_table_compiles_clean_and_is_the_design(lqr_table, tmp_path):
    one = table_from_lqr_designs(lqr_table.designs[1:])
    c, messages = _build(one, tmp_path)
    assert messages == ""
    _, messages = compile_lqr(tmp_path, tmp_path / "strict.o", cc=CC, extra=STRICT, shared=False)
    assert messages == ""
    d = lqr_table.designs[1]
    for v, mu in ((0.5, 0.9), (12.0, 0.3), (25.0, 1.2), (40.0, 0.9)):
        K, h, _, _ = c.schedule(v, mu)
        assert np.array_equal(K, d.gains(v)[0]) and np.array_equal(h, d.gains(v)[1])


@pytest.mark.skipif(shutil.which("nm") is None, reason="no nm to list the object's symbols")
def test_references_no_symbol_beyond_libm(built, tmp_path, undefined_symbols):
    d = built[0]
    obj, _ = compile_lqr(d, tmp_path / "swerve_lqr.o", cc=CC, shared=False)
    names, strong = undefined_symbols(obj, d / "libswerve_lqr.so")
    assert names <= LIBM | MEM, f"undefined beyond libm: {sorted(names - LIBM - MEM)}"
    assert strong <= LIBM | MEM, f"the library needs {sorted(strong - LIBM - MEM)}"


def test_the_sources_include_allocate_print_and_recurse_nothing(built):
    d = built[0]
    texts = {name: (d / name).read_text() for name in LQR_FILES}
    includes = {m for t in texts.values() for m in re.findall(r"#include\s*<([^>]+)>", t)}
    assert includes <= {"math.h", "stdint.h", "stdbool.h", "stddef.h"}
    local = {m for t in texts.values() for m in re.findall(r'#include\s*"([^"]+)"', t)}
    assert local <= {LQR_HEADER, LQR_TABLES}
    code = re.sub(r"/\*.*?\*/", "", texts[LQR_SOURCE], flags=re.S)
    for word in ("malloc", "calloc", "realloc", "free", "alloca", "printf", "fprintf", "puts",
                 "fopen", "exit", "abort", "goto", "float"):
        assert not re.search(rf"\b{word}\b", code), word
    for name in (LQR_SOURCE, LQR_TABLES):  # no mutable state at file scope
        body = re.sub(r"/\*.*?\*/", "", texts[name], flags=re.S)
        assert not re.search(r"^static (?!const )[^(]*[;=\[]", body, re.M), name
    src = texts[LQR_SOURCE]
    defs = list(re.finditer(r"^(?:static )?(?:void|double|bool) (\w+)\(", src, re.M))
    assert len(defs) >= 8
    bodies = re.split(r"^(?:static )?(?:void|double|bool) \w+\(", src, flags=re.M)[1:]
    for m, body in zip(defs, bodies, strict=True):
        assert src[:m.start()].rstrip().endswith("*/"), f"{m.group(1)} has no comment"
        assert not re.search(rf"\b{m.group(1)}\(", body.split("\n}\n")[0]), m.group(1)
    for proto in re.finditer(r"^(?:void|double|bool) (\w+)\(", texts[LQR_HEADER], re.M):
        assert texts[LQR_HEADER][:proto.start()].rstrip().endswith("*/"), proto.group(1)
    for name, t in texts.items():
        assert max(len(ln) for ln in t.splitlines()) <= 100, name
    assert "90 km/h" in texts[LQR_TABLES] and "mu 0.8" in texts[LQR_TABLES]


# -------------------------------------------------------------------------- the tables
def test_the_table_is_the_designs_and_an_added_speed_the_design_made_at_it(lqr_table,
                                                                          lqr_table_60):
    for j, d in enumerate(lqr_table.designs):
        assert d.mu == MUS[j] and d.v == V90
        assert lqr_table.speeds == tuple(d.speeds) and not any(lqr_table.added)
        assert np.array_equal(lqr_table.K[j], d.K) and np.array_equal(lqr_table.h[j], d.h)
        model = d.controller_model()
        assert lqr_table.n_states == model.n and lqr_table.n_delay == model.n_delay == 9
        assert np.array_equal(lqr_table.row[j], model.Phi[model.I_DDELTA])
    t60 = lqr_table_60
    i60 = t60.speeds.index(V60)
    assert t60.added[i60] and sum(t60.added) == 1
    # the gains at the added 60 km/h are those of the design swerve run makes at 60 km/h
    d60 = design_lqr(design_cpc(t60.vehicle, t60.actuator, V60, 0.9))
    K, h = d60.gains(V60)
    assert np.array_equal(t60.K[1, i60], K) and np.array_equal(t60.h[1, i60], h)


def test_the_schedule_is_the_references_bit_for_bit(lqr_table, lqr_table_60, clqr, clqr_60):
    rng = np.random.default_rng(3)
    vs = [*rng.uniform(0.0, 35.0, 30), *lqr_table.speeds, 0.5, 40.0, V60]
    mus = [*rng.uniform(0.7, 1.0, 30), *([0.8, 0.9] * 6)][:len(vs)]
    mus += [0.85] * (len(vs) - len(mus))
    for table, c in ((lqr_table, clqr), (lqr_table_60, clqr_60)):
        for v, mu in zip(vs, mus, strict=True):
            got, want = c.schedule(v, mu), lqr_schedule(table, v, mu)
            for a, b in zip(got, want, strict=True):
                assert np.array_equal(a, b), (v, mu)
    for j, d in enumerate(lqr_table.designs):  # at a node: the design's own gains(v)
        for v in vs:
            K, h, _, _ = clqr.schedule(v, MUS[j])
            assert np.array_equal(K, d.gains(v)[0]) and np.array_equal(h, d.gains(v)[1])
    # between nodes, the friction rule: linear in mu between the nodes' gains
    K, h, _, _ = clqr.schedule(20.0, 0.875)
    K0, K1 = lqr_table.designs[0].gains(20.0)[0], lqr_table.designs[1].gains(20.0)[0]
    assert np.allclose(K, 0.25 * K0 + 0.75 * K1, rtol=1e-14, atol=0.0)


def test_the_preview_read_is_swerves(clqr):
    path = double_lane_change(90.0, a_peak_g=0.6)
    rng = np.random.default_rng(4)
    n_h = clqr.n_h
    for s0, v in [*zip(rng.uniform(-40.0, path.s[-1] + 5.0, 300), rng.uniform(0.0, 40.0, 300),
                       strict=True), (path.s[0], 25.0), (path.s[-1], 0.3), (-1e-9, 25.0)]:
        want = np.zeros(n_h)
        sample_curvature(path.s, path.kappa, s0, (v if v > 1.0 else 1.0) * 0.01, want)
        assert np.array_equal(clqr.preview_read(path.s, path.kappa, s0, v), want), (s0, v)
    assert not clqr.preview_read(path.s[:1], path.kappa[:1], 0.0, 25.0).any()
    assert not clqr.preview_read(path.s, path.kappa, math.nan, 25.0).any()


# ----------------------------------------------------------------------- the closed loop
class Twin(Controller):
    """Flies the Python tracker and, on the identical Measurement every step, the C one;
    records both commands (and the C's gain re-reads)."""

    name = "lqr-preview"  # the planner treats it as the tracker it flies

    def __init__(self, py, c) -> None:
        super().__init__(py.dt)
        self.py, self.c = py, c
        self.rows: list[tuple] = []

    def reset(self, path, v) -> None:
        self.path = path
        self.py.reset(path, v)
        self.c.reset(path, v)

    def set_path(self, path) -> None:
        self.path = path
        self.py.set_path(path)
        self.c.set_path(path)

    def prime(self, delta) -> None:
        self.py.prime(delta)
        self.c.prime(delta)

    def step(self, m) -> float:
        d = self.py.step(m)
        dc = self.c.step(m)
        st = self.c.state
        self.rows.append((m.t, m.v, d, dc, st.v_gains, self.py._v_gains, st.limited))
        self.r_ref, self.kappa_ref = self.py.r_ref, self.py.kappa_ref
        return d


@pytest.mark.parametrize("name", ["paper-scenario-1", "paper-scenario-2"])
def test_the_paper_scenarios_fly_swerve_runs_tracker_exactly(lqr_table, clqr, monkeypatch,
                                                              name):
    import swerve.experiments.run as run_mod
    from swerve.experiments.run import run_case
    from swerve.scenarios.builtin import load_case

    twins = []
    own = run_mod.tracker

    def tracker(tname, tdesign, dt=0.01):
        py = own(tname, tdesign, dt)
        assert isinstance(py, ScheduledLQRPreview) and tdesign is lqr_table.designs[1]
        twins.append(Twin(py, CLQRController(clqr, tdesign.mu, v0=tdesign.v)))
        return twins[-1]

    monkeypatch.setattr(run_mod, "tracker", tracker)
    run = run_case(load_case(name), oracles=False, design=lqr_table.designs[1].cpc)
    assert run.summary["outcome"] == "avoided"
    rows = np.array(twins[0].rows, dtype=float)
    py, c = rows[:, 2], rows[:, 3]
    assert len(rows) > 500 and np.max(np.abs(py)) > 0.02  # it swerves
    assert all_close(c, py) and rel_diff(c, py) <= RTOL
    assert np.array_equal(c, py)  # measured: bit for bit


def fly(twin, table, decel=None, duration=8.0, mu_road=0.9):
    plant = make_plant("single-track", table.vehicle, table.actuator, mu=mu_road)
    simulate(plant, twin, double_lane_change(90.0, a_peak_g=0.6), duration, V90, decel=decel)
    return np.array(twin.rows, dtype=float)


def brake(t: float) -> float:
    return 2.5 if t >= 1.0 else 0.0


@pytest.mark.parametrize(("which", "mu"), [("node", 0.9), ("between", 0.85),
                                           ("added-60", 0.9), ("added-60", 0.85)])
def test_braking_re_reads_the_schedule_as_the_python_tracker(lqr_table, lqr_table_60, clqr,
                                                             clqr_60, which, mu):
    table, c = (lqr_table_60, clqr_60) if which == "added-60" else (lqr_table, clqr)
    py = (ScheduledLQRPreview(lqr_table.designs[1]) if which == "node"
          else reference_controller(table, mu, V90))
    rows = fly(Twin(py, CLQRController(c, mu, v0=V90)), table, decel=brake)
    v, p, cc, vg_c, vg_p = rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 4], rows[:, 5]
    assert v[0] == V90 and v.min() < kmh_to_mps(30.0)  # through most of the schedule
    n_reads = len(np.unique(vg_c))
    assert n_reads > 100 and np.array_equal(vg_c, vg_p)  # the same re-reads, every V_TOL
    assert np.all(np.abs(np.diff(vg_c)[np.diff(vg_c) != 0.0]) > V_TOL)
    assert all_close(cc, p) and rel_diff(cc, p) <= RTOL
    assert np.array_equal(cc, p)  # measured: bit for bit
    if which == "between":  # the friction rule acts: not the node's flight
        node = fly(Twin(ScheduledLQRPreview(lqr_table.designs[1]),
                        CLQRController(clqr, 0.9, v0=V90)), table, decel=brake)
        assert np.max(np.abs(node[:, 3] - cc)) > 1e-7


def test_on_the_rate_limit_the_c_is_the_python_tracker(lqr_table, clqr):
    rate = 0.05
    py = reference_controller(lqr_table, 0.9, V90, max_steer_rate=rate)
    rows = fly(Twin(py, CLQRController(clqr, 0.9, v0=V90, max_steer_rate=rate)), lqr_table)
    p, c, limited = rows[:, 2], rows[:, 3], rows[:, 6]
    assert limited.sum() > 100  # the rate limit held the command for > 1 s
    assert np.max(np.abs(np.diff(c))) <= rate * 0.01 * (1 + 1e-12)
    assert np.array_equal(c, p)


def test_prime_holds_steady_cornering_as_the_python_tracker(lqr_table, clqr):
    from swerve.road.builtin import straight_road

    path = straight_road(500.0)
    for mu, v in ((0.9, V90), (0.85, 20.0)):
        py = reference_controller(lqr_table, mu, v)
        c = CLQRController(clqr, mu, v0=v)
        py.reset(path, v)
        c.reset(path, v)
        py.prime(0.02)
        c.prime(0.02)
        m = Measurement()
        m.v = v
        for k in range(50):
            m.s, m.e_cg, m.r = v * k * 0.01, 1e-3 * math.sin(k / 7.0), 0.01 * math.cos(k / 5.0)
            m.delta, m.v_y, m.dpsi = 0.02, 0.01 * math.sin(k / 3.0), 1e-3 * k
            a, b = py.step(m), c.step(m)
            assert a == b, (k, a, b)
        assert abs(a) > 0.005  # the primed past commands steer
    with pytest.raises(ValueError, match="not finite"):
        c.prime(math.nan)


def test_a_non_finite_input_holds_the_command_and_the_states(clqr):
    st, cfg, inp = clqr.State(), clqr.Config(), clqr.Input()
    lib = clqr.lib
    lib.swerve_lqr_init(ctypes.byref(st), ctypes.byref(cfg), V90, 0.9)
    assert (cfg.max_steer, cfg.max_steer_rate) == (0.55, 1.0) and st.v_gains == V90
    inp.v, inp.v_y, inp.r, inp.dpsi = 25.0, 0.0, 0.0, 0.0
    inp.e_cg, inp.delta, inp.mu = 0.1, 0.0, 0.9
    for i in range(clqr.n_h):
        inp.kappa[i] = 0.002
    d1 = lib.swerve_lqr_step(ctypes.byref(st), ctypes.byref(cfg), ctypes.byref(inp))
    x = list(st.x)
    for field in ("v", "v_y", "r", "dpsi", "e_cg", "delta", "mu", "kappa"):
        bad = clqr.Input.from_buffer_copy(inp)
        if field == "kappa":
            bad.kappa[clqr.n_h - 1] = math.inf
        else:
            setattr(bad, field, math.nan)
        assert lib.swerve_lqr_step(ctypes.byref(st), ctypes.byref(cfg), ctypes.byref(bad)) == d1
        assert st.fault and list(st.x) == x
    lib.swerve_lqr_step(ctypes.byref(st), ctypes.byref(cfg), ctypes.byref(inp))
    assert not st.fault
    assert lib.swerve_lqr_reset(ctypes.byref(st), 20.0, 0.85)
    assert list(st.x) == [0.0] * clqr.nx and st.prev == 0.0 and st.v_gains == 20.0
    assert not lib.swerve_lqr_reset(ctypes.byref(st), math.nan, 0.9)
    inp.v = 20.0
    lib.swerve_lqr_step(ctypes.byref(st), ctypes.byref(cfg), ctypes.byref(inp))
    assert st.v_gains == 20.0 and st.mu_gains == 0.9  # the first step read the gains
    inp.mu = 0.85  # a new friction estimate re-reads at once
    lib.swerve_lqr_step(ctypes.byref(st), ctypes.byref(cfg), ctypes.byref(inp))
    assert st.mu_gains == 0.85
