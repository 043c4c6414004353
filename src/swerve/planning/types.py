"""Planner inputs (ego, road, obstacles, configuration) and the planned path, SI units.

Road (Frenet) frame: ``s`` along the road, ``y`` lateral (left +), headings relative to the
road. Stations are absolute: the ego front bumper is at ``EgoState.s`` at planning time.
Obstacles are given as the gap ``Obstacle.s`` from the ego front bumper to the rear of their
bounding box, measured along the road.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from swerve.errors import PlanningError, check_range
from swerve.planning import kernels as kn
from swerve.planning.obstacles import (  # noqa: F401 (re-export)
    MAX_SIZE_M,
    Obstacle,
    ObstacleTrack,
    road_box,
)
from swerve.units import mps_to_kmh
from swerve.vehicle.actuator import BrakeParams
from swerve.vehicle.params import COMPACT_SEDAN, VehicleParams

POLICIES = ("steer-first", "brake-first")
SEARCHES = ("linear", "bisect")


def _chk(name: str, value: float, lo=None, hi=None, **kw) -> float:
    return check_range(name, value, lo, hi, err=PlanningError, **kw)


@dataclass(frozen=True, slots=True)
class EgoState:
    """Ego state at planning time: footprint centre line y, heading psi, curvature rho (eq. 16)."""
    # Ego state at planning time: speed v, lateral offset y and heading psi (relative to the
    # road) of the footprint centre line, path curvature rho, footprint, front-bumper station s,
    # and a_brake: the deceleration full braking delivers now [m/s^2] (an AEB with ESC brakes
    # less on a bend, BrakeParams.cornering_limit); None = config.mu g. The braking predictions
    # (last point to brake, brake-first, the impact speed of a Brake) use min(a_brake, mu g).

    v: float
    y: float = 0.0
    psi: float = 0.0
    rho: float = 0.0
    length: float = COMPACT_SEDAN.length
    width: float = COMPACT_SEDAN.width
    s: float = 0.0
    a_brake: float | None = None
    _row: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not _ego_ok(self):  # the field-by-field checks name the first bad one
            _check_ego(self)
        object.__setattr__(self, "_row", np.array(
            [self.v, self.y, self.psi, self.rho, self.length, self.width,
             math.nan if self.a_brake is None else self.a_brake], dtype=float))

    @classmethod
    def from_vehicle(cls, vehicle: VehicleParams, v: float, **kw: float) -> EgoState:
        """An ego state with the footprint of ``vehicle``."""
        return cls(v=v, length=vehicle.length, width=vehicle.width, **kw)


def _ego_ok(e) -> bool:
    """Every field of an EgoState in range, in one expression (a run builds one per control
    step); False also for NaN or a non-number (then :func:`_check_ego` says which)."""
    try:
        return bool(0.5 <= e.v <= 100.0 and -_INF < e.y < _INF and -_HALF_PI < e.psi < _HALF_PI
                    and -1.0 <= e.rho <= 1.0 and 0.0 < e.length <= 30.0
                    and 0.0 < e.width <= 5.0 and -_INF < e.s < _INF
                    and (e.a_brake is None or 0.0 <= e.a_brake <= 20.0))
    except TypeError:
        return False


_INF = math.inf
_HALF_PI = math.pi / 2


def _check_ego(self) -> None:
    """The EgoState checks, field by field."""
    _chk("ego.v", self.v, 0.5, 100.0, unit="m/s")
    _chk("ego.y", self.y)
    _chk("ego.psi", self.psi, -math.pi / 2, math.pi / 2, lo_open=True, hi_open=True,
         unit="rad")
    _chk("ego.rho", self.rho, -1.0, 1.0, unit="1/m")
    _chk("ego.length", self.length, 0.0, 30.0, lo_open=True, unit="m")
    _chk("ego.width", self.width, 0.0, 5.0, lo_open=True, unit="m")
    _chk("ego.s", self.s, unit="m")
    if self.a_brake is not None:
        _chk("ego.a_brake", self.a_brake, 0.0, 20.0, unit="m/s^2")


@dataclass(frozen=True, slots=True)
class RoadLimits:
    """Lateral road limits (left > right) and the road curvature kappa (left +) where the ego
    car is; ``curvature_min`` / ``curvature_max``: the range of the road's curvature over the
    stretch a manoeuvre can use (None: kappa, a road of constant curvature)."""

    left: float
    right: float
    curvature: float = 0.0
    curvature_min: float | None = None
    curvature_max: float | None = None
    _row: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _chk("road.left", self.left, unit="m")
        _chk("road.right", self.right, unit="m")
        _chk("road.curvature", self.curvature, -0.2, 0.2, unit="1/m")
        if not self.left > self.right:
            raise PlanningError(
                f"road.left ({self.left!r} m) must be greater than road.right ({self.right!r} m)")
        lo = self.curvature if self.curvature_min is None else self.curvature_min
        hi = self.curvature if self.curvature_max is None else self.curvature_max
        _chk("road.curvature_min", lo, -0.2, 0.2, unit="1/m")
        _chk("road.curvature_max", hi, -0.2, 0.2, unit="1/m")
        if not lo <= self.curvature <= hi:
            raise PlanningError(
                f"road.curvature ({self.curvature!r} 1/m) must lie in [road.curvature_min, "
                f"road.curvature_max] = [{lo!r}, {hi!r}] 1/m")
        object.__setattr__(self, "_row", np.array([self.left, self.right, self.curvature,
                                                   lo, hi], dtype=float))

    @property
    def curvature_range(self) -> tuple[float, float]:
        """(lowest, highest) road curvature [1/m] over the stretch."""
        return float(self._row[3]), float(self._row[4])


CURVATURE_WINDOW_M = 10.0
"""The road curvature the planner gets (at the ego car's station, and over a CommonRoad
road's stretch for its range) is averaged over this [m]: a lanelet joint's kink is no
curvature to plan on."""
KAPPA_Y_MAX = 0.1
"""Largest |kappa| y over the road (curvature times the farthest limit from the reference
line): the planner's road frame is a small-offset one (a lane at offset y curves
kappa / (1 - kappa y), and its stations pass 1 - kappa y times as fast: the reference swerve
run builds maps the plan through the road's frame exactly, but the planner times a moving
obstacle on the reference line's stations), which holds to about this fraction; beyond it (a
10 m offset on a 100 m radius) a road is refused."""


def road_frame_violation(k_lo: float, k_hi: float, left: float, right: float, v0: float,
                         mu: float, accel_margin: float | None = None) -> str | None:
    """Why the planner's closed form cannot hold on this road, or None: a curvature the car
    cannot follow at ``v0`` within the planner's lateral-acceleration budget (no room left for
    a manoeuvre), or beyond the small-offset road frame (``KAPPA_Y_MAX``)."""
    if accel_margin is None:  # the planner's default
        accel_margin = PlannerConfig.__dataclass_fields__["accel_margin"].default
    k_abs = max(abs(k_lo), abs(k_hi))
    k_budget = accel_margin * mu * kn.G / (v0 * v0) if v0 > 0.0 else math.inf  # at rest
    if k_abs >= k_budget:
        return (f"its curvature reaches {k_abs:.3g} 1/m, at {mps_to_kmh(v0):.0f} km/h and mu "
                f"{mu:g} "
                f"at least the planner's whole budget rho_max = {k_budget:.3g} 1/m: no "
                f"manoeuvre has room")
    y_far = max(abs(left), abs(right))
    if k_abs * y_far > KAPPA_Y_MAX:
        return (f"its curvature {k_abs:.3g} 1/m times its farthest limit {y_far:.3g} m is "
                f"{k_abs * y_far:.3g}, beyond the small-offset road frame of the planner "
                f"(|kappa| y <= {KAPPA_Y_MAX:g})")
    return None


Y_SAFE_MAX = 5.0
"""Largest ``PlannerConfig.y_safe`` [m]."""
EDGE_MARGIN_MAX = 5.0
"""Largest ``PlannerConfig.edge_margin`` [m]."""


@dataclass(frozen=True, slots=True)
class PlannerConfig:
    """Planner settings (section III). Defaults, and why, in the planning package docstring."""

    mu: float
    T_min: float
    T_r: float
    y_safe: float = 0.3
    y_step: float = 0.2
    T_step: float = 0.2
    n_max: int = 50
    policy: str = "steer-first"
    accel_margin: float = 0.94
    edge_margin: float = 0.0
    brake: BrakeParams = field(default_factory=BrakeParams)
    side_hysteresis: float = 1.0
    station_tol: float = 0.01
    search: str = "linear"
    rho_rate_max: float = math.inf
    latency_s: float = 0.0
    rho_lock: float = math.inf
    lateral_horizon_s: float = 4.0
    # the planner's implementation: None, swerve's numba kernels (swerve.planning.kernels);
    # else an object with their plan_kernel and steer_point_kernel (the exported C planner,
    # swerve.export.c_planner.CPlanner)
    kernels: object = field(default=None, repr=False, compare=False)
    _row: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _chk("config.mu", self.mu, 0.0, 1.5, lo_open=True)
        if self.kernels is not None and not all(
                callable(getattr(self.kernels, f, None))
                for f in ("plan_kernel", "steer_point_kernel")):
            raise PlanningError(f"config.kernels must have plan_kernel and steer_point_kernel, "
                                f"got {type(self.kernels).__name__}")
        _chk("config.latency_s", self.latency_s, 0.0, 5.0, unit="s")
        if isinstance(self.rho_rate_max, bool) or not (
                isinstance(self.rho_rate_max, int | float) and self.rho_rate_max > 0.0):
            raise PlanningError(f"config.rho_rate_max must be > 0 1/(m s) (inf: no limit), got "
                                f"{self.rho_rate_max!r}")
        if isinstance(self.rho_lock, bool) or not (
                isinstance(self.rho_lock, int | float) and self.rho_lock > 0.0):
            raise PlanningError(f"config.rho_lock must be > 0 1/m (inf: no limit), got "
                                f"{self.rho_lock!r}")
        _chk("config.T_min", self.T_min, 0.0, 60.0, lo_open=True, unit="s")
        _chk("config.lateral_horizon_s", self.lateral_horizon_s, 0.0, 60.0, lo_open=True,
             unit="s")
        _chk("config.T_r", self.T_r, 0.0, 5.0, unit="s")
        _chk("config.y_safe", self.y_safe, 0.0, Y_SAFE_MAX, unit="m")
        _chk("config.y_step", self.y_step, 0.0, 10.0, lo_open=True, unit="m")
        _chk("config.T_step", self.T_step, 0.0, 10.0, lo_open=True, unit="s")
        if isinstance(self.n_max, bool) or not isinstance(self.n_max, int) or not (
                1 <= self.n_max <= 100_000):
            raise PlanningError(f"config.n_max must be an int in [1, 100000], got {self.n_max!r}")
        if self.policy not in POLICIES:
            raise PlanningError(
                f"config.policy must be one of {', '.join(POLICIES)}, got {self.policy!r}")
        if self.search not in SEARCHES:
            raise PlanningError(
                f"config.search must be one of {', '.join(SEARCHES)}, got {self.search!r}")
        _chk("config.accel_margin", self.accel_margin, 0.0, 1.0, lo_open=True)
        _chk("config.edge_margin", self.edge_margin, 0.0, EDGE_MARGIN_MAX, unit="m")
        if not isinstance(self.brake, BrakeParams):
            raise PlanningError(f"config.brake must be a BrakeParams, got {self.brake!r}")
        _chk("config.side_hysteresis", self.side_hysteresis, 0.0, 1.0)
        _chk("config.station_tol", self.station_tol, 1e-4, 0.5, unit="m")
        object.__setattr__(self, "_row", np.array([
            self.mu, self.T_min, self.y_safe, self.y_step, self.T_step, self.n_max,
            self.accel_margin, self.edge_margin, self.brake.delay_s + self.latency_s,
            self.brake.jerk_mps3,
            self.station_tol, SEARCHES.index(self.search), POLICIES.index(self.policy),
            self.side_hysteresis, self.rho_rate_max, self.rho_lock, self.lateral_horizon_s],
            dtype=float))

    @property
    def t_start(self) -> float:
        """When a manoeuvre starts after the planning instant: the planner latency (the plan
        takes effect then) plus the preview time T_r (the controller reads the curvature v T_r
        ahead), so the previewed curvature stays continuous."""
        return self.T_r + self.latency_s

    def rho_max(self, v: float) -> float:
        """rho_max = accel_margin mu g / v^2 (section III-D.1), at most ``rho_lock``."""
        return min(self.accel_margin * self.mu * kn.G / (v * v), self.rho_lock)


@dataclass(frozen=True, slots=True)
class CollisionArea:
    """Collision area of one obstacle (eq. 12-14), in absolute stations."""
    # ``direction`` is 'left' (v_y > 0: vertices P1..P6 of eq. 14), 'right' (the mirrored set:
    # P1 = (s_c_start, y_s + W/2), P2 = (s_c_start + L, y_s + W/2), P3 = (s_c_end, y_e + W/2),
    # P4 = (s_c_end, y_e - W/2), P5 = (s_c_end - L, y_e - W/2), P6 = (s_c_start, y_s - W/2)) or
    # 'static' (rectangle, counter-clockwise from (s_c_start, y - W/2)). For an oncoming obstacle
    # (v_x < 0) the polygon is the convex hull of the two boxes, counter-clockwise.

    index: int
    direction: str
    s_c_start: float
    s_c_end: float
    y_obs_start: float
    y_obs_end: float
    t_start: float
    t_end: float
    length: float
    width: float
    vertices: tuple[tuple[float, float], ...]
    threat: bool


class PlannedPath:
    """The reference of a plan from its planning instant: prefix, T1..T6 of eq. (15), tail."""
    # Time t is measured from the planning instant, stations are absolute (front bumper at
    # ``s0 + v t``). Every segment holds ``rho - kappa = a sin(w tau) + b cos(w tau) + c`` so
    # psi(t) and y(t) are closed form (docs/paper.md); nothing is integrated numerically.

    __slots__ = ("segs", "v", "kappa", "s0", "t0", "t_finish")

    def __init__(self, segs: np.ndarray, v: float, kappa: float, s0: float, t0: float,
                 t_finish: float | None = None) -> None:
        if segs.dtype != np.float64 or not segs.flags.c_contiguous:
            segs = np.ascontiguousarray(segs, dtype=float)
        self.segs = segs  # the table is the path: treat it as read-only
        self.v = v
        self.kappa = kappa
        self.s0 = s0
        self.t0 = t0
        self.t_finish = segs[-1, kn.C_T].item() if t_finish is None else t_finish

    def _eval(self, t) -> np.ndarray:
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((ts.shape[0], 3))
        kn.eval_many(self.segs, self.segs.shape[0], self.v, ts.ravel(), out)
        return out

    def _pick(self, t, col: int, add: float = 0.0):
        out = self._eval(t)[:, col] + add
        return float(out[0]) if np.ndim(t) == 0 else out.reshape(np.shape(t))

    def rho(self, t):
        """Reference curvature rho(t) [1/m] (absolute: road curvature included)."""
        return self._pick(t, 2, self.kappa)

    def psi(self, t):
        """Heading relative to the road psi(t) [rad] (eq. 16)."""
        return self._pick(t, 1)

    def y(self, t):
        """Lateral offset of the footprint centre line y(t) [m] (eq. 16, small angle)."""
        return self._pick(t, 0)

    def s(self, t):
        """Front-bumper station s0 + v t [m]."""
        return self.s0 + self.v * np.asarray(t, dtype=float)

    def t_of_s(self, s):
        """Time at which the front bumper reaches station s."""
        return (np.asarray(s, dtype=float) - self.s0) / self.v

    def state(self, t: float) -> tuple[float, float, float]:
        """(y, psi, rho) at time t."""
        y, p, r = kn.state_at(self.segs, self.segs.shape[0], self.v, float(t))
        return y, p, r + self.kappa

    def psi_peak(self) -> float:
        """max |psi| over t >= 0, closed form."""
        return float(kn.psi_peak(self.segs, self.segs.shape[0], self.v))

    def rebased(self, t_new: float) -> np.ndarray:
        """Segment rows of this path re-expressed with t = 0 at ``t_new`` (t >= t_new only)."""
        segs = self.segs
        n = segs.shape[0]
        k = int(kn.locate(segs, n, t_new))
        rows = []
        for j in range(k, n):
            t, d, a, b, c, w, _, _ = segs[j]
            if j == k:
                dl = t_new - t
                if w != 0.0:
                    a, b = (a * math.cos(w * dl) - b * math.sin(w * dl),
                            a * math.sin(w * dl) + b * math.cos(w * dl))
                d = d - dl
                t = t_new
                y, p, _ = self._eval(t)[0]
            else:
                y, p = segs[j, kn.C_Y], segs[j, kn.C_PSI]
            rows.append([t - t_new, d, a, b, c, w, p, y])
        return np.array(rows)

    def __repr__(self) -> str:
        return (f"PlannedPath(v={self.v:g}, s0={self.s0:g}, t0={self.t0:g}, "
                f"t_finish={self.t_finish:g}, segments={self.segs.shape[0]})")


def _fast(cls, **kw):
    """Build a frozen (non-slots) dataclass without its per-field ``object.__setattr__``."""
    obj = object.__new__(cls)
    obj.__dict__.update(kw)
    return obj


@dataclass(frozen=True)
class Maneuver:
    """An eq. (15) manoeuvre: parameters, target y_lim, start t0 / s_start and its PlannedPath."""
    # An eq. (15) manoeuvre: parameters (side-normalised amplitudes rho1, rho2 of the relative
    # curvature, plateaus T12, T22, period T_c), target y_lim (absolute, real frame), start time
    # t0 and station s_start, duration t_end = T_c + T12 + T22, peaks, and its PlannedPath.

    side: str
    case: int
    T_c: float
    T12: float
    T22: float
    rho1: float
    rho2: float
    rho0: float
    y_lim: float
    t0: float
    s_start: float
    t_end: float
    rho_peak: float
    rho_max: float
    psi_peak: float
    path: PlannedPath = field(repr=False, compare=False)

    @property
    def rho_rate_peak(self) -> float:
        """Largest |d rho / dt| [1/(m s)] from t0 on: each quarter wave's amplitude x 2 pi/T_c."""
        segs = self.path.segs
        k0 = int(np.searchsorted(segs[:, kn.C_T], self.t0 - 1e-12))
        return float(kn.man_rho_rate(segs, k0, segs.shape[0]))

    def rho(self, t):
        """Reference curvature [1/m] at time t since planning."""
        return self.path.rho(t)

    def psi(self, t):
        """Heading relative to the road [rad] at time t since planning."""
        return self.path.psi(t)

    def y(self, t):
        """Lateral offset [m] at time t since planning."""
        return self.path.y(t)

    @property
    def t_finish(self) -> float:
        """Time since planning at which the manoeuvre ends (t0 + t_end)."""
        return self.t0 + self.t_end
