"""Tests of the ``motionforce`` command line (:mod:`motionforce.apps.cli`).

``main([...])`` runs in-process; the printed matrices are parsed back and compared with
the paper's closed forms (planar arm) or with plain Pinocchio (UR5). Two tests run the
installed program in a subprocess.
"""

from __future__ import annotations

import ast
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import motionforce
from motionforce.apps._common import check_output_dir
from motionforce.apps.cli import main
from motionforce.urdf_tools import planar_arm_urdf

ROOT = Path(__file__).resolve().parents[1]
PLANAR = str(ROOT / "urdf" / "planar_2dof.urdf")
G = 9.81
PRINT_TOL = 5.1e-5  # values are printed with 4 decimals


def printed(out: str, label: str) -> np.ndarray:
    """Parse the array printed as ``label = [...]`` (possibly over several lines)."""
    lines = out.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"{label} = "))
    text = lines[start].split(" = ", 1)[1]
    i = start
    while text.count("[") != text.count("]"):
        i += 1
        text += lines[i]
    return np.array(ast.literal_eval(text), dtype=float)


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture
def planar_out(capsys: pytest.CaptureFixture[str]) -> str:
    code, out, err = run(
        capsys, "inspect", PLANAR, "--workspace", "xy", "--gravity", "0", "-9.81", "0"
    )
    assert (code, err) == (0, "")
    return out


# ---------------------------------------------------------------------- planar arm
def test_planar_mass_matrix_is_paper_closed_form_at_zero(planar_out: str) -> None:
    # D(q2 = 0) = [[m2 l^2 (1 + 2) + (m1 + m2) l^2, 2 m2 l^2], [2 m2 l^2, m2 l^2]]
    np.testing.assert_allclose(printed(planar_out, "D (kg m^2)"), [[5, 2], [2, 1]], atol=1e-12)


def test_planar_gravity_torques_are_paper_closed_form_at_zero(planar_out: str) -> None:
    # H(0, 0) = [m2 l g + (m1 + m2) l g, m2 l g]
    np.testing.assert_allclose(printed(planar_out, "H (N m)"), [3 * G, G], atol=PRINT_TOL)


def test_planar_workspace_jacobian_at_zero(planar_out: str) -> None:
    np.testing.assert_allclose(printed(planar_out, "J_E"), [[0, 0], [2, 1]], atol=1e-12)


def test_planar_total_mass(planar_out: str) -> None:
    assert "total mass (kg): 2.0" in planar_out.splitlines()


def test_planar_header_sizes_and_default_frame(planar_out: str) -> None:
    lines = planar_out.splitlines()
    assert "robot: planar_2dof" in lines
    assert "nq = 2, nv = 2" in lines
    assert "end-effector frame: ee" in lines  # the last frame of the model
    assert "workspace: x y (k = 2)" in lines


def test_planar_joints_show_limits(planar_out: str) -> None:
    lines = planar_out.splitlines()
    start = lines.index("joints (2):")
    assert lines[start + 1].split() == [
        "name",
        "type",
        "position",
        "limits",
        "velocity",
        "limits",
        "effort",
        "limits",
    ]
    rows = [line.split() for line in lines[start + 2 : start + 4]]
    assert rows == [
        ["joint1", "revolute", "(RZ)", "[-3.142,", "3.142]", "10", "1000"],
        ["joint2", "revolute", "(RZ)", "[-3.142,", "3.142]", "10", "1000"],
    ]


def test_planar_frames_are_listed(planar_out: str) -> None:
    lines = planar_out.splitlines()
    start = lines.index("frames (8):")
    names = [line.split()[0] for line in lines[start + 1 : start + 9]]
    expected = ["universe", "base_link", "joint1", "link1", "joint2", "link2", "ee_joint", "ee"]
    assert names == expected


def test_lock_with_position(capsys: pytest.CaptureFixture[str]) -> None:
    # joint2 locked at pi/2: one mass at distance 1, one at sqrt(2) -> D = 1 + 2 = 3
    code, out, _ = run(capsys, "inspect", PLANAR, "--lock", f"joint2={np.pi / 2}")
    assert code == 0
    assert "nq = 1, nv = 1" in out.splitlines()
    np.testing.assert_allclose(printed(out, "D (kg m^2)"), [[3.0]], atol=PRINT_TOL)


def test_continuous_joints_are_unbounded(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = tmp_path / "arm.urdf"
    path.write_text(planar_arm_urdf(2, joint_type="continuous"))
    code, out, _ = run(capsys, "inspect", str(path))
    assert code == 0
    assert "nq = 4, nv = 2" in out.splitlines()
    assert out.count("continuous (RUBZ)  none (unbounded)") == 2


# ---------------------------------------------------------------------- UR5
def _ur5_reference_model() -> pin.Model:
    """The UR5 parsed by plain Pinocchio from example-robot-data's file."""
    import example_robot_data as erd

    loader = erd.ROBOTS["ur5"]
    rel = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    return pin.buildModelFromUrdf(os.path.join(erd.getModelPath(rel), rel))


def test_ur5_mass_matrix_matches_crba(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "inspect", "ur5", "--ee", "tool0")
    assert code == 0
    model = _ur5_reference_model()
    q = printed(out, "q_ref")
    np.testing.assert_array_equal(q, pin.neutral(model))
    D = pin.crba(model, model.createData(), q)
    np.testing.assert_allclose(printed(out, "D (kg m^2)"), D, rtol=0, atol=PRINT_TOL)


def test_ur5_gravity_torques_match_rnea(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "inspect", "ur5", "--ee", "tool0")
    assert code == 0
    model = _ur5_reference_model()
    q = pin.neutral(model)
    g = pin.rnea(model, model.createData(), q, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(printed(out, "H (N m)"), g, rtol=0, atol=PRINT_TOL)
    assert "total mass (kg): " + f"{pin.computeTotalMass(model):.4f}" in out


# ---------------------------------------------------------------------- errors, version
def test_unknown_frame_is_one_error_line(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "inspect", PLANAR, "--ee", "ee_lnk")
    assert code == 2
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("error: end-effector frame 'ee_lnk'")
    assert "closest frame names" in lines[0] and "'ee'" in lines[0]


def test_unknown_example_robot_is_an_error(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "inspect", "ur55")
    assert code == 2
    assert err.startswith("error: 'ur55' is not an example-robot-data robot") and "'ur5'" in err


def test_missing_urdf_file_is_an_error(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "inspect", "no_such_arm.urdf")
    assert code == 2
    assert err.startswith("error: URDF file 'no_such_arm.urdf' does not exist")


def test_mixed_lock_forms_are_an_error(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "inspect", PLANAR, "--lock", "joint1", "joint2=0.5")
    assert code == 2
    assert "not a mix" in err


def test_missing_subcommand_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys)
    assert code == 2
    assert "usage: motionforce" in err


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--version")
    assert code == 0
    assert out.strip() == f"motionforce {motionforce.__version__}"


# ---------------------------------------------------------------------- installed program
def _check_ur5_output(proc: subprocess.CompletedProcess[str]) -> None:
    assert proc.returncode == 0, proc.stderr
    assert "robot: ur5" in proc.stdout.splitlines()
    assert "end-effector frame: tool0" in proc.stdout.splitlines()
    model = _ur5_reference_model()
    D = pin.crba(model, model.createData(), pin.neutral(model))
    np.testing.assert_allclose(printed(proc.stdout, "D (kg m^2)"), D, rtol=0, atol=PRINT_TOL)


def test_python_dash_m_motionforce() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "motionforce", "inspect", "ur5", "--ee", "tool0"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    _check_ur5_output(proc)


def test_console_script() -> None:
    exe = shutil.which("motionforce", path=str(Path(sys.executable).parent)) or shutil.which(
        "motionforce"
    )
    if exe is None:
        pytest.skip("the motionforce console script is not installed")
    proc = subprocess.run(
        [exe, "inspect", "ur5", "--ee", "tool0"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    _check_ur5_output(proc)


def test_console_script_error_exit_code() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "motionforce", "inspect", PLANAR, "--ee", "ee_lnk"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: ") and "Traceback" not in proc.stderr


# ---------------------------------------------------------------------- --out checked first
@pytest.mark.parametrize("command", [["paper"], ["example", "custom_surface"]])
def test_out_that_cannot_be_created_fails_before_simulating(
    command: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    for bad in (blocker, blocker / "sub", Path("/proc/motionforce-test/out")):
        start = time.perf_counter()
        assert main([*command, "--out", str(bad)]) == 2
        assert time.perf_counter() - start < 5.0  # no simulation ran (the paper takes ~5 s+)
        err = capsys.readouterr().err
        assert err.startswith("error: ") and "Traceback" not in err
        assert str(bad) in err and "--out" in err
    assert blocker.read_text() == "not a folder"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes in read-only folders")
def test_out_in_a_read_only_folder_is_reported(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        assert main(["paper", "--out", str(locked / "paper")]) == 2
    finally:
        locked.chmod(0o700)
    err = capsys.readouterr().err
    assert "cannot create the output folder" in err and str(locked / "paper") in err


def test_check_output_dir_writes_nothing_behind(tmp_path: Path) -> None:
    out = check_output_dir(tmp_path / "a" / "b")
    assert out.is_dir() and list(out.iterdir()) == []


# ---------------------------------------------------------------------- example --plant
def test_example_runs_on_mujoco_and_writes_its_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("mujoco")
    args = ["example", "panda_polish_table", "--plant", "mujoco", "--t-final", "0.2"]
    assert main([*args, "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "MuJoCo" in text and "contact losses" in text and "sampled at 1000 Hz" in text
    payload: dict[str, Any] = json.loads((tmp_path / "figures.json").read_text())
    assert payload["options"]["plant"] == "mujoco" and payload["options"]["mode"] == "sampled"
    assert payload["figures"]["contact_loss_steps"] == 0
    assert payload["plant"].startswith("MuJoCo")
    rows = (tmp_path / "trajectory.csv").read_text().splitlines()
    assert rows[0].startswith("t,q1,") and len(rows) == 1 + 201
    for png in ("tracking.png", "forces.png", "path.png"):
        assert (tmp_path / png).stat().st_size > 1000


def test_example_refuses_mujoco_in_continuous_mode(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code = main(["example", "panda_polish_table", "--plant", "mujoco", "--mode", "continuous"])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "--mode sampled" in err
