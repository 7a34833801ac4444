"""Measurements of a simulated (or logged) run: error statistics, settling, the LTI law.

Reusable by the paper reproduction, the worked examples and parameter studies. Every
function takes a :class:`~motionforce.log.SimulationLog` (one row per logged
instant) or plain arrays, and returns plain floats or frozen records:

* :class:`ErrorStats`: RMS and max of a non-negative error series over a time window;
* :func:`tracking_error`: ``|e|`` per row, the joint-space motion error of eqn 4.18;
* :func:`position_error`: ``|p - p_D|`` per row, the end-effector origin against given
  reference positions (m);
* :func:`force_error`: ``|Pi_f omega_cD - omega_c|`` per row (N; the wrench ON the surface,
  :mod:`motionforce.conventions`), or its force / moment part, or against another
  desired wrench;
* :func:`settling_time`: when a signal enters a tolerance band for good;
* :func:`lti_solutions`, :func:`lti_comparison`, :func:`lti_deviation`: the motion error
  against the exact solution of the error law ``e'' + K_D e' + K_P e + K_I int e = 0``
  (eqn 4.20, :func:`motionforce.lti.lti_error_solution`) from the log's initial state;
* :func:`lti_settling_time`: when that law predicts ``max |e| <= tol`` for good.

Windows are ``t >= t_from`` with a round-off allowance of 1e-12 s, so a sample logged at
``t_from`` up to round-off belongs to the window. An empty window gives NaN statistics
and ``samples = 0``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from ._validation import FloatArray
from .errors import AnalysisError
from .gains import Gains
from .log import SimulationLog
from .lti import LTIErrorSolution, lti_error_solution

__all__ = [
    "ErrorStats",
    "LTIComparison",
    "error_stats",
    "force_error",
    "force_error_series",
    "lti_comparison",
    "lti_deviation",
    "lti_settling_time",
    "lti_solutions",
    "position_error",
    "position_error_series",
    "settling_time",
    "tracking_error",
    "window",
]

#: Round-off allowance (s) of a window's start time.
WINDOW_TOLERANCE = 1e-12

WrenchPart = Literal["all", "force", "moment"]


@dataclass(frozen=True)
class ErrorStats:
    """RMS and max of an error series over a window.

    Attributes:
        rms: ``sqrt(mean(x^2))`` over the window (the unit of the series); NaN if empty.
        max: ``max(x)`` over the window; NaN if empty.
        samples: number of samples in the window.
    """

    rms: float
    max: float
    samples: int = 0


def _series(values: npt.ArrayLike, name: str) -> FloatArray:
    x = np.asarray(values, dtype=float)
    if x.ndim != 1:
        raise AnalysisError(
            f"{name} must be a 1-D series (one value per logged instant), got shape "
            f"{x.shape}; take a norm per row first, e.g. np.linalg.norm(a, axis=1)."
        )
    return x


def window(t: npt.ArrayLike, t_from: float = 0.0) -> npt.NDArray[np.bool_]:
    """The mask ``t >= t_from`` (with a 1e-12 s round-off allowance), shape (N,).

    Raises:
        AnalysisError: ``t_from`` is not a finite number.
    """
    start = float(t_from)
    if not math.isfinite(start):
        raise AnalysisError(
            f"t_from must be a finite time in s, got {t_from!r}; pass e.g. t_from=0.0 for "
            "the whole run."
        )
    return np.asarray(_series(t, "t") >= start - WINDOW_TOLERANCE)


def error_stats(values: npt.ArrayLike, mask: npt.ArrayLike | None = None) -> ErrorStats:
    """:class:`ErrorStats` of a 1-D series, over the rows where ``mask`` is True (all rows
    without a mask).

    Raises:
        AnalysisError: a series that is not 1-D, or a mask of another length.
    """
    x = _series(values, "values")
    if mask is not None:
        m = np.asarray(mask, dtype=bool)
        if m.shape != x.shape:
            raise AnalysisError(
                f"the mask has shape {m.shape} but the series has {x.shape}; build it from "
                "the same log, e.g. window(log.t, t_from)."
            )
        x = x[m]
    if x.size == 0:
        return ErrorStats(rms=math.nan, max=math.nan, samples=0)
    return ErrorStats(rms=float(np.sqrt(np.mean(x * x))), max=float(np.max(x)), samples=x.size)


def _row_norms(a: FloatArray) -> FloatArray:
    if a.shape[1] == 0:
        return np.zeros(a.shape[0])
    return np.asarray(np.linalg.norm(a, axis=1), dtype=float)


def tracking_error(log: SimulationLog, t_from: float = 0.0) -> ErrorStats:
    """Statistics of ``|e|`` (Euclidean norm over the independent coordinates ``q1``, rad or
    m) for ``t >= t_from`` (s)."""
    return error_stats(_row_norms(np.asarray(log.e, dtype=float)), window(log.t, t_from))


def position_error(
    log: SimulationLog, reference_positions: npt.ArrayLike, t_from: float = 0.0
) -> ErrorStats:
    """Statistics of ``|p - p_D|`` (m) for ``t >= t_from`` (s).

    Args:
        log: the run; ``p`` is ``log.position`` (end-effector origin, world frame, m).
        reference_positions: ``p_D`` at the logged instants, shape (N, 3), m.

    Raises:
        AnalysisError: ``reference_positions`` not of shape (N, 3).
    """
    return error_stats(position_error_series(log, reference_positions), window(log.t, t_from))


def position_error_series(log: SimulationLog, reference_positions: npt.ArrayLike) -> FloatArray:
    """``|p - p_D|`` per row (m), shape (N,); see :func:`position_error`.

    Raises:
        AnalysisError: ``reference_positions`` not of shape (N, 3).
    """
    p_ref = np.asarray(reference_positions, dtype=float)
    if p_ref.shape != log.position.shape:
        raise AnalysisError(
            f"reference_positions has shape {p_ref.shape}, expected {log.position.shape} "
            "(one world-frame point in m per logged instant); sample the reference at log.t."
        )
    return _row_norms(log.position - p_ref)


def _wrench_columns(log: SimulationLog, part: WrenchPart) -> list[int]:
    if part == "all":
        return list(range(len(log.workspace)))
    if part == "force":
        return [j for j, a in enumerate(log.workspace) if not a.startswith("r")]
    if part == "moment":
        return [j for j, a in enumerate(log.workspace) if a.startswith("r")]
    raise AnalysisError(f"part must be 'all', 'force' or 'moment', got {part!r}.")


def force_error_series(
    log: SimulationLog, *, part: WrenchPart = "all", desired: npt.ArrayLike | None = None
) -> FloatArray:
    """``|omega_cD - omega_c|`` per row (N or N m), shape (N,).

    Args:
        log: the run; ``omega_c`` is ``log.wrench`` (ON the surface).
        part: ``"all"`` workspace coordinates, the linear ones (``"force"``, N) or the
            angular ones (``"moment"``, N m; zeros if the workspace has none).
        desired: the desired wrench (N, k); default ``log.wrench_desired``
            (``Pi_f omega_cD`` at the actual pose, i.e. :attr:`SimulationLog.force_error`).

    Raises:
        AnalysisError: ``desired`` not of the log's wrench shape, or an unknown ``part``.
    """
    cols = _wrench_columns(log, part)
    if desired is None:
        diff = log.force_error
    else:
        wd = np.asarray(desired, dtype=float)
        if wd.shape != log.wrench.shape:
            raise AnalysisError(
                f"desired has shape {wd.shape}, expected {log.wrench.shape} (one workspace "
                "wrench per logged instant); evaluate the desired wrench at log.t."
            )
        diff = wd - log.wrench
    return _row_norms(np.asarray(diff[:, cols], dtype=float))


def force_error(
    log: SimulationLog,
    t_from: float = 0.0,
    *,
    part: WrenchPart = "all",
    desired: npt.ArrayLike | None = None,
) -> ErrorStats:
    """Statistics of :func:`force_error_series` for ``t >= t_from`` (s)."""
    return error_stats(force_error_series(log, part=part, desired=desired), window(log.t, t_from))


def settling_time(t: npt.ArrayLike, signal: npt.ArrayLike, tol: float) -> float:
    """The first logged time after which ``|signal| <= tol`` for the rest of the series (s).

    ``signal`` may be (N,) or (N, l) (then the largest ``|entry|`` of each row counts).
    Returns ``t[0]`` if the signal is inside the band from the start, and ``inf`` if its
    last sample is outside (it has not settled within the series).

    Raises:
        AnalysisError: ``tol`` not a positive number, or shapes that do not match.
    """
    tt = _series(t, "t")
    x = np.abs(np.asarray(signal, dtype=float))
    if x.ndim == 2:
        x = np.max(x, axis=1) if x.shape[1] else np.zeros(x.shape[0])
    if x.shape != tt.shape:
        raise AnalysisError(
            f"signal has {x.shape[0] if x.ndim else 0} rows but t has {tt.size}; pass one "
            "row per time."
        )
    if not (math.isfinite(tol) and tol > 0.0):
        raise AnalysisError(f"tol must be a positive number, got {tol!r}; e.g. tol=1e-7.")
    if tt.size == 0:
        raise AnalysisError("the series is empty: no time at which it could settle.")
    above = np.nonzero(~(x <= tol))[0]  # NaN counts as outside the band
    if above.size == 0:
        return float(tt[0])
    last = int(above[-1])
    return math.inf if last == tt.size - 1 else float(tt[last + 1])


def _gain_triplets(gains: Gains, n: int) -> list[tuple[float, float, float]]:
    """``(kp, kd, ki)`` of each of the ``n`` independent coordinates."""

    def pick(arr: FloatArray, j: int) -> float:
        return float(arr[j if arr.size > 1 else 0])

    return [(pick(gains.kp, j), pick(gains.kd, j), pick(gains.ki, j)) for j in range(n)]


def lti_solutions(
    log: SimulationLog, gains: Gains, *, with_integral: bool = True
) -> tuple[LTIErrorSolution, ...]:
    """The exact solution of eqn 4.20 for each ``q1`` coordinate, at ``log.t``.

    Started from the log's first row: ``e(0) = log.e[0]``, ``e'(0) = log.e_dot[0]`` and
    (with ``with_integral``) ``int e (0) = log.integral[0]``, else 0.
    """
    t = np.asarray(log.t, dtype=float) - float(log.t[0])
    out = []
    for j, (kp, kd, ki) in enumerate(_gain_triplets(gains, log.e.shape[1])):
        z0 = float(log.integral[0, j]) if with_integral else 0.0
        out.append(
            lti_error_solution(kp, kd, ki, float(log.e[0, j]), float(log.e_dot[0, j]), t, z0=z0)
        )
    return tuple(out)


@dataclass(frozen=True)
class LTIComparison:
    """The motion error of a run against the LTI law of eqn 4.20.

    Attributes:
        e_lti: the law's ``e(t)`` at the logged times, (N, l), rad or m.
        deviation: ``max |e - e_LTI|`` over the rows before the first re-partition (the
            law is stated in one partition's coordinates); NaN if there are none.
        rows: how many rows that maximum covers.
        window: the time span it covers, s (``t[rows - 1] - t[0]``).
    """

    e_lti: FloatArray
    deviation: float
    rows: int
    window: float


def lti_comparison(
    log: SimulationLog, gains: Gains, *, with_integral: bool = True
) -> LTIComparison:
    """Compare ``log.e`` with :func:`lti_solutions` up to the first re-partition (the first
    row whose ``log.dependent`` differs from the first row's)."""
    sols = lti_solutions(log, gains, with_integral=with_integral)
    n = log.t.size
    e_lti = np.zeros((n, len(sols)))
    for j, sol in enumerate(sols):
        e_lti[:, j] = sol.e
    dep = np.asarray(log.dependent)
    changed = np.nonzero(np.any(dep != dep[0], axis=1))[0] if n else np.zeros(0, dtype=int)
    stop = int(changed[0]) if changed.size else n
    if stop == 0:
        return LTIComparison(e_lti=e_lti, deviation=math.nan, rows=0, window=0.0)
    deviation = float(np.max(np.abs(log.e[:stop] - e_lti[:stop]))) if e_lti.size else 0.0
    return LTIComparison(
        e_lti=e_lti, deviation=deviation, rows=stop, window=float(log.t[stop - 1] - log.t[0])
    )


def lti_deviation(log: SimulationLog, gains: Gains) -> float:
    """``max |e - e_LTI|`` (rad or m) up to the first re-partition: :func:`lti_comparison`'s
    deviation. Zero to round-off for an exact model in continuous time."""
    return lti_comparison(log, gains).deviation


def lti_settling_time(
    gains: Gains,
    e0: Sequence[float] | FloatArray,
    ed0: Sequence[float] | FloatArray,
    tol: float,
    *,
    step: float = 1e-3,
    horizon: float = 0.0,
) -> float:
    """When the law of eqn 4.20 from ``(e0, ed0)`` (and ``int e = 0``) predicts
    ``max |e| <= tol`` on every coordinate for good, s after the start.

    The law is sampled every ``step`` s over ``horizon`` s plus 50 time constants of its
    slowest pole (long enough to see it settle); the result is a multiple of ``step``.
    Returns 0 if the initial error is inside the band and the initial rate is zero.

    Raises:
        AnalysisError: ``e0``, ``ed0`` of different lengths, or a bad ``step``/``tol``.
    """
    e0a = np.atleast_1d(np.asarray(e0, dtype=float))
    ed0a = np.atleast_1d(np.asarray(ed0, dtype=float))
    if e0a.shape != ed0a.shape or e0a.ndim != 1:
        raise AnalysisError(
            f"e0 and ed0 must be vectors of the same length (one per q1 coordinate), got "
            f"shapes {e0a.shape} and {ed0a.shape}."
        )
    if not (math.isfinite(step) and step > 0.0):
        raise AnalysisError(f"step must be a positive time in s, got {step!r}; e.g. 1e-3.")
    if not (math.isfinite(tol) and tol > 0.0):
        raise AnalysisError(f"tol must be a positive number, got {tol!r}; e.g. tol=1e-7.")
    if not np.any(np.abs(e0a) > tol) and not np.any(ed0a):
        return 0.0
    triplets = _gain_triplets(gains, e0a.size)
    # the slowest decay rate of s^3 + kd s^2 + kp s + ki (s^2 + kd s + kp for a PD)
    rate = min(
        float(-np.max(np.roots([1.0, kd, kp, ki] if ki > 0 else [1.0, kd, kp]).real))
        for kp, kd, ki in triplets
    )
    span = float(horizon) + 50.0 / max(rate, 1e-3)
    grid = np.asarray(step * np.arange(math.ceil(span / step) + 1), dtype=float)
    worst = np.zeros(grid.size)
    for j, (kp, kd, ki) in enumerate(triplets):
        e = lti_error_solution(kp, kd, ki, float(e0a[j]), float(ed0a[j]), grid).e
        worst = np.maximum(worst, np.abs(e))
    settle = settling_time(grid, worst, tol)
    return float(grid[-1]) if math.isinf(settle) else settle
