"""The default tracker's design: the speed-scheduled LQ preview law, its bandwidth, its closed
loop and the cars its margin covers."""

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from swerve.cli import app
from swerve.control.design import design_cpc
from swerve.control.design.lqr import (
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
    assert DEFAULT_TRACKER == "cpc"  # the robust one (see swerve.control.trackers)
    cpc = design_cpc(COMPACT_SEDAN, ActuatorParams(), 25.0, 0.9)
    d = tracker_design("lqr-preview", cpc)
    assert d.name == "lqr-preview" and d.cpc is cpc and tracker_design("lqr-preview", d) is d
    assert tracker_design(None, d) is cpc
    assert tracker("lqr-preview", d).name == "lqr-preview"
    assert tracker(None, d).name == "cpc"  # the paper's CPC from the same design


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
    cpc = json.loads(CliRunner().invoke(app, ["design", "--json"]).output)["tracker"]
    assert cpc["name"] == "cpc" and cpc["T_min_s"] == pytest.approx(doc["preview"]["T_min_s"])
