"""Agreement of two controllers' outputs to a relative tolerance (the compiled kernel
against the Python law in test_compiled_kernel.py, the two forms of the Python law in
test_row_law.py)."""

from __future__ import annotations

from typing import Any

import numpy as np

import motionforce as mf

#: the fields of ``ControlOutput`` compared (all of them)
FIELDS = (
    "tau_free", "wrench_gain", "e", "e_dot", "integral", "integral_rate", "u", "qdd_command",
    "wrench_desired", "wrench_desired_raw", "tau_motion", "saturation", "saturated", "clipped",
)  # fmt: skip
#: the fields of its ``ManifoldState`` compared
MANIFOLD = (
    "h", "G", "G_w", "h_t", "A", "gamma", "grad_g", "J_g", "gbar", "accel_drift", "Pi_f",
    "conditioning", "repartitioned", "J", "Pi_m",
)  # fmt: skip


def close(a: Any, b: Any, what: str, rtol: float) -> None:
    """``a`` equals ``b`` to ``rtol`` times ``max(1, max |b|)`` (None and flags exactly)."""
    if b is None or isinstance(b, (bool, np.bool_)):
        assert a == b, what
        return
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, what
    scale = max(1.0, float(np.max(np.abs(b)))) if b.size else 1.0
    err = float(np.max(np.abs(a - b))) if b.size else 0.0
    assert err <= rtol * scale, f"{what}: {err:.3g} > {rtol} x {scale:.3g}"


def same_output(
    a: mf.ControlOutput, b: mf.ControlOutput, rtol: float, fields: tuple[str, ...] = FIELDS
) -> None:
    """Every field of ``fields`` and of the manifold state agrees (the same partition)."""
    for name in fields:
        close(getattr(a, name), getattr(b, name), name, rtol)
    ma, mb = a.manifold, b.manifold
    assert ma is not None and mb is not None
    assert ma.partition == mb.partition
    for name in MANIFOLD:
        close(getattr(ma, name), getattr(mb, name), "manifold." + name, rtol)
