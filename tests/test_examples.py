"""The flat example scripts (``examples/*.py``) against the apps' runners.

Each script writes its task with the public API (robot, surface, path, force, gains,
controller, simulator, :mod:`motionforce.analysis`); the shared runner of ``motionforce
example NAME`` (:mod:`motionforce.apps.examples`) and ``motionforce paper``
(:mod:`motionforce.apps.paper`) build the same task separately. Running each script
headless (a subprocess, ``--no-show``) and comparing its printed figures with the runner's
for the same options holds the two writings of each task together: a different surface,
path, force, gain or law changes the figures by far more than the tolerances here.

Sampled mode at 1 kHz from rest on the reference is used for the task-space examples: its
errors (0.1-1 micrometre, 1e-4-1e-2 N) come from the sampling, not from round-off, so they
are reproducible to many digits; in continuous mode from rest they are round-off.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from motionforce.apps import examples as apps_examples
from motionforce.apps import paper

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted(p.stem for p in (ROOT / "examples").glob("*.py"))
T_SAMPLED = 0.3  # s: 200 samples after the 0.1 s force ramp
NUMBER = r"([-+0-9.eE]+|nan)"


def _start(name: str, *args: str) -> subprocess.Popen[str]:
    """Start ``examples/NAME.py --no-show ARGS`` headless (runs while the test computes)."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.Popen(
        [sys.executable, str(ROOT / "examples" / f"{name}.py"), "--no-show", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=ROOT,
    )


def _output(proc: subprocess.Popen[str]) -> str:
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    return out


def _figures(text: str, label: str, unit: str) -> tuple[float, float]:
    """``(RMS, max)`` of the line ``LABEL: RMS x UNIT, max y UNIT``."""
    match = re.search(rf"{label}: RMS {NUMBER} {unit}, max {NUMBER} {unit}", text)
    assert match, f"no {label!r} line in:\n{text}"
    return float(match.group(1)), float(match.group(2))


def _value(text: str, label: str) -> float:
    match = re.search(rf"{label}: {NUMBER}", text)
    assert match, f"no {label!r} line in:\n{text}"
    return float(match.group(1))


def test_every_example_script_is_short_and_headless_capable() -> None:
    # every runner task has its flat script; a script without a runner counterpart (e.g.
    # the sensor calibration) has its own test in this file that runs it
    assert {*apps_examples.EXAMPLES, "paper_planar_arm"} <= set(SCRIPTS)
    here = Path(__file__).read_text()
    for name in set(SCRIPTS) - {*apps_examples.EXAMPLES, "paper_planar_arm"}:
        assert f'_start("{name}"' in here, f"examples/{name}.py has no test here"
    for name in SCRIPTS:
        text = (ROOT / "examples" / f"{name}.py").read_text()
        assert len(text.splitlines()) <= 130, name
        assert "--no-show" in text and "--t-final" in text
        assert "motionforce.apps" not in text.split('"""', 2)[2], name  # the API, not the apps


@pytest.mark.parametrize(
    ("name", "args"),
    [
        ("panda_polish_table", ()),
        ("ur5_sphere_latitude", ()),
        ("panda_moving_plane", ()),
        ("ur5_flat_face", ()),
        ("custom_surface", ()),
        ("custom_surface", ("--numerical",)),
    ],
)
def test_script_figures_match_the_shared_runner(name: str, args: tuple[str, ...]) -> None:
    proc = _start(name, "--mode", "sampled", "--t-final", str(T_SAMPLED), *args)
    if name == "custom_surface":
        scenario = apps_examples.build_custom_surface(numerical_derivatives=bool(args))
    else:
        scenario = apps_examples.EXAMPLES[name].build()
    options = apps_examples.ScenarioOptions(mode="sampled", t_final=T_SAMPLED, initial_error=0.0)
    result = apps_examples.run_scenario(scenario, options)
    text = _output(proc)
    f = result.figures
    assert f"{f.samples} samples after the ramp" in text
    pos = _figures(text, "position error", "m")
    np.testing.assert_allclose(pos, (f.position_rms, f.position_max), rtol=1e-5)
    frc = _figures(text, "force error", "N")
    np.testing.assert_allclose(frc, (f.force_rms, f.force_max), rtol=1e-5)
    if name == "ur5_flat_face":
        mom = _figures(text, "moment error", "N m")
        np.testing.assert_allclose(mom, (f.moment_rms, f.moment_max), rtol=1e-5)
    label = "contact" if name == "custom_surface" else "pressing"
    end = _value(text, f"{label} force at the end")
    expected = (
        float(np.linalg.norm(result.log.wrench[-1, :3]))
        if name == "custom_surface"
        else float(result.normal_force[-1])
    )
    assert end == pytest.approx(expected, rel=1e-8)
    assert 5.0 < end < 20.0  # pressing with 10-15 N after the ramp


def test_paper_script_matches_the_paper_app() -> None:
    proc = _start("paper_planar_arm", "--t-final", "1.0")
    cfg = paper.PaperConfig(t_final=1.0, decoupling=False, mismatch=False, moving_study=False)
    log = paper.simulate(cfg)
    metrics = paper.compute_metrics(log, cfg)
    text = _output(proc)
    assert _value(text, "e at the end") == pytest.approx(float(log.e[-1, 0]), rel=1e-8)
    wrench = float(np.linalg.norm(log.wrench[-1]))
    assert _value(text, "contact force at the end") == pytest.approx(wrench, rel=1e-8)
    assert _value(text, r"max \|e - e_LTI\| \(eqn 4.20\)") <= 1e-9
    assert metrics["max_abs_error_vs_lti"] <= 1e-9
    assert _value(text, "max force error") <= 1e-9
    assert f"{log.t.size} samples" in text


@pytest.mark.parametrize("name", SCRIPTS)
def test_scripts_document_their_options(name: str) -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "examples" / f"{name}.py"), "--help"],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    for flag in ("--no-show", "--t-final"):
        assert flag in proc.stdout
    if name != "paper_planar_arm":
        assert "--mode" in proc.stdout


def test_sensor_calibration_script_meets_the_issue_figures() -> None:
    """Issue 14: from 6 poses with 0.05 N of noise per sample (0.0025 N m), each averaged over
    a 0.1 s dwell at 1 kHz: bias within 0.02 N, mass within 2 %, centre of mass within 2 mm.
    The flipped sensor's free-space reading is twice the tool's weight, 2 m g (closed form)."""
    text = _output(_start("sensor_calibration"))
    assert _value(text, "force bias error") < 0.02  # N; measured 0.0042
    assert _value(text, "mass error") < 2.0  # %; measured 0.024
    assert _value(text, "centre of mass error") < 2.0  # mm; measured 0.043
    assert _value(text, "pressing force read") == pytest.approx(10.0, abs=0.02)
    free = re.search(rf"normal force {NUMBER} N in free space", text)
    assert free and float(free.group(1)) == pytest.approx(2 * 1.2 * 9.81, rel=2e-3)
