"""The road's compiled kernels are the algorithms they replace: ``ReferencePath.to_frenet`` (the
judge's projections of a whole run) is the global scan's answer whatever the road and wherever the
points, in whatever order; the curvature integration is numpy's Gauss-Legendre rule."""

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


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-0.05, 0.05, **F), min_size=2, max_size=6),
       st.floats(20.0, 2000.0, **F), st.floats(-3.0, 3.0, **F), st.booleans())
def test_curvature_integration_is_gauss_legendre_of_the_exact_heading(kappas, length, psi0,
                                                                      step):
    """The compiled 8-point Gauss-Legendre steps of :func:`integrate_curvature` are numpy's
    vectorised rule on every interval (to 1e-12 m: its own error is below 1e-9 m on 500 m)."""
    from swerve.road import sampling as S

    s_k = np.linspace(0.0, length, len(kappas))
    if step and len(kappas) > 3:
        s_k[2] = s_k[1]  # a curvature step
    k_k = np.array(kappas)
    s, x, y, _, _ = S.integrate_curvature(s_k, k_k, 1.0, -2.0, psi0, 0.1)
    psi_k = S._heading_pieces(s_k, k_k, psi0)
    br = np.union1d(s, s_k)
    a, h = br[:-1], np.diff(br)
    piece = np.clip(np.searchsorted(s_k, 0.5 * (a + br[1:]), side="right") - 1, 0,
                    len(s_k) - 2)
    ph = S._heading_at(a[:, None] + h[:, None] * S._GL_X[None, :], s_k, k_k, psi_k,
                       piece[:, None])
    idx = np.searchsorted(br, s)
    xr = 1.0 + np.concatenate(([0.0], np.cumsum((np.cos(ph) * S._GL_W).sum(axis=1) * h)))
    yr = -2.0 + np.concatenate(([0.0], np.cumsum((np.sin(ph) * S._GL_W).sum(axis=1) * h)))
    np.testing.assert_allclose(x, xr[idx], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(y, yr[idx], rtol=0.0, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.integers(3, 200), st.integers(0, 2**31 - 1), st.sampled_from([0.1, 0.5]))
def test_a_splines_compiled_resampling_is_the_numpy_one(n, seed, ds):
    """``from_waypoints``' arc-length resampling with its spline's derivative compiled is the
    vectorised numpy one through scipy (to 1e-12 m and rad: the same arithmetic)."""
    from scipy.interpolate import CubicSpline

    from swerve.road.sampling import resample_parametric

    rng = np.random.default_rng(seed)
    u = np.concatenate(([0.0], np.cumsum(rng.uniform(0.2, 3.0, n - 1))))
    cs = CubicSpline(u, np.column_stack((np.cumsum(rng.uniform(0.5, 2.0, n)),
                                         np.cumsum(rng.normal(0.0, 0.3, n)))), axis=0)
    d1, d2 = cs.derivative(1), cs.derivative(2)

    def fn(uq):
        p, v, a = cs(uq), d1(uq), d2(uq)
        return p[..., 0], p[..., 1], v[..., 0], v[..., 1], a[..., 0], a[..., 1]

    ref = resample_parametric(fn, u, ds, du_max=ds)
    new = resample_parametric(fn, u, ds, du_max=ds, derivative=(d1.c, d1.x))
    for a, b in zip(ref, new, strict=True):
        assert a.shape == b.shape
        np.testing.assert_allclose(b, a, rtol=0.0, atol=1e-12)
