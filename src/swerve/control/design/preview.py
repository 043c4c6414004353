"""Step 2 of the CPC design: the preview time T_r and its valid bandwidth f_bw (eq. 6-9).

With the yaw loop R_r closed, G_rho^CL is the response of the vehicle's own lateral
displacement to the curvature rho (r_ref = v rho), G_rho = v^2 / s^2 the ideal one. The
preview F_rho = e^{s T_r} is kept *outside* G_rho^CL (eq. 9): T_r is fitted to the phase lag of
G_rho^CL / G_rho (eq. 7-8), and f_bw is the first frequency where the residual
|e^{s T_r} G_rho^CL - G_rho| / |G_rho| reaches ``specs.preview_error``; T_min = 1 / f_bw.
"""

from __future__ import annotations

import math

import numpy as np

from swerve.control.design.frequency import GRID_HZ, GRID_W, TWO_PI, first_crossing
from swerve.control.design.loops import CPCLoops, hz
from swerve.control.design.specs import CPCSpecs
from swerve.errors import DesignError

N_FIT = 200
"""Linear-spaced points of the T_r least-squares phase fit."""


def fit_preview_time(loops: CPCLoops, band_hz: tuple[float, float]) -> float:
    """T_r: least squares of arg(G_rho^CL / G_rho) against -w T_r on a linear grid (eq. 7-8)."""
    lo, hi = band_hz
    wf = TWO_PI * np.linspace(lo, hi, N_FIT)
    ph = np.unwrap(np.angle(loops.preview_ratio(wf)))
    ph -= TWO_PI * np.round(ph[0] / TWO_PI)
    return float(-np.sum(wf * ph) / np.sum(wf * wf))


def preview_error(loops: CPCLoops, T_r: float, w: np.ndarray = GRID_W) -> np.ndarray:
    """|e^{s T_r} G_rho^CL - G_rho| / |G_rho| (eq. 9, yaw loop only)."""
    w = np.asarray(w, dtype=float)
    return np.abs(loops.preview_ratio(w) * np.exp(1j * w * T_r) - 1.0)


def preview_bandwidth(loops: CPCLoops, T_r: float, threshold: float) -> float:
    """Highest f [Hz] with the preview error (eq. 9) below ``threshold`` on all of [0.01 Hz, f]."""
    err = preview_error(loops, T_r)
    if err[0] >= threshold:
        raise DesignError(
            f"preview: the relative tracking error is {err[0]:.3f} already at {GRID_HZ[0]:g} Hz, "
            f"above specs.preview_error = {threshold:g} (yaw loop too slow or leak too large)"
        )
    wx = first_crossing(err, threshold, GRID_W, lambda x: preview_error(loops, T_r, x))
    return hz(wx) if math.isfinite(wx) else float(GRID_HZ[-1])


def design_preview(loops: CPCLoops, specs: CPCSpecs, yaw: dict) -> dict:
    """T_r fit (eq. 7-8) and valid bandwidth f_bw; band edge iterated to f_bw if not given."""
    lo, hi = specs.fit_band_hz
    iterated = hi is None
    cap = {"crossover": yaw["crossover_hz"], "bandwidth": yaw["bandwidth_hz"],
           "none": math.inf}[specs.f_bw_cap]
    f_hi = min(yaw["crossover_hz"], cap) if iterated else hi
    T_r = f_prev = f_bw = math.nan
    for _ in range(60 if iterated else 1):
        T_r = fit_preview_time(loops, (lo, max(f_hi, 2.0 * lo)))
        f_prev = preview_bandwidth(loops, T_r, specs.preview_error)
        f_bw = min(f_prev, cap)
        if not iterated or abs(f_bw - f_hi) <= 1e-5 * f_hi:
            break
        f_hi = f_bw
    band = (lo, max(f_hi, 2.0 * lo))
    T_r_fit = T_r
    if T_r < 0.0:  # the response leads the curvature: no preview, the bandwidth at T_r = 0
        T_r = 0.0
        f_prev = preview_bandwidth(loops, T_r, specs.preview_error)
        f_bw = min(f_prev, cap)
    limited = "preview error" if f_prev <= cap else f"yaw-loop {specs.f_bw_cap}"
    return dict(T_r=T_r, T_r_fit=T_r_fit, f_bw=f_bw, f_bw_preview=f_prev, band=band,
                limited=limited, cap=cap)


def preview_summary(loops: CPCLoops, T_r: float, f_bw: float, specs: CPCSpecs,
                    band: tuple[float, float] | None = None, f_bw_preview: float | None = None,
                    limited: str | None = None) -> dict:
    """The preview result block: T_r, f_bw, T_min and how they were obtained."""
    d = {
        "T_r_s": T_r,
        "valid_bandwidth_hz": f_bw,
        "T_min_s": 1.0 / f_bw,
        "preview_distance_m": loops.v * T_r,
        "preview_error": specs.preview_error,
        "convention": "F_rho = e^{s T_r} outside G_rho^CL: e = (e^{s T_r} G_rho^CL - G_rho) rho",
    }
    if f_bw > 0.0 and math.isfinite(f_bw):
        w = np.array([math.pi * f_bw])  # 0.5 f_bw, yaw loop alone (1/(1 + L_e) cancels)
        e1 = abs(loops.error_per_rho(w, T_r, both=False)[0])
        e0 = abs(loops.error_per_rho(w, 0.0, both=False)[0])
        d["half_band_error_ratio"] = e1 / e0
        d["half_band_error_ratio_spec"] = specs.half_band_error_ratio
    if band is not None:
        d["fit_band_hz"] = [band[0], band[1]]
    if f_bw_preview is not None:
        d["preview_error_bandwidth_hz"] = f_bw_preview
    if limited is not None:
        d["limited_by"] = limited
    return d


def _preview_notes(p: dict, specs: CPCSpecs) -> list[str]:
    """How T_r and f_bw were obtained (eq. 7-9), and why T_r was clamped or f_bw capped."""
    notes = [
        f"preview: T_r from a least-squares fit of arg(G_rho^CL/G_rho) = -w T_r over "
        f"{p['band'][0]:g}-{p['band'][1]:.3f} Hz "
        + ("(upper edge iterated to f_bw)" if specs.fit_band_hz[1] is None else "(given)")
        + f"; f_bw = first f where |e^(s T_r) G_rho^CL - G_rho|/|G_rho| reaches "
        f"{specs.preview_error:g}"
        + ("" if specs.f_bw_cap == "none" else f" and at most the yaw loop's {specs.f_bw_cap} "
           f"({p['cap']:.3f} Hz)")
        + f"; limited by the {p['limited']}; F_rho outside G_rho^CL (eq. 9)"
    ]
    if p["T_r_fit"] < 0.0:
        notes.append(
            f"preview time clamped to 0 (fit {p['T_r_fit']:.3f} s): at low speed the CoG's "
            f"kinematic side slip (beta = l_r rho) makes the lateral response lead the "
            f"curvature, and a preview can only read ahead (a negative T_r would start every "
            f"manoeuvre before it was planned); the lead is left to the lateral loop, and "
            f"f_bw is the preview-error bandwidth at T_r = 0"
        )
    if p["limited"] != "preview error":
        notes.append(
            f"f_bw capped at the yaw loop's {specs.f_bw_cap} ({p['cap']:.3f} Hz) below the "
            f"preview-error bandwidth ({p['f_bw_preview']:.3f} Hz): past the crossover "
            f"|L_r| < 1 and the feedback no longer acts, so the delay-like G_rho^CL there is "
            f"the open-loop model's, fed forward blindly (a slow actuator gives a longer but "
            f"cleaner delay, which the error criterion alone would reward)"
        )
    return notes


def preview_step(yaw_loops: CPCLoops, specs: CPCSpecs, yaw: dict,
                 notes: list[str]) -> tuple[dict, dict]:
    """Step 2 (eq. 6-9): T_r and f_bw on the closed yaw loop, their summary; notes appended."""
    p = design_preview(yaw_loops, specs, yaw)
    ps = preview_summary(yaw_loops, p["T_r"], p["f_bw"], specs, p["band"], p["f_bw_preview"],
                         p["limited"])
    notes.extend(_preview_notes(p, specs))
    return p, ps


__all__ = ["N_FIT", "design_preview", "fit_preview_time", "preview_bandwidth", "preview_error",
           "preview_step", "preview_summary"]
