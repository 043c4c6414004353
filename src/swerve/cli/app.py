"""The ``swerve`` Typer app, its ``bench`` group and the helpers every command shares."""

from __future__ import annotations

import json
import sys

import typer
from rich.console import Console

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Bandwidth-aware evasive steering: plan, track, validate.")
bench_app = typer.Typer(no_args_is_help=True, help="Benchmarks (ratios against a baseline run "
                        "in the same process).")
app.add_typer(bench_app, name="bench")
err = Console(stderr=True)


def _fail(e: Exception) -> None:
    """Exit 2 with the one-line message of invalid input."""
    typer.echo(f"error: {e}", err=True)  # one line, never wrapped
    raise typer.Exit(2)


def _print_json(obj: dict) -> None:
    """One compact JSON object on one line of stdout."""
    sys.stdout.write(json.dumps(obj, separators=(",", ":"), allow_nan=False) + "\n")


def _ms(x) -> str:
    """A number to 4 significant digits, "-" for None."""
    return "-" if x is None else f"{x:.4g}"
