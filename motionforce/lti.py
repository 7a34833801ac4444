"""The closed-loop motion-error law and its analytic solution (eqns 4.19-4.20).

Each independent coordinate's error obeys ``e'' + K_D e' + K_P e + K_I int e = 0``. With
``E = int_0^t e`` this is the linear ODE ``E''' + K_D E'' + K_P E' + K_I E = 0`` with
``E(0) = 0``, ``E'(0) = e(0)``, ``E''(0) = e'(0)``, solved exactly by the matrix
exponential of its companion matrix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validation import FloatArray, as_scalar
from .errors import GainError

__all__ = ["LTIErrorSolution", "expm", "lti_error_solution"]


def expm(A: FloatArray) -> FloatArray:
    """Matrix exponential of a small square matrix (scaling and squaring, Taylor series).

    Each squaring adds round-off: for the 3x3 companion matrices here the relative error is
    ~1e-14 for ``|A| t`` of order 10 and grows to ~1e-10 when ``e^{A t}`` has decayed by
    ``e^{-50}``. :func:`lti_error_solution` therefore propagates a uniform grid one step
    at a time (error ~ number of steps x 1e-16).
    """
    A = np.asarray(A, dtype=float)
    norm = float(np.max(np.sum(np.abs(A), axis=1))) if A.size else 0.0
    s = max(0, int(np.ceil(np.log2(norm / 0.25))) if norm > 0.25 else 0)
    X = A / (2.0**s)
    term = np.eye(A.shape[0])
    out = term.copy()
    for k in range(1, 30):
        term = term @ X / k
        out = out + term
        if np.max(np.abs(term)) < 1e-18 * np.max(np.abs(out)):
            break
    for _ in range(s):
        out = out @ out
    return out


@dataclass(frozen=True)
class LTIErrorSolution:
    """``e(t)``, ``e'(t)`` and ``int e`` of eqn 4.20 for one coordinate, sampled at ``t``."""

    t: FloatArray
    e: FloatArray
    e_dot: FloatArray
    integral: FloatArray


def lti_error_solution(
    kp: float, kd: float, ki: float, e0: float, ed0: float, t: FloatArray, z0: float = 0.0
) -> LTIErrorSolution:
    """Exact solution of ``e'' + kd e' + kp e + ki int e = 0`` (eqn 4.20) at times ``t``.

    Args:
        kp, kd, ki: gains (1/s^2, 1/s, 1/s^3).
        e0, ed0: ``e(0)``, ``e'(0)`` (rad or m, per s).
        t: times (s), measured from the initial instant.
        z0: initial value of ``int e`` (0 when the integral starts with the motion).
    """
    kp, kd, ki = as_scalar(kp, "kp"), as_scalar(kd, "kd"), as_scalar(ki, "ki")
    if kp <= 0 or kd <= 0 or ki < 0:
        raise GainError(
            f"need kp > 0, kd > 0, ki >= 0; got {kp}, {kd}, {ki}. Pass the gains of one "
            "coordinate (Gains.from_poles gives stable ones)."
        )
    t = np.asarray(t)
    if t.dtype.kind not in "iuf" or not np.all(np.isfinite(t)):
        raise GainError(
            f"t must be finite real times (s), got {t!r:.100}; e.g. np.linspace(0, 2, 201)."
        )
    t = np.asarray(t, dtype=float)
    # state x = [int e, e, e']
    C = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-ki, -kp, -kd]])
    x0 = np.array([z0, e0, ed0])
    tt = t.reshape(-1)
    X = np.empty((tt.size, 3))
    steps = np.diff(tt)
    if tt.size > 2 and np.allclose(steps, steps[0], rtol=1e-12, atol=0.0):
        # uniform grid: propagate with one transition matrix (error ~ N ulps)
        Phi = expm(C * steps[0])
        X[0] = expm(C * tt[0]) @ x0
        for i in range(1, tt.size):
            X[i] = Phi @ X[i - 1]
    else:
        for i, ti in enumerate(tt):
            X[i] = expm(C * ti) @ x0
    return LTIErrorSolution(t=t, e=X[:, 1], e_dot=X[:, 2], integral=X[:, 0])
