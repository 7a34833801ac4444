"""Force arrows: geometry, colours and placement (the legend of every motionforce view).

Legend:

* **measured** contact force ``omega_c``: solid **red** (``MEASURED_COLOR``), thin;
* **desired** contact force ``omega_cD``: translucent **green** (``DESIRED_COLOR``),
  thicker, drawn as a sleeve around the red arrow so both stay visible when they coincide
  (which is what the controller achieves with an exact model).

Both are the force the end-effector exerts ON the surface (the wrench sign of
:mod:`motionforce.conventions`), drawn with the arrow's TIP at the end-effector origin (the
contact point) and its tail in free space, so the arrow shows the tool pushing on the
surface and is never hidden inside it. Length: ``|f| / newtons_per_metre`` metres
(default :data:`DEFAULT_NEWTONS_PER_METRE` = 20 N per metre of arrow, so 10 N is drawn
0.5 m long). Only the force components of the wrench are drawn (the workspace axes among
``x, y, z``; missing axes are zero); moments are not drawn.

Node layout under an arrow's node (all meshcat paths): the node itself is placed at the
tail with its ``+y`` axis along the force; ``shaft`` is a unit-length cylinder scaled along
``y`` to the shaft length; ``head`` is a cone moved to the end of the shaft.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import meshcat.geometry as mg
import numpy as np
import pinocchio as pin

from .._validation import FloatArray
from ..errors import ShapeError
from .surfaces import mesh_geometry

__all__ = [
    "DEFAULT_NEWTONS_PER_METRE",
    "DESIRED_COLOR",
    "MEASURED_COLOR",
    "ArrowPose",
    "ArrowStyle",
    "arrow_pose",
    "force_vector",
]

#: Colour of the measured force arrow (0xRRGGBB): red.
MEASURED_COLOR = 0xFF0000
#: Colour of the desired force arrow (0xRRGGBB): green.
DESIRED_COLOR = 0x00DD00
#: Default arrow scale: newtons per metre of arrow.
DEFAULT_NEWTONS_PER_METRE = 20.0
#: Arrows shorter than this (m) are collapsed (zero force: nothing drawn).
_MIN_LENGTH = 1e-6


@dataclass(frozen=True)
class ArrowStyle:
    """Look of one arrow.

    Attributes:
        color: 0xRRGGBB.
        radius: shaft radius (m).
        opacity: 1 for solid.
        head_radius: cone base radius (m).
        head_length: cone length (m); shorter arrows shrink the cone.
    """

    color: int
    radius: float
    opacity: float = 1.0
    head_radius: float = 0.0
    head_length: float = 0.0

    @staticmethod
    def measured(radius: float) -> ArrowStyle:
        """Solid red, shaft ``radius``, head 2.5 radii wide and 6 radii long."""
        return ArrowStyle(MEASURED_COLOR, radius, 1.0, 2.5 * radius, 6.0 * radius)

    @staticmethod
    def desired(radius: float) -> ArrowStyle:
        """Translucent green sleeve around a measured arrow of the same ``radius``."""
        return ArrowStyle(DESIRED_COLOR, 1.8 * radius, 0.35, 3.2 * radius, 6.0 * radius)

    def material(self) -> Any:
        """Unlit (``MeshBasicMaterial``): the colour is exact whatever the lights."""
        return mg.MeshBasicMaterial(
            color=self.color, opacity=self.opacity, transparent=self.opacity < 1.0
        )

    def shaft_geometry(self) -> Any:
        """A cylinder of ``radius`` from ``y = 0`` to ``y = 1``."""
        return mesh_geometry(*_frustum(self.radius, self.radius, 1.0))

    def head_geometry(self) -> Any:
        """A cone of ``head_radius`` from ``y = 0`` (base) to ``y = head_length`` (tip)."""
        return mesh_geometry(*_frustum(self.head_radius, 0.0, self.head_length))


def _frustum(r0: float, r1: float, height: float, sides: int = 24) -> tuple[FloatArray, Any]:
    """A closed frustum along ``+y``: radius ``r0`` at ``y = 0``, ``r1`` at ``y = height``."""
    ang = np.linspace(0.0, 2.0 * math.pi, sides, endpoint=False)
    ring = np.column_stack([np.cos(ang), np.zeros(sides), -np.sin(ang)])
    bottom = r0 * ring
    top = r1 * ring + np.array([0.0, height, 0.0])
    verts = np.vstack([bottom, top, [[0.0, 0.0, 0.0]], [[0.0, height, 0.0]]])
    cb, ct = 2 * sides, 2 * sides + 1
    faces = []
    for k in range(sides):
        k1 = (k + 1) % sides
        faces += [(k, k1, sides + k1), (k, sides + k1, sides + k)]
        faces += [(cb, k1, k), (ct, sides + k, sides + k1)]
    return verts, np.array(faces, dtype=np.int64)


@dataclass(frozen=True)
class ArrowPose:
    """Where an arrow is drawn.

    Attributes:
        group: 4 x 4 placement of the arrow node (origin at the tail, ``+y`` along ``f``).
        shaft: shaft length (m).
        head: scale of the cone along ``y`` (1 = full ``head_length``).
        visible: False for a zero force.
    """

    group: FloatArray
    shaft: float
    head: float
    visible: bool

    def shaft_matrix(self) -> FloatArray:
        return np.diag([1.0, max(self.shaft, _MIN_LENGTH), 1.0, 1.0])

    def head_matrix(self) -> FloatArray:
        T = np.diag([1.0, max(self.head, _MIN_LENGTH), 1.0, 1.0])
        T[1, 3] = self.shaft
        return T


def arrow_pose(
    tip: Sequence[float] | FloatArray,
    force: Sequence[float] | FloatArray,
    style: ArrowStyle,
    newtons_per_metre: float = DEFAULT_NEWTONS_PER_METRE,
) -> ArrowPose:
    """The pose of an arrow of ``force`` (N, world axes) whose tip is at ``tip`` (m)."""
    p = np.asarray(tip, dtype=float).reshape(3)
    f = np.asarray(force, dtype=float).reshape(3)
    length = float(np.linalg.norm(f)) / float(newtons_per_metre)
    if not math.isfinite(length) or length < _MIN_LENGTH:
        T = np.eye(4)
        T[:3, 3] = p
        return ArrowPose(T, _MIN_LENGTH, _MIN_LENGTH, False)
    d = f / np.linalg.norm(f)
    head_len = min(style.head_length, length) if style.head_length > 0 else 0.0
    T = np.eye(4)
    T[:3, :3] = pin.Quaternion.FromTwoVectors(np.array([0.0, 1.0, 0.0]), d).toRotationMatrix()
    T[:3, 3] = p - length * d
    head = head_len / style.head_length if style.head_length > 0 else 0.0
    return ArrowPose(T, length - head_len, head, True)


def force_vector(wrench: Any, workspace: Sequence[str]) -> FloatArray:
    """The 3-D force (N, world axes) in a workspace wrench; missing axes are zero.

    Args:
        wrench: (k,) components in the order of ``workspace``
            (:mod:`motionforce.conventions`).
        workspace: the workspace axis names, e.g. ``("x", "y", "rz")``.

    Raises:
        ShapeError: ``wrench`` does not have one value per workspace axis.
    """
    w = np.asarray(wrench, dtype=float).reshape(-1)
    if w.shape[0] != len(workspace):
        raise ShapeError(
            f"the wrench has {w.shape[0]} components but the workspace {tuple(workspace)} "
            f"has {len(workspace)}; pass workspace components (e.g. a row of log.wrench)."
        )
    f = np.zeros(3)
    for value, axis in zip(w, workspace, strict=True):
        if axis in ("x", "y", "z"):
            f["xyz".index(axis)] = value
    return f
