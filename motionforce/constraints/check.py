"""Check a constraint's ``G``, ``h_t`` and drift against finite differences of its value.

For users writing their own :class:`~motionforce.constraints.base.Constraint`: a wrong
derivative does not fail loudly in a controller, it only degrades the tracking, so check
it once::

    check_derivatives(MyConstraint(...)).raise_if_failed()

The finite differences are those of
:class:`~motionforce.constraints.function.FunctionConstraint` (5-point stencils: for
surfaces varying over 2 cm or more, ``G`` and ``h_t`` to ~1e-10 and the drift to ~1e-7
relative, see there), so the default tolerances (``atol = 1e-6``, ``rtol = 1e-5``) leave a
margin for correct derivatives while catching wrong ones (a wrong sign, a missing term).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._validation import as_int, as_scalar, as_vector
from ..errors import ConstraintError, DerivativeCheckError
from .base import Constraint, FloatArray
from .function import (
    DEFAULT_DRIFT_STEP,
    DEFAULT_STEP,
    checked_output,
    fd_drift,
    fd_jacobian,
    fd_time_derivative,
    positive_step,
)

__all__ = ["DerivativeCheck", "check_derivatives"]


@dataclass(frozen=True)
class DerivativeCheck:
    """The result of :func:`check_derivatives`.

    Attributes:
        constraint: ``repr`` of the checked constraint.
        jacobian_error: max ``|G - G_fd|`` over all samples and entries.
        time_derivative_error: max ``|h_t - h_t_fd|``.
        drift_error: max ``|drift - drift_fd|``.
        evaluate_error: max difference between :meth:`~Constraint.evaluate` and the
            separate methods (``value``, ``jacobian``, ``time_derivative``, ``drift``).
        rtol, atol: the tolerance used: an entry passes when
            ``|analytic - fd| <= atol + rtol |fd|``.
        samples: the number of (placement, twist) samples checked.
        failures: one message per failed term (empty when all passed).
    """

    constraint: str
    jacobian_error: float
    time_derivative_error: float
    drift_error: float
    evaluate_error: float
    rtol: float
    atol: float
    samples: int
    failures: tuple[str, ...]

    @property
    def ok(self) -> bool:
        """True when every term agrees with its finite differences within the tolerance."""
        return not self.failures

    def raise_if_failed(self) -> None:
        """Raise :class:`DerivativeCheckError` naming each term that is off, and by how much."""
        if self.failures:
            raise DerivativeCheckError(
                f"Derivative check of {self.constraint} failed:\n  - "
                + "\n  - ".join(self.failures)
                + "\nFix the analytic derivative named above (its formula or its frame: "
                "[pdot; omega] in LOCAL_WORLD_ALIGNED axes), or leave it out of the "
                "FunctionConstraint so that finite differences are used."
            )


def _random_placement(rng: np.random.Generator) -> pin.SE3:
    """Translation uniform in [-1, 1]^3 m, rotation uniform on SO(3)."""
    w, x, y, z = rng.normal(size=4)
    n = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    R = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    return pin.SE3(R, rng.uniform(-1.0, 1.0, size=3))


class _Worst:
    """Tracks the largest error of one term and its worst tolerance violation."""

    def __init__(self, term: str) -> None:
        self.term = term
        self.max_error = 0.0
        self.worst_ratio = 0.0
        self.detail = ""

    def update(
        self, analytic: FloatArray, reference: FloatArray, rtol: float, atol: float, where: str
    ) -> None:
        err = np.abs(analytic - reference)
        self.max_error = max(self.max_error, float(err.max(initial=0.0)))
        ratio = err / (atol + rtol * np.abs(reference))
        if ratio.size and float(ratio.max()) > self.worst_ratio:
            idx = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
            self.worst_ratio = float(ratio[idx])
            entry = idx[0] if len(idx) == 1 else tuple(int(i) for i in idx)
            self.detail = (
                f"{self.term} is off by {float(err[idx]):.3e} at entry {entry} {where}: "
                f"analytic {float(analytic[idx]):.10g} vs reference {float(reference[idx]):.10g} "
                f"(allowed {atol:.1e} + {rtol:.1e} * |reference|)"
            )

    def failure(self) -> str | None:
        return self.detail if self.worst_ratio > 1.0 else None


def check_derivatives(
    constraint: Constraint,
    placement: pin.SE3 | None = None,
    t: float = 0.0,
    twist: FloatArray | None = None,
    *,
    samples: int = 8,
    seed: int = 0,
    rtol: float = 1e-5,
    atol: float = 1e-6,
    step: float = DEFAULT_STEP,
    drift_step: float = DEFAULT_DRIFT_STEP,
) -> DerivativeCheck:
    """Compare ``G``, ``h_t`` and the drift of ``constraint`` with finite differences.

    The references are 5-point central differences of ``constraint.value`` along the
    twist definition of :mod:`motionforce.constraints.base` (``G``: along each unit
    twist; ``h_t``: in time; drift: second derivative along ``(nu, 1)`` in
    ``(chi, t)``). :meth:`~Constraint.evaluate` is also compared with the separate
    methods, since a controller calls only ``evaluate``.

    Args:
        constraint: the constraint to check.
        placement: the end-effector placement; default: ``samples`` random placements
            (translation uniform in [-1, 1]^3 m, rotation uniform), seeded by ``seed``.
            Pass one in the region where the constraint is used: random placements can
            land near its singular set (a sphere's centre, a half turn from a
            :class:`~motionforce.constraints.orientation.FixedOrientation` target), where
            the derivatives are huge and finite differences lose their accuracy.
        t: the time (s).
        twist: ``[pdot; omega]``; default: random standard-normal twists, one per sample.
        samples: the number of random samples (1 when both placement and twist are given).
        seed: the seed of the random samples.
        rtol, atol: an entry passes when ``|analytic - fd| <= atol + rtol |fd|``.
        step, drift_step: the finite-difference steps of ``G``/``h_t`` and of the drift
            (m, rad, s), as in :class:`~motionforce.constraints.function.FunctionConstraint`.

    Returns:
        A :class:`DerivativeCheck`; call :meth:`DerivativeCheck.raise_if_failed` to turn a
        failure into a :class:`DerivativeCheckError`.

    Raises:
        ConstraintError: bad arguments.
        ConstraintOutputError: a method of ``constraint`` returned a wrong shape or NaN/inf.
    """
    if not isinstance(constraint, Constraint):
        raise ConstraintError(
            f"check_derivatives needs a Constraint, got {type(constraint).__name__} "
            f"({constraint!r}); wrap a plain function in FunctionConstraint first."
        )
    if placement is not None and not isinstance(placement, pin.SE3):
        raise ConstraintError(
            f"check_derivatives placement must be a pinocchio.SE3 or None, got "
            f"{type(placement).__name__} ({placement!r:.80}). Pass e.g. pin.SE3.Identity(), or "
            "None for random placements."
        )
    samples = as_int(
        samples, "check_derivatives samples", minimum=1, what="random samples", example=8,
        error=ConstraintError,
    )  # fmt: skip
    t = as_scalar(t, "check_derivatives t")
    rtol = as_scalar(rtol, "check_derivatives rtol")
    atol = as_scalar(atol, "check_derivatives atol")
    if rtol < 0.0 or atol < 0.0 or rtol + atol == 0.0:
        raise ConstraintError(
            f"check_derivatives needs rtol >= 0 and atol >= 0, not both zero; got rtol={rtol!r}, "
            f"atol={atol!r}. Pass e.g. rtol=1e-5, atol=1e-6 (the defaults)."
        )
    step = positive_step(step, "check_derivatives step")
    drift_step = positive_step(drift_step, "check_derivatives drift_step")
    fixed_twist = None if twist is None else as_vector(twist, 6, "check_derivatives twist")
    n = 1 if (placement is not None and fixed_twist is not None) else int(samples)

    m = constraint.dim
    name = type(constraint).__name__

    def value(M: pin.SE3, time: float) -> FloatArray:
        return checked_output(constraint.value(M, time), (m,), f"{name}.value")

    rng = np.random.default_rng(seed)
    worst = {
        key: _Worst(key) for key in ("G", "h_t", "drift", "evaluate() vs the separate methods")
    }
    for k in range(n):
        M = placement if placement is not None else _random_placement(rng)
        nu = fixed_twist if fixed_twist is not None else rng.normal(size=6)
        where = (
            f"(sample {k}: translation {np.round(M.translation, 6).tolist()}, t={t}, "
            f"twist {np.round(nu, 6).tolist()})"
        )
        h = value(M, t)
        G = checked_output(constraint.jacobian(M, t), (m, 6), f"{name}.jacobian")
        h_t = checked_output(constraint.time_derivative(M, t), (m,), f"{name}.time_derivative")
        c = checked_output(constraint.drift(M, t, nu), (m,), f"{name}.drift")
        worst["G"].update(G, fd_jacobian(value, M, t, m, step), rtol, atol, where)
        worst["h_t"].update(h_t, fd_time_derivative(value, M, t, m, step), rtol, atol, where)
        worst["drift"].update(c, fd_drift(value, M, t, nu, drift_step, h0=h), rtol, atol, where)
        terms = constraint.evaluate(M, t, nu)
        both = np.concatenate(
            [
                checked_output(terms.h, (m,), f"{name}.evaluate().h"),
                checked_output(terms.G, (m, 6), f"{name}.evaluate().G").reshape(-1),
                checked_output(terms.h_t, (m,), f"{name}.evaluate().h_t"),
                checked_output(terms.drift, (m,), f"{name}.evaluate().drift"),
            ]
        )
        separate = np.concatenate([h, G.reshape(-1), h_t, c])
        worst["evaluate() vs the separate methods"].update(both, separate, rtol, atol, where)

    failures = tuple(f for f in (w.failure() for w in worst.values()) if f is not None)
    return DerivativeCheck(
        constraint=repr(constraint),
        jacobian_error=worst["G"].max_error,
        time_derivative_error=worst["h_t"].max_error,
        drift_error=worst["drift"].max_error,
        evaluate_error=worst["evaluate() vs the separate methods"].max_error,
        rtol=rtol,
        atol=atol,
        samples=n,
        failures=failures,
    )
