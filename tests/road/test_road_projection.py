"""Projection onto paths: exact on circles, accurate on clothoids, warm start == global."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit
from scipy.special import fresnel

from swerve.errors import ParameterError
from swerve.road import ReferencePath, dlc, interp_uniform, project_index, wide_bend
from swerve.road.kernels import pose_uniform


def clothoid_truth(c: float, s: float) -> tuple[float, float, float]:
    """Exact clothoid kappa = c s from the origin along +x (Fresnel integrals)."""
    a = math.sqrt(math.pi / c)
    S, C = fresnel(s * math.sqrt(c / math.pi))
    return a * C, a * S, 0.5 * c * s * s

ANGLE = 1.5 * math.pi  # a 3/4 circle: every interior angle has a unique closest point


def arc(radius: float) -> ReferencePath:
    return ReferencePath.from_curvature([0.0, ANGLE * radius], [1 / radius, 1 / radius])


@settings(max_examples=300, deadline=None)
@given(radius=st.floats(5.0, 500.0), theta=st.floats(0.1, ANGLE - 0.1),
       frac=st.floats(0.5, 1.5), sign=st.sampled_from([1.0, -1.0]))
def test_projection_exact_on_circles(radius, theta, frac, sign):
    p = arc(radius)
    if sign < 0:  # a clockwise circle, centre at (0, -R)
        p = ReferencePath(p.s, p.x, -p.y, -p.psi, -p.kappa)
    r = frac * radius
    px, py = r * math.sin(theta), sign * (radius - r * math.cos(theta))
    pr = p.project(px, py)
    assert abs(pr.e - sign * (radius - r)) < 1e-6
    assert abs(pr.s - radius * theta) < 1e-6
    assert abs(pr.psi_path - sign * theta) < 1e-9
    assert pr.kappa == pytest.approx(sign / radius, rel=1e-12)


@settings(max_examples=300, deadline=None)
@given(s=st.floats(0.5, 499.5), e=st.floats(-2.0, 2.0))
def test_projection_on_clothoid(s, e):
    length, k_end = 500.0, 1 / 50.0
    p = _clothoid(length, k_end)
    x, y, psi = (float(v) for v in clothoid_truth(k_end / length, s))
    pr = p.project(x - e * math.sin(psi), y + e * math.cos(psi))
    assert abs(pr.e - e) < 1e-4
    assert abs(pr.s - s) < 1e-4
    assert abs(pr.psi_path - psi) < 1e-6
    assert pr.kappa == pytest.approx(k_end / length * s, abs=1e-9)


_CACHE: dict = {}


def _clothoid(length: float, k_end: float) -> ReferencePath:
    key = (length, k_end)
    if key not in _CACHE:
        _CACHE[key] = ReferencePath.from_curvature([0.0, length], [0.0, k_end])
    return _CACHE[key]


def _dlc90() -> ReferencePath:
    if "dlc" not in _CACHE:
        _CACHE["dlc"] = dlc(90.0)
    return _CACHE["dlc"]


@settings(max_examples=200, deadline=None)
@given(s=st.floats(0.0, 270.0), e=st.floats(-4.0, 4.0), guess=st.floats(-20.0, 20.0))
def test_warm_start_equals_global(s, e, guess):
    p = _dlc90()
    x, y = p.from_frenet(s, e)
    g = p.project(float(x), float(y))
    w = p.project(float(x), float(y), s_guess=s + guess)
    assert w.s == pytest.approx(g.s, abs=1e-12) and w.e == pytest.approx(g.e, abs=1e-12)
    assert w.psi_path == g.psi_path and w.kappa == g.kappa
    assert abs(g.s - s) < 1e-6 and abs(g.e - e) < 1e-6


def test_project_beyond_the_ends():
    p = arc(30.0)
    pr = p.project(-5.0, 1.5)  # before the start: straight extension along -x
    assert pr == pytest.approx((-5.0, 1.5, 0.0, 0.0), abs=1e-12)
    x, y, psi = p.pose_at(p.length + 4.0)
    xe, ye = x - 0.7 * math.sin(psi), y + 0.7 * math.cos(psi)
    pr = p.project(xe, ye, s_guess=p.length)
    assert pr.s == pytest.approx(p.length + 4.0, abs=1e-9)
    assert pr.e == pytest.approx(0.7, abs=1e-9)
    assert pr.kappa == 0.0


@njit
def _track(s, x, y, psi, kappa, px, py):
    """Warm-started projection of a sequence of points from numba code."""
    out = np.empty(px.shape[0])
    i = 0
    for k in range(px.shape[0]):
        i, sp, e, _, _ = project_index(s, x, y, psi, kappa, px[k], py[k], i)
        out[k] = e
    return out


def test_kernels_callable_from_numba():
    p = wide_bend()
    sq = np.linspace(0.0, p.length, 2001)
    e_true = 0.5 * np.sin(sq / 20.0)
    px, py = p.from_frenet(sq, e_true)
    e = _track(p.s, p.x, p.y, p.psi, p.kappa, px, py)
    assert np.max(np.abs(e - e_true)) < 1e-6
    i, sp, ep, _, _ = project_index(p.s, p.x, p.y, p.psi, p.kappa, float(px[700]),
                                    float(py[700]), -1)
    assert sp == pytest.approx(sq[700], abs=1e-6) and 0 <= i < len(p) - 1
    assert interp_uniform(p.s, p.kappa, 150.0) == pytest.approx(p.curvature_at(150.0))
    assert interp_uniform(p.s, p.kappa, -1.0) == p.kappa[0]
    assert pose_uniform(p.s, p.x, p.y, p.psi, 150.0) == p.pose_at(150.0)


def test_bad_s_guess_raises():
    p = arc(10.0)
    with pytest.raises(ParameterError, match="s_guess"):
        p.project(1.0, 1.0, s_guess=math.nan)
    line = ReferencePath.straight(100.0)
    assert line.project(30.0, 1.0, s_guess=1e9) == pytest.approx((30.0, 1.0, 0.0, 0.0))
    assert line.project(30.0, 1.0, s_guess=-1e9) == pytest.approx((30.0, 1.0, 0.0, 0.0))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), spread=st.floats(0.5, 80.0))
def test_vectorised_projection_is_the_global_scans(seed, spread):
    # project_many prunes its nearest-sample search by blocks: the same answer, to the bit, as
    # the global scan of project_index, on a winding road and on points near and far from it
    rng = np.random.default_rng(seed)
    knots = np.linspace(0.0, 600.0, 7)
    p = ReferencePath.from_curvature(knots, rng.uniform(-0.02, 0.02, 7))
    i = rng.integers(0, len(p.s), 300)
    px = p.x[i] + rng.normal(0.0, spread, 300)
    py = p.y[i] + rng.normal(0.0, spread, 300)
    s_v, e_v = p.to_frenet(px, py)
    one = [project_index(p.s, p.x, p.y, p.psi, p.kappa, float(a), float(b), -1)
           for a, b in zip(px, py, strict=True)]
    assert np.array_equal(s_v, [r[1] for r in one])
    assert np.array_equal(e_v, [r[2] for r in one])
