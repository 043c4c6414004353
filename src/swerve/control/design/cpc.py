"""Design of the curvature preview controller (Sec. II-B, Fig. 3, eq. 5-11).

Sequential, as the paper proposes: (1) the yaw-rate loop R_r by loop shaping on r/delta with
the actuator's exact delay; (2) the preview T_r and its valid bandwidth f_bw from G_rho^CL
(eq. 6-9); (3) the lateral-error loop R_e (eq. 10) on the loop from delta_e to e_cg with the
yaw-rate loop closed, then K_e scheduled with speed by eq. (11).

Conventions. F_rho = e^{s T_r} is kept *outside* G_rho^CL (eq. 9): G_rho^CL is the response of
the vehicle's own lateral displacement to rho through the yaw loop alone with r_ref = v rho, and
the residual is (e^{s T_r} G_rho^CL - G_rho) rho. Angles in rad, rates in rad/s, times in s;
only summary fields named ``*_hz``, ``*_deg``, ``*_db`` (and ``speed_kmh``) use other units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from swerve.control.design.frequency import (
    GRID_HZ,
    GRID_W,
    SEARCH_W,
    Margins,
    bandwidth_3db,
    first_crossing,
    margins,
    peak,
    plant_response,
    wrap_deg,
)
from swerve.control.design.loops import CPCLoops, hz
from swerve.control.design.specs import CPCSpecs
from swerve.errors import DesignError, ParameterError, check_range
from swerve.vehicle.actuator import ActuatorParams
from swerve.vehicle.linear import V_MIN, single_track_matrices
from swerve.vehicle.params import VehicleParams, get_preset

TWO_PI = 2.0 * math.pi

ZERO_RATIOS = tuple(float(x) for x in np.logspace(math.log10(0.5), math.log10(20.0), 17))
"""PI zero z = n w_c searched over n in this grid (0.5 .. 20, log-spaced, deterministic)."""
LEAD_RATIOS = (2.0, 3.0, 4.0, 6.0)
"""Pole/zero ratios of the optional R_r lead, centred on the crossover (geometric mean)."""
LAG_RATIOS = (1.0 / 1.5, 1.0 / 2.0, 1.0 / 3.0)
"""p/z of the low-frequency boost (s/z + 1)/(s/p + 1), p < z: 1.5x, 2x, 3x more gain below p."""
LAG_CORNER = 0.15
"""The boost's zero sits at LAG_CORNER w_c: below the preview band's top, little lag at w_c."""
ROBUST_SPEED_RATIOS = (50 / 90, 70 / 90, 1.0, 110 / 90, 130 / 90)
"""Speeds (x the design speed) of the robustness grid a boost must not make worse."""
ROBUST_MUS = (0.3, 0.5, 0.7, 0.9, 1.0)
"""Friction values of the robustness grid (the issue's 50-130 km/h x mu 0.3-1 at 90 km/h)."""
N_SCAN = 60
"""Log-spaced yaw crossovers scanned before bisection."""
N_FIT = 200
"""Linear-spaced points of the T_r least-squares phase fit."""

SCHEDULE_NOTE = "Unless overridden a run uses the design for its own speed and friction."


# ------------------------------------------------------------------------------------- inputs
def as_vehicle(vehicle) -> VehicleParams:
    """A VehicleParams from a VehicleParams, preset name or dict; bad input -> DesignError."""
    try:
        if isinstance(vehicle, VehicleParams):
            return vehicle
        if isinstance(vehicle, str):
            return get_preset(vehicle)
        if isinstance(vehicle, dict):
            return VehicleParams(**vehicle)
    except ParameterError as exc:
        raise DesignError(f"design input: {exc}") from None
    except TypeError as exc:
        raise DesignError(f"design input: vehicle: {exc}") from None
    raise DesignError(f"vehicle must be VehicleParams, a preset name or a dict, got {vehicle!r}")


def as_actuator(actuator) -> ActuatorParams:
    """An ActuatorParams from None (paper's), ActuatorParams or dict; bad -> DesignError."""
    if actuator is None:
        return ActuatorParams()
    try:
        if isinstance(actuator, dict):
            actuator = ActuatorParams(**actuator)
    except ParameterError as exc:
        raise DesignError(f"design input: {exc}") from None
    except TypeError as exc:
        raise DesignError(f"design input: actuator: {exc}") from None
    if not isinstance(actuator, ActuatorParams):
        raise DesignError(f"actuator must be ActuatorParams or a dict, got {actuator!r}")
    # re-check (a frozen dataclass can still be forced): a negative delay or damping <= 0
    check_range("actuator.natural_freq_hz", actuator.natural_freq_hz, 0.0, 100.0, lo_open=True,
                unit="Hz", err=DesignError)
    check_range("actuator.damping", actuator.damping, 0.0, 10.0, lo_open=True, err=DesignError)
    check_range("actuator.delay_s", actuator.delay_s, 0.0, 1.0, unit="s", err=DesignError)
    return actuator


def check_speed(v: float) -> float:
    """Design / analysis speed [m/s]: > 0 and at least the linear model's V_MIN."""
    v = check_range("design speed v", v, 0.0, 150.0, lo_open=True, unit="m/s", err=DesignError)
    if v < V_MIN:
        raise DesignError(f"design speed v must be >= {V_MIN:g} m/s for the linear model, got {v}")
    return v


def check_mu(mu: float) -> float:
    """Road friction mu in (0, 1.5]."""
    return check_range("road friction mu", mu, 0.0, 1.5, lo_open=True, err=DesignError)


# ------------------------------------------------------------------------------------- result
@dataclass(frozen=True)
class CPCDesign:
    """A designed CPC (Fig. 3): R_r = kp + ki/(s + leak) [x lead], T_r, R_e with eq. (11)."""

    vehicle: VehicleParams
    actuator: ActuatorParams
    v: float  # design speed [m/s]
    mu: float
    specs: CPCSpecs
    kp: float  # [rad / (rad/s)]
    ki: float  # [rad / rad]
    leak: float  # [rad/s]
    lead_zero: float | None  # [rad/s]
    lead_pole: float | None  # [rad/s]
    T_r: float  # preview time [s] (eq. 8)
    f_bw: float  # valid bandwidth [Hz]
    T_min: float  # 1 / f_bw [s]
    K_e_ref: float  # R_e gain at v_ref [rad/(m s)] (eq. 10-11)
    f_z: float  # R_e double zero [Hz]
    f_p: float  # R_e double pole [Hz]
    v_ref: float  # speed of K_e_ref [m/s] (the design speed)
    yaw_loop: dict = field(default_factory=dict)
    preview: dict = field(default_factory=dict)
    lateral_loop: dict = field(default_factory=dict)
    input_loop: dict = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def K_e(self, v: float) -> float:
        """Scheduled lateral gain K_e(v) = K_e,ref v_ref / v (eq. 11)."""
        return self.K_e_ref * self.v_ref / check_speed(v)

    def R_r_tf(self):
        """R_r(s) = kp + ki/(s + leak), times the lead if any, as a TransferFunction."""
        import control as ct

        tf = ct.tf([self.kp, self.kp * self.leak + self.ki], [1.0, self.leak])
        if self.lead_zero is not None and self.lead_pole is not None:
            tf = tf * ct.tf([1.0 / self.lead_zero, 1.0], [1.0 / self.lead_pole, 1.0])
        return tf

    def R_e_tf(self, v: float | None = None):
        """R_e(s) = K_e(v) (s + 2 pi f_z)^2 / (s (s + 2 pi f_p)^2) (eq. 10-11)."""
        import control as ct

        k = self.K_e(self.v if v is None else v)
        wz, wp = TWO_PI * self.f_z, TWO_PI * self.f_p
        return ct.tf(k * np.array([1.0, 2 * wz, wz * wz]), [1.0, 2 * wp, wp * wp, 0.0])

    def loops(self, v: float | None = None, mu: float | None = None,
              vehicle: VehicleParams | None = None,
              actuator: ActuatorParams | None = None) -> CPCLoops:
        """This controller's loops on a plant (default: the design plant), K_e by eq. (11)."""
        v = self.v if v is None else check_speed(v)
        mu = self.mu if mu is None else check_mu(mu)
        return CPCLoops(
            vehicle=self.vehicle if vehicle is None else vehicle,
            actuator=self.actuator if actuator is None else actuator,
            v=v, mu=mu, kp=self.kp, ki=self.ki, leak=self.leak, lead_zero=self.lead_zero,
            lead_pole=self.lead_pole, K_e=self.K_e(v), w_z=TWO_PI * self.f_z,
            w_p=TWO_PI * self.f_p,
        )

    def to_dict(self) -> dict:
        """JSON-serialisable summary (see :func:`design_summary_json`)."""
        return design_summary_json(self)


# ------------------------------------------------------------------------------ step 1: R_r
def _lead(w: np.ndarray, zl: float | None, pl: float | None):
    if zl is None or pl is None:
        return np.ones_like(w, dtype=complex)
    s = 1j * w
    return (s / zl + 1.0) / (s / pl + 1.0)


def pi_for_crossover(vehicle, actuator, v: float, mu: float, wc: float, zero_ratio: float,
                     leak_ratio: float, lead_ratio: float = 1.0, gp: complex | None = None):
    """(kp, ki, leak, lead_zero, lead_pole) with |L_r(j wc)| = 1, zero n wc, leak ratio wc.

    ``lead_ratio`` > 1 is a lead centred on wc, < 1 the low-frequency boost (p/z); ``gp`` is
    the plant-with-actuator response at j wc when the caller has it already.
    """
    z, leak = zero_ratio * wc, leak_ratio * wc
    if lead_ratio > 1.0:
        zl, pl = wc / math.sqrt(lead_ratio), wc * math.sqrt(lead_ratio)
    elif lead_ratio < 1.0:  # low-frequency boost (a lag): zero at LAG_CORNER w_c, pole below
        zl = LAG_CORNER * wc
        pl = zl * lead_ratio
    else:
        zl = pl = None
    xa = np.array([wc])
    if gp is None:
        gp = complex(actuator.frequency_response(xa)[0] * plant_response(vehicle, v, mu, xa)[1][0])
    sc = 1j * wc
    r0c = (sc + z) / (sc + leak) * complex(_lead(xa, zl, pl)[0])
    kp = 1.0 / abs(r0c * gp)
    return kp, kp * (z - leak), leak, zl, pl


def _design_yaw(vehicle, actuator, v, mu, specs: CPCSpecs) -> dict:
    """R_r by loop shaping (Sec. II-B-1): highest w_c meeting PM and GM, PI zero n w_c."""
    A, _ = single_track_matrices(vehicle, v, mu)
    if np.max(np.linalg.eigvals(A).real) >= 0.0:
        raise DesignError(
            f"yaw-rate loop: the single-track model of {vehicle.name} is open-loop unstable at "
            f"v = {v:g} m/s, mu = {mu:g} (oversteer beyond its critical speed); the Nyquist-"
            f"based design assumes a stable plant"
        )
    w = SEARCH_W
    s = 1j * w
    _, pr, _ = plant_response(vehicle, v, mu, w)
    gp = actuator.frequency_response(w) * pr

    gp_at: dict[float, complex] = {}  # plant response at each crossover tried (shared by n)

    def build(wc: float, n: float, alpha: float):
        g = gp_at.get(wc)
        if g is None:
            xa = np.array([wc])
            g = gp_at[wc] = complex(actuator.frequency_response(xa)[0]
                                    * plant_response(vehicle, v, mu, xa)[1][0])
        return pi_for_crossover(vehicle, actuator, v, mu, wc, n, specs.leak_ratio, alpha, g)

    def loop(c) -> np.ndarray:
        kp, ki, leak, zl, pl = c
        return (kp + ki / (s + leak)) * _lead(w, zl, pl) * gp

    def slack(m: Margins) -> float:
        # Nyquist: L is stable (checked below), so no crossing of the real axis left of -1
        # (lower_gain_margin_db = inf) means no encirclement of -1, i.e. a stable closed loop
        if not m.crossovers or math.isfinite(m.lower_gain_margin_db):
            return -math.inf
        return min(m.phase_margin_deg - specs.phase_margin_deg,
                   3.0 * (m.gain_margin_db - specs.gain_margin_db))

    scan = TWO_PI * np.logspace(math.log10(specs.min_crossover_hz),
                                math.log10(specs.max_crossover_hz), N_SCAN)
    alphas = LEAD_RATIOS if specs.lead else (1.0,)
    if specs.lag and not specs.lead:
        alphas = (1.0, *LAG_RATIOS)
    found: list[tuple] = []  # (crossover, w_c, n, alpha, gains) at each (alpha, n)'s best w_c
    best_pm, best_gm = -math.inf, -math.inf  # for the error message
    for alpha in alphas:
        for n in ZERO_RATIOS:
            if n <= specs.leak_ratio:
                continue
            ok = []
            for wc in scan:
                m = margins(loop(build(wc, n, alpha)), w)
                sl = slack(m)
                ok.append(sl >= 0.0)
                if m.gain_margin_db >= specs.gain_margin_db:
                    best_pm = max(best_pm, m.phase_margin_deg)
                if m.phase_margin_deg >= specs.phase_margin_deg:
                    best_gm = max(best_gm, m.gain_margin_db)
            idx = np.nonzero(ok)[0]
            if idx.size == 0:
                continue
            k = int(idx[-1])
            lo = scan[k]
            if k < len(scan) - 1:
                hi = scan[k + 1]
                for _ in range(25):
                    mid = math.sqrt(lo * hi)
                    if slack(margins(loop(build(mid, n, alpha)), w)) >= 0.0:
                        lo = mid
                    else:
                        hi = mid
            c = build(lo, n, alpha)
            xo = margins(loop(c), w).crossover
            found.append((xo, lo, n, alpha, c))
    plain = [f for f in found if f[3] == 1.0]
    best = None
    for cand in (found if specs.lead else plain):
        if best is None or cand[0] > best[0] * (1.0 + 1e-9):
            best = cand
    boosts = [f for f in found if f[3] < 1.0]
    if boosts and best is not None:
        # with a boost the PI keeps the loop's gain up inside the preview band. The candidate
        # kept: no robustness lost (worst yaw PM over the speed x friction grid at least the
        # plain PI's), then the half-band tracking spec met, then the widest valid bandwidth
        def score(f):
            fbw, ratio = preview_quality(CPCLoops(vehicle, actuator, v, mu, *f[4]), specs)
            return (ratio < specs.half_band_error_ratio, fbw, f[0])

        ranked = sorted(((score(f), f) for f in [best, *boosts]), key=lambda sf: sf[0],
                        reverse=True)
        pm0 = None
        for _, f in ranked:
            if f is best:
                break
            pm0 = _worst_pm(vehicle, actuator, v, best[4]) if pm0 is None else pm0
            if _worst_pm(vehicle, actuator, v, f[4]) >= pm0:
                best = f
                break
    if best is None:
        raise DesignError(
            f"yaw-rate loop: no R_r = kp + ki/(s + leak){' with lead' if specs.lead else ''} "
            f"with crossover in [{specs.min_crossover_hz:g}, {specs.max_crossover_hz:g}] Hz meets "
            f"PM >= {specs.phase_margin_deg:g} deg and GM >= {specs.gain_margin_db:g} dB together "
            f"at v = {v:g} m/s, mu = {mu:g} (best PM with the GM met: {best_pm:.1f} deg; best GM "
            f"with the PM met: {best_gm:.1f} dB)"
        )
    _, wc, n, alpha, c = best

    # exact margins (brentq on the exact response); step down if the grid was optimistic
    def exact_fun(c):
        kp, ki, leak, zl, pl = c

        def f(x):
            xa = np.asarray(x, dtype=float)
            return ((kp + ki / (1j * xa + leak)) * _lead(xa, zl, pl)
                    * actuator.frequency_response(xa) * plant_response(vehicle, v, mu, xa)[1])
        return f

    for _ in range(40):
        f = exact_fun(c)
        m = margins(f(GRID_W), GRID_W, f)
        if (m.phase_margin_deg >= specs.phase_margin_deg - 1e-6
                and m.gain_margin_db >= specs.gain_margin_db - 1e-6):
            break
        wc *= 0.998
        c = build(wc, n, alpha)
    kp, ki, leak, zl, pl = c
    return dict(kp=kp, ki=ki, leak=leak, lead_zero=zl, lead_pole=pl, w_c=wc, zero_ratio=n,
                lead_ratio=alpha if alpha != 1.0 else None)


def _worst_pm(vehicle, actuator, v, c) -> float:
    """Lowest yaw-loop PM [deg] of gains c over the robustness grid (unstable: -inf); its
    speeds are floored at the linear model's V_MIN."""
    kp, ki, leak, zl, pl = c
    worst = math.inf
    for r in ROBUST_SPEED_RATIOS:
        for mu in ROBUST_MUS:
            lp = CPCLoops(vehicle, actuator, max(v * r, V_MIN), mu, kp, ki, leak, zl, pl)
            m = margins(lp.yaw(SEARCH_W), SEARCH_W)
            if not m.crossovers or math.isfinite(m.lower_gain_margin_db):
                return -math.inf
            worst = min(worst, m.phase_margin_deg)
    return worst


def preview_quality(loops: CPCLoops, specs: CPCSpecs) -> tuple[float, float]:
    """(f_bw [Hz], |e| with T_r / |e| without preview at 0.5 f_bw) of a yaw loop (eq. 9)."""
    try:
        pv = _design_preview(loops, specs, yaw_summary(loops))
    except DesignError:
        return 0.0, math.inf
    f_bw, T_r = float(pv["f_bw"]), float(pv["T_r"])
    if not f_bw > 0.0:
        return 0.0, math.inf
    return f_bw, preview_summary(loops, T_r, f_bw, specs)["half_band_error_ratio"]


def yaw_summary(loops: CPCLoops) -> dict:
    """Crossover, margins, -3 dB bandwidth and sensitivity peak of the yaw loop (exact delay)."""
    L = loops.yaw(GRID_W)
    m = margins(L, GRID_W, loops.yaw)
    T = L / (1.0 + L)
    bw = bandwidth_3db(T, GRID_W, loops.yaw_closed)
    ms, ms_w = peak(np.abs(1.0 / (1.0 + L)))
    mt, _ = peak(np.abs(T))
    return {
        "kp": loops.kp,
        "ki": loops.ki,
        "leak": loops.leak,
        "zero_hz": hz(loops.leak + loops.ki / loops.kp),
        "lead_zero_hz": None if loops.lead_zero is None else hz(loops.lead_zero),
        "lead_pole_hz": None if loops.lead_pole is None else hz(loops.lead_pole),
        "crossover_hz": hz(m.crossover),
        "crossovers_hz": [hz(x) for x in m.crossovers],
        "phase_margin_deg": m.phase_margin_deg,
        "gain_margin_db": m.gain_margin_db,
        "phase_crossover_hz": hz(m.phase_crossover),
        "bandwidth_hz": hz(bw),
        "sensitivity_peak": ms,
        "sensitivity_peak_db": 20.0 * math.log10(ms),
        "sensitivity_peak_hz": hz(ms_w),
        "complementary_peak_db": 20.0 * math.log10(mt),
        "dc_tracking_error": float(abs(1.0 - loops.yaw_closed(np.array([1e-7]))[0])),
    }


# --------------------------------------------------------------------------- step 2: preview
def fit_preview_time(loops: CPCLoops, band_hz: tuple[float, float]) -> float:
    """T_r: least squares of arg(G_rho^CL / G_rho) against -w T_r on a linear grid over band."""
    lo, hi = band_hz
    wf = TWO_PI * np.linspace(lo, hi, N_FIT)
    ph = np.unwrap(np.angle(loops.preview_ratio(wf)))
    ph -= TWO_PI * np.round(ph[0] / TWO_PI)
    return float(-np.sum(wf * ph) / np.sum(wf * wf))


def preview_error(loops: CPCLoops, T_r: float, w: np.ndarray = GRID_W) -> np.ndarray:
    """|e^{s T_r} G_rho^CL - G_rho| / |G_rho| (eq. 9, yaw loop only)."""
    w = np.asarray(w, dtype=float)
    return np.abs(loops.preview_ratio(w) * np.exp(1j * w * T_r) - 1.0)


def preview_bandwidth(loops: CPCLoops, T_r: float, threshold: float) -> float:
    """Highest f [Hz] with the preview error below ``threshold`` on all of [0.01 Hz, f]."""
    err = preview_error(loops, T_r)
    if err[0] >= threshold:
        raise DesignError(
            f"preview: the relative tracking error is {err[0]:.3f} already at {GRID_HZ[0]:g} Hz, "
            f"above specs.preview_error = {threshold:g} (yaw loop too slow or leak too large)"
        )
    wx = first_crossing(err, threshold, GRID_W, lambda x: preview_error(loops, T_r, x))
    return hz(wx) if math.isfinite(wx) else float(GRID_HZ[-1])


def _design_preview(loops: CPCLoops, specs: CPCSpecs, yaw: dict) -> dict:
    """T_r fit (eq. 7-8) and valid bandwidth f_bw; band edge iterated to f_bw if not given."""
    lo, hi = specs.fit_band_hz
    iterated = hi is None
    cap = {"crossover": yaw["crossover_hz"], "bandwidth": yaw["bandwidth_hz"],
           "none": math.inf}[specs.f_bw_cap]
    f_hi = min(yaw["crossover_hz"], cap) if iterated else hi
    T_r = f_prev = f_bw = math.nan
    for _ in range(60 if iterated else 1):
        T_r = fit_preview_time(loops, (lo, max(f_hi, 2.0 * lo)))
        f_prev = preview_bandwidth(loops, T_r, specs.preview_error)
        f_bw = min(f_prev, cap)
        if not iterated or abs(f_bw - f_hi) <= 1e-5 * f_hi:
            break
        f_hi = f_bw
    band = (lo, max(f_hi, 2.0 * lo))
    T_r_fit = T_r
    if T_r < 0.0:  # the response leads the curvature: no preview, the bandwidth at T_r = 0
        T_r = 0.0
        f_prev = preview_bandwidth(loops, T_r, specs.preview_error)
        f_bw = min(f_prev, cap)
    limited = "preview error" if f_prev <= cap else f"yaw-loop {specs.f_bw_cap}"
    return dict(T_r=T_r, T_r_fit=T_r_fit, f_bw=f_bw, f_bw_preview=f_prev, band=band,
                limited=limited, cap=cap)


def preview_summary(loops: CPCLoops, T_r: float, f_bw: float, specs: CPCSpecs,
                    band: tuple[float, float] | None = None, f_bw_preview: float | None = None,
                    limited: str | None = None) -> dict:
    """The preview result block: T_r, f_bw, T_min and how they were obtained."""
    d = {
        "T_r_s": T_r,
        "valid_bandwidth_hz": f_bw,
        "T_min_s": 1.0 / f_bw,
        "preview_distance_m": loops.v * T_r,
        "preview_error": specs.preview_error,
        "convention": "F_rho = e^{s T_r} outside G_rho^CL: e = (e^{s T_r} G_rho^CL - G_rho) rho",
    }
    if f_bw > 0.0 and math.isfinite(f_bw):
        w = np.array([math.pi * f_bw])  # 0.5 f_bw, yaw loop alone (1/(1 + L_e) cancels)
        e1 = abs(loops.error_per_rho(w, T_r, both=False)[0])
        e0 = abs(loops.error_per_rho(w, 0.0, both=False)[0])
        d["half_band_error_ratio"] = e1 / e0
        d["half_band_error_ratio_spec"] = specs.half_band_error_ratio
    if band is not None:
        d["fit_band_hz"] = [band[0], band[1]]
    if f_bw_preview is not None:
        d["preview_error_bandwidth_hz"] = f_bw_preview
    if limited is not None:
        d["limited_by"] = limited
    return d


# --------------------------------------------------------------------------- step 3: R_e
def _lateral_at(plant_c: complex, wc: float, pm_spec: float, max_ratio: float):
    """R_e for crossover wc with its phase extremum at wc (w_c = sqrt(w_z w_p)), eq. (10)."""
    need = float(wrap_deg(pm_spec - 90.0 - math.degrees(np.angle(plant_c))))  # R_e lead needed
    per = need / 2.0
    cap = math.degrees(math.asin((max_ratio - 1.0) / (max_ratio + 1.0)))
    capped = abs(per) > cap
    per = max(-cap, min(cap, per))
    sn = math.sin(math.radians(per))
    a = (1.0 + sn) / (1.0 - sn)  # w_p / w_z
    wz, wp = wc / math.sqrt(a), wc * math.sqrt(a)
    sc = 1j * wc
    r0 = (sc + wz) ** 2 / (sc * (sc + wp) ** 2)
    K = 1.0 / abs(r0 * plant_c)
    return K, wz, wp, capped, need


def _lead_cap_deg(max_ratio: float) -> float:
    return 2.0 * math.degrees(math.asin((max_ratio - 1.0) / (max_ratio + 1.0)))


def _lat_score(m: Margins, mi: Margins, specs: CPCSpecs) -> float:
    """>= 0 when the lateral PM and the input-loop PM / GM specs all hold (deg; dB x 3)."""
    return min(m.phase_margin_deg - specs.lateral_phase_margin_deg,
               mi.phase_margin_deg - specs.input_phase_margin_deg,
               3.0 * (mi.gain_margin_db - specs.input_gain_margin_db))


def _design_lateral(yaw_loops: CPCLoops, specs: CPCSpecs, notes: list[str]) -> dict:
    """K_e, f_z, f_p for the lateral crossover and PM (relaxed by a rule if out of reach)."""
    f0 = specs.lateral_crossover_hz
    pm_spec = specs.lateral_phase_margin_deg
    best, first = None, None
    k = 0
    while True:
        f = f0 * (1.0 - specs.relax_step) ** k
        if f < specs.relax_floor * f0 * (1.0 - 1e-9):
            break
        wc = TWO_PI * f
        pc = complex(yaw_loops.lateral_plant(np.array([wc]))[0])
        K, wz, wp, capped, need = _lateral_at(pc, wc, pm_spec, specs.max_lead_ratio)
        lp = replace(yaw_loops, K_e=K, w_z=wz, w_p=wp)
        m = margins(lp.lateral(SEARCH_W), SEARCH_W)
        mi = margins(lp.input_loop(SEARCH_W), SEARCH_W)
        ok = (abs(m.crossover - wc) <= 2e-2 * wc
              and _lat_score(m, mi, specs) >= -0.5)  # grid screen; exact check decides
        if ok or k == 0:  # exact re-measurement where it decides
            m = margins(lp.lateral(GRID_W), GRID_W, lp.lateral)
            mi = margins(lp.input_loop(GRID_W), GRID_W, lp.input_loop)
        score = _lat_score(m, mi, specs)
        one_crossing = abs(m.crossover - wc) <= 1e-3 * wc
        stable = bool(ok or k == 0) and lp.is_stable()[0]
        cand = dict(K_e=K, w_z=wz, w_p=wp, w_c=wc, margins=m, input=mi, need_deg=need,
                    capped=capped, steps=k, score=score, stable=stable)
        if first is None:
            first = cand
        if stable and one_crossing and score >= -1e-6:
            best = cand
            break
        if best is None or score > best["score"]:
            best = cand
        k += 1
    if best is not None and not best["stable"]:
        lp = replace(yaw_loops, K_e=best["K_e"], w_z=best["w_z"], w_p=best["w_p"])
        best["margins"] = margins(lp.lateral(GRID_W), GRID_W, lp.lateral)
        best["input"] = margins(lp.input_loop(GRID_W), GRID_W, lp.input_loop)
        best["score"] = _lat_score(best["margins"], best["input"], specs)
        if not lp.is_stable()[0]:
            best = None
    if best is None:
        raise DesignError(
            f"lateral loop: no R_e = K_e (s + w_z)^2/(s (s + w_p)^2) with f_p/f_z <= "
            f"{specs.max_lead_ratio:g} stabilises the loop with crossover in "
            f"[{specs.relax_floor * f0:.3g}, {f0:g}] Hz at v = {yaw_loops.v:g} m/s, "
            f"mu = {yaw_loops.mu:g}"
        )
    met = best["score"] >= -1e-6
    if best["steps"] > 0 or not met:
        fm, fi = first["margins"], first["input"]
        why = []
        if first["capped"]:
            why.append(f"R_e would need {first['need_deg']:.0f} deg of lead, more than the "
                       f"{_lead_cap_deg(specs.max_lead_ratio):.0f} deg of f_p/f_z <= "
                       f"{specs.max_lead_ratio:g}")
        if fm.phase_margin_deg < pm_spec - 1e-6:
            why.append(f"lateral PM {fm.phase_margin_deg:.1f} deg")
        if fi.phase_margin_deg < specs.input_phase_margin_deg - 1e-6:
            why.append(f"input-loop PM {fi.phase_margin_deg:.1f} < "
                       f"{specs.input_phase_margin_deg:g} deg")
        if fi.gain_margin_db < specs.input_gain_margin_db - 1e-6:
            why.append(f"input-loop GM {fi.gain_margin_db:.1f} < "
                       f"{specs.input_gain_margin_db:g} dB")
        m, mi = best["margins"], best["input"]
        notes.append(
            f"lateral loop relaxed: at {f0:g} Hz with {pm_spec:g} deg PM "
            f"({'; '.join(why) or 'several crossovers'}); rule: lateral crossover lowered in "
            f"steps of {100 * specs.relax_step:g} % (floor {100 * specs.relax_floor:g} %) until "
            f"the lateral PM and the input-loop PM/GM specs hold, else the best compromise is "
            f"kept: {hz(best['w_c']):.3f} Hz, lateral PM {m.phase_margin_deg:.1f} deg, input "
            f"PM {mi.phase_margin_deg:.1f} deg, GM {mi.gain_margin_db:.1f} dB"
            + ("" if met else " (specs NOT all met)")
        )
    return best


def lateral_summary(loops: CPCLoops, K_e_ref: float, v_ref: float) -> dict:
    """K_e, f_z, f_p and the lateral loop's crossover and margins (yaw loop closed)."""
    m = margins(loops.lateral(GRID_W), GRID_W, loops.lateral)
    return {
        "K_e": loops.K_e,
        "K_e_ref": K_e_ref,
        "v_ref": v_ref,
        "f_z_hz": hz(loops.w_z),
        "f_p_hz": hz(loops.w_p),
        "crossover_hz": hz(m.crossover),
        "crossovers_hz": [hz(x) for x in m.crossovers],
        "phase_margin_deg": m.phase_margin_deg,
        "gain_margin_db": m.gain_margin_db,
        "lower_gain_margin_db": m.lower_gain_margin_db,
    }


def input_summary(loops: CPCLoops) -> dict:
    """Margins of the whole loop broken at the steering command, and Pade-5 stability."""
    m = margins(loops.input_loop(GRID_W), GRID_W, loops.input_loop)
    stable, re_max = loops.is_stable()
    return {
        "crossover_hz": hz(m.crossover),
        "crossovers_hz": [hz(x) for x in m.crossovers],
        "phase_margin_deg": m.phase_margin_deg,
        "gain_margin_db": m.gain_margin_db,
        "lower_gain_margin_db": m.lower_gain_margin_db,
        "stable": stable,
        "max_pole_real": re_max,
    }


# ------------------------------------------------------------------------------------ design
def design_cpc(vehicle, actuator=None, v: float = 25.0, mu: float = 1.0,
               specs: CPCSpecs | None = None) -> CPCDesign:
    """Design R_r, T_r, f_bw and R_e at speed v [m/s] and friction mu (Sec. II-B, eq. 5-11)."""
    vehicle = as_vehicle(vehicle)
    actuator = as_actuator(actuator)
    v = check_speed(v)
    mu = check_mu(mu)
    if specs is None:
        specs = CPCSpecs()
    if not isinstance(specs, CPCSpecs):
        raise DesignError(f"specs must be CPCSpecs, got {specs!r}")
    # a design is immutable and takes ~1-3 s: runs, sweeps and validations at one speed and
    # friction share it (swerve.control.design.cache, also across processes)
    from swerve.control.design.cache import cached

    return cached("cpc", (vehicle, actuator, v, mu, specs),
                  lambda: _design(vehicle, actuator, v, mu, specs))


def _design(vehicle, actuator, v: float, mu: float, specs: CPCSpecs) -> CPCDesign:
    notes: list[str] = [SCHEDULE_NOTE]

    y = _design_yaw(vehicle, actuator, v, mu, specs)
    yl = CPCLoops(vehicle, actuator, v, mu, y["kp"], y["ki"], y["leak"], y["lead_zero"],
                  y["lead_pole"])
    ys = yaw_summary(yl)
    ys["zero_ratio"] = y["zero_ratio"]
    ys["lead_ratio"] = y["lead_ratio"]
    binding = ("gain margin" if ys["gain_margin_db"] - specs.gain_margin_db
               < (ys["phase_margin_deg"] - specs.phase_margin_deg) / 3.0 else "phase margin")
    ys["binding_spec"] = binding
    notes.append(
        f"yaw loop: highest crossover with PM >= {specs.phase_margin_deg:g} deg and GM >= "
        f"{specs.gain_margin_db:g} dB over PI zero ratios z/w_c in [0.5, 20] (17, log-spaced)"
        f"{' and lead ratios ' + str(LEAD_RATIOS) if specs.lead else ''}"
        + (f", with and without a low-frequency boost (s/z+1)/(s/p+1), z = {LAG_CORNER:g} w_c, "
           f"p/z in (1/1.5, 1/2, 1/3), each at its highest crossover. A boost is kept only if "
           f"its worst yaw PM over {ROBUST_SPEED_RATIOS[0]:.2f}-{ROBUST_SPEED_RATIOS[-1]:.2f} x "
           f"the design speed and mu {ROBUST_MUS[0]:g}-{ROBUST_MUS[-1]:g} is no lower than the "
           f"plain PI's; then preferred: the half-band spec met (preview error at 0.5 f_bw < "
           f"{specs.half_band_error_ratio:g} x the no-preview error), then the widest f_bw"
           if specs.lag and not specs.lead else "")
        + f"; chosen z/w_c = {y['zero_ratio']:.2f}"
        + (f", boost p/z = {y['lead_ratio']:.3g}" if (y['lead_ratio'] or 1.0) < 1.0
           else ", no boost")
        + f"; binding: {binding}"
    )
    notes.append(
        f"integrator remedy: R_r = kp + ki/(s + leak), leak = {specs.leak_ratio:g} w_c = "
        f"{y['leak']:.3f} rad/s (yaw-loop DC gain ~{1 / specs.leak_ratio:.0f}, DC error "
        f"{100 * ys['dc_tracking_error']:.1f} % for the yaw loop alone); only R_e keeps a pure "
        f"integrator (zero steady-state error to a step belongs to the outer loop: with both "
        f"loops closed r -> v rho exactly), so a constant yaw-rate bias b leaves e_cg -> 0 "
        f"with bounded states "
        f"(R_r and R_e then hold opposite steering offsets of R_r(0) b = "
        f"{y['kp'] + y['ki'] / y['leak']:.1f} s x b)"
    )
    if specs.lead:
        plain = _design_yaw(vehicle, actuator, v, mu, replace(specs, lead=False))
        notes.append(
            f"lead requested: best p/z = {y['lead_ratio']:g} gives w_c = {hz(y['w_c']):.3f} Hz "
            f"against {hz(plain['w_c']):.3f} Hz for the plain PI (the lead raises the gain near "
            f"the phase crossover, where the {binding} binds)"
        )
    if ys["bandwidth_hz"] != ys["bandwidth_hz"]:  # nan
        raise DesignError("yaw-rate loop: closed loop never falls to -3 dB below 50 Hz")

    p = _design_preview(yl, specs, ys)
    ps = preview_summary(yl, p["T_r"], p["f_bw"], specs, p["band"], p["f_bw_preview"],
                         p["limited"])
    notes.append(
        f"preview: T_r from a least-squares fit of arg(G_rho^CL/G_rho) = -w T_r over "
        f"{p['band'][0]:g}-{p['band'][1]:.3f} Hz "
        + ("(upper edge iterated to f_bw)" if specs.fit_band_hz[1] is None else "(given)")
        + f"; f_bw = first f where |e^(s T_r) G_rho^CL - G_rho|/|G_rho| reaches "
        f"{specs.preview_error:g}"
        + ("" if specs.f_bw_cap == "none" else f" and at most the yaw loop's {specs.f_bw_cap} "
           f"({p['cap']:.3f} Hz)")
        + f"; limited by the {p['limited']}; F_rho outside G_rho^CL (eq. 9)"
    )
    if p["T_r_fit"] < 0.0:
        notes.append(
            f"preview time clamped to 0 (fit {p['T_r_fit']:.3f} s): at low speed the CoG's "
            f"kinematic side slip (beta = l_r rho) makes the lateral response lead the "
            f"curvature, and a preview can only read ahead (a negative T_r would start every "
            f"manoeuvre before it was planned); the lead is left to the lateral loop, and "
            f"f_bw is the preview-error bandwidth at T_r = 0"
        )
    if p["limited"] != "preview error":
        notes.append(
            f"f_bw capped at the yaw loop's {specs.f_bw_cap} ({p['cap']:.3f} Hz) below the "
            f"preview-error bandwidth ({p['f_bw_preview']:.3f} Hz): past the crossover "
            f"|L_r| < 1 and the feedback no longer acts, so the delay-like G_rho^CL there is "
            f"the open-loop model's, fed forward blindly (a slow actuator gives a longer but "
            f"cleaner delay, which the error criterion alone would reward)"
        )

    lat = _design_lateral(yl, specs, notes)
    ll = replace(yl, K_e=lat["K_e"], w_z=lat["w_z"], w_p=lat["w_p"])
    ls = lateral_summary(ll, lat["K_e"], v)
    ls["target_crossover_hz"] = specs.lateral_crossover_hz
    ls["relaxed"] = bool(lat["steps"] > 0 or lat["score"] < -1e-6)
    ls["specs_met"] = bool(lat["score"] >= -1e-6)
    notes.append(
        "lateral loop: designed on delta_e -> e_cg with the yaw loop closed; free parameter "
        "fixed by putting R_e's phase maximum at the crossover (w_c = sqrt(w_z w_p)); "
        "K_e(v) = K_e,ref v_ref / v (eq. 11), v_ref = the design speed"
    )
    ins = input_summary(ll)
    if not ins["stable"]:
        raise DesignError(
            f"closed loop (both loops, Pade-5 delay) is unstable at v = {v:g} m/s, mu = {mu:g}: "
            f"largest pole real part {ins['max_pole_real']:.3g} 1/s"
        )
    return CPCDesign(
        vehicle=vehicle, actuator=actuator, v=v, mu=mu, specs=specs,
        kp=y["kp"], ki=y["ki"], leak=y["leak"], lead_zero=y["lead_zero"],
        lead_pole=y["lead_pole"], T_r=p["T_r"], f_bw=p["f_bw"], T_min=1.0 / p["f_bw"],
        K_e_ref=lat["K_e"], f_z=hz(lat["w_z"]), f_p=hz(lat["w_p"]), v_ref=v,
        yaw_loop=ys, preview=ps, lateral_loop=ls, input_loop=ins, notes=notes,
    )


# ---------------------------------------------------------------------------------- analysis
def analyse(design: CPCDesign, v: float | None = None, mu: float | None = None,
            vehicle: VehicleParams | None = None, actuator: ActuatorParams | None = None) -> dict:
    """The design's fixed controller (K_e by eq. 11) on another plant: every summary block."""
    loops = design.loops(v, mu, vehicle, actuator)
    ys = yaw_summary(loops)
    T_r_fit = fit_preview_time(loops, tuple(design.preview.get("fit_band_hz",
                                                               (0.05, design.f_bw))))
    try:
        f_bw = preview_bandwidth(loops, design.T_r, design.specs.preview_error)
    except DesignError:
        f_bw = math.nan
    try:
        f_bw_refit = preview_bandwidth(loops, T_r_fit, design.specs.preview_error)
    except DesignError:
        f_bw_refit = math.nan
    return {
        "v": loops.v,
        "speed_kmh": loops.v * 3.6,
        "mu": loops.mu,
        "yaw_loop": ys,
        "preview": {"T_r_s": design.T_r, "valid_bandwidth_hz": f_bw,
                    "T_r_refit_s": T_r_fit, "valid_bandwidth_refit_hz": f_bw_refit},
        "lateral_loop": lateral_summary(loops, design.K_e_ref, design.v_ref),
        "input_loop": input_summary(loops),
    }


# ----------------------------------------------------------------------------------- summary
def _clean(x):
    """JSON-safe: numpy scalars -> float, inf/nan -> None, recursively."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


def design_summary_json(design: CPCDesign) -> dict:
    """The JSON summary of a design (CLI ``swerve design``); inf / nan margins become null."""
    a = design.actuator
    return _clean({
        "vehicle": design.vehicle.name,
        "speed_kmh": design.v * 3.6,
        "v": design.v,
        "mu": design.mu,
        "actuator": {"natural_freq_hz": a.natural_freq_hz, "damping": a.damping,
                     "delay_s": a.delay_s},
        "specs": design.specs.to_dict(),
        "yaw_loop": design.yaw_loop,
        "preview": design.preview,
        "lateral_loop": design.lateral_loop,
        "input_loop": design.input_loop,
        "steering": steering_summary(design),
        "notes": list(design.notes),
    })


def steering_summary(design: CPCDesign) -> dict:
    """What the road-wheel rate limit lets the planner ask (PlannerConfig.rho_rate_max)."""
    from swerve.control.design.steering import (
        STEER_RATE_USE,
        curvature_rate_limit,
        steer_rate_per_curvature_rate,
    )

    return {"max_steer_rate_radps": design.vehicle.max_steer_rate,
            "steer_rate_per_curvature_rate_radm": steer_rate_per_curvature_rate(design),
            "rate_use": STEER_RATE_USE, "rho_rate_max_1pms": curvature_rate_limit(design)}
