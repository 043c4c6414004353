"""How swerve runs in a process: one BLAS thread.

swerve's linear algebra is on matrices of a few to a few tens of rows (the discrete error
model, the LQ gains, the margins' closed loops), where OpenBLAS's worker threads only cost,
and badly once the cores are busy: on this project's 2-core machine with other processes
running, a 7 x 7 matrix exponential took 1.4 ms with OpenBLAS's default threads and 23 us
with one, and a campaign point about 3x longer (on idle cores both took ~36 us). So the
``swerve`` command, a design (:func:`swerve.control.design.design_cpc`) and a closed-loop run
(:func:`swerve.experiments.run.run_case`) call :func:`single_threaded_blas`: a process that
uses them runs its BLAS on one thread from then on, unless ``SWERVE_KEEP_BLAS_THREADS=1``.
"""

from __future__ import annotations

import os

KEEP_ENV = "SWERVE_KEEP_BLAS_THREADS"
_DONE = False


def single_threaded_blas() -> None:
    """Limit the process's BLAS/OpenMP pools to one thread (once; a no-op after the first call
    and under ``SWERVE_KEEP_BLAS_THREADS=1``)."""
    global _DONE
    if _DONE:
        return
    _DONE = True
    if os.environ.get(KEEP_ENV, "") == "1":
        return
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


__all__ = ["KEEP_ENV", "single_threaded_blas"]
