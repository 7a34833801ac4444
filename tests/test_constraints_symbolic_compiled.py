"""A SymbolicConstraint evaluated by its generated C code inside the compiled kernel (issue 11).

:meth:`SymbolicConstraint.compiled_terms` builds C code of the all-terms function with
CasADi and a C compiler; :func:`motionforce._compiled_constraints.encode` hands its address
to ``constraints.hpp`` (code ``CASADI``). References: the hand-derived terms of the
built-in :class:`Sphere` (independent of CasADi), CasADi's virtual machine
(:meth:`SymbolicConstraint.evaluate`, itself held to hand-derived terms and finite
differences in tests/test_constraints_symbolic.py) and the Python law
(``compiled=False``).
"""

from __future__ import annotations

import os
import pickle
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from _fd import random_placement, random_twist
from test_compiled_constraints import TERMS, Compiled

import motionforce as mf
from motionforce._compiled import compiled_step_module
from motionforce._compiled_constraints import encode
from motionforce.constraints import Moving, Oscillation, Plane, Sphere, Stack
from motionforce.errors import (
    CompilationError,
    CompilationWarning,
    ConstraintOutputError,
    MotionForceError,
)

ca = pytest.importorskip("casadi", reason="SymbolicConstraint needs CasADi")
if compiled_step_module() is None:
    pytest.skip(
        "motionforce._cstep is not built for this pin release (or MOTIONFORCE_NO_COMPILED "
        "is set): no compiled kernel to run the generated code in",
        allow_module_level=True,
    )

from motionforce.constraints import SymbolicConstraint  # noqa: E402
from motionforce.constraints import symbolic as symbolic_module  # noqa: E402

RTOL = 1e-12  # two evaluations of the same expression graph: round-off only
C0 = np.array([0.1, -0.2, 0.3])
TIP = np.array([0.01, -0.02, 0.1])  # a tool tip in the end-effector frame (m)


def _surfaces() -> dict[str, SymbolicConstraint]:
    def tool_ellipsoid(p: Any, R: Any, t: Any) -> Any:  # stationary, depends on R
        d = p + R @ TIP - C0
        return ca.sqrt((d[0] / 0.5) ** 2 + (d[1] / 0.4) ** 2 + (d[2] / 0.3) ** 2) - 1.0

    def wavy(p: Any, R: Any, t: Any) -> Any:  # time-varying
        return p[2] - 0.3 - 0.02 * ca.sin(15.0 * p[0] + 2.0 * t) + 0.01 * t * R[2, 2]

    def two_rows(p: Any, R: Any, t: Any) -> Any:  # m = 2, both rows time-varying
        return [p[2] - 0.3 * p[0] ** 2 - 0.1 * ca.cos(t), R[0, 2] * R[1, 2] + p[1] * t]

    return {
        "stationary": SymbolicConstraint(tool_ellipsoid),
        "time-varying": SymbolicConstraint(wavy),
        "m = 2": SymbolicConstraint(two_rows, m=2),
    }


SURFACES = _surfaces()


def _compare(c: Any, reference: Callable[[pin.SE3, float, np.ndarray], Any], n: int,
             seed: int, rtol: float) -> None:  # fmt: skip
    """``|compiled - reference| <= rtol (1 + |reference|)`` on ``n`` seeded states."""
    k = Compiled(c)
    rng = np.random.default_rng(seed)
    for i in range(n):
        M, t, nu = random_placement(rng, 0.6), float(rng.uniform(-2.0, 5.0)), random_twist(rng)
        ref = reference(M, t, nu)
        assert k.terms(M, t, nu), f"state {i}: the compiled terms declined"
        for name in TERMS:
            a, b = k.get(name), np.asarray(getattr(ref, name), dtype=float)
            err = np.abs(a - b) - rtol * (1.0 + np.abs(b))
            assert a.shape == b.shape and not np.any(err > 0.0), (
                f"state {i} {name}: compiled {a.tolist()} vs {b.tolist()}"
            )


# ------------------------------------------------------------------ the compiled terms
@pytest.mark.parametrize("name", sorted(SURFACES))
def test_compiled_terms_equal_the_virtual_machine_on_1000_states(name: str) -> None:
    c = SURFACES[name]
    _compare(c, c.evaluate, 1000, seed=21, rtol=RTOL)


def test_compiled_terms_of_a_symbolic_sphere_are_the_hand_derived_ones() -> None:
    """Independent of CasADi: the built-in Sphere's closed-form G and drift (another
    formula, so a looser round-off bound)."""
    c = SymbolicConstraint(lambda p, R, t: ca.norm_2(p - C0) - 0.4)
    _compare(c, Sphere(C0, 0.4).evaluate, 1000, seed=22, rtol=1e-10)


def test_compiled_terms_inside_a_stack_and_a_moving_equal_python() -> None:
    c = SURFACES["time-varying"]
    for composite in (
        Stack(Plane(C0, (0.0, 1.0, 0.0)), c),
        Moving(c, Oscillation((0.3, -0.2, 1.0), 0.05, 2.0, phase=0.3)),
    ):
        _compare(composite, composite.evaluate, 300, seed=23, rtol=RTOL)


@pytest.mark.parametrize("name", sorted(SURFACES))
def test_compiled_dim_and_stationary_are_the_python_ones(name: str) -> None:
    c = SURFACES[name]
    k = Compiled(c).kernel
    assert (k.dim, k.stationary) == (c.dim, c.is_stationary)


def _sqrt_surface() -> SymbolicConstraint:
    return SymbolicConstraint(lambda p, R, t: ca.sqrt(p[2] - 0.2) - 0.3, name="sqrt floor")


def test_compiled_terms_decline_outside_the_domain() -> None:
    c = _sqrt_surface()
    M = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.1]))  # sqrt of -0.1
    with pytest.raises(ConstraintOutputError):
        c.evaluate(M, 0.0, np.ones(6))
    assert not Compiled(c).terms(M, 0.0, np.ones(6))


# ------------------------------------------------------------------ the controller
LOCK = ["panda_finger_joint1", "panda_finger_joint2"]


@pytest.fixture(scope="module")
def panda() -> mf.Robot:
    return mf.Robot.from_example("panda", "panda_hand", locked_joints=LOCK)


def _controllers(robot: mf.Robot, c: Any) -> tuple[Any, Any]:
    gains = mf.Gains(kp=80.0, kd=15.0, ki=2.0, kf=0.5)
    qD = pin.integrate(robot.model, robot.q_ref, np.full(robot.nv, 0.05))
    vD = np.linspace(-0.2, 0.2, robot.nv)

    def motion(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return pin.integrate(robot.model, qD, 0.1 * np.sin(t) * vD), vD * np.cos(t), 0.3 * vD

    def make(compiled: bool) -> mf.MotionForceController:
        return mf.MotionForceController(
            robot, c, mf.JointFunction(motion, robot.nq, robot.nv),
            mf.ConstraintForce(10.0, ramp_time=0.5), gains, compiled=compiled,
        )  # fmt: skip

    return make(True), make(False)


def _floor(robot: mf.Robot) -> SymbolicConstraint:
    z0 = float(robot.state_at(robot.q_ref).position[2])
    return SymbolicConstraint(lambda p, R, t: p[2] - z0 - 0.02 * ca.sin(15.0 * p[0] + t))


def _random_states(robot: mf.Robot, n: int, seed: int) -> Any:
    rng = np.random.default_rng(seed)
    t = 0.0
    for _ in range(n):
        t += float(rng.uniform(1e-4, 3e-3))
        q = pin.integrate(robot.model, robot.q_ref, 0.15 * rng.standard_normal(robot.nv))
        yield t, q, rng.standard_normal(robot.nv), 5.0 * rng.standard_normal(6)


def _close(a: Any, b: Any, what: str) -> None:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(1.0, float(np.max(np.abs(b)))) if b.size else 1.0
    assert a.shape == b.shape and float(np.max(np.abs(a - b), initial=0.0)) <= 1e-10 * scale, what


FIELDS = ("tau_free", "wrench_gain", "e", "e_dot", "u", "qdd_command", "wrench_desired")
MANIFOLD = ("h", "G", "h_t", "A", "gamma", "J_g", "gbar", "accel_drift", "Pi_f")


def test_a_compiled_controller_agrees_with_the_python_law(panda: mf.Robot) -> None:
    fast, slow = _controllers(panda, _floor(panda))
    assert fast.uses_compiled_step and not slow.uses_compiled_step
    ok = 0
    for i, (t, q, v, w) in enumerate(_random_states(panda, 300, seed=24)):
        try:
            tau = slow.compute(t, q, v, w)
        except MotionForceError as exc:  # e.g. a singular partition: both must raise
            with pytest.raises(type(exc)):
                fast.compute(t, q, v, w)
            continue
        _close(fast.compute(t, q, v, w), tau, f"tau at step {i}")
        a, b = fast.last_output, slow.last_output
        for name in FIELDS:
            _close(getattr(a, name), getattr(b, name), f"{name} at step {i}")
        for name in MANIFOLD:
            _close(getattr(a.manifold, name), getattr(b.manifold, name), f"{name} at {i}")
        ok += 1
    assert ok >= 270


def test_a_compiled_controller_does_not_call_python_for_the_terms(panda: mf.Robot) -> None:
    c = _floor(panda)
    fast, _ = _controllers(panda, c)
    calls = []
    python_evaluate = c.evaluate

    def counted(*args: Any) -> Any:
        calls.append(args)
        return python_evaluate(*args)

    c.evaluate = counted  # type: ignore[method-assign,assignment]
    for t, q, v, w in _random_states(panda, 50, seed=25):
        fast.compute(t, q, v, 0.1 * w)
    assert calls == []


def test_outside_the_domain_compute_raises_the_python_laws_error(panda: mf.Robot) -> None:
    z = float(panda.state_at(panda.q_ref).position[2])
    c = SymbolicConstraint(lambda p, R, t: ca.sqrt(p[2] - z + 0.05) - ca.sqrt(0.05))
    fast, slow = _controllers(panda, c)
    q = panda.q_ref.copy()
    q[3] -= 0.6  # the elbow bent further: the hand drops by more than 5 cm
    assert panda.state_at(q).position[2] < z - 0.05
    v, w = np.zeros(panda.nv), np.zeros(6)
    with pytest.raises(ConstraintOutputError) as slow_error:
        slow.compute(0.01, q, v, w)
    with pytest.raises(ConstraintOutputError) as fast_error:
        fast.compute(0.01, q, v, w)
    assert str(fast_error.value) == str(slow_error.value)


# ------------------------------------------------------------------ pickling, no compiler
def test_a_pickled_copy_compiles_again() -> None:
    c = SURFACES["m = 2"]
    c.compiled_terms()
    copy = pickle.loads(pickle.dumps(c))
    assert not any(isinstance(v, type(c.compiled_terms().library)) for v in
                   c.__getstate__().values())  # fmt: skip
    _compare(copy, c.evaluate, 20, seed=26, rtol=RTOL)


def test_without_a_compiler_encode_returns_none_and_warns_once(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Any
) -> None:
    missing = str(tmp_path / "no-such-cc")
    monkeypatch.setattr(symbolic_module, "_c_compiler_command", lambda: missing)
    c = _sqrt_surface()
    with pytest.warns(CompilationWarning, match="no C compiler") as record:
        assert encode(c) is None
    assert len(record) == 1 and missing in str(record[0].message)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert encode(c) is None
        assert encode(Stack(Plane(C0, (0.0, 1.0, 0.0)), _sqrt_surface())) is None


def test_a_failing_build_raises_compilation_error_and_is_remembered(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(symbolic_module, "_c_compiler_command", lambda: "false")
    c = _sqrt_surface()
    with pytest.raises(CompilationError, match="failed"):
        c.compiled_terms()
    monkeypatch.undo()
    with pytest.raises(CompilationError, match="failed"):  # remembered: not built again
        c.compiled_terms()
    assert c.value(pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.29])))[0] == pytest.approx(0.0)


def test_a_cache_folder_others_can_write_is_not_used(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Any
) -> None:
    shared = tmp_path / f"motionforce-{os.getuid()}"
    shared.mkdir()
    shared.chmod(0o777)  # another user could plant a library there
    monkeypatch.setattr(symbolic_module.tempfile, "gettempdir", lambda: str(tmp_path))
    c = SymbolicConstraint(lambda p, R, t: p[2] - 0.123 * ca.cos(p[1]))
    path = c.compiled_terms().path
    assert shared not in path.parents and list(shared.iterdir()) == []
    _compare(c, c.evaluate, 20, seed=27, rtol=RTOL)
