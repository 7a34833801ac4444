"""The motion references of a :class:`~motionforce.task.ContactTask`'s phases.

Each phase plays a *nominal* trajectory ``tau -> (q, qd, qdd)`` of the time since the phase
began (a held configuration, a quintic joint move, a :class:`~motionforce.TaskReference`
played from its start), through a :class:`Segment` that starts it from the measured
``(q, v)``: the offsets fade out with a quintic over the blend time, so that the reference
is C2 and the transfer bumpless. The nominals are module-level functions bound with
:func:`functools.partial` (not closures), so that a task pickles.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ._validation import FloatArray
from .paths import Path
from .task_space import TaskReference
from .timing import QuinticScaling

__all__ = [
    "Nominal",
    "Segment",
    "constant_rotation",
    "hold",
    "joint_quintic",
    "line",
    "quintic",
    "shifted",
    "tangent",
    "velocity_blend",
]

Nominal = Callable[[float], tuple[FloatArray, FloatArray, FloatArray]]


def velocity_blend(s: float, T: float) -> tuple[float, float, float]:
    """The velocity blend of :class:`Segment`: ``T (s - 6 s^3 + 8 s^4 - 3 s^5)`` at ``s =
    tau / T`` (quintic Hermite: value 0, slope 1 at 0; value, slope and curvature 0 at 1)
    and its first two time derivatives. The position blend is ``1 - QuinticScaling``."""
    s2, s3 = s * s, s * s * s
    g = T * (s - 6.0 * s3 + 8.0 * s2 * s2 - 3.0 * s3 * s2)
    gd = 1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s2 * s2
    gdd = (-36.0 * s + 96.0 * s2 - 60.0 * s3) / T
    return g, gd, gdd


class Segment:
    """A phase's motion reference: a nominal trajectory of ``tau = t - t_start`` that
    starts from the measured ``(q, v)`` (see the module docstring)."""

    def __init__(
        self,
        model: pin.Model,
        t_start: float,
        nominal: Nominal,
        q: FloatArray,
        v: FloatArray | None,
        blend: float,
    ) -> None:
        self._model = model
        self.t_start = t_start
        self._nominal = nominal
        q0, v0, _ = nominal(0.0)
        self._dq = pin.difference(model, q0, q)
        self._dv = np.zeros_like(v0) if v is None else v - v0
        self._T = blend
        self._fade = QuinticScaling(blend)

    def __call__(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        tau = t - self.t_start
        q, v, a = self._nominal(tau)
        T = self._T
        if tau >= T:
            return q, v, a
        x, xd, xdd = self._fade(max(tau, 0.0))
        b, bd, bdd = 1.0 - x, -xd, -xdd
        g, gd, gdd = velocity_blend(max(tau, 0.0) / T, T)
        dq, dv = self._dq, self._dv
        return (
            pin.integrate(self._model, q, b * dq + g * dv),
            v + bd * dq + gd * dv,
            a + bdd * dq + gdd * dv,
        )


def hold(q: FloatArray, nv: int) -> Nominal:
    z = np.zeros(nv)
    return functools.partial(held_sample, (np.array(q, dtype=float), z, z))


def held_sample(
    sample: tuple[FloatArray, FloatArray, FloatArray], tau: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The nominal of a held configuration: the same ``(q, 0, 0)`` at every ``tau``."""
    return sample


def constant_rotation(R: FloatArray, t: float, p: FloatArray) -> FloatArray:
    """An orientation rule of :class:`TaskReference`: ``R`` at every time and point."""
    return R


def shifted(ref: TaskReference) -> Nominal:
    return functools.partial(shifted_sample, ref)


def shifted_sample(ref: TaskReference, tau: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``ref`` played from its start: its sample at ``t0 + max(tau, 0)``."""
    s = ref.sample(ref.t0 + max(tau, 0.0))
    return s.q, s.v, s.a


def joint_quintic(model: pin.Model, qa: FloatArray, qb: FloatArray, T: float) -> Nominal:
    dq = pin.difference(model, qa, qb)
    return quintic(model, np.array(qa, dtype=float), dq, T)


def quintic(model: pin.Model, qa: FloatArray, dq: FloatArray, T: float) -> Nominal:
    """``q = qa (+) s(tau) dq`` with the quintic ``s`` of duration ``T`` (s), held after."""
    return functools.partial(quintic_sample, model, qa, dq, T, QuinticScaling(T))


def quintic_sample(
    model: pin.Model,
    qa: FloatArray,
    dq: FloatArray,
    T: float,
    scaling: QuinticScaling,
    tau: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    s, sd, sdd = scaling(min(max(tau, 0.0), T))
    return pin.integrate(model, qa, s * dq), sd * dq, sdd * dq


def line(p0: FloatArray, p1: FloatArray, name: str) -> Path:
    a, b = np.array(p0, dtype=float), np.array(p1, dtype=float)
    return Path(functools.partial(segment_point, a, b), name=name)


def segment_point(a: FloatArray, b: FloatArray, s: float) -> FloatArray:
    """``a + s (b - a)``."""
    out: FloatArray = a + s * (b - a)
    return out


def tangent(n: FloatArray) -> FloatArray:
    """A unit vector normal to ``n``."""
    e = np.eye(3)[int(np.argmin(np.abs(n)))]
    t = np.cross(n, e)
    return np.asarray(t / np.linalg.norm(t), dtype=float)
