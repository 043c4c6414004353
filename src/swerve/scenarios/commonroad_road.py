"""CommonRoad import, the road: the ego lanelet, its route, the reference path and the limits.

The ego lanelet's chain of predecessors and successors (towards the planning problem's goal)
becomes the world-frame reference :class:`swerve.road.ReferencePath`; the outermost neighbours'
bounds over the stretch the run uses give the :class:`swerve.planning.RoadLimits` and the
curvature range; a road the planner cannot take is refused (:class:`UnsupportedScenario`). The
rules are in :mod:`swerve.scenarios.commonroad_import`.
"""

from __future__ import annotations

import math

import numpy as np

from swerve.planning import RoadLimits
from swerve.planning.types import CURVATURE_WINDOW_M, road_frame_violation
from swerve.road import ReferencePath
from swerve.scenarios.case import ROAD_BACK
from swerve.scenarios.commonroad_common import _SAMPLE, UnsupportedScenario, _densify, _wrap

CURVATURE_WINDOW = CURVATURE_WINDOW_M
"""Length [m] over which the road's curvature is averaged for its range (``swerve run``'s)."""
MAX_HEADING_OFFSET = math.radians(30.0)
"""Largest ego heading [rad] relative to its lanelet: beyond it the ego is not following it."""


def _ego_lanelet(net, cog: np.ndarray, psi: float):
    """The lanelet under the ego CoG that points closest to its heading."""
    ids = net.find_lanelet_by_position([cog])[0]
    if not ids:
        raise UnsupportedScenario(f"no lanelet under the ego car at ({cog[0]:.2f}, "
                                  f"{cog[1]:.2f})")
    best, best_d = None, math.inf
    for i in ids:
        ll = net.find_lanelet_by_id(i)
        d = abs(_wrap(psi - ll.orientation_by_position(cog)))
        if d < best_d:
            best, best_d = ll, d
    if best_d > MAX_HEADING_OFFSET:
        raise UnsupportedScenario(
            f"the ego heading is {math.degrees(best_d):.0f} deg off lanelet "
            f"{best.lanelet_id} under it (at most {math.degrees(MAX_HEADING_OFFSET):.0f} deg)")
    return best


def _heading(v: np.ndarray) -> np.ndarray:
    """Headings [rad] of a polyline's segments."""
    d = np.diff(v, axis=0)
    return np.arctan2(d[:, 1], d[:, 0])


def _pick(net, ids, ref_heading: float, forward: bool):
    """Of several successors (predecessors), the one whose heading changes least."""
    best, best_d = None, math.inf
    for i in ids:
        ll = net.find_lanelet_by_id(i)
        c = ll.center_vertices
        h = _heading(c)
        d = abs(_wrap(float(h[-1] if forward else h[0]) - ref_heading))
        if d < best_d:
            best, best_d = ll, d
    return best


def _route(net, ego_ll, goal_ids: set[int], max_hops: int = 200) -> set[int]:
    """Lanelet ids of the shortest successor chain from the ego lanelet to a goal lanelet
    (breadth first), or the empty set when no goal is reachable."""
    if not goal_ids:
        return set()
    parent = {ego_ll.lanelet_id: None}
    frontier = [ego_ll.lanelet_id]
    for _ in range(max_hops):
        nxt = []
        for i in frontier:
            if i in goal_ids:
                out = set()
                while i is not None:
                    out.add(i)
                    i = parent[i]
                return out
            for j in net.find_lanelet_by_id(i).successor or ():
                if j not in parent:
                    parent[j] = i
                    nxt.append(j)
        if not nxt:
            break
        frontier = nxt
    return set()


def goal_lanelets(net, pp) -> set[int]:
    """The planning problem's goal lanelets: those it names, else those under its goal
    positions' centres (empty when the goal has no position)."""
    ids: set[int] = set()
    named = getattr(pp.goal, "lanelets_of_goal_position", None) or {}
    for v in named.values():
        ids.update(int(i) for i in v)
    if ids:
        return ids
    for st in pp.goal.state_list:
        pos = getattr(st, "position", None)
        c = getattr(pos, "center", None)
        if c is None:
            continue
        for found in net.find_lanelet_by_position([np.asarray(c, dtype=float)]):
            ids.update(int(i) for i in found)
    return ids


def _chain(net, ego_ll, back: float, ahead: float, route: set[int] | None = None):
    """Lanelets from behind the ego lanelet to ahead of it, at least ``back``/``ahead`` m: at a
    fork the successor on ``route`` (towards the goal), else the one going straight on."""
    chain = [ego_ll]
    seen = {ego_ll.lanelet_id}
    length = float(np.sum(np.hypot(*np.diff(ego_ll.center_vertices, axis=0).T)))
    got = length
    cur = ego_ll
    while got < ahead + length and cur.successor:
        on_route = [i for i in cur.successor if route and i in route]
        nxt = _pick(net, on_route or cur.successor,
                    float(_heading(cur.center_vertices)[-1]), True)
        if nxt is None or nxt.lanelet_id in seen:
            break
        seen.add(nxt.lanelet_id)
        chain.append(nxt)
        got += float(np.sum(np.hypot(*np.diff(nxt.center_vertices, axis=0).T)))
        cur = nxt
    got, cur = length, ego_ll
    while got < back + length and cur.predecessor:
        prv = _pick(net, cur.predecessor, float(_heading(cur.center_vertices)[0]), False)
        if prv is None or prv.lanelet_id in seen:
            break
        seen.add(prv.lanelet_id)
        chain.insert(0, prv)
        got += float(np.sum(np.hypot(*np.diff(prv.center_vertices, axis=0).T)))
        cur = prv
    return chain


def _road(net, ego_ll, cog, psi, veh, ahead: float, route: set[int] | None = None):
    """(road, chain, s_front0, lateral offset, heading offset, stations where the map ends and
    where it starts)."""
    chain = _chain(net, ego_ll, ROAD_BACK + 50.0, ahead, route)
    pts = [chain[0].center_vertices]
    for ll in chain[1:]:
        c = ll.center_vertices
        pts.append(c[1:] if np.allclose(c[0], pts[-1][-1], atol=1e-6) else c)
    pts = np.concatenate(pts)
    full = ReferencePath.from_waypoints(pts[:, 0], pts[:, 1], ds=0.1)
    s_cg = full.project(cog[0], cog[1]).s
    s0 = s_cg + veh.cog_to_front - ROAD_BACK
    s = np.arange(s0, s_cg + veh.cog_to_front + ahead + 0.5 * _SAMPLE, _SAMPLE)
    x, y, _ = full.pose(s)
    road = ReferencePath.from_waypoints(x, y, ds=0.1)
    pr = road.project(cog[0], cog[1])
    map_end = float(full.s[-1]) - s0
    map_start = float(full.s[0]) - s0
    return (road, chain, pr.s + veh.cog_to_front, pr.e, _wrap(psi - pr.psi_path), map_end,
            map_start)


def _outer(net, ll, side: str):
    """The ego-``side`` bound of the outermost lanelet beside ``ll`` (any driving direction)."""
    cur, same, seen = ll, True, {ll.lanelet_id}
    while True:
        go_left = (side == "left") == same  # the neighbour on the ego's side of ``cur``
        nid = cur.adj_left if go_left else cur.adj_right
        if nid is None or nid in seen:
            break
        nsame = cur.adj_left_same_direction if go_left else cur.adj_right_same_direction
        seen.add(nid)
        cur, same = net.find_lanelet_by_id(nid), same == bool(nsame)
    left_bound = (side == "left") == same
    return cur, same, cur.left_vertices if left_bound else cur.right_vertices


def _neighbour(net, ll, side: str):
    """The lanelet directly ``side`` of ``ll`` (ego's sense), or None."""
    nid = ll.adj_left if side == "left" else ll.adj_right
    return None if nid is None else net.find_lanelet_by_id(nid)


def _limits_and_curvature(net, chain, road: ReferencePath, stretch, v0: float, mu: float):
    """(RoadLimits over the stretch, largest departure [1/m] of the windowed curvature)."""
    lo, hi = stretch
    lefts, rights = [], []
    for ll in chain:
        a, b = _stations(road, ll)
        if b < lo or a > hi:
            continue
        for side, acc in (("left", lefts), ("right", rights)):
            _, _, bound = _outer(net, ll, side)
            s, e = road.to_frenet(*_densify(bound).T)
            keep = (s >= lo) & (s <= hi)
            acc.append(e[keep])
    left = np.concatenate(lefts)
    right = np.concatenate(rights)
    if left.size == 0 or right.size == 0:
        raise UnsupportedScenario("road: no lanelet bound along the stretch the run uses")
    # the planner's constant curvature: the mean over the stretch
    _, _, p_lo = road.pose_at(lo)
    _, _, p_hi = road.pose_at(hi)
    kappa = (p_hi - p_lo) / (hi - lo)
    h = 0.5 * CURVATURE_WINDOW
    s = np.arange(lo + h, max(hi - h, lo + h) + 1e-9, 1.0)
    kw = road.mean_curvature(s, CURVATURE_WINDOW)
    dk = float(np.max(np.abs(kw - kappa)))
    k_lo, k_hi = float(min(np.min(kw), kappa)), float(max(np.max(kw), kappa))
    left, right = float(np.min(left)), float(np.max(right))
    check_road_bounds(k_lo, k_hi, left, right, v0, mu)
    return RoadLimits(left=left, right=right, curvature=float(kappa), curvature_min=k_lo,
                      curvature_max=k_hi), dk


def check_road_bounds(k_lo: float, k_hi: float, left: float, right: float, v0: float,
                      mu: float) -> None:
    """Refuse a road where the planner's closed form cannot hold
    (:func:`swerve.planning.types.road_frame_violation`)."""
    why = road_frame_violation(k_lo, k_hi, left, right, v0, mu)
    if why is not None:
        raise UnsupportedScenario(f"road: {why}")


def _stations(road: ReferencePath, ll) -> tuple[float, float]:
    """Road stations of a lanelet's centre line start and end."""
    s, _ = road.to_frenet(ll.center_vertices[[0, -1], 0], ll.center_vertices[[0, -1], 1])
    return float(s[0]), float(s[1])


def _check_intersections(net, chain, road: ReferencePath, stretch) -> list[int]:
    """The intersections the route runs straight through (ids); refuse a route that turns
    inside one (the planner plans a lateral shift on a lane that goes on, not a turn)."""
    turn: dict[int, tuple[int, str]] = {}
    through: dict[int, int] = {}
    for inter in net.intersections:
        for inc in inter.incomings:
            for kind in ("left", "right"):
                for i in getattr(inc, f"successors_{kind}") or set():
                    turn[i] = (inter.intersection_id, kind)
            for i in (inc.successors_straight or set()) | (inc.incoming_lanelets or set()):
                through[i] = inter.intersection_id
        for i in inter.crossings or set():
            through[i] = inter.intersection_id
    lo, hi = stretch
    crossed: list[int] = []
    for ll in chain:
        a, b = _stations(road, ll)
        if b < lo or a > hi:
            continue
        i = ll.lanelet_id
        if i in turn:
            inter, kind = turn[i]
            raise UnsupportedScenario(
                f"road: the route turns {kind} inside intersection {inter} (lanelet {i}) "
                f"within the {hi - lo:.0f} m the run uses: the planner plans a lateral shift "
                f"on a lane that goes on, not a turn")
        if i in through and through[i] not in crossed:
            crossed.append(through[i])
    return crossed


__all__ = ["CURVATURE_WINDOW", "MAX_HEADING_OFFSET", "check_road_bounds", "goal_lanelets"]
