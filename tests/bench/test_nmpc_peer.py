"""The NMPC peer (CasADi + IPOPT): feasibility, clearance, road limits, grip and warm start.

Every check is on the planner's output only (world-frame footprint-centre samples), rebuilt the
way the harness does: a cubic spline through the samples, the footprint oriented along the
path tangent, obstacles moved at constant velocity by ``obstacle_world_box``. Tolerances are
the solver's constraint tolerance plus the spline's interpolation error, bounded by Hall and
Meyer's constants for cubic splines (position 5/384 h^4, slope 0.0497 h^3, second derivative
3/8 h^2, each times max |f''''|, estimated from the samples' fourth differences).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from scipy.interpolate import CubicSpline

pytest.importorskip("casadi")

from swerve.bench.peers.base import EgoPose, PlanningContext, obstacle_world_box  # noqa: E402
from swerve.bench.peers.nmpc import VIOL_TOL, NMPCPlanner, NMPCWeights  # noqa: E402
from swerve.errors import PlanningError  # noqa: E402
from swerve.geometry import rectangles  # noqa: E402
from swerve.planning.types import EgoState, Obstacle, PlannerConfig, RoadLimits  # noqa: E402
from swerve.road import ReferencePath  # noqa: E402
from swerve.units import G  # noqa: E402
from swerve.vehicle.linear import yaw_rate_gain  # noqa: E402
from swerve.vehicle.params import COMPACT_SEDAN as VEH  # noqa: E402

V = 25.0  # 90 km/h
S_FRONT0 = 50.0  # road station of the ego front bumper at t = 0
LIMITS = RoadLimits(left=5.25, right=-1.75)
CONFIG = PlannerConfig(mu=0.9, T_min=1.25, T_r=0.2)
A_MAX = CONFIG.accel_margin * CONFIG.mu * G
R_CORNER = 0.5 * math.hypot(VEH.length, VEH.width)  # footprint centre to a corner
FINE = 10  # dense samples per plan step


@pytest.fixture(scope="module")
def ctx() -> PlanningContext:
    return PlanningContext(road=ReferencePath.straight(1000.0), s_front0=S_FRONT0, limits=LIMITS,
                           config=CONFIG, vehicle=VEH)


@pytest.fixture(scope="module")
def built(ctx) -> NMPCPlanner:
    pl = NMPCPlanner(max_obstacles=1)
    pl.reset(ctx)
    return pl


@pytest.fixture()
def planner(built, ctx) -> NMPCPlanner:
    built.reset(ctx)  # a fresh case (no warm start); the NLPs come from the cache
    return built


def start(v: float = V, y: float = 0.0) -> tuple[EgoState, EgoPose]:
    """The ego at t = 0: front bumper at S_FRONT0, heading along the road, no yaw motion."""
    return (EgoState.from_vehicle(VEH, v, y=y),
            EgoPose(S_FRONT0 - VEH.cog_to_front, y, 0.0, v))


def dense(plan):
    """Spline of the plan: fine times, centre x, y, tangent heading, curvature, tolerances."""
    h = float(plan.t[1] - plan.t[0])
    sx, sy = CubicSpline(plan.t, plan.x), CubicSpline(plan.t, plan.y)
    tf = np.linspace(plan.t[0], plan.t[-1], (len(plan.t) - 1) * FINE + 1)
    dx, dy = sx(tf, 1), sy(tf, 1)
    ddx, ddy = sx(tf, 2), sy(tf, 2)
    f4 = max(np.max(np.abs(np.diff(plan.x, 4))), np.max(np.abs(np.diff(plan.y, 4)))) / h ** 4
    speed = float(np.min(np.hypot(dx, dy)))
    tol = {
        "pos": 5.0 / 384.0 * h ** 4 * f4,
        "heading": (math.sqrt(3.0) / 216.0 + 1.0 / 24.0) * h ** 3 * f4 / speed,
        "accel": 3.0 / 8.0 * h ** 2 * f4,
    }
    kappa = (dx * ddy - dy * ddx) / np.hypot(dx, dy) ** 3
    return tf, sx(tf), sy(tf), np.arctan2(dy, dx), kappa, tol


def clearance(ctx, ego, plan, obstacles):
    """Min footprint distance (densified plan vs obstacles at the same times), and tolerance."""
    tf, cx, cy, hd, _, tol = dense(plan)
    ego_poly = rectangles(cx, cy, hd, VEH.length, VEH.width)
    best = np.inf
    for o in obstacles:  # the obstacle's own footprint, at its heading
        ox, oy, oyaw = obstacle_world_box(ctx, ego, o, tf)
        obs_poly = rectangles(ox, oy, oyaw, o.length, o.width)
        best = min(best, float(np.min(shapely.distance(ego_poly, obs_poly))))
    # solver constraint tolerance + spline position error + a corner swung by the slope error
    return best, VIOL_TOL + tol["pos"] + R_CORNER * tol["heading"]


def corners_y(plan) -> tuple[np.ndarray, float]:
    """Lateral coordinates of the densified footprint corners (straight road along x)."""
    tf, cx, cy, hd, _, tol = dense(plan)
    c, s = np.cos(hd), np.sin(hd)
    ys = [cy + s * a + c * b for a in (-0.5 * VEH.length, 0.5 * VEH.length)
          for b in (-0.5 * VEH.width, 0.5 * VEH.width)]
    return np.array(ys), VIOL_TOL + tol["pos"] + R_CORNER * tol["heading"]


CAR_60M = Obstacle(s=60.0, y=0.0, length=4.5, width=1.8)


def test_static_car_60m_ahead_is_avoided_on_the_road(planner, ctx):
    ego, pose = start()
    plan = planner.plan(0.0, ego, pose, [CAR_60M])
    assert plan.feasible, plan.message
    assert set(plan.info) >= {"iterations", "status", "cost", "side"}
    assert plan.info["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    # passing on the right needs the centre at -(0.9 + 0.3 + W/2) = -2.12 m, the road edge
    # allows -1.75 + W/2 = -0.84 m: only the left is possible
    assert -(0.5 * CAR_60M.width + CONFIG.y_safe + 0.5 * VEH.width) < LIMITS.right + 0.5 * VEH.width
    assert plan.info["side"] == "left"
    assert plan.t[0] == 0.0 and plan.t[-1] >= (60.0 + 4.5 + VEH.length) / V  # passes it
    assert np.allclose(plan.v, V)
    d, tol = clearance(ctx, ego, plan, [CAR_60M])
    assert d >= CONFIG.y_safe - tol, (d, tol)
    assert tol < 0.01  # the tolerance is small: the check is the planner's, not the slack's
    ys, tol_c = corners_y(plan)
    assert ys.max() <= LIMITS.left + tol_c and ys.min() >= LIMITS.right - tol_c
    assert plan.y.max() > 0.5 * CAR_60M.width + CONFIG.y_safe + 0.5 * VEH.width - tol


def test_planned_lateral_acceleration_within_the_grip_budget(planner):
    ego, pose = start()
    plan = planner.plan(0.0, ego, pose, [CAR_60M])
    assert plan.feasible, plan.message
    _, _, _, _, kappa, tol = dense(plan)
    a_nodes = (plan.v ** 2 * kappa[::FINE])[2:-2]  # the spline's end conditions excluded
    # the constraint holds at the nodes within the solver tolerance; the spline's second
    # derivative adds 3/8 h^2 max|f''''|
    assert np.max(np.abs(a_nodes)) <= A_MAX * (1.0 + VIOL_TOL) + tol["accel"]
    assert np.max(np.abs(a_nodes)) > 0.2 * A_MAX  # it did steer


def test_static_car_5m_ahead_is_infeasible(planner):
    ego, pose = start()
    car = Obstacle(s=5.0, y=0.0, length=4.5, width=1.8)
    # Physics: the front bumper reaches the car's rear in t = 5 / 25 = 0.2 s. The footprint must
    # by then be beside it: a lateral shift of (W_car + W_ego)/2 + y_safe = 2.1 m. From no
    # lateral motion, the full grip budget moves the centre line a t^2 / 2 = 0.17 m and turns
    # the car by at most a t / v, swinging the front corner by (L/2) a t / v = 0.15 m.
    t = car.s / V
    need = 0.5 * (car.width + VEH.width) + CONFIG.y_safe
    reach = 0.5 * A_MAX * t * t + 0.5 * VEH.length * A_MAX * t / V
    assert reach < 0.2 * need
    plan = planner.plan(0.0, ego, pose, [car])
    assert not plan.feasible
    assert "IPOPT" in plan.message and plan.info["status"] == "infeasible"


def _advance(plan, dt: float) -> EgoPose:
    """The state a perfect tracker reaches dt later: CoG pose, yaw rate, steady-state steer."""
    tf, cx, cy, hd, kappa, _ = dense(plan)
    k = int(round(dt / (tf[1] - tf[0])))
    psi = float(hd[k])
    r = float(plan.v[0] * kappa[k])
    return EgoPose(float(cx[k]) - VEH.cog_to_centre * math.cos(psi),
                   float(cy[k]) - VEH.cog_to_centre * math.sin(psi), psi, float(plan.v[0]),
                   r=r, delta=r / yaw_rate_gain(VEH, float(plan.v[0]), CONFIG.mu))


def test_warm_start_needs_fewer_iterations_than_a_cold_one(planner, ctx):
    ego, pose = start()
    cold = planner.plan(0.0, ego, pose, [CAR_60M])
    assert cold.feasible and not cold.info["warm"]
    dt = 0.1
    pose1 = _advance(cold, dt)
    ego1 = EgoState.from_vehicle(VEH, V, s=V * dt)
    car1 = Obstacle(s=CAR_60M.s - V * dt, y=0.0, length=4.5, width=1.8)
    warm = planner.plan(dt, ego1, pose1, [car1])
    assert warm.feasible and warm.info["warm"]
    assert warm.info["iterations"] < cold.info["iterations"]
    assert warm.info["side"] == cold.info["side"]
    # and a cold solve of the same problem needs more
    planner.reset(ctx)
    again = planner.plan(dt, ego1, pose1, [car1])
    assert again.feasible and again.info["iterations"] > warm.info["iterations"]


MOVING = {
    # a cyclist (1.8 x 0.6 m) crossing from the right verge to the left at 2 m/s, at the lane
    # centre about when the ego car arrives (40 m / 25 m/s = 1.6 s)
    "crossing cyclist": Obstacle(s=40.0, y=-3.2, length=1.8, width=0.6, v_y=2.0,
                                 heading=math.pi / 2),
    # a slower car (54 km/h) 20 m ahead in the lane: overlap from t = 2 s, passed by 2.9 s
    "slower car": Obstacle(s=20.0, y=0.0, length=4.5, width=1.8, v_x=15.0),
}


@pytest.mark.parametrize("name", sorted(MOVING))
def test_moving_obstacle_is_avoided(planner, ctx, name):
    ego, pose = start()
    obstacle = MOVING[name]
    plan = planner.plan(0.0, ego, pose, [obstacle])
    assert plan.feasible, plan.message
    d, tol = clearance(ctx, ego, plan, [obstacle])
    assert d >= CONFIG.y_safe - tol, (d, tol)
    ys, tol_c = corners_y(plan)
    assert ys.max() <= LIMITS.left + tol_c and ys.min() >= LIMITS.right - tol_c
    # straight ahead would hit it (within the horizon): the avoidance is not vacuous
    tf = np.linspace(0.0, plan.t[-1], 401)
    ox, oy, oyaw = obstacle_world_box(ctx, ego, obstacle, tf)
    x_ego = S_FRONT0 - 0.5 * VEH.length + V * tf
    hit = shapely.intersects(rectangles(x_ego, np.zeros_like(tf), np.zeros_like(tf), VEH.length,
                                        VEH.width),
                             rectangles(ox, oy, oyaw, obstacle.length, obstacle.width))
    assert np.any(hit)


def test_curved_road_plan_stays_on_the_road(built):
    kappa = 1.0 / 300.0  # a left curve, 300 m radius: 2.1 m/s^2 of the budget at 90 km/h
    road = ReferencePath.from_curvature([0.0, 1000.0], [kappa, kappa])
    cctx = PlanningContext(road=road, s_front0=S_FRONT0, config=CONFIG, vehicle=VEH,
                           limits=RoadLimits(left=LIMITS.left, right=LIMITS.right,
                                             curvature=kappa))
    built.reset(cctx)
    x, y, psi = road.pose_at(S_FRONT0 - VEH.cog_to_front)
    r = V * kappa  # steady cornering
    pose = EgoPose(x, y, psi, V, r=r, delta=r / yaw_rate_gain(VEH, V, CONFIG.mu))
    ego = EgoState.from_vehicle(VEH, V, rho=kappa)
    plan = built.plan(0.0, ego, pose, [CAR_60M])
    assert plan.feasible, plan.message
    d, tol = clearance(cctx, ego, plan, [CAR_60M])
    assert d >= CONFIG.y_safe - tol, (d, tol)
    tf, cx, cy, hd, _, tl = dense(plan)
    c, s = np.cos(hd), np.sin(hd)
    for a in (-0.5 * VEH.length, 0.5 * VEH.length):
        for b in (-0.5 * VEH.width, 0.5 * VEH.width):
            _, e = road.to_frenet(cx + c * a - s * b, cy + s * a + c * b)
            # corner offsets are Frenet-exact on the road, the planner's corners are
            # Frenet-linearised: (L/2)^2 kappa / 2 = 9 mm more on a 300-m curve
            slack = VIOL_TOL + tl["pos"] + R_CORNER * tl["heading"] + (0.5 * VEH.length) ** 2 \
                * kappa / 2.0
            assert e.max() <= LIMITS.left + slack and e.min() >= LIMITS.right - slack


def test_exact_discretisation_matches_scipy():
    from scipy.linalg import expm

    from swerve.bench.peers.nmpc import _expm, _lin_parameters

    for v in (5.0, 25.0, 40.0):
        Ac, Ad, Bd, Ah, Bh = _lin_parameters(VEH, v, CONFIG.mu, 0.1)
        M = np.zeros((4, 4))
        M[:2, :3] = Ac
        M[2, 3] = 1.0
        E = expm(0.1 * M)
        assert np.allclose(Ad, E[:3, :3], rtol=1e-12, atol=1e-13)
        assert np.allclose(Bd, E[:3, 3], rtol=1e-12, atol=1e-13)
        assert np.allclose(_expm(0.05 * M), expm(0.05 * M), rtol=1e-12, atol=1e-13)


def test_alongside_closer_than_y_safe_keeps_planning(planner, ctx):
    # after a tracking error the ego car is beside the car with 0.19 m < y_safe: the plan must
    # not demand the impossible (an instant y_safe) and brake mid-pass, nor get any closer
    ego, pose = start(y=2.0)
    car = Obstacle(s=-(0.5 * VEH.length + 2.25), y=0.0, length=4.5, width=1.8)  # centres level
    now = 2.0 - 0.5 * (VEH.width + car.width)
    assert 0.0 < now < CONFIG.y_safe
    plan = planner.plan(0.0, ego, pose, [car])
    assert plan.feasible, plan.message
    assert plan.info["relaxed_clearance"] == [0]
    d, tol = clearance(ctx, ego, plan, [car])
    # no contact (shapely.distance is 0 on contact, never negative); the discs keep what they
    # have now, which on the rectangles is 0.181 m of the 0.185 m at the start
    assert d > tol
    ys, tol_c = corners_y(plan)
    assert ys.max() <= LIMITS.left + tol_c and ys.min() >= LIMITS.right - tol_c


def test_no_obstacle_returns_to_the_lane_centre(planner):
    ego, pose = start(y=0.8)
    plan = planner.plan(0.0, ego, pose, [])
    assert plan.feasible, plan.message
    assert plan.info["side"] == "none"
    assert abs(plan.y[-1]) < 0.5 * abs(plan.y[0])
    ys, tol_c = corners_y(plan)
    assert ys.max() <= LIMITS.left + tol_c and ys.min() >= LIMITS.right - tol_c


def test_errors_name_the_field(ctx):
    with pytest.raises(PlanningError, match="before reset"):
        NMPCPlanner().plan(0.0, *start(), [])
    with pytest.raises(PlanningError, match="weights.accel_mps2"):
        NMPCWeights(accel_mps2=0.0)
    with pytest.raises(PlanningError, match="nmpc.n_discs"):
        NMPCPlanner(n_discs=0)
    with pytest.raises(PlanningError, match="nmpc.horizon"):
        NMPCPlanner(horizon=0.1)


def test_a_solver_is_built_on_first_need_and_its_build_is_not_latency(ctx, monkeypatch):
    """reset builds nothing; the first plan with an obstacle builds that NLP (its seconds are
    ``setup_s``, which the harness takes out of the plan's latency), the next one reuses it."""
    from swerve.bench.peers import nmpc

    monkeypatch.setattr(nmpc, "_CACHE", {})  # this process has built nothing yet
    pl = NMPCPlanner(max_obstacles=2)
    pl.reset(ctx)
    assert pl._solvers == {} and nmpc._CACHE == {}
    ego, pose = start()
    first = pl.plan(0.0, ego, pose, [CAR_60M])
    assert first.feasible and set(pl._solvers) == {1} and len(nmpc._CACHE) == 1
    assert pl.setup_s > 0.0
    assert first.info["solve_time_s"] < pl.setup_s  # a build costs more than a solve
    again = pl.plan(0.1, ego, pose, [CAR_60M])
    assert again.feasible and pl.setup_s < 1e-3 and len(nmpc._CACHE) == 1
