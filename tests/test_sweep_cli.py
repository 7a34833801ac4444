"""``python -m motionforce.sweep``: the command line, resume after SIGKILL, a bad study file
stopped before any run. (The ``--scheduler`` path on a real cluster: test_sweep_run.py.)"""

import argparse
import re
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from motionforce.sweep import ResultTable, load_study, run_study
from motionforce.sweep.cli import add_subparser, main, run_from_args

pytest.importorskip("distributed")

STUDY = """
[study]
name = "{name}"
builder = "planar_circle"
metrics = ["force_error", "tracking_error"]
t_from = 0.1

[fixed]
t_final = {t_final}
dt = 5e-3

[grid]
kf = {kf}
model_m2_scale = [0.9, 1.1]

[[plot]]
kind = "heatmap"
x = "kf"
y = "model_m2_scale"
metric = "force_error_max"

[[plot]]
kind = "curve"
x = "kf"
y = "model_m2_scale"
metric = "force_error_max"
"""


def _study_file(tmp_path, name, kf, t_final):
    p = tmp_path / f"{name}.toml"
    p.write_text(textwrap.dedent(STUDY.format(name=name, kf=kf, t_final=t_final)))
    return p


# the subprocesses run outside the source folder, so that they import the installed package
# (with its compiled kernel), as the test process does
def _cli(*args):
    return [sys.executable, "-m", "motionforce.sweep", *map(str, args), "--no-progress"]


def _counts(stdout):
    m = re.search(r"\((\d+) run now, (\d+) from the cache\), (\d+) failed", stdout)
    assert m, stdout
    return tuple(int(g) for g in m.groups())


def test_cli_writes_the_table_and_the_figures(tmp_path, capsys):
    study = _study_file(tmp_path, "cli_serial", "[0.0, 2.0]", 0.2)
    out = tmp_path / "out"
    assert main([str(study), "--workers", "0", "--out", str(out), "--no-progress"]) == 0
    assert _counts(capsys.readouterr().out) == (4, 0, 0)
    table = ResultTable.load(out / "results.parquet")
    assert table.without() == run_study(load_study(study)).table.without()
    assert {p.name for p in out.glob("*.png")} == {
        "heatmap_force_error_max_kf_model_m2_scale.png",
        "curve_force_error_max_kf_model_m2_scale.png",
    }


def test_a_sweep_killed_halfway_restarts_without_redoing_a_finished_run(tmp_path):
    study = _study_file(tmp_path, "cli_resume", "[0.0, 0.5, 1.0, 1.5, 2.0, 3.0]", 0.3)
    out = tmp_path / "out"
    cache = out / "cache"
    args = _cli(study, "--workers", 0, "--out", out, "--format", "csv", "--no-plots")
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path)
    try:
        deadline = time.monotonic() + 120
        while len(list(cache.glob("*/*.json"))) < 4:
            assert proc.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    done = {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in cache.glob("*/*.json")}
    assert 4 <= len(done) < 12
    again = subprocess.run(args, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert _counts(again.stdout) == (12 - len(done), len(done), 0)
    for p, stamp in done.items():  # the finished runs' records were not rewritten
        assert (p.stat().st_ino, p.stat().st_mtime_ns) == stamp
    table = ResultTable.load(out / "results.csv")  # the same as an uninterrupted sweep
    assert table.without() == run_study(load_study(study)).table.without()


def test_bad_study_file_is_reported_with_its_field_before_any_run(tmp_path):
    study = _study_file(tmp_path, "cli_bad", "[0.0, -1.0]", 0.2)
    out = tmp_path / "out"
    proc = subprocess.run(
        _cli(study, "--workers", 2, "--out", out),
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert proc.returncode == 2
    assert "[grid] kf[1]" in proc.stderr and "'kf'" in proc.stderr
    assert not out.exists()  # nothing started, nothing written


def test_add_subparser_wires_the_sweep_command(tmp_path):
    parser = argparse.ArgumentParser(prog="motionforce")
    add_subparser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(
        ["sweep", "s.toml", "--workers", "3", "--scheduler", "tcp://h:1", "--out", "o"]
    )
    assert (args.command, args.study, args.workers, args.scheduler, args.out) == (
        "sweep",
        "s.toml",
        3,
        "tcp://h:1",
        "o",
    )
    assert args.func is run_from_args


def test_the_motionforce_command_runs_a_sweep(tmp_path, capsys):
    from motionforce.apps.cli import main as motionforce_main

    study = _study_file(tmp_path, "cli_top", "[0.0]", 0.2)
    out = tmp_path / "out"
    code = motionforce_main(
        ["sweep", str(study), "--workers", "0", "--out", str(out), "--no-progress", "--no-plots"]
    )
    assert code == 0
    assert _counts(capsys.readouterr().out) == (2, 0, 0)
    assert (out / "results.parquet").is_file()
