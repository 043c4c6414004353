"""Suite-wide setup and fixtures: the workers share the designs they make
(``$SWERVE_DESIGN_CACHE``, a fresh folder per session, so that no design from another version
of the code is read); one 90 km/h design and one ``paper-scenario-1`` run per test session
(:func:`design_90`, :func:`scenario1_run`: per worker under xdist)."""

import os
import shutil
import tempfile

import pytest

from swerve.control.design.cache import ENV
from swerve.runtime import single_threaded_blas


def pytest_configure(config):
    single_threaded_blas()  # as the swerve command runs (swerve.runtime)
    if hasattr(config, "workerinput") or os.environ.get(ENV):
        return  # a worker inherits the session's folder; a user's own folder is kept
    folder = tempfile.mkdtemp(prefix="swerve-designs-")
    os.environ[ENV] = folder
    config._swerve_design_cache = folder


def pytest_unconfigure(config):
    folder = getattr(config, "_swerve_design_cache", None)
    if folder:
        shutil.rmtree(folder, ignore_errors=True)
        os.environ.pop(ENV, None)


@pytest.fixture(scope="session")
def design_90():
    """The CPC of the compact sedan with the paper's actuator at 90 km/h on mu 0.9."""
    from swerve.control.design import design_cpc
    from swerve.units import kmh_to_mps
    from swerve.vehicle import COMPACT_SEDAN, ActuatorParams

    return design_cpc(COMPACT_SEDAN, ActuatorParams(), kmh_to_mps(90.0), 0.9)


@pytest.fixture(scope="session")
def scenario1_run():
    """``paper-scenario-1`` on its built-in plant, judged by both oracles (do not mutate)."""
    from swerve.experiments.run import run_scenario
    from swerve.scenarios.builtin import load

    return run_scenario(load("paper-scenario-1"))
