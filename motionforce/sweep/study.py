"""A study: a builder, a parameter space and metrics; and its TOML file format.

:class:`Study` checks everything before any run: every run's parameters against the
builder's declarations, the metric columns against the parameter names. Its :meth:`tasks`
are the independent runs, each with a cache key (SHA-256 of the study name, the builder's
name, the run's resolved parameters, its seed, the metrics and the package version).

Study file (TOML; every section but ``[study]`` optional)::

    [study]
    name = "planar_kf_mass"          # required: names the study (and its cache keys)
    builder = "planar_circle"        # required: a registered builder or "module:attribute"
    seed = 0                         # study seed (samples and run seeds), default 0
    replicates = 1                   # runs per point with distinct seeds, default 1
    metrics = ["force_error", "tracking_error"]   # required, see motionforce.sweep.metrics
    t_from = 1.0                     # s: metrics skip the transient before it, default 0
    settle_tolerance = 1e-3          # rad, for "settling_time", default 1e-3

    [fixed]                          # values given to every run
    t_final = 2.0

    [grid]                           # Cartesian product of the lists
    kf = [0.0, 0.5, 2.0]

    [sample]                         # n points over ranges, "lhs" (default) or "random"
    method = "lhs"
    n = 8
    [sample.ranges]
    model_m2_scale = [0.8, 1.2]                 # [low, high]
    pole = { low = -10.0, high = -2.0 }         # or a table; log = true samples log(value)

    [[plot]]                         # figures the CLI draws (motionforce.sweep.plots)
    kind = "heatmap"                 # or "curve"
    x = "kf"
    y = "model_m2_scale"             # heatmap: the second parameter; curve: optional group
    metric = "force_error_rms"

:func:`load_study` raises :class:`~motionforce.errors.StudyError` naming the file and the
field (``[grid] kf``, ``[study] metrics[1]``, ...) for a malformed file.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._version import __version__
from ..errors import StudyError
from .builders import Builder, get_builder
from .metrics import Metric, metric_by_name
from .results import META_COLUMNS
from .space import ParameterSpace, Point, Range, Value

__all__ = ["PlotSpec", "Study", "Task", "load_study", "run_key"]

_PLOT_KINDS = ("heatmap", "curve")


@dataclass(frozen=True)
class PlotSpec:
    """A figure of a study's table: ``kind`` ``"heatmap"`` (``metric`` over ``x`` and ``y``)
    or ``"curve"`` (``metric`` against ``x``, one line per value of ``y`` if given)."""

    kind: str
    x: str
    metric: str
    y: str | None = None


@dataclass(frozen=True)
class Task:
    """One run, self-contained (it is what a worker receives)."""

    study: str
    builder: Builder
    metrics: tuple[Metric, ...]
    point: Point
    resolved: Mapping[str, Value]
    key: str
    version: str


def run_key(
    study: str, builder: str, params: Mapping[str, Value], seed: int, metrics: Sequence[str]
) -> str:
    """The cache key of one run (hex SHA-256); floats enter by their exact ``repr``."""
    doc = {
        "study": study,
        "builder": builder,
        "params": {k: [type(v).__name__, repr(v)] for k, v in sorted(params.items())},
        "seed": int(seed),
        "metrics": list(metrics),
        "version": __version__,
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


@dataclass(frozen=True)
class Study:
    """A study (see the module docstring).

    Args:
        name: the study's name (part of every cache key).
        builder: a :class:`Builder` or a builder name (:func:`get_builder`).
        space: the :class:`ParameterSpace`.
        metrics: :class:`Metric` records (or named metrics, with default options).
        plots: :class:`PlotSpec` records the CLI draws.

    Raises:
        StudyError: an unknown parameter or a bad value for the builder, a metric column
            that clashes with a parameter or another metric, an empty study.
    """

    name: str
    builder: Builder | str
    space: ParameterSpace
    metrics: Sequence[Metric | str]
    plots: Sequence[PlotSpec] = field(default_factory=tuple)
    _builder: Builder = field(init=False, repr=False, compare=False)
    _metrics: tuple[Metric, ...] = field(init=False, repr=False, compare=False)
    _tasks: tuple[Task, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise StudyError(f"a study needs a non-empty name, got {self.name!r}.")
        b = self.builder if isinstance(self.builder, Builder) else get_builder(self.builder)
        object.__setattr__(self, "builder", b)
        object.__setattr__(self, "_builder", b)
        ms = tuple(m if isinstance(m, Metric) else metric_by_name(m) for m in self.metrics)
        if not ms:
            raise StudyError(f"study {self.name!r} has no metrics; list at least one.")
        object.__setattr__(self, "metrics", ms)
        object.__setattr__(self, "_metrics", ms)
        object.__setattr__(self, "plots", tuple(self.plots))
        taken = {"run", "seed", *META_COLUMNS}
        for p in self.space.names:
            if p in taken:
                raise StudyError(f"parameter name {p!r} is reserved for a table column.")
            taken.add(p)
        for m in ms:
            for c in m.columns:
                if c in taken:
                    raise StudyError(
                        f"metric {m.name!r}: column {c!r} clashes with a parameter or another "
                        "column."
                    )
                taken.add(c)
        if len(self.space) == 0:
            raise StudyError(f"study {self.name!r} has no runs (an empty parameter space).")
        # every run's parameters are checked now, before any run starts
        for name, rng in self.space.sample.items():
            for bound in (rng.low, rng.high):
                b.check_value(name, bound)
        tasks = tuple(self._task(p) for p in self.space.points())
        object.__setattr__(self, "_tasks", tasks)
        for plot in self.plots:
            self._check_plot(plot)

    def _check_plot(self, plot: PlotSpec) -> None:
        if plot.kind not in _PLOT_KINDS:
            raise StudyError(f"plot kind must be one of {_PLOT_KINDS}, got {plot.kind!r}.")
        for axis in (plot.x, plot.y):
            if axis is not None and axis not in self.space.names:
                raise StudyError(
                    f"plot axis {axis!r} is not a parameter of the study {list(self.space.names)}."
                )
        if plot.kind == "heatmap" and plot.y is None:
            raise StudyError("a heatmap plot needs y (a second parameter).")
        if plot.metric not in self.metric_columns:
            raise StudyError(
                f"plot metric {plot.metric!r} is not a metric column {list(self.metric_columns)}."
            )

    @property
    def metric_columns(self) -> tuple[str, ...]:
        return tuple(c for m in self._metrics for c in m.columns)

    @property
    def columns(self) -> tuple[str, ...]:
        """The result table's columns, in order (see :mod:`motionforce.sweep.results`)."""
        return ("run", "seed", *self.space.names, *self.metric_columns, *META_COLUMNS)

    def _task(self, point: Point) -> Task:
        b = self._builder
        resolved = b.resolve(point.params)
        metric_ids = [m.name for m in self._metrics]
        key = run_key(self.name, b.name, resolved, point.seed, metric_ids)
        return Task(self.name, b, self._metrics, point, resolved, key, __version__)

    def tasks(self) -> tuple[Task, ...]:
        """Every run, in study order."""
        return self._tasks

    def __len__(self) -> int:
        return len(self.space)


# ------------------------------------------------------------------ TOML
def _toml() -> Any:
    if sys.version_info >= (3, 11):
        import tomllib

        return tomllib
    try:
        import tomli
    except ImportError:  # pragma: no cover - python < 3.11 without the sweep extra
        raise StudyError(
            "reading study files on Python 3.10 needs tomli (motionforce[sweep])."
        ) from None
    return tomli


_SECTIONS = ("study", "fixed", "grid", "sample", "plot")
_STUDY_KEYS = ("name", "builder", "seed", "replicates", "metrics", "t_from", "settle_tolerance")
_SAMPLE_KEYS = ("method", "n", "ranges")
_PLOT_KEYS = ("kind", "x", "y", "metric")


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _range(field_name: str, spec: Any) -> Range:
    try:
        return _parse_range(field_name, spec)
    except StudyError as exc:
        msg = str(exc)
        raise StudyError(msg if msg.startswith(field_name) else f"{field_name}: {msg}") from None


def _parse_range(field_name: str, spec: Any) -> Range:
    if isinstance(spec, list):
        if len(spec) != 2 or not all(_is_number(v) for v in spec):
            raise StudyError(f"{field_name}: expected [low, high] (two numbers), got {spec!r}.")
        return Range(float(spec[0]), float(spec[1]))
    if isinstance(spec, dict):
        extra = sorted(set(spec) - {"low", "high", "log"})
        if extra:
            raise StudyError(f"{field_name}: unknown key {extra[0]!r}; keys: low, high, log.")
        if not all(_is_number(spec.get(k)) for k in ("low", "high")):
            raise StudyError(f"{field_name}: low and high must be numbers, got {spec!r}.")
        if not isinstance(spec.get("log", False), bool):
            raise StudyError(f"{field_name}: log must be true or false, got {spec['log']!r}.")
        return Range(float(spec["low"]), float(spec["high"]), bool(spec.get("log", False)))
    raise StudyError(f"{field_name}: expected [low, high] or {{low, high}}, got {spec!r}.")


def _where(path: Path, field_name: str, exc: StudyError) -> StudyError:
    return StudyError(f"study file {str(path)!r}: {field_name}: {exc}")


def load_study(path: str | os.PathLike[str]) -> Study:
    """Read and check a study file (format in the module docstring).

    Raises:
        StudyError: the file is missing, not TOML, or a field is wrong; the message names
            the file and the field.
    """
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise StudyError(f"cannot read the study file {str(p)!r}: {exc.strerror}.") from None
    try:
        doc = _toml().loads(text)
    except ValueError as exc:  # tomllib.TOMLDecodeError derives from ValueError
        raise StudyError(f"study file {str(p)!r} is not valid TOML: {exc}.") from None

    def fail(field_name: str, msg: str) -> StudyError:
        return StudyError(f"study file {str(p)!r}: {field_name}: {msg}")

    for section in doc:
        if section not in _SECTIONS:
            raise fail(
                f"[{section}]", f"not a section of a study file; sections: {list(_SECTIONS)}."
            )
    st = doc.get("study")
    if not isinstance(st, dict):
        raise fail("[study]", "the section is required (name, builder, metrics).")
    for key in st:
        if key not in _STUDY_KEYS:
            raise fail(f"[study] {key}", f"unknown key; keys: {list(_STUDY_KEYS)}.")
    for key in ("name", "builder", "metrics"):
        if key not in st:
            raise fail(f"[study] {key}", "required.")
    for key in ("name", "builder"):
        if not isinstance(st[key], str) or not st[key]:
            raise fail(f"[study] {key}", f"expected a non-empty string, got {st[key]!r}.")
    for key in ("seed", "replicates"):
        v = st.get(key, 0 if key == "seed" else 1)
        if not isinstance(v, int) or isinstance(v, bool) or v < (0 if key == "seed" else 1):
            raise fail(
                f"[study] {key}", f"expected an integer >= {0 if key == 'seed' else 1}, got {v!r}."
            )
    for key, default in (("t_from", 0.0), ("settle_tolerance", 1e-3)):
        v = st.get(key, default)
        if not _is_number(v) or v < 0 or (key == "settle_tolerance" and v == 0):
            raise fail(
                f"[study] {key}",
                f"expected a number {'>= 0' if key == 't_from' else '> 0'}, got {v!r}.",
            )
    names = st["metrics"]
    if not isinstance(names, list) or not names:
        raise fail("[study] metrics", f"expected a non-empty list of metric names, got {names!r}.")
    metrics = []
    for i, m in enumerate(names):
        try:
            if not isinstance(m, str):
                raise StudyError(f"expected a metric name, got {m!r}.")
            metrics.append(
                metric_by_name(
                    m,
                    t_from=float(st.get("t_from", 0.0)),
                    tolerance=float(st.get("settle_tolerance", 1e-3)),
                )
            )
        except StudyError as exc:
            raise _where(p, f"[study] metrics[{i}]", exc) from None
    try:
        builder = get_builder(st["builder"])
    except StudyError as exc:
        raise _where(p, "[study] builder", exc) from None

    def check_value(field_name: str, name: str, value: Any) -> Value:
        try:
            return builder.check_value(name, value)
        except StudyError as exc:
            raise _where(p, field_name, exc) from None

    fixed: dict[str, Value] = {}
    for name, value in _section(doc, "fixed", fail).items():
        fixed[name] = check_value(f"[fixed] {name}", name, value)
    grid: dict[str, list[Value]] = {}
    for name, values in _section(doc, "grid", fail).items():
        if not isinstance(values, list) or not values:
            raise fail(f"[grid] {name}", f"expected a non-empty list of values, got {values!r}.")
        grid[name] = [check_value(f"[grid] {name}[{i}]", name, v) for i, v in enumerate(values)]
    sample = _section(doc, "sample", fail)
    for key in sample:
        if key not in _SAMPLE_KEYS:
            raise fail(
                f"[sample] {key}",
                f"unknown key; keys: {list(_SAMPLE_KEYS)} (ranges go in [sample.ranges]).",
            )
    method = sample.get("method", "lhs")
    if method not in ("lhs", "random"):
        raise fail("[sample] method", f'expected "lhs" or "random", got {method!r}.')
    ranges: dict[str, Range] = {}
    raw_ranges = sample.get("ranges", {})
    if not isinstance(raw_ranges, dict):
        raise fail("[sample.ranges]", f"expected a table of parameter ranges, got {raw_ranges!r}.")
    for name, spec in raw_ranges.items():
        field_name = f"[sample.ranges] {name}"
        try:
            ranges[name] = _range(field_name, spec)
        except StudyError as exc:
            raise StudyError(f"study file {str(p)!r}: {exc}") from None
        for bound in (ranges[name].low, ranges[name].high):
            check_value(field_name, name, bound)
    n = sample.get("n", 0)
    if ranges and (not isinstance(n, int) or isinstance(n, bool) or n < 1):
        raise fail(
            "[sample] n", f"expected an integer >= 1 (the number of sample points), got {n!r}."
        )
    plots = []
    raw_plots = doc.get("plot", [])
    if not isinstance(raw_plots, list):
        raise fail("[[plot]]", "expected an array of tables ([[plot]] entries).")
    for i, spec in enumerate(raw_plots):
        field_name = f"[[plot]] {i}"
        if not isinstance(spec, dict):
            raise fail(field_name, f"expected a table, got {spec!r}.")
        for key in spec:
            if key not in _PLOT_KEYS:
                raise fail(f"{field_name} {key}", f"unknown key; keys: {list(_PLOT_KEYS)}.")
        for key in ("kind", "x", "metric"):
            if not isinstance(spec.get(key), str):
                raise fail(f"{field_name} {key}", f"required string, got {spec.get(key)!r}.")
        plots.append(PlotSpec(spec["kind"], spec["x"], spec["metric"], spec.get("y")))
    try:
        space = ParameterSpace(
            grid=grid,
            sample=ranges,
            n=int(n) if ranges else 0,
            method=method,
            fixed=fixed,
            seed=int(st.get("seed", 0)),
            replicates=int(st.get("replicates", 1)),
        )
        return Study(st["name"], builder, space, metrics, plots)
    except StudyError as exc:
        raise StudyError(f"study file {str(p)!r}: {exc}") from None


def _section(doc: Mapping[str, Any], name: str, fail: Any) -> dict[str, Any]:
    value = doc.get(name, {})
    if not isinstance(value, dict):
        raise fail(f"[{name}]", f"expected a table, got {value!r}.")
    return value
