"""Vehicle models: parameters, linear models (eq. 1-4), actuators (eq. 5) and plants."""

from swerve.vehicle import commonroad_presets  # noqa: F401 (registers its presets with params)
from swerve.vehicle.actuator import ActuatorParams, BrakeParams
from swerve.vehicle.delay import DelayLine
from swerve.vehicle.params import COMPACT_SEDAN, VehicleParams, get_preset, preset_names
from swerve.vehicle.plant import Plant

PLANTS = ("single-track", "commonroad-std", "commonroad-mb")


def make_plant(name: str, vehicle: VehicleParams, actuator: ActuatorParams | None = None,
               mu: float = 1.0, dt: float = 1e-3) -> Plant:
    """A plant by name: ``single-track`` (default), ``commonroad-std`` or ``commonroad-mb``."""
    from swerve.errors import ParameterError

    if name == "single-track":
        from swerve.vehicle.single_track_plant import SingleTrackPlant

        return SingleTrackPlant(vehicle, actuator, mu, dt)
    if name == "commonroad-std":
        from swerve.vehicle.commonroad_std import CommonRoadSTDPlant

        return CommonRoadSTDPlant(vehicle, actuator, mu, dt)
    if name == "commonroad-mb":
        from swerve.vehicle.commonroad_mb import CommonRoadMBPlant

        return CommonRoadMBPlant(vehicle, actuator, mu, dt)
    raise ParameterError(f"plant.model must be one of {', '.join(PLANTS)}, got {name!r}")


__all__ = [
    "COMPACT_SEDAN",
    "PLANTS",
    "ActuatorParams",
    "BrakeParams",
    "DelayLine",
    "Plant",
    "VehicleParams",
    "get_preset",
    "make_plant",
    "preset_names",
]
