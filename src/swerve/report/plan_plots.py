"""Figure of one plan: top view (road, collision areas, footprints) and the curvature rho(t)."""

from __future__ import annotations

from pathlib import Path as FsPath

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon as MplPolygon  # noqa: E402

from swerve.planning.check import default_horizon, independent_check  # noqa: E402
from swerve.planning.types import ObstacleTrack  # noqa: E402
from swerve.planning.verdict import Avoid, Brake  # noqa: E402
from swerve.units import G, mps_to_kmh  # noqa: E402


def _rect(cx, cy, psi, length, width) -> np.ndarray:
    c, s = np.cos(psi), np.sin(psi)
    pts = np.array([(0.5, 0.5), (-0.5, 0.5), (-0.5, -0.5), (0.5, -0.5)]) * (length, width)
    return np.c_[cx + c * pts[:, 0] - s * pts[:, 1], cy + s * pts[:, 0] + c * pts[:, 1]]


def _plan_paths(verdict) -> list[tuple]:
    """(label, manoeuvre, colour, line style) of every path a verdict has to draw."""
    paths = []
    if isinstance(verdict, Avoid):
        paths = [("chosen: " + verdict.side, verdict.maneuver, "C0", "-")]
        alt = verdict.alternative
        if alt is not None:
            paths.append(("other side", alt, "C7", ":"))
    elif isinstance(verdict, Brake):
        for m in verdict.extremes:
            if m is not None:
                paths.append((f"quickest {m.side} (rejected)", m, "C3", "--"))
    return paths


def _view_limits(ego, road, tracks, ts, t_end) -> tuple[float, float, float, float]:
    """Station and lateral limits (s_lo, s_hi, y_lo, y_hi) of the top view."""
    s0 = ego.s
    s_lo = s0 - ego.length
    s_hi = s0 + ego.v * t_end + 5.0
    for tr in tracks:  # road users behind and alongside are drawn too
        s_c, _, _ = tr.footprint(ts)
        s_hi = max(s_hi, s0 + float(s_c[0]) + tr.length + 5.0)
        s_lo = min(s_lo, s0 + float(np.min(s_c)) - tr.length - 2.0)
    s_lo = max(s_lo, s0 - ego.length - 80.0)
    y_obs = [tr.y0 for tr in tracks]
    y_lo = min([road.right - 1.0, *[y - 2.0 for y in y_obs]])
    y_hi = max([road.left + 1.0, *[y + 2.0 for y in y_obs]])
    return s_lo, s_hi, y_lo, y_hi


def _draw_road(ax, road, s_lo, s_hi) -> None:
    """The road limits: shaded verges and their lines."""
    ax.fill_between([s_lo, s_hi], road.right - 3, road.right, color="0.85", lw=0)
    ax.fill_between([s_lo, s_hi], road.left, road.left + 3, color="0.85", lw=0)
    ax.axhline(road.left, color="k", lw=1.2)
    ax.axhline(road.right, color="k", lw=1.2)


def _draw_areas(ax, verdict) -> None:
    """The verdict's collision areas (eq. 12-14)."""
    for a in verdict.areas if verdict._ctx is not None else ():
        if a is None:
            continue
        ax.add_patch(MplPolygon(a.vertices, closed=True, fc="C3", alpha=0.18, ec="C3", lw=1.0,
                                label="collision area (eq. 12-14)" if a.index == 0 else None))


def _draw_obstacles(ax, tracks, ts, s0, t_end, cmap) -> None:
    """Obstacle footprint outlines at the times ``ts`` (colour = time) and their names."""
    for j, tr in enumerate(tracks):
        s_c, y_c, yaw = tr.footprint(ts)
        there = tr.exists(ts)
        for i, t in enumerate(ts):
            if not there[i]:
                continue
            xy = _rect(s0 + s_c[i], y_c[i], yaw[i], tr.length, tr.width)
            ax.add_patch(MplPolygon(xy, closed=True, fill=False, ec=cmap(t / max(t_end, 1e-9)),
                                    lw=0.8, ls="--"))
        ax.annotate(f"obstacle {j}", (s0 + s_c[0], y_c[0]), fontsize=8, ha="center",
                    va="center", color="C3")


def _draw_ego(ax, paths, main, ego, ts, t_end, cmap) -> None:
    """The planned centre lines and the ego footprints along the main path (or at rest)."""
    for label, m, color, ls in paths:
        tt = np.linspace(0.0, t_end, 400)
        ax.plot(m.path.s(tt) - 0.5 * ego.length, m.path.y(tt), color=color, ls=ls, lw=1.5,
                label=f"{label} (centre line)")
    if main is not None:
        ys, ps = main.y(ts), main.psi(ts)
        for i, t in enumerate(ts):
            xy = _rect(main.s(t) - 0.5 * ego.length, ys[i], ps[i], ego.length, ego.width)
            ax.add_patch(MplPolygon(xy, closed=True, fc=cmap(t / max(t_end, 1e-9)), alpha=0.35,
                                    ec="k", lw=0.5))
        ax.axvline(main.s(main.t0), color="C2", lw=0.8, ls=":", label="manoeuvre start (v T_r)")
    else:
        xy = _rect(ego.s - 0.5 * ego.length, ego.y, ego.psi, ego.length, ego.width)
        ax.add_patch(MplPolygon(xy, closed=True, fc="0.5", alpha=0.5, ec="k"))


def _finish_top(ax, limits, equal: bool, footprint_dt: float) -> None:
    """Limits, footprint legend proxies, aspect, labels and legend of the top view."""
    s_lo, s_hi, y_lo, y_hi = limits
    ax.set_xlim(s_lo, s_hi)
    ax.set_ylim(y_lo, y_hi)
    ax.add_patch(MplPolygon(np.zeros((3, 2)), fc="C0", alpha=0.35, ec="k", lw=0.5,
                            label=f"ego footprint every {footprint_dt:g} s (colour = time)"))
    ax.add_patch(MplPolygon(np.zeros((3, 2)), fill=False, ec="C2", ls="--", lw=0.8,
                            label="obstacle footprints, same times"))
    if equal:
        ax.set_aspect("equal")
    ax.set_xlabel("station s [m] (road frame)")
    ax.set_ylabel("lateral y [m] (left +)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8, borderaxespad=0.0)


def _draw_curvature(axr, verdict, paths, main, road, t_end) -> None:
    """Curvature rho(t) of every path against +/- rho_max and the road's curvature."""
    rho_max = verdict.rho_max
    tt = np.linspace(0.0, t_end, 800)
    for label, m, color, ls in paths:
        axr.plot(tt, m.rho(tt), color=color, ls=ls, lw=1.5, label=label)
    axr.axhline(rho_max + 0.0, color="k", ls="--", lw=0.8, label="+/- rho_max")
    axr.axhline(-rho_max, color="k", ls="--", lw=0.8)
    axr.axhline(road.curvature, color="0.5", lw=0.6)
    if main is not None:
        axr.axvline(main.t0, color="C2", lw=0.8, ls=":")
    axr.set_xlabel("t since planning [s]")
    axr.set_ylabel("curvature rho [1/m]")
    axr.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8, borderaxespad=0.0)


def _plan_title(verdict, ego, obstacles, title: str) -> str:
    """The figure title: verdict, speed, TTC and (Avoid) the independent check's clearance."""
    kind = type(verdict).__name__
    extra = ""
    if isinstance(verdict, Avoid):
        m = verdict.maneuver
        c = independent_check(verdict, ego, obstacles)
        extra = (f"{m.side}, case {m.case}, T_c {m.T_c:.2f} s, y_lim {m.y_lim:.2f} m, "
                 f"peak {m.rho_peak * ego.v ** 2 / G:.2f} g; independent check: clearance "
                 f"{c.min_distance:.2f} m{' COLLISION' if c.collision else ''}")
    elif isinstance(verdict, Brake):
        extra = f"{verdict.reason}; impact {mps_to_kmh(verdict.impact_speed_mps):.1f} km/h"
    else:
        extra = verdict.reason
    return (f"{title + ': ' if title else ''}{kind} at {mps_to_kmh(ego.v):.0f} km/h, TTC "
            f"{verdict.ttc_s:.2f} s -- {extra}")


def plot_plan(verdict, ego, road, obstacles, out_png, title: str = "",
              footprint_dt: float = 0.2) -> FsPath:
    """Top view and curvature of a verdict; the independent check's clearance in the title."""
    # Stations are absolute (road frame, a curved road drawn unrolled). Ego and obstacle
    # footprints are drawn every ``footprint_dt`` seconds with the same shade at the same time.
    out_png = FsPath(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    tracks = [o if isinstance(o, ObstacleTrack) else ObstacleTrack.from_obstacle(o)
              for o in obstacles]
    paths = _plan_paths(verdict)
    main = paths[0][1].path if paths else None
    t_end = default_horizon(main, ego, obstacles) if main is not None else 3.0
    ts = np.arange(0.0, t_end + 1e-9, footprint_dt)
    cmap = plt.get_cmap("viridis")
    limits = s_lo, s_hi, y_lo, y_hi = _view_limits(ego, road, tracks, ts, t_end)
    y_span = y_hi - y_lo
    equal = (s_hi - s_lo) / y_span < 14.0
    top_h = max(2.2, 11.5 * y_span / (s_hi - s_lo) + 1.0) if equal else 4.0
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(15, top_h + 3.6), constrained_layout=True,
                                  gridspec_kw={"height_ratios": [top_h, 3.6]})
    _draw_road(ax, road, s_lo, s_hi)
    _draw_areas(ax, verdict)  # collision areas (eq. 12-14) and the y_safe-grown ones
    _draw_obstacles(ax, tracks, ts, ego.s, t_end, cmap)
    _draw_ego(ax, paths, main, ego, ts, t_end, cmap)
    _finish_top(ax, limits, equal, footprint_dt)
    _draw_curvature(axr, verdict, paths, main, road, t_end)
    ax.set_title(_plan_title(verdict, ego, obstacles, title), fontsize=10)
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png
