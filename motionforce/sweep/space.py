"""Parameter spaces: grids, seeded random samples and Latin-hypercube samples.

A :class:`ParameterSpace` expands into a list of :class:`Point` records, one per run, in a
fixed order that depends only on the space (never on the machine or the executor):

* ``grid``: the Cartesian product of named value lists (first name varies slowest);
* ``sample``: ``n`` points drawn from named ranges (:class:`Range`), by ``"random"``
  (independent uniform draws) or ``"lhs"`` (Latin hypercube: each range cut into ``n``
  equal strata, one point per stratum, strata paired by independent permutations), from a
  seeded :class:`numpy.random.Generator`;
* ``fixed``: values shared by every run;
* ``replicates``: each point repeated with distinct run seeds.

When both a grid and a sample are given, every grid point is combined with every sample
point. Each point gets a run seed derived from the study seed and the point's index by
:class:`numpy.random.SeedSequence`, so seeds are reproducible and independent.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..errors import StudyError

__all__ = ["Point", "Range", "ParameterSpace", "Value", "latin_hypercube"]

#: A parameter value: a number, a string (e.g. a mode name) or a flag.
Value = float | int | str | bool

_METHODS = ("random", "lhs")


@dataclass(frozen=True)
class Range:
    """A sampled parameter's range ``[low, high]`` (the parameter's own unit).

    Args:
        low, high: finite bounds, ``low < high`` (``low > 0`` when ``log``).
        log: sample ``log(value)`` uniformly (for gains spanning decades).
    """

    low: float
    high: float
    log: bool = False

    def __post_init__(self) -> None:
        lo, hi = float(self.low), float(self.high)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise StudyError(
                f"a range needs finite low < high, got low = {self.low!r}, high = {self.high!r}."
            )
        if self.log and lo <= 0:
            raise StudyError(f"a log range needs low > 0, got low = {self.low!r}.")
        object.__setattr__(self, "low", lo)
        object.__setattr__(self, "high", hi)

    def scale(self, u: np.ndarray) -> np.ndarray:
        """Map unit-interval draws ``u`` in ``[0, 1)`` onto the range."""
        if self.log:
            a, b = math.log(self.low), math.log(self.high)
            return np.asarray(np.exp(a + (b - a) * u), dtype=float)
        return np.asarray(self.low + (self.high - self.low) * u, dtype=float)


@dataclass(frozen=True)
class Point:
    """One run's inputs: its index in the study, its parameters and its seed."""

    index: int
    params: Mapping[str, Value]
    seed: int


def latin_hypercube(n: int, d: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points of a Latin hypercube in ``[0, 1)^d``, shape (n, d).

    Column ``j`` holds exactly one value in each stratum ``[i/n, (i+1)/n)``; the strata of
    different columns are paired by independent random permutations, and each value is
    uniform within its stratum.
    """
    if n < 1 or d < 0:
        raise StudyError(f"a Latin hypercube needs n >= 1 and d >= 0, got n = {n}, d = {d}.")
    u = rng.random((n, d))
    out = np.empty((n, d))
    for j in range(d):
        out[:, j] = (rng.permutation(n) + u[:, j]) / n
    return out


def _run_seed(study_seed: int, index: int) -> int:
    return int(np.random.SeedSequence([study_seed, index]).generate_state(1, np.uint32)[0])


@dataclass(frozen=True)
class ParameterSpace:
    """The runs of a study (see the module docstring).

    Args:
        grid: ``{name: [values...]}``; each list non-empty.
        sample: ``{name: Range}`` sampled ``n`` times by ``method``.
        n: number of sample points (needed when ``sample`` is not empty).
        method: ``"random"`` or ``"lhs"``.
        fixed: ``{name: value}`` given to every run.
        seed: the study seed (samples and run seeds derive from it).
        replicates: runs per point (distinct seeds), >= 1.

    Raises:
        StudyError: an empty value list, a name given twice, a bad method, ``n`` or seed.
    """

    grid: Mapping[str, Sequence[Value]] = field(default_factory=dict)
    sample: Mapping[str, Range] = field(default_factory=dict)
    n: int = 0
    method: Literal["random", "lhs"] = "lhs"
    fixed: Mapping[str, Value] = field(default_factory=dict)
    seed: int = 0
    replicates: int = 1

    def __post_init__(self) -> None:
        for name, values in self.grid.items():
            if isinstance(values, (str, bytes)) or not isinstance(values, Sequence):
                raise StudyError(
                    f"grid parameter {name!r}: expected a list of values, got {values!r}."
                )
            if len(values) == 0:
                raise StudyError(f"grid parameter {name!r}: the list of values is empty.")
        for name, rng in self.sample.items():
            if not isinstance(rng, Range):
                raise StudyError(
                    f"sampled parameter {name!r}: expected a Range(low, high), got {rng!r}."
                )
        seen: dict[str, str] = {}
        for where, names in (("grid", self.grid), ("sample", self.sample), ("fixed", self.fixed)):
            for name in names:
                if name in seen:
                    raise StudyError(
                        f"parameter {name!r} is given in both [{seen[name]}] and [{where}]; "
                        "give each parameter in one place only."
                    )
                seen[name] = where
        if self.method not in _METHODS:
            raise StudyError(f"sample method must be one of {_METHODS}, got {self.method!r}.")
        if not isinstance(self.n, int) or isinstance(self.n, bool) or self.n < 0:
            raise StudyError(f"sample n must be an integer >= 0, got {self.n!r}.")
        if self.sample and self.n < 1:
            raise StudyError(
                f"sampled parameters {sorted(self.sample)} need n >= 1 sample points, got "
                f"n = {self.n}."
            )
        for name, value in (("seed", self.seed), ("replicates", self.replicates)):
            if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                raise StudyError(f"{name} must be an integer >= 0, got {value!r}.")
        if self.replicates < 1:
            raise StudyError(f"replicates must be >= 1, got {self.replicates}.")

    @property
    def names(self) -> tuple[str, ...]:
        """Every parameter name, in column order: grid, sample, fixed."""
        return (*self.grid, *self.sample, *self.fixed)

    def __len__(self) -> int:
        size = math.prod(len(v) for v in self.grid.values())
        if self.sample:
            size *= self.n
        return size * self.replicates

    def _samples(self) -> list[dict[str, float]]:
        if not self.sample:
            return [{}]
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, 0x5A3]))
        names = list(self.sample)
        if self.method == "lhs":
            u = latin_hypercube(self.n, len(names), rng)
        else:
            u = rng.random((self.n, len(names)))
        cols = {name: self.sample[name].scale(u[:, j]) for j, name in enumerate(names)}
        return [{name: float(cols[name][i]) for name in names} for i in range(self.n)]

    def points(self) -> list[Point]:
        """Every run of the space, in study order (see the module docstring)."""
        grid_names = list(self.grid)
        combos = list(itertools.product(*(self.grid[k] for k in grid_names)))
        samples = self._samples()
        out: list[Point] = []
        for combo in combos:
            for sample in samples:
                params: dict[str, Value] = dict(zip(grid_names, combo, strict=True))
                params.update(sample)
                params.update(self.fixed)
                for _ in range(self.replicates):
                    index = len(out)
                    out.append(Point(index, dict(params), _run_seed(self.seed, index)))
        return out
