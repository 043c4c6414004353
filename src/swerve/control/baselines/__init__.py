"""Baseline lateral trackers beside the paper's CPC, their factory and their tuned gains.

``make_controller(name, vehicle, actuator, v, mu, dt=0.01, tuned=None)`` builds any of
:data:`CONTROLLERS`: ``cpc`` (the paper's, from :func:`design_cpc`), ``cpc+`` (the CPC plus a
steady-state steering feedforward), ``lookahead`` (LPV-style 12 m look-ahead), ``pure-pursuit``,
``stanley``, ``lqr-preview`` (LQ preview on the actuated, delayed error model) and ``mpc``
(linear MPC with OSQP). :data:`DEFAULT_GAINS` holds the gains
:func:`swerve.experiments.tuning.tune` found offline on training manoeuvres that are not the
evaluation set (``python -m swerve.experiments.tuning`` re-runs it).
"""

from swerve.control.baselines.cpc_plus import CurvaturePreviewPlus
from swerve.control.baselines.factory import CONTROLLERS, make_controller
from swerve.control.baselines.gains import DEFAULT_GAINS
from swerve.control.baselines.geometric import (
    LookaheadController,
    PurePursuitController,
    StanleyController,
)
from swerve.control.baselines.lqr import LQRPreviewController
from swerve.control.baselines.mpc import MPCController

__all__ = [
    "CONTROLLERS",
    "DEFAULT_GAINS",
    "CurvaturePreviewPlus",
    "LQRPreviewController",
    "LookaheadController",
    "MPCController",
    "PurePursuitController",
    "StanleyController",
    "make_controller",
]
