"""Figures and tables of ``swerve validate`` (the paper's Figs. 12-15, plus ISO 3888-1)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from swerve.control.trackers import DEFAULT_TRACKER  # noqa: E402
from swerve.units import G  # noqa: E402


def _colours(names):
    return {n: f"C{i}" for i, n in enumerate(names)}


def plot_max_error(rows, maneuver: str, out_png: Path, title: str) -> Path:
    """Max |e_cg| against speed, one line per controller (Figs. 12 and 14)."""
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    col = _colours(ctrls)
    fig, ax = plt.subplots(figsize=(8, 4.6), constrained_layout=True)
    for c in ctrls:
        rr = [r for r in rows if r["controller"] == c and r["maneuver"] == maneuver]
        if not rr:
            continue
        ax.plot([r["speed_kmh"] for r in rr],
                [100 * r["max_error_m"] if r["max_error_m"] is not None else np.nan for r in rr],
                "o-",
                color=col[c], label=c, lw=2.2 if c in ("cpc", DEFAULT_TRACKER) else 1.2)
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("max |e_cg| [cm]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png


def plot_histories(results: dict, out_png: Path, title: str) -> Path:
    """Steering, lateral acceleration and e_cg against distance, one line per controller."""
    ctrls = list(results)
    col = _colours(ctrls)
    fig, ax = plt.subplots(3, 1, figsize=(10, 9), sharex=True, constrained_layout=True)
    for c, res in results.items():
        a = res.arrays
        s = a["s"]
        lw = 2.0 if c in ("cpc", DEFAULT_TRACKER) else 1.0
        ax[0].plot(s, np.degrees(a["delta"]), color=col[c], lw=lw, label=c)
        ax[1].plot(s, a["a_y"] / G, color=col[c], lw=lw, label=c)
        ax[2].plot(s, 100 * a["e_cg"], color=col[c], lw=lw, label=c)
    ax[0].set_ylabel("road-wheel angle [deg]")
    ax[1].set_ylabel("a_y [g]")
    ax[2].set_ylabel("e_cg [cm]")
    ax[2].set_xlabel("distance along the path s [m]")
    for a in ax:
        a.grid(True, alpha=0.3)
    ax[0].legend(fontsize=8, ncol=4)
    ax[0].set_title(title)
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png


ISO_TITLES = {
    "iso3888-1": "ISO 3888-1 double lane change on two eq. (15) lane changes at T_min",
    "iso3888-2": "ISO 3888-2 obstacle avoidance on two eq. (15) lane changes at T_min",
}
"""Each ISO course's figure title: what the car is asked to drive."""


def highest_pass(rows, course: str, controller: str):
    """The highest entry speed [km/h] at which ``controller`` passed ``course``, or None."""
    ok = [r["speed_kmh"] for r in rows if r["controller"] == controller
          and r["maneuver"] == course and r["passed"]]
    return max(ok) if ok else None


def plot_iso_speeds(rows, out_png: Path, course: str = "iso3888-1") -> Path:
    """Highest entry speed passed per controller on an ISO course, and every speed tried
    (a pass: dot, a touched cone or a plant error: cross)."""
    ctrls = list(dict.fromkeys(r["controller"] for r in rows if r["maneuver"] == course))
    best = [highest_pass(rows, course, c) or 0.0 for c in ctrls]
    fig, ax = plt.subplots(figsize=(8, 4.2), constrained_layout=True)
    bars = ax.bar(ctrls, best, color=[f"C{i}" for i in range(len(ctrls))], alpha=0.6)
    for i, (b, v) in enumerate(zip(bars, best, strict=True)):
        ax.text(b.get_x() + 0.7 * b.get_width(), v + 1, f"highest {v:g}" if v else "none",
                ha="center", fontsize=9)
        tried = [r for r in rows if r["controller"] == ctrls[i] and r["maneuver"] == course]
        for ok, mk, col in ((True, "o", "k"), (False, "x", "C3")):
            sp = [r["speed_kmh"] for r in tried if bool(r["passed"]) == ok]
            ax.plot([i] * len(sp), sp, mk, color=col, ms=4, ls="none",
                    label=("passed" if ok else "failed") if i == 0 else None)
    ax.set_ylabel("entry speed [km/h]")
    ax.set_xlabel("controller")
    ax.set_title(ISO_TITLES[course])
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(True, axis="y", alpha=0.3)
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png


def markdown_table(rows) -> str:
    """Max |e_cg| [cm] per controller (rows) and manoeuvre/speed (columns), plus ISO passes."""
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    label = {c: f"{c} (swerve run's default)" if c == DEFAULT_TRACKER else c for c in ctrls}
    lines = []
    for man in ("wide-bend", "dlc"):
        sp = sorted({r["speed_kmh"] for r in rows if r["maneuver"] == man})
        if not sp:
            continue
        lines.append(f"\n### {man}: max |e_cg| [cm]\n")
        lines.append("| controller | " + " | ".join(f"{s:g} km/h" for s in sp) + " |")
        lines.append("|---" * (len(sp) + 1) + "|")
        for c in ctrls:
            cells = []
            for s in sp:
                r = [x for x in rows if x["controller"] == c and x["maneuver"] == man
                     and x["speed_kmh"] == s]
                ok = r and r[0]["max_error_m"] is not None
                cells.append(f"{100 * r[0]['max_error_m']:.1f}" if ok else "-")
            lines.append(f"| {label[c]} | " + " | ".join(cells) + " |")
    for course in ISO_TITLES:
        if not any(r["maneuver"] == course for r in rows):
            continue
        lines.append(f"\n### {course}: highest speed passed [km/h]\n")
        lines.append("| controller | highest pass |")
        lines.append("|---|---|")
        for c in ctrls:
            v = highest_pass(rows, course, c)
            lines.append(f"| {label[c]} | {'none' if v is None else f'{v:g}'} |")
    return "\n".join(lines) + "\n"
