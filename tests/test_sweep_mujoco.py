"""The panda_plane builder on both plants: MuJoCo's contact parameters, and their refusal on
the constrained-dynamics Simulator before any run."""

import importlib.util

import pytest

from motionforce.errors import StudyError
from motionforce.sweep import ParameterSpace, Study, get_builder, metric_by_name, run_study

HAS_MUJOCO = importlib.util.find_spec("mujoco") is not None
# a slow circle (0.08 m/s) and a softer normal impedance (solimp dmin 0.9) keep the sliding
# contact clean with friction (docs of motionforce.plants.mjcf.ContactSettings)
MUJOCO = {"plant": "mujoco", "mode": "sampled", "duration": 4.0, "t_final": 0.3}
MUJOCO_SETTINGS = {**MUJOCO, "contact_dmin": 0.9}


@pytest.mark.parametrize(
    "bad",
    [{"friction": 0.1}, {"contact_timeconst": 0.005}, {"contact_dampratio": 0.5}],
)
def test_mujoco_only_parameters_are_refused_on_the_simulator_before_any_run(bad):
    name = next(iter(bad))
    space = ParameterSpace(grid={"kf": [0.0, 0.5]}, fixed=bad)
    with pytest.raises(StudyError, match=f'{name} = .*plant = "mujoco"'):
        Study("refused", "panda_plane", space, ["force_error"])


def test_a_grid_over_the_plant_is_refused_when_one_plant_cannot_model_a_value():
    space = ParameterSpace(
        grid={"plant": ["mujoco", "simulator"]}, fixed={"friction": 0.1, "mode": "sampled"}
    )
    with pytest.raises(StudyError, match="friction"):
        Study("mixed", "panda_plane", space, ["force_error"])


def test_mujoco_plant_needs_the_sampled_mode():
    with pytest.raises(StudyError, match='mode = "sampled"'):
        get_builder("panda_plane").resolve({"plant": "mujoco"})


@pytest.mark.skipif(HAS_MUJOCO, reason="MuJoCo is installed: the missing-engine error is moot")
def test_mujoco_plant_without_mujoco_is_a_clear_error():  # pragma: no cover
    with pytest.raises(StudyError, match="pip install"):
        get_builder("panda_plane").resolve(MUJOCO)


@pytest.mark.skipif(not HAS_MUJOCO, reason="needs MuJoCo (pip install 'motionforce[mujoco]')")
def test_mujoco_study_frictionless_tracks_and_coulomb_friction_is_the_force_error():
    # 10 N pressed on the plane while sliding: frictionless, the force error is MuJoCo's
    # contact noise (um of penetration at 1 kHz: mN); with friction the contact wrench gets
    # the Coulomb force mu F_n along the sliding direction, which the desired (normal) wrench
    # does not have, and the friction drags the hand behind its reference
    space = ParameterSpace(grid={"friction": [0.0, 0.1]}, fixed=MUJOCO_SETTINGS)
    metrics = [metric_by_name(m, t_from=0.1) for m in ("force_error", "tracking_error")]
    study = Study("mujoco_friction", "panda_plane", space, metrics)
    rows = run_study(study).table.rows
    assert [r["status"] for r in rows] == ["ok", "ok"], [r["error"] for r in rows]
    assert all("ContactWarning" not in r["warnings"] for r in rows)  # no contact loss
    clean, rough = rows
    assert clean["force_error_max"] < 1e-3  # N, at 10 N
    mu_fn = 0.1 * 10.0
    assert 0.9 * mu_fn < rough["force_error_max"] < 1.05 * mu_fn
    # the controller compensates the measured friction (friction="measured"), so the drag
    # is small, but the rough contact still tracks far worse than the clean one
    assert rough["tracking_error_rms"] > 10 * clean["tracking_error_rms"]


def test_the_example_mujoco_study_file_loads():
    from pathlib import Path

    from motionforce.sweep import load_study

    path = Path(__file__).resolve().parents[1] / "examples/studies/panda_mujoco_friction.toml"
    study = load_study(path)
    assert len(study) == 9
    assert {t.resolved["plant"] for t in study.tasks()} == {"mujoco"}
