"""Build the generated C with the system compiler and drive it from Python (``ctypes``).

:func:`compile_c` compiles ``swerve_cpc.c`` into a shared library with the strict flags
(:data:`CFLAGS`: C99, every warning an error) and returns the compiler's messages;
:class:`CCPC` loads it and mirrors its structs; :class:`CCPCController` is the C controller as a
swerve :class:`~swerve.control.base.Controller`, so that the closed loop
(:func:`swerve.sim.simulate`) can fly it, reading the path's curvature at the preview point with
the C's own ``swerve_cpc_path_curvature``. :func:`compile_lqr`, :class:`CLQR` and
:class:`CLQRController` do the same for the ``lqr-preview`` tracker (``swerve_lqr.c``). The
standard library only: no cffi.
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np

from swerve.control.base import Controller, Measurement
from swerve.control.baselines._common import V_FLOOR
from swerve.errors import SwerveError
from swerve.export.c_controller import HEADER, SOURCE
from swerve.export.table import NE, coeff_fields

CFLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2")
"""The flags the generated code must compile without a single warning under."""
SHARED = ("-shared", "-fPIC")
LIBS = ("-lm",)


def find_cc() -> str | None:
    """The C compiler: ``$CC`` if set, else ``cc``, ``gcc`` or ``clang`` on the PATH."""
    env = os.environ.get("CC")
    if env:
        return shutil.which(env) or env
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    return None


def compile_c(src_dir, out: Path | None = None, cc: str | None = None,
              extra: tuple[str, ...] = (), shared: bool = True) -> tuple[Path, str]:
    """Compile ``swerve_cpc.c`` of ``src_dir``; (library or object, compiler messages).

    A shared library (``-shared -fPIC``, linked with libm) by default, else an object file
    (``-c``). Raises :class:`SwerveError` with the messages if the compiler fails.
    """
    src_dir = Path(src_dir)
    if out is None:
        out = src_dir / ("libswerve_cpc.so" if shared else "swerve_cpc.o")
    return compile_source(src_dir, SOURCE, out, cc=cc, extra=extra, shared=shared)


def compile_source(src_dir, source: str | tuple[str, ...], out, cc: str | None = None,
                   extra: tuple[str, ...] = (), shared: bool = True) -> tuple[Path, str]:
    """Compile ``source`` (a file name of ``src_dir``, or several) with :data:`CFLAGS` into
    ``out``; (``out``, compiler messages): a shared library (``-shared -fPIC``, linked with
    libm) or an object file (``shared`` False: ``-c``, one source). Raises
    :class:`SwerveError` with the messages on failure."""
    src_dir = Path(src_dir)
    cc = cc or find_cc()
    if cc is None:
        raise SwerveError("no C compiler found (set CC or install cc)")
    sources = (source,) if isinstance(source, str) else tuple(source)
    kind = [*SHARED] if shared else ["-c"]
    cmd = [cc, *CFLAGS, *extra, *kind, "-I", str(src_dir),
           *(str(src_dir / s) for s in sources), "-o", str(out)]
    if shared:
        cmd += LIBS
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    messages = (res.stdout + res.stderr).strip()
    if res.returncode != 0:
        raise SwerveError(f"{' '.join(cmd)} failed:\n{messages}")
    return Path(out), messages


def header_define(src_dir, name: str) -> int:
    """The integer a ``#define`` of the generated header gives ``name``."""
    text = (Path(src_dir) / HEADER).read_text()
    m = re.search(rf"^#define {re.escape(name)} (\d+)\b", text, re.MULTILINE)
    if m is None:
        raise SwerveError(f"{HEADER} defines no {name}")
    return int(m.group(1))


def _struct(name: str, members: list[tuple[str, object]]) -> type[ctypes.Structure]:
    return type(name, (ctypes.Structure,), {"_fields_": members})


class CCPC:
    """The generated library through ctypes: its structs and functions, one-to-one."""

    def __init__(self, lib_path, src_dir) -> None:
        self.nr = header_define(src_dir, "SWERVE_CPC_NR")
        d = ctypes.c_double
        coeffs = [(n, d * length if length else d) for n, length, _ in coeff_fields(self.nr)]
        self.Coeffs = _struct("swerve_cpc_coeffs", coeffs)
        self.Config = _struct("swerve_cpc_config", [("max_steer", d), ("max_steer_rate", d)])
        self.Input = _struct("swerve_cpc_input", [(n, d) for n in
                                                  ("v", "mu", "r", "e_cg", "kappa_preview")])
        self.State = _struct("swerve_cpc_state", [
            ("x_r", d * self.nr), ("x_e", d * NE), ("prev", d), ("delta_r", d),
            ("delta_e", d), ("r_ref", d), ("limited", ctypes.c_bool),
            ("fault", ctypes.c_bool)])
        self.lib = lib = ctypes.CDLL(str(lib_path))
        P = ctypes.POINTER
        sig = {
            "swerve_cpc_init": (None, [P(self.State), P(self.Config)]),
            "swerve_cpc_reset": (None, [P(self.State)]),
            "swerve_cpc_prime": (ctypes.c_bool, [P(self.State), d, d, d]),
            "swerve_cpc_step": (d, [P(self.State), P(self.Config), P(self.Input)]),
            "swerve_cpc_preview_time": (d, [d, d]),
            "swerve_cpc_preview_s": (d, [d, d, d]),
            "swerve_cpc_path_curvature": (d, [P(d), P(d), ctypes.c_size_t, d]),
            "swerve_cpc_schedule": (None, [d, d, P(self.Coeffs)]),
        }
        for name, (res, args) in sig.items():
            f = getattr(lib, name)
            f.restype, f.argtypes = res, args

    def schedule(self, v: float, mu: float) -> dict:
        """``swerve_cpc_schedule`` as a dict of the coefficient fields."""
        k = self.Coeffs()
        self.lib.swerve_cpc_schedule(v, mu, ctypes.byref(k))
        return {n: (list(getattr(k, n)) if length else getattr(k, n))
                for n, length, _ in coeff_fields(self.nr)}

    def path_curvature(self, s: np.ndarray, kappa: np.ndarray, s_query: float) -> float:
        """``swerve_cpc_path_curvature`` on float64 arrays."""
        s = np.ascontiguousarray(s, dtype=np.float64)
        kappa = np.ascontiguousarray(kappa, dtype=np.float64)
        P = ctypes.POINTER(ctypes.c_double)
        return self.lib.swerve_cpc_path_curvature(s.ctypes.data_as(P), kappa.ctypes.data_as(P),
                                                  min(len(s), len(kappa)), s_query)


class _CPathController(Controller):
    """A compiled controller's Python side: the reference path handed to C as two arrays
    (station, curvature) it reads in place."""

    _P = ctypes.POINTER(ctypes.c_double)

    def set_path(self, path) -> None:
        self.path = path
        self._s = np.ascontiguousarray(path.s, dtype=np.float64)
        self._k = np.ascontiguousarray(path.kappa, dtype=np.float64)
        self._ps = self._s.ctypes.data_as(self._P)
        self._pk = self._k.ctypes.data_as(self._P)
        self._n = min(len(self._s), len(self._k))


class CCPCController(_CPathController):
    """The generated C controller flown as a swerve tracker: ``step`` reads the path's
    curvature at ``swerve_cpc_preview_s`` with the C's path lookup, then ``swerve_cpc_step``."""

    name = "cpc-c"

    def __init__(self, ccpc: CCPC, mu: float, max_steer: float | None = None,
                 max_steer_rate: float | None = None, dt: float = 0.01) -> None:
        super().__init__(dt)
        self.c = ccpc
        self.mu = float(mu)
        self.state = ccpc.State()
        self.cfg = ccpc.Config()
        self.inp = ccpc.Input()
        ccpc.lib.swerve_cpc_init(ctypes.byref(self.state), ctypes.byref(self.cfg))
        if max_steer is not None:
            self.cfg.max_steer = max_steer
        if max_steer_rate is not None:
            self.cfg.max_steer_rate = max_steer_rate
        self._ps = self._pk = None
        self.v0 = 0.0

    def reset(self, path, v: float) -> None:
        self.c.lib.swerve_cpc_reset(ctypes.byref(self.state))
        self.v0 = float(v)
        self.set_path(path)
        self.r_ref = 0.0
        self.kappa_ref = 0.0


    def prime(self, delta: float, v: float | None = None) -> None:
        """``swerve_cpc_prime`` at speed ``v`` (default: the speed of the last reset)."""
        v = self.v0 if v is None else v
        if not self.c.lib.swerve_cpc_prime(ctypes.byref(self.state), delta, v, self.mu):
            raise ValueError("swerve_cpc_prime: the filter holds no steady output here")

    def step(self, m: Measurement) -> float:
        lib = self.c.lib
        v = m.v
        sq = lib.swerve_cpc_preview_s(m.s, v, self.mu)
        kappa = lib.swerve_cpc_path_curvature(self._ps, self._pk, self._n, sq)
        inp = self.inp
        inp.v, inp.mu, inp.r, inp.e_cg, inp.kappa_preview = v, self.mu, m.r, m.e_cg, kappa
        d = lib.swerve_cpc_step(ctypes.byref(self.state), ctypes.byref(self.cfg),
                                ctypes.byref(inp))
        self.kappa_ref = kappa
        self.r_ref = self.state.r_ref
        return d


# ------------------------------------------------------------------- lqr-preview (swerve_lqr)
def compile_lqr(src_dir, out: Path | None = None, cc: str | None = None,
                extra: tuple[str, ...] = (), shared: bool = True) -> tuple[Path, str]:
    """Compile ``swerve_lqr.c`` of ``src_dir`` like :func:`compile_c` does the CPC's."""
    from swerve.export.c_lqr import LQR_SOURCE

    src_dir = Path(src_dir)
    if out is None:
        out = src_dir / ("libswerve_lqr.so" if shared else "swerve_lqr.o")
    return compile_source(src_dir, LQR_SOURCE, out, cc=cc, extra=extra, shared=shared)


class CLQR:
    """The generated LQ preview library through ctypes: its structs and functions."""

    def __init__(self, lib_path, src_dir) -> None:
        from swerve.export.c_lqr import LQR_HEADER

        text = (Path(src_dir) / LQR_HEADER).read_text()

        def define(name: str) -> int:
            m = re.search(rf"^#define {re.escape(name)} (\d+)\b", text, re.MULTILINE)
            if m is None:
                raise SwerveError(f"{LQR_HEADER} defines no {name}")
            return int(m.group(1))

        self.nx, self.n_h = define("SWERVE_LQR_NX"), define("SWERVE_LQR_N_H")
        d, b = ctypes.c_double, ctypes.c_bool
        self.Gains = _struct("swerve_lqr_gains", [("K", d * self.nx), ("h", d * self.n_h),
                                                  ("row", d * self.nx), ("gam", d)])
        self.Config = _struct("swerve_lqr_config", [("max_steer", d), ("max_steer_rate", d)])
        self.Input = _struct("swerve_lqr_input", [
            *((n, d) for n in ("v", "v_y", "r", "dpsi", "e_cg", "delta", "mu")),
            ("kappa", d * self.n_h)])
        self.State = _struct("swerve_lqr_state", [
            ("g", self.Gains), ("v_gains", d), ("mu_gains", d), ("x", d * self.nx),
            ("dd", d), ("prev", d), ("u_preview", d), ("u_raw", d), ("limited", b),
            ("fault", b)])
        self.lib = lib = ctypes.CDLL(str(lib_path))
        P = ctypes.POINTER
        sig = {
            "swerve_lqr_init": (None, [P(self.State), P(self.Config), d, d]),
            "swerve_lqr_reset": (b, [P(self.State), d, d]),
            "swerve_lqr_prime": (b, [P(self.State), d]),
            "swerve_lqr_step": (d, [P(self.State), P(self.Config), P(self.Input)]),
            "swerve_lqr_preview_read": (None, [P(d), P(d), ctypes.c_size_t, d, d, P(d)]),
            "swerve_lqr_schedule": (None, [d, d, P(self.Gains)]),
        }
        for name, (res, args) in sig.items():
            f = getattr(lib, name)
            f.restype, f.argtypes = res, args

    def schedule(self, v: float, mu: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """``swerve_lqr_schedule``: (K, h, row, gam)."""
        g = self.Gains()
        self.lib.swerve_lqr_schedule(v, mu, ctypes.byref(g))
        return np.array(g.K), np.array(g.h), np.array(g.row), g.gam

    def preview_read(self, s: np.ndarray, kappa: np.ndarray, s_cg: float, v: float
                     ) -> np.ndarray:
        """``swerve_lqr_preview_read`` on float64 arrays: the n_h curvature samples."""
        s = np.ascontiguousarray(s, dtype=np.float64)
        kappa = np.ascontiguousarray(kappa, dtype=np.float64)
        out = (ctypes.c_double * self.n_h)()
        P = ctypes.POINTER(ctypes.c_double)
        self.lib.swerve_lqr_preview_read(s.ctypes.data_as(P), kappa.ctypes.data_as(P),
                                         min(len(s), len(kappa)), s_cg, v, out)
        return np.array(out)


class CLQRController(_CPathController):
    """The generated C LQ preview tracker flown as a swerve tracker: ``step`` fills the input's
    preview window with ``swerve_lqr_preview_read`` on the path, then ``swerve_lqr_step``.
    ``reset(path, v)`` starts a run with the gains read at ``v0`` (None: at ``v``)."""

    name = "lqr-preview-c"

    def __init__(self, clqr: CLQR, mu: float, v0: float | None = None,
                 max_steer: float | None = None, max_steer_rate: float | None = None,
                 dt: float = 0.01) -> None:
        super().__init__(dt)
        self.c = clqr
        self.mu = float(mu)
        self.v0 = v0
        self.state = clqr.State()
        self.cfg = clqr.Config()
        self.inp = clqr.Input()
        v_init = 0.0 if v0 is None else v0
        clqr.lib.swerve_lqr_init(ctypes.byref(self.state), ctypes.byref(self.cfg), v_init,
                                 self.mu)
        if max_steer is not None:
            self.cfg.max_steer = max_steer
        if max_steer_rate is not None:
            self.cfg.max_steer_rate = max_steer_rate
        self._kappa = ctypes.cast(self.inp.kappa, self._P)

    def reset(self, path, v: float) -> None:
        self.c.lib.swerve_lqr_reset(ctypes.byref(self.state),
                                    float(v) if self.v0 is None else self.v0, self.mu)
        self.set_path(path)
        self.r_ref = 0.0
        self.kappa_ref = 0.0


    def prime(self, delta: float) -> None:
        """``swerve_lqr_prime``: steady cornering at the command ``delta``."""
        if not self.c.lib.swerve_lqr_prime(ctypes.byref(self.state), delta):
            raise ValueError("swerve_lqr_prime: the command is not finite")

    def step(self, m: Measurement) -> float:
        lib = self.c.lib
        inp = self.inp
        lib.swerve_lqr_preview_read(self._ps, self._pk, self._n, m.s, m.v, self._kappa)
        inp.v, inp.v_y, inp.r, inp.dpsi = m.v, m.v_y, m.r, m.dpsi
        inp.e_cg, inp.delta, inp.mu = m.e_cg, m.delta, self.mu
        d = lib.swerve_lqr_step(ctypes.byref(self.state), ctypes.byref(self.cfg),
                                ctypes.byref(inp))
        vf = m.v if m.v > V_FLOOR else V_FLOOR  # as the Python tracker logs it
        self.kappa_ref = m.kappa
        self.r_ref = vf * m.kappa
        return d


__all__ = ["CFLAGS", "CCPC", "CLQR", "CCPCController", "CLQRController", "compile_c",
           "compile_lqr", "compile_source", "find_cc", "header_define"]
