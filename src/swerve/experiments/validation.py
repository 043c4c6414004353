"""``swerve validate``: every controller on every manoeuvre and speed, on one plant.

Manoeuvres: the wide bend (0.9 g at 90 km/h on mu = 1), the 0.8 g double lane change ``dlc``
(scaled with the test speed) and the ISO 3888-1 cone course driven on a path of two closed-form
lane changes (eq. 15), each centred in the free section between two gates, with the period
Algorithm 1 would pick: as long as the section allows (section length / v) but never shorter
than the controller's T_min, and rho_max = 0.94 mu g / v^2 (the planner's margin); pass / fail
by footprint-versus-gate contact. ``iso3888-2`` is the ISO 3888-2 obstacle-avoidance course
(:func:`swerve.road.iso3888_2_course`) on the same kind of path, :func:`iso3888_2_path`. Both
ISO courses sweep the speed up until a controller touches a cone: its highest passed speed is
the result (:func:`highest_passed`). Simplified against the standards: the speed is held at the
entry speed throughout (ISO 3888-2's annex has the driver release the throttle at the entry
gate; the plants here are driven at constant speed), and the driver is a tracker on a planned
path. Same plant, actuator and control rate for everyone.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from swerve.control.trackers import DEFAULT_TRACKER
from swerve.errors import ParameterError
from swerve.road import (
    ReferencePath,
    double_lane_change,
    iso3888_1_course,
    iso3888_2_course,
    wide_bend,
)
from swerve.sim import simulate
from swerve.units import G, kmh_to_mps, mps_to_kmh
from swerve.vehicle import ActuatorParams, VehicleParams, make_plant

MANEUVERS = ("wide-bend", "dlc", "iso3888-1", "iso3888-2")
COURSES = ("iso3888-1", "iso3888-2")
"""The cone courses: pass / fail, swept up in speed until a controller fails."""
DEFAULT_SPEEDS: dict[str, tuple[float, ...]] = {
    "wide-bend": (70.0, 80.0, 85.0, 90.0),
    "dlc": (50.0, 60.0, 70.0, 80.0, 90.0),
    "iso3888-1": tuple(float(v) for v in range(50, 131, 5)),  # until every controller fails
    "iso3888-2": tuple(float(v) for v in range(30, 101, 5)),  # likewise
}
LEAD_IN = 60.0
"""Straight before the ISO 3888-1 course [m], to settle."""


@dataclass(frozen=True)
class Row:
    """One controller on one manoeuvre at one speed."""

    controller: str
    maneuver: str
    speed_kmh: float
    max_error_m: float
    rms_error_m: float
    peak_ay_g: float
    peak_beta_deg: float
    peak_steer_rate_radps: float
    passed: bool | None
    diverged: bool
    plant_error: str | None = None  # the plant left its modelled range: metrics cover only
    # the part before (and ISO 3888-1 does not pass)

    def to_dict(self) -> dict:
        """JSON row; speed written as the listed number (60, not 59.99999)."""
        d = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
             for k, v in self.__dict__.items()}
        sp = self.speed_kmh
        d["speed_kmh"] = int(sp) if float(sp).is_integer() else sp
        d["default"] = self.controller == DEFAULT_TRACKER  # swerve run's tracker
        return d


def iso3888_path(vehicle: VehicleParams, v: float, T_min: float, mu: float = 1.0):
    """The ISO 3888-1 course and a path through it of two eq. (15) lane changes at T_min."""
    from swerve.planning.maneuver import solve_maneuver

    course = iso3888_1_course(vehicle.width, x_start=LEAD_IN)
    g = course.gates()
    y1 = 0.5 * (g[0][2] + g[0][3])
    y3 = 0.5 * (g[1][2] + g[1][3])
    y5 = 0.5 * (g[2][2] + g[2][3])
    from swerve.planning.types import PlannerConfig

    margin = PlannerConfig.__dataclass_fields__["accel_margin"].default  # the planner's
    rho_max = margin * mu * G / (v * v)
    x_a = 0.5 * (g[0][1] + g[1][0])  # centre of section 2
    x_b = 0.5 * (g[1][1] + g[2][0])  # centre of section 4
    T1 = max(T_min, (g[1][0] - g[0][1]) / v)
    T2 = max(T_min, (g[2][0] - g[1][1]) / v)
    m1 = solve_maneuver(v, T1, y3 - y1, rho_max)
    m2 = solve_maneuver(v, T2, y5 - y3, rho_max)
    if m1 is None or m2 is None:
        raise ParameterError(f"no eq. (15) lane change of period {T_min:.2f} s reaches the "
                             f"ISO 3888-1 offset at {mps_to_kmh(v):.0f} km/h within rho_max")
    # each manoeuvre is centred on its section: start = centre - v t_end / 2
    s1 = x_a - 0.5 * v * m1.t_end
    s2 = x_b - 0.5 * v * m2.t_end
    ts1 = np.linspace(0.0, m1.t_end, 400)
    ts2 = np.linspace(0.0, m2.t_end, 400)
    k1 = np.asarray(m1.rho(m1.t0 + ts1))
    k2 = np.asarray(m2.rho(m2.t0 + ts2))
    s_k = np.concatenate([[0.0], s1 + v * ts1, s2 + v * ts2, [g[-1][1] + 100.0]])
    k_k = np.concatenate([[0.0], k1, k2, [0.0]])
    if np.any(np.diff(s_k) < 0.0):
        # at high speed the two lane changes overlap: the course cannot be driven at T_min
        raise ParameterError(f"the two lane changes at T_min = {T_min:.2f} s overlap at "
                             f"{mps_to_kmh(v):.0f} km/h")
    path = ReferencePath.from_curvature(s_k, k_k, y0=y1, ds=0.1)
    return course, path


def _rho_max(v: float, mu: float) -> float:
    """The planner's curvature bound at v: accel_margin (0.94) mu g / v^2."""
    from swerve.planning.types import PlannerConfig

    margin = PlannerConfig.__dataclass_fields__["accel_margin"].default
    return margin * mu * G / (v * v)


def _profile(m, v: float, xs: np.ndarray, shifts: np.ndarray):
    """Lateral offset and heading of manoeuvre m started at each of ``shifts`` [m], on xs."""
    tt = np.linspace(0.0, m.t_end, 400)
    yt = np.asarray(m.y(m.t0 + tt), dtype=float)
    pt = np.asarray(m.psi(m.t0 + tt), dtype=float)
    xi = xs[None, :] - shifts[:, None]
    return (np.interp(xi, v * tt, yt, left=0.0, right=yt[-1]),
            np.interp(xi, v * tt, pt, left=0.0, right=0.0))


def _room(ms, v: float, course, vehicle: VehicleParams, d: np.ndarray):
    """Least room [m] between the cones and the planned footprint, per pair of start shifts d.

    The footprint (L x W, centred on the path, along its heading) is sampled at its corners and
    every L / 8 along both long sides; a sample inside a gate's x range must lie between the
    gate's edges. Returns (room, the two manoeuvres' start stations per shift).
    """
    g = course.gates()
    L, W = vehicle.length, vehicle.width
    free = ((g[0][1], g[1][0]), (g[1][1], g[2][0]))
    xs = np.arange(g[0][0] - L, g[-1][1] + L, 0.2)
    lengths = [v * m.t_end for m in ms]
    st = [0.5 * (a + b) - 0.5 * ln + d for (a, b), ln in zip(free, lengths, strict=True)]
    (y1, p1), (y2, p2) = (_profile(m, v, xs, s0) for m, s0 in zip(ms, st, strict=True))
    u = np.tile(np.linspace(-0.5 * L, 0.5 * L, 9), 2)
    w = np.repeat([0.5 * W, -0.5 * W], 9)
    y0 = 0.5 * (g[0][2] + g[0][3])
    room = np.full((d.size, d.size), np.inf)
    for i in range(d.size):
        y = (y0 + y1[i][None, :] + y2)[:, :, None]  # (start 2, x, sample)
        psi = (p1[i][None, :] + p2)[:, :, None]
        c, sn = np.cos(psi), np.sin(psi)
        px = xs[None, :, None] + u * c - w * sn
        py = y + u * sn + w * c
        for x0, x1, gl, gr in g:
            inside = (px >= x0) & (px <= x1)
            gap = np.where(inside, np.minimum(gl - py, py - gr), np.inf)
            room[i] = np.minimum(room[i], gap.min(axis=(1, 2)))
    room[st[0][:, None] + lengths[0] > st[1][None, :] + 1e-9] = -np.inf  # they overlap
    return room, st


def iso3888_2_path(vehicle: VehicleParams, v: float, T_min: float, mu: float = 1.0,
                   step: float = 0.5, min_room: float = 0.1):
    """The ISO 3888-2 course and a path through it of two eq. (15) lane changes.

    As for ISO 3888-1 (:func:`iso3888_path`): lane centre to lane centre, both of one period
    T >= T_min, |rho| <= 0.94 mu g / v^2. The course is too short to centre two such lane
    changes on its free sections (the 11 m side lane is shorter than either), so their starts
    are searched on a ``step`` grid (10 m either way of centred, the second never starting
    before the first ends) for the most room between the cones and the planned footprint
    (:func:`_room`). T is the longest of T_min x (2, 1.75, 1.5, 1.25, 1) whose path keeps
    ``min_room`` (0.1 m, for the tracking error) from every cone, else the one with the most
    room (Algorithm 1's rule: as slow as the space allows, never faster than T_min).
    ParameterError when no such pair of lane changes exists at v.
    """
    from swerve.planning.maneuver import solve_maneuver

    course = iso3888_2_course(vehicle.width, x_start=LEAD_IN)
    g = course.gates()
    yc = [0.5 * (gl + gr) for _, _, gl, gr in g]
    rho_max = _rho_max(v, mu)
    d = np.arange(-10.0, 10.0 + 1e-9, step)
    best = None
    for f in (2.0, 1.75, 1.5, 1.25, 1.0):
        ms = [solve_maneuver(v, f * T_min, y_b - y_a, rho_max)
              for y_a, y_b in ((yc[0], yc[1]), (yc[1], yc[2]))]
        if ms[0] is None or ms[1] is None:
            continue
        room, st = _room(ms, v, course, vehicle, d)
        # the most room (to 1 mm); among equals the pair nearest to both centred
        score = np.round(room, 3) - 1e-6 * (np.abs(d)[:, None] + np.abs(d)[None, :])
        i, j = np.unravel_index(int(np.argmax(score)), score.shape)
        if np.isfinite(room[i, j]) and (best is None or score[i, j] > best[0]):
            best = (score[i, j], ((ms[0], st[0][i]), (ms[1], st[1][j])))
        if best is not None and best[0] >= min_room:
            break
    if best is None:
        raise ParameterError(f"no two non-overlapping eq. (15) lane changes of period >= "
                             f"{T_min:.2f} s reach the ISO 3888-2 offsets at "
                             f"{mps_to_kmh(v):.0f} km/h within rho_max")
    segs = []
    for m, s0 in best[1]:
        ts = np.linspace(0.0, m.t_end, 400)
        segs.append((s0 + v * ts, np.asarray(m.rho(m.t0 + ts))))
    s_k = np.concatenate([[0.0], segs[0][0], segs[1][0], [g[-1][1] + 100.0]])
    k_k = np.concatenate([[0.0], segs[0][1], segs[1][1], [0.0]])
    path = ReferencePath.from_curvature(s_k, k_k, y0=yc[0], ds=0.1)
    return course, path


def highest_passed(rows: Sequence[Row]) -> dict[str, dict[str, float | None]]:
    """Per cone course and controller: the highest speed passed [km/h] (None: none passed)."""
    out: dict[str, dict[str, float | None]] = {}
    for r in rows:
        if r.maneuver not in COURSES:
            continue
        best = out.setdefault(r.maneuver, {}).setdefault(r.controller, None)
        if r.passed and (best is None or r.speed_kmh > best):
            out[r.maneuver][r.controller] = r.speed_kmh
    return out


def _maneuver_path(name: str, speed_kmh: float, vehicle, T_min: float, mu: float):
    v = kmh_to_mps(speed_kmh)
    if name == "wide-bend":
        return None, wide_bend()
    if name == "dlc":
        return None, double_lane_change(speed_kmh)
    if name == "iso3888-1":
        return iso3888_path(vehicle, v, T_min, mu)
    if name == "iso3888-2":
        return iso3888_2_path(vehicle, v, T_min, mu)
    raise ParameterError(f"maneuver must be one of {', '.join(MANEUVERS)}, got {name!r}")


def run_one(controller: str, maneuver: str, speed_kmh: float, vehicle: VehicleParams,
            actuator: ActuatorParams, plant: str = "single-track", mu: float = 1.0,
            keep: bool = False):
    """Simulate one case; returns (Row, SimResult or None)."""
    from swerve.control.baselines import make_controller
    from swerve.control.design import design_cpc
    from swerve.sim.clearance import rectangles

    v = kmh_to_mps(speed_kmh)
    ctrl = make_controller(controller, vehicle, actuator, v=v, mu=mu)
    T_min = design_cpc(vehicle, actuator, v=v, mu=mu).T_min
    try:
        course, path = _maneuver_path(maneuver, speed_kmh, vehicle, T_min, mu)
    except ParameterError:
        if maneuver not in COURSES:
            raise
        nan = math.nan
        return Row(controller, maneuver, speed_kmh, nan, nan, nan, nan, nan, False, False), None
    pl = make_plant(plant, vehicle, actuator, mu=mu)
    duration = path.length / v - 1.0
    if course is not None:
        duration = min(duration, (course.gates()[-1][1] + 10.0) / v)
    res = simulate(pl, ctrl, path, duration=duration, v0=v)
    e = res.arrays["e_cg"]
    diverged = (not np.all(np.isfinite(e))) or float(np.nanmax(np.abs(e))) > 5.0
    m = res.metrics()
    passed = None
    if course is not None:
        off = vehicle.cog_to_centre
        cx = res.x + off * np.cos(res.psi)
        cy = res.y + off * np.sin(res.psi)
        polys = rectangles(cx, cy, res.psi, vehicle.length, vehicle.width)
        passed = (not diverged) and res.success and course.contains_footprint(polys)
    row = Row(controller, maneuver, speed_kmh, m.max_error_m, m.rms_error_m, m.peak_ay_g,
              m.peak_beta_deg, m.peak_steer_rate_radps, passed, diverged,
              None if res.success else res.message)
    return row, (res if keep else None)


def run_validation(controllers: Sequence[str], maneuvers: Sequence[str] = MANEUVERS,
                   speeds: Sequence[float] | None = None, vehicle: VehicleParams | None = None,
                   actuator: ActuatorParams | None = None, plant: str = "single-track",
                   mu: float = 1.0, progress: Callable[[str], None] | None = None,
                   keep: Callable[[str, str, float], bool] | None = None):
    """Every controller on every manoeuvre and speed; returns (rows, kept SimResults)."""
    from swerve.vehicle import COMPACT_SEDAN

    vehicle = vehicle or COMPACT_SEDAN
    actuator = actuator or ActuatorParams()
    rows: list[Row] = []
    kept: dict[tuple[str, str, float], object] = {}
    for man in maneuvers:
        if man not in MANEUVERS:
            raise ParameterError(f"maneuver must be one of {', '.join(MANEUVERS)}, got {man!r}")
        sp_list = list(speeds) if speeds is not None else list(DEFAULT_SPEEDS[man])
        alive = set(controllers)
        for sp in sp_list:
            for c in controllers:
                if man in COURSES and speeds is None and c not in alive:
                    continue  # it failed at a lower speed: the sweep stops for it
                if progress is not None:
                    progress(f"{c} {man} {sp:g} km/h")
                want = keep is not None and keep(c, man, sp)
                row, res = run_one(c, man, sp, vehicle, actuator, plant, mu, keep=want)
                rows.append(row)
                if res is not None:
                    kept[(c, man, sp)] = res
                if man in COURSES and not row.passed:
                    alive.discard(c)
            if man in COURSES and speeds is None and not alive:
                break
    return rows, kept
