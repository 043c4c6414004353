"""The scenario file format (TOML), validated with pydantic; unknown keys are errors.

Units are those in the key names (km/h, m, s, m/s, 1/m); :meth:`Scenario.from_toml` turns a
file into a validated :class:`Scenario` whose errors name the offending key, e.g.
``road.friction: must be > 0 and <= 1.5 (got -0.2)``. Positions are at t = 0: x along the road
from the ego front bumper, y from the ego lane's centre, left positive.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from swerve.errors import ScenarioError
from swerve.units import kmh_to_mps


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class ScenarioMeta(_Strict):
    """``[scenario]``: name and duration."""

    name: str = Field("scenario", min_length=1)
    duration_s: float = Field(6.0, gt=0.0, le=600.0)
    description: str = ""

    @field_validator("name")
    @classmethod
    def _plain_name(cls, v: str) -> str:
        from pydantic_core import PydanticCustomError

        from swerve.scenarios.names import plain_name_problem

        problem = plain_name_problem(v)
        if problem is not None:  # the message has no "Value error, " prefix
            raise PydanticCustomError("plain_name", problem)
        return v


class VehicleTable(_Strict):
    """``[vehicle]``: a preset, optionally with explicit VehicleParams fields overriding it."""

    model_config = ConfigDict(extra="allow", frozen=True, allow_inf_nan=False)
    preset: str = "compact-sedan"

    def params(self):
        """The validated :class:`swerve.vehicle.VehicleParams`."""
        from swerve.errors import ParameterError
        from swerve.vehicle.params import VehicleParams, get_preset

        try:
            base = get_preset(self.preset)
        except ParameterError as e:
            raise ScenarioError(f"vehicle.preset: {e}") from None
        extra = dict(self.model_extra or {})
        allowed = set(VehicleParams.__dataclass_fields__) - {"name"}
        unknown = sorted(set(extra) - allowed)
        if unknown:
            raise ScenarioError(
                f"vehicle.{unknown[0]}: unknown key (allowed: preset, {', '.join(sorted(allowed))})"
            )
        try:
            return base.with_(**extra) if extra else base
        except ParameterError as e:
            raise ScenarioError(str(e)) from None


class ActuatorTable(_Strict):
    """``[actuator]``: eq. (5) parameters."""

    natural_freq_hz: float = Field(4.1, gt=0.0, le=100.0)
    damping: float = Field(0.203, gt=0.0, le=10.0)
    delay_s: float = Field(0.06, ge=0.0, le=1.0)


class RoadSegment(_Strict):
    """``[[road.segment]]``: a stretch of constant curvature (left +)."""

    length_m: float = Field(gt=0.0, le=100_000.0)
    curvature_1pm: float = Field(ge=-0.2, le=0.2)


class RoadTable(_Strict):
    """``[road]``: friction, roadway edges (lateral positions, left positive), curvature:
    ``curvature_1pm`` (constant), or ``[[road.segment]]`` (``length_m``, ``curvature_1pm``)
    from the ego front bumper at t = 0 on, joined by clothoids of ``clothoid_length_m``
    centred on each joint, the first segment's curvature also behind the car and the last's
    beyond it; giving both is an input error."""

    friction: float = Field(0.9, gt=0.0, le=1.5)
    left_limit_m: float = 5.25
    right_limit_m: float = -1.75
    curvature_1pm: float = Field(0.0, ge=-0.2, le=0.2)
    segment: list[RoadSegment] | None = Field(None, min_length=1, max_length=1000)
    clothoid_length_m: float = Field(30.0, ge=0.0, le=1000.0)

    @model_validator(mode="after")
    def _limits(self) -> RoadTable:
        if not self.left_limit_m > self.right_limit_m:
            raise ValueError("road.left_limit_m must be greater than road.right_limit_m")
        if self.segment is not None and "curvature_1pm" in self.model_fields_set:
            raise ValueError("road: give road.curvature_1pm (a constant curvature) or "
                             "[[road.segment]], not both")
        if self.segment is not None:
            for i, (a, b) in enumerate(zip(self.segment[:-1], self.segment[1:], strict=True)):
                if 0.5 * self.clothoid_length_m > min(a.length_m, b.length_m):
                    raise ValueError(
                        f"road.segment[{i}] and road.segment[{i + 1}]: road.clothoid_length_m "
                        f"({self.clothoid_length_m:g} m) is centred on their joint, so half of "
                        f"it must fit in each (lengths {a.length_m:g} and {b.length_m:g} m)")
        return self

    def curvature_knots(self) -> tuple[list[float], list[float]]:
        """(stations from the ego front bumper [m], curvatures [1/m]) of the road's
        piecewise-linear curvature (clothoids are linear in s); constant beyond the ends."""
        if self.segment is None:
            return [0.0], [self.curvature_1pm]
        s, k = [0.0], [self.segment[0].curvature_1pm]
        at = 0.0
        h = 0.5 * self.clothoid_length_m
        for a, b in zip(self.segment[:-1], self.segment[1:], strict=True):
            at += a.length_m
            s += [at - h, at + h]
            k += [a.curvature_1pm, b.curvature_1pm]
        s.append(at + self.segment[-1].length_m)
        k.append(self.segment[-1].curvature_1pm)
        return s, k


class EgoTable(_Strict):
    """``[ego]``: initial speed and lateral offset; ``steady_cornering`` (default true): on a
    road that is curved where the run starts, the car starts in steady cornering at its
    lane's curvature (plant and controller settled), false: straight wheels, no yaw rate."""

    speed_kmh: float = Field(90.0, ge=5.0, le=250.0)  # below walking pace: brake, not swerve
    lateral_offset_m: float = 0.0
    steady_cornering: bool = True


class PlannerTable(_Strict):
    """``[planner]``: safety margin, policy, optional T_min override."""

    safety_margin_m: float = Field(0.3, ge=0.0, le=5.0)
    policy: Literal["steer-first", "brake-first"] = "steer-first"
    min_period_s: float | None = Field(None, gt=0.0, le=20.0)
    # when to act: "detection" (the paper: plan when a threat is first seen) or "last-point"
    # (watch, act when the last point to brake or to steer is about to pass); None: detection
    # for a TOML scenario, last-point for a CommonRoad file
    trigger: Literal["detection", "last-point"] | None = None
    # a plan takes effect this long after the control step that asked for it, rounded up to
    # the control step (10 ms); None: one control step
    latency_ms: float | None = Field(None, ge=0.0, le=1000.0)
    # error-aware planning: widen y_safe and the road-edge margin by the tracking error the
    # CPC's closed loop predicts for each plan (swerve.planning.margin); false plans on
    # y_safe from the planned path alone, as the paper does
    error_aware: bool = True
    # a road user outside the ego car's corridor is a threat only if its predicted motion
    # enters the corridor within this [s]; see swerve.planning
    lateral_horizon_s: float = Field(4.0, gt=0.0, le=60.0)


class ControllerTable(_Strict):
    """``[controller]``: the tracker that follows the plan (None: the default,
    ``lqr-preview``)."""

    name: Literal["cpc", "lqr-preview", "cpc-ff"] | None = None


class PlantTable(_Strict):
    """``[plant]``: which plant model runs the scenario."""

    model: Literal["single-track", "commonroad-std", "commonroad-mb"] = "single-track"


class ObstacleChange(_Strict):
    """``[[obstacle.change]]``: a later change of an obstacle's motion."""

    at_s: float = Field(gt=0.0)
    speed_kmh: float | None = Field(None, ge=-250.0, le=250.0)
    lateral_speed_mps: float | None = Field(None, ge=-20.0, le=20.0)


class ObstacleTable(_Strict):
    """``[[obstacle]]``: size, position and motion at t = 0."""

    length_m: float = Field(4.5, gt=0.0, le=50.0)  # a truck and trailer, a wall
    width_m: float = Field(1.8, gt=0.0, le=50.0)  # a barrier across the whole road
    x_m: float = Field(25.0, ge=-200.0)  # < 0: alongside or behind the ego front bumper
    y_m: float = 0.0
    speed_kmh: float = Field(0.0, ge=-250.0, le=250.0)  # along the road; < 0: oncoming
    lateral_speed_mps: float = Field(0.0, ge=-20.0, le=20.0)
    detected_at_s: float = Field(0.0, ge=0.0)
    change: list[ObstacleChange] = Field(default_factory=list)

    @field_validator("change")
    @classmethod
    def _ordered(cls, v: list[ObstacleChange]) -> list[ObstacleChange]:
        times = [c.at_s for c in v]
        if times != sorted(times):
            raise ValueError("obstacle.change entries must be in increasing at_s")
        return v


class Scenario(_Strict):
    """A whole scenario file."""

    scenario: ScenarioMeta = Field(default_factory=ScenarioMeta)
    vehicle: VehicleTable = Field(default_factory=VehicleTable)
    actuator: ActuatorTable = Field(default_factory=ActuatorTable)
    road: RoadTable = Field(default_factory=RoadTable)
    ego: EgoTable = Field(default_factory=EgoTable)
    planner: PlannerTable = Field(default_factory=PlannerTable)
    controller: ControllerTable = Field(default_factory=ControllerTable)
    plant: PlantTable = Field(default_factory=PlantTable)
    obstacle: list[ObstacleTable] = Field(min_length=1)

    @model_validator(mode="after")
    def _ego_inside_road(self) -> Scenario:
        y0 = self.ego.lateral_offset_m
        if not (self.road.right_limit_m < y0 < self.road.left_limit_m):
            raise ValueError(
                f"ego.lateral_offset_m ({y0:g} m) must lie between road.right_limit_m and "
                f"road.left_limit_m"
            )
        return self

    def to_dict(self) -> dict:
        """The scenario as a dict that :meth:`from_dict` takes back (to edit and re-validate):
        a road of ``[[road.segment]]`` without the constant curvature it must not also give."""
        d = self.model_dump()
        if d["road"].get("segment") is not None:
            d["road"].pop("curvature_1pm", None)
        return d

    @classmethod
    def from_dict(cls, data: dict, source: str = "scenario") -> Scenario:
        """Validate a parsed TOML document; a ``ScenarioError`` names the first bad key."""
        try:
            sc = cls.model_validate(data)
        except ValidationError as e:
            raise ScenarioError(f"{source}: {_first_error(e)}") from None
        try:
            veh = sc.vehicle.params()
        except ScenarioError as e:
            raise ScenarioError(f"{source}: {e}") from None
        half = veh.width / 2.0
        y0 = sc.ego.lateral_offset_m
        for i, o in enumerate(sc.obstacle):  # alongside is fine, on top of the ego car is not
            if (o.x_m < 0.0 < o.x_m + o.length_m + veh.length
                    and abs(o.y_m - y0) < 0.5 * (o.width_m + veh.width)):
                raise ScenarioError(
                    f"{source}: obstacle[{i}] overlaps the ego car at t = 0 (x_m {o.x_m:g} m, "
                    f"y_m {o.y_m:g} m; the ego car spans x_m -{veh.length:g} to 0 m)")
        if not (sc.road.right_limit_m + half <= y0 <= sc.road.left_limit_m - half):
            raise ScenarioError(
                f"{source}: road limits ({sc.road.right_limit_m:g}, {sc.road.left_limit_m:g}) m "
                f"must contain the ego car (width {veh.width:g} m at ego.lateral_offset_m "
                f"{y0:g} m)"
            )
        return sc

    @classmethod
    def from_toml(cls, path: str | Path) -> Scenario:
        """Read and validate a scenario file."""
        path = Path(path)
        max_bytes = 10_000_000  # a scenario file is a few kB; this is not one
        try:
            if path.is_dir():
                raise ScenarioError(f"{path}: a directory, not a scenario file")
            if path.exists() and not path.is_file():
                raise ScenarioError(f"{path}: not a regular file (a device, FIFO or socket)")
            with path.open("rb") as fh:
                raw = fh.read(max_bytes + 1)
        except FileNotFoundError:
            raise ScenarioError(f"{path}: no such scenario file") from None
        except OSError as e:  # PermissionError, IsADirectoryError (a race), I/O errors
            raise ScenarioError(f"{path}: cannot read the scenario file "
                                f"({type(e).__name__}: {e.strerror or e})") from None
        if len(raw) > max_bytes:
            raise ScenarioError(f"{path}: not a scenario file (larger than "
                                f"{max_bytes // 1_000_000} MB)")
        if b"\x00" in raw:
            raise ScenarioError(f"{path}: not a text file (it contains NUL bytes)")
        try:
            text = raw.decode("utf-8-sig")
        except UnicodeDecodeError as e:
            raise ScenarioError(f"{path}: not a text file (not UTF-8: byte "
                                f"0x{raw[e.start]:02x} at offset {e.start})") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise ScenarioError(f"{path}: not valid TOML ({e})") from None
        return cls.from_dict(data, source=str(path))

    # SI views ---------------------------------------------------------------------------
    @property
    def v0(self) -> float:
        """Initial ego speed [m/s]."""
        return kmh_to_mps(self.ego.speed_kmh)


def _first_error(e: ValidationError) -> str:
    err = e.errors()[0]
    loc = _pretty_loc(err["loc"])
    msg = err["msg"]
    if err["type"] == "extra_forbidden":
        msg = "unknown key"
    inp = err.get("input")
    got = ""
    if err["type"] != "extra_forbidden" and not isinstance(inp, dict | list):
        if isinstance(inp, float) and math.isnan(inp):
            got = " (got nan)"
        elif inp is not None:
            got = f" (got {inp!r})"
    return f"{loc}: {msg}{got}" if loc else f"{msg}{got}"


def _pretty_loc(loc: tuple) -> str:
    parts: list[str] = []
    for p in loc:
        if isinstance(p, int):
            parts[-1] = f"{parts[-1]}[{p}]" if parts else f"[{p}]"
        else:
            parts.append(str(p))
    return ".".join(parts)
