"""Metrics: what a study measures on each run's :class:`~motionforce.SimulationLog`.

A :class:`Metric` is a named function ``fn(log, trial) -> value`` with the table columns it
fills: one number (``columns == (name,)``), or a sequence / mapping / NamedTuple of numbers,
one per column. A failed run gets NaN in every metric column, so the columns are known
before any run.

The named metrics a study file can list (:func:`metric_by_name`) take their measurements
from :mod:`motionforce.analysis`; ``t_from`` (s) is the start of the window they measure
over (after the transient):

* ``tracking_error``: ``analysis.tracking_error`` -> ``tracking_error_rms``,
  ``tracking_error_max`` (rad, ``|e|`` of the motion error, eqn 4.18);
* ``force_error``: ``analysis.force_error`` -> ``force_error_rms``, ``force_error_max``
  (N, ``|Pi_f omega_cD - omega_c|``);
* ``settling_time``: ``analysis.settling_time`` of ``max_j |e_j|`` with ``tolerance``
  (rad) -> ``settling_time`` (s, ``inf`` if it has not settled by the end);
* ``lti_deviation``: ``analysis.lti_deviation`` against the trial's gains -> ``lti_deviation``
  (rad, ``max |e - e_LTI|``, eqn 4.20);
* ``max_residual``: ``max |h|`` (units of ``h``); ``saturation_count``: logged instants
  with a saturated torque.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import StudyError
from ..log import SimulationLog
from .builders import Trial

__all__ = ["Metric", "metric_by_name", "metric_names"]

MetricFunction = Callable[[SimulationLog, Trial], Any]


@dataclass(frozen=True)
class Metric:
    """A measurement of one run.

    Args:
        name: identifies the metric (and its options) in the cache key.
        fn: ``(log, trial) -> value`` (see the module docstring). Must be picklable (a
            module-level function or a ``functools.partial`` of one) to run elsewhere.
        columns: table columns it fills (default ``(name,)``).
    """

    name: str
    fn: MetricFunction
    columns: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise StudyError(f"a metric needs a non-empty name, got {self.name!r}.")
        if not callable(self.fn):
            raise StudyError(f"metric {self.name!r}: fn must be callable, got {self.fn!r}.")
        cols = tuple(self.columns) or (self.name,)
        if len(set(cols)) != len(cols):
            raise StudyError(f"metric {self.name!r} lists a column twice: {list(cols)}.")
        object.__setattr__(self, "columns", cols)

    def measure(self, log: SimulationLog, trial: Trial) -> dict[str, float]:
        """``{column: value}`` for this run (numbers as float)."""
        out = self.fn(log, trial)
        if isinstance(out, Mapping):
            missing = [c for c in self.columns if c not in out]
            if missing:
                raise StudyError(f"metric {self.name!r} returned no value for {missing}.")
            values = [out[c] for c in self.columns]
        elif isinstance(out, Sequence) and not isinstance(out, str):
            values = list(out)
        else:
            values = [out]
        if len(values) != len(self.columns):
            raise StudyError(
                f"metric {self.name!r} returned {len(values)} values for columns "
                f"{list(self.columns)}."
            )
        return {c: float(v) for c, v in zip(self.columns, values, strict=True)}


# ------------------------------------------------------------------ named metrics
def _analysis() -> Any:
    from .. import analysis

    return analysis


def _tracking_error(log: SimulationLog, trial: Trial, t_from: float) -> Any:
    s = _analysis().tracking_error(log, t_from)
    return (s.rms, s.max)


def _force_error(log: SimulationLog, trial: Trial, t_from: float) -> Any:
    s = _analysis().force_error(log, t_from)
    return (s.rms, s.max)


def _settling_time(log: SimulationLog, trial: Trial, tolerance: float) -> float:
    return float(_analysis().settling_time(log.t, log.e, tolerance))


def _lti_deviation(log: SimulationLog, trial: Trial) -> float:
    if trial.gains is None:
        raise StudyError("lti_deviation needs the trial's gains (Trial(gains=...)).")
    return float(_analysis().lti_deviation(log, trial.gains))


def _max_residual(log: SimulationLog, trial: Trial) -> float:
    return float(np.max(np.abs(log.h))) if log.h.size else 0.0


def _saturation_count(log: SimulationLog, trial: Trial) -> float:
    return float(log.saturation_count)


def metric_names() -> list[str]:
    """Names :func:`metric_by_name` knows."""
    return [
        "force_error",
        "lti_deviation",
        "max_residual",
        "saturation_count",
        "settling_time",
        "tracking_error",
    ]


def metric_by_name(name: str, *, t_from: float = 0.0, tolerance: float = 1e-3) -> Metric:
    """A named metric (see the module docstring).

    Args:
        name: one of :func:`metric_names`.
        t_from: start of the measured window, s (``tracking_error``, ``force_error``).
        tolerance: settling band, rad (``settling_time``).

    Raises:
        StudyError: an unknown name or a bad option.
    """
    if not (math.isfinite(t_from) and t_from >= 0):
        raise StudyError(f"t_from must be a time >= 0 s, got {t_from!r}.")
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise StudyError(f"the settling tolerance must be > 0 rad, got {tolerance!r}.")
    if name == "tracking_error":
        return Metric(
            f"tracking_error(t_from={t_from!r})",
            functools.partial(_tracking_error, t_from=t_from),
            ("tracking_error_rms", "tracking_error_max"),
        )
    if name == "force_error":
        return Metric(
            f"force_error(t_from={t_from!r})",
            functools.partial(_force_error, t_from=t_from),
            ("force_error_rms", "force_error_max"),
        )
    if name == "settling_time":
        return Metric(
            f"settling_time(tolerance={tolerance!r})",
            functools.partial(_settling_time, tolerance=tolerance),
            ("settling_time",),
        )
    if name == "lti_deviation":
        return Metric("lti_deviation", _lti_deviation)
    if name == "max_residual":
        return Metric("max_residual", _max_residual)
    if name == "saturation_count":
        return Metric("saturation_count", _saturation_count)
    raise StudyError(f"unknown metric {name!r}; known metrics: {metric_names()}.")
