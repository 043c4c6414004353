"""The design of the ``lqr-preview`` tracker (swerve run's default): the LQ preview law,
speed-scheduled, with a dead-time allowance.

The paper's CPC (:mod:`swerve.control.design.cpc_design`) builds its steering through the yaw
loop's lag: on the paper's limit manoeuvre it leaves 0.18 m of error, on the wide bend at
85 km/h 0.27 m, and on the double lane change more than the look-ahead baseline. The LQ preview
law (Tomizuka 1976; :mod:`swerve.control.baselines.lqr`) on the same single-track error model
(eq. 4) with the same actuator (eq. 5, its dead time as input-delay states) meets the paper's
claims on the design's own car, but designed for that car exactly it spins a car whose actuator
answers 30 ms later. Designed for the actuator's dead time plus ``DEAD_TIME_ALLOWANCE_S`` it
still meets them and is more robust than the CPC up to 30 ms of extra dead time, on a road of
less grip and on softer tyres (:mod:`swerve.control.trackers` has the numbers).

Its design, beside the CPC design it is made with (same vehicle, actuator, speed, friction):

- the gains ``u = -K(v) x + sum_i h_i(v) rho(s + i v dt)`` at each speed of a schedule
  ``SCHEDULE_RATIOS`` x the design speed (the car brakes through it; the run-time tracker
  interpolates linearly, the CPC's eq. (11) schedule is the analogue), designed on the car with
  the slower actuator (:meth:`LQRDesign.controller_model`), which is also the model the law
  keeps its past commands and its estimate of the steering rate with;
- the closed loop's response to the planned curvature, exact on the discrete model of that law
  flying a car (:class:`CarLoop`, :class:`LQRLoops`): the tracking error ``e_cg / rho`` and
  the body's yaw error ``dpsi / rho`` at z = e^{j w dt}, on the design's car (its own
  actuator) or another (the error-aware margin's tyre envelope);
- its valid bandwidth f_bw the same way as the CPC's (eq. 9), on the design's car: the highest
  frequency up to which the car's own lateral displacement follows the curvature within
  ``specs.preview_error`` of the ideal v^2 / s^2 (here with the whole loop, for there is no yaw
  loop to cut out), and T_min = 1 / f_bw, the planner's quickest sinusoid.

The planner's preview time ``T_r`` (the straight prefix before a manoeuvre starts) stays the
CPC design's: the LQ law reads its whole window ahead, so what it does before the manoeuvre's
start is in the response (the prediction starts from rest at the planning instant).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from swerve.control.baselines._common import V_FLOOR, DelayedModel, delayed_model, estimator_row
from swerve.control.baselines.lqr import lq_preview_gains, lq_weights
from swerve.control.design.frequency import GRID_HZ, GRID_W, first_crossing
from swerve.control.design.loops import hz
from swerve.errors import DesignError
from swerve.vehicle.actuator import ActuatorParams

NAME = "lqr-preview"
"""The tracker's name (``[controller] name``, ``swerve run --controller``)."""
WEIGHTS = {"q_e": 1.0, "q_psi": 10.0, "r_u": 1.0, "r_du": 100.0}
"""LQ weights (:func:`swerve.control.baselines.lqr.lq_weights`): q_e, q_psi, r_u offline-tuned
for the compact sedan (``swerve.control.baselines.tuning``, training cost 0.0065 m); the
command-rate weight r_du rolls the law off at high frequency: with the dead-time allowance and
r_du = 0 (or up to 30) the CommonRoad MB car, whose roll and wheel dynamics the design's
single-track model leaves out, rings at about 2.5 Hz after a quick lane shift at 130-160 km/h,
on the steering's 1 rad/s rate limit; at 100 its steering rate stays at 0.1-0.2 rad/s."""
PREVIEW_S = 1.2
"""Length [s] of the preview window."""
SCHEDULE_RATIOS = (0.04, 0.1, 0.2, 0.3, 0.45, 0.6, 0.75, 0.9, 1.0, 1.15)
"""Speeds of the gain schedule over the design speed (held beyond the ends)."""
DT = 0.01
"""Control step [s] the gains are designed for."""
DEAD_TIME_ALLOWANCE_S = 0.03
"""Dead time [s] the gains are designed for beyond the actuator's: the law is designed on a car
that answers this much later than the design's (:meth:`LQRDesign.controller_model`) and so
tolerates a car anywhere from no dead time to past that (measured in the tracker's docstring,
:mod:`swerve.control.trackers`); without it an actuator 30 ms slower than designed for spins
the car on ``paper-scenario-1``."""
STABILITY_RADIUS = 0.995
"""Spectral radius of the discrete closed loop (per 10 ms step) a car must stay within to be
covered by the margin: its slowest mode decays by at least 18 % a second."""


@dataclass(frozen=True, eq=False)
class LQRDesign:
    """The speed-scheduled LQ preview tracker designed beside a CPC design."""

    cpc: object  # the CPCDesign it is made with (vehicle, actuator, v, mu, specs, T_r)
    speeds: np.ndarray  # schedule speeds [m/s], increasing
    K: np.ndarray  # (n_speeds, n_states) feedback rows
    h: np.ndarray  # (n_speeds, n_preview + 1) preview gains
    f_bw: float  # valid bandwidth [Hz]
    T_min: float  # 1 / f_bw [s]
    weights: dict
    dt: float = DT
    name: str = NAME
    allowance_s: float = DEAD_TIME_ALLOWANCE_S

    vehicle = property(lambda self: self.cpc.vehicle)
    actuator = property(lambda self: self.cpc.actuator)
    v = property(lambda self: self.cpc.v)
    mu = property(lambda self: self.cpc.mu)
    specs = property(lambda self: self.cpc.specs)
    T_r = property(lambda self: self.cpc.T_r)

    def gains(self, v: float) -> tuple[np.ndarray, np.ndarray]:
        """(K, h) at speed v [m/s], linear in v between the schedule's speeds."""
        sp = self.speeds
        if v <= sp[0]:
            return self.K[0], self.h[0]
        if v >= sp[-1]:
            return self.K[-1], self.h[-1]
        i = int(np.searchsorted(sp, v)) - 1
        f = (v - sp[i]) / (sp[i + 1] - sp[i])
        return (1 - f) * self.K[i] + f * self.K[i + 1], (1 - f) * self.h[i] + f * self.h[i + 1]

    @property
    def design_actuator(self):
        """The actuator the gains are designed for: the design's with ``allowance_s`` more
        dead time."""
        a = self.actuator
        return ActuatorParams(a.natural_freq_hz, a.damping, a.delay_s + self.allowance_s)

    def controller_model(self, v: float | None = None) -> DelayedModel:
        """The model the law's gains are designed on and its run-time state is kept with (the
        design's car with :attr:`design_actuator`: its command memory, its estimate of the
        steering rate), at speed v (None: the design's)."""
        v = self.v if v is None else float(v)
        return delayed_model(self.vehicle, self.design_actuator, v, self.mu, self.dt)

    def loops(self, v: float | None = None, vehicle=None, actuator=None) -> LQRLoops:
        """The closed loop at speed v (None: the design's) with the gains at v, on ``vehicle``
        with ``actuator`` (None: the design's)."""
        if (v is None or v == self.v) and vehicle is None and actuator is None:
            return self._nominal
        v = self.v if v is None else float(v)
        K, h = self.gains(v)
        car = delayed_model(vehicle or self.vehicle, actuator or self.actuator, v, self.mu,
                            self.dt)
        return LQRLoops(CarLoop(self.controller_model(v), car), K, h)

    @functools.cached_property
    def _nominal(self) -> LQRLoops:
        """The loop at the design speed on the design's car (built once)."""
        K, h = self.gains(self.v)
        car = delayed_model(self.vehicle, self.actuator, self.v, self.mu, self.dt)
        return LQRLoops(CarLoop(self.controller_model(), car), K, h)

    def controller(self, dt: float = DT):
        """The run-time tracker (:class:`swerve.control.lqr.ScheduledLQRPreview`)."""
        if not math.isclose(dt, self.dt):
            raise DesignError(f"the LQ preview gains are for dt = {self.dt:g} s, not {dt:g} s")
        from swerve.control.lqr import ScheduledLQRPreview

        return ScheduledLQRPreview.from_design(self)

    def variants(self, v: float | None = None) -> list:
        """The cars the error-aware margin's envelope covers at speed v (None: the design's):
        the design's car and each corner of the tyre uncertainty
        (:func:`~swerve.control.design.tracking.stiffness_variants`) drawn toward it until
        the closed loop is stable with STABILITY_RADIUS (bisection on the share of the way to
        the corner, to 1 %). The LQ preview law is not stable on every corner the CPC is (a
        front axle 1.5 times stiffer than designed for at 25 m/s): beyond the cars returned
        here it promises nothing, as :meth:`robust_range` states."""
        from swerve.control.design.tracking import stiffness_variants

        v = self.v if v is None else float(v)
        key = round(v, 1)
        cache = self.__dict__.setdefault("_variants", {})
        if key not in cache:
            nom = self.vehicle
            out = [nom]
            for corner in stiffness_variants(nom)[1:]:
                def car(f, corner=corner):
                    return nom.with_(C_f=nom.C_f + f * (corner.C_f - nom.C_f),
                                     C_r=nom.C_r + f * (corner.C_r - nom.C_r))

                if self._stable(car(1.0), v):
                    out.append(corner)
                    continue
                lo, hi = 0.0, 1.0
                while hi - lo > 0.01:
                    mid = 0.5 * (lo + hi)
                    lo, hi = (mid, hi) if self._stable(car(mid), v) else (lo, mid)
                if lo > 0.0:
                    out.append(car(lo))
            cache[key] = out
        return cache[key]

    def _stable(self, vehicle, v: float) -> bool:
        ac = self.loops(v, vehicle).Ac
        return float(np.max(np.abs(np.linalg.eigvals(ac)))) <= STABILITY_RADIUS

    def robust_range(self, v: float | None = None) -> dict:
        """The axle cornering stiffness over static load [1/rad] the margin covers at speed v:
        the lowest and highest of :meth:`variants`, per axle."""
        fzf, fzr = self.vehicle.static_axle_loads
        cars = self.variants(v)
        return {"front_per_rad": [min(c.C_f for c in cars) / fzf, max(c.C_f for c in cars) / fzf],
                "rear_per_rad": [min(c.C_r for c in cars) / fzr, max(c.C_r for c in cars) / fzr]}

    def steer_rate_per_curvature_rate(self, t_end: float = 5.0) -> float:
        """Peak road-wheel rate [rad/s] per unit step in the planned curvature rate [1/(m s)]:
        the discrete closed loop at the design speed from rest at the planning instant, the
        ramp starting T_r later (what an eq. (15) quarter wave asks of a law that first sees
        the plan when it is made: the LQ law would start steering earlier than T_r, so it
        catches up; seen a whole window ahead, the bound missed that and the wheel met its
        rate limit at 50 km/h)."""
        if "_rate_peak" not in self.__dict__:
            lp = self.loops()
            m, dt = lp.model, self.dt
            n_h = len(lp.h)
            k0 = int(round(self.T_r / dt))
            n = k0 + int(round(t_end / dt))
            rho = np.maximum(np.arange(n + n_h + 1) - k0, 0) * dt  # unit rate from step k0
            x = np.zeros(m.n)
            peak = 0.0
            for k in range(n):
                u = float(lp.h @ rho[k:k + n_h] - lp.Kz @ x)
                x = m.Phi @ x + m.Gam * u + m.Ew * 0.5 * (rho[k] + rho[k + 1])
                peak = max(peak, abs(float(x[m.I_DDELTA])))
            self.__dict__["_rate_peak"] = peak  # frozen: cached beside the fields
        return self.__dict__["_rate_peak"]

    def to_dict(self) -> dict:
        """The ``tracker`` block of ``swerve design``'s JSON."""
        K0, h0 = self.gains(self.v)
        return {"name": self.name, "weights": dict(self.weights), "preview_s": PREVIEW_S,
                "dead_time_allowance_s": self.allowance_s,
                "designed_for_dead_time_s": self.design_actuator.delay_s,
                "schedule_speeds_mps": [float(x) for x in self.speeds],
                "valid_bandwidth_hz": self.f_bw, "T_min_s": self.T_min,
                "T_r_s": self.T_r, "K_at_design_speed": [float(k) for k in K0],
                "robust_stiffness_at_design_speed": self.robust_range(),
                "preview_gain_sum": float(np.sum(h0))}


class CarLoop:
    """The law (gains on ``ctrl``'s state, with its dead-time allowance; its steering-rate
    estimate from ``ctrl``'s actuator) flying another car (``car``): a
    :class:`DelayedModel`-like x+ = Phi x + Gam u + Ew rho on the state z = (the car's six
    states, the last L commands, the law's estimate of delta_w'), with :meth:`feedback` turning
    the law's gains on its model's state into gains on z."""
    # The law measures beta, r, dpsi, e_cg and delta_w and predicts delta_w' with the actuator
    # row (swerve.control.baselines.lqr.LQRPreviewController._advance); the car's own delta_w'
    # is the fifth of its six states. L = the longer of the two command memories.

    I_E, I_DPSI, I_DELTA, I_DDELTA = 3, 2, 4, 5
    N_PLANT = DelayedModel.N_PLANT

    def __init__(self, ctrl: DelayedModel, car: DelayedModel) -> None:
        nx = self.N_PLANT
        mc, mp = ctrl.n_delay, car.n_delay
        L = max(mc, mp)
        n = nx + L + 1
        i_dh = nx + L
        Phi = np.zeros((n, n))
        Gam = np.zeros(n)
        Ew = np.zeros(n)
        Phi[:nx, :nx] = car.Phi[:nx, :nx]
        Phi[:nx, nx:nx + mp] = car.Phi[:nx, nx:nx + mp]
        Gam[:nx] = car.Gam[:nx]
        Ew[:nx] = car.Ew[:nx]
        Gam[nx] = 1.0  # the command memory: u_{k-1} <- u_k, shifted
        for i in range(1, L):
            Phi[nx + i, nx + i - 1] = 1.0
        S = self._selector(mc, L)
        Phi[i_dh] = estimator_row(ctrl, ctrl.n) @ S
        Gam[i_dh] = ctrl.Gam[ctrl.I_DDELTA]
        self.Phi, self.Gam, self.Ew, self.S = Phi, Gam, Ew, S
        self.n, self.dt, self.v = n, car.dt, car.v
        self.n_delay = L

    def _selector(self, mc: int, L: int) -> np.ndarray:
        """S with the law's state x_c = S z: the car's first five states, the estimate of
        delta_w', the law's mc past commands."""
        nx = self.N_PLANT
        S = np.zeros((nx + mc, nx + L + 1))
        for j in range(5):
            S[j, j] = 1.0
        S[5, nx + L] = 1.0
        for i in range(mc):
            S[nx + i, nx + i] = 1.0
        return S

    def feedback(self, K: np.ndarray) -> np.ndarray:
        """The law's gain row on its model's state, as a row on z."""
        return np.asarray(K, float) @ self.S


class LQRLoops:
    """The discrete closed loop x+ = (Phi - Gam K) x + Gam H(z) rho + Ew (1 + z) / 2 rho,
    H(z) = sum h_i z^i.

    The law reads the curvature at the sampling instants; the car meets it continuously, so
    the model's held curvature over a step is the mean of its two ends (``(1 + z) / 2``): held
    at the step's start instead, the reference reached the model half a step (5 ms) late, and
    a law whose error is mostly timing (the dead-time allowance's early answer) was predicted
    15 % off the car."""

    def __init__(self, model: CarLoop, K: np.ndarray, h: np.ndarray) -> None:
        self.model, self.K, self.h = model, np.asarray(K, float), np.asarray(h, float)
        self.Kz = model.feedback(self.K)  # the gains on the loop's state
        self.Ac = np.ascontiguousarray(model.Phi - np.outer(model.Gam, self.Kz))
        self.v = model.v
        self._gam = np.ascontiguousarray(model.Gam)
        self._ew = np.ascontiguousarray(model.Ew)
        self._steady = None

    def states_per_rho(self, theta: np.ndarray) -> np.ndarray:
        """(len(theta), n) state responses per unit curvature at z = e^{j theta}."""
        m = self.model
        z = np.exp(1j * np.asarray(theta, dtype=float))
        H = np.exp(1j * np.outer(theta, np.arange(len(self.h)))) @ self.h
        rhs = m.Gam[None, :] * H[:, None] + m.Ew[None, :] * (0.5 * (1.0 + z))[:, None]
        A = z[:, None, None] * np.eye(m.n)[None] - self.Ac[None]
        return np.linalg.solve(A, rhs[..., None])[..., 0]

    def error_per_rho(self, w: np.ndarray, T_r: float = 0.0) -> np.ndarray:
        """e_cg / rho at w [rad/s] (T_r unused: the preview is in the gains)."""
        return self.states_per_rho(np.asarray(w) * self.model.dt)[:, self.model.I_E]

    def yaw_error_per_rho(self, w: np.ndarray, T_r: float = 0.0) -> np.ndarray:
        """dpsi / rho at w [rad/s]: the body's yaw error from the path heading (eq. 3)."""
        return self.states_per_rho(np.asarray(w) * self.model.dt)[:, self.model.I_DPSI]

    def steady(self) -> tuple[float, float]:
        """(e_cg, dpsi) per unit curvature in steady cornering (z = 1)."""
        if self._steady is None:
            x = self.states_per_rho(np.zeros(1))[0].real
            self._steady = float(x[self.model.I_E]), float(x[self.model.I_DPSI])
        return self._steady

    @property
    def n_preview(self) -> int:
        """Samples of curvature the law reads ahead of the current one."""
        return len(self.h) - 1

    def simulate(self, rho: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(e_cg, dpsi) over n control steps of following the curvature samples ``rho`` (one
        per step from the planning instant, at least n + n_preview of them): the loop in
        steady cornering on rho[0] at step 0 (on its design car: e_cg = 0), then seeing the
        plan through its preview window only from step 0 on."""
        rho = np.ascontiguousarray(rho, dtype=float)
        if rho.shape[0] < n + self.n_preview:
            raise ValueError(f"simulate needs {n + self.n_preview} curvature samples, "
                             f"got {rho.shape[0]}")
        m = self.model
        e0, p0 = self.steady()
        e = np.empty(n)
        p = np.empty(n)
        _simulate(self.Ac, self._gam, self._ew, self.h, rho - rho[0], n, m.I_E, m.I_DPSI, e, p)
        return e + e0 * rho[0], p + p0 * rho[0]


@njit(cache=True)
def _simulate(Ac, Gam, Ew, h, rho, n, i_e, i_p, e_out, p_out):
    """x+ = Ac x + Gam sum_i h_i rho[k + i] + Ew (rho[k] + rho[k + 1]) / 2 from x = 0; e_out,
    p_out in place."""
    N = Ac.shape[0]
    nh = h.shape[0]
    x = np.zeros(N)
    xn = np.zeros(N)
    for k in range(n):
        e_out[k] = x[i_e]
        p_out[k] = x[i_p]
        u = 0.0
        for i in range(nh):
            u += h[i] * rho[k + i]
        rm = 0.5 * (rho[k] + rho[k + 1])
        for a in range(N):
            acc = Gam[a] * u + Ew[a] * rm
            for b in range(N):
                acc += Ac[a, b] * x[b]
            xn[a] = acc
        for a in range(N):
            x[a] = xn[a]


def design_lqr(cpc, weights: dict | None = None,
               allowance_s: float | None = None) -> LQRDesign:
    """The LQ preview tracker beside the CPC design ``cpc`` (its vehicle, actuator, speed and
    friction): gains over the speed schedule, designed for the actuator's dead time plus
    ``allowance_s`` (None: :data:`DEAD_TIME_ALLOWANCE_S`), and f_bw, T_min the same way as the
    CPC's."""
    w = dict(WEIGHTS if weights is None else weights)
    if allowance_s is None:
        allowance_s = DEAD_TIME_ALLOWANCE_S
    key = (id(cpc), tuple(sorted(w.items())), float(allowance_s))
    hit = _DESIGNS.get(key)
    if hit is not None and hit.cpc is cpc:  # the same CPC design object (immutable)
        return hit
    if len(_DESIGNS) >= 256:
        _DESIGNS.pop(next(iter(_DESIGNS)))
    _DESIGNS[key] = out = _design_lqr(cpc, w, float(allowance_s))
    return out


_DESIGNS: dict[tuple, LQRDesign] = {}


def _design_lqr(cpc, w: dict, allowance_s: float) -> LQRDesign:
    n_prev = max(1, int(round(PREVIEW_S / DT)))
    speeds = np.unique(np.maximum(V_FLOOR, np.array(SCHEDULE_RATIOS) * cpc.v))
    if cpc.v not in speeds:
        speeds = np.unique(np.append(speeds, cpc.v))
    a = cpc.actuator
    slow = ActuatorParams(a.natural_freq_hz, a.damping, a.delay_s + allowance_s)
    Ks, hs = [], []
    for v in speeds:
        model = DelayedModel(cpc.vehicle, slow, float(v), cpc.mu, DT)
        K, h, _ = lq_preview_gains(model, *lq_weights(model, **w), n_prev)
        Ks.append(K)
        hs.append(h)
    d = LQRDesign(cpc, speeds, np.array(Ks), np.array(hs), math.nan, math.nan, w,
                  allowance_s=allowance_s)
    f_bw = valid_bandwidth(d.loops(), cpc.specs.preview_error)  # on the design's car
    return LQRDesign(cpc, speeds, np.array(Ks), np.array(hs), f_bw, 1.0 / f_bw, w,
                     allowance_s=allowance_s)


def relative_error(loops: LQRLoops, w: np.ndarray = GRID_W) -> np.ndarray:
    """|e_cg / rho| / |v^2 / s^2|: the lateral displacement's relative error (eq. 9's measure)."""
    w = np.asarray(w, dtype=float)
    return np.abs(loops.error_per_rho(w)) * w * w / loops.v**2


def valid_bandwidth(loops: LQRLoops, threshold: float) -> float:
    """Highest f [Hz] with :func:`relative_error` below ``threshold`` on all of [0.01 Hz, f]
    (below Nyquist)."""
    w = GRID_W[GRID_HZ < 0.5 / loops.model.dt]
    err = relative_error(loops, w)
    if err[0] >= threshold:
        raise DesignError(f"LQ preview: the relative tracking error is {err[0]:.3f} already at "
                          f"{GRID_HZ[0]:g} Hz, above specs.preview_error = {threshold:g}")
    wx = first_crossing(err, threshold, w, lambda x: relative_error(loops, x))
    return hz(wx) if math.isfinite(wx) else float(hz(w[-1]))


__all__ = ["DEAD_TIME_ALLOWANCE_S", "NAME", "PREVIEW_S", "SCHEDULE_RATIOS", "WEIGHTS",
           "CarLoop", "LQRDesign", "LQRLoops",
           "design_lqr", "relative_error", "valid_bandwidth"]
