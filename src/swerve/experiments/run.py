"""``swerve run``: a case through detection, planning, re-planning, tracking and braking.

The case (:mod:`swerve.scenarios.case`) is designed for (the CPC and the run's tracker), then
flown in closed loop (:func:`swerve.sim.simulate` with the planning layer,
:class:`swerve.sim.supervisor.Supervisor`, as its hook) and judged on what was executed
(:func:`swerve.sim.judge.judge`, :func:`swerve.sim.oracles.run_oracles`).
The controller tracks a reference path for its CoG: the lane at the initial offset until a plan
replaces it; each plan (closed form, eq. 15-16: a lateral shift relative to the road) becomes a
new reference, the plan mapped through the road's own Frenet frame from its state at the CoG's
station: its curvature is the road's at each station (a road's curvature may vary), corrected
for the offset (kappa / (1 - kappa y)), plus the shift's, and once the manoeuvre is over it is
the target lane itself, the road's parallel, so it cannot drift across the lanes.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from swerve.control.design import design_cpc
from swerve.control.design.steering import curvature_lock_limit, curvature_rate_limit
from swerve.control.trackers import DEFAULT_TRACKER, MODELLED, tracker, tracker_design
from swerve.errors import ParameterError, PlantError
from swerve.planning import PlannerConfig
from swerve.planning.types import road_frame_violation
from swerve.road import ReferencePath
from swerve.runtime import single_threaded_blas
from swerve.scenarios.case import (  # noqa: F401  (re-exported: the run's public names)
    ROAD_BACK,
    Case,
    CommonRoadCase,
    case_from_scenario,
    road_path,
    tracks_of,
)
from swerve.scenarios.schema import Scenario, ScenarioError
from swerve.sim import simulate
from swerve.sim.braking import braking_deceleration
from swerve.sim.ceiling import U_MAX, validated_ceiling
from swerve.sim.judge import SUMMARY_SCHEMA_VERSION, RunResult, judge  # noqa: F401
from swerve.sim.oracles import run_oracles  # noqa: F401
from swerve.sim.perturb import Perturbation
from swerve.sim.quiet import quiet_loop
from swerve.sim.run_end import RunEnd
from swerve.sim.supervisor import (  # noqa: F401  (re-exported: the run's public names)
    CURVATURE_WINDOW_M,
    DT_CONTROL,
    RELEASE_CHECK_S,
    RELEASE_DV_MPS,
    PlanEvent,
    PlanningLog,
    Supervisor,
    SupervisorFactory,
    planning_log,
    tracker_report,
)
from swerve.vehicle import ActuatorParams, make_plant

DESIGN_V_MIN = 5.0 / 3.6
"""Lowest speed [m/s] the controllers are designed at: a car starting from rest or at walking
pace (a CommonRoad planning problem may) is designed for 5 km/h, the TOML scenarios' floor."""
SETTLE_S = 6.0
"""How long [s] the closed loop settles on the lead-in arc before a run that starts on a curve
(``[ego] steady_cornering``): lane keeping on a 250 m radius at 90 km/h then starts within
2 cm of the lane (0.29 m of start-up transient without it)."""


def _start_curvature(case: Case, vehicle) -> float | None:
    """The curvature [1/m] a run starts cornering on: a recorded road's averaged over
    CURVATURE_WINDOW_M at the CoG, on the lane's offset (as the planner reads it: a lanelet
    joint's kink there is no curve to settle on: at 120 km/h one asked 7 m/s^2 on mu 0.5 and
    spun the car at t = 0); None on a road of constant curvature or segments (the lane's
    own)."""
    if case.commonroad is None:
        return None
    s_cg0 = case.s_front0 - vehicle.cog_to_front
    k = case.road.mean_curvature(s_cg0, CURVATURE_WINDOW_M)
    return k / (1.0 - k * case.lateral_offset)


def _initial_reference(case: Case, vehicle) -> ReferencePath:
    """The lane at the ego's lateral offset, from the CoG at t = 0 (the first CoG reference)."""
    road, y_off = case.road, case.lateral_offset
    s_cg0 = case.s_front0 - vehicle.cog_to_front
    xr, yr, pr = road.pose_at(s_cg0)
    if case.constant_curvature:
        k = case.limits.curvature
        return ReferencePath.from_curvature([0.0, road.length - s_cg0], [k / (1 - k * y_off)] * 2,
                                   x0=xr - y_off * math.sin(pr), y0=yr + y_off * math.cos(pr),
                                   psi0=pr, ds=0.1)
    s = np.arange(s_cg0, road.s[-1], 0.5)
    x, y = road.from_frenet(s, np.full_like(s, y_off))
    return ReferencePath.from_waypoints(x, y, ds=0.1)


def run_case(case: Case, plant: str | None = None, *, static_only: bool = False,
             supervisor_factory: SupervisorFactory | None = None,
             progress=None, oracles: bool = True, design=None,
             on_judged: Callable[[RunResult], object] | None = None,
             perturb: Perturbation | None = None, planner_impl: str = "python",
             compiled: bool = True) -> RunResult:
    """Design, simulate and judge one case; ``static_only`` swaps in the Fig. 20 plan.

    ``supervisor_factory`` replaces swerve's planning layer (None: :class:`Supervisor`).
    With ``oracles`` the summary's ``oracles`` entry also holds the CommonRoad drivability
    checker's verdicts (:func:`run_oracles`). ``design``: a CPC design made for this case's
    vehicle, actuator, speed and friction (a sweep reuses one across obstacle gaps); None
    designs it here. ``on_judged(run)`` is called once the run is judged, before the oracles
    (``swerve run`` writes its files there, so that nothing is lost if an oracle fails).
    ``perturb``: how the car, its sensors and the tracks differ from the design's
    (:class:`swerve.sim.perturb.Perturbation`, a campaign's mismatch axes); with it ``design``
    may be for another friction than the road's (the controller and the planner assume the
    design's). ``planner_impl``: ``python`` (swerve's numba kernels) or ``c`` (the exported C
    planner, :func:`swerve.export.c_planner.default_planner`: compiled on first use with the
    system compiler and kept in the user's cache), the same plans. ``compiled``: the quiet
    stretches of the closed loop run compiled (:mod:`swerve.sim.quiet`: the same run, bit for
    bit, faster); False runs every step in Python.
    """
    single_threaded_blas()  # small matrices: BLAS threads only cost (swerve.runtime)
    sc = case.scenario
    vehicle = sc.vehicle.params()
    act = ActuatorParams(sc.actuator.natural_freq_hz, sc.actuator.damping, sc.actuator.delay_s)
    design = _checked_design(case, vehicle, act, design, perturb)
    name = sc.controller.name or DEFAULT_TRACKER
    # the tracker's own design (its bandwidth, T_min and closed-loop model), beside the CPC's
    tdesign = tracker_design(name, design)
    plant_name = plant or sc.plant.model
    config, ceiling = _planner_config(sc, name, tdesign, plant_name, design.mu)
    config = _with_impl(_check_road_budget(case, config, plant_name), planner_impl)
    duration = case.duration
    lane = _initial_reference(case, vehicle)
    ctrl = tracker(name, tdesign)
    sup = _supervisor(case, vehicle, tdesign, config, ctrl, static_only, supervisor_factory)
    pert = perturb or Perturbation()
    pl = make_plant(plant_name, pert.car(vehicle, plant_name), pert.actuator or act,
                    mu=sc.road.friction)
    if isinstance(sup, Supervisor):
        sup.flicker = pert.tracker()
    brake_note = None
    if isinstance(sup, Supervisor):  # the planner's braking is what this car's brakes deliver
        # (the car as designed for: a perturbed car's own brakes are what the planner misjudges)
        brake_note = _calibrate_brake(
            sup, pl if perturb is None else make_plant(plant_name, vehicle, act, mu=design.mu))

    def hook(t, out, m):
        if progress is not None:
            progress(t, duration)
        return sup(t, out, m)

    end = RunEnd(case, vehicle, sup)
    quiet = quiet_loop(sup, ctrl, pl, end, None if progress is None else
                       (lambda t: progress(t, duration))) if compiled else None

    # heading_offset is relative to the road at the CoG: the lane's own start may differ by
    # its spline's end effect (0 for a TOML road)
    _, _, p_road = case.road.pose_at(case.s_front0 - vehicle.cog_to_front)
    heading0 = case.heading_offset + (p_road - float(lane.psi[0]))
    res = simulate(pl, ctrl, lane, duration=duration, v0=case.v0, heading_offset=heading0,
                   hook=hook, hook_path=True, stop_at_standstill=False,
                   until=end, sensor=pert.sensor(), quiet=quiet,
                   settle=SETTLE_S if sc.ego.steady_cornering else 0.0,
                   settle_curvature=_start_curvature(case, vehicle))
    run = judge(case, res, design, vehicle, sup, pl.name, tdesign)
    if brake_note is not None:
        run.summary["warnings"].append(brake_note)
    run.summary["accel_ceiling"] = config.accel_margin
    run.summary["accel_ceiling_validated"] = None if ceiling is None else ceiling.to_dict()
    if ceiling is not None and not ceiling.holds:
        run.summary["warnings"].append(
            f"the error-aware margin is not validated for this design on this car: "
            f"{ceiling.describe(design.mu)}; its promised clearances may not be kept")
    if on_judged is not None:  # e.g. write the run's files before any oracle can fail
        on_judged(run)
    run.summary["oracles"] = run_oracles(run, commonroad=oracles)
    return run


def _calibrate_brake(sup: Supervisor, plant) -> str | None:
    """The planner's full braking set to what ``plant`` delivers (:func:`braking_deceleration`);
    a warning if the plant cannot run the calibration (the planner then assumes mu g)."""
    try:
        sup.a_brake_car = braking_deceleration(plant)
    except PlantError as e:  # the run itself may still go
        return (f"the brake calibration (a straight full stop from 90 km/h on this plant) "
                f"failed, so the planner's braking assumes mu g: {e}")
    return None


def _checked_design(case: Case, vehicle, act, design, perturb):
    """``design``, checked to be for this case's vehicle, actuator, speed and friction (a
    perturbed run's may be for another friction), or the case's own design (None)."""
    v0, mu = max(case.v0, DESIGN_V_MIN), case.scenario.road.friction
    if design is None:
        return design_cpc(vehicle, act, v=v0, mu=mu)
    if (design.vehicle != vehicle or design.actuator != act
            or not math.isclose(design.v, v0, rel_tol=1e-9)
            or (design.mu != mu and perturb is None)):
        raise ValueError(f"design is for v = {design.v:g} m/s, mu = {design.mu:g} and its own "
                         f"vehicle and actuator, not this case's (v = {v0:g} m/s, mu = {mu:g})")
    return design


def _planner_config(sc: Scenario, name: str, tdesign, plant_name: str, mu: float):
    """(PlannerConfig, validated ceiling or None) for the tracker ``name`` on this plant; ``mu``
    is what the controller and the planner assume (the design's)."""
    T_min = sc.planner.min_period_s or tdesign.T_min
    # the error-aware planner's ceiling: where the tracker on this car (the run's plant) is
    # validated to track as the planner promises (swerve.sim.ceiling); the paper's planner
    # (error_aware = false) and a tracker without a closed-loop model keep 0.94 mu g
    ceiling = (validated_ceiling(tdesign, plant_name, T_min)
               if sc.planner.error_aware and name in MODELLED else None)
    config = PlannerConfig(mu=mu, T_min=T_min, T_r=tdesign.T_r,
                           y_safe=sc.planner.safety_margin_m,
                           accel_margin=ceiling.u if ceiling is not None else U_MAX,
                           policy=sc.planner.policy, rho_rate_max=curvature_rate_limit(tdesign),
                           rho_lock=curvature_lock_limit(tdesign), latency_s=planner_latency(sc),
                           lateral_horizon_s=sc.planner.lateral_horizon_s)
    return config, ceiling


def _check_road_budget(case: Case, config: PlannerConfig, plant_name: str) -> PlannerConfig:
    """``config``, once the case's road is checked against the planner's budget on this car
    (the validated ceiling can be below the default the scenario was loaded with): a
    ScenarioError before the run, not the planner's refusal in the middle of it."""
    lim = case.limits
    why = road_frame_violation(*lim.curvature_range, lim.left, lim.right, case.v0, config.mu,
                               accel_margin=config.accel_margin)
    if why is not None:
        raise ScenarioError(f"road: {why} (the ceiling validated for the tracker on the "
                            f"{plant_name} plant: {config.accel_margin:.3g} mu g)")
    return config


PLANNER_IMPLS = ("python", "c")
"""The planner implementations a run can plan with (``swerve run --planner-impl``)."""


def _with_impl(config: PlannerConfig, impl: str) -> PlannerConfig:
    """``config`` planning with the implementation ``impl`` (:data:`PLANNER_IMPLS`)."""
    if impl not in PLANNER_IMPLS:
        raise ParameterError(f"planner_impl must be one of {', '.join(PLANNER_IMPLS)}, "
                             f"got {impl!r}")
    if impl == "python":
        return config
    import dataclasses

    from swerve.export.c_planner import default_planner

    return dataclasses.replace(config, kernels=default_planner())


def _supervisor(case: Case, vehicle, tdesign, config, ctrl, static_only: bool,
                supervisor_factory):
    """The planning layer of the run: swerve's (with the Fig. 20 plan for ``static_only``) or
    the factory's."""
    if supervisor_factory is None:
        transform = None
        if static_only:
            from swerve.experiments.static_plan import static_only_avoid

            transform = static_only_avoid
        return Supervisor(case, vehicle, tdesign, config, ctrl, transform)
    if static_only:
        raise ValueError("static_only is swerve's own Fig. 20 plan: not with a "
                         "supervisor_factory")
    return supervisor_factory(case, vehicle, tdesign, config, ctrl)


def planner_latency(sc: Scenario) -> float:
    """``[planner] latency_ms`` [s], rounded up to the control step (None: one step)."""
    ms = sc.planner.latency_ms
    lat = DT_CONTROL if ms is None else ms / 1000.0
    return math.ceil(lat / DT_CONTROL - 1e-9) * DT_CONTROL


def run_scenario(sc: Scenario, plant: str | None = None, *, static_only: bool = False,
                 progress=None) -> RunResult:
    """Design, simulate and judge one TOML scenario (:func:`run_case` of its case)."""
    return run_case(case_from_scenario(sc), plant, static_only=static_only, progress=progress)


__all__ = ["PLANNER_IMPLS", "SETTLE_S", "planner_latency", "run_case", "run_scenario"]
