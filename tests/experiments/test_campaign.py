"""``swerve campaign``: many axes on a Dask cluster, rows streamed to Parquet, resumable.

The distributed test starts a real ``dask scheduler`` and two ``dask worker`` processes on
127.0.0.1, runs a small campaign through ``--scheduler``, kills it once some rows are written,
resumes it, and must get the rows of an uninterrupted in-process (LocalCluster) run.
"""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from swerve.cli import app
from swerve.experiments.campaign import load_campaign, point_key, read_rows, run_campaign

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

CAMPAIGN = """
[campaign]
scenario = "paper-scenario-1"
chunk_size = 1
[axes]
gap_m = [30, 50]
gyro_bias_radps = [0.0, 0.01]
"""
BIN = Path(sys.executable).parent


def _write(tmp_path, text=CAMPAIGN, name="c.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _key(rows):
    return sorted(rows, key=lambda r: r["point_key"])


def test_points_are_the_axes_product_and_keys_are_stable(tmp_path):
    c = load_campaign(_write(tmp_path))
    pts = list(c.points())
    assert c.n_points == len(pts) == 4
    assert pts[0] == {"gap_m": 30.0, "gyro_bias_radps": 0.0}
    assert pts[1] == {"gap_m": 30.0, "gyro_bias_radps": 0.01}
    assert len({point_key(p) for p in pts}) == 4
    assert point_key({"gyro_bias_radps": 0.0, "gap_m": 30.0}) == point_key(pts[0])


def test_the_tracker_and_t_min_of_every_point_are_campaign_keys(tmp_path):
    """``[campaign] controller`` and ``keep_min_period`` are the point's, as ``swerve sweep
    --controller --keep-min-period`` gives them; campaign.json names them."""
    from swerve.experiments.points import run_point

    text = CAMPAIGN.replace("chunk_size = 1", 'controller = "cpc"\nkeep_min_period = true')
    text = text.replace("gap_m = [30, 50]", "gap_m = [30]").replace(", 0.01]", "]")
    camp = load_campaign(_write(tmp_path, text))
    assert camp.controller == "cpc" and camp.keep_min_period is True
    res = run_campaign(camp, tmp_path / "out", workers=1)
    assert res["done"] == 1
    (row,) = read_rows(tmp_path / "out")
    want = run_point("paper-scenario-1", {"gap_m": 30.0, "gyro_bias_radps": 0.0}, None, None,
                     False, keep_min_period=True, controller="cpc")
    default = run_point("paper-scenario-1", {"gap_m": 30.0, "gyro_bias_radps": 0.0}, None,
                        None, False)
    keys = ("outcome", "max_tracking_error_m", "min_clearance_m", "T_min_s")
    assert {k: row[k] for k in keys} == {k: want[k] for k in keys}
    assert row["max_tracking_error_m"] != default["max_tracking_error_m"]  # not the default
    info = json.loads((tmp_path / "out" / "campaign.json").read_text())
    assert info["controller"] == "cpc" and info["keep_min_period"] is True


@pytest.mark.parametrize("design_axis", ["mu", "design_mu"])
def test_design_groups_stream_every_point_once_one_design_each(design_axis):
    import numpy as np

    from swerve.experiments.campaign import Campaign, _design_key, _todo_chunks, design_groups
    from swerve.experiments.campaign_store import key_int

    axes = {"gap_m": (20.0, 40.0, 60.0), "speed_kmh": (50.0, 90.0), "seed": (0, 1),
            design_axis: (0.5, 0.9)}
    if design_axis == "design_mu":
        axes["mu"] = (0.4, 1.0)
    c = Campaign("paper-scenario-1", None, axes, chunk_size=4)
    streamed = [(k, p) for k, pts in design_groups(c) for p in pts]
    assert sorted(point_key(p) for _, p in streamed) == sorted(point_key(p) for p in c.points())
    assert len({k for k, _ in streamed}) == 4  # speed x the friction designed for
    assert all(k == (c.scenario, _design_key(c.scenario, p)) for k, p in streamed)
    assert all(list(p) == list(axes) for _, p in streamed)  # the axes' order, as points()
    # the points already done are skipped; every chunk is one design's, at most chunk_size
    done = np.unique(np.array([key_int(point_key(p)) for p in list(c.points())[::3]],
                              dtype=np.uint64))
    chunks = list(_todo_chunks(c, done))
    left = [p for _, ch in chunks for p in ch]
    assert len(left) == c.n_points - done.shape[0]
    assert all(len(ch) <= 4 and all((c.scenario, _design_key(c.scenario, p)) == k for p in ch)
               for k, ch in chunks)
    assert not {point_key(p) for p in left} & {point_key(p) for p in list(c.points())[::3]}


@pytest.mark.parametrize("text, key", [
    ("[campaign]\nscenario='paper-scenario-1'\n[axes]\nspeed = [1]\n", "axes.speed"),
    ("[campaign]\nscenario='paper-scenario-1'\n[axes]\nmu = [0.5, -1]\n", "axes.mu"),
    ("[campaign]\nscenario='paper-scenario-1'\n[axes]\ngap_m = '10:5:1'\n", "axes.gap_m"),
    ("[campaign]\nscenario='paper-scenario-1'\nworkers=2\n", "campaign.workers"),
    ("[campaign]\nscenario='paper-scenario-1'\n[axes]\nplant = ['bicycle']\n", "axes.plant"),
    ("[campaign]\nscenario='paper-scenario-1'\n[axes]\nseed = [0.5]\n", "axes.seed"),
    ("[campaign]\n[axes]\n", "scenario"),
    ("[campaign]\nscenario='paper-scenario-1'\ncontroller='mpc'\n", "campaign.controller"),
    ("[campaign]\nscenario='paper-scenario-1'\nkeep_min_period='yes'\n",
     "campaign.keep_min_period"),
])
def test_bad_campaign_files_exit_2_naming_the_key(tmp_path, text, key):
    res = CliRunner().invoke(app, ["campaign", str(_write(tmp_path, text))])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and key in lines[0], lines


def test_a_binary_campaign_file_exits_2(tmp_path):
    p = tmp_path / "bin.toml"
    p.write_bytes(b"\x00\xff\xfe binary")
    res = CliRunner().invoke(app, ["campaign", str(p)])
    assert res.exit_code == 2 and "bin.toml" in res.output


KILLED = CAMPAIGN.replace("gap_m = [30, 50]", 'gap_m = "20:49:1"')
"""The campaign killed part-way: 60 points of about 20-30 ms each, one a chunk, so that the kill
(once two chunks are written) lands with most of them still to run."""
N_KILLED = 60


def test_killed_on_a_real_cluster_resumed_equals_an_uninterrupted_local_run(tmp_path):
    camp_file = _write(tmp_path, KILLED)
    ref = run_campaign(load_campaign(camp_file), tmp_path / "ref", workers=1)
    assert ref["done"] == ref["points"] == N_KILLED
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    procs = [subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port",
                               str(port), "--dashboard-address", ":0"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)]
    try:
        for _ in range(2):
            procs.append(subprocess.Popen(
                [str(BIN / "dask"), "worker", addr, "--nworkers", "1", "--nthreads", "1",
                 "--no-dashboard"], env=env, stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL, start_new_session=True))
        out = tmp_path / "dist"
        cmd = [str(BIN / "swerve"), "campaign", str(camp_file), "--out", str(out),
               "--scheduler", addr, "--json"]
        run = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                               start_new_session=True)
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline and run.poll() is None:
            if len(list((out / "rows").glob("part-*.parquet"))) >= 2:
                break
            time.sleep(0.05)
        assert run.poll() is None, "the campaign ended before it could be interrupted"
        os.killpg(run.pid, signal.SIGKILL)
        run.wait()
        partial = read_rows(out)
        assert 2 <= len(partial) < N_KILLED
        res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=180)
        assert res.returncode == 0, res.stderr
        summary = json.loads(res.stdout)
        assert summary["points"] == summary["done"] == N_KILLED
        assert sum(summary["counts"].values()) == N_KILLED
        rows = read_rows(out)
        assert len(rows) == N_KILLED  # nothing run twice
        assert _key(rows) == _key(read_rows(tmp_path / "ref"))
        info = json.loads((out / "campaign.json").read_text())
        assert info["scheduler"] == addr and info["swerve_version"]
        assert (out / "campaign.toml").read_text() == KILLED
        assert (out / "campaign.html").stat().st_size > 0
        # gyro bias is a mismatch axis: its guarantees rows and distributions are drawn
        assert [g["value"] for g in info["guarantees"]] == [0.0, 0.01]
        assert (out / "campaign_gyro_bias_radps.png").stat().st_size > 0
    finally:
        for p in procs:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait()


def test_bench_campaign_counts_its_points_and_times_designs_apart():
    from swerve.bench.campaign import BENCH_AXES, bench_campaign

    assert len(BENCH_AXES["speed_kmh"]) * len(BENCH_AXES["gap_m"]) * len(BENCH_AXES["mu"]) >= 400
    res = bench_campaign(1, limit=2)
    assert res["points"] == 2 and res["workers"] == 1
    assert res["designs"] == 2  # (50 km/h, 10 m) at mu 0.5 and 0.7
    assert res["runs_per_s"] > 0.0 and res["runs_per_s_per_worker"] == res["runs_per_s"]
    assert res["design_s_total"] > 0.0


def test_a_point_that_cannot_be_run_is_a_refused_row(tmp_path):
    """A tyre scale on a plant that brings its own tyres: that point is refused with the
    reason, the others run."""
    from swerve.experiments.campaign import run_point

    row = run_point("paper-scenario-1", {"stiffness_scale": 0.8, "plant": "commonroad-std"},
                    None, None, False)
    assert row["outcome"] == "refused" and "stiffness_scale" in row["message"]
    assert row["point_key"] == point_key({"stiffness_scale": 0.8, "plant": "commonroad-std"})


def test_the_avoidance_boundary_is_where_every_larger_gap_is_avoided(tmp_path):
    """The boundary at a speed is the smallest gap from which every point (pooled over the
    other axes, or of one value of the first mismatch axis) was avoided; the figure draws it
    against the planner's last point to steer (the median)."""
    from types import SimpleNamespace

    from swerve.report.campaign_plots import plot_boundary
    from swerve.report.campaign_stats import stats_of

    def row(v, g, mu, outcome, lps):
        return {"speed_kmh": v, "gap_m": g, "mu": mu, "outcome": outcome, "verdict": "avoid",
                "min_clearance_m": 0.4, "max_tracking_error_m": 0.1,
                "last_point_to_steer_m": lps}

    gaps = (10.0, 20.0, 30.0)
    rows = [row(50.0, g, mu, "avoided" if g >= 20 else "collision", 15.0)
            for g in gaps for mu in (0.5, 0.9)]
    rows += [row(90.0, g, 0.5, "avoided" if g == 30 else "collision", 28.0) for g in gaps]
    rows += [row(90.0, g, 0.9, "avoided" if g >= 20 else "collision", 18.0) for g in gaps]
    camp = SimpleNamespace(name="t", axes={"speed_kmh": (50.0, 90.0), "gap_m": gaps,
                                           "mu": (0.5, 0.9)})
    st = stats_of(rows, camp)
    assert st.other == "mu"
    assert st.boundary(50.0, 0.5) == st.boundary(50.0, 0.9) == 20.0
    assert st.boundary(90.0, 0.5) == 30.0 and st.boundary(90.0, 0.9) == 20.0
    assert st.last_point(90.0, 0.5) == 28.0
    assert st.counts["avoided"] == 7 and st.done == 12
    (g05, g09) = st.guarantees()
    assert g05["points"] == 6 and g05["avoid_ended_in_collision"] == 3 and not g05["holds"]
    st.add([row(90.0, 30.0, 0.9, "collision", 18.0)])  # a larger gap not avoided
    assert st.boundary(90.0, 0.9) is None
    (fig,) = plot_boundary(st, camp, tmp_path)
    assert fig.name == "campaign_boundary.png" and fig.stat().st_size > 0
    camp.axes["gap_m"] = (30.0,)
    assert plot_boundary(stats_of(rows, camp), camp, tmp_path) == []


def test_the_summary_streams_and_samples(tmp_path):
    """The distributions keep a uniform sample of at most SAMPLE runs; counts stay exact."""
    from types import SimpleNamespace

    from swerve.report.campaign_stats import CampaignStats

    camp = SimpleNamespace(axes={"gyro_bias_radps": (0.0, 0.01)})
    st = CampaignStats(camp.axes, sample=50)
    st.add({"gyro_bias_radps": 0.01 * (i % 2), "outcome": "avoided", "verdict": "avoid",
            "min_clearance_m": i / 1000.0, "max_tracking_error_m": 0.0}
           for i in range(1000))
    assert st.done == 1000 and st.counts["avoided"] == 1000
    d = st.distribution("gyro_bias_radps", 0.0, "min_clearance_m")
    assert len(d) == 50 and len(set(d)) == 50 and max(d) > 0.5  # a sample of the whole stream
    assert [g["points"] for g in st.guarantees()] == [500, 500]
    assert [g["avoided_below_y_safe"] for g in st.guarantees()] == [145, 145]


def test_local_workers_run_without_the_statistical_profiler():
    # Dask's worker profiler kept call trees of every task (about 13 KB a campaign point) and
    # sampled the stack every 10 ms; the campaign's local cluster turns it off
    from swerve.experiments.campaign import _client

    def profiling(dask_worker):
        import dask

        return (dask.config.get("distributed.worker.profile.enabled"),
                len(dask_worker.profile_recent.get("children", {})))

    with _client(1, None) as client:
        client.submit(sum, [1, 2], pure=False).result()
        assert list(client.run(profiling).values()) == [(False, 0)]


def test_dasks_low_level_logs_in_the_main_process_stay_short():
    """Each entry of Dask's transition and message logs holds a task (a chunk's points): the
    campaign's client and local scheduler keep DASK_LOG_LENGTH of them, not Dask's 1000, and
    Dask's setting is back after."""
    import dask

    from swerve.experiments.campaign import DASK_LOG_LENGTH, _client

    before = dask.config.get("distributed.admin.low-level-log-length")
    with _client(1, None) as client:
        for i in range(3 * DASK_LOG_LENGTH):
            client.submit(sum, [i, 1], pure=False).result()
        sched = client.cluster.scheduler
        logs = [sched.transition_log, client.scheduler_comm.recent_message_log,
                *(b.recent_message_log for b in sched.stream_comms.values())]
        assert all(log.maxlen == DASK_LOG_LENGTH for log in logs)
        assert len(sched.transition_log) == DASK_LOG_LENGTH  # full, and no longer
    assert dask.config.get("distributed.admin.low-level-log-length") == before > DASK_LOG_LENGTH


def test_a_folder_resumed_with_another_setup_neither_skips_nor_counts_its_rows(tmp_path):
    """Rows of the same points run with another plant, tracker or an edited scenario file are
    not this campaign's: a resume runs the points again, the summary counts its own rows only
    (and says how many others the folder holds)."""
    import swerve
    from swerve.experiments.campaign import (
        _columns,
        append_rows,
        campaign_stats,
        done_keys,
        is_done,
        setup_key,
    )

    scen = tmp_path / "s.toml"
    scen.write_text((Path(swerve.__file__).parent / "scenarios" / "builtin"
                     / "paper-scenario-1.toml").read_text())
    text = CAMPAIGN.replace('"paper-scenario-1"', '"s.toml"')
    a = load_campaign(_write(tmp_path, text, "a.toml"))
    b = load_campaign(_write(tmp_path, text.replace("chunk_size = 1", 'controller = "cpc"'),
                             "b.toml"))
    c = load_campaign(_write(tmp_path, text.replace("chunk_size = 1", 'plant = "commonroad-mb"'),
                             "c.toml"))
    keys = {setup_key(a), setup_key(b), setup_key(c), setup_key(a, oracles=True)}
    assert len(keys) == 4
    assert setup_key(load_campaign(tmp_path / "a.toml")) == setup_key(a)  # stable
    out = tmp_path / "out"
    pts = list(a.points())
    rows = [{**p, "outcome": "avoided", "verdict": "avoid", "min_clearance_m": 0.5,
             "max_tracking_error_m": 0.1, "point_key": point_key(p), "setup_key": setup_key(a)}
            for p in pts]
    append_rows(out, rows[:3], _columns(a))
    done_a, done_b = done_keys(out, setup_key(a)), done_keys(out, setup_key(b))
    assert [is_done(done_a, p) for p in pts] == [True, True, True, False]
    assert not any(is_done(done_b, p) for p in pts)
    sa, sb = campaign_stats(out, a, setup_key(a)), campaign_stats(out, b, setup_key(b))
    assert (sa.done, sa.other_rows) == (3, 0) and (sb.done, sb.other_rows) == (0, 3)
    key_a = setup_key(a)
    scen.write_text(scen.read_text() + "\n# edited\n")  # the scenario file changed
    edited = setup_key(load_campaign(tmp_path / "a.toml"))
    assert edited != key_a and done_keys(out, edited).size == 0


def test_a_cluster_whose_workers_cannot_start_says_why(monkeypatch):
    """A script that runs a sweep on several workers without a main guard: each worker process
    re-imports it and would start a cluster of its own. There the start is refused, saying
    why; the script's own cluster then fails to start, and says why too (not Dask's bare
    "Nanny failed to start")."""
    import multiprocessing

    from swerve.errors import ScenarioError
    from swerve.experiments.campaign import _local_cluster

    def failing(**kw):
        raise RuntimeError("Nanny failed to start.")

    with pytest.raises(ScenarioError, match='Nanny failed to start.*__name__ == "__main__"'):
        _local_cluster(failing, 2)
    monkeypatch.setattr(multiprocessing.current_process(), "_inheriting", True, raising=False)
    with pytest.raises(ScenarioError, match="re-import the script"):
        _local_cluster(lambda **kw: pytest.fail("no cluster in a worker's bootstrap"), 2)
