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


def plot_iso_speeds(rows, out_png: Path) -> Path:
    """Highest ISO 3888-1 speed passed per controller."""
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    best = []
    for c in ctrls:
        ok = [r["speed_kmh"] for r in rows if r["controller"] == c
              and r["maneuver"] == "iso3888-1" and r["passed"]]
        best.append(max(ok) if ok else 0.0)
    fig, ax = plt.subplots(figsize=(8, 4.2), constrained_layout=True)
    bars = ax.bar(ctrls, best, color=[f"C{i}" for i in range(len(ctrls))])
    for b, v in zip(bars, best, strict=True):
        ax.text(b.get_x() + b.get_width() / 2, v + 1, f"{v:g}" if v else "none", ha="center",
                fontsize=9)
    ax.set_ylabel("highest speed passed [km/h]")
    ax.set_title("ISO 3888-1 double lane change on two eq. (15) lane changes at T_min")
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
    iso = [r for r in rows if r["maneuver"] == "iso3888-1"]
    if iso:
        lines.append("\n### iso3888-1: highest speed passed [km/h]\n")
        lines.append("| controller | highest pass |")
        lines.append("|---|---|")
        for c in ctrls:
            ok = [r["speed_kmh"] for r in iso if r["controller"] == c and r["passed"]]
            lines.append(f"| {label[c]} | {max(ok) if ok else 'none'} |")
    return "\n".join(lines) + "\n"
