"""Property-based tests (hypothesis) of bad input at the public API (issue 9).

Three properties, on the paper's planar arm (Circle, Python step), a UR5 and a Panda on a
plane (compiled step and Python step):

* any malformed input (wrong type, dtype, shape, NaN/inf, a reference returning garbage, a
  time going back) raises a :class:`~motionforce.errors.MotionForceError` subclass;
* ``compute()`` never returns a non-finite torque, whatever finite inputs it gets (it may
  raise instead);
* a rejected call leaves the controller exactly as an untouched twin: the next good torques,
  integrals and partitions are bit-for-bit equal (the independent reference is the twin,
  which never saw the bad call).

Seeded (``derandomize=True``) with a bounded number of examples; the statistics show in the
test report (``--hypothesis-show-statistics`` in the pytest options).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import motionforce as mf
from motionforce.constraints import Circle, Plane, Sphere
from motionforce.errors import MotionForceError, NonFiniteError

PANDA_LOCK = ["panda_finger_joint1", "panda_finger_joint2"]
DT = 1e-3

SETTINGS = settings(
    derandomize=True,
    database=None,
    deadline=None,
    max_examples=25,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


# ---------------------------------------------------------------------- set-ups
@dataclass
class Setup:
    """A controller factory and the good inputs of step ``i``."""

    name: str
    robot: mf.Robot
    make: Callable[[dict[str, Any]], mf.MotionForceController]
    q0: np.ndarray
    k: int
    repartition_q: np.ndarray | None  # a q where the first partition is re-chosen

    def good(self, i: int) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        nv = self.robot.nv
        s = math.sin(0.7 * i)
        q = pin.integrate(self.robot.model, self.q0, 1e-3 * s * np.linspace(1.0, 2.0, nv))
        v = 0.05 * np.cos(0.3 * i) * np.linspace(-1.0, 1.0, nv)
        w = np.zeros(self.k)
        w[-1 if self.k == 2 else 2] = -10.0 + s
        return 0.1 + i * DT, np.asarray(q), v, w


def _reference(robot: mf.Robot, q0: np.ndarray, mode: dict[str, Any]) -> mf.JointFunction:
    nv = robot.nv

    def ref(t: float) -> Any:
        if mode.get("active"):
            return mode["bad"]
        s = 0.01 * math.sin(t) * np.linspace(1.0, 2.0, nv)
        return pin.integrate(robot.model, q0, s), 0.01 * math.cos(t) * np.ones(nv), -s

    return mf.JointFunction(ref, robot.nq, nv)


def _find_repartition_q(
    robot: mf.Robot, constraint: Any, q0: np.ndarray, make: Callable[..., Any]
) -> np.ndarray | None:
    """A configuration on the manifold where the controller's first partition is re-chosen:
    ``A[dep]`` crosses zero between two projected configurations; bisect (deterministic)."""
    ctrl = make({})
    t = 0.1
    ctrl.evaluate(t, q0, np.zeros(robot.nv))
    first = ctrl.manifold.partition
    dep = first.dependent[0]
    probe = mf.ConstraintManifold(robot, constraint)

    def a_dep(q: np.ndarray) -> tuple[float, Any]:
        probe.set_partition(first)
        ms = probe.evaluate(robot.state_at(q), t, commit=False)
        return float(ms.A[0, dep]) / float(np.linalg.norm(ms.A)), ms

    rng = np.random.default_rng(7)
    s0, _ = a_dep(q0)
    for _ in range(200):
        try:
            q1, _ = probe.project(q0 + rng.uniform(-1.5, 1.5, robot.nv), t)
            s1, _ = a_dep(q1)
        except MotionForceError:
            continue
        if s1 * s0 >= 0.0:
            continue
        lo, hi = np.asarray(q0), np.asarray(q1)
        for _ in range(60):
            mid, _ = probe.project(0.5 * (lo + hi), t)
            try:
                sm, ms = a_dep(mid)
            except MotionForceError:
                break
            if ms.repartitioned:
                return np.asarray(mid)
            if sm * s0 > 0.0:
                lo = mid
            else:
                hi = mid
    return None


def _plane_setup(name: str, robot: mf.Robot, compiled: bool) -> Setup:
    p = robot.state_at(robot.q_ref).position.copy()
    plane = Plane(p, (0.1, -0.2, 1.0))
    q0, _ = mf.ConstraintManifold(robot, plane).project(robot.q_ref, 0.0)

    def make(mode: dict[str, Any]) -> mf.MotionForceController:
        return mf.MotionForceController(
            robot,
            plane,
            _reference(robot, q0, mode),
            mf.ConstraintForce(10.0, ramp_time=0.2),
            mf.Gains(100.0, 20.0, 5.0, 0.7),
            compiled=compiled,
        )

    ctrl = make({})
    assert ctrl.uses_compiled_step is compiled
    q_rep = _find_repartition_q(robot, plane, q0, make)
    assert q_rep is not None
    return Setup(name, robot, make, q0, 6, q_rep)


def _planar_setup() -> Setup:
    robot = mf.Robot.from_urdf(
        mf.planar_arm_urdf(2), "ee", workspace="xy", gravity=(0.0, -9.81, 0.0)
    )
    circle = Circle(radius=1.0)
    q0 = np.array([1.0, -2.0 * math.pi / 3.0])

    def force(M: pin.SE3, t: float) -> np.ndarray:
        x, y = M.translation[:2]
        return 5.0 * (1.0 + y * y) * np.array([x, y])

    def make(mode: dict[str, Any]) -> mf.MotionForceController:
        return mf.MotionForceController(
            robot,
            circle,
            _reference(robot, q0, mode),
            mf.WrenchFunction(force),
            mf.Gains(75.0, 15.0, 125.0, 0.5),
        )

    # on this circle dh/dq1 = 0 everywhere: q2 is always the dependent joint
    return Setup("planar", robot, make, q0, 2, None)


@pytest.fixture(scope="module")
def setups() -> dict[str, Setup]:
    ur5 = mf.Robot.from_example("ur5", "tool0")
    panda = mf.Robot.from_example("panda", "panda_hand", locked_joints=PANDA_LOCK)
    out = {"planar": _planar_setup()}
    for name, robot in (("ur5", ur5), ("panda", panda)):
        out[f"{name}-compiled"] = _plane_setup(f"{name}-compiled", robot, True)
        out[f"{name}-python"] = _plane_setup(f"{name}-python", robot, False)
    return out


SETUP_NAMES = ["planar", "ur5-compiled", "ur5-python", "panda-compiled", "panda-python"]


# ---------------------------------------------------------------------- bad values
def bad_arrays(n: int) -> st.SearchStrategy[Any]:
    """Malformed stand-ins for a real vector of ``n`` entries."""
    finite = st.floats(-10.0, 10.0)
    good = st.lists(finite, min_size=n, max_size=n)
    return st.one_of(
        st.sampled_from([n - 1, n + 1, 0, 2 * n]).flatmap(
            lambda m: st.lists(finite, min_size=max(m, 0), max_size=max(m, 0))
        ),
        st.tuples(
            good, st.integers(0, n - 1), st.sampled_from([math.nan, math.inf, -math.inf])
        ).map(lambda x: [*x[0][: x[1]], x[2], *x[0][x[1] + 1 :]]),
        good.map(lambda x: [str(v) for v in x]),
        good.map(lambda x: np.array(x) + 1j),
        good.map(lambda x: np.array(x) > 0),
        good.map(lambda x: np.array(x).reshape(n, 1)),
        good.map(lambda x: [*x[:-1], None]),
        good.map(lambda x: [x[:-1], [x[-1]]]),  # ragged
        st.sampled_from(["0.1", None, {"q": 1}, 3.0 + 0j, object()]),
    )


def bad_times() -> st.SearchStrategy[Any]:
    return st.one_of(
        st.sampled_from(["0.001", True, False, None, 1j, math.nan, math.inf, [0.2], "abc"]),
        st.floats(-100.0, 0.0999),  # before the previous call: time going back
    )


def bad_reference_outputs(nq: int, nv: int) -> st.SearchStrategy[Any]:
    """What a broken motion reference function might return."""
    return st.one_of(
        st.sampled_from([None, "abc", (np.zeros(nq), np.zeros(nv)), 3.0]),
        bad_arrays(nq).map(lambda q: (q, np.zeros(nv), np.zeros(nv))),
        bad_arrays(nv).map(lambda a: (np.zeros(nq), np.zeros(nv), a)),
    )


@st.composite
def bad_calls(draw: st.DrawFn, setup: Setup) -> tuple[str, Any]:
    """One malformed compute() call: which input is bad and its value."""
    nq, nv, k = setup.robot.nq, setup.robot.nv, setup.k
    kinds = ["t", "q", "v", "wrench", "reference", "huge v"]
    if setup.repartition_q is not None:
        kinds.append("repartition + huge v")
    kind = draw(st.sampled_from(kinds))
    if kind == "t":
        return kind, draw(bad_times())
    if kind == "q":
        return kind, draw(bad_arrays(nq))
    if kind == "v":
        return kind, draw(bad_arrays(nv))
    if kind == "wrench":
        return kind, draw(bad_arrays(k))
    if kind == "reference":
        return kind, draw(bad_reference_outputs(nq, nv))
    return kind, draw(st.sampled_from([1e155, 1e200, 1e300, -1e250]))


def _call(
    setup: Setup, ctrl: mf.MotionForceController, mode: dict[str, Any], i: int, bad: tuple[str, Any]
) -> Any:
    t, q, v, w = setup.good(i)
    kind, value = bad
    if kind == "t":
        t = value
    elif kind == "q":
        q = value
    elif kind == "v":
        v = value
    elif kind == "wrench":
        w = value
    elif kind == "reference":
        mode["bad"], mode["active"] = value, True
    elif kind == "huge v":
        v = np.full(setup.robot.nv, float(value))
    else:  # a configuration that re-partitions, with a velocity that overflows
        assert setup.repartition_q is not None
        q, v = setup.repartition_q, np.full(setup.robot.nv, float(value))
    try:
        return ctrl.compute(t, q, v, w)
    finally:
        mode["active"] = False


def _snapshot(ctrl: mf.MotionForceController) -> tuple[Any, ...]:
    return (
        ctrl.integral_state.tolist(),
        ctrl.force_integral_state.tolist(),
        ctrl.manifold.partition if ctrl.manifold is not None else None,
    )


# ---------------------------------------------------------------------- properties
@pytest.mark.parametrize("name", SETUP_NAMES)
@SETTINGS
@given(data=st.data(), before=st.integers(1, 3))
def test_a_rejected_call_raises_a_package_error_and_leaves_the_state_of_a_twin(
    setups: dict[str, Setup], name: str, data: st.DataObject, before: int
) -> None:
    setup = setups[name]
    bad = data.draw(bad_calls(setup), label="bad call")
    mode_a: dict[str, Any] = {}
    a, b = setup.make(mode_a), setup.make({})
    for i in range(before):
        assert np.array_equal(a.compute(*setup.good(i)), b.compute(*setup.good(i)))
    snap = _snapshot(b)
    last_b = b.last_output.tau_free.copy()
    with pytest.raises(MotionForceError):
        _call(setup, a, mode_a, before, bad)
    assert _snapshot(a) == snap
    assert np.array_equal(a.last_output.tau_free, last_b)
    for i in range(before, before + 2):
        tau_a, tau_b = a.compute(*setup.good(i)), b.compute(*setup.good(i))
        assert np.array_equal(tau_a, tau_b), (bad, tau_a - tau_b)
        assert _snapshot(a) == _snapshot(b)


SCALES = st.sampled_from([1.0, 1e3, 1e50, 1e150, 1e300])


@pytest.mark.filterwarnings("error::RuntimeWarning")  # a package error, not numpy's overflow
@pytest.mark.parametrize("name", SETUP_NAMES)
@SETTINGS
@given(
    seed=st.integers(0, 2**16),
    v_scale=SCALES,
    w_scale=SCALES,
    dq=st.floats(-0.5, 0.5),
    t=st.floats(0.0, 1e300),
)
def test_compute_never_returns_a_non_finite_torque(
    setups: dict[str, Setup],
    name: str,
    seed: int,
    v_scale: float,
    w_scale: float,
    dq: float,
    t: float,
) -> None:
    setup = setups[name]
    nv, k = setup.robot.nv, setup.k
    rng = np.random.default_rng(seed)
    ctrl = setup.make({})
    q = pin.integrate(setup.robot.model, setup.q0, dq * rng.uniform(-1, 1, nv))
    v = v_scale * rng.uniform(-1.0, 1.0, nv)
    w = w_scale * rng.uniform(-1.0, 1.0, k)
    try:
        tau = ctrl.compute(0.1 + min(t, 1e6), q, v, w)
    except MotionForceError:
        return
    assert tau.shape == (nv,) and np.all(np.isfinite(tau))


def test_the_overflow_safe_finiteness_test_accepts_huge_finite_torques() -> None:
    from motionforce._validation import all_finite

    huge = np.array([1.5e308, 1.5e308, -1e308])
    with np.errstate(over="raise"):
        assert all_finite(huge)  # the sum overflows; the entries are finite
    assert not all_finite(np.array([1.0, math.nan]))
    assert not all_finite(np.array([math.inf, -math.inf]))
    assert all_finite(np.full((2, 3), 1e308)) and not all_finite(np.array([[1.0], [math.nan]]))


def test_the_vector_fast_path_accepts_huge_finite_entries_and_names_a_nan() -> None:
    from motionforce._validation import as_vector

    huge = np.array([1.5e308, 1.5e308, -1e308])
    with np.errstate(over="raise"):
        assert as_vector(huge, 3, "w") is huge  # the sum overflows; the entries are finite
    with pytest.raises(NonFiniteError, match=r"w contains a non-finite value .*index 2"):
        as_vector(np.array([1.0, 2.0, math.inf]), 3, "w")
    big_endian = np.array([1.0, 2.0], dtype=">f8")  # float64, not the native dtype object
    np.testing.assert_array_equal(as_vector(big_endian, 2, "w"), [1.0, 2.0])


# ---------------------------------------------------------------------- constructors
BAD_REALS = st.sampled_from(["1.0", True, None, 1j, math.nan, math.inf, [1.0, 2.0], object()])


@SETTINGS
@given(value=BAD_REALS, which=st.sampled_from(["kp", "kd", "ki", "kf", "kfi"]))
def test_gains_reject_malformed_numbers(value: Any, which: str) -> None:
    args: dict[str, Any] = {"kp": 1.0, "kd": 2.0}
    args[which] = value
    if isinstance(value, list):
        return  # a per-coordinate vector is valid
    with pytest.raises(MotionForceError):
        mf.Gains(**args)


@SETTINGS
@given(value=st.one_of(BAD_REALS, st.floats(max_value=-1e-9)), ramp=st.booleans())
def test_constraint_force_rejects_malformed_magnitudes_and_ramps(value: Any, ramp: bool) -> None:
    if isinstance(value, float) and not ramp and math.isfinite(value):
        return  # a negative magnitude is a (pulling) force, valid
    if isinstance(value, list) and not ramp:
        return  # one magnitude per row is valid
    with pytest.raises(MotionForceError):
        if ramp:
            mf.ConstraintForce(1.0, ramp_time=value)
        else:
            mf.ConstraintForce(value)


@SETTINGS
@given(
    value=st.sampled_from(["a", 2.5, True, None, 0, -3, 1j]), which=st.sampled_from(["nq", "nv"])
)
def test_joint_function_rejects_malformed_sizes(value: Any, which: str) -> None:
    def fn(t: float) -> Any:
        return np.zeros(2), np.zeros(2), np.zeros(2)

    if value is None and which == "nv":
        return  # nv = None means nv = nq
    with pytest.raises(MotionForceError):
        if which == "nq":
            mf.JointFunction(fn, value)
        else:
            mf.JointFunction(fn, 2, value)


@SETTINGS
@given(out=st.one_of(bad_arrays(2), st.sampled_from(["abc", None, 1j])))
def test_wrench_function_rejects_malformed_outputs(out: Any) -> None:
    ref = mf.WrenchFunction(lambda M, t: out)
    with pytest.raises(MotionForceError):
        ref.wrench(pin.SE3.Identity(), 0.0, np.zeros((1, 2)))


@SETTINGS
@given(value=st.one_of(BAD_REALS, st.sampled_from([0.0, -1.0, 1.5])))
def test_filters_reject_malformed_alphas(value: Any) -> None:
    with pytest.raises(MotionForceError):
        mf.LowPassWrenchFilter(value)


@SETTINGS
@given(value=st.one_of(bad_arrays(3), st.just([0.0, 0.0, 0.0])), which=st.booleans())
def test_constraints_reject_malformed_vectors(value: Any, which: bool) -> None:
    with pytest.raises(MotionForceError):
        if which:
            Plane((0.0, 0.0, 0.0), value)
        else:
            Sphere(
                value if not isinstance(value, list) or len(value) != 3 or value[0] != 0.0 else "x",
                0.5,
            )


UR5_Q = np.array([0.3, -1.2, 1.5, -1.9, -1.57, 0.2])  # a comfortable, non-singular pose


@pytest.fixture(scope="module")
def ur5_plane() -> tuple[mf.Robot, Plane, np.ndarray]:
    robot = mf.Robot.from_example("ur5", "tool0")
    p = robot.state_at(UR5_Q).position.copy()
    return robot, Plane(p, (0.0, 0.0, 1.0)), p


def _task(robot: mf.Robot, plane: Plane, p: np.ndarray, scaling: Any, **kw: Any) -> Any:
    kw = {"grid_step": 0.05, "q_start": UR5_Q, "posture": UR5_Q, "orientation": "fixed", **kw}
    path = lambda s: p + np.array([0.05 * s, 0.0, 0.0])  # noqa: E731
    return mf.TaskReference(robot, plane, path, scaling, **kw)


def test_the_good_task_reference_builds(ur5_plane: tuple[mf.Robot, Plane, np.ndarray]) -> None:
    robot, plane, p = ur5_plane
    for kw in ({}, {"tool_axis": (0.0, 0.0, 2.0)}, {"t0": 1}):
        assert np.all(np.isfinite(_task(robot, plane, p, 1.0, **kw).sample(0.5).q))


@SETTINGS
@given(
    which=st.sampled_from(["scaling", "tool_axis", "grid_step", "t0"]),
    data=st.data(),
)
def test_task_reference_rejects_malformed_options(
    ur5_plane: tuple[mf.Robot, Plane, np.ndarray], which: str, data: st.DataObject
) -> None:
    robot, plane, p = ur5_plane
    if which == "tool_axis":
        value = data.draw(st.one_of(bad_arrays(3), st.just((0.0, 0.0, 0.0))))
    elif which == "t0":
        value = data.draw(BAD_REALS)
    else:
        value = data.draw(st.one_of(BAD_REALS, st.sampled_from([0.0, -1.0, "abc"])))
    kwargs: dict[str, Any] = {} if which == "scaling" else {which: value}
    scaling = value if which == "scaling" else 1.0
    with pytest.raises(MotionForceError, match=which if which != "scaling" else "scaling"):
        _task(robot, plane, p, scaling, **kwargs)


def test_task_reference_sample_rejects_nan_and_text(
    ur5_plane: tuple[mf.Robot, Plane, np.ndarray],
) -> None:
    robot, plane, p = ur5_plane
    task = _task(robot, plane, p, 1.0)
    for bad in (math.nan, "0.5", True, None):
        with pytest.raises(MotionForceError, match="t must be"):
            task.sample(bad)  # type: ignore[arg-type]
