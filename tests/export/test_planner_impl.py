"""``swerve run --planner-impl c``: a whole scenario planned by the compiled C planner, the
same run as the numba kernels'; the library compiled once into the user's cache."""

import json

import pytest
from typer.testing import CliRunner

from swerve.cli import app
from swerve.export import c_planner
from swerve.export.c_build import find_cc

pytestmark = pytest.mark.skipif(find_cc() is None, reason="no C compiler")

# what differs between two runs of the same plans: the measured compute time, and the name
DIFFERS = {"plan_latency_us", "planner_impl", "warnings"}


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv(c_planner.CACHE_ENV, str(tmp_path / "cache"))
    monkeypatch.setattr(c_planner, "_DEFAULT", [])
    return tmp_path / "cache"


def test_the_planner_is_compiled_once_into_the_cache(cache):
    first = c_planner.cached_planner()
    (d,) = cache.iterdir()
    assert d.name.startswith("planner-") and first.lib_path.parent == d
    mtime = first.lib_path.stat().st_mtime_ns
    again = c_planner.cached_planner()
    assert again.lib_path == first.lib_path and again.lib_path.stat().st_mtime_ns == mtime
    assert [p.name for p in cache.iterdir()] == [d.name]  # nothing rebuilt beside it
    assert c_planner.default_planner().lib_path == first.lib_path


def test_another_compiler_or_source_builds_anew(cache, monkeypatch):
    a = c_planner._build_key(find_cc())
    assert c_planner._build_key(find_cc() + " ") != a  # the compiler is in the key
    real = c_planner.CSRC
    alt = cache.parent / "csrc"
    alt.mkdir()
    for name in c_planner.PLANNER_FILES:
        (alt / name).write_bytes((real / name).read_bytes())
    (alt / c_planner.PLANNER_SOURCE).write_text(
        (real / c_planner.PLANNER_SOURCE).read_text() + "\n/* changed */\n")
    monkeypatch.setattr(c_planner, "CSRC", alt)
    assert c_planner._build_key(find_cc()) != a


@pytest.mark.parametrize("scenario, plant", [("paper-scenario-2", "single-track")])
def test_a_run_planned_in_c_is_the_run_planned_in_python(cache, tmp_path, scenario, plant):
    def run(impl):
        res = CliRunner().invoke(app, ["run", scenario, "--plant", plant, "--json",
                                       "--planner-impl", impl, "--out", str(tmp_path / impl)])
        assert res.exit_code in (0, 1), res.output
        return json.loads(res.stdout.strip().splitlines()[-1])

    py, c = run("python"), run("c")
    assert py["planner_impl"] == "python" and c["planner_impl"] == "c"
    for s in (py, c):  # the drivability checker's own compute time
        s["oracles"]["commonroad"].pop("check_time_s")
    assert {k: v for k, v in c.items() if k not in DIFFERS} == {
        k: v for k, v in py.items() if k not in DIFFERS}
    # a warning about a slow plan depends on the compute time; the others are the plans'
    slow = "to compute, more than"
    assert [w for w in c["warnings"] if slow not in w] == [
        w for w in py["warnings"] if slow not in w]
    assert (tmp_path / "c" / "summary.json").exists()


def test_an_unknown_planner_impl_is_refused():
    res = CliRunner().invoke(app, ["run", "paper-scenario-1", "--planner-impl", "rust"])
    assert res.exit_code == 2 and "--planner-impl" in res.output


def test_a_sweep_planned_in_c_is_the_sweep_planned_in_python(cache):
    """Every point planned by the cached library (a Dask worker loads it the same way)."""
    from swerve.experiments.sweep import SweepGrid, sweep

    grid = SweepGrid(speeds_kmh=(70.0, 110.0), gaps_m=(30.0,), mus=(0.9,))
    py = sweep("paper-scenario-1", grid, workers=1)
    c = sweep("paper-scenario-1", grid, workers=1, planner_impl="c")
    assert py["planner_impl"] == "python" and c["planner_impl"] == "c"
    keep = ("outcome", "verdict", "min_clearance_m", "max_tracking_error_m",
            "last_point_to_steer_m", "side")
    rows = sorted(py["rows"], key=lambda r: (r["speed_kmh"], r["gap_m"]))
    crows = sorted(c["rows"], key=lambda r: (r["speed_kmh"], r["gap_m"]))
    assert [{k: r.get(k) for k in keep} for r in crows] == [
        {k: r.get(k) for k in keep} for r in rows]
    assert {r["outcome"] for r in rows} >= {"avoided"}


def test_a_campaign_planned_in_c_is_the_campaign_planned_in_python(cache, tmp_path):
    """``[campaign] planner_impl = "c"``: every point planned by the compiled planner (the
    workers load it from the cache), the same rows; campaign.json says which."""
    from swerve.experiments.campaign import load_campaign, read_rows, run_campaign

    rows = {}
    for impl in ("python", "c"):
        f = tmp_path / f"{impl}.toml"
        f.write_text(f'[campaign]\nscenario = "paper-scenario-1"\nplanner_impl = "{impl}"\n'
                     f'[axes]\ngap_m = [25, 40]\n')
        out = tmp_path / impl
        run_campaign(load_campaign(f), out, workers=1)
        assert json.loads((out / "campaign.json").read_text())["planner_impl"] == impl
        keep = ("gap_m", "outcome", "verdict", "min_clearance_m", "max_tracking_error_m",
                "last_point_to_steer_m")
        rows[impl] = sorted(({k: r[k] for k in keep} for r in read_rows(out)),
                            key=lambda r: r["gap_m"])
    assert rows["c"] == rows["python"] and len(rows["c"]) == 2


def test_a_bad_campaign_planner_impl_names_the_key(tmp_path):
    from swerve.errors import ScenarioError
    from swerve.experiments.campaign import load_campaign

    f = tmp_path / "bad.toml"
    f.write_text('[campaign]\nscenario = "paper-scenario-1"\nplanner_impl = "rust"\n')
    with pytest.raises(ScenarioError, match="campaign.planner_impl"):
        load_campaign(f)
