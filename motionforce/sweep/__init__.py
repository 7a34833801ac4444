"""Robustness and tuning studies at scale: parameter sweeps of simulations, on Dask.

A :class:`Study` is a scenario :class:`Builder` (``build(params, seed) -> Trial``, with its
declared parameters), a :class:`ParameterSpace` (grids, seeded random or Latin-hypercube
samples) and :class:`Metric` records (from :mod:`motionforce.analysis`). :func:`run_study`
runs it serially, on any ``concurrent.futures.Executor`` or on Dask distributed
(:func:`dask_client`: a ``LocalCluster`` of processes or a scheduler address), caches each
finished run on disk by a key of its inputs (a killed sweep restarts where it stopped) and
returns a tidy :class:`ResultTable` (one row per run; Parquet or CSV). :mod:`.plots` draws
heat maps and robustness curves; :func:`load_study` reads the TOML study file format of
:mod:`motionforce.sweep.study`; ``python -m motionforce.sweep`` is the command line.

Needs the ``sweep`` extra for Dask and Parquet: ``pip install 'motionforce[sweep]'``.
"""

from .builders import Builder, Param, Trial, builder_names, get_builder, register
from .metrics import Metric, metric_by_name, metric_names
from .plots import aggregate, heatmap, robustness_curve
from .results import ResultTable, RunCache
from .run import RunOutcome, SweepResult, dask_client, run_study, run_task
from .space import ParameterSpace, Point, Range, latin_hypercube
from .study import PlotSpec, Study, Task, load_study, run_key

__all__ = [
    "Builder",
    "Metric",
    "Param",
    "ParameterSpace",
    "PlotSpec",
    "Point",
    "Range",
    "ResultTable",
    "RunCache",
    "RunOutcome",
    "Study",
    "SweepResult",
    "Task",
    "Trial",
    "aggregate",
    "builder_names",
    "dask_client",
    "get_builder",
    "heatmap",
    "latin_hypercube",
    "load_study",
    "metric_by_name",
    "metric_names",
    "register",
    "robustness_curve",
    "run_key",
    "run_study",
    "run_task",
]
