"""Array layouts shared by the planner kernels: the segment table's columns, polygon sizes.

A path is a table of segments, one row ``[t_k, D_k, a, b, c, w, psi_k, y_k]``: on
``tau = t - t_k in [0, D_k]`` the *relative* curvature is ``r = a sin(w tau) + b cos(w tau) + c``
(``w = 0``: constant ``c``), and psi, y follow in closed form (docs/paper.md). The last row is the
tail (``D = inf``). Every segment we build is monotone in r (quarter waves and plateaus).
"""

from __future__ import annotations

NCOL = 8
C_T, C_D, C_A, C_B, C_C, C_W, C_PSI, C_Y = range(NCOL)
MAXV = 12  # vertices of a collision polygon (swept octagon: <= 10)
PMETA = 8  # per polygon: n, valid, xmin, xmax, ymin, ymax, t_lo, t_hi
T_CAP = 60.0  # horizon of a collision window [s]
