"""stop_limit: the constant deceleration the braking predictions count on when a
bend ahead holds the brake back, against an independent integration of what the brake does."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from swerve.road.path import ReferencePath
from swerve.units import G
from swerve.vehicle.actuator import BrakeParams, brake_state, brake_time_to
from swerve.vehicle.params import COMPACT_SEDAN
from swerve.vehicle.stopping import STOP_DV, stop_limit

BRAKE = BrakeParams()
VEH = COMPACT_SEDAN


def _path(knots_s, knots_k, length=600.0):
    """A path whose curvature is linear between the knots (a straight, a clothoid, a bend)."""
    s = np.arange(0.0, length + 1e-9, 0.1)
    k = np.interp(s, knots_s, knots_k)
    psi = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * np.diff(s))])
    x = np.concatenate([[0.0], np.cumsum(np.cos(0.5 * (psi[1:] + psi[:-1])) * np.diff(s))])
    y = np.concatenate([[0.0], np.cumsum(np.sin(0.5 * (psi[1:] + psi[:-1])) * np.diff(s))])
    return ReferencePath(s, x, y, psi, k)


def _executed(path, v0, mu, a_top, lead=0.0):
    """What the brake does, integrated apart (scipy RK45, split where the ramp starts and ends):
    after the dead time (and a lead), jerk up to a_top, held at the cornering limit where the
    car is (at its speed there)."""
    d, J = BRAKE.delay_s + lead, BRAKE.jerk_mps3

    def rhs(t, z):
        x, v = z
        a = min(J * max(t - d, 0.0), a_top,
                BrakeParams.cornering_limit(max(v, 0.0), path.curvature_at(x), mu, VEH))
        return [max(v, 0.0), -a if v > 0.0 else 0.0]

    stop = lambda t, z: z[1]  # noqa: E731
    stop.terminal = True
    xs, vs, z = [0.0], [v0], [v0 * d, v0]
    for t0, t1 in ((d, d + a_top / J), (d + a_top / J, 90.0)):
        sol = solve_ivp(rhs, (t0, t1), z, max_step=0.02, events=stop, rtol=1e-10, atol=1e-10)
        xs += list(sol.y[0])
        vs += list(sol.y[1])
        z = sol.y[:, -1]
        if sol.status == 1:  # stopped
            break
    return np.array(xs), np.maximum(np.array(vs), 0.0)


def _model_speed(x, v0, a, lead=0.0):
    """Speed at distance x of the planner's model stop at a (brake_state, by bisection)."""
    d, J = BRAKE.delay_s + lead, BRAKE.jerk_mps3
    t_hi = brake_time_to(v0, 0.0, a, d, J)
    if x >= brake_state(t_hi, v0, a, d, J)[0]:
        return 0.0
    lo, hi = 0.0, t_hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if brake_state(mid, v0, a, d, J)[0] < x else (lo, mid)
    return brake_state(hi, v0, a, d, J)[1]


def _slower_somewhere(path, v0, mu, a, a_top, lead=0.0):
    """Most [m/s] the model stop at a is slower than the executed stop, at any distance."""
    xs, vs = _executed(path, v0, mu, a_top, lead)
    return max(v - _model_speed(x, v0, a, lead) for x, v in zip(xs, vs, strict=True))


def test_a_straight_road_and_a_constant_bend_keep_the_limit_where_the_car_is():
    for k in (0.0, 0.003, -0.004):
        path = _path([0.0, 600.0], [k, k])
        for v in (8.0, 25.0, 36.0):
            a0 = BrakeParams.cornering_limit(v, k, 0.9, VEH)
            assert stop_limit(BRAKE, path, 50.0, v, 0.9, VEH) == a0
    path = _path([0.0, 600.0], [0.0, 0.0])
    assert stop_limit(BRAKE, path, 50.0, 25.0, 0.9, VEH, a_top=6.5) == 6.5


def test_a_car_short_of_mu_g_delivers_its_share_of_the_cornering_limit():
    """A car whose full braking is a_top < mu g (the MB car's calibration) is credited that
    share of the cornering limit on a bend, not the limit itself."""
    path = _path([0.0, 600.0], [-0.0022, -0.0022])
    a_top = 7.49
    limit = BrakeParams.cornering_limit(25.0, -0.0022, 0.9, VEH)
    assert a_top < limit  # braked as on a straight before
    assert stop_limit(BRAKE, path, 50.0, 25.0, 0.9, VEH, a_top=a_top) == pytest.approx(
        a_top / (0.9 * G) * limit, rel=1e-12)
    straight = _path([0.0, 600.0], [0.0, 0.0])
    assert stop_limit(BRAKE, straight, 50.0, 25.0, 0.9, VEH, a_top=a_top) == a_top


def test_a_bend_ahead_lowers_it_and_the_prediction_is_no_faster_than_the_brake():
    # 110 km/h, mu 0.9, a 167 m radius from 35 m ahead (a 20 m clothoid into it)
    path = _path([0.0, 15.0, 35.0, 600.0], [0.0, 0.0, 0.006, 0.006])
    v0, mu = 30.56, 0.9
    a = stop_limit(BRAKE, path, 0.0, v0, mu, VEH)
    assert 0.0 < a < mu * G
    # the model at a is nowhere slower than the executed stop (to the march's rounding and
    # the reference's), and 5 % more deceleration would be: the march takes each 10 ms
    # step's largest curvature (here 0.3 m of a clothoid of 3e-4 1/m^2, plus a 0.1 m sample,
    # about 2.5 % of the bend's lateral force), so it gives away a few per cent at most
    assert _slower_somewhere(path, v0, mu, a, mu * G) <= STOP_DV + 2e-3
    assert _slower_somewhere(path, v0, mu, 1.05 * a, mu * G) > 0.1


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(v0=st.floats(5.0, 45.0), mu=st.floats(0.3, 1.0), start=st.floats(0.0, 80.0),
       k=st.floats(-0.02, 0.02), k2=st.floats(-0.02, 0.02), lead=st.sampled_from([0.0, 0.05]))
def test_the_prediction_is_never_faster_than_the_brake_on_random_bends(v0, mu, start, k, k2,
                                                                        lead):
    """Random two-bend roads ahead (clothoids between): the model stop at stop_limit's a is
    nowhere slower than the brake's (so its impact speed and stopping point are bounds), and a
    is the cornering limit where the car is unless a bend ahead holds it back."""
    path = _path([0.0, start, start + 30.0, start + 80.0, start + 110.0, 600.0],
                 [0.0, 0.0, k, k, k2, k2])
    a0 = BrakeParams.cornering_limit(v0, 0.0, mu, VEH)
    a = stop_limit(BRAKE, path, 0.0, v0, mu, VEH, lead_s=lead)
    assert 0.0 <= a <= a0
    if a > 0.0:
        assert _slower_somewhere(path, v0, mu, a, a0, lead) <= STOP_DV + 2e-3


def test_bad_input_is_refused_or_answered():
    path = _path([0.0, 600.0], [0.0, 0.0])
    assert stop_limit(BRAKE, path, 1e4, 25.0, 0.9, VEH) == pytest.approx(0.9 * G)  # past the end
    assert stop_limit(BRAKE, path, 0.0, 25.0, 0.9, VEH, a_top=0.0) == 0.0
    assert math.isfinite(stop_limit(BRAKE, path, 0.0, 0.5, 0.9, VEH))
