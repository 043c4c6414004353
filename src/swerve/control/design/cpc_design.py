"""The curvature preview controller's design (Sec. II-B, Fig. 3, eq. 5-11): entry point and result.

Sequential, as the paper proposes: (1) the yaw-rate loop R_r by loop shaping on r/delta with
the actuator's exact delay (:mod:`~swerve.control.design.yaw_loop`); (2) the preview T_r and
its valid bandwidth f_bw from G_rho^CL (eq. 6-9, :mod:`~swerve.control.design.preview`); (3) the
lateral-error loop R_e (eq. 10) on the loop from delta_e to e_cg with the yaw-rate loop closed,
then K_e scheduled with speed by eq. (11) (:mod:`~swerve.control.design.lateral_loop`).
:func:`design_cpc` runs them and returns a :class:`CPCDesign`; :func:`analyse` and
:func:`design_summary_json` give its summary blocks.

Conventions. F_rho = e^{s T_r} is kept *outside* G_rho^CL (eq. 9): G_rho^CL is the response of
the vehicle's own lateral displacement to rho through the yaw loop alone with r_ref = v rho, and
the residual is (e^{s T_r} G_rho^CL - G_rho) rho. Angles in rad, rates in rad/s, times in s;
only summary fields named ``*_hz``, ``*_deg``, ``*_db`` (and ``speed_kmh``) use other units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from swerve.control.design.frequency import TWO_PI
from swerve.control.design.inputs import as_actuator, as_vehicle, check_mu, check_speed
from swerve.control.design.lateral_loop import (
    input_summary,
    lateral_loop_step,
    lateral_summary,
    scheduled_gain,
)
from swerve.control.design.loops import CPCLoops, hz
from swerve.control.design.preview import fit_preview_time, preview_bandwidth, preview_step
from swerve.control.design.specs import CPCSpecs
from swerve.control.design.yaw_loop import yaw_loop_step, yaw_summary
from swerve.errors import DesignError
from swerve.runtime import single_threaded_blas
from swerve.units import mps_to_kmh
from swerve.vehicle.actuator import ActuatorParams
from swerve.vehicle.params import VehicleParams

SCHEDULE_NOTE = "Unless overridden a run uses the design for its own speed and friction."


# ------------------------------------------------------------------------------------- result
@dataclass(frozen=True)
class CPCDesign:
    """A designed CPC (Fig. 3): R_r = kp + ki/(s + leak) [x lead], T_r, R_e with eq. (11)."""

    vehicle: VehicleParams
    actuator: ActuatorParams
    v: float  # design speed [m/s]
    mu: float
    specs: CPCSpecs
    kp: float  # [rad / (rad/s)]
    ki: float  # [rad / rad]
    leak: float  # [rad/s]
    lead_zero: float | None  # [rad/s]
    lead_pole: float | None  # [rad/s]
    T_r: float  # preview time [s] (eq. 8)
    f_bw: float  # valid bandwidth [Hz]
    T_min: float  # 1 / f_bw [s]
    K_e_ref: float  # R_e gain at v_ref [rad/(m s)] (eq. 10-11)
    f_z: float  # R_e double zero [Hz]
    f_p: float  # R_e double pole [Hz]
    v_ref: float  # speed of K_e_ref [m/s] (the design speed)
    yaw_loop: dict = field(default_factory=dict)
    preview: dict = field(default_factory=dict)
    lateral_loop: dict = field(default_factory=dict)
    input_loop: dict = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def K_e(self, v: float) -> float:
        """Scheduled lateral gain K_e(v) = K_e,ref v_ref / v (eq. 11)."""
        return scheduled_gain(self.K_e_ref, self.v_ref, check_speed(v))

    def R_r_tf(self):
        """R_r(s) = kp + ki/(s + leak), times the lead if any, as a TransferFunction."""
        import control as ct

        tf = ct.tf([self.kp, self.kp * self.leak + self.ki], [1.0, self.leak])
        if self.lead_zero is not None and self.lead_pole is not None:
            tf = tf * ct.tf([1.0 / self.lead_zero, 1.0], [1.0 / self.lead_pole, 1.0])
        return tf

    def R_e_tf(self, v: float | None = None):
        """R_e(s) = K_e(v) (s + 2 pi f_z)^2 / (s (s + 2 pi f_p)^2) (eq. 10-11)."""
        import control as ct

        k = self.K_e(self.v if v is None else v)
        wz, wp = TWO_PI * self.f_z, TWO_PI * self.f_p
        return ct.tf(k * np.array([1.0, 2 * wz, wz * wz]), [1.0, 2 * wp, wp * wp, 0.0])

    def loops(self, v: float | None = None, mu: float | None = None,
              vehicle: VehicleParams | None = None,
              actuator: ActuatorParams | None = None) -> CPCLoops:
        """This controller's loops on a plant (default: the design plant), K_e by eq. (11)."""
        v = self.v if v is None else check_speed(v)
        mu = self.mu if mu is None else check_mu(mu)
        return CPCLoops(
            vehicle=self.vehicle if vehicle is None else vehicle,
            actuator=self.actuator if actuator is None else actuator,
            v=v, mu=mu, kp=self.kp, ki=self.ki, leak=self.leak, lead_zero=self.lead_zero,
            lead_pole=self.lead_pole, K_e=self.K_e(v), w_z=TWO_PI * self.f_z,
            w_p=TWO_PI * self.f_p,
        )

    def to_dict(self) -> dict:
        """JSON-serialisable summary (see :func:`design_summary_json`)."""
        return design_summary_json(self)


# ------------------------------------------------------------------------------------ design
def design_cpc(vehicle, actuator=None, v: float = 25.0, mu: float = 1.0,
               specs: CPCSpecs | None = None) -> CPCDesign:
    """Design R_r, T_r, f_bw and R_e at speed v [m/s] and friction mu (Sec. II-B, eq. 5-11)."""
    single_threaded_blas()  # small matrices: BLAS threads only cost (swerve.runtime)
    vehicle = as_vehicle(vehicle)
    actuator = as_actuator(actuator)
    v = check_speed(v)
    mu = check_mu(mu)
    if specs is None:
        specs = CPCSpecs()
    if not isinstance(specs, CPCSpecs):
        raise DesignError(f"specs must be CPCSpecs, got {specs!r}")
    # a design is immutable and takes ~1-3 s: runs, sweeps and validations at one speed and
    # friction share it (swerve.control.design.cache, also across processes)
    from swerve.control.design.cache import cached

    return cached("cpc", (vehicle, actuator, v, mu, specs),
                  lambda: _design(vehicle, actuator, v, mu, specs))


def _closed_loop_summary(loops: CPCLoops, v: float, mu: float) -> dict:
    """The input-loop block of both loops closed; DesignError if the Pade-5 loop is unstable."""
    ins = input_summary(loops)
    if not ins["stable"]:
        raise DesignError(
            f"closed loop (both loops, Pade-5 delay) is unstable at v = {v:g} m/s, mu = {mu:g}: "
            f"largest pole real part {ins['max_pole_real']:.3g} 1/s"
        )
    return ins


def _design(vehicle, actuator, v: float, mu: float, specs: CPCSpecs) -> CPCDesign:
    """The three steps in turn (Sec. II-B): R_r, then T_r and f_bw (eq. 6-9), then R_e (10-11)."""
    notes: list[str] = [SCHEDULE_NOTE]
    y, yl, ys = yaw_loop_step(vehicle, actuator, v, mu, specs, notes)
    p, ps = preview_step(yl, specs, ys, notes)
    lat, ll, ls = lateral_loop_step(yl, specs, v, notes)
    ins = _closed_loop_summary(ll, v, mu)
    return CPCDesign(
        vehicle=vehicle, actuator=actuator, v=v, mu=mu, specs=specs,
        kp=y["kp"], ki=y["ki"], leak=y["leak"], lead_zero=y["lead_zero"],
        lead_pole=y["lead_pole"], T_r=p["T_r"], f_bw=p["f_bw"], T_min=1.0 / p["f_bw"],
        K_e_ref=lat["K_e"], f_z=hz(lat["w_z"]), f_p=hz(lat["w_p"]), v_ref=v,
        yaw_loop=ys, preview=ps, lateral_loop=ls, input_loop=ins, notes=notes,
    )


# ---------------------------------------------------------------------------------- analysis
def analyse(design: CPCDesign, v: float | None = None, mu: float | None = None,
            vehicle: VehicleParams | None = None, actuator: ActuatorParams | None = None) -> dict:
    """The design's fixed controller (K_e by eq. 11) on another plant: every summary block."""
    loops = design.loops(v, mu, vehicle, actuator)
    ys = yaw_summary(loops)
    T_r_fit = fit_preview_time(loops, tuple(design.preview.get("fit_band_hz",
                                                               (0.05, design.f_bw))))
    try:
        f_bw = preview_bandwidth(loops, design.T_r, design.specs.preview_error)
    except DesignError:
        f_bw = math.nan
    try:
        f_bw_refit = preview_bandwidth(loops, T_r_fit, design.specs.preview_error)
    except DesignError:
        f_bw_refit = math.nan
    return {
        "v": loops.v,
        "speed_kmh": mps_to_kmh(loops.v),
        "mu": loops.mu,
        "yaw_loop": ys,
        "preview": {"T_r_s": design.T_r, "valid_bandwidth_hz": f_bw,
                    "T_r_refit_s": T_r_fit, "valid_bandwidth_refit_hz": f_bw_refit},
        "lateral_loop": lateral_summary(loops, design.K_e_ref, design.v_ref),
        "input_loop": input_summary(loops),
    }


# ----------------------------------------------------------------------------------- summary
def _clean(x):
    """JSON-safe: numpy scalars -> float, inf/nan -> None, recursively."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


def design_summary_json(design: CPCDesign) -> dict:
    """The JSON summary of a design (CLI ``swerve design``); inf / nan margins become null."""
    a = design.actuator
    return _clean({
        "vehicle": design.vehicle.name,
        "speed_kmh": mps_to_kmh(design.v),
        "v": design.v,
        "mu": design.mu,
        "actuator": {"natural_freq_hz": a.natural_freq_hz, "damping": a.damping,
                     "delay_s": a.delay_s},
        "specs": design.specs.to_dict(),
        "yaw_loop": design.yaw_loop,
        "preview": design.preview,
        "lateral_loop": design.lateral_loop,
        "input_loop": design.input_loop,
        "steering": steering_summary(design),
        "notes": list(design.notes),
    })


def steering_summary(design: CPCDesign) -> dict:
    """What the road-wheel rate limit lets the planner ask (PlannerConfig.rho_rate_max)."""
    from swerve.control.design.steering import (
        STEER_RATE_USE,
        curvature_rate_limit,
        steer_rate_per_curvature_rate,
    )

    return {"max_steer_rate_radps": design.vehicle.max_steer_rate,
            "steer_rate_per_curvature_rate_radm": steer_rate_per_curvature_rate(design),
            "rate_use": STEER_RATE_USE, "rho_rate_max_1pms": curvature_rate_limit(design)}


__all__ = ["SCHEDULE_NOTE", "CPCDesign", "analyse", "design_cpc", "design_summary_json",
           "steering_summary"]
