"""How the world of a run differs from what its controller and planner were designed for.

A campaign (``swerve campaign``) asks whether the evasive function still holds when the car,
its sensors or its object tracks are not the design's. A :class:`Perturbation` says how, for
one closed-loop run (:func:`swerve.experiments.run.run_case`):

- the car's steering actuator (``actuator``: its delay and bandwidth; the design keeps the
  scenario's) and its tyres (``stiffness_scale`` x both axles' cornering stiffness, the built-in
  plant only: the CommonRoad plants bring their own tyres);
- the measurements the controller gets (a yaw-rate ``gyro_bias`` [rad/s] and white noise of
  ``position_noise`` [m] on the lateral error, seeded: :class:`swerve.sim.simulate.SensorModel`);
- the tracker's reports to the planner: each report dropped with probability ``track_dropout``
  per control step, and its position jittered by ``track_jitter`` [m] (std, station and
  offset), seeded - the paper's "flickering" tracks.

The design's friction (``design_mu``, what the controller and the planner assume, against the
road's) is the campaign's business: it designs for it and passes that design in.
"""

from __future__ import annotations

import dataclasses
import zlib
from dataclasses import dataclass

import numpy as np

from swerve.errors import ScenarioError, check_range
from swerve.planning import Obstacle
from swerve.sim.simulate import SensorModel
from swerve.vehicle.actuator import ActuatorParams


@dataclass(frozen=True)
class Perturbation:
    """The car, sensors and tracks of a run, where they differ from the design's."""

    actuator: ActuatorParams | None = None  # the car's (None: the scenario's)
    stiffness_scale: float = 1.0
    gyro_bias: float = 0.0  # [rad/s]
    position_noise: float = 0.0  # [m] std on the measured lateral error
    track_dropout: float = 0.0  # probability a report is missing, per control step
    track_jitter: float = 0.0  # [m] std on a report's station and offset
    seed: int = 0

    def __post_init__(self) -> None:
        check_range("stiffness_scale", self.stiffness_scale, 0.2, 5.0, err=ScenarioError)
        check_range("gyro_bias_radps", self.gyro_bias, -1.0, 1.0, unit="rad/s",
                    err=ScenarioError)
        check_range("position_noise_m", self.position_noise, 0.0, 10.0, unit="m",
                    err=ScenarioError)
        check_range("track_dropout", self.track_dropout, 0.0, 1.0, err=ScenarioError)
        check_range("track_jitter_m", self.track_jitter, 0.0, 10.0, unit="m", err=ScenarioError)

    def car(self, vehicle, plant: str):
        """The car as simulated: ``vehicle`` with its tyres scaled."""
        if self.stiffness_scale == 1.0:
            return vehicle
        if plant != "single-track":
            raise ScenarioError(f"stiffness_scale applies to the single-track plant (its "
                                f"tyres are the vehicle's); {plant} brings its own tyres")
        return vehicle.with_(C_f=vehicle.C_f * self.stiffness_scale,
                             C_r=vehicle.C_r * self.stiffness_scale)

    def sensor(self) -> SensorModel | None:
        """The controller's measurement errors (None: exact)."""
        if self.gyro_bias == 0.0 and self.position_noise == 0.0:
            return None
        return SensorModel(yaw_rate_bias=self.gyro_bias, lateral_noise=self.position_noise,
                           seed=self.seed)

    def tracker(self) -> Flicker | None:
        """The flickering tracker (None: the tracker reports every road user exactly)."""
        if self.track_dropout == 0.0 and self.track_jitter == 0.0:
            return None
        return Flicker(self.track_dropout, self.track_jitter, self.seed)


class Flicker:
    """``flicker(reports, t) -> reports``: each report at time t dropped with probability
    ``p`` and its station and offset jittered by ``sd`` [m] (std), from draws seeded by the
    seed, the time (to the microsecond) and the road user's id alone: a road user's report at a
    time flickers the same whichever other times were looked at (the closed loop's compiled
    quiet stretches do not look: :mod:`swerve.sim.quiet`)."""

    def __init__(self, p: float, sd: float, seed: int) -> None:
        self.p, self.sd = float(p), float(sd)
        self.seed = (int(seed) + 7919) & 0xFFFF_FFFF_FFFF_FFFF  # apart from the sensor's
        # stream; a seed word (non-negative)

    def __call__(self, reports: list[Obstacle], t: float) -> list[Obstacle]:
        out = []
        when = int(round(float(t) * 1e6))
        for o in reports:
            rng = np.random.default_rng((self.seed, max(when, 0), _id_key(o.id)))
            if self.p > 0.0 and rng.random() < self.p:
                continue
            if self.sd > 0.0:
                ds, dy = rng.normal(0.0, self.sd, 2)
                o = dataclasses.replace(o, s=o.s + float(ds), y=o.y + float(dy))
            out.append(o)
        return out


def _id_key(i) -> int:
    """A road user's id as a seed word: itself if a non-negative int, else a CRC of it."""
    if isinstance(i, int) and i >= 0:
        return i
    return zlib.crc32(repr(i).encode())


__all__ = ["Flicker", "Perturbation"]
