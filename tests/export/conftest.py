"""The export tests' shared fixtures: one table of designs and one build of its C per session
(under xdist the workers take turns: the first designs and compiles, the next reads)."""

from __future__ import annotations

import contextlib
import os

import pytest

from swerve.export import build_table, write_c
from swerve.export.c_build import CCPC, compile_c, find_cc
from swerve.units import kmh_to_mps

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no turns, each worker makes its own
    fcntl = None

SPEEDS_KMH = (60.0, 90.0)
"""The table's speeds: 90 km/h designs have the R_r lead, 60 km/h ones have none."""
MUS = (0.8, 0.9)


@pytest.fixture(scope="session")
def shared_dir(tmp_path_factory):
    """This session's folder every xdist worker sees (one worker's own without xdist)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@contextlib.contextmanager
def one_at_a_time(folder):
    """The workers take turns: the first designs and compiles, the next reads its results
    (the designs from $SWERVE_DESIGN_CACHE, the code from the shared folder)."""
    if fcntl is None:
        yield
        return
    with open(folder / "swerve_cpc_c.lock", "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


@pytest.fixture(scope="session")
def table(shared_dir):
    with one_at_a_time(shared_dir):
        return build_table("compact-sedan", None, [kmh_to_mps(v) for v in SPEEDS_KMH], MUS)


@pytest.fixture(scope="session")
def c_dir(table, shared_dir):
    """The generated code, written and compiled once per session."""
    if find_cc() is None:
        pytest.skip("no C compiler (cc, gcc, clang or $CC) here: the generated C cannot be built")
    d = shared_dir / "swerve_cpc_c"
    with one_at_a_time(shared_dir):
        if not (d / "compiler.txt").exists():
            write_c(table, d)
            _, messages = compile_c(d, cc=find_cc())
            (d / "compiler.txt").write_text(messages)
    return d


@pytest.fixture(scope="session")
def built(c_dir):
    """The shared library (contract flags) and the compiler's messages."""
    return c_dir / "libswerve_cpc.so", (c_dir / "compiler.txt").read_text()


@pytest.fixture(scope="session")
def ccpc(built, c_dir):
    """The compiled controller through ctypes."""
    return CCPC(built[0], c_dir)


def _undefined_symbols(obj, lib) -> tuple[set[str], set[str]]:
    """(symbols the object file ``obj`` leaves undefined, the shared library ``lib``'s strong
    undefined dynamic symbols, version suffixes dropped), read with ``nm``."""
    import subprocess

    undefined = subprocess.run(["nm", "-u", str(obj)], capture_output=True, text=True,
                               check=True).stdout.split()
    names = {u for u in undefined if u not in ("U", "w", "v")}
    res = subprocess.run(["nm", "-D", "--undefined-only", str(lib)], capture_output=True,
                         text=True, check=True).stdout
    strong = {ln.split()[-1].split("@")[0] for ln in res.splitlines() if ln.split()[0] == "U"}
    return names, strong


def _compile_header_use(cc: str, include_dir, tu) -> list[tuple[str, object]]:
    """Syntax-check the translation unit ``tu`` (which includes a generated header) as C99
    (-pedantic) and as C++ with every warning an error: [(language, CompletedProcess)], C++
    left out where no C++ front end is installed."""
    import subprocess

    out = []
    for lang in (["-x", "c", "-std=c99", "-pedantic"], ["-x", "c++"]):
        res = subprocess.run([cc, *lang, "-Wall", "-Wextra", "-Werror", "-fsyntax-only", "-I",
                              str(include_dir), str(tu)], capture_output=True, text=True)
        if lang[1] == "c++" and "error trying to exec" in res.stderr:
            continue  # no C++ front end installed
        out.append((lang[1], res))
    return out


@pytest.fixture(scope="session")
def undefined_symbols():
    """:func:`_undefined_symbols`: what an object file and a shared library need from outside."""
    return _undefined_symbols


@pytest.fixture(scope="session")
def compile_header_use():
    """:func:`_compile_header_use`: a generated header included from C99 and from C++."""
    return _compile_header_use
