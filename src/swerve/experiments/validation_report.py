"""``swerve validate``'s files: validation.json, validation.md / .html and the figures."""

from __future__ import annotations

import json
from pathlib import Path

from swerve.experiments.validation import highest_passed, run_validation


def write_validation(controllers, maneuvers, speeds, plant: str, out: str | Path,
                     progress=None) -> dict:
    """Run the validation and write every file; returns the validation.json document."""
    from swerve.report.html import write_report
    from swerve.report.validation_plots import (
        markdown_table,
        plot_histories,
        plot_iso_speeds,
        plot_max_error,
    )

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)

    def keep(c, man, sp):
        return (man == "wide-bend" and sp == 85.0) or (man == "dlc" and sp == 90.0)

    rows, kept = run_validation(controllers, maneuvers, speeds, plant=plant, progress=progress,
                                keep=keep)
    dicts = [r.to_dict() for r in rows]
    best = {m: {c: (int(v) if v is not None and float(v).is_integer() else v)
                for c, v in per.items()} for m, per in highest_passed(rows).items()}
    doc = {"plant": plant, "results": dicts, "highest_passed_kmh": best}
    (out / "validation.json").write_text(json.dumps(doc, indent=1, allow_nan=False))
    md = f"# swerve validate ({plant} plant)\n" + markdown_table(dicts)
    (out / "validation.md").write_text(md)
    figs = []
    if any(d["maneuver"] == "wide-bend" for d in dicts):
        figs.append((plot_max_error(dicts, "wide-bend", out / "max_error_wide_bend.png",
                                    "Wide bend: max tracking error (cf. paper Fig. 12)"),
                     "Wide bend, max |e_cg| against speed"))
    if any(d["maneuver"] == "dlc" for d in dicts):
        figs.append((plot_max_error(dicts, "dlc", out / "max_error_dlc.png",
                                    "Double lane change: max tracking error (cf. paper Fig. 14)"),
                     "DLC, max |e_cg| against speed"))
    for man, sp, name, fig in (("wide-bend", 85.0, "history_wide_bend_85.png", "Fig. 13"),
                               ("dlc", 90.0, "history_dlc_90.png", "Fig. 15")):
        res = {c: kept[(c, m, s)] for (c, m, s) in kept if m == man and s == sp}
        if res:
            figs.append((plot_histories(res, out / name, f"{man} at {sp:g} km/h "
                                                         f"(cf. paper {fig})"),
                         f"{man} time histories at {sp:g} km/h"))
    for course, png in (("iso3888-1", "iso3888_speed.png"), ("iso3888-2", "iso3888_2_speed.png")):
        if any(d["maneuver"] == course for d in dicts):
            figs.append((plot_iso_speeds(dicts, out / png, course),
                         f"{course.upper().replace('ISO', 'ISO ')}: highest speed passed"))
    import html as _html

    write_report(out / "validation.html", f"swerve validate ({plant})", None,
                 {"controllers": ", ".join(controllers), "rows": len(dicts)}, figs,
                 extra_html=f"<pre>{_html.escape(md)}</pre>")
    return doc
