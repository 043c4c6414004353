"""Plots of a CPC design: Fig. 4 (yaw tunings), Fig. 5 (speed), Fig. 10 (friction), loop Bodes."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from swerve.control.design import TWO_PI, CPCDesign, pi_for_crossover  # noqa: E402
from swerve.control.design.frequency import GRID_HZ, GRID_W, margins  # noqa: E402
from swerve.control.design.sensitivity import (  # noqa: E402
    MUS,
    SPEEDS_KMH,
    friction_sensitivity,
    preview_responses,
    speed_sensitivity,
)
from swerve.units import mps_to_kmh  # noqa: E402

F_LO, F_HI = 0.02, 10.0
"""Frequency range of the Bode plots [Hz]."""
TUNING_SCALES = (0.5, 0.75, 1.0)
"""Fig. 4: yaw crossover scaled by these factors (same PI shape)."""


def _db(x):
    return 20.0 * np.log10(np.abs(x))


def _phase_deg(x):
    return np.degrees(np.unwrap(np.angle(x)))


def _band(f):
    return (f >= F_LO) & (f <= F_HI)


def _title(design: CPCDesign) -> str:
    a = design.actuator
    return (f"{design.vehicle.name}, {mps_to_kmh(design.v):.0f} km/h, mu {design.mu:g}, "
            f"actuator {a.natural_freq_hz:g} Hz / {a.damping:g} / {a.delay_s:g} s")


def _phase_from(x, ref_deg: float):
    """Unwrapped phase shifted by whole turns so its first point is nearest ``ref_deg``."""
    p = _phase_deg(x)
    return p - 360.0 * np.round((p[0] - ref_deg) / 360.0)


def _tuning(design: CPCDesign, scale: float):
    """The design's yaw loop with its crossover scaled (same zero and leak ratios)."""
    ys = design.yaw_loop
    wc = TWO_PI * ys["crossover_hz"] * scale
    n = ys.get("zero_ratio") or ys["zero_hz"] / ys["crossover_hz"]
    kp, ki, leak, zl, pl = pi_for_crossover(
        design.vehicle, design.actuator, design.v, design.mu, wc, n, design.specs.leak_ratio,
        ys.get("lead_ratio") or 1.0)
    return replace(design.loops(), kp=kp, ki=ki, leak=leak, lead_zero=zl, lead_pole=pl, K_e=0.0)


def plot_fig4(design: CPCDesign, path: Path) -> Path:
    """Fig. 4: G_rho^CL for several yaw tunings against v^2/s^2 and the e^{-s T_r} model."""
    f = GRID_HZ[_band(GRID_HZ)]
    w, s = TWO_PI * f, 1j * TWO_PI * f
    v2 = design.v**2
    fig, (am, ap) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for k in TUNING_SCALES:
        lp = _tuning(design, k)
        g = lp.preview_ratio(w) * v2 / s**2
        lab = f"yaw crossover x{k:g} ({design.yaw_loop['crossover_hz'] * k:.2f} Hz)"
        am.semilogx(f, _db(g), label=lab)
        ap.semilogx(f, _phase_from(g, -180.0), label=lab)
    am.semilogx(f, _db(v2 / s**2), "k--", label=r"$G_\rho = v^2/s^2$")
    ap.semilogx(f, -180.0 - np.degrees(w * design.T_r), "k:",
                label=rf"$v^2/s^2\,e^{{-sT_r}}$, $T_r$ = {design.T_r:.3f} s")
    for ax in (am, ap):
        ax.axvline(design.f_bw, color="grey", lw=0.8)
        ax.grid(True, which="both", alpha=0.3)
    am.text(design.f_bw, am.get_ylim()[0], f" f_bw {design.f_bw:.2f} Hz", va="bottom",
            fontsize=8, color="grey")
    am.set_ylabel("|G_rho^CL| [dB re 1 m^2]")
    ap.set_ylabel("phase [deg]")
    ap.set_xlabel("frequency [Hz]")
    ap.set_ylim(-540, -90)
    am.legend(fontsize=8)
    ap.legend(fontsize=8, loc="lower left")
    am.set_title("Fig. 4: curvature -> lateral displacement, yaw loop only\n" + _title(design),
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_fig5(design: CPCDesign, path: Path, speeds_kmh=SPEEDS_KMH) -> Path:
    """Fig. 5: G_rho^CL / v^2 of the fixed design at 50-130 km/h, with the delay model."""
    f = GRID_HZ[_band(GRID_HZ)]
    r = preview_responses(design, speeds_kmh, f)
    fig, (am, ap) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    cmap = plt.get_cmap("viridis")
    for i, (kmh, g) in enumerate(zip(r["speeds_kmh"], r["G_cl_over_v2"], strict=True)):
        c = cmap(i / max(1, len(speeds_kmh) - 1))
        am.semilogx(f, _db(g), color=c, label=f"{kmh:.0f} km/h")
        ap.semilogx(f, _phase_from(g, -180.0), color=c, label=f"{kmh:.0f} km/h")
    am.semilogx(f, _db(r["double_integrator"]), "k--", label="1/s^2")
    ap.semilogx(f, -180.0 - np.degrees(TWO_PI * f * design.T_r), "k:",
                label=f"1/s^2 e^(-s T_r), T_r = {design.T_r:.3f} s")
    for ax in (am, ap):
        ax.axvline(design.f_bw, color="grey", lw=0.8)
        ax.grid(True, which="both", alpha=0.3)
    am.set_ylabel("|G_rho^CL / v^2| [dB re 1 s^2]")
    ap.set_ylabel("phase [deg]")
    ap.set_xlabel("frequency [Hz]")
    ap.set_ylim(-540, -90)
    am.legend(fontsize=7, ncol=2)
    ap.legend(fontsize=7, loc="lower left", ncol=2)
    am.set_title(f"Fig. 5: speed sensitivity of the {mps_to_kmh(design.v):.0f} km/h design "
                 f"(normalised by v^2)\n" + _title(design), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_speed_summary(design: CPCDesign, path: Path, speeds_kmh=SPEEDS_KMH) -> Path:
    """f_bw, T_r and margins against speed: fixed design (eq. 11) vs a design per speed."""
    st = speed_sensitivity(design, speeds_kmh, redesign=True)
    sp, fx, rd = st["speeds_kmh"], st["fixed"], st["redesign"]
    fig, ax = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    ax[0, 0].plot(sp, fx["valid_bandwidth_hz"], "o-", label="fixed design, its T_r")
    ax[0, 0].plot(sp, fx["valid_bandwidth_refit_hz"], "s--", label="fixed design, T_r refitted")
    ax[0, 0].plot(sp, rd["valid_bandwidth_hz"], "^-", label="design per speed")
    ax[0, 0].set_ylabel("valid bandwidth f_bw [Hz]")
    ax[0, 1].plot(sp, fx["T_r_s"], "o-", label="fixed design")
    ax[0, 1].plot(sp, fx["T_r_refit_s"], "s--", label="fixed design, refitted")
    ax[0, 1].plot(sp, rd["T_r_s"], "^-", label="design per speed")
    ax[0, 1].set_ylabel("preview time T_r [s]")
    ax[1, 0].plot(sp, fx["yaw_phase_margin_deg"], "o-", label="yaw PM, fixed")
    ax[1, 0].plot(sp, fx["input_phase_margin_deg"], "s--", label="input-loop PM, fixed")
    ax[1, 0].plot(sp, fx["lateral_phase_margin_deg"], "d:", label="lateral PM, fixed")
    ax[1, 0].plot(sp, rd["input_phase_margin_deg"], "^-", label="input-loop PM, per speed")
    ax[1, 0].set_ylabel("phase margin [deg]")
    ax[1, 1].plot(sp, fx["yaw_gain_margin_db"], "o-", label="yaw GM, fixed")
    ax[1, 1].plot(sp, fx["input_gain_margin_db"], "s--", label="input-loop GM, fixed")
    ax[1, 1].plot(sp, rd["input_gain_margin_db"], "^-", label="input-loop GM, per speed")
    ax[1, 1].set_ylabel("gain margin [dB]")
    for a in ax.flat:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    for a in ax[1]:
        a.set_xlabel("speed [km/h]")
    fig.suptitle(f"Speed sensitivity: {mps_to_kmh(design.v):.0f} km/h design with K_e by eq. "
                 f"(11) vs a design per speed\n" + _title(design), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_fig10(design: CPCDesign, path: Path, mus=MUS) -> Path:
    """Fig. 10: e_cg / r_ref, both loops closed, for each mu with the design's controller."""
    f = GRID_HZ[_band(GRID_HZ)]
    r = friction_sensitivity(design, mus, f)
    fig, (am, ap) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    cmap = plt.get_cmap("plasma")
    for i, (mu, g, ok) in enumerate(zip(r["mus"], r["e_per_rref"], r["stable"], strict=True)):
        c = cmap(0.85 * i / max(1, len(mus) - 1))
        lab = f"mu = {mu:g}" + ("" if ok else " (UNSTABLE)")
        am.semilogx(f, _db(g), color=c, label=lab)
        ap.semilogx(f, _phase_from(g, -90.0), color=c, label=lab)
    for ax in (am, ap):
        ax.grid(True, which="both", alpha=0.3)
    am.set_ylabel("|e_cg / r_ref| [dB re 1 m s/rad]")
    ap.set_ylabel("phase [deg]")
    ap.set_xlabel("frequency [Hz]")
    am.legend(fontsize=8)
    am.set_title(f"Fig. 10: friction sensitivity, reference yaw rate -> e_cg (both loops), "
                 f"controller designed at mu = {design.mu:g}\n" + _title(design), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _loop_phase(L):
    """Unwrapped phase [deg] on the branch where it lies in [-360, 0) at the first |L| < 1."""
    p = _phase_deg(L)
    below = np.nonzero(np.abs(L) < 1.0)[0]
    i = int(below[0]) if below.size else 0
    return p - 360.0 * np.floor(p[i] / 360.0) - 360.0


def _bode_with_margins(am, ap, f, L, m, label, color):
    """Bode of a loop with its crossover (circle) and GM phase crossover (square) marked."""
    text = label
    am.semilogx(f, _db(L), color=color, label=label)
    ap.semilogx(f, _loop_phase(L), color=color, label=label)
    if math.isfinite(m.crossover):
        fc = m.crossover / TWO_PI
        am.plot([fc], [0.0], "o", color=color)
        text += f"\n  f_c = {fc:.2f} Hz, PM = {m.phase_margin_deg:.1f} deg"
    if math.isfinite(m.phase_crossover):
        fp = m.phase_crossover / TWO_PI
        am.plot([fp], [-m.gain_margin_db], "s", color=color)
        text += f"\n  GM = {m.gain_margin_db:.1f} dB at {fp:.2f} Hz"
    return text


def _margin_box(ax, texts):
    ax.text(0.99, 0.97, "\n".join(texts), transform=ax.transAxes, ha="right", va="top",
            fontsize=7.5, bbox=dict(boxstyle="round", fc="white", ec="0.7", alpha=0.9))


def plot_yaw_loop(design: CPCDesign, path: Path) -> Path:
    """Bode and Nyquist of the yaw-rate open loop with crossover, PM and GM annotated."""
    lp = design.loops()
    sel = _band(GRID_HZ)
    f, w = GRID_HZ[sel], GRID_W[sel]
    L = lp.yaw(w)
    m = margins(lp.yaw(GRID_W), GRID_W, lp.yaw)
    fig = plt.figure(figsize=(12, 6))
    am = fig.add_subplot(2, 2, 1)
    ap = fig.add_subplot(2, 2, 3, sharex=am)
    an = fig.add_subplot(1, 2, 2)
    box = _bode_with_margins(am, ap, f, L, m, "L_r = R_r G_steer r/delta_w", "C0")
    _margin_box(am, [box])
    T = L / (1.0 + L)
    am.semilogx(f, _db(T), "C2", lw=0.9,
                label=f"T = r/r_ref (-3 dB at {design.yaw_loop['bandwidth_hz']:.2f} Hz)")
    am.semilogx(f, _db(1.0 / (1.0 + L)), "C3", lw=0.9,
                label=f"S (peak {design.yaw_loop['sensitivity_peak_db']:.1f} dB)")
    am.axhline(0.0, color="k", lw=0.6)
    ap.axhline(-180.0, color="k", lw=0.6)
    am.set_ylabel("magnitude [dB]")
    ap.set_ylabel("phase of L_r [deg]")
    ap.set_xlabel("frequency [Hz]")
    am.set_ylim(-40, 35)
    am.legend(fontsize=7, loc="lower left")
    for ax in (am, ap):
        ax.grid(True, which="both", alpha=0.3)
    Lf = lp.yaw(GRID_W)
    an.plot(Lf.real, Lf.imag, "C0", label="L_r(j w), w > 0")
    an.plot(Lf.real, -Lf.imag, "C0", ls=":", lw=0.8, label="w < 0")
    th = np.linspace(0, TWO_PI, 200)
    an.plot(np.cos(th), np.sin(th), "k", lw=0.5, label="unit circle")
    an.plot([-1], [0], "rx", ms=10, label="-1")
    if math.isfinite(m.phase_crossover):
        an.plot([-10 ** (-m.gain_margin_db / 20)], [0], "s", color="C1",
                label=f"GM {m.gain_margin_db:.1f} dB")
    if math.isfinite(m.crossover):
        lc = lp.yaw(np.array([m.crossover]))[0]
        an.plot([lc.real], [lc.imag], "o", color="C1", label=f"PM {m.phase_margin_deg:.1f} deg")
    an.set_xlim(-2.5, 1.5)
    an.set_ylim(-2.5, 1.5)
    an.set_aspect("equal")
    an.grid(True, alpha=0.3)
    an.set_xlabel("Re L_r [-]")
    an.set_ylabel("Im L_r [-]")
    an.legend(fontsize=7, loc="lower right")
    an.set_title("Nyquist (exact delay)", fontsize=9)
    ys = design.yaw_loop
    fig.suptitle(f"Yaw-rate loop: kp = {ys['kp']:.4f} s, ki = {ys['ki']:.3f}, leak = "
                 f"{ys['leak']:.3f} rad/s\n" + _title(design), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_outer_loops(design: CPCDesign, path: Path) -> Path:
    """Bode of the lateral loop (yaw loop closed) and of the loop broken at the steering input."""
    lp = design.loops()
    sel = _band(GRID_HZ)
    f, w = GRID_HZ[sel], GRID_W[sel]
    fig, (am, ap) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    boxes = []
    for fun, lab, c in ((lp.lateral, "L_e: delta_e -> e_cg, yaw loop closed", "C0"),
                        (lp.input_loop, "L_in: broken at the steering command", "C1")):
        m = margins(fun(GRID_W), GRID_W, fun)
        boxes.append(_bode_with_margins(am, ap, f, fun(w), m, lab, c))
    _margin_box(am, boxes)
    am.axhline(0.0, color="k", lw=0.6)
    for k in (-180.0, -540.0):
        ap.axhline(k, color="k", lw=0.6)
    am.set_ylim(-40, 60)
    am.set_ylabel("magnitude [dB]")
    ap.set_ylabel("phase [deg]")
    ap.set_xlabel("frequency [Hz]")
    am.legend(fontsize=8, loc="lower left")
    for ax in (am, ap):
        ax.grid(True, which="both", alpha=0.3)
    ll = design.lateral_loop
    am.set_title(f"Lateral and input loops: K_e = {ll['K_e']:.3f} rad/(m s), f_z = "
                 f"{ll['f_z_hz']:.3f} Hz, f_p = {ll['f_p_hz']:.3f} Hz\n" + _title(design),
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_design(design: CPCDesign, out_dir) -> list[Path]:
    """Write the design PNGs (Fig. 4, 5, 10 equivalents, loop plots) and return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [
        plot_fig4(design, out / "design_fig4_yaw_tunings.png"),
        plot_fig5(design, out / "design_fig5_speed.png"),
        plot_speed_summary(design, out / "design_speed_summary.png"),
        plot_fig10(design, out / "design_fig10_friction.png"),
        plot_yaw_loop(design, out / "design_yaw_loop.png"),
        plot_outer_loops(design, out / "design_outer_loops.png"),
    ]
