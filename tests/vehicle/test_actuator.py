"""The steering actuator, the delay line and the brake ramp: one implementation, every form."""

import ast
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import cont2discrete

from swerve import units
from swerve.vehicle import kernels
from swerve.vehicle import params as vparams
from swerve.vehicle.actuator import (
    ActuatorParams,
    BrakeParams,
    brake_ramp,
    brake_target,
    clip_command,
    limit_state,
    steer_accel,
    zoh_step,
)
from swerve.vehicle.delay import DelayLine, delay_push, delay_steps

ACTUATORS = [ActuatorParams(), ActuatorParams(2.0, 0.7, 0.16), ActuatorParams(7.3, 0.05, 0.0)]


@pytest.mark.parametrize("act", ACTUATORS)
def test_matrices_are_eq5_to_the_last_bit(act):
    A, B = act.matrices()
    w, z = act.omega, act.damping
    assert A.tolist() == [[0.0, 1.0], [-w * w, -2.0 * z * w]]  # exact, not approx
    assert B.tolist() == [[0.0], [w * w]]
    x = np.array([0.01, -0.2])
    assert (A @ x)[1] + B[1, 0] * 0.03 == pytest.approx(steer_accel(0.03, x[0], x[1], w, z))


@pytest.mark.parametrize("act", ACTUATORS)
def test_zoh_is_the_exact_discretisation(act):
    dt = 1e-3
    A, B = act.matrices()
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), dt)
    m = act.zoh(dt)
    assert m.shape == (2, 3) and m.flags.c_contiguous
    np.testing.assert_allclose(m[:, :2], Ad, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(m[:, 2:], Bd, rtol=1e-12, atol=1e-15)
    d, dd = zoh_step(m, 0.01, 0.2, 0.05)
    assert (d, dd) == tuple(m[:, :2] @ [0.01, 0.2] + m[:, 2] * 0.05)


def test_limits():
    assert clip_command(0.7, 0.55) == (0.55, 1.0)
    assert clip_command(-0.7, 0.55) == (-0.55, 1.0)
    assert clip_command(0.1, 0.55) == (0.1, 0.0)
    assert limit_state(0.1, 2.0, 0.55, 1.0) == (0.1, 1.0, 1.0)  # rate
    assert limit_state(0.6, 0.5, 0.55, 1.0) == (0.55, 0.0, 1.0)  # no push beyond the stop
    assert limit_state(0.6, -0.5, 0.55, 1.0) == (0.55, -0.5, 1.0)  # leaving it is allowed
    assert limit_state(-0.6, -3.0, 0.55, 1.0) == (-0.55, 0.0, 1.0)
    assert limit_state(0.1, 0.5, 0.55, 1.0) == (0.1, 0.5, 0.0)


def test_steer_knots_follow_the_delay_zoh_and_limits():
    act = ActuatorParams()
    dt, n = 1e-3, 200
    m = act.zoh(dt)
    buf = np.zeros(delay_steps(act.delay_s, dt))
    state, kd, kdd = np.zeros(2), np.zeros(n + 1), np.zeros(n + 1)
    bi, d_des, lim = kernels.steer_knots(state, buf, 0, 0.5, n, m, 0.55, 1.0, kd, kdd)
    # the same steps in Python, from the same functions
    line, d, dd, lim_py = DelayLine(act.delay_s, dt), 0.0, 0.0, 0.0
    for k in range(n):
        u = line.push(0.5)
        d, dd, lk = limit_state(*zoh_step(m, d, dd, u), 0.55, 1.0)
        lim_py = max(lim_py, lk)
        assert (kd[k + 1], kdd[k + 1]) == (d, dd)
    assert np.all(kd[1:61] == 0.0)  # 60 ms dead time
    assert lim == lim_py == 1.0  # a 0.5 rad step hits the 1 rad/s rate limit
    assert (bi, d_des) == (n % 60, 0.5)


def test_delay_push_python_and_numba_agree():
    for n in (0, 1, 7):
        b_py, b_nb = np.zeros(n), np.zeros(n)
        i_py = i_nb = 0
        for k in range(20):
            y_py, i_py = delay_push(b_py, i_py, float(k))
            y_nb, i_nb = kernels.delay_push(b_nb, i_nb, float(k))
            assert (y_py, i_py) == (y_nb, i_nb)
            assert y_py == (k - n if k >= n else 0.0)
    line = DelayLine(0.0, 1e-3)
    assert line.n == 0 and line.push(0.3) == 0.3


def test_brake_ramp_is_what_the_brake_actuator_delivers():
    b = BrakeParams()
    ts = np.linspace(-0.2, 1.0, 241)
    for a_max in (0.0, 2.5, 0.9 * units.G):
        for t in ts:
            a = b.deceleration(t, a_max)
            assert a == brake_ramp(t, b.delay_s, b.jerk_mps3, a_max)
            assert a == kernels.brake_ramp(t, b.delay_s, b.jerk_mps3, a_max)
            assert a == (0.0 if t <= b.delay_s else min(a_max, b.jerk_mps3 * (t - b.delay_s)))
    assert brake_target(20.0, 0.9) == 0.9 * units.G
    assert brake_target(3.0, 0.9) == 3.0
    assert kernels.brake_target(20.0, 0.5) == 0.5 * units.G


def test_params_does_not_import_the_presets_module():
    tree = ast.parse(Path(vparams.__file__).read_text())
    mods = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    mods |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert not any("commonroad" in m for m in mods)
    assert set(vparams.COMMONROAD_PRESETS) <= set(vparams.preset_names())
    assert vparams.G == units.G == 9.81  # re-exported


def test_the_vehicle_package_does_not_import_numba():
    code = "import sys, swerve.vehicle; print('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_cornering_limit_uses_swerve_g():
    from swerve.vehicle.params import COMPACT_SEDAN

    assert BrakeParams.cornering_limit(20.0, 0.0, 0.8, COMPACT_SEDAN) == 0.8 * units.G
    assert math.isclose(BrakeParams.cornering_limit(20.0, 0.0, 0.8, COMPACT_SEDAN, g=10.0), 8.0)
