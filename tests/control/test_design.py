"""Tests of the CPC design (Sec. II-B, eq. 5-11): specs met, stability, preview, bad input."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from swerve.control.design import (
    SCHEDULE_NOTE,
    CPCDesign,
    CPCSpecs,
    GainSchedule,
    analyse,
    design_cpc,
    design_summary_json,
    fit_preview_time,
    friction_sensitivity,
    preview_error,
    preview_responses,
    robust_T_min,
    speed_sensitivity,
)
from swerve.control.design.frequency import GRID_W, margins, pi_response
from swerve.control.design.yaw_loop import pi_for_crossover
from swerve.errors import DesignError
from swerve.units import kmh_to_mps
from swerve.vehicle.actuator import ActuatorParams
from swerve.vehicle.params import COMPACT_SEDAN

V90 = kmh_to_mps(90.0)
TWO_PI = 2.0 * math.pi


@pytest.fixture(scope="module")
def nominal(design_90) -> CPCDesign:
    return design_90


@pytest.fixture(scope="module")
def slow() -> CPCDesign:
    return design_cpc(COMPACT_SEDAN, ActuatorParams(delay_s=0.16), V90, 0.9)


def _ratio_at_half_bw(d: CPCDesign, both: bool) -> tuple[float, float, float]:
    """(|e| with preview, |e| without, lower bound ||H| - 1|) at 0.5 f_bw, relative to |G_rho|."""
    lp = d.loops()
    w = np.array([math.pi * d.f_bw])
    g_rho = d.v**2 / (1j * w) ** 2
    e1 = abs(lp.error_per_rho(w, d.T_r, both=both)[0] / g_rho[0])
    e0 = abs(lp.error_per_rho(w, 0.0, both=both)[0] / g_rho[0])
    h = abs(lp.preview_ratio(w)[0])
    s_e = abs(1.0 / (1.0 + lp.lateral(w)[0])) if both else 1.0
    return e1, e0, abs(h - 1.0) * s_e


# ---------------------------------------------------------------------------- yaw-rate loop
def test_yaw_loop_meets_specs_and_is_as_fast_as_they_allow(nominal):
    y, sp = nominal.yaw_loop, nominal.specs
    assert y["phase_margin_deg"] >= sp.phase_margin_deg - 1.0
    assert y["gain_margin_db"] >= sp.gain_margin_db - 0.2
    # one spec binds (within the tolerance): the crossover is as high as the margins allow
    assert (y["phase_margin_deg"] - sp.phase_margin_deg < 1.0
            or y["gain_margin_db"] - sp.gain_margin_db < 0.2)
    assert 0.8 < y["crossover_hz"] < 1.5  # docs/paper.md: about 1.2 Hz
    assert y["crossover_hz"] < y["bandwidth_hz"] < 4.0  # docs/paper.md: about 3 Hz
    assert y["sensitivity_peak_db"] > 0.0
    assert nominal.kp > 0 and nominal.ki > 0 and nominal.leak > 0
    # 3 % more crossover with the same shape (PI zero ratio, boost ratio) breaks a margin
    wc = TWO_PI * y["crossover_hz"] * 1.03
    kp, ki, leak, zl, pl = pi_for_crossover(COMPACT_SEDAN, nominal.actuator, V90, 0.9, wc,
                                            y["zero_ratio"], sp.leak_ratio,
                                            y["lead_ratio"] or 1.0)
    lp = replace(nominal.loops(), kp=kp, ki=ki, leak=leak, lead_zero=zl, lead_pole=pl, K_e=0.0)
    m = margins(lp.yaw(GRID_W), GRID_W, lp.yaw)
    assert m.phase_margin_deg < sp.phase_margin_deg or m.gain_margin_db < sp.gain_margin_db


def test_yaw_margins_match_python_control_with_pade(nominal):
    import control as ct

    act = nominal.actuator.ss_pade(8)
    from swerve.vehicle.linear import single_track

    st = single_track(COMPACT_SEDAN, V90, 0.9)
    plant = ct.ss(st.A, st.B, st.C[1:2], st.D[1:2])
    L = nominal.R_r_tf() * ct.tf(plant) * ct.tf(act)
    gm, pm, _, wc = ct.margin(L)
    assert pm == pytest.approx(nominal.yaw_loop["phase_margin_deg"], abs=0.2)
    assert 20 * math.log10(gm) == pytest.approx(nominal.yaw_loop["gain_margin_db"], abs=0.05)


def test_controller_transfer_functions(nominal):
    w = np.array([0.3, 3.0, 30.0])
    rr = nominal.R_r_tf()(1j * w)
    assert np.allclose(rr, pi_response(nominal.kp, nominal.ki, nominal.leak, w, nominal.lead_zero,
                                       nominal.lead_pole))
    v = 30.0
    re = nominal.R_e_tf(v)(1j * w)
    wz, wp = TWO_PI * nominal.f_z, TWO_PI * nominal.f_p
    s = 1j * w
    assert np.allclose(re, nominal.K_e(v) * (s + wz) ** 2 / (s * (s + wp) ** 2))
    assert nominal.K_e(v) == pytest.approx(nominal.K_e_ref * V90 / v)  # eq. (11)
    assert nominal.v_ref == V90
    with pytest.raises(DesignError):
        nominal.K_e(0.0)


# ---------------------------------------------------------------------------------- preview
def test_preview_fit_and_valid_bandwidth(nominal):
    lp = nominal.loops()
    lo, hi = nominal.preview["fit_band_hz"]
    assert lo == 0.05 and hi == pytest.approx(nominal.f_bw, rel=1e-3)  # band edge = f_bw
    assert fit_preview_time(lp, (lo, hi)) == pytest.approx(nominal.T_r, rel=1e-6)
    # least squares: the fitted T_r has the smallest phase residual over the band
    wf = TWO_PI * np.linspace(lo, hi, 200)
    ph = np.unwrap(np.angle(lp.preview_ratio(wf)))

    def res(t):
        return float(np.sum((ph + wf * t) ** 2))

    assert res(nominal.T_r) < min(res(1.03 * nominal.T_r), res(0.97 * nominal.T_r))
    assert nominal.T_min == pytest.approx(1.0 / nominal.f_bw)
    assert nominal.preview["limited_by"] == "preview error"
    f = nominal.f_bw
    w = TWO_PI * np.geomspace(0.01, f * 0.999, 400)
    assert np.all(preview_error(lp, nominal.T_r, w) < nominal.specs.preview_error)
    assert preview_error(lp, nominal.T_r, np.array([TWO_PI * f * 1.01]))[0] > 0.2
    assert 0.15 < nominal.T_r < 0.3 and 0.5 < nominal.f_bw < 1.1  # paper: 0.25 s, 0.8 Hz


def test_preview_cuts_the_tracking_error(nominal):
    """Sinusoidal curvature at 0.5 f_bw, linear plant, frequency domain: with the designed T_r
    the lateral error is below 10 % of the error without preview (the issue's bar)."""
    for kmh in (50.0, 90.0, 130.0):
        d = nominal if kmh == 90.0 else design_cpc(COMPACT_SEDAN, None, kmh_to_mps(kmh), 0.9)
        e1, e0, bound = _ratio_at_half_bw(d, both=False)
        b1, b0, _ = _ratio_at_half_bw(d, both=True)
        assert b1 / b0 == pytest.approx(e1 / e0, rel=1e-9)  # 1/(1 + L_e) is common to both
        assert e1 / e0 < 0.10, kmh
        assert bound <= e1 * (1 + 1e-9)  # ||H| - 1| bounds the error for every T_r
        assert d.preview["half_band_error_ratio"] == pytest.approx(e1 / e0, rel=1e-9)


def test_plain_pi_falls_short_of_the_half_band_bar_at_90kmh():
    """Why the boost: a plain PI's |G_rho^CL / G_rho| droops ~8 % at 0.5 f_bw at 90 km/h, and
    ||H| - 1| bounds the error for every T_r above 10 % of the no-preview error."""
    d = design_cpc(COMPACT_SEDAN, None, V90, 0.9, CPCSpecs(lag=False))
    assert d.lead_zero is None
    e1, e0, bound = _ratio_at_half_bw(d, both=False)
    assert bound / e0 > 0.10 and e1 / e0 > 0.10


def test_boost_costs_no_robustness(nominal):
    """The chosen boost keeps the worst yaw PM over 50-130 km/h x mu 0.3-1 at least the PI's."""
    from swerve.control.design.yaw_loop import ROBUST_MUS, ROBUST_SPEED_RATIOS

    plain = design_cpc(COMPACT_SEDAN, None, V90, 0.9, CPCSpecs(lag=False))
    assert nominal.lead_zero is not None and nominal.lead_pole < nominal.lead_zero  # a boost

    def worst(d):
        out = math.inf
        for r in ROBUST_SPEED_RATIOS:
            for m in ROBUST_MUS:
                lp = d.loops(v=V90 * r, mu=m)
                out = min(out, margins(lp.yaw(GRID_W), GRID_W, lp.yaw).phase_margin_deg)
        return out

    assert worst(nominal) >= worst(plain) - 0.5  # search grid against exact margins
    assert nominal.f_bw > plain.f_bw * 0.98  # and the valid bandwidth is not traded away


def test_outer_loop_removes_steady_state_error(nominal):
    lp = nominal.loops()
    w = np.array([1e-4])
    g_rho = nominal.v**2 / (1j * w) ** 2
    rel_both = abs(lp.error_per_rho(w, nominal.T_r, both=True)[0] / g_rho[0])
    rel_yaw = abs(lp.error_per_rho(w, nominal.T_r, both=False)[0] / g_rho[0])
    assert rel_yaw == pytest.approx(nominal.yaw_loop["dc_tracking_error"], abs=2e-3)
    assert rel_both < 1e-5


# ----------------------------------------------------------------------------- lateral loop
def test_lateral_loop_meets_specs(nominal):
    lat, sp = nominal.lateral_loop, nominal.specs
    assert not lat["relaxed"] and lat["specs_met"]
    assert lat["crossover_hz"] == pytest.approx(sp.lateral_crossover_hz, rel=0.02)
    assert lat["phase_margin_deg"] >= sp.lateral_phase_margin_deg - 1.0
    assert lat["phase_margin_deg"] <= sp.lateral_phase_margin_deg + 1.0
    # the free parameter: R_e's phase maximum sits at the crossover
    assert math.sqrt(nominal.f_z * nominal.f_p) == pytest.approx(lat["crossover_hz"], rel=1e-6)
    assert nominal.f_z < lat["crossover_hz"] < nominal.f_p
    inp = nominal.input_loop
    assert inp["stable"] and inp["max_pole_real"] < 0
    assert inp["phase_margin_deg"] >= sp.input_phase_margin_deg - 1.0
    assert inp["gain_margin_db"] >= sp.input_gain_margin_db - 0.2


def test_integrator_remedy_bias_leaves_no_offset(nominal):
    lp = nominal.loops()
    cl = lp.closed_loop_ss()
    # a yaw-rate bias b enters as the steering offset -R_r b: DC response of (r, e_cg) to it
    x = np.linalg.solve(cl.A, -cl.B[:, 0])
    y = cl.C @ x + cl.D[:, 0]
    assert np.all(np.isfinite(x)) and np.max(np.abs(x)) < 1e3
    assert np.allclose(y, 0.0, atol=1e-9)
    # without the leak the integrator pair puts a pole at s = 0 (docs/paper.md)
    p0 = replace(lp, leak=0.0).closed_loop_poles()
    assert abs(np.max(p0.real)) < 1e-6
    assert np.max(lp.closed_loop_poles().real) < -0.05


# ---------------------------------------------------------------------------------- stability
def test_scheduled_90kmh_design_stable_over_speed_and_friction(nominal):
    for kmh in (50.0, 70.0, 90.0, 110.0, 130.0):
        for mu in (0.3, 0.5, 0.7, 0.9, 1.0):
            lp = nominal.loops(v=kmh_to_mps(kmh), mu=mu)
            p5 = lp.closed_loop_poles(5)
            assert np.max(p5.real) < -0.05, (kmh, mu)
            assert np.max(lp.closed_loop_poles(8).real) < -0.05, (kmh, mu)
            a = analyse(nominal, v=kmh_to_mps(kmh), mu=mu)
            assert a["input_loop"]["stable"]
            assert a["yaw_loop"]["phase_margin_deg"] > 20 and a["yaw_loop"]["gain_margin_db"] > 3


def test_design_works_from_30_to_160_kmh():
    for kmh in (30.0, 50.0, 70.0, 110.0, 130.0, 160.0):
        d = design_cpc(COMPACT_SEDAN, None, kmh_to_mps(kmh), 0.9)
        sp = d.specs
        assert d.yaw_loop["phase_margin_deg"] >= sp.phase_margin_deg - 1.0, kmh
        assert d.yaw_loop["gain_margin_db"] >= sp.gain_margin_db - 0.2, kmh
        assert d.lateral_loop["phase_margin_deg"] >= sp.lateral_phase_margin_deg - 1.0, kmh
        assert d.input_loop["stable"], kmh
        assert d.input_loop["phase_margin_deg"] >= sp.input_phase_margin_deg - 1.0, kmh
        assert d.T_r > 0.0 and d.f_bw > 0.1, kmh
        if d.lateral_loop["relaxed"]:
            assert any("lateral loop relaxed" in n for n in d.notes)
        else:
            assert d.lateral_loop["crossover_hz"] == pytest.approx(0.3, rel=0.02)


# ------------------------------------------------------------------------------ slow actuator
def test_slow_actuator_lowers_bandwidth_and_lengthens_T_min(nominal, slow):
    assert slow.yaw_loop["bandwidth_hz"] < 0.7 * nominal.yaw_loop["bandwidth_hz"]
    assert slow.yaw_loop["crossover_hz"] < 0.7 * nominal.yaw_loop["crossover_hz"]
    assert slow.T_min >= 1.2 * nominal.T_min
    assert slow.T_r > nominal.T_r
    assert slow.yaw_loop["phase_margin_deg"] >= 44.0 and slow.yaw_loop["gain_margin_db"] >= 5.8
    # the 0.3 Hz lateral crossover is relaxed by the documented rule, and it is recorded
    assert slow.lateral_loop["relaxed"] and slow.lateral_loop["crossover_hz"] < 0.3
    assert any("lateral loop relaxed" in n for n in slow.notes)
    assert slow.input_loop["stable"] and slow.input_loop["phase_margin_deg"] >= 44.0


def test_preview_error_alone_does_not_lengthen_T_min_for_the_slow_loop(nominal, slow):
    """Why the f_bw cap exists: the slow loop's G_rho^CL is a longer but cleaner delay."""
    loose = design_cpc(COMPACT_SEDAN, ActuatorParams(delay_s=0.16), V90, 0.9,
                       CPCSpecs(f_bw_cap="none"))
    assert loose.T_min < 1.2 * nominal.T_min
    assert slow.preview["limited_by"] == "yaw-loop crossover"
    assert slow.f_bw == pytest.approx(slow.yaw_loop["crossover_hz"], rel=1e-6)


# --------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "kwargs, text",
    [
        (dict(actuator={"delay_s": -0.1}), "delay"),
        (dict(actuator={"damping": 0.0}), "damping"),
        (dict(actuator={"damping": -0.2}), "damping"),
        (dict(v=0.0), "speed"),
        (dict(v=-5.0), "speed"),
        (dict(mu=0.0), "mu"),
        (dict(mu=1.6), "mu"),
        (dict(specs=CPCSpecs(phase_margin_deg=89.0, gain_margin_db=40.0)), "PM >= 89"),
        (dict(vehicle="no-such-car"), "preset"),
    ],
)
def test_bad_input_raises_design_error(kwargs, text):
    args = dict(vehicle=COMPACT_SEDAN, actuator=None, v=V90, mu=0.9)
    args.update(kwargs)
    with pytest.raises(DesignError, match=text):
        design_cpc(**args)


def test_forced_bad_actuator_and_bad_specs():
    act = ActuatorParams()
    object.__setattr__(act, "delay_s", -0.05)
    with pytest.raises(DesignError, match="delay"):
        design_cpc(COMPACT_SEDAN, act, V90, 0.9)
    for bad in (dict(phase_margin_deg=95.0), dict(gain_margin_db=-1.0),
                dict(preview_error=0.0), dict(leak_ratio=0.0), dict(f_bw_cap="x"),
                dict(fit_band_hz=(0.5, 0.1))):
        with pytest.raises(DesignError):
            CPCSpecs(**bad)
    with pytest.raises(DesignError):
        design_cpc(COMPACT_SEDAN, None, V90, 0.9, specs={"phase_margin_deg": 45})


# ------------------------------------------------------------------------- summary and notes
def test_summary_json(nominal):
    s = design_summary_json(nominal)
    text = json.dumps(s, allow_nan=False)
    assert json.loads(text) == s
    assert s == nominal.to_dict()
    for block, keys in {
        "yaw_loop": ("kp", "ki", "crossover_hz", "phase_margin_deg", "gain_margin_db",
                     "bandwidth_hz"),
        "preview": ("T_r_s", "valid_bandwidth_hz", "T_min_s"),
        "lateral_loop": ("K_e", "f_z_hz", "f_p_hz", "crossover_hz", "phase_margin_deg"),
        "input_loop": ("crossover_hz", "phase_margin_deg", "gain_margin_db"),
        "steering": ("steer_rate_per_curvature_rate_radm", "rho_rate_max_1pms"),
    }.items():
        for k in keys:
            assert isinstance(s[block][k], float), (block, k)
    assert s["vehicle"] == "compact-sedan"
    assert s["speed_kmh"] == pytest.approx(90.0)
    assert s["mu"] == 0.9 and s["actuator"]["delay_s"] == 0.06
    assert SCHEDULE_NOTE in s["notes"]
    assert SCHEDULE_NOTE == ("Unless overridden a run uses the design for its own speed and "
                             "friction.")


def test_lead_option():
    d = design_cpc(COMPACT_SEDAN, None, V90, 0.9, CPCSpecs(lead=True))
    assert d.lead_zero is not None and d.lead_pole is not None and d.lead_pole > d.lead_zero
    assert d.yaw_loop["phase_margin_deg"] >= 44.0 and d.yaw_loop["gain_margin_db"] >= 5.8
    assert any("lead requested" in n for n in d.notes)
    assert d.input_loop["stable"]


def test_design_is_fast_and_deterministic(nominal):
    d = design_cpc(COMPACT_SEDAN, None, V90, 0.9)
    assert d.kp == nominal.kp and d.T_r == nominal.T_r and d.K_e_ref == nominal.K_e_ref


# ------------------------------------------------------------------------------ sensitivities
def test_speed_sensitivity(nominal):
    sp = (50.0, 90.0, 130.0)
    st = speed_sensitivity(nominal, sp)
    fx, rd = st["fixed"], st["redesign"]
    assert fx["valid_bandwidth_hz"][1] == pytest.approx(nominal.f_bw, rel=1e-6)
    assert np.all(fx["stable"]) and np.all(rd["stable"])
    assert fx["K_e"] == pytest.approx(nominal.K_e_ref * V90 / kmh_to_mps(np.array(sp)))
    assert np.all(np.diff(rd["T_r_s"]) > 0)  # more preview at higher speed
    r = preview_responses(nominal, sp)
    assert r["G_cl_over_v2"].shape == (3, len(r["f_hz"]))
    lo = r["f_hz"] < 0.02
    assert np.allclose(np.abs(r["G_cl_over_v2"][:, lo] / r["double_integrator"][lo]), 1.0,
                       atol=0.05)


def test_friction_sensitivity(nominal):
    fs = friction_sensitivity(nominal, (0.2, 0.6, 0.9))
    assert fs["e_per_rref"].shape == (3, len(fs["f_hz"]))
    assert np.all(fs["stable"])
    w = TWO_PI * fs["f_hz"]
    assert np.allclose(fs["e_per_rref"][2], nominal.loops().error_per_rref(w))
    assert fs["valid_bandwidth_hz"][2] == pytest.approx(nominal.f_bw, rel=1e-6)


def test_robust_T_min():
    det = robust_T_min(COMPACT_SEDAN, None, V90, (0.5, 1.0), n=3, detail=True)
    assert det["T_min_s"] == pytest.approx(max(det["T_min_per_mu_s"]))
    lo = design_cpc(COMPACT_SEDAN, None, V90, 0.5).T_min
    assert det["T_min_s"] >= lo - 1e-12
    assert robust_T_min(COMPACT_SEDAN, None, V90, (0.5, 1.0), n=3) == det["T_min_s"]
    with pytest.raises(DesignError):
        robust_T_min(COMPACT_SEDAN, None, V90, (0.0, 1.0))


def test_gain_schedule():
    gs = GainSchedule(COMPACT_SEDAN, None, speeds=(kmh_to_mps(60), kmh_to_mps(120)), mus=(0.6, 1.0))
    d00 = gs.designs[0][0]
    g = gs.gains(kmh_to_mps(60), 0.6)
    for f in GainSchedule.FIELDS:
        if getattr(d00, f) is None:  # no series term: scheduled as a cancelling zero and pole
            assert g["lead_zero"] == pytest.approx(g["lead_pole"])
        else:
            assert g[f] == pytest.approx(getattr(d00, f))
    # the series term blends continuously: at each grid design the scheduled R_r is its own
    for row in gs.designs:
        for dd in row:
            gd = gs.at(dd.v, dd.mu)
            w = np.array([0.5, 2.0, 7.0])
            assert np.allclose(gd.R_r_tf()(1j * w), dd.R_r_tf()(1j * w), rtol=1e-9)
    mid = gs.gains(kmh_to_mps(90), 0.8)
    avg = np.mean([[d.kp for d in row] for row in gs.designs])
    assert mid["kp"] == pytest.approx(avg)
    d = gs.at(kmh_to_mps(90), 0.8)
    assert isinstance(d, CPCDesign) and d.v_ref == d.v == pytest.approx(25.0)
    assert d.K_e(d.v) == pytest.approx(mid["K_e_ref"])
    assert d.T_min == pytest.approx(1.0 / d.f_bw)
    assert d.input_loop["stable"]
    assert json.dumps(design_summary_json(d), allow_nan=False)
    assert "clamped" in gs.at(kmh_to_mps(200), 0.8).notes[0]


# ------------------------------------------------------------------------------------ plots
def test_plot_design(nominal, tmp_path):
    from swerve.report.design_plots import plot_design

    paths = plot_design(nominal, tmp_path)
    assert len(paths) == 6
    for p in paths:
        assert p.exists() and p.suffix == ".png" and p.stat().st_size > 20_000


def test_explicit_fit_band():
    d = design_cpc(COMPACT_SEDAN, None, V90, 0.9, CPCSpecs(fit_band_hz=(0.05, 1.0)))
    assert d.preview["fit_band_hz"] == [0.05, 1.0]
    assert fit_preview_time(d.loops(), (0.05, 1.0)) == pytest.approx(d.T_r, rel=1e-9)
    assert 0.15 < d.T_r < 0.3


@pytest.mark.parametrize("kmh", [30.0, 90.0])
def test_body_yaw_error_in_steady_cornering_is_minus_the_side_slip(kmh):
    """dpsi / rho at DC: the course follows the path (e_cg -> 0), so the body is turned from
    the path heading by minus its steady-state side slip, beta / rho = l_r - m l_f v^2 /
    (C_r L) (mu C_r the axle's stiffness at the road friction): positive at walking pace, past
    zero at speed. At the low-frequency end of the band it is within 1 % of that."""
    from swerve.vehicle.params import cornering_stiffness

    v = kmh_to_mps(kmh)
    d = design_cpc(COMPACT_SEDAN, None, v, 0.9)
    veh = COMPACT_SEDAN
    _, Cr = cornering_stiffness(veh, 0.9)
    L = veh.l_f + veh.l_r
    beta_per_rho = veh.l_r - veh.mass * veh.l_f * v * v / (Cr * L)
    dc = d.loops(v=v).yaw_error_per_rho(np.array([1e-4]), d.T_r)[0]
    assert abs(dc.imag) < 1e-3 * abs(beta_per_rho)
    assert dc.real == pytest.approx(-beta_per_rho, rel=0.01)
