"""Designs kept once made: in this process, and across processes in ``$SWERVE_DESIGN_CACHE``.

A design (``design_cpc``: ~1-3 s) is a pure function of its inputs and immutable, so every run,
sweep point, validation row and campaign worker at one speed and friction can share it. In a
process the last MAX_KEPT are kept; with the environment variable ``SWERVE_DESIGN_CACHE`` set
to a folder they are also pickled there, named by a hash of the inputs and of the design code
itself (``swerve/control/design`` and ``swerve/vehicle``: a changed design method never reads a
stale design), written atomically so that parallel processes can share the folder (the test
suite's workers do).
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


def _code_hash() -> str:
    """Hash of the sources a design depends on."""
    global _CODE
    if _CODE is None:
        root = Path(__file__).resolve().parents[2]  # .../swerve
        h = hashlib.sha256()
        for folder in ("control/design", "vehicle"):
            for f in sorted((root / folder).glob("*.py")):
                h.update(f.name.encode())
                h.update(f.read_bytes())
        _CODE = h.hexdigest()[:16]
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


__all__ = ["ENV", "MAX_KEPT", "cached"]
