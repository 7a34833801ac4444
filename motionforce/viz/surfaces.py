"""Meshcat drawings of contact constraints: one :class:`SurfacePart` per drawn surface.

:func:`surface_parts` walks a constraint and returns what to draw (all in metres, world
frame):

* :class:`~motionforce.constraints.Plane`: a square patch (a thin box whose top face is
  the plane), centred on the anchor points projected on the plane;
* :class:`~motionforce.constraints.Sphere`: the sphere; translucent when the tool is
  ``"inside"`` (so the robot inside stays visible);
* :class:`~motionforce.constraints.Cylinder`: a finite piece of the infinite cylinder,
  centred on the anchor points projected on its axis; translucent ``"inside"``;
* :class:`~motionforce.constraints.Circle`: the curve as a thin tube in its coordinate
  plane;
* :class:`~motionforce.constraints.Stack` (and so
  :class:`~motionforce.constraints.FlatFaceOnPlane`): the drawings of its parts;
  orientation rows (:class:`~motionforce.constraints.AxisAlignment`,
  :class:`~motionforce.constraints.FixedOrientation`) have no surface and draw nothing;
* :class:`~motionforce.constraints.Moving`: the inner constraint's drawing in the surface
  frame, placed in the world by ``motion.placement(t)`` (nested motions compose, outermost
  first), so it can be animated;
* :class:`~motionforce.constraints.FunctionConstraint` and any other constraint: each
  surface (unilateral) row's zero set, sampled near the anchor points by
  :func:`sample_zero_set`.

**Sampling a zero set** (:func:`sample_zero_set`). Given anchor points ``p_k`` (e.g. the
end-effector path) and a scalar ``h(p)``:

1. the mean direction ``n`` of ``grad h`` at (up to 25 of) the anchor points, by central
   differences (step 1e-4 m);
2. a grid of ``resolution x resolution`` nodes on the plane through the anchors' centroid
   orthogonal to ``n``, covering the anchors' extent plus a margin;
3. at each node ``x0``, solve ``h(x0 + s n) = 0`` for the offset ``s`` along ``n`` by a
   secant iteration (at most 30 steps, stopping when the step is below 1e-9 m), marching
   over the grid so that each solve starts from its neighbour's solution;
4. keep nodes whose solution converged with ``|s| <= max_offset``, and join the cells whose
   corners all converged into triangles.

Limits of the method: the drawn surface is the part of the zero set that is a graph over
the grid plane near the anchors (one crossing along ``n``); folds and overhangs relative
to ``n`` are missed or drawn as holes, features smaller than a grid cell are smoothed away,
and far from the anchors (beyond the margin) nothing is drawn. ``h`` is evaluated with the
rotation given (default identity) and at one time ``t``; a surface whose shape changes with
time is drawn as it is at ``t`` (a rigid motion is animated through ``Moving`` instead).

Colours: surfaces are drawn steel blue-grey (``SURFACE_COLOR``), opaque except where
stated above.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import meshcat.geometry as mg
import numpy as np
import pinocchio as pin

from .._validation import FloatArray, as_int
from ..constraints import (
    AxisAlignment,
    Circle,
    Constraint,
    Cylinder,
    FixedOrientation,
    Moving,
    Plane,
    Sphere,
    Stack,
)
from ..constraints.motion import RigidMotion
from ..errors import ConstraintError, ShapeError
from .server import VisualizationError

__all__ = [
    "SURFACE_COLOR",
    "SurfacePart",
    "mesh_geometry",
    "sample_zero_set",
    "surface_parts",
    "tube_mesh",
]

#: Colour of surfaces (0xRRGGBB): steel blue-grey.
SURFACE_COLOR = 0x7A93B0
#: Opacity of surfaces drawn translucent (the tool inside a sphere or a cylinder, sampled).
TRANSLUCENT_OPACITY = 0.35
#: Thickness of the box that draws a plane patch (m); its top face is the plane.
PLANE_THICKNESS = 0.004


@dataclass(frozen=True)
class SurfacePart:
    """One drawn surface.

    Attributes:
        name: node name under the scene's ``surface`` node (unique within a scene).
        kind: ``"plane"``, ``"sphere"``, ``"cylinder"``, ``"circle"`` or ``"sampled"``.
        geometry: the meshcat geometry, in the part's local frame.
        material: the meshcat material.
        local: 4 x 4 placement of the geometry in the surface frame (the world for a
            fixed surface).
        motions: the rigid motions carrying the surface frame, outermost first (empty for
            a fixed surface).
    """

    name: str
    kind: str
    geometry: Any
    material: Any
    local: FloatArray
    motions: tuple[RigidMotion, ...] = ()

    @property
    def is_moving(self) -> bool:
        return bool(self.motions)

    def placement(self, t: float) -> FloatArray:
        """4 x 4 world placement of the geometry at time ``t`` (s)."""
        T = np.eye(4)
        for motion in self.motions:
            T = T @ motion.placement(t).homogeneous
        result: FloatArray = T @ self.local
        return result


class _NormalMeshGeometry(mg.Geometry):
    """A triangle mesh with per-vertex normals (three.js ``BufferGeometry``)."""

    def __init__(self, vertices: FloatArray, faces: Any, normals: FloatArray) -> None:
        super().__init__()
        self.vertices = np.asarray(vertices, dtype=np.float32)
        self.faces = np.asarray(faces, dtype=np.uint32)
        self.normals = np.asarray(normals, dtype=np.float32)

    def lower(self, object_data: Any) -> dict[str, Any]:
        return {
            "uuid": self.uuid,
            "type": "BufferGeometry",
            "data": {
                "attributes": {
                    "position": mg.pack_numpy_array(self.vertices.T),
                    "normal": mg.pack_numpy_array(self.normals.T),
                },
                "index": mg.pack_numpy_array(self.faces.T),
            },
        }


def mesh_geometry(vertices: Any, faces: Any) -> Any:
    """A meshcat geometry of a triangle mesh with area-weighted vertex normals.

    Args:
        vertices: (V, 3) positions (m).
        faces: (F, 3) vertex indices, counter-clockwise seen from the front side.
    """
    V = np.asarray(vertices, dtype=float)
    F = np.asarray(faces, dtype=np.int64)
    if V.ndim != 2 or V.shape[1] != 3 or F.ndim != 2 or F.shape[1] != 3:
        raise ShapeError(
            f"mesh_geometry needs (V, 3) vertices and (F, 3) faces, got {V.shape} and "
            f"{F.shape}. Pass vertex positions in metres and integer vertex indices, one row "
            "per triangle."
        )
    normals = np.zeros_like(V)
    if len(F):
        cross = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
        for k in range(3):
            np.add.at(normals, F[:, k], cross)
    norm = np.linalg.norm(normals, axis=1)
    normals[norm > 0] /= norm[norm > 0, None]
    return _NormalMeshGeometry(V, F, normals)


def _orthonormal(n: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors ``u, v`` with ``(u, v, n)`` right-handed and orthonormal."""
    k = int(np.argmin(np.abs(n)))
    e = np.zeros(3)
    e[k] = 1.0
    u = e - (e @ n) * n
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def tube_mesh(
    points: Any, radius: float, *, closed: bool = False, sides: int = 12
) -> tuple[FloatArray, FloatArray]:
    """Vertices and faces of a tube of ``radius`` (m) around a polyline (N, 3).

    Returns:
        ``(vertices (N * sides, 3), faces (F, 3))``.
    """
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3 or len(P) < 2:
        raise ShapeError(
            f"tube_mesh needs (N >= 2, 3) points, got shape {P.shape}. Pass at least two "
            "positions in metres, one row per point."
        )
    n = len(P)
    tangents = np.empty_like(P)
    if closed:
        tangents[:] = np.roll(P, -1, axis=0) - np.roll(P, 1, axis=0)
    else:
        tangents[1:-1] = P[2:] - P[:-2]
        tangents[0] = P[1] - P[0]
        tangents[-1] = P[-1] - P[-2]
    tangents /= np.maximum(np.linalg.norm(tangents, axis=1), 1e-12)[:, None]
    # parallel-transported normal: no twist along the tube
    u, _ = _orthonormal(tangents[0])
    ring = np.linspace(0.0, 2.0 * math.pi, sides, endpoint=False)
    verts = np.empty((n, sides, 3))
    for i in range(n):
        t = tangents[i]
        u = u - (u @ t) * t
        u /= max(float(np.linalg.norm(u)), 1e-12)
        w = np.cross(t, u)
        verts[i] = P[i] + radius * (np.cos(ring)[:, None] * u + np.sin(ring)[:, None] * w)
    faces = []
    segs = n if closed else n - 1
    for i in range(segs):
        j = (i + 1) % n
        for k in range(sides):
            a, b = i * sides + k, i * sides + (k + 1) % sides
            c, d = j * sides + k, j * sides + (k + 1) % sides
            faces.append((a, c, b))
            faces.append((b, c, d))
    return verts.reshape(-1, 3), np.array(faces, dtype=np.int64)


def _rotation_y_to(d: FloatArray) -> FloatArray:
    """A rotation taking the y axis to the unit vector ``d`` (meshcat cylinders lie on y)."""
    q = pin.Quaternion.FromTwoVectors(np.array([0.0, 1.0, 0.0]), d)
    R: FloatArray = q.toRotationMatrix()
    return R


def _rotation_z_to(d: FloatArray) -> FloatArray:
    q = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), d)
    R: FloatArray = q.toRotationMatrix()
    return R


def _homogeneous(R: FloatArray, p: FloatArray) -> FloatArray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def _material(opacity: float = 1.0, color: int = SURFACE_COLOR) -> Any:
    return mg.MeshPhongMaterial(color=color, opacity=opacity, side=2, reflectivity=0.3)


class _Builder:
    def __init__(
        self,
        points: FloatArray | None,
        times: FloatArray | None,
        t: float,
        extent: float | None,
        rotation: FloatArray,
        resolution: int,
    ) -> None:
        self.points = points
        self.times = times
        self.t = t
        self.extent = extent
        self.rotation = rotation
        self.resolution = resolution
        self.parts: list[SurfacePart] = []

    def _local_points(self, motions: tuple[RigidMotion, ...]) -> FloatArray | None:
        """The anchor points in the surface frame of ``motions`` (at their own times)."""
        P = self.points
        if P is None or not motions:
            return P
        out = np.empty_like(P)
        for i, p in enumerate(P):
            ti = self.t if self.times is None else float(self.times[i])
            T = np.eye(4)
            for motion in motions:
                T = T @ motion.placement(ti).homogeneous
            out[i] = T[:3, :3].T @ (p - T[:3, 3])
        return out

    def add(self, kind: str, geometry: Any, material: Any, local: FloatArray, motions: Any) -> None:
        name = f"{kind}_{len(self.parts)}"
        self.parts.append(SurfacePart(name, kind, geometry, material, local, tuple(motions)))

    def walk(self, c: Constraint, motions: tuple[RigidMotion, ...]) -> None:
        if isinstance(c, Moving):
            self.walk(c.constraint, (*motions, c.motion))
        elif isinstance(c, Stack):
            for part in c.constraints:
                self.walk(part, motions)
        elif isinstance(c, (AxisAlignment, FixedOrientation)):
            return
        elif isinstance(c, Plane):
            self.plane(c, motions)
        elif isinstance(c, Sphere):
            opacity = TRANSLUCENT_OPACITY if c.side == "inside" else 1.0
            local = _homogeneous(np.eye(3), c.center)
            self.add("sphere", mg.Sphere(c.radius), _material(opacity), local, motions)
        elif isinstance(c, Cylinder):
            self.cylinder(c, motions)
        elif isinstance(c, Circle):
            self.circle(c, motions)
        else:
            self.sampled(c, motions)

    def plane(self, c: Plane, motions: tuple[RigidMotion, ...]) -> None:
        n = c.normal
        P = self._local_points(motions)
        anchor = c.point if P is None or len(P) == 0 else P.mean(axis=0)
        centre = anchor - float(n @ (anchor - c.point)) * n
        if self.extent is not None:
            size = self.extent
        else:
            radial = 0.0
            if P is not None and len(P):
                d = P - centre
                d -= np.outer(d @ n, n)
                radial = float(np.max(np.linalg.norm(d, axis=1)))
            size = max(0.6, 2.0 * radial + 0.3)
        R = _rotation_z_to(n)
        local = _homogeneous(R, centre - 0.5 * PLANE_THICKNESS * n)
        box = mg.Box([size, size, PLANE_THICKNESS])
        self.add("plane", box, _material(), local, motions)

    def cylinder(self, c: Cylinder, motions: tuple[RigidMotion, ...]) -> None:
        a = c.axis
        P = self._local_points(motions)
        if P is None or len(P) == 0:
            mid, along = 0.0, 0.0
        else:
            s = (P - c.point) @ a
            mid, along = float(0.5 * (s.min() + s.max())), float(np.ptp(s))
        length = self.extent if self.extent is not None else max(along + 4.0 * c.radius, 0.4)
        local = _homogeneous(_rotation_y_to(a), c.point + mid * a)
        opacity = TRANSLUCENT_OPACITY if c.side == "inside" else 1.0
        self.add("cylinder", mg.Cylinder(length, c.radius), _material(opacity), local, motions)

    def circle(self, c: Circle, motions: tuple[RigidMotion, ...]) -> None:
        i, j = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}[c.plane]
        theta = np.linspace(0.0, 2.0 * math.pi, 180, endpoint=False)
        pts = np.zeros((theta.size, 3))
        pts[:, i] = c.center[0] + c.radius * np.cos(theta)
        pts[:, j] = c.center[1] + c.radius * np.sin(theta)
        P = self._local_points(motions)
        if P is not None and len(P):  # draw the curve at the height of the path
            k = 3 - i - j
            pts[:, k] = float(np.mean(P[:, k]))
        tube = float(np.clip(0.015 * c.radius, 0.003, 0.03))
        V, F = tube_mesh(pts, tube, closed=True)
        self.add("circle", mesh_geometry(V, F), _material(), np.eye(4), motions)

    def sampled(self, c: Constraint, motions: tuple[RigidMotion, ...]) -> None:
        P = self._local_points(motions)
        if P is None or len(P) == 0:
            raise ConstraintError(
                f"cannot draw {c!r}: its zero set is sampled near anchor points (the "
                "end-effector path); pass points= (e.g. log.position) to the Scene."
            )
        R = self.rotation
        t = self.t
        for row, surface in enumerate(c.unilateral):
            if not surface:
                continue

            def h(p: FloatArray, row: int = row) -> float:
                return float(c.value(pin.SE3(R, np.asarray(p, dtype=float)), t)[row])

            mesh = sample_zero_set(h, P, resolution=self.resolution, extent=self.extent)
            if mesh is None:
                continue
            V, F = mesh
            self.add(
                "sampled",
                mesh_geometry(V, F),
                _material(0.75),
                np.eye(4),
                motions,
            )


def sample_zero_set(
    h: Callable[[FloatArray], float],
    points: Any,
    *,
    resolution: int = 41,
    extent: float | None = None,
    margin: float | None = None,
    max_offset: float | None = None,
) -> tuple[FloatArray, FloatArray] | None:
    """Triangles of the zero set of a scalar ``h(p)`` near anchor points (see module doc).

    Args:
        h: scalar function of a position (m, world frame).
        points: (N, 3) anchor points near (or on) the zero set.
        resolution: grid nodes per side (>= 2).
        extent: side of the square grid (m); default the anchors' extent plus twice
            ``margin``.
        margin: added around the anchors (m); default ``max(0.1, 0.25 * span)``.
        max_offset: largest accepted ``|s|`` along the normal (m), which keeps the march
            from jumping to a distant sheet; default the grid side, at least 0.5 m.

    Returns:
        ``(vertices (V, 3), faces (F, 3))``, or None when no cell converged.
    """
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(P) == 0:
        raise ShapeError(
            "sample_zero_set needs at least one anchor point, got none. Pass points near the "
            "surface in metres, e.g. log.position."
        )
    res = as_int(
        resolution, "resolution", minimum=2, what="grid nodes per side", example=41,
        error=VisualizationError,
    )  # fmt: skip
    step = 1e-4
    sel = P[np.unique(np.linspace(0, len(P) - 1, min(len(P), 25)).round().astype(int))]
    grads = np.zeros((len(sel), 3))
    for k, p in enumerate(sel):
        for a in range(3):
            e = np.zeros(3)
            e[a] = step
            grads[k, a] = (h(p + e) - h(p - e)) / (2.0 * step)
    norms = np.linalg.norm(grads, axis=1)
    good = norms > 1e-12
    n = (grads[good] / norms[good, None]).mean(axis=0) if np.any(good) else np.zeros(3)
    n = n / np.linalg.norm(n) if np.linalg.norm(n) > 1e-9 else np.array([0.0, 0.0, 1.0])
    u, v = _orthonormal(n)
    c = P.mean(axis=0)
    a, b = (P - c) @ u, (P - c) @ v
    span = max(float(np.ptp(a)), float(np.ptp(b)))
    pad = max(0.1, 0.25 * span) if margin is None else float(margin)
    side = span + 2.0 * pad if extent is None else float(extent)
    limit = max(side, 0.5) if max_offset is None else float(max_offset)
    a0, b0 = 0.5 * (a.min() + a.max()), 0.5 * (b.min() + b.max())
    ga = a0 + np.linspace(-0.5 * side, 0.5 * side, res)
    gb = b0 + np.linspace(-0.5 * side, 0.5 * side, res)
    offsets = np.full((res, res), np.nan)
    start = 0.0
    for i in range(res):
        cols = range(res) if i % 2 == 0 else range(res - 1, -1, -1)  # boustrophedon march
        for j in cols:
            x0 = c + ga[i] * u + gb[j] * v

            def along(s: float, x0: FloatArray = x0) -> float:
                return h(x0 + s * n)

            s = _secant(along, start, 1e-3 * max(side, 0.01), limit)
            if s is not None:
                offsets[i, j] = s
                start = s
    ok = np.isfinite(offsets)
    if not np.any(ok):
        return None
    index = -np.ones((res, res), dtype=np.int64)
    index[ok] = np.arange(int(ok.sum()))
    verts = np.array([c + ga[i] * u + gb[j] * v + offsets[i, j] * n for i, j in np.argwhere(ok)])
    faces: list[tuple[int, int, int]] = []
    for i in range(res - 1):
        for j in range(res - 1):
            q00, q10, q01, q11 = index[i, j], index[i + 1, j], index[i, j + 1], index[i + 1, j + 1]
            for tri in ((q00, q10, q11), (q00, q11, q01)):
                if min(tri) >= 0:
                    faces.append((int(tri[0]), int(tri[1]), int(tri[2])))
    if not faces:
        return None
    return verts, np.array(faces, dtype=np.int64)


def _secant(g: Callable[[float], float], s0: float, ds: float, limit: float) -> float | None:
    """A root of ``g`` near ``s0`` by the secant method, or None (no convergence / too far)."""
    try:
        g0 = g(s0)
        s1 = s0 + ds
        g1 = g(s1)
        for _ in range(30):
            if not (math.isfinite(g0) and math.isfinite(g1)):
                return None
            if g1 == g0:
                return s1 if g1 == 0.0 else None
            s2 = s1 - g1 * (s1 - s0) / (g1 - g0)
            if not math.isfinite(s2) or abs(s2) > 2.0 * limit:
                return None
            s0, g0 = s1, g1
            s1, g1 = s2, g(s2)
            if abs(s1 - s0) < 1e-9:
                return s1 if abs(s1) <= limit else None
    except (ArithmeticError, ValueError):
        return None
    return None


def surface_parts(
    constraint: Constraint,
    *,
    points: Any | None = None,
    times: Any | None = None,
    t: float = 0.0,
    extent: float | None = None,
    rotation: Any | None = None,
    resolution: int = 41,
) -> list[SurfacePart]:
    """What to draw for ``constraint`` (see the module docstring for each type).

    Args:
        constraint: any :class:`~motionforce.constraints.Constraint`.
        points: (N, 3) anchor points (m, world frame), e.g. the end-effector path: patches
            and pieces are centred on them and sampled surfaces are drawn near them.
        times: (N,) times (s) of ``points``, used to bring them into a moving surface's
            frame; default all ``t``.
        t: the time (s) at which sampled surfaces are evaluated.
        extent: side of plane patches and sampled grids, length of cylinders (m); default
            from the anchor points.
        rotation: end-effector rotation (3 x 3, world) used to evaluate sampled constraints;
            default identity.
        resolution: grid nodes per side of sampled surfaces.

    Raises:
        ConstraintError: a sampled surface without anchor points.
        ShapeError: ``points`` / ``times`` of the wrong shape.
    """
    P = None
    if points is not None:
        P = np.asarray(points, dtype=float)
        if P.ndim != 2 or P.shape[1] != 3:
            raise ShapeError(
                f"points must be an (N, 3) array of positions, got shape {P.shape}. Pass "
                "positions in metres, one row per point (e.g. log.position)."
            )
    T = None
    if times is not None:
        T = np.asarray(times, dtype=float).reshape(-1)
        if P is None or T.shape[0] != P.shape[0]:
            raise ShapeError(
                f"times must have one entry per point: got {T.shape[0]} times for "
                f"{0 if P is None else P.shape[0]} points. Pass the times of the points "
                "(e.g. log.t with log.position), or times=None."
            )
    R = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float).reshape(3, 3)
    builder = _Builder(P, T, float(t), extent, R, resolution)
    builder.walk(constraint, ())
    return builder.parts
