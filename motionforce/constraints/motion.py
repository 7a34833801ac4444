"""Rigid motions of time that carry a surface frame (for moving surfaces, eqn 3.1').

A :class:`RigidMotion` gives the placement ``M_s(t)`` of the surface frame in the world
(a :class:`pinocchio.SE3`), its twist ``[v_s; omega_s]`` and its classical acceleration
``[a_s; alpha_s]``, in the same convention as end-effector twists
(:mod:`motionforce.conventions`): world axes, at the surface frame's origin, so
``v_s = d/dt p_s`` (m/s), ``d/dt R_s = [omega_s]x R_s`` (rad/s), ``a_s = d^2/dt^2 p_s``
(m/s^2) and ``alpha_s = d/dt omega_s`` (rad/s^2).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._validation import as_scalar, as_vector
from ..errors import ConstraintError, ConstraintOutputError
from .base import FloatArray
from .function import D2_CENTER, STENCIL, checked_output, positive_step

__all__ = ["FunctionMotion", "Oscillation", "RigidMotion", "Rotation"]


def _unit(value: Any, name: str) -> FloatArray:
    v = as_vector(value, 3, name)
    norm = float(np.sqrt(v @ v))
    if norm < 1e-12:
        raise ConstraintError(
            f"{name} must be a non-zero vector, got {v.tolist()} (norm {norm:.3g}); "
            "pass a direction in world axes, e.g. (0, 0, 1)."
        )
    return v / norm


_EYE3 = np.eye(3)
_EYE3.setflags(write=False)


class RigidMotion(ABC):
    """The placement of a surface frame as a function of time ``t`` (s).

    Subclasses implement :meth:`placement`, :meth:`velocity` and :meth:`acceleration`;
    they may override :meth:`state` to compute all three at once.
    """

    @abstractmethod
    def placement(self, t: float) -> pin.SE3:
        """``M_s(t)``: the surface frame in the world frame."""

    @abstractmethod
    def velocity(self, t: float) -> FloatArray:
        """``[v_s; omega_s]`` (m/s, rad/s), world axes at the frame's origin, shape (6,)."""

    @abstractmethod
    def acceleration(self, t: float) -> FloatArray:
        """``[a_s; alpha_s]``, the classical acceleration (m/s^2, rad/s^2), shape (6,)."""

    def state(self, t: float) -> tuple[pin.SE3, FloatArray, FloatArray]:
        """``(placement, velocity, acceleration)`` at ``t``."""
        return self.placement(t), self.velocity(t), self.acceleration(t)


class Oscillation(RigidMotion):
    """A pure translation ``p_s(t) = amplitude sin(angular_frequency t + phase) n``.

    ``R_s = I``. For "a plane oscillating ``0.05 sin(2 t)`` along its normal ``z``":
    ``Oscillation((0, 0, 1), 0.05, 2.0)``; for "the circle's centre moving as
    ``(0.1 sin 2t, 0)``": ``Oscillation((1, 0, 0), 0.1, 2.0)``.

    Args:
        direction: the direction ``n`` (world axes), shape (3,), normalised here.
        amplitude: ``a`` (m), any finite value.
        angular_frequency: ``w`` (rad/s).
        phase: ``phi`` (rad), default 0.

    Terms: ``v_s = a w cos(w t + phi) n``, ``a_s = -a w^2 sin(w t + phi) n``,
    ``omega_s = alpha_s = 0``.
    """

    def __init__(
        self, direction: Any, amplitude: float, angular_frequency: float, phase: float = 0.0
    ) -> None:
        self._n = _unit(direction, "Oscillation direction")
        self._n_tuple = tuple(self._n.tolist())
        self._a = as_scalar(amplitude, "Oscillation amplitude")
        self._w = as_scalar(angular_frequency, "Oscillation angular_frequency")
        self._phase = as_scalar(phase, "Oscillation phase")

    @property
    def direction(self) -> FloatArray:
        """The unit direction ``n`` (world axes), shape (3,)."""
        return self._n.copy()

    @property
    def amplitude(self) -> float:
        """``a`` (m)."""
        return self._a

    @property
    def angular_frequency(self) -> float:
        """``w`` (rad/s)."""
        return self._w

    @property
    def phase(self) -> float:
        """``phi`` (rad)."""
        return self._phase

    def placement(self, t: float) -> pin.SE3:
        return pin.SE3(np.eye(3), self._a * math.sin(self._w * t + self._phase) * self._n)

    def velocity(self, t: float) -> FloatArray:
        out = np.zeros(6)
        out[:3] = self._a * self._w * math.cos(self._w * t + self._phase) * self._n
        return out

    def acceleration(self, t: float) -> FloatArray:
        out = np.zeros(6)
        out[:3] = -self._a * self._w * self._w * math.sin(self._w * t + self._phase) * self._n
        return out

    def state(self, t: float) -> tuple[pin.SE3, FloatArray, FloatArray]:
        angle = self._w * t + self._phase
        s, c = math.sin(angle), math.cos(angle)
        n0, n1, n2 = self._n_tuple
        p, v, a = self._a * s, self._a * self._w * c, -self._a * self._w * self._w * s
        vel = np.array([v * n0, v * n1, v * n2, 0.0, 0.0, 0.0])
        acc = np.array([a * n0, a * n1, a * n2, 0.0, 0.0, 0.0])
        return pin.SE3(_EYE3, np.array([p * n0, p * n1, p * n2])), vel, acc

    def __repr__(self) -> str:
        return (
            f"Oscillation(direction={self._n.tolist()}, amplitude={self._a!r}, "
            f"angular_frequency={self._w!r}, phase={self._phase!r})"
        )


class Rotation(RigidMotion):
    """A constant-rate rotation about a fixed world axis through ``point`` (e.g. a drum).

    ``R_s(t) = exp(rate t [a]x)``, ``p_s(t) = point - R_s(t) point``: the points of the
    axis stay fixed and ``M_s(0)`` is the identity.

    Args:
        axis: the rotation axis ``a`` (world axes), shape (3,), normalised here.
        point: a point of the axis (m, world frame), shape (3,).
        rate: the angular rate (rad/s), positive counter-clockwise about ``a``.

    Terms: ``omega_s = rate a``, ``v_s = omega_s x (p_s - point)``,
    ``a_s = omega_s x v_s``, ``alpha_s = 0``.
    """

    def __init__(self, axis: npt.ArrayLike, point: npt.ArrayLike, rate: float) -> None:
        self._axis = _unit(axis, "Rotation axis")
        self._point = as_vector(point, 3, "Rotation point")
        self._rate = as_scalar(rate, "Rotation rate")
        self._omega = self._rate * self._axis
        self._omega_tuple = tuple(self._omega.tolist())

    @property
    def axis(self) -> FloatArray:
        """The unit axis (world axes), shape (3,)."""
        return self._axis.copy()

    @property
    def point(self) -> FloatArray:
        """The point of the axis (m, world frame), shape (3,)."""
        return self._point.copy()

    @property
    def rate(self) -> float:
        """The angular rate (rad/s)."""
        return self._rate

    def placement(self, t: float) -> pin.SE3:
        R = pin.exp3(t * self._omega)
        return pin.SE3(R, self._point - R @ self._point)

    def velocity(self, t: float) -> FloatArray:
        return self.state(t)[1]

    def acceleration(self, t: float) -> FloatArray:
        return self.state(t)[2]

    def state(self, t: float) -> tuple[pin.SE3, FloatArray, FloatArray]:
        R = pin.exp3(t * self._omega)
        arm = -R.dot(self._point)  # p_s - point
        a0, a1, a2 = arm.tolist()
        o0, o1, o2 = self._omega_tuple
        v0, v1, v2 = o1 * a2 - o2 * a1, o2 * a0 - o0 * a2, o0 * a1 - o1 * a0  # omega x arm
        vel = np.array([v0, v1, v2, o0, o1, o2])
        acc = np.array([o1 * v2 - o2 * v1, o2 * v0 - o0 * v2, o0 * v1 - o1 * v0, 0.0, 0.0, 0.0])
        return pin.SE3(R, self._point + arm), vel, acc

    def __repr__(self) -> str:
        return (
            f"Rotation(axis={self._axis.tolist()}, point={self._point.tolist()}, "
            f"rate={self._rate!r})"
        )


def _vee_skew(A: FloatArray) -> FloatArray:
    """``vee((A - A') / 2)``."""
    return 0.5 * np.array([A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1]])


class FunctionMotion(RigidMotion):
    """A rigid motion given by a function ``placement_fn(t) -> pinocchio.SE3``.

    Derivatives not supplied are computed by 5-point central differences in time (step
    ``step`` s, one Richardson extrapolation, error ``O(step^4)``): ``v_s`` and
    ``a_s`` from ``p_s(t)``; ``omega_s = vee(skew(Rdot R'))`` and
    ``alpha_s = vee(skew(Rddot R'))`` (exact identities, ``Rddot R' = [alpha]x +
    [omega]x^2``) from the differenced rotation matrices. When ``velocity_fn`` is given
    and ``acceleration_fn`` is not, the acceleration differentiates ``velocity_fn``.

    Accuracy with the default step 1e-3 s, for positions of order 1 m, relative to
    ``max(1, |exact|)``: for motions with time scales (1 / angular frequency) of 0.5 s or
    more (``sin 2t``), velocity ~1e-11 and acceleration ~1e-9; at 0.1 s (``sin 10t``),
    both ~3e-9 (truncation ``step^4 |p^(5)| / 30`` and ``step^4 |p^(6)| / 90``, round-off
    ``2e-16 |p| / step`` and ``1e-15 |p| / step^2``). Pass ``step`` or the derivative
    functions for faster motions.
    Each call of :meth:`state` costs 5 calls of ``placement_fn`` (4 more of
    ``velocity_fn`` when only it is given).

    Args:
        placement_fn: ``t -> pinocchio.SE3``, the surface frame in the world.
        velocity_fn: optional ``t -> (6,)`` ``[v_s; omega_s]`` (convention above).
        acceleration_fn: optional ``t -> (6,)`` ``[a_s; alpha_s]``.
        step: the time step of the finite differences (s).

    Raises:
        ConstraintError: a non-callable argument or a bad ``step``.
        ConstraintOutputError: (at evaluation) ``placement_fn`` did not return an SE3, or
            a derivative function returned the wrong shape or a non-finite value.
    """

    def __init__(
        self,
        placement_fn: Callable[[float], pin.SE3],
        velocity_fn: Callable[[float], Any] | None = None,
        acceleration_fn: Callable[[float], Any] | None = None,
        *,
        step: float = 1e-3,
    ) -> None:
        for label, fn in (
            ("placement_fn", placement_fn),
            ("velocity_fn", velocity_fn),
            ("acceleration_fn", acceleration_fn),
        ):
            if label == "placement_fn" or fn is not None:
                if not callable(fn):
                    raise ConstraintError(
                        f"FunctionMotion {label} must be a callable of t, got "
                        f"{type(fn).__name__} ({fn!r:.80}). Pass a function of the time in s, "
                        "e.g. lambda t: pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.01 * t]))."
                    )
        self._placement_fn = placement_fn
        self._velocity_fn = velocity_fn
        self._acceleration_fn = acceleration_fn
        self._step = positive_step(step, "FunctionMotion step")

    @property
    def step(self) -> float:
        """The time step of the finite differences (s)."""
        return self._step

    @property
    def placement_function(self) -> Callable[[float], pin.SE3]:
        """The user's ``placement_fn(t)``."""
        return self._placement_fn

    @property
    def velocity_function(self) -> Callable[[float], Any] | None:
        """The user's ``velocity_fn(t)``, or None (finite differences of the placement)."""
        return self._velocity_fn

    @property
    def acceleration_function(self) -> Callable[[float], Any] | None:
        """The user's ``acceleration_fn(t)``, or None (finite differences)."""
        return self._acceleration_fn

    def placement(self, t: float) -> pin.SE3:
        M = self._placement_fn(t)
        if not isinstance(M, pin.SE3):
            raise ConstraintOutputError(
                f"FunctionMotion placement_fn returned {type(M).__name__} at t={t!r}, expected "
                "a pinocchio.SE3 (e.g. pin.SE3(rotation, translation))."
            )
        if not (np.all(np.isfinite(M.translation)) and np.all(np.isfinite(M.rotation))):
            raise ConstraintOutputError(
                f"FunctionMotion placement_fn returned a non-finite placement at t={t!r} "
                f"(translation {np.asarray(M.translation).tolist()}); it must return finite "
                "values for every time the controller runs at (check its formula there)."
            )
        return M

    def _user(self, fn: Callable[[float], Any], t: float, label: str) -> FloatArray:
        return checked_output(fn(t), (6,), f"FunctionMotion {label}", lambda: f"at t={t!r}")

    def _fd_placement(self, t: float) -> tuple[pin.SE3, FloatArray, FloatArray]:
        h = self._step
        M0 = self.placement(t)
        p0 = M0.translation
        R0 = M0.rotation
        dp = np.zeros(3)
        ddp = D2_CENTER * p0
        dR = np.zeros((3, 3))
        ddR = D2_CENTER * R0
        for k, c1, c2 in STENCIL:
            M = self.placement(t + k * h)
            dp = dp + c1 * M.translation
            ddp = ddp + c2 * M.translation
            dR = dR + c1 * M.rotation
            ddR = ddR + c2 * M.rotation
        vel = np.empty(6)
        acc = np.empty(6)
        vel[:3] = dp / h
        vel[3:] = _vee_skew(dR @ R0.T) / h
        acc[:3] = ddp / (h * h)
        acc[3:] = _vee_skew(ddR @ R0.T) / (h * h)
        return M0, vel, acc

    def _fd_velocity(self, vel_fn: Callable[[float], Any], t: float) -> FloatArray:
        d = np.zeros(6)
        for k, c, _ in STENCIL:
            d = d + c * self._user(vel_fn, t + k * self._step, "velocity_fn")
        result: FloatArray = d / self._step
        return result

    def velocity(self, t: float) -> FloatArray:
        if self._velocity_fn is not None:
            return self._user(self._velocity_fn, t, "velocity_fn")
        return self._fd_placement(t)[1]

    def acceleration(self, t: float) -> FloatArray:
        if self._acceleration_fn is not None:
            return self._user(self._acceleration_fn, t, "acceleration_fn")
        if self._velocity_fn is not None:
            return self._fd_velocity(self._velocity_fn, t)
        return self._fd_placement(t)[2]

    def state(self, t: float) -> tuple[pin.SE3, FloatArray, FloatArray]:
        if self._velocity_fn is None:
            M, vel, acc = self._fd_placement(t)
            if self._acceleration_fn is not None:
                acc = self._user(self._acceleration_fn, t, "acceleration_fn")
            return M, vel, acc
        return self.placement(t), self.velocity(t), self.acceleration(t)

    def __repr__(self) -> str:
        name = getattr(self._placement_fn, "__name__", None) or repr(self._placement_fn)
        return f"FunctionMotion({name})"
