"""How well the CPC will track a planned path: the predicted lateral tracking error.

The design's closed loop is linear in the planned curvature: the CoG's lateral error is
``E(jw) = e_cg / rho`` with the preview ``e^{j w T_r}`` and both loops closed
(:meth:`swerve.control.design.loops.CPCLoops.error_per_rho`, eq. 9 with the exact actuator
delay). For a plan's curvature ``rho(t)`` (closed form, eq. 15) the error is the inverse
Fourier transform of ``E(jw)`` times the spectrum of the curvature *rate* over ``jw`` (the
rate starts and ends at zero, so the transform needs no window), sampled at the control step.

This is the tangent (linear) model at the road friction: in the linear range of the tyres it is
the executed error (checked against the nonlinear plant in
``tests/control/test_tracking_prediction.py``); near the grip limit the car follows less well
than it says. The body's yaw error from the path heading (eq. 4's dpsi) comes from the same loop
(:meth:`~swerve.control.design.loops.CPCLoops.yaw_error_per_rho`); with e_cg it gives the
footprint's excursion (:func:`bumper_excursion`). The planner's margin (:func:`tracking_model`)
is the linear peak excursion plus :func:`near_limit_excess` of the plan's peak lateral
acceleration over mu g, u: 0 up to U_LINEAR, then E_LIMIT ((u - U_LINEAR) / (0.94 -
U_LINEAR))^2, E_LIMIT at the planner's ceiling 0.94. It is the envelope (within 1.2 mm) of
executed minus linear peak error measured on the default (single-track) plant over the
``paper-scenario-1`` grid 50-130 km/h, 20-80 m, mu 0.3-0.9: at most 0.005 m below u = 0.5, 0.023
m at 0.65-0.75, 0.065 m at 0.83 and 0.04 to 0.14 m at 0.94. The margin's linear part is robust
to the car: the worst over the tyre uncertainty of :func:`stiffness_variants` (the CommonRoad
cars' tyres differ from the design's by 1.6 and 0.87 times; the nominal prediction misses their
error by 2-3 times, the envelope covers it, ``tests/control/test_tracking_prediction.py``).
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass, field

import numpy as np

from swerve.units import G

DT = 0.01
"""Sample step [s] of the prediction (the control step)."""
PAD_S = 6.0
"""Time [s] after the end of the manoeuvre the prediction runs (the error settles in it)."""
WARM_N = (256, 512, 1024, 2048, 4096)
"""Transform lengths a new speed's predictor computes at once (plans of 2.5-40 s)."""
U_LINEAR = 0.35
"""Peak lateral acceleration over mu g up to which the linear prediction holds."""
E_LIMIT = 0.15
"""The near-limit excess [m] at u = U_CEILING (see the module docstring for its source)."""
U_CEILING = 0.94
"""The planner's lateral-acceleration ceiling over mu g (``PlannerConfig.accel_margin``)."""


CORNERING_COEFF = (12.0, 25.0)
"""Range [1/rad] of an axle's cornering stiffness over its static load for passenger-car tyres
(:data:`swerve.vehicle.params.COMPACT_SEDAN`): the car on the road may have any in it."""


def stiffness_variants(vehicle) -> list:
    """The design's vehicle and the corners of the tyre uncertainty: each axle's cornering
    stiffness anywhere in CORNERING_COEFF times its static load (the CommonRoad cars' 21.9 /rad
    is inside; the compact sedan's front 13.8 and rear 25 /rad are its corners' axes)."""
    fzf, fzr = vehicle.static_axle_loads
    lo, hi = CORNERING_COEFF
    out = [vehicle]
    for cf in (lo * fzf, hi * fzf):
        for cr in (lo * fzr, hi * fzr):
            out.append(vehicle.with_(C_f=max(cf, 1.0), C_r=max(cr, 1.0)))
    return out


def bumper_excursion(e, dpsi, vehicle):
    """Lateral excursion [m] of the footprint's front and rear from the planned footprint's,
    the worse of the two: |e_cg + l dpsi| at the front bumper (l the CoG's distance to it),
    |e_cg - l' dpsi| at the rear (small yaw errors; the corners add w/2 (1 - cos dpsi))."""
    return np.maximum(np.abs(e + vehicle.cog_to_front * dpsi),
                      np.abs(e - vehicle.cog_to_rear * dpsi))


def near_limit_excess(u: float) -> float:
    """The stated near-limit correction [m] added to the linear peak at a_y / (mu g) = ``u``."""
    if u <= U_LINEAR:
        return 0.0
    x = min(u - U_LINEAR, U_CEILING - U_LINEAR) / (U_CEILING - U_LINEAR)
    return E_LIMIT * x * x


@dataclass
class TrackingPredictor:
    """The predicted tracking error of a design at one speed (responses cached per length);
    ``robust``: also on the :func:`stiffness_variants` of the car (the closed loop of the same
    controller on each), for :meth:`margin`."""

    design: object
    v: float
    robust: bool = False
    _cache: dict = field(default_factory=dict, repr=False)

    def _response(self, n: int, vehicle=None, yaw: bool = False) -> np.ndarray:
        """E(jw) / (jw) on the rfft grid of n samples (0 at w = 0), on ``vehicle`` (None: the
        design's); ``yaw``: (D(jw) - D(0)) / (jw) for the body's yaw error D = dpsi / rho
        (D(0) = -beta / rho of steady cornering is not 0: that part is applied in time,
        :meth:`yaw_dc`, so that the transform's circular wrap does not turn a plan that ends
        on another curvature than it starts into a ramp)."""
        key = (n, vehicle, yaw)
        if key not in self._cache:
            w = 2.0 * math.pi * np.fft.rfftfreq(n, DT)
            out = np.zeros(len(w), dtype=complex)
            loops = self.design.loops(v=self.v, vehicle=vehicle)
            if yaw:
                out[1:] = (loops.yaw_error_per_rho(w[1:], self.design.T_r)
                           - self.yaw_dc(vehicle)) / (1j * w[1:])
                out[0] = out[1].real  # the limit at w -> 0 (the response is continuous)
            else:
                out[1:] = loops.error_per_rho(w[1:], self.design.T_r) / (1j * w[1:])
            self._cache[key] = out
        return self._cache[key]

    def yaw_dc(self, vehicle=None) -> float:
        """D(0) [m]: the body's steady yaw error per unit path curvature, minus the steady side
        slip per curvature (the course follows the path), on ``vehicle``."""
        key = ("yaw_dc", vehicle)
        if key not in self._cache:
            loops = self._loops(vehicle)
            self._cache[key] = (loops.steady()[1] if hasattr(loops, "simulate") else float(
                loops.yaw_error_per_rho(np.array([1e-6]), self.design.T_r)[0].real))
        return self._cache[key]

    def _loops(self, vehicle=None):
        """The design's closed loop at this speed on ``vehicle`` (None: the design's), cached."""
        key = ("loops", vehicle)
        if key not in self._cache:
            self._cache[key] = self.design.loops(v=self.v, vehicle=vehicle)
        return self._cache[key]

    @property
    def time_domain(self) -> bool:
        """Whether the loop is simulated in time from rest (a tracker that previews a whole
        window, the LQ preview law: it acts on the plan before the manoeuvre starts, so the
        transform's non-causal response would not be what the car does from the planning
        instant) rather than transformed (the CPC's e^{s T_r}, inside the plan's prefix)."""
        return hasattr(self._loops(), "simulate")

    def _simulated(self, path, vehicles):
        """(t, rho, e_cg rows, dpsi rows) of the loop simulated from rest at the planning
        instant on each of ``vehicles``, to t_finish + PAD_S."""
        t_end = path.t_finish + PAD_S
        n = int(math.floor(t_end / DT)) + 1
        first = self._loops(vehicles[0])
        ts = np.arange(n + first.n_preview) * DT
        rho = np.asarray(path.rho(ts), dtype=float)
        es, ps = zip(*(self._loops(var).simulate(rho, n) for var in vehicles), strict=True)
        return ts[:n], rho[:n], np.array(es), np.array(ps)

    @staticmethod
    def _sampled(path) -> tuple[int, np.ndarray, np.ndarray]:
        """(n, keep, rho): the path's curvature on the n-sample transform grid from the
        planning instant, and which samples lie within the prediction (to t_finish + PAD_S)."""
        t_end = path.t_finish + PAD_S
        n = int(2 ** math.ceil(math.log2(t_end / DT + 1)))
        ts = np.arange(n) * DT
        return n, ts <= t_end, np.asarray(path.rho(ts), dtype=float)

    @staticmethod
    def _errors(n: int, keep: np.ndarray, rho: np.ndarray, responses: np.ndarray) -> np.ndarray:
        """e_cg(t) on the kept samples, one row per response: the transform of the curvature
        rate times E(jw) / (jw)."""
        rate = np.diff(rho, prepend=rho[0]) / DT
        return np.fft.irfft(np.fft.rfft(rate) * responses, n, axis=-1)[..., keep]

    def linear_error(self, path, vehicle=None) -> tuple[np.ndarray, np.ndarray]:
        """(t, e_cg(t)) of the linear closed loop following ``path`` (a planner Path), from
        the planning instant, the loop at rest on the path's initial curvature; on
        ``vehicle`` (None: the design's)."""
        if self.time_domain:
            t, _, e, _ = self._simulated(path, [vehicle])
            return t, e[0]
        n, keep, rho = self._sampled(path)
        return (np.arange(n) * DT)[keep], self._errors(n, keep, rho, self._response(n, vehicle))

    def peak_error(self, path) -> float:
        """Predicted peak |e_cg| [m] of following ``path`` (the linear closed loop)."""
        _, e = self.linear_error(path)
        return float(np.max(np.abs(e)))

    def _variants(self) -> list:
        if not self.robust:
            return [None]
        if hasattr(self.design, "variants"):  # a tracker not stable on every corner
            return [None] + self.design.variants(self.v)[1:]
        return stiffness_variants(self.design.vehicle)

    def responses(self, n: int) -> np.ndarray:
        """The responses of :meth:`footprint_error` stacked, cached: one row per variant of
        e_cg, then one per variant of the body's yaw error."""
        if (n, "stack") not in self._cache:
            variants = self._variants()
            self._cache[(n, "stack")] = np.stack(
                [self._response(n, var) for var in variants]
                + [self._response(n, var, yaw=True) for var in variants])
        return self._cache[(n, "stack")]

    def yaw_dcs(self) -> np.ndarray:
        """:meth:`yaw_dc` of every variant (a column)."""
        if "yaw_dcs" not in self._cache:
            self._cache["yaw_dcs"] = np.array([[self.yaw_dc(var)] for var in self._variants()])
        return self._cache["yaw_dcs"]

    def footprint_error(self, path, nominal: bool = False) -> float:
        """Predicted peak lateral excursion [m] of the car's footprint from the planned one:
        :func:`bumper_excursion` of e_cg and the body's yaw error from the path heading (eq.
        4's dpsi: the course error de/ds less the side slip, for the planned footprint is
        aligned with the path and the car's body is turned from its course by its slip); with
        ``robust`` the worst over the car's :func:`stiffness_variants` (``nominal``: the
        design's car only)."""
        if self.time_domain:
            return self._simulated_footprint(path, nominal)[0]
        return self._footprint(*self._sampled(path), nominal)

    def _simulated_footprint(self, path, nominal: bool) -> tuple[float, np.ndarray]:
        """(footprint excursion, rho) of the simulated loop (:meth:`footprint_error`)."""
        _, rho, e, dpsi = self._simulated(path, [None] if nominal else self._variants())
        return float(np.max(bumper_excursion(e, dpsi, self.design.vehicle))), rho

    def _footprint(self, n: int, keep: np.ndarray, rho: np.ndarray, nominal: bool) -> float:
        resp = self.responses(n)
        k = resp.shape[0] // 2
        rows = resp[[0, k]] if nominal else resp
        out = self._errors(n, keep, rho, rows)
        m = out.shape[0] // 2
        dc = self.yaw_dcs()[:1] if nominal else self.yaw_dcs()
        e, dpsi = out[:m], out[m:] + dc * (rho[keep] - rho[0])
        return float(np.max(bumper_excursion(e, dpsi, self.design.vehicle)))

    def margin(self, path, nominal: bool = False) -> float:
        """The planner's tracking margin [m] for ``path``: the predicted footprint error plus
        :func:`near_limit_excess` of the path's peak lateral acceleration (``nominal``: on
        the design's car only, the best estimate rather than the promise)."""
        if self.time_domain:  # one sampling of the path serves both
            fp, rho = self._simulated_footprint(path, nominal)
        else:
            n, keep, rho = self._sampled(path)
            fp, rho = self._footprint(n, keep, rho, nominal), rho[keep]
        u = float(np.max(np.abs(rho))) * self.v * self.v / (self.design.mu * G)
        return fp + near_limit_excess(u)

    def prepare(self) -> TrackingPredictor:
        """Compute what a plan at this speed needs before the loop starts (the responses of
        every transform length, numpy's transform plans; or each variant's loop), so that plan
        latencies measure planning."""
        if self.time_domain:
            for var in self._variants():
                self._loops(var)
            return self
        for n in WARM_N:
            np.fft.irfft(np.fft.rfft(np.zeros(n)) * self.responses(n), n, axis=1)
        return self


MODELS_KEPT = 8
"""Tracking models :func:`tracking_model` keeps (the designs of a campaign chunk's runs)."""
MARGINS_KEPT = 512
"""Margins a tracking model remembers, by path (a run's warm-up plans are every run's)."""
_MODELS: collections.OrderedDict = collections.OrderedDict()


def tracking_model(design):
    """``predict(path, v) -> margin`` [m] for :func:`swerve.planning.margin.plan_with_margin`:
    :meth:`TrackingPredictor.margin` with one predictor per speed (to 0.1 m/s); one model per
    design (the last :data:`MODELS_KEPT`), shared by its runs: a margin is a function of the
    design, the speed and the path alone, remembered for the last :data:`MARGINS_KEPT`
    paths."""
    key = id(design)
    hit = _MODELS.get(key)
    if hit is not None and hit[0] is design:
        _MODELS.move_to_end(key)
        return hit[1]
    model = _tracking_model(design)
    _MODELS[key] = (design, model)  # the design is held: its id is not reused while kept
    while len(_MODELS) > MODELS_KEPT:
        _MODELS.popitem(last=False)
    return model


def _tracking_model(design):
    cache: dict[float, TrackingPredictor] = {}
    memo: collections.OrderedDict = collections.OrderedDict()

    def remembered(path, v: float, nominal: bool) -> float:
        key = (round(float(v), 1), nominal, float(path.v), float(path.kappa),
               float(path.t_finish), path.segs.tobytes())
        m = memo.get(key)
        if m is None:
            m = memo[key] = at(v).margin(path, nominal=nominal)
            if len(memo) > MARGINS_KEPT:
                memo.popitem(last=False)
        return m

    def at(v: float) -> TrackingPredictor:
        key = round(float(v), 1)
        if key not in cache:
            cache[key] = TrackingPredictor(design, key, robust=True)
        return cache[key]

    def warm(v: float) -> TrackingPredictor:
        """The predictor at speed v, with every transform length a plan can need (another
        speed's, met while braking, computes the lengths its plans need when they need them)."""
        return at(v).prepare()

    def predict(path, v: float) -> float:
        return remembered(path, v, False)

    def nominal(path, v: float) -> float:
        return remembered(path, v, True)

    predict.nominal = nominal  # the best estimate (swerve.planning.margin._least_bad)
    predict.warm = warm  # before the loop starts, so that plan latencies measure planning
    return predict


__all__ = ["DT", "E_LIMIT", "PAD_S", "U_CEILING", "U_LINEAR", "TrackingPredictor",
           "bumper_excursion", "near_limit_excess", "tracking_model"]
