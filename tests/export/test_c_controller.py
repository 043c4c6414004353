"""The generated C controller (``swerve export c``): it compiles without one warning, needs
nothing beyond libm, and flies swerve's closed loop exactly as the Python CPC (eq. 8-11) does.

The table is 2 speeds x 2 frictions: 90 km/h has the R_r lead, 60 km/h has none, so the mixed
table realises the 60 km/h nodes with the pole-zero pair p0 (the same transfer function); the
closed loops run at both kinds of node, one on a rate limit that the run keeps hitting (the
anti-windup), and two brake through and below the speed nodes (the schedule between nodes,
against the Python reference that interpolates the same way, :class:`ScheduledCPC`).

Equality is |c - py| <= RTOL max(|c|, |py|) + ATOL. RTOL = 1e-9 is the claim; ATOL = 1e-12 rad
only keeps a command crossing zero from asking relative precision of a rounding residue: the
commands are sums of terms up to ~0.1 rad, whose last bits (~1e-17 rad) survive where the sum
cancels to ~0, and 1e-12 rad is a millionth of the 1 mrad the steering can resolve.
"""

from __future__ import annotations

import ctypes
import math
import re
import shutil

import numpy as np
import pytest

from swerve.control.base import Controller
from swerve.control.cpc import CurvaturePreviewController
from swerve.export import ScheduledCPC, schedule
from swerve.export.c_build import CCPCController, compile_c, find_cc
from swerve.export.c_controller import FILES, HEADER, SOURCE, TABLES
from swerve.road import double_lane_change
from swerve.road.kernels import curvature_uniform
from swerve.sim.simulate import simulate
from swerve.units import mps_to_kmh
from swerve.vehicle import make_plant

CC = find_cc()
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler (cc, gcc, clang or $CC) here: "
                                "the generated C cannot be built")

RTOL = 1e-9
ATOL = 1e-12
STRICT = ("-Wconversion", "-Wshadow", "-Wstrict-prototypes", "-Wmissing-prototypes",
          "-Wdouble-promotion", "-Wcast-qual", "-Wfloat-equal", "-Wundef", "-Wvla")
"""Warnings beyond the contract's (-std=c99 -Wall -Wextra -Werror -pedantic), kept clean too."""
LIBM = {"floor", "ceil", "fabs", "sqrt", "exp", "log", "pow", "sin", "cos", "tan", "atan2",
        "fmod", "round", "trunc", "lround", "hypot", "fmin", "fmax", "copysign"}
MEM = {"memcpy", "memset"}


def close(a, b) -> bool:
    return abs(a - b) <= RTOL * max(abs(a), abs(b)) + ATOL


def rel_diff(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a - b| / max(|a|, |b|) over the entries with max(|a|, |b|) > ATOL."""
    scale = np.maximum(np.abs(a), np.abs(b))
    big = scale > ATOL
    return float(np.max(np.abs(a - b)[big] / scale[big])) if big.any() else 0.0


# ------------------------------------------------------------------------- the build
def test_compiles_with_the_contract_flags_and_no_message(built):
    lib, messages = built
    assert lib.exists()
    assert messages == "", f"the compiler said something:\n{messages}"


def test_compiles_clean_under_stricter_warnings_and_as_cpp(c_dir, tmp_path, compile_header_use):
    _, messages = compile_c(c_dir, tmp_path / "strict.o", cc=CC, extra=STRICT, shared=False)
    assert messages == ""
    # the header alone, included by a C++ translation unit as well as by C
    tu = tmp_path / "use.c"
    tu.write_text(f'#include "{HEADER}"\nint main(void)\n{{\n    swerve_cpc_state st;\n'
                  f"    swerve_cpc_config cfg;\n    swerve_cpc_init(&st, &cfg);\n"
                  f"    return st.fault ? 1 : 0;\n}}\n")
    for _, res in compile_header_use(CC, c_dir, tu):
        assert res.returncode == 0 and not res.stderr, res.stderr


@pytest.mark.skipif(shutil.which("nm") is None, reason="no nm to list the object's symbols")
def test_references_no_symbol_beyond_libm(c_dir, built, tmp_path, undefined_symbols):
    obj, _ = compile_c(c_dir, tmp_path / "swerve_cpc.o", cc=CC, shared=False)
    names, strong = undefined_symbols(obj, built[0])
    assert names <= LIBM | MEM, f"undefined beyond libm: {sorted(names - LIBM - MEM)}"
    assert strong <= LIBM | MEM, f"the library needs {sorted(strong - LIBM - MEM)}"


def test_the_sources_include_allocate_print_and_recurse_nothing(c_dir):
    texts = {name: (c_dir / name).read_text() for name in FILES}
    includes = {m for t in texts.values() for m in re.findall(r"#include\s*<([^>]+)>", t)}
    assert includes <= {"math.h", "stdint.h", "stdbool.h", "stddef.h"}
    local = {m for t in texts.values() for m in re.findall(r'#include\s*"([^"]+)"', t)}
    assert local <= {HEADER, TABLES}
    code = re.sub(r"/\*.*?\*/", "", texts[SOURCE], flags=re.S)
    for word in ("malloc", "calloc", "realloc", "free", "alloca", "printf", "fprintf", "puts",
                 "fopen", "exit", "abort", "goto", "float"):
        assert not re.search(rf"\b{word}\b", code), word
    for name in (SOURCE, TABLES):  # no mutable state at file scope: every static is const
        body = re.sub(r"/\*.*?\*/", "", texts[name], flags=re.S)
        assert not re.search(r"^static (?!const )[^(]*[;=\[]", body, re.M), name
    # every function: documented in the comment just above it, and never calling itself
    defs = list(re.finditer(r"^(?:static )?(?:void|double|bool) (\w+)\(", texts[SOURCE], re.M))
    assert len(defs) >= 12
    bodies = re.split(r"^(?:static )?(?:void|double|bool) \w+\(", texts[SOURCE], flags=re.M)[1:]
    for m, body in zip(defs, bodies, strict=True):
        above = texts[SOURCE][:m.start()].rstrip()
        assert above.endswith("*/"), f"{m.group(1)} has no comment"
        assert not re.search(rf"\b{m.group(1)}\(", body.split("\n}\n")[0]), m.group(1)
    for proto in re.finditer(r"^(?:void|double|bool) (\w+)\(", texts[HEADER], re.M):
        assert texts[HEADER][:proto.start()].rstrip().endswith("*/"), proto.group(1)
    for name, t in texts.items():
        assert max(len(ln) for ln in t.splitlines()) <= 100, name


# -------------------------------------------------------------------------- the schedule
def test_a_node_holds_the_python_controllers_coefficients_bit_for_bit(table, ccpc):
    for i, v in enumerate(table.speeds):
        for j, mu in enumerate(table.mus):
            assert ccpc.schedule(v, mu) == table.nodes[i][j]
            assert ccpc.lib.swerve_cpc_preview_time(v, mu) == table.designs[i][j].T_r
            py = table.node_controller(i, j)
            if py._Rr.n == table.nr:  # a lead node: the runtime's own filters
                assert table.nodes[i][j]["rr_a"] == [x for row in py._Rr.A for x in row]
            assert table.nodes[i][j]["re_c"] == py._Re.C


def test_between_nodes_the_schedule_is_the_references_and_bounded(table, ccpc):
    rng = np.random.default_rng(1)
    vs = [*rng.uniform(10.0, 30.0, 40), 16.0, 26.0, table.speeds[0], table.speeds[1]]
    mus = [*rng.uniform(0.7, 1.0, 40), 0.7, 1.0, 0.8, 0.9]
    for v, mu in zip(vs, mus, strict=True):
        c, py = ccpc.schedule(v, mu), schedule(table, v, mu)
        assert c == py  # the same operations in the same order: bit for bit
        for name, length, _ in table.fields:
            corners = np.array([[n[name]] if length == 0 else n[name]
                                for row in table.nodes for n in row])
            val = np.atleast_1d(c[name])
            lo, hi = corners.min(axis=0), corners.max(axis=0)
            assert np.all(val >= lo - 1e-15 * np.abs(lo)) and np.all(val <= hi + 1e-15 * np.abs(hi))


# ----------------------------------------------------------------------- the closed loop
class Twin(Controller):
    """Flies the Python controller and, on the identical Measurement every step, the C one
    (and the Python schedule reference if given); records every command."""

    def __init__(self, py, c, ref=None) -> None:
        super().__init__(py.dt)
        self.py, self.c, self.ref = py, c, ref
        self.rows: list[tuple] = []

    def reset(self, path, v) -> None:
        self.path = path
        for ctl in (self.py, self.c, self.ref):
            if ctl is not None:
                ctl.reset(path, v)

    def step(self, m) -> float:
        d = self.py.step(m)
        dc = self.c.step(m)
        dr = self.ref.step(m) if self.ref is not None else math.nan
        st = self.c.state
        self.rows.append((m.t, m.v, d, dc, dr, self.py.delta_r, st.delta_r, self.py.delta_e,
                          st.delta_e, st.limited))
        self.r_ref, self.kappa_ref = self.py.r_ref, self.py.kappa_ref
        return d


def fly(table, ccpc, i_v, i_mu, mu_in=None, rate=None, decel=None, duration=8.0):
    """The double lane change at node speed i_v through the closed loop, the Python node
    controller (with rate limit ``rate`` if given) steering; rows of every step."""
    d = table.designs[i_v][i_mu]
    mu_in = d.mu if mu_in is None else mu_in
    veh = table.vehicle
    rate = veh.max_steer_rate if rate is None else rate
    py = CurvaturePreviewController(d.kp, d.ki, d.leak, d.T_r, d.K_e_ref, d.f_z, d.f_p, d.v_ref,
                                    veh.max_steer, rate, table.dt, d.lead_zero, d.lead_pole)
    twin = Twin(py, CCPCController(ccpc, mu_in, max_steer_rate=rate),
                ScheduledCPC(table, mu_in, max_steer_rate=rate))
    v = table.speeds[i_v]
    plant = make_plant("single-track", veh, table.actuator, mu=d.mu)
    simulate(plant, twin, double_lane_change(mps_to_kmh(v), a_peak_g=0.6), duration, v,
             decel=decel)
    return np.array(twin.rows, dtype=float)


@pytest.mark.parametrize(("i_v", "i_mu", "rate"), [(1, 1, None), (0, 0, None), (1, 0, 0.05)],
                         ids=["90kmh-mu0.9-lead", "60kmh-mu0.8-no-lead", "90kmh-mu0.8-rate"])
def test_at_a_node_the_c_controller_is_the_python_one(table, ccpc, i_v, i_mu, rate):
    rows = fly(table, ccpc, i_v, i_mu, rate=rate)
    assert len(rows) == 800
    py, c, ref = rows[:, 2], rows[:, 3], rows[:, 4]
    assert np.max(np.abs(py)) > 0.04  # the manoeuvre steers
    bad = [k for k in range(len(rows)) if not close(c[k], py[k])]
    assert not bad, f"steps {bad[:5]}: C {c[bad[0]]!r} vs Python {py[bad[0]]!r}"
    assert rel_diff(c, py) <= RTOL
    for a, b in ((5, 6), (7, 8)):  # R_r's and R_e's outputs
        assert all(close(x, y) for x, y in zip(rows[:, a], rows[:, b], strict=True))
    assert np.array_equal(c, ref)  # the reference at a node is the C, bit for bit
    limited = int(rows[:, 9].sum())
    if rate is not None:
        assert limited > 100  # the rate limit held the filters (anti-windup) for > 1 s
        steps = np.abs(np.diff(c))
        assert np.max(steps) <= rate * table.dt * (1 + 1e-12)
    else:
        assert limited == 0


@pytest.mark.parametrize("mu_in", [0.9, 0.85], ids=["mu-node", "mu-between"])
def test_braking_through_the_schedule_is_the_reference(table, ccpc, mu_in):
    rows = fly(table, ccpc, 1, 1, mu_in=mu_in, decel=lambda t: 2.5 if t >= 1.0 else 0.0)
    t, v, py, c, ref = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 4]
    assert v[0] == table.speeds[1] and v.min() < table.speeds[0]  # through and below 60 km/h
    assert all(close(a, b) for a, b in zip(c, ref, strict=True))
    assert rel_diff(c, ref) <= RTOL
    if mu_in == 0.9:  # before the brakes, at the node: the Python node controller itself
        pre = t < 1.0
        assert all(close(a, b) for a, b in zip(c[pre], py[pre], strict=True))
    # the speed schedule acts: the scheduled command is not the fixed node controller's
    assert np.max(np.abs(c - py)) > 1e-4


def test_prime_holds_steady_cornering_as_the_python_controller(table, ccpc):
    from swerve.control.base import Measurement
    from swerve.road.builtin import straight_road

    path = straight_road(500.0)
    for i, j, mu_in, v in ((1, 1, 0.9, table.speeds[1]), (0, 1, 0.85, 20.0)):
        py = table.node_controller(i, j) if v in table.speeds else ScheduledCPC(table, mu_in)
        c = CCPCController(ccpc, mu_in)
        py.reset(path, v)
        c.reset(path, v)
        py.prime(0.02)
        c.prime(0.02, v)
        m = Measurement()
        m.v = v
        for k in range(50):
            m.s, m.e_cg, m.r = v * k * 0.01, 1e-3 * math.sin(k / 7.0), 0.01 * math.cos(k / 5.0)
            a, b = py.step(m), c.step(m)
            assert close(a, b), (k, a, b)
        assert abs(a) > 0.01  # the primed integrator still steers
    assert not ccpc.lib.swerve_cpc_prime(ctypes.byref(c.state), math.nan, 20.0, 0.9)


def test_path_curvature_is_swerves_preview_read(ccpc):
    path = double_lane_change(90.0, a_peak_g=0.6)
    rng = np.random.default_rng(2)
    qs = [*rng.uniform(-20.0, path.s[-1] + 20.0, 2000), path.s[0], path.s[-1], path.s[17],
          -1e-9, path.s[-1] + 1e-9]
    for q in qs:
        assert ccpc.path_curvature(path.s, path.kappa, q) == curvature_uniform(path.s,
                                                                               path.kappa, q)
    assert ccpc.path_curvature(path.s[:1], path.kappa[:1], 0.0) == 0.0
    assert ccpc.path_curvature(path.s, path.kappa, math.nan) == 0.0


def test_a_non_finite_input_holds_the_command_and_the_states(ccpc):
    st, cfg, inp = ccpc.State(), ccpc.Config(), ccpc.Input()
    lib = ccpc.lib
    lib.swerve_cpc_init(ctypes.byref(st), ctypes.byref(cfg))
    assert (cfg.max_steer, cfg.max_steer_rate) == (0.55, 1.0)
    inp.v, inp.mu, inp.r, inp.e_cg, inp.kappa_preview = 25.0, 0.9, 0.0, 0.1, 0.002
    d1 = lib.swerve_cpc_step(ctypes.byref(st), ctypes.byref(cfg), ctypes.byref(inp))
    x = list(st.x_e)
    for field in ("v", "mu", "r", "e_cg", "kappa_preview"):
        bad = ccpc.Input.from_buffer_copy(inp)
        setattr(bad, field, math.nan)
        assert lib.swerve_cpc_step(ctypes.byref(st), ctypes.byref(cfg), ctypes.byref(bad)) == d1
        assert st.fault and list(st.x_e) == x
    lib.swerve_cpc_step(ctypes.byref(st), ctypes.byref(cfg), ctypes.byref(inp))
    assert not st.fault
    lib.swerve_cpc_reset(ctypes.byref(st))
    assert list(st.x_e) == [0.0] * 3 and st.prev == 0.0
