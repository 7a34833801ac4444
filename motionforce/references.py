"""Motion and force references for the controller (eqns 4.10, 4.17, 4.22).

* A motion reference gives the desired joint trajectory ``q_D(t)``, ``qd_D(t)``,
  ``qdd_D(t)`` (full-size vectors: ``nq``, ``nv``, ``nv``); the controller uses the ``q1``
  components of its partition (eqn 4.13).
* A force reference gives the desired contact wrench ``omega_cD(chi, t)`` as a function of
  the ACTUAL end-effector pose (the paper's key formulation, eqn 2.11), in workspace
  components, ``LOCAL_WORLD_ALIGNED`` axes, the wrench exerted ON the surface
  (:mod:`motionforce.conventions`).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ._validation import FloatArray, all_finite, as_array, as_int, as_real
from .errors import InvalidReferenceError

__all__ = [
    "ConstraintForce",
    "FixedJoint",
    "ForceReference",
    "JointFunction",
    "JointSample",
    "MotionReference",
    "WrenchFunction",
    "ZeroForce",
]


@dataclass(slots=True)
class JointSample:
    """The desired joint trajectory at one time (a plain record: treat it as read-only).

    Attributes:
        q: desired configuration ``q_D`` (nq,).
        v: desired velocity ``qd_D`` (nv,), rad/s or m/s.
        a: desired acceleration ``qdd_D`` (nv,).
    """

    q: FloatArray
    v: FloatArray
    a: FloatArray


def _checked(arr: Any, size: int, what: str, t: float) -> FloatArray:
    if type(arr) is np.ndarray and arr.dtype == np.float64 and arr.shape == (size,):
        if all_finite(arr):  # fast path
            return arr
    return as_array(
        arr,
        (size,),
        f"the motion reference's {what} at t = {t}",
        error=InvalidReferenceError,
        hint=f"The reference function must return finite real vectors of {size} values; fix "
        "it at this time (e.g. a division by zero, a t outside its domain, a wrong size).",
    )


class MotionReference(ABC):
    """A desired joint trajectory (eqn 4.10)."""

    @abstractmethod
    def sample(self, t: float) -> JointSample:
        """``(q_D, qd_D, qdd_D)`` at time ``t`` (s)."""


class JointFunction(MotionReference):
    """A joint trajectory from a user callable ``fn(t) -> (q_D, qd_D, qdd_D)``.

    Args:
        fn: returns three arrays of sizes ``nq``, ``nv``, ``nv``.
        nq, nv: sizes to validate against (the robot's).
    """

    def __init__(
        self,
        fn: Callable[[float], tuple[npt.ArrayLike, npt.ArrayLike, npt.ArrayLike]],
        nq: int,
        nv: int | None = None,
    ) -> None:
        if not callable(fn):
            raise InvalidReferenceError(
                f"fn must be callable t -> (q, qd, qdd), got {fn!r}; e.g. "
                "JointFunction(lambda t: (q0, zeros, zeros), robot.nq)."
            )
        self._fn = fn
        self._nq = as_int(nq, "JointFunction nq", minimum=1, error=InvalidReferenceError)
        self._nv = (
            self._nq
            if nv is None
            else as_int(nv, "JointFunction nv", minimum=1, error=InvalidReferenceError)
        )

    @property
    def function(self) -> Callable[[float], tuple[npt.ArrayLike, npt.ArrayLike, npt.ArrayLike]]:
        """The user's callable ``fn(t)`` (the compiled Simulator stage calls it directly and
        takes its arrays when they are float64 of the right sizes and finite; anything else
        goes through :meth:`sample`, which reports it)."""
        return self._fn

    def sample(self, t: float) -> JointSample:
        t = as_real(t, "t", error=InvalidReferenceError)
        return self.checked(self._fn(t), t)

    def checked(self, out: Any, t: float) -> JointSample:
        """``out`` (what ``fn`` returned at time ``t``) as a checked :class:`JointSample`.

        Raises:
            InvalidReferenceError: not three vectors, wrong sizes, non-finite values.
        """
        if not isinstance(out, (tuple, list)) or len(out) != 3:
            raise InvalidReferenceError(
                "the motion reference must return (q, qd, qdd), got "
                f"{type(out).__name__} {out!r:.80} at t = {t}; return a tuple of three "
                "vectors."
            )
        q, v, a = out
        return JointSample(
            _checked(q, self._nq, "q_D", t),
            _checked(v, self._nv, "qd_D", t),
            _checked(a, self._nv, "qdd_D", t),
        )


class FixedJoint(MotionReference):
    """Hold a configuration: ``q_D = q``, ``qd_D = qdd_D = 0``."""

    def __init__(self, q: npt.ArrayLike, nv: int | None = None) -> None:
        size = np.size(q) if not isinstance(q, (str, bytes)) else 0
        self._q = as_array(
            q, (max(int(size), 1),), "FixedJoint q", error=InvalidReferenceError
        ).copy()
        self._q.flags.writeable = False
        n = (
            self._q.size
            if nv is None
            else as_int(nv, "FixedJoint nv", minimum=1, error=InvalidReferenceError)
        )
        self._zero = np.zeros(n)
        self._zero.flags.writeable = False

    def sample(self, t: float) -> JointSample:
        as_real(t, "t", error=InvalidReferenceError)
        return JointSample(self._q, self._zero, self._zero)


class ForceReference(ABC):
    """A desired contact wrench ``omega_cD(chi, t)`` (workspace components, ON the surface)."""

    @abstractmethod
    def wrench(self, placement: pin.SE3, t: float, G_w: FloatArray) -> FloatArray:
        """Desired wrench at the actual placement, shape (k,).

        ``G_w`` (m x k) is the constraint gradient in workspace columns at this pose, for
        references defined in constraint space.
        """


class WrenchFunction(ForceReference):
    """``omega_cD`` from a user callable ``fn(placement, t) -> array(k)``.

    The paper's example (Section 5), with ``x, y = M.translation[:2]``, is
    ``alpha (l^2 + y^2) / l^3 [x, y]``.
    """

    def __init__(self, fn: Callable[[pin.SE3, float], npt.ArrayLike]) -> None:
        if not callable(fn):
            raise InvalidReferenceError(
                f"fn must be callable (placement, t) -> wrench, got {fn!r}."
            )
        self._fn = fn

    @property
    def function(self) -> Callable[[pin.SE3, float], npt.ArrayLike]:
        """The user's callable ``fn(placement, t)`` (the compiled kernel calls it directly
        and reads a float64 array of the right shape without a Python check)."""
        return self._fn

    def wrench(self, placement: pin.SE3, t: float, G_w: FloatArray) -> FloatArray:
        return self.checked(self._fn(placement, t), t, G_w.shape[1])

    @staticmethod
    def checked(value: npt.ArrayLike, t: float, k: int) -> FloatArray:
        """``value`` (what ``fn`` returned at time ``t``) as a finite float array (k,).

        Raises:
            InvalidReferenceError: a wrong shape, or a non-finite or non-real value.
        """
        return as_array(
            value,
            (k,),
            f"the force reference's wrench at t = {t}",
            error=InvalidReferenceError,
            hint=f"The function must return {k} finite real values (one per workspace "
            "coordinate, [force; torque]); fix it at this pose and time.",
        )


class ConstraintForce(ForceReference):
    """Constant magnitudes along the constraint normals: ``omega_cD = -G_hat' f``.

    ``G_hat`` is ``G_w`` with unit rows, so for a surface row ``f_i`` is the force in N the
    end-effector presses INTO the surface with (surface rows are positive on the free side,
    see :mod:`motionforce.constraints.base`); for an orientation row it is a moment in N m
    about the row's direction (usually 0).

    Args:
        magnitudes: one value per constraint row (m,), or a scalar for all rows.
        ramp_time: s; if > 0 the magnitudes rise from 0 with a smooth quintic over this
            time (what careful users do on real arms).
    """

    def __init__(self, magnitudes: float | Sequence[float], *, ramp_time: float = 0.0) -> None:
        err = InvalidReferenceError
        if isinstance(magnitudes, (int, float, np.number)) and not isinstance(
            magnitudes, (bool, np.bool_)
        ):
            f = np.array([as_real(magnitudes, "ConstraintForce magnitude", error=err)])
        else:
            n = np.size(magnitudes) if isinstance(magnitudes, (list, tuple, np.ndarray)) else 1
            f = as_array(
                magnitudes,
                (max(int(n), 1),),
                "ConstraintForce magnitudes",
                error=err,
                hint="Give a number (N) or one per constraint row, e.g. ConstraintForce(10.0).",
            ).copy()
        ramp = as_real(ramp_time, "ramp_time", error=err)
        if ramp < 0:
            raise err(f"ramp_time must be >= 0 s, got {ramp_time!r}; 0 means no ramp.")
        f.flags.writeable = False
        self._f = f
        self._first_magnitude = float(f[0])
        self._ramp = ramp

    @property
    def magnitudes(self) -> FloatArray:
        return self._f.copy()

    @property
    def ramp_time(self) -> float:
        """The duration of the quintic ramp, s (0: none)."""
        return self._ramp

    def scale(self, t: float) -> float:
        """Ramp factor in [0, 1] at time ``t`` (quintic ``10 s^3 - 15 s^4 + 6 s^5``)."""
        if self._ramp <= 0.0 or t >= self._ramp:
            return 1.0
        if t <= 0.0:
            return 0.0
        s = t / self._ramp
        return float(s**3 * (10.0 - 15.0 * s + 6.0 * s * s))

    def wrench(self, placement: pin.SE3, t: float, G_w: FloatArray) -> FloatArray:
        m = G_w.shape[0]
        if self._f.size not in (1, m):
            raise InvalidReferenceError(
                f"ConstraintForce has {self._f.size} magnitudes but the constraint has m = {m} "
                "rows; give one per row or a scalar."
            )
        scale = self.scale(t)
        if m == 1:
            g = G_w[0]
            out: FloatArray = g * (-(self._first_magnitude * scale) / math.sqrt(float(g.dot(g))))
            return out
        norms = np.sqrt(np.einsum("ij,ij->i", G_w, G_w))
        G_hat = G_w / norms[:, None]
        f = self._f if self._f.size == m else np.full(m, float(self._f[0]))
        return np.asarray(-(G_hat.T @ (f * scale)), dtype=float)


class ZeroForce(ForceReference):
    """No desired wrench (free motion, or pure position control on the surface)."""

    def wrench(self, placement: pin.SE3, t: float, G_w: FloatArray) -> FloatArray:
        return np.zeros(G_w.shape[1])
