"""CommonRoad's single-track drift (STD) and multi-body (MB) models as swerve plants.

Both wrap the models of commonroad-vehicle-models (``vehiclemodels``) behind the
:class:`~swerve.vehicle.plant.Plant` interface and fill ``out`` like :class:`SingleTrackPlant`
(CoG position and body-frame velocities; for MB the sprung mass's, with a_y the total lateral
force over the total mass).

Parameters. ``parameter_set`` picks the vehiclemodels set; by default the matching one when
``vehicle.name`` is a CommonRoad preset (ford-escort 1, bmw-320i 2, vw-vanagon 3), else set 2
(BMW 320i). The vehicle's mass, yaw inertia, l_f, l_r and CoG height then always overwrite the
set's values (a no-op for the presets); for MB the sprung and unsprung masses, roll / pitch
inertias and the suspension and tyre spring and damper rates scale with the mass ratio, so the
suspension frequencies stay. The steering limits are the vehicle's (the presets carry
CommonRoad's, 0.4 rad/s). The tyres stay CommonRoad's (cornering stiffness 21.9 /rad times the
load), so only a CommonRoad preset has the same C_f, C_r as ``vehicle``. Friction mu scales the
whole tyre characteristic: p_dy1, p_dx1 (peaks) and, with ``mu_scales_stiffness`` (default),
p_ky1, p_kx1 (slopes): the convention of the built-in tyres and :func:`cornering_stiffness`.

Steering. The swerve actuator (eq. 5: delay line at the plant step, second order, angle and
rate limits) runs at the plant step with its exact zero-order-hold discretisation and gives the
reference angle delta_w and rate delta_w' (linear between steps). A servo turns them into the
models' input, the steering rate: v_delta = clip(delta_w' + K_SERVO (delta_w - delta), +-rate
limit). The feed-forward makes the model's wheel follow the actuator exactly while no limit is
hit; the proportional part (10 ms time constant) removes the error left by a clip. The models
apply their own ``steering_constraints`` (angle stop, rate clip) on top; any clip sets LIMITED.

Longitudinal. A speed controller holds the reset speed: acceleration input K_V (v_ref - v).
Once a deceleration is requested the input is -a_b from the brake actuator (ramp to min(request,
mu g)), times 1 + n I_y_w / (m R_w^2) because CommonRoad turns the input into wheel torque
m R_w a and part of it spins the wheels down. v_ref follows the speed while braking, so the car
holds its speed when the request ends. CommonRoad's brake split is fixed (``T_sb``) and it has
no ABS: braking near mu g locks the rear wheels and the car spins. ``abs_brake`` (default) adds
a select-low ABS that scales the input down while the largest wheel slip is inside ABS_SLIP;
with the BMW's split this caps straight-line braking near 0.9 mu g. Below V_STOP under braking
the car is stopped and its states frozen (the models would creep backwards at standstill).

Integration. STD: fixed-step RK4 at the plant step, split into sub-steps at low speed where the
wheel-spin modes get stiff (eigenvalue R_w^2 p_kx1 F_z / (I_y_w v), plus the ABS gain). Backend
``"numba"`` (default) runs a line-by-line compiled port of ``vehicle_dynamics_std`` (zero
camber), checked against the original in the tests; ``"python"`` calls the original itself,
~40x slower. MB: ``scipy.integrate.solve_ivp`` (RK23, rtol 1e-3, per-state atol) over each
control interval, because its right-hand side switches (kinematic below 0.1 m/s, wheel-spin
clamps); the positions are integrated relative to the interval start so that atol governs
them. MB does not model wheel lift-off (a tyre load turns negative near 0.9 g for the BMW):
the plant raises PlantError when it happens (``swerve run``: outcome ``plant_error``). The
models change their state argument in place, so they only ever see copies. STD is valid while
|beta| < 90 deg.

Where it is: the shared wrapper (parameters, steering servo, speed controller, brake, ABS) in
:mod:`swerve.vehicle.commonroad_base`, the STD plant in :mod:`swerve.vehicle.commonroad_std`,
the MB plant in :mod:`swerve.vehicle.commonroad_mb`; the steering actuator and the brake ramp
are swerve's own (:mod:`swerve.vehicle.actuator`). This module gathers their public names.
"""

from swerve.vehicle.commonroad_base import (
    ABS_SLIP,
    DEFAULT_PARAMETER_SET,
    K_SERVO,
    K_V,
    V_STOP,
    commonroad_parameters,
)
from swerve.vehicle.commonroad_mb import CommonRoadMBPlant
from swerve.vehicle.commonroad_std import CommonRoadSTDPlant, _std_rhs_nb, _std_vector

__all__ = [
    "ABS_SLIP",
    "DEFAULT_PARAMETER_SET",
    "K_SERVO",
    "K_V",
    "V_STOP",
    "CommonRoadMBPlant",
    "CommonRoadSTDPlant",
    "_std_rhs_nb",
    "_std_vector",
    "commonroad_parameters",
]
