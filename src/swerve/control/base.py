"""The controller interface every tracker implements, and the measurement it reads.

The simulator fills one :class:`Measurement` in place every control step (no allocation) and
calls ``controller.step(m)``, which returns the commanded road-wheel angle [rad]. ``reset``
gives the controller its reference path and the nominal speed. Controllers expose the last
yaw-rate reference ``r_ref`` and previewed curvature ``kappa_ref`` for logging (0 if unused).
"""

from __future__ import annotations

from abc import ABC, abstractmethod


class Measurement:
    """What a tracker sees at one control step (SI, left positive), updated in place."""

    __slots__ = ("t", "x", "y", "psi", "v", "v_y", "r", "delta", "a_y", "s", "e_cg", "dpsi",
                 "kappa")

    def __init__(self) -> None:
        self.t = 0.0  # time [s]
        self.x = 0.0  # CoG position, world frame [m]
        self.y = 0.0
        self.psi = 0.0  # heading [rad]
        self.v = 0.0  # longitudinal speed [m/s]
        self.v_y = 0.0  # lateral body velocity [m/s]
        self.r = 0.0  # yaw rate [rad/s] (with sensor bias and noise)
        self.delta = 0.0  # actual road-wheel angle [rad]
        self.a_y = 0.0  # lateral acceleration [m/s^2]
        self.s = 0.0  # arc length of the CoG's projection on the reference path [m]
        self.e_cg = 0.0  # lateral offset of the CoG from the path, left positive [m]
        self.dpsi = 0.0  # heading relative to the path [rad]
        self.kappa = 0.0  # path curvature at s [1/m]


class Controller(ABC):
    """A lateral path-tracking controller running at a fixed rate."""

    name: str = "controller"

    def __init__(self, dt: float = 0.01) -> None:
        self.dt = dt
        self.path = None
        self.r_ref = 0.0
        self.kappa_ref = 0.0

    @abstractmethod
    def reset(self, path, v: float) -> None:
        """Clear internal states; track ``path`` at nominal speed ``v`` [m/s]."""

    @abstractmethod
    def step(self, m: Measurement) -> float:
        """One control step: the commanded road-wheel angle [rad]."""

    def prime(self, delta: float) -> None:  # noqa: B027 (optional hook, no-op by default)
        """Set the internal states that hold a steering angle ``delta`` [rad] at zero error
        (steady cornering at t = 0); by default nothing: the settling run gets there."""

    def set_path(self, path) -> None:
        """Switch to a new reference path without clearing the internal states (re-planning)."""
        self.path = path
