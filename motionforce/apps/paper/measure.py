"""Measure the paper's Section 5 runs: the metrics of a run (against the LTI law of eqn 4.20,
force error, constraint residual, motion leak), the decoupling, model-mismatch and
moving-surface studies, and :func:`run_paper`, which runs them all.

The measurements themselves are :mod:`motionforce.analysis`'s.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ... import analysis
from ...errors import MotionForceError
from ...log import SimulationLog
from ...lti import LTIErrorSolution
from .build import PaperConfig, desired_wrench, simulate

__all__ = [
    "PaperResult",
    "RunResult",
    "Runner",
    "compute_metrics",
    "decoupling_study",
    "lti_solution",
    "mismatch_study",
    "moving_surface_study",
    "run_many",
    "run_paper",
    "study_configs",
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


RunResult = tuple[SimulationLog | None, str | None]
Runner = Callable[[PaperConfig], RunResult]


def _try_simulate(config: PaperConfig) -> RunResult:
    try:
        return simulate(config), None
    except MotionForceError as exc:
        return None, " ".join(str(exc).split())


def study_configs(config: PaperConfig) -> list[PaperConfig]:
    """The configurations the enabled studies simulate (in the order they report them)."""
    out: list[PaperConfig] = []
    if config.decoupling:
        out.append(config.replace(alpha=config.decoupling_alpha, kf=config.decoupling_kf))
    if config.mismatch:
        out += [
            config.replace(kf=float(kf), controller_m2_scale=config.mismatch_m2_scale)
            for kf in config.mismatch_kf
        ]
    if config.moving_study:
        out += [config.replace(moving=True, surface_motion_terms=terms) for terms in (True, False)]
    return out


def run_many(configs: Sequence[PaperConfig], jobs: int = 0) -> dict[PaperConfig, RunResult]:
    """Simulate independent configurations, in ``jobs`` processes (0: one per core).

    Each result is ``(log, None)`` or ``(None, message)`` for a run that raised a
    :class:`~motionforce.MotionForceError` (e.g. contact lost).
    """
    unique = list(dict.fromkeys(configs))
    workers = (os.cpu_count() or 1) if jobs == 0 else int(jobs)
    workers = max(1, min(workers, len(unique)))
    if workers == 1:
        return {c: _try_simulate(c) for c in unique}
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return dict(zip(unique, pool.map(_try_simulate, unique), strict=True))


# ---------------------------------------------------------------------- studies
def decoupling_study(
    config: PaperConfig, log: SimulationLog | None = None, runner: Runner = _try_simulate
) -> dict[str, Any]:
    """Rerun with ``alpha = decoupling_alpha`` and ``K_F = decoupling_kf``; compare ``e(t)``.

    Args:
        config: the base configuration.
        log: its simulation, if already run.
        runner: how to simulate a configuration (default: now, in this process).

    Returns:
        ``{"alpha", "kf", "max_diff"}`` (``max_diff`` in rad, None if a run failed, then
        ``"error"`` says why).
    """
    base = simulate(config) if log is None else log
    other, err = runner(config.replace(alpha=config.decoupling_alpha, kf=config.decoupling_kf))
    out: dict[str, Any] = {"alpha": config.decoupling_alpha, "kf": config.decoupling_kf}
    if other is None:
        out.update(max_diff=None, error=err)
    else:
        out["max_diff"] = float(np.max(np.abs(other.e[:, 0] - base.e[:, 0])))
    return out


def mismatch_study(
    config: PaperConfig,
    kf_values: Sequence[float] | None = None,
    m2_scale: float | None = None,
    runner: Runner = _try_simulate,
) -> list[dict[str, Any]]:
    """The controller's ``m2`` scaled (plant exact), one run per ``K_F``.

    Args:
        config: the base configuration.
        kf_values: default ``config.mismatch_kf`` (e.g. 0, 0.5, 2).
        m2_scale: default ``config.mismatch_m2_scale`` (1.2: 20% too heavy).
        runner: how to simulate a configuration (default: now, in this process).

    Returns:
        One dict per ``K_F``: ``kf``, ``m2_scale``, ``steady_force_error`` (N, ``max
        |omega_c - omega_cD|`` over ``t >= steady_window_start``), ``max_force_error`` (N),
        ``ratio_to_kf0`` (None without a ``K_F = 0`` run), ``predicted_ratio`` (``1 / (1 +
        K_F)``), and ``error`` when a run failed.
    """
    kfs = list(config.mismatch_kf if kf_values is None else kf_values)
    scale = config.mismatch_m2_scale if m2_scale is None else float(m2_scale)
    rows: list[dict[str, Any]] = []
    for kf in kfs:
        cfg = config.replace(kf=float(kf), controller_m2_scale=scale)
        log, err = runner(cfg)
        row: dict[str, Any] = {"kf": float(kf), "m2_scale": scale}
        if log is None:
            row.update(steady_force_error=None, max_force_error=None, error=err)
        else:
            m = compute_metrics(log, cfg)
            row.update(
                steady_force_error=m["steady_force_error"], max_force_error=m["max_force_error"]
            )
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


def moving_surface_study(config: PaperConfig, runner: Runner = _try_simulate) -> dict[str, Any]:
    """The circle's centre moving as ``(a sin(w t), 0)``, with and without eqn 16'.

    Returns:
        ``amplitude`` (m), ``angular_frequency`` (rad/s) and, for ``with_16prime`` and
        ``without_16prime``: ``max_abs_error_vs_lti_*`` (rad), ``max_force_error_*`` (N),
        ``max_constraint_residual_*`` (m^2); ``error_*`` when a run failed.
    """
    out: dict[str, Any] = {
        "amplitude": config.moving_amplitude,
        "angular_frequency": config.moving_frequency,
    }
    for terms, sfx in ((True, "with_16prime"), (False, "without_16prime")):
        cfg = config.replace(moving=True, surface_motion_terms=terms)
        log, err = runner(cfg)
        if log is None:
            out[f"max_abs_error_vs_lti_{sfx}"] = None
            out[f"max_force_error_{sfx}"] = None
            out[f"max_constraint_residual_{sfx}"] = None
            out[f"error_{sfx}"] = err
            continue
        m = compute_metrics(log, cfg)
        out[f"max_abs_error_vs_lti_{sfx}"] = m["max_abs_error_vs_lti"]
        out[f"max_force_error_{sfx}"] = m["max_force_error"]
        out[f"max_constraint_residual_{sfx}"] = m["max_constraint_residual"]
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
    done = run_many(study_configs(config), config.jobs)

    def runner(cfg: PaperConfig) -> RunResult:
        return done[cfg] if cfg in done else _try_simulate(cfg)

    if config.decoupling:
        dec = decoupling_study(config, log, runner)
        metrics["decoupling_max_diff"] = dec["max_diff"]
        metrics["decoupling"] = dec
    metrics["mismatch_study"] = mismatch_study(config, runner=runner) if config.mismatch else None
    metrics["moving_surface"] = (
        moving_surface_study(config, runner) if config.moving_study else None
    )
    metrics["total_wall_time_s"] = time.perf_counter() - start
    metrics["config"] = config.to_dict()
    return PaperResult(config=config, log=log, lti=lti, metrics=metrics)
