"""The lean Python law (``compiled=False``) against eqn 4.24 re-derived here from Pinocchio.

For every built-in constraint kind, 1000 seeded random states ``(t, q, v, omega_c, int e)``
(not on the manifold: the law is defined everywhere) and the torque of
``MotionForceController.compute`` is compared, to 1e-10 relative, with the law written out
in this file from ``pinocchio.crba``, ``nonLinearEffects``, the frame Jacobian and the
classical drift, and the constraint's own terms ``(G, h_t, c)``:

* ``A = G J6``, ``gamma = G Jdot qd + c``; ``J_g = [I; -A2^-1 A1]``, drift ``[0; -A2^-1 gamma]``
  (eqns 3.5, 3.7'');
* ``Pi_m`` the orthogonal projector on the range of ``J = J_E J_g`` (eqn 3.8, by SVD: the
  package builds ``Pi_f`` from ``G`` instead), ``Pi_f = I - Pi_m``;
* ``tau = D (J_g u + drift) + H + J_E' Pi_f (w_D + K_F (w_D - Pi_f w))`` (``friction=None``:
  the rows with a ``ConstraintForce``, the lean path), plus ``J_E' Pi_m w`` with the plain
  measured compensation ``MeasuredFriction("all", force_cutoff=None)`` (the rows with a
  ``WrenchFunction``).

Only the partition (which joints are ``q2``) is read from the controller: it is a choice
of the law (column-pivoted QR with hysteresis), not a computation. Every 20th state also
checks ``evaluate()`` (``tau_free + wrench_gain @ w``), and each that ``last_output`` is
the record of the step (the same object, no re-evaluation). The rows with a
``WrenchFunction`` (only the desired wrench differs) use 50 states.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import motionforce as mf
from motionforce.constraints import (
    AxisAlignment,
    Circle,
    Constraint,
    Cylinder,
    FixedOrientation,
    FlatFaceOnPlane,
    FunctionMotion,
    Moving,
    Oscillation,
    Plane,
    Rotation,
    Sphere,
    Stack,
)
from motionforce.friction import MeasuredFriction

LOCK = ["panda_finger_joint1", "panda_finger_joint2"]
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
N_STATES = 1000
KF = 0.5
#: the plain measured compensation J_E' Pi_m omega_c (the default is noise-robust instead)
PLAIN = MeasuredFriction("all", force_cutoff=None)


@pytest.fixture(scope="module")
def panda() -> mf.Robot:
    return mf.Robot.from_example("panda", "panda_hand", locked_joints=LOCK)


@pytest.fixture(scope="module")
def planar() -> mf.Robot:
    return mf.Robot.from_urdf(
        str(mf.__path__[0]) + "/data/planar_2dof.urdf", "ee", workspace="xy", gravity=(0, -9.81, 0)
    )


def _lift(t: float) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.01 * np.sin(2.0 * t)]))


def _constraints(robot: mf.Robot) -> dict[str, Constraint]:
    M = robot.state_at(robot.q_ref).placement
    p, R = M.translation.copy(), M.rotation.copy()
    n = R[:, 2]
    plane = Plane(p, (0.0, 0.0, 1.0))
    return {
        "Plane": plane,
        "Sphere": Sphere(p - 0.3 * n, 0.3),
        "Cylinder": Cylinder(p - np.array([0.0, 0.25, 0.0]), (1.0, 0.0, 0.0), 0.25),
        "AxisAlignment": AxisAlignment((0.0, 0.0, 1.0), n),
        "FixedOrientation": FixedOrientation(R),
        "FlatFaceOnPlane": FlatFaceOnPlane(p, -n),
        "Stack": Stack(Plane(p, (0.0, 0.0, 1.0)), Plane(p, (0.0, 1.0, 0.0))),
        "Moving(Oscillation)": Moving(plane, Oscillation((0.0, 0.0, 1.0), 0.02, 3.0)),
        "Moving(Rotation)": Moving(Sphere(p - 0.3 * n, 0.3), Rotation((0, 0, 1), p, 0.5)),
        "Moving(FunctionMotion)": Moving(plane, FunctionMotion(_lift)),
    }


def _magnitudes(constraint: Constraint) -> list[float]:
    """10 N on each surface row, 0 N m on orientation rows."""
    return [10.0 if u else 0.0 for u in constraint.unilateral]


def _desired(kind: str, constraint: Constraint, G_w: np.ndarray, M: pin.SE3, t: float) -> Any:
    """omega_cD: ConstraintForce pushes f_i against row i (``-sum f_i G_i / |G_i|``);
    WrenchFunction is _wrench_fn."""
    if kind == "ConstraintForce":
        f = _magnitudes(constraint)
        return -sum(fi * g / np.linalg.norm(g) for fi, g in zip(f, G_w, strict=True))
    return _wrench_fn(M, t)


def _wrench_fn(M: pin.SE3, t: float) -> np.ndarray:
    w = np.array([0.0, 0.0, -8.0 - M.translation[2], 0.1 * t, 0.0, 0.0])
    return w[:2] if M.translation[2] == 0.0 else w  # the planar arm: workspace xy


def _reference(
    robot: mf.Robot,
    constraint: Constraint,
    gains: mf.Gains,
    part: Any,
    t: float,
    q: np.ndarray,
    v: np.ndarray,
    qd: tuple[np.ndarray, np.ndarray, np.ndarray],
    w: np.ndarray,
    Z: np.ndarray,
    force: str,
    data: pin.Data,
) -> np.ndarray:
    """Eqn 4.24 written out (see the module docstring)."""
    model = robot.model
    rows = list(robot.workspace_rows)
    fid = robot.ee_frame_id
    D = pin.crba(model, data, q)  # the Python binding returns the full symmetric matrix
    H = pin.nonLinearEffects(model, data, q, v)
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.computeJointJacobians(model, data)
    pin.updateFramePlacements(model, data)
    J6 = pin.getFrameJacobian(model, data, fid, LWA).reshape(6, model.nv)
    drift6 = pin.getFrameClassicalAcceleration(model, data, fid, LWA).vector
    M = data.oMf[fid]
    terms = constraint.evaluate(M, t, J6 @ v)
    G = np.asarray(terms.G)
    A = G @ J6
    gamma = G @ drift6 + terms.drift
    ind, dep = list(part.independent), list(part.dependent)
    A2 = A[:, dep]
    J_g = np.zeros((model.nv, len(ind)))
    J_g[ind, np.arange(len(ind))] = 1.0
    J_g[dep] = -np.linalg.solve(A2, A[:, ind])
    drift = np.zeros(model.nv)
    drift[dep] = -np.linalg.solve(A2, gamma)
    J_E = J6[rows]
    J = J_E @ J_g
    U, s, _ = np.linalg.svd(J)
    r = int(np.sum(s > 1e-9 * s[0]))
    Pi_m = U[:, :r] @ U[:, :r].T
    Pi_f = np.eye(len(rows)) - Pi_m
    qD, vD, aD = qd
    e = pin.difference(model, q, qD)[ind]
    ed = (vD - v)[ind]
    u = aD[ind] + gains.kp * e + gains.kd * ed + gains.ki * Z[ind]
    w_D = Pi_f @ _desired(force, constraint, G[:, rows], M, t)
    tau = D @ (J_g @ u + drift) + H + J_E.T @ (Pi_f @ (w_D + KF * (w_D - Pi_f @ w)))
    if force == "WrenchFunction":  # with the plain measured compensation (see _check_kind)
        tau = tau + J_E.T @ (Pi_m @ w)
    return np.asarray(tau)


def _states(
    robot: mf.Robot, seed: int, n: int
) -> list[tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = pin.integrate(robot.model, robot.q_ref, 0.15 * rng.standard_normal(robot.nv))
        v = rng.standard_normal(robot.nv)
        w = rng.standard_normal(robot.workspace_dim) * 5.0
        Z = 0.01 * rng.standard_normal(robot.nv)
        out.append((float(rng.uniform(0.0, 3.0)), q, v, w, Z))
    return out


def _check_kind(
    robot: mf.Robot, constraint: Constraint, force: str, seed: int, n: int = N_STATES
) -> None:
    l = robot.nv - constraint.dim  # noqa: E741
    gains = mf.Gains(
        kp=np.linspace(90.0, 60.0, l).tolist(), kd=15.0, ki=np.linspace(1.0, 2.0, l).tolist(), kf=KF
    )
    qD = pin.integrate(robot.model, robot.q_ref, np.full(robot.nv, 0.05))
    vD, aD = np.linspace(-0.2, 0.2, robot.nv), np.linspace(0.3, -0.1, robot.nv)
    motion = mf.JointFunction(lambda t: (qD, vD, aD), robot.nq, robot.nv)
    ref: mf.ForceReference = (
        mf.ConstraintForce(_magnitudes(constraint))
        if force == "ConstraintForce"
        else mf.WrenchFunction(_wrench_fn)
    )
    data = robot.model.createData()
    friction = PLAIN if force == "WrenchFunction" else None
    ctrl = mf.MotionForceController(
        robot, constraint, motion, ref, gains, compiled=False, friction=friction
    )
    worst = 0.0
    for i, (t, q, v, w, Z) in enumerate(_states(robot, seed, n)):
        ctrl.reset()
        ctrl.integral_state = Z
        tau = ctrl.compute(t, q, v, w)
        out = ctrl.last_output
        assert ctrl.last_output is out  # a read, not an evaluation
        part = out.manifold.partition  # type: ignore[union-attr]
        expect = _reference(robot, constraint, gains, part, t, q, v, (qD, vD, aD), w, Z, force,
                            data)  # fmt: skip
        scale = float(np.max(np.abs(expect)))
        worst = max(worst, float(np.max(np.abs(tau - expect))) / scale)
        if i % 20:
            continue
        ev = ctrl.evaluate(t, q, v, Z)
        assert float(np.max(np.abs(ev.tau_free + ev.wrench_gain @ w - tau))) <= 1e-10 * scale
    assert worst <= 1e-10, worst


CASES: list[tuple[str, str]] = [
    (name, force)
    for name in (
        "Plane",
        "Sphere",
        "Cylinder",
        "AxisAlignment",
        "FixedOrientation",
        "FlatFaceOnPlane",
        "Stack",
        "Moving(Oscillation)",
        "Moving(Rotation)",
        "Moving(FunctionMotion)",
    )
    for force in ("ConstraintForce", "WrenchFunction")
]


@pytest.mark.filterwarnings("ignore::motionforce.ForceReferenceWarning")
@pytest.mark.parametrize(("name", "force"), CASES)
def test_lean_law_equals_eqn_24_written_out_on_the_panda(
    panda: mf.Robot, name: str, force: str
) -> None:
    seed = sum(map(ord, name + force))
    # the WrenchFunction rows re-use the constraint with fewer states (only the desired
    # wrench differs)
    n = N_STATES if force == "ConstraintForce" else N_STATES // 20
    _check_kind(panda, _constraints(panda)[name], force, seed, n)


@pytest.mark.filterwarnings("ignore::motionforce.ForceReferenceWarning")
@pytest.mark.parametrize("force", ["ConstraintForce", "WrenchFunction"])
def test_lean_law_equals_eqn_24_on_the_planar_arms_circle(planar: mf.Robot, force: str) -> None:
    _check_kind(planar, Circle(radius=1.0), force, 11, N_STATES if force == "ConstraintForce"
                else N_STATES // 20)  # fmt: skip


def _free_reference(robot: mf.Robot, gains: mf.Gains) -> Callable[..., np.ndarray]:
    def tau(t: float, q: np.ndarray, v: np.ndarray, qd: Any, Z: np.ndarray) -> np.ndarray:
        data = robot.model.createData()
        qD, vD, aD = qd
        u = aD + gains.kp * pin.difference(robot.model, q, qD) + gains.kd * (vD - v) + gains.ki * Z
        D = pin.crba(robot.model, data, q)
        return np.asarray(D @ u + pin.nonLinearEffects(robot.model, data, q, v))

    return tau


def test_free_motion_is_computed_torque(panda: mf.Robot) -> None:
    """``constraint=None``: ``tau = D u + H`` (Remark 4.1)."""
    gains = mf.Gains(kp=80.0, kd=12.0, ki=3.0)
    qD = pin.integrate(panda.model, panda.q_ref, np.full(panda.nv, 0.05))
    vD, aD = np.linspace(-0.2, 0.2, panda.nv), np.linspace(0.3, -0.1, panda.nv)
    ctrl = mf.MotionForceController(
        panda, None, mf.JointFunction(lambda t: (qD, vD, aD), panda.nq, panda.nv), None, gains,
        compiled=False,
    )  # fmt: skip
    ref = _free_reference(panda, gains)
    for t, q, v, _, Z in _states(panda, 5, 200):
        ctrl.reset()
        ctrl.integral_state = Z
        expect = ref(t, q, v, (qD, vD, aD), Z)
        got = ctrl.compute(t, q, v)
        assert float(np.max(np.abs(got - expect))) <= 1e-10 * float(np.max(np.abs(expect)))


def test_last_output_is_the_record_of_the_step(panda: mf.Robot) -> None:
    """After a compiled step, the first read of ``last_output`` builds the record; from then
    on ``compute()`` runs the Python law and ``last_output`` is that step's record (equal to
    the record of a Python-only controller's same step), read without evaluating again."""
    from motionforce._compiled import compiled_step_module

    if compiled_step_module() is None:
        pytest.skip("the compiled step is not built")
    p = panda.state_at(panda.q_ref).position
    plane = Plane(p, (0.0, 0.0, 1.0))
    q0, _ = mf.ConstraintManifold(panda, plane).project(panda.q_ref, 0.0, np.full(panda.nv, 0.1))
    make = lambda c: mf.MotionForceController(  # noqa: E731
        panda, plane, mf.FixedJoint(q0, panda.nv), mf.ConstraintForce(10.0),
        mf.Gains.from_poles([-10, -10, -10], kf=0.5), compiled=c,
    )  # fmt: skip
    fast, slow = make(None), make(False)
    assert fast.uses_compiled_step
    w = np.array([0.0, 0.0, -9.0, 0.1, 0.0, 0.0])
    for i, (t, q, v, _, _) in enumerate(_states(panda, 7, 20)):
        t = 0.01 * (i + 1)
        tau_f, tau_s = fast.compute(t, q, v, w), slow.compute(t, q, v, w)
        np.testing.assert_allclose(tau_f, tau_s, rtol=0, atol=1e-10)
        out = fast.last_output
        assert fast.last_output is out
        ref = slow.last_output  # the Python law's record of the same step
        np.testing.assert_allclose(out.tau_free, ref.tau_free, rtol=0, atol=1e-10)
        np.testing.assert_allclose(out.wrench_gain, ref.wrench_gain, rtol=0, atol=1e-12)
        np.testing.assert_allclose(out.manifold.J, ref.manifold.J, rtol=0, atol=1e-12)  # type: ignore[union-attr]


def test_the_terms_built_on_read_equal_their_definitions(panda: mf.Robot) -> None:
    """The :class:`ManifoldState` terms the lean law leaves to first read (``A2inv``,
    ``grad_g``, ``J_g``, ``gbar``, ``accel_drift``, ``Pi_f``; eqns 3.5, 3.7'', 3.9), the
    frozen drift (``surface_motion_terms=False``) and ``RobotState.mass_solve`` against their
    definitions, written out here with numpy from ``A``, ``h_t``, ``gamma``, ``G_w``, ``D``."""
    rng = np.random.default_rng(41)
    constraints = _constraints(panda)
    nv = panda.nv
    for name in ("Plane", "Stack", "Moving(Oscillation)", "Moving(Rotation)"):
        man = mf.ConstraintManifold(panda, constraints[name])
        for _ in range(5):
            q = pin.integrate(panda.model, panda.q_ref, rng.uniform(-0.1, 0.1, nv))
            v, t = rng.uniform(-0.5, 0.5, nv), float(rng.uniform(0.0, 2.0))
            st = panda.state_at(q, v)
            ms = man.evaluate(st, t)
            dep, ind = list(ms.partition.dependent), list(ms.partition.independent)
            inv = np.linalg.inv(ms.A[:, dep])
            J_g = np.zeros((nv, nv - man.m))
            J_g[ind] = np.eye(nv - man.m)
            J_g[dep] = -inv @ ms.A[:, ind]
            gbar, accel, frozen = np.zeros(nv), np.zeros(nv), np.zeros(nv)
            gbar[dep] = -inv @ ms.h_t
            accel[dep] = -inv @ ms.gamma
            frozen[dep] = -inv @ man.frozen_gamma(st, ms, t)
            Gw = ms.G_w
            Pi_f = Gw.T @ np.linalg.solve(Gw @ Gw.T, Gw)
            for got, expect in (
                (ms.A2inv, inv), (ms.grad_g, J_g[dep]), (ms.J_g, J_g), (ms.gbar, gbar),
                (ms.accel_drift, accel), (ms.Pi_f, Pi_f), (man.frozen_drift(st, ms, t), frozen),
            ):  # fmt: skip
                np.testing.assert_allclose(got, expect, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(ms.A @ ms.J_g, 0.0, atol=1e-12)  # J_g spans ker A
            if man.constraint.is_stationary:
                assert not np.any(ms.gbar)
            x = rng.normal(size=nv)
            np.testing.assert_allclose(
                st.mass_solve(x), np.linalg.solve(st.D, x), rtol=1e-12, atol=1e-12
            )
