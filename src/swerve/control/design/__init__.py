"""Design of the curvature preview controller (Sec. II-B, Fig. 3, eq. 5-11).

``design_cpc`` (:mod:`.cpc_design`) returns a :class:`CPCDesign` (R_r, T_r, f_bw, T_min, R_e
with eq. 11) whose summary blocks and ``design_summary_json`` feed ``swerve design``. Its
steps, one module each: :mod:`.yaw_loop` (R_r: PI with leak / boost, lead), :mod:`.preview`
(T_r, f_bw, F_rho = e^{s T_r}, eq. 6-9), :mod:`.lateral_loop` (R_e, eq. 10-11); :mod:`.inputs`
checks their inputs. ``sensitivity`` holds the Fig. 5 / Fig. 10 studies, ``robust_T_min`` and
the :class:`GainSchedule`.
"""

from swerve.control.design.cpc_design import (
    SCHEDULE_NOTE,
    CPCDesign,
    analyse,
    design_cpc,
    design_summary_json,
)
from swerve.control.design.frequency import TWO_PI
from swerve.control.design.loops import CPCLoops
from swerve.control.design.preview import fit_preview_time, preview_bandwidth, preview_error
from swerve.control.design.sensitivity import (
    GainSchedule,
    friction_sensitivity,
    preview_responses,
    robust_T_min,
    speed_sensitivity,
)
from swerve.control.design.specs import CPCSpecs
from swerve.control.design.yaw_loop import pi_for_crossover

__all__ = [
    "SCHEDULE_NOTE",
    "TWO_PI",
    "CPCDesign",
    "CPCLoops",
    "CPCSpecs",
    "GainSchedule",
    "analyse",
    "design_cpc",
    "design_summary_json",
    "fit_preview_time",
    "friction_sensitivity",
    "pi_for_crossover",
    "preview_bandwidth",
    "preview_error",
    "preview_responses",
    "robust_T_min",
    "speed_sensitivity",
]
