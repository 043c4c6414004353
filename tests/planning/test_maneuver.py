"""Closed-form manoeuvre of eq. (15)-(16): cases, end conditions, analytic psi(t), y(t)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swerve.errors import PlanningError
from swerve.planning import kernels as kn
from swerve.planning import solve_maneuver

G = 9.81


def test_pure_sinusoid_shift_is_a_max_T2_over_2pi():
    """Fig. 7 (docs/paper.md): a pure sinusoid of period T_c at a_max shifts
    a_max T_c^2 / (2 pi)."""
    for v in (15.0, 25.0, 40.0):
        for T in (1.25, 2.0):
            a_max = 0.59 * G
            rho = a_max / v**2
            shift = a_max * T**2 / (2 * math.pi)
            m = solve_maneuver(v, T, shift, rho)
            assert m.case == 3
            assert m.rho1 == pytest.approx(rho, rel=1e-12)
            assert m.rho2 == pytest.approx(rho, rel=1e-12)
            assert m.T12 == 0.0 and m.T22 == 0.0
    # "T_c = 2 s gives 3.7 m" implies about 0.59 g (docs/paper.md)
    assert 0.59 * G * 2.0**2 / (2 * math.pi) == pytest.approx(3.7, abs=0.02)


def test_case3_matches_notes_closed_form():
    v, T, y = 25.0, 1.25, 1.0
    m = solve_maneuver(v, T, y, 0.02)
    assert m.case == 3
    assert m.rho1 == pytest.approx(2 * math.pi * (y / v**2) / T**2, rel=1e-12)


def test_case1_matches_notes_closed_form():
    """Symmetric limits: T = -c1 + sqrt(c1^2 - T_c^2/(2 pi) + Y/rho) (docs/paper.md)."""
    v, T, y, rho = 25.0, 1.25, 4.0, 0.0133
    m = solve_maneuver(v, T, y, rho)
    assert m.case == 1
    c1 = T * (0.25 + 1 / (2 * math.pi))
    Y = y / v**2
    t = -c1 + math.sqrt(c1**2 - T**2 / (2 * math.pi) + Y / rho)
    assert m.T12 == pytest.approx(t, rel=1e-10)
    assert m.T22 == pytest.approx(t, rel=1e-10)
    assert m.rho1 == m.rho2 == rho


def test_case2_matches_notes_closed_form():
    """rho_1max > rho_2max: T12 = 0, rho2 = rho_2max, T22 and rho1 from docs/paper.md."""
    v, T = 25.0, 1.25
    rho_max, kappa = 0.0133, -0.003  # left manoeuvre on a right-hand bend: R1 > R2
    R1, R2 = rho_max - kappa, rho_max + kappa
    c2 = T * (0.5 + 1 / (2 * math.pi))
    # choose y so that case 2 holds: between the case-3 limit with rho = R2 and case 1
    y = 2.0
    m = solve_maneuver(v, T, y, rho_max, kappa=kappa, rho0=kappa)
    assert m.case == 2
    Y = y / v**2
    t22 = -c2 + math.sqrt(c2**2 - 2 * (T**2 / (2 * math.pi) - Y / R2))
    assert m.T12 == 0.0
    assert m.rho2 == pytest.approx(R2, rel=1e-12)
    assert m.T22 == pytest.approx(t22, rel=1e-9)
    assert m.rho1 == pytest.approx(R2 * (1 + math.pi * t22 / T), rel=1e-9)
    assert m.rho1 <= R1


def test_paper_heading_and_shift_equations_hold():
    """The printed psi(t_end) and y(t_end) (exact where psi(t_end) = 0) give the solution."""
    v, T, rho = 25.0, 1.25, 0.0133
    for y in (0.5, 2.0, 4.0, 7.0):
        m = solve_maneuver(v, T, y, rho)
        r1, r2, t12, t22 = m.rho1, m.rho2, m.T12, m.T22
        psi = v * (r1 * T / math.pi + r1 * t12 - r2 * T / math.pi - r2 * t22)
        yy = v**2 * (T**2 / (4 * math.pi) * (r1 + r2) + 0.5 * (r1 * t12**2 + r2 * t22**2)
                     + T * (0.25 + 1 / (2 * math.pi)) * (r1 * t12 + r2 * t22))
        assert abs(psi) < 1e-12
        assert yy == pytest.approx(y, abs=1e-9)


def test_t5_sign_misprint_is_corrected():
    """Eq. (15) T5 must be -rho2 (docs/paper.md, misprint 1): curvature is continuous."""
    m = solve_maneuver(25.0, 1.25, 6.0, 0.0133)
    assert m.case == 1
    b = m.path.segs[:, kn.C_T]
    for t in b[1:]:
        assert m.rho(t - 1e-9) == pytest.approx(m.rho(t + 1e-9), abs=1e-9)
    t5 = m.t0 + 0.75 * m.T_c + m.T12 + 0.5 * m.T22
    assert m.rho(t5) == pytest.approx(-m.rho2)


def test_analytic_psi_and_y_match_numerical_integration(plan_oracles):
    for kw in (dict(), dict(psi0=0.02, rho0=0.004, y0=0.3), dict(kappa=0.004, rho0=0.004)):
        m = solve_maneuver(25.0, 1.4, 3.0, 0.0133, t0=0.2, **kw)
        ts, psi, y = plan_oracles.rho_numeric_integral(m.path, m.t_finish + 0.5)
        assert np.max(np.abs(psi - m.psi(ts))) < 1e-8
        assert np.max(np.abs(y - m.y(ts))) < 1e-7


def test_right_manoeuvre_is_the_mirrored_left_one():
    left = solve_maneuver(25.0, 1.25, 3.0, 0.0133, psi0=0.01, rho0=0.002, kappa=0.001)
    right = solve_maneuver(25.0, 1.25, -3.0, 0.0133, psi0=-0.01, rho0=-0.002, kappa=-0.001)
    assert right.side == "right" and left.side == "left"
    ts = np.linspace(0, 3, 50)
    assert np.allclose(left.y(ts), -right.y(ts), atol=1e-12)
    assert np.allclose(left.rho(ts), -right.rho(ts), atol=1e-15)
    assert (left.case, left.T12, left.T22) == (right.case, right.T12, right.T22)


def test_preview_segment_holds_the_current_curvature():
    m = solve_maneuver(25.0, 1.25, 3.0, 0.0133, rho0=0.002, t0=0.25)
    assert m.rho(np.linspace(0, 0.25, 11)) == pytest.approx(np.full(11, 0.002))
    assert m.s_start == pytest.approx(25.0 * 0.25)


def test_bad_arguments_raise_planning_error():
    with pytest.raises(PlanningError, match="T_c"):
        solve_maneuver(25.0, 0.0, 3.0, 0.01)
    with pytest.raises(PlanningError, match="rho_max"):
        solve_maneuver(25.0, 1.0, 3.0, float("nan"))
    with pytest.raises(PlanningError, match="side"):
        solve_maneuver(25.0, 1.0, 3.0, 0.01, side="up")


finite = dict(allow_nan=False, allow_infinity=False)


@settings(max_examples=2500, deadline=None)
@given(v=st.floats(30 / 3.6, 150 / 3.6, **finite), mu=st.floats(0.2, 1.0, **finite),
       T=st.floats(0.6, 12.0, **finite), y=st.floats(-9.0, 9.0, **finite),
       psi0=st.floats(-0.05, 0.05, **finite), f0=st.floats(-0.5, 0.5, **finite),
       fk=st.floats(-0.5, 0.5, **finite), y0=st.floats(-0.5, 0.5, **finite),
       t0=st.floats(0.0, 0.3, **finite))
def test_end_conditions_limits_and_case_order(plan_oracles, v, mu, T, y, psi0, f0, fk, y0, t0):
    """psi_end = 0, y_end = y_lim to 1e-9, |rho| <= rho_max; orders 3-2-1 and 1-2-3 agree."""
    rho_max = 0.94 * mu * G / v**2
    kappa = fk * rho_max
    rho0 = kappa + f0 * rho_max
    m = solve_maneuver(v, T, y, rho_max, psi0=psi0, rho0=rho0, kappa=kappa, y0=y0, t0=t0)
    p = solve_maneuver(v, T, y, rho_max, psi0=psi0, rho0=rho0, kappa=kappa, y0=y0, t0=t0,
                       paper_order=True)
    assert (m is None) == (p is None)
    if m is None:
        return
    assert (m.case, m.T12, m.T22) == (p.case, pytest.approx(p.T12, abs=1e-12),
                                      pytest.approx(p.T22, abs=1e-12))
    assert m.rho1 == pytest.approx(p.rho1, rel=1e-9, abs=1e-15)
    ye, pe, re = plan_oracles.path_end_state(m.path)
    assert abs(ye - y) <= 1e-9
    assert abs(pe) <= 1e-9
    assert re == pytest.approx(kappa, abs=1e-15)
    assert m.T12 >= 0.0 and m.T22 >= 0.0 and m.t_end >= T
    ts = plan_oracles.sample_times(m.path, t0)
    assert np.max(np.abs(m.rho(ts))) <= rho_max * (1 + 1e-9)
    assert m.rho_peak <= rho_max * (1 + 1e-9)
