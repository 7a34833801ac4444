"""Geometric paths on surfaces for the common jobs (polishing, sanding, scanning, wiping).

A path maps ``s in [0, 1]`` to a point (m) expressed in the surface's frame: the world for
a fixed surface, the moving frame for a :class:`~motionforce.constraints.Moving` one. A
:class:`~motionforce.task_space.TaskReference` times it with a
:class:`~motionforce.timing.TimeScaling`. Every helper here lies exactly on the matching
built-in surface (tested).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence

import numpy as np

from ._validation import FloatArray, as_array, as_int, as_real, as_scalar, as_vector
from .errors import InvalidReferenceError

#: A 3-vector argument: a sequence of floats or a numpy array.
Vec3 = Sequence[float] | FloatArray

__all__ = [
    "Path",
    "circle_on_plane",
    "latitude_circle",
    "line_on_cylinder",
    "raster_on_plane",
    "spiral_on_sphere",
]


class Path:
    """A point path ``p(s)``, ``s in [0, 1]`` (m, in the surface's frame).

    Args:
        fn: ``s -> (3,)`` position.
        breakpoints: interior values of ``s`` where the path's curvature jumps (the
            reference generator keeps its finite-difference stencils off them).
        name: for messages.
    """

    def __init__(
        self,
        fn: Callable[[float], FloatArray],
        *,
        breakpoints: Sequence[float] = (),
        name: str = "path",
    ) -> None:
        if not callable(fn):
            raise InvalidReferenceError(f"path function must be callable s -> (3,), got {fn!r}.")
        self._fn = fn
        bps = sorted(as_real(b, "breakpoint", error=InvalidReferenceError) for b in breakpoints)
        if any(not 0.0 < b < 1.0 for b in bps):
            raise InvalidReferenceError(
                f"breakpoints must lie in (0, 1) (the path parameter s), got {bps}."
            )
        self._bps = tuple(bps)
        self.name = name

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return self._bps

    def __call__(self, s: float) -> FloatArray:
        s = as_real(s, "s", error=InvalidReferenceError)
        return as_array(
            self._fn(s),
            (3,),
            f"{self.name}'s point at s = {s}",
            error=InvalidReferenceError,
            hint="A path returns 3 finite coordinates (m) for every s in [0, 1].",
        )

    def __repr__(self) -> str:
        return f"Path({self.name})"


def _frame(normal: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """An orthonormal ``(u, v, n)``, right-handed, with ``u`` from the least-aligned axis."""
    n = normal / np.linalg.norm(normal)
    e = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = e - (e @ n) * n
    u /= np.linalg.norm(u)
    return u, np.cross(n, u), n


def _unit(vec: Vec3, name: str) -> FloatArray:
    v = as_vector(vec, 3, name)
    nrm = float(np.linalg.norm(v))
    if nrm < 1e-12:
        raise InvalidReferenceError(
            f"{name} must be a non-zero 3-vector, got {v.tolist()}; e.g. (0, 0, 1)."
        )
    return v / nrm


def _positive(x: float, name: str) -> float:
    val = as_scalar(x, name)
    if val <= 0:
        raise InvalidReferenceError(f"{name} must be > 0 (m), got {x!r}; pass a length in m.")
    return val


def circle_on_plane(
    center: Vec3,
    normal: Vec3,
    radius: float,
    *,
    start_angle: float = 0.0,
    turns: float = 1.0,
    u_axis: Vec3 | None = None,
) -> Path:
    """A circle of ``radius`` (m) about ``center`` in the plane with ``normal``.

    ``p(s) = c + r (cos th u + sin th v)``, ``th = start_angle + 2 pi turns s``; ``u`` is
    ``u_axis`` projected on the plane (default: the world axis least aligned with the
    normal), ``v = n x u`` (counter-clockwise seen from the normal's side).
    """
    c = as_vector(center, 3, "center")
    n = _unit(normal, "normal")
    r = _positive(radius, "radius")
    if u_axis is None:
        u, v, _ = _frame(n)
    else:
        a = _unit(u_axis, "u_axis")
        u = a - (a @ n) * n
        if np.linalg.norm(u) < 1e-9:
            raise InvalidReferenceError(
                f"u_axis {np.asarray(u_axis).tolist()} must not be parallel to the normal "
                f"{n.tolist()}; give a direction in the plane."
            )
        u /= np.linalg.norm(u)
        v = np.cross(n, u)
    th0, k = float(start_angle), 2.0 * math.pi * float(turns)
    fn = functools.partial(_circle_point, c, r, u, v, th0, k)
    return Path(fn, name=f"circle r={r} m on plane")


def raster_on_plane(
    origin: Vec3,
    normal: Vec3,
    direction: Vec3,
    length: float,
    spacing: float,
    lines: int,
) -> Path:
    """A zig-zag (raster) pattern: ``lines`` strokes of ``length`` (m) along ``direction``,
    ``spacing`` (m) apart, joined by half-circle U-turns of diameter ``spacing``.

    Parameterised by arc length, so a time scaling gives a constant speed in the cruise
    phase; the curvature jumps where strokes meet turns (listed as breakpoints).
    """
    o = as_vector(origin, 3, "origin")
    n = _unit(normal, "normal")
    d0 = _unit(direction, "direction")
    d = d0 - (d0 @ n) * n
    if np.linalg.norm(d) < 1e-9:
        raise InvalidReferenceError(
            f"direction {np.asarray(direction).tolist()} must not be parallel to the normal "
            f"{n.tolist()}; give a direction in the plane."
        )
    d /= np.linalg.norm(d)
    w = np.cross(n, d)  # step direction
    L = _positive(length, "length")
    a = _positive(spacing, "spacing")
    lines = as_int(lines, "lines", minimum=1, error=InvalidReferenceError)
    turn = math.pi * a / 2.0
    seg = [L if i % 2 == 0 else turn for i in range(2 * lines - 1)]
    total = float(sum(seg))
    edges = np.concatenate([[0.0], np.cumsum(seg)])
    fn = functools.partial(_raster_point, o, d, w, L, a, total, edges, len(seg))
    bps = [float(e / total) for e in edges[1:-1]]
    return Path(fn, breakpoints=bps, name=f"raster {lines} x {L} m")


def latitude_circle(
    center: Vec3,
    radius: float,
    polar_angle: float,
    *,
    axis: Vec3 = (0.0, 0.0, 1.0),
    start_angle: float = 0.0,
    turns: float = 1.0,
) -> Path:
    """A latitude circle on the sphere (``center``, ``radius``): the points at angle
    ``polar_angle`` (rad) from ``axis``, swept ``turns`` times from ``start_angle``."""
    c = as_vector(center, 3, "center")
    R = _positive(radius, "radius")
    ax = _unit(axis, "axis")
    u, v, n = _frame(ax)
    th = as_scalar(polar_angle, "polar_angle")
    ph0, k = float(start_angle), 2.0 * math.pi * float(turns)
    fn = functools.partial(_sphere_point, c, R, u, v, n, th, 0.0, ph0, k)
    return Path(fn, name=f"latitude {th:.3g} rad on sphere r={R} m")


def spiral_on_sphere(
    center: Vec3,
    radius: float,
    polar_start: float,
    polar_end: float,
    turns: float,
    *,
    axis: Vec3 = (0.0, 0.0, 1.0),
    start_angle: float = 0.0,
) -> Path:
    """A spherical spiral: the polar angle goes linearly from ``polar_start`` to
    ``polar_end`` (rad) while the azimuth makes ``turns`` turns."""
    c = as_vector(center, 3, "center")
    R = _positive(radius, "radius")
    u, v, n = _frame(_unit(axis, "axis"))
    a0, a1 = as_scalar(polar_start, "polar_start"), as_scalar(polar_end, "polar_end")
    ph0, k = float(start_angle), 2.0 * math.pi * float(turns)
    fn = functools.partial(_sphere_point, c, R, u, v, n, a0, a1 - a0, ph0, k)
    return Path(fn, name="spiral on sphere")


def line_on_cylinder(
    point: Vec3,
    axis: Vec3,
    radius: float,
    angle: float,
    start: float,
    end: float,
) -> Path:
    """A straight line on the cylinder (``point`` on its axis, ``axis``, ``radius``): the
    generatrix at ``angle`` (rad) around the axis, from ``start`` to ``end`` (m along the axis)."""
    p0 = as_vector(point, 3, "point")
    R = _positive(radius, "radius")
    u, v, n = _frame(_unit(axis, "axis"))
    ang = as_scalar(angle, "angle")
    a, b = as_scalar(start, "start"), as_scalar(end, "end")
    radial = R * (math.cos(ang) * u + math.sin(ang) * v)
    fn = functools.partial(_line_point, p0 + radial, n, a, b)
    return Path(fn, name=f"line on cylinder r={R} m")


# the paths' point functions (module level, so that a Path pickles)
def _circle_point(
    c: FloatArray, r: float, u: FloatArray, v: FloatArray, th0: float, k: float, s: float
) -> FloatArray:
    th = th0 + k * s
    return c + r * (math.cos(th) * u + math.sin(th) * v)


def _raster_point(
    o: FloatArray,
    d: FloatArray,
    w: FloatArray,
    L: float,
    a: float,
    total: float,
    edges: FloatArray,
    pieces: int,
    s: float,
) -> FloatArray:
    x = min(max(s, 0.0), 1.0) * total
    i = min(int(np.searchsorted(edges, x, side="right")) - 1, pieces - 1)
    xi = x - edges[i]
    k = i // 2  # stroke index before this piece
    start = o + k * a * w + (L * d if k % 2 == 0 else np.zeros(3))
    if i % 2 == 0:  # stroke k, forward for even k
        sign = 1.0 if k % 2 == 0 else -1.0
        base = o + k * a * w + (np.zeros(3) if k % 2 == 0 else L * d)
        out: FloatArray = base + sign * xi * d
        return out
    # U-turn after stroke k: centre half a spacing over, turning by pi
    phi = xi / (a / 2.0)
    ahead = d if k % 2 == 0 else -d
    centre = start + 0.5 * a * w
    out = centre - 0.5 * a * math.cos(phi) * w + 0.5 * a * math.sin(phi) * ahead
    return out


def _sphere_point(
    c: FloatArray,
    R: float,
    u: FloatArray,
    v: FloatArray,
    n: FloatArray,
    th0: float,
    dth: float,
    ph0: float,
    k: float,
    s: float,
) -> FloatArray:
    """The point at polar angle ``th0 + dth s`` (rad) and azimuth ``ph0 + k s`` on the
    sphere (``c``, ``R``) with axes ``u, v, n``."""
    th = th0 + dth * s
    ph = ph0 + k * s
    return c + R * (math.sin(th) * (math.cos(ph) * u + math.sin(ph) * v) + math.cos(th) * n)


def _line_point(base: FloatArray, n: FloatArray, a: float, b: float, s: float) -> FloatArray:
    out: FloatArray = base + (a + (b - a) * s) * n
    return out
