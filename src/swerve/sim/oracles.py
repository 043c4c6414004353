"""The independent verdicts on a run: swerve's own footprint check and CommonRoad's."""

from __future__ import annotations


def run_oracles(run, commonroad: bool = True) -> dict:
    """Both independent verdicts on what was executed: swerve's own footprint check and,
    with ``commonroad``, the CommonRoad drivability checker's (None where not available).

    ``agree`` is True only when both ran and agree on collision and on road compliance; when
    they do not, ``disagreement`` says who said what, when. A checker that fails (on some
    obstacle shape, say) gives ``commonroad_error`` naming it; the run keeps its outcome."""
    s = run.summary
    out = {"swerve_collision_free": s["outcome"] != "collision",
           "swerve_on_road": not s["road_departure_m"] > 0.0,
           "commonroad_collision_free": None, "commonroad_on_road": None, "agree": False}
    if not commonroad:
        out["commonroad_error"] = "not run"
        return out
    try:
        from swerve.scenarios.commonroad_export import commonroad_oracles
    except ImportError as e:  # the commonroad extra is optional for swerve run
        out["commonroad_error"] = f"commonroad extra not installed ({e})"
        return out
    try:  # beyond the mapped road there is no road to judge: that part is reported as such
        o = commonroad_oracles(run, road_until_s=s.get("beyond_map_from_s"),
                               road_from_s=s.get("on_map_from_s"))
    except Exception as e:  # noqa: BLE001 - the checker's failure is reported, not fatal
        out["commonroad_error"] = f"the drivability checker failed: {type(e).__name__}: {e}"
        return out
    s["goal_reached"] = o.get("goal_reached")
    out["commonroad_collision_free"] = bool(o["commonroad_collision_free"])
    out["commonroad_on_road"] = bool(o["commonroad_on_road"])
    out["commonroad"] = o["commonroad"]
    errors = o["commonroad"]["collision"].get("errors") or []
    if errors:
        out["commonroad_error"] = "; ".join(f"obstacle {e['obstacle_id']}: {e['error']}"
                                            for e in errors)
    out["agree"] = (out["commonroad_collision_free"] == out["swerve_collision_free"]
                    and out["commonroad_on_road"] == out["swerve_on_road"])
    if not out["agree"]:
        out["disagreement"] = _disagreement(s, o["commonroad"])
    return out


def _disagreement(s: dict, cr: dict) -> dict:
    """Who said what, when: swerve's judge against the drivability checker."""
    col, road = cr["collision"], cr["road"]
    first = (s.get("collisions") or [None])[0]
    return {
        "swerve": {"collision_free": s["outcome"] != "collision",
                   "obstacle_id": None if first is None else first["obstacle_id"],
                   "t_s": None if first is None else first["t_s"],
                   "road_departure_m": s["road_departure_m"]},
        "commonroad": {"collision_free": col["collision_free"],
                       "obstacle_id": col.get("swerve_obstacle_id", col["obstacle_id"]),
                       "commonroad_obstacle_id": col["obstacle_id"],
                       "t_s": col["first_contact_s"], "on_road": road["on_road"],
                       "first_departure_s": road["first_departure_s"]},
    }


__all__ = ["run_oracles"]
