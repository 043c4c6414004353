"""One point of a sweep or a campaign: its case (the scenario with the point's speed, gap,
friction and first-obstacle changes), its CPC design, its closed-loop run and its row.

How a point is made from the scenario:
- TOML scenario or built-in: ``ego.speed_kmh``, ``road.friction`` and the *first* obstacle's
  ``x_m`` (the gap from the ego front bumper to its rear) are replaced; every other obstacle
  and key stays, but ``[planner] min_period_s``: a point's T_min is its own design's (its
  speed and friction), unless ``keep_min_period``. The run of ``swerve run FILE.toml
  --until-passed --speed-kmh V --gap-m X --mu MU [--keep-min-period]``
  (:func:`scenario_point_case`).
- CommonRoad XML: the file's own obstacles are left out and a static 4.5 m x 1.8 m box is
  injected in the ego lane at the gap, at the given speed and friction: the run of ``swerve run
  FILE.xml --speed-kmh V --mu MU --no-file-obstacles --obstacle-at-m X --until-passed``
  (:func:`passing_case`: the road limits are those of the stretch it drives); beyond the
  mapped road the road keeps its last cross-section (the importer's rule). A point the
  planner cannot represent (an intersection or a bend on the stretch it drives) is
  ``refused``, with the importer's reason.
- Either way the run ends ``PASS_SETTLE_S`` (2 s) after the ego rear has passed the (first)
  obstacle's front (``ended_by = passed``), at the latest when it would have at the initial
  speeds plus ``SETTLE_S`` (at least the TOML's own duration): a run that ended before the
  obstacle would pass for avoided.

This module sits below both engines' front ends (:mod:`swerve.experiments.sweep`,
:mod:`swerve.experiments.campaign`): they share its points, rows and value parsing.
"""

from __future__ import annotations

import dataclasses
import functools
import math

from swerve.errors import ScenarioError, SwerveError, check_range
from swerve.experiments.campaign_store import point_key
from swerve.units import kmh_to_mps, mps_to_kmh

SETTLE_S = 2.0
"""Driving time [s] a TOML point keeps after the ego rear has passed the obstacle's front."""
OUTCOMES = ("avoided", "braked", "collision", "lost_control", "no_threat", "plant_error",
            "refused")
ROW_KEYS = ("speed_kmh", "gap_m", "mu", "outcome", "verdict", "side", "ttc_s",
            "last_point_to_steer_m", "last_point_to_brake_m", "max_tracking_error_m",
            "min_clearance_m", "peak_lateral_accel_g", "road_departure_m", "first_contact_s",
            "impact_speed_mps", "T_min_s", "replans", "peak_steer_rate_radps", "steer_limited_s",
            "obstacles_not_passed", "ended_by", "message")
"""Columns of ``sweep.csv`` and keys of each ``rows`` entry of ``sweep.json`` (a campaign's rows
carry them too)."""
MAX_VALUES = 100_000
"""Values an axis spec (``START:STOP:STEP``) may make."""
XML_VEHICLE = "compact-sedan"
"""The vehicle preset of a CommonRoad point (the importer's default)."""
MIN_CLOSING_MPS = 0.5
"""Below this closing speed [m/s] on the first obstacle a point keeps the scenario's duration."""


def parse_values(spec: str, name: str, lo: float, hi: float, *, lo_open: bool = False) -> tuple:
    """Values from ``"a:b:step"`` (a to b inclusive) or ``"x,y,z"``; errors name the option."""
    text = str(spec).strip()
    try:
        parts = [float(p) for p in text.split(":")] if ":" in text else None
        values = None if parts else [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        parts = values = None
    if (parts is None and values is None) or (parts is not None and len(parts) != 3):
        raise ScenarioError(f"{name}: {spec!r} is neither START:STOP:STEP nor a comma-separated "
                            f"list of numbers")
    if parts is not None:
        a, b, step = parts
        if not (math.isfinite(step) and step > 0.0 and math.isfinite(a) and math.isfinite(b)
                and b >= a):
            raise ScenarioError(f"{name}: {spec!r} needs start <= stop and a step > 0")
        n = int(math.floor((b - a) / step + 1e-9)) + 1
        if n > MAX_VALUES:
            raise ScenarioError(f"{name}: {spec!r} makes {n} values (at most {MAX_VALUES})")
        values = [a + i * step for i in range(n)]
    if not values:
        raise ScenarioError(f"{name}: no values in {spec!r}")
    for x in values:
        check_range(name, x, lo, hi, lo_open=lo_open, err=ScenarioError)
    return tuple(sorted(set(round(x, 9) for x in values)))


def _is_xml(source: str) -> bool:
    return str(source).lower().endswith(".xml")


def check_source(source: str) -> str:
    """The scenario's name; ScenarioError if it cannot be swept (checked before any work)."""
    if _is_xml(source):
        from pathlib import Path

        if not Path(source).is_file():
            raise ScenarioError(f"scenario: {source} is not a file")
        return Path(source).stem
    from swerve.scenarios.builtin import load

    return load(source).scenario.name


def default_mu(source: str) -> float:
    """The scenario's own friction (a CommonRoad file's: from its underground, else 0.9)."""
    if _is_xml(source):
        from swerve.scenarios.commonroad_import import _friction, read_commonroad

        return _friction(read_commonroad(source)[0], None)
    from swerve.scenarios.builtin import load

    return load(source).road.friction


def run_duration(gap_m: float, obstacle_length_m: float, obstacle_speed_mps: float, v: float,
              ego_length_m: float, at_least: float = 0.0) -> float:
    """Until the ego rear has passed the obstacle's front (at the initial speeds), then
    SETTLE_S; at least ``at_least``, at most 600 s. An obstacle the ego car does not close on
    (by MIN_CLOSING_MPS) is never passed: ``at_least`` (or the TOML default 6 s) then."""
    closing = v - obstacle_speed_mps
    if closing < MIN_CLOSING_MPS:
        return at_least or 6.0
    t_pass = (gap_m + obstacle_length_m + ego_length_m) / closing
    return min(max(at_least, t_pass + SETTLE_S), 600.0)


def passing_case(source: str, obstacles, *, speed_kmh: float | None = None,
                 vehicle: str = XML_VEHICLE, **options):
    """The case of a CommonRoad file with injected ``obstacles`` that ends ``SETTLE_S`` after
    the ego rear has passed the first of them (at the initial speed, :func:`run_duration`), on
    that duration's stretch of road: a sweep point's run, and ``swerve run --until-passed``'s
    (``options``: :func:`swerve.scenarios.commonroad_import.case_from_commonroad`'s)."""
    from swerve.scenarios.commonroad_import import load_commonroad
    from swerve.vehicle.params import get_preset

    if speed_kmh is None:  # the planning problem's speed, from the shortest stretch
        speed_kmh = load_commonroad(source, obstacles=obstacles, vehicle=vehicle,
                                    duration_s=0.1, **options).scenario.ego.speed_kmh
    first = obstacles[0]
    duration = run_duration(first.at_m, first.length_m, 0.0, kmh_to_mps(speed_kmh),
                            get_preset(vehicle).length)
    case = load_commonroad(source, speed_kmh=speed_kmh, obstacles=obstacles, vehicle=vehicle,
                           duration_s=duration, **options)
    first_id = next(o["track"] for o in case.summary_extra["commonroad"]["obstacles"]
                    if o["kind"] == "injected")
    return dataclasses.replace(case, stop_when_passed=first_id)


def point_case(source: str, speed_kmh: float, gap_m: float, mu: float, *,
               keep_min_period: bool = False):
    """The :class:`~swerve.scenarios.case.Case` of one grid point (see the module docstring);
    a TOML ``[planner] min_period_s`` is dropped (the point's own design gives T_min) unless
    ``keep_min_period``."""
    point = f"@{speed_kmh:g}kmh+{gap_m:g}m,mu{mu:g}"
    v = kmh_to_mps(speed_kmh)
    if _is_xml(source):
        from pathlib import Path

        from swerve.scenarios.commonroad_import import InjectedObstacle

        return passing_case(source, (InjectedObstacle(gap_m),), speed_kmh=speed_kmh,
                            friction=mu, file_obstacles=False, name=Path(source).stem + point)
    from swerve.experiments.run import case_from_scenario
    from swerve.scenarios.schema import Scenario

    sc = _scenario(source)  # parsed once (immutable), each point a copy of its tables
    name = sc.scenario.name + point
    d = sc.to_dict()
    d["ego"]["speed_kmh"] = speed_kmh
    d["road"]["friction"] = mu
    if not keep_min_period:  # the point's own speed and friction give its own T_min
        d["planner"]["min_period_s"] = None
    first = d["obstacle"][0]
    first["x_m"] = gap_m
    v_obs = kmh_to_mps(first["speed_kmh"])
    d["scenario"]["duration_s"] = run_duration(gap_m, first["length_m"], v_obs,
                                            v, sc.vehicle.params().length,
                                            at_least=d["scenario"]["duration_s"])
    d["scenario"]["name"] = name
    case = case_from_scenario(Scenario.from_dict(d, name))
    return dataclasses.replace(case, stop_when_passed=case.tracks[0].id)


def scenario_point_case(source: str, speed_kmh: float | None = None, gap_m: float | None = None,
                        mu: float | None = None, *, keep_min_period: bool = False):
    """:func:`point_case` with the scenario's own speed, first gap and friction where one is
    not given: ``swerve run SCENARIO --until-passed [--speed-kmh V] [--gap-m X] [--mu MU]``,
    the run of that sweep point."""
    v0, mu0, gap0 = _base(source)
    return point_case(source, v0 if speed_kmh is None else speed_kmh,
                      gap0 if gap_m is None else gap_m, mu0 if mu is None else mu,
                      keep_min_period=keep_min_period)


def _row(speed_kmh: float, gap_m: float, mu: float, summary: dict | None,
         message: str = "") -> dict:
    row = dict.fromkeys(ROW_KEYS)
    row.update(speed_kmh=speed_kmh, gap_m=gap_m, mu=mu, message=message)
    if summary is None:
        row["outcome"] = "refused"
        return row
    for k in ROW_KEYS[3:-1]:
        x = summary.get(k)
        row[k] = None if isinstance(x, float) and not math.isfinite(x) else x
    row["obstacles_not_passed"] = len(summary.get("obstacles_not_passed") or ())
    if summary.get("plant_error"):
        row["message"] = str(summary["plant_error"])
    return row


def _design_key(source: str, point: dict) -> tuple:
    """What a point's design depends on: the speed and the friction designed for."""
    v = point["speed_kmh"] if "speed_kmh" in point else _base(source)[0]
    mu = point.get("design_mu", point.get("mu"))
    mu = _base(source)[1] if mu is None else mu
    return (round(float(v), 9), round(float(mu), 9))


def _speed_gap_mu(source: str, point: dict) -> tuple[float, float, float]:
    """A point's speed [km/h], gap [m] and friction: its axes', else the scenario's (which
    is loaded only then: a CommonRoad file refused as it stands may have points that are
    not)."""
    names = ("speed_kmh", "gap_m", "mu")
    if all(k in point for k in names):
        return tuple(float(point[k]) for k in names)
    v0, mu0, gap0 = _base(source)
    return (float(point.get("speed_kmh", v0)), float(point.get("gap_m", gap0)),
            float(point.get("mu", mu0)))


@functools.lru_cache(maxsize=64)
def _base(source: str) -> tuple[float, float, float]:
    """(speed_kmh, friction, first obstacle gap) of the scenario as it stands."""
    if source.lower().endswith(".xml"):
        from swerve.scenarios.commonroad_import import load_commonroad

        case = load_commonroad(source)
        return (mps_to_kmh(case.v0), case.scenario.road.friction, 40.0)
    from swerve.scenarios.builtin import load

    sc = load(source)
    gap = sc.obstacle[0].x_m if sc.obstacle else 40.0
    return (sc.ego.speed_kmh, sc.road.friction, gap)


def design_for(source: str, key: tuple, *, plant: str | None = None,
               controller: str | None = None, keep_min_period: bool = False):
    """The CPC design of a design point (speed [km/h], friction designed for). With ``plant``
    it also makes, in this process, what every run of the point derives from its design: the
    tracker's own design (``controller``, None: the scenario's) and its validated ceiling on
    that plant (as :func:`swerve.experiments.run.run_case` asks for them): the design phase of
    a campaign, so a worker's chunks find them made."""
    design = _cpc_design(source, key)
    if plant is not None:
        try:
            _derived(source, design, plant, controller, keep_min_period)
        except Exception:  # noqa: BLE001  (made ahead only: a point's own run makes them
            pass  # again and reports a failure as its row, as it always did)
    return design


def _derived(source: str, design, plant: str, controller: str | None,
             keep_min_period: bool) -> None:
    """Make (and keep, in their caches) the tracker design and the ceiling of a design."""
    from swerve.control.trackers import DEFAULT_TRACKER, MODELLED, tracker_design
    from swerve.sim.ceiling import validated_ceiling

    planner, tracker, _ = scenario_tables(source)
    name = controller or tracker or DEFAULT_TRACKER
    td = tracker_design(name, design)
    if planner.error_aware and name in MODELLED:
        T_min = planner.min_period_s if keep_min_period else None
        validated_ceiling(td, plant, T_min or td.T_min)


def scenario_tables(source: str) -> tuple:
    """(``[planner]`` table, ``[controller] name``, ``[plant] model``) of a point's scenario;
    a CommonRoad file's are the importer's (the file is not read)."""
    if _is_xml(source):
        from swerve.scenarios.schema import PlannerTable, PlantTable

        return PlannerTable(), None, PlantTable().model
    sc = _scenario(source)
    return sc.planner, sc.controller.name, sc.plant.model


def _cpc_design(source: str, key: tuple):
    """The CPC design of a design point."""
    from swerve.control.design import design_cpc
    from swerve.vehicle.actuator import ActuatorParams

    if _is_xml(source):  # a CommonRoad point's car: the importer's (the file is not needed)
        from swerve.scenarios.schema import ActuatorTable, VehicleTable

        vehicle, table = VehicleTable(preset=XML_VEHICLE).params(), ActuatorTable()
    else:
        sc = _scenario(source)
        vehicle, table = sc.vehicle.params(), sc.actuator
    act = ActuatorParams(table.natural_freq_hz, table.damping, table.delay_s)
    return design_cpc(vehicle, act, v=kmh_to_mps(key[0]), mu=key[1])


@functools.lru_cache(maxsize=64)
def _scenario(source: str):
    if source.lower().endswith(".xml"):
        from swerve.scenarios.commonroad_import import load_commonroad

        return load_commonroad(source).scenario
    from swerve.scenarios.builtin import load

    return load(source)


def _case(source: str, point: dict, keep_min_period: bool = False):
    """The case of a campaign point: :func:`point_case`, then its first obstacle's axes."""
    v, gap, mu = _speed_gap_mu(source, point)
    case = point_case(source, v, gap, mu, keep_min_period=keep_min_period)
    lat = point.get("obstacle_lateral_speed_mps")
    delay = point.get("detection_delay_s")
    overlap = point.get("overlap")
    if lat is None and delay is None and overlap is None:
        return case
    from swerve.experiments.run import case_from_scenario
    from swerve.scenarios.schema import Scenario

    d = case.scenario.to_dict()
    first = d["obstacle"][0]
    if lat is not None:
        first["lateral_speed_mps"] = float(lat)
    if overlap is not None:  # offset from the ego centre line, a fraction of the ego's width
        width = case.scenario.vehicle.params().width
        first["y_m"] = d["ego"]["lateral_offset_m"] + float(overlap) * width
    if delay is not None:
        first["detected_at_s"] = first["detected_at_s"] + float(delay)
        d["scenario"]["duration_s"] = min(d["scenario"]["duration_s"] + float(delay), 600.0)
    new = case_from_scenario(Scenario.from_dict(d, case.scenario.scenario.name))
    return dataclasses.replace(new, stop_when_passed=new.tracks[0].id)


def run_point(source: str, point: dict, design, plant: str | None, oracles: bool,
              planner_impl: str = "python", *, keep_min_period: bool = False,
              controller: str | None = None) -> dict:
    """One closed-loop point, judged like ``swerve run``: its row (the axes' values, the
    ``swerve sweep`` row columns, ``point_key``). ``keep_min_period``: a TOML scenario's
    ``[planner] min_period_s`` kept (:func:`point_case`); ``controller``: the tracker (None:
    the scenario's)."""
    from swerve.experiments.run import run_case
    from swerve.sim.perturb import Perturbation
    from swerve.vehicle.actuator import ActuatorParams

    v, gap, mu = _speed_gap_mu(source, point)
    try:
        case = _case(source, point, keep_min_period)
        if controller is not None:
            case = case.with_controller(controller)
        sc = case.scenario
        act = None
        if "actuator_delay_s" in point or "actuator_hz" in point:
            act = ActuatorParams(point.get("actuator_hz", sc.actuator.natural_freq_hz),
                                 sc.actuator.damping,
                                 point.get("actuator_delay_s", sc.actuator.delay_s))
        pert = Perturbation(actuator=act, stiffness_scale=point.get("stiffness_scale", 1.0),
                            gyro_bias=point.get("gyro_bias_radps", 0.0),
                            position_noise=point.get("position_noise_m", 0.0),
                            track_dropout=point.get("track_dropout", 0.0),
                            track_jitter=point.get("track_jitter_m", 0.0),
                            seed=int(point.get("seed", 0)))
        run = run_case(case, point.get("plant", plant), oracles=oracles, design=design,
                       planner_impl=planner_impl, perturb=pert)
        row = _row(v, gap, mu, run.summary)
        o = run.summary.get("oracles") or {}
        row["oracles_agree"] = o.get("agree") if oracles else None
        # the executed impact: the largest |v_obstacle - v_ego| at a first contact
        hits = [c["relative_speed_mps"] for c in run.summary.get("collisions") or ()]
        row["contact_speed_mps"] = max(hits) if hits else None
    except SwerveError as e:  # a point that cannot be represented: a refusal is a result
        row = _row(v, gap, mu, None, str(e))
        row["oracles_agree"] = row["contact_speed_mps"] = None
    for k, x in point.items():
        row[k] = x
    row["point_key"] = point_key(point)
    return row




__all__ = ["MAX_VALUES", "OUTCOMES", "ROW_KEYS", "SETTLE_S", "XML_VEHICLE", "check_source",
           "default_mu", "design_for", "parse_values", "passing_case", "point_case", "run_duration",
           "run_point", "scenario_point_case",
           "scenario_tables"]
