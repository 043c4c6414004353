"""A run summary's key numbers as words with units: the rows of report.html's key table.

:func:`key_lines` reads a ``swerve run`` summary dict (every key optional) and returns
``(label, text, css_class)`` rows, e.g. ``("clearance", "min clearance 0.19 m, planned
0.30 m", "")``; a missing value leaves its row out or reads "none", never "None". A row whose
class is ``"disagree"`` (the two oracles differ) is rendered red by
:func:`swerve.report.html.write_report`.
"""

from __future__ import annotations

import math
import numbers

Line = tuple[str, str, str]

DISAGREE = "disagree"
"""css class of the row saying that the two oracles differ."""
NOTE = "note"
"""css class of an explanatory note row."""

_OUTCOMES = {
    "avoided": "avoided",
    "braked": "braked",
    "collision": "collision",
    "no_threat": "no threat",
    "lost_control": "lost control: the car spun or left the road",
    "plant_error": "no verdict: the plant left its modelled range",
}
_VERDICTS = {"avoid": "evasive steering", "brake": "braking", "no_threat": "no threat"}
_ENDED_BY = {
    "duration": "end of the scenario duration",
    "map_end": "end of the mapped road",
    "recording_end": "end of the recorded obstacle data",
    "standstill": "the ego car at a standstill",
    "passed": "the ego car past the obstacle (a sweep point)",
    "plant_error": "the plant left its modelled range",
    "lost_control": "the car spun (it faced across its path)",
}
_FOLLOWER_NOTE = ("recorded followers in a replay do not react to the ego car: a car that "
                  "brakes or swerves in front of one is struck from behind by its recording")


def key_lines(summary: dict) -> list[Line]:
    """(label, text, css_class) rows of a run summary, the key numbers in words with units."""
    s = summary if isinstance(summary, dict) else {}
    rows: list[Line | None] = [
        _outcome(s),
        _clearance(s),
        _road(s),
        _tracking(s),
        _ttc(s),
        _last_points(s),
        _lateral(s),
        _plans(s),
        _controller(s),
        _plant(s),
        _ended(s),
    ]
    collisions = _collisions(s)
    rows.extend(("collision", _collision_text(c), "") for c in collisions)
    if any(c.get("kind") == "struck_from_behind" for c in collisions):
        rows.append(("note", _FOLLOWER_NOTE, NOTE))
    rows.extend(_oracle_lines(s))
    rows.extend(("warning", str(w), DISAGREE) for w in s.get("warnings") or ())
    return [r for r in rows if r is not None]


# numbers ------------------------------------------------------------------------------------
def _num(v) -> float | None:
    """A finite real number, else None (bools and strings are not numbers here)."""
    if isinstance(v, bool) or not isinstance(v, numbers.Real):  # numpy scalars too
        return None
    x = float(v)
    return x if math.isfinite(x) else None


def _q(v, unit: str, digits: int = 2) -> str:
    """``v`` with its unit ("0.19 m"), or "none"."""
    x = _num(v)
    return "none" if x is None else f"{x:.{digits}f} {unit}"


def _has(s: dict, *keys: str) -> bool:
    return any(s.get(k) is not None for k in keys)


def _sub(d, key: str) -> dict:
    v = d.get(key) if isinstance(d, dict) else None
    return v if isinstance(v, dict) else {}


def _word(v) -> str:
    return str(v).replace("_", " ")


def _at(t) -> str:
    """" at 1.23 s", or "" without a time."""
    x = _num(t)
    return "" if x is None else f" at {x:.2f} s"


def _obstacle(oid) -> str:
    return "" if oid is None or isinstance(oid, dict | list) else f" obstacle {oid}"


# rows -----------------------------------------------------------------------------------------
def _outcome(s: dict) -> Line | None:
    if not _has(s, "outcome", "verdict", "policy"):
        return None
    out = s.get("outcome")
    parts = []
    if out is not None:
        text = _OUTCOMES.get(out, _word(out))
        if out == "avoided" and s.get("side") is not None:
            text += f" by steering {_word(s['side'])}"
        parts.append(text)
    if s.get("verdict") is not None:
        parts.append(f"last plan: {_VERDICTS.get(s['verdict'], _word(s['verdict']))}")
    if s.get("policy") is not None:
        parts.append(f"{_word(s['policy'])} policy")
    released = [x for x in (_num(t) for t in s.get("brake_released_s") or ()) if x is not None]
    if released:
        parts.append("brake released at " + ", ".join(f"{x:.2f} s" for x in released)
                     + " (down to the threat's speed)")
    return ("outcome", ", ".join(parts), "")


def _clearance(s: dict) -> Line | None:
    planned = _num(_sub(s, "planner").get("y_safe_m"))
    if planned is None:
        planned = _num(s.get("y_safe_m"))
    if "min_clearance_m" not in s and planned is None:
        return None
    text = f"min clearance {_q(s.get('min_clearance_m'), 'm')}"
    if planned is not None:
        text += f", planned {planned:.2f} m"
        margin = _num(s.get("tracking_margin_m"))
        if margin is not None and margin > 0.0:
            text += f" beyond a {margin:.2f} m tracking margin"
    return ("clearance", text, "")


def _road(s: dict) -> Line | None:
    if "road_departure_m" not in s:
        return None
    d = _num(s.get("road_departure_m"))
    if d is None:
        return ("road", "road departure: none computed", "")
    if d > 0.0:
        return ("road", f"left the road limits by {d:.2f} m", "")
    return ("road", "stayed inside the road limits", "")


def _tracking(s: dict) -> Line | None:
    if not ("max_tracking_error_m" in s or "rms_tracking_error_m" in s):
        return None
    text = (f"max tracking error {_q(s.get('max_tracking_error_m'), 'm', 3)}, "
            f"RMS {_q(s.get('rms_tracking_error_m'), 'm', 3)}")
    if s.get("controller") is not None:
        text += f" ({s['controller']})"
    if _num(s.get("predicted_tracking_error_m")) is not None:
        text += (f"; predicted {_q(s.get('predicted_tracking_error_m'), 'm', 3)} (linear "
                 f"closed loop)")
    return ("tracking", text, "")


def _ttc(s: dict) -> Line | None:
    if "ttc_s" not in s:
        return None
    t = _num(s.get("ttc_s"))
    if t is None:
        return ("time to collision", "none (no threat on a collision course)", "")
    return ("time to collision", f"{t:.2f} s at the first plan", "")


def _last_points(s: dict) -> Line | None:
    keys = ("last_point_to_brake_m", "last_point_to_steer_m")
    if not any(k in s for k in keys):
        return None
    if not _has(s, *keys):
        return ("last points", "none (no threat on a collision course)", "")
    return ("last points", f"last point to brake {_q(s.get(keys[0]), 'm', 1)}, "
                           f"to steer {_q(s.get(keys[1]), 'm', 1)}", "")


def _lateral(s: dict) -> Line | None:
    if not ("peak_lateral_accel_g" in s or "peak_sideslip_deg" in s):
        return None
    return ("lateral", f"peak lateral acceleration {_q(s.get('peak_lateral_accel_g'), 'g')}, "
                       f"peak side slip {_q(s.get('peak_sideslip_deg'), 'deg', 1)}", "")


def _plans(s: dict) -> Line | None:
    if not ("replans" in s or "plan_latency_us" in s):
        return None
    parts = []
    n = _num(s.get("replans"))
    if n is not None:
        n = int(n)
        parts.append("no re-plans" if n == 0 else f"{n} re-plan{'' if n == 1 else 's'}")
    lat = _sub(s, "plan_latency_us")
    med, mx = _num(lat.get("median")), _num(lat.get("max"))
    if med is None and mx is None:
        if "plan_latency_us" in s:
            parts.append("plan latency none (no plan made)")
    else:
        parts.append(f"plan latency median {_q(med, 'us', 0)}, max {_q(mx, 'us', 0)}")
    return ("plans", ", ".join(parts) or "none", "")


def _controller(s: dict) -> Line | None:
    if not ("T_min_s" in s or "T_r_s" in s):
        return None
    text = f"T_min {_q(s.get('T_min_s'), 's', 3)}, T_r {_q(s.get('T_r_s'), 's', 3)}"
    u = _num(s.get("accel_ceiling"))
    if u is not None:
        v = s.get("accel_ceiling_validated")
        how = ("the paper's budget" if not (isinstance(v, dict) and "plant" in v) else
               f"validated on the {v['plant']} plant" if v.get("holds", True) else
               f"NOT validated on the {v['plant']} plant: the margin misses there")
        text += f"; planner ceiling {u:.2f} x mu g ({how})"
    return ("controller", text, "")


def _plant(s: dict) -> Line | None:
    p = s.get("plant")
    if p is None or isinstance(p, dict | list):
        return None
    return ("plant", f"{p} model", "")


def _ended(s: dict) -> Line | None:
    by = s.get("ended_by")
    if not isinstance(by, str) or not by:
        return None
    text = _ENDED_BY.get(by, _word(by))
    t = _num(s.get("duration_s"))
    if t is not None:
        text += f" at {t:.1f} s"
    err = s.get("plant_error")
    if by == "plant_error" and isinstance(err, str) and err:
        text += f" ({' '.join(err.split())})"
    return ("run ended", text, "")


def _collisions(s: dict) -> list[dict]:
    cs = s.get("collisions")
    if not isinstance(cs, list):
        return []
    cs = [c for c in cs if isinstance(c, dict)]
    return sorted(cs, key=lambda c: (_num(c.get("t_s")) is None, _num(c.get("t_s")) or 0.0))


def _collision_text(c: dict) -> str:
    oid = _obstacle(c.get("obstacle_id")) or " an obstacle"
    kind = c.get("kind")
    if kind == "struck_from_behind":
        text = f"struck from behind by{oid}"
    elif kind == "side":
        text = f"side contact with{oid}"
    elif kind == "front":
        text = f"ran into{oid}"
    else:
        text = f"collision with{oid}" + (f" ({_word(kind)})" if isinstance(kind, str) else "")
    text += _at(c.get("t_s"))
    v = _num(c.get("relative_speed_mps"))
    if v is not None:
        text += f", {v:.1f} m/s relative"
    return text


# oracles ----------------------------------------------------------------------------------------
def _swerve_collision(s: dict) -> str:
    """swerve's own collision finding: "collision with obstacle 3 at 1.23 s"."""
    cs = _collisions(s)
    if cs:
        return f"collision with{_obstacle(cs[0].get('obstacle_id'))}{_at(cs[0].get('t_s'))}"
    return f"collision{_at(s.get('first_contact_s'))}"


def _swerve_off_road(s: dict) -> str:
    d = _num(s.get("road_departure_m"))
    return "off the road" + (f" by {d:.2f} m" if d is not None and d > 0.0 else "")


def _cr_collision(o: dict) -> str:
    c = _sub(_sub(o, "commonroad"), "collision")
    oid = c.get("swerve_obstacle_id", c.get("obstacle_id"))  # a built scenario: swerve's id
    return f"contact with{_obstacle(oid)}{_at(c.get('first_contact_s'))}"


INSIDE_LANELETS_M = 0.05
"""A footprint this far [m] inside the lanelets' union that the checker has off the road met a
piece of the checker's road boundary across the lanes (see ``inside_lanelets_m``)."""


def _cr_off_road(o: dict) -> str:
    road = _sub(_sub(o, "commonroad"), "road")
    t = _num(road.get("first_departure_s"))
    text = "off the road" + ("" if t is None else f" from {t:.2f} s")
    inside = _num(road.get("inside_lanelets_m"))
    if inside is not None and inside > INSIDE_LANELETS_M:
        text += (f" (there the footprint is {inside:.2f} m inside the union of the lanelets: "
                 f"the checker's road boundary runs across the lanes, where the map's lanelet "
                 f"topology is irregular)")
    return text


def _cr_problem(o: dict) -> str:
    """Why the CommonRoad checker gave no verdict: "not run: <reason>" or "error: <msg>"."""
    err = o.get("commonroad_error")
    if not isinstance(err, str) or not err.strip():
        return "not run"
    err = " ".join(err.split())
    if err.lower().startswith("not run"):
        rest = err[len("not run"):].strip()
        if rest.startswith("(") and rest.endswith(")"):
            rest = rest[1:-1].strip()
        elif rest[:1] in (":", ";", ","):
            rest = rest[1:].strip()
        return f"not run: {rest}" if rest else "not run"
    if "not installed" in err.lower():
        return f"not run: {err}"
    return f"error: {err}"


def _verdict(free, on_road, collision: str, off_road: str) -> str:
    """ "collision-free, on the road", or only what went wrong (a bool each, or None)."""
    bad = [text for ok, text in ((free, collision), (on_road, off_road)) if ok is False]
    if bad:
        return ", ".join(bad)
    good = [text for ok, text in ((free, "collision-free"), (on_road, "on the road")) if ok]
    return ", ".join(good)


def _oracle_lines(s: dict) -> list[Line]:
    o = s.get("oracles")
    if not isinstance(o, dict):
        return []
    sw_free = o.get("swerve_collision_free")
    sw_road = o.get("swerve_on_road")
    rows: list[Line] = []
    if isinstance(sw_free, bool) or isinstance(sw_road, bool):
        rows.append(("swerve oracle", _verdict(sw_free, sw_road, _swerve_collision(s),
                                               _swerve_off_road(s)), ""))
    cr_free = o.get("commonroad_collision_free")
    cr_road = o.get("commonroad_on_road")
    cr_ran = isinstance(cr_free, bool) or isinstance(cr_road, bool)
    if cr_ran:
        text = _verdict(cr_free, cr_road, _cr_collision(o), _cr_off_road(o))
        if isinstance(o.get("commonroad_error"), str) and o["commonroad_error"].strip():
            text += f", {_cr_problem(o)}"
    else:
        text = _cr_problem(o)
    rows.append(("CommonRoad drivability checker", text, ""))
    both_ran = (isinstance(sw_free, bool) or isinstance(sw_road, bool)) and cr_ran
    if o.get("agree") is False and both_ran:
        rows.append(("oracles disagree", _disagreement(s, o), DISAGREE))
    return rows


def _disagreement(s: dict, o: dict) -> str:
    """Who said what, when, naming the obstacle and the time."""
    sw_free, cr_free = o.get("swerve_collision_free"), o.get("commonroad_collision_free")
    sw_road, cr_road = o.get("swerve_on_road"), o.get("commonroad_on_road")
    parts = []
    if isinstance(sw_free, bool) and isinstance(cr_free, bool) and sw_free != cr_free:
        if sw_free:
            clr = _num(s.get("min_clearance_m"))
            why = "" if clr is None else f" (min clearance {clr:.2f} m)"
            parts.append(f"the CommonRoad checker found {_cr_collision(o)}; swerve found no "
                         f"collision{why}")
        else:
            parts.append(f"swerve found a {_swerve_collision(s)}; the CommonRoad checker found "
                         f"no contact")
    if isinstance(sw_road, bool) and isinstance(cr_road, bool) and sw_road != cr_road:
        if sw_road:
            parts.append(f"the CommonRoad checker has the ego car {_cr_off_road(o)}; swerve "
                         f"has it inside the road limits")
        else:
            parts.append(f"swerve has the ego car {_swerve_off_road(s)}; the CommonRoad "
                         f"checker has it on the road")
    if not parts:
        parts.append(_free_form(o.get("disagreement")) or "the two oracles' verdicts differ")
    return "; ".join(parts)


def _unit(key: str) -> tuple[str, str]:
    """("gap", " m") of "gap_m": a key's unit suffix as a unit."""
    for suffix, unit in (("_mps", " m/s"), ("_deg", " deg"), ("_us", " us"), ("_m", " m"),
                         ("_s", " s"), ("_g", " g")):
        if key.endswith(suffix) and len(key) > len(suffix):
            return key[: -len(suffix)], unit
    return key, ""


def _free_form(d) -> str:
    """A free-form ``disagreement`` dict in words (scalars only)."""
    if isinstance(d, str):
        return " ".join(d.split())
    if not isinstance(d, dict):
        return ""
    names = {"swerve": "swerve", "commonroad": "CommonRoad checker"}
    parts = []
    for k, v in d.items():
        if v is None or isinstance(v, dict | list):
            continue
        if k in names:
            parts.append(f"{names[k]}: {_word(v) if isinstance(v, str) else v}")
        elif k == "obstacle_id":
            parts.append(f"obstacle {v}")
        elif k == "t_s" and _num(v) is not None:
            parts.append(f"at {_num(v):.2f} s")
        elif isinstance(v, bool):
            parts.append(f"{_word(k)} {'yes' if v else 'no'}")
        elif _num(v) is not None:
            base, unit = _unit(str(k))
            parts.append(f"{_word(base)} {_num(v):g}{unit}")
        elif isinstance(v, str):
            parts.append(f"{_word(k)} {' '.join(v.split())}")
    return ", ".join(parts)
