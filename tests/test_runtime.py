"""One BLAS thread in a process that designs or runs (swerve.runtime)."""

import json
import os
import subprocess
import sys

PROBE = """
import json, sys
from threadpoolctl import threadpool_info
import numpy  # loads OpenBLAS
before = max(i["num_threads"] for i in threadpool_info())
{call}
after = max(i["num_threads"] for i in threadpool_info())
print(json.dumps([before, after]))
"""


def _threads(call: str, **env) -> list[int]:
    out = subprocess.run([sys.executable, "-c", PROBE.format(call=call)], check=True,
                         capture_output=True, text=True, env={**os.environ, **env})
    return json.loads(out.stdout)


def test_a_design_leaves_one_blas_thread():
    before, after = _threads("from swerve.control.design import design_cpc\n"
                             "from swerve.vehicle.params import get_preset\n"
                             "design_cpc(get_preset('compact-sedan'), v=20.0, mu=0.9)",
                             SWERVE_DESIGN_CACHE=os.environ.get("SWERVE_DESIGN_CACHE", ""))
    assert after == 1, (before, after)


def test_the_limit_is_kept_off_on_request():
    call = "from swerve.runtime import single_threaded_blas\nsingle_threaded_blas()"
    assert _threads(call)[1] == 1
    before, after = _threads(call, SWERVE_KEEP_BLAS_THREADS="1")
    assert after == before
