"""``campaign.html`` and its figures: what a campaign's points did, over its axes."""

from __future__ import annotations

import html
import math
from pathlib import Path

from swerve.report.campaign_stats import MISMATCH, CampaignStats, stats_of

OUTCOME_COLOURS = {"avoided": "#2a8a3a", "braked": "#c78a00", "no_threat": "#7fb3d5",
                   "collision": "#b3261e", "lost_control": "#e65100", "plant_error": "#6a1b9a",
                   "refused": "#9e9e9e"}
UNITS = {"speed_kmh": "km/h", "gap_m": "m", "mu": "", "design_mu": "",
         "obstacle_lateral_speed_mps": "m/s", "detection_delay_s": "s", "actuator_delay_s": "s",
         "actuator_hz": "Hz", "stiffness_scale": "", "gyro_bias_radps": "rad/s",
         "position_noise_m": "m", "track_dropout": "", "track_jitter_m": "m", "seed": ""}


NAMES = {"speed_kmh": "ego speed", "gap_m": "obstacle gap", "mu": "road friction",
         "design_mu": "friction designed for", "obstacle_lateral_speed_mps":
         "obstacle lateral speed", "detection_delay_s": "detection delay",
         "actuator_delay_s": "actuator delay", "actuator_hz": "actuator bandwidth",
         "stiffness_scale": "cornering stiffness scale", "gyro_bias_radps": "yaw-rate bias",
         "position_noise_m": "lateral position noise", "track_dropout": "track dropout",
         "track_jitter_m": "track jitter", "seed": "seed"}


def _label(axis: str) -> str:
    u = UNITS.get(axis, "")
    return NAMES.get(axis, axis) + (f" [{u}]" if u else "")


def plot_outcome_map(stats: CampaignStats, camp, out: Path) -> list[Path]:
    """``campaign_map.png``: the share of each outcome at every value pair of the first two
    varied numeric axes (all other axes pooled); nothing if fewer than two axes vary."""
    if stats.map_axes is None or not stats.done:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ax_x, ax_y = stats.map_axes
    xs, ys = list(camp.axes[ax_x]), list(camp.axes[ax_y])
    fig, ax = plt.subplots(figsize=(8, 5.5))
    dx = min((b - a for a, b in zip(xs, xs[1:], strict=False)), default=1.0)
    dy = min((b - a for a, b in zip(ys, ys[1:], strict=False)), default=1.0)
    for x in xs:
        for y in ys:
            sh = stats.shares(x, y)
            if not sh:
                continue
            left = x - 0.4 * dx
            for outcome, colour in OUTCOME_COLOURS.items():
                share = sh.get(outcome, 0.0)
                if share > 0.0:
                    ax.bar(left + 0.4 * dx * share, 0.8 * dy, width=0.8 * dx * share,
                           bottom=y - 0.4 * dy, color=colour, edgecolor="none")
                    left += 0.8 * dx * share
    for outcome, colour in OUTCOME_COLOURS.items():
        ax.bar([math.nan], [math.nan], color=colour, label=outcome.replace("_", " "))
    ax.set_xlabel(_label(ax_x))
    ax.set_ylabel(_label(ax_y))
    pooled = [k for k in camp.axes if k not in (ax_x, ax_y) and len(camp.axes[k]) > 1]
    ax.set_title(f"{camp.name}: outcome share per point"
                 + (f" (pooled over {', '.join(pooled)})" if pooled else ""))
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    path = out / "campaign_map.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


def guarantees(rows: list[dict], camp, y_safe: float = 0.3) -> list[dict]:
    """:meth:`CampaignStats.guarantees` of a list of rows."""
    return stats_of(rows, camp, y_safe).guarantees()


def plot_distributions(stats: CampaignStats, camp, out: Path) -> list[Path]:
    """``campaign_<axis>.png`` per varied mismatch axis: the avoided runs' min clearance and
    max tracking error at each of its values (box plots; of a sample of at most
    :data:`~swerve.report.campaign_stats.SAMPLE` runs per value)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for axis in stats.mismatch:
        vals = camp.axes[axis]
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
        for ax, key, label in ((a1, "min_clearance_m", "min clearance [m]"),
                               (a2, "max_tracking_error_m", "max tracking error [m]")):
            data = [stats.distribution(axis, v, key) for v in vals]
            pos = [i for i, d in enumerate(data) if d]
            if pos:
                ax.boxplot([data[i] for i in pos], positions=pos, widths=0.6)
            ax.set_xticks(range(len(vals)), [f"{v:g}" for v in vals])
            ax.set_xlabel(_label(axis))
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        a1.axhline(stats.y_safe, color="#b3261e", ls="--", lw=1,
                   label=f"y_safe {stats.y_safe:g} m")
        a1.legend(fontsize=8)
        fig.suptitle(f"{camp.name}: avoided runs per {NAMES.get(axis, axis)}")
        fig.tight_layout()
        p = out / f"campaign_{axis}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def plot_boundary(stats: CampaignStats, camp, out: Path) -> list[Path]:
    """``campaign_boundary.png``: per ego speed, the avoidance boundary
    (:meth:`CampaignStats.boundary`, at the gap axis's resolution) against the last point to
    steer the planner reported at the first planning (the median over the points at that
    speed), one colour per value of the first varied mismatch axis; beyond its last point the
    car must get through, so the boundary should be at or before it. Nothing unless both the
    speed and the gap vary."""
    speeds, gaps = camp.axes.get("speed_kmh", ()), camp.axes.get("gap_m", ())
    if len(speeds) < 2 or len(gaps) < 2 or not stats.done:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    other = stats.other
    groups = list(camp.axes[other]) if other else [None]
    fig, ax = plt.subplots(figsize=(8, 5))
    for i, val in enumerate(groups):
        colour = f"C{i % 10}"
        name = f"{NAMES.get(other, other)} {val:g}" if other else "all points"
        bnd = [stats.boundary(v, val) for v in speeds]
        lps = [stats.last_point(v, val) for v in speeds]
        ax.plot(speeds, [math.nan if b is None else b for b in bnd], "o-", color=colour,
                label=f"avoided from this gap on ({name})")
        ax.plot(speeds, [math.nan if x is None else x for x in lps], "s--", color=colour,
                mfc="none", label=f"planner's last point to steer ({name})")
    ax.set_xlabel(_label("speed_kmh"))
    ax.set_ylabel("obstacle gap at detection [m]")
    pooled = [k for k in camp.axes if k not in ("speed_kmh", "gap_m", other)
              and len(camp.axes[k]) > 1]
    ax.set_title(f"{camp.name}: avoidance boundary against the planner's last point to steer"
                 + (f"\n(pooled over {', '.join(pooled)}: a gap is avoided when every point "
                    f"at it is)" if pooled else ""), fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    path = out / "campaign_boundary.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


def write_campaign_html(info: dict, figures: list[Path], path: Path) -> Path:
    """The campaign's report: what was run, the counts per outcome, the figures."""
    e = html.escape
    counts = "".join(f"<tr><td>{e(k.replace('_', ' '))}</td><td>{v}</td></tr>"
                     for k, v in info["counts"].items())
    axes = "".join(f"<tr><td>{e(k)}</td><td>{e(', '.join(f'{x:g}' if isinstance(x, float) else str(x) for x in v))}</td></tr>"  # noqa: E501
                   for k, v in info["axes"].items())
    figs = "".join(f'<figure><img src="{e(f.name)}"><figcaption>{e(f.stem)}</figcaption>'
                   f"</figure>" for f in figures)
    g = info.get("guarantees") or []
    gtable = "" if not g else (
        "<h2>Guarantees per mismatch</h2><p>no collision or plant error after an Avoid; every "
        "avoided run clears by y_safe - 1 cm</p><table border=1 cellpadding=4><tr><th>axis"
        "</th><th>value</th><th>points</th><th>Avoid ended in collision</th><th>avoided below "
        "y_safe</th><th>holds</th></tr>" + "".join(
            f"<tr><td>{e(NAMES.get(r['axis'], r['axis']))}</td><td>{r['value']:g}</td>"
            f"<td>{r['points']}</td><td>{r['avoid_ended_in_collision']}</td>"
            f"<td>{r['avoided_below_y_safe']}</td><td style='color:"
            f"{'#2a8a3a' if r['holds'] else '#b3261e'}'>{'yes' if r['holds'] else 'no'}</td>"
            f"</tr>" for r in g) + "</table>")
    where = (f"scheduler {e(str(info['scheduler']))}" if info.get("scheduler")
             else f"{info.get('workers')} local worker(s)")
    path.write_text(
        "<!doctype html><meta charset='utf-8'><title>swerve campaign: "
        f"{e(info['name'])}</title><body style='font-family:system-ui;max-width:1100px;"
        f"margin:2rem auto'><h1>swerve campaign: {e(info['name'])}</h1>"
        f"<p>scenario {e(info['scenario'])}, plant {e(str(info['plant'] or 'the scenario'))}"
        f"; {info['done']} of {info['points']} points done on {where} in "
        f"{info['wall_time_s']:.1f} s (this invocation); swerve {e(info['swerve_version'])}</p>"
        f"<h2>Outcomes</h2><table border=1 cellpadding=4>{counts}</table>"
        f"{gtable}<h2>Axes</h2><table border=1 cellpadding=4>{axes}</table>{figs}"
        f"<h2>Campaign file</h2><pre>{e(info['campaign_file'])}</pre></body>",
        encoding="utf-8")
    return path


__all__ = ["MISMATCH", "guarantees", "plot_boundary", "plot_distributions", "plot_outcome_map",
           "write_campaign_html"]
