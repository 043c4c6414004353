"""ReferencePath construction, validation, sampling accuracy and end extension."""

import math

import numpy as np
import pytest
from scipy.special import fresnel

from swerve.errors import ParameterError
from swerve.road import ReferencePath


def clothoid_truth(c: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact clothoid kappa = c s from the origin along +x (Fresnel integrals)."""
    a = math.sqrt(math.pi / c)
    S, C = fresnel(np.asarray(s) * math.sqrt(c / math.pi))
    return a * C, a * S, 0.5 * c * np.asarray(s) ** 2


@pytest.mark.parametrize("radius", [5.0, 70.8, 1000.0])
def test_circle_from_curvature_closes(radius):
    p = ReferencePath.from_curvature([0.0, 2 * math.pi * radius], [1 / radius, 1 / radius])
    assert abs(p.x[-1] - p.x[0]) < 1e-6 and abs(p.y[-1] - p.y[0]) < 1e-6
    assert p.psi[-1] == pytest.approx(2 * math.pi, abs=1e-12)
    r = np.hypot(p.x, p.y - radius)
    assert np.max(np.abs(r - radius)) < 1e-6


def test_clothoid_500m_matches_fresnel():
    length, k_end = 500.0, 1 / 50.0
    p = ReferencePath.from_curvature([0.0, length], [0.0, k_end])
    xt, yt, pt = clothoid_truth(k_end / length, p.s)
    assert np.max(np.hypot(p.x - xt, p.y - yt)) < 1e-6
    assert np.max(np.abs(p.psi - pt)) < 1e-12
    assert np.max(np.abs(p.kappa - k_end / length * p.s)) < 1e-15
    # interpolated poses between the samples, too
    sq = np.linspace(0.0, length, 3001)[1:-1] + 0.0371
    xq, yq, pq = p.pose(sq)
    xt, yt, pt = clothoid_truth(k_end / length, sq)
    assert np.max(np.hypot(xq - xt, yq - yt)) < 1e-6
    assert np.max(np.abs(pq - pt)) < 1e-6


def test_piecewise_knots_and_curvature_step():
    p = ReferencePath.from_curvature([0.0, 10.0, 10.0, 30.0], [0.0, 0.0, 0.05, 0.05], x0=1.0,
                                     y0=2.0, psi0=0.3)
    assert (p.x[0], p.y[0], p.psi[0]) == (1.0, 2.0, 0.3)
    assert p.length == pytest.approx(30.0, abs=1e-12)
    assert p.psi[-1] == pytest.approx(0.3 + 0.05 * 20.0, abs=1e-12)
    assert p.curvature_at(5.0) == 0.0 and p.curvature_at(20.0) == pytest.approx(0.05)


def test_samples_uniform_contiguous_readonly():
    p = ReferencePath.from_curvature([0.0, 123.4], [0.0, 0.01], ds=0.1)
    assert np.allclose(np.diff(p.s), p.ds, rtol=0, atol=1e-12)
    assert 0.09 < p.ds <= 0.1
    for a in (p.s, p.x, p.y, p.psi, p.kappa):
        assert a.dtype == np.float64 and a.flags.c_contiguous and not a.flags.writeable
    with pytest.raises(AttributeError):
        p.foo = 1
    with pytest.raises(AttributeError):
        p._s = p.s
    with pytest.raises(ValueError):
        p.x[0] = 5.0


def test_straight():
    p = ReferencePath.straight(50.0, x0=1.0, y0=-2.0, psi0=math.pi / 4)
    assert p.length == pytest.approx(50.0)
    x, y, psi = p.pose_at(50.0)
    assert (x, y) == pytest.approx((1 + 50 / math.sqrt(2), -2 + 50 / math.sqrt(2)))
    assert np.all(p.kappa == 0.0)
    with pytest.raises(ParameterError, match="length"):
        ReferencePath.straight(0.0)


def test_beyond_the_ends_is_a_straight_extension_with_zero_curvature():
    radius = 40.0
    p = ReferencePath.from_curvature([0.0, math.pi * radius], [1 / radius, 1 / radius])
    end = p.pose_at(p.length)
    assert p.curvature_at(p.length) == pytest.approx(1 / radius)
    assert p.curvature_at(0.0) == pytest.approx(1 / radius)
    assert p.curvature_at(-0.01) == 0.0 and p.curvature_at(p.length + 0.01) == 0.0
    x, y, psi = p.pose_at(p.length + 7.0)
    assert x == pytest.approx(end[0] + 7.0 * math.cos(end[2]), abs=1e-12)
    assert y == pytest.approx(end[1] + 7.0 * math.sin(end[2]), abs=1e-12)
    assert psi == end[2]
    assert p.pose_at(-3.0) == pytest.approx((-3.0, 0.0, 0.0), abs=1e-12)
    k = p.curvature(np.array([-1.0, 0.5 * p.length, p.length + 1.0]))
    assert k.tolist() == pytest.approx([0.0, 1 / radius, 0.0])


def test_waypoints_circle_and_line():
    th = np.linspace(0.0, math.pi, 60)
    p = ReferencePath.from_waypoints(30 * np.sin(th), 30 - 30 * np.cos(th))
    assert p.length == pytest.approx(30 * math.pi, rel=1e-5)
    assert np.max(np.abs(p.kappa - 1 / 30)) < 3e-4
    assert np.max(np.abs(np.hypot(p.x, p.y - 30) - 30)) < 1e-4
    line = ReferencePath.from_waypoints([0.0, 10.0], [0.0, 5.0])
    assert line.length == pytest.approx(math.hypot(10, 5), rel=1e-12)
    assert np.max(np.abs(line.kappa)) < 1e-12
    assert np.max(np.abs(line.psi - math.atan2(5, 10))) < 1e-12


def test_waypoints_duplicates_removed():
    p = ReferencePath.from_waypoints([0.0, 0.0, 5.0, 5.0, 10.0], [0.0, 0.0, 0.0, 0.0, 0.0])
    assert p.length == pytest.approx(10.0, rel=1e-12)
    assert np.max(np.abs(p.y)) < 1e-12


@pytest.mark.parametrize("x, y", [([], []), ([1.0], [2.0]), ([3.0, 3.0], [1.0, 1.0])])
def test_waypoints_need_two_points(x, y):
    with pytest.raises(ParameterError, match="waypoints.*>= 2"):
        ReferencePath.from_waypoints(x, y)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_waypoints_reject_nan(bad):
    with pytest.raises(ParameterError, match="waypoints"):
        ReferencePath.from_waypoints([0.0, 1.0, 2.0], [0.0, bad, 0.0])


def test_constructor_validation_names_the_field():
    s = np.arange(5) * 0.1
    with pytest.raises(ParameterError, match="path.x"):
        ReferencePath(s, np.zeros(4), np.zeros(5), np.zeros(5), np.zeros(5))
    with pytest.raises(ParameterError, match="uniform"):
        ReferencePath([0.0, 0.1, 0.3], np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
    with pytest.raises(ParameterError, match="increasing"):
        ReferencePath([0.0, 0.0, 0.1], np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
    with pytest.raises(ParameterError, match="path.kappa"):
        ReferencePath(s, s, s, s, [0, 0, math.nan, 0, 0])
    with pytest.raises(ParameterError, match="s_knots"):
        ReferencePath.from_curvature([0.0, 0.0], [0.0, 1.0])
    with pytest.raises(ParameterError, match="kappa_knots"):
        ReferencePath.from_curvature([0.0, 1.0], [0.0])
    with pytest.raises(ParameterError, match="path.ds"):
        ReferencePath.from_curvature([0.0, 1.0], [0.0, 0.0], ds=0.0)
