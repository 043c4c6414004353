"""``swerve bench planners``: cases, the peer loop, the table and the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

pytest.importorskip("commonroad")
pytest.importorskip("casadi")

from swerve.bench.planners import (  # noqa: E402
    BUILTIN_CASES,
    INJECTED_GAPS_M,
    INJECTED_SPEEDS_KMH,
    BenchCase,
    CaseResult,
    cases_from_dir,
    commonroad_dir,
    default_cases,
    run_one,
    summarise,
)
from swerve.cli import app  # noqa: E402
from swerve.errors import ScenarioError  # noqa: E402

ZAM = str(commonroad_dir() / "ZAM_Over-1_1.xml")


def test_default_cases_ship_with_the_package():
    cases = default_cases()
    names = [c.name for c in cases]
    assert len(set(names)) == len(names)
    for b in BUILTIN_CASES:
        assert b in names
    xmls = sorted(p.name for p in commonroad_dir().glob("*.xml"))
    assert len(xmls) >= 2
    for x in xmls:  # every shipped file as it is
        assert any(c.source.endswith(x) and c.obstacle_at_m is None for c in cases)
    injected = [c for c in cases if c.obstacle_at_m is not None]
    assert {c.speed_kmh for c in injected} == set(INJECTED_SPEEDS_KMH)
    assert {c.obstacle_at_m for c in injected} == set(INJECTED_GAPS_M)


def test_cases_from_dir(tmp_path):
    with pytest.raises(ScenarioError, match="--scenarios"):
        cases_from_dir(tmp_path / "missing")
    with pytest.raises(ScenarioError, match="no .xml or .toml"):
        cases_from_dir(tmp_path)
    (tmp_path / "a.xml").write_bytes((commonroad_dir() / "ZAM_Over-1_1.xml").read_bytes())
    cs = cases_from_dir(tmp_path)
    assert len(cs) == 1 + len(INJECTED_GAPS_M) * len(INJECTED_SPEEDS_KMH)
    assert len(cases_from_dir(tmp_path, inject=False)) == 1


def test_summary_ratios_and_peer_only_successes():
    rs = [CaseResult("a", "swerve", "ok", success=False, latencies_us=[100.0, 300.0],
                     max_tracking_error_m=0.2),
          CaseResult("a", "nmpc", "ok", success=True, latencies_us=[40e3, 60e3, 50e3],
                     max_tracking_error_m=0.3),
          CaseResult("b", "swerve", "ok", success=True, latencies_us=[200.0],
                     max_tracking_error_m=0.1),
          CaseResult("b", "nmpc", "ok", success=True, latencies_us=[50e3],
                     max_tracking_error_m=0.25),
          CaseResult("c", "swerve", "refused", message="no lanelet")]
    out = summarise(rs, ("swerve", "nmpc"))
    assert out["cases"] == 2 and out["refused"] == ["c"]
    sw, nm = out["planners"]["swerve"], out["planners"]["nmpc"]
    assert sw["success_rate"] == 0.5 and nm["success_rate"] == 1.0
    assert sw["median_latency_ms"] == pytest.approx(0.2)
    assert nm["median_latency_ms"] == pytest.approx(50.0)
    assert sw["p99_latency_ms"] == pytest.approx(np.percentile([0.1, 0.3, 0.2], 99))
    assert out["latency_ratio"]["nmpc"] == pytest.approx(250.0)
    assert sw["max_tracking_error_m"] == 0.2
    assert out["peer_only_successes"] == [{"case": "a", "planner": "nmpc"}]
    json.dumps(out, allow_nan=False)


@pytest.fixture(scope="module")
def zam_injected():
    """ZAM_Over at 60 km/h with an obstacle 60 m ahead beside the file's own 30 m ahead, for
    swerve and the NMPC (at 90 km/h the file's obstacle is unavoidable)."""
    bc = BenchCase("zam@60", ZAM, 60.0, 60.0)
    return {p: run_one(bc, p) for p in ("swerve", "nmpc")}


def test_swerve_and_nmpc_in_the_same_loop(zam_injected):
    for p, r in zam_injected.items():
        assert r.status == "ok", (p, r.message)
        # success means both oracles say collision-free and on the road
        assert r.success == (r.swerve_collision_free and r.swerve_on_road
                             and r.commonroad_collision_free and r.commonroad_on_road)
        assert r.latencies_us and all(x > 0 for x in r.latencies_us)
        assert math.isfinite(r.max_tracking_error_m) and r.peak_lateral_accel_g > 0.0
    sw, nm = zam_injected["swerve"], zam_injected["nmpc"]
    assert sw.success and sw.outcome == "avoided"
    assert len(sw.latencies_us) == 1  # one obstacle, no change: one plan
    assert len(nm.latencies_us) > 5  # receding horizon: many plans
    # the swerve plan is closed form, the NMPC solves an NLP at each call
    assert np.median(nm.latencies_us) > 10 * np.median(sw.latencies_us)


def test_bench_figures(tmp_path, zam_injected):
    from swerve.report.bench_plots import plot_bench

    rs = [*zam_injected.values(),
          CaseResult("other", "swerve", "ok", success=False, outcome="collision",
                     latencies_us=[90.0], min_clearance_m=0.0, max_tracking_error_m=0.3),
          CaseResult("quiet", "swerve", "ok", success=True, outcome="no_threat")]
    paths = plot_bench(rs, ("swerve", "nmpc"), tmp_path)
    assert [p.name for p in paths] == ["plan_latency.png", "outcomes.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)


def test_unrepresentable_case_is_refused_not_run():
    # at 250 km/h the A9's bends (up to 3e-3 1/m) take all of 0.94 mu g: no manoeuvre has room
    r = run_one(BenchCase("a9", str(commonroad_dir() / "DEU_A9-3_1_T-1.xml"), speed_kmh=250.0),
                "swerve")
    assert r.status == "refused" and "curvature" in r.message


def test_cli_json(tmp_path):
    from swerve.scenarios.builtin import builtin_file

    (tmp_path / "s1.toml").write_text(builtin_file("paper-scenario-1").read_text())
    res = CliRunner().invoke(app, ["bench", "planners", "--scenarios", str(tmp_path),
                                   "--planner", "swerve", "--json", "--out",
                                   str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["cases"] == 1
    assert set(out["planners"]) == {"swerve"}
    assert {"success_rate", "median_latency_ms", "p99_latency_ms",
            "max_tracking_error_m"} <= set(out["planners"]["swerve"])
    assert out["planners"]["swerve"]["success_rate"] == 1.0
    assert out["latency_ratio"] == {}
    assert json.loads((tmp_path / "out" / "bench_planners.json").read_text()) == out
    for f in ("plan_latency.png", "outcomes.png"):
        assert (tmp_path / "out" / f).stat().st_size > 10_000
    bad = CliRunner().invoke(app, ["bench", "planners", "--planner", "rrt"])
    assert bad.exit_code == 2 and "--planner" in bad.output
