"""Finite differences for the constraint tests, written independently of the package.

Plain 3-point central differences along the twist definition of
``motionforce.constraints.base``: the placement moves as ``p + s pdot``,
``exp(s [omega]x) R`` and time as ``t + s``.

Error budget (values and positions of order 1, double precision ``eps = 2.2e-16``):

* first derivatives, step ``EPS1 = 1e-6``: truncation ``EPS1^2 |f'''| / 6 ~ 1e-13``,
  round-off ``eps |f| / EPS1 ~ 2e-10``, so ``ATOL1 = 1e-8`` leaves a 50x margin;
* second derivatives, step ``EPS2 = 1e-4`` in ``s``: truncation ``EPS2^2 |f''''| / 12``
  (``~1e-8`` for ``|f''''| ~ 10``), round-off ``4 eps |f| / EPS2^2 ~ 1e-7``, so
  ``ATOL2 = 2e-6`` (plus ``RTOL2 = 1e-6`` for large curvatures).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

EPS1 = 1e-6
EPS2 = 1e-4
ATOL1 = 1e-8
RTOL1 = 1e-7
ATOL2 = 2e-6
RTOL2 = 1e-6

Value = Callable[[pin.SE3, float], np.ndarray]


def moved(placement: pin.SE3, twist: np.ndarray, s: float) -> pin.SE3:
    """The placement after ``s`` along ``twist`` (world-axes angular part)."""
    twist = np.asarray(twist, dtype=float)
    rotation = pin.exp3(s * twist[3:]) @ placement.rotation
    return pin.SE3(rotation, placement.translation + s * twist[:3])


def jacobian(value: Value, placement: pin.SE3, t: float) -> np.ndarray:
    """``dh/dchi`` (m x 6): column j differentiates along the j-th unit twist."""
    cols = []
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1.0
        plus = np.asarray(value(moved(placement, e, EPS1), t))
        minus = np.asarray(value(moved(placement, e, -EPS1), t))
        cols.append((plus - minus) / (2.0 * EPS1))
    return np.column_stack(cols)


def time_derivative(value: Value, placement: pin.SE3, t: float) -> np.ndarray:
    """``dh/dt`` at fixed placement."""
    plus = np.asarray(value(placement, t + EPS1))
    minus = np.asarray(value(placement, t - EPS1))
    return (plus - minus) / (2.0 * EPS1)


def drift(value: Value, placement: pin.SE3, t: float, twist: np.ndarray) -> np.ndarray:
    """``d^2/ds^2 h(moved(placement, twist, s), t + s)`` at ``s = 0``."""
    h0 = np.asarray(value(placement, t))
    plus = np.asarray(value(moved(placement, twist, EPS2), t + EPS2))
    minus = np.asarray(value(moved(placement, twist, -EPS2), t - EPS2))
    return (plus - 2.0 * h0 + minus) / EPS2**2


def random_placement(rng: np.random.Generator, scale: float = 1.0) -> pin.SE3:
    """Translation uniform in ``[-scale, scale]^3``, rotation ``exp`` of a normal vector."""
    return pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-scale, scale, size=3))


def random_twist(rng: np.random.Generator) -> np.ndarray:
    """A standard-normal twist ``[pdot; omega]``."""
    return rng.normal(size=6)


def assert_terms_match_fd(constraint, placement: pin.SE3, t: float, twist: np.ndarray) -> None:
    """``G``, ``h_t`` and the drift of ``constraint`` (via ``evaluate``) against FD of its value."""
    terms = constraint.evaluate(placement, t, twist)
    np.testing.assert_allclose(
        terms.G, jacobian(constraint.value, placement, t), rtol=RTOL1, atol=ATOL1, err_msg="G"
    )
    np.testing.assert_allclose(
        terms.h_t,
        time_derivative(constraint.value, placement, t),
        rtol=RTOL1,
        atol=ATOL1,
        err_msg="h_t",
    )
    np.testing.assert_allclose(
        terms.drift,
        drift(constraint.value, placement, t, twist),
        rtol=RTOL2,
        atol=ATOL2,
        err_msg="drift",
    )


def assert_evaluate_matches_methods(
    constraint, placement: pin.SE3, t: float, twist, *, drift_scale: float = 1.0
) -> None:
    """``evaluate`` returns what the separate methods return, to round-off: built-in
    constraints fuse the terms in scalar arithmetic, so each entry may differ by a few ulps
    of the largest one (the bound ``1e-14 (1 + max |x|)`` is ~50 ulps). ``drift_scale`` is
    the size of the terms the drift is a difference of (``|pdot|^2 / distance`` for the
    round surfaces, whose drift cancels them), its round-off scale."""
    terms = constraint.evaluate(placement, t, twist)
    pairs = [
        (terms.h, constraint.value(placement, t)),
        (terms.G, constraint.jacobian(placement, t)),
        (terms.h_t, constraint.time_derivative(placement, t)),
        (terms.drift, constraint.drift(placement, t, twist)),
    ]
    for i, (got, ref) in enumerate(pairs):
        base = drift_scale if i == 3 else 1.0
        atol = 1e-14 * (base + float(np.abs(ref).max(initial=0.0)))
        np.testing.assert_allclose(got, ref, rtol=0, atol=atol)


def assert_row_terms_match_methods(constraint, rng: np.random.Generator, n: int = 300) -> None:
    """``row_terms`` (the terms as Python floats, the Python law's ``m = 1`` step) returns
    what ``value`` / ``jacobian`` / ``time_derivative`` / ``drift`` return, to round-off
    (the same bound as :func:`assert_evaluate_matches_methods`), at ``n`` random
    placements and twists; and floats, not arrays."""
    for _ in range(n):
        M, nu = random_placement(rng), random_twist(rng)
        row = constraint.row_terms(M, 0.0, nu.tolist())
        assert all(type(x) is float for x in (row.h, *row.G, row.h_t, row.drift))
        assert len(row.G) == 6
        h, G = constraint.value(M, 0.0), constraint.jacobian(M, 0.0)
        h_t, c = constraint.time_derivative(M, 0.0), constraint.drift(M, 0.0, nu)
        scale = float(nu[:3] @ nu[:3]) / max(float(np.linalg.norm(M.translation)), 1e-3)
        for got, ref, base in (
            ([row.h], h, 1.0),
            ([row.G], G, 1.0),
            ([row.h_t], h_t, 1.0),
            ([row.drift], c, scale),
        ):
            atol = 1e-14 * (base + float(np.abs(ref).max(initial=0.0)))
            np.testing.assert_allclose(got, ref, rtol=0, atol=atol)
