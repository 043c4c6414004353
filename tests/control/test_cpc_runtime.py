"""The CPC runtime: bias rejection, agreement with the continuous design, no forbidden imports."""

import math
import subprocess
import sys

import control as ct
import numpy as np
import pytest
from scipy.signal import cont2discrete

from swerve.control.base import Measurement
from swerve.control.cpc import CurvaturePreviewController
from swerve.road import ReferencePath
from swerve.sim import SensorModel, simulate
from swerve.vehicle import COMPACT_SEDAN, DelayLine, make_plant
from swerve.vehicle.linear import error_model_matrices


@pytest.fixture(scope="module")
def design90(design_90):
    return design_90


def test_yaw_rate_bias_leaves_bounded_states_and_small_error(design90):
    ctrl = CurvaturePreviewController.from_design(design90)
    plant = make_plant("single-track", COMPACT_SEDAN, mu=0.9)
    states = []

    def hook(t, out, m):
        states.append([*ctrl._Rr.x, *ctrl._Re.x])
        return 0.0

    res = simulate(plant, ctrl, ReferencePath.straight(1700.0), duration=60.0, v0=25.0,
                   sensor=SensorModel(yaw_rate_bias=0.005), hook=hook)
    X = np.abs(np.array(states))
    last10 = res.t >= 50.0
    assert np.max(np.abs(res.e_cg[last10])) < 0.05
    # bounded: the states in the last 10 s are no larger than over 40-50 s (no ramp)
    mid = (res.t >= 40.0) & (res.t < 50.0)
    assert np.all(X[last10].max(axis=0) <= X[mid].max(axis=0) * 1.01 + 1e-9)
    # the yaw loop's leaky integrator holds a constant offset, not a ramp
    assert np.ptp(np.array(states)[-200:, 0]) < 1e-4


def _continuous_closed_loop(design, v):
    """Continuous CPC around the linear error model (eq. 4) with the Pade-5 actuator."""
    P = ct.ss(*error_model_matrices(design.vehicle, v, design.mu)[:3], np.zeros((2, 2)),
              inputs=["delta_w", "rho_t"], outputs=["r", "e_cg"], name="P")
    A = ct.ss(design.actuator.ss_pade(), inputs=["delta"], outputs=["delta_w"], name="A")
    Rr = ct.tf2ss(design.R_r_tf(), inputs=["u_r"], outputs=["d_r"], name="Rr")
    Re = ct.tf2ss(design.R_e_tf(v), inputs=["u_e"], outputs=["d_e"], name="Re")
    sum_r = ct.summing_junction(inputs=["r_ref", "-r"], output="u_r")
    neg_e = ct.summing_junction(inputs=["-e_cg"], output="u_e")
    sum_d = ct.summing_junction(inputs=["d_r", "d_e"], output="delta")
    return ct.interconnect([P, A, Rr, Re, sum_r, neg_e, sum_d], inputs=["r_ref", "rho_t"],
                           outputs=["e_cg", "r"])


def _discrete_run(design, v, rho, t_end, dt_plant=1e-3, dt_ctrl=0.01):
    """The runtime at 100 Hz on the same linear plant, discretised exactly (ZOH) at 1 kHz."""
    Ae, Be, _ = error_model_matrices(design.vehicle, v, design.mu)
    w, z = design.actuator.omega, design.actuator.damping
    # states: beta, r, dpsi, e, delta_w, delta_w'
    A = np.zeros((6, 6))
    A[:4, :4] = Ae
    A[:4, 4] = Be[:, 0]
    A[4, 5] = 1.0
    A[5, 4] = -w * w
    A[5, 5] = -2 * z * w
    B = np.zeros((6, 2))
    B[5, 0] = w * w
    B[:4, 1] = Be[:, 1]
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(6), np.zeros((6, 2))), dt_plant)
    line = DelayLine(design.actuator.delay_s, dt_plant)
    ctrl = CurvaturePreviewController.from_design(design, dt=dt_ctrl)
    s = np.arange(0.0, v * (t_end + 5.0), 0.05)
    ctrl.reset(ReferencePath.from_curvature(s, rho(s / v), ds=0.05), v)
    x = np.zeros(6)
    m = Measurement()
    m.v = v
    n_sub = int(round(dt_ctrl / dt_plant))
    ts, es = [], []
    for k in range(int(round(t_end / dt_ctrl))):
        t = k * dt_ctrl
        m.s, m.r, m.e_cg = v * t, x[1], x[3]
        ts.append(t)
        es.append(x[3])
        d = ctrl.step(m)
        for j in range(n_sub):
            dd = line.push(d)
            x = Ad @ x + Bd @ np.array([dd, rho(t + j * dt_plant)])
    return np.array(ts), np.array(es)


def test_discrete_runtime_matches_the_continuous_design(design90):
    v = 25.0
    T = 2.5  # a full-period sinusoidal curvature, 0.002 1/m peak (0.13 g at 25 m/s)
    t0 = 1.0

    def rho(t):
        t = np.asarray(t, dtype=float)
        return np.where((t > t0) & (t < t0 + T), 0.002 * np.sin(2 * np.pi * (t - t0) / T), 0.0)

    ts, e_d = _discrete_run(design90, v, rho, 8.0)
    sys = _continuous_closed_loop(design90, v)
    U = np.vstack([v * rho(ts + design90.T_r), rho(ts)])
    e_c = ct.forced_response(sys, T=ts, U=U).outputs[0]
    peak = np.max(np.abs(e_c))
    assert peak > 5e-3  # the manoeuvre leaves a real error to compare (measured 1.3 cm)
    # the zero-order hold delays the command by half a control sample (5 ms; Tustin's own phase
    # error at 1 Hz is far smaller): that moves the car laterally by at most dt/2 times the
    # path's peak lateral speed (v^2 rho / w = 0.5 m/s here), 2.5 mm
    psi = np.cumsum(v * rho(ts)) * (ts[1] - ts[0])
    bound = 0.5 * 0.01 * np.max(np.abs(v * psi))
    assert np.max(np.abs(e_d - e_c)) < bound


def test_anti_windup_holds_the_states_at_the_limit(design90):
    ctrl = CurvaturePreviewController.from_design(design90)
    ctrl.reset(ReferencePath.straight(100.0), 25.0)
    m = Measurement()
    m.v = 25.0
    m.e_cg = -50.0  # absurd error: the command saturates
    cmds = [ctrl.step(m) for _ in range(500)]
    assert max(abs(c) for c in cmds) <= COMPACT_SEDAN.max_steer + 1e-12
    assert np.all(np.abs(np.diff(cmds)) <= COMPACT_SEDAN.max_steer_rate * 0.01 + 1e-12)
    x_sat = list(ctrl._Re.x)
    for _ in range(500):
        ctrl.step(m)
    assert ctrl._Re.x == x_sat  # frozen while saturated: no wind-up
    m.e_cg = 0.0
    back = [ctrl.step(m) for _ in range(300)]
    assert abs(back[-1]) < COMPACT_SEDAN.max_steer  # recovers from the limit


def test_runtime_does_not_import_control_or_matplotlib():
    code = ("import sys; import swerve.control.cpc, swerve.sim, swerve.vehicle.single_track_plant;"
            "bad = [m for m in ('control', 'matplotlib') if m in sys.modules];"
            "print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_preview_reads_curvature_v_T_r_ahead(design90):
    ctrl = CurvaturePreviewController.from_design(design90)
    path = ReferencePath.from_curvature([0.0, 50.0, 50.0, 200.0], [0.0, 0.0, 0.01, 0.01])
    ctrl.reset(path, 25.0)
    m = Measurement()
    m.v = 25.0
    m.s = 50.0 - 25.0 * design90.T_r + 0.2  # just past the step, seen through the preview
    ctrl.step(m)
    assert ctrl.kappa_ref == pytest.approx(0.01)
    assert ctrl.r_ref == pytest.approx(0.25)
    m.s = 50.0 - 25.0 * design90.T_r - 0.2
    ctrl.step(m)
    assert ctrl.kappa_ref == pytest.approx(0.0)
    assert math.isfinite(ctrl.delta_e)
