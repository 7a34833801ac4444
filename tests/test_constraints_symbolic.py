"""SymbolicConstraint: a user h(p, R, t) in CasADi symbols, with exact G, h_t and drift.

The references are independent of the automatic differentiation: the built-in surfaces'
hand-derived terms (Plane, Sphere, Cylinder, Moving with Oscillation and Rotation), the
hand-derived terms of a tool-tip ellipsoid (tests/test_constraints_function.py), and
finite differences (tests/_fd.py, whose tolerances follow from its error budget).
"""

from __future__ import annotations

import math
import pickle
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
from _fd import assert_terms_match_fd, random_placement, random_twist
from test_constraints_function import AXES, TIP, ellipsoid_terms

from motionforce import (
    ConstraintForce,
    ConstraintManifold,
    Gains,
    JointFunction,
    MotionForceController,
    Robot,
    Simulator,
)
from motionforce.constraints import (
    Cylinder,
    FunctionConstraint,
    Moving,
    Oscillation,
    Plane,
    Rotation,
    Sphere,
    SymbolicConstraint,
    check_derivatives,
)
from motionforce.errors import ConstraintError, ConstraintOutputError, MissingDependencyError

ca = pytest.importorskip("casadi")

#: Exact terms against exact terms: round-off only (relative to max(1, |reference|)).
EXACT = 1e-12
TERMS = ("h", "G", "h_t", "drift")


def _dm(v) -> object:
    return ca.DM(np.asarray(v, dtype=float))


def _assert_same_terms(a, b, tol: float = EXACT) -> None:
    for name in TERMS:
        x, y = getattr(a, name), getattr(b, name)
        np.testing.assert_allclose(x, y, rtol=tol, atol=tol, err_msg=name)


def _samples(seed: int, n: int = 12):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield random_placement(rng), float(rng.uniform(0.0, 3.0)), random_twist(rng)


# ---------------------------------------------------------------- built-ins, written again
C0, N0 = np.array([0.1, -0.2, 0.3]), np.array([1.0, 2.0, 2.0]) / 3.0
AXIS = np.array([0.0, 0.6, 0.8])


def _sym_plane(p, R, t):
    return ca.dot(_dm(N0), p - _dm(C0))


def _sym_sphere_inside(p, R, t):
    return 0.7 - ca.norm_2(p - _dm(C0))


def _sym_cylinder(p, R, t):
    d = p - _dm(C0)
    e = d - ca.dot(d, _dm(AXIS)) * _dm(AXIS)
    return ca.sqrt(ca.dot(e, e)) - 0.4


BUILT_INS = {
    "plane": (_sym_plane, Plane(C0, N0)),
    "sphere inside": (_sym_sphere_inside, Sphere(C0, 0.7, side="inside")),
    "cylinder": (_sym_cylinder, Cylinder(C0, AXIS, 0.4)),
}


@pytest.mark.parametrize("kind", sorted(BUILT_INS))
def test_symbolic_built_in_surfaces_give_the_built_in_terms(kind: str) -> None:
    fn, reference = BUILT_INS[kind]
    c = SymbolicConstraint(fn)
    assert (c.dim, c.is_stationary, c.unilateral) == (1, True, (True,))
    for M, t, nu in _samples(1):
        _assert_same_terms(c.evaluate(M, t, nu), reference.evaluate(M, t, nu))


def test_oscillating_plane_with_explicit_t_matches_moving() -> None:
    a, w, phase = 0.05, 2.0, 0.3

    def h(p, R, t):  # the plane n . (p - c0 - a sin(w t + phase) n)
        return ca.dot(_dm(N0), p - _dm(C0)) - a * ca.sin(w * t + phase)

    c = SymbolicConstraint(h)
    reference = Moving(Plane(C0, N0), Oscillation(N0, a, w, phase))
    assert not c.is_stationary
    for M, t, nu in _samples(2):
        _assert_same_terms(c.evaluate(M, t, nu), reference.evaluate(M, t, nu))


def test_a_pickled_copy_keeps_the_exact_terms_and_settings() -> None:
    # what a Dask worker receives: bytes only (CasADi's serialized h; derivatives rebuilt)
    a, w = 0.05, 2.0

    def h(p, R, t):
        return ca.dot(_dm(N0), p - _dm(C0)) - a * ca.sin(w * t)

    c = pickle.loads(pickle.dumps(SymbolicConstraint(h, unilateral=False, name="floor")))
    reference = Moving(Plane(C0, N0), Oscillation(N0, a, w))
    assert (c.name, c.dim, c.unilateral, c.is_stationary) == ("floor", 1, (False,), False)
    for M, t, nu in _samples(4):
        _assert_same_terms(c.evaluate(M, t, nu), reference.evaluate(M, t, nu))


def test_sphere_carried_by_a_rotation_matches_moving() -> None:
    point, rate, r = np.array([0.2, 0.1, 0.0]), 0.9, 0.35

    def h(p, R, t):  # centre at point + Rz(rate t) (C0 - point)
        c, s = ca.cos(rate * t), ca.sin(rate * t)
        Rz = ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))
        centre = _dm(point) + Rz @ _dm(C0 - point)
        return ca.norm_2(p - centre) - r

    c = SymbolicConstraint(h)
    reference = Moving(Sphere(C0, r), Rotation((0.0, 0.0, 1.0), point, rate))
    for M, t, nu in _samples(3):
        _assert_same_terms(c.evaluate(M, t, nu), reference.evaluate(M, t, nu))


def test_tool_tip_ellipsoid_matches_its_hand_derived_terms() -> None:
    # depends on R through the tip offset: exercises G's rotation columns and the drift's
    # rotation terms ([omega]x R and [omega]x^2 R)
    c = SymbolicConstraint(lambda p, R, t: ca.norm_2((p + R @ _dm(TIP)) / _dm(AXES)) - 1.0)
    for M, t, nu in _samples(4):
        G, drift = ellipsoid_terms(M, nu)
        terms = c.evaluate(M, t, nu)
        np.testing.assert_allclose(terms.G, G, rtol=EXACT, atol=EXACT)
        np.testing.assert_allclose(terms.drift, drift, rtol=EXACT, atol=EXACT)
        np.testing.assert_array_equal(terms.h_t, [0.0])


# ---------------------------------------------------------------- a non-trivial surface
A, K, W = 0.02, 15.0, 2.0


def _travelling_floor(p, R, t):  # the custom_surface floor, travelling, tilting the tool
    return ca.vertcat(p[2] - A * ca.sin(K * p[0] - W * t), R[2, 2] + 0.9 * ca.cos(0.5 * t))


def test_travelling_floor_matches_finite_differences() -> None:
    c = SymbolicConstraint(_travelling_floor, unilateral=(True, False))
    assert (c.dim, c.is_stationary, c.unilateral) == (2, False, (True, False))
    rng = np.random.default_rng(5)
    for _ in range(6):
        assert_terms_match_fd(c, random_placement(rng), float(rng.uniform(0, 3)), random_twist(rng))


def test_check_derivatives_confirms_the_automatic_derivatives() -> None:
    c = SymbolicConstraint(_travelling_floor)
    result = check_derivatives(c, t=0.7, samples=8, seed=11)
    result.raise_if_failed()
    # tighter than check_derivatives' defaults: what the 5-point references allow
    assert result.jacobian_error < 1e-9 and result.time_derivative_error < 1e-9
    assert result.drift_error < 1e-6 and result.evaluate_error == 0.0


def test_separate_methods_match_evaluate() -> None:
    c = SymbolicConstraint(_travelling_floor)
    for M, t, nu in _samples(6, 3):
        terms = c.evaluate(M, t, nu)
        np.testing.assert_array_equal(c.value(M, t), terms.h)
        np.testing.assert_array_equal(c.jacobian(M, t), terms.G)
        np.testing.assert_array_equal(c.time_derivative(M, t), terms.h_t)
        np.testing.assert_array_equal(c.drift(M, t, nu), terms.drift)


def test_the_casadi_function_has_the_documented_layout() -> None:
    c = SymbolicConstraint(_travelling_floor)
    M, t, nu = next(_samples(9, 1))
    x = np.concatenate([M.rotation.ravel(order="F"), M.translation, [t], nu])
    out = np.asarray(c.function(x)).ravel()
    terms = c.evaluate(M, t, nu)
    expected = np.concatenate([terms.h, terms.G.ravel(), terms.h_t, terms.drift])
    np.testing.assert_array_equal(out, expected)


def test_returned_terms_are_not_overwritten_by_the_next_call() -> None:
    c = SymbolicConstraint(_travelling_floor)
    (M1, t1, nu1), (M2, t2, nu2) = list(_samples(7, 2))
    first = c.evaluate(M1, t1, nu1)
    kept = [getattr(first, n).copy() for n in TERMS]
    c.evaluate(M2, t2, nu2)
    c.value(M2, t2)
    for name, old in zip(TERMS, kept, strict=True):
        np.testing.assert_array_equal(getattr(first, name), old)


# ---------------------------------------------------------------- in the control loop
def test_symbolic_sphere_runs_the_controller_like_the_built_in_sphere() -> None:
    robot = Robot.from_urdf(
        str(__import__("motionforce").__path__[0]) + "/data/spatial_6dof.urdf", "tool"
    )
    q_c = np.array([0.0, 0.3, 1.6, 0.0, math.pi - 1.9, 0.0])
    p = robot.state_at(q_c).position
    centre, radius = p - np.array([0.0, 0.0, 0.3]), 0.3
    built_in = Sphere(centre, radius)
    symbolic = SymbolicConstraint(lambda p, R, t: ca.norm_2(p - _dm(centre)) - radius)

    def fn(t: float):
        s, c = math.sin(1.5 * t), math.cos(1.5 * t)
        return q_c + 0.05 * s, 0.075 * c * np.ones(6), -0.1125 * s * np.ones(6)

    logs = []
    for surface in (built_in, symbolic):
        ref = JointFunction(fn, 6)
        q0, v0 = ConstraintManifold(robot, surface).project(q_c + 0.02, 0.0, np.full(6, 0.05))
        gains = Gains.from_poles([[-5, -6, -7]] * 5, kf=0.5)
        ctrl = MotionForceController(robot, surface, ref, ConstraintForce(10.0), gains)
        logs.append(Simulator(ctrl, dt=1e-3).run(q0, v0, 0.2))
    a, b = logs
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-10)
    np.testing.assert_allclose(b.wrench, a.wrench, rtol=0, atol=1e-8)


# ---------------------------------------------------------------- bad input
def test_symbolic_errors_name_the_problem_and_the_fix() -> None:
    with pytest.raises(ConstraintError, match=r"h must be a callable h\(p, R, t\), got float"):
        SymbolicConstraint(0.5)  # type: ignore[arg-type]
    with pytest.raises(ConstraintError, match=r"row 0 is the constant nan.*math.sin gives nan"):
        SymbolicConstraint(lambda p, R, t: math.sin(p[0]))
    with pytest.raises(ConstraintError, match=r"failed on CasADi symbols .*CasADi operations"):
        SymbolicConstraint(lambda p, R, t: {"z": p[2]}["x"])
    a = ca.SX.sym("a")
    with pytest.raises(ConstraintError, match=r"uses the symbol\(s\) a, which are not p, R or t"):
        SymbolicConstraint(lambda p, R, t: p[2] - a)
    with pytest.raises(ConstraintError, match=r"returns 1 values but m=2"):
        SymbolicConstraint(lambda p, R, t: p[2], m=2)
    with pytest.raises(ConstraintError, match=r"scalar or a vector .*got shape \(3, 3\)"):
        SymbolicConstraint(lambda p, R, t: R)
    with pytest.raises(ConstraintError, match=r"row 1 does not depend on the pose"):
        SymbolicConstraint(lambda p, R, t: [p[2], ca.sin(t)])
    with pytest.raises(ConstraintError, match=r"unilateral must be one bool or 2 bools"):
        SymbolicConstraint(lambda p, R, t: [p[2], R[2, 2]], unilateral=(True,))
    with pytest.raises(ConstraintError, match=r"must return CasADi expressions .*got str"):
        SymbolicConstraint(lambda p, R, t: "p_z")


def test_non_finite_terms_are_reported_with_the_pose() -> None:
    c = SymbolicConstraint(lambda p, R, t: ca.sqrt(p[2]), name="root")
    below = pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.1]))
    with pytest.raises(ConstraintOutputError, match=r"root: h is not finite .*translation"):
        c.evaluate(below, 0.0, np.zeros(6))
    at_zero = pin.SE3.Identity()  # h = 0 is fine, G = 1 / (2 sqrt(0)) is not
    with pytest.raises(ConstraintOutputError, match=r"root: G is not finite"):
        c.jacobian(at_zero)


def test_without_casadi_the_class_says_how_to_install_it(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "casadi", None)  # makes `import casadi` fail
    with pytest.raises(MissingDependencyError, match=r'pip install "motionforce\[casadi\]"'):
        SymbolicConstraint(lambda p, R, t: p[2])


def test_motionforce_imports_without_casadi() -> None:
    code = (
        "import sys; sys.modules['casadi'] = None\n"
        "import motionforce, motionforce.constraints as c\n"
        "assert 'SymbolicConstraint' in c.__all__\n"
        "c.FunctionConstraint(lambda M, t: M.translation[2], 1).value(__import__('pinocchio')"
        ".SE3.Identity())\n"
        "print('ok')"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-2000:]


def test_function_constraint_of_the_same_surface_agrees_within_its_stated_accuracy() -> None:
    # the finite-difference fallback against the exact terms (FunctionConstraint's stated
    # accuracy: 1e-9 for G and h_t, 1e-7 for the drift, relative to max(1, |exact|))
    exact = SymbolicConstraint(_travelling_floor)

    def h(M: pin.SE3, t: float) -> np.ndarray:
        x, _, z = M.translation
        return np.array([z - A * np.sin(K * x - W * t), M.rotation[2, 2] + 0.9 * np.cos(0.5 * t)])

    numerical = FunctionConstraint(h, 2)
    for M, t, nu in _samples(8, 6):
        e, n = exact.evaluate(M, t, nu), numerical.evaluate(M, t, nu)
        np.testing.assert_allclose(n.h, e.h, rtol=0, atol=1e-15)
        np.testing.assert_allclose(n.G, e.G, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(n.h_t, e.h_t, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(n.drift, e.drift, rtol=1e-7, atol=1e-7)
