"""The compiled built-in constraints (``motionforce/_ext/constraints.hpp``, issue 11).

The Python constraints are the reference (they are checked against finite differences in
``tests/test_constraints_*.py``): here the compiled terms ``h``, ``G``, ``h_t`` and the
drift must agree with them to round-off (``|a - b| <= 1e-12 (1 + |b|)`` elementwise) on
1000 seeded random states per kind (random rotation, a position near the surface, a
random twist and time), return False exactly where the Python constraint raises, and,
independently of Python, their ``G``, ``h_t`` and drift must be the central finite
differences of their own ``h`` (``tests/_fd.py``). :func:`encode` must return None for
what the kernel does not know.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
import pinocchio as pin
import pytest
from _fd import ATOL1, ATOL2, RTOL1, RTOL2
from _fd import drift as fd_drift
from _fd import jacobian as fd_jacobian
from _fd import time_derivative as fd_time_derivative

from motionforce._compiled import compiled_step_module
from motionforce._compiled_constraints import encode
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
from motionforce.errors import MotionForceError

CSTEP = compiled_step_module()
if CSTEP is None:
    pytest.skip(
        "motionforce._cstep is not built for this pin release (or MOTIONFORCE_NO_COMPILED "
        "is set): no compiled constraints to test",
        allow_module_level=True,
    )

#: Round-off agreement of two implementations of the same formulas.
RTOL = 1e-12
N_STATES = 1000
N_FD = 10
TERMS = ("h", "G", "h_t", "drift")

Sampler = Callable[[np.random.Generator], np.ndarray]  # a position near the surface


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _rotation(rng: np.random.Generator, max_angle: float = np.pi) -> np.ndarray:
    return pin.exp3(rng.uniform(0.0, max_angle) * _unit(rng))


# ----------------------------------------------------------------- the kinds (surface frame)
C0 = np.array([0.1, -0.2, 0.3])
RT = pin.exp3(np.array([0.4, -1.1, 0.7]))
AXIS = np.array([1.0, 1.0, 0.3]) / np.linalg.norm([1.0, 1.0, 0.3])


def _near_plane(point: np.ndarray, normal: np.ndarray) -> Sampler:
    n = normal / np.linalg.norm(normal)
    return lambda rng: point + 0.4 * rng.normal(size=3) + rng.uniform(-0.05, 0.05) * n


def _near_sphere(center: np.ndarray, radius: float) -> Sampler:
    return lambda rng: center + radius * rng.uniform(0.8, 1.2) * _unit(rng)


def _near_cylinder(point: np.ndarray, axis: np.ndarray, radius: float) -> Sampler:
    def sample(rng: np.random.Generator) -> np.ndarray:
        u = _unit(rng)
        u -= (u @ axis) * axis
        u /= np.linalg.norm(u)
        return point + rng.uniform(-1.0, 1.0) * axis + radius * rng.uniform(0.8, 1.2) * u

    return sample


def _anywhere(rng: np.random.Generator) -> np.ndarray:
    return C0 + 0.6 * rng.normal(size=3)


def _near_circle(center: tuple[float, float], radius: float, plane: str) -> Sampler:
    i, j = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}[plane]

    def sample(rng: np.random.Generator) -> np.ndarray:
        p = rng.normal(size=3)
        angle = rng.uniform(0.0, 2.0 * np.pi)
        rho = radius * rng.uniform(0.8, 1.2)
        p[i] = center[0] + rho * np.cos(angle)
        p[j] = center[1] + rho * np.sin(angle)
        return p

    return sample


#: name -> (constraint, position sampler, rotation sampler), all in the surface frame
Kind = tuple[Constraint, Sampler, Callable[[np.random.Generator], np.ndarray]]


def _kinds() -> dict[str, Kind]:
    kinds: dict[str, Kind] = {}
    normal = np.array([1.0, 2.0, -0.5])
    kinds["plane"] = (Plane(C0, normal), _near_plane(C0, normal), _rotation)
    for side in ("outside", "inside"):
        kinds[f"sphere {side}"] = (Sphere(C0, 0.4, side), _near_sphere(C0, 0.4), _rotation)
        kinds[f"cylinder {side}"] = (
            Cylinder(C0, AXIS, 0.3, side),
            _near_cylinder(C0, AXIS, 0.3),
            _rotation,
        )
    for plane in ("xy", "xz", "yz"):
        for side in ("inside", "outside"):
            kinds[f"circle {plane} {side}"] = (
                Circle((0.1, -0.2), 0.5, side, plane),
                _near_circle((0.1, -0.2), 0.5, plane),
                _rotation,
            )
    kinds["axis alignment"] = (
        AxisAlignment((0.2, 0.1, 1.0), (0.3, -1.0, 0.2)),
        _anywhere,
        _rotation,
    )
    kinds["fixed orientation"] = (
        FixedOrientation(RT),
        _anywhere,
        lambda rng: _rotation(rng, 0.9 * np.pi) @ RT,
    )
    face_normal = np.array([0.1, 0.2, 1.0])
    kinds["flat face on plane"] = (
        FlatFaceOnPlane(C0, face_normal, (0.0, 0.3, 1.0)),
        _near_plane(C0, face_normal),
        _rotation,
    )
    kinds["stack sphere+axis+circle"] = (
        Stack(
            Sphere(C0, 0.4, "inside"),
            AxisAlignment((0.0, 0.0, 1.0), (0.0, 0.0, -1.0)),
            Circle((0.1, 0.3), 0.5, "outside", "xz"),
        ),
        _near_sphere(C0, 0.4),
        _rotation,
    )
    osc = Oscillation((0.3, -0.2, 1.0), 0.05, 2.0, phase=0.3)
    rot = Rotation((0.2, 1.0, -0.4), (0.3, 0.1, -0.2), 1.3)
    mixed = Stack(Plane(C0, normal), Cylinder(C0, AXIS, 0.3), FixedOrientation(RT))
    for inner_name, inner in {
        "plane": kinds["plane"],
        "sphere outside": kinds["sphere outside"],
        "sphere inside": kinds["sphere inside"],
        "stack plane+cylinder+orientation": (
            mixed,
            _near_cylinder(C0, AXIS, 0.3),
            lambda rng: _rotation(rng, 0.9 * np.pi) @ RT,
        ),
    }.items():
        for motion_name, motion in (("oscillation", osc), ("rotation", rot)):
            c, position, rotation = inner
            kinds[f"moving {inner_name} {motion_name}"] = (Moving(c, motion), position, rotation)
    kinds["moving flat face rotation"] = (
        Moving(FlatFaceOnPlane(C0, face_normal), rot),
        _near_plane(C0, face_normal),
        _rotation,
    )
    # the inner Moving's own frame is the outer's surface frame; its motion is small, so
    # the samples stay near the sphere
    kinds["moving of moving"] = (
        Moving(Moving(Sphere(C0, 0.4, "outside"), osc), rot),
        _near_sphere(C0, 0.4),
        _rotation,
    )
    return kinds


KINDS = _kinds()


def _motion_at(c: Constraint, t: float) -> pin.SE3:
    """The placement of ``c``'s surface frame in the world at ``t`` (identity if fixed)."""
    M = pin.SE3.Identity()
    while isinstance(c, Moving):
        M = M * c.motion.placement(t)
        c = c.constraint
    return M


def _states(kind: str, seed: int, n: int) -> Iterator[tuple[pin.SE3, float, np.ndarray]]:
    """``(placement, t, twist)``: a placement near the surface at ``t`` (world frame)."""
    c, position, rotation = KINDS[kind]
    rng = np.random.default_rng(seed)
    for _ in range(n):
        t = float(rng.uniform(-2.0, 5.0))
        X = pin.SE3(rotation(rng), position(rng))
        yield _motion_at(c, t) * X, t, rng.normal(size=6)


class Compiled:
    """The compiled constraint of ``c`` with output buffers."""

    def __init__(self, c: Constraint) -> None:
        program = encode(c)
        assert program is not None
        self.kernel = CSTEP.CompiledConstraint(program)
        m = c.dim
        self.h, self.h_t, self.drift = np.zeros(m), np.zeros(m), np.zeros(m)
        self.G = np.zeros(6 * m)  # row-major m x 6

    def terms(self, M: pin.SE3, t: float, nu: np.ndarray) -> bool:
        ok: bool = self.kernel.terms(
            M.rotation, M.translation, t, nu, self.h, self.G, self.h_t, self.drift
        )
        return ok

    def get(self, name: str) -> np.ndarray:
        return self.G.reshape(-1, 6).copy() if name == "G" else getattr(self, name).copy()

    def value(self, M: pin.SE3, t: float) -> np.ndarray:
        assert self.terms(M, t, np.zeros(6))
        return self.get("h")


def _assert_close(a: np.ndarray, b: np.ndarray, what: str) -> None:
    """``|a - b| <= RTOL (1 + |b|)`` elementwise; states along axis 0."""
    err = np.abs(a - b) - RTOL * (1.0 + np.abs(b))
    bad = np.argwhere(err > 0.0)
    assert a.shape == b.shape and bad.size == 0, (
        f"{what}: first failing state {bad[0][0]}: C++ {a[bad[0][0]].tolist()} vs Python "
        f"{b[bad[0][0]].tolist()}"
        if bad.size
        else f"{what}: shapes {a.shape} vs {b.shape}"
    )


# ------------------------------------------------------------------------- agreement
@pytest.mark.parametrize("kind", sorted(KINDS))
def test_compiled_terms_equal_the_python_terms(kind: str) -> None:
    c = KINDS[kind][0]
    k = Compiled(c)
    ours: dict[str, list[np.ndarray]] = {name: [] for name in TERMS}
    theirs: dict[str, list[np.ndarray]] = {name: [] for name in TERMS}
    for n, (M, t, nu) in enumerate(_states(kind, seed=11, n=N_STATES)):
        ref = c.evaluate(M, t, nu)
        assert k.terms(M, t, nu), f"{kind}: C++ refused state {n} that Python evaluates"
        for name in TERMS:
            ours[name].append(k.get(name))
            theirs[name].append(np.asarray(getattr(ref, name), dtype=float))
    for name in TERMS:
        _assert_close(np.array(ours[name]), np.array(theirs[name]), f"{kind} {name}")


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_compiled_dim_and_stationary_are_the_python_ones(kind: str) -> None:
    c = KINDS[kind][0]
    k = Compiled(c).kernel
    assert (k.dim, k.stationary) == (c.dim, c.is_stationary)


# --------------------------------------------------------- independent: finite differences
#: term -> (its finite difference of the compiled h, rtol, atol) (tolerances: tests/_fd.py)
FD: dict[str, tuple[Callable[[Compiled, pin.SE3, float, np.ndarray], np.ndarray], float, float]]
FD = {
    "G": (lambda k, M, t, nu: fd_jacobian(k.value, M, t), RTOL1, ATOL1),
    "h_t": (lambda k, M, t, nu: fd_time_derivative(k.value, M, t), RTOL1, ATOL1),
    "drift": (lambda k, M, t, nu: fd_drift(k.value, M, t, nu), RTOL2, ATOL2),
}


@pytest.mark.parametrize("term", sorted(FD))
@pytest.mark.parametrize("kind", sorted(KINDS))
def test_compiled_term_is_the_finite_difference_of_compiled_h(kind: str, term: str) -> None:
    k = Compiled(KINDS[kind][0])
    difference, rtol, atol = FD[term]
    for M, t, nu in _states(kind, seed=12, n=N_FD):
        assert k.terms(M, t, nu)
        compiled = k.get(term)  # before the differences overwrite k's buffers
        np.testing.assert_allclose(compiled, difference(k, M, t, nu), rtol=rtol, atol=atol)


# ------------------------------------------------------------ where Python raises: False
_OSC = Oscillation((0.0, 0.0, 1.0), 0.1, 2.0)
_T = 0.7


def _failures() -> dict[str, tuple[Constraint, pin.SE3, float, np.ndarray]]:
    I3, nu = np.eye(3), np.array([0.1, -0.2, 0.3, 0.4, 0.5, -0.6])
    tiny = np.array([1e-14, 0.0, 0.0])
    half_turn = pin.exp3(np.pi * np.array([0.0, 0.6, 0.8])) @ RT
    moved_center = _OSC.placement(_T).act(C0)
    return {
        "sphere outside at the centre": (Sphere(C0, 0.4), pin.SE3(I3, C0), 0.0, nu),
        "sphere inside near the centre": (
            Sphere(C0, 0.4, "inside"),
            pin.SE3(I3, C0 + tiny),
            0.0,
            nu,
        ),
        "cylinder outside on the axis": (
            Cylinder(C0, AXIS, 0.3),
            pin.SE3(I3, C0 + 0.7 * AXIS),
            0.0,
            nu,
        ),
        "cylinder inside on the axis": (
            Cylinder(C0, AXIS, 0.3, "inside"),
            pin.SE3(I3, C0 - 2.0 * AXIS + tiny * 0.1),
            0.0,
            nu,
        ),
        "fixed orientation half a turn": (FixedOrientation(RT), pin.SE3(half_turn, C0), 0.0, nu),
        "stack with a sphere at its centre": (
            Stack(Plane(C0, (0, 0, 1)), Sphere(C0, 0.4)),
            pin.SE3(I3, C0),
            0.0,
            nu,
        ),
        "moving sphere at its moving centre": (
            Moving(Sphere(C0, 0.4), _OSC),
            pin.SE3(I3, moved_center),
            _T,
            nu,
        ),
        "plane with a non-finite twist": (
            Plane(C0, (0, 0, 1)),
            pin.SE3(I3, C0),
            0.0,
            np.array([np.nan, 0, 0, 0, 0, 0]),
        ),
        "circle with an infinite twist": (
            Circle((0.0, 0.0), 0.5),
            pin.SE3(I3, C0),
            0.0,
            np.array([0, 0, 0, 0, np.inf, 0]),
        ),
        "moving plane with a non-finite twist": (
            Moving(Plane(C0, (0, 0, 1)), _OSC),
            pin.SE3(I3, C0),
            _T,
            np.array([0, 0, 0, np.nan, 0, 0]),
        ),
    }


FAILURES = _failures()


@pytest.mark.parametrize("case", sorted(FAILURES))
def test_compiled_terms_are_false_where_python_raises(case: str) -> None:
    c, M, t, nu = FAILURES[case]
    with pytest.raises(MotionForceError):
        c.evaluate(M, t, nu)
    assert Compiled(c).terms(M, t, nu) is False


_R = pin.exp3(np.array([0.1, 0.2, 0.3]))
NON_FINITE = {
    "plane, NaN position": ("plane", pin.SE3(_R, np.array([np.nan, 0.0, 0.0]))),
    "sphere, NaN position": ("sphere inside", pin.SE3(_R, np.array([0.0, np.nan, 0.0]))),
    "axis alignment, inf rotation": ("axis alignment", pin.SE3(np.full((3, 3), np.inf), C0)),
    "fixed orientation, NaN rotation": (
        "fixed orientation",
        pin.SE3(np.full((3, 3), np.nan), C0),
    ),
    "moving, NaN position": ("moving of moving", pin.SE3(_R, np.array([0.0, 0.0, np.nan]))),
}


@pytest.mark.parametrize("case", sorted(NON_FINITE))
def test_compiled_terms_are_false_at_a_non_finite_placement(case: str) -> None:
    # Python returns NaN terms here for some kinds (a fixed Plane or Sphere) and raises for
    # others (a Moving); the kernel never hands out a non-finite term
    kind, M = NON_FINITE[case]
    assert Compiled(KINDS[kind][0]).terms(M, 0.5, np.ones(6)) is False


# ------------------------------------------------------------------ what the kernel skips
class _MySphere(Sphere):
    def value(self, placement: pin.SE3, t: float = 0.0) -> np.ndarray:
        return 2.0 * super().value(placement, t)


class _MyStack(Stack):
    pass


def _unknown() -> dict[str, Constraint]:
    fn = FunctionConstraint(lambda M, t: np.array([M.translation[2]]), 1, stationary=True)
    motion = FunctionMotion(lambda t: pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.1 * t])))
    plane = Plane(C0, (0, 0, 1))
    out: dict[str, Constraint] = {
        "function constraint": fn,
        "user subclass of Sphere": _MySphere(C0, 0.4),
        "user subclass of Stack": _MyStack(plane),
        "stack with a function constraint": Stack(plane, fn),
        "moving function constraint": Moving(fn, _OSC),
        "moving plane on a function motion": Moving(plane, motion),
        "moving of a moving plane on a function motion": Moving(Moving(plane, motion), _OSC),
    }
    try:
        from motionforce.constraints import SymbolicConstraint

        class _MySymbolic(SymbolicConstraint):  # the built-in SymbolicConstraint is encoded
            pass

        out["user subclass of SymbolicConstraint"] = _MySymbolic(lambda p, R, t: p[2])
    except MotionForceError:  # casadi absent
        pass
    return out


UNKNOWN = _unknown()


@pytest.mark.parametrize("case", sorted(UNKNOWN))
def test_encode_returns_none_for_what_the_kernel_does_not_know(case: str) -> None:
    assert encode(UNKNOWN[case]) is None
