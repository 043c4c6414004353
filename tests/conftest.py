"""Suite-wide setup: the workers share the designs they make (``$SWERVE_DESIGN_CACHE``, a
fresh folder per session, so that no design from another version of the code is read)."""

import os
import shutil
import tempfile

from swerve.control.design.cache import ENV


def pytest_configure(config):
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
