"""Controller gains (eqns 4.17, 4.22) and pole placement (Remark 4.1).

With the control law of eqn 4.24 the motion error ``e = q1D - q1`` obeys, coordinate by
coordinate, ``e'' + K_D e' + K_P e + K_I int e = 0`` (eqn 4.20): characteristic polynomial
``s^3 + K_D s^2 + K_P s + K_I``. :meth:`Gains.from_poles` assigns its roots.

The force loop has the feedback gain ``K_F`` (eqn 4.22) and an optional force-error
integral ``K_FI`` (Remark 4.3, through ``Pi_f``) whose contribution is clamped to
``kfi_limit`` (anti-windup, see :class:`Gains`). ``Gains.from_poles(poles, force="robust")``
is the recommended preset for real contacts (model error, friction, noise, a compliant
surface): :data:`ROBUST_FORCE` gives its values and ``docs/real-contacts.md`` the reasons.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ._validation import FloatArray, as_array, as_real
from .errors import GainError

__all__ = ["ROBUST_FORCE", "Gains"]

#: The force gains of ``Gains.from_poles(..., force="robust")``: ``kf`` (dimensionless),
#: ``kfi`` (1/s) and ``kfi_limit`` (N, N m). ``K_F = 0.25`` keeps the noise floor of an
#: unfiltered sampled loop at ``K_F sigma / sqrt(1 - K_F^2) = 0.26 sigma`` and the loop
#: stable from soft to rigid contacts (stiff-limit pole -0.15); the integral removes the
#: force error of a model error (``1 / (1 + K_F)`` without it) within ~``1 / K_FI`` s; the
#: clamp bounds what it may add to the commanded wrench.
ROBUST_FORCE: dict[str, float] = {"kf": 0.15, "kfi": 40.0, "kfi_limit": 50.0}


def _gain(value: Any, name: str, *, allow_zero: bool) -> FloatArray:
    if isinstance(value, (list, tuple, np.ndarray)):
        n = int(np.size(value)) if np.ndim(value) == 1 else -1
        if n == 0 or n < 0:
            raise GainError(
                f"{name} must be a scalar or a 1-D vector of numbers, got {value!r}; give one "
                "value, or one per coordinate."
            )
        arr = as_array(value, (n,), name, error=GainError).copy()
    else:
        arr = np.array([as_real(value, name, error=GainError)])
    bad = arr < 0 if allow_zero else arr <= 0
    if np.any(bad):
        need = ">= 0" if allow_zero else "> 0"
        raise GainError(
            f"{name} must be {need} (got {arr.tolist()}); negative gains destabilise the loop. "
            "Gains.from_poles places stable poles directly."
        )
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, init=False)
class Gains:
    """Gains of eqn 4.24: scalars (same for every coordinate) or per-coordinate vectors.

    Attributes:
        kp: ``K_P``, 1/s^2, one per independent coordinate ``q1`` (or a scalar), > 0.
        kd: ``K_D``, 1/s, > 0.
        ki: ``K_I``, 1/s^3, >= 0 (0 gives computed-torque PD).
        kf: ``K_F``, dimensionless force-feedback gain (eqn 4.22), >= 0, a scalar or one
            per workspace coordinate (applied as a diagonal matrix before ``Pi_f``).
        kfi: gain of the optional force-error integral (Remark 4.3), 1/s, >= 0; 0 disables it.
        kfi_limit: anti-windup clamp of the integral term, N (N m for moment rows), > 0
            (default inf): each component of ``K_FI int (Pi_f omega_cD - Pi_f omega_c) dt``
            is clipped to ``[-kfi_limit, kfi_limit]``, and the controller clips its integral
            state to match (it never stores more than it can use). The controller also stops
            integrating while the torque saturates (``torque_limits``).

    Raises:
        GainError: a gain that is negative, zero where it must be positive, non-finite, or
            a third-order loop that is unstable (``K_I >= K_D K_P``, Routh-Hurwitz).
    """

    kp: FloatArray
    kd: FloatArray
    ki: FloatArray
    kf: FloatArray
    kfi: FloatArray
    kfi_limit: float

    def __init__(
        self,
        kp: float | Sequence[float],
        kd: float | Sequence[float],
        ki: float | Sequence[float] = 0.0,
        kf: float | Sequence[float] = 0.0,
        kfi: float | Sequence[float] = 0.0,
        kfi_limit: float = math.inf,
    ) -> None:
        kp_a = _gain(kp, "kp", allow_zero=False)
        kd_a = _gain(kd, "kd", allow_zero=False)
        ki_a = _gain(ki, "ki", allow_zero=True)
        kf_a = _gain(kf, "kf", allow_zero=True)
        kfi_a = _gain(kfi, "kfi", allow_zero=True)
        is_inf = isinstance(kfi_limit, (float, int)) and kfi_limit == math.inf
        lim = math.inf if is_inf else as_real(kfi_limit, "kfi_limit", error=GainError)
        if not lim > 0:
            raise GainError(
                f"kfi_limit must be > 0 (N, N m), got {kfi_limit!r}; it bounds the force "
                "integral's contribution (anti-windup), e.g. 20.0, or inf for no clamp."
            )
        try:
            kpb, kdb, kib = np.broadcast_arrays(kp_a, kd_a, ki_a)
        except ValueError:
            raise GainError(
                f"kp, kd, ki have incompatible lengths {kp_a.size}, {kd_a.size}, {ki_a.size}; "
                "give scalars or vectors of one length (the number of independent joints)."
            ) from None
        unstable = kib >= kdb * kpb
        if np.any(unstable & (kib > 0)):
            i = int(np.argmax(unstable & (kib > 0)))
            raise GainError(
                f"s^3 + kd s^2 + kp s + ki is unstable for coordinate {i}: ki = {kib[i]} >= "
                f"kd * kp = {kdb[i] * kpb[i]} (Routh-Hurwitz). Lower ki or raise kd, kp; "
                "Gains.from_poles places the poles directly."
            )
        object.__setattr__(self, "kp", kp_a)
        object.__setattr__(self, "kd", kd_a)
        object.__setattr__(self, "ki", ki_a)
        object.__setattr__(self, "kf", kf_a)
        object.__setattr__(self, "kfi", kfi_a)
        object.__setattr__(self, "kfi_limit", lim)

    @classmethod
    def from_poles(
        cls,
        poles: Sequence[complex] | Sequence[Sequence[complex]],
        kf: float | Sequence[float] | None = None,
        kfi: float | Sequence[float] | None = None,
        *,
        force: Literal["robust"] | None = None,
        kfi_limit: float | None = None,
    ) -> Gains:
        """Gains whose error dynamics have the given closed-loop eigenvalues (Remark 4.1).

        Args:
            poles: three poles (``s^3 + K_D s^2 + K_P s + K_I``, PID) or two (PD, ``K_I = 0``),
                real or in complex-conjugate pairs, all with negative real part; or one such
                list per independent coordinate.
            kf, kfi, kfi_limit: force gains, as in the constructor (default 0, 0, inf; with
                ``force="robust"``, the preset's value of each one not given).
            force: ``"robust"``: the recommended preset for real contacts,
                :data:`ROBUST_FORCE` (``K_F = 0.15``, ``K_FI = 40 1/s``, clamp 50 N);
                ``None``: the force gains as given.

        Raises:
            GainError: bad poles or force gains, or an unknown ``force`` preset.

        Example:
            ``Gains.from_poles([-5, -5, -5], kf=0.5)`` gives ``K_D = 15, K_P = 75, K_I = 125``;
            ``Gains.from_poles([-20] * 3, force="robust")`` the preset's force loop.
        """
        if force is not None and force != "robust":
            raise GainError(
                f"force must be 'robust' (the preset for real contacts) or None, got "
                f"{force!r}; e.g. Gains.from_poles([-20, -20, -20], force='robust')."
            )
        preset = ROBUST_FORCE if force == "robust" else {"kf": 0.0, "kfi": 0.0}
        kf = preset["kf"] if kf is None else kf
        kfi = preset["kfi"] if kfi is None else kfi
        if kfi_limit is None:
            kfi_limit = preset.get("kfi_limit", math.inf)
        try:
            raw = np.asarray(poles)
        except (TypeError, ValueError):
            raw = np.asarray(None)
        if raw.dtype.kind not in "iufc" or raw.size == 0:
            raise GainError(
                f"poles must be numbers (real, or complex in conjugate pairs), got {poles!r}; "
                "e.g. Gains.from_poles([-5, -5, -5])."
            )
        P = raw.astype(complex)
        if not np.all(np.isfinite(P)):
            raise GainError(
                f"poles must be finite, got {raw.tolist()}; replace the NaN or inf poles by "
                "finite ones with negative real part, e.g. [-5, -5, -5]."
            )
        if P.ndim == 1:
            P = P[None, :]
        if P.ndim != 2 or P.shape[1] not in (2, 3):
            raise GainError(
                f"poles must be 2 (PD) or 3 (PID) values, or one such list per coordinate; got "
                f"shape {np.shape(poles)}."
            )
        if np.any(P.real >= 0):
            raise GainError(
                f"all poles must have negative real part, got {raw.tolist()}; a pole with real "
                "part >= 0 is an unstable (or undamped) error law. Use e.g. [-5, -5, -5]."
            )
        kp, kd, ki = [], [], []
        for row in P:
            c = np.poly(row)
            if np.max(np.abs(c.imag)) > 1e-9 * np.max(np.abs(c)):
                raise GainError(
                    f"poles {row.tolist()} are not closed under conjugation: complex poles must "
                    "come in conjugate pairs so that the gains are real."
                )
            c = c.real
            kd.append(c[1])
            kp.append(c[2])
            ki.append(c[3] if len(c) == 4 else 0.0)
        squeeze = np.asarray(poles).ndim == 1
        return cls(
            kp=kp[0] if squeeze else kp,
            kd=kd[0] if squeeze else kd,
            ki=ki[0] if squeeze else ki,
            kf=kf,
            kfi=kfi,
            kfi_limit=kfi_limit,
        )

    def poles(self) -> FloatArray:
        """Closed-loop eigenvalues per coordinate, shape (c, 3) (or (c, 2) when ``ki = 0``)."""
        kp, kd, ki = np.broadcast_arrays(self.kp, self.kd, self.ki)
        rows = []
        for a, b, c in zip(kp, kd, ki, strict=True):
            rows.append(np.roots([1.0, b, a, c]) if np.any(ki) else np.roots([1.0, b, a]))
        return np.array(rows)

    def check_size(self, l: int, k: int) -> None:  # noqa: E741 - the paper's name
        """Raise :class:`GainError` unless the motion gains fit ``l`` and ``kf`` fits ``k``."""
        for name in ("kp", "kd", "ki"):
            arr = getattr(self, name)
            if arr.size not in (1, l):
                raise GainError(
                    f"{name} has {arr.size} entries but the controller has l = {l} independent "
                    "coordinates; give a scalar or one value per independent coordinate."
                )
        for name in ("kf", "kfi"):
            arr = getattr(self, name)
            if arr.size not in (1, k):
                raise GainError(
                    f"{name} has {arr.size} entries but the workspace has k = {k} coordinates; "
                    "give a scalar or one value per workspace coordinate."
                )
