"""The paper's studies as sweeps (:mod:`motionforce.sweep`): the ``paper`` builder, its
metric, and one :class:`~motionforce.sweep.Study` per study of ``motionforce paper``.

The builder is :func:`~motionforce.apps.paper.build.simulate` itself (one law): its
parameters are the scalar :class:`~.build.PaperConfig` fields the simulation reads, with the
base configuration's values as defaults, and a run is ``simulate(base.replace(**params))``.
A value :class:`PaperConfig` refuses is a :class:`~motionforce.errors.StudyError` when the
study is defined, before any run. The metric columns are
:func:`~motionforce.apps.paper.measure.compute_metrics`' (computed in the worker).

* :func:`mismatch_sweep`: a grid over ``kf``, the controller's ``m2`` scaled;
* :func:`sampled_kf_sweep`: the sampled-time ``K_F`` study (Remark 4.3 and
  ``docs/sampled-time.md``): a grid over ``kf`` in sampled mode with the mismatch's mass
  error; ``K_F >= 1`` loses contact, a failed row;
* :func:`moving_sweep`: a grid over ``surface_motion_terms`` on the moving circle;
* :func:`decoupling_sweep`: one point (``alpha``, ``K_F`` changed) and the metric
  ``max |e - e_main|`` against the main run's error.

Importing this module registers ``paper`` (the default configuration); a study file names it
``builder = "paper"`` once :mod:`motionforce.apps.paper` is imported, or
``builder = "motionforce.apps.paper.studies:PAPER"`` anywhere.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
from collections.abc import Mapping

import numpy as np

from ...errors import PaperConfigError, StudyError
from ...log import SimulationLog
from ...sweep.builders import Builder, Param, Trial, register
from ...sweep.metrics import Metric
from ...sweep.space import ParameterSpace, Value
from ...sweep.study import Study
from .build import MODES, PaperConfig, simulate

__all__ = [
    "METRIC_COLUMNS",
    "PAPER",
    "SIMULATION_FIELDS",
    "decoupling_sweep",
    "e_deviation_metric",
    "mismatch_sweep",
    "moving_sweep",
    "paper_builder",
    "paper_metric",
    "sampled_kf_sweep",
]

#: The scalar PaperConfig fields :func:`~.build.simulate` reads: the builder's parameters
#: (``poles`` is a tuple: it is the base configuration's).
SIMULATION_FIELDS = (
    "urdf",
    "ee_frame",
    "length",
    "m1",
    "m2",
    "gravity",
    "alpha",
    "y_amplitude",
    "y_frequency",
    "branch",
    "kf",
    "surface_motion_terms",
    "controller_m2_scale",
    "e0",
    "ed0",
    "t_final",
    "dt",
    "mode",
    "control_period",
    "substeps",
    "baumgarte",
    "moving",
    "moving_amplitude",
    "moving_frequency",
)

#: The columns of :func:`paper_metric` (:func:`~.measure.compute_metrics`' keys).
METRIC_COLUMNS = (
    "max_abs_error_vs_lti",
    "max_force_error",
    "steady_force_error",
    "max_constraint_residual",
    "max_motion_leak",
    "max_abs_error",
    "final_abs_error",
)


def _config(base: PaperConfig, params: Mapping[str, Value]) -> PaperConfig:
    return base.replace(**dict(params))


def _check(base: PaperConfig, params: Mapping[str, Value]) -> None:
    try:
        _config(base, params)
    except PaperConfigError as exc:
        raise StudyError(f"builder 'paper': {exc}") from None


def _build(base: PaperConfig, params: Mapping[str, Value], seed: int) -> Trial:
    cfg = _config(base, params)
    return Trial(
        simulate=functools.partial(simulate, cfg),
        gains=cfg.gains,
        info={"config": cfg, "t_final": cfg.t_final},
    )


def paper_builder(base: PaperConfig | None = None) -> Builder:
    """The ``paper`` builder on ``base`` (default: the paper's configuration).

    Its parameters are :data:`SIMULATION_FIELDS` with ``base``'s values as defaults; the
    study-only fields (``steady_start``, ...) and ``poles`` are ``base``'s. A base with other
    poles gets the name ``paper(poles=...)`` (the name is part of the cache key).
    """
    base = PaperConfig() if base is None else base
    defaults = PaperConfig()
    params: dict[str, Param] = {}
    for f in dataclasses.fields(PaperConfig):
        if f.name not in SIMULATION_FIELDS:
            continue
        value = getattr(base, f.name)
        choices = MODES if f.name == "mode" else None
        params[f.name] = Param(value, f"PaperConfig.{f.name}", choices=choices)
    name = "paper"
    if base.poles != defaults.poles:
        name = f"paper(poles={list(base.poles)})"
    return Builder(
        name,
        functools.partial(_build, base),
        params,
        "the paper's Section 5 task (motionforce.apps.paper.simulate), PaperConfig fields",
        check=functools.partial(_check, base),
    )


#: The registered ``paper`` builder (the default configuration).
PAPER = register(paper_builder())


def _paper_metrics(log: SimulationLog, trial: Trial) -> dict[str, float]:
    from .measure import compute_metrics

    return compute_metrics(log, trial.info["config"])


def paper_metric() -> Metric:
    """:func:`~.measure.compute_metrics` as a sweep metric (columns :data:`METRIC_COLUMNS`)."""
    return Metric("paper_metrics", _paper_metrics, METRIC_COLUMNS)


def _e_deviation(log: SimulationLog, trial: Trial, reference: np.ndarray) -> float:
    e = np.asarray(log.e[:, 0], dtype=float)
    if e.shape != reference.shape:
        raise StudyError(
            f"max |e - e_main| needs the main run's time grid: {e.shape} samples against "
            f"{reference.shape}."
        )
    return float(np.max(np.abs(e - reference)))


def e_deviation_metric(reference: SimulationLog) -> Metric:
    """``max |e - e_main|`` (rad) against ``reference``'s error ``e`` (column ``max_diff``);
    its name carries a digest of the reference (the cache key)."""
    e = np.ascontiguousarray(reference.e[:, 0], dtype=float)
    digest = hashlib.sha256(e.tobytes()).hexdigest()[:16]
    return Metric(
        f"max_abs_e_deviation(ref={digest})",
        functools.partial(_e_deviation, reference=e),
        ("max_diff",),
    )


def mismatch_sweep(
    config: PaperConfig,
    kf_values: tuple[float, ...] | None = None,
    m2_scale: float | None = None,
) -> Study:
    """The model-mismatch study: ``kf`` over ``kf_values`` (default ``config.mismatch_kf``),
    the controller's ``m2`` times ``m2_scale`` (default ``config.mismatch_m2_scale``)."""
    kfs = [float(k) for k in (config.mismatch_kf if kf_values is None else kf_values)]
    scale = config.mismatch_m2_scale if m2_scale is None else float(m2_scale)
    space = ParameterSpace(grid={"kf": kfs}, fixed={"controller_m2_scale": scale})
    return Study("paper_mismatch", paper_builder(config), space, [paper_metric()])


def sampled_kf_sweep(config: PaperConfig) -> Study:
    """The sampled-time ``K_F`` study: ``kf`` over ``config.sampled_kf`` in sampled mode
    (``config.control_period``), the mismatch's mass error, ``config.sampled_t_final`` s."""
    space = ParameterSpace(
        grid={"kf": [float(k) for k in config.sampled_kf]},
        fixed={
            "mode": "sampled",
            "controller_m2_scale": config.mismatch_m2_scale,
            "t_final": config.sampled_t_final,
        },
    )
    return Study("paper_sampled_kf", paper_builder(config), space, [paper_metric()])


def moving_sweep(config: PaperConfig) -> Study:
    """The moving-surface study: the moving circle with and without the 16' terms."""
    space = ParameterSpace(grid={"surface_motion_terms": [True, False]}, fixed={"moving": True})
    return Study("paper_moving", paper_builder(config), space, [paper_metric()])


def decoupling_sweep(config: PaperConfig, main: SimulationLog) -> Study:
    """The decoupling study: ``alpha = decoupling_alpha``, ``K_F = decoupling_kf``, and
    ``max |e - e_main|`` against the main run ``main``."""
    space = ParameterSpace(
        fixed={"alpha": config.decoupling_alpha, "kf": config.decoupling_kf},
    )
    return Study("paper_decoupling", paper_builder(config), space, [e_deviation_metric(main)])
