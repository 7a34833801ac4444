"""What touches what in an independent plant: the tool's contact geometry, a height field
for a height-function surface, and MuJoCo's contact settings.

Units SI (m, s, N); geometry in the end-effector frame (tools) or the world frame (height
fields); see :mod:`motionforce.conventions`. :mod:`motionforce.plants.mjcf` turns them into
MJCF elements.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import FloatArray, as_vector
from ..errors import PlantModelError, PlantOptionError
from ._xml import num, positive, vec

__all__ = ["ContactSettings", "HeightField", "Tool", "ToolFace", "ToolSphere"]


# ---------------------------------------------------------------------------- tools
@dataclass(frozen=True)
class ToolSphere:
    """A spherical tool tip of ``radius`` (m) centred on the end-effector frame origin.

    The constraint's ``h = 0`` is the sphere touching the surface geom (offset ``radius``).
    """

    radius: float = 0.015

    def __post_init__(self) -> None:
        positive(self.radius, "ToolSphere radius", "m", "e.g. ToolSphere(0.015).")

    @property
    def offset(self) -> float:
        """Distance from the end-effector origin to the contact surface along the normal, m."""
        return float(self.radius)


@dataclass(frozen=True)
class ToolFace:
    """A flat tool face: a box whose face contains the end-effector origin.

    The face is normal to ``axis`` (end-effector LOCAL frame, pointing INTO the surface
    when the face lies flat, as in :class:`~motionforce.constraints.FlatFaceOnPlane`), of
    half sizes ``half_width`` x ``half_length`` (m, along the box's local x and y, the
    MuJoCo ``zaxis`` frame of ``axis``) and ``half_depth`` (m) behind the face. The offset
    is 0: ``h = 0`` is the face on the surface.
    """

    half_width: float = 0.02
    half_length: float = 0.02
    half_depth: float = 0.005
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        for name in ("half_width", "half_length", "half_depth"):
            positive(getattr(self, name), f"ToolFace {name}", "m", "give a box half size.")
        a = as_vector(self.axis, 3, "ToolFace axis")
        if float(np.linalg.norm(a)) < 1e-12:
            raise PlantModelError(
                f"ToolFace axis must be a non-zero vector (end-effector local frame), got {a}."
            )

    @property
    def offset(self) -> float:
        """0: the face contains the end-effector origin."""
        return 0.0

    @property
    def unit_axis(self) -> FloatArray:
        a = np.asarray(self.axis, dtype=float)
        return a / np.linalg.norm(a)


Tool = ToolSphere | ToolFace


# ---------------------------------------------------------------------------- height field
@dataclass(frozen=True)
class HeightField:
    """A surface ``z = height(x, y)`` (m, world frame), the explicit form of a
    :class:`~motionforce.constraints.FunctionConstraint` ``h = z - height(x, y)``.

    A ``FunctionConstraint`` is an arbitrary function; MuJoCo needs a geometry. Passing a
    ``HeightField`` says that the constraint is this height function (free space above);
    :func:`build_mjcf` checks it at the grid points (``|h(x, y, height(x, y))| <= 1e-9`` m
    and ``dh/dz > 0``) and raises :class:`~motionforce.errors.PlantModelError` if not.

    The MuJoCo height field is sampled on a grid of ``spacing`` (m) over ``x_range`` x
    ``y_range`` (m) and is piecewise linear (triangles) between the samples. With a
    :class:`ToolSphere` it is the surface moved by the tool radius against its normal
    (:meth:`solid_top`), so that ``h = 0`` is the sphere touching it.

    Args:
        height: ``height(x, y) -> z``; called with numpy arrays (it must broadcast).
        x_range, y_range: ``(min, max)`` of the sampled area, m.
        spacing: grid step, m (default 1 mm).
    """

    height: Callable[[FloatArray, FloatArray], Any]
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    spacing: float = 1e-3

    def __post_init__(self) -> None:
        if not callable(self.height):
            raise PlantModelError(
                f"HeightField height must be a callable height(x, y) -> z, got {self.height!r}."
            )
        positive(self.spacing, "HeightField spacing", "m", "e.g. 1e-3.")
        for name in ("x_range", "y_range"):
            lo, hi = (float(x) for x in getattr(self, name))
            if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
                raise PlantModelError(
                    f"HeightField {name} must be (min, max) with max > min (m), got "
                    f"{getattr(self, name)!r}."
                )
        n = self._counts()
        if n[0] * n[1] > 4_000_000:
            raise PlantModelError(
                f"HeightField grid of {n[1]} x {n[0]} samples is too large (at most 4e6); "
                "raise spacing or shrink the ranges."
            )

    def _counts(self) -> tuple[int, int]:
        """``(nrow, ncol)``: samples along y and x."""
        nx = math.ceil((self.x_range[1] - self.x_range[0]) / self.spacing) + 1
        ny = math.ceil((self.y_range[1] - self.y_range[0]) / self.spacing) + 1
        return ny, nx

    def grid(self) -> tuple[FloatArray, FloatArray]:
        """``(x, y)`` sample coordinates, shapes (ncol,), (nrow,), m."""
        ny, nx = self._counts()
        x = self.x_range[0] + self.spacing * np.arange(nx, dtype=float)
        y = self.y_range[0] + self.spacing * np.arange(ny, dtype=float)
        return np.asarray(x, dtype=float), np.asarray(y, dtype=float)

    def sample(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """``height`` on the grid ``x`` (ncol) by ``y`` (nrow), shape (nrow, ncol), m."""
        X, Y = np.meshgrid(x, y)
        return self._eval(X, Y)

    def _eval(self, X: FloatArray, Y: FloatArray) -> FloatArray:
        try:
            Z = np.asarray(self.height(X, Y), dtype=float) * np.ones_like(X)
        except Exception as exc:
            raise PlantModelError(
                f"HeightField height failed on numpy arrays ({type(exc).__name__}: {exc}); "
                "write it with numpy functions so that it broadcasts."
            ) from None
        if not np.all(np.isfinite(Z)):
            raise PlantModelError("HeightField height returned NaN or inf on the grid.")
        return Z

    def solid_top(self, offset: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(x, y, z)``: the surface moved by ``offset`` (m) against its normal, sampled on
        the grid (``z`` shape (nrow, ncol)): the top of the solid that a tool sphere of
        radius ``offset`` centred on the surface touches.

        The offset point of ``(u, v, f(u, v))`` is ``(u + r f_x / N, v + r f_y / N,
        f - r / N)`` with ``N = sqrt(1 + f_x^2 + f_y^2)``; for each grid point ``(x, y)``
        the fixed point ``u = x - r f_x / N``, ``v = y - r f_y / N`` is iterated (it
        converges where the surface's curvature radius exceeds ``r``), with central
        differences (step 1e-6 m) for the slopes. Exact for planes.
        """
        x, y = self.grid()
        X, Y = np.meshgrid(x, y)
        if offset <= 0.0:
            return x, y, self._eval(X, Y)
        r, e = float(offset), 1e-6
        U, V = X.copy(), Y.copy()
        for _ in range(50):
            fx = (self._eval(U + e, V) - self._eval(U - e, V)) / (2 * e)
            fy = (self._eval(U, V + e) - self._eval(U, V - e)) / (2 * e)
            N = np.sqrt(1.0 + fx * fx + fy * fy)
            U_new, V_new = X - r * fx / N, Y - r * fy / N
            moved = float(np.max(np.abs(U_new - U)) + np.max(np.abs(V_new - V)))
            U, V = U_new, V_new
            if moved < 1e-12:
                break
        else:
            raise PlantModelError(
                f"the height field's offset by the tool radius {r} m did not converge: the "
                "surface curves more tightly than the tool (curvature radius < tool radius)."
            )
        return x, y, self._eval(U, V) - r / N


# ---------------------------------------------------------------------------- contact
@dataclass(frozen=True)
class ContactSettings:
    """The MuJoCo contact between the tool and the surface (one explicit ``<pair>``).

    Args:
        solref: ``(timeconst, dampratio)`` (s, -) of the normal contact; the default
            ``(0.002, 1)`` (two 1 ms steps) is stiff and robust.
        solimp: ``(dmin, dmax, width, midpoint, power)``; default ``(0.99, 0.999, 0.001,
            0.5, 2)``, the stiffest clean setting measured (0.28 um at 10 N). Keep
            ``dmin <= 0.99``, and 0.9-0.95 with friction, curved or moving surfaces.
        friction: sliding friction coefficient ``mu`` (-), 0 = frictionless.
        torsional: torsional friction coefficient (m), 0 = none.
        solreffriction: ``(timeconst, dampratio)`` of the friction rows, or None for
            MuJoCo's default (the normal ``solref``); ``(0.1, 1)`` keeps a sliding contact
            at ``mu = 0.1``, 0.25 m/s clean (notes).
        cone: ``"elliptic"`` or ``"pyramidal"`` friction cone.

    ``condim`` is 1 without friction, 3 with sliding friction, 4 with torsional friction.
    """

    solref: tuple[float, float] = (0.002, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.99, 0.999, 0.001, 0.5, 2.0)
    friction: float = 0.0
    torsional: float = 0.0
    solreffriction: tuple[float, float] | None = None
    cone: str = "elliptic"

    def __post_init__(self) -> None:
        ref = tuple(float(x) for x in self.solref)
        if len(ref) != 2 or not all(math.isfinite(x) for x in ref) or ref[0] <= 0 or ref[1] <= 0:
            raise PlantOptionError(
                f"solref must be (timeconst > 0 s, dampratio > 0), got {self.solref!r}; "
                "e.g. (0.002, 1.0) for a stiff contact at a 1 ms step."
            )
        imp = tuple(float(x) for x in self.solimp)
        if (
            len(imp) != 5
            or not (0.0 < imp[0] < 1.0 and 0.0 < imp[1] < 1.0)
            or imp[2] <= 0.0
            or not (0.0 < imp[3] < 1.0)
            or imp[4] < 1.0
        ):
            raise PlantOptionError(
                f"solimp must be (dmin, dmax in (0, 1), width > 0 m, midpoint in (0, 1), "
                f"power >= 1), got {self.solimp!r}; e.g. (0.99, 0.999, 0.001, 0.5, 2)."
            )
        for name in ("friction", "torsional"):
            x = float(getattr(self, name))
            if not (math.isfinite(x) and x >= 0.0):
                raise PlantOptionError(f"{name} must be a finite number >= 0, got {x!r}.")
        if self.solreffriction is not None:
            rf = tuple(float(x) for x in self.solreffriction)
            if len(rf) != 2 or not all(math.isfinite(x) and x > 0 for x in rf):
                raise PlantOptionError(
                    f"solreffriction must be None or (timeconst > 0 s, dampratio > 0), got "
                    f"{self.solreffriction!r}; e.g. (0.1, 1.0)."
                )
        if self.cone not in ("elliptic", "pyramidal"):
            raise PlantOptionError(f"cone must be 'elliptic' or 'pyramidal', got {self.cone!r}.")

    @property
    def condim(self) -> int:
        """MuJoCo ``condim``: 1 frictionless, 3 sliding, 4 sliding + torsional."""
        if self.torsional > 0.0:
            return 4
        return 3 if self.friction > 0.0 else 1

    def pair_attributes(self) -> str:
        """The ``<pair>`` attributes (without the geom names)."""
        mu = self.friction if self.friction > 0 else 1.0  # unused when condim = 1
        out = (
            f'condim="{self.condim}" solref="{vec(self.solref)}" solimp="{vec(self.solimp)}" '
            f'friction="{num(mu)} {num(mu)} {num(self.torsional)} 0 0" margin="0" gap="0"'
        )
        if self.solreffriction is not None:
            out += f' solreffriction="{vec(self.solreffriction)}"'
        return out
