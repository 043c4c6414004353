"""Baseline trackers: gentle-curve tracking, tuning reproducibility, MPC constraints, factory."""

import subprocess
import sys

import numpy as np
import pytest

from swerve.control.baselines import (
    CONTROLLERS,
    DEFAULT_GAINS,
    LQRPreviewController,
    MPCController,
    make_controller,
)
from swerve.errors import ParameterError
from swerve.experiments import tuning as T
from swerve.experiments.tuning import GRIDS, tune
from swerve.road import ReferencePath, double_lane_change
from swerve.sim import simulate
from swerve.units import kmh_to_mps
from swerve.vehicle import COMPACT_SEDAN, ActuatorParams, make_plant

V50 = kmh_to_mps(50.0)
GENTLE = ReferencePath.from_curvature([0.0, 50.0, 110.0, 600.0],
                                      [0.0, 0.0, 1.0 / 400.0, 1.0 / 400.0])
TUNED = [n for n in CONTROLLERS if n not in ("cpc", "cpc-ff")]


def _run(ctrl, path, v, duration, vehicle=COMPACT_SEDAN):
    return simulate(make_plant("single-track", vehicle, mu=1.0), ctrl, path, duration, v)


@pytest.mark.parametrize("name", CONTROLLERS)
def test_tracks_gentle_curve_at_50_kmh(name):
    # A 400 m radius entered by a 60 m clothoid at 50 km/h is 0.05 g: any working tracker with
    # curvature feedforward or integral action stays far inside the paper's 0.25 m bound for
    # its 0.8-0.9 g tests; 0.15 m is also < 1/5 of the 0.83 m each side of a 1.83 m wide car
    # in a 3.5 m lane.
    ctrl = make_controller(name, COMPACT_SEDAN, ActuatorParams(), V50, 1.0)
    res = _run(ctrl, GENTLE, V50, 12.0)
    assert res.metrics().max_error_m < 0.15
    assert np.all(np.isfinite(res.delta_cmd))


def test_factory_rejects_unknown_name_listing_valid_ones():
    with pytest.raises(ParameterError) as exc:
        make_controller("pid", COMPACT_SEDAN, None, 20.0, 1.0)
    for name in CONTROLLERS:
        assert name in str(exc.value)


def test_factory_names_and_classes():
    assert set(CONTROLLERS) == {"cpc", "cpc-ff", "cpc+", "lookahead", "pure-pursuit", "stanley",
                                "lqr-preview", "mpc"}
    for name in CONTROLLERS:
        assert make_controller(name, COMPACT_SEDAN, None, 20.0, 1.0).name == name
    with pytest.raises(ParameterError):
        make_controller("cpc", COMPACT_SEDAN, None, 20.0, 1.0, tuned={"kp": 1.0})


def test_grids_have_the_same_budget():
    for name in ("lookahead", "pure-pursuit", "stanley", "lqr-preview", "mpc"):
        assert len(T.candidates(name)) == 30
    assert len(T.candidates("cpc+")) == 2


def test_training_set_is_not_the_evaluation_set():
    names = [m.name for m in T.default_training_set()]
    assert names == ["slalom-60", "lane-change-60", "slalom-100", "lane-change-100"]
    dlc = double_lane_change(60.0)
    for m in T.default_training_set():
        assert len(m.path) != len(dlc) or not np.allclose(m.path.kappa, dlc.kappa)


@pytest.mark.parametrize("name", [n for n in TUNED if n != "mpc"] + [
    pytest.param("mpc", marks=pytest.mark.slow)])
def test_tune_reproduces_default_gains(name):
    gains = tune(name, COMPACT_SEDAN, ActuatorParams(), 1.0, seed=0)
    assert set(gains) == set(DEFAULT_GAINS[name])
    for k, v in DEFAULT_GAINS[name].items():
        assert gains[k] == pytest.approx(v, rel=1e-9)
        assert gains[k] in GRIDS[name][k]


def test_same_seed_same_gains():
    first = tune("pure-pursuit", COMPACT_SEDAN, ActuatorParams(), 1.0, seed=3)
    assert T.clear_cache("pure-pursuit") >= 1  # force a second, independent search
    assert tune("pure-pursuit", COMPACT_SEDAN, ActuatorParams(), 1.0, seed=3) == first
    cost = T.evaluate("pure-pursuit", first, COMPACT_SEDAN, seed=3)
    assert cost == T.evaluate("pure-pursuit", first, COMPACT_SEDAN, seed=3)
    assert np.isfinite(cost)


def test_tune_cache_is_used(monkeypatch):
    g = tune("stanley", COMPACT_SEDAN, None, 1.0)
    calls = []

    def counted(name, gains, *args, **kwargs):
        calls.append(name)
        return 0.0, 0  # every candidate ties (its cost, its worst run): the first one wins

    monkeypatch.setattr(T, "_cost", counted)
    assert tune("stanley", COMPACT_SEDAN, None, 1.0) == g and calls == []  # a hit: no search
    assert T.clear_cache("stanley") == 1
    assert tune("stanley", COMPACT_SEDAN, None, 1.0) == T.candidates("stanley")[0]
    assert calls == ["stanley"] * len(T.candidates("stanley"))  # forgotten: searched again
    T.clear_cache("stanley")  # the stub's gains are not kept for other tests


def test_mpc_respects_steering_rate_constraint():
    # a 0.4 rad/s command-rate limit, below what the 50 km/h double lane change asks
    # (0.83 rad/s for the unconstrained LQ law); the plant keeps its own 1 rad/s limit
    slow = COMPACT_SEDAN.with_(max_steer_rate=0.4)
    path = double_lane_change(50.0)
    mpc = MPCController.from_vehicle(slow, ActuatorParams(), V50, 1.0)
    solved_rates = []
    solve = mpc._solver.solve

    def spy(*args, **kwargs):
        res = solve(*args, **kwargs)
        x = res.x
        solved_rates.append(np.max(np.abs(np.diff(np.concatenate([[mpc._prev], x])))) / 0.01)
        return res

    mpc._solver.solve = spy
    res = _run(mpc, path, V50, path.length / V50)
    rate = np.abs(np.diff(res.delta_cmd)) / 0.01
    assert rate.max() <= 0.4 * (1 + 1e-9)
    assert np.mean(rate > 0.399) > 0.01  # the constraint is active
    # the QP itself honours the constraint, not only the limiter (to the solver's accuracy:
    # at the 100-iteration cap a solution may exceed the 0.004 rad step by ~1e-4 rad)
    assert np.percentile(solved_rates, 99) < 0.405
    assert np.max(solved_rates) < 0.42
    assert np.all(np.abs(res.delta_cmd) <= COMPACT_SEDAN.max_steer)
    assert res.metrics().max_error_m < 0.4
    assert mpc.n_fallback == 0
    free = LQRPreviewController.from_vehicle(COMPACT_SEDAN.with_(max_steer_rate=100.0),
                                             ActuatorParams(), V50, 1.0)
    ref = _run(free, path, V50, path.length / V50, COMPACT_SEDAN.with_(max_steer_rate=100.0))
    assert np.abs(np.diff(ref.delta_cmd)).max() / 0.01 > 0.6  # it would be violated


def test_unconstrained_mpc_equals_lq_preview():
    veh = COMPACT_SEDAN.with_(max_steer_rate=100.0)
    g = {"q_e": 10.0, "r_du": 30.0}
    lqr = LQRPreviewController.from_vehicle(veh, None, 25.0, 1.0, **g)
    mpc = MPCController.from_vehicle(veh, None, 25.0, 1.0, eps=1e-9, max_iter=4000, **g)
    path = double_lane_change(90.0)
    a = _run(lqr, path, 25.0, 8.0, veh)
    b = _run(mpc, path, 25.0, 8.0, veh)
    assert np.max(np.abs(a.delta_cmd - b.delta_cmd)) < 1e-6
    assert np.max(np.abs(a.delta_cmd)) > 0.05


def test_lq_preview_works():
    # the preview must matter: a 0.01 s window is clearly worse on the double lane change
    path = double_lane_change(70.0)
    v = kmh_to_mps(70.0)
    long = _run(LQRPreviewController.from_vehicle(COMPACT_SEDAN, None, v, 1.0), path, v, 12.0)
    short = _run(LQRPreviewController.from_vehicle(COMPACT_SEDAN, None, v, 1.0,
                                                   preview_s=0.01), path, v, 12.0)
    assert long.metrics().max_error_m < 0.7 * short.metrics().max_error_m


def test_set_path_keeps_states():
    ctrl = make_controller("lqr-preview", COMPACT_SEDAN, None, 20.0, 1.0)
    ctrl.reset(GENTLE, 20.0)
    ctrl._x[6] = 0.01
    ctrl.set_path(GENTLE.offset(0.5))
    assert ctrl._x[6] == 0.01 and ctrl.path is not GENTLE


def test_runtime_does_not_import_control_or_matplotlib():
    code = (
        "import sys\n"
        "from swerve.control.baselines import geometric, lqr, mpc, cpc_plus\n"
        "bad = [m for m in ('control', 'matplotlib') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
