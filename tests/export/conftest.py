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
