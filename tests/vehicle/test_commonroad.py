import sys

import numpy as np
import pytest

vm = pytest.importorskip("vehiclemodels")

from swerve.errors import ParameterError  # noqa: E402
from swerve.units import G  # noqa: E402
from swerve.vehicle import make_plant  # noqa: E402
from swerve.vehicle import plant as P  # noqa: E402
from swerve.vehicle.actuator import ActuatorParams  # noqa: E402
from swerve.vehicle.commonroad_plants import (  # noqa: E402
    CommonRoadMBPlant,
    CommonRoadSTDPlant,
    _std_rhs_nb,
    _std_vector,
    commonroad_parameters,
)
from swerve.vehicle.commonroad_presets import (  # noqa: E402
    commonroad_vehicle,
    load_parameter_set,
)
from swerve.vehicle.params import COMPACT_SEDAN, get_preset  # noqa: E402
from swerve.vehicle.single_track_plant import SingleTrackPlant  # noqa: E402

pytestmark = pytest.mark.commonroad

PRESETS = {"ford-escort": 1, "bmw-320i": 2, "vw-vanagon": 3}
DT = 0.01


def _sine_run(plant, n=400, amp=0.01, f=0.5, v=25.0):
    plant.reset(v=v)
    rows = []
    for k in range(n):
        plant.advance(amp * np.sin(2 * np.pi * f * k * DT), DT)
        rows.append(plant.out.copy())
    return np.array(rows)


def _fundamental(sig, f=0.5):
    """Complex amplitude at f over the last full period of a 4 s run."""
    t = np.arange(len(sig)) * DT
    m = t >= t[-1] + DT - 1.0 / f
    return 2.0 * np.mean(sig[m] * np.exp(-2j * np.pi * f * t[m]))


@pytest.fixture(scope="module")
def bmw():
    return commonroad_vehicle("bmw-320i")


@pytest.fixture(scope="module")
def sine_ref(bmw):
    return _sine_run(SingleTrackPlant(bmw))


# ---------------------------------------------------------------------------------- presets


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_preset_matches_the_parameter_set(name):
    v = commonroad_vehicle(name)
    p = load_parameter_set(PRESETS[name])
    assert v.name == name
    assert (v.mass, v.yaw_inertia, v.l_f, v.l_r, v.h_cg) == (p.m, p.I_z, p.a, p.b, p.h_cg)
    assert (v.length, v.width) == (p.l, p.w)
    assert (v.max_steer, v.max_steer_rate) == (p.steering.max, p.steering.v_max)
    assert v.front_overhang == pytest.approx(v.rear_overhang)
    assert v.front_overhang + v.wheelbase + v.rear_overhang == pytest.approx(p.l)
    assert v.tyre_C == p.tire.p_cy1 and v.tyre_E == min(p.tire.p_ey1, 1.0)
    # plausible passenger-car axle stiffnesses, positive despite CommonRoad's p_ky1 < 0
    for c in (v.C_f, v.C_r):
        assert 30e3 < c < 250e3
    # CommonRoad's tyre simplifies K_y = p_ky1 F_z: the axle value is -p_ky1 times the axle load
    fzf, fzr = v.static_axle_loads
    assert v.C_f == pytest.approx(-p.tire.p_ky1 * fzf, rel=1e-6)
    assert v.C_r == pytest.approx(-p.tire.p_ky1 * fzr, rel=1e-6)
    assert get_preset(name) is v  # cached, and reachable through the preset registry


def test_unknown_preset_and_parameter_set_raise():
    with pytest.raises(ParameterError, match="ford-escort"):
        commonroad_vehicle("trabant")
    with pytest.raises(ParameterError, match="parameter_set"):
        load_parameter_set(4)


def test_missing_vehiclemodels_names_the_extra(monkeypatch, bmw):
    commonroad_vehicle.cache_clear()
    monkeypatch.setitem(sys.modules, "vehiclemodels", None)
    try:
        with pytest.raises(ParameterError, match=r"swerve\[commonroad\]"):
            commonroad_vehicle("bmw-320i")
        for cls in (CommonRoadSTDPlant, CommonRoadMBPlant):
            with pytest.raises(ParameterError, match=r"swerve\[commonroad\]"):
                cls(bmw)
    finally:
        commonroad_vehicle.cache_clear()


# ---------------------------------------------------------------------------------- parameters


def test_custom_vehicle_uses_set_2_with_its_own_mass_and_geometry():
    for cls in (CommonRoadSTDPlant, CommonRoadMBPlant):
        plant = cls(COMPACT_SEDAN)
        p = plant.params
        assert plant.parameter_set == 2
        assert (p.m, p.I_z, p.a, p.b, p.h_cg) == (1500.0, 2500.0, 1.1, 1.6, 0.55)
        assert p.m_s + p.m_uf + p.m_ur == pytest.approx(1500.0)
        assert (p.steering.max, p.steering.v_max) == (0.55, 1.0)
    out = _sine_run(CommonRoadMBPlant(COMPACT_SEDAN), n=100)
    assert np.all(np.isfinite(out))


def test_mu_scales_the_whole_tyre_curve(bmw):
    p1 = commonroad_parameters(bmw, mu=1.0)
    p5 = commonroad_parameters(bmw, mu=0.5)
    for f in ("p_dy1", "p_dx1", "p_ky1", "p_kx1"):
        assert getattr(p5.tire, f) == pytest.approx(0.5 * getattr(p1.tire, f))
    fixed = commonroad_parameters(bmw, mu=0.5, mu_scales_stiffness=False)
    assert fixed.tire.p_ky1 == p1.tire.p_ky1
    assert load_parameter_set(2).tire.p_dy1 == p1.tire.p_dy1  # the shared set is untouched


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_compiled_std_right_hand_side_equals_vehiclemodels(name):
    from vehiclemodels.vehicle_dynamics_std import vehicle_dynamics_std

    rng = np.random.default_rng(1)
    for mu in (1.0, 0.3):
        p_obj = commonroad_parameters(commonroad_vehicle(name), mu=mu)
        pv = _std_vector(p_obj)
        f = np.zeros(9)
        for _ in range(500):
            v = rng.uniform(0.0, 0.4) if rng.random() < 0.3 else rng.uniform(0.0, 40.0)
            w = v / p_obj.R_w
            x = np.array([
                rng.normal(0, 10), rng.normal(0, 10), rng.uniform(-1.1, 1.1), v,
                rng.normal(), rng.normal(0, 0.5), rng.normal(0, 0.2),
                rng.uniform(-5.0, 1.5 * w + 5), w * (1 + rng.normal(0, 0.1)),
            ])
            u = (rng.normal(0, 0.5), rng.normal(0, 5.0))
            ref = np.array(vehicle_dynamics_std(x.tolist(), list(u), p_obj))
            x0 = x.copy()
            _std_rhs_nb(x, u[0], u[1], pv, f)
            np.testing.assert_allclose(f, ref, rtol=1e-12, atol=1e-9)
            assert np.array_equal(x, x0)


def test_python_and_numba_backends_agree(bmw):
    rows = []
    for backend in ("python", "numba"):
        plant = CommonRoadSTDPlant(bmw, backend=backend)
        plant.reset(v=20.0)
        out = []
        for k in range(120):
            plant.advance(0.02 * np.sin(2 * np.pi * k * DT), DT, 6.0 if k >= 60 else 0.0)
            out.append(plant.out.copy())
        rows.append(np.array(out))
    np.testing.assert_allclose(rows[0], rows[1], rtol=1e-9, atol=1e-9)
    with pytest.raises(ParameterError, match="backend"):
        CommonRoadSTDPlant(bmw, backend="cuda")


# ---------------------------------------------------------------------------------- agreement


def test_std_agrees_with_the_built_in_plant(bmw, sine_ref):
    # Same car, same linear tyre slope (p_ky1 F_z = C), same actuator and servo-tracked wheel:
    # at 0.01 rad and 25 m/s (a_y ~ 0.2 g, slip ~ 0.01 rad, where both magic formulas are within
    # ~1 % of their tangent) the only differences are the wheel-spin and combined-slip states,
    # which stay near zero at constant speed. Measured: peak yaw rate +0.06 %, phase 0.1 deg,
    # final lateral position -0.9 %.
    out = _sine_run(CommonRoadSTDPlant(bmw))
    assert np.all(np.isfinite(out))
    np.testing.assert_allclose(out[:, P.DELTA], sine_ref[:, P.DELTA], atol=1e-6)
    r, r_ref = _fundamental(out[:, P.R]), _fundamental(sine_ref[:, P.R])
    assert abs(r) == pytest.approx(abs(r_ref), rel=0.02)
    assert abs(np.degrees(np.angle(r / r_ref))) < 2.0
    assert np.max(np.abs(out[:, P.R])) == pytest.approx(np.max(np.abs(sine_ref[:, P.R])), rel=0.02)
    assert out[-1, P.Y] == pytest.approx(sine_ref[-1, P.Y], rel=0.03)
    assert np.max(np.abs(out[:, P.VX] - 25.0)) < 0.02  # the speed controller holds v


def test_mb_agrees_with_the_built_in_plant(bmw, sine_ref):
    # MB adds roll (~2 deg at 0.2 g), camber thrust with CommonRoad's sign(gamma) switch, and
    # lateral compliance; yaw dynamics stay those of the same single-track car to first order.
    # A 15 % band on the peak yaw rate and 10 deg (56 ms at 0.5 Hz) on its phase allow for
    # that. Measured: peak yaw rate +1.2 %, phase 1.9 deg lead, final lateral position +4.5 %.
    out = _sine_run(CommonRoadMBPlant(bmw))
    assert np.all(np.isfinite(out))
    r, r_ref = _fundamental(out[:, P.R]), _fundamental(sine_ref[:, P.R])
    assert abs(r) == pytest.approx(abs(r_ref), rel=0.15)
    assert abs(np.degrees(np.angle(r / r_ref))) < 10.0
    assert np.max(np.abs(out[:, P.R])) == pytest.approx(np.max(np.abs(sine_ref[:, P.R])), rel=0.15)
    assert out[-1, P.Y] == pytest.approx(sine_ref[-1, P.Y], rel=0.15)


# ---------------------------------------------------------------------------------- braking


@pytest.mark.parametrize("cls", [CommonRoadSTDPlant, CommonRoadMBPlant])
def test_full_braking_comes_to_a_standstill(cls, bmw):
    plant = cls(bmw)
    plant.reset(v=25.0)
    rows = []
    for k in range(450):
        plant.advance(0.0, DT, G if k >= 20 else 0.0)
        rows.append(plant.out.copy())
    out = np.array(rows)
    assert np.all(np.isfinite(out))
    assert out[-1, P.VX] == 0.0 and out[-1, P.VY] == 0.0 and out[-1, P.R] == 0.0
    assert np.all(np.diff(out[:, P.X]) >= -1e-9)  # never rolls backwards
    assert abs(out[-1, P.PSI]) < 0.05 and abs(out[-1, P.Y]) < 0.5  # the ABS keeps it straight
    # at mu g the brake actuator alone stops in 38.4 m; CommonRoad's fixed brake split with the
    # select-low ABS reaches ~0.9 g on average: measured 44.1 m (STD), 43.7 m (MB)
    x_stop = out[-1, P.X] - out[19, P.X]
    d_ref = plant.brake.stopping_distance(25.0, G)
    assert d_ref < x_stop < 1.25 * d_ref
    x_end = out[-1, P.X]
    plant.advance(0.1, 0.5, 0.0)  # released: stays put, the wheel still steers
    assert plant.out[P.X] == x_end and plant.out[P.VX] == 0.0
    assert plant.out[P.DELTA] > 0.0


@pytest.mark.parametrize("cls", [CommonRoadSTDPlant, CommonRoadMBPlant])
def test_moderate_braking_follows_the_request(cls, bmw):
    plant = cls(bmw)
    plant.reset(v=20.0)
    ax = []
    for _ in range(150):
        plant.advance(0.0, DT, 4.0)
        ax.append(plant.out[P.AX])
    # brake delay 0.1 s, 30 m/s^3 ramp: 4 m/s^2 from 0.233 s on; wheel inertia compensated
    assert np.mean(ax[50:]) == pytest.approx(-4.0, rel=0.03)
    assert plant.out[P.VX] == pytest.approx(20.0 - 4.0 * (1.5 - 0.1 - 4.0 / 30.0 / 2), abs=0.15)


# ---------------------------------------------------------------------------------- friction


@pytest.mark.parametrize(("cls", "mus"), [(CommonRoadSTDPlant, (0.5, 1.0)),
                                          (CommonRoadMBPlant, (0.4, 0.7))])
def test_mu_lowers_the_lateral_acceleration_limit(cls, mus, bmw):
    # MB is tested below mu = 1: at ~0.9 g its inner wheels lift off, which it does not model
    peaks = []
    for mu in mus:
        plant = cls(bmw, mu=mu)
        plant.reset(v=20.0)
        ay = []
        for u in np.linspace(0.0, 0.2, 700):
            plant.advance(u, DT)
            ay.append(abs(plant.out[P.AY]))
        assert np.all(np.isfinite(ay))
        peaks.append(max(ay))
        # CommonRoad's tyre peak is p_dy1 = 1.0489 times mu F_z
        assert 0.85 * mu * G < peaks[-1] < 1.12 * mu * G
    assert peaks[0] < 0.8 * peaks[1]


# ---------------------------------------------------------------------------------- interface


@pytest.mark.parametrize("cls", [CommonRoadSTDPlant, CommonRoadMBPlant])
def test_output_layout_and_limits(cls, bmw):
    plant = cls(bmw, ActuatorParams(delay_s=0.05))
    assert plant.name in ("commonroad-std", "commonroad-mb")
    plant.reset(x=3.0, y=-2.0, psi=0.5, v=15.0)
    assert (plant.out[P.X], plant.out[P.Y], plant.out[P.PSI], plant.out[P.VX]) == (
        3.0, -2.0, 0.5, 15.0)
    plant.advance(0.02, 0.04)  # still inside the 50 ms delay
    assert plant.out[P.DELTA_DES] == 0.0 and plant.out[P.LIMITED] == 0.0
    plant.advance(0.02, 0.02)
    assert plant.out[P.DELTA_DES] == 0.02
    for _ in range(120):
        plant.advance(0.02, DT)
    assert plant.out[P.DELTA] == pytest.approx(0.02, abs=2e-4)
    assert plant.out[P.R] > 0.0 and plant.out[P.AY] > 0.0 and plant.out[P.VY] != 0.0
    # a 0.3 rad step asks far more than CommonRoad's 0.4 rad/s
    plant.advance(0.3, 0.1)
    assert plant.out[P.LIMITED] == 1.0
    assert plant.out[P.DELTA_RATE_PEAK] <= bmw.max_steer_rate + 1e-9
    assert plant.out[P.DELTA_RATE] == pytest.approx(bmw.max_steer_rate)
    plant.advance(5.0, DT)  # beyond the angle limit
    assert plant.out[P.LIMITED] == 1.0
    with pytest.raises(ParameterError):
        plant.advance(0.0, 0.0)
    with pytest.raises(ParameterError):
        plant.advance(float("nan"), DT)


def test_make_plant_builds_both(bmw):
    assert isinstance(make_plant("commonroad-std", bmw), CommonRoadSTDPlant)
    assert isinstance(make_plant("commonroad-mb", bmw, mu=0.6), CommonRoadMBPlant)


def test_std_ten_seconds_benchmark(bmw, benchmark):
    """10 s of the STD plant at 1 kHz (a speed goal: `pytest --benchmark-enable` reports it)."""
    plant = CommonRoadSTDPlant(bmw)
    _sine_run(plant, n=5)  # compile / load the cache

    def ten_seconds():
        plant.reset(v=25.0)
        for k in range(1000):
            plant.advance(0.01 * np.sin(np.pi * k * DT), DT)
        return plant.out.copy()

    out = benchmark(ten_seconds)
    assert np.all(np.isfinite(out)) and out[3] > 20.0  # still driving, nothing blew up
    # its speed is the compiled port's: one numba signature (no Python fallback, no recompile)
    assert plant.backend == "numba" and len(plant._integrate.signatures) == 1


def test_a_stiff_mb_interval_is_a_plant_error_not_a_crawl(monkeypatch, tmp_path):
    """An interval whose integration exceeds the evaluation budget ends the run as a
    plant_error naming it (a normal 10 ms interval needs about 8 model evaluations; 3 stands
    in for a stiff stretch here)."""
    import swerve.vehicle.commonroad_mb as mb
    from swerve.errors import PlantError
    from swerve.experiments.run import run_case
    from swerve.scenarios.builtin import load_case

    plant = CommonRoadMBPlant(COMPACT_SEDAN)
    plant.reset(v=25.0)
    plant.advance(0.0, DT)  # within the budget
    monkeypatch.setattr(mb, "EVAL_BUDGET", 3)
    with pytest.raises(PlantError, match="more than 3 model evaluations"):
        plant.advance(0.01, DT)
    # in the closed loop (its brake calibration, made with the full budget, is cached)
    case = load_case("paper-scenario-1")
    monkeypatch.setattr(mb, "EVAL_BUDGET", 20_000)
    assert run_case(case, "commonroad-mb", oracles=False).summary["outcome"] == "avoided"
    monkeypatch.setattr(mb, "EVAL_BUDGET", 3)
    res = run_case(case, "commonroad-mb")  # it ends at its first step: judged, and reported
    assert res.summary["outcome"] == "plant_error"
    assert "model evaluations" in res.summary["plant_error"]
    from swerve.report.output import write_all

    assert write_all(res, tmp_path).name == "report.html"
    assert (tmp_path / "commonroad_scenario.xml").stat().st_size > 0
    # a brake calibration that fails too: the run still answers, and says what it assumed
    from swerve.sim import braking

    monkeypatch.setattr(braking, "_CACHE", {})
    res = run_case(case, "commonroad-mb", oracles=False)
    assert res.summary["outcome"] == "plant_error"
    assert any("brake calibration" in w and "mu g" in w for w in res.summary["warnings"])
