"""Sensitivity studies of the CPC design (Fig. 5: speed, Fig. 10: friction) and a gain schedule.

A fixed design run on another plant keeps R_r and T_r and schedules K_e by eq. (11); a
"redesign" calls :func:`design_cpc` at each point. All arrays are SI (speeds also in km/h).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from swerve.control.design.cpc_design import CPCDesign, analyse, design_cpc
from swerve.control.design.frequency import GRID_HZ, TWO_PI
from swerve.control.design.inputs import as_actuator, as_vehicle, check_mu, check_speed
from swerve.control.design.lateral_loop import input_summary, lateral_summary
from swerve.control.design.preview import preview_bandwidth, preview_summary
from swerve.control.design.specs import CPCSpecs
from swerve.control.design.yaw_loop import LAG_CORNER, yaw_summary
from swerve.errors import DesignError
from swerve.units import kmh_to_mps, mps_to_kmh

SPEEDS_KMH = tuple(float(x) for x in range(50, 131, 10))
"""Fig. 5's speed range, 50-130 km/h."""
MUS = (0.2, 0.4, 0.6, 0.8, 1.0)
"""Fig. 10's friction values."""

_ROWS = (
    ("yaw_crossover_hz", "yaw_loop", "crossover_hz"),
    ("yaw_phase_margin_deg", "yaw_loop", "phase_margin_deg"),
    ("yaw_gain_margin_db", "yaw_loop", "gain_margin_db"),
    ("yaw_bandwidth_hz", "yaw_loop", "bandwidth_hz"),
    ("lateral_crossover_hz", "lateral_loop", "crossover_hz"),
    ("lateral_phase_margin_deg", "lateral_loop", "phase_margin_deg"),
    ("K_e", "lateral_loop", "K_e"),
    ("input_crossover_hz", "input_loop", "crossover_hz"),
    ("input_phase_margin_deg", "input_loop", "phase_margin_deg"),
    ("input_gain_margin_db", "input_loop", "gain_margin_db"),
    ("max_pole_real", "input_loop", "max_pole_real"),
)


def _collect(summaries: list[dict]) -> dict:
    out = {k: np.array([s[b][f] for s in summaries], dtype=float) for k, b, f in _ROWS}
    out["stable"] = np.array([s["input_loop"]["stable"] for s in summaries], dtype=bool)
    return out


def speed_sensitivity(design: CPCDesign, speeds_kmh: Sequence[float] = SPEEDS_KMH,
                      redesign: bool = True) -> dict:
    """Fig. 5 study: the fixed design (K_e by eq. 11) at each speed, and a design per speed."""
    sp = np.asarray(speeds_kmh, dtype=float)
    fixed = [analyse(design, v=kmh_to_mps(x)) for x in sp]
    f = _collect(fixed)
    f["T_r_s"] = np.full(sp.shape, design.T_r)
    f["valid_bandwidth_hz"] = np.array([a["preview"]["valid_bandwidth_hz"] for a in fixed])
    f["T_r_refit_s"] = np.array([a["preview"]["T_r_refit_s"] for a in fixed])
    f["valid_bandwidth_refit_hz"] = np.array(
        [a["preview"]["valid_bandwidth_refit_hz"] for a in fixed])
    out = {"speeds_kmh": sp, "design_speed_kmh": mps_to_kmh(design.v), "mu": design.mu, "fixed": f}
    if redesign:
        ds = [design_cpc(design.vehicle, design.actuator, kmh_to_mps(x), design.mu, design.specs)
              for x in sp]
        r = _collect([{"yaw_loop": d.yaw_loop, "lateral_loop": d.lateral_loop,
                       "input_loop": d.input_loop} for d in ds])
        r["T_r_s"] = np.array([d.T_r for d in ds])
        r["valid_bandwidth_hz"] = np.array([d.f_bw for d in ds])
        r["T_min_s"] = np.array([d.T_min for d in ds])
        r["K_e_ref"] = np.array([d.K_e_ref for d in ds])
        r["lateral_relaxed"] = np.array([d.lateral_loop["relaxed"] for d in ds], dtype=bool)
        out["redesign"] = r
    return out


def preview_responses(design: CPCDesign, speeds_kmh: Sequence[float] = SPEEDS_KMH,
                      f_hz: np.ndarray | None = None) -> dict:
    """Fig. 5 curves: G_rho^CL / v^2 of the fixed design at each speed, and 1/s^2 e^{-s T_r}."""
    f = GRID_HZ if f_hz is None else np.asarray(f_hz, dtype=float)
    w = TWO_PI * f
    s = 1j * w
    g = np.array([design.loops(v=kmh_to_mps(x)).preview_ratio(w) / s**2 for x in speeds_kmh])
    return {"f_hz": f, "speeds_kmh": np.asarray(speeds_kmh, dtype=float), "G_cl_over_v2": g,
            "double_integrator": 1.0 / s**2, "delay_model": np.exp(-s * design.T_r) / s**2,
            "T_r_s": design.T_r}


def friction_sensitivity(design: CPCDesign, mus: Sequence[float] = MUS,
                         f_hz: np.ndarray | None = None) -> dict:
    """Fig. 10 study: e_cg / r_ref (both loops closed) for each mu with the design's controller."""
    f = GRID_HZ if f_hz is None else np.asarray(f_hz, dtype=float)
    w = TWO_PI * f
    m = np.asarray(mus, dtype=float)
    loops = [design.loops(mu=x) for x in m]
    summ = [analyse(design, mu=x) for x in m]
    out = _collect(summ)
    out.update({
        "mus": m,
        "design_mu": design.mu,
        "speed_kmh": mps_to_kmh(design.v),
        "f_hz": f,
        "e_per_rref": np.array([lp.error_per_rref(w) for lp in loops]),
        "e_per_rho": np.array([lp.error_per_rho(w, design.T_r, both=True) for lp in loops]),
        "valid_bandwidth_hz": np.array([a["preview"]["valid_bandwidth_hz"] for a in summ]),
        "T_r_refit_s": np.array([a["preview"]["T_r_refit_s"] for a in summ]),
    })
    return out


def robust_T_min(vehicle, actuator, v: float, mu_range: tuple[float, float], n: int = 9,
                 specs: CPCSpecs | None = None, design: CPCDesign | None = None,
                 detail: bool = False):
    """max of T_min over mu in mu_range: per-mu designs, or ``design``'s fixed controller."""
    lo, hi = (check_mu(x) for x in mu_range)
    if hi < lo:
        raise DesignError(f"mu_range must be (low, high), got {mu_range!r}")
    if n < 1:
        raise DesignError(f"n must be >= 1, got {n!r}")
    mus = np.linspace(lo, hi, n) if hi > lo else np.array([lo])
    tm = []
    for mu in mus:
        if design is None:
            tm.append(design_cpc(vehicle, actuator, v, float(mu), specs).T_min)
        else:
            try:
                fb = preview_bandwidth(design.loops(v=v, mu=float(mu)), design.T_r,
                                       design.specs.preview_error)
            except DesignError:
                fb = 0.0
            tm.append(math.inf if fb <= 0.0 else 1.0 / fb)
    tm = np.array(tm)
    worst = float(np.max(tm))
    if detail:
        return {"T_min_s": worst, "mus": mus, "T_min_per_mu_s": tm,
                "worst_mu": float(mus[int(np.argmax(tm))])}
    return worst


def _field(d: CPCDesign, f: str) -> float:
    """A design's value of a scheduled field; no series term = zero and pole at LAG_CORNER w_c."""
    if f in ("lead_zero", "lead_pole") and d.lead_zero is None:
        return LAG_CORNER * TWO_PI * d.yaw_loop["crossover_hz"]
    return float(getattr(d, f))


class GainSchedule:
    """Designs on a (speed, mu) grid; :meth:`at` interpolates the gains bilinearly.

    R_r's series term (s/z + 1)/(s/p + 1) is interpolated as its zero and pole; a design
    without one enters as z = p (an exact cancellation) at LAG_CORNER w_c, so neighbouring
    designs with and without a boost blend continuously.
    """

    FIELDS = ("kp", "ki", "leak", "lead_zero", "lead_pole", "T_r", "T_min", "K_e_ref", "f_z",
              "f_p")

    def __init__(self, vehicle, actuator=None,
                 speeds: Sequence[float] = tuple(kmh_to_mps(x) for x in (30, 60, 90, 120, 160)),
                 mus: Sequence[float] = (0.3, 0.6, 1.0), specs: CPCSpecs | None = None) -> None:
        self.vehicle = as_vehicle(vehicle)
        self.actuator = as_actuator(actuator)
        self.specs = CPCSpecs() if specs is None else specs
        self.speeds = np.array(sorted(check_speed(x) for x in speeds), dtype=float)
        self.mus = np.array(sorted(check_mu(x) for x in mus), dtype=float)
        if len(np.unique(self.speeds)) != len(self.speeds) or len(np.unique(self.mus)) != len(
                self.mus):
            raise DesignError("GainSchedule: speeds and mus must be distinct values")
        self.designs = [[design_cpc(self.vehicle, self.actuator, v, mu, self.specs)
                         for mu in self.mus] for v in self.speeds]
        self.table = {f: np.array([[_field(d, f) for d in row] for row in self.designs])
                      for f in self.FIELDS}

    @staticmethod
    def _weights(grid: np.ndarray, x: float) -> tuple[int, int, float, bool]:
        xc = float(np.clip(x, grid[0], grid[-1]))
        if len(grid) == 1:
            return 0, 0, 0.0, xc != x
        j = int(np.clip(np.searchsorted(grid, xc) - 1, 0, len(grid) - 2))
        t = (xc - grid[j]) / (grid[j + 1] - grid[j])
        return j, j + 1, t, xc != x

    def gains(self, v: float, mu: float) -> dict:
        """Bilinearly interpolated kp, ki, leak, T_r, T_min, K_e_ref (at v), f_z, f_p."""
        v, mu = check_speed(v), check_mu(mu)
        i0, i1, tv, cv = self._weights(self.speeds, v)
        j0, j1, tm, cm = self._weights(self.mus, mu)
        out = {}
        for f, tab in self.table.items():
            a = (1 - tm) * tab[i0, j0] + tm * tab[i0, j1]
            b = (1 - tm) * tab[i1, j0] + tm * tab[i1, j1]
            out[f] = float((1 - tv) * a + tv * b)
        out["clamped"] = bool(cv or cm)
        return out

    def at(self, v: float, mu: float) -> CPCDesign:
        """A CPCDesign with interpolated gains (v_ref = v), its loops measured at (v, mu)."""
        g = self.gains(v, mu)
        d0 = self.designs[0][0]
        d = replace(
            d0, v=float(v), mu=float(mu), kp=g["kp"], ki=g["ki"], leak=g["leak"],
            lead_zero=g["lead_zero"], lead_pole=g["lead_pole"], T_r=g["T_r"], T_min=g["T_min"],
            f_bw=1.0 / g["T_min"], K_e_ref=g["K_e_ref"], f_z=g["f_z"], f_p=g["f_p"],
            v_ref=float(v), yaw_loop={}, preview={}, lateral_loop={}, input_loop={}, notes=[],
        )
        loops = d.loops()
        ys = yaw_summary(loops)
        ps = preview_summary(loops, d.T_r, d.f_bw, d.specs)
        try:
            ps["evaluated_valid_bandwidth_hz"] = preview_bandwidth(loops, d.T_r,
                                                                   d.specs.preview_error)
        except DesignError:
            ps["evaluated_valid_bandwidth_hz"] = math.nan
        notes = [
            f"gains interpolated (bilinear in v, mu) from a GainSchedule over "
            f"{mps_to_kmh(self.speeds[0]):.0f}-{mps_to_kmh(self.speeds[-1]):.0f} km/h x mu "
            f"{self.mus[0]:g}-{self.mus[-1]:g}"
            + (" (clamped to the grid)" if g["clamped"] else "")
        ]
        return replace(d, yaw_loop=ys, preview=ps,
                       lateral_loop=lateral_summary(loops, d.K_e_ref, d.v_ref),
                       input_loop=input_summary(loops), notes=notes)
