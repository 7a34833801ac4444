"""Tests of :func:`motionforce.urdf_tools.planar_arm_urdf` against closed forms.

The generated text is parsed by plain Pinocchio (not through :class:`motionforce.Robot`)
so that the generator is checked on its own.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from motionforce.errors import RobotModelError
from motionforce.urdf_tools import planar_arm_urdf

SHIPPED = Path(__file__).resolve().parents[1] / "urdf" / "planar_2dof.urdf"
GRAVITY = np.array([0.0, -9.81, 0.0])


def _tip(model: pin.Model, q: np.ndarray) -> np.ndarray:
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return np.array(data.oMf[model.getFrameId("ee")].translation)


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_tip_position_matches_closed_form(n: int) -> None:
    rng = np.random.default_rng(100 + n)
    lengths = rng.uniform(0.2, 1.5, n)
    model = pin.buildModelFromXML(planar_arm_urdf(n, lengths=lengths.tolist()))
    assert (model.nq, model.nv) == (n, n)
    for _ in range(25):
        q = rng.uniform(-np.pi, np.pi, n)
        cum = np.cumsum(q)  # absolute angle of link i: sum_{j <= i} q_j
        expected = np.array([lengths @ np.cos(cum), lengths @ np.sin(cum), 0.0])
        np.testing.assert_allclose(_tip(model, q), expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_total_mass_is_sum_of_masses(n: int) -> None:
    masses = np.random.default_rng(200 + n).uniform(0.1, 5.0, n)
    model = pin.buildModelFromXML(planar_arm_urdf(n, masses=masses.tolist()))
    assert pin.computeTotalMass(model) == pytest.approx(masses.sum(), rel=1e-14)


def test_point_masses_sit_at_the_distal_ends() -> None:
    """Centre of mass at q = 0 (stretched along x): sum m_i x_i / M, x_i = L_1 + ... + L_i."""
    lengths, masses = np.array([0.5, 0.8, 0.3]), np.array([2.0, 1.0, 0.5])
    model = pin.buildModelFromXML(planar_arm_urdf(3, lengths=lengths, masses=masses))
    com = pin.centerOfMass(model, model.createData(), np.zeros(3))
    expected = masses @ np.cumsum(lengths) / masses.sum()
    np.testing.assert_allclose(com, [expected, 0.0, 0.0], rtol=0, atol=1e-14)


def test_scalar_length_and_mass_apply_to_every_link() -> None:
    model = pin.buildModelFromXML(planar_arm_urdf(3, lengths=0.4, masses=2.0))
    np.testing.assert_allclose(_tip(model, np.zeros(3)), [1.2, 0.0, 0.0], atol=1e-14)
    assert pin.computeTotalMass(model) == pytest.approx(6.0, rel=1e-14)


def test_shipped_urdf_has_the_dynamics_of_the_generator() -> None:
    shipped = pin.buildModelFromUrdf(str(SHIPPED))
    generated = pin.buildModelFromXML(planar_arm_urdf(2))
    for model in (shipped, generated):
        model.gravity.linear = GRAVITY
    ds, dg = shipped.createData(), generated.createData()
    rng = np.random.default_rng(300)
    for _ in range(50):
        q, v = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3.0, 3.0, 2)
        np.testing.assert_allclose(
            pin.crba(shipped, ds, q), pin.crba(generated, dg, q), rtol=0, atol=1e-14
        )
        np.testing.assert_allclose(
            pin.nonLinearEffects(shipped, ds, q, v),
            pin.nonLinearEffects(generated, dg, q, v),
            rtol=0,
            atol=1e-13,
        )


def test_shipped_urdf_has_the_frames_and_limits_of_the_generator() -> None:
    shipped = pin.buildModelFromUrdf(str(SHIPPED))
    generated = pin.buildModelFromXML(planar_arm_urdf(2))
    assert [f.name for f in shipped.frames] == [f.name for f in generated.frames]
    for attr in ("lowerPositionLimit", "upperPositionLimit", "velocityLimit", "effortLimit"):
        np.testing.assert_array_equal(getattr(shipped, attr), getattr(generated, attr))


def test_continuous_joints_have_two_coordinates_each() -> None:
    model = pin.buildModelFromXML(planar_arm_urdf(3, joint_type="continuous"))
    assert (model.nq, model.nv) == (6, 3)
    assert all(model.joints[j].shortname() == "JointModelRUBZ" for j in range(1, 4))


def test_name_and_limits_are_written() -> None:
    text = planar_arm_urdf(2, name="my_arm", position_limit=2.0, velocity_limit=3.0)
    model = pin.buildModelFromXML(text)
    assert model.name == "my_arm"
    np.testing.assert_array_equal(model.upperPositionLimit, [2.0, 2.0])
    np.testing.assert_array_equal(model.lowerPositionLimit, [-2.0, -2.0])
    np.testing.assert_array_equal(model.velocityLimit, [3.0, 3.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n": 0}, r"n must be a positive integer number of links, got 0"),
        ({"n": -2}, r"n must be a positive integer number of links, got -2"),
        ({"n": 2.5}, r"n must be a positive integer number of links, got 2\.5"),
        ({"n": 2, "lengths": [1.0, -1.0]}, r"lengths must all be positive and finite \(m\)"),
        ({"n": 2, "lengths": [1.0, np.nan]}, r"lengths must all be positive and finite"),
        ({"n": 3, "lengths": [1.0, 1.0]}, r"lengths must be a scalar or a sequence of 3 values"),
        ({"n": 2, "lengths": 0.0}, r"lengths must all be positive"),
        ({"n": 2, "masses": [1.0, 0.0]}, r"masses must all be positive and finite \(kg\)"),
        ({"n": 2, "masses": [1.0, np.inf]}, r"masses must all be positive and finite"),
        ({"n": 1, "masses": [1.0, 2.0]}, r"masses must be a scalar or a sequence of 1 values"),
        ({"n": 2, "joint_type": "prismatic"}, r"joint_type must be 'revolute' or 'continuous'"),
    ],
)
def test_bad_arguments_raise(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(RobotModelError, match=match):
        planar_arm_urdf(**kwargs)  # type: ignore[arg-type]
