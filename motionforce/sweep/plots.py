"""Figures of a sweep's table: heat maps and robustness curves (matplotlib).

Both aggregate the successful runs that share the plotted parameter values (replicates,
or sample points of the other parameters): a heat map shows the mean (or another
``reduce`` such as ``numpy.max``) of a metric over a grid of two parameters; a robustness
curve shows a metric against one parameter, one line per value of a second parameter, the
line the mean and the band the min-max over the runs at each point.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import StudyError
from .results import ResultTable

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["aggregate", "heatmap", "robustness_curve"]

Reducer = Callable[[np.ndarray], Any]


def _check(table: ResultTable, *names: str | None) -> None:
    for n in names:
        if n is not None and n not in table.columns:
            raise StudyError(f"the table has no column {n!r}; columns: {list(table.columns)}.")


def aggregate(
    table: ResultTable, by: Sequence[str], metric: str, reduce: Reducer = np.mean
) -> dict[tuple[Any, ...], float]:
    """``{values of by: reduce(metric over the successful runs with those values)}``."""
    _check(table, *by, metric)
    groups: dict[tuple[Any, ...], list[float]] = {}
    for r in table.ok():
        groups.setdefault(tuple(r[b] for b in by), []).append(float(r[metric]))
    return {k: float(reduce(np.asarray(v))) for k, v in groups.items()}


def heatmap(
    table: ResultTable,
    x: str,
    y: str,
    metric: str,
    *,
    reduce: Reducer = np.mean,
    log: bool = False,
    ax: Any = None,
) -> Figure:
    """``reduce(metric)`` over the values of ``x`` (columns) and ``y`` (rows).

    Cells without a successful run are blank (NaN). ``log`` colours ``log10`` of the value.
    Returns the figure; the cell values are in ``ax.images[0].get_array()``.
    """
    import matplotlib.pyplot as plt

    cells = aggregate(table, (x, y), metric, reduce)
    xs = sorted({k[0] for k in cells} | {r[x] for r in table})
    ys = sorted({k[1] for k in cells} | {r[y] for r in table})
    grid = np.full((len(ys), len(xs)), np.nan)
    for (vx, vy), value in cells.items():
        grid[ys.index(vy), xs.index(vx)] = value
    shown = np.log10(grid) if log else grid
    if ax is None:
        fig, ax = plt.subplots(figsize=(1.2 + 0.9 * len(xs), 1.0 + 0.6 * len(ys)))
    else:
        fig = ax.figure
    im = ax.imshow(shown, origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(xs)), [f"{v:g}" if isinstance(v, float) else str(v) for v in xs])
    ax.set_yticks(range(len(ys)), [f"{v:g}" if isinstance(v, float) else str(v) for v in ys])
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    fig.colorbar(im, ax=ax, label=f"log10 {metric}" if log else metric)
    for i in range(len(ys)):
        for j in range(len(xs)):
            if np.isfinite(grid[i, j]):
                ax.text(j, i, f"{grid[i, j]:.2g}", ha="center", va="center", color="w", fontsize=7)
    ax.set_title(f"{metric} ({getattr(reduce, '__name__', 'reduced')} over runs)")
    fig.tight_layout()
    return fig


def robustness_curve(
    table: ResultTable,
    x: str,
    metric: str,
    *,
    group: str | None = None,
    log: bool = False,
    ax: Any = None,
) -> Figure:
    """``metric`` against ``x``: one line (mean) and band (min-max) per value of ``group``.

    Returns the figure; line ``i`` (``ax.lines[i]``) is the ``i``-th group value in sorted
    order, its data the sorted ``x`` values and the means.
    """
    import matplotlib.pyplot as plt

    _check(table, x, metric, group)
    by = (x,) if group is None else (x, group)
    mean = aggregate(table, by, metric, np.mean)
    lo = aggregate(table, by, metric, np.min)
    hi = aggregate(table, by, metric, np.max)
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.0, 4.0))
    else:
        fig = ax.figure
    levels = [None] if group is None else sorted({k[1] for k in mean})
    for level in levels:
        keys = sorted(k for k in mean if group is None or k[1] == level)
        xs = [k[0] for k in keys]
        label = (
            None
            if group is None
            else f"{group} = {level:g}"
            if isinstance(level, float)
            else f"{group} = {level}"
        )
        (line,) = ax.plot(xs, [mean[k] for k in keys], marker="o", label=label)
        ax.fill_between(
            xs, [lo[k] for k in keys], [hi[k] for k in keys], alpha=0.2, color=line.get_color()
        )
    if log:
        ax.set_yscale("log")
    ax.set_xlabel(x)
    ax.set_ylabel(metric)
    ax.grid(True, alpha=0.3)
    if group is not None:
        ax.legend()
    fig.tight_layout()
    return fig
