"""Orientation constraints on the end-effector's rotation ``R`` (eqn 3.1).

Their rows are not surface rows (``unilateral`` is False): the contact torque they carry
may have either sign. Frames and units follow :mod:`motionforce.conventions`; the
derivative conventions (``G``, ``h_t``, drift) are those of
:mod:`motionforce.constraints.base`. Rotations move along a twist as
``R(s) = exp(s [omega]x) R`` with ``omega`` in world axes.
"""

from __future__ import annotations

from typing import Any, NoReturn

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._validation import as_matrix, as_vector
from ..errors import ConstraintError
from .base import Constraint, ConstraintTerms, FloatArray
from .plane import Plane
from .stack import Stack

__all__ = ["AxisAlignment", "FixedOrientation", "FlatFaceOnPlane"]


_ZERO2, _ZERO3 = np.zeros(2), np.zeros(3)
for _z in (_ZERO2, _ZERO3):
    _z.setflags(write=False)


def _unit(value: Any, name: str, example: str) -> FloatArray:
    v = as_vector(value, 3, name)
    norm = float(np.sqrt(v @ v))
    if norm < 1e-12:
        raise ConstraintError(
            f"{name} must be a non-zero vector, got {v.tolist()} (norm {norm:.3g}); "
            f"pass a direction such as {example}."
        )
    return v / norm


def _skew(w: FloatArray) -> FloatArray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


class AxisAlignment(Constraint):
    """A tool axis kept parallel to a fixed world direction: 2 equations.

    With ``b = R a`` the tool axis in world axes, and ``t1, t2`` a fixed orthonormal basis
    of the plane perpendicular to ``direction`` (see :attr:`basis`),
    ``h_i = t_i . (R a)`` (dimensionless: the components of the tool axis off the
    direction).

    Terms:
        ``G_i = [0 0 0, (b x t_i)']`` (2 x 6; ``d/dt (t . R a) = t . (omega x b)``);
        ``h_t = 0``; drift ``c_i = (t_i . omega)(omega . b) - |omega|^2 (t_i . b)`` (from
        ``b'' = omega x (omega x b)`` at constant ``omega``).

    Two branches: ``h = 0`` holds for ``b = +direction`` AND for ``b = -direction``, and
    ``G`` has full rank on both, so a Newton solve converges to the branch it starts
    near. Start with the tool axis within 90 degrees of ``direction``
    (:meth:`cosine` ``> 0``) to get the parallel one. ``G`` loses rank when the tool axis
    is perpendicular to ``direction``, between the two branches.

    Args:
        tool_axis: the tool axis ``a`` in the end-effector's LOCAL frame, shape (3,),
            normalised here (e.g. ``(0, 0, 1)``, the flange's z axis).
        direction: the world direction the tool axis must point along, shape (3,),
            normalised here.

    Raises:
        ConstraintError: a zero ``tool_axis`` or ``direction``.
    """

    def __init__(self, tool_axis: npt.ArrayLike, direction: npt.ArrayLike) -> None:
        self._a = _unit(tool_axis, "AxisAlignment tool_axis", "(0, 0, 1) in the tool frame")
        self._d = _unit(direction, "AxisAlignment direction", "(0, 0, -1) in the world frame")
        # t1: the world axis least aligned with d, projected on the plane normal to d.
        k = int(np.argmin(np.abs(self._d)))
        e = np.zeros(3)
        e[k] = 1.0
        t1 = e - (e @ self._d) * self._d
        t1 /= np.sqrt(t1 @ t1)
        t2 = np.array(
            [
                self._d[1] * t1[2] - self._d[2] * t1[1],
                self._d[2] * t1[0] - self._d[0] * t1[2],
                self._d[0] * t1[1] - self._d[1] * t1[0],
            ]
        )
        self._T = np.vstack([t1, t2])
        self._rows = [tuple(row) for row in self._T.tolist()]

    @property
    def tool_axis(self) -> FloatArray:
        """The unit tool axis ``a`` in the end-effector's local frame, shape (3,)."""
        return self._a.copy()

    @property
    def direction(self) -> FloatArray:
        """The unit world direction the tool axis is kept along, shape (3,)."""
        return self._d.copy()

    @property
    def basis(self) -> tuple[FloatArray, FloatArray]:
        """``(t1, t2)``: the orthonormal basis of the plane normal to :attr:`direction`.

        ``(t1, t2, direction)`` is right-handed; ``t1`` is the world axis least aligned
        with ``direction``, projected on that plane (for ``direction = z``: ``t1 = x``,
        ``t2 = y``). Row ``i`` of the constraint is the tool axis' component along ``t_i``.
        """
        return self._T[0].copy(), self._T[1].copy()

    @property
    def dim(self) -> int:
        return 2

    @property
    def unilateral(self) -> tuple[bool, ...]:
        return (False, False)

    def cosine(self, placement: pin.SE3) -> float:
        """``direction . (R a)``: +1 when aligned, -1 on the antiparallel branch."""
        return float(self._d @ (placement.rotation @ self._a))

    def _G(self, b: FloatArray) -> FloatArray:
        G = np.zeros((2, 6))
        G[:, 3:] = -self._T @ _skew(b)  # row i: (b x t_i)' = -t_i' [b]x
        return G

    def _drift(self, b: FloatArray, twist: FloatArray) -> FloatArray:
        w = as_vector(twist, 6, "twist")[3:]
        result: FloatArray = (self._T @ w) * (w @ b) - (w @ w) * (self._T @ b)
        return result

    def value(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        result: FloatArray = self._T @ (placement.rotation @ self._a)
        return result

    def jacobian(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        return self._G(placement.rotation @ self._a)

    def drift(self, placement: pin.SE3, t: float, twist: FloatArray) -> FloatArray:
        return self._drift(placement.rotation @ self._a, twist)

    def evaluate(self, placement: pin.SE3, t: float, twist: FloatArray) -> ConstraintTerms:
        # the terms of value / jacobian / drift in scalar arithmetic (one step's cost)
        wx, wy, wz = as_vector(twist, 6, "twist").tolist()[3:]
        bx, by, bz = placement.rotation.dot(self._a).tolist()
        wb, ww = wx * bx + wy * by + wz * bz, wx * wx + wy * wy + wz * wz
        h, G, c = [], [], []
        for tx, ty, tz in self._rows:
            tb = tx * bx + ty * by + tz * bz
            h.append(tb)
            G.append([0.0, 0.0, 0.0, by * tz - bz * ty, bz * tx - bx * tz, bx * ty - by * tx])
            c.append((tx * wx + ty * wy + tz * wz) * wb - ww * tb)
        return ConstraintTerms(h=np.array(h), G=np.array(G), h_t=_ZERO2, drift=np.array(c))

    def __repr__(self) -> str:
        return f"AxisAlignment(tool_axis={self._a.tolist()}, direction={self._d.tolist()})"


class FixedOrientation(Constraint):
    """The end-effector rotation kept equal to a fixed rotation: 3 equations.

    With the world-frame rotation error ``F = R Rt'`` (``Rt`` the target; ``F = exp(theta
    [u]x)``), the rows are twice its Gibbs (Rodrigues) vector ``g``:

        ``h = 2 g``, ``g = vee(F - F') / (1 + tr F) = tan(theta / 2) u``,

    so ``h = theta u + O(theta^3)`` (rad) near the target. It is smooth for
    ``theta < 180 deg`` and zero only at ``R = Rt`` (no spurious branch, unlike
    ``vee(F - F')``, which also vanishes at a half turn).

    Terms (from ``gdot = (omega + omega x g + g (g . omega)) / 2``):
        ``G = [0, I + g g' - [g]x]`` (3 x 6; the identity at the target, invertible for
        every ``theta < 180 deg``); ``h_t = 0``; drift
        ``= (omega x hdot + hdot (g . omega) + g (hdot . omega)) / 2`` with
        ``hdot = G_rot omega``.

    Args:
        rotation: the target rotation ``Rt`` (world frame), a 3 x 3 rotation matrix.

    Raises:
        ConstraintError: ``rotation`` is not a proper rotation matrix (``Rt' Rt = I``,
            ``det = +1``, to 1e-6); and at evaluation when ``R`` is within 1e-6 rad of a
            half turn from ``Rt``, where ``h`` is undefined.
    """

    def __init__(self, rotation: npt.ArrayLike) -> None:
        Rt = as_matrix(rotation, (3, 3), "FixedOrientation rotation")
        ortho = float(np.max(np.abs(Rt.T @ Rt - np.eye(3))))
        det = float(np.linalg.det(Rt))
        if ortho > 1e-6 or det < 0.0:
            raise ConstraintError(
                "FixedOrientation rotation must be a proper rotation matrix "
                f"(R'R = I and det R = +1); got max|R'R - I| = {ortho:.3g}, det R = {det:.6g}. "
                "Build it with pinocchio (e.g. pin.rpy.rpyToMatrix) or re-orthonormalise it."
            )
        self._Rt = Rt

    @property
    def rotation(self) -> FloatArray:
        """The target rotation ``Rt`` (world frame), shape (3, 3)."""
        return self._Rt.copy()

    @property
    def dim(self) -> int:
        return 3

    @property
    def unilateral(self) -> tuple[bool, ...]:
        return (False, False, False)

    def _gibbs(self, placement: pin.SE3) -> FloatArray:
        F = placement.rotation @ self._Rt.T
        denom = 1.0 + F[0, 0] + F[1, 1] + F[2, 2]  # = 4 cos^2(theta / 2)
        if denom < 1e-12:  # theta within 1e-6 rad of a half turn
            self._raise_half_turn(denom)
        return np.array([F[2, 1] - F[1, 2], F[0, 2] - F[2, 0], F[1, 0] - F[0, 1]]) / denom

    @staticmethod
    def _raise_half_turn(denom: float) -> NoReturn:
        raise ConstraintError(
            "FixedOrientation is undefined when the end-effector is rotated by half a "
            f"turn from the target (1 + tr(R Rt') = {denom:.3g}); start within 180 degrees "
            "of the target rotation, preferably within 90."
        )

    @staticmethod
    def _G_rot(g: FloatArray) -> FloatArray:
        result: FloatArray = np.eye(3) + np.outer(g, g) - _skew(g)
        return result

    @staticmethod
    def _drift(g: FloatArray, G_rot: FloatArray, twist: FloatArray) -> FloatArray:
        w = as_vector(twist, 6, "twist")[3:]
        hd = G_rot @ w
        w_x_hd = np.array(
            [
                w[1] * hd[2] - w[2] * hd[1],
                w[2] * hd[0] - w[0] * hd[2],
                w[0] * hd[1] - w[1] * hd[0],
            ]
        )
        result: FloatArray = 0.5 * (w_x_hd + hd * (g @ w) + g * (hd @ w))
        return result

    def value(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        result: FloatArray = 2.0 * self._gibbs(placement)
        return result

    def jacobian(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        G = np.zeros((3, 6))
        G[:, 3:] = self._G_rot(self._gibbs(placement))
        return G

    def drift(self, placement: pin.SE3, t: float, twist: FloatArray) -> FloatArray:
        g = self._gibbs(placement)
        return self._drift(g, self._G_rot(g), twist)

    def evaluate(self, placement: pin.SE3, t: float, twist: FloatArray) -> ConstraintTerms:
        # the terms of value / jacobian / drift in scalar arithmetic (one step's cost)
        wx, wy, wz = as_vector(twist, 6, "twist").tolist()[3:]
        (f00, f01, f02), (f10, f11, f12), (f20, f21, f22) = placement.rotation.dot(
            self._Rt.T
        ).tolist()
        denom = 1.0 + f00 + f11 + f22
        if denom < 1e-12:
            self._raise_half_turn(denom)
        g0, g1, g2 = (f21 - f12) / denom, (f02 - f20) / denom, (f10 - f01) / denom
        # G_rot = I + g g' - [g]x, row by row
        r0 = (1.0 + g0 * g0, g0 * g1 + g2, g0 * g2 - g1)
        r1 = (g1 * g0 - g2, 1.0 + g1 * g1, g1 * g2 + g0)
        r2 = (g2 * g0 + g1, g2 * g1 - g0, 1.0 + g2 * g2)
        h0 = r0[0] * wx + r0[1] * wy + r0[2] * wz  # hdot = G_rot omega
        h1 = r1[0] * wx + r1[1] * wy + r1[2] * wz
        h2 = r2[0] * wx + r2[1] * wy + r2[2] * wz
        gw, hw = g0 * wx + g1 * wy + g2 * wz, h0 * wx + h1 * wy + h2 * wz
        return ConstraintTerms(
            h=np.array([2.0 * g0, 2.0 * g1, 2.0 * g2]),
            G=np.array([[0.0, 0.0, 0.0, *r0], [0.0, 0.0, 0.0, *r1], [0.0, 0.0, 0.0, *r2]]),
            h_t=_ZERO3,
            drift=np.array(
                [
                    0.5 * (wy * h2 - wz * h1 + h0 * gw + g0 * hw),
                    0.5 * (wz * h0 - wx * h2 + h1 * gw + g1 * hw),
                    0.5 * (wx * h1 - wy * h0 + h2 * gw + g2 * hw),
                ]
            ),
        )

    def __repr__(self) -> str:
        return f"FixedOrientation(rotation={self._Rt.tolist()})"


class FlatFaceOnPlane(Stack):
    """A flat tool face pressed on a plane: ``Plane(point, normal)`` + tool axis ``-normal``.

    Three rows: the plane's normal distance of the end-effector origin (m, unilateral),
    then the two tilts of :class:`AxisAlignment` ``(tool_axis, -normal)``
    (dimensionless, bilateral). Put the end-effector origin at the centre of the face and
    ``tool_axis`` (local frame) along the face's inward normal, so that the axis points
    INTO the surface when the face lies flat; start with it within 90 degrees of
    ``-normal`` (see :class:`AxisAlignment` for the antiparallel branch).

    Args:
        point: a point of the plane, world frame (m), shape (3,).
        normal: the plane normal pointing into free space, world frame, shape (3,).
        tool_axis: the tool-face axis in the end-effector's local frame, default z.
    """

    def __init__(
        self,
        point: npt.ArrayLike,
        normal: npt.ArrayLike,
        tool_axis: npt.ArrayLike = (0.0, 0.0, 1.0),
    ) -> None:
        plane = Plane(point, normal)
        alignment = AxisAlignment(tool_axis, -plane.normal)
        super().__init__(plane, alignment)
        self._plane = plane
        self._alignment = alignment

    @property
    def plane(self) -> Plane:
        """The normal-distance row (row 0)."""
        return self._plane

    @property
    def alignment(self) -> AxisAlignment:
        """The two tilt rows (rows 1, 2)."""
        return self._alignment

    def __repr__(self) -> str:
        return (
            f"FlatFaceOnPlane(point={self._plane.point.tolist()}, "
            f"normal={self._plane.normal.tolist()}, "
            f"tool_axis={self._alignment.tool_axis.tolist()})"
        )
