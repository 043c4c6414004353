"""Step 3 of the CPC design: the lateral-error loop R_e (eq. 10) scheduled with speed (eq. 11).

R_e = K_e (s + w_z)^2 / (s (s + w_p)^2) is designed on the loop from delta_e to e_cg with the
yaw-rate loop closed: crossover ``specs.lateral_crossover_hz`` with ``lateral_phase_margin_deg``,
R_e's phase extremum put at the crossover (w_c = sqrt(w_z w_p)). If that misses the lateral PM
or the input-loop PM / GM (the whole loop broken at the steering command), the crossover is
lowered by a rule. K_e is then scheduled as K_e(v) = K_e,ref v_ref / v (eq. 11).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from swerve.control.design.frequency import GRID_W, SEARCH_W, TWO_PI, Margins, margins, wrap_deg
from swerve.control.design.loops import CPCLoops, hz
from swerve.control.design.specs import CPCSpecs
from swerve.errors import DesignError


def scheduled_gain(K_e_ref: float, v_ref: float, v: float) -> float:
    """K_e(v) = K_e,ref v_ref / v (eq. 11)."""
    return K_e_ref * v_ref / v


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
    """Most phase lead [deg] R_e's double zero / double pole (eq. 10) gives with f_p/f_z cap."""
    return 2.0 * math.degrees(math.asin((max_ratio - 1.0) / (max_ratio + 1.0)))


def _lat_score(m: Margins, mi: Margins, specs: CPCSpecs) -> float:
    """>= 0 when the lateral PM and the input-loop PM / GM specs all hold (deg; dB x 3)."""
    return min(m.phase_margin_deg - specs.lateral_phase_margin_deg,
               mi.phase_margin_deg - specs.input_phase_margin_deg,
               3.0 * (mi.gain_margin_db - specs.input_gain_margin_db))


def _candidate(yaw_loops: CPCLoops, specs: CPCSpecs, k: int, wc: float) -> tuple[dict, bool]:
    """R_e (eq. 10) for crossover wc at relaxation step k, measured; and one crossing only?"""
    pc = complex(yaw_loops.lateral_plant(np.array([wc]))[0])
    K, wz, wp, capped, need = _lateral_at(pc, wc, specs.lateral_phase_margin_deg,
                                          specs.max_lead_ratio)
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
    return cand, one_crossing


def _relax(yaw_loops: CPCLoops, specs: CPCSpecs) -> tuple[dict | None, dict | None]:
    """(best, first) R_e: crossover lowered by relax_step down to relax_floor until specs hold."""
    f0 = specs.lateral_crossover_hz
    best, first = None, None
    k = 0
    while True:
        f = f0 * (1.0 - specs.relax_step) ** k
        if f < specs.relax_floor * f0 * (1.0 - 1e-9):
            break
        cand, one_crossing = _candidate(yaw_loops, specs, k, TWO_PI * f)
        if first is None:
            first = cand
        if cand["stable"] and one_crossing and cand["score"] >= -1e-6:
            best = cand
            break
        if best is None or cand["score"] > best["score"]:
            best = cand
        k += 1
    return best, first


def _remeasured(yaw_loops: CPCLoops, specs: CPCSpecs, best: dict) -> dict | None:
    """The compromise R_e measured exactly and checked for stability (None: unstable)."""
    lp = replace(yaw_loops, K_e=best["K_e"], w_z=best["w_z"], w_p=best["w_p"])
    best["margins"] = margins(lp.lateral(GRID_W), GRID_W, lp.lateral)
    best["input"] = margins(lp.input_loop(GRID_W), GRID_W, lp.input_loop)
    best["score"] = _lat_score(best["margins"], best["input"], specs)
    if not lp.is_stable()[0]:
        return None
    return best


def _relaxed_note(first: dict, best: dict, specs: CPCSpecs, met: bool) -> str:
    """Why the lateral loop was relaxed, the rule, and what was kept."""
    f0 = specs.lateral_crossover_hz
    pm_spec = specs.lateral_phase_margin_deg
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
    return (
        f"lateral loop relaxed: at {f0:g} Hz with {pm_spec:g} deg PM "
        f"({'; '.join(why) or 'several crossovers'}); rule: lateral crossover lowered in "
        f"steps of {100 * specs.relax_step:g} % (floor {100 * specs.relax_floor:g} %) until "
        f"the lateral PM and the input-loop PM/GM specs hold, else the best compromise is "
        f"kept: {hz(best['w_c']):.3f} Hz, lateral PM {m.phase_margin_deg:.1f} deg, input "
        f"PM {mi.phase_margin_deg:.1f} deg, GM {mi.gain_margin_db:.1f} dB"
        + ("" if met else " (specs NOT all met)")
    )


def design_lateral_loop(yaw_loops: CPCLoops, specs: CPCSpecs, notes: list[str]) -> dict:
    """K_e, f_z, f_p of R_e (eq. 10) for the lateral crossover and PM (relaxed by a rule)."""
    best, first = _relax(yaw_loops, specs)
    if best is not None and not best["stable"]:
        best = _remeasured(yaw_loops, specs, best)
    if best is None:
        f0 = specs.lateral_crossover_hz
        raise DesignError(
            f"lateral loop: no R_e = K_e (s + w_z)^2/(s (s + w_p)^2) with f_p/f_z <= "
            f"{specs.max_lead_ratio:g} stabilises the loop with crossover in "
            f"[{specs.relax_floor * f0:.3g}, {f0:g}] Hz at v = {yaw_loops.v:g} m/s, "
            f"mu = {yaw_loops.mu:g}"
        )
    met = best["score"] >= -1e-6
    if best["steps"] > 0 or not met:
        notes.append(_relaxed_note(first, best, specs, met))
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


def lateral_loop_step(yaw_loops: CPCLoops, specs: CPCSpecs, v: float,
                      notes: list[str]) -> tuple[dict, CPCLoops, dict]:
    """Step 3 (eq. 10-11): R_e on the closed yaw loop, both loops, their summary; notes added."""
    lat = design_lateral_loop(yaw_loops, specs, notes)
    ll = replace(yaw_loops, K_e=lat["K_e"], w_z=lat["w_z"], w_p=lat["w_p"])
    ls = lateral_summary(ll, lat["K_e"], v)
    ls["target_crossover_hz"] = specs.lateral_crossover_hz
    ls["relaxed"] = bool(lat["steps"] > 0 or lat["score"] < -1e-6)
    ls["specs_met"] = bool(lat["score"] >= -1e-6)
    notes.append(
        "lateral loop: designed on delta_e -> e_cg with the yaw loop closed; free parameter "
        "fixed by putting R_e's phase maximum at the crossover (w_c = sqrt(w_z w_p)); "
        "K_e(v) = K_e,ref v_ref / v (eq. 11), v_ref = the design speed"
    )
    return lat, ll, ls


__all__ = ["design_lateral_loop", "input_summary", "lateral_loop_step", "lateral_summary",
           "scheduled_gain"]
