"""Physical constants and the unit conversions at swerve's edges (inside, everything is SI).

Scenario files, the CLI and plot labels speak km/h and degrees; the code speaks m/s and rad.
The conversions are written once here so that every edge converts the same way (``v / 3.6``,
not ``v * (1 / 3.6)``, which differs in the last bit).
"""

from __future__ import annotations

G = 9.81
"""Gravitational acceleration [m/s^2] (the value every swerve model and report uses)."""
KMH_PER_MPS = 3.6
"""km/h in one m/s."""


def kmh_to_mps(v_kmh):
    """Speed [km/h] to [m/s] (floats or arrays)."""
    return v_kmh / KMH_PER_MPS


def mps_to_kmh(v_mps):
    """Speed [m/s] to [km/h] (floats or arrays)."""
    return v_mps * KMH_PER_MPS


__all__ = ["G", "KMH_PER_MPS", "kmh_to_mps", "mps_to_kmh"]
