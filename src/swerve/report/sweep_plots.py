"""Figures of ``swerve sweep``: outcome, tracking error and clearance over speed and gap."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

OUTCOME_COLOURS = {"avoided": "#4daf4a", "braked": "#377eb8", "collision": "#e41a1c",
                   "lost_control": "#ff7f00", "no_threat": "#dddddd", "plant_error": "#984ea3",
                   "refused": "#999999"}


def _edges(values) -> np.ndarray:
    """Cell edges around sorted grid values (half-way between neighbours)."""
    v = np.asarray(sorted(values), dtype=float)
    if v.size == 1:
        h = max(abs(v[0]) * 0.05, 0.5)
        return np.array([v[0] - h, v[0] + h])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def _grid(res: dict, mu: float, key):
    """(gaps, speeds, Z[speed, gap]) of ``key(row)`` at friction mu (NaN where missing)."""
    gaps, speeds = res["grid"]["gaps_m"], res["grid"]["speeds_kmh"]
    Z = np.full((len(speeds), len(gaps)), np.nan)
    gi = {g: i for i, g in enumerate(gaps)}
    si = {s: i for i, s in enumerate(speeds)}
    for r in res["rows"]:
        if r["mu"] == mu:
            z = key(r)
            Z[si[r["speed_kmh"]], gi[r["gap_m"]]] = np.nan if z is None else z
    return gaps, speeds, Z


def _panels(res: dict, title: str):
    mus = res["grid"]["mus"]
    fig, axes = plt.subplots(1, len(mus), figsize=(4.2 + 3.6 * len(mus), 4.8),
                             constrained_layout=True, squeeze=False, sharey=True)
    fig.suptitle(title)
    return fig, axes[0], mus


def _last_points(ax, res: dict, mu: float) -> None:
    bs = [b for b in res["by_speed"] if b["mu"] == mu]
    for key, style, label in (("last_point_to_steer_m", "k-", "planner: last point to steer"),
                              ("last_point_to_brake_m", "k--", "planner: last point to brake")):
        pts = [(b[key], b["speed_kmh"]) for b in bs if b[key] is not None]
        if pts:
            x, y = zip(*pts, strict=True)
            ax.plot(x, y, style, lw=1.6, marker="o", ms=3, label=label)


def plot_outcome_map(res: dict, out_png: Path) -> Path:
    """What the car did at each speed and gap, with the planner's last points to steer/brake."""
    fig, axes, mus = _panels(res, f"{res['scenario']}: can the car swerve?\nExecuted outcome "
                                  f"per speed and obstacle distance ({res['points']} runs)")
    names = list(OUTCOME_COLOURS)
    cmap = ListedColormap([OUTCOME_COLOURS[n] for n in names])
    norm = BoundaryNorm(np.arange(len(names) + 1) - 0.5, cmap.N)
    for ax, mu in zip(axes, mus, strict=True):
        gaps, speeds, Z = _grid(res, mu, lambda r: names.index(r["outcome"]))
        ax.pcolormesh(_edges(gaps), _edges(speeds), np.ma.masked_invalid(Z), cmap=cmap,
                      norm=norm, edgecolors="white", linewidth=0.5)
        _last_points(ax, res, mu)
        ax.set_xlabel("obstacle gap at detection [m] (ego front bumper to obstacle rear)")
        ax.set_title(f"mu = {mu:g}", fontsize=10)
        ax.set_xlim(_edges(gaps)[[0, -1]])
    axes[0].set_ylabel("ego speed [km/h]")
    present = [n for n in names if any(r["outcome"] == n for r in res["rows"])]
    handles = [Patch(color=OUTCOME_COLOURS[n], label=n) for n in present]
    line_h, line_l = axes[0].get_legend_handles_labels()
    axes[-1].legend(handles + line_h, present + line_l, fontsize=8, loc="lower right",
                    framealpha=0.9)
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png


def _limited(ax, res: dict, mu: float) -> None:
    """Mark the runs whose steering sat at its angle or rate limit."""
    pts = [(r["gap_m"], r["speed_kmh"]) for r in res["rows"]
           if r["mu"] == mu and (r.get("steer_limited_s") or 0.0) > 0.0]
    if pts:
        x, y = zip(*pts, strict=True)
        ax.plot(x, y, "x", color="tab:cyan", ms=7, mew=2, ls="none",
                label="steering at its rate or angle limit")


def _value_map(res: dict, key: str, question: str, label: str, cmap: str,
               out_png: Path, mark_limited: bool = False) -> Path:
    """``key`` of each avoided run over speed and gap (grey: not avoided)."""
    fig, axes, mus = _panels(res, f"{res['scenario']}: {question}")
    vals = [r[key] for r in res["rows"] if r["outcome"] == "avoided" and r[key] is not None]
    vmax = max(vals) if vals else 1.0
    mesh = None
    for ax, mu in zip(axes, mus, strict=True):
        gaps, speeds, Z = _grid(res, mu, lambda r: r[key] if r["outcome"] == "avoided"
                                else None)
        mesh = ax.pcolormesh(_edges(gaps), _edges(speeds), np.ma.masked_invalid(Z),
                             cmap=cmap, vmin=0.0, vmax=vmax, edgecolors="white",
                             linewidth=0.5)
        ax.set_facecolor("#eeeeee")
        _last_points(ax, res, mu)
        if mark_limited:
            _limited(ax, res, mu)
        ax.set_xlabel("obstacle gap at detection [m] (ego front bumper to obstacle rear)")
        ax.set_title(f"mu = {mu:g} (grey: not avoided)", fontsize=10)
        ax.set_xlim(_edges(gaps)[[0, -1]])
    axes[0].set_ylabel("ego speed [km/h]")
    fig.colorbar(mesh, ax=list(axes), label=label)
    if axes[-1].get_legend_handles_labels()[0]:
        axes[-1].legend(fontsize=8, loc="lower right", framealpha=0.9)
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png


def plot_tracking_map(res: dict, out_png: Path) -> Path:
    """How well the swerve was tracked: max |e_cg| of the avoided runs."""
    return _value_map(res, "max_tracking_error_m", "how well was the swerve tracked?\n"
                      "Max lateral tracking error |e_cg| (avoided runs)",
                      "max tracking error [m]", "magma_r", out_png, mark_limited=True)


def plot_clearance_map(res: dict, out_png: Path) -> Path:
    """How much room the executed swerve kept: min clearance of the avoided runs."""
    return _value_map(res, "min_clearance_m", "how much margin did the swerve keep?\n"
                      "Min clearance of the executed footprints (avoided runs)",
                      "min clearance [m]", "viridis", out_png)


def plot_sweep(res: dict, out_dir: Path) -> list[Path]:
    """The three sweep figures in ``out_dir``."""
    out_dir = Path(out_dir)
    return [plot_outcome_map(res, out_dir / "sweep_map.png"),
            plot_tracking_map(res, out_dir / "sweep_tracking.png"),
            plot_clearance_map(res, out_dir / "sweep_clearance.png")]
