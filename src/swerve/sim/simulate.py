"""The fixed-step closed-loop simulator: plant at its own step, controller at a fixed rate."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit

from swerve.control.base import Controller, Measurement
from swerve.errors import ParameterError, PlantError, check_range
from swerve.road.kernels import project_index
from swerve.road.path import ReferencePath
from swerve.sim.result import FIELDS, SimResult
from swerve.vehicle import plant as P
from swerve.vehicle.linear import steady_steer


@dataclass(frozen=True)
class SensorModel:
    """Measurement errors: constant yaw-rate bias and white noise (std) on r, e_cg and dpsi."""

    yaw_rate_bias: float = 0.0  # [rad/s]
    yaw_rate_noise: float = 0.0  # [rad/s]
    lateral_noise: float = 0.0  # [m]
    heading_noise: float = 0.0  # [rad]
    seed: int = 0

    def __post_init__(self) -> None:
        check_range("sensor.yaw_rate_bias", self.yaw_rate_bias, -1.0, 1.0)
        for f in ("yaw_rate_noise", "lateral_noise", "heading_noise"):
            check_range(f"sensor.{f}", getattr(self, f), 0.0, 10.0)


StepHook = Callable[[float, np.ndarray, Measurement], float]
"""``hook(t, plant_out, measurement) -> decel_cmd``: called every control step before the
controller (the planner's supervisor uses it to re-plan and to brake)."""


def simulate(
    plant: P.Plant,
    controller: Controller,
    path,
    duration: float,
    v0: float,
    *,
    dt_control: float = 0.01,
    lateral_offset: float = 0.0,
    heading_offset: float = 0.0,
    sensor: SensorModel | None = None,
    decel: Callable[[float], float] | None = None,
    hook: StepHook | None = None,
    stop_at_standstill: bool = True,
    hook_path: bool | None = None,
    until: Callable[[float, np.ndarray, Measurement], str | None] | None = None,
    settle: float = 0.0,
    prime_steer: float | None = None,
    settle_curvature: float | None = None,
    quiet=None,
) -> SimResult:
    """Run the closed loop for ``duration`` s from the start of ``path`` at speed ``v0``.

    The plant is integrated at its own step (1 kHz by default) with the steering command held
    for each control interval ``dt_control`` (100 Hz by default). ``decel(t)`` is a commanded
    deceleration profile [m/s^2]; ``hook`` may replace it (see :data:`StepHook`). The run ends
    early at standstill when ``stop_at_standstill``. With ``hook_path`` the hook may switch the
    controller to a new reference path (``controller.set_path``): the simulator then measures
    against the controller's current path. ``until(t, plant_out, measurement)`` may end the run
    early at a control step by returning the reason (the result's ``message``).
    Long because the control loop keeps every hot local in one frame: a helper call per
    step would cost more than the CPC's own step.

    ``settle`` > 0 on a path that starts curved: the run starts in steady cornering. The same
    closed loop first runs ``settle`` s, unlogged, on the arc of the path's initial curvature
    that ends tangent at its start (:func:`lead_in_arc`), the controller primed with the
    linear model's steady steering (``prime_steer``, :meth:`Controller.prime`); the offsets
    are then applied to the settled car, and the controller follows ``path`` with its states.
    ``settle_curvature``: the arc's curvature [1/m] (None: the path's at its start; a recorded
    road's is averaged, or a lanelet joint's kink at the start would be cornered on).
    ``quiet``: runs the steps where the hook only watches, compiled, the same arithmetic
    (:class:`swerve.sim.quiet.QuietLoop`; None: every step here).
    """
    duration = check_range("duration", duration, 0.0, 3600.0, lo_open=True, unit="s")
    v0 = check_range("v0", v0, 0.0, 100.0, unit="m/s")
    dt_control = check_range("dt_control", dt_control, 0.0, 1.0, lo_open=True, unit="s")
    ratio = dt_control / plant.dt
    if abs(ratio - round(ratio)) > 1e-6:
        raise ParameterError(
            f"dt_control ({dt_control:g} s) must be a whole multiple of the plant step "
            f"({plant.dt:g} s)"
        )
    sensor = sensor or SensorModel()
    n = int(round(duration / dt_control))
    noise = _noise(sensor, n)
    settle = check_range("settle", settle, 0.0, 600.0, unit="s")
    k0 = float(path.kappa[0]) if settle_curvature is None else check_range(
        "settle_curvature", settle_curvature, -1.0, 1.0, unit="1/m")
    _start(plant, controller, path, v0, settle, dt_control, sensor, lateral_offset,
           heading_offset, prime_steer, k0)
    L = np.zeros((n + 1, len(FIELDS)))
    pa = (path.s, path.x, path.y, path.psi, path.kappa)
    m = Measurement()
    out = plant.out
    i_seg = 0  # the car starts at the path's start: projections follow it from there (not
    # a global search, which on a path that comes back on itself may pick a later lap)
    bias = sensor.yaw_rate_bias
    last = n
    failure = None
    stopped = None
    step = controller.step
    advance = plant.advance
    delta_cmd = 0.0
    nr = noise[:, 0].tolist()
    ne = noise[:, 1].tolist()
    npsi = noise[:, 2].tolist()
    k = -1
    while k < n:
        k += 1
        if quiet is not None and k < n:  # the quiet stretch from k, compiled (if any)
            k1, i1, dc = quiet(k, n, dt_control, path, i_seg, L, stop_at_standstill, noise,
                               bias)
            if k1 > k:  # steps k..k1-1 are done: step k1 (the last: n) is run here
                k, i_seg, delta_cmd = k1, i1, dc
        t = k * dt_control
        # one compiled call projects, logs the row and hands back plain Python floats (numpy
        # scalars would make every operation of the controller step several times slower)
        (i_seg, s_p, e, dpsi, kappa, m.x, m.y, m.psi, m.v, m.v_y, r, m.delta,
         m.a_y) = _sense_log(out, *pa, i_seg, L, k, t)
        m.t = t
        m.r = r + bias + nr[k]
        m.s = s_p
        m.e_cg = e + ne[k]
        m.dpsi = dpsi + npsi[k]
        m.kappa = kappa
        decel_cmd = decel(t) if decel is not None else 0.0
        if hook is not None:
            decel_cmd = hook(t, out, m)
            if hook_path is not None and controller.path is not path:
                # the reference was switched: measure against the new one from this step on
                path = controller.path
                pa = (path.s, path.x, path.y, path.psi, path.kappa)
                i_seg, s_p, e, dpsi, kappa = _sense_log(out, *pa, -1, L, k, t)[:5]
                m.s = s_p
                m.e_cg = e + ne[k]
                m.dpsi = dpsi + npsi[k]
                m.kappa = kappa
        if k < n:
            delta_cmd = step(m)
        L[k, _C_DC] = delta_cmd
        L[k, _C_RR] = controller.r_ref
        L[k, _C_KR] = controller.kappa_ref
        if k == n:
            break
        if stop_at_standstill and out[3] <= 0.0 and decel_cmd > 0.0:
            last = k
            break
        if until is not None:
            reason = until(t, out, m)
            if reason:
                last, stopped = k, reason
                break
        try:
            advance(delta_cmd, dt_control, decel_cmd)
        except PlantError as exc:  # the plant left its range: the run ends here, and says so
            last, failure = k, str(exc)
            break
    return _result(L, last, n, failure, stopped, controller, plant)


def _noise(sensor: SensorModel, n: int) -> np.ndarray:
    """(n + 1, 3) sensor noise samples: yaw rate, lateral position, heading (0 where off),
    drawn in that order from the sensor's seed."""
    rng = np.random.default_rng(sensor.seed)
    nz_r = rng.normal(0.0, sensor.yaw_rate_noise, n + 1) if sensor.yaw_rate_noise else None
    nz_e = rng.normal(0.0, sensor.lateral_noise, n + 1) if sensor.lateral_noise else None
    nz_p = rng.normal(0.0, sensor.heading_noise, n + 1) if sensor.heading_noise else None
    noise = np.zeros((n + 1, 3))
    for j, nz in enumerate((nz_r, nz_e, nz_p)):
        if nz is not None:
            noise[:, j] = nz
    return noise


def _start(plant, controller, path, v0, settle, dt_control, sensor, lateral_offset,
           heading_offset, prime_steer, k0: float) -> None:
    """Put the car at the path's start with its offsets, the controller on the path (settled
    in steady cornering of curvature k0 first when ``settle`` > 0 and k0 != 0)."""
    if settle > 0.0 and k0 != 0.0:
        # steady cornering at t = 0: the same closed loop, run first on the arc of the path's
        # initial curvature that ends where the path starts (tangent), unlogged; the plant and
        # the controller keep every state, and the controller then follows the path
        simulate(plant, controller, lead_in_arc(path, v0 * settle, LEAD_OUT_M, k0), settle, v0,
                 dt_control=dt_control, sensor=sensor, stop_at_standstill=False,
                 prime_steer=steady_steer(plant.vehicle, v0, plant.mu, k0))
        # exactly the run's start position (the settled car is there within its residual
        # error); the heading offset is then the CoG course's: the body keeps its settled
        # attitude to the path (the side slip of steady cornering), or the car would start
        # with a course error of beta (4 mrad at 90 km/h on 250 m: 6 cm of transient)
        x0, y0, psi0 = path.pose_at(0.0)
        attitude = math.remainder(float(plant.out[P.PSI]) - psi0, 2.0 * math.pi)
        plant.place(x0 - lateral_offset * math.sin(psi0), y0 + lateral_offset * math.cos(psi0),
                    psi0 + attitude + heading_offset)
        plant.t = 0.0  # the run's clock starts now (the plant's messages give its times)
        controller.set_path(path)
    else:
        x0, y0, psi0 = path.pose_at(0.0)
        plant.reset(x0 - lateral_offset * math.sin(psi0), y0 + lateral_offset * math.cos(psi0),
                    psi0 + heading_offset, v0)
        controller.reset(path, v0)
        if prime_steer is not None:
            controller.prime(prime_steer)


def _result(L, last: int, n: int, failure, stopped, controller, plant) -> SimResult:
    """The logged rows up to ``last`` as a SimResult (a plant failure ends it unsuccessfully)."""
    arrays = {name: L[: last + 1, j].copy() for j, name in enumerate(FIELDS)}
    if failure is not None:
        return SimResult(arrays=arrays, controller=controller.name, plant=plant.name,
                         success=False, message=failure)
    if stopped is None:
        stopped = "completed" if last == n else "standstill"
    return SimResult(arrays=arrays, controller=controller.name, plant=plant.name,
                     success=True, message=stopped)


LEAD_OUT_M = 300.0
"""How far [m] the settling arc goes on past the path's start: the preview (v T_r ahead) reads
the arc's curvature there, never a curvature step at its end."""


def lead_in_arc(path, before: float, after: float = 0.0, k0: float | None = None):
    """The arc of ``path``'s initial curvature (or ``k0``) from ``before`` [m] ahead of its
    start to ``after`` [m] past it, tangent to the path at its start (station ``before`` of the
    arc): where a car in steady cornering comes from."""
    k0 = float(path.kappa[0]) if k0 is None else float(k0)
    total = before + after
    unit = ReferencePath.from_curvature([0.0, total], [k0, k0], ds=0.1)
    xe, ye, pe = unit.pose_at(before)
    x0, y0, psi0 = path.pose_at(0.0)
    rot = psi0 - pe
    c, s = math.cos(rot), math.sin(rot)
    return ReferencePath.from_curvature([0.0, total], [k0, k0], x0=x0 - (c * xe - s * ye),
                               y0=y0 - (s * xe + c * ye), psi0=rot, ds=0.1)


_COLS = {name: j for j, name in enumerate(FIELDS)}
_C_DC, _C_RR, _C_KR = _COLS["delta_cmd"], _COLS["r_ref"], _COLS["kappa_ref"]
(_C_T, _C_X, _C_Y, _C_PSI, _C_V, _C_BETA, _C_R, _C_D, _C_DR, _C_LIM, _C_S, _C_E, _C_DP, _C_AX,
 _C_AY, _C_K) = (_COLS[c] for c in ("t", "x", "y", "psi", "v", "beta", "r", "delta", "delta_rate",
                                    "steer_limited", "s", "e_cg", "dpsi", "a_x", "a_y", "kappa"))


@njit(cache=True)
def _sense_log(out, ps, px, py, ppsi, pk, i_seg, L, k, t):
    """Project the CoG on the path and log the plant's row k; returns the path-relative state
    and the plant's (x, y, psi, v_x, v_y, r, delta, a_y)."""
    i_seg, s_p, e, psi_p, kappa = project_index(ps, px, py, ppsi, pk, out[0], out[1], i_seg)
    dpsi = out[2] - psi_p
    dpsi -= 2.0 * math.pi * math.floor((dpsi + math.pi) / (2.0 * math.pi))
    vx = out[3]
    L[k, _C_T] = t
    L[k, _C_X] = out[0]
    L[k, _C_Y] = out[1]
    L[k, _C_PSI] = out[2]
    L[k, _C_V] = vx
    L[k, _C_BETA] = math.atan2(out[4], vx) if vx > 0.1 else 0.0
    L[k, _C_R] = out[5]
    L[k, _C_D] = out[6]
    L[k, _C_DR] = out[11]
    L[k, _C_LIM] = out[10]
    L[k, _C_S] = s_p
    L[k, _C_E] = e
    L[k, _C_DP] = dpsi
    L[k, _C_AX] = out[8]
    L[k, _C_AY] = out[9]
    L[k, _C_K] = kappa
    return (i_seg, s_p, e, dpsi, kappa, out[0], out[1], out[2], vx, out[4], out[5], out[6],
            out[9])
