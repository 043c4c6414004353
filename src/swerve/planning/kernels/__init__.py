"""Numba kernels of the planner: eq. (12)-(18) and Algorithm 1 on plain float arrays.

Frame (relative): t = 0 is the planning instant, s = 0 the ego front bumper at t = 0, y lateral
(left +). The ego front is at s = v t, its footprint centre at (v t - L/2, y(t)) with heading
psi(t) relative to the road (small-angle Frenet model of eq. 16, road curvature kappa):
psi' = v (rho - kappa), y' = v psi.

A path is a table of segments, one row ``[t_k, D_k, a, b, c, w, psi_k, y_k]``: on
``tau = t - t_k in [0, D_k]`` the *relative* curvature is ``r = a sin(w tau) + b cos(w tau) + c``
(``w = 0``: constant ``c``), and psi, y follow in closed form (docs/paper.md). The last row is the
tail (``D = inf``). Every segment we build is monotone in r (quarter waves and plateaus).

The manoeuvre solver works in the side-normalised frame (a right manoeuvre is a mirrored left
one): unknowns rho1, rho2 (amplitudes of the two half waves of eq. 15) and T12, T22 (plateaus),
limits rho1 <= R1 = rho_max - kappa_n, rho2 <= R2 = rho_max + kappa_n.

Modules, bottom up: :mod:`.layout` (row columns, sizes), :mod:`.segments` (analytic segments,
the eq. 15 rows), :mod:`.closed_form` (the solve of eq. 15-16), :mod:`.properties` (heading and
lateral extremes), :mod:`.polygons` (collision polygons, eq. 12-14), :mod:`.clearance` (the
footprint test of a path), :mod:`.algorithm` (Algorithm 1, one side), :mod:`.braking` and
:mod:`.plan` (the whole plan, :func:`plan_kernel`). Every name the rest of swerve uses is
re-exported here: ``from swerve.planning import kernels; kernels.plan_kernel(...)``.

Numba caches each kernel next to its own module and checks only that module's source for
changes: after editing a module that others call, clear ``kernels/__pycache__/*.nb[ic]``.
"""

from __future__ import annotations

from swerve.planning.kernels.algorithm import (
    O_CASE,
    O_FOUND,
    O_NIT,
    O_NSEQ,
    O_PSI,
    O_R1,
    O_R2,
    O_T,
    O_T12,
    O_T22,
    O_XCASE,
    O_XCLEAR,
    O_XPSI,
    O_XR1,
    O_XR2,
    O_XT,
    O_XT12,
    O_XT22,
    O_XY,
    O_Y,
    O_YSH,
    SIDE_OUT,
    T_RATE_CAP,
    algorithm1,
    in_road,
    man_rho_rate,
    man_t_mono,
    quickest_steerable,
)
from swerve.planning.kernels.braking import brake_outcome, brake_state, brake_time_to
from swerve.planning.kernels.clearance import (
    PIECE_S,
    STACK,
    check_path,
    e_of_psi,
    man_r_ends,
    path_clear,
    path_clear_w,
    path_props,
)
from swerve.planning.kernels.closed_form import case1, case2a, case2b, case3, solve
from swerve.planning.kernels.layout import (
    C_A,
    C_B,
    C_C,
    C_D,
    C_PSI,
    C_T,
    C_W,
    C_Y,
    MAXV,
    NCOL,
    PMETA,
    T_CAP,
)
from swerve.planning.kernels.plan import (
    A_BEHIND,
    A_SCE,
    A_SCS,
    A_SLOW,
    A_TE,
    A_THREAT,
    A_TS,
    A_TTC,
    A_YE,
    A_YS,
    CODE_AVOID,
    CODE_BRAKE_NONE,
    CODE_BRAKE_POLICY,
    CODE_NO_SLOWER,
    CODE_NOT_ON_PATH,
    H_CODE,
    H_CRIT,
    H_IMP,
    H_LB,
    H_LS,
    H_NSLOW,
    H_NTHREAT,
    H_P0,
    H_R0,
    H_RHOMAX,
    H_SIDE,
    H_THI,
    H_TTC,
    H_Y0,
    HEAD,
    OBS_OUT,
    V_STEER_MIN,
    make_segments,
    out_size,
    plan_kernel,
    steer_point_kernel,
)
from swerve.planning.kernels.polygons import (
    SQ2M1,
    build_poly,
    convex_hull,
    rect_hits_poly,
    swept_octagon,
    window,
)
from swerve.planning.kernels.properties import (
    envelope,
    man_psi,
    psi_minmax,
    psi_peak,
    r_ends,
    r_zeros,
    y_range,
)
from swerve.planning.kernels.segments import (
    end_state,
    eval_many,
    fill_maneuver,
    locate,
    seg_integrals,
    seg_r,
    state_at,
)
from swerve.units import G

__all__ = [
    # layout
    "NCOL", "C_T", "C_D", "C_A", "C_B", "C_C", "C_W", "C_PSI", "C_Y", "MAXV", "PMETA", "T_CAP",
    "G",
    # segments, closed form, properties
    "seg_integrals", "seg_r", "locate", "state_at", "eval_many", "end_state", "fill_maneuver",
    "case3", "case1", "case2a", "case2b", "solve",
    "psi_peak", "r_zeros", "envelope", "psi_minmax", "man_psi", "y_range", "r_ends",
    # polygons, clearance
    "SQ2M1", "window", "convex_hull", "swept_octagon", "build_poly", "rect_hits_poly",
    "PIECE_S", "STACK", "path_clear", "man_r_ends", "path_clear_w", "path_props", "e_of_psi",
    "check_path",
    # Algorithm 1
    "O_FOUND", "O_T", "O_Y", "O_CASE", "O_R1", "O_R2", "O_T12", "O_T22", "O_NIT", "O_PSI",
    "O_XCASE", "O_XR1", "O_XR2", "O_XT12", "O_XT22", "O_XCLEAR", "O_XPSI", "O_XT", "O_XY",
    "O_YSH", "O_NSEQ", "SIDE_OUT", "T_RATE_CAP", "man_rho_rate", "in_road", "man_t_mono",
    "quickest_steerable", "algorithm1",
    # braking
    "brake_state", "brake_time_to", "brake_outcome",
    # the whole plan
    "H_CODE", "H_SIDE", "H_CRIT", "H_TTC", "H_LB", "H_LS", "H_IMP", "H_RHOMAX", "H_THI", "H_Y0",
    "H_P0", "H_R0", "H_NTHREAT", "H_NSLOW", "HEAD", "OBS_OUT", "A_SLOW", "A_SCS", "A_SCE",
    "A_YS", "A_YE", "A_TS", "A_TE", "A_THREAT", "A_TTC", "A_BEHIND", "CODE_NO_SLOWER",
    "CODE_NOT_ON_PATH", "CODE_AVOID", "CODE_BRAKE_NONE", "CODE_BRAKE_POLICY", "V_STEER_MIN",
    "make_segments", "plan_kernel", "steer_point_kernel", "out_size",
]
