"""Path helpers: on their surface exactly, geometry, C1 joints, arc-length parametrisation.

The surface values are checked with the package's own constraints (a Plane, Sphere or
Cylinder ``value``, in m), to 1e-12 m: the helpers evaluate closed forms, so only
round-off (``~1e-16`` per operation on coordinates of order 1) is left.

Finite differences: central, step ``H = 1e-6`` in ``s``. For a path with ``|p'''| <= C``
(m; ``(2 pi)^3 r`` for a circle of radius ``r``) the truncation is ``H^2 C / 6``
(``< 1e-11`` here) and the round-off ``eps |p| / H ~ 2e-10``, so speeds are compared to
``1e-8`` relative.
"""

from __future__ import annotations

import math
import pickle
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

from motionforce.constraints import Cylinder, Plane, Sphere
from motionforce.errors import InvalidReferenceError
from motionforce.paths import (
    Path,
    circle_on_plane,
    latitude_circle,
    line_on_cylinder,
    raster_on_plane,
    spiral_on_sphere,
)

H = 1e-6
S = np.linspace(0.0, 1.0, 401)


def _value(constraint: Plane | Sphere | Cylinder, p: np.ndarray) -> float:
    return float(constraint.value(pin.SE3(np.eye(3), p))[0])


def _speed(path: Path, s: float) -> float:
    """``|dp/ds|`` by central differences (one-sided at the ends)."""
    lo, hi = max(s - H, 0.0), min(s + H, 1.0)
    return float(np.linalg.norm(path(hi) - path(lo)) / (hi - lo))


def _tangent(path: Path, s: float, side: float) -> np.ndarray:
    """One-sided derivative ``dp/ds`` at ``s`` from the left (``side = -1``) or the right
    (``+1``): ``side (-3 p(s) + 4 p(s + side h) - p(s + 2 side h)) / (2 h)``, second order."""
    h = 10 * H
    f0, f1, f2 = path(s), path(s + side * h), path(s + side * 2 * h)
    return np.asarray(side * (-3 * f0 + 4 * f1 - f2) / (2 * h), dtype=float)


# ---------------------------------------------------------------------- circle
def test_circle_lies_on_its_plane_with_its_radius_and_start() -> None:
    c, n, r = np.array([0.3, -0.2, 0.5]), np.array([1.0, 2.0, 2.0]) / 3.0, 0.12
    path = circle_on_plane(c, n, r)
    plane = Plane(c, n)
    for s in S:
        p = path(float(s))
        assert abs(_value(plane, p)) <= 1e-12
        assert abs(np.linalg.norm(p - c) - r) <= 1e-12
    # default u: the world axis least aligned with n (x here), projected on the plane
    u = np.array([1.0, 0.0, 0.0]) - n[0] * n
    u /= np.linalg.norm(u)
    np.testing.assert_allclose(path(0.0), c + r * u, atol=1e-15)
    np.testing.assert_allclose(path(1.0), path(0.0), atol=1e-15)  # one closed turn
    # counter-clockwise seen from the normal's side
    assert float(np.cross(path(0.0) - c, path(0.01) - c) @ n) > 0


def test_circle_options_u_axis_start_angle_turns() -> None:
    c = np.zeros(3)
    path = circle_on_plane(c, (0, 0, 1), 0.2, u_axis=(0, 1, 0), start_angle=math.pi / 2, turns=0.5)
    np.testing.assert_allclose(path(0.0), [-0.2, 0.0, 0.0], atol=1e-15)  # u = y, v = -x
    np.testing.assert_allclose(path(1.0), [0.2, 0.0, 0.0], atol=1e-15)  # half a turn
    assert _speed(path, 0.3) == pytest.approx(math.pi * 0.2, rel=1e-8)


@pytest.mark.parametrize("turns", [1.0, 2.5])
def test_circle_is_arc_length_parametrised(turns: float) -> None:
    r = 0.1
    path = circle_on_plane((0, 0, 0.4), (0, 0, 1), r, turns=turns)
    expected = 2 * math.pi * r * turns  # |dp/ds| = total length
    for s in S[::10]:
        assert _speed(path, float(s)) == pytest.approx(expected, rel=1e-8)


# ---------------------------------------------------------------------- raster
def test_raster_lies_on_its_plane_and_has_its_strokes() -> None:
    o = np.array([0.4, -0.1, 0.3])
    n = np.array([0.0, 0.6, 0.8])
    L, a, lines = 0.2, 0.04, 4
    path = raster_on_plane(o, n, (1, 0, 0), L, a, lines)
    plane = Plane(o, n)
    for s in S:
        assert abs(_value(plane, path(float(s)))) <= 1e-12
    d = np.array([1.0, 0.0, 0.0])
    w = np.cross(n, d)
    bps = path.breakpoints
    assert len(bps) == 2 * lines - 2
    ends = [0.0, *bps, 1.0]
    total = lines * L + (lines - 1) * math.pi * a / 2
    # stroke k runs from ends[2k] to ends[2k+1]: length L along +-d, offset k a along w
    for k in range(lines):
        p_start, p_end = path(ends[2 * k]), path(ends[2 * k + 1])
        assert np.linalg.norm(p_end - p_start) == pytest.approx(L, abs=1e-12)
        direction = d if k % 2 == 0 else -d
        np.testing.assert_allclose((p_end - p_start) / L, direction, atol=1e-12)
        assert float((p_start - o) @ w) == pytest.approx(k * a, abs=1e-12)  # spacing
        assert (ends[2 * k + 1] - ends[2 * k]) * total == pytest.approx(L, rel=1e-12)
        mid = path(0.5 * (ends[2 * k] + ends[2 * k + 1]))  # straight: mid-point on the chord
        np.testing.assert_allclose(mid, 0.5 * (p_start + p_end), atol=1e-12)
    # U-turns: half circles of diameter a (length pi a / 2)
    for k in range(lines - 1):
        s0, s1 = ends[2 * k + 1], ends[2 * k + 2]
        assert (s1 - s0) * total == pytest.approx(math.pi * a / 2, rel=1e-12)
        centre = 0.5 * (path(s0) + path(s1))
        for s in np.linspace(s0, s1, 9):
            assert np.linalg.norm(path(float(s)) - centre) == pytest.approx(a / 2, abs=1e-12)


def test_raster_is_c1_at_its_joints_and_arc_length_parametrised() -> None:
    L, a, lines = 0.15, 0.05, 3
    path = raster_on_plane((0, 0, 0), (0, 0, 1), (1, 0, 0), L, a, lines)
    total = lines * L + (lines - 1) * math.pi * a / 2
    for s in S[::5]:
        if min(abs(float(s) - b) for b in path.breakpoints) > 2 * H:
            assert _speed(path, float(s)) == pytest.approx(total, rel=1e-8)
    for b in path.breakpoints:
        left, right = _tangent(path, b, -1.0), _tangent(path, b, 1.0)
        # C1: the same tangent from both sides. One-sided second-order differences with
        # step h = 1e-5: truncation h^2 |p'''| / 3 with |p'''| = total^3 / (a / 2)^2 on a
        # turn (~1e-8 total here), round-off ~eps / h ~ 2e-11: 1e-6 relative is ample.
        assert np.linalg.norm(left - right) <= 1e-6 * total
        assert np.linalg.norm(left) == pytest.approx(total, rel=1e-6)


# ---------------------------------------------------------------------- sphere, cylinder
def test_latitude_circle_on_its_sphere() -> None:
    c, R, th = np.array([0.5, 0.1, 0.2]), 0.3, math.pi / 5
    axis = np.array([0.0, 1.0, 1.0]) / math.sqrt(2)
    path = latitude_circle(c, R, th, axis=axis, start_angle=0.7, turns=1.5)
    sphere = Sphere(c, R)
    for s in S:
        p = path(float(s))
        assert abs(_value(sphere, p)) <= 1e-12
        cos = float((p - c) @ axis) / R
        assert math.acos(min(1.0, cos)) == pytest.approx(th, abs=1e-12)  # the latitude
    speed = 2 * math.pi * R * math.sin(th) * 1.5
    for s in S[::20]:
        assert _speed(path, float(s)) == pytest.approx(speed, rel=1e-8)


def test_spiral_on_its_sphere_between_its_polar_angles() -> None:
    c, R = np.zeros(3), 0.25
    path = spiral_on_sphere(c, R, 0.2, 1.0, 3.0)
    sphere = Sphere(c, R)
    for s in S:
        assert abs(_value(sphere, path(float(s)))) <= 1e-12
    z = np.array([0.0, 0.0, 1.0])
    assert math.acos(float(path(0.0) @ z) / R) == pytest.approx(0.2, abs=1e-12)
    assert math.acos(float(path(1.0) @ z) / R) == pytest.approx(1.0, abs=1e-12)
    polar = [math.acos(float(path(float(s)) @ z) / R) for s in S]
    np.testing.assert_allclose(polar, 0.2 + 0.8 * S, atol=1e-7)  # linear in s


def test_line_on_its_cylinder() -> None:
    point, axis, R = np.array([0.3, 0.0, 0.1]), np.array([0.0, 0.0, 1.0]), 0.2
    path = line_on_cylinder(point, axis, R, 0.4, -0.1, 0.3)
    cyl = Cylinder(point, axis, R)
    for s in S:
        assert abs(_value(cyl, path(float(s)))) <= 1e-12
    assert float((path(0.0) - point) @ axis) == pytest.approx(-0.1, abs=1e-15)
    assert float((path(1.0) - point) @ axis) == pytest.approx(0.3, abs=1e-15)
    for s in S[::20]:
        assert _speed(path, float(s)) == pytest.approx(0.4, rel=1e-8)


# ---------------------------------------------------------------------- bad inputs
BAD: list[tuple[str, Callable[[], object]]] = [
    ("radius", lambda: circle_on_plane((0, 0, 0), (0, 0, 1), 0.0)),
    ("normal", lambda: circle_on_plane((0, 0, 0), (0, 0, 0), 0.1)),
    ("u_axis", lambda: circle_on_plane((0, 0, 0), (0, 0, 1), 0.1, u_axis=(0, 0, 2))),
    ("lines", lambda: raster_on_plane((0, 0, 0), (0, 0, 1), (1, 0, 0), 0.1, 0.02, 0)),
    ("direction", lambda: raster_on_plane((0, 0, 0), (0, 0, 1), (0, 0, 1), 0.1, 0.02, 2)),
    ("spacing", lambda: raster_on_plane((0, 0, 0), (0, 0, 1), (1, 0, 0), 0.1, -0.02, 2)),
    ("length", lambda: raster_on_plane((0, 0, 0), (0, 0, 1), (1, 0, 0), 0.0, 0.02, 2)),
    ("radius", lambda: latitude_circle((0, 0, 0), -0.3, 0.5)),
    ("axis", lambda: latitude_circle((0, 0, 0), 0.3, 0.5, axis=(0, 0, 0))),
    ("radius", lambda: spiral_on_sphere((0, 0, 0), 0.0, 0.1, 1.0, 2.0)),
    ("radius", lambda: line_on_cylinder((0, 0, 0), (0, 0, 1), 0.0, 0.0, 0.0, 1.0)),
    ("callable", lambda: Path(42)),  # type: ignore[arg-type]
    ("breakpoints", lambda: Path(lambda s: np.zeros(3), breakpoints=(0.5, 1.0))),
    ("3 finite", lambda: Path(lambda s: np.zeros(2))(0.5)),
    ("3 finite", lambda: Path(lambda s: np.full(3, np.nan))(0.5)),
]


@pytest.mark.parametrize(("word", "make"), BAD, ids=[f"{w}-{i}" for i, (w, _) in enumerate(BAD)])
def test_bad_inputs_raise_invalid_reference_error(word: str, make: Callable[[], object]) -> None:
    with pytest.raises(InvalidReferenceError, match=word):
        make()


# ---------------------------------------------------------------------- pickling
BUILT: dict[str, Callable[[], Path]] = {
    "circle": lambda: circle_on_plane((0.1, 0.2, 0.3), (0.1, 0.2, 1.0), 0.2, turns=1.5),
    "raster": lambda: raster_on_plane((0, 0, 0), (0, 0, 1), (1, 0.2, 0), 0.3, 0.05, 4),
    "latitude": lambda: latitude_circle((0.1, 0.0, 0.2), 0.3, 0.7, start_angle=0.2),
    "spiral": lambda: spiral_on_sphere((0, 0, 0), 0.4, 0.2, 1.1, 3.0),
    "line": lambda: line_on_cylinder((0, 0, 0), (0, 1, 1), 0.2, 0.4, -0.1, 0.3),
}


@pytest.mark.parametrize("kind", sorted(BUILT))
def test_a_built_path_pickles_to_the_same_points(kind: str) -> None:
    """A path goes to process-pool workers with its task (the standard pickle, no closures)."""
    path = BUILT[kind]()
    copy = pickle.loads(pickle.dumps(path))
    assert copy.breakpoints == path.breakpoints and repr(copy) == repr(path)
    np.testing.assert_array_equal([copy(float(s)) for s in S], [path(float(s)) for s in S])
