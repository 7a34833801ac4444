"""The worked examples' shared runner (:mod:`motionforce.apps.examples`), headless on short
horizons, against their claimed figures.

* Continuous mode (RK4, dt = 1 ms; the force loop solved exactly): the motion error follows
  the LTI law of eqn 4.20 from the initial error (1e-3 rad on every ``q1``); once the law
  predicts ``|e| <= 1e-7`` rad (0.72 s for the triple pole at -20) the end-effector is
  within 1 micrometre (and 1 microradian) of the task reference, and the force error is
  below 1e-6 N over the whole run.
* Sampled mode at 1 kHz (wrench measured one period late, zero-order hold, 4 plant
  substeps): position RMS <= 50 micrometres and normal-force RMS <= 0.05 N at 10-15 N,
  with and without the dead-beat measurement filter.
* On MuJoCo (``plant="mujoco"``, sampled at 1 kHz, 0.3 s from rest on the reference):
  every example within bounds a few times above its measured position and force RMS, the
  tool never losing contact after the start, a micrometre-scale penetration.
* The command line runs the same code (the scripts: ``tests/test_examples.py``; the
  ``--plant`` option: ``tests/test_cli.py``).

Each example is built once (the reference's inverse kinematics) and run once per mode.
"""

from __future__ import annotations

import functools
import io
import json
import math
from contextlib import redirect_stdout
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from motionforce.apps import cli
from motionforce.apps import examples as scenarios
from motionforce.apps.examples import Scenario, ScenarioOptions, ScenarioResult
from motionforce.constraints import check_derivatives
from motionforce.errors import InvalidReferenceError, ScenarioError

ROOT = Path(__file__).resolve().parents[1]
NAMES = list(scenarios.EXAMPLES)
T_CONTINUOUS = 0.9  # s: the LTI transient ends at 0.724 s
T_SAMPLED = 0.6  # s: from rest on the reference; the window starts after the 0.1 s ramp


@functools.cache
def _scenario(name: str) -> Scenario:
    return scenarios.EXAMPLES[name].build()


@functools.cache
def _continuous(name: str) -> ScenarioResult:
    return scenarios.run_scenario(_scenario(name), ScenarioOptions(t_final=T_CONTINUOUS))


@pytest.fixture(scope="module", params=NAMES)
def continuous(request: pytest.FixtureRequest) -> ScenarioResult:
    return _continuous(request.param)


@pytest.fixture(scope="module", params=NAMES)
def sampled(request: pytest.FixtureRequest) -> ScenarioResult:
    opts = ScenarioOptions(mode="sampled", t_final=T_SAMPLED, initial_error=0.0)
    return scenarios.run_scenario(_scenario(request.param), opts)


# ---------------------------------------------------------------------- continuous
def test_continuous_motion_error_follows_the_lti_law(continuous: ScenarioResult) -> None:
    f, log = continuous.figures, continuous.log
    np.testing.assert_allclose(log.e[0], 1e-3, rtol=1e-9)  # the initial error, every q1
    assert np.max(np.abs(log.h[0])) <= 1e-12  # started on the surface
    assert continuous.position_error[0] > 1e-4  # a visible transient
    assert f.lti_window >= T_CONTINUOUS - 1e-9  # no re-partition in the run
    assert f.lti_deviation <= 1e-9, f.lti_deviation


def test_continuous_tracks_within_a_micrometre_after_the_transient(
    continuous: ScenarioResult,
) -> None:
    f = continuous.figures
    assert f.transient_end == pytest.approx(0.724, abs=2e-3)  # the LTI prediction
    assert f.samples >= 150
    assert f.position_max <= 1e-6, f.position_max
    assert f.orientation_max <= 1e-6, f.orientation_max
    assert f.saturation_count == 0


def test_continuous_force_error_vanishes(continuous: ScenarioResult) -> None:
    assert float(np.max(continuous.force_error)) <= 1e-6  # over the whole run, ramp included
    assert float(np.max(continuous.moment_error)) <= 1e-6
    desired = continuous.scenario.normal_force
    assert continuous.figures.normal_force_mean == pytest.approx(desired, abs=1e-6)
    assert 10.0 <= desired <= 15.0


# ---------------------------------------------------------------------- sampled
def _check_sampled(result: ScenarioResult) -> None:
    f = result.figures
    assert f.transient_end == pytest.approx(0.1, abs=1e-9)  # no motion transient: the ramp
    assert f.samples >= 450
    assert f.position_rms <= 50e-6, f.position_rms
    assert f.force_rms <= 0.05, f.force_rms
    assert f.normal_force_mean == pytest.approx(result.scenario.normal_force, abs=0.05)
    assert f.saturation_count == 0


def test_sampled_1khz_tracks_within_specification(sampled: ScenarioResult) -> None:
    assert sampled.options.control_period == 1e-3 and sampled.options.substeps == 4
    _check_sampled(sampled)
    # the measured wrench lags: it is the one the plant produced during the last period
    log = sampled.log
    assert np.max(np.abs(log.wrench_measured[1:] - log.wrench[1:])) > 0


def test_sampled_with_the_deadbeat_wrench_filter() -> None:
    opts = ScenarioOptions(mode="sampled", t_final=T_SAMPLED, initial_error=0.0, wrench_filter=True)
    _check_sampled(scenarios.run_scenario(_scenario("panda_polish_table"), opts))


# ---------------------------------------------------------------------- particular examples
def test_moving_plane_reference_rides_with_the_plane() -> None:
    continuous = _continuous("panda_moving_plane")
    t = continuous.log.t
    z0 = continuous.desired_position[0, 2]
    np.testing.assert_allclose(
        continuous.desired_position[:, 2] - z0, 0.02 * np.sin(math.pi * t), atol=1e-12
    )
    # the hand follows it (within the tracking error)
    np.testing.assert_allclose(
        continuous.log.position[:, 2], continuous.desired_position[:, 2], atol=2e-3
    )


def test_moving_plane_rejects_a_run_past_the_path() -> None:
    scenario = _scenario("panda_moving_plane")
    with pytest.raises(InvalidReferenceError, match="past the end of the path"):
        scenarios.run_scenario(scenario, ScenarioOptions(t_final=scenario.reference.duration + 1))


def test_flat_face_presses_evenly() -> None:
    continuous = _continuous("ur5_flat_face")
    assert continuous.scenario.constraint.dim == 3
    log = continuous.log
    np.testing.assert_allclose(log.wrench_desired[-1], [0, 0, -15.0, 0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(log.wrench[:, 3:], 0.0, atol=1e-6)  # zero tilt moments
    # the face stays flat: tool0's z axis along -z at every logged instant
    robot = continuous.scenario.robot
    for q in log.q[::50]:
        axis = robot.state_at(q).rotation[:, 2]
        assert float(axis[2]) <= -1.0 + 1e-12


def test_sine_floor_derivatives() -> None:
    analytic = scenarios.sine_floor(0.4, 0.02, 15.0)
    numerical = scenarios.sine_floor(0.4, 0.02, 15.0, numerical=True)
    placement = pin.SE3(np.eye(3), np.array([0.45, 0.02, 0.41]))
    check_derivatives(analytic, placement).raise_if_failed()
    check_derivatives(analytic, samples=6, seed=3).raise_if_failed()
    twist = np.array([0.3, -0.2, 0.1, 0.5, 0.2, -0.4])
    a, n = analytic.evaluate(placement, 0.0, twist), numerical.evaluate(placement, 0.0, twist)
    np.testing.assert_allclose(n.G, a.G, atol=1e-9)
    np.testing.assert_allclose(n.drift, a.drift, atol=1e-6)
    # on the floor h = 0; above it h > 0 (free space)
    on = pin.SE3(np.eye(3), np.array([0.45, 0.0, 0.4 + 0.02 * math.sin(15.0 * 0.45)]))
    assert abs(float(analytic.value(on)[0])) <= 1e-15
    above = pin.SE3(np.eye(3), on.translation + np.array([0.0, 0.0, 0.01]))
    assert float(analytic.value(above)[0]) == pytest.approx(0.01, abs=1e-15)


# ---------------------------------------------------------------------- options, errors
def test_unknown_example_and_bad_options_raise() -> None:
    with pytest.raises(ScenarioError, match="unknown example"):
        scenarios.run_example("nope")
    for bad in (
        {"mode": "fast"},
        {"t_final": -1.0},
        {"dt": 0.0},
        {"substeps": 0},
        {"initial_error": 1.0},
    ):
        with pytest.raises(ScenarioError):
            ScenarioOptions(**bad)  # type: ignore[arg-type]


# ---------------------------------------------------------------------- CLI and scripts
def test_cli_example_runs_and_writes_its_files(tmp_path: Path) -> None:
    out = io.StringIO()
    with redirect_stdout(out):
        code = cli.main(["example", "custom_surface", "--t-final", "0.03", "--out", str(tmp_path)])
    assert code == 0
    text = out.getvalue()
    for row in ("position error", "orientation error", "force error", "custom_surface"):
        assert row in text
    payload: dict[str, Any] = json.loads((tmp_path / "figures.json").read_text())
    assert payload["example"] == "custom_surface"
    assert payload["options"]["t_final"] == 0.03
    assert set(payload["figures"]) >= {"position_rms", "force_max", "lti_deviation"}
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0]
    assert header.startswith("t,q1,q2,q3,q4,q5,q6,dq1")
    for png in ("tracking.png", "forces.png", "path.png"):
        assert (tmp_path / png).stat().st_size > 1000


def test_cli_example_rejects_an_unknown_name() -> None:
    err = io.StringIO()
    with redirect_stdout(io.StringIO()), pytest.MonkeyPatch.context() as mp:
        mp.setattr("sys.stderr", err)
        assert cli.main(["example", "nope"]) == 2
    assert "invalid choice" in err.getvalue()


# ---------------------------------------------------------------------- on MuJoCo
T_MUJOCO = 0.3  # s: the window starts after the 0.1 s force ramp


@functools.cache
def _on_mujoco(name: str) -> ScenarioResult:
    pytest.importorskip("mujoco")
    opts = ScenarioOptions(mode="sampled", plant="mujoco", t_final=T_MUJOCO, initial_error=0.0)
    return scenarios.run_scenario(_scenario(name), opts)


@pytest.fixture(scope="module", params=NAMES)
def on_mujoco(request: pytest.FixtureRequest) -> ScenarioResult:
    return _on_mujoco(request.param)


#: Bounds about 4-5 times above the figures measured over 0.3 s from rest on the reference
#: (position RMS m, force RMS N): 0.11 um, 7 uN (table); 1.2 um, 0.2 mN (ball); 0.64 um,
#: 31 mN (moving plane: a steady 31 mN excess); 0.05 um, 2 uN (flat face); 11 um, 20 mN
#: (sine floor: a height field of 0.5 mm triangles).
MUJOCO_BOUNDS = {
    "panda_polish_table": (5e-7, 5e-5),
    "ur5_sphere_latitude": (5e-6, 1e-3),
    "panda_moving_plane": (3e-6, 0.1),
    "ur5_flat_face": (3e-7, 1e-5),
    "custom_surface": (5e-5, 0.1),
}


def test_every_example_tracks_on_mujoco_without_losing_contact(on_mujoco: ScenarioResult) -> None:
    from motionforce.plants.mujoco import MujocoLog

    f, log = on_mujoco.figures, on_mujoco.log
    assert isinstance(log, MujocoLog) and log.t[-1] == pytest.approx(log.t[0] + T_MUJOCO)
    assert f.transient_end == pytest.approx(log.t[0] + 0.1, abs=1e-9)
    assert f.samples >= 200
    pos, frc = MUJOCO_BOUNDS[on_mujoco.name]
    assert f.position_rms <= pos, f.position_rms
    assert f.force_rms <= frc, f.force_rms
    assert f.contact_loss_steps == 0
    assert f.normal_force_mean == pytest.approx(on_mujoco.scenario.normal_force, abs=0.05)
    # a compliant contact: the tool sinks into the geom, by micrometres
    assert 0.0 < f.penetration_mean < 2e-5, f.penetration_mean


def test_mujoco_needs_the_sampled_mode() -> None:
    with pytest.raises(ScenarioError, match="mode='sampled'"):
        ScenarioOptions(plant="mujoco")
    with pytest.raises(ScenarioError, match="plant must be"):
        ScenarioOptions(plant="bullet")  # type: ignore[arg-type]


def test_sine_floor_height_field_is_the_constraints_surface() -> None:
    scenario = _scenario("custom_surface")
    hf = scenario.mujoco.heightfield
    assert hf is not None
    x, y = hf.grid()
    X, Y = np.meshgrid(x[::40], y[::40])
    for xi, yi, zi in zip(X.ravel(), Y.ravel(), hf.sample(x[::40], y[::40]).ravel(), strict=True):
        on = pin.SE3(np.eye(3), np.array([xi, yi, zi]))
        assert abs(float(scenario.constraint.value(on)[0])) <= 1e-12
    # the circle lies inside the sampled area
    p = scenario.reference.desired_position
    path = np.array([p(float(t)) for t in np.linspace(0.0, scenario.reference.duration, 50)])
    assert hf.x_range[0] < path[:, 0].min() and path[:, 0].max() < hf.x_range[1]
    assert hf.y_range[0] < path[:, 1].min() and path[:, 1].max() < hf.y_range[1]
