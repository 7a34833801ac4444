"""Tests of :mod:`motionforce.plants.contact_dynamics`: the solve satisfies the equations of
motion it claims to solve, written here from Pinocchio's terms and the friction law.

For a 3-link planar arm on a plane, a random state and a random torque law
``tau = tau_free + B omega_c`` (B random: the measured wrench fed back), the returned
``qdd``, ``lambda`` and ``omega_c`` must satisfy ``D qdd + H = tau - J6' [w_lin; w_ang]``
with the wrench ON the surface ``omega_c = G' lambda - f_fr`` and the regularised Coulomb
plus viscous force ``f_fr = -(mu F_n v_t / sqrt(|v_t|^2 + v_s^2) + b v_t)``,
``F_n = -lambda |G|``, and the constraint row ``A qdd = -gamma - 2 a hdot - a^2 h``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from motionforce import Robot, planar_arm_urdf
from motionforce.constraints import Plane
from motionforce.contact_models import CompliantContact, Friction
from motionforce.plants.contact_dynamics import ContactDynamics, rk4_stable

MU, B_VISC, VS, A_RATE = 0.3, 2.0, 1e-2, 20.0


def _setup(seed: int) -> tuple[Robot, Plane, np.ndarray, np.ndarray]:
    arm = Robot.from_urdf(planar_arm_urdf(3), "ee", workspace="xy", gravity=(0, -9.81, 0))
    rng = np.random.default_rng(seed)
    q = np.array([0.4, -0.9, 0.7]) + rng.uniform(-0.1, 0.1, 3)
    v = rng.uniform(-0.5, 0.5, 3)
    p = arm.state_at(q).position
    n = np.array([0.0, 1.0, 0.0])
    return arm, Plane(p - 1e-4 * n, n), q, v  # 0.1 mm above the surface: h = 1e-4


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rigid_solve_with_friction_and_feedback_satisfies_the_equations(seed: int) -> None:
    arm, plane, q, v = _setup(seed)
    dyn = ContactDynamics(arm, plane, friction=Friction(MU, B_VISC, VS), baumgarte=A_RATE)
    rng = np.random.default_rng(10 + seed)
    tau_free, B = rng.normal(size=3) * 5.0, rng.normal(size=(3, 2))
    sol = dyn.solve(dyn.terms(q, v, 0.0), tau_free, B)
    model = arm.model
    data = model.createData()
    D = pin.crba(model, data, q)
    H = pin.nonLinearEffects(model, data, q, v)
    fid = model.getFrameId("ee")
    J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
    pin.forwardKinematics(model, data, q, v, np.zeros(3))
    gamma = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear[1]
    n = np.array([0.0, 1.0, 0.0])
    vel = J[:3] @ v
    vt = vel - (n @ vel) * n
    fn = -sol.lam[0]
    f_fr = -(MU * fn * vt / np.sqrt(vt @ vt + VS**2) + B_VISC * vt)
    w_surface = np.concatenate([sol.lam[0] * n - f_fr, np.zeros(3)])  # 6-D, ON the surface
    np.testing.assert_allclose(sol.wrench, w_surface[:2], rtol=1e-12, atol=1e-12)
    tau = tau_free + B @ sol.wrench
    np.testing.assert_allclose(sol.tau, tau, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(D @ sol.qdd + H, tau - J.T @ w_surface, rtol=0, atol=1e-10)
    h = 1e-4  # the tool 0.1 mm above the plane (_setup)
    hdot = n @ vel
    np.testing.assert_allclose(
        n @ (J[:3] @ sol.qdd) + gamma, -2 * A_RATE * hdot - A_RATE**2 * h, rtol=0, atol=1e-9
    )
    assert abs(fn) > 1e-3 and np.linalg.norm(f_fr) > 1e-3  # the check is not vacuous


def test_compliant_solve_applies_the_spring_and_friction() -> None:
    arm, plane, q, v = _setup(3)
    k, c = 1e5, 50.0
    plane_in = Plane(plane.point + 2e-4 * plane.normal, plane.normal)  # tool 0.1 mm inside
    dyn = ContactDynamics(arm, plane_in, contact=CompliantContact(k, c), friction=Friction(MU))
    tau = np.array([1.0, -2.0, 0.5])
    sol = dyn.solve(dyn.terms(q, v, 0.0), tau)
    model = arm.model
    data = model.createData()
    D = pin.crba(model, data, q)
    H = pin.nonLinearEffects(model, data, q, v)
    J = pin.computeFrameJacobian(model, data, q, model.getFrameId("ee"), pin.LOCAL_WORLD_ALIGNED)
    n = np.array([0.0, 1.0, 0.0])
    vel = J[:3] @ v
    fn = max(0.0, k * 1e-4 - c * (n @ vel))  # d = 0.1 mm, d' = -n . v
    vt = vel - (n @ vel) * n
    f_robot = fn * n - MU * fn * vt / np.sqrt(vt @ vt + 1e-3**2)
    np.testing.assert_allclose(D @ sol.qdd + H, tau + J[:3].T @ f_robot, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sol.wrench, -f_robot[:2], rtol=1e-12, atol=1e-12)
    assert fn > 1.0


def test_rk4_stability_region_on_the_axes() -> None:
    # |R(z)| <= 1: imaginary axis up to 2 sqrt(2), real axis down to about -2.785
    assert rk4_stable(2.82j) and not rk4_stable(2.84j)
    assert rk4_stable(-2.78) and not rk4_stable(-2.79)


def test_compliant_force_is_zero_above_the_surface_whatever_the_approach_speed() -> None:
    # 0.1 mm above the plane, approaching at ~1 m/s: k d + c d' = -10 + c v > 0, yet the tool
    # does not touch, so no force acts (a damper acts only in contact): free motion (aba)
    arm, plane, q, _ = _setup(4)
    k, c = 1e5, 2000.0
    st = arm.state_at(q)
    n = np.array([0.0, 1.0, 0.0])
    v = np.linalg.pinv(st.J6[:2]) @ (-1.0 * n[:2])  # the tool moves straight down at 1 m/s
    dyn = ContactDynamics(arm, plane, contact=CompliantContact(k, c), friction=Friction(MU))
    P = dyn.terms(q, v, 0.0)
    assert P.depth is not None and P.depth[0] == pytest.approx(-1e-4, rel=1e-9)
    assert -k * 1e-4 + c * 1.0 > 1000.0  # the spring-damper expression alone would press
    tau = np.array([1.0, -2.0, 0.5])
    sol = dyn.solve(P, tau)
    model = arm.model
    free = pin.aba(model, model.createData(), q, v, tau)
    np.testing.assert_allclose(sol.qdd, free, rtol=1e-10, atol=1e-10)
    np.testing.assert_array_equal(sol.wrench, np.zeros(2))
    summary = dyn.summary(P, sol)
    assert not summary.in_contact and summary.normal_force == 0.0
