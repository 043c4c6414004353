"""Figures of an evasive run (the paper's Figs. 16-20): one figure per question.

Two plan views of the run and the loop's signals against time:

- ``top_view.png``: road coordinates -- station along the ego lane from the ego front bumper
  at t = 0 against the lateral offset from the lane centre line (left +), the lateral axis
  stretched. The road limits (``run.limits``) are horizontal lines there on any road; the ego
  and obstacle footprints, the executed and planned paths and (CommonRoad) the lanelet
  boundaries are projected onto the lane centre line (``run.road``).
- ``map_view.png``: the run's output frame to scale (the frame of trajectory.csv and
  obstacles.csv: the scenario's Cartesian frame for a CommonRoad run), with the road limits as
  world curves and (CommonRoad) the lanelet network's boundaries.

Both work for swerve's own plans (``PlanEvent``: verdict, collision areas, CoG reference) and
for a peer planner's (``PeerEvent``: footprint-centre plans, feasible or not), and for runs
without obstacles or plans.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon as MplPolygon  # noqa: E402

from swerve.geometry import footprint_to_cog, rectangle_corners  # noqa: E402
from swerve.units import G  # noqa: E402

FOOTPRINT_DT = 0.25
"""Footprints are drawn every this many seconds [s] in the top view."""
MAP_FOOTPRINT_DT = 0.5
"""... and in the map view."""
EDGE_DS = 0.5
"""Station step [m] of the road-edge polylines."""
VIEW_BEYOND_LIMITS = 6.0
"""The top view shows lanelets, obstacles and plans at most this far [m] beyond the road limits
(the ego car wherever it goes)."""
LANELET_MAX_OFFSET = 30.0
"""Lanelet boundary points further than this [m] from the lane centre line are left out of the
top view (other roads: their projection onto the ego lane means nothing)."""


# --- data the figures draw (figure independent, tested) ------------------------------------
def road_edges(run, s_range: tuple[float, float] | None = None,
               ds: float = EDGE_DS) -> dict[str, np.ndarray]:
    """Road limits and lane centre line as output-frame polylines.

    Returns ``{"s": stations, "left": (N, 2), "right": (N, 2), "centre": (N, 2)}``: the points
    at lateral offsets ``run.limits.left``, ``run.limits.right`` and 0 from ``run.road`` at road
    stations ``s`` (default: the stretch the run used, see :func:`run_stretch`), in the frame
    of :meth:`RunResult.to_output`.
    """
    lo, hi = s_range if s_range is not None else run_stretch(run)
    lo, hi = max(lo, float(run.road.s[0])), min(hi, float(run.road.s[-1]))
    s = np.linspace(lo, hi, max(2, int(np.ceil((hi - lo) / ds)) + 1))
    out = {"s": s}
    for name, e in (("left", run.limits.left), ("right", run.limits.right), ("centre", 0.0)):
        x, y = run.road.from_frenet(s, np.full_like(s, e))
        xo, yo, _ = run.to_output(x, y, np.zeros_like(s))
        out[name] = np.column_stack([xo, yo])
    return out


def lanelet_boundaries(run) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """(lanelet id, left boundary (N, 2), right boundary (M, 2)) of every lanelet of a
    CommonRoad run, in the output frame; empty for a run without ``run.commonroad``."""
    cr = run.commonroad
    if cr is None or getattr(cr, "scenario", None) is None:
        return []
    out = []
    for ll in cr.scenario.lanelet_network.lanelets:
        pair = []
        for v in (ll.left_vertices, ll.right_vertices):
            v = np.asarray(v, dtype=float)
            xo, yo, _ = run.to_output(v[:, 0], v[:, 1], np.zeros(len(v)))
            pair.append(np.column_stack([xo, yo]))
        out.append((int(ll.lanelet_id), pair[0], pair[1]))
    return out


def commonroad_obstacle_outlines(run) -> list[tuple[int, np.ndarray]]:
    """(CommonRoad obstacle id, outline (N, 2)) of every obstacle of a CommonRoad run's scenario
    at the planning problem's initial time step (t = 0), in the output frame (also one with no
    state in the run's time, which the import leaves out). Empty for a run without
    ``run.commonroad``."""
    cr = run.commonroad
    if cr is None or getattr(cr, "scenario", None) is None:
        return []
    pp = cr.planning_problem
    k0 = 0
    if pp is not None:
        ts = pp.initial_state.time_step
        k0 = int(ts.start if hasattr(ts, "start") else ts)
    out = []
    for o in cr.scenario.obstacles:
        occ = o.occupancy_at_time(k0)
        if occ is None:
            continue
        geom = occ.shape.shapely_object
        for poly in getattr(geom, "geoms", (geom,)):
            xy = np.asarray(poly.exterior.coords, dtype=float)
            xo, yo, _ = run.to_output(xy[:, 0], xy[:, 1], np.zeros(len(xy)))
            out.append((int(o.obstacle_id), np.column_stack([xo, yo])))
    return out


def run_stretch(run, margin: float = 10.0) -> tuple[float, float]:
    """Road stations [m] from ``margin`` behind the ego rear at t = 0 to ``margin`` beyond the
    farthest ego front bumper of the run."""
    veh = run.scenario.vehicle.params()
    s, _ = _ego_frenet(run)
    return (float(np.min(s)) - 0.5 * veh.length - margin,
            float(np.max(s)) + 0.5 * veh.length + margin)


def _behind_start(run, xlo: float, reach: float = 60.0) -> float:
    """The farthest start behind ``xlo`` (at most ``reach`` m) of a road user that later comes
    into the drawn stretch (a car from behind), so that its first footprint is drawn too."""
    best = xlo
    for tr, (x, y, _) in _obstacles(run):
        ok = np.isfinite(x)
        if not ok.any():
            continue
        s, _ = to_road(run, x[ok], y[ok])
        if s[0] < xlo and np.max(s) > xlo:
            best = min(best, float(s[0]) - 0.5 * tr.length - 2.0)
    return max(best, xlo - reach)


def to_road(run, x, y):
    """World points to road coordinates ``(s - s_front0, e)``: station along ``run.road`` from
    the ego front bumper at t = 0 and lateral offset from it (left +); beyond the road's ends,
    along its straight extensions."""
    s, e = run.road.to_frenet(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    return np.asarray(s, dtype=float) - run.s_front0, np.asarray(e, dtype=float)


def _ego_frenet(run):
    cx, cy, _ = run.ego_centre
    s, e = run.road.to_frenet(cx, cy)
    return np.asarray(s), np.asarray(e)


def _footprint_indices(t, dt: float) -> range:
    step = max(1, int(round(dt / (t[1] - t[0])))) if len(t) > 1 else 1
    return range(0, len(t), step)


def _corners(cx, cy, yaw, length, width):
    return rectangle_corners(cx, cy, yaw, length, width)[0]


def _obstacles(run):
    """(track, (x, y, yaw) world log) of every obstacle, by track id."""
    return [(tr, run.obstacle_log[tr.id]) for tr in run.tracks if tr.id in run.obstacle_log]


def _is_peer(ev) -> bool:
    return getattr(ev, "verdict", None) is None and hasattr(ev, "plan")


def _peer_cog(run, ev):
    """World CoG points of a feasible peer plan (its footprint-centre samples moved back along
    the path's tangent), or None."""
    p = ev.plan
    if not ev.feasible or len(p.x) < 2:
        return None
    veh = run.scenario.vehicle.params()
    gx, gy = footprint_to_cog(p.x, p.y, veh.cog_to_centre)
    return np.asarray(gx, dtype=float), np.asarray(gy, dtype=float)


# --- figures --------------------------------------------------------------------------------
def _save(fig, out_dir: Path, name: str) -> Path:
    p = out_dir / name
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p


def plot_run(run, out_dir: str | Path, label: str = "") -> list[tuple[Path, str]]:
    """Write the run's figures into ``out_dir``; returns (path, caption) pairs."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    sc = run.scenario
    title = f"{sc.scenario.name}{' (' + label + ')' if label else ''}"
    figs: list[tuple[Path, str]] = []
    figs.append((_save(_top_view(run, title), out_dir, "top_view.png"),
                 "Top view in road coordinates (cf. paper Figs. 16, 18, 20)"))
    figs.append((_save(_map_view(run, title), out_dir, "map_view.png"),
                 "Map view to scale in the output frame (road edges"
                 + (", lanelet boundaries" if run.commonroad is not None else "") + ")"))
    figs += _time_series(run, title, out_dir)
    return figs


def _outcome_text(run) -> str:
    s = run.summary
    mc = s.get("min_clearance_m")
    clr = "no obstacles" if not run.tracks else (
        f"min clearance {mc:.2f} m" if mc is not None else "min clearance n/a")
    return f"outcome {s['outcome']}, {clr}"


def _planner_text(run) -> str:
    if any(_is_peer(ev) for ev in run.events):
        n_ok = sum(1 for ev in run.events if getattr(ev, "feasible", False))
        return f"peer planner: {len(run.events)} plans ({n_ok} feasible)"
    if not run.events:
        return "no plans"
    return "plans: " + ", ".join(f"{type(ev.verdict).__name__} at {ev.t:.2f} s"
                                 for ev in run.events[:4]) + (
        f" (+{len(run.events) - 4})" if len(run.events) > 4 else "")


def _top_window(run) -> tuple[float, float]:
    """Station range (xlo, xhi) of the top view, from the ego front bumper at t = 0."""
    s0 = run.s_front0
    lo, hi = run_stretch(run, margin=5.0)
    xlo, xhi = lo - s0, hi - s0
    return min(xlo, _behind_start(run, xlo)), xhi


def _top_lanelets(ax, run, xlo: float, xhi: float) -> list[float]:
    """Draw the lanelet boundaries (CommonRoad) in road coordinates; their lateral extent."""
    e_span: list[float] = []
    first = True
    for _, lb, rb in lanelet_boundaries(run):
        for b in (lb, rb):
            # the lanelet vertices in the output frame -> world: to_output is a rigid motion
            bx, by = _from_output(run, b[:, 0], b[:, 1])
            bs, be = to_road(run, bx, by)
            far = np.abs(be) > LANELET_MAX_OFFSET
            bs, be = np.where(far, np.nan, bs), np.where(far, np.nan, be)
            ax.plot(bs, be, color="0.45", lw=0.8, zorder=2.5,
                    label="lanelet boundaries (CommonRoad)" if first else None)
            first = False
            win = np.isfinite(bs) & (bs > xlo) & (bs < xhi)
            if np.any(win):
                e_span += [float(np.min(be[win])), float(np.max(be[win]))]
    return e_span


def _top_limits(ax, lim, xhi: float) -> None:
    """Draw the road limits and the lane centre line (horizontal lines) with their names."""
    ax.axhline(lim.left, color="k", lw=2.2, zorder=2)
    ax.axhline(lim.right, color="k", lw=2.2, zorder=2)
    ax.axhline(0.0, color="0.5", ls=":", lw=1, zorder=2)
    for e, name in ((lim.left, f"left road limit {lim.left:+.2f} m"),
                    (lim.right, f"right road limit {lim.right:+.2f} m"),
                    (0.0, "ego lane centre line")):
        ax.annotate(name, (xhi, e), xytext=(-4, 2), textcoords="offset points", fontsize=8,
                    ha="right", va="bottom", color="k" if e else "0.4")


def _top_plans(ax, run) -> list[float]:
    """Draw the plans in road coordinates; the collision areas' lateral extent."""
    from swerve.planning.verdict import Avoid

    # swerve's plans: collision areas (planner stations = road station - s_front0) and the
    # CoG reference; a peer's plans: its footprint-centre samples
    e_span: list[float] = []
    first_area, first_peer = True, True
    for ev in run.events:
        if _is_peer(ev):
            g = _peer_cog(run, ev)
            if g is not None:
                ps, pe = to_road(run, *g)
                ax.plot(ps, pe, color="C1", lw=0.7, alpha=0.6, zorder=4,
                        label=_peer_label(run) if first_peer else None)
                first_peer = False
            continue
        v = ev.verdict
        for area in _areas(v):
            if area is None:
                continue
            vs = np.array(area.vertices)
            ax.add_patch(MplPolygon(vs, closed=True, fc="none", ec="k", ls="--", lw=1.0,
                                    zorder=5,
                                    label="collision area (eq. 12-14)" if first_area else None))
            first_area = False
            e_span += [float(vs[:, 1].min()), float(vs[:, 1].max())]
        if isinstance(v, Avoid) and ev.reference is not None:
            xr, yr = _reference_xy(ev)
            rs, re = to_road(run, xr, yr)
            ax.plot(rs, re, "--", color=_plan_colour(run, ev), lw=1.3, zorder=6,
                    label=f"planned CoG path at t = {ev.t:.2f} s ({v.side}, T_c "
                          f"{v.maneuver.T_c:.2f} s)")
    return e_span


def _top_footprints(ax, run, obst, xlo: float, xhi: float) -> tuple[list[float], list[float]]:
    """Draw ego (grey) and obstacle (red) footprints; their lateral extents (ego, in window)."""
    veh = run.scenario.vehicle.params()
    t = run.sim.arrays["t"]
    cx, cy, cyaw = run.ego_centre
    ego_span: list[float] = []
    e_span: list[float] = []
    idx = _footprint_indices(t, FOOTPRINT_DT)
    for i in idx:
        P = _corners(cx[i], cy[i], cyaw[i], veh.length, veh.width)
        ps, pe = to_road(run, P[:, 0], P[:, 1])
        ax.add_patch(MplPolygon(np.c_[ps, pe], closed=True, fc="0.2", alpha=0.12, ec="0.2",
                                lw=0.6, zorder=3))
        ego_span += [float(pe.min()), float(pe.max())]
    for tr, (ox, oy, oyaw) in obst:
        for i in idx:
            Q = _corners(ox[i], oy[i], oyaw[i], tr.length, tr.width)
            qs, qe = to_road(run, Q[:, 0], Q[:, 1])
            ax.add_patch(_obstacle_patch(np.c_[qs, qe], t[i], tr))
            if xlo < qs.mean() < xhi:
                e_span += [float(qe.min()), float(qe.max())]
        qs, qe = to_road(run, *_corners(ox[0], oy[0], oyaw[0], tr.length, tr.width).T)
        if xlo < qs.mean() < xhi:
            ax.annotate(f"obstacle {tr.id}", (qs.mean(), qe.max()), xytext=(0, 3),
                        textcoords="offset points", ha="center", fontsize=7, color="C3")
    return ego_span, e_span


def _top_executed(ax, run, obst) -> None:
    """Draw the executed CoG path in road coordinates, with time marks (also moving obstacles')."""
    r = run.sim.arrays
    t = r["t"]
    gs, ge = to_road(run, r["x"], r["y"])
    ax.plot(gs, ge, "C0", lw=1.5, zorder=7, label="executed (CoG)")
    _time_marks(ax, t, gs, ge, "C0", below=True)
    for _tr, (ox, oy, _) in obst:
        if np.hypot(ox[-1] - ox[0], oy[-1] - oy[0]) > 1.0:  # a moving obstacle: its times too
            _time_marks(ax, t, *to_road(run, ox, oy), "C3", below=False)


def _top_finish(fig, ax, run, title: str, obst, spans, window) -> None:
    """Legend proxies, the lateral range (from the spans), labels, title and legend."""
    lim = run.limits
    e_span, ego_span = spans
    xlo, xhi = window
    # legend proxies for the footprints
    ax.add_patch(MplPolygon(np.zeros((3, 2)), fc="0.2", alpha=0.25, ec="0.2",
                            label=f"ego footprint every {FOOTPRINT_DT:g} s"))
    _obstacle_legend(ax, obst)
    # the ego's sweep in full; lanelets, obstacles and plans at most VIEW_BEYOND_LIMITS
    # beyond the road limits (another carriageway, a car on a parallel road: clipped)
    e_lo = min([max(min(e_span), lim.right - VIEW_BEYOND_LIMITS), *ego_span])
    e_hi = max([min(max(e_span), lim.left + VIEW_BEYOND_LIMITS), *ego_span])
    pad = 0.08 * (e_hi - e_lo) + 0.5
    ax.set_ylim(e_lo - pad, e_hi + pad)
    ax.set_xlim(xlo, xhi)
    ax.set_xlabel("s [m]: distance along the ego lane centre line from the ego front bumper "
                  "at t = 0  (lateral axis stretched)")
    ax.set_ylabel("lateral offset from the lane centre [m] (left +)")
    who = "ego (grey) and obstacle (red)" if obst else "ego (grey)"
    ax.set_title(f"{title}: top view in road coordinates, {who} footprints every "
                 f"{FOOTPRINT_DT:g} s\n{_outcome_text(run)}; "
                 f"{_planner_text(run)}", fontsize=10)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", fontsize=8,
               ncol=3, frameon=False)
    ax.grid(True, alpha=0.3)


def _top_view(run, title: str):
    """The top view in road coordinates (station against lateral offset, lateral stretched)."""
    lim = run.limits
    xlo, xhi = _top_window(run)
    fig, ax = plt.subplots(figsize=(13, 5.6), constrained_layout=True)
    e_span = [lim.right, lim.left]  # lateral extent of what is drawn (clamped, see _top_finish)
    e_span += _top_lanelets(ax, run, xlo, xhi)  # projected onto the lane centre line
    _top_limits(ax, lim, xhi)
    e_span += _top_plans(ax, run)
    obst = _obstacles(run)
    ego_span, obst_span = _top_footprints(ax, run, obst, xlo, xhi)
    e_span += obst_span
    _top_executed(ax, run, obst)
    _top_finish(fig, ax, run, title, obst, (e_span, ego_span), (xlo, xhi))
    return fig


def _map_window(run, edges, cr_obst) -> tuple[float, float, float, float]:
    """The map view (xlo, xhi, ylo, yhi): the ego's sweep with the road around it, at least 1:4."""
    cx, cy, cyaw = run.ego_centre
    ox_, oy_, _ = run.to_output(cx, cy, cyaw)
    width = run.limits.left - run.limits.right
    m = max(8.0, 0.6 * width + 3.0)
    xlo, xhi = float(ox_.min()) - m, float(ox_.max()) + m
    ylo, yhi = float(oy_.min()) - m, float(oy_.max()) + m
    for k in ("left", "right"):
        xlo, xhi = min(xlo, edges[k][:, 0].min()), max(xhi, edges[k][:, 0].max())
        ylo, yhi = min(ylo, edges[k][:, 1].min()), max(yhi, edges[k][:, 1].max())
    for _, P in cr_obst:  # the file's obstacles near the ego's sweep (also those left out)
        c = P.mean(axis=0)
        if xlo - 25.0 < c[0] < xhi + 25.0 and ylo - 25.0 < c[1] < yhi + 25.0:
            xlo, xhi = min(xlo, P[:, 0].min() - 3.0), max(xhi, P[:, 0].max() + 3.0)
            ylo, yhi = min(ylo, P[:, 1].min() - 3.0), max(yhi, P[:, 1].max() + 3.0)
    dx, dy = xhi - xlo, yhi - ylo
    # at least 1:4 so that a straight road is not a hairline; figure shape follows the view
    if dy < dx / 4.0:
        ylo, yhi = 0.5 * (ylo + yhi) - dx / 8.0, 0.5 * (ylo + yhi) + dx / 8.0
    elif dx < dy / 4.0:
        xlo, xhi = 0.5 * (xlo + xhi) - dy / 8.0, 0.5 * (xlo + xhi) + dy / 8.0
    return xlo, xhi, ylo, yhi


def _map_road(ax, run, edges, cr_obst) -> None:
    """Draw the lanelet boundaries, road limits, CommonRoad obstacle shapes and centre line."""
    first = True
    for _, lb, rb in lanelet_boundaries(run):
        for b in (lb, rb):
            ax.plot(b[:, 0], b[:, 1], color="0.45", lw=0.8, zorder=2.5,
                    label="lanelet boundaries (CommonRoad)" if first else None)
            first = False
    ax.plot(*edges["left"].T, "k-", lw=2.2, zorder=2,
            label=f"road limits ({run.limits.left:+.2f} / {run.limits.right:+.2f} m from the "
                  f"lane centre)")
    ax.plot(*edges["right"].T, "k-", lw=2.2, zorder=2)
    first = True
    for oid, P in cr_obst:
        ax.add_patch(MplPolygon(P, closed=True, fc="none", ec="C4", ls="--", lw=1.0, zorder=8,
                                label="CommonRoad obstacle shapes at t = 0" if first else None))
        ax.annotate(f"{oid}", (P[:, 0].mean(), P[:, 1].max()), xytext=(0, 2),
                    textcoords="offset points", ha="center", fontsize=7, color="C4")
        first = False
    ax.plot(*edges["centre"].T, color="0.5", ls=":", lw=1, zorder=2,
            label="ego lane centre line")


def _map_plans(ax, run) -> None:
    """Draw the plans in the output frame: peer plans (CoG) and swerve's planned CoG paths."""
    from swerve.planning.verdict import Avoid

    first_peer = True
    for ev in run.events:
        if _is_peer(ev):
            g = _peer_cog(run, ev)
            if g is not None:
                px, py, _ = run.to_output(*g, np.zeros(len(g[0])))
                ax.plot(px, py, color="C1", lw=0.7, alpha=0.6, zorder=4,
                        label=_peer_label(run) if first_peer else None)
                first_peer = False
        elif isinstance(ev.verdict, Avoid) and getattr(ev, "reference", None) is not None:
            xr, yr = _reference_xy(ev)
            xr, yr, _ = run.to_output(xr, yr, np.zeros_like(xr))
            ax.plot(xr, yr, "--", color=_plan_colour(run, ev), lw=1.2, zorder=6,
                    label=f"planned CoG path at t = {ev.t:.2f} s")


def _map_footprints(ax, run, obst) -> None:
    """Draw the ego and obstacle footprints in the output frame every MAP_FOOTPRINT_DT."""
    veh = run.scenario.vehicle.params()
    t = run.sim.arrays["t"]
    cx, cy, cyaw = run.ego_centre
    idx = _footprint_indices(t, MAP_FOOTPRINT_DT)
    for i in idx:
        P = np.column_stack(run.to_output(*_corners(cx[i], cy[i], cyaw[i], veh.length,
                                                    veh.width).T, 0.0)[:2])
        ax.add_patch(MplPolygon(P, closed=True, fc="0.2", alpha=0.15, ec="0.2", lw=0.6,
                                zorder=3))
    for tr, (ox, oy, oyaw) in obst:
        for i in idx:
            Q = np.column_stack(run.to_output(*_corners(ox[i], oy[i], oyaw[i], tr.length,
                                                        tr.width).T, 0.0)[:2])
            ax.add_patch(_obstacle_patch(Q, t[i], tr))


def _map_executed(ax, run) -> None:
    """Draw the executed CoG path in the output frame with its start marked."""
    r = run.sim.arrays
    gx, gy, _ = run.to_output(r["x"], r["y"], r["psi"])
    ax.plot(gx, gy, "C0", lw=1.3, zorder=7, label="executed (CoG)")
    ax.plot(gx[0], gy[0], "o", color="C0", ms=4, zorder=8)
    ax.annotate("t = 0", (gx[0], gy[0]), xytext=(-4, 4), textcoords="offset points",
                ha="right", fontsize=8, color="C0")


def _map_finish(fig, ax, run, title: str, obst, window) -> None:
    """Legend proxies, the to-scale view, labels, title and legend of the map view."""
    xlo, xhi, ylo, yhi = window
    ax.add_patch(MplPolygon(np.zeros((3, 2)), fc="0.2", alpha=0.25, ec="0.2",
                            label=f"ego footprint every {MAP_FOOTPRINT_DT:g} s"))
    _obstacle_legend(ax, obst)
    ax.set_xlim(xlo, xhi)
    ax.set_ylim(ylo, yhi)
    ax.set_aspect("equal", adjustable="box")
    frame = ("scenario's Cartesian frame" if run.commonroad is not None else
             "origin at the ego front bumper at t = 0, x along its initial heading")
    ax.set_xlabel(f"x [m]  ({frame}; to scale)")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{title}: map view, {_outcome_text(run)}", fontsize=10)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", fontsize=8,
               ncol=3, frameon=False)
    ax.grid(True, alpha=0.3)


def _map_view(run, title: str):
    """The map view: the run in the output frame to scale."""
    edges = road_edges(run)
    cr_obst = commonroad_obstacle_outlines(run)
    window = xlo, xhi, ylo, yhi = _map_window(run, edges, cr_obst)
    dx, dy = xhi - xlo, yhi - ylo
    w = 12.0
    h = float(np.clip(w * dy / dx + 1.2, 4.0, 11.0))
    fig, ax = plt.subplots(figsize=(w, h), constrained_layout=True)
    _map_road(ax, run, edges, cr_obst)
    _map_plans(ax, run)
    obst = _obstacles(run)
    _map_footprints(ax, run, obst)
    _map_executed(ax, run)
    _map_finish(fig, ax, run, title, obst, window)
    return fig


def _time_series(run, title: str, out_dir: Path) -> list[tuple[Path, str]]:
    r = run.sim.arrays
    t = r["t"]
    s = run.summary
    rho_max = next((ev.verdict.rho_max for ev in run.events
                    if getattr(ev, "verdict", None) is not None), None)
    v_rel = r["v"] / r["v"].max() if r["v"].max() > 0 else r["v"]
    figs = []
    # the tracker's own reference: the CPC's previewed yaw rate, cpc-ff's model yaw rate; the
    # LQ preview law has none (it reads the whole window ahead: its r_ref is v rho at the CoG)
    ref = {"cpc": ("previewed reference r_ref = v rho(s + v T_r)",
                   "previewed curvature (v T_r ahead)"),
           "cpc-ff": ("feedforward model's yaw rate r_ref", "model yaw rate / v")}.get(
        s.get("controller"))
    yaw = [(r["r"], "C0", "actual r"),
           (r["kappa"] * r["v"], "k:", "needed rho v (reference at the CoG)")]
    curv = [(r["kappa"], "C0", "reference curvature at the CoG")]
    if ref is not None:
        yaw.insert(0, (r["r_ref"], "C1--", ref[0]))
        curv.insert(0, (r["kappa_ref"], "C1--", ref[1]))
    series = [
        ("yaw_rate.png", "Yaw rate: " + ("previewed, " if ref else "") + "actual, rho v",
         "yaw rate [rad/s]", "yaw rate (cf. paper Figs. 17, 19)", yaw, None),
        ("curvature.png", "Curvature reference", "curvature [1/m]", "curvature reference",
         curv, rho_max),
        ("tracking_error.png", "Lateral tracking error e_cg", "e_cg [cm]",
         f"lateral tracking error (max {100 * s['max_tracking_error_m']:.1f} cm, RMS "
         f"{100 * s['rms_tracking_error_m']:.1f} cm)", [(100 * r["e_cg"], "C3", None)], None),
        ("steering.png", "Steering angle", "road-wheel angle [deg]",
         f"steering (peak rate {s['peak_steer_rate_radps']:.2f} rad/s)",
         [(np.degrees(r["delta_cmd"]), "C1--", "commanded"),
          (np.degrees(r["delta"]), "C0", "actual (road wheel)")], None),
        ("lateral_acceleration.png", "Lateral acceleration", "a_y [g], speed [-]",
         f"lateral acceleration (peak {s['peak_lateral_accel_g']:.2f} g)",
         [(r["a_y"] / G, "C2", "a_y [g]"), (v_rel, "0.5", "speed / initial speed")], None),
    ]
    for fname, caption, ylabel, what, lines, band in series:
        fig, ax = plt.subplots(figsize=(10, 4.2), constrained_layout=True)
        for y, style, lab in lines:
            ax.plot(t, y, style, label=lab)
        if band:
            ax.axhline(band, color="C3", ls=":", lw=1, label="+/- rho_max")
            ax.axhline(-band, color="C3", ls=":", lw=1)
        ax.axhline(0.0, color="k", lw=0.4)
        _events(ax, run)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(f"{title}: {what}")
        if any(lab for _, _, lab in lines):
            ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        figs.append((_save(fig, out_dir, fname), caption))
    return figs


# --- helpers ---------------------------------------------------------------------------------
def _from_output(run, xo, yo):
    """Output frame to world (the inverse of :meth:`RunResult.to_output`)."""
    x0, y0, p0 = run.frame
    c, s = np.cos(p0), np.sin(p0)
    xo, yo = np.asarray(xo), np.asarray(yo)
    return x0 + c * xo - s * yo, y0 + s * xo + c * yo


def _reference_xy(ev):
    """World CoG points of an Avoid's reference: through the manoeuvre and 2 s beyond."""
    v, ref = ev.verdict, ev.reference
    sr = np.linspace(0.0, min(ref.length, v.path.v * (v.path.t_finish + 2.0)), 300)
    xr, yr, _ = ref.pose(sr)
    return np.asarray(xr), np.asarray(yr)


def _peer_label(run) -> str:
    n = sum(1 for ev in run.events if _is_peer(ev))
    n_ok = sum(1 for ev in run.events if _is_peer(ev) and ev.feasible)
    return f"peer plans (CoG): {n_ok} feasible of {n} calls"


def _obstacle_legend(ax, obst) -> None:
    """Legend entries (proxy patches) for the obstacle footprints."""
    if not obst:
        return
    ax.add_patch(MplPolygon(np.zeros((3, 2)), fc="C3", alpha=0.4, ec="C3",
                            label="obstacle footprint (same times)"))
    if any(tr.detected_at > 0.0 for tr, _ in obst):
        ax.add_patch(MplPolygon(np.zeros((3, 2)), fc="none", ec="C3", ls=":",
                                label="obstacle not yet detected"))


def _obstacle_patch(xy, t: float, tr) -> MplPolygon:
    if t < tr.detected_at:
        return MplPolygon(xy, closed=True, fc="none", ec="C3", ls=":", lw=0.6, alpha=0.5,
                          zorder=3)
    return MplPolygon(xy, closed=True, fc="C3", alpha=0.6 if t == 0.0 else 0.25, ec="C3",
                      lw=0.6, zorder=3)


_PLAN_COLOURS = ("C1", "C4", "C5", "C6", "C8", "C9")


def _plan_colour(run, ev) -> str:
    """A colour per swerve plan (Avoid with a reference), in event order."""
    plans = [e for e in run.events if getattr(e, "reference", None) is not None]
    k = next(i for i, e in enumerate(plans) if e is ev)
    return _PLAN_COLOURS[k % len(_PLAN_COLOURS)]


def _areas(verdict) -> tuple:
    """A swerve verdict's collision areas (none without its planner context)."""
    if verdict is None or getattr(verdict, "_ctx", None) is None:
        return ()
    return verdict.areas


def _time_marks(ax, t, s, e, colour: str, below: bool) -> None:
    """Small time labels along a path (top view), every second."""
    if len(t) < 2:
        return
    for k in range(1, int(t[-1]) + 1):
        i = int(np.searchsorted(t, k - 1e-9))
        if i < len(t) and np.isfinite(s[i]):
            ax.annotate(f"{k} s", (s[i], e[i]), xytext=(0, -8 if below else 8),
                        textcoords="offset points", ha="center",
                        va="top" if below else "bottom", fontsize=7, color=colour, zorder=8)


def _events(ax, run) -> None:
    peer = any(_is_peer(ev) for ev in run.events)
    top = ax.get_ylim()[1]
    prev = None
    for ev in run.events:
        if peer:
            ok = bool(getattr(ev, "feasible", False))
            ax.axvline(ev.t, color="C2" if ok else "C3", ls="-", lw=0.5, alpha=0.4)
            if ok != prev:
                ax.text(ev.t, top, " plan" if ok else " infeasible", fontsize=7, va="top",
                        color="0.4")
            prev = ok
            continue
        ax.axvline(ev.t, color="0.5", ls="--", lw=0.8)
        ax.text(ev.t, top, f" {type(ev.verdict).__name__}", fontsize=7, va="top", color="0.4")
