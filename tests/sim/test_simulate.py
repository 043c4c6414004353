import math

import numpy as np
import pytest

from swerve.control.simple import FeedforwardPD
from swerve.errors import ParameterError
from swerve.road import ReferencePath
from swerve.sim import SensorModel, simulate
from swerve.units import G
from swerve.vehicle import COMPACT_SEDAN, make_plant


def _gentle_curve():
    # straight 50 m, 60 m clothoid to R = 400 m, 200 m arc
    return ReferencePath.from_curvature([0.0, 50.0, 110.0, 600.0], [0.0, 0.0, 1 / 400, 1 / 400])


def test_tracks_a_gentle_curve_and_logs_everything(tmp_path):
    path = _gentle_curve()
    plant = make_plant("single-track", COMPACT_SEDAN, mu=1.0)
    res = simulate(plant, FeedforwardPD(COMPACT_SEDAN), path, duration=12.0, v0=50 / 3.6)
    assert len(res) == 1201
    assert np.allclose(np.diff(res.t), 0.01)
    m = res.metrics()
    # 0.05 g steady state on a 400 m radius: a kinematic feedforward tracker stays within 10 cm
    assert m.max_error_m < 0.10
    ay_ss = (50 / 3.6) ** 2 / 400 / G
    assert m.peak_ay_g == pytest.approx(ay_ss, rel=0.25)
    csv = res.to_csv(tmp_path / "run.csv")
    header = csv.read_text().splitlines()[0].split(",")
    assert header[0] == "t_s" and "e_cg_m" in header and "a_y_mps2" in header
    assert len(csv.read_text().splitlines()) == len(res) + 1


def test_initial_offset_is_corrected():
    path = ReferencePath.straight(400.0)
    plant = make_plant("single-track", COMPACT_SEDAN, mu=1.0)
    res = simulate(plant, FeedforwardPD(COMPACT_SEDAN), path, duration=10.0, v0=20.0,
                   lateral_offset=0.5)
    assert res.e_cg[0] == pytest.approx(0.5, abs=1e-6)
    assert abs(res.e_cg[-1]) < 0.02


def test_sensor_bias_enters_the_measurement_not_the_log():
    path = ReferencePath.straight(300.0)
    plant = make_plant("single-track", COMPACT_SEDAN)
    seen = []

    def hook(t, out, m):
        seen.append(m.r - out[5])
        return 0.0

    simulate(plant, FeedforwardPD(COMPACT_SEDAN), path, duration=1.0, v0=20.0,
             sensor=SensorModel(yaw_rate_bias=0.005), hook=hook)
    assert np.allclose(seen, 0.005)


def test_braking_run_stops_at_standstill():
    path = ReferencePath.straight(300.0)
    plant = make_plant("single-track", COMPACT_SEDAN, mu=0.9)
    res = simulate(plant, FeedforwardPD(COMPACT_SEDAN), path, duration=10.0, v0=25.0,
                   decel=lambda t: 100.0)
    assert res.message == "standstill"
    assert res.v[-1] == 0.0
    assert res.t[-1] < 4.0
    assert np.all(np.isfinite(res.e_cg))


def test_bad_rates_are_rejected():
    path = ReferencePath.straight(100.0)
    plant = make_plant("single-track", COMPACT_SEDAN)
    with pytest.raises(ParameterError, match="dt_control"):
        simulate(plant, FeedforwardPD(COMPACT_SEDAN), path, 1.0, 20.0, dt_control=0.0105)
    with pytest.raises(ParameterError, match="v0"):
        simulate(plant, FeedforwardPD(COMPACT_SEDAN), path, 1.0, math.nan)
    with pytest.raises(ParameterError, match="plant.model"):
        make_plant("bicycle", COMPACT_SEDAN)


def test_a_plant_leaving_its_range_ends_the_run_with_a_message():
    from swerve.errors import PlantError

    path = ReferencePath.straight(300.0)
    plant = make_plant("single-track", COMPACT_SEDAN)
    real = plant.advance
    calls = []

    def advance(delta, duration, decel=0.0):
        calls.append(1)
        if len(calls) > 50:
            raise PlantError("model left its range at t = 0.5 s")
        real(delta, duration, decel)

    plant.advance = advance
    res = simulate(plant, FeedforwardPD(COMPACT_SEDAN), path, duration=2.0, v0=20.0)
    assert not res.success and "left its range" in res.message
    assert len(res) == 51 and res.t[-1] == pytest.approx(0.5)
