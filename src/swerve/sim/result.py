"""The simulation result: named arrays at the control rate, metrics and CSV export."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from swerve.units import G

# name -> (unit, description); the order of the CSV columns
FIELDS: dict[str, tuple[str, str]] = {
    "t": ("s", "time"),
    "x": ("m", "CoG x, world frame"),
    "y": ("m", "CoG y, world frame"),
    "psi": ("rad", "heading"),
    "v": ("m/s", "longitudinal speed"),
    "beta": ("rad", "side slip at the CoG"),
    "r": ("rad/s", "yaw rate"),
    "r_ref": ("rad/s", "yaw-rate reference"),
    "delta_cmd": ("rad", "commanded road-wheel angle"),
    "delta": ("rad", "actual road-wheel angle"),
    "delta_rate": ("rad/s", "road-wheel angle rate (peak in the control interval)"),
    "steer_limited": ("-", "1 where an angle or rate limit acted"),
    "s": ("m", "arc length on the reference path"),
    "e_cg": ("m", "lateral tracking error at the CoG, left positive"),
    "dpsi": ("rad", "heading error"),
    "a_x": ("m/s^2", "longitudinal acceleration"),
    "a_y": ("m/s^2", "lateral acceleration"),
    "kappa": ("1/m", "reference path curvature at the CoG"),
    "kappa_ref": ("1/m", "previewed curvature reference used by the controller"),
}


@dataclass(frozen=True)
class Metrics:
    """Tracking and handling metrics of one run."""

    max_error_m: float
    rms_error_m: float
    peak_ay_g: float
    peak_beta_deg: float
    peak_steer_rad: float
    peak_steer_rate_radps: float

    def to_dict(self) -> dict[str, float]:
        """Plain dict, for JSON."""
        return dict(self.__dict__)


@dataclass
class SimResult:
    """Arrays of one closed-loop run, sampled at the control rate (``t`` first)."""

    arrays: dict[str, np.ndarray]
    controller: str = ""
    plant: str = ""
    success: bool = True
    message: str = ""
    info: dict = field(default_factory=dict)

    def __getattr__(self, name: str) -> np.ndarray:
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)

    def __len__(self) -> int:
        return len(self.arrays["t"])

    def metrics(self, t_from: float = 0.0) -> Metrics:
        """Max and RMS |e_cg|, peak a_y [g], peak side slip [deg], peak steering and rate."""
        a = self.arrays
        sel = a["t"] >= t_from
        e = np.abs(a["e_cg"][sel])
        return Metrics(
            max_error_m=float(e.max()),
            rms_error_m=float(math.sqrt(np.mean(e * e))),
            peak_ay_g=float(np.abs(a["a_y"][sel]).max() / G),
            peak_beta_deg=float(np.degrees(np.abs(a["beta"][sel]).max())),
            peak_steer_rad=float(np.abs(a["delta"][sel]).max()),
            peak_steer_rate_radps=float(np.abs(a["delta_rate"][sel]).max()),
        )

    def to_csv(self, path: str | Path, columns: list[str] | None = None) -> Path:
        """Write the arrays as CSV with a ``name_unit`` header."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        cols = columns or [c for c in FIELDS if c in self.arrays]
        header = [f"{c}_{FIELDS[c][0].replace('/', 'p').replace('^2', '2')}"
                  if c in FIELDS else c for c in cols]
        data = np.column_stack([self.arrays[c] for c in cols])
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(data.tolist())
        return path
