"""A car that spins or leaves the road is reported as such (``lost_control``), never as a
success, an input error or a traceback; and a recorded road's start is not a spin."""

import types

import pytest

from swerve.experiments.run import run_case
from swerve.scenarios.commonroad_import import InjectedObstacle, load_commonroad
from swerve.sim.judge import LEFT_ROAD_M, SLIP_LOST_DEG, _outcome
from swerve.sim.run_end import RunEnd

pytest.importorskip("commonroad")

FILES = __import__("pathlib").Path(__file__).parents[2]
A9 = FILES / "src" / "swerve" / "scenarios" / "commonroad_files" / "DEU_A9-3_1_T-1.xml"
US101 = FILES / "tests" / "data" / "commonroad" / "USA_US101-3_3_T-1.xml"


def _res(message="completed", success=True):
    return types.SimpleNamespace(message=message, success=success)


@pytest.mark.parametrize("braked,steered", [(True, False), (False, True), (False, False)])
def test_a_spin_or_a_road_departure_is_no_success(braked, steered):
    log = types.SimpleNamespace(braked=braked, steered=steered)
    assert _outcome(False, _res("lost_control"), log, 0.0)[0] == "lost_control"
    assert _outcome(False, _res(), log, LEFT_ROAD_M * 1.01)[0] == "lost_control"
    assert _outcome(False, _res(), log, LEFT_ROAD_M)[0] != "lost_control"
    assert _outcome(True, _res("lost_control"), log, 10.0)[0] == "collision"  # contact first
    assert _outcome(False, _res("lost_control"), log, 0.0)[1] == "lost_control"


def test_run_end_ends_a_run_whose_car_faces_across_its_path():
    case = types.SimpleNamespace(end_at_map=False, stop_when_passed=None, tracks=())
    end = RunEnd(case, None, types.SimpleNamespace(braking=False))
    m = types.SimpleNamespace(dpsi=1.2)
    assert end(0.0, [0.0] * 6, m) is None
    m.dpsi = -1.7
    assert end(0.0, [0.0] * 6, m) == "lost_control"


def test_a_car_that_spins_under_braking_is_an_answer():
    """120 km/h on mu 0.5, a static car 70 m ahead: full braking spins the single-track car
    (an earlier build stopped with "ego.psi must be in (-1.5708, 1.5708)" and exit 2, as if the
    input were wrong): the run ends when it faces across its path, and says what happened."""
    case = load_commonroad(A9, speed_kmh=120.0, obstacles=[InjectedObstacle(70.0)],
                           file_obstacles=False, friction=0.5)
    s = run_case(case).summary
    assert s["ended_by"] == "lost_control"
    assert s["outcome"] in ("collision", "lost_control")
    assert s["peak_sideslip_deg"] > SLIP_LOST_DEG
    assert any("side slip" in w for w in s["warnings"])
    assert s["oracles"]["agree"] is True, s["oracles"].get("disagreement")


def test_a_lanelet_kink_at_the_start_is_no_curve_to_corner_on():
    """US101's lane has a kink of curvature -0.019 1/m at the ego's CoG: settling in steady
    cornering on it asked 7 m/s^2 at 120 km/h on mu 0.5 and spun the car at t = 0 (reported
    as `braked`, 53 m off the road). The start corners on the road's averaged curvature."""
    case = load_commonroad(US101, speed_kmh=120.0, obstacles=[InjectedObstacle(70.0)],
                           file_obstacles=False, friction=0.5)
    s = run_case(case, oracles=False).summary
    assert s["ended_by"] != "lost_control"
    assert s["road_departure_m"] <= LEFT_ROAD_M
    assert s["peak_sideslip_deg"] < SLIP_LOST_DEG


def test_an_undelivered_promise_is_said():
    """An avoided run closer than y_safe (beyond CLEARANCE_TOL_M) or over a road limit, a
    Brake that hit harder than it predicted and a contact before any plan each get a warning;
    a kept promise gets none."""
    from swerve.planning import Brake
    from swerve.sim.clearance import Collision
    from swerve.sim.judge import CLEARANCE_TOL_M, IMPACT_TOL_MPS, _promise_warnings

    braked_for = (types.SimpleNamespace(id=0),)  # the Brake's critical road user
    log = types.SimpleNamespace(config=types.SimpleNamespace(y_safe=0.3),
                                events=[types.SimpleNamespace(t=1.0, obstacles=braked_for)])
    assert _promise_warnings("avoided", log, 0.3 - 0.5 * CLEARANCE_TOL_M, 0.0, None, []) == []
    w = _promise_warnings("avoided", log, 0.3 - 2 * CLEARANCE_TOL_M, 0.0, None, [])
    assert len(w) == 1 and "closer than y_safe" in w[0]
    w = _promise_warnings("avoided", log, 1.0, 0.013, None, [])
    assert len(w) == 1 and "road limit by 0.013 m" in w[0]
    brake = Brake(critical=0, ttc_s=1.0, last_point_to_brake_m=20.0, rho_max=0.01,
                  reason="test", impact_speed_mps=0.0)
    hit = [Collision(obstacle_id=0, t_s=2.0, kind="front",
                     relative_speed_mps=2 * IMPACT_TOL_MPS)]
    w = _promise_warnings("collision", log, 0.0, 0.0, brake, hit)
    assert len(w) == 1 and "predicted an impact at 0.0 m/s" in w[0]
    soft = [Collision(obstacle_id=0, t_s=2.0, kind="front",
                      relative_speed_mps=0.5 * IMPACT_TOL_MPS)]
    assert _promise_warnings("collision", log, 0.0, 0.0, brake, soft) == []
    # struck from behind by another road user first: the prediction (of the one braked for)
    # is judged on its own contact, not on that one
    rear = Collision(obstacle_id=7, t_s=1.5, kind="struck_from_behind",
                     relative_speed_mps=20 * IMPACT_TOL_MPS)
    assert _promise_warnings("collision", log, 0.0, 0.0, brake, [rear]) == []
    assert _promise_warnings("collision", log, 0.0, 0.0, brake, [rear] + soft) == []
    w = _promise_warnings("collision", log, 0.0, 0.0, brake, [rear] + hit)
    assert len(w) == 1 and f"contact was at {2 * IMPACT_TOL_MPS:.1f} m/s" in w[0]
    late = types.SimpleNamespace(config=log.config,
                                 events=[types.SimpleNamespace(t=2.5, obstacles=braked_for)])
    w = _promise_warnings("collision", late, 0.0, 0.0, brake, soft)
    assert len(w) == 1 and "came before any plan" in w[0]


def test_a_car_spinning_on_a_tiny_radius_is_lost_control_not_a_planner_error():
    """69 km/h on a bend that needs 89 % of mu g 0.3: the MB car spins in its settle onto the
    start curve and turns on a radius under 1 m at walking pace; the planner's ego state
    (curvature within 1 1/m) cannot hold that, and the run died with a PlanningError ("ego.rho
    must be in [-1, 1]"). It is a lost_control run, which says why."""
    from swerve.experiments.run import case_from_scenario
    from swerve.scenarios.schema import Scenario

    sc = Scenario.from_dict({
        "scenario": {"duration_s": 6.0}, "ego": {"speed_kmh": 69.18},
        "road": {"friction": 0.3, "left_limit_m": 1.75, "right_limit_m": -1.75,
                 "segment": [{"length_m": 81.05, "curvature_1pm": -0.00707},
                             {"length_m": 140.0, "curvature_1pm": 0.0}],
                 "clothoid_length_m": 19.3},
        "obstacle": [{"x_m": 9.89, "y_m": 0.4, "width_m": 2.2, "length_m": 7.7}],
        "planner": {"trigger": "last-point"}})
    s = run_case(case_from_scenario(sc), "commonroad-mb", oracles=False).summary
    assert s["outcome"] == "lost_control" and s["ended_by"] == "lost_control", s
    assert any("side slip" in w for w in s["warnings"]), s["warnings"]
