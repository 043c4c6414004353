"""Designs are made once: in a process, and across processes through $SWERVE_DESIGN_CACHE."""

import pickle

import swerve.control.design.cache as C
from swerve.control.design import design_cpc
from swerve.vehicle import COMPACT_SEDAN, ActuatorParams


def test_a_design_is_made_once_and_shared_through_the_folder(tmp_path, monkeypatch):
    monkeypatch.setenv(C.ENV, str(tmp_path))
    calls = []

    def make():
        calls.append(1)
        return {"gain": 1.5}

    key = ("k", 1.0)
    assert C.cached("test", key, make) == {"gain": 1.5}
    (f,) = tmp_path.glob("test-*.pkl")
    assert pickle.loads(f.read_bytes()) == {"gain": 1.5}
    monkeypatch.setattr(C, "_MEMORY", {})  # another process: only the folder is shared
    assert C.cached("test", key, make) == {"gain": 1.5} and len(calls) == 1
    monkeypatch.setattr(C, "_MEMORY", {})
    monkeypatch.setattr(C, "_CODE", "another version of the design code")
    C.cached("test", key, make)
    assert len(calls) == 2 and len(list(tmp_path.glob("test-*.pkl"))) == 2


def test_design_cpc_returns_the_kept_design_bit_identical(tmp_path, monkeypatch):
    monkeypatch.setenv(C.ENV, str(tmp_path))
    monkeypatch.setattr(C, "_MEMORY", {})
    a = design_cpc(COMPACT_SEDAN, ActuatorParams(), 21.0, 0.7)
    assert design_cpc(COMPACT_SEDAN, ActuatorParams(), 21.0, 0.7) is a
    monkeypatch.setattr(C, "_MEMORY", {})
    b = design_cpc(COMPACT_SEDAN, ActuatorParams(), 21.0, 0.7)
    assert b is not a and b.to_dict() == a.to_dict() and b.T_min == a.T_min


def test_every_design_module_is_in_the_code_hash(tmp_path):
    """The disk cache's key covers each design-step module: a change in any one invalidates it."""
    from pathlib import Path

    root = Path(C.__file__).resolve().parents[2]
    hashed = set(C._code_files(root))
    design = root / "control" / "design"
    for name in ("yaw_loop", "preview", "lateral_loop", "cpc_design", "inputs", "loops",
                 "frequency", "specs", "sensitivity"):
        assert design / f"{name}.py" in hashed
    assert set(design.glob("*.py")) <= hashed and root / "units.py" in hashed
    fake = tmp_path / "swerve"
    for f in hashed:
        dst = fake / f.relative_to(root)
        dst.parent.mkdir(parents=True, exist_ok=True)
        dst.write_bytes(f.read_bytes())
    d0 = C.code_digest(fake)
    assert d0 == C.code_digest(root)
    for name in ("yaw_loop", "preview", "lateral_loop", "cpc_design"):
        f = fake / "control" / "design" / f"{name}.py"
        text = f.read_bytes()
        f.write_bytes(text + b"\n# changed\n")
        assert C.code_digest(fake) != d0, name
        f.write_bytes(text)
    assert C.code_digest(fake) == d0
