"""Numba kernels on the raw path arrays ``s, x, y, psi, kappa`` (uniform in ``s``).

Between two samples the path is modelled as the circular arc through both sample points whose
turning equals ``psi[i+1] - psi[i]``; arc length is mapped linearly onto ``s``. This model is
exact on lines and circles and within ~1e-8 m of a clothoid at ds = 0.1 m. Beyond either end the
path continues as a straight line with the end heading (curvature 0 there).

All kernels are ``@njit(cache=True)`` and may be called from other numba code with the arrays a
:class:`swerve.road.ReferencePath` exposes as attributes.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_T_TOL = 1e-12  # tolerance on the segment fraction when choosing a segment
_ALPHA_SMALL = 1e-8  # half turning angle below which a segment is treated as straight


@njit(cache=True)
def uniform_index(s_arr, s_query):
    """Index ``i`` with ``s_arr[i] <= s_query < s_arr[i+1]`` in O(1), clamped to ``[0, n-2]``."""
    n = s_arr.shape[0]
    h = (s_arr[n - 1] - s_arr[0]) / (n - 1)
    i = int(math.floor((s_query - s_arr[0]) / h)) if h > 0.0 else 0
    if i < 0:
        return 0
    if i > n - 2:
        return n - 2
    return i


@njit(cache=True)
def interp_uniform(s_arr, vals, s_query):
    """Linear interpolation of ``vals`` at ``s_query`` in O(1); holds the end values outside."""
    n = s_arr.shape[0]
    if s_query <= s_arr[0]:
        return vals[0]
    if s_query >= s_arr[n - 1]:
        return vals[n - 1]
    i = uniform_index(s_arr, s_query)
    t = (s_query - s_arr[i]) / (s_arr[i + 1] - s_arr[i])
    return vals[i] + t * (vals[i + 1] - vals[i])


@njit(cache=True)
def curvature_uniform(s_arr, kappa, s_query):
    """Path curvature at ``s_query``: linear in the samples, 0 beyond the ends."""
    n = s_arr.shape[0]
    if s_query < s_arr[0] or s_query > s_arr[n - 1]:
        return 0.0
    return interp_uniform(s_arr, kappa, s_query)


@njit(cache=True)
def _arc_point(c, alpha, t):
    """Point at fraction ``t`` of the arc on a chord of length ``c`` (chord frame, left +)."""
    w = 1.0 - 2.0 * t
    if abs(alpha) < _ALPHA_SMALL:
        # first-order sagitta of the (nearly straight) arc
        return t * c, -0.5 * c * alpha * (1.0 - w * w) * 0.5
    sa = math.sin(alpha)
    u = 0.5 * c * (1.0 - math.sin(alpha * w) / sa)
    v = -c * math.sin(0.5 * alpha * (1.0 + w)) * math.sin(0.5 * alpha * (1.0 - w)) / sa
    return u, v


@njit(cache=True)
def pose_uniform(s_arr, x, y, psi, s_query):
    """Pose ``(x, y, psi)`` at ``s_query`` on the arc model; straight extension beyond the ends."""
    n = s_arr.shape[0]
    if s_query <= s_arr[0]:
        d = s_query - s_arr[0]
        return x[0] + d * math.cos(psi[0]), y[0] + d * math.sin(psi[0]), psi[0]
    if s_query >= s_arr[n - 1]:
        d = s_query - s_arr[n - 1]
        return (x[n - 1] + d * math.cos(psi[n - 1]), y[n - 1] + d * math.sin(psi[n - 1]),
                psi[n - 1])
    i = uniform_index(s_arr, s_query)
    t = (s_query - s_arr[i]) / (s_arr[i + 1] - s_arr[i])
    dx = x[i + 1] - x[i]
    dy = y[i + 1] - y[i]
    c = math.hypot(dx, dy)
    theta = psi[i + 1] - psi[i]
    if c == 0.0:
        return x[i], y[i], psi[i] + t * theta
    cu = dx / c
    cv = dy / c
    u, v = _arc_point(c, 0.5 * theta, t)
    return x[i] + u * cu - v * cv, y[i] + u * cv + v * cu, psi[i] + t * theta


@njit(cache=True)
def _project_segment(x, y, psi, i, px, py):
    """Project on segment ``i``: returns ``(t, e)`` (fraction, signed offset).

    First the exact foot point on the segment's arc (the fraction ``t``), then one Newton step
    so that ``P - r(t)`` is normal to the *interpolated* heading ``psi[i] + t dpsi``, which makes
    projection the exact inverse of ``from_frenet`` (a no-op on circles, where both agree).
    """
    dx = x[i + 1] - x[i]
    dy = y[i + 1] - y[i]
    c = math.hypot(dx, dy)
    qx = px - x[i]
    qy = py - y[i]
    theta = psi[i + 1] - psi[i]
    if c == 0.0:
        return 0.0, -qx * math.sin(psi[i]) + qy * math.cos(psi[i])
    cu = dx / c
    cv = dy / c
    pu = qx * cu + qy * cv  # along the chord
    pv = -qx * cv + qy * cu  # left of the chord
    alpha = 0.5 * theta
    if abs(alpha) < _ALPHA_SMALL:
        t = pu / c
        arc_len = c
    else:
        sa = math.sin(alpha)
        k = 2.0 * sa / c  # signed curvature of the segment arc
        phi = math.atan2(-k * (pu - 0.5 * c), math.cos(alpha) - k * pv)
        t = 0.5 * (1.0 - phi / alpha)
        arc_len = c * alpha / sa
    u, v = _arc_point(c, alpha, t)
    # residual P - r(t) in the world frame, then in the frame of the interpolated heading
    rx = qx - (u * cu - v * cv)
    ry = qy - (u * cv + v * cu)
    ps = psi[i] + t * theta
    cp = math.cos(ps)
    sp = math.sin(ps)
    along = rx * cp + ry * sp
    e = -rx * sp + ry * cp  # second-order accurate after the Newton step below
    t += along / (arc_len - e * theta)
    return t, e


@njit(cache=True)
def _nearest_sample(x, y, px, py, i_guess):
    """Nearest sample: walk from ``i_guess`` while the distance drops, or global if < 0."""
    n = x.shape[0]
    if i_guess < 0:
        best = 0
        dbest = (x[0] - px) ** 2 + (y[0] - py) ** 2
        for j in range(1, n):
            d = (x[j] - px) ** 2 + (y[j] - py) ** 2
            if d < dbest:
                dbest = d
                best = j
        return best
    j = min(i_guess, n - 1)
    dj = (x[j] - px) ** 2 + (y[j] - py) ** 2
    while j + 1 < n:
        d = (x[j + 1] - px) ** 2 + (y[j + 1] - py) ** 2
        if d >= dj:
            break
        j += 1
        dj = d
    while j > 0:
        d = (x[j - 1] - px) ** 2 + (y[j - 1] - py) ** 2
        if d >= dj:
            break
        j -= 1
        dj = d
    return j


@njit(cache=True)
def project_index(s, x, y, psi, kappa, px, py, i_guess):
    """Project ``(px, py)``: returns ``(i, s_p, e, psi_p, kappa_p)``; ``i_guess < 0`` = global.

    ``i`` is the segment used (pass it back as the next ``i_guess``: O(1) per call when the
    point moves little). ``e`` is the signed lateral offset, left of the path positive. Beyond
    the ends the path is extended as a straight line with the end heading and curvature 0.
    """
    return _project_from(s, x, y, psi, kappa, px, py, _nearest_sample(x, y, px, py, i_guess))


@njit(cache=True)
def _project_from(s, x, y, psi, kappa, px, py, j):
    """:func:`project_index` from the nearest sample j."""
    n = s.shape[0]
    # the segment after sample j if the point is ahead of it (central chord as tangent)
    if j == 0:
        i = 0
    elif j == n - 1:
        i = n - 2
    else:
        ahead = (px - x[j]) * (x[j + 1] - x[j - 1]) + (py - y[j]) * (y[j + 1] - y[j - 1])
        i = j if ahead >= 0.0 else j - 1
    t, e = _project_segment(x, y, psi, i, px, py)
    if t < -_T_TOL and i > 0 and i == j:
        t2, e2 = _project_segment(x, y, psi, i - 1, px, py)
        if t2 >= -_T_TOL:
            i, t, e = i - 1, t2, e2
    elif t > 1.0 + _T_TOL and i < n - 2 and i == j - 1:
        t2, e2 = _project_segment(x, y, psi, i + 1, px, py)
        if t2 <= 1.0 + _T_TOL:
            i, t, e = i + 1, t2, e2
    if (t < 0.0 and i == 0) or (t > 1.0 and i == n - 2):
        # before the start or past the end: straight extension with the end heading
        m = 0 if t < 0.0 else n - 1
        cp = math.cos(psi[m])
        sp = math.sin(psi[m])
        along = (px - x[m]) * cp + (py - y[m]) * sp
        lat = -(px - x[m]) * sp + (py - y[m]) * cp
        return i, s[m] + along, lat, psi[m], 0.0
    # inside, or in the tiny wedge outside a convex corner between two arcs: clamp
    t = min(max(t, 0.0), 1.0)
    s_p = s[i] + t * (s[i + 1] - s[i])
    psi_p = psi[i] + t * (psi[i + 1] - psi[i])
    kappa_p = kappa[i] + t * (kappa[i + 1] - kappa[i])
    return i, s_p, e, psi_p, kappa_p


BLOCK = 32
"""Samples per block of :func:`project_many`'s pruned global search."""


@njit(cache=True)
def _blocks(x, y):
    """(centre sample, radius) of each block of BLOCK samples: no sample of a block is farther
    from its centre sample than the radius."""
    n = x.shape[0]
    nb = (n + BLOCK - 1) // BLOCK
    cen = np.empty(nb, dtype=np.int64)
    rad = np.empty(nb)
    for b in range(nb):
        lo = b * BLOCK
        hi = min(lo + BLOCK, n)
        c = (lo + hi - 1) // 2
        r = 0.0
        for j in range(lo, hi):
            r = max(r, math.hypot(x[j] - x[c], y[j] - y[c]))
        cen[b] = c
        rad[b] = r
    return cen, rad


@njit(cache=True, inline="always")
def _dist(dx, dy):
    """|(dx, dy)| for pruning (within an ulp of hypot: the bounds carry a 1e-12 slack)."""
    return math.sqrt(dx * dx + dy * dy)


SUPER = 16
"""Blocks per super-block of :func:`_nearest_pruned`."""


@njit(cache=True)
def _supers(x, y, cen, rad):
    """(centre sample, radius) of each super-block of SUPER blocks: no sample of its blocks is
    farther from its centre than the radius (each block's centre distance plus its radius)."""
    nb = cen.shape[0]
    ns = (nb + SUPER - 1) // SUPER
    scen = np.empty(ns, dtype=np.int64)
    srad = np.empty(ns)
    for q in range(ns):
        lo = q * SUPER
        hi = min(lo + SUPER, nb)
        c = cen[(lo + hi - 1) // 2]
        r = 0.0
        for b in range(lo, hi):
            r = max(r, math.hypot(x[cen[b]] - x[c], y[cen[b]] - y[c]) + rad[b])
        scen[q] = c
        srad[q] = r * (1.0 + 1e-12) + 1e-12
    return scen, srad


@njit(cache=True)
def _nearest_pruned(x, y, px, py, cen, rad, scen, srad, j0):
    """The global nearest sample (the first of equals, as :func:`_nearest_sample`'s global
    scan), scanning only the super-blocks and blocks that can hold it: one whose centre is
    farther than a known distance by more than its radius cannot (triangle inequality). The
    first known distance is to sample ``j0`` (any sample: a point near the last one's nearest
    prunes almost everything at once), then to each centre."""
    ub = _dist(x[j0] - px, y[j0] - py)
    for q in range(scen.shape[0]):
        ub = min(ub, _dist(x[scen[q]] - px, y[scen[q]] - py))
    n = x.shape[0]
    nb = cen.shape[0]
    best = -1
    dbest = np.inf
    for q in range(scen.shape[0]):
        if _dist(x[scen[q]] - px, y[scen[q]] - py) - srad[q] > ub * (1.0 + 1e-12) + 1e-12:
            continue
        for b in range(q * SUPER, min(q * SUPER + SUPER, nb)):
            dcb = _dist(x[cen[b]] - px, y[cen[b]] - py)
            ub = min(ub, dcb)
            if dcb - rad[b] > ub * (1.0 + 1e-12) + 1e-12:
                continue
            for j in range(b * BLOCK, min(b * BLOCK + BLOCK, n)):
                d = (x[j] - px) ** 2 + (y[j] - py) ** 2
                if d < dbest:
                    dbest = d
                    best = j
    return best


@njit(cache=True)
def project_many(s, x, y, psi, kappa, px, py):
    """Global projection of every point: arrays ``(s_p, e, psi_p, kappa_p)``."""
    # each point's nearest sample by the pruned search (the global scan's answer), then the
    # projection from it as project_index's
    m = px.shape[0]
    s_out = np.empty(m)
    e_out = np.empty(m)
    psi_out = np.empty(m)
    k_out = np.empty(m)
    cen, rad = _blocks(x, y)
    scen, srad = _supers(x, y, cen, rad)
    j = 0
    for k in range(m):
        j = _nearest_pruned(x, y, px[k], py[k], cen, rad, scen, srad, j)
        _, s_out[k], e_out[k], psi_out[k], k_out[k] = _project_from(
            s, x, y, psi, kappa, px[k], py[k], j
        )
    return s_out, e_out, psi_out, k_out


@njit(cache=True)
def pose_many(s, x, y, psi, sq):
    """Vectorised :func:`pose_uniform`: arrays ``(x, y, psi)``."""
    m = sq.shape[0]
    xo = np.empty(m)
    yo = np.empty(m)
    po = np.empty(m)
    for k in range(m):
        xo[k], yo[k], po[k] = pose_uniform(s, x, y, psi, sq[k])
    return xo, yo, po


@njit(cache=True)
def curvature_many(s, kappa, sq):
    """Vectorised :func:`curvature_uniform`."""
    m = sq.shape[0]
    out = np.empty(m)
    for k in range(m):
        out[k] = curvature_uniform(s, kappa, sq[k])
    return out
