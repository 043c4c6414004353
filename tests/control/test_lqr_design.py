"""The default tracker's design: the speed-scheduled LQ preview law, its bandwidth, its closed
loop and the cars its margin covers."""

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from swerve.cli import app
from swerve.control.baselines._common import DelayedModel
from swerve.control.design import design_cpc
from swerve.control.design.lqr import (
    DEAD_TIME_ALLOWANCE_S,
    STABILITY_RADIUS,
    design_lqr,
    relative_error,
)
from swerve.control.design.tracking import stiffness_variants
from swerve.control.trackers import DEFAULT_TRACKER, tracker, tracker_design
from swerve.units import kmh_to_mps
from swerve.vehicle import COMPACT_SEDAN, ActuatorParams, make_plant


def _lqr(v, mu=0.9):
    return design_lqr(design_cpc(COMPACT_SEDAN, ActuatorParams(), v, mu))


def test_the_lq_preview_law_is_designed_beside_the_cpc():
    assert DEFAULT_TRACKER == "lqr-preview"  # see swerve.control.trackers
    cpc = design_cpc(COMPACT_SEDAN, ActuatorParams(), 25.0, 0.9)
    d = tracker_design("lqr-preview", cpc)
    assert d.name == "lqr-preview" and d.cpc is cpc and tracker_design("lqr-preview", d) is d
    assert tracker_design(None, d) is d and tracker_design(None, cpc) is d
    assert tracker_design("cpc", d) is cpc
    assert tracker(None, d).name == "lqr-preview"
    assert tracker("cpc", d).name == "cpc"  # the paper's CPC from the same design


@pytest.mark.parametrize("v", [5.0, 25.0, 36.0])
def test_without_an_allowance_the_car_loop_is_the_design_loop(v):
    """The law flying a car (CarLoop: the car's states, the law's command memory and its own
    steering-rate estimate) is the plain closed loop of the delayed model when the law's model
    is the car's: the same response to the curvature."""
    c = design_cpc(COMPACT_SEDAN, ActuatorParams(), v, 0.9)
    d = design_lqr(c, allowance_s=0.0)
    lp = d.loops()
    m = DelayedModel(COMPACT_SEDAN, ActuatorParams(), v, 0.9, d.dt)
    K, h = d.gains(v)
    Ac = m.Phi - np.outer(m.Gam, K)
    th = 2 * math.pi * np.array([0.05, 0.3, 1.0, 3.0]) * d.dt
    z = np.exp(1j * th)
    H = np.exp(1j * np.outer(th, np.arange(len(h)))) @ h
    want = [np.linalg.solve(zz * np.eye(m.n) - Ac, m.Gam * hh + m.Ew * 0.5 * (1 + zz))[m.I_E]
            for zz, hh in zip(z, H, strict=True)]
    assert np.allclose(lp.states_per_rho(th)[:, lp.model.I_E], want, rtol=1e-8, atol=0)


def test_the_car_loop_is_the_run_time_law_on_a_linear_car():
    """Step by step, the run-time tracker (its gains designed for 30 ms more dead time than the
    car has) on the exact discrete model of the car gives the error the CarLoop predicts."""
    from swerve.control.base import Measurement
    from swerve.road import ReferencePath

    v = 25.0
    d = _lqr(v)
    assert d.allowance_s == DEAD_TIME_ALLOWANCE_S > 0.0
    car = DelayedModel(COMPACT_SEDAN, ActuatorParams(), v, 0.9, d.dt)
    s = np.arange(0.0, 800.0, 0.1)
    kap = np.where((s > 100) & (s < 150), 1e-3 * np.sin((s - 100) / 50 * np.pi), 0.0)
    psi = np.cumsum(kap) * 0.1
    path = ReferencePath.from_waypoints(np.cumsum(np.cos(psi)) * 0.1,
                                        np.cumsum(np.sin(psi)) * 0.1, ds=0.1)
    ctrl = tracker("lqr-preview", d)
    ctrl.reset(path, v)
    n = 1200
    rho = np.array([path.curvature_at(v * i * d.dt) for i in range(n + 200)])
    x = np.zeros(car.n)
    m = Measurement()
    m.v = v
    e = np.empty(n)
    for i in range(n):
        m.s, m.kappa = v * i * d.dt, rho[i]
        m.v_y, m.r, m.dpsi, m.e_cg, m.delta = x[0] * v, x[1], x[2], x[3], x[4]
        e[i] = x[3]
        u = ctrl.step(m)
        x = car.Phi @ x + car.Gam * u + car.Ew * 0.5 * (rho[i] + rho[i + 1])
    want, _ = d.loops().simulate(rho, n)
    assert np.max(np.abs(want)) > 1e-4
    assert np.allclose(e, want, rtol=0, atol=1e-12)


@pytest.mark.parametrize("v", [5.0, 15.0, 25.0, 36.0])
def test_the_allowance_keeps_slower_and_faster_actuators_stable(v):
    """Linear loops on cars whose dead time is anywhere from none to the allowance past the
    design's stay within the margin's stability radius; at the allowance past it the loop is
    better damped than the law designed without the allowance."""
    c = design_cpc(COMPACT_SEDAN, ActuatorParams(), v, 0.9)
    d, bare = design_lqr(c), design_lqr(c, allowance_s=0.0)
    hi = d.design_actuator.delay_s

    def radius(design, delay):
        a = ActuatorParams(4.1, 0.203, delay)
        return float(np.max(np.abs(np.linalg.eigvals(design.loops(actuator=a).Ac))))

    for delay in np.linspace(0.0, hi, 10):
        assert radius(d, delay) <= STABILITY_RADIUS
    assert radius(d, hi) <= radius(bare, hi)


def test_the_allowance_flies_a_slower_actuator_that_spins_the_bare_law(monkeypatch):
    """paper-scenario-1 at 25 m, designed for the paper's 0.06 s actuator, flown by a car whose
    steering answers 30 ms later (built-in plant): the default law avoids within y_safe of
    tracking error; the same law designed without the allowance spins the car."""
    import swerve.control.design.lqr as lqr_mod
    from swerve.experiments.run import run_case
    from swerve.experiments.sweep import point_case
    from swerve.sim.perturb import Perturbation

    def err():
        case = point_case("paper-scenario-1", 90.0, 25.0, 0.9)
        slow = Perturbation(actuator=ActuatorParams(4.1, 0.203, 0.09))
        s = run_case(case, "single-track", oracles=False, perturb=slow,
                     design=design_cpc(COMPACT_SEDAN, ActuatorParams(), 25.0, 0.9)).summary
        return s["outcome"], s["max_tracking_error_m"], s["y_safe_m"]

    outcome, e, y_safe = err()
    assert outcome == "avoided" and e < y_safe
    monkeypatch.setattr(lqr_mod, "DEAD_TIME_ALLOWANCE_S", 0.0)
    _, e_bare, _ = err()
    assert e_bare > 1.0


@pytest.mark.parametrize("v", [8.0, 25.0, 36.0])
def test_bandwidth_is_where_the_relative_error_reaches_the_spec(v):
    """f_bw as the CPC's (eq. 9's relative error of the car's own lateral displacement, here
    of the whole loop): below the spec up to f_bw, at it there; T_min = 1 / f_bw."""
    d = _lqr(v)
    thr = d.specs.preview_error
    lp = d.loops()
    w = 2 * math.pi * np.linspace(0.01, d.f_bw, 200)[:-1]
    assert np.all(relative_error(lp, w) < thr)
    assert relative_error(lp, np.array([2 * math.pi * d.f_bw]))[0] == pytest.approx(thr, abs=1e-3)
    assert d.T_min == pytest.approx(1.0 / d.f_bw)


def test_the_frequency_response_is_the_simulated_loop():
    """A sinusoidal curvature at f: the simulated discrete loop's steady amplitude of e_cg is
    |E(e^{j w dt})|."""
    d = _lqr(25.0)
    lp = d.loops()
    for f in (0.2, 0.6, 1.2):
        w = 2 * math.pi * f
        n = 3000
        rho = 1e-3 * np.sin(w * np.arange(n + lp.n_preview) * d.dt)
        e, _ = lp.simulate(rho, n)
        amp = 0.5 * (np.max(e[-1000:]) - np.min(e[-1000:]))
        assert amp == pytest.approx(1e-3 * abs(lp.error_per_rho(np.array([w]))[0]), rel=0.01)


def test_gains_are_scheduled_over_speed():
    d = _lqr(30.0)
    K, h = d.gains(d.v)
    i = int(np.flatnonzero(np.isclose(d.speeds, d.v))[0])
    assert np.allclose(K, d.K[i]) and np.allclose(h, d.h[i])
    mid = 0.5 * (d.speeds[2] + d.speeds[3])
    Km, _ = d.gains(mid)
    assert np.allclose(Km, 0.5 * (d.K[2] + d.K[3]))
    ctrl = tracker("lqr-preview", d)
    from swerve.control.base import Measurement

    m = Measurement()
    ctrl.reset(_straight(), d.v)
    m.v = mid
    ctrl.step(m)
    assert np.allclose(ctrl.K, Km)


def _straight():
    from swerve.road import ReferencePath

    x = np.linspace(0.0, 400.0, 801)
    return ReferencePath.from_waypoints(x, np.zeros_like(x), ds=0.5)


@pytest.mark.parametrize("v", [5.0, 25.0, 40.0])
def test_the_margin_covers_only_cars_the_loop_is_stable_on(v):
    """Every car of the envelope keeps the loop stable; at walking pace that is every corner
    of the tyre uncertainty, at speed a front axle much stiffer than designed for is not."""
    d = _lqr(v)
    cars = d.variants()
    assert cars[0] == d.vehicle
    for car in cars:
        assert np.max(np.abs(np.linalg.eigvals(d.loops(v, car).Ac))) <= STABILITY_RADIUS
    corners = stiffness_variants(d.vehicle)
    if v <= 5.0:
        assert cars == corners
    else:
        fz = d.vehicle.static_axle_loads[0]
        assert d.robust_range()["front_per_rad"][1] < corners[-1].C_f / fz


def test_a_gyro_bias_leaves_the_offset_the_model_predicts():
    """No integral action: a yaw-rate bias b leaves e_cg = the closed loop's DC response to
    -K_r b (3.7 mm for 0.01 rad/s at 90 km/h), on the nonlinear plant on a straight road."""
    from swerve.sim import simulate
    from swerve.sim.perturb import Perturbation

    d = _lqr(25.0)
    lp = d.loops()
    m = lp.model
    x = np.linalg.solve(np.eye(m.n) - lp.Ac, -m.Gam * lp.K[1] * 0.01)
    res = simulate(make_plant("single-track", COMPACT_SEDAN, ActuatorParams(), mu=0.9),
                   tracker("lqr-preview", d), _straight(), duration=12.0, v0=25.0,
                   sensor=Perturbation(gyro_bias=0.01).sensor(), stop_at_standstill=False)
    assert res.arrays["e_cg"][-1] == pytest.approx(x[m.I_E], rel=0.05)


def test_swerve_design_states_the_tracker():
    res = CliRunner().invoke(app, ["design", "--json", "--controller", "lqr-preview"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    tr = doc["tracker"]
    d = _lqr(kmh_to_mps(90))
    assert tr["name"] == "lqr-preview" and tr["T_min_s"] == pytest.approx(d.T_min)
    assert tr["rho_rate_max_1pms"] > 0.0 and "robust_stiffness_at_design_speed" in tr
    assert tr["dead_time_allowance_s"] == DEAD_TIME_ALLOWANCE_S
    assert tr["designed_for_dead_time_s"] == pytest.approx(0.06 + DEAD_TIME_ALLOWANCE_S)
    default = json.loads(CliRunner().invoke(app, ["design", "--json"]).output)["tracker"]
    assert default == tr
    res = CliRunner().invoke(app, ["design", "--json", "--controller", "cpc"])
    cpc = json.loads(res.output)["tracker"]
    assert cpc["name"] == "cpc" and cpc["T_min_s"] == pytest.approx(doc["preview"]["T_min_s"])
