"""The evasive path planner (paper section III): collision areas, closed-form manoeuvres,
Algorithm 1, braking verdicts and re-planning.

``plan(ego, road, obstacles, config)`` returns ``Avoid(side, maneuver, path)``,
``Brake(reason, impact_speed_mps)`` or ``NoThreat(reason)``, each with ``ttc_s``,
``last_point_to_brake_m`` and ``last_point_to_steer_m``. Nothing is integrated numerically: a
path is a table of segments ``rho - kappa = a sin(w tau) + b cos(w tau) + c`` whose psi(t) and
y(t) are closed form (docs/paper.md). Inputs are validated (``PlanningError`` names the field);
an unavoidable obstacle is a ``Brake``, never an error.

Frame. Road (Frenet) coordinates: s along the road, y lateral (left +), headings relative to
the road, small-angle kinematics of eq. (16) on a road of constant curvature kappa
(psi' = v (rho - kappa), y' = v psi), constant ego speed. The ego footprint is a rectangle
centred on the path (y(t) is its centre line, heading psi(t)) with its front bumper at station
``ego.s + v t``. ``Obstacle.s`` is the gap from the ego front bumper to the rear of the
obstacle's road-aligned bounding box (its heading folded in, section III-A); obstacles move at
constant road-frame velocity (v_x, v_y).

What a candidate must satisfy (Algorithm 1's "collision free"): its manoeuvre part stays
between the road limits y_lim (edge -/+ W_ego/2 -/+ ``edge_margin``; corners may pass the edge
by (L/2)|sin psi| while still turning), and the oriented ego footprint along the path never
overlaps any collision polygon: the obstacle's box grown by ``y_safe`` on every side (an
octagon circumscribing the disc-grown box) swept over the time window in which the two can
overlap longitudinally -- eq. (12)-(14) with the window widened by the ego's rotated extent.
The test is sound in continuous time (station intervals carry an inflation bounding the motion
between stations), so every accepted path clears every obstacle by at least ``y_safe`` in the
Euclidean distance of the independent check (``independent_check``); the test's own
conservatism is at most ``station_tol`` = 1 cm. A centre-point test would ignore the heading the
manoeuvre builds up; the footprint test credits it.

Defaults (``PlannerConfig``) and why:
- ``accel_margin = 0.94``: rho_max = 0.94 mu g / v^2; at mu 0.9 the planned peak is 0.85 g, the
  peak lateral acceleration of the paper's scenario 1 ("the full grip potential").
- ``y_safe = 0.3`` m (paper's scenarios).
- ``y_step = 0.2`` m, ``T_step = 0.2`` s, ``n_max = 50`` per side: the shift is refined to
  about the tracking error of the controller (12-30 cm), the period in steps of 16 % of a
  1.25-s T_min; 50 candidates per side cover a 10-m shift reduction, and bound the latency
  (about 1 us per candidate) so that a full plan stays well inside a 10-ms control cycle.
  Algorithm 1 is linear (the paper's); ``search="bisect"`` finds the end of the collision-free
  prefix by bisection: the same answer whenever the test is monotone along the candidate
  sequence (tested), much faster, but not guaranteed equal when it is not (e.g. a second
  obstacle that blocks only intermediate shifts).
- ``policy = "steer-first"`` (the paper's scenarios); ``"brake-first"`` brakes when slowing to
  the obstacle's speed (a full stop for a static one) keeps ``y_safe`` of the gap.
- ``side_hysteresis = 1``: a re-plan keeps the committed side unless that side has become
  infeasible (a swerve that reverses mid-way is the harder manoeuvre); below 1, it may also
  switch when the other side's peak curvature is lower by more than that fraction.
- ``edge_margin = 0``; ``station_tol = 0.01`` m.
- ``rho_rate_max = inf`` (the paper): the largest curvature rate [1/(m s)] a manoeuvre may
  ask for, what the steering rate limit allows through the controller
  (:func:`swerve.control.design.steering.curvature_rate_limit`, which ``swerve run`` uses).
  A finite bound lengthens the quickest manoeuvre beyond ``T_min`` until its rate fits, and
  every candidate of Algorithm 1 must keep it.
- ``rho_lock = inf``: a cap on rho_max from the steering lock (``swerve run`` uses
  :func:`swerve.control.design.steering.curvature_lock_limit`, 80 % of the lock at the
  design's speed): below about 20 km/h mu g / v^2 asks for more than the wheels can turn.
- Speed floor: below ``kernels.V_STEER_MIN`` = 5 km/h no swerve is planned; the verdict is
  ``Brake`` (the car stops within decimetres, and eq. 1's slip dynamics divide by v).
- ``latency_s = 0``: how long after the planning instant a plan takes effect (``swerve run``'s
  ``[planner] latency_ms``): the manoeuvre starts ``t_start = T_r + latency_s`` after it, so
  the last point to steer holds the latency, and braking predictions add it to the brake's
  own delay.
- ``lateral_horizon_s = 4``: how far ahead a road user's tracked lateral speed is believed
  when deciding whether it is a threat: one outside the ego car's corridor (its width, the
  ego's and y_safe) is a threat only if its constant-velocity prediction enters the corridor
  within the horizon (and overlaps the ego car there), for such a prediction holds for a few
  seconds: extrapolated over ten, a car drifting 0.13 m/s inside the next lane - lane-keeping
  jitter in recorded traffic - would enter the ego lane and call for an emergency brake. One
  already in the corridor is a threat however far ahead. The collision polygons every
  candidate must clear keep the whole constant-velocity prediction; :class:`Replanner`
  re-checks a NoThreat as time goes by.
Ties between the sides go left.

Every road user counts: obstacles ahead, alongside and behind, in every lane, each with its
constant-velocity prediction. Those slower than the ego car and on its current path are the
threats (collision areas, eq. 12-14); every one of them, a car alongside in the target lane or
a faster one coming from behind, gets a collision polygon over the time it can overlap the ego
car longitudinally (the ego car holds the target offset after the manoeuvre), so a side whose
corridor is occupied, or will be reached while the ego car is in it, has no collision-free
candidate; with no side free the verdict is ``Brake``. An obstacle behind the ego car that is
not faster cannot meet it and is ignored.

Beyond the paper: several obstacles (every collision area must be cleared), non-zero initial
heading and
curvature (first quarter wave rho0 -> rho1), constant road curvature (asymmetric limits ->
case 2), re-planning (:class:`Replanner`). Not covered: obstacles that change velocity
(re-planning handles the change when it is tracked).
"""

from swerve.planning.check import PlannedClearance, independent_check
from swerve.planning.maneuver import solve_maneuver
from swerve.planning.planner import plan
from swerve.planning.replan import Replanner
from swerve.planning.types import (
    CollisionArea,
    EgoState,
    Maneuver,
    Obstacle,
    ObstacleTrack,
    PlannedPath,
    PlannerConfig,
    RoadLimits,
)
from swerve.planning.verdict import Avoid, Brake, NoThreat, Verdict

__all__ = [
    "Avoid", "Brake", "CollisionArea", "EgoState", "Maneuver", "NoThreat", "Obstacle",
    "ObstacleTrack", "PlannedClearance", "PlannedPath", "PlannerConfig", "Replanner",
    "RoadLimits", "Verdict", "independent_check", "plan", "solve_maneuver",
]
