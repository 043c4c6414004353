"""A run on a curve starts in steady cornering: plant and controller settled on the lead-in
arc, then put where the run starts (with its offsets)."""

import math

import numpy as np
import pytest

from swerve.control.design import design_cpc
from swerve.control.discrete import DiscreteSS
from swerve.control.trackers import tracker
from swerve.experiments.run import SETTLE_S, make_plant
from swerve.road.path import ReferencePath
from swerve.sim.simulate import lead_in_arc, simulate
from swerve.vehicle import ActuatorParams, get_preset

VEH = get_preset("compact-sedan")
V = 25.0  # 90 km/h


@pytest.fixture(scope="module")
def design():
    return design_cpc(VEH, None, v=V, mu=0.9)


def _run(design, plant, kappa, settle, ctl="cpc", **kw):
    path = ReferencePath.from_curvature([0.0, 600.0], [kappa, kappa])
    pl = make_plant(plant, VEH, ActuatorParams(), mu=0.9)
    return simulate(pl, tracker(ctl, design), path, 10.0, V, settle=settle,
                    stop_at_standstill=False, **kw).arrays


@pytest.mark.parametrize("plant", ["single-track", "commonroad-mb"])
@pytest.mark.parametrize("kappa", [1 / 250, -1 / 250])
def test_lane_keeping_on_a_250_m_radius_from_t0(design, plant, kappa):
    a = _run(design, plant, kappa, SETTLE_S)
    assert np.max(np.abs(a["e_cg"])) < 0.03  # the bar
    assert a["r"][0] == pytest.approx(V * kappa, rel=0.03)  # already cornering at t = 0
    cold = _run(design, plant, kappa, 0.0)
    assert np.max(np.abs(cold["e_cg"])) > 0.1  # the start-up transient it removes


def test_settle_keeps_the_runs_offsets(design):
    a = _run(design, "single-track", 1 / 250, SETTLE_S, lateral_offset=0.5, heading_offset=0.02)
    b = _run(design, "single-track", 1 / 250, SETTLE_S)
    # the offsets on top of the settled car (whose body yaw is off the path by its side slip)
    assert a["e_cg"][0] - b["e_cg"][0] == pytest.approx(0.5, abs=1e-3)
    assert a["dpsi"][0] - b["dpsi"][0] == pytest.approx(0.02, abs=1e-4)
    assert a["r"][0] == pytest.approx(b["r"][0])


def test_settle_is_nothing_on_a_straight_start(design):
    a = _run(design, "single-track", 0.0, SETTLE_S)
    b = _run(design, "single-track", 0.0, 0.0)
    for k in ("x", "y", "delta", "e_cg"):
        np.testing.assert_array_equal(a[k], b[k])


def test_lead_in_arc_ends_tangent_at_the_path_start():
    path = ReferencePath.from_curvature([0.0, 100.0], [0.01, 0.01], x0=3.0, y0=-2.0, psi0=0.4)
    arc = lead_in_arc(path, 150.0, 50.0)
    x, y, p = arc.pose_at(150.0)
    assert (x, y, p) == pytest.approx(path.pose_at(0.0), abs=1e-6)
    assert np.all(arc.kappa == 0.01)
    assert arc.length == pytest.approx(200.0)


def test_discrete_integrator_holds_a_primed_output():
    wz, wp = 2 * math.pi * 0.1, 2 * math.pi * 0.5
    f = DiscreteSS([1.0, 2 * wz, wz * wz], [1.0, 2 * wp, wp * wp, 0.0], 0.01)
    f.set_steady(0.02)
    for _ in range(500):
        assert f.output(0.0) == pytest.approx(0.02, rel=1e-9)
        f.update(0.0)
    with pytest.raises(ValueError, match="no integrator"):
        DiscreteSS([1.0], [1.0, 2.0], 0.01).set_steady(1.0)
