"""Designs kept once made: in this process, and across processes in ``$SWERVE_DESIGN_CACHE``.

A design (``design_cpc``: ~1-3 s) is a pure function of its inputs and immutable, so every run,
sweep point, validation row and campaign worker at one speed and friction can share it. In a
process the last MAX_KEPT are kept; with the environment variable ``SWERVE_DESIGN_CACHE`` set
to a folder they are also pickled there, named by a hash of the inputs and of the design code
itself (every module of ``swerve/control/design`` and ``swerve/vehicle`` and
``swerve/units.py``, see CODE_PATHS: a changed design method never reads a stale design),
written atomically so that parallel processes can share the folder (the test suite's workers
do).
"""

from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
from collections.abc import Callable
from pathlib import Path

ENV = "SWERVE_DESIGN_CACHE"
"""Environment variable naming the folder designs are shared in (unset: this process only)."""
MAX_KEPT = 256
"""Designs one process keeps in memory."""

_MEMORY: dict[tuple, object] = {}
_CODE: str | None = None

CODE_PATHS = ("control/design", "vehicle", "units.py")
"""The sources a design depends on, under ``swerve/``: every ``*.py`` in these folders
(subfolders too: each design-step module counts, yaw_loop, preview, lateral_loop, cpc_design,
...) and these files."""


def _code_files(root: Path) -> list[Path]:
    """The design's source files under ``root`` (``.../swerve``), in a fixed order."""
    files: list[Path] = []
    for name in CODE_PATHS:
        p = root / name
        if p.is_dir():
            files.extend(sorted(p.rglob("*.py")))
        elif p.is_file():
            files.append(p)
    return files


def code_digest(root: Path) -> str:
    """Hash of the design's sources under ``root`` (``.../swerve``): their paths and bytes."""
    h = hashlib.sha256()
    for f in _code_files(root):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _code_hash() -> str:
    """Hash of the sources a design depends on (this installation's, computed once)."""
    global _CODE
    if _CODE is None:
        _CODE = code_digest(Path(__file__).resolve().parents[2])  # .../swerve
    return _CODE


def cached(kind: str, key: tuple, compute: Callable[[], object]):
    """``compute()`` for ``key`` once: from memory, from ``$SWERVE_DESIGN_CACHE``, or made."""
    mkey = (kind, key)
    if mkey in _MEMORY:
        return _MEMORY[mkey]
    folder = os.environ.get(ENV)
    path = None
    out = None
    if folder:
        digest = hashlib.sha256(repr((kind, key, _code_hash())).encode()).hexdigest()[:32]
        path = Path(folder) / f"{kind}-{digest}.pkl"
        try:
            with open(path, "rb") as f:
                out = pickle.load(f)
        except (OSError, pickle.UnpicklingError, EOFError):
            out = None
    if out is None:
        out = compute()
        if path is not None:
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
                with os.fdopen(fd, "wb") as f:
                    pickle.dump(out, f)
                os.replace(tmp, path)
            except OSError:
                pass  # an unwritable folder only costs the sharing
    if len(_MEMORY) >= MAX_KEPT:
        _MEMORY.pop(next(iter(_MEMORY)))  # the oldest
    _MEMORY[mkey] = out
    return out


__all__ = ["CODE_PATHS", "ENV", "MAX_KEPT", "cached", "code_digest"]
