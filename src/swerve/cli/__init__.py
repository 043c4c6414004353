"""The ``swerve`` command line. km/h and degrees live here; everything below is SI.

Every ``--json`` flag prints exactly one compact JSON object on one line of stdout; progress
and logs go to stderr. Invalid input exits with code 2 and a one-line message naming the field.
The commands are registered on :data:`app` by their modules (``design``, ``run``, ``studies``,
``bench``), in the order ``swerve --help`` lists them.
"""

from __future__ import annotations

import sys

import typer

from swerve.cli import (  # noqa: F401 (registers the commands)
    bench,  # noqa: F401,I001 (registers the bench commands)
    design,
    export,  # noqa: F401 (registers the export commands)
    run,
    studies,
)
from swerve.cli.app import app
from swerve.errors import SwerveError
from swerve.runtime import single_threaded_blas


def main() -> None:
    """Entry point of the console script."""
    single_threaded_blas()  # small matrices: BLAS threads only cost (swerve.runtime)
    try:
        app()
    except SwerveError as e:  # pragma: no cover - commands catch their own
        typer.echo(f"error: {e}", err=True)
        sys.exit(2)


__all__ = ["app", "main"]
