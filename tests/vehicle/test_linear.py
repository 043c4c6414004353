import control as ct
import numpy as np
import pytest

from swerve.errors import ParameterError
from swerve.units import G
from swerve.vehicle.actuator import ActuatorParams, DelayLine
from swerve.vehicle.linear import error_model, single_track, yaw_rate_gain
from swerve.vehicle.params import COMPACT_SEDAN


@pytest.mark.parametrize("v", [10.0, 25.0, 40.0])
@pytest.mark.parametrize("mu", [0.3, 1.0])
def test_steady_state_yaw_gain_is_the_understeer_formula(v, mu):
    veh = COMPACT_SEDAN
    K = veh.mass / veh.wheelbase * (veh.l_r / (mu * veh.C_f) - veh.l_f / (mu * veh.C_r))
    textbook = v / (veh.wheelbase + K * v * v)
    dc = ct.dcgain(single_track(veh, v, mu))
    assert dc[1] == pytest.approx(textbook, rel=1e-9)
    assert yaw_rate_gain(veh, v, mu) == pytest.approx(textbook, rel=1e-12)


def test_error_model_uses_the_corrected_row_2():
    veh = COMPACT_SEDAN
    sys = error_model(veh, 25.0)
    expected = (veh.C_r * veh.l_r - veh.C_f * veh.l_f) / veh.yaw_inertia  # no 1/v (docs/paper.md)
    assert sys.A[1, 0] == pytest.approx(expected)
    # the (delta_w -> r) channel equals eq. (1)
    st = single_track(veh, 25.0)
    w = np.logspace(-1, 2, 30)
    assert np.allclose(sys(1j * w)[0, 0], st(1j * w)[1, 0])
    # e_cg integrates: a constant steer gives unbounded e_cg (pole at 0)
    assert np.sum(np.abs(sys.poles()) < 1e-9) == 2


@pytest.mark.parametrize("v", [0.0, -3.0, float("nan"), 0.5])
def test_linear_model_rejects_bad_speed(v):
    with pytest.raises(ParameterError, match="speed v"):
        single_track(COMPACT_SEDAN, v)


def test_actuator_delay_is_exact_in_frequency():
    a = ActuatorParams()
    w = np.array([1.0, 10.0, 30.0])
    rational = a.tf_rational()(1j * w)
    assert np.allclose(a.frequency_response(w), rational * np.exp(-1j * w * 0.06))
    # Pade 5 agrees with the exact delay within 0.1 deg of phase up to 10 Hz
    ww = 2 * np.pi * np.linspace(0.1, 10, 50)
    pade = a.ss_pade()(1j * ww)
    dph = np.angle(pade / a.frequency_response(ww), deg=True)
    assert np.max(np.abs(dph)) < 0.1


@pytest.mark.parametrize("bad", [dict(damping=0.0), dict(delay_s=-0.1),
                                 dict(natural_freq_hz=float("nan"))])
def test_actuator_rejects_bad_values(bad):
    from swerve.errors import DesignError

    with pytest.raises(ParameterError, match="actuator."):
        ActuatorParams(**bad)
    with pytest.raises(DesignError, match="actuator."):  # a design input too
        ActuatorParams(**bad)


def test_delay_line_delays_by_exactly_T():
    dt, T = 1e-3, 0.06
    line = DelayLine(T, dt)
    assert line.n == 60
    u = np.sin(np.arange(500) * 0.05)
    y = np.array([line.push(x) for x in u])
    assert np.array_equal(y[60:], u[:-60])
    assert np.all(y[:60] == 0.0)
    with pytest.raises(ParameterError, match="whole number"):
        DelayLine(0.0605, dt)


def test_gravity_constant():
    assert G == pytest.approx(9.81)
