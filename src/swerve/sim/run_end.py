"""What ends a closed-loop run before its duration (:class:`RunEnd`)."""

from __future__ import annotations

import math

from swerve.planning.obstacles import road_box

STANDSTILL_MPS = 0.05
"""Below this speed [m/s] under braking the ego car is at a standstill."""
_NONE = (None, None, None)
HALF_PI = 0.5 * math.pi
PASS_SETTLE_S = 2.0
"""A sweep point (``Case.stop_when_passed``) ends this long [s] after the ego car got past."""


class RunEnd:
    """What ends a run before its duration: the car spun (its body or course across its path:
    ``lost_control``), the front bumper at the end of the mapped road, the end of the
    recording, a standstill with nothing closing on the ego car in its lane, or (a sweep
    point) the ego car past its obstacle; the reason, or None to go on."""

    def __init__(self, case, vehicle, sup) -> None:
        self.case, self.vehicle, self.sup = case, vehicle, sup
        self.t_passed = None
        self._s = None
        self._passing = (None if case.stop_when_passed is None else
                         next(tr for tr in case.tracks if tr.id == case.stop_when_passed))

    def __call__(self, t: float, out, m) -> str | None:
        case, veh = self.case, self.vehicle
        if not abs(m.dpsi) < HALF_PI or getattr(self.sup, "lost_control_at", None) is not None:
            return "lost_control"  # the car spun: it faces across its path
        if case.end_at_map or case.stop_when_passed is not None:
            x, y, s = getattr(self.sup, "cog_at", _NONE)
            if x == out[0] and y == out[1]:  # the planning layer projected it this step
                self._s = s
            else:
                self._s = case.road.project(out[0], out[1], self._s).s
            s_front = self._s + veh.cog_to_front  # road station of the front bumper
            if case.end_at_map and s_front >= case.map_end:
                return "map_end"
        if case.end_at_map and t >= case.recording_end - 1e-9:
            return "recording_end"
        if self._passing is not None:
            tr = self._passing
            s_c, _, yaw = tr.footprint_at(t)
            front = s_c + 0.5 * float(road_box(tr.length, tr.width, yaw)[0])
            if self.t_passed is None and s_front - veh.length - case.s_front0 > front:
                self.t_passed = t
            if self.t_passed is not None and t >= self.t_passed + PASS_SETTLE_S:
                return "passed"
        if getattr(self.sup, "braking", False) and float(out[3]) <= STANDSTILL_MPS:
            if not self._closing(t, out):
                return "standstill"
        return None

    def _closing(self, t: float, out) -> bool:
        """Whether a road user on the map is in the ego car's lane band and closing on it."""
        veh, case = self.vehicle, self.case
        pr = case.road.project(out[0], out[1], self._s)
        s_ego, y_ego = pr.s - case.s_front0 + veh.cog_to_centre, pr.e
        for tr in case.tracks:
            if not tr.exists_at(t):
                continue
            s_c, y, vx, vy = tr.state(t)
            if abs(y - y_ego) > 0.5 * (tr.width + veh.width) + 0.5:
                continue  # another lane
            if (s_c - s_ego) * vx < 0.0 and abs(vx) > STANDSTILL_MPS:
                return True
        return False


__all__ = ["PASS_SETTLE_S", "STANDSTILL_MPS", "RunEnd"]
