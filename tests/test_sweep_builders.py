"""Scenario builders: declared parameters, and the physics each parameter changes."""

import numpy as np
import pinocchio as pin
import pytest

from motionforce.errors import StudyError
from motionforce.sweep import Builder, Param, Trial, builder_names, get_builder, register
from motionforce.sweep.builders import _panda, _panda_scaled

SHORT = {"t_final": 0.6, "dt": 5e-3}


def test_registered_builders_are_listed():
    assert {"planar_circle", "panda_plane"} <= set(builder_names())


def test_unknown_parameter_is_named_before_building():
    b = get_builder("planar_circle")
    with pytest.raises(StudyError, match="'friction'") as info:
        b({"friction": 0.1}, 0)
    assert "kf" in str(info.value)  # lists what it accepts


def test_out_of_range_and_wrongly_typed_values_are_named():
    b = get_builder("planar_circle")
    with pytest.raises(StudyError, match="'kf'"):
        b.resolve({"kf": -1.0})
    with pytest.raises(StudyError, match="'mode'"):
        b.resolve({"mode": "discrete"})
    with pytest.raises(StudyError, match="'substeps'"):
        b.resolve({"substeps": 2.5})


def test_unknown_builder_lists_the_registered_ones():
    with pytest.raises(StudyError, match="planar_circle"):
        get_builder("no_such_builder")
    with pytest.raises(StudyError, match="cannot import"):
        get_builder("no_such_module_xyz:thing")


def test_force_error_of_a_mass_error_scales_as_one_over_one_plus_kf():
    # closed form (continuous time, exact plant, model m2 off): the force-subspace part of
    # the plant equation gives (1 + K_F)(omega_c - omega_cD) = J_E'^-1 r(t), with the
    # model-error torque r independent of K_F as long as the motion is (it is: eqn 4.20)
    b = get_builder("planar_circle")
    logs = {kf: b({**SHORT, "kf": kf, "model_m2_scale": 1.2}, 0).simulate() for kf in (0.0, 2.0)}
    f0, f2 = (np.linalg.norm(logs[k].force_error, axis=1) for k in (0.0, 2.0))
    assert np.max(f0) > 0.1  # the mass error is visible
    np.testing.assert_allclose(f2[1:], f0[1:] / 3.0, rtol=1e-6)


def test_exact_planar_model_tracks_force_exactly():
    log = get_builder("planar_circle")(SHORT, 0).simulate()
    assert np.max(np.abs(log.force_error)) < 1e-9


def test_surface_offset_puts_the_tip_on_the_real_circle():
    log = get_builder("planar_circle")({**SHORT, "surface_offset": 0.01}, 0).simulate()
    np.testing.assert_allclose(np.linalg.norm(log.position[:, :2], axis=1), 1.01, atol=1e-9)


def test_seed_moves_the_initial_error_only_with_a_spread():
    b = get_builder("planar_circle")
    e = [b({**SHORT, "e0_spread": 0.02}, s).simulate().e[0, 0] for s in (1, 2)]
    assert e[0] != e[1] and abs(e[0] + 0.1) < 0.1
    assert b(SHORT, 1).simulate().e[0, 0] == pytest.approx(-0.1, abs=1e-12)


def test_panda_plant_mass_scale_scales_every_link_mass_and_inertia():
    nominal, heavy = _panda().model, _panda_scaled(1.3).model
    assert pin.computeTotalMass(heavy) == pytest.approx(1.3 * pin.computeTotalMass(nominal))
    q = _panda().q_ref
    D0 = pin.crba(nominal, nominal.createData(), q)
    D1 = pin.crba(heavy, heavy.createData(), q)
    np.testing.assert_allclose(D1, 1.3 * D0, rtol=1e-12)


def test_a_user_builder_declares_its_parameters():
    def build(params, seed):
        return Trial(simulate=lambda: params["x"])

    b = register(Builder("user_toy", build, {"x": Param(1.0, "a number", low=0.0)}))
    assert b({"x": 2}, 0).simulate() == 2.0  # an int is accepted for a float
    with pytest.raises(StudyError, match="'y'"):
        b({"y": 1.0}, 0)


def _toy_check(p):
    if p["plant"] == "simulator" and p["friction"] != 0.0:
        raise StudyError(f"friction = {p['friction']} needs plant = 'mujoco'")


def test_a_plant_is_a_parameter_and_its_rules_are_checked_before_any_run():
    from motionforce.sweep import ParameterSpace, Study

    b = Builder(
        "user_plants",
        lambda params, seed: Trial(simulate=lambda: None),
        {
            "plant": Param("simulator", "plant engine", choices=("simulator", "mujoco")),
            "friction": Param(0.0, "Coulomb friction coefficient", low=0.0),
        },
        check=_toy_check,
    )
    assert b.resolve({"plant": "mujoco", "friction": 0.3})["friction"] == 0.3
    space = ParameterSpace(grid={"plant": ["mujoco", "simulator"]}, fixed={"friction": 0.3})
    with pytest.raises(StudyError, match="needs plant = 'mujoco'"):
        Study("plants", b, space, ["max_residual"])


def _paper_module():
    import importlib

    for name in ("motionforce.apps.paper", "motionforce.paper"):  # moving (issue 10)
        try:
            return importlib.import_module(name)
        except ImportError:
            pass
    pytest.skip("the paper reproduction module is not importable")


def test_planar_circle_is_the_papers_simulation():
    # the paper's task, written independently in the paper reproduction: same trajectory
    paper = _paper_module()
    cfg = paper.PaperConfig(t_final=0.6, dt=5e-3, kf=2.0, controller_m2_scale=1.2)
    ref = paper.simulate(cfg)
    log = get_builder("planar_circle")({**SHORT, "kf": 2.0, "model_m2_scale": 1.2}, 0).simulate()
    np.testing.assert_allclose(log.q, ref.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(log.wrench, ref.wrench, rtol=0, atol=1e-9)


def test_panda_surface_offset_puts_the_hand_on_the_raised_plane():
    b = get_builder("panda_plane")
    log = b({"t_final": 0.03, "surface_offset": 0.002}, 0).simulate()
    z0 = _panda().state_at(_panda().q_ref).position[2]
    np.testing.assert_allclose(log.position[:, 2], z0 + 0.002, rtol=0, atol=1e-9)


@pytest.mark.parametrize("delay", [0, 1])
def test_sensor_noise_gives_the_force_error_of_the_sampled_force_loop(delay):
    # stiff contact, exact model, sampled: the force error obeys e_{k+1} = -K_F (e_{k-d} +
    # n_{k-d}) with n the sensor noise projected on the (1-D, radial) force subspace, std
    # sigma; each of the d + 1 interleaved sequences is an AR(1) process, so for any delay d
    # the stationary RMS is K_F sigma / sqrt(1 - K_F^2)
    kf, sigma = 0.5, 0.1
    params = {"mode": "sampled", "t_final": 0.3, "substeps": 1, "kf": kf}
    log = get_builder("planar_circle")(
        {**params, "wrench_noise": sigma, "delay": delay}, 1
    ).simulate()
    steady = log.t >= 0.05
    rms = np.sqrt(np.mean(np.sum(log.force_error[steady] ** 2, axis=1)))
    assert rms == pytest.approx(kf * sigma / np.sqrt(1 - kf**2), rel=0.1)


def test_sensor_model_needs_the_sampled_mode_and_is_refused_before_any_run():
    from motionforce.sweep import ParameterSpace, Study

    space = ParameterSpace(grid={"wrench_noise": [0.0, 0.1]})
    with pytest.raises(StudyError, match='mode = "sampled"'):
        Study("noise", "planar_circle", space, ["force_error"])
