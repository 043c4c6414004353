"""The baselines' default gains, tuned offline by :mod:`swerve.experiments.tuning`."""

from __future__ import annotations

DEFAULT_GAINS: dict[str, dict] = {
    "lookahead": {"k_ref": 0.09, "p": 1.0},  # training cost 0.0205 m
    "pure-pursuit": {"k_ld": 0.2, "ld_min": 2.5},  # training cost 0.2049 m
    "stanley": {"k": 8.0, "k_yaw": 0.05},  # training cost 0.0336 m
    "lqr-preview": {"q_e": 1.0, "r_du": 0.0},  # training cost 0.0065 m
    "mpc": {"q_e": 300.0, "r_du": 0.0},  # training cost 0.0040 m
    "cpc+": {"two_dof": True},  # training cost 0.1111 m
    "cpc": {},  # designed by design_cpc; training cost 0.1264 m
}
"""Offline-tuned gains for the compact sedan, the paper's actuator and mu = 1."""

__all__ = ["DEFAULT_GAINS"]
