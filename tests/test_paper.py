"""The paper's Section 5 example reproduced (:mod:`motionforce.apps.paper`,
``motionforce paper``).

What the reproduction must show (issue 4): in continuous time with an exact model the
motion error follows the LTI law of eqn 4.20 and the contact wrench equals its reference at
the actual pose, to round-off; the error does not depend on the force task (decoupling);
the torque is eqn 4.24 written with the paper's closed-form ``D``, ``H``, ``J_E``
(eqns 5.1-5.3, corrected in docs/method.md); a model error in ``m2`` leaves a force error scaled by
``1 / (1 + K_F)``; on a moving surface the 16' terms are what keeps the LTI law.

One module-scoped default run (10 s, dt = 1 ms, with the decoupling rerun) serves several
tests; the studies use shorter horizons.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from motionforce.apps.cli import main
from motionforce.apps.paper import (
    CSV_NAME,
    METRICS_NAME,
    PACKAGED_URDF,
    PLOT_NAMES,
    REPLAY_NAME,
    PaperConfig,
    PaperResult,
    compute_metrics,
    mismatch_study,
    moving_surface_study,
    paper_builder,
    paper_metric,
    run_paper,
    sampled_kf_study,
    simulate,
    write_outputs,
)
from motionforce.errors import PaperConfigError, RobotModelError
from motionforce.urdf_tools import planar_arm_urdf

ROOT = Path(__file__).resolve().parents[1]
LEADING_COLUMNS = "t,q1,q2,dq1,dq2,tau1,tau2,fx,fy,fdx,fdy,e,de,int_e".split(",")

# the paper's parameters (Section 5)
L, M1, M2, G = 1.0, 1.0, 1.0, 9.81
ALPHA, KP, KD, KI, KF = 5.0, 75.0, 15.0, 125.0, 0.5


@pytest.fixture(scope="module")
def default_run() -> PaperResult:
    """The default 10 s run with the decoupling study (the other studies are tested apart)."""
    return run_paper(PaperConfig(mismatch=False, moving_study=False, sampled_kf_study=False))


# ---------------------------------------------------------------------- closed forms
def paper_reference(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q1D, q1D_d, q1D_dd of eqns 5.6-5.8 (5.7-5.8 as corrected in docs/method.md)."""
    y, yd, ydd = 0.5 * L * np.sin(t), 0.5 * L * np.cos(t), -0.5 * L * np.sin(t)
    q1 = np.pi / 3 + np.arcsin(y / L)
    q1d = yd / (L * np.cos(q1 - np.pi / 3))
    q1dd = (ydd / L + np.sin(q1 - np.pi / 3) * q1d**2) / np.cos(q1 - np.pi / 3)
    return q1, q1d, q1dd


def paper_D(q: np.ndarray) -> np.ndarray:
    """Eqn 5.1."""
    c2 = math.cos(q[1])
    return np.array(
        [
            [M2 * L**2 * (1 + 2 * c2) + (M1 + M2) * L**2, M2 * L**2 * (1 + c2)],
            [M2 * L**2 * (1 + c2), M2 * L**2],
        ]
    )


def paper_H(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Eqn 5.2 as corrected in docs/method.md (Craig's model, gravity along -y)."""
    s2, c1, c12 = math.sin(q[1]), math.cos(q[0]), math.cos(q[0] + q[1])
    return np.array(
        [
            -M2 * L**2 * s2 * qd[1] ** 2
            - 2 * M2 * L**2 * s2 * qd[0] * qd[1]
            + M2 * L * G * c12
            + (M1 + M2) * L * G * c1,
            M2 * L**2 * s2 * qd[0] ** 2 + M2 * L * G * c12,
        ]
    )


def paper_J_E(q: np.ndarray) -> np.ndarray:
    """Eqn 5.3 (corrected, docs/method.md)."""
    s1, c1 = math.sin(q[0]), math.cos(q[0])
    s12, c12 = math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
    return np.array([[-L * s1 - L * s12, -L * s12], [L * c1 + L * c12, L * c12]])


def paper_omega_cD(x: float, y: float, alpha: float = ALPHA) -> np.ndarray:
    """Section 5: alpha (l^2 + y^2) / l^3 [x, y]'."""
    return alpha * (L**2 + y**2) / L**3 * np.array([x, y])


# ---------------------------------------------------------------------- default run
def test_default_run_follows_the_lti_error_law(default_run: PaperResult) -> None:
    m = default_run.metrics
    log = default_run.log
    assert log.t[-1] == pytest.approx(10.0) and log.t.size == 10001
    assert m["max_abs_error_vs_lti"] <= 1e-9
    np.testing.assert_allclose(log.e[:, 0], default_run.lti.e, rtol=0, atol=1e-9)
    # the LTI solution is not trivially small: the error starts at -0.1 rad
    assert m["max_abs_error"] == pytest.approx(0.1, abs=1e-12)


def test_default_run_force_residual_and_leak_are_round_off(default_run: PaperResult) -> None:
    m = default_run.metrics
    assert m["max_force_error"] <= 1e-9
    assert m["max_constraint_residual"] <= 1e-9
    assert m["max_motion_leak"] <= 1e-9


def test_decoupling_force_task_does_not_change_the_motion_error(
    default_run: PaperResult,
) -> None:
    dec = default_run.metrics["decoupling"]
    assert (dec["alpha"], dec["kf"]) == (10.0, 2.0)
    assert default_run.metrics["decoupling_max_diff"] <= 1e-12


def test_initial_state_is_the_papers(default_run: PaperResult) -> None:
    log = default_run.log
    q1D, q1D_d, _ = paper_reference(np.array([0.0]))
    assert log.e[0, 0] == pytest.approx(-0.1, abs=1e-15)
    assert log.e_dot[0, 0] == pytest.approx(0.0, abs=1e-15)
    assert log.q[0, 0] == pytest.approx(q1D[0] + 0.1, abs=1e-15)
    assert log.v[0, 0] == pytest.approx(q1D_d[0], abs=1e-15)
    # on the circle, on the paper's branch, with a velocity along it
    assert np.hypot(*log.position[0, :2]) == pytest.approx(L, abs=1e-14)
    np.testing.assert_allclose(log.q[:, 1], -2 * np.pi / 3, rtol=0, atol=1e-12)
    assert abs(log.v[0, 1]) <= 1e-14


def test_error_is_q1D_minus_q1_of_the_papers_reference(default_run: PaperResult) -> None:
    log = default_run.log
    q1D, q1D_d, _ = paper_reference(log.t)
    np.testing.assert_allclose(log.e[:, 0], q1D - log.q[:, 0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(log.e_dot[:, 0], q1D_d - log.v[:, 0], rtol=0, atol=1e-12)


def test_wrench_is_radial_outward_of_the_papers_magnitude(default_run: PaperResult) -> None:
    log = default_run.log
    x, y = log.position[:, 0], log.position[:, 1]
    radial = np.column_stack([x, y]) / np.hypot(x, y)[:, None]
    # omega_c (ON the surface) points outward, magnitude alpha (1 + y^2 / l^2)
    np.testing.assert_allclose(
        log.wrench, radial * (ALPHA * (1 + y**2 / L**2))[:, None], rtol=0, atol=1e-9
    )
    assert np.all(np.einsum("ij,ij->i", log.wrench, radial) > 0)
    assert np.all(log.lam[:, 0] < 0)  # a surface row pressed: lambda < 0 (constraints.base)


def test_torque_of_every_row_is_eqn_24_with_the_papers_closed_forms(
    default_run: PaperResult,
) -> None:
    # eqn 24 with J_g = [1 0]', Jdot_g = 0 (eqn 5.5) and the paper's D, H, J_E. The package
    # projects omega_cD and omega_c on the force subspace; on the circle both are radial,
    # so the projection changes nothing (beyond round-off).
    log = default_run.log
    _, _, q1D_dd = paper_reference(log.t)
    J_g = np.array([1.0, 0.0])
    worst = 0.0
    for i in range(log.t.size):
        q, qd = log.q[i], log.v[i]
        u = q1D_dd[i] + KP * log.e[i, 0] + KD * log.e_dot[i, 0] + KI * log.integral[i, 0]
        w_D = paper_omega_cD(*log.position[i, :2])
        w_c = log.wrench[i]
        tau = paper_D(q) @ J_g * u + paper_H(q, qd) + paper_J_E(q).T @ (w_D + KF * (w_D - w_c))
        worst = max(worst, float(np.max(np.abs(tau - log.tau[i]))))
    assert worst <= 1e-9


def test_plant_dynamics_are_the_papers_closed_form(default_run: PaperResult) -> None:
    # tau = D qdd + H + J_E' omega_c (eqn 2.8 with the paper's signs), qdd by 5-point
    # central differences of the logged velocity (truncation ~ dt^4 |d^5 v / dt^5| / 30)
    log = default_run.log
    dt = log.t[1] - log.t[0]
    v = log.v
    worst = 0.0
    for i in range(2, log.t.size - 2, 7):
        q, qd = log.q[i], v[i]
        qdd = (v[i - 2] - 8 * v[i - 1] + 8 * v[i + 1] - v[i + 2]) / (12 * dt)
        rhs = paper_D(q) @ qdd + paper_H(q, qd) + paper_J_E(q).T @ log.wrench[i]
        worst = max(worst, float(np.max(np.abs(log.tau[i] - rhs))))
    assert worst <= 1e-7


def test_rk4_order_halving_dt_divides_the_lti_error_by_about_16() -> None:
    errors = []
    for dt in (0.02, 0.01):
        cfg = PaperConfig(t_final=2.0, dt=dt, decoupling=False, mismatch=False)
        errors.append(compute_metrics(simulate(cfg), cfg)["max_abs_error_vs_lti"])
    assert errors[1] > 1e-10  # above round-off, so the ratio measures truncation
    assert 12.0 <= errors[0] / errors[1] <= 20.0


# ---------------------------------------------------------------------- studies
def test_mismatch_force_error_scales_as_one_over_one_plus_kf() -> None:
    cfg = PaperConfig(t_final=2.5, steady_start=1.25)
    rows = mismatch_study(cfg, kf_values=(0.0, 0.5, 2.0), m2_scale=1.2)
    assert [r["kf"] for r in rows] == [0.0, 0.5, 2.0]
    assert rows[0]["steady_force_error"] > 0.1  # a real model error (N)
    for r in rows:
        assert r["m2_scale"] == 1.2
        assert r["predicted_ratio"] == pytest.approx(1.0 / (1.0 + r["kf"]))
        assert r["ratio_to_kf0"] == pytest.approx(r["predicted_ratio"], rel=0.01)


def test_moving_surface_needs_the_16prime_terms() -> None:
    study = moving_surface_study(PaperConfig(t_final=2.0))
    assert (study["amplitude"], study["angular_frequency"]) == (0.1, 2.0)
    with_terms = study["max_abs_error_vs_lti_with_16prime"]
    without = study["max_abs_error_vs_lti_without_16prime"]
    # with eqn 16' the LTI law holds to the RK4 truncation (3e-12 at dt = 1 ms)
    assert with_terms <= 1e-9
    # the force error is ~1e-9 N: the plant's Baumgarte term acting at RK4 stages off the
    # (curved, moving) manifold is absorbed by the constraint force (5e-15 N without it)
    assert study["max_force_error_with_16prime"] <= 1e-8
    assert study["max_constraint_residual_with_16prime"] <= 1e-9
    # without them the error is orders of magnitude larger (1e-3 rad)
    assert without >= 1e-5
    assert without >= 1e4 * with_terms


def test_moving_main_run_without_16prime_is_reported(tmp_path: Path) -> None:
    cfg = PaperConfig(
        t_final=0.5,
        moving=True,
        surface_motion_terms=False,
        decoupling=False,
        mismatch=False,
        moving_study=False,
        sampled_kf_study=False,
    )
    result = run_paper(cfg)
    assert result.metrics["max_abs_error_vs_lti"] > 1e-6
    assert result.metrics["decoupling_max_diff"] is None
    assert result.metrics["mismatch_study"] is None
    assert result.metrics["moving_surface"] is None
    assert result.metrics["sampled_kf_study"] is None


def test_sampled_mode_with_unstable_kf_records_the_failure() -> None:
    cfg = PaperConfig(mode="sampled", control_period=1e-3, t_final=0.3, steady_start=0.15)
    rows = mismatch_study(cfg, kf_values=(0.0, 2.0))
    assert rows[0]["steady_force_error"] is not None and "error" not in rows[0]
    assert rows[1]["steady_force_error"] is None and rows[1]["ratio_to_kf0"] is None
    assert "contact" in rows[1]["error"]
    # the run is a sweep row: the controller's warning is recorded with it
    assert "SampledForceLoopWarning" in rows[1]["warnings"]


def test_sampled_kf_study_keeps_contact_exactly_below_one() -> None:
    # the sampled force loop multiplies the force error by -K_F each period on a stiff
    # contact (docs/sampled-time.md): K_F < 1 keeps the contact, K_F >= 1 loses it
    cfg = PaperConfig(sampled_kf=(0.5, 0.9, 1.1), sampled_t_final=0.3, steady_start=0.15)
    rows = sampled_kf_study(cfg)
    assert [r["kf"] for r in rows] == [0.5, 0.9, 1.1]
    assert [r["stable"] for r in rows] == [True, True, False]
    assert [r["predicted_stable"] for r in rows] == [True, True, False]
    assert "ContactLostError" in rows[2]["error"]
    assert all(r["m2_scale"] == 1.2 and r["max_force_error"] > 0.1 for r in rows[:2])


def test_paper_builder_is_simulate_and_refuses_bad_values_before_any_run() -> None:
    from motionforce.errors import StudyError
    from motionforce.sweep import ParameterSpace, Study, run_study

    cfg = PaperConfig(t_final=0.2)
    builder = paper_builder(cfg)
    log = builder({"kf": 2.0}, 0).simulate()
    ref = simulate(cfg.replace(kf=2.0))
    np.testing.assert_array_equal(log.q, ref.q)
    with pytest.raises(StudyError, match="y_amplitude"):
        Study("bad", builder, ParameterSpace(grid={"y_amplitude": [0.5, 1.5]}), [paper_metric()])
    one = Study("one", builder, ParameterSpace(fixed={"kf": 0.0}), [paper_metric()])
    row = run_study(one).table.rows[0]
    assert row["max_abs_error_vs_lti"] == compute_metrics(ref, cfg)["max_abs_error_vs_lti"]


def test_sampled_mode_main_run_tracks_approximately() -> None:
    cfg = PaperConfig(mode="sampled", t_final=1.0, decoupling=False, mismatch=False)
    cfg = cfg.replace(moving_study=False, sampled_kf_study=False)
    m = run_paper(cfg).metrics
    # not the continuous law any more, but close: Euler integral, zero-order hold
    assert 1e-9 < m["max_abs_error_vs_lti"] < 1e-3
    assert m["max_force_error"] < 0.5


# ---------------------------------------------------------------------- configuration
def test_other_masses_rebuild_the_arm_and_keep_the_exact_law() -> None:
    cfg = PaperConfig(m2=2.0, length=0.8, t_final=0.3)
    m = compute_metrics(simulate(cfg), cfg)
    assert m["max_abs_error_vs_lti"] <= 1e-9
    assert m["max_force_error"] <= 1e-9


def test_a_user_urdf_must_match_the_config(tmp_path: Path) -> None:
    path = tmp_path / "arm.urdf"
    path.write_text(planar_arm_urdf(2, masses=[1.0, 2.0]))
    with pytest.raises(RobotModelError, match="m1, m2"):
        simulate(PaperConfig(urdf=str(path), t_final=0.1))
    cfg = PaperConfig(urdf=str(path), m2=2.0, t_final=0.1)
    assert compute_metrics(simulate(cfg), cfg)["max_abs_error_vs_lti"] <= 1e-9


def test_config_defaults_and_validation() -> None:
    cfg = PaperConfig()
    assert Path(cfg.urdf) == PACKAGED_URDF and PACKAGED_URDF.is_file()
    g = cfg.gains
    assert (float(g.kd[0]), float(g.kp[0]), float(g.ki[0]), float(g.kf[0])) == (
        15.0,
        75.0,
        125.0,
        0.5,
    )
    assert cfg.q2_branch == pytest.approx(-2 * np.pi / 3)
    assert (cfg.t_final, cfg.dt, cfg.mode, cfg.e0, cfg.ed0) == (10.0, 1e-3, "continuous", -0.1, 0)
    for bad in (
        {"mode": "discrete"},
        {"dt": 0.0},
        {"poles": (-5.0, 5.0, -5.0)},
        {"y_amplitude": 1.0},
        {"branch": 0},
        {"kf": -1.0},
    ):
        with pytest.raises(PaperConfigError):
            PaperConfig(**bad)
    assert json.loads(json.dumps(cfg.to_dict()))["poles"] == [-5.0, -5.0, -5.0]


# ---------------------------------------------------------------------- outputs and CLI
def test_csv_header_and_metrics_file(default_run: PaperResult, tmp_path: Path) -> None:
    written = write_outputs(default_run, tmp_path, plots=False, replay=False)
    assert set(written) == {CSV_NAME, METRICS_NAME}
    with open(tmp_path / CSV_NAME, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        first = next(reader)
    assert header[: len(LEADING_COLUMNS)] == LEADING_COLUMNS
    assert float(first[header.index("e")]) == pytest.approx(-0.1)
    metrics = json.loads((tmp_path / METRICS_NAME).read_text())
    for key in (
        "max_abs_error_vs_lti",
        "max_force_error",
        "max_constraint_residual",
        "max_motion_leak",
        "decoupling_max_diff",
        "mismatch_study",
        "moving_surface",
        "sampled_kf_study",
        "wall_time_s",
        "config",
    ):
        assert key in metrics
    assert metrics["config"]["t_final"] == 10.0


def test_cli_paper_writes_everything(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "paper"
    code = main(["paper", "--out", str(out), "--t-final", "0.4", "--steady-start", "0.2"])
    captured = capsys.readouterr()
    assert code == 0
    for name in (CSV_NAME, METRICS_NAME, REPLAY_NAME, *PLOT_NAMES):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert (out / PLOT_NAMES[0]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the replay is one standalone page: the meshcat viewer and the scene are inlined
    html = (out / REPLAY_NAME).read_text()
    assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:200].lower()
    assert "http://" not in html.split("<script", 1)[0] and 'src="http' not in html
    metrics = json.loads((out / METRICS_NAME).read_text())
    assert metrics["max_abs_error_vs_lti"] <= 1e-9
    assert [r["kf"] for r in metrics["mismatch_study"]] == [0.0, 0.5, 2.0]
    ratios = [r["ratio_to_kf0"] for r in metrics["mismatch_study"]]
    np.testing.assert_allclose(ratios, [1.0, 2 / 3, 1 / 3], rtol=0.01)
    mov = metrics["moving_surface"]
    assert mov["max_abs_error_vs_lti_with_16prime"] <= 1e-9
    assert mov["max_abs_error_vs_lti_without_16prime"] > 1e-6
    assert "max |e - e_LTI|" in captured.out and "ratio to K_F = 0" in captured.out
    sampled = metrics["sampled_kf_study"]
    assert [r["stable"] for r in sampled] == [r["kf"] < 1.0 for r in sampled]
    assert "sampled-time K_F" in captured.out
    with open(out / CSV_NAME) as fh:
        assert fh.readline().strip().split(",")[:14] == LEADING_COLUMNS


def test_cli_options_set_every_config_field(tmp_path: Path) -> None:
    from motionforce.apps.cli import build_parser
    from motionforce.apps.paper import config_from_args

    argv = [
        "paper",
        "--out",
        str(tmp_path),
        "--alpha",
        "7",
        "--kf",
        "0.25",
        "--poles",
        "-4",
        "-5",
        "-6",
        "--mode",
        "sampled",
        "--control-period",
        "0.002",
        "--moving",
        "--no-16prime",
        "--m2-scale",
        "1.1",
        "--no-mismatch",
        "--no-decoupling",
        "--no-moving-study",
        "--mismatch-kf",
        "0",
        "1",
        "--t-final",
        "3",
        "--dt",
        "0.0005",
        "--e0",
        "-0.2",
        "--branch",
        "1",
    ]
    cfg = config_from_args(build_parser().parse_args(argv))
    assert cfg == PaperConfig(
        alpha=7.0,
        kf=0.25,
        poles=(-4.0, -5.0, -6.0),
        mode="sampled",
        control_period=0.002,
        moving=True,
        surface_motion_terms=False,
        controller_m2_scale=1.1,
        mismatch=False,
        decoupling=False,
        moving_study=False,
        mismatch_kf=(0.0, 1.0),
        t_final=3.0,
        dt=0.0005,
        e0=-0.2,
        branch=1,
    )
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    paper_parser = sub.choices["paper"]
    dests = {a.dest for a in paper_parser._actions}
    assert {f.name for f in dataclasses.fields(PaperConfig)} <= dests


def test_cli_reports_a_bad_value(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code = main(["paper", "--out", str(tmp_path), "--y-amplitude", "1.5"])
    assert code == 2
    assert "y_amplitude" in capsys.readouterr().err


def test_other_branch_runs_on_the_circle() -> None:
    cfg = PaperConfig(branch=1, t_final=0.3)
    log = simulate(cfg)
    np.testing.assert_allclose(log.q[:, 1], 2 * np.pi / 3, atol=1e-12)
    assert compute_metrics(log, cfg)["max_abs_error_vs_lti"] <= 1e-9
