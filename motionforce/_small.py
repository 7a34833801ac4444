"""Inverses of the control step's small square matrices (m x m, m <= 3) in closed form.

``numpy.linalg.inv`` and ``solve`` cost about ten times a small matrix product per call
(LAPACK's dispatch and error handling); the step inverts ``A2 = dh/dq2``, the Gram matrix
``G_w G_w'`` of ``Pi_f`` and ``A D^-1 A'`` of the friction compensation, all m x m with
``m <= 3`` for every built-in constraint but a ``Stack``. :func:`inv_small` forms them by the
adjugate, the closed form Eigen uses for fixed sizes up to 4 (the compiled kernel's
``inverse()``), and falls back to LAPACK above 3 x 3.
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import FloatArray

__all__ = ["inv_small"]


def inv_small(M: FloatArray) -> FloatArray | None:
    """``M^-1`` of a square float matrix (a new (n, n) array), or None when ``M`` is
    singular (a zero or non-finite determinant, or LAPACK's ``LinAlgError`` above 3 x 3).

    Up to 3 x 3 the inverse is the adjugate over the determinant, whose error is within a
    small multiple of ``cond(M) eps`` like LAPACK's; near-singular matrices give large
    entries, which the callers' conditioning tests report.
    """
    n = M.shape[0]
    if n == 1:
        a = float(M[0, 0])
        return None if a == 0.0 or not math.isfinite(a) else np.array([[1.0 / a]])
    if n == 2:
        (a, b), (c, d) = M.tolist()
        det = a * d - b * c
        if det == 0.0 or not math.isfinite(det):
            return None
        r = 1.0 / det
        return np.array([[d * r, -b * r], [-c * r, a * r]])
    if n == 3:
        (a, b, c), (d, e, f), (g, h, i) = M.tolist()
        c00, c01, c02 = e * i - f * h, f * g - d * i, d * h - e * g  # cofactors of row 0
        det = a * c00 + b * c01 + c * c02
        if det == 0.0 or not math.isfinite(det):
            return None
        r = 1.0 / det
        return np.array(
            [
                [c00 * r, (c * h - b * i) * r, (b * f - c * e) * r],
                [c01 * r, (a * i - c * g) * r, (c * d - a * f) * r],
                [c02 * r, (b * g - a * h) * r, (a * e - b * d) * r],
            ]
        )
    try:
        out: FloatArray = np.asarray(np.linalg.inv(M), dtype=np.float64)
    except np.linalg.LinAlgError:
        return None
    return out if bool(np.isfinite(out).all()) else None
