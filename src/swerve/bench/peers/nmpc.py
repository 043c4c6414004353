"""The optimisation-based peer: a nonlinear MPC on the single-track model (CasADi + IPOPT).

The planner the paper argues against, written to be a fair peer: same vehicle, same grip budget,
same clearance ``y_safe``, the same tracked obstacles with constant-velocity prediction.

Model (road / Frenet frame, constant speed v over the horizon, as swerve plans). States of the
CoG: sigma = s - v tau (station deficit against the constant-speed station, so that the
variable stays O(0.1 m) and IPOPT sees a well scaled problem), e (lateral offset), dpsi
(heading relative to the road), beta (sideslip), r (yaw rate), delta (road-wheel angle); input
u = steering rate. Lateral dynamics: the linear single-track model of eq. (1) with axle
stiffnesses mu C (:func:`swerve.vehicle.linear.single_track_matrices`, the model swerve's
controller is designed on). At constant v the (beta, r, delta) part is linear time-invariant,
so it is discretised exactly (matrix exponential, zero-order hold on u, computed per solve from
the current speed and passed as parameters): no stiffness problem at any speed, where RK4 at
0.1 s goes unstable below about 7 m/s (compact sedan, mu = 0.9). The Frenet kinematics
s' = v cos(dpsi + beta) / (1 - kappa e), e' = v sin(dpsi + beta), dpsi' = r - kappa s'
are integrated by RK4 with the exact beta(t), r(t) at the stage times (4th order). The road
curvature kappa is a parameter per interval, read from ``ctx.road`` along the predicted stations.
Multiple shooting, dt = ``ctx.dt`` (0.1 s), horizon 4 s (N = 40): 69 m of relative travel
past a 4.5-m car at 25 m/s fits with 1.2 s left to settle.

The footprint is that of the plan the harness sees: centred on the footprint centre P (a
distance c = ``cog_to_centre`` ahead of the CoG), oriented along P's path tangent
chi = dpsi + atan((v sin beta + r c) / (v cos beta)). P's lateral acceleration (the
curvature of the plan times v^2) is a_P = v (beta' + r) + c r' (the term c r^2 beta, below
0.01 m/s^2 above 10 m/s, dropped).

Constraints (k = 1..N unless said):
- road: all four footprint corners, e_P +- (W/2) cos chi +- (L/2) sin chi, inside
  [right + edge_margin, left - edge_margin];
- |delta| <= max_steer, |u| <= max_steer_rate;
- grip: |a_P| <= a_max and |v (beta' + r)| <= a_max (the CoG's, i.e. the tyres'), with
  a_max = accel_margin mu g, swerve's budget;
- obstacles: the ego footprint is covered by n_discs = 4 discs on its axis (radius
  R = sqrt((L/8)^2 + (W/2)^2), 0.17 m wider than the car each side for the compact sedan). Each
  disc centre keeps R + y_safe from the obstacle's road-aligned box in the exact Euclidean
  point-box distance (sqrt of the squared positive parts, smoothed by eps = 1 mm, conservative;
  the signed max of the parts inside, so that IPOPT has a gradient that points out). The check
  runs at every node *and* at the cubic-Hermite midpoint of every interval (check spacing h =
  dt/2), and the box is grown by the distance the disc can move relative to the obstacle in h/2
  (|p_dot - v_obs| h/2 + a2 h^2/8, a2 = 2 a_max, an estimate that bounds the disc's
  acceleration in the test cases), so that the distance holds in continuous time, not only at
  the samples: a point between two checks is within that growth of the nearer check point.
  (Measured with 10 discs: without the midpoints and the growth the clearance between samples
  dipped 0.013 m below the samples' for a crossing cyclist; the growth costs ~0.04 m of extra
  clearance.) Overall the planned footprint keeps ~0.49 m where 0.3 m is asked (the discs'
  0.17 m). The obstacle moves at constant velocity: its centre at tau is s_o + v_x tau,
  e_o + v_y tau, with s_o from the gap of the current ego front bumper.
  Node 0 (the measured state) is checked with the clearance it has now when that is below
  y_safe (never closer than now, e.g. alongside after a tracking error) instead of declaring the
  plan infeasible and braking mid-pass.

Cost (Bryson's rule: each term divided by the size that is acceptable, per second of horizon):
  J = sum_k dt [ ((e_P - e_ref)/1 m)^2 + (chi/0.1 rad)^2 + (a_P/4 m/s^2)^2 + (u/0.5 rad/s)^2 ]
      + 2 s x [ ((e_P,N - e_ref)/1 m)^2 + (chi_N/0.1 rad)^2 + (a_P,N/4 m/s^2)^2 ]
- lateral 1 m: a metre off the lane centre for a second costs as much as a comfortable 4 m/s^2
  for a second; it pulls the car back into its lane (e_ref = 0, the lane centre) once past.
- heading 0.1 rad: a lane change at 25 m/s peaks near 0.1 rad; the term damps the return.
- lateral acceleration 4 m/s^2 (half the budget): the comfort term that spreads a manoeuvre
  over the time available instead of using the full grip late (the e-term alone would).
- steering rate 0.5 rad/s (half the actuator limit): regularises u (otherwise bang-bang).
- terminal, 2 s of stage cost: the car should be settled at the end of the horizon; not a hard
  constraint, so a slow obstacle alongside at the horizon end does not make the plan infeasible.
Side: the NLP is non-convex (left/right of every obstacle are separate local minima). The first
plan (and any plan after a failed warm solve) solves from a guess on each side of the most
imminent obstacle that the road limits allow, and keeps the cheaper feasible one -- the peer of
swerve's "side with the lowest peak curvature". Later plans warm-start from the previous
solution shifted by the elapsed time (primal and dual), keeping the side (hysteresis).

Solver: ``nlpsol('ipopt')`` on an SX graph, one per obstacle-slot count (0..max_obstacles),
built when a plan first needs that count (its build is not in the plan's latency) and cached
per process (vehicle, road limits and speed are parameters, so a new case reuses them: ~1-5 s
per count the first time); each plan only sets parameters and bounds. Unused slots do not
exist (the solver with the right count is used). Options: ``print_level 0``, ``sb yes``,
``print_time 0``; ``tol 1e-6`` and ``constr_viol_tol 1e-4`` (0.1 mm, also for "acceptable"
points: the plan is a reference for a tracker with ~0.1 m error, tighter optimality buys
nothing, the constraint tolerance is what keeps y_safe);
``acceptable_tol 1e-4`` after 5 iterations; ``max_iter 100`` (warm solves take 4-9 iterations,
cold ones 7-21 in the tests; a hopeless case spends ~70 in restoration before IPOPT reports
it infeasible, more would be latency, not information); MUMPS. Warm start:
``warm_start_init_point yes`` with bound pushes 1e-6 and ``mu_init 1e-4`` -- primal and dual
values shifted by the elapsed time cut a re-plan from 12 to 4-5 iterations (primal only: 10-13);
a cold solve passes zero multipliers to the same solver (10-16 iterations either way).
A plan is feasible when IPOPT reports success (or acceptable) and the constraints hold within
1e-4 at the returned point; anything else is ``feasible=False`` and the harness brakes.

Inputs: the measured pose (CoG, with r, beta, delta) is the initial state, projected on
``ctx.road``; the ``EgoState`` only places the obstacles (their gaps are from its front bumper
at ``ctx.s_front0 + ego.s``). Obstacles whose station range can meet the ego's within the
horizon are kept, those blocking the straight-ahead path first; beyond ``max_obstacles`` the
rest are dropped (``info["dropped_obstacles"]``).

Latency at 90 km/h, one static car 60 m ahead, re-planned every 0.1 s (2 shared cores,
OMP/OPENBLAS_NUM_THREADS=1): cold 71 ms median (12 iterations), warm 32-43 ms median and
38-52 ms p99 over 20 re-plans (4-5 iterations), the 5-m impossible case 0.4-0.6 s (70
iterations). With the default BLAS threads of the rest of the process spinning beside IPOPT,
wall time grows by ~25 %.

Known limits: local minima (one per side and obstacle; only the first blocking obstacle's two
sides are tried, and a warm start keeps its side); infeasibility is what IPOPT fails to solve:
near the boundary (18 m at 25 m/s here, feasible from 20 m) it ends on ``max_iter`` after
~0.6 s, and a solvable case that needs more iterations from a poor guess would be reported
infeasible too; the manoeuvre's shape follows the weights (the lateral scale 0.5 -> 3 m moves
the peak lateral acceleration of the 60-m case from 8.4 to 2.9 m/s^2); no reaction time T_r
or minimum period T_min (swerve budgets both, so the NMPC claims avoidance from 20 m where
swerve brakes below 25 m); constant speed; the obstacles' road-aligned boxes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from swerve.bench.peers.base import EgoPose, PeerPlan, PeerPlanner, PlanningContext
from swerve.errors import PlanningError, check_range
from swerve.planning.types import EgoState, Obstacle
from swerve.units import G
from swerve.vehicle.linear import single_track_matrices

NX = 6  # sigma, e, dpsi, beta, r, delta
SD_EPS = 1e-3  # smoothing of the point-box distance [m] (conservative by at most this)
V_MIN = 1.0  # lowest speed [m/s] the model is evaluated at
PARKED = -1.0e3  # station [m] of an unused obstacle slot (far behind, moving with the ego)
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
VIOL_TOL = 1e-4  # constraint violation (m, or a fraction of a_max) accepted at the solution


@dataclass(frozen=True)
class NMPCWeights:
    """Cost scales (Bryson's rule): each term is (value / scale)^2 per second of horizon."""

    lateral_m: float = 1.0
    heading_rad: float = 0.1
    accel_mps2: float = 4.0
    steer_rate_radps: float = 0.5
    terminal_s: float = 2.0  # the terminal cost counts as this many seconds of stage cost

    def __post_init__(self) -> None:
        for f in ("lateral_m", "heading_rad", "accel_mps2", "steer_rate_radps"):
            check_range(f"weights.{f}", getattr(self, f), 0.0, None, lo_open=True,
                        err=PlanningError)
        check_range("weights.terminal_s", self.terminal_s, 0.0, None, err=PlanningError)


def _expm(M: np.ndarray) -> np.ndarray:
    """Matrix exponential of a small matrix: scaling and squaring of a 14-term Taylor series.

    scipy's expm is equivalent, but it calls LAPACK, whose threads then spin beside IPOPT.
    """
    norm = float(np.max(np.sum(np.abs(M), axis=1)))
    n = max(0, math.ceil(math.log2(norm)) + 1) if norm > 0.0 else 0
    A = M / 2.0 ** n
    E = np.eye(M.shape[0])
    term = np.eye(M.shape[0])
    for k in range(1, 15):
        term = term @ A / k
        E = E + term
    for _ in range(n):
        E = E @ E
    return E


def _lin_parameters(vehicle, v: float, mu: float, dt: float):
    """Continuous (2x3) and exact ZOH (3x3, 3) matrices of (beta, r, delta) at speed v, dt, dt/2."""
    A2, B2 = single_track_matrices(vehicle, v, mu)
    Ac = np.hstack([A2, B2])  # (beta', r') = Ac @ (beta, r, delta)
    M = np.zeros((4, 4))
    M[:2, :3] = Ac
    M[2, 3] = 1.0  # delta' = u
    out = [Ac]
    for h in (dt, 0.5 * dt):
        E = _expm(M * h)
        out += [E[:3, :3], E[:3, 3]]
    return out


N_CONST = 8  # e_ref, c, L, W, R, a_max, lo, hi
N_OBS = 7  # per obstacle slot: s_c, e_c, v_x, v_y, L/2, W/2, clearance
_CACHE: dict = {}


def _n_head(N: int) -> int:
    """Length of the parameter vector before the obstacle slots."""
    return 1 + 6 + 9 + 3 + 9 + 3 + N + N_CONST


def _build_nlp(N: int, dt: float, n_discs: int, n_obs: int, weights: NMPCWeights,
               ipopt: tuple) -> dict:
    """The nlpsol of the NMPC with ``n_obs`` obstacle slots, and its helpers (cached).

    Long because the NLP reads as one formulation (decision variables, dynamics, road and
    obstacle constraints, cost, solver options), as CasADi programs are written."""
    key = (N, dt, n_discs, n_obs, weights, ipopt)
    if key in _CACHE:
        return _CACHE[key]
    import casadi as ca

    SX = ca.SX
    hc = 0.5 * dt  # spacing of the obstacle checks [s]
    w = weights
    # parameters
    v = SX.sym("v")
    Ac = SX.sym("Ac", 2, 3)
    Ad, Bd, Ah, Bh = SX.sym("Ad", 3, 3), SX.sym("Bd", 3), SX.sym("Ah", 3, 3), SX.sym("Bh", 3)
    kap = SX.sym("kappa", N)
    cst = SX.sym("const", N_CONST)
    e_ref, c, L, W, R, a_max, lo, hi = (cst[i] for i in range(N_CONST))
    obs = SX.sym("obs", N_OBS, n_obs)
    P = ca.vertcat(v, ca.vec(Ac), ca.vec(Ad), Bd, ca.vec(Ah), Bh, kap, cst, ca.vec(obs))
    assert P.numel() == _n_head(N) + N_OBS * n_obs

    # stage functions (SX Functions, inlined when called on SX)
    xs, us, ks = SX.sym("x", NX), SX.sym("u"), SX.sym("k")

    def kin(q, beta, r):
        sdot = v * ca.cos(q[2] + beta) / (1.0 - ks * q[1])
        return ca.vertcat(sdot - v, v * ca.sin(q[2] + beta), r - ks * sdot)

    lin = xs[3:6]
    lin1 = ca.mtimes(Ad, lin) + Bd * us
    linh = ca.mtimes(Ah, lin) + Bh * us
    q = xs[0:3]
    k1 = kin(q, lin[0], lin[1])
    k2 = kin(q + 0.5 * dt * k1, linh[0], linh[1])
    k3 = kin(q + 0.5 * dt * k2, linh[0], linh[1])
    k4 = kin(q + dt * k3, lin1[0], lin1[1])
    step = ca.Function("step", [xs, us, ks, v, Ad, Bd, Ah, Bh],
                       [ca.vertcat(q + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4), lin1)])

    beta, r = xs[3], xs[4]
    bdot, rdot = ca.mtimes(Ac[0, :], lin), ca.mtimes(Ac[1, :], lin)
    a_cg = v * (bdot + r)
    a_p = a_cg + c * rdot
    chi = xs[2] + ca.atan((v * ca.sin(beta) + r * c) / (v * ca.cos(beta)))
    e_p = xs[1] + c * ca.sin(xs[2])
    sd_p = v * ca.cos(chi) / (1.0 - ks * e_p)
    point = ca.Function("point", [xs, ks, v, Ac, cst], [ca.vertcat(
        xs[0] + c * ca.cos(xs[2]), e_p, chi, sd_p - v, v * ca.sin(chi),
        a_p / v - ks * sd_p, a_p, a_cg)])

    # disc-to-box distance minus (R + clearance), one obstacle slot, all discs
    ts, pt, ob = SX.sym("tau"), SX.sym("pt", 6), SX.sym("ob", N_OBS)
    sp, ep, ch, sdef, ed, chd = (pt[i] for i in range(6))
    so, eo, vx, vy, hx, hy, clr = (ob[i] for i in range(N_OBS))
    a2 = 2.0 * a_max  # bound on a disc centre's acceleration [m/s^2]
    out = []
    for j in range(n_discs):
        d = L * ((j + 0.5) / n_discs - 0.5)
        ds = sp + v * ts + d * ca.cos(ch) - (so + vx * ts)
        de = ep + d * ca.sin(ch) - (eo + vy * ts)
        vs = v + sdef - d * ca.sin(ch) * chd - vx  # disc velocity relative to the obstacle
        ve = ed + d * ca.cos(ch) * chd - vy
        gx = hx + ca.sqrt(vs * vs + 1e-4) * 0.5 * hc + a2 * hc * hc / 8.0
        gy = hy + ca.sqrt(ve * ve + 1e-4) * 0.5 * hc + a2 * hc * hc / 8.0
        qx, qy = ca.fabs(ds) - gx, ca.fabs(de) - gy
        px, py = ca.fmax(qx, 0.0), ca.fmax(qy, 0.0)
        dist = ca.sqrt(px * px + py * py + SD_EPS ** 2) - SD_EPS + ca.fmin(ca.fmax(qx, qy), 0.0)
        out.append(dist - R - clr)
    disc = ca.Function("disc", [ts, pt, ob, v, cst], [ca.vertcat(*out)])

    # the NLP
    X = SX.sym("X", NX, N + 1)
    U = SX.sym("U", 1, N)
    g, lbg, ubg = [], [], []

    def add(expr, lo_, hi_):
        g.append(expr)
        lbg.extend([lo_] * expr.numel())
        ubg.extend([hi_] * expr.numel())

    def checks(tau, pt_):
        return ca.vertcat(*[disc(tau, pt_, obs[:, j], v, cst) for j in range(n_obs)])

    pts = [point(X[:, 0], kap[0], v, Ac, cst)]
    J = 0
    for k in range(N):
        uk = U[0, k]
        add(X[:, k + 1] - step(X[:, k], uk, kap[k], v, Ad, Bd, Ah, Bh), 0.0, 0.0)
        p0 = pts[k]
        p1 = point(X[:, k + 1], kap[min(k + 1, N - 1)], v, Ac, cst)
        pts.append(p1)
        J += dt * (((p0[1] - e_ref) / w.lateral_m) ** 2 + (p0[2] / w.heading_rad) ** 2
                   + (p0[6] / w.accel_mps2) ** 2 + (uk / w.steer_rate_radps) ** 2)
        e1, chi1 = p1[1], p1[2]
        cw, sl = 0.5 * W * ca.cos(chi1), 0.5 * L * ca.sin(chi1)
        add(ca.vertcat(e1 + cw + sl - hi, e1 + cw - sl - hi), -ca.inf, 0.0)
        add(ca.vertcat(e1 - cw + sl - lo, e1 - cw - sl - lo), 0.0, ca.inf)
        add(ca.vertcat(p1[6] / a_max, p1[7] / a_max), -1.0, 1.0)
        if n_obs:
            # the cubic-Hermite midpoint of (s deficit, e, chi) and its rates, then the node
            mid = []
            for i0, i1 in ((0, 3), (1, 4), (2, 5)):
                mid.append(0.5 * (p0[i0] + p1[i0]) + dt / 8.0 * (p0[i1] - p1[i1]))
            for i0, i1 in ((0, 3), (1, 4), (2, 5)):
                mid.append(1.5 * (p1[i0] - p0[i0]) / dt - 0.25 * (p0[i1] + p1[i1]))
            add(checks((k + 0.5) * dt, ca.vertcat(*mid)), 0.0, ca.inf)
            add(checks((k + 1) * dt, p1[:6]), 0.0, ca.inf)
    pN = pts[N]
    J += w.terminal_s * (((pN[1] - e_ref) / w.lateral_m) ** 2 + (pN[2] / w.heading_rad) ** 2
                         + (pN[6] / w.accel_mps2) ** 2)
    wvar = ca.vertcat(ca.vec(X), ca.vec(U))
    gg = ca.vertcat(*g)
    opts = {"expand": True, "print_time": False, "ipopt": dict(ipopt)}
    solver = ca.nlpsol(f"nmpc_{n_obs}", "ipopt", {"x": wvar, "p": P, "f": J, "g": gg}, opts)
    pts_fun = ca.Function("pts", [wvar, P], [ca.horzcat(*[p_[:3] for p_ in pts])])
    sd0 = (ca.Function("sd0", [wvar, P], [checks(0.0, pts[0][:6])]) if n_obs else None)
    built = {"solver": solver, "g": ca.Function("g", [wvar, P], [gg]), "pts": pts_fun,
             "sd0": sd0, "lbg": np.array(lbg), "ubg": np.array(ubg), "nw": wvar.numel(),
             "ng": len(lbg), "block": NX + 6 + 2 * n_discs * n_obs}
    _CACHE[key] = built
    return built


class NMPCPlanner(PeerPlanner):
    """Nonlinear MPC on the single-track model with road, grip and obstacle constraints."""

    name = "nmpc"

    def __init__(self, horizon: float = 4.0, n_discs: int = 4, max_obstacles: int = 3,
                 weights: NMPCWeights | None = None, max_iter: int = 100, tol: float = 1e-6,
                 warm_duals: bool = True, ipopt_options: dict | None = None) -> None:
        self.horizon = check_range("nmpc.horizon", horizon, 0.5, 20.0, unit="s",
                                   err=PlanningError)
        for name, val, lo, hi in (("nmpc.n_discs", n_discs, 1, 10),
                                  ("nmpc.max_obstacles", max_obstacles, 1, 10),
                                  ("nmpc.max_iter", max_iter, 1, 10_000)):
            if isinstance(val, bool) or not isinstance(val, int) or not lo <= val <= hi:
                raise PlanningError(f"{name} must be an int in [{lo}, {hi}], got {val!r}")
        self.n_discs = n_discs
        self.max_obstacles = max_obstacles
        self.weights = NMPCWeights() if weights is None else weights
        if not isinstance(self.weights, NMPCWeights):
            raise PlanningError(f"nmpc.weights must be an NMPCWeights, got {weights!r}")
        self.max_iter = max_iter
        self.tol = check_range("nmpc.tol", tol, 0.0, 1.0, lo_open=True, err=PlanningError)
        self.warm_duals = bool(warm_duals)
        self.ipopt_options = dict(ipopt_options or {})

    # ------------------------------------------------------------------ build
    def reset(self, ctx: PlanningContext) -> None:
        """The horizon, limits and bounds for this run (the NLPs, one per obstacle count, are
        built on first use: :meth:`_solver`)."""
        self.ctx = ctx
        self.setup_s = 0.0
        veh, cfg = ctx.vehicle, ctx.config
        self.dt = check_range("ctx.dt", ctx.dt, 0.0, 1.0, lo_open=True, unit="s",
                              err=PlanningError)
        self.N = max(2, int(round(self.horizon / self.dt)))
        self.a_max = cfg.accel_margin * cfg.mu * G
        self.c = veh.cog_to_centre
        self.L, self.W = veh.length, veh.width
        self.R = math.hypot(0.5 * self.L / self.n_discs, 0.5 * self.W)
        self.lo = ctx.limits.right + cfg.edge_margin
        self.hi = ctx.limits.left - cfg.edge_margin
        if self.hi - self.lo <= self.W:
            raise PlanningError(f"ctx.limits: the road ({self.hi - self.lo:g} m between the "
                                f"edges after edge_margin) is not wider than the car "
                                f"({self.W:g} m)")
        ipopt = {"print_level": 0, "sb": "yes", "max_iter": self.max_iter, "tol": self.tol,
                 "constr_viol_tol": 1e-4, "acceptable_tol": 1e-4, "acceptable_iter": 5,
                 "acceptable_constr_viol_tol": 1e-4,
                 "warm_start_init_point": "yes", "warm_start_bound_push": 1e-6,
                 "warm_start_mult_bound_push": 1e-6, "mu_init": 1e-4, **self.ipopt_options}
        ipopt_key = tuple(sorted(ipopt.items()))
        lbx = -np.inf * np.ones(NX * (self.N + 1) + self.N)
        ubx = np.inf * np.ones_like(lbx)
        iu = NX * (self.N + 1)
        lbx[NX + 5:iu:NX], ubx[NX + 5:iu:NX] = -veh.max_steer, veh.max_steer
        lbx[iu:], ubx[iu:] = -veh.max_steer_rate, veh.max_steer_rate
        self._lbx, self._ubx = lbx, ubx
        self._ipopt_key = ipopt_key
        self._solvers = {}  # built (or fetched) on the first plan with that many obstacles
        self._prev = None  # the last successful solution, for the warm start
        self._s_guess = None
        # load the road's compiled kernels now, not in the first plan
        x0, y0, _ = ctx.road.pose(np.array([ctx.s_front0]))
        ctx.road.project(float(x0[0]), float(y0[0]))
        ctx.road.project(float(x0[0]), float(y0[0]), ctx.s_front0)
        ctx.road.curvature(np.array([ctx.s_front0]))
        ctx.road.from_frenet(np.array([ctx.s_front0]), np.array([0.0]))

    def _solver(self, k: int) -> dict:
        """The NLP with ``k`` obstacle slots: built (or fetched from the per-process cache) on
        first use, then solved once, thrown away, so that IPOPT's plugin loading is not in a
        plan's latency: its seconds are ``setup_s``."""
        self.setup_s = 0.0
        if k in self._solvers:
            return self._solvers[k]
        t_build = time.perf_counter()
        key = (self.N, self.dt, self.n_discs, k, self.weights, self._ipopt_key)
        fresh = key not in _CACHE
        S = self._solvers[k] = _build_nlp(self.N, self.dt, self.n_discs, k, self.weights,
                                          self._ipopt_key)
        if fresh:
            obs = np.zeros((N_OBS, k))
            obs[0], obs[2], obs[4:6] = PARKED, 20.0, 1.0
            lbx, ubx = self._bounds(np.zeros(NX))
            S["solver"](x0=np.zeros(S["nw"]), p=self._params(20.0, np.zeros(self.N), obs),
                        lbx=lbx, ubx=ubx, lbg=S["lbg"], ubg=S["ubg"])
        self.setup_s = time.perf_counter() - t_build
        return S

    def _params(self, v: float, kappa: np.ndarray, obs: np.ndarray, lin=None) -> np.ndarray:
        """The NLP's parameter vector at speed v, curvatures and obstacle slots."""
        if lin is None:
            lin = _lin_parameters(self.ctx.vehicle, v, self.ctx.config.mu, self.dt)
        Ac, Ad, Bd, Ah, Bh = lin
        const = [0.0, self.c, self.L, self.W, self.R, self.a_max, self.lo, self.hi]
        return np.concatenate([[v], Ac.ravel(order="F"), Ad.ravel(order="F"), Bd,
                               Ah.ravel(order="F"), Bh, kappa, const, obs.ravel(order="F")])

    def _bounds(self, x_init: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Variable bounds: the measured state fixed, steering angle and rate limits."""
        lbx, ubx = self._lbx.copy(), self._ubx.copy()
        lbx[:NX], ubx[:NX] = x_init, x_init
        return lbx, ubx

    # ------------------------------------------------------------------ plan
    def plan(self, t: float, ego: EgoState, pose: EgoPose,
             obstacles: Sequence[Obstacle]) -> PeerPlan:
        """Solve the NLP from the measured state; the footprint-centre plan or infeasible."""
        if not hasattr(self, "_solvers"):
            raise PlanningError("nmpc: plan() before reset(ctx)")
        t0_wall = time.perf_counter()
        self._last_results = []
        ctx, cfg, N, dt = self.ctx, self.ctx.config, self.N, self.dt
        v = max(float(pose.v), V_MIN)
        pr = ctx.road.project(pose.x, pose.y, self._s_guess)
        self._s_guess = pr.s
        s_ref = pr.s
        dpsi = math.remainder(pose.psi - pr.psi_path, 2.0 * math.pi)
        x_init = np.array([0.0, pr.e, dpsi, pose.beta, pose.r, pose.delta])
        tau = np.arange(N + 1) * dt
        kappa = np.asarray(ctx.road.curvature(s_ref + v * (tau[:-1] + 0.5 * dt)), dtype=float)
        lin = _lin_parameters(ctx.vehicle, v, cfg.mu, dt)
        sel, n_relevant = self._relevant(ego, s_ref, pr.e, v, obstacles)
        n = len(sel)
        S = self._solver(n)
        t0_wall += self.setup_s  # a latency is the plan's, not the build's
        obs = np.zeros((N_OBS, n))
        for j, (o, s_c) in enumerate(sel):
            L, W = o.bbox
            obs[:, j] = (s_c, o.y, o.v_x, o.v_y, 0.5 * L, 0.5 * W, 0.0)
        lbx, ubx = self._bounds(x_init)
        relaxed = []
        if n:  # the measured state's clearance: never required to get closer than now
            w_now = np.zeros(S["nw"])
            w_now[:NX] = x_init
            d0 = np.asarray(S["sd0"](w_now, self._params(v, kappa, obs, lin)))
            d0 = d0.reshape(n, self.n_discs).min(axis=1)
            for j in range(n):
                obs[6, j] = cfg.y_safe
                if d0[j] - 0.005 < cfg.y_safe:
                    if d0[j] - 0.005 < -(self.R - 0.5 * self.W):
                        return self._fail(t0_wall, "the ego footprint is already at obstacle "
                                          f"{j} (disc clearance {d0[j]:.3f} m)")
                    obs[6, j] = d0[j] - 0.005
                    relaxed.append(j)
        p = self._params(v, kappa, obs, lin)
        ids = [o.id for o, _ in sel]
        tries = []
        warm = self._shifted(t, s_ref, v, x_init, n, ids)
        if warm is not None:
            tries.append((warm[2], warm[0], warm[1]))
        best = None
        for attempt in range(2):
            for side, w0, duals in tries:
                res = self._solve(S, w0, duals, p, lbx, ubx)
                res["side_guess"] = side
                if res["ok"] and (best is None or res["cost"] < best["cost"]):
                    best = res
            if best is not None or attempt == 1:
                break
            # cold: a guess on each side of the most imminent obstacle the road allows
            tries = [(side, self._guess(x_init, v, obs, side), None)
                     for side in self._sides(obs, n)]
        total_iter = sum(r["iterations"] for r in self._last_results)
        if best is None:
            self._prev = None
            tried = ", ".join(f"{r['side_guess']}: {r['status']} (violation {r['violation']:.2g})"
                              for r in self._last_results)
            return self._fail(t0_wall, f"IPOPT found no feasible solution ({tried})",
                              total_iter)
        self._prev = {"t": t, "s_ref": s_ref, "v": v, "w": best["w"], "lam_g": best["lam_g"],
                      "lam_x": best["lam_x"], "n": n, "ids": ids, "side": best["side_guess"]}
        pts = np.asarray(S["pts"](best["w"], p))  # (s_P deficit, e_P, chi) at the nodes
        s_p = s_ref + pts[0] + v * tau
        x, y = ctx.road.from_frenet(s_p, pts[1])
        side = self._side_of(pts, tau, v, obs, n)
        info = {"iterations": best["iterations"], "status": best["status"],
                "cost": best["cost"], "side": side, "solves": len(self._last_results),
                "iterations_total": total_iter,
                "solve_time_s": time.perf_counter() - t0_wall,
                "warm": best["side_guess"] == "warm", "obstacles": n,
                "dropped_obstacles": n_relevant - n,
                "relaxed_clearance": relaxed}
        return PeerPlan(True, tau.copy(), np.asarray(x), np.asarray(y), np.full(N + 1, v),
                        info=info)

    # ------------------------------------------------------------------ helpers
    def _fail(self, t0_wall: float, msg: str, iterations: int = 0) -> PeerPlan:
        return PeerPlan(False, message=f"nmpc: {msg}",
                        info={"iterations": iterations, "status": "infeasible", "cost": None,
                              "side": None, "solve_time_s": time.perf_counter() - t0_wall})

    def _relevant(self, ego: EgoState, s_ref: float, e0: float, v: float,
                  obstacles: Sequence[Obstacle]) -> tuple[list[tuple[Obstacle, float]], int]:
        """Obstacles whose station range meets the ego's within the horizon, and their count.

        Those that block the straight-ahead path come first (the first one decides the side of
        the cold guesses), each group soonest first; at most ``max_obstacles`` are kept.
        """
        T = self.N * self.dt
        tau = np.linspace(0.0, T, 4 * self.N + 1)
        s_c_front = self.ctx.s_front0 + ego.s  # absolute station of the ego front bumper
        clr = self.ctx.config.y_safe
        reach = self.R + clr + 0.05 * v * T + 1.0
        ego_c = self.c + v * tau  # ego footprint centre station (relative), constant speed
        found = []
        for o in obstacles:
            L, W = o.bbox
            s_c = s_c_front + o.s + 0.5 * L - s_ref  # relative to the CoG station now
            gap = np.abs(s_c + o.v_x * tau - ego_c) - 0.5 * (L + self.L)
            hit = np.flatnonzero(gap <= reach)
            if hit.size:
                lat = np.abs(o.y + o.v_y * tau[hit] - e0) - 0.5 * W - self.R - clr
                blocking = bool(np.any(lat < 0.0))
                found.append((not blocking, tau[hit[0]], float(np.min(gap)), o, s_c))
        found.sort(key=lambda f: f[:3])
        return [(f[3], f[4]) for f in found[: self.max_obstacles]], len(found)

    def _sides(self, obs: np.ndarray, n: int) -> list[str]:
        """The sides of the first obstacle the road leaves room on (both when unsure)."""
        if n == 0:
            return ["lane"]
        need = obs[5, 0] + self.R + obs[6, 0] + 0.5 * self.W
        sides = [side for side, room in (("left", self.hi - (obs[1, 0] + need)),
                                         ("right", (obs[1, 0] - need) - self.lo)) if room >= 0]
        return sides or ["left", "right"]

    def _guess(self, x_init: np.ndarray, v: float, obs: np.ndarray, side: str) -> np.ndarray:
        """A cold primal guess: the lateral offset that passes the first obstacle on ``side``."""
        N, dt = self.N, self.dt
        tau = np.arange(N + 1) * dt
        e = np.zeros(N + 1)
        if side in ("left", "right"):
            so, eo, vx, vy, hx, hy, clr = obs[:, 0]
            sgn = 1.0 if side == "left" else -1.0
            edge = eo + vy * tau + sgn * (hy + self.R + clr + 0.2)
            half = self.W / 2
            target = (np.maximum(edge, 0.0) if sgn > 0 else np.minimum(edge, 0.0))
            target = np.clip(target, self.lo + half + 0.05, self.hi - half - 0.05)
            rel = np.abs(so + vx * tau - (self.c + v * tau)) - hx - 0.5 * self.L
            near = rel <= self.R + clr + 1.0 * v * 0.5
            e = np.where(near, target, 0.0)
        # smooth (1-s moving average), start from the measured offset
        k = max(1, int(round(0.5 / dt)))
        pad = np.concatenate([np.full(k, e[0]), e, np.full(k, e[-1])])
        e = np.convolve(pad, np.ones(2 * k + 1) / (2 * k + 1), mode="valid")
        blend = np.clip(tau / 1.0, 0.0, 1.0)
        e = (1.0 - blend) * x_init[1] + blend * e
        dpsi = np.gradient(e, dt) / v
        r = np.gradient(dpsi, dt)
        X = np.zeros((NX, N + 1))
        X[1], X[2], X[4] = e, dpsi, r
        X[5] = np.clip(self.ctx.vehicle.wheelbase * r / v, -0.5, 0.5)
        X[:, 0] = x_init
        U = np.clip(np.gradient(X[5], dt)[:-1], -self.ctx.vehicle.max_steer_rate,
                    self.ctx.vehicle.max_steer_rate)
        return np.concatenate([X.ravel(order="F"), U])

    def _shifted(self, t: float, s_ref: float, v: float, x_init: np.ndarray, n: int, ids):
        """The previous solution shifted by the elapsed time (primal, and duals if aligned)."""
        prev = self._prev
        if prev is None:
            return None
        N, dt = self.N, self.dt
        shift = t - prev["t"]
        if not 0.0 <= shift < N * dt:
            return None
        m = int(round(shift / dt))
        Xp = prev["w"][: NX * (N + 1)].reshape((N + 1, NX)).T
        Up = prev["w"][NX * (N + 1):]
        tau = np.arange(N + 1) * dt
        tq = np.minimum(tau + shift, N * dt)
        X = np.vstack([np.interp(tq, tau, Xp[i]) for i in range(NX)])
        # the station deficit against the new reference and the new speed
        X[0] = prev["s_ref"] + X[0] + prev["v"] * (tau + shift) - s_ref - v * tau
        X[:, 0] = x_init
        iu = np.minimum(np.arange(N) + m, N - 1)
        U = Up[iu]
        w0 = np.concatenate([X.ravel(order="F"), U])
        duals = None
        if self.warm_duals and prev["n"] == n and prev["ids"] == ids:
            lam_g = prev["lam_g"]
            blk = self._solvers[n]["block"]
            G = lam_g.reshape(N, blk)
            G = np.vstack([G[m:], np.zeros((min(m, N), blk))])
            lx = prev["lam_x"]
            LX = lx[: NX * (N + 1)].reshape(N + 1, NX)
            LX = np.vstack([LX[m:], np.zeros((min(m, N + 1), NX))])
            LU = np.concatenate([lx[NX * (N + 1) + m:], np.zeros(min(m, N))])
            duals = (G.ravel(), np.concatenate([LX.ravel(), LU]))
        return w0, duals, "warm"

    def _solve(self, S, w0, duals, p, lbx, ubx) -> dict:
        """One IPOPT solve; feasibility re-checked at the returned point."""
        w0 = np.clip(w0, lbx, ubx)
        args = {"x0": w0, "p": p, "lbx": lbx, "ubx": ubx, "lbg": S["lbg"], "ubg": S["ubg"]}
        if duals is not None:
            args["lam_g0"], args["lam_x0"] = duals
        solver = S["solver"]
        sol = solver(**args)
        st = solver.stats()
        w = np.asarray(sol["x"]).ravel()
        gv = np.asarray(S["g"](w, p)).ravel()
        viol = max(float(np.max(S["lbg"] - gv, initial=0.0)),
                   float(np.max(gv - S["ubg"], initial=0.0)))
        ok = st["return_status"] in SUCCESS and viol <= VIOL_TOL and np.all(np.isfinite(w))
        res = {"ok": bool(ok), "w": w, "lam_g": np.asarray(sol["lam_g"]).ravel(),
               "lam_x": np.asarray(sol["lam_x"]).ravel(), "cost": float(sol["f"]),
               "iterations": int(st["iter_count"]), "status": st["return_status"],
               "violation": viol}
        self._last_results.append(res)
        return res

    def _side_of(self, pts: np.ndarray, tau: np.ndarray, v: float, obs: np.ndarray,
                 n: int) -> str:
        """Which side the plan passes the first obstacle on ('none' if it never overlaps)."""
        if n == 0:
            return "none"
        so, eo, vx, vy, hx = obs[:5, 0]
        s_p = pts[0] + v * tau
        rel = np.abs(s_p - (so + vx * tau)) - hx - 0.5 * self.L
        over = rel <= 0.0
        if not np.any(over):
            return "none"
        de = pts[1][over] - (eo + vy * tau[over])
        return "left" if np.mean(de) > 0.0 else "right"
