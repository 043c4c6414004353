"""Scenario names as file names: a name from someone else's file never leaves the output folder.

:func:`safe_name` turns a ``[scenario] name`` into one safe path component (the CLI writes to
``out/<safe_name>``); :func:`plain_name_problem` is the check :class:`ScenarioMeta` applies.
"""

from __future__ import annotations

import re
import unicodedata

from swerve.errors import ScenarioError

MAX_NAME_CHARS = 100
"""Longest file name :func:`safe_name` returns."""
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def safe_name(name: str) -> str:
    """``name`` as one file-name component of [A-Za-z0-9._-] (ScenarioError if none is left)."""
    if not isinstance(name, str):
        raise ScenarioError(f"scenario.name: must be a string (got {type(name).__name__})")
    out = _UNSAFE.sub("_", name).lstrip("._")[:MAX_NAME_CHARS]
    if not out:
        raise ScenarioError(f"scenario.name: has no characters usable in a file name "
                            f"(letters, digits, '.', '_', '-'; got {_short(name)})")
    return out


def plain_name_problem(name: str) -> str | None:
    """Why ``name`` is not a plain scenario name (a path, control characters), or None."""
    if name in (".", "..") or "/" in name or "\\" in name:
        return "must be a plain name, not a path"
    if any(unicodedata.category(c) == "Cc" for c in name):  # NUL, newline, tab, ESC, ...
        return "must be a plain name, without control characters"
    return None


def _short(name: str, n: int = 60) -> str:
    r = repr(name)
    return r if len(r) <= n else r[: n - 3] + "..."
