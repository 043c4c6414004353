"""Collision polygons (eq. 12-14): each obstacle's bbox, grown and swept over its window.

The polygon of an obstacle is the octagon around its bounding box grown by the safety distance,
swept along the obstacle's motion over the time window in which it can overlap the ego car
longitudinally; :func:`rect_hits_poly` tests an oriented footprint against it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SQ2M1 = math.sqrt(2.0) - 1.0


@njit(cache=True)
def window(gap_g, Lg, v, vx, L_e, e, t_cap):
    """Times when the (grown) obstacle and the ego (extended by e fore and aft) overlap in s."""
    dv = v - vx
    lo_num = gap_g - e
    hi_num = gap_g + Lg + L_e + e
    if abs(dv) < 1e-9:
        if lo_num < 0.0 < hi_num:
            return 0.0, t_cap
        return np.nan, np.nan
    if dv > 0.0:
        t1 = lo_num / dv
        t2 = hi_num / dv
    else:
        t1 = hi_num / dv
        t2 = lo_num / dv
    t1 = max(t1, 0.0)
    t2 = min(t2, t_cap)
    if t2 <= t1:
        return np.nan, np.nan
    return t1, t2


@njit(cache=True)
def _cross(ox, oy, ax, ay, bx, by):
    """z of (a - o) x (b - o): > 0 for a left (ccw) turn o -> a -> b."""
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


@njit(cache=True)
def convex_hull(px, py, m, hx, hy):
    """Counter-clockwise convex hull (monotone chain, collinear points dropped); vertex count."""
    idx = np.empty(m, np.int64)
    for i in range(m):
        idx[i] = i
    for i in range(1, m):  # insertion sort by (x, y)
        j = i
        while j > 0:
            a = idx[j - 1]
            b = idx[j]
            if px[a] > px[b] or (px[a] == px[b] and py[a] > py[b]):
                idx[j - 1] = b
                idx[j] = a
                j -= 1
            else:
                break
    k = 0
    for ii in range(m):
        i = idx[ii]
        while k >= 2 and _cross(hx[k - 2], hy[k - 2], hx[k - 1], hy[k - 1], px[i], py[i]) <= 0.0:
            k -= 1
        hx[k] = px[i]
        hy[k] = py[i]
        k += 1
    lower = k + 1
    for ii in range(m - 2, -1, -1):
        i = idx[ii]
        while k >= lower and _cross(hx[k - 2], hy[k - 2], hx[k - 1], hy[k - 1],
                                    px[i], py[i]) <= 0.0:
            k -= 1
        hx[k] = px[i]
        hy[k] = py[i]
        k += 1
    return k - 1 if k > 1 else k


@njit(cache=True, inline="always")
def _octagon_edges(x0, x1, y0, y1, g, c, ea, ex, ey, eid):
    """Edges (angle, vector, id k) of the octagon around the box grown by g; their count, 8."""
    # ccw from the bottom edge; the chamfers (odd k) cut the corners at c = g (sqrt 2 - 1)
    ch = (g - c) * math.sqrt(2.0)
    lens = (x1 - x0 + 2.0 * c, ch, y1 - y0 + 2.0 * c, ch)
    step = math.sqrt(0.5)
    for k in range(8):
        ln = lens[k % 4]
        ca = (1.0, step, 0.0, -step, -1.0, -step, 0.0, step)[k]
        sa = (0.0, step, 1.0, step, 0.0, -step, -1.0, -step)[k]
        ea[k] = k * 0.25 * math.pi
        ex[k] = ln * ca
        ey[k] = ln * sa
        eid[k] = k
    return 8


@njit(cache=True, inline="always")
def _add_sweep(dx, dy, ea, ex, ey, eid, m):
    """Merge the sweep edges (+d: id 8, -d: id 9) into the m edges by angle; the new count."""
    if not math.hypot(dx, dy) > 1e-12:
        return m
    th = math.atan2(dy, dx)
    if th < 0.0:
        th += 2.0 * math.pi
    th2 = th + math.pi
    if th2 >= 2.0 * math.pi:
        th2 -= 2.0 * math.pi
    ea[m] = th
    ex[m] = dx
    ey[m] = dy
    eid[m] = 8
    ea[m + 1] = th2
    ex[m + 1] = -dx
    ey[m + 1] = -dy
    eid[m + 1] = 9
    m += 2
    for i in range(1, m):  # insertion sort by angle (nearly sorted)
        j = i
        while j > 0 and ea[j - 1] > ea[j]:
            ea[j - 1], ea[j] = ea[j], ea[j - 1]
            ex[j - 1], ex[j] = ex[j], ex[j - 1]
            ey[j - 1], ey[j] = ey[j], ey[j - 1]
            eid[j - 1], eid[j] = eid[j], eid[j - 1]
            j -= 1
    return m


@njit(cache=True, inline="always")
def _start_vertex(x0, y0, g, c, dx, dy, ex, ey, eid, m):
    """First vertex of the edge walk: the corner before the octagon's bottom edge, swept."""
    # the sweep offset runs 0 -> d -> 0 (or d -> 0 -> d) along the walk; the octagon's bottom
    # edge starts at its corner (x0 - c, y0 - g) plus the offset there
    plus_first = True
    for i in range(m):
        if eid[i] == 8:
            break
        if eid[i] == 9:
            plus_first = False
            break
    ox = 0.0 if plus_first else dx
    oy = 0.0 if plus_first else dy
    px = x0 - c
    py = y0 - g
    for i in range(m):
        if eid[i] == 0:
            break
        if eid[i] == 8:
            ox += dx
            oy += dy
        elif eid[i] == 9:
            ox -= dx
            oy -= dy
        px -= ex[i]
        py -= ey[i]
    px += ox
    py += oy
    return px, py


@njit(cache=True)
def swept_octagon(x0, x1, y0, y1, g, dx, dy, hx, hy):
    """Vertices (ccw) of the octagon around [x0,x1]x[y0,y1] grown by g, swept along (dx, dy)."""
    # The octagon circumscribes the box grown by a disc of radius g (chamfers tangent to the
    # corner arcs), so a shape outside it is at least g from the box. The sweep is the Minkowski
    # sum with the segment [0, d] (= the convex hull of the octagon at both ends), built by
    # merging the edge directions by angle: no sorting of points, at most 10 vertices.
    c = g * SQ2M1
    ea = np.empty(10)
    ex = np.empty(10)
    ey = np.empty(10)
    eid = np.empty(10, np.int64)
    m = _octagon_edges(x0, x1, y0, y1, g, c, ea, ex, ey, eid)
    m = _add_sweep(dx, dy, ea, ex, ey, eid, m)
    px, py = _start_vertex(x0, y0, g, c, dx, dy, ex, ey, eid, m)
    n = 0
    for i in range(m):
        if abs(ex[i]) + abs(ey[i]) <= 1e-12:
            continue
        hx[n] = px
        hy[n] = py
        n += 1
        px += ex[i]
        py += ey[i]
    return n


@njit(cache=True)
def build_poly(obs_row, ys, v, L_e, e, t_cap, P, meta, j):
    """Collision polygon j: the obstacle bbox grown by ys (octagon), swept over its window."""
    # ``obs_row`` = (gap to bbox rear, L_bb, W_bb, y centre, v_x, v_y). The window is that of the
    # grown obstacle against the ego extended by ``e`` fore and aft, so the obstacle stays inside
    # the polygon whenever the rotated ego footprint can overlap it longitudinally.
    gap = obs_row[0]
    L = obs_row[1]
    Wd = obs_row[2]
    y = obs_row[3]
    vx = obs_row[4]
    vy = obs_row[5]
    # an obstacle behind the ego car that is not faster has no window (t2 <= 0); one coming
    # from behind, or alongside, has one like any other
    t1, t2 = window(gap - ys, L + 2.0 * ys, v, vx, L_e, e, t_cap)
    if t1 != t1:
        meta[j, 1] = 0.0
        return
    hx = np.empty(12)
    hy = np.empty(12)
    x0 = gap + vx * t1
    yc = y + vy * t1
    dx = vx * (t2 - t1)
    dy = vy * (t2 - t1)
    nh = swept_octagon(x0, x0 + L, yc - 0.5 * Wd, yc + 0.5 * Wd, ys, dx, dy, hx, hy)
    for i in range(nh):
        P[j, i, 0] = hx[i]
        P[j, i, 1] = hy[i]
    # the bounding box in closed form (the octagon's is the box grown by ys; the sweep, when
    # there is one, adds d on its side), so that a polygon's box and window need no vertices
    sx, sy = (dx, dy) if math.hypot(dx, dy) > 1e-12 else (0.0, 0.0)
    xmin = x0 - ys + min(sx, 0.0)
    xmax = x0 + L + ys + max(sx, 0.0)
    ymin = yc - 0.5 * Wd - ys + min(sy, 0.0)
    ymax = yc + 0.5 * Wd + ys + max(sy, 0.0)
    for i in range(nh):
        i2 = (i + 1) % nh
        dx = hx[i2] - hx[i]
        dy = hy[i2] - hy[i]
        ln = math.hypot(dx, dy)
        nx = dy / ln
        ny = -dx / ln
        P[j, i, 2] = nx
        P[j, i, 3] = ny
        mx = -np.inf
        mn = np.inf
        for q in range(nh):
            pr = hx[q] * nx + hy[q] * ny
            mx = max(mx, pr)
            mn = min(mn, pr)
        P[j, i, 4] = mx
        P[j, i, 5] = mn
    meta[j, 0] = nh
    meta[j, 1] = 1.0
    meta[j, 2] = xmin
    meta[j, 3] = xmax
    meta[j, 4] = ymin
    meta[j, 5] = ymax
    meta[j, 6] = t1
    meta[j, 7] = t2


@njit(cache=True)
def rect_hits_poly(cx, cy, ux, uy, hl, hw, P, meta, j):
    """Separating-axis test: does the oriented rectangle overlap polygon j (touching: no)?"""
    ex = hl * abs(ux) + hw * abs(uy)
    ey = hl * abs(uy) + hw * abs(ux)
    if cx + ex <= meta[j, 2] or cx - ex >= meta[j, 3]:
        return False
    if cy + ey <= meta[j, 4] or cy - ey >= meta[j, 5]:
        return False
    nh = int(meta[j, 0])
    for i in range(nh):
        nx = P[j, i, 2]
        ny = P[j, i, 3]
        c = cx * nx + cy * ny
        r = hl * abs(ux * nx + uy * ny) + hw * abs(ux * ny - uy * nx)
        if c - r >= P[j, i, 4] or c + r <= P[j, i, 5]:
            return False
    for ax in range(2):
        if ax == 0:
            nx = ux
            ny = uy
            h = hl
        else:
            nx = -uy
            ny = ux
            h = hw
        c = cx * nx + cy * ny
        mn = np.inf
        mx = -np.inf
        for i in range(nh):
            pr = P[j, i, 0] * nx + P[j, i, 1] * ny
            mn = min(mn, pr)
            mx = max(mx, pr)
        if c - h >= mx or c + h <= mn:
            return False
    return True
