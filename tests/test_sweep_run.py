"""Running studies: serial, a process pool, and a real Dask LocalCluster (2 processes).

The cluster is started once for this module, closed at its end, and the teardown checks that
no worker or nanny process is left running.
"""

import concurrent.futures as cf
import math
import os
import signal
import time

import psutil
import pytest

from motionforce.sweep import (
    ParameterSpace,
    Range,
    ResultTable,
    RunCache,
    Study,
    dask_client,
    load_study,
    run_study,
)
from motionforce.sweep.cli import main

pytest.importorskip("distributed")


def _study(name="run_test", n=5, **fixed):
    space = ParameterSpace(
        grid={"kf": [0.0, 0.5, 1.0, 2.0]},
        sample={"model_m2_scale": Range(0.8, 1.2)},
        n=n,
        method="lhs",
        fixed={"t_final": 0.25, "dt": 5e-3, "e0_spread": 0.02, **fixed},
        seed=4,
    )
    return Study(name, "planar_circle", space, ["force_error", "tracking_error", "lti_deviation"])


def _children():
    """This process's descendants, less the multiprocessing resource tracker (a stdlib
    helper that lives as long as this process)."""
    out = []
    for p in psutil.Process().children(recursive=True):
        try:
            if "resource_tracker" not in " ".join(p.cmdline()):
                out.append(p)
        except psutil.NoSuchProcess:
            pass
    return out


def _wait_no_children(timeout=20.0):
    end = time.monotonic() + timeout
    while _children() and time.monotonic() < end:
        time.sleep(0.2)
    return _children()


@pytest.fixture(scope="module")
def serial():
    return run_study(_study())


@pytest.fixture(scope="module")
def client():
    before = {p.pid for p in _children()}
    with dask_client(2) as c:
        c.wait_for_workers(2, timeout=120)
        yield c
    left = [p for p in _wait_no_children() if p.pid not in before]
    assert not left, f"processes left running after the cluster closed: {left}"


def test_serial_run_has_one_ok_row_per_run_in_order(serial):
    t = serial.table
    assert [r["run"] for r in t] == list(range(20))
    assert all(r["status"] == "ok" and r["error"] == "" for r in t)
    assert serial.ran == 20 and serial.cached == 0 and serial.failed == 0


def test_dask_cluster_gives_the_serial_table_bit_for_bit(serial, client):
    assert len(client.scheduler_info()["workers"]) == 2
    pids = set(client.run(os.getpid).values())
    assert len(pids) == 2 and os.getpid() not in pids  # two real worker processes
    dask = run_study(_study(), client)
    assert dask.table.columns == serial.table.columns
    assert dask.table.without() == serial.table.without()  # all but the wall-time column


def test_any_executor_gives_the_serial_table():
    # a concurrent.futures.Executor of any kind (the process kind is Dask's, above)
    study = _study("executor_test", n=1)
    with cf.ThreadPoolExecutor(max_workers=2) as pool:
        pooled = run_study(study, pool)
    assert pooled.table.without() == run_study(study).table.without()


def test_a_run_that_raises_is_a_failed_row_not_a_crash():
    # a negative force scale asks the arm to pull on the surface: contact lost
    space = ParameterSpace(grid={"alpha": [5.0, -5.0]}, fixed={"t_final": 0.2, "dt": 5e-3})
    result = run_study(Study("fail_test", "planar_circle", space, ["force_error"]))
    ok, bad = result.table.rows
    assert ok["status"] == "ok" and bad["status"] == "failed"
    assert bad["error"].startswith("ContactLostError: contact lost")
    assert math.isnan(bad["force_error_max"]) and result.failed == 1


def test_cached_runs_are_not_run_again(tmp_path):
    cache = RunCache(tmp_path)
    study = _study("cache_test", n=1)
    first = run_study(study, cache=cache)
    seen = []
    second = run_study(study, cache=cache, on_row=seen.append)
    assert (first.ran, second.ran, second.cached, seen) == (4, 0, 4, [])
    assert second.table.rows == first.table.rows  # wall times included: the cached rows


def test_a_killed_worker_has_its_tasks_retried_and_the_sweep_completes(serial, client):
    killed = {}

    def kill_a_busy_worker(row):
        if killed:
            return
        busy = {a: keys for a, keys in client.processing().items() if keys}
        if not busy:  # between two tasks: try at the next row
            return
        addr = next(iter(busy))
        pid = client.run(os.getpid, workers=[addr])[addr]
        killed.update(pid=pid, tasks=len(busy[addr]))
        os.kill(pid, signal.SIGKILL)

    # its own study name: new task keys, nothing reused from the other tests
    result = run_study(_study("worker_loss_test"), client, on_row=kill_a_busy_worker)
    assert killed["tasks"] >= 1 and not psutil.pid_exists(killed["pid"])
    assert result.failed == 0 and len(result.table) == 20
    strip = ("wall_time_s", "key")
    assert result.table.without(strip) == serial.table.without(strip)


def test_cli_runs_on_a_scheduler_address(serial, client, tmp_path, capsys):
    study = tmp_path / "study.toml"
    study.write_text(
        '[study]\nname = "cli_scheduler"\nbuilder = "planar_circle"\n'
        'metrics = ["force_error"]\n[fixed]\nt_final = 0.25\ndt = 5e-3\n'
        "[grid]\nkf = [0.0, 2.0]\n"
    )
    address = client.scheduler.address
    code = main([str(study), "--scheduler", address, "--out", str(tmp_path), "--no-progress"])
    assert code == 0 and "2 run now, 0 from the cache" in capsys.readouterr().out
    assert len(client.scheduler_info()["workers"]) >= 1  # the cluster is still ours, open
    table = ResultTable.load(tmp_path / "results.parquet")
    assert table.without() == run_study(load_study(study)).table.without()


def test_progress_bar_counts_cached_and_new_runs(tmp_path, capsys):
    study = _study("progress_test", n=1)
    run_study(study, cache=tmp_path, progress=True)
    assert "4/4" in capsys.readouterr().err


def test_sampled_kf_above_one_loses_contact_and_is_a_failed_row():
    # the sampled-time K_F study: with the wrench measured each period on a stiff contact
    # the force error is multiplied by -K_F per period, so K_F = 2 diverges, K_F = 0.5 not
    space = ParameterSpace(
        grid={"kf": [0.5, 2.0]},
        fixed={"mode": "sampled", "t_final": 0.05, "model_m2_scale": 1.2},
    )
    stable, unstable = run_study(Study("kf_test", "planar_circle", space, ["force_error"])).table
    assert stable["status"] == "ok" and stable["warnings"] == ""
    assert unstable["status"] == "failed" and unstable["error"].startswith("ContactLostError")
    assert unstable["warnings"] == "SampledForceLoopWarning"


def _buggy_build(params, seed):
    raise TypeError("a bug in the builder")


def test_only_failures_of_the_runs_inputs_are_cached(tmp_path):
    from motionforce.sweep import Builder, Param

    buggy = Builder("buggy", _buggy_build, {"x": Param(1.0, "unused")})
    physics = ParameterSpace(grid={"alpha": [-5.0]}, fixed={"t_final": 0.1, "dt": 5e-3})
    lost = Study("lost_contact", "planar_circle", physics, ["force_error"])
    bug = Study("bug", buggy, ParameterSpace(fixed={"x": 2.0}), ["force_error"])
    for study in (lost, bug):
        assert run_study(study, cache=tmp_path).failed == 1
    assert run_study(lost, cache=tmp_path).cached == 1  # contact lost: a result of its inputs
    assert run_study(bug, cache=tmp_path).cached == 0  # a bug: run again once fixed
