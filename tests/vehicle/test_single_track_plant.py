import control as ct
import numpy as np
import pytest

from swerve.errors import ParameterError
from swerve.units import G
from swerve.vehicle import plant as P
from swerve.vehicle.actuator import ActuatorParams
from swerve.vehicle.linear import single_track
from swerve.vehicle.params import COMPACT_SEDAN
from swerve.vehicle.single_track_plant import SingleTrackPlant


def _run(plant, cmd, dt=0.01, decel=0.0):
    rows = []
    for u in cmd:
        plant.advance(float(u), dt, decel)
        rows.append(plant.out.copy())
    return np.array(rows)


@pytest.mark.parametrize("mu", [0.4, 1.0])
def test_small_inputs_match_the_linear_model(mu):
    v = 25.0
    plant = SingleTrackPlant(COMPACT_SEDAN, mu=mu)
    plant.reset(v=v)
    t = np.arange(300) * 0.01
    cmd = 0.004 * np.sin(2 * np.pi * 0.7 * t)
    out = _run(plant, cmd)
    # feed the plant's own actuated wheel angle to eq. (1) at the same speed and friction
    lin = single_track(COMPACT_SEDAN, v, mu)
    tt = t + 0.01
    resp = ct.forced_response(lin, T=np.r_[0.0, tt], U=np.r_[0.0, out[:, P.DELTA]])
    r_lin = resp.outputs[1][1:]
    beta_lin = resp.outputs[0][1:]
    r_nl = out[:, P.R]
    beta_nl = np.arctan2(out[:, P.VY], out[:, P.VX])
    # slip angles stay below 0.005 rad, where the magic formula departs from its tangent by
    # well under 1 %; the rest is the linear interpolation of delta between samples.
    assert np.max(np.abs(r_nl - r_lin)) < 0.03 * np.max(np.abs(r_lin))
    assert np.max(np.abs(beta_nl - beta_lin)) < 0.05 * np.max(np.abs(beta_lin))


@pytest.mark.parametrize("mu", [0.3, 0.6, 1.0])
def test_ramp_steer_saturates_at_mu_g(mu):
    plant = SingleTrackPlant(COMPACT_SEDAN, ActuatorParams(), mu=mu)
    plant.reset(v=20.0)
    cmd = np.linspace(0.0, 0.25, 1500)  # slow ramp: 0.017 rad/s at the road wheel
    out = _run(plant, cmd)
    ay = np.abs(out[:, P.AY])
    assert np.all(np.isfinite(out))
    assert ay.max() <= 1.01 * mu * G
    assert ay.max() >= 0.95 * mu * G


def test_tyre_slope_equals_the_linear_stiffness():
    plant = SingleTrackPlant(COMPACT_SEDAN, mu=0.7)
    h = 1e-6
    for axle, C in (("front", COMPACT_SEDAN.C_f), ("rear", COMPACT_SEDAN.C_r)):
        slope = (plant.lateral_force(h, axle) - plant.lateral_force(-h, axle)) / (2 * h)
        assert slope == pytest.approx(0.7 * C, rel=1e-6)


def test_full_braking_comes_to_a_clean_standstill():
    mu = 0.9
    plant = SingleTrackPlant(COMPACT_SEDAN, mu=mu)
    v0 = 25.0
    plant.reset(v=v0)
    out = _run(plant, np.full(500, 0.01), decel=100.0)  # request more than mu g: mu g applies
    assert np.all(np.isfinite(out))
    assert out[-1, P.VX] == 0.0
    assert abs(out[-1, P.VY]) < 1e-3 and abs(out[-1, P.R]) < 1e-3
    d_expected = plant.brake.stopping_distance(v0, mu * G)
    assert out[-1, P.X] == pytest.approx(d_expected, rel=0.01)
    # the deceleration never exceeded mu g
    assert np.min(out[:, P.AX]) >= -mu * G * 1.001
    # standing still, it stays put
    x_stop = out[-1, P.X]
    out2 = _run(plant, np.full(100, 0.1), decel=100.0)
    assert np.max(np.abs(out2[:, P.X] - x_stop)) < 1e-6


def test_steering_limits_are_enforced_and_logged():
    veh = COMPACT_SEDAN
    plant = SingleTrackPlant(veh, mu=1.0)
    plant.reset(v=10.0)
    out = _run(plant, np.full(100, 2.0))
    assert np.max(np.abs(out[:, P.DELTA])) <= veh.max_steer + 1e-12
    assert np.max(out[:, P.DELTA_RATE_PEAK]) <= veh.max_steer_rate + 1e-12
    assert out[:, P.LIMITED].max() == 1.0


def test_bad_step_input():
    plant = SingleTrackPlant(COMPACT_SEDAN)
    with pytest.raises(ParameterError, match="steering command"):
        plant.advance(float("nan"), 0.01)
    with pytest.raises(ParameterError, match="speed"):
        plant.reset(v=float("nan"))
