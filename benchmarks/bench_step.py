"""Cost of one controller step, next to the Pinocchio floor measured in the same run.

Prints a table: microseconds per ``MotionForceController.compute()`` call for the paper's
planar arm on its circle, the UR5 and the Panda on a plane (compiled step, and the Python
step for comparison; the Panda also with a task-space reference), and the floor: the
Pinocchio calls any computed-torque controller needs (crba + nonLinearEffects + forward
kinematics + frame Jacobian + classical drift), timed the same way. Ratios are measured in
this one run, so they do not depend on the machine's speed that day.

The user-surface rows put a sine floor ``z = z0 + a sin(k x)`` (``a = 2`` cm, ``k = 15``
rad/m, through the hand) under the UR5 and the Panda, written as a
:class:`~motionforce.constraints.SymbolicConstraint` (exact derivatives, CasADi) and as a
:class:`~motionforce.constraints.FunctionConstraint` without derivatives (finite
differences; also with ``stencil=5``, the scheme before issue 11). A second table times
the constraint's ``evaluate()`` alone, the part of ``compute()`` a compiled law would still
call back into Python for.

The law table (issue 11) times ``compute()``, compiled and with ``compiled=False``, for every
built-in constraint kind (Plane, Sphere, Cylinder, Circle on the planar arm,
AxisAlignment, FixedOrientation, FlatFaceOnPlane, Stack, Moving with each motion) on the
UR5 and the Panda, with a :class:`~motionforce.references.ConstraintForce` and with a
:class:`~motionforce.references.WrenchFunction`, each next to the floor timed just before
it. The bound table times :class:`InlineSphereLaw`, the Panda-on-a-sphere law written
out as the fewest numpy calls, and :class:`ScalarSphereLaw`, the same law with its small
vectors in Python floats, and the scalar law with the package's state contract (its own
read-only copies of the state, the manifold's conditioning and record; column
"+contract"), all three checked against ``compute()`` to round-off in the same run (column
"agree"), next to the package's Python law: what a case-specific Python law reaches; the
parts table times the package law's public parts alone (robot state, the sphere's terms
as floats, the manifold's one-equation evaluation, and its array evaluation) next to the
whole call. The
tail table gives p50 / p99 / p99.9 of single ``compute()`` calls over ``--calls`` calls
(default 100k), compiled and Python.

The machine is shared: every figure is the best of ``--repeat`` batches of ``--number``
calls (the floor too, their batches interleaved) in the thread's CPU time, and the tail
table is the wall-clock distribution of single calls, which a busy machine stretches: its
last column is the floor's own p99 / p50, timed call by call in the same loop, the
machine's share of the tail.

Run: ``python benchmarks/bench_step.py [--repeat N] [--number N] [--calls N] [--quick]``.
"""

from __future__ import annotations

import argparse
import math
import time
import timeit
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

import motionforce as mf
from motionforce.constraints import (
    AxisAlignment,
    Circle,
    Constraint,
    Cylinder,
    FixedOrientation,
    FlatFaceOnPlane,
    FunctionConstraint,
    FunctionMotion,
    Moving,
    Oscillation,
    Plane,
    Rotation,
    Sphere,
    Stack,
)
from motionforce.partition import ManifoldRow
from motionforce.paths import circle_on_plane

PANDA_LOCK = ["panda_finger_joint1", "panda_finger_joint2"]
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass
class Case:
    name: str
    robot: mf.Robot
    controller: mf.MotionForceController
    q: np.ndarray
    v: np.ndarray
    wrench: np.ndarray


def _plane_case(
    name: str, robot: mf.Robot, *, compiled: bool | None = None, task: bool = False
) -> Case:
    state = robot.state_at(robot.q_ref)
    p = state.position.copy()
    plane = Plane(point=p, normal=(0.0, 0.0, 1.0))
    man = mf.ConstraintManifold(robot, plane)
    q0, v0 = man.project(robot.q_ref, 0.0, np.full(robot.nv, 0.1))
    motion: mf.MotionReference = mf.FixedJoint(q0, robot.nv)
    if task:  # a 0.1 m circle on the plane, tool axis along the normal, 4 s
        path = circle_on_plane(p - np.array([0.1, 0.0, 0.0]), (0.0, 0.0, 1.0), 0.1)
        motion = mf.TaskReference(robot, plane, path, 4.0, q_start=q0)
    ctrl = mf.MotionForceController(
        robot,
        plane,
        motion,
        mf.ConstraintForce(10.0),
        mf.Gains.from_poles([-10, -10, -10], kf=0.5),
        compiled=compiled,
    )
    return Case(name, robot, ctrl, q0, v0, np.array([0, 0, -10.0, 0, 0, 0]))


def _planar_case() -> Case:
    robot = mf.Robot.from_urdf(
        str(mf.__path__[0]) + "/data/planar_2dof.urdf", "ee", workspace="xy", gravity=(0, -9.81, 0)
    )
    circle = Circle(radius=1.0)
    q0, v0 = mf.ConstraintManifold(robot, circle).project([1.0, -2.0], 0.0, [0.3, 0.0])
    ctrl = mf.MotionForceController(
        robot,
        circle,
        mf.FixedJoint(q0, robot.nv),
        mf.WrenchFunction(lambda M, t: 5.0 * M.translation[:2]),
        mf.Gains.from_poles([-5, -5, -5], kf=0.5),
    )
    return Case("planar 2-DOF on circle", robot, ctrl, q0, v0, np.array([5.0, 0.0]))


FLOOR_A, FLOOR_K = 0.02, 15.0


def _sine_floor(robot: mf.Robot, kind: str) -> Constraint:
    """The floor ``z = z0 + a sin(k x)`` through the hand at ``q_ref``, as ``kind``."""
    p = robot.state_at(robot.q_ref).position
    z0 = float(p[2] - FLOOR_A * math.sin(FLOOR_K * p[0]))
    if kind == "symbolic":
        import casadi as ca

        from motionforce.constraints import SymbolicConstraint

        return SymbolicConstraint(
            lambda p, R, t: p[2] - z0 - FLOOR_A * ca.sin(FLOOR_K * p[0]), name="sine_floor"
        )

    def h(M: pin.SE3, t: float) -> np.ndarray:
        return np.array([M.translation[2] - z0 - FLOOR_A * math.sin(FLOOR_K * M.translation[0])])

    return FunctionConstraint(h, 1, stationary=True, stencil=5 if kind == "fd5" else 3)


def _user_surface_case(name: str, robot: mf.Robot, surface: Constraint) -> Case:
    man = mf.ConstraintManifold(robot, surface)
    q0, v0 = man.project(robot.q_ref, 0.0, np.full(robot.nv, 0.1))
    ctrl = mf.MotionForceController(
        robot,
        surface,
        mf.FixedJoint(q0, robot.nv),
        mf.ConstraintForce(10.0),
        mf.Gains.from_poles([-10, -10, -10], kf=0.5),
    )
    return Case(name, robot, ctrl, q0, v0, np.array([0, 0, -10.0, 0, 0, 0]))


def _start(robot: mf.Robot) -> np.ndarray:
    """A bent configuration (the UR5's and the planar arm's ``q_ref`` are stretched out)."""
    if robot.nv == 2:
        return np.array([1.0, -2.0])
    if robot.nv == 6:
        return np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
    return np.array(robot.q_ref, dtype=float)


def _kinds(robot: mf.Robot) -> list[tuple[str, Constraint]]:
    """Every built-in constraint kind, placed through the hand at :func:`_start`."""
    M = robot.state_at(_start(robot)).placement
    p, R = M.translation.copy(), M.rotation.copy()
    n = R[:, 2]
    plane = Plane(p, (0.0, 0.0, 1.0))

    def lift(t: float) -> pin.SE3:
        return pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.01 * math.sin(2.0 * t)]))

    return [
        ("Plane", plane),
        ("Sphere", Sphere(p - 0.3 * n, 0.3)),
        ("Cylinder", Cylinder(p - np.array([0.0, 0.25, 0.0]), (1.0, 0.0, 0.0), 0.25)),
        ("AxisAlignment (m=2)", AxisAlignment((0.0, 0.0, 1.0), n)),
        ("FixedOrientation (m=3)", FixedOrientation(R)),
        ("FlatFaceOnPlane (m=3)", FlatFaceOnPlane(p, -n)),
        ("Stack(2 planes)", Stack(plane, Plane(p, (0.0, 1.0, 0.0)))),
        ("Moving(Plane, Oscillation)", Moving(plane, Oscillation((0, 0, 1), 0.02, 3.0))),
        ("Moving(Sphere, Rotation)", Moving(Sphere(p - 0.3 * n, 0.3), Rotation((0, 0, 1), p, 0.5))),
        ("Moving(Plane, FunctionMotion)", Moving(plane, FunctionMotion(lift))),
    ]


def _kind_case(
    name: str,
    robot: mf.Robot,
    c: Constraint,
    force: str,
    compiled: bool,
    friction: str | None = "measured",
    partition: list[int] | None = None,
) -> Case:
    q0, v0 = mf.ConstraintManifold(robot, c).project(_start(robot), 0.0, np.full(robot.nv, 0.1))
    f = [10.0 if u else 0.0 for u in c.unilateral]
    k = robot.workspace_dim
    push = -10.0 * np.eye(k)[2 if k == 6 else 1]  # a constant wrench (the package's cost)
    ref: mf.ForceReference = (
        mf.ConstraintForce(f)
        if force == "ConstraintForce"
        else mf.WrenchFunction(lambda M, t: push)
    )
    ctrl = mf.MotionForceController(
        robot, c, mf.FixedJoint(q0, robot.nv), ref,
        mf.Gains.from_poles([-10, -10, -10], kf=0.5), compiled=compiled, friction=friction,
        partition=partition,
    )  # fmt: skip
    w = np.zeros(k)
    w[2 if k == 6 else 1] = -10.0
    return Case(name, robot, ctrl, q0, v0, w)


def _floor_terms(
    model: pin.Model, data: pin.Data, fid: int, q: np.ndarray, v: np.ndarray, zero: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, pin.Motion]:
    """The floor's Pinocchio calls for the inline laws: ``D``, ``H``, ``J6`` and the frame's
    classical acceleration (``LOCAL_WORLD_ALIGNED``)."""
    D = pin.crba(model, data, q)
    H = pin.nonLinearEffects(model, data, q, v)
    pin.forwardKinematics(model, data, q, v, zero)
    pin.computeJointJacobians(model, data)
    pin.updateFramePlacement(model, data, fid)
    J6 = pin.getFrameJacobian(model, data, fid, _LWA)
    return D, H, J6, pin.getFrameClassicalAcceleration(model, data, fid, _LWA)


class InlineSphereLaw:
    """The torque of ``compute()`` for :func:`_kind_case`'s Panda on a sphere, written out as
    the fewest numpy calls this author found: the bound of a numpy Python law.

    The case: ``Sphere`` (outside), ``ConstraintForce`` without a ramp, a scalar ``K_F``,
    ``K_FI = 0``, the dependent joint fixed by hand (``partition=``), and the default
    ``MeasuredFriction()`` (``"contact"``, contact point at the frame origin, 10 Hz) or
    ``friction=None``. It keeps what the torque needs and the package's run-time checks
    that are one test each (input finiteness, singular partition, a finite torque), and
    leaves out everything else the package does per step: the read-only copies of the state,
    per-object validation, the lazily built records (``last_output``) and the partition's
    re-choice. :func:`check_inline_law` holds it to ``compute()``; the "Python-law bound"
    table times it next to the floor and the package.
    """

    def __init__(self, case: Case, sphere: Sphere, force: float, friction: bool) -> None:
        ctrl, robot = case.controller, case.robot
        self.model, self.fid = robot.model, robot.ee_frame_id
        self.data = self.model.createData()
        self.oMf = self.data.oMf[self.fid]
        self.zero = np.zeros(robot.nv)
        if sphere.side != "outside":
            raise ValueError("the inline laws hold a sphere's outside")
        self.center, self.radius = sphere.center, sphere.radius
        self.force = force
        self.qD = np.array(ctrl.motion.sample(0.0).q)
        self.vD, self.aD = np.zeros(robot.nv), np.zeros(robot.nv)
        dep = ctrl.manifold.partition.dependent
        self.dep = int(dep[0])
        mask = np.ones(robot.nv)
        mask[self.dep] = 0.0
        gains = ctrl.gains
        self.K = np.hstack(
            [np.diag(mask * g) for g in (1.0, gains.kp[0], gains.kd[0], gains.ki[0])]
        )
        self.mask, self.kf = mask, float(gains.kf[0])
        self.rate = 2.0 * math.pi * 10.0 if friction else None  # MeasuredFriction's 10 Hz
        self.reset()

    def reset(self) -> None:
        nv = self.model.nv
        self.Z, self.W = np.zeros(nv), np.zeros(6)
        self.last: tuple[float, np.ndarray, np.ndarray] | None = None
        self.y: float | None = None
        self.t_y = 0.0

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
        model, data, fid = self.model, self.data, self.fid
        if not (
            type(q) is np.ndarray and q.shape == (7,) and v.shape == (7,) and w.shape == (6,)
            and math.isfinite(sum(q.tolist()) + sum(v.tolist()) + sum(w.tolist()))
        ):  # fmt: skip
            raise ValueError("bad input")
        Z, W = self.Z, self.W
        if self.last is not None:
            t0, rate, ferr = self.last
            Z = Z + (t - t0) * rate
            W = W + (t - t0) * ferr
        D, H, J6, acc = _floor_terms(model, data, fid, q, v, self.zero)
        drift6 = acc.vector
        vx, vy, vz = J6[:3].dot(v).tolist()  # the linear twist
        err = pin.difference(model, q, self.qD)
        err_dot = self.vD - v
        # the sphere's terms: G = [u', 0], drift (|pdot|^2 - (u.pdot)^2) / |d|
        dx, dy, dz = (self.oMf.translation - self.center).tolist()
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        u = np.array([dx / dist, dy / dist, dz / dist])
        uv = (dx * vx + dy * vy + dz * vz) / dist
        gamma = float(u.dot(drift6[:3])) + (vx * vx + vy * vy + vz * vz - uv * uv) / dist
        a0 = u.dot(J6[:3])  # A = G J6
        a = float(a0[self.dep])
        if not math.sqrt(float(np.vdot(J6, J6))) / abs(a) <= 1e10:  # |G| |J6| |A2^-1|
            raise ValueError("singular partition")
        U = self.K.dot(np.concatenate((self.aD, err, err_dot, Z)))
        E = self.mask * err
        U[self.dep] = -(float(a0.dot(U)) + gamma) / a
        E[self.dep] = -float(a0.dot(E)) / a
        g = np.concatenate((u, self.zero[:3]))  # G_w, |g| = 1: Pi_f x = g (g.x)
        w_des = -self.force * g
        sw = float(g.dot(w))
        ferr = w_des + (-sw) * g
        y = (1.0 + self.kf) * w_des - (self.kf * sw) * g
        tau = D.dot(U)
        tau += H
        if self.rate is not None:  # MeasuredFriction: omega_f = Pi_m [f_m; 0], lambda, y_k
            pin.cholesky.decompose(model, data)
            b = pin.cholesky.solve(model, data, a0)
            x = w - sw * g
            x[3:] = 0.0
            Sw = x - float(g.dot(x)) * g
            y += Sw
            lam = float(J6.dot(b).dot(Sw)) / float(a0.dot(b))
            alpha = 1.0
            if self.y is not None:
                alpha = 1.0 - math.exp(-self.rate * max(t - self.t_y, 0.0))
                tau += ((1.0 - alpha) * (self.y - lam)) * a0
            self.y = lam if self.y is None else self.y + alpha * (lam - self.y)
            self.t_y = t
        tau += J6.T.dot(y)
        if not math.isfinite(sum(tau.tolist())):
            raise ValueError("non-finite torque")
        self.Z, self.W, self.last = Z, W, (t, E, ferr)
        return tau


class ScalarSphereLaw(InlineSphereLaw):
    """:class:`InlineSphereLaw` with every 3-, 6- and 7-vector operation in Python floats:
    numpy only for the products with ``D`` and ``J6`` and Pinocchio's Cholesky solve.

    On this machine a numpy call on a small array costs 1-2 us and a float operation about
    40 ns, so the motion law (7 entries), the sphere's terms, the force loop and the
    friction compensation (3 nonzero entries each) cost less as floats. Same case, same
    checks, same integral and filter states (the joint integral is a list of floats);
    :func:`check_inline_law` holds it to ``compute()``.

    With ``contract``, it also does what the package's state and manifold guarantee and
    no more: :meth:`~motionforce.RobotState.update`'s own copies of ``q`` and ``v``, its
    6-vector twist and drift, all seven arrays read-only, and the manifold's conditioning
    ``|A| / |A_d|`` with its :class:`~motionforce.partition.ManifoldRow` record. That is the
    bound of a Python law that keeps the package's state contract (and none of its
    options, records of the law or transactional state).
    """

    def __init__(
        self, case: Case, sphere: Sphere, force: float, friction: bool, contract: bool = False
    ) -> None:
        super().__init__(case, sphere, force, friction)
        gains = case.controller.gains
        self.kp, self.kd, self.ki = float(gains.kp[0]), float(gains.kd[0]), float(gains.ki[0])
        self.cx, self.cy, self.cz = self.center.tolist()
        if np.any(self.vD) or np.any(self.aD):
            raise ValueError("ScalarSphereLaw holds a fixed joint reference")
        self.contract = contract
        man = case.controller.manifold
        assert man is not None and man.partition is not None
        self.part, self.layout = man.partition, man.layout(man.partition)
        self.row: ManifoldRow | None = None

    def reset(self) -> None:
        super().reset()
        self.Zs: list[float] = [0.0] * self.model.nv
        self.rate_s: tuple[float, list[float]] | None = None

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
        model, data, fid = self.model, self.data, self.fid
        if not (type(q) is np.ndarray and q.shape == (7,) and v.shape == (7,) and w.shape == (6,)):
            raise ValueError("bad input")
        vl, wl = v.tolist(), w.tolist()
        if not math.isfinite(sum(q.tolist()) + sum(vl) + sum(wl)):
            raise ValueError("bad input")
        contract = self.contract
        if contract:  # the state's own copies
            q, v = q.copy(), v.copy()
        Z = self.Zs
        if self.rate_s is not None:
            t0, rate = self.rate_s
            dt = t - t0
            Z = [z + dt * r for z, r in zip(Z, rate, strict=True)]
        D, H, J6, acc = _floor_terms(model, data, fid, q, v, self.zero)
        J3 = J6[:3]
        if contract:  # RobotState.update's 6-vector drift and twist, all seven read-only
            drift6, twist6 = acc.vector, J6.dot(v)
            for arr in (q, v, D, H, J6, drift6, twist6):
                arr.setflags(write=False)
            ax, ay, az = drift6[:3].tolist()
            vx, vy, vz = twist6[:3].tolist()
        else:
            ax, ay, az = acc.linear.tolist()
            vx, vy, vz = J3.dot(v).tolist()  # the linear twist
        err = pin.difference(model, q, self.qD).tolist()
        px, py, pz = self.oMf.translation.tolist()
        dx, dy, dz = px - self.cx, py - self.cy, pz - self.cz
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        ux, uy, uz = dx / dist, dy / dist, dz / dist
        uv = ux * vx + uy * vy + uz * vz
        gamma = ux * ax + uy * ay + uz * az + (vx * vx + vy * vy + vz * vz - uv * uv) / dist
        a0 = np.array((ux, uy, uz)).dot(J3)  # A = G J6 = u' J3
        al = a0.tolist()
        dep = self.dep
        a = al[dep]
        if not math.sqrt(float(np.vdot(J6, J6))) / abs(a) <= 1e10:
            raise ValueError("singular partition")
        if contract:  # the manifold's conditioning and its record of the step
            cond = math.sqrt(float(a0.dot(a0))) / abs(a)
            G = np.array((ux, uy, uz, 0.0, 0.0, 0.0))  # the case's sphere is "outside"
            self.row = ManifoldRow(
                t, dist - self.radius, G, G, 0.0, a0, gamma, 1.0, self.part, cond, False,
                self.layout, J6,
            )  # fmt: skip
        kp, kd, ki = self.kp, self.kd, self.ki
        U = [kp * e - kd * x + ki * z for e, x, z in zip(err, vl, Z, strict=True)]
        E = list(err)
        U[dep] = E[dep] = 0.0
        U[dep] = -(sum([p * x for p, x in zip(al, U, strict=True)]) + gamma) / a
        E[dep] = -sum([p * x for p, x in zip(al, E, strict=True)]) / a
        kf = self.kf
        sw = ux * wl[0] + uy * wl[1] + uz * wl[2]  # g' w, g = [u; 0]
        c = -(1.0 + kf) * self.force - kf * sw  # the force loop's wrench: c g
        tau = D.dot(np.array(U))
        tau += H
        if self.rate is not None:  # MeasuredFriction: omega_f = Pi_m [f_m; 0], lambda, y_k
            pin.cholesky.decompose(model, data)
            b = pin.cholesky.solve(model, data, a0)
            fx, fy, fz = wl[0] - sw * ux, wl[1] - sw * uy, wl[2] - sw * uz
            gx = ux * fx + uy * fy + uz * fz
            fx, fy, fz = fx - gx * ux, fy - gx * uy, fz - gx * uz  # omega_f, linear part
            jx, jy, jz = J3.dot(b).tolist()
            lam = (jx * fx + jy * fy + jz * fz) / float(a0.dot(b))
            if self.y is None:
                self.y = lam
            else:  # (1 - alpha)(y - lambda) a0, with a0 = J3' u
                alpha = 1.0 - math.exp(-self.rate * max(t - self.t_y, 0.0))
                c += (1.0 - alpha) * (self.y - lam)
                self.y += alpha * (lam - self.y)
            self.t_y = t
            tau += J3.T.dot(np.array((c * ux + fx, c * uy + fy, c * uz + fz)))
        else:
            tau += J3.T.dot(np.array((c * ux, c * uy, c * uz)))
        if not math.isfinite(sum(tau.tolist())):
            raise ValueError("non-finite torque")
        self.Zs, self.rate_s = Z, (t, E)
        return tau


def inline_pair(
    panda: mf.Robot, friction: bool, scalar: bool = False, contract: bool = False
) -> tuple[Case, InlineSphereLaw]:
    """The Panda on a sphere with ``compiled=False`` and its :class:`InlineSphereLaw` (its
    :class:`ScalarSphereLaw` with ``scalar``, with the state contract with ``contract``)."""
    sphere = dict(_kinds(panda))["Sphere"]
    assert isinstance(sphere, Sphere)
    first = _kind_case("Sphere", panda, sphere, "ConstraintForce", False)
    first.controller.compute(0.0, first.q, first.v, first.wrench)
    man = first.controller.manifold
    assert man is not None and man.partition is not None
    dep = man.partition.dependent  # the partition QR chose at the start, fixed
    case = _kind_case(
        "Sphere", panda, sphere, "ConstraintForce", False,
        "measured" if friction else None, partition=[int(i) for i in dep],
    )  # fmt: skip
    if scalar:
        return case, ScalarSphereLaw(case, sphere, 10.0, friction, contract)
    if contract:
        raise ValueError("the state contract is an option of the scalar law")
    return case, InlineSphereLaw(case, sphere, 10.0, friction)


def check_inline_law(case: Case, law: InlineSphereLaw, steps: int, seed: int = 0) -> float:
    """The largest ``|tau_inline - tau| / |tau|`` over ``steps`` calls at 1 ms, on seeded
    states near the case's start (both start from a reset)."""
    rng = np.random.default_rng(seed)
    case.controller.reset()
    law.reset()
    worst = 0.0
    for i in range(steps):
        t = 1e-3 * (i + 1)
        q = case.q + rng.normal(scale=0.02, size=case.q.size)
        v = case.v + rng.normal(scale=0.2, size=case.v.size)
        w = case.wrench + rng.normal(scale=1.0, size=case.wrench.size)
        tau = case.controller.compute(t, q, v, w)
        worst = max(worst, float(np.linalg.norm(law(t, q, v, w) - tau) / np.linalg.norm(tau)))
    return worst


def _bound_table(panda: mf.Robot, repeat: int, number: int) -> None:
    """The inline laws (numpy style, scalar style, scalar with the state contract) next to
    the floor and the package's Python law, interleaved; ``agree``: the largest relative
    torque difference of the three to ``compute()`` over 200 steps."""
    print(f"\n{'Python-law bound, Panda sphere':<24}{'floor [us]':>11}{'numpy':>8}{'ratio':>7}"
          f"{'scalar':>8}{'ratio':>7}{'+contract':>10}{'ratio':>7}{'package':>9}{'ratio':>7}"
          f"{'agree':>10}")  # fmt: skip
    for friction in (True, False):
        case, law = inline_pair(panda, friction)
        scalar = inline_pair(panda, friction, scalar=True)[1]
        contract = inline_pair(panda, friction, scalar=True, contract=True)[1]
        agree = max(check_inline_law(case, x, 200) for x in (law, scalar, contract))
        for x in (law, scalar, contract):
            x.reset()
        case.controller.reset()
        floor, cost, cost_s, cost_c, pkg = _interleaved(
            [_floor(case.robot, case.q, case.v), _law_stepper(case, law),
             _law_stepper(case, scalar), _law_stepper(case, contract), _stepper(case)],
            repeat, number,
        )  # fmt: skip
        label = "MeasuredFriction()" if friction else "friction=None"
        print(f"{label:<24}{floor:>11.2f}{cost:>8.1f}{cost / floor:>7.1f}{cost_s:>8.1f}"
              f"{cost_s / floor:>7.1f}{cost_c:>10.1f}{cost_c / floor:>7.1f}{pkg:>9.1f}"
              f"{pkg / floor:>7.1f}{agree:>10.1e}")  # fmt: skip


def parts_table(panda: mf.Robot, repeat: int, number: int) -> None:
    """The package's Python law for the Panda on a sphere, and its public parts timed alone
    at the same state: the robot state's update, the sphere's terms as floats and the
    manifold's one-equation evaluation (which includes them; what the law's float form
    reads), and the array evaluation for comparison. The rest of ``compute()`` is the law
    (the motion law, the force loop, the friction compensation) and its bookkeeping. Parts
    timed alone run with warm caches, so they add up to less than the whole call."""
    case, _ = inline_pair(panda, True)
    ctrl = case.controller
    ctrl.compute(1e-3, case.q, case.v, case.wrench)
    state, man = ctrl.state, ctrl.manifold
    assert man is not None
    surface = man.constraint
    assert isinstance(surface, Sphere)
    twist = state.twist6.tolist()
    parts: dict[str, Callable[[], object]] = {
        "floor": _floor(panda, case.q, case.v),
        "compute(), compiled=False": _stepper(case),
        "RobotState.update": lambda: state.update(case.q, case.v),
        "Sphere.row_terms": lambda: surface.row_terms(state.placement, 0.0, twist),
        "ConstraintManifold.evaluate_row": lambda: man.evaluate_row(state, 0.0),
        "ConstraintManifold.evaluate": lambda: man.evaluate(state, 0.0, commit=False),
    }
    times = _interleaved(list(parts.values()), repeat, number)
    print(f"\n{'Python law, Panda sphere, parts':<34}{'[us]':>8}{'ratio':>7}")
    for label, us in zip(parts, times, strict=True):
        print(f"{label:<34}{us:>8.1f}{us / times[0]:>7.1f}")


def _law_stepper(c: Case, law: InlineSphereLaw) -> Callable[[], None]:
    clock = [0.0]

    def step() -> None:
        clock[0] += 1e-3
        law(clock[0], c.q, c.v, c.wrench)

    return step


def _law_table(cases: list[tuple[str, Case, Case]], repeat: int, number: int) -> None:
    print(f"\n{'compute(), every kind':<30}{'robot':<7}{'force':<16}{'floor [us]':>11}"
          f"{'compiled':>10}{'ratio':>7}{'Python':>9}{'ratio':>7}  constraint terms")  # fmt: skip
    for force_name, fast, slow in cases:
        floor, cost, cost_py = _interleaved(
            [_floor(fast.robot, fast.q, fast.v), _stepper(fast), _stepper(slow)], repeat, number
        )
        assert fast.controller.compiled_steps > 0, fast.name  # the kernel took the steps
        terms = fast.controller.compiled_kernel.terms  # compiled, finite differences, callback
        print(f"{fast.name:<30}{fast.robot.name[:6]:<7}{force_name:<16}{floor:>11.2f}"
              f"{cost:>10.1f}{cost / floor:>7.1f}{cost_py:>9.1f}{cost_py / floor:>7.1f}"
              f"  {terms}")  # fmt: skip


def _stepper(c: Case) -> Callable[[], None]:
    clock = [0.0]

    def step() -> None:
        clock[0] += 1e-3
        c.controller.compute(clock[0], c.q, c.v, c.wrench)

    return step


def _tail(c: Case, calls: int) -> tuple[float, float, float, float, float]:
    """p50, p99, p99.9 of single compute() calls (us), the floor's p50 (us) and its p99 /
    p50 (the machine's own tail: the floor is the same Pinocchio calls every time)."""
    step = _stepper(c)
    floor = _floor(c.robot, c.q, c.v)
    clock = time.perf_counter_ns
    for _ in range(1000):
        step()
    cost = np.empty(calls)
    base = np.empty(calls)
    for i in range(calls):
        t0 = clock()
        step()
        t1 = clock()
        floor()
        t2 = clock()
        cost[i], base[i] = t1 - t0, t2 - t1
    p50, p99, p999 = np.percentile(cost, [50.0, 99.0, 99.9]) * 1e-3
    f50, f99 = np.percentile(base, [50.0, 99.0]) * 1e-3
    return float(p50), float(p99), float(p999), float(f50), float(f99 / f50)


def _floor(robot: mf.Robot, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
    model = robot.model
    data = model.createData()
    fid = robot.ee_frame_id
    zero = np.zeros(robot.nv)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def run() -> None:
        pin.crba(model, data, q)
        pin.nonLinearEffects(model, data, q, v)
        pin.forwardKinematics(model, data, q, v, zero)
        pin.computeJointJacobians(model, data)
        pin.updateFramePlacement(model, data, fid)
        pin.getFrameJacobian(model, data, fid, lwa)
        pin.getFrameClassicalAcceleration(model, data, fid, lwa)

    return run


def _time(fn: Callable[[], object], repeat: int, number: int) -> float:
    """Best of ``repeat`` batches, us per call, in the thread's CPU time (a shared machine's
    other processes do not count; they still slow the caches)."""
    timer = time.thread_time
    return min(timeit.repeat(fn, number=number, repeat=repeat, timer=timer)) / number * 1e6


def _interleaved(fns: list[Callable[[], object]], repeat: int, number: int) -> list[float]:
    """:func:`_time` of each of ``fns``, their batches interleaved (floor, case, floor, ...),
    so that a slow spell of the shared machine hits them alike."""
    timer = time.thread_time
    best = [math.inf] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            best[i] = min(best[i], timeit.timeit(fn, number=number, timer=timer))
    return [b / number * 1e6 for b in best]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="timing repeats (best is kept)")
    parser.add_argument("--number", type=int, default=2000, help="calls per repeat")
    parser.add_argument("--calls", type=int, default=100_000, help="calls of the tail table")
    parser.add_argument("--quick", action="store_true", help="the Python-law and tail tables only")
    parser.add_argument(
        "--friction",
        choices=("measured", "none"),
        default="measured",
        help="the Python-law rows' friction option: the default measured compensation, or None",
    )
    args = parser.parse_args(argv)
    friction = None if args.friction == "none" else "measured"
    # the WrenchFunction rows push along a fixed axis on purpose (the projection's cost)
    warnings.simplefilter("ignore", mf.ForceReferenceWarning)
    ur5 = mf.Robot.from_example("ur5", "tool0")
    panda = mf.Robot.from_example("panda", "panda_hand", locked_joints=PANDA_LOCK)
    planar = _planar_case().robot
    law_cases: list[tuple[str, Case, Case]] = []
    for force in ("ConstraintForce", "WrenchFunction"):
        for robot in (panda, ur5):
            for name, surface in _kinds(robot):
                law_cases.append((force, *(_kind_case(name, robot, surface, force, c, friction)
                                           for c in (True, False))))  # fmt: skip
        law_cases.append((force, *(_kind_case("Circle (planar 2-DOF)", planar,
                                              Circle(radius=1.0), force, c, friction)
                                   for c in (True, False))))  # fmt: skip
    _law_table(law_cases, args.repeat, args.number)
    _bound_table(panda, args.repeat, args.number)
    parts_table(panda, args.repeat, args.number)
    sphere = dict(_kinds(panda))["Sphere"]
    tails = [
        ("Panda on plane, compiled", _plane_case("Panda on plane", panda)),
        ("Panda on sphere, compiled", _kind_case("Sphere", panda, sphere, "ConstraintForce", True)),
        ("Panda on sphere, Python", _kind_case("Sphere", panda, sphere, "ConstraintForce", False)),
        ("Panda on plane, Python", _plane_case("Panda on plane", panda, compiled=False)),
    ]
    print(f"\n{'single compute() calls':<30}{'calls':>8}{'p50 [us]':>10}{'p99':>9}{'p99.9':>9}"
          f"{'p99/p50':>9}{'floor p50':>11}{'floor p99/p50':>15}")  # fmt: skip
    for label, tail_case in tails:
        p50, p99, p999, fl, fl_tail = _tail(tail_case, args.calls)
        print(f"{label:<30}{args.calls:>8}{p50:>10.1f}{p99:>9.1f}{p999:>9.1f}{p99 / p50:>9.2f}"
              f"{fl:>11.2f}{fl_tail:>15.2f}")  # fmt: skip
    if args.quick:
        return 0
    print()
    cases = [
        _planar_case(),
        _plane_case("UR5 on plane", ur5),
        _plane_case("Panda on plane", panda),
        _plane_case("Panda, task-space circle", panda, task=True),
        _plane_case("UR5 on plane, Python step", ur5, compiled=False),
        _plane_case("Panda on plane, Python step", panda, compiled=False),
    ]
    surfaces: list[tuple[str, mf.Robot, Constraint]] = []
    for label, robot in (("UR5", ur5), ("Panda", panda)):
        kinds = [("fd", "FD FunctionConstraint"), ("fd5", "FD, stencil=5")]
        try:
            import casadi  # noqa: F401
        except ImportError:
            print("(casadi is not installed: no SymbolicConstraint rows)")
        else:
            kinds.insert(0, ("symbolic", "SymbolicConstraint"))
        for kind, text in kinds:
            surfaces.append((f"{label}, {text}", robot, _sine_floor(robot, kind)))
    cases += [_user_surface_case(n, r, c) for n, r, c in surfaces]
    print(f"{'case':<30}{'floor [us]':>12}{'compute() [us]':>16}{'ratio':>8}  step")
    for c in cases:
        floor, cost = _interleaved(
            [_floor(c.robot, c.q, c.v), _stepper(c)], args.repeat, args.number
        )
        kind = "compiled" if c.controller.uses_compiled_step else "Python"
        print(f"{c.name:<30}{floor:>12.1f}{cost:>16.1f}{cost / floor:>8.1f}  {kind}")
    print(f"\n{'sine floor terms alone':<30}{'floor [us]':>12}{'evaluate() [us]':>16}{'ratio':>8}")
    for name, robot, surface in surfaces:
        state = robot.state_at(robot.q_ref)
        M = pin.SE3(state.placement)
        nu = np.array([0.1, -0.2, 0.05, 0.3, 0.1, -0.2])
        floor = _time(_floor(robot, robot.q_ref, np.full(robot.nv, 0.1)), args.repeat, args.number)

        def terms(surface: Constraint = surface, M: pin.SE3 = M, nu: np.ndarray = nu) -> None:
            surface.evaluate(M, 0.0, nu)

        cost = _time(terms, args.repeat, args.number)
        print(f"{name:<30}{floor:>12.1f}{cost:>16.1f}{cost / floor:>8.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
