"""The built-in scenarios: TOML files shipped in the package, copyable by users."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from swerve.errors import ScenarioError
from swerve.scenarios.schema import Scenario


def _dir():
    return resources.files("swerve.scenarios") / "builtin"


def builtin_names() -> list[str]:
    """Names of the built-in scenarios."""
    return sorted(p.name[:-5] for p in _dir().iterdir() if p.name.endswith(".toml"))


def builtin_file(name: str) -> Path:
    """Path of a built-in scenario's TOML file."""
    f = _dir() / f"{name}.toml"
    if not f.is_file():
        raise ScenarioError(
            f"unknown scenario {name!r}: not a file and not a built-in "
            f"({', '.join(builtin_names())})")
    return Path(str(f))


def describe(name: str) -> str:
    """The one-line description of a built-in."""
    data = tomllib.loads(builtin_file(name).read_text())
    return data.get("scenario", {}).get("description", "")


def load(name_or_file: str | Path) -> Scenario:
    """A scenario from a TOML file or a built-in name."""
    p = Path(name_or_file)
    if p.suffix == ".toml" or p.exists():
        return Scenario.from_toml(p)
    return Scenario.from_toml(builtin_file(str(name_or_file)))


def load_case(name_or_file: str | Path, **options):
    """The run case (:class:`swerve.scenarios.case.Case`) of a TOML file, a built-in name or a
    CommonRoad XML file; ``options`` (XML only): see
    :func:`swerve.scenarios.commonroad_import.case_from_commonroad`."""
    from swerve.scenarios.case import case_from_scenario

    if Path(name_or_file).suffix.lower() == ".xml":
        from swerve.scenarios.commonroad_import import load_commonroad

        return load_commonroad(name_or_file, **options)
    if options:
        raise ScenarioError(f"{next(iter(options))}: only for a CommonRoad scenario (.xml)")
    return case_from_scenario(load(name_or_file))
