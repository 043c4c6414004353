"""Frenet conversions and offset paths."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swerve.errors import ParameterError
from swerve.road import ReferencePath, wide_bend

BEND = wide_bend()


@settings(max_examples=200, deadline=None)
@given(s=st.floats(-20.0, BEND.length + 20.0), e=st.floats(-10.0, 10.0))
def test_frenet_roundtrip(s, e):
    x, y = BEND.from_frenet(s, e)
    s2, e2 = BEND.to_frenet(x, y)
    assert abs(float(s2) - s) < 1e-6 and abs(float(e2) - e) < 1e-6
    x2, y2 = BEND.from_frenet(s2, e2)
    assert math.hypot(float(x2 - x), float(y2 - y)) < 1e-6


def test_from_frenet_formula_and_shapes():
    s = np.array([[0.0, 150.3], [250.0, 400.0]])
    e = np.array([[1.0, -2.0], [0.5, 3.0]])
    x, y = BEND.from_frenet(s, e)
    xp, yp, pp = BEND.pose(s)
    assert x.shape == (2, 2)
    np.testing.assert_array_equal(x, xp - e * np.sin(pp))
    np.testing.assert_array_equal(y, yp + e * np.cos(pp))
    s2, e2 = BEND.to_frenet(x, y)
    assert s2.shape == (2, 2)
    assert np.max(np.abs(s2 - s)) < 1e-6 and np.max(np.abs(e2 - e)) < 1e-6


@pytest.mark.parametrize("d", [-5.0, 2.0, 10.0])
def test_offset_of_circle_is_circle(d):
    radius = 40.0
    p = ReferencePath.from_curvature([0.0, 2 * math.pi * radius], [1 / radius, 1 / radius])
    o = p.offset(d)
    assert np.max(np.abs(np.hypot(o.x, o.y - radius) - (radius - d))) < 1e-6
    assert o.length == pytest.approx(2 * math.pi * (radius - d), abs=1e-6)
    assert np.max(np.abs(o.kappa - 1 / (radius - d))) < 1e-9
    assert 0.09 < o.ds <= 0.1
    pr = o.project(0.0, radius)  # the centre
    assert pr.e == pytest.approx(radius - d, abs=1e-6)


def test_offset_of_bend_is_parallel():
    o = BEND.offset(-1.75)
    s, e = BEND.to_frenet(o.x, o.y)
    assert np.max(np.abs(e + 1.75)) < 1e-6
    np.testing.assert_allclose(o.psi, BEND.pose(s)[2], atol=1e-6)


def test_offset_beyond_radius_raises():
    p = ReferencePath.from_curvature([0.0, 50.0], [0.1, 0.1])
    with pytest.raises(ParameterError, match="offset d"):
        p.offset(10.0)
    assert p.offset(-10.0).kappa[0] == pytest.approx(0.1 / 2.0)
