"""Run figures for every kind of run: the built-ins, a TOML scenario on a curved road, CommonRoad
files (a road not along x, a rotated obstacle, no obstacles at all) and a peer planner's run;
and, independent of the figures, the data they draw: road edges against the limits and the
lanelet boundaries, lanelets, obstacles and the ego car in road coordinates."""

import dataclasses
import math
import re
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from swerve.bench.peer_run import PeerEvent
from swerve.bench.peers.base import PeerPlan
from swerve.experiments.run import run_case
from swerve.planning import Avoid, Brake
from swerve.report.run_plots import (
    commonroad_obstacle_outlines,
    lanelet_boundaries,
    plot_run,
    road_edges,
    run_stretch,
    to_road,
)
from swerve.scenarios.builtin import builtin_file, load_case

FILES = Path(str(resources.files("swerve.scenarios") / "commonroad_files"))
FIGURES = ("top_view.png", "map_view.png", "yaw_rate.png", "curvature.png",
           "tracking_error.png", "steering.png", "lateral_acceleration.png")
CURVATURE = 0.005  # [1/m] of the curved TOML road
COMMONROAD = {"zam_over": "ZAM_Over-1_1.xml", "deu_test": "DEU_Test-1_1_T-1.xml",
              "tutorial": "ZAM_Tutorial-1_1_T-1.xml"}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Runs by name, made once on first use."""
    cache: dict = {}
    tmp = tmp_path_factory.mktemp("cases")

    def get(name: str):
        if name not in cache:
            if name in COMMONROAD:
                pytest.importorskip("commonroad")
                case = load_case(FILES / COMMONROAD[name])
            elif name == "curved":
                text = builtin_file("paper-scenario-1").read_text()
                text = re.sub(r"(?m)^curvature_1pm = .*$", f"curvature_1pm = {CURVATURE}", text)
                text = text.replace('name = "paper-scenario-1"', 'name = "curved-road"')
                p = tmp / "curved.toml"
                p.write_text(text)
                case = load_case(p)
            else:
                case = load_case(name)
            cache[name] = run_case(case, oracles=False)
        return cache[name]

    return get


def _peer_run(run):
    """The run as if a peer had planned it: footprint-centre plans along the executed path
    every 0.1 s for 1 s (feasible), then one infeasible call (PeerEvents, verdict None)."""
    t = run.sim.arrays["t"]
    cx, cy, _ = run.ego_centre
    events = []
    for k in range(10):
        i = int(np.searchsorted(t, 0.1 * k))
        j = slice(i, min(len(t), i + 300), 10)
        plan = PeerPlan(True, t=t[j] - t[i], x=cx[j], y=cy[j], v=np.full(len(t[j]), 20.0))
        events.append(PeerEvent(float(t[i]), plan, 1000.0, "re-plan"))
    events.append(PeerEvent(1.0, PeerPlan(False), 1000.0, "re-plan"))
    return dataclasses.replace(run, events=events)


@pytest.mark.parametrize("name", ["paper-scenario-1", "paper-scenario-2", "paper-fig20",
                                  "curved", *COMMONROAD, "zam_over+peer"])
def test_every_run_gets_its_figures(runs, name, tmp_path):
    run = _peer_run(runs("zam_over")) if name == "zam_over+peer" else runs(name)
    if name == "tutorial":  # its only car starts behind the ego car: a road user, no threat
        assert [tr.id for tr in run.tracks] == [42]
        assert all(not isinstance(e.verdict, Avoid | Brake) for e in run.events)
    figs = plot_run(run, tmp_path, label="test")
    assert [p.name for p, _ in figs] == list(FIGURES)
    for p, caption in figs:
        assert p.parent == tmp_path and p.stat().st_size > 10_000, p
        assert caption


def test_tracks_are_looked_up_by_id(runs, tmp_path):
    """Tracks in another order than their ids (and a log keyed by id): still plots."""
    run = runs("paper-scenario-2")
    (tr,) = run.tracks
    other = dataclasses.replace(tr, id=7)
    moved = dataclasses.replace(run, tracks=[other],
                                obstacle_log={7: run.obstacle_log[tr.id]})
    assert len(plot_run(moved, tmp_path)) == len(FIGURES)


@pytest.mark.parametrize("name", ["zam_over", "deu_test", "tutorial"])
def test_road_edges_are_the_limits_and_the_lanelet_network_outline(runs, name):
    """Each drawn road edge is at ``limits.left``/``right`` from the lane centre line and, on
    these files (constant cross-section), where the map is, on the outline of the lanelet
    network: the outer bounds of the outermost lanelets (the run ends at the map's end; the
    drawn stretch goes on a little beyond it)."""
    shapely = pytest.importorskip("shapely")
    from shapely.ops import unary_union

    run = runs(name)
    assert run.summary["commonroad"]["road_beyond_map_m"] == 0.0
    edges = road_edges(run)
    lo, hi = run_stretch(run)
    assert edges["s"][0] == pytest.approx(lo) and edges["s"][-1] == pytest.approx(hi)
    lanelets = lanelet_boundaries(run)
    net = run.commonroad.scenario.lanelet_network
    assert {i for i, _, _ in lanelets} == {ll.lanelet_id for ll in net.lanelets}
    for i, lb, rb in lanelets:  # the output frame is the scenario's own: the vertices as given
        ll = net.find_lanelet_by_id(i)
        np.testing.assert_allclose(lb, ll.left_vertices, atol=1e-9)
        np.testing.assert_allclose(rb, ll.right_vertices, atol=1e-9)
    area = unary_union([shapely.Polygon(np.vstack([lb, rb[::-1]])).buffer(0)
                        for _, lb, rb in lanelets])
    for side, e_lim in (("left", run.limits.left), ("right", run.limits.right)):
        P = edges[side]
        s, e = run.road.to_frenet(P[:, 0], P[:, 1])
        np.testing.assert_allclose(e, e_lim, atol=1e-6)
        np.testing.assert_allclose(s, edges["s"], atol=1e-3)
        mapped = s <= run.s_front0 + run.summary["commonroad"]["map_ahead_m"]
        assert mapped.sum() > 0.5 * len(s)
        pts = shapely.points(P[mapped])
        assert np.all(shapely.contains(area.buffer(0.02), pts)), side
        d = shapely.distance(area.boundary, pts)
        assert np.max(d) < 0.02, (side, float(np.max(d)))
    np.testing.assert_allclose(run.road.to_frenet(*edges["centre"].T)[1], 0.0, atol=1e-6)


def test_road_edges_on_a_curved_toml_road_are_arcs_about_its_centre(runs):
    """Output frame (ego front bumper at t = 0, x along its heading) back to the world: the
    edges are circles about the road's centre of curvature (0, 1/k), radii 1/k - limit."""
    run = runs("curved")
    edges = road_edges(run)
    x0, y0, p0 = run.frame
    c, s = math.cos(p0), math.sin(p0)
    R = 1.0 / CURVATURE
    for side, e_lim in (("left", run.limits.left), ("right", run.limits.right),
                        ("centre", 0.0)):
        xo, yo = edges[side].T
        xw, yw = x0 + c * xo - s * yo, y0 + s * xo + c * yo
        np.testing.assert_allclose(np.hypot(xw, yw - R), R - e_lim, atol=2e-3)
    # the left edge at the ego front bumper's station: beside the bumper, 5.25 m left of it
    at = road_edges(run, s_range=(run.s_front0, run.s_front0 + 1.0))
    assert at["s"][0] == run.s_front0
    assert at["left"][0] == pytest.approx([0.0, run.limits.left], abs=0.1)


def test_obstacle_and_ego_in_road_coordinates_on_a_curved_road(runs):
    """The top view's coordinates: the TOML obstacle (x 25 m, y 0, 4.5 m long) and the ego
    footprint centre at t = 0 (half a car behind the front bumper) where the scenario puts
    them, on a road that turns."""
    run = runs("curved")
    (tr,) = run.tracks
    ox, oy, _ = run.obstacle_log[tr.id]
    s, e = to_road(run, ox[:1], oy[:1])
    assert (float(s[0]), float(e[0])) == pytest.approx((25.0 + 4.5 / 2, 0.0), abs=1e-3)
    cx, cy, _ = run.ego_centre
    s, e = to_road(run, cx[:1], cy[:1])
    L = run.summary["vehicle"]["length_m"]
    assert (float(s[0]), float(e[0])) == pytest.approx((-L / 2, 0.0), abs=0.02)


def test_lanelets_in_road_coordinates(runs):
    """The top view's lanelet boundaries on ZAM_Over (a curved road, not along x): over the
    stretch of the run the outermost ones are the road limits, the others between them."""
    run = runs("zam_over")
    lo, hi = run_stretch(run)
    es = []
    for _, lb, rb in lanelet_boundaries(run):
        for b in (lb, rb):
            s, e = to_road(run, b[:, 0], b[:, 1])  # output frame = world here
            win = (s + run.s_front0 > lo) & (s + run.s_front0 < hi)
            es.append(e[win])
    es = np.concatenate(es)
    assert len(es) > 100
    assert es.max() == pytest.approx(run.limits.left, abs=0.02)
    assert es.min() == pytest.approx(run.limits.right, abs=0.02)
    assert np.any((es > run.limits.right + 0.5) & (es < run.limits.left - 0.5))  # lane divider


def test_commonroad_obstacles_drawn_from_the_file(runs):
    """The map view's CommonRoad shapes at t = 0: every obstacle of the file (the tutorial's
    car behind the ego), where the file has it."""
    run = runs("tutorial")
    outlines = commonroad_obstacle_outlines(run)
    assert {i for i, _ in outlines} == {tr.id for tr in run.tracks} == {42}
    for i, P in outlines:
        ob = run.commonroad.scenario.obstacle_by_id(i)
        centre = np.asarray(ob.initial_state.position)
        assert P[:-1].mean(axis=0) == pytest.approx(centre, abs=1e-6)
    assert commonroad_obstacle_outlines(runs("paper-scenario-1")) == []
    assert lanelet_boundaries(runs("paper-scenario-1")) == []
