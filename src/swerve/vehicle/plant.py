"""The plant interface every vehicle model implements, and its output layout.

A plant advances in control intervals: ``advance(delta_cmd, duration, decel_cmd)`` holds the
commanded road-wheel angle (zero-order hold) and the deceleration request for ``duration``
seconds, integrating internally at its own step (1 kHz by default). After each call the
preallocated array ``out`` holds the state, indexed by the constants below. Positions are of the
centre of gravity in the world frame; angles in rad, left / counter-clockwise positive.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from swerve.errors import ParameterError, check_range
from swerve.units import G
from swerve.vehicle.actuator import ActuatorParams, BrakeParams
from swerve.vehicle.params import VehicleParams

# Output layout of ``Plant.out``.
X, Y, PSI, VX, VY, R, DELTA, DELTA_RATE, AX, AY, LIMITED, DELTA_RATE_PEAK, DELTA_DES = range(13)
N_OUT = 13
OUT_NAMES = (
    "x", "y", "psi", "v_x", "v_y", "r", "delta", "delta_rate", "a_x", "a_y",
    "steer_limited", "delta_rate_peak", "delta_des",
)


class Plant(ABC):
    """A vehicle with its steering and brake actuators, advanced one control interval a call."""

    name: str = "plant"

    def __init__(
        self,
        vehicle: VehicleParams,
        actuator: ActuatorParams | None = None,
        mu: float = 1.0,
        dt: float = 1e-3,
        brake: BrakeParams | None = None,
    ) -> None:
        self.vehicle = vehicle
        self.actuator = actuator if actuator is not None else ActuatorParams()
        self.mu = check_range("road.friction (mu)", mu, 0.0, 1.5, lo_open=True)
        self.dt = check_range("plant dt", dt, 0.0, 0.05, lo_open=True, unit="s")
        self.brake = brake if brake is not None else BrakeParams()
        self.out = np.zeros(N_OUT)
        self.t = 0.0
        self._t_brake: float = -1.0  # time the brake was first requested, -1 = never

    @property
    def a_brake_max(self) -> float:
        """Full-braking deceleration mu g [m/s^2]."""
        return self.mu * G

    def _check_reset(self, v: float) -> float:
        return check_range("ego speed v", v, 0.0, 100.0, unit="m/s")

    def _check_step(self, delta_cmd: float, duration: float, decel_cmd: float) -> None:
        if not np.isfinite(delta_cmd):
            raise ParameterError(f"steering command must be finite, got {delta_cmd!r}")
        if not (duration > 0.0) or not np.isfinite(duration):
            raise ParameterError(f"advance duration must be > 0 s, got {duration!r}")
        if not (decel_cmd >= 0.0):
            raise ParameterError(f"deceleration command must be >= 0, got {decel_cmd!r}")

    def _brake_request_time(self, decel_cmd: float) -> float:
        if decel_cmd > 0.0 and self._t_brake < 0.0:
            self._t_brake = self.t
        return self._t_brake

    @abstractmethod
    def reset(self, x: float = 0.0, y: float = 0.0, psi: float = 0.0, v: float = 25.0) -> None:
        """Place the car at (x, y) with heading psi, speed v, no slip, straight wheels."""

    _POSE = (0, 1, 2)
    """Indices of x, y and the yaw angle in the plant's state vector ``_s``."""

    def place(self, x: float, y: float, psi: float) -> None:
        """Move the car rigidly to (x, y) with heading psi, keeping every other state (speeds
        in the body frame, steering, slip): a settled car put where a run starts."""
        ix, iy, ipsi = self._POSE
        self._s[ix], self._s[iy], self._s[ipsi] = x, y, psi
        self.out[X], self.out[Y], self.out[PSI] = x, y, psi

    @abstractmethod
    def advance(self, delta_cmd: float, duration: float, decel_cmd: float = 0.0) -> None:
        """Integrate ``duration`` s holding ``delta_cmd`` [rad] and ``decel_cmd`` [m/s^2]."""
