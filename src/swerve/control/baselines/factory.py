"""``make_controller``: every tracker by name, with tuned, default or explicit gains."""

from __future__ import annotations

from swerve.control.base import Controller
from swerve.control.baselines.cpc_plus import CurvaturePreviewPlus
from swerve.control.baselines.geometric import (
    LookaheadController,
    PurePursuitController,
    StanleyController,
)
from swerve.control.baselines.lqr import LQRPreviewController
from swerve.control.baselines.mpc import MPCController
from swerve.errors import ParameterError

CONTROLLERS = ("cpc", "cpc-ff", "cpc+", "lookahead", "pure-pursuit", "stanley", "lqr-preview",
               "mpc")
"""Valid controller names, the paper's CPC first."""

_CLASSES = {
    "lookahead": LookaheadController,
    "pure-pursuit": PurePursuitController,
    "stanley": StanleyController,
    "lqr-preview": LQRPreviewController,
    "mpc": MPCController,
}


def check_name(name: str) -> str:
    """``name`` if it is a controller name, else ParameterError listing the valid names."""
    if name not in CONTROLLERS:
        raise ParameterError(f"controller name must be one of {', '.join(CONTROLLERS)}, "
                             f"got {name!r}")
    return name


def resolve_gains(name: str, vehicle, actuator, mu: float, tuned) -> dict:
    """Gains for ``name``: DEFAULT_GAINS (None), none (False) or the dict (tuned gains come
    from :func:`swerve.experiments.tuning.tune`, an experiment above the controllers)."""
    from swerve.control.baselines.gains import DEFAULT_GAINS

    if tuned is None:
        return dict(DEFAULT_GAINS.get(name, {}))
    if tuned is True:
        raise ParameterError("tuned=True: tune with swerve.experiments.tuning.tune(name, "
                             "vehicle, actuator, mu) and pass the gains it returns")
    if tuned is False:
        return {}
    if isinstance(tuned, dict):
        return dict(tuned)
    raise ParameterError(f"tuned must be None, False or a dict of gains, got {tuned!r}")


def make_controller(name: str, vehicle, actuator=None, v: float = 25.0, mu: float = 1.0,
                    dt: float = 0.01, tuned=None) -> Controller:
    """Controller ``name`` for ``vehicle``/``actuator``, designed at speed ``v`` and ``mu``."""
    # ``tuned``: None uses :data:`tuning.DEFAULT_GAINS` (tuned offline for the compact sedan,
    # the paper's actuator and mu = 1); True runs (or reuses) :func:`tuning.tune` for these
    # arguments; False uses the constructors' own defaults; a dict gives the gains explicitly.
    # ``cpc`` is the paper's CPC from :func:`design_cpc` (it takes no gains).
    check_name(name)
    from swerve.control.design import design_cpc  # keeps its designs (tuning, tables reuse)

    if name == "lqr-preview" and tuned is None:  # swerve run's tracker, as it runs
        from swerve.control.trackers import tracker

        return tracker(name, design_cpc(vehicle, actuator, float(v), float(mu)), dt)
    gains = resolve_gains(name, vehicle, actuator, mu, tuned)
    if name in ("cpc", "cpc-ff", "cpc+"):
        from swerve.control.trackers import tracker

        design = design_cpc(vehicle, actuator, float(v), float(mu))
        if name in ("cpc", "cpc-ff"):
            if gains:
                raise ParameterError(f"{name} takes no gains (it is designed), got {gains!r}")
            return tracker(name, design, dt)
        return CurvaturePreviewPlus.from_design(design, dt, **gains)
    return _CLASSES[name].from_vehicle(vehicle, actuator, v, mu, dt, **gains)
