"""``ReferencePath.to_frenet`` (the judge's projections of a whole run): each point's answer is
the global scan's (the first of the nearest samples, then the projection from it), whatever
the road and wherever the points, in whatever order."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from swerve.road import ReferencePath
from swerve.road import kernels as K

F = dict(allow_nan=False, allow_infinity=False)


def _scan(path, px, py):
    """The global scan, point by point (project_index without a guess)."""
    a = [K.project_index(path.s, path.x, path.y, path.psi, path.kappa, float(x), float(y), -1)
         for x, y in zip(px, py, strict=True)]
    return np.array([r[1] for r in a]), np.array([r[2] for r in a])


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-0.05, 0.05, **F), min_size=2, max_size=6),
       st.floats(50.0, 3000.0, **F), st.integers(0, 2**31 - 1), st.booleans())
def test_every_point_is_the_global_scans(kappas, length, seed, shuffle):
    rng = np.random.default_rng(seed)
    s_k = np.linspace(0.0, length, len(kappas))
    path = ReferencePath.from_curvature(s_k, kappas, ds=0.1)
    # a run's trajectory near the road, points far off it, points on samples (ties between
    # neighbours' distances), and the same points shuffled (a bad first bound for each)
    i = rng.integers(0, path.s.size, 200)
    t = np.linspace(0.0, 1.0, 300)
    px = np.concatenate([np.interp(t, [0, 1], [path.x[0], path.x[-1]]) + rng.normal(0, 3, 300),
                         rng.uniform(-2 * length, 2 * length, 50), path.x[i]])
    py = np.concatenate([np.interp(t, [0, 1], [path.y[0], path.y[-1]]) + rng.normal(0, 3, 300),
                         rng.uniform(-2 * length, 2 * length, 50), path.y[i] + 0.05])
    if shuffle:
        order = rng.permutation(px.size)
        px, py = px[order], py[order]
    s, e = path.to_frenet(px, py)
    s0, e0 = _scan(path, px, py)
    assert np.array_equal(s, s0) and np.array_equal(e, e0)
