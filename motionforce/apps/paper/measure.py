"""Measure the paper's Section 5 runs: the metrics of a run (against the LTI law of eqn 4.20,
force error, constraint residual, motion leak), the decoupling, model-mismatch and
moving-surface studies, and :func:`run_paper`, which runs them all.

The measurements themselves are :mod:`motionforce.analysis`'s.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import os
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ... import analysis
from ...log import SimulationLog
from ...lti import LTIErrorSolution
from ...sweep.run import SweepResult, run_study
from ...sweep.study import Study
from .build import PaperConfig, desired_wrench, simulate
from .studies import decoupling_sweep, mismatch_sweep, moving_sweep, sampled_kf_sweep

__all__ = [
    "PaperResult",
    "compute_metrics",
    "decoupling_study",
    "lti_solution",
    "mismatch_study",
    "moving_surface_study",
    "run_paper",
    "run_sweeps",
    "sampled_kf_study",
    "study_executor",
]


@dataclass
class PaperResult:
    """What :func:`run_paper` returns.

    Attributes:
        config: the configuration run.
        log: the main simulation.
        lti: the LTI error solution (eqn 4.20) from the log's initial state, on ``log.t``.
        metrics: the metrics written to ``metrics.json`` (see :func:`run_paper`).
    """

    config: PaperConfig
    log: SimulationLog
    lti: LTIErrorSolution
    metrics: dict[str, Any] = field(default_factory=dict)


def lti_solution(log: SimulationLog, config: PaperConfig) -> LTIErrorSolution:
    """Eqn 4.20's exact solution from the log's own initial ``e``, ``e'``, ``int e``
    (:func:`motionforce.analysis.lti_solutions` of the one independent coordinate ``q1``)."""
    return analysis.lti_solutions(log, config.gains)[0]


def compute_metrics(log: SimulationLog, config: PaperConfig) -> dict[str, float]:
    """The main run's metrics (:mod:`motionforce.analysis` measurements).

    Returns:
        ``max_abs_error_vs_lti`` (rad, ``max |e - e_LTI|``), ``max_force_error`` (N,
        ``max |omega_c - omega_cD|`` with ``omega_cD`` unprojected, at the actual pose),
        ``steady_force_error`` (N, the same over ``t >= steady_window_start``),
        ``max_constraint_residual`` (m^2, ``max |h|``), ``max_motion_leak`` (N m,
        ``max |J' omega_c|``, eqn 3.7), ``max_abs_error`` and ``final_abs_error`` (rad,
        ``|e|``).
    """
    wd = desired_wrench(config, log.t, log.position)
    steady_from = float(log.t[0]) + config.steady_window_start
    return {
        "max_abs_error_vs_lti": analysis.lti_deviation(log, config.gains),
        "max_force_error": analysis.force_error(log, desired=wd).max,
        "steady_force_error": analysis.force_error(log, steady_from, desired=wd).max,
        "max_constraint_residual": float(np.max(np.abs(log.h))),
        "max_motion_leak": float(np.max(log.motion_leak)),
        "max_abs_error": analysis.tracking_error(log).max,
        "final_abs_error": float(abs(log.e[-1, 0])),
    }


def _executor_workers(jobs: int, runs: int) -> int:
    workers = (os.cpu_count() or 1) if jobs == 0 else int(jobs)
    return max(1, min(workers, runs))


@contextlib.contextmanager
def study_executor(jobs: int, runs: int) -> Iterator[cf.Executor | None]:
    """The sweep executor of ``jobs`` (0: one per core) for ``runs`` runs: None (serial, in
    this process) for one worker, else a ``ProcessPoolExecutor`` (measured faster than a
    Dask ``LocalCluster`` for the paper's few runs on 2 cores, and no extra needed)."""
    workers = _executor_workers(jobs, runs)
    if workers == 1:
        yield None
        return
    with cf.ProcessPoolExecutor(max_workers=workers) as pool:
        yield pool


def run_sweeps(studies: Sequence[Study], executor: Any | None = None) -> list[SweepResult]:
    """Run several studies on one executor, their runs interleaved (serially if None)."""
    if executor is None or len(studies) <= 1:
        return [run_study(s, executor) for s in studies]
    with cf.ThreadPoolExecutor(max_workers=len(studies)) as feeders:
        return list(feeders.map(lambda s: run_study(s, executor), studies))


def _rows(result: SweepResult, columns: Sequence[str]) -> list[dict[str, Any]]:
    """Each run's ``{column: value}`` (None for a failed run, then ``error``, the reason)."""
    out = []
    for row in result.table.rows:
        if row["status"] == "ok":
            rec: dict[str, Any] = {c: row[c] for c in columns}
        else:
            rec = {c: None for c in columns}
            rec["error"] = row["error"]
        if row["warnings"]:
            rec["warnings"] = row["warnings"]
        out.append(rec)
    return out


# ---------------------------------------------------------------------- studies
def decoupling_study(
    config: PaperConfig, log: SimulationLog | None = None, executor: Any | None = None
) -> dict[str, Any]:
    """Rerun with ``alpha = decoupling_alpha`` and ``K_F = decoupling_kf``; compare ``e(t)``
    (:func:`~.studies.decoupling_sweep`).

    Args:
        config: the base configuration.
        log: its simulation, if already run.
        executor: a sweep executor (:func:`~motionforce.sweep.run_study`; None: serially).

    Returns:
        ``{"alpha", "kf", "max_diff"}`` (``max_diff`` in rad, None if a run failed, then
        ``"error"`` says why).
    """
    base = simulate(config) if log is None else log
    return _decoupling(config, run_study(decoupling_sweep(config, base), executor))


def _decoupling(config: PaperConfig, result: SweepResult) -> dict[str, Any]:
    out: dict[str, Any] = {"alpha": config.decoupling_alpha, "kf": config.decoupling_kf}
    row = _rows(result, ("max_diff",))[0]
    out["max_diff"] = row["max_diff"]
    if "error" in row:
        out["error"] = row["error"]
    return out


def mismatch_study(
    config: PaperConfig,
    kf_values: Sequence[float] | None = None,
    m2_scale: float | None = None,
    executor: Any | None = None,
) -> list[dict[str, Any]]:
    """The controller's ``m2`` scaled (plant exact), one run per ``K_F``
    (:func:`~.studies.mismatch_sweep`).

    Args:
        config: the base configuration.
        kf_values: default ``config.mismatch_kf`` (e.g. 0, 0.5, 2).
        m2_scale: default ``config.mismatch_m2_scale`` (1.2: 20% too heavy).
        executor: a sweep executor (None: serially, in this process).

    Returns:
        One dict per ``K_F``: ``kf``, ``m2_scale``, ``steady_force_error`` (N, ``max
        |omega_c - omega_cD|`` over ``t >= steady_window_start``), ``max_force_error`` (N),
        ``ratio_to_kf0`` (None without a ``K_F = 0`` run), ``predicted_ratio`` (``1 / (1 +
        K_F)``), and ``error`` when a run failed (``warnings``: the warnings it issued).
    """
    study = mismatch_sweep(config, None if kf_values is None else tuple(kf_values), m2_scale)
    return _kf_rows(study, run_study(study, executor))


def _kf_rows(study: Study, result: SweepResult) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    cols = ("steady_force_error", "max_force_error")
    for task, rec in zip(study.tasks(), _rows(result, cols), strict=True):
        row: dict[str, Any] = {
            "kf": float(task.resolved["kf"]),
            "m2_scale": float(task.resolved["controller_m2_scale"]),
        }
        row.update(rec)
        rows.append(row)
    base = next(
        (r["steady_force_error"] for r in rows if r["kf"] == 0.0 and r["steady_force_error"]),
        None,
    )
    for r in rows:
        value = r["steady_force_error"]
        r["ratio_to_kf0"] = value / base if base is not None and value is not None else None
        r["predicted_ratio"] = 1.0 / (1.0 + r["kf"])
    return rows


def sampled_kf_study(config: PaperConfig, executor: Any | None = None) -> list[dict[str, Any]]:
    """The sampled-time ``K_F`` study (:func:`~.studies.sampled_kf_sweep`): one row per
    ``K_F`` as in :func:`mismatch_study`, plus ``stable`` (the run kept the contact) and
    ``predicted_stable`` (``K_F < 1``: the sampled force loop multiplies the force error by
    ``-K_F`` each period on a stiff contact)."""
    study = sampled_kf_sweep(config)
    rows = _kf_rows(study, run_study(study, executor))
    return [_sampled(r) for r in rows]


def _sampled(row: dict[str, Any]) -> dict[str, Any]:
    row["stable"] = "error" not in row
    row["predicted_stable"] = row["kf"] < 1.0
    return row


def moving_surface_study(config: PaperConfig, executor: Any | None = None) -> dict[str, Any]:
    """The circle's centre moving as ``(a sin(w t), 0)``, with and without eqn 16'
    (:func:`~.studies.moving_sweep`).

    Returns:
        ``amplitude`` (m), ``angular_frequency`` (rad/s) and, for ``with_16prime`` and
        ``without_16prime``: ``max_abs_error_vs_lti_*`` (rad), ``max_force_error_*`` (N),
        ``max_constraint_residual_*`` (m^2); ``error_*`` when a run failed.
    """
    return _moving(config, run_study(moving_sweep(config), executor))


def _moving(config: PaperConfig, result: SweepResult) -> dict[str, Any]:
    out: dict[str, Any] = {
        "amplitude": config.moving_amplitude,
        "angular_frequency": config.moving_frequency,
    }
    cols = ("max_abs_error_vs_lti", "max_force_error", "max_constraint_residual")
    for rec, sfx in zip(_rows(result, cols), ("with_16prime", "without_16prime"), strict=True):
        for c in cols:
            out[f"{c}_{sfx}"] = rec[c]
        if "error" in rec:
            out[f"error_{sfx}"] = rec["error"]
    return out


# ---------------------------------------------------------------------- run and report
def run_paper(config: PaperConfig | None = None) -> PaperResult:
    """Simulate the Section 5 task, solve the LTI law, and run the enabled studies.

    The metrics dict holds :func:`compute_metrics`' values, ``decoupling_max_diff`` (rad) and
    ``decoupling`` (details), ``mismatch_study`` (:func:`mismatch_study`),
    ``moving_surface`` (:func:`moving_surface_study`), ``gains``, ``samples``,
    ``wall_time_s`` (main run), ``total_wall_time_s`` and ``config``; a disabled study
    gives None.

    Raises:
        MotionForceError: the main run failed (e.g. contact lost).
    """
    config = PaperConfig() if config is None else config
    start = time.perf_counter()
    log = simulate(config)
    wall = time.perf_counter() - start
    lti = lti_solution(log, config)
    metrics: dict[str, Any] = dict(compute_metrics(log, config))
    g = config.gains
    metrics["gains"] = {
        "kp": float(g.kp[0]),
        "kd": float(g.kd[0]),
        "ki": float(g.ki[0]),
        "kf": float(g.kf[0]),
    }
    metrics["samples"] = int(log.t.size)
    metrics["wall_time_s"] = wall
    metrics["decoupling_max_diff"] = None
    metrics["decoupling"] = None
    studies: dict[str, Study] = {}
    if config.decoupling:
        studies["decoupling"] = decoupling_sweep(config, log)
    if config.mismatch:
        studies["mismatch"] = mismatch_sweep(config)
    if config.sampled_kf_study:
        studies["sampled_kf"] = sampled_kf_sweep(config)
    if config.moving_study:
        studies["moving"] = moving_sweep(config)
    runs = sum(len(s) for s in studies.values())
    with study_executor(config.jobs, runs) as executor:
        results = dict(zip(studies, run_sweeps(list(studies.values()), executor), strict=True))
    if "decoupling" in results:
        dec = _decoupling(config, results["decoupling"])
        metrics["decoupling_max_diff"] = dec["max_diff"]
        metrics["decoupling"] = dec
    metrics["mismatch_study"] = (
        _kf_rows(studies["mismatch"], results["mismatch"]) if "mismatch" in results else None
    )
    metrics["moving_surface"] = _moving(config, results["moving"]) if "moving" in results else None
    metrics["sampled_kf_study"] = (
        [_sampled(r) for r in _kf_rows(studies["sampled_kf"], results["sampled_kf"])]
        if "sampled_kf" in results
        else None
    )
    metrics["total_wall_time_s"] = time.perf_counter() - start
    metrics["config"] = config.to_dict()
    return PaperResult(config=config, log=log, lti=lti, metrics=metrics)
