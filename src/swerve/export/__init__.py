"""The designed trackers exported to the car: their run-time as dependency-free C99.

:mod:`.table` designs the CPC over a (speed, friction) grid and tabulates each design's
discrete coefficients (the gain schedule of eq. 11 over speed and friction, interpolated
bilinearly); :mod:`.c_controller` writes the C (``swerve_cpc.h``, ``swerve_cpc.c``,
``swerve_cpc_tables.h``); :mod:`.reference` is its schedule in Python (the reference it is
proven equal to between nodes); :mod:`.c_build` compiles it with the system compiler and
drives it through ``ctypes``. :mod:`.c_planner` is the planner beside it (``swerve_planner.h``,
``swerve_planner.c``: static sources in ``csrc/``, the numba kernels of section III translated
operation for operation) and drives it. :mod:`.lqr_reference` tabulates ``lqr-preview`` (swerve
run's default tracker: one LQ preview design per friction, its gains over the speeds) and is its
schedule in Python; :mod:`.c_lqr` writes its C (``swerve_lqr.h``, ``swerve_lqr.c``,
``swerve_lqr_tables.h``). Floor 3: it imports only errors, units, vehicle, road,
control and planning.
"""

from swerve.export.c_controller import FILES, write_c
from swerve.export.c_lqr import LQR_FILES, write_lqr
from swerve.export.c_planner import PLANNER_FILES, write_planner
from swerve.export.lqr_reference import LQRTable, build_lqr_table, reference_controller
from swerve.export.reference import ScheduledCPC
from swerve.export.table import DT, CPCTable, build_table, schedule, table_from_designs

__all__ = ["DT", "FILES", "LQR_FILES", "PLANNER_FILES", "CPCTable", "LQRTable", "ScheduledCPC",
           "build_lqr_table", "build_table", "reference_controller", "schedule",
           "table_from_designs", "write_c", "write_lqr", "write_planner"]
