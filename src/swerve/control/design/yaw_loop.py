"""Step 1 of the CPC design: the yaw-rate loop R_r by loop shaping (Sec. II-B-1, Fig. 3).

R_r = kp + ki/(s + leak) is a PI whose integrator leaks at ``leak_ratio`` w_c (only R_e keeps
a pure integrator), optionally in series with a lead centred on the crossover or a
low-frequency boost (s/z + 1)/(s/p + 1), p < z. It is shaped on r/delta with the actuator's
exact delay: the highest crossover w_c meeting the PM and GM specs over a grid of PI zeros
z = n w_c, bisected, then stepped down until the exact margins hold. A boost is kept only if
it costs no robustness over a speed x friction grid, then by its preview quality (eq. 9).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from swerve.control.design.frequency import (
    GRID_W,
    SEARCH_W,
    TWO_PI,
    Margins,
    bandwidth_3db,
    margins,
    peak,
    plant_response,
)
from swerve.control.design.loops import CPCLoops, hz
from swerve.control.design.preview import design_preview, preview_summary
from swerve.control.design.specs import CPCSpecs
from swerve.errors import DesignError
from swerve.vehicle.linear import V_MIN, single_track_matrices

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
N_BISECT = 25
"""Bisections between the highest scanned crossover meeting the specs and the next one."""
N_STEP_DOWN = 40
"""At most this many 0.2 % steps down in w_c until the exact margins meet the specs."""


# ------------------------------------------------------------------------------- R_r shape
def _lead(w: np.ndarray, zl: float | None, pl: float | None):
    """R_r's series term (s/zl + 1)/(s/pl + 1) at s = j w (ones without one)."""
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


def _series_ratios(specs: CPCSpecs) -> tuple[float, ...]:
    """Series-term ratios tried: leads if asked, else plain (1.0) and the boosts if allowed."""
    alphas = LEAD_RATIOS if specs.lead else (1.0,)
    if specs.lag and not specs.lead:
        alphas = (1.0, *LAG_RATIOS)
    return alphas


# ------------------------------------------------------------------------------ the search
class _YawSearch:
    """The loop-shaping search on one plant: L_r on SEARCH_W for R_r built at a crossover."""

    def __init__(self, vehicle, actuator, v: float, mu: float, specs: CPCSpecs) -> None:
        """The plant with actuator on SEARCH_W; no crossover tried yet."""
        self.vehicle, self.actuator, self.v, self.mu, self.specs = vehicle, actuator, v, mu, specs
        self.w = SEARCH_W
        self.s = 1j * self.w
        _, pr, _ = plant_response(vehicle, v, mu, self.w)
        self.gp = actuator.frequency_response(self.w) * pr
        self._gp_at: dict[float, complex] = {}  # plant at each crossover tried (shared by n)
        self.best_pm, self.best_gm = -math.inf, -math.inf  # for the error message

    def gains(self, wc: float, n: float, alpha: float):
        """R_r's (kp, ki, leak, zl, pl) for crossover wc, PI zero n wc, series ratio alpha."""
        g = self._gp_at.get(wc)
        if g is None:
            xa = np.array([wc])
            g = self._gp_at[wc] = complex(self.actuator.frequency_response(xa)[0]
                                          * plant_response(self.vehicle, self.v, self.mu, xa)[1][0])
        return pi_for_crossover(self.vehicle, self.actuator, self.v, self.mu, wc, n,
                                self.specs.leak_ratio, alpha, g)

    def loop(self, c) -> np.ndarray:
        """L_r = R_r G_act G_r on SEARCH_W for gains c."""
        kp, ki, leak, zl, pl = c
        return (kp + ki / (self.s + leak)) * _lead(self.w, zl, pl) * self.gp

    def margins(self, c) -> Margins:
        """Margins of L_r on SEARCH_W for gains c."""
        return margins(self.loop(c), self.w)

    def slack(self, m: Margins) -> float:
        """>= 0 when PM and GM (dB x 3) meet the specs with a stable closed loop (else -inf)."""
        # Nyquist: L is stable (checked first), so no crossing of the real axis left of -1
        # (lower_gain_margin_db = inf) means no encirclement of -1, i.e. a stable closed loop
        if not m.crossovers or math.isfinite(m.lower_gain_margin_db):
            return -math.inf
        return min(m.phase_margin_deg - self.specs.phase_margin_deg,
                   3.0 * (m.gain_margin_db - self.specs.gain_margin_db))

    def record(self, m: Margins) -> None:
        """Keep the best PM with the GM met and the best GM with the PM met (error message)."""
        if m.gain_margin_db >= self.specs.gain_margin_db:
            self.best_pm = max(self.best_pm, m.phase_margin_deg)
        if m.phase_margin_deg >= self.specs.phase_margin_deg:
            self.best_gm = max(self.best_gm, m.gain_margin_db)

    def exact_loop(self, c):
        """L_r(j x) for gains c on any frequencies x, exact delay (for brentq margins)."""
        kp, ki, leak, zl, pl = c
        vehicle, actuator, v, mu = self.vehicle, self.actuator, self.v, self.mu

        def f(x):
            """L_r(j x)."""
            xa = np.asarray(x, dtype=float)
            return ((kp + ki / (1j * xa + leak)) * _lead(xa, zl, pl)
                    * actuator.frequency_response(xa) * plant_response(vehicle, v, mu, xa)[1])
        return f


def _check_open_loop_stable(vehicle, v: float, mu: float) -> None:
    """The Nyquist-based search needs a stable single-track plant (eq. 1): else DesignError."""
    A, _ = single_track_matrices(vehicle, v, mu)
    if np.max(np.linalg.eigvals(A).real) >= 0.0:
        raise DesignError(
            f"yaw-rate loop: the single-track model of {vehicle.name} is open-loop unstable at "
            f"v = {v:g} m/s, mu = {mu:g} (oversteer beyond its critical speed); the Nyquist-"
            f"based design assumes a stable plant"
        )


def _highest_crossover(search: _YawSearch, scan: np.ndarray, n: float, alpha: float):
    """Highest w_c of the scan meeting the specs, bisected towards the next (None: none does)."""
    ok = []
    for wc in scan:
        m = search.margins(search.gains(wc, n, alpha))
        ok.append(search.slack(m) >= 0.0)
        search.record(m)
    idx = np.nonzero(ok)[0]
    if idx.size == 0:
        return None
    k = int(idx[-1])
    lo = scan[k]
    if k < len(scan) - 1:
        hi = scan[k + 1]
        for _ in range(N_BISECT):
            mid = math.sqrt(lo * hi)
            if search.slack(search.margins(search.gains(mid, n, alpha))) >= 0.0:
                lo = mid
            else:
                hi = mid
    return lo


def _candidates(search: _YawSearch) -> list[tuple]:
    """(crossover, w_c, n, alpha, gains) at each (series ratio, PI zero ratio)'s best w_c."""
    specs = search.specs
    scan = TWO_PI * np.logspace(math.log10(specs.min_crossover_hz),
                                math.log10(specs.max_crossover_hz), N_SCAN)
    found: list[tuple] = []
    for alpha in _series_ratios(specs):
        for n in ZERO_RATIOS:
            if n <= specs.leak_ratio:
                continue
            lo = _highest_crossover(search, scan, n, alpha)
            if lo is None:
                continue
            c = search.gains(lo, n, alpha)
            found.append((search.margins(c).crossover, lo, n, alpha, c))
    return found


def _prefer_boost(search: _YawSearch, best: tuple, boosts: list[tuple]) -> tuple:
    """A boost instead of ``best`` if it loses no robustness, ranked by preview quality (eq. 9)."""
    # with a boost the PI keeps the loop's gain up inside the preview band. The candidate
    # kept: no robustness lost (worst yaw PM over the speed x friction grid at least the
    # plain PI's), then the half-band tracking spec met, then the widest valid bandwidth
    vehicle, actuator, v, mu, specs = (search.vehicle, search.actuator, search.v, search.mu,
                                       search.specs)

    def score(f):
        """(half-band spec met, f_bw, crossover): higher is better."""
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
            return f
    return best


def _choose(search: _YawSearch, found: list[tuple]) -> tuple | None:
    """The highest crossover (plain PI unless a lead is asked), then perhaps a boost."""
    specs = search.specs
    plain = [f for f in found if f[3] == 1.0]
    best = None
    for cand in (found if specs.lead else plain):
        if best is None or cand[0] > best[0] * (1.0 + 1e-9):
            best = cand
    boosts = [f for f in found if f[3] < 1.0]
    if boosts and best is not None:
        best = _prefer_boost(search, best, boosts)
    return best


def _no_yaw_loop(search: _YawSearch) -> DesignError:
    """The error when no R_r in the searched crossover range meets PM and GM together."""
    specs, v, mu = search.specs, search.v, search.mu
    return DesignError(
        f"yaw-rate loop: no R_r = kp + ki/(s + leak){' with lead' if specs.lead else ''} "
        f"with crossover in [{specs.min_crossover_hz:g}, {specs.max_crossover_hz:g}] Hz meets "
        f"PM >= {specs.phase_margin_deg:g} deg and GM >= {specs.gain_margin_db:g} dB together "
        f"at v = {v:g} m/s, mu = {mu:g} (best PM with the GM met: {search.best_pm:.1f} deg; best "
        f"GM with the PM met: {search.best_gm:.1f} dB)"
    )


def _step_down(search: _YawSearch, wc: float, n: float, alpha: float, c):
    """(w_c, gains) lowered by 0.2 % steps until the exact margins (brentq) meet the specs."""
    specs = search.specs
    for _ in range(N_STEP_DOWN):
        f = search.exact_loop(c)
        m = margins(f(GRID_W), GRID_W, f)
        if (m.phase_margin_deg >= specs.phase_margin_deg - 1e-6
                and m.gain_margin_db >= specs.gain_margin_db - 1e-6):
            break
        wc *= 0.998
        c = search.gains(wc, n, alpha)
    return wc, c


def design_yaw_loop(vehicle, actuator, v: float, mu: float, specs: CPCSpecs) -> dict:
    """R_r by loop shaping (Sec. II-B-1): highest w_c meeting PM and GM, PI zero n w_c."""
    _check_open_loop_stable(vehicle, v, mu)
    search = _YawSearch(vehicle, actuator, v, mu, specs)
    best = _choose(search, _candidates(search))
    if best is None:
        raise _no_yaw_loop(search)
    _, wc, n, alpha, c = best
    # exact margins (brentq on the exact response); step down if the grid was optimistic
    wc, c = _step_down(search, wc, n, alpha, c)
    kp, ki, leak, zl, pl = c
    return dict(kp=kp, ki=ki, leak=leak, lead_zero=zl, lead_pole=pl, w_c=wc, zero_ratio=n,
                lead_ratio=alpha if alpha != 1.0 else None)


# ---------------------------------------------------------------------- boost's measures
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
        pv = design_preview(loops, specs, yaw_summary(loops))
    except DesignError:
        return 0.0, math.inf
    f_bw, T_r = float(pv["f_bw"]), float(pv["T_r"])
    if not f_bw > 0.0:
        return 0.0, math.inf
    return f_bw, preview_summary(loops, T_r, f_bw, specs)["half_band_error_ratio"]


# ------------------------------------------------------------------------------- summary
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


def _binding_spec(ys: dict, specs: CPCSpecs) -> str:
    """The yaw-loop spec with the least slack (GM in dB counted x 3 against PM in deg)."""
    return ("gain margin" if ys["gain_margin_db"] - specs.gain_margin_db
            < (ys["phase_margin_deg"] - specs.phase_margin_deg) / 3.0 else "phase margin")


def _search_note(specs: CPCSpecs, y: dict, binding: str) -> str:
    """How R_r was searched and what was chosen."""
    return (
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


def _integrator_note(specs: CPCSpecs, y: dict, ys: dict) -> str:
    """Why R_r's integrator leaks and what that leaves to R_e."""
    return (
        f"integrator remedy: R_r = kp + ki/(s + leak), leak = {specs.leak_ratio:g} w_c = "
        f"{y['leak']:.3f} rad/s (yaw-loop DC gain ~{1 / specs.leak_ratio:.0f}, DC error "
        f"{100 * ys['dc_tracking_error']:.1f} % for the yaw loop alone); only R_e keeps a pure "
        f"integrator (zero steady-state error to a step belongs to the outer loop: with both "
        f"loops closed r -> v rho exactly), so a constant yaw-rate bias b leaves e_cg -> 0 "
        f"with bounded states "
        f"(R_r and R_e then hold opposite steering offsets of R_r(0) b = "
        f"{y['kp'] + y['ki'] / y['leak']:.1f} s x b)"
    )


def yaw_loop_step(vehicle, actuator, v: float, mu: float, specs: CPCSpecs,
                  notes: list[str]) -> tuple[dict, CPCLoops, dict]:
    """Step 1 (Sec. II-B-1): R_r's gains, its closed loop and summary; notes appended."""
    y = design_yaw_loop(vehicle, actuator, v, mu, specs)
    yl = CPCLoops(vehicle, actuator, v, mu, y["kp"], y["ki"], y["leak"], y["lead_zero"],
                  y["lead_pole"])
    ys = yaw_summary(yl)
    ys["zero_ratio"] = y["zero_ratio"]
    ys["lead_ratio"] = y["lead_ratio"]
    binding = _binding_spec(ys, specs)
    ys["binding_spec"] = binding
    notes.append(_search_note(specs, y, binding))
    notes.append(_integrator_note(specs, y, ys))
    if specs.lead:
        plain = design_yaw_loop(vehicle, actuator, v, mu, replace(specs, lead=False))
        notes.append(
            f"lead requested: best p/z = {y['lead_ratio']:g} gives w_c = {hz(y['w_c']):.3f} Hz "
            f"against {hz(plain['w_c']):.3f} Hz for the plain PI (the lead raises the gain near "
            f"the phase crossover, where the {binding} binds)"
        )
    if ys["bandwidth_hz"] != ys["bandwidth_hz"]:  # nan
        raise DesignError("yaw-rate loop: closed loop never falls to -3 dB below 50 Hz")
    return y, yl, ys


__all__ = ["LAG_CORNER", "LAG_RATIOS", "LEAD_RATIOS", "N_SCAN", "ROBUST_MUS",
           "ROBUST_SPEED_RATIOS", "ZERO_RATIOS", "design_yaw_loop", "pi_for_crossover",
           "preview_quality", "yaw_loop_step", "yaw_summary"]
