"""Vehicle parameters: a frozen, validated record and the built-in presets.

Symbols follow the paper's eq. (1): M (``mass``), J_z (``yaw_inertia``), l_f, l_r, C_f, C_r.
Cornering stiffnesses are the *axle* values on a dry road (mu = 1). Friction is a road property:
the stiffness at friction mu is ``mu * C`` (see :func:`cornering_stiffness`), the same scaling
the magic-formula tyres of the nonlinear plant get from their peak D = mu * F_z.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, fields, replace

from swerve.errors import ParameterError, check_range
from swerve.units import G  # also re-exported: swerve.vehicle.params.G


@dataclass(frozen=True, slots=True)
class VehicleParams:
    """Single-track vehicle parameters (eq. 1), footprint and steering limits, SI units."""

    name: str
    mass: float  # M [kg]
    yaw_inertia: float  # J_z [kg m^2]
    l_f: float  # CoG to front axle [m]
    l_r: float  # CoG to rear axle [m]
    C_f: float  # front axle cornering stiffness at mu = 1 [N/rad]
    C_r: float  # rear axle cornering stiffness at mu = 1 [N/rad]
    length: float  # overall length [m]
    width: float  # overall width [m]
    front_overhang: float  # front axle to front bumper [m]
    rear_overhang: float  # rear axle to rear bumper [m]
    max_steer: float  # road-wheel steering angle limit [rad]
    max_steer_rate: float  # road-wheel steering rate limit [rad/s]
    h_cg: float = 0.55  # CoG height, for longitudinal load transfer [m]
    tyre_C: float = 1.3  # magic-formula shape factor C (lateral)
    tyre_E: float = -1.0  # magic-formula curvature factor E (lateral), <= 1

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"vehicle.name must be a non-empty string, got {self.name!r}")
        pos = (
            "mass", "yaw_inertia", "l_f", "l_r", "C_f", "C_r", "length", "width",
            "max_steer", "max_steer_rate", "h_cg",
        )
        for f in pos:
            check_range(f"vehicle.{f}", getattr(self, f), 0.0, None, lo_open=True)
        for f in ("front_overhang", "rear_overhang"):
            check_range(f"vehicle.{f}", getattr(self, f), 0.0, None)
        check_range("vehicle.max_steer", self.max_steer, 0.0, math.pi / 2, lo_open=True,
                    hi_open=True, unit="rad")
        check_range("vehicle.tyre_C", self.tyre_C, 1.0, 2.0, lo_open=True, hi_open=True)
        check_range("vehicle.tyre_E", self.tyre_E, None, 1.0)
        body = self.front_overhang + self.wheelbase + self.rear_overhang
        if abs(body - self.length) > 0.05 * self.length:
            raise ParameterError(
                f"vehicle.length ({self.length:g} m) must equal front_overhang + l_f + l_r + "
                f"rear_overhang ({body:g} m) within 5 %"
            )

    @property
    def wheelbase(self) -> float:
        """L = l_f + l_r [m]."""
        return self.l_f + self.l_r

    @property
    def cog_to_front(self) -> float:
        """Distance from the CoG to the front bumper [m]."""
        return self.l_f + self.front_overhang

    @property
    def cog_to_rear(self) -> float:
        """Distance from the CoG to the rear bumper [m]."""
        return self.l_r + self.rear_overhang

    @property
    def cog_to_centre(self) -> float:
        """Signed distance from the CoG forward to the footprint centre [m]."""
        return 0.5 * (self.cog_to_front - self.cog_to_rear)

    @property
    def static_axle_loads(self) -> tuple[float, float]:
        """Static vertical loads (F_zf, F_zr) [N]."""
        L = self.wheelbase
        return self.mass * G * self.l_r / L, self.mass * G * self.l_f / L

    @property
    def understeer_gradient(self) -> float:
        """K_us = M/L (l_r/C_f - l_f/C_r) [rad/(m/s^2)] at mu = 1."""
        return self.mass / self.wheelbase * (self.l_r / self.C_f - self.l_f / self.C_r)

    def with_(self, **changes: float) -> VehicleParams:
        """A copy with some fields changed (validated again)."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ParameterError(f"unknown vehicle field(s): {', '.join(sorted(unknown))}")
        return replace(self, **changes)

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


def cornering_stiffness(vehicle: VehicleParams, mu: float) -> tuple[float, float]:
    """Axle cornering stiffnesses (C_f, C_r) at road friction mu: mu times the dry values.

    This is the design decision that ties the linear model to the nonlinear tyres: the magic
    formula's peak is D = mu F_z with B and C fixed, so its slope at zero slip, B C D, is
    proportional to mu. The linear model uses the same slope, so the loop slows as mu falls
    (the paper's Fig. 10).
    """
    mu = check_range("mu", mu, 0.0, 1.5, lo_open=True)
    return mu * vehicle.C_f, mu * vehicle.C_r


COMPACT_SEDAN = VehicleParams(
    name="compact-sedan",
    # Dodge Dart (2013-2016, PF platform) class. Curb mass 1,430-1,500 kg by trim; 1,500 kg with
    # a driver and the retrofit (the paper's car carries steer-by-wire, brake-by-wire, RTK-INS).
    mass=1500.0,
    # No published value; J_z = M l_f l_r k with k ~ 0.95 (the usual estimate for sedans with
    # engine ahead of the front axle) gives 2,510 kg m^2: 2,500.
    yaw_inertia=2500.0,
    # Wheelbase 2.703 m (106.4 in, manufacturer data); front-drive, ~59 % of the mass on the
    # front axle puts the CoG 1.1 m behind the front axle.
    l_f=1.1,
    l_r=1.6,
    # Axle cornering stiffness at mu = 1: front 120 kN/rad (13.8 /rad times the 8.72 kN static
    # load), rear 150 kN/rad (25 /rad times 6.0 kN); both inside the 12-25 /rad range of
    # passenger-car tyres, and together an understeer gradient of 1.9 deg/g, typical of a
    # front-drive compact.
    C_f=120_000.0,
    C_r=150_000.0,
    # Overall 4.671 m x 1.830 m (183.9 x 72.0 in, manufacturer data, mirrors folded);
    # overhangs split the 1.971 m body beyond the wheelbase: 0.99 m front, 0.981 m rear.
    length=4.671,
    width=1.83,
    front_overhang=0.99,
    rear_overhang=0.981,
    # Steering ratio ~15.1 and 2.7 turns lock to lock (~+/-490 deg at the wheel): about
    # +/-32 deg at the road wheels; 0.55 rad. Steer-by-wire rate limit 1.0 rad/s at the road
    # wheel (~860 deg/s at the steering wheel), above what a 4.1 Hz actuator asks in a lane change.
    max_steer=0.55,
    max_steer_rate=1.0,
    # CoG height of a compact sedan: 0.55 m.
    h_cg=0.55,
    # Magic-formula shape for lateral force: C = 1.3 (Pacejka's typical lateral value); E = -1
    # puts the peak at ~10 deg front / ~5.5 deg rear slip with the stiffnesses above.
    tyre_C=1.3,
    tyre_E=-1.0,
)

_BUILTIN: dict[str, VehicleParams] = {COMPACT_SEDAN.name: COMPACT_SEDAN}

# CommonRoad cars: the parameter set number of commonroad-vehicle-models.
COMMONROAD_PRESETS: dict[str, int] = {"ford-escort": 1, "bmw-320i": 2, "vw-vanagon": 3}

_LOADERS: dict[str, Callable[[str], VehicleParams]] = {}
"""Presets built on demand (by name), registered by the modules that build them."""


def register_preset_loader(names: Iterable[str], loader: Callable[[str], VehicleParams]) -> None:
    """Let :func:`get_preset` build the presets ``names`` with ``loader(name)``.

    :mod:`swerve.vehicle.commonroad_presets` registers the CommonRoad cars when it is imported
    (``swerve.vehicle`` imports it), so this module need not import it.
    """
    for name in names:
        _LOADERS[name] = loader


def preset_names() -> list[str]:
    """Every preset name, CommonRoad ones included (they need the ``commonroad`` extra)."""
    return sorted([*_BUILTIN, *COMMONROAD_PRESETS])


def get_preset(name: str) -> VehicleParams:
    """A preset by name; CommonRoad ones are read from commonroad-vehicle-models."""
    if name in _BUILTIN:
        return _BUILTIN[name]
    loader = _LOADERS.get(name)
    if loader is not None:
        return loader(name)
    raise ParameterError(
        f"vehicle preset must be one of {', '.join(preset_names())}, got {name!r}"
    )
